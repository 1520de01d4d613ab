//! Every driver of the vehicle built from the device file, the flight software's
//! [`Devices`] bundle over them, and the start-up self-test that decides whether arming is
//! allowed.

use crate::analog::{AdcScanner, BatteryMonitor, SharedAdc};
use crate::config::DeviceConfig;
use crate::leak::LeakProbe;
use crate::lsm6dsox::Lsm6dsox;
use crate::mass::MassServo;
use crate::ms5837::{self, DepthSensor, Model, Ms5837};
use crate::pump::BallastPumpDriver;
use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::i2c::I2c;
use embedded_hal::pwm::SetDutyCycle;
use sepiida_fsw::hal::{Clock, Device, Devices, LeakDetector, MassActuator};
use std::fmt;

/// The opened buses and pins, one handle per device (on Linux several `I2cdev`s on the same
/// bus are fine: the kernel serialises transfers).
pub struct Buses<I2C, PWM, OUT, IN> {
    /// MS5837.
    pub pressure_i2c: I2C,
    /// LSM6DSOX.
    pub imu_i2c: I2C,
    /// ADS1115.
    pub adc_i2c: I2C,
    /// Mass servo PWM.
    pub mass_pwm: PWM,
    /// Pump enable output.
    pub pump_enable: OUT,
    /// Pump direction output.
    pub pump_direction: OUT,
    /// Bladder-full end stop, if fitted.
    pub pump_full_stop: Option<IN>,
    /// Bladder-empty end stop, if fitted.
    pub pump_empty_stop: Option<IN>,
    /// Leak probe input.
    pub leak: IN,
}

/// The vehicle's drivers.
pub struct Hardware<I2C, PWM, OUT, IN, C> {
    /// Depth sensor.
    pub pressure: DepthSensor<I2C, C>,
    /// IMU.
    pub imu: Lsm6dsox<I2C>,
    /// Movable mass.
    pub mass: MassServo<PWM, I2C>,
    /// Ballast pump.
    pub pump: BallastPumpDriver<OUT, IN, C>,
    /// Leak probe.
    pub leak: LeakProbe<IN>,
    /// Battery.
    pub battery: BatteryMonitor<I2C>,
    /// The ADC the battery and the potentiometer share.
    pub adc: SharedAdc<I2C>,
    /// Host clock.
    pub clock: C,
    config: DeviceConfig,
}

impl<I2C, PWM, OUT, IN, C> Hardware<I2C, PWM, OUT, IN, C>
where
    I2C: I2c,
    PWM: SetDutyCycle,
    OUT: OutputPin,
    IN: InputPin,
    C: Clock + Clone,
{
    /// Build every driver; nothing is sent on a bus until [`selftest`].
    pub fn new(config: &DeviceConfig, buses: Buses<I2C, PWM, OUT, IN>, clock: C) -> Self {
        let p = &config.pressure;
        let sensor = Ms5837::new(buses.pressure_i2c, p.model, p.osr, p.temperature_every);
        let adc = AdcScanner::new(
            buses.adc_i2c,
            config.adc.address,
            config.adc.full_scale_v,
            config.adc_channels(),
        )
        .shared();
        Self {
            pressure: DepthSensor::new(sensor, clock.clone(), p.max_age_s),
            imu: Lsm6dsox::new(buses.imu_i2c, config.imu.address, config.imu.settings),
            mass: MassServo::new(
                buses.mass_pwm,
                config.mass.calibration,
                config.mass.feedback.map(|f| (adc.clone(), f)),
            ),
            pump: BallastPumpDriver::new(
                buses.pump_enable,
                buses.pump_direction,
                buses.pump_full_stop,
                buses.pump_empty_stop,
                clock.clone(),
                config.pump.calibration,
            ),
            leak: LeakProbe::new(buses.leak, config.leak.debounce_samples),
            battery: BatteryMonitor::new(
                adc.clone(),
                config.battery.adc_channel,
                config.battery.divider_ratio,
            ),
            adc,
            clock,
            config: config.clone(),
        }
    }

    /// The flight software's view of the drivers for one cycle.
    pub fn devices(&mut self) -> Devices<'_> {
        Devices {
            clock: &self.clock,
            pressure: &mut self.pressure,
            imu: &mut self.imu,
            mass: &mut self.mass,
            pump: &mut self.pump,
            leak: &mut self.leak,
            battery: &mut self.battery,
        }
    }

    /// The device file it was built from.
    pub fn config(&self) -> &DeviceConfig {
        &self.config
    }
}

/// How a check came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Working.
    Ok,
    /// Works, but look at it (does not block arming).
    Warning,
    /// Missing or faulty: arming refused.
    Fault,
}

/// One device's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Which device.
    pub device: Device,
    /// Outcome.
    pub status: Status,
    /// What was found, in words.
    pub detail: String,
}

/// The self-test's result: one or more checks per device.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SelfTestReport {
    /// Every check, in test order.
    pub checks: Vec<Check>,
}

impl SelfTestReport {
    fn push(&mut self, device: Device, status: Status, detail: impl Into<String>) {
        self.checks.push(Check {
            device,
            status,
            detail: detail.into(),
        });
    }

    /// True when no check is a fault.
    pub fn arming_allowed(&self) -> bool {
        self.checks.iter().all(|c| c.status != Status::Fault)
    }

    /// The devices with a fault, each once, in test order.
    pub fn faulty_devices(&self) -> Vec<Device> {
        let mut d: Vec<Device> = Vec::new();
        for c in self.checks.iter().filter(|c| c.status == Status::Fault) {
            if !d.contains(&c.device) {
                d.push(c.device);
            }
        }
        d
    }

    /// The faulty devices' names, comma-separated, for messages.
    pub fn faulty_list(&self) -> String {
        let names: Vec<&str> = self.faulty_devices().iter().map(|d| d.name()).collect();
        names.join(", ")
    }

    /// The check of `device` with the worst status.
    pub fn worst(&self, device: Device) -> Option<&Check> {
        let rank = |s: Status| match s {
            Status::Ok => 0,
            Status::Warning => 1,
            Status::Fault => 2,
        };
        self.checks
            .iter()
            .filter(|c| c.device == device)
            .max_by_key(|c| rank(c.status))
    }
}

impl fmt::Display for SelfTestReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.checks {
            let tag = match c.status {
                Status::Ok => "ok   ",
                Status::Warning => "WARN ",
                Status::Fault => "FAULT",
            };
            writeln!(f, "{tag} {:<8} {}", c.device, c.detail)?;
        }
        if self.arming_allowed() {
            write!(f, "arming allowed")
        } else {
            write!(f, "arming refused: {}", self.faulty_list())
        }
    }
}

/// Plausible surface pressure (Pa): weather spans about 870–1085 hPa, and arming happens at
/// the surface or in a shallow tank (< 2 m). Outside this the sensor or its calibration is
/// wrong, whatever the datasheet range allows.
pub const SURFACE_PA: (f64, f64) = (85_000.0, 125_000.0);
/// Gravity magnitude at rest (m/s²): 9.81 ± 0.8 allows sensor offset and a rocking deck.
pub const GRAVITY_M_S2: (f64, f64) = (9.0, 10.6);
/// Angular rate at rest (rad/s): more than 30 °/s on the bench is a broken gyro.
pub const REST_RATE_RAD_S: f64 = 0.52;

/// Check every device once and say whether arming is allowed. Initialises the MS5837 (reset,
/// PROM and CRC) and the IMU (WHO_AM_I, configuration), takes one blocking measurement of
/// each (up to ~40 ms, start-up only), commands the mass to its current position (or
/// mid-stroke without feedback), stops the pump and reads its end stops, samples the leak
/// probe through its debounce and reads the battery.
pub fn selftest<I2C, PWM, OUT, IN, C>(
    hw: &mut Hardware<I2C, PWM, OUT, IN, C>,
    delay: &mut impl DelayNs,
) -> SelfTestReport
where
    I2C: I2c,
    PWM: SetDutyCycle,
    OUT: OutputPin,
    IN: InputPin,
    C: Clock + Clone,
{
    let mut r = SelfTestReport::default();
    let cfg = hw.config.clone();

    // Pressure: PROM with CRC, then one plausible measurement.
    let sensor = &mut hw.pressure.sensor;
    let name = sensor.model().name();
    match sensor.init(delay) {
        Err(e) => r.push(Device::Pressure, Status::Fault, e.to_string()),
        Ok(prom) => {
            r.push(
                Device::Pressure,
                Status::Ok,
                format!("{name} at 0x{:02X}: PROM CRC ok", ms5837::ADDRESS),
            );
            if let Some(m) = Model::from_prom_version(prom.words[0])
                && m != sensor.model()
            {
                r.push(
                    Device::Pressure,
                    Status::Warning,
                    format!(
                        "device file says {name} but the PROM version says {}",
                        m.name()
                    ),
                );
            }
            match sensor.measure_blocking(delay, hw.clock.now_s()) {
                Err(e) => r.push(Device::Pressure, Status::Fault, e.to_string()),
                Ok(s) if !(SURFACE_PA.0..=SURFACE_PA.1).contains(&s.pressure_pa) => r.push(
                    Device::Pressure,
                    Status::Fault,
                    format!(
                        "{name}: {:.1} hPa is not a surface pressure ({:.0}–{:.0} hPa expected before arming)",
                        s.pressure_pa / 100.0,
                        SURFACE_PA.0 / 100.0,
                        SURFACE_PA.1 / 100.0
                    ),
                ),
                Ok(s) => r.push(
                    Device::Pressure,
                    Status::Ok,
                    format!("{name}: {:.1} hPa, {:.2} °C", s.pressure_pa / 100.0, s.temperature_c),
                ),
            }
        }
    }

    // IMU: identity, then gravity and rest.
    match hw.imu.init(delay) {
        Err(e) => r.push(Device::Imu, Status::Fault, e.to_string()),
        Ok(()) => {
            r.push(
                Device::Imu,
                Status::Ok,
                format!("LSM6DSOX at 0x{:02X}: WHO_AM_I ok", hw.imu.address()),
            );
            match hw.imu.read_body() {
                Err(e) => r.push(Device::Imu, Status::Fault, e.to_string()),
                Ok(s) => {
                    let g = s.accel_m_s2.iter().map(|a| a * a).sum::<f64>().sqrt();
                    let w = s.gyro_rad_s.iter().map(|a| a * a).sum::<f64>().sqrt();
                    if !(GRAVITY_M_S2.0..=GRAVITY_M_S2.1).contains(&g) {
                        r.push(
                            Device::Imu,
                            Status::Fault,
                            format!(
                                "accelerometer reads |a| = {g:.2} m/s² at rest, expected {}–{} (gravity)",
                                GRAVITY_M_S2.0, GRAVITY_M_S2.1
                            ),
                        );
                    } else if w > REST_RATE_RAD_S {
                        r.push(
                            Device::Imu,
                            Status::Fault,
                            format!("gyro reads {:.1} °/s at rest", w.to_degrees()),
                        );
                    } else {
                        r.push(
                            Device::Imu,
                            Status::Ok,
                            format!("|a| = {g:.2} m/s², |ω| = {:.2} °/s", w.to_degrees()),
                        );
                    }
                }
            }
        }
    }

    // ADC (battery and potentiometer): one blocking scan.
    let adc_result = hw.adc.borrow_mut().measure_all_blocking(delay);
    if let Err(e) = &adc_result {
        r.push(Device::Battery, Status::Fault, e.to_string());
    } else {
        match hw.battery.latest_v() {
            Err(e) => r.push(Device::Battery, Status::Fault, e.to_string()),
            Ok(v) if v < cfg.battery.min_voltage_v => r.push(
                Device::Battery,
                Status::Fault,
                format!(
                    "{v:.2} V is below the {:.2} V arming minimum",
                    cfg.battery.min_voltage_v
                ),
            ),
            Ok(v) if v > cfg.battery.max_voltage_v => r.push(
                Device::Battery,
                Status::Fault,
                format!(
                    "{v:.2} V is above {:.2} V: divider ratio or wiring wrong",
                    cfg.battery.max_voltage_v
                ),
            ),
            Ok(v) => r.push(Device::Battery, Status::Ok, format!("{v:.2} V")),
        }
    }

    // Mass: feedback (if fitted) and a PWM write that does not move it.
    let target = match (&adc_result, hw.mass.measured_m()) {
        (_, Ok(None)) => {
            r.push(
                Device::Mass,
                Status::Ok,
                "no position feedback fitted: commanding mid-stroke",
            );
            Some(0.5 * cfg.mass.calibration.stroke_m)
        }
        (Ok(()), Ok(Some(x))) => {
            r.push(
                Device::Mass,
                Status::Ok,
                format!("potentiometer reads r_m = {:.2} cm", x * 100.0),
            );
            Some(x)
        }
        (Err(e), Ok(Some(_))) => {
            r.push(
                Device::Mass,
                Status::Fault,
                format!("position feedback unavailable: {e}"),
            );
            None
        }
        (_, Err(e)) => {
            r.push(Device::Mass, Status::Fault, e.to_string());
            None
        }
    };
    // Without a trustworthy position, hold mid-stroke rather than not testing the output.
    let target = target.unwrap_or(0.5 * cfg.mass.calibration.stroke_m);
    match hw.mass.command_position(target) {
        Ok(()) => r.push(
            Device::Mass,
            Status::Ok,
            format!("PWM output written ({:.2} cm)", target * 100.0),
        ),
        Err(e) => r.push(Device::Mass, Status::Fault, e.to_string()),
    }

    // Pump: outputs writable (stop), end stops consistent, volume referenced.
    match hw.pump.stop() {
        Ok(()) => r.push(Device::Pump, Status::Ok, "stopped (enable output written)"),
        Err(e) => r.push(Device::Pump, Status::Fault, e.to_string()),
    }
    match hw.pump.end_stops() {
        Err(e) => r.push(Device::Pump, Status::Fault, e.to_string()),
        Ok(s) if s.full == Some(true) && s.empty == Some(true) => r.push(
            Device::Pump,
            Status::Fault,
            "both end stops read closed: a bladder cannot be full and empty (wiring or polarity)",
        ),
        Ok(s) => {
            use sepiida_fsw::hal::BallastPump;
            match hw.pump.volume() {
                Err(e) => r.push(Device::Pump, Status::Fault, e.to_string()),
                Ok(v) if hw.pump.referenced() => r.push(
                    Device::Pump,
                    Status::Ok,
                    format!("bladder at an end stop: {:.0} cm³", v * 1e6),
                ),
                Ok(v) => r.push(
                    Device::Pump,
                    Status::Warning,
                    format!(
                        "no end stop closed{}: bladder volume assumed {:.0} cm³ until one closes",
                        if s.full.is_none() && s.empty.is_none() {
                            " (none fitted)"
                        } else {
                            ""
                        },
                        v * 1e6
                    ),
                ),
            }
        }
    }

    // Leak: sample through the whole debounce; wet at any point after it is a fault.
    let mut wet = None;
    for _ in 0..hw.leak.samples() {
        match hw.leak.leak() {
            Ok(w) => wet = Some(w),
            Err(e) => {
                r.push(Device::Leak, Status::Fault, e.to_string());
                wet = None;
                break;
            }
        }
    }
    match wet {
        Some(true) => r.push(
            Device::Leak,
            Status::Fault,
            format!("probe wet ({} consecutive reads high)", hw.leak.samples()),
        ),
        Some(false) => r.push(Device::Leak, Status::Ok, "dry"),
        None => {}
    }

    r
}
