//! `sepiida log recover`: a log cut short the way a killed writer leaves it becomes a finished,
//! indexed log with the same messages; and (ignored tier) the pip `mcap` package's default
//! reader, which cannot open a killed log, opens the recovered one and a finished one and
//! finds a JSON Schema on every channel that the messages follow.

use std::process::Command;
use std::time::Duration;

use sepiida_log::{LogEnd, read_log};

use crate::common::*;

fn mission(name: &str) -> String {
    format!("{}/../../missions/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A finished SITL log of the Fig. 22 mission in `dir/run/flight.mcap`.
fn finished_log(dir: &Scratch) -> std::path::PathBuf {
    let out = dir.file("run");
    let o = sepiida(
        &[
            "sitl",
            &mission("pitch-sine-pid.toml"),
            "--no-plots",
            "--out",
            &out,
        ],
        dir,
    );
    assert_status(&o, 0);
    dir.path().join("run/flight.mcap")
}

type Raw = (String, u32, u64, serde_json::Value);

fn raw(bytes: &[u8]) -> (LogEnd, Vec<Raw>) {
    let c = read_log(bytes).unwrap();
    let m = c
        .messages
        .iter()
        .map(|m| (m.topic.clone(), m.sequence, m.log_time_ns, m.value.clone()))
        .collect();
    (c.end, m)
}

#[test]
fn a_cut_log_is_recovered_into_a_finished_one_with_every_whole_chunk() {
    let dir = Scratch::new("log-recover");
    let bytes = std::fs::read(finished_log(&dir)).unwrap();
    // What a killed writer leaves: whole chunks and one torn one, no summary, no footer.
    let cut = &bytes[..bytes.len() * 3 / 5];
    let cut_path = dir.write("cut.mcap", "");
    std::fs::write(&cut_path, cut).unwrap();
    let (end, before) = raw(cut);
    assert_eq!(end, LogEnd::Truncated);
    assert!(before.len() > 10_000, "{}", before.len());

    let out = dir.file("fixed.mcap");
    let o = sepiida(
        &["log", "recover", &cut_path.to_string_lossy(), "-o", &out],
        &dir,
    );
    assert_status(&o, 0);
    assert!(
        stdout(&o).contains(&format!(
            "recovered {} messages on 3 channels",
            before.len()
        )),
        "{}",
        stdout(&o)
    );
    let (end, after) = raw(&std::fs::read(&out).unwrap());
    assert_eq!(end, LogEnd::Complete);
    assert_eq!(
        after, before,
        "the same messages, sequence numbers and times"
    );
    let fixed = read_log(&std::fs::read(&out).unwrap()).unwrap();
    assert!(
        fixed.meta.is_some() && fixed.clock.is_some(),
        "metadata copied"
    );
    for c in &fixed.channels {
        assert!(
            c.schema
                .as_ref()
                .is_some_and(|s| s["properties"].is_object()),
            "{}: {:?}",
            c.topic,
            c.schema
        );
    }

    // The default output name, and never over an existing file.
    let o = sepiida(&["log", "recover", &cut_path.to_string_lossy()], &dir);
    assert_status(&o, 0);
    assert!(dir.path().join("cut.recovered.mcap").exists());
    let o = sepiida(
        &["log", "recover", &cut_path.to_string_lossy(), "-o", &out],
        &dir,
    );
    assert_status(&o, 2);
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    // Not a log at all: refused, nothing written.
    let junk = dir.write("junk.mcap", "not a log");
    let o = sepiida(
        &[
            "log",
            "recover",
            &junk.to_string_lossy(),
            "-o",
            &dir.file("j.mcap"),
        ],
        &dir,
    );
    assert_status(&o, 2);
    assert!(!dir.path().join("j.mcap").exists());
}

/// `python3`, or the interpreter `SEPIIDA_PYTHON` names.
fn python() -> String {
    std::env::var("SEPIIDA_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

#[test]
#[ignore = "needs python3 with mcap==1.6.0 and jsonschema==4.26.0 (pip); run by .ci/run"]
fn the_pip_mcap_default_reader_opens_recovered_and_finished_logs() {
    let probe = Command::new(python())
        .args(["-c", "import mcap, jsonschema"])
        .output();
    match &probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "mcap and jsonschema are not importable by {}: pip install mcap==1.6.0 \
             jsonschema==4.26.0 (.ci/run does)\n{}",
            python(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!(
            "cannot run {} ({e}): install Python 3 and the packages",
            python()
        ),
    }
    let dir = Scratch::new("log-pip-mcap");
    let finished = finished_log(&dir);

    // A real kill: `sitl --realtime` writes as a vehicle does, and SIGKILL leaves no summary.
    let mut child = Command::new(BIN)
        .args([
            "sitl",
            &mission("pitch-sine-pid.toml"),
            "--realtime",
            "--no-plots",
            "--out",
        ])
        .arg(dir.path().join("killed"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let killed = dir.path().join("killed/flight.mcap");
    let (end, _) = raw(&std::fs::read(&killed).unwrap());
    assert_eq!(end, LogEnd::Truncated, "the kill left an unfinished log");
    let recovered = dir.file("recovered.mcap");
    let o = sepiida(
        &[
            "log",
            "recover",
            &killed.to_string_lossy(),
            "-o",
            &recovered,
        ],
        &dir,
    );
    assert_status(&o, 0);

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/mcap_reader_check.py");
    let o = Command::new(python())
        .arg(script)
        .arg(&finished)
        .arg(&recovered)
        .arg(&killed)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    eprintln!("{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.status.success() && out.ends_with("ok\n"),
        "the pip mcap check failed:\n{out}"
    );
}
