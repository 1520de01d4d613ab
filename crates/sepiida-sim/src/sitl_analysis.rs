//! What a lockstep SITL run is judged by: the per-cycle rows its table, figures and summary
//! use, the flight software's events the summary reports (the abort, the surfacing, the
//! warnings), the pitch tracking of each step that had a pitch reference, and the depths at
//! which the yos actually turned.
//!
//! Tracking and turns are measured on the plant's true state, not on the flight software's
//! estimates: the estimates are what is being tested.

use std::fmt;

use sepiida_fsw::abort::Warning;
use sepiida_fsw::mission::TurnAt;
use sepiida_fsw::mission::{Mission, Step, StepKind};
use sepiida_fsw::{AbortReason, CycleRecord, Device, Event, ModeKind};
use sepiida_model::idx;

use crate::sitl::Truth;

/// The part of a cycle the table, the figures and the summary use, kept for every cycle
/// (a whole `CycleRecord` is several times larger, and it is in the flight log anyway).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Time (s).
    pub t_s: f64,
    /// The flight software's mode.
    pub mode: ModeKind,
    /// Active mission step (index, from 0).
    pub step: Option<usize>,
    /// The plant's pitch θ (rad).
    pub pitch_true_rad: f64,
    /// The flight software's pitch estimate (rad).
    pub pitch_est_rad: f64,
    /// The pitch reference, when a pitch controller runs (rad).
    pub reference_rad: Option<f64>,
    /// The plant's depth (m).
    pub depth_true_m: f64,
    /// The flight software's depth estimate (m).
    pub depth_est_m: f64,
    /// Commanded movable-mass position (m).
    pub mass_command_m: f64,
    /// The plant's movable-mass position r_m (m).
    pub mass_position_m: f64,
    /// Commanded bladder volume (m³).
    pub bladder_command_m3: f64,
    /// The plant's bladder volume (m³).
    pub bladder_m3: f64,
}

impl Row {
    /// The row of one cycle: its record and the plant's state after it.
    pub fn new(r: &CycleRecord, t: &Truth) -> Self {
        Row {
            t_s: r.t_s,
            mode: r.mode,
            step: r.step,
            pitch_true_rad: t.state[idx::THETA],
            pitch_est_rad: r.pitch.pitch_rad,
            reference_rad: r.reference.map(|x| x.pitch_rad),
            depth_true_m: t.state[idx::Z],
            depth_est_m: r.depth.depth_m,
            mass_command_m: r.mass_command_m,
            mass_position_m: t.state[idx::R_M],
            bladder_command_m3: r.bladder_command_m3,
            bladder_m3: t.state[idx::V_B],
        }
    }
}

/// A warning of the flight software that the summary lists.
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// The depth went past DEP_WARN (m).
    Depth {
        /// Depth at the time (m).
        depth_m: f64,
    },
    /// A device read or command failed.
    DeviceFault(Device),
    /// A tare was asked for away from the surface and not done.
    TareRefused {
        /// Depth at the time (m).
        depth_m: f64,
    },
}

impl fmt::Display for Notice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Notice::Depth { depth_m } => write!(f, "depth {depth_m:.2} m, past DEP_WARN"),
            Notice::DeviceFault(d) => write!(f, "{d} read or command failed"),
            Notice::TareRefused { depth_m } => {
                write!(f, "tare refused at {depth_m:.2} m (not at the surface)")
            }
        }
    }
}

/// The events of a run that its summary reports, gathered cycle by cycle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunEvents {
    /// The first abort: when (s) and why.
    pub abort: Option<(f64, AbortReason)>,
    /// The last time the flight software concluded it was at the surface (s), and whether
    /// it presumed so without a valid depth (RECOV_ASC_MIN).
    pub surfaced: Option<(f64, bool)>,
    /// (time in s, what) of every warning, device fault and refused tare, in order.
    pub warnings: Vec<(f64, Notice)>,
    /// The flight software's count of missed deadlines after the last cycle seen.
    pub missed_deadlines: u64,
}

impl RunEvents {
    /// Take in one cycle's record.
    pub fn observe(&mut self, r: &CycleRecord) {
        for e in &r.events {
            match e {
                Event::Abort(reason) if self.abort.is_none() => {
                    self.abort = Some((r.t_s, reason.clone()))
                }
                Event::Surfaced => self.surfaced = Some((r.t_s, !r.depth.validity.is_valid())),
                Event::Warning(Warning::Depth { depth_m }) => self
                    .warnings
                    .push((r.t_s, Notice::Depth { depth_m: *depth_m })),
                Event::DeviceFault(d) => self.warnings.push((r.t_s, Notice::DeviceFault(*d))),
                Event::TareRefused { depth_m } => self
                    .warnings
                    .push((r.t_s, Notice::TareRefused { depth_m: *depth_m })),
                _ => {}
            }
        }
        self.missed_deadlines = r.missed_deadlines;
    }
}

/// The time after a step's start that the settled RMS leaves out: one period of the
/// paper's Fig. 22 sine, the transient the paper's own figure shows.
pub const SETTLE_S: f64 = 60.0;

/// Pitch tracking over one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The step's index.
    pub step: usize,
    /// The step's kind.
    pub kind: StepKind,
    /// How long the step had a reference (s).
    pub duration_s: f64,
    /// RMS of (reference − true pitch) over the whole step (deg).
    pub rms_deg: f64,
    /// The same after the step's first [`SETTLE_S`]; None when the step was not longer.
    pub rms_settled_deg: Option<f64>,
}

fn rms(errors: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, sum) = errors.fold((0usize, 0.0), |(n, s), e| (n + 1, s + e * e));
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Tracking of every step that ran with a pitch reference, in step order.
pub fn tracking(rows: &[Row], mission: &Mission) -> Vec<Tracking> {
    let mut out = Vec::new();
    for (i, step) in mission.steps.iter().enumerate() {
        // Only mission cycles: after an abort the recovery has no reference to follow.
        let in_step: Vec<&Row> = rows
            .iter()
            .filter(|r| {
                r.step == Some(i) && r.mode == ModeKind::Mission && r.reference_rad.is_some()
            })
            .collect();
        let (Some(first), Some(last)) = (in_step.first(), in_step.last()) else {
            continue;
        };
        let error = |r: &&Row| (r.reference_rad.unwrap_or(0.0) - r.pitch_true_rad).to_degrees();
        let start = first.t_s;
        let Some(rms_deg) = rms(in_step.iter().map(error)) else {
            continue;
        };
        out.push(Tracking {
            step: i,
            kind: step.kind(),
            duration_s: last.t_s - start,
            rms_deg,
            rms_settled_deg: rms(in_step
                .iter()
                .filter(|r| r.t_s >= start + SETTLE_S)
                .map(error)),
        });
    }
    out
}

/// A yo's turn: where the true depth reversed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// Which end of the yo.
    pub at: TurnAt,
    /// Target depth of that turn (m).
    pub target_m: f64,
    /// True depth at the reversal (m).
    pub depth_m: f64,
    /// When (s).
    pub t_s: f64,
}

/// The turns of every yo step, with the step index.
///
/// A turn is the extreme of the true depth in one excursion past the middle of the yo: the
/// deepest point of each stretch below the middle is a bottom turn, the shallowest of each
/// stretch above it a top turn. An extreme at either end of the step is not a turn but
/// where the vehicle came from or went on to (the start depth; the climb out after the
/// last top turn, which surfaces).
pub fn yo_turns(rows: &[Row], mission: &Mission) -> Vec<(usize, Vec<Turn>)> {
    let mut out = Vec::new();
    for (i, step) in mission.steps.iter().enumerate() {
        let &Step::Yo {
            top_m, bottom_m, ..
        } = step
        else {
            continue;
        };
        let in_step: Vec<&Row> = rows.iter().filter(|r| r.step == Some(i)).collect();
        let mid = 0.5 * (top_m + bottom_m);
        let mut turns = Vec::new();
        let mut k = 0;
        while k < in_step.len() {
            let below = in_step[k].depth_true_m > mid;
            let start = k;
            while k < in_step.len() && (in_step[k].depth_true_m > mid) == below {
                k += 1;
            }
            let stretch = &in_step[start..k];
            let extreme = if below {
                stretch
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.depth_true_m.total_cmp(&b.1.depth_true_m))
            } else {
                stretch
                    .iter()
                    .enumerate()
                    .min_by(|a, b| a.1.depth_true_m.total_cmp(&b.1.depth_true_m))
            };
            if let Some((j, r)) = extreme {
                let at_step_end = start + j == 0 || start + j + 1 == in_step.len();
                if !at_step_end {
                    turns.push(Turn {
                        at: if below { TurnAt::Bottom } else { TurnAt::Top },
                        target_m: if below { bottom_m } else { top_m },
                        depth_m: r.depth_true_m,
                        t_s: r.t_s,
                    });
                }
            }
        }
        out.push((i, turns));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_fsw::params::Registry;
    use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};

    fn row(t_s: f64, step: usize, depth: f64, pitch: f64, reference: Option<f64>) -> Row {
        Row {
            t_s,
            mode: ModeKind::Mission,
            step: Some(step),
            pitch_true_rad: pitch,
            pitch_est_rad: pitch,
            reference_rad: reference,
            depth_true_m: depth,
            depth_est_m: depth,
            mass_command_m: 0.0,
            mass_position_m: 0.0,
            bladder_command_m3: 0.0,
            bladder_m3: 0.0,
        }
    }

    fn yo_mission() -> Mission {
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let text = r#"
            [mission]
            name = "yo"
            time_limit_s = 600
            [[step]]
            kind = "yo"
            top_m = 2.0
            bottom_m = 8.0
            cycles = 2
            glide_angle_deg = 30.0
            speed_m_s = 0.3
            controller = "pid"
            [[step]]
            kind = "surface"
        "#;
        Mission::from_toml_str(text, &v, Registry::default().values()).unwrap()
    }

    #[test]
    fn the_events_of_a_leak_are_its_abort_then_the_surfacing() {
        use crate::sitl::{Fault, FaultAt, Sitl, SitlConfig};
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let mut cfg = SitlConfig::new(v, yo_mission(), Registry::default());
        cfg.faults = vec![FaultAt {
            fault: Fault::Leak,
            at_s: 20.0,
        }];
        let mut events = RunEvents::default();
        Sitl::new(cfg).run(|r, _| events.observe(r)).unwrap();
        let (t_abort, reason) = events.abort.clone().expect("the leak aborts");
        assert_eq!(reason, AbortReason::Leak);
        assert!((20.0..21.0).contains(&t_abort), "{t_abort}");
        let (t_surfaced, presumed) = events.surfaced.expect("the recovery surfaces");
        assert!(t_surfaced > t_abort && !presumed, "{events:?}");
        assert_eq!(events.missed_deadlines, 0);
    }

    #[test]
    fn notices_read_as_the_summary_lists_them() {
        assert_eq!(
            Notice::Depth { depth_m: 9.126 }.to_string(),
            "depth 9.13 m, past DEP_WARN"
        );
        assert_eq!(
            Notice::TareRefused { depth_m: 2.0 }.to_string(),
            "tare refused at 2.00 m (not at the surface)"
        );
    }

    #[test]
    fn turns_are_the_interior_extremes_of_each_excursion() {
        // 3 m → 8.2 → 1.9 → 7.8 → climbing out at 2.5 when the step ends.
        let path = [
            3.0, 5.0, 7.0, 8.2, 7.0, 5.0, 3.0, 1.9, 3.0, 6.0, 7.8, 6.0, 4.0, 2.5,
        ];
        let rows: Vec<Row> = path
            .iter()
            .enumerate()
            .map(|(k, z)| row(k as f64, 0, *z, 0.0, None))
            .collect();
        let turns = yo_turns(&rows, &yo_mission());
        assert_eq!(turns.len(), 1);
        let got: Vec<(TurnAt, f64)> = turns[0].1.iter().map(|t| (t.at, t.depth_m)).collect();
        use TurnAt::{Bottom, Top};
        assert_eq!(got, [(Bottom, 8.2), (Top, 1.9), (Bottom, 7.8)]);
    }

    #[test]
    fn tracking_leaves_out_the_first_minute_for_the_settled_rms() {
        let m = yo_mission();
        // 1° error for the first 60 s, then 0.
        let rows: Vec<Row> = (0..1200)
            .map(|k| {
                let t = k as f64 * 0.1;
                let err = if t < 60.0 { 1f64.to_radians() } else { 0.0 };
                row(t, 0, 5.0, 0.0, Some(err))
            })
            .collect();
        let tr = tracking(&rows, &m);
        assert_eq!(tr.len(), 1);
        assert!((tr[0].rms_deg - 0.5f64.sqrt()).abs() < 1e-9, "{tr:?}");
        assert_eq!(tr[0].rms_settled_deg, Some(0.0));
        assert_eq!(tr[0].kind, StepKind::Yo);
    }
}
