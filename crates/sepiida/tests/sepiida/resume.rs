//! Item 13 of issue 14: a resumed download checks the whole local prefix (CRC-32 over FTP),
//! and what a `kill -9`ed download received is kept. Before, a local copy with 4 bytes
//! changed at offset 50 was "resumed" (only its last 239 bytes were compared) and the
//! corruption kept; and a killed `gcs` wrote nothing.

use std::fs;
use std::process::Stdio;
use std::time::{Duration, Instant};

use super::common::Scratch;
use super::fly::{Fly, ok};

fn log_name(fly: &Fly, dir: &std::path::Path) -> String {
    let logs = ok(&fly.gcs(&["log", "list"], dir));
    logs.lines()
        .filter_map(|l| l.split_whitespace().next())
        .find(|n| n.starts_with("flight-") && n.ends_with(".mcap"))
        .unwrap_or_else(|| panic!("no log listed:\n{logs}"))
        .to_string()
}

#[test]
fn a_corrupted_local_prefix_is_downloaded_again_and_a_killed_download_resumes() {
    let dir = Scratch::new("resume");
    let fly = Fly::start(dir.path(), &["--duration", "40"]);
    std::thread::sleep(Duration::from_secs(6));
    let name = log_name(&fly, dir.path());
    let full = dir.path().join("full.mcap");
    ok(&fly.gcs(
        &["log", "download", &name, "--out", full.to_str().unwrap()],
        dir.path(),
    ));
    let first = fs::read(&full).unwrap();
    assert!(first.len() > 100_000, "{} bytes", first.len());

    // Half of it, with 4 bytes changed at offset 50.
    let part = dir.path().join("part.mcap");
    let mut bad = first[..first.len() / 2].to_vec();
    bad[50..54].copy_from_slice(&[0xde, 0xad, 0xbe, 0xef]);
    fs::write(&part, &bad).unwrap();
    let out = ok(&fly.gcs(
        &["log", "download", &name, "--out", part.to_str().unwrap()],
        dir.path(),
    ));
    assert!(out.contains("CRC-32 differs"), "{out}");
    assert!(!out.contains("resumed at byte"), "{out}");
    let again = fs::read(&part).unwrap();
    assert_eq!(again[..first.len()], first[..], "the corruption is gone");

    // A download killed half-way keeps what it received, and the same command resumes.
    let killed = dir.path().join("killed.mcap");
    let mut child = fly
        .gcs_command(
            &["log", "download", &name, "--out", killed.to_str().unwrap()],
            dir.path(),
        )
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut held = 0;
    while start.elapsed() < Duration::from_secs(10) {
        held = fs::metadata(&killed).map_or(0, |m| m.len());
        if held >= 32 * 1024 {
            break;
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    child.kill().unwrap(); // SIGKILL: no chance to tidy up
    child.wait().unwrap();
    let kept = fs::read(&killed).unwrap();
    assert!(kept.len() >= 32 * 1024, "{} bytes kept", kept.len());
    assert_eq!(
        kept[..],
        again[..kept.len()],
        "what was kept is the log's start"
    );
    let out = ok(&fly.gcs(
        &["log", "download", &name, "--out", killed.to_str().unwrap()],
        dir.path(),
    ));
    assert!(
        out.contains(&format!("resumed at byte {}", kept.len())),
        "held {held}, kept {}: {out}",
        kept.len()
    );
    let whole = fs::read(&killed).unwrap();
    assert_eq!(whole[..again.len()], again[..]);
}
