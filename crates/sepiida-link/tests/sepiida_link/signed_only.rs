//! Item 4: with a key, the vehicle can be told to answer signed peers only, and an unsigned
//! SET_MESSAGE_INTERVAL cannot switch the heartbeat off (nor can a signed one: every ground
//! station counts on it).

use super::{decode, param_list, unsigned};
use crate::common::{self, Bench, key};
use sepiida_link::ftp::MemoryFiles;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{SignatureClock, SigningSetup, VehicleConfig, VehicleLink};

fn heartbeat_off() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 0.0, // HEARTBEAT
        param2: -1.0,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

fn ack(b: &Bench) -> Option<MavResult> {
    b.seen.iter().find_map(|m| match m {
        MavMessage::COMMAND_ACK(a) => Some(a.result),
        _ => None,
    })
}

#[test]
fn signed_only_gives_unsigned_frames_no_answer_at_all() {
    let mut link = VehicleLink::new(VehicleConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 0,
            clock: SignatureClock::from_unix_s(common::unix_now()),
        }),
        allow_unsigned_reads: false,
        ..VehicleConfig::default()
    });
    let mut fsw = common::fsw();
    let mut files = MemoryFiles::new();
    files.insert("/logs/flight-1.mcap", vec![0; 1000]);
    let mut out = Vec::new();
    let reads = [
        param_list(),
        MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
            start: 0,
            end: 0xffff,
            target_system: 1,
            target_component: 1,
        }),
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }),
        heartbeat_off(),
    ];
    for (i, m) in reads.iter().enumerate() {
        let r = link.receive(0.0, &unsigned(i as u8, m), &mut fsw, &mut files, &mut out);
        assert!(!r.signed, "the host must not add an unsigned peer");
        assert_eq!(r.frames, 1);
    }
    let mut streamed = Vec::new();
    link.poll(1.0, &fsw, &mut files, &mut streamed);
    assert!(
        out.is_empty() && streamed.is_empty(),
        "{out:?} {streamed:?}"
    );
    assert_eq!(link.stats().unsigned_refused, reads.len() as u64);
}

#[test]
fn the_heartbeat_cannot_be_switched_off_signed_or_not() {
    let mut b = Bench::signed_synced();
    b.seen.clear();
    b.deliver(&unsigned(0, &heartbeat_off()));
    assert_eq!(ack(&b), Some(MavResult::MAV_RESULT_DENIED));
    b.seen.clear();
    b.send(&heartbeat_off());
    assert_eq!(ack(&b), Some(MavResult::MAV_RESULT_DENIED), "signed, too");
    assert_eq!(b.link.rates().heartbeat_hz, 1.0);
    // And the heartbeat still goes out.
    let mut out = Vec::new();
    let rec = common::record(5.0, sepiida_link::GliderMode::Idle, vec![]);
    b.link
        .telemetry(5.0, sepiida_link::GliderMode::Idle, &rec, &mut out);
    assert!(
        out.iter()
            .flat_map(|d| decode(d))
            .any(|m| matches!(m, MavMessage::HEARTBEAT(_)))
    );
}
