//! `sepiida sitl --inject`: a fault that cannot strike is refused, one that did not strike is
//! said, and a recovery without a depth sensor ends SURFACED in the summary only once the
//! flight software says so.

use crate::common::*;

fn mission(name: &str) -> String {
    format!("{}/../../missions/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn line<'a>(summary: &'a str, label: &str) -> &'a str {
    summary
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` line in\n{summary}"))[label.len()..]
        .trim()
}

#[test]
fn a_fault_after_the_end_of_the_mission_is_not_silent() {
    let dir = Scratch::new("inject-late");
    let out = dir.file("run");
    // The Fig. 22 mission completes at 260 s; leak@400 never strikes.
    let o = sepiida(
        &[
            "sitl",
            &mission("pitch-sine-pid.toml"),
            "--inject",
            "leak@400",
            "--no-plots",
            "--out",
            &out,
        ],
        &dir,
    );
    assert_status(&o, 0);
    let err = stderr(&o);
    assert!(
        err.contains("warning: --inject leak@400 strikes after"),
        "{err}"
    );
    assert!(
        err.contains("warning: --inject leak@400 never struck"),
        "{err}"
    );
    let summary = stdout(&o);
    assert_eq!(
        line(&summary, "faults injected"),
        "leak@400 (NEVER STRUCK: the run ended at 260.04 s)"
    );

    // Past the time cap it could never strike: refused before anything is written.
    let o = sepiida(
        &[
            "sitl",
            &mission("pitch-sine-pid.toml"),
            "--inject",
            "leak@5000",
            "--no-plots",
            "--out",
            &dir.file("refused"),
        ],
        &dir,
    );
    assert_status(&o, 2);
    assert!(
        !dir.path().join("refused").exists(),
        "nothing is written for a refused run"
    );
    assert!(
        stderr(&o).contains("--inject leak@5000: 5000 s is past the run's time cap of 1050 s"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn without_a_depth_sensor_the_summary_says_surfaced_only_when_the_flight_software_does() {
    let dir = Scratch::new("inject-pressure");
    let out = dir.file("run");
    let o = sepiida(
        &[
            "sitl",
            &mission("yo-2-8m.toml"),
            "--inject",
            "pressure-fail@60",
            "--no-plots",
            "--out",
            &out,
        ],
        &dir,
    );
    assert_status(&o, 4);
    let summary = stdout(&o);
    assert!(
        line(&summary, "ended").starts_with("aborted: SENSOR_INVALID"),
        "{summary}"
    );
    let abort = line(&summary, "abort");
    assert!(
        abort.contains("SURFACED (presumed: no valid depth"),
        "{abort}"
    );
    // The last row of the time series is the flight software's mode: 4 = SURFACED.
    let csv = std::fs::read_to_string(dir.path().join("run/timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let mode = header.iter().position(|h| *h == "mode").unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!(last[mode], "4", "{}", csv.lines().last().unwrap());
}
