//! Our own vehicle, identified from its characterisation routines: the paper's PWM
//! staircase, mass steps and PWM cycle (§5), or any flight log of the vehicle at rest.
//!
//! The simulator's plant (`sepiida-model`, integrated with `sepiida-sim`'s RK4) is driven by
//! the logged PWM and bladder commands and compared with the logged pitch, pitch rate and
//! mass position ([`VehicleModel`]). The fit ([`identify`]) adjusts the vehicle parameters
//! the paper could only estimate ([`VehicleParam`]): r_p3, the pitch inertia J_h + J_f2 (one
//! lump: the pitch record cannot tell the hull's share from the water's), the pitch damping
//! K_Ω1 and K_Ω2, the mass servo's rate limit and lag, and the PWM → r_m scale with its end
//! stop. Several experiments are fitted together: they share the vehicle and each has its
//! own initial pitch and rate.
//!
//! What constrains what, in short (the per-experiment table of [`identify`] measures it for
//! the data at hand): the settled plateaus of a staircase fix the statics, tan θ =
//! −(scale·PWM − stroke/2)/r_p3, so r_p3 and the scale; the ringing after a step fixes the
//! inertia (its period, with r_p3) and the damping (its decay, K_Ω2 through the decay's
//! dependence on the amplitude); the mass position feedback during fast moves fixes the
//! servo's rate limit and lag, and a command beyond the end stop fixes the end stop.
//!
//! [`files`] reads the experiments from flight logs and CSV files (the command line's and
//! the Python package's inputs); [`VehicleFitSettings`] checks the user's choices.

mod experiment;
pub mod files;
mod identify;
mod model;
mod params;
mod settings;

pub use experiment::{
    Channel, ChannelNoise, Experiment, ExperimentError, InitialState, MIN_SAMPLES,
};
pub use identify::{
    ExperimentConstraint, ExperimentSeries, FittedInitialState, FittedVehicleParam, StartNote,
    VehicleFitOptions, VehicleIdentError, VehicleIdentification, identify,
};
pub use model::{Block, Slot, VehicleModel};
pub use params::VehicleParam;
pub use settings::VehicleFitSettings;
