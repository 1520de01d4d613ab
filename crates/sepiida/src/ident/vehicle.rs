//! `sepiida ident vehicle`: our vehicle's pitch parameters from its characterisation
//! routines (the PWM staircase, the mass steps, the PWM cycle), by simulating our plant
//! against the logged pitch, pitch rate and mass position.
//!
//! Prints the parameter table (value ± standard error, the vehicle file's value, bounds),
//! the initial states, the correlation matrix, the verdict and what each experiment alone
//! constrains; writes summary.txt, the fitted vehicle file (each fitted value with its ± and
//! source in its comment; `--write` edits the --vehicle file in place), and per experiment
//! the series (CSV) and a figure of measured against modelled and the residuals.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::Args;
use sepiida_hull::vehicle_edit::{self, Update};
use sepiida_ident::Termination;
use sepiida_ident::vehicle::files::{self as input, label_of};
use sepiida_ident::vehicle::{
    Channel, VehicleFitOptions, VehicleFitSettings, VehicleIdentification, VehicleParam, identify,
};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_report::{Figure, Line, Panel, TimeTable, csv_identifier, render_png, render_svg};

use crate::failure::{Classify, Failure};
use crate::output::{run_out_dir, write_csv};

/// The tool's name in the comments it writes into a vehicle file.
const TOOL: &str = "sepiida ident vehicle";

/// Arguments of `sepiida ident vehicle`.
#[derive(Debug, Args)]
pub struct VehicleArgs {
    /// Flight logs (.mcap, as `sepiida sitl` and `sepiida fly` write them: each unbroken run
    /// of MISSION cycles is one experiment) or CSV files (columns t_s, pwm, pitch_deg and
    /// optionally pitch_rate_deg_s, mass_position_cm, bladder_command_cm3, depth_m). Several
    /// are fitted together: they share the vehicle, each has its own initial pitch and rate.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The vehicle file the flight software flew with: the start of the fit, the parameters
    /// not fitted, and the PWM calibration that turns a logged stroke command back into the
    /// count the actuator was sent. Without it, the built-in paper vehicle.
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The parameters to fit, comma-separated [default: all]: r_p3, inertia, k_omega1,
    /// k_omega2, servo_rate, servo_lag, pwm_scale, end_stop.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    free: Option<Vec<String>>,
    /// The logged channels to fit, comma-separated [default: pitch,mass_position]: pitch,
    /// pitch_rate, mass_position.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    channels: Option<Vec<String>>,
    /// Noise (1σ) of the logged pitch, degrees: its weight in the fit.
    #[arg(long, value_name = "DEG", default_value_t = 0.1)]
    pitch_sigma_deg: f64,
    /// Noise (1σ) of the logged pitch rate, deg/s.
    #[arg(long, value_name = "DEG_S", default_value_t = 0.003_f64.to_degrees())]
    rate_sigma_deg_s: f64,
    /// Noise (1σ) of the mass position feedback, cm.
    #[arg(long, value_name = "CM", default_value_t = 0.03)]
    mass_sigma_cm: f64,
    /// Largest integration step of the simulation inside the fit (s).
    #[arg(long, value_name = "S", default_value_t = 0.01)]
    step_s: f64,
    /// Also write the fitted values into the --vehicle file itself (its comments and layout
    /// kept), as `sepiida hull --write` does.
    #[arg(long, requires = "vehicle")]
    write: bool,
    /// Output folder, created if missing; one holding files of an earlier `ident vehicle` is
    /// reused, one holding anything else refused [default: out/ident-vehicle, or
    /// out/ident-vehicle-2, -3, … when that holds a run: a fresh folder per run].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write no figures.
    #[arg(long)]
    no_plots: bool,
}

/// The fitted vehicle file, in the output folder.
const FITTED_VEHICLE: &str = "vehicle.toml";
/// The summary, written last by every run.
const SUMMARY: &str = "summary.txt";

/// Run `sepiida ident vehicle`.
pub fn run(a: VehicleArgs) -> Result<ExitCode, Failure> {
    let (vehicle_text, vehicle_origin) = match &a.vehicle {
        Some(p) => (
            fs::read_to_string(p)
                .with_context(|| format!("vehicle file {}: cannot read the file", p.display()))
                .bad_input()?,
            p.display().to_string(),
        ),
        None => (
            PAPER_VEHICLE_TOML.to_string(),
            "built-in paper vehicle, vehicles/sepiida.toml".to_string(),
        ),
    };
    let base = Vehicle::from_toml_str(&vehicle_text)
        .with_context(|| format!("vehicle file {vehicle_origin}"))
        .bad_input()?;
    let options = options(&a).bad_input()?;

    let input::Loaded { experiments, notes } = input::load_all(&a.files, &base)
        .map_err(|e| anyhow!(e))
        .bad_input()?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "sepiida ident vehicle: {} experiment(s) on {vehicle_origin}",
        experiments.len()
    );
    for e in &experiments {
        let _ = writeln!(
            text,
            "  {}: {} samples, {:.1} s, PWM {:.2} … {:.2}{}",
            e.label,
            e.len(),
            e.duration_s(),
            e.pwm.iter().copied().fold(f64::INFINITY, f64::min),
            e.pwm.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            if e.mass_position_m.is_some() {
                ", mass position logged"
            } else {
                ""
            }
        );
    }
    for n in &notes {
        let _ = writeln!(text, "  note: {n}");
    }

    let started = Instant::now();
    let result = identify(&base, experiments, &options)
        .context("the fit failed")
        .run_failed()?;
    let wall = started.elapsed();
    report(&mut text, &result, wall.as_secs_f64());

    let stems: Vec<String> = result
        .series
        .iter()
        .enumerate()
        .map(|(k, s)| format!("fit-{}-{}", k + 1, csv_identifier(&s.label)))
        .collect();
    let mut ours = vec![FITTED_VEHICLE.to_string(), SUMMARY.to_string()];
    for stem in &stems {
        ours.extend(["csv", "png", "svg"].map(|ext| format!("{stem}.{ext}")));
    }
    let ours: Vec<&str> = ours.iter().map(String::as_str).collect();
    let out = run_out_dir(
        a.out.as_deref(),
        Path::new("out/ident-vehicle"),
        SUMMARY,
        &ours,
    )?;
    let mut files = Vec::new();
    let sources = a
        .files
        .iter()
        .map(|p| label_of(p))
        .collect::<Vec<_>>()
        .join(", ");
    let updates = updates(&result, &base, &sources);
    let fitted_path = out.join(FITTED_VEHICLE);
    write_vehicle(&vehicle_text, &updates, &fitted_path)?;
    files.push(fitted_path);
    if a.write
        && let Some(p) = &a.vehicle
    {
        write_vehicle(&vehicle_text, &updates, p)?;
        files.push(p.clone());
    }
    let skipped: Vec<&str> = result
        .parameters
        .iter()
        .filter(|p| p.free && p.std_error.is_none())
        .map(|p| p.param.name())
        .collect();
    if !skipped.is_empty() {
        let _ = writeln!(
            text,
            "\nnot written to the vehicle file (no standard error: unseen, on a bound or singular): {}",
            skipped.join(", ")
        );
    }

    for (s, stem) in result.series.iter().zip(&stems) {
        let table = series_table(s).run_failed()?;
        let csv = out.join(format!("{stem}.csv"));
        write_csv(&table, &csv).run_failed()?;
        files.push(csv);
        if !a.no_plots {
            let figure = figure(s);
            for ext in ["png", "svg"] {
                let path = out.join(format!("{stem}.{ext}"));
                let r = if ext == "png" {
                    render_png(&table, &figure, &path)
                } else {
                    render_svg(&table, &figure, &path)
                };
                r.with_context(|| format!("cannot draw {}", path.display()))
                    .run_failed()?;
                files.push(path);
            }
        }
    }
    let summary = out.join(SUMMARY);
    files.push(summary.clone());
    let _ = writeln!(text, "\nfiles:");
    for f in &files {
        let _ = writeln!(text, "  {}", f.display());
    }
    fs::write(&summary, &text)
        .with_context(|| format!("cannot write {}", summary.display()))
        .run_failed()?;
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}

/// The fit's options from the command line (the library checks them; its errors are worded
/// with the options' names).
fn options(a: &VehicleArgs) -> anyhow::Result<VehicleFitOptions> {
    VehicleFitSettings {
        free: a.free.clone(),
        channels: a.channels.clone(),
        pitch_sigma_deg: a.pitch_sigma_deg,
        rate_sigma_deg_s: a.rate_sigma_deg_s,
        mass_sigma_cm: a.mass_sigma_cm,
        step_s: a.step_s,
    }
    .options()
    .map_err(|e| anyhow!(super::cli(&e)))
}

/// A value in display units with its standard error, e.g. "2.6012 ± 0.0031 cm".
fn with_error(p: VehicleParam, v: f64, se: Option<f64>) -> String {
    let (unit, f) = p.display_unit();
    match se {
        Some(s) => format!("{:.6} ± {:.2e} {unit}", v * f, s * f),
        None => format!("{:.6} {unit}", v * f),
    }
}

/// The printed report.
fn report(text: &mut String, r: &VehicleIdentification, wall_s: f64) {
    let termination = match &r.fit.termination {
        Termination::Converged => "converged".to_string(),
        Termination::MaxEvaluations => "stopped: evaluation budget spent".to_string(),
        Termination::Failed(why) => format!("stopped: {why}"),
    };
    let _ = writeln!(
        text,
        "\nfit: {termination}, {} simulations of the whole set, {wall_s:.2} s",
        r.evaluations
    );
    for n in &r.start_notes {
        let (unit, f) = n.param.display_unit();
        let _ = writeln!(
            text,
            "  start of {}: {:.4} {unit} instead of the file's {:.4}: {}",
            n.param,
            n.start * f,
            n.file_value * f,
            n.reason
        );
    }
    let _ = writeln!(
        text,
        "\n{:<11} {:<42} {:>34} {:>8} {:>14}  status",
        "parameter", "what", "fitted ± 1σ", "±%", "file"
    );
    for p in &r.parameters {
        let (unit, f) = p.param.display_unit();
        let status = if !p.free {
            "fixed".to_string()
        } else if p.unseen {
            "free, UNSEEN by the data (kept at its start)".to_string()
        } else if p.at_bound {
            format!(
                "free, ON A BOUND [{:.4}, {:.4}] {unit}",
                p.bounds.0 * f,
                p.bounds.1 * f
            )
        } else {
            "fitted".to_string()
        };
        let rel = p.std_error.map_or("—".to_string(), |s| {
            format!("{:.2}", 100.0 * s / p.value.abs())
        });
        let _ = writeln!(
            text,
            "{:<11} {:<42} {:>34} {:>8} {:>14}  {status}",
            p.param.name(),
            p.param.description(),
            with_error(p.param, p.value, p.std_error),
            rel,
            format!("{:.6}", p.file_value * f),
        );
    }
    let _ = writeln!(
        text,
        "±: robust to the residuals' correlation in time (Newey–West); if they were independent:"
    );
    for p in r
        .parameters
        .iter()
        .filter(|p| p.std_error_independent.is_some())
    {
        let (unit, f) = p.param.display_unit();
        let _ = writeln!(
            text,
            "  {:<11} ± {:.2e} {unit}",
            p.param.name(),
            p.std_error_independent.unwrap_or(f64::NAN) * f
        );
    }
    let _ = writeln!(text, "\ninitial state of each experiment (fitted):");
    for (s, e) in r.initial.iter().zip(&r.series) {
        let se =
            |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{:.2e}", x.to_degrees()));
        let _ = writeln!(
            text,
            "  {:<28} pitch {:>8.3} ± {} deg, rate {:>8.4} ± {} deg/s",
            e.label,
            s.pitch_rad.to_degrees(),
            se(s.pitch_std_error),
            s.rate_rad_s.to_degrees(),
            se(s.rate_std_error)
        );
    }
    if let Some(c) = &r.correlation {
        let names: Vec<String> = r
            .estimated
            .iter()
            .map(|s| VehicleIdentification::slot_name(*s))
            .collect();
        let _ = writeln!(text, "\ncorrelation matrix:");
        let _ = write!(text, "{:>11}", "");
        for n in &names {
            let _ = write!(text, " {:>10}", n);
        }
        let _ = writeln!(text);
        for (i, n) in names.iter().enumerate() {
            let _ = write!(text, "{n:>11}");
            for j in 0..names.len() {
                let _ = write!(text, " {:>10.3}", c[(i, j)]);
            }
            let _ = writeln!(text);
        }
    }
    let pair = r.max_correlation.1.map_or(String::new(), |(a, b)| {
        format!(
            " ({} and {})",
            VehicleIdentification::slot_name(a),
            VehicleIdentification::slot_name(b)
        )
    });
    let _ = writeln!(
        text,
        "\ncondition number {:.3e}, largest |correlation| {:.3}{pair}\nverdict: {}",
        r.condition_number,
        r.max_correlation.0,
        r.verdict.describe()
    );
    let _ = writeln!(
        text,
        "\nwhat each experiment alone constrains (±% of the fitted value with the others free; — not seen):"
    );
    for c in &r.per_experiment {
        let _ = write!(text, "  {:<28}", c.label);
        for (p, s) in &c.std_error {
            let v = r.parameter(*p).value.abs();
            match s {
                Some(s) => {
                    let _ = write!(text, " {}={:.2}%", p.name(), 100.0 * s / v);
                }
                None => {
                    let _ = write!(text, " {}=—", p.name());
                }
            }
        }
        let _ = writeln!(text);
        let _ = write!(text, "  {:<28}", "");
        for (ch, rms) in &c.rms {
            let (unit, f) = ch.display_unit();
            let _ = write!(text, " RMS {} {:.4} {unit}", ch.name(), rms * f);
        }
        let _ = writeln!(text, " ({} samples)", c.samples);
    }
}

/// The vehicle-file values of the fitted parameters that have a standard error.
fn updates(r: &VehicleIdentification, base: &Vehicle, sources: &str) -> Vec<Update> {
    r.parameters
        .iter()
        .filter(|p| p.free)
        .filter_map(|p| {
            let se = p.std_error?;
            let (table, key, value) = p.param.file_entry(base, p.value);
            // The file's unit: propagate the error through the file's form of the value.
            let (_, _, plus) = p.param.file_entry(base, p.value + se);
            let file_se = (plus - value).abs();
            Some(Update::new(
                table,
                key,
                value,
                format!(
                    "{} ± {} (1σ){} from {sources}",
                    fmt_sig(value, 6),
                    fmt_sig(file_se, 2),
                    file_note(p.param),
                ),
            ))
        })
        .collect()
}

/// `v` to `digits` significant digits, as Rust prints the rounded number (no exponent
/// unless the number needs one).
fn fmt_sig(v: f64, digits: usize) -> String {
    let r: f64 = format!("{v:.*e}", digits.saturating_sub(1))
        .parse()
        .unwrap_or(v);
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

/// What the written value is, where the file's key is not the fitted quantity itself.
fn file_note(p: VehicleParam) -> &'static str {
    match p {
        VehicleParam::PitchInertia => ", fitted J_h + J_f2 less the file's J_h",
        VehicleParam::PwmScale => ", from the fitted PWM → r_m scale at the file's stroke",
        _ => "",
    }
}

/// Write `updates` into `text` and the result to `target`, after checking that it loads.
fn write_vehicle(text: &str, updates: &[Update], target: &Path) -> Result<(), Failure> {
    let what = format!("vehicle file {}", target.display());
    let new = vehicle_edit::apply_as(TOOL, text, updates, true)
        .with_context(|| what.clone())
        .bad_input()?;
    Vehicle::from_toml_str(&new)
        .with_context(|| format!("{what}: the fitted file would not load; not written"))
        .run_failed()?;
    fs::write(target, new)
        .with_context(|| format!("cannot write {}", target.display()))
        .run_failed()
}

/// Column name of a channel's series.
fn column(c: Channel, what: &str) -> String {
    format!("{}_{what}", c.name())
}

/// One experiment's series in display units: measured, modelled, residual per channel.
fn series_table(s: &sepiida_ident::vehicle::ExperimentSeries) -> anyhow::Result<TimeTable> {
    let mut t = TimeTable::new(s.time_s.clone());
    for (c, measured, modelled) in &s.channels {
        let (unit, f) = c.display_unit();
        let scaled = |v: &[f64]| v.iter().map(|x| x * f).collect::<Vec<f64>>();
        let residual: Vec<f64> = modelled
            .iter()
            .zip(measured)
            .map(|(m, y)| (m - y) * f)
            .collect();
        t.push_column(column(*c, "measured"), unit, scaled(measured))?;
        t.push_column(column(*c, "modelled"), unit, scaled(modelled))?;
        t.push_column(column(*c, "residual"), unit, residual)?;
    }
    t.check_lengths()?;
    Ok(t)
}

/// Measured against modelled, and the residual, for each channel.
fn figure(s: &sepiida_ident::vehicle::ExperimentSeries) -> Figure {
    let mut panels = Vec::new();
    for (c, _, _) in &s.channels {
        let (unit, _) = c.display_unit();
        let name = c.name().replace('_', " ");
        panels.push(Panel::new(
            format!("{name} ({unit})"),
            vec![
                Line::solid(column(*c, "measured"), "measured"),
                Line::dashed(column(*c, "modelled"), "modelled (fitted)"),
            ],
        ));
        panels.push(Panel::new(
            format!("{name} residual ({unit})"),
            vec![Line::solid(column(*c, "residual"), "modelled − measured")],
        ));
    }
    Figure {
        title: format!("sepiida ident vehicle: {}", s.label),
        x_label: "time (s)".to_string(),
        panels,
        markers: Vec::new(),
    }
}
