//! The vehicle's FTP server: the client's sessions, and the reply to each request.
//!
//! Requests that produce more than one reply or more work than one period allows
//! (BurstReadFile, CalcFileCRC32) come back as an [`FtpOutcome`] for the link to run as a
//! bounded job; everything else is answered at once.

use super::files::{DirEntry, VehicleFiles};
use super::{FtpError, FtpPayload, MAX_DATA, MAX_UPLOAD, MISSION_PATH, ack, file_nak, nak, opcode};

/// What a session is doing, under the id the client gave it.
#[derive(Debug, Clone)]
enum Session {
    Read { id: u8, path: String },
    Write { id: u8, path: String, buf: Vec<u8> },
}

impl Session {
    fn id(&self) -> u8 {
        match self {
            Session::Read { id, .. } | Session::Write { id, .. } => *id,
        }
    }
}

/// What the server asks of the link after a request.
#[derive(Debug, Clone, PartialEq)]
pub enum FtpOutcome {
    /// Nothing beyond the reply.
    Done,
    /// A complete upload of `path` waits to be validated; the link answers the request
    /// with [`FtpServer::finish_upload`].
    Upload {
        /// The path written.
        path: String,
        /// Its bytes.
        data: Vec<u8>,
    },
    /// A BurstReadFile: the link streams the ACKs (see the module documentation of
    /// [`crate::ftp`]).
    Burst {
        /// The file of the request's read session.
        path: String,
        /// Bytes per ACK (the request's size; 0 asks for as many as fit).
        packet: usize,
    },
    /// A CalcFileCRC32: the link computes it in bounded steps and answers with
    /// [`crc_reply`].
    Crc {
        /// The file.
        path: String,
        /// Bytes to cover (None: the whole file).
        len: Option<u64>,
    },
}

/// The vehicle's FTP server: sessions, and the reply to each request.
#[derive(Debug, Clone, Default)]
pub struct FtpServer {
    read: Option<Session>,
    write: Option<Session>,
    /// The last request and our answer, for retransmissions. The whole request is
    /// compared, not just its sequence number: every new client starts counting from the
    /// same number, and a different request with a reused number must be executed.
    last: Option<(FtpPayload, FtpPayload)>,
    pending: Option<FtpPayload>,
}

/// The ACK of a CalcFileCRC32 request: the CRC, little-endian, in the request's session.
pub fn crc_reply(req: &FtpPayload, crc: u32) -> FtpPayload {
    ack(req, req.session, 0, crc.to_le_bytes().to_vec())
}

impl FtpServer {
    /// A server with no sessions.
    pub fn new() -> Self {
        Self::default()
    }

    /// Answer `req`. When the outcome is [`FtpOutcome::Upload`], no reply is returned yet:
    /// validate the data and call [`FtpServer::finish_upload`]; for [`FtpOutcome::Burst`]
    /// and [`FtpOutcome::Crc`] the link makes the replies.
    pub fn handle(
        &mut self,
        req: &FtpPayload,
        files: &mut dyn VehicleFiles,
    ) -> (Option<FtpPayload>, FtpOutcome) {
        if let Some((last_req, reply)) = &self.last
            && last_req == req
        {
            return (Some(reply.clone()), FtpOutcome::Done);
        }
        let (reply, outcome) = self.execute(req, files);
        match (&reply, &outcome) {
            (Some(r), _) => self.last = Some((req.clone(), r.clone())),
            (None, FtpOutcome::Upload { .. }) => self.pending = Some(req.clone()),
            // A repeated burst or CRC request just runs again.
            (None, _) => {}
        }
        (reply, outcome)
    }

    /// The reply to the upload held by the last [`FtpOutcome::Upload`]: ACK when
    /// `result` is Ok, else NAK `Fail` with the message.
    pub fn finish_upload(&mut self, result: Result<(), String>) -> Option<FtpPayload> {
        let req = self.pending.take()?;
        let reply = match result {
            Ok(()) => ack(&req, req.session, 0, Vec::new()),
            Err(m) => nak(&req, FtpError::Fail, &m),
        };
        self.last = Some((req, reply.clone()));
        Some(reply)
    }

    /// The file of read session `id`, if open.
    pub fn read_path(&self, id: u8) -> Option<&str> {
        match &self.read {
            Some(Session::Read { id: i, path }) if *i == id => Some(path),
            _ => None,
        }
    }

    fn execute(
        &mut self,
        req: &FtpPayload,
        files: &mut dyn VehicleFiles,
    ) -> (Option<FtpPayload>, FtpOutcome) {
        use opcode::*;
        let done = |p| (Some(p), FtpOutcome::Done);
        match req.opcode {
            NONE => done(ack(req, req.session, 0, Vec::new())),
            RESET_SESSIONS => {
                self.read = None;
                self.write = None;
                done(ack(req, req.session, 0, Vec::new()))
            }
            TERMINATE_SESSION => {
                let read = self.read.as_ref().is_some_and(|s| s.id() == req.session);
                let write = self.write.as_ref().is_some_and(|s| s.id() == req.session);
                if read {
                    self.read = None;
                }
                if write && let Some(Session::Write { path, buf, .. }) = self.write.take() {
                    return (None, FtpOutcome::Upload { path, data: buf });
                }
                if read {
                    done(ack(req, req.session, 0, Vec::new()))
                } else {
                    done(nak(req, FtpError::InvalidSession, ""))
                }
            }
            LIST_DIRECTORY => done(list(req, files)),
            OPEN_FILE_RO => {
                let path = req.data_str();
                let size = match files.size(&path) {
                    Ok(s) => s,
                    Err(e) => return done(file_nak(req, &e)),
                };
                self.read = Some(Session::Read {
                    id: req.session,
                    path,
                });
                let size = (size.min(u32::MAX as u64) as u32).to_le_bytes().to_vec();
                done(ack(req, req.session, 0, size))
            }
            READ_FILE => {
                let Some(path) = self.read_path(req.session) else {
                    return done(nak(req, FtpError::InvalidSession, ""));
                };
                // The request's size field is the byte count wanted (0: as many as fit).
                let want = match req.data.len() {
                    0 => MAX_DATA,
                    n => n,
                };
                let mut buf = [0u8; MAX_DATA];
                match files.read_at(path, req.offset as u64, &mut buf[..want]) {
                    Ok(0) => done(nak(req, FtpError::Eof, "")),
                    Ok(n) => done(ack(req, req.session, req.offset, buf[..n].to_vec())),
                    Err(e) => done(file_nak(req, &e)),
                }
            }
            BURST_READ_FILE => match self.read_path(req.session) {
                None => done(nak(req, FtpError::InvalidSession, "")),
                Some(path) => (
                    None,
                    FtpOutcome::Burst {
                        path: path.to_string(),
                        packet: match req.data.len() {
                            0 => MAX_DATA,
                            n => n,
                        },
                    },
                ),
            },
            CALC_FILE_CRC32 => {
                let path = req.data_str();
                match files.size(&path) {
                    Err(e) => done(file_nak(req, &e)),
                    Ok(size) if req.offset as u64 > size => done(nak(req, FtpError::Eof, "")),
                    Ok(_) => (
                        None,
                        FtpOutcome::Crc {
                            path,
                            len: (req.offset > 0).then_some(req.offset as u64),
                        },
                    ),
                }
            }
            CREATE_FILE => {
                let path = req.data_str();
                if path != MISSION_PATH {
                    return done(nak(
                        req,
                        FtpError::Fail,
                        &format!("only {MISSION_PATH} can be written"),
                    ));
                }
                self.write = Some(Session::Write {
                    id: req.session,
                    path,
                    buf: Vec::new(),
                });
                done(ack(req, req.session, 0, Vec::new()))
            }
            WRITE_FILE => {
                let Some(Session::Write { id, buf, .. }) = &mut self.write else {
                    return done(nak(req, FtpError::InvalidSession, ""));
                };
                if *id != req.session {
                    return done(nak(req, FtpError::InvalidSession, ""));
                }
                let off = req.offset as usize;
                let end = off.saturating_add(req.data.len());
                // Writes come in order (resent ones overlap what is there); a gap would
                // mean zeros in a text file, so it is refused rather than filled.
                if off > buf.len() {
                    return done(nak(req, FtpError::Fail, "write past the end of the file"));
                }
                if end > MAX_UPLOAD {
                    return done(nak(
                        req,
                        FtpError::Fail,
                        &format!("mission file larger than {MAX_UPLOAD} bytes"),
                    ));
                }
                if end > buf.len() {
                    buf.resize(end, 0);
                }
                buf[off..end].copy_from_slice(&req.data);
                done(ack(req, req.session, req.offset, Vec::new()))
            }
            _ => done(nak(req, FtpError::UnknownCommand, "")),
        }
    }
}

/// ListDirectory: the entries from the request's offset that fit in one payload.
fn list(req: &FtpPayload, files: &mut dyn VehicleFiles) -> FtpPayload {
    let dir = req.data_str();
    let dir = if dir.is_empty() { "/".to_string() } else { dir };
    let mut entries = match files.list(&dir) {
        Ok(e) => e,
        Err(e) => return file_nak(req, &e),
    };
    if dir == "/" && !entries.iter().any(|e| e.name == "logs") {
        // The log directory exists in the protocol's view even before the store has it.
        entries.push(DirEntry {
            name: "logs".into(),
            size: 0,
            is_dir: true,
        });
    }
    let start = req.offset as usize;
    if start >= entries.len() {
        return nak(req, FtpError::Eof, "");
    }
    let mut data = Vec::new();
    for e in &entries[start..] {
        let item = if e.is_dir {
            format!("D{}\0", e.name)
        } else {
            format!("F{}\t{}\0", e.name, e.size)
        };
        if data.len() + item.len() > MAX_DATA {
            break;
        }
        data.extend_from_slice(item.as_bytes());
    }
    if data.is_empty() {
        // An entry too long for one payload: skip it rather than loop forever.
        data.extend_from_slice(b"S\0");
    }
    ack(req, req.session, req.offset, data)
}
