//! Many members of one scenario stepped together, structure of arrays.
//!
//! [`run_batch`] runs [`LANES`] simulations at once: every state variable, every vehicle
//! constant and every command is a vector of one value per member ([`wide::f64x4`]), and
//! one evaluation of the right-hand side evaluates all members. It is the documented model
//! of [`sepiida_model::Plant`] (all 8 states, the servos, the envelope flags), the same
//! RK4 loop as [`Simulation::run_streaming`] (four evaluations a step, t = t₀ + n·h within a
//! segment), term for term in the same order.
//!
//! Not the same bits: `atan2` and `sin_cos` are `wide`'s vector polynomials, not the C
//! library's scalar functions, and differ from them in the last bit or two. That is where
//! the speed is (the two calls are 40 % of a scalar evaluation); the difference it makes to
//! a run is bounded in the tests (`batch_matches_scalar`). Everything else (+, −, ×, ÷, √)
//! is IEEE arithmetic, lane by lane, so a member's result does not depend on which members
//! share its batch, nor on the machine's vector width.
//!
//! Members that cannot share a batch (another integrator, other times or durations than the
//! reference scenario, stop events, model switches) run one at a time through
//! [`Simulation::run_streaming`]; [`can_batch`] says which. A member whose state stops being finite leaves its lane
//! masked: its error is kept, its samples stop, the other lanes go on.

use sepiida_model::{STATE_LEN, State, idx};
use wide::{CmpEq, CmpGe, CmpGt, CmpLt, CmpNe, f64x4};

use crate::integrate::IntegrationError;
use crate::run::{Sample, Simulation, Stats, StopReason, Summary, segment_step, segment_steps};
use crate::scenario::{IntegratorChoice, Scenario};

/// Members stepped together.
pub const LANES: usize = 4;

type V = f64x4;

/// Whether a member can share batches with the others of `reference`'s timing: fixed-step
/// RK4 with the reference's step, its duration, sample interval and command times, no stop
/// events, hydrodynamics on. A property of the member alone, so that which members are
/// batched never depends on which others run beside it (a shard, a thread's share).
pub fn can_batch(sim: &Simulation, reference: &Scenario) -> bool {
    let (a, b) = (reference, &sim.scenario);
    let IntegratorChoice::Rk4(rk) = a.integrator else {
        return false;
    };
    matches!(b.integrator, IntegratorChoice::Rk4(r) if r.step_s == rk.step_s)
        && sim.options.hydrodynamics
        && !b.stop_at_surface
        && b.stop_at_depth_m.is_none()
        && b.duration_s == a.duration_s
        && b.sample_interval_s == a.sample_interval_s
        && b.schedule.len() == a.schedule.len()
        && b.schedule
            .iter()
            .zip(&a.schedule)
            .all(|(x, y)| x.t_s == y.t_s)
}

/// Run every simulation to its end: those that [`can_batch`] with `reference`, [`LANES`] at
/// a time in their order; the others one at a time through [`Simulation::run_streaming`].
/// `on_sample(i, sample)` gets member i's samples, each member's in time order (the
/// members' samples interleave). Returns each member's summary or error, in order.
pub fn run_batch(
    sims: &mut [Simulation],
    reference: &Scenario,
    mut on_sample: impl FnMut(usize, &Sample),
) -> Vec<Result<Summary, IntegrationError>> {
    let mut out: Vec<Option<Result<Summary, IntegrationError>>> =
        (0..sims.len()).map(|_| None).collect();
    let mut batched: Vec<(usize, &mut Simulation)> = Vec::new();
    for (i, s) in sims.iter_mut().enumerate() {
        if can_batch(s, reference) {
            batched.push((i, s));
        } else {
            out[i] = Some(s.run_streaming(|_| {}, |x| on_sample(i, x)));
        }
    }
    for group in batched.chunks_mut(LANES) {
        let index: Vec<usize> = group.iter().map(|g| g.0).collect();
        let mut members: Vec<&mut Simulation> = group.iter_mut().map(|g| &mut *g.1).collect();
        let results = run_group(&mut members, |l, s| on_sample(index[l], s));
        for (i, r) in index.into_iter().zip(results) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every member ran"))
        .collect()
}

/// Per-lane constants of the model (a vehicle's numbers and its commands).
struct Lanes {
    g: V,
    m: V,
    r3: V,
    half_stroke: V,
    end_stop: V,
    mass_tau: V,
    mass_vmax: V,
    neutral: V,
    bladder_tau: V,
    bladder_qmax: V,
    rho: V,
    w_m: V,
    w_x: V,
    w_z: V,
    bladder_x: V,
    inv_a: V,
    inv_b: V,
    j2: V,
    k_d0: V,
    k_d: V,
    k_l0: V,
    k_alpha: V,
    k_m0: V,
    k_m: V,
    k_q: V,
    k_omega1: V,
    k_omega2: V,
    alpha_max: V,
    envelope_speed: V,
    cmd_mass: V,
    cmd_bladder: V,
}

/// One lane's value of each, for lanes 0..n; the missing lanes repeat lane 0.
fn gather(sims: &[&mut Simulation], f: impl Fn(&Simulation) -> f64) -> V {
    let mut a = [f(sims[0]); LANES];
    for (x, s) in a.iter_mut().zip(sims) {
        *x = f(s);
    }
    V::from(a)
}

impl Lanes {
    fn new(sims: &[&mut Simulation]) -> Self {
        let v = |f: fn(&sepiida_model::Vehicle) -> f64| gather(sims, |s| f(s.plant.vehicle()));
        Lanes {
            g: v(|v| v.gravity_m_s2),
            m: v(|v| v.movable.mass_kg),
            r3: v(|v| v.movable.z_offset_m),
            half_stroke: v(|v| 0.5 * v.movable.stroke_m),
            end_stop: v(|v| v.movable.end_stop_m),
            mass_tau: v(|v| v.movable.time_constant_s),
            mass_vmax: v(|v| v.movable.max_speed_m_s),
            neutral: v(|v| v.bladder.neutral_m3),
            bladder_tau: v(|v| v.bladder.time_constant_s),
            bladder_qmax: v(|v| v.bladder.max_flow_m3_s),
            rho: v(|v| v.water_density_kg_m3),
            w_m: v(|v| v.offset_mass.mass_kg),
            w_x: v(|v| v.offset_mass.x_m),
            w_z: v(|v| v.offset_mass.z_m),
            bladder_x: v(|v| v.bladder.x_offset_m),
            // As Plant::new computes them.
            inv_a: v(|v| {
                let m_rigid = v.hull_mass_kg() + v.movable.mass_kg + v.offset_mass.mass_kg;
                1.0 / (m_rigid + v.added_mass_surge_kg)
            }),
            inv_b: v(|v| {
                let m_rigid = v.hull_mass_kg() + v.movable.mass_kg + v.offset_mass.mass_kg;
                1.0 / (m_rigid + v.added_mass_heave_kg)
            }),
            j2: v(|v| {
                let w = v.offset_mass;
                v.hull_inertia_kg_m2
                    + v.added_inertia_pitch_kg_m2
                    + w.mass_kg * (w.x_m * w.x_m + w.z_m * w.z_m)
            }),
            k_d0: v(|v| v.hydro.k_d0),
            k_d: v(|v| v.hydro.k_d),
            k_l0: v(|v| v.hydro.k_l0),
            k_alpha: v(|v| v.hydro.k_alpha),
            k_m0: v(|v| v.hydro.k_m0),
            k_m: v(|v| v.hydro.k_m),
            k_q: v(|v| v.hydro.k_q),
            k_omega1: v(|v| v.hydro.k_omega1),
            k_omega2: v(|v| v.hydro.k_omega2),
            alpha_max: v(|v| v.hydro.alpha_max_rad),
            envelope_speed: v(|v| v.hydro.envelope_min_speed_m_s),
            cmd_mass: gather(sims, |s| s.plant.commands().mass_position_m),
            cmd_bladder: gather(sims, |s| s.plant.commands().bladder_volume_m3),
        }
    }

    /// ẏ = f(y) for every lane, with the envelope flags (outside α_max, drag clamped) as
    /// lane masks. Plant::evaluate's arithmetic in its order.
    #[inline(always)]
    fn evaluate(&self, y: &[V; STATE_LEN]) -> ([V; STATE_LEN], V, V) {
        let zero = V::splat(0.0);
        let g = self.g;
        let (sin_t, cos_t) = y[idx::THETA].sin_cos();
        // Servo rates: first-order, rate-limited (std's clamp: below → lo, above → hi).
        let clamp = |x: V, lo: V, hi: V| {
            let x = x.cmp_lt(lo).blend(lo, x);
            x.cmp_gt(hi).blend(hi, x)
        };
        let target = self
            .end_stop
            .cmp_lt(self.cmd_mass)
            .blend(self.end_stop, self.cmd_mass);
        let mass_rate = clamp(
            (target - y[idx::R_M]) / self.mass_tau,
            -self.mass_vmax,
            self.mass_vmax,
        );
        let bladder_rate = clamp(
            (self.cmd_bladder - y[idx::V_B]) / self.bladder_tau,
            -self.bladder_qmax,
            self.bladder_qmax,
        );
        // Velocities from the momenta (Schur complement on q).
        let (m, r3) = (self.m, self.r3);
        let r1 = y[idx::R_M] - self.half_stroke;
        let c = m * r3 + self.w_m * self.w_z;
        let d = -(m * r1 + self.w_m * self.w_x);
        let e = self.j2 + m * (r1 * r1 + r3 * r3);
        let h1 = y[idx::P1] - m * mass_rate;
        let h3 = y[idx::P3];
        let h2 = y[idx::PI2] - m * r3 * mass_rate;
        let (inv_a, inv_b) = (self.inv_a, self.inv_b);
        let q = (h2 - c * h1 * inv_a - d * h3 * inv_b) / (e - c * c * inv_a - d * d * inv_b);
        let v1 = (h1 - c * q) * inv_a;
        let v3 = (h3 - d * q) * inv_b;

        // Net heaviness (+ 0.0: the plant's extra heaviness, 0 in a scenario).
        let m0 = self.rho * (self.neutral - y[idx::V_B]) + zero;

        // Hydrodynamic loads, with the zero-speed case as a lane mask.
        let v_sq = v1 * v1 + v3 * v3;
        let damping = self.k_omega1 * q + self.k_omega2 * q * q.abs();
        let at_rest = v_sq.cmp_eq(zero);
        let speed = v_sq.sqrt();
        let alpha = v3.atan2(v1);
        let (sin_a, cos_a) = (v3 / speed, v1 / speed);
        let alpha_fit = clamp(alpha, -self.alpha_max, self.alpha_max);
        let drag_poly = self.k_d0 + self.k_d * alpha * alpha;
        // f64::max(drag_poly, 0): 0 also where the polynomial is NaN.
        let drag = drag_poly.cmp_gt(zero).blend(drag_poly, zero) * v_sq;
        let lift = (self.k_l0 + self.k_alpha * alpha_fit) * v_sq;
        let moment = (self.k_m0 + self.k_m * alpha_fit) * v_sq + self.k_q * q * v_sq + damping;
        let force_x = at_rest.blend(zero, -drag * cos_a + lift * sin_a);
        let force_z = at_rest.blend(zero, -drag * sin_a - lift * cos_a);
        let moment = at_rest.blend(damping, moment);
        let fast = speed.cmp_ge(self.envelope_speed) & !at_rest;
        let outside = alpha.cmp_ne(alpha_fit) & fast;
        let clamped = drag_poly.cmp_lt(zero) & fast;

        let f1 = -m0 * g * sin_t + force_x;
        let f3 = m0 * g * cos_t + force_z;
        let delta_v = y[idx::V_B] - self.neutral;
        let torque = -m * g * (r1 * cos_t + r3 * sin_t)
            - self.w_m * g * (self.w_x * cos_t + self.w_z * sin_t)
            + self.bladder_x * self.rho * g * delta_v * cos_t
            + moment;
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
        (dy, outside, clamped)
    }

    /// One RK4 step from (y, k1 = f(y)): Rk4::advance_with_first_stage's arithmetic.
    #[inline(always)]
    fn rk4(&self, y: &[V; STATE_LEN], k1: &[V; STATE_LEN], h: f64) -> [V; STATE_LEN] {
        let stage = |k: &[V; STATE_LEN], c: f64| {
            let c = V::splat(c);
            let mut out = *y;
            for i in 0..STATE_LEN {
                // axpy's `0.0 + 1.0 · k`, kept for its signed zeros.
                out[i] += c * (V::splat(0.0) + V::splat(1.0) * k[i]);
            }
            out
        };
        let k2 = self.evaluate(&stage(k1, 0.5 * h)).0;
        let k3 = self.evaluate(&stage(&k2, 0.5 * h)).0;
        let k4 = self.evaluate(&stage(&k3, h)).0;
        let (w, two) = (V::splat(h / 6.0), V::splat(2.0));
        let mut out = *y;
        for i in 0..STATE_LEN {
            out[i] += w * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
        }
        out
    }
}

fn lane(y: &[V; STATE_LEN], l: usize) -> State {
    std::array::from_fn(|i| y[i].to_array()[l])
}

/// Up to [`LANES`] batchable members together: Simulation::run_rk4 without the events.
fn run_group(
    sims: &mut [&mut Simulation],
    mut on_sample: impl FnMut(usize, &Sample),
) -> Vec<Result<Summary, IntegrationError>> {
    let n = sims.len();
    let sc = sims[0].scenario.clone();
    let IntegratorChoice::Rk4(rk) = sc.integrator else {
        unreachable!("batchable checked the integrator")
    };
    let step_s = rk.step_s;
    for s in sims.iter_mut() {
        let c = s.scenario.schedule[0].commands;
        s.plant.set_commands(c);
    }
    let mut lanes = Lanes::new(sims);
    let starts: Vec<State> = sims.iter().map(|s| s.initial_state()).collect();
    let mut y: [V; STATE_LEN] =
        std::array::from_fn(|i| V::from(std::array::from_fn(|l| starts[l.min(n - 1)][i])));
    let mut t = 0.0;
    let mut next_change = 1;
    let mut k1 = lanes.evaluate(&y).0;
    let mut stats: Vec<Stats> = sims
        .iter()
        .zip(&starts)
        .map(|(s, y0)| Stats::new(s.sample(t, y0)))
        .collect();
    for (l, st) in stats.iter().enumerate() {
        on_sample(l, &st.last);
    }
    let mut error: Vec<Option<IntegrationError>> = (0..n).map(|_| None).collect();
    // Lanes still running, as a bit mask (bit l: lane l).
    let all = (1 << n) - 1;
    let mut running: i32 = all;
    let n_samples = (sc.duration_s / sc.sample_interval_s - 1e-9).ceil() as usize;

    'samples: for k in 1..=n_samples {
        let t_sample = (k as f64 * sc.sample_interval_s).min(sc.duration_s);
        while t < t_sample {
            let change_at = sc.schedule.get(next_change).map(|c| c.t_s);
            let seg_end = change_at.map_or(t_sample, |c| c.min(t_sample));
            let seg_start = t;
            let (steps, whole) = segment_steps(seg_start, seg_end, step_s);
            for j in 1..=steps {
                let (h, t_new) = segment_step(j, steps, whole, seg_start, seg_end, t, step_s);
                let y_new = lanes.rk4(&y, &k1, h);
                let finite = y_new
                    .iter()
                    .fold(V::splat(f64::from_bits(u64::MAX)), |acc, v| {
                        acc & v.is_finite()
                    })
                    .move_mask();
                let failed = running & !finite;
                if failed != 0 {
                    for (l, e) in error.iter_mut().enumerate() {
                        if failed & (1 << l) != 0 {
                            *e = Some(IntegrationError::NotFinite { t_s: t_new });
                        }
                    }
                    running &= finite;
                    if running == 0 {
                        break 'samples;
                    }
                }
                let (k, outside, clamped) = lanes.evaluate(&y_new);
                let (outside, clamped) = (outside.move_mask(), clamped.move_mask());
                for (l, st) in stats.iter_mut().enumerate() {
                    if running & (1 << l) != 0 {
                        st.count_flags(h, outside & (1 << l) != 0, clamped & (1 << l) != 0);
                    }
                }
                k1 = k;
                t = t_new;
                y = y_new;
            }
            if change_at.is_some_and(|c| t >= c) {
                for s in sims.iter_mut() {
                    let c = s.scenario.schedule[next_change].commands;
                    s.plant.set_commands(c);
                }
                lanes.cmd_mass = gather(sims, |s| s.plant.commands().mass_position_m);
                lanes.cmd_bladder = gather(sims, |s| s.plant.commands().bladder_volume_m3);
                next_change += 1;
                k1 = lanes.evaluate(&y).0;
            }
        }
        for (l, (s, st)) in sims.iter().zip(&mut stats).enumerate() {
            if running & (1 << l) != 0 {
                st.take(s.sample(t, &lane(&y, l)));
                on_sample(l, &st.last);
            }
        }
    }
    stats
        .iter()
        .zip(error)
        .map(|(st, e)| match e {
            Some(e) => Err(e),
            None => Ok(st.summary(t, StopReason::EndOfScenario)),
        })
        .collect()
}
