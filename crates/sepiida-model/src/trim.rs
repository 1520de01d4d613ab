//! Steady glide (trim), docs/model.md §5 after Leonard & Graver 2001.
//!
//! Given the glide-path angle ξ and the speed V, the steady wings-level glide has a unique
//! angle of attack α (the force balance perpendicular and along the path), a net heaviness m0
//! (the weight the lift and drag carry), a pitch θ = ξ + α, and a movable-mass position r_p1
//! that zeroes the pitching moment, Munk moment included.

use crate::validate::{End, Invalid, check};
use crate::vehicle::Vehicle;
use thiserror::Error;

/// Why no steady glide exists for the request.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrimError {
    /// The request itself is out of range: its key is `speed_m_s` or `glide_angle_deg`, which a
    /// caller with other names for them (`--speed`) renames.
    #[error(transparent)]
    BadRequest(Invalid),
    /// No angle of attack balances lift and drag on that path.
    #[error(
        "no steady glide at ξ = {glide_angle_deg:.2}°: {reason} (a buoyancy-driven glider cannot fly level; try |ξ| ≥ a few degrees)"
    )]
    NotAdmissible {
        /// The glide-path angle asked for (deg).
        glide_angle_deg: f64,
        /// What failed.
        reason: String,
    },
}

/// Something the vehicle lacks to fly the glide.
#[derive(Debug, Clone, PartialEq)]
pub enum Shortfall {
    /// The movable mass would have to sit outside the stroke.
    Stroke {
        /// Needed r_m (m), outside [0, stroke].
        needed_r_m: f64,
        /// Stroke (m).
        stroke_m: f64,
    },
    /// The bladder would have to hold more than its capacity, or less than empty.
    Bladder {
        /// Needed bladder volume (m³).
        needed_m3: f64,
        /// Capacity (m³).
        capacity_m3: f64,
    },
    /// The angle of attack lies outside the range where the coefficients were fitted.
    Envelope {
        /// α (rad).
        alpha_rad: f64,
        /// α_max (rad).
        alpha_max_rad: f64,
    },
}

impl std::fmt::Display for Shortfall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Shortfall::Stroke {
                needed_r_m,
                stroke_m,
            } => write!(
                f,
                "needs the movable mass at r_m = {:.2} cm but the stroke is 0–{:.2} cm",
                needed_r_m * 100.0,
                stroke_m * 100.0
            ),
            Shortfall::Bladder {
                needed_m3,
                capacity_m3,
            } => write!(
                f,
                "needs a bladder volume of {:.0} cm³ but the bladder holds 0–{:.0} cm³",
                needed_m3 * 1e6,
                capacity_m3 * 1e6
            ),
            Shortfall::Envelope {
                alpha_rad,
                alpha_max_rad,
            } => write!(
                f,
                "α = {:.1}° lies outside the fitted envelope |α| ≤ {:.1}°",
                alpha_rad.to_degrees(),
                alpha_max_rad.to_degrees()
            ),
        }
    }
}

/// A steady glide and what it asks of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyGlide {
    /// Glide-path angle ξ (rad, negative descending).
    pub glide_path_rad: f64,
    /// Speed V (m/s).
    pub speed_m_s: f64,
    /// Angle of attack α (rad).
    pub alpha_rad: f64,
    /// Pitch θ = ξ + α (rad).
    pub pitch_rad: f64,
    /// Net heaviness m0 (kg; positive sinks).
    pub net_heaviness_kg: f64,
    /// Bladder volume giving that m0 (m³).
    pub bladder_m3: f64,
    /// Movable-mass position forward of CB, r_p1 (m).
    pub r_p1_m: f64,
    /// Stroke position r_m = r_p1 + stroke/2 (m).
    pub r_m: f64,
    /// PWM count for r_m (eq. 29), not rounded.
    pub pwm: f64,
    /// What the vehicle lacks to fly it; empty when it can.
    pub shortfalls: Vec<Shortfall>,
}

impl SteadyGlide {
    /// Solve the steady glide at glide-path angle ξ (rad) and speed V (m/s).
    pub fn solve(
        vehicle: &Vehicle,
        glide_path_rad: f64,
        speed_m_s: f64,
    ) -> Result<Self, TrimError> {
        use End::{Closed, Open};
        check("speed_m_s", speed_m_s, Open(0.0), Closed(10.0), "m/s")
            .map_err(TrimError::BadRequest)?;
        check(
            "glide_angle_deg",
            glide_path_rad.to_degrees(),
            Closed(-90.0),
            Closed(90.0),
            "deg",
        )
        .map_err(TrimError::BadRequest)?;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let c = &vehicle.hydro;
        let xi = glide_path_rad;
        let (s, co) = xi.sin_cos();
        let not_admissible = |reason: String| TrimError::NotAdmissible {
            glide_angle_deg: xi.to_degrees(),
            reason,
        };
        if s.abs() < 1e-9 {
            return Err(not_admissible(
                "on a level path nothing balances the drag (the weight has no component along it)"
                    .into(),
            ));
        }
        // tan ξ = −D/L, written without the tangent so that ξ = ±90° is fine:
        // cos ξ K_D α² + sin ξ K_α α + (cos ξ K_D0 + sin ξ K_L0) = 0.
        let qa = co * c.k_d;
        let qb = s * c.k_alpha;
        let qc = co * c.k_d0 + s * c.k_l0;
        let roots = real_roots(qa, qb, qc);
        // The physical root: drag pushes back along the path (D > 0) and lift has the sign
        // that carries the weight component across the path (L cos ξ has the sign of m0,
        // i.e. L sin ξ ≤ 0 — descending glides need positive lift). The fit is quadratic in
        // α, so of the admissible roots the one of smallest |α| is the one the fit describes.
        let alpha = roots
            .iter()
            .copied()
            .filter(|&a| {
                let drag = c.k_d0 + c.k_d * a * a;
                let lift = c.k_l0 + c.k_alpha * a;
                drag > 0.0 && lift * s <= 0.0 && a.abs() < half_pi
            })
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .ok_or_else(|| {
                not_admissible(if roots.is_empty() {
                    "lift and drag cannot balance on this path (no real angle of attack)".into()
                } else {
                    "every balancing angle of attack needs negative drag or lift of the wrong sign"
                        .into()
                })
            })?;
        let drag_coeff = c.k_d0 + c.k_d * alpha * alpha;
        let lift_coeff = c.k_l0 + c.k_alpha * alpha;
        let v_sq = speed_m_s * speed_m_s;
        let g = vehicle.gravity_m_s2;
        let m0 = (-s * drag_coeff + co * lift_coeff) * v_sq / g;
        let theta = xi + alpha;
        let (v1, v3) = (speed_m_s * alpha.cos(), speed_m_s * alpha.sin());
        let bladder = vehicle.bladder_for_heaviness_m3(m0);

        // Moment balance about CB with q = 0 and the actuators still:
        // g (A cos θ − B sin θ) + (m_f3 − m_f1) v1 v3 + M_DL = 0, A linear in r_p1.
        let munk = (vehicle.added_mass_heave_kg - vehicle.added_mass_surge_kg) * v1 * v3;
        let moment = (c.k_m0 + c.k_m * alpha.clamp(-c.alpha_max_rad, c.alpha_max_rad)) * v_sq;
        let (a0, b) = vehicle.static_torque_terms(0.0, bladder);
        let (st, ct) = theta.sin_cos();
        if ct.abs() < 1e-9 {
            return Err(not_admissible(
                "a vertical pitch cannot be trimmed with a mass moving along the hull".into(),
            ));
        }
        // A = a0 − m̄ r_p1  ⇒  r_p1 = (a0 − B tanθ + (munk + M)/(g cosθ)) / m̄.
        let r_p1 = (a0 - b * st / ct + (munk + moment) / (g * ct)) / vehicle.movable.mass_kg;
        let mv = &vehicle.movable;
        let r_m = r_p1 + 0.5 * mv.stroke_m;

        let mut shortfalls = Vec::new();
        if !(0.0..=mv.stroke_m).contains(&r_m) {
            shortfalls.push(Shortfall::Stroke {
                needed_r_m: r_m,
                stroke_m: mv.stroke_m,
            });
        }
        if !(0.0..=vehicle.bladder.capacity_m3).contains(&bladder) {
            shortfalls.push(Shortfall::Bladder {
                needed_m3: bladder,
                capacity_m3: vehicle.bladder.capacity_m3,
            });
        }
        if alpha.abs() > c.alpha_max_rad {
            shortfalls.push(Shortfall::Envelope {
                alpha_rad: alpha,
                alpha_max_rad: c.alpha_max_rad,
            });
        }
        Ok(SteadyGlide {
            glide_path_rad: xi,
            speed_m_s,
            alpha_rad: alpha,
            pitch_rad: theta,
            net_heaviness_kg: m0,
            bladder_m3: bladder,
            r_p1_m: r_p1,
            r_m,
            pwm: mv.pwm_for_position(r_m),
            shortfalls,
        })
    }

    /// True when the vehicle can fly this glide within its stroke, bladder and envelope.
    pub fn is_flyable(&self) -> bool {
        self.shortfalls.is_empty()
    }
}

/// Real roots of a x² + b x + c = 0 (a may be 0), computed without cancellation.
fn real_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a.abs() < 1e-300 {
        return if b != 0.0 { vec![-c / b] } else { vec![] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

#[cfg(test)]
mod tests {
    use super::real_roots;

    #[test]
    fn quadratic_roots_without_cancellation() {
        let mut r = real_roots(1.0, -1e8, 1.0);
        r.sort_by(f64::total_cmp);
        assert!((r[0] - 1e-8).abs() < 1e-20);
        assert!((r[1] - 1e8).abs() < 1e-6);
        assert_eq!(real_roots(0.0, 2.0, -4.0), vec![2.0]);
        assert!(real_roots(1.0, 0.0, 1.0).is_empty());
    }
}
