//! Errors of the fit and of the models.

use sepiida_model::validate::Invalid;
use thiserror::Error;

/// A model could not produce its residuals (or Jacobian) for a parameter vector.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{0}")]
pub struct ModelError(pub String);

impl ModelError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}

/// A fit that cannot be set up or started.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    /// A parameter's numbers are inconsistent.
    #[error("parameter `{name}`: {why}")]
    BadParameter {
        /// The parameter's name.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// The parameter list does not match the model.
    #[error("the model takes {expected} parameters, {given} were given")]
    ParameterCount {
        /// Parameters the model takes.
        expected: usize,
        /// Parameters given.
        given: usize,
    },
    /// Nothing to fit.
    #[error("no free parameter: free at least one (the fit has nothing to adjust)")]
    NoFreeParameters,
    /// Fewer usable residuals than free parameters.
    #[error(
        "{residuals} residual(s) with non-zero weight for {free} free parameter(s): need more residuals than free parameters (widen the data selection or fix parameters)"
    )]
    TooFewResiduals {
        /// Residuals with non-zero weight.
        residuals: usize,
        /// Free parameters.
        free: usize,
    },
    /// The weight vector does not match the residuals.
    #[error("{weights} weights for {residuals} residuals")]
    WeightCount {
        /// Weights given.
        weights: usize,
        /// Residuals of the model.
        residuals: usize,
    },
    /// A weight is negative or not finite.
    #[error("weight {index} is {value}: weights must be finite and ≥ 0")]
    BadWeight {
        /// Index of the weight.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The model failed at the start values.
    #[error("the model fails at the start values: {0}")]
    ModelAtStart(ModelError),
    /// The model failed at the optimum (when computing the uncertainty).
    #[error("the model fails at the fitted values: {0}")]
    ModelAtOptimum(ModelError),
}

/// An error and its causes in one line, `error: cause: cause…`, as a chain of causes reads
/// on a command line.
pub(crate) fn causes(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        message.push_str(": ");
        message.push_str(&c.to_string());
        cause = c.source();
    }
    message
}

/// A setting that is out of range or names an unknown thing, in the one form of an invalid
/// input (`sepiida_model::validate`): its key is the setting's name (the command line's
/// option without its `--` and with `_` for `-`; the Python keyword), which the command line
/// renames to its option.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(transparent)]
pub struct SettingError(pub Invalid);

impl SettingError {
    /// The setting's name, the key of the [`Invalid`].
    pub fn setting(&self) -> &str {
        &self.0.key
    }
}

impl From<Invalid> for SettingError {
    fn from(e: Invalid) -> Self {
        SettingError(e)
    }
}
