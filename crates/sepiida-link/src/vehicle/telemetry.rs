//! Telemetry: the streams at their rates (HEARTBEAT, SYS_STATUS, ATTITUDE, SCALED_PRESSURE,
//! VFR_HUD, NAMED_VALUE_FLOAT), STATUSTEXT for the flight software's events, and what
//! SET_MESSAGE_INTERVAL and REQUEST_MESSAGE change or ask for.

use super::{RepeatKind, TelemetryRates, VehicleLink};
use crate::mapping::{self, GliderMode};
use crate::named_values::{self, TelemetryValue};
use mavlink::MessageData;
use mavlink::dialects::common::*;
use sepiida_fsw::abort::Warning;
use sepiida_fsw::mission::MissionEvent;
use sepiida_fsw::{CycleRecord, Event};

/// The telemetry streams, in the order of [`TelemetryRates`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stream {
    Heartbeat,
    SysStatus,
    Attitude,
    Pressure,
    Depth,
    Named,
}

pub(super) const STREAMS: [Stream; 6] = [
    Stream::Heartbeat,
    Stream::SysStatus,
    Stream::Attitude,
    Stream::Pressure,
    Stream::Depth,
    Stream::Named,
];

impl Stream {
    fn message_id(self) -> u32 {
        match self {
            Stream::Heartbeat => HEARTBEAT_DATA::ID,
            Stream::SysStatus => SYS_STATUS_DATA::ID,
            Stream::Attitude => ATTITUDE_DATA::ID,
            Stream::Pressure => SCALED_PRESSURE_DATA::ID,
            Stream::Depth => VFR_HUD_DATA::ID,
            Stream::Named => NAMED_VALUE_FLOAT_DATA::ID,
        }
    }

    pub(super) fn from_message_id(id: u32) -> Option<Self> {
        STREAMS.into_iter().find(|s| s.message_id() == id)
    }

    pub(super) fn rate(self, r: &TelemetryRates) -> f64 {
        match self {
            Stream::Heartbeat => r.heartbeat_hz,
            Stream::SysStatus => r.sys_status_hz,
            Stream::Attitude => r.attitude_hz,
            Stream::Pressure => r.pressure_hz,
            Stream::Depth => r.depth_hz,
            Stream::Named => r.named_values_hz,
        }
    }

    pub(super) fn rate_mut(self, r: &mut TelemetryRates) -> &mut f64 {
        match self {
            Stream::Heartbeat => &mut r.heartbeat_hz,
            Stream::SysStatus => &mut r.sys_status_hz,
            Stream::Attitude => &mut r.attitude_hz,
            Stream::Pressure => &mut r.pressure_hz,
            Stream::Depth => &mut r.depth_hz,
            Stream::Named => &mut r.named_values_hz,
        }
    }
}

/// The streams' rates and schedule, and what the last cycle said.
#[derive(Debug, Clone)]
pub(super) struct TelemetryState {
    pub(super) rates: TelemetryRates,
    pub(super) next_due: [f64; 6],
    snapshot: Snapshot,
}

impl TelemetryState {
    pub(super) fn new(rates: TelemetryRates) -> Self {
        Self {
            rates,
            next_due: [f64::NEG_INFINITY; 6],
            snapshot: Snapshot::default(),
        }
    }
}

/// What the last cycle record said, kept to answer REQUEST_MESSAGE between cycles.
#[derive(Debug, Clone, Default)]
struct Snapshot {
    t_s: f64,
    mode: Option<GliderMode>,
    pitch_rad: f64,
    rate_rad_s: f64,
    pitch_valid: bool,
    depth_m: f64,
    depth_rate_m_s: f64,
    pressure_pa: f64,
    depth_valid: bool,
    battery_v: Option<f64>,
    missed: u64,
    named: Vec<(TelemetryValue, f32)>,
}

impl<P: Copy + PartialEq> VehicleLink<P> {
    /// Telemetry for one cycle, as messages (see [`VehicleLink::telemetry`]).
    pub fn telemetry_messages(
        &mut self,
        now_s: f64,
        mode: GliderMode,
        rec: &CycleRecord,
        out: &mut Vec<MavMessage>,
    ) {
        for e in &rec.events {
            self.event_text(now_s, e, rec, out);
        }
        self.telemetry.snapshot = snapshot(rec, mode);
        for (i, s) in STREAMS.into_iter().enumerate() {
            let hz = s.rate(&self.telemetry.rates);
            let due = &mut self.telemetry.next_due[i];
            if !(hz > 0.0 && hz.is_finite()) || now_s < *due {
                continue;
            }
            let period = 1.0 / hz;
            // Keep the cadence, but after a stall restart it rather than send a burst.
            *due = if now_s - *due > period {
                now_s + period
            } else {
                *due + period
            };
            self.stream_messages(s, out);
        }
    }

    fn event_text(&mut self, now_s: f64, e: &Event, rec: &CycleRecord, out: &mut Vec<MavMessage>) {
        use MavSeverity::*;
        match e {
            Event::Abort(r) => self.text(MAV_SEVERITY_EMERGENCY, &mapping::abort_text(r), out),
            // The words are the event's own, the same on the operator's console.
            Event::Mission(m @ MissionEvent::Complete) => {
                self.text(MAV_SEVERITY_NOTICE, &m.to_string(), out)
            }
            Event::Mission(m) => self.text(MAV_SEVERITY_INFO, &m.to_string(), out),
            Event::Warning(Warning::Depth { depth_m }) => self.text(
                MAV_SEVERITY_WARNING,
                &format!("depth warning: {depth_m:.1} m"),
                out,
            ),
            Event::Surfaced => self.text(
                MAV_SEVERITY_CRITICAL,
                "surfaced after abort: awaiting recovery",
                out,
            ),
            Event::DeviceFault(d) => self.text_limited(
                now_s,
                RepeatKind::DeviceFault(*d),
                MAV_SEVERITY_ERROR,
                &format!("device fault: {d}"),
                out,
            ),
            Event::MissedDeadline(n) => self.text_limited(
                now_s,
                RepeatKind::MissedDeadline,
                MAV_SEVERITY_WARNING,
                &format!(
                    "missed {n} control deadline(s), {} in all",
                    rec.missed_deadlines
                ),
                out,
            ),
            Event::TareRefused { depth_m } => self.text(
                MAV_SEVERITY_WARNING,
                &format!("tare refused at {depth_m:.1} m: not at the surface"),
                out,
            ),
        }
    }

    pub(super) fn stream_messages(&self, s: Stream, out: &mut Vec<MavMessage>) {
        let snap = &self.telemetry.snapshot;
        let ms = (snap.t_s.max(0.0) * 1000.0) as u32;
        match s {
            Stream::Heartbeat => {
                out.push(mapping::heartbeat(snap.mode.unwrap_or(GliderMode::Idle)))
            }
            Stream::SysStatus => {
                use MavSysStatusSensor as S;
                let present = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
                    | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
                    | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                    | S::MAV_SYS_STATUS_SENSOR_BATTERY;
                let mut health = S::empty();
                if snap.pitch_valid {
                    health |= S::MAV_SYS_STATUS_SENSOR_3D_GYRO | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL;
                }
                if snap.depth_valid {
                    health |= S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
                }
                if snap.battery_v.is_some() {
                    health |= S::MAV_SYS_STATUS_SENSOR_BATTERY;
                }
                let st = self.decoder.stats();
                out.push(MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                    onboard_control_sensors_present: present,
                    onboard_control_sensors_enabled: present,
                    onboard_control_sensors_health: health,
                    load: 0,
                    voltage_battery: snap
                        .battery_v
                        .map_or(u16::MAX, |v| (v * 1000.0).clamp(0.0, 65_534.0) as u16),
                    current_battery: -1,
                    drop_rate_comm: 0,
                    errors_comm: (st.crc_errors + st.malformed).min(u16::MAX as u64) as u16,
                    errors_count1: snap.missed.min(u16::MAX as u64) as u16,
                    errors_count2: 0,
                    errors_count3: 0,
                    errors_count4: 0,
                    battery_remaining: -1,
                    onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
                    onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
                    onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
                }))
            }
            Stream::Attitude => out.push(MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: ms,
                roll: 0.0,
                pitch: snap.pitch_rad as f32,
                yaw: 0.0,
                rollspeed: 0.0,
                pitchspeed: snap.rate_rad_s as f32,
                yawspeed: 0.0,
            })),
            Stream::Pressure => out.push(MavMessage::SCALED_PRESSURE(SCALED_PRESSURE_DATA {
                time_boot_ms: ms,
                press_abs: (snap.pressure_pa / 100.0) as f32,
                press_diff: 0.0,
                // The cycle record carries no water temperature yet: 0 until it does.
                temperature: 0,
                temperature_press_diff: 0,
            })),
            Stream::Depth => out.push(MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: 0.0,
                groundspeed: 0.0,
                alt: -snap.depth_m as f32,
                climb: -snap.depth_rate_m_s as f32,
                heading: 0,
                throttle: 0,
            })),
            Stream::Named => {
                for &(what, value) in &snap.named {
                    out.push(named_values::encode(what, value, ms));
                }
            }
        }
    }
}

/// What the record says for `what` (in the table's unit), None when the vehicle does not
/// send it this cycle.
fn named_value(what: TelemetryValue, rec: &CycleRecord) -> Option<f32> {
    use TelemetryValue::*;
    const CM: f64 = 100.0;
    const CM3: f64 = 1e6;
    // The controller's terms mean something only while one runs.
    let terms = rec.controller.map(|_| &rec.terms);
    let v = match what {
        MassCm => rec.mass_position_m.unwrap_or(rec.mass_command_m) * CM,
        MassCmd => rec.mass_command_m * CM,
        BladderCmd => rec.bladder_command_m3 * CM3,
        DepthM => rec.depth.depth_m,
        Step => rec.step.map_or(-1.0, |s| s as f64),
        Missed => rec.missed_deadlines as f64,
        BladderCm3 => rec.bladder_volume_m3? * CM3,
        PitchRef => rec.reference.as_ref()?.pitch_rad.to_degrees(),
        CtlP => terms?.p_m * CM,
        CtlI => terms?.i_m * CM,
        CtlD => terms?.d_m * CM,
        CtlFf => terms?.ff_m * CM,
        CtlDemand => terms?.demand_m * CM,
    };
    Some(v as f32)
}

fn snapshot(rec: &CycleRecord, mode: GliderMode) -> Snapshot {
    let named = TelemetryValue::all()
        .filter_map(|what| Some((what, named_value(what, rec)?)))
        .collect();
    Snapshot {
        t_s: rec.t_s,
        mode: Some(mode),
        pitch_rad: rec.pitch.pitch_rad,
        rate_rad_s: rec.pitch.rate_rad_s,
        pitch_valid: rec.pitch.validity.is_valid(),
        depth_m: rec.depth.depth_m,
        depth_rate_m_s: rec.depth.rate_m_s,
        pressure_pa: rec.depth.pressure_pa,
        depth_valid: rec.depth.validity.is_valid(),
        battery_v: rec.battery_v,
        missed: rec.missed_deadlines,
        named,
    }
}
