//! HEARTBEAT and telemetry: what the vehicle encodes, decoded by our ground side and by the
//! `mavlink` crate's own reader.

use super::common;

use common::record;
use sepiida_fsw::Event;
use sepiida_fsw::abort::AbortReason;
use sepiida_fsw::mission::{MissionEvent, StepKind};
use sepiida_link::mapping::text_of;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavlinkReader, MavlinkVersion};
use sepiida_link::named_values::ValueKind;
use sepiida_link::{
    GliderMode, GroundConfig, GroundLink, Inbox, TelemetryRates, TelemetryValue, VehicleConfig,
    VehicleLink,
};

fn decode_with_mavlink_crate(bytes: &[u8]) -> MavMessage {
    let mut r = MavlinkReader::new(std::io::Cursor::new(bytes.to_vec()));
    r.read_message::<MavMessage>(MavlinkVersion::V2).unwrap().1
}

#[test]
fn heartbeat_says_submarine_and_maps_every_mode() {
    let expected = [
        (GliderMode::Idle, 1, false, MavState::MAV_STATE_STANDBY),
        (GliderMode::Mission, 2, true, MavState::MAV_STATE_ACTIVE),
        (GliderMode::Complete, 3, false, MavState::MAV_STATE_STANDBY),
        (GliderMode::Abort, 4, true, MavState::MAV_STATE_EMERGENCY),
        (GliderMode::Surfaced, 5, false, MavState::MAV_STATE_CRITICAL),
    ];
    for (name, custom, armed, status) in expected {
        let mut link = VehicleLink::new(VehicleConfig::default());
        let mut out = Vec::new();
        link.telemetry(0.0, name, &record(0.0, name, vec![]), &mut out);
        let MavMessage::HEARTBEAT(hb) = decode_with_mavlink_crate(&out[0]) else {
            panic!("first frame is not a heartbeat")
        };
        assert_eq!(hb.mavtype, MavType::MAV_TYPE_SUBMARINE);
        assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_GENERIC);
        assert_eq!(hb.custom_mode, custom, "{name:?}");
        assert!(
            hb.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        );
        assert_eq!(
            hb.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            armed,
            "{name:?}"
        );
        assert_eq!(hb.system_status, status, "{name:?}");
        assert_eq!(GliderMode::from_custom_mode(custom), Some(name));
    }
}

#[test]
fn telemetry_round_trips_into_the_ground_view() {
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut ground = GroundLink::new(GroundConfig::default());
    let mut out = Vec::new();
    link.telemetry(
        12.5,
        GliderMode::Mission,
        &record(12.5, GliderMode::Mission, vec![]),
        &mut out,
    );
    let mut inbox = Inbox::default();
    for d in &out {
        ground.receive(12.5, d, &mut inbox);
    }
    assert_eq!(ground.stats().crc_errors, 0);
    let v = ground.view();
    assert_eq!(v.mode, Some(GliderMode::Mission));
    assert!(v.armed);
    assert_eq!(v.system_status, Some(MavState::MAV_STATE_ACTIVE));
    assert!((v.pitch_rad.unwrap() + 0.3).abs() < 1e-6);
    assert!((v.pitch_rate_rad_s.unwrap() - 0.02).abs() < 1e-6);
    assert!((v.depth_m.unwrap() - 4.25).abs() < 1e-6);
    assert!((v.depth_rate_m_s.unwrap() - 0.12).abs() < 1e-6);
    assert!((v.pressure_hpa.unwrap() - 1430.0).abs() < 1e-3);
    assert!((v.battery_v.unwrap() - 11.7).abs() < 1e-3);
    assert_eq!(v.pitch_healthy, Some(true));
    // The record's depth estimate is stale: the pressure sensor is reported unhealthy.
    assert_eq!(v.depth_healthy, Some(false));
    assert!((v.mass_cm().unwrap() - 3.0).abs() < 1e-5);
    assert!((v.bladder_cm3().unwrap() - 48.0).abs() < 1e-3);
    use TelemetryValue as T;
    let value = |what| v.value(what).unwrap_or_else(|| panic!("no {what}"));
    assert!((value(T::MassCmd) - 3.1).abs() < 1e-5);
    assert!((value(T::BladderCmd) - 50.0).abs() < 1e-3);
    assert!((value(T::CtlP) - 1.0).abs() < 1e-5);
    assert!((value(T::CtlDemand) - 1.1).abs() < 1e-5);
    assert!((value(T::PitchRef) + 0.35f32.to_degrees()).abs() < 1e-4);
    assert_eq!(value(T::Step), 2.0);
    assert_eq!(value(T::Missed), 3.0);

    // Independently: the mavlink crate decodes the same bytes.
    let msgs: Vec<MavMessage> = out.iter().map(|d| decode_with_mavlink_crate(d)).collect();
    let att = msgs.iter().find_map(|m| match m {
        MavMessage::ATTITUDE(a) => Some(a.time_boot_ms),
        _ => None,
    });
    assert_eq!(att, Some(12_500));
    assert!(msgs.iter().any(
        |m| matches!(m, MavMessage::SCALED_PRESSURE(p) if (p.press_abs - 1430.0).abs() < 1e-3)
    ));
    assert!(
        msgs.iter()
            .any(|m| matches!(m, MavMessage::VFR_HUD(h) if (h.alt + 4.25).abs() < 1e-6))
    );
    assert!(
        msgs.iter()
            .any(|m| matches!(m, MavMessage::SYS_STATUS(s) if s.voltage_battery == 11_700))
    );
}

/// Every value of the table, sent by the vehicle end and read by the ground end: each
/// arrives under its wire name, in the table's order, with the value the mavlink crate reads
/// from the same bytes.
#[test]
fn every_named_value_goes_from_the_vehicle_to_the_ground_view() {
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut ground = GroundLink::new(GroundConfig::default());
    let mut out = Vec::new();
    // This record has a running controller, a reference and a pump report: every value is due.
    let rec = record(3.0, GliderMode::Mission, vec![]);
    link.telemetry(3.0, GliderMode::Mission, &rec, &mut out);
    let mut inbox = Inbox::default();
    for d in &out {
        ground.receive(3.0, d, &mut inbox);
    }
    let sent: Vec<(String, f32)> = out
        .iter()
        .filter_map(|d| match decode_with_mavlink_crate(d) {
            MavMessage::NAMED_VALUE_FLOAT(n) => Some((text_of(&n.name), n.value)),
            _ => None,
        })
        .collect();
    let names: Vec<&str> = sent.iter().map(|(n, _)| n.as_str()).collect();
    let table: Vec<&str> = TelemetryValue::all()
        .map(TelemetryValue::wire_name)
        .collect();
    assert_eq!(names, table);
    let v = ground.view();
    for ((name, value), what) in sent.iter().zip(TelemetryValue::all()) {
        assert_eq!(TelemetryValue::from_wire(name), Some(what));
        assert_eq!(v.value(what), Some(*value), "{what}");
        if what.spec().kind != ValueKind::Real {
            assert_eq!(value.fract(), 0.0, "{what} = {value} is not whole");
        }
    }
    assert_eq!(v.named.len(), table.len());

    // Without a controller, a reference or a pump report, only what is always sent goes.
    let bare = sepiida_fsw::CycleRecord {
        reference: None,
        controller: None,
        bladder_volume_m3: None,
        step: None,
        mass_position_m: None,
        ..rec
    };
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut ground = GroundLink::new(GroundConfig::default());
    out.clear();
    link.telemetry(3.0, GliderMode::Idle, &bare, &mut out);
    for d in &out {
        ground.receive(3.0, d, &mut inbox);
    }
    let got: Vec<TelemetryValue> = ground.view().named.keys().copied().collect();
    use TelemetryValue as T;
    assert_eq!(
        got,
        [
            T::MassCm,
            T::MassCmd,
            T::BladderCmd,
            T::DepthM,
            T::Step,
            T::Missed
        ]
    );
    assert_eq!(ground.view().value(T::Step), Some(-1.0));
    // The mass position falls back to the command when the actuator reports none.
    assert!((ground.view().mass_cm().unwrap() - 3.1).abs() < 1e-5);
}

#[test]
fn streams_follow_their_rates_over_a_second_of_cycles() {
    let rates = TelemetryRates {
        attitude_hz: 10.0,
        ..TelemetryRates::default()
    };
    let mut link = VehicleLink::new(VehicleConfig {
        rates,
        ..VehicleConfig::default()
    });
    let mut msgs = Vec::new();
    for k in 0..50 {
        let t = k as f64 * 0.02;
        link.telemetry_messages(
            t,
            GliderMode::Idle,
            &record(t, GliderMode::Idle, vec![]),
            &mut msgs,
        );
    }
    let count = |f: fn(&MavMessage) -> bool| msgs.iter().filter(|m| f(m)).count();
    assert_eq!(count(|m| matches!(m, MavMessage::HEARTBEAT(_))), 1);
    assert_eq!(count(|m| matches!(m, MavMessage::SYS_STATUS(_))), 1);
    assert_eq!(count(|m| matches!(m, MavMessage::ATTITUDE(_))), 10);
    assert_eq!(count(|m| matches!(m, MavMessage::VFR_HUD(_))), 2);
    assert_eq!(count(|m| matches!(m, MavMessage::SCALED_PRESSURE(_))), 2);

    // A rate of 0 turns a stream off.
    let rates = TelemetryRates {
        attitude_hz: 0.0,
        ..TelemetryRates::default()
    };
    let mut link = VehicleLink::new(VehicleConfig {
        rates,
        ..VehicleConfig::default()
    });
    let mut msgs = Vec::new();
    link.telemetry_messages(
        0.0,
        GliderMode::Idle,
        &record(0.0, GliderMode::Idle, vec![]),
        &mut msgs,
    );
    assert!(!msgs.iter().any(|m| matches!(m, MavMessage::ATTITUDE(_))));
}

#[test]
fn aborts_and_mission_events_become_statustext() {
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut ground = GroundLink::new(GroundConfig::default());
    let events = vec![
        Event::Mission(MissionEvent::StepStarted {
            index: 1,
            kind: StepKind::Dive,
        }),
        Event::Abort(AbortReason::Overdepth { depth_m: 61.0 }),
    ];
    let mut out = Vec::new();
    link.telemetry(
        3.0,
        GliderMode::Abort,
        &record(3.0, GliderMode::Abort, events),
        &mut out,
    );
    let mut inbox = Inbox::default();
    for d in &out {
        ground.receive(3.0, d, &mut inbox);
    }
    assert_eq!(inbox.texts.len(), 2);
    assert_eq!(inbox.texts[0].severity, MavSeverity::MAV_SEVERITY_INFO);
    assert_eq!(inbox.texts[0].text, "step 1 started: dive");
    assert_eq!(inbox.texts[1].severity, MavSeverity::MAV_SEVERITY_EMERGENCY);
    assert_eq!(inbox.texts[1].text, "ABORT OVERDEPTH: overdepth: 61.0 m");
    // The statustexts come before the heartbeat of the same cycle.
    assert!(matches!(
        decode_with_mavlink_crate(&out[0]),
        MavMessage::STATUSTEXT(_)
    ));
}

#[test]
fn device_faults_every_cycle_are_reported_once_per_five_seconds() {
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut msgs = Vec::new();
    for k in 0..500 {
        let t = k as f64 * 0.02; // 10 s at 50 Hz
        let ev = vec![Event::DeviceFault(sepiida_fsw::Device::Pressure)];
        link.telemetry_messages(
            t,
            GliderMode::Idle,
            &record(t, GliderMode::Idle, ev),
            &mut msgs,
        );
    }
    let texts = msgs
        .iter()
        .filter(|m| matches!(m, MavMessage::STATUSTEXT(_)))
        .count();
    assert_eq!(texts, 2);
}

#[test]
fn long_statustext_is_chunked_and_reassembled() {
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut ground = GroundLink::new(GroundConfig::default());
    let reason = AbortReason::MissionOvertime {
        elapsed_s: 123456.0,
        limit_s: 100000.0,
    };
    let long = Event::Abort(reason.clone());
    let mut out = Vec::new();
    let mut rec = record(1.0, GliderMode::Abort, vec![long]);
    rec.events.push(Event::TareRefused { depth_m: 12.0 });
    link.telemetry(1.0, GliderMode::Abort, &rec, &mut out);
    let mut inbox = Inbox::default();
    for d in &out {
        ground.receive(1.0, d, &mut inbox);
    }
    let want = format!("ABORT MISSION_OVERTIME: {reason}");
    assert!(
        want.len() > 50,
        "the test needs a text longer than one chunk"
    );
    assert_eq!(inbox.texts[0].text, want);
    assert_eq!(
        inbox.texts[1].text,
        "tare refused at 12.0 m: not at the surface"
    );
}

#[test]
fn a_chunk_boundary_inside_a_multibyte_character_loses_nothing() {
    // Regression: chunks were cut at character boundaries and the first short chunk ended the
    // message, so text after a '±' near byte 50 was lost. Chunks are now 50 raw bytes, the
    // vehicle sends ASCII (`±` as `+/-`), and the ground side decodes after reassembly, so a
    // vehicle that does send UTF-8 split inside a character is read whole too.
    for pad in 44..56 {
        let text = format!(
            "{}± then the rest of a long refusal reason, which must arrive whole",
            "x".repeat(pad)
        );
        let ascii = sepiida_link::mapping::ascii_safe(&text).into_owned();
        assert!(ascii.is_ascii() && ascii.contains("+/-"), "{ascii}");
        let chunks = sepiida_link::mapping::statustext(MavSeverity::MAV_SEVERITY_WARNING, &text, 7);
        let mut bytes = Vec::new();
        for (i, c) in chunks.iter().enumerate() {
            let MavMessage::STATUSTEXT(s) = c else {
                panic!("{c:?}")
            };
            let raw: &[u8] = &s.text[..];
            let len = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
            assert_eq!(
                len == 50,
                i + 1 < chunks.len(),
                "pad {pad}: only the last chunk is short"
            );
            bytes.extend_from_slice(&raw[..len]);
        }
        assert_eq!(String::from_utf8(bytes).unwrap(), ascii, "pad {pad}");

        // Our ground side puts UTF-8 chunks cut at raw 50-byte boundaries back together.
        let mut utf8_chunks = Vec::new();
        for (seq, piece) in text.as_bytes().chunks(50).enumerate() {
            let mut data = [0u8; 50];
            data[..piece.len()].copy_from_slice(piece);
            utf8_chunks.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_WARNING,
                text: sepiida_link::mavlink::types::CharArray::new(data),
                id: 7,
                chunk_seq: seq as u8,
            }));
        }
        if text.len() % 50 == 0 {
            utf8_chunks.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_WARNING,
                text: sepiida_link::mapping::chars(""),
                id: 7,
                chunk_seq: (text.len() / 50) as u8,
            }));
        }
        let mut ground = GroundLink::new(GroundConfig::default());
        // Frames as a vehicle (system 1, autopilot component) would send them.
        let mut vehicle = sepiida_link::Encoder::new(1, 1, None);
        let mut inbox = Inbox::default();
        for c in &utf8_chunks {
            let frame = vehicle.encode(c, None, 1.0);
            ground.receive(1.0, &frame, &mut inbox);
        }
        assert_eq!(
            inbox.texts.last().map(|t| t.text.as_str()),
            Some(text.as_str()),
            "pad {pad}"
        );
    }
}
