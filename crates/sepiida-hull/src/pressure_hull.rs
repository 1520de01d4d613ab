//! Pressure hull: stresses and elastic buckling of a circular tube under external water
//! pressure, safety factors at a depth, and the depth at which each limit is reached.
//!
//! - Pressure p = ρ g h (paper §4.1).
//! - Thin wall (mean radius R, wall t): hoop σ = pR/t, axial pR/(2t) (closed ends).
//! - Lamé thick wall, external pressure p on outer radius b, inner a, closed ends: at the
//!   inner surface σ_θ = −2pb²/(b² − a²), σ_r = 0, σ_z = −pb²/(b² − a²); von Mises
//!   σ_vm = √3 p b²/(b² − a²), the largest in the wall.
//! - Buckling, Roark (*Formulas for Stress and Strain*, 6th ed., Table 35, cases 19a/19b,
//!   after Saunders & Windenburg / von Mises), R the mean radius, l the unsupported length
//!   between rings or end caps held circular:
//!   long tube (l ≥ 4.90 R √(R/t)): p_cr = E/(4(1−ν²)) (t/R)³;
//!   short tube: p_cr = 0.807 E t²/(l R) [(1/(1−ν²))³ t²/R²]^(1/4).
//!   The short-tube formula is approximate and falls below the long-tube value just short of
//!   the critical length, where a shorter tube cannot be weaker: for l < l_c we take the
//!   larger of the two.
//!
//! Elastic buckling of a perfect tube; real tubes with out-of-roundness collapse lower:
//!
//! - Collapse with ovality, DNVGL-ST-F101 (2017) §5.4.4.2 ("system collapse", the same
//!   equation as DNV-OS-F101 (2010) Sec. 5 D401), D the outside diameter, t the wall:
//!   (p_c − p_el)(p_c² − p_p²) = p_c p_el p_p f0 D/t, with the elastic collapse pressure
//!   p_el = 2E(t/D)³/(1 − ν²), the plastic p_p = f_y α_fab 2t/D, the ovality
//!   f0 = (D_max − D_min)/D (the standard takes f0 ≥ 0.005) and the fabrication factor α_fab
//!   (1.00 seamless, 0.93 UO/TRB/ERW, 0.85 UOE pipe). The root in (0, min(p_el, p_p)] is
//!   the collapse pressure; with f0 = 0 it is min(p_el, p_p).
//! - The standard's p_el is that of an infinitely long pipe. A pressure hull is a short tube
//!   held round by its end caps: [`Tube::collapse`] also gives the collapse pressure with
//!   p_el raised by the ratio of Roark's buckling pressure at the unsupported length to the
//!   long-tube one (1 for a long tube, where it is the standard's value unchanged). That
//!   length correction is our extension, documented in docs/hull.md §6.

use crate::HullError;

/// An isotropic hull material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name for reports.
    pub name: String,
    /// Yield strength (Pa).
    pub yield_pa: f64,
    /// Young's modulus (Pa).
    pub youngs_pa: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

impl Material {
    /// Aluminium 6061-T6: yield 276 MPa, E = 68.9 GPa, ν = 0.33 (ASM / MatWeb data sheet).
    pub fn aluminium_6061_t6() -> Self {
        Self {
            name: "aluminium 6061-T6".into(),
            yield_pa: 276e6,
            youngs_pa: 68.9e9,
            poisson: 0.33,
        }
    }

    /// A built-in material by name (case ignored): `al6061-t6` (or `6061-t6`).
    pub fn by_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "al6061-t6" | "6061-t6" => Some(Self::aluminium_6061_t6()),
            _ => None,
        }
    }

    /// A material from its yield strength, Young's modulus and Poisson's ratio, checked.
    pub fn new(name: &str, yield_pa: f64, youngs_pa: f64, poisson: f64) -> Result<Self, HullError> {
        let check = |field, value: f64, ok: bool, allowed: &str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(HullError::OutOfRange {
                    field,
                    value,
                    allowed: allowed.into(),
                })
            }
        };
        check("yield_pa", yield_pa, yield_pa > 0.0, "(0, ∞) Pa")?;
        check("youngs_pa", youngs_pa, youngs_pa > 0.0, "(0, ∞) Pa")?;
        check(
            "poisson",
            poisson,
            (0.0..0.5).contains(&poisson),
            "[0, 0.5)",
        )?;
        Ok(Self {
            name: name.into(),
            yield_pa,
            youngs_pa,
            poisson,
        })
    }
}

/// A circular tube: the cylindrical part of the pressure hull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tube {
    /// Outside radius (m).
    pub outer_radius_m: f64,
    /// Wall thickness (m).
    pub wall_m: f64,
    /// Unsupported length between end caps or rings that hold it circular (m).
    pub unsupported_length_m: f64,
}

impl Tube {
    /// Check the dimensions: 0 < t < outer radius, length > 0.
    pub fn validate(&self) -> Result<(), HullError> {
        if !(self.outer_radius_m.is_finite() && self.outer_radius_m > 0.0) {
            return Err(HullError::OutOfRange {
                field: "outer_radius_m",
                value: self.outer_radius_m,
                allowed: "(0, ∞) m".into(),
            });
        }
        if !(self.wall_m.is_finite() && self.wall_m > 0.0 && self.wall_m < self.outer_radius_m) {
            return Err(HullError::OutOfRange {
                field: "wall_m",
                value: self.wall_m,
                allowed: format!(
                    "(0, {}) m (less than the outer radius)",
                    self.outer_radius_m
                ),
            });
        }
        if !(self.unsupported_length_m.is_finite() && self.unsupported_length_m > 0.0) {
            return Err(HullError::OutOfRange {
                field: "unsupported_length_m",
                value: self.unsupported_length_m,
                allowed: "(0, ∞) m".into(),
            });
        }
        Ok(())
    }

    /// Mean radius R = b − t/2 (m).
    pub fn mean_radius(&self) -> f64 {
        self.outer_radius_m - 0.5 * self.wall_m
    }

    /// Thin-wall hoop stress magnitude pR/t (Pa) at pressure p.
    pub fn thin_hoop_stress(&self, p: f64) -> f64 {
        p * self.mean_radius() / self.wall_m
    }

    /// Thin-wall axial stress magnitude pR/(2t) (Pa).
    pub fn thin_axial_stress(&self, p: f64) -> f64 {
        0.5 * self.thin_hoop_stress(p)
    }

    fn lame_factor(&self) -> f64 {
        let b = self.outer_radius_m;
        let a = b - self.wall_m;
        b * b / (b * b - a * a)
    }

    /// Lamé hoop stress magnitude at the inner surface, 2pb²/(b² − a²) (Pa).
    pub fn lame_hoop_stress(&self, p: f64) -> f64 {
        2.0 * p * self.lame_factor()
    }

    /// Lamé axial stress magnitude with closed ends, pb²/(b² − a²) (Pa).
    pub fn lame_axial_stress(&self, p: f64) -> f64 {
        p * self.lame_factor()
    }

    /// Von Mises stress at the inner surface, √3 pb²/(b² − a²) (Pa).
    pub fn von_mises_stress(&self, p: f64) -> f64 {
        3f64.sqrt() * p * self.lame_factor()
    }

    /// Roark's critical length 4.90 R √(R/t) beyond which the tube buckles as a long tube (m).
    pub fn critical_length(&self) -> f64 {
        let r = self.mean_radius();
        4.90 * r * (r / self.wall_m).sqrt()
    }

    /// Long-tube buckling pressure E/(4(1−ν²)) (t/R)³ (Pa).
    pub fn long_tube_buckling(&self, m: &Material) -> f64 {
        m.youngs_pa / (4.0 * (1.0 - m.poisson * m.poisson))
            * (self.wall_m / self.mean_radius()).powi(3)
    }

    /// Short-tube buckling pressure 0.807 E t²/(l R) [(1/(1−ν²))³ t²/R²]^(1/4) (Pa).
    pub fn short_tube_buckling(&self, m: &Material) -> f64 {
        let (t, r, l) = (self.wall_m, self.mean_radius(), self.unsupported_length_m);
        let nu = 1.0 / (1.0 - m.poisson * m.poisson);
        0.807 * m.youngs_pa * t * t / (l * r) * (nu.powi(3) * t * t / (r * r)).powf(0.25)
    }

    /// The buckling pressure for this tube's unsupported length (Pa), and whether it is a
    /// long tube.
    pub fn buckling_pressure(&self, m: &Material) -> (f64, bool) {
        let long = self.long_tube_buckling(m);
        if self.unsupported_length_m >= self.critical_length() {
            (long, true)
        } else {
            (self.short_tube_buckling(m).max(long), false)
        }
    }

    /// D/t with D the outside diameter.
    pub fn d_over_t(&self) -> f64 {
        2.0 * self.outer_radius_m / self.wall_m
    }

    /// Collapse with out-of-roundness: DNV-ST-F101 as written (long pipe) and with the
    /// unsupported length's elastic pressure (see the module notes).
    pub fn collapse(&self, m: &Material, inputs: &CollapseInputs) -> Collapse {
        let d = 2.0 * self.outer_radius_m;
        let p_el = dnv_elastic_pressure(d, self.wall_m, m);
        let p_p = dnv_plastic_pressure(d, self.wall_m, m.yield_pa, inputs.fabrication_factor);
        let (p_buckle, _) = self.buckling_pressure(m);
        let length_factor = p_buckle / self.long_tube_buckling(m);
        let dt = self.d_over_t();
        Collapse {
            elastic_long_pa: p_el,
            plastic_pa: p_p,
            collapse_long_pa: dnv_collapse_pressure(p_el, p_p, inputs.ovality, dt),
            length_factor,
            collapse_pa: dnv_collapse_pressure(length_factor * p_el, p_p, inputs.ovality, dt),
        }
    }

    /// Safety factors and limit depths at `depth_m` in water of density `rho`.
    pub fn check(&self, m: &Material, depth_m: f64, rho: f64, g: f64) -> TubeCheck {
        let p = water_pressure(depth_m, rho, g);
        let (p_buckle, long) = self.buckling_pressure(m);
        let depth = |limit_pa: f64| limit_pa / (rho * g);
        // Stresses are linear in p: the limit pressure is p × SF.
        let sf_thin = m.yield_pa / self.thin_hoop_stress(p);
        let sf_vm = m.yield_pa / self.von_mises_stress(p);
        TubeCheck {
            pressure_pa: p,
            thin_hoop_pa: self.thin_hoop_stress(p),
            thin_axial_pa: self.thin_axial_stress(p),
            lame_hoop_pa: self.lame_hoop_stress(p),
            lame_axial_pa: self.lame_axial_stress(p),
            von_mises_pa: self.von_mises_stress(p),
            safety_thin_hoop: sf_thin,
            safety_von_mises: sf_vm,
            buckling_pa: p_buckle,
            long_tube: long,
            safety_buckling: p_buckle / p,
            depth_thin_hoop_m: depth(p * sf_thin),
            depth_von_mises_m: depth(p * sf_vm),
            depth_buckling_m: depth(p_buckle),
        }
    }
}

/// p = ρ g h (Pa), gauge.
pub fn water_pressure(depth_m: f64, rho: f64, g: f64) -> f64 {
    rho * g * depth_m
}

/// DNV-ST-F101's elastic collapse pressure of a long pipe, p_el = 2E(t/D)³/(1 − ν²), D the
/// outside diameter (Pa).
pub fn dnv_elastic_pressure(outside_diameter_m: f64, wall_m: f64, m: &Material) -> f64 {
    2.0 * m.youngs_pa * (wall_m / outside_diameter_m).powi(3) / (1.0 - m.poisson * m.poisson)
}

/// DNV-ST-F101's plastic collapse pressure p_p = f_y α_fab 2t/D (Pa).
pub fn dnv_plastic_pressure(
    outside_diameter_m: f64,
    wall_m: f64,
    yield_pa: f64,
    fabrication_factor: f64,
) -> f64 {
    yield_pa * fabrication_factor * 2.0 * wall_m / outside_diameter_m
}

/// The root of DNV-ST-F101's collapse equation (p − p_el)(p² − p_p²) = p p_el p_p f0 D/t in
/// (0, min(p_el, p_p)] (Pa): the left side minus the right is p_el p_p² > 0 at 0 and
/// −p_el p_p f0 (D/t) min(p_el, p_p) ≤ 0 at the upper end, and has no other root between,
/// so bisection finds it to round-off.
pub fn dnv_collapse_pressure(p_el: f64, p_p: f64, ovality: f64, d_over_t: f64) -> f64 {
    let f = |p: f64| (p - p_el) * (p * p - p_p * p_p) - p * p_el * p_p * ovality * d_over_t;
    let (mut lo, mut hi) = (0.0, p_el.min(p_p));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The out-of-roundness inputs of the collapse check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollapseInputs {
    /// f0 = (D_max − D_min)/D.
    pub ovality: f64,
    /// α_fab.
    pub fabrication_factor: f64,
}

impl CollapseInputs {
    /// f0 = 0.005 (the standard's lower bound) and α_fab = 1 (seamless or extruded tube):
    /// the defaults of a vehicle file without them, choices stated as such.
    pub fn default_choices() -> Self {
        Self {
            ovality: 0.005,
            fabrication_factor: 1.0,
        }
    }

    /// Check the ranges: 0 ≤ f0 ≤ 0.05, 0 < α_fab ≤ 1.
    pub fn validate(&self) -> Result<(), HullError> {
        if !(self.ovality.is_finite() && (0.0..=0.05).contains(&self.ovality)) {
            return Err(HullError::OutOfRange {
                field: "ovality",
                value: self.ovality,
                allowed: "[0, 0.05] ((D_max − D_min)/D)".into(),
            });
        }
        if !(self.fabrication_factor.is_finite()
            && self.fabrication_factor > 0.0
            && self.fabrication_factor <= 1.0)
        {
            return Err(HullError::OutOfRange {
                field: "fabrication_factor",
                value: self.fabrication_factor,
                allowed: "(0, 1] (α_fab: 1.00 seamless, 0.93 UO/TRB/ERW, 0.85 UOE)".into(),
            });
        }
        Ok(())
    }
}

/// The collapse pressures of a tube with out-of-roundness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collapse {
    /// DNV's p_el of a long pipe (Pa).
    pub elastic_long_pa: f64,
    /// DNV's p_p (Pa).
    pub plastic_pa: f64,
    /// The standard's collapse pressure, long pipe (Pa).
    pub collapse_long_pa: f64,
    /// Roark's buckling pressure at the unsupported length over the long-tube one (≥ 1).
    pub length_factor: f64,
    /// The collapse pressure with p_el × length_factor (Pa); the rated one.
    pub collapse_pa: f64,
}

/// The results of [`Tube::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeCheck {
    /// p (Pa).
    pub pressure_pa: f64,
    /// Thin-wall hoop stress (Pa, compressive).
    pub thin_hoop_pa: f64,
    /// Thin-wall axial stress (Pa, compressive).
    pub thin_axial_pa: f64,
    /// Lamé hoop stress at the inner surface (Pa, compressive).
    pub lame_hoop_pa: f64,
    /// Lamé axial stress (Pa, compressive).
    pub lame_axial_pa: f64,
    /// Von Mises stress at the inner surface (Pa).
    pub von_mises_pa: f64,
    /// Yield over thin-wall hoop stress.
    pub safety_thin_hoop: f64,
    /// Yield over Lamé von Mises stress.
    pub safety_von_mises: f64,
    /// Elastic buckling pressure (Pa).
    pub buckling_pa: f64,
    /// Whether the long-tube formula applied.
    pub long_tube: bool,
    /// Buckling pressure over p.
    pub safety_buckling: f64,
    /// Depth at which the thin-wall hoop stress reaches yield (m).
    pub depth_thin_hoop_m: f64,
    /// Depth at which the von Mises stress reaches yield (m).
    pub depth_von_mises_m: f64,
    /// Depth at which the tube buckles (m).
    pub depth_buckling_m: f64,
}

/// The wall thickness that gives `target` safety factor for the limit picked by `sf` (a
/// function of the tube with that wall), found by bisection between 1 µm and the radius.
/// `None` when even a solid wall falls short or the thinnest wall exceeds the target.
pub fn wall_for_safety_factor(
    outer_radius_m: f64,
    unsupported_length_m: f64,
    target: f64,
    sf: impl Fn(&Tube) -> f64,
) -> Option<f64> {
    let at = |t: f64| {
        sf(&Tube {
            outer_radius_m,
            wall_m: t,
            unsupported_length_m,
        }) - target
    };
    let (mut lo, mut hi) = (1e-6, outer_radius_m * (1.0 - 1e-9));
    if at(lo) > 0.0 || at(hi) < 0.0 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if at(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lame_tends_to_thin_wall_for_thin_tubes() {
        let t = Tube {
            outer_radius_m: 1.0,
            wall_m: 1e-4,
            unsupported_length_m: 1.0,
        };
        let p = 1e5;
        assert!((t.lame_hoop_stress(p) / t.thin_hoop_stress(p) - 1.0).abs() < 1e-3);
        // Thin-wall von Mises with σθ = pR/t, σz = pR/2t: (√3/2) pR/t.
        let vm_thin = 3f64.sqrt() / 2.0 * t.thin_hoop_stress(p);
        assert!((t.von_mises_stress(p) / vm_thin - 1.0).abs() < 1e-3);
    }

    #[test]
    fn short_tube_at_the_critical_length_is_never_weaker_than_the_long_tube() {
        let m = Material::aluminium_6061_t6();
        let mut t = Tube {
            outer_radius_m: 0.08414,
            wall_m: 0.003,
            unsupported_length_m: 0.1,
        };
        let long = t.long_tube_buckling(&m);
        let mut prev = f64::INFINITY;
        for l in [0.1, 0.2, 0.5, 1.0, 2.0, 5.0] {
            t.unsupported_length_m = l;
            let (p, _) = t.buckling_pressure(&m);
            assert!(p >= long && p <= prev, "{l}: {p}");
            prev = p;
        }
        t.unsupported_length_m = 5.0;
        assert!(t.buckling_pressure(&m).1, "5 m is a long tube");
    }

    #[test]
    fn wall_for_safety_factor_inverts_the_check() {
        let m = Material::aluminium_6061_t6();
        let t = wall_for_safety_factor(0.08414, 0.75, 9.56, |tube| {
            tube.check(&m, 100.0, 1000.0, 9.81).safety_von_mises
        })
        .unwrap();
        let tube = Tube {
            outer_radius_m: 0.08414,
            wall_m: t,
            unsupported_length_m: 0.75,
        };
        assert!((tube.check(&m, 100.0, 1000.0, 9.81).safety_von_mises - 9.56).abs() < 1e-9);
    }

    #[test]
    fn collapse_without_ovality_is_the_smaller_of_elastic_and_plastic() {
        assert!((dnv_collapse_pressure(2.0e6, 5.0e6, 0.0, 50.0) - 2.0e6).abs() < 1e-3);
        assert!((dnv_collapse_pressure(9.0e6, 5.0e6, 0.0, 20.0) - 5.0e6).abs() < 1e-3);
        // Ovality lowers it, and more ovality lowers it more.
        let a = dnv_collapse_pressure(2.0e6, 5.0e6, 0.005, 50.0);
        let b = dnv_collapse_pressure(2.0e6, 5.0e6, 0.02, 50.0);
        assert!(b < a && a < 2.0e6, "{a} {b}");
        // It is a root of the standard's equation.
        let f = (a - 2.0e6) * (a * a - 25.0e12) - a * 2.0e6 * 5.0e6 * 0.005 * 50.0;
        assert!(f.abs() < 1e-6 * 2.0e6 * 25.0e12, "{f}");
    }

    #[test]
    fn a_long_tube_collapses_as_the_standard_says_a_short_one_higher() {
        let m = Material::aluminium_6061_t6();
        let inputs = CollapseInputs::default_choices();
        let long = Tube {
            outer_radius_m: 0.08414,
            wall_m: 0.00277,
            unsupported_length_m: 10.0,
        };
        let c = long.collapse(&m, &inputs);
        assert_eq!(c.length_factor, 1.0);
        assert_eq!(c.collapse_pa, c.collapse_long_pa);
        let short = Tube {
            unsupported_length_m: 0.75,
            ..long
        };
        let c = short.collapse(&m, &inputs);
        assert!(
            c.length_factor > 1.5 && c.collapse_pa > c.collapse_long_pa,
            "{c:?}"
        );
        assert!(c.collapse_pa < short.buckling_pressure(&m).0);
    }

    #[test]
    fn bad_collapse_inputs_are_refused() {
        let e = CollapseInputs {
            ovality: 0.2,
            fabrication_factor: 1.0,
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("`ovality` = 0.2 is not allowed: [0, 0.05]"),
            "{e}"
        );
        let e = CollapseInputs {
            ovality: 0.005,
            fabrication_factor: 1.2,
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("`fabrication_factor` = 1.2"), "{e}");
    }

    #[test]
    fn bad_poisson_ratio_is_refused() {
        let e = Material::new("x", 1e8, 1e10, 0.5).unwrap_err().to_string();
        assert_eq!(e, "`poisson` = 0.5 is not allowed: [0, 0.5)");
    }
}
