//! End caps under external pressure: a hemispherical head or a flat circular plate.
//!
//! - Hemisphere of outer radius b, wall t, inner radius a = b − t. Yield: Lamé's thick
//!   sphere under external pressure has at its inner surface σ_θ = σ_φ = −3pb³/(2(b³ − a³)),
//!   σ_r = 0, so the von Mises stress is |σ_θ| (thin wall: pR/2t). Buckling: the classical
//!   (Zoelly 1915) pressure of a perfect sphere p_cl = 2E/√(3(1 − ν²)) (t/R)², R the mean
//!   radius, times a knock-down factor: real spheres buckle far below p_cl. We take NASA
//!   SP-8032 (1969)'s lower-bound design curve for spherical caps, γ = 0.14 + 3.2/λ²
//!   (λ ≥ 2, capped at 1), with λ = [12(1 − ν²)]^¼ √(R/t) sin φ and φ = 90° for a
//!   hemisphere: a conservative choice (γ ≈ 0.17 at R/t = 30).
//! - Flat circular plate of radius a, thickness t, uniform pressure q (Roark, *Formulas for
//!   Stress and Strain*, 7th ed., Table 11.2 cases 10a and 10b; Timoshenko &
//!   Woinowsky-Krieger, *Theory of Plates and Shells*, §15–16):
//!   simply supported: σ = 3(3 + ν)qa²/(8t²) at the centre, equal radial and tangential
//!   stresses, so von Mises = σ; deflection q a⁴(5 + ν)/(64D(1 + ν));
//!   clamped: σ_r = 3qa²/(4t²) at the edge with σ_t = νσ_r there, von Mises
//!   σ_r √(1 − ν + ν²); deflection qa⁴/(64D); D = Et³/(12(1 − ν²)).
//!   Small-deflection theory: past a deflection of about t/2 the plate also carries the
//!   load as a membrane and these stresses overestimate (the rating is then conservative).

use std::f64::consts::PI;

use crate::pressure_hull::Material;

/// How a flat plate's edge is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeSupport {
    /// Built in: no rotation at the edge (a plate welded or bolted all round, thick flange).
    Clamped,
    /// Free to rotate at the edge (an O-ring seated plate held by a thin ring).
    SimplySupported,
}

/// An end cap of the pressure hull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCap {
    /// A hemispherical head.
    Hemisphere {
        /// Outer radius (m).
        outer_radius_m: f64,
        /// Wall (m).
        wall_m: f64,
    },
    /// A flat circular plate.
    FlatPlate {
        /// Radius of the loaded area, to the edge support (m).
        radius_m: f64,
        /// Thickness (m).
        thickness_m: f64,
        /// Edge support.
        edge: EdgeSupport,
    },
}

/// NASA SP-8032's knock-down factor γ = 0.14 + 3.2/λ², capped at 1.
pub fn sphere_knockdown(lambda: f64) -> f64 {
    if lambda <= 2.0 {
        return 1.0;
    }
    (0.14 + 3.2 / (lambda * lambda)).min(1.0)
}

impl EndCap {
    /// The pressure at which the largest von Mises stress reaches yield (Pa).
    pub fn yield_pressure(&self, m: &Material) -> f64 {
        match *self {
            EndCap::Hemisphere {
                outer_radius_m: b,
                wall_m: t,
            } => {
                let a = b - t;
                m.yield_pa * 2.0 * (b.powi(3) - a.powi(3)) / (3.0 * b.powi(3))
            }
            EndCap::FlatPlate {
                radius_m: a,
                thickness_m: t,
                edge,
            } => m.yield_pa / self.plate_stress_per_pa(a, t, edge, m.poisson),
        }
    }

    /// Von Mises stress over pressure of a flat plate (dimensionless).
    fn plate_stress_per_pa(&self, a: f64, t: f64, edge: EdgeSupport, nu: f64) -> f64 {
        let k = a * a / (t * t);
        match edge {
            EdgeSupport::SimplySupported => 3.0 * (3.0 + nu) / 8.0 * k,
            EdgeSupport::Clamped => 0.75 * k * (1.0 - nu + nu * nu).sqrt(),
        }
    }

    /// The classical buckling pressure times the knock-down (Pa), and the knock-down; `None`
    /// for a flat plate, which bends rather than buckles under lateral pressure.
    pub fn buckling_pressure(&self, m: &Material) -> Option<(f64, f64)> {
        match *self {
            EndCap::Hemisphere {
                outer_radius_m,
                wall_m: t,
            } => {
                let r = outer_radius_m - 0.5 * t;
                let nu2 = 1.0 - m.poisson * m.poisson;
                let classical = 2.0 * m.youngs_pa / (3.0 * nu2).sqrt() * (t / r).powi(2);
                let lambda = (12.0 * nu2).powf(0.25) * (r / t).sqrt();
                let gamma = sphere_knockdown(lambda);
                Some((gamma * classical, gamma))
            }
            EndCap::FlatPlate { .. } => None,
        }
    }

    /// Centre deflection of a flat plate at pressure p (m); `None` for a hemisphere.
    pub fn plate_deflection(&self, m: &Material, p: f64) -> Option<f64> {
        match *self {
            EndCap::FlatPlate {
                radius_m: a,
                thickness_m: t,
                edge,
            } => {
                let d = m.youngs_pa * t.powi(3) / (12.0 * (1.0 - m.poisson * m.poisson));
                let base = p * a.powi(4) / (64.0 * d);
                Some(match edge {
                    EdgeSupport::Clamped => base,
                    EdgeSupport::SimplySupported => base * (5.0 + m.poisson) / (1.0 + m.poisson),
                })
            }
            EndCap::Hemisphere { .. } => None,
        }
    }

    /// The cap's material volume (m³), for the report's mass estimate.
    pub fn material_volume_m3(&self) -> f64 {
        match *self {
            EndCap::Hemisphere {
                outer_radius_m: b,
                wall_m: t,
            } => 2.0 / 3.0 * PI * (b.powi(3) - (b - t).powi(3)),
            EndCap::FlatPlate {
                radius_m,
                thickness_m,
                ..
            } => PI * radius_m * radius_m * thickness_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn al() -> Material {
        Material::aluminium_6061_t6()
    }

    #[test]
    fn thin_hemisphere_yields_at_two_sigma_t_over_r() {
        let cap = EndCap::Hemisphere {
            outer_radius_m: 1.0,
            wall_m: 1e-4,
        };
        let p = cap.yield_pressure(&al());
        // pR/(2t) = σ_y with R ≈ b.
        assert!((p / (2.0 * 276e6 * 1e-4) - 1.0).abs() < 2e-4, "{p}");
    }

    #[test]
    fn sphere_buckling_is_zoelly_times_the_knockdown() {
        let m = al();
        let cap = EndCap::Hemisphere {
            outer_radius_m: 0.08414,
            wall_m: 0.00277,
        };
        let (p, gamma) = cap.buckling_pressure(&m).unwrap();
        let r: f64 = 0.08414 - 0.001385;
        let classical =
            2.0 * 68.9e9 / (3.0 * (1.0 - 0.33f64.powi(2))).sqrt() * (0.00277 / r).powi(2);
        assert!((p / (gamma * classical) - 1.0).abs() < 1e-12);
        assert!(gamma > 0.14 && gamma < 0.2, "{gamma}");
        assert_eq!(sphere_knockdown(1.0), 1.0);
        assert!((sphere_knockdown(1e6) - 0.14).abs() < 1e-9);
    }

    #[test]
    fn flat_plates_clamped_and_simply_supported() {
        let m = Material::new("ν = 0.3", 250e6, 200e9, 0.3).unwrap();
        let (a, t) = (0.1, 0.01);
        let ss = EndCap::FlatPlate {
            radius_m: a,
            thickness_m: t,
            edge: EdgeSupport::SimplySupported,
        };
        let cl = EndCap::FlatPlate {
            radius_m: a,
            thickness_m: t,
            edge: EdgeSupport::Clamped,
        };
        // Roark 10a: σ = 3(3.3)/8 · q a²/t² = 1.2375 q·100; yield at 250 MPa / 123.75.
        assert!((ss.yield_pressure(&m) - 250e6 / 123.75).abs() < 1e-6);
        // Roark 10b: σ_r = 0.75 q a²/t², von Mises √(1 − 0.3 + 0.09) of it.
        assert!((cl.yield_pressure(&m) - 250e6 / (75.0 * 0.79f64.sqrt())).abs() < 1e-6);
        // Deflections: clamped qa⁴/64D, simply supported (5 + ν)/(1 + ν) = 4.077 times more.
        let d = 200e9 * 1e-6 / (12.0 * 0.91);
        let y = cl.plate_deflection(&m, 1e5).unwrap();
        assert!((y - 1e5 * 1e-4 / (64.0 * d)).abs() < 1e-15);
        let ratio = ss.plate_deflection(&m, 1e5).unwrap() / y;
        assert!((ratio - 5.3 / 1.3).abs() < 1e-12);
        assert!(ss.buckling_pressure(&m).is_none());
    }
}
