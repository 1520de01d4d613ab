//! `sepiida ident vehicle` as a user runs it: fly the identification routine in SITL on a
//! plant that is not what the vehicle file says, then fit the log and get the plant back;
//! the same data as CSV fits the same; bad files and options are refused by name.

use std::fs;
use std::path::Path;

use sepiida_ident::vehicle::VehicleParam;
use sepiida_log::read_log;
use sepiida_model::Vehicle;

use crate::common::*;

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The paper vehicle file with the identifiable values changed by 4–75 % (text edits, so the
/// plant file is an ordinary vehicle file).
fn plant_text(file: &str) -> String {
    let mut t = file.to_string();
    for (from, to) in [
        ("z_offset_cm = 2.32", "z_offset_cm = 2.6"),
        ("j_f2_kg_m2 = 14.2225", "j_f2_kg_m2 = 12.0"),
        ("k_omega1 = -1.6", "k_omega1 = -2.2"),
        ("k_omega2 = 0.0 ", "k_omega2 = -4.0 "),
        ("max_speed_cm_s = 1.0 ", "max_speed_cm_s = 0.8 "),
        ("time_constant_s = 0.2 ", "time_constant_s = 0.35 "),
        ("pwm_max = 22.0", "pwm_max = 21.0"),
        ("end_stop_cm = 10.16", "end_stop_cm = 9.0"),
    ] {
        assert!(
            t.contains(from),
            "vehicles/sepiida.toml no longer has `{from}`"
        );
        t = t.replacen(from, to, 1);
    }
    t
}

/// The MISSION cycles of a flight log as the CSV the command reads.
fn log_as_csv(log: &Path, file: &Vehicle) -> String {
    let contents = read_log(&fs::read(log).unwrap()).unwrap();
    let mut csv = String::from("t_s,pwm,pitch_deg,mass_position_cm,bladder_command_cm3,depth_m\n");
    for m in contents.topic("cycle") {
        let v = &m.value;
        if v["mode"] != "MISSION" {
            continue;
        }
        let f = |p: &str| v.pointer(p).and_then(|x| x.as_f64()).unwrap();
        csv.push_str(&format!(
            "{},{},{},{},{},{}\n",
            f("/t_s"),
            file.movable.pwm_for_position(f("/mass_command_m")),
            f("/pitch/pitch_rad").to_degrees(),
            f("/mass_position_m") * 100.0,
            f("/bladder_command_m3") * 1e6,
            f("/depth/depth_m"),
        ));
    }
    csv
}

#[test]
fn a_sitl_log_of_a_mis_described_vehicle_gives_back_the_flown_parameters() {
    let dir = Scratch::new("ident-vehicle-sitl");
    let file_text = fs::read_to_string(repo("vehicles/sepiida.toml")).unwrap();
    let vehicle = dir.write("sepiida.toml", &file_text);
    let plant = dir.write("plant.toml", &plant_text(&file_text));
    let flown = Vehicle::from_toml_str(&plant_text(&file_text)).unwrap();
    let file = Vehicle::from_toml_str(&file_text).unwrap();
    let o = sepiida(
        &[
            "sitl",
            &repo("missions/ident-vehicle.toml"),
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--plant",
            plant.to_str().unwrap(),
            "--param",
            "PIT_LIMIT=89",
            "--param",
            "STALL_TOL=0.02",
            "--no-plots",
            "--out",
            &dir.file("flight"),
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let log = dir.path().join("flight/flight.mcap");

    let o = sepiida(
        &[
            "ident",
            "vehicle",
            log.to_str().unwrap(),
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--write",
            "--out",
            &dir.file("fit"),
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let out = stdout(&o);
    assert!(out.contains("verdict:"), "{out}");
    assert!(out.contains("correlation matrix"), "{out}");
    let fitted_text = fs::read_to_string(dir.path().join("fit/vehicle.toml")).unwrap();
    let fitted = Vehicle::from_toml_str(&fitted_text).unwrap();
    let mut wrong = Vec::new();
    for p in VehicleParam::ALL {
        let (got, want, was) = (p.value_in(&fitted), p.value_in(&flown), p.value_in(&file));
        assert!(
            (was - want).abs() > 0.04 * want.abs(),
            "{p}: plant too close to the file"
        );
        if ((got - want) / want).abs() > 0.02 {
            wrong.push(format!("{p}: fitted {got}, flown {want}, file {was}"));
        }
    }
    assert!(wrong.is_empty(), "{}\n{out}", wrong.join("\n"));
    // Each written value says what it is and where it came from.
    let line = fitted_text
        .lines()
        .find(|l| l.starts_with("z_offset_cm"))
        .unwrap();
    assert!(
        line.contains("# sepiida ident vehicle:")
            && line.contains(" ± ")
            && line.contains("flight.mcap")
            && line.contains("(was 2.32"),
        "{line}"
    );
    // --write put the same into the --vehicle file.
    assert_eq!(fs::read_to_string(&vehicle).unwrap(), fitted_text);
    for f in [
        "summary.txt",
        "fit-1-flight_mcap.csv",
        "fit-1-flight_mcap.png",
        "fit-1-flight_mcap.svg",
    ] {
        assert!(dir.path().join("fit").join(f).is_file(), "{f} not written");
    }

    // The same samples as CSV give the same fit.
    let csv = dir.write("staircase.csv", &log_as_csv(&log, &file));
    let o = sepiida(
        &[
            "ident",
            "vehicle",
            csv.to_str().unwrap(),
            "--no-plots",
            "--out",
            &dir.file("fit-csv"),
        ],
        dir.path(),
    );
    assert_status(&o, 0);
    let from_csv = Vehicle::from_toml_str(
        &fs::read_to_string(dir.path().join("fit-csv/vehicle.toml")).unwrap(),
    )
    .unwrap();
    for p in VehicleParam::ALL {
        let (a, b) = (p.value_in(&from_csv), p.value_in(&fitted));
        assert!(((a - b) / b).abs() < 1e-4, "{p}: CSV {a}, log {b}");
    }
}

/// A run refused on its input: status 2, the error on stderr.
fn refused(args: &[&str], cwd: &Path) -> String {
    let o = sepiida(args, cwd);
    assert_status(&o, 2);
    stderr(&o)
}

#[test]
fn bad_csv_files_and_logs_are_refused_with_the_file_the_line_and_the_column() {
    let dir = Scratch::new("ident-vehicle-bad");
    let rows: String = (0..20)
        .map(|i| format!("{},11,0.5\n", i as f64 * 0.02))
        .collect();

    let f = dir.write("no-pitch.csv", &format!("t_s,pwm\n{}", "0,11\n".repeat(20)));
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("no-pitch.csv") && e.contains("`pitch_deg`"),
        "{e}"
    );

    let f = dir.write("typo.csv", &format!("t_s,pwm,pitch_dge\n{rows}"));
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("typo.csv") && e.contains("unknown column `pitch_dge`"),
        "{e}"
    );

    let f = dir.write(
        "bad-number.csv",
        &format!("t_s,pwm,pitch_deg\n0,11,0\n0.02,eleven,0\n{rows}"),
    );
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("line 3, column `pwm`") && e.contains("\"eleven\""),
        "{e}"
    );

    let f = dir.write("range.csv", &format!("t_s,pwm,pitch_deg\n0,-3,0\n{rows}"));
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("line 2, column `pwm`") && e.contains("outside 0 ..= 44"),
        "{e}"
    );

    let f = dir.write(
        "backwards.csv",
        &format!("t_s,pwm,pitch_deg\n{rows}0.1,11,0\n"),
    );
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("backwards.csv")
            && e.contains("line 22, column `t_s`")
            && e.contains("increase"),
        "{e}"
    );

    let f = dir.write("short.csv", "t_s,pwm,pitch_deg\n0,11,0\n");
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(e.contains("at least 10"), "{e}");

    let f = dir.write("flight.mcap", "not a log at all");
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("flight.mcap") && e.contains("not a readable flight log"),
        "{e}"
    );

    let f = dir.write("ok.csv", &format!("t_s,pwm,pitch_deg\n{rows}"));
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--free",
            "r_p3,mass",
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(
        e.contains("--free") && e.contains("\"mass\"") && e.contains("end_stop"),
        "{e}"
    );
    let e = refused(
        &[
            "ident",
            "vehicle",
            f.to_str().unwrap(),
            "--step-s",
            "0",
            "--out",
            &dir.file("o"),
        ],
        dir.path(),
    );
    assert!(e.contains("--step-s"), "{e}");
    assert!(
        !dir.path().join("o").exists(),
        "nothing is written for refused input"
    );
}
