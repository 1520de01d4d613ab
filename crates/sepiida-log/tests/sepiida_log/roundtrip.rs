//! A finished log reads back whole, is indexed for the standard MCAP readers, and the writer
//! refuses what a reader could not use.

use std::collections::BTreeMap;
use std::io::Cursor;

use sepiida_log::{FlightLogWriter, LogEnd, LogError, LogMeta, read_log};
use serde::Serialize;

#[derive(Serialize)]
struct Estimate {
    cycle: u64,
    depth_m: f64,
    pitch_rad: f64,
    w_m_s: f64,
}

#[derive(Serialize)]
struct Command {
    cycle: u64,
    mass_position_m: f64,
    ballast_m3: f64,
    mode: &'static str,
}

fn meta() -> LogMeta {
    LogMeta {
        vehicle: "sepiida-1".into(),
        software_version: "0.1.0".into(),
        started_at: "2026-11-30T09:00:00Z".into(),
        extra: BTreeMap::from([("scenario".into(), "sawtooth".into())]),
    }
}

const STEP_NS: u64 = 10_000_000; // 100 Hz

/// 10 000 records on two channels, alternating, 5 000 each over 50 s of log time.
fn ten_thousand_records() -> Vec<u8> {
    let mut log = FlightLogWriter::create(Cursor::new(Vec::new()), &meta()).unwrap();
    let estimate = log.channel("estimate").unwrap();
    let command = log.channel("command").unwrap();
    for cycle in 0..5_000u64 {
        let t = cycle * STEP_NS;
        let e = Estimate {
            cycle,
            depth_m: cycle as f64 * 1e-3,
            pitch_rad: -0.4 + cycle as f64 * 1e-6,
            w_m_s: 0.1,
        };
        log.write(estimate, t, &e).unwrap();
        let c = Command {
            cycle,
            mass_position_m: 0.01 * (cycle % 7) as f64,
            ballast_m3: -1e-4,
            mode: if cycle < 2_500 { "dive" } else { "climb" },
        };
        log.write(command, t, &c).unwrap();
    }
    assert_eq!(log.message_count(estimate), Some(5_000));
    log.finish().unwrap().into_inner()
}

#[test]
fn ten_thousand_records_read_back_in_order() {
    let bytes = ten_thousand_records();
    let contents = read_log(&bytes).unwrap();
    assert_eq!(contents.end, LogEnd::Complete);
    assert_eq!(contents.meta, Some(meta()));
    assert_eq!(contents.messages.len(), 10_000);
    let topics: Vec<_> = contents.channels.iter().map(|c| c.topic.as_str()).collect();
    assert_eq!(topics, ["estimate", "command"]);
    assert!(contents.channels.iter().all(|c| c.message_count == 5_000));
    assert_eq!(
        contents.channels[0].schema,
        Some(serde_json::json!({"type": "object"}))
    );

    for (i, message) in contents.messages.iter().enumerate() {
        let cycle = (i / 2) as u64;
        assert_eq!(message.vehicle_time_ns, cycle * STEP_NS);
        assert_eq!(message.sequence as u64, cycle);
        assert_eq!(message.value["cycle"], cycle);
        if i % 2 == 0 {
            assert_eq!(message.topic, "estimate");
            // Floats go through JSON and back exactly (serde_json prints the shortest
            // representation that round-trips).
            assert_eq!(message.value["depth_m"].as_f64(), Some(cycle as f64 * 1e-3));
            assert_eq!(
                message.value["pitch_rad"].as_f64(),
                Some(-0.4 + cycle as f64 * 1e-6)
            );
        } else {
            assert_eq!(message.topic, "command");
            let mode = if cycle < 2_500 { "dive" } else { "climb" };
            assert_eq!(message.value["mode"], mode);
        }
    }
    assert_eq!(contents.topic("command").count(), 5_000);
}

#[test]
fn finished_log_is_indexed_for_the_mcap_summary_reader() {
    let bytes = ten_thousand_records();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, 10_000);
    assert_eq!(stats.channel_count, 2);
    // `sepiida.log` and `sepiida.clock`.
    assert_eq!(stats.metadata_count, 2);
    let offset = read_log(&bytes)
        .unwrap()
        .clock
        .expect("a clock record")
        .offset_ns;
    assert_eq!(stats.message_start_time, offset);
    assert_eq!(stats.message_end_time, offset + 4_999 * STEP_NS);
    let by_topic: BTreeMap<_, _> = stats
        .channel_message_counts
        .iter()
        .map(|(id, n)| (summary.channels[id].topic.clone(), *n))
        .collect();
    assert_eq!(
        by_topic,
        BTreeMap::from([("command".into(), 5_000), ("estimate".into(), 5_000)])
    );

    // One chunk per half second of log time (the flush interval), each with message indexes
    // that point at real messages.
    assert!(
        (99..=101).contains(&summary.chunk_indexes.len()),
        "{} chunks",
        summary.chunk_indexes.len()
    );
    let mut indexed = 0;
    for chunk in &summary.chunk_indexes {
        assert_eq!(chunk.compression, "");
        let indexes = summary.read_message_indexes(&bytes, chunk).unwrap();
        indexed += indexes.values().map(Vec::len).sum::<usize>();
    }
    assert_eq!(indexed, 10_000);
    assert_eq!(summary.metadata_indexes.len(), 2);
    assert_eq!(summary.metadata_indexes[0].name, "sepiida.log");
    assert_eq!(summary.metadata_indexes[1].name, "sepiida.clock");

    // The MCAP crate's own streaming reader reads the whole file without complaint.
    let streamed = mcap::MessageStream::new(&bytes)
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(streamed.len(), 10_000);
    assert_eq!(streamed[1].channel.message_encoding, "json");
    assert_eq!(
        streamed[1].channel.schema.as_ref().unwrap().encoding,
        "jsonschema"
    );
}

#[test]
fn garbage_is_not_an_mcap_file() {
    for garbage in [
        &b"this is not a flight log, just some text that is long enough"[..],
        br#"{"estimate": {"depth_m": 1.0}}"#,
        b"abc",
        &[0u8; 4096],
    ] {
        let err = read_log(garbage).unwrap_err();
        assert!(matches!(err, LogError::NotMcap), "{err:?}");
        assert_eq!(
            err.to_string(),
            "not an MCAP file (the first bytes are not the MCAP magic)"
        );
    }
}

#[test]
fn an_empty_file_is_an_empty_truncated_log() {
    // What a process killed right after creating the file leaves.
    let contents = read_log(&[]).unwrap();
    assert_eq!(contents.end, LogEnd::Truncated);
    assert!(contents.messages.is_empty());
}

#[test]
fn records_must_be_json_objects() {
    let mut log = FlightLogWriter::create(Cursor::new(Vec::new()), &meta()).unwrap();
    let events = log.channel("event").unwrap();
    let err = log.write(events, 0, &1.5_f64).unwrap_err();
    assert!(
        matches!(err, LogError::NotAnObject { ref topic } if topic == "event"),
        "{err}"
    );
    assert!(log.write(events, 0, "surfaced").is_err());
    // A failed write takes no sequence number.
    log.write(events, 0, &serde_json::json!({"kind": "surfaced"}))
        .unwrap();
    let bytes = log.finish().unwrap().into_inner();
    let contents = read_log(&bytes).unwrap();
    assert_eq!(contents.messages.len(), 1);
    assert_eq!(contents.messages[0].sequence, 0);
}

#[test]
fn a_topic_registered_twice_is_one_channel() {
    let mut log = FlightLogWriter::create(Cursor::new(Vec::new()), &meta()).unwrap();
    let a = log.channel("mode").unwrap();
    let b = log.channel("mode").unwrap();
    assert_eq!(a, b);
    let schema = serde_json::json!({
        "type": "object",
        "properties": {"depth_m": {"type": "number"}}
    });
    let typed = log
        .channel_with_schema("estimate", "sepiida.Estimate", &schema)
        .unwrap();
    assert_ne!(a, typed);
    log.write(a, 0, &serde_json::json!({"mode": "dive"}))
        .unwrap();
    log.write(b, 1, &serde_json::json!({"mode": "climb"}))
        .unwrap();
    log.write(typed, 1, &serde_json::json!({"depth_m": 3.0}))
        .unwrap();
    let contents = read_log(&log.finish().unwrap().into_inner()).unwrap();
    let sequences: Vec<_> = contents.topic("mode").map(|m| m.sequence).collect();
    assert_eq!(sequences, [0, 1]);
    let estimate = &contents.channels[1];
    assert_eq!(estimate.schema_name, "sepiida.Estimate");
    assert_eq!(estimate.schema, Some(schema));
}

#[test]
fn reserved_metadata_key_is_refused() {
    let meta = LogMeta {
        extra: BTreeMap::from([("started_at".into(), "yesterday".into())]),
        ..meta()
    };
    let err = FlightLogWriter::create(Cursor::new(Vec::new()), &meta)
        .err()
        .unwrap();
    assert!(matches!(err, LogError::ReservedMetadataKey(_)), "{err}");
}

#[test]
fn dropping_the_writer_still_finishes_the_log() {
    // Drop runs on unwinding too, so a panicking host process still leaves a complete file.
    let mut buffer = Vec::new();
    {
        let mut log = FlightLogWriter::create(Cursor::new(&mut buffer), &meta()).unwrap();
        let c = log.channel("estimate").unwrap();
        log.write(c, 5, &serde_json::json!({"depth_m": 1.0}))
            .unwrap();
    }
    let contents = read_log(&buffer).unwrap();
    assert!(contents.is_complete());
    assert_eq!(contents.messages.len(), 1);
}
