//! `[series]`: each member's time series, decimated, in series.parquet beside the results.

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::{Scenario, Simulation};
use sepiida_sweep::output::{read_series, series_path};
use sepiida_sweep::{Shard, merge, read_results, run};

use crate::common::{scratch, short_scenario, spec_in};

const SPEC: &str = r#"
[sweep]
name = "series"
method = "grid"
scenario = "short.toml"
[[parameter]]
key = "scenario.integrator.step_s"
values = [0.01, -1.0, 0.02, 0.005]
[[metric]]
name = "final_depth"
kind = "final"
column = "depth_m"
[series]
every_s = 0.5
columns = ["pitch_deg", "depth_m", "pitch_deg"]
"#;

#[test]
fn the_kept_samples_are_the_direct_runs_samples_every_half_second() {
    let dir = scratch("series");
    short_scenario(&dir, 12.0);
    let spec = spec_in(&dir, SPEC);
    let out = dir.join("results.parquet");
    assert_eq!(run(&spec, Shard::ALL, Some(2), &out, &|_| {}).unwrap(), 4);
    assert!(series_path(&out).ends_with("series.parquet"));
    let mut rows = read_results(&spec, &out).unwrap().rows;
    read_series(&spec, &series_path(&out), &mut rows).unwrap();

    // The direct run of member 0 (step 0.01 s; a sample every 0.1 s).
    let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let text = std::fs::read_to_string(dir.join("short.toml")).unwrap();
    let scenario = Scenario::from_toml_str(&text, &vehicle).unwrap();
    let direct = Simulation::new(vehicle, scenario).run(|_| {}).unwrap();
    // Every fifth sample: t = 0, 0.5, …, 12 (25 of them), columns time, pitch, depth (the
    // repeated pitch_deg is kept once).
    let expected: Vec<f64> = direct
        .samples
        .iter()
        .step_by(5)
        .flat_map(|s| [s.t_s, s.state[idx::THETA].to_degrees(), s.state[idx::Z]])
        .collect();
    let got = &rows[0].outcome.as_ref().unwrap().series;
    assert_eq!(got.len(), 25 * 3, "{got:?}");
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert!(
            (g - e).abs() <= 1e-9 * e.abs().max(1.0),
            "sample {} column {}: {g} vs {e}",
            i / 3,
            i % 3
        );
    }
    // The failed member has no samples; the others as many as member 0 (the same sample
    // times, whatever the step).
    assert!(rows[1].outcome.is_err());
    for r in [&rows[2], &rows[3]] {
        let s = &r.outcome.as_ref().unwrap().series;
        let times: Vec<f64> = s.chunks(3).map(|c| c[0]).collect();
        assert_eq!(times.len(), 25, "{times:?}");
        for (k, t) in times.iter().enumerate() {
            assert!((t - 0.5 * k as f64).abs() < 1e-9, "{times:?}");
        }
    }
}

#[test]
fn threads_and_merged_shards_give_the_same_series_bytes() {
    let dir = scratch("series-determinism");
    short_scenario(&dir, 6.0);
    let spec = spec_in(&dir, SPEC);
    let one = dir.join("one.parquet");
    let two = dir.join("two.parquet");
    run(&spec, Shard::ALL, Some(1), &one, &|_| {}).unwrap();
    run(&spec, Shard::ALL, Some(2), &two, &|_| {}).unwrap();
    let one_series = std::fs::read(series_path(&one)).unwrap();
    assert_eq!(one_series, std::fs::read(series_path(&two)).unwrap());

    let mut shards = Vec::new();
    for index in [1, 0, 2] {
        let path = dir.join(format!("results-shard-{index}-of-3.parquet"));
        run(&spec, Shard { index, count: 3 }, Some(2), &path, &|_| {}).unwrap();
        assert!(
            series_path(&path).is_file(),
            "{}",
            series_path(&path).display()
        );
        shards.push(path);
    }
    let merged = dir.join("results.parquet");
    let inputs: Vec<&std::path::Path> = shards.iter().map(|p| p.as_path()).collect();
    merge(&spec, &inputs, &merged).unwrap();
    assert_eq!(
        one_series,
        std::fs::read(dir.join("series.parquet")).unwrap()
    );
}

#[test]
fn a_bad_series_section_names_the_field_and_what_is_allowed() {
    let dir = scratch("series-errors");
    short_scenario(&dir, 6.0);
    let path = dir.join("spec.toml");
    for (edit, field, says) in [
        (
            "every_s = 0.5",
            "series.every_s",
            "`series.every_s` = -1 is not allowed: (0, ∞) s",
        ),
        (
            "columns = [\"pitch_deg\", \"depth_m\", \"pitch_deg\"]",
            "series.columns[1]",
            "`series.columns[1]` = \"depht_m\" is not allowed: one of \"time_s\"",
        ),
        (
            "columns = [\"pitch_deg\", \"depth_m\", \"pitch_deg\"]",
            "series.columns",
            "`series.columns` = [] is not allowed: one or more of \"time_s\"",
        ),
    ] {
        let bad = match field {
            "series.every_s" => SPEC.replace(edit, "every_s = -1.0"),
            "series.columns[1]" => SPEC.replace(edit, "columns = [\"pitch_deg\", \"depht_m\"]"),
            _ => SPEC.replace(edit, "columns = []"),
        };
        std::fs::write(&path, bad).unwrap();
        let e = sepiida_sweep::Spec::from_file(&path)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{e}");
        assert!(e.contains(&format!("spec.toml: {says}")), "{e}");
    }
}
