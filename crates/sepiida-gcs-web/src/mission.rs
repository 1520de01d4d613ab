//! Missions on the shore: the check the editor runs as the operator types (the one
//! `sepiida mission check` and the vehicle run: [`Mission::from_toml_str`] against the
//! vehicle file and the parameters), with the line each error points at, and the
//! prediction: the mission flown in lockstep SITL before it is sent.

use std::time::{Duration, Instant};

use sepiida_fsw::Mode;
use sepiida_fsw::mission::{Mission, MissionError, StepKind};
use sepiida_fsw::params::Registry;
use sepiida_model::{Vehicle, idx};
use sepiida_sim::sitl::{Sitl, SitlConfig};
use serde::Serialize;

use crate::station::round;

/// Largest mission text accepted (the vehicle's own limit is far above any real mission;
/// this bounds what a browser can make the server parse).
pub const MAX_MISSION_BYTES: usize = 64 * 1024;
/// Most simulated time a prediction covers (s): a day-long mission is predicted for its
/// first six hours, and the answer says so.
pub const PREDICT_MAX_SIM_S: f64 = 6.0 * 3600.0;
/// Most wall time a prediction may take, whatever the mission.
pub const PREDICT_MAX_WALL: Duration = Duration::from_secs(20);
/// Points per predicted series sent to the browser.
pub const PREDICT_POINTS: usize = 4000;

/// One problem with a mission text.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Problem {
    /// The checker's message (names the key, the value and the allowed range).
    pub message: String,
    /// The dotted key (`step[1].amplitude_deg`), for value errors.
    pub key: Option<String>,
    /// 1-based line the error points at, when it can be found.
    pub line: Option<usize>,
}

/// One step as the editor's summary shows it.
#[derive(Debug, Clone, Serialize)]
pub struct StepSummary {
    /// Kind (`dive`, `pitch_sine`, …).
    pub kind: StepKind,
}

/// A mission that passed the check.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Its name.
    pub name: String,
    /// Its description.
    pub description: Option<String>,
    /// Declared time limit (s).
    pub time_limit_s: f64,
    /// Tares at the start.
    pub tare_at_start: bool,
    /// Its steps.
    pub steps: Vec<StepSummary>,
}

/// Check `text` against `vehicle` and `params`.
pub fn check(text: &str, vehicle: &Vehicle, params: &Registry) -> Result<Mission, Problem> {
    if text.len() > MAX_MISSION_BYTES {
        return Err(Problem {
            message: format!(
                "the mission is {} bytes; at most {MAX_MISSION_BYTES} are accepted",
                text.len()
            ),
            key: None,
            line: None,
        });
    }
    Mission::from_toml_str(text, vehicle, params.values()).map_err(|e| problem(text, &e))
}

/// What the editor shows of a valid mission.
pub fn summary(m: &Mission) -> Summary {
    Summary {
        name: m.name.clone(),
        description: m.description.clone(),
        time_limit_s: m.time_limit_s,
        tare_at_start: m.tare_at_start,
        steps: m
            .steps
            .iter()
            .map(|s| StepSummary { kind: s.kind() })
            .collect(),
    }
}

fn problem(text: &str, e: &MissionError) -> Problem {
    let message = e.to_string();
    match e {
        MissionError::Parse(p) => Problem {
            line: p
                .span()
                .map(|s| line_at(text, s.start))
                .or_else(|| parse_error_line(&message)),
            key: None,
            message,
        },
        MissionError::Step { index, line, .. } => {
            let key = format!("step[{index}]");
            Problem {
                line: line.or_else(|| locate(text, &key)),
                key: Some(key),
                message,
            }
        }
        MissionError::Invalid(invalid) => Problem {
            line: locate(text, &invalid.key),
            key: Some(invalid.key.clone()),
            message,
        },
    }
}

/// The line (from 1) of byte `offset` of `text`.
fn line_at(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The line of a TOML parse error (`TOML parse error at line 3, column 5`).
fn parse_error_line(message: &str) -> Option<usize> {
    let rest = &message[message.find("line ")? + 5..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// The line that sets `key` (`mission.name`, `step[2].bottom_m`, `step`): the key's line
/// inside the right table, else the table's header. A plain scan of the text, which is
/// enough for the files `[mission]` + `[[step]]` missions are (no inline tables).
pub fn locate(text: &str, key: &str) -> Option<usize> {
    let (table, field) = key.split_once('.').unwrap_or((key, ""));
    let (table, index) = match table.strip_prefix("step[") {
        Some(rest) => ("step", rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (table, None),
    };
    let mut in_table = false;
    let mut steps_seen = 0usize;
    let mut header_line = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line.trim_matches(|c| c == '[' || c == ']').trim();
            in_table = if line.starts_with("[[") && name == "step" {
                steps_seen += 1;
                table == "step" && index.is_none_or(|n| steps_seen == n + 1)
            } else {
                name == table
            };
            if in_table && header_line.is_none() {
                header_line = Some(i + 1);
            }
            continue;
        }
        if in_table && !field.is_empty() {
            let lhs = line.split('=').next().unwrap_or("").trim();
            if line.contains('=') && lhs.trim_matches('"') == field {
                return Some(i + 1);
            }
        }
    }
    header_line
}

/// What a prediction gives the browser.
#[derive(Debug, Clone, Serialize)]
pub struct Prediction {
    /// Mission time (s) from the start.
    pub t_s: Vec<f64>,
    /// True depth (m).
    pub depth_m: Vec<f64>,
    /// True pitch (deg).
    pub pitch_deg: Vec<f64>,
    /// Pitch reference (deg), None where no pitch controller runs.
    pub pitch_ref_deg: Vec<Option<f64>>,
    /// How it ended: `complete`, `aborted: REASON …`, `time cap …`, or where it stopped.
    pub end: String,
    /// Whether the mission completes in the prediction.
    pub completes: bool,
    /// Simulated seconds.
    pub simulated_s: f64,
    /// Wall time of the run (ms).
    pub wall_ms: f64,
    /// Depth it started at (m).
    pub start_depth_m: f64,
    /// Deepest predicted depth (m).
    pub max_depth_m: f64,
}

/// Fly `mission` in lockstep SITL from `start_depth_m` (the vehicle's depth now, when
/// known), with the parameters the vehicle flies with.
pub fn predict(
    vehicle: &Vehicle,
    mission: Mission,
    params: Registry,
    start_depth_m: Option<f64>,
) -> Prediction {
    let mut cfg = SitlConfig::new(vehicle.clone(), mission, params);
    if let Some(d) = start_depth_m.filter(|d| d.is_finite()) {
        cfg.initial_depth_m = d.clamp(0.0, 100.0);
    }
    let ours = PREDICT_MAX_SIM_S < cfg.max_duration_s;
    let cap = cfg.max_duration_s.min(PREDICT_MAX_SIM_S);
    let start_depth_m = cfg.initial_depth_m;
    let mut sitl = Sitl::new(cfg);
    let started = Instant::now();
    let mut rows: Vec<(f64, f64, f64, Option<f64>)> = Vec::new();
    let end;
    let mut completes = false;
    loop {
        let (rec, truth) = match sitl.step() {
            Ok(x) => x,
            Err(e) => {
                end = format!("the simulation failed: {e}");
                break;
            }
        };
        rows.push((
            rec.t_s,
            truth.state[idx::Z],
            truth.state[idx::THETA].to_degrees(),
            rec.reference.map(|r| r.pitch_rad.to_degrees()),
        ));
        let at_surface = truth.state[idx::Z] <= 0.0;
        match sitl.flight_software().mode() {
            Mode::Complete => {
                completes = true;
                end = "complete".to_string();
                break;
            }
            Mode::Surfaced(r) | Mode::Abort(r) if at_surface => {
                end = format!("aborted: {r}, then at the surface");
                break;
            }
            m if rec.t_s >= cap => {
                end = if ours {
                    format!("stopped at {cap} s of simulated time (mode {})", m.name())
                } else {
                    format!("time cap at {cap:.0} s (mode {})", m.name())
                };
                break;
            }
            _ => {}
        }
        if rows.len().is_multiple_of(5000) && started.elapsed() > PREDICT_MAX_WALL {
            end = format!(
                "stopped after {} s of wall time at {:.0} s of simulated time",
                PREDICT_MAX_WALL.as_secs(),
                rec.t_s
            );
            break;
        }
    }
    let wall_ms = started.elapsed().as_secs_f64() * 1000.0;
    let stride = rows.len().div_ceil(PREDICT_POINTS).max(1);
    let mut p = Prediction {
        t_s: Vec::new(),
        depth_m: Vec::new(),
        pitch_deg: Vec::new(),
        pitch_ref_deg: Vec::new(),
        simulated_s: rows.last().map_or(0.0, |r| r.0),
        max_depth_m: rows.iter().map(|r| r.1).fold(0.0, f64::max),
        end,
        completes,
        wall_ms: round(wall_ms, 1),
        start_depth_m,
    };
    let last = rows.len().saturating_sub(1);
    for (i, r) in rows.iter().enumerate() {
        // Every stride-th cycle and the last one, so the end shows where it ends.
        if i % stride == 0 || i == last {
            p.t_s.push(round(r.0, 2));
            p.depth_m.push(round(r.1, 3));
            p.pitch_deg.push(round(r.2, 2));
            p.pitch_ref_deg.push(r.3.map(|v| round(v, 2)));
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_model::PAPER_VEHICLE_TOML;

    const SINE: &str = "[mission]\nname = \"s\"\ntime_limit_s = 100\n\n[[step]]\nkind = \"hold_pitch\"\npitch_deg = 0.0\nduration_s = 5.0\ncontroller = \"pid\"\n\n[[step]]\nkind = \"pitch_sine\"\namplitude_deg = 95.0\nperiod_s = 60.0\ncycles = 1\ncontroller = \"pid\"\n";

    fn vehicle() -> Vehicle {
        Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
    }

    #[test]
    fn a_value_error_points_at_its_line() {
        let p = check(SINE, &vehicle(), &Registry::default()).unwrap_err();
        assert_eq!(p.key.as_deref(), Some("step[1].amplitude_deg"));
        assert_eq!(p.line, Some(13), "{p:?}");
        assert!(p.message.contains("amplitude_deg"), "{p:?}");
    }

    #[test]
    fn a_syntax_error_points_at_its_line() {
        let text = SINE.replace("cycles = 1", "cycles = = 1");
        let p = check(&text, &vehicle(), &Registry::default()).unwrap_err();
        assert_eq!(p.line, Some(15), "{p:?}");
    }

    #[test]
    fn keys_are_found_in_the_right_table() {
        let t = "[mission]\nname = \"x\"\n[[step]]\nkind = \"wait\"\nduration_s = 1\n[[step]]\nkind = \"wait\"\nduration_s = -1\n";
        assert_eq!(locate(t, "mission.name"), Some(2));
        assert_eq!(locate(t, "step[1].duration_s"), Some(8));
        assert_eq!(locate(t, "step[0].duration_s"), Some(5));
        // A key that is missing: the table's header.
        assert_eq!(locate(t, "step[1].cycles"), Some(6));
        assert_eq!(locate(t, "step"), Some(3));
        assert_eq!(locate(t, "nothing.here"), None);
    }

    #[test]
    fn too_large_a_text_is_refused_before_parsing() {
        let big = "#".repeat(MAX_MISSION_BYTES + 1);
        let p = check(&big, &vehicle(), &Registry::default()).unwrap_err();
        assert!(p.message.contains("at most"), "{p:?}");
    }
}
