//! The vehicle description: what a vehicle file holds, and its validation.
//!
//! A vehicle file (`vehicles/*.toml`) uses the units a person writes (cm, cm³, degrees, PWM
//! counts); [`Vehicle`] holds the same parameters validated and in SI units, ready for the
//! dynamics. Every key is required: a vehicle whose file silently fell back to a default is a
//! vehicle nobody described.

use crate::hull_design::{HullDesign, PressureEntry, SurfaceEntry};
use crate::validate::{End, Invalid, check};
use serde::Deserialize;
use thiserror::Error;

/// Why a vehicle file could not become a [`Vehicle`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum VehicleError {
    /// The TOML did not parse, a key is missing, unknown (a typo) or of the wrong type. The
    /// message is the parser's, with the line and column of the offending text.
    #[error(transparent)]
    Parse(toml::de::Error),
    /// A value parsed but lies outside what the physics allows.
    #[error(transparent)]
    Invalid(#[from] Invalid),
}

/// A fixed point mass, e.g. trim lead giving bottom-heaviness (docs/model.md §2, m_w at r_w).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Position forward of CB (m).
    pub x_m: f64,
    /// Position below CB (m).
    pub z_m: f64,
}

/// The movable mass (battery pack on a linear actuator) and its PWM-commanded servo (eq. 29).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovableMassSpec {
    /// Movable mass m̄ (kg).
    pub mass_kg: f64,
    /// Stroke of the actuator (m); r_m ∈ [0, stroke].
    pub stroke_m: f64,
    /// PWM count at full stroke (22 in the paper); PWM 0 is r_m = 0.
    pub pwm_max: f64,
    /// r_p3: height of the mass below CB (m), constant along the stroke.
    pub z_offset_m: f64,
    /// Rate limit of the servo (m/s).
    pub max_speed_m_s: f64,
    /// Time constant of the first-order approach to the command (s).
    pub time_constant_s: f64,
    /// End stop (m): the farthest forward stroke position the mass reaches, ≤ the stroke; a
    /// command beyond it leaves the mass there (the paper's Fig. 16 tops out near 8 cm).
    pub end_stop_m: f64,
}

impl MovableMassSpec {
    /// r_p1, the mass position forward of CB, for a stroke position r_m (docs/model.md §4: the
    /// mid-stroke is level trim).
    #[inline]
    pub fn r_p1(&self, r_m: f64) -> f64 {
        r_m - 0.5 * self.stroke_m
    }

    /// Stroke position for a PWM count (eq. 29), clamped to the stroke. The flag is true when
    /// the command had to be clamped.
    pub fn position_for_pwm(&self, pwm: f64) -> (f64, bool) {
        let clamped = pwm.clamp(0.0, self.pwm_max);
        (clamped / self.pwm_max * self.stroke_m, clamped != pwm)
    }

    /// The PWM counts of a staircase (paper §5.1): `from`, `from ± step`, … up to `to`, then,
    /// with `and_back`, down again without repeating the top step. `step` must be positive.
    pub fn pwm_staircase(from: f64, to: f64, step: f64, and_back: bool) -> Vec<f64> {
        // The small tolerance keeps 5 → 17 by 1 at 13 counts despite round-off in the ratio.
        let n = ((to - from).abs() / step + 1e-9).floor() as usize;
        let dir = (to - from).signum();
        let mut counts: Vec<f64> = (0..=n).map(|k| from + dir * step * k as f64).collect();
        if and_back {
            let back: Vec<f64> = counts.iter().rev().skip(1).copied().collect();
            counts.extend(back);
        }
        counts
    }

    /// PWM count for a stroke position (inverse of eq. 29), not clamped.
    #[inline]
    pub fn pwm_for_position(&self, r_m: f64) -> f64 {
        r_m / self.stroke_m * self.pwm_max
    }
}

/// The ballast bladder and its pump (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladderSpec {
    /// Largest bladder volume (m³); the smallest is 0.
    pub capacity_m3: f64,
    /// Bladder volume at which the vehicle is neutrally buoyant (m³).
    pub neutral_m3: f64,
    /// Pump flow limit, both directions (m³/s).
    pub max_flow_m3_s: f64,
    /// Time constant of the first-order approach to the commanded volume (s).
    pub time_constant_s: f64,
    /// Position of the bladder forward of CB (m); 0 puts its buoyancy at CB.
    pub x_offset_m: f64,
}

/// Hydrodynamic coefficients of paper eqs. 6–8 (Table II) and the envelope of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydroCoefficients {
    /// K_D0 (kg/m).
    pub k_d0: f64,
    /// K_D (kg/m/rad²).
    pub k_d: f64,
    /// K_L0 (kg/m).
    pub k_l0: f64,
    /// K_α (kg/m/rad).
    pub k_alpha: f64,
    /// K_M0 (kg).
    pub k_m0: f64,
    /// K_M (kg/rad).
    pub k_m: f64,
    /// K_q (kg·s/rad), multiplies q·V² (docs/model.md §3).
    pub k_q: f64,
    /// K_Ω1 (N·m·s/rad), speed-independent linear pitch damping.
    pub k_omega1: f64,
    /// K_Ω2 (N·m·s²/rad²), speed-independent quadratic pitch damping, times q|q|.
    pub k_omega2: f64,
    /// α is held at ±α_max inside L and M_DL (rad).
    pub alpha_max_rad: f64,
    /// Below this speed α is not counted as outside the envelope (m/s).
    pub envelope_min_speed_m_s: f64,
}

/// The hull's Myring profile (paper Table I; Myring 1976), in SI units. The dynamics do not
/// use it: `sepiida hull` derives volume, added mass and coefficients from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullShape {
    /// a: nose length (m).
    pub nose_length_m: f64,
    /// a_offset: length cut off the nose tip (m).
    pub nose_offset_m: f64,
    /// b: mid-body length, flange included (m).
    pub mid_length_m: f64,
    /// b2: aft part of the mid-body that is a flange ring (m).
    pub flange_length_m: f64,
    /// r_m: radius of the flange ring (m).
    pub flange_radius_m: f64,
    /// c: tail length (m).
    pub tail_length_m: f64,
    /// c_offset: length cut off the tail end (m).
    pub tail_offset_m: f64,
    /// d: maximum diameter of the profile (m).
    pub max_diameter_m: f64,
    /// n: nose exponent (2 is elliptic).
    pub nose_exponent: f64,
    /// θ: tail half-angle at the end (rad).
    pub tail_angle_rad: f64,
}

impl HullShape {
    /// The profile's length, nose tip to tail end, offsets cut off (m).
    pub fn length_m(&self) -> f64 {
        self.nose_length_m - self.nose_offset_m + self.mid_length_m + self.tail_length_m
            - self.tail_offset_m
    }
}

/// A validated vehicle, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Display name.
    pub name: String,
    /// m_total: the whole vehicle (kg); constant, the pump moves fluid inside.
    pub mass_total_kg: f64,
    /// J_h: pitch inertia of the hull and everything fixed, about CB (kg·m²).
    pub hull_inertia_kg_m2: f64,
    /// Optional fixed offset mass (bottom-heaviness).
    pub offset_mass: PointMass,
    /// Hull length (m).
    pub length_m: f64,
    /// Hull diameter (m).
    pub diameter_m: f64,
    /// The hull's Myring profile.
    pub hull_shape: HullShape,
    /// m_f1 = −X_u̇ (kg).
    pub added_mass_surge_kg: f64,
    /// m_f3 = −Z_ẇ (kg).
    pub added_mass_heave_kg: f64,
    /// J_f2 = −M_q̇ (kg·m²).
    pub added_inertia_pitch_kg_m2: f64,
    /// The movable mass and its actuator.
    pub movable: MovableMassSpec,
    /// The ballast bladder and its pump.
    pub bladder: BladderSpec,
    /// Lift, drag and moment coefficients.
    pub hydro: HydroCoefficients,
    /// Water density ρ (kg/m³).
    pub water_density_kg_m3: f64,
    /// Gravity g (m/s²).
    pub gravity_m_s2: f64,
    /// `[[lifting_surface]]` and `[pressure_hull]`, for the hull tool; the dynamics take
    /// their results through the added masses and the hydrodynamic coefficients.
    pub design: HullDesign,
}

impl Vehicle {
    /// Parse and validate a vehicle file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        let file: VehicleFile = toml::from_str(text).map_err(VehicleError::Parse)?;
        file.validate()
    }

    /// m_h = m_total − m̄ − m_w: the mass centred at CB (docs/model.md §2).
    pub fn hull_mass_kg(&self) -> f64 {
        self.mass_total_kg - self.movable.mass_kg - self.offset_mass.mass_kg
    }

    /// V_hull, the displaced volume without the bladder (m³), derived so that the vehicle is
    /// neutral at the bladder's neutral volume (docs/model.md §4).
    pub fn hull_volume_m3(&self) -> f64 {
        self.mass_total_kg / self.water_density_kg_m3 - self.bladder.neutral_m3
    }

    /// Net heaviness m0 = m_total − ρ(V_hull + V_b) (kg; positive sinks). Written as
    /// ρ(V_neutral − V_b), which is the same by the definition of V_hull and is exactly zero at
    /// the neutral volume, so a vehicle trimmed neutral does not drift by round-off.
    #[inline]
    pub fn net_heaviness_kg(&self, bladder_m3: f64) -> f64 {
        self.water_density_kg_m3 * (self.bladder.neutral_m3 - bladder_m3)
    }

    /// Bladder volume giving net heaviness `m0_kg` (m³), not limited to the bladder's range.
    pub fn bladder_for_heaviness_m3(&self, m0_kg: f64) -> f64 {
        self.bladder.neutral_m3 - m0_kg / self.water_density_kg_m3
    }

    /// Pitch at rest in still water for a stroke position and bladder volume: the angle where
    /// the gravity and buoyancy torques about CB cancel (docs/model.md §7: atan(−r_p1/r_p3) for
    /// the bare movable mass). `None` when the vehicle is not bottom-heavy, so that no stable
    /// rest exists.
    pub fn rest_pitch_rad(&self, r_m: f64, bladder_m3: f64) -> Option<f64> {
        // Torque = g (A cosθ − B sinθ); zero at tanθ = A/B, stable where B > 0.
        let (a, b) = self.static_torque_terms(self.movable.r_p1(r_m), bladder_m3);
        (b > 0.0).then(|| a.atan2(b))
    }

    /// (A, B) with the static torque about CB = g (A cosθ − B sinθ) for a movable mass at r_p1.
    pub(crate) fn static_torque_terms(&self, r_p1: f64, bladder_m3: f64) -> (f64, f64) {
        let m = self.movable.mass_kg;
        let w = self.offset_mass;
        let delta_v = bladder_m3 - self.bladder.neutral_m3;
        let a = -m * r_p1 - w.mass_kg * w.x_m
            + self.bladder.x_offset_m * self.water_density_kg_m3 * delta_v;
        let b = m * self.movable.z_offset_m + w.mass_kg * w.z_m;
        (a, b)
    }
}

// ---------------------------------------------------------------------------------------
// The file as written. Field names carry the unit used in the file.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    vehicle: MetaSection,
    mass: MassSection,
    hull: HullSection,
    added_mass: AddedMassSection,
    movable_mass: MovableMassSection,
    ballast: BallastSection,
    hydrodynamics: HydroSection,
    environment: EnvironmentSection,
    // Hull design only (`sepiida hull`), checked here with the rest so that every command
    // refuses the same file alike (hull_design).
    #[serde(default)]
    lifting_surface: Vec<SurfaceEntry>,
    pressure_hull: Option<PressureEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetaSection {
    name: String,
    #[allow(dead_code)] // shown to people reading the file, not used by the model
    description: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MassSection {
    total_kg: f64,
    hull_pitch_inertia_kg_m2: f64,
    offset_kg: f64,
    offset_x_cm: f64,
    offset_z_cm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HullSection {
    length_m: f64,
    diameter_m: f64,
    nose_length_mm: f64,
    nose_offset_mm: f64,
    mid_length_mm: f64,
    flange_length_mm: f64,
    flange_radius_mm: f64,
    tail_length_mm: f64,
    tail_offset_mm: f64,
    max_diameter_mm: f64,
    nose_exponent: f64,
    tail_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AddedMassSection {
    m_f1_kg: f64,
    m_f3_kg: f64,
    j_f2_kg_m2: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MovableMassSection {
    mass_kg: f64,
    stroke_cm: f64,
    pwm_max: f64,
    z_offset_cm: f64,
    max_speed_cm_s: f64,
    time_constant_s: f64,
    /// Optional: without it the mass reaches the full stroke (files written before the end
    /// stop was modelled load unchanged).
    #[serde(default)]
    end_stop_cm: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BallastSection {
    capacity_cm3: f64,
    neutral_cm3: f64,
    max_flow_cm3_s: f64,
    time_constant_s: f64,
    x_offset_cm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HydroSection {
    k_d0: f64,
    k_d: f64,
    k_l0: f64,
    k_alpha: f64,
    k_m0: f64,
    k_m: f64,
    k_q: f64,
    k_omega1: f64,
    k_omega2: f64,
    alpha_max_deg: f64,
    envelope_min_speed_m_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSection {
    water_density_kg_m3: f64,
    gravity_m_s2: f64,
}

const CM: f64 = 0.01;
const MM: f64 = 0.001;
const CM3: f64 = 1e-6;

impl VehicleFile {
    fn validate(self) -> Result<Vehicle, VehicleError> {
        use End::{Closed, Open};
        let m = &self.mass;
        check(
            "mass.total_kg",
            m.total_kg,
            Open(0.0),
            Closed(10_000.0),
            "kg",
        )?;
        let mm = &self.movable_mass;
        check(
            "movable_mass.mass_kg",
            mm.mass_kg,
            Open(0.0),
            Open(m.total_kg),
            "kg (less than mass.total_kg)",
        )?;
        check(
            "mass.offset_kg",
            m.offset_kg,
            Closed(0.0),
            Open(m.total_kg - mm.mass_kg),
            "kg (less than mass.total_kg − movable_mass.mass_kg)",
        )?;
        check(
            "mass.hull_pitch_inertia_kg_m2",
            m.hull_pitch_inertia_kg_m2,
            Open(0.0),
            Closed(1.0e4),
            "kg·m²",
        )?;

        let h = &self.hull;
        check("hull.length_m", h.length_m, Open(0.0), Closed(50.0), "m")?;
        check(
            "hull.diameter_m",
            h.diameter_m,
            Open(0.0),
            Open(h.length_m),
            "m (less than hull.length_m)",
        )?;
        check(
            "hull.max_diameter_mm",
            h.max_diameter_mm,
            Open(0.0),
            Closed(10_000.0),
            "mm",
        )?;
        check(
            "hull.nose_length_mm",
            h.nose_length_mm,
            Open(0.0),
            Closed(100_000.0),
            "mm",
        )?;
        check(
            "hull.nose_offset_mm",
            h.nose_offset_mm,
            Closed(0.0),
            Open(h.nose_length_mm),
            "mm (shorter than hull.nose_length_mm)",
        )?;
        check(
            "hull.mid_length_mm",
            h.mid_length_mm,
            Closed(0.0),
            Closed(100_000.0),
            "mm",
        )?;
        check(
            "hull.flange_length_mm",
            h.flange_length_mm,
            Closed(0.0),
            Closed(h.mid_length_mm),
            "mm (part of hull.mid_length_mm)",
        )?;
        check(
            "hull.flange_radius_mm",
            h.flange_radius_mm,
            Open(0.0),
            Closed(h.max_diameter_mm),
            "mm (at most twice the body radius)",
        )?;
        check(
            "hull.tail_length_mm",
            h.tail_length_mm,
            Open(0.0),
            Closed(100_000.0),
            "mm",
        )?;
        check(
            "hull.tail_offset_mm",
            h.tail_offset_mm,
            Closed(0.0),
            Open(h.tail_length_mm),
            "mm (shorter than hull.tail_length_mm)",
        )?;
        check(
            "hull.nose_exponent",
            h.nose_exponent,
            Closed(1.0),
            Closed(10.0),
            "",
        )?;
        // The Myring tail cubic falls monotonically only while 3d/(2c²) − tanθ/c ≥ 0; the
        // limit is rounded down to 0.1° so that the message shows a value that passes.
        let steepest_deg = ((1.5 * h.max_diameter_mm / h.tail_length_mm)
            .atan()
            .to_degrees()
            * 10.0)
            .floor()
            / 10.0;
        check(
            "hull.tail_angle_deg",
            h.tail_angle_deg,
            Closed(0.0),
            Closed(steepest_deg),
            "deg (atan(3d/(2c)): a steeper Myring tail bulges out)",
        )?;
        let half_len_cm = 50.0 * h.length_m;
        let radius_cm = 50.0 * h.diameter_m;
        check(
            "mass.offset_x_cm",
            m.offset_x_cm,
            Closed(-half_len_cm),
            Closed(half_len_cm),
            "cm (inside the hull)",
        )?;
        check(
            "mass.offset_z_cm",
            m.offset_z_cm,
            Closed(-radius_cm),
            Closed(radius_cm),
            "cm (inside the hull)",
        )?;

        let a = &self.added_mass;
        check(
            "added_mass.m_f1_kg",
            a.m_f1_kg,
            Closed(0.0),
            Closed(1.0e4),
            "kg",
        )?;
        check(
            "added_mass.m_f3_kg",
            a.m_f3_kg,
            Closed(0.0),
            Closed(1.0e4),
            "kg",
        )?;
        check(
            "added_mass.j_f2_kg_m2",
            a.j_f2_kg_m2,
            Closed(0.0),
            Closed(1.0e4),
            "kg·m²",
        )?;

        check(
            "movable_mass.stroke_cm",
            mm.stroke_cm,
            Open(0.0),
            Closed(100.0 * h.length_m),
            "cm (no longer than the hull)",
        )?;
        check(
            "movable_mass.pwm_max",
            mm.pwm_max,
            Open(0.0),
            Closed(65_535.0),
            "counts",
        )?;
        check(
            "movable_mass.z_offset_cm",
            mm.z_offset_cm,
            Closed(-radius_cm),
            Closed(radius_cm),
            "cm (inside the hull)",
        )?;
        check(
            "movable_mass.max_speed_cm_s",
            mm.max_speed_cm_s,
            Open(0.0),
            Closed(100.0),
            "cm/s",
        )?;
        check(
            "movable_mass.time_constant_s",
            mm.time_constant_s,
            Open(0.0),
            Closed(60.0),
            "s",
        )?;
        if let Some(stop) = mm.end_stop_cm {
            check(
                "movable_mass.end_stop_cm",
                stop,
                Open(0.0),
                Closed(mm.stroke_cm),
                "cm (within movable_mass.stroke_cm)",
            )?;
        }

        let b = &self.ballast;
        let hull_cm3 = 0.25 * std::f64::consts::PI * h.diameter_m.powi(2) * h.length_m / CM3;
        check(
            "ballast.capacity_cm3",
            b.capacity_cm3,
            Open(0.0),
            Closed(hull_cm3),
            "cm³ (at most the hull's cylinder volume)",
        )?;
        check(
            "ballast.neutral_cm3",
            b.neutral_cm3,
            Closed(0.0),
            Closed(b.capacity_cm3),
            "cm³ (within the bladder's capacity)",
        )?;
        check(
            "ballast.max_flow_cm3_s",
            b.max_flow_cm3_s,
            Open(0.0),
            Closed(1.0e4),
            "cm³/s",
        )?;
        check(
            "ballast.time_constant_s",
            b.time_constant_s,
            Open(0.0),
            Closed(600.0),
            "s",
        )?;
        check(
            "ballast.x_offset_cm",
            b.x_offset_cm,
            Closed(-half_len_cm),
            Closed(half_len_cm),
            "cm (inside the hull)",
        )?;

        let y = &self.hydrodynamics;
        // Signs are free (the paper's K_D is negative, K_L0 too); only finiteness and the
        // dissipative sign of the damping terms are physics.
        for (key, v) in [
            ("hydrodynamics.k_d0", y.k_d0),
            ("hydrodynamics.k_d", y.k_d),
            ("hydrodynamics.k_l0", y.k_l0),
            ("hydrodynamics.k_alpha", y.k_alpha),
            ("hydrodynamics.k_m0", y.k_m0),
            ("hydrodynamics.k_m", y.k_m),
        ] {
            check(key, v, Closed(-1.0e6), Closed(1.0e6), "")?;
        }
        check(
            "hydrodynamics.k_d0",
            y.k_d0,
            Closed(0.0),
            Closed(1.0e6),
            "kg/m (drag at α = 0 cannot push)",
        )?;
        check(
            "hydrodynamics.k_q",
            y.k_q,
            Closed(-1.0e6),
            Closed(0.0),
            "kg·s/rad (damping: ≤ 0)",
        )?;
        check(
            "hydrodynamics.k_omega1",
            y.k_omega1,
            Closed(-1.0e6),
            Closed(0.0),
            "N·m·s/rad (damping: ≤ 0)",
        )?;
        check(
            "hydrodynamics.k_omega2",
            y.k_omega2,
            Closed(-1.0e6),
            Closed(0.0),
            "N·m·s²/rad² (damping: ≤ 0)",
        )?;
        check(
            "hydrodynamics.alpha_max_deg",
            y.alpha_max_deg,
            Open(0.0),
            Open(90.0),
            "deg",
        )?;
        check(
            "hydrodynamics.envelope_min_speed_m_s",
            y.envelope_min_speed_m_s,
            Closed(0.0),
            Closed(10.0),
            "m/s",
        )?;

        let e = &self.environment;
        check(
            "environment.water_density_kg_m3",
            e.water_density_kg_m3,
            Closed(990.0),
            Closed(1050.0),
            "kg/m³",
        )?;
        check(
            "environment.gravity_m_s2",
            e.gravity_m_s2,
            Closed(9.7),
            Closed(9.9),
            "m/s²",
        )?;
        check(
            "ballast.neutral_cm3",
            b.neutral_cm3,
            Closed(0.0),
            Open(m.total_kg / e.water_density_kg_m3 / CM3),
            "cm³ (less than the volume of water weighing mass.total_kg)",
        )?;

        let shape = HullShape {
            nose_length_m: h.nose_length_mm * MM,
            nose_offset_m: h.nose_offset_mm * MM,
            mid_length_m: h.mid_length_mm * MM,
            flange_length_m: h.flange_length_mm * MM,
            flange_radius_m: h.flange_radius_mm * MM,
            tail_length_m: h.tail_length_mm * MM,
            tail_offset_m: h.tail_offset_mm * MM,
            max_diameter_m: h.max_diameter_mm * MM,
            nose_exponent: h.nose_exponent,
            tail_angle_rad: h.tail_angle_deg.to_radians(),
        };
        let design = HullDesign::check(
            self.lifting_surface,
            self.pressure_hull,
            shape.length_m(),
            shape.max_diameter_m,
        )?;

        Ok(Vehicle {
            name: self.vehicle.name,
            mass_total_kg: m.total_kg,
            hull_inertia_kg_m2: m.hull_pitch_inertia_kg_m2,
            offset_mass: PointMass {
                mass_kg: m.offset_kg,
                x_m: m.offset_x_cm * CM,
                z_m: m.offset_z_cm * CM,
            },
            length_m: h.length_m,
            diameter_m: h.diameter_m,
            hull_shape: shape,
            added_mass_surge_kg: a.m_f1_kg,
            added_mass_heave_kg: a.m_f3_kg,
            added_inertia_pitch_kg_m2: a.j_f2_kg_m2,
            movable: MovableMassSpec {
                mass_kg: mm.mass_kg,
                stroke_m: mm.stroke_cm * CM,
                pwm_max: mm.pwm_max,
                z_offset_m: mm.z_offset_cm * CM,
                max_speed_m_s: mm.max_speed_cm_s * CM,
                time_constant_s: mm.time_constant_s,
                end_stop_m: mm.end_stop_cm.unwrap_or(mm.stroke_cm) * CM,
            },
            bladder: BladderSpec {
                capacity_m3: b.capacity_cm3 * CM3,
                neutral_m3: b.neutral_cm3 * CM3,
                max_flow_m3_s: b.max_flow_cm3_s * CM3,
                time_constant_s: b.time_constant_s,
                x_offset_m: b.x_offset_cm * CM,
            },
            hydro: HydroCoefficients {
                k_d0: y.k_d0,
                k_d: y.k_d,
                k_l0: y.k_l0,
                k_alpha: y.k_alpha,
                k_m0: y.k_m0,
                k_m: y.k_m,
                k_q: y.k_q,
                k_omega1: y.k_omega1,
                k_omega2: y.k_omega2,
                alpha_max_rad: y.alpha_max_deg.to_radians(),
                envelope_min_speed_m_s: y.envelope_min_speed_m_s,
            },
            water_density_kg_m3: e.water_density_kg_m3,
            gravity_m_s2: e.gravity_m_s2,
            design,
        })
    }
}
