//! Scenario files: what to run, for how long, with which integrator and actuator programs.
//!
//! A scenario is validated twice: on its own (types, unknown keys, ranges that do not depend
//! on the vehicle) and against the vehicle it runs on (PWM counts within the actuator's range,
//! volumes within the bladder, a trim the vehicle can fly). Every error names the key, the
//! value and what is allowed.

use crate::integrate::{DormandPrince54, Rk4};
use sepiida_model::validate::{End, Invalid, check};
use sepiida_model::{Commands, MovableMassSpec, SteadyGlide, Vehicle};
use serde::Deserialize;
use thiserror::Error;

/// Why a scenario cannot run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// The TOML did not parse, or a key is missing, unknown or of the wrong type.
    #[error(transparent)]
    Parse(toml::de::Error),
    /// A value is out of range or inconsistent with the rest of the scenario or the vehicle.
    #[error(transparent)]
    Invalid(#[from] Invalid),
}

fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Display,
    allowed: impl Into<String>,
) -> ScenarioError {
    ScenarioError::Invalid(Invalid::new(key, value, allowed))
}

/// Check lo ≤ v ≤ hi (or lo < v when `open_low`), with a message naming the key.
fn in_range(
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    open_low: bool,
    unit: &str,
) -> Result<(), ScenarioError> {
    let lo = if open_low {
        End::Open(lo)
    } else {
        End::Closed(lo)
    };
    check(key, v, lo, End::Closed(hi), unit)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The file as written.

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    scenario: MetaSection,
    integrator: IntegratorSection,
    initial: InitialSection,
    glide: Option<GlideSection>,
    movable_mass: MassProgram,
    ballast: BallastProgram,
    #[serde(default)]
    stop: StopSection,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaSection {
    name: String,
    title: String,
    paper_figure: Option<String>,
    description: Option<String>,
    duration_s: f64,
    sample_interval_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase", deny_unknown_fields)]
enum IntegratorSection {
    Rk4 {
        step_s: f64,
    },
    Dopri5 {
        rtol: f64,
        atol: f64,
        max_step_s: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum PitchStart {
    /// At the static equilibrium of the first commands.
    Rest,
    /// At the trim pitch of `[glide]`.
    Trim,
    /// θ = 0.
    Level,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialSection {
    depth_m: f64,
    pitch: PitchStart,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GlideSection {
    glide_angle_deg: f64,
    speed_m_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "program", rename_all = "lowercase", deny_unknown_fields)]
enum MassProgram {
    /// One position for the whole run.
    Hold {
        pwm: Option<f64>,
        r_m_cm: Option<f64>,
    },
    /// A list of positions, each held `dwell_s`, from t = 0; the last is held to the end.
    Steps {
        dwell_s: f64,
        pwm: Option<Vec<f64>>,
        r_m_cm: Option<Vec<f64>>,
    },
    /// PWM from `from_pwm` to `to_pwm` by `step_pwm`, each held `dwell_s`, and back if asked.
    Staircase {
        from_pwm: f64,
        to_pwm: f64,
        step_pwm: f64,
        dwell_s: f64,
        and_back: bool,
    },
    /// The PWM values in turn, each held `dwell_s`, `cycles` times; then the first is held.
    Cycle {
        pwm: Vec<f64>,
        dwell_s: f64,
        cycles: u32,
    },
    /// The trim position of `[glide]`.
    Trim,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "program", rename_all = "lowercase", deny_unknown_fields)]
enum BallastProgram {
    Hold { volume_cm3: f64 },
    Steps { dwell_s: f64, volume_cm3: Vec<f64> },
    Trim,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StopSection {
    #[serde(default)]
    surfaced: bool,
    depth_m: Option<f64>,
}

// ---------------------------------------------------------------------------------------
// The validated scenario.

/// The integrator a scenario asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegratorChoice {
    /// Fixed-step RK4.
    Rk4(Rk4),
    /// Adaptive Dormand–Prince 5(4).
    DormandPrince(DormandPrince54),
}

/// Commands that take effect at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledCommand {
    /// When (s).
    pub t_s: f64,
    /// The commands from then on.
    pub commands: Commands,
}

/// A validated scenario, bound to the vehicle it was checked against.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Short name (used for output folders).
    pub name: String,
    /// One-line title for plots.
    pub title: String,
    /// The paper figure it reproduces, if any.
    pub paper_figure: Option<String>,
    /// Longer description.
    pub description: Option<String>,
    /// Length of the run (s).
    pub duration_s: f64,
    /// Output sample spacing (s).
    pub sample_interval_s: f64,
    /// Integrator.
    pub integrator: IntegratorChoice,
    /// Initial depth (m).
    pub initial_depth_m: f64,
    /// Initial pitch (rad).
    pub initial_pitch_rad: f64,
    /// The trim glide, when the scenario names one.
    pub glide: Option<SteadyGlide>,
    /// Command changes, sorted by time, the first at t = 0.
    pub schedule: Vec<ScheduledCommand>,
    /// Stop when the vehicle reaches the surface (z crosses 0 going up).
    pub stop_at_surface: bool,
    /// Stop when the vehicle reaches this depth going down (m).
    pub stop_at_depth_m: Option<f64>,
}

const CM: f64 = 0.01;
const CM3: f64 = 1e-6;

impl Scenario {
    /// Parse a scenario's text and validate it against `vehicle`.
    pub fn from_toml_str(text: &str, vehicle: &Vehicle) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(ScenarioError::Parse)?;
        file.validate(vehicle)
    }

    /// Commands in force at time t.
    pub fn commands_at(&self, t_s: f64) -> Commands {
        self.schedule
            .iter()
            .take_while(|c| c.t_s <= t_s)
            .last()
            .unwrap_or(&self.schedule[0])
            .commands
    }
}

impl ScenarioFile {
    fn validate(self, vehicle: &Vehicle) -> Result<Scenario, ScenarioError> {
        let meta = &self.scenario;
        if meta.name.is_empty()
            || !meta
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                "scenario.name",
                format!("{:?}", meta.name),
                "letters, digits, '-' and '_' only (it names the output folder)",
            ));
        }
        in_range(
            "scenario.duration_s",
            meta.duration_s,
            0.0,
            1.0e6,
            true,
            "s",
        )?;
        in_range(
            "scenario.sample_interval_s",
            meta.sample_interval_s,
            0.0,
            meta.duration_s,
            true,
            "s (at most scenario.duration_s)",
        )?;

        let integrator = match self.integrator {
            IntegratorSection::Rk4 { step_s } => {
                in_range(
                    "integrator.step_s",
                    step_s,
                    0.0,
                    meta.sample_interval_s,
                    true,
                    "s (at most scenario.sample_interval_s)",
                )?;
                IntegratorChoice::Rk4(Rk4 { step_s })
            }
            IntegratorSection::Dopri5 {
                rtol,
                atol,
                max_step_s,
            } => {
                in_range("integrator.rtol", rtol, 1e-14, 1e-2, false, "")?;
                in_range("integrator.atol", atol, 0.0, 1.0, true, "")?;
                in_range(
                    "integrator.max_step_s",
                    max_step_s,
                    0.0,
                    meta.duration_s,
                    true,
                    "s",
                )?;
                IntegratorChoice::DormandPrince(DormandPrince54::new(rtol, atol, max_step_s))
            }
        };

        in_range(
            "initial.depth_m",
            self.initial.depth_m,
            0.0,
            11_000.0,
            false,
            "m",
        )?;

        let glide = match &self.glide {
            None => None,
            Some(g) => {
                in_range(
                    "glide.glide_angle_deg",
                    g.glide_angle_deg,
                    -90.0,
                    90.0,
                    false,
                    "deg",
                )?;
                in_range("glide.speed_m_s", g.speed_m_s, 0.0, 10.0, true, "m/s")?;
                let sol = SteadyGlide::solve(vehicle, g.glide_angle_deg.to_radians(), g.speed_m_s)
                    .map_err(|e| {
                        invalid("glide.glide_angle_deg", g.glide_angle_deg, e.to_string())
                    })?;
                if !sol.is_flyable() {
                    let why: Vec<String> = sol.shortfalls.iter().map(|s| s.to_string()).collect();
                    return Err(invalid(
                        "glide",
                        format!("{}° at {} m/s", g.glide_angle_deg, g.speed_m_s),
                        format!("vehicle {} cannot fly it: {}", vehicle.name, why.join("; ")),
                    ));
                }
                Some(sol)
            }
        };
        let need_glide = |key: &str| {
            glide.clone().ok_or_else(|| {
                invalid(
                    key,
                    "\"trim\"",
                    "needs a [glide] table (glide_angle_deg, speed_m_s) to trim for",
                )
            })
        };

        let mass = mass_changes(&self.movable_mass, vehicle)?;
        let mass = match mass {
            Some(m) => m,
            None => vec![(0.0, need_glide("movable_mass.program")?.r_m)],
        };
        let ballast = match &self.ballast {
            BallastProgram::Hold { volume_cm3 } => vec![(
                0.0,
                bladder_volume("ballast.volume_cm3", *volume_cm3, vehicle)?,
            )],
            BallastProgram::Steps {
                dwell_s,
                volume_cm3,
            } => {
                in_range("ballast.dwell_s", *dwell_s, 0.0, 1.0e6, true, "s")?;
                if volume_cm3.is_empty() {
                    return Err(invalid("ballast.volume_cm3", "[]", "at least one volume"));
                }
                volume_cm3
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        Ok((
                            i as f64 * dwell_s,
                            bladder_volume(&format!("ballast.volume_cm3[{i}]"), *v, vehicle)?,
                        ))
                    })
                    .collect::<Result<Vec<_>, ScenarioError>>()?
            }
            BallastProgram::Trim => vec![(0.0, need_glide("ballast.program")?.bladder_m3)],
        };
        for (key, changes) in [("movable_mass", &mass), ("ballast", &ballast)] {
            let last = changes.last().map_or(0.0, |c| c.0);
            if last >= meta.duration_s {
                return Err(invalid(
                    "scenario.duration_s",
                    meta.duration_s,
                    format!("longer than the {key} program, whose last change is at {last} s"),
                ));
            }
        }
        let schedule = merge(&mass, &ballast);

        let first = schedule[0].commands;
        let initial_pitch_rad = match self.initial.pitch {
            PitchStart::Level => 0.0,
            PitchStart::Trim => need_glide("initial.pitch")?.pitch_rad,
            PitchStart::Rest => vehicle
                .rest_pitch_rad(first.mass_position_m, first.bladder_volume_m3)
                .ok_or_else(|| invalid("initial.pitch", "\"rest\"", format!("vehicle {} is not bottom-heavy, so it has no rest pitch; use \"level\"", vehicle.name)))?,
        };

        if let Some(d) = self.stop.depth_m {
            in_range(
                "stop.depth_m",
                d,
                self.initial.depth_m,
                11_000.0,
                true,
                "m (deeper than initial.depth_m)",
            )?;
        }
        if self.stop.surfaced && self.initial.depth_m <= 0.0 {
            return Err(invalid(
                "stop.surfaced",
                true,
                "a start below the surface (initial.depth_m > 0)",
            ));
        }

        Ok(Scenario {
            duration_s: meta.duration_s,
            sample_interval_s: meta.sample_interval_s,
            name: self.scenario.name,
            title: self.scenario.title,
            paper_figure: self.scenario.paper_figure,
            description: self.scenario.description,
            integrator,
            initial_depth_m: self.initial.depth_m,
            initial_pitch_rad,
            glide,
            schedule,
            stop_at_surface: self.stop.surfaced,
            stop_at_depth_m: self.stop.depth_m,
        })
    }
}

fn pwm_position(key: &str, pwm: f64, vehicle: &Vehicle) -> Result<f64, ScenarioError> {
    let max = vehicle.movable.pwm_max;
    in_range(
        key,
        pwm,
        0.0,
        max,
        false,
        &format!("counts (vehicle {})", vehicle.name),
    )?;
    Ok(vehicle.movable.position_for_pwm(pwm).0)
}

fn cm_position(key: &str, r_m_cm: f64, vehicle: &Vehicle) -> Result<f64, ScenarioError> {
    in_range(
        key,
        r_m_cm,
        0.0,
        vehicle.movable.stroke_m / CM,
        false,
        &format!("cm, the stroke of vehicle {}", vehicle.name),
    )?;
    // Clamp away the round-off of the unit change, so the command is never past the stroke.
    Ok((r_m_cm * CM).clamp(0.0, vehicle.movable.stroke_m))
}

fn bladder_volume(key: &str, cm3: f64, vehicle: &Vehicle) -> Result<f64, ScenarioError> {
    in_range(
        key,
        cm3,
        0.0,
        vehicle.bladder.capacity_m3 / CM3,
        false,
        &format!("cm³, the bladder of vehicle {}", vehicle.name),
    )?;
    Ok((cm3 * CM3).clamp(0.0, vehicle.bladder.capacity_m3))
}

/// Either `pwm` or `r_m_cm`, not both and not neither.
fn one_of<'a, T>(
    pwm: &'a Option<T>,
    cm: &'a Option<T>,
) -> Result<Result<&'a T, &'a T>, ScenarioError> {
    match (pwm, cm) {
        (Some(p), None) => Ok(Ok(p)),
        (None, Some(c)) => Ok(Err(c)),
        (Some(_), Some(_)) => Err(invalid(
            "movable_mass",
            "both pwm and r_m_cm",
            "one of `pwm` or `r_m_cm`",
        )),
        (None, None) => Err(invalid(
            "movable_mass",
            "neither pwm nor r_m_cm",
            "one of `pwm` or `r_m_cm`",
        )),
    }
}

/// (time, stroke position) changes of the mass program; `None` for the trim program.
fn mass_changes(
    p: &MassProgram,
    vehicle: &Vehicle,
) -> Result<Option<Vec<(f64, f64)>>, ScenarioError> {
    let list = |dwell_s: f64, positions: Vec<f64>| -> Vec<(f64, f64)> {
        positions
            .into_iter()
            .enumerate()
            .map(|(i, r)| (i as f64 * dwell_s, r))
            .collect()
    };
    Ok(Some(match p {
        MassProgram::Trim => return Ok(None),
        MassProgram::Hold { pwm, r_m_cm } => vec![(
            0.0,
            match one_of(pwm, r_m_cm)? {
                Ok(p) => pwm_position("movable_mass.pwm", *p, vehicle)?,
                Err(c) => cm_position("movable_mass.r_m_cm", *c, vehicle)?,
            },
        )],
        MassProgram::Steps {
            dwell_s,
            pwm,
            r_m_cm,
        } => {
            in_range("movable_mass.dwell_s", *dwell_s, 0.0, 1.0e6, true, "s")?;
            let positions = match one_of(pwm, r_m_cm)? {
                Ok(p) => p
                    .iter()
                    .enumerate()
                    .map(|(i, v)| pwm_position(&format!("movable_mass.pwm[{i}]"), *v, vehicle))
                    .collect::<Result<Vec<_>, _>>()?,
                Err(c) => c
                    .iter()
                    .enumerate()
                    .map(|(i, v)| cm_position(&format!("movable_mass.r_m_cm[{i}]"), *v, vehicle))
                    .collect::<Result<Vec<_>, _>>()?,
            };
            if positions.is_empty() {
                return Err(invalid(
                    "movable_mass",
                    "an empty list",
                    "at least one position",
                ));
            }
            list(*dwell_s, positions)
        }
        MassProgram::Staircase {
            from_pwm,
            to_pwm,
            step_pwm,
            dwell_s,
            and_back,
        } => {
            let from =
                pwm_position("movable_mass.from_pwm", *from_pwm, vehicle).map(|_| *from_pwm)?;
            let to = pwm_position("movable_mass.to_pwm", *to_pwm, vehicle).map(|_| *to_pwm)?;
            in_range(
                "movable_mass.step_pwm",
                *step_pwm,
                0.0,
                (to - from).abs().max(f64::MIN_POSITIVE),
                true,
                "counts (at most the span)",
            )?;
            in_range("movable_mass.dwell_s", *dwell_s, 0.0, 1.0e6, true, "s")?;
            let counts = MovableMassSpec::pwm_staircase(from, to, *step_pwm, *and_back);

            list(
                *dwell_s,
                counts
                    .into_iter()
                    .map(|c| vehicle.movable.position_for_pwm(c).0)
                    .collect(),
            )
        }
        MassProgram::Cycle {
            pwm,
            dwell_s,
            cycles,
        } => {
            if pwm.len() < 2 {
                return Err(invalid(
                    "movable_mass.pwm",
                    format!("{pwm:?}"),
                    "at least two values to cycle through",
                ));
            }
            if *cycles == 0 || *cycles > 100_000 {
                return Err(invalid("movable_mass.cycles", cycles, "1 to 100000"));
            }
            in_range("movable_mass.dwell_s", *dwell_s, 0.0, 1.0e6, true, "s")?;
            let one: Vec<f64> = pwm
                .iter()
                .enumerate()
                .map(|(i, v)| pwm_position(&format!("movable_mass.pwm[{i}]"), *v, vehicle))
                .collect::<Result<_, _>>()?;
            let mut positions: Vec<f64> = (0..*cycles).flat_map(|_| one.iter().copied()).collect();
            positions.push(one[0]);
            list(*dwell_s, positions)
        }
    }))
}

/// Merge the two programs' changes into one schedule of full commands.
fn merge(mass: &[(f64, f64)], ballast: &[(f64, f64)]) -> Vec<ScheduledCommand> {
    let mut times: Vec<f64> = mass.iter().chain(ballast).map(|c| c.0).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let latest = |changes: &[(f64, f64)], t: f64| {
        changes
            .iter()
            .take_while(|c| c.0 <= t)
            .last()
            .map_or(changes[0].1, |c| c.1)
    };
    times
        .into_iter()
        .map(|t| ScheduledCommand {
            t_s: t,
            commands: Commands {
                mass_position_m: latest(mass, t),
                bladder_volume_m3: latest(ballast, t),
            },
        })
        .collect()
}
