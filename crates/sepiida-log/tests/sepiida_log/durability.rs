//! A writer that is killed (no `finish()`) loses at most the last second of log time.
//!
//! Two models of a kill: a writer wrapper in which only flushed bytes count as persisted
//! (stricter than a real file, where every `write` reaches the OS), with the tail cut at
//! every kind of offset past the last flush; and a real file read from disk while its writer
//! is still alive, then abandoned with `mem::forget` so that no `finish()` runs.

use std::cell::RefCell;
use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::rc::Rc;

use sepiida_log::{FlightLogWriter, LogEnd, LogMessage, LogMeta, WriterOptions, read_log};
use serde_json::json;

/// The bytes of a log file as a killed process leaves them: `written` has every byte the
/// writer produced, `persisted` only those it had flushed.
#[derive(Default)]
struct Disk {
    written: Cursor<Vec<u8>>,
    persisted: Vec<u8>,
}

/// A `Write + Seek` on a shared [`Disk`], so the test can look at it while the log writer owns
/// the writer.
#[derive(Clone, Default)]
struct KillableFile(Rc<RefCell<Disk>>);

impl Write for KillableFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.borrow_mut().written.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        let mut disk = self.0.borrow_mut();
        disk.persisted = disk.written.get_ref().clone();
        Ok(())
    }
}

impl Seek for KillableFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.0.borrow_mut().written.seek(pos)
    }
}

const CYCLE_NS: u64 = 20_000_000; // 50 Hz
const SECOND_NS: u64 = 1_000_000_000;

fn meta() -> LogMeta {
    LogMeta {
        vehicle: "sepiida-1".into(),
        software_version: "test".into(),
        started_at: "2026-11-30T09:00:00Z".into(),
        ..LogMeta::default()
    }
}

/// What one flight-software cycle logs: estimate, command and mode every cycle, an event
/// every two seconds. Returns (topic, log time, value) in write order.
fn cycle_records(cycle: u64) -> Vec<(&'static str, u64, serde_json::Value)> {
    let t = cycle * CYCLE_NS;
    let mut records = vec![
        (
            "estimate",
            t,
            json!({"cycle": cycle, "depth_m": cycle as f64 * 0.01, "pitch_rad": -0.4,
                   "roll_rad": 0.0, "heading_rad": 1.2, "u_m_s": 0.3, "w_m_s": 0.1}),
        ),
        (
            "command",
            t,
            json!({"cycle": cycle, "mass_position_m": 0.012, "ballast_m3": -1.0e-4}),
        ),
        ("mode", t, json!({"cycle": cycle, "mode": "dive"})),
    ];
    if cycle.is_multiple_of(100) {
        records.push(("event", t, json!({"cycle": cycle, "event": "waypoint"})));
    }
    records
}

/// Checks a read-back of a killed log against what was written: a prefix of it, in order,
/// holding every record at least one second older than the newest written.
fn assert_loses_at_most_a_second(read: &[LogMessage], written: &[(&str, u64, serde_json::Value)]) {
    assert!(read.len() <= written.len());
    for (got, want) in read.iter().zip(written) {
        assert_eq!(
            (got.topic.as_str(), got.vehicle_time_ns, &got.value),
            (want.0, want.1, &want.2)
        );
    }
    let newest = written.last().map_or(0, |w| w.1);
    let must_have = written.iter().filter(|w| w.1 + SECOND_NS <= newest).count();
    assert!(
        read.len() >= must_have,
        "read {} records, but {} are older than newest - 1 s (newest at {} ns)",
        read.len(),
        must_have,
        newest
    );
}

#[test]
fn killed_writer_loses_at_most_the_last_second() {
    let file = KillableFile::default();
    let mut log = FlightLogWriter::create(file.clone(), &meta()).unwrap();
    let topics = ["estimate", "command", "mode", "event"];
    let ids: Vec<_> = topics.iter().map(|t| log.channel(t).unwrap()).collect();
    let mut written = Vec::new();
    let mut kills = 0;

    // 10 s at 50 Hz; kill the process (in thought) after every 7th cycle.
    for cycle in 0..500u64 {
        for (topic, t, value) in cycle_records(cycle) {
            let id = ids[topics.iter().position(|x| *x == topic).unwrap()];
            log.write(id, t, &value).unwrap();
            written.push((topic, t, value));
        }
        if cycle % 7 != 3 {
            continue;
        }
        kills += 1;
        let disk = file.0.borrow();
        let all = disk.written.get_ref();
        let persisted = disk.persisted.len();
        assert!(all.starts_with(&disk.persisted), "the writer only appends");
        // The kill may land anywhere between the last flush and the last write.
        let mut cuts: Vec<usize> = (persisted..=all.len()).step_by(97).collect();
        cuts.extend([
            persisted,
            persisted + 1,
            all.len().saturating_sub(1),
            all.len(),
        ]);
        for cut in cuts
            .into_iter()
            .filter(|&c| c >= persisted && c <= all.len())
        {
            let contents = read_log(&all[..cut]).unwrap();
            assert_eq!(contents.end, LogEnd::Truncated, "cut at {cut}");
            assert_eq!(contents.meta, Some(meta()));
            assert_loses_at_most_a_second(&contents.messages, &written);
        }
    }
    assert!(kills > 70);
    // No finish(): the process is gone.
    std::mem::forget(log);
}

#[test]
fn killed_writer_with_a_short_flush_interval_loses_less() {
    let file = KillableFile::default();
    let options = WriterOptions {
        flush_interval_ns: 100_000_000,
        ..WriterOptions::default()
    };
    let mut log = FlightLogWriter::create_with_options(file.clone(), &meta(), options).unwrap();
    let estimate = log.channel("estimate").unwrap();
    for cycle in 0..250u64 {
        log.write(estimate, cycle * CYCLE_NS, &json!({"cycle": cycle}))
            .unwrap();
    }
    let persisted = file.0.borrow().persisted.clone();
    std::mem::forget(log);
    let contents = read_log(&persisted).unwrap();
    let last = contents.messages.last().unwrap().vehicle_time_ns;
    assert!(
        249 * CYCLE_NS - last < 100_000_000,
        "last persisted at {last} ns"
    );
}

#[test]
fn killed_writer_on_a_real_file_is_read_from_disk() {
    // Removed when the test ends, passed or failed.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");

    let mut log = FlightLogWriter::create_file(&path, &meta(), WriterOptions::default()).unwrap();
    let estimate = log.channel("estimate").unwrap();
    let mut written = Vec::new();
    for cycle in 0..260u64 {
        let value = json!({"cycle": cycle, "depth_m": cycle as f64 * 0.01});
        log.write(estimate, cycle * CYCLE_NS, &value).unwrap();
        written.push(("estimate", cycle * CYCLE_NS, value));
    }
    log.sync().unwrap();
    // Read while the writer is alive, as the ground station would list a log in progress.
    let bytes = std::fs::read(&path).unwrap();
    let contents = read_log(&bytes).unwrap();
    assert_eq!(contents.end, LogEnd::Truncated);
    assert_loses_at_most_a_second(&contents.messages, &written);
    // After sync() everything written so far is in the file, not just the last second.
    assert_eq!(contents.messages.len(), written.len());
    std::mem::forget(log);

    // A flight log is never overwritten by accident.
    assert!(FlightLogWriter::create_file(&path, &meta(), WriterOptions::default()).is_err());
}

#[test]
fn finished_file_log_is_complete_on_disk() {
    // Removed when the test ends, passed or failed.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    let mut log = FlightLogWriter::create_file(&path, &meta(), WriterOptions::default()).unwrap();
    let mode = log.channel("mode").unwrap();
    for cycle in 0..120u64 {
        log.write(mode, cycle * CYCLE_NS, &json!({"mode": "climb"}))
            .unwrap();
    }
    drop(log.finish().unwrap());
    let contents = read_log(&std::fs::read(&path).unwrap()).unwrap();
    assert!(contents.is_complete());
    assert_eq!(contents.messages.len(), 120);
}
