//! A `sepiida-onboard --sim` process on loopback for the attack tests of issue 14, and the
//! frames and summary lines they use.
//!
//! `SEPIIDA_ONBOARD_BIN` runs another build of the binary instead (how the numbers before
//! the fix were measured: the tests then fail, printing them).

use std::io::{BufRead, BufReader, Read};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavHeader, write_v2_msg};

/// The binary under test.
pub fn bin() -> String {
    std::env::var("SEPIIDA_ONBOARD_BIN").unwrap_or_else(|_| super::common::BIN.to_string())
}

/// A fresh scratch folder for one test, removed when it is dropped: at the test's end,
/// passed or failed (a panic unwinds through the drop).
pub fn scratch(tag: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("sepiida-onboard-{tag}-"))
        .tempdir()
        .expect("a scratch folder in the temp dir")
}

/// A running `sepiida-onboard --sim`, killed when dropped.
pub struct Vehicle {
    pub child: Child,
    pub addr: SocketAddr,
    rest: Option<std::thread::JoinHandle<String>>,
}

impl Vehicle {
    /// Start it with `args` (after `--sim --listen 127.0.0.1:0 --data-dir DIR`) and wait for
    /// its address.
    pub fn start(dir: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(bin())
            .args(["--sim", "--listen", "127.0.0.1:0", "--data-dir"])
            .arg(dir)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("sepiida-onboard runs");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        let rest = std::thread::spawn(move || read_all(stdout, tx));
        let first = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("sepiida-onboard announces its address");
        let addr = first
            .trim()
            .strip_prefix("listening on ")
            .unwrap_or_else(|| panic!("first line: {first:?}"))
            .parse()
            .unwrap();
        Self {
            child,
            addr,
            rest: Some(rest),
        }
    }

    /// Wait for it to end; its standard output after the first line (the summary).
    pub fn wait(mut self) -> (std::process::ExitStatus, String) {
        let status = self.child.wait().unwrap();
        let out = self.rest.take().unwrap().join().unwrap();
        (status, out)
    }
}

impl Drop for Vehicle {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn read_all(stdout: ChildStdout, first: mpsc::Sender<String>) -> String {
    let mut r = BufReader::new(stdout);
    let mut line = String::new();
    let _ = r.read_line(&mut line);
    let _ = first.send(line);
    let mut s = String::new();
    let _ = r.read_to_string(&mut s);
    s
}

/// `msg` as an unsigned frame from a ground station.
pub fn frame(seq: u8, msg: &MavMessage) -> Vec<u8> {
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

/// The value after `label` at the start of a summary line.
pub fn summary_value<'a>(summary: &'a str, label: &str) -> &'a str {
    summary
        .lines()
        .find_map(|l| l.strip_prefix(label).filter(|rest| rest.starts_with(' ')))
        .unwrap_or_else(|| panic!("no `{label}` line in the summary:\n{summary}"))
        .trim()
}

/// Host overruns that the loop's own work caused (the summary puts each overrun down to
/// the loop's work or to the host waking it late; only the first is the link's fault).
pub fn own_work_overruns(summary: &str) -> u64 {
    let v = summary_value(summary, "host overruns");
    v.split_once('(')
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("`host overruns` does not say how many were the loop's: {v}"))
}

/// The first number of a summary line.
pub fn summary_number(summary: &str, label: &str) -> u64 {
    let v = summary_value(summary, label);
    v.split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("`{label}` is not a number: {v}"))
}
