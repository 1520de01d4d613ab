//! The one thing a model must do for the fit: turn a parameter vector into residuals.
//!
//! A glider flight model, a simulator run of our own vehicle against its flight log, or a
//! synthetic test problem all implement [`ResidualModel`]. The fit hands the model the
//! *whole* parameter vector (free and fixed, in the order of the parameter list), so a model
//! never needs to know which parameters are being fitted; it only asks for the Jacobian
//! columns of the free ones.

use nalgebra::DMatrix;

use crate::error::ModelError;

/// A model that produces residuals (model − measurement, in the measurement's unit) from a
/// parameter vector.
///
/// Residual `i` must mean the same sample for every parameter vector (a fixed data
/// selection): the fit compares sums of squares across calls. Weights are applied by the
/// fit, not by the model.
pub trait ResidualModel {
    /// Number of parameters the model takes.
    fn parameter_count(&self) -> usize;

    /// Number of residuals it produces.
    fn residual_count(&self) -> usize;

    /// Residuals for `params` (length [`parameter_count`](Self::parameter_count)) into `out`
    /// (length [`residual_count`](Self::residual_count)).
    fn residuals(&mut self, params: &[f64], out: &mut [f64]) -> Result<(), ModelError>;

    /// Jacobian columns ∂r/∂x_j for the parameters `columns` into `out`
    /// (`residual_count × columns.len()`), given the residuals `r0` at `params`.
    ///
    /// `steps[k]` is a suitable finite-difference step for parameter `columns[k]` (the fit
    /// chooses it from the parameter's value and typical size, pointing away from a near
    /// bound). The default is forward differences; a model with analytic or forward-mode
    /// sensitivities overrides this.
    fn jacobian(
        &mut self,
        params: &[f64],
        columns: &[usize],
        steps: &[f64],
        r0: &[f64],
        out: &mut DMatrix<f64>,
    ) -> Result<(), ModelError> {
        forward_difference_jacobian(self, params, columns, steps, r0, out)
    }
}

/// Forward-difference Jacobian of any model: one extra evaluation per column.
pub fn forward_difference_jacobian<M: ResidualModel + ?Sized>(
    model: &mut M,
    params: &[f64],
    columns: &[usize],
    steps: &[f64],
    r0: &[f64],
    out: &mut DMatrix<f64>,
) -> Result<(), ModelError> {
    let m = r0.len();
    let mut x = params.to_vec();
    let mut r = vec![0.0; m];
    for (k, (&j, &h)) in columns.iter().zip(steps).enumerate() {
        x[j] = params[j] + h;
        // The step actually taken, after rounding of x + h.
        let taken = x[j] - params[j];
        model.residuals(&x, &mut r)?;
        x[j] = params[j];
        let mut col = out.column_mut(k);
        for i in 0..m {
            col[i] = (r[i] - r0[i]) / taken;
        }
    }
    Ok(())
}
