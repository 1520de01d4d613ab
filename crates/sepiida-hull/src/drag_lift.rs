//! Drag and lift estimates of a hull with lifting surfaces (Prestero 2001 §3.2, 3.5–3.6
//! after Hoerner), mapped onto the glider coefficients of paper eqs. 6–8, contribution by
//! contribution.
//!
//! Body-axis loads at angle of attack α, speed V, (u, w) = V(cos α, sin α), z down, moments
//! about the centre of buoyancy (x forward):
//! - hull: axial skin friction with a form factor, X = −½ρ C_f (1 + 60(d/L)³ + 0.0025 L/d)
//!   S_wet u², C_f from the ITTC-1957 line at Re = V L/ν; body lift (Hoerner),
//!   Z = −½ρ d² c_ydβ u w, c_ydβ = 0.003 (L/d) per degree, acting at 0.65 L aft of the nose;
//!   cross-flow drag Z = −½ρ c_dc ∫2r dx · w|w|, c_dc = 1.1, distributed along the hull;
//! - each pair of panels ([`LiftingSurface`]): a normal force Z = −½ρ S C_Lα (K_W(B) +
//!   K_B(W)) cos²φ u w at the quarter chord of its mean aerodynamic chord, with the
//!   Helmbold–Polhamus C_Lα and the slender-body interference factors of
//!   [`crate::lifting_surface`]; profile drag X = −½ρ S · 2C_f (1 + 2 t/c + 60 (t/c)⁴) u²
//!   (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 6), C_f from ITTC-1957 at the mean chord's
//!   Reynolds number. The normal force is perpendicular to the hull axis (no leading-edge
//!   suction): tilted by α it gives the panels' induced drag, as it does for sharp-edged
//!   low-aspect-ratio fins.
//!
//! Then D = −X cos α − Z sin α, L = X sin α − Z cos α, M = Σ −x Z, and the glider polynomials
//! D/V² = K_D0 + K_D α², L/V² = K_L0 + K_α α, M/V² = K_M0 + K_M α are least-squares fits over
//! |α| ≤ α_fit (the same fit as a CFD sweep, [`crate::fit`]). The fit is linear in the data,
//! so the coefficients of the whole are the sums of those of the parts: each contribution is
//! fitted on its own loads, and the report shows them side by side. K_M leaves out the Munk
//! moment (m_f3 − m_f1) V² sinα cosα: the model's equations of motion produce it from the
//! added masses (docs/model.md §2), so including it here would count it twice.
//!
//! Pitch damping: a pitch rate q changes the local heave velocity to w − x q, which at a
//! surface gives M = −½ρ S C_Lα (K_W(B) + K_B(W)) cos²φ x_ac² u q, and the coupling term
//! −Z_q̇ u q of the added mass. Both are proportional to V q, while the model's K_q
//! multiplies q V² (docs/model.md §3): K_q is that moment divided by q V² at the reference
//! speed, exact at that speed only. The cross-flow drag of a pitching hull gives a
//! speed-independent q|q| damping, reported as K_Ω2.

use std::f64::consts::PI;

use crate::added_mass::AddedMass;
use crate::fit::{CoefficientFit, FitError, Sweep, SweepForm, SweepRow, fit};
use crate::geometry::{Body, BodyProperties};
use crate::lifting_surface::{LiftingSurface, interference_factors};

/// Flow conditions and the choices of the estimate; [`Default`] holds the documented values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateSettings {
    /// ρ (kg/m³).
    pub rho: f64,
    /// Kinematic viscosity ν (m²/s); 1.0e-6 is fresh water at 20 °C.
    pub kinematic_viscosity_m2_s: f64,
    /// The speed the Reynolds numbers and K_q are evaluated at (m/s); 0.3 m/s is the paper
    /// vehicle's −30° glide (docs/model.md §5).
    pub reference_speed_m_s: f64,
    /// The polynomials are fitted over |α| ≤ this (rad); 10° covers the glides the model
    /// trims (α ≈ 4°) with margin and keeps the cross-flow term small.
    pub alpha_fit_rad: f64,
    /// c_dc: cross-flow drag coefficient of a cylinder (Hoerner: 1.1).
    pub crossflow_drag_coefficient: f64,
    /// Where body lift acts, as a fraction of the length aft of the nose (Prestero: 0.65).
    pub body_lift_centre_fraction: f64,
    /// κ = c_lα/2π of the panels' sections: 0.9, the value Prestero takes from Whicker &
    /// Fehlner for control surfaces (a real section's slope falls short of thin-airfoil
    /// theory's 2π by viscous effects).
    pub section_lift_slope_ratio: f64,
}

impl Default for EstimateSettings {
    fn default() -> Self {
        Self {
            rho: 1000.0,
            kinematic_viscosity_m2_s: 1.0e-6,
            reference_speed_m_s: 0.3,
            alpha_fit_rad: 10f64.to_radians(),
            crossflow_drag_coefficient: 1.1,
            body_lift_centre_fraction: 0.65,
            section_lift_slope_ratio: 0.9,
        }
    }
}

/// What one pair of panels does, with the numbers that show the work.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceAero {
    /// C_Lα of the exposed pair alone (per rad, on S).
    pub lift_slope_per_rad: f64,
    /// τ = r/(r + b) at the root chord's middle.
    pub radius_ratio: f64,
    /// K_W(B): the panels' lift in presence of the body over their lift alone.
    pub k_wing_body: f64,
    /// K_B(W): the lift carried over onto the body, over the panels' lift alone.
    pub k_body_wing: f64,
    /// ½ρ S C_Lα (K_W(B) + K_B(W)) cos²φ (kg/m/rad): the normal-force slope in pitch.
    pub normal_force_slope_kg_m: f64,
    /// x of the quarter chord of the mean aerodynamic chord, forward of CB (m).
    pub centre_forward_of_cb_m: f64,
    /// Re = V c̄/ν.
    pub reynolds: f64,
    /// ½ρ S · 2C_f(1 + 2t/c + 60(t/c)⁴) (kg/m): the profile drag over V².
    pub profile_drag_kg_m: f64,
}

/// One contribution (the hull, or one pair of panels) to the coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Contribution {
    /// The least-squares polynomials of this contribution's loads alone (their standard
    /// errors measure how far these loads are from the polynomial form).
    pub polynomials: CoefficientFit,
    /// K_q (kg·s/rad) of this contribution, exact at the reference speed only.
    pub k_q: f64,
}

/// The estimated coefficients with the intermediate numbers that show the work.
#[derive(Debug, Clone, PartialEq)]
pub struct DragLiftEstimate {
    /// Re = V L/ν of the hull at the reference speed.
    pub reynolds: f64,
    /// C_f of the hull from the ITTC-1957 line.
    pub skin_friction_coefficient: f64,
    /// Hoerner's form factor of the hull, 1 + 60(d/L)³ + 0.0025 L/d.
    pub form_factor: f64,
    /// ½ρ d² c_ydβ (kg/m/rad): the body-lift slope.
    pub body_lift_slope_kg_m: f64,
    /// The surfaces, in the order given.
    pub surfaces: Vec<SurfaceAero>,
    /// The hull's share of the coefficients.
    pub hull: Contribution,
    /// Each surface's share, in the order given.
    pub surface_contributions: Vec<Contribution>,
    /// The least-squares polynomials of all loads together over |α| ≤ α_fit.
    pub polynomials: CoefficientFit,
    /// K_q (kg·s/rad), exact at the reference speed only.
    pub k_q: f64,
    /// K_Ω2 (N·m·s²/rad²): cross-flow drag of the pitching hull.
    pub k_omega2: f64,
}

/// ITTC-1957 friction line C_f = 0.075/(log10 Re − 2)².
pub fn ittc_1957(reynolds: f64) -> f64 {
    0.075 / (reynolds.log10() - 2.0).powi(2)
}

/// c_Lα of a fin of effective aspect ratio `ar` (Whicker & Fehlner, as in Prestero eq. 3.37):
/// [1/(2π·0.9) + 1/(π AR)]⁻¹. Kept for comparison with Prestero's REMUS numbers; the
/// estimate uses [`crate::lifting_surface::helmbold_polhamus`].
pub fn fin_lift_slope(ar: f64) -> f64 {
    1.0 / (1.0 / (2.0 * PI * 0.9) + 1.0 / (PI * ar))
}

/// Hoerner's profile drag of a section on its planform area, both faces:
/// 2C_f (1 + 2 t/c + 60 (t/c)⁴).
pub fn section_profile_drag(skin_friction: f64, thickness_ratio: f64) -> f64 {
    2.0 * skin_friction * (1.0 + 2.0 * thickness_ratio + 60.0 * thickness_ratio.powi(4))
}

/// The aerodynamics of one pair of panels on `body`.
pub fn surface_aero(
    body: &Body,
    surface: &LiftingSurface,
    cb_from_nose_m: f64,
    s: &EstimateSettings,
) -> SurfaceAero {
    let lift_slope = surface.lift_slope_per_rad(s.section_lift_slope_ratio);
    let root = body.radius(surface.root_leading_edge_m + 0.5 * surface.root_chord_m);
    let tau = root / (root + surface.span_m);
    let (k_wb, k_bw) = interference_factors(tau);
    let half_rho = 0.5 * s.rho;
    let area = surface.area_m2();
    let reynolds = s.reference_speed_m_s * surface.mean_chord_m() / s.kinematic_viscosity_m2_s;
    SurfaceAero {
        lift_slope_per_rad: lift_slope,
        radius_ratio: tau,
        k_wing_body: k_wb,
        k_body_wing: k_bw,
        normal_force_slope_kg_m: half_rho
            * area
            * lift_slope
            * (k_wb + k_bw)
            * surface.orientation.heave_share(),
        centre_forward_of_cb_m: cb_from_nose_m - surface.quarter_chord_m(),
        reynolds,
        profile_drag_kg_m: half_rho
            * area
            * section_profile_drag(ittc_1957(reynolds), surface.thickness_ratio),
    }
}

/// Body-axis loads over V² at α: (X, Z, M), as functions of α.
type Loads<'a> = Box<dyn Fn(f64) -> (f64, f64, f64) + 'a>;

/// Fit the glider polynomials to `loads` over |α| ≤ α_fit.
fn fit_loads(
    loads: &dyn Fn(f64) -> (f64, f64, f64),
    alpha_fit: f64,
) -> Result<CoefficientFit, FitError> {
    let n = 41;
    let rows = (0..n)
        .map(|i| {
            let alpha = alpha_fit * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
            let (x, z, moment) = loads(alpha);
            SweepRow {
                line: 0,
                alpha_rad: alpha,
                speed_m_s: 1.0,
                drag: -x * alpha.cos() - z * alpha.sin(),
                lift: x * alpha.sin() - z * alpha.cos(),
                moment,
            }
        })
        .collect();
    fit(&Sweep {
        form: SweepForm::Coefficients,
        rows,
        header_line: 0,
    })
}

/// Estimate the loads of `body` with `surfaces` and map them onto the glider coefficients,
/// contribution by contribution. Moments about `cb_from_nose_m` aft of the nose tip.
pub fn estimate(
    body: &Body,
    surfaces: &[LiftingSurface],
    cb_from_nose_m: f64,
    s: &EstimateSettings,
) -> Result<DragLiftEstimate, FitError> {
    let p = BodyProperties::of(body);
    let (l, d) = (p.length_m, p.max_diameter_m);
    let v = s.reference_speed_m_s;
    let reynolds = v * l / s.kinematic_viscosity_m2_s;
    let cf = ittc_1957(reynolds);
    let form_factor = 1.0 + 60.0 * (d / l).powi(3) + 0.0025 * l / d;
    let half_rho = 0.5 * s.rho;
    let added = AddedMass::breakdown(body, surfaces, cb_from_nose_m, s.rho);

    // The hull.
    let axial = half_rho * cf * form_factor * p.wetted_area_m2;
    let c_ydb = 0.003 * (l / d) * 180.0 / PI;
    let body_lift = half_rho * d * d * c_ydb;
    let x_bl = cb_from_nose_m - s.body_lift_centre_fraction * l;
    let fwd = |x: f64| cb_from_nose_m - x;
    let cf_force = half_rho * s.crossflow_drag_coefficient * 2.0 * body.integrate(1, |_| 1.0);
    let cf_moment = half_rho * s.crossflow_drag_coefficient * 2.0 * body.integrate(1, fwd);
    let hull_loads = move |alpha: f64| {
        let (u, w) = (alpha.cos(), alpha.sin());
        let x = -axial * u * u;
        let z = -body_lift * u * w - cf_force * w * w.abs();
        let m = x_bl * body_lift * u * w + cf_moment * w * w.abs();
        (x, z, m)
    };

    // The surfaces.
    let aero: Vec<SurfaceAero> = surfaces
        .iter()
        .map(|f| surface_aero(body, f, cb_from_nose_m, s))
        .collect();
    let surface_loads: Vec<Loads> = aero
        .iter()
        .map(|a| {
            let (n_alpha, x_ac, drag) = (
                a.normal_force_slope_kg_m,
                a.centre_forward_of_cb_m,
                a.profile_drag_kg_m,
            );
            Box::new(move |alpha: f64| {
                let (u, w) = (alpha.cos(), alpha.sin());
                let z = -n_alpha * u * w;
                (-drag * u * u, z, -x_ac * z)
            }) as Loads
        })
        .collect();

    let all = |alpha: f64| {
        surface_loads
            .iter()
            .fold(hull_loads(alpha), |(x, z, m), f| {
                let (dx, dz, dm) = f(alpha);
                (x + dx, z + dz, m + dm)
            })
    };
    let polynomials = fit_loads(&all, s.alpha_fit_rad)?;
    // M_uq = −Z_q̇ (added mass, Prestero eq. 3.29) plus the surfaces' damping; per q·V.
    let hull = Contribution {
        polynomials: fit_loads(&hull_loads, s.alpha_fit_rad)?,
        k_q: -added.hull.m_wdot / v,
    };
    let surface_contributions = surface_loads
        .iter()
        .zip(&aero)
        .zip(&added.surfaces)
        .map(|((f, a), am)| {
            let damping = -a.normal_force_slope_kg_m * a.centre_forward_of_cb_m.powi(2);
            Ok(Contribution {
                polynomials: fit_loads(f.as_ref(), s.alpha_fit_rad)?,
                k_q: (damping - am.m_wdot) / v,
            })
        })
        .collect::<Result<Vec<_>, FitError>>()?;
    let k_q = hull.k_q + surface_contributions.iter().map(|c| c.k_q).sum::<f64>();
    let k_omega2 = -half_rho
        * s.crossflow_drag_coefficient
        * 2.0
        * body.integrate(1, |x| fwd(x).abs().powi(3));
    Ok(DragLiftEstimate {
        reynolds,
        skin_friction_coefficient: cf,
        form_factor,
        body_lift_slope_kg_m: body_lift,
        surfaces: aero,
        hull,
        surface_contributions,
        polynomials,
        k_q,
        k_omega2,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::MyringHull;
    use crate::lifting_surface::Orientation;

    #[test]
    fn ittc_line_at_a_million() {
        // 0.075/(6 − 2)² = 0.0046875.
        assert!((ittc_1957(1e6) - 0.0046875).abs() < 1e-15);
    }

    #[test]
    fn fin_lift_slope_tends_to_the_2d_value_for_long_fins() {
        assert!((fin_lift_slope(1e9) - 2.0 * PI * 0.9).abs() < 1e-6);
        // Low aspect ratio: about π AR / (1 + …) — below the slender-wing π AR/2 × 2.
        assert!(fin_lift_slope(1.0) < PI);
    }

    #[test]
    fn bare_hull_is_symmetric_and_drag_matches_its_parts_at_zero_alpha() {
        let body = MyringHull::paper().body();
        let p = BodyProperties::of(&body);
        let e = estimate(
            &body,
            &[],
            p.centre_of_buoyancy_m,
            &EstimateSettings::default(),
        )
        .unwrap();
        let k = &e.polynomials;
        assert!(
            k.k_l0.value.abs() < 1e-9 && k.k_m0.value.abs() < 1e-9,
            "{k:?}"
        );
        let axial = 500.0 * e.skin_friction_coefficient * e.form_factor * p.wetted_area_m2;
        // The |α|³ cross-flow drag is not in the quadratic form; the fit spreads it over K_D0
        // and K_D, moving the intercept by about 1.4 % over ±10°.
        assert!(
            (k.k_d0.value / axial - 1.0).abs() < 0.02,
            "{} vs {axial}",
            k.k_d0.value
        );
        // Lift slope = body lift − K_D0 (the axial force tilted) + the cross-flow force
        // ½ρ c_dc A_plan α|α|, whose least-squares line over ±a has slope 3a/4.
        let crossflow = 500.0 * 1.1 * p.plan_area_m2 * 0.75 * 10f64.to_radians();
        let slope = e.body_lift_slope_kg_m - axial + crossflow;
        assert!(
            (k.k_alpha.value / slope - 1.0).abs() < 0.03,
            "{} vs {slope}",
            k.k_alpha.value
        );
        // Body lift aft of CB is stabilising: a nose-down moment for positive α.
        assert!(k.k_m.value < 0.0);
        assert!(e.k_q.abs() < 1e-9, "{}", e.k_q);
        assert!(e.k_omega2 < 0.0);
        assert_eq!(e.hull.polynomials.k_alpha, k.k_alpha);
    }

    fn tail_pair(orientation: Orientation) -> LiftingSurface {
        LiftingSurface {
            name: "tail fins".into(),
            root_chord_m: 0.1,
            tip_chord_m: 0.1,
            span_m: 0.12,
            leading_edge_sweep_rad: 0.0,
            root_leading_edge_m: 0.85,
            orientation,
            thickness_ratio: 0.12,
        }
    }

    #[test]
    fn tail_fins_add_lift_and_damping_and_the_parts_add_up() {
        let body = MyringHull::paper().body();
        let cb = BodyProperties::of(&body).centre_of_buoyancy_m;
        let fins = [
            tail_pair(Orientation::Horizontal),
            tail_pair(Orientation::Vertical),
        ];
        let s = EstimateSettings::default();
        let bare = estimate(&body, &[], cb, &s).unwrap();
        let finned = estimate(&body, &fins, cb, &s).unwrap();
        let a = &finned.surfaces[0];
        // The lift gain is the normal-force slope less the tilted profile drag, times the
        // least-squares slope of cos²α sinα ≈ α − (7/6)α³ over ±a: 1 − (7/10)a².
        let gain = finned.polynomials.k_alpha.value - bare.polynomials.k_alpha.value;
        let a2 = 10f64.to_radians().powi(2);
        let expected = (a.normal_force_slope_kg_m
            - a.profile_drag_kg_m
            - finned.surfaces[1].profile_drag_kg_m)
            * (1.0 - 0.7 * a2);
        assert!((gain / expected - 1.0).abs() < 2e-3, "{gain} vs {expected}");
        // Aft of CB: stabilising and damping.
        assert!(finned.polynomials.k_m.value < bare.polynomials.k_m.value);
        assert!(finned.k_q < bare.k_q);
        // The vertical pair adds drag only.
        let v = &finned.surface_contributions[1].polynomials;
        assert!(v.k_alpha.value.abs() < finned.surfaces[1].profile_drag_kg_m * 1.01);
        // D = drag·cos³α: the quadratic fit's intercept is the drag to O(α⁴).
        assert!((v.k_d0.value / finned.surfaces[1].profile_drag_kg_m - 1.0).abs() < 1e-4);
        assert_eq!(finned.surfaces[1].normal_force_slope_kg_m, 0.0);
        // The whole is the sum of its parts (the fit is linear in the data).
        let sum = |pick: &dyn Fn(&CoefficientFit) -> f64| {
            pick(&finned.hull.polynomials)
                + finned
                    .surface_contributions
                    .iter()
                    .map(|c| pick(&c.polynomials))
                    .sum::<f64>()
        };
        for pick in [
            &(|f: &CoefficientFit| f.k_d0.value) as &dyn Fn(&CoefficientFit) -> f64,
            &|f| f.k_d.value,
            &|f| f.k_alpha.value,
            &|f| f.k_m.value,
        ] {
            assert!((sum(pick) - pick(&finned.polynomials)).abs() < 1e-9);
        }
        // The fin moment arm: K_M gained = x_ac × normal force gained, x_ac < 0.
        let dm = finned.surface_contributions[0].polynomials.k_m.value;
        assert!((dm / (a.centre_forward_of_cb_m * a.normal_force_slope_kg_m) - 1.0).abs() < 0.02);
    }

    #[test]
    fn profile_drag_grows_with_thickness() {
        assert_eq!(section_profile_drag(0.005, 0.0), 0.01);
        let t = section_profile_drag(0.005, 0.12);
        assert!((t / 0.01 - (1.0 + 0.24 + 60.0 * 0.12f64.powi(4))).abs() < 1e-12);
    }
}
