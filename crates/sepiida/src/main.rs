//! `sepiida`: the one binary of the Sepiida glider software.
//!
//! Thin by design (docs/architecture.md): this file is the list of commands and their
//! dispatch; each command's arguments and wiring live in its module (`simulate`, `trim`,
//! `hull`, `sitl`, `gcs`; `fly` is `sepiida-onboard`). The physics, the flight software,
//! the link and the validation of every input live in the library crates; this crate names
//! the file an error came from and maps it to an exit status.

// The doc comments on the argument structs are clap's --help text, written for a terminal:
// there `[hull]` is a table of the vehicle file, `[default: …]` clap's own notation and
// `<mission name>` a placeholder, not intra-doc links or HTML.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

mod failure;
mod gcs;
mod hull;
mod ident;
mod inputs;
mod log_recover;
mod output;
mod scenarios;
mod simulate;
mod sitl;
mod sweep;
mod trim;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit statuses, documented in `--help` so that scripts can rely on them: one table for
/// every command (the README has it too).
const EXIT_STATUS_HELP: &str = failure::EXIT_STATUSES;

#[derive(Debug, Parser)]
#[command(
    name = "sepiida",
    version,
    about = "Simulator and tools for the Sepiida buoyancy-driven underwater glider",
    long_about = "Simulator and tools for the Sepiida buoyancy-driven underwater glider \
                  (Garcia Rangel et al., Robotica 2021).\n\n\
                  The paper vehicle and the paper's scenarios are built in: `sepiida simulate` \
                  with no argument reproduces Fig. 15 from any directory, and \
                  `sepiida simulate fig18-mass-steps` runs another by name.",
    after_help = EXIT_STATUS_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Action,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Run a scenario and write its time series, figures and summary.
    ///
    /// Writes into the output folder: timeseries.csv (one column per quantity, the unit in
    /// the header: pitch_deg, r_m_cm, bladder_cm3, …; depth is positive down, pitch nose up,
    /// vertical_speed positive up), pitch.png/.svg (pitch with the rest pitch of the command,
    /// and the movable mass with its command), depth_speed.png/.svg (depth, increasing
    /// downward, and speed; angle of attack and glide path too when the run reaches the
    /// vehicle's envelope_min_speed) and summary.txt (the summary printed at the end).
    #[command(after_help = EXIT_STATUS_HELP)]
    Simulate(simulate::SimulateArgs),
    /// Solve the steady glide for a glide-path angle and speed.
    #[command(after_help = EXIT_STATUS_HELP)]
    Trim(trim::TrimArgs),
    /// List the built-in paper scenarios.
    Scenarios,
    /// Hull design report: Myring geometry, hydrostatics, added mass, drag/lift, pressure hull,
    /// beside the paper's Tables II–III; `hull fit` fits coefficients to a CFD sweep.
    #[command(after_help = EXIT_STATUS_HELP)]
    Hull(hull::HullArgs),
    /// Fly a mission with the flight software against the simulated vehicle (SITL).
    ///
    /// Lockstep, as fast as the CPU allows, or paced to the wall clock with --realtime.
    /// Writes into the output folder: flight.mcap (the flight log: channels `cycle`, every
    /// flight-software record; `truth`, the plant's true state; `event`, each event),
    /// timeseries.csv (true and estimated pitch and depth, the pitch reference, mass and
    /// bladder commands and positions, mode: 0 IDLE, 1 MISSION, 2 COMPLETE, 3 ABORT,
    /// 4 SURFACED; step: -1 for none), pitch.png/.svg, depth.png/.svg, params.toml (the
    /// parameters in force) and summary.txt (the summary printed at the end).
    #[command(after_help = sitl::EXIT_STATUS_HELP)]
    Sitl(sitl::SitlArgs),
    /// Flight-software parameters: list them, check a parameter file, set one in a file.
    #[command(after_help = EXIT_STATUS_HELP)]
    Params(sitl::params_cmd::ParamsArgs),
    /// Missions: check a mission file and show its steps and trims.
    #[command(after_help = EXIT_STATUS_HELP)]
    Mission(sitl::mission_cmd::MissionArgs),
    /// The onboard process: flight software, MAVLink on UDP and the flight log, against the
    /// simulated vehicle in real time (--sim) or the vehicle's drivers (--hardware).
    ///
    /// Prints `listening on ADDR` once bound, and a summary at exit (cycles, host overruns,
    /// cycle times, link counters, the log and its record count). Serves /logs/* (the log
    /// being written too: its closed chunks) and /mission.toml over MAVLink FTP.
    #[command(after_help = sepiida_onboard::EXIT_STATUS_HELP)]
    Fly(sepiida_onboard::FlyArgs),
    /// Ground station: status, live view, parameters, mission, logs and signing keys of a
    /// vehicle running `sepiida fly`, over MAVLink.
    #[command(after_help = gcs::EXIT_STATUS_HELP)]
    Gcs(gcs::GcsArgs),
    /// Flight logs: `log recover FILE` turns a killed log into a finished one.
    #[command(after_help = EXIT_STATUS_HELP)]
    Log(log_recover::LogArgs),
    /// Identification: fit model parameters to logged data (`ident glider`: a flight model
    /// to Slocum or Seaglider dives), with standard errors, correlations and residual plots.
    #[command(after_help = EXIT_STATUS_HELP)]
    Ident(ident::IdentArgs),
    /// Many runs: Monte Carlo and design sweeps of a scenario or a mission, on every core.
    ///
    /// Writes into the output folder: results.parquet (one row per member: its index, seed,
    /// parameter values, how it ended, its metrics, or its error), summary.md (printed too)
    /// and plots/ (a histogram per metric, a scatter per parameter and metric). With
    /// --shard i/N only results-shard-i-of-N.parquet; `sepiida sweep merge` joins them.
    #[command(after_help = EXIT_STATUS_HELP)]
    Sweep(sweep::SweepArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let result = match cli.command {
        Action::Simulate(a) => simulate::run(&a),
        Action::Trim(a) => trim::run(a),
        Action::Scenarios => scenarios::run(),
        Action::Hull(a) => hull::run(a),
        Action::Sitl(a) => sitl::run(a),
        Action::Params(a) => sitl::params_cmd::run(a),
        Action::Mission(a) => sitl::mission_cmd::run(a),
        Action::Fly(a) => sepiida_onboard::run(a),
        Action::Gcs(a) => gcs::run(a),
        Action::Log(a) => log_recover::run(a),
        Action::Ident(a) => ident::run(a),
        Action::Sweep(a) => sweep::run(a),
    };
    failure::report_exit(result)
}

/// Clap's answer to the command line: `--help` and `--version` print and exit 0 as clap does;
/// a usage error (an unknown flag, a missing argument, a bad value) prints clap's message
/// and usage, then the last line every failure ends with, `exit status 2: …`.
fn usage_error(e: clap::Error) -> ExitCode {
    if !e.use_stderr() {
        e.exit();
    }
    let _ = e.print();
    let failure = failure::Failure::BadInput(anyhow::anyhow!("{}", e.kind()));
    eprintln!("{}", failure.status_line());
    failure.exit_code()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn negative_glide_angle_is_a_value() {
        let cli =
            Cli::try_parse_from(["sepiida", "trim", "--glide-angle", "-30", "--speed", "0.3"])
                .expect("a negative angle parses");
        match cli.command {
            Action::Trim(a) => assert_eq!(a.glide_angle, -30.0),
            other => panic!("parsed as {other:?}"),
        }
    }
}
