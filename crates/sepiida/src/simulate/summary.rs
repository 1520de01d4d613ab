//! The run summary: printed, and written as `summary.txt`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use sepiida_model::{Vehicle, idx};
use sepiida_sim::{IntegratorChoice, Scenario, Summary};

use crate::inputs::Origin;

/// Width of the label column; the longest label plus two spaces.
const LABEL_WIDTH: usize = 18;

/// Everything the summary reports.
pub struct Inputs<'a> {
    pub scenario: &'a Scenario,
    pub scenario_origin: &'a Origin,
    pub vehicle: &'a Vehicle,
    pub vehicle_origin: &'a Origin,
    pub summary: &'a Summary,
    pub wall: Duration,
    /// What a reader of the figures should know that they do not show.
    pub figure_note: Option<&'a str>,
    pub files: &'a [PathBuf],
}

/// Label/value lines, the values in one column, a unit on every number.
pub fn text(i: &Inputs) -> String {
    let mut out = String::new();
    let mut line = |label: &str, value: &str| {
        // Writing to a String cannot fail.
        let _ = writeln!(out, "{label:<LABEL_WIDTH$}{value}");
    };
    let sc = i.scenario;
    let s = i.summary;
    let last = &s.last;
    let mv = &i.vehicle.movable;
    let hydro = &i.vehicle.hydro;

    line("scenario", &format!("{}: {}", sc.name, sc.title));
    line("scenario file", &i.scenario_origin.0);
    if let Some(fig) = &sc.paper_figure {
        line("paper figure", fig);
    }
    line(
        "vehicle",
        &format!("{} ({})", i.vehicle.name, i.vehicle_origin),
    );
    line("integrator", &integrator(&sc.integrator));
    line(
        "simulated",
        &format!(
            "{:.1} s of {:.1} s, stopped: {}",
            s.duration_s, sc.duration_s, s.stop
        ),
    );
    line(
        "steps",
        &format!("{} in {:.2} s wall time", s.steps, i.wall.as_secs_f64()),
    );
    line("final depth", &format!("{:.3} m", last.state[idx::Z]));
    line(
        "final pitch",
        &format!("{:.1} deg", last.state[idx::THETA].to_degrees()),
    );
    line("final speed", &format!("{:.3} m/s", last.speed_m_s));
    line(
        "final r_m",
        &format!(
            "{:.2} cm (command {:.2} cm, PWM {:.1} counts)",
            last.state[idx::R_M] * 100.0,
            last.mass_command_m * 100.0,
            mv.pwm_for_position(last.mass_command_m)
        ),
    );
    line(
        "final bladder",
        &format!(
            "{:.1} cm³ (command {:.1} cm³, net heaviness {:.3} kg)",
            last.state[idx::V_B] * 1e6,
            last.bladder_command_m3 * 1e6,
            last.net_heaviness_kg
        ),
    );
    line(
        "pitch range",
        &format!(
            "{:.1} deg to {:.1} deg",
            s.pitch_min_rad.to_degrees(),
            s.pitch_max_rad.to_degrees()
        ),
    );
    line(
        "outside envelope",
        &format!(
            "{:.1} s (|α| > {:.1} deg at V ≥ {} m/s)",
            s.time_outside_envelope_s,
            hydro.alpha_max_rad.to_degrees(),
            hydro.envelope_min_speed_m_s
        ),
    );
    line(
        "drag clamped",
        &format!(
            "{:.1} s (drag polynomial negative, held at 0 N)",
            s.time_drag_clamped_s
        ),
    );
    // The open-loop model has no free surface (docs/model.md): say when a run went through it.
    if let Some(t) = s.first_above_surface_s {
        line(
            "above the surface",
            &format!(
                "from {t:.1} s, shallowest {:.2} m: the open-loop model has no surface and \
                 treats the water as unbounded (set stop.surfaced = true to stop at z = 0)",
                s.shallowest_depth_m
            ),
        );
    }
    if let Some(note) = i.figure_note {
        line("figure note", note);
    }
    for (k, f) in i.files.iter().enumerate() {
        line(
            if k == 0 { "files written" } else { "" },
            &f.display().to_string(),
        );
    }
    out
}

fn integrator(choice: &IntegratorChoice) -> String {
    match choice {
        IntegratorChoice::Rk4(rk) => format!("RK4, fixed step {} s", rk.step_s),
        IntegratorChoice::DormandPrince(dp) => format!(
            "Dormand–Prince 5(4), rtol {:e}, atol {:e}, max step {} s",
            dp.rtol, dp.atol, dp.max_step_s
        ),
    }
}
