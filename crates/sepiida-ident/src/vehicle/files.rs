//! The experiments of `sepiida ident vehicle` (and of `sepiida.ident_vehicle` in Python), read
//! from flight logs (MCAP, as `sepiida sitl` and `sepiida fly` write them) or from CSV files of
//! a characterisation routine.
//!
//! Every value is checked where it is read, and an error names the file, the record or line,
//! the field and what is allowed: a log from a vehicle is outside input. With
//! [`crate::glider::files`], the crate's only module that reads files; the model and the fit
//! take numbers only.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use sepiida_fsw::ModeKind;
use sepiida_log::{LogEnd, read_log};
use sepiida_model::Vehicle;
use serde_json::Value;
use thiserror::Error;

use super::experiment::{Experiment, InitialState, MIN_SAMPLES};
use crate::error::causes;

/// A file that cannot be read as experiments; the message names the file, the record or
/// line, the field and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct InputError {
    /// What is wrong, with its context first (`flight.mcap: `cycle` message 3: t = 1.2 s: …`).
    pub message: String,
    /// Whether the file could not be read at all (missing, no permission).
    pub unreadable: bool,
}

impl InputError {
    fn new(message: String) -> Self {
        Self {
            message,
            unreadable: false,
        }
    }

    /// The same error with `context` before it.
    fn context(self, context: impl std::fmt::Display) -> Self {
        Self {
            message: format!("{context}: {}", self.message),
            ..self
        }
    }
}

macro_rules! bail {
    ($($arg:tt)*) => {
        return Err(InputError::new(format!($($arg)*)))
    };
}

/// Every experiment of `files` (one per mission run of a log, one per CSV file), each error
/// prefixed with its file; a file given twice is refused. Logs are often all called
/// flight.mcap, each in its run's folder: then the experiments are labelled by path.
pub fn load_all(files: &[PathBuf], vehicle: &Vehicle) -> Result<Loaded, InputError> {
    let mut all = Loaded {
        experiments: Vec::new(),
        notes: Vec::new(),
    };
    let mut seen = BTreeSet::new();
    let names: BTreeSet<String> = files.iter().map(|p| label_of(p)).collect();
    let by_path = names.len() != files.len();
    for path in files {
        if !seen.insert(path.clone()) {
            bail!("{}: given twice", path.display());
        }
        let mut loaded = load(path, vehicle).map_err(|e| e.context(path.display()))?;
        if by_path {
            let (name, full) = (label_of(path), path.display().to_string());
            for e in &mut loaded.experiments {
                e.label = e.label.replacen(&name, &full, 1);
            }
        }
        all.experiments.extend(loaded.experiments);
        all.notes.extend(loaded.notes);
    }
    Ok(all)
}

/// What was read: the experiments and anything the reader should know.
pub struct Loaded {
    /// One experiment per mission run in the file (a CSV file holds one).
    pub experiments: Vec<Experiment>,
    /// Remarks for the summary (a truncated log, runs too short to fit).
    pub notes: Vec<String>,
}

/// Read `path`: a flight log if it ends in `.mcap`, else CSV. `vehicle` is the vehicle file
/// the flight software flew with: its eq. 29 calibration turns the logged stroke command
/// back into the PWM count the actuator was sent.
pub fn load(path: &Path, vehicle: &Vehicle) -> Result<Loaded, InputError> {
    let is_mcap = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let unreadable = |e: std::io::Error| InputError {
        message: format!("cannot read the file: {}", causes(&e)),
        unreadable: true,
    };
    if is_mcap {
        let bytes = std::fs::read(path).map_err(unreadable)?;
        from_log(&label_of(path), &bytes, vehicle)
    } else {
        let text = std::fs::read_to_string(path).map_err(unreadable)?;
        Ok(Loaded {
            experiments: vec![from_csv(&label_of(path), &text, vehicle)?],
            notes: Vec::new(),
        })
    }
}

/// A file's name, for labels.
pub fn label_of(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into(),
    )
}

/// One logged cycle, as far as the fit needs it.
struct Cycle {
    t_s: f64,
    mode: ModeKind,
    pitch_rad: f64,
    rate_rad_s: f64,
    depth_m: f64,
    mass_command_m: f64,
    mass_position_m: f64,
    bladder_command_m3: f64,
    bladder_volume_m3: f64,
}

/// The mode the characterisation routines run in: the records of a mission.
const MISSION_MODE: ModeKind = ModeKind::Mission;

/// A flight log: each unbroken run of `MISSION` cycles is one experiment.
pub fn from_log(label: &str, bytes: &[u8], vehicle: &Vehicle) -> Result<Loaded, InputError> {
    let log = read_log(bytes)
        .map_err(|e| InputError::new(format!("not a readable flight log: {}", causes(&e))))?;
    let mut notes = Vec::new();
    match &log.end {
        LogEnd::Complete => {}
        LogEnd::Truncated => notes.push(format!(
            "{label}: the log is cut short (the writer did not finish it); every whole chunk was used"
        )),
        LogEnd::Damaged(why) => notes.push(format!(
            "{label}: reading stopped at damaged bytes ({why}); the messages before them were used"
        )),
    }
    let mut cycles = Vec::new();
    for (n, m) in log.topic("cycle").enumerate() {
        cycles.push(cycle(&m.value).map_err(|e| e.context(format_args!("`cycle` message {n}")))?);
    }
    if cycles.is_empty() {
        bail!("the log has no `cycle` messages (is it a sepiida flight log?)");
    }
    let mut runs: Vec<Vec<Cycle>> = Vec::new();
    let mut in_mission = false;
    for c in cycles {
        let mission = c.mode == MISSION_MODE;
        if mission {
            if !in_mission {
                runs.push(Vec::new());
            }
            runs.last_mut().expect("a run was started").push(c);
        }
        in_mission = mission;
    }
    if runs.is_empty() {
        bail!("the log has no cycles in mode {MISSION_MODE}: no characterisation routine was run");
    }
    let numbered = runs.len() > 1;
    let mut experiments = Vec::new();
    for (k, run) in runs.into_iter().enumerate() {
        let name = if numbered {
            format!("{label}#{}", k + 1)
        } else {
            label.to_string()
        };
        if run.len() < MIN_SAMPLES {
            notes.push(format!(
                "{name}: a mission run of {} cycle(s) left out (at least {MIN_SAMPLES} needed)",
                run.len()
            ));
            continue;
        }
        experiments.push(experiment(name, &run, vehicle)?);
    }
    if experiments.is_empty() {
        bail!("no mission run in the log has the {MIN_SAMPLES} cycles a fit needs");
    }
    Ok(Loaded { experiments, notes })
}

/// The fields of one `cycle` record.
fn cycle(v: &Value) -> Result<Cycle, InputError> {
    let t_s = number(v, "/t_s", "t_s")?;
    let fields = || -> Result<Cycle, InputError> {
        let Some(mode) = v.pointer("/mode") else {
            bail!("field `mode` is missing");
        };
        // The log writes a mode by its serde name; an unknown one says which are known.
        let mode: ModeKind = serde_json::from_value(mode.clone())
            .map_err(|e| InputError::new(format!("field `mode`: {e}")))?;
        Ok(Cycle {
            t_s,
            pitch_rad: number(v, "/pitch/pitch_rad", "pitch.pitch_rad")?,
            rate_rad_s: number(v, "/pitch/rate_rad_s", "pitch.rate_rad_s")?,
            depth_m: number(v, "/depth/depth_m", "depth.depth_m")?,
            mass_command_m: number(v, "/mass_command_m", "mass_command_m")?,
            mass_position_m: optional(v, "/mass_position_m", "mass_position_m")?,
            bladder_command_m3: number(v, "/bladder_command_m3", "bladder_command_m3")?,
            bladder_volume_m3: optional(v, "/bladder_volume_m3", "bladder_volume_m3")?,
            mode,
        })
    };
    fields().map_err(|e| e.context(format_args!("t = {t_s} s")))
}

fn number(v: &Value, pointer: &str, name: &str) -> Result<f64, InputError> {
    match v.pointer(pointer) {
        None => bail!("field `{name}` is missing"),
        Some(x) => x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
            InputError::new(format!("field `{name}` = {x}: must be a finite number"))
        }),
    }
}

/// A field that may be null (a device that does not report it): NaN then.
fn optional(v: &Value, pointer: &str, name: &str) -> Result<f64, InputError> {
    match v.pointer(pointer) {
        None | Some(Value::Null) => Ok(f64::NAN),
        Some(_) => number(v, pointer, name),
    }
}

fn experiment(label: String, run: &[Cycle], vehicle: &Vehicle) -> Result<Experiment, InputError> {
    let first = &run[0];
    let mass = |c: &Cycle| c.mass_position_m;
    let has_mass = run.iter().any(|c| mass(c).is_finite());
    let e = Experiment {
        time_s: run.iter().map(|c| c.t_s).collect(),
        pwm: run
            .iter()
            .map(|c| vehicle.movable.pwm_for_position(c.mass_command_m))
            .collect(),
        bladder_command_m3: run.iter().map(|c| c.bladder_command_m3).collect(),
        pitch_rad: run.iter().map(|c| c.pitch_rad).collect(),
        pitch_rate_rad_s: Some(run.iter().map(|c| c.rate_rad_s).collect()),
        mass_position_m: has_mass.then(|| run.iter().map(mass).collect()),
        initial: InitialState {
            depth_m: first.depth_m,
            pitch_rad: first.pitch_rad,
            pitch_rate_rad_s: 0.0,
            mass_position_m: if first.mass_position_m.is_finite() {
                first.mass_position_m
            } else {
                first.mass_command_m
            },
            bladder_m3: if first.bladder_volume_m3.is_finite() {
                first.bladder_volume_m3
            } else {
                first.bladder_command_m3
            },
        },
        label,
    };
    e.validate().map_err(|e| InputError::new(causes(&e)))?;
    Ok(e)
}

/// The columns of a characterisation CSV file.
pub const CSV_COLUMNS: &str = "t_s, pwm, pitch_deg (required); pitch_rate_deg_s, \
mass_position_cm, bladder_command_cm3, depth_m (optional)";

/// A CSV file: a header naming the columns (any order), one row per sample, `#` comments;
/// an empty field or `nan` in a measured column is a missing sample. Without
/// `bladder_command_cm3` the bladder stays at the vehicle file's neutral volume; without
/// `depth_m` the vehicle is at 1 m.
pub fn from_csv(label: &str, text: &str, vehicle: &Vehicle) -> Result<Experiment, InputError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        bail!("no header line; expected the columns {CSV_COLUMNS}");
    };
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let known = [
        "t_s",
        "pwm",
        "pitch_deg",
        "pitch_rate_deg_s",
        "mass_position_cm",
        "bladder_command_cm3",
        "depth_m",
    ];
    for n in &names {
        if !known.contains(&n.as_str()) {
            bail!("line 1: unknown column `{n}`; the columns are {CSV_COLUMNS}");
        }
        if names.iter().filter(|m| *m == n).count() > 1 {
            bail!("line 1: column `{n}` appears twice");
        }
    }
    let col = |n: &str| names.iter().position(|m| m == n);
    for required in ["t_s", "pwm", "pitch_deg"] {
        if col(required).is_none() {
            bail!("line 1: no column `{required}`; the columns are {CSV_COLUMNS}");
        }
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            bail!(
                "line {line}: {} field(s) for the {} column(s) of the header",
                fields.len(),
                names.len()
            );
        }
        let mut row = Vec::with_capacity(fields.len());
        for (name, f) in names.iter().zip(&fields) {
            let measured = matches!(
                name.as_str(),
                "pitch_deg" | "pitch_rate_deg_s" | "mass_position_cm"
            );
            let x = if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                if !measured {
                    bail!(
                        "line {line}, column `{name}`: empty; only measured columns may miss a sample"
                    );
                }
                f64::NAN
            } else {
                f.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        InputError::new(format!(
                            "line {line}, column `{name}`: {f:?} is not a finite number"
                        ))
                    })?
            };
            row.push(x);
        }
        let t = row[col("t_s").expect("required")];
        if let Some(prev) = rows
            .last()
            .map(|r: &Vec<f64>| r[col("t_s").expect("required")])
            && t <= prev
        {
            bail!(
                "line {line}, column `t_s`: {t} s after {prev} s; times must increase from row to row"
            );
        }
        let pwm = row[col("pwm").expect("required")];
        let max = vehicle.movable.pwm_max;
        if !(0.0..=2.0 * max).contains(&pwm) {
            bail!(
                "line {line}, column `pwm`: {pwm} outside 0 ..= {} (twice the vehicle file's pwm_max)",
                2.0 * max
            );
        }
        rows.push(row);
    }
    if rows.len() < MIN_SAMPLES {
        bail!(
            "{} data row(s); at least {MIN_SAMPLES} are needed",
            rows.len()
        );
    }
    let series = |n: &str, scale: f64| {
        col(n).map(|c| rows.iter().map(|r| r[c] * scale).collect::<Vec<f64>>())
    };
    let deg = std::f64::consts::PI / 180.0;
    let pitch = series("pitch_deg", deg).expect("required");
    let mass = series("mass_position_cm", 0.01);
    let bladder = series("bladder_command_cm3", 1e-6)
        .unwrap_or_else(|| vec![vehicle.bladder.neutral_m3; rows.len()]);
    let pwm = series("pwm", 1.0).expect("required");
    let first_pitch = pitch.iter().copied().find(|p| p.is_finite()).unwrap_or(0.0);
    let first_mass = mass
        .as_ref()
        .and_then(|m| m.iter().copied().find(|x| x.is_finite()))
        .unwrap_or_else(|| vehicle.movable.position_for_pwm(pwm[0]).0);
    let depth = series("depth_m", 1.0).map_or(1.0, |d| d[0]);
    let e = Experiment {
        label: label.to_string(),
        time_s: series("t_s", 1.0).expect("required"),
        initial: InitialState {
            depth_m: depth,
            pitch_rad: first_pitch,
            pitch_rate_rad_s: 0.0,
            mass_position_m: first_mass,
            bladder_m3: bladder[0],
        },
        pwm,
        bladder_command_m3: bladder,
        pitch_rad: pitch,
        pitch_rate_rad_s: series("pitch_rate_deg_s", deg),
        mass_position_m: mass,
    };
    e.validate().map_err(|e| InputError::new(causes(&e)))?;
    Ok(e)
}
