//! A log cut at any byte reads as a prefix of its messages, and damaged bytes never panic.

use std::io::Cursor;

use sepiida_log::{FlightLogWriter, LogContents, LogEnd, LogMeta, WriterOptions, read_log};
use serde_json::json;

/// A small log of 60 records on two channels with a chunk every 0.1 s, so that cuts land in
/// every part of the file: magic, header, metadata, chunks, message indexes, summary, footer.
fn small_log(finish: bool) -> Vec<u8> {
    let meta = LogMeta {
        vehicle: "sepiida-1".into(),
        ..LogMeta::default()
    };
    let options = WriterOptions {
        flush_interval_ns: 100_000_000,
        ..WriterOptions::default()
    };
    let mut buffer = Vec::new();
    let mut log =
        FlightLogWriter::create_with_options(Cursor::new(&mut buffer), &meta, options).unwrap();
    let estimate = log.channel("estimate").unwrap();
    let event = log.channel("event").unwrap();
    for cycle in 0..50u64 {
        let t = cycle * 20_000_000;
        log.write(estimate, t, &json!({"cycle": cycle, "depth_m": 0.5}))
            .unwrap();
        if cycle.is_multiple_of(5) {
            log.write(event, t, &json!({"cycle": cycle, "event": "tick"}))
                .unwrap();
        }
    }
    if finish {
        log.finish().unwrap();
    } else {
        log.flush().unwrap();
        std::mem::forget(log);
    }
    buffer
}

fn assert_prefix(cut: &LogContents, full: &LogContents) {
    assert!(cut.messages.len() <= full.messages.len());
    assert_eq!(cut.messages[..], full.messages[..cut.messages.len()]);
}

#[test]
fn every_truncation_of_a_finished_log_reads_as_a_prefix() {
    let bytes = small_log(true);
    let full = read_log(&bytes).unwrap();
    assert!(full.is_complete());
    assert_eq!(full.messages.len(), 60);

    let mut previous = 0;
    for len in 0..bytes.len() {
        let cut = read_log(&bytes[..len]).unwrap_or_else(|e| panic!("cut at {len}: {e}"));
        assert_eq!(cut.end, LogEnd::Truncated, "cut at {len}");
        assert_prefix(&cut, &full);
        assert!(cut.messages.len() >= previous, "cut at {len} lost messages");
        previous = cut.messages.len();
    }
    // Only the footer and summary are missing near the end: every message is there.
    assert_eq!(previous, 60);
}

#[test]
fn every_truncation_of_a_killed_log_reads_as_a_prefix() {
    let bytes = small_log(false);
    let full = read_log(&bytes).unwrap();
    assert_eq!(full.end, LogEnd::Truncated);
    assert_eq!(full.messages.len(), 60);
    for len in 0..bytes.len() {
        let cut = read_log(&bytes[..len]).unwrap();
        assert_eq!(cut.end, LogEnd::Truncated, "cut at {len}");
        assert_prefix(&cut, &full);
    }
}

#[test]
fn damaged_bytes_never_panic_and_never_invent_messages() {
    let bytes = small_log(true);
    let full = read_log(&bytes).unwrap();
    // Flip each byte in turn (past the magic, which is checked up front) two ways.
    for i in 8..bytes.len() {
        for flip in [0x01u8, 0xff] {
            let mut damaged = bytes.clone();
            damaged[i] ^= flip;
            let result = std::panic::catch_unwind(|| read_log(&damaged));
            let Ok(result) = result else {
                panic!("read_log panicked with byte {i} ^ {flip:#04x}");
            };
            // A flipped byte inside a chunk fails its CRC, so the messages read are still the
            // log's own; a flipped length or opcode may cut reading short or be an error.
            // (`vehicle_time_ns` is derived from the clock metadata record, which MCAP does
            // not checksum on its own: a flip there changes the derived time, not a message.)
            let raw = |m: &sepiida_log::LogMessage| {
                (
                    m.topic.clone(),
                    m.channel_id,
                    m.sequence,
                    m.log_time_ns,
                    m.value.clone(),
                )
            };
            if let Ok(contents) = result {
                for message in &contents.messages {
                    assert!(
                        full.messages.iter().any(|f| raw(f) == raw(message)),
                        "byte {i} ^ {flip:#04x} produced {message:?}"
                    );
                }
            }
        }
    }
}
