//! The run's samples as a table with units: what `timeseries.csv` holds.
//!
//! Units are the ones a person reads (cm, cm³, deg), as in the vehicle and scenario files;
//! the CSV header carries them (`pitch_deg`, `r_m_cm`, …). Signs follow docs/model.md §1:
//! depth positive down, pitch nose up positive, glide-path angle negative when descending.

use sepiida_model::{Vehicle, idx};
use sepiida_report::{ReportError, TimeTable};
use sepiida_sim::{Run, Sample};

const CM_PER_M: f64 = 100.0;
const CM3_PER_M3: f64 = 1e6;

/// Name of the static rest pitch of the commanded mass position; present only when the
/// vehicle has a rest pitch for every sample (it is bottom-heavy).
pub const REST_PITCH: &str = "rest_pitch_of_command";

/// One column per quantity, one row per sample.
pub fn time_table(run: &Run, vehicle: &Vehicle) -> Result<TimeTable, ReportError> {
    let samples = &run.samples;
    let col = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
    let mv = &vehicle.movable;

    let mut t = TimeTable::new(col(&|s| s.t_s));
    t.push_column("x", "m", col(&|s| s.state[idx::X]))?;
    t.push_column("depth", "m", col(&|s| s.state[idx::Z]))?;
    t.push_column("pitch", "deg", col(&|s| s.state[idx::THETA].to_degrees()))?;
    t.push_column("pitch_rate", "deg/s", col(&|s| s.q.to_degrees()))?;
    t.push_column("r_m", "cm", col(&|s| s.state[idx::R_M] * CM_PER_M))?;
    t.push_column("r_m_command", "cm", col(&|s| s.mass_command_m * CM_PER_M))?;
    // Not rounded: a command between counts (an r_m_cm program) shows where it lies.
    t.push_column(
        "pwm_command",
        "counts",
        col(&|s| mv.pwm_for_position(s.mass_command_m)),
    )?;
    t.push_column(
        "r_p1",
        "cm",
        col(&|s| mv.r_p1(s.state[idx::R_M]) * CM_PER_M),
    )?;
    t.push_column("bladder", "cm³", col(&|s| s.state[idx::V_B] * CM3_PER_M3))?;
    t.push_column(
        "bladder_command",
        "cm³",
        col(&|s| s.bladder_command_m3 * CM3_PER_M3),
    )?;
    t.push_column("net_heaviness", "kg", col(&|s| s.net_heaviness_kg))?;
    t.push_column("v1", "m/s", col(&|s| s.v1))?;
    t.push_column("v3", "m/s", col(&|s| s.v3))?;
    t.push_column("speed", "m/s", col(&|s| s.speed_m_s))?;
    t.push_column("angle_of_attack", "deg", col(&|s| s.alpha_rad.to_degrees()))?;
    t.push_column("glide_path", "deg", col(&|s| s.glide_path_rad.to_degrees()))?;
    // Positive up, so that it has the sign of the glide-path angle (V sin ξ, as `sepiida
    // trim` prints it); the depth column is positive down, hence the minus on ż. Written
    // 0 − ż so that a vehicle at rest reads 0, not -0.
    t.push_column("vertical_speed", "m/s", col(&|s| 0.0 - s.z_dot))?;

    let rest: Option<Vec<f64>> = samples
        .iter()
        .map(|s| {
            vehicle
                .rest_pitch_rad(s.mass_command_m, s.bladder_command_m3)
                .map(f64::to_degrees)
        })
        .collect();
    if let Some(rest) = rest {
        t.push_column(REST_PITCH, "deg", rest)?;
    }
    Ok(t)
}
