//! Our vehicle's characterisation fit from Python: `sepiida-ident`'s `identify` on the flight
//! logs or CSV files `sepiida ident vehicle` reads (through the same library reader and the
//! same settings), with the fit handed back as plain values and numpy arrays.

use std::path::PathBuf;

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sepiida_ident::Termination;
use sepiida_ident::vehicle::files::{self, InputError};
use sepiida_ident::vehicle::{
    VehicleFitSettings, VehicleIdentError, VehicleIdentification, identify,
};

use crate::{Failure, load_vehicle};

impl From<InputError> for Failure {
    fn from(e: InputError) -> Self {
        if e.unreadable {
            Failure::Io(e.message)
        } else {
            Failure::BadInput(e.message)
        }
    }
}

/// Fit our vehicle's pitch parameters (the wrapper `sepiida.ident_vehicle` documents the
/// arguments).
#[pyfunction]
#[pyo3(signature = (
    files, *, vehicle=None, vehicle_toml=None, free=None, channels=None, pitch_sigma_deg=0.1,
    rate_sigma_deg_s=0.003_f64.to_degrees(), mass_sigma_cm=0.03, step_s=0.01,
))]
#[allow(clippy::too_many_arguments)]
pub fn ident_vehicle<'py>(
    py: Python<'py>,
    files: Vec<PathBuf>,
    vehicle: Option<PathBuf>,
    vehicle_toml: Option<String>,
    free: Option<Vec<String>>,
    channels: Option<Vec<String>>,
    pitch_sigma_deg: f64,
    rate_sigma_deg_s: f64,
    mass_sigma_cm: f64,
    step_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (result, notes, labels) = py.detach(
        || -> Result<(VehicleIdentification, Vec<String>, Vec<String>), Failure> {
            if files.is_empty() {
                return Err(Failure::BadInput(
                    "no input file: give flight logs (.mcap) or CSV files".into(),
                ));
            }
            let base = load_vehicle(vehicle.as_deref(), vehicle_toml.as_deref())?;
            let options = VehicleFitSettings {
                free,
                channels,
                pitch_sigma_deg,
                rate_sigma_deg_s,
                mass_sigma_cm,
                step_s,
            }
            .options()
            .map_err(|e| Failure::BadInput(e.to_string()))?;
            let loaded = files::load_all(&files, &base)?;
            let labels = loaded.experiments.iter().map(|e| e.label.clone()).collect();
            let result = identify(&base, loaded.experiments, &options).map_err(|e| match e {
                VehicleIdentError::Experiment(_) | VehicleIdentError::BadStep(_) => {
                    Failure::BadInput(e.to_string())
                }
                other => Failure::Run(format!("the fit failed: {other}")),
            })?;
            Ok((result, loaded.notes, labels))
        },
    )?;
    result_dict(py, &result, notes, labels)
}

fn result_dict<'py>(
    py: Python<'py>,
    r: &VehicleIdentification,
    notes: Vec<String>,
    labels: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let params = PyList::empty(py);
    for p in &r.parameters {
        let d = PyDict::new(py);
        let (unit, factor) = p.param.display_unit();
        d.set_item("name", p.param.name())?;
        d.set_item("value", p.value)?;
        d.set_item("std_error", p.std_error)?;
        d.set_item("std_error_independent", p.std_error_independent)?;
        d.set_item("start", p.start)?;
        d.set_item("file_value", p.file_value)?;
        d.set_item("lower", p.bounds.0)?;
        d.set_item("upper", p.bounds.1)?;
        d.set_item("free", p.free)?;
        d.set_item("unseen", p.unseen)?;
        d.set_item("at_bound", p.at_bound)?;
        d.set_item("display_unit", unit)?;
        d.set_item("display_factor", factor)?;
        params.append(d)?;
    }
    out.set_item("parameters", params)?;
    let initial = PyList::empty(py);
    for (s, label) in r.initial.iter().zip(&labels) {
        let d = PyDict::new(py);
        d.set_item("experiment", label)?;
        d.set_item("pitch_rad", s.pitch_rad)?;
        d.set_item("pitch_std_error", s.pitch_std_error)?;
        d.set_item("rate_rad_s", s.rate_rad_s)?;
        d.set_item("rate_std_error", s.rate_std_error)?;
        initial.append(d)?;
    }
    out.set_item("initial", initial)?;
    out.set_item(
        "estimated",
        r.estimated
            .iter()
            .map(|&s| VehicleIdentification::slot_name(s))
            .collect::<Vec<_>>(),
    )?;
    // Row by row (nalgebra stores column by column); the wrapper reshapes it.
    out.set_item(
        "correlation",
        r.correlation
            .as_ref()
            .map(|m| sepiida_ident::row_major(m).into_pyarray(py)),
    )?;
    out.set_item("condition_number", r.condition_number)?;
    out.set_item("max_abs_correlation", r.max_correlation.0)?;
    out.set_item(
        "most_correlated",
        r.max_correlation.1.map(|(a, b)| {
            (
                VehicleIdentification::slot_name(a),
                VehicleIdentification::slot_name(b),
            )
        }),
    )?;
    out.set_item("verdict", format!("{:?}", r.verdict))?;
    out.set_item("verdict_text", r.verdict.describe())?;
    out.set_item("evaluations", r.evaluations)?;
    out.set_item(
        "termination",
        match &r.fit.termination {
            Termination::Converged => "converged".to_string(),
            Termination::MaxEvaluations => "stopped: evaluation budget spent".to_string(),
            Termination::Failed(why) => format!("stopped: {why}"),
        },
    )?;
    out.set_item("sigma", r.fit.sigma)?;
    out.set_item("notes", notes)?;
    out.set_item("hac_lags", r.hac_lags.clone())?;
    let per = PyList::empty(py);
    for e in &r.per_experiment {
        let d = PyDict::new(py);
        d.set_item("experiment", &e.label)?;
        d.set_item("samples", e.samples)?;
        let se = PyDict::new(py);
        for (p, v) in &e.std_error {
            se.set_item(p.name(), *v)?;
        }
        d.set_item("std_error", se)?;
        let rms = PyDict::new(py);
        for (c, v) in &e.rms {
            rms.set_item(c.name(), *v)?;
        }
        d.set_item("rms", rms)?;
        per.append(d)?;
    }
    out.set_item("per_experiment", per)?;
    let series = PyList::empty(py);
    for s in &r.series {
        let d = PyDict::new(py);
        d.set_item("experiment", &s.label)?;
        d.set_item("time_s", s.time_s.clone().into_pyarray(py))?;
        for (c, measured, modelled) in &s.channels {
            d.set_item(
                format!("{}_measured", c.name()),
                measured.clone().into_pyarray(py),
            )?;
            d.set_item(
                format!("{}_modelled", c.name()),
                modelled.clone().into_pyarray(py),
            )?;
        }
        series.append(d)?;
    }
    out.set_item("series", series)?;
    Ok(out)
}
