//! `sepiida ident glider` as a user runs it: clear errors for bad files and options (tier 1),
//! and on the real Slocum and Seaglider files (tier 2): the gliderflight-equivalent optimum,
//! a better held-out fit, and the Seaglider dives beside the basestation's own values.

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use crate::common::{BIN, Scratch};

fn run(args: &[&str]) -> std::process::Output {
    std::process::Command::new(BIN)
        .args(args)
        .output()
        .expect("run the sepiida binary")
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_file_that_is_not_a_glider_file_is_refused_by_name() {
    let dir = Scratch::new("ident-bad-ext");
    let f = dir.write("notes.txt", "hello");
    let o = run(&[
        "ident",
        "glider",
        f.to_str().unwrap(),
        "--out",
        &dir.file("out"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("notes.txt") && e.contains(".dbd"), "{e}");
}

#[test]
fn a_missing_partner_file_is_named() {
    let dir = Scratch::new("ident-partner");
    let f = dir.write("unit-2020-001-0-0.dbd", "not really");
    let o = run(&[
        "ident",
        "glider",
        f.to_str().unwrap(),
        "--out",
        &dir.file("out"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("unit-2020-001-0-0.ebd") && e.contains("science-computer"),
        "{e}"
    );
}

#[test]
fn a_corrupt_file_is_an_error_naming_it() {
    let dir = Scratch::new("ident-corrupt");
    let f = dir.write("unit-2020-001-0-0.dbd", "dbd_label: nonsense\n");
    dir.write("unit-2020-001-0-0.ebd", "dbd_label: nonsense\n");
    let o = run(&[
        "ident",
        "glider",
        f.to_str().unwrap(),
        "--out",
        &dir.file("out"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unit-2020-001-0-0"), "{}", stderr(&o));
    let g = dir.write("p0000001.nc", "not netcdf");
    let o = run(&[
        "ident",
        "glider",
        g.to_str().unwrap(),
        "--out",
        &dir.file("out"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("p0000001.nc"), "{}", stderr(&o));
}

#[test]
fn slocum_and_seaglider_files_together_are_refused() {
    let dir = Scratch::new("ident-mixed");
    let a = dir.write("x.dbd", "");
    dir.write("x.ebd", "");
    let b = dir.write("p1.nc", "");
    let o = run(&["ident", "glider", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("one glider at a time"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_options_name_the_option_and_the_allowed_values() {
    let dir = Scratch::new("ident-options");
    let a = dir.write("x.dbd", "");
    dir.write("x.ebd", "");
    let f = a.to_str().unwrap();
    for (extra, needles) in [
        (
            vec!["--model", "wiggly"],
            vec!["wiggly", "steady", "dynamic"],
        ),
        (
            vec!["--fit-half", "middle"],
            vec!["middle", "first", "second"],
        ),
    ] {
        let mut args = vec!["ident", "glider", f];
        args.extend(&extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let e = stderr(&o);
        for n in needles {
            assert!(e.contains(n), "{extra:?}: {e}");
        }
    }
}

// ---- tier 2: the real files -------------------------------------------------------------

/// The folder `.ci/fetch-glider-data` filled; panics (never skips) if it is not there.
fn glider_data() -> PathBuf {
    let dir = std::env::var_os("SEPIIDA_GLIDER_DATA").unwrap_or_else(|| {
        panic!(
            "SEPIIDA_GLIDER_DATA is not set: run `export SEPIIDA_GLIDER_DATA=$(.ci/fetch-glider-data)` first"
        )
    });
    let dir = PathBuf::from(dir);
    for sub in [
        "slocum/sebastian-2014-204-05-000.dbd",
        "slocum/amadeus-2014-204-05-000.dbd",
        "seaglider/sg271/p2710003.nc",
    ] {
        assert!(
            dir.join(sub).exists(),
            "SEPIIDA_GLIDER_DATA={} lacks {sub}: rerun .ci/fetch-glider-data",
            dir.display()
        );
    }
    dir
}

/// A finished fit's numbers: fit.csv's keys and parameters.csv's rows.
struct Fit {
    keys: HashMap<String, String>,
    params: HashMap<String, HashMap<String, String>>,
    summary: String,
}

impl Fit {
    fn num(&self, key: &str) -> f64 {
        self.keys[key]
            .parse()
            .unwrap_or_else(|_| panic!("{key} = {}", self.keys[key]))
    }
    fn param(&self, name: &str, column: &str) -> f64 {
        self.params[name][column].parse().unwrap()
    }
}

fn read_csv(path: &Path) -> Vec<Vec<String>> {
    fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn ident(files: &[PathBuf], extra: &[&str]) -> Fit {
    let dir = Scratch::new("ident-real");
    let mut args: Vec<String> = vec!["ident".into(), "glider".into()];
    args.extend(files.iter().map(|f| f.to_string_lossy().into_owned()));
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(["--out".into(), dir.file("out")]);
    let o = std::process::Command::new(BIN)
        .args(&args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let out = dir.path().join("out");
    for f in [
        "summary.txt",
        "series.csv",
        "w.png",
        "w.svg",
        "residual_depth.png",
    ] {
        assert!(out.join(f).exists(), "{f} written");
    }
    let keys = read_csv(&out.join("fit.csv"))
        .into_iter()
        .skip(1)
        .map(|r| (r[0].clone(), r[1].clone()))
        .collect();
    let rows = read_csv(&out.join("parameters.csv"));
    let header = rows[0].clone();
    let params = rows[1..]
        .iter()
        .map(|r| {
            (
                r[0].clone(),
                header.iter().cloned().zip(r.iter().cloned()).collect(),
            )
        })
        .collect();
    let summary = fs::read_to_string(out.join("summary.txt")).unwrap();
    Fit {
        keys,
        params,
        summary,
    }
}

fn slocum(stem: &str) -> PathBuf {
    glider_data().join("slocum").join(format!("{stem}.dbd"))
}

/// gliderflight's reference workflow (SteadyStateCalibrate, Cd0 and mg free at Vg 60/1024 m³,
/// ah 3.8, Cd1 10.5, TEOS-10 density, 10–30 m) measured with gliderflight 1.2.1 on
/// sebastian-2014-204-05-000: Cd0 0.1370, mg 59.913 kg, RMS 0.945 cm/s; fitted on the first
/// half, RMS 1.001 cm/s on the second.
const SAME_AS_GLIDERFLIGHT: [&str; 8] = [
    "--depth",
    "10..30",
    "--free",
    "cd0,mass",
    "--fix",
    "ah=3.8,cd1=10.5,volume=0.05859375",
    "--model",
    "steady",
];

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn sebastian_steady_lands_on_gliderflights_optimum() {
    let f = ident(
        &[slocum("sebastian-2014-204-05-000")],
        &SAME_AS_GLIDERFLIGHT,
    );
    let cd0 = f.param("cd0", "value");
    let rms = f.num("rms_fitted_cm_s");
    assert!((cd0 - 0.137).abs() < 0.002, "Cd0 {cd0}");
    assert!((rms - 0.945).abs() < 0.02, "RMS {rms} cm/s");
    assert_eq!(f.num("n_fitted"), 1009.0);
    assert!((f.param("mass_kg", "value") - 59.913).abs() < 0.005);
    let mut half = SAME_AS_GLIDERFLIGHT.to_vec();
    half.extend(["--split", "0.5"]);
    let f = ident(&[slocum("sebastian-2014-204-05-000")], &half);
    let held = f.num("rms_held_out_cm_s");
    assert!((held - 1.001).abs() < 0.02, "held-out RMS {held} cm/s");
    assert_eq!(f.num("n_held_out"), 504.0);
}

/// Our best model, physically: dynamic flight with added mass (gliderflight's k1 0.2,
/// k2 0.98) and the hull compressibility free; fitted on the first half, scored on the same
/// held-out samples as the reference.
fn best(stem: &str) -> Fit {
    ident(
        &[slocum(stem)],
        &[
            "--depth",
            "10..30",
            "--model",
            "dynamic",
            "--added-mass",
            "0.2,0.98",
            "--free",
            "cd0,mass,compress",
            "--fix",
            "ah=3.8,cd1=10.5,volume=0.05859375",
            "--split",
            "0.5",
        ],
    )
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn sebastian_best_model_beats_the_reference_on_held_out_data() {
    let f = best("sebastian-2014-204-05-000");
    let held = f.num("rms_held_out_cm_s");
    // gliderflight 1.2.1 fitted on the first half, scored on the second (measured by
    // scripts/compare-gliderflight.py): steady 1.001 cm/s, dynamic (k1 0.2, k2 0.98) 0.9715.
    assert!(
        held < 0.9715,
        "held-out RMS {held} cm/s, gliderflight's best 0.9715"
    );
    assert_eq!(f.num("n_held_out"), 504.0);
    // The fitted compressibility is a number with an uncertainty, not a bound.
    assert!(f.params["compress_per_pa"]["status"] == "free");
}

/// The same comparison on another glider of the same deployment, with the reference
/// measured here by our steady model (which reproduces gliderflight's, test above).
#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn amadeus_best_model_beats_the_steady_reference_on_held_out_data() {
    let mut half = SAME_AS_GLIDERFLIGHT.to_vec();
    half.extend(["--split", "0.5"]);
    let steady = ident(&[slocum("amadeus-2014-204-05-000")], &half);
    let best = best("amadeus-2014-204-05-000");
    let (s, b) = (
        steady.num("rms_held_out_cm_s"),
        best.num("rms_held_out_cm_s"),
    );
    assert!(b < s, "best {b} vs steady {s} cm/s");
    assert_eq!(steady.num("n_held_out"), best.num("n_held_out"));
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn sebastian_dynamic_matches_gliderflights_dynamic_model() {
    // gliderflight's DynamicCalibrate (k1 0.2, k2 0.98): Cd0 0.1412, mg 59.911, RMS 0.916.
    let mut args = SAME_AS_GLIDERFLIGHT[..6].to_vec();
    args.extend(["--model", "dynamic", "--added-mass", "0.2,0.98"]);
    let f = ident(&[slocum("sebastian-2014-204-05-000")], &args);
    let cd0 = f.param("cd0", "value");
    let rms = f.num("rms_fitted_cm_s");
    assert!((cd0 - 0.1412).abs() < 0.002, "Cd0 {cd0}");
    assert!((rms - 0.916).abs() < 0.02, "RMS {rms} cm/s");
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn seaglider_dives_fit_beside_the_basestation_values() {
    let sg = glider_data().join("seaglider/sg271");
    let files: Vec<PathBuf> = (1..=3).map(|k| sg.join(format!("p271000{k}.nc"))).collect();
    for model in ["steady", "dynamic"] {
        let f = ident(&files, &["--model", model]);
        assert_ne!(f.keys["verdict"], "PoorlyConstrained", "{}", f.summary);
        // The basestation's own values are in the table beside ours.
        assert!((f.param("hd_a", "basestation") - 0.001584893).abs() < 1e-8);
        assert!((f.param("mass_kg", "basestation") - 72.867).abs() < 1e-9);
        assert!(f.summary.contains("vbdbias basestation"), "{}", f.summary);
        assert!(
            f.summary.contains("basestation's vert_speed"),
            "{}",
            f.summary
        );
        for name in ["hd_a", "hd_b", "volume_m3"] {
            assert_eq!(f.params[name]["status"], "free", "{name}");
            let (v, se) = (f.param(name, "value"), f.param(name, "std_error"));
            assert!(se > 0.0 && se < 0.2 * v.abs(), "{name} = {v} ± {se}");
        }
        let rms = f.num("rms_fitted_cm_s");
        assert!(rms > 0.3 && rms < 3.0, "{model}: RMS {rms} cm/s");
    }
}

/// Options are checked before any file is read, so these need no real data.
#[test]
fn bad_values_name_the_option_and_the_allowed_range() {
    let dir = Scratch::new("ident-values");
    let a = dir.write("x.dbd", "");
    dir.write("x.ebd", "");
    let f = a.to_str().unwrap();
    for (extra, needles) in [
        (
            vec!["--depth", "30..10"],
            vec![
                "error: `--depth` = \"30..10\" is not allowed: MIN..MAX with MIN < MAX, in m (either side may be left open, e.g. 10..30 or 5..)\n",
            ],
        ),
        (
            vec!["--depth", "deep"],
            vec!["error: `--depth` = \"deep\" is not allowed: MIN..MAX with MIN < MAX, in m"],
        ),
        (
            vec!["--split", "1.5"],
            vec![
                "error: `--split` = 1.5 is not allowed: (0, 1) (the fitted share of the samples, e.g. 0.5)\n",
            ],
        ),
        (
            vec!["--free", "wings"],
            vec![
                "error: `--free` = \"wings\" is not allowed: one of \"volume_m3\"",
                "\"cd0\"",
            ],
        ),
        (
            vec!["--free", "hd_a"],
            vec![
                "error: `--free` = \"hd_a\" is not allowed: one of ",
                "(the parameters of the Slocum",
            ],
        ),
        (
            vec!["--fix", "ah"],
            vec![
                "error: `--fix` = \"ah\" is not allowed: NAME=VALUE with VALUE a number (e.g. ah=3.8)\n",
            ],
        ),
        (
            vec!["--fix", "ah=much"],
            vec![
                "error: `--fix` = \"ah=much\" is not allowed: NAME=VALUE with VALUE a number (e.g. ah=3.8)\n",
            ],
        ),
        (
            vec!["--added-mass", "0.2"],
            vec!["error: `--added-mass` = 0.2 is not allowed: two numbers K1,K2 (e.g. 0.2,0.92)\n"],
        ),
        (
            vec!["--min-pitch-deg", "120"],
            vec!["error: `--min-pitch-deg` = 120 is not allowed: [0, 90] deg\n"],
        ),
        (
            vec!["--rho0", "2000"],
            vec!["error: `--rho0` = 2000 is not allowed: [900, 1100] kg/m³\n"],
        ),
        (
            vec!["--free", "cd0", "--fix", "cd0=0.1"],
            vec![
                "error: `--free` = [\"cd0\"] is not allowed: at least one parameter that is not also fixed\n",
            ],
        ),
    ] {
        let mut args = vec!["ident", "glider", f];
        args.extend(&extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        let e = stderr(&o);
        for n in needles {
            assert!(e.contains(n), "{extra:?}: {e}");
        }
    }
}
