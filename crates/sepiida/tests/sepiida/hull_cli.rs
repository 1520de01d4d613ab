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

/// The cell of column `column` (a header word: `hull`, a surface's name, `total`, `paper`)
/// on the row that starts with `symbol` in a comparison table.
fn cell(text: &str, symbol: &str, column: &str) -> f64 {
    let lines: Vec<&str> = text.lines().collect();
    let row = lines
        .iter()
        .position(|l| l.trim_start().starts_with(symbol))
        .unwrap_or_else(|| panic!("no {symbol} row in\n{text}"));
    let header = lines[..row]
        .iter()
        .rev()
        .find(|l| l.contains(" total ") && l.contains(" paper "))
        .expect("a table header above the row");
    let i = header
        .split_whitespace()
        .position(|w| w == column)
        .unwrap_or_else(|| panic!("no column {column} in {header}"));
    let cells: Vec<&str> = lines[row]
        .trim_start()
        .trim_start_matches(symbol)
        .split_whitespace()
        .collect();
    cells[i]
        .parse()
        .unwrap_or_else(|_| panic!("{symbol}/{column}: {}", cells[i]))
}

/// Our total and the paper's value on the row of `symbol`.
fn ours_and_paper(text: &str, symbol: &str) -> (f64, f64) {
    (cell(text, symbol, "total"), cell(text, symbol, "paper"))
}

/// A copy of the paper vehicle with `edit` applied to its text, in `dir`.
fn edited_vehicle(dir: &Scratch, name: &str, edit: impl Fn(&str) -> String) -> String {
    let path = dir.file(name);
    fs::write(&path, edit(&fs::read_to_string(PAPER_VEHICLE).unwrap())).unwrap();
    path
}

/// The paper vehicle's text without its [[lifting_surface]] tables.
fn without_wings(text: &str) -> String {
    let start = text
        .find("[[lifting_surface]]")
        .expect("the file has wings");
    let end = start + text[start..].find("\n\n").unwrap();
    format!("{}{}", &text[..start], &text[end..])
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
    // The bare hull's heave added mass is within 5 % of Table III; the wings add theirs.
    let hull = cell(&text, "Z_ẇ", "hull");
    let (total, paper) = ours_and_paper(&text, "Z_ẇ");
    assert_eq!(paper, -20.3778);
    assert!((hull / paper - 1.0).abs() < 0.05, "Z_ẇ {hull}");
    assert!((total - hull - cell(&text, "Z_ẇ", "wings")).abs() < 2e-4);
    assert!(total < hull, "the wings add heave added mass");
    // Wings in the x–y plane add nothing in sway.
    assert_eq!(cell(&text, "Y_v̇", "wings"), 0.0);
    for symbol in [
        "X_u̇", "Y_v̇", "K_ṗ", "M_q̇", "N_ṙ", "K_D0", "K_D ", "K_α", "K_M ", "K_q",
    ] {
        ours_and_paper(&text, symbol);
    }
    // The shipped wings are sized and placed for Table II's K_α and K_M (docs/hull.md §3).
    for symbol in ["K_α", "K_M "] {
        let (ours, paper) = ours_and_paper(&text, symbol);
        assert!(
            (ours / paper - 1.0).abs() < 0.005,
            "{symbol}: {ours} vs {paper}"
        );
    }
    // The large differences are explained, not hidden.
    assert!(text.contains("Why M_q̇ and N_ṙ differ"), "{text}");
    assert!(
        text.contains("NOT covered"),
        "the hydrostatics verdict: {text}"
    );
    // No citation of anything outside the repository.
    assert!(
        !text.contains("model spec") && !text.contains("shared/"),
        "{text}"
    );
    for f in [
        "profile.png",
        "profile.svg",
        "planform.png",
        "planform.svg",
        "profile.csv",
        "report.txt",
    ] {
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
        stderr(&o).contains(
            "error: `--material` = \"titanium\" is not allowed: one of \"al6061-t6\" (or the \
             yield strength, Young's modulus and Poisson's ratio of another)\n"
        ),
        "{}",
        stderr(&o)
    );
    let o = sepiida(&["hull", "--wall-mm", "100", "--no-plots"], dir.path());
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains(
            "error: `--wall-mm` = 100 is not allowed: [0.001, 42] mm (at most half the outer \
             radius)\n"
        ),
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
    // The body's yield row: limit (MPa), safety factor, depth.
    let sf = |t: &str| -> f64 {
        let l = t
            .lines()
            .find(|l| l.trim_start().starts_with("body tube     yield"))
            .unwrap_or_else(|| panic!("no yield row in {t}"));
        l.split_whitespace().nth(4).unwrap().parse().unwrap()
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

/// The numbers of the depth table's row for `part` and `mode`: limit (MPa), SF, depth (m).
fn mode_row(text: &str, part: &str, mode: &str) -> (f64, f64, f64, String) {
    let l = text
        .lines()
        .find(|l| {
            let t = l.trim_start();
            t.starts_with(part) && t[part.len()..].trim_start().starts_with(mode)
        })
        .unwrap_or_else(|| panic!("no {part} / {mode} row in\n{text}"));
    let rest = l.trim_start()[part.len()..].trim_start()[mode.len()..].to_string();
    let n: Vec<f64> = rest
        .split_whitespace()
        .take(3)
        .map(|w| w.parse().unwrap())
        .collect();
    (n[0], n[1], n[2], l.to_string())
}

#[test]
fn depth_answers_can_it_go_there_with_every_mode_side_by_side() {
    let dir = Scratch::new("depth");
    let o = sepiida(
        &["hull", "--depth", "100", "--no-plots", "--out", "h"],
        dir.path(),
    );
    assert_status(&o, 0);
    let text = stdout(&o);
    let modes = [
        ("body tube", "yield"),
        ("body tube", "buckling"),
        ("body tube", "collapse, out-of-round"),
        ("body tube", "collapse, long pipe"),
        ("nose cap", "yield"),
        ("nose cap", "buckling"),
        ("tail shell", "yield"),
        ("tail shell", "buckling"),
    ];
    let mut smallest = f64::INFINITY;
    for (part, mode) in modes {
        let (limit, sf, depth, line) = mode_row(&text, part, mode);
        // SF = limit / ρgh, depth = limit / ρg, at 100 m in fresh water.
        assert!((sf - limit / 0.981).abs() < 0.01, "{line}");
        assert!((depth - limit / 0.00981).abs() < 1.0, "{line}");
        if !line.contains("not rated") {
            smallest = smallest.min(sf);
        }
    }
    // The thin tube collapses first, and the answer names it.
    let (_, sf, depth, line) = mode_row(&text, "body tube", "collapse, out-of-round");
    assert!(line.ends_with("← governs"), "{line}");
    assert_eq!(sf, smallest);
    assert!(
        text.contains(&format!(
            "Depth rating: {depth:.0} m, governed by body tube collapse"
        )),
        "{text}"
    );
    assert!(text.contains("Can it go to 100 m? yes"), "{text}");
    // Deeper than the rating: no.
    let o = sepiida(
        &["hull", "--depth", "200", "--no-plots", "--out", "h"],
        dir.path(),
    );
    assert!(
        stdout(&o).contains("Can it go to 200 m? NO"),
        "{}",
        stdout(&o)
    );
    // More ovality lowers the collapse pressure.
    let o = sepiida(
        &["hull", "--ovality", "0.02", "--no-plots", "--out", "h"],
        dir.path(),
    );
    let (limit_oval, ..) = mode_row(&stdout(&o), "body tube", "collapse, out-of-round");
    let (limit, ..) = mode_row(&text, "body tube", "collapse, out-of-round");
    assert!(limit_oval < limit, "{limit_oval} vs {limit}");
    let o = sepiida(
        &["hull", "--ovality", "0.5", "--no-plots", "--out", "h"],
        dir.path(),
    );
    assert_status(&o, 2);
    assert!(
        stderr(&o).contains(
            "error: `--ovality` = 0.5 is not allowed: [0, 0.05] ((D_max − D_min)/D, DNV-ST-F101)\n"
        ),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_bare_hull_file_and_a_flat_bulkhead() {
    let dir = Scratch::new("bare");
    let bare = edited_vehicle(&dir, "bare.toml", |t| {
        without_wings(t).replace("aft_closure = \"tail\"", "aft_closure = \"flat-clamped\"")
    });
    let o = sepiida(&["hull", &bare, "--no-plots", "--out", "h"], dir.path());
    assert_status(&o, 0);
    let text = stdout(&o);
    assert!(
        text.contains("Lifting surfaces: none in the file"),
        "{text}"
    );
    // Without wings, Z_ẇ is the hull's alone and K_q vanishes.
    assert_eq!(cell(&text, "Z_ẇ", "hull"), cell(&text, "Z_ẇ", "total"));
    assert_eq!(cell(&text, "K_q", "total"), 0.0);
    // A 2.77 mm flat bulkhead yields long before the tube collapses.
    let (_, _, _, line) = mode_row(&text, "aft bulkhead", "yield");
    assert!(
        line.contains("clamped edge, Roark Table 11.2 case 10b"),
        "{line}"
    );
    assert!(line.ends_with("← governs"), "{line}");
    assert!(!text.contains("tail shell"), "{text}");
}

/// The commands that read a vehicle file: each must refuse a bad hull-design table with the
/// same message and status 2, because the model checks the tables, not the hull tool.
fn every_vehicle_command(vehicle: &str) -> [Vec<&str>; 3] {
    [
        vec!["hull", vehicle, "--no-plots", "--out", "h"],
        vec![
            "trim",
            "--glide-angle",
            "-30",
            "--speed",
            "0.3",
            "--vehicle",
            vehicle,
        ],
        vec![
            "simulate",
            FIG15,
            "--vehicle",
            vehicle,
            "--no-plots",
            "--out",
            "sim",
        ],
    ]
}

/// Every command refuses `vehicle` with status 2 and `error: vehicle file V: <message>`.
fn refused_alike(dir: &Scratch, vehicle: &str, message: &str) {
    for args in every_vehicle_command(vehicle) {
        let o = sepiida(&args, dir.path());
        assert_status(&o, 2);
        let e = stderr(&o);
        assert!(
            e.starts_with(&format!("error: vehicle file {vehicle}: {message}\n")),
            "{args:?}: {e}"
        );
    }
}

#[test]
fn bad_lifting_surface_and_pressure_hull_values_are_refused_by_every_command() {
    let dir = Scratch::new("bad-wings");
    let bad = edited_vehicle(&dir, "bad.toml", |t| {
        t.replace("span_mm = 163.7", "span_mm = -10.0")
    });
    refused_alike(
        &dir,
        &bad,
        "`lifting_surface[0].span_mm` = -10 is not allowed: (0, 10000] mm",
    );
    let bad = edited_vehicle(&dir, "bad2.toml", |t| {
        t.replace("quarter_chord_mm = 969.0", "quarter_chord_mm = 2000.0")
    });
    let e = stderr(&sepiida(&every_vehicle_command(&bad)[1], dir.path()));
    assert!(
        e.contains("`lifting_surface[0].quarter_chord_mm` = 2000 is not allowed: [")
            && e.contains("(the root chord must lie on the hull, 1067.1 mm long)"),
        "{e}"
    );
    let bad = edited_vehicle(&dir, "bad3.toml", |t| {
        t.replace("nose_cap = \"hemisphere\"", "nose_cap = \"cone\"")
    });
    refused_alike(
        &dir,
        &bad,
        "`pressure_hull.nose_cap` = \"cone\" is not allowed: one of \"hemisphere\", \
         \"flat-clamped\", \"flat-simply-supported\"",
    );
    // The simulator loads a file with good sections (it does not use them).
    let o = sepiida(&every_vehicle_command(PAPER_VEHICLE)[2], dir.path());
    assert_status(&o, 0);
}

#[test]
fn hull_reruns_into_a_fresh_folder_and_titles_each_view_by_what_it_shows() {
    let dir = Scratch::new("hull-rerun");
    for _ in 0..2 {
        let o = sepiida(&["hull", PAPER_VEHICLE], dir.path());
        assert_status(&o, 0);
    }
    let first = dir.path().join("out/hull");
    let second = dir.path().join("out/hull-2");
    for run in [&first, &second] {
        assert!(run.join("report.txt").is_file(), "{}", run.display());
    }
    // The paper vehicle's wings lie in the x–y plane: the plan view shows them, the side
    // view (edge-on) does not and must not say so; both axes in mm.
    let side = fs::read_to_string(first.join("profile.svg")).unwrap();
    let plan = fs::read_to_string(first.join("planform.svg")).unwrap();
    assert!(
        side.contains("side view") && !side.contains("with wings"),
        "side title"
    );
    assert!(
        plan.contains("with wings") && plan.contains("plan view"),
        "plan title"
    );
    for svg in [&side, &plan] {
        assert!(svg.contains("nose tip (mm)"), "x axis in mm");
    }
}
