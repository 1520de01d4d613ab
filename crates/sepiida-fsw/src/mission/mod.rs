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

/// What kind a step is: the `kind` the mission file names it by. Written as that name
/// (`hold_pitch`, …) in logs, in STATUSTEXT and in the ground station's JSON, through serde
/// or [`StepKind::file_name`], which a test keeps the same.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Open-loop PWM staircase (the paper's §5 characterisation).
    PwmStaircase,
    /// Open-loop stroke positions.
    MassSteps,
    /// Open-loop PWM cycle.
    PwmCycle,
    /// Hold a pitch with a controller.
    HoldPitch,
    /// Track a pitch sine.
    PitchSine,
    /// Glide down to a depth.
    Dive,
    /// Yo between two depths.
    Yo,
    /// Up to the surface.
    Surface,
    /// Hold the actuators where they are.
    Wait,
}

impl StepKind {
    /// Every kind, in the order of the file's schema.
    pub const ALL: [StepKind; 9] = [
        StepKind::PwmStaircase,
        StepKind::MassSteps,
        StepKind::PwmCycle,
        StepKind::HoldPitch,
        StepKind::PitchSine,
        StepKind::Dive,
        StepKind::Yo,
        StepKind::Surface,
        StepKind::Wait,
    ];

    /// Its name in the mission file (`kind = "hold_pitch"`).
    pub fn file_name(self) -> &'static str {
        match self {
            StepKind::PwmStaircase => "pwm_staircase",
            StepKind::MassSteps => "mass_steps",
            StepKind::PwmCycle => "pwm_cycle",
            StepKind::HoldPitch => "hold_pitch",
            StepKind::PitchSine => "pitch_sine",
            StepKind::Dive => "dive",
            StepKind::Yo => "yo",
            StepKind::Surface => "surface",
            StepKind::Wait => "wait",
        }
    }
}

/// For operators: the file's name, so that what they read is what they write.
impl std::fmt::Display for StepKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.file_name())
    }
}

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
        /// What the file called it (`PwmStaircase`, `MassSteps` or `PwmCycle`).
        kind: StepKind,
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
    pub fn kind(&self) -> StepKind {
        match self {
            Step::MassProgram { kind, .. } => *kind,
            Step::HoldPitch { .. } => StepKind::HoldPitch,
            Step::PitchSine { .. } => StepKind::PitchSine,
            Step::Dive { .. } => StepKind::Dive,
            Step::Yo { .. } => StepKind::Yo,
            Step::Surface => StepKind::Surface,
            Step::Wait { .. } => StepKind::Wait,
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
