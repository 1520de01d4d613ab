//! Framing: a byte-stream parser that survives garbage, and an encoder that signs.
//!
//! The `mavlink` crate's readers block on an `io::Read` and verify signatures against the
//! system clock; ours takes bytes as they arrive, never allocates more than two frames of
//! buffer, counts every kind of bad input, and leaves time to the caller (see
//! [`crate::signing`]).

use crate::signing::{
    ClockEffect, SignatureClock, SigningKey, SigningSetup, Verifier, VerifyError,
};
use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message};

/// MAVLink 1 start-of-frame marker.
const STX_V1: u8 = 0xFE;
/// MAVLink 2 start-of-frame marker.
pub(crate) const STX_V2: u8 = 0xFD;
/// The only incompatibility flag we understand; a frame with any other is dropped, as the
/// MAVLink 2 specification requires.
const IFLAG_SIGNED: u8 = 0x01;
/// Signature block: link id (1), timestamp (6), signature (6).
const SIGNATURE_LEN: usize = 13;
/// Largest MAVLink 2 frame we accept: marker, 9-byte header, 255 payload, CRC, signature.
pub const MAX_FRAME_LEN: usize = 1 + 9 + 255 + 2 + SIGNATURE_LEN;
/// Pending-byte buffer: a partial frame (< MAX_FRAME_LEN) plus room for one more chunk of
/// input, so the parser's memory is fixed however the input arrives.
const PENDING_CAP: usize = 2 * MAX_FRAME_LEN;

/// Counters of everything that came in and went out. All saturate instead of wrapping.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Bytes given to the parser.
    pub bytes_in: u64,
    /// Frames that passed every check and were delivered.
    pub frames_in: u64,
    /// Bytes skipped while looking for a start-of-frame marker.
    pub garbage_bytes: u64,
    /// Frames whose CRC did not match (a stray marker byte inside garbage counts here too).
    pub crc_errors: u64,
    /// Frames with a message id the common dialect does not know (skipped whole).
    pub unknown_messages: u64,
    /// Frames with a good CRC whose payload did not decode (bad enum value, too long).
    pub malformed: u64,
    /// Partial frames cut off at the end of a datagram.
    pub truncated: u64,
    /// Frames with incompatibility flags we do not implement.
    pub unsupported_flags: u64,
    /// Signed frames whose signature did not match the key.
    pub bad_signatures: u64,
    /// Signed frames whose timestamp was not newer than the last one of their stream, at
    /// or below the restart floor, or that opened a new stream more than a minute behind
    /// our signature clock.
    pub replayed: u64,
    /// Signed frames stamped further ahead of our clock than the future limit (vehicle).
    pub future: u64,
    /// Datagrams cut short because the frame budget ran out (the rest is dropped unread).
    pub over_budget_datagrams: u64,
    /// Bytes dropped unread that way.
    pub over_budget_bytes: u64,
    /// Messages refused because signing is required and they were not signed.
    pub unsigned_refused: u64,
    /// Messages addressed to another system or component (ignored).
    pub not_for_us: u64,
    /// Frames encoded for sending.
    pub frames_out: u64,
    /// Bytes encoded for sending.
    pub bytes_out: u64,
}

/// How a delivered frame was authenticated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Auth {
    /// Not signed, or signed while no key is set (then the signature is not checked).
    Unsigned,
    /// Signed with our key, and newer than the last frame of its stream.
    Signed,
}

/// A frame that passed framing, CRC, decoding and (when signed) the signature check.
#[derive(Debug, Clone)]
pub struct Frame {
    /// MAVLink 1 or 2.
    pub version: MavlinkVersion,
    /// Sender and sequence.
    pub header: MavHeader,
    /// The decoded message.
    pub message: MavMessage,
    /// Whether it was signed with our key.
    pub auth: Auth,
    /// Signature link id and timestamp, when signed.
    pub signature: Option<(u8, u64)>,
    /// A signed SYSTEM_TIME beyond the future limit: a clock sync for the handler to check
    /// ([`crate::signing`], rule 3). Such a frame did not move the clock.
    pub clock_sync: bool,
}

/// A signed frame with our key whose time was refused: the sender holds the key, so the
/// vehicle tells it its time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimeRefusal {
    /// Why.
    pub error: VerifyError,
    /// The frame's signature time (ticks).
    pub timestamp: u64,
}

/// What one datagram cost and brought.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DatagramReport {
    /// Candidate frames examined (delivered or refused): what the budget counts.
    pub candidates: usize,
    /// Bytes dropped unread because the budget ran out.
    pub cut_bytes: usize,
    /// The last frame signed with our key but refused for its time.
    pub time_refused: Option<TimeRefusal>,
}

/// What was wrong with one candidate frame.
enum Reject {
    Crc,
    Unknown,
    Malformed,
    Flags,
    Signature(VerifyError, u64),
}

/// Byte stream in, frames out. Bounded memory and bounded work; never panics on any input.
pub struct Decoder {
    pending: Vec<u8>,
    verifier: Option<Verifier>,
    stats: LinkStats,
}

/// Work left for one datagram, and what it found.
struct Work {
    candidates_left: usize,
    report: DatagramReport,
}

impl std::fmt::Debug for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decoder")
            .field("pending", &self.pending.len())
            .field("signing", &self.verifier.is_some())
            .field("stats", &self.stats)
            .finish()
    }
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new(None)
    }
}

impl Decoder {
    /// A decoder; with a key, signed frames are verified and bad or replayed ones dropped.
    pub fn new(key: Option<SigningKey>) -> Self {
        Self {
            pending: Vec::with_capacity(PENDING_CAP),
            verifier: key.map(Verifier::new),
            stats: LinkStats::default(),
        }
    }

    /// Bytes held of an incomplete frame (always below [`MAX_FRAME_LEN`]).
    pub fn buffered(&self) -> usize {
        self.pending.len()
    }

    /// True when a key is set.
    pub fn signing(&self) -> bool {
        self.verifier.is_some()
    }

    /// The counters.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The counters, for the layers above to add theirs.
    pub fn stats_mut(&mut self) -> &mut LinkStats {
        &mut self.stats
    }

    /// Refuse signed frames stamped more than `seconds` ahead of the local clock (the
    /// vehicle's rule, see [`crate::signing`]).
    pub fn with_future_limit(mut self, seconds: Option<u64>) -> Self {
        self.verifier = self.verifier.map(|v| v.with_future_limit(seconds));
        self
    }

    /// Feed bytes from a stream (serial, TCP); frames may span calls.
    ///
    /// `now_s` and `clock` give the local signature time, used to refuse new signed streams more than a
    /// minute older than it; verified timestamps move it forward.
    pub fn push(
        &mut self,
        mut input: &[u8],
        now_s: f64,
        clock: Option<&mut SignatureClock>,
        frames: &mut Vec<Frame>,
    ) -> DatagramReport {
        add(&mut self.stats.bytes_in, input.len() as u64);
        let mut clock = clock;
        let mut work = Work {
            candidates_left: usize::MAX,
            report: DatagramReport::default(),
        };
        while !input.is_empty() {
            let room = PENDING_CAP - self.pending.len();
            let take = room.min(input.len());
            self.pending.extend_from_slice(&input[..take]);
            input = &input[take..];
            self.drain(now_s, clock.as_deref_mut(), &mut work, frames);
        }
        work.report
    }

    /// Feed one UDP datagram: a frame never spans datagrams, so whatever is left
    /// incomplete at its end is counted as truncated and dropped (after looking for
    /// frames behind a false start).
    pub fn push_datagram(
        &mut self,
        datagram: &[u8],
        now_s: f64,
        clock: Option<&mut SignatureClock>,
        frames: &mut Vec<Frame>,
    ) -> DatagramReport {
        self.push_datagram_bounded(datagram, now_s, clock, usize::MAX, frames)
    }

    /// [`Decoder::push_datagram`] examining at most `max_candidates` candidate frames
    /// (delivered or refused, garbage behind a stray marker included): the rest of the
    /// datagram is dropped unread and counted ([`LinkStats::over_budget_datagrams`],
    /// [`LinkStats::over_budget_bytes`]). The work per datagram is then bounded whatever
    /// its packing: at most `max_candidates` CRCs and signature checks, and one pass over
    /// its bytes.
    pub fn push_datagram_bounded(
        &mut self,
        datagram: &[u8],
        now_s: f64,
        clock: Option<&mut SignatureClock>,
        max_candidates: usize,
        frames: &mut Vec<Frame>,
    ) -> DatagramReport {
        let mut clock = clock;
        add(&mut self.stats.bytes_in, datagram.len() as u64);
        let mut work = Work {
            candidates_left: max_candidates,
            report: DatagramReport::default(),
        };
        let mut input = datagram;
        while !input.is_empty() && work.candidates_left > 0 {
            let room = PENDING_CAP - self.pending.len();
            let take = room.min(input.len());
            self.pending.extend_from_slice(&input[..take]);
            input = &input[take..];
            self.drain(now_s, clock.as_deref_mut(), &mut work, frames);
        }
        if work.candidates_left == 0 {
            let cut = input.len() + self.pending.len();
            self.pending.clear();
            if cut > 0 {
                work.report.cut_bytes = cut;
                add(&mut self.stats.over_budget_datagrams, 1);
                add(&mut self.stats.over_budget_bytes, cut as u64);
            }
            return work.report;
        }
        if !self.pending.is_empty() {
            self.stats.truncated = self.stats.truncated.saturating_add(1);
        }
        // What is left cannot complete. It may be a cut-off frame, or a stray marker whose
        // length field ran past the end with real frames behind it: step past the marker
        // and look again, until nothing is left. (Under MAX_FRAME_LEN bytes remain, and
        // every look counts against the budget.)
        while !self.pending.is_empty() {
            if work.candidates_left == 0 {
                let cut = self.pending.len();
                self.pending.clear();
                work.report.cut_bytes += cut;
                add(&mut self.stats.over_budget_datagrams, 1);
                add(&mut self.stats.over_budget_bytes, cut as u64);
                break;
            }
            self.pending.remove(0);
            add(&mut self.stats.garbage_bytes, 1);
            self.drain(now_s, clock.as_deref_mut(), &mut work, frames);
        }
        work.report
    }

    fn drain(
        &mut self,
        now_s: f64,
        mut clock: Option<&mut SignatureClock>,
        work: &mut Work,
        frames: &mut Vec<Frame>,
    ) {
        let mut start = 0;
        loop {
            if work.candidates_left == 0 {
                break;
            }
            let Some(off) = self.pending[start..]
                .iter()
                .position(|&b| b == STX_V2 || b == STX_V1)
            else {
                add(
                    &mut self.stats.garbage_bytes,
                    (self.pending.len() - start) as u64,
                );
                start = self.pending.len();
                break;
            };
            add(&mut self.stats.garbage_bytes, off as u64);
            start += off;
            let avail = &self.pending[start..];
            let Some(n) = frame_len(avail) else { break };
            if avail.len() < n {
                break;
            }
            work.candidates_left -= 1;
            work.report.candidates += 1;
            let candidate = &self.pending[start..start + n];
            match check(
                candidate,
                self.verifier.as_mut(),
                clock.as_deref_mut(),
                now_s,
            ) {
                Ok(frame) => {
                    self.stats.frames_in = self.stats.frames_in.saturating_add(1);
                    frames.push(frame);
                    start += n;
                }
                Err(reject) => {
                    let s = &mut self.stats;
                    // A frame whose CRC fails may be garbage with a stray marker byte, and a
                    // real frame may start inside it: resynchronise one byte on. The others
                    // had a valid CRC, so they were real frames: skip them whole.
                    let skip = match reject {
                        Reject::Crc => {
                            add(&mut s.crc_errors, 1);
                            1
                        }
                        Reject::Unknown => {
                            add(&mut s.unknown_messages, 1);
                            n
                        }
                        Reject::Malformed => {
                            add(&mut s.malformed, 1);
                            n
                        }
                        Reject::Flags => {
                            add(&mut s.unsupported_flags, 1);
                            1
                        }
                        Reject::Signature(VerifyError::BadSignature, _) => {
                            add(&mut s.bad_signatures, 1);
                            n
                        }
                        Reject::Signature(error, timestamp) => {
                            if error == VerifyError::Future {
                                add(&mut s.future, 1);
                            } else {
                                add(&mut s.replayed, 1);
                            }
                            work.report.time_refused = Some(TimeRefusal { error, timestamp });
                            n
                        }
                    };
                    start += skip;
                }
            }
        }
        self.pending.drain(..start);
    }
}

fn add(counter: &mut u64, n: u64) {
    *counter = counter.saturating_add(n);
}

/// Total length of the frame starting at `b[0]` (a marker), once enough header is there.
fn frame_len(b: &[u8]) -> Option<usize> {
    match b[0] {
        STX_V1 => b.get(1).map(|&len| 8 + len as usize),
        _ => {
            let len = *b.get(1)? as usize;
            let flags = *b.get(2)?;
            let sig = if flags & IFLAG_SIGNED != 0 {
                SIGNATURE_LEN
            } else {
                0
            };
            Some(12 + len + sig)
        }
    }
}

/// The CRC_EXTRA of a message id, or None when the dialect does not know it.
fn extra_crc(id: u32) -> Option<u8> {
    // `MavMessage::extra_crc` answers 0 for unknown ids, which is also a legal value; ask
    // the dialect whether the id exists first.
    MavMessage::default_message_from_id(id).map(|_| MavMessage::extra_crc(id))
}

fn check(
    b: &[u8],
    verifier: Option<&mut Verifier>,
    clock: Option<&mut SignatureClock>,
    now_s: f64,
) -> Result<Frame, Reject> {
    let v2 = b[0] == STX_V2;
    let len = b[1] as usize;
    let (hdr_end, msgid, seq, sys, comp) = if v2 {
        if b[2] & !IFLAG_SIGNED != 0 {
            return Err(Reject::Flags);
        }
        let id = u32::from_le_bytes([b[7], b[8], b[9], 0]);
        (10, id, b[4], b[5], b[6])
    } else {
        (6, b[5] as u32, b[2], b[3], b[4])
    };
    let extra = extra_crc(msgid).ok_or(Reject::Unknown)?;
    let crc_at = hdr_end + len;
    let crc = u16::from_le_bytes([b[crc_at], b[crc_at + 1]]);
    if crc != mavlink::calculate_crc(&b[1..crc_at], extra) {
        return Err(Reject::Crc);
    }
    let signed = v2 && b[2] & IFLAG_SIGNED != 0;
    let mut auth = Auth::Unsigned;
    let mut signature = None;
    let mut clock_sync = false;
    if signed {
        let s = crc_at + 2;
        let mut ts = [0u8; 8];
        ts[..6].copy_from_slice(&b[s + 1..s + 7]);
        let ts = u64::from_le_bytes(ts);
        signature = Some((b[s], ts));
        if let Some(verifier) = verifier {
            let mut raw = [0u8; mavlink::consts::MAX_FRAME_SIZE];
            raw[..b.len()].copy_from_slice(b);
            let raw = MAVLinkV2MessageRaw::from_bytes_unparsed(raw);
            let effect = verifier
                .verify(&raw, clock, now_s)
                .map_err(|e| Reject::Signature(e, ts))?;
            clock_sync = effect == ClockEffect::SyncCandidate;
            auth = Auth::Signed;
        }
    }
    let version = if v2 {
        MavlinkVersion::V2
    } else {
        MavlinkVersion::V1
    };
    let message =
        MavMessage::parse(version, msgid, &b[hdr_end..crc_at]).map_err(|_| Reject::Malformed)?;
    Ok(Frame {
        version,
        header: MavHeader {
            system_id: sys as u32,
            component_id: comp,
            sequence: seq,
        },
        message,
        auth,
        signature,
        clock_sync,
    })
}

/// Messages in, MAVLink 2 frames out: our system and component id, a running sequence
/// number, and a signature when a key is set.
pub struct Encoder {
    system_id: u8,
    component_id: u8,
    sequence: u8,
    signer: Option<(SigningKey, u8)>,
}

impl std::fmt::Debug for Encoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Encoder")
            .field("system_id", &self.system_id)
            .field("component_id", &self.component_id)
            .field("signing", &self.signer.is_some())
            .finish()
    }
}

impl Encoder {
    /// An encoder for `system_id`/`component_id`, signing with `key` on `link_id` if given.
    pub fn new(system_id: u8, component_id: u8, signer: Option<(SigningKey, u8)>) -> Self {
        Self {
            system_id,
            component_id,
            sequence: 0,
            signer,
        }
    }

    /// Our system id.
    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    /// Our component id.
    pub fn component_id(&self) -> u8 {
        self.component_id
    }

    /// Encode `message` as one frame; `clock` gives the signature timestamp (required when
    /// signing: without it the frame goes out unsigned).
    pub fn encode(
        &mut self,
        message: &MavMessage,
        clock: Option<&mut SignatureClock>,
        now_s: f64,
    ) -> Vec<u8> {
        let header = MavHeader {
            system_id: self.system_id as u32,
            component_id: self.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let mut raw = MAVLinkV2MessageRaw::new();
        match (&self.signer, clock) {
            (Some((key, link_id)), Some(clock)) => {
                raw.serialize_message_for_signing(header, message);
                *raw.signature_link_id_mut() = *link_id;
                let ts = clock.stamp(now_s).to_le_bytes();
                raw.signature_timestamp_bytes_mut()
                    .copy_from_slice(&ts[..6]);
                let mut sig = [0u8; 6];
                raw.calculate_signature(key.bytes(), &mut sig);
                raw.signature_value_mut().copy_from_slice(&sig);
            }
            _ => raw.serialize_message(header, message),
        }
        raw.raw_bytes().to_vec()
    }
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
