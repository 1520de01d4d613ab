//! Missions: TOML files of steps, validated against the vehicle and the parameters before
//! they start, and the engine that turns the active step into setpoints.
//!
//! A mission cannot touch the abort supervisor: there is no key for it, and the limits it
//! checks are parameters (bounded by the hull rating), not mission fields.
//!
//! This module holds the validated mission; `file` reads and checks the TOML file into it,
//! `engine` runs it.

mod engine;
mod file;

pub use engine::{
    DepthIntent, Guidance, MassSetpoint, MissionEngine, MissionEvent, TurnAt, Vertical,
};
pub use file::MissionError;

use crate::control::ControllerKind;
use sepiida_model::SteadyGlide;

/// The two trims of a yo or dive: descending at −ξ and climbing at +ξ.
#[derive(Debug, Clone, PartialEq)]
pub struct GlidePlan {
    /// Descending glide.
    pub down: SteadyGlide,
    /// Climbing glide.
    pub up: SteadyGlide,
}

/// One validated step.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Open-loop stroke positions, each held `dwell_s` (the paper's characterisation routines,
    /// §5: PWM staircase, mass steps, PWM cycle).
    MassProgram {
        /// What the file called it (`pwm_staircase`, `mass_steps`, `pwm_cycle`).
        kind: &'static str,
        /// Stroke positions r_m (m).
        positions_m: Vec<f64>,
        /// Hold time of each (s).
        dwell_s: f64,
        /// Bladder volume held meanwhile (m³).
        bladder_m3: f64,
    },
    /// Hold a pitch with a controller.
    HoldPitch {
        /// Pitch (rad).
        pitch_rad: f64,
        /// How long (s).
        duration_s: f64,
        /// Which controller.
        controller: ControllerKind,
        /// Bladder volume (m³).
        bladder_m3: f64,
    },
    /// Track θ_ref = bias + A sin(2π t / T) (the paper's Fig. 22 test).
    PitchSine {
        /// A (rad).
        amplitude_rad: f64,
        /// T (s).
        period_s: f64,
        /// Number of periods.
        cycles: u32,
        /// Bias (rad).
        bias_rad: f64,
        /// Which controller.
        controller: ControllerKind,
        /// Bladder volume (m³).
        bladder_m3: f64,
    },
    /// Glide down to a depth.
    Dive {
        /// Target depth (m).
        depth_m: f64,
        /// Trims.
        glide: GlidePlan,
        /// Which controller.
        controller: ControllerKind,
    },
    /// Yo between two depths.
    Yo {
        /// Upper turn depth (m).
        top_m: f64,
        /// Lower turn depth (m).
        bottom_m: f64,
        /// Down-and-up cycles.
        cycles: u32,
        /// Trims.
        glide: GlidePlan,
        /// Which controller.
        controller: ControllerKind,
    },
    /// Full buoyancy and nose up until at the surface.
    Surface,
    /// Hold the actuators where they are.
    Wait {
        /// How long (s).
        duration_s: f64,
    },
}

impl Step {
    /// The step's kind as in the mission file.
    pub fn kind(&self) -> &'static str {
        match self {
            Step::MassProgram { kind, .. } => kind,
            Step::HoldPitch { .. } => "hold_pitch",
            Step::PitchSine { .. } => "pitch_sine",
            Step::Dive { .. } => "dive",
            Step::Yo { .. } => "yo",
            Step::Surface => "surface",
            Step::Wait { .. } => "wait",
        }
    }
}

/// A validated mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// Name.
    pub name: String,
    /// Description.
    pub description: Option<String>,
    /// Time the mission is expected to take at most (s); overtime aborts at MIS_OVERTIME × this.
    pub time_limit_s: f64,
    /// Tare the depth sensor when the mission starts (start it at the surface).
    pub tare_at_start: bool,
    /// The steps, in order.
    pub steps: Vec<Step>,
}

impl Mission {
    /// The deepest depth any step travels to (a dive's depth, a yo's bottom), if any does.
    pub fn deepest_target_m(&self) -> Option<f64> {
        self.steps
            .iter()
            .filter_map(|s| match s {
                Step::Dive { depth_m, .. } => Some(*depth_m),
                Step::Yo { bottom_m, .. } => Some(*bottom_m),
                _ => None,
            })
            .reduce(f64::max)
    }
}
