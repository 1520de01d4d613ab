//! Log time is on the wall clock, through one recorded offset.

use std::io::Cursor;
use std::time::{SystemTime, UNIX_EPOCH};

use sepiida_log::{FlightLogWriter, LogMeta, TimeBase, WriterOptions, read_log};
use serde_json::json;

fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

fn log_with(time_base: TimeBase, t_ns: u64) -> sepiida_log::LogContents {
    let options = WriterOptions {
        time_base,
        ..WriterOptions::default()
    };
    let mut log =
        FlightLogWriter::create_with_options(Cursor::new(Vec::new()), &LogMeta::default(), options)
            .unwrap();
    let ch = log.channel("x").unwrap();
    log.write(ch, t_ns, &json!({"a": 1})).unwrap();
    read_log(&log.finish().unwrap().into_inner()).unwrap()
}

#[test]
fn since_creation_puts_time_zero_at_the_wall_clock_of_creation() {
    let before = wall_ns();
    let c = log_with(TimeBase::SinceCreation, 2_000_000_000);
    let after = wall_ns();
    let clock = c.clock.expect("a sepiida.clock record");
    assert_eq!(clock.time_base, TimeBase::SinceCreation);
    assert!((before..=after).contains(&clock.offset_ns));
    let m = &c.messages[0];
    assert_eq!(m.log_time_ns, clock.offset_ns + 2_000_000_000);
    assert_eq!(m.vehicle_time_ns, 2_000_000_000);
    // Not 1970: the date a viewer shows is today's.
    assert!(m.log_time_ns > 1_700_000_000 * 1_000_000_000);
}

#[test]
fn since_boot_maps_uptime_to_the_wall_clock() {
    let uptime_ns = |_: ()| -> u64 {
        let t = std::fs::read_to_string("/proc/uptime").expect("Linux /proc/uptime");
        (t.split_whitespace().next().unwrap().parse::<f64>().unwrap() * 1e9) as u64
    };
    let up = uptime_ns(());
    let wall = wall_ns();
    let c = log_with(TimeBase::SinceBoot, up);
    let clock = c.clock.unwrap();
    assert_eq!(clock.time_base, TimeBase::SinceBoot);
    assert!(clock.uptime_at_creation_ns.is_some());
    // A record stamped "now" on the since-boot clock lands at the wall clock's now, within the
    // 10 ms steps of /proc/uptime and the time between the readings.
    let err = c.messages[0].log_time_ns as i64 - wall as i64;
    assert!(err.abs() < 50_000_000, "{} ms off", err / 1_000_000);
}

#[test]
fn as_written_leaves_times_alone() {
    let c = log_with(TimeBase::AsWritten, 123);
    assert_eq!(c.messages[0].log_time_ns, 123);
    assert_eq!(c.clock.unwrap().offset_ns, 0);
}
