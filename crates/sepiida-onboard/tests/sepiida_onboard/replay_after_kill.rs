//! Item 5 of issue 14 end to end: a signed MISSION_START recorded on the wire, the vehicle
//! killed with SIGKILL and restarted on the same data folder, the recording replayed half a
//! second later. Before, the mission started.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{Decoder, GroundConfig, GroundLink, SignatureClock, SigningKey, SigningSetup};

use super::common::sharing_the_cores;
use super::vehicle::{Vehicle, scratch, summary_value};

const MISSION: &str = r#"
[mission]
name = "hold"
time_limit_s = 120
[[step]]
kind = "hold_pitch"
pitch_deg = 10
duration_s = 60
controller = "pid"
"#;

fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// Everything the vehicle sends to `sock` for `wait`: mission-start ACK results and
/// heartbeat modes.
fn listen(sock: &UdpSocket, wait: Duration) -> (Vec<MavResult>, Vec<u32>) {
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut buf = [0u8; 4096];
    let mut decoder = Decoder::default();
    let mut frames = Vec::new();
    let (mut acks, mut modes) = (Vec::new(), Vec::new());
    let end = Instant::now() + wait;
    while Instant::now() < end {
        let Ok((n, _)) = sock.recv_from(&mut buf) else {
            continue;
        };
        frames.clear();
        decoder.push_datagram(&buf[..n], 0.0, None, &mut frames);
        for f in &frames {
            match &f.message {
                MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_MISSION_START => {
                    acks.push(a.result)
                }
                MavMessage::HEARTBEAT(h) if f.header.system_id == 1 => modes.push(h.custom_mode),
                _ => {}
            }
        }
    }
    (acks, modes)
}

#[test]
fn a_signed_mission_start_replayed_after_kill_9_and_restart_is_refused() {
    let _cores = sharing_the_cores();
    let tmp = scratch("replay");
    let dir = tmp.path();
    let key = SigningKey::from_bytes(*b"sepiida-onboard-replay-test-key!");
    let key_path = dir.join("key.hex");
    key.save(&key_path).unwrap();
    std::fs::write(dir.join("mission.toml"), MISSION).unwrap();
    let key_arg = key_path.to_str().unwrap();

    let v = Vehicle::start(dir, &["--key", key_arg, "--duration", "30"]);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    // The ground station's clock is a minute ahead of the vehicle's (within the future
    // limit: the vehicle follows it). Before, the vehicle saved its clock every 10 s and
    // resumed 10 s above the save: the jump was not on disk and the replay was accepted.
    let mut gcs = GroundLink::new(GroundConfig {
        signing: Some(SigningSetup {
            key: key.clone(),
            link_id: 3,
            clock: SignatureClock::from_unix_s(unix_now() + 60.0),
        }),
        ..GroundConfig::default()
    });
    let t0 = Instant::now();
    let now = || t0.elapsed().as_secs_f64();
    for m in [gcs.time_sync_due(now()), gcs.heartbeat_due(now())]
        .into_iter()
        .flatten()
    {
        sock.send_to(&gcs.encode(now(), &m), v.addr).unwrap();
    }
    let start = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    let recorded = gcs.encode(now(), &start);
    sock.send_to(&recorded, v.addr).unwrap();
    let (acks, modes) = listen(&sock, Duration::from_millis(1500));
    assert_eq!(
        acks,
        [MavResult::MAV_RESULT_ACCEPTED],
        "the original is accepted"
    );
    assert_eq!(modes.last(), Some(&2), "MISSION: {modes:?}");

    // kill -9, and the same data folder again.
    let mut v = v;
    v.child.kill().unwrap();
    v.child.wait().unwrap();
    drop(v);
    let v = Vehicle::start(dir, &["--key", key_arg, "--duration", "4"]);
    std::thread::sleep(Duration::from_millis(500));
    sock.send_to(&recorded, v.addr).unwrap();
    let (acks, modes) = listen(&sock, Duration::from_millis(2000));
    assert!(
        !acks.contains(&MavResult::MAV_RESULT_ACCEPTED),
        "the replay was accepted: {acks:?}"
    );
    // The key holder's refused frame got it the vehicle's time and its telemetry: IDLE.
    // What the flight software did, whoever heard about it: it never left IDLE.
    let (status, summary) = v.wait();
    assert!(status.success(), "{status:?}\n{summary}");
    let state = summary_value(&summary, "final state");
    assert!(
        state.starts_with("IDLE"),
        "the replay started the mission: {state}"
    );
    assert!(!modes.is_empty(), "no heartbeat after the refusal");
    assert!(modes.iter().all(|&m| m == 1), "not IDLE: {modes:?}");
}
