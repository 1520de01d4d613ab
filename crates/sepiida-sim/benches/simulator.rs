//! Simulator speed: RK4 steps per second of the full model, and the wall time of each paper
//! scenario (as `sepiida simulate` runs it, without file output).
//!
//! Run with `cargo bench -p sepiida-sim`; the step rate is the `thrpt` line of `rk4_steps`.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use sepiida_model::{Commands, ModelOptions, PAPER_VEHICLE_TOML, Plant, SteadyGlide, Vehicle};
use sepiida_sim::{Integrator, Rk4, Scenario, Simulation, paper_scenarios};
use std::hint::black_box;

const STEPS: u64 = 10_000;

fn rk4_steps(c: &mut Criterion) {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let g = SteadyGlide::solve(&v, (-30f64).to_radians(), 0.3).unwrap();
    let mut plant = Plant::new(v.clone(), ModelOptions::default());
    // The servo is moving (command away from the position) so every term is evaluated.
    plant.set_commands(Commands {
        mass_position_m: g.r_m + 0.02,
        bladder_volume_m3: g.bladder_m3 - 50e-6,
    });
    let y0 = plant.state_at_rest(5.0, g.pitch_rad, g.r_m, g.bladder_m3);
    let y0 = plant.state_with_velocity(y0, 0.3 * g.alpha_rad.cos(), 0.3 * g.alpha_rad.sin(), 0.0);
    let mut group = c.benchmark_group("model");
    group.throughput(Throughput::Elements(STEPS));
    // The run loop's step: the first stage is f at the end of the previous step, which also
    // gives the envelope flags, so each step costs four evaluations (not four plus one).
    group.bench_function("rk4_steps_run_loop", |b| {
        b.iter(|| {
            let (mut t, mut y) = (0.0, y0);
            let (mut k1, _) = plant.evaluate(&y);
            let mut outside = 0.0;
            for n in 1..=STEPS {
                y = Rk4::advance_with_first_stage(&plant, t, &y, &k1, 0.01);
                t = n as f64 * 0.01;
                let (k, obs) = plant.evaluate(&y);
                k1 = k;
                if obs.hydro.outside_envelope {
                    outside += 0.01;
                }
            }
            black_box((t, y, outside))
        })
    });
    group.bench_function("rk4_steps", |b| {
        b.iter(|| {
            let mut rk = Rk4 { step_s: 0.01 };
            let (mut t, mut y) = (0.0, y0);
            for _ in 0..STEPS {
                (t, y) = rk.step(&plant, t, &y, f64::INFINITY).unwrap();
            }
            black_box((t, y))
        })
    });
    group.finish();
}

fn paper_scenario_wall_time(c: &mut Criterion) {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let mut group = c.benchmark_group("paper_scenario");
    group.sample_size(20);
    for (name, text) in paper_scenarios::ALL {
        let sc = Scenario::from_toml_str(text, &v).unwrap();
        group.bench_function(name.trim_end_matches(".toml"), |b| {
            b.iter_batched(
                || Simulation::new(v.clone(), sc.clone()),
                |mut sim| black_box(sim.run(|_| {}).unwrap().summary.steps),
                BatchSize::SmallInput,
            )
        });
        // The same run with the samples handed out and dropped (what a sweep member does).
        group.bench_function(
            format!("{}_streaming", name.trim_end_matches(".toml")),
            |b| {
                b.iter_batched(
                    || Simulation::new(v.clone(), sc.clone()),
                    |mut sim| {
                        let mut lo = f64::INFINITY;
                        let s = sim
                            .run_streaming(|_| {}, |s| lo = lo.min(s.state[2]))
                            .unwrap();
                        black_box((s.steps, lo))
                    },
                    BatchSize::SmallInput,
                )
            },
        );
    }
    group.finish();
}

/// SITL speed: the Fig. 22 pitch-sine mission (260 s simulated) with the flight software,
/// simulated sensors and the plant in lockstep. Real-time factor = 260 s / the time reported.
fn sitl_speed(c: &mut Criterion) {
    use sepiida_fsw::{Mission, params::Registry};
    use sepiida_sim::sitl::{Sitl, SitlConfig, SitlEnd};
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let text = include_str!("../../../missions/pitch-sine-pid.toml");
    let params = Registry::default();
    let mission = Mission::from_toml_str(text, &v, params.values()).unwrap();
    let mut group = c.benchmark_group("sitl");
    group.sample_size(20);
    group.bench_function("pitch_sine_pid_260s", |b| {
        b.iter_batched(
            || Sitl::new(SitlConfig::new(v.clone(), mission.clone(), params.clone())),
            |mut sitl| {
                let end = sitl.run(|_, _| {}).unwrap();
                assert_eq!(end, SitlEnd::Complete);
                black_box(end)
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

/// Members of a Fig. 15 Monte Carlo (drag, lift slope, battery mass and ballast differ),
/// the first `duration_s` of the staircase.
fn fig15_members(n: usize, duration_s: f64) -> Vec<Simulation> {
    (0..n)
        .map(|i| {
            let f = i as f64 / n as f64 - 0.5;
            let mut v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
            v.hydro.k_d0 *= 1.0 + 0.2 * f;
            v.hydro.k_alpha *= 1.0 - 0.2 * f;
            v.movable.mass_kg *= 1.0 + 0.05 * f;
            let mut sc = Scenario::from_toml_str(paper_scenarios::FIG15, &v).unwrap();
            sc.duration_s = duration_s;
            for c in &mut sc.schedule {
                c.commands.bladder_volume_m3 += f * 10e-6;
            }
            Simulation::new(v, sc)
        })
        .collect()
}

/// Member-steps per second: members one at a time (the scalar loop) against the batch
/// integrator, on one thread and on two (each thread half the members; members per thread
/// is how the sweep ran before the batch integrator).
fn batch_throughput(c: &mut Criterion) {
    const MEMBERS: usize = 16;
    const DURATION_S: f64 = 40.0;
    let steps = (DURATION_S / 0.01) as u64;
    let reference = fig15_members(1, DURATION_S)[0].scenario().clone();
    let scalar = |sims: &mut [Simulation]| {
        for s in sims {
            black_box(s.run_streaming(
                |_| {},
                |x| {
                    black_box(x);
                },
            ))
            .unwrap();
        }
    };
    let batch = |sims: &mut [Simulation]| {
        for r in sepiida_sim::run_batch(sims, &reference, |_, x| {
            black_box(x);
        }) {
            black_box(r).unwrap();
        }
    };
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(MEMBERS as u64 * steps));
    group.sample_size(10);
    for threads in [1usize, 2] {
        for (name, run) in [
            ("scalar", &scalar as &(dyn Fn(&mut [Simulation]) + Sync)),
            ("batch", &batch),
        ] {
            group.bench_function(format!("{name}_{threads}_threads"), |b| {
                b.iter_batched(
                    || fig15_members(MEMBERS, DURATION_S),
                    |mut sims| {
                        std::thread::scope(|sc| {
                            for part in sims.chunks_mut(MEMBERS / threads) {
                                sc.spawn(move || run(part));
                            }
                        })
                    },
                    BatchSize::LargeInput,
                )
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    rk4_steps,
    paper_scenario_wall_time,
    sitl_speed,
    batch_throughput
);

criterion_main!(benches);
