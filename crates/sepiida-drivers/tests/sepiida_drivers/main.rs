//! Integration tests of `sepiida-drivers`, one binary (`tests/sepiida_drivers/`), one module
//! per concern.

mod imu_startup;
#[cfg(feature = "linux")]
mod pwm_udev;
mod selftest_mocked;
