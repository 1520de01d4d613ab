//! The Raspberry Pi wiring: `/dev/i2c-*`, the GPIO character device, sysfs PWM and the
//! monotonic clock (feature `linux`).
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use sepiida_drivers::{DeviceConfig, linux, selftest};
//! let config = DeviceConfig::load("hardware/sepiida-pi2.toml".as_ref())?;
//! let mut hw = linux::open(&config)?;
//! let report = selftest(&mut hw, &mut linux::Delay);
//! println!("{report}");
//! if !report.arming_allowed() {
//!     std::process::exit(1);
//! }
//! // each cycle: fsw.step(&mut hw.devices());
//! # Ok(()) }
//! ```

use crate::config::DeviceConfig;
use crate::hardware::{Buses, Hardware};
use embedded_hal::i2c;
use embedded_hal::pwm::{ErrorKind, ErrorType, SetDutyCycle};
use linux_embedded_hal::gpio_cdev::{Chip, LineRequestFlags};
use linux_embedded_hal::{CdevPin, I2cdev};
use sepiida_fsw::hal::Clock;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

pub use linux_embedded_hal::Delay;

/// The Pi's drivers.
pub type PiDevices = Hardware<PiI2c, SysfsPwm, CdevPin, CdevPin, MonotonicClock>;

/// Linux's EREMOTEIO: what the Pi's I2C controller (i2c-bcm2835) returns when no device
/// acknowledges its address.
const EREMOTEIO: i32 = 121;

/// `/dev/i2c-*` with the Pi's "no device" error named as one. linux-embedded-hal 0.5 reads
/// only ENXIO as a missing acknowledge, and the BCM2835 controller reports it as EREMOTEIO,
/// which would otherwise reach the self-test as a generic bus error instead of "missing".
///
/// A bus that could not be opened is kept as its error: every transfer fails, so the
/// self-test names its devices as faulty and the vehicle can still start (in recovery, with
/// the GPIO and PWM devices) instead of not at all.
pub struct PiI2c(Result<I2cdev, String>);

impl PiI2c {
    /// Why the bus could not be opened, if it could not.
    pub fn not_open(&self) -> Option<&str> {
        self.0.as_ref().err().map(String::as_str)
    }
}

/// An I2C error of [`PiI2c`]: linux-embedded-hal's, classified again, or the bus is not open.
#[derive(Debug)]
pub enum PiI2cError {
    /// A transfer failed.
    Transfer(linux_embedded_hal::I2CError),
    /// The bus could not be opened (the reason).
    NotOpen(String),
}

impl PiI2cError {
    fn errno(&self) -> Option<i32> {
        use linux_embedded_hal::i2cdev::linux::LinuxI2CError;
        match self {
            PiI2cError::Transfer(e) => match e.inner() {
                LinuxI2CError::Errno(e) => Some(*e),
                LinuxI2CError::Io(e) => e.raw_os_error(),
            },
            PiI2cError::NotOpen(_) => None,
        }
    }
}

/// The error kind of an I2C failure with this errno, given linux-embedded-hal's kind.
pub fn i2c_error_kind(errno: Option<i32>, hal_kind: i2c::ErrorKind) -> i2c::ErrorKind {
    match errno {
        Some(EREMOTEIO) => i2c::ErrorKind::NoAcknowledge(i2c::NoAcknowledgeSource::Address),
        _ => hal_kind,
    }
}

impl std::fmt::Display for PiI2cError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PiI2cError::Transfer(e) => e.fmt(f),
            PiI2cError::NotOpen(why) => write!(f, "the I2C bus is not open: {why}"),
        }
    }
}

impl std::error::Error for PiI2cError {}

impl i2c::Error for PiI2cError {
    fn kind(&self) -> i2c::ErrorKind {
        match self {
            PiI2cError::Transfer(e) => i2c_error_kind(self.errno(), e.kind()),
            PiI2cError::NotOpen(_) => i2c::ErrorKind::Bus,
        }
    }
}

impl i2c::ErrorType for PiI2c {
    type Error = PiI2cError;
}

impl i2c::I2c for PiI2c {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [i2c::Operation<'_>],
    ) -> Result<(), Self::Error> {
        match &mut self.0 {
            Ok(bus) => i2c::I2c::<i2c::SevenBitAddress>::transaction(bus, address, operations)
                .map_err(PiI2cError::Transfer),
            Err(why) => Err(PiI2cError::NotOpen(why.clone())),
        }
    }
}

/// A bus, pin or PWM channel could not be opened.
#[derive(Debug, Error)]
#[error("{what} ({path}): {message}{hint}")]
pub struct OpenError {
    /// Which device, e.g. "I2C bus".
    pub what: String,
    /// The path tried.
    pub path: String,
    /// What the OS said.
    pub message: String,
    /// How it is usually fixed.
    pub hint: &'static str,
    /// A start-up race (udev not done yet) rather than missing hardware: trying again a
    /// moment later may work, so a host should exit with a status its supervisor restarts.
    pub transient: bool,
}

/// Seconds since the machine booted: `/proc/uptime` read once when the clock is made (10 ms
/// steps), then `CLOCK_MONOTONIC` from there (never steps with NTP). Counting from boot, not
/// from the process, is what lets the flight log put these times on the wall clock with one
/// offset read when the log is created, however long the start-up took
/// (`sepiida_log::TimeBase::SinceBoot`), and it is what MAVLink's `time_boot_ms` means. Where
/// `/proc/uptime` cannot be read it starts at 0, and so does the log's fallback.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    start: Instant,
    start_s: f64,
}

impl MonotonicClock {
    /// Seconds since boot from now on.
    pub fn new() -> Self {
        let start_s = fs::read_to_string("/proc/uptime")
            .ok()
            .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .unwrap_or(0.0);
        Self {
            start: Instant::now(),
            start_s,
        }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now_s(&self) -> f64 {
        self.start_s + self.start.elapsed().as_secs_f64()
    }
}

/// One channel of the kernel's sysfs PWM (`/sys/class/pwm/pwmchipN/pwmM`), as an
/// embedded-hal [`SetDutyCycle`] with a 16-bit duty range over the period.
pub struct SysfsPwm {
    dir: PathBuf,
    period_ns: u64,
}

/// A sysfs write failed.
#[derive(Debug)]
pub struct SysfsPwmError(
    /// What the write returned.
    pub std::io::Error,
);

impl embedded_hal::pwm::Error for SysfsPwmError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Other
    }
}

/// How long [`SysfsPwm::open`] waits for udev, and how often it looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UdevWait {
    /// The whole wait, export to the last write (default 5 s: udev takes milliseconds on an
    /// idle Pi, seconds while the rest of the boot competes for it).
    pub timeout: Duration,
    /// Between looks (default 10 ms).
    pub poll: Duration,
}

impl Default for UdevWait {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(5),
            poll: Duration::from_millis(10),
        }
    }
}

/// Why a PWM channel could not be opened.
#[derive(Debug, Error)]
pub enum PwmOpenError {
    /// The chip is not there: no overlay, or another chip number.
    #[error("{path} does not exist")]
    NoChip {
        /// The chip's folder.
        path: String,
    },
    /// After the export, a file the driver writes did not become writable by this process
    /// in time: udev gives the channel's files to group `gpio` (mode 0660) a moment after
    /// the export, and until it has, a non-root user cannot write them.
    #[error(
        "{path} is not writable by this user {waited_s:.1} s after the export (udev sets the \
         channel's files to group gpio, mode 0660: is the udev rule installed and the user in \
         group gpio?){last}"
    )]
    NotWritable {
        /// The file.
        path: String,
        /// How long it waited (s).
        waited_s: f64,
        /// The last error from trying, if a write was tried.
        last: String,
    },
}

impl PwmOpenError {
    /// Whether trying again later may work (a start-up race rather than missing hardware):
    /// a host should exit with a status that lets its supervisor restart it.
    pub fn is_transient(&self) -> bool {
        matches!(self, PwmOpenError::NotWritable { .. })
    }
}

/// This process's effective uid and its groups, from `/proc/self/status`.
fn credentials() -> Option<(u32, Vec<u32>)> {
    let status = fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .map(|rest| {
                rest.split_whitespace()
                    .filter_map(|n| n.parse::<u32>().ok())
                    .collect::<Vec<_>>()
            })
    };
    let uid = *field("Uid:")?.get(1)?;
    let mut groups = field("Groups:").unwrap_or_default();
    groups.push(*field("Gid:")?.get(1)?);
    Some((uid, groups))
}

/// Whether the mode bits let this process write `path`: the owner's bit if we own it, the
/// group's if we are in its group, else the others'. Root is judged by the bits as well (it
/// could write anyway): this is what an unprivileged service user will meet.
fn mode_allows_write(path: &Path, who: &Option<(u32, Vec<u32>)>) -> bool {
    use std::os::unix::fs::MetadataExt;
    let Ok(m) = fs::metadata(path) else {
        return false;
    };
    let mode = m.mode();
    match who {
        Some((uid, _)) if m.uid() == *uid => mode & 0o200 != 0,
        Some((_, groups)) if groups.contains(&m.gid()) => mode & 0o020 != 0,
        Some(_) => mode & 0o002 != 0,
        // Credentials unknown: only an actual write can tell.
        None => true,
    }
}

impl SysfsPwm {
    /// Export channel `channel` of `pwmchip{chip}`, set its period and enable it at duty 0,
    /// waiting (at most [`UdevWait::default`]) for udev to make the files writable.
    pub fn open(chip: u32, channel: u32, frequency_hz: f64) -> Result<Self, PwmOpenError> {
        Self::open_in(
            Path::new("/sys/class/pwm"),
            chip,
            channel,
            frequency_hz,
            UdevWait::default(),
        )
    }

    /// [`open`](Self::open) under another sysfs PWM folder (tests).
    ///
    /// Exporting creates `pwm{channel}/` with its files owned by root; udev then gives them to
    /// group `gpio`. The driver waits until the mode bits of `period`, `duty_cycle` and
    /// `enable` let this process write them, then writes, retrying a refused write, all within
    /// `wait.timeout`; only then does it fail, saying which file and why.
    pub fn open_in(
        root: &Path,
        chip: u32,
        channel: u32,
        frequency_hz: f64,
        wait: UdevWait,
    ) -> Result<Self, PwmOpenError> {
        let start = Instant::now();
        let chip_dir = root.join(format!("pwmchip{chip}"));
        if !chip_dir.exists() {
            return Err(PwmOpenError::NoChip {
                path: chip_dir.display().to_string(),
            });
        }
        let dir = chip_dir.join(format!("pwm{channel}"));
        let who = credentials();
        let not_writable = |path: &Path, last: String| PwmOpenError::NotWritable {
            path: path.display().to_string(),
            waited_s: start.elapsed().as_secs_f64(),
            last,
        };
        // Write `value` to `path`, retrying until the deadline: udev may still be at work.
        let write = |path: &Path, value: &str| -> Result<(), PwmOpenError> {
            loop {
                match fs::write(path, value) {
                    Ok(()) => return Ok(()),
                    Err(e) if start.elapsed() >= wait.timeout => {
                        return Err(not_writable(path, format!("; writing {value}: {e}")));
                    }
                    Err(_) => std::thread::sleep(wait.poll),
                }
            }
        };
        if !dir.exists() {
            // The chip's `export` is given to group gpio by udev at boot: the same race.
            write(&chip_dir.join("export"), &channel.to_string())?;
        }
        for name in ["period", "duty_cycle", "enable"] {
            let path = dir.join(name);
            while !mode_allows_write(&path, &who) {
                if start.elapsed() >= wait.timeout {
                    let last = if path.exists() {
                        String::new()
                    } else {
                        "; the file does not exist yet".to_string()
                    };
                    return Err(not_writable(&path, last));
                }
                std::thread::sleep(wait.poll);
            }
        }
        let period_ns = (1e9 / frequency_hz).round() as u64;
        // The kernel refuses a period shorter than the current duty: zero the duty first (it
        // fails harmlessly while the period is still 0).
        let _ = fs::write(dir.join("duty_cycle"), "0");
        write(&dir.join("period"), &period_ns.to_string())?;
        write(&dir.join("duty_cycle"), "0")?;
        write(&dir.join("enable"), "1")?;
        Ok(Self { dir, period_ns })
    }
}

impl ErrorType for SysfsPwm {
    type Error = SysfsPwmError;
}

impl SetDutyCycle for SysfsPwm {
    fn max_duty_cycle(&self) -> u16 {
        u16::MAX
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        let ns = self.period_ns * u64::from(duty) / u64::from(u16::MAX);
        fs::write(self.dir.join("duty_cycle"), ns.to_string()).map_err(SysfsPwmError)
    }
}

/// The bus, or what kept it from opening (kept in the handle: see [`PiI2c`]).
fn i2c_bus(path: &str) -> PiI2c {
    PiI2c(I2cdev::new(path).map_err(|e| {
        OpenError {
        what: "I2C bus".into(),
        path: path.into(),
        message: e.to_string(),
        hint: "; enable it with dtparam=i2c_arm=on in /boot/config.txt and add the user to group i2c",
        transient: false,
        }
        .to_string()
    }))
}

fn line(
    chip: &mut Chip,
    path: &str,
    pin: u32,
    output: bool,
    label: &str,
) -> Result<CdevPin, OpenError> {
    let err = |e: linux_embedded_hal::gpio_cdev::Error| OpenError {
        what: format!("GPIO{pin} ({label})"),
        path: path.into(),
        message: e.to_string(),
        hint: "; is another program holding the line? add the user to group gpio",
        transient: false,
    };
    let flags = if output {
        LineRequestFlags::OUTPUT
    } else {
        LineRequestFlags::INPUT
    };
    // Outputs start low: pump off.
    let handle = chip
        .get_line(pin)
        .and_then(|l| l.request(flags, 0, label))
        .map_err(err)?;
    CdevPin::new(handle).map_err(err)
}

/// Open every bus, pin and PWM channel the device file names. Fails only when the OS cannot
/// give the GPIO chip, a line or the PWM (path missing, permission, line busy): without them
/// nothing can move. An I2C bus that cannot be opened is not a failure here (its devices
/// fail every transfer, [`PiI2c::not_open`] says why), so that a vehicle that lost its
/// sensors can still start and run its pump and mass; devices that are absent or faulty on
/// an open bus are for [`selftest`](crate::selftest) to find and name.
pub fn open(config: &DeviceConfig) -> Result<PiDevices, OpenError> {
    let bus = config.i2c_bus.as_str();
    let gpio_path = config.gpio_chip.as_str();
    let mut chip = Chip::new(gpio_path).map_err(|e| OpenError {
        what: "GPIO chip".into(),
        path: gpio_path.into(),
        message: e.to_string(),
        hint: "",
        transient: false,
    })?;
    let m = &config.mass;
    let pwm = SysfsPwm::open(m.pwm_chip, m.pwm_channel, 1e6 / m.calibration.period_us).map_err(|e| OpenError {
        what: "mass actuator PWM".into(),
        path: Path::new("/sys/class/pwm")
            .join(format!("pwmchip{}/pwm{}", m.pwm_chip, m.pwm_channel))
            .display()
            .to_string(),
        transient: e.is_transient(),
        message: e.to_string(),
        hint: if e.is_transient() {
            ""
        } else {
            "; enable it with dtoverlay=pwm,pin=18,func=2 in /boot/config.txt (docs/deployment.md)"
        },
    })?;
    let p = &config.pump;
    let buses = Buses {
        pressure_i2c: i2c_bus(bus),
        imu_i2c: i2c_bus(bus),
        adc_i2c: i2c_bus(bus),
        mass_pwm: pwm,
        pump_enable: line(
            &mut chip,
            gpio_path,
            p.enable_pin,
            true,
            "sepiida-pump-enable",
        )?,
        pump_direction: line(
            &mut chip,
            gpio_path,
            p.direction_pin,
            true,
            "sepiida-pump-dir",
        )?,
        pump_full_stop: p
            .full_stop_pin
            .map(|pin| line(&mut chip, gpio_path, pin, false, "sepiida-pump-full"))
            .transpose()?,
        pump_empty_stop: p
            .empty_stop_pin
            .map(|pin| line(&mut chip, gpio_path, pin, false, "sepiida-pump-empty"))
            .transpose()?,
        leak: line(&mut chip, gpio_path, config.leak.pin, false, "sepiida-leak")?,
    };
    Ok(Hardware::new(config, buses, MonotonicClock::new()))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_pis_eremoteio_is_a_missing_device_and_other_errnos_keep_their_kind() {
        use crate::bus::BusError;
        use linux_embedded_hal::i2cdev::linux::LinuxI2CError;
        let error = |errno| PiI2cError::Transfer(LinuxI2CError::Errno(errno).into());
        assert_eq!(BusError::from_hal(error(EREMOTEIO)), BusError::NotFound);
        // ENXIO, linux-embedded-hal's own "no acknowledge", stays one.
        assert_eq!(BusError::from_hal(error(6)), BusError::NotFound);
        // EIO stays a bus error: the device may be there.
        assert_eq!(
            BusError::from_hal(error(5)),
            BusError::Other(i2c::ErrorKind::Bus)
        );
        let io = PiI2cError::Transfer(
            LinuxI2CError::Io(std::io::Error::from_raw_os_error(EREMOTEIO)).into(),
        );
        assert_eq!(BusError::from_hal(io), BusError::NotFound);
    }

    #[test]
    fn a_bus_that_cannot_be_opened_fails_every_transfer_naming_why() {
        use embedded_hal::i2c::I2c as _;
        let mut bus = i2c_bus("/nonexistent/i2c-9");
        let why = bus.not_open().expect("not open").to_string();
        assert!(why.contains("/nonexistent/i2c-9"), "{why}");
        let e = bus.write(0x76, &[0x1E]).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/i2c-9"), "{e}");
        assert_eq!(
            crate::bus::BusError::from_hal(e),
            crate::bus::BusError::Other(i2c::ErrorKind::Bus)
        );
    }

    use super::*;

    #[test]
    fn the_clock_counts_from_boot() {
        let up: f64 = fs::read_to_string("/proc/uptime")
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let t = MonotonicClock::new().now_s();
        // /proc/uptime has 10 ms steps; the two readings are microseconds apart.
        assert!((t - up).abs() < 0.05, "clock {t} s, uptime {up} s");
        assert!(t > 1.0, "since boot, not since the process started");
    }
}
