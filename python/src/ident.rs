//! Glider flight-model identification from Python: `sepiida-ident`'s `fit_glider`, the
//! function `sepiida ident glider` runs, on the files the command reads or on the caller's
//! arrays, with the fit handed back as plain values and numpy arrays.
//!
//! The Python wrapper (`sepiida.ident_glider`) turns dicts, DataFrames and paths into the
//! arguments here and the returned dict into a `GliderFit`.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sepiida_ident::glider::files::{self, LoadError, Loaded, Source};
use sepiida_ident::glider::{
    Family, FlightSeries, Glider, GliderFit, GliderFitError, GliderFitSettings, Half, ModelKind,
    ParamId, SettingError, fit_glider, parameter_named, predict_glider,
};
use sepiida_ident::{BoundSide, Termination};

use crate::Failure;

/// The six columns of a `FlightSeries`, in the order the wrapper passes them.
const COLUMNS: [&str; 6] = [
    "time_s",
    "pressure_pa",
    "pitch_rad",
    "buoyancy_change_m3",
    "temperature_c",
    "density_kg_m3",
];

impl From<GliderFitError> for Failure {
    fn from(e: GliderFitError) -> Self {
        if e.is_bad_input() {
            Failure::BadInput(e.to_string())
        } else {
            Failure::Run(e.to_string())
        }
    }
}

impl From<SettingError> for Failure {
    fn from(e: SettingError) -> Self {
        Failure::BadInput(e.to_string())
    }
}

impl From<LoadError> for Failure {
    fn from(e: LoadError) -> Self {
        if e.unreadable {
            Failure::Io(e.message)
        } else {
            Failure::BadInput(e.message)
        }
    }
}

/// One series as the wrapper hands it over: a name and the six columns.
type Columns<'py> = (String, Vec<PyReadonlyArray1<'py, f64>>);

fn series_of(given: Vec<Columns<'_>>) -> Result<Vec<FlightSeries>, Failure> {
    let mut out = Vec::with_capacity(given.len());
    for (name, columns) in given {
        if columns.len() != COLUMNS.len() {
            return Err(Failure::BadInput(format!(
                "series `{name}`: {} columns given, a flight series has {}: {}",
                columns.len(),
                COLUMNS.len(),
                COLUMNS.join(", ")
            )));
        }
        let v: Vec<Vec<f64>> = columns.iter().map(|c| c.as_array().to_vec()).collect();
        let mut it = v.into_iter();
        let mut next = || it.next().expect("six columns");
        out.push(FlightSeries {
            name,
            time_s: next(),
            pressure_pa: next(),
            pitch_rad: next(),
            buoyancy_change_m3: next(),
            temperature_c: next(),
            density_kg_m3: next(),
        });
    }
    Ok(out)
}

fn family_named(name: &str) -> Result<Glider, Failure> {
    match name.to_ascii_lowercase().as_str() {
        "slocum" => Ok(Glider::Slocum),
        "seaglider" => Ok(Glider::Seaglider(None)),
        other => Err(Failure::BadInput(format!(
            "family = {other:?}: allowed: \"slocum\", \"seaglider\""
        ))),
    }
}

fn model_named(name: &str) -> Result<ModelKind, Failure> {
    match name {
        "steady" => Ok(ModelKind::Steady),
        "dynamic" => Ok(ModelKind::Dynamic),
        other => Err(Failure::BadInput(format!(
            "model = {other:?}: allowed: \"steady\", \"dynamic\""
        ))),
    }
}

/// The keyword arguments of a fit, as the wrapper passes them (names as given: resolved
/// against the family once it is known).
struct Options {
    model: String,
    free: Option<Vec<String>>,
    fix: Vec<(String, f64)>,
    start: Vec<(String, f64)>,
    bounds: Vec<(String, f64, f64)>,
    depth: (f64, f64),
    score_depth: Option<(f64, f64)>,
    min_pitch_deg: f64,
    pump_guard_s: f64,
    split: Option<f64>,
    fit_half: Option<String>,
    added_mass: (f64, f64),
    momentum: bool,
    rho0: Option<f64>,
    max_gap_s: f64,
}

impl Options {
    fn settings(&self, family: &Family) -> Result<GliderFitSettings, Failure> {
        let names = |setting: &'static str, names: &[String]| -> Result<Vec<ParamId>, Failure> {
            names
                .iter()
                .map(|n| parameter_named(setting, n, family).map_err(Failure::from))
                .collect()
        };
        let valued = |setting: &'static str,
                      given: &[(String, f64)]|
         -> Result<Vec<(ParamId, f64)>, Failure> {
            given
                .iter()
                .map(|(n, v)| Ok((parameter_named(setting, n, family)?, *v)))
                .collect()
        };
        let settings = GliderFitSettings {
            model: model_named(&self.model)?,
            free: self.free.as_deref().map(|f| names("free", f)).transpose()?,
            fix: valued("fix", &self.fix)?,
            start: valued("start", &self.start)?,
            bound: self
                .bounds
                .iter()
                .map(|(n, lo, hi)| Ok((parameter_named("bounds", n, family)?, *lo, *hi)))
                .collect::<Result<_, Failure>>()?,
            depth: self.depth,
            score_depth: self.score_depth,
            min_pitch_deg: self.min_pitch_deg,
            pump_guard_s: self.pump_guard_s,
            split: self.split,
            fit_half: match self.fit_half.as_deref() {
                None => None,
                Some("first") => Some(Half::First),
                Some("second") => Some(Half::Second),
                Some(other) => {
                    return Err(Failure::BadInput(format!(
                        "fit_half = {other:?}: allowed: \"first\", \"second\""
                    )));
                }
            },
            added_mass: self.added_mass,
            momentum: self.momentum,
            rho0: self.rho0,
            max_gap_s: self.max_gap_s,
        };
        settings.validate(family)?;
        Ok(settings)
    }
}

/// The series the fit runs on, from the files or the arrays, with what the report shows of
/// where they came from.
struct Input {
    glider: Glider,
    series: Vec<FlightSeries>,
    /// Per series: the index of its file (or array set) into `labels`.
    origin: Vec<usize>,
    labels: Vec<String>,
    dropped: Vec<usize>,
    /// Seaglider files: the basestation's own modelled w per series.
    basestation_w: Option<Vec<Vec<f64>>>,
}

fn from_files(loaded: Loaded) -> Input {
    let glider = loaded.glider();
    let basestation_w = (loaded.source == Source::Seaglider).then(|| {
        loaded
            .basestation
            .iter()
            .map(|b| b.vert_speed_m_s.clone())
            .collect()
    });
    Input {
        glider,
        series: loaded.series,
        origin: loaded.origin,
        labels: loaded.labels,
        dropped: loaded.dropped,
        basestation_w,
    }
}

fn from_arrays(given: Vec<FlightSeries>, glider: Glider, max_gap_s: f64) -> Result<Input, Failure> {
    let mut input = Input {
        glider,
        series: Vec::new(),
        origin: Vec::new(),
        labels: Vec::new(),
        dropped: Vec::new(),
        basestation_w: None,
    };
    for (k, s) in given.into_iter().enumerate() {
        let (pieces, dropped) = s
            .usable_pieces(max_gap_s)
            .map_err(|e| Failure::BadInput(e.to_string()))?;
        if pieces.is_empty() {
            return Err(Failure::BadInput(format!(
                "series `{}`: no usable samples (need {} finite together in at least 3 samples; {dropped} of {} lack one)",
                s.name,
                COLUMNS.join(", "),
                s.len()
            )));
        }
        for p in pieces {
            input.series.push(p);
            input.origin.push(k);
        }
        input.labels.push(s.name);
        input.dropped.push(dropped);
    }
    Ok(input)
}

/// Fit a glider flight model (the wrapper `sepiida.ident_glider` documents the arguments).
#[pyfunction]
#[pyo3(signature = (
    files=None, series=None, *, family=None, model="steady".to_string(), free=None,
    fix=vec![], start=vec![], bounds=vec![], depth=(5.0, f64::INFINITY), score_depth=None,
    min_pitch_deg=0.0, pump_guard_s=0.0, split=None, fit_half=None, added_mass=(0.2, 0.92),
    momentum=false, rho0=None, cache=None, max_gap_s=60.0,
))]
#[allow(clippy::too_many_arguments)]
pub fn ident_glider<'py>(
    py: Python<'py>,
    files: Option<Vec<PathBuf>>,
    series: Option<Vec<Columns<'py>>>,
    family: Option<String>,
    model: String,
    free: Option<Vec<String>>,
    fix: Vec<(String, f64)>,
    start: Vec<(String, f64)>,
    bounds: Vec<(String, f64, f64)>,
    depth: (f64, f64),
    score_depth: Option<(f64, f64)>,
    min_pitch_deg: f64,
    pump_guard_s: f64,
    split: Option<f64>,
    fit_half: Option<String>,
    added_mass: (f64, f64),
    momentum: bool,
    rho0: Option<f64>,
    cache: Option<PathBuf>,
    max_gap_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let options = Options {
        model,
        free,
        fix,
        start,
        bounds,
        depth,
        score_depth,
        min_pitch_deg,
        pump_guard_s,
        split,
        fit_half,
        added_mass,
        momentum,
        rho0,
        max_gap_s,
    };
    // The arrays are copied out while the GIL is held; everything else runs without it.
    let data = data_of(files, series)?;
    let (input, fitted) = py.detach(|| -> Result<(Input, GliderFit), Failure> {
        let glider = glider_of(&data, family.as_deref())?;
        // Every setting is checked before a file is read, as on the command line.
        let settings = options.settings(&glider.family())?;
        let input = match data {
            Data::Files(files) => {
                from_files(files::load(&files, cache.as_deref(), settings.max_gap_s)?)
            }
            Data::Arrays(given) => from_arrays(given, glider, settings.max_gap_s)?,
        };
        let fitted = fit_glider(&input.series, &input.glider, &settings)?;
        Ok((input, fitted))
    })?;
    result(py, &input, &fitted)
}

/// The dives: files, or the caller's arrays.
enum Data {
    Files(Vec<PathBuf>),
    Arrays(Vec<FlightSeries>),
}

fn data_of(files: Option<Vec<PathBuf>>, series: Option<Vec<Columns<'_>>>) -> Result<Data, Failure> {
    match (files, series) {
        (Some(files), None) => Ok(Data::Files(files)),
        (None, Some(series)) => Ok(Data::Arrays(series_of(series)?)),
        (Some(_), Some(_)) => Err(Failure::BadInput(
            "give the dives as files or as arrays, not both".into(),
        )),
        (None, None) => Err(Failure::BadInput(
            "no data: give files (Slocum .dbd/.ebd, Seaglider p*.nc) or arrays".into(),
        )),
    }
}

/// The glider: the files' kind (which `family`, when given, must match), or `family` for
/// arrays.
fn glider_of(data: &Data, family: Option<&str>) -> Result<Glider, Failure> {
    match data {
        Data::Files(files) => {
            let source = files::source_of(files)?;
            let (glider, kind) = match source {
                Source::Slocum => (Glider::Slocum, "Slocum"),
                Source::Seaglider => (Glider::Seaglider(None), "Seaglider"),
            };
            if let Some(f) = family {
                let wanted = family_named(f)?;
                if std::mem::discriminant(&wanted) != std::mem::discriminant(&glider) {
                    return Err(Failure::BadInput(format!(
                        "family = {f:?}, but the files are {kind} files"
                    )));
                }
            }
            Ok(glider)
        }
        Data::Arrays(_) => match family {
            Some(f) => family_named(f),
            None => Err(Failure::BadInput(
                "family: needed with arrays (\"slocum\" or \"seaglider\"), the lift/drag law to fit"
                    .into(),
            )),
        },
    }
}

fn family_key(glider: &Glider) -> &'static str {
    match glider {
        Glider::Slocum => "slocum",
        Glider::Seaglider(_) => "seaglider",
    }
}

/// The fit as a dict of plain values and numpy arrays (the wrapper builds `GliderFit`).
fn result<'py>(py: Python<'py>, input: &Input, f: &GliderFit) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let report = &f.report;
    out.set_item("model", f.config.kind.name())?;
    out.set_item("family", family_key(&input.glider))?;
    out.set_item("family_name", f.config.family.name())?;
    out.set_item("rho0_kg_m3", f.config.rho0_kg_m3)?;

    let basestation = input.glider.basestation();
    let params = PyList::empty(py);
    for (p, id) in report
        .parameters
        .iter()
        .zip(f.config.family.parameter_ids())
    {
        let d = PyDict::new(py);
        d.set_item("name", &p.spec.name)?;
        d.set_item("unit", id.unit())?;
        d.set_item("value", p.value)?;
        d.set_item("std_error", p.std_error)?;
        d.set_item(
            "status",
            match (p.spec.free, p.at_bound) {
                (false, _) => "fixed",
                (true, Some(BoundSide::Lower)) => "at low",
                (true, Some(BoundSide::Upper)) => "at high",
                (true, None) => "free",
            },
        )?;
        d.set_item("free", p.spec.free)?;
        d.set_item(
            "at_bound",
            p.at_bound.map(|b| match b {
                BoundSide::Lower => "lower",
                BoundSide::Upper => "upper",
            }),
        )?;
        d.set_item("lower", p.spec.lower)?;
        d.set_item("upper", p.spec.upper)?;
        d.set_item("start", p.spec.value)?;
        d.set_item(
            "basestation",
            basestation.and_then(|b| basestation_value(b, *id)),
        )?;
        params.append(d)?;
    }
    out.set_item("parameters", params)?;

    let estimated: Vec<&str> = report
        .estimated
        .iter()
        .map(|&j| report.parameters[j].spec.name.as_str())
        .collect();
    out.set_item("estimated", estimated)?;
    // Matrices row by row (nalgebra stores them column by column); the wrapper reshapes them.
    out.set_item(
        "correlation",
        report
            .correlation
            .as_ref()
            .map(|m| sepiida_ident::row_major(m).into_pyarray(py)),
    )?;
    out.set_item(
        "covariance",
        report
            .covariance
            .as_ref()
            .map(|m| sepiida_ident::row_major(m).into_pyarray(py)),
    )?;
    let c = &report.constraint;
    out.set_item("condition_number", c.condition_number)?;
    out.set_item("max_abs_correlation", c.max_abs_correlation)?;
    out.set_item("most_correlated", c.most_correlated.clone())?;
    out.set_item("verdict", format!("{:?}", c.verdict))?;
    out.set_item("verdict_text", c.verdict.describe())?;

    out.set_item("rms_fitted_m_s", f.fit_stats.rms_m_s)?;
    out.set_item("mean_fitted_m_s", f.fit_stats.mean_m_s)?;
    out.set_item("n_fitted", f.fit_stats.n)?;
    out.set_item("held_out", f.held_out)?;
    out.set_item(
        "rms_held_out_m_s",
        f.held_out.then_some(f.score_stats.rms_m_s),
    )?;
    out.set_item(
        "mean_held_out_m_s",
        f.held_out.then_some(f.score_stats.mean_m_s),
    )?;
    out.set_item("n_held_out", f.held_out.then_some(f.score_stats.n))?;
    out.set_item("cut_time_s", f.cut_time_s)?;
    out.set_item("sigma_m_s", report.sigma)?;
    out.set_item("cost", report.cost)?;
    out.set_item("used_residuals", report.used_residuals)?;
    out.set_item("degrees_of_freedom", report.degrees_of_freedom)?;
    out.set_item("evaluations", report.evaluations)?;
    out.set_item(
        "termination",
        match &report.termination {
            Termination::Converged => "converged".to_string(),
            Termination::MaxEvaluations => "stopped at the evaluation limit".to_string(),
            Termination::Failed(why) => format!("stopped: {why}"),
        },
    )?;
    out.set_item("fit_seconds", f.fit_seconds)?;
    out.set_item("labels", input.labels.clone())?;
    out.set_item("dropped", input.dropped.clone())?;
    out.set_item(
        "series_names",
        (0..f.model.series_count())
            .map(|s| f.model.series_name(s).to_string())
            .collect::<Vec<_>>(),
    )?;
    out.set_item("origin", input.origin.clone())?;

    // Every sample of every series, one row each, in series order (series.csv's rows, in SI
    // units).
    let mut cols: Vec<(&str, Vec<f64>)> = [
        "time_s",
        "depth_m",
        "pressure_pa",
        "pitch_rad",
        "buoyancy_change_m3",
        "temperature_c",
        "density_kg_m3",
        "w_measured_m_s",
        "w_model_m_s",
        "residual_m_s",
        "u_model_m_s",
        "speed_model_m_s",
        "alpha_model_rad",
    ]
    .into_iter()
    .map(|n| (n, Vec::new()))
    .collect();
    let mut index: Vec<u64> = Vec::new();
    let (mut in_fit, mut in_held_out) = (Vec::new(), Vec::new());
    let mut base_w = Vec::new();
    for (s, series) in input.series.iter().enumerate() {
        let pred = &f.predictions[s];
        let meas = f.model.measured_w(s);
        let depth = f.model.depth_m(s);
        for i in 0..series.len() {
            let row = [
                series.time_s[i],
                depth[i],
                series.pressure_pa[i],
                series.pitch_rad[i],
                series.buoyancy_change_m3[i],
                series.temperature_c[i],
                series.density_kg_m3[i],
                meas[i],
                pred.w_m_s[i],
                pred.w_m_s[i] - meas[i],
                pred.u_m_s[i],
                pred.speed_m_s[i],
                pred.alpha_rad[i],
            ];
            for ((_, c), v) in cols.iter_mut().zip(row) {
                c.push(v);
            }
            index.push(s as u64);
            in_fit.push(f.fit_flags[s][i]);
            in_held_out.push(f.held_out && f.score_flags[s][i]);
            if let Some(b) = &input.basestation_w {
                base_w.push(b[s][i]);
            }
        }
    }
    let series = PyDict::new(py);
    series.set_item("series", index.into_pyarray(py))?;
    for (name, c) in cols {
        series.set_item(name, c.into_pyarray(py))?;
    }
    series.set_item("in_fit", in_fit.into_pyarray(py))?;
    series.set_item("in_held_out", in_held_out.into_pyarray(py))?;
    if input.basestation_w.is_some() {
        series.set_item("w_basestation_m_s", base_w.into_pyarray(py))?;
    }
    out.set_item("series", series)?;
    Ok(out)
}

/// The basestation's value of a parameter, where it stores one.
fn basestation_value(b: &sepiida_ident::glider::BasestationValues, id: ParamId) -> Option<f64> {
    match id {
        ParamId::MassKg => Some(b.mass_kg),
        ParamId::VolumeM3 => b.volume0_m3,
        ParamId::HdA => Some(b.hd_a),
        ParamId::HdB => Some(b.hd_b),
        ParamId::HdC => Some(b.hd_c),
        ParamId::CompressPerPa => Some(b.compress_per_pa),
        ParamId::ExpanPerK => Some(b.expan_per_k),
        _ => None,
    }
}

/// The flight model's output at given parameter values (the wrapper `sepiida.glider_predict`
/// documents the arguments).
#[pyfunction]
#[pyo3(signature = (
    series, *, family, parameters=vec![], model="steady".to_string(), added_mass=(0.2, 0.92),
    momentum=false, rho0=None,
))]
#[allow(clippy::too_many_arguments)]
pub fn predict_glider_w<'py>(
    py: Python<'py>,
    series: Columns<'py>,
    family: String,
    parameters: Vec<(String, f64)>,
    model: String,
    added_mass: (f64, f64),
    momentum: bool,
    rho0: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = series_of(vec![series])?;
    let (measured, prediction) = py.detach(|| -> Result<_, Failure> {
        let glider = family_named(&family)?;
        let options = Options {
            model,
            free: None,
            fix: parameters,
            start: vec![],
            bounds: vec![],
            depth: (f64::NEG_INFINITY, f64::INFINITY),
            score_depth: None,
            min_pitch_deg: 0.0,
            pump_guard_s: 0.0,
            split: None,
            fit_half: None,
            added_mass,
            momentum,
            rho0,
            max_gap_s: 60.0,
        };
        let settings = options.settings(&glider.family())?;
        let (model, mut predictions) = predict_glider(&given, &glider, &settings)?;
        Ok((model.measured_w(0).to_vec(), predictions.remove(0)))
    })?;
    let out = PyDict::new(py);
    out.set_item("w_measured_m_s", measured.into_pyarray(py))?;
    out.set_item("w_model_m_s", prediction.w_m_s.into_pyarray(py))?;
    out.set_item("u_model_m_s", prediction.u_m_s.into_pyarray(py))?;
    out.set_item("speed_model_m_s", prediction.speed_m_s.into_pyarray(py))?;
    out.set_item("alpha_model_rad", prediction.alpha_rad.into_pyarray(py))?;
    Ok(out)
}
