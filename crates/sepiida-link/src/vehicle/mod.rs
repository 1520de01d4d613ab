//! The onboard side: [`VehicleLink`] turns received frames into flight-software calls and
//! replies, cycle records into telemetry, and runs the bounded streams (parameter lists,
//! log and file downloads) at a bounded rate.
//!
//! The seams: `config` (rates, budget and set-up), `budget` (the receive path's frame
//! budget and its lanes), `telemetry` (streams and event texts), `commands`
//! (COMMAND_LONG/INT, SET_MODE), `params` (the parameter protocol), `files` (MAVLink FTP
//! and mission upload), `logs` (the LOG_* protocol), `missions` (the mission-item protocol, answered
//! and pointed at FTP), `streams` (the jobs that send more than one reply).

mod budget;
mod commands;
mod config;
mod files;
mod logs;
mod missions;
mod params;
mod streams;
mod telemetry;

pub use commands::autopilot_version;
pub use config::{LinkBudget, TelemetryRates, VehicleConfig};
pub use files::mission_from_upload;
pub use logs::{LOG_DATA_LEN, LogFile, log_files};

use crate::frame::{Auth, Decoder, Encoder, Frame, LinkStats, TimeRefusal, codec};
use crate::ftp::{FtpServer, VehicleFiles};
use crate::mapping::{self, GliderMode, statustext};
use crate::signing::{
    EPOCH_2015_UNIX_S, FUTURE_LIMIT_S, PERSIST_STEP_S, SYNC_AGREEMENT_S, SignatureClock,
    TICKS_PER_S, VerifyError,
};
use budget::Lanes;
pub(crate) use budget::TokenBucket;
use mavlink::Message;
use mavlink::dialects::common::*;
use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, FlightSoftware};
use streams::{Job, Streams};
use telemetry::TelemetryState;

/// Who sent a frame, by its MAVLink ids: replies are addressed to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Sender {
    /// System id.
    pub(crate) system: u8,
    /// Component id.
    pub(crate) component: u8,
}

impl Sender {
    fn of(frame: &Frame) -> Self {
        Self {
            system: frame.header.system_id.min(255) as u8,
            component: frame.header.component_id,
        }
    }
}

/// One request being handled: where it came from and what it may do.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Request<P> {
    /// Link time (s).
    pub(crate) now_s: f64,
    /// The host's name for the peer (its address): where streamed replies go.
    pub(crate) from: P,
    /// The sender's MAVLink ids.
    pub(crate) sender: Sender,
    /// Signed with our key, or no key is set: writes and commands allowed.
    pub(crate) signed: bool,
    /// Reads allowed (signed, or unsigned reads are allowed).
    pub(crate) reads_ok: bool,
}

/// What one datagram did, for the host's peer table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Received {
    /// Frames that passed every check.
    pub frames: usize,
    /// At least one was signed with our key (or no key is set and one was valid).
    pub signed: bool,
    /// A frame was signed with our key but refused for its time: the sender holds the key.
    pub key_holder: bool,
    /// Part of the datagram was dropped unread (the frame budget ran out).
    pub over_budget: bool,
}

/// Same text kinds are not repeated faster than this (s): a failing sensor reports a
/// fault every cycle, and 50 STATUSTEXT a second would drown the link.
const REPEAT_TEXT_S: f64 = 5.0;
/// A repeated COMMAND_LONG (confirmation > 0) within this time gets the first answer
/// again instead of running twice (its ACK was lost).
const COMMAND_REPEAT_S: f64 = 5.0;
/// Names of repeat-limited texts remembered (bounded: device names are few).
const MAX_REPEAT_KINDS: usize = 16;
/// A key holder whose frames are refused for their time gets a signed HEARTBEAT (the
/// vehicle's time) at most this often (s).
const TIME_REPLY_S: f64 = 1.0;

/// What a repeat-limited text is about: each kind is said at most once per
/// [`REPEAT_TEXT_S`], however often its cause comes (every cycle, every request).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RepeatKind {
    /// A device fault, per device.
    DeviceFault(sepiida_fsw::Device),
    /// Missed control deadlines.
    MissedDeadline,
    /// A key holder's frames refused for their signature time.
    SignatureTime,
    /// An unsigned request refused by a vehicle that requires signing.
    Unsigned,
    /// A command the vehicle does not support, per command.
    Unsupported(MavCmd),
    /// A mission clear, which the vehicle does not do over the link.
    MissionClear,
    /// A mission upload as items, which the vehicle takes as a file instead.
    MissionItems,
    /// A log erase, which the vehicle does not do over the link.
    LogErase,
}

/// A repeat-limited text kind and when it was last sent.
#[derive(Debug, Clone)]
struct RepeatText {
    kind: RepeatKind,
    sent_s: f64,
}

/// The answer given to the last command, for a repeat whose ACK was lost.
#[derive(Debug, Clone, Copy)]
struct LastCommand {
    sender: Sender,
    command: MavCmd,
    t_s: f64,
    result: MavResult,
}

/// The onboard link: flight software ↔ MAVLink. No sockets and no clock: the host passes
/// the time (`now_s`, the flight software's clock) and moves the bytes; `P` is the host's
/// name for a peer (its UDP address), so that replies go to the one that asked.
///
/// # Who gets what
///
/// Everything [`VehicleLink::receive_from`] returns answers the datagram it was given, and
/// goes to its sender only. Answers that take many frames (a parameter list, a log or file
/// download, a CRC) are streams: [`VehicleLink::poll`] sends them, to their requester only,
/// at most [`LinkBudget::stream_frames_per_s`] for all streams together; a repeated
/// request from the same peer restarts its stream instead of adding one, and at most four
/// run at once (a new one takes the place of the oldest, but an unsigned request never
/// takes a signed one's). Telemetry ([`VehicleLink::telemetry`]) is for every peer.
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
/// | MAV_CMD_SET_MESSAGE_INTERVAL      | stream rate (µs; −1 off, 0 default; at most 50 Hz) | not a stream: DENIED; HEARTBEAT off or below 0.2 Hz: DENIED |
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
/// Commands, PARAM_SET, SET_MODE, the mission-item writes and every FTP opcode that writes
/// need a valid signature; unsigned ones are answered as refused (DENIED, unchanged
/// PARAM_VALUE, FTP NAK, MISSION_ACK DENIED) plus a STATUSTEXT at most every 5 s, and
/// counted. Reads (PARAM_REQUEST_*, FTP list/read, LOG_*, MISSION_REQUEST_LIST) are
/// answered unsigned when [`VehicleConfig::allow_unsigned_reads`] (default), so a plain
/// viewer still sees the vehicle; without it unsigned frames get no answer at all. Only a
/// signed GCS HEARTBEAT resets the link-loss timer. Frames with a wrong signature, replayed,
/// too old or too far ahead are dropped before any handler. Everything the vehicle sends
/// is signed. The time rules are in [`crate::signing`].
pub struct VehicleLink<P = ()> {
    config: VehicleConfig,
    decoder: Decoder,
    encoder: Encoder,
    clock: Option<SignatureClock>,
    ftp: FtpServer,
    telemetry: TelemetryState,
    text_id: u16,
    repeat_texts: Vec<RepeatText>,
    last_command: Option<LastCommand>,
    frame_budget: Lanes<P>,
    streams: Streams<P>,
    persisted: Option<u64>,
    last_time_reply_s: f64,
    frames: Vec<Frame>,
    msgs: Vec<MavMessage>,
}

impl<P> std::fmt::Debug for VehicleLink<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VehicleLink")
            .field("system_id", &self.config.system_id)
            .field("signing", &self.config.signing.is_some())
            .field("stats", self.decoder.stats())
            .finish()
    }
}

impl VehicleLink<()> {
    /// A link with `config`, for a host with one peer (tests, a serial link).
    pub fn new(config: VehicleConfig) -> Self {
        Self::with_peers(config)
    }

    /// One received datagram from the only peer: see [`VehicleLink::receive_from`].
    pub fn receive(
        &mut self,
        now_s: f64,
        datagram: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) -> Received {
        self.receive_from(now_s, (), datagram, fsw, files, out)
    }
}

impl<P: Copy + PartialEq> VehicleLink<P> {
    /// A link with `config`, whose peers the host names with `P`.
    pub fn with_peers(config: VehicleConfig) -> Self {
        let (decoder, encoder, clock) = codec(
            config.system_id,
            config.component_id,
            config.signing.clone(),
        );
        let decoder = decoder.with_future_limit(Some(FUTURE_LIMIT_S));
        let b = config.budget;
        Self {
            decoder,
            encoder,
            clock,
            ftp: FtpServer::new(),
            telemetry: TelemetryState::new(config.rates),
            text_id: 0,
            repeat_texts: Vec::new(),
            last_command: None,
            frame_budget: Lanes::new(&b),
            streams: Streams::new(&b),
            persisted: None,
            last_time_reply_s: f64::NEG_INFINITY,
            frames: Vec::new(),
            msgs: Vec::new(),
            config,
        }
    }

    /// Give `peer` (the configured ground station) the frame budget's first lane, as if it
    /// held the key: a flood from other addresses cannot crowd out its frames. Without a key
    /// this is what keeps the operator's commands getting through.
    pub fn prefer(&mut self, peer: P) {
        self.frame_budget.preferred = Some(peer);
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        *self.decoder.stats()
    }

    /// The current telemetry rates.
    pub fn rates(&self) -> TelemetryRates {
        self.telemetry.rates
    }

    /// True when a key is set.
    pub fn signing(&self) -> bool {
        self.decoder.signing()
    }

    /// The last signature timestamp used or accepted; None without signing.
    pub fn signature_timestamp(&self) -> Option<u64> {
        self.clock.as_ref().map(SignatureClock::last)
    }

    /// The signature timestamp when it is due to be persisted: the first call, and then
    /// whenever it has moved [`PERSIST_STEP_S`] since the value last returned (a jump to a
    /// ground station's time is saved at once). The host calls this every cycle and saves
    /// what it returns; see [`crate::signing`] for why that makes a replay after a restart
    /// impossible.
    pub fn timestamp_to_persist(&mut self) -> Option<u64> {
        let last = self.signature_timestamp()?;
        let due = self
            .persisted
            .is_none_or(|p| last >= p.saturating_add(PERSIST_STEP_S * 100_000));
        if due {
            self.persisted = Some(last);
            return Some(last);
        }
        None
    }

    /// Streams (parameter lists, downloads, CRCs) in progress.
    pub fn active_streams(&self) -> usize {
        self.streams.len()
    }

    /// One received UDP datagram from peer `from`: decode (within the budget),
    /// authenticate, act, and append the encoded replies for `from` (one frame per
    /// element: one datagram each) to `out`. Replies that take many frames are started as
    /// streams for [`VehicleLink::poll`].
    pub fn receive_from(
        &mut self,
        now_s: f64,
        from: P,
        datagram: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) -> Received {
        let lane = self
            .frame_budget
            .lane(now_s, from, self.decoder.signing(), datagram);
        let allowed = self
            .config
            .budget
            .frames_per_datagram
            .min(self.frame_budget.bucket(lane).available());
        let mut frames = std::mem::take(&mut self.frames);
        frames.clear();
        let report = if allowed == 0 {
            let s = self.decoder.stats_mut();
            s.bytes_in = s.bytes_in.saturating_add(datagram.len() as u64);
            if !datagram.is_empty() {
                s.over_budget_datagrams = s.over_budget_datagrams.saturating_add(1);
                s.over_budget_bytes = s.over_budget_bytes.saturating_add(datagram.len() as u64);
            }
            crate::frame::DatagramReport {
                cut_bytes: datagram.len(),
                ..Default::default()
            }
        } else {
            self.decoder.push_datagram_bounded(
                datagram,
                now_s,
                self.clock.as_mut(),
                allowed,
                &mut frames,
            )
        };
        self.frame_budget.bucket(lane).take(report.candidates);
        if self.decoder.signing() && frames.iter().any(|f| f.auth == Auth::Signed) {
            self.frame_budget.key_holder(now_s, from);
        }
        let mut received = Received {
            frames: frames.len(),
            signed: frames
                .iter()
                .any(|f| !self.decoder.signing() || f.auth == Auth::Signed),
            key_holder: report.time_refused.is_some(),
            over_budget: report.cut_bytes > 0,
        };
        let mut msgs = std::mem::take(&mut self.msgs);
        for frame in frames.drain(..) {
            self.handle(now_s, from, &frame, fsw, files, &mut msgs);
        }
        if let Some(r) = report.time_refused {
            self.time_reply(now_s, r, fsw, &mut msgs);
        }
        for m in msgs.drain(..) {
            out.push(self.encode(now_s, &m));
        }
        self.msgs = msgs;
        self.frames = frames;
        received.signed &= received.frames > 0;
        received
    }

    /// Bytes from a stream transport (serial, TCP), where frames may span reads (no frame
    /// budget: a serial link's speed is its budget).
    pub fn receive_stream(
        &mut self,
        now_s: f64,
        from: P,
        bytes: &[u8],
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<Vec<u8>>,
    ) {
        let mut frames = std::mem::take(&mut self.frames);
        frames.clear();
        self.decoder
            .push(bytes, now_s, self.clock.as_mut(), &mut frames);
        let mut msgs = std::mem::take(&mut self.msgs);
        for frame in frames.drain(..) {
            self.handle(now_s, from, &frame, fsw, files, &mut msgs);
        }
        for m in msgs.drain(..) {
            out.push(self.encode(now_s, &m));
        }
        self.msgs = msgs;
        self.frames = frames;
    }

    /// Send what the streams have due at `now_s` (within their budget), each frame with the
    /// peer it goes to. Call it after every receive and every cycle.
    pub fn poll(
        &mut self,
        now_s: f64,
        fsw: &FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<(P, Vec<u8>)>,
    ) {
        let mut msgs = Vec::new();
        self.streams.run(now_s, fsw, files, &mut msgs);
        for (to, m) in msgs {
            let bytes = self.encode(now_s, &m);
            out.push((to, bytes));
        }
    }

    /// Telemetry for one cycle, encoded, for every peer: STATUSTEXT for every event of the
    /// record (none is dropped, so call this every cycle), then the streams that are due.
    /// `mode` is the flight software's after the step that made `rec`
    /// (`GliderMode::of(fsw.mode())`).
    pub fn telemetry(
        &mut self,
        now_s: f64,
        mode: GliderMode,
        rec: &CycleRecord,
        out: &mut Vec<Vec<u8>>,
    ) {
        let mut msgs = std::mem::take(&mut self.msgs);
        self.telemetry_messages(now_s, mode, rec, &mut msgs);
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
        kind: RepeatKind,
        severity: MavSeverity,
        text: &str,
        out: &mut Vec<MavMessage>,
    ) {
        match self.repeat_texts.iter_mut().find(|r| r.kind == kind) {
            Some(r) if now_s - r.sent_s < REPEAT_TEXT_S => return,
            Some(r) => r.sent_s = now_s,
            None => {
                if self.repeat_texts.len() >= MAX_REPEAT_KINDS {
                    self.repeat_texts.remove(0);
                }
                self.repeat_texts.push(RepeatText {
                    kind,
                    sent_s: now_s,
                });
            }
        }
        self.text(severity, text, out);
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
    fn handle(
        &mut self,
        now_s: f64,
        from: P,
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
        if !signed && !self.config.allow_unsigned_reads {
            // --signed-only: an unsigned frame gets no answer at all.
            self.count_unsigned();
            return;
        }
        let rq = Request {
            now_s,
            from,
            sender: Sender::of(frame),
            signed,
            reads_ok: signed || self.config.allow_unsigned_reads,
        };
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
            MavMessage::SYSTEM_TIME(t) => self.system_time(frame, t, now_s),
            MavMessage::PARAM_REQUEST_LIST(_) => self.param_list(&rq, out),
            MavMessage::PARAM_REQUEST_READ(r) => self.param_read(&rq, r, fsw, out),
            MavMessage::PARAM_SET(p) => self.param_set(&rq, p, fsw, out),
            MavMessage::COMMAND_LONG(c) => {
                let params = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command_message(&rq, c.command, params, c.confirmation, fsw, out)
            }
            MavMessage::COMMAND_INT(c) => {
                let params = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command_message(&rq, c.command, params, 0, fsw, out)
            }
            // Deprecated since 2015, but pymavlink's `set_mode` still sends it.
            #[allow(deprecated)]
            MavMessage::SET_MODE(m) => self.set_mode_message(&rq, m.custom_mode, fsw, out),
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => self.ftp(&rq, f, fsw, files, out),
            MavMessage::LOG_REQUEST_LIST(r) => self.log_list(&rq, r, files, out),
            MavMessage::LOG_REQUEST_DATA(r) => self.log_data(&rq, r, files, out),
            MavMessage::LOG_REQUEST_END(_) => self.log_end(&rq),
            MavMessage::LOG_ERASE(_) => self.log_erase(&rq, out),
            MavMessage::MISSION_REQUEST_LIST(r) => self.mission_request_list(&rq, r, out),
            MavMessage::MISSION_COUNT(c) => self.mission_write(&rq, c.mission_type, out),
            MavMessage::MISSION_ITEM_INT(i) => self.mission_write(&rq, i.mission_type, out),
            #[allow(deprecated)]
            MavMessage::MISSION_ITEM(i) => self.mission_write(&rq, i.mission_type, out),
            MavMessage::MISSION_CLEAR_ALL(c) => self.mission_clear(&rq, c.mission_type, out),
            MavMessage::MISSION_REQUEST_INT(r) => {
                self.mission_item_request(&rq, r.mission_type, out)
            }
            #[allow(deprecated)]
            MavMessage::MISSION_REQUEST(r) => self.mission_item_request(&rq, r.mission_type, out),
            _ => {}
        }
    }

    /// A signed SYSTEM_TIME beyond the future limit whose content agrees with its
    /// signature time: the clock sync of [`crate::signing`] rule 3.
    fn system_time(&mut self, frame: &Frame, t: &SYSTEM_TIME_DATA, now_s: f64) {
        if !frame.clock_sync || frame.auth != Auth::Signed {
            return;
        }
        let Some((_, ts)) = frame.signature else {
            return;
        };
        let unix_s = t.time_unix_usec as f64 / 1e6;
        let said = (unix_s - EPOCH_2015_UNIX_S as f64) * TICKS_PER_S;
        if (said - ts as f64).abs() <= (SYNC_AGREEMENT_S * 100_000) as f64
            && let Some(c) = self.clock.as_mut()
        {
            c.sync(ts, now_s);
        }
    }

    /// A key holder's frame refused for its time: tell it ours (a signed HEARTBEAT, at
    /// most once a second) and why (a STATUSTEXT, at most every 5 s).
    fn time_reply(
        &mut self,
        now_s: f64,
        r: TimeRefusal,
        fsw: &FlightSoftware,
        out: &mut Vec<MavMessage>,
    ) {
        if now_s - self.last_time_reply_s < TIME_REPLY_S {
            return;
        }
        self.last_time_reply_s = now_s;
        let Some(local) = self.clock.as_ref().map(|c| c.now(now_s)) else {
            return;
        };
        let dt_s = (r.timestamp as f64 - local as f64) / TICKS_PER_S;
        let why = match r.error {
            VerifyError::Future => format!(
                "signed frame refused: stamped {dt_s:.0} s ahead of the vehicle's clock \
                 (more than {FUTURE_LIMIT_S} s); check the ground station's clock, or sync \
                 with a signed SYSTEM_TIME"
            ),
            _ => format!(
                "signed frame refused as replayed or too old ({:.0} s behind the vehicle's \
                 clock); follow the vehicle's time and send again",
                -dt_s
            ),
        };
        out.push(mapping::heartbeat(GliderMode::of(fsw.mode())));
        self.text_limited(
            now_s,
            RepeatKind::SignatureTime,
            MavSeverity::MAV_SEVERITY_WARNING,
            &why,
            out,
        );
    }

    fn count_unsigned(&mut self) {
        let s = self.decoder.stats_mut();
        s.unsigned_refused = s.unsigned_refused.saturating_add(1);
    }

    fn refuse_unsigned(&mut self, now_s: f64, what: &str, out: &mut Vec<MavMessage>) {
        self.count_unsigned();
        self.text_limited(
            now_s,
            RepeatKind::Unsigned,
            MavSeverity::MAV_SEVERITY_ERROR,
            &format!("signing required: unsigned {what} refused"),
            out,
        );
    }

    /// Start a stream for the requester (see [`streams`]); false when it was refused
    /// because every slot holds a signed requester's stream and this one is unsigned.
    fn start_stream(&mut self, rq: &Request<P>, job: Job) -> bool {
        self.streams.start(rq.from, rq.sender, rq.signed, job)
    }
}

/// Whether `param_id` names a parameter of the registry (for clients and tests).
pub fn is_parameter(name: &str) -> bool {
    Registry::spec(name).is_some()
}
