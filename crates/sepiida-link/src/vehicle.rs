//! The onboard side: [`VehicleLink`] turns received frames into flight-software calls and
//! replies, and cycle records into telemetry.

use crate::frame::{Auth, Decoder, Encoder, Frame, LinkStats};
use crate::ftp::{self, FtpOutcome, FtpPayload, FtpServer, VehicleFiles};
use crate::mapping::{self, GliderMode, chars, statustext, text_of, value_from_wire};
use crate::signing::{SignatureClock, SigningKey};
use mavlink::dialects::common::*;
use mavlink::{Message, MessageData};
use sepiida_fsw::abort::Warning;
use sepiida_fsw::mission::MissionEvent;
use sepiida_fsw::params::{Registry, SPECS};
use sepiida_fsw::{CommandError, CycleRecord, Event, FlightSoftware, Mission, ModeKind};

/// Signing set-up for one side of the link.
#[derive(Debug, Clone)]
pub struct SigningSetup {
    /// The shared key.
    pub key: SigningKey,
    /// Our link id (goes in the signatures we make).
    pub link_id: u8,
    /// Our signature clock (for the vehicle: [`SignatureClock::resume`] from the persisted
    /// timestamp).
    pub clock: SignatureClock,
}

/// Telemetry rates (Hz); 0 turns a stream off. SET_MESSAGE_INTERVAL changes them live.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TelemetryRates {
    /// HEARTBEAT (1 Hz: what every GCS expects).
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
    /// With signing: still answer unsigned *reads* (parameter list/read, FTP list/read),
    /// so a plain telemetry viewer works. Writes, commands and uploads always need a
    /// signature when a key is set.
    pub allow_unsigned_reads: bool,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            system_id: 1,
            component_id: 1,
            rates: TelemetryRates::default(),
            signing: None,
            allow_unsigned_reads: true,
        }
    }
}

/// The telemetry streams, in the order of [`TelemetryRates`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stream {
    Heartbeat,
    SysStatus,
    Attitude,
    Pressure,
    Depth,
    Named,
}

const STREAMS: [Stream; 6] = [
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

    fn from_message_id(id: u32) -> Option<Self> {
        STREAMS.into_iter().find(|s| s.message_id() == id)
    }

    fn rate(self, r: &TelemetryRates) -> f64 {
        match self {
            Stream::Heartbeat => r.heartbeat_hz,
            Stream::SysStatus => r.sys_status_hz,
            Stream::Attitude => r.attitude_hz,
            Stream::Pressure => r.pressure_hz,
            Stream::Depth => r.depth_hz,
            Stream::Named => r.named_values_hz,
        }
    }

    fn rate_mut(self, r: &mut TelemetryRates) -> &mut f64 {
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
    named: Vec<(&'static str, f32)>,
}

/// Same text kinds are not repeated faster than this (s): a failing sensor reports a
/// fault every cycle, and 50 STATUSTEXT a second would drown the link.
const REPEAT_TEXT_S: f64 = 5.0;
/// A repeated COMMAND_LONG (confirmation > 0) within this time gets the first answer
/// again instead of running twice (its ACK was lost).
const COMMAND_REPEAT_S: f64 = 5.0;
/// Names of repeat-limited texts remembered (bounded: device names are few).
const MAX_REPEAT_KINDS: usize = 16;

/// The onboard link: flight software ↔ MAVLink. No sockets and no clock: the host passes
/// the time (`now_s`, the flight software's clock) and moves the bytes.
///
/// # Commands (COMMAND_LONG or COMMAND_INT, answered by COMMAND_ACK)
///
/// | command                           | action                        | refusals |
/// |-----------------------------------|-------------------------------|----------|
/// | MAV_CMD_MISSION_START             | `start_mission`               | no mission: DENIED; running: TEMPORARILY_REJECTED; ABORT/SURFACED: DENIED |
/// | MAV_CMD_DO_PAUSE_CONTINUE p1 = 0  | `stop_mission` (orderly hold) | not running: DENIED; p1 = 1 (continue): DENIED |
/// | MAV_CMD_DO_FLIGHTTERMINATION p1=1 | `abort` (recovery to surface) | p1 ≤ 0.5: DENIED |
/// | MAV_CMD_DO_SET_MODE p1 = 1 (custom), p2 = custom_mode | MISSION → start, IDLE → stop, ABORT → abort; the current mode → ACCEPTED | COMPLETE, SURFACED: DENIED |
/// | MAV_CMD_REQUEST_MESSAGE p1 = id   | the message after the ACK (telemetry streams, HEARTBEAT, AUTOPILOT_VERSION) | other ids: DENIED |
/// | MAV_CMD_SET_MESSAGE_INTERVAL      | stream rate (µs; −1 off, 0 default; at most 50 Hz) | not a stream: DENIED |
/// | MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES | AUTOPILOT_VERSION        |          |
/// | anything else                     |                               | UNSUPPORTED |
///
/// Every refusal is preceded by a STATUSTEXT with the reason. A repeat with
/// `confirmation > 0` within 5 s gets the first answer again (its ACK was lost) instead of
/// running twice. The deprecated SET_MODE message works like DO_SET_MODE (pymavlink's
/// `set_mode` sends it). A command number the common dialect does not define cannot be
/// decoded by the `mavlink` crate (its `command` field is an enum), so it is counted as
/// malformed and gets no ACK.
///
/// # Signing policy (with a key)
///
/// Commands, PARAM_SET, SET_MODE and every FTP opcode that writes need a valid signature;
/// unsigned ones are answered as refused (DENIED, unchanged PARAM_VALUE, FTP NAK) plus a
/// STATUSTEXT at most every 5 s, and counted. Reads (PARAM_REQUEST_*, FTP list/read) are
/// answered unsigned when [`VehicleConfig::allow_unsigned_reads`] (default), so a plain
/// viewer still sees the vehicle. Only a signed GCS HEARTBEAT resets the link-loss timer.
/// Frames with a wrong signature, replayed or too old are dropped before any handler.
/// Everything the vehicle sends is signed. A ground station accepts the vehicle's signed
/// frames only when their time is within a minute of its clock: after boot the vehicle
/// runs on its persisted time, and catches up with the first signed frame it hears (the
/// GCS heartbeat, within a second of connecting).
pub struct VehicleLink {
    config: VehicleConfig,
    decoder: Decoder,
    encoder: Encoder,
    clock: Option<SignatureClock>,
    ftp: FtpServer,
    next_due: [f64; 6],
    snapshot: Snapshot,
    text_id: u16,
    repeat_texts: Vec<(String, f64)>,
    last_command: Option<(u32, u8, MavCmd, f64, MavResult)>,
    frames: Vec<Frame>,
    msgs: Vec<MavMessage>,
}

impl std::fmt::Debug for VehicleLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VehicleLink")
            .field("system_id", &self.config.system_id)
            .field("signing", &self.config.signing.is_some())
            .field("stats", self.decoder.stats())
            .finish()
    }
}

impl VehicleLink {
    /// A link with `config`.
    pub fn new(config: VehicleConfig) -> Self {
        let (decoder, encoder, clock) = codec(
            config.system_id,
            config.component_id,
            config.signing.clone(),
        );
        Self {
            decoder,
            encoder,
            clock,
            config,
            ftp: FtpServer::new(),
            next_due: [f64::NEG_INFINITY; 6],
            snapshot: Snapshot::default(),
            text_id: 0,
            repeat_texts: Vec::new(),
            last_command: None,
            frames: Vec::new(),
            msgs: Vec::new(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        *self.decoder.stats()
    }

    /// The current telemetry rates.
    pub fn rates(&self) -> TelemetryRates {
        self.config.rates
    }

    /// The last signature timestamp used or accepted, for the host to persist (at least
    /// every [`crate::signing::PERSIST_INTERVAL_S`]); None without signing.
    pub fn signature_timestamp(&self) -> Option<u64> {
        self.clock.as_ref().map(SignatureClock::last)
    }

    /// One received UDP datagram: decode, authenticate, act, and append the encoded
    /// replies (one frame per element: one datagram each) to `out`.
    pub fn receive(
        &mut self,
        now_s: f64,
        datagram: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) {
        let mut frames = std::mem::take(&mut self.frames);
        self.decoder
            .push_datagram(datagram, now_s, self.clock.as_mut(), &mut frames);
        self.act(now_s, &mut frames, fsw, files, out);
        self.frames = frames;
    }

    /// Bytes from a stream transport (serial, TCP), where frames may span reads.
    pub fn receive_stream(
        &mut self,
        now_s: f64,
        bytes: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) {
        let mut frames = std::mem::take(&mut self.frames);
        self.decoder
            .push(bytes, now_s, self.clock.as_mut(), &mut frames);
        self.act(now_s, &mut frames, fsw, files, out);
        self.frames = frames;
    }

    fn act(
        &mut self,
        now_s: f64,
        frames: &mut Vec<Frame>,
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) {
        let mut msgs = std::mem::take(&mut self.msgs);
        for frame in frames.drain(..) {
            self.handle(now_s, &frame, fsw, files, &mut msgs);
        }
        for m in msgs.drain(..) {
            out.push(self.encode(now_s, &m));
        }
        self.msgs = msgs;
    }

    /// Telemetry for one cycle, encoded: STATUSTEXT for every event of the record (none
    /// is dropped, so call this every cycle), then the streams that are due.
    pub fn telemetry(&mut self, now_s: f64, rec: &CycleRecord, out: &mut Vec<Vec<u8>>) {
        let mut msgs = std::mem::take(&mut self.msgs);
        self.telemetry_messages(now_s, rec, &mut msgs);
        for m in msgs.drain(..) {
            out.push(self.encode(now_s, &m));
        }
        self.msgs = msgs;
    }

    /// Encode one message (signed when a key is set).
    pub fn encode(&mut self, now_s: f64, msg: &MavMessage) -> Vec<u8> {
        let bytes = self.encoder.encode(msg, self.clock.as_mut(), now_s);
        let s = self.decoder.stats_mut();
        s.frames_out = s.frames_out.saturating_add(1);
        s.bytes_out = s.bytes_out.saturating_add(bytes.len() as u64);
        bytes
    }

    fn text(&mut self, severity: MavSeverity, text: &str, out: &mut Vec<MavMessage>) {
        self.text_id = self.text_id.wrapping_add(1).max(1);
        out.extend(statustext(severity, text, self.text_id));
    }

    /// A text that may come every cycle: at most once per REPEAT_TEXT_S per `kind`.
    fn text_limited(
        &mut self,
        now_s: f64,
        kind: &str,
        severity: MavSeverity,
        text: &str,
        out: &mut Vec<MavMessage>,
    ) {
        match self.repeat_texts.iter_mut().find(|(k, _)| k == kind) {
            Some((_, t)) if now_s - *t < REPEAT_TEXT_S => return,
            Some((_, t)) => *t = now_s,
            None => {
                if self.repeat_texts.len() >= MAX_REPEAT_KINDS {
                    self.repeat_texts.remove(0);
                }
                self.repeat_texts.push((kind.to_string(), now_s));
            }
        }
        self.text(severity, text, out);
    }

    /// Telemetry for one cycle, as messages (see [`VehicleLink::telemetry`]).
    pub fn telemetry_messages(&mut self, now_s: f64, rec: &CycleRecord, out: &mut Vec<MavMessage>) {
        for e in &rec.events {
            self.event_text(now_s, e, rec, out);
        }
        self.snapshot = snapshot(rec);
        for (i, s) in STREAMS.into_iter().enumerate() {
            let hz = s.rate(&self.config.rates);
            if !(hz > 0.0 && hz.is_finite()) || now_s < self.next_due[i] {
                continue;
            }
            let period = 1.0 / hz;
            // Keep the cadence, but after a stall restart it rather than send a burst.
            self.next_due[i] = if now_s - self.next_due[i] > period {
                now_s + period
            } else {
                self.next_due[i] + period
            };
            self.stream_messages(s, out);
        }
    }

    fn event_text(&mut self, now_s: f64, e: &Event, rec: &CycleRecord, out: &mut Vec<MavMessage>) {
        use MavSeverity::*;
        match e {
            Event::Abort(r) => self.text(
                MAV_SEVERITY_EMERGENCY,
                &format!("ABORT {}: {r}", r.code()),
                out,
            ),
            Event::Mission(MissionEvent::StepStarted { index, kind }) => self.text(
                MAV_SEVERITY_INFO,
                &format!("step {index} started: {kind}"),
                out,
            ),
            Event::Mission(MissionEvent::Turn { at, depth_m }) => self.text(
                MAV_SEVERITY_INFO,
                &format!("yo turn at {at}: {depth_m:.1} m"),
                out,
            ),
            Event::Mission(MissionEvent::Complete) => {
                self.text(MAV_SEVERITY_NOTICE, "mission complete", out)
            }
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
                &format!("fault:{d}"),
                MAV_SEVERITY_ERROR,
                &format!("device fault: {d}"),
                out,
            ),
            Event::MissedDeadline(n) => self.text_limited(
                now_s,
                "deadline",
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

    fn stream_messages(&self, s: Stream, out: &mut Vec<MavMessage>) {
        let snap = &self.snapshot;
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
                for (name, value) in &snap.named {
                    out.push(MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                        time_boot_ms: ms,
                        value: *value,
                        name: chars(name),
                    }));
                }
            }
        }
    }

    fn for_us(&self, msg: &MavMessage) -> bool {
        let sys_ok = msg
            .target_system_id()
            .is_none_or(|t| t == 0 || t == self.config.system_id);
        let comp_ok = msg
            .target_component_id()
            .is_none_or(|c| c == 0 || c == self.config.component_id);
        sys_ok && comp_ok
    }

    /// Act on one received frame; replies go to `out` (as messages, not yet encoded).
    pub fn handle(
        &mut self,
        now_s: f64,
        frame: &Frame,
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) {
        if !self.for_us(&frame.message) {
            let s = self.decoder.stats_mut();
            s.not_for_us = s.not_for_us.saturating_add(1);
            return;
        }
        let signed = !self.decoder.signing() || frame.auth == Auth::Signed;
        let reads_ok = signed || self.config.allow_unsigned_reads;
        let sender = (
            frame.header.system_id.min(255) as u8,
            frame.header.component_id,
        );
        match &frame.message {
            // Only an authenticated ground station resets the link-loss timer: a forged
            // heartbeat must not stop the abort of a vehicle whose real link is gone.
            MavMessage::HEARTBEAT(hb) if hb.mavtype == MavType::MAV_TYPE_GCS => {
                if signed {
                    fsw.link_heartbeat();
                } else {
                    self.count_unsigned();
                }
            }
            MavMessage::PARAM_REQUEST_LIST(_) => {
                if !reads_ok {
                    return self.refuse_unsigned(now_s, "PARAM_REQUEST_LIST", out);
                }
                let n = SPECS.len();
                for (i, (spec, v)) in fsw.params().list().enumerate() {
                    out.push(mapping::param_value(spec, v, i, n));
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                if !reads_ok {
                    return self.refuse_unsigned(now_s, "PARAM_REQUEST_READ", out);
                }
                let n = SPECS.len();
                let found = if r.param_index >= 0 {
                    let i = r.param_index as usize;
                    SPECS.get(i).map(|s| (i, s))
                } else {
                    let name = text_of(&r.param_id);
                    SPECS.iter().enumerate().find(|(_, s)| s.name == name)
                };
                match found {
                    Some((i, spec)) => {
                        let v = fsw.params().get(spec.name).unwrap_or(spec.default);
                        out.push(mapping::param_value(spec, v, i, n));
                    }
                    None if r.param_index >= 0 => self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("no parameter with index {} (count {n})", r.param_index),
                        out,
                    ),
                    None => self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("no parameter named `{}`", text_of(&r.param_id)),
                        out,
                    ),
                }
            }
            MavMessage::PARAM_SET(p) => self.param_set(now_s, p, signed, fsw, out),
            MavMessage::COMMAND_LONG(c) => {
                let params = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command_message(
                    now_s,
                    sender,
                    c.command,
                    params,
                    c.confirmation,
                    signed,
                    fsw,
                    out,
                )
            }
            MavMessage::COMMAND_INT(c) => {
                let params = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command_message(now_s, sender, c.command, params, 0, signed, fsw, out)
            }
            // Deprecated since 2015, but pymavlink's `set_mode` still sends it.
            #[allow(deprecated)]
            MavMessage::SET_MODE(m) => {
                if !signed {
                    return self.refuse_unsigned(now_s, "SET_MODE", out);
                }
                let (result, reason) = self.set_mode(m.custom_mode, fsw);
                if let Some(r) = reason {
                    self.text(MavSeverity::MAV_SEVERITY_ERROR, &r, out);
                }
                out.push(command_ack(MavCmd::MAV_CMD_DO_SET_MODE, result, sender));
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => {
                self.ftp(now_s, f, sender, signed, reads_ok, fsw, files, out)
            }
            _ => {}
        }
    }

    fn count_unsigned(&mut self) {
        let s = self.decoder.stats_mut();
        s.unsigned_refused = s.unsigned_refused.saturating_add(1);
    }

    fn refuse_unsigned(&mut self, now_s: f64, what: &str, out: &mut Vec<MavMessage>) {
        self.count_unsigned();
        self.text_limited(
            now_s,
            "unsigned",
            MavSeverity::MAV_SEVERITY_ERROR,
            &format!("signing required: unsigned {what} refused"),
            out,
        );
    }

    fn param_set(
        &mut self,
        now_s: f64,
        p: &PARAM_SET_DATA,
        signed: bool,
        fsw: &mut FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        let name = text_of(&p.param_id);
        let Some((index, spec)) = SPECS.iter().enumerate().find(|(_, s)| s.name == name) else {
            if !signed {
                return self.refuse_unsigned(now_s, "PARAM_SET", out);
            }
            // No value to answer with: the reason alone (it names the parameter, which is
            // how a client tells it is the answer to its set).
            self.text(
                MavSeverity::MAV_SEVERITY_ERROR,
                &format!("no parameter named `{name}`"),
                out,
            );
            return;
        };
        let current = fsw.params().get(spec.name).unwrap_or(spec.default);
        if !signed {
            self.refuse_unsigned(now_s, "PARAM_SET", out);
        } else if p.param_value == current as f32 {
            // The value the GCS was shown, sent back: keep the exact f64 rather than the
            // f32 rounding of it.
        } else if let Err(e) = fsw.set_param(spec.name, value_from_wire(p.param_value)) {
            self.text(MavSeverity::MAV_SEVERITY_ERROR, &e.to_string(), out);
        }
        let now = fsw.params().get(spec.name).unwrap_or(current);
        out.push(mapping::param_value(spec, now, index, SPECS.len()));
    }

    #[allow(clippy::too_many_arguments)]
    fn command_message(
        &mut self,
        now_s: f64,
        sender: (u8, u8),
        cmd: MavCmd,
        params: [f32; 7],
        confirmation: u8,
        signed: bool,
        fsw: &mut FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        if !signed {
            self.refuse_unsigned(now_s, "COMMAND", out);
            out.push(command_ack(cmd, MavResult::MAV_RESULT_DENIED, sender));
            return;
        }
        if confirmation > 0
            && let Some((sys, comp, c, t, result)) = self.last_command
            && (sys, comp, c) == (sender.0 as u32, sender.1, cmd)
            && now_s - t < COMMAND_REPEAT_S
        {
            out.push(command_ack(cmd, result, sender));
            return;
        }
        let mut after = Vec::new();
        let (result, reason) = self.command(cmd, params, fsw, &mut after);
        if let Some(r) = reason {
            // The reason first, so a client has it when the ACK arrives.
            let sev = if result == MavResult::MAV_RESULT_UNSUPPORTED {
                MavSeverity::MAV_SEVERITY_WARNING
            } else {
                MavSeverity::MAV_SEVERITY_ERROR
            };
            self.text(sev, &r, out);
        }
        out.push(command_ack(cmd, result, sender));
        out.extend(after);
        self.last_command = Some((sender.0 as u32, sender.1, cmd, now_s, result));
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
                // A faster stream than the control loop cannot be honoured; 50 Hz caps it.
                *s.rate_mut(&mut self.config.rates) = hz.min(50.0);
                let i = STREAMS.iter().position(|x| *x == s).unwrap_or(0);
                self.next_due[i] = f64::NEG_INFINITY;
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
            let mode = GliderMode::from(fsw.mode().kind());
            return Some(vec![mapping::heartbeat(mode)]);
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
        if GliderMode::from(fsw.mode().kind()) == target {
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

    #[allow(clippy::too_many_arguments)]
    fn ftp(
        &mut self,
        now_s: f64,
        f: &FILE_TRANSFER_PROTOCOL_DATA,
        sender: (u8, u8),
        signed: bool,
        reads_ok: bool,
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) {
        let req = match FtpPayload::decode(&f.payload) {
            Ok(r) => r,
            Err(e) => {
                let bad = FtpPayload::request(
                    u16::from_le_bytes([f.payload[0], f.payload[1]]),
                    f.payload[2],
                    f.payload[3],
                    0,
                    &[],
                );
                out.push(ftp::nak(&bad, e, "").to_message(sender.0, sender.1));
                return;
            }
        };
        let allowed = if ftp::is_read_only(req.opcode) {
            reads_ok
        } else {
            signed
        };
        if !allowed {
            self.refuse_unsigned(now_s, "FTP write", out);
            let reply = ftp::nak(&req, ftp::FtpError::Fail, "signing required");
            out.push(reply.to_message(sender.0, sender.1));
            return;
        }
        let (reply, outcome) = self.ftp.handle(&req, files);
        let reply = match outcome {
            FtpOutcome::Done => reply,
            FtpOutcome::Upload { path, data } => {
                let result = self.accept_upload(&path, &data, fsw, files, out);
                self.ftp.finish_upload(result)
            }
        };
        if let Some(r) = reply {
            out.push(r.to_message(sender.0, sender.1));
        }
    }

    /// Validate and load an uploaded mission; the STATUSTEXT says what happened.
    fn accept_upload(
        &mut self,
        path: &str,
        data: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) -> Result<(), String> {
        debug_assert_eq!(path, ftp::MISSION_PATH);
        let result = mission_from_upload(data, fsw).and_then(|m| {
            let (name, steps) = (m.name.clone(), m.steps.len());
            fsw.load_mission(m)
                .map_err(|e| format!("mission refused: {e}"))?;
            Ok((name, steps))
        });
        match result {
            Ok((name, steps)) => {
                let saved = files.write(path, data);
                self.text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("mission {name} loaded ({steps} steps)"),
                    out,
                );
                if let Err(e) = saved {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("mission loaded but not saved: {e}"),
                        out,
                    );
                }
                Ok(())
            }
            Err(m) => {
                self.text(MavSeverity::MAV_SEVERITY_ERROR, &m, out);
                Err(m)
            }
        }
    }
}

/// Validate uploaded mission bytes against the flight software's vehicle and parameters:
/// UTF-8, at most [`ftp::MAX_UPLOAD`] bytes, then [`Mission::from_toml_str`]. The error is
/// the message shown to the operator.
pub fn mission_from_upload(data: &[u8], fsw: &FlightSoftware) -> Result<Mission, String> {
    if data.len() > ftp::MAX_UPLOAD {
        return Err(format!(
            "mission refused: larger than {} bytes",
            ftp::MAX_UPLOAD
        ));
    }
    let text =
        std::str::from_utf8(data).map_err(|e| format!("mission refused: not UTF-8 text ({e})"))?;
    Mission::from_toml_str(text, fsw.vehicle(), fsw.params().values())
        .map_err(|e| format!("mission refused: {e}"))
}

fn start(fsw: &mut FlightSoftware) -> (MavResult, Option<String>) {
    match fsw.start_mission() {
        Ok(()) => (MavResult::MAV_RESULT_ACCEPTED, None),
        Err(CommandError::NoMission) => (
            MavResult::MAV_RESULT_DENIED,
            Some(format!(
                "cannot start: no mission loaded (upload {})",
                ftp::MISSION_PATH
            )),
        ),
        Err(e @ CommandError::WrongMode(ModeKind::Mission)) => (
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

fn command_ack(command: MavCmd, result: MavResult, to: (u8, u8)) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: to.0,
        target_component: to.1,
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

fn snapshot(rec: &CycleRecord) -> Snapshot {
    const CM: f64 = 100.0;
    const CM3: f64 = 1e6;
    let mut named: Vec<(&'static str, f32)> = vec![
        (
            "MASS_CM",
            (rec.mass_position_m.unwrap_or(rec.mass_command_m) * CM) as f32,
        ),
        ("MASS_CMD", (rec.mass_command_m * CM) as f32),
        ("BLAD_CMD", (rec.bladder_command_m3 * CM3) as f32),
        ("DEPTH_M", rec.depth.depth_m as f32),
        ("STEP", rec.step.map_or(-1.0, |s| s as f32)),
        ("MISSED", rec.missed_deadlines as f32),
    ];
    if let Some(v) = rec.bladder_volume_m3 {
        named.push(("BLAD_CM3", (v * CM3) as f32));
    }
    if let Some(r) = &rec.reference {
        named.push(("PIT_REF", r.pitch_rad.to_degrees() as f32));
    }
    if rec.controller.is_some() {
        let t = &rec.terms;
        named.extend([
            ("CTL_P", (t.p_m * CM) as f32),
            ("CTL_I", (t.i_m * CM) as f32),
            ("CTL_D", (t.d_m * CM) as f32),
            ("CTL_FF", (t.ff_m * CM) as f32),
            ("CTL_DEM", (t.demand_m * CM) as f32),
        ]);
    }
    Snapshot {
        t_s: rec.t_s,
        mode: Some(rec.mode.into()),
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

/// Whether `param_id` names a parameter of the registry (for clients and tests).
pub fn is_parameter(name: &str) -> bool {
    Registry::spec(name).is_some()
}

/// The decoder, encoder and signature clock of one end of the link (vehicle or ground), from
/// its ids and signing set-up: both ends build them the same way.
pub(crate) fn codec(
    system_id: u8,
    component_id: u8,
    signing: Option<SigningSetup>,
) -> (Decoder, Encoder, Option<SignatureClock>) {
    let decoder = Decoder::new(signing.as_ref().map(|s| s.key.clone()));
    let encoder = Encoder::new(
        system_id,
        component_id,
        signing.as_ref().map(|s| (s.key.clone(), s.link_id)),
    );
    (decoder, encoder, signing.map(|s| s.clock))
}
