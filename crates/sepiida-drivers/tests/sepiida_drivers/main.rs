//! Integration tests of `sepiida-drivers`, one binary (`tests/sepiida_drivers/`), one module
//! per concern. (`selftest_mocked.rs` beside it predates this layout.)

mod imu_startup;
#[cfg(feature = "linux")]
mod pwm_udev;
