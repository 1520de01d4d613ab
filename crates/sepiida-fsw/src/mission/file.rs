//! The mission file: its schema as written, parsing, and validation against the vehicle and
//! the parameters into a [`Mission`].

use super::{GlidePlan, Mission, Step, StepKind};
use crate::control::ControllerKind;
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

const CM: f64 = 0.01;
const CM3: f64 = 1e-6;

/// Step `i` of the file, typed; errors name the step, its line, its kind and the key.
fn read_step(i: usize, mut table: toml::Table, text: &str) -> Result<StepFile, MissionError> {
    let line = step_line(text, i);
    // An unknown, missing or mistyped kind is an invalid input in the one form; a known
    // kind's table is the parser's to check, with its line.
    let kind_key = format!("step[{i}].kind");
    let kinds = StepKind::ALL.map(StepKind::file_name);
    // Not a string, or absent: the value as written, against the same set.
    let not_a_kind = |value: String| Invalid {
        value,
        ..Invalid::one_of(kind_key.clone(), "", &kinds)
    };
    let kind = match table.remove("kind") {
        Some(toml::Value::String(kind)) if kinds.contains(&kind.as_str()) => kind,
        Some(toml::Value::String(other)) => {
            return Err(invalid_at_line(
                Invalid::one_of(kind_key, &other, &kinds),
                line,
            ));
        }
        Some(other) => return Err(invalid_at_line(not_a_kind(other.to_string()), line)),
        None => return Err(invalid_at_line(not_a_kind("nothing".into()), line)),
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
                kind: StepKind::PwmStaircase,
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
                kind: StepKind::MassSteps,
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
                kind: StepKind::PwmCycle,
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
