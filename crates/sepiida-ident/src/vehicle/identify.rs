//! The fit of our vehicle to its experiments, and what the result is worth.
//!
//! [`identify`] sets the start values (the vehicle file's, with two exceptions the data
//! force, see [`StartNote`]), runs the bounded Levenberg–Marquardt fit of [`crate::fit`] on
//! the stacked [`VehicleModel`], and then, at the optimum:
//! - finds the free parameters the data do not see at all (a zero Jacobian column: an end
//!   stop beyond every command, a rate limit faster than every command) and leaves them out
//!   of the covariance;
//! - computes standard errors that hold when the residuals are correlated in time, as the
//!   flight software's filtered pitch is: the sandwich covariance B⁻¹ M B⁻¹ with B = JᵀWJ
//!   and M the Newey–West (1987) estimate of the scores' long-run covariance (Bartlett
//!   weights over a lag window chosen from the residuals' integrated autocorrelation time,
//!   Sokal's automatic window). For independent residuals it equals σ²(JᵀWJ)⁻¹;
//! - for each experiment on its own, the standard error each vehicle parameter would have
//!   from it alone: which experiment constrains which parameter.

use nalgebra::DMatrix;
use sepiida_model::Vehicle;
use thiserror::Error;

use super::experiment::{Channel, ChannelNoise, Experiment, ExperimentError};
use super::model::{Slot, VehicleModel};
use super::params::VehicleParam;
use crate::error::FitError;
use crate::fit::{FitOptions, FitReport, Verdict, fit};
use crate::model::ResidualModel;
use crate::param::Parameter;

/// How to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleFitOptions {
    /// The vehicle parameters to fit; the others keep the vehicle file's values.
    pub free: Vec<VehicleParam>,
    /// The logged channels to fit (those an experiment lacks are skipped for it).
    pub channels: Vec<Channel>,
    /// Noise of each channel (the weights).
    pub noise: ChannelNoise,
    /// Fit each experiment's initial pitch and rate (else: the logged first pitch, rate 0…
    /// as given in the experiment).
    pub fit_initial_state: bool,
    /// Largest integration step (s); each sample interval is cut into equal steps.
    pub max_step_s: f64,
    /// The minimiser's settings.
    pub fit: FitOptions,
}

impl Default for VehicleFitOptions {
    fn default() -> Self {
        Self {
            free: VehicleParam::ALL.to_vec(),
            // Pitch and the mass position feedback: the logged pitch rate is the gyro less
            // the filter's bias estimate, and adds little the pitch does not already carry.
            channels: vec![Channel::Pitch, Channel::MassPosition],
            noise: ChannelNoise::default(),
            fit_initial_state: true,
            // The SITL runner's plant step.
            max_step_s: 0.01,
            fit: FitOptions {
                // Simulations are costly; 1e-8 in the cost is far below what the noise can
                // tell apart.
                ftol: 1e-8,
                xtol: 1e-8,
                gtol: 1e-10,
                patience: 100,
            },
        }
    }
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VehicleIdentError {
    /// An experiment is unusable.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The fit could not be set up or failed at the start or the optimum.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// Nothing to fit.
    #[error("no experiment given")]
    NoExperiments,
    /// A step that makes no sense.
    #[error("integration step {0} s: must be > 0 and finite")]
    BadStep(f64),
}

/// A start value that is not the vehicle file's, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StartNote {
    /// The parameter.
    pub param: VehicleParam,
    /// The vehicle file's value (SI).
    pub file_value: f64,
    /// The start used (SI).
    pub start: f64,
    /// Why.
    pub reason: &'static str,
}

/// One vehicle parameter after the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedVehicleParam {
    /// Which.
    pub param: VehicleParam,
    /// Fitted (or fixed) value (SI).
    pub value: f64,
    /// Start value (SI).
    pub start: f64,
    /// The vehicle file's value (SI).
    pub file_value: f64,
    /// Bounds (SI).
    pub bounds: (f64, f64),
    /// Whether it was fitted.
    pub free: bool,
    /// Standard error robust to correlated residuals (SI); `None` for fixed, unseen, on a
    /// bound, or singular.
    pub std_error: Option<f64>,
    /// Standard error if the residuals were independent, σ²(JᵀWJ)⁻¹ (SI).
    pub std_error_independent: Option<f64>,
    /// Free, but the data do not move the model at all when it changes.
    pub unseen: bool,
    /// Ended on a bound.
    pub at_bound: bool,
}

/// What one experiment alone says about each vehicle parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentConstraint {
    /// The experiment.
    pub label: String,
    /// For each fitted vehicle parameter (in [`VehicleIdentification::parameters`] order of
    /// the free ones): its standard error from this experiment alone with the other
    /// parameters free too (SI), or `None` when the experiment does not see it.
    pub std_error: Vec<(VehicleParam, Option<f64>)>,
    /// RMS residual per channel, in SI units.
    pub rms: Vec<(Channel, f64)>,
    /// Residual samples.
    pub samples: usize,
}

/// Modelled and measured series of one experiment at the optimum, for plots.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSeries {
    /// The experiment.
    pub label: String,
    /// Times (s).
    pub time_s: Vec<f64>,
    /// For each fitted channel: measured and modelled (SI; measured NaN where missing).
    pub channels: Vec<(Channel, Vec<f64>, Vec<f64>)>,
    /// The same channels simulated with the start values.
    pub start: Vec<Vec<f64>>,
}

/// An experiment's fitted initial pitch and rate (SI), with their standard errors (None
/// when fixed or not estimable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedInitialState {
    /// Initial pitch (rad).
    pub pitch_rad: f64,
    /// Its standard error (rad).
    pub pitch_std_error: Option<f64>,
    /// Initial pitch rate (rad/s).
    pub rate_rad_s: f64,
    /// Its standard error (rad/s).
    pub rate_std_error: Option<f64>,
}

/// Everything the fit found.
#[derive(Debug, Clone)]
pub struct VehicleIdentification {
    /// The vehicle parameters, in [`VehicleParam::ALL`] order.
    pub parameters: Vec<FittedVehicleParam>,
    /// Each experiment's fitted initial pitch and rate.
    pub initial: Vec<FittedInitialState>,
    /// Start values that are not the file's.
    pub start_notes: Vec<StartNote>,
    /// The core fit's report (all parameters: the vehicle's, then initial states).
    pub fit: FitReport,
    /// The parameters in the robust covariance (free, seen, not on a bound), by slot.
    pub estimated: Vec<Slot>,
    /// Their correlation matrix (robust covariance).
    pub correlation: Option<DMatrix<f64>>,
    /// Condition number of the column-scaled JᵀWJ of the estimated parameters.
    pub condition_number: f64,
    /// Largest |correlation| and the pair.
    pub max_correlation: (f64, Option<(Slot, Slot)>),
    /// The verdict: the one of the estimated set, or poorly constrained when a free
    /// parameter is not seen at all.
    pub verdict: Verdict,
    /// Lag window of the correlated-residual correction, per experiment (samples).
    pub hac_lags: Vec<usize>,
    /// Per experiment alone.
    pub per_experiment: Vec<ExperimentConstraint>,
    /// The fitted vehicle.
    pub vehicle: Vehicle,
    /// Modelled against measured, per experiment.
    pub series: Vec<ExperimentSeries>,
    /// Residual evaluations (simulations of the whole set) the minimiser made.
    pub evaluations: usize,
}

impl VehicleIdentification {
    /// A vehicle parameter's result.
    pub fn parameter(&self, p: VehicleParam) -> &FittedVehicleParam {
        self.parameters
            .iter()
            .find(|f| f.param == p)
            .expect("every parameter is reported")
    }

    /// Name of a slot, for tables (`r_p3`, `pitch0[2]`, `rate0[2]`; experiments count from 1).
    pub fn slot_name(slot: Slot) -> String {
        match slot {
            Slot::Vehicle(p) => p.name().to_string(),
            Slot::InitialPitch(k) => format!("pitch0[{}]", k + 1),
            Slot::InitialRate(k) => format!("rate0[{}]", k + 1),
        }
    }
}

/// Start values: the vehicle file's, except where the file's value would hide the parameter
/// from the fit's gradient.
fn starts(base: &Vehicle, experiments: &[Experiment], free: &[VehicleParam]) -> Vec<StartNote> {
    let mut notes = Vec::new();
    let scale = VehicleParam::PwmScale.value_in(base);
    if free.contains(&VehicleParam::ServoRate) {
        // A rate limit at or above the fastest commanded rate never acts, so its derivative
        // is zero and the fit could never move it down to a slower true limit.
        let fastest = experiments
            .iter()
            .map(|e| e.fastest_command_rate_m_s(scale))
            .fold(0.0, f64::max);
        let file = base.movable.max_speed_m_s;
        if fastest > 0.0 && file >= 0.95 * fastest {
            notes.push(StartNote {
                param: VehicleParam::ServoRate,
                file_value: file,
                start: 0.9 * fastest,
                reason: "the file's rate limit is no slower than the fastest commanded move, where it would never act; started at 0.9 × that move",
            });
        }
    }
    if free.contains(&VehicleParam::EndStop) {
        // An end stop beyond every target has no effect either: start it at the farthest
        // position the mass was seen at, when that is short of the file's.
        let farthest = experiments
            .iter()
            .filter_map(|e| e.mass_position_m.as_ref())
            .flat_map(|m| m.iter().copied().filter(|x| x.is_finite()))
            .fold(f64::NEG_INFINITY, f64::max);
        let file = base.movable.end_stop_m;
        let (lo, _) = VehicleParam::EndStop.bounds(base);
        if farthest.is_finite() && farthest < file && farthest > lo {
            notes.push(StartNote {
                param: VehicleParam::EndStop,
                file_value: file,
                start: farthest,
                reason: "started at the farthest logged mass position (an end stop beyond every command is invisible to the fit)",
            });
        }
    }
    notes
}

/// Fit `free` vehicle parameters of `base` to `experiments`.
pub fn identify(
    base: &Vehicle,
    experiments: Vec<Experiment>,
    options: &VehicleFitOptions,
) -> Result<VehicleIdentification, VehicleIdentError> {
    if experiments.is_empty() {
        return Err(VehicleIdentError::NoExperiments);
    }
    if !(options.max_step_s.is_finite() && options.max_step_s > 0.0) {
        return Err(VehicleIdentError::BadStep(options.max_step_s));
    }
    for e in &experiments {
        e.validate()?;
    }
    let start_notes = starts(base, &experiments, &options.free);
    let mut model = VehicleModel::new(
        base.clone(),
        experiments,
        &options.channels,
        &options.noise,
        options.max_step_s,
    );
    let params: Vec<Parameter> = model
        .slots()
        .iter()
        .map(|&slot| match slot {
            Slot::Vehicle(p) => {
                let (lo, hi) = p.bounds(base);
                let start = start_notes
                    .iter()
                    .find(|n| n.param == p)
                    .map_or(p.value_in(base), |n| n.start);
                Parameter::free(p.name(), start, p.scale(base))
                    .bounded(lo, hi)
                    .with_free(options.free.contains(&p))
            }
            Slot::InitialPitch(k) => {
                let e = &model.experiments()[k];
                Parameter::free(
                    VehicleIdentification::slot_name(slot),
                    e.initial.pitch_rad,
                    0.01,
                )
                .bounded(-std::f64::consts::PI, std::f64::consts::PI)
                .with_free(options.fit_initial_state)
            }
            Slot::InitialRate(k) => {
                let e = &model.experiments()[k];
                Parameter::free(
                    VehicleIdentification::slot_name(slot),
                    e.initial.pitch_rate_rad_s,
                    0.01,
                )
                .with_free(options.fit_initial_state)
            }
        })
        .collect();
    let weights = model.weights().to_vec();
    let report = fit(&mut model, &params, Some(&weights), &options.fit)?;
    let x = report.values();

    // The Jacobian of the weighted residuals at the optimum, for every free parameter.
    let free: Vec<usize> = (0..params.len()).filter(|&j| params[j].free).collect();
    let steps: Vec<f64> = free
        .iter()
        .map(|&j| {
            let p = &params[j];
            let h = f64::EPSILON.sqrt() * x[j].abs().max(p.scale);
            if x[j] + h > p.upper { -h } else { h }
        })
        .collect();
    let m = model.residual_count();
    let mut r0 = vec![0.0; m];
    model
        .residuals(&x, &mut r0)
        .map_err(FitError::ModelAtOptimum)?;
    let mut jac = DMatrix::zeros(m, free.len());
    model
        .jacobian(&x, &free, &steps, &r0, &mut jac)
        .map_err(FitError::ModelAtOptimum)?;
    let sqrt_w: Vec<f64> = weights.iter().map(|w| w.sqrt()).collect();
    for (i, s) in sqrt_w.iter().enumerate() {
        for k in 0..free.len() {
            jac[(i, k)] *= s;
        }
    }
    let rw: Vec<f64> = r0.iter().zip(&sqrt_w).map(|(r, s)| r * s).collect();
    let used = weights.iter().filter(|&&w| w > 0.0).count();
    let sigma2 = report.cost / (used.saturating_sub(free.len()).max(1)) as f64;

    // Unseen: a change of a parameter's typical size (or value) moves the weighted
    // residuals by less than a thousandth of one noise σ in total.
    let unseen: Vec<bool> = free
        .iter()
        .enumerate()
        .map(|(k, &j)| {
            let norm = jac.column(k).norm();
            norm * x[j].abs().max(params[j].scale) < 1e-3
        })
        .collect();
    let estimated_cols: Vec<usize> = (0..free.len())
        .filter(|&k| !unseen[k] && report.parameters[free[k]].at_bound.is_none())
        .collect();

    let lags = lag_windows(&model, &rw);
    let all_rows: Vec<usize> = (0..model.blocks().len()).collect();
    let whole = sandwich(&model, &jac, &rw, &estimated_cols, &all_rows, &lags, sigma2);

    let slots = model.slots().to_vec();
    let estimated: Vec<Slot> = estimated_cols.iter().map(|&k| slots[free[k]]).collect();
    let mut robust = vec![None; params.len()];
    let mut independent = vec![None; params.len()];
    let (mut condition_number, mut correlation, mut max_corr) = (f64::INFINITY, None, (0.0, None));
    if let Some(c) = &whole {
        condition_number = c.condition_number;
        for (a, &k) in estimated_cols.iter().enumerate() {
            robust[free[k]] = Some(c.robust[(a, a)].sqrt());
            independent[free[k]] = Some(c.independent[(a, a)].sqrt());
        }
        let p = estimated_cols.len();
        let corr = DMatrix::from_fn(p, p, |a, b| {
            c.robust[(a, b)] / (c.robust[(a, a)] * c.robust[(b, b)]).sqrt()
        });
        for a in 0..p {
            for b in (a + 1)..p {
                if corr[(a, b)].abs() > max_corr.0 {
                    max_corr = (corr[(a, b)].abs(), Some((estimated[a], estimated[b])));
                }
            }
        }
        correlation = Some(corr);
    }
    let verdict = if unseen.iter().any(|&u| u) || whole.is_none() {
        Verdict::PoorlyConstrained
    } else {
        Verdict::from_numbers(condition_number, max_corr.0)
    };

    // Each experiment alone: its own rows, the vehicle parameters it sees and its own
    // initial state.
    let mut per_experiment = Vec::new();
    for (e_idx, block) in model.blocks().iter().enumerate() {
        let rows = block.start..block.start + block.channels.len() * block.len;
        let cols: Vec<usize> = estimated_cols
            .iter()
            .copied()
            .filter(|&k| {
                let seen = jac.column(k).rows_range(rows.clone()).norm()
                    * x[free[k]].abs().max(params[free[k]].scale)
                    >= 1e-3;
                seen && match slots[free[k]] {
                    Slot::Vehicle(_) => true,
                    Slot::InitialPitch(j) | Slot::InitialRate(j) => j == e_idx,
                }
            })
            .collect();
        let c = sandwich(&model, &jac, &rw, &cols, &[e_idx], &lags, sigma2);
        let std_error = estimated_cols
            .iter()
            .filter_map(|&k| match slots[free[k]] {
                Slot::Vehicle(p) => Some((
                    p,
                    cols.iter().position(|&c2| c2 == k).and_then(|a| {
                        c.as_ref()
                            .map(|c| c.robust[(a, a)].sqrt())
                            .filter(|s| s.is_finite())
                    }),
                )),
                _ => None,
            })
            .collect();
        let rms = block
            .channels
            .iter()
            .enumerate()
            .map(|(ci, &ch)| {
                let start = block.start + ci * block.len;
                let (mut n, mut s) = (0usize, 0.0);
                for i in start..start + block.len {
                    if weights[i] > 0.0 {
                        n += 1;
                        s += r0[i] * r0[i];
                    }
                }
                (
                    ch,
                    if n > 0 {
                        (s / n as f64).sqrt()
                    } else {
                        f64::NAN
                    },
                )
            })
            .collect();
        per_experiment.push(ExperimentConstraint {
            label: model.experiments()[e_idx].label.clone(),
            std_error,
            rms,
            samples: block.len,
        });
    }

    let start_values: Vec<f64> = params.iter().map(|p| p.value).collect();
    let mut series = Vec::new();
    for (k, block) in model.blocks().iter().enumerate() {
        let e = &model.experiments()[k];
        let fitted = model.simulate(k, &x).map_err(FitError::ModelAtOptimum)?;
        // The start may be the point where the fit had to begin far off; a failed start
        // simulation would have stopped the fit already.
        let start = model
            .simulate(k, &start_values)
            .map_err(FitError::ModelAtStart)?;
        series.push(ExperimentSeries {
            label: e.label.clone(),
            time_s: e.time_s.clone(),
            channels: block
                .channels
                .iter()
                .zip(fitted)
                .map(|(&c, m)| {
                    (
                        c,
                        e.channel(c)
                            .expect("only logged channels are used")
                            .to_vec(),
                        m,
                    )
                })
                .collect(),
            start,
        });
    }

    let parameters = VehicleParam::ALL
        .iter()
        .enumerate()
        .map(|(j, &p)| {
            let k = free.iter().position(|&f| f == j);
            FittedVehicleParam {
                param: p,
                value: x[j],
                start: params[j].value,
                file_value: p.value_in(base),
                bounds: (params[j].lower, params[j].upper),
                free: params[j].free,
                std_error: robust[j],
                std_error_independent: independent[j],
                unseen: k.is_some_and(|k| unseen[k]),
                at_bound: report.parameters[j].at_bound.is_some(),
            }
        })
        .collect();
    let initial = (0..model.experiments().len())
        .map(|k| {
            let jp = VehicleParam::ALL.len() + 2 * k;
            FittedInitialState {
                pitch_rad: x[jp],
                pitch_std_error: robust[jp],
                rate_rad_s: x[jp + 1],
                rate_std_error: robust[jp + 1],
            }
        })
        .collect();
    Ok(VehicleIdentification {
        parameters,
        initial,
        start_notes,
        vehicle: model.vehicle_for(&x),
        evaluations: report.evaluations,
        fit: report,
        estimated,
        correlation,
        condition_number,
        max_correlation: max_corr,
        verdict,
        hac_lags: lags,
        per_experiment,
        series,
    })
}

/// The lag window of each experiment: four integrated autocorrelation times of its most
/// correlated channel (Sokal's window: sum ρ(l) up to the first M ≥ 5 τ(M)), at least 0
/// and at most a fifth of the samples.
fn lag_windows(model: &VehicleModel, rw: &[f64]) -> Vec<usize> {
    model
        .blocks()
        .iter()
        .map(|b| {
            let mut worst = 1.0_f64;
            for c in 0..b.channels.len() {
                let s = &rw[b.start + c * b.len..b.start + (c + 1) * b.len];
                worst = worst.max(integrated_autocorrelation(s));
            }
            ((4.0 * worst).ceil() as usize).min(b.len / 5)
        })
        .collect()
}

/// τ_int = 1 + 2 Σ ρ(l), summed to Sokal's automatic window.
fn integrated_autocorrelation(s: &[f64]) -> f64 {
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    let var: f64 = s.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
    if var <= 0.0 {
        return 1.0;
    }
    let mut tau = 1.0;
    for l in 1..n / 5 {
        let c: f64 = (0..n - l)
            .map(|i| (s[i] - mean) * (s[i + l] - mean))
            .sum::<f64>();
        tau += 2.0 * c / var;
        if (l as f64) >= 5.0 * tau {
            break;
        }
    }
    tau.max(1.0)
}

/// Covariances of the parameters in `cols` (columns of `jac`) from the rows of `blocks`.
struct Covariances {
    robust: DMatrix<f64>,
    independent: DMatrix<f64>,
    condition_number: f64,
}

/// B⁻¹ M B⁻¹ (robust) and σ² B⁻¹ (independent), B = JᵀWJ over the given blocks' rows;
/// None when B is singular.
fn sandwich(
    model: &VehicleModel,
    jac: &DMatrix<f64>,
    rw: &[f64],
    cols: &[usize],
    blocks: &[usize],
    lags: &[usize],
    sigma2: f64,
) -> Option<Covariances> {
    let p = cols.len();
    if p == 0 {
        return None;
    }
    let mut bread = DMatrix::<f64>::zeros(p, p);
    let mut meat = DMatrix::<f64>::zeros(p, p);
    let mut n_used = 0usize;
    for &k in blocks {
        let b = &model.blocks()[k];
        // Score of each sample time: the sum over its channels of J_iᵀ r_i.
        let mut scores = DMatrix::<f64>::zeros(p, b.len);
        for c in 0..b.channels.len() {
            for i in 0..b.len {
                let row = b.start + c * b.len + i;
                if model.weights()[row] == 0.0 {
                    continue;
                }
                n_used += 1;
                for (a, &ca) in cols.iter().enumerate() {
                    scores[(a, i)] += jac[(row, ca)] * rw[row];
                    for (bb, &cb) in cols.iter().enumerate() {
                        bread[(a, bb)] += jac[(row, ca)] * jac[(row, cb)];
                    }
                }
            }
        }
        // Bartlett-weighted long-run covariance Σ_{|l|≤L} (1 − |l|/(L+1)) Σ_i s_i s_{i+l}ᵀ,
        // computed as (1/(L+1)) Σ_t W_t W_tᵀ over the sums W_t of L+1 consecutive scores
        // (every window that overlaps the samples): the same number in O(n p²), not
        // O(n L p²).
        let lag = lags[k];
        let mut window = nalgebra::DVector::<f64>::zeros(p);
        let n = b.len as isize;
        let l = lag as isize;
        for t in -l..n {
            // Window [t, t + L]: add the score entering, drop the one leaving.
            let enter = t + l;
            if enter < n {
                window += scores.column(enter as usize);
            }
            if t > 0 {
                window -= scores.column((t - 1) as usize);
            }
            meat += &window * window.transpose() / (lag as f64 + 1.0);
        }
    }
    let diag: Vec<f64> = (0..p).map(|a| bread[(a, a)]).collect();
    if diag.iter().any(|&d| !(d > 0.0 && d.is_finite())) {
        return None;
    }
    let scaled = DMatrix::from_fn(p, p, |a, b| bread[(a, b)] / (diag[a] * diag[b]).sqrt());
    let eig = scaled.clone().symmetric_eigen();
    let (lo, hi) = eig
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &l| {
            (lo.min(l), hi.max(l))
        });
    if lo.is_nan() || lo <= hi * 1e-14 {
        return None;
    }
    let inv_scaled = scaled.try_inverse()?;
    let inv = DMatrix::from_fn(p, p, |a, b| inv_scaled[(a, b)] / (diag[a] * diag[b]).sqrt());
    let dof_factor = n_used as f64 / (n_used.saturating_sub(p).max(1)) as f64;
    let robust = &inv * meat * &inv * dof_factor;
    Some(Covariances {
        independent: &inv * sigma2,
        robust,
        condition_number: hi / lo,
    })
}
