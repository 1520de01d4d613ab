//! `sepiida sitl`: the flight software flies a mission against the simulated vehicle, in
//! lockstep or paced to the wall clock, and the run is written out as a flight log, a time
//! series, two figures, the parameters it flew with and a summary.
//!
//! Also the tools around it: `sepiida params` (list, check, set a parameter file) and
//! `sepiida mission check`.

pub mod mission_cmd;
mod pacing;
pub mod params_cmd;
mod report;
mod setup;
mod summary;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use crate::output::{PROGRESS_STEPS, fresh_run_dir, progress_bar, write_csv};
use anyhow::{Context, anyhow};
use clap::Args;
use sepiida_report::{render_png, render_svg};
use sepiida_sim::sitl::{FaultAt, Sitl, SitlConfig, SitlEnd};
use sepiida_sim::sitl_analysis::{self as analysis, Row, RunEvents};

use crate::failure::{Classify, Failure};
use crate::inputs::load_vehicle;
use flight_log::FlightLog;
use sepiida_onboard::{flight_log, params_file};
use setup::ParamOverride;

/// Exit statuses of `sitl`, which adds one for a mission that did not complete.
pub const EXIT_STATUS_HELP: &str = "\
Exit status:
  0  the mission completed
  1  the run, or writing its results, failed
  2  an input file or argument is invalid (or --out already holds a flight.mcap)
  4  the run worked but the mission did not complete: the flight software aborted it
     (the summary and the log say why), or the time cap came first";

/// The flight log's name in the output folder.
const LOG: &str = "flight.mcap";

#[derive(Debug, Args)]
pub struct SitlArgs {
    /// Mission file (TOML), e.g. missions/yo-2-8m.toml.
    #[arg(value_name = "MISSION")]
    mission: PathBuf,
    /// Vehicle file (TOML). Without it, the built-in paper vehicle (vehicles/sepiida.toml).
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Fly a plant built from this vehicle file instead, while the flight software keeps the
    /// --vehicle file: the vehicle is not what its file says (identification and robustness
    /// tests). The PWM count links the two: a command leaves the flight software as a count
    /// on the --vehicle calibration and moves the mass by the plant's.
    #[arg(long, value_name = "FILE")]
    plant: Option<PathBuf>,
    /// Parameter file (TOML, `NAME = value` lines; `sepiida params list` shows them all).
    /// Without it, every parameter has its default.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Set a parameter on top of the file, e.g. --param PIT_KP=0.4 (repeatable). A value out
    /// of its bounds is refused.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = setup::parse_param_set)]
    param: Vec<ParamOverride>,
    /// Inject a fault at a simulated time, e.g. --inject leak@60 (repeatable). Faults:
    /// leak, pressure-fail, imu-freeze, mass-stall, mass-runaway, link-loss, low-battery,
    /// flood, light.
    #[arg(long = "inject", value_name = "FAULT@T")]
    inject: Vec<FaultAt>,
    /// Seed of the sensor noise; the same inputs and seed give the same run.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
    /// Pace each control period to the wall clock (a ground-station rehearsal) and print a
    /// status line every second, instead of running as fast as possible.
    #[arg(long)]
    realtime: bool,
    /// Output folder, created if missing [default: out/sitl-<mission name>, or
    /// out/sitl-<mission name>-2, -3, … when that holds a log: a fresh folder per run].
    /// Refused if it already holds a flight.mcap: logs are never overwritten.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Leave out the PNG/SVG figures.
    #[arg(long)]
    no_plots: bool,
}

pub fn run(a: SitlArgs) -> Result<ExitCode, Failure> {
    // Every input is checked before anything is written, so that a typo costs nothing.
    let (vehicle, vehicle_origin) = load_vehicle(a.vehicle.as_deref())?;
    let (params, params_origin) = setup::load_params(a.params.as_deref(), &a.param)?;
    let mission = setup::load_mission(&a.mission, &vehicle, &params)?;
    let plant = match &a.plant {
        Some(path) => Some(load_vehicle(Some(path))?),
        None => None,
    };

    let mut cfg = SitlConfig::new(vehicle.clone(), mission.clone(), params.clone());
    if let Some(plant) = &plant {
        cfg.vehicle = plant.0.clone();
        cfg.controller_vehicle = Some(vehicle.clone());
    }
    cfg.faults = a.inject.clone();
    cfg.seed = a.seed;
    let time_cap_s = cfg.max_duration_s;
    // A fault after the time cap can never strike: refused. One after the mission's time
    // limit may not (the mission usually ends first): said now, and in the summary after.
    for f in &a.inject {
        let text = summary::fault_text(f);
        if f.at_s >= time_cap_s {
            return Err(anyhow!(
                "--inject {text}: {} s is past the run's time cap of {time_cap_s:.0} s \
                 (MIS_OVERTIME × time_limit_s + 600 s), so it could never strike",
                f.at_s
            ))
            .bad_input();
        }
        if f.at_s > mission.time_limit_s {
            eprintln!(
                "warning: --inject {text} strikes after the mission's time_limit_s of {} s; \
                 if the mission ends first, the fault never strikes",
                mission.time_limit_s
            );
        }
    }
    // The mission name is validated to letters, digits, '-' and '_': a safe folder name.
    // Without --out each run gets a folder of its own, so a second run of the same mission
    // never meets the first one's log.
    let out_dir = match &a.out {
        Some(dir) => dir.clone(),
        None => fresh_run_dir(
            &Path::new("out").join(format!("sitl-{}", mission.name)),
            LOG,
        ),
    };
    let log_path = out_dir.join(LOG);
    if log_path.exists() {
        return Err(anyhow!(
            "{} already exists: flight logs are never overwritten; choose another --out, or \
             leave --out out for a fresh folder per run",
            log_path.display()
        ))
        .bad_input();
    }
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(anyhow!(
            "--out {}: is a file, not a folder; give a folder (created if missing)",
            out_dir.display()
        ))
        .bad_input();
    }
    fs::create_dir_all(&out_dir)
        .with_context(|| format!("cannot create the output folder {}", out_dir.display()))
        .run_failed()?;

    let period_s = 1.0 / params.values().loop_hz;

    let faults: Vec<String> = a.inject.iter().map(summary::fault_text).collect();
    let mut extra = BTreeMap::from([
        ("mission".to_string(), mission.name.clone()),
        ("mission_file".to_string(), a.mission.display().to_string()),
        ("vehicle_file".to_string(), vehicle_origin.to_string()),
        ("seed".to_string(), a.seed.to_string()),
        ("faults".to_string(), faults.join(",")),
        ("parameters".to_string(), params_origin.clone()),
        (
            "pacing".to_string(),
            if a.realtime { "realtime" } else { "lockstep" }.to_string(),
        ),
    ]);
    if let Some((_, origin)) = &plant {
        extra.insert("plant_file".to_string(), origin.to_string());
    }
    // The log is opened before the run, so that a run that is killed still leaves
    // everything up to its last second.
    let mut log =
        FlightLog::create(&log_path, &flight_log::meta(&vehicle.name, extra)).run_failed()?;

    let mut pacer = a.realtime.then(|| pacing::Pacer::new(period_s));
    let progress = if a.realtime {
        indicatif::ProgressBar::hidden()
    } else {
        progress_bar(format!("flying {}", mission.name))
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut log_error = None;
    let mut events = RunEvents::default();
    let mut sitl = Sitl::new(cfg);
    let started = Instant::now();
    let result = sitl.run(|r, t| {
        // The run goes on after a failed write (the closure cannot stop it), but nothing
        // more is written, and the run then fails with the first error.
        if log_error.is_none()
            && let Err(e) = log.write(r, t)
        {
            log_error = Some(e);
        }
        events.observe(r);
        rows.push(Row::new(r, t));
        if rows.len().is_multiple_of(50) {
            let fraction = (r.t_s / mission.time_limit_s).min(1.0);
            progress.set_position((fraction * PROGRESS_STEPS as f64).round() as u64);
        }
        if let Some(p) = pacer.as_mut() {
            p.after_cycle(r);
        }
    });
    let wall = started.elapsed();
    progress.finish_and_clear();
    let end = result
        .with_context(|| format!("mission {} failed in the simulation", mission.name))
        .run_failed()?;
    let not_struck = sitl.faults_not_struck();
    for f in &not_struck {
        eprintln!(
            "warning: --inject {} never struck: the run ended first",
            summary::fault_text(f)
        );
    }
    if let Some(e) = log_error {
        return Err(e)
            .with_context(|| format!("cannot write the flight log {}", log_path.display()))
            .run_failed();
    }
    log.finish()
        .with_context(|| format!("cannot finish the flight log {}", log_path.display()))
        .run_failed()?;
    let mut files = vec![log_path];

    let table = report::time_table(&rows)
        .context("cannot build the time series")
        .run_failed()?;
    let csv_path = out_dir.join("timeseries.csv");
    write_csv(&table, &csv_path).run_failed()?;
    files.push(csv_path);
    if !a.no_plots {
        let title = match &mission.description {
            Some(d) => format!("SITL {}: {d} ({})", mission.name, vehicle.name),
            None => format!("SITL {} ({})", mission.name, vehicle.name),
        };
        let markers = report::mode_markers(&rows, events.abort.as_ref().map(|(_, r)| r));
        let has_reference = rows.iter().any(|r| r.reference_rad.is_some());
        for (stem, figure) in [
            (
                "pitch",
                report::pitch(&title, has_reference, markers.clone()),
            ),
            ("depth", report::depth(&title, markers.clone())),
        ] {
            let png = out_dir.join(format!("{stem}.png"));
            render_png(&table, &figure, &png).run_failed()?;
            files.push(png);
            let svg = out_dir.join(format!("{stem}.svg"));
            render_svg(&table, &figure, &svg).run_failed()?;
            files.push(svg);
        }
    }
    let params_path = out_dir.join("params.toml");
    params_file::save_atomically(&params_path, &params.to_toml()).run_failed()?;
    files.push(params_path);

    let summary_path = out_dir.join("summary.txt");
    files.push(summary_path.clone());
    let last = rows.last();
    let tracking = analysis::tracking(&rows, &mission);
    let turns = analysis::yo_turns(&rows, &mission);
    let mission_origin = a.mission.display().to_string();
    let text = summary::text(&summary::Inputs {
        mission: &mission,
        mission_origin: &mission_origin,
        vehicle: &vehicle.name,
        vehicle_origin: &match &plant {
            Some((_, origin)) => format!("{} (plant: {})", vehicle_origin.0, origin.0),
            None => vehicle_origin.0.clone(),
        },
        params_origin: &params_origin,
        faults: &a.inject,
        faults_not_struck: &not_struck,
        seed: a.seed,
        end: &end,
        time_cap_s,
        abort: events.abort.as_ref().map(|(t, r)| (*t, r)),
        surfaced: events.surfaced,
        // Each cycle holds its commands for one period after its record's time.
        simulated_s: last.map_or(0.0, |r| r.t_s + period_s),
        cycles: rows.len() as u64,
        period_s,
        wall,
        missed_deadlines: events.missed_deadlines,
        host_overruns: pacer.as_ref().map(|p| p.overruns),
        warnings: &events.warnings,
        final_depth_m: last.map_or(f64::NAN, |r| r.depth_true_m),
        final_pitch_deg: last.map_or(f64::NAN, |r| r.pitch_true_rad.to_degrees()),
        tracking: &tracking,
        turns: &turns,
        files: &files,
    });
    fs::write(&summary_path, &text)
        .with_context(|| format!("cannot write {}", summary_path.display()))
        .run_failed()?;
    print!("{text}");
    // A mission that aborted is status 4: the run itself worked, so not 1; scripts that
    // inject faults expect it.
    match end {
        SitlEnd::Complete => Ok(ExitCode::SUCCESS),
        SitlEnd::AbortedAndSurfaced(_) | SitlEnd::TimeCap(_) => Err(Failure::MissionIncomplete(
            summary::end_text(&end, time_cap_s),
        )),
    }
}
