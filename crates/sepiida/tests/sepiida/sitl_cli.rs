//! `sepiida sitl`, `sepiida params` and `sepiida mission check` run as a user runs them: the
//! built binary, in a scratch folder, with the example missions.

use std::fs;
use std::path::Path;
use std::time::Instant;

use sepiida_log::read_log;

use crate::common::*;

fn mission(name: &str) -> String {
    format!("{}/../../missions/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The value column of the summary line labelled `label`.
fn summary_value<'a>(summary: &'a str, label: &str) -> &'a str {
    summary
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` line in\n{summary}"))[label.len()..]
        .trim()
}

/// A run that should fail on its input: status 2, nothing on stdout, the error on stderr.
fn refused(args: &[&str], cwd: &Path) -> String {
    let o = sepiida(args, cwd);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    stderr(&o)
}

#[test]
fn pitch_sine_pid_tracks_within_3_degrees_and_logs_every_cycle() {
    let dir = Scratch::new("pitch-sine");
    let out = dir.join("run");
    let o = sepiida(
        &[
            "sitl",
            &mission("pitch-sine-pid.toml"),
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary = stdout(&o);
    assert_eq!(
        fs::read_to_string(out.join("summary.txt")).unwrap(),
        summary
    );
    assert_eq!(summary_value(&summary, "ended"), "complete");

    // "RMS pitch error 1.75 deg over 240 s; 1.63 deg after its first 60 s"
    let sine = summary_value(&summary, "step 1 pitch_sine");
    let settled: f64 = sine
        .split("; ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{sine}"));
    assert!(settled <= 3.0, "{sine}");

    // "260.04 s in 13002 cycles of 20 ms"
    let simulated = summary_value(&summary, "simulated");
    let cycles: usize = simulated.split(' ').nth(3).unwrap().parse().unwrap();
    let log = read_log(&fs::read(out.join("flight.mcap")).unwrap()).unwrap();
    assert!(log.is_complete(), "{:?}", log.end);
    assert_eq!(log.topic("cycle").count(), cycles, "{simulated}");
    assert_eq!(log.topic("truth").count(), cycles);
    let meta = log.meta.unwrap();
    assert_eq!(meta.vehicle, "Sepiida");
    assert_eq!(meta.software_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(meta.extra["mission"], "pitch-sine-pid");
    assert_eq!(meta.extra["seed"], "1");
    assert!(meta.started_at.ends_with('Z'), "{}", meta.started_at);

    // The parameters in force are saved, and load back as the defaults they were.
    let params = fs::read_to_string(out.join("params.toml")).unwrap();
    assert!(params.contains("PIT_KP = 0.3"), "{params}");
    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(
        csv.starts_with("time_s,pitch_true_deg,pitch_estimate_deg,pitch_reference_deg,"),
        "{}",
        &csv[..200]
    );
    assert_eq!(csv.lines().count(), cycles + 1);
    assert!(!out.join("pitch.png").exists());
}

#[test]
fn yo_with_a_leak_aborts_exits_4_and_logs_one_leak_abort() {
    let dir = Scratch::new("yo-leak");
    let out = dir.join("run");
    let o = sepiida(
        &[
            "sitl",
            &mission("yo-2-8m.toml"),
            "--inject",
            "leak@60",
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    // The last line says why the status is 4.
    let err = stderr(&o);
    assert!(
        err.lines().last().is_some_and(
            |l| l.starts_with("exit status 4: the mission did not complete: aborted: LEAK")
        ),
        "{err}"
    );
    let summary = stdout(&o);
    assert!(
        summary_value(&summary, "ended").starts_with("aborted: LEAK"),
        "{summary}"
    );
    assert!(
        summary_value(&summary, "abort").starts_with("LEAK at 60.0"),
        "{summary}"
    );
    assert_eq!(summary_value(&summary, "faults injected"), "leak@60");

    let log = read_log(&fs::read(out.join("flight.mcap")).unwrap()).unwrap();
    assert!(log.is_complete());
    let aborts: Vec<_> = log
        .topic("event")
        .filter(|m| m.value["kind"] == "Abort")
        .collect();
    assert_eq!(aborts.len(), 1, "{aborts:?}");
    assert_eq!(aborts[0].value["reason"], "LEAK");
    assert_eq!(aborts[0].value["event"]["Abort"], "Leak");
    // The same abort is in the cycle record, once.
    let in_cycles = log
        .topic("cycle")
        .flat_map(|m| m.value["events"].as_array().unwrap().clone())
        .filter(|e| e.get("Abort").is_some())
        .count();
    assert_eq!(in_cycles, 1);
    assert!(log.topic("event").any(|m| m.value["kind"] == "Surfaced"));
    assert_eq!(log.meta.unwrap().extra["faults"], "leak@60");
}

#[test]
fn yo_with_plots_writes_the_figures_and_reports_the_turns() {
    let dir = Scratch::new("yo-plots");
    let out = dir.join("run");
    let o = sepiida(
        &[
            "sitl",
            &mission("yo-2-8m.toml"),
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for f in ["pitch.png", "depth.png"] {
        let bytes = fs::read(out.join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{f}");
    }
    for f in ["pitch.svg", "depth.svg"] {
        assert!(
            fs::read_to_string(out.join(f)).unwrap().contains("<svg"),
            "{f}"
        );
    }
    // Three bottoms and two tops (the last climb surfaces), each within 0.5 m.
    let summary = stdout(&o);
    let start = summary.find("step 0 yo turns").unwrap();
    let turns: Vec<&str> = summary[start..]
        .lines()
        .take_while(|l| !l.starts_with("files written"))
        .collect();
    assert_eq!(turns.len(), 5, "{summary}");
    for t in &turns {
        // "… bottom 8.02 m (target 8 m, +0.02 m) at 44.3 s"
        let off: f64 = t
            .split(", ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{t}"));
        assert!(off.abs() <= 0.5, "{t}");
    }
}

#[test]
fn realtime_paces_the_run_to_the_wall_clock() {
    let dir = Scratch::new("realtime");
    fs::write(
        dir.join("wait-3s.toml"),
        "[mission]\nname = \"wait-3s\"\ntime_limit_s = 10\n\n[[step]]\nkind = \"wait\"\nduration_s = 3.0\n",
    )
    .unwrap();
    let started = Instant::now();
    let o = sepiida(&["sitl", "wait-3s.toml", "--realtime", "--no-plots"], &dir);
    let wall = started.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A lower bound only: pacing sleeps, so a slow host cannot make this fail.
    assert!(wall >= 2.5, "{wall} s");
    let summary = stdout(&o);
    assert!(
        summary_value(&summary, "host overruns").contains("of 151 cycles"),
        "{summary}"
    );
    assert!(
        stderr(&o).contains("MISSION"),
        "status lines: {}",
        stderr(&o)
    );
    // The default output folder, relative to where it ran.
    assert!(dir.join("out/sitl-wait-3s/flight.mcap").exists());
}

#[test]
fn an_unknown_fault_is_refused_with_the_list_of_faults() {
    let dir = Scratch::new("bad-fault");
    let e = refused(
        &["sitl", &mission("yo-2-8m.toml"), "--inject", "lek@3"],
        &dir,
    );
    assert!(
        e.contains(
            "`--inject` = \"lek@3\" is not allowed: FAULT@SECONDS, FAULT one of \"leak\", \
             \"pressure-fail\", \"imu-freeze\""
        ) && e.contains("(unknown fault)\n"),
        "{e}"
    );
}

#[test]
fn an_out_of_range_param_names_the_parameter_and_its_range() {
    let dir = Scratch::new("bad-param");
    let e = refused(
        &["sitl", &mission("yo-2-8m.toml"), "--param", "PIT_KP=9"],
        &dir,
    );
    assert!(
        e.starts_with("error: --param: `PIT_KP` = 9 is not allowed: [0, 2] m/rad\n"),
        "{e}"
    );
    let e = refused(
        &["sitl", &mission("yo-2-8m.toml"), "--param", "PIT_KP"],
        &dir,
    );
    assert!(
        e.contains("`--param` = \"PIT_KP\" is not allowed: NAME=VALUE (e.g. PIT_KP=0.4)"),
        "{e}"
    );
    assert!(!dir.join("out").exists(), "nothing written for a bad input");
}

#[test]
fn a_bad_parameter_file_is_named() {
    let dir = Scratch::new("bad-params-file");
    fs::write(dir.join("p.toml"), "WATER_RHO = 1200\n").unwrap();
    let e = refused(
        &["sitl", &mission("yo-2-8m.toml"), "--params", "p.toml"],
        &dir,
    );
    assert!(
        e.starts_with(
            "error: parameter file p.toml: `WATER_RHO` = 1200 is not allowed: [990, 1050] kg/m³\n"
        ),
        "{e}"
    );
}

#[test]
fn a_mission_with_a_typo_names_the_file_and_the_key() {
    let dir = Scratch::new("typo");
    let text = fs::read_to_string(mission("pitch-sine-pid.toml"))
        .unwrap()
        .replace("period_s = 60.0", "perod_s = 60.0");
    fs::write(dir.join("typo.toml"), text).unwrap();
    let e = refused(&["sitl", "typo.toml"], &dir);
    assert!(e.starts_with("error: mission file typo.toml: "), "{e}");
    assert!(e.contains("unknown field `perod_s`"), "{e}");
}

#[test]
fn a_mission_step_out_of_range_names_the_step_and_key() {
    let dir = Scratch::new("range");
    let text = fs::read_to_string(mission("pitch-sine-pid.toml"))
        .unwrap()
        .replace("amplitude_deg = 30.0", "amplitude_deg = 95");
    fs::write(dir.join("range.toml"), text).unwrap();
    for cmd in ["sitl", "mission"] {
        let args: &[&str] = if cmd == "sitl" {
            &["sitl", "range.toml"]
        } else {
            &["mission", "check", "range.toml"]
        };
        let e = refused(args, &dir);
        assert!(e.starts_with("error: mission file range.toml: "), "{e}");
        assert!(
            e.contains("`step[1].amplitude_deg` = 95 is not allowed: [0, 70] deg"),
            "{e}"
        );
    }
}

#[test]
fn an_existing_flight_log_is_never_overwritten() {
    let dir = Scratch::new("no-overwrite");
    let out = dir.join("run");
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("flight.mcap"), b"a precious log").unwrap();
    let e = refused(
        &[
            "sitl",
            &mission("yo-2-8m.toml"),
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert!(e.contains("flight.mcap already exists"), "{e}");
    assert!(e.contains("--out"), "{e}");
    assert_eq!(
        fs::read(out.join("flight.mcap")).unwrap(),
        b"a precious log"
    );
    assert!(!out.join("summary.txt").exists());
}

#[test]
fn without_out_each_run_gets_a_fresh_folder_and_the_first_log_stays() {
    let dir = Scratch::new("fresh-folder");
    let args = ["sitl", &mission("pitch-sine-pid.toml"), "--no-plots"];
    let first = sepiida(&args, &dir);
    assert_status(&first, 0);
    let log = dir.join("out/sitl-pitch-sine-pid/flight.mcap");
    let before = fs::read(&log).unwrap();
    let second = sepiida(&args, &dir);
    assert_status(&second, 0);
    assert!(
        stdout(&second).contains("sitl-pitch-sine-pid-2"),
        "{}",
        stdout(&second)
    );
    assert!(dir.join("out/sitl-pitch-sine-pid-2/flight.mcap").exists());
    assert_eq!(
        fs::read(&log).unwrap(),
        before,
        "the first log is untouched"
    );
}

#[test]
fn out_naming_a_file_is_refused_as_such() {
    let dir = Scratch::new("out-file");
    let file = dir.write("taken", "mine");
    let e = refused(
        &[
            "sitl",
            &mission("yo-2-8m.toml"),
            "--out",
            file.to_str().unwrap(),
        ],
        &dir,
    );
    assert!(e.contains("is a file, not a folder"), "{e}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "mine");
}

#[test]
fn a_refused_params_set_leaves_the_file_byte_identical() {
    let dir = Scratch::new("params-set");
    let text = "# my tuning\nPIT_KP = 0.4\n";
    fs::write(dir.join("p.toml"), text).unwrap();
    let e = refused(&["params", "set", "p.toml", "PIT_KP", "9"], &dir);
    assert!(
        e.contains("`PIT_KP` = 9 is not allowed: [0, 2] m/rad"),
        "{e}"
    );
    assert!(e.contains("unchanged"), "{e}");
    refused(&["params", "set", "p.toml", "NOT_A_PARAM", "1"], &dir);
    assert_eq!(fs::read_to_string(dir.join("p.toml")).unwrap(), text);

    // An accepted set keeps the file's other values and leaves no temporary file.
    let o = sepiida(&["params", "set", "p.toml", "PIT_KD", "0.6"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let saved = fs::read_to_string(dir.join("p.toml")).unwrap();
    assert!(
        saved.contains("PIT_KP = 0.4\n") && saved.contains("PIT_KD = 0.6\n"),
        "{saved}"
    );
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["p.toml"]);
    let o = sepiida(&["params", "check", "p.toml"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("2 of"), "{}", stdout(&o));
}

#[test]
fn params_check_lists_every_refused_entry() {
    let dir = Scratch::new("params-check");
    fs::write(dir.join("bad.toml"), "PIT_KP = 9\nFOO = 1\n").unwrap();
    let e = refused(&["params", "check", "bad.toml"], &dir);
    assert!(
        e.starts_with("error: parameter file bad.toml: 2 entries refused"),
        "{e}"
    );
    // Each refused entry names its line.
    assert!(
        e.contains("\n  line 1: `PIT_KP` = 9 is not allowed: [0, 2] m/rad\n"),
        "{e}"
    );
    assert!(
        e.contains(
            "\n  line 2: `FOO` = 1 is not allowed: a flight-software parameter: see `sepiida \
             params list`"
        ),
        "{e}"
    );
}

#[test]
fn params_check_on_a_vehicle_file_says_what_a_parameter_file_is() {
    let dir = Scratch::new("params-vehicle");
    let vehicle = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/sepiida.toml");
    let e = refused(&["params", "check", vehicle], &dir);
    assert!(e.contains("expected a number"), "{e}");
    assert!(
        e.contains("hint: a parameter file holds only `NAME = value` lines"),
        "{e}"
    );
}

#[test]
fn a_parameter_in_lower_case_gets_the_upper_case_name() {
    let dir = Scratch::new("param-case");
    let e = refused(
        &["sitl", &mission("yo-2-8m.toml"), "--param", "pit_kp=0.3"],
        &dir,
    );
    assert!(
        e.contains(
            "error: --param: `pit_kp` = 0.3 is not allowed: a flight-software parameter: see \
             `sepiida params list`\n"
        ),
        "{e}"
    );
    assert!(
        e.contains("hint: parameter names are upper case: PIT_KP"),
        "{e}"
    );
}

#[test]
fn a_mistyped_value_inside_a_step_names_the_step_and_the_key() {
    let dir = Scratch::new("step-type");
    let text = fs::read_to_string(mission("dive-and-surface.toml"))
        .unwrap()
        .replacen("duration_s = 20.0", "duration_s = \"twenty\"", 1);
    dir.write("m.toml", &text);
    let e = refused(&["mission", "check", "m.toml"], &dir);
    assert!(e.contains("kind `wait`"), "{e}");
    assert!(e.contains("in `duration_s`"), "{e}");
    assert!(e.contains("(line "), "{e}");
}

#[test]
fn params_list_shows_every_parameter() {
    let dir = Scratch::new("params-list");
    let o = sepiida(&["params", "list"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("NAME "), "{text}");
    let kp = text.lines().find(|l| l.starts_with("PIT_KP ")).unwrap();
    assert!(kp.contains("m/rad") && kp.contains("[0, 2]"), "{kp}");
    assert!(text.lines().count() > 30, "{text}");
}

#[test]
fn mission_check_prints_the_steps_and_the_yo_trims() {
    let dir = Scratch::new("mission-check");
    let o = sepiida(&["mission", "check", &mission("yo-2-8m.toml")], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("step[0] yo: between 2 m and 8 m, 3 cycles"),
        "{text}"
    );
    assert!(text.contains("controller model"), "{text}");
    // Both trims, with pitch, bladder and PWM.
    let down = text
        .lines()
        .find(|l| l.trim_start().starts_with("down"))
        .unwrap();
    let up = text
        .lines()
        .find(|l| l.trim_start().starts_with("up"))
        .unwrap();
    for l in [down, up] {
        assert!(
            l.contains("pitch") && l.contains("bladder") && l.contains("PWM"),
            "{l}"
        );
    }
    assert!(down.contains("ξ -30.0°"), "{down}");
    assert!(text.contains("step[1] surface"), "{text}");
}
