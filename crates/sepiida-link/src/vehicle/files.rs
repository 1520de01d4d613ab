//! Files over MAVLink FTP: the requests go to [`crate::ftp::FtpServer`]; an uploaded mission is
//! validated and loaded here.

use super::streams::{Job, JobClass};
use super::{Request, VehicleLink};
use crate::ftp::{self, FtpError, FtpOutcome, FtpPayload, VehicleFiles, opcode};
use mavlink::dialects::common::*;
use sepiida_fsw::{FlightSoftware, Mission};

impl<P: Copy + PartialEq> VehicleLink<P> {
    pub(super) fn ftp(
        &mut self,
        rq: &Request<P>,
        f: &FILE_TRANSFER_PROTOCOL_DATA,
        fsw: &mut FlightSoftware,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) {
        let to = rq.sender;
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
                out.push(ftp::nak(&bad, e, "").to_message(to.system, to.component));
                return;
            }
        };
        let allowed = if ftp::is_read_only(req.opcode) {
            rq.reads_ok
        } else {
            rq.signed
        };
        if !allowed {
            self.refuse_unsigned(rq.now_s, "FTP write", out);
            let reply = ftp::nak(&req, FtpError::Fail, "signing required");
            out.push(reply.to_message(to.system, to.component));
            return;
        }
        if matches!(
            req.opcode,
            opcode::TERMINATE_SESSION | opcode::RESET_SESSIONS
        ) {
            // A closed session's burst or CRC stops with it.
            self.streams.stop(rq.from, JobClass::Ftp);
        }
        let (reply, outcome) = self.ftp.handle(&req, files);
        let reply = match outcome {
            FtpOutcome::Done => reply,
            FtpOutcome::Upload { path, data } => {
                let result = self.accept_upload(&path, &data, fsw, files, out);
                self.ftp.finish_upload(result)
            }
            FtpOutcome::Burst { path, packet } => {
                let job = Job::Burst {
                    next: req.offset,
                    left: ftp::BURST_PACKETS,
                    packet,
                    path,
                    req: req.clone(),
                };
                if self.start_stream(rq, job) {
                    None
                } else {
                    Some(ftp::nak(&req, FtpError::NoSessionsAvailable, ""))
                }
            }
            FtpOutcome::Crc { path, len } => {
                // A retransmitted request while its CRC is still being computed: let it
                // finish (a large log takes a few seconds) rather than start again.
                let running = self.streams.has_crc(rq.from, &req);
                let job = Job::Crc {
                    path,
                    next: 0,
                    end: len,
                    crc: 0,
                    req: req.clone(),
                };
                if running || self.start_stream(rq, job) {
                    None
                } else {
                    Some(ftp::nak(&req, FtpError::NoSessionsAvailable, ""))
                }
            }
        };
        if let Some(r) = reply {
            out.push(r.to_message(to.system, to.component));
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
                    &crate::mapping::mission_loaded_text(&name, steps),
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
