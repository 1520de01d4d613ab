//! Lift and drag, and the steady glide, in one form for both families.
//!
//! With q = ½ρU², the angle of attack α (rad) and X = kα (k = 1 for Slocum, 180/π for the
//! Seaglider's degrees):
//!
//!   L = A q c_L X,   D = A q (f c_0 q^s + c_2 X²)
//!
//! Slocum: A = S, c_L = ah + aw, c_0 = Cd0, s = 0, c_2 = Cd1. Seaglider: A = l², c_L = hd_a,
//! c_0 = hd_b, s = hd_s, c_2 = hd_c. f is the drag drift factor (1 without biofouling).
//!
//! Signs (the stack's SNAME convention): pitch θ positive nose up, glide-path angle ξ
//! positive climbing, α = θ − ξ. Net buoyancy F_B = g(ρV − m) is positive upward. In a steady
//! glide lift and drag balance F_B: L = −F_B cos ξ, D = F_B sin ξ, so the glide exists only
//! when F_B and θ have the same sign, and then |ξ| = |θ| + |α| with |α| the smallest root of
//!
//!   h(x) = f c_0 q^s + c_2 k² x² − c_L k x tan(|θ| + x) = 0,   x = |α| ∈ (0, π/2 − |θ|)
//!
//! (the drag-to-lift ratio equals tan|ξ|; the smallest root is the low-α, fast branch).
//! For s ≠ 0 the parasitic term depends on q; q is eliminated through the lift balance,
//! q = |F_B| cos|ξ| / (A c_L X), which leaves one equation in x of the same shape.

/// Lift/drag coefficients for one parameter vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hydro {
    /// Reference area A, m².
    pub area: f64,
    /// X per radian of α (1, or 180/π).
    pub k: f64,
    /// c_L.
    pub cl: f64,
    /// c_0.
    pub c0: f64,
    /// Exponent s of q in the parasitic drag.
    pub s: f64,
    /// c_2.
    pub c2: f64,
}

/// One steady-glide solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Glide {
    /// Angle of attack α, rad (sign convention of the module).
    pub alpha: f64,
    /// Speed through the water U, m/s.
    pub speed: f64,
    /// Glide-path angle ξ, rad.
    pub path: f64,
}

impl Glide {
    const NONE: Glide = Glide {
        alpha: 0.0,
        speed: 0.0,
        path: 0.0,
    };

    /// Vertical velocity, m/s, positive up.
    pub fn w(&self) -> f64 {
        self.speed * self.path.sin()
    }
}

impl Hydro {
    /// Lift and drag magnitudes (N; lift signed with α) at speed² `u2`, α, ρ and drag factor f.
    #[inline]
    pub fn lift_drag(&self, rho: f64, u2: f64, alpha: f64, f: f64) -> (f64, f64) {
        let q = 0.5 * rho * u2;
        let x = self.k * alpha;
        let parasitic = if self.s == 0.0 {
            q
        } else if q > 0.0 {
            q.powf(1.0 + self.s)
        } else {
            0.0
        };
        let lift = self.area * q * self.cl * x;
        let drag = self.area * (f * self.c0 * parasitic + self.c2 * x * x * q);
        (lift, drag)
    }

    /// The steady glide at pitch θ (rad) with net buoyancy `fb` (N, up positive), density ρ
    /// and drag factor f. No glide (U = 0) where F_B and θ disagree in sign or θ is level.
    pub fn steady(&self, pitch: f64, fb: f64, rho: f64, f: f64) -> Glide {
        let th = pitch.abs();
        if fb * pitch <= 0.0 || th >= std::f64::consts::FRAC_PI_2 || rho.is_nan() || rho <= 0.0 {
            return Glide::NONE;
        }
        let bf = fb.abs();
        let c0 = f * self.c0;
        let Some(x) = self.root(th, bf, c0) else {
            return Glide::NONE;
        };
        let q = if self.s == 0.0 {
            let cd = c0 + self.c2 * (self.k * x).powi(2);
            bf * (th + x).sin() / (self.area * cd)
        } else {
            self.q_from_lift(th, bf, x)
        };
        let speed = (2.0 * q / rho).max(0.0).sqrt();
        let sign = pitch.signum();
        // α has the sign opposite to θ: |ξ| = |θ| + |α|.
        Glide {
            alpha: -sign * x,
            speed,
            path: sign * (th + x),
        }
    }

    /// q from the lift balance, A q c_L k x = |F_B| cos(θ + x).
    fn q_from_lift(&self, th: f64, bf: f64, x: f64) -> f64 {
        bf * (th + x).cos() / (self.area * self.cl * self.k * x)
    }

    /// Smallest root x ∈ (0, π/2 − θ) of
    /// h(x) = c0 q(x)^s + c2 k² x² − c_L k x tan(θ + x), with q(x) from the lift balance
    /// (for s = 0 the parasitic term is the constant c0). h > 0 just above 0 (the parasitic
    /// drag dominates: c0 for s = 0, ∝ x^(−s) for s < 0) and h → −∞ at the top.
    fn root(&self, th: f64, bf: f64, c0: f64) -> Option<f64> {
        let (k, cl, c2, s) = (self.k, self.cl, self.c2, self.s);
        if cl.is_nan() || cl <= 0.0 || c0.is_nan() || c0 <= 0.0 {
            return None;
        }
        let parasitic = |x: f64| {
            if s == 0.0 {
                c0
            } else {
                c0 * self.q_from_lift(th, bf, x).powf(s)
            }
        };
        let h = |x: f64| parasitic(x) + c2 * k * k * x * x - cl * k * x * (th + x).tan();
        let dh = |x: f64| {
            let t = (th + x).tan();
            // d/dx of c0 q^s: s c0 q^s (q'/q), q'/q = −tan(θ + x) − 1/x.
            let dpar = if s == 0.0 {
                0.0
            } else {
                s * parasitic(x) * (-t - 1.0 / x)
            };
            dpar + 2.0 * c2 * k * k * x - cl * k * (t + x * (1.0 + t * t))
        };
        let top = std::f64::consts::FRAC_PI_2 - th;
        // First-order estimate of the root (small x, c2 neglected): for s = 0,
        // x = c0 / (c_L k tan θ); for s < 0, x^(1+s) = c0 q1^s / (c_L k tan θ) with
        // q1 = |F_B| cos θ / (A c_L k).
        let tan_th = th.tan().max(1e-6);
        let first = if s == 0.0 {
            c0 / (cl * k * tan_th)
        } else {
            let q1 = bf * th.cos() / (self.area * cl * k);
            (c0 * q1.powf(s) / (cl * k * tan_th)).powf(1.0 / (1.0 + s))
        };
        if !first.is_finite() {
            return None;
        }
        // Bracket: march from 0 in steps of a fraction of that estimate until h < 0.
        let step = (0.5 * first).clamp(1e-5, 0.05);
        let mut lo = 0.0;
        let mut hi = step;
        loop {
            if hi >= top {
                hi = top * (1.0 - 1e-12);
                if h(hi) >= 0.0 {
                    return None;
                }
                break;
            }
            if h(hi) < 0.0 {
                break;
            }
            lo = hi;
            hi += step;
        }
        // Safeguarded Newton inside [lo, hi] (h(lo) > 0 > h(hi)).
        let mut x = if first > lo && first < hi {
            first
        } else {
            0.5 * (lo + hi)
        };
        for _ in 0..100 {
            let hx = h(x);
            if hx > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let d = dh(x);
            let mut next = if d < 0.0 { x - hx / d } else { f64::NAN };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - x).abs() <= 1e-15 * x.max(1e-12) || hi - lo <= 1e-15 * hi {
                return Some(next);
            }
            x = next;
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slocum() -> Hydro {
        Hydro {
            area: 0.1,
            k: 1.0,
            cl: 3.8 + 3.734,
            c0: 0.137,
            s: 0.0,
            c2: 10.5,
        }
    }

    fn seaglider() -> Hydro {
        Hydro {
            area: 1.8 * 1.8,
            k: 180.0 / std::f64::consts::PI,
            cl: 0.001585,
            c0: 0.0179,
            s: -0.25,
            c2: 5.7e-6,
        }
    }

    /// The steady solution balances the forces exactly.
    #[test]
    fn steady_glide_balances_forces() {
        for h in [slocum(), seaglider()] {
            for (pitch, fb) in [(-0.4, -2.0), (0.45, 1.5), (-1.1, -1.0), (0.2, 0.5)] {
                let g = h.steady(pitch, fb, 1025.0, 1.0);
                assert!(g.speed > 0.0);
                assert!((pitch - g.alpha - g.path).abs() < 1e-12);
                let (l, d) = h.lift_drag(1025.0, g.speed * g.speed, g.alpha, 1.0);
                // Drag along −velocity, lift +90° from it; sum with buoyancy is zero.
                let (c, s) = (g.path.cos(), g.path.sin());
                let fx = -d * c - l * s;
                let fz = -d * s + l * c + fb;
                assert!(
                    fx.abs() < 1e-9 && fz.abs() < 1e-9,
                    "{fx} {fz} for {pitch} {fb}"
                );
            }
            // No glide when buoyancy and pitch disagree.
            assert_eq!(h.steady(-0.4, 1.0, 1025.0, 1.0).speed, 0.0);
        }
    }
}
