//! Added mass: slender-body strip theory for the cross-flow terms and Lamb's prolate-spheroid
//! factors for the axial term (Prestero 2001 §3.3; Blevins 1979; Lamb, *Hydrodynamics* §373),
//! with the lifting surfaces' finned sections over their chords.
//!
//! Signs follow SNAME with the origin at the centre of buoyancy, x forward: a pitch rate q
//! (nose up) gives a strip at x the heave velocity w − x q, a yaw rate r the sway v + x r.
//! With m(x) the 2-D added mass of the section at x:
//! Z_ẇ = −∫m_z, M_q̇ = −∫x²m_z, M_ẇ = Z_q̇ = ∫x m_z; Y_v̇ = −∫m_y, N_ṙ = −∫x²m_y,
//! N_v̇ = Y_ṙ = −∫x m_y.

use std::f64::consts::PI;

use crate::geometry::Body;
use crate::lifting_surface::LiftingSurface;
use crate::quad::gauss;

/// Lamb's added-mass factors of a prolate spheroid, from the eccentricity of its meridian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LambFactors {
    /// k1: axial (surge) added mass over the displaced mass.
    pub axial: f64,
    /// k2: transverse added mass over the displaced mass.
    pub transverse: f64,
    /// k′: added inertia about a transverse axis over the displaced fluid's inertia.
    pub rotational: f64,
}

impl LambFactors {
    /// Factors for a spheroid of semi-axes a (along the axis) ≥ b, given as a/b ≥ 1.
    ///
    /// With e = √(1 − (b/a)²) and L = ln((1+e)/(1−e)):
    /// α0 = 2(1−e²)/e³ (L/2 − e), β0 = 1/e² − (1−e²)/(2e³) L,
    /// k1 = α0/(2−α0), k2 = β0/(2−β0), k′ = e⁴(β0−α0) / ((2−e²)[2e² − (2−e²)(β0−α0)]).
    /// Near the sphere (e → 0) the series limits k1 = k2 = 1/2, k′ = 0 are used.
    pub fn prolate(aspect_ratio: f64) -> Self {
        let ratio = aspect_ratio.max(1.0);
        let e2 = 1.0 - 1.0 / (ratio * ratio);
        if e2 < 1e-6 {
            return Self {
                axial: 0.5,
                transverse: 0.5,
                rotational: 0.0,
            };
        }
        let e = e2.sqrt();
        let l = ((1.0 + e) / (1.0 - e)).ln();
        let alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * l - e);
        let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * l;
        let d = beta0 - alpha0;
        Self {
            axial: alpha0 / (2.0 - alpha0),
            transverse: beta0 / (2.0 - beta0),
            rotational: e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d)),
        }
    }
}

/// X_u̇ of a hull taken as the prolate spheroid of semi-axes L/2 and d/2 (the paper's §4.3,
/// after Blevins): −k1 ρ (4/3)π (L/2)(d/2)² (kg).
pub fn axial_added_mass(length_m: f64, diameter_m: f64, rho: f64) -> f64 {
    let k = LambFactors::prolate(length_m / diameter_m);
    let volume = 4.0 / 3.0 * PI * 0.5 * length_m * (0.25 * diameter_m * diameter_m);
    -k.axial * rho * volume
}

/// 2-D added mass per unit length of a circle of radius r carrying two fins whose tips are
/// a from the centre, moving broadside to the fins (Blevins, *Formulas for Natural Frequency
/// and Mode Shape*, 1979, its table of 2-D added masses; Prestero 2001 eq. 3.20): ρπ(a² − r² + r⁴/a²). At a = r
/// it is the bare circle's ρπr², as r → 0 the flat plate's ρπa².
pub fn finned_section_added_mass(rho: f64, r: f64, a: f64) -> f64 {
    let a = a.max(r);
    rho * PI * (a * a - r * r + r.powi(4) / (a * a))
}

/// What a pair of panels adds to the 2-D added mass of the hull section at a station where
/// it spans [y0, y1] from the hull surface of radius r, moving broadside to the panels.
/// Panels on the hull (y0 = 0) make the finned section of [`finned_section_added_mass`] with
/// a = r + y1; a strip that does not reach the hull (behind a swept root) is taken as two
/// plates of width y1 − y0 each, ρπ((y1 − y0)/2)² apiece, their interaction with the hull
/// neglected.
pub fn surface_section_increment(rho: f64, r: f64, (y0, y1): (f64, f64)) -> f64 {
    if y0 <= 1e-12 {
        finned_section_added_mass(rho, r, r + y1) - rho * PI * r * r
    } else {
        0.5 * rho * PI * (y1 - y0).powi(2)
    }
}

/// The added-mass derivatives of a hull (or of one contribution to them) about its centre
/// of buoyancy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AddedMass {
    /// X_u̇ (kg), from Lamb's k1 on the spheroid of the hull's length and diameter; the
    /// panels' axial added mass is neglected (edge-on, thin).
    pub x_udot: f64,
    /// Y_v̇ (kg).
    pub y_vdot: f64,
    /// Z_ẇ (kg).
    pub z_wdot: f64,
    /// K_ṗ (kg·m²): panels only; a bare body of revolution has none.
    pub k_pdot: f64,
    /// M_q̇ (kg·m²).
    pub m_qdot: f64,
    /// N_ṙ (kg·m²).
    pub n_rdot: f64,
    /// M_ẇ = Z_q̇ (kg·m).
    pub m_wdot: f64,
    /// N_v̇ = Y_ṙ (kg·m).
    pub n_vdot: f64,
}

impl std::ops::Add for AddedMass {
    type Output = AddedMass;
    fn add(self, o: AddedMass) -> AddedMass {
        AddedMass {
            x_udot: self.x_udot + o.x_udot,
            y_vdot: self.y_vdot + o.y_vdot,
            z_wdot: self.z_wdot + o.z_wdot,
            k_pdot: self.k_pdot + o.k_pdot,
            m_qdot: self.m_qdot + o.m_qdot,
            n_rdot: self.n_rdot + o.n_rdot,
            m_wdot: self.m_wdot + o.m_wdot,
            n_vdot: self.n_vdot + o.n_vdot,
        }
    }
}

/// Panels per body segment and per surface for the strip integrals.
const PANELS: usize = 400;

/// The added mass of a hull and of each of its lifting surfaces, and their sum.
#[derive(Debug, Clone, PartialEq)]
pub struct AddedMassBreakdown {
    /// The bare hull.
    pub hull: AddedMass,
    /// What each surface adds, in the order given.
    pub surfaces: Vec<AddedMass>,
    /// Hull plus surfaces.
    pub total: AddedMass,
}

impl AddedMass {
    /// Strip theory on `body` with `surfaces`, moments about the point `cb_from_nose_m` aft
    /// of the nose tip (the centre of buoyancy in the model), water density `rho`.
    pub fn strip_theory(
        body: &Body,
        surfaces: &[LiftingSurface],
        cb_from_nose_m: f64,
        rho: f64,
    ) -> Self {
        Self::breakdown(body, surfaces, cb_from_nose_m, rho).total
    }

    /// The bare hull's share and each surface's, and their sum.
    pub fn breakdown(
        body: &Body,
        surfaces: &[LiftingSurface],
        cb_from_nose_m: f64,
        rho: f64,
    ) -> AddedMassBreakdown {
        let hull = Self::bare_hull(body, cb_from_nose_m, rho);
        let surfaces: Vec<AddedMass> = surfaces
            .iter()
            .map(|s| Self::surface_increment(body, s, cb_from_nose_m, rho))
            .collect();
        let total = surfaces.iter().fold(hull, |acc, s| acc + *s);
        AddedMassBreakdown {
            hull,
            surfaces,
            total,
        }
    }

    /// The bare hull: m(x) = ρπr² in both planes, X_u̇ from Lamb's k1.
    pub fn bare_hull(body: &Body, cb_from_nose_m: f64, rho: f64) -> Self {
        let fwd = |s: f64| cb_from_nose_m - s;
        let m = |k: i32| rho * PI * body.integrate(2, |s| fwd(s).powi(k));
        Self {
            x_udot: axial_added_mass(body.length(), 2.0 * body.max_radius(), rho),
            y_vdot: -m(0),
            z_wdot: -m(0),
            k_pdot: 0.0,
            m_qdot: -m(2),
            n_rdot: -m(2),
            m_wdot: m(1),
            n_vdot: -m(1),
        }
    }

    /// What one pair of panels adds: the finned section replaces the circle over the
    /// panels' axial extent, weighted cos²φ in heave and sin²φ in sway
    /// ([`Orientation`](crate::Orientation)). Roll: a flat plate of half-span a (hub
    /// neglected) has (π/8)ρa⁴ per unit length (Newman, *Marine Hydrodynamics*, 1977), with a the tip's distance from the axis at each station.
    pub fn surface_increment(
        body: &Body,
        surface: &LiftingSurface,
        cb_from_nose_m: f64,
        rho: f64,
    ) -> Self {
        let (x0, x1) = surface.axial_extent_m();
        let fwd = |s: f64| cb_from_nose_m - s;
        let section = |s: f64| {
            surface.strip_at(s).map_or(0.0, |strip| {
                surface_section_increment(rho, body.radius(s), strip)
            })
        };
        let m = |k: i32| gauss(|s| section(s) * fwd(s).powi(k), x0, x1, PANELS);
        let roll = gauss(
            |s| {
                surface.strip_at(s).map_or(0.0, |(_, y1)| {
                    PI / 8.0 * rho * (body.radius(s) + y1).powi(4)
                })
            },
            x0,
            x1,
            PANELS,
        );
        let (heave, sway) = (
            surface.orientation.heave_share(),
            surface.orientation.sway_share(),
        );
        Self {
            x_udot: 0.0,
            y_vdot: -sway * m(0),
            z_wdot: -heave * m(0),
            k_pdot: -roll,
            m_qdot: -heave * m(2),
            n_rdot: -sway * m(2),
            m_wdot: heave * m(1),
            n_vdot: -sway * m(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BodyProperties, MyringHull, Segment};
    use crate::lifting_surface::Orientation;

    #[test]
    fn lamb_factors_match_lambs_table() {
        // Lamb, Hydrodynamics §373 table: a/b = 2 → k1 = 0.210, k2 = 0.704;
        // a/b = 5 → k1 = 0.059; the sphere 1/2, 1/2.
        let k = LambFactors::prolate(2.0);
        assert!((k.axial - 0.2100).abs() < 5e-5, "{k:?}");
        assert!((k.transverse - 0.7042).abs() < 5e-5, "{k:?}");
        // Lamb prints k′ = 0.240 (three decimals).
        assert!((k.rotational - 0.240).abs() < 1e-3, "{k:?}");
        let k = LambFactors::prolate(5.0);
        assert!((k.axial - 0.0591).abs() < 5e-5, "{k:?}");
        let k = LambFactors::prolate(1.0 + 1e-9);
        assert!((k.axial - 0.5).abs() < 1e-6 && (k.transverse - 0.5).abs() < 1e-6);
        // Slender limit: k1 → 0, k2 → 1.
        let k = LambFactors::prolate(1000.0);
        assert!(k.axial < 1e-4 && (k.transverse - 1.0).abs() < 1e-3, "{k:?}");
    }

    #[test]
    fn bare_hull_heave_added_mass_is_the_displaced_mass() {
        let body = MyringHull::paper().body();
        let p = BodyProperties::of(&body);
        let a = AddedMass::strip_theory(&body, &[], p.centre_of_buoyancy_m, 1000.0);
        let displaced = 1000.0 * p.volume_m3;
        assert!((a.z_wdot + displaced).abs() / displaced < 1e-9, "{a:?}");
        assert_eq!(a.y_vdot, a.z_wdot);
        assert_eq!(a.m_qdot, a.n_rdot);
        // About the centroid of ρπr², the first moment vanishes.
        assert!(a.m_wdot.abs() < 1e-9 * displaced, "{a:?}");
        assert_eq!(a.k_pdot, 0.0);
    }

    #[test]
    fn pitch_added_inertia_of_a_cylinder_is_m_l_squared_over_12() {
        let body = Body::new(vec![Segment::Cylinder {
            length_m: 1.2,
            radius_m: 0.05,
        }]);
        let a = AddedMass::strip_theory(&body, &[], 0.6, 1000.0);
        let m = 1000.0 * PI * 0.0025 * 1.2;
        assert!((a.m_qdot + m * 1.44 / 12.0).abs() < 1e-9 * m);
    }

    #[test]
    fn finned_section_reduces_to_the_circle_and_to_the_plate() {
        let rho = 1000.0;
        assert!((finned_section_added_mass(rho, 0.1, 0.1) - rho * PI * 0.01).abs() < 1e-12);
        // A flat plate of half-span a (r → 0): ρπa².
        assert!((finned_section_added_mass(rho, 1e-9, 0.3) - rho * PI * 0.09).abs() < 1e-9);
    }

    fn rectangle(le: f64, chord: f64, span: f64, orientation: Orientation) -> LiftingSurface {
        LiftingSurface {
            name: "fins".into(),
            root_chord_m: chord,
            tip_chord_m: chord,
            span_m: span,
            leading_edge_sweep_rad: 0.0,
            root_leading_edge_m: le,
            orientation,
            thickness_ratio: 0.12,
        }
    }

    #[test]
    fn horizontal_wings_add_to_heave_not_sway() {
        let body = MyringHull::paper().body();
        let r: f64 = 0.08414;
        // On the cylinder, tips at a = 0.3 m from the axis.
        let wings = [rectangle(0.4, 0.1, 0.3 - r, Orientation::Horizontal)];
        let bare = AddedMass::strip_theory(&body, &[], 0.5, 1000.0);
        let a = AddedMass::strip_theory(&body, &wings, 0.5, 1000.0);
        assert_eq!(a.y_vdot, bare.y_vdot);
        let extra = 1000.0 * PI * (0.09 - 2.0 * r * r + r.powi(4) / 0.09) * 0.1;
        assert!(
            (bare.z_wdot - a.z_wdot - extra).abs() < 1e-9 * extra,
            "{a:?}"
        );
        // The chord's middle, x = 0.45 m, lies 0.05 m forward of the moment centre at 0.5 m:
        // M_ẇ gains extra·0.05, M_q̇ extra·(0.05² + 0.1²/12).
        assert!((a.m_wdot - bare.m_wdot - extra * 0.05).abs() < 1e-9 * extra);
        let dm = extra * (0.05f64.powi(2) + 0.01 / 12.0);
        assert!((bare.m_qdot - a.m_qdot - dm).abs() < 1e-9 * dm);
        // Roll: (π/8)ρa⁴ per unit chord.
        assert!((a.k_pdot + PI / 8.0 * 1000.0 * 0.3f64.powi(4) * 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_rolled_pair_splits_between_the_planes() {
        let body = MyringHull::paper().body();
        let flat = AddedMass::surface_increment(
            &body,
            &rectangle(0.4, 0.1, 0.2, Orientation::Horizontal),
            0.5,
            1000.0,
        );
        let vertical = AddedMass::surface_increment(
            &body,
            &rectangle(0.4, 0.1, 0.2, Orientation::Vertical),
            0.5,
            1000.0,
        );
        assert_eq!((vertical.z_wdot, vertical.y_vdot), (0.0, flat.z_wdot));
        assert_eq!(vertical.n_rdot, flat.m_qdot);
        // N_v̇ = −∫x m_y: the sway first moment has the opposite sign to M_ẇ.
        assert_eq!(vertical.n_vdot, -flat.m_wdot);
        let rolled = AddedMass::surface_increment(
            &body,
            &rectangle(0.4, 0.1, 0.2, Orientation::Roll(60f64.to_radians())),
            0.5,
            1000.0,
        );
        assert!((rolled.z_wdot / flat.z_wdot - 0.25).abs() < 1e-12);
        assert!((rolled.y_vdot / flat.z_wdot - 0.75).abs() < 1e-12);
    }

    #[test]
    fn breakdown_adds_up() {
        let body = MyringHull::paper().body();
        let s = [
            rectangle(0.3, 0.15, 0.2, Orientation::Horizontal),
            rectangle(0.9, 0.08, 0.1, Orientation::Vertical),
        ];
        let b = AddedMass::breakdown(&body, &s, 0.5, 1000.0);
        let sum = b.hull + b.surfaces[0] + b.surfaces[1];
        assert_eq!(sum, b.total);
        assert_eq!(b.surfaces[0].x_udot, 0.0);
    }

    #[test]
    fn a_detached_strip_is_two_free_plates() {
        let inc = surface_section_increment(1000.0, 0.08, (0.05, 0.15));
        assert!((inc - 0.5 * 1000.0 * PI * 0.01).abs() < 1e-12);
        // Attached: the finned section's increment, zero for a zero-span fin.
        assert!(surface_section_increment(1000.0, 0.08, (0.0, 0.0)).abs() < 1e-12);
    }

    #[test]
    fn axial_added_mass_of_a_sphere_is_half_its_displaced_mass() {
        let x = axial_added_mass(0.2, 0.2, 1000.0);
        let m = 1000.0 * 4.0 / 3.0 * PI * 0.001;
        assert!((x + 0.5 * m).abs() < 1e-6 * m);
    }
}
