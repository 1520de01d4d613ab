//! Hydrodynamic forces and moment (paper eqs. 6–8, Table II) with the envelope rule of model
//! spec §4, written once for any [`Real`] (one vehicle in `f64`, or batch lanes).

use crate::real::Real;
use crate::vehicle::HydroCoefficients;

/// Forces and moment from the flow, and where the fit was used outside its envelope.
///
/// `R` is the number type of the evaluation; the flags are its masks (`bool` for `f64`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HydroLoads<R: Real = f64> {
    /// Angle of attack α = atan2(v3, v1) (rad); 0 at zero speed.
    pub alpha_rad: R,
    /// Speed through the water V (m/s).
    pub speed_m_s: R,
    /// Drag D ≥ 0 (N), along −velocity.
    pub drag_n: R,
    /// Lift L (N), perpendicular to the velocity.
    pub lift_n: R,
    /// Moment M_DL about CB (N·m), nose up positive.
    pub moment_nm: R,
    /// Body-frame force on x_B (N).
    pub force_x_n: R,
    /// Body-frame force on z_B (N).
    pub force_z_n: R,
    /// |α| > α_max at a speed where α means something: L and M_DL used α held at ±α_max.
    pub outside_envelope: R::Mask,
    /// The drag polynomial went negative at a speed where α means something, and D was held
    /// at 0.
    pub drag_clamped: R::Mask,
}

/// [`HydroCoefficients`] in the number type of an evaluation: for the batch integrator each
/// coefficient holds one member's value per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydroTerms<R> {
    k_d0: R,
    k_d: R,
    k_l0: R,
    k_alpha: R,
    k_m0: R,
    k_m: R,
    k_q: R,
    k_omega1: R,
    k_omega2: R,
    alpha_max_rad: R,
    envelope_min_speed_m_s: R,
}

impl From<&HydroCoefficients> for HydroTerms<f64> {
    fn from(c: &HydroCoefficients) -> Self {
        Self {
            k_d0: c.k_d0,
            k_d: c.k_d,
            k_l0: c.k_l0,
            k_alpha: c.k_alpha,
            k_m0: c.k_m0,
            k_m: c.k_m,
            k_q: c.k_q,
            k_omega1: c.k_omega1,
            k_omega2: c.k_omega2,
            alpha_max_rad: c.alpha_max_rad,
            envelope_min_speed_m_s: c.envelope_min_speed_m_s,
        }
    }
}

impl HydroTerms<f64> {
    /// The terms of `N` members side by side, one lane each, packed by `pack`.
    pub fn lanes<R, const N: usize>(
        members: [&Self; N],
        pack: impl Fn([f64; N]) -> R,
    ) -> HydroTerms<R> {
        let lane = |get: fn(&Self) -> f64| pack(members.map(get));
        HydroTerms {
            k_d0: lane(|c| c.k_d0),
            k_d: lane(|c| c.k_d),
            k_l0: lane(|c| c.k_l0),
            k_alpha: lane(|c| c.k_alpha),
            k_m0: lane(|c| c.k_m0),
            k_m: lane(|c| c.k_m),
            k_q: lane(|c| c.k_q),
            k_omega1: lane(|c| c.k_omega1),
            k_omega2: lane(|c| c.k_omega2),
            alpha_max_rad: lane(|c| c.alpha_max_rad),
            envelope_min_speed_m_s: lane(|c| c.envelope_min_speed_m_s),
        }
    }
}

impl<R: Real> HydroTerms<R> {
    /// Loads for body-frame velocity (v1, v3) and pitch rate q.
    ///
    /// The lift acts perpendicular to the velocity, so only the drag and the moment exchange
    /// energy with the flow; D is never negative, which keeps the forces from doing positive
    /// work on the vehicle (docs/model.md §3: a model must never create energy).
    ///
    /// At zero speed α means nothing and only the damping acts: that case is a mask, not a
    /// branch, so that lanes at rest and lanes in motion share one evaluation. The values
    /// computed for it (0/0 in sin α) are discarded by [`Real::select`].
    #[inline(always)]
    pub fn loads(&self, v1: R, v3: R, q: R) -> HydroLoads<R> {
        let zero = R::splat(0.0);
        let v_sq = v1 * v1 + v3 * v3;
        // q damping is independent of V: it is the only damping of a vehicle at rest.
        let damping = self.k_omega1 * q + self.k_omega2 * q * q.abs();
        let at_rest = v_sq.eq_mask(zero);
        let speed = v_sq.sqrt();
        let alpha = v3.atan2(v1);
        let (sin_a, cos_a) = (v3 / speed, v1 / speed);
        let alpha_fit = alpha.clamp(-self.alpha_max_rad, self.alpha_max_rad);
        let drag_poly = self.k_d0 + self.k_d * alpha * alpha;
        let drag = drag_poly.max(zero) * v_sq;
        let lift = (self.k_l0 + self.k_alpha * alpha_fit) * v_sq;
        let moment = (self.k_m0 + self.k_m * alpha_fit) * v_sq + self.k_q * q * v_sq + damping;
        let moving = speed.ge_mask(self.envelope_min_speed_m_s) & !at_rest;
        let flowing = |x: R| R::select(at_rest, zero, x);
        HydroLoads {
            alpha_rad: flowing(alpha),
            speed_m_s: flowing(speed),
            drag_n: flowing(drag),
            lift_n: flowing(lift),
            moment_nm: R::select(at_rest, damping, moment),
            force_x_n: flowing(-drag * cos_a + lift * sin_a),
            force_z_n: flowing(-drag * sin_a - lift * cos_a),
            outside_envelope: alpha.ne_mask(alpha_fit) & moving,
            drag_clamped: drag_poly.lt_mask(zero) & moving,
        }
    }
}

impl HydroCoefficients {
    /// Loads for body-frame velocity (v1, v3) and pitch rate q ([`HydroTerms::loads`]).
    #[inline]
    pub fn loads(&self, v1: f64, v3: f64, q: f64) -> HydroLoads {
        HydroTerms::from(self).loads(v1, v3, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> HydroCoefficients {
        HydroCoefficients {
            k_d0: 4.4214,
            k_d: -3.7514,
            k_l0: -0.3123,
            k_alpha: 107.891,
            k_m0: 0.1859,
            k_m: -42.4821,
            k_q: -108.02,
            k_omega1: -1.6,
            k_omega2: -0.3,
            alpha_max_rad: 25f64.to_radians(),
            envelope_min_speed_m_s: 0.01,
        }
    }

    #[test]
    fn flow_forces_never_do_positive_work() {
        let c = paper();
        // Sweep every direction of flow, including backwards where the drag polynomial of
        // Table II goes negative.
        for i in 0..720 {
            let dir = (i as f64).to_radians() * 0.5;
            for speed in [0.05, 0.3, 1.0] {
                let (v1, v3) = (speed * dir.cos(), speed * dir.sin());
                let l = c.loads(v1, v3, 0.0);
                let power = l.force_x_n * v1 + l.force_z_n * v3;
                assert!(power <= 1e-12, "power {power} at {dir} rad");
                assert!(l.drag_n >= 0.0);
            }
        }
    }

    #[test]
    fn rotational_damping_dissipates_at_any_speed() {
        let c = paper();
        for q in [-1.0, -0.1, 0.1, 1.0] {
            for (v1, v3) in [(0.0, 0.0), (0.3, 0.01), (0.2, -0.05)] {
                let with_q = c.loads(v1, v3, q).moment_nm;
                let without = c.loads(v1, v3, 0.0).moment_nm;
                assert!((with_q - without) * q < 0.0);
            }
        }
    }

    #[test]
    fn envelope_holds_alpha_in_lift_and_counts_only_at_speed() {
        let c = paper();
        let big = 40f64.to_radians();
        let l = c.loads(0.3 * big.cos(), 0.3 * big.sin(), 0.0);
        assert!(l.outside_envelope);
        let expected_lift = (c.k_l0 + c.k_alpha * c.alpha_max_rad) * 0.09;
        assert!((l.lift_n - expected_lift).abs() < 1e-12);
        let slow = c.loads(0.001 * big.cos(), 0.001 * big.sin(), 0.0);
        assert!(!slow.outside_envelope);
        let inside = c.loads(0.3, 0.01, 0.0);
        assert!(!inside.outside_envelope && !inside.drag_clamped);
    }

    #[test]
    fn drag_is_clamped_where_table_two_turns_negative() {
        // K_D0 + K_D α² < 0 beyond α = sqrt(4.4214/3.7514) = 62.2°.
        let c = paper();
        let a = 70f64.to_radians();
        let l = c.loads(a.cos(), a.sin(), 0.0);
        assert!(l.drag_clamped);
        assert_eq!(l.drag_n, 0.0);
    }

    #[test]
    fn zero_speed_gives_only_rotational_damping() {
        let c = paper();
        let l = c.loads(0.0, 0.0, 0.2);
        assert_eq!(l.drag_n, 0.0);
        assert_eq!(l.lift_n, 0.0);
        assert!((l.moment_nm - (-1.6 * 0.2 - 0.3 * 0.04)).abs() < 1e-15);
    }
}
