//! Sweeps from Python: the `sepiida-sweep` library run in-process, with the rows handed back
//! as columns (the Parquet file's columns, same names, same order) and, when asked, written
//! to the same Parquet file `sepiida sweep` writes.
//!
//! A shard is `(index, count)`, the slice `sepiida sweep --shard index/count` runs, so a
//! Dask task, a Slurm array task or a Kubernetes indexed job each run one and the pieces
//! merge (`merge_sweep`) into the bytes of one whole run.

use std::path::{Path, PathBuf};

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sepiida_sweep::output::series_path;
use sepiida_sweep::{
    MemberResult, ResultsWriter, SeriesWriter, Shard, Spec, merge, read_results, run_with,
};

use crate::Failure;

/// The spec: a file, or TOML text whose relative paths resolve against `base_dir`.
fn load_spec(
    path: Option<&Path>,
    text: Option<&str>,
    base_dir: Option<&Path>,
) -> Result<Spec, Failure> {
    let spec = match (path, text) {
        (Some(path), None) => {
            if base_dir.is_some() {
                return Err(Failure::BadInput(
                    "base_dir= goes with spec_toml=; a spec file's paths are relative to it".into(),
                ));
            }
            Spec::from_file(path)
        }
        (None, Some(text)) => Spec::from_toml_str(
            text,
            "text (spec_toml=)",
            base_dir.unwrap_or(Path::new(".")),
        ),
        (Some(_), Some(_)) => {
            return Err(Failure::BadInput(
                "give the sweep spec as a file (spec=) or as text (spec_toml=), not both".into(),
            ));
        }
        (None, None) => {
            return Err(Failure::BadInput(
                "a sweep needs a spec: spec=PATH or spec_toml=TEXT".into(),
            ));
        }
    };
    spec.map_err(|e| match e {
        sepiida_sweep::SpecError::Read { .. } => Failure::Io(e.to_string()),
        sepiida_sweep::SpecError::Parse { .. }
        | sepiida_sweep::SpecError::Base { .. }
        | sepiida_sweep::SpecError::Invalid(_) => Failure::BadInput(e.to_string()),
    })
}

fn shard_of(shard: Option<(u64, u64)>) -> Result<Shard, Failure> {
    match shard {
        None => Ok(Shard::ALL),
        Some((index, count)) if count > 0 && index < count => Ok(Shard { index, count }),
        Some((index, count)) => Err(Failure::BadInput(format!(
            "shard = ({index}, {count}): a shard is (index, count) with 0 ≤ index < count"
        ))),
    }
}

/// The rows as columns, in the Parquet file's order. A missing value (a failed member's
/// metrics, a run that did not abort) is NaN in a float column and None in a text column.
struct Columns {
    member: Vec<u64>,
    seed: Vec<u64>,
    error: Vec<Option<String>>,
    invalid_input: Vec<Option<bool>>,
    end: Vec<Option<String>>,
    end_time_s: Vec<f64>,
    abort_cause: Vec<Option<String>>,
    abort_time_s: Vec<f64>,
    max_depth_m: Vec<f64>,
    time_outside_envelope_s: Vec<f64>,
    parameters: Vec<(String, Vec<f64>)>,
    metrics: Vec<(String, Vec<f64>)>,
}

impl Columns {
    fn new(spec: &Spec) -> Self {
        Self {
            member: vec![],
            seed: vec![],
            error: vec![],
            invalid_input: vec![],
            end: vec![],
            end_time_s: vec![],
            abort_cause: vec![],
            abort_time_s: vec![],
            max_depth_m: vec![],
            time_outside_envelope_s: vec![],
            parameters: spec
                .parameters
                .iter()
                .map(|p| (p.key.clone(), vec![]))
                .collect(),
            metrics: spec
                .metrics
                .iter()
                .map(|m| (m.name.clone(), vec![]))
                .collect(),
        }
    }

    fn push(&mut self, rows: &[MemberResult]) {
        for r in rows {
            self.member.push(r.member);
            self.seed.push(r.seed);
            for ((_, column), v) in self.parameters.iter_mut().zip(&r.values) {
                column.push(*v);
            }
            match &r.outcome {
                Ok(o) => {
                    self.error.push(None);
                    self.invalid_input.push(None);
                    self.end.push(Some(o.end.clone()));
                    self.end_time_s.push(o.end_time_s);
                    self.abort_cause.push(o.abort_cause.clone());
                    self.abort_time_s.push(o.abort_time_s.unwrap_or(f64::NAN));
                    self.max_depth_m.push(o.max_depth_m);
                    self.time_outside_envelope_s
                        .push(o.time_outside_envelope_s.unwrap_or(f64::NAN));
                    for ((_, column), v) in self.metrics.iter_mut().zip(&o.metrics) {
                        column.push(*v);
                    }
                }
                Err(e) => {
                    self.error.push(Some(e.message.clone()));
                    self.invalid_input.push(Some(e.invalid_input));
                    self.end.push(None);
                    for c in [
                        &mut self.end_time_s,
                        &mut self.abort_time_s,
                        &mut self.max_depth_m,
                        &mut self.time_outside_envelope_s,
                    ] {
                        c.push(f64::NAN);
                    }
                    self.abort_cause.push(None);
                    for (_, column) in &mut self.metrics {
                        column.push(f64::NAN);
                    }
                }
            }
        }
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("member", self.member.into_pyarray(py))?;
        d.set_item("seed", self.seed.into_pyarray(py))?;
        d.set_item("error", self.error)?;
        d.set_item("invalid_input", self.invalid_input)?;
        d.set_item("end", self.end)?;
        d.set_item("end_time_s", self.end_time_s.into_pyarray(py))?;
        d.set_item("abort_cause", self.abort_cause)?;
        d.set_item("abort_time_s", self.abort_time_s.into_pyarray(py))?;
        d.set_item("max_depth_m", self.max_depth_m.into_pyarray(py))?;
        d.set_item(
            "time_outside_envelope_s",
            self.time_outside_envelope_s.into_pyarray(py),
        )?;
        for (name, column) in self.parameters.into_iter().chain(self.metrics) {
            d.set_item(name, column.into_pyarray(py))?;
        }
        Ok(d)
    }
}

/// What the Python side needs to know about a spec besides the rows.
fn spec_info<'py>(py: Python<'py>, spec: &Spec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &spec.name)?;
    d.set_item("members", spec.members)?;
    d.set_item("seed", spec.seed)?;
    d.set_item(
        "parameters",
        spec.parameters
            .iter()
            .map(|p| p.key.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "metrics",
        spec.metrics
            .iter()
            .map(|m| m.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("text", &spec.text)?;
    Ok(d)
}

/// Run a sweep (or one shard of it) in this process on `threads` threads (None: one per
/// core) and return its rows as columns, plus facts about the spec. With `out`, the rows are
/// also written to that Parquet file, the bytes `sepiida sweep` would write.
#[pyfunction]
#[pyo3(signature = (spec=None, *, spec_toml=None, base_dir=None, shard=None, threads=None, out=None))]
#[allow(clippy::type_complexity)]
pub fn sweep<'py>(
    py: Python<'py>,
    spec: Option<PathBuf>,
    spec_toml: Option<String>,
    base_dir: Option<PathBuf>,
    shard: Option<(u64, u64)>,
    threads: Option<usize>,
    out: Option<PathBuf>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (spec, columns) = py.detach(|| -> Result<(Spec, Columns), Failure> {
        let spec = load_spec(spec.as_deref(), spec_toml.as_deref(), base_dir.as_deref())?;
        let shard = shard_of(shard)?;
        if threads == Some(0) {
            return Err(Failure::BadInput(
                "threads = 0: give at least 1, or None for one per core".into(),
            ));
        }
        let mut writer = match &out {
            Some(path) => Some(
                ResultsWriter::create(&spec, shard, path)
                    .map_err(|e| Failure::Io(e.to_string()))?,
            ),
            None => None,
        };
        // With [series] in the spec, the decimated series go beside the results file.
        let mut series = match &out {
            Some(path) => SeriesWriter::create(&spec, shard, &series_path(path))
                .map_err(|e| Failure::Io(e.to_string()))?,
            None => None,
        };
        let mut columns = Columns::new(&spec);
        run_with(&spec, shard, threads, &|_| {}, |rows| {
            if let Some(w) = writer.as_mut() {
                w.write(&spec, rows)?;
            }
            if let Some(s) = series.as_mut() {
                s.write(rows)?;
            }
            columns.push(rows);
            Ok::<(), sepiida_sweep::OutputError>(())
        })
        .map_err(|e| Failure::Io(e.to_string()))?;
        if let Some(w) = writer {
            w.close().map_err(|e| Failure::Io(e.to_string()))?;
        }
        if let Some(s) = series {
            s.close().map_err(|e| Failure::Io(e.to_string()))?;
        }
        Ok((spec, columns))
    })?;
    Ok((columns.into_dict(py)?, spec_info(py, &spec)?))
}

/// Join shard files of one spec into one results file (`sepiida sweep merge`); returns the
/// number of members.
#[pyfunction]
#[pyo3(signature = (inputs, out, spec=None, *, spec_toml=None, base_dir=None))]
pub fn merge_sweep(
    py: Python<'_>,
    inputs: Vec<PathBuf>,
    out: PathBuf,
    spec: Option<PathBuf>,
    spec_toml: Option<String>,
    base_dir: Option<PathBuf>,
) -> PyResult<u64> {
    let n = py.detach(|| -> Result<u64, Failure> {
        let spec = load_spec(spec.as_deref(), spec_toml.as_deref(), base_dir.as_deref())?;
        let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        merge(&spec, &inputs, &out).map_err(|e| Failure::BadInput(e.to_string()))
    })?;
    Ok(n)
}

/// Read a results file (whole or a shard) back as columns.
#[pyfunction]
#[pyo3(signature = (path, spec=None, *, spec_toml=None, base_dir=None))]
#[allow(clippy::type_complexity)]
pub fn read_sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    spec: Option<PathBuf>,
    spec_toml: Option<String>,
    base_dir: Option<PathBuf>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (spec, columns) = py.detach(|| -> Result<(Spec, Columns), Failure> {
        let spec = load_spec(spec.as_deref(), spec_toml.as_deref(), base_dir.as_deref())?;
        let file = read_results(&spec, &path).map_err(|e| Failure::BadInput(e.to_string()))?;
        let mut columns = Columns::new(&spec);
        columns.push(&file.rows);
        Ok((spec, columns))
    })?;
    Ok((columns.into_dict(py)?, spec_info(py, &spec)?))
}

/// The member indices `[start, stop)` of each of `count` shards of a sweep of `members`.
#[pyfunction]
pub fn shard_ranges(members: u64, count: u64) -> PyResult<Vec<(u64, u64)>> {
    if count == 0 {
        return Err(Failure::BadInput("count = 0: at least one shard".into()).into());
    }
    Ok((0..count)
        .map(|index| {
            let r = Shard { index, count }.range(members);
            (r.start, r.end)
        })
        .collect())
}
