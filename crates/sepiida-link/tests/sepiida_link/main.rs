//! `sepiida-link`'s integration tests, one test binary: a vehicle link and a ground link
//! joined by a lossy in-memory channel (`common`), driven through telemetry, commands,
//! parameters, missions, logs, signing, floods and malformed input.
//!
//! Issue 14 adds the link's defences and stock-client protocols: the work budget inside a
//! datagram, replies to the requester only and streamed at a bounded rate, signing time
//! rules (no replay after a restart, no lock-out by a clock far ahead), the signed-only
//! option, the mission-item and LOG_* protocols, FTP bursts, CRCs and sessions, and the
//! ground's CRC check before a resume.

mod amplification;
mod budget;
mod commands;
mod common;
mod crc_resume;
mod flood;
mod ftp_burst;
mod future_clock;
mod fuzz_lite;
mod logs;
mod logs_protocol;
mod mission;
mod missions;
mod params;
mod params_errors;
mod replay_after_restart;
mod robustness;
mod signed_only;
mod signing;
mod telemetry;

use sepiida_link::Decoder;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavHeader, write_v2_msg};

/// The messages in one datagram (framing and CRC checked; a signature, if any, is not).
pub fn decode(bytes: &[u8]) -> Vec<MavMessage> {
    let mut frames = Vec::new();
    Decoder::default().push_datagram(bytes, 0.0, None, &mut frames);
    frames.into_iter().map(|f| f.message).collect()
}

/// `msg` as an unsigned MAVLink 2 frame from a ground station (255/190).
pub fn unsigned(seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut buf = Vec::new();
    write_v2_msg(
        &mut buf,
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: seq,
        },
        msg,
    )
    .expect("a frame encodes into a Vec");
    buf
}

/// PARAM_REQUEST_LIST for the vehicle.
pub fn param_list() -> MavMessage {
    MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    })
}

/// How many of `msgs` are PARAM_VALUE.
pub fn param_values<'a>(msgs: impl IntoIterator<Item = &'a MavMessage>) -> usize {
    msgs.into_iter()
        .filter(|m| matches!(m, MavMessage::PARAM_VALUE(_)))
        .count()
}
