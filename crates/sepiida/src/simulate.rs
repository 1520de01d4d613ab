//! `sepiida simulate`: a scenario on a vehicle, written out as a time series, two figures and
//! a summary.

mod figures;
mod stream;
mod summary;
mod table;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use crate::output::{PROGRESS_STEPS, progress_bar, run_out_dir};
use anyhow::Context;
use clap::Args;
use sepiida_report::{render_png, render_svg};
use sepiida_sim::Simulation;

use crate::failure::{Classify, Failure};
use crate::inputs::{load_scenario, load_vehicle};

/// What `sepiida simulate` was asked to do.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML), or the name of a built-in paper scenario, e.g.
    /// fig18-mass-steps or its prefix fig18 (`sepiida scenarios` lists them); a file of that
    /// name wins.
    /// Without it, the built-in Fig. 15 PWM staircase runs.
    #[arg(value_name = "FILE|NAME")]
    pub scenario: Option<PathBuf>,
    /// Vehicle file (TOML). Without it, the built-in paper vehicle (vehicles/sepiida.toml).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Output folder, created if missing; one holding files of an earlier run of `simulate`
    /// is reused, one holding anything else refused [default: out/<scenario name>, or
    /// out/<scenario name>-2, -3, … when that holds a run: a fresh folder per run].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write only timeseries.csv and summary.txt, not the PNG/SVG figures.
    #[arg(long)]
    pub no_plots: bool,
}

/// Every file `simulate` writes: a folder holding only these is an earlier run, rerun into
/// when named with --out. The summary is written last: a folder with one holds a run.
const OUTPUT_FILES: [&str; 6] = [
    "timeseries.csv",
    "pitch.png",
    "pitch.svg",
    "depth_speed.png",
    "depth_speed.svg",
    "summary.txt",
];

pub fn run(req: &SimulateArgs) -> Result<ExitCode, Failure> {
    // Validate both inputs before touching the file system, so that a typo costs nothing.
    let (vehicle, vehicle_origin) = load_vehicle(req.vehicle.as_deref())?;
    let (scenario, scenario_origin) = load_scenario(req.scenario.as_deref(), &vehicle)?;

    // The scenario name is validated to letters, digits, '-' and '_', so it is a safe
    // folder name.
    let out_dir = run_out_dir(
        req.out.as_deref(),
        &Path::new("out").join(&scenario.name),
        "summary.txt",
        &OUTPUT_FILES,
    )?;

    let csv_path = out_dir.join("timeseries.csv");
    let mut sink =
        stream::SampleSink::create(&csv_path, &vehicle, &scenario, !req.no_plots).run_failed()?;
    let progress = progress_bar(format!("simulating {}", scenario.name));
    let started = Instant::now();
    let result = Simulation::new(vehicle.clone(), scenario.clone()).run_streaming(
        |fraction| progress.set_position((fraction * PROGRESS_STEPS as f64).round() as u64),
        |sample| sink.push(sample),
    );
    let wall = started.elapsed();
    progress.finish_and_clear();
    let summary = result
        .with_context(|| format!("scenario {} failed", scenario.name))
        .run_failed()?;
    let samples = sink.finish(&csv_path).run_failed()?;
    let mut files = vec![csv_path];
    let mut figure_note = None;

    if !req.no_plots {
        let table = table::time_table(&samples, &vehicle)
            .context("cannot build the time series")
            .run_failed()?;
        let plot_table = figures::with_plot_columns(table, &samples, &vehicle)
            .context("cannot build the plotted series")
            .run_failed()?;
        let title = format!("{} ({})", scenario.title, vehicle.name);
        let min_speed = vehicle.hydro.envelope_min_speed_m_s;
        if !figures::has_angles(&plot_table) {
            // Said here so that a reader of --help's "angle of attack and glide path" is
            // not left looking for a panel that was left out on purpose.
            figure_note = Some(format!(
                "depth_speed has no angle panel: V < {min_speed} m/s throughout"
            ));
        }
        for (stem, figure) in [
            ("pitch", figures::pitch(&plot_table, &title)),
            (
                "depth_speed",
                figures::depth_speed(&plot_table, &title, min_speed),
            ),
        ] {
            let png = out_dir.join(format!("{stem}.png"));
            render_png(&plot_table, &figure, &png).run_failed()?;
            files.push(png);
            let svg = out_dir.join(format!("{stem}.svg"));
            render_svg(&plot_table, &figure, &svg).run_failed()?;
            files.push(svg);
        }
    }

    // The summary lists itself among the files written, so its path is known before it is.
    let summary_path = out_dir.join("summary.txt");
    files.push(summary_path.clone());
    let text = summary::text(&summary::Inputs {
        scenario: &scenario,
        scenario_origin: &scenario_origin,
        vehicle: &vehicle,
        vehicle_origin: &vehicle_origin,
        summary: &summary,
        wall,
        figure_note: figure_note.as_deref(),
        files: &files,
    });
    fs::write(&summary_path, &text)
        .with_context(|| format!("cannot write {}", summary_path.display()))
        .run_failed()?;
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}
