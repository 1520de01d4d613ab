//! The RK4 run loop against a plain loop over the same steps: reusing f at the end of a step
//! as the next step's first stage and as that step's envelope flags must change no bit.

use sepiida_model::{ModelOptions, PAPER_VEHICLE_TOML, Plant, Vehicle, idx};
use sepiida_sim::{IntegratorChoice, Rk4, Scenario, Simulation, StopReason, paper_scenarios};

/// The same scenario stepped by hand: `Rk4::advance` (four evaluations), a fifth evaluation
/// at each step's end for the flags, steps of exactly h, commands changed on schedule.
/// Returns (final state, outside-envelope time, drag-clamped time, steps).
fn plain_loop(v: &Vehicle, sc: &Scenario) -> ([f64; 8], f64, f64, u64) {
    let IntegratorChoice::Rk4(rk) = sc.integrator else {
        panic!("an RK4 scenario")
    };
    let mut plant = Plant::new(v.clone(), ModelOptions::default());
    let sim = Simulation::new(v.clone(), sc.clone());
    let mut y = sim.initial_state();
    plant.set_commands(sc.schedule[0].commands);
    let (mut outside, mut clamped, mut steps) = (0.0, 0.0, 0u64);
    let n = (sc.duration_s / rk.step_s).round() as u64;
    let mut next = 1;
    for j in 0..n {
        let t = j as f64 * rk.step_s;
        if next < sc.schedule.len() && (sc.schedule[next].t_s - t).abs() < 1e-9 {
            plant.set_commands(sc.schedule[next].commands);
            next += 1;
        }
        y = Rk4::advance(&plant, t, &y, rk.step_s);
        let (_, obs) = plant.evaluate(&y);
        if obs.hydro.outside_envelope {
            outside += rk.step_s;
        }
        if obs.hydro.drag_clamped {
            clamped += rk.step_s;
        }
        steps += 1;
    }
    (y, outside, clamped, steps)
}

/// The glide scenario on RK4 at 0.01 s (its file asks for Dormand–Prince).
fn glide_rk4() -> String {
    let text = paper_scenarios::GLIDE.replace(
        "method = \"dopri5\"\nrtol = 1e-8\natol = 1e-10\nmax_step_s = 0.1",
        "method = \"rk4\"\nstep_s = 0.01",
    );
    assert_ne!(text, paper_scenarios::GLIDE);
    text
}

#[test]
fn run_loop_matches_a_plain_rk4_loop_bit_for_bit() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    // The glide leaves the envelope for 2.8 s during its start; Fig. 21 changes its command
    // every 5 s, i.e. every 500 steps.
    for text in [glide_rk4().as_str(), paper_scenarios::FIG21] {
        let sc = Scenario::from_toml_str(text, &v).unwrap();
        let summary = Simulation::new(v.clone(), sc.clone())
            .run_streaming(|_| {}, |_| {})
            .unwrap();
        let (y, outside, clamped, steps) = plain_loop(&v, &sc);
        assert_eq!(summary.stop, StopReason::EndOfScenario);
        assert_eq!(summary.steps, steps, "{}", sc.name);
        assert_eq!(summary.last.state, y, "{}", sc.name);
        // Sums of the same terms in the same order.
        assert_eq!(summary.time_outside_envelope_s, outside, "{}", sc.name);
        assert_eq!(summary.time_drag_clamped_s, clamped, "{}", sc.name);
    }
    let glide = Scenario::from_toml_str(&glide_rk4(), &v).unwrap();
    let s = Simulation::new(v.clone(), glide)
        .run_streaming(|_| {}, |_| {})
        .unwrap();
    assert!(
        s.time_outside_envelope_s > 1.0,
        "the check needs envelope time"
    );
}

#[test]
fn streaming_hands_out_what_run_collects() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let sc = Scenario::from_toml_str(paper_scenarios::FIG18, &v).unwrap();
    let run = Simulation::new(v.clone(), sc.clone()).run(|_| {}).unwrap();
    let mut streamed = Vec::new();
    let summary = Simulation::new(v, sc)
        .run_streaming(|_| {}, |s| streamed.push(*s))
        .unwrap();
    assert_eq!(streamed, run.samples);
    assert_eq!(summary, run.summary);
    assert_eq!(run.samples.len(), 2001);
    // Each sample on its time, none left between.
    for (k, s) in run.samples.iter().enumerate() {
        assert!(
            (s.t_s - k as f64 * 0.1).abs() < 1e-9,
            "sample {k} at {}",
            s.t_s
        );
    }
    let lo = run
        .samples
        .iter()
        .map(|s| s.state[idx::THETA])
        .fold(f64::MAX, f64::min);
    assert_eq!(summary.pitch_min_rad, lo);
}

#[test]
fn a_stop_event_ends_the_stream_on_the_crossing() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let text = glide_rk4().replace("[stop]\ndepth_m = 200.0", "[stop]\ndepth_m = 4.0");
    let sc = Scenario::from_toml_str(&text, &v).unwrap();
    let mut last = None;
    let summary = Simulation::new(v, sc)
        .run_streaming(|_| {}, |s| last = Some(*s))
        .unwrap();
    assert_eq!(summary.stop, StopReason::DepthReached(4.0));
    let last = last.unwrap();
    assert_eq!(last, summary.last);
    // The event is located to 1e-9 s: the depth is 4 m to within a nanosecond of descent.
    assert!(
        (last.state[idx::Z] - 4.0).abs() < 1e-6,
        "{}",
        last.state[idx::Z]
    );
}
