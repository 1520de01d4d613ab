//! `sepiida ident`: identification. `sepiida ident glider` fits a glider flight model
//! (steady or dynamic) to Slocum or Seaglider dives and reports the parameters with their
//! uncertainty, the fit and held-out residuals, plots and the series.

mod load;
mod report;
mod vehicle;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, anyhow, bail};
use clap::{Args, Subcommand, ValueEnum};
use sepiida_ident::glider::{
    Family, GliderConfig, GliderModel, ModelKind, ParamId, Selection, default_parameters,
};
use sepiida_ident::{FitOptions, Parameter, fit};

use crate::failure::{Classify, Failure};
use load::Source;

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
    /// Output folder, created if missing [default: out/ident].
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
fn parse_window(option: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let (lo, hi) = text.split_once("..").ok_or_else(|| {
        anyhow!("{option} {text:?}: expected MIN..MAX in metres, e.g. 10..30 or 5..")
    })?;
    let num = |s: &str, empty: f64| -> anyhow::Result<f64> {
        let s = s.trim();
        if s.is_empty() {
            return Ok(empty);
        }
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| anyhow!("{option} {text:?}: {s:?} is not a number"))
    };
    let (lo, hi) = (num(lo, f64::NEG_INFINITY)?, num(hi, f64::INFINITY)?);
    if lo >= hi {
        bail!("{option} {text:?}: the minimum must be below the maximum");
    }
    Ok((lo, hi))
}

/// "NAME=VALUE" into (parameter, value).
fn parse_assignment(option: &str, text: &str, family: &Family) -> anyhow::Result<(ParamId, f64)> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("{option} {text:?}: expected NAME=VALUE, e.g. ah=3.8"))?;
    let id = parse_name(option, name, family)?;
    let v = value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| anyhow!("{option} {text:?}: {value:?} is not a number"))?;
    Ok((id, v))
}

fn parse_name(option: &str, name: &str, family: &Family) -> anyhow::Result<ParamId> {
    let allowed = || {
        family
            .parameter_ids()
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let id = ParamId::parse(name).ok_or_else(|| {
        anyhow!(
            "{option}: unknown parameter {name:?}; allowed: {}",
            allowed()
        )
    })?;
    if !family.parameter_ids().contains(&id) {
        bail!(
            "{option}: {} is not a parameter of the {} model; allowed: {}",
            id.name(),
            family.name(),
            allowed()
        );
    }
    Ok(id)
}

/// The command line's changes to the parameter list, checked before any file is read.
#[derive(Debug, Default)]
struct Overrides {
    free: Option<Vec<ParamId>>,
    fix: Vec<(ParamId, f64)>,
    start: Vec<(ParamId, f64)>,
    bound: Vec<(ParamId, f64, f64)>,
}

fn overrides(args: &GliderArgs, family: &Family) -> anyhow::Result<Overrides> {
    let mut o = Overrides::default();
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
        let (name, range) = text
            .split_once('=')
            .ok_or_else(|| anyhow!("--bound {text:?}: expected NAME=LO..HI"))?;
        let id = parse_name("--bound", name, family)?;
        let (lo, hi) = parse_window("--bound", range)?;
        o.bound.push((id, lo, hi));
    }
    if let Some(free) = &o.free
        && free.iter().all(|id| o.fix.iter().any(|(f, _)| f == id))
    {
        bail!("--free: no free parameter left (name at least one that --fix does not fix)");
    }
    Ok(o)
}

/// The parameter list: defaults for the family, the basestation's values for a Seaglider,
/// then the command line. Returns it with the parameters whose start the user gave.
fn parameters(
    o: &Overrides,
    family: &Family,
    loaded: &load::Loaded,
) -> anyhow::Result<(Vec<Parameter>, Vec<ParamId>)> {
    let ids = family.parameter_ids();
    let mut params = default_parameters(family);
    let idx = |id: ParamId| ids.iter().position(|&x| x == id).expect("family parameter");
    match loaded.source {
        Source::Slocum => {
            // gliderflight's volume for a 60-litre Slocum: the mass is fitted against it.
            params[idx(ParamId::VolumeM3)].value = 60.0 / 1024.0;
        }
        Source::Seaglider => {
            let b = &loaded.basestation[0];
            let m = &b.model;
            for (id, v) in [
                (ParamId::MassKg, Some(m.mass_kg)),
                (ParamId::HdA, Some(m.hd_a)),
                (ParamId::HdB, Some(m.hd_b)),
                (ParamId::HdC, Some(m.hd_c)),
                (ParamId::CompressPerPa, Some(m.abs_compress_per_pa)),
                (ParamId::ExpanPerK, Some(m.therm_expan_per_k)),
                (ParamId::VolumeM3, b.volume0_m3),
            ] {
                if let Some(v) = v.filter(|v| v.is_finite()) {
                    let p = &mut params[idx(id)];
                    p.value = v.clamp(p.lower, p.upper);
                }
            }
            params[idx(ParamId::MassKg)].free = false;
            params[idx(ParamId::VolumeM3)].free = true;
        }
    }
    if let Some(free) = &o.free {
        for (p, id) in params.iter_mut().zip(ids) {
            p.free = free.contains(id);
        }
    }
    let mut explicit_start = Vec::new();
    for &(id, v) in &o.fix {
        let p = &mut params[idx(id)];
        p.free = false;
        p.value = v;
        explicit_start.push(id);
    }
    for &(id, v) in &o.start {
        params[idx(id)].value = v;
        explicit_start.push(id);
    }
    for &(id, lo, hi) in &o.bound {
        let p = &mut params[idx(id)];
        p.lower = lo;
        p.upper = hi;
    }
    for p in &params {
        p.validate().context("the parameters")?;
    }
    if !params.iter().any(|p| p.free) {
        bail!("--free: no free parameter left (name at least one)");
    }
    Ok((params, explicit_start))
}

fn glider(args: GliderArgs) -> Result<ExitCode, Failure> {
    // Every option is checked before a file is read.
    let source = load::source_of(&args.files).bad_input()?;
    let family = match source {
        Source::Slocum => Family::slocum(),
        Source::Seaglider => Family::seaglider(),
    };
    let changes = overrides(&args, &family).bad_input()?;
    let (dmin, dmax) = parse_window("--depth", &args.depth).bad_input()?;
    let (smin, smax) = match &args.score_depth {
        Some(s) => parse_window("--score-depth", s).bad_input()?,
        None => (dmin, dmax),
    };
    if !(0.0..=90.0).contains(&args.min_pitch_deg) {
        return Err(anyhow!(
            "--min-pitch-deg {}: allowed range 0..90",
            args.min_pitch_deg
        ))
        .bad_input();
    }
    if !(args.pump_guard_s >= 0.0 && args.pump_guard_s.is_finite()) {
        return Err(anyhow!(
            "--pump-guard-s {}: must be a number ≥ 0",
            args.pump_guard_s
        ))
        .bad_input();
    }
    if !(args.max_gap_s > 0.0 && args.max_gap_s.is_finite()) {
        return Err(anyhow!("--max-gap-s {}: must be > 0", args.max_gap_s)).bad_input();
    }
    let split = match (args.split, args.fit_half) {
        (None, None) => None,
        (Some(f), _) if !(f > 0.0 && f < 1.0) => {
            return Err(anyhow!("--split {f}: allowed range (0, 1), e.g. 0.5")).bad_input();
        }
        (f, half) => Some((f.unwrap_or(0.5), half.unwrap_or(Half::First))),
    };
    let (k1, k2) = match args.added_mass.as_slice() {
        [k1, k2] => (*k1, *k2),
        other => {
            return Err(anyhow!(
                "--added-mass: expected two numbers K1,K2 (e.g. 0.2,0.92), got {}",
                other.len()
            ))
            .bad_input();
        }
    };
    if let Some(r) = args.rho0
        && !(900.0..=1100.0).contains(&r)
    {
        return Err(anyhow!("--rho0 {r}: allowed range 900..1100 kg/m³")).bad_input();
    }

    let loaded = load::load(&args.files, args.cache.as_deref(), args.max_gap_s).bad_input()?;
    let kind = match args.model {
        ModelArg::Steady => ModelKind::Steady,
        ModelArg::Dynamic => ModelKind::Dynamic,
    };
    let mut config = match loaded.source {
        Source::Slocum => GliderConfig::slocum(kind),
        Source::Seaglider => {
            let b = &loaded.basestation[0];
            let mut c = GliderConfig::seaglider(kind);
            c.family = Family::Seaglider {
                length_m: b.length_m.unwrap_or(1.8),
                hd_s: b.model.hd_s,
            };
            c.rho0_kg_m3 = b.model.rho0_kg_m3;
            c.temperature_ref_c = b.model.temp_ref_c;
            c
        }
    };
    if let Some(r) = args.rho0 {
        config.rho0_kg_m3 = r;
    }
    config.added_mass_axial = k1;
    config.added_mass_normal = k2;
    config.momentum_form = args.momentum;
    let (mut params, explicit) = parameters(&changes, &config.family, &loaded).bad_input()?;

    let mut model = GliderModel::new(&loaded.series, config.clone()).bad_input()?;
    let fit_selection = Selection {
        depth_min_m: dmin,
        depth_max_m: dmax,
        min_abs_pitch_rad: args.min_pitch_deg.to_radians(),
        pump_guard_s: args.pump_guard_s,
        ..Selection::default()
    };
    let score_selection = Selection {
        depth_min_m: smin,
        depth_max_m: smax,
        ..Selection::default()
    };
    let fit_flags_all = model.select(&fit_selection);
    let score_flags_all = model.select(&score_selection);
    // With a split, the cut is placed in the scored samples (so that every model is scored on
    // the same held-out samples whatever its fit mask), and the fit takes its own selection
    // on the other side of the cut.
    let (fit_flags, score_flags, cut_time) = match split {
        None => (fit_flags_all.clone(), fit_flags_all.clone(), None),
        Some((fraction, half)) => {
            let (first, second) = model.split(&score_flags_all, fraction);
            let cut = (0..model.series_count())
                .flat_map(|s| {
                    let t = model.time_s(s).to_vec();
                    second[s]
                        .iter()
                        .enumerate()
                        .filter(|(_, f)| **f)
                        .map(move |(i, _)| t[i])
                        .collect::<Vec<_>>()
                })
                .fold(f64::INFINITY, f64::min);
            let fit: Vec<Vec<bool>> = (0..model.series_count())
                .map(|s| {
                    let t = model.time_s(s);
                    fit_flags_all[s]
                        .iter()
                        .zip(t)
                        .map(|(&f, &t)| f && ((t < cut) == (half == Half::First)))
                        .collect()
                })
                .collect();
            let score = if half == Half::First { second } else { first };
            (fit, score, Some(cut))
        }
    };
    model
        .set_samples(&fit_flags)
        .context("the fitted samples")
        .bad_input()?;
    // Start values of mass or volume from the data, unless the user or the basestation gave one.
    let mut values: Vec<f64> = params.iter().map(|p| p.value).collect();
    let is_free = |id: ParamId| {
        config
            .family
            .parameter_ids()
            .iter()
            .position(|&x| x == id)
            .is_some_and(|j| params[j].free && !explicit.contains(&id))
    };
    let (mass_free, volume_free) = (is_free(ParamId::MassKg), is_free(ParamId::VolumeM3));
    let basestation_volume = loaded
        .basestation
        .first()
        .is_some_and(|b| b.volume0_m3.is_some());
    if mass_free || (volume_free && !basestation_volume) {
        model.neutral_start(&mut values, mass_free, volume_free && !basestation_volume);
    }
    for (p, v) in params.iter_mut().zip(&values) {
        p.value = v.clamp(p.lower, p.upper);
    }

    let started = Instant::now();
    let fitted = fit(&mut model, &params, None, &FitOptions::default())
        .context("the fit")
        .run_failed()?;
    let fit_seconds = started.elapsed().as_secs_f64();
    let predictions = model
        .predict(&fitted.values())
        .context("the fitted model")
        .run_failed()?;
    let fit_stats = model.stats(&predictions, &fit_flags);
    let score_stats = model.stats(&predictions, &score_flags);

    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/ident"));
    let run = report::Run {
        args: &args,
        loaded: &loaded,
        config: &config,
        model: &model,
        fitted: &fitted,
        predictions: &predictions,
        fit_flags: &fit_flags,
        score_flags: &score_flags,
        fit_stats,
        score_stats,
        held_out: split.is_some(),
        cut_time,
        fit_seconds,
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
        assert!(e.contains("--depth") && e.contains("below"), "{e}");
        let e = parse_window("--depth", "ten").unwrap_err().to_string();
        assert!(e.contains("MIN..MAX"), "{e}");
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
        assert!(e.contains("not a parameter") && e.contains("cd0"), "{e}");
        let e = parse_assignment("--fix", "wings=2", &f)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown parameter") && e.contains("allowed"),
            "{e}"
        );
    }
}
