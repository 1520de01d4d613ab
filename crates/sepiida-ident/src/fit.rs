//! Bounded, weighted nonlinear least squares with Levenberg–Marquardt, and the uncertainty
//! report at the optimum.
//!
//! The cost is S(x) = Σᵢ wᵢ rᵢ(x)² over the residuals of a [`ResidualModel`], with optional
//! weights wᵢ ≥ 0 (default 1). The minimiser is the `levenberg-marquardt` crate (a port of
//! MINPACK's `lmder`: trust region, pivoted QR, column scaling), run on the internal
//! variables of [`crate::param`], so every evaluated parameter vector respects the bounds.
//!
//! At the optimum, with J the Jacobian of the weighted residuals √wᵢ rᵢ with respect to
//! the free parameters that are not on a bound, n the number of residuals with wᵢ > 0 and p
//! the number of those parameters:
//! - σ² = S / (n − p) (the residual variance per unit weight);
//! - Cov = σ² (JᵀJ)⁻¹, standard errors √Cov_jj, correlations Cov_jk / (σ_j σ_k);
//! - the condition number of the column-scaled JᵀJ (D^-½ JᵀJ D^-½, D = diag JᵀJ), which does
//!   not depend on the parameters' units, and the largest |correlation|.
//!
//! A parameter that ends on a bound is reported as such and left out of the covariance (as
//! if fixed there): its standard error is not defined by the local curvature.

use std::cell::RefCell;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use crate::error::{FitError, ModelError};
use crate::model::ResidualModel;
use crate::param::{Parameter, Transform};

/// Settings of the minimiser.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Relative reduction of the cost below which the fit stops.
    pub ftol: f64,
    /// Relative change of the (internal) parameters below which the fit stops.
    pub xtol: f64,
    /// Orthogonality of residuals and Jacobian columns below which the fit stops.
    pub gtol: f64,
    /// Most residual evaluations, as a multiple of (free parameters + 1).
    pub patience: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            ftol: 1e-10,
            xtol: 1e-10,
            gtol: 1e-12,
            patience: 200,
        }
    }
}

/// Which bound a fitted parameter ended on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundSide {
    /// The lower bound.
    Lower,
    /// The upper bound.
    Upper,
}

/// One parameter after the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedParameter {
    /// The parameter as given (start value, bounds, free or fixed).
    pub spec: Parameter,
    /// Fitted value (the given value for a fixed parameter).
    pub value: f64,
    /// Standard error; `None` for fixed parameters, parameters on a bound, and when JᵀJ is
    /// singular.
    pub std_error: Option<f64>,
    /// The bound it ended on, if any.
    pub at_bound: Option<BoundSide>,
}

/// How well the data constrain the free parameters, in one verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Condition number ≤ 10³ and every |correlation| ≤ 0.95.
    WellConstrained,
    /// Condition number ≤ 10⁶ and every |correlation| ≤ 0.999: values usable, but some move
    /// together; their standard errors are large along the correlated direction.
    Correlated,
    /// Worse: the data cannot tell some parameters (or combinations) apart; fix one of them.
    PoorlyConstrained,
}

impl Verdict {
    /// The verdict in plain words, for tables and summaries.
    pub fn describe(self) -> &'static str {
        match self {
            Verdict::WellConstrained => {
                "well constrained: each free parameter is pinned down by the data on its own"
            }
            Verdict::Correlated => {
                "constrained but correlated: the values are usable, but some trade off against each other (see the correlation matrix)"
            }
            Verdict::PoorlyConstrained => {
                "poorly constrained: the data cannot separate some parameters; fix one of the most correlated pair or add data that excites it"
            }
        }
    }

    /// From the two numbers.
    pub fn from_numbers(condition_number: f64, max_abs_correlation: f64) -> Self {
        if !condition_number.is_finite() {
            Verdict::PoorlyConstrained
        } else if condition_number <= 1e3 && max_abs_correlation <= 0.95 {
            Verdict::WellConstrained
        } else if condition_number <= 1e6 && max_abs_correlation <= 0.999 {
            Verdict::Correlated
        } else {
            Verdict::PoorlyConstrained
        }
    }
}

/// The "how well constrained" report.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// Condition number of the column-scaled JᵀJ (∞ when singular; 1 for one parameter).
    pub condition_number: f64,
    /// Largest |correlation| between two free parameters (0 for one parameter).
    pub max_abs_correlation: f64,
    /// The pair with that correlation, by name.
    pub most_correlated: Option<(String, String)>,
    /// The verdict.
    pub verdict: Verdict,
}

/// Why the minimiser stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Termination {
    /// A convergence test passed.
    Converged,
    /// The evaluation budget ran out before convergence.
    MaxEvaluations,
    /// The minimiser stopped for another reason (model failure, numerical trouble).
    Failed(String),
}

/// Everything the fit found.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Every parameter, in the given order.
    pub parameters: Vec<FittedParameter>,
    /// Indices (into `parameters`) of the parameters in the covariance: free, not on a bound.
    pub estimated: Vec<usize>,
    /// Covariance of the estimated parameters (σ² (JᵀJ)⁻¹); `None` when JᵀJ is singular.
    pub covariance: Option<DMatrix<f64>>,
    /// Correlation matrix of the estimated parameters; `None` when JᵀJ is singular.
    pub correlation: Option<DMatrix<f64>>,
    /// The constraint report.
    pub constraint: Constraint,
    /// Unweighted residuals at the optimum.
    pub residuals: Vec<f64>,
    /// Weighted cost Σ wᵢ rᵢ² at the optimum.
    pub cost: f64,
    /// σ = √(cost / (n − p)).
    pub sigma: f64,
    /// Residuals with non-zero weight (n).
    pub used_residuals: usize,
    /// Degrees of freedom n − p.
    pub degrees_of_freedom: usize,
    /// Residual evaluations the minimiser made.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

impl FitReport {
    /// The fitted parameter vector (all parameters, in order).
    pub fn values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// A fitted parameter by name.
    pub fn parameter(&self, name: &str) -> Option<&FittedParameter> {
        self.parameters.iter().find(|p| p.spec.name == name)
    }
}

/// Fits the free parameters of `model`, starting from the given values.
pub fn fit<M: ResidualModel>(
    model: &mut M,
    parameters: &[Parameter],
    weights: Option<&[f64]>,
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    if parameters.len() != model.parameter_count() {
        return Err(FitError::ParameterCount {
            expected: model.parameter_count(),
            given: parameters.len(),
        });
    }
    for p in parameters {
        p.validate()?;
    }
    let free: Vec<usize> = (0..parameters.len())
        .filter(|&j| parameters[j].free)
        .collect();
    if free.is_empty() {
        return Err(FitError::NoFreeParameters);
    }
    let m = model.residual_count();
    let sqrt_w = match weights {
        Some(w) => {
            if w.len() != m {
                return Err(FitError::WeightCount {
                    weights: w.len(),
                    residuals: m,
                });
            }
            let mut s = Vec::with_capacity(m);
            for (index, &value) in w.iter().enumerate() {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(FitError::BadWeight { index, value });
                }
                s.push(value.sqrt());
            }
            s
        }
        None => vec![1.0; m],
    };
    let used = sqrt_w.iter().filter(|&&s| s > 0.0).count();
    if used <= free.len() {
        return Err(FitError::TooFewResiduals {
            residuals: used,
            free: free.len(),
        });
    }

    let transforms: Vec<Transform> = free.iter().map(|&j| parameters[j].transform()).collect();
    let u0: Vec<f64> = free
        .iter()
        .zip(&transforms)
        .map(|(&j, t)| t.to_internal(parameters[j].value))
        .collect();
    let mut x = parameters.iter().map(|p| p.value).collect::<Vec<_>>();
    for (k, &j) in free.iter().enumerate() {
        x[j] = transforms[k].to_external(u0[k]);
    }
    let mut r0 = vec![0.0; m];
    model
        .residuals(&x, &mut r0)
        .map_err(FitError::ModelAtStart)?;
    if let Some(i) = r0.iter().position(|r| !r.is_finite()) {
        return Err(FitError::ModelAtStart(ModelError::new(format!(
            "residual {i} is {} at the start values",
            r0[i]
        ))));
    }

    let problem = Problem {
        inner: RefCell::new(Inner {
            model,
            x,
            r: r0,
            at: Vec::new(),
            jac: DMatrix::zeros(m, free.len()),
            steps: vec![0.0; free.len()],
            failure: None,
        }),
        parameters,
        free: &free,
        transforms: &transforms,
        sqrt_w: &sqrt_w,
        u: DVector::from_vec(u0),
    };
    let lm = LevenbergMarquardt::new()
        .with_ftol(options.ftol)
        .with_xtol(options.xtol)
        .with_gtol(options.gtol)
        .with_patience(options.patience);
    let (problem, report) = lm.minimize(problem);
    let failure = problem.inner.borrow().failure.clone();
    let termination = match report.termination {
        TerminationReason::Converged { .. }
        | TerminationReason::Orthogonal
        | TerminationReason::ResidualsZero => Termination::Converged,
        TerminationReason::LostPatience => Termination::MaxEvaluations,
        other => Termination::Failed(match failure {
            Some(e) => format!("{other:?}: {e}"),
            None => format!("{other:?}"),
        }),
    };

    // The final parameters, snapped onto a bound when they ended (within tolerance) on it.
    let u = problem.u.clone();
    let Problem { inner, .. } = problem;
    let Inner { model, .. } = inner.into_inner();
    let mut x: Vec<f64> = parameters.iter().map(|p| p.value).collect();
    let mut at_bound = vec![None; parameters.len()];
    for (k, &j) in free.iter().enumerate() {
        let p = &parameters[j];
        let mut v = transforms[k].to_external(u[k]);
        let tol = p.bound_tolerance();
        if p.lower.is_finite() && v - p.lower <= tol {
            v = p.lower;
            at_bound[j] = Some(BoundSide::Lower);
        } else if p.upper.is_finite() && p.upper - v <= tol {
            v = p.upper;
            at_bound[j] = Some(BoundSide::Upper);
        }
        x[j] = v;
    }
    let evaluations = report.number_of_evaluations;
    let mut out = uncertainty_at(model, parameters, &x, &at_bound, &sqrt_w)?;
    out.evaluations = evaluations;
    out.termination = termination;
    Ok(out)
}

/// The uncertainty report of a given parameter vector (normally an optimum): residuals,
/// A matrix's entries row by row (nalgebra keeps them column by column), for readers that
/// expect C order, such as numpy.
pub fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// σ, covariance, correlations and the constraint verdict. `at_bound` marks the free
/// parameters held on a bound (left out of the covariance); `sqrt_w` are the square roots of
/// the weights.
pub fn uncertainty_at<M: ResidualModel>(
    model: &mut M,
    parameters: &[Parameter],
    x: &[f64],
    at_bound: &[Option<BoundSide>],
    sqrt_w: &[f64],
) -> Result<FitReport, FitError> {
    let m = model.residual_count();
    let mut r = vec![0.0; m];
    model
        .residuals(x, &mut r)
        .map_err(FitError::ModelAtOptimum)?;
    let estimated: Vec<usize> = (0..parameters.len())
        .filter(|&j| parameters[j].free && at_bound[j].is_none())
        .collect();
    let used = sqrt_w.iter().filter(|&&s| s > 0.0).count();
    let cost: f64 = r.iter().zip(sqrt_w).map(|(r, s)| (r * s).powi(2)).sum();
    let p = estimated.len();
    let dof = used.saturating_sub(p);
    let sigma2 = if dof > 0 { cost / dof as f64 } else { f64::NAN };

    let mut std_error = vec![None; parameters.len()];
    let mut covariance = None;
    let mut correlation = None;
    let mut constraint = Constraint {
        condition_number: 1.0,
        max_abs_correlation: 0.0,
        most_correlated: None,
        verdict: Verdict::WellConstrained,
    };
    if p > 0 {
        let steps: Vec<f64> = estimated
            .iter()
            .map(|&j| step_for(&parameters[j], x[j]))
            .collect();
        let mut jac = DMatrix::zeros(m, p);
        model
            .jacobian(x, &estimated, &steps, &r, &mut jac)
            .map_err(FitError::ModelAtOptimum)?;
        for (i, &s) in sqrt_w.iter().enumerate() {
            for k in 0..p {
                jac[(i, k)] *= s;
            }
        }
        let jtj = jac.transpose() * &jac;
        let diag: Vec<f64> = (0..p).map(|k| jtj[(k, k)]).collect();
        let scaled = DMatrix::from_fn(p, p, |a, b| jtj[(a, b)] / (diag[a] * diag[b]).sqrt());
        let eig = scaled.clone().symmetric_eigen();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
        for &l in eig.eigenvalues.iter() {
            lo = lo.min(l);
            hi = hi.max(l);
        }
        // NaN counts as singular too, hence the positive tests.
        let positive = diag.iter().all(|&d| d > 0.0 && d.is_finite());
        let singular = !positive || lo.is_nan() || lo <= hi * 1e-14;
        constraint.condition_number = if singular { f64::INFINITY } else { hi / lo };
        if !singular {
            // Invert the scaled matrix (better conditioned than JᵀJ itself), then unscale.
            if let Some(inv) = scaled.try_inverse() {
                let cov = DMatrix::from_fn(p, p, |a, b| {
                    sigma2 * inv[(a, b)] / (diag[a] * diag[b]).sqrt()
                });
                let corr = DMatrix::from_fn(p, p, |a, b| {
                    cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt()
                });
                for (k, &j) in estimated.iter().enumerate() {
                    std_error[j] = Some(cov[(k, k)].sqrt());
                }
                for a in 0..p {
                    for b in (a + 1)..p {
                        let c = corr[(a, b)].abs();
                        if c > constraint.max_abs_correlation {
                            constraint.max_abs_correlation = c;
                            constraint.most_correlated = Some((
                                parameters[estimated[a]].name.clone(),
                                parameters[estimated[b]].name.clone(),
                            ));
                        }
                    }
                }
                covariance = Some(cov);
                correlation = Some(corr);
            } else {
                constraint.condition_number = f64::INFINITY;
            }
        }
        constraint.verdict =
            Verdict::from_numbers(constraint.condition_number, constraint.max_abs_correlation);
    }
    let fitted = parameters
        .iter()
        .enumerate()
        .map(|(j, spec)| FittedParameter {
            spec: spec.clone(),
            value: x[j],
            std_error: std_error[j],
            at_bound: at_bound[j],
        })
        .collect();
    Ok(FitReport {
        parameters: fitted,
        estimated,
        covariance,
        correlation,
        constraint,
        residuals: r,
        cost,
        sigma: sigma2.sqrt(),
        used_residuals: used,
        degrees_of_freedom: dof,
        evaluations: 0,
        termination: Termination::Converged,
    })
}

/// Finite-difference step for parameter `p` at `x`: √ε times its size, pointing away from a
/// bound that is closer than the step.
fn step_for(p: &Parameter, x: f64) -> f64 {
    let h = f64::EPSILON.sqrt() * x.abs().max(p.scale);
    if x + h > p.upper { -h } else { h }
}

/// The model and its scratch space, behind a `RefCell` because the crate's trait asks for
/// residuals and Jacobians through `&self`.
struct Inner<'a, M> {
    model: &'a mut M,
    x: Vec<f64>,
    r: Vec<f64>,
    /// The parameters `r` belongs to (empty when none).
    at: Vec<f64>,
    jac: DMatrix<f64>,
    steps: Vec<f64>,
    failure: Option<ModelError>,
}

struct Problem<'a, M> {
    inner: RefCell<Inner<'a, M>>,
    parameters: &'a [Parameter],
    free: &'a [usize],
    transforms: &'a [Transform],
    sqrt_w: &'a [f64],
    u: DVector<f64>,
}

impl<M: ResidualModel> Problem<'_, M> {
    /// Writes the external parameter vector of the internal `u` into `inner.x`.
    fn external(&self, inner: &mut Inner<'_, M>) {
        for (k, &j) in self.free.iter().enumerate() {
            inner.x[j] = self.transforms[k].to_external(self.u[k]);
        }
    }
}

impl<M: ResidualModel> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, M> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let mut guard = self.inner.borrow_mut();
        let inner = &mut *guard;
        self.external(inner);
        let Inner {
            model,
            x,
            r,
            at,
            failure,
            ..
        } = inner;
        match model.residuals(x, r) {
            Ok(()) => Some({
                at.clone_from(x);
                DVector::from_iterator(r.len(), r.iter().zip(self.sqrt_w).map(|(r, s)| r * s))
            }),
            Err(e) => {
                at.clear();
                *failure = Some(e);
                None
            }
        }
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut guard = self.inner.borrow_mut();
        let inner = &mut *guard;
        self.external(inner);
        let Inner {
            model,
            x,
            r,
            at,
            jac,
            steps,
            failure,
        } = inner;
        for (k, &j) in self.free.iter().enumerate() {
            steps[k] = step_for(&self.parameters[j], x[j]);
        }
        // The crate asks for the Jacobian where it last computed residuals; those are reused
        // when the point is the same (checked, since the crate does not promise it).
        let result = if *at == *x {
            Ok(())
        } else {
            model.residuals(x, r)
        }
        .and_then(|()| model.jacobian(x, self.free, steps, r, jac));
        if let Err(e) = result {
            *failure = Some(e);
            return None;
        }
        let mut out = jac.clone();
        for k in 0..self.free.len() {
            let d = self.transforms[k].derivative(self.u[k]);
            let mut col = out.column_mut(k);
            for (i, &s) in self.sqrt_w.iter().enumerate() {
                col[i] *= d * s;
            }
        }
        Some(out)
    }
}
