//! Round trip of the vehicle identification on SITL flights: fly the paper's routines on a
//! plant whose parameters differ from the vehicle file, fit from the file's values, print
//! what was recovered, and how long it took.
//!
//! `cargo run --release -p sepiida-ident --example vehicle_roundtrip [-- MISSION... [seed=N]]`
use std::time::Instant;

use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Mission};
use sepiida_ident::vehicle::{
    Channel, Experiment, InitialState, VehicleFitOptions, VehicleParam, identify,
};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::sitl::{Sitl, SitlConfig};

fn plant() -> Vehicle {
    let text = PAPER_VEHICLE_TOML
        .replace("z_offset_cm = 2.32", "z_offset_cm = 2.6")
        .replace("j_f2_kg_m2 = 14.2225", "j_f2_kg_m2 = 12.0")
        .replace("k_omega1 = -1.6", "k_omega1 = -2.2")
        .replace("k_omega2 = 0.0 ", "k_omega2 = -4.0 ")
        .replace("max_speed_cm_s = 1.0 ", "max_speed_cm_s = 0.8 ")
        .replace("time_constant_s = 0.2 ", "time_constant_s = 0.35 ")
        .replace("pwm_max = 22.0", "pwm_max = 21.0")
        .replace("end_stop_cm = 10.16", "end_stop_cm = 9.0");
    Vehicle::from_toml_str(&text).unwrap()
}

fn fly(path: &str, believed: &Vehicle, truth: &Vehicle, seed: u64) -> (Experiment, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reg = Registry::default();
    reg.set("PIT_LIMIT", 89.0).unwrap();
    reg.set("STALL_TOL", 0.02).unwrap();
    let m = Mission::from_toml_str(&text, believed, reg.values()).unwrap();
    let mut cfg = SitlConfig::new(truth.clone(), m, reg);
    cfg.controller_vehicle = Some(believed.clone());
    cfg.seed = seed;
    let mut sitl = Sitl::new(cfg);
    let mut recs: Vec<CycleRecord> = Vec::new();
    let mut true_pitch = Vec::new();
    let end = sitl
        .run(|r, t| {
            if r.mode == sepiida_fsw::ModeKind::Mission {
                recs.push(r.clone());
                true_pitch.push(t.state[idx::THETA]);
            }
        })
        .unwrap();
    eprintln!("{path}: {end:?}, {} mission cycles", recs.len());
    let first = &recs[0];
    let e = Experiment {
        label: path.rsplit('/').next().unwrap().to_string(),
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
            mass_position_m: first.mass_position_m.unwrap_or(first.mass_command_m),
            bladder_m3: first.bladder_volume_m3.unwrap_or(first.bladder_command_m3),
        },
    };
    (e, true_pitch)
}

/// The fit's options: the defaults, with STEP (s) and CHANNELS (comma-separated names:
/// pitch, pitch_rate, mass_position) from the environment.
fn options() -> VehicleFitOptions {
    let mut opts = VehicleFitOptions::default();
    if let Ok(h) = std::env::var("STEP") {
        opts.max_step_s = h.parse().unwrap();
    }
    if let Ok(c) = std::env::var("CHANNELS") {
        opts.channels = c
            .split(',')
            .map(|n| {
                Channel::ALL
                    .into_iter()
                    .find(|ch| ch.name() == n)
                    .unwrap_or_else(|| panic!("unknown channel {n}"))
            })
            .collect();
    }
    opts
}

fn main() {
    if let Ok(n) = std::env::var("SEEDS") {
        return calibration(n.parse().unwrap());
    }
    single();
}

/// Fit the same flights with seeds 1..=n and print error/σ of every parameter.
fn calibration(n: u64) {
    let missions: Vec<String> = std::env::args().skip(1).collect();
    let believed = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let truth = plant();
    let mut z2 = vec![0.0; VehicleParam::ALL.len()];
    let mut beyond2 = vec![0usize; VehicleParam::ALL.len()];
    let mut worst_rel = vec![0.0_f64; VehicleParam::ALL.len()];
    let mut count = 0usize;
    for seed in 1..=n {
        let exps: Vec<Experiment> = missions
            .iter()
            .map(|m| fly(m, &believed, &truth, seed).0)
            .collect();
        let r = identify(&believed, exps, &options()).unwrap();
        print!("seed {seed:>3}:");
        for (j, p) in r.parameters.iter().enumerate() {
            let t = p.param.value_in(&truth);
            let z = (p.value - t) / p.std_error.unwrap_or(f64::NAN);
            let zi = (p.value - t) / p.std_error_independent.unwrap_or(f64::NAN);
            z2[j] += z * z;
            if z.abs() > 2.0 {
                beyond2[j] += 1;
            }
            let rel = 100.0 * (p.value - t) / t;
            worst_rel[j] = f64::max(worst_rel[j], rel.abs());
            print!(" {}={z:+.2}({zi:+.1})[{rel:+.2}%]", p.param.name());
        }
        count += 1;
        println!();
    }
    print!("RMS z:");
    for (j, p) in VehicleParam::ALL.iter().enumerate() {
        print!(
            " {}={:.2} [{} > 2σ, worst {:.2}%]",
            p.name(),
            (z2[j] / count as f64).sqrt(),
            beyond2[j],
            worst_rel[j]
        );
    }
    println!();
}

fn single() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed = args
        .iter()
        .find_map(|a| a.strip_prefix("seed=").map(|s| s.parse().unwrap()))
        .unwrap_or(1);
    let mut missions: Vec<String> = args.iter().filter(|a| !a.contains('=')).cloned().collect();
    if missions.is_empty() {
        missions = ["pwm-staircase", "pwm-cycle"]
            .iter()
            .map(|m| format!("missions/{m}.toml"))
            .collect();
    }
    let believed = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let truth = plant();
    let t0 = Instant::now();
    let mut exps = Vec::new();
    for m in &missions {
        let (e, tp) = fly(m, &believed, &truth, seed);
        // Estimate error statistics.
        let err: Vec<f64> = e.pitch_rad.iter().zip(&tp).map(|(a, b)| a - b).collect();
        let n = err.len() as f64;
        let mean = err.iter().sum::<f64>() / n;
        let sd = (err.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        eprintln!(
            "  pitch estimate error: mean {:.4}°, sd {:.4}°, max {:.3}°",
            mean.to_degrees(),
            sd.to_degrees(),
            err.iter().fold(0.0f64, |a, b| a.max(b.abs())).to_degrees()
        );
        exps.push(e);
    }
    eprintln!("SITL flights: {:?}", t0.elapsed());
    let t1 = Instant::now();
    let r = identify(&believed, exps, &options()).unwrap();
    let wall = t1.elapsed();
    println!(
        "fit: {:?}, {} evaluations, termination {:?}, verdict {:?}, cond {:.3e}, max corr {:.3} {:?}, lags {:?}",
        wall,
        r.evaluations,
        r.fit.termination,
        r.verdict,
        r.condition_number,
        r.max_correlation.0,
        r.max_correlation.1,
        r.hac_lags
    );
    for n in &r.start_notes {
        println!("start {}: {} (file {})", n.param, n.start, n.file_value);
    }
    for p in &r.parameters {
        let t = p.param.value_in(&truth);
        let (u, f) = p.param.display_unit();
        let se = p.std_error.unwrap_or(f64::NAN);
        let si = p.std_error_independent.unwrap_or(f64::NAN);
        println!(
            "{:>10}: fit {:>10.5} ± {:<9.5} (indep ± {:<9.5}) true {:>9.5} start {:>9.5} {u:<10} err {:>7.3} % = {:>6.2} σ{}{}",
            p.param.name(),
            p.value * f,
            se * f,
            si * f,
            t * f,
            p.start * f,
            100.0 * (p.value - t) / t,
            (p.value - t) / se,
            if p.unseen { " UNSEEN" } else { "" },
            if p.at_bound { " AT BOUND" } else { "" },
        );
    }
    for c in &r.per_experiment {
        print!("{}: ", c.label);
        for (p, s) in &c.std_error {
            let v = r.parameter(*p).value;
            match s {
                Some(s) => print!("{} {:.2}%  ", p, 100.0 * s / v.abs()),
                None => print!("{} —  ", p),
            }
        }
        println!();
        for (ch, rms) in &c.rms {
            print!("  rms {} {:.3e}", ch.name(), rms);
        }
        println!();
    }
    if std::env::var("ACF").is_ok() {
        for sr in &r.series {
            for (ch, meas, model) in &sr.channels {
                let res: Vec<f64> = meas.iter().zip(model).map(|(a, b)| b - a).collect();
                let n = res.len();
                let mean = res.iter().sum::<f64>() / n as f64;
                let var = res.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
                print!(
                    "{} {}: mean {:.2e} sd {:.2e} acf",
                    sr.label,
                    ch.name(),
                    mean,
                    (var / n as f64).sqrt()
                );
                let mut tau = 1.0;
                let mut printed = 0;
                for l in 1..n / 3 {
                    let c: f64 = (0..n - l)
                        .map(|i| (res[i] - mean) * (res[i + l] - mean))
                        .sum::<f64>()
                        / var;
                    tau += 2.0 * c;
                    if [1, 5, 25, 50, 100, 200, 400, 800, 1600, 3200].contains(&l) {
                        print!(" {l}:{c:.3}/τ{tau:.0}");
                        printed += 1;
                    }
                    if printed == 10 {
                        break;
                    }
                }
                println!();
            }
        }
    }
}
