//! Closed chunks are put on the disk by a background thread, at a bounded rate.

use std::time::{Duration, Instant};

use sepiida_log::{FlightLogWriter, LogMeta, WriterOptions};
use serde_json::json;

/// A log file's path in a scratch folder of its own, removed when the test ends (passed or
/// failed) with the folder.
fn scratch(tag: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{tag}.mcap"));
    (dir, path)
}

/// Wait (up to a minute: a loaded disk is slow) until the sync thread has covered every
/// closed chunk; the syncs it took.
fn wait_until_covered(log: &FlightLogWriter<std::fs::File>) -> u64 {
    let start = Instant::now();
    loop {
        let (closed, covered) = log.background_sync_coverage();
        if (closed > 0 && covered == closed) || start.elapsed() > Duration::from_secs(60) {
            return log.background_syncs().0;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn each_closed_chunk_is_synced_when_written_at_the_pace_of_a_flight() {
    let (_dir, path) = scratch("sync-paced");
    let options = WriterOptions {
        flush_interval_ns: 50_000_000,
        sync_interval: Some(Duration::from_millis(20)),
        ..WriterOptions::default()
    };
    let mut log = FlightLogWriter::create_file(&path, &LogMeta::default(), options).unwrap();
    let ch = log.channel("x").unwrap();
    // 0.6 s of records at 100 Hz in real time: a chunk closes every 50 ms, 11 in all, each
    // more than the sync interval after the last.
    for i in 0..60u64 {
        log.write(ch, i * 10_000_000, &json!({"i": i})).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    let syncs = wait_until_covered(&log);
    let (closed, covered) = log.background_sync_coverage();
    assert_eq!(closed, 11, "a chunk every 50 ms of log time");
    assert_eq!(covered, closed, "every closed chunk is on the disk");
    // On an idle machine each chunk gets its own sync; on a loaded one a slow sync absorbs
    // the requests that came meanwhile, so only the bounds are the writer's.
    assert!(
        (1..=closed).contains(&syncs),
        "{syncs} syncs for {closed} chunks"
    );
    assert_eq!(log.background_syncs().1, 0, "no sync failed");
    log.finish().unwrap();
}

#[test]
fn a_fast_writer_does_not_sync_faster_than_the_interval() {
    let (_dir, path) = scratch("sync-fast");
    let options = WriterOptions {
        flush_interval_ns: 1_000_000,
        sync_interval: Some(Duration::from_millis(100)),
        ..WriterOptions::default()
    };
    let mut log = FlightLogWriter::create_file(&path, &LogMeta::default(), options).unwrap();
    let ch = log.channel("x").unwrap();
    // A lockstep simulation: thousands of chunks as fast as the machine writes them.
    let start = Instant::now();
    for i in 0..3000u64 {
        log.write(ch, i * 1_000_000, &json!({"i": i})).unwrap();
    }
    let syncs = wait_until_covered(&log);
    // However long the writing took on this machine, at most one sync began per interval.
    let bound = start.elapsed().as_millis() as u64 / 100 + 1;
    let (closed, covered) = log.background_sync_coverage();
    assert!(closed >= 2999, "{closed} chunks closed");
    assert_eq!(covered, closed, "every closed chunk is on the disk");
    assert!(
        (1..=bound).contains(&syncs),
        "{syncs} syncs in {:?} (at most {bound})",
        start.elapsed()
    );
    log.finish().unwrap();
}

#[test]
fn no_background_syncs_when_turned_off() {
    let (_dir, path) = scratch("sync-off");
    let options = WriterOptions {
        flush_interval_ns: 0,
        sync_interval: None,
        ..WriterOptions::default()
    };
    let mut log = FlightLogWriter::create_file(&path, &LogMeta::default(), options).unwrap();
    let ch = log.channel("x").unwrap();
    for i in 0..100u64 {
        log.write(ch, i, &json!({"i": i})).unwrap();
    }
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(log.background_syncs(), (0, 0));
    log.finish().unwrap();
}
