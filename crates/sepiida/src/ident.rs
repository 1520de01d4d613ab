//! `sepiida ident`: identification. `sepiida ident glider` fits a glider flight model
//! (steady or dynamic) to Slocum or Seaglider dives and reports the parameters with their
//! uncertainty, the fit and held-out residuals, plots and the series.

mod report;
mod vehicle;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::anyhow;
use clap::{Args, Subcommand, ValueEnum};
use sepiida_ident::glider::files::{self as load, Source};
use sepiida_ident::glider::{
    Family, GliderFitError, GliderFitSettings, ModelKind, ParamId, SettingError, fit_glider,
    parameter_named, window_refused,
};
use sepiida_model::validate::{Invalid, quoted};

use crate::failure::{Classify, Failure};
use crate::output::run_out_dir;

/// Arguments of `sepiida ident`.
#[derive(Debug, Args)]
pub struct IdentArgs {
    #[command(subcommand)]
    command: IdentCommand,
}

#[derive(Debug, Subcommand)]
enum IdentCommand {
    /// Fit a glider flight model to Slocum (.dbd + .ebd) or Seaglider (p*.nc) dives.
    ///
    /// The measurement is the vertical velocity from dP/dt; the model predicts it from pitch,
    /// buoyancy change and in-situ density (from the CTD, TEOS-10). Prints the parameters
    /// (value, ±σ, free/fixed, bounds), the correlation matrix, a constraint verdict, and the
    /// RMS and mean of the residual (model − measured) on the fitted and the held-out
    /// samples. Writes into the output folder: summary.txt (the printed report), series.csv
    /// (one row per sample), w.png/.svg (measured and modelled w, residual and depth against
    /// time) and residual_depth.png/.svg (mean and RMS residual in 1 m depth bins).
    Glider(GliderArgs),
    /// Fit our vehicle's pitch parameters to logs of its characterisation routines.
    ///
    /// r_p3, the pitch inertia, K_Ω1/K_Ω2, the mass servo's rate and lag, the PWM scale and
    /// the end stop, fitted to flight logs or CSV files of its
    /// characterisation routines (PWM staircase, mass steps, PWM cycle), by simulating our
    /// plant. Writes summary.txt, the fitted vehicle.toml, and per experiment fit-*.csv and
    /// measured-against-modelled figures with the residuals.
    Vehicle(vehicle::VehicleArgs),
}

/// Steady or dynamic flight model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModelArg {
    /// Each sample in steady glide.
    Steady,
    /// Equations of motion with added mass, integrated over the whole series.
    Dynamic,
}

/// Which part of the data the fit uses when the data are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Half {
    /// Fit the earlier part, score the later.
    First,
    /// Fit the later part, score the earlier.
    Second,
}

#[derive(Debug, Args)]
struct GliderArgs {
    /// Slocum flight and science files (a .dbd finds its .ebd beside it, and back) or
    /// Seaglider basestation p*.nc files; several are fitted together.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// Flight model.
    #[arg(long, value_enum, default_value = "steady")]
    model: ModelArg,
    /// The free parameters, comma-separated; all others are fixed [default: Slocum
    /// cd0,mass_kg; Seaglider hd_a,hd_b,volume_m3]. Names: volume_m3, mass_kg,
    /// compress_per_pa, expan_per_k, air_volume_m3, drag_drift_per_day and Slocum cd0, cd1,
    /// ah, aw or Seaglider hd_a, hd_b, hd_c (short forms: mass, volume, compress, …).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    free: Option<Vec<String>>,
    /// Fix parameters at values (SI units), e.g. --fix ah=3.8,cd1=10.5.
    #[arg(long, value_delimiter = ',', value_name = "NAME=VALUE")]
    fix: Vec<String>,
    /// Start values of free parameters (SI units), e.g. --start cd0=0.2.
    #[arg(long, value_delimiter = ',', value_name = "NAME=VALUE")]
    start: Vec<String>,
    /// Bounds of parameters, e.g. --bound compress_per_pa=0..1e-8 (either side may be
    /// empty: none).
    #[arg(long, value_delimiter = ',', value_name = "NAME=LO..HI")]
    bound: Vec<String>,
    /// Depth window of the fitted samples, m (sea pressure in dbar), e.g. 10..30 or 5..
    #[arg(long, value_name = "MIN..MAX", default_value = "5..")]
    depth: String,
    /// Depth window of the scored samples [default: the --depth window].
    #[arg(long, value_name = "MIN..MAX")]
    score_depth: Option<String>,
    /// Leave out samples with |pitch| below this from the fit (deg): turnarounds, stalls.
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    min_pitch_deg: f64,
    /// Leave out samples while the buoyancy engine runs and this long after (s).
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pump_guard_s: f64,
    /// Fit on part of the data and score the rest: the fraction (by time) of the scored
    /// samples that lies in the fitted part, e.g. 0.5.
    #[arg(long, value_name = "FRACTION")]
    split: Option<f64>,
    /// With a split (0.5 when --split is not given): fit the first or the second part.
    #[arg(long, value_enum, value_name = "first|second")]
    fit_half: Option<Half>,
    /// Added mass along and across the body axis, as fractions of the mass (dynamic model).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "K1,K2",
        default_value = "0.2,0.92"
    )]
    added_mass: Vec<f64>,
    /// Dynamic model: include the turning of the added-mass tensor with pitch (M v̇ = F − Ṁ v).
    #[arg(long)]
    momentum: bool,
    /// Density that converts dP/dt into vertical velocity (kg/m³) [default: Slocum 1024,
    /// Seaglider the file's sg_cal_rho0].
    #[arg(long, value_name = "KG_M3")]
    rho0: Option<f64>,
    /// Slocum: folder of the .cac sensor-list caches [default: cac/ beside the files, else
    /// their folder].
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
    /// Cut a series where samples are more than this far apart (s); the dynamic model
    /// restarts at each piece.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    max_gap_s: f64,
    /// Output folder, created if missing; one holding files of an earlier `ident glider` is
    /// reused, one holding anything else refused [default: out/ident, or out/ident-2, -3, …
    /// when that holds a run: a fresh folder per run].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write only summary.txt and series.csv, not the figures.
    #[arg(long)]
    no_plots: bool,
}

/// Run `sepiida ident …`.
pub fn run(args: IdentArgs) -> Result<ExitCode, Failure> {
    match args.command {
        IdentCommand::Glider(a) => glider(a),
        IdentCommand::Vehicle(a) => vehicle::run(a),
    }
}

/// A depth window "MIN..MAX" (either side may be empty).
fn parse_window(option: &str, text: &str) -> Result<(f64, f64), Invalid> {
    let refused = || window_refused(option, &quoted(text));
    let (lo, hi) = text.split_once("..").ok_or_else(refused)?;
    let num = |s: &str, empty: f64| -> Result<f64, Invalid> {
        let s = s.trim();
        if s.is_empty() {
            return Ok(empty);
        }
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(refused)
    };
    let (lo, hi) = (num(lo, f64::NEG_INFINITY)?, num(hi, f64::INFINITY)?);
    if lo >= hi {
        return Err(refused());
    }
    Ok((lo, hi))
}

/// "NAME=VALUE" into (parameter, value).
fn parse_assignment(
    option: &'static str,
    text: &str,
    family: &Family,
) -> anyhow::Result<(ParamId, f64)> {
    let shape = || {
        Invalid::new(option, quoted(text), "NAME=VALUE with VALUE a number").because("e.g. ah=3.8")
    };
    let (name, value) = text.split_once('=').ok_or_else(shape)?;
    let id = parse_name(option, name, family)?;
    let v = value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(shape)?;
    Ok((id, v))
}

/// A parameter name given to `option` (`--free`, `--fix`, …), resolved for `family`.
fn parse_name(option: &'static str, name: &str, family: &Family) -> anyhow::Result<ParamId> {
    parameter_named(option.trim_start_matches('-'), name, family).map_err(|e| anyhow!(cli(&e)))
}

/// A setting's error as the command line words it: the setting as its option
/// (`` `--min-pitch-deg` = 120 is not allowed: [0, 90] deg ``).
fn cli(e: &SettingError) -> String {
    let mut invalid = e.0.clone();
    invalid.key = format!("--{}", invalid.key.replace('_', "-"));
    invalid.to_string()
}

/// A fit's error as the command line words it, and whether the input is at fault.
fn fit_failure(e: GliderFitError) -> Failure {
    let bad = e.is_bad_input();
    let message = match &e {
        GliderFitError::Setting(s) => cli(s),
        other => other.to_string(),
    };
    if bad {
        Failure::BadInput(anyhow!(message))
    } else {
        Failure::Run(anyhow!(message))
    }
}

/// The command line's choices as the library's settings, checked before any file is read.
fn settings(args: &GliderArgs, family: &Family) -> anyhow::Result<GliderFitSettings> {
    let mut o = GliderFitSettings {
        model: match args.model {
            ModelArg::Steady => ModelKind::Steady,
            ModelArg::Dynamic => ModelKind::Dynamic,
        },
        ..GliderFitSettings::default()
    };
    if let Some(free) = &args.free {
        let mut chosen = Vec::new();
        for name in free {
            chosen.push(parse_name("--free", name, family)?);
        }
        o.free = Some(chosen);
    }
    for text in &args.fix {
        o.fix.push(parse_assignment("--fix", text, family)?);
    }
    for text in &args.start {
        o.start.push(parse_assignment("--start", text, family)?);
    }
    for text in &args.bound {
        let (name, range) = text.split_once('=').ok_or_else(|| {
            Invalid::new("--bound", quoted(text), "NAME=LO..HI").because("e.g. ah=3..5")
        })?;
        let id = parse_name("--bound", name, family)?;
        let (lo, hi) = parse_window("--bound", range)?;
        o.bound.push((id, lo, hi));
    }
    o.depth = parse_window("--depth", &args.depth)?;
    o.score_depth = match &args.score_depth {
        Some(s) => Some(parse_window("--score-depth", s)?),
        None => None,
    };
    o.min_pitch_deg = args.min_pitch_deg;
    o.pump_guard_s = args.pump_guard_s;
    o.max_gap_s = args.max_gap_s;
    o.split = args.split;
    o.fit_half = args.fit_half.map(|h| match h {
        Half::First => sepiida_ident::glider::Half::First,
        Half::Second => sepiida_ident::glider::Half::Second,
    });
    o.added_mass = match args.added_mass.as_slice() {
        [k1, k2] => (*k1, *k2),
        other => {
            let written: Vec<String> = other.iter().map(f64::to_string).collect();
            return Err(
                Invalid::new("--added-mass", written.join(","), "two numbers K1,K2")
                    .because("e.g. 0.2,0.92")
                    .into(),
            );
        }
    };
    o.momentum = args.momentum;
    o.rho0 = args.rho0;
    o.validate(family).map_err(|e| anyhow!(cli(&e)))?;
    Ok(o)
}

fn glider(args: GliderArgs) -> Result<ExitCode, Failure> {
    // Every option is checked before a file is read.
    let source = load::source_of(&args.files).bad_input()?;
    let family = match source {
        Source::Slocum => Family::slocum(),
        Source::Seaglider => Family::seaglider(),
    };
    let settings = settings(&args, &family).bad_input()?;
    let loaded = load::load(&args.files, args.cache.as_deref(), settings.max_gap_s).bad_input()?;
    let fitted = fit_glider(&loaded.series, &loaded.glider(), &settings).map_err(fit_failure)?;

    let out = run_out_dir(
        args.out.as_deref(),
        Path::new("out/ident"),
        report::SUMMARY,
        &report::OUTPUT_FILES,
    )?;
    let (dmin, dmax) = settings.depth;
    let (smin, smax) = settings.score_depth.unwrap_or(settings.depth);
    let run = report::Run {
        args: &args,
        loaded: &loaded,
        config: &fitted.config,
        model: &fitted.model,
        fitted: &fitted.report,
        predictions: &fitted.predictions,
        fit_flags: &fitted.fit_flags,
        score_flags: &fitted.score_flags,
        fit_stats: fitted.fit_stats,
        score_stats: fitted.score_stats,
        held_out: fitted.held_out,
        cut_time: fitted.cut_time_s,
        fit_seconds: fitted.fit_seconds,
        dmin,
        dmax,
        smin,
        smax,
    };
    report::write(&run, &out)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_parse_with_open_sides() {
        assert_eq!(parse_window("--depth", "10..30").unwrap(), (10.0, 30.0));
        assert_eq!(
            parse_window("--depth", "5..").unwrap(),
            (5.0, f64::INFINITY)
        );
        assert_eq!(
            parse_window("--depth", "..30").unwrap(),
            (f64::NEG_INFINITY, 30.0)
        );
        let e = parse_window("--depth", "30..10").unwrap_err().to_string();
        assert_eq!(
            e,
            "`--depth` = \"30..10\" is not allowed: MIN..MAX with MIN < MAX, in m (either side \
             may be left open, e.g. 10..30 or 5..)"
        );
        let e = parse_window("--depth", "ten").unwrap_err().to_string();
        assert!(
            e.starts_with("`--depth` = \"ten\" is not allowed: MIN..MAX"),
            "{e}"
        );
    }

    #[test]
    fn assignments_name_the_allowed_parameters() {
        let f = Family::slocum();
        assert_eq!(
            parse_assignment("--fix", "ah=3.8", &f).unwrap(),
            (ParamId::Ah, 3.8)
        );
        assert_eq!(
            parse_assignment("--fix", "mass=60", &f).unwrap(),
            (ParamId::MassKg, 60.0)
        );
        let e = parse_assignment("--fix", "hd_a=0.003", &f)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`--fix` = \"hd_a\" is not allowed: one of ") && e.contains("\"cd0\""),
            "{e}"
        );
        let e = parse_assignment("--fix", "wings=2", &f)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`--fix` = \"wings\" is not allowed: one of \"volume_m3\""),
            "{e}"
        );
    }
}
