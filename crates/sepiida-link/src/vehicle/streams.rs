//! Answers that take many frames, sent as bounded streams to the peer that asked.
//!
//! A parameter list, a log listing, a log download, an FTP burst and a CRC are jobs. At most
//! [`MAX_JOBS`] run at once, round-robin, within one budget for all of them
//! ([`LinkBudget::stream_frames_per_s`](super::LinkBudget), and bytes per second for CRCs),
//! so no request, however often repeated or from however many ports, makes the vehicle send
//! more than that. A request from the same peer and sender for the same kind of job restarts
//! it in place; a new one takes the slot of the oldest, but an unsigned request never takes
//! the slot of a signed requester's job (with a key, the operator's download cannot be
//! cancelled by someone without it).

use super::logs::{LOG_DATA_LEN, LogFile};
use super::{LinkBudget, Sender, TokenBucket};
use crate::ftp::server::crc_reply;
use crate::ftp::{self, FtpError, FtpPayload, VehicleFiles, crc32, opcode};
use crate::mapping;
use mavlink::dialects::common::*;
use sepiida_fsw::FlightSoftware;
use sepiida_fsw::params::SPECS;

/// Jobs at once.
pub(super) const MAX_JOBS: usize = 4;
/// Bytes a CRC job reads in one step.
const CRC_STEP: usize = 4096;

/// Kinds of job: one of each kind per peer and sender.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum JobClass {
    Params,
    LogList,
    LogData,
    Ftp,
}

/// One job and where it stands.
#[derive(Debug, Clone)]
pub(super) enum Job {
    /// PARAM_VALUE for every parameter from `next`.
    Params { next: usize },
    /// LOG_ENTRY for each of `logs` from `next`; `count` and `last_id` describe them all.
    LogList {
        logs: Vec<LogFile>,
        next: usize,
        count: u16,
        last_id: u16,
    },
    /// LOG_DATA of log `id` from byte `next` to `end` (or the end of the file).
    LogData {
        id: u16,
        path: String,
        next: u64,
        end: u64,
    },
    /// An FTP burst: up to `left` ACKs of `packet` bytes from `next`.
    Burst {
        req: FtpPayload,
        path: String,
        packet: usize,
        next: u32,
        left: usize,
    },
    /// An FTP CRC over `path` up to `end` (None: the whole file), `crc` so far.
    Crc {
        req: FtpPayload,
        path: String,
        next: u64,
        end: Option<u64>,
        crc: u32,
    },
}

impl Job {
    fn class(&self) -> JobClass {
        match self {
            Job::Params { .. } => JobClass::Params,
            Job::LogList { .. } => JobClass::LogList,
            Job::LogData { .. } => JobClass::LogData,
            Job::Burst { .. } | Job::Crc { .. } => JobClass::Ftp,
        }
    }
}

/// A job, whom it is for, and when it started (for choosing whom to replace).
#[derive(Debug, Clone)]
struct Active<P> {
    to: P,
    sender: Sender,
    signed: bool,
    job: Job,
    started: u64,
}

/// What one step of a job did.
struct Step {
    msg: Option<MavMessage>,
    done: bool,
}

/// The jobs and their budget.
#[derive(Debug, Clone)]
pub(super) struct Streams<P> {
    active: Vec<Active<P>>,
    frames: TokenBucket,
    crc_bytes: TokenBucket,
    started: u64,
    turn: usize,
}

impl<P: Copy + PartialEq> Streams<P> {
    pub(super) fn new(b: &LinkBudget) -> Self {
        Self {
            active: Vec::with_capacity(MAX_JOBS),
            frames: TokenBucket::new(b.stream_frames_per_s, b.stream_burst),
            crc_bytes: TokenBucket::new(b.crc_bytes_per_s, 64.0 * 1024.0),
            started: 0,
            turn: 0,
        }
    }

    pub(super) fn len(&self) -> usize {
        self.active.len()
    }

    /// Start `job` for `to`/`sender`; false when every slot is taken by jobs this request
    /// may not replace.
    pub(super) fn start(&mut self, to: P, sender: Sender, signed: bool, job: Job) -> bool {
        self.started += 1;
        let new = Active {
            to,
            sender,
            signed,
            started: self.started,
            job,
        };
        let class = new.job.class();
        if let Some(a) = self
            .active
            .iter_mut()
            .find(|a| a.to == to && a.sender == sender && a.job.class() == class)
        {
            *a = new;
            return true;
        }
        if self.active.len() < MAX_JOBS {
            self.active.push(new);
            return true;
        }
        let victim = (0..self.active.len())
            .filter(|&i| signed || !self.active[i].signed)
            .min_by_key(|&i| self.active[i].started);
        match victim {
            Some(i) => {
                self.active[i] = new;
                true
            }
            None => false,
        }
    }

    /// Stop `to`'s jobs of `class`.
    pub(super) fn stop(&mut self, to: P, class: JobClass) {
        self.active
            .retain(|a| !(a.to == to && a.job.class() == class));
    }

    /// A CRC job for exactly this request is running for `to`.
    pub(super) fn has_crc(&self, to: P, req: &FtpPayload) -> bool {
        self.active
            .iter()
            .any(|a| a.to == to && matches!(&a.job, Job::Crc { req: r, .. } if r == req))
    }

    /// Run the jobs round-robin while the budget lasts; the messages go to `out` with
    /// their peer.
    pub(super) fn run(
        &mut self,
        now_s: f64,
        fsw: &FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<(P, MavMessage)>,
    ) {
        self.frames.refill(now_s);
        self.crc_bytes.refill(now_s);
        let mut idle_in_a_row = 0;
        while !self.active.is_empty() && idle_in_a_row < self.active.len() {
            self.turn %= self.active.len();
            let i = self.turn;
            let is_crc = matches!(self.active[i].job, Job::Crc { .. });
            let can = if is_crc {
                self.crc_bytes.available() > 0
            } else {
                self.frames.available() > 0
            };
            if !can {
                idle_in_a_row += 1;
                self.turn += 1;
                continue;
            }
            idle_in_a_row = 0;
            let sender = self.active[i].sender;
            let step = if is_crc {
                let n = self.crc_bytes.available().min(CRC_STEP);
                let (step, used) = crc_step(&mut self.active[i].job, sender, n, files);
                self.crc_bytes.take(used.max(1));
                if step.msg.is_some() {
                    self.frames.take(1);
                }
                step
            } else {
                self.frames.take(1);
                step(&mut self.active[i].job, sender, fsw, files)
            };
            if let Some(m) = step.msg {
                out.push((self.active[i].to, m));
            }
            if step.done {
                self.active.remove(i);
            } else {
                self.turn += 1;
            }
        }
    }
}

/// One frame of a job that sends frames.
fn step(job: &mut Job, to: Sender, fsw: &FlightSoftware, files: &mut dyn VehicleFiles) -> Step {
    match job {
        Job::Params { next } => {
            let n = SPECS.len();
            let Some(spec) = SPECS.get(*next) else {
                return Step {
                    msg: None,
                    done: true,
                };
            };
            let v = fsw.params().get(spec.name).unwrap_or(spec.default);
            let msg = mapping::param_value(spec, v, *next, n);
            *next += 1;
            Step {
                msg: Some(msg),
                done: *next >= n,
            }
        }
        Job::LogList {
            logs,
            next,
            count,
            last_id,
        } => {
            let entry = logs.get(*next);
            let msg = MavMessage::LOG_ENTRY(LOG_ENTRY_DATA {
                // The vehicle has no calendar clock it can trust: time unknown (0).
                time_utc: 0,
                size: entry.map_or(0, |e| e.size.min(u32::MAX as u64) as u32),
                id: entry.map_or(0, |e| e.id),
                num_logs: *count,
                last_log_num: *last_id,
            });
            *next += 1;
            Step {
                msg: Some(msg),
                done: *next >= logs.len(),
            }
        }
        Job::LogData {
            id,
            path,
            next,
            end,
        } => {
            let want = (*end - *next).min(LOG_DATA_LEN as u64) as usize;
            let mut data = [0u8; LOG_DATA_LEN];
            // A read error ends the log like its end does: the client sees a short file
            // and can ask again; the bytes it has are right.
            let n = files.read_at(path, *next, &mut data[..want]).unwrap_or(0);
            let msg = MavMessage::LOG_DATA(LOG_DATA_DATA {
                ofs: (*next).min(u32::MAX as u64) as u32,
                id: *id,
                count: n as u8,
                data,
            });
            *next += n as u64;
            // A chunk shorter than 90 bytes (an empty one when the file ends on a chunk
            // boundary) is how a client knows the log ended.
            Step {
                msg: Some(msg),
                done: n < LOG_DATA_LEN || *next >= *end,
            }
        }
        Job::Burst {
            req,
            path,
            packet,
            next,
            left,
        } => {
            let mut buf = [0u8; ftp::MAX_DATA];
            let want = (*packet).clamp(1, ftp::MAX_DATA);
            let mut reply = match files.read_at(path, u64::from(*next), &mut buf[..want]) {
                Ok(0) => {
                    let mut r = ftp::nak(req, FtpError::Eof, "");
                    r.offset = *next;
                    r.burst_complete = 1;
                    *left = 0;
                    r
                }
                Ok(n) => {
                    let mut r = ftp::ack(req, req.session, *next, buf[..n].to_vec());
                    *next = next.saturating_add(n as u32);
                    *left = left.saturating_sub(1);
                    if *left == 0 || n < want {
                        r.burst_complete = 1;
                        *left = 0;
                    }
                    r
                }
                Err(e) => {
                    let mut r = ftp::file_nak(req, &e);
                    r.burst_complete = 1;
                    *left = 0;
                    r
                }
            };
            reply.req_opcode = opcode::BURST_READ_FILE;
            Step {
                msg: Some(reply.to_message(to.system, to.component)),
                done: *left == 0,
            }
        }
        // CRC jobs run in crc_step.
        Job::Crc { .. } => Step {
            msg: None,
            done: true,
        },
    }
}

/// Up to `max` bytes of a CRC job; returns the step and the bytes read.
fn crc_step(job: &mut Job, to: Sender, max: usize, files: &mut dyn VehicleFiles) -> (Step, usize) {
    let Job::Crc {
        req,
        path,
        next,
        end,
        crc,
    } = job
    else {
        return (
            Step {
                msg: None,
                done: true,
            },
            0,
        );
    };
    let want = end.map_or(max as u64, |e| (e - *next).min(max as u64)) as usize;
    let mut buf = vec![0u8; want];
    let reply_to = |p: FtpPayload| p.to_message(to.system, to.component);
    match files.read_at(path, *next, &mut buf) {
        Err(e) => (
            Step {
                msg: Some(reply_to(ftp::file_nak(req, &e))),
                done: true,
            },
            0,
        ),
        Ok(n) => {
            *crc = crc32(*crc, &buf[..n]);
            *next += n as u64;
            let reached = end.is_some_and(|e| *next >= e);
            let eof = n < want || want == 0;
            let msg = if reached || (eof && end.is_none()) {
                Some(reply_to(crc_reply(req, *crc)))
            } else if eof {
                // The file became shorter than the length asked for.
                Some(reply_to(ftp::nak(req, FtpError::Eof, "")))
            } else {
                None
            };
            (
                Step {
                    done: msg.is_some(),
                    msg,
                },
                n,
            )
        }
    }
}
