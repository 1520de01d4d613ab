//! `sepiida-onboard --sim` (= `sepiida fly --sim`) under a flood of 10 000 datagrams a
//! second for 10 s: valid heartbeats from a ground station, parameter reads, unknown
//! messages, truncated frames and garbage. The control loop must keep every deadline and the
//! log must hold every cycle; afterwards the link still answers. (It holds the machine's
//! cores to itself for the 16 s it runs: `common::the_cores_to_itself`.)

use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sepiida_link::Decoder;
use sepiida_link::mapping::{chars, text_of};
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavHeader, write_v2_msg};
use sepiida_log::read_log;

use crate::common::{BIN, the_cores_to_itself};
use crate::vehicle::{own_work_overruns, scratch, summary_number, summary_value};
/// Ten seconds of flood, in 10 ms batches of 100 datagrams.
const BATCHES: u32 = 1000;
const BATCH: Duration = Duration::from_millis(10);
const PER_BATCH: usize = 100;
const GCS_SYSID: u32 = 255;

fn frame(seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut buf = Vec::new();
    write_v2_msg(
        &mut buf,
        MavHeader {
            system_id: GCS_SYSID,
            component_id: 190,
            sequence: seq,
        },
        msg,
    )
    .expect("a frame encodes into a Vec");
    buf
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..HEARTBEAT_DATA::DEFAULT
    })
}

fn param_read(index: i16, name: &str) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: index,
        target_system: 1,
        target_component: 1,
        param_id: chars(name),
    })
}

/// xorshift64: garbage that is the same on every run.
struct Garbage(u64);
impl Garbage {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn datagram(&mut self) -> Vec<u8> {
        let n = 1 + (self.next() % 280) as usize;
        (0..n)
            .map(|_| match self.next() % 16 {
                // Start-of-frame markers, so the parser tries (and fails) to frame them.
                0 => 0xFD,
                1 => 0xFE,
                _ => self.next() as u8,
            })
            .collect()
    }
}

/// One 10 ms batch: 30 heartbeats, 25 parameter reads, 15 unknown message ids (valid
/// frames otherwise), 15 truncated frames and 15 of garbage.
fn batch(seq: &mut u8, g: &mut Garbage) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(PER_BATCH);
    let mut next = || {
        *seq = seq.wrapping_add(1);
        *seq
    };
    for i in 0..PER_BATCH {
        let d = match i % 20 {
            0..=5 => frame(next(), &heartbeat()),
            6..=10 => frame(next(), &param_read((i % 40) as i16, "")),
            11..=13 => {
                let mut f = frame(next(), &heartbeat());
                // Message id 0xABCDEF: no dialect has it.
                f[7..10].copy_from_slice(&[0xEF, 0xCD, 0xAB]);
                f
            }
            14..=16 => {
                let f = frame(next(), &param_read(-1, "PIT_KP"));
                f[..f.len() / 2].to_vec()
            }
            _ => g.datagram(),
        };
        out.push(d);
    }
    out
}

/// Ask for PIT_KP by name and wait for its PARAM_VALUE (after draining what the flood left).
/// That the link answers at all is the property; how soon is the host's as much as ours
/// (`packed_flood` measures it where it means something), so the wait is generous.
fn link_answers(sock: &UdpSocket, vehicle: SocketAddr) -> bool {
    sock.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut buf = [0u8; 2048];
    while sock.recv_from(&mut buf).is_ok() {}
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut decoder = Decoder::default();
    let mut frames = Vec::new();
    let mut seq = 0;
    while Instant::now() < deadline {
        seq += 1;
        sock.send_to(&frame(seq, &param_read(-1, "PIT_KP")), vehicle)
            .unwrap();
        let until = Instant::now() + Duration::from_millis(300);
        while Instant::now() < until {
            let Ok((n, _)) = sock.recv_from(&mut buf) else {
                continue;
            };
            frames.clear();
            decoder.push_datagram(&buf[..n], 0.0, None, &mut frames);
            if frames.iter().any(|f| {
                matches!(&f.message, MavMessage::PARAM_VALUE(p) if text_of(&p.param_id) == "PIT_KP")
            }) {
                return true;
            }
        }
    }
    false
}

#[test]
fn a_flood_of_ten_thousand_datagrams_a_second_misses_no_deadline_and_loses_no_record() {
    let _cores = the_cores_to_itself();
    let tmp = scratch("flood");
    let dir = tmp.path();
    let mut child = Command::new(BIN)
        .args(["--sim", "--listen", "127.0.0.1:0", "--duration", "16"])
        .arg("--data-dir")
        .arg(dir)
        // Telemetry's fixed destination: a port nobody listens on.
        .args(["--gcs", "127.0.0.1:9"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("sepiida-onboard runs");
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    stdout.read_line(&mut first).unwrap();
    let vehicle: SocketAddr = first
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("first line: {first:?}"))
        .parse()
        .unwrap();
    let rest = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).unwrap();
        s
    });

    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let sender = {
        let sock = sock.try_clone().unwrap();
        std::thread::spawn(move || {
            let (mut seq, mut g) = (0u8, Garbage(0x5E91_1DA5));
            let start = Instant::now();
            let mut sent = 0u64;
            for b in 0..BATCHES {
                let due = start + BATCH * b;
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                for d in batch(&mut seq, &mut g) {
                    // A full socket buffer is the flood doing its job; count what went.
                    if sock.send_to(&d, vehicle).is_ok() {
                        sent += 1;
                    }
                }
            }
            (sent, start.elapsed())
        })
    };
    let (sent, took) = sender.join().unwrap();
    eprintln!("flood: {sent} datagrams in {:.2} s", took.as_secs_f64());
    assert!(
        link_answers(&sock, vehicle),
        "no PARAM_VALUE after the flood"
    );

    let status = child.wait().unwrap();
    let summary = rest.join().unwrap();
    eprintln!("{summary}");
    assert!(status.success(), "exit {status:?}\n{summary}");
    // The flood must never make the loop's own work take more than a period (thread CPU
    // time). The host running something else meanwhile (the flood's sender, the kernel's
    // UDP work, other processes, steal time on a virtual machine) is counted in the summary
    // but is not the vehicle's to prevent, so no wall-clock lateness is asserted here.
    assert_eq!(own_work_overruns(&summary), 0, "{summary}");
    // Every one of the 800 deadlines of 16 s at 50 Hz was either flown or counted as
    // skipped: none is lost from the books, however late the host woke the loop.
    let cycles = summary_number(&summary, "cycles");
    let skipped = summary_number(&summary, "skipped deadlines");
    assert_eq!(cycles + skipped, 800, "{summary}");
    // The flood reached the vehicle (a test of nothing otherwise). Only a share of it: on a
    // loaded machine the kernel drops what the receiver thread is too slow to take.
    assert!(
        summary_number(&summary, "datagrams") > sent / 5,
        "{sent} sent:\n{summary}"
    );
    eprintln!("worst cycle: {}", summary_value(&summary, "cycle time"));

    let log = log_path(&summary);
    let bytes = std::fs::read(&log).unwrap();
    let contents = read_log(&bytes).unwrap();
    assert!(contents.is_complete(), "{:?}", contents.end);
    let records: Vec<_> = contents.topic("cycle").collect();
    assert_eq!(records.len() as u64, cycles, "every cycle is in the log");
    let last = &records.last().unwrap().value;
    assert_eq!(last["missed_deadlines"], 0, "{last}");
}

fn log_path(summary: &str) -> PathBuf {
    let v = summary_value(summary, "log");
    let path = v.split(", ").next().unwrap();
    assert!(Path::new(path).exists(), "{path}");
    PathBuf::from(path)
}
