//! The other half of the overrun books: lateness the host causes is counted as the host's.
//! The vehicle process is stopped (SIGSTOP) for 0.6 s and continued: the loop wakes 30
//! periods late having used no CPU meanwhile, so the overrun is the host's, the deadlines it
//! missed are skipped and counted, and none is lost from the books. (`fly_flood` checks the
//! first half: no overrun from the loop's own work under a flood.)

use std::process::Command;
use std::time::Duration;

use crate::common::sharing_the_cores;
use crate::vehicle::{Vehicle, own_work_overruns, scratch, summary_number};

fn signal(pid: u32, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &pid.to_string()])
        .status()
        .expect("kill(1) runs")
        .success();
    assert!(ok, "kill -{name} {pid}");
}

#[test]
fn a_process_stopped_by_the_host_is_the_hosts_overrun_and_every_deadline_is_accounted_for() {
    let _cores = sharing_the_cores();
    let tmp = scratch("pause");
    let v = Vehicle::start(tmp.path(), &["--duration", "4", "--gcs", "127.0.0.1:9"]);
    std::thread::sleep(Duration::from_secs(1));
    let pid = v.child.id();
    signal(pid, "STOP");
    std::thread::sleep(Duration::from_millis(600));
    signal(pid, "CONT");
    let (status, summary) = v.wait();
    assert!(status.success(), "exit {status:?}\n{summary}");
    assert!(
        summary_number(&summary, "host overruns") >= 1,
        "a 0.6 s stop is at least one overrun:\n{summary}"
    );
    assert_eq!(own_work_overruns(&summary), 0, "{summary}");
    // 30 periods of 20 ms at least, skipped, not made up: 4 s at 50 Hz is 200 deadlines,
    // each flown or counted as skipped.
    let skipped = summary_number(&summary, "skipped deadlines");
    assert!(skipped >= 29, "{summary}");
    assert_eq!(
        summary_number(&summary, "cycles") + skipped,
        200,
        "{summary}"
    );
}
