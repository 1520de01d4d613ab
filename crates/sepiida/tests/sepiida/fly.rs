//! A `sepiida fly --sim` process on loopback for the tests that talk to it as a ground
//! station would (`sepiida gcs`, pymavlink, MAVProxy), and the check on a finished command.
//!
//! `SEPIIDA_FLY_BIN` runs another build's `sepiida` for the vehicle (the ground stays this
//! build's): how the tests were checked to fail against main.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use super::common::{self, BIN};

/// A `sepiida fly --sim` process, killed when dropped.
pub struct Fly {
    child: Child,
    pub addr: String,
    rest: Option<std::thread::JoinHandle<String>>,
}

impl Fly {
    pub fn start(data_dir: &Path, extra: &[&str]) -> Fly {
        let vehicle_bin = std::env::var("SEPIIDA_FLY_BIN").unwrap_or_else(|_| BIN.to_string());
        let mut child = Command::new(vehicle_bin)
            .args(["fly", "--sim", "--listen", "127.0.0.1:0"])
            .arg("--data-dir")
            .arg(data_dir)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("sepiida fly starts");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        let rest = std::thread::spawn(move || {
            let mut lines = BufReader::new(stdout).lines();
            let _ = tx.send(lines.next());
            lines
                .map_while(Result::ok)
                .fold(String::new(), |s, l| s + &l + "\n")
        });
        let line = match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(Some(Ok(line))) => line,
            other => {
                let _ = child.kill();
                panic!("sepiida fly did not announce its address: {other:?}");
            }
        };
        let addr = line
            .strip_prefix("listening on ")
            .unwrap_or_else(|| panic!("not `listening on ADDR`: {line:?}"))
            .trim()
            .to_string();
        Fly {
            child,
            addr,
            rest: Some(rest),
        }
    }

    /// Wait for it to end (started with `--duration`); its standard output after the first
    /// line: the summary.
    pub fn wait(mut self) -> String {
        let status = self.child.wait().expect("sepiida fly ends");
        let out = self.rest.take().unwrap().join().unwrap_or_default();
        assert!(status.success(), "sepiida fly: {status:?}\n{out}");
        out
    }

    /// `sepiida gcs --vehicle <this> ARGS…`, run to its end.
    pub fn gcs(&self, args: &[&str], cwd: &Path) -> Output {
        self.gcs_command(args, cwd)
            .output()
            .expect("sepiida gcs runs")
    }

    /// The command line of `sepiida gcs --vehicle <this> ARGS…`.
    pub fn gcs_command(&self, args: &[&str], cwd: &Path) -> Command {
        let mut c = Command::new(BIN);
        c.args(["gcs", "--vehicle", &self.addr])
            .args(args)
            .current_dir(cwd);
        c
    }
}

impl Drop for Fly {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Its standard output, asserting success.
#[track_caller]
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed ({:?})\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        common::stdout(o),
        common::stderr(o)
    );
    common::stdout(o)
}
