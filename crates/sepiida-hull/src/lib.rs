//! Hull design for small buoyancy-driven gliders, after the workflow of the Sepiida paper's
//! §4.1–4.4 (Garcia Rangel et al., Robotica 2021): draw the hull with the Myring profile,
//! estimate its added mass, drag and lift, fit coefficients to a CFD sweep, and check the
//! pressure hull at depth.
//!
//! No I/O: every function takes numbers or text and returns results. The `sepiida hull`
//! command reads the vehicle file, prints the report and writes the files.
//!
//! - [`geometry`]: the Myring profile ([`MyringHull`]) and any axisymmetric [`Body`]:
//!   volume, centre of buoyancy, wetted, frontal and plan areas, profile samples.
//! - [`hydrostatics`]: displaced mass against the vehicle's, the neutral bladder volume.
//! - [`lifting_surface`]: pairs of fins or wings: planform, lift slope of low-aspect-ratio
//!   panels, interference with the body.
//! - [`added_mass`]: strip theory (Z_ẇ, Y_v̇, M_q̇, N_ṙ, M_ẇ, N_v̇, K_ṗ from the panels) and
//!   Lamb's prolate-spheroid factors for X_u̇, hull and each pair apart.
//! - [`drag_lift`]: skin friction, form factor, cross-flow drag, body and panel lift, mapped
//!   onto K_D0, K_D, K_L0, K_α, K_M0, K_M, K_q, contribution by contribution.
//! - [`fit`]: least squares of those coefficients to a CSV sweep, with standard errors.
//! - [`pressure_hull`]: thin-wall and Lamé stresses, long/short tube buckling, collapse with
//!   out-of-roundness (DNV-ST-F101), safety factors.
//! - [`end_cap`]: hemispherical heads and flat circular plates under external pressure.
//! - [`tail_shell`]: the Myring tail as a pressure-bearing shell of revolution.
//! - [`depth_rating`]: every failure mode side by side, the depth rating and the mode that
//!   governs.
//! - [`vehicle_sections`]: the vehicle file's `[[lifting_surface]]` and `[pressure_hull]`.
//! - [`vehicle_edit`]: write results into a vehicle file's text, keeping its comments.
//! - [`paper`]: the paper's Tables II and III, for comparison.
//! - [`analysis`]: all of the above for one hull in one call, the numbers of `sepiida hull`.
//!
//! ```
//! use sepiida_hull::{AddedMass, BodyProperties, LambFactors, MyringHull};
//!
//! // The paper's Table I hull (with our choices n = 2, θ = 25°).
//! let hull = MyringHull::paper();
//! hull.validate()?;
//! let body = hull.body();
//! let props = BodyProperties::of(&body);
//! assert!((props.length_m - 1.06714).abs() < 1e-9);
//!
//! // Strip theory: the bare hull's heave added mass is its displaced mass…
//! let added = AddedMass::strip_theory(&body, &[], props.centre_of_buoyancy_m, 1000.0);
//! assert!((added.z_wdot + 1000.0 * props.volume_m3).abs() < 1e-6);
//! // …within 5 % of the paper's Table III (Myring) value of −20.3778 kg.
//! assert!((added.z_wdot / -20.3778 - 1.0).abs() < 0.05);
//!
//! // Lamb's axial factor for a 2:1 spheroid.
//! assert!((LambFactors::prolate(2.0).axial - 0.2100).abs() < 1e-4);
//! # Ok::<(), sepiida_hull::HullError>(())
//! ```
#![warn(missing_docs)]

pub mod added_mass;
pub mod analysis;
pub mod depth_rating;
pub mod drag_lift;
pub mod end_cap;
pub mod fit;
pub mod geometry;
pub mod hydrostatics;
pub mod lifting_surface;
pub mod paper;
pub mod pressure_hull;
mod quad;
pub mod tail_shell;
pub mod vehicle_edit;
pub mod vehicle_sections;

pub use added_mass::{AddedMass, AddedMassBreakdown, LambFactors};
pub use depth_rating::{AftClosure, DepthRating, Mode, ModeLimit, Part, PressureHull};
pub use drag_lift::{DragLiftEstimate, EstimateSettings};
pub use end_cap::{EdgeSupport, EndCap};
pub use fit::{CoefficientFit, Estimate, FitError, Sweep};
pub use geometry::{Body, BodyProperties, MyringHull, Segment};
pub use hydrostatics::BuoyancyBalance;
pub use lifting_surface::{LiftingSurface, Orientation};
pub use pressure_hull::{Collapse, CollapseInputs, Material, Tube, TubeCheck};
pub use tail_shell::TailShell;

use thiserror::Error;

/// A hull or material parameter outside what the formulas allow.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HullError {
    /// The message names the field, its value and the allowed range.
    #[error("`{field}` = {value} is not allowed: {allowed}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, with its unit.
        allowed: String,
    },
}
