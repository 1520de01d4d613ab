//! `sepiida trim`: the steady glide for a glide-path angle and speed, and whether the vehicle
//! can fly it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use sepiida_model::{SteadyGlide, TrimError, Vehicle};

use crate::failure::{Classify, Failure};
use crate::inputs::{Origin, load_vehicle};

/// What `sepiida trim` was asked to do.
#[derive(Debug, Args)]
pub struct TrimArgs {
    /// Glide-path angle ξ (deg); negative descends, e.g. --glide-angle -30.
    // A descending glide is the common request, so `-30` must read as a value, not a flag.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub glide_angle: f64,
    /// Speed through the water V (m/s).
    // Negative numbers pass through to the solver, whose message names the allowed range,
    // rather than being misread as flags.
    #[arg(long, value_name = "M_S", allow_negative_numbers = true)]
    pub speed: f64,
    /// Vehicle file (TOML). Without it, the built-in paper vehicle (vehicles/sepiida.toml).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
}

pub fn run(a: TrimArgs) -> Result<ExitCode, Failure> {
    solve(a.glide_angle, a.speed, a.vehicle.as_deref())
}

fn solve(
    glide_angle_deg: f64,
    speed_m_s: f64,
    vehicle: Option<&Path>,
) -> Result<ExitCode, Failure> {
    let (vehicle, origin) = load_vehicle(vehicle)?;
    // The request is the user's: no steady glide for it is a bad argument, not a failed run.
    let glide = SteadyGlide::solve(&vehicle, glide_angle_deg.to_radians(), speed_m_s)
        .map_err(|e| match e {
            // The model's keys are the request's; here they are options.
            TrimError::BadRequest(mut invalid) => {
                invalid.key = match invalid.key.as_str() {
                    "speed_m_s" => "--speed".into(),
                    _ => "--glide-angle".into(),
                };
                TrimError::BadRequest(invalid)
            }
            other => other,
        })
        .bad_input()?;
    print!("{}", report(&vehicle, &origin, &glide));
    // Status 3, not 2, when the vehicle lacks stroke, bladder or envelope for a glide that
    // exists: a script sweeping glides can tell that from a bad request.
    if glide.is_flyable() {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(Failure::NotFlyable(shortfalls(&glide)))
    }
}

/// The numbers of a steady glide, one per line, then one "NOT FLYABLE" line per shortfall.
pub fn report(vehicle: &Vehicle, origin: &Origin, g: &SteadyGlide) -> String {
    let mut s = String::new();
    let neutral_cm3 = vehicle.bladder.neutral_m3 * 1e6;
    let bladder_cm3 = g.bladder_m3 * 1e6;
    let heaviness = if g.net_heaviness_kg > 0.0 {
        "heavy: sinks"
    } else if g.net_heaviness_kg < 0.0 {
        "light: rises"
    } else {
        "neutral"
    };
    let direction = if g.glide_path_rad < 0.0 {
        "descending"
    } else {
        "ascending"
    };
    let mv = &vehicle.movable;
    let (sin_xi, cos_xi) = g.glide_path_rad.sin_cos();
    // Writing to a String cannot fail; the results are ignored rather than unwrapped.
    let _ = writeln!(s, "Steady glide of {} ({origin})", vehicle.name);
    // The verdict comes before the numbers: a glide the vehicle cannot fly has numbers
    // (r_m of metres, PWM in the thousands) that only make sense read as a shortfall.
    for shortfall in &g.shortfalls {
        let _ = writeln!(s, "NOT FLYABLE: {shortfall}");
    }
    let beyond_stroke = !(0.0..=mv.stroke_m).contains(&g.r_m);
    let outside = |yes: bool| {
        if yes {
            " — OUTSIDE the vehicle's range"
        } else {
            ""
        }
    };
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "  {label:<20} {value}");
    };
    line(
        "glide path ξ",
        format!("{:.2} deg ({direction})", g.glide_path_rad.to_degrees()),
    );
    line("speed V", format!("{:.3} m/s", g.speed_m_s));
    line(
        "angle of attack α",
        format!("{:.2} deg", g.alpha_rad.to_degrees()),
    );
    line("pitch θ", format!("{:.2} deg", g.pitch_rad.to_degrees()));
    line(
        "net heaviness m0",
        format!("{:.3} kg ({heaviness})", g.net_heaviness_kg),
    );
    line(
        "bladder volume",
        format!(
            "{bladder_cm3:.1} cm³ ({:+.1} cm³ from neutral {neutral_cm3:.1} cm³; holds 0–{:.0} cm³){}",
            bladder_cm3 - neutral_cm3,
            vehicle.bladder.capacity_m3 * 1e6,
            outside(!(0.0..=vehicle.bladder.capacity_m3).contains(&g.bladder_m3))
        ),
    );
    line(
        "r_p1",
        format!(
            "{:.2} cm (forward of CB; negative is aft)",
            g.r_p1_m * 100.0
        ),
    );
    line(
        "r_m",
        format!(
            "{:.2} cm (stroke 0–{:.2} cm){}",
            g.r_m * 100.0,
            mv.stroke_m * 100.0,
            outside(beyond_stroke)
        ),
    );
    line(
        "PWM",
        format!(
            "{:.1} counts (rounded {:.0}; range 0–{:.0}){}",
            g.pwm,
            g.pwm.round(),
            mv.pwm_max,
            outside(beyond_stroke)
        ),
    );
    line(
        "horizontal speed",
        format!("{:.3} m/s (V cos ξ)", g.speed_m_s * cos_xi),
    );
    line(
        "vertical speed",
        format!(
            "{:.3} m/s (V sin ξ; negative descends)",
            g.speed_m_s * sin_xi
        ),
    );
    s
}

/// The shortfalls on one line, for the exit-status line.
fn shortfalls(g: &SteadyGlide) -> String {
    let all: Vec<String> = g.shortfalls.iter().map(ToString::to_string).collect();
    all.join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_model::PAPER_VEHICLE_TOML;

    #[test]
    fn report_labels_line_up_and_shortfalls_come_before_the_numbers() {
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let glide = SteadyGlide::solve(&vehicle, (-30f64).to_radians(), 1.5).unwrap();
        assert!(!glide.is_flyable());
        let text = report(&vehicle, &Origin("test".into()), &glide);
        let lines: Vec<&str> = text.lines().collect();
        // Every value starts in the same column (labels with Greek letters included).
        for l in lines.iter().filter(|l| l.starts_with("  ")) {
            let chars: Vec<char> = l.chars().collect();
            assert!(chars[22] == ' ' && chars[23] != ' ', "misaligned: {l:?}");
        }
        // Right after the title, before any number.
        assert!(lines[1].starts_with("NOT FLYABLE: "), "{text}");
        assert!(text.contains("bladder"), "{text}");
        assert!(
            shortfalls(&glide).contains("bladder"),
            "{}",
            shortfalls(&glide)
        );
    }

    #[test]
    fn a_vertical_dive_says_not_flyable_first_and_marks_the_impossible_numbers() {
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let glide = SteadyGlide::solve(&vehicle, (-90f64).to_radians(), 0.3).unwrap();
        let text = report(&vehicle, &Origin("test".into()), &glide);
        let first_number = text.find("glide path").unwrap();
        let verdict = text.find("NOT FLYABLE").expect("not flyable");
        assert!(verdict < first_number, "{text}");
        let r_m = text.lines().find(|l| l.contains("r_m  ")).unwrap();
        assert!(r_m.ends_with("OUTSIDE the vehicle's range"), "{r_m}");
    }

    #[test]
    fn angles_print_to_a_hundredth_of_a_degree() {
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let glide = SteadyGlide::solve(&vehicle, (-30f64).to_radians(), 0.3).unwrap();
        let text = report(&vehicle, &Origin("test".into()), &glide);
        // docs/model.md §5: α = 4.21°, θ = −25.79° for the paper vehicle.
        assert!(text.contains("4.21 deg"), "{text}");
        assert!(text.contains("-25.79 deg"), "{text}");
    }
}
