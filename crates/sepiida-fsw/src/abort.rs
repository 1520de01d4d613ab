//! The abort supervisor: always on, independent of the mission engine, latched.
//!
//! It watches the estimates, the devices and the clock, and names the first reason to give
//! up. The flight software then runs the recovery (bladder to full buoyancy, mass full aft
//! for nose up, hold until surfaced); nothing in a mission can turn it off.

use crate::estimate::{DepthEstimate, PitchEstimate, Validity};
use crate::hal::Device;
use crate::mission::DepthIntent;
use crate::params::Params;

/// Why the vehicle gave up its mission.
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub enum AbortReason {
    /// Deeper than DEP_ABORT.
    Overdepth {
        /// Depth (m).
        depth_m: f64,
    },
    /// The leak probe saw water.
    Leak,
    /// A sensor has no valid data.
    SensorInvalid {
        /// Which sensor (the depth estimate is the pressure sensor's, the pitch the IMU's).
        sensor: Device,
        /// What is wrong with it.
        validity: Validity,
    },
    /// An actuator does not reach its command.
    ActuatorStall {
        /// Which actuator: the mass or the pump.
        actuator: Device,
        /// How far from the command (m or m³).
        error: f64,
    },
    /// No ground-station heartbeat for LINK_TIMEOUT.
    LinkLoss {
        /// Silence (s).
        silence_s: f64,
    },
    /// The mission ran past MIS_OVERTIME × its time limit.
    MissionOvertime {
        /// Mission time (s).
        elapsed_s: f64,
        /// The limit that was passed (s).
        limit_s: f64,
    },
    /// A dive, climb or surfacing made no PROG_DEPTH of progress toward its target for
    /// PROG_TIME.
    NoDepthProgress {
        /// Depth (m).
        depth_m: f64,
        /// Time without progress (s).
        for_s: f64,
    },
    /// A dive, climb or surfacing moved PROG_DEPTH away from its target once the bladder had
    /// reached its trim (e.g. a flooded vehicle sinking on a climb).
    WrongDirection {
        /// Depth (m).
        depth_m: f64,
        /// Where the leg was going (m).
        target_m: f64,
        /// How far it went the other way since the bladder settled (m).
        away_m: f64,
    },
    /// Outside the depth band the mission allows: deeper than its deepest target plus
    /// DEP_MARGIN, or, in an at-rest step, more than DEP_HOLD from where the step began.
    DepthBand {
        /// Depth (m).
        depth_m: f64,
        /// Shallowest allowed (m).
        shallowest_m: f64,
        /// Deepest allowed (m).
        deepest_m: f64,
    },
    /// Battery below BATT_MIN_V for BATT_TIME.
    LowBattery {
        /// Voltage (V).
        voltage_v: f64,
    },
    /// Pitch beyond ±PIT_LIMIT for PIT_LIMIT_T.
    PitchEnvelope {
        /// Pitch (deg).
        pitch_deg: f64,
    },
    /// The operator commanded it.
    Commanded,
    /// The process started unable to arm: its start-up self-test found devices missing or
    /// faulty, or a pressure that is not the surface's (a restart at depth). It comes up
    /// recovering instead of refusing to run, with whatever devices still work.
    StartRecovery {
        /// What the self-test refused, device by device.
        why: String,
    },
}

impl AbortReason {
    /// Short stable name, for logs, STATUSTEXT and tests.
    pub fn code(&self) -> &'static str {
        match self {
            AbortReason::Overdepth { .. } => "OVERDEPTH",
            AbortReason::Leak => "LEAK",
            AbortReason::SensorInvalid { .. } => "SENSOR_INVALID",
            AbortReason::ActuatorStall { .. } => "ACTUATOR_STALL",
            AbortReason::LinkLoss { .. } => "LINK_LOSS",
            AbortReason::MissionOvertime { .. } => "MISSION_OVERTIME",
            AbortReason::NoDepthProgress { .. } => "NO_DEPTH_PROGRESS",
            AbortReason::WrongDirection { .. } => "WRONG_DIRECTION",
            AbortReason::DepthBand { .. } => "DEPTH_BAND",
            AbortReason::LowBattery { .. } => "LOW_BATTERY",
            AbortReason::PitchEnvelope { .. } => "PITCH_ENVELOPE",
            AbortReason::Commanded => "COMMANDED",
            AbortReason::StartRecovery { .. } => "START_RECOVERY",
        }
    }
}

impl std::fmt::Display for AbortReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AbortReason::Overdepth { depth_m } => write!(f, "overdepth: {depth_m:.1} m"),
            AbortReason::Leak => write!(f, "leak detected"),
            AbortReason::SensorInvalid { sensor, validity } => {
                write!(f, "{sensor} sensor invalid ({validity:?})")
            }
            AbortReason::ActuatorStall { actuator, error } => {
                let name = match actuator {
                    Device::Mass => "movable mass",
                    Device::Pump => "ballast pump",
                    d => d.name(),
                };
                write!(f, "{name} stalled ({error:.4} from its command)")
            }
            AbortReason::LinkLoss { silence_s } => write!(f, "link lost for {silence_s:.0} s"),
            AbortReason::MissionOvertime { elapsed_s, limit_s } => {
                write!(f, "mission overtime: {elapsed_s:.0} s > {limit_s:.0} s")
            }
            AbortReason::NoDepthProgress { depth_m, for_s } => {
                write!(f, "no depth progress at {depth_m:.1} m for {for_s:.0} s")
            }
            AbortReason::WrongDirection {
                depth_m,
                target_m,
                away_m,
            } => write!(
                f,
                "going the wrong way: {depth_m:.1} m, {away_m:.1} m away from the \
                 {target_m:.1} m target"
            ),
            AbortReason::DepthBand {
                depth_m,
                shallowest_m,
                deepest_m,
            } => write!(
                f,
                "outside the mission's depth band: {depth_m:.1} m, allowed \
                 {shallowest_m:.1}–{deepest_m:.1} m"
            ),
            AbortReason::LowBattery { voltage_v } => write!(f, "battery low: {voltage_v:.2} V"),
            AbortReason::PitchEnvelope { pitch_deg } => {
                write!(f, "pitch outside the envelope: {pitch_deg:.1}°")
            }
            AbortReason::Commanded => write!(f, "abort commanded"),
            AbortReason::StartRecovery { why } => {
                write!(f, "started unable to arm, recovering to the surface: {why}")
            }
        }
    }
}

/// What the supervisor looks at each cycle.
#[derive(Debug, Clone, Copy)]
pub struct Observations<'a> {
    /// Time (s).
    pub t: f64,
    /// Pitch estimate.
    pub pitch: &'a PitchEstimate,
    /// Depth estimate.
    pub depth: &'a DepthEstimate,
    /// Leak probe reading (None: the read failed).
    pub leak: Option<bool>,
    /// Battery voltage (None: the read failed).
    pub battery_v: Option<f64>,
    /// Movable mass: (command, measured position) when the actuator has feedback.
    pub mass: Option<(f64, f64)>,
    /// Bladder: (command, measured or estimated volume).
    pub bladder: Option<(f64, f64)>,
    /// Last ground-station heartbeat (s), if any was ever received.
    pub last_heartbeat_s: Option<f64>,
    /// Mission time and its limit (s), while a mission runs.
    pub mission_time: Option<(f64, f64)>,
    /// What the active step expects of the depth.
    pub depth_intent: DepthIntent,
    /// The deepest the running mission may go (m): its deepest target (or its start depth)
    /// plus DEP_MARGIN. None outside missions.
    pub depth_limit_m: Option<f64>,
}

/// The supervisor's view of the current depth leg (one value of [`DepthIntent`]).
#[derive(Debug, Clone)]
struct DepthLeg {
    intent: DepthIntent,
    started_s: f64,
    /// Depth where the leg began (m): the centre of an at-rest step's band.
    start_m: f64,
    /// (depth, time) of the last PROG_DEPTH of progress toward the target.
    progress_ref: (f64, f64),
    /// Once the bladder has reached its trim: the best `sign × depth` since then.
    settled_best: Option<f64>,
}

/// What the bladder volume estimate resolves (m³): 5 cm³.
const BLADDER_RESOLUTION_M3: f64 = 5e-6;

/// Tracks whether an actuator is getting closer to its command.
#[derive(Debug, Clone, Default)]
struct ProgressTracker {
    best_error: Option<f64>,
    since_s: f64,
}

impl ProgressTracker {
    /// Returns the time without progress of at least `tol` while farther than `tol`.
    fn update(&mut self, t: f64, error: f64, tol: f64) -> f64 {
        if error <= tol {
            self.best_error = None;
            return 0.0;
        }
        match self.best_error {
            Some(best) if best - error < tol => t - self.since_s,
            _ => {
                self.best_error = Some(error);
                self.since_s = t;
                0.0
            }
        }
    }
}

/// A condition that must hold for a while before it counts.
#[derive(Debug, Clone, Default)]
struct Persistence {
    since_s: Option<f64>,
}

impl Persistence {
    fn held_for(&mut self, t: f64, condition: bool) -> f64 {
        if condition {
            t - *self.since_s.get_or_insert(t)
        } else {
            self.since_s = None;
            0.0
        }
    }
}

/// A warning the supervisor raises without aborting.
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub enum Warning {
    /// Deeper than DEP_WARN.
    Depth {
        /// Depth (m).
        depth_m: f64,
    },
}

/// The supervisor's memory between cycles.
#[derive(Debug, Clone, Default)]
pub struct AbortSupervisor {
    latched: Option<AbortReason>,
    depth_warned: bool,
    mass: ProgressTracker,
    pump: ProgressTracker,
    leak_ok_s: Option<f64>,
    battery_ok_s: Option<f64>,
    battery_low: Persistence,
    pitch_out: Persistence,
    leg: Option<DepthLeg>,
    started_s: Option<f64>,
}

impl AbortSupervisor {
    /// The depth checks of the active step: progress toward the target and not the other
    /// way, or staying in an at-rest step's band.
    fn check_leg(&mut self, o: &Observations, z: f64, p: &Params) -> Option<AbortReason> {
        let t = o.t;
        if self.leg.as_ref().is_none_or(|l| l.intent != o.depth_intent) {
            self.leg = Some(DepthLeg {
                intent: o.depth_intent,
                started_s: t,
                start_m: z,
                progress_ref: (z, t),
                settled_best: None,
            });
        }
        let leg = self.leg.as_mut().expect("just set");
        match leg.intent {
            DepthIntent::Free => None,
            DepthIntent::Hold => {
                let (lo, hi) = (
                    (leg.start_m - p.depth_hold_m).max(0.0),
                    leg.start_m + p.depth_hold_m,
                );
                // At the surface a vehicle cannot rise further: the band's top only counts
                // when it is below the surface.
                let above = leg.start_m - p.depth_hold_m > 0.0 && z < lo;
                (above || z > hi).then_some(AbortReason::DepthBand {
                    depth_m: z,
                    shallowest_m: lo,
                    deepest_m: hi,
                })
            }
            DepthIntent::Toward {
                target_m,
                direction,
            } => {
                let s = direction.sign();
                // Progress is PROG_DEPTH toward the target; going the other way is not.
                let (z_ref, t_ref) = leg.progress_ref;
                if s * (z - z_ref) >= p.progress_depth_m {
                    leg.progress_ref = (z, t);
                } else if t - t_ref > p.progress_time_s {
                    return Some(AbortReason::NoDepthProgress {
                        depth_m: z,
                        for_s: t - t_ref,
                    });
                }
                // Until the bladder has swung to the new trim the vehicle keeps some of its
                // old motion (a yo overshoots its turn); from then on it must not go back.
                // Without pump feedback, PUMP_STALL after the leg began stands for it.
                let settled = match o.bladder {
                    Some((cmd, vol)) => (cmd - vol).abs() <= BLADDER_RESOLUTION_M3,
                    None => t - leg.started_s >= p.pump_stall_time_s,
                };
                if leg.settled_best.is_none() && settled {
                    leg.settled_best = Some(s * z);
                }
                let best = leg.settled_best.as_mut()?;
                *best = best.max(s * z);
                let away = *best - s * z;
                (away > p.progress_depth_m).then_some(AbortReason::WrongDirection {
                    depth_m: z,
                    target_m,
                    away_m: away,
                })
            }
        }
    }

    /// The reason it aborted, once it has.
    pub fn reason(&self) -> Option<&AbortReason> {
        self.latched.as_ref()
    }

    /// Latch a commanded abort (operator, ground station).
    pub fn command(&mut self) -> Option<AbortReason> {
        self.latch(AbortReason::Commanded)
    }

    /// Latch the abort of a start that may not arm ([`AbortReason::StartRecovery`]).
    pub fn start_recovery(&mut self, why: String) -> Option<AbortReason> {
        self.latch(AbortReason::StartRecovery { why })
    }

    fn latch(&mut self, reason: AbortReason) -> Option<AbortReason> {
        if self.latched.is_none() {
            self.latched = Some(reason.clone());
            Some(reason)
        } else {
            None
        }
    }

    /// Check everything; returns a newly latched abort (only the first is latched) and any
    /// warning raised this cycle.
    pub fn check(
        &mut self,
        o: &Observations,
        p: &Params,
    ) -> (Option<AbortReason>, Option<Warning>) {
        let t = o.t;
        let started = *self.started_s.get_or_insert(t);
        let mut warning = None;
        let mut found: Option<AbortReason> = None;
        let mut consider = |r: AbortReason| {
            if found.is_none() {
                found = Some(r);
            }
        };

        // Sensors: NoData is only tolerated for SENS_TIMEOUT after start.
        for (sensor, v) in [
            (Device::Pressure, o.depth.validity),
            (Device::Imu, o.pitch.validity),
        ] {
            let bad = match v {
                Validity::Valid => false,
                Validity::NoData => t - started > p.sensor_timeout_s,
                _ => true,
            };
            if bad {
                consider(AbortReason::SensorInvalid {
                    sensor,
                    validity: v,
                });
            }
        }
        if o.depth.validity.is_valid() {
            let z = o.depth.depth_m;
            if z >= p.depth_abort_m {
                consider(AbortReason::Overdepth { depth_m: z });
            }
            if z >= p.depth_warn_m && !self.depth_warned {
                self.depth_warned = true;
                warning = Some(Warning::Depth { depth_m: z });
            } else if z < p.depth_warn_m - 1.0 {
                self.depth_warned = false;
            }
            if let Some(limit) = o.depth_limit_m
                && z > limit
            {
                consider(AbortReason::DepthBand {
                    depth_m: z,
                    shallowest_m: 0.0,
                    deepest_m: limit,
                });
            }
            if self.latched.is_none() {
                if let Some(r) = self.check_leg(o, z, p) {
                    consider(r);
                }
            } else {
                self.leg = None;
            }
        }
        match o.leak {
            Some(true) => consider(AbortReason::Leak),
            Some(false) => self.leak_ok_s = Some(t),
            None => {
                if t - self.leak_ok_s.unwrap_or(started) > p.sensor_timeout_s {
                    consider(AbortReason::SensorInvalid {
                        sensor: Device::Leak,
                        validity: Validity::Stale,
                    });
                }
            }
        }
        match o.battery_v {
            Some(v) => {
                self.battery_ok_s = Some(t);
                if self.battery_low.held_for(t, v < p.battery_min_v) >= p.battery_time_s {
                    consider(AbortReason::LowBattery { voltage_v: v });
                }
            }
            None => {
                if t - self.battery_ok_s.unwrap_or(started) > p.sensor_timeout_s {
                    consider(AbortReason::SensorInvalid {
                        sensor: Device::Battery,
                        validity: Validity::Stale,
                    });
                }
            }
        }
        if let Some((cmd, pos)) = o.mass {
            let err = (cmd - pos).abs();
            if self.mass.update(t, err, p.stall_tol_m) > p.stall_time_s {
                consider(AbortReason::ActuatorStall {
                    actuator: Device::Mass,
                    error: err,
                });
            }
        }
        if let Some((cmd, vol)) = o.bladder {
            let err = (cmd - vol).abs();
            if self.pump.update(t, err, BLADDER_RESOLUTION_M3) > p.pump_stall_time_s {
                consider(AbortReason::ActuatorStall {
                    actuator: Device::Pump,
                    error: err,
                });
            }
        }
        if let Some(last) = o.last_heartbeat_s
            && t - last > p.link_timeout_s
        {
            consider(AbortReason::LinkLoss {
                silence_s: t - last,
            });
        }
        if let Some((elapsed, limit)) = o.mission_time
            && elapsed > limit * p.overtime_factor
        {
            consider(AbortReason::MissionOvertime {
                elapsed_s: elapsed,
                limit_s: limit * p.overtime_factor,
            });
        }
        if o.pitch.validity.is_valid() {
            let deg = o.pitch.pitch_rad.to_degrees();
            if self.pitch_out.held_for(t, deg.abs() > p.pitch_limit_deg) >= p.pitch_limit_time_s {
                consider(AbortReason::PitchEnvelope { pitch_deg: deg });
            }
        }
        (found.and_then(|r| self.latch(r)), warning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pitch(rad: f64) -> PitchEstimate {
        PitchEstimate {
            pitch_rad: rad,
            rate_rad_s: 0.0,
            rate_filtered_rad_s: 0.0,
            gyro_bias_rad_s: 0.0,
            validity: Validity::Valid,
        }
    }
    fn depth(m: f64) -> DepthEstimate {
        DepthEstimate {
            depth_m: m,
            rate_m_s: 0.0,
            pressure_pa: 1e5,
            validity: Validity::Valid,
        }
    }
    fn calm<'a>(t: f64, p: &'a PitchEstimate, d: &'a DepthEstimate) -> Observations<'a> {
        Observations {
            t,
            pitch: p,
            depth: d,
            leak: Some(false),
            battery_v: Some(12.0),
            mass: None,
            bladder: None,
            last_heartbeat_s: Some(t),
            mission_time: None,
            depth_intent: DepthIntent::Free,
            depth_limit_m: None,
        }
    }

    #[test]
    fn calm_conditions_never_abort() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let (pe, de) = (pitch(0.1), depth(5.0));
        for k in 0..100_000 {
            assert_eq!(s.check(&calm(k as f64 * 0.02, &pe, &de), &p), (None, None));
        }
    }

    #[test]
    fn depth_warns_once_then_aborts_and_latches_the_first_reason() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let pe = pitch(0.0);
        let d = depth(45.0);
        assert_eq!(
            s.check(&calm(0.0, &pe, &d), &p).1,
            Some(Warning::Depth { depth_m: 45.0 })
        );
        assert_eq!(s.check(&calm(0.1, &pe, &d), &p), (None, None));
        let d = depth(61.0);
        let (a, _) = s.check(
            &Observations {
                leak: Some(true),
                ..calm(0.2, &pe, &d)
            },
            &p,
        );
        assert_eq!(a.unwrap().code(), "OVERDEPTH");
        let (a, _) = s.check(
            &Observations {
                leak: Some(true),
                ..calm(0.3, &pe, &d)
            },
            &p,
        );
        assert_eq!(a, None, "latched: no second abort");
        assert_eq!(s.reason().unwrap().code(), "OVERDEPTH");
    }

    #[test]
    fn stall_needs_no_progress_for_the_grace_time() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let (pe, de) = (pitch(0.0), depth(3.0));
        // Moving at 1 cm/s toward a command 5 cm away: progress, no stall.
        for k in 0..250 {
            let t = k as f64 * 0.02;
            let o = Observations {
                mass: Some((0.05, 0.01 * t)),
                ..calm(t, &pe, &de)
            };
            assert_eq!(s.check(&o, &p).0, None, "at {t}");
        }
        // Stuck 2 cm short: aborts after STALL_TIME.
        let mut fired = None;
        for k in 250..1000 {
            let t = k as f64 * 0.02;
            if let (Some(a), _) = s.check(
                &Observations {
                    mass: Some((0.05, 0.03)),
                    ..calm(t, &pe, &de)
                },
                &p,
            ) {
                fired = Some((t, a));
                break;
            }
        }
        let (t, a) = fired.expect("stall detected");
        assert_eq!(a.code(), "ACTUATOR_STALL");
        assert!(
            t > 5.0 + p.stall_time_s - 0.1 && t < 5.0 + p.stall_time_s + 0.5,
            "{t}"
        );
    }

    /// Fly a scripted depth profile `z(t)` at 50 Hz with a bladder that reaches its trim at
    /// `settled_s`; returns the first abort and when.
    fn profile(
        intent: DepthIntent,
        limit_m: Option<f64>,
        settled_s: f64,
        until_s: f64,
        z: impl Fn(f64) -> f64,
    ) -> Option<(f64, AbortReason)> {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let pe = pitch(0.2);
        for k in 0..(until_s * 50.0) as usize {
            let t = k as f64 * 0.02;
            let de = depth(z(t));
            let bladder = if t < settled_s { 300e-6 } else { 580e-6 };
            let o = Observations {
                bladder: Some((580e-6, bladder)),
                depth_intent: intent,
                depth_limit_m: limit_m,
                ..calm(t, &pe, &de)
            };
            if let (Some(a), _) = s.check(&o, &p) {
                return Some((t, a));
            }
        }
        None
    }

    const CLIMB_TO_2: DepthIntent = DepthIntent::Toward {
        target_m: 2.0,
        direction: crate::mission::Vertical::Up,
    };

    #[test]
    fn sinking_on_a_climb_is_the_wrong_direction_not_progress() {
        // Climb leg from 8 m, bladder at its trim from the start, sinking 5 cm/s (a flooded
        // vehicle): PROG_DEPTH (0.5 m) the wrong way takes 10 s.
        let (t, a) = profile(CLIMB_TO_2, None, 0.0, 120.0, |t| 8.0 + 0.05 * t).expect("abort");
        assert_eq!(a.code(), "WRONG_DIRECTION", "{a}");
        assert!((t - 10.0).abs() < 0.2, "{t}");
    }

    #[test]
    fn the_overshoot_of_a_turn_is_tolerated_until_the_bladder_has_swung() {
        // A yo's bottom turn: the climb leg starts at 7.5 m, the vehicle keeps going down
        // 0.6 m while the pump swings the bladder (20 s), then climbs at 0.15 m/s.
        let z = |t: f64| {
            if t < 20.0 {
                7.5 + 0.6 * (1.0 - (1.0 - t / 20.0).powi(2))
            } else {
                8.1 - 0.15 * (t - 20.0)
            }
        };
        assert_eq!(profile(CLIMB_TO_2, None, 20.0, 60.0, z), None);
    }

    #[test]
    fn a_climb_that_stalls_makes_no_progress() {
        let (t, a) = profile(CLIMB_TO_2, None, 0.0, 120.0, |_| 8.0).expect("abort");
        assert_eq!(a.code(), "NO_DEPTH_PROGRESS", "{a}");
        assert!((t - 60.0).abs() < 0.1, "{t}");
    }

    #[test]
    fn an_at_rest_step_stays_in_its_band_and_the_mission_above_its_limit() {
        // At rest at 3 m: sinking 5 cm/s leaves the ±2 m band after 40 s.
        let (t, a) =
            profile(DepthIntent::Hold, None, 0.0, 120.0, |t| 3.0 + 0.05 * t).expect("abort");
        assert_eq!(a.code(), "DEPTH_BAND", "{a}");
        assert!((t - 40.0).abs() < 0.1, "{t}");
        // Rising out of it too.
        let (_, a) =
            profile(DepthIntent::Hold, None, 0.0, 120.0, |t| 3.0 - 0.05 * t).expect("abort");
        assert_eq!(a.code(), "DEPTH_BAND", "{a}");
        // Where no direction is expected, only the mission's limit holds.
        assert_eq!(
            profile(DepthIntent::Free, Some(15.0), 0.0, 100.0, |t| 0.14 * t),
            None
        );
        let (t, a) =
            profile(DepthIntent::Free, Some(15.0), 0.0, 200.0, |t| 0.15 * t).expect("abort");
        assert_eq!(a.code(), "DEPTH_BAND", "{a}");
        assert!((t - 100.0).abs() < 0.1, "{t}");
    }
}
