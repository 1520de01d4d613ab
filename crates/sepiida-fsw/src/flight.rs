//! The flight software: one fixed-rate step that reads the devices, estimates, runs the
//! mission or the recovery, controls, commands the actuators, supervises, and reports.

use crate::abort::{AbortReason, AbortSupervisor, Observations, Warning};
use crate::control::{
    ControlTerms, ControllerKind, MassShaper, ModelBasedPitch, PitchModel, PitchPid, PitchReference,
};
use crate::estimate::{DepthEstimate, DepthEstimator, PitchEstimate, PitchEstimator};
use crate::hal::{Device, Devices};
use crate::mission::{DepthIntent, MassSetpoint, Mission, MissionEngine, MissionEvent};
use crate::params::{ParamError, Registry};
use sepiida_model::Vehicle;

/// What the vehicle is doing.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Mode {
    /// No mission running; actuators held.
    Idle,
    /// A mission is running.
    Mission,
    /// The mission finished; actuators held.
    Complete,
    /// Recovery after an abort: full buoyancy, nose up, until surfaced.
    Abort(AbortReason),
    /// Recovered at the surface after an abort; still buoyant. Known from the depth, or,
    /// without a valid depth, presumed once the recovery has had the time to bring the
    /// vehicle up (RECOV_ASC_MIN); the cycle record's depth validity tells which.
    Surfaced(AbortReason),
}

impl Mode {
    /// Which mode, without its abort reason: what the log, the link and the refusals carry.
    pub fn kind(&self) -> ModeKind {
        match self {
            Mode::Idle => ModeKind::Idle,
            Mode::Mission => ModeKind::Mission,
            Mode::Complete => ModeKind::Complete,
            Mode::Abort(_) => ModeKind::Abort,
            Mode::Surfaced(_) => ModeKind::Surfaced,
        }
    }

    /// Short stable name, for people (compare [`Mode::kind`], never the name).
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// A [`Mode`] without its payload. Written as `"IDLE"`, `"MISSION"`, … in flight logs and
/// text; code compares the variants, so a renamed mode does not compile rather than
/// silently breaking telemetry.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ModeKind {
    /// No mission running; actuators held.
    Idle,
    /// A mission is running.
    Mission,
    /// The mission finished; actuators held.
    Complete,
    /// Recovery after an abort.
    Abort,
    /// Recovered at the surface after an abort.
    Surfaced,
}

impl ModeKind {
    /// Every mode, in the order of the life of a mission.
    pub const ALL: [ModeKind; 5] = [
        ModeKind::Idle,
        ModeKind::Mission,
        ModeKind::Complete,
        ModeKind::Abort,
        ModeKind::Surfaced,
    ];

    /// Short stable name, as in the log.
    pub fn name(self) -> &'static str {
        match self {
            ModeKind::Idle => "IDLE",
            ModeKind::Mission => "MISSION",
            ModeKind::Complete => "COMPLETE",
            ModeKind::Abort => "ABORT",
            ModeKind::Surfaced => "SURFACED",
        }
    }
}

impl std::fmt::Display for ModeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Something that happened this cycle.
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub enum Event {
    /// From the mission engine.
    Mission(MissionEvent),
    /// The supervisor aborted.
    Abort(AbortReason),
    /// A warning.
    Warning(Warning),
    /// Recovered at the surface.
    Surfaced,
    /// A device read or command failed (which device).
    DeviceFault(Device),
    /// The step came late by this many control periods (periods).
    MissedDeadline(u64),
    /// A tare was asked for away from the surface and not done.
    TareRefused {
        /// Depth at the time (m).
        depth_m: f64,
    },
}

/// Everything about one cycle, for the log and the link.
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct CycleRecord {
    /// Time (s).
    pub t_s: f64,
    /// Mode.
    pub mode: ModeKind,
    /// Active mission step (index, from 0).
    pub step: Option<usize>,
    /// Pitch estimate.
    pub pitch: PitchEstimate,
    /// Depth estimate.
    pub depth: DepthEstimate,
    /// Pitch reference, when a pitch controller runs.
    pub reference: Option<PitchReference>,
    /// Controller in use.
    pub controller: Option<ControllerKind>,
    /// Controller terms.
    pub terms: ControlTerms,
    /// Commanded stroke position (m).
    pub mass_command_m: f64,
    /// Measured stroke position (m), if the actuator reports it.
    pub mass_position_m: Option<f64>,
    /// Commanded bladder volume (m³).
    pub bladder_command_m3: f64,
    /// Bladder volume reported by the pump (m³).
    pub bladder_volume_m3: Option<f64>,
    /// Battery voltage (V).
    pub battery_v: Option<f64>,
    /// Deadlines missed so far (count).
    pub missed_deadlines: u64,
    /// What happened.
    pub events: Vec<Event>,
}

/// Why a command from the operator was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// Not possible in this mode.
    #[error("not possible while {0}")]
    WrongMode(ModeKind),
    /// No mission loaded.
    #[error("no mission loaded")]
    NoMission,
}

/// The flight software.
pub struct FlightSoftware {
    vehicle: Vehicle,
    params: Registry,
    pitch_est: PitchEstimator,
    depth_est: DepthEstimator,
    pid: PitchPid,
    model_based: ModelBasedPitch,
    model_dt: f64,
    active_controller: Option<ControllerKind>,
    shaper: Option<MassShaper>,
    mission: Option<MissionEngine>,
    mission_start_s: f64,
    /// The deepest the running mission may go (m), fixed at its first valid depth.
    mission_depth_limit_m: Option<f64>,
    /// The last valid depth estimate: (time, depth, rate), for a recovery without one.
    last_valid_depth: Option<(f64, f64, f64)>,
    /// When the recovery began (s).
    abort_started_s: Option<f64>,
    supervisor: AbortSupervisor,
    mode: Mode,
    last_step_s: Option<f64>,
    missed: u64,
    last_heartbeat_s: Option<f64>,
    bladder_cmd: Option<f64>,
    pending: Vec<Event>,
    tare_requested: bool,
}

impl FlightSoftware {
    /// A flight software for `vehicle` with parameters `params`.
    pub fn new(vehicle: Vehicle, params: Registry) -> Self {
        let dt = 1.0 / params.values().loop_hz;
        let model_based =
            ModelBasedPitch::design(PitchModel::from_vehicle(&vehicle), dt, params.values());
        Self {
            vehicle,
            params,
            pitch_est: PitchEstimator::new(),
            depth_est: DepthEstimator::new(),
            pid: PitchPid::default(),
            model_based,
            model_dt: dt,
            active_controller: None,
            shaper: None,
            mission: None,
            mission_start_s: 0.0,
            mission_depth_limit_m: None,
            last_valid_depth: None,
            abort_started_s: None,
            supervisor: AbortSupervisor::default(),
            mode: Mode::Idle,
            last_step_s: None,
            missed: 0,
            last_heartbeat_s: None,
            bladder_cmd: None,
            pending: Vec::new(),
            tare_requested: false,
        }
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The parameters.
    pub fn params(&self) -> &Registry {
        &self.params
    }

    /// The mode.
    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    /// The step period (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.params.values().loop_hz
    }

    /// Set a parameter (refused with the reason when out of bounds).
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        self.params.set(name, value)?;
        if Registry::spec(name).is_some_and(|s| s.redesigns_model_based) {
            self.model_dt = self.period_s();
            self.model_based = ModelBasedPitch::design(
                PitchModel::from_vehicle(&self.vehicle),
                self.model_dt,
                self.params.values(),
            );
        }
        Ok(())
    }

    /// Load a validated mission (not while one runs or while recovering).
    pub fn load_mission(&mut self, mission: Mission) -> Result<(), CommandError> {
        match self.mode {
            Mode::Mission | Mode::Abort(_) => Err(CommandError::WrongMode(self.mode.kind())),
            _ => {
                self.mission = Some(MissionEngine::new(mission, &self.vehicle));
                Ok(())
            }
        }
    }

    /// Start the loaded mission at the next step.
    pub fn start_mission(&mut self) -> Result<(), CommandError> {
        match self.mode {
            Mode::Idle | Mode::Complete => {}
            _ => return Err(CommandError::WrongMode(self.mode.kind())),
        }
        let engine = self.mission.as_mut().ok_or(CommandError::NoMission)?;
        let t = self.last_step_s.unwrap_or(0.0);
        let mut events = Vec::new();
        engine.start(t, &mut events);
        self.tare_requested = engine.mission().tare_at_start;
        self.pending.extend(events.into_iter().map(Event::Mission));
        self.mission_start_s = t;
        self.mission_depth_limit_m = None;
        self.mode = Mode::Mission;
        Ok(())
    }

    /// Stop the mission and hold the actuators (an orderly stop, not an abort).
    pub fn stop_mission(&mut self) -> Result<(), CommandError> {
        match self.mode {
            Mode::Mission => {
                self.mode = Mode::Idle;
                Ok(())
            }
            _ => Err(CommandError::WrongMode(self.mode.kind())),
        }
    }

    /// Abort on the operator's command.
    pub fn abort(&mut self) {
        if let Some(r) = self.supervisor.command() {
            self.enter_abort(r);
        }
    }

    /// Come up recovering: the host's start-up self-test refused arming (devices missing or
    /// faulty, or a restart at depth), so instead of not running at all the flight software
    /// runs the recovery (bladder full, mass full aft) from its first step, with whatever
    /// devices still answer, until it is surfaced. Mission start and upload are refused from
    /// then on, as after any abort; the abort event carries `why`.
    pub fn start_recovery(&mut self, why: String) {
        if let Some(r) = self.supervisor.start_recovery(why) {
            self.enter_abort(r);
        }
    }

    /// A heartbeat from the ground station arrived.
    pub fn link_heartbeat(&mut self) {
        self.last_heartbeat_s = Some(self.last_step_s.unwrap_or(0.0));
    }

    /// Tare the depth sensor at the next cycle (at the surface).
    pub fn tare(&mut self) {
        self.tare_requested = true;
    }

    fn enter_abort(&mut self, reason: AbortReason) {
        self.pending.push(Event::Abort(reason.clone()));
        // Before the first step the host's clock is not known yet (on the vehicle it counts
        // from boot): the recovery's start is then that step's time.
        self.abort_started_s = self.last_step_s;
        self.mode = Mode::Abort(reason);
    }

    /// Without a valid depth, the time by which the recovery has certainly brought the
    /// vehicle up: the bladder filled from empty at full flow, while the vehicle may still
    /// sink at its last known rate, then the ascent from that depth at RECOV_ASC_MIN. With
    /// no valid depth ever, the vehicle is assumed to have been at DEP_ABORT.
    fn presumed_surfaced_by_s(&self, abort_s: f64, p: &crate::params::Params) -> f64 {
        let fill_s = self.vehicle.bladder.capacity_m3 / self.vehicle.bladder.max_flow_m3_s;
        let z_bound = match self.last_valid_depth {
            // Sinking at the last rate from the last sample until the bladder is full.
            Some((t, z, rate)) => z + rate.max(0.0) * ((abort_s - t).max(0.0) + fill_s),
            None => p.depth_abort_m,
        };
        abort_s + fill_s + z_bound.max(0.0) / p.recovery_ascent_m_s
    }

    /// One cycle. Call at LOOP_HZ; a late call is counted as missed deadlines.
    pub fn step(&mut self, dev: &mut Devices) -> CycleRecord {
        let t = dev.clock.now_s();
        let period = self.period_s();
        let dt = match self.last_step_s {
            Some(last) => {
                let dt = (t - last).max(0.0);
                // More than 1.5 periods since the last step: the periods in between were missed.
                if dt > 1.5 * period {
                    let missed = ((dt / period).round() as u64).saturating_sub(1);
                    self.missed += missed;
                    self.pending.push(Event::MissedDeadline(missed));
                }
                dt
            }
            None => period,
        };
        self.last_step_s = Some(t);
        if matches!(self.mode, Mode::Abort(_)) && self.abort_started_s.is_none() {
            self.abort_started_s = Some(t);
        }
        if self.last_heartbeat_s.is_none() && self.mode == Mode::Mission {
            // The link timeout runs from the mission start if no heartbeat ever came.
            self.last_heartbeat_s = Some(self.mission_start_s);
        }
        let mut events = std::mem::take(&mut self.pending);
        let fault =
            |device: Device, events: &mut Vec<Event>| events.push(Event::DeviceFault(device));

        // Read.
        let p = self.params.values().clone();
        let pressure = dev
            .pressure
            .read()
            .map_err(|_| fault(Device::Pressure, &mut events))
            .ok();
        let imu = dev
            .imu
            .read()
            .map_err(|_| fault(Device::Imu, &mut events))
            .ok();
        let leak = dev
            .leak
            .leak()
            .map_err(|_| fault(Device::Leak, &mut events))
            .ok();
        let battery_v = dev
            .battery
            .voltage()
            .map_err(|_| fault(Device::Battery, &mut events))
            .ok();
        let mass_position = dev
            .mass
            .position()
            .map_err(|_| fault(Device::Mass, &mut events))
            .ok()
            .flatten();
        let bladder_volume = dev
            .pump
            .volume()
            .map_err(|_| fault(Device::Pump, &mut events))
            .ok();

        // Estimate.
        let pitch = self.pitch_est.update(t, imu, &p);
        let mut depth = self.depth_est.update(t, pressure, &p);
        if self.tare_requested && depth.validity.is_valid() {
            // Only at the surface: weather moves SURF_PA by well under 1 m of water, so a
            // vehicle that reads deeper than that is not at the surface and a tare would
            // shift every depth (and the overdepth abort) by its depth.
            if depth.depth_m.abs() < 1.0 {
                self.depth_est.tare();
                depth = self.depth_est.update(t, None, &p);
            } else {
                events.push(Event::TareRefused {
                    depth_m: depth.depth_m,
                });
            }
            self.tare_requested = false;
        }

        // Guide.
        let capacity = self.vehicle.bladder.capacity_m3;
        let shaper = self.shaper.get_or_insert_with(|| {
            MassShaper::new(
                &self.vehicle,
                mass_position.unwrap_or(0.5 * self.vehicle.movable.stroke_m),
            )
        });
        if depth.validity.is_valid() {
            self.last_valid_depth = Some((t, depth.depth_m, depth.rate_m_s));
        }
        let (setpoint, bladder, depth_intent) = match &self.mode {
            Mode::Mission => {
                let engine = self
                    .mission
                    .as_mut()
                    .expect("a running mission has an engine");
                let mut mevents = Vec::new();
                let g = engine.update(t, &depth, &p, &mut mevents);
                events.extend(mevents.into_iter().map(Event::Mission));
                if engine.is_complete() {
                    self.mode = Mode::Complete;
                }
                if self.mission_depth_limit_m.is_none() && depth.validity.is_valid() {
                    let deepest = engine.mission().deepest_target_m().unwrap_or(0.0);
                    self.mission_depth_limit_m =
                        Some(deepest.max(depth.depth_m) + p.depth_margin_m);
                }
                (g.mass, g.bladder_m3, g.depth)
            }
            // Recovery: full buoyancy, mass full aft (nose up).
            Mode::Abort(_) | Mode::Surfaced(_) => (
                MassSetpoint::Position(0.0),
                Some(capacity),
                DepthIntent::Free,
            ),
            Mode::Idle | Mode::Complete => (MassSetpoint::Hold, None, DepthIntent::Free),
        };

        // Control.
        let (mut reference, mut controller, mut terms) = (None, None, ControlTerms::default());
        let recovering = matches!(self.mode, Mode::Abort(_) | Mode::Surfaced(_));
        let mass_cmd = match setpoint {
            MassSetpoint::Position(r) if recovering => shaper.command_now(r),
            MassSetpoint::Position(r) => shaper.shape_position(r, dt),
            MassSetpoint::Hold => shaper.hold(),
            MassSetpoint::Pitch(r, kind) => {
                if self.active_controller != Some(kind) {
                    self.pid.reset();
                }
                controller = Some(kind);
                reference = Some(r);
                terms = match kind {
                    ControllerKind::Pid => {
                        self.pid.update(&r, &pitch, dt, shaper.reachable(dt), &p)
                    }
                    ControllerKind::Model => self.model_based.update(&r, &pitch),
                };
                shaper.shape_r_p1(terms.demand_m, dt)
            }
        };
        self.active_controller = controller;
        if dev.mass.command_position(mass_cmd).is_err() {
            fault(Device::Mass, &mut events);
        }
        if let Some(b) = bladder {
            self.bladder_cmd = Some(b.clamp(0.0, capacity));
        }
        let bladder_cmd = *self
            .bladder_cmd
            .get_or_insert(bladder_volume.unwrap_or(self.vehicle.bladder.neutral_m3));
        if dev.pump.command_volume(bladder_cmd).is_err() {
            fault(Device::Pump, &mut events);
        }

        // Supervise (every mode: a leak on deck matters too).
        let obs = Observations {
            t,
            pitch: &pitch,
            depth: &depth,
            leak,
            battery_v,
            mass: mass_position.map(|pos| (mass_cmd, pos)),
            bladder: bladder_volume.map(|v| (bladder_cmd, v)),
            last_heartbeat_s: self.last_heartbeat_s,
            mission_time: (self.mode == Mode::Mission).then(|| {
                (
                    t - self.mission_start_s,
                    self.mission
                        .as_ref()
                        .map_or(f64::INFINITY, |m| m.mission().time_limit_s),
                )
            }),
            depth_intent,
            depth_limit_m: (self.mode == Mode::Mission)
                .then_some(self.mission_depth_limit_m)
                .flatten(),
        };
        let (abort, warning) = self.supervisor.check(&obs, &p);
        if let Some(w) = warning {
            events.push(Event::Warning(w));
        }
        if let Some(reason) = abort {
            events.push(Event::Abort(reason.clone()));
            self.abort_started_s = Some(t);
            self.mode = Mode::Abort(reason);
        }
        if let Mode::Abort(reason) = &self.mode {
            let known = depth.validity.is_valid() && depth.depth_m <= p.surfaced_depth_m;
            let presumed = !depth.validity.is_valid()
                && t >= self.presumed_surfaced_by_s(self.abort_started_s.unwrap_or(t), &p);
            if known || presumed {
                events.push(Event::Surfaced);
                self.mode = Mode::Surfaced(reason.clone());
            }
        }

        CycleRecord {
            t_s: t,
            mode: self.mode.kind(),
            step: (self.mode == Mode::Mission)
                .then(|| self.mission.as_ref().map(|m| m.step_index()))
                .flatten(),
            pitch,
            depth,
            reference,
            controller,
            terms,
            mass_command_m: mass_cmd,
            mass_position_m: mass_position,
            bladder_command_m3: bladder_cmd,
            bladder_volume_m3: bladder_volume,
            battery_v,
            missed_deadlines: self.missed,
            events,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{ParamKind, ParamSpec, SPECS};
    use sepiida_model::PAPER_VEHICLE_TOML;

    /// An allowed value other than the default, a tenth of the way toward a bound (so the
    /// depth warning stays above the abort depth).
    fn another_value(spec: &ParamSpec) -> f64 {
        let toward = if spec.default < spec.max {
            spec.max
        } else {
            spec.min
        };
        match spec.kind {
            ParamKind::Real => spec.default + 0.1 * (toward - spec.default),
            ParamKind::Integer => spec.default + (toward - spec.default).signum(),
            ParamKind::Flag => 1.0 - spec.default,
        }
    }

    /// The parameters marked `redesigns_model_based` are exactly the inputs of the
    /// model-based controller's design: after any set, the controller in use is the one the
    /// parameters now give, and a set redesigns it only when it is marked.
    #[test]
    fn the_model_based_design_follows_exactly_the_marked_parameters() {
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let designed = |f: &FlightSoftware| {
            ModelBasedPitch::design(
                PitchModel::from_vehicle(&f.vehicle),
                f.period_s(),
                f.params.values(),
            )
            .gain()
        };
        for spec in SPECS {
            let mut fsw = FlightSoftware::new(vehicle.clone(), Registry::default());
            let before = fsw.model_based.gain();
            let value = another_value(spec);
            fsw.set_param(spec.name, value)
                .unwrap_or_else(|e| panic!("{} = {value}: {e}", spec.name));
            assert_eq!(
                fsw.model_based.gain(),
                designed(&fsw),
                "{} changes the model-based design but is not marked redesigns_model_based",
                spec.name
            );
            assert_eq!(
                fsw.model_based.gain() != before,
                spec.redesigns_model_based,
                "{} is marked redesigns_model_based: {}",
                spec.name,
                spec.redesigns_model_based
            );
            assert_eq!(fsw.model_dt, fsw.period_s(), "{}", spec.name);
        }
    }
}
