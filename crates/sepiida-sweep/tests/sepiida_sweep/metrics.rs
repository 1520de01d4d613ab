//! Metrics against a direct run of the same scenario, and failing members recorded with
//! their error while the rest of the sweep goes on.

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::{Scenario, Simulation};
use sepiida_sweep::{Shard, read_results, run};

use crate::common::{scratch, short_scenario, spec_in, yo_mission};

#[test]
fn metrics_are_those_of_a_direct_run_and_bad_members_are_rows_with_errors() {
    let dir = scratch("metrics");
    short_scenario(&dir, 30.0);
    let spec = spec_in(
        &dir,
        r#"
[sweep]
name = "metrics"
method = "grid"
scenario = "short.toml"
[[parameter]]
key = "scenario.integrator.step_s"
values = [0.01, -1.0, 0.02]
[[metric]]
name = "final_depth"
kind = "final"
column = "depth_m"
[[metric]]
name = "pitch_min"
kind = "min"
column = "pitch_deg"
[[metric]]
name = "pitch_max"
kind = "max"
column = "pitch_deg"
[[metric]]
name = "mass_tracking"
kind = "rms-error"
column = "r_m_cm"
reference = "r_m_command_cm"
[[metric]]
name = "mean_speed"
kind = "mean"
column = "speed_m_s"
"#,
    );
    let out = dir.join("results.parquet");
    assert_eq!(run(&spec, Shard::ALL, Some(2), &out, &|_| {}).unwrap(), 3);
    let rows = read_results(&spec, &out).unwrap().rows;

    // Member 1 has a negative step: it fails, says why, and the others still ran.
    let err = rows[1].outcome.as_ref().unwrap_err();
    assert!(err.message.starts_with("scenario: `"), "{err}");
    assert!(
        err.invalid_input,
        "a refused scenario is the member's input"
    );
    let got = rows[0].outcome.as_ref().unwrap();
    assert!(rows[2].outcome.is_ok());

    // The same scenario run directly.
    let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let text = std::fs::read_to_string(dir.join("short.toml")).unwrap();
    let scenario = Scenario::from_toml_str(&text, &vehicle).unwrap();
    let direct = Simulation::new(vehicle, scenario).run(|_| {}).unwrap();
    let s = &direct.samples;
    let pitch: Vec<f64> = s.iter().map(|s| s.state[idx::THETA].to_degrees()).collect();
    assert_eq!(got.metrics[0], s.last().unwrap().state[idx::Z]);
    assert_eq!(
        got.metrics[1],
        pitch.iter().copied().fold(f64::INFINITY, f64::min)
    );
    assert_eq!(
        got.metrics[2],
        pitch.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    );
    let rms = (s
        .iter()
        .map(|s| ((s.state[idx::R_M] - s.mass_command_m) * 100.0).powi(2))
        .sum::<f64>()
        / s.len() as f64)
        .sqrt();
    assert!(
        (got.metrics[3] - rms).abs() <= 1e-12 * rms.max(1.0),
        "{} vs {rms}",
        got.metrics[3]
    );
    // The staircase moves the mass: it lags its command, so the error is not zero.
    assert!(rms > 0.01, "{rms}");
    let mean_speed = s.iter().map(|s| s.speed_m_s).sum::<f64>() / s.len() as f64;
    assert!((got.metrics[4] - mean_speed).abs() <= 1e-12);
    assert_eq!(got.end_time_s, direct.summary.duration_s);
    assert_eq!(
        got.time_outside_envelope_s,
        Some(direct.summary.time_outside_envelope_s)
    );
    let deepest = s
        .iter()
        .map(|s| s.state[idx::Z])
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(got.max_depth_m, deepest);

    // The summary counts the failure and has a line per metric.
    let md = sepiida_sweep::summary::markdown(&spec, &rows);
    assert!(md.contains("3 members, 2 ran, 1 failed"), "{md}");
    assert!(md.contains("| mass_tracking | 2 |"), "{md}");
    let files = sepiida_sweep::summary::plots(&spec, &rows, &dir).unwrap();
    assert!(files.iter().any(|f| f.ends_with("hist-final_depth.svg")));
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("scatter-final_depth-vs-scenario-integrator-step_s.svg"))
    );
}

#[test]
fn a_sitl_member_flies_the_mission_with_its_own_parameters() {
    let dir = scratch("sitl");
    yo_mission(&dir);
    let spec = spec_in(
        &dir,
        r#"
[sweep]
name = "sitl"
method = "grid"
mission = "yo.toml"
max_duration_s = 60.0
[[parameter]]
key = "params.PIT_KP"
values = [0.3, 9.0]
[[metric]]
name = "deepest_estimate"
kind = "max"
column = "depth_estimate_m"
"#,
    );
    let out = dir.join("results.parquet");
    run(&spec, Shard::ALL, Some(1), &out, &|_| {}).unwrap();
    let rows = read_results(&spec, &out).unwrap().rows;
    let flown = rows[0].outcome.as_ref().unwrap();
    // 60 s of a 2 m ↔ 8 m yo: capped, deeper than the top, and the estimate follows the
    // true depth to within the sensor's noise.
    assert!(flown.end.starts_with("time cap"), "{}", flown.end);
    assert!(flown.max_depth_m > 2.0, "{}", flown.max_depth_m);
    assert!((flown.metrics[0] - flown.max_depth_m).abs() < 0.2);
    // PIT_KP = 9 is out of its bounds: that member is an error naming the key.
    let err = rows[1].outcome.as_ref().unwrap_err();
    assert_eq!(
        err.message,
        "`params.PIT_KP` = 9 is not allowed: [0, 2] m/rad"
    );
    assert!(err.invalid_input, "{err:?}");
    // Read back from the file, the summary counts and names it.
    let md = sepiida_sweep::summary::markdown(&spec, &rows);
    assert!(
        md.contains("2 members, 1 ran, 1 failed: 1 with invalid input, 0 whose run failed")
            && md.contains(
                "- member 1, invalid input: `params.PIT_KP` = 9 is not allowed: [0, 2] m/rad\n"
            ),
        "{md}"
    );
}

#[test]
fn a_sitl_member_counts_its_time_outside_the_envelope() {
    let dir = scratch("sitl-envelope");
    yo_mission(&dir);
    // The same 60 s of the yo with the fit's envelope at 4.5°, 6° and 89°. The planned glide
    // is at α ≈ 4.2° (a tighter envelope fails the mission check); the flown one strays
    // beyond 4.5° most of the time and beyond 6° in the turns. Only while it starts from
    // rest, sinking before it glides, is α near 90°.
    let spec = spec_in(
        &dir,
        r#"
[sweep]
name = "sitl-envelope"
method = "grid"
mission = "yo.toml"
max_duration_s = 60.0
[[parameter]]
key = "vehicle.hydrodynamics.alpha_max_deg"
values = [4.5, 6.0, 89.0]
[[metric]]
name = "deepest"
kind = "max"
column = "depth_m"
"#,
    );
    let out = dir.join("results.parquet");
    run(&spec, Shard::ALL, Some(1), &out, &|_| {}).unwrap();
    let rows = read_results(&spec, &out).unwrap().rows;
    let outside: Vec<f64> = rows
        .iter()
        .map(|r| {
            let o = r.outcome.as_ref().unwrap();
            let t = o.time_outside_envelope_s.expect("a SITL member counts it");
            assert!((0.0..=o.end_time_s).contains(&t), "{t} of {}", o.end_time_s);
            t
        })
        .collect();
    eprintln!("outside the envelope: {outside:?} s");
    assert!(outside[0] > 10.0, "{outside:?}");
    assert!(outside[1] < outside[0], "{outside:?}");
    assert!(outside[2] < outside[1] && outside[2] < 1.0, "{outside:?}");
}
