//! The paper's open-loop experiments (§5), reproduced: each scenario file in
//! `scenarios/paper/` is run here and checked against what the paper reports.

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::{Run, Scenario, Simulation, StopReason, paper_scenarios};

fn run(text: &str) -> (Vehicle, Scenario, Run) {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let sc = Scenario::from_toml_str(text, &v).unwrap();
    let r = Simulation::new(v.clone(), sc.clone()).run(|_| {}).unwrap();
    (v, sc, r)
}

fn pitch_deg_at(run: &Run, t: f64) -> f64 {
    let s = run
        .samples
        .iter()
        .min_by(|a, b| (a.t_s - t).abs().total_cmp(&(b.t_s - t).abs()))
        .unwrap();
    s.state[idx::THETA].to_degrees()
}

#[test]
fn fig15_staircase_spans_plus_minus_fifty_degrees() {
    let (v, sc, r) = run(paper_scenarios::FIG15);
    assert_eq!(r.summary.stop, StopReason::EndOfScenario);
    assert_eq!(r.samples.len(), 5001);
    let (lo, hi) = (
        r.summary.pitch_min_rad.to_degrees(),
        r.summary.pitch_max_rad.to_degrees(),
    );
    eprintln!("Fig. 15 pitch range [{lo:.2}, {hi:.2}] deg");
    assert!(
        (hi - 50.0).abs() <= 2.0 && (lo + 50.0).abs() <= 2.0,
        "range [{lo}, {hi}]"
    );
    // 25 plateaus of 20 s: 5, 6, …, 17, 16, …, 5. A 20 s dwell is shorter than the ~70 s the
    // pitch needs to settle (period ~35 s, ζ ≈ 0.3), so the plateaus end with some lag or
    // overshoot; each must still be recognisably its own step: nearer to its own static
    // balance atan(−r_p1/r_p3) than half-way to a neighbouring step's.
    assert_eq!(sc.schedule.len(), 25);
    let statics: Vec<f64> = sc
        .schedule
        .iter()
        .map(|c| {
            (-v.movable.r_p1(c.commands.mass_position_m) / v.movable.z_offset_m)
                .atan()
                .to_degrees()
        })
        .collect();
    let mut worst: f64 = 0.0;
    for (k, stat) in statics.iter().enumerate() {
        let got = pitch_deg_at(&r, 20.0 * k as f64 + 19.9);
        let gap = [k.checked_sub(1), Some(k + 1)]
            .into_iter()
            .flatten()
            .filter_map(|j| statics.get(j))
            .map(|n| (n - stat).abs())
            .fold(f64::MAX, f64::min);
        worst = worst.max((got - stat).abs());
        assert!(
            (got - stat).abs() < 0.5 * gap,
            "plateau {k}: θ {got:.2} vs static {stat:.2} (step {gap:.2})"
        );
    }
    eprintln!("Fig. 15 worst plateau-end error {worst:.2} deg");
    // Monotone staircase: each plateau ends lower on the way up the PWM, higher on the way down.
    let ends: Vec<f64> = (0..25)
        .map(|k| pitch_deg_at(&r, 20.0 * k as f64 + 19.9))
        .collect();
    assert!(ends[..13].windows(2).all(|w| w[1] < w[0]));
    assert!(ends[12..].windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn fig18_mass_steps_oscillate_and_decay() {
    let (v, sc, r) = run(paper_scenarios::FIG18);
    assert_eq!(sc.schedule.len(), 5);
    let r_p3 = v.movable.z_offset_m;
    for (k, cmd) in sc.schedule.iter().enumerate().skip(1) {
        let stat = (-v.movable.r_p1(cmd.commands.mass_position_m) / r_p3)
            .atan()
            .to_degrees();
        let t0 = 40.0 * k as f64;
        let window: Vec<f64> = r
            .samples
            .iter()
            .filter(|s| s.t_s > t0 && s.t_s <= t0 + 40.0)
            .map(|s| s.state[idx::THETA].to_degrees())
            .collect();
        let peak_error = window.iter().map(|p| (p - stat).abs()).fold(0.0, f64::max);
        let end_error = (window.last().unwrap() - stat).abs();
        // An abrupt step overshoots (the oscillation the paper's Fig. 18 shows) ...
        let step = (stat - window[0]).abs();
        let overshoot = window
            .iter()
            .map(|p| (p - stat) * (stat - window[0]).signum())
            .fold(f64::MIN, f64::max);
        assert!(
            overshoot > 0.1 * step,
            "step {k}: overshoot {overshoot:.1}° of a {step:.1}° step"
        );
        // ... and decays: 40 s later the error is a fraction of its peak.
        assert!(
            end_error < 0.5 * peak_error,
            "step {k}: end error {end_error:.1}° vs peak {peak_error:.1}°"
        );
    }
}

#[test]
fn fig21_fast_cycle_is_followed_with_reduced_amplitude() {
    let (v, sc, r) = run(paper_scenarios::FIG21);
    let pitch_of = |pwm: f64| {
        (-v.movable.r_p1(v.movable.position_for_pwm(pwm).0) / v.movable.z_offset_m)
            .atan()
            .to_degrees()
    };
    let static_swing = pitch_of(8.0) - pitch_of(14.0);
    // Over the last five cycles (after the start transient has decayed) the pitch swings with
    // the 10 s cycle, far less than a slow move of the mass would give: the cycle is above the
    // pitch's natural frequency. Linear theory for J θ̈ = −k θ + K_Ω1 θ̇ + k θ_cmd(t), with
    // θ_cmd a trapezoidal wave (the servo ramps at its rate limit), predicts the swing of the
    // fundamental; the simulation must agree within 25 %.
    let last: Vec<f64> = r
        .samples
        .iter()
        .filter(|s| s.t_s >= 100.0 && s.t_s < 150.0)
        .map(|s| s.state[idx::THETA].to_degrees())
        .collect();
    let swing = last.iter().cloned().fold(f64::MIN, f64::max)
        - last.iter().cloned().fold(f64::MAX, f64::min);
    let m = &v.movable;
    let j = v.hull_inertia_kg_m2 + v.added_inertia_pitch_kg_m2 + m.mass_kg * m.z_offset_m.powi(2);
    let k = m.mass_kg * v.gravity_m_s2 * m.z_offset_m;
    let omega = 2.0 * std::f64::consts::PI / 10.0;
    let (wn, zeta) = ((k / j).sqrt(), -v.hydro.k_omega1 / (2.0 * (k * j).sqrt()));
    let ratio = omega / wn;
    let gain = 1.0 / ((1.0 - ratio * ratio).powi(2) + (2.0 * zeta * ratio).powi(2)).sqrt();
    let ramp_s = (m.position_for_pwm(14.0).0 - m.position_for_pwm(8.0).0) / m.max_speed_m_s;
    let x = omega * ramp_s / 2.0;
    let fundamental = 4.0 / std::f64::consts::PI * (static_swing / 2.0) * x.sin() / x;
    let predicted = 2.0 * fundamental * gain;
    eprintln!(
        "Fig. 21 swing {swing:.2}° vs linear theory {predicted:.2}° (static swing {static_swing:.1}°)"
    );
    assert!(
        (swing - predicted).abs() < 0.25 * predicted,
        "swing {swing}° vs predicted {predicted}°"
    );
    assert!(swing < 0.2 * static_swing);
    // It follows the cycle: the pitch's sign of change flips ~twice per 10 s cycle.
    let turns = last
        .windows(3)
        .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
        .count();
    assert!(
        (8..=14).contains(&turns),
        "{turns} turning points in 5 cycles"
    );
    assert_eq!(sc.schedule.len(), 31);
}

#[test]
fn glide_scenario_settles_on_the_trim() {
    let (_, sc, r) = run(paper_scenarios::GLIDE);
    let g = sc.glide.unwrap();
    let last = r.summary.last;
    assert!((last.state[idx::THETA] - g.pitch_rad).abs() < 0.1f64.to_radians());
    assert!((last.speed_m_s - 0.3).abs() < 0.003);
    assert!((last.glide_path_rad.to_degrees() + 30.0).abs() < 0.1);
    // It descends at V sin ξ = 0.15 m/s.
    assert!((last.z_dot - 0.15).abs() < 0.002, "ż {}", last.z_dot);
}
