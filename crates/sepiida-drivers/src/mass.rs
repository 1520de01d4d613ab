//! The movable-mass linear actuator: a PWM position servo scaled by the paper's eq. 29,
//! with optional potentiometer feedback through the ADC.
//!
//! Eq. 29: r_m = PWM·10.16/22 cm, 0 ≤ PWM ≤ 22. The paper's PWM is a command in 0…22; the
//! actuator itself takes a servo pulse (1.0–2.0 ms at 50 Hz on the usual RC-input linear
//! servos), so PWM 0 maps to `pulse_min_us` and PWM 22 to `pulse_max_us`, linearly. The
//! driver clamps to its own soft limits whatever the flight software asks: the end stops
//! are hardware a bad command must not reach.

use crate::analog::SharedAdc;
use embedded_hal::i2c::I2c;
use embedded_hal::pwm::SetDutyCycle;
use sepiida_fsw::hal::{Device, DeviceError, MassActuator};

/// The eq. 29 calibration and the servo's pulse range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassCalibration {
    /// PWM command at full stroke (22 in eq. 29).
    pub pwm_full_stroke: f64,
    /// Stroke at that command (m) (10.16 cm in eq. 29).
    pub stroke_m: f64,
    /// Servo pulse at PWM 0 (µs).
    pub pulse_min_us: f64,
    /// Servo pulse at full stroke (µs).
    pub pulse_max_us: f64,
    /// PWM period (µs), 1/frequency.
    pub period_us: f64,
    /// Soft limits on r_m (m), inside [0, stroke].
    pub limits_m: (f64, f64),
}

impl MassCalibration {
    /// The paper's PWM command for r_m (eq. 29 inverted).
    pub fn pwm_for(&self, r_m: f64) -> f64 {
        r_m * self.pwm_full_stroke / self.stroke_m
    }

    /// Pulse width (µs) for r_m, after clamping to the limits.
    pub fn pulse_us_for(&self, r_m: f64) -> f64 {
        let r = r_m.clamp(self.limits_m.0, self.limits_m.1);
        let frac = self.pwm_for(r) / self.pwm_full_stroke;
        self.pulse_min_us + frac * (self.pulse_max_us - self.pulse_min_us)
    }
}

/// Potentiometer feedback: the wiper voltage at both ends of the stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotCalibration {
    /// ADC channel.
    pub channel: u8,
    /// Wiper volts at r_m = 0 (full aft).
    pub volts_aft: f64,
    /// Wiper volts at full stroke.
    pub volts_fwd: f64,
}

/// The mass servo on a PWM output, with optional feedback.
pub struct MassServo<PWM, I2C> {
    pwm: PWM,
    max_duty: u16,
    cal: MassCalibration,
    feedback: Option<(SharedAdc<I2C>, PotCalibration)>,
    last_duty: Option<u16>,
}

/// Wiper readings this far outside the calibrated span (fraction of the span) mean a broken
/// wire rather than an actuator past its end.
const POT_MARGIN: f64 = 0.1;

impl<PWM: SetDutyCycle, I2C: I2c> MassServo<PWM, I2C> {
    /// A servo on `pwm` (its `max_duty_cycle` is read once, here).
    pub fn new(
        pwm: PWM,
        cal: MassCalibration,
        feedback: Option<(SharedAdc<I2C>, PotCalibration)>,
    ) -> Self {
        let max_duty = pwm.max_duty_cycle();
        Self {
            pwm,
            max_duty,
            cal,
            feedback,
            last_duty: None,
        }
    }

    /// The calibration.
    pub fn calibration(&self) -> &MassCalibration {
        &self.cal
    }

    /// The duty count for r_m (clamped to the limits).
    pub fn duty_for(&self, r_m: f64) -> u16 {
        let frac = self.cal.pulse_us_for(r_m) / self.cal.period_us;
        (frac * f64::from(self.max_duty)).round() as u16
    }

    /// The position the potentiometer reads (m), or `None` without feedback. Uses the
    /// latest ADC value without polling.
    pub fn measured_m(&self) -> Result<Option<f64>, DeviceError> {
        let Some((adc, pot)) = &self.feedback else {
            return Ok(None);
        };
        let v = adc
            .borrow()
            .volts(pot.channel)
            .map_err(|e| DeviceError::BadData {
                device: Device::Mass,
                detail: e.to_string(),
            })?;
        let frac = (v - pot.volts_aft) / (pot.volts_fwd - pot.volts_aft);
        if !(-POT_MARGIN..=1.0 + POT_MARGIN).contains(&frac) {
            return Err(DeviceError::BadData {
                device: Device::Mass,
                detail: format!(
                    "potentiometer reads {v:.3} V, outside its {:.3}–{:.3} V span (wiper or supply disconnected?)",
                    pot.volts_aft, pot.volts_fwd
                ),
            });
        }
        Ok(Some(frac.clamp(0.0, 1.0) * self.cal.stroke_m))
    }

    /// Give the PWM back.
    pub fn release(self) -> PWM {
        self.pwm
    }
}

impl<PWM: SetDutyCycle, I2C: I2c> MassActuator for MassServo<PWM, I2C> {
    fn command_position(&mut self, r_m: f64) -> Result<(), DeviceError> {
        if !r_m.is_finite() {
            // NaN would clamp to nonsense; hold where we are instead of moving.
            return Err(DeviceError::BadData {
                device: Device::Mass,
                detail: format!("commanded position {r_m} is not a number"),
            });
        }
        let duty = self.duty_for(r_m);
        // sysfs PWM writes are file writes; skip the ones that change nothing.
        if self.last_duty == Some(duty) {
            return Ok(());
        }
        self.pwm
            .set_duty_cycle(duty)
            .map_err(|e| DeviceError::NoAnswer {
                device: Device::Mass,
                detail: format!("PWM write failed: {e:?}"),
            })?;
        self.last_duty = Some(duty);
        Ok(())
    }

    fn position(&mut self) -> Result<Option<f64>, DeviceError> {
        if let Some((adc, _)) = &self.feedback {
            adc.borrow_mut().poll().map_err(|e| DeviceError::NoAnswer {
                device: Device::Mass,
                detail: e.to_string(),
            })?;
        }
        self.measured_m()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analog::AdcScanner;
    use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as T};
    use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as P};

    fn cal() -> MassCalibration {
        MassCalibration {
            pwm_full_stroke: 22.0,
            stroke_m: 0.1016,
            pulse_min_us: 1000.0,
            pulse_max_us: 2000.0,
            period_us: 20_000.0,
            limits_m: (0.005, 0.0966),
        }
    }

    #[test]
    fn eq_29_scaling() {
        let c = cal();
        // PWM 11 is half stroke: 5.08 cm, the paper's level-trim point.
        assert!((c.pwm_for(0.0508) - 11.0).abs() < 1e-12);
        // The paper's step test runs PWM 5 … 17: r_m = 5·10.16/22 = 2.309 cm → 1227.3 µs.
        let r5 = 5.0 * 0.1016 / 22.0;
        assert!((c.pulse_us_for(r5) - (1000.0 + 5.0 / 22.0 * 1000.0)).abs() < 1e-9);
    }

    #[test]
    fn limits_are_enforced_in_the_driver() {
        let script = [
            P::max_duty_cycle(20_000),
            // 0.005 m → PWM 1.0827 → 1049.2 µs → duty 1049.
            P::set_duty_cycle(1049),
            // 0.0966 m → 1950.8 µs → 1951.
            P::set_duty_cycle(1951),
            P::set_duty_cycle(1500),
        ];
        let mut m: MassServo<_, I2cMock> = MassServo::new(PwmMock::new(&script), cal(), None);
        m.command_position(-1.0).unwrap(); // far aft of the stop → the aft limit
        m.command_position(-0.5).unwrap(); // same duty: no write
        m.command_position(5.0).unwrap(); // far forward → the forward limit
        m.command_position(0.0508).unwrap(); // mid-stroke → 1.5 ms
        assert!(m.command_position(f64::NAN).is_err());
        assert_eq!(m.position().unwrap(), None);
        m.release().done();
    }

    #[test]
    fn pwm_write_failure_is_reported() {
        use embedded_hal_mock::eh1::MockError;
        let script = [
            P::max_duty_cycle(20_000),
            P::set_duty_cycle(1500).with_error(MockError::Io(std::io::ErrorKind::NotFound)),
        ];
        let mut m: MassServo<_, I2cMock> = MassServo::new(PwmMock::new(&script), cal(), None);
        assert!(matches!(
            m.command_position(0.0508),
            Err(DeviceError::NoAnswer { .. })
        ));
        m.release().done();
    }

    #[test]
    fn potentiometer_feedback_and_a_broken_wiper() {
        let a = 0x48;
        let script = [
            // Blocking scan of AIN1: 1.65 V on a ±4.096 V range = 13200 counts.
            T::write(a, vec![0x01, 0xD3, 0xE3]),
            T::write_read(a, vec![0x01], vec![0xD3, 0xE3]),
            T::write_read(a, vec![0x00], 13200i16.to_be_bytes().to_vec()),
            // Next scan: the wiper reads 0 V (broken).
            T::write(a, vec![0x01, 0xD3, 0xE3]),
            T::write_read(a, vec![0x01], vec![0xD3, 0xE3]),
            T::write_read(a, vec![0x00], vec![0, 0]),
        ];
        let adc = AdcScanner::new(I2cMock::new(&script), a, 4.096, vec![1]).shared();
        let pot = PotCalibration {
            channel: 1,
            volts_aft: 0.3,
            volts_fwd: 3.0,
        };
        let m = MassServo::new(
            PwmMock::new(&[P::max_duty_cycle(20_000)]),
            cal(),
            Some((adc.clone(), pot)),
        );
        adc.borrow_mut()
            .measure_all_blocking(&mut embedded_hal_mock::eh1::delay::NoopDelay)
            .unwrap();
        let v = 13200.0 * 4.096 / 32768.0;
        let expected = (v - 0.3) / 2.7 * 0.1016;
        assert!((m.measured_m().unwrap().unwrap() - expected).abs() < 1e-12);
        adc.borrow_mut()
            .measure_all_blocking(&mut embedded_hal_mock::eh1::delay::NoopDelay)
            .unwrap();
        let e = m.measured_m().unwrap_err();
        assert!(e.to_string().contains("disconnected"), "{e}");
        let pwm = m.release();
        pwm.clone().done();
        std::rc::Rc::try_unwrap(adc)
            .ok()
            .unwrap()
            .into_inner()
            .release()
            .done();
    }
}
