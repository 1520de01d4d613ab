//! The vehicle as the ground sees it: the last value of everything it sent.

use crate::mapping::GliderMode;
use crate::named_values::{self, TelemetryValue};
use mavlink::dialects::common::*;
use std::collections::{BTreeMap, VecDeque};

use super::StatusText;

/// The vehicle as the ground sees it (the last value of everything).
#[derive(Debug, Clone, Default)]
pub struct VehicleView {
    /// When the last HEARTBEAT came (s, caller's clock).
    pub last_heartbeat_s: Option<f64>,
    /// Mode from the heartbeat's custom_mode.
    pub mode: Option<GliderMode>,
    /// Armed flag.
    pub armed: bool,
    /// system_status.
    pub system_status: Option<MavState>,
    /// Pitch (rad).
    pub pitch_rad: Option<f64>,
    /// Pitch rate (rad/s).
    pub pitch_rate_rad_s: Option<f64>,
    /// Depth (m, from VFR_HUD alt).
    pub depth_m: Option<f64>,
    /// Depth rate (m/s, positive down).
    pub depth_rate_m_s: Option<f64>,
    /// Absolute pressure (hPa).
    pub pressure_hpa: Option<f64>,
    /// Battery (V).
    pub battery_v: Option<f64>,
    /// Pitch sensors (gyro and accelerometer) healthy.
    pub pitch_healthy: Option<bool>,
    /// Pressure sensor healthy.
    pub depth_healthy: Option<bool>,
    /// The last NAMED_VALUE_FLOAT of each [`TelemetryValue`] (names that are not ours are
    /// not kept).
    pub named: BTreeMap<TelemetryValue, f32>,
    /// The last 64 STATUSTEXTs.
    pub texts: VecDeque<StatusText>,
}

impl VehicleView {
    /// The last `what` received, in its unit.
    pub fn value(&self, what: TelemetryValue) -> Option<f32> {
        self.named.get(&what).copied()
    }

    /// Movable-mass position (cm).
    pub fn mass_cm(&self) -> Option<f32> {
        self.value(TelemetryValue::MassCm)
    }

    /// Bladder volume (cm³), the pump's report or else the command.
    pub fn bladder_cm3(&self) -> Option<f32> {
        self.value(TelemetryValue::BladderCm3)
            .or_else(|| self.value(TelemetryValue::BladderCmd))
    }

    pub(super) fn update(&mut self, now_s: f64, m: &MavMessage) {
        match m {
            MavMessage::HEARTBEAT(h) => {
                self.last_heartbeat_s = Some(now_s);
                self.mode = GliderMode::from_custom_mode(h.custom_mode);
                self.armed = h
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.system_status = Some(h.system_status);
            }
            MavMessage::ATTITUDE(a) => {
                self.pitch_rad = Some(a.pitch as f64);
                self.pitch_rate_rad_s = Some(a.pitchspeed as f64);
            }
            MavMessage::VFR_HUD(v) => {
                self.depth_m = Some(-v.alt as f64);
                self.depth_rate_m_s = Some(-v.climb as f64);
            }
            MavMessage::SCALED_PRESSURE(p) => self.pressure_hpa = Some(p.press_abs as f64),
            MavMessage::SYS_STATUS(s) => {
                use MavSysStatusSensor as S;
                self.battery_v =
                    (s.voltage_battery != u16::MAX).then(|| s.voltage_battery as f64 / 1000.0);
                let h = s.onboard_control_sensors_health;
                self.pitch_healthy = Some(h.contains(
                    S::MAV_SYS_STATUS_SENSOR_3D_GYRO | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                ));
                self.depth_healthy = Some(h.contains(S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE));
            }
            MavMessage::NAMED_VALUE_FLOAT(n) => {
                if let Some((what, value)) = named_values::decode(n) {
                    self.named.insert(what, value);
                }
            }
            _ => {}
        }
    }
}
