//! Many members of one scenario stepped together, structure of arrays.
//!
//! [`run_batch`] runs [`LANES`] simulations at once: every state variable, every vehicle
//! constant and every command is a vector of one value per member ([`wide::f64x4`]), and
//! one evaluation of the right-hand side evaluates all members. The right-hand side is the
//! model's own, [`sepiida_model::Coefficients::evaluate`], written once and generic over
//! the number type: here it runs in `Lanes`, with the coefficients each member's
//! [`sepiida_model::Plant`] holds. The step is the same RK4 loop as
//! [`Simulation::run_streaming`] (four evaluations a step, t = t₀ + n·h within a segment),
//! term for term in the same order.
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
//!
//! Behind the `batch` feature, with the `wide` dependency: the onboard program, which never
//! runs a sweep, does not compile it.

use sepiida_model::{Coefficients, Real, STATE_LEN, State};
use wide::{CmpEq, CmpGe, CmpGt, CmpLt, CmpNe, f64x4};

use crate::integrate::IntegrationError;
use crate::run::{Sample, Simulation, Stats, StopReason, Summary, segment_step, segment_steps};
use crate::scenario::{IntegratorChoice, Scenario};

/// Members stepped together.
pub const LANES: usize = 4;

/// One value per member: `wide`'s vector as the model's number type.
///
/// A newtype because of the orphan rule: neither [`Real`] nor `f64x4` is this crate's, and
/// [`Real`] is implemented here, beside the one integrator that needs it, so that
/// `sepiida-model` depends on no SIMD crate (docs/decisions.md). Each operation is `wide`'s,
/// lane by lane; the comparisons give `wide`'s all-ones lane masks.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(transparent)]
struct Lanes(f64x4);

macro_rules! lanewise {
    ($($op:ident $f:ident),*) => {$(
        impl std::ops::$op for Lanes {
            type Output = Self;
            #[inline(always)]
            fn $f(self, other: Self) -> Self {
                Self(std::ops::$op::$f(self.0, other.0))
            }
        }
    )*};
}
lanewise!(Add add, Sub sub, Mul mul, Div div);

impl std::ops::Neg for Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(-self.0)
    }
}

impl Real for Lanes {
    type Mask = f64x4;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self(f64x4::splat(x))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(self.0.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(self.0.abs())
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        Self(self.0.atan2(x.0))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (Self(s), Self(c))
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        Self(other.0.cmp_lt(self.0).blend(other.0, self.0))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Self(self.0.cmp_gt(other.0).blend(self.0, other.0))
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let x = self.0.cmp_lt(lo.0).blend(lo.0, self.0);
        Self(x.cmp_gt(hi.0).blend(hi.0, x))
    }
    #[inline(always)]
    fn eq_mask(self, other: Self) -> f64x4 {
        self.0.cmp_eq(other.0)
    }
    #[inline(always)]
    fn ne_mask(self, other: Self) -> f64x4 {
        self.0.cmp_ne(other.0)
    }
    #[inline(always)]
    fn lt_mask(self, other: Self) -> f64x4 {
        self.0.cmp_lt(other.0)
    }
    #[inline(always)]
    fn ge_mask(self, other: Self) -> f64x4 {
        self.0.cmp_ge(other.0)
    }
    #[inline(always)]
    fn select(mask: f64x4, if_true: Self, if_false: Self) -> Self {
        Self(mask.blend(if_true.0, if_false.0))
    }
}

type V = Lanes;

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
        && sim.plant.options().hydrodynamics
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

/// The members' coefficients (vehicle numbers and commands in force), one member per lane;
/// the lanes past the members repeat member 0.
fn coefficients(sims: &[&mut Simulation]) -> Coefficients<V> {
    let members = std::array::from_fn(|l| sims.get(l).unwrap_or(&sims[0]).plant.coefficients());
    Coefficients::lanes(members, |a| Lanes(f64x4::from(a)))
}

/// ẏ = f(y) for every lane, with the envelope flags (outside α_max, drag clamped) as lane
/// masks.
#[inline(always)]
fn evaluate(c: &Coefficients<V>, y: &[V; STATE_LEN]) -> ([V; STATE_LEN], f64x4, f64x4) {
    let (dy, obs) = c.evaluate(y, true);
    (dy, obs.hydro.outside_envelope, obs.hydro.drag_clamped)
}

/// One RK4 step from (y, k1 = f(y)): Rk4::advance_with_first_stage's arithmetic.
#[inline(always)]
fn rk4(c: &Coefficients<V>, y: &[V; STATE_LEN], k1: &[V; STATE_LEN], h: f64) -> [V; STATE_LEN] {
    let stage = |k: &[V; STATE_LEN], s: f64| {
        let s = V::splat(s);
        let mut out = *y;
        for i in 0..STATE_LEN {
            // axpy's `0.0 + 1.0 · k`, kept for its signed zeros.
            out[i] = out[i] + s * (V::splat(0.0) + V::splat(1.0) * k[i]);
        }
        out
    };
    let k2 = evaluate(c, &stage(k1, 0.5 * h)).0;
    let k3 = evaluate(c, &stage(&k2, 0.5 * h)).0;
    let k4 = evaluate(c, &stage(&k3, h)).0;
    let (w, two) = (V::splat(h / 6.0), V::splat(2.0));
    let mut out = *y;
    for i in 0..STATE_LEN {
        out[i] = out[i] + w * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
    }
    out
}

fn lane(y: &[V; STATE_LEN], l: usize) -> State {
    std::array::from_fn(|i| y[i].0.to_array()[l])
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
    let mut lanes = coefficients(sims);
    let starts: Vec<State> = sims.iter().map(|s| s.initial_state()).collect();
    let mut y: [V; STATE_LEN] = std::array::from_fn(|i| {
        Lanes(f64x4::from(std::array::from_fn(|l| {
            starts[l.min(n - 1)][i]
        })))
    });
    let mut t = 0.0;
    let mut next_change = 1;
    let mut k1 = evaluate(&lanes, &y).0;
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
                let y_new = rk4(&lanes, &y, &k1, h);
                let finite = y_new
                    .iter()
                    .fold(f64x4::splat(f64::from_bits(u64::MAX)), |acc, v| {
                        acc & v.0.is_finite()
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
                let (k, outside, clamped) = evaluate(&lanes, &y_new);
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
                lanes = coefficients(sims);
                next_change += 1;
                k1 = evaluate(&lanes, &y).0;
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

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_model::{
        Commands, ModelOptions, PAPER_VEHICLE_TOML, Plant, ROGUE_VEHICLE_TOML, Vehicle,
    };

    /// Four plants that between them take both sides of the right-hand side's branches: at
    /// rest and moving, inside the envelope and outside it, the servo inside its rate limit
    /// and at it, heading for an end stop short of the command; the pump at its flow limit,
    /// an extra heaviness, another vehicle.
    fn members() -> [(Plant, State); LANES] {
        let paper = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        let rogue = Vehicle::from_toml_str(ROGUE_VEHICLE_TOML).unwrap();
        let plant = |v: &Vehicle, mass: f64, bladder: f64| {
            let mut p = Plant::new(v.clone(), ModelOptions::default());
            p.set_commands(Commands {
                mass_position_m: mass * v.movable.stroke_m,
                bladder_volume_m3: v.bladder.neutral_m3 + bladder,
            });
            p
        };
        let at_rest = plant(&paper, 0.5, 0.0);
        let y_rest = at_rest.state_at_rest(
            3.0,
            0.1,
            0.5 * paper.movable.stroke_m,
            paper.bladder.neutral_m3,
        );
        let mut short_stop = paper.clone();
        short_stop.movable.end_stop_m = 0.08;
        let mut heavy = plant(&short_stop, 1.0, -200e-6);
        heavy.set_extra_heaviness_kg(0.03);
        let y_heavy = heavy.state_with_velocity(
            heavy.state_at_rest(8.0, -0.5, 0.079, paper.bladder.neutral_m3 + 50e-6),
            0.3,
            0.05,
            -0.02,
        );
        let climbing = plant(&paper, 0.2, 100e-6);
        let y_climbing = climbing.state_with_velocity(
            climbing.state_at_rest(20.0, 0.6, 0.07, paper.bladder.neutral_m3),
            0.25,
            -0.12,
            0.1,
        );
        let other = plant(&rogue, 0.51, 30e-6);
        let y_other = other.state_with_velocity(
            other.state_at_rest(
                50.0,
                -0.3,
                0.5 * rogue.movable.stroke_m,
                rogue.bladder.neutral_m3,
            ),
            0.1,
            0.4,
            0.0,
        );
        [
            (at_rest, y_rest),
            (heavy, y_heavy),
            (climbing, y_climbing),
            (other, y_other),
        ]
    }

    #[test]
    fn each_lane_evaluates_its_members_plant() {
        let members = members();
        let lanes =
            Coefficients::lanes(std::array::from_fn(|l| members[l].0.coefficients()), |a| {
                Lanes(f64x4::from(a))
            });
        let y: [V; STATE_LEN] =
            std::array::from_fn(|i| Lanes(f64x4::from(std::array::from_fn(|l| members[l].1[i]))));
        let (dy, obs) = lanes.evaluate(&y, true);
        let at = |x: V, l: usize| x.0.to_array()[l];
        let flag = |m: f64x4, l: usize| m.move_mask() & (1 << l) != 0;
        for (l, (plant, y)) in members.iter().enumerate() {
            let (dy_s, obs_s) = plant.evaluate(y);
            // Without atan2 and sin_cos in their way, the velocities, the servo and pump
            // rates and the heaviness are the same bits.
            let exact = [
                (obs.v1, obs_s.v1),
                (obs.v3, obs_s.v3),
                (obs.q, obs_s.q),
                (obs.mass_rate_m_s, obs_s.mass_rate_m_s),
                (obs.bladder_rate_m3_s, obs_s.bladder_rate_m3_s),
                (obs.net_heaviness_kg, obs_s.net_heaviness_kg),
                (obs.hydro.speed_m_s, obs_s.hydro.speed_m_s),
            ];
            for (k, (v, s)) in exact.into_iter().enumerate() {
                assert_eq!(at(v, l).to_bits(), s.to_bits(), "lane {l}, quantity {k}");
            }
            // The rest through wide's atan2 and sin_cos: the last bit or two.
            for i in 0..STATE_LEN {
                let d = (at(dy[i], l) - dy_s[i]).abs();
                assert!(
                    d <= 1e-14 * (1.0 + dy_s[i].abs()),
                    "lane {l}: ẏ[{i}] {} vs {}",
                    at(dy[i], l),
                    dy_s[i]
                );
            }
            let d_moment = (at(obs.hydro.moment_nm, l) - obs_s.hydro.moment_nm).abs();
            assert!(
                d_moment <= 1e-14 * (1.0 + obs_s.hydro.moment_nm.abs()),
                "lane {l}: moment"
            );
            assert_eq!(
                flag(obs.hydro.outside_envelope, l),
                obs_s.hydro.outside_envelope
            );
            assert_eq!(flag(obs.hydro.drag_clamped, l), obs_s.hydro.drag_clamped);
        }
        // The members really take different sides: at rest and moving, the servo short of
        // its limit (member 1: short of it only because it heads for the end stop, not the
        // command) and at it.
        let obs: Vec<_> = members.iter().map(|(p, y)| p.evaluate(y).1).collect();
        assert_eq!(obs[0].hydro.speed_m_s, 0.0);
        assert!(obs[1..].iter().all(|o| o.hydro.speed_m_s > 0.1));
        assert!(!obs[1].hydro.outside_envelope && obs[3].hydro.outside_envelope);
        let limit = members[1].0.vehicle().movable.max_speed_m_s;
        assert!(obs[1].mass_rate_m_s > 0.0 && obs[1].mass_rate_m_s < limit);
        assert_eq!(obs[2].mass_rate_m_s, -limit);
        assert!(obs[3].mass_rate_m_s.abs() < limit && obs[3].mass_rate_m_s != 0.0);
    }
}
