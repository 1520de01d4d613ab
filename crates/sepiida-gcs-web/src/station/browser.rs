//! What the browsers get: plot rows, STATUSTEXTs and the state snapshot, as JSON.

use std::time::{SystemTime, UNIX_EPOCH};

use sepiida_fsw::ModeKind;
use sepiida_link::StatusText;
use sepiida_link::mapping;
use sepiida_link::signing::{EPOCH_2015_UNIX_S, TICKS_PER_S};
use serde::Serialize;

/// One plot row: the vehicle's time and whatever arrived since the row before (None for
/// what did not: depth comes at 2 Hz, pitch at 10 Hz).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Row {
    /// Vehicle time (s, flight-software clock, from ATTITUDE time_boot_ms).
    pub t_s: f64,
    /// Depth (m, positive down).
    pub depth_m: Option<f64>,
    /// Pitch (deg, nose up).
    pub pitch_deg: Option<f64>,
    /// Pitch reference (deg), while a pitch controller runs.
    pub pitch_ref_deg: Option<f64>,
    /// Movable-mass position (cm).
    pub mass_cm: Option<f64>,
    /// Movable-mass command (cm).
    pub mass_cmd_cm: Option<f64>,
    /// Bladder volume (cm³).
    pub bladder_cm3: Option<f64>,
    /// Bladder command (cm³).
    pub bladder_cmd_cm3: Option<f64>,
    /// Battery (V).
    pub battery_v: Option<f64>,
    /// When the station received the row's ATTITUDE (Unix ms).
    pub rx_unix_ms: f64,
    /// When the vehicle signed it (Unix ms, from the MAVLink 2 signature timestamp): only
    /// with signing on.
    pub vehicle_unix_ms: Option<f64>,
}

impl Serialize for Row {
    /// A compact array (the browser's plots take columns): `[t, depth, pitch, pitch_ref,
    /// mass, mass_cmd, bladder, bladder_cmd, battery, rx_ms, vehicle_ms]`.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (
            round(self.t_s, 3),
            self.depth_m.map(|v| round(v, 3)),
            self.pitch_deg.map(|v| round(v, 2)),
            self.pitch_ref_deg.map(|v| round(v, 2)),
            self.mass_cm.map(|v| round(v, 3)),
            self.mass_cmd_cm.map(|v| round(v, 3)),
            self.bladder_cm3.map(|v| round(v, 2)),
            self.bladder_cmd_cm3.map(|v| round(v, 2)),
            self.battery_v.map(|v| round(v, 3)),
            round(self.rx_unix_ms, 1),
            self.vehicle_unix_ms.map(|v| round(v, 1)),
        )
            .serialize(s)
    }
}

/// `x` to `digits` decimals: what a plot can show, in fewer bytes.
pub fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

/// A STATUSTEXT as the browsers get it.
#[derive(Debug, Clone, Serialize)]
pub struct TextItem {
    /// Severity name (EMERGENCY … DEBUG).
    pub severity: &'static str,
    /// MAVLink severity number (0 worst).
    pub level: u8,
    /// The text.
    pub text: String,
    /// An abort (EMERGENCY, or the vehicle's `ABORT …` texts).
    pub abort: bool,
    /// Errors and worse.
    pub error: bool,
    /// Vehicle time when it came (s), if telemetry had come by then.
    pub vehicle_t_s: Option<f64>,
    /// When it came (Unix ms).
    pub unix_ms: f64,
}

/// True for errors and worse: refusals, faults, aborts (the handlers' filter).
pub fn is_error(t: &StatusText) -> bool {
    t.is_error()
}

impl TextItem {
    pub(super) fn new(t: &StatusText, vehicle_t_s: Option<f64>) -> Self {
        Self {
            severity: t.severity_name(),
            level: t.severity as u8,
            abort: mapping::is_abort_text(t.severity, &t.text),
            error: t.is_error(),
            text: t.text.clone(),
            vehicle_t_s,
            unix_ms: unix_ms(),
        }
    }
}

/// The link counters and what they mean for the operator.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LinkQuality {
    /// A heartbeat came within [`LINK_LOST_S`](super::LINK_LOST_S).
    pub ok: bool,
    /// Seconds since the last heartbeat (None: never).
    pub heartbeat_age_s: Option<f64>,
    /// Frames lost over the last 10 s, from gaps in the vehicle's sequence numbers (%).
    pub loss_pct: f64,
    /// Frames received per second over the last 10 s.
    pub frames_per_s: f64,
    /// Frames with a bad CRC, ever.
    pub crc_errors: u64,
    /// Frames signed with another key, ever.
    pub bad_signatures: u64,
    /// Replayed or stale signed frames, ever.
    pub replayed: u64,
    /// Frames that did not decode, ever.
    pub malformed: u64,
    /// The operating system said nothing listens at the vehicle's address.
    pub port_closed: bool,
}

/// Everything the top bar of the page shows, sent twice a second.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Snapshot {
    /// Mode (written IDLE, MISSION, COMPLETE, ABORT, SURFACED), None before a heartbeat.
    pub mode: Option<ModeKind>,
    /// Armed (driving its actuators).
    pub armed: bool,
    /// Link quality.
    pub link: LinkQuality,
    /// Pitch sensors (gyro and accelerometer) healthy.
    pub pitch_healthy: Option<bool>,
    /// Pressure sensor healthy.
    pub depth_healthy: Option<bool>,
    /// Battery (V).
    pub battery_v: Option<f64>,
    /// Depth (m).
    pub depth_m: Option<f64>,
    /// Pitch (deg).
    pub pitch_deg: Option<f64>,
    /// Mission step, None when no mission runs.
    pub step: Option<u32>,
    /// Control deadlines the vehicle missed.
    pub missed: Option<u32>,
    /// Vehicle time now (s), extrapolated from the last ATTITUDE.
    pub vehicle_t_s: Option<f64>,
    /// Vehicle time at which the running (or last) mission started (s).
    pub mission_start_t_s: Option<f64>,
    /// Vehicle time at which the last mission left MISSION (complete, aborted, stopped);
    /// None while it runs. The page draws the prediction only up to here: after an abort
    /// the vehicle is not going where the mission would have taken it.
    pub mission_end_t_s: Option<f64>,
    /// What each lane is doing (e.g. "download of /logs/flight-1.mcap").
    pub busy: Vec<String>,
}

/// Now, in Unix milliseconds.
pub fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1000.0)
}

/// A MAVLink 2 signature timestamp (10 µs ticks since 2015-01-01) in Unix milliseconds.
pub fn signature_unix_ms(ticks: u64) -> f64 {
    (EPOCH_2015_UNIX_S as f64 + ticks as f64 / TICKS_PER_S) * 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signature_time_is_unix_time() {
        // 2015-01-01 plus one second.
        assert_eq!(signature_unix_ms(100_000), 1_420_070_401_000.0);
    }

    #[test]
    fn rows_are_compact_arrays() {
        let r = Row {
            t_s: 1.23456,
            pitch_deg: Some(-1.23456),
            rx_unix_ms: 5.0,
            ..Row::default()
        };
        assert_eq!(
            serde_json::to_string(&r).unwrap(),
            "[1.235,null,-1.23,null,null,null,null,null,null,5.0,null]"
        );
    }
}
