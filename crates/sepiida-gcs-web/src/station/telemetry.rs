//! The vehicle's frames as the browsers want them: plot rows, texts, mode changes and the
//! state snapshot.

use sepiida_link::mavlink::dialects::common::MavMessage;
use sepiida_link::named_values::{self, TelemetryValue};
use sepiida_link::{GliderMode, LinkStats};

use super::browser::{LinkQuality, Row, Snapshot, TextItem, round, signature_unix_ms, unix_ms};
use super::{HISTORY_ROWS, LINK_LOST_S, TEXTS_KEPT, Task};

/// The named values the station keeps between rows.
#[derive(Default)]
pub(super) struct Named {
    step: Option<u32>,
    missed: Option<u32>,
}

impl Task {
    /// Telemetry and texts from the frames `from..` of the inbox.
    pub(super) fn note(&mut self, now: f64, from: usize, texts_from: usize) {
        let rx_ms = unix_ms();
        let mut rows = Vec::new();
        let mut mode_changed = None;
        for f in &self.inbox.frames[from..] {
            self.quality.frame(now, f.header.sequence);
            let p = &mut self.partial;
            match &f.message {
                MavMessage::ATTITUDE(a) => {
                    p.t_s = a.time_boot_ms as f64 / 1000.0;
                    p.pitch_deg = Some((a.pitch as f64).to_degrees());
                    p.rx_unix_ms = rx_ms;
                    p.vehicle_unix_ms = f.signature.map(|(_, ticks)| signature_unix_ms(ticks));
                    rows.push(*p);
                    *p = Row::default();
                    let mut s = self.shared.lock();
                    s.last_attitude = Some((a.time_boot_ms as f64 / 1000.0, now));
                }
                MavMessage::VFR_HUD(v) => p.depth_m = Some(-v.alt as f64),
                MavMessage::SYS_STATUS(s) if s.voltage_battery != u16::MAX => {
                    p.battery_v = Some(s.voltage_battery as f64 / 1000.0)
                }
                MavMessage::NAMED_VALUE_FLOAT(n) => {
                    use TelemetryValue as T;
                    let Some((what, x)) = named_values::decode(n) else {
                        continue;
                    };
                    let v = Some(x as f64);
                    match what {
                        T::MassCm => p.mass_cm = v,
                        T::MassCmd => p.mass_cmd_cm = v,
                        T::BladderCm3 => p.bladder_cm3 = v,
                        T::BladderCmd => p.bladder_cmd_cm3 = v,
                        T::PitchRef => p.pitch_ref_deg = v,
                        T::Step => self.named.step = (x >= 0.0).then_some(x as u32),
                        T::Missed => self.named.missed = Some(x.max(0.0) as u32),
                        // Not plotted: depth comes with VFR_HUD, the controller's terms are
                        // for the flight log and stock clients.
                        T::DepthM | T::CtlP | T::CtlI | T::CtlD | T::CtlFf | T::CtlDemand => {}
                    }
                }
                MavMessage::HEARTBEAT(_) => {
                    let mode = self.ground.view().mode;
                    if mode != self.mode {
                        mode_changed = Some((self.mode, mode));
                        self.mode = mode;
                    }
                }
                _ => {}
            }
        }
        let vt = self.shared.vehicle_now_s();
        let texts: Vec<TextItem> = self.inbox.texts[texts_from..]
            .iter()
            .map(|t| TextItem::new(t, vt))
            .collect();
        if let Some((_, Some(GliderMode::Mission))) = mode_changed {
            // The start command's ACK sets the start precisely when it came from us; a
            // mission started by another station shows here, within a heartbeat (1 s).
            let mut s = self.shared.lock();
            let stale = match (s.snapshot.mission_start_t_s, vt) {
                (Some(start), Some(vt)) => vt - start > 5.0,
                _ => true,
            };
            if stale {
                s.snapshot.mission_start_t_s = vt;
            }
            s.snapshot.mission_end_t_s = None;
        }
        // Any mode but MISSION ends the mission, also when its MISSION heartbeat was never
        // seen (an abort within a second of the start).
        if let Some((_, new)) = mode_changed
            && new != Some(GliderMode::Mission)
        {
            let mut s = self.shared.lock();
            if s.snapshot.mission_end_t_s.is_none() {
                s.snapshot.mission_end_t_s = vt;
            }
        }
        {
            let mut s = self.shared.lock();
            for r in &rows {
                if s.history.len() >= HISTORY_ROWS {
                    s.history.pop_front();
                }
                s.history.push_back(*r);
            }
            for t in &texts {
                if s.texts.len() >= TEXTS_KEPT {
                    s.texts.pop_front();
                }
                s.texts.push_back(t.clone());
            }
        }
        if !rows.is_empty() {
            self.shared
                .publish(serde_json::json!({"type": "rows", "rows": rows}).to_string());
        }
        for t in texts {
            self.shared
                .publish(serde_json::json!({"type": "text", "text": t}).to_string());
        }
        if mode_changed.is_some() {
            self.publish_state(now);
        }
    }

    pub(super) fn publish_state(&mut self, now: f64) {
        let v = self.ground.view();
        let stats: LinkStats = self.ground.stats();
        let (frames_per_s, loss_pct) = self.quality.judge(now);
        let age = v.last_heartbeat_s.map(|h| round(now - h, 2));
        let busy: Vec<String> = self
            .lanes
            .iter()
            .filter_map(|l| l.active.as_ref().map(|(w, _)| w.clone()))
            .collect();
        let vt = self.shared.vehicle_now_s().map(|t| round(t, 2));
        let snap = {
            let mut s = self.shared.lock();
            s.snapshot = Snapshot {
                mode: v.mode.map(GliderMode::kind),
                armed: v.armed,
                link: LinkQuality {
                    ok: age.is_some_and(|a| a < LINK_LOST_S),
                    heartbeat_age_s: age,
                    loss_pct: round(loss_pct, 1),
                    frames_per_s: round(frames_per_s, 1),
                    crc_errors: stats.crc_errors,
                    bad_signatures: stats.bad_signatures,
                    replayed: stats.replayed,
                    malformed: stats.malformed,
                    port_closed: self.port_closed,
                },
                pitch_healthy: v.pitch_healthy,
                depth_healthy: v.depth_healthy,
                battery_v: v.battery_v,
                depth_m: v.depth_m.map(|d| round(d, 2)),
                pitch_deg: v.pitch_rad.map(|p| round(p.to_degrees(), 1)),
                step: self.named.step,
                missed: self.named.missed,
                vehicle_t_s: vt,
                mission_start_t_s: s.snapshot.mission_start_t_s,
                mission_end_t_s: s.snapshot.mission_end_t_s,
                busy,
            };
            s.snapshot.clone()
        };
        self.shared
            .publish(serde_json::json!({"type": "state", "state": snap}).to_string());
    }
}
