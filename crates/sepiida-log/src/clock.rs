//! Log time: how the times handed to the writer become MCAP log times on the wall clock, and
//! what the log records about that clock.
//!
//! The flight software stamps its records on a monotonic clock (it must never jump: the
//! control loop and the supervisor take differences of it). MCAP log time is nanoseconds since
//! the UNIX epoch, which is what Foxglove shows as a date. The writer adds one offset, read
//! when the log is created, and records it in a `sepiida.clock` metadata record together with
//! what it knows about the wall clock, so that a log written by a vehicle whose clock was wrong
//! can be re-stamped later from the recorded numbers.
//!
//! A Raspberry Pi has no real-time clock: at boot its wall clock is the time `fake-hwclock`
//! saved at the last shutdown (or 1970), until network time (systemd-timesyncd, chrony) or a
//! GPS sets it. The record says `synchronized = yes` only when systemd-timesyncd says so, `no`
//! when the clock reads before 2025 (certainly unset), and `unknown` otherwise.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// Name of the MCAP metadata record that says how log time was stamped.
pub const CLOCK_RECORD_NAME: &str = "sepiida.clock";

/// The file systemd-timesyncd creates once it has synchronized the clock.
const TIMESYNC_FLAG: &str = "/run/systemd/timesync/synchronized";

/// 2025-01-01T00:00:00Z: a wall clock reading earlier than this was never set.
const CLOCK_FLOOR_UNIX_S: u64 = 1_735_689_600;

/// What the times given to [`FlightLogWriter::write`](crate::FlightLogWriter::write) count
/// from, and so how they are turned into log time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeBase {
    /// Seconds since the machine booted (Linux CLOCK_BOOTTIME, as `/proc/uptime` and the
    /// drivers' `MonotonicClock` count): log time = time + (wall clock − uptime), both read
    /// when the log is created. The flight computer's case: the offset does not depend on when
    /// the flight software's clock was started. Without `/proc/uptime`, falls back to
    /// [`TimeBase::SinceCreation`] and says so in the clock record.
    #[default]
    SinceBoot,
    /// Time since the log was created (a simulation whose clock starts with its log): log time
    /// = time + the wall clock at creation.
    SinceCreation,
    /// Log time is the time as written, no offset (tests, replays): viewers show 1970.
    AsWritten,
}

impl TimeBase {
    fn name(self) -> &'static str {
        match self {
            TimeBase::SinceBoot => "since_boot",
            TimeBase::SinceCreation => "since_creation",
            TimeBase::AsWritten => "as_written",
        }
    }
}

/// Whether the wall clock could be trusted when the log was created.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockTrust {
    /// A time service says the clock is synchronized.
    Synchronized,
    /// The clock reads before 2025: it was never set.
    Unset,
    /// Neither could be told (no systemd-timesyncd, or not yet synchronized).
    Unknown,
}

impl ClockTrust {
    fn text(self) -> &'static str {
        match self {
            ClockTrust::Synchronized => "yes",
            ClockTrust::Unset => "no",
            ClockTrust::Unknown => "unknown",
        }
    }
    fn parse(s: &str) -> Option<Self> {
        match s {
            "yes" => Some(ClockTrust::Synchronized),
            "no" => Some(ClockTrust::Unset),
            "unknown" => Some(ClockTrust::Unknown),
            _ => None,
        }
    }
}

/// How a log's times were stamped: the `sepiida.clock` metadata record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogClock {
    /// The time base actually used (after any fallback).
    pub time_base: TimeBase,
    /// Added to every time given to the writer to make its log time (ns).
    pub offset_ns: u64,
    /// The wall clock when the log was created (ns since the UNIX epoch).
    pub wall_at_creation_ns: u64,
    /// Seconds since boot when the log was created, where known.
    pub uptime_at_creation_ns: Option<u64>,
    /// Whether the wall clock was to be trusted.
    pub trust: ClockTrust,
    /// Why: what was looked at.
    pub evidence: String,
}

impl LogClock {
    /// Read the clocks now for `time_base`.
    pub(crate) fn now(time_base: TimeBase) -> Self {
        let wall_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let uptime_ns = read_uptime_ns(Path::new("/proc/uptime"));
        let (trust, evidence) = trust(wall_ns, Path::new(TIMESYNC_FLAG));
        let (time_base, offset_ns, fallback) = match (time_base, uptime_ns) {
            (TimeBase::SinceBoot, Some(up)) => {
                (TimeBase::SinceBoot, wall_ns.saturating_sub(up), "")
            }
            (TimeBase::SinceBoot, None) => (
                TimeBase::SinceCreation,
                wall_ns,
                "; /proc/uptime unreadable, so times count from the log's creation",
            ),
            (TimeBase::SinceCreation, _) => (TimeBase::SinceCreation, wall_ns, ""),
            (TimeBase::AsWritten, _) => (TimeBase::AsWritten, 0, ""),
        };
        LogClock {
            time_base,
            offset_ns,
            wall_at_creation_ns: wall_ns,
            uptime_at_creation_ns: uptime_ns,
            trust,
            evidence: format!("{evidence}{fallback}"),
        }
    }

    /// Log time of a time given to the writer (ns).
    pub(crate) fn log_time_ns(&self, t_ns: u64) -> u64 {
        self.offset_ns.saturating_add(t_ns)
    }

    pub(crate) fn to_record(&self) -> mcap::records::Metadata {
        let mut m = BTreeMap::new();
        m.insert("time_base".into(), self.time_base.name().into());
        m.insert("offset_ns".into(), self.offset_ns.to_string());
        m.insert(
            "wall_at_creation_ns".into(),
            self.wall_at_creation_ns.to_string(),
        );
        if let Some(up) = self.uptime_at_creation_ns {
            m.insert("uptime_at_creation_ns".into(), up.to_string());
        }
        m.insert("wall_clock_synchronized".into(), self.trust.text().into());
        m.insert("evidence".into(), self.evidence.clone());
        mcap::records::Metadata {
            name: CLOCK_RECORD_NAME.into(),
            metadata: m,
        }
    }

    /// Rebuilds the record; None if a required key is missing or malformed.
    pub fn from_record(m: &BTreeMap<String, String>) -> Option<Self> {
        let time_base = match m.get("time_base")?.as_str() {
            "since_boot" => TimeBase::SinceBoot,
            "since_creation" => TimeBase::SinceCreation,
            "as_written" => TimeBase::AsWritten,
            _ => return None,
        };
        Some(LogClock {
            time_base,
            offset_ns: m.get("offset_ns")?.parse().ok()?,
            wall_at_creation_ns: m.get("wall_at_creation_ns")?.parse().ok()?,
            uptime_at_creation_ns: m.get("uptime_at_creation_ns").and_then(|s| s.parse().ok()),
            trust: ClockTrust::parse(m.get("wall_clock_synchronized")?)?,
            evidence: m.get("evidence").cloned().unwrap_or_default(),
        })
    }
}

/// `/proc/uptime`'s first number (seconds since boot, 10 ms resolution), in ns.
pub(crate) fn read_uptime_ns(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let secs: f64 = text.split_whitespace().next()?.parse().ok()?;
    (secs.is_finite() && secs >= 0.0).then(|| (secs * 1e9).round() as u64)
}

fn trust(wall_ns: u64, timesync_flag: &Path) -> (ClockTrust, String) {
    if timesync_flag.exists() {
        (
            ClockTrust::Synchronized,
            format!("{} exists (systemd-timesyncd)", timesync_flag.display()),
        )
    } else if wall_ns / 1_000_000_000 < CLOCK_FLOOR_UNIX_S {
        (
            ClockTrust::Unset,
            "the wall clock reads before 2025: never set (no RTC, no network time yet)".into(),
        )
    } else {
        (
            ClockTrust::Unknown,
            format!(
                "no {}: not synchronized by systemd-timesyncd (yet), or another time service",
                timesync_flag.display()
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uptime_is_read_from_procfs_text() {
        let dir = std::env::temp_dir().join(format!("sepiida-log-uptime-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("uptime");
        std::fs::write(&f, "12345.67 54321.00\n").unwrap();
        assert_eq!(read_uptime_ns(&f), Some(12_345_670_000_000));
        std::fs::write(&f, "garbage").unwrap();
        assert_eq!(read_uptime_ns(&f), None);
        assert_eq!(read_uptime_ns(&dir.join("missing")), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn trust_says_why() {
        let missing = Path::new("/nonexistent/sepiida/flag");
        assert_eq!(trust(0, missing).0, ClockTrust::Unset);
        assert_eq!(
            trust(1_800_000_000 * 1_000_000_000, missing).0,
            ClockTrust::Unknown
        );
        // Any file that exists stands for the flag.
        let here = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(trust(0, here).0, ClockTrust::Synchronized);
    }

    #[test]
    fn the_record_round_trips() {
        for base in [
            TimeBase::SinceBoot,
            TimeBase::SinceCreation,
            TimeBase::AsWritten,
        ] {
            let c = LogClock::now(base);
            assert_eq!(LogClock::from_record(&c.to_record().metadata), Some(c));
        }
    }
}
