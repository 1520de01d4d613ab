//! Item 1 of issue 14: 4 KiB datagrams packed with ~290 PARAM_REQUEST_LIST frames each,
//! from four source ports. Before, one such datagram cost the control thread 50–116 ms
//! (every request answered with the whole list, to every peer), 240 KiB gave 58 host
//! overruns, and thousands of datagrams were still queued seconds after the flood.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use sepiida_link::Decoder;
use sepiida_link::mapping::{chars, text_of};
use sepiida_link::mavlink::dialects::common::*;

use super::common::the_cores_to_itself;
use super::vehicle::{Vehicle, frame, own_work_overruns, scratch, summary_number, summary_value};

/// Datagrams per port per second, and how long.
const PER_PORT_HZ: u32 = 100;
const FLOOD: Duration = Duration::from_secs(3);
const PORTS: usize = 4;

fn packed() -> Vec<u8> {
    let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    });
    let mut d = Vec::new();
    let mut seq = 0u8;
    loop {
        let f = frame(seq, &list);
        if d.len() + f.len() > 4096 {
            return d;
        }
        d.extend_from_slice(&f);
        seq = seq.wrapping_add(1);
    }
}

/// PIT_KP by name, until its PARAM_VALUE comes back (within 10 s).
fn link_answers(sock: &UdpSocket, vehicle: std::net::SocketAddr) -> Option<Duration> {
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut buf = [0u8; 4096];
    while sock.recv_from(&mut buf).is_ok() {}
    let read = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: chars("PIT_KP"),
    });
    let start = Instant::now();
    let mut decoder = Decoder::default();
    let mut frames = Vec::new();
    while start.elapsed() < Duration::from_secs(10) {
        sock.send_to(&frame(1, &read), vehicle).unwrap();
        let until = Instant::now() + Duration::from_millis(200);
        while Instant::now() < until {
            let Ok((n, _)) = sock.recv_from(&mut buf) else {
                continue;
            };
            frames.clear();
            decoder.push_datagram(&buf[..n], 0.0, None, &mut frames);
            if frames.iter().any(|f| {
                matches!(&f.message, MavMessage::PARAM_VALUE(p) if text_of(&p.param_id) == "PIT_KP")
            }) {
                return Some(start.elapsed());
            }
        }
    }
    None
}

/// What one packed flood did, as the tests below judge it.
struct Flood {
    summary: String,
    /// How long after the flood the operator's request was answered (None: not in 10 s).
    answered: Option<Duration>,
    /// Datagrams that came back to the attackers' ports.
    replies: u64,
    /// PARAM_REQUEST_LIST frames sent.
    requests: u64,
}

fn packed_flood() -> Flood {
    let tmp = scratch("packed");
    let dir = tmp.path();
    let v = Vehicle::start(dir, &["--duration", "6", "--gcs", "127.0.0.1:9"]);
    let datagram = packed();
    let frames_per_datagram = datagram.len() / 14;
    let socks: Vec<UdpSocket> = (0..PORTS)
        .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    // The attackers read nothing: count what reaches them on a separate thread.
    let counted: Vec<_> = socks
        .iter()
        .map(|s| {
            let s = s.try_clone().unwrap();
            s.set_read_timeout(Some(Duration::from_millis(100)))
                .unwrap();
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                let mut n = 0u64;
                let end = Instant::now() + FLOOD + Duration::from_secs(1);
                while Instant::now() < end {
                    if s.recv_from(&mut buf).is_ok() {
                        n += 1;
                    }
                }
                n
            })
        })
        .collect();
    let start = Instant::now();
    let mut sent = 0u64;
    let period = Duration::from_secs(1) / PER_PORT_HZ;
    let mut next = start;
    while start.elapsed() < FLOOD {
        for s in &socks {
            if s.send_to(&datagram, v.addr).is_ok() {
                sent += 1;
            }
        }
        next += period;
        if let Some(w) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
    }
    let replies: u64 = counted.into_iter().map(|h| h.join().unwrap()).sum();
    let requests = sent * frames_per_datagram as u64;
    eprintln!(
        "packed flood: {sent} datagrams of {} bytes ({requests} PARAM_REQUEST_LIST) from {PORTS} \
         ports in {:.1} s; {replies} datagrams came back to the attackers",
        datagram.len(),
        start.elapsed().as_secs_f64()
    );
    // Right after the flood the link answers (no backlog in the way).
    let op = UdpSocket::bind("127.0.0.1:0").unwrap();
    let answered = link_answers(&op, v.addr);
    eprintln!("first answer after the flood: {answered:?}");

    let (status, summary) = v.wait();
    eprintln!("{summary}");
    assert!(status.success(), "exit {status:?}\n{summary}");
    Flood {
        summary,
        answered,
        replies,
        requests,
    }
}

#[test]
fn packed_datagrams_from_four_ports_cost_no_deadline_and_leave_no_backlog() {
    // Its failure is the loop's own work overrunning: no other test's process runs meanwhile.
    let _cores = the_cores_to_itself();
    let Flood {
        summary,
        answered,
        replies,
        requests,
    } = packed_flood();
    eprintln!(
        "host overruns {}, cycle time {}",
        summary_number(&summary, "host overruns"),
        summary_value(&summary, "cycle time")
    );
    // A host running something else is not the link's doing; the loop's own work taking more
    // than a period of CPU time is.
    assert_eq!(own_work_overruns(&summary), 0, "{summary}");
    assert!(answered.is_some(), "no PARAM_VALUE after the flood");
    // Each port's requests restart its one list: at most the stream budget goes out
    // (1000 frames a second and a burst of 50), where before it was 33 frames per request.
    assert!(
        replies <= 1000 * (FLOOD.as_secs() + 3) + 50,
        "{replies} frames to the attackers for {requests} requests"
    );
    let left = summary_value(&summary, "datagrams");
    assert!(left.contains(" 0 left queued"), "{left}");
}

/// How soon the operator is answered after the flood is a wall-clock latency: on a loaded
/// machine the host decides it as much as the vehicle (the answer waits for the loop's
/// thread to be run). On an idle machine it shows that the flood left no backlog in the
/// way, so it is a second-tier test, run by .ci/run after the first tier, on a quiet machine.
#[test]
#[ignore = "a wall-clock latency, meaningful only on an idle machine; run by .ci/run"]
fn after_a_packed_flood_the_operator_is_answered_within_half_a_second_on_an_idle_machine() {
    let _cores = the_cores_to_itself();
    let Flood { answered, .. } = packed_flood();
    let answered = answered.expect("no PARAM_VALUE after the flood");
    assert!(
        answered < Duration::from_millis(500),
        "answered {answered:?} after the flood"
    );
}
