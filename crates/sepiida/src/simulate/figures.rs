//! The two figures of a run, laid out like the paper's: pitch and the movable mass against
//! time (Figs. 15, 18, 21), and the glide itself (depth, speed, angles).

use sepiida_model::Vehicle;
use sepiida_report::{Figure, Line, Panel, ReportError, TimeTable};
use sepiida_sim::Sample;

use super::table::REST_PITCH;

const TIME_AXIS: &str = "time t (s)";
/// α and ξ drawn only where the speed gives them a meaning (see [`with_plot_columns`]).
const ALPHA_PLOT: &str = "angle_of_attack_at_speed";
const GLIDE_PLOT: &str = "glide_path_at_speed";

/// The CSV table plus the columns only the figures use.
///
/// α = atan2(v3, v1) is noise when the vehicle barely moves (the paper's runs are all at
/// rest): it swings through ±180° at a few mm/s and would drown the panel. Below the
/// vehicle's `envelope_min_speed_m_s`, the speed under which the model itself stops counting
/// α (docs/model.md §3), the plotted α and ξ are left out (NaN breaks the line); the CSV keeps
/// every value. When no sample reaches that speed (the paper's at-rest runs) the columns
/// are not added at all, and [`depth_speed`] leaves out the panel rather than draw it empty.
pub fn with_plot_columns(
    mut table: TimeTable,
    samples: &[Sample],
    vehicle: &Vehicle,
) -> Result<TimeTable, ReportError> {
    let min_speed = vehicle.hydro.envelope_min_speed_m_s;
    let at_speed = |f: fn(&Sample) -> f64| -> Vec<f64> {
        samples
            .iter()
            .map(|s| {
                if s.speed_m_s >= min_speed {
                    f(s).to_degrees()
                } else {
                    f64::NAN
                }
            })
            .collect()
    };
    if samples.iter().any(|s| s.speed_m_s >= min_speed) {
        table.push_column(ALPHA_PLOT, "deg", at_speed(|s| s.alpha_rad))?;
        table.push_column(GLIDE_PLOT, "deg", at_speed(|s| s.glide_path_rad))?;
    }
    Ok(table)
}

/// Pitch θ with the rest pitch of the command dashed, over r_m with its command dashed.
pub fn pitch(table: &TimeTable, title: &str) -> Figure {
    let mut pitch_lines = vec![Line::solid("pitch", "pitch θ")];
    // Absent when the vehicle has no rest pitch somewhere (not bottom-heavy): a line with
    // holes would suggest a rest that does not exist.
    if table.column(REST_PITCH).is_some() {
        pitch_lines.push(Line::dashed(REST_PITCH, "rest pitch of the command"));
    }
    Figure {
        title: title.to_owned(),
        x_label: TIME_AXIS.into(),
        panels: vec![
            Panel::new("pitch θ (deg)", pitch_lines),
            Panel::new(
                "movable mass r_m (cm)",
                vec![
                    Line::solid("r_m", "r_m"),
                    Line::dashed("r_m_command", "r_m command"),
                ],
            ),
        ],
        markers: Vec::new(),
    }
}

/// Whether the table has the angle columns, i.e. the run reached the speed at which α
/// means something, so that [`depth_speed`] draws the angle panel.
pub fn has_angles(table: &TimeTable) -> bool {
    table.column(ALPHA_PLOT).is_some()
}

/// Depth (increasing downward, the surface on top), speed, and, when the run reached
/// `min_speed`, the angle of attack with the glide-path angle.
pub fn depth_speed(table: &TimeTable, title: &str, min_speed: f64) -> Figure {
    let mut panels = vec![
        Panel::new("depth z (m)", vec![Line::solid("depth", "depth z")]).y_increasing_down(),
        Panel::new("speed V (m/s)", vec![Line::solid("speed", "speed V")]),
    ];
    if has_angles(table) {
        panels.push(Panel::new(
            // Says why the line has gaps: below this speed there is no α to draw.
            format!("angle at V ≥ {min_speed} m/s (deg)"),
            vec![
                Line::solid(ALPHA_PLOT, "angle of attack α"),
                Line::solid(GLIDE_PLOT, "glide path ξ"),
            ],
        ));
    }
    Figure {
        title: title.to_owned(),
        x_label: TIME_AXIS.into(),
        panels,
        markers: Vec::new(),
    }
}
