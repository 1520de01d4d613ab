//! The SITL summary: printed, and written as `summary.txt`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use sepiida_fsw::{AbortReason, Mission};
use sepiida_sim::sitl::{Fault, FaultAt, SitlEnd};

use sepiida_sim::sitl_analysis::{Notice, SETTLE_S, Tracking, Turn};

/// Width of the label column; the longest label plus two spaces.
const LABEL_WIDTH: usize = 20;

/// Everything the summary reports.
pub struct Inputs<'a> {
    pub mission: &'a Mission,
    pub mission_origin: &'a str,
    pub vehicle: &'a str,
    pub vehicle_origin: &'a str,
    pub params_origin: &'a str,
    pub faults: &'a [FaultAt],
    /// The faults whose time never came (the run ended first).
    pub faults_not_struck: &'a [FaultAt],
    pub seed: u64,
    pub end: &'a SitlEnd,
    pub time_cap_s: f64,
    /// The abort (when, why) and when the flight software concluded it was at the surface
    /// after it (and whether it presumed so, without a valid depth).
    pub abort: Option<(f64, &'a AbortReason)>,
    pub surfaced: Option<(f64, bool)>,
    pub simulated_s: f64,
    pub cycles: u64,
    pub period_s: f64,
    pub wall: Duration,
    pub missed_deadlines: u64,
    /// Host overruns, in a realtime run.
    pub host_overruns: Option<u64>,
    /// (time, what) of every warning, device fault and refused tare.
    pub warnings: &'a [(f64, Notice)],
    pub final_depth_m: f64,
    pub final_pitch_deg: f64,
    pub tracking: &'a [Tracking],
    pub turns: &'a [(usize, Vec<Turn>)],
    pub files: &'a [PathBuf],
}

/// A fault as it was given on the command line: `leak@60`.
pub fn fault_text(f: &FaultAt) -> String {
    let name = Fault::ALL
        .iter()
        .find(|(_, k)| *k == f.fault)
        .map_or("?", |(n, _)| n);
    format!("{name}@{}", f.at_s)
}

/// How the run ended, in a few words.
pub fn end_text(end: &SitlEnd, time_cap_s: f64) -> String {
    match end {
        SitlEnd::Complete => "complete".into(),
        SitlEnd::AbortedAndSurfaced(r) => format!("aborted: {} ({r}), surfaced", r.code()),
        SitlEnd::TimeCap(mode) => {
            format!("time cap of {time_cap_s:.0} s reached in mode {mode}")
        }
    }
}

/// Label/value lines, the values in one column, a unit on every number.
pub fn text(i: &Inputs) -> String {
    let mut out = String::new();
    let mut line = |label: &str, value: &str| {
        // Writing to a String cannot fail.
        let _ = writeln!(out, "{label:<LABEL_WIDTH$}{value}");
    };
    let m = i.mission;
    match &m.description {
        Some(d) => line("mission", &format!("{}: {d}", m.name)),
        None => line("mission", &m.name),
    }
    line("mission file", i.mission_origin);
    line("vehicle", &format!("{} ({})", i.vehicle, i.vehicle_origin));
    line("parameters", i.params_origin);
    let faults = if i.faults.is_empty() {
        "none".to_string()
    } else {
        i.faults
            .iter()
            .map(|f| {
                if i.faults_not_struck.contains(f) {
                    format!(
                        "{} (NEVER STRUCK: the run ended at {:.2} s)",
                        fault_text(f),
                        i.simulated_s
                    )
                } else {
                    fault_text(f)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    line("faults injected", &faults);
    line("seed", &i.seed.to_string());
    line("ended", &end_text(i.end, i.time_cap_s));
    if let Some((t, reason)) = i.abort {
        let surfaced = match i.surfaced {
            Some((s, false)) => format!(", SURFACED (shallower than SURF_DEPTH) at {s:.2} s"),
            Some((s, true)) => format!(
                ", SURFACED (presumed: no valid depth; time to rise at RECOV_ASC_MIN) at {s:.2} s"
            ),
            None => String::new(),
        };
        line(
            "abort",
            &format!("{} at {t:.2} s: {reason}{surfaced}", reason.code()),
        );
    }
    let wall = i.wall.as_secs_f64();
    line(
        "simulated",
        &format!(
            "{:.2} s in {} cycles of {:.0} ms",
            i.simulated_s,
            i.cycles,
            i.period_s * 1e3
        ),
    );
    let speed_up = if wall > 0.0 {
        let x = i.simulated_s / wall;
        // Two decimals near 1× (a realtime run), where they tell how well it kept pace.
        if x >= 10.0 {
            format!("{x:.0}× real time")
        } else {
            format!("{x:.2}× real time")
        }
    } else {
        "too fast to time".into()
    };
    line("wall time", &format!("{wall:.2} s ({speed_up})"));
    line(
        "missed deadlines",
        &format!(
            "{} (the flight software's count, on its own clock)",
            i.missed_deadlines
        ),
    );
    match i.host_overruns {
        Some(n) => line(
            "host overruns",
            &format!(
                "{n} of {} cycles finished after their wall-clock deadline",
                i.cycles
            ),
        ),
        None => line(
            "host overruns",
            "not paced (lockstep run; --realtime paces it)",
        ),
    }
    if i.warnings.is_empty() {
        line("warnings", "none");
    }
    for (k, (t, w)) in i.warnings.iter().enumerate() {
        line(
            if k == 0 { "warnings" } else { "" },
            &format!("{t:.2} s: {w}"),
        );
    }
    line("final depth", &format!("{:.3} m (true)", i.final_depth_m));
    line(
        "final pitch",
        &format!("{:.1} deg (true)", i.final_pitch_deg),
    );
    // The time series carries the mode as a number; its names are here.
    line(
        "mode column",
        &format!("timeseries.csv codes {}", super::report::mode_legend()),
    );
    for tr in i.tracking {
        let settled = match tr.rms_settled_deg {
            Some(r) => format!("{r:.2} deg after its first {SETTLE_S:.0} s"),
            None => format!("no settled value (the step was not longer than {SETTLE_S:.0} s)"),
        };
        line(
            &format!("step {} {}", tr.step, tr.kind),
            &format!(
                "RMS pitch error {:.2} deg over {:.0} s; {settled}",
                tr.rms_deg, tr.duration_s
            ),
        );
    }
    for (step, turns) in i.turns {
        let label = format!("step {step} yo turns");
        if turns.is_empty() {
            line(&label, "none");
        }
        for (k, t) in turns.iter().enumerate() {
            line(
                if k == 0 { &label } else { "" },
                &format!(
                    "{:<6} {:.2} m (target {} m, {:+.2} m) at {:.1} s",
                    t.at,
                    t.depth_m,
                    t.target_m,
                    t.depth_m - t.target_m,
                    t.t_s
                ),
            );
        }
    }
    for (k, f) in i.files.iter().enumerate() {
        line(
            if k == 0 { "files written" } else { "" },
            &f.display().to_string(),
        );
    }
    out
}
