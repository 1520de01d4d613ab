//! The sweep spec: a TOML file naming the base run, the parameters to vary and how, and
//! the metrics to keep. Everything is checked here, once, so that a typo costs nothing: every
//! error names the spec file, the field and what is allowed.

use std::path::{Path, PathBuf};

use sepiida_fsw::params::Registry;
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::{Scenario, paper_scenarios};
use serde::Deserialize;
use toml::{Table, Value};

/// A spec that cannot be used, with the file, the field and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {message}")]
    Read {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
    /// A field is missing, of the wrong type or out of range.
    #[error("{file}: {field}: {message}")]
    Invalid {
        /// The spec file (or the base file the field points into).
        file: String,
        /// The field, e.g. `parameter[1].sd`.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    sweep: SweepSection,
    #[serde(default, rename = "parameter")]
    parameters: Vec<ParameterSection>,
    #[serde(default, rename = "metric")]
    metrics: Vec<MetricSection>,
    series: Option<SeriesSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesSection {
    every_s: f64,
    columns: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSection {
    name: String,
    method: String,
    #[serde(default = "default_seed")]
    seed: u64,
    members: Option<u64>,
    vehicle: Option<String>,
    scenario: Option<String>,
    mission: Option<String>,
    params: Option<String>,
    max_duration_s: Option<f64>,
}

fn default_seed() -> u64 {
    1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterSection {
    key: String,
    distribution: Option<String>,
    values: Option<Vec<f64>>,
    min: Option<f64>,
    max: Option<f64>,
    count: Option<u64>,
    mean: Option<f64>,
    sd: Option<f64>,
    median: Option<f64>,
    sigma: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricSection {
    name: String,
    kind: String,
    column: String,
    reference: Option<String>,
}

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

    /// Check a spec's text. `origin` names it in messages; relative paths in it are taken
    /// from `base_dir`. Base files may also be built-in names: no `vehicle` is the paper
    /// vehicle, and `scenario = "fig15-pwm-staircase"` the built-in paper scenario.
    pub fn from_toml_str(text: &str, origin: &str, base_dir: &Path) -> Result<Self, SpecError> {
        let bad = |field: &str, message: String| SpecError::Invalid {
            file: origin.to_string(),
            field: field.to_string(),
            message,
        };
        let file: SpecFile = toml::from_str(text).map_err(|e| SpecError::Invalid {
            file: origin.to_string(),
            field: "(syntax)".into(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let s = &file.sweep;
        if s.name.is_empty()
            || !s
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(bad(
                "sweep.name",
                format!(
                    "{:?}: allowed are letters, digits, '-' and '_' (not empty)",
                    s.name
                ),
            ));
        }
        let method = match s.method.as_str() {
            "grid" => Method::Grid,
            "monte-carlo" => Method::MonteCarlo,
            "latin-hypercube" => Method::LatinHypercube,
            other => {
                return Err(bad(
                    "sweep.method",
                    format!(
                        "{other:?}: allowed are \"grid\", \"monte-carlo\", \"latin-hypercube\""
                    ),
                ));
            }
        };

        // The base documents.
        let read_base = |field: &str, rel: &str| -> Result<(String, String), SpecError> {
            let path: PathBuf = base_dir.join(rel);
            std::fs::read_to_string(&path)
                .map(|t| (t, path.display().to_string()))
                .map_err(|e| bad(field, format!("cannot read {}: {e}", path.display())))
        };
        let (vehicle_text, vehicle_origin) = match &s.vehicle {
            None => (
                PAPER_VEHICLE_TOML.to_string(),
                "built-in vehicles/sepiida.toml".to_string(),
            ),
            Some(rel) => read_base("sweep.vehicle", rel)?,
        };
        let vehicle = Vehicle::from_toml_str(&vehicle_text)
            .map_err(|e| bad("sweep.vehicle", format!("{vehicle_origin}: {e}")))?;
        let vehicle_doc = parse_doc(&vehicle_text, &vehicle_origin, "sweep.vehicle", origin)?;

        let mut params = Registry::default();
        if let Some(rel) = &s.params {
            let (t, o) = read_base("sweep.params", rel)?;
            params =
                Registry::from_toml(&t).map_err(|e| bad("sweep.params", format!("{o}: {e}")))?;
        }

        let base = match (&s.scenario, &s.mission) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(bad(
                    "sweep.scenario",
                    "give exactly one of sweep.scenario (an open-loop run) and sweep.mission \
                     (the flight software in SITL)"
                        .into(),
                ));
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
                    _ => read_base("sweep.scenario", name)?,
                };
                Scenario::from_toml_str(&text, &vehicle)
                    .map_err(|e| bad("sweep.scenario", format!("{sorigin}: {e}")))?;
                if s.max_duration_s.is_some() {
                    return Err(bad(
                        "sweep.max_duration_s",
                        "only for a mission; a scenario has its own duration_s".into(),
                    ));
                }
                Base::Scenario {
                    doc: parse_doc(&text, &sorigin, "sweep.scenario", origin)?,
                    origin: sorigin,
                }
            }
            (None, Some(rel)) => {
                let (text, morigin) = read_base("sweep.mission", rel)?;
                sepiida_fsw::Mission::from_toml_str(&text, &vehicle, params.values())
                    .map_err(|e| bad("sweep.mission", format!("{morigin}: {e}")))?;
                if let Some(d) = s.max_duration_s
                    && !(d.is_finite() && d > 0.0)
                {
                    return Err(bad(
                        "sweep.max_duration_s",
                        format!("{d}: allowed is a time > 0 s"),
                    ));
                }
                Base::Mission {
                    doc: parse_doc(&text, &morigin, "sweep.mission", origin)?,
                    origin: morigin,
                    max_duration_s: s.max_duration_s,
                }
            }
        };

        let mut parameters = Vec::new();
        for (i, p) in file.parameters.iter().enumerate() {
            let f = |name: &str| format!("parameter[{i}].{name}");
            if parameters.iter().any(|q: &Parameter| q.key == p.key) {
                return Err(bad(&f("key"), format!("{:?} is varied twice", p.key)));
            }
            let (target, integer) =
                resolve_key(&p.key, &vehicle_doc, &base).map_err(|m| bad(&f("key"), m))?;
            let mut param = Parameter {
                key: p.key.clone(),
                target,
                integer,
                values: Vec::new(),
                distribution: None,
            };
            match method {
                Method::Grid => {
                    param.values = grid_values(p).map_err(|(field, m)| bad(&f(field), m))?;
                }
                Method::MonteCarlo | Method::LatinHypercube => {
                    param.distribution =
                        Some(distribution(p).map_err(|(field, m)| bad(&f(field), m))?);
                }
            }
            parameters.push(param);
        }
        if parameters.is_empty() {
            return Err(bad(
                "parameter",
                "no [[parameter]]: a sweep varies at least one key".into(),
            ));
        }

        let members = match method {
            Method::Grid => {
                if s.members.is_some() {
                    return Err(bad(
                        "sweep.members",
                        "a grid has as many members as combinations of its values; leave \
                         members out"
                            .into(),
                    ));
                }
                parameters
                    .iter()
                    .try_fold(1u64, |n, p| n.checked_mul(p.values.len() as u64))
                    .filter(|n| *n <= MAX_MEMBERS)
                    .ok_or_else(|| {
                        bad(
                            "parameter",
                            format!("the grid has more than {MAX_MEMBERS} combinations"),
                        )
                    })?
            }
            _ => match s.members {
                Some(n) if (1..=MAX_MEMBERS).contains(&n) => n,
                Some(n) => {
                    return Err(bad(
                        "sweep.members",
                        format!("{n}: allowed is 1 to {MAX_MEMBERS}"),
                    ));
                }
                None => {
                    return Err(bad(
                        "sweep.members",
                        "missing: how many members to draw (1 to 100000000)".into(),
                    ));
                }
            },
        };

        let columns: Vec<String> = match &base {
            Base::Scenario { .. } => sepiida_sim::columns::columns(&vehicle)
                .iter()
                .map(|c| c.header.to_string())
                .collect(),
            Base::Mission { .. } => SITL_COLUMNS.iter().map(|c| c.to_string()).collect(),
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
                return Err(bad(
                    &f("name"),
                    format!("{:?}: allowed are letters, digits and '_'", m.name),
                ));
            }
            if crate::output::FIXED_COLUMNS.contains(&m.name.as_str())
                || parameters.iter().any(|p| p.key == m.name)
                || metrics.iter().any(|q: &Metric| q.name == m.name)
            {
                return Err(bad(
                    &f("name"),
                    format!("{:?} is already a column of the results", m.name),
                ));
            }
            let kind = match m.kind.as_str() {
                "final" => MetricKind::Final,
                "min" => MetricKind::Min,
                "max" => MetricKind::Max,
                "mean" => MetricKind::Mean,
                "rms-error" => MetricKind::RmsError,
                other => {
                    return Err(bad(
                        &f("kind"),
                        format!(
                            "{other:?}: allowed are \"final\", \"min\", \"max\", \"mean\", \
                             \"rms-error\""
                        ),
                    ));
                }
            };
            let find = |field: &str, name: &str| {
                columns.iter().position(|c| c == name).ok_or_else(|| {
                    bad(
                        &f(field),
                        format!(
                            "{name:?} is not a column; allowed are {}",
                            columns.join(", ")
                        ),
                    )
                })
            };
            let column = find("column", &m.column)?;
            let reference = match (kind, &m.reference) {
                (MetricKind::RmsError, Some(r)) => Some(find("reference", r)?),
                (MetricKind::RmsError, None) => {
                    return Err(bad(
                        &f("reference"),
                        "missing: rms-error needs the column it tracks".into(),
                    ));
                }
                (_, Some(_)) => {
                    return Err(bad(&f("reference"), "only for kind = \"rms-error\"".into()));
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
                if !(t.every_s.is_finite() && t.every_s > 0.0) {
                    return Err(bad(
                        "series.every_s",
                        format!("{}: allowed is a time > 0 s", t.every_s),
                    ));
                }
                if t.columns.is_empty() {
                    return Err(bad(
                        "series.columns",
                        format!(
                            "empty: name at least one of {} (time_s is always kept)",
                            columns.join(", ")
                        ),
                    ));
                }
                let mut kept = vec![0];
                for (i, c) in t.columns.iter().enumerate() {
                    let k = columns.iter().position(|x| x == c).ok_or_else(|| {
                        bad(
                            &format!("series.columns[{i}]"),
                            format!("{c:?} is not a column; allowed are {}", columns.join(", ")),
                        )
                    })?;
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

fn parse_doc(text: &str, doc_origin: &str, field: &str, origin: &str) -> Result<Table, SpecError> {
    text.parse::<Table>().map_err(|e| SpecError::Invalid {
        file: origin.to_string(),
        field: field.to_string(),
        message: format!("{doc_origin}: {e}"),
    })
}

fn grid_values(p: &ParameterSection) -> Result<Vec<f64>, (&'static str, String)> {
    if p.distribution.is_some() || p.mean.is_some() || p.sd.is_some() || p.median.is_some() {
        return Err((
            "distribution",
            "a grid takes values = [...] or min, max and count; distributions are for \
             monte-carlo and latin-hypercube"
                .into(),
        ));
    }
    let values = match (&p.values, p.min, p.max, p.count) {
        (Some(v), None, None, None) => v.clone(),
        (None, Some(lo), Some(hi), Some(n)) => {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(("max", format!("{hi}: allowed is a number ≥ min ({lo})")));
            }
            if !(1..=1_000_000).contains(&n) {
                return Err(("count", format!("{n}: allowed is 1 to 1000000")));
            }
            if n == 1 {
                vec![lo]
            } else {
                // lo + i·(hi − lo)/(n − 1): the ends exactly, no running sum.
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect()
            }
        }
        _ => {
            return Err((
                "values",
                "a grid parameter takes either values = [...] or all of min, max and count".into(),
            ));
        }
    };
    if values.is_empty() {
        return Err(("values", "empty: allowed is at least one value".into()));
    }
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        return Err(("values", format!("{x}: allowed are finite numbers")));
    }
    Ok(values)
}

fn distribution(p: &ParameterSection) -> Result<Distribution, (&'static str, String)> {
    if p.values.is_some() || p.count.is_some() {
        return Err((
            "values",
            "values and count are for method = \"grid\"; monte-carlo and latin-hypercube \
             take a distribution"
                .into(),
        ));
    }
    let need = |field: &'static str, v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .ok_or((field, "missing or not a finite number".to_string()))
    };
    let unused = |fields: &[(&'static str, Option<f64>)], name: &str| {
        for (field, v) in fields {
            if v.is_some() {
                return Err((
                    *field,
                    format!("not a parameter of the {name} distribution"),
                ));
            }
        }
        Ok(())
    };
    match p.distribution.as_deref() {
        Some("uniform") => {
            unused(
                &[
                    ("mean", p.mean),
                    ("sd", p.sd),
                    ("median", p.median),
                    ("sigma", p.sigma),
                ],
                "uniform",
            )?;
            let (min, max) = (need("min", p.min)?, need("max", p.max)?);
            if max <= min {
                return Err(("max", format!("{max}: allowed is a number > min ({min})")));
            }
            Ok(Distribution::Uniform { min, max })
        }
        Some("normal") => {
            unused(
                &[
                    ("min", p.min),
                    ("max", p.max),
                    ("median", p.median),
                    ("sigma", p.sigma),
                ],
                "normal",
            )?;
            let (mean, sd) = (need("mean", p.mean)?, need("sd", p.sd)?);
            if sd <= 0.0 {
                return Err(("sd", format!("{sd}: allowed is a number > 0")));
            }
            Ok(Distribution::Normal { mean, sd })
        }
        Some("log-normal") => {
            unused(
                &[
                    ("min", p.min),
                    ("max", p.max),
                    ("mean", p.mean),
                    ("sd", p.sd),
                ],
                "log-normal",
            )?;
            let (median, sigma) = (need("median", p.median)?, need("sigma", p.sigma)?);
            if median <= 0.0 {
                return Err(("median", format!("{median}: allowed is a number > 0")));
            }
            if sigma <= 0.0 {
                return Err(("sigma", format!("{sigma}: allowed is a number > 0")));
            }
            Ok(Distribution::LogNormal { median, sigma })
        }
        Some(other) => Err((
            "distribution",
            format!("{other:?}: allowed are \"uniform\", \"normal\", \"log-normal\""),
        )),
        None => Err((
            "distribution",
            "missing: allowed are \"uniform\", \"normal\", \"log-normal\"".into(),
        )),
    }
}

/// Parse a key path after its document name: `a.b[2].c`.
fn parse_segments(path: &str) -> Option<Vec<Segment>> {
    path.split('.')
        .map(|part| {
            let (key, index) = match part.split_once('[') {
                Some((k, rest)) => (k, Some(rest.strip_suffix(']')?.parse().ok()?)),
                None => (part, None),
            };
            (!key.is_empty()).then(|| Segment {
                key: key.to_string(),
                index,
            })
        })
        .collect()
}

/// Where `key` points, and whether its base value is an integer; an error says which part
/// of the path is not there and what is.
fn resolve_key(key: &str, vehicle: &Table, base: &Base) -> Result<(Target, bool), String> {
    let (doc_name, rest) = key.split_once('.').ok_or_else(|| {
        format!(
            "{key:?}: a key path starts with vehicle., scenario., mission. or params. \
             (e.g. vehicle.hydrodynamics.k_d0)"
        )
    })?;
    if doc_name == "params" {
        let spec = Registry::spec(rest).ok_or_else(|| {
            format!("{rest:?} is not a flight-software parameter (`sepiida params list`)")
        })?;
        let integer = !matches!(spec.kind, sepiida_fsw::params::ParamKind::Real);
        return Ok((Target::FlightSoftware(rest.to_string()), integer));
    }
    let segments = parse_segments(rest)
        .ok_or_else(|| format!("{key:?}: not a key path of the form a.b[2].c"))?;
    let (doc, target) = match (doc_name, base) {
        ("vehicle", _) => (vehicle, Target::Vehicle(segments.clone())),
        ("scenario", Base::Scenario { doc, .. }) => (doc, Target::Scenario(segments.clone())),
        ("mission", Base::Mission { doc, .. }) => (doc, Target::Mission(segments.clone())),
        ("scenario", _) | ("mission", _) => {
            return Err(format!(
                "{key:?}: this sweep has no {doc_name} (see sweep.scenario / sweep.mission)"
            ));
        }
        _ => {
            return Err(format!(
                "{key:?}: a key path starts with vehicle., scenario., mission. or params."
            ));
        }
    };
    let value = lookup(doc, &segments).map_err(|m| format!("{key:?}: {m}"))?;
    match value {
        Value::Float(_) => Ok((target, false)),
        Value::Integer(_) => Ok((target, true)),
        other => Err(format!("{key:?} is a {}, not a number", other.type_str())),
    }
}

fn lookup<'a>(doc: &'a Table, segments: &[Segment]) -> Result<&'a Value, String> {
    let mut table = doc;
    let mut value: Option<&Value> = None;
    for (n, seg) in segments.iter().enumerate() {
        if n > 0 {
            table = value
                .and_then(Value::as_table)
                .ok_or_else(|| format!("{} is not a table", seg.key))?;
        }
        let v = table.get(&seg.key).ok_or_else(|| {
            let keys: Vec<&str> = table.keys().map(String::as_str).collect();
            format!(
                "no key {:?} here; the keys are {}",
                seg.key,
                keys.join(", ")
            )
        })?;
        value = Some(match seg.index {
            None => v,
            Some(i) => {
                let a = v
                    .as_array()
                    .ok_or_else(|| format!("{} is not an array", seg.key))?;
                a.get(i).ok_or_else(|| {
                    format!(
                        "{}[{i}]: allowed indices are 0 to {}",
                        seg.key,
                        a.len().saturating_sub(1)
                    )
                })?
            }
        });
    }
    value.ok_or_else(|| "empty key path".to_string())
}

/// Set the number at `segments` (checked to exist by [`Spec::from_toml_str`]).
pub(crate) fn set_number(doc: &mut Table, segments: &[Segment], value: f64, integer: bool) {
    let mut table = doc;
    for (n, seg) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        let mut v = table.get_mut(&seg.key).expect("key checked");
        if let Some(i) = seg.index {
            v = v
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .expect("index checked");
        }
        if last {
            *v = if integer {
                Value::Integer(value as i64)
            } else {
                Value::Float(value)
            };
            return;
        }
        table = v.as_table_mut().expect("table checked");
    }
}
