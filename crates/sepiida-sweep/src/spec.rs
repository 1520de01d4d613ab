//! The sweep spec: a TOML file naming the base run, the parameters to vary and how, and
//! the metrics to keep. Everything is checked here, once, so that a typo costs nothing: every
//! error names the spec file, the field and what is allowed, in the one form of an invalid
//! input (`sepiida_model::validate`).
//!
//! The spec as written is `spec/file.rs`; a parameter's values and distribution are checked
//! in `spec/values.rs`, its key path in `spec/keys.rs`; this file holds the checked types and
//! the order of the checks.

mod file;
mod keys;
mod values;

use std::path::{Path, PathBuf};

use sepiida_fsw::params::Registry;
use sepiida_model::validate::{End, Invalid, check, quoted};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::{Scenario, paper_scenarios};
use toml::Table;

use file::SpecFile;
pub(crate) use keys::set_number;

/// A spec that cannot be used. Every variant names the spec (`sweep spec PATH`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("sweep spec {file}: cannot read the file: {message}")]
    Read {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
    /// Not TOML, or a table or key missing, unknown or of the wrong type: the parser's
    /// message, with the line.
    #[error("sweep spec {file}: {message}")]
    Parse {
        /// The spec file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A base file the spec names (vehicle, scenario, mission, parameters) cannot be read or
    /// is refused: its own message, after the spec and that file.
    #[error("sweep spec {file}: {base}: {message}")]
    Base {
        /// The spec file.
        file: String,
        /// The base file, e.g. `vehicle file ./rogue.toml`.
        base: String,
        /// Its error.
        message: String,
    },
    /// A value of the spec that is not allowed, its where the spec file.
    #[error(transparent)]
    Invalid(Invalid),
}

/// How the members' parameter values are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Every combination of each parameter's values (the first parameter varies slowest).
    Grid,
    /// Independent draws from each parameter's distribution.
    MonteCarlo,
    /// Latin hypercube: each parameter's range cut into `members` equally likely strata,
    /// one member in each, the strata paired at random across parameters.
    LatinHypercube,
}

/// A parameter's distribution (Monte Carlo, Latin hypercube).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform on [min, max].
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
    /// Log-normal: ln x is normal with mean ln(median) and standard deviation sigma.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// Standard deviation of ln x (> 0).
        sigma: f64,
    },
}

/// Which base document a key path points into.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A key of the vehicle file, e.g. `hydrodynamics.k_d0`.
    Vehicle(Vec<Segment>),
    /// A key of the scenario file, e.g. `initial.depth_m`.
    Scenario(Vec<Segment>),
    /// A key of the mission file, e.g. `step[1].depth_m`.
    Mission(Vec<Segment>),
    /// A flight-software parameter, e.g. `PIT_KP`.
    FlightSoftware(String),
}

/// One step of a key path: a table key, optionally followed by an array index (`step[1]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// The key.
    pub key: String,
    /// The array index after it, if any.
    pub index: Option<usize>,
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The key path as written, e.g. `vehicle.hydrodynamics.k_d0`; also its Parquet column.
    pub key: String,
    /// Where it points.
    pub target: Target,
    /// The base value is an integer: drawn values are rounded to the nearest one.
    pub integer: bool,
    /// Grid values (grid method).
    pub values: Vec<f64>,
    /// Distribution (Monte Carlo and Latin hypercube).
    pub distribution: Option<Distribution>,
}

/// What a metric computes over a member's time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricKind {
    /// The last sample's value.
    Final,
    /// The smallest sample.
    Min,
    /// The largest sample.
    Max,
    /// The mean over the samples.
    Mean,
    /// √(mean (column − reference)²) over the samples where both are numbers.
    RmsError,
}

/// One metric column of the results.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// Its column name in the results.
    pub name: String,
    /// What it computes.
    pub kind: MetricKind,
    /// Index of the time-series column it reads.
    pub column: usize,
    /// Index of the reference column (RMS error only).
    pub reference: Option<usize>,
}

/// What each member runs: an open-loop scenario, or a mission flown by the flight software.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A scenario (`sepiida simulate`).
    Scenario {
        /// The scenario's TOML document.
        doc: Table,
        /// Where it came from, for messages.
        origin: String,
    },
    /// A mission in SITL (`sepiida sitl`).
    Mission {
        /// The mission's TOML document.
        doc: Table,
        /// Where it came from.
        origin: String,
        /// The time cap (s), if the spec sets one.
        max_duration_s: Option<f64>,
    },
}

/// A checked sweep spec, with its base documents loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// The spec's text (kept in the results, so that a file says what made it).
    pub text: String,
    /// The spec file, for messages.
    pub origin: String,
    /// Sweep name.
    pub name: String,
    /// How members are chosen.
    pub method: Method,
    /// Root seed.
    pub seed: u64,
    /// Number of members.
    pub members: u64,
    /// The vehicle's TOML document.
    pub vehicle_doc: Table,
    /// Where the vehicle came from.
    pub vehicle_origin: String,
    /// The scenario or the mission.
    pub base: Base,
    /// Flight-software parameters before the varied ones (SITL).
    pub params: Registry,
    /// Varied parameters.
    pub parameters: Vec<Parameter>,
    /// Metric columns.
    pub metrics: Vec<Metric>,
    /// The time-series columns that metrics may name.
    pub columns: Vec<String>,
    /// The decimated time series to keep per member (`[series]`), if any.
    pub series: Option<Series>,
}

/// `[series]`: each member's time series, decimated, written beside the results
/// (`series.parquet`: one row per kept sample, the member's index first).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Keep a sample every this many seconds (the first sample, then the first at or after
    /// each multiple of it from there).
    pub every_s: f64,
    /// Indices into [`Spec::columns`] of the columns kept, in the spec's order; `time_s` is
    /// always the first.
    pub columns: Vec<usize>,
}

/// The columns a SITL member's metrics may name (truth and the flight software's view).
pub const SITL_COLUMNS: [&str; 10] = [
    "time_s",
    "x_m",
    "depth_m",
    "pitch_deg",
    "pitch_rate_deg_s",
    "r_m_cm",
    "r_m_command_cm",
    "bladder_cm3",
    "pitch_reference_deg",
    "depth_estimate_m",
];

/// Most members one sweep may have (a guard against a grid that would never end).
pub const MAX_MEMBERS: u64 = 100_000_000;

impl Spec {
    /// Read and check the spec file at `path`; relative paths in it are relative to its
    /// folder.
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Read {
            file: origin.clone(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&text, &origin, dir)
    }

    /// Check a spec's text. `origin` names it in messages (`sweep spec ORIGIN`); relative
    /// paths in it are taken from `base_dir`. Base files may also be built-in names: no
    /// `vehicle` is the paper vehicle, and `scenario = "fig15-pwm-staircase"` the built-in
    /// paper scenario.
    pub fn from_toml_str(text: &str, origin: &str, base_dir: &Path) -> Result<Self, SpecError> {
        let at = format!("sweep spec {origin}");
        let bad = |e: Invalid| SpecError::Invalid(e.at(&at));
        let base_err = |base: &str, e: &dyn std::fmt::Display| SpecError::Base {
            file: origin.to_string(),
            base: base.to_string(),
            message: e.to_string().trim_end().to_string(),
        };
        let file: SpecFile = toml::from_str(text).map_err(|e| SpecError::Parse {
            file: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let s = &file.sweep;
        if s.name.is_empty()
            || !s
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(bad(Invalid::new(
                "sweep.name",
                quoted(&s.name),
                "letters, digits, '-' and '_', not empty",
            )));
        }
        let method = match s.method.as_str() {
            "grid" => Method::Grid,
            "monte-carlo" => Method::MonteCarlo,
            "latin-hypercube" => Method::LatinHypercube,
            other => {
                return Err(bad(Invalid::one_of(
                    "sweep.method",
                    other,
                    &["grid", "monte-carlo", "latin-hypercube"],
                )));
            }
        };

        // The base documents.
        let read_base = |what: &str, rel: &str| -> Result<(String, String), SpecError> {
            let path: PathBuf = base_dir.join(rel);
            let named = format!("{what} {}", path.display());
            std::fs::read_to_string(&path)
                .map(|t| (t, named.clone()))
                .map_err(|e| base_err(&named, &format!("cannot read the file: {e}")))
        };
        let (vehicle_text, vehicle_origin) = match &s.vehicle {
            None => (
                PAPER_VEHICLE_TOML.to_string(),
                "built-in vehicles/sepiida.toml".to_string(),
            ),
            Some(rel) => read_base("vehicle file", rel)?,
        };
        let vehicle =
            Vehicle::from_toml_str(&vehicle_text).map_err(|e| base_err(&vehicle_origin, &e))?;
        let vehicle_doc = parse_doc(&vehicle_text, &vehicle_origin, origin)?;

        let mut params = Registry::default();
        if let Some(rel) = &s.params {
            let (t, o) = read_base("parameter file", rel)?;
            params = Registry::from_toml(&t).map_err(|e| base_err(&o, &e))?;
        }

        let base = match (&s.scenario, &s.mission) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(bad(Invalid::new(
                    "sweep.scenario",
                    s.scenario.as_deref().map_or("nothing".into(), quoted),
                    "exactly one of sweep.scenario and sweep.mission",
                )
                .because("an open-loop run, or the flight software in SITL")));
            }
            (Some(name), None) => {
                let builtin = paper_scenarios::ALL
                    .iter()
                    .find(|(f, _)| *f == name || f.strip_suffix(".toml") == Some(name));
                let path = base_dir.join(name);
                let (text, sorigin) = match builtin {
                    Some((f, t)) if !path.is_file() => {
                        (t.to_string(), format!("built-in scenarios/paper/{f}"))
                    }
                    _ => read_base("scenario file", name)?,
                };
                Scenario::from_toml_str(&text, &vehicle).map_err(|e| base_err(&sorigin, &e))?;
                if let Some(d) = s.max_duration_s {
                    return Err(bad(Invalid::new(
                        "sweep.max_duration_s",
                        d,
                        "absent with sweep.scenario",
                    )
                    .because("a scenario has its own duration_s")));
                }
                Base::Scenario {
                    doc: parse_doc(&text, &sorigin, origin)?,
                    origin: sorigin,
                }
            }
            (None, Some(rel)) => {
                let (text, morigin) = read_base("mission file", rel)?;
                sepiida_fsw::Mission::from_toml_str(&text, &vehicle, params.values())
                    .map_err(|e| base_err(&morigin, &e))?;
                if let Some(d) = s.max_duration_s {
                    check(
                        "sweep.max_duration_s",
                        d,
                        End::Open(0.0),
                        End::Open(f64::INFINITY),
                        "s",
                    )
                    .map_err(bad)?;
                }
                Base::Mission {
                    doc: parse_doc(&text, &morigin, origin)?,
                    origin: morigin,
                    max_duration_s: s.max_duration_s,
                }
            }
        };

        let mut parameters = Vec::new();
        for (i, p) in file.parameters.iter().enumerate() {
            let f = |name: &str| format!("parameter[{i}].{name}");
            if parameters.iter().any(|q: &Parameter| q.key == p.key) {
                return Err(bad(Invalid::new(
                    f("key"),
                    quoted(&p.key),
                    "a key no other [[parameter]] varies",
                )));
            }
            let (target, integer) =
                keys::resolve_key(&f("key"), &p.key, &vehicle_doc, &base).map_err(bad)?;
            let mut param = Parameter {
                key: p.key.clone(),
                target,
                integer,
                values: Vec::new(),
                distribution: None,
            };
            match method {
                Method::Grid => param.values = values::grid_values(p, &f).map_err(bad)?,
                Method::MonteCarlo | Method::LatinHypercube => {
                    param.distribution = Some(values::distribution(p, &f).map_err(bad)?);
                }
            }
            parameters.push(param);
        }
        if parameters.is_empty() {
            return Err(bad(Invalid::new(
                "parameter",
                "[]",
                "at least one [[parameter]]",
            )
            .because("a sweep varies at least one key")));
        }

        let members = match method {
            Method::Grid => {
                if let Some(n) = s.members {
                    return Err(bad(Invalid::new(
                        "sweep.members",
                        n,
                        "absent for method = \"grid\"",
                    )
                    .because("a grid has as many members as combinations of its values")));
                }
                let combinations = parameters
                    .iter()
                    .fold(1u128, |n, p| n.saturating_mul(p.values.len() as u128));
                if combinations > u128::from(MAX_MEMBERS) {
                    return Err(bad(Invalid::new(
                        "parameter",
                        format!("a grid of {combinations} combinations"),
                        format!("at most {MAX_MEMBERS} combinations"),
                    )));
                }
                combinations as u64
            }
            _ => {
                let allowed = format!("[1, {MAX_MEMBERS}]");
                match s.members {
                    Some(n) if (1..=MAX_MEMBERS).contains(&n) => n,
                    Some(n) => return Err(bad(Invalid::new("sweep.members", n, allowed))),
                    None => {
                        return Err(bad(Invalid::new("sweep.members", "nothing", allowed)
                            .because("how many members to draw")));
                    }
                }
            }
        };

        let columns: Vec<String> = match &base {
            Base::Scenario { .. } => sepiida_sim::columns::columns(&vehicle)
                .iter()
                .map(|c| c.header.to_string())
                .collect(),
            Base::Mission { .. } => SITL_COLUMNS.iter().map(|c| c.to_string()).collect(),
        };
        let column_of = |key: String, name: &str| {
            columns
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| bad(Invalid::one_of(key, name, &columns)))
        };
        let mut metrics = Vec::new();
        for (i, m) in file.metrics.iter().enumerate() {
            let f = |name: &str| format!("metric[{i}].{name}");
            if !m
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
                || m.name.is_empty()
            {
                return Err(bad(Invalid::new(
                    f("name"),
                    quoted(&m.name),
                    "letters, digits and '_', not empty",
                )));
            }
            if crate::output::FIXED_COLUMNS.contains(&m.name.as_str())
                || parameters.iter().any(|p| p.key == m.name)
                || metrics.iter().any(|q: &Metric| q.name == m.name)
            {
                return Err(bad(Invalid::new(
                    f("name"),
                    quoted(&m.name),
                    "a name that is not yet a column of the results",
                )));
            }
            let kind = match m.kind.as_str() {
                "final" => MetricKind::Final,
                "min" => MetricKind::Min,
                "max" => MetricKind::Max,
                "mean" => MetricKind::Mean,
                "rms-error" => MetricKind::RmsError,
                other => {
                    return Err(bad(Invalid::one_of(
                        f("kind"),
                        other,
                        &["final", "min", "max", "mean", "rms-error"],
                    )));
                }
            };
            let column = column_of(f("column"), &m.column)?;
            let reference = match (kind, &m.reference) {
                (MetricKind::RmsError, Some(r)) => Some(column_of(f("reference"), r)?),
                (MetricKind::RmsError, None) => {
                    return Err(bad(Invalid::new(f("reference"), "nothing", "a column")
                        .because("rms-error needs the column it tracks")));
                }
                (_, Some(r)) => {
                    return Err(bad(Invalid::new(
                        f("reference"),
                        quoted(r),
                        "absent unless kind = \"rms-error\"",
                    )));
                }
                (_, None) => None,
            };
            metrics.push(Metric {
                name: m.name.clone(),
                kind,
                column,
                reference,
            });
        }

        let series = match &file.series {
            None => None,
            Some(t) => {
                check(
                    "series.every_s",
                    t.every_s,
                    End::Open(0.0),
                    End::Open(f64::INFINITY),
                    "s",
                )
                .map_err(bad)?;
                if t.columns.is_empty() {
                    return Err(bad(Invalid::new(
                        "series.columns",
                        "[]",
                        format!("one or more of \"{}\"", columns.join("\", \"")),
                    )
                    .because("time_s is always kept")));
                }
                let mut kept = vec![0];
                for (i, c) in t.columns.iter().enumerate() {
                    let k = column_of(format!("series.columns[{i}]"), c)?;
                    if !kept.contains(&k) {
                        kept.push(k);
                    }
                }
                Some(Series {
                    every_s: t.every_s,
                    columns: kept,
                })
            }
        };

        Ok(Spec {
            text: text.to_string(),
            origin: origin.to_string(),
            name: s.name.clone(),
            method,
            seed: s.seed,
            members,
            vehicle_doc,
            vehicle_origin,
            base,
            params,
            parameters,
            metrics,
            columns,
            series,
        })
    }
}

/// A base file's text as a TOML document, for setting the members' values in it.
fn parse_doc(text: &str, doc_origin: &str, origin: &str) -> Result<Table, SpecError> {
    text.parse::<Table>().map_err(|e| SpecError::Base {
        file: origin.to_string(),
        base: doc_origin.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}
