//! The Levenberg–Marquardt core on problems with known answers.

use sepiida_ident::{
    BoundSide, FitError, FitOptions, ModelError, Parameter, ResidualModel, Termination, Verdict,
    fit,
};

use crate::common::{Noise, mean_std};

/// y = a·exp(−b·t) + c, measured at t with values y.
struct Decay {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Decay {
    fn new(a: f64, b: f64, c: f64, noise_sd: f64, seed: u64) -> Self {
        let mut noise = Noise::new(seed);
        let t: Vec<f64> = (0..80).map(|i| i as f64 * 0.1).collect();
        let y = t
            .iter()
            .map(|t| a * (-b * t).exp() + c + noise_sd * noise.gaussian())
            .collect();
        Self { t, y }
    }
}

impl ResidualModel for Decay {
    fn parameter_count(&self) -> usize {
        3
    }
    fn residual_count(&self) -> usize {
        self.t.len()
    }
    fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        for ((o, t), y) in out.iter_mut().zip(&self.t).zip(&self.y) {
            *o = p[0] * (-p[1] * t).exp() + p[2] - y;
        }
        Ok(())
    }
}

fn decay_params() -> Vec<Parameter> {
    vec![
        Parameter::free("a", 1.0, 1.0),
        Parameter::free("b", 0.3, 1.0).bounded(0.0, 10.0),
        Parameter::free("c", 0.0, 1.0),
    ]
}

#[test]
fn recovers_exact_parameters_without_noise() {
    let mut m = Decay::new(2.5, 0.8, -0.3, 0.0, 1);
    let r = fit(&mut m, &decay_params(), None, &FitOptions::default()).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    let v = r.values();
    assert!((v[0] - 2.5).abs() < 1e-7, "{v:?}");
    assert!((v[1] - 0.8).abs() < 1e-7, "{v:?}");
    assert!((v[2] + 0.3).abs() < 1e-7, "{v:?}");
    assert!(r.cost < 1e-18);
}

#[test]
fn a_fixed_parameter_keeps_its_value() {
    let mut m = Decay::new(2.5, 0.8, -0.3, 0.0, 1);
    let mut p = decay_params();
    p[2] = Parameter::fixed("c", -0.3);
    let r = fit(&mut m, &p, None, &FitOptions::default()).unwrap();
    assert_eq!(r.parameters[2].value, -0.3);
    assert!(r.parameters[2].std_error.is_none());
    assert_eq!(r.estimated, vec![0, 1]);
    assert!((r.parameters[1].value - 0.8).abs() < 1e-7);
}

#[test]
fn an_active_bound_holds_and_is_reported() {
    // The data want b = 0.8; the bound b ≤ 0.5 must hold, exactly, and be reported.
    let mut m = Decay::new(2.5, 0.8, -0.3, 0.01, 2);
    let mut p = decay_params();
    p[1] = Parameter::free("b", 0.3, 1.0).bounded(0.0, 0.5);
    let r = fit(&mut m, &p, None, &FitOptions::default()).unwrap();
    assert_eq!(r.parameters[1].at_bound, Some(BoundSide::Upper));
    assert_eq!(r.parameters[1].value, 0.5);
    assert!(r.parameters[1].std_error.is_none());
    assert_eq!(r.estimated, vec![0, 2]);
    // The other two are the best fit with b held at 0.5: compare with a fit where b is fixed.
    let mut q = p.clone();
    q[1] = Parameter::fixed("b", 0.5);
    let fixed = fit(&mut m, &q, None, &FitOptions::default()).unwrap();
    for j in [0, 2] {
        let (a, b) = (r.parameters[j].value, fixed.parameters[j].value);
        assert!((a - b).abs() < 1e-6, "{j}: {a} vs {b}");
    }
    // A start on the lower bound can still leave it.
    let mut s = decay_params();
    s[1] = Parameter::free("b", 0.0, 1.0).bounded(0.0, 10.0);
    let r = fit(&mut m, &s, None, &FitOptions::default()).unwrap();
    assert!(
        (r.parameters[1].value - 0.8).abs() < 0.01,
        "{:?}",
        r.values()
    );
    assert!(r.parameters[1].at_bound.is_none());
}

/// Over many noise seeds the scatter of the estimates matches the standard errors the fit
/// reports. With N = 300 fits the sample standard deviation has a relative standard error
/// of about 1/√(2N) ≈ 4 %; the linearised σ of this mildly nonlinear problem is within a few
/// per cent too, so the bound is ±15 %.
#[test]
fn standard_errors_match_monte_carlo_scatter() {
    let truth = [2.0, 0.6, 0.5];
    let sd = 0.05;
    let n = 300;
    let mut est = [vec![], vec![], vec![]];
    let mut reported = [vec![], vec![], vec![]];
    let mut sigmas = vec![];
    let mut within_2se = 0;
    for seed in 0..n {
        let mut m = Decay::new(truth[0], truth[1], truth[2], sd, 1000 + seed);
        let r = fit(&mut m, &decay_params(), None, &FitOptions::default()).unwrap();
        let mut all_in = true;
        for j in 0..3 {
            let se = r.parameters[j].std_error.unwrap();
            est[j].push(r.parameters[j].value);
            reported[j].push(se);
            all_in &= (r.parameters[j].value - truth[j]).abs() < 2.0 * se;
        }
        within_2se += usize::from(all_in);
        sigmas.push(r.sigma);
    }
    for j in 0..3 {
        let (mean, scatter) = mean_std(&est[j]);
        let (se, _) = mean_std(&reported[j]);
        let ratio = scatter / se;
        assert!(
            (0.85..1.15).contains(&ratio),
            "parameter {j}: scatter {scatter:.5} vs reported σ {se:.5} (ratio {ratio:.3})"
        );
        // Unbiased within the scatter of the mean (4 standard errors of the mean).
        assert!(
            (mean - truth[j]).abs() < 4.0 * scatter / (n as f64).sqrt(),
            "parameter {j}: mean {mean} vs {}",
            truth[j]
        );
    }
    let (s_mean, _) = mean_std(&sigmas);
    assert!(
        (s_mean / sd - 1.0).abs() < 0.03,
        "σ estimate {s_mean} vs {sd}"
    );
    // Three parameters each within 2σ: about 0.954³ ≈ 87 % if independent (they are
    // correlated, which raises it); at least 80 %.
    assert!(within_2se as f64 > 0.8 * n as f64, "{within_2se} of {n}");
}

/// With per-sample noise levels σᵢ and weights 1/σᵢ², σ comes out near 1 and the standard
/// errors again match the scatter.
#[test]
fn weights_give_the_right_standard_errors() {
    let truth = [2.0, 0.6, 0.5];
    let n = 200;
    let mut est = vec![];
    let mut reported = vec![];
    for seed in 0..n {
        let mut noise = Noise::new(5000 + seed);
        let t: Vec<f64> = (0..80).map(|i| i as f64 * 0.1).collect();
        // Noise ten times larger in the second half.
        let sd: Vec<f64> = (0..80).map(|i| if i < 40 { 0.02 } else { 0.2 }).collect();
        let y = t
            .iter()
            .zip(&sd)
            .map(|(t, s)| truth[0] * (-truth[1] * t).exp() + truth[2] + s * noise.gaussian())
            .collect();
        let w: Vec<f64> = sd.iter().map(|s| 1.0 / (s * s)).collect();
        let mut m = Decay { t, y };
        let r = fit(&mut m, &decay_params(), Some(&w), &FitOptions::default()).unwrap();
        assert!((r.sigma - 1.0).abs() < 0.35, "σ {}", r.sigma);
        est.push(r.parameters[1].value);
        reported.push(r.parameters[1].std_error.unwrap());
    }
    let (_, scatter) = mean_std(&est);
    let (se, _) = mean_std(&reported);
    assert!(
        (0.85..1.15).contains(&(scatter / se)),
        "b: scatter {scatter} vs σ {se}"
    );
}

/// y = a·t + b·(t + δt²): the two columns are nearly the same, so the verdict must say so.
struct Collinear {
    t: Vec<f64>,
    y: Vec<f64>,
    delta: f64,
}

impl ResidualModel for Collinear {
    fn parameter_count(&self) -> usize {
        2
    }
    fn residual_count(&self) -> usize {
        self.t.len()
    }
    fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        for ((o, t), y) in out.iter_mut().zip(&self.t).zip(&self.y) {
            *o = p[0] * t + p[1] * (t + self.delta * t * t) - y;
        }
        Ok(())
    }
}

#[test]
fn constraint_verdict_follows_the_collinearity() {
    let mut noise = Noise::new(7);
    let t: Vec<f64> = (1..=50).map(|i| i as f64 * 0.02).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 3.0 * t + 0.01 * noise.gaussian())
        .collect();
    let p = [
        Parameter::free("a", 1.0, 1.0),
        Parameter::free("b", 1.0, 1.0),
    ];
    let verdict = |delta: f64| {
        let mut m = Collinear {
            t: t.clone(),
            y: y.clone(),
            delta,
        };
        fit(&mut m, &p, None, &FitOptions::default())
            .unwrap()
            .constraint
    };
    let distinct = verdict(3.0);
    assert_eq!(distinct.verdict, Verdict::Correlated, "{distinct:?}");
    let nearly = verdict(1e-4);
    assert_eq!(nearly.verdict, Verdict::PoorlyConstrained, "{nearly:?}");
    assert!(nearly.condition_number > 1e6);
    assert!(nearly.max_abs_correlation > 0.999);
    assert_eq!(
        nearly.most_correlated,
        Some(("a".to_string(), "b".to_string()))
    );
    // One parameter alone is always well constrained.
    let one = [Parameter::free("a", 1.0, 1.0), Parameter::fixed("b", 0.0)];
    let mut m = Collinear {
        t: t.clone(),
        y: y.clone(),
        delta: 1e-4,
    };
    let r = fit(&mut m, &one, None, &FitOptions::default()).unwrap();
    assert_eq!(r.constraint.verdict, Verdict::WellConstrained);
    assert_eq!(r.constraint.condition_number, 1.0);
}

#[test]
fn setup_errors_are_clear() {
    let mut m = Decay::new(1.0, 1.0, 0.0, 0.0, 1);
    let fixed: Vec<Parameter> = ["a", "b", "c"]
        .iter()
        .map(|n| Parameter::fixed(*n, 1.0))
        .collect();
    assert_eq!(
        fit(&mut m, &fixed, None, &FitOptions::default()).unwrap_err(),
        FitError::NoFreeParameters
    );
    let e = fit(&mut m, &decay_params()[..2], None, &FitOptions::default()).unwrap_err();
    assert!(matches!(e, FitError::ParameterCount { .. }), "{e}");
    let mut w = vec![1.0; 80];
    w[3] = -1.0;
    let e = fit(&mut m, &decay_params(), Some(&w), &FitOptions::default()).unwrap_err();
    assert!(e.to_string().contains("weight 3"), "{e}");
    let w = vec![0.0; 80];
    let e = fit(&mut m, &decay_params(), Some(&w), &FitOptions::default()).unwrap_err();
    assert!(matches!(e, FitError::TooFewResiduals { .. }), "{e}");
}
