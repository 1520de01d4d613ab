//! Planar equations of motion in momentum (Kirchhoff) form, docs/model.md §2.
//!
//! State: position (x, z), pitch θ, the body-frame momenta (p1, p3, π2) of hull + fluid +
//! movable mass, the stroke position r_m of the movable mass and the bladder volume V_b. The
//! actuators are servos (docs/model.md §4), so ṙ_p is a function of the state and the command:
//! the internal actuator force never has to be computed, and the momenta stay continuous when
//! a command steps (the velocities jump instead, as they physically do).

use crate::hydro::HydroLoads;
use crate::vehicle::Vehicle;

/// Number of state variables.
pub const STATE_LEN: usize = 8;

/// Indices into the state vector.
pub mod idx {
    /// Horizontal position x (m).
    pub const X: usize = 0;
    /// Depth z (m, positive down).
    pub const Z: usize = 1;
    /// Pitch θ (rad, nose up positive).
    pub const THETA: usize = 2;
    /// Body-frame linear momentum p1 (kg·m/s).
    pub const P1: usize = 3;
    /// Body-frame linear momentum p3 (kg·m/s).
    pub const P3: usize = 4;
    /// Angular momentum about CB π2 (kg·m²/s).
    pub const PI2: usize = 5;
    /// Stroke position of the movable mass r_m ∈ [0, stroke] (m).
    pub const R_M: usize = 6;
    /// Bladder volume V_b (m³).
    pub const V_B: usize = 7;
}

/// The state vector, indexed by [`idx`].
pub type State = [f64; STATE_LEN];

/// What the actuators are asked to do; held constant over an integration step (zero-order
/// hold), exactly as the flight software would.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commands {
    /// Commanded stroke position r_m (m), already within the stroke.
    pub mass_position_m: f64,
    /// Commanded bladder volume (m³), already within the bladder's range.
    pub bladder_volume_m3: f64,
}

/// Switches for physics checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelOptions {
    /// Include the hydrodynamic forces and moment (off only for conservation checks).
    pub hydrodynamics: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            hydrodynamics: true,
        }
    }
}

/// Everything derived from a state that a person or a test wants to see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Body-frame surge velocity v1 (m/s).
    pub v1: f64,
    /// Body-frame heave velocity v3 (m/s).
    pub v3: f64,
    /// Pitch rate q (rad/s).
    pub q: f64,
    /// Movable mass position forward of CB, r_p1 (m).
    pub r_p1: f64,
    /// Servo rate ṙ_m (m/s).
    pub mass_rate_m_s: f64,
    /// Pump rate V̇_b (m³/s).
    pub bladder_rate_m3_s: f64,
    /// Net heaviness m0 (kg).
    pub net_heaviness_kg: f64,
    /// Hydrodynamic loads (zero when hydrodynamics are off).
    pub hydro: HydroLoads,
    /// Glide-path angle ξ = θ − α (rad).
    pub glide_path_rad: f64,
    /// Inertial horizontal velocity ẋ (m/s).
    pub x_dot: f64,
    /// Inertial vertical velocity ż (m/s, positive down).
    pub z_dot: f64,
}

/// sin θ and cos θ, computed before anything else of an evaluation.
///
/// LLVM treats `f64::sin_cos` as free of side effects and sinks it past the `atan2` call of
/// the hydrodynamic loads, to the place of first use; the pitch terms then wait for the
/// chain divisions → atan2 instead of overlapping with it (about 10 % of an evaluation).
/// glibc's `sincos`, called through its C name, is an opaque call that stays where it is
/// written, and it is the same function `sin_cos` ends up calling on glibc, so the results
/// are the same bits. Elsewhere `sin_cos` is used.
#[inline(always)]
fn sin_cos_first(theta: f64) -> (f64, f64) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn sincos(x: f64, sin: *mut f64, cos: *mut f64);
        }
        let (mut s, mut c) = (0.0, 0.0);
        // SAFETY: glibc's sincos(3) writes one f64 through each pointer and nothing else.
        unsafe { sincos(theta, &mut s, &mut c) };
        (s, c)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        theta.sin_cos()
    }
}

/// The vehicle with its commands: the right-hand side of the equations of motion.
#[derive(Debug, Clone)]
pub struct Plant {
    vehicle: Vehicle,
    options: ModelOptions,
    commands: Commands,
    // Constants of the mass matrix and the forces, computed once (this is the hot path).
    m1_total: f64,
    m3_total: f64,
    // 1/m1_total and 1/m3_total.
    m1_inv: f64,
    m3_inv: f64,
    j2: f64,
    hull_volume_m3: f64,
    extra_heaviness_kg: f64,
}

impl Plant {
    /// A plant with the actuators commanded to hold mid-stroke and neutral buoyancy.
    pub fn new(vehicle: Vehicle, options: ModelOptions) -> Self {
        let w = vehicle.offset_mass;
        let m_rigid = vehicle.hull_mass_kg() + vehicle.movable.mass_kg + w.mass_kg;
        let commands = Commands {
            mass_position_m: 0.5 * vehicle.movable.stroke_m,
            bladder_volume_m3: vehicle.bladder.neutral_m3,
        };
        Self {
            m1_inv: 1.0 / (m_rigid + vehicle.added_mass_surge_kg),
            m3_inv: 1.0 / (m_rigid + vehicle.added_mass_heave_kg),
            m1_total: m_rigid + vehicle.added_mass_surge_kg,
            m3_total: m_rigid + vehicle.added_mass_heave_kg,
            j2: vehicle.hull_inertia_kg_m2
                + vehicle.added_inertia_pitch_kg_m2
                + w.mass_kg * (w.x_m * w.x_m + w.z_m * w.z_m),
            hull_volume_m3: vehicle.hull_volume_m3(),
            extra_heaviness_kg: 0.0,
            vehicle,
            options,
            commands,
        }
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Add a heaviness the vehicle file does not know about (kg; positive sinks): water in
    /// the hull, a ballasting error, a fouled hull. For fault injection in SITL; 0 by default.
    /// It acts at CB like the rest of the displaced volume.
    pub fn set_extra_heaviness_kg(&mut self, kg: f64) {
        self.extra_heaviness_kg = kg;
    }

    /// The commands in force.
    pub fn commands(&self) -> Commands {
        self.commands
    }

    /// Set the actuator commands (held until the next call).
    pub fn set_commands(&mut self, commands: Commands) {
        self.commands = commands;
    }

    /// A state at rest (all momenta zero) with the actuators at the given positions.
    pub fn state_at_rest(&self, depth_m: f64, pitch_rad: f64, r_m: f64, bladder_m3: f64) -> State {
        let mut y = [0.0; STATE_LEN];
        y[idx::Z] = depth_m;
        y[idx::THETA] = pitch_rad;
        y[idx::R_M] = r_m;
        y[idx::V_B] = bladder_m3;
        y
    }

    /// A state moving with body velocity (v1, v3) and pitch rate q, actuators still: the
    /// momenta are M·(v1, v3, q).
    pub fn state_with_velocity(&self, mut y: State, v1: f64, v3: f64, q: f64) -> State {
        let (a, b, c, d, e) = self.mass_matrix(y[idx::R_M]);
        y[idx::P1] = a * v1 + c * q;
        y[idx::P3] = b * v3 + d * q;
        y[idx::PI2] = c * v1 + d * v3 + e * q;
        y
    }

    /// Servo rate of the movable mass: first-order approach, rate-limited (docs/model.md §4), to
    /// the command or the end stop, whichever is nearer the aft end.
    #[inline]
    fn mass_rate(&self, r_m: f64) -> f64 {
        let s = &self.vehicle.movable;
        let target = self.commands.mass_position_m.min(s.end_stop_m);
        ((target - r_m) / s.time_constant_s).clamp(-s.max_speed_m_s, s.max_speed_m_s)
    }

    /// Pump rate: first-order approach to the commanded volume, flow-limited.
    #[inline]
    fn bladder_rate(&self, v_b: f64) -> f64 {
        let b = &self.vehicle.bladder;
        ((self.commands.bladder_volume_m3 - v_b) / b.time_constant_s)
            .clamp(-b.max_flow_m3_s, b.max_flow_m3_s)
    }

    /// Entries (a, b, c, d, e) of the symmetric mass matrix
    /// [[a, 0, c], [0, b, d], [c, d, e]] for the movable mass at stroke position r_m.
    #[inline]
    fn mass_matrix(&self, r_m: f64) -> (f64, f64, f64, f64, f64) {
        let mv = &self.vehicle.movable;
        let w = &self.vehicle.offset_mass;
        let (r1, r3) = (mv.r_p1(r_m), mv.z_offset_m);
        let m = mv.mass_kg;
        (
            self.m1_total,
            self.m3_total,
            m * r3 + w.mass_kg * w.z_m,
            -(m * r1 + w.mass_kg * w.x_m),
            self.j2 + m * (r1 * r1 + r3 * r3),
        )
    }

    /// Body velocities (v1, v3, q) from the momenta (docs/model.md §2 step 1). The (1,2) entry of
    /// the mass matrix is zero, so the Schur complement on q gives the solution in closed form.
    #[inline]
    fn velocities(&self, y: &State, mass_rate: f64) -> (f64, f64, f64) {
        let mv = &self.vehicle.movable;
        let (m, r3) = (mv.mass_kg, mv.z_offset_m);
        let (a, b, c, d, e) = self.mass_matrix(y[idx::R_M]);
        // ṙ_p = (ṙ_m, 0): the actuator moves the mass along x_B only.
        let h1 = y[idx::P1] - m * mass_rate;
        let h3 = y[idx::P3];
        let h2 = y[idx::PI2] - m * r3 * mass_rate;
        // a and b are constants: multiplying by their reciprocals takes two divisions off
        // the chain divisions → atan2 of every evaluation (8 % of a run). It changes the
        // last bits of v1, v3, q; docs/model.md §9 says how much that moves a run.
        let (inv_a, inv_b) = (self.m1_inv, self.m3_inv);
        debug_assert!(inv_a == 1.0 / a && inv_b == 1.0 / b);
        let q = (h2 - c * h1 * inv_a - d * h3 * inv_b) / (e - c * c * inv_a - d * d * inv_b);
        ((h1 - c * q) * inv_a, (h3 - d * q) * inv_b, q)
    }

    /// The right-hand side ẏ = f(y) under the commands in force.
    ///
    /// The hot path of every integrator: [`Plant::evaluate`]'s arithmetic inlined, so that the
    /// compiler drops the observation (half the stores and registers of a call) and the
    /// derivative keeps the same bits.
    #[inline]
    pub fn derivative(&self, y: &State) -> State {
        self.evaluate_inline(y).0
    }

    /// Derivative and observation together (the observation costs nothing extra).
    #[inline]
    pub fn evaluate(&self, y: &State) -> (State, Observation) {
        self.evaluate_inline(y)
    }

    #[inline(always)]
    fn evaluate_inline(&self, y: &State) -> (State, Observation) {
        let v = &self.vehicle;
        let mv = &v.movable;
        let g = v.gravity_m_s2;
        let theta = y[idx::THETA];
        let (sin_t, cos_t) = sin_cos_first(theta);
        let mass_rate = self.mass_rate(y[idx::R_M]);
        let bladder_rate = self.bladder_rate(y[idx::V_B]);
        let (v1, v3, q) = self.velocities(y, mass_rate);

        let m0 = v.net_heaviness_kg(y[idx::V_B]) + self.extra_heaviness_kg;
        let hydro = if self.options.hydrodynamics {
            v.hydro.loads(v1, v3, q)
        } else {
            HydroLoads::default()
        };
        let f1 = -m0 * g * sin_t + hydro.force_x_n;
        let f3 = m0 * g * cos_t + hydro.force_z_n;
        let (r1, r3) = (mv.r_p1(y[idx::R_M]), mv.z_offset_m);
        let w = &v.offset_mass;
        let delta_v = y[idx::V_B] - v.bladder.neutral_m3;
        let torque = -mv.mass_kg * g * (r1 * cos_t + r3 * sin_t)
            - w.mass_kg * g * (w.x_m * cos_t + w.z_m * sin_t)
            + v.bladder.x_offset_m * v.water_density_kg_m3 * g * delta_v * cos_t
            + hydro.moment_nm;

        let (p1, p3) = (y[idx::P1], y[idx::P3]);
        let x_dot = v1 * cos_t + v3 * sin_t;
        let z_dot = -v1 * sin_t + v3 * cos_t;
        let dy = [
            x_dot,
            z_dot,
            q,
            -p3 * q + f1,
            p1 * q + f3,
            p3 * v1 - p1 * v3 + torque,
            mass_rate,
            bladder_rate,
        ];
        let obs = Observation {
            v1,
            v3,
            q,
            r_p1: r1,
            mass_rate_m_s: mass_rate,
            bladder_rate_m3_s: bladder_rate,
            net_heaviness_kg: m0,
            glide_path_rad: theta - hydro.alpha_rad,
            hydro,
            x_dot,
            z_dot,
        };
        (dy, obs)
    }

    /// Mechanical energy (J) of docs/model.md §2: kinetic energy of body, fluid and movable mass
    /// plus the potential of gravity and buoyancy. Conserved when the hydrodynamics are off and
    /// the actuators are still.
    pub fn energy(&self, y: &State) -> f64 {
        let v = &self.vehicle;
        let mv = &v.movable;
        let w = &v.offset_mass;
        let (v1, v3, q) = self.velocities(y, self.mass_rate(y[idx::R_M]));
        let (a, b, c, d, e) = self.mass_matrix(y[idx::R_M]);
        let kinetic = 0.5 * (a * v1 * v1 + b * v3 * v3 + e * q * q) + c * v1 * q + d * v3 * q;
        let (sin_t, cos_t) = y[idx::THETA].sin_cos();
        let z = y[idx::Z];
        let (r1, r3) = (mv.r_p1(y[idx::R_M]), mv.z_offset_m);
        let g = v.gravity_m_s2;
        let rho = v.water_density_kg_m3;
        let weight = v.hull_mass_kg() * z
            + mv.mass_kg * (z - r1 * sin_t + r3 * cos_t)
            + w.mass_kg * (z - w.x_m * sin_t + w.z_m * cos_t);
        let delta_v = y[idx::V_B] - v.bladder.neutral_m3;
        let buoyancy =
            (self.hull_volume_m3 + y[idx::V_B]) * z - v.bladder.x_offset_m * delta_v * sin_t;
        kinetic - g * weight + rho * g * buoyancy - g * self.extra_heaviness_kg * z
    }
}
