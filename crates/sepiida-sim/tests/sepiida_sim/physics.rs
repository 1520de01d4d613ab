//! Physics checks of the model as integrated: conservation, analytic equilibria, order of
//! accuracy, published steady glides, and determinism.

use sepiida_model::{
    Commands, ModelOptions, PAPER_VEHICLE_TOML, Plant, ROGUE_VEHICLE_TOML, STATE_LEN, State,
    SteadyGlide, Vehicle, idx,
};
use sepiida_sim::{DormandPrince54, Rk4, Scenario, Simulation, integrate, paper_scenarios};

fn paper() -> Vehicle {
    Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
}

/// A plant with its actuators commanded to stay where they are.
fn locked(vehicle: Vehicle, options: ModelOptions, r_m: f64, bladder_m3: f64) -> Plant {
    let mut plant = Plant::new(vehicle, options);
    plant.set_commands(Commands {
        mass_position_m: r_m,
        bladder_volume_m3: bladder_m3,
    });
    plant
}

fn run_to(plant: &Plant, y: &mut State, t_end: f64, dp: &mut DormandPrince54) {
    let mut t = 0.0;
    integrate(plant, dp, &mut t, y, t_end, &[], |_, _, _| {}).unwrap();
    assert_eq!(t, t_end);
}

#[test]
fn energy_is_conserved_without_hydrodynamics() {
    // Hydrodynamics off, mass locked, bladder at CB: a Hamiltonian system. Two cases: the mass
    // at mid-stroke and off-centre, each tumbling from a moving start.
    let v = paper();
    for r_m in [0.0508, 0.09] {
        let plant = locked(
            v.clone(),
            ModelOptions {
                hydrodynamics: false,
            },
            r_m,
            v.bladder.neutral_m3,
        );
        let y0 = plant.state_at_rest(10.0, 30f64.to_radians(), r_m, v.bladder.neutral_m3);
        let mut y = plant.state_with_velocity(y0, 0.3, 0.05, 0.05);
        let e0 = plant.energy(&y);
        assert!(
            e0.abs() > 0.05,
            "test needs a clearly non-zero energy, got {e0}"
        );
        let mut dp = DormandPrince54::new(1e-12, 1e-13, 1.0);
        let mut t = 0.0;
        let mut worst = 0.0f64;
        for k in 1..=50 {
            let mut tt = t;
            integrate(
                &plant,
                &mut dp,
                &mut tt,
                &mut y,
                10.0 * k as f64,
                &[],
                |_, _, _| {},
            )
            .unwrap();
            t = tt;
            worst = worst.max(((plant.energy(&y) - e0) / e0).abs());
        }
        assert_eq!(t, 500.0);
        eprintln!("r_m {r_m}: E0 {e0} J, worst relative drift {worst:e}");
        assert!(worst < 1e-8, "r_m {r_m}: relative energy drift {worst:e}");
        // The run did tumble (the Munk moment is unstable without hydrodynamic damping): the
        // check exercised the full coupling, not a state at rest.
        assert!(y[idx::THETA].abs() > 0.1);
    }
}

#[test]
fn energy_is_conserved_with_the_bladder_off_centre_when_locked() {
    // The buoyancy torque of a bladder off CB is conservative too.
    let text = PAPER_VEHICLE_TOML.replace("x_offset_cm = 0.0", "x_offset_cm = 20.0");
    let v = Vehicle::from_toml_str(&text).unwrap();
    let vb = v.bladder.neutral_m3 + 200e-6;
    let plant = locked(
        v.clone(),
        ModelOptions {
            hydrodynamics: false,
        },
        0.03,
        vb,
    );
    let y0 = plant.state_at_rest(10.0, 0.2, 0.03, vb);
    let mut y = plant.state_with_velocity(y0, 0.2, -0.05, 0.0);
    let e0 = plant.energy(&y);
    run_to(
        &plant,
        &mut y,
        200.0,
        &mut DormandPrince54::new(1e-12, 1e-13, 1.0),
    );
    let drift = ((plant.energy(&y) - e0) / e0).abs();
    assert!(drift < 1e-8, "relative energy drift {drift:e}");
}

#[test]
fn pitch_at_rest_settles_to_atan_of_the_mass_offset() {
    // Static balance of the mass torque: θ = atan(−r_p1 / r_p3) (docs/model.md §7).
    let v = paper();
    for pwm in [3.0, 5.0, 9.0, 14.0, 17.0, 22.0] {
        let (r_m, _) = v.movable.position_for_pwm(pwm);
        let plant = locked(
            v.clone(),
            ModelOptions::default(),
            r_m,
            v.bladder.neutral_m3,
        );
        let mut y = plant.state_at_rest(3.0, 0.0, r_m, v.bladder.neutral_m3);
        run_to(
            &plant,
            &mut y,
            800.0,
            &mut DormandPrince54::new(1e-9, 1e-11, 1.0),
        );
        let expected = (-v.movable.r_p1(r_m) / v.movable.z_offset_m).atan();
        let got = y[idx::THETA];
        assert!(
            (got - expected).abs() < 0.05f64.to_radians(),
            "PWM {pwm}: θ {} vs {}",
            got.to_degrees(),
            expected.to_degrees()
        );
    }
}

#[test]
fn zero_input_at_neutral_trim_stays_at_rest() {
    let v = paper();
    let scenario = r#"
        [scenario]
        name = "still"
        title = "nothing happens"
        duration_s = 500.0
        sample_interval_s = 1.0
        [integrator]
        method = "rk4"
        step_s = 0.01
        [initial]
        depth_m = 5.0
        pitch = "level"
        [movable_mass]
        program = "hold"
        pwm = 11.0
        [ballast]
        program = "hold"
        volume_cm3 = 500.0
    "#;
    let sc = Scenario::from_toml_str(scenario, &v).unwrap();
    let run = Simulation::new(v, sc).run(|_| {}).unwrap();
    let first = run.samples[0].state;
    for s in &run.samples {
        assert_eq!(s.state, first, "moved at t = {}", s.t_s);
    }
    assert_eq!(run.summary.duration_s, 500.0);
}

/// State after `t_end` s from a perturbed trimmed glide, with RK4 at step h.
fn rk4_glide(h: f64, t_end: f64) -> State {
    let v = paper();
    let g = SteadyGlide::solve(&v, (-30f64).to_radians(), 0.3).unwrap();
    let plant = locked(v.clone(), ModelOptions::default(), g.r_m, g.bladder_m3);
    // Start 5° nose-up of the trim and moving on it: a smooth, damped transient with every
    // term of the model active (α stays well inside the envelope).
    let y0 = plant.state_at_rest(5.0, g.pitch_rad + 5f64.to_radians(), g.r_m, g.bladder_m3);
    let mut y =
        plant.state_with_velocity(y0, 0.3 * g.alpha_rad.cos(), 0.3 * g.alpha_rad.sin(), 0.0);
    let mut rk = Rk4 { step_s: h };
    let mut t = 0.0;
    integrate(&plant, &mut rk, &mut t, &mut y, t_end, &[], |_, _, _| {}).unwrap();
    y
}

fn distance(a: &State, b: &State) -> f64 {
    (0..STATE_LEN)
        .map(|i| (a[i] - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn rk4_error_shrinks_sixteen_fold_when_the_step_halves() {
    let t_end = 40.0;
    let reference = rk4_glide(0.005, t_end);
    let e1 = distance(&rk4_glide(0.4, t_end), &reference);
    let e2 = distance(&rk4_glide(0.2, t_end), &reference);
    let ratio = e1 / e2;
    eprintln!("RK4 error ratio {ratio} (errors {e1:e}, {e2:e})");
    assert!(
        (ratio - 16.0).abs() <= 0.25 * 16.0,
        "error ratio {ratio} (errors {e1:e}, {e2:e})"
    );
}

fn settle_on_glide(vehicle: &Vehicle, xi_deg: f64, speed: f64, depth_limit: f64) {
    let scenario = format!(
        r#"
        [scenario]
        name = "settle"
        title = "from rest onto the glide"
        duration_s = 400.0
        sample_interval_s = 0.5
        [integrator]
        method = "dopri5"
        rtol = 1e-9
        atol = 1e-11
        max_step_s = 0.5
        [initial]
        depth_m = 1.0
        pitch = "trim"
        [glide]
        glide_angle_deg = {xi_deg}
        speed_m_s = {speed}
        [movable_mass]
        program = "trim"
        [ballast]
        program = "trim"
        [stop]
        depth_m = {depth_limit}
    "#
    );
    let sc = Scenario::from_toml_str(&scenario, vehicle).unwrap();
    let g = sc.glide.clone().unwrap();
    let run = Simulation::new(vehicle.clone(), sc).run(|_| {}).unwrap();
    let last = run.summary.last;
    let name = &vehicle.name;
    assert!(
        (last.state[idx::THETA] - g.pitch_rad).abs() < 0.05f64.to_radians(),
        "{name} {xi_deg}°: θ {} vs trim {}",
        last.state[idx::THETA].to_degrees(),
        g.pitch_rad.to_degrees()
    );
    assert!(
        (last.alpha_rad - g.alpha_rad).abs() < 0.05f64.to_radians(),
        "{name} {xi_deg}°: α {} vs trim {}",
        last.alpha_rad.to_degrees(),
        g.alpha_rad.to_degrees()
    );
    assert!(
        (last.glide_path_rad - xi_deg.to_radians()).abs() < 0.05f64.to_radians(),
        "{name}: ξ {}",
        last.glide_path_rad.to_degrees()
    );
    assert!(
        (last.speed_m_s - speed).abs() < 0.002 * speed,
        "{name}: V {}",
        last.speed_m_s
    );
    assert!(last.q.abs() < 1e-5);
}

#[test]
fn rogue_settles_from_rest_onto_the_published_glides() {
    let rogue = Vehicle::from_toml_str(ROGUE_VEHICLE_TOML).unwrap();
    settle_on_glide(&rogue, -30.0, 0.30, 1000.0);
    settle_on_glide(&rogue, -45.0, 0.37, 1000.0);
}

#[test]
fn sepiida_settles_from_rest_onto_its_trim() {
    settle_on_glide(&paper(), -30.0, 0.3, 1000.0);
}

#[test]
fn runs_are_bit_identical() {
    let v = paper();
    for (_, text) in paper_scenarios::ALL {
        let sc = Scenario::from_toml_str(text, &v).unwrap();
        let a = Simulation::new(v.clone(), sc.clone()).run(|_| {}).unwrap();
        let b = Simulation::new(v.clone(), sc).run(|_| {}).unwrap();
        assert_eq!(a.samples.len(), b.samples.len());
        for (x, y) in a.samples.iter().zip(&b.samples) {
            assert!(
                x.state
                    .iter()
                    .zip(&y.state)
                    .all(|(p, q)| p.to_bits() == q.to_bits())
            );
        }
    }
}
