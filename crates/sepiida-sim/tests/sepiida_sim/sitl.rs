//! The flight software flown against the simulated vehicle: the paper's closed-loop test,
//! a yo, every abort cause, and the missions in `missions/`.

use sepiida_fsw::params::Registry;
use sepiida_fsw::{Event, Mission};
use sepiida_log::{FlightLogWriter, LogMeta, read_log};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::sitl::{FaultAt, Sitl, SitlConfig, SitlEnd, Truth};
use std::io::Cursor;

fn vehicle() -> Vehicle {
    Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
}

fn mission_file(name: &str) -> String {
    let path = format!("{}/../../missions/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

struct Flown {
    end: SitlEnd,
    records: Vec<sepiida_fsw::CycleRecord>,
    truth: Vec<Truth>,
}

fn fly(mission_text: &str, params: Registry, faults: &[&str], seed: u64) -> Flown {
    let v = vehicle();
    let mission = Mission::from_toml_str(mission_text, &v, params.values()).unwrap();
    let mut cfg = SitlConfig::new(v, mission, params);
    cfg.faults = faults
        .iter()
        .map(|f| f.parse::<FaultAt>().unwrap())
        .collect();
    cfg.seed = seed;
    let mut sitl = Sitl::new(cfg);
    let (mut records, mut truth) = (Vec::new(), Vec::new());
    let end = sitl
        .run(|r, t| {
            records.push(r.clone());
            truth.push(*t);
        })
        .unwrap();
    Flown {
        end,
        records,
        truth,
    }
}

/// RMS of (reference − true pitch) over cycles of `step` after `from_s` (deg).
fn rms_pitch_error_deg(f: &Flown, step: usize, from_s: f64) -> f64 {
    let errors: Vec<f64> = f
        .records
        .iter()
        .zip(&f.truth)
        .filter(|(r, _)| r.step == Some(step) && r.t_s >= from_s)
        .map(|(r, t)| (r.reference.unwrap().pitch_rad - t.state[idx::THETA]).to_degrees())
        .collect();
    assert!(errors.len() > 1000, "only {} samples", errors.len());
    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
}

#[test]
fn pid_tracks_the_fig22_sine_within_three_degrees_rms() {
    // Step 1 starts at 20 s; its first 60 s period is the transient the paper also shows.
    for seed in [1, 2, 3] {
        let f = fly(
            &mission_file("pitch-sine-pid.toml"),
            Registry::default(),
            &[],
            seed,
        );
        assert_eq!(f.end, SitlEnd::Complete);
        let rms = rms_pitch_error_deg(&f, 1, 80.0);
        eprintln!("seed {seed}: PID RMS error after the first period {rms:.3}°");
        assert!(rms <= 3.0, "seed {seed}: RMS {rms}°");
    }
}

#[test]
fn model_based_controller_at_least_halves_the_pid_error() {
    let pid = fly(
        &mission_file("pitch-sine-pid.toml"),
        Registry::default(),
        &[],
        1,
    );
    let model = fly(
        &mission_file("pitch-sine-model.toml"),
        Registry::default(),
        &[],
        1,
    );
    let (e_pid, e_model) = (
        rms_pitch_error_deg(&pid, 1, 80.0),
        rms_pitch_error_deg(&model, 1, 80.0),
    );
    eprintln!("RMS pitch error: PID {e_pid:.3}°, model-based {e_model:.3}°");
    assert!(
        e_model <= 0.5 * e_pid,
        "PID {e_pid}°, model-based {e_model}°"
    );
}

#[test]
fn model_based_controller_still_beats_the_pid_when_the_model_is_wrong() {
    // The controller's model is the vehicle file; the plant here has 20 % more pitch inertia
    // and a 20 % lower mass: the feed-forward is wrong, the feedback has to carry it.
    let text = PAPER_VEHICLE_TOML
        .replace("j_f2_kg_m2 = 14.2225", "j_f2_kg_m2 = 17.0")
        .replace("z_offset_cm = 2.32", "z_offset_cm = 1.9");
    let plant_vehicle = Vehicle::from_toml_str(&text).unwrap();
    let run = |file: &str| {
        let params = Registry::default();
        let m = Mission::from_toml_str(&mission_file(file), &vehicle(), params.values()).unwrap();
        let mut cfg = SitlConfig::new(plant_vehicle.clone(), m, params);
        cfg.controller_vehicle = Some(vehicle());
        let mut sitl = Sitl::new(cfg);
        let (mut records, mut truth) = (Vec::new(), Vec::new());
        let end = sitl.run(|r, t| {
            records.push(r.clone());
            truth.push(*t);
        });
        Flown {
            end: end.unwrap(),
            records,
            truth,
        }
    };
    let (pid, model) = (run("pitch-sine-pid.toml"), run("pitch-sine-model.toml"));
    let (e_pid, e_model) = (
        rms_pitch_error_deg(&pid, 1, 80.0),
        rms_pitch_error_deg(&model, 1, 80.0),
    );
    eprintln!("mismatched plant: PID {e_pid:.3}°, model-based {e_model:.3}°");
    assert!(e_model < e_pid, "PID {e_pid}°, model-based {e_model}°");
}

#[test]
fn yo_between_2_and_8_m_turns_within_half_a_metre_of_each_target() {
    let f = fly(&mission_file("yo-2-8m.toml"), Registry::default(), &[], 1);
    assert_eq!(f.end, SitlEnd::Complete);
    // The turns are the extremes of the true depth between the yo's first and last turn.
    let z: Vec<(f64, f64)> = f.truth.iter().map(|t| (t.t_s, t.state[idx::Z])).collect();
    let yo_end = f.records.iter().position(|r| r.step == Some(1)).unwrap();
    let mut bottoms = Vec::new();
    let mut tops = Vec::new();
    for w in z[..yo_end].windows(3) {
        if w[1].1 > w[0].1 && w[1].1 >= w[2].1 && w[1].1 > 5.0 {
            bottoms.push(w[1].1);
        }
        if w[1].1 < w[0].1 && w[1].1 <= w[2].1 && w[1].1 < 5.0 {
            tops.push(w[1].1);
        }
    }
    eprintln!("bottom turns {bottoms:?}, top turns {tops:?}");
    assert_eq!(bottoms.len(), 3, "{bottoms:?}");
    assert!(tops.len() >= 2, "{tops:?}");
    for b in &bottoms {
        assert!((b - 8.0).abs() <= 0.5, "bottom turn at {b} m");
    }
    for t in &tops {
        assert!((t - 2.0).abs() <= 0.5, "top turn at {t} m");
    }
    // And it surfaced at the end.
    assert!(f.truth.last().unwrap().state[idx::Z] <= 0.3);
}

/// Fly with a fault, log every record through the MCAP writer, and check the abort: right
/// reason, vehicle at the surface, every record in the log.
fn abort_case(mission: &str, params: &[(&str, f64)], faults: &[&str], code: &str) {
    let mut reg = Registry::default();
    for (k, v) in params {
        reg.set(k, *v).unwrap();
    }
    let f = fly(mission, reg, faults, 7);
    let reason = match &f.end {
        SitlEnd::AbortedAndSurfaced(r) => r.clone(),
        other => panic!("{faults:?}: ended {other:?}"),
    };
    assert_eq!(reason.code(), code, "{faults:?}: {reason}");
    assert!(
        f.truth.last().unwrap().state[idx::Z] <= 0.0 + 1e-9,
        "{faults:?}: not at the surface"
    );
    // Write the whole run to a flight log and read it back: nothing lost, the abort in it.
    let mut log = FlightLogWriter::create(
        Cursor::new(Vec::new()),
        &LogMeta {
            vehicle: "Sepiida".into(),
            ..LogMeta::default()
        },
    )
    .unwrap();
    let ch = log.channel("cycle").unwrap();
    for r in &f.records {
        log.write(ch, (r.t_s * 1e9).round() as u64, r).unwrap();
    }
    let bytes = log.finish().unwrap().into_inner();
    let back = read_log(&bytes).unwrap();
    assert!(back.is_complete());
    assert_eq!(
        back.messages.len(),
        f.records.len(),
        "{faults:?}: records lost"
    );
    let aborts: Vec<&serde_json::Value> = back
        .messages
        .iter()
        .flat_map(|m| m.value["events"].as_array().unwrap())
        .filter(|e| e.get("Abort").is_some())
        .collect();
    assert_eq!(aborts.len(), 1, "{faults:?}: {aborts:?}");
    let logged = serde_json::to_string(aborts[0]).unwrap();
    let expected_variant = serde_json::to_value(&reason).unwrap();
    assert_eq!(aborts[0]["Abort"], expected_variant, "{logged}");
    // The recovery was commanded from the abort on: bladder full, mass full aft.
    let v = vehicle();
    let i = f
        .records
        .iter()
        .position(|r| r.events.iter().any(|e| matches!(e, Event::Abort(_))))
        .unwrap();
    for r in &f.records[i + 1..] {
        assert_eq!(r.bladder_command_m3, v.bladder.capacity_m3);
        assert_eq!(r.mass_command_m, 0.0);
    }
}

fn yo() -> String {
    mission_file("yo-2-8m.toml")
}

#[test]
fn abort_on_leak() {
    abort_case(&yo(), &[], &["leak@60"], "LEAK");
}

#[test]
fn abort_on_overdepth() {
    // Water floods in (0.4 kg): the vehicle cannot climb out of its yo and sinks past 12 m.
    // The wrong-direction and depth-band checks would catch it first; opened wide here so
    // that the last line of defence is tested on its own.
    abort_case(
        &yo(),
        &[
            ("DEP_WARN", 10.0),
            ("DEP_ABORT", 12.0),
            ("PROG_DEPTH", 10.0),
            ("DEP_MARGIN", 50.0),
            ("PROG_TIME", 3600.0),
        ],
        &["flood@50"],
        "OVERDEPTH",
    );
}

#[test]
fn abort_on_depth_sensor_failure() {
    abort_case(&yo(), &[], &["pressure-fail@60"], "SENSOR_INVALID");
}

#[test]
fn abort_on_frozen_imu() {
    abort_case(&yo(), &[], &["imu-freeze@60"], "SENSOR_INVALID");
}

#[test]
fn abort_on_mass_stall() {
    abort_case(
        &mission_file("pitch-sine-pid.toml"),
        &[],
        &["mass-stall@45"],
        "ACTUATOR_STALL",
    );
}

#[test]
fn abort_on_link_loss() {
    abort_case(
        &yo(),
        &[("LINK_TIMEOUT", 10.0)],
        &["link-loss@40"],
        "LINK_LOSS",
    );
}

#[test]
fn abort_on_mission_overtime() {
    let short =
        mission_file("pitch-sine-pid.toml").replace("time_limit_s = 300", "time_limit_s = 100");
    abort_case(&short, &[], &[], "MISSION_OVERTIME");
}

#[test]
fn abort_on_no_depth_progress() {
    // Ballasted 0.15 kg light: the dive's trim cannot take it down; it floats at the surface.
    // Floating at rest with the dive's trim it pitches nose down past 70° (at rest only the
    // static torques act); PIT_LIMIT at its widest leaves the progress check to act.
    abort_case(
        &mission_file("dive-and-surface.toml"),
        &[("PIT_LIMIT", 89.0)],
        &["light@0"],
        "NO_DEPTH_PROGRESS",
    );
}

#[test]
fn abort_on_low_battery() {
    abort_case(&yo(), &[], &["low-battery@60"], "LOW_BATTERY");
}

#[test]
fn abort_on_pitch_outside_the_envelope() {
    // The actuator runs full forward while its feedback lies: the pitch goes to −65°, past a
    // 45° limit, and only the pitch check can tell.
    abort_case(
        &yo(),
        &[("PIT_LIMIT", 45.0)],
        &["mass-runaway@60"],
        "PITCH_ENVELOPE",
    );
}

#[test]
fn commanded_abort_surfaces_too() {
    let v = vehicle();
    let params = Registry::default();
    let m = Mission::from_toml_str(&yo(), &v, params.values()).unwrap();
    let mut sitl = Sitl::new(SitlConfig::new(v, m, params));
    for _ in 0..3000 {
        sitl.step().unwrap();
    }
    sitl.flight_software().abort();
    let end = sitl.run(|_, _| {}).unwrap();
    match end {
        SitlEnd::AbortedAndSurfaced(r) => assert_eq!(r.code(), "COMMANDED"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_example_mission_validates_and_flies() {
    let dir = format!("{}/../../missions", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 7, "{names:?}");
    for name in names {
        let f = fly(&mission_file(&name), Registry::default(), &[], 1);
        match (name.as_str(), &f.end) {
            // The paper's abrupt mass steps overshoot past the 70° pitch limit in the model
            // (docs/model.md §8): the supervisor ends the routine, as it should, in its
            // first step, as the mission file's comment says.
            ("mass-steps.toml", SitlEnd::AbortedAndSurfaced(r)) => {
                assert_eq!(r.code(), "PITCH_ENVELOPE");
                let at = f
                    .records
                    .iter()
                    .position(|r| r.events.iter().any(|e| matches!(e, Event::Abort(_))))
                    .expect("the abort is recorded");
                // The abort record itself has left the step; the cycle before was in it.
                assert_eq!(f.records[at - 1].step, Some(0), "aborts in the first step");
                let t_s = f.records[at].t_s;
                assert!((10.0..20.0).contains(&t_s), "{t_s}");
            }
            // The identification routine commands the full stroke, past the default pitch
            // limit: it is flown tethered with PIT_LIMIT raised (the mission file says so).
            ("ident-vehicle.toml", SitlEnd::AbortedAndSurfaced(r)) => {
                assert_eq!(r.code(), "PITCH_ENVELOPE")
            }
            (_, SitlEnd::Complete) => {}
            (n, other) => panic!("{n}: {other:?}"),
        }
        assert!(
            f.records.iter().all(|r| r.missed_deadlines == 0),
            "{name}: lockstep never misses a deadline"
        );
    }
}

#[test]
fn mass_steps_complete_with_the_tank_test_pitch_limits_of_their_comment() {
    let mut params = Registry::default();
    params.set("PIT_LIMIT", 89.0).unwrap();
    params.set("PIT_LIMIT_T", 60.0).unwrap();
    let f = fly(&mission_file("mass-steps.toml"), params, &[], 1);
    assert!(matches!(f.end, SitlEnd::Complete), "{:?}", f.end);
}

#[test]
fn sitl_runs_are_deterministic() {
    let a = fly(&yo(), Registry::default(), &["leak@100"], 5);
    let b = fly(&yo(), Registry::default(), &["leak@100"], 5);
    assert_eq!(a.records, b.records);
}

/// After an abort the simulated vehicle rises, surfaces, and floats: `sepiida fly --sim`
/// keeps stepping the same plant (`Sitl::step`) long after the lockstep runner would have
/// stopped at the surface. Ten minutes later it is still at z = 0, at rest, with a finite
/// pitch. (The surface hold once kept the horizontal velocity and the buoyancy excess, and
/// the state went non-finite about 2 s after surfacing nose-up.)
#[test]
fn after_an_abort_the_vehicle_floats_at_the_surface_for_minutes() {
    let params = Registry::default();
    // An abort deep in a yo, and one near the surface early in the sine, both as `fly
    // --sim` runs them: an idle start, the mission loaded and started as over the link.
    for (mission, depth_m, abort_s) in [
        ("yo-2-8m.toml", 3.0, 60.0),
        ("pitch-sine-pid.toml", 3.0, 0.5),
    ] {
        let v = vehicle();
        let m = Mission::from_toml_str(&mission_file(mission), &v, params.values()).unwrap();
        let mut sitl = Sitl::new(SitlConfig::idle(v, params.clone(), depth_m));
        sitl.flight_software().load_mission(m).unwrap();
        sitl.flight_software().start_mission().unwrap();
        while sitl.time_s() < abort_s {
            sitl.step().unwrap();
        }
        sitl.flight_software().abort();
        let mut surfaced_s = None;
        let (mut max_z, mut max_pitch) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        loop {
            let (_, t) = sitl
                .step()
                .unwrap_or_else(|e| panic!("{mission}: {e} (surfaced at {surfaced_s:?} s)"));
            assert!(t.state.iter().all(|x| x.is_finite()), "{mission}: {t:?}");
            match surfaced_s {
                None if t.state[idx::Z] <= 0.0 => surfaced_s = Some(t.t_s),
                None => assert!(t.t_s < abort_s + 300.0, "{mission}: never surfaced"),
                Some(s) => {
                    max_z = max_z.max(t.state[idx::Z]);
                    max_pitch = max_pitch.max(t.state[idx::THETA].to_degrees());
                    // At the surface: held at z = 0, at most numerical chatter below it.
                    let z = t.state[idx::Z];
                    assert!(
                        (-1e-9..1e-6).contains(&z),
                        "{mission}: left the surface, {t:?}"
                    );
                    // Floating, not drifting off: the surface hold stops translation.
                    assert!(t.v1.hypot(t.v3) < 1e-3, "{mission}: moving, {t:?}");
                    // Nose up, as bladder full and mass aft put it, never past vertical.
                    let pitch_deg = t.state[idx::THETA].to_degrees();
                    assert!((0.0..90.0).contains(&pitch_deg), "{mission}: {t:?}");
                    if t.t_s >= s + 600.0 {
                        // Settled: the pitch oscillation has died out.
                        assert!(t.q.abs() < 1e-3, "{mission}: still swinging, {t:?}");
                        break;
                    }
                }
            }
        }
        eprintln!("{mission}: surfaced {surfaced_s:?} max z {max_z:e} max pitch {max_pitch}");
        assert_eq!(
            sitl.flight_software().mode().name(),
            "SURFACED",
            "{mission}"
        );
    }
}
