//! A restart at depth: the onboard process comes back with the vehicle submerged, its
//! self-test refuses arming (the pressure is not the surface's), and instead of not running
//! it starts the flight software recovering (`FlightSoftware::start_recovery`). Here the
//! plant is the simulated vehicle left at rest at 30 m, neutral, mass mid-stroke, as a crash
//! leaves it; the recovery must bring it to the surface with whatever sensors still work.

use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Event, ModeKind};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle, idx};
use sepiida_sim::sitl::{Fault, FaultAt, Sitl, SitlConfig, SitlEnd};

const START_DEPTH_M: f64 = 30.0;

struct Flown {
    end: SitlEnd,
    records: Vec<CycleRecord>,
    final_depth_m: f64,
}

fn restart(faults: &[FaultAt], recover: bool, cap_s: f64) -> Flown {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let mut cfg = SitlConfig::idle(v, Registry::default(), START_DEPTH_M);
    cfg.faults = faults.to_vec();
    cfg.max_duration_s = cap_s;
    let mut sitl = Sitl::new(cfg);
    if recover {
        sitl.flight_software()
            .start_recovery("pressure: 4010.0 hPa is not a surface pressure".into());
    }
    let mut records = Vec::new();
    let mut final_depth_m = f64::NAN;
    let end = sitl
        .run(|r, t| {
            records.push(r.clone());
            final_depth_m = t.state[idx::Z];
        })
        .expect("the plant integrates");
    Flown {
        end,
        records,
        final_depth_m,
    }
}

fn check_recovered(name: &str, f: &Flown) {
    let SitlEnd::AbortedAndSurfaced(reason) = &f.end else {
        panic!("{name}: ended {:?}, not surfaced", f.end);
    };
    assert_eq!(reason.code(), "START_RECOVERY", "{name}: {reason}");
    assert!(
        f.final_depth_m <= 0.0,
        "{name}: plant at {}",
        f.final_depth_m
    );
    let aborts = f
        .records
        .iter()
        .flat_map(|r| &r.events)
        .filter(|e| matches!(e, Event::Abort(_)))
        .count();
    assert_eq!(aborts, 1, "{name}: the reason is logged once");
    let capacity = Vehicle::from_toml_str(PAPER_VEHICLE_TOML)
        .unwrap()
        .bladder
        .capacity_m3;
    for r in &f.records {
        assert_eq!(
            r.mass_command_m, 0.0,
            "{name}: mass full aft at {} s",
            r.t_s
        );
        assert_eq!(
            r.bladder_command_m3, capacity,
            "{name}: bladder full at {} s",
            r.t_s
        );
    }
    let t_end = f.records.last().unwrap().t_s;
    eprintln!("{name}: surfaced from {START_DEPTH_M} m at {t_end:.0} s");
}

#[test]
fn without_a_recovery_a_restarted_vehicle_stays_at_depth() {
    // What a refusal to run left: nothing commands the actuators, and the neutral vehicle
    // stays where the crash left it.
    let f = restart(&[], false, 300.0);
    assert_eq!(f.end, SitlEnd::TimeCap(ModeKind::Idle));
    assert!(
        f.final_depth_m > START_DEPTH_M - 2.0,
        "still at {:.1} m",
        f.final_depth_m
    );
}

#[test]
fn a_restart_at_depth_recovers_to_the_surface_with_its_sensors() {
    let f = restart(&[], true, 1500.0);
    check_recovered("all sensors", &f);
    // Known from the depth, not presumed.
    let last = f.records.last().unwrap();
    assert!(last.depth.validity.is_valid(), "{:?}", last.depth);
}

#[test]
fn a_restart_at_depth_recovers_without_a_pressure_sensor_or_with_water_in() {
    let dead_pressure = [FaultAt {
        fault: Fault::PressureFail,
        at_s: 0.0,
    }];
    let f = restart(&dead_pressure, true, 1500.0);
    check_recovered("no pressure sensor", &f);
    let last = f.records.last().unwrap();
    assert!(
        !last.depth.validity.is_valid(),
        "presumed: {:?}",
        last.depth
    );

    for (name, fault) in [("flooded", Fault::Flood), ("frozen IMU", Fault::ImuFreeze)] {
        let f = restart(&[FaultAt { fault, at_s: 0.0 }], true, 1500.0);
        check_recovered(name, &f);
    }
}
