//! `sepiida sweep` as a cluster runs it: shards written by separate processes and merged
//! give the bytes of one run, and a bad spec exits 2 naming the file and the field.

use std::fs;

use crate::common::*;

const SPEC: &str = r#"
[sweep]
name = "cli"
method = "latin-hypercube"
members = 9
seed = 3
scenario = "short.toml"

[[parameter]]
key = "vehicle.hydrodynamics.k_d0"
distribution = "normal"
mean = 4.4214
sd = 0.4

[[metric]]
name = "pitch_max"
kind = "max"
column = "pitch_deg"
"#;

fn short_scenario() -> String {
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/fig15-pwm-staircase.toml"
    ))
    .unwrap();
    let short = text
        .replace("duration_s = 500.0", "duration_s = 10.0")
        .replace("dwell_s = 20.0", "dwell_s = 0.4");
    assert_ne!(short, text);
    short
}

#[test]
fn shards_from_separate_processes_merge_into_the_bytes_of_one_run() {
    let dir = Scratch::new("sweep-cli");
    dir.write("short.toml", &short_scenario());
    let spec = dir.write("spec.toml", SPEC);
    let spec = spec.to_str().unwrap();

    let o = sepiida(
        &[
            "sweep",
            spec,
            "--out",
            "whole",
            "--threads",
            "2",
            "--no-plots",
        ],
        &dir,
    );
    assert_status(&o, 0);
    assert!(stdout(&o).contains("9 members"), "{}", stdout(&o));
    let mut shards = Vec::new();
    for i in 0..4 {
        let shard = format!("{i}/4");
        let o = sepiida(
            &[
                "sweep",
                spec,
                "--out",
                "shards",
                "--shard",
                &shard,
                "--threads",
                "1",
            ],
            &dir,
        );
        assert_status(&o, 0);
        shards.push(dir.file(&format!("shards/results-shard-{i}-of-4.parquet")));
    }
    let mut args = vec!["sweep", "merge", spec, "--out", "merged"];
    args.extend(shards.iter().map(String::as_str));
    let o = sepiida(&args, &dir);
    assert_status(&o, 0);
    let whole = fs::read(dir.join("whole/results.parquet")).unwrap();
    assert_eq!(whole, fs::read(dir.join("merged/results.parquet")).unwrap());
    // The summary and the plots come with the merged file.
    let md = fs::read_to_string(dir.join("merged/summary.md")).unwrap();
    assert!(md.contains("9 members, 9 ran, 0 failed"), "{md}");
    assert!(dir.join("merged/plots/hist-pitch_max.svg").is_file());
}

#[test]
fn a_bad_spec_exits_2_naming_file_field_and_range() {
    let dir = Scratch::new("sweep-bad");
    dir.write("short.toml", &short_scenario());
    let spec = dir.write("spec.toml", &SPEC.replace("sd = 0.4", "sd = 0.0"));
    let o = sepiida(&["sweep", spec.to_str().unwrap()], &dir);
    assert_status(&o, 2);
    let e = stderr(&o);
    assert!(
        e.contains("spec.toml: `parameter[0].sd` = 0 is not allowed: (0, ∞)\n"),
        "{e}"
    );
    let o = sepiida(&["sweep", spec.to_str().unwrap(), "--shard", "4/4"], &dir);
    assert_status(&o, 2);
    assert!(stderr(&o).contains("0 ≤ i < N"), "{}", stderr(&o));
}

#[test]
fn the_slurm_job_files_run_a_sweep_as_array_tasks_and_merge_it() {
    let dir = Scratch::new("sweep-slurm");
    dir.write("short.toml", &short_scenario());
    let spec = dir.write("spec.toml", SPEC);
    let spec = spec.to_str().unwrap();
    let deploy = concat!(env!("CARGO_MANIFEST_DIR"), "/../../deploy/slurm");
    // What Slurm sets for each task of `sbatch --array=0-2`.
    for i in 0..3 {
        let o = std::process::Command::new("bash")
            .arg(format!("{deploy}/sweep-array.sh"))
            .args([spec, "cluster"])
            .env("SEPIIDA", BIN)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_CPUS_PER_TASK", "1")
            .current_dir(dir.path())
            .output()
            .expect("bash runs");
        assert_status(&o, 0);
    }
    let o = std::process::Command::new("bash")
        .arg(format!("{deploy}/merge.sh"))
        .args([spec, "cluster"])
        .env("SEPIIDA", BIN)
        .current_dir(dir.path())
        .output()
        .expect("bash runs");
    assert_status(&o, 0);
    let o = sepiida(&["sweep", spec, "--out", "whole", "--no-plots"], &dir);
    assert_status(&o, 0);
    assert_eq!(
        fs::read(dir.join("whole/results.parquet")).unwrap(),
        fs::read(dir.join("cluster/results.parquet")).unwrap()
    );
}

/// A mission sweep over `key` with these grid `values`, capped at `cap_s`, in `dir`.
fn mission_sweep(dir: &Scratch, key: &str, values: &str, cap_s: f64) -> String {
    let yo = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../missions/yo-2-8m.toml"
    ))
    .unwrap();
    dir.write("yo.toml", &yo);
    let spec = format!(
        "[sweep]\nname = \"m\"\nmethod = \"grid\"\nmission = \"yo.toml\"\nmax_duration_s = \
         {cap_s:?}\n\n[[parameter]]\nkey = \"{key}\"\nvalues = {values}\n"
    );
    dir.write("spec.toml", &spec).to_str().unwrap().to_string()
}

#[test]
fn a_sweep_with_an_invalid_member_reports_it_and_exits_2() {
    let dir = Scratch::new("sweep-invalid-member");
    let spec = mission_sweep(&dir, "params.PIT_KP", "[0.3, 9.0]", 20.0);
    let o = sepiida(&["sweep", &spec, "--no-plots", "--out", "s"], &dir);
    assert_status(&o, 2);
    let md = fs::read_to_string(dir.join("s/summary.md")).unwrap();
    assert!(
        md.contains("2 members, 1 ran, 1 failed: 1 with invalid input, 0 whose run failed")
            && md.contains(
                "- member 1, invalid input: `params.PIT_KP` = 9 is not allowed: [0, 2] m/rad\n"
            ),
        "{md}"
    );
    assert!(
        dir.join("s/results.parquet").is_file(),
        "the member that ran is kept"
    );
    let e = stderr(&o);
    assert!(
        e.ends_with(
            "error: 1 of 2 members have invalid input (the summary lists them); the first, \
             member 1: `params.PIT_KP` = 9 is not allowed: [0, 2] m/rad\n\
             exit status 2: an input file or argument is invalid (the error above)\n"
        ),
        "{e}"
    );
    // A shard holding the invalid member exits 2 too; the other shard does not.
    let o = sepiida(&["sweep", &spec, "--shard", "1/2", "--out", "s"], &dir);
    assert_status(&o, 2);
    let o = sepiida(&["sweep", &spec, "--shard", "0/2", "--out", "s"], &dir);
    assert_status(&o, 0);
}

#[test]
fn a_valid_member_whose_mission_aborts_is_a_result_not_an_error() {
    let dir = Scratch::new("sweep-aborting-member");
    // A 20 s time limit on a yo that needs minutes: the flight software aborts it.
    let spec = mission_sweep(&dir, "mission.mission.time_limit_s", "[20]", 120.0);
    let o = sepiida(&["sweep", &spec, "--no-plots", "--out", "s"], &dir);
    assert_status(&o, 0);
    let md = fs::read_to_string(dir.join("s/summary.md")).unwrap();
    assert!(
        md.contains("1 members, 1 ran, 0 failed") && md.contains("(abort: "),
        "{md}"
    );
}
