//! Glider flight models fitted to dives: the job of Merckelbach's `gliderflight` (Slocum)
//! and of the Seaglider basestation's flight-model regression.
//!
//! The measurement is the vertical velocity from the pressure record,
//! w_meas = −(dP/dt) / (ρ0 g) (central differences), positive up. The models predict the
//! glider's vertical velocity through the water from pitch θ, buoyancy change ΔV and in-situ
//! density ρ; the fit minimises Σ (w_model − w_meas)² over the selected samples (the
//! residual's negative is the vertical water velocity estimate).
//!
//! Buoyancy (both families, the basestation's volume law):
//!   V = (V0 + ΔV) · exp(−ε p + a (T − T_ref)),   F_B = g (ρ V − m)  (up positive).
//!
//! - [`ModelKind::Steady`]: every sample in steady glide: α from the drag/lift
//!   balance at the sample's pitch, U from the drag balance.
//! - [`ModelKind::Dynamic`]: the planar equations of motion with added mass k1·m along the
//!   body axis and k2·m across it, in Earth-frame velocities (u, w), integrated with RK4 over
//!   the whole series (inputs linear between samples), starting from the steady glide at the
//!   first sample; at the surface the velocity relaxes to zero.
//!
//! [`fit_glider`] runs a whole fit from the user's [`GliderFitSettings`], as the command line
//! and the Python package do; [`files`] reads Slocum and Seaglider files into series (the
//! crate's only I/O).

#![allow(clippy::too_many_arguments)]

pub mod depth_bins;
pub mod files;
mod hydro;
pub mod model;
pub mod params;
pub mod series;
pub mod workflow;

pub use crate::error::SettingError;
pub use model::{GliderConfig, GliderModel, ModelKind, Prediction, Selection, Stats};
pub use params::{Family, ParamId, default_parameters, wing_lift_slope};
pub use series::{FlightSeries, central_derivative};
pub use workflow::{
    BasestationValues, Glider, GliderFit, GliderFitError, GliderFitSettings, Half, fit_glider,
    parameter_named, predict_glider, window_refused,
};

use thiserror::Error;

/// A glider data set or configuration that cannot be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GliderError {
    /// A series is malformed.
    #[error("series `{series}`: {why}")]
    Series {
        /// The series' name.
        series: String,
        /// What is wrong.
        why: String,
    },
    /// A configuration value is out of range (the key is the setting's field name).
    #[error("glider model setting {0}")]
    Config(#[from] sepiida_model::validate::Invalid),
    /// Nothing to fit.
    #[error("{0}")]
    NoData(String),
}
