//! The `sepiida` binary as a user runs it: files written, messages and exit statuses.

use std::fs;

use crate::common::*;
const PAPER_VEHICLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/sepiida.toml");
const ROGUE_VEHICLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/rogue.toml");
const PAPER_SCENARIOS: [&str; 4] = [
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/fig15-pwm-staircase.toml"
    ),
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/fig18-mass-steps.toml"
    ),
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/fig21-pwm-cycle.toml"
    ),
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/glide-30deg.toml"
    ),
];

fn paper_vehicle_text() -> String {
    fs::read_to_string(PAPER_VEHICLE).expect("read vehicles/sepiida.toml")
}

/// Replace exactly one occurrence of `from`, so that a change to the vehicle file that
/// makes the edit miss fails loudly instead of testing the unmodified file.
fn edit_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
    text.replacen(from, to, 1)
}

/// The number that follows `label` on its line of `text`.
fn number_after(text: &str, label: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(label))
        .unwrap_or_else(|| panic!("no line starting with {label:?} in\n{text}"));
    let rest = line.trim_start()[label.len()..].trim_start();
    let num: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '-' || *c == '.')
        .collect();
    num.parse()
        .unwrap_or_else(|_| panic!("no number after {label:?} in {line:?}"))
}

// ---------------------------------------------------------------------------------------
// simulate

#[test]
fn simulate_without_arguments_runs_fig15_into_out() {
    let dir = Scratch::new("default");
    let o = sepiida(&["simulate"], dir.path());
    assert_status(&o, 0);

    let out = dir.path().join("out/fig15-pwm-staircase");
    for f in [
        "timeseries.csv",
        "pitch.png",
        "pitch.svg",
        "depth_speed.png",
        "depth_speed.svg",
        "summary.txt",
    ] {
        assert!(out.join(f).is_file(), "{f} not written");
    }

    let csv = fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "time_s",
        "pitch_deg",
        "depth_m",
        "r_m_cm",
        "r_m_command_cm",
        "pwm_command_counts",
        "bladder_cm3",
        "speed_m_s",
        "angle_of_attack_deg",
    ] {
        assert!(header.contains(&col), "no {col} in {header:?}");
    }
    // 500 s at 0.1 s, plus t = 0.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 5001);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));

    const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    for png in ["pitch.png", "depth_speed.png"] {
        let bytes = fs::read(out.join(png)).unwrap();
        assert!(bytes.starts_with(PNG_SIGNATURE), "{png} is not a PNG");
    }
    let svg = fs::read_to_string(out.join("pitch.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "pitch.svg is not an SVG");

    let text = stdout(&o);
    assert!(text.contains("pitch range"), "{text}");
    // The staircase PWM 5 → 17 spans about ±50° at rest.
    let lo = number_after(&text, "pitch range");
    assert!(
        (-56.0..-45.0).contains(&lo),
        "pitch minimum {lo} in\n{text}"
    );
    assert!(text.contains("Fig. 15"), "{text}");
    assert!(text.contains("Sepiida"), "{text}");
    // Aligned: every value starts in the same column, after its label (or none, for the
    // continuation lines of the file list).
    for line in text.lines() {
        let chars: Vec<char> = line.chars().collect();
        assert!(
            chars.len() > 18 && chars[17] == ' ' && chars[18] != ' ',
            "misaligned summary line {line:?}"
        );
    }
    let summary = fs::read_to_string(out.join("summary.txt")).unwrap();
    assert_eq!(
        summary, text,
        "summary.txt differs from the printed summary"
    );

    // At rest the whole run: no angle panel, and the summary says why.
    let svg = fs::read_to_string(out.join("depth_speed.svg")).unwrap();
    assert!(!svg.contains("angle of attack"), "empty angle panel drawn");
    assert!(svg.contains("speed V (m/s)"), "no speed panel");
    assert!(
        text.contains("depth_speed has no angle panel: V < 0.01 m/s throughout"),
        "{text}"
    );
}

#[test]
fn a_gliding_run_draws_the_angle_panel() {
    let dir = Scratch::new("angles");
    let out = dir.path().join("run");
    let o = sepiida(
        &[
            "simulate",
            PAPER_SCENARIOS[3],
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let svg = fs::read_to_string(out.join("depth_speed.svg")).unwrap();
    assert!(svg.contains("angle of attack α"), "no angle panel");
    assert!(svg.contains("glide path ξ"), "no glide-path line");
    assert!(!stdout(&o).contains("figure note"), "{}", stdout(&o));
}

#[test]
fn simulate_runs_a_builtin_scenario_by_name() {
    // From an empty folder, so that no file can be what runs.
    for (arg, name) in [
        ("fig18-mass-steps", "fig18-mass-steps"),
        ("glide-30deg.toml", "glide-30deg"),
    ] {
        let dir = Scratch::new("by-name");
        let o = sepiida(&["simulate", arg, "--no-plots"], dir.path());
        assert_status(&o, 0);
        let text = stdout(&o);
        assert!(
            text.contains(&format!("built-in scenarios/paper/{name}.toml")),
            "{text}"
        );
        let out = dir.path().join("out").join(name);
        assert!(out.join("timeseries.csv").is_file(), "{arg}");
    }
}

/// The open-loop model has no free surface: a run that rises through z = 0 without a
/// surface stop flies on as if submerged, and the summary says so; with `stop.surfaced` it
/// stops at z = 0 and says nothing.
#[test]
fn a_run_above_the_surface_is_named_in_the_summary() {
    let dir = Scratch::new("above-surface");
    let fig15 = fs::read_to_string(PAPER_SCENARIOS[0]).unwrap();
    // 100 cm³ past neutral: 0.1 kg light, it rises from 3 m.
    let light = edit_once(&fig15, "volume_cm3 = 500.0", "volume_cm3 = 600.0");
    let stopped = format!("{light}\n[stop]\nsurfaced = true\n");
    for (name, text, above) in [
        ("light.toml", light.as_str(), true),
        ("light-stopped.toml", stopped.as_str(), false),
        ("fig15.toml", fig15.as_str(), false),
    ] {
        let path = dir.write(name, text);
        let out = dir.path().join(name.replace(".toml", ""));
        let o = sepiida(
            &[
                "simulate",
                path.to_str().unwrap(),
                "--no-plots",
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_status(&o, 0);
        let text = stdout(&o);
        assert_eq!(text.contains("above the surface"), above, "{name}:\n{text}");
        if above {
            let line = text
                .lines()
                .find(|l| l.starts_with("above the surface"))
                .unwrap();
            assert!(line.contains("no surface"), "{line}");
            assert!(line.contains("stop.surfaced"), "{line}");
            assert!(
                number_after(line.split("shallowest").nth(1).unwrap(), "") < -1.0,
                "{line}"
            );
        }
    }
}

#[test]
fn a_file_wins_over_the_builtin_of_its_name() {
    let dir = Scratch::new("file-wins");
    // Named like a built-in, but invalid: the error proves the file was read.
    dir.write("fig18-mass-steps.toml", PWM_STEPS_SCENARIO);
    let err = simulate_fails(&["fig18-mass-steps.toml"], &dir);
    assert!(
        err.starts_with("error: scenario file fig18-mass-steps.toml: "),
        "{err}"
    );
    assert!(err.contains("movable_mass.pwm[1]"), "{err}");
}

#[test]
fn unknown_scenario_name_lists_the_builtins() {
    let dir = Scratch::new("unknown-name");
    let err = simulate_fails(&["fig99-nothing"], &dir);
    // A bare word is a name: it is not called a file.
    assert!(
        err.starts_with("error: scenario fig99-nothing: no built-in scenario of that name"),
        "{err}"
    );
    let hint = err
        .lines()
        .find(|l| l.starts_with("hint: "))
        .unwrap_or_else(|| panic!("no hint in {err}"));
    for name in [
        "fig15-pwm-staircase",
        "fig18-mass-steps",
        "fig21-pwm-cycle",
        "glide-30deg",
    ] {
        assert!(hint.contains(name), "{name} not in {hint}");
    }
    assert!(hint.contains("sepiida scenarios"), "{hint}");
}

#[test]
fn a_prefix_names_the_one_builtin_it_starts() {
    let dir = Scratch::new("prefix");
    let o = sepiida(&["simulate", "fig15", "--no-plots"], dir.path());
    assert_status(&o, 0);
    assert!(
        stdout(&o).contains("scenarios/paper/fig15-pwm-staircase.toml"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn a_mission_given_to_simulate_points_to_sitl() {
    let dir = Scratch::new("mission-to-simulate");
    let mission = concat!(env!("CARGO_MANIFEST_DIR"), "/../../missions/yo-2-8m.toml");
    let err = simulate_fails(&[mission], &dir);
    assert!(
        err.contains("hint: this is a mission for the flight software"),
        "{err}"
    );
    assert!(err.contains(&format!("`sepiida sitl {mission}`")), "{err}");
}

#[test]
fn simulate_runs_every_paper_scenario_file() {
    for scenario in PAPER_SCENARIOS {
        let dir = Scratch::new("paper");
        let out = dir.path().join("run");
        let o = sepiida(
            &[
                "simulate",
                scenario,
                "--out",
                out.to_str().unwrap(),
                "--no-plots",
            ],
            dir.path(),
        );
        assert_status(&o, 0);
        assert!(out.join("timeseries.csv").is_file(), "{scenario}");
        assert!(out.join("summary.txt").is_file(), "{scenario}");
        assert!(
            !out.join("pitch.png").exists(),
            "--no-plots drew {scenario}"
        );
        assert!(stdout(&o).contains("end of scenario"), "{}", stdout(&o));
    }
}

#[test]
fn simulate_with_a_vehicle_file_names_it() {
    let dir = Scratch::new("vehicle");
    let out = dir.path().join("run");
    let o = sepiida(
        &[
            "simulate",
            PAPER_SCENARIOS[3],
            "--vehicle",
            ROGUE_VEHICLE,
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    assert!(stdout(&o).contains("ROGUE"), "{}", stdout(&o));
}

#[test]
fn same_inputs_give_identical_time_series() {
    let dir = Scratch::new("determinism");
    let csv = |run: &str| {
        let out = dir.path().join(run);
        let o = sepiida(
            &[
                "simulate",
                PAPER_SCENARIOS[1],
                "--out",
                out.to_str().unwrap(),
                "--no-plots",
            ],
            dir.path(),
        );
        assert_status(&o, 0);
        fs::read(out.join("timeseries.csv")).unwrap()
    };
    assert!(csv("a") == csv("b"), "two runs of fig18 differ");
}

// simulate: the output folder

#[test]
fn simulate_reruns_into_a_fresh_folder_and_keeps_the_one_before() {
    let dir = Scratch::new("rerun");
    for _ in 0..2 {
        let o = sepiida(&["simulate", "fig18-mass-steps", "--no-plots"], dir.path());
        assert_status(&o, 0);
    }
    let first = dir.join("out/fig18-mass-steps");
    let second = dir.join("out/fig18-mass-steps-2");
    for run in [&first, &second] {
        for f in ["timeseries.csv", "summary.txt"] {
            assert!(run.join(f).is_file(), "{} lacks {f}", run.display());
        }
    }
    assert!(!dir.join("out/fig18-mass-steps-3").exists());
    // Named with --out, the same folder is rerun into.
    for _ in 0..2 {
        let o = sepiida(
            &[
                "simulate",
                "fig18-mass-steps",
                "--no-plots",
                "--out",
                "mine",
            ],
            dir.path(),
        );
        assert_status(&o, 0);
    }
    assert!(dir.join("mine/summary.txt").is_file());
    assert!(!dir.join("mine-2").exists());
}

#[test]
fn simulate_never_writes_into_a_folder_holding_other_files() {
    let dir = Scratch::new("foreign");
    let out = dir.join("mine");
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("notes.txt"), "keep me").unwrap();
    fs::write(out.join("timeseries.csv"), "my own data").unwrap();
    let o = sepiida(
        &["simulate", "--no-plots", "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(
        err.contains("notes.txt") && err.contains("empty or new folder"),
        "{err}"
    );
    assert_eq!(
        fs::read_to_string(out.join("timeseries.csv")).unwrap(),
        "my own data"
    );
}

#[test]
fn simulate_out_naming_a_file_is_refused_as_such() {
    let dir = Scratch::new("out-is-file");
    let file = dir.write("taken", "mine");
    let o = sepiida(
        &["simulate", "--no-plots", "--out", file.to_str().unwrap()],
        dir.path(),
    );
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains("is a file, not a folder"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("os error"), "{}", stderr(&o));
}

// ---------------------------------------------------------------------------------------
// simulate: bad inputs, exit status 2, the file named first

/// Run `simulate` expecting a bad-input failure; returns stderr.
fn simulate_fails(args: &[&str], dir: &Scratch) -> String {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.push("--no-plots");
    let o = sepiida(&all, dir.path());
    assert_status(&o, 2);
    let err = stderr(&o);
    assert!(err.starts_with("error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        !dir.path().join("out").exists(),
        "output written for a bad input"
    );
    err
}

#[test]
fn vehicle_with_a_typo_key_is_refused() {
    let dir = Scratch::new("typo");
    let text = edit_once(&paper_vehicle_text(), "\nk_d0 = ", "\nk_do = ");
    let path = dir.write("typo.toml", &text);
    let err = simulate_fails(&["--vehicle", path.to_str().unwrap()], &dir);
    assert!(err.contains(path.to_str().unwrap()), "{err}");
    assert!(err.contains("unknown field"), "{err}");
    assert!(err.contains("k_do"), "{err}");
}

#[test]
fn vehicle_with_water_density_out_of_range_is_refused() {
    let dir = Scratch::new("density");
    let text = edit_once(
        &paper_vehicle_text(),
        "water_density_kg_m3 = 1000.0",
        "water_density_kg_m3 = 1200",
    );
    let path = dir.write("dense.toml", &text);
    let err = simulate_fails(&["--vehicle", path.to_str().unwrap()], &dir);
    assert!(
        err.starts_with(&format!("error: vehicle file {}: ", path.display())),
        "{err}"
    );
    assert!(
        err.contains("`environment.water_density_kg_m3` = 1200"),
        "{err}"
    );
    assert!(err.contains("[990, 1050]"), "{err}");
}

#[test]
fn missing_vehicle_file_is_refused() {
    let dir = Scratch::new("missing");
    let path = dir.path().join("no-such-vehicle.toml");
    let err = simulate_fails(&["--vehicle", path.to_str().unwrap()], &dir);
    assert!(err.contains(path.to_str().unwrap()), "{err}");
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn missing_scenario_file_is_refused() {
    let dir = Scratch::new("missing-scenario");
    let err = simulate_fails(&["no-such-scenario.toml"], &dir);
    assert!(
        err.contains("scenario file no-such-scenario.toml: cannot read"),
        "{err}"
    );
}

const PWM_STEPS_SCENARIO: &str = r#"
[scenario]
name = "pwm-out-of-range"
title = "a PWM the actuator does not have"
duration_s = 100.0
sample_interval_s = 0.1

[integrator]
method = "rk4"
step_s = 0.01

[initial]
depth_m = 3.0
pitch = "rest"

[movable_mass]
program = "steps"
dwell_s = 20.0
pwm = [5.0, 30.0]

[ballast]
program = "hold"
volume_cm3 = 500.0
"#;

#[test]
fn scenario_with_a_pwm_out_of_range_is_refused() {
    let dir = Scratch::new("pwm");
    let path = dir.write("pwm.toml", PWM_STEPS_SCENARIO);
    let err = simulate_fails(&[path.to_str().unwrap()], &dir);
    assert!(
        err.starts_with(&format!("error: scenario file {}: ", path.display())),
        "{err}"
    );
    assert!(err.contains("movable_mass.pwm[1]"), "{err}");
    assert!(err.contains("30"), "{err}");
    assert!(err.contains("[0, 22]"), "{err}");
}

#[test]
fn scenario_without_duration_is_refused() {
    let dir = Scratch::new("duration");
    let text = edit_once(PWM_STEPS_SCENARIO, "duration_s = 100.0\n", "");
    let path = dir.write("no-duration.toml", &text);
    let err = simulate_fails(&[path.to_str().unwrap()], &dir);
    assert!(err.contains(path.to_str().unwrap()), "{err}");
    assert!(err.contains("missing field `duration_s`"), "{err}");
}

#[test]
fn unknown_option_is_a_usage_error() {
    let dir = Scratch::new("usage");
    let o = sepiida(&["simulate", "--no-such-option"], dir.path());
    assert_status(&o, 2);
}

// ---------------------------------------------------------------------------------------
// trim

#[test]
fn trim_of_the_paper_vehicle() {
    let dir = Scratch::new("trim");
    let o = sepiida(
        &["trim", "--glide-angle", "-30", "--speed", "0.3"],
        dir.path(),
    );
    assert_status(&o, 0);
    let text = stdout(&o);
    let alpha = number_after(&text, "angle of attack α");
    let theta = number_after(&text, "pitch θ");
    assert!((alpha - 4.2).abs() < 0.051, "α = {alpha} in\n{text}");
    assert!((theta + 25.8).abs() < 0.051, "θ = {theta} in\n{text}");
    assert!(text.contains("heavy: sinks"), "{text}");
    assert!(!text.contains("NOT FLYABLE"), "{text}");
    // θ = ξ + α, as printed.
    assert!((theta - (-30.0 + alpha)).abs() < 0.11, "{text}");
}

#[test]
fn trim_of_rogue_matches_leonard_and_graver() {
    let dir = Scratch::new("trim-rogue");
    let o = sepiida(
        &[
            "trim",
            "--glide-angle",
            "-30",
            "--speed",
            "0.3",
            "--vehicle",
            ROGUE_VEHICLE,
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let text = stdout(&o);
    // Published to 0.1° (Leonard & Graver: α 6.3°, θ −23.7°); we print 0.01°.
    let alpha = number_after(&text, "angle of attack α");
    let theta = number_after(&text, "pitch θ");
    assert!((alpha - 6.3).abs() <= 0.05, "{text}");
    assert!((theta - -23.7).abs() <= 0.05, "{text}");
}

#[test]
fn trim_of_a_level_glide_has_no_solution() {
    let dir = Scratch::new("trim-level");
    let o = sepiida(
        &["trim", "--glide-angle", "0", "--speed", "0.3"],
        dir.path(),
    );
    assert_status(&o, 2);
    assert!(stderr(&o).contains("no steady glide"), "{}", stderr(&o));
}

#[test]
fn trim_too_fast_for_the_bladder_is_not_flyable() {
    let dir = Scratch::new("trim-fast");
    let o = sepiida(
        &["trim", "--glide-angle", "-30", "--speed", "1.5"],
        dir.path(),
    );
    assert_status(&o, 3);
    let text = stdout(&o);
    let shortfalls: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("NOT FLYABLE: "))
        .collect();
    assert!(shortfalls.iter().any(|l| l.contains("bladder")), "{text}");
    // The verdict comes first: the numbers of an unflyable glide read as its shortfall.
    assert!(
        text.find("NOT FLYABLE") < text.find("angle of attack"),
        "{text}"
    );
    // And the exit status says why on the last line.
    let err = stderr(&o);
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("exit status 3: the vehicle cannot fly this glide: ")
            && last.contains("bladder"),
        "{err}"
    );
}

#[test]
fn trim_with_a_negative_speed_reaches_the_solver() {
    let dir = Scratch::new("trim-negative");
    let o = sepiida(
        &["trim", "--glide-angle", "-30", "--speed", "-0.3"],
        dir.path(),
    );
    assert_status(&o, 2);
    assert!(
        stderr(&o).starts_with("error: `--speed` = -0.3 is not allowed: (0, 10] m/s\n"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------
// scenarios

#[test]
fn scenarios_lists_the_paper_files() {
    let dir = Scratch::new("list");
    let o = sepiida(&["scenarios"], dir.path());
    assert_status(&o, 0);
    let text = stdout(&o);
    for f in [
        "fig15-pwm-staircase.toml",
        "fig18-mass-steps.toml",
        "fig21-pwm-cycle.toml",
        "glide-30deg.toml",
    ] {
        assert!(text.contains(f), "{f} not listed in\n{text}");
    }
    assert!(text.contains("Fig. 18 — mass steps"), "{text}");
    // How to run one, by a name that `simulate` accepts.
    assert!(
        text.contains("`sepiida simulate fig18-mass-steps`"),
        "{text}"
    );
}

// ---------------------------------------------------------------------------------------
// clap's usage errors end as every other failure does

const STATUS_2: &str = "exit status 2: an input file or argument is invalid (the error above)\n";

#[test]
fn usage_errors_end_with_the_exit_status_line() {
    let dir = Scratch::new("usage");
    for args in [
        &["trim", "--glide-angle", "-30", "--speed", "0.3", "--nope"][..],
        &["trim", "--glide-angle", "-30"][..],
        &["trim", "--glide-angle", "-30", "--speed", "fast"][..],
        &["sitl", "x.toml", "--param", "PIT_KP"][..],
        &["no-such-command"][..],
    ] {
        let o = sepiida(args, dir.path());
        assert_status(&o, 2);
        let e = stderr(&o);
        // Clap's own message first, then the one last line.
        assert!(e.starts_with("error: "), "{args:?}: {e}");
        assert!(
            e.contains("For more information, try '--help'."),
            "{args:?}: {e}"
        );
        assert!(e.ends_with(&format!("\n{STATUS_2}")), "{args:?}: {e}");
        assert_eq!(e.matches("exit status").count(), 1, "{args:?}: {e}");
    }
    for args in [&["--help"][..], &["trim", "--help"][..], &["--version"][..]] {
        let o = sepiida(args, dir.path());
        assert_status(&o, 0);
        assert!(!stderr(&o).contains("exit status"), "{args:?}");
        assert!(!stdout(&o).is_empty(), "{args:?}");
    }
}

#[test]
fn command_line_values_are_refused_in_the_one_form() {
    let dir = Scratch::new("values");
    for (args, message) in [
        (
            &["gcs", "--timeout", "0", "status"][..],
            "error: `--timeout` = 0 is not allowed: (0, ∞) s\n",
        ),
        (
            &["gcs", "--retries", "0", "status"][..],
            "error: `--retries` = 0 is not allowed: at least 1 (at least one try)\n",
        ),
        (
            &["trim", "--glide-angle", "-30", "--speed", "20"][..],
            "error: `--speed` = 20 is not allowed: (0, 10] m/s\n",
        ),
        (
            &["hull", "--depth", "-5", "--no-plots"][..],
            "error: `--depth` = -5 is not allowed: (0, ∞) m\n",
        ),
    ] {
        let o = sepiida(args, dir.path());
        assert_status(&o, 2);
        let e = stderr(&o);
        assert!(
            e.starts_with(message) && e.ends_with(STATUS_2),
            "{args:?}: {e}"
        );
    }
}
