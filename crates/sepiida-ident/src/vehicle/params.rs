//! The vehicle parameters a pitch log can identify: what each one is in the vehicle, its
//! bounds, its typical size, the unit it is shown in and the vehicle-file key it is written to.

use sepiida_model::Vehicle;

/// One identifiable parameter of our vehicle (SI units inside).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VehicleParam {
    /// r_p3: height of the movable mass (the CG offset it makes) below CB (m).
    CgOffset,
    /// J_h + J_f2: hull and added pitch inertia about CB, one lump (kg·m²). The pitch
    /// record sees only their sum; the fitted vehicle keeps J_h and puts the rest in J_f2.
    PitchInertia,
    /// K_Ω1: linear pitch damping (N·m·s/rad, ≤ 0).
    DampingLinear,
    /// K_Ω2: quadratic pitch damping, times q|q| (N·m·s²/rad², ≤ 0).
    DampingQuadratic,
    /// Rate limit of the mass servo (m/s).
    ServoRate,
    /// Time constant of the mass servo's first-order approach (s).
    ServoLag,
    /// PWM → r_m scale (m per count): r_m = scale · PWM (paper eq. 29: 10.16 cm / 22).
    PwmScale,
    /// End stop: the farthest forward stroke position the mass reaches (m).
    EndStop,
}

impl VehicleParam {
    /// Every parameter, in table order.
    pub const ALL: [VehicleParam; 8] = [
        VehicleParam::CgOffset,
        VehicleParam::PitchInertia,
        VehicleParam::DampingLinear,
        VehicleParam::DampingQuadratic,
        VehicleParam::ServoRate,
        VehicleParam::ServoLag,
        VehicleParam::PwmScale,
        VehicleParam::EndStop,
    ];

    /// The name on command lines and in tables.
    pub fn name(self) -> &'static str {
        match self {
            VehicleParam::CgOffset => "r_p3",
            VehicleParam::PitchInertia => "inertia",
            VehicleParam::DampingLinear => "k_omega1",
            VehicleParam::DampingQuadratic => "k_omega2",
            VehicleParam::ServoRate => "servo_rate",
            VehicleParam::ServoLag => "servo_lag",
            VehicleParam::PwmScale => "pwm_scale",
            VehicleParam::EndStop => "end_stop",
        }
    }

    /// The parameter a command-line name means (the table name, or a vehicle-file key).
    pub fn parse(name: &str) -> Option<Self> {
        let n = name.trim().to_ascii_lowercase();
        Some(match n.as_str() {
            "r_p3" | "rp3" | "z_offset" | "z_offset_cm" | "cg" => VehicleParam::CgOffset,
            "inertia" | "j" | "pitch_inertia" | "j_f2" | "j_f2_kg_m2" => VehicleParam::PitchInertia,
            "k_omega1" | "komega1" | "damping" => VehicleParam::DampingLinear,
            "k_omega2" | "komega2" => VehicleParam::DampingQuadratic,
            "servo_rate" | "rate" | "max_speed" | "max_speed_cm_s" => VehicleParam::ServoRate,
            "servo_lag" | "lag" | "tau" | "time_constant" | "time_constant_s" => {
                VehicleParam::ServoLag
            }
            "pwm_scale" | "scale" | "pwm" | "pwm_max" => VehicleParam::PwmScale,
            "end_stop" | "end_stop_cm" | "saturation" => VehicleParam::EndStop,
            _ => return None,
        })
    }

    /// What it is, in a few words.
    pub fn description(self) -> &'static str {
        match self {
            VehicleParam::CgOffset => "r_p3, movable mass below CB",
            VehicleParam::PitchInertia => "J_h + J_f2, pitch inertia (hull + added)",
            VehicleParam::DampingLinear => "K_Ω1, linear pitch damping",
            VehicleParam::DampingQuadratic => "K_Ω2, quadratic pitch damping",
            VehicleParam::ServoRate => "mass servo rate limit",
            VehicleParam::ServoLag => "mass servo time constant",
            VehicleParam::PwmScale => "PWM → r_m scale",
            VehicleParam::EndStop => "mass end stop (saturation)",
        }
    }

    /// The unit it is shown in, and that unit per SI unit (e.g. ("cm", 100)).
    pub fn display_unit(self) -> (&'static str, f64) {
        match self {
            VehicleParam::CgOffset | VehicleParam::EndStop => ("cm", 100.0),
            VehicleParam::PitchInertia => ("kg·m²", 1.0),
            VehicleParam::DampingLinear => ("N·m·s/rad", 1.0),
            VehicleParam::DampingQuadratic => ("N·m·s²/rad²", 1.0),
            VehicleParam::ServoRate => ("cm/s", 100.0),
            VehicleParam::ServoLag => ("s", 1.0),
            VehicleParam::PwmScale => ("cm/count", 100.0),
        }
    }

    /// Its value in a vehicle (SI).
    pub fn value_in(self, v: &Vehicle) -> f64 {
        let m = &v.movable;
        match self {
            VehicleParam::CgOffset => m.z_offset_m,
            VehicleParam::PitchInertia => v.hull_inertia_kg_m2 + v.added_inertia_pitch_kg_m2,
            VehicleParam::DampingLinear => v.hydro.k_omega1,
            VehicleParam::DampingQuadratic => v.hydro.k_omega2,
            VehicleParam::ServoRate => m.max_speed_m_s,
            VehicleParam::ServoLag => m.time_constant_s,
            VehicleParam::PwmScale => m.stroke_m / m.pwm_max,
            VehicleParam::EndStop => m.end_stop_m,
        }
    }

    /// Set it in a vehicle (SI). The inertia goes into J_f2 (J_h stays); the scale into
    /// `pwm_max` (the stroke stays: it fixes mid-stroke as level).
    pub fn set_in(self, v: &mut Vehicle, x: f64) {
        match self {
            VehicleParam::CgOffset => v.movable.z_offset_m = x,
            VehicleParam::PitchInertia => v.added_inertia_pitch_kg_m2 = x - v.hull_inertia_kg_m2,
            VehicleParam::DampingLinear => v.hydro.k_omega1 = x,
            VehicleParam::DampingQuadratic => v.hydro.k_omega2 = x,
            VehicleParam::ServoRate => v.movable.max_speed_m_s = x,
            VehicleParam::ServoLag => v.movable.time_constant_s = x,
            VehicleParam::PwmScale => v.movable.pwm_max = v.movable.stroke_m / x,
            VehicleParam::EndStop => v.movable.end_stop_m = x,
        }
    }

    /// Bounds (SI) for this vehicle: what the physics and the vehicle file allow.
    pub fn bounds(self, v: &Vehicle) -> (f64, f64) {
        let radius = 0.5 * v.diameter_m;
        let stroke = v.movable.stroke_m;
        match self {
            // Bottom-heavy (r_p3 > 0) for a stable rest, and inside the hull.
            VehicleParam::CgOffset => (1e-4, radius),
            // J_f2 ≥ 0.
            VehicleParam::PitchInertia => (v.hull_inertia_kg_m2, 1.0e3),
            // Damping dissipates.
            VehicleParam::DampingLinear => (-100.0, 0.0),
            VehicleParam::DampingQuadratic => (-1.0e3, 0.0),
            VehicleParam::ServoRate => (1e-4, 0.2),
            VehicleParam::ServoLag => (1e-3, 10.0),
            VehicleParam::PwmScale => {
                let k = stroke / v.movable.pwm_max;
                (0.5 * k, 2.0 * k)
            }
            VehicleParam::EndStop => (0.1 * stroke, stroke),
        }
    }

    /// Typical size (SI), for the finite-difference steps and the internal scaling.
    pub fn scale(self, v: &Vehicle) -> f64 {
        match self {
            VehicleParam::CgOffset => 0.01,
            VehicleParam::PitchInertia => 10.0,
            VehicleParam::DampingLinear => 1.0,
            VehicleParam::DampingQuadratic => 1.0,
            VehicleParam::ServoRate => 0.01,
            VehicleParam::ServoLag => 0.1,
            VehicleParam::PwmScale => v.movable.stroke_m / v.movable.pwm_max,
            VehicleParam::EndStop => 0.1 * v.movable.stroke_m,
        }
    }

    /// The vehicle-file table and key it is written to, and the file's value for an SI
    /// value of this vehicle (inertia → J_f2 = J − J_h; scale → pwm_max = stroke / scale).
    pub fn file_entry(self, v: &Vehicle, x: f64) -> (&'static str, &'static str, f64) {
        match self {
            VehicleParam::CgOffset => ("movable_mass", "z_offset_cm", 100.0 * x),
            VehicleParam::PitchInertia => ("added_mass", "j_f2_kg_m2", x - v.hull_inertia_kg_m2),
            VehicleParam::DampingLinear => ("hydrodynamics", "k_omega1", x),
            VehicleParam::DampingQuadratic => ("hydrodynamics", "k_omega2", x),
            VehicleParam::ServoRate => ("movable_mass", "max_speed_cm_s", 100.0 * x),
            VehicleParam::ServoLag => ("movable_mass", "time_constant_s", x),
            VehicleParam::PwmScale => ("movable_mass", "pwm_max", v.movable.stroke_m / x),
            VehicleParam::EndStop => ("movable_mass", "end_stop_cm", 100.0 * x),
        }
    }
}

impl std::fmt::Display for VehicleParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_model::PAPER_VEHICLE_TOML;

    #[test]
    fn set_then_read_back_and_names_parse() {
        let base = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        for p in VehicleParam::ALL {
            let mut v = base.clone();
            let (lo, hi) = p.bounds(&base);
            let x = lo + 0.37 * (hi - lo);
            p.set_in(&mut v, x);
            assert!(
                (p.value_in(&v) - x).abs() <= 1e-12 * x.abs().max(1.0),
                "{p}"
            );
            assert_eq!(VehicleParam::parse(p.name()), Some(p));
            let start = p.value_in(&base);
            assert!(
                start >= lo && start <= hi,
                "{p}: file value {start} outside bounds"
            );
        }
        assert_eq!(VehicleParam::parse("nonsense"), None);
    }
}
