//! Our vehicle identified from SITL flights: the flight software flies a characterisation
//! routine against a plant whose parameters differ from its vehicle file, with the SITL
//! sensors' noise and the flight software's own pitch filter; the fit starts from the file
//! and must land on the plant's values.

use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Mission};
use sepiida_ident::Verdict;
use sepiida_ident::vehicle::{
    Channel, Experiment, ExperimentError, InitialState, VehicleFitOptions, VehicleIdentError,
    VehicleParam, identify,
};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::sitl::{Sitl, SitlConfig};

/// The repository's identification routine: a staircase up to the end stop, then a fast
/// PWM cycle.
const IDENT_MISSION: &str = include_str!("../../../../missions/ident-vehicle.toml");
/// The paper's fast PWM cycle, which never commands the mass near its end stop.
const CYCLE_MISSION: &str = include_str!("../../../../missions/pwm-cycle.toml");

fn believed() -> Vehicle {
    Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
}

/// Every identifiable parameter moved away from the file, by 4–75 %.
fn plant() -> Vehicle {
    let mut v = believed();
    for (p, x) in [
        (VehicleParam::CgOffset, 0.026),
        (VehicleParam::PitchInertia, 12.6),
        (VehicleParam::DampingLinear, -2.2),
        (VehicleParam::DampingQuadratic, -4.0),
        (VehicleParam::ServoRate, 0.008),
        (VehicleParam::ServoLag, 0.35),
        (VehicleParam::PwmScale, 0.1016 / 21.0),
        (VehicleParam::EndStop, 0.09),
    ] {
        p.set_in(&mut v, x);
    }
    v
}

/// Fly `mission` on `truth` with the flight software believing `believed`, and turn the
/// mission's cycle records into an experiment as a log reader would.
fn fly(mission: &str, believed: &Vehicle, truth: &Vehicle, seed: u64) -> Experiment {
    let mut reg = Registry::default();
    // The routine tips the vehicle steeply and the plant's calibration differs from the
    // file's, so the mass settles away from its command: a tethered tank test.
    reg.set("PIT_LIMIT", 89.0).unwrap();
    reg.set("STALL_TOL", 0.02).unwrap();
    let m = Mission::from_toml_str(mission, believed, reg.values()).unwrap();
    let mut cfg = SitlConfig::new(truth.clone(), m, reg);
    cfg.controller_vehicle = Some(believed.clone());
    cfg.seed = seed;
    let mut recs: Vec<CycleRecord> = Vec::new();
    Sitl::new(cfg)
        .run(|r, _| {
            if r.mode == sepiida_fsw::ModeKind::Mission {
                recs.push(r.clone());
            }
        })
        .unwrap();
    let first = &recs[0];
    Experiment {
        label: "sitl".into(),
        time_s: recs.iter().map(|r| r.t_s).collect(),
        pwm: recs
            .iter()
            .map(|r| believed.movable.pwm_for_position(r.mass_command_m))
            .collect(),
        bladder_command_m3: recs.iter().map(|r| r.bladder_command_m3).collect(),
        pitch_rad: recs.iter().map(|r| r.pitch.pitch_rad).collect(),
        pitch_rate_rad_s: Some(recs.iter().map(|r| r.pitch.rate_rad_s).collect()),
        mass_position_m: Some(
            recs.iter()
                .map(|r| r.mass_position_m.unwrap_or(f64::NAN))
                .collect(),
        ),
        initial: InitialState {
            depth_m: first.depth.depth_m,
            pitch_rad: first.pitch.pitch_rad,
            pitch_rate_rad_s: 0.0,
            mass_position_m: first.mass_position_m.unwrap(),
            bladder_m3: first.bladder_volume_m3.unwrap(),
        },
    }
}

fn options() -> VehicleFitOptions {
    VehicleFitOptions {
        channels: vec![Channel::Pitch, Channel::MassPosition],
        ..VehicleFitOptions::default()
    }
}

#[test]
fn a_sitl_flight_gives_back_every_parameter_within_two_sigma_and_two_percent() {
    let (file, truth) = (believed(), plant());
    let e = fly(IDENT_MISSION, &file, &truth, 1);
    let r = identify(&file, vec![e], &options()).unwrap();
    let mut failures = Vec::new();
    for p in &r.parameters {
        let t = p.param.value_in(&truth);
        let Some(se) = p.std_error else {
            failures.push(format!("{}: no standard error", p.param));
            continue;
        };
        let (err, rel) = (p.value - t, (p.value - t) / t);
        if err.abs() > 2.0 * se || rel.abs() > 0.02 {
            failures.push(format!(
                "{}: fitted {:.6} ± {:.2e}, flown {t:.6} ({:+.2} σ, {:+.3} %)",
                p.param,
                p.value,
                se,
                err / se,
                100.0 * rel
            ));
        }
        // The start was the file's value (or a start the data forced), far from the truth:
        // the fit moved it.
        assert!(
            (p.file_value - t).abs() > 0.04 * t.abs(),
            "{}: test plant too close to the file",
            p.param
        );
    }
    assert!(
        failures.is_empty(),
        "not recovered:\n{}",
        failures.join("\n")
    );
    assert!(
        r.verdict != Verdict::PoorlyConstrained,
        "every parameter is excited: {:?}",
        r.verdict
    );
}

#[test]
fn an_end_stop_the_routine_never_reaches_is_reported_unseen_not_fitted() {
    let (file, truth) = (believed(), plant());
    let e = fly(CYCLE_MISSION, &file, &truth, 2);
    let r = identify(&file, vec![e], &options()).unwrap();
    let stop = r.parameter(VehicleParam::EndStop);
    assert!(stop.unseen, "the cycle stays below the end stop: {stop:?}");
    assert_eq!(stop.std_error, None);
    assert_eq!(r.verdict, Verdict::PoorlyConstrained);
    // The parameters the cycle does excite are still recovered.
    for p in [
        VehicleParam::CgOffset,
        VehicleParam::PwmScale,
        VehicleParam::ServoRate,
    ] {
        let f = r.parameter(p);
        let t = p.value_in(&truth);
        assert!(((f.value - t) / t).abs() < 0.02, "{p}: {} vs {t}", f.value);
    }
}

#[test]
fn bad_experiments_are_refused_with_the_sample_and_the_series() {
    let file = believed();
    let n = 20;
    let good = Experiment {
        label: "bench".into(),
        time_s: (0..n).map(|i| i as f64 * 0.02).collect(),
        pwm: vec![11.0; n],
        bladder_command_m3: vec![file.bladder.neutral_m3; n],
        pitch_rad: vec![0.0; n],
        pitch_rate_rad_s: None,
        mass_position_m: None,
        initial: InitialState {
            depth_m: 1.0,
            pitch_rad: 0.0,
            pitch_rate_rad_s: 0.0,
            mass_position_m: 0.0508,
            bladder_m3: file.bladder.neutral_m3,
        },
    };
    let refuse = |e: Experiment| identify(&file, vec![e], &options()).unwrap_err();

    let mut e = good.clone();
    e.time_s[7] = e.time_s[6];
    let err = refuse(e);
    assert!(
        matches!(
            &err,
            VehicleIdentError::Experiment(ExperimentError::Value {
                index: 7,
                series: "time",
                ..
            })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("sample 7"), "{err}");

    let mut e = good.clone();
    e.pwm[3] = f64::NAN;
    assert!(refuse(e).to_string().contains("`pwm`"));

    let mut e = good.clone();
    e.pitch_rad.truncate(12);
    assert!(matches!(
        refuse(e),
        VehicleIdentError::Experiment(ExperimentError::Length {
            series: "pitch",
            got: 12,
            ..
        })
    ));

    let mut e = good.clone();
    e.time_s.truncate(5);
    e.pwm.truncate(5);
    e.bladder_command_m3.truncate(5);
    e.pitch_rad.truncate(5);
    assert!(matches!(
        refuse(e),
        VehicleIdentError::Experiment(ExperimentError::TooShort { count: 5, .. })
    ));

    assert!(matches!(
        identify(&file, vec![], &options()),
        Err(VehicleIdentError::NoExperiments)
    ));
}
