//! What the summary judges a run by: the pitch tracking of each step that had a pitch
//! reference, and the depths at which the yos actually turned.
//!
//! Both are measured on the plant's true state, not on the flight software's estimates: the
//! estimates are what is being tested.

use sepiida_fsw::mission::TurnAt;
use sepiida_fsw::mission::{Mission, Step, StepKind};
use sepiida_fsw::{CycleRecord, ModeKind};
use sepiida_sim::sitl::Truth;

use sepiida_model::idx;

/// The part of a cycle the table, the figures and the summary use, kept for every cycle
/// (a whole `CycleRecord` is several times larger, and it is in the flight log anyway).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub t_s: f64,
    pub mode: ModeKind,
    pub step: Option<usize>,
    pub pitch_true_rad: f64,
    pub pitch_est_rad: f64,
    pub reference_rad: Option<f64>,
    pub depth_true_m: f64,
    pub depth_est_m: f64,
    pub mass_command_m: f64,
    pub mass_position_m: f64,
    pub bladder_command_m3: f64,
    pub bladder_m3: f64,
}

impl Row {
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

/// The time after a step's start that the settled RMS leaves out: one period of the
/// paper's Fig. 22 sine, the transient the paper's own figure shows.
pub const SETTLE_S: f64 = 60.0;

/// Pitch tracking over one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    pub step: usize,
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
