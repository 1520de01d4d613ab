//! The standard columns of a run's time series, in the units a person reads (m, deg, cm,
//! cm³): what `sepiida simulate` writes to `timeseries.csv`, and what sweep metrics name.
//!
//! Signs follow docs/model.md §1: depth positive down, pitch nose up positive, glide-path angle
//! negative when descending, vertical speed positive up.

use crate::run::Sample;
use sepiida_model::{Vehicle, idx};

const CM_PER_M: f64 = 100.0;
const CM3_PER_M3: f64 = 1e6;

/// One column: its name, its unit, and its CSV header `<name>_<unit>` (the unit in identifier
/// form: `cm³` → `cm3`, `m/s` → `m_s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnSpec {
    /// Name, e.g. `pitch`.
    pub name: &'static str,
    /// Unit as printed, e.g. `deg`, `cm³`.
    pub unit: &'static str,
    /// CSV header, e.g. `pitch_deg`.
    pub header: &'static str,
}

const fn col(name: &'static str, unit: &'static str, header: &'static str) -> ColumnSpec {
    ColumnSpec { name, unit, header }
}

/// Time, the first column.
pub const TIME: ColumnSpec = col("time", "s", "time_s");

/// Every column after time, in order ([`REST_PITCH`] follows them when the vehicle has a
/// rest pitch).
pub const COLUMNS: [ColumnSpec; 17] = [
    col("x", "m", "x_m"),
    col("depth", "m", "depth_m"),
    col("pitch", "deg", "pitch_deg"),
    col("pitch_rate", "deg/s", "pitch_rate_deg_s"),
    col("r_m", "cm", "r_m_cm"),
    col("r_m_command", "cm", "r_m_command_cm"),
    // Not rounded: a command between counts (an r_m_cm program) shows where it lies.
    col("pwm_command", "counts", "pwm_command_counts"),
    col("r_p1", "cm", "r_p1_cm"),
    col("bladder", "cm³", "bladder_cm3"),
    col("bladder_command", "cm³", "bladder_command_cm3"),
    col("net_heaviness", "kg", "net_heaviness_kg"),
    col("v1", "m/s", "v1_m_s"),
    col("v3", "m/s", "v3_m_s"),
    col("speed", "m/s", "speed_m_s"),
    col("angle_of_attack", "deg", "angle_of_attack_deg"),
    col("glide_path", "deg", "glide_path_deg"),
    // Positive up, so that it has the sign of the glide-path angle (V sin ξ, as `sepiida
    // trim` prints it); the depth column is positive down.
    col("vertical_speed", "m/s", "vertical_speed_m_s"),
];

/// The static rest pitch of the commanded mass position; a column only when the vehicle has
/// a rest pitch (it is bottom-heavy).
pub const REST_PITCH: ColumnSpec = col("rest_pitch_of_command", "deg", "rest_pitch_of_command_deg");

/// Whether the vehicle has a rest pitch, for every command or for none: it needs
/// bottom-heaviness, which the command does not change.
pub fn has_rest_pitch(vehicle: &Vehicle) -> bool {
    let mid = 0.5 * vehicle.movable.stroke_m;
    vehicle
        .rest_pitch_rad(mid, vehicle.bladder.neutral_m3)
        .is_some()
}

/// The columns of a run of `vehicle`, time first.
pub fn columns(vehicle: &Vehicle) -> Vec<ColumnSpec> {
    let mut c = vec![TIME];
    c.extend(COLUMNS);
    if has_rest_pitch(vehicle) {
        c.push(REST_PITCH);
    }
    c
}

/// One row of [`columns`]: time, then the values in the columns' units.
#[inline]
pub fn row(s: &Sample, vehicle: &Vehicle, rest_pitch: bool, out: &mut Vec<f64>) {
    let mv = &vehicle.movable;
    out.clear();
    out.extend_from_slice(&[
        s.t_s,
        s.state[idx::X],
        s.state[idx::Z],
        s.state[idx::THETA].to_degrees(),
        s.q.to_degrees(),
        s.state[idx::R_M] * CM_PER_M,
        s.mass_command_m * CM_PER_M,
        mv.pwm_for_position(s.mass_command_m),
        mv.r_p1(s.state[idx::R_M]) * CM_PER_M,
        s.state[idx::V_B] * CM3_PER_M3,
        s.bladder_command_m3 * CM3_PER_M3,
        s.net_heaviness_kg,
        s.v1,
        s.v3,
        s.speed_m_s,
        s.alpha_rad.to_degrees(),
        s.glide_path_rad.to_degrees(),
        // Written 0 − ż so that a vehicle at rest reads 0, not -0.
        0.0 - s.z_dot,
    ]);
    if rest_pitch {
        let rest = vehicle
            .rest_pitch_rad(s.mass_command_m, s.bladder_command_m3)
            .map_or(f64::NAN, f64::to_degrees);
        out.push(rest);
    }
}
