//! Missions: TOML files of steps, validated against the vehicle and the parameters before
//! they start, and the engine that turns the active step into setpoints.
//!
//! A mission cannot touch the abort supervisor: there is no key for it, and the limits it
//! checks are parameters (bounded by the hull rating), not mission fields.

use crate::control::{ControllerKind, PitchReference};
use crate::estimate::DepthEstimate;
use crate::params::Params;
use sepiida_model::validate::{Invalid, positive, within as in_range};
use sepiida_model::{MovableMassSpec, SteadyGlide, Vehicle};
use serde::Deserialize;
use thiserror::Error;

/// Why a mission was refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MissionError {
    /// TOML syntax, a missing, unknown or mistyped key outside the steps.
    #[error(transparent)]
    Parse(toml::de::Error),
    /// A step's table did not parse: the step, its line, its kind and the parser's message
    /// on one line, the key named without the kind's prefix.
    #[error("step[{index}]{}, kind `{kind}`: {}", at_line(*.line), step_message(.parse, .kind))]
    Step {
        /// Index in the mission.
        index: usize,
        /// Line of its `[[step]]` header, when the steps are tables.
        line: Option<usize>,
        /// The step kind as written.
        kind: String,
        /// The parser's error (shown in this message, so not also a `source`).
        parse: Box<toml::de::Error>,
    },
    /// A value out of range or inconsistent with the vehicle or the parameters, or a step
    /// kind that is missing or not one of those known.
    #[error(transparent)]
    Invalid(#[from] Invalid),
}

fn at_line(line: Option<usize>) -> String {
    line.map_or(String::new(), |l| format!(" (line {l})"))
}

/// "invalid type: …\nin `yo.cycles`": on one line, the key without the kind.
fn step_message(e: &toml::de::Error, kind: &str) -> String {
    let message = e.to_string();
    let message = message.trim_end().replace('\n', " ");
    message.replace(&format!("`{kind}."), "`")
}

fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Display,
    allowed: impl Into<String>,
) -> MissionError {
    MissionError::Invalid(Invalid::new(key, value, allowed))
}

// ---------------------------------------------------------------------------------------
// The file as written.

/// The file with each step still a plain table. The steps are read one by one
/// ([`read_step`]) so that a mistyped value inside one is named by its key: through an
/// internally tagged enum serde loses the key, and the parser can only point at `[[step]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionFile {
    mission: MetaSection,
    step: Vec<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaSection {
    name: String,
    description: Option<String>,
    time_limit_s: f64,
    #[serde(default)]
    tare_at_start: bool,
}

/// One step as written, keyed by its `kind` (externally tagged: [`read_step`] moves the
/// `kind` value out to be the key, which keeps the field names in serde's errors).
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum StepFile {
    PwmStaircase {
        from_pwm: f64,
        to_pwm: f64,
        step_pwm: f64,
        dwell_s: f64,
        and_back: bool,
        ballast_cm3: Option<f64>,
    },
    MassSteps {
        r_m_cm: Vec<f64>,
        dwell_s: f64,
        ballast_cm3: Option<f64>,
    },
    PwmCycle {
        pwm: Vec<f64>,
        dwell_s: f64,
        cycles: u32,
        ballast_cm3: Option<f64>,
    },
    HoldPitch {
        pitch_deg: f64,
        duration_s: f64,
        controller: ControllerKind,
        ballast_cm3: Option<f64>,
    },
    PitchSine {
        amplitude_deg: f64,
        period_s: f64,
        cycles: u32,
        controller: ControllerKind,
        bias_deg: Option<f64>,
        ballast_cm3: Option<f64>,
    },
    Dive {
        depth_m: f64,
        glide_angle_deg: f64,
        speed_m_s: f64,
        controller: ControllerKind,
    },
    Yo {
        top_m: f64,
        bottom_m: f64,
        cycles: u32,
        glide_angle_deg: f64,
        speed_m_s: f64,
        controller: ControllerKind,
    },
    Surface {},
    Wait {
        duration_s: f64,
    },
}

// ---------------------------------------------------------------------------------------
// The validated mission.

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

const CM: f64 = 0.01;
const CM3: f64 = 1e-6;

/// Step `i` of the file, typed; errors name the step, its line, its kind and the key.
fn read_step(i: usize, mut table: toml::Table, text: &str) -> Result<StepFile, MissionError> {
    let line = step_line(text, i);
    // An unknown, missing or mistyped kind is an invalid input in the one form; a known
    // kind's table is the parser's to check, with its line.
    let kind_key = format!("step[{i}].kind");
    let kind = match table.remove("kind") {
        Some(toml::Value::String(kind)) if STEP_KINDS.contains(&kind.as_str()) => kind,
        Some(toml::Value::String(other)) => {
            return Err(invalid_at_line(
                Invalid::one_of(kind_key, &other, &STEP_KINDS),
                line,
            ));
        }
        Some(other) => {
            return Err(invalid_at_line(
                Invalid::new(
                    kind_key,
                    other,
                    format!("one of \"{}\"", STEP_KINDS.join("\", \"")),
                ),
                line,
            ));
        }
        None => {
            return Err(invalid_at_line(
                Invalid::new(
                    kind_key,
                    "nothing",
                    format!("one of \"{}\"", STEP_KINDS.join("\", \"")),
                ),
                line,
            ));
        }
    };
    let tagged: toml::Table = [(kind.clone(), toml::Value::Table(table))]
        .into_iter()
        .collect();
    tagged
        .try_into::<StepFile>()
        .map_err(|parse| MissionError::Step {
            index: i,
            line,
            kind,
            parse: Box::new(parse),
        })
}

/// The step kinds a file may name, as it writes them (the variants of `StepFile`).
const STEP_KINDS: [&str; 9] = [
    "pwm_staircase",
    "mass_steps",
    "pwm_cycle",
    "hold_pitch",
    "pitch_sine",
    "dive",
    "yo",
    "surface",
    "wait",
];

/// An invalid step kind, with the line of its `[[step]]` as the why.
fn invalid_at_line(e: Invalid, line: Option<usize>) -> MissionError {
    MissionError::Invalid(match line {
        Some(l) => e.because(format!("the [[step]] of line {l}")),
        None => e,
    })
}

/// The line (from 1) of the `i`-th `[[step]]` header, when the steps are written as tables.
fn step_line(text: &str, i: usize) -> Option<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == "[[step]]")
        .nth(i)
        .map(|(n, _)| n + 1)
}

impl Mission {
    /// Parse and validate a mission's text against the vehicle and the parameters in force.
    pub fn from_toml_str(
        text: &str,
        vehicle: &Vehicle,
        params: &Params,
    ) -> Result<Self, MissionError> {
        let file: MissionFile = toml::from_str(text).map_err(MissionError::Parse)?;
        let m = &file.mission;
        if m.name.is_empty()
            || !m
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                "mission.name",
                format!("{:?}", m.name),
                "letters, digits, '-' and '_'",
            ));
        }
        positive("mission.time_limit_s", m.time_limit_s, 7.0 * 86_400.0, "s")?;
        if file.step.is_empty() {
            return Err(invalid("step", "[]", "at least one [[step]]"));
        }
        let steps = file
            .step
            .into_iter()
            .enumerate()
            .map(|(i, table)| validate_step(i, &read_step(i, table, text)?, vehicle, params))
            .collect::<Result<Vec<_>, _>>()?;
        let (time_limit_s, tare_at_start) = (m.time_limit_s, m.tare_at_start);
        Ok(Mission {
            name: file.mission.name,
            description: file.mission.description,
            time_limit_s,
            tare_at_start,
            steps,
        })
    }
}

fn validate_step(i: usize, s: &StepFile, v: &Vehicle, p: &Params) -> Result<Step, MissionError> {
    let key = |f: &str| format!("step[{i}].{f}");
    let pwm_max = v.movable.pwm_max;
    let pwm = |f: &str, x: f64| -> Result<f64, MissionError> {
        in_range(
            &key(f),
            x,
            0.0,
            pwm_max,
            &format!("counts (vehicle {})", v.name),
        )?;
        Ok(v.movable.position_for_pwm(x).0)
    };
    let bladder = |b: Option<f64>| -> Result<f64, MissionError> {
        match b {
            None => Ok(v.bladder.neutral_m3),
            Some(cm3) => Ok(in_range(
                &key("ballast_cm3"),
                cm3,
                0.0,
                (v.bladder.capacity_m3 / CM3).round(),
                &format!("cm³ (bladder of vehicle {})", v.name),
            )? * CM3),
        }
    };
    let dwell = |d: f64| positive(&key("dwell_s"), d, 86_400.0, "s");
    let cycles = |c: u32| {
        if (1..=10_000).contains(&c) {
            Ok(c)
        } else {
            Err(invalid(key("cycles"), c, "1 to 10000"))
        }
    };
    let pitch_limit = p.pitch_limit_deg;
    let depth = |f: &str, d: f64| {
        in_range(
            &key(f),
            d,
            0.0,
            p.depth_warn_m,
            "m (shallower than DEP_WARN)",
        )
    };
    let glide = |xi: f64, speed: f64| -> Result<GlidePlan, MissionError> {
        in_range(
            &key("glide_angle_deg"),
            xi,
            5.0,
            80.0,
            "deg (magnitude: dives use −ξ, climbs +ξ)",
        )?;
        positive(&key("speed_m_s"), speed, 3.0, "m/s")?;
        let solve = |deg: f64| -> Result<SteadyGlide, MissionError> {
            let g = SteadyGlide::solve(v, deg.to_radians(), speed)
                .map_err(|e| invalid(key("glide_angle_deg"), xi, e.to_string()))?;
            if !g.is_flyable() {
                let why: Vec<String> = g.shortfalls.iter().map(|s| s.to_string()).collect();
                return Err(invalid(
                    key("glide_angle_deg"),
                    format!("{deg}° at {speed} m/s"),
                    format!("vehicle {} cannot fly it: {}", v.name, why.join("; ")),
                ));
            }
            Ok(g)
        };
        Ok(GlidePlan {
            down: solve(-xi)?,
            up: solve(xi)?,
        })
    };
    Ok(match s {
        StepFile::PwmStaircase {
            from_pwm,
            to_pwm,
            step_pwm,
            dwell_s,
            and_back,
            ballast_cm3,
        } => {
            pwm("from_pwm", *from_pwm)?;
            pwm("to_pwm", *to_pwm)?;
            let span = (to_pwm - from_pwm).abs();
            if !(step_pwm.is_finite()
                && *step_pwm > 0.0
                && *step_pwm <= span.max(f64::MIN_POSITIVE))
            {
                return Err(invalid(
                    key("step_pwm"),
                    step_pwm,
                    format!("(0, {span}] counts (the span from_pwm → to_pwm)"),
                ));
            }
            let counts = MovableMassSpec::pwm_staircase(*from_pwm, *to_pwm, *step_pwm, *and_back);

            Step::MassProgram {
                kind: "pwm_staircase",
                positions_m: counts
                    .iter()
                    .map(|c| v.movable.position_for_pwm(*c).0)
                    .collect(),
                dwell_s: dwell(*dwell_s)?,
                bladder_m3: bladder(*ballast_cm3)?,
            }
        }
        StepFile::MassSteps {
            r_m_cm,
            dwell_s,
            ballast_cm3,
        } => {
            if r_m_cm.is_empty() {
                return Err(invalid(key("r_m_cm"), "[]", "at least one position"));
            }
            let stroke_cm = (v.movable.stroke_m / CM * 1e9).round() / 1e9;
            let positions = r_m_cm
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    in_range(
                        &key(&format!("r_m_cm[{j}]")),
                        *x,
                        0.0,
                        stroke_cm,
                        &format!("cm (stroke of vehicle {})", v.name),
                    )
                    .map(|x| (x * CM).min(v.movable.stroke_m))
                })
                .collect::<Result<Vec<_>, _>>()?;
            Step::MassProgram {
                kind: "mass_steps",
                positions_m: positions,
                dwell_s: dwell(*dwell_s)?,
                bladder_m3: bladder(*ballast_cm3)?,
            }
        }
        StepFile::PwmCycle {
            pwm: values,
            dwell_s,
            cycles: n,
            ballast_cm3,
        } => {
            if values.len() < 2 {
                return Err(invalid(
                    key("pwm"),
                    format!("{values:?}"),
                    "at least two values to cycle through",
                ));
            }
            let one = values
                .iter()
                .enumerate()
                .map(|(j, x)| pwm(&format!("pwm[{j}]"), *x))
                .collect::<Result<Vec<_>, _>>()?;
            let n = cycles(*n)?;
            Step::MassProgram {
                kind: "pwm_cycle",
                positions_m: (0..n).flat_map(|_| one.iter().copied()).collect(),
                dwell_s: dwell(*dwell_s)?,
                bladder_m3: bladder(*ballast_cm3)?,
            }
        }
        StepFile::HoldPitch {
            pitch_deg,
            duration_s,
            controller,
            ballast_cm3,
        } => Step::HoldPitch {
            pitch_rad: in_range(
                &key("pitch_deg"),
                *pitch_deg,
                -pitch_limit,
                pitch_limit,
                "deg (within ±PIT_LIMIT)",
            )?
            .to_radians(),
            duration_s: positive(&key("duration_s"), *duration_s, 86_400.0, "s")?,
            controller: *controller,
            bladder_m3: bladder(*ballast_cm3)?,
        },
        StepFile::PitchSine {
            amplitude_deg,
            period_s,
            cycles: n,
            controller,
            bias_deg,
            ballast_cm3,
        } => {
            let bias = bias_deg.unwrap_or(0.0);
            in_range(&key("bias_deg"), bias, -pitch_limit, pitch_limit, "deg")?;
            let room = pitch_limit - bias.abs();
            Step::PitchSine {
                amplitude_rad: in_range(
                    &key("amplitude_deg"),
                    *amplitude_deg,
                    0.0,
                    room,
                    "deg (bias ± amplitude within ±PIT_LIMIT)",
                )?
                .to_radians(),
                period_s: in_range(&key("period_s"), *period_s, 5.0, 3600.0, "s")?,
                cycles: cycles(*n)?,
                bias_rad: bias.to_radians(),
                controller: *controller,
                bladder_m3: bladder(*ballast_cm3)?,
            }
        }
        StepFile::Dive {
            depth_m,
            glide_angle_deg,
            speed_m_s,
            controller,
        } => Step::Dive {
            depth_m: depth("depth_m", *depth_m)?,
            glide: glide(*glide_angle_deg, *speed_m_s)?,
            controller: *controller,
        },
        StepFile::Yo {
            top_m,
            bottom_m,
            cycles: n,
            glide_angle_deg,
            speed_m_s,
            controller,
        } => {
            let top = depth("top_m", *top_m)?;
            let bottom = depth("bottom_m", *bottom_m)?;
            if bottom <= top + 1.0 {
                return Err(invalid(
                    key("bottom_m"),
                    bottom,
                    format!("at least 1 m deeper than top_m = {top}"),
                ));
            }
            Step::Yo {
                top_m: top,
                bottom_m: bottom,
                cycles: cycles(*n)?,
                glide: glide(*glide_angle_deg, *speed_m_s)?,
                controller: *controller,
            }
        }
        StepFile::Surface {} => Step::Surface,
        StepFile::Wait { duration_s } => Step::Wait {
            duration_s: positive(&key("duration_s"), *duration_s, 86_400.0, "s")?,
        },
    })
}

// ---------------------------------------------------------------------------------------
// The engine.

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
        kind: &'static str,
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
