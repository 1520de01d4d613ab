//! The mission engine: the step sequencer the flight software runs, turning the active step
//! into setpoints and log events.

use super::{Mission, Step, StepKind};
use crate::control::{ControllerKind, PitchReference};
use crate::estimate::DepthEstimate;
use crate::params::Params;
use sepiida_model::{SteadyGlide, Vehicle};

/// What the active step asks of the movable mass.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum MassSetpoint {
    /// Open loop: this stroke position (m).
    Position(f64),
    /// Closed loop: track this pitch with this controller.
    Pitch(PitchReference, ControllerKind),
    /// Keep the actuator where it is.
    Hold,
}

/// Which way a depth is travelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Vertical {
    /// Deeper.
    Down,
    /// Shallower.
    Up,
}

impl Vertical {
    /// +1 for down (depth grows), −1 for up: `sign() × depth` grows with progress.
    pub fn sign(self) -> f64 {
        match self {
            Vertical::Down => 1.0,
            Vertical::Up => -1.0,
        }
    }
}

/// What the active step expects of the depth, for the abort supervisor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum DepthIntent {
    /// Travel toward `target_m` (dives, yo legs, surfacing): the supervisor checks that the
    /// vehicle makes progress and does not go the other way.
    Toward {
        /// Where the leg ends (m).
        target_m: f64,
        /// Which way that is.
        direction: Vertical,
    },
    /// Stay at the depth where the step began (the at-rest routines at neutral ballast).
    Hold,
    /// No expectation beyond the mission's depth envelope (`wait`, which keeps the previous
    /// step's motion; off-neutral ballast).
    Free,
}

/// Setpoints for one cycle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Guidance {
    /// Movable mass.
    pub mass: MassSetpoint,
    /// Bladder volume (m³), or None to hold.
    pub bladder_m3: Option<f64>,
    /// What the step expects of the depth: for the progress and depth-band checks.
    pub depth: DepthIntent,
}

/// Something the mission engine did that goes in the log.
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub enum MissionEvent {
    /// A step started.
    StepStarted {
        /// Position in the mission (index, from 0).
        index: usize,
        /// Its kind.
        kind: StepKind,
    },
    /// A yo turned at a depth (the inflection).
    Turn {
        /// Which end of the yo.
        at: TurnAt,
        /// Depth when the turn was commanded (m).
        depth_m: f64,
    },
    /// The last step finished.
    Complete,
}

/// For people: the operator's console and the vehicle's STATUSTEXT say the same words
/// (`step 1 started: yo`, `yo turn at bottom: 8.0 m`, `mission complete`).
impl std::fmt::Display for MissionEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MissionEvent::StepStarted { index, kind } => write!(f, "step {index} started: {kind}"),
            MissionEvent::Turn { at, depth_m } => write!(f, "yo turn at {at}: {depth_m:.1} m"),
            MissionEvent::Complete => f.write_str("mission complete"),
        }
    }
}

/// The two ends of a yo. Written `"bottom"` and `"top"` in logs and text.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum TurnAt {
    /// The deep end: the dive turns into a climb.
    Bottom,
    /// The shallow end: the climb turns into a dive.
    Top,
}

impl std::fmt::Display for TurnAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            TurnAt::Bottom => "bottom",
            TurnAt::Top => "top",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum YoPhase {
    Down,
    Up,
}

/// Runs a mission's steps in order.
#[derive(Debug, Clone)]
pub struct MissionEngine {
    mission: Mission,
    index: usize,
    step_start_s: f64,
    phase: YoPhase,
    half_cycles_done: u32,
    pump_flow_m3_s: f64,
    bladder_capacity_m3: f64,
    bladder_neutral_m3: f64,
    complete: bool,
}

impl MissionEngine {
    /// Ready to start at `t`.
    pub fn new(mission: Mission, vehicle: &Vehicle) -> Self {
        Self {
            mission,
            index: 0,
            step_start_s: 0.0,
            phase: YoPhase::Down,
            half_cycles_done: 0,
            pump_flow_m3_s: vehicle.bladder.max_flow_m3_s,
            bladder_capacity_m3: vehicle.bladder.capacity_m3,
            bladder_neutral_m3: vehicle.bladder.neutral_m3,
            complete: false,
        }
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Index of the active step.
    pub fn step_index(&self) -> usize {
        self.index
    }

    /// True once every step is done.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// Start the first step at `t`.
    pub fn start(&mut self, t: f64, events: &mut Vec<MissionEvent>) {
        self.index = 0;
        self.enter(t, events);
    }

    fn enter(&mut self, t: f64, events: &mut Vec<MissionEvent>) {
        self.step_start_s = t;
        self.phase = YoPhase::Down;
        self.half_cycles_done = 0;
        match self.mission.steps.get(self.index) {
            Some(s) => events.push(MissionEvent::StepStarted {
                index: self.index,
                kind: s.kind(),
            }),
            None => {
                self.complete = true;
                events.push(MissionEvent::Complete);
            }
        }
    }

    /// Setpoints at `t`, advancing through the steps as they finish.
    pub fn update(
        &mut self,
        t: f64,
        depth: &DepthEstimate,
        p: &Params,
        events: &mut Vec<MissionEvent>,
    ) -> Guidance {
        // A few steps can finish in one cycle only if they are instantaneous; bound the loop.
        for _ in 0..=self.mission.steps.len() {
            if self.complete {
                return Guidance {
                    mass: MassSetpoint::Hold,
                    bladder_m3: None,
                    depth: DepthIntent::Free,
                };
            }
            match self.step_guidance(t, depth, p, events) {
                Some(g) => return g,
                None => {
                    self.index += 1;
                    self.enter(t, events);
                }
            }
        }
        Guidance {
            mass: MassSetpoint::Hold,
            bladder_m3: None,
            depth: DepthIntent::Free,
        }
    }

    /// Guidance of the active step, or None when it has finished.
    fn step_guidance(
        &mut self,
        t: f64,
        depth: &DepthEstimate,
        p: &Params,
        events: &mut Vec<MissionEvent>,
    ) -> Option<Guidance> {
        let elapsed = t - self.step_start_s;
        let z = depth.depth_m;
        let capacity = self.bladder_capacity_m3;
        let flow = self.pump_flow_m3_s;
        // At neutral ballast an at-rest routine should stay where it is; off neutral it
        // rises or sinks by design, and only the mission's envelope applies.
        let neutral = self.bladder_neutral_m3;
        let at_rest = |bladder_m3: f64| {
            if (bladder_m3 - neutral).abs() <= 1e-6 {
                DepthIntent::Hold
            } else {
                DepthIntent::Free
            }
        };
        match &self.mission.steps[self.index] {
            Step::MassProgram {
                positions_m,
                dwell_s,
                bladder_m3,
                ..
            } => {
                let k = (elapsed / dwell_s).floor() as usize;
                positions_m.get(k).map(|r| Guidance {
                    mass: MassSetpoint::Position(*r),
                    bladder_m3: Some(*bladder_m3),
                    depth: at_rest(*bladder_m3),
                })
            }
            Step::HoldPitch {
                pitch_rad,
                duration_s,
                controller,
                bladder_m3,
            } => (elapsed < *duration_s).then(|| Guidance {
                mass: MassSetpoint::Pitch(
                    PitchReference {
                        pitch_rad: *pitch_rad,
                        ..Default::default()
                    },
                    *controller,
                ),
                bladder_m3: Some(*bladder_m3),
                depth: at_rest(*bladder_m3),
            }),
            Step::PitchSine {
                amplitude_rad,
                period_s,
                cycles,
                bias_rad,
                controller,
                bladder_m3,
            } => (elapsed < *period_s * *cycles as f64).then(|| {
                let w = 2.0 * std::f64::consts::PI / period_s;
                let (s, c) = (w * elapsed).sin_cos();
                let r = PitchReference {
                    pitch_rad: bias_rad + amplitude_rad * s,
                    rate_rad_s: amplitude_rad * w * c,
                    accel_rad_s2: -amplitude_rad * w * w * s,
                    trim_r_p1_m: None,
                };
                Guidance {
                    mass: MassSetpoint::Pitch(r, *controller),
                    bladder_m3: Some(*bladder_m3),
                    depth: at_rest(*bladder_m3),
                }
            }),
            Step::Dive {
                depth_m,
                glide,
                controller,
            } => (z < *depth_m)
                .then(|| glide_guidance(&glide.down, *controller, *depth_m, Vertical::Down)),
            Step::Yo {
                top_m,
                bottom_m,
                cycles,
                glide,
                controller,
            } => {
                // Turn early by the depth the vehicle keeps travelling while the pump swings
                // the bladder from one trim to the other (vertical speed decays about
                // linearly): ½ |ż| |ΔV|/Q, scaled by YO_LEAD.
                let pump_s = (glide.down.bladder_m3 - glide.up.bladder_m3).abs() / flow;
                let lead = p.yo_lead_gain * 0.5 * depth.rate_m_s.abs() * pump_s;
                match self.phase {
                    YoPhase::Down if z >= bottom_m - lead => {
                        events.push(MissionEvent::Turn {
                            at: TurnAt::Bottom,
                            depth_m: z,
                        });
                        self.phase = YoPhase::Up;
                        self.half_cycles_done += 1;
                    }
                    YoPhase::Up if z <= top_m + lead => {
                        events.push(MissionEvent::Turn {
                            at: TurnAt::Top,
                            depth_m: z,
                        });
                        self.half_cycles_done += 1;
                        if self.half_cycles_done >= 2 * cycles {
                            return None;
                        }
                        self.phase = YoPhase::Down;
                    }
                    _ => {}
                }
                Some(match self.phase {
                    YoPhase::Down => {
                        glide_guidance(&glide.down, *controller, *bottom_m, Vertical::Down)
                    }
                    YoPhase::Up => glide_guidance(&glide.up, *controller, *top_m, Vertical::Up),
                })
            }
            Step::Surface => (z > p.surfaced_depth_m).then_some(Guidance {
                mass: MassSetpoint::Position(0.0),
                bladder_m3: Some(capacity),
                depth: DepthIntent::Toward {
                    target_m: p.surfaced_depth_m,
                    direction: Vertical::Up,
                },
            }),
            Step::Wait { duration_s } => (elapsed < *duration_s).then_some(Guidance {
                mass: MassSetpoint::Hold,
                bladder_m3: None,
                depth: DepthIntent::Free,
            }),
        }
    }
}

fn glide_guidance(
    g: &SteadyGlide,
    controller: ControllerKind,
    target_m: f64,
    direction: Vertical,
) -> Guidance {
    Guidance {
        mass: MassSetpoint::Pitch(
            PitchReference {
                pitch_rad: g.pitch_rad,
                rate_rad_s: 0.0,
                accel_rad_s2: 0.0,
                trim_r_p1_m: Some(g.r_p1_m),
            },
            controller,
        ),
        bladder_m3: Some(g.bladder_m3),
        depth: DepthIntent::Toward {
            target_m,
            direction,
        },
    }
}

#[cfg(test)]
mod mission_event_text {
    use super::*;

    #[test]
    fn events_read_as_words_not_as_debug_text() {
        let texts = [
            MissionEvent::StepStarted {
                index: 0,
                kind: StepKind::HoldPitch,
            },
            MissionEvent::Turn {
                at: TurnAt::Bottom,
                depth_m: 8.016,
            },
            MissionEvent::Complete,
        ]
        .map(|e| e.to_string());
        assert_eq!(
            texts,
            [
                "step 0 started: hold_pitch",
                "yo turn at bottom: 8.0 m",
                "mission complete"
            ]
        );
    }
}
