//! The hardware abstraction the flight software runs on: one trait per device.
//!
//! The same flight software runs against simulated devices (SITL, `sepiida-sim`) and against
//! the Raspberry Pi drivers (`sepiida-drivers`). Every read can fail; a failure is data for
//! the estimator's validity flags and the abort supervisor, never a panic.

use thiserror::Error;

/// One of the devices behind [`Devices`]. Written `"pressure"`, `"imu"`, … in logs and text.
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
#[serde(rename_all = "lowercase")]
pub enum Device {
    /// The external pressure (depth) sensor.
    Pressure,
    /// The inertial measurement unit.
    Imu,
    /// The movable-mass actuator.
    Mass,
    /// The ballast pump.
    Pump,
    /// The water-ingress probe.
    Leak,
    /// The battery monitor.
    Battery,
}

impl Device {
    /// Every device, in the self-test's order.
    pub const ALL: [Device; 6] = [
        Device::Pressure,
        Device::Imu,
        Device::Battery,
        Device::Mass,
        Device::Pump,
        Device::Leak,
    ];

    /// Short stable name, as in the log.
    pub fn name(self) -> &'static str {
        match self {
            Device::Pressure => "pressure",
            Device::Imu => "imu",
            Device::Mass => "mass",
            Device::Pump => "pump",
            Device::Leak => "leak",
            Device::Battery => "battery",
        }
    }
}

impl std::fmt::Display for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Why a device could not be read or commanded.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DeviceError {
    /// The device did not answer (bus error, unplugged).
    #[error("{device}: no answer ({detail})")]
    NoAnswer {
        /// Which device.
        device: Device,
        /// What the bus said.
        detail: String,
    },
    /// The device answered with data that failed its own check (CRC, range).
    #[error("{device}: bad data ({detail})")]
    BadData {
        /// Which device.
        device: Device,
        /// What was wrong.
        detail: String,
    },
}

/// Monotonic time since boot, from the host (the flight software has no clock of its own).
pub trait Clock {
    /// Seconds since an arbitrary fixed start; never goes backwards.
    fn now_s(&self) -> f64;
}

/// One pressure sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureSample {
    /// Absolute pressure (Pa).
    pub pressure_pa: f64,
    /// Temperature of the sensor (°C).
    pub temperature_c: f64,
}

/// External pressure sensor (e.g. MS5837 in a Bar30).
pub trait PressureSensor {
    /// The latest sample.
    fn read(&mut self) -> Result<PressureSample, DeviceError>;
}

/// One IMU sample in the body frame (x_B forward, z_B down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Specific force on x_B and z_B (m/s²): at rest, g·(sinθ, −cosθ).
    pub accel_m_s2: [f64; 2],
    /// Angular rate about y_B, the pitch rate q (rad/s).
    pub gyro_y_rad_s: f64,
}

/// Inertial measurement unit.
pub trait Imu {
    /// The latest sample.
    fn read(&mut self) -> Result<ImuSample, DeviceError>;
}

/// The movable-mass linear actuator: a position servo along the stroke.
pub trait MassActuator {
    /// Command the stroke position r_m (m, 0 = full aft); the driver clamps to its limits too.
    fn command_position(&mut self, r_m: f64) -> Result<(), DeviceError>;
    /// Measured stroke position (m), if the actuator has position feedback.
    fn position(&mut self) -> Result<Option<f64>, DeviceError>;
}

/// The ballast pump and bladder.
pub trait BallastPump {
    /// Command the bladder volume (m³); the driver runs the pump toward it and stops at the
    /// end stops.
    fn command_volume(&mut self, volume_m3: f64) -> Result<(), DeviceError>;
    /// Bladder volume (m³): measured, or estimated from pump run time and flow.
    fn volume(&mut self) -> Result<f64, DeviceError>;
}

/// Water-ingress probe.
pub trait LeakDetector {
    /// True when water is detected.
    fn leak(&mut self) -> Result<bool, DeviceError>;
}

/// Battery monitor.
pub trait Battery {
    /// Pack voltage (V).
    fn voltage(&mut self) -> Result<f64, DeviceError>;
}

/// Every device the flight software uses, borrowed for one cycle.
pub struct Devices<'a> {
    /// Host clock.
    pub clock: &'a dyn Clock,
    /// Depth sensor.
    pub pressure: &'a mut dyn PressureSensor,
    /// IMU.
    pub imu: &'a mut dyn Imu,
    /// Movable mass.
    pub mass: &'a mut dyn MassActuator,
    /// Ballast pump.
    pub pump: &'a mut dyn BallastPump,
    /// Leak probe.
    pub leak: &'a mut dyn LeakDetector,
    /// Battery monitor.
    pub battery: &'a mut dyn Battery,
}
