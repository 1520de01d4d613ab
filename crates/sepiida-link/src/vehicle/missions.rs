//! The mission-item protocol (MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_ITEM_INT,
//! MISSION_CLEAR_ALL, …), answered rather than ignored.
//!
//! A glider mission (dives, climbs, yo-yos and holds by depth and pitch, in a TOML file) has
//! no faithful mapping onto waypoint items, so the vehicle does not pretend to hold items:
//! MISSION_REQUEST_LIST is answered with MISSION_COUNT 0 (for every mission type), and a
//! STATUSTEXT says to use `/mission.toml` over MAVLink FTP (`sepiida gcs mission download`
//! and `upload` do; the text fits one STATUSTEXT, for clients that do not reassemble long
//! ones); an upload (MISSION_COUNT, MISSION_ITEM_INT, MISSION_ITEM) gets MISSION_ACK
//! UNSUPPORTED and the same pointer; MISSION_CLEAR_ALL of the mission gets UNSUPPORTED (the
//! loaded mission is kept: a new upload replaces it) and of a fence or rally list ACCEPTED
//! (there is none); a MISSION_REQUEST_INT gets INVALID_SEQUENCE (there are no items). With a
//! key, the writes need a signature like every other write (DENIED otherwise). So a stock
//! client's `wp list` ends at once with an empty list instead of waiting for an answer.

use super::{RepeatKind, Request, Sender, VehicleLink};
use crate::ftp::MISSION_PATH;
use mavlink::dialects::common::*;

impl<P: Copy + PartialEq> VehicleLink<P> {
    pub(super) fn mission_request_list(
        &mut self,
        rq: &Request<P>,
        r: &MISSION_REQUEST_LIST_DATA,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "MISSION_REQUEST_LIST", out);
        }
        if r.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.files_hint(rq, out);
        }
        out.push(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 0,
            target_system: rq.sender.system,
            target_component: rq.sender.component,
            mission_type: r.mission_type,
            opaque_id: 0,
        }));
    }

    pub(super) fn mission_write(
        &mut self,
        rq: &Request<P>,
        mission_type: MavMissionType,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.signed {
            self.refuse_unsigned(rq.now_s, "mission upload", out);
            return out.push(mission_ack(rq.sender, mission_type, denied()));
        }
        self.files_hint(rq, out);
        out.push(mission_ack(
            rq.sender,
            mission_type,
            MavMissionResult::MAV_MISSION_UNSUPPORTED,
        ));
    }

    pub(super) fn mission_clear(
        &mut self,
        rq: &Request<P>,
        mission_type: MavMissionType,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.signed {
            self.refuse_unsigned(rq.now_s, "MISSION_CLEAR_ALL", out);
            return out.push(mission_ack(rq.sender, mission_type, denied()));
        }
        let result = if mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.text_limited(
                rq.now_s,
                RepeatKind::MissionClear,
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!(
                    "the loaded mission is kept: it is replaced by uploading {MISSION_PATH} \
                     over MAVLink FTP"
                ),
                out,
            );
            MavMissionResult::MAV_MISSION_UNSUPPORTED
        } else {
            MavMissionResult::MAV_MISSION_ACCEPTED
        };
        out.push(mission_ack(rq.sender, mission_type, result));
    }

    pub(super) fn mission_item_request(
        &mut self,
        rq: &Request<P>,
        mission_type: MavMissionType,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "MISSION_REQUEST", out);
        }
        out.push(mission_ack(
            rq.sender,
            mission_type,
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
        ));
    }

    /// The pointer to the mission file, short enough for one STATUSTEXT (a client that does
    /// not reassemble long texts shows it whole); at most every 5 s.
    fn files_hint(&mut self, rq: &Request<P>, out: &mut Vec<MavMessage>) {
        self.text_limited(
            rq.now_s,
            RepeatKind::MissionItems,
            MavSeverity::MAV_SEVERITY_WARNING,
            &format!("no mission items: use MAVLink FTP {MISSION_PATH}"),
            out,
        );
    }
}

fn denied() -> MavMissionResult {
    MavMissionResult::MAV_MISSION_DENIED
}

fn mission_ack(to: Sender, mission_type: MavMissionType, result: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.system,
        target_component: to.component,
        mavtype: result,
        mission_type,
        opaque_id: 0,
    })
}
