//! Planar dynamics of a buoyancy-driven underwater glider with a movable mass and a ballast
//! bladder: the model of the Sepiida vehicle (Garcia Rangel et al., Robotica 2021) after
//! Leonard & Graver (IEEE JOE 2001), as specified in the repository's `docs/model.md`.
//!
//! No I/O: the vehicle description and its validation ([`Vehicle`]), the hydrodynamic loads
//! with the envelope rule ([`HydroCoefficients::loads`]), the equations of motion in momentum
//! form ([`Plant`]) and the steady glide ([`SteadyGlide`]). The loads and the equations of
//! motion are written once, generic over the number type ([`Real`]): `f64` here, lanes of
//! several members at once in the batch integrator of `sepiida-sim`.
//!
//! ```
//! use sepiida_model::{Plant, ModelOptions, SteadyGlide, Vehicle};
//! let vehicle = Vehicle::from_toml_str(sepiida_model::PAPER_VEHICLE_TOML).unwrap();
//! // The steady −30° glide at 0.3 m/s.
//! let glide = SteadyGlide::solve(&vehicle, (-30f64).to_radians(), 0.3).unwrap();
//! assert!(glide.is_flyable());
//! // At rest at the equilibrium pitch nothing moves.
//! let plant = Plant::new(vehicle.clone(), ModelOptions::default());
//! let r_m = 0.5 * vehicle.movable.stroke_m;
//! let y = plant.state_at_rest(5.0, 0.0, r_m, vehicle.bladder.neutral_m3);
//! assert!(plant.derivative(&y).iter().all(|d| d.abs() < 1e-12));
//! ```
#![warn(missing_docs)]

pub mod dynamics;
pub mod hull_design;
pub mod hydro;
pub mod real;
pub mod trim;
pub mod validate;
pub mod vehicle;

pub use dynamics::{
    Coefficients, Commands, ModelOptions, Observation, Plant, STATE_LEN, State, idx,
};
pub use hydro::{HydroLoads, HydroTerms};
pub use real::Real;
pub use trim::{Shortfall, SteadyGlide, TrimError};
pub use validate::Invalid;
pub use vehicle::{
    BladderSpec, HullShape, HydroCoefficients, MovableMassSpec, PointMass, Vehicle, VehicleError,
};

/// The paper vehicle's file (`vehicles/sepiida.toml`), built in so that every command works
/// without a vehicle file at hand.
pub const PAPER_VEHICLE_TOML: &str = include_str!("../../../vehicles/sepiida.toml");

/// The ROGUE check vehicle (`vehicles/rogue.toml`, docs/model.md §5).
pub const ROGUE_VEHICLE_TOML: &str = include_str!("../../../vehicles/rogue.toml");
