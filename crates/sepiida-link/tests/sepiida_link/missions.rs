//! Item 10: the mission-item protocol gets an answer, never silence. Before, a stock
//! client's `wp list` (MISSION_REQUEST_LIST) waited for a MISSION_COUNT that never came.

use super::unsigned;
use crate::common::Bench;
use sepiida_link::mavlink::dialects::common::*;

fn texts(b: &Bench) -> Vec<String> {
    b.ground
        .view()
        .texts
        .iter()
        .map(|t| t.text.clone())
        .collect()
}

#[test]
fn a_mission_list_request_is_answered_with_count_zero_and_the_way_to_the_mission_file() {
    let mut b = Bench::new();
    for mission_type in [
        MavMissionType::MAV_MISSION_TYPE_MISSION,
        MavMissionType::MAV_MISSION_TYPE_FENCE,
        MavMissionType::MAV_MISSION_TYPE_RALLY,
    ] {
        b.seen.clear();
        b.send(&MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type,
            },
        ));
        let count = b.seen.iter().find_map(|m| match m {
            MavMessage::MISSION_COUNT(c) => Some((c.count, c.mission_type, c.target_system)),
            _ => None,
        });
        assert_eq!(count, Some((0, mission_type, 255)), "{mission_type:?}");
    }
    assert!(
        texts(&b).iter().any(|t| t.contains("/mission.toml")),
        "{:?}",
        texts(&b)
    );
}

#[test]
fn uploads_of_items_and_clearing_are_acknowledged_as_unsupported() {
    let mut b = Bench::new();
    let ack = |b: &Bench| {
        b.seen.iter().find_map(|m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
    };
    b.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 3,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    }));
    assert_eq!(ack(&b), Some(MavMissionResult::MAV_MISSION_UNSUPPORTED));
    b.seen.clear();
    b.send(&MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        target_system: 1,
        target_component: 1,
        ..MISSION_ITEM_INT_DATA::DEFAULT
    }));
    assert_eq!(ack(&b), Some(MavMissionResult::MAV_MISSION_UNSUPPORTED));
    b.seen.clear();
    b.send(&MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert_eq!(ack(&b), Some(MavMissionResult::MAV_MISSION_UNSUPPORTED));
    b.seen.clear();
    b.send(&MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 0,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    assert_eq!(
        ack(&b),
        Some(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)
    );
    assert!(
        texts(&b)
            .iter()
            .any(|t| t.contains("/mission.toml") && t.len() <= 50),
        "{:?}",
        texts(&b)
    );
}

#[test]
fn with_a_key_an_unsigned_item_upload_is_denied() {
    let mut b = Bench::signed_synced();
    b.seen.clear();
    let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 1,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    });
    b.deliver(&unsigned(0, &count));
    let result = b.seen.iter().find_map(|m| match m {
        MavMessage::MISSION_ACK(a) => Some(a.mavtype),
        _ => None,
    });
    assert_eq!(result, Some(MavMissionResult::MAV_MISSION_DENIED));
}
