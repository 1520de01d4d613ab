//! Stock clients nobody here wrote, against `sepiida fly --sim`: pymavlink
//! (tests/py/stock_clients.py) and MAVProxy driven through its console
//! (tests/py/mavproxy_session.py) list and set parameters, list the mission, and list and
//! download a flight log over the LOG_* protocol and over MAVLink FTP. Before issue 14,
//! `wp list` and `log list` got no answer, `ftp get` failed with error 7 (no BurstReadFile)
//! and `ftp list` timed out in MAVProxy (replies in session 0). The downloads must be the
//! vehicle's file byte for byte.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::common::Scratch;
use super::fly::Fly;

const PY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py");

/// `python3`, or the interpreter `SEPIIDA_PYTHON` names (a virtual environment's).
fn python() -> String {
    std::env::var("SEPIIDA_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

/// The module must import, or the test fails saying what to install (never a skip).
fn require(module: &str, pip: &str) {
    let probe = Command::new(python())
        .args(["-c", &format!("import {module}")])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "{module} is not importable by {}: pip install {pip} (.ci/run does)\n{}",
            python(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!(
            "cannot run {} ({e}): install Python 3, then pip install {pip}",
            python()
        ),
    }
}

/// Run `script ARGS…`, killed after `limit`; its stdout, asserting success.
fn run_script(script: &str, args: &[&str], limit: Duration) -> String {
    let mut child = Command::new(python())
        .arg(Path::new(PY).join(script))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the client script starts");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (mut out, mut err) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(
        status.success(),
        "{script} failed ({status})\nstdout:\n{out}\nstderr:\n{err}"
    );
    out
}

/// A data folder with one finished flight (flight-1.mcap, 3 s) and a vehicle flying the
/// second.
fn vehicle_with_a_finished_log(dir: &Path) -> Fly {
    let first = Command::new(super::common::BIN)
        .args(["fly", "--sim", "--listen", "127.0.0.1:0", "--duration", "3"])
        .arg("--data-dir")
        .arg(dir)
        .output()
        .expect("sepiida fly runs");
    assert!(first.status.success(), "{first:?}");
    Fly::start(dir, &["--duration", "90"])
}

fn assert_same_as_the_vehicles(dir: &Path, downloaded: &str) {
    let theirs = std::fs::read(dir.join(downloaded)).unwrap();
    let ours = std::fs::read(dir.join("logs/flight-1.mcap")).unwrap();
    assert_eq!(theirs.len(), ours.len(), "{downloaded}");
    assert!(
        theirs == ours,
        "{downloaded} differs from the vehicle's log"
    );
}

#[test]
#[ignore = "needs python3 with pymavlink; run by .ci/run"]
fn pymavlink_lists_and_sets_parameters_lists_the_mission_and_downloads_a_log_two_ways() {
    require("pymavlink.mavftp", "pymavlink");
    let dir = Scratch::new("stock-pymavlink");
    let fly = vehicle_with_a_finished_log(dir.path());
    let count = sepiida_fsw::params::SPECS.len().to_string();
    let out = run_script(
        "stock_clients.py",
        &[&fly.addr, &count, dir.path().to_str().unwrap()],
        Duration::from_secs(60),
    );
    for step in [
        "OK param list",
        "OK param set",
        "OK wp list: count 0",
        "OK log list",
        "OK log download",
        "OK ftp list",
        "OK ftp get",
        "all checks passed",
    ] {
        assert!(out.contains(step), "{step}:\n{out}");
    }
    assert_same_as_the_vehicles(dir.path(), "log-1.bin");
    assert_same_as_the_vehicles(dir.path(), "ftp-1.mcap");
}

#[test]
#[ignore = "needs python3 with MAVProxy; run by .ci/run"]
fn mavproxy_fetches_and_sets_parameters_lists_waypoints_and_downloads_a_log_two_ways() {
    require("MAVProxy", "MAVProxy");
    let dir = Scratch::new("stock-mavproxy");
    let fly = vehicle_with_a_finished_log(dir.path());
    let count = sepiida_fsw::params::SPECS.len().to_string();
    let out = run_script(
        "mavproxy_session.py",
        &[&fly.addr, &count, dir.path().to_str().unwrap()],
        Duration::from_secs(120),
    );
    let received = format!("Received {count} parameters");
    for step in [
        received.as_str(),
        "0.649999",
        "Requesting 0 waypoints",
        "Log 1 ",
        "Finished downloading",
        "flight-1.mcap",
        "Wrote ",
        "all checks passed",
    ] {
        assert!(out.contains(step), "{step}:\n{out}");
    }
    assert_same_as_the_vehicles(dir.path(), "log-1.bin");
    assert_same_as_the_vehicles(dir.path(), "ftp-1.mcap");
}
