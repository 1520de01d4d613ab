//! Every injectable fault on every mission in `missions/`: each run ends with the flight
//! software at the surface (mode SURFACED, the plant at z = 0), its abort reason logged
//! exactly once, and the vehicle never deeper than DEP_ABORT.
//!
//! One test per fault, so that they run in parallel; each flies all the missions and reports
//! every mismatch at once. The runs are lockstep SITL, 10–600 s of simulated time each.

use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Event, Mission, ModeKind};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::sitl::{Fault, FaultAt, Sitl, SitlConfig, SitlEnd};

fn missions_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions")
}

/// Every mission file, by file name, sorted.
fn missions() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(missions_dir())
        .expect("missions/ exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
            (name, text)
        })
        .collect();
    out.sort();
    assert!(
        out.len() >= 7,
        "{:?}",
        out.iter().map(|m| &m.0).collect::<Vec<_>>()
    );
    out
}

/// When the fault strikes: 30 s in, except in `mass-steps`, whose own abrupt steps end it at
/// 15 s (PITCH_ENVELOPE, docs/model.md §8), so its faults strike at 2 s.
fn strike_s(mission: &str) -> f64 {
    // mass-steps is short; ident-vehicle's staircase tips the vehicle past the default
    // PIT_LIMIT within its first minute (the sitl test checks that abort), so the fault
    // must strike before.
    if mission == "mass-steps.toml" || mission == "ident-vehicle.toml" {
        2.0
    } else {
        30.0
    }
}

/// The abort each fault must cause on each mission, and why.
fn expected(mission: &str, fault: Fault) -> &'static str {
    let at_rest = !matches!(mission, "dive-and-surface.toml" | "yo-2-8m.toml");
    match (fault, mission) {
        (Fault::Leak, _) => "LEAK",
        (Fault::PressureFail | Fault::ImuFreeze, _) => "SENSOR_INVALID",
        (Fault::MassStall, _) => "ACTUATOR_STALL",
        (Fault::LinkLoss, _) => "LINK_LOSS",
        (Fault::LowBattery, _) => "LOW_BATTERY",
        // The feedback lies, so only the consequences show: the pitch at rest; on a dive
        // the nose-down vehicle passes the mission's deepest depth; on a yo it cannot climb.
        (Fault::MassRunaway, "dive-and-surface.toml") => "DEPTH_BAND",
        (Fault::MassRunaway, "yo-2-8m.toml") => "NO_DEPTH_PROGRESS",
        (Fault::MassRunaway, _) => "PITCH_ENVELOPE",
        // Heavier or lighter than the file: an at-rest step leaves its depth band; a yo leg
        // goes the wrong way; a dive, already deep when it floods, sinks past its envelope
        // in the wait (where no direction is expected).
        (Fault::Flood, "yo-2-8m.toml") => "WRONG_DIRECTION",
        (Fault::Flood, _) => "DEPTH_BAND",
        (Fault::Light, _) if at_rest => "DEPTH_BAND",
        (Fault::Light, _) => "WRONG_DIRECTION",
    }
}

struct Flown {
    end: SitlEnd,
    records: Vec<CycleRecord>,
    max_depth_m: f64,
    final_depth_m: f64,
}

fn fly(text: &str, faults: &[FaultAt], params: Registry) -> Flown {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let mission = Mission::from_toml_str(text, &v, params.values()).unwrap();
    let mut cfg = SitlConfig::new(v, mission, params);
    cfg.faults = faults.to_vec();
    let mut sitl = Sitl::new(cfg);
    let mut records = Vec::new();
    let (mut max_depth_m, mut final_depth_m) = (0.0f64, f64::NAN);
    let end = sitl
        .run(|r, t| {
            records.push(r.clone());
            max_depth_m = max_depth_m.max(t.state[idx::Z]);
            final_depth_m = t.state[idx::Z];
        })
        .expect("the plant integrates");
    Flown {
        end,
        records,
        max_depth_m,
        final_depth_m,
    }
}

/// What is wrong with one run, if anything.
fn judge(mission: &str, fault: Fault, f: &Flown) -> Option<String> {
    let want = expected(mission, fault);
    let SitlEnd::AbortedAndSurfaced(reason) = &f.end else {
        return Some(format!("ended {:?}, not aborted and surfaced", f.end));
    };
    if reason.code() != want {
        return Some(format!(
            "aborted {} ({reason}), expected {want}",
            reason.code()
        ));
    }
    let count = |p: fn(&Event) -> bool| {
        f.records
            .iter()
            .flat_map(|r| &r.events)
            .filter(|e| p(e))
            .count()
    };
    let aborts = count(|e| matches!(e, Event::Abort(_)));
    let surfaced = count(|e| matches!(e, Event::Surfaced));
    if aborts != 1 || surfaced != 1 {
        return Some(format!(
            "{aborts} abort and {surfaced} surfaced events, not one each"
        ));
    }
    let last = f.records.last().expect("at least one cycle");
    if last.mode != ModeKind::Surfaced {
        return Some(format!(
            "the run ended surfaced, the flight software in {}",
            last.mode
        ));
    }
    if f.final_depth_m > 0.0 {
        return Some(format!(
            "flight software SURFACED, plant at {:.2} m",
            f.final_depth_m
        ));
    }
    let deepest = Registry::default().values().depth_abort_m;
    if f.max_depth_m >= deepest {
        return Some(format!(
            "reached {:.1} m (DEP_ABORT {deepest} m)",
            f.max_depth_m
        ));
    }
    None
}

fn every_mission_with(fault: Fault) {
    let name = Fault::ALL.iter().find(|f| f.1 == fault).unwrap().0;
    let mut wrong = Vec::new();
    for (mission, text) in missions() {
        // The default LINK_TIMEOUT (600 s) is longer than most missions.
        let mut params = Registry::default();
        params.set("LINK_TIMEOUT", 10.0).unwrap();
        let at_s = strike_s(&mission);
        let f = fly(&text, &[FaultAt { fault, at_s }], params);
        if let Some(why) = judge(&mission, fault, &f) {
            wrong.push(format!("{mission} --inject {name}@{at_s}: {why}"));
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

#[test]
fn leak() {
    every_mission_with(Fault::Leak);
}

#[test]
fn pressure_fail() {
    every_mission_with(Fault::PressureFail);
}

#[test]
fn imu_freeze() {
    every_mission_with(Fault::ImuFreeze);
}

#[test]
fn mass_stall() {
    every_mission_with(Fault::MassStall);
}

#[test]
fn mass_runaway() {
    every_mission_with(Fault::MassRunaway);
}

#[test]
fn link_loss() {
    every_mission_with(Fault::LinkLoss);
}

#[test]
fn low_battery() {
    every_mission_with(Fault::LowBattery);
}

#[test]
fn flood() {
    every_mission_with(Fault::Flood);
}

#[test]
fn light() {
    every_mission_with(Fault::Light);
}

#[test]
fn a_flooded_climb_aborts_within_seconds_not_at_overtime() {
    // The yo's first bottom turn is at ~35 s; at 50 s the vehicle is on the climb leg with
    // the bladder at the climb trim, and 0.4 kg of water makes it sink. Before direction
    // mattered, sinking counted as depth progress: it sank to 52.7 m and only
    // MISSION_OVERTIME (900 s) ended it.
    let text = std::fs::read_to_string(missions_dir().join("yo-2-8m.toml")).unwrap();
    let f = fly(&text, &["flood@50".parse().unwrap()], Registry::default());
    let (t, reason) = f
        .records
        .iter()
        .find_map(|r| {
            r.events.iter().find_map(|e| match e {
                Event::Abort(a) => Some((r.t_s, a.clone())),
                _ => None,
            })
        })
        .expect("an abort");
    assert_eq!(reason.code(), "WRONG_DIRECTION", "{reason}");
    assert!(
        t - 50.0 <= 15.0,
        "aborted {:.1} s after the flood",
        t - 50.0
    );
    assert!(f.max_depth_m < 10.0, "sank to {:.1} m", f.max_depth_m);
    assert!(
        matches!(f.end, SitlEnd::AbortedAndSurfaced(_)),
        "{:?}",
        f.end
    );
}
