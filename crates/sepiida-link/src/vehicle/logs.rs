//! The LOG_* protocol, so that a stock client (MAVProxy `log list`, `log download`, QGroundControl's
//! log download page) lists and downloads the flight logs in `/logs` without MAVLink FTP.
//!
//! - LOG_REQUEST_LIST → one LOG_ENTRY per log with an id in the range (a stream to the
//!   requester); with no logs, one LOG_ENTRY with `num_logs` 0. Ids are the logs' order by
//!   flight number (`flight-<n>.mcap`, then other names by name), from 1, so a new flight
//!   never renumbers the older ones. `time_utc` is 0: the vehicle has no calendar clock it
//!   can trust.
//! - LOG_REQUEST_DATA → LOG_DATA chunks of 90 bytes from `ofs` for `count` bytes (or to the
//!   end of the file), streamed; a chunk shorter than 90 bytes, empty when the file ends on
//!   a chunk boundary, marks the end of the log. A live log is served as far as its last
//!   whole chunk, like over FTP. An unknown id is answered with a STATUSTEXT.
//! - LOG_REQUEST_END stops the requester's download; LOG_ERASE is refused with a STATUSTEXT
//!   (logs are removed on the vehicle, not over the link).

use super::streams::{Job, JobClass};
use super::{RepeatKind, Request, VehicleLink};
use crate::ftp::{LOG_DIR, VehicleFiles};
use mavlink::dialects::common::*;

/// Bytes in one LOG_DATA.
pub const LOG_DATA_LEN: usize = 90;

/// A flight log as the LOG_* protocol numbers it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogFile {
    /// Its id (1, 2, …).
    pub id: u16,
    /// Its name in `/logs`.
    pub name: String,
    /// Its size (bytes).
    pub size: u64,
}

/// The logs in `/logs`, numbered (see the module documentation); none when the folder
/// cannot be listed.
pub fn log_files(files: &dyn VehicleFiles) -> Vec<LogFile> {
    let mut entries: Vec<_> = files
        .list(LOG_DIR)
        .unwrap_or_default()
        .into_iter()
        .filter(|e| !e.is_dir)
        .collect();
    let flight = |name: &str| -> Option<u64> {
        name.strip_prefix("flight-")?
            .strip_suffix(".mcap")?
            .parse()
            .ok()
    };
    entries.sort_by(|a, b| {
        let key = |n: &str| (flight(n).unwrap_or(u64::MAX), n.to_string());
        key(&a.name).cmp(&key(&b.name))
    });
    entries
        .into_iter()
        .take(u16::MAX as usize - 1)
        .enumerate()
        .map(|(i, e)| LogFile {
            id: i as u16 + 1,
            name: e.name,
            size: e.size,
        })
        .collect()
}

impl<P: Copy + PartialEq> VehicleLink<P> {
    pub(super) fn log_list(
        &mut self,
        rq: &Request<P>,
        r: &LOG_REQUEST_LIST_DATA,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "LOG_REQUEST_LIST", out);
        }
        let all = log_files(files);
        let count = all.len() as u16;
        let last_id = all.last().map_or(0, |l| l.id);
        let logs: Vec<LogFile> = all
            .into_iter()
            .filter(|l| l.id >= r.start && l.id <= r.end)
            .collect();
        self.start_stream(
            rq,
            Job::LogList {
                logs,
                next: 0,
                count,
                last_id,
            },
        );
    }

    pub(super) fn log_data(
        &mut self,
        rq: &Request<P>,
        r: &LOG_REQUEST_DATA_DATA,
        files: &mut dyn VehicleFiles,
        out: &mut Vec<MavMessage>,
    ) {
        if !rq.reads_ok {
            return self.refuse_unsigned(rq.now_s, "LOG_REQUEST_DATA", out);
        }
        let Some(log) = log_files(files).into_iter().find(|l| l.id == r.id) else {
            return self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("no log with id {} (LOG_REQUEST_LIST lists them)", r.id),
                out,
            );
        };
        let next = u64::from(r.ofs);
        self.start_stream(
            rq,
            Job::LogData {
                id: log.id,
                path: format!("{LOG_DIR}/{}", log.name),
                next,
                end: next.saturating_add(u64::from(r.count)),
            },
        );
    }

    pub(super) fn log_end(&mut self, rq: &Request<P>) {
        if rq.reads_ok {
            self.streams.stop(rq.from, JobClass::LogData);
        }
    }

    pub(super) fn log_erase(&mut self, rq: &Request<P>, out: &mut Vec<MavMessage>) {
        if !rq.signed {
            return self.refuse_unsigned(rq.now_s, "LOG_ERASE", out);
        }
        self.text_limited(
            rq.now_s,
            RepeatKind::LogErase,
            MavSeverity::MAV_SEVERITY_WARNING,
            "logs are not erased over the link: remove them from the vehicle's data folder",
            out,
        );
    }
}
