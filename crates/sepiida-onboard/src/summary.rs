//! The summary `sepiida fly` prints at exit: `label  value` lines, the label column as wide
//! as in `sepiida sitl`'s summary.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use sepiida_link::LinkStats;

use super::control::LoopReport;
use super::data_dir::StorageReport;
use super::net::ReceiveStats;

const LABEL_WIDTH: usize = 20;

pub struct Inputs<'a> {
    /// What flew: "sim (…)" or "hardware (…)".
    pub plant: &'a str,
    pub listen: std::net::SocketAddr,
    /// LOOP_HZ at the start (the report has the one at the end).
    pub loop_hz_start: f64,
    pub report: &'a LoopReport,
    pub link: LinkStats,
    pub receive: ReceiveStats,
    pub send_errors: u64,
    /// Datagrams still queued when the loop stopped.
    pub left_in_queue: usize,
    pub log_path: &'a Path,
    pub storage: &'a StorageReport,
    pub actuators: &'a [String],
}

/// The loop rate at the end, and the one at the start when LOOP_HZ was changed in flight.
pub fn loop_rate(start_hz: f64, end_hz: f64) -> String {
    if start_hz == end_hz {
        format!("{end_hz} Hz")
    } else {
        format!("{end_hz} Hz (LOOP_HZ changed in flight; {start_hz} Hz at the start)")
    }
}

fn ms(d: Duration) -> String {
    format!("{:.3} ms", d.as_secs_f64() * 1e3)
}

pub fn text(i: &Inputs<'_>) -> String {
    let r = i.report;
    let mut s = String::new();
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "{label:<LABEL_WIDTH$}{value}");
    };
    line("flew", i.plant.to_string());
    line(
        "ended",
        if r.failure.is_some() {
            "the plant failed (see the error below)".into()
        } else if r.stopped_by_signal {
            "stop requested (SIGINT/SIGTERM)".into()
        } else {
            "--duration reached".into()
        },
    );
    line("wall time", format!("{:.2} s", r.wall.as_secs_f64()));
    line("cycles", format!("{}", r.cycles));
    line(
        "loop rate",
        format!(
            "{}, {}",
            loop_rate(i.loop_hz_start, r.loop_hz),
            r.scheduling
        ),
    );
    line(
        "host overruns",
        format!(
            "{} ({} from the loop's own work taking over a period of CPU time, {} from the host running something else)",
            r.host_overruns,
            r.work_overruns,
            r.host_overruns - r.work_overruns
        ),
    );
    line("skipped deadlines", format!("{}", r.skipped_deadlines));
    line(
        "missed deadlines",
        format!(
            "{} (the flight software's own counter)",
            r.last.as_ref().map_or(0, |rec| rec.missed_deadlines)
        ),
    );
    line(
        "cycle time",
        format!(
            "mean {}, worst {} (wall; link work per period worst {}; the loop's own work per \
             period worst {} of thread CPU time, {} with what the kernel charged the thread \
             between)",
            ms(r.cycle_mean()),
            ms(r.cycle_worst),
            ms(r.link_worst),
            ms(r.work_cpu_worst),
            ms(r.thread_cpu_worst)
        ),
    );
    line(
        "start lateness",
        format!("worst {}", ms(r.worst_start_late)),
    );
    if let Some(rec) = &r.last {
        line(
            "final state",
            format!(
                "{} at t {:.2} s, depth {:.2} m, pitch {:.1}°",
                rec.mode,
                rec.t_s,
                rec.depth.depth_m,
                rec.pitch.pitch_rad.to_degrees()
            ),
        );
    }
    let rx = &i.receive;
    line(
        "datagrams",
        format!(
            "{} received, {} handled, {} dropped by a full queue, {} oversize, {} left queued, {} socket errors",
            rx.datagrams,
            r.datagrams_handled,
            rx.dropped_full,
            rx.oversize,
            i.left_in_queue,
            rx.errors
        ),
    );
    line(
        "link budget",
        format!(
            "{} cycles ended their link work with datagrams queued; {} datagrams dropped stale \
             (queued over 1 s); {} cut by the frame budget ({} bytes unread)",
            r.budget_cut_cycles,
            r.stale_datagrams,
            i.link.over_budget_datagrams,
            i.link.over_budget_bytes
        ),
    );
    let l = &i.link;
    line(
        "frames in",
        format!(
            "{} ({} bytes); {} CRC errors, {} unknown messages, {} malformed, {} truncated, {} garbage bytes",
            l.frames_in,
            l.bytes_in,
            l.crc_errors,
            l.unknown_messages,
            l.malformed,
            l.truncated,
            l.garbage_bytes
        ),
    );
    line(
        "refused",
        format!(
            "{} bad signatures, {} replayed, {} stamped too far ahead, {} unsigned, {} unsupported \
             flags, {} not for us",
            l.bad_signatures,
            l.replayed,
            l.future,
            l.unsigned_refused,
            l.unsupported_flags,
            l.not_for_us
        ),
    );
    line(
        "frames out",
        format!(
            "{} ({} bytes), {} of them streamed to a requester; {} send errors",
            l.frames_out, l.bytes_out, r.stream_frames, i.send_errors
        ),
    );
    line(
        "peers",
        format!(
            "{} heard in the last 10 s, {} evicted, {} not taken (table full); listening on {}",
            r.peers_at_end, r.peers_evicted, r.peers_refused, i.listen
        ),
    );
    line(
        "log",
        format!(
            "{}, {} cycle records written{}",
            i.log_path.display(),
            r.log_records,
            match &r.first_log_error {
                Some(e) => format!(", {} FAILED: {e}", r.log_errors),
                None => String::new(),
            }
        ),
    );
    line(
        "saved",
        format!(
            "parameters {} times ({} changes), signature timestamp {} times{}",
            i.storage.params_saved,
            r.params_changes,
            i.storage.timestamps_saved,
            if i.storage.errors.is_empty() {
                String::new()
            } else {
                format!("; errors: {}", i.storage.errors.join("; "))
            }
        ),
    );
    for a in i.actuators {
        line("actuators", a.clone());
    }
    s
}
