//! Item 3 of issue 14: unsigned heartbeats from 16 source ports pushed the operator's
//! `gcs status` out of the vehicle's 8-peer table ("no heartbeat within 3 s"), and a flood
//! faster than the link's frame budget crowded out the operator's own frames. With a key
//! the operator (any port) keeps its link; without one, the configured `--gcs` address
//! does. Each test floods loopback for at most 8 s, at most 40 000 datagrams a second.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavHeader, write_v2_msg};

use super::common::{self, Scratch};
use super::fly::{Fly, ok};

const PORTS: usize = 16;
const MAX_PER_S: u64 = 40_000;
const MAX_FLOOD: Duration = Duration::from_secs(8);

/// 16 ports sending GCS heartbeats, unsigned, as fast as loopback takes them (capped),
/// until stopped or [`MAX_FLOOD`]; returns how many went.
struct Flood {
    stop: Arc<AtomicBool>,
    sender: JoinHandle<u64>,
}

impl Flood {
    fn start(vehicle: &str) -> Flood {
        let mut hb = Vec::new();
        write_v2_msg(
            &mut hb,
            MavHeader {
                system_id: 255,
                component_id: 190,
                sequence: 0,
            },
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GCS,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                ..HEARTBEAT_DATA::DEFAULT
            }),
        )
        .unwrap();
        let socks: Vec<UdpSocket> = (0..PORTS)
            .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
            .collect();
        let vehicle: std::net::SocketAddr = vehicle.parse().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let sender = std::thread::spawn(move || {
            let start = Instant::now();
            let mut sent = 0u64;
            while !flag.load(Ordering::Relaxed) && start.elapsed() < MAX_FLOOD {
                for s in &socks {
                    if s.send_to(&hb, vehicle).is_ok() {
                        sent += 1;
                    }
                }
                // At most MAX_PER_S: wait until the count is due.
                let due = Duration::from_secs_f64(sent as f64 / MAX_PER_S as f64);
                if let Some(w) = due.checked_sub(start.elapsed()) {
                    std::thread::sleep(w);
                }
            }
            sent
        });
        Flood { stop, sender }
    }

    fn stop(self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        self.sender.join().unwrap()
    }
}

/// The number before `what` on the summary line that starts with `label`.
fn count_before(summary: &str, label: &str, what: &str) -> u64 {
    let line = summary
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` line:\n{summary}"));
    let head = &line[..line
        .find(what)
        .unwrap_or_else(|| panic!("no `{what}` in {line}"))];
    head.split_whitespace()
        .last()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number before `{what}` in {line}"))
}

/// The flood went past the link's frame budget (so the test tested something) and the
/// table was full of flooding ports: what the summary says.
fn assert_the_flood_was_real(summary: &str, sent: u64) {
    let cut = count_before(summary, "link budget", "cut by the frame budget");
    let refused = count_before(summary, "peers", "not taken");
    eprintln!(
        "flood: {sent} datagrams; {cut} cut by the frame budget; {refused} newcomers not taken"
    );
    assert!(cut > 1000, "the flood stayed within the budget:\n{summary}");
    assert!(refused > 100, "the peer table never filled:\n{summary}");
}

#[test]
fn with_a_key_the_operator_on_any_port_keeps_its_link_under_an_unsigned_flood_from_16_ports() {
    let dir = Scratch::new("peer-flood-key");
    let key = dir.file("link.key");
    ok(&common::sepiida(
        &["gcs", "key", "generate", &key],
        dir.path(),
    ));
    let fly = Fly::start(
        dir.path(),
        &["--key", &key, "--duration", "9", "--gcs", "127.0.0.1:9"],
    );
    the_operator_gets_through_the_flood(fly, &dir, &["--key", &key]);
}

#[test]
fn without_a_key_the_configured_gcs_keeps_its_link_under_an_unsigned_flood_from_16_ports() {
    let dir = Scratch::new("peer-flood-nokey");
    // A free port for the operator: the vehicle's --gcs and the operator's --listen.
    let gcs = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .to_string();
    let fly = Fly::start(dir.path(), &["--duration", "9", "--gcs", &gcs]);
    the_operator_gets_through_the_flood(fly, &dir, &["--listen", &gcs]);
}

/// Under a 16-port flood of the vehicle, `gcs status` and `gcs param set` with the
/// operator's `link` options still succeed, and the flood reached the vehicle.
fn the_operator_gets_through_the_flood(fly: Fly, dir: &Scratch, link: &[&str]) {
    let flood = Flood::start(&fly.addr);
    // Long enough for the 16 ports to fill the table and empty the budget.
    std::thread::sleep(Duration::from_millis(1500));
    let status = fly.gcs(&[link, &["status"]].concat(), dir.path());
    let param = fly.gcs(
        &[link, &["param", "set", "PIT_KD", "0.7"]].concat(),
        dir.path(),
    );
    let sent = flood.stop();
    let summary = fly.wait();
    let status = ok(&status);
    assert!(status.contains("mode"), "{status}");
    let param = ok(&param);
    assert!(param.contains("0.7"), "{param}");
    assert_the_flood_was_real(&summary, sent);
}
