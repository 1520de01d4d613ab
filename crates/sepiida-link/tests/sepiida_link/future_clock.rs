//! Item 6: a key holder's clock far ahead must not lock out the others. Before, one signed
//! frame stamped a year ahead moved the vehicle's signature clock (and what it persisted) a
//! year ahead, and every ground station with a right clock was refused as "too old", even
//! after a restart.

use crate::common::{self, Bench, key, unix_now};
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::signing::{EPOCH_2015_UNIX_S, TICKS_PER_S};
use sepiida_link::{
    GroundConfig, GroundLink, ParamSet, Retry, SignatureClock, SigningSetup, VehicleConfig,
    VehicleLink,
};

const YEAR_S: f64 = 365.0 * 86_400.0;

fn ticks(unix_s: f64) -> u64 {
    ((unix_s - EPOCH_2015_UNIX_S as f64) * TICKS_PER_S) as u64
}

fn ground(unix_s: f64, link_id: u8) -> GroundConfig {
    GroundConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id,
            clock: SignatureClock::from_unix_s(unix_s),
        }),
        ..GroundConfig::default()
    }
}

fn vehicle_at(clock: SignatureClock) -> VehicleConfig {
    VehicleConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 0,
            clock,
        }),
        ..VehicleConfig::default()
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..HEARTBEAT_DATA::DEFAULT
    })
}

#[test]
fn a_frame_a_year_ahead_is_refused_and_the_right_clocks_keep_working_also_after_a_restart() {
    let now = unix_now();
    let mut b = Bench::with(
        vehicle_at(SignatureClock::starting_at(ticks(now))),
        ground(now, 2),
    );
    // A key holder whose clock is a year ahead.
    let mut wrong = GroundLink::new(ground(now + YEAR_S, 9));
    b.deliver(&wrong.encode(0.0, &heartbeat()));
    assert_eq!(b.link.stats().future, 1);
    let ts = b.link.signature_timestamp().unwrap();
    assert!(ts < ticks(now + 600.0), "the vehicle's clock stayed: {ts}");
    // The operator with a right clock is served.
    let t = b.ground.target();
    assert_eq!(
        b.run(&mut ParamSet::new(t, "PIT_KP", 0.4, Retry::default())),
        Ok(0.4)
    );
    // What the vehicle saves is right too, so after a restart the operator is served again.
    let persisted = b.link.timestamp_to_persist().unwrap();
    assert!(persisted < ticks(now + 600.0));
    b.link = VehicleLink::new(vehicle_at(SignatureClock::resume_with_system_time(
        persisted,
        ticks(now + 5.0),
    )));
    b.ground = GroundLink::new(ground(now + 5.0, 3));
    assert_eq!(
        b.run(&mut ParamSet::new(t, "PIT_KP", 0.45, Retry::default())),
        Ok(0.45)
    );
}

#[test]
fn a_vehicle_days_behind_is_brought_up_to_date_by_a_signed_time_sync_and_never_back() {
    let now = unix_now();
    // No RTC and no network: the vehicle starts from what it persisted three days ago.
    let behind = SignatureClock::resume(ticks(now - 3.0 * 86_400.0));
    let mut b = Bench::with(vehicle_at(behind), ground(now, 2));
    // The ground's heartbeat is three days "in the future" for it: refused.
    let hb = b.ground.heartbeat_due(0.0).unwrap();
    b.send(&hb);
    assert_eq!(b.link.stats().future, 1);
    // The ground's signed SYSTEM_TIME is a clock sync: accepted however far ahead.
    let sync = b.ground.time_sync_due(0.0).unwrap();
    b.send(&sync);
    let ts = b.link.signature_timestamp().unwrap();
    assert!(ts >= ticks(now - 1.0), "synced: {ts} vs {}", ticks(now));
    b.send(&hb);
    assert_eq!(b.link.stats().future, 1, "the next heartbeat is accepted");
    // A SYSTEM_TIME whose content disagrees with its signature time moves nothing, and a
    // sync never moves the clock back.
    let mut liar = GroundLink::new(ground(now + 30.0 * 86_400.0, 8));
    let lie = MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: ((now + 60.0 * 86_400.0) * 1e6) as u64,
        time_boot_ms: 0,
    });
    b.deliver(&liar.encode(0.0, &lie));
    assert!(b.link.signature_timestamp().unwrap() < ticks(now + 600.0));
    let mut older = GroundLink::new(ground(now - 10.0, 7));
    let back = older.time_sync_due(0.0).unwrap();
    b.deliver(&older.encode(0.0, &back));
    assert!(b.link.signature_timestamp().unwrap() >= ts);
}

#[test]
fn a_ground_behind_the_vehicle_is_told_the_time_and_follows() {
    let now = unix_now();
    // The vehicle runs two minutes ahead (say, a key holder's clock was that far ahead and
    // within the limit): a right-clock ground's new stream is "too old" by the
    // one-minute rule, so the vehicle answers with its time and the ground follows.
    let mut b = Bench::with(
        vehicle_at(SignatureClock::starting_at(ticks(now + 120.0))),
        ground(now, 2),
    );
    let t = b.ground.target();
    assert_eq!(
        b.run(&mut ParamSet::new(t, "PIT_KP", 0.5, Retry::default())),
        Ok(0.5)
    );
    assert!(b.link.stats().replayed >= 1, "the first try was too old");
    let _ = common::fsw();
}
