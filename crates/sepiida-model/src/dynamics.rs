//! Planar equations of motion in momentum (Kirchhoff) form, docs/model.md §2.
//!
//! State: position (x, z), pitch θ, the body-frame momenta (p1, p3, π2) of hull + fluid +
//! movable mass, the stroke position r_m of the movable mass and the bladder volume V_b. The
//! actuators are servos (docs/model.md §4), so ṙ_p is a function of the state and the command:
//! the internal actuator force never has to be computed, and the momenta stay continuous when
//! a command steps (the velocities jump instead, as they physically do).
//!
//! The equations are written once, in [`Coefficients::evaluate`], generic over the number
//! type ([`Real`]): [`Plant`] evaluates them in `f64` for one vehicle, and the batch
//! integrator of `sepiida-sim` in lanes of several members at once (docs/model.md §2).

use crate::hydro::{HydroLoads, HydroTerms};
use crate::real::Real;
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
///
/// `R` is the number type of the evaluation (one member per lane in a batch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<R: Real = f64> {
    /// Body-frame surge velocity v1 (m/s).
    pub v1: R,
    /// Body-frame heave velocity v3 (m/s).
    pub v3: R,
    /// Pitch rate q (rad/s).
    pub q: R,
    /// Movable mass position forward of CB, r_p1 (m).
    pub r_p1: R,
    /// Servo rate ṙ_m (m/s).
    pub mass_rate_m_s: R,
    /// Pump rate V̇_b (m³/s).
    pub bladder_rate_m3_s: R,
    /// Net heaviness m0 (kg).
    pub net_heaviness_kg: R,
    /// Hydrodynamic loads (zero when hydrodynamics are off).
    pub hydro: HydroLoads<R>,
    /// Glide-path angle ξ = θ − α (rad).
    pub glide_path_rad: R,
    /// Inertial horizontal velocity ẋ (m/s).
    pub x_dot: R,
    /// Inertial vertical velocity ż (m/s, positive down).
    pub z_dot: R,
}

/// Everything the right-hand side reads besides the state: a vehicle's numbers, the
/// constants of the mass matrix derived from them, and the commands in force.
///
/// In `f64` for one vehicle ([`Plant::coefficients`]); in lanes, one member each, for a
/// batch ([`Coefficients::lanes`]). The derived constants are computed once, by
/// [`Coefficients::new`], so a batch lane holds exactly the bits its member's plant holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients<R> {
    gravity_m_s2: R,
    water_density_kg_m3: R,
    // The movable mass and its servo (docs/model.md §4).
    movable_kg: R,
    movable_z_m: R,
    half_stroke_m: R,
    end_stop_m: R,
    mass_time_constant_s: R,
    mass_max_speed_m_s: R,
    // The bladder and its pump.
    neutral_m3: R,
    bladder_time_constant_s: R,
    bladder_max_flow_m3_s: R,
    bladder_x_m: R,
    // The fixed offset mass.
    offset_kg: R,
    offset_x_m: R,
    offset_z_m: R,
    // Constants of the mass matrix (docs/model.md §2 step 1), and 1/m1, 1/m3.
    m1_total: R,
    m3_total: R,
    m1_inv: R,
    m3_inv: R,
    j2: R,
    extra_heaviness_kg: R,
    hydro: HydroTerms<R>,
    command_mass_m: R,
    command_bladder_m3: R,
}

impl Coefficients<f64> {
    /// A vehicle's coefficients under `commands`, with no extra heaviness.
    pub fn new(vehicle: &Vehicle, commands: Commands) -> Self {
        let (mv, w, b) = (&vehicle.movable, &vehicle.offset_mass, &vehicle.bladder);
        let m_rigid = vehicle.hull_mass_kg() + mv.mass_kg + w.mass_kg;
        let (m1, m3) = (
            m_rigid + vehicle.added_mass_surge_kg,
            m_rigid + vehicle.added_mass_heave_kg,
        );
        Self {
            gravity_m_s2: vehicle.gravity_m_s2,
            water_density_kg_m3: vehicle.water_density_kg_m3,
            movable_kg: mv.mass_kg,
            movable_z_m: mv.z_offset_m,
            half_stroke_m: 0.5 * mv.stroke_m,
            end_stop_m: mv.end_stop_m,
            mass_time_constant_s: mv.time_constant_s,
            mass_max_speed_m_s: mv.max_speed_m_s,
            neutral_m3: b.neutral_m3,
            bladder_time_constant_s: b.time_constant_s,
            bladder_max_flow_m3_s: b.max_flow_m3_s,
            bladder_x_m: b.x_offset_m,
            offset_kg: w.mass_kg,
            offset_x_m: w.x_m,
            offset_z_m: w.z_m,
            m1_total: m1,
            m3_total: m3,
            m1_inv: 1.0 / m1,
            m3_inv: 1.0 / m3,
            j2: vehicle.hull_inertia_kg_m2
                + vehicle.added_inertia_pitch_kg_m2
                + w.mass_kg * (w.x_m * w.x_m + w.z_m * w.z_m),
            extra_heaviness_kg: 0.0,
            hydro: HydroTerms::from(&vehicle.hydro),
            command_mass_m: commands.mass_position_m,
            command_bladder_m3: commands.bladder_volume_m3,
        }
    }

    /// The coefficients of `N` members side by side, one lane each, packed by `pack` (for
    /// a batch of `N` members: `pack` makes a lane vector of `N` values).
    pub fn lanes<R, const N: usize>(
        members: [&Self; N],
        pack: impl Fn([f64; N]) -> R,
    ) -> Coefficients<R> {
        let lane = |get: fn(&Self) -> f64| pack(members.map(get));
        Coefficients {
            gravity_m_s2: lane(|c| c.gravity_m_s2),
            water_density_kg_m3: lane(|c| c.water_density_kg_m3),
            movable_kg: lane(|c| c.movable_kg),
            movable_z_m: lane(|c| c.movable_z_m),
            half_stroke_m: lane(|c| c.half_stroke_m),
            end_stop_m: lane(|c| c.end_stop_m),
            mass_time_constant_s: lane(|c| c.mass_time_constant_s),
            mass_max_speed_m_s: lane(|c| c.mass_max_speed_m_s),
            neutral_m3: lane(|c| c.neutral_m3),
            bladder_time_constant_s: lane(|c| c.bladder_time_constant_s),
            bladder_max_flow_m3_s: lane(|c| c.bladder_max_flow_m3_s),
            bladder_x_m: lane(|c| c.bladder_x_m),
            offset_kg: lane(|c| c.offset_kg),
            offset_x_m: lane(|c| c.offset_x_m),
            offset_z_m: lane(|c| c.offset_z_m),
            m1_total: lane(|c| c.m1_total),
            m3_total: lane(|c| c.m3_total),
            m1_inv: lane(|c| c.m1_inv),
            m3_inv: lane(|c| c.m3_inv),
            j2: lane(|c| c.j2),
            extra_heaviness_kg: lane(|c| c.extra_heaviness_kg),
            hydro: HydroTerms::lanes(members.map(|c| &c.hydro), &pack),
            command_mass_m: lane(|c| c.command_mass_m),
            command_bladder_m3: lane(|c| c.command_bladder_m3),
        }
    }
}

impl<R: Real> Coefficients<R> {
    /// Servo rate of the movable mass: first-order approach, rate-limited (docs/model.md §4), to
    /// the command or the end stop, whichever is nearer the aft end.
    #[inline(always)]
    fn mass_rate(&self, r_m: R) -> R {
        let target = self.command_mass_m.min(self.end_stop_m);
        ((target - r_m) / self.mass_time_constant_s)
            .clamp(-self.mass_max_speed_m_s, self.mass_max_speed_m_s)
    }

    /// Pump rate: first-order approach to the commanded volume, flow-limited.
    #[inline(always)]
    fn bladder_rate(&self, v_b: R) -> R {
        ((self.command_bladder_m3 - v_b) / self.bladder_time_constant_s)
            .clamp(-self.bladder_max_flow_m3_s, self.bladder_max_flow_m3_s)
    }

    /// r_p1 = r_m − stroke/2, the movable mass forward of CB (`MovableMassSpec::r_p1`).
    #[inline(always)]
    fn r_p1(&self, r_m: R) -> R {
        r_m - self.half_stroke_m
    }

    /// Entries (a, b, c, d, e) of the symmetric mass matrix
    /// [[a, 0, c], [0, b, d], [c, d, e]] for the movable mass at stroke position r_m.
    #[inline(always)]
    fn mass_matrix(&self, r_m: R) -> (R, R, R, R, R) {
        let (r1, r3) = (self.r_p1(r_m), self.movable_z_m);
        let m = self.movable_kg;
        (
            self.m1_total,
            self.m3_total,
            m * r3 + self.offset_kg * self.offset_z_m,
            -(m * r1 + self.offset_kg * self.offset_x_m),
            self.j2 + m * (r1 * r1 + r3 * r3),
        )
    }

    /// Body velocities (v1, v3, q) from the momenta (docs/model.md §2 step 1). The (1,2) entry of
    /// the mass matrix is zero, so the Schur complement on q gives the solution in closed form.
    #[inline(always)]
    fn velocities(&self, y: &[R; STATE_LEN], mass_rate: R) -> (R, R, R) {
        let (m, r3) = (self.movable_kg, self.movable_z_m);
        let (_, _, c, d, e) = self.mass_matrix(y[idx::R_M]);
        // ṙ_p = (ṙ_m, 0): the actuator moves the mass along x_B only.
        let h1 = y[idx::P1] - m * mass_rate;
        let h3 = y[idx::P3];
        let h2 = y[idx::PI2] - m * r3 * mass_rate;
        // a and b are constants: multiplying by their reciprocals takes two divisions off
        // the chain divisions → atan2 of every evaluation (8 % of a run). It changes the
        // last bits of v1, v3, q; docs/model.md §9 says how much that moves a run.
        let (inv_a, inv_b) = (self.m1_inv, self.m3_inv);
        let q = (h2 - c * h1 * inv_a - d * h3 * inv_b) / (e - c * c * inv_a - d * d * inv_b);
        ((h1 - c * q) * inv_a, (h3 - d * q) * inv_b, q)
    }

    /// The right-hand side ẏ = f(y) and the observation, for every lane: the equations of
    /// motion of docs/model.md §2–4, the one place they are written.
    ///
    /// `hydrodynamics: false` leaves the flow out (conservation checks only).
    #[inline(always)]
    pub fn evaluate(
        &self,
        y: &[R; STATE_LEN],
        hydrodynamics: bool,
    ) -> ([R; STATE_LEN], Observation<R>) {
        let g = self.gravity_m_s2;
        let theta = y[idx::THETA];
        // First: f64's sin_cos is placed here, to overlap with the chain to atan2 (real.rs).
        let (sin_t, cos_t) = theta.sin_cos();
        let mass_rate = self.mass_rate(y[idx::R_M]);
        let bladder_rate = self.bladder_rate(y[idx::V_B]);
        let (v1, v3, q) = self.velocities(y, mass_rate);

        // Vehicle::net_heaviness_kg: ρ(V_neutral − V_b), exactly zero at the neutral volume.
        let m0 =
            self.water_density_kg_m3 * (self.neutral_m3 - y[idx::V_B]) + self.extra_heaviness_kg;
        let hydro = if hydrodynamics {
            self.hydro.loads(v1, v3, q)
        } else {
            HydroLoads::default()
        };
        let f1 = -m0 * g * sin_t + hydro.force_x_n;
        let f3 = m0 * g * cos_t + hydro.force_z_n;
        let (r1, r3) = (self.r_p1(y[idx::R_M]), self.movable_z_m);
        let delta_v = y[idx::V_B] - self.neutral_m3;
        let torque = -self.movable_kg * g * (r1 * cos_t + r3 * sin_t)
            - self.offset_kg * g * (self.offset_x_m * cos_t + self.offset_z_m * sin_t)
            + self.bladder_x_m * self.water_density_kg_m3 * g * delta_v * cos_t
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
}

/// The vehicle with its commands: the right-hand side of the equations of motion in `f64`.
#[derive(Debug, Clone)]
pub struct Plant {
    vehicle: Vehicle,
    options: ModelOptions,
    // The numbers the equations read, computed once (this is the hot path).
    coefficients: Coefficients<f64>,
    hull_volume_m3: f64,
}

impl Plant {
    /// A plant with the actuators commanded to hold mid-stroke and neutral buoyancy.
    pub fn new(vehicle: Vehicle, options: ModelOptions) -> Self {
        let commands = Commands {
            mass_position_m: 0.5 * vehicle.movable.stroke_m,
            bladder_volume_m3: vehicle.bladder.neutral_m3,
        };
        Self {
            coefficients: Coefficients::new(&vehicle, commands),
            hull_volume_m3: vehicle.hull_volume_m3(),
            vehicle,
            options,
        }
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The model switches.
    pub fn options(&self) -> ModelOptions {
        self.options
    }

    /// The numbers the equations read: the vehicle's, derived once, and the commands in
    /// force (what a batch lane of this plant holds).
    pub fn coefficients(&self) -> &Coefficients<f64> {
        &self.coefficients
    }

    /// Add a heaviness the vehicle file does not know about (kg; positive sinks): water in
    /// the hull, a ballasting error, a fouled hull. For fault injection in SITL; 0 by default.
    /// It acts at CB like the rest of the displaced volume.
    pub fn set_extra_heaviness_kg(&mut self, kg: f64) {
        self.coefficients.extra_heaviness_kg = kg;
    }

    /// The commands in force.
    pub fn commands(&self) -> Commands {
        Commands {
            mass_position_m: self.coefficients.command_mass_m,
            bladder_volume_m3: self.coefficients.command_bladder_m3,
        }
    }

    /// Set the actuator commands (held until the next call).
    pub fn set_commands(&mut self, commands: Commands) {
        self.coefficients.command_mass_m = commands.mass_position_m;
        self.coefficients.command_bladder_m3 = commands.bladder_volume_m3;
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
        let (a, b, c, d, e) = self.coefficients.mass_matrix(y[idx::R_M]);
        y[idx::P1] = a * v1 + c * q;
        y[idx::P3] = b * v3 + d * q;
        y[idx::PI2] = c * v1 + d * v3 + e * q;
        y
    }

    /// The right-hand side ẏ = f(y) under the commands in force.
    ///
    /// The hot path of every integrator: [`Coefficients::evaluate`] inlined, so that the
    /// compiler drops the observation (half the stores and registers of a call) and the
    /// derivative keeps the same bits.
    #[inline]
    pub fn derivative(&self, y: &State) -> State {
        self.coefficients.evaluate(y, self.options.hydrodynamics).0
    }

    /// Derivative and observation together (the observation costs nothing extra).
    #[inline]
    pub fn evaluate(&self, y: &State) -> (State, Observation) {
        self.coefficients.evaluate(y, self.options.hydrodynamics)
    }

    /// Mechanical energy (J) of docs/model.md §2: kinetic energy of body, fluid and movable mass
    /// plus the potential of gravity and buoyancy. Conserved when the hydrodynamics are off and
    /// the actuators are still.
    pub fn energy(&self, y: &State) -> f64 {
        let v = &self.vehicle;
        let mv = &v.movable;
        let w = &v.offset_mass;
        let k = &self.coefficients;
        let (v1, v3, q) = k.velocities(y, k.mass_rate(y[idx::R_M]));
        let (a, b, c, d, e) = k.mass_matrix(y[idx::R_M]);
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
        kinetic - g * weight + rho * g * buoyancy - g * k.extra_heaviness_kg * z
    }
}
