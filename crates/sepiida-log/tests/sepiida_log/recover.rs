//! `recover` turns a killed log into a finished, indexed one with the same messages.

use std::io::Cursor;

use sepiida_log::{FlightLogWriter, LogEnd, LogMeta, WriterOptions, read_log, recover};
use serde_json::json;

/// A log of 5 s at 50 Hz on two channels, and whether it was finished or abandoned the way a
/// killed process leaves it (flushed chunks only, no summary).
fn log(finish: bool) -> Vec<u8> {
    let mut buffer = Vec::new();
    let mut log = FlightLogWriter::create_with_options(
        Cursor::new(&mut buffer),
        &LogMeta {
            vehicle: "sepiida-1".into(),
            ..LogMeta::default()
        },
        WriterOptions::default(),
    )
    .unwrap();
    let a = log.channel("estimate").unwrap();
    let b = log.channel("event").unwrap();
    for i in 0..250u64 {
        log.write(
            a,
            i * 20_000_000,
            &json!({"i": i, "depth_m": i as f64 * 0.01}),
        )
        .unwrap();
        if i % 50 == 0 {
            log.write(b, i * 20_000_000, &json!({"tick": i})).unwrap();
        }
    }
    if finish {
        log.finish().unwrap();
    } else {
        std::mem::forget(log);
    }
    buffer
}

fn raw(c: &sepiida_log::LogContents) -> Vec<(String, u32, u64, serde_json::Value)> {
    c.messages
        .iter()
        .map(|m| (m.topic.clone(), m.sequence, m.log_time_ns, m.value.clone()))
        .collect()
}

#[test]
fn a_killed_log_becomes_finished_with_the_same_messages() {
    let killed = log(false);
    let before = read_log(&killed).unwrap();
    assert_eq!(before.end, LogEnd::Truncated);
    // The open chunk (the last half second) was never written.
    assert!(before.messages.len() >= 220 && before.messages.len() < 255);
    assert!(
        mcap::Summary::read(&killed).is_err() || mcap::Summary::read(&killed).unwrap().is_none()
    );

    let (done, out) = recover(&killed, Cursor::new(Vec::new())).unwrap();
    let fixed = out.into_inner();
    assert_eq!(done.input_end, LogEnd::Truncated);
    assert_eq!(done.messages as usize, before.messages.len());
    assert_eq!((done.channels, done.metadata), (2, 2));
    let after = read_log(&fixed).unwrap();
    assert!(after.is_complete());
    assert_eq!(raw(&after), raw(&before));
    assert_eq!(after.meta, before.meta);
    assert_eq!(after.clock, before.clock);
    // Indexed: the summary a seeking reader starts from is there and counts every message.
    let summary = mcap::Summary::read(&fixed).unwrap().expect("a summary");
    assert_eq!(
        summary.stats.unwrap().message_count as usize,
        before.messages.len()
    );
    assert!(!summary.chunk_indexes.is_empty());
}

#[test]
fn recovering_a_finished_log_changes_nothing_that_matters() {
    let finished = log(true);
    let (done, out) = recover(&finished, Cursor::new(Vec::new())).unwrap();
    assert_eq!(done.input_end, LogEnd::Complete);
    assert_eq!(
        raw(&read_log(&out.into_inner()).unwrap()),
        raw(&read_log(&finished).unwrap())
    );
}

#[test]
fn not_a_log_is_refused() {
    assert!(matches!(
        recover(b"hello world", Cursor::new(Vec::new())),
        Err(sepiida_log::LogError::NotMcap)
    ));
}
