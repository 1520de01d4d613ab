//! Commands (COMMAND_LONG, COMMAND_INT, SET_MODE), answered by COMMAND_ACK.

use super::telemetry::{STREAMS, Stream};
use super::{
    COMMAND_REPEAT_S, LastCommand, RepeatKind, Request, Sender, TelemetryRates, VehicleLink,
};
use crate::ftp;
use crate::mapping::{self, GliderMode};
use mavlink::MessageData;
use mavlink::dialects::common::*;
use sepiida_fsw::{FlightSoftware, Mode};

/// The slowest HEARTBEAT SET_MESSAGE_INTERVAL may ask for (Hz): a ground station's
/// link-loss detection and every stock client count on it, so it is never switched off.
const MIN_HEARTBEAT_HZ: f64 = 0.2;

impl<P: Copy + PartialEq> VehicleLink<P> {
    pub(super) fn command_message(
        &mut self,
        rq: &Request<P>,
        cmd: MavCmd,
        params: [f32; 7],
        confirmation: u8,
        fsw: &mut FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        let sender = rq.sender;
        if !rq.signed {
            self.refuse_unsigned(rq.now_s, "COMMAND", out);
            out.push(command_ack(cmd, MavResult::MAV_RESULT_DENIED, sender));
            return;
        }
        if confirmation > 0
            && let Some(last) = self.last_command
            && last.sender == sender
            && last.command == cmd
            && rq.now_s - last.t_s < COMMAND_REPEAT_S
        {
            out.push(command_ack(cmd, last.result, sender));
            return;
        }
        let mut after = Vec::new();
        let (result, reason) = self.command(cmd, params, fsw, &mut after);
        if let Some(r) = reason {
            // The reason first, so a client has it when the ACK arrives. A command we do
            // not support is said once per 5 s per command: stock clients repeat their
            // requests (MAVProxy asks for the home position every few seconds).
            if result == MavResult::MAV_RESULT_UNSUPPORTED {
                let kind = RepeatKind::Unsupported(cmd);
                self.text_limited(rq.now_s, kind, MavSeverity::MAV_SEVERITY_WARNING, &r, out);
            } else {
                self.text(MavSeverity::MAV_SEVERITY_ERROR, &r, out);
            }
        }
        out.push(command_ack(cmd, result, sender));
        out.extend(after);
        self.last_command = Some(LastCommand {
            sender,
            command: cmd,
            t_s: rq.now_s,
            result,
        });
    }

    /// The deprecated SET_MODE message: DO_SET_MODE's custom mode, answered the same way.
    pub(super) fn set_mode_message(
        &mut self,
        rq: &Request<P>,
        custom_mode: u32,
        fsw: &mut FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.signed {
            return self.refuse_unsigned(rq.now_s, "SET_MODE", out);
        }
        let (result, reason) = self.set_mode(custom_mode, fsw);
        if let Some(r) = reason {
            self.text(MavSeverity::MAV_SEVERITY_ERROR, &r, out);
        }
        out.push(command_ack(MavCmd::MAV_CMD_DO_SET_MODE, result, rq.sender));
    }

    /// Run one command; messages it asks for (REQUEST_MESSAGE) go to `after` (sent after
    /// the ACK, as the command protocol asks).
    fn command(
        &mut self,
        cmd: MavCmd,
        p: [f32; 7],
        fsw: &mut FlightSoftware,
        after: &mut Vec<MavMessage>,
    ) -> (MavResult, Option<String>) {
        use MavResult::*;
        match cmd {
            MavCmd::MAV_CMD_MISSION_START => start(fsw),
            MavCmd::MAV_CMD_DO_PAUSE_CONTINUE => {
                if p[0] == 0.0 {
                    stop(fsw)
                } else {
                    (
                        MAV_RESULT_DENIED,
                        Some("a stopped mission cannot continue: start it again".into()),
                    )
                }
            }
            MavCmd::MAV_CMD_DO_FLIGHTTERMINATION => {
                if p[0] > 0.5 {
                    fsw.abort();
                    (MAV_RESULT_ACCEPTED, None)
                } else {
                    (
                        MAV_RESULT_DENIED,
                        Some("an abort cannot be undone: param1 must be 1 to abort".into()),
                    )
                }
            }
            MavCmd::MAV_CMD_DO_SET_MODE => {
                if (p[0] as u32) & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32 == 0
                {
                    return (
                        MAV_RESULT_DENIED,
                        Some("set mode: param1 must have MAV_MODE_FLAG_CUSTOM_MODE_ENABLED".into()),
                    );
                }
                if !(p[1] >= 0.0 && p[1] <= u32::MAX as f32) {
                    return (MAV_RESULT_DENIED, Some(format!("no mode {}", p[1])));
                }
                self.set_mode(p[1] as u32, fsw)
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => match self.requested(p[0], fsw) {
                Some(msgs) => {
                    after.extend(msgs);
                    (MAV_RESULT_ACCEPTED, None)
                }
                None => (
                    MAV_RESULT_DENIED,
                    Some(format!("message {} not available", p[0])),
                ),
            },
            // Deprecated for REQUEST_MESSAGE, but older QGroundControl still asks this way.
            #[allow(deprecated)]
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                after.push(autopilot_version());
                (MAV_RESULT_ACCEPTED, None)
            }
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let Some(s) = (p[0] >= 0.0)
                    .then(|| Stream::from_message_id(p[0] as u32))
                    .flatten()
                else {
                    return (
                        MAV_RESULT_DENIED,
                        Some(format!("message {} is not streamed", p[0])),
                    );
                };
                let hz = if p[1] == -1.0 {
                    0.0
                } else if p[1] == 0.0 {
                    s.rate(&TelemetryRates::default())
                } else if p[1] > 0.0 {
                    1e6 / p[1] as f64
                } else {
                    return (MAV_RESULT_DENIED, Some(format!("bad interval {} µs", p[1])));
                };
                if s == Stream::Heartbeat && hz < MIN_HEARTBEAT_HZ {
                    return (
                        MAV_RESULT_DENIED,
                        Some(format!(
                            "the heartbeat cannot go slower than {MIN_HEARTBEAT_HZ} Hz: ground \
                             stations count on it"
                        )),
                    );
                }
                // A faster stream than the control loop cannot be honoured; 50 Hz caps it.
                *s.rate_mut(&mut self.telemetry.rates) = hz.min(50.0);
                let i = STREAMS.iter().position(|x| *x == s).unwrap_or(0);
                self.telemetry.next_due[i] = f64::NEG_INFINITY;
                (MAV_RESULT_ACCEPTED, None)
            }
            other => (
                MAV_RESULT_UNSUPPORTED,
                Some(format!("command {other:?} is not supported")),
            ),
        }
    }

    fn requested(&self, id: f32, fsw: &FlightSoftware) -> Option<Vec<MavMessage>> {
        // NaN and negative ids name no message.
        if id.is_nan() || id < 0.0 {
            return None;
        }
        let id = id as u32;
        if id == AUTOPILOT_VERSION_DATA::ID {
            return Some(vec![autopilot_version()]);
        }
        if id == HEARTBEAT_DATA::ID {
            return Some(vec![mapping::heartbeat(GliderMode::of(fsw.mode()))]);
        }
        let s = Stream::from_message_id(id)?;
        let mut v = Vec::new();
        self.stream_messages(s, &mut v);
        Some(v)
    }

    fn set_mode(
        &mut self,
        custom_mode: u32,
        fsw: &mut FlightSoftware,
    ) -> (MavResult, Option<String>) {
        use MavResult::*;
        let Some(target) = GliderMode::from_custom_mode(custom_mode) else {
            return (MAV_RESULT_DENIED, Some(format!("no mode {custom_mode}")));
        };
        if GliderMode::of(fsw.mode()) == target {
            return (MAV_RESULT_ACCEPTED, None);
        }
        match target {
            GliderMode::Mission => start(fsw),
            GliderMode::Idle => stop(fsw),
            GliderMode::Abort => {
                fsw.abort();
                (MAV_RESULT_ACCEPTED, None)
            }
            GliderMode::Complete | GliderMode::Surfaced => (
                MAV_RESULT_DENIED,
                Some(format!("mode {} is reached, not commanded", target.name())),
            ),
        }
    }
}

fn start(fsw: &mut FlightSoftware) -> (MavResult, Option<String>) {
    match fsw.start_mission() {
        Ok(()) => (MavResult::MAV_RESULT_ACCEPTED, None),
        Err(sepiida_fsw::CommandError::NoMission) => (
            MavResult::MAV_RESULT_DENIED,
            Some(format!(
                "cannot start: no mission loaded (upload {})",
                ftp::MISSION_PATH
            )),
        ),
        // Already running: try again when it has ended.
        Err(e) if *fsw.mode() == Mode::Mission => (
            MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
            Some(format!("cannot start: {e}")),
        ),
        Err(e) => (
            MavResult::MAV_RESULT_DENIED,
            Some(format!("cannot start: {e}")),
        ),
    }
}

fn stop(fsw: &mut FlightSoftware) -> (MavResult, Option<String>) {
    match fsw.stop_mission() {
        Ok(()) => (MavResult::MAV_RESULT_ACCEPTED, None),
        Err(e) => (
            MavResult::MAV_RESULT_DENIED,
            Some(format!("cannot stop: {e}")),
        ),
    }
}

fn command_ack(command: MavCmd, result: MavResult, to: Sender) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: to.system,
        target_component: to.component,
    })
}

/// AUTOPILOT_VERSION: what we implement, and the crate version as flight_sw_version
/// (major, minor, patch, 0xFF = release, as PX4 and ArduPilot pack it).
pub fn autopilot_version() -> MavMessage {
    use MavProtocolCapability as C;
    let v: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split('.')
        .map(|p| p.parse().unwrap_or(0))
        .collect();
    let part = |i: usize| v.get(i).copied().unwrap_or(0).min(255);
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: C::MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | C::MAV_PROTOCOL_CAPABILITY_FTP
            | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
            | C::MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
            | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        flight_sw_version: part(0) << 24 | part(1) << 16 | part(2) << 8 | 0xFF,
        ..AUTOPILOT_VERSION_DATA::DEFAULT
    })
}
