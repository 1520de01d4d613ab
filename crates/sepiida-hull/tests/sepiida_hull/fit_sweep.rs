//! The least-squares fit: it recovers known coefficients from a noisy synthetic sweep within
//! their standard errors, and bad CSV gets an error naming the line.

use sepiida_hull::fit::{FitError, Sweep, fit};

/// xorshift64*: a deterministic pseudo-random stream, so that the test is repeatable.
struct XorShift(u64);

impl XorShift {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately standard normal: the sum of 12 uniforms minus 6.
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// The paper's Table II values, used as the truth.
const TRUE: [f64; 6] = [4.4214, -3.7514, -0.3123, 107.891, 0.1859, -42.4821];

/// A force sweep, α −12…12° in 1° steps at 0.2, 0.3 and 0.4 m/s, with Gaussian noise of
/// `noise_n` newtons on the forces and `noise_n` N·m on the moment.
fn synthetic(noise_n: f64, seed: u64) -> String {
    let mut rng = XorShift(seed);
    let mut csv = String::from("# synthetic sweep\nalpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n");
    for v in [0.2, 0.3, 0.4f64] {
        for a_deg in -12..=12 {
            let a = (a_deg as f64).to_radians();
            let v2 = v * v;
            let d = (TRUE[0] + TRUE[1] * a * a) * v2 + noise_n * rng.normal();
            let l = (TRUE[2] + TRUE[3] * a) * v2 + noise_n * rng.normal();
            let m = (TRUE[4] + TRUE[5] * a) * v2 + noise_n * rng.normal();
            csv += &format!("{a_deg},{v},{d},{l},{m}\n");
        }
    }
    csv
}

#[test]
fn noisy_sweep_recovers_the_coefficients_within_three_standard_errors() {
    let noisy = fit(&Sweep::parse(&synthetic(0.02, 7)).unwrap()).unwrap();
    let quiet = fit(&Sweep::parse(&synthetic(0.002, 7)).unwrap()).unwrap();
    let est = |f: &sepiida_hull::CoefficientFit| [f.k_d0, f.k_d, f.k_l0, f.k_alpha, f.k_m0, f.k_m];
    for (i, (e, q)) in est(&noisy).iter().zip(est(&quiet)).enumerate() {
        let z = (e.value - TRUE[i]) / e.std_error;
        assert!(
            z.abs() < 3.0,
            "coefficient {i}: {e:?} is {z:.2} SE from {}",
            TRUE[i]
        );
        // Ten times less noise: about ten times smaller standard errors.
        let ratio = e.std_error / q.std_error;
        assert!(
            (ratio / 10.0 - 1.0).abs() < 0.2,
            "coefficient {i}: SE ratio {ratio}"
        );
    }
    // The residual RMS estimates the noise.
    assert!((noisy.rms[1] / 0.02 - 1.0).abs() < 0.25, "{:?}", noisy.rms);
    assert_eq!(noisy.points, 75);
    assert_eq!(noisy.rms_by_speed.len(), 3);
}

#[test]
fn across_seeds_about_95_percent_fall_within_two_standard_errors() {
    // Checks that the standard errors are honest, not only large: over 40 seeds × 6
    // coefficients, the fraction within 2 SE should be near 95 %.
    let mut inside = 0;
    let mut total = 0;
    for seed in 1..=40 {
        let f = fit(&Sweep::parse(&synthetic(0.02, seed)).unwrap()).unwrap();
        for (i, e) in [f.k_d0, f.k_d, f.k_l0, f.k_alpha, f.k_m0, f.k_m]
            .iter()
            .enumerate()
        {
            total += 1;
            if ((e.value - TRUE[i]) / e.std_error).abs() < 2.0 {
                inside += 1;
            }
        }
    }
    let fraction = inside as f64 / total as f64;
    assert!((0.89..=0.99).contains(&fraction), "{fraction}");
}

#[test]
fn the_shipped_synthetic_sweep_recovers_its_generating_coefficients() {
    let text = include_str!("../data/synthetic_sweep.csv");
    let f = fit(&Sweep::parse(text).unwrap()).unwrap();
    for (i, e) in [f.k_d0, f.k_d, f.k_l0, f.k_alpha, f.k_m0, f.k_m]
        .iter()
        .enumerate()
    {
        assert!(
            ((e.value - TRUE[i]) / e.std_error).abs() < 3.0,
            "{i}: {e:?}"
        );
    }
}

fn error(text: &str) -> String {
    match Sweep::parse(text).and_then(|s| fit(&s)) {
        Ok(f) => panic!("accepted: {f:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_column_names_the_header_line() {
    let e = error("# exported\nalpha_deg,speed_m_s,drag_n,moment_nm\n0,0.3,1,2\n");
    assert!(
        e.starts_with("line 2: no `lift_n` column in the header"),
        "{e}"
    );
}

#[test]
fn non_numeric_cell_names_line_and_column() {
    let e = error("alpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n0,0.3,1,2,3\n2,0.3,n/a,2,3\n");
    assert_eq!(e, "line 3, column `drag_n`: `n/a` is not a finite number");
}

#[test]
fn fewer_points_than_unknowns_is_refused() {
    let e = error("alpha_deg,drag_kg_m,lift_kg_m,moment_kg\n0,1,0,0\n5,1.1,9,-3\n");
    assert_eq!(
        e,
        "2 data row(s) (last at line 3): fewer than the 3 needed (2 unknowns per force, plus 1 for the standard errors)"
    );
}

#[test]
fn forces_at_one_speed_are_refused_but_coefficients_are_not() {
    let e = error(
        "alpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n-5,0.3,1,-2,1\n0,0.3,1,0,0\n5,0.3,1.1,2,-1\n",
    );
    assert!(e.starts_with("lines 2–4: every row is at 0.3 m/s"), "{e}");
    assert!(e.contains("drag_kg_m"), "says the way out: {e}");
    let ok =
        Sweep::parse("alpha_deg,drag_kg_m,lift_kg_m,moment_kg\n-5,1,-2,1\n0,1,0,0\n5,1.1,2,-1\n")
            .and_then(|s| fit(&s));
    assert!(ok.is_ok(), "{ok:?}");
}

#[test]
fn one_angle_only_is_refused() {
    let e = error("alpha_deg,drag_kg_m,lift_kg_m,moment_kg\n3,1,0,0\n3,1.1,9,-3\n3,1,2,2\n");
    assert!(e.starts_with("lines 2–4: every row has α = 3"), "{e}");
}

#[test]
fn ragged_row_and_bad_speed_are_named() {
    let e = error("alpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n0,0.3,1,2\n");
    assert_eq!(e, "line 2: 4 cells, but the header has 5 columns");
    let e = error("alpha_deg,speed_m_s,drag_n,lift_n,moment_nm\n0,0,1,2,3\n");
    assert_eq!(
        e,
        "line 2, column `speed_m_s`: speed 0 m/s must be positive"
    );
    assert_eq!(
        Sweep::parse("# only a comment\n").unwrap_err(),
        FitError::Empty
    );
}
