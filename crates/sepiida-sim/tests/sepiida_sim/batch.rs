//! The batch integrator against the scalar run loop: members with different vehicles and
//! commands, stepped four at a time, give the scalar results to a stated bound.

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::{
    IntegrationError, LANES, Sample, Scenario, Simulation, Summary, can_batch, paper_scenarios,
    run_batch,
};

/// Member i of a small Monte Carlo of Fig. 15: drag, lift slope, battery mass and ballast
/// all differ (as sweeps/fig15-monte-carlo.toml varies them).
fn member(i: usize) -> Simulation {
    let mut v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let f = i as f64;
    v.hydro.k_d0 *= 1.0 + 0.07 * (f - 3.0);
    v.hydro.k_alpha *= 1.0 - 0.05 * (f - 2.0);
    v.movable.mass_kg *= 1.0 + 0.01 * (f - 2.5);
    let mut sc = Scenario::from_toml_str(paper_scenarios::FIG15, &v).unwrap();
    // The first 200 s (the staircase up to PWM 15): enough for the bound, quick in a
    // debug build.
    sc.duration_s = 200.0;
    for c in &mut sc.schedule {
        c.commands.bladder_volume_m3 += (f - 2.0) * 3e-6;
    }
    Simulation::new(v, sc)
}

type Results = (Vec<Result<Summary, IntegrationError>>, Vec<Vec<Sample>>);

fn scalar(sims: &mut [Simulation]) -> Results {
    let mut samples = vec![Vec::new(); sims.len()];
    let res = sims
        .iter_mut()
        .enumerate()
        .map(|(i, s)| s.run_streaming(|_| {}, |x| samples[i].push(*x)))
        .collect();
    (res, samples)
}

fn batch(sims: &mut [Simulation]) -> Results {
    let mut samples = vec![Vec::new(); sims.len()];
    let reference = member(0).scenario().clone();
    let res = run_batch(sims, &reference, |i, x| samples[i].push(*x));
    (res, samples)
}

/// The bound: the batch evaluates the model's own right-hand side, and only `wide`'s
/// vector atan2 and sin_cos differ from the C library's, in the last bits; over 20,000
/// steps of Fig. 15 the state moves by a few 1e-15 (measured: at most 1.8e-15 m in x,
/// 1.1e-15 in π2). The bound, 1e-13 on every position, angle and momentum (the run's own
/// scale is 0.1 to 10), leaves fifty times that for other vehicles and longer runs and is
/// still far below any metric's resolution. r_m and V_b follow the servo and the pump,
/// which see no trigonometry: they are the same bits.
fn assert_close(a: &Sample, b: &Sample, what: &str) {
    assert_eq!(a.t_s, b.t_s, "{what}: sample times");
    let tol = [1e-13, 1e-13, 1e-13, 1e-13, 1e-13, 1e-13, 0.0, 0.0];
    for (i, tol) in tol.iter().enumerate() {
        let d = (a.state[i] - b.state[i]).abs();
        assert!(
            d <= *tol,
            "{what} at {} s: state[{i}] {} vs {} (|Δ| {d:e} > {tol:e})",
            a.t_s,
            a.state[i],
            b.state[i]
        );
    }
}

#[test]
fn batch_matches_scalar_for_members_with_different_parameters() {
    // Six members: one full batch and one of two lanes (the rest padding).
    let mut a: Vec<Simulation> = (0..6).map(member).collect();
    let mut b: Vec<Simulation> = (0..6).map(member).collect();
    assert!(a.iter().all(|s| can_batch(s, b[0].scenario())));
    let (rs, ss) = scalar(&mut a);
    let (rb, sb) = batch(&mut b);
    let mut worst = [0.0f64; 8];
    for i in 0..6 {
        let (x, y) = (rs[i].as_ref().unwrap(), rb[i].as_ref().unwrap());
        assert_eq!(x.steps, y.steps, "member {i}: steps");
        assert_eq!(x.duration_s, y.duration_s);
        assert_eq!(x.stop, y.stop);
        // The envelope time is counted in whole steps; a flag may flip at a boundary.
        assert!(
            (x.time_outside_envelope_s - y.time_outside_envelope_s).abs() <= 0.02 + 1e-9,
            "member {i}: envelope time {} vs {}",
            x.time_outside_envelope_s,
            y.time_outside_envelope_s
        );
        assert!((x.pitch_min_rad - y.pitch_min_rad).abs() <= 1e-13);
        assert!((x.pitch_max_rad - y.pitch_max_rad).abs() <= 1e-13);
        assert_eq!(ss[i].len(), sb[i].len(), "member {i}: samples");
        for (p, q) in ss[i].iter().zip(&sb[i]) {
            assert_close(p, q, &format!("member {i}"));
            for (w, (u, v)) in worst.iter_mut().zip(p.state.iter().zip(&q.state)) {
                *w = w.max((u - v).abs());
            }
        }
    }
    eprintln!("largest |batch − scalar| per state over 6 members × 2,000 samples: {worst:?}");
    // Not trivially equal: the members really differ from one another.
    let last = |i: usize| ss[i].last().unwrap().state[idx::THETA];
    assert!(
        (last(0) - last(5)).abs() > 1e-3
            || (rs[0].as_ref().unwrap().pitch_max_rad - rs[5].as_ref().unwrap().pitch_max_rad)
                .abs()
                > 1e-3
    );
}

#[test]
fn a_member_gives_the_same_bits_whichever_members_share_its_batch() {
    let order = [3usize, 0, 5, 1, 4, 2];
    let mut a: Vec<Simulation> = (0..6).map(member).collect();
    let mut b: Vec<Simulation> = order.iter().map(|&i| member(i)).collect();
    let (ra, sa) = batch(&mut a);
    let (rb, sb) = batch(&mut b);
    for (k, &i) in order.iter().enumerate() {
        assert_eq!(ra[i], rb[k], "member {i}");
        assert_eq!(sa[i], sb[k], "member {i}");
    }
}

#[test]
fn a_member_that_fails_leaves_its_lane_and_the_others_run_on() {
    let mut sims: Vec<Simulation> = (0..LANES).map(member).collect();
    let mut bad = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    // NaN lift: the state turns NaN on the first step away from rest.
    bad.hydro.k_l0 = f64::NAN;
    let mut sc = Scenario::from_toml_str(paper_scenarios::FIG15, &bad).unwrap();
    sc.duration_s = 200.0;
    sims[1] = Simulation::new(bad.clone(), sc.clone());
    assert!(can_batch(&sims[1], sims[0].scenario()));
    let (rb, sb) = batch(&mut sims);
    let (rs, _) = scalar(&mut [Simulation::new(bad, sc)]);
    // Both fail, as they must with a NaN in the loads. Not at the same time: the scalar
    // vehicle sits exactly at rest (v = 0, where the loads are skipped) until the first
    // command change at 20 s; the vector sin/cos put the rest pitch an ulp off, so the batch
    // member creeps from the first step and meets the NaN at once.
    assert!(matches!(rs[0], Err(IntegrationError::NotFinite { t_s }) if t_s == 20.01));
    assert!(matches!(rb[1], Err(IntegrationError::NotFinite { t_s }) if t_s <= 20.01));
    assert_eq!(sb[1].first().map(|s| s.t_s), Some(0.0));
    let mut alone: Vec<Simulation> = [0, 2, 3].iter().map(|&i| member(i)).collect();
    let (ra, sa) = batch(&mut alone);
    for (k, i) in [0usize, 2, 3].into_iter().enumerate() {
        assert_eq!(rb[i], ra[k], "member {i} is unaffected by the failed lane");
        assert_eq!(sb[i], sa[k]);
    }
}

#[test]
fn members_that_cannot_share_a_batch_run_one_at_a_time() {
    let other = || {
        let mut v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        v.hydro.k_d0 *= 1.1;
        let mut sc = Scenario::from_toml_str(paper_scenarios::FIG18, &v).unwrap();
        sc.duration_s = 100.0;
        Simulation::new(v, sc)
    };
    let mut mixed: Vec<Simulation> = vec![member(0), other(), member(1), member(2)];
    assert!(!can_batch(&mixed[1], mixed[0].scenario()));
    let (rm, sm) = batch(&mut mixed);
    // The odd one: exactly the scalar loop, bit for bit.
    let (rs, ss) = scalar(&mut [other()]);
    assert_eq!((&rm[1], &sm[1]), (&rs[0], &ss[0]));
    // The others: batched together, the same bits as in a batch of their own.
    let (rb, sb) = batch(&mut [member(0), member(1), member(2)]);
    for (k, i) in [0usize, 2, 3].into_iter().enumerate() {
        assert_eq!((&rm[i], &sm[i]), (&rb[k], &sb[k]), "member {i}");
    }
}
