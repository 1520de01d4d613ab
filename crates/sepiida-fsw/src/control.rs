//! Pitch control: a PID and a model-based controller (inverse-dynamics feed-forward plus LQR),
//! and the shaping of their demand into a command the actuator can follow.
//!
//! Both controllers output r_p1, the movable-mass offset forward of CB (m): aft (negative)
//! raises the nose. The shaper turns it into a stroke position within the stroke and within
//! the actuator's rate, and tells the controllers when it had to limit them (anti-windup).

use crate::estimate::PitchEstimate;
use crate::params::Params;
use nalgebra::{Matrix2, Vector2};
use sepiida_model::Vehicle;

/// A pitch reference with its first two derivatives (for feed-forward).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, schemars::JsonSchema)]
pub struct PitchReference {
    /// θ_ref (rad).
    pub pitch_rad: f64,
    /// θ̇_ref (rad/s).
    pub rate_rad_s: f64,
    /// θ̈_ref (rad/s²).
    pub accel_rad_s2: f64,
    /// Movable-mass offset that holds this pitch in the current flight condition (m), when
    /// known (e.g. the steady-glide trim); otherwise the controller uses the at-rest balance.
    pub trim_r_p1_m: Option<f64>,
}

/// Which pitch controller a mission step uses.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// PID on the pitch error (the paper's controller, §6).
    Pid,
    /// Inverse-dynamics feed-forward from the vehicle model plus LQR feedback.
    Model,
}

/// What a controller did this cycle (for logs and tuning).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, schemars::JsonSchema)]
pub struct ControlTerms {
    /// Proportional (or LQR state-feedback) part of r_p1 (m).
    pub p_m: f64,
    /// Integral part (m).
    pub i_m: f64,
    /// Derivative part (m).
    pub d_m: f64,
    /// Feed-forward part (m).
    pub ff_m: f64,
    /// The demand before shaping (m).
    pub demand_m: f64,
}

/// Limits on r_p1 reachable in this cycle, from the stroke and the actuator's rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reachable {
    /// Lowest r_p1 (m).
    pub low_m: f64,
    /// Highest r_p1 (m).
    pub high_m: f64,
}

/// PID on pitch with derivative on the measured rate, a clamped integrator and conditional
/// integration (no integration while the actuator is limited in the direction the error
/// pushes).
#[derive(Debug, Clone, Default)]
pub struct PitchPid {
    integral: f64,
}

impl PitchPid {
    /// Forget the integral (on a new step or a controller switch).
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// The r_p1 demand.
    pub fn update(
        &mut self,
        r: &PitchReference,
        est: &PitchEstimate,
        dt: f64,
        reach: Reachable,
        p: &Params,
    ) -> ControlTerms {
        let e = r.pitch_rad - est.pitch_rad;
        let prop = -p.pitch_kp * e;
        let deriv = p.pitch_kd * est.rate_filtered_rad_s;
        let i_term = |i: f64| -p.pitch_ki * i;
        let candidate = self.integral + e * dt;
        let unclamped = prop + deriv + i_term(candidate);
        // Integrate only when that does not push further into a limit.
        let winding_up =
            (unclamped < reach.low_m && e > 0.0) || (unclamped > reach.high_m && e < 0.0);
        if !winding_up && p.pitch_ki > 0.0 {
            let limit = p.pitch_i_max_m / p.pitch_ki;
            self.integral = candidate.clamp(-limit, limit);
        }
        let i_m = i_term(self.integral);
        ControlTerms {
            p_m: prop,
            i_m,
            d_m: deriv,
            ff_m: 0.0,
            demand_m: prop + i_m + deriv,
        }
    }
}

/// The pitch dynamics the model-based controller is built on, from the vehicle file:
/// J θ̈ = −m̄ g (r_p1 cosθ + r_p3 sinθ) + K_Ω1 θ̇ at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchModel {
    /// Pitch inertia with added inertia and the movable mass at mid-stroke (kg·m²).
    pub inertia_kg_m2: f64,
    /// K_Ω1 (N·m·s/rad, ≤ 0).
    pub damping: f64,
    /// m̄ g (N).
    pub mass_weight_n: f64,
    /// r_p3 (m).
    pub z_offset_m: f64,
}

impl PitchModel {
    /// From a vehicle.
    pub fn from_vehicle(v: &Vehicle) -> Self {
        let m = &v.movable;
        Self {
            inertia_kg_m2: v.hull_inertia_kg_m2
                + v.added_inertia_pitch_kg_m2
                + m.mass_kg * m.z_offset_m.powi(2),
            damping: v.hydro.k_omega1,
            mass_weight_n: m.mass_kg * v.gravity_m_s2,
            z_offset_m: m.z_offset_m,
        }
    }

    /// r_p1 that makes the model follow the reference exactly (inverse dynamics):
    /// r_p1 = −(J θ̈ − K_Ω1 θ̇ + m̄ g r_p3 sinθ) / (m̄ g cosθ).
    pub fn feed_forward(&self, r: &PitchReference) -> f64 {
        let (s, c) = r.pitch_rad.sin_cos();
        -(self.inertia_kg_m2 * r.accel_rad_s2 - self.damping * r.rate_rad_s
            + self.mass_weight_n * self.z_offset_m * s)
            / (self.mass_weight_n * c.max(0.1))
    }
}

/// Inverse-dynamics feed-forward plus discrete LQR on the pitch error (e, ė), the gain
/// scheduled by 1/cos θ_ref since the mass's torque per metre is m̄ g cos θ.
#[derive(Debug, Clone)]
pub struct ModelBasedPitch {
    model: PitchModel,
    gain: [f64; 2],
}

impl ModelBasedPitch {
    /// Design the LQR for the model at level pitch, sampled at `dt` (zero-order hold).
    pub fn design(model: PitchModel, dt: f64, p: &Params) -> Self {
        let j = model.inertia_kg_m2;
        let a = Matrix2::new(
            0.0,
            1.0,
            -model.mass_weight_n * model.z_offset_m / j,
            model.damping / j,
        );
        let b = Vector2::new(0.0, -model.mass_weight_n / j);
        // ZOH discretisation via the exponential of the augmented matrix [[A, B], [0, 0]].
        let mut aug = nalgebra::Matrix3::zeros();
        aug.fixed_view_mut::<2, 2>(0, 0).copy_from(&(a * dt));
        aug.fixed_view_mut::<2, 1>(0, 2).copy_from(&(b * dt));
        let e = aug.exp();
        let ad: Matrix2<f64> = e.fixed_view::<2, 2>(0, 0).into();
        let bd: Vector2<f64> = e.fixed_view::<2, 1>(0, 2).into();
        let q = Matrix2::new(p.lqr_q_pitch, 0.0, 0.0, p.lqr_q_rate);
        let r = p.lqr_r;
        // Riccati iteration to convergence (2 × 2: cheap, done once per design).
        let mut s = q;
        let mut k = Vector2::zeros().transpose();
        for _ in 0..10_000 {
            let denom = r + (bd.transpose() * s * bd)[0];
            let k_new = (bd.transpose() * s * ad) / denom;
            let s_new = q + ad.transpose() * s * (ad - bd * k_new);
            let converged = (k_new - k).norm() < 1e-12 * (1.0 + k_new.norm());
            s = s_new;
            k = k_new;
            if converged {
                break;
            }
        }
        Self {
            model,
            gain: [k[0], k[1]],
        }
    }

    /// The LQR gain on (e, ė) at level pitch (m/rad, m·s/rad).
    pub fn gain(&self) -> [f64; 2] {
        self.gain
    }

    /// The r_p1 demand.
    pub fn update(&self, r: &PitchReference, est: &PitchEstimate) -> ControlTerms {
        let ff = r.trim_r_p1_m.unwrap_or_else(|| self.model.feed_forward(r));
        // Error as x − x_ref, so that u = −K x.
        let e = est.pitch_rad - r.pitch_rad;
        let ed = est.rate_filtered_rad_s - r.rate_rad_s;
        let schedule = 1.0 / r.pitch_rad.cos().max(0.1);
        let p_m = -self.gain[0] * e * schedule;
        let d_m = -self.gain[1] * ed * schedule;
        ControlTerms {
            p_m,
            i_m: 0.0,
            d_m,
            ff_m: ff,
            demand_m: ff + p_m + d_m,
        }
    }
}

/// Turns an r_p1 demand into a stroke position the actuator can follow: inside the stroke and
/// no faster than the actuator moves, so that what we command is what will happen.
#[derive(Debug, Clone)]
pub struct MassShaper {
    stroke_m: f64,
    max_speed_m_s: f64,
    last_r_m: f64,
}

impl MassShaper {
    /// Start from the actuator's present position.
    pub fn new(v: &Vehicle, r_m: f64) -> Self {
        Self {
            stroke_m: v.movable.stroke_m,
            max_speed_m_s: v.movable.max_speed_m_s,
            last_r_m: r_m.clamp(0.0, v.movable.stroke_m),
        }
    }

    /// r_p1 reachable this cycle.
    pub fn reachable(&self, dt: f64) -> Reachable {
        let step = self.max_speed_m_s * dt;
        let half = 0.5 * self.stroke_m;
        Reachable {
            low_m: (self.last_r_m - step).max(0.0) - half,
            high_m: (self.last_r_m + step).min(self.stroke_m) - half,
        }
    }

    /// The stroke position to command for a demanded r_p1 (m).
    pub fn shape_r_p1(&mut self, r_p1: f64, dt: f64) -> f64 {
        self.shape_position(r_p1 + 0.5 * self.stroke_m, dt)
    }

    /// The stroke position to command for a demanded stroke position (m).
    pub fn shape_position(&mut self, r_m: f64, dt: f64) -> f64 {
        let step = self.max_speed_m_s * dt;
        let target = if r_m.is_finite() {
            r_m.clamp(0.0, self.stroke_m)
        } else {
            self.last_r_m
        };
        self.last_r_m = target.clamp(self.last_r_m - step, self.last_r_m + step);
        self.last_r_m
    }

    /// Keep the last commanded position.
    pub fn hold(&self) -> f64 {
        self.last_r_m
    }

    /// Jump straight to a position (abort recovery: the actuator goes as fast as it can).
    pub fn command_now(&mut self, r_m: f64) -> f64 {
        self.last_r_m = r_m.clamp(0.0, self.stroke_m);
        self.last_r_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Validity;
    use sepiida_model::PAPER_VEHICLE_TOML;

    fn est(pitch: f64, rate: f64) -> PitchEstimate {
        PitchEstimate {
            pitch_rad: pitch,
            rate_rad_s: rate,
            rate_filtered_rad_s: rate,
            gyro_bias_rad_s: 0.0,
            validity: Validity::Valid,
        }
    }

    #[test]
    fn feed_forward_holds_the_static_balance() {
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let m = PitchModel::from_vehicle(&v);
        for deg in [-50.0f64, -10.0, 0.0, 30.0] {
            let th = deg.to_radians();
            let r_p1 = m.feed_forward(&PitchReference {
                pitch_rad: th,
                ..Default::default()
            });
            // The at-rest balance of the model: θ = atan(−r_p1 / r_p3).
            let back = v
                .rest_pitch_rad(r_p1 + 0.5 * v.movable.stroke_m, v.bladder.neutral_m3)
                .unwrap();
            assert!((back - th).abs() < 1e-12, "{deg}: {}", back.to_degrees());
        }
    }

    #[test]
    fn lqr_gain_is_stabilising_and_pushes_the_right_way() {
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let c = ModelBasedPitch::design(PitchModel::from_vehicle(&v), 0.02, &Params::default());
        let [k0, k1] = c.gain();
        // Nose above the reference → mass forward (positive r_p1) to bring it down.
        let t = c.update(&PitchReference::default(), &est(0.1, 0.0));
        assert!(t.demand_m > 0.0 && k0 < 0.0, "{k0} {k1}");
        // Closed loop of the sampled model: spectral radius < 1.
        let m = PitchModel::from_vehicle(&v);
        let j = m.inertia_kg_m2;
        let (mut th, mut q) = (0.2f64, 0.0f64);
        for _ in 0..50_000 {
            let u = -(k0 * th + k1 * q);
            let acc =
                (-m.mass_weight_n * (u * th.cos() + m.z_offset_m * th.sin()) + m.damping * q) / j;
            q += acc * 0.002;
            th += q * 0.002;
        }
        assert!(th.abs() < 1e-6, "did not settle: {th}");
    }

    #[test]
    fn pid_does_not_wind_up_against_a_limit() {
        let p = Params::default();
        let mut pid = PitchPid::default();
        let stuck = Reachable {
            low_m: -0.001,
            high_m: 0.001,
        };
        let r = PitchReference {
            pitch_rad: 0.5,
            ..Default::default()
        };
        for _ in 0..10_000 {
            pid.update(&r, &est(0.0, 0.0), 0.02, stuck, &p);
        }
        // Limited the whole time: the integral never grew.
        let t = pid.update(&r, &est(0.0, 0.0), 0.02, stuck, &p);
        assert!(t.i_m.abs() < 1e-9, "{}", t.i_m);
        // Free to move: it integrates, but never beyond PIT_I_MAX.
        let free = Reachable {
            low_m: -1.0,
            high_m: 1.0,
        };
        for _ in 0..100_000 {
            pid.update(&r, &est(0.4, 0.0), 0.02, free, &p);
        }
        let t = pid.update(&r, &est(0.4, 0.0), 0.02, free, &p);
        assert!((t.i_m.abs() - p.pitch_i_max_m).abs() < 1e-12, "{}", t.i_m);
        assert!(t.i_m < 0.0, "nose below the reference: the mass goes aft");
    }

    #[test]
    fn shaper_respects_stroke_and_rate() {
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let mut s = MassShaper::new(&v, 0.05);
        let r = s.shape_r_p1(1.0, 0.02);
        assert!((r - (0.05 + 0.01 * 0.02)).abs() < 1e-15);
        for _ in 0..10_000 {
            s.shape_r_p1(1.0, 0.02);
        }
        assert_eq!(s.shape_r_p1(1.0, 0.02), v.movable.stroke_m);
        assert_eq!(s.shape_r_p1(f64::NAN, 0.02), v.movable.stroke_m);
    }
}
