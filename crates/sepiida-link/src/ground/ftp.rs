//! The MAVLink FTP exchanges: [`FtpList`], [`FtpDownload`] (resumable), [`FtpUpload`], and
//! [`FtpCrc`], which checks the bytes a ground station already holds before it resumes.

use super::exchange::{Attempts, Due, Exchange, GcsError, Retry};
use super::{Inbox, Target};
use crate::ftp::{DirEntry, FtpError, FtpPayload, MAX_DATA, opcode};
use mavlink::dialects::common::*;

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
        opcode::CALC_FILE_CRC32 => "CalcFileCRC32",
        _ => "request",
    }
}

fn nak_error(what: &str, code: FtpError, text: String) -> GcsError {
    GcsError::FtpRefused {
        what: what.to_string(),
        code,
        text,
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

/// The entries of one ListDirectory reply added to `entries`, and how many items it held
/// (the offset of the next request counts skipped ones too). An item is a kind byte, `F`
/// (file: name, tab, size), `D` (directory: name) or `S` (skip), then the name; anything
/// else, a name that is not UTF-8 included, is taken as it comes or skipped, never a panic.
fn list_entries(data: &[u8], entries: &mut Vec<DirEntry>) -> u32 {
    let mut n = 0u32;
    for item in data.split(|&b| b == 0).filter(|i| !i.is_empty()) {
        n += 1;
        let Some((&kind, rest)) = item.split_first() else {
            continue;
        };
        let rest = String::from_utf8_lossy(rest);
        match kind {
            b'F' => {
                let (name, size) = rest.split_once('\t').unwrap_or((&rest, "0"));
                entries.push(DirEntry {
                    name: name.into(),
                    size: size.trim().parse().unwrap_or(0),
                    is_dir: false,
                });
            }
            b'D' => entries.push(DirEntry {
                name: rest.into(),
                size: 0,
                is_dir: true,
            }),
            _ => {}
        }
    }
    n
}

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
                let n = list_entries(&p.data, &mut self.entries);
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

/// Download a file: OpenFileRO, BurstReadFile from the offset held (each burst streams up
/// to 32 chunks for one request; a lost chunk or a burst that stops answering is asked for
/// again from the first byte missing), TerminateSession. A vehicle without BurstReadFile
/// (NAK UnknownCommand) is read with ReadFile, one chunk per request. Start from the bytes
/// already held to resume a download that lost its link.
#[derive(Debug, Clone)]
pub struct FtpDownload {
    ch: FtpChannel,
    path: String,
    data: Vec<u8>,
    size: Option<u64>,
    session: u8,
    state: DownloadState,
    max_size: u64,
    /// Read in bursts (false after a vehicle said it has none).
    burst: bool,
    /// Chunks received after a gap, by offset.
    ahead: std::collections::BTreeMap<usize, Vec<u8>>,
    /// A ReadFile for a gap is outstanding.
    gap_read: bool,
    /// Where the file ends, once a short chunk or an EOF said so.
    eof_at: Option<usize>,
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
            burst: true,
            ahead: Default::default(),
            gap_read: false,
            eof_at: None,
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
        if self.burst {
            self.ch
                .ask(self.session, opcode::BURST_READ_FILE, off, &[0u8; MAX_DATA]);
        } else {
            self.ch.ask_read(self.session, off, MAX_DATA);
        }
    }

    fn close(&mut self) {
        self.state = DownloadState::Closing;
        self.ch.ask(self.session, opcode::TERMINATE_SESSION, 0, &[]);
    }

    /// Reading in bursts: take every chunk of the outstanding burst; chunks after a lost
    /// one are kept aside and the gap is read with ReadFile once the burst ends, then the
    /// next burst starts after everything held (so a lost chunk costs one more request, not
    /// the rest of its burst).
    fn step_burst(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<u8>, GcsError>> {
        if self.gap_read {
            match self.ch.poll(now_s, inbox, out) {
                Err(e) => return Some(Err(e)),
                Ok(None) => return None,
                Ok(Some(FtpReply::Ack(p))) => {
                    if p.offset as usize == self.data.len() {
                        self.data.extend_from_slice(&p.data);
                        self.take_ahead();
                    }
                }
                Ok(Some(FtpReply::Nak(FtpError::Eof, _))) => {
                    self.eof_at = Some(self.data.len());
                    self.ahead.clear();
                }
                Ok(Some(FtpReply::Nak(code, text))) => {
                    return Some(Err(nak_error(
                        &format!("download of {}", self.path),
                        code,
                        text,
                    )));
                }
            }
            self.gap_read = false;
            return self.next_read(now_s, out);
        }
        let Some(req) = self.ch.request.clone() else {
            return self.next_read(now_s, out);
        };
        let mut burst_over = false;
        for f in &inbox.frames {
            let MavMessage::FILE_TRANSFER_PROTOCOL(m) = &f.message else {
                continue;
            };
            let Ok(p) = FtpPayload::decode(&m.payload) else {
                continue;
            };
            if p.seq != req.seq.wrapping_add(1)
                || p.req_opcode != opcode::BURST_READ_FILE
                || p.session != self.session
            {
                continue;
            }
            burst_over |= p.burst_complete != 0;
            if p.opcode == opcode::ACK {
                let (off, len) = (p.offset as usize, p.data.len());
                if len < MAX_DATA {
                    self.eof_at = Some(off + len);
                }
                if off == self.data.len() && len > 0 {
                    self.data.extend_from_slice(&p.data);
                    self.take_ahead();
                    // Progress: the burst is alive, so the wait starts again.
                    self.ch.attempts.progress();
                    self.ch.attempts.sent_s = Some(now_s);
                    self.ch.attempts.tries = 1;
                } else if off > self.data.len()
                    && off < self.data.len() + MAX_AHEAD * MAX_DATA
                    && len > 0
                {
                    self.ahead.insert(off, p.data);
                }
                continue;
            }
            let code = p
                .data
                .first()
                .and_then(|&c| FtpError::from_code(c))
                .unwrap_or(FtpError::Fail);
            match code {
                FtpError::Eof => {
                    let at = p.offset as usize;
                    self.eof_at = Some(if at > 0 { at } else { self.data.len() });
                }
                FtpError::UnknownCommand => {
                    // A vehicle without bursts: one chunk per request from here.
                    self.burst = false;
                    self.read_next();
                    return self.ch.poll(now_s, &Inbox::default(), out).err().map(Err);
                }
                code => {
                    let text = String::from_utf8_lossy(p.data.get(1..).unwrap_or(&[])).into_owned();
                    return Some(Err(nak_error(
                        &format!("download of {}", self.path),
                        code,
                        text,
                    )));
                }
            }
        }
        if burst_over || self.finished() {
            return self.next_read(now_s, out);
        }
        match self.ch.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.ch.attempts.no_answer("FTP BurstReadFile"))),
            Due::Send if !self.ahead.is_empty() => self.next_read(now_s, out),
            Due::Send => {
                // (Again) from the first byte missing, under a new sequence number so that
                // stragglers of the old burst are not taken for the new one.
                let off = self.data.len().min(u32::MAX as usize) as u32;
                self.ch.seq = self.ch.seq.wrapping_add(2);
                let r = FtpPayload::request(
                    self.ch.seq,
                    self.session,
                    opcode::BURST_READ_FILE,
                    off,
                    &[0u8; MAX_DATA],
                );
                out.push(r.to_message(self.ch.target.system, self.ch.target.component));
                self.ch.request = Some(r);
                None
            }
        }
    }

    /// Chunks kept aside that now continue the data.
    fn take_ahead(&mut self) {
        while let Some(d) = self.ahead.remove(&self.data.len()) {
            self.data.extend_from_slice(&d);
        }
        let held = self.data.len();
        self.ahead.retain(|&off, _| off > held);
    }

    fn finished(&self) -> bool {
        let end = self.eof_at.map_or(u64::MAX, |e| e as u64);
        self.data.len() as u64 >= self.size.unwrap_or(0).min(end)
    }

    /// After a burst: close when done, read the first gap if there is one, else the next
    /// burst.
    fn next_read(
        &mut self,
        now_s: f64,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<u8>, GcsError>> {
        if self.finished() {
            self.close();
        } else if let Some((&next, _)) = self.ahead.iter().next() {
            let off = self.data.len();
            self.gap_read = true;
            self.ch
                .ask_read(self.session, off as u32, (next - off).min(MAX_DATA));
        } else {
            self.read_next();
            if self.burst {
                // The burst request goes out through the retry path (new sequence number).
                self.ch.attempts.progress();
                return self.step_burst(now_s, &Inbox::default(), out);
            }
        }
        self.ch.poll(now_s, &Inbox::default(), out).err().map(Err)
    }
}

/// Chunks past a gap kept aside at most.
const MAX_AHEAD: usize = 64;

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
        if self.state == DownloadState::Reading && self.burst {
            return self.step_burst(now_s, inbox, out);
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
                if self.data.len() as u64 >= size {
                    self.close();
                } else {
                    self.read_next();
                    if self.burst {
                        return self.step_burst(now_s, &Inbox::default(), out);
                    }
                }
            }
            (DownloadState::Reading, FtpReply::Ack(p)) => {
                if p.offset as usize == self.data.len() {
                    self.data.extend_from_slice(&p.data);
                }
                if p.data.is_empty() || self.data.len() as u64 >= self.size.unwrap_or(0) {
                    self.close();
                } else {
                    self.read_next();
                }
            }
            (DownloadState::Reading, FtpReply::Nak(FtpError::Eof, _)) => self.close(),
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

/// The vehicle's CRC-32 of a file, or of its first `len` bytes (CalcFileCRC32; see
/// [`crate::ftp`] for the CRC and the length extension). `Ok(None)` when the file is shorter
/// than `len`.
#[derive(Debug, Clone)]
pub struct FtpCrc {
    ch: FtpChannel,
    path: String,
    len: u32,
    started: bool,
}

/// The vehicle computes a CRC at 4 MiB/s or more; each try waits for this rate at least.
const CRC_WAIT_BYTES_PER_S: f64 = 1024.0 * 1024.0;

impl FtpCrc {
    /// The CRC of the first `len` bytes of `path` (0: the whole file).
    pub fn new(target: Target, path: &str, len: u64, retry: Retry) -> Self {
        let len = len.min(u32::MAX as u64) as u32;
        let retry = Retry {
            timeout_s: retry.timeout_s + f64::from(len) / CRC_WAIT_BYTES_PER_S,
            ..retry
        };
        Self {
            ch: FtpChannel::new(target, retry),
            path: path.to_string(),
            len,
            started: false,
        }
    }
}

impl Exchange for FtpCrc {
    type Output = Option<u32>;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Option<u32>, GcsError>> {
        if !self.started {
            self.started = true;
            self.ch
                .ask(0, opcode::CALC_FILE_CRC32, self.len, self.path.as_bytes());
        }
        match self.ch.poll(now_s, inbox, out) {
            Err(e) => Some(Err(e)),
            Ok(None) => None,
            Ok(Some(FtpReply::Ack(p))) => match p.data.get(..4) {
                Some(b) => Some(Ok(Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))),
                None => Some(Err(GcsError::Protocol(format!(
                    "CalcFileCRC32 of {} answered with {} bytes",
                    self.path,
                    p.data.len()
                )))),
            },
            Ok(Some(FtpReply::Nak(FtpError::Eof, _))) => Some(Ok(None)),
            Ok(Some(FtpReply::Nak(code, text))) => {
                Some(Err(nak_error(&format!("CRC of {}", self.path), code, text)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_listing_with_odd_bytes_is_read_not_panicked_on() {
        let mut entries = Vec::new();
        // A kind byte that starts a multi-byte character, a bare non-UTF-8 byte, a skip
        // entry, a file with a non-ASCII name and a directory.
        let data = "é-odd\0\u{ff}\0Sgone\0Fflüge.mcap\t42\0Dlogs\0".as_bytes();
        let mut data = data.to_vec();
        data.extend_from_slice(&[0xC3, 0x00, b'F', 0xFF, b'\t', b'7', 0x00]);
        assert_eq!(list_entries(&data, &mut entries), 7);
        assert_eq!(
            entries,
            [
                DirEntry {
                    name: "flüge.mcap".into(),
                    size: 42,
                    is_dir: false
                },
                DirEntry {
                    name: "logs".into(),
                    size: 0,
                    is_dir: true
                },
                DirEntry {
                    name: "\u{fffd}".into(),
                    size: 7,
                    is_dir: false
                },
            ]
        );
    }
}
