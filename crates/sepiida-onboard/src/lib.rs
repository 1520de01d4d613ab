//! The onboard program of the Sepiida glider: the flight software at LOOP_HZ against the
//! simulated vehicle in real time (`--sim`) or the vehicle's drivers (`--hardware FILE`),
//! the MAVLink link on UDP, and the flight log.
//!
//! One flight software (`sepiida-fsw`), three hosts: the lockstep SITL in `sepiida-sim`
//! (tests, `sepiida sitl`), and the two real-time hosts here, the simulated vehicle (a
//! ground-station rehearsal) and the Raspberry Pi. This crate depends only on what flies,
//! so that the vehicle build (`cargo build --release -p sepiida-onboard`) compiles no
//! plotting, hull design or report code. The `sepiida-onboard` binary is [`run`] behind
//! [`FlyArgs`]; `sepiida fly` in the command line reaches the same function.
//!
//! Threads, and why:
//! - the control loop (`control`) runs on the main thread and does nothing else: the
//!   drivers share their ADC through `Rc<RefCell>` (single-threaded by design), and the
//!   thread that self-tests the hardware is the one that flies it;
//! - a receiver thread (`net`) only moves datagrams from the socket into a bounded queue,
//!   dropping and counting when it is full, so a flood costs the loop at most its link
//!   budget;
//! - a storage thread (`data_dir`) does the fsyncs (parameters after every accepted
//!   PARAM_SET, the signature timestamp every 10 s), which on an SD card can take longer
//!   than a control period.
//!
//! The log (MCAP, flushed every second of log time) and the FTP file service are on the
//! loop's thread: neither syncs, and serving the log between writes is what makes a live
//! download end on a record boundary (`files`).
//!
//! ```no_run
//! use clap::Parser;
//! use sepiida_onboard::{FlyArgs, report_exit};
//!
//! #[derive(Parser)]
//! struct Cli {
//!     #[command(flatten)]
//!     fly: FlyArgs,
//! }
//! let cli = Cli::parse_from(["sepiida-onboard", "--sim", "--duration", "5"]);
//! let status = report_exit(sepiida_onboard::run(cli.fly));
//! ```

#![warn(missing_docs)]

mod control;
mod data_dir;
pub mod failure;
mod files;
pub mod flight_log;
#[cfg(test)]
mod live_tests;
mod net;
pub mod params_file;
mod plant;
mod preflight;
mod signal;
mod summary;
pub mod vehicle_file;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{Context, anyhow};
use clap::{ArgGroup, Args};
use sepiida_fsw::FlightSoftware;
use sepiida_fsw::params::Registry;
use sepiida_link::signing::{EPOCH_2015_UNIX_S, PERSIST_INTERVAL_S, TICKS_PER_S};
use sepiida_link::{
    SignatureClock, SigningKey, SigningSetup, VehicleConfig, VehicleLink, mission_from_upload,
};
use sepiida_sim::sitl::{Sitl, SitlConfig};

pub use crate::failure::{Classify, Failure, report_exit};
use crate::vehicle_file::load_vehicle;
use data_dir::{DataDir, Storage};
use plant::{FlightTarget, HardwarePlant, SimPlant};

/// Exit statuses of `fly` (and of the `sepiida-onboard` binary).
pub const EXIT_STATUS_HELP: &str = "\
Exit status:
  0  the flight ran to --duration, or was stopped by SIGINT/SIGTERM
  1  the run failed: the socket, the flight log or the simulation
  2  an input file or argument is invalid, a bus or pin the device file names cannot be
     opened, or the start-up self-test refused arming (the report says which device)";

/// Start depth of the simulated vehicle (m): below the surface, so it can be flown at once.
const DEFAULT_DEPTH_M: f64 = 3.0;

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("plant").required(true).args(["sim", "hardware"])))]
/// The onboard program's command line (`sepiida fly`, `sepiida-onboard`).
pub struct FlyArgs {
    /// Fly the simulated vehicle in real time (a ground-station rehearsal, CI).
    #[arg(long)]
    sim: bool,
    /// Fly the vehicle: its device file (TOML, e.g. hardware/sepiida-pi2.toml) names the
    /// buses, pins and calibration. The start-up self-test must allow arming.
    #[arg(long, value_name = "FILE")]
    hardware: Option<PathBuf>,
    /// Vehicle file (TOML). Without it, the built-in paper vehicle (vehicles/sepiida.toml).
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Parameter file to start with [default: DIR/params.toml if present, else defaults].
    /// Parameters set over the link are saved to DIR/params.toml either way.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// UDP address to bind (port 0: any free port; the bound one is printed).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:14555")]
    listen: SocketAddr,
    /// Where telemetry goes, besides every address a valid frame came from in the last 10 s.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:14550")]
    gcs: SocketAddr,
    /// Data folder: logs/flight-N.mcap, mission.toml, params.toml, signing-timestamp.
    #[arg(long, value_name = "DIR", default_value = "fly-data")]
    data_dir: PathBuf,
    /// MAVLink 2 signing key file (64 hex digits, `sepiida gcs key` makes one). With it,
    /// unsigned commands, parameter sets and uploads are refused; reads stay open.
    #[arg(long, value_name = "FILE")]
    key: Option<PathBuf>,
    /// --sim: start depth (m) [default: 3].
    #[arg(long, value_name = "M", requires = "sim")]
    depth: Option<f64>,
    /// Stop after this many seconds of wall time [default: run until stopped].
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// --sim: seed of the sensor noise [default: 1].
    #[arg(long, value_name = "N", requires = "sim")]
    seed: Option<u64>,
}

/// Check every input, bind the socket, fly until `--duration` ends or a signal asks, and
/// print the summary.
pub fn run(a: FlyArgs) -> Result<ExitCode, Failure> {
    // Every input is checked before the socket is bound or a log is created.
    let (vehicle, vehicle_origin) = load_vehicle(a.vehicle.as_deref())?;
    let duration = match a.duration {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => {
            return Err(anyhow!(
                "--duration {s}: must be a positive number of seconds"
            ))
            .bad_input();
        }
    };
    let depth_m = a.depth.unwrap_or(DEFAULT_DEPTH_M);
    if !(depth_m.is_finite() && depth_m >= 0.0) {
        return Err(anyhow!("--depth {depth_m}: must be a depth in metres, ≥ 0")).bad_input();
    }
    let dir = DataDir::open(&a.data_dir).run_failed()?;
    let (params, params_origin) = load_params(a.params.as_deref(), &dir)?;
    let signing = match &a.key {
        None => None,
        Some(path) => {
            let key = SigningKey::load(path)
                .map_err(|e| anyhow!("signing key: {e}"))
                .bad_input()?;
            let persisted = dir.load_signing_timestamp().bad_input()?;
            Some((key, persisted))
        }
    };

    let mut extra = BTreeMap::from([
        ("vehicle_file".to_string(), vehicle_origin.to_string()),
        ("parameters".to_string(), params_origin.clone()),
        ("listen".to_string(), a.listen.to_string()),
        ("gcs".to_string(), a.gcs.to_string()),
        (
            "signing".to_string(),
            if signing.is_some() { "on" } else { "off" }.to_string(),
        ),
    ]);

    if let Some(device_file) = &a.hardware {
        let pf = preflight::preflight(
            device_file,
            &vehicle,
            &vehicle_origin.0,
            open_linux,
            &mut sepiida_drivers::linux::Delay,
        )?;
        print!("{}", pf.text);
        if let Some(refusal) = pf.refusal() {
            return Err(refusal).bad_input();
        }
        let net = net::Net::bind(a.listen).run_failed()?;
        announce_listening(net.local)?;
        extra.insert("plant".into(), "hardware".into());
        extra.insert("device_file".into(), device_file.display().to_string());
        let log_path = dir.log_path(dir.next_log_number().run_failed()?);
        let meta = flight_log::meta(&vehicle.name, extra);
        let fsw = FlightSoftware::new(vehicle.clone(), params.clone());
        let plant = HardwarePlant::new(fsw, pf.hardware, &log_path, &meta).run_failed()?;
        let what = format!(
            "hardware ({}, vehicle {})",
            device_file.display(),
            vehicle.name
        );
        fly(plant, net, &a, &dir, signing, &what, duration)
    } else {
        let net = net::Net::bind(a.listen).run_failed()?;
        announce_listening(net.local)?;
        let seed = a.seed.unwrap_or(1);
        extra.insert("plant".into(), "sim".into());
        extra.insert("seed".into(), seed.to_string());
        extra.insert("start_depth_m".into(), depth_m.to_string());
        let log_path = dir.log_path(dir.next_log_number().run_failed()?);
        let meta = flight_log::meta(&vehicle.name, extra);
        let mut cfg = SitlConfig::idle(vehicle.clone(), params.clone(), depth_m);
        cfg.seed = seed;
        let plant = SimPlant::new(Sitl::new(cfg), &log_path, &meta).run_failed()?;
        let what = format!(
            "sim (vehicle {}, start depth {depth_m} m, seed {seed})",
            vehicle.name
        );
        fly(plant, net, &a, &dir, signing, &what, duration)
    }
}

/// The parameters to start with, and where they came from.
fn load_params(file: Option<&Path>, dir: &DataDir) -> Result<(Registry, String), Failure> {
    let saved = dir.params();
    match file {
        Some(path) => Ok((
            params_file::load(path).bad_input()?,
            format!("file {}", path.display()),
        )),
        None if saved.exists() => Ok((
            params_file::load(&saved).bad_input()?,
            format!("file {} (saved by the last flight)", saved.display()),
        )),
        None => Ok((Registry::default(), "defaults".to_string())),
    }
}

/// The one line a supervisor or test waits for, flushed at once (stdout is a pipe there).
fn announce_listening(addr: SocketAddr) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "listening on {addr}")
        .and_then(|_| out.flush())
        .context("cannot write to stdout")
        .run_failed()
}

fn open_linux(
    cfg: &sepiida_drivers::DeviceConfig,
) -> anyhow::Result<sepiida_drivers::linux::PiDevices> {
    sepiida_drivers::linux::open(cfg).map_err(|e| {
        let missing = preflight::missing_paths(cfg);
        let also = if missing.is_empty() {
            String::new()
        } else {
            format!("; this machine lacks {}", missing.join(", "))
        };
        anyhow!(
            "cannot open the hardware named in device file {}: {e}{also}",
            cfg.source
        )
    })
}

/// The signature clock at start: past every timestamp the last flight may have used (the
/// persisted one plus the link's resume step), and at the system time if that is later, so
/// a ground station whose clock agrees accepts our frames from the first one.
fn signature_clock(persisted: Option<u64>) -> SignatureClock {
    let resumed = persisted.map_or(0, |p| p.saturating_add(PERSIST_INTERVAL_S * 100_000));
    let system = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let system_ticks = ((system - EPOCH_2015_UNIX_S as f64).max(0.0) * TICKS_PER_S) as u64;
    SignatureClock::starting_at(resumed.max(system_ticks))
}

/// Fly `plant` until the duration ends or a signal asks, then finish and summarise.
fn fly<P: FlightTarget>(
    mut plant: P,
    mut net: net::Net,
    a: &FlyArgs,
    dir: &DataDir,
    signing: Option<(SigningKey, Option<u64>)>,
    what: &str,
    duration: Option<Duration>,
) -> Result<ExitCode, Failure> {
    let signing = signing.map(|(key, persisted)| SigningSetup {
        key,
        link_id: 0,
        clock: signature_clock(persisted),
    });
    let mut link = VehicleLink::new(VehicleConfig {
        signing,
        ..VehicleConfig::default()
    });
    if let Some(ts) = link.signature_timestamp() {
        // Saved before the first frame is signed: a crash in the first interval must not
        // let the next start reuse this flight's timestamps.
        params_file::save_atomically(&dir.signing_timestamp(), &format!("{ts}\n")).run_failed()?;
    }
    let mut files = files::ServedFiles::new(&dir.root);
    load_saved_mission(dir, plant.flight_software());
    let storage = Storage::start(dir).run_failed()?;
    signal::install();

    let loop_hz = plant.flight_software().params().values().loop_hz;
    let report = control::run(
        &mut plant,
        control::Wiring {
            link: &mut link,
            files: &mut files,
            net: &mut net,
            peers: net::Peers::new(a.gcs),
            storage: &storage,
            duration,
        },
    );

    let left_in_queue = net.shut_down();
    let log_path = plant.log_path().to_path_buf();
    let (finished, actuators) = plant.finish();
    if let Some(ts) = link.signature_timestamp() {
        storage.save_signing_timestamp(ts);
    }
    let storage_report = storage.finish();
    let text = summary::text(&summary::Inputs {
        plant: what,
        listen: net.local,
        loop_hz,
        report: &report,
        link: link.stats(),
        receive: net.counters.snapshot(),
        send_errors: net.send_errors,
        left_in_queue,
        log_path: &log_path,
        storage: &storage_report,
        actuators: &actuators,
    });
    print!("{text}");
    let _ = std::io::stdout().flush();

    if let Some(e) = report.failure {
        return Err(e).run_failed();
    }
    finished
        .with_context(|| format!("cannot finish the flight log {}", log_path.display()))
        .run_failed()?;
    if let Some(e) = report.first_log_error {
        return Err(anyhow!("{e} ({} cycle records lost)", report.log_errors)).run_failed();
    }
    Ok(ExitCode::SUCCESS)
}

/// The mission the last flight accepted, loaded (not started) so that a restarted vehicle
/// still has it. One the current vehicle or parameters refuse is left on disk and reported.
fn load_saved_mission(dir: &DataDir, fsw: &mut FlightSoftware) {
    let path = dir.mission();
    let Ok(bytes) = std::fs::read(&path) else {
        return;
    };
    match mission_from_upload(&bytes, fsw).and_then(|m| {
        let name = m.name.clone();
        fsw.load_mission(m)
            .map(|()| name)
            .map_err(|e| e.to_string())
    }) {
        Ok(name) => eprintln!("mission {name} loaded from {}", path.display()),
        Err(e) => eprintln!("warning: {} not loaded: {e}", path.display()),
    }
}
