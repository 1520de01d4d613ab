//! System identification for Sepiida: fit model parameters to logged time series.
//!
//! No I/O in the models and fits: they take numbers and return numbers. The one exception is
//! [`glider::files`], which reads Slocum and Seaglider dives into series for the `sepiida
//! ident glider` command and the Python package; the command prints the tables and writes
//! the plots.
//!
//! - [`mod@fit`]: bounded, weighted Levenberg–Marquardt over any [`ResidualModel`], and the
//!   uncertainty report at the optimum: standard errors σ²(JᵀJ)⁻¹, the correlation matrix,
//!   the condition number of the scaled JᵀJ and a plain-words [`Verdict`].
//! - [`param`]: parameters (free or fixed, bounds, typical size) and the bound transforms.
//! - [`model`]: the [`ResidualModel`] trait a model implements (a glider flight model, a
//!   simulator run against a flight log, a test problem), with a forward-difference
//!   Jacobian by default.
//!
//! ```
//! use sepiida_ident::{fit, FitOptions, ModelError, Parameter, ResidualModel};
//!
//! /// y = a·exp(−b·t), sampled without noise.
//! struct Decay { t: Vec<f64>, y: Vec<f64> }
//! impl ResidualModel for Decay {
//!     fn parameter_count(&self) -> usize { 2 }
//!     fn residual_count(&self) -> usize { self.t.len() }
//!     fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
//!         for ((o, t), y) in out.iter_mut().zip(&self.t).zip(&self.y) {
//!             *o = p[0] * (-p[1] * t).exp() - y;
//!         }
//!         Ok(())
//!     }
//! }
//! let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
//! let y = t.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
//! let mut model = Decay { t, y };
//! let params = [
//!     Parameter::free("a", 1.0, 1.0),
//!     Parameter::free("b", 0.2, 1.0).bounded(0.0, 5.0),
//! ];
//! let report = fit(&mut model, &params, None, &FitOptions::default())?;
//! assert!((report.parameters[0].value - 2.0).abs() < 1e-6);
//! assert!((report.parameters[1].value - 0.7).abs() < 1e-6);
//! # Ok::<(), sepiida_ident::FitError>(())
//! ```

#![warn(missing_docs)]

pub mod error;
pub mod fit;
pub mod glider;
pub mod model;
pub mod param;
pub mod vehicle;

pub use error::{FitError, ModelError, SettingError};
pub use fit::{
    BoundSide, Constraint, FitOptions, FitReport, FittedParameter, Termination, Verdict, fit,
    row_major, uncertainty_at,
};
pub use model::{ResidualModel, forward_difference_jacobian};
pub use param::Parameter;
