//! `sepiida._sepiida`: the Rust half of the `sepiida` Python package.
//!
//! Each function reads its inputs the way the `sepiida` command line does (a vehicle file or
//! the built-in paper vehicle; a scenario file, a built-in scenario name, or the Fig. 15
//! staircase; a sweep spec), runs the Rust code with the GIL released, and only then builds Python
//! objects. The plain-Python package around it (`python/sepiida/`) adds the pandas helper
//! and the documentation; the type stubs are `sepiida/_sepiida.pyi`.
//!
//! Errors keep the libraries' messages, which already name the key, the value and the
//! allowed range, and prefix them with the file they came from, as the CLI does:
//! invalid input is `ValueError`, an unreadable file `OSError`, a run that fails
//! `RuntimeError`.

mod ident;
mod ident_vehicle;
mod sweep;

use std::fs;
use std::path::{Path, PathBuf};

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sepiida_model::{PAPER_VEHICLE_TOML, SteadyGlide, Vehicle};
use sepiida_sim::{Scenario, Simulation, StopReason, Summary, columns, paper_scenarios};

/// Why a call failed, decided where the failure is first seen (as the CLI's exit status).
#[derive(Debug)]
pub(crate) enum Failure {
    /// The user's input is invalid: `ValueError`.
    BadInput(String),
    /// A file could not be read: `OSError`.
    Io(String),
    /// The run itself failed: `RuntimeError`.
    Run(String),
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> Self {
        match f {
            Failure::BadInput(m) => PyValueError::new_err(m),
            Failure::Io(m) => PyOSError::new_err(m),
            Failure::Run(m) => PyRuntimeError::new_err(m),
        }
    }
}

/// A vehicle: TOML text given directly, a file, or the built-in paper vehicle.
pub(crate) fn load_vehicle(path: Option<&Path>, text: Option<&str>) -> Result<Vehicle, Failure> {
    match (path, text) {
        (Some(_), Some(_)) => Err(Failure::BadInput(
            "give the vehicle as a file (vehicle=) or as text (vehicle_toml=), not both".into(),
        )),
        (None, Some(text)) => Vehicle::from_toml_str(text)
            .map_err(|e| Failure::BadInput(format!("vehicle text (vehicle_toml=): {e}"))),
        (Some(path), None) => {
            let what = format!("vehicle file {}", path.display());
            let text = read(path, &what)?;
            Vehicle::from_toml_str(&text).map_err(|e| Failure::BadInput(format!("{what}: {e}")))
        }
        // The built-in vehicle is not the user's input: if it fails the build is broken.
        (None, None) => Vehicle::from_toml_str(PAPER_VEHICLE_TOML)
            .map_err(|e| Failure::Run(format!("built-in paper vehicle: {e}"))),
    }
}

/// A scenario validated against `vehicle`: TOML text, a file, a built-in name
/// (`fig18-mass-steps`, with or without `.toml`), or the built-in Fig. 15 staircase.
fn load_scenario(
    path: Option<&Path>,
    text: Option<&str>,
    vehicle: &Vehicle,
) -> Result<Scenario, Failure> {
    let (what, text) = match (path, text) {
        (Some(_), Some(_)) => {
            return Err(Failure::BadInput(
                "give the scenario as a file or built-in name (scenario=) or as text \
                 (scenario_toml=), not both"
                    .into(),
            ));
        }
        (None, Some(text)) => (
            "scenario text (scenario_toml=)".to_string(),
            text.to_string(),
        ),
        (None, None) => builtin("fig15-pwm-staircase.toml", paper_scenarios::FIG15),
        // A file wins over a built-in of the same name, as on the command line.
        (Some(path), None) => match builtin_named(path).filter(|_| !path.is_file()) {
            Some((file, text)) => builtin(file, text),
            None => {
                let what = format!("scenario file {}", path.display());
                let text = read(path, &what).map_err(|e| match e {
                    Failure::Io(m) => Failure::Io(format!(
                        "{m}\nhint: not a built-in scenario name either; those are {}",
                        builtin_names().join(", ")
                    )),
                    other => other,
                })?;
                (what, text)
            }
        },
    };
    Scenario::from_toml_str(&text, vehicle)
        .map_err(|e| Failure::BadInput(format!("{what} on vehicle {}: {e}", vehicle.name)))
}

fn builtin(file: &str, text: &str) -> (String, String) {
    (format!("built-in scenarios/paper/{file}"), text.to_string())
}

/// The built-in scenario a bare name (no folder in it) stands for.
fn builtin_named(path: &Path) -> Option<(&'static str, &'static str)> {
    let name = path
        .to_str()
        .filter(|n| !n.contains(std::path::is_separator))?;
    paper_scenarios::ALL
        .into_iter()
        .find(|(file, _)| *file == name || file.strip_suffix(".toml") == Some(name))
}

fn builtin_names() -> Vec<&'static str> {
    paper_scenarios::ALL
        .iter()
        .map(|(file, _)| file.strip_suffix(".toml").unwrap_or(file))
        .collect()
}

fn read(path: &Path, what: &str) -> Result<String, Failure> {
    fs::read_to_string(path).map_err(|e| Failure::Io(format!("{what}: cannot read the file: {e}")))
}

/// A steady glide and what it asks of the vehicle, in the units `sepiida trim` prints.
#[pyclass(frozen, get_all, module = "sepiida")]
#[derive(Debug, Clone)]
struct Glide {
    /// Glide-path angle ξ (deg, negative descending).
    glide_path_deg: f64,
    /// Speed through the water V (m/s).
    speed_m_s: f64,
    /// Angle of attack α (deg).
    angle_of_attack_deg: f64,
    /// Pitch θ = ξ + α (deg).
    pitch_deg: f64,
    /// Net heaviness m0 (kg, positive sinks).
    net_heaviness_kg: f64,
    /// Bladder volume giving that m0 (cm³).
    bladder_cm3: f64,
    /// Movable mass forward of the centre of buoyancy, r_p1 (cm).
    r_p1_cm: f64,
    /// Stroke position r_m (cm).
    r_m_cm: f64,
    /// PWM count for r_m, not rounded.
    pwm: f64,
    /// Horizontal speed V cos ξ (m/s).
    horizontal_speed_m_s: f64,
    /// Vertical speed V sin ξ (m/s, negative descends).
    vertical_speed_m_s: f64,
    /// What the vehicle lacks to fly it, one sentence each; empty when it can.
    shortfalls: Vec<String>,
}

#[pymethods]
impl Glide {
    /// True when the vehicle can fly the glide within its stroke, bladder and envelope.
    #[getter]
    fn flyable(&self) -> bool {
        self.shortfalls.is_empty()
    }

    fn __repr__(&self) -> String {
        format!(
            "Glide(glide_path_deg={}, speed_m_s={}, angle_of_attack_deg={:.3}, pitch_deg={:.3}, \
             net_heaviness_kg={:.4}, r_m_cm={:.3}, pwm={:.2}, flyable={})",
            self.glide_path_deg,
            self.speed_m_s,
            self.angle_of_attack_deg,
            self.pitch_deg,
            self.net_heaviness_kg,
            self.r_m_cm,
            self.pwm,
            if self.flyable() { "True" } else { "False" }
        )
    }
}

impl Glide {
    fn new(g: &SteadyGlide) -> Self {
        let (sin_xi, cos_xi) = g.glide_path_rad.sin_cos();
        Self {
            glide_path_deg: g.glide_path_rad.to_degrees(),
            speed_m_s: g.speed_m_s,
            angle_of_attack_deg: g.alpha_rad.to_degrees(),
            pitch_deg: g.pitch_rad.to_degrees(),
            net_heaviness_kg: g.net_heaviness_kg,
            bladder_cm3: g.bladder_m3 * 1e6,
            r_p1_cm: g.r_p1_m * 100.0,
            r_m_cm: g.r_m * 100.0,
            pwm: g.pwm,
            horizontal_speed_m_s: g.speed_m_s * cos_xi,
            vertical_speed_m_s: g.speed_m_s * sin_xi,
            shortfalls: g.shortfalls.iter().map(ToString::to_string).collect(),
        }
    }
}

/// The steady glide at `glide_angle_deg` (negative descends) and `speed_m_s`, as
/// `sepiida trim` solves it. A glide the vehicle cannot fly is returned with its
/// shortfalls (`flyable` False); a request with no steady glide raises ValueError.
#[pyfunction]
#[pyo3(signature = (glide_angle_deg, speed_m_s, vehicle=None, *, vehicle_toml=None))]
fn trim(
    py: Python<'_>,
    glide_angle_deg: f64,
    speed_m_s: f64,
    vehicle: Option<PathBuf>,
    vehicle_toml: Option<String>,
) -> PyResult<Glide> {
    let glide = py.detach(|| -> Result<Glide, Failure> {
        let vehicle = load_vehicle(vehicle.as_deref(), vehicle_toml.as_deref())?;
        let g = SteadyGlide::solve(&vehicle, glide_angle_deg.to_radians(), speed_m_s)
            .map_err(|e| Failure::BadInput(e.to_string()))?;
        Ok(Glide::new(&g))
    })?;
    Ok(glide)
}

/// What a run did, in a few numbers (the `sepiida simulate` summary).
#[pyclass(frozen, get_all, module = "sepiida")]
#[derive(Debug, Clone)]
struct RunSummary {
    /// Scenario name.
    scenario: String,
    /// Vehicle name.
    vehicle: String,
    /// Simulated time reached (s).
    duration_s: f64,
    /// Why it stopped: "end of scenario", "surfaced" or "reached D m depth".
    stop: String,
    /// The same as a keyword: "end_of_scenario", "surfaced" or "depth_reached".
    stop_kind: String,
    /// Lowest pitch (deg).
    pitch_min_deg: f64,
    /// Highest pitch (deg).
    pitch_max_deg: f64,
    /// Time with |α| beyond the fitted envelope at speed (s).
    time_outside_envelope_s: f64,
    /// Time with the drag polynomial held at zero (s).
    time_drag_clamped_s: f64,
    /// Integration steps taken.
    steps: u64,
}

#[pymethods]
impl RunSummary {
    fn __repr__(&self) -> String {
        format!(
            "RunSummary(scenario={:?}, duration_s={}, stop={:?}, steps={}, pitch_min_deg={:.3}, \
             pitch_max_deg={:.3}, time_outside_envelope_s={})",
            self.scenario,
            self.duration_s,
            self.stop,
            self.steps,
            self.pitch_min_deg,
            self.pitch_max_deg,
            self.time_outside_envelope_s
        )
    }
}

impl RunSummary {
    fn new(s: &Summary, scenario: &Scenario, vehicle: &Vehicle) -> Self {
        let stop_kind = match s.stop {
            StopReason::EndOfScenario => "end_of_scenario",
            StopReason::Surfaced => "surfaced",
            StopReason::DepthReached(_) => "depth_reached",
        };
        Self {
            scenario: scenario.name.clone(),
            vehicle: vehicle.name.clone(),
            duration_s: s.duration_s,
            stop: s.stop.to_string(),
            stop_kind: stop_kind.into(),
            pitch_min_deg: s.pitch_min_rad.to_degrees(),
            pitch_max_deg: s.pitch_max_rad.to_degrees(),
            time_outside_envelope_s: s.time_outside_envelope_s,
            time_drag_clamped_s: s.time_drag_clamped_s,
            steps: s.steps,
        }
    }
}

/// The columns of a finished run, one vector each, in `columns::columns` order.
struct Series {
    headers: Vec<&'static str>,
    units: Vec<&'static str>,
    values: Vec<Vec<f64>>,
}

/// Run a scenario on a vehicle, as `sepiida simulate` does, and return its time series
/// column by column (`timeseries.csv`'s headers as keys, numpy arrays as values), the units
/// of the columns, and the summary.
#[pyfunction]
#[pyo3(signature = (scenario=None, vehicle=None, *, scenario_toml=None, vehicle_toml=None))]
#[allow(clippy::type_complexity)]
fn simulate<'py>(
    py: Python<'py>,
    scenario: Option<PathBuf>,
    vehicle: Option<PathBuf>,
    scenario_toml: Option<String>,
    vehicle_toml: Option<String>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, RunSummary)> {
    let (series, summary) = py.detach(|| -> Result<(Series, RunSummary), Failure> {
        let vehicle = load_vehicle(vehicle.as_deref(), vehicle_toml.as_deref())?;
        let scenario = load_scenario(scenario.as_deref(), scenario_toml.as_deref(), &vehicle)?;
        let specs = columns::columns(&vehicle);
        let rest_pitch = columns::has_rest_pitch(&vehicle);
        let expected = (scenario.duration_s / scenario.sample_interval_s).ceil() as usize + 2;
        let mut values: Vec<Vec<f64>> =
            specs.iter().map(|_| Vec::with_capacity(expected)).collect();
        let mut row = Vec::with_capacity(specs.len());
        let summary = Simulation::new(vehicle.clone(), scenario.clone())
            .run_streaming(
                |_| {},
                |sample| {
                    columns::row(sample, &vehicle, rest_pitch, &mut row);
                    for (column, v) in values.iter_mut().zip(&row) {
                        column.push(*v);
                    }
                },
            )
            .map_err(|e| Failure::Run(format!("scenario {} failed: {e}", scenario.name)))?;
        let series = Series {
            headers: specs.iter().map(|c| c.header).collect(),
            units: specs.iter().map(|c| c.unit).collect(),
            values,
        };
        Ok((series, RunSummary::new(&summary, &scenario, &vehicle)))
    })?;
    let arrays = PyDict::new(py);
    let units = PyDict::new(py);
    for ((header, unit), column) in series.headers.iter().zip(&series.units).zip(series.values) {
        // The vector becomes the array's buffer: no copy.
        let array: Bound<'py, PyArray1<f64>> = column.into_pyarray(py);
        arrays.set_item(header, array)?;
        units.set_item(header, unit)?;
    }
    Ok((arrays, units, summary))
}

/// The built-in scenario names, as `sepiida scenarios` lists them.
#[pyfunction]
fn scenarios() -> Vec<&'static str> {
    builtin_names()
}

/// The Rust extension of the `sepiida` package.
#[pymodule]
fn _sepiida(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Glide>()?;
    m.add_class::<RunSummary>()?;
    m.add_function(wrap_pyfunction!(trim, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::read_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::shard_ranges, m)?)?;
    m.add_function(wrap_pyfunction!(ident::ident_glider, m)?)?;
    m.add_function(wrap_pyfunction!(ident::predict_glider_w, m)?)?;
    m.add_function(wrap_pyfunction!(ident_vehicle::ident_vehicle, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
