//! `sepiida-onboard --hardware` (= `sepiida fly --hardware`) on a machine that is not the
//! vehicle: every way it can refuse to start is a clean exit with a message naming what is
//! wrong (status 2 for a bad file or argument, 1 for a bus that cannot be opened), before
//! a socket is bound or a log created. (The self-test on mocked buses is a unit test of the
//! onboard library, `preflight`, since it needs the drivers' generic buses.)

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{BIN, sharing_the_cores};
use crate::vehicle::scratch;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn fly(dir: &Path, args: &[&str]) -> Output {
    let _cores = sharing_the_cores();
    Command::new(BIN)
        .args(args)
        .arg("--data-dir")
        .arg(dir.join("data"))
        .args(["--listen", "127.0.0.1:0", "--duration", "1"])
        .output()
        .expect("sepiida-onboard runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn no_flight_started(dir: &Path, stdout: &str) {
    assert!(!stdout.contains("listening on"), "{stdout}");
    let logs = dir.join("data/logs");
    let n = fs::read_dir(&logs).map_or(0, |d| d.count());
    assert_eq!(n, 0, "no log in {}", logs.display());
}

#[test]
fn without_the_pi_buses_fly_hardware_fails_cleanly_naming_the_missing_path() {
    let missing: Vec<&str> = ["/dev/gpiochip0", "/dev/i2c-1"]
        .into_iter()
        .filter(|p| !Path::new(p).exists())
        .collect();
    if missing.is_empty() {
        eprintln!("skipped: this machine has the Pi's buses");
        return;
    }
    let tmp = scratch("no-bus");
    let dir = tmp.path();
    let device = repo("hardware/sepiida-pi2.toml");
    let o = fly(dir, &["--hardware", device.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    // Exit 1, not 2: the service's RestartPreventExitStatus=2 would leave it down, and a
    // bus that is missing at one start (udev, a driver loading) may be there at the next.
    assert_eq!(o.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stderr.starts_with("error: cannot open the hardware named in device file"),
        "{stderr}"
    );
    assert!(stderr.contains("sepiida-pi2.toml"), "{stderr}");
    for path in missing {
        assert!(stderr.contains(path), "`{path}` not named: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    no_flight_started(dir, &stdout);
}

#[test]
fn a_vehicle_file_that_disagrees_on_eq_29_is_refused_naming_both_values() {
    let tmp = scratch("eq29");
    let dir = tmp.path();
    let vehicle = fs::read_to_string(repo("vehicles/sepiida.toml"))
        .unwrap()
        .replace("pwm_max = 22.0", "pwm_max = 20.0");
    let vehicle_path = dir.join("vehicle.toml");
    fs::write(&vehicle_path, vehicle).unwrap();
    let device = repo("hardware/sepiida-pi2.toml");
    let o = fly(
        dir,
        &[
            "--hardware",
            device.to_str().unwrap(),
            "--vehicle",
            vehicle_path.to_str().unwrap(),
        ],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}{stderr}");
    assert!(stderr.contains("disagree on eq. 29"), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "vehicle file {} has movable_mass.stroke_cm = 10.16 and pwm_max = 20",
            vehicle_path.display()
        )),
        "{stderr}"
    );
    assert!(
        stderr.contains("mass.stroke_cm = 10.16 and mass.pwm_full_stroke = 22"),
        "{stderr}"
    );
    no_flight_started(dir, &stdout);
}

#[test]
fn a_bad_device_file_is_refused_naming_the_file_and_the_key() {
    let tmp = scratch("bad-file");
    let dir = tmp.path();
    let device = fs::read_to_string(repo("hardware/sepiida-pi2.toml"))
        .unwrap()
        .replace("debounce_samples = 3", "debounce_samples = 0");
    let path = dir.join("pi.toml");
    fs::write(&path, device).unwrap();
    let o = fly(dir, &["--hardware", path.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}{stderr}");
    assert!(
        stderr.contains(&format!("device file {}", path.display())),
        "{stderr}"
    );
    assert!(stderr.contains("leak.debounce_samples"), "{stderr}");
    no_flight_started(dir, &stdout);

    let o = fly(dir, &["--hardware", "no/such/file.toml"]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}{stderr}");
    assert!(stderr.contains("no/such/file.toml"), "{stderr}");
}

#[test]
fn sim_only_options_and_a_missing_plant_are_argument_errors() {
    let tmp = scratch("args");
    let dir = tmp.path();
    let device = repo("hardware/sepiida-pi2.toml");
    for args in [
        vec!["--hardware", device.to_str().unwrap(), "--depth", "2"],
        vec!["--sim", "--hardware", device.to_str().unwrap()],
        vec![],
    ] {
        let o = fly(dir, &args);
        let (stdout, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stdout}{stderr}");
        assert!(stderr.contains("error:"), "{stderr}");
        no_flight_started(dir, &stdout);
    }
}
