//! The ballast pump: direction and enable outputs to an H-bridge, optional end-stop switches,
//! and a bladder-volume estimate integrated from run time × flow.
//!
//! The pump has no flow meter, so the volume is dead reckoning: flow (cm³/s, measured on the
//! bench, one value per direction) times the time it ran. End stops, when fitted, reset the
//! estimate to 0 or to the capacity whenever they close, which bounds the drift. The driver
//! never runs the pump toward a closed end stop (a pump running dead-headed against a full or
//! empty bladder overheats and can burst the bladder), and stops when the estimate reaches
//! the command; it starts again only when the command is more than `deadband` away, so the
//! pump does not chatter around the target.

use embedded_hal::digital::{InputPin, OutputPin};
use sepiida_fsw::hal::{BallastPump, Clock, Device, DeviceError};

/// Which way the pump runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Into the bladder: more volume, more buoyant.
    Fill,
    /// Out of the bladder.
    Drain,
}

/// Pump and bladder parameters (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PumpCalibration {
    /// Flow while filling (m³/s).
    pub fill_flow_m3_s: f64,
    /// Flow while draining (m³/s).
    pub drain_flow_m3_s: f64,
    /// Bladder capacity (m³).
    pub capacity_m3: f64,
    /// Start only when the command is this far from the estimate (m³).
    pub deadband_m3: f64,
    /// Direction pin level that fills (true = high).
    pub fill_is_high: bool,
    /// End-stop switches read high when closed (true) or low (false).
    pub end_stop_active_high: bool,
    /// Volume assumed at power-up when no end stop is closed (m³).
    pub start_volume_m3: f64,
}

/// What the end stops say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EndStops {
    /// Bladder full (if a switch is fitted).
    pub full: Option<bool>,
    /// Bladder empty (if a switch is fitted).
    pub empty: Option<bool>,
}

/// The pump driver.
pub struct BallastPumpDriver<OUT, IN, C> {
    enable: OUT,
    direction: OUT,
    full_stop: Option<IN>,
    empty_stop: Option<IN>,
    clock: C,
    cal: PumpCalibration,
    volume_m3: f64,
    /// Whether the volume came from an end stop (known) or from the power-up assumption.
    referenced: bool,
    running: Option<Direction>,
    last_t: Option<f64>,
}

fn fault(detail: String) -> DeviceError {
    DeviceError::NoAnswer {
        device: Device::Pump,
        detail,
    }
}

impl<OUT: OutputPin, IN: InputPin, C: Clock> BallastPumpDriver<OUT, IN, C> {
    /// A stopped pump; nothing is driven until [`stop`](Self::stop) or a command.
    pub fn new(
        enable: OUT,
        direction: OUT,
        full_stop: Option<IN>,
        empty_stop: Option<IN>,
        clock: C,
        cal: PumpCalibration,
    ) -> Self {
        Self {
            enable,
            direction,
            full_stop,
            empty_stop,
            clock,
            cal,
            volume_m3: cal.start_volume_m3,
            referenced: false,
            running: None,
            last_t: None,
        }
    }

    /// Whether the estimate has been referenced to an end stop since power-up.
    pub fn referenced(&self) -> bool {
        self.referenced
    }

    /// What is running.
    pub fn running(&self) -> Option<Direction> {
        self.running
    }

    /// Read the end stops.
    pub fn end_stops(&mut self) -> Result<EndStops, DeviceError> {
        let active_high = self.cal.end_stop_active_high;
        let read = |pin: &mut Option<IN>, name: &str| -> Result<Option<bool>, DeviceError> {
            pin.as_mut()
                .map(|p| {
                    p.is_high()
                        .map(|h| h == active_high)
                        .map_err(|e| fault(format!("{name} end stop read failed: {e:?}")))
                })
                .transpose()
        };
        Ok(EndStops {
            full: read(&mut self.full_stop, "full")?,
            empty: read(&mut self.empty_stop, "empty")?,
        })
    }

    /// Stop the pump (enable low).
    pub fn stop(&mut self) -> Result<(), DeviceError> {
        self.integrate();
        self.enable
            .set_low()
            .map_err(|e| fault(format!("enable output write failed: {e:?}")))?;
        self.running = None;
        Ok(())
    }

    fn run(&mut self, dir: Direction) -> Result<(), DeviceError> {
        if self.running == Some(dir) {
            return Ok(());
        }
        // Off before the direction changes: an H-bridge switched under load shoots through.
        self.stop()?;
        let high = (dir == Direction::Fill) == self.cal.fill_is_high;
        if high {
            self.direction.set_high()
        } else {
            self.direction.set_low()
        }
        .map_err(|e| fault(format!("direction output write failed: {e:?}")))?;
        self.enable
            .set_high()
            .map_err(|e| fault(format!("enable output write failed: {e:?}")))?;
        self.running = Some(dir);
        Ok(())
    }

    fn integrate(&mut self) {
        let now = self.clock.now_s();
        if let (Some(last), Some(dir)) = (self.last_t, self.running) {
            let dt = (now - last).max(0.0);
            self.volume_m3 += match dir {
                Direction::Fill => self.cal.fill_flow_m3_s * dt,
                Direction::Drain => -self.cal.drain_flow_m3_s * dt,
            };
        }
        self.volume_m3 = self.volume_m3.clamp(0.0, self.cal.capacity_m3);
        self.last_t = Some(now);
    }

    /// Integrate, then let closed end stops reset the estimate. Errors if both are closed.
    fn update(&mut self) -> Result<EndStops, DeviceError> {
        self.integrate();
        let stops = self.end_stops()?;
        if stops.full == Some(true) && stops.empty == Some(true) {
            return Err(DeviceError::BadData {
                device: Device::Pump,
                detail: "both end stops closed (wiring fault)".into(),
            });
        }
        if stops.full == Some(true) {
            self.volume_m3 = self.cal.capacity_m3;
            self.referenced = true;
        }
        if stops.empty == Some(true) {
            self.volume_m3 = 0.0;
            self.referenced = true;
        }
        Ok(stops)
    }
}

impl<OUT: OutputPin, IN: InputPin, C: Clock> BallastPump for BallastPumpDriver<OUT, IN, C> {
    fn command_volume(&mut self, volume_m3: f64) -> Result<(), DeviceError> {
        let stops = match self.update() {
            Ok(s) => s,
            Err(e) => {
                // Cannot tell where the bladder is: stop rather than guess.
                self.stop()?;
                return Err(e);
            }
        };
        if !volume_m3.is_finite() {
            self.stop()?;
            return Err(DeviceError::BadData {
                device: Device::Pump,
                detail: format!("commanded volume {volume_m3} is not a number"),
            });
        }
        let target = volume_m3.clamp(0.0, self.cal.capacity_m3);
        let error = target - self.volume_m3;
        let want = match self.running {
            // Running: keep going until the estimate reaches the command.
            Some(Direction::Fill) if error > 0.0 => Some(Direction::Fill),
            Some(Direction::Drain) if error < 0.0 => Some(Direction::Drain),
            // Stopped: start only beyond the deadband.
            _ if error > self.cal.deadband_m3 => Some(Direction::Fill),
            _ if error < -self.cal.deadband_m3 => Some(Direction::Drain),
            _ => None,
        };
        let want = match want {
            Some(Direction::Fill) if stops.full == Some(true) => None,
            Some(Direction::Drain) if stops.empty == Some(true) => None,
            w => w,
        };
        match want {
            Some(dir) => self.run(dir),
            None if self.running.is_some() => self.stop(),
            None => Ok(()),
        }
    }

    fn volume(&mut self) -> Result<f64, DeviceError> {
        self.update()?;
        Ok(self.volume_m3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::digital::{Mock as Pin, State, Transaction as T};
    use std::cell::Cell;
    use std::rc::Rc;

    #[derive(Clone)]
    struct Fake(Rc<Cell<f64>>);
    impl Clock for Fake {
        fn now_s(&self) -> f64 {
            self.0.get()
        }
    }

    fn cal() -> PumpCalibration {
        PumpCalibration {
            fill_flow_m3_s: 10e-6,
            drain_flow_m3_s: 20e-6,
            capacity_m3: 1e-3,
            deadband_m3: 5e-6,
            fill_is_high: true,
            end_stop_active_high: false,
            start_volume_m3: 0.5e-3,
        }
    }

    #[test]
    fn fills_to_the_command_and_stops_there() {
        let t = Fake(Rc::new(Cell::new(0.0)));
        let enable = Pin::new(&[
            T::set(State::Low),  // run(): off before the direction
            T::set(State::High), // on
            T::set(State::Low),  // stop at the target
        ]);
        let direction = Pin::new(&[T::set(State::High)]);
        let mut p: BallastPumpDriver<_, Pin, _> = BallastPumpDriver::new(
            enable.clone(),
            direction.clone(),
            None,
            None,
            t.clone(),
            cal(),
        );
        // 0.5 L → 0.6 L at 10 cm³/s takes 10 s.
        p.command_volume(0.6e-3).unwrap();
        assert_eq!(p.running(), Some(Direction::Fill));
        t.0.set(5.0);
        assert!((p.volume().unwrap() - 0.55e-3).abs() < 1e-12);
        p.command_volume(0.6e-3).unwrap();
        assert_eq!(p.running(), Some(Direction::Fill));
        // The first cycle at or past 10 s stops it (overshoot under one cycle of flow).
        t.0.set(10.02);
        p.command_volume(0.6e-3).unwrap();
        assert_eq!(p.running(), None);
        // Within the deadband: stays off (no pin traffic: the mocks would panic).
        p.command_volume(0.603e-3).unwrap();
        assert!(!p.referenced());
        drop(p);
        enable.clone().done();
        direction.clone().done();
    }

    #[test]
    fn never_runs_against_a_closed_end_stop() {
        let t = Fake(Rc::new(Cell::new(0.0)));
        // End stops active low: the empty switch reads low = closed.
        let full = Pin::new(&[
            T::get(State::High),
            T::get(State::High),
            T::get(State::High),
        ]);
        let empty = Pin::new(&[T::get(State::High), T::get(State::Low), T::get(State::Low)]);
        let enable = Pin::new(&[T::set(State::Low), T::set(State::High), T::set(State::Low)]);
        let direction = Pin::new(&[T::set(State::Low)]);
        let mut p = BallastPumpDriver::new(
            enable.clone(),
            direction.clone(),
            Some(full.clone()),
            Some(empty.clone()),
            t.clone(),
            cal(),
        );
        // Drain toward 0: starts draining.
        p.command_volume(0.0).unwrap();
        assert_eq!(p.running(), Some(Direction::Drain));
        // 10 s later the estimate says 0.3 L, but the empty switch has closed: stop, and the
        // estimate is reset to 0 (the switch is the truth).
        t.0.set(10.0);
        p.command_volume(0.0).unwrap();
        assert_eq!(p.running(), None);
        assert!(p.referenced());
        // Asked to drain further (a negative command clamps to 0): stays off.
        p.command_volume(-1.0).unwrap();
        assert_eq!(p.volume_m3, 0.0);
        drop(p);
        for mut pin in [enable, direction, full, empty] {
            pin.done();
        }
    }

    #[test]
    fn both_end_stops_closed_stops_the_pump_with_an_error() {
        let t = Fake(Rc::new(Cell::new(0.0)));
        let full = Pin::new(&[T::get(State::Low)]);
        let empty = Pin::new(&[T::get(State::Low)]);
        let enable = Pin::new(&[T::set(State::Low)]);
        let direction = Pin::new(&[]);
        let mut p = BallastPumpDriver::new(
            enable.clone(),
            direction.clone(),
            Some(full.clone()),
            Some(empty.clone()),
            t,
            cal(),
        );
        let e = p.command_volume(0.2e-3).unwrap_err();
        assert!(e.to_string().contains("both end stops"), "{e}");
        drop(p);
        for mut pin in [enable, direction, full, empty] {
            pin.done();
        }
    }

    #[test]
    fn direction_change_goes_through_off() {
        let t = Fake(Rc::new(Cell::new(0.0)));
        let enable = Pin::new(&[
            T::set(State::Low),
            T::set(State::High),
            T::set(State::Low),
            T::set(State::High),
        ]);
        let direction = Pin::new(&[T::set(State::High), T::set(State::Low)]);
        let mut p: BallastPumpDriver<_, Pin, _> = BallastPumpDriver::new(
            enable.clone(),
            direction.clone(),
            None,
            None,
            t.clone(),
            cal(),
        );
        p.command_volume(1e-3).unwrap();
        t.0.set(1.0);
        p.command_volume(0.0).unwrap();
        assert_eq!(p.running(), Some(Direction::Drain));
        // Drained 1 s at 20 cm³/s after filling 1 s at 10 cm³/s.
        t.0.set(2.0);
        assert!((p.volume().unwrap() - (0.5e-3 + 10e-6 - 20e-6)).abs() < 1e-12);
        drop(p);
        enable.clone().done();
        direction.clone().done();
    }
}
