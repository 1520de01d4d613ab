//! The Myring tail as a pressure-bearing shell of revolution of uniform wall.
//!
//! Membrane theory of shells of revolution under external pressure p (Timoshenko &
//! Woinowsky-Krieger, *Theory of Plates and Shells*, ch. 14): at a station of radius r where
//! the meridian makes the angle α with the axis, the meridional force per unit length comes
//! from the axial balance of everything aft of the station, N_φ = p r/(2 cos α), and the
//! hoop force from the normal balance, N_θ = r₂(p − N_φ/r₁), with r₂ = r/cos α and 1/r₁ the
//! meridian's curvature (positive where the tail is convex, as a sphere; negative past its
//! inflection). Stresses N/t, von Mises of the two; the largest along the tail gives the
//! yield pressure. A cylinder gives pR/t and pR/2t (tested); a sphere would give pR/2t both
//! ways.
//!
//! Buckling: the tail taken as the cone through its end radii, with NASA SP-8019 (1968)'s
//! equivalent-cylinder formula for conical shells under hydrostatic pressure,
//! p_cr = 0.92 E γ / ((L/ρ̄)(ρ̄/t)^{5/2}), L the slant length, ρ̄ = (r₁ + r₂)/(2 cos α),
//! γ = 0.75 the knock-down SP-8019 recommends. An approximation of a curved tail, stated
//! as such; the report shows how far it is from governing.

use crate::geometry::{MyringHull, tail_coefficients};
use crate::pressure_hull::Material;

/// The tail between the flange and its end, with a uniform wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailShell {
    /// d/2: radius where the tail starts (m).
    pub radius_m: f64,
    /// c: untruncated tail length (m).
    pub length_m: f64,
    /// c_offset: length cut off the end (m).
    pub offset_m: f64,
    /// θ: the tail half-angle at its end (rad).
    pub angle_rad: f64,
    /// Wall (m).
    pub wall_m: f64,
}

/// The largest membrane stress along the tail, per unit pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailMembrane {
    /// Largest von Mises stress over p.
    pub von_mises_per_pa: f64,
    /// Where it is, aft of the tail's start (m).
    pub at_m: f64,
    /// Meridional and hoop stress over p there.
    pub meridional_per_pa: f64,
    /// Hoop stress over p there.
    pub hoop_per_pa: f64,
}

impl TailShell {
    /// The tail of a Myring hull with wall `wall_m`.
    pub fn of(hull: &MyringHull, wall_m: f64) -> Self {
        Self {
            radius_m: 0.5 * hull.diameter_m,
            length_m: hull.tail_length_m,
            offset_m: hull.tail_offset_m,
            angle_rad: hull.tail_angle_rad,
            wall_m,
        }
    }

    /// (r, r′, r″) at s aft of the tail's start.
    fn profile(&self, s: f64) -> (f64, f64, f64) {
        let (k2, k3) = tail_coefficients(2.0 * self.radius_m, self.length_m, self.angle_rad);
        (
            self.radius_m - k2 * s * s + k3 * s.powi(3),
            -2.0 * k2 * s + 3.0 * k3 * s * s,
            -2.0 * k2 + 6.0 * k3 * s,
        )
    }

    /// Membrane stresses over p at s: (meridional, hoop).
    pub fn membrane_at(&self, s: f64) -> (f64, f64) {
        let (r, dr, ddr) = self.profile(s);
        let cos_a = 1.0 / (1.0 + dr * dr).sqrt();
        let curvature = -ddr / (1.0 + dr * dr).powf(1.5);
        let n_phi = r / (2.0 * cos_a);
        let n_theta = r / cos_a * (1.0 - n_phi * curvature);
        (n_phi / self.wall_m, n_theta / self.wall_m)
    }

    /// The largest membrane von Mises stress along the tail, per unit pressure.
    pub fn membrane(&self) -> TailMembrane {
        let l = self.length_m - self.offset_m;
        let n = 2000;
        (0..=n)
            .map(|i| {
                let s = l * i as f64 / n as f64;
                let (sp, st) = self.membrane_at(s);
                TailMembrane {
                    von_mises_per_pa: (sp * sp - sp * st + st * st).sqrt(),
                    at_m: s,
                    meridional_per_pa: sp,
                    hoop_per_pa: st,
                }
            })
            .max_by(|a, b| a.von_mises_per_pa.total_cmp(&b.von_mises_per_pa))
            .expect("at least one station")
    }

    /// The pressure at which the largest membrane von Mises stress reaches yield (Pa).
    pub fn yield_pressure(&self, m: &Material) -> f64 {
        m.yield_pa / self.membrane().von_mises_per_pa
    }

    /// The equivalent cone's buckling pressure (Pa), SP-8019 with γ = 0.75.
    pub fn buckling_pressure(&self, m: &Material) -> f64 {
        let axial = self.length_m - self.offset_m;
        let (r_end, _, _) = self.profile(axial);
        let r1 = self.radius_m;
        let alpha = ((r1 - r_end) / axial).atan();
        let slant = axial / alpha.cos();
        let rho = (r1 + r_end) / (2.0 * alpha.cos());
        0.92 * m.youngs_pa * 0.75 / ((slant / rho) * (rho / self.wall_m).powf(2.5))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn membrane_formulas_reduce_to_the_cylinder_and_the_sphere() {
        // A tail with θ = 0 and a very long c starts as a cylinder: hoop pR/t, meridional pR/2t.
        let t = TailShell {
            radius_m: 0.1,
            length_m: 1e4,
            offset_m: 0.0,
            angle_rad: 0.0,
            wall_m: 0.002,
        };
        let (sp, st) = t.membrane_at(0.0);
        assert!(
            (sp - 25.0).abs() < 1e-6 && (st - 50.0).abs() < 1e-3,
            "{sp} {st}"
        );
        // At s = 0 of any Myring tail α = 0 and 1/r₁ = 2k2: N_θ = r(1 − r k2).
        let h = MyringHull::paper();
        let tail = TailShell::of(&h, 0.00277);
        let (k2, _) = tail_coefficients(h.diameter_m, h.tail_length_m, h.tail_angle_rad);
        let r = 0.5 * h.diameter_m;
        let (_, st) = tail.membrane_at(0.0);
        assert!((st * 0.00277 - r * (1.0 - r * k2)).abs() < 1e-12);
    }

    #[test]
    fn the_paper_tail_is_no_weaker_than_its_body_in_membrane_terms() {
        let h = MyringHull::paper();
        let wall = 0.00277;
        let tail = TailShell::of(&h, wall);
        let m = tail.membrane();
        // The body tube's thin-wall von Mises: (√3/2) pR/t.
        let body = 3f64.sqrt() / 2.0 * (0.5 * h.diameter_m - 0.5 * wall) / wall;
        assert!(m.von_mises_per_pa < body, "{m:?} vs {body}");
        assert!(m.at_m > 0.0 && m.at_m < h.tail_length_m);
        let al = Material::aluminium_6061_t6();
        assert!(tail.buckling_pressure(&al) > 5e6);
    }

    #[test]
    fn cone_buckling_scales_as_t_to_the_five_halves() {
        let m = Material::aluminium_6061_t6();
        let h = MyringHull::paper();
        let a = TailShell::of(&h, 0.002).buckling_pressure(&m);
        let b = TailShell::of(&h, 0.004).buckling_pressure(&m);
        assert!((b / a - 2f64.powf(2.5)).abs() < 1e-9);
    }
}
