//! The loop, the link and the data folder together, in-process on loopback UDP, with the
//! link crate's own ground-station exchanges: a parameter set is saved, the log being
//! written is listed and downloaded (what a live download returns is documented in
//! [`super::files`]), and nothing outside the logs and the mission is served.

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use sepiida_fsw::params::Registry;
use sepiida_link::{
    Exchange, FtpDownload, FtpList, GcsError, GroundConfig, GroundLink, Inbox, ParamSet, Retry,
    VehicleConfig, VehicleLink,
};
use sepiida_log::{LogEnd, read_log};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::sitl::{Sitl, SitlConfig};

use super::control::{self, LoopReport, Wiring};
use super::data_dir::{DataDir, Storage, StorageReport};
use super::files::ServedFiles;
use super::net::{Net, Peers};
use super::plant::{FlightTarget, SimPlant};

/// A ground station on its own UDP socket (an ephemeral port: it gets answers as a peer).
struct Ground {
    sock: UdpSocket,
    vehicle: SocketAddr,
    link: GroundLink,
    inbox: Inbox,
    start: Instant,
}

impl Ground {
    fn new(vehicle: SocketAddr) -> Self {
        Self::on(UdpSocket::bind("127.0.0.1:0").unwrap(), vehicle)
    }

    fn on(sock: UdpSocket, vehicle: SocketAddr) -> Self {
        // Non-blocking with a short sleep: a socket read timeout is rounded up to the
        // kernel's tick (4–10 ms), which would cap a download at one chunk per tick.
        sock.set_nonblocking(true).unwrap();
        Self {
            sock,
            vehicle,
            link: GroundLink::new(GroundConfig::default()),
            inbox: Inbox::default(),
            start: Instant::now(),
        }
    }

    /// Listen until the vehicle's HEARTBEAT has been heard (true), or `within` has passed.
    /// An exchange's answer can come before the first heartbeat (the link answers between
    /// cycles, telemetry goes out once a second), so what the heartbeat says is read after
    /// this, never right after an exchange.
    fn heard_a_heartbeat(&mut self, within: Duration) -> bool {
        let mut buf = [0u8; 2048];
        let until = Instant::now() + within;
        while self.link.view().mode.is_none() && Instant::now() < until {
            let t = self.start.elapsed().as_secs_f64();
            if let Some(hb) = self.link.heartbeat_due(t) {
                let bytes = self.link.encode(t, &hb);
                self.sock.send_to(&bytes, self.vehicle).unwrap();
            }
            match self.sock.recv_from(&mut buf) {
                Ok((n, _)) => self.link.receive(t, &buf[..n], &mut self.inbox),
                Err(_) => std::thread::sleep(Duration::from_millis(1)),
            }
        }
        self.inbox.clear();
        self.link.view().mode.is_some()
    }

    fn run<E: Exchange>(&mut self, ex: &mut E) -> Result<E::Output, GcsError> {
        let mut out = Vec::new();
        let mut buf = [0u8; 2048];
        loop {
            let t = self.start.elapsed().as_secs_f64();
            out.clear();
            if let Some(hb) = self.link.heartbeat_due(t) {
                out.push(hb);
            }
            let done = ex.step(t, &self.inbox, &mut out);
            self.inbox.clear();
            for m in &out {
                let bytes = self.link.encode(t, m);
                self.sock.send_to(&bytes, self.vehicle).unwrap();
            }
            if let Some(r) = done {
                return r;
            }
            let mut heard = false;
            while let Ok((n, _)) = self.sock.recv_from(&mut buf) {
                let t = self.start.elapsed().as_secs_f64();
                self.link.receive(t, &buf[..n], &mut self.inbox);
                heard = true;
            }
            if !heard {
                std::thread::sleep(Duration::from_micros(100));
            }
        }
    }
}

type Flown = (LoopReport, StorageReport, PathBuf);

/// `sepiida fly --sim` without the process: the same pieces, on a thread.
fn fly_for(root: PathBuf, duration: Duration) -> (SocketAddr, std::thread::JoinHandle<Flown>) {
    // Nobody listens at the configured GCS: answers reach the ground station as a peer.
    fly_with(root, duration, 3.0, "127.0.0.1:9".parse().unwrap(), |_| {})
}

/// [`fly_for`] from `depth_m`, with `gcs` as the configured ground station, and `setup`
/// applied to the flight software before the first cycle.
fn fly_with(
    root: PathBuf,
    duration: Duration,
    depth_m: f64,
    gcs: SocketAddr,
    setup: impl FnOnce(&mut sepiida_fsw::FlightSoftware) + Send + 'static,
) -> (SocketAddr, std::thread::JoinHandle<Flown>) {
    let (tx, rx) = mpsc::channel();
    let h = std::thread::spawn(move || {
        let dir = DataDir::open(&root).unwrap();
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let mut sitl = Sitl::new(SitlConfig::idle(vehicle, Registry::default(), depth_m));
        setup(sitl.flight_software());
        let meta = crate::flight_log::meta("Sepiida", Default::default());
        let log_path = dir.log_path(dir.next_log_number().unwrap());
        let mut plant = SimPlant::new(sitl, &log_path, &meta).unwrap();
        let mut net = Net::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        tx.send(net.local).unwrap();
        let mut link = VehicleLink::with_peers(VehicleConfig::default());
        let mut files = ServedFiles::new(&dir.root);
        let storage = Storage::start(&dir).unwrap();
        let report = control::run(
            &mut plant,
            Wiring {
                link: &mut link,
                files: &mut files,
                net: &mut net,
                peers: Peers::new(gcs),
                unsigned_peers: true,
                storage: &storage,
                duration: Some(duration),
            },
        );
        let (finished, _) = plant.finish();
        finished.unwrap();
        (report, storage.finish(), log_path)
    });
    (rx.recv().unwrap(), h)
}

#[test]
fn a_set_is_saved_and_the_growing_log_is_listed_and_downloaded_whole_chunks_only() {
    let root = std::env::temp_dir().join(format!("sepiida-fly-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (vehicle, flying) = fly_for(root.clone(), Duration::from_secs(5));
    let mut g = Ground::new(vehicle);
    let target = g.link.target();

    assert_eq!(
        g.run(&mut ParamSet::new(target, "PIT_KP", 0.35, Retry::default())),
        Ok(0.35)
    );
    let saved = root.join("params.toml");
    let deadline = Instant::now() + Duration::from_secs(2);
    while !std::fs::read_to_string(&saved).is_ok_and(|t| t.contains("PIT_KP = 0.35")) {
        assert!(Instant::now() < deadline, "{} not saved", saved.display());
        std::thread::sleep(Duration::from_millis(10));
    }

    // Two seconds in: two chunks of the log are closed.
    std::thread::sleep(Duration::from_millis(2200).saturating_sub(g.start.elapsed()));
    let root_list = g
        .run(&mut FtpList::new(target, "/", Retry::default()))
        .unwrap();
    let names: Vec<&str> = root_list.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["logs"], "params.toml is not served");
    let logs = g
        .run(&mut FtpList::new(target, "/logs", Retry::default()))
        .unwrap();
    assert_eq!(logs.len(), 1, "{logs:?}");
    assert_eq!(logs[0].name, "flight-1.mcap");
    assert!(logs[0].size > 0);

    let t0 = Instant::now();
    let bytes = g
        .run(&mut FtpDownload::new(
            target,
            "/logs/flight-1.mcap",
            Retry::default(),
        ))
        .unwrap();
    let took = t0.elapsed();
    eprintln!(
        "live download: {} bytes in {:.2} s ({:.0} kB/s)",
        bytes.len(),
        took.as_secs_f64(),
        bytes.len() as f64 / took.as_secs_f64() / 1e3
    );
    assert!(bytes.len() as u64 >= logs[0].size);
    let live = read_log(&bytes).unwrap();
    assert_eq!(
        live.end,
        LogEnd::Truncated,
        "no summary yet, and nothing torn"
    );
    let cycles: Vec<f64> = live
        .topic("cycle")
        .map(|m| m.value["t_s"].as_f64().unwrap())
        .collect();
    assert!(
        cycles.len() >= 50,
        "at least the first second: {}",
        cycles.len()
    );
    assert!(
        cycles.windows(2).all(|w| (w[1] - w[0] - 0.02).abs() < 1e-9),
        "consecutive cycles, none missing"
    );

    let (report, storage, log) = flying.join().unwrap();
    // (Host overruns are the flood test's business: this one shares the machine with the
    // rest of the unit tests.)
    assert_eq!(report.log_records, report.cycles);
    assert!(storage.errors.is_empty(), "{storage:?}");
    let whole = read_log(&std::fs::read(&log).unwrap()).unwrap();
    assert!(whole.is_complete());
    assert_eq!(whole.topic("cycle").count() as u64, report.cycles);
    // The live download is a prefix of the finished log.
    assert_eq!(&std::fs::read(&log).unwrap()[..bytes.len()], &bytes[..]);
    let _ = std::fs::remove_dir_all(&root);
}

/// A restart at depth whose self-test refused arming comes up recovering (what `run` does
/// with a refusal, here on the simulated vehicle at 30 m): the configured ground station is
/// told why at once, the heartbeat says EMERGENCY in ABORT, a mission start is refused, and
/// the recovery commands (bladder full, mass full aft) are in force from the first cycle.
#[test]
fn a_restart_at_depth_comes_up_recovering_and_says_so_over_the_link() {
    let root = std::env::temp_dir().join(format!("sepiida-fly-recover-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let gcs = sock.local_addr().unwrap();
    let why = "pressure: MS5837-30BA: 4010.0 hPa is not a surface pressure".to_string();
    let (vehicle, flying) = fly_with(root.clone(), Duration::from_secs(3), 30.0, gcs, {
        let why = why.clone();
        move |fsw| fsw.start_recovery(why)
    });
    let mut g = Ground::on(sock, vehicle);
    let target = g.link.target();
    let refused = g.run(&mut sepiida_link::Command::start_mission(
        target,
        Retry::default(),
    ));
    assert!(refused.is_err(), "a mission start is refused: {refused:?}");
    assert!(g.heard_a_heartbeat(Duration::from_secs(10)), "no HEARTBEAT");
    let view = g.link.view();
    assert_eq!(view.mode, Some(sepiida_link::GliderMode::Abort));
    assert_eq!(
        view.system_status,
        Some(sepiida_link::mavlink::dialects::common::MavState::MAV_STATE_EMERGENCY)
    );
    let texts: Vec<&str> = view.texts.iter().map(|t| t.text.as_str()).collect();
    let told = texts
        .iter()
        .filter(|t| t.starts_with("ABORT START_RECOVERY: ") && t.contains("4010.0 hPa"))
        .count();
    assert_eq!(told, 1, "the reason, once: {texts:?}");

    let (report, _, log) = flying.join().unwrap();
    let whole = read_log(&std::fs::read(&log).unwrap()).unwrap();
    let records: Vec<_> = whole.topic("cycle").map(|m| m.value.clone()).collect();
    assert_eq!(records.len() as u64, report.cycles);
    let capacity = Vehicle::from_toml_str(PAPER_VEHICLE_TOML)
        .unwrap()
        .bladder
        .capacity_m3;
    for r in &records {
        assert_eq!(r["mode"], "ABORT", "{r}");
        assert_eq!(
            r["mass_command_m"], 0.0,
            "mass full aft from the first cycle: {r}"
        );
        assert_eq!(r["bladder_command_m3"], capacity, "bladder full: {r}");
    }
    let aborts = whole
        .topic("event")
        .filter(|m| m.value["kind"] == "Abort")
        .count();
    assert_eq!(aborts, 1, "logged once");
    let _ = std::fs::remove_dir_all(&root);
}

/// The summary's loop rate is the one flown at the end: LOOP_HZ set to 10 over the link
/// mid-flight is what the report and its summary line say, with the start's 50 Hz beside it.
#[test]
fn a_loop_rate_set_in_flight_is_the_one_the_summary_reports() {
    let root = std::env::temp_dir().join(format!("sepiida-fly-hz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (vehicle, flying) = fly_for(root.clone(), Duration::from_secs(3));
    let mut g = Ground::new(vehicle);
    let target = g.link.target();
    assert_eq!(
        g.run(&mut ParamSet::new(
            target,
            "LOOP_HZ",
            10.0,
            Retry::default()
        )),
        Ok(10.0)
    );
    let (report, _, log) = flying.join().unwrap();
    assert_eq!(report.loop_hz, 10.0);
    assert_eq!(
        super::summary::loop_rate(Registry::default().values().loop_hz, report.loop_hz),
        "10 Hz (LOOP_HZ changed in flight; 50 Hz at the start)"
    );
    // And the log agrees: the last cycles are 0.1 s apart.
    let whole = read_log(&std::fs::read(&log).unwrap()).unwrap();
    let t: Vec<f64> = whole
        .topic("cycle")
        .map(|m| m.value["t_s"].as_f64().unwrap())
        .collect();
    let last_step = t[t.len() - 1] - t[t.len() - 2];
    assert!((last_step - 0.1).abs() < 1e-9, "{last_step}");
    let _ = std::fs::remove_dir_all(&root);
}
