//! `--hardware FILE`: from the device file to a vehicle that may arm, or a refusal that
//! names why.
//!
//! Load the device file → check it agrees with the vehicle file on eq. 29 → open the buses
//! → start-up self-test → report → arm or refuse. [`preflight`] is generic over the drivers'
//! buses, so the tests below run it on scripted embedded-hal-mock buses exactly as the
//! binary runs it on `/dev/i2c-1` and the GPIO character device.

use std::path::Path;

use anyhow::anyhow;
use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::i2c::I2c;
use embedded_hal::pwm::SetDutyCycle;
use sepiida_drivers::{DeviceConfig, Hardware, SelfTestReport, selftest};
use sepiida_fsw::hal::Clock;
use sepiida_model::Vehicle;

use crate::failure::{Classify, Failure};

/// Relative tolerance of the eq. 29 comparison: both files write the same decimal numbers,
/// so anything but rounding is a real disagreement.
const EQ29_TOLERANCE: f64 = 1e-9;

/// The device file, read and validated (its errors name the file and the key).
pub fn load_device_file(path: &Path) -> Result<DeviceConfig, Failure> {
    // The library's message starts with the path it was given.
    DeviceConfig::load(path)
        .map_err(|e| anyhow!("device file {e}"))
        .bad_input()
}

/// The flight software commands the mass in metres from the vehicle file and the driver turns
/// metres into a pulse from the device file: both must hold the same eq. 29
/// (r_m = PWM·stroke/pwm_max), or every commanded position lands somewhere else.
pub fn check_eq29(
    vehicle: &Vehicle,
    vehicle_origin: &str,
    cfg: &DeviceConfig,
) -> anyhow::Result<()> {
    let v = &vehicle.movable;
    let d = &cfg.mass.calibration;
    let same = |a: f64, b: f64| (a - b).abs() <= EQ29_TOLERANCE * a.abs().max(b.abs());
    if same(v.stroke_m, d.stroke_m) && same(v.pwm_max, d.pwm_full_stroke) {
        return Ok(());
    }
    Err(anyhow!(
        "the vehicle file and the device file disagree on eq. 29 (r_m = PWM·stroke/pwm_max): \
         vehicle file {vehicle_origin} has movable_mass.stroke_cm = {} and pwm_max = {}, \
         device file {} has mass.stroke_cm = {} and mass.pwm_full_stroke = {}; make them the \
         same before flying",
        v.stroke_m * 100.0,
        v.pwm_max,
        cfg.source,
        d.stroke_m * 100.0,
        d.pwm_full_stroke
    ))
}

/// The opened hardware after its self-test.
pub struct Preflight<H> {
    pub hardware: H,
    pub report: SelfTestReport,
    /// The report as printed at start.
    pub text: String,
}

impl<H> Preflight<H> {
    /// Why arming is refused, device by device (`pressure: …; leak: probe wet`), or None
    /// when the vehicle may arm.
    pub fn refusal(&self) -> Option<String> {
        if self.report.arming_allowed() {
            return None;
        }
        let why: Vec<String> = self
            .report
            .faulty_devices()
            .into_iter()
            .map(|device| {
                let detail = self.report.worst(device).map_or("", |c| c.detail.as_str());
                format!("{device}: {detail}")
            })
            .collect();
        Some(why.join("; "))
    }
}

/// The drivers after their self-test.
pub type Checked<I2C, PWM, OUT, IN, C> = Preflight<Hardware<I2C, PWM, OUT, IN, C>>;

/// Load the device file, check it against the vehicle, open the hardware with `open` and
/// self-test it. A bad device file or an eq. 29 mismatch is refused before anything is
/// opened; `open`'s error is returned as it is (it names the bus or path), as a run failure.
pub fn preflight<I2C, PWM, OUT, IN, C>(
    device_file: &Path,
    vehicle: &Vehicle,
    vehicle_origin: &str,
    open: impl FnOnce(&DeviceConfig) -> anyhow::Result<Hardware<I2C, PWM, OUT, IN, C>>,
    delay: &mut impl DelayNs,
) -> Result<Checked<I2C, PWM, OUT, IN, C>, Failure>
where
    I2C: I2c,
    PWM: SetDutyCycle,
    OUT: OutputPin,
    IN: InputPin,
    C: Clock + Clone,
{
    let cfg = load_device_file(device_file)?;
    check_eq29(vehicle, vehicle_origin, &cfg).bad_input()?;
    // A bus that cannot be opened is not the files' fault and may be there on the next try
    // (udev, a driver still loading): a run failure, which the service restarts.
    let mut hardware = open(&cfg).run_failed()?;
    let report = selftest(&mut hardware, delay);
    let text = format!("self-test ({}):\n{report}\n", device_file.display());
    Ok(Preflight {
        hardware,
        report,
        text,
    })
}

/// The paths the device file names that this machine lacks, for an error that lists them
/// all at once instead of one per attempt.
pub fn missing_paths(cfg: &DeviceConfig) -> Vec<String> {
    let pwm = format!("/sys/class/pwm/pwmchip{}", cfg.mass.pwm_chip);
    [
        (cfg.i2c_bus.as_str(), "I2C bus"),
        (cfg.gpio_chip.as_str(), "GPIO chip"),
        (pwm.as_str(), "PWM chip"),
    ]
    .into_iter()
    .filter(|(p, _)| !Path::new(p).exists())
    .map(|(p, what)| format!("{p} ({what})"))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use embedded_hal_mock::eh1::delay::NoopDelay;
    use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as G};
    use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as T};
    use embedded_hal_mock::eh1::pwm::{Mock as Pwm, Transaction as P};
    use sepiida_drivers::Buses;
    use sepiida_fsw::Device;
    use sepiida_model::PAPER_VEHICLE_TOML;

    const NACK: ErrorKind = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);

    fn device_file() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../hardware/sepiida-pi2.toml")
    }

    #[derive(Clone)]
    struct Zero;
    impl Clock for Zero {
        fn now_s(&self) -> f64 {
            0.0
        }
    }

    /// The buses of a vehicle whose I2C devices are all missing (no acknowledge) and whose
    /// leak probe reads wet; the PWM and the pump outputs answer.
    struct Mocks {
        i2c: [I2cMock; 3],
        pwm: Pwm,
        pins: [Pin; 5],
    }

    impl Mocks {
        fn new() -> Self {
            Self {
                i2c: [
                    I2cMock::new(&[T::write(0x76, vec![0x1E]).with_error(NACK)]),
                    I2cMock::new(&[T::write_read(0x6A, vec![0x0F], vec![0]).with_error(NACK)]),
                    I2cMock::new(&[T::write(0x48, vec![0x01, 0xC3, 0xE3]).with_error(NACK)]),
                ],
                pwm: Pwm::new(&[P::max_duty_cycle(20_000), P::set_duty_cycle(1500)]),
                pins: [
                    Pin::new(&[G::set(State::Low)]),
                    Pin::new(&[]),
                    Pin::new(&vec![G::get(State::High); 2]),
                    Pin::new(&vec![G::get(State::High); 2]),
                    Pin::new(&vec![G::get(State::High); 3]),
                ],
            }
        }

        fn buses(&self) -> Buses<I2cMock, Pwm, Pin, Pin> {
            Buses {
                pressure_i2c: self.i2c[0].clone(),
                imu_i2c: self.i2c[1].clone(),
                adc_i2c: self.i2c[2].clone(),
                mass_pwm: self.pwm.clone(),
                pump_enable: self.pins[0].clone(),
                pump_direction: self.pins[1].clone(),
                pump_full_stop: Some(self.pins[2].clone()),
                pump_empty_stop: Some(self.pins[3].clone()),
                leak: self.pins[4].clone(),
            }
        }

        fn done(&mut self) {
            self.i2c.iter_mut().for_each(|m| m.done());
            self.pwm.done();
            self.pins.iter_mut().for_each(|m| m.done());
        }
    }

    #[test]
    fn the_self_test_names_each_missing_or_faulty_device_and_refuses_to_arm() {
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let mut mocks = Mocks::new();
        let buses = mocks.buses();
        let pf = preflight(
            &device_file(),
            &vehicle,
            "built-in",
            |cfg| Ok(Hardware::new(cfg, buses, Zero)),
            &mut NoopDelay,
        )
        .unwrap_or_else(|e| panic!("{:#}", e));
        mocks.done();

        assert_eq!(
            pf.report.faulty_devices(),
            [
                Device::Pressure,
                Device::Imu,
                Device::Battery,
                Device::Mass,
                Device::Leak
            ]
        );
        let t = &pf.text;
        assert!(t.contains("sepiida-pi2.toml"), "{t}");
        for line in [
            "FAULT pressure MS5837-30BA at 0x76: no acknowledge",
            "FAULT imu",
            "FAULT battery",
            "FAULT mass     mass: bad data (ADS1115 AIN1: no conversion yet)",
            "FAULT leak     probe wet",
            "arming refused: pressure, imu, battery, mass, leak",
        ] {
            assert!(t.contains(line), "`{line}` missing from:\n{t}");
        }
        let refusal = pf.refusal().expect("arming refused");
        assert!(refusal.starts_with("pressure: "), "{refusal}");
        for device in ["; imu: ", "; battery: ", "; mass: ", "; leak: probe wet"] {
            assert!(
                refusal.contains(device),
                "`{device}` missing from {refusal}"
            );
        }
    }

    #[test]
    fn an_eq29_mismatch_is_refused_before_any_bus_is_opened_naming_both_values() {
        let text = PAPER_VEHICLE_TOML
            .replace("stroke_cm = 10.16", "stroke_cm = 9.5")
            .replace("end_stop_cm = 10.16", "end_stop_cm = 9.5");
        assert_ne!(
            text, PAPER_VEHICLE_TOML,
            "the paper vehicle names its stroke"
        );
        let vehicle = Vehicle::from_toml_str(&text).unwrap();
        let e = preflight::<I2cMock, Pwm, Pin, Pin, Zero>(
            &device_file(),
            &vehicle,
            "short.toml",
            |_| panic!("nothing may be opened"),
            &mut NoopDelay,
        )
        .err()
        .expect("refused");
        assert!(matches!(e, Failure::BadInput(_)));
        let m = format!("{:#}", e);
        assert!(m.contains("disagree on eq. 29"), "{m}");
        assert!(
            m.contains("short.toml has movable_mass.stroke_cm = 9.5"),
            "{m}"
        );
        assert!(m.contains("mass.stroke_cm = 10.16"), "{m}");
        assert!(m.contains("pwm_full_stroke = 22"), "{m}");
    }

    #[test]
    fn a_bad_device_file_names_the_file_and_the_key() {
        let dir = std::env::temp_dir().join(format!("sepiida-fly-pre-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        let text = std::fs::read_to_string(device_file())
            .unwrap()
            .replace("osr = 4096", "osr = 1000");
        std::fs::write(&path, text).unwrap();
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let e = preflight::<I2cMock, Pwm, Pin, Pin, Zero>(
            &path,
            &vehicle,
            "v",
            |_| panic!("nothing may be opened"),
            &mut NoopDelay,
        )
        .err()
        .expect("refused");
        let m = format!("{:#}", e);
        assert!(m.contains(&path.display().to_string()), "{m}");
        assert!(m.contains("pressure.osr"), "{m}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
