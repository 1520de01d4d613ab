//! A flood at the state-machine level: 100 000 messages through the vehicle link in a
//! loop. Times are printed (run with `--nocapture`, ideally `--release`), never asserted.

use super::common;

use common::Bench;
use sepiida_link::mapping::chars;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{Decoder, LinkBudget, ParamSet, Retry};
use std::time::Instant;

#[test]
fn one_hundred_thousand_messages_leave_the_link_working() {
    let mut b = Bench::new();
    b.files.insert("/logs/a.mcap", vec![1; 10_000]);
    let msgs = [
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_GCS,
            ..HEARTBEAT_DATA::DEFAULT
        }),
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: 3,
            target_system: 1,
            target_component: 1,
            param_id: chars(""),
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_NAV_TAKEOFF,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::DEFAULT
        }),
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 9.0,
            target_system: 1,
            target_component: 1,
            param_id: chars("PIT_KP"),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        // Addressed elsewhere: ignored.
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 9,
            target_component: 1,
        }),
    ];
    let frames: Vec<Vec<u8>> = msgs.iter().map(|m| b.ground.encode(0.0, m)).collect();
    let mut out = Vec::new();
    let mut replies = 0usize;
    let start = Instant::now();
    for i in 0..100_000 {
        let t = i as f64 * 1e-4; // 10 000 messages per second of vehicle time
        b.link.receive(
            t,
            &frames[(i + i / 5) % frames.len()],
            &mut b.fsw,
            &mut b.files,
            &mut out,
        );
        replies += out.len();
        out.clear();
    }
    let dt = start.elapsed().as_secs_f64();
    eprintln!(
        "flood: 100000 messages through VehicleLink::receive in {dt:.3} s ({:.0} msg/s), {replies} replies",
        1e5 / dt
    );
    let s = b.link.stats();
    // The link examines at most its budget of the 10 000 frames a second offered: 2000 a
    // second over the 10 s, plus the burst of 200 saved up at the start; every other
    // datagram is counted and dropped unread.
    let budget = LinkBudget::default();
    let most = (budget.frames_per_s * 10.0 + budget.frame_burst) as u64;
    assert!(
        s.frames_in <= most,
        "{} frames in, budget {most}",
        s.frames_in
    );
    assert!(
        s.frames_in >= most - 10,
        "{} frames in, budget {most}",
        s.frames_in
    );
    assert_eq!(s.frames_in + s.over_budget_datagrams, 100_000, "{s:?}");
    // About one in five of those examined was addressed elsewhere (the budget admits about
    // every fifth datagram; the order below rotates the kinds so it admits all of them).
    assert!(
        s.not_for_us > s.frames_in / 6 && s.not_for_us < s.frames_in / 4,
        "{s:?}"
    );
    // Every refused set was answered, and none changed the gain.
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.3));
    // The reply to each input is bounded: at most an ACK and a reason, or a value and a
    // reason (the repeated reasons are not rate-limited: each answers its own request).
    assert!(replies <= 2 * 100_000, "{replies}");
    // And the link still does its job.
    b.t = 11.0;
    let t = b.ground.target();
    assert_eq!(
        b.run(&mut ParamSet::new(t, "PIT_KP", 0.25, Retry::default())),
        Ok(0.25)
    );
}

#[test]
fn parser_throughput() {
    let mut g = sepiida_link::GroundLink::new(sepiida_link::GroundConfig::default());
    let m = MavMessage::ATTITUDE(ATTITUDE_DATA {
        pitch: 0.3,
        pitchspeed: 0.01,
        ..ATTITUDE_DATA::DEFAULT
    });
    let mut stream = Vec::new();
    for _ in 0..100_000 {
        stream.extend(g.encode(0.0, &m));
    }
    let mut d = Decoder::default();
    let mut frames = Vec::with_capacity(1024);
    let start = Instant::now();
    let mut n = 0;
    for c in stream.chunks(1400) {
        d.push(c, 0.0, None, &mut frames);
        n += frames.len();
        frames.clear();
    }
    let dt = start.elapsed().as_secs_f64();
    assert_eq!(n, 100_000);
    eprintln!(
        "parser: {n} ATTITUDE frames ({} bytes) in {dt:.3} s: {:.0} frames/s, {:.1} MB/s",
        stream.len(),
        n as f64 / dt,
        stream.len() as f64 / dt / 1e6
    );
}
