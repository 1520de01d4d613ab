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
        e.contains("spec.toml: parameter[0].sd: 0: allowed is a number > 0"),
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
