//! `sepiida hull` and `sepiida hull fit` as a user runs them: the report beside the paper,
//! the files written, a vehicle file written by `--write` that the simulator runs unchanged,
//! and clear errors for bad input.

use std::fs;

use crate::common::*;
const PAPER_VEHICLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/sepiida.toml");
const FIG15: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/paper/fig15-pwm-staircase.toml"
);
const SWEEP: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sepiida-hull/tests/data/synthetic_sweep.csv"
);

/// The first two numbers on the line that starts with `symbol` in a comparison table.
fn ours_and_paper(text: &str, symbol: &str) -> (f64, f64) {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(symbol))
        .unwrap_or_else(|| panic!("no {symbol} row in\n{text}"));
    let nums: Vec<f64> = line
        .trim_start()
        .trim_start_matches(symbol)
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    (nums[0], nums[1])
}

/// The value of `key = …` in a TOML text.
fn toml_value(text: &str, key: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key} =")))
        .unwrap_or_else(|| panic!("no {key} in the file"));
    line.split('=')
        .nth(1)
        .unwrap()
        .split('#')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn report_puts_ours_beside_tables_ii_and_iii_and_writes_the_profile() {
    let dir = Scratch::new("report");
    let o = sepiida(&["hull", PAPER_VEHICLE, "--out", "hull"], dir.path());
    assert_status(&o, 0);
    let text = stdout(&o);
    let (ours, paper) = ours_and_paper(&text, "Z_ẇ");
    assert_eq!(paper, -20.3778);
    assert!((ours / paper - 1.0).abs() < 0.05, "Z_ẇ {ours}");
    for symbol in [
        "X_u̇", "Y_v̇", "K_ṗ", "M_q̇", "N_ṙ", "K_D0", "K_D ", "K_α", "K_M ", "K_q",
    ] {
        ours_and_paper(&text, symbol);
    }
    // The large differences are explained, not hidden.
    assert!(text.contains("Why M_q̇ and N_ṙ differ"), "{text}");
    assert!(
        text.contains("NOT covered"),
        "the hydrostatics verdict: {text}"
    );
    assert!(text.contains("buckles at"), "{text}");
    for f in ["profile.png", "profile.svg", "profile.csv", "report.txt"] {
        assert!(dir.path().join("hull").join(f).is_file(), "{f} not written");
    }
    let csv = fs::read_to_string(dir.path().join("hull/profile.csv")).unwrap();
    assert!(csv.starts_with("x_m,r_mm,r_lower_mm\n"), "{}", &csv[..40]);
}

#[test]
fn written_vehicle_runs_in_the_simulator_unchanged() {
    let dir = Scratch::new("write-to");
    let written = dir.file("written.toml");
    let o = sepiida(
        &[
            "hull",
            "--write-to",
            &written,
            "--out",
            "hull",
            "--no-plots",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let text = fs::read_to_string(&written).unwrap();
    // Comments and untouched values stay; changed values say where they came from.
    assert!(text.contains("total_kg = 10.85                  # paper §4: total weight 10.85 kg"));
    assert!(text.contains("z_offset_cm = 2.32\n"));
    assert!(
        text.contains("# sepiida hull: −Z_ẇ, strip theory"),
        "{text}"
    );
    assert!(
        text.contains("(was 20.3778: paper Table III: −Z_ẇ, Myring)"),
        "{text}"
    );
    let (z_wdot, _) = ours_and_paper(&stdout(&o), "Z_ẇ");
    assert!((toml_value(&text, "m_f3_kg") + z_wdot).abs() < 1e-3);
    assert_eq!(
        toml_value(&text, "k_l0"),
        0.0,
        "symmetric zero written as 0"
    );

    let o = sepiida(
        &[
            "simulate",
            FIG15,
            "--vehicle",
            &written,
            "--no-plots",
            "--out",
            "sim",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    assert!(dir.path().join("sim/timeseries.csv").is_file());
}

#[test]
fn write_in_place_keeps_every_other_line() {
    let dir = Scratch::new("write");
    let copy = dir.file("vehicle.toml");
    fs::copy(PAPER_VEHICLE, &copy).unwrap();
    let o = sepiida(
        &[
            "hull",
            &copy,
            "--write",
            "--keep-hydrodynamics",
            "--no-plots",
            "--out",
            "h",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let before = fs::read_to_string(PAPER_VEHICLE).unwrap();
    let after = fs::read_to_string(&copy).unwrap();
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(before.lines().count(), after.lines().count());
    let keys: Vec<&str> = changed
        .iter()
        .map(|(_, b)| b.split(' ').next().unwrap())
        .collect();
    assert_eq!(keys, ["m_f1_kg", "m_f3_kg", "j_f2_kg_m2"], "{changed:?}");
}

#[test]
fn write_without_a_vehicle_file_says_what_to_do() {
    let dir = Scratch::new("write-builtin");
    let o = sepiida(&["hull", "--write", "--no-plots", "--out", "h"], dir.path());
    assert_status(&o, 2);
    assert!(stderr(&o).contains("use --write-to FILE"), "{}", stderr(&o));
}

#[test]
fn bad_arguments_are_named() {
    let dir = Scratch::new("bad-args");
    let o = sepiida(
        &["hull", "--material", "titanium", "--no-plots"],
        dir.path(),
    );
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains("--material `titanium` is not built in"),
        "{}",
        stderr(&o)
    );
    let o = sepiida(&["hull", "--wall-mm", "100", "--no-plots"], dir.path());
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains("`wall_m` = 0.1 is out of range"),
        "{}",
        stderr(&o)
    );
    let o = sepiida(&["hull", "--yield-mpa", "300", "--no-plots"], dir.path());
    assert_status(&o, 2);
}

#[test]
fn custom_material_changes_the_safety_factor() {
    let dir = Scratch::new("material");
    let al = stdout(&sepiida(&["hull", "--no-plots", "--out", "a"], dir.path()));
    let o = sepiida(
        &[
            "hull",
            "--no-plots",
            "--out",
            "b",
            "--yield-mpa",
            "552",
            "--youngs-gpa",
            "68.9",
            "--poisson",
            "0.33",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let sf = |t: &str| -> f64 {
        let l = t.lines().find(|l| l.contains("thin wall: hoop")).unwrap();
        let i = l.find("safety factor ").unwrap() + "safety factor ".len();
        l[i..].split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!((sf(&stdout(&o)) / sf(&al) - 2.0).abs() < 0.01);
}

#[test]
fn fit_recovers_the_sweep_and_writes_hydrodynamics_the_simulator_runs() {
    let dir = Scratch::new("fit");
    let copy = dir.file("vehicle.toml");
    fs::copy(PAPER_VEHICLE, &copy).unwrap();
    let o = sepiida(&["hull", "fit", SWEEP, "--write", &copy], dir.path());
    assert_status(&o, 0);
    let text = stdout(&o);
    // Row: symbol, fit, SE, Table II (the sweep was generated from Table II).
    for symbol in ["K_D0", "K_α", "K_M "] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(symbol))
            .unwrap();
        let n: Vec<f64> = line
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        assert!(((n[0] - n[2]) / n[1]).abs() < 3.0, "{line}");
    }
    let written = fs::read_to_string(&copy).unwrap();
    assert!(written.contains("# sepiida hull: least squares on synthetic_sweep.csv, 33 points"));
    let o = sepiida(
        &[
            "simulate",
            FIG15,
            "--vehicle",
            &copy,
            "--no-plots",
            "--out",
            "sim",
        ],
        dir.path(),
    );
    assert_status(&o, 0);
}

#[test]
fn bad_sweep_names_the_file_and_line() {
    let dir = Scratch::new("fit-bad");
    let csv = dir.file("bad.csv");
    fs::write(
        &csv,
        "alpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n0,0.3,1,2,3\n2,0.3,oops,2,3\n",
    )
    .unwrap();
    let o = sepiida(&["hull", "fit", &csv], dir.path());
    assert_status(&o, 2);
    let e = stderr(&o);
    assert!(e.starts_with("error: sweep file "), "{e}");
    assert!(
        e.contains("bad.csv: line 3, column `drag_n`: `oops` is not a finite number"),
        "{e}"
    );
}
