//! COMMAND_LONG and COMMAND_ACK: start, stop, abort, set mode, message requests, and the
//! refusals with their reasons.

use super::common;

use common::{Bench, HOLD_MISSION};
use sepiida_fsw::ModeKind;
use sepiida_fsw::{Mission, Mode};
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{Command, GcsError, GliderMode, Retry};

fn load(b: &mut Bench) {
    let m = Mission::from_toml_str(HOLD_MISSION, b.fsw.vehicle(), b.fsw.params().values()).unwrap();
    b.fsw.load_mission(m).unwrap();
}

fn refused(e: GcsError) -> String {
    match e {
        GcsError::Refused { reason, .. } => reason,
        GcsError::CommandRefused {
            result,
            reason: Some(r),
            ..
        } => format!("{result:?}: {r}"),
        GcsError::CommandRefused { result, .. } => format!("{result:?}"),
        other => panic!("not a refusal: {other}"),
    }
}

#[test]
fn start_without_a_mission_is_denied_with_the_reason() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let e = b
        .run(&mut Command::start_mission(t, Retry::default()))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_DENIED: cannot start: no mission loaded (upload /mission.toml)"
    );
}

#[test]
fn start_stop_start_abort() {
    let mut b = Bench::new();
    load(&mut b);
    let t = b.ground.target();
    b.run(&mut Command::start_mission(t, Retry::default()))
        .unwrap();
    assert_eq!(b.fsw.mode(), &Mode::Mission);
    // Starting again while running: try later.
    let e = b
        .run(&mut Command::start_mission(t, Retry::default()))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_TEMPORARILY_REJECTED: cannot start: not possible while MISSION"
    );
    b.run(&mut Command::stop_mission(t, Retry::default()))
        .unwrap();
    assert_eq!(b.fsw.mode(), &Mode::Idle);
    let e = b
        .run(&mut Command::stop_mission(t, Retry::default()))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_DENIED: cannot stop: not possible while IDLE"
    );
    b.run(&mut Command::start_mission(t, Retry::default()))
        .unwrap();
    b.run(&mut Command::abort(t, Retry::default())).unwrap();
    assert_eq!(b.fsw.mode().kind(), ModeKind::Abort);
    // After an abort nothing starts.
    let e = b
        .run(&mut Command::start_mission(t, Retry::default()))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_DENIED: cannot start: not possible while ABORT"
    );
}

#[test]
fn abort_needs_param1_and_continue_is_denied() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let e = b
        .run(&mut Command::new(
            t,
            MavCmd::MAV_CMD_DO_FLIGHTTERMINATION,
            [0.0; 7],
            Retry::default(),
        ))
        .unwrap_err();
    assert!(refused(e).contains("param1 must be 1"));
    assert_eq!(b.fsw.mode(), &Mode::Idle);
    let mut p = [0.0; 7];
    p[0] = 1.0;
    let e = b
        .run(&mut Command::new(
            t,
            MavCmd::MAV_CMD_DO_PAUSE_CONTINUE,
            p,
            Retry::default(),
        ))
        .unwrap_err();
    assert!(refused(e).contains("cannot continue"));
}

#[test]
fn set_mode_maps_to_start_stop_abort() {
    let mut b = Bench::new();
    load(&mut b);
    let t = b.ground.target();
    b.run(&mut Command::set_mode(
        t,
        GliderMode::Mission,
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.fsw.mode(), &Mode::Mission);
    // Asking for the mode it is in is fine.
    b.run(&mut Command::set_mode(
        t,
        GliderMode::Mission,
        Retry::default(),
    ))
    .unwrap();
    b.run(&mut Command::set_mode(
        t,
        GliderMode::Idle,
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.fsw.mode(), &Mode::Idle);
    let e = b
        .run(&mut Command::set_mode(
            t,
            GliderMode::Surfaced,
            Retry::default(),
        ))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_DENIED: mode SURFACED is reached, not commanded"
    );
    b.run(&mut Command::set_mode(
        t,
        GliderMode::Abort,
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.fsw.mode().kind(), ModeKind::Abort);
}

#[test]
fn unknown_command_is_unsupported() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let e = b
        .run(&mut Command::new(
            t,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0; 7],
            Retry::default(),
        ))
        .unwrap_err();
    assert_eq!(
        refused(e),
        "MAV_RESULT_UNSUPPORTED: command MAV_CMD_NAV_TAKEOFF is not supported"
    );
}

#[test]
fn a_lost_ack_is_answered_again_without_running_twice() {
    let mut b = Bench::new();
    load(&mut b);
    let t = b.ground.target();
    // Lose the first COMMAND_ACK: the client retries (confirmation 1) and must get
    // ACCEPTED again, not "already running".
    let lost = std::rc::Rc::new(std::cell::Cell::new(0));
    let l = lost.clone();
    b.drop = Box::new(move |dir, bytes| {
        let ack = dir == common::Dir::ToGround && bytes.get(7) == Some(&77);
        if ack && l.get() == 0 {
            l.set(1);
            return true;
        }
        false
    });
    b.run(&mut Command::start_mission(t, Retry::default()))
        .unwrap();
    assert_eq!(lost.get(), 1, "the first ACK was lost");
    assert_eq!(b.fsw.mode(), &Mode::Mission);
}

#[test]
fn request_message_and_message_interval() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let mut p = [0.0; 7];
    p[0] = 148.0; // AUTOPILOT_VERSION
    b.run(&mut Command::new(
        t,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        p,
        Retry::default(),
    ))
    .unwrap();
    let caps = b.seen.iter().find_map(|m| match m {
        MavMessage::AUTOPILOT_VERSION(v) => Some(v.capabilities),
        _ => None,
    });
    let caps = caps.expect("AUTOPILOT_VERSION after the ACK");
    assert!(caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_FTP));
    assert!(caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST));

    // ATTITUDE every 50 ms.
    let mut p = [0.0; 7];
    p[0] = 30.0;
    p[1] = 50_000.0;
    b.run(&mut Command::new(
        t,
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        p,
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.link.rates().attitude_hz, 20.0);
    p[1] = -1.0;
    b.run(&mut Command::new(
        t,
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        p,
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.link.rates().attitude_hz, 0.0);
    p[0] = 9999.0;
    assert!(
        b.run(&mut Command::new(
            t,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            p,
            Retry::default()
        ))
        .is_err()
    );
}

#[test]
fn ground_heartbeat_feeds_the_link_loss_watchdog() {
    let mut b = Bench::new();
    let hb = b.ground.heartbeat_due(0.0).unwrap();
    assert!(b.ground.heartbeat_due(0.5).is_none(), "once a second");
    assert!(b.ground.heartbeat_due(1.0).is_some());
    b.send(&hb);
    // No direct getter for the watchdog in the flight software; a heartbeat must at least
    // not produce a reply or an error.
    assert!(b.seen.is_empty());
    assert_eq!(b.link.stats().frames_in, 1);
}
