//! The ground side: [`GroundLink`] decodes what the vehicle sends into a [`VehicleView`]
//! ([`view`]), and the exchanges ([`ParamList`], [`ParamGet`], [`ParamSet`] in [`params`],
//! [`Command`] in [`command`], [`FtpList`], [`FtpDownload`], [`FtpUpload`], [`FtpCrc`] in
//! [`ftp`]) are request/response state machines with timeouts and retries ([`exchange`]),
//! driven by the time the caller passes in.
//!
//! The loop in `sepiida gcs` is the same for every exchange:
//!
//! ```text
//! loop {
//!     let now = clock();
//!     inbox.clear();
//!     while let Some(datagram) = socket.recv_timeout(20 ms) { ground.receive(now, &datagram, &mut inbox) }
//!     if let Some(t) = ground.time_sync_due(now) { send(ground.encode(now, &t)) }
//!     if let Some(hb) = ground.heartbeat_due(now) { send(ground.encode(now, &hb)) }
//!     out.clear();
//!     let done = exchange.step(now, &inbox, &mut out);
//!     for m in &out { send(ground.encode(now, m)) }
//!     if let Some(result) = done { break result }
//! }
//! ```

pub mod command;
pub mod exchange;
pub mod ftp;
pub mod params;
pub mod view;

pub use command::Command;
pub use exchange::{Exchange, GcsError, Retry};
pub use ftp::{FtpCrc, FtpDownload, FtpList, FtpUpload};
pub use params::{ParamEntry, ParamGet, ParamList, ParamSet};
pub use view::VehicleView;

use crate::frame::{Decoder, Encoder, Frame, LinkStats, codec};
use crate::mapping::{self, text_of};
use crate::signing::{EPOCH_2015_UNIX_S, SignatureClock, SigningSetup, TICKS_PER_S};
use mavlink::dialects::common::*;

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

impl StatusText {
    /// Its severity as people read it (EMERGENCY … DEBUG).
    pub fn severity_name(&self) -> &'static str {
        mapping::severity_name(self.severity)
    }

    /// Errors and worse: a refusal's reason, a fault, an abort.
    pub fn is_error(&self) -> bool {
        mapping::is_error_severity(self.severity)
    }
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

/// Partial long STATUSTEXTs kept at once, and how long one may wait for its next chunk.
const MAX_PARTIAL_TEXTS: usize = 4;
const PARTIAL_TEXT_S: f64 = 2.0;
/// How often a signing ground station sends its time (SYSTEM_TIME), which brings a vehicle
/// without a real-time clock up to date ([`crate::signing`], rule 3).
const TIME_SYNC_S: f64 = 10.0;

/// A long STATUSTEXT being reassembled. Chunks are kept as raw bytes and decoded once
/// whole: a 50-byte chunk boundary may fall inside a multi-byte character.
#[derive(Debug, Clone)]
struct PartialText {
    id: u16,
    severity: MavSeverity,
    bytes: Vec<u8>,
    last_s: f64,
    next_chunk: u8,
}

/// The ground station's end of the link.
pub struct GroundLink {
    config: GroundConfig,
    decoder: Decoder,
    encoder: Encoder,
    clock: Option<SignatureClock>,
    view: VehicleView,
    partial: Vec<PartialText>,
    heartbeat_due_s: f64,
    time_sync_due_s: f64,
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
            view: VehicleView::default(),
            partial: Vec::new(),
            heartbeat_due_s: f64::NEG_INFINITY,
            time_sync_due_s: f64::NEG_INFINITY,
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
        let pos = self.partial.iter().position(|p| p.id == s.id);
        let pos = match pos {
            Some(p) => p,
            None => {
                if self.partial.len() >= MAX_PARTIAL_TEXTS {
                    self.flush_partial(now_s, true, texts);
                }
                self.partial.push(PartialText {
                    id: s.id,
                    severity: s.severity,
                    bytes: Vec::new(),
                    last_s: now_s,
                    next_chunk: 0,
                });
                self.partial.len() - 1
            }
        };
        let p = &mut self.partial[pos];
        if s.chunk_seq == p.next_chunk {
            p.bytes.extend_from_slice(chunk);
            p.next_chunk = p.next_chunk.saturating_add(1);
            p.last_s = now_s;
        }
        if last_chunk || p.bytes.len() >= crate::mapping::MAX_STATUSTEXT_LEN {
            let p = self.partial.remove(pos);
            self.push_text(
                texts,
                p.severity,
                String::from_utf8_lossy(&p.bytes).into_owned(),
                now_s,
            );
        }
    }

    fn flush_partial(&mut self, now_s: f64, oldest: bool, texts: &mut Vec<StatusText>) {
        let mut i = 0;
        while i < self.partial.len() {
            if oldest && i == 0 || now_s - self.partial[i].last_s > PARTIAL_TEXT_S {
                let p = self.partial.remove(i);
                self.push_text(
                    texts,
                    p.severity,
                    String::from_utf8_lossy(&p.bytes).into_owned(),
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

    /// With signing: our time (SYSTEM_TIME from the signature clock), at the first call and
    /// then every 10 s. A vehicle without a real-time clock that is behind us takes it as a
    /// clock sync ([`crate::signing`], rule 3); send it before the first heartbeat.
    pub fn time_sync_due(&mut self, now_s: f64) -> Option<MavMessage> {
        let clock = self.clock.as_ref()?;
        if now_s < self.time_sync_due_s {
            return None;
        }
        self.time_sync_due_s = now_s + TIME_SYNC_S;
        // The time the frame will be stamped with (the encoder stamps right after).
        let ticks = clock.now(now_s).max(clock.last().saturating_add(1));
        let unix_s = EPOCH_2015_UNIX_S as f64 + ticks as f64 / TICKS_PER_S;
        Some(MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: (unix_s * 1e6) as u64,
            time_boot_ms: (now_s.max(0.0) * 1000.0) as u32,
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
