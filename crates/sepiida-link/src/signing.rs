//! MAVLink 2 message signing: the key, its file, the signature clock, and verification
//! with replay protection.
//!
//! The signature is the first 48 bits of SHA-256(key ‖ frame from the marker to the CRC ‖
//! link id ‖ timestamp), computed by the `mavlink` crate
//! ([`MAVLinkV2MessageRaw::calculate_signature`]). What is ours is the time and the replay
//! state, because the crate's `SigningData` reads `SystemTime` and the Raspberry Pi 2 has
//! no real-time clock.
//!
//! # The time rules
//!
//! Timestamps are in 10 µs units since 2015-01-01 00:00 UTC (48 bits), strictly increasing
//! for everything we sign. A signed frame is accepted when its signature matches and:
//!
//! 1. **Newer than its stream.** Its timestamp is above the last one accepted from the same
//!    (link id, system, component) stream; a stream not seen before may start at most a
//!    minute behind the local clock (the specification's window).
//! 2. **Nothing from before a restart.** The vehicle persists its clock
//!    ([`SignatureClock::last`]) whenever it has moved [`PERSIST_STEP_S`] since the last
//!    save (so also at once after a jump) and at least every [`PERSIST_INTERVAL_S`]. After a
//!    restart ([`SignatureClock::resume`]) it accepts no frame at or below the persisted
//!    value plus [`RESUME_STEP_S`]: every frame it accepted or signed before the crash is
//!    below that, so a recording made before a `kill -9` cannot be replayed after it,
//!    however soon the restart. The vehicle's own clock starts there, so a ground station
//!    that follows the vehicle's time (ours does, as the specification asks) is above the
//!    floor from its next frame.
//! 3. **Not far in the future.** On the vehicle, a frame stamped more than
//!    [`FUTURE_LIMIT_S`] ahead of the local clock is refused (counted as `future`) and does
//!    not move the clock: one frame from a key holder whose clock is a year ahead would
//!    otherwise move the vehicle's clock (and its persisted value) a year ahead and lock out
//!    every ground station with a correct clock. The one exception is a clock sync: a signed
//!    SYSTEM_TIME whose `time_unix_usec` agrees with its own signature time within
//!    [`SYNC_AGREEMENT_S`] moves the vehicle's clock forward to it however far (a vehicle
//!    without a real-time clock that was off for days is behind every ground station; a
//!    key holder brings it up to date this way, and `sepiida gcs` does at the start of each
//!    session). The clock never moves backward, so a replayed sync cannot undo anything.
//! 4. **Followed forward otherwise.** A verified frame ahead of the local clock (within the
//!    limit) moves it forward, as the specification asks; the ground does this with no
//!    limit, so a ground station catches up with a vehicle that is ahead of it.
//!
//! A ground station whose frames are refused as too old (its clock is behind the
//! vehicle's) is answered with a signed HEARTBEAT at most once a second, so that it learns
//! the vehicle's time and its next frame is accepted: no correct-clock key holder is locked
//! out by a vehicle that runs ahead.

use mavlink::MAVLinkV2MessageRaw;
use std::io::{Read, Write};
use std::path::Path;

/// 10 µs units per second.
pub const TICKS_PER_S: f64 = 100_000.0;
/// Seconds from the Unix epoch to 2015-01-01 00:00 UTC, MAVLink's signing epoch.
pub const EPOCH_2015_UNIX_S: u64 = 1_420_070_400;
/// The host persists [`SignatureClock::last`] at least this often (s), and whenever it has
/// moved [`PERSIST_STEP_S`] since the last save (see `VehicleLink::timestamp_to_persist`).
pub const PERSIST_INTERVAL_S: u64 = 10;
/// A clock that moved this far (s of signature time) since the last save is saved again:
/// a jump to a ground station's time is on disk within one save, not ten seconds later.
pub const PERSIST_STEP_S: u64 = 5;
/// After a restart the clock resumes, and the replay floor sits, this far (s) above the
/// persisted value: more than [`PERSIST_STEP_S`] plus the time a save can take, so every
/// timestamp used or accepted before the crash is below it.
pub const RESUME_STEP_S: u64 = 30;
/// On the vehicle, signed frames stamped more than this far (s) ahead of the local clock are
/// refused (rule 3 of the module documentation).
pub const FUTURE_LIMIT_S: u64 = 300;
/// A SYSTEM_TIME clock sync is believed when its `time_unix_usec` and its signature time
/// agree within this (s).
pub const SYNC_AGREEMENT_S: u64 = 10;
/// A new stream may start at most this far behind the local clock (ticks): one minute,
/// as in the specification and the `mavlink` crate.
const NEW_STREAM_WINDOW: u64 = 60 * 100_000;
/// Streams remembered for replay protection. A ground station uses one or two; the bound
/// keeps a flood of forged sender ids from growing memory (forgeries fail the signature
/// before they reach the table anyway).
const MAX_STREAMS: usize = 64;
/// The 48-bit timestamp's largest value.
const TS_MAX: u64 = (1 << 48) - 1;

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

/// A 32-byte signing key. Its `Debug` does not show the bytes.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey([u8; 32]);

impl std::fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SigningKey(…)")
    }
}

/// Why a key could not be read, parsed or written.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// Not 64 hexadecimal digits.
    #[error("a signing key is 64 hexadecimal digits (32 bytes); {0}")]
    Format(String),
    /// The file could not be read or written.
    #[error("key file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        source: std::io::Error,
    },
}

impl SigningKey {
    /// A key from its bytes.
    pub fn from_bytes(bytes: [u8; 32]) -> Self {
        Self(bytes)
    }

    /// The bytes.
    pub fn bytes(&self) -> &[u8; 32] {
        &self.0
    }

    /// A fresh random key from the operating system (`/dev/urandom`; std only, no crate).
    pub fn generate() -> Result<Self, KeyError> {
        let path = "/dev/urandom";
        let mut bytes = [0u8; 32];
        std::fs::File::open(path)
            .and_then(|mut f| f.read_exact(&mut bytes))
            .map_err(|source| KeyError::Io {
                path: path.into(),
                source,
            })?;
        Ok(Self(bytes))
    }

    /// Parse 64 hex digits (surrounding whitespace allowed, case-insensitive).
    pub fn from_hex(text: &str) -> Result<Self, KeyError> {
        let t = text.trim();
        if t.len() != 64 {
            return Err(KeyError::Format(format!("got {} characters", t.len())));
        }
        let mut bytes = [0u8; 32];
        for (i, pair) in t.as_bytes().chunks(2).enumerate() {
            let digit = |c: u8| (c as char).to_digit(16);
            match (digit(pair[0]), digit(pair[1])) {
                (Some(h), Some(l)) => bytes[i] = (h * 16 + l) as u8,
                _ => {
                    return Err(KeyError::Format(format!(
                        "character {} is not a hexadecimal digit",
                        2 * i + 1
                    )));
                }
            }
        }
        Ok(Self(bytes))
    }

    /// 64 lower-case hex digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Read a key file (hex, one line).
    pub fn load(path: &Path) -> Result<Self, KeyError> {
        let text = std::fs::read_to_string(path).map_err(|source| KeyError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_hex(&text).map_err(|e| match e {
            KeyError::Format(m) => KeyError::Format(format!("{m} in {}", path.display())),
            other => other,
        })
    }

    /// Write the key as hex to `path`, readable by its owner only (0600 on Unix). The file
    /// is created with that mode, so the key is never on disk with wider permissions.
    pub fn save(&self, path: &Path) -> Result<(), KeyError> {
        let io = |source| KeyError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut opts = std::fs::OpenOptions::new();
        opts.write(true).create(true).truncate(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            opts.mode(0o600);
        }
        let mut f = opts.open(path).map_err(io)?;
        // An existing file keeps its old mode through `open`; narrow it explicitly.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            f.set_permissions(std::fs::Permissions::from_mode(0o600))
                .map_err(io)?;
        }
        writeln!(f, "{}", self.to_hex()).map_err(io)?;
        f.sync_all().map_err(io)
    }
}

/// Signature time for one side of the link: 10 µs ticks since 2015, driven by the
/// caller's monotonic `now_s` (no clock inside).
#[derive(Debug, Clone)]
pub struct SignatureClock {
    /// Ticks at `origin_s`.
    base: u64,
    /// The `now_s` at which `base` was taken (set on first use).
    origin_s: Option<f64>,
    /// Last timestamp handed out or accepted.
    last: u64,
    /// Frames stamped at or below this are refused: the persisted value plus
    /// [`RESUME_STEP_S`] after a restart, 0 for a clock that never ran before.
    floor: u64,
}

impl SignatureClock {
    /// A clock whose first timestamp is `ticks` (for a host with a real clock, use
    /// [`SignatureClock::from_unix_s`]).
    pub fn starting_at(ticks: u64) -> Self {
        let t = ticks.min(TS_MAX);
        Self {
            base: t,
            origin_s: None,
            last: t.saturating_sub(1),
            floor: 0,
        }
    }

    /// A vehicle's clock after a restart: the persisted last timestamp plus
    /// [`RESUME_STEP_S`], which is also the replay floor (nothing stamped at or below it
    /// is accepted), so no frame from before the restart is reused or accepted.
    pub fn resume(persisted_last: u64) -> Self {
        Self::resume_with_system_time(persisted_last, 0)
    }

    /// [`SignatureClock::resume`] on a host whose system clock reads `system_ticks`: the
    /// clock starts at the later of the two (a host with a right clock signs at the right
    /// time from its first frame); the floor stays the persisted value plus the step.
    pub fn resume_with_system_time(persisted_last: u64, system_ticks: u64) -> Self {
        let floor = persisted_last
            .saturating_add(RESUME_STEP_S * 100_000)
            .min(TS_MAX);
        let mut c = Self::starting_at(floor.max(system_ticks));
        c.floor = floor;
        c
    }

    /// Frames stamped at or below this are refused (see [`SignatureClock::resume`]).
    pub fn floor(&self) -> u64 {
        self.floor
    }

    /// A clock set from Unix time in seconds (a ground station's `SystemTime`).
    pub fn from_unix_s(unix_s: f64) -> Self {
        let since_2015 = (unix_s - EPOCH_2015_UNIX_S as f64).max(0.0);
        Self::starting_at((since_2015 * TICKS_PER_S) as u64)
    }

    /// The current local time in ticks (not consumed).
    pub fn now(&self, now_s: f64) -> u64 {
        let elapsed = match self.origin_s {
            Some(o) if now_s.is_finite() => ((now_s - o).max(0.0) * TICKS_PER_S) as u64,
            _ => 0,
        };
        self.base.saturating_add(elapsed).max(self.last).min(TS_MAX)
    }

    /// A timestamp for a frame we send: the local time, and always past the last one.
    pub fn stamp(&mut self, now_s: f64) -> u64 {
        if self.origin_s.is_none() && now_s.is_finite() {
            self.origin_s = Some(now_s);
        }
        let t = self.now(now_s).max(self.last.saturating_add(1)).min(TS_MAX);
        self.last = t;
        t
    }

    /// A verified timestamp from the peer at local time `now_s`: from then on our clock
    /// runs from the peer's time if that is ahead of ours.
    pub fn observe(&mut self, ticks: u64, now_s: f64) {
        let ticks = ticks.min(TS_MAX);
        if ticks > self.now(now_s) && now_s.is_finite() {
            self.base = ticks;
            self.origin_s = Some(now_s);
        }
        self.last = self.last.max(ticks);
    }

    /// A clock sync (rule 3): move forward to `ticks` however far; never backward.
    pub fn sync(&mut self, ticks: u64, now_s: f64) {
        self.observe(ticks, now_s);
    }

    /// The last timestamp used or accepted: what the host persists.
    pub fn last(&self) -> u64 {
        self.last
    }
}

/// Why a signed frame was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerifyError {
    /// The signature does not match our key.
    BadSignature,
    /// Not newer than the last frame of its stream, or at or below the restart floor.
    Replayed,
    /// A new stream more than a minute behind our clock.
    TooOld,
    /// Stamped more than the future limit ahead of our clock.
    Future,
}

impl VerifyError {
    /// The signature matched: the sender holds the key, only its time was refused.
    pub fn authentic(self) -> bool {
        self != VerifyError::BadSignature
    }
}

/// What a verified frame may do to the local clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockEffect {
    /// Moved the clock forward (or left it, when behind it).
    Followed,
    /// A candidate clock sync (SYSTEM_TIME) beyond the future limit: accepted, but the clock
    /// moves only once the handler has checked its content ([`SignatureClock::sync`]).
    SyncCandidate,
}

/// One signed stream: link id, system id, component id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct StreamId {
    link: u8,
    system: u32,
    component: u8,
}

/// Verifies signatures and remembers the last timestamp of each stream.
#[derive(Debug, Clone)]
pub struct Verifier {
    key: SigningKey,
    streams: Vec<(StreamId, u64)>,
    /// Ticks ahead of the local clock beyond which frames are refused (None: no limit, the
    /// ground's setting).
    future_limit: Option<u64>,
    /// Highest timestamp of any stream forgotten to stay within MAX_STREAMS: a forgotten
    /// stream coming back must be newer than this, so forgetting never opens a replay.
    forgotten_floor: u64,
}

impl Verifier {
    /// A verifier for `key`.
    pub fn new(key: SigningKey) -> Self {
        Self {
            key,
            streams: Vec::new(),
            future_limit: None,
            forgotten_floor: 0,
        }
    }

    /// Refuse frames stamped more than `seconds` ahead of the local clock (the vehicle's
    /// rule 3); None: no limit.
    pub fn with_future_limit(mut self, seconds: Option<u64>) -> Self {
        self.future_limit = seconds.map(|s| s.saturating_mul(100_000));
        self
    }

    /// Check a signed frame received at local time `now_s`; on success its stream's
    /// timestamp advances and `clock` (if any) observes it.
    pub fn verify(
        &mut self,
        raw: &MAVLinkV2MessageRaw,
        clock: Option<&mut SignatureClock>,
        now_s: f64,
    ) -> Result<ClockEffect, VerifyError> {
        let mut expected = [0u8; 6];
        raw.calculate_signature(self.key.bytes(), &mut expected);
        // Compare every byte so timing does not tell how much of a forgery matched.
        let diff = expected
            .iter()
            .zip(raw.signature_value())
            .fold(0u8, |acc, (a, b)| acc | (a ^ b));
        if diff != 0 {
            return Err(VerifyError::BadSignature);
        }
        let ts = raw.signature_timestamp();
        let local = clock.as_ref().map_or(0, |c| c.now(now_s));
        if clock.as_ref().is_some_and(|c| ts <= c.floor()) {
            return Err(VerifyError::Replayed);
        }
        let mut effect = ClockEffect::Followed;
        if let Some(limit) = self.future_limit
            && clock.is_some()
            && ts > local.saturating_add(limit)
        {
            if raw.message_id() != SYSTEM_TIME_ID {
                return Err(VerifyError::Future);
            }
            effect = ClockEffect::SyncCandidate;
        }
        let stream = StreamId {
            link: raw.signature_link_id(),
            system: raw.system_id(),
            component: raw.component_id(),
        };
        match self.streams.iter_mut().find(|(k, _)| *k == stream) {
            Some((_, last)) => {
                if ts <= *last {
                    return Err(VerifyError::Replayed);
                }
                *last = ts;
            }
            None => {
                if ts <= self.forgotten_floor {
                    return Err(VerifyError::Replayed);
                }
                if ts.saturating_add(NEW_STREAM_WINDOW) < local {
                    return Err(VerifyError::TooOld);
                }
                if self.streams.len() >= MAX_STREAMS
                    && let Some(i) = (0..self.streams.len()).min_by_key(|&i| self.streams[i].1)
                {
                    self.forgotten_floor = self.forgotten_floor.max(self.streams[i].1);
                    self.streams.swap_remove(i);
                }
                self.streams.push((stream, ts));
            }
        }
        if effect == ClockEffect::Followed
            && let Some(c) = clock
        {
            c.observe(ts, now_s);
        }
        Ok(effect)
    }
}

/// SYSTEM_TIME's message id (the clock sync of rule 3).
const SYSTEM_TIME_ID: u32 = 2;
