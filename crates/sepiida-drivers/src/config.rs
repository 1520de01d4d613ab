// Over 800 lines on purpose: one job, reading a device file into `DeviceConfig` (the keys as
// written and their checks, a block per device); 130 of the lines are its tests.
//! The device file (`hardware/*.toml`): which bus, address, pin and calibration each device
//! uses, validated into a [`DeviceConfig`].
//!
//! The file uses the units a person measures on the bench (cm, cm³, µs, V); [`DeviceConfig`]
//! holds SI. Every key is required except the optional hardware (end stops, potentiometer):
//! a vehicle whose device file silently fell back to a default is a vehicle nobody wired.
//! Unknown keys are errors (a typo would otherwise be a silently ignored setting).

use crate::lsm6dsox::{AxisMap, ImuSettings, Mounting};
use crate::mass::{MassCalibration, PotCalibration};
use crate::ms5837::{Model, Osr};
use crate::pump::PumpCalibration;
use sepiida_model::validate::{self, Invalid};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

/// Why a device file could not become a [`DeviceConfig`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: {message}")]
    Io {
        /// The path.
        file: String,
        /// What the OS said.
        message: String,
    },
    /// Not TOML, a key missing, unknown (a typo) or of the wrong type: the parser's message,
    /// with line and column.
    #[error("{file}: {parse}")]
    Parse {
        /// The path.
        file: String,
        /// The parser's error (in this message, so not also a `source`).
        parse: toml::de::Error,
    },
    /// A value parsed but is not allowed (the key is dotted, e.g. `pressure.osr`).
    #[error("{file}: {invalid}")]
    Invalid {
        /// The path.
        file: String,
        /// The key, the value and what is allowed (boxed: the error stays small).
        invalid: Box<Invalid>,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeviceFile {
    i2c: I2cSection,
    gpio: GpioSection,
    pressure: PressureSection,
    imu: ImuSection,
    adc: AdcSection,
    mass: MassSection,
    pump: PumpSection,
    leak: LeakSection,
    battery: BatterySection,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct I2cSection {
    bus: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GpioSection {
    chip: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PressureSection {
    model: Model,
    address: u8,
    osr: u32,
    temperature_every: u32,
    max_age_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ImuSection {
    #[allow(dead_code)] // one variant: the key says which IMU, serde refuses another
    model: ImuModel,
    address: u8,
    accel_range_g: u32,
    gyro_range_dps: u32,
    odr_hz: u32,
    body_x: String,
    body_z: String,
}

/// The IMUs this crate drives.
#[derive(Deserialize)]
enum ImuModel {
    #[serde(rename = "lsm6dsox")]
    Lsm6dsox,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AdcSection {
    address: u8,
    full_scale_v: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MassSection {
    pwm_chip: u32,
    pwm_channel: u32,
    frequency_hz: f64,
    pulse_min_us: f64,
    pulse_max_us: f64,
    pwm_full_stroke: f64,
    stroke_cm: f64,
    min_cm: f64,
    max_cm: f64,
    feedback: Option<FeedbackSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FeedbackSection {
    adc_channel: u8,
    volts_aft: f64,
    volts_fwd: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PumpSection {
    enable_pin: u32,
    direction_pin: u32,
    fill_level: String,
    fill_flow_cm3_s: f64,
    drain_flow_cm3_s: f64,
    capacity_cm3: f64,
    deadband_cm3: f64,
    start_volume_cm3: f64,
    full_stop_pin: Option<u32>,
    empty_stop_pin: Option<u32>,
    end_stop_active: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LeakSection {
    pin: u32,
    debounce_samples: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BatterySection {
    adc_channel: u8,
    divider_ratio: f64,
    min_voltage_v: f64,
    max_voltage_v: f64,
}

/// The pressure sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureConfig {
    /// 30BA or 02BA.
    pub model: Model,
    /// Oversampling.
    pub osr: Osr,
    /// One temperature conversion per this many pressure conversions.
    pub temperature_every: u32,
    /// A sample older than this is a fault (s).
    pub max_age_s: f64,
}

/// The IMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuConfig {
    /// I2C address.
    pub address: u8,
    /// Ranges, rate and mounting.
    pub settings: ImuSettings,
}

/// The ADC.
#[derive(Debug, Clone, PartialEq)]
pub struct AdcConfig {
    /// I2C address.
    pub address: u8,
    /// Full-scale range (V).
    pub full_scale_v: f64,
}

/// The movable mass.
#[derive(Debug, Clone, PartialEq)]
pub struct MassConfig {
    /// sysfs pwmchip number.
    pub pwm_chip: u32,
    /// Channel on that chip.
    pub pwm_channel: u32,
    /// eq. 29 and the pulse range.
    pub calibration: MassCalibration,
    /// Potentiometer, if fitted.
    pub feedback: Option<PotCalibration>,
}

/// The ballast pump.
#[derive(Debug, Clone, PartialEq)]
pub struct PumpConfig {
    /// Enable output (BCM GPIO).
    pub enable_pin: u32,
    /// Direction output.
    pub direction_pin: u32,
    /// Full end stop input, if fitted.
    pub full_stop_pin: Option<u32>,
    /// Empty end stop input, if fitted.
    pub empty_stop_pin: Option<u32>,
    /// Flows, capacity, polarities.
    pub calibration: PumpCalibration,
}

/// The leak probe.
#[derive(Debug, Clone, PartialEq)]
pub struct LeakConfig {
    /// Input (BCM GPIO).
    pub pin: u32,
    /// Agreeing reads to change state.
    pub debounce_samples: u32,
}

/// The battery monitor.
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryConfig {
    /// ADC channel.
    pub adc_channel: u8,
    /// Pack volts per ADC volt.
    pub divider_ratio: f64,
    /// Below this, arming is refused (V).
    pub min_voltage_v: f64,
    /// Above this the reading is implausible (wrong divider) (V).
    pub max_voltage_v: f64,
}

/// A validated device file.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceConfig {
    /// Where it came from (for messages).
    pub source: String,
    /// I2C bus device (all I2C parts share it).
    pub i2c_bus: String,
    /// GPIO character device.
    pub gpio_chip: String,
    /// Depth sensor.
    pub pressure: PressureConfig,
    /// IMU.
    pub imu: ImuConfig,
    /// ADC.
    pub adc: AdcConfig,
    /// Movable mass.
    pub mass: MassConfig,
    /// Ballast pump.
    pub pump: PumpConfig,
    /// Leak probe.
    pub leak: LeakConfig,
    /// Battery.
    pub battery: BatteryConfig,
}

/// The Raspberry Pi's user GPIOs on the 40-pin header (BCM numbering).
const MAX_GPIO: u32 = 27;
/// GPIO 2/3 are I2C1 SDA/SCL.
const I2C_PINS: [u32; 2] = [2, 3];

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: &'static str, value: impl ToString, allowed: impl ToString) -> ConfigError {
        self.wrap(Invalid::new(key, value.to_string(), allowed.to_string()))
    }

    fn wrap(&self, invalid: Invalid) -> ConfigError {
        ConfigError::Invalid {
            file: self.file.to_string(),
            invalid: Box::new(invalid),
        }
    }

    fn range(
        &self,
        key: &'static str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, ConfigError> {
        validate::within(key, v, lo, hi, unit).map_err(|e| self.wrap(e))
    }

    fn positive(&self, key: &'static str, v: f64, hi: f64, unit: &str) -> Result<f64, ConfigError> {
        validate::positive(key, v, hi, unit).map_err(|e| self.wrap(e))
    }

    fn pin(&self, key: &'static str, p: u32) -> Result<u32, ConfigError> {
        if p > MAX_GPIO || I2C_PINS.contains(&p) {
            return Err(self.err(key, p, "BCM GPIO 0 to 27, not 2 or 3 (I2C1)"));
        }
        Ok(p)
    }

    fn level(&self, key: &'static str, s: &str) -> Result<bool, ConfigError> {
        match s {
            "high" => Ok(true),
            "low" => Ok(false),
            _ => Err(self.err(key, format!("{s:?}"), "\"high\" or \"low\"")),
        }
    }
}

impl DeviceConfig {
    /// Read and validate a device file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// Validate device-file text; `file` names it in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ConfigError> {
        let f: DeviceFile = toml::from_str(text).map_err(|parse| ConfigError::Parse {
            file: file.to_string(),
            parse,
        })?;
        let c = Checker { file };

        let pressure = {
            let p = &f.pressure;
            let model = p.model;
            if p.address != crate::ms5837::ADDRESS {
                return Err(c.err(
                    "pressure.address",
                    format!("0x{:02X}", p.address),
                    "0x76 (the MS5837's fixed address)",
                ));
            }
            let osr = Osr::from_ratio(p.osr).ok_or_else(|| {
                c.err(
                    "pressure.osr",
                    p.osr,
                    "256, 512, 1024, 2048, 4096, or 8192 on the 02BA",
                )
            })?;
            // The current MS5837-30BA datasheet lists OSR 256 to 4096 only (8192 appeared in
            // an older revision); the 02BA's lists 8192. An unlisted command is a gamble.
            if model == Model::Ba30 && osr == Osr::Osr8192 {
                return Err(c.err(
                    "pressure.osr",
                    p.osr,
                    "256 to 4096 on the 30BA (its datasheet lists no OSR 8192)",
                ));
            }
            if !(1..=100).contains(&p.temperature_every) {
                return Err(c.err(
                    "pressure.temperature_every",
                    p.temperature_every,
                    "1 to 100",
                ));
            }
            PressureConfig {
                model,
                osr,
                temperature_every: p.temperature_every,
                max_age_s: c.range("pressure.max_age_s", p.max_age_s, 0.05, 5.0, "s")?,
            }
        };

        let imu = {
            let i = &f.imu;
            if !matches!(i.address, 0x6A | 0x6B) {
                return Err(c.err(
                    "imu.address",
                    format!("0x{:02X}", i.address),
                    "0x6A (SDO low) or 0x6B (SDO high)",
                ));
            }
            if ImuSettings::accel_code(i.accel_range_g).is_none() {
                return Err(c.err("imu.accel_range_g", i.accel_range_g, "2, 4, 8 or 16"));
            }
            if ImuSettings::gyro_code(i.gyro_range_dps).is_none() {
                return Err(c.err(
                    "imu.gyro_range_dps",
                    i.gyro_range_dps,
                    "125, 250, 500, 1000 or 2000",
                ));
            }
            if ImuSettings::odr_code(i.odr_hz).is_none() {
                return Err(c.err(
                    "imu.odr_hz",
                    i.odr_hz,
                    "52, 104, 208, 416 or 833 (at least the 50 Hz loop)",
                ));
            }
            let axis = |key, s: &str| {
                AxisMap::parse(s).ok_or_else(|| {
                    c.err(
                        key,
                        format!("{s:?}"),
                        "\"+x\", \"-x\", \"+y\", \"-y\", \"+z\" or \"-z\"",
                    )
                })
            };
            let (x, z) = (
                axis("imu.body_x", &i.body_x)?,
                axis("imu.body_z", &i.body_z)?,
            );
            let mounting = Mounting::new(x, z).ok_or_else(|| {
                c.err(
                    "imu.body_z",
                    format!("{:?}", i.body_z),
                    format!("a sensor axis other than body_x's ({:?})", i.body_x),
                )
            })?;
            ImuConfig {
                address: i.address,
                settings: ImuSettings {
                    accel_range_g: i.accel_range_g,
                    gyro_range_dps: i.gyro_range_dps,
                    odr_hz: i.odr_hz,
                    mounting,
                },
            }
        };

        let adc = {
            let a = &f.adc;
            if !(0x48..=0x4B).contains(&a.address) {
                return Err(c.err(
                    "adc.address",
                    format!("0x{:02X}", a.address),
                    "0x48 to 0x4B (ADDR pin)",
                ));
            }
            if !crate::analog::FULL_SCALES_V.contains(&a.full_scale_v) {
                return Err(c.err(
                    "adc.full_scale_v",
                    a.full_scale_v,
                    "6.144, 4.096, 2.048, 1.024, 0.512 or 0.256",
                ));
            }
            AdcConfig {
                address: a.address,
                full_scale_v: a.full_scale_v,
            }
        };

        let battery = {
            let b = &f.battery;
            if b.adc_channel > 3 {
                return Err(c.err("battery.adc_channel", b.adc_channel, "0 to 3"));
            }
            let min = c.positive("battery.min_voltage_v", b.min_voltage_v, 60.0, "V")?;
            let max = c.range(
                "battery.max_voltage_v",
                b.max_voltage_v,
                min,
                60.0,
                "V (at least min_voltage_v)",
            )?;
            let ratio = c.range("battery.divider_ratio", b.divider_ratio, 1.0, 100.0, "")?;
            if max / ratio > adc.full_scale_v {
                return Err(c.err(
                    "battery.divider_ratio",
                    ratio,
                    format!(
                        "at least {:.3}, so that max_voltage_v stays inside the ADC's ±{} V",
                        max / adc.full_scale_v,
                        adc.full_scale_v
                    ),
                ));
            }
            BatteryConfig {
                adc_channel: b.adc_channel,
                divider_ratio: ratio,
                min_voltage_v: min,
                max_voltage_v: max,
            }
        };

        let mass = {
            let m = &f.mass;
            if m.pwm_channel > 1 {
                return Err(c.err(
                    "mass.pwm_channel",
                    m.pwm_channel,
                    "0 (GPIO12/18) or 1 (GPIO13/19): the Pi has two PWM channels",
                ));
            }
            if m.pwm_chip > 7 {
                return Err(c.err("mass.pwm_chip", m.pwm_chip, "0 to 7"));
            }
            let freq = c.range(
                "mass.frequency_hz",
                m.frequency_hz,
                40.0,
                400.0,
                "Hz (servo rates)",
            )?;
            let period_us = 1e6 / freq;
            let pmin = c.range("mass.pulse_min_us", m.pulse_min_us, 500.0, 2500.0, "µs")?;
            let pmax = c.range(
                "mass.pulse_max_us",
                m.pulse_max_us,
                pmin,
                2500.0_f64.min(period_us),
                "µs (above pulse_min_us, within one period)",
            )?;
            if pmax == pmin {
                return Err(c.err("mass.pulse_max_us", pmax, "more than pulse_min_us"));
            }
            let pwm_full = c.positive("mass.pwm_full_stroke", m.pwm_full_stroke, 1e6, "")?;
            let stroke = c.positive("mass.stroke_cm", m.stroke_cm, 50.0, "cm")?;
            let lo = c.range(
                "mass.min_cm",
                m.min_cm,
                0.0,
                stroke,
                "cm (inside the stroke)",
            )?;
            let hi = c.range(
                "mass.max_cm",
                m.max_cm,
                lo,
                stroke,
                "cm (above min_cm, inside the stroke)",
            )?;
            if hi == lo {
                return Err(c.err("mass.max_cm", hi, "more than min_cm"));
            }
            let feedback = match &m.feedback {
                None => None,
                Some(fb) => {
                    if fb.adc_channel > 3 || fb.adc_channel == battery.adc_channel {
                        return Err(c.err(
                            "mass.feedback.adc_channel",
                            fb.adc_channel,
                            format!("0 to 3, not the battery's {}", battery.adc_channel),
                        ));
                    }
                    let fs = adc.full_scale_v;
                    let aft = c.range(
                        "mass.feedback.volts_aft",
                        fb.volts_aft,
                        0.0,
                        fs,
                        "V (inside the ADC range)",
                    )?;
                    let fwd = c.range(
                        "mass.feedback.volts_fwd",
                        fb.volts_fwd,
                        0.0,
                        fs,
                        "V (inside the ADC range)",
                    )?;
                    if (fwd - aft).abs() < 0.1 {
                        return Err(c.err(
                            "mass.feedback.volts_fwd",
                            fwd,
                            "at least 0.1 V away from volts_aft",
                        ));
                    }
                    Some(PotCalibration {
                        channel: fb.adc_channel,
                        volts_aft: aft,
                        volts_fwd: fwd,
                    })
                }
            };
            MassConfig {
                pwm_chip: m.pwm_chip,
                pwm_channel: m.pwm_channel,
                calibration: MassCalibration {
                    pwm_full_stroke: pwm_full,
                    stroke_m: stroke / 100.0,
                    pulse_min_us: pmin,
                    pulse_max_us: pmax,
                    period_us,
                    limits_m: (lo / 100.0, hi / 100.0),
                },
                feedback,
            }
        };

        let pump = {
            let p = &f.pump;
            let cap = c.positive("pump.capacity_cm3", p.capacity_cm3, 100_000.0, "cm³")?;
            PumpConfig {
                enable_pin: c.pin("pump.enable_pin", p.enable_pin)?,
                direction_pin: c.pin("pump.direction_pin", p.direction_pin)?,
                full_stop_pin: p
                    .full_stop_pin
                    .map(|x| c.pin("pump.full_stop_pin", x))
                    .transpose()?,
                empty_stop_pin: p
                    .empty_stop_pin
                    .map(|x| c.pin("pump.empty_stop_pin", x))
                    .transpose()?,
                calibration: PumpCalibration {
                    fill_flow_m3_s: c.positive(
                        "pump.fill_flow_cm3_s",
                        p.fill_flow_cm3_s,
                        1000.0,
                        "cm³/s",
                    )? * 1e-6,
                    drain_flow_m3_s: c.positive(
                        "pump.drain_flow_cm3_s",
                        p.drain_flow_cm3_s,
                        1000.0,
                        "cm³/s",
                    )? * 1e-6,
                    capacity_m3: cap * 1e-6,
                    deadband_m3: c.range(
                        "pump.deadband_cm3",
                        p.deadband_cm3,
                        0.0,
                        cap / 10.0,
                        "cm³ (at most a tenth of the capacity)",
                    )? * 1e-6,
                    fill_is_high: c.level("pump.fill_level", &p.fill_level)?,
                    end_stop_active_high: c.level("pump.end_stop_active", &p.end_stop_active)?,
                    start_volume_m3: c.range(
                        "pump.start_volume_cm3",
                        p.start_volume_cm3,
                        0.0,
                        cap,
                        "cm³ (inside the capacity)",
                    )? * 1e-6,
                },
            }
        };

        let leak = LeakConfig {
            pin: c.pin("leak.pin", f.leak.pin)?,
            debounce_samples: if (1..=50).contains(&f.leak.debounce_samples) {
                f.leak.debounce_samples
            } else {
                return Err(c.err("leak.debounce_samples", f.leak.debounce_samples, "1 to 50"));
            },
        };

        // One pin, one job: two devices on a pin would drive an input or fight an output.
        let pins: [(&'static str, Option<u32>); 5] = [
            ("pump.enable_pin", Some(pump.enable_pin)),
            ("pump.direction_pin", Some(pump.direction_pin)),
            ("pump.full_stop_pin", pump.full_stop_pin),
            ("pump.empty_stop_pin", pump.empty_stop_pin),
            ("leak.pin", Some(leak.pin)),
        ];
        for (i, (key, pin)) in pins.iter().enumerate() {
            if let Some(p) = pin
                && let Some((other, _)) = pins[..i].iter().find(|(_, q)| *q == Some(*p))
            {
                return Err(c.err(key, p, format!("a pin not already used by `{other}`")));
            }
        }

        if f.i2c.bus.is_empty() {
            return Err(c.err("i2c.bus", "\"\"", "a device path such as \"/dev/i2c-1\""));
        }
        if f.gpio.chip.is_empty() {
            return Err(c.err(
                "gpio.chip",
                "\"\"",
                "a device path such as \"/dev/gpiochip0\"",
            ));
        }

        Ok(DeviceConfig {
            source: file.to_string(),
            i2c_bus: f.i2c.bus,
            gpio_chip: f.gpio.chip,
            pressure,
            imu,
            adc,
            mass,
            pump,
            leak,
            battery,
        })
    }

    /// The ADC channels in use: battery first, then the potentiometer if fitted.
    pub fn adc_channels(&self) -> Vec<u8> {
        let mut ch = vec![self.battery.adc_channel];
        if let Some(fb) = &self.mass.feedback {
            ch.push(fb.channel);
        }
        ch
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PI2: &str = include_str!("../../../hardware/sepiida-pi2.toml");

    #[test]
    fn the_shipped_device_file_is_valid_and_carries_eq_29() {
        let c = DeviceConfig::from_toml_str(PI2, "hardware/sepiida-pi2.toml").unwrap();
        assert_eq!(c.mass.calibration.pwm_full_stroke, 22.0);
        assert!((c.mass.calibration.stroke_m - 0.1016).abs() < 1e-12);
        assert!((c.pump.calibration.capacity_m3 - 1e-3).abs() < 1e-12);
        assert_eq!(c.pressure.model, Model::Ba30);
        // The 30BA's datasheet lists OSR up to 4096.
        assert_eq!(c.pressure.osr, Osr::Osr4096);
        // The driver promises to stay off the end stops: the soft limits are inside the
        // stroke, not on its ends.
        let (lo, hi) = c.mass.calibration.limits_m;
        let stroke = c.mass.calibration.stroke_m;
        assert!(lo >= 0.002 && hi <= stroke - 0.002, "{lo} {hi} of {stroke}");
    }

    fn with(key_line: &str, replacement: &str) -> String {
        assert!(PI2.contains(key_line), "{key_line}");
        PI2.replacen(key_line, replacement, 1)
    }

    #[test]
    fn bad_values_name_file_key_value_and_range() {
        let cases = [
            (
                "osr = 4096",
                "osr = 1000",
                "pressure.osr",
                "8192 on the 02BA",
            ),
            (
                "osr = 4096",
                "osr = 8192",
                "pressure.osr",
                "256 to 4096 on the 30BA",
            ),
            (
                "accel_range_g = 4",
                "accel_range_g = 3",
                "imu.accel_range_g",
                "16",
            ),
            (
                "body_z = \"-z\"",
                "body_z = \"+x\"",
                "imu.body_z",
                "other than",
            ),
            (
                "min_cm = 0.25",
                "min_cm = -1.0",
                "mass.min_cm",
                "inside the stroke",
            ),
            (
                "enable_pin = 23",
                "enable_pin = 17",
                "leak.pin",
                "pump.enable_pin",
            ),
            (
                "enable_pin = 23",
                "enable_pin = 3",
                "pump.enable_pin",
                "I2C1",
            ),
            (
                "debounce_samples = 3",
                "debounce_samples = 0",
                "leak.debounce_samples",
                "1 to 50",
            ),
            (
                "min_voltage_v = 13.2",
                "min_voltage_v = 0.0",
                "battery.min_voltage_v",
                "(0, 60] V",
            ),
        ];
        for (from, to, key, allowed) in cases {
            let e = DeviceConfig::from_toml_str(&with(from, to), "dev.toml").unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with("dev.toml: "), "{msg}");
            assert!(msg.contains(&format!("`{key}`")), "{key}: {msg}");
            assert!(msg.contains(allowed), "{key}: {msg}");
        }
    }

    #[test]
    fn an_unknown_sensor_model_is_refused_with_its_line_and_the_models() {
        let text = with("model = \"30BA\"", "model = \"30BAR\"");
        let e = DeviceConfig::from_toml_str(&text, "dev.toml").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ConfigError::Parse { .. }));
        assert!(msg.starts_with("dev.toml: "), "{msg}");
        assert!(msg.contains("line 14"), "{msg}");
        assert!(msg.contains("expected `30BA` or `02BA`"), "{msg}");
        let text = with("model = \"lsm6dsox\"", "model = \"mpu6050\"");
        let msg = DeviceConfig::from_toml_str(&text, "dev.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("expected `lsm6dsox`"), "{msg}");
    }

    #[test]
    fn typos_and_missing_keys_are_parse_errors_with_the_file() {
        let e = DeviceConfig::from_toml_str(&with("osr = 4096", "osrr = 4096"), "dev.toml")
            .unwrap_err();
        assert!(matches!(e, ConfigError::Parse { .. }));
        let msg = e.to_string();
        assert!(
            msg.starts_with("dev.toml: ") && msg.contains("osrr"),
            "{msg}"
        );
        let e =
            DeviceConfig::from_toml_str("[i2c]\nbus = \"/dev/i2c-1\"\n", "dev.toml").unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = DeviceConfig::load(Path::new("/nonexistent/pi.toml")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/pi.toml: "), "{e}");
    }
}
