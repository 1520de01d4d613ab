//! Software in the loop: the flight software flies the simulated vehicle through simulated
//! sensors and actuators, in lockstep (as fast as the CPU allows; the host may pace it to
//! wall-clock time).
//!
//! Each control period the sensors sample the plant's true state (with noise, bias,
//! quantisation and their own sample rates), the flight software steps once, and its
//! commands drive the plant for one period (RK4, zero-order hold). Faults can be injected at
//! given times. Everything is seeded: the same inputs give the same run.

use crate::integrate::{Integrator, Rk4};
use sepiida_fsw::hal::{
    BallastPump, Battery, Clock, Device, DeviceError, Devices, Imu, ImuSample, LeakDetector,
    MassActuator, PressureSample, PressureSensor,
};
use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, FlightSoftware, Mission, Mode};
use sepiida_model::{Commands, ModelOptions, Plant, State, Vehicle, idx};

/// A fault to inject.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The leak probe reads wet, and water starts to come in (0.002 kg/s).
    Leak,
    /// The pressure sensor stops answering.
    PressureFail,
    /// The IMU keeps returning its last sample (a hung bus).
    ImuFreeze,
    /// The movable mass stops where it is; its position feedback tells the truth.
    MassStall,
    /// The movable mass runs full forward; its feedback reports the command (a broken pot).
    MassRunaway,
    /// The ground station goes silent.
    LinkLoss,
    /// The battery sags to 10.0 V.
    LowBattery,
    /// 0.4 kg of water floods in at once (less than the bladder's 0.5 kg of lift).
    Flood,
    /// The vehicle is 0.15 kg lighter than its file says (a ballasting error): it cannot dive.
    Light,
}

impl Fault {
    /// Every fault, with its name on the command line.
    pub const ALL: [(&'static str, Fault); 9] = [
        ("leak", Fault::Leak),
        ("pressure-fail", Fault::PressureFail),
        ("imu-freeze", Fault::ImuFreeze),
        ("mass-stall", Fault::MassStall),
        ("mass-runaway", Fault::MassRunaway),
        ("link-loss", Fault::LinkLoss),
        ("low-battery", Fault::LowBattery),
        ("flood", Fault::Flood),
        ("light", Fault::Light),
    ];
}

/// A fault and when it strikes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultAt {
    /// The fault.
    pub fault: Fault,
    /// Time (s).
    pub at_s: f64,
}

/// A `--inject` argument that could not be understood, in the one form of an invalid
/// input: `` `--inject` = "lek@3" is not allowed: FAULT@SECONDS, FAULT one of "leak", … ``.
pub type FaultParseError = sepiida_model::validate::Invalid;

impl std::str::FromStr for FaultAt {
    type Err = FaultParseError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let names: Vec<String> = Fault::ALL.iter().map(|f| format!("\"{}\"", f.0)).collect();
        let err = |why: &str| {
            FaultParseError::new(
                "--inject",
                sepiida_model::validate::quoted(text),
                format!("FAULT@SECONDS, FAULT one of {}", names.join(", ")),
            )
            .because(why)
        };
        let (name, at) = text.split_once('@').ok_or_else(|| err("no '@'"))?;
        let fault = Fault::ALL
            .iter()
            .find(|f| f.0 == name)
            .ok_or_else(|| err("unknown fault"))?
            .1;
        let at_s: f64 = at.parse().map_err(|_| err("the time is not a number"))?;
        if !(at_s.is_finite() && at_s >= 0.0) {
            return Err(err("the time must be ≥ 0 s"));
        }
        Ok(FaultAt { fault, at_s })
    }
}

/// How the simulated sensors err. Defaults are those of the parts a small glider carries
/// (MS5837-30BA, a MEMS IMU, a potentiometer on the actuator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Pressure noise, 1σ (Pa) — MS5837-30BA at OSR 8192: ~2 mm of water.
    pub pressure_noise_pa: f64,
    /// Pressure resolution (Pa): the MS5837 reports 0.1 mbar steps.
    pub pressure_quantum_pa: f64,
    /// Pressure sample rate (Hz): two 18 ms conversions per sample.
    pub pressure_rate_hz: f64,
    /// Gyro noise, 1σ (rad/s).
    pub gyro_noise_rad_s: f64,
    /// Gyro bias (rad/s), constant over a run.
    pub gyro_bias_rad_s: f64,
    /// Accelerometer noise, 1σ (m/s²).
    pub accel_noise_m_s2: f64,
    /// Accelerometer resolution (m/s²): 16 bits over ±4 g.
    pub accel_quantum_m_s2: f64,
    /// IMU sample rate (Hz).
    pub imu_rate_hz: f64,
    /// Position feedback noise of the movable mass, 1σ (m).
    pub mass_feedback_noise_m: f64,
    /// Battery voltage at the start (V) and its drain (V/h).
    pub battery_v: f64,
    /// Battery drain (V/h).
    pub battery_drain_v_h: f64,
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            pressure_noise_pa: 20.0,
            pressure_quantum_pa: 10.0,
            pressure_rate_hz: 25.0,
            gyro_noise_rad_s: 0.003,
            gyro_bias_rad_s: 0.004,
            accel_noise_m_s2: 0.05,
            accel_quantum_m_s2: 8.0 * 9.80665 / 65_536.0,
            imu_rate_hz: 100.0,
            mass_feedback_noise_m: 0.0003,
            battery_v: 12.4,
            battery_drain_v_h: 0.1,
        }
    }
}

/// Deterministic noise: SplitMix64 and Box–Muller (a few lines; no crate needed).
#[derive(Debug, Clone)]
struct Noise(u64);

impl Noise {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self, sigma: f64) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn quantise(x: f64, q: f64) -> f64 {
    if q > 0.0 { (x / q).round() * q } else { x }
}

/// The true state at a cycle, for plots and judging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Time (s).
    pub t_s: f64,
    /// The plant state.
    pub state: State,
    /// Body velocities and pitch rate (m/s, m/s, rad/s).
    pub v1: f64,
    /// Heave velocity (m/s).
    pub v3: f64,
    /// Pitch rate (rad/s).
    pub q: f64,
}

/// Everything a SITL run needs.
#[derive(Debug, Clone)]
pub struct SitlConfig {
    /// The vehicle (the plant and the flight software use the same file).
    pub vehicle: Vehicle,
    /// The mission, loaded and started at the first step; None for a host that loads
    /// missions later (over the link).
    pub mission: Option<Mission>,
    /// Send the flight software a ground-station heartbeat every second, as a connected
    /// GCS would (false when a real link provides them).
    pub simulated_gcs: bool,
    /// Flight-software parameters.
    pub params: Registry,
    /// Sensor errors.
    pub sensors: SensorModel,
    /// Faults to inject.
    pub faults: Vec<FaultAt>,
    /// Noise seed.
    pub seed: u64,
    /// Starting depth (m); the vehicle starts at rest, neutral, the mass mid-stroke.
    pub initial_depth_m: f64,
    /// Plant integration step (s), at most the control period.
    pub plant_step_s: f64,
    /// Stop after this much simulated time whatever happens (s).
    pub max_duration_s: f64,
    /// The vehicle the flight software believes it flies, when it differs from the plant
    /// (to test robustness to a wrong model); None: the same file.
    pub controller_vehicle: Option<Vehicle>,
}

impl SitlConfig {
    /// Defaults for a mission on a vehicle: sensor model as the parts, seed 1, plant step
    /// 10 ms, a time cap of the mission's overtime limit plus 10 minutes, a start at the
    /// surface for missions that tare there and at 3 m otherwise.
    pub fn new(vehicle: Vehicle, mission: Mission, params: Registry) -> Self {
        let cap = mission.time_limit_s * params.values().overtime_factor + 600.0;
        let initial_depth_m = if mission.tare_at_start { 0.0 } else { 3.0 };
        Self {
            vehicle,
            mission: Some(mission),
            simulated_gcs: true,
            params,
            sensors: SensorModel::default(),
            faults: Vec::new(),
            seed: 1,
            // A mission that tares its depth sensor starts at the surface; the paper's
            // at-rest routines start submerged, clear of the surface.
            initial_depth_m,
            plant_step_s: 0.01,
            max_duration_s: cap,
            controller_vehicle: None,
        }
    }

    /// A vehicle waiting at `depth_m` for a mission that a host will load later (e.g. over
    /// the link with `sepiida fly --sim`); no simulated ground station, no time cap.
    pub fn idle(vehicle: Vehicle, params: Registry, depth_m: f64) -> Self {
        Self {
            vehicle,
            mission: None,
            simulated_gcs: false,
            params,
            sensors: SensorModel::default(),
            faults: Vec::new(),
            seed: 1,
            initial_depth_m: depth_m,
            plant_step_s: 0.01,
            max_duration_s: f64::INFINITY,
            controller_vehicle: None,
        }
    }
}

/// Why a SITL run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum SitlEnd {
    /// The mission completed.
    Complete,
    /// The flight software aborted, then concluded it was at the surface (mode SURFACED),
    /// and the vehicle was.
    AbortedAndSurfaced(sepiida_fsw::AbortReason),
    /// The time cap was reached (the mode at that time).
    TimeCap(sepiida_fsw::ModeKind),
}

/// The simulated devices, each holding its latest sample or command.
#[derive(Debug, Clone, Default)]
struct SimDevices {
    pressure: Option<PressureSample>,
    imu: Option<ImuSample>,
    mass_feedback: f64,
    pump_volume: f64,
    leak: bool,
    battery_v: f64,
}

struct SimClock(f64);
impl Clock for SimClock {
    fn now_s(&self) -> f64 {
        self.0
    }
}
struct SimPressure(Option<PressureSample>);
impl PressureSensor for SimPressure {
    fn read(&mut self) -> Result<PressureSample, DeviceError> {
        self.0.ok_or(DeviceError::NoAnswer {
            device: Device::Pressure,
            detail: "simulated failure".into(),
        })
    }
}
struct SimImu(Option<ImuSample>);
impl Imu for SimImu {
    fn read(&mut self) -> Result<ImuSample, DeviceError> {
        self.0.ok_or(DeviceError::NoAnswer {
            device: Device::Imu,
            detail: "no sample".into(),
        })
    }
}
struct SimMass {
    command: Option<f64>,
    feedback: f64,
}
impl MassActuator for SimMass {
    fn command_position(&mut self, r_m: f64) -> Result<(), DeviceError> {
        self.command = Some(r_m);
        Ok(())
    }
    fn position(&mut self) -> Result<Option<f64>, DeviceError> {
        Ok(Some(self.feedback))
    }
}
struct SimPump {
    command: Option<f64>,
    volume: f64,
}
impl BallastPump for SimPump {
    fn command_volume(&mut self, v: f64) -> Result<(), DeviceError> {
        self.command = Some(v);
        Ok(())
    }
    fn volume(&mut self) -> Result<f64, DeviceError> {
        Ok(self.volume)
    }
}
struct SimLeak(bool);
impl LeakDetector for SimLeak {
    fn leak(&mut self) -> Result<bool, DeviceError> {
        Ok(self.0)
    }
}
struct SimBattery(f64);
impl Battery for SimBattery {
    fn voltage(&mut self) -> Result<f64, DeviceError> {
        Ok(self.0)
    }
}

/// A SITL run in progress.
pub struct Sitl {
    cfg: SitlConfig,
    plant: Plant,
    y: State,
    t: f64,
    fsw: FlightSoftware,
    noise: Noise,
    devices: SimDevices,
    next_pressure_s: f64,
    next_imu_s: f64,
    last_velocity: (f64, f64),
    last_heartbeat_s: f64,
    flooded_kg: f64,
    last_mass_command: f64,
    cycles: u64,
}

impl Sitl {
    /// Set up: plant at rest at the initial depth, neutral, mass mid-stroke; the mission
    /// loaded and started.
    pub fn new(cfg: SitlConfig) -> Self {
        let v = cfg.vehicle.clone();
        let plant = Plant::new(v.clone(), ModelOptions::default());
        let r_m = 0.5 * v.movable.stroke_m;
        let pitch = v.rest_pitch_rad(r_m, v.bladder.neutral_m3).unwrap_or(0.0);
        let y = plant.state_at_rest(cfg.initial_depth_m, pitch, r_m, v.bladder.neutral_m3);
        let believed = cfg.controller_vehicle.clone().unwrap_or_else(|| v.clone());
        let mut fsw = FlightSoftware::new(believed, cfg.params.clone());
        if let Some(m) = &cfg.mission {
            fsw.load_mission(m.clone())
                .expect("a fresh flight software accepts a mission");
        }
        let devices = SimDevices {
            battery_v: cfg.sensors.battery_v,
            mass_feedback: r_m,
            pump_volume: v.bladder.neutral_m3,
            ..Default::default()
        };
        let noise = Noise(cfg.seed);
        let mut s = Self {
            cfg,
            plant,
            y,
            t: 0.0,
            fsw,
            noise,
            devices,
            next_pressure_s: 0.0,
            next_imu_s: 0.0,
            last_velocity: (0.0, 0.0),
            last_heartbeat_s: f64::NEG_INFINITY,
            flooded_kg: 0.0,
            last_mass_command: r_m,

            cycles: 0,
        };
        s.plant.set_commands(Commands {
            mass_position_m: r_m,
            bladder_volume_m3: v.bladder.neutral_m3,
        });
        s
    }

    /// The flight software (to send it commands as a ground station would).
    pub fn flight_software(&mut self) -> &mut FlightSoftware {
        &mut self.fsw
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// The true state now.
    pub fn truth(&self) -> Truth {
        let (_, o) = self.plant.evaluate(&self.y);
        Truth {
            t_s: self.t,
            state: self.y,
            v1: o.v1,
            v3: o.v3,
            q: o.q,
        }
    }

    /// The injected faults whose time had not come when the run stopped: they never struck
    /// (e.g. `leak@400` on a mission that completed at 260 s).
    pub fn faults_not_struck(&self) -> Vec<FaultAt> {
        // Faults strike in `sense`, at the start of a period; the last one began a period ago.
        let last_sensed_s = if self.cycles == 0 {
            f64::NEG_INFINITY
        } else {
            self.t - self.fsw.period_s()
        };
        self.cfg
            .faults
            .iter()
            .filter(|f| f.at_s > last_sensed_s + 1e-9)
            .copied()
            .collect()
    }

    fn active(&self, fault: Fault) -> bool {
        self.cfg
            .faults
            .iter()
            .any(|f| f.fault == fault && self.t >= f.at_s)
    }

    /// Sample the sensors from the true state.
    fn sense(&mut self) {
        let s = self.cfg.sensors;
        let v = &self.cfg.vehicle;
        let (_, o) = self.plant.evaluate(&self.y);
        let g = 9.80665;
        let dt = self.fsw.period_s();
        if self.t >= self.next_pressure_s {
            self.next_pressure_s += 1.0 / s.pressure_rate_hz;
            // The fsw's SURF_PA is the default surface pressure; the sensor sees the same sea.
            let p = self.fsw.params().values().surface_pa
                + v.water_density_kg_m3 * g * self.y[idx::Z].max(0.0)
                + self.noise.gaussian(s.pressure_noise_pa);
            self.devices.pressure = Some(PressureSample {
                pressure_pa: quantise(p, s.pressure_quantum_pa),
                temperature_c: 15.0,
            });
        }
        if self.active(Fault::PressureFail) {
            self.devices.pressure = None;
        }
        if self.t >= self.next_imu_s && !self.active(Fault::ImuFreeze) {
            self.next_imu_s += 1.0 / s.imu_rate_hz.min(1.0 / dt);
            let th = self.y[idx::THETA];
            // Specific force at CB: body acceleration (v̇ + Ω × v) minus gravity.
            let (v1p, v3p) = self.last_velocity;
            let a1 = (o.v1 - v1p) / dt + o.q * o.v3;
            let a3 = (o.v3 - v3p) / dt - o.q * o.v1;
            let f1 = a1 + g * th.sin() + self.noise.gaussian(s.accel_noise_m_s2);
            let f3 = a3 - g * th.cos() + self.noise.gaussian(s.accel_noise_m_s2);
            let gyro = o.q + s.gyro_bias_rad_s + self.noise.gaussian(s.gyro_noise_rad_s);
            self.devices.imu = Some(ImuSample {
                accel_m_s2: [
                    quantise(f1, s.accel_quantum_m_s2),
                    quantise(f3, s.accel_quantum_m_s2),
                ],
                gyro_y_rad_s: gyro,
            });
        }
        self.last_velocity = (o.v1, o.v3);
        let measured = self.y[idx::R_M] + self.noise.gaussian(s.mass_feedback_noise_m);
        // A broken potentiometer reports what was commanded, not where the mass is.
        self.devices.mass_feedback = if self.active(Fault::MassRunaway) {
            self.last_mass_command
        } else {
            measured
        };
        self.devices.pump_volume = self.y[idx::V_B];
        self.devices.leak = self.active(Fault::Leak);
        self.devices.battery_v = if self.active(Fault::LowBattery) {
            10.0
        } else {
            s.battery_v - s.battery_drain_v_h * self.t / 3600.0
        };
    }

    /// One control period: sense, step the flight software, actuate, integrate.
    pub fn step(&mut self) -> Result<(CycleRecord, Truth), crate::IntegrationError> {
        if self.cycles == 0 && self.cfg.mission.is_some() {
            self.fsw.start_mission().expect("the loaded mission starts");
        }
        self.sense();
        if self.cfg.simulated_gcs
            && !self.active(Fault::LinkLoss)
            && self.t - self.last_heartbeat_s >= 1.0
        {
            self.fsw.link_heartbeat();
            self.last_heartbeat_s = self.t;
        }
        let d = &mut self.devices;
        let clock = SimClock(self.t);
        let (mut pressure, mut imu) = (SimPressure(d.pressure), SimImu(d.imu));
        let mut mass = SimMass {
            command: None,
            feedback: d.mass_feedback,
        };
        let mut pump = SimPump {
            command: None,
            volume: d.pump_volume,
        };
        let (mut leak, mut battery) = (SimLeak(d.leak), SimBattery(d.battery_v));
        let record = self.fsw.step(&mut Devices {
            clock: &clock,
            pressure: &mut pressure,
            imu: &mut imu,
            mass: &mut mass,
            pump: &mut pump,
            leak: &mut leak,
            battery: &mut battery,
        });
        let v = &self.cfg.vehicle;

        // Actuate, through the faults.
        let mut cmd = self.plant.commands();
        if let Some(r) = mass.command {
            cmd.mass_position_m = self.actuator_target(r);
            self.last_mass_command = cmd.mass_position_m;
        }
        if self.active(Fault::MassStall) {
            cmd.mass_position_m = self.y[idx::R_M];
        }
        if self.active(Fault::MassRunaway) {
            cmd.mass_position_m = v.movable.stroke_m;
        }
        if let Some(b) = pump.command {
            cmd.bladder_volume_m3 = b.clamp(0.0, v.bladder.capacity_m3);
        }
        self.plant.set_commands(cmd);
        let period = self.fsw.period_s();
        if self.active(Fault::Leak) {
            self.flooded_kg += 0.002 * period;
        }
        let mut extra = self.flooded_kg + if self.active(Fault::Flood) { 0.4 } else { 0.0 }
            - if self.active(Fault::Light) { 0.15 } else { 0.0 };
        // A floating vehicle rises out of the water until it displaces its own weight: at the
        // surface the excess lift is gone. Without this, the model (no free surface) keeps
        // pushing a buoyant vehicle up against the surface hold, and with unequal added
        // masses that push leaks into the horizontal motion, which grows without bound.
        if self.y[idx::Z] <= 0.0 {
            let net_kg = v.net_heaviness_kg(self.y[idx::V_B]) + extra;
            extra -= net_kg.min(0.0);
        }
        self.plant.set_extra_heaviness_kg(extra);

        let truth = self.truth();
        let mut rk = Rk4 {
            step_s: self.cfg.plant_step_s.min(period),
        };
        let t_end = self.t + period;
        while self.t < t_end {
            let (t, y) = rk.step(&self.plant, self.t, &self.y, t_end)?;
            self.t = t;
            self.y = y;
        }
        self.t = t_end;
        self.hold_at_surface();

        self.cycles += 1;
        Ok((record, truth))
    }

    /// Where the actuator drives the mass for a commanded stroke position. The flight
    /// software commands a position; the driver turns it into a PWM count with the vehicle
    /// file's calibration (eq. 29: the believed `stroke_cm`/`pwm_max`), and the actuator goes
    /// where that count takes it on the plant's own calibration. The two are the same unless
    /// the plant was given another vehicle file than the flight software (then the count is
    /// the link between them, as on the hardware); the plant's end stop acts in its servo.
    fn actuator_target(&self, r_m: f64) -> f64 {
        let plant = &self.cfg.vehicle.movable;
        match &self.cfg.controller_vehicle {
            Some(believed)
                if (believed.movable.stroke_m, believed.movable.pwm_max)
                    != (plant.stroke_m, plant.pwm_max) =>
            {
                let pwm = believed.movable.pwm_for_position(r_m);
                plant.position_for_pwm(pwm).0
            }
            _ => r_m.clamp(0.0, plant.stroke_m),
        }
    }

    /// A floating vehicle stays at the surface: the model has no free surface, so at z < 0
    /// the vehicle is put back at z = 0 at rest (wave-plane dynamics are not modelled).
    fn hold_at_surface(&mut self) {
        if self.y[idx::Z] >= 0.0 {
            return;
        }
        let (_, o) = self.plant.evaluate(&self.y);
        // Floating: no translation (keeping the horizontal velocity, as this once did, let a
        // pitched vehicle held here gain speed without bound within a minute, the model
        // having no wave drag or waterplane); the pitch keeps its dynamics.
        self.y[idx::Z] = 0.0;
        self.y = self.plant.state_with_velocity(self.y, 0.0, 0.0, o.q);
    }

    /// Run to the end: mission complete, abort then surfaced, or the time cap. `on_cycle`
    /// sees every cycle.
    pub fn run(
        &mut self,
        mut on_cycle: impl FnMut(&CycleRecord, &Truth),
    ) -> Result<SitlEnd, crate::IntegrationError> {
        loop {
            let (rec, truth) = self.step()?;
            on_cycle(&rec, &truth);
            match self.fsw.mode() {
                Mode::Complete => return Ok(SitlEnd::Complete),
                // The flight software's word, not the plant's: a recovery that has not
                // concluded it is at the surface (no valid depth yet) is still running, and
                // it ends only once the vehicle is at the surface as well.
                Mode::Surfaced(r) if truth.state[idx::Z] <= 0.0 => {
                    return Ok(SitlEnd::AbortedAndSurfaced(r.clone()));
                }
                m if self.t >= self.cfg.max_duration_s => return Ok(SitlEnd::TimeCap(m.kind())),
                _ => {}
            }
        }
    }
}
