//! A channel registered for a type carries that type's JSON Schema.

use std::io::Cursor;

use sepiida_log::{FlightLogWriter, LogMeta, read_log};

/// A record as the flight software would log it.
#[derive(serde::Serialize, schemars::JsonSchema)]
struct Sample {
    /// Time (s).
    t_s: f64,
    /// Depth (m).
    depth_m: f64,
    /// Which mode.
    mode: Mode,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
enum Mode {
    Idle,
    Dive,
}

#[test]
fn the_schema_names_the_fields_their_types_and_descriptions() {
    let mut log = FlightLogWriter::create(Cursor::new(Vec::new()), &LogMeta::default()).unwrap();
    let ch = log.channel_for::<Sample>("sample").unwrap();
    log.write(
        ch,
        0,
        &Sample {
            t_s: 0.0,
            depth_m: 1.0,
            mode: Mode::Dive,
        },
    )
    .unwrap();
    let _ = Mode::Idle;
    let c = read_log(&log.finish().unwrap().into_inner()).unwrap();
    let channel = &c.channels[0];
    assert_eq!(channel.schema_name, "Sample");
    let s = channel.schema.as_ref().unwrap();
    assert_eq!(s["type"], "object");
    assert_eq!(s["properties"]["depth_m"]["type"], "number");
    assert_eq!(s["properties"]["depth_m"]["description"], "Depth (m).");
    assert_eq!(s["required"], serde_json::json!(["t_s", "depth_m", "mode"]));
    // The enum is a reference into $defs, which Foxglove resolves.
    assert_eq!(s["properties"]["mode"]["$ref"], "#/$defs/Mode");
    assert!(s["$defs"]["Mode"].is_object());
}
