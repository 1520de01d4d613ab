//! MAVLink FTP (FILE_TRANSFER_PROTOCOL): the payload codec, the vehicle's file store
//! ([`files`]), and the server that serves the mission file and the logs ([`server`]).
//!
//! What the vehicle serves:
//! - `/mission.toml`: read it to download the loaded mission; write it (CreateFile,
//!   WriteFile…, TerminateSession) to upload one. The text is validated against the
//!   vehicle and the parameters in force when the session is terminated; a refused mission
//!   answers the TerminateSession with a NAK (`Fail`, followed by the validation message
//!   as text in the NAK's data) and a STATUSTEXT with the same message, and nothing is
//!   loaded or stored.
//! - `/logs/`: ListDirectory, then OpenFileRO + ReadFile or BurstReadFile at any offset, so
//!   a download that lost its link resumes at the byte it has; CalcFileCRC32 checks what a
//!   ground station already holds.
//!
//! Subset implemented: None, TerminateSession, ResetSessions, ListDirectory, OpenFileRO,
//! ReadFile, BurstReadFile, CalcFileCRC32, CreateFile, WriteFile. Others (RemoveFile, …)
//! answer NAK `UnknownCommand`, as the protocol provides.
//!
//! Sessions are the client's: every reply carries the session id of its request (MAVProxy
//! and ArduPilot choose the id on the client side and route replies by it). One download
//! and one upload session at a time; opening another abandons the previous one of its kind
//! (a ground station that lost its link never terminates its session, and the vehicle has
//! one operator). A retransmitted request (same sequence number and content as the last
//! one) gets the same answer again without being executed twice.
//!
//! BurstReadFile streams ACKs of up to the request's size each from the offset, at the
//! link's bounded stream rate, [`BURST_PACKETS`] per request; the last one of a burst has
//! `burst_complete` set, and at the end of the file a burst ends early (a short last packet,
//! or a NAK `Eof` when the file ends on a packet boundary). CalcFileCRC32 answers the CRC-32
//! of the file the way ArduPilot and PX4 compute it (reflected polynomial 0xEDB88320, seed 0,
//! no final inversion: [`crc32`]). Our extension, which a stock client never triggers: a
//! request with a non-zero `offset` asks for the CRC of the first `offset` bytes only (NAK
//! `Eof` when the file is shorter), which is how a ground station verifies a partial
//! download before resuming it. Both run as bounded jobs between the link's other work, so a
//! CRC over a large log never holds up a control period.

pub mod files;
pub mod server;

pub use files::{DirEntry, DirectoryFiles, FileError, MemoryFiles, VehicleFiles};
pub use server::{FtpOutcome, FtpServer};

use mavlink::dialects::common::{FILE_TRANSFER_PROTOCOL_DATA, MavMessage};

/// Data bytes in one FTP payload (251 − 12 header bytes).
pub const MAX_DATA: usize = 239;
/// Largest mission text accepted (bytes): real missions are a few kB; the bound keeps an
/// upload from growing memory.
pub const MAX_UPLOAD: usize = 64 * 1024;
/// The mission file's path.
pub const MISSION_PATH: &str = "/mission.toml";
/// The log directory's path.
pub const LOG_DIR: &str = "/logs";
/// ACKs sent for one BurstReadFile request (at most 239 bytes each: 7.6 kB a burst).
pub const BURST_PACKETS: usize = 32;

/// FTP opcodes (request and response).
#[allow(missing_docs)]
pub mod opcode {
    pub const NONE: u8 = 0;
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const LIST_DIRECTORY: u8 = 3;
    pub const OPEN_FILE_RO: u8 = 4;
    pub const READ_FILE: u8 = 5;
    pub const CREATE_FILE: u8 = 6;
    pub const WRITE_FILE: u8 = 7;
    pub const REMOVE_FILE: u8 = 8;
    pub const CALC_FILE_CRC32: u8 = 14;
    pub const BURST_READ_FILE: u8 = 15;
    pub const ACK: u8 = 128;
    pub const NAK: u8 = 129;
}

/// FTP NAK error codes (first data byte of a NAK).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FtpError {
    /// Unknown failure (ours carries a message after the code).
    Fail = 1,
    /// errno in the next byte.
    FailErrno = 2,
    /// Bad `size` field.
    InvalidDataSize = 3,
    /// No such session.
    InvalidSession = 4,
    /// All sessions in use.
    NoSessionsAvailable = 5,
    /// Offset past the end.
    Eof = 6,
    /// Opcode not implemented.
    UnknownCommand = 7,
    /// The file exists.
    FileExists = 8,
    /// The file may not be written.
    FileProtected = 9,
    /// No such file.
    FileNotFound = 10,
}

impl FtpError {
    /// From the NAK's first data byte.
    pub fn from_code(c: u8) -> Option<Self> {
        use FtpError::*;
        [
            Fail,
            FailErrno,
            InvalidDataSize,
            InvalidSession,
            NoSessionsAvailable,
            Eof,
            UnknownCommand,
            FileExists,
            FileProtected,
            FileNotFound,
        ]
        .into_iter()
        .find(|e| *e as u8 == c)
    }
}

/// One FTP payload (the 251 bytes inside FILE_TRANSFER_PROTOCOL).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FtpPayload {
    /// Sequence number (a response carries the request's + 1).
    pub seq: u16,
    /// Session id.
    pub session: u8,
    /// Opcode.
    pub opcode: u8,
    /// For responses: the request's opcode.
    pub req_opcode: u8,
    /// Burst finished (burst reads only).
    pub burst_complete: u8,
    /// File offset or directory entry index.
    pub offset: u32,
    /// Data (at most [`MAX_DATA`] bytes).
    pub data: Vec<u8>,
}

impl FtpPayload {
    /// A request.
    pub fn request(seq: u16, session: u8, opcode: u8, offset: u32, data: &[u8]) -> Self {
        Self {
            seq,
            session,
            opcode,
            req_opcode: 0,
            burst_complete: 0,
            offset,
            data: data[..data.len().min(MAX_DATA)].to_vec(),
        }
    }

    /// Parse the 251 payload bytes; `size` larger than the data area is an error, not a
    /// panic.
    pub fn decode(p: &[u8; 251]) -> Result<Self, FtpError> {
        let size = p[4] as usize;
        if size > MAX_DATA {
            return Err(FtpError::InvalidDataSize);
        }
        Ok(Self {
            seq: u16::from_le_bytes([p[0], p[1]]),
            session: p[2],
            opcode: p[3],
            req_opcode: p[5],
            burst_complete: p[6],
            offset: u32::from_le_bytes([p[8], p[9], p[10], p[11]]),
            data: p[12..12 + size].to_vec(),
        })
    }

    /// The 251 payload bytes.
    pub fn encode(&self) -> [u8; 251] {
        let mut p = [0u8; 251];
        let n = self.data.len().min(MAX_DATA);
        p[0..2].copy_from_slice(&self.seq.to_le_bytes());
        p[2] = self.session;
        p[3] = self.opcode;
        p[4] = n as u8;
        p[5] = self.req_opcode;
        p[6] = self.burst_complete;
        p[8..12].copy_from_slice(&self.offset.to_le_bytes());
        p[12..12 + n].copy_from_slice(&self.data[..n]);
        p
    }

    /// As a FILE_TRANSFER_PROTOCOL message to `system`/`component`.
    pub fn to_message(&self, system: u8, component: u8) -> MavMessage {
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: system,
            target_component: component,
            payload: self.encode(),
        })
    }

    /// The data as a path or text (up to the first NUL).
    pub fn data_str(&self) -> String {
        let end = self
            .data
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.data.len());
        String::from_utf8_lossy(&self.data[..end]).into_owned()
    }
}

/// True for opcodes that only read.
pub fn is_read_only(opcode: u8) -> bool {
    use opcode::*;
    matches!(
        opcode,
        NONE | LIST_DIRECTORY | OPEN_FILE_RO | READ_FILE | BURST_READ_FILE | CALC_FILE_CRC32
    )
}

/// The ACK of `req` in `session` at `offset` with `data`.
pub fn ack(req: &FtpPayload, session: u8, offset: u32, data: Vec<u8>) -> FtpPayload {
    FtpPayload {
        seq: req.seq.wrapping_add(1),
        session,
        opcode: opcode::ACK,
        req_opcode: req.opcode,
        burst_complete: 0,
        offset,
        data,
    }
}

/// A NAK for `req` with `error` and, for `Fail`, a message the GCS can show.
pub fn nak(req: &FtpPayload, error: FtpError, message: &str) -> FtpPayload {
    let mut data = vec![error as u8];
    if error == FtpError::Fail {
        data.extend_from_slice(&message.as_bytes()[..message.len().min(MAX_DATA - 1)]);
    }
    FtpPayload {
        seq: req.seq.wrapping_add(1),
        session: req.session,
        opcode: opcode::NAK,
        req_opcode: req.opcode,
        burst_complete: 0,
        offset: 0,
        data,
    }
}

pub(crate) fn file_nak(req: &FtpPayload, e: &FileError) -> FtpPayload {
    match e {
        FileError::NotFound(_) => nak(req, FtpError::FileNotFound, ""),
        FileError::Protected(_) => nak(req, FtpError::FileProtected, ""),
        FileError::Io(m) => nak(req, FtpError::Fail, m),
    }
}

/// One step of MAVLink FTP's CRC-32 over `bytes`, continuing from `crc` (0 to start): the
/// reflected table of polynomial 0xEDB88320 run from the seed as it is, with no inversion at
/// either end, as ArduPilot's `crc_crc32` and PX4's `crc32part` do (so not zlib's value).
pub fn crc32(mut crc: u32, bytes: &[u8]) -> u32 {
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            // Shift right; fold in the polynomial when the bit shifted out was set.
            crc = (crc >> 1) ^ (0xEDB8_8320 & 0u32.wrapping_sub(crc & 1));
        }
    }
    crc
}
