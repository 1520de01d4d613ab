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
//!   PARAM_SET, the signature timestamp whenever it moved 5 s), which on an SD card can take
//!   longer than a control period.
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
mod cpu_clock;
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
use sepiida_link::signing::{EPOCH_2015_UNIX_S, TICKS_PER_S};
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
  1  the run failed: the socket, the flight log, the simulation, or (--hardware) the GPIO
     chip, a GPIO line or the PWM the device file names cannot be opened (a retry may find
     it: udev, a driver still loading); an I2C bus that cannot be opened is a self-test fault
  2  an input file or argument is invalid (a restart cannot fix it)
A start-up self-test that refuses arming (a device missing or faulty, or a pressure that is
not the surface's: a restart at depth) does not exit: the vehicle comes up recovering
(bladder full, mass aft) with whatever devices work, and says so over the link.";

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
    /// unsigned commands, parameter sets and uploads are refused; reads stay open unless
    /// --signed-only.
    #[arg(long, value_name = "FILE")]
    key: Option<PathBuf>,
    /// With --key: answer signed frames only. Unsigned reads (parameter list, log and
    /// mission download) get no answer, and a peer that sent nothing signed gets no
    /// telemetry (the configured --gcs address still does).
    #[arg(long, requires = "key")]
    signed_only: bool,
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
    if a.hardware.is_some() {
        // (clap's `requires = "sim"` does not see a flag that is absent as false.)
        for (given, name) in [(a.depth.is_some(), "--depth"), (a.seed.is_some(), "--seed")] {
            if given {
                return Err(anyhow!("{name} is for --sim only, not --hardware")).bad_input();
            }
        }
    }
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
        // Refusing to run is not safe: the process may be a restart at depth (the pressure
        // check then fails by design), and nothing else would bring the vehicle up.
        let recovery = pf.refusal();
        if let Some(why) = &recovery {
            eprintln!(
                "warning: self-test refused arming ({why}): starting in recovery mode \
                 (bladder full, mass aft, until surfaced; missions refused)"
            );
            extra.insert("start".into(), "recovery".into());
        }
        let net = net::Net::bind(a.listen).run_failed()?;
        announce_listening(net.local)?;
        extra.insert("plant".into(), "hardware".into());
        extra.insert("device_file".into(), device_file.display().to_string());
        let log_path = dir.log_path(dir.next_log_number().run_failed()?);
        let meta = flight_log::meta(&vehicle.name, extra);
        let mut fsw = FlightSoftware::new(vehicle.clone(), params.clone());
        if let Some(why) = recovery {
            fsw.start_recovery(why);
        }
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

/// The warning for a link that anyone on a network can command: a listening address
/// beyond loopback (0.0.0.0 is every interface) and no key. None when the address is
/// loopback or a key is set (issue 14, item 9).
pub fn exposure_warning(listen: SocketAddr, signed: bool) -> Option<String> {
    if signed || listen.ip().is_loopback() {
        return None;
    }
    Some(format!(
        "warning: listening on {listen}, beyond loopback, without --key: anyone who can reach \
         this address can arm the vehicle, start a mission and change its parameters; give \
         `sepiida fly` and `sepiida gcs` the same --key (docs/deployment.md, \"Link and key\")"
    ))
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

/// The signature clock at start: past every timestamp the last flight may have used or
/// accepted (the persisted one plus the link's resume step, which is also the floor below
/// which nothing is accepted: no frame from before a restart), and at the system time if
/// that is later, so a ground station whose clock agrees accepts our frames from the first
/// one. See `sepiida_link::signing` for the rules.
fn signature_clock(persisted: Option<u64>) -> SignatureClock {
    let system = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let system_ticks = ((system - EPOCH_2015_UNIX_S as f64).max(0.0) * TICKS_PER_S) as u64;
    match persisted {
        Some(p) => SignatureClock::resume_with_system_time(p, system_ticks),
        None => SignatureClock::starting_at(system_ticks),
    }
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
    // Said once the program is up (the journal shows it after the self-test).
    match &a.key {
        Some(path) if a.signed_only => eprintln!(
            "signing on (key {}): signed frames only are answered",
            path.display()
        ),
        Some(path) => eprintln!(
            "signing on (key {}): commands, parameter sets and uploads must be signed",
            path.display()
        ),
        None => eprintln!("signing off: every frame is accepted unsigned"),
    }
    if let Some(w) = exposure_warning(net.local, signing.is_some()) {
        eprintln!("{w}");
    }
    let signing = signing.map(|(key, persisted)| SigningSetup {
        key,
        link_id: 0,
        clock: signature_clock(persisted),
    });
    let mut link = VehicleLink::with_peers(VehicleConfig {
        signing,
        allow_unsigned_reads: !a.signed_only,
        ..VehicleConfig::default()
    });
    // The configured ground station's frames have a budget lane of their own: a flood from
    // other ports cannot crowd out the operator's commands (issue 14, item 3).
    link.prefer(a.gcs);
    if let Some(ts) = link.timestamp_to_persist() {
        // Saved before the first frame is signed: a crash in the first interval must not
        // let the next start reuse this flight's timestamps.
        params_file::save_atomically(&dir.signing_timestamp(), &format!("{ts}\n")).run_failed()?;
    }
    let mut files = files::ServedFiles::new(&dir.root);
    load_saved_mission(dir, plant.flight_software());
    let storage = Storage::start(dir).run_failed()?;
    signal::install();

    let loop_hz_start = plant.flight_software().params().values().loop_hz;
    let report = control::run(
        &mut plant,
        control::Wiring {
            link: &mut link,
            files: &mut files,
            net: &mut net,
            peers: net::Peers::new(a.gcs),
            unsigned_peers: !a.signed_only,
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
        loop_hz_start,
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
        Ok(name) => eprintln!("{}", saved_mission_notice(&name, &path)),
        Err(e) => eprintln!("warning: {} not loaded: {e}", path.display()),
    }
}

/// The start-up line for a mission carried over from the last session: an operator who
/// forgot it would otherwise start the old mission, so it says how to be rid of it.
fn saved_mission_notice(name: &str, path: &std::path::Path) -> String {
    format!(
        "mission {name} loaded from {} (the last one accepted, kept across restarts; upload \
         another, or delete that file before the start, to clear it)",
        path.display()
    )
}

#[cfg(test)]
mod saved_mission_tests {
    use super::saved_mission_notice;

    #[test]
    fn the_carried_over_mission_is_named_with_its_file_and_how_to_clear_it() {
        let path = std::path::Path::new("fly-data/mission.toml");
        let text = saved_mission_notice("yo-2-8m", path);
        assert!(
            text.starts_with("mission yo-2-8m loaded from fly-data/mission.toml"),
            "{text}"
        );
        assert!(text.contains("delete that file"), "{text}");
        assert!(!text.contains('\n'), "one line: {text}");
    }
}

#[cfg(test)]
mod exposure_tests {
    use super::exposure_warning;

    #[test]
    fn an_unsigned_link_beyond_loopback_is_warned_about_and_nothing_else() {
        let any = "0.0.0.0:14555".parse().unwrap();
        let lan = "192.168.4.1:14555".parse().unwrap();
        let v6 = "[::]:14555".parse().unwrap();
        for addr in [any, lan, v6] {
            let w = exposure_warning(addr, false).expect("a warning");
            assert!(w.starts_with("warning: listening on "), "{w}");
            assert!(w.contains("without --key"), "{w}");
        }
        for addr in ["127.0.0.1:14555", "127.0.0.1:0", "[::1]:14555"] {
            assert_eq!(
                exposure_warning(addr.parse().unwrap(), false),
                None,
                "{addr}"
            );
        }
        assert_eq!(exposure_warning(any, true), None);
        assert_eq!(exposure_warning(lan, true), None);
    }
}
