//! A standard client that nobody here wrote talks to `sepiida fly --sim`: pymavlink (pip,
//! installed by `.ci/run`) lists and sets parameters and sends commands, through
//! tests/py/pymavlink_client.py. The script checks each answer and exits non-zero on the
//! first that is wrong.
//!
//! The second test tier: ignored in a plain `cargo test` (a machine with only Rust), run by
//! `.ci/run` with `-- --ignored` after it installs pymavlink; the README gives the local
//! command.

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::common::{BIN, Scratch};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/pymavlink_client.py");

/// `python3`, or the interpreter `SEPIIDA_PYTHON` names (a virtual environment's).
fn python() -> String {
    std::env::var("SEPIIDA_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
#[ignore = "needs python3 with pymavlink; run by .ci/run"]
fn pymavlink_lists_and_sets_parameters_and_sends_commands() {
    // Missing pymavlink is a failure, not a skip: whoever runs the ignored tier asked for
    // this test, which is the evidence that a standard client works, and CI installs it.
    let probe = Command::new(python())
        .args(["-c", "import pymavlink; print(pymavlink.__version__)"])
        .output();
    match &probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "pymavlink is not importable by {}: pip install pymavlink (.ci/run does)\n{}",
            python(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!(
            "cannot run {} ({e}): install Python 3, then pip install pymavlink",
            python()
        ),
    }

    let dir = Scratch::new("gcs-pymavlink");
    let mut child = Command::new(BIN)
        .args([
            "fly",
            "--sim",
            "--listen",
            "127.0.0.1:0",
            "--duration",
            "60",
        ])
        .arg("--data-dir")
        .arg(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("sepiida fly starts");
    let stdout = child.stdout.take().unwrap();
    let fly = Killed(child);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut lines = BufReader::new(stdout).lines();
        let _ = tx.send(lines.next());
        for _ in lines {}
    });
    let line = match rx.recv_timeout(Duration::from_secs(30)) {
        Ok(Some(Ok(l))) => l,
        other => panic!("sepiida fly did not announce its address: {other:?}"),
    };
    let addr = line
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("not `listening on ADDR`: {line:?}"))
        .trim()
        .to_string();

    let count = sepiida_fsw::params::SPECS.len().to_string();
    let mut client = Command::new(python())
        .args([SCRIPT, &addr, &count])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the pymavlink client starts");
    // The script's own waits end within ~30 s; past 60 it is hung.
    let started = Instant::now();
    let status = loop {
        if let Some(s) = client.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > Duration::from_secs(60) {
            let _ = client.kill();
            break client.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut out = String::new();
    let mut err = String::new();
    client
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    client
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    drop(fly);
    assert!(
        status.success(),
        "the pymavlink client failed ({status})\nstdout:\n{out}\nstderr:\n{err}"
    );
    for step in [
        &format!("listed {count} parameters"),
        "set PIT_KD = 0.7",
        "PIT_KD = 99 refused",
        "AUTOPILOT_VERSION",
        "all checks passed",
    ] {
        assert!(out.contains(step), "{step}:\n{out}");
    }
}
