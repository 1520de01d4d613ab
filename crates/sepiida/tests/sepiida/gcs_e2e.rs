//! `sepiida fly --sim` and `sepiida gcs` end to end on loopback, as an operator runs them:
//! the built binary, one process per command, against a vehicle flying the simulated plant
//! in real time. The judge: tune a gain, upload and start a mission, watch it, abort
//! it, download the log and read it back.

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use sepiida_log::read_log;

use crate::common::*;
use crate::fly::Fly;
const MISSION: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../missions/pitch-sine-pid.toml"
);

/// The vehicle of these tests: `sepiida fly --sim` for at most a minute.
fn fly(data_dir: &Path) -> Fly {
    Fly::start(data_dir, &["--duration", "60"])
}

fn gcs_at(addr: &str, args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(["gcs", "--vehicle", addr])
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("sepiida gcs runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "gcs failed ({:?})\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
    stdout(o)
}

#[track_caller]
fn fails_with(o: &Output, code: i32) -> String {
    assert_eq!(
        o.status.code(),
        Some(code),
        "expected exit {code}\nstdout:\n{}\nstderr:\n{}",
        stdout(o),
        stderr(o)
    );
    stderr(o)
}

/// A UDP port nothing listens on (bound, then let go).
fn closed_port() -> String {
    let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = s.local_addr().unwrap().to_string();
    drop(s);
    addr
}

#[test]
fn tune_a_gain_fly_a_mission_watch_it_abort_it_and_read_the_log_back() {
    let dir = Scratch::new("judge");
    let fly = fly(&dir.join("vehicle"));

    // Tune a gain; a value outside the range is refused with the vehicle's reason.
    let set = ok(&fly.gcs(&["param", "set", "PIT_KP", "0.35"], &dir));
    assert!(set.contains("PIT_KP = 0.35 (was 0.3)"), "{set}");
    let get = ok(&fly.gcs(&["param", "get", "PIT_KP"], &dir));
    assert_eq!(get.trim(), "PIT_KP = 0.35");
    let refused = fails_with(&fly.gcs(&["param", "set", "PIT_KP", "9"], &dir), 2);
    assert!(
        refused.contains(
            "error: PIT_KP not set to 9: `PIT_KP` = 9 is not allowed: [0, 2] m/rad; it stays 0.35\n"
        ),
        "{refused}"
    );
    let list = ok(&fly.gcs(&["param", "list"], &dir));
    let count = format!("{} parameters", sepiida_fsw::params::SPECS.len());
    assert!(list.contains(&count), "{list}");
    assert!(
        list.lines()
            .any(|l| l.starts_with("PIT_KP") && l.contains("0.35*")),
        "{list}"
    );

    // Upload and start the mission; what the vehicle holds is what was sent.
    let up = ok(&fly.gcs(&["mission", "upload", MISSION], &dir));
    assert!(
        up.contains("mission pitch-sine-pid loaded (2 steps)"),
        "{up}"
    );
    let back = dir.join("back.toml");
    ok(&fly.gcs(
        &["mission", "download", "--out", back.to_str().unwrap()],
        &dir,
    ));
    assert_eq!(fs::read(&back).unwrap(), fs::read(MISSION).unwrap());
    let start = ok(&fly.gcs(&["mission", "start"], &dir));
    assert!(start.contains("mission started"), "{start}");

    // Watch it, and abort it while the watch runs: the abort stands out there.
    let watch = Command::new(BIN)
        .args(["gcs", "--vehicle", &fly.addr, "watch", "--for", "3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let abort = ok(&fly.gcs(&["mission", "abort"], &dir));
    assert!(abort.contains("abort accepted"), "{abort}");
    let watched = watch.wait_with_output().unwrap();
    let view = ok(&watched);
    assert!(view.starts_with("  time  mode"), "{view}");
    assert!(
        view.lines().any(|l| l.contains("MISSION")),
        "the watch shows the mission running:\n{view}"
    );
    assert!(
        view.lines()
            .any(|l| l.starts_with("!!") && l.contains("ABORT")),
        "the abort stands out in the watch:\n{view}"
    );
    assert!(
        view.lines().count() >= 5,
        "rows every 0.5 s for 3 s:\n{view}"
    );

    let status = ok(&fly.gcs(&["status"], &dir));
    assert!(
        status.contains("mode      ABORT") || status.contains("mode      SURFACED"),
        "{status}"
    );
    for field in [
        "depth", "pitch", "mass", "bladder", "battery", "sensors", "link",
    ] {
        assert!(
            status.lines().any(|l| l.starts_with(field)),
            "{field}:\n{status}"
        );
    }

    // The log: one flight, downloaded and read back with the abort and the cycles in it.
    let logs = ok(&fly.gcs(&["log", "list"], &dir));
    let names: Vec<&str> = logs
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|n| n.starts_with("flight-") && n.ends_with(".mcap"))
        .collect();
    assert_eq!(names.len(), 1, "{logs}");
    // Counted as logs on the vehicle, not as a folder of this machine.
    assert!(logs.ends_with("1 log on the vehicle\n"), "{logs}");
    let name = names[0];
    let out = dir.join("downloaded.mcap");
    let dl = ok(&fly.gcs(
        &["log", "download", name, "--out", out.to_str().unwrap()],
        &dir,
    ));
    assert!(dl.contains("records"), "{dl}");
    let bytes = fs::read(&out).unwrap();
    let log = read_log(&bytes).expect("the downloaded log reads");
    let cycles = log.topic("cycle").count();
    assert!(cycles > 100, "{cycles} cycle records:\n{dl}");
    assert!(
        log.topic("event").any(|m| m.value["kind"] == "Abort"),
        "the abort is in the log"
    );
    assert!(
        log.topic("cycle").any(|m| m.value["mode"] == "MISSION"),
        "the mission is in the log"
    );

    // A download cut short resumes from the bytes it has (the vehicle is still writing the
    // log, so the second download is longer, and starts with the first).
    let part = dir.join("part.mcap");
    fs::write(&part, &bytes[..bytes.len() / 2]).unwrap();
    let resumed = ok(&fly.gcs(
        &["log", "download", name, "--out", part.to_str().unwrap()],
        &dir,
    ));
    assert!(resumed.contains("resumed at byte"), "{resumed}");
    let again = fs::read(&part).unwrap();
    assert!(again.len() >= bytes.len());
    assert_eq!(
        again[..bytes.len()],
        bytes[..],
        "the resumed log starts with the first"
    );
    assert!(read_log(&again).unwrap().topic("cycle").count() >= cycles);
}

#[test]
fn a_mission_the_vehicle_refuses_prints_its_reason() {
    let dir = Scratch::new("refused-mission");
    let fly = fly(&dir.join("vehicle"));
    // The mission is fine against the defaults (the local check passes), but the vehicle
    // now allows ±20° of pitch and the sine asks for ±30°.
    ok(&fly.gcs(&["param", "set", "PIT_LIMIT", "20"], &dir));
    let err = fails_with(&fly.gcs(&["mission", "upload", MISSION], &dir), 2);
    assert!(err.contains("amplitude_deg"), "{err}");
    assert!(err.contains("PIT_LIMIT"), "{err}");
    // Nothing was loaded.
    let start = fails_with(&fly.gcs(&["mission", "start"], &dir), 2);
    assert!(start.contains("no mission loaded"), "{start}");

    // A mission that fails the local check never reaches the vehicle, which need not even
    // be there: bad input (2), not a timeout (3).
    let bad = dir.join("bad.toml");
    fs::write(
        &bad,
        fs::read_to_string(MISSION)
            .unwrap()
            .replace("amplitude_deg = 30.0", "amplitude_deg = 95.0"),
    )
    .unwrap();
    let err = fails_with(
        &gcs_at(
            &closed_port(),
            &["mission", "upload", bad.to_str().unwrap()],
            &dir,
        ),
        2,
    );
    assert!(err.contains("amplitude_deg"), "{err}");
    assert!(err.contains("--no-local-check"), "{err}");
}

#[test]
fn no_vehicle_is_a_clear_timeout() {
    let dir = Scratch::new("no-vehicle");
    let port = closed_port();
    let o = gcs_at(&port, &["status"], &dir);
    let err = fails_with(&o, 3);
    assert!(
        err.contains(&format!(
            "no heartbeat from {port} within 3 s: is `sepiida fly` running and is --vehicle right?"
        )),
        "{err}"
    );
    let o = gcs_at(
        &port,
        &[
            "--timeout",
            "0.2",
            "--retries",
            "2",
            "param",
            "get",
            "PIT_KP",
        ],
        &dir,
    );
    let err = fails_with(&o, 3);
    assert!(
        err.contains("did not answer PIT_KP (2 tries, 0.2 s each)"),
        "{err}"
    );
}

#[test]
fn signing_refuses_a_ground_station_without_the_key() {
    let dir = Scratch::new("signing");
    let key = dir.join("glider.key");
    let key_s = key.to_str().unwrap();
    let made = ok(&gcs_at("127.0.0.1:9", &["key", "generate", key_s], &dir));
    assert!(made.contains("fingerprint"), "{made}");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(&key).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "the key is readable by its owner only");
    }
    let hex = fs::read_to_string(&key).unwrap().trim().to_string();
    // Never overwritten; `show` gives the fingerprint, never the key.
    fails_with(&gcs_at("127.0.0.1:9", &["key", "generate", key_s], &dir), 2);
    assert_eq!(fs::read_to_string(&key).unwrap().trim(), hex);
    let shown = ok(&gcs_at("127.0.0.1:9", &["key", "show", key_s], &dir));
    assert!(!shown.contains(&hex[..16]), "{shown}");
    assert!(made.contains(shown.split_whitespace().last().unwrap()));

    let fly = Fly::start(&dir.join("vehicle"), &["--key", key_s]);
    // Without the key: reads still work, the set is refused and changes nothing.
    let status = ok(&fly.gcs(&["status"], &dir));
    assert!(status.contains("signing off"), "{status}");
    let o = fly.gcs(&["param", "set", "PIT_KP", "0.4"], &dir);
    assert!(
        !o.status.success(),
        "an unsigned set must fail: {}",
        stdout(&o)
    );
    let err = stderr(&o);
    assert!(err.contains("signing") || err.contains("--key"), "{err}");
    let get = ok(&fly.gcs(&["param", "get", "PIT_KP"], &dir));
    assert_eq!(get.trim(), "PIT_KP = 0.3");
    let o = fly.gcs(&["mission", "abort"], &dir);
    assert!(!o.status.success(), "an unsigned abort must fail");

    // With it: accepted.
    let set = ok(&fly.gcs(&["--key", key_s, "param", "set", "PIT_KP", "0.4"], &dir));
    assert!(set.contains("PIT_KP = 0.4"), "{set}");
    let status = ok(&fly.gcs(&["--key", key_s, "status"], &dir));
    assert!(status.contains("signing on"), "{status}");
    assert!(status.contains("0 bad signatures"), "{status}");

    // Another key: the vehicle drops our frames, so it never learns where we are and we
    // hear nothing; the message names the key as a cause.
    let other = dir.join("other.key");
    ok(&gcs_at(
        "127.0.0.1:9",
        &["key", "generate", other.to_str().unwrap()],
        &dir,
    ));
    let o = fly.gcs(&["--key", other.to_str().unwrap(), "status"], &dir);
    let err = fails_with(&o, 3);
    assert!(err.contains("the vehicle must have the same key"), "{err}");
}
