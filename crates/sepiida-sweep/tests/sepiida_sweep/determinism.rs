//! The same spec gives the same bytes with 1 or 2 threads, and with 1 or 4 shards merged.

use sepiida_sweep::{Shard, merge, read_results, run};

use crate::common::{scratch, short_scenario, spec_in};

const SPEC: &str = r#"
[sweep]
name = "determinism"
method = "monte-carlo"
seed = 7
members = 23
scenario = "short.toml"

[[parameter]]
key = "vehicle.hydrodynamics.k_d0"
distribution = "normal"
mean = 4.4214
sd = 0.44

[[parameter]]
key = "vehicle.movable_mass.mass_kg"
distribution = "uniform"
min = 1.9
max = 2.3

[[parameter]]
key = "scenario.integrator.step_s"
distribution = "log-normal"
median = 0.01
sigma = 0.2

[[metric]]
name = "final_depth"
kind = "final"
column = "depth_m"

[[metric]]
name = "pitch_max"
kind = "max"
column = "pitch_deg"
"#;

#[test]
fn threads_and_merged_shards_give_the_same_bytes() {
    let dir = scratch("determinism");
    short_scenario(&dir, 12.0);
    let spec = spec_in(&dir, SPEC);
    // The mass key must exist for the spec to load; the test also needs several members to
    // differ, so that equal files are not equal by accident.
    let one = dir.join("one-thread.parquet");
    let two = dir.join("two-threads.parquet");
    assert_eq!(run(&spec, Shard::ALL, Some(1), &one, &|_| {}).unwrap(), 23);
    assert_eq!(run(&spec, Shard::ALL, Some(2), &two, &|_| {}).unwrap(), 23);
    let one_bytes = std::fs::read(&one).unwrap();
    assert_eq!(one_bytes, std::fs::read(&two).unwrap(), "1 vs 2 threads");

    let mut shards = Vec::new();
    for index in [2, 0, 3, 1] {
        let path = dir.join(format!("shard-{index}.parquet"));
        run(&spec, Shard { index, count: 4 }, Some(2), &path, &|_| {}).unwrap();
        shards.push(path);
    }
    let merged = dir.join("merged.parquet");
    let inputs: Vec<&std::path::Path> = shards.iter().map(|p| p.as_path()).collect();
    assert_eq!(merge(&spec, &inputs, &merged).unwrap(), 23);
    assert_eq!(
        one_bytes,
        std::fs::read(&merged).unwrap(),
        "1 run vs 4 shards merged"
    );

    // The rows are real runs: every member ran, and they differ.
    let rows = read_results(&spec, &one).unwrap().rows;
    assert_eq!(rows.len(), 23);
    let finals: Vec<f64> = rows
        .iter()
        .map(|r| r.outcome.as_ref().unwrap().metrics[0])
        .collect();
    assert!(finals.iter().all(|d| d.is_finite()));
    assert!(finals.windows(2).any(|w| w[0] != w[1]), "{finals:?}");

    // A missing shard or a shard given twice is refused, naming the member.
    let e = merge(&spec, &inputs[..3], &dir.join("bad.parquet")).unwrap_err();
    assert!(e.to_string().contains("in no input"), "{e}");
    let twice = [inputs[0], inputs[1], inputs[2], inputs[3], inputs[0]];
    let e = merge(&spec, &twice, &dir.join("bad.parquet")).unwrap_err();
    assert!(e.to_string().contains("in two inputs"), "{e}");
}
