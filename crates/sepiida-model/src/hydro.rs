//! Hydrodynamic forces and moment (paper eqs. 6–8, Table II) with the envelope rule of model
//! spec §4.

use crate::vehicle::HydroCoefficients;

/// Forces and moment from the flow, and where the fit was used outside its envelope.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HydroLoads {
    /// Angle of attack α = atan2(v3, v1) (rad); 0 at zero speed.
    pub alpha_rad: f64,
    /// Speed through the water V (m/s).
    pub speed_m_s: f64,
    /// Drag D ≥ 0 (N), along −velocity.
    pub drag_n: f64,
    /// Lift L (N), perpendicular to the velocity.
    pub lift_n: f64,
    /// Moment M_DL about CB (N·m), nose up positive.
    pub moment_nm: f64,
    /// Body-frame force on x_B (N).
    pub force_x_n: f64,
    /// Body-frame force on z_B (N).
    pub force_z_n: f64,
    /// |α| > α_max at a speed where α means something: L and M_DL used α held at ±α_max.
    pub outside_envelope: bool,
    /// The drag polynomial went negative at a speed where α means something, and D was held
    /// at 0.
    pub drag_clamped: bool,
}

impl HydroCoefficients {
    /// Loads for body-frame velocity (v1, v3) and pitch rate q.
    ///
    /// The lift acts perpendicular to the velocity, so only the drag and the moment exchange
    /// energy with the flow; D is never negative, which keeps the forces from doing positive
    /// work on the vehicle (docs/model.md §3: a model must never create energy).
    #[inline(always)]
    pub fn loads(&self, v1: f64, v3: f64, q: f64) -> HydroLoads {
        let v_sq = v1 * v1 + v3 * v3;
        // q damping is independent of V: it is the only damping of a vehicle at rest.
        let damping = self.k_omega1 * q + self.k_omega2 * q * q.abs();
        if v_sq == 0.0 {
            return HydroLoads {
                moment_nm: damping,
                ..HydroLoads::default()
            };
        }
        let speed = v_sq.sqrt();
        let alpha = v3.atan2(v1);
        let (sin_a, cos_a) = (v3 / speed, v1 / speed);
        let alpha_fit = alpha.clamp(-self.alpha_max_rad, self.alpha_max_rad);
        let drag_poly = self.k_d0 + self.k_d * alpha * alpha;
        let drag = drag_poly.max(0.0) * v_sq;
        let lift = (self.k_l0 + self.k_alpha * alpha_fit) * v_sq;
        let moment = (self.k_m0 + self.k_m * alpha_fit) * v_sq + self.k_q * q * v_sq + damping;
        HydroLoads {
            alpha_rad: alpha,
            speed_m_s: speed,
            drag_n: drag,
            lift_n: lift,
            moment_nm: moment,
            force_x_n: -drag * cos_a + lift * sin_a,
            force_z_n: -drag * sin_a - lift * cos_a,
            outside_envelope: alpha != alpha_fit && speed >= self.envelope_min_speed_m_s,
            drag_clamped: drag_poly < 0.0 && speed >= self.envelope_min_speed_m_s,
        }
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
