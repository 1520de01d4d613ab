//! Drivers for the Sepiida glider's Raspberry Pi: the parts the vehicle carries, behind the
//! flight software's HAL traits ([`sepiida_fsw::hal`]), so the same flight software that
//! flies in simulation flies the vehicle.
//!
//! - [`ms5837`]: depth sensor (Bar30 / Bar02), our own driver, non-blocking at OSR 8192;
//! - [`lsm6dsox`]: IMU (no I2C clock stretching, unlike the BNO055 on the Pi);
//! - [`analog`]: ADS1115 ADC shared by the battery monitor and the actuator potentiometer;
//! - [`mass`]: movable-mass servo on PWM, scaled by the paper's eq. 29, limits in the driver;
//! - [`pump`]: ballast pump with end stops and a run-time × flow volume estimate;
//! - [`leak`]: debounced active-high leak probe;
//! - [`config`]: the device file (`hardware/*.toml`), validated;
//! - [`hardware`]: everything built from the device file, and the start-up [`selftest`];
//! - `linux` (feature `linux`): opening the Pi's buses, pins and PWM.
//!
//! Every driver is generic over embedded-hal 1.0 traits and tested against scripted bus
//! transactions. A self-test on mocked buses, with the MS5837 missing (NACK on 0x76):
//!
//! ```
//! use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
//! use embedded_hal_mock::eh1::{delay::NoopDelay, digital, i2c, pwm};
//! use sepiida_drivers::{Buses, DeviceConfig, Hardware, selftest};
//! use sepiida_fsw::hal::Clock;
//!
//! #[derive(Clone)]
//! struct Zero;
//! impl Clock for Zero { fn now_s(&self) -> f64 { 0.0 } }
//!
//! let text = include_str!("../../../hardware/sepiida-pi2.toml");
//! let cfg = DeviceConfig::from_toml_str(text, "sepiida-pi2.toml").unwrap();
//! let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
//! // Every I2C device is missing; the outputs and inputs answer.
//! let missing = |addr| i2c::Mock::new(&[i2c::Transaction::write(addr, vec![0x1E]).with_error(nack)]);
//! let buses = Buses {
//!     pressure_i2c: missing(0x76),
//!     imu_i2c: i2c::Mock::new(&[i2c::Transaction::write_read(0x6A, vec![0x0F], vec![0]).with_error(nack)]),
//!     adc_i2c: i2c::Mock::new(&[i2c::Transaction::write(0x48, vec![0x01, 0xC3, 0xE3]).with_error(nack)]),
//!     mass_pwm: pwm::Mock::new(&[pwm::Transaction::max_duty_cycle(20_000), pwm::Transaction::set_duty_cycle(1500)]),
//!     pump_enable: digital::Mock::new(&[digital::Transaction::set(digital::State::Low)]),
//!     pump_direction: digital::Mock::new(&[]),
//!     pump_full_stop: Some(digital::Mock::new(&vec![digital::Transaction::get(digital::State::High); 2])),
//!     pump_empty_stop: Some(digital::Mock::new(&vec![digital::Transaction::get(digital::State::High); 2])),
//!     leak: digital::Mock::new(&vec![digital::Transaction::get(digital::State::Low); 3]),
//! };
//! let mut hw = Hardware::new(&cfg, buses, Zero);
//! let report = selftest(&mut hw, &mut NoopDelay);
//! assert!(!report.arming_allowed());
//! use sepiida_fsw::Device;
//! assert_eq!(report.faulty_devices(), [Device::Pressure, Device::Imu, Device::Battery, Device::Mass]);
//! assert!(report.to_string().contains("MS5837-30BA at 0x76: no acknowledge"));
//! # std::mem::forget(hw); // the mocks' done() checks live in tests/
//! ```
#![warn(missing_docs)]

pub mod analog;
pub mod bus;
pub mod config;
pub mod hardware;
pub mod leak;
#[cfg(feature = "linux")]
pub mod linux;
pub mod lsm6dsox;
pub mod mass;
pub mod ms5837;
pub mod pump;

pub use config::{ConfigError, DeviceConfig};
pub use hardware::{Buses, Check, Hardware, SelfTestReport, Status, selftest};
