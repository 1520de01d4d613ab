//! `timeseries.csv` and the two figures of a SITL run: pitch (reference, estimate, truth,
//! over the movable mass) and depth (truth and estimate, increasing downward, over the
//! bladder).

use sepiida_fsw::{AbortReason, ModeKind};
use sepiida_report::{Figure, Line, Marker, Panel, ReportError, TimeTable};

use sepiida_sim::sitl_analysis::Row;

const CM_PER_M: f64 = 100.0;
const CM3_PER_M3: f64 = 1e6;

/// The `mode` column's codes, as listed in `sepiida sitl --help` and in the summary.
pub fn mode_code(mode: ModeKind) -> f64 {
    match mode {
        ModeKind::Idle => 0.0,
        ModeKind::Mission => 1.0,
        ModeKind::Complete => 2.0,
        ModeKind::Abort => 3.0,
        ModeKind::Surfaced => 4.0,
    }
}

/// The `mode` codes with their names, for the summary: `0 IDLE, 1 MISSION, …`.
pub fn mode_legend() -> String {
    ModeKind::ALL
        .iter()
        .map(|&m| format!("{} {m}", mode_code(m)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A marker at every change of mode after the start (the abort with its reason's code), so
/// that the figures show when the mission ended, aborted or surfaced.
pub fn mode_markers(rows: &[Row], abort: Option<&AbortReason>) -> Vec<Marker> {
    rows.windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .map(|w| {
            let label = match (w[1].mode, abort) {
                (ModeKind::Abort, Some(reason)) => format!("ABORT {}", reason.code()),
                (mode, _) => mode.to_string(),
            };
            Marker::new(w[1].t_s, label)
        })
        .collect()
}

/// One column per quantity, one row per cycle; units a person reads (deg, cm, cm³).
pub fn time_table(rows: &[Row]) -> Result<TimeTable, ReportError> {
    let col = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let mut t = TimeTable::new(col(&|r| r.t_s));
    t.push_column("pitch_true", "deg", col(&|r| r.pitch_true_rad.to_degrees()))?;
    t.push_column(
        "pitch_estimate",
        "deg",
        col(&|r| r.pitch_est_rad.to_degrees()),
    )?;
    // NaN where no pitch controller runs: the plotted line then has a gap, not a made-up
    // value.
    t.push_column(
        "pitch_reference",
        "deg",
        col(&|r| r.reference_rad.map_or(f64::NAN, f64::to_degrees)),
    )?;
    t.push_column("depth_true", "m", col(&|r| r.depth_true_m))?;
    t.push_column("depth_estimate", "m", col(&|r| r.depth_est_m))?;
    t.push_column("mass_command", "cm", col(&|r| r.mass_command_m * CM_PER_M))?;
    t.push_column(
        "mass_position",
        "cm",
        col(&|r| r.mass_position_m * CM_PER_M),
    )?;
    t.push_column(
        "bladder_command",
        "cm³",
        col(&|r| r.bladder_command_m3 * CM3_PER_M3),
    )?;
    t.push_column("bladder", "cm³", col(&|r| r.bladder_m3 * CM3_PER_M3))?;
    t.push_column("mode", "", col(&|r| mode_code(r.mode)))?;
    t.push_column("step", "", col(&|r| r.step.map_or(-1.0, |s| s as f64)))?;
    Ok(t)
}

const TIME_AXIS: &str = "time t (s)";

/// Reference, estimate, truth, in that order: each drawn over the one before, the truth on
/// top. The reference only when a pitch controller ran at some time (`has_reference`):
/// an open-loop run (mass steps) would list a "reference" in the legend with no line.
pub fn pitch(title: &str, has_reference: bool, markers: Vec<Marker>) -> Figure {
    let mut pitch_lines = Vec::new();
    if has_reference {
        pitch_lines.push(Line::dashed("pitch_reference", "reference"));
    }
    pitch_lines.push(Line::solid("pitch_estimate", "estimated"));
    pitch_lines.push(Line::solid("pitch_true", "true"));
    Figure {
        title: title.to_owned(),
        x_label: TIME_AXIS.into(),
        panels: vec![
            Panel::new("pitch θ (deg)", pitch_lines),
            Panel::new(
                "movable mass r_m (cm)",
                vec![
                    Line::dashed("mass_command", "command"),
                    Line::solid("mass_position", "true r_m"),
                ],
            ),
        ],
        markers,
    }
}

/// Depth (surface at the top) over the bladder.
pub fn depth(title: &str, markers: Vec<Marker>) -> Figure {
    Figure {
        title: title.to_owned(),
        x_label: TIME_AXIS.into(),
        panels: vec![
            Panel::new(
                "depth z (m)",
                // The estimate first, so that the true depth is drawn over its sensor noise
                // rather than hidden under it.
                vec![
                    Line::solid("depth_estimate", "estimated"),
                    Line::solid("depth_true", "true"),
                ],
            )
            .y_increasing_down(),
            Panel::new(
                "bladder volume (cm³)",
                vec![
                    Line::dashed("bladder_command", "command"),
                    Line::solid("bladder", "true"),
                ],
            ),
        ],
        markers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(f: &Figure) -> Vec<String> {
        f.panels[0].lines.iter().map(|l| l.label.clone()).collect()
    }

    #[test]
    fn the_reference_is_drawn_only_when_there_is_one() {
        assert_eq!(
            labels(&pitch("t", true, Vec::new())),
            ["reference", "estimated", "true"]
        );
        assert_eq!(
            labels(&pitch("t", false, Vec::new())),
            ["estimated", "true"]
        );
    }

    fn row(t_s: f64, mode: ModeKind) -> Row {
        Row {
            t_s,
            mode,
            step: None,
            pitch_true_rad: 0.0,
            pitch_est_rad: 0.0,
            reference_rad: None,
            depth_true_m: 0.0,
            depth_est_m: 0.0,
            mass_command_m: 0.0,
            mass_position_m: 0.0,
            bladder_command_m3: 0.0,
            bladder_m3: 0.0,
        }
    }

    #[test]
    fn each_change_of_mode_after_the_start_is_marked_the_abort_with_its_reason() {
        use ModeKind::{Abort, Mission, Surfaced};
        let rows = [
            row(0.0, Mission),
            row(0.1, Mission),
            row(60.1, Abort),
            row(60.2, Abort),
            row(95.0, Surfaced),
        ];
        let markers = mode_markers(&rows, Some(&AbortReason::Leak));
        assert_eq!(
            markers,
            [
                Marker::new(60.1, "ABORT LEAK"),
                Marker::new(95.0, "SURFACED")
            ]
        );
        assert!(mode_markers(&rows[..2], None).is_empty());
    }

    #[test]
    fn the_mode_legend_names_every_code() {
        assert_eq!(
            mode_legend(),
            "0 IDLE, 1 MISSION, 2 COMPLETE, 3 ABORT, 4 SURFACED"
        );
    }
}
