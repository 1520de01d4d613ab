//! How the vehicle link is set up: telemetry rates, the link-work budget, the configuration.

use crate::signing::SigningSetup;

/// Telemetry rates (Hz); 0 turns a stream off. SET_MESSAGE_INTERVAL changes them live.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TelemetryRates {
    /// HEARTBEAT (1 Hz: what every GCS expects). It cannot be turned off over the link.
    pub heartbeat_hz: f64,
    /// SYS_STATUS.
    pub sys_status_hz: f64,
    /// ATTITUDE (pitch and pitch rate; 10 Hz is smooth on a plot of a slow vehicle).
    pub attitude_hz: f64,
    /// SCALED_PRESSURE.
    pub pressure_hz: f64,
    /// VFR_HUD (depth as −alt, vertical speed as −climb).
    pub depth_hz: f64,
    /// NAMED_VALUE_FLOAT set (mass, bladder, controller terms…).
    pub named_values_hz: f64,
}

impl Default for TelemetryRates {
    fn default() -> Self {
        Self {
            heartbeat_hz: 1.0,
            sys_status_hz: 1.0,
            attitude_hz: 10.0,
            pressure_hz: 2.0,
            depth_hz: 2.0,
            named_values_hz: 2.0,
        }
    }
}

/// How much link work the vehicle does, whatever comes in: the receive path examines a
/// bounded number of frames per datagram and per second, and the streams send a bounded
/// number of frames per second to all peers together. What is over the budget is dropped
/// unread and counted ([`LinkStats::over_budget_datagrams`]).
///
/// The per-second budget is kept in three lanes of `frames_per_s` each, so that a flood
/// cannot starve the operator: peers that sent a frame valid under our key in the last
/// minute, and the host's preferred peer ([`VehicleLink::prefer`]: the configured ground
/// station), draw on the first; with a key, other datagrams that start with a signed frame
/// draw on the second; everything else on the third. A flood of unsigned frames, from any
/// number of ports, empties only the third.
///
/// [`LinkStats::over_budget_datagrams`]: crate::LinkStats::over_budget_datagrams
/// [`VehicleLink::prefer`]: super::VehicleLink::prefer
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBudget {
    /// Candidate frames examined in one datagram at most (32: a router packs a few frames
    /// into a datagram; a 4 KiB datagram of 290 requests is an attack).
    pub frames_per_datagram: usize,
    /// Candidate frames examined per second of link time in each of the three lanes, on
    /// average (2000: an FTP download at full speed is a few hundred requests a second)…
    pub frames_per_s: f64,
    /// … with bursts of up to this many (200).
    pub frame_burst: f64,
    /// Frames sent per second by the streams, all together (1000: a parameter list in a
    /// few tens of milliseconds, logs at 90–240 kB/s).
    pub stream_frames_per_s: f64,
    /// … with bursts of up to this many (50, so one poll sends at most that).
    pub stream_burst: f64,
    /// Bytes read per second for CalcFileCRC32 (4 MiB/s, at most 64 KiB per poll).
    pub crc_bytes_per_s: f64,
}

impl Default for LinkBudget {
    fn default() -> Self {
        Self {
            frames_per_datagram: 32,
            frames_per_s: 2000.0,
            frame_burst: 200.0,
            stream_frames_per_s: 1000.0,
            stream_burst: 50.0,
            crc_bytes_per_s: 4.0 * 1024.0 * 1024.0,
        }
    }
}

/// How the vehicle link is set up.
#[derive(Debug, Clone)]
pub struct VehicleConfig {
    /// Our MAVLink system id (1).
    pub system_id: u8,
    /// Our component id (1, MAV_COMP_ID_AUTOPILOT1).
    pub component_id: u8,
    /// Telemetry rates.
    pub rates: TelemetryRates,
    /// Signing; None: everything is accepted unsigned and nothing is signed.
    pub signing: Option<SigningSetup>,
    /// With signing: still answer unsigned *reads* (parameter list/read, FTP list/read,
    /// log list/download, mission count), so a plain telemetry viewer works. Writes,
    /// commands and uploads always need a signature when a key is set. False (`sepiida fly
    /// --signed-only`): unsigned frames get no answer at all, and the host sends telemetry
    /// only to peers that sent a signed frame.
    pub allow_unsigned_reads: bool,
    /// The link's work budget.
    pub budget: LinkBudget,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            system_id: 1,
            component_id: 1,
            rates: TelemetryRates::default(),
            signing: None,
            allow_unsigned_reads: true,
            budget: LinkBudget::default(),
        }
    }
}
