//! What the flight software flies: the simulated plant in real time (`--sim`) or the
//! vehicle's drivers (`--hardware`), each with its flight log.
//!
//! The simulated flight writes the same log as `sepiida sitl` (channels `cycle`, `truth`,
//! `event`, through the same writer), so every tool that reads one reads the other. The
//! vehicle has no truth to log: `cycle` and `event` only.

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::Context;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::i2c::I2c;
use embedded_hal::pwm::SetDutyCycle;
use sepiida_drivers::Hardware;
use sepiida_fsw::hal::Clock;
use sepiida_fsw::{CycleRecord, FlightSoftware};
use sepiida_log::{ChannelId, FlightLogWriter, LogError, LogMeta, WriterOptions};
use sepiida_sim::sitl::Sitl;

use crate::flight_log::{EventRecord, FlightLog, write_events};

/// The flight software and what it flies: the simulated vehicle or the drivers (not
/// `sepiida_model::Plant`, the equations of motion).
pub trait FlightTarget {
    fn flight_software(&mut self) -> &mut FlightSoftware;
    /// The flight software's clock now (s): what the link is given as its time.
    fn now_s(&self) -> f64;
    /// One cycle: step the flight software and log the cycle. The record comes back even
    /// when the log write failed (the loop keeps flying and counts it).
    fn cycle(&mut self) -> anyhow::Result<(CycleRecord, Result<(), LogError>)>;
    /// The log file.
    fn log_path(&self) -> &Path;
    /// At exit: put the actuators in a safe state and finish the log. The notes say what
    /// was done to the actuators, for the summary.
    fn finish(self) -> (Result<(), LogError>, Vec<String>);
}

/// The simulated vehicle, stepped once per wall-clock period.
pub struct SimPlant {
    sitl: Sitl,
    log: FlightLog,
    path: PathBuf,
}

impl SimPlant {
    pub fn new(sitl: Sitl, path: &Path, meta: &LogMeta) -> anyhow::Result<Self> {
        Ok(Self {
            sitl,
            log: FlightLog::create(path, meta)?,
            path: path.to_path_buf(),
        })
    }
}

impl FlightTarget for SimPlant {
    fn flight_software(&mut self) -> &mut FlightSoftware {
        self.sitl.flight_software()
    }

    fn now_s(&self) -> f64 {
        self.sitl.time_s()
    }

    fn cycle(&mut self) -> anyhow::Result<(CycleRecord, Result<(), LogError>)> {
        let (rec, truth) = self
            .sitl
            .step()
            .context("the simulated plant could not be integrated")?;
        let logged = self.log.write(&rec, &truth);
        Ok((rec, logged))
    }

    fn log_path(&self) -> &Path {
        &self.path
    }

    fn finish(self) -> (Result<(), LogError>, Vec<String>) {
        (self.log.finish(), Vec::new())
    }
}

/// The vehicle's drivers.
pub struct HardwarePlant<I2C, PWM, OUT, IN, C> {
    fsw: FlightSoftware,
    hw: Hardware<I2C, PWM, OUT, IN, C>,
    log: CycleLog,
}

impl<I2C, PWM, OUT, IN, C> HardwarePlant<I2C, PWM, OUT, IN, C> {
    pub fn new(
        fsw: FlightSoftware,
        hw: Hardware<I2C, PWM, OUT, IN, C>,
        path: &Path,
        meta: &LogMeta,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            fsw,
            hw,
            log: CycleLog::create(path, meta)?,
        })
    }
}

impl<I2C, PWM, OUT, IN, C> FlightTarget for HardwarePlant<I2C, PWM, OUT, IN, C>
where
    I2C: I2c,
    PWM: SetDutyCycle,
    OUT: OutputPin,
    IN: InputPin,
    C: Clock + Clone,
{
    fn flight_software(&mut self) -> &mut FlightSoftware {
        &mut self.fsw
    }

    fn now_s(&self) -> f64 {
        self.hw.clock.now_s()
    }

    fn cycle(&mut self) -> anyhow::Result<(CycleRecord, Result<(), LogError>)> {
        let rec = self.fsw.step(&mut self.hw.devices());
        let logged = self.log.write(&rec);
        Ok((rec, logged))
    }

    fn log_path(&self) -> &Path {
        &self.log.path
    }

    fn finish(mut self) -> (Result<(), LogError>, Vec<String>) {
        // The pump is the actuator that must not be left running: against a closed end
        // stop it overheats and can burst the bladder. The mass servo holds the last pulse
        // it was given (the PWM stays enabled after we exit), which is the position the
        // flight software last commanded: nothing moves, so it is left as it is.
        let pump = match self.hw.pump.stop() {
            Ok(()) => "pump stopped (enable low)".to_string(),
            Err(e) => format!("PUMP NOT STOPPED: {e}"),
        };
        let notes = vec![
            pump,
            "movable mass holds its last commanded position".to_string(),
        ];
        (self.log.finish(), notes)
    }
}

/// The vehicle's log: each record on `cycle`, each event on `event` (the SITL log's layout
/// without `truth`).
struct CycleLog {
    writer: FlightLogWriter<File>,
    cycle: ChannelId,
    event: ChannelId,
    path: PathBuf,
}

impl CycleLog {
    fn create(path: &Path, meta: &LogMeta) -> anyhow::Result<Self> {
        // Default options: log time from the drivers' clock, which counts from boot
        // (TimeBase::SinceBoot), and closed chunks synced in the background.
        let mut writer = FlightLogWriter::create_file(path, meta, WriterOptions::default())
            .with_context(|| format!("cannot create the flight log {}", path.display()))?;
        let context = |topic: &str| format!("cannot add channel `{topic}` to {}", path.display());
        let cycle = writer
            .channel_for::<CycleRecord>("cycle")
            .with_context(|| context("cycle"))?;
        let event = writer
            .channel_for::<EventRecord>("event")
            .with_context(|| context("event"))?;
        Ok(Self {
            writer,
            cycle,
            event,
            path: path.to_path_buf(),
        })
    }

    fn write(&mut self, r: &CycleRecord) -> Result<(), LogError> {
        let ns = (r.t_s * 1e9).round() as u64;
        self.writer.write(self.cycle, ns, r)?;
        write_events(&mut self.writer, self.event, ns, r)
    }

    fn finish(self) -> Result<(), LogError> {
        self.writer.finish().map(|_| ())
    }
}
