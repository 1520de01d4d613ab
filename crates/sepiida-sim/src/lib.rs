//! The Sepiida simulator: integrators behind one trait, scenario files, and the run loop
//! that turns a scenario on a vehicle into samples and a summary.
//!
//! ```
//! use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
//! use sepiida_sim::{Scenario, Simulation, paper_scenarios};
//! let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
//! let (_, text) = paper_scenarios::ALL[0];
//! let scenario = Scenario::from_toml_str(text, &vehicle).unwrap();
//! let run = Simulation::new(vehicle, scenario).run(|_| {}).unwrap();
//! // The staircase starts at rest at PWM 5: +50° nose up.
//! assert!((run.samples[0].state[sepiida_model::idx::THETA].to_degrees() - 50.0).abs() < 0.5);
//! ```
#![warn(missing_docs)]

#[cfg(feature = "batch")]
pub mod batch;
pub mod columns;
pub mod integrate;
pub mod run;
pub mod scenario;
pub mod sitl;
pub mod sitl_analysis;

#[cfg(feature = "batch")]
pub use batch::{LANES, can_batch, run_batch};
pub use integrate::{
    Crossing, DormandPrince54, IntegrationError, Integrator, OdeSystem, Rk4, StopCondition,
    integrate,
};
pub use run::{DepthReached, Run, Sample, Simulation, StopReason, Summary, Surfaced};
pub use scenario::{IntegratorChoice, Scenario, ScenarioError, ScheduledCommand};

/// The paper's scenarios (`scenarios/paper/`), built in.
pub mod paper_scenarios {
    /// Fig. 15: PWM staircase 5 → 17 → 5, one step every 20 s.
    pub const FIG15: &str = include_str!("../../../scenarios/paper/fig15-pwm-staircase.toml");
    /// Fig. 18: mass steps r_m = 0, 5.08, 10.16, 5.08, 0 cm every 40 s.
    pub const FIG18: &str = include_str!("../../../scenarios/paper/fig18-mass-steps.toml");
    /// Fig. 21: a repeated high-frequency PWM cycle.
    pub const FIG21: &str = include_str!("../../../scenarios/paper/fig21-pwm-cycle.toml");
    /// Steady glide at −30°, 0.3 m/s, started from rest at the trim.
    pub const GLIDE: &str = include_str!("../../../scenarios/paper/glide-30deg.toml");
    /// All of them, with their file names.
    pub const ALL: [(&str, &str); 4] = [
        ("fig15-pwm-staircase.toml", FIG15),
        ("fig18-mass-steps.toml", FIG18),
        ("fig21-pwm-cycle.toml", FIG21),
        ("glide-30deg.toml", GLIDE),
    ];
}
