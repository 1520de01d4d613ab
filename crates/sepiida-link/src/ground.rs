//! The ground side: [`GroundLink`] decodes what the vehicle sends into a [`VehicleView`],
//! and the exchanges ([`ParamList`], [`ParamGet`], [`ParamSet`], [`Command`], [`FtpList`],
//! [`FtpDownload`], [`FtpUpload`]) are request/response state machines with timeouts and
//! retries, driven by the time the caller passes in.
//!
//! The loop in `sepiida gcs` is the same for every exchange:
//!
//! ```text
//! loop {
//!     let now = clock();
//!     inbox.clear();
//!     while let Some(datagram) = socket.recv_timeout(20 ms) { ground.receive(now, &datagram, &mut inbox) }
//!     if let Some(hb) = ground.heartbeat_due(now) { send(ground.encode(now, &hb)) }
//!     out.clear();
//!     let done = exchange.step(now, &inbox, &mut out);
//!     for m in &out { send(ground.encode(now, m)) }
//!     if let Some(result) = done { break result }
//! }
//! ```

use crate::frame::{Decoder, Encoder, Frame, LinkStats};
use crate::ftp::{DirEntry, FtpError, FtpPayload, MAX_DATA, opcode};
use crate::mapping::{GliderMode, chars, text_of, value_from_wire};
use crate::signing::SignatureClock;
use crate::vehicle::SigningSetup;
use mavlink::dialects::common::*;
use std::collections::{BTreeMap, VecDeque};

/// Where the ground station is and whom it talks to.
#[derive(Debug, Clone)]
pub struct GroundConfig {
    /// Our system id (255, the usual GCS id).
    pub system_id: u8,
    /// Our component id (190, MAV_COMP_ID_MISSIONPLANNER).
    pub component_id: u8,
    /// The vehicle's system id.
    pub target_system: u8,
    /// The vehicle's component id.
    pub target_component: u8,
    /// Signing (the ground clock: [`SignatureClock::from_unix_s`]).
    pub signing: Option<SigningSetup>,
}

impl Default for GroundConfig {
    fn default() -> Self {
        Self {
            system_id: 255,
            component_id: 190,
            target_system: 1,
            target_component: 1,
            signing: None,
        }
    }
}

/// Whom an exchange addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    /// System id.
    pub system: u8,
    /// Component id.
    pub component: u8,
}

/// A STATUSTEXT, reassembled from its chunks.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusText {
    /// Severity.
    pub severity: MavSeverity,
    /// The text.
    pub text: String,
    /// When it was received (s, caller's clock).
    pub t_s: f64,
}

/// What one receive call brought.
#[derive(Debug, Default)]
pub struct Inbox {
    /// Every frame from the vehicle (others are dropped).
    pub frames: Vec<Frame>,
    /// Complete STATUSTEXTs.
    pub texts: Vec<StatusText>,
}

impl Inbox {
    /// Empty it for the next round.
    pub fn clear(&mut self) {
        self.frames.clear();
        self.texts.clear();
    }

    /// The newest text at least as severe as `severity` (the vehicle's reason for a refusal
    /// comes as such a text just before the refusal itself).
    pub fn latest_text_at_least(&self, severity: MavSeverity) -> Option<&str> {
        self.texts
            .iter()
            .rev()
            .find(|t| (t.severity as u8) <= severity as u8)
            .map(|t| t.text.as_str())
    }
}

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
    /// NAMED_VALUE_FLOAT values by name (at most 32 names).
    pub named: BTreeMap<String, f32>,
    /// The last 64 STATUSTEXTs.
    pub texts: VecDeque<StatusText>,
}

impl VehicleView {
    /// Movable-mass position (cm).
    pub fn mass_cm(&self) -> Option<f32> {
        self.named.get("MASS_CM").copied()
    }

    /// Bladder volume (cm³), the pump's report or else the command.
    pub fn bladder_cm3(&self) -> Option<f32> {
        self.named
            .get("BLAD_CM3")
            .or_else(|| self.named.get("BLAD_CMD"))
            .copied()
    }

    fn update(&mut self, now_s: f64, m: &MavMessage) {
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
                let name = text_of(&n.name);
                if self.named.len() < 32 || self.named.contains_key(&name) {
                    self.named.insert(name, n.value);
                }
            }
            _ => {}
        }
    }
}

/// Partial long STATUSTEXTs kept at once, and how long one may wait for its next chunk.
const MAX_PARTIAL_TEXTS: usize = 4;
const PARTIAL_TEXT_S: f64 = 2.0;

/// The ground station's end of the link.
pub struct GroundLink {
    config: GroundConfig,
    decoder: Decoder,
    encoder: Encoder,
    clock: Option<SignatureClock>,
    view: VehicleView,
    // Chunks are kept as raw bytes and decoded once whole: a 50-byte chunk boundary may
    // fall inside a multi-byte character.
    partial: Vec<(u16, MavSeverity, Vec<u8>, f64, u8)>,
    heartbeat_due_s: f64,
}

impl std::fmt::Debug for GroundLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GroundLink")
            .field("target_system", &self.config.target_system)
            .field("signing", &self.config.signing.is_some())
            .finish()
    }
}

impl GroundLink {
    /// A ground link with `config`.
    pub fn new(config: GroundConfig) -> Self {
        let (decoder, encoder, clock) = crate::vehicle::codec(
            config.system_id,
            config.component_id,
            config.signing.clone(),
        );
        Self {
            decoder,
            encoder,
            clock,
            config,
            view: VehicleView::default(),
            partial: Vec::new(),
            heartbeat_due_s: f64::NEG_INFINITY,
        }
    }

    /// Whom exchanges address.
    pub fn target(&self) -> Target {
        Target {
            system: self.config.target_system,
            component: self.config.target_component,
        }
    }

    /// What the vehicle last said.
    pub fn view(&self) -> &VehicleView {
        &self.view
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        *self.decoder.stats()
    }

    /// One datagram from the vehicle: frames from our target go to `inbox` (and update the
    /// view), complete STATUSTEXTs to `inbox.texts`.
    pub fn receive(&mut self, now_s: f64, datagram: &[u8], inbox: &mut Inbox) {
        let start = inbox.frames.len();
        self.decoder
            .push_datagram(datagram, now_s, self.clock.as_mut(), &mut inbox.frames);
        let target = self.config.target_system as u32;
        let mut i = start;
        while i < inbox.frames.len() {
            if inbox.frames[i].header.system_id != target {
                inbox.frames.swap_remove(i);
                continue;
            }
            let m = inbox.frames[i].message.clone();
            self.view.update(now_s, &m);
            if let MavMessage::STATUSTEXT(s) = &m {
                self.statustext(now_s, s, &mut inbox.texts);
            }
            i += 1;
        }
        self.flush_partial(now_s, false, &mut inbox.texts);
    }

    fn statustext(&mut self, now_s: f64, s: &STATUSTEXT_DATA, texts: &mut Vec<StatusText>) {
        let raw: &[u8] = &s.text[..];
        let chunk = &raw[..raw.iter().position(|&b| b == 0).unwrap_or(raw.len())];
        let last_chunk = chunk.len() < raw.len();
        if s.id == 0 {
            return self.push_text(texts, s.severity, text_of(&s.text), now_s);
        }
        let pos = self.partial.iter().position(|p| p.0 == s.id);
        let pos = match pos {
            Some(p) => p,
            None => {
                if self.partial.len() >= MAX_PARTIAL_TEXTS {
                    self.flush_partial(now_s, true, texts);
                }
                self.partial.push((s.id, s.severity, Vec::new(), now_s, 0));
                self.partial.len() - 1
            }
        };
        let p = &mut self.partial[pos];
        if s.chunk_seq == p.4 {
            p.2.extend_from_slice(chunk);
            p.4 = p.4.saturating_add(1);
            p.3 = now_s;
        }
        if last_chunk || p.2.len() >= crate::mapping::MAX_STATUSTEXT_LEN {
            let (_, sev, text, _, _) = self.partial.remove(pos);
            self.push_text(
                texts,
                sev,
                String::from_utf8_lossy(&text).into_owned(),
                now_s,
            );
        }
    }

    fn flush_partial(&mut self, now_s: f64, oldest: bool, texts: &mut Vec<StatusText>) {
        let mut i = 0;
        while i < self.partial.len() {
            if oldest && i == 0 || now_s - self.partial[i].3 > PARTIAL_TEXT_S {
                let (_, sev, text, _, _) = self.partial.remove(i);
                self.push_text(
                    texts,
                    sev,
                    String::from_utf8_lossy(&text).into_owned(),
                    now_s,
                );
                if oldest {
                    return;
                }
            } else {
                i += 1;
            }
        }
    }

    fn push_text(
        &mut self,
        texts: &mut Vec<StatusText>,
        severity: MavSeverity,
        text: String,
        t_s: f64,
    ) {
        let st = StatusText {
            severity,
            text,
            t_s,
        };
        if self.view.texts.len() >= 64 {
            self.view.texts.pop_front();
        }
        self.view.texts.push_back(st.clone());
        texts.push(st);
    }

    /// Our HEARTBEAT (MAV_TYPE_GCS) once a second; the vehicle's link-loss abort counts on
    /// it.
    pub fn heartbeat_due(&mut self, now_s: f64) -> Option<MavMessage> {
        if now_s < self.heartbeat_due_s {
            return None;
        }
        self.heartbeat_due_s = now_s + 1.0;
        Some(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }))
    }

    /// Encode one message (signed when a key is set).
    pub fn encode(&mut self, now_s: f64, msg: &MavMessage) -> Vec<u8> {
        self.encoder.encode(msg, self.clock.as_mut(), now_s)
    }

    /// The signature clock's last timestamp (None without signing).
    pub fn signature_timestamp(&self) -> Option<u64> {
        self.clock.as_ref().map(SignatureClock::last)
    }
}

/// How the vehicle said no, for code to act on (`reason` is for people).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// COMMAND_ACK with this result; `explained` when a STATUSTEXT also said why.
    Command {
        /// The ACK's result.
        result: MavResult,
        /// The vehicle said why.
        explained: bool,
    },
    /// An FTP NAK with this code.
    Ftp(FtpError),
    /// A STATUSTEXT about the request said no (parameter reads).
    Said,
    /// The answer is larger than this side accepts.
    TooLarge,
}

/// Why an exchange failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GcsError {
    /// No answer after every retry.
    #[error("the vehicle did not answer {what} ({attempts} tries, {timeout_s} s each)")]
    NoAnswer {
        /// What was asked.
        what: String,
        /// Tries made.
        attempts: u32,
        /// Wait per try (s).
        timeout_s: f64,
    },
    /// The vehicle refused, with its reason when it gave one.
    #[error("{what} refused: {reason}")]
    Refused {
        /// What was asked.
        what: String,
        /// How it said no.
        refusal: Refusal,
        /// The vehicle's reason.
        reason: String,
    },
    /// A parameter set was refused; the value stayed.
    #[error("{name} not set: {reason}")]
    ParamRefused {
        /// The parameter.
        name: String,
        /// The value it kept, when the vehicle said.
        current: Option<f64>,
        /// The vehicle's reason.
        reason: String,
    },
    /// An answer that makes no sense.
    #[error("protocol error: {0}")]
    Protocol(String),
}

/// How long to wait for an answer and how often to ask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Retry {
    /// Wait per try (s).
    pub timeout_s: f64,
    /// Tries before giving up.
    pub attempts: u32,
}

impl Default for Retry {
    /// 1 s × 5: a UDP link on the water either answers in well under a second or is gone.
    fn default() -> Self {
        Self {
            timeout_s: 1.0,
            attempts: 5,
        }
    }
}

/// A request/response state machine. Call `step` in a loop with the messages received
/// since the last call; it puts what to send in `out` and returns the result when done.
pub trait Exchange {
    /// What a successful exchange gives.
    type Output;
    /// Advance to `now_s`.
    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Self::Output, GcsError>>;
}

/// Send-and-wait bookkeeping shared by the exchanges.
#[derive(Debug, Clone)]
struct Attempts {
    retry: Retry,
    sent_s: Option<f64>,
    tries: u32,
}

enum Due {
    Send,
    Wait,
    GiveUp,
}

impl Attempts {
    fn new(retry: Retry) -> Self {
        Self {
            retry,
            sent_s: None,
            tries: 0,
        }
    }

    fn due(&mut self, now_s: f64) -> Due {
        match self.sent_s {
            Some(t) if now_s - t < self.retry.timeout_s => Due::Wait,
            _ if self.tries >= self.retry.attempts.max(1) => Due::GiveUp,
            _ => {
                self.sent_s = Some(now_s);
                self.tries += 1;
                Due::Send
            }
        }
    }

    /// An answer came: the next request starts a fresh count.
    fn progress(&mut self) {
        self.sent_s = None;
        self.tries = 0;
    }

    fn no_answer(&self, what: impl Into<String>) -> GcsError {
        GcsError::NoAnswer {
            what: what.into(),
            attempts: self.tries,
            timeout_s: self.retry.timeout_s,
        }
    }
}

/// One parameter as listed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamEntry {
    /// Name.
    pub name: String,
    /// Value (as sent: f32 widened to the shortest matching decimal).
    pub value: f64,
    /// Index in the vehicle's list.
    pub index: u16,
    /// MAVLink type.
    pub param_type: MavParamType,
}

fn entry(p: &PARAM_VALUE_DATA) -> ParamEntry {
    ParamEntry {
        name: text_of(&p.param_id),
        value: value_from_wire(p.param_value),
        index: p.param_index,
        param_type: p.param_type,
    }
}

/// PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index for whatever did not arrive.
#[derive(Debug, Clone)]
pub struct ParamList {
    target: Target,
    attempts: Attempts,
    got: Vec<Option<ParamEntry>>,
}

impl ParamList {
    /// List every parameter of `target`.
    pub fn new(target: Target, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            got: Vec::new(),
        }
    }
}

/// Largest parameter count believed (a corrupt count must not allocate without bound).
const MAX_PARAMS: usize = 4096;

impl Exchange for ParamList {
    type Output = Vec<ParamEntry>;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<ParamEntry>, GcsError>> {
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message {
                let n = (p.param_count as usize).min(MAX_PARAMS);
                if self.got.len() != n {
                    self.got.resize(n, None);
                }
                if let Some(slot) = self.got.get_mut(p.param_index as usize) {
                    if slot.is_none() {
                        self.attempts.progress();
                    }
                    *slot = Some(entry(p));
                }
            }
        }
        if !self.got.is_empty() && self.got.iter().all(Option::is_some) {
            return Some(Ok(self.got.iter().flatten().cloned().collect()));
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer("the parameter list"))),
            Due::Send if self.got.is_empty() => {
                out.push(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                    target_system: self.target.system,
                    target_component: self.target.component,
                }));
                None
            }
            Due::Send => {
                // Ask for up to 16 of the missing ones at a time.
                for i in self
                    .got
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_none())
                    .map(|(i, _)| i)
                    .take(16)
                {
                    out.push(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                        param_index: i as i16,
                        target_system: self.target.system,
                        target_component: self.target.component,
                        param_id: chars(""),
                    }));
                }
                None
            }
        }
    }
}

/// True when `text` is the vehicle's reason about parameter `name` (every parameter
/// refusal names it in backquotes).
fn about_param(t: &StatusText, name: &str) -> bool {
    (t.severity as u8) <= MavSeverity::MAV_SEVERITY_WARNING as u8
        && t.text.contains(&format!("`{name}`"))
}

/// PARAM_REQUEST_READ by name or index.
#[derive(Debug, Clone)]
pub struct ParamGet {
    target: Target,
    attempts: Attempts,
    name: Option<String>,
    index: i16,
}

impl ParamGet {
    /// Read parameter `name`.
    pub fn by_name(target: Target, name: &str, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: Some(name.to_string()),
            index: -1,
        }
    }

    /// Read the parameter at `index`.
    pub fn by_index(target: Target, index: u16, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: None,
            index: index.min(i16::MAX as u16) as i16,
        }
    }
}

impl Exchange for ParamGet {
    type Output = ParamEntry;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<ParamEntry, GcsError>> {
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message {
                let e = entry(p);
                let matches = match &self.name {
                    Some(n) => e.name == *n,
                    None => e.index as i16 == self.index,
                };
                if matches {
                    return Some(Ok(e));
                }
            }
        }
        let what = match &self.name {
            Some(n) => n.clone(),
            None => format!("parameter #{}", self.index),
        };
        if let Some(t) = inbox.texts.iter().find(|t| match &self.name {
            Some(n) => about_param(t, n),
            None => t.text.contains(&format!("index {}", self.index)),
        }) {
            return Some(Err(GcsError::Refused {
                what,
                refusal: Refusal::Said,
                reason: t.text.clone(),
            }));
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer(what))),
            Due::Send => {
                out.push(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    param_index: self.index,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    param_id: chars(self.name.as_deref().unwrap_or("")),
                }));
                None
            }
        }
    }
}

/// PARAM_SET, answered by PARAM_VALUE: the new value when accepted, the unchanged one
/// plus a STATUSTEXT reason when refused.
#[derive(Debug, Clone)]
pub struct ParamSet {
    target: Target,
    attempts: Attempts,
    name: String,
    value: f32,
    reason: Option<String>,
}

impl ParamSet {
    /// Set `name` to `value`.
    pub fn new(target: Target, name: &str, value: f64, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: name.to_string(),
            value: value as f32,
            reason: None,
        }
    }
}

impl Exchange for ParamSet {
    type Output = f64;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<f64, GcsError>> {
        if let Some(t) = inbox.texts.iter().find(|t| about_param(t, &self.name)) {
            self.reason = Some(t.text.clone());
        }
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message
                && text_of(&p.param_id) == self.name
            {
                let v = value_from_wire(p.param_value);
                if p.param_value == self.value && self.reason.is_none() {
                    return Some(Ok(v));
                }
                return Some(Err(GcsError::ParamRefused {
                    name: self.name.clone(),
                    current: Some(v),
                    reason: self
                        .reason
                        .clone()
                        .unwrap_or_else(|| format!("the vehicle kept {v}")),
                }));
            }
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            // A reason without a value: the parameter does not exist there.
            _ if self.reason.is_some() => Some(Err(GcsError::ParamRefused {
                name: self.name.clone(),
                current: None,
                reason: self.reason.clone().unwrap_or_default(),
            })),
            Due::GiveUp => Some(Err(self
                .attempts
                .no_answer(format!("setting {}", self.name)))),
            Due::Send => {
                let param_type = match crate::vehicle::is_parameter(&self.name) {
                    true => sepiida_fsw::params::Registry::spec(&self.name)
                        .map_or(MavParamType::MAV_PARAM_TYPE_REAL32, |s| {
                            crate::mapping::param_type(s.kind)
                        }),
                    false => MavParamType::MAV_PARAM_TYPE_REAL32,
                };
                out.push(MavMessage::PARAM_SET(PARAM_SET_DATA {
                    param_value: self.value,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    param_id: chars(&self.name),
                    param_type,
                }));
                None
            }
        }
    }
}

/// COMMAND_LONG until its COMMAND_ACK (confirmation counts the retries).
#[derive(Debug, Clone)]
pub struct Command {
    target: Target,
    attempts: Attempts,
    command: MavCmd,
    params: [f32; 7],
    reason: Option<String>,
}

impl Command {
    /// Any command.
    pub fn new(target: Target, command: MavCmd, params: [f32; 7], retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            command,
            params,
            reason: None,
        }
    }

    /// Start the loaded mission (MAV_CMD_MISSION_START).
    pub fn start_mission(target: Target, retry: Retry) -> Self {
        Self::new(target, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], retry)
    }

    /// Stop the mission and hold (MAV_CMD_DO_PAUSE_CONTINUE, param1 = 0).
    pub fn stop_mission(target: Target, retry: Retry) -> Self {
        Self::new(target, MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, [0.0; 7], retry)
    }

    /// Abort: recovery to the surface (MAV_CMD_DO_FLIGHTTERMINATION, param1 = 1).
    pub fn abort(target: Target, retry: Retry) -> Self {
        let mut p = [0.0; 7];
        p[0] = 1.0;
        Self::new(target, MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, p, retry)
    }

    /// Set the mode (MAV_CMD_DO_SET_MODE with custom mode).
    pub fn set_mode(target: Target, mode: GliderMode, retry: Retry) -> Self {
        let mut p = [0.0; 7];
        p[0] = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
        p[1] = mode.custom_mode() as f32;
        Self::new(target, MavCmd::MAV_CMD_DO_SET_MODE, p, retry)
    }
}

impl Exchange for Command {
    type Output = ();

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<(), GcsError>> {
        if let Some(t) = inbox.latest_text_at_least(MavSeverity::MAV_SEVERITY_WARNING) {
            self.reason = Some(t.to_string());
        }
        for f in &inbox.frames {
            if let MavMessage::COMMAND_ACK(a) = &f.message
                && a.command == self.command
            {
                return match a.result {
                    MavResult::MAV_RESULT_ACCEPTED => Some(Ok(())),
                    MavResult::MAV_RESULT_IN_PROGRESS => {
                        self.attempts.progress();
                        self.attempts.sent_s = Some(now_s);
                        None
                    }
                    r => Some(Err(GcsError::Refused {
                        what: format!("{:?}", self.command),
                        refusal: Refusal::Command {
                            result: r,
                            explained: self.reason.is_some(),
                        },
                        reason: match &self.reason {
                            Some(t) => format!("{r:?}: {t}"),
                            None => format!("{r:?}"),
                        },
                    })),
                };
            }
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer(format!("{:?}", self.command)))),
            Due::Send => {
                let p = self.params;
                out.push(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                    param1: p[0],
                    param2: p[1],
                    param3: p[2],
                    param4: p[3],
                    param5: p[4],
                    param6: p[5],
                    param7: p[6],
                    command: self.command,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    confirmation: (self.attempts.tries - 1).min(255) as u8,
                }));
                None
            }
        }
    }
}

/// One FTP request at a time: resent with the same sequence number until its answer.
#[derive(Debug, Clone)]
struct FtpChannel {
    target: Target,
    attempts: Attempts,
    seq: u16,
    request: Option<FtpPayload>,
}

/// The answer to the outstanding FTP request.
enum FtpReply {
    Ack(FtpPayload),
    Nak(FtpError, String),
}

impl FtpChannel {
    fn new(target: Target, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            seq: 0,
            request: None,
        }
    }

    fn ask(&mut self, session: u8, op: u8, offset: u32, data: &[u8]) {
        self.seq = self.seq.wrapping_add(2);
        self.request = Some(FtpPayload::request(self.seq, session, op, offset, data));
        self.attempts.progress();
    }

    /// A read of `size` bytes: the request's size field says how many, with no data.
    fn ask_read(&mut self, session: u8, offset: u32, size: usize) {
        self.ask(
            session,
            opcode::READ_FILE,
            offset,
            &vec![0u8; size.min(MAX_DATA)],
        );
    }

    fn poll(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Result<Option<FtpReply>, GcsError> {
        let Some(req) = &self.request else {
            return Ok(None);
        };
        for f in &inbox.frames {
            if let MavMessage::FILE_TRANSFER_PROTOCOL(m) = &f.message
                && let Ok(p) = FtpPayload::decode(&m.payload)
                && p.seq == req.seq.wrapping_add(1)
                && p.req_opcode == req.opcode
            {
                self.request = None;
                return Ok(Some(match p.opcode {
                    opcode::ACK => FtpReply::Ack(p),
                    _ => {
                        let code = p
                            .data
                            .first()
                            .and_then(|&c| FtpError::from_code(c))
                            .unwrap_or(FtpError::Fail);
                        let text =
                            String::from_utf8_lossy(p.data.get(1..).unwrap_or(&[])).into_owned();
                        FtpReply::Nak(code, text)
                    }
                }));
            }
        }
        match self.attempts.due(now_s) {
            Due::Wait => Ok(None),
            Due::GiveUp => Err(self
                .attempts
                .no_answer(format!("FTP {}", op_name(req.opcode)))),
            Due::Send => {
                out.push(req.to_message(self.target.system, self.target.component));
                Ok(None)
            }
        }
    }
}

fn op_name(op: u8) -> &'static str {
    match op {
        opcode::LIST_DIRECTORY => "ListDirectory",
        opcode::OPEN_FILE_RO => "OpenFileRO",
        opcode::READ_FILE => "ReadFile",
        opcode::CREATE_FILE => "CreateFile",
        opcode::WRITE_FILE => "WriteFile",
        opcode::TERMINATE_SESSION => "TerminateSession",
        opcode::RESET_SESSIONS => "ResetSessions",
        _ => "request",
    }
}

fn nak_error(what: &str, code: FtpError, text: String) -> GcsError {
    GcsError::Refused {
        what: what.to_string(),
        refusal: Refusal::Ftp(code),
        reason: if text.is_empty() {
            format!("{code:?}")
        } else {
            text
        },
    }
}

/// FTP ListDirectory until EOF.
#[derive(Debug, Clone)]
pub struct FtpList {
    ch: FtpChannel,
    dir: String,
    entries: Vec<DirEntry>,
    started: bool,
}

impl FtpList {
    /// List `dir` (e.g. `/logs`).
    pub fn new(target: Target, dir: &str, retry: Retry) -> Self {
        Self {
            ch: FtpChannel::new(target, retry),
            dir: dir.to_string(),
            entries: Vec::new(),
            started: false,
        }
    }
}

/// Entries seen in one listing before we stop believing it (bounded memory).
const MAX_ENTRIES: usize = 10_000;

impl Exchange for FtpList {
    type Output = Vec<DirEntry>;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<DirEntry>, GcsError>> {
        if !self.started {
            self.started = true;
            self.ch
                .ask(0, opcode::LIST_DIRECTORY, 0, self.dir.as_bytes());
        }
        let reply = match self.ch.poll(now_s, inbox, out) {
            Err(e) => return Some(Err(e)),
            Ok(None) => return None,
            Ok(Some(r)) => r,
        };
        match reply {
            FtpReply::Nak(FtpError::Eof, _) => Some(Ok(std::mem::take(&mut self.entries))),
            FtpReply::Nak(code, text) => {
                Some(Err(nak_error(&format!("listing {}", self.dir), code, text)))
            }
            FtpReply::Ack(p) => {
                let mut n = 0u32;
                for item in p.data.split(|&b| b == 0).filter(|i| !i.is_empty()) {
                    n += 1;
                    let s = String::from_utf8_lossy(item);
                    let (kind, rest) = s.split_at(1);
                    match kind {
                        "F" => {
                            let (name, size) = rest.split_once('\t').unwrap_or((rest, "0"));
                            self.entries.push(DirEntry {
                                name: name.into(),
                                size: size.trim().parse().unwrap_or(0),
                                is_dir: false,
                            });
                        }
                        "D" => self.entries.push(DirEntry {
                            name: rest.into(),
                            size: 0,
                            is_dir: true,
                        }),
                        _ => {}
                    }
                }
                if n == 0 || self.entries.len() > MAX_ENTRIES {
                    return Some(Ok(std::mem::take(&mut self.entries)));
                }
                let next = p.offset.saturating_add(n);
                self.ch
                    .ask(0, opcode::LIST_DIRECTORY, next, self.dir.as_bytes());
                self.ch.poll(now_s, &Inbox::default(), out).err().map(Err)
            }
        }
    }
}

/// Download a file: OpenFileRO, ReadFile at each offset, TerminateSession. Start from the
/// bytes already held to resume a download that lost its link.
#[derive(Debug, Clone)]
pub struct FtpDownload {
    ch: FtpChannel,
    path: String,
    data: Vec<u8>,
    size: Option<u64>,
    session: u8,
    state: DownloadState,
    max_size: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum DownloadState {
    Start,
    Opening,
    Reading,
    Closing,
}

impl FtpDownload {
    /// Download `path` from the start.
    pub fn new(target: Target, path: &str, retry: Retry) -> Self {
        Self::resume(target, path, Vec::new(), retry)
    }

    /// Continue a download of `path` that has `have` already.
    pub fn resume(target: Target, path: &str, have: Vec<u8>, retry: Retry) -> Self {
        Self {
            ch: FtpChannel::new(target, retry),
            path: path.to_string(),
            data: have,
            size: None,
            session: 0,
            state: DownloadState::Start,
            max_size: 4 << 30,
        }
    }

    /// Refuse files larger than `bytes` (default 4 GiB).
    pub fn max_size(mut self, bytes: u64) -> Self {
        self.max_size = bytes;
        self
    }

    /// The bytes received so far: after a failure, resume with them.
    pub fn received(&self) -> &[u8] {
        &self.data
    }

    /// The file size the vehicle announced.
    pub fn size(&self) -> Option<u64> {
        self.size
    }

    fn read_next(&mut self) {
        let off = self.data.len().min(u32::MAX as usize) as u32;
        self.ch.ask_read(self.session, off, MAX_DATA);
    }
}

impl Exchange for FtpDownload {
    type Output = Vec<u8>;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<u8>, GcsError>> {
        if self.state == DownloadState::Start {
            self.state = DownloadState::Opening;
            self.ch
                .ask(0, opcode::OPEN_FILE_RO, 0, self.path.as_bytes());
        }
        let reply = match self.ch.poll(now_s, inbox, out) {
            Err(e) => return Some(Err(e)),
            Ok(None) => return None,
            Ok(Some(r)) => r,
        };
        let what = format!("download of {}", self.path);
        match (self.state, reply) {
            (DownloadState::Opening, FtpReply::Ack(p)) => {
                let size = p
                    .data
                    .get(..4)
                    .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
                if size > self.max_size {
                    return Some(Err(GcsError::Refused {
                        what,
                        refusal: Refusal::TooLarge,
                        reason: format!("{size} bytes is more than the {} allowed", self.max_size),
                    }));
                }
                if (self.data.len() as u64) > size {
                    // The file is shorter than what we hold: not the same file any more.
                    self.data.clear();
                }
                self.size = Some(size);
                self.session = p.session;
                self.state = DownloadState::Reading;
                self.read_next();
            }
            (DownloadState::Reading, FtpReply::Ack(p)) => {
                if p.offset as usize == self.data.len() {
                    self.data.extend_from_slice(&p.data);
                }
                if p.data.is_empty() || self.data.len() as u64 >= self.size.unwrap_or(0) {
                    self.state = DownloadState::Closing;
                    self.ch.ask(self.session, opcode::TERMINATE_SESSION, 0, &[]);
                } else {
                    self.read_next();
                }
            }
            (DownloadState::Reading, FtpReply::Nak(FtpError::Eof, _)) => {
                self.state = DownloadState::Closing;
                self.ch.ask(self.session, opcode::TERMINATE_SESSION, 0, &[]);
            }
            // A lost session (the vehicle restarted) or a lost close: what we have is what
            // was asked for once the size is reached.
            (DownloadState::Closing, _) => return Some(Ok(std::mem::take(&mut self.data))),
            (_, FtpReply::Nak(code, text)) => return Some(Err(nak_error(&what, code, text))),
            (_, FtpReply::Ack(_)) => {
                return Some(Err(GcsError::Protocol(format!(
                    "unexpected ACK during {what}"
                ))));
            }
        }
        self.ch.poll(now_s, &Inbox::default(), out).err().map(Err)
    }
}

/// Upload a file: CreateFile, WriteFile chunks, TerminateSession (where the vehicle
/// validates a mission and answers NAK with the reason if it refuses it).
#[derive(Debug, Clone)]
pub struct FtpUpload {
    ch: FtpChannel,
    path: String,
    data: Vec<u8>,
    sent: usize,
    session: u8,
    state: UploadState,
    reason: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum UploadState {
    Start,
    Creating,
    Writing,
    Closing,
}

impl FtpUpload {
    /// Upload `data` to `path` (`/mission.toml`).
    pub fn new(target: Target, path: &str, data: Vec<u8>, retry: Retry) -> Self {
        Self {
            ch: FtpChannel::new(target, retry),
            path: path.to_string(),
            data,
            sent: 0,
            session: 0,
            state: UploadState::Start,
            reason: None,
        }
    }

    fn write_next(&mut self) {
        let end = (self.sent + MAX_DATA).min(self.data.len());
        let chunk = self.data[self.sent..end].to_vec();
        self.ch
            .ask(self.session, opcode::WRITE_FILE, self.sent as u32, &chunk);
    }
}

impl Exchange for FtpUpload {
    type Output = ();

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<(), GcsError>> {
        if let Some(t) = inbox.latest_text_at_least(MavSeverity::MAV_SEVERITY_ERROR) {
            self.reason = Some(t.to_string());
        }
        if self.state == UploadState::Start {
            self.state = UploadState::Creating;
            self.ch.ask(0, opcode::CREATE_FILE, 0, self.path.as_bytes());
        }
        let reply = match self.ch.poll(now_s, inbox, out) {
            Err(e) => return Some(Err(e)),
            Ok(None) => return None,
            Ok(Some(r)) => r,
        };
        let what = format!("upload of {}", self.path);
        match (self.state, reply) {
            (UploadState::Creating, FtpReply::Ack(p)) => {
                self.session = p.session;
                self.state = UploadState::Writing;
                self.write_next();
            }
            (UploadState::Writing, FtpReply::Ack(_)) => {
                self.sent = (self.sent + MAX_DATA).min(self.data.len());
                if self.sent >= self.data.len() {
                    self.state = UploadState::Closing;
                    self.ch.ask(self.session, opcode::TERMINATE_SESSION, 0, &[]);
                } else {
                    self.write_next();
                }
            }
            (UploadState::Closing, FtpReply::Ack(_)) => return Some(Ok(())),
            (_, FtpReply::Nak(code, text)) => {
                let text = if text.is_empty() {
                    self.reason.clone().unwrap_or_default()
                } else {
                    text
                };
                return Some(Err(nak_error(&what, code, text)));
            }
            (_, FtpReply::Ack(_)) => {
                return Some(Err(GcsError::Protocol(format!(
                    "unexpected ACK during {what}"
                ))));
            }
        }
        self.ch.poll(now_s, &Inbox::default(), out).err().map(Err)
    }
}
