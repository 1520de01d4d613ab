//! Water-ingress probe: an active-high digital input, debounced.
//!
//! A drop bridging the probe pads can flicker for a few milliseconds; the state changes only
//! after `samples` consecutive reads agree (at 50 Hz, 3 samples = 60 ms), in either
//! direction, so one glitch neither raises nor clears a leak.

use embedded_hal::digital::InputPin;
use sepiida_fsw::hal::{Device, DeviceError, LeakDetector};

/// The leak probe.
pub struct LeakProbe<IN> {
    pin: IN,
    samples: u32,
    wet: bool,
    disagreeing: u32,
}

impl<IN: InputPin> LeakProbe<IN> {
    /// A probe that changes state after `samples` (≥ 1) agreeing reads; starts dry.
    pub fn new(pin: IN, samples: u32) -> Self {
        Self {
            pin,
            samples: samples.max(1),
            wet: false,
            disagreeing: 0,
        }
    }

    /// Reads needed to change state.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Give the pin back.
    pub fn release(self) -> IN {
        self.pin
    }
}

impl<IN: InputPin> LeakDetector for LeakProbe<IN> {
    fn leak(&mut self) -> Result<bool, DeviceError> {
        let high = self.pin.is_high().map_err(|e| DeviceError::NoAnswer {
            device: Device::Leak,
            detail: format!("probe input read failed: {e:?}"),
        })?;
        if high == self.wet {
            self.disagreeing = 0;
        } else {
            self.disagreeing += 1;
            if self.disagreeing >= self.samples {
                self.wet = high;
                self.disagreeing = 0;
            }
        }
        Ok(self.wet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};

    #[test]
    fn a_glitch_is_ignored_and_a_leak_is_raised_after_three_reads() {
        use State::{High as H, Low as L};
        let levels = [L, H, L, H, H, H, H, L, H, L, L, L];
        let expect = [
            false, false, false, false, false, true, true, true, true, true, true, false,
        ];
        let script: Vec<T> = levels.iter().map(|&s| T::get(s)).collect();
        let mut probe = LeakProbe::new(Pin::new(&script), 3);
        for (i, &e) in expect.iter().enumerate() {
            assert_eq!(probe.leak().unwrap(), e, "read {i}");
        }
        probe.release().done();
    }

    #[test]
    fn a_read_failure_is_a_fault_not_dry() {
        use embedded_hal_mock::eh1::MockError;
        let script = [T::get(State::Low).with_error(MockError::Io(std::io::ErrorKind::Other))];
        let mut probe = LeakProbe::new(Pin::new(&script), 3);
        assert!(matches!(probe.leak(), Err(DeviceError::NoAnswer { .. })));
        probe.release().done();
    }
}
