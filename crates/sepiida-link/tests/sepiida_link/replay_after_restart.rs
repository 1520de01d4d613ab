//! Item 5: after a restart no frame recorded before it is accepted. Before, the replay
//! table lived in memory only and the clock resumed at the persisted value plus a minute,
//! inside the one-minute window for new streams: a signed MISSION_START recorded before a
//! `kill -9` and replayed half a second after the restart started the mission.

use crate::common::{self, HOLD_MISSION, key, unix_now};
use sepiida_fsw::{FlightSoftware, Mission, Mode};
use sepiida_link::ftp::MemoryFiles;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::signing::{EPOCH_2015_UNIX_S, TICKS_PER_S};
use sepiida_link::{
    Command, GroundConfig, GroundLink, SignatureClock, SigningSetup, VehicleConfig, VehicleLink,
};

fn system_ticks(unix_s: f64) -> u64 {
    ((unix_s - EPOCH_2015_UNIX_S as f64) * TICKS_PER_S) as u64
}

/// A vehicle as `sepiida-onboard` starts it: the clock resumed from the persisted value
/// (none on a first start) and the system time.
fn vehicle(persisted: Option<u64>, unix_s: f64) -> VehicleLink {
    let clock = match persisted {
        Some(p) => SignatureClock::resume_with_system_time(p, system_ticks(unix_s)),
        None => SignatureClock::starting_at(system_ticks(unix_s)),
    };
    VehicleLink::new(VehicleConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 0,
            clock,
        }),
        ..VehicleConfig::default()
    })
}

fn fsw_with_mission() -> FlightSoftware {
    let mut fsw = common::fsw();
    let m = Mission::from_toml_str(HOLD_MISSION, fsw.vehicle(), fsw.params().values()).unwrap();
    fsw.load_mission(m).unwrap();
    fsw
}

fn start() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

#[test]
fn a_signed_mission_start_recorded_before_a_crash_is_refused_after_the_restart() {
    let now = unix_now();
    let mut files = MemoryFiles::new();
    let mut out = Vec::new();

    // The first run: the host saves what `timestamp_to_persist` hands it, as the onboard
    // loop does every cycle. The state file as a crash leaves it: the last save before the
    // command (the worst case: the command came just after a save).
    let mut link = vehicle(None, now);
    let mut fsw = fsw_with_mission();
    let mut saved = link.timestamp_to_persist().unwrap();
    let mut gcs = GroundLink::new(GroundConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 3,
            clock: SignatureClock::from_unix_s(now),
        }),
        ..GroundConfig::default()
    });
    // A few seconds of a session: heartbeats, the vehicle's telemetry.
    for i in 0..4 {
        let t = i as f64;
        let hb = gcs.heartbeat_due(t).unwrap();
        link.receive(t, &gcs.encode(t, &hb), &mut fsw, &mut files, &mut out);
        out.push(link.encode(
            t,
            &sepiida_link::mapping::heartbeat(sepiida_link::GliderMode::Idle),
        ));
        if let Some(ts) = link.timestamp_to_persist() {
            saved = ts;
        }
    }
    let recorded = gcs.encode(4.2, &start());
    link.receive(4.2, &recorded, &mut fsw, &mut files, &mut out);
    assert_eq!(*fsw.mode(), Mode::Mission, "the command itself is accepted");

    // kill -9 half a second later, restart with the state file as it was left.
    let restarted_at = now + 4.7;
    let mut link = vehicle(Some(saved), restarted_at);
    let mut fsw = fsw_with_mission();
    out.clear();
    link.receive(0.5, &recorded, &mut fsw, &mut files, &mut out);
    assert_eq!(*fsw.mode(), Mode::Idle, "the replay started the mission");
    assert_eq!(link.stats().replayed, 1);
}

#[test]
fn a_ground_station_with_a_right_clock_is_served_right_after_the_restart() {
    // Right after a restart the floor is above the ground's clock for up to the resume
    // step: its first frame is refused, answered with the vehicle's time, and the ground
    // (which follows a vehicle ahead of it) is accepted from its next try.
    let now = unix_now();
    let persisted = system_ticks(now);
    let link = vehicle(Some(persisted), now + 1.0);
    let mut b = common::Bench::with(
        VehicleConfig::default(),
        GroundConfig {
            signing: Some(SigningSetup {
                key: key(),
                link_id: 4,
                clock: SignatureClock::from_unix_s(now + 1.0),
            }),
            ..GroundConfig::default()
        },
    );
    b.link = link;
    b.fsw = fsw_with_mission();
    let t = b.ground.target();
    b.run(&mut Command::start_mission(t, Default::default()))
        .unwrap();
    assert_eq!(*b.fsw.mode(), Mode::Mission);
    assert!(
        b.link.stats().replayed >= 1,
        "the first try was below the floor"
    );
}
