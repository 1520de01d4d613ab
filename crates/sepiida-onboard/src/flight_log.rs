//! The flight log of `sepiida sitl` and of the onboard program: `flight.mcap`, with the flight software's records as the vehicle
//! would log them (`cycle`), the plant's true state beside them (`truth`, which only a
//! simulation has), and every event on its own (`event`), so that a tool can list the
//! events without reading every cycle.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::Context;
use sepiida_fsw::{CycleRecord, Event};
use sepiida_log::{ChannelId, FlightLogWriter, LogMeta, TimeBase, WriterOptions};
use sepiida_model::idx;
use sepiida_sim::sitl::Truth;
use serde::Serialize;

/// The plant's true state at a cycle (the same instant as the cycle's record).
#[derive(Debug, Serialize, schemars::JsonSchema)]
struct TruthRecord {
    /// Simulated time (s).
    t_s: f64,
    /// Horizontal distance travelled (m).
    x_m: f64,
    /// True depth (m, positive down).
    depth_m: f64,
    /// True pitch (deg, nose up).
    pitch_deg: f64,
    /// Movable-mass stroke position r_m (m).
    mass_position_m: f64,
    /// Bladder volume (m³).
    bladder_m3: f64,
    /// Speed through the water (m/s).
    speed_m_s: f64,
}

/// One event, with when and in which step it happened. A bare `Event` is not always a JSON
/// object (`"Surfaced"`), and MCAP JSON messages must be.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct EventRecord<'a> {
    /// Flight-software time of the cycle (s).
    t_s: f64,
    /// Active mission step (index, from 0).
    step: Option<usize>,
    /// The variant's name, for filtering (`Abort`, `Warning`, `Mission`, …).
    kind: &'static str,
    /// For an abort, the reason's stable code (`LEAK`, …).
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<&'static str>,
    /// The event itself.
    event: &'a Event,
}

/// The variant's name, for filtering (`Abort`, `Warning`, …).
pub fn event_kind(e: &Event) -> &'static str {
    match e {
        Event::Mission(_) => "Mission",
        Event::Abort(_) => "Abort",
        Event::Warning(_) => "Warning",
        Event::Surfaced => "Surfaced",
        Event::DeviceFault(_) => "DeviceFault",
        Event::MissedDeadline(_) => "MissedDeadline",
        Event::TareRefused { .. } => "TareRefused",
    }
}

/// Write each event of a cycle as its own `event` message (easy to filter in Foxglove or
/// `mcap cat`), with the abort code lifted out. Shared by `sepiida sitl` and `sepiida fly`.
pub fn write_events(
    writer: &mut FlightLogWriter<File>,
    channel: ChannelId,
    ns: u64,
    r: &CycleRecord,
) -> Result<(), sepiida_log::LogError> {
    for e in &r.events {
        let reason = match e {
            Event::Abort(reason) => Some(reason.code()),
            _ => None,
        };
        let record = EventRecord {
            t_s: r.t_s,
            step: r.step,
            kind: event_kind(e),
            reason,
            event: e,
        };
        writer.write(channel, ns, &record)?;
    }
    Ok(())
}

/// An open flight log.
pub struct FlightLog {
    writer: FlightLogWriter<File>,
    cycle: ChannelId,
    truth: ChannelId,
    event: ChannelId,
}

impl FlightLog {
    /// Create `path`; an existing file is never replaced (the writer opens with
    /// `create_new`), since a flight log is a record of what happened.
    pub fn create(path: &Path, meta: &LogMeta) -> anyhow::Result<Self> {
        // The simulated clock starts at 0 with the run, which starts with its log.
        let options = WriterOptions {
            time_base: TimeBase::SinceCreation,
            ..WriterOptions::default()
        };
        let mut writer = FlightLogWriter::create_file(path, meta, options)
            .with_context(|| format!("cannot create the flight log {}", path.display()))?;
        let context = |topic: &str| format!("cannot add channel `{topic}` to {}", path.display());
        let cycle = writer
            .channel_for::<CycleRecord>("cycle")
            .with_context(|| context("cycle"))?;
        let truth = writer
            .channel_for::<TruthRecord>("truth")
            .with_context(|| context("truth"))?;
        let event = writer
            .channel_for::<EventRecord>("event")
            .with_context(|| context("event"))?;
        Ok(Self {
            writer,
            cycle,
            truth,
            event,
        })
    }

    /// Log one cycle: its record, the truth, and each of its events.
    pub fn write(&mut self, r: &CycleRecord, t: &Truth) -> Result<(), sepiida_log::LogError> {
        let ns = (r.t_s * 1e9).round() as u64;
        self.writer.write(self.cycle, ns, r)?;
        let s = &t.state;
        self.writer.write(
            self.truth,
            ns,
            &TruthRecord {
                t_s: t.t_s,
                x_m: s[idx::X],
                depth_m: s[idx::Z],
                pitch_deg: s[idx::THETA].to_degrees(),
                mass_position_m: s[idx::R_M],
                bladder_m3: s[idx::V_B],
                speed_m_s: t.v1.hypot(t.v3),
            },
        )?;
        write_events(&mut self.writer, self.event, ns, r)
    }

    /// Write the index and footer, and put the file on the disk.
    pub fn finish(self) -> Result<(), sepiida_log::LogError> {
        self.writer.finish().map(|_| ())
    }
}

/// The log's metadata.
pub fn meta(vehicle: &str, extra: BTreeMap<String, String>) -> LogMeta {
    LogMeta {
        vehicle: vehicle.to_string(),
        software_version: env!("CARGO_PKG_VERSION").to_string(),
        started_at: rfc3339_utc(SystemTime::now()),
        extra,
    }
}

/// `2026-03-01T12:34:56Z`. A few lines instead of a date crate: only UTC, only whole
/// seconds, and the civil-from-days conversion is Howard Hinnant's well-known algorithm.
pub fn rfc3339_utc(t: SystemTime) -> String {
    // A clock before 1970 (an unset RTC reads as such on some boards) is reported as the
    // epoch rather than failing the run.
    let secs = t
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (h, m, s) = (rem / 3600, rem % 3600 / 60, rem % 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}Z")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn start_time_is_rfc3339_utc() {
        let at = |s: u64| rfc3339_utc(UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day in a century leap year) 12:34:56.
        assert_eq!(at(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(at(1_772_368_496), "2026-03-01T12:34:56Z");
        assert_eq!(at(4_102_444_799), "2099-12-31T23:59:59Z");
    }
}
