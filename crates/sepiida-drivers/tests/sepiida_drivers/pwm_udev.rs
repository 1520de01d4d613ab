//! Opening the sysfs PWM against a fake sysfs in a temporary folder: the export creates the
//! channel's files a moment later, read-only for us, and "udev" makes them writable later
//! still. The driver must wait for that (bounded), not only for the files to exist, and
//! then fail with a clear, retryable error if it never happens.

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use sepiida_drivers::linux::{PwmOpenError, SysfsPwm, UdevWait};

fn fake_sysfs(tag: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("sepiida-pwm-{tag}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&root);
    fs::create_dir_all(root.join("pwmchip0")).unwrap();
    fs::write(root.join("pwmchip0/export"), "").unwrap();
    root
}

/// What the kernel and then udev do after an export: the files appear owned by us but
/// read-only (as root-owned 0644 files are for the service user), then become writable.
fn udev(root: &Path, appear: Duration, writable: Option<Duration>) -> std::thread::JoinHandle<()> {
    let dir = root.join("pwmchip0/pwm0");
    std::thread::spawn(move || {
        std::thread::sleep(appear);
        fs::create_dir_all(&dir).unwrap();
        for f in ["period", "duty_cycle", "enable"] {
            let p = dir.join(f);
            fs::write(&p, "0").unwrap();
            fs::set_permissions(&p, fs::Permissions::from_mode(0o444)).unwrap();
        }
        if let Some(w) = writable {
            std::thread::sleep(w - appear);
            for f in ["period", "duty_cycle", "enable"] {
                fs::set_permissions(dir.join(f), fs::Permissions::from_mode(0o664)).unwrap();
            }
        }
    })
}

const WAIT: UdevWait = UdevWait {
    timeout: Duration::from_secs(3),
    poll: Duration::from_millis(5),
};

#[test]
fn open_waits_until_udev_has_made_the_files_writable() {
    let root = fake_sysfs("late");
    let start = Instant::now();
    let t = udev(
        &root,
        Duration::from_millis(30),
        Some(Duration::from_millis(200)),
    );
    // 50 Hz servo.
    let pwm = SysfsPwm::open_in(&root, 0, 0, 50.0, WAIT).unwrap();
    let took = start.elapsed();
    t.join().unwrap();
    assert!(
        took >= Duration::from_millis(200),
        "opened after {took:?}, before udev was done"
    );
    // Opened as soon as it could, not by giving up: the wait ends well before its timeout
    // (how much before is the host's to decide on a loaded machine, so no tighter bound).
    assert!(took < WAIT.timeout, "{took:?}");
    let dir = root.join("pwmchip0/pwm0");
    assert_eq!(
        fs::read_to_string(root.join("pwmchip0/export")).unwrap(),
        "0"
    );
    assert_eq!(fs::read_to_string(dir.join("period")).unwrap(), "20000000");
    assert_eq!(fs::read_to_string(dir.join("duty_cycle")).unwrap(), "0");
    assert_eq!(fs::read_to_string(dir.join("enable")).unwrap(), "1");
    drop(pwm);
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn files_that_never_become_writable_are_a_clear_retryable_error() {
    let root = fake_sysfs("never");
    let t = udev(&root, Duration::from_millis(20), None);
    let wait = UdevWait {
        timeout: Duration::from_millis(300),
        ..WAIT
    };
    let start = Instant::now();
    let e = SysfsPwm::open_in(&root, 0, 0, 50.0, wait)
        .err()
        .expect("an error");
    let took = start.elapsed();
    t.join().unwrap();
    assert!(matches!(e, PwmOpenError::NotWritable { .. }), "{e}");
    assert!(e.is_transient(), "a start-up race is not terminal");
    let text = e.to_string();
    assert!(
        text.contains("pwm0/period") && text.contains("group gpio"),
        "{text}"
    );
    // Not before the timeout; and it does end (a loaded host may make "soon after" slow, so
    // the upper bound is generous: it catches a wait that ignores its timeout, not jitter).
    assert!(
        took >= Duration::from_millis(300) && took < Duration::from_secs(10),
        "{took:?}"
    );
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_missing_chip_is_not_waited_for() {
    let root = fake_sysfs("nochip");
    let e = SysfsPwm::open_in(&root, 3, 0, 50.0, WAIT)
        .err()
        .expect("an error");
    assert!(
        matches!(e, PwmOpenError::NoChip { .. }) && !e.is_transient(),
        "{e}"
    );
    fs::remove_dir_all(&root).unwrap();
}
