//! Lifting surfaces: pairs of fins or wings on the hull, their planform and their lift
//! slope with the body's interference.
//!
//! A [`LiftingSurface`] is one pair of trapezoidal panels mounted on the hull, one each side,
//! symmetric about the axis. x is measured aft from the nose tip, as for the
//! [`Body`](crate::Body); the spanwise coordinate y runs from the hull surface at the root
//! (y = 0) to the tip (y = span).
//!
//! - Planform: area of the pair S = b(c_r + c_t), aspect ratio of the two exposed panels
//!   joined A = (2b)²/S, taper λ = c_t/c_r, mean aerodynamic chord
//!   c̄ = (2/3)c_r(1 + λ + λ²)/(1 + λ) at ȳ = (b/3)(1 + 2λ)/(1 + λ), sweep of the n-chord
//!   line tan Λ_n = tan Λ_LE − n(c_r − c_t)/b.
//! - Lift slope of the exposed pair (Helmbold 1942 for straight wings, extended to sweep by
//!   Polhamus, NACA TN 1862, 1949; the form of USAF DATCOM §4.1.3.2 at zero Mach number):
//!   C_Lα = 2πA / (2 + √(A²(1 + tan²Λ_c/2)/κ² + 4)), κ = c_lα/2π the section's lift slope
//!   over the thin-airfoil value. It tends to the slender-wing πA/2 as A → 0 and to 2πκ
//!   as A → ∞.
//! - Interference with the body (slender-body theory, Pitts, Nielsen & Kaattari, NACA
//!   Report 1307, 1957), τ = r/s with r the body radius at the root and s = r + b:
//!   K_W(B) = (2/π)[(1 + τ⁴)(½ atan(½(1/τ − τ)) + π/4) − τ²((1/τ − τ) + 2 atan τ)]/(1 − τ)²,
//!   the panels' lift in presence of the body over their lift alone, and
//!   K_B(W) = (1 + τ)² − K_W(B), the lift carried over onto the body (their sum is
//!   slender-body theory's (1 + τ)², Spreiter, NACA Report 962, 1950).
//! - Orientation: a pair rolled by φ from the x–y plane (φ = 0: wings, φ = 90°: a vertical
//!   pair of fins) acts in heave and pitch with the weight cos²φ and in sway and yaw with
//!   sin²φ; exact at 0 and 90°, the usual approximation in between (a panel at dihedral φ
//!   sees α cos φ and its normal force has a vertical part cos φ of itself).

use std::f64::consts::PI;

/// How a pair of panels is rolled about the hull axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Wings in the x–y plane: heave, pitch, lift.
    Horizontal,
    /// A pair of fins in the x–z plane (rudders): sway and yaw.
    Vertical,
    /// Rolled by this angle from the x–y plane (rad), e.g. a dihedral.
    Roll(f64),
}

impl Orientation {
    /// The roll angle from the x–y plane (rad).
    pub fn roll_rad(&self) -> f64 {
        match *self {
            Orientation::Horizontal => 0.0,
            Orientation::Vertical => 0.5 * PI,
            Orientation::Roll(phi) => phi,
        }
    }

    /// Weight of the pair in the vertical (heave, pitch) plane: cos²φ.
    pub fn heave_share(&self) -> f64 {
        match self {
            Orientation::Horizontal => 1.0,
            Orientation::Vertical => 0.0,
            Orientation::Roll(phi) => phi.cos().powi(2),
        }
    }

    /// Weight of the pair in the horizontal (sway, yaw) plane: sin²φ.
    pub fn sway_share(&self) -> f64 {
        1.0 - self.heave_share()
    }
}

/// One pair of trapezoidal fins or wings, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct LiftingSurface {
    /// Name for reports, e.g. `wings` or `stern planes`.
    pub name: String,
    /// c_r: chord at the root, on the hull (m).
    pub root_chord_m: f64,
    /// c_t: chord at the tip (m).
    pub tip_chord_m: f64,
    /// b: span of one panel, from the hull surface to the tip (m).
    pub span_m: f64,
    /// Λ_LE: sweep of the leading edge, positive back (rad).
    pub leading_edge_sweep_rad: f64,
    /// x of the root's leading edge aft of the nose tip (m).
    pub root_leading_edge_m: f64,
    /// The plane the pair lies in.
    pub orientation: Orientation,
    /// Thickness over chord of the section (0.12 for a NACA 0012).
    pub thickness_ratio: f64,
}

impl LiftingSurface {
    /// S: planform area of the pair, both panels, b(c_r + c_t) (m²).
    pub fn area_m2(&self) -> f64 {
        self.span_m * (self.root_chord_m + self.tip_chord_m)
    }

    /// A: aspect ratio of the two exposed panels joined, (2b)²/S.
    pub fn aspect_ratio(&self) -> f64 {
        4.0 * self.span_m * self.span_m / self.area_m2()
    }

    /// λ = c_t/c_r.
    pub fn taper(&self) -> f64 {
        self.tip_chord_m / self.root_chord_m
    }

    /// c̄: mean aerodynamic chord (m).
    pub fn mean_chord_m(&self) -> f64 {
        let l = self.taper();
        2.0 / 3.0 * self.root_chord_m * (1.0 + l + l * l) / (1.0 + l)
    }

    /// ȳ: spanwise station of the mean aerodynamic chord, from the root (m).
    pub fn mean_chord_station_m(&self) -> f64 {
        let l = self.taper();
        self.span_m / 3.0 * (1.0 + 2.0 * l) / (1.0 + l)
    }

    /// tan Λ_n, the sweep of the line at the fraction `n` of the chord (0 the leading edge,
    /// 1 the trailing edge).
    pub fn tan_sweep(&self, n: f64) -> f64 {
        self.leading_edge_sweep_rad.tan() - n * (self.root_chord_m - self.tip_chord_m) / self.span_m
    }

    /// x of the leading edge at spanwise station y (m, aft of the nose tip).
    pub fn leading_edge_at(&self, y: f64) -> f64 {
        self.root_leading_edge_m + y * self.tan_sweep(0.0)
    }

    /// x of the trailing edge at spanwise station y (m).
    pub fn trailing_edge_at(&self, y: f64) -> f64 {
        self.root_leading_edge_m + self.root_chord_m + y * self.tan_sweep(1.0)
    }

    /// x of the quarter chord of the mean aerodynamic chord, where the lift acts (m, aft of
    /// the nose tip).
    pub fn quarter_chord_m(&self) -> f64 {
        self.leading_edge_at(self.mean_chord_station_m()) + 0.25 * self.mean_chord_m()
    }

    /// The root leading edge that puts the quarter chord of the mean aerodynamic chord at
    /// `x` (m): for a vehicle file that gives the position by the quarter chord.
    pub fn root_leading_edge_for_quarter_chord(&self, x: f64) -> f64 {
        x - (self.quarter_chord_m() - self.root_leading_edge_m)
    }

    /// The axial extent of the planform, from the foremost leading edge to the aftmost
    /// trailing edge (m).
    pub fn axial_extent_m(&self) -> (f64, f64) {
        let le = self
            .leading_edge_at(0.0)
            .min(self.leading_edge_at(self.span_m));
        let te = self
            .trailing_edge_at(0.0)
            .max(self.trailing_edge_at(self.span_m));
        (le, te)
    }

    /// The spanwise interval [y0, y1] of the panel at axial station x, if the station cuts it.
    pub fn strip_at(&self, x: f64) -> Option<(f64, f64)> {
        // Leading edge x_le(0) + y·s_le ≤ x and trailing edge x ≤ x_te(0) + y·s_te.
        let mut lo: f64 = 0.0;
        let mut hi: f64 = self.span_m;
        // Each edge x0 + y·slope bounds y on one side: the station must lie aft of the
        // leading edge (`aft_of_edge`) and forward of the trailing edge.
        let mut bound = |x0: f64, slope: f64, aft_of_edge: bool| {
            let gap = x - x0;
            if slope.abs() < 1e-15 {
                let ok = if aft_of_edge { gap >= 0.0 } else { gap <= 0.0 };
                if !ok {
                    hi = -1.0;
                }
                return;
            }
            let y = gap / slope;
            // y·slope ≤ gap (leading edge) or ≥ gap (trailing edge): an upper bound on y
            // when the slope's sign and the side agree.
            if (slope > 0.0) == aft_of_edge {
                hi = hi.min(y);
            } else {
                lo = lo.max(y);
            }
        };
        bound(self.root_leading_edge_m, self.tan_sweep(0.0), true);
        bound(
            self.root_leading_edge_m + self.root_chord_m,
            self.tan_sweep(1.0),
            false,
        );
        (hi > lo).then_some((lo, hi))
    }

    /// C_Lα of the exposed pair alone (per rad, on the area S), Helmbold–Polhamus with the
    /// section lift-slope ratio κ.
    pub fn lift_slope_per_rad(&self, kappa: f64) -> f64 {
        helmbold_polhamus(self.aspect_ratio(), self.tan_sweep(0.5), kappa)
    }
}

/// C_Lα = 2πA / (2 + √(A²(1 + tan²Λ_c/2)/κ² + 4)) (per rad; see the module notes).
pub fn helmbold_polhamus(aspect_ratio: f64, tan_half_chord_sweep: f64, kappa: f64) -> f64 {
    let a = aspect_ratio;
    2.0 * PI * a
        / (2.0 + (a * a * (1.0 + tan_half_chord_sweep.powi(2)) / (kappa * kappa) + 4.0).sqrt())
}

/// The slender-body interference factors (K_W(B), K_B(W)) of a pair of panels on a body of
/// radius r whose tips are s = r + b from the axis, τ = r/s (Pitts, Nielsen & Kaattari,
/// NACA Report 1307).
pub fn interference_factors(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    if t < 1e-9 {
        return (1.0, 0.0);
    }
    if t > 1.0 - 1e-6 {
        return (2.0, 2.0);
    }
    let q = 1.0 / t - t;
    let k_wb = 2.0 / PI
        * ((1.0 + t.powi(4)) * (0.5 * (0.5 * q).atan() + 0.25 * PI) - t * t * (q + 2.0 * t.atan()))
        / (1.0 - t).powi(2);
    (k_wb, (1.0 + t).powi(2) - k_wb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trapezoid(sweep_deg: f64) -> LiftingSurface {
        LiftingSurface {
            name: "test".into(),
            root_chord_m: 0.2,
            tip_chord_m: 0.1,
            span_m: 0.3,
            leading_edge_sweep_rad: sweep_deg.to_radians(),
            root_leading_edge_m: 0.4,
            orientation: Orientation::Horizontal,
            thickness_ratio: 0.12,
        }
    }

    #[test]
    fn planform_of_a_trapezoid() {
        let s = trapezoid(0.0);
        assert!((s.area_m2() - 0.09).abs() < 1e-15);
        assert!((s.aspect_ratio() - 4.0).abs() < 1e-12);
        // c̄ = (2/3)·0.2·(1 + 0.5 + 0.25)/1.5 = 0.15556, ȳ = 0.1·2/1.5 = 0.13333.
        assert!((s.mean_chord_m() - 0.2 * 2.0 / 3.0 * 1.75 / 1.5).abs() < 1e-12);
        assert!((s.mean_chord_station_m() - 0.4 / 3.0).abs() < 1e-12);
        // A rectangle: c̄ = c, ȳ = b/2.
        let mut r = trapezoid(0.0);
        r.tip_chord_m = 0.2;
        assert!((r.mean_chord_m() - 0.2).abs() < 1e-15);
        assert!((r.mean_chord_station_m() - 0.15).abs() < 1e-15);
        assert!((r.quarter_chord_m() - 0.45).abs() < 1e-15);
    }

    #[test]
    fn strips_integrate_to_the_panel_area_with_and_without_sweep() {
        for sweep in [-20.0, 0.0, 30.0, 60.0] {
            let s = trapezoid(sweep);
            let (x0, x1) = s.axial_extent_m();
            let n = 200_000;
            let h = (x1 - x0) / n as f64;
            let area: f64 = (0..n)
                .filter_map(|i| s.strip_at(x0 + (i as f64 + 0.5) * h))
                .map(|(y0, y1)| (y1 - y0) * h)
                .sum();
            assert!(
                (area / (0.5 * s.area_m2()) - 1.0).abs() < 1e-6,
                "{sweep}°: {area}"
            );
        }
        let s = trapezoid(0.0);
        assert_eq!(s.strip_at(0.39), None);
        assert_eq!(s.strip_at(0.61), None);
        let (y0, y1) = s.strip_at(0.45).unwrap();
        assert!(y0 == 0.0 && (y1 - 0.3).abs() < 1e-12, "{y0} {y1}");
    }

    #[test]
    fn quarter_chord_position_inverts() {
        let s = trapezoid(35.0);
        let le = s.root_leading_edge_for_quarter_chord(0.55);
        let moved = LiftingSurface {
            root_leading_edge_m: le,
            ..s
        };
        assert!((moved.quarter_chord_m() - 0.55).abs() < 1e-12);
    }

    #[test]
    fn lift_slope_limits() {
        // Slender wing: πA/2; infinite wing: 2πκ.
        let a = 1e-4;
        assert!((helmbold_polhamus(a, 0.0, 0.9) / (PI * a / 2.0) - 1.0).abs() < 1e-6);
        assert!((helmbold_polhamus(1e7, 0.0, 0.9) / (2.0 * PI * 0.9) - 1.0).abs() < 1e-6);
        // Sweep lowers the slope.
        assert!(helmbold_polhamus(4.0, 0.5, 0.9) < helmbold_polhamus(4.0, 0.0, 0.9));
        // At A = 6, κ = 1 it lies within 5 % of Prandtl's lifting line 2π/(1 + 2/A), which
        // overestimates at moderate A (Helmbold's 4.53 against 4.71 per rad).
        let h = helmbold_polhamus(6.0, 0.0, 1.0);
        assert!((h - 4.528).abs() < 1e-3, "{h}");
        assert!((h / (2.0 * PI / (1.0 + 2.0 / 6.0)) - 1.0).abs() < 0.05);
    }

    #[test]
    fn interference_factor_limits_and_sum() {
        assert_eq!(interference_factors(0.0), (1.0, 0.0));
        let (w, b) = interference_factors(0.999_99);
        assert!((w - 2.0).abs() < 1e-3 && (b - 2.0).abs() < 1e-3);
        let mut prev = 1.0;
        for tau in [0.1, 0.2, 0.3, 0.5, 0.7, 0.9] {
            let (w, b) = interference_factors(tau);
            assert!(((w + b) - (1.0f64 + tau).powi(2)).abs() < 1e-12);
            assert!(w > prev && b > 0.0, "{tau}: {w} {b}");
            prev = w;
        }
        // Continuous at the small-τ cut.
        let (w, _) = interference_factors(1e-8);
        assert!((w - 1.0).abs() < 1e-6);
    }

    #[test]
    fn orientation_shares() {
        assert_eq!(Orientation::Horizontal.heave_share(), 1.0);
        assert_eq!(Orientation::Vertical.sway_share(), 1.0);
        let o = Orientation::Roll(30f64.to_radians());
        assert!((o.heave_share() - 0.75).abs() < 1e-12);
        assert!((o.sway_share() - 0.25).abs() < 1e-12);
    }
}
