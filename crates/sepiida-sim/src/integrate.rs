//! Integrators behind one trait, and event location.
//!
//! Two methods: fixed-step classical RK4 (the lockstep runner with the flight software, and
//! the benchmark) and adaptive Dormand–Prince 5(4) with error control (accurate runs and the
//! conservation checks). Both are written here rather than taken from an ODE crate because
//! the simulator steps them one step at a time between command changes (zero-order hold on
//! the actuators), re-takes steps of a chosen length to land on events, and must be
//! bit-for-bit deterministic; both are short and tested against known orders of accuracy.

use thiserror::Error;

/// A system of first-order ODEs ẏ = f(t, y) with a state of N numbers.
pub trait OdeSystem<const N: usize> {
    /// The derivative at (t, y).
    fn derivative(&self, t: f64, y: &[f64; N]) -> [f64; N];
}

/// An integrator failed to make progress.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IntegrationError {
    /// The adaptive step fell below its floor: the problem is stiff or singular there.
    #[error("step size {step_s:e} s fell below the minimum {min_s:e} s at t = {t_s} s")]
    StepTooSmall {
        /// Time reached (s).
        t_s: f64,
        /// Step that was refused (s).
        step_s: f64,
        /// Floor (s).
        min_s: f64,
    },
    /// The state became NaN or infinite.
    #[error("the state is no longer finite at t = {t_s} s")]
    NotFinite {
        /// Time reached (s).
        t_s: f64,
    },
}

/// One integration method.
pub trait Integrator<const N: usize> {
    /// Take one step from (t, y) without passing `t_limit`; returns the new time and state.
    fn step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64; N],
        t_limit: f64,
    ) -> Result<(f64, [f64; N]), IntegrationError>;

    /// A step of exactly `h` from (t, y) with no error control; used to land on an event
    /// inside a step that was already accepted, so its accuracy is that of the step.
    fn step_exact<S: OdeSystem<N>>(&self, sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N];
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        let mut acc = 0.0;
        for (c, k) in terms {
            acc += c * k[i];
        }
        out[i] += h * acc;
    }
    out
}

/// Classical fourth-order Runge–Kutta with a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Step (s).
    pub step_s: f64,
}

impl Rk4 {
    /// One RK4 step of length h.
    #[inline]
    pub fn advance<const N: usize, S: OdeSystem<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        h: f64,
    ) -> [f64; N] {
        let k1 = sys.derivative(t, y);
        Self::advance_with_first_stage(sys, t, y, &k1, h)
    }

    /// One RK4 step of length h from (t, y) whose first stage k1 = f(t, y) is already known
    /// (the run loop has it from the end of the previous step): three evaluations, not four,
    /// and the same arithmetic as [`Rk4::advance`], so the same bits.
    #[inline]
    pub fn advance_with_first_stage<const N: usize, S: OdeSystem<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> [f64; N] {
        let k2 = sys.derivative(t + 0.5 * h, &axpy(y, 0.5 * h, &[(1.0, k1)]));
        let k3 = sys.derivative(t + 0.5 * h, &axpy(y, 0.5 * h, &[(1.0, &k2)]));
        let k4 = sys.derivative(t + h, &axpy(y, h, &[(1.0, &k3)]));
        let mut out = *y;
        for i in 0..N {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }
}

impl<const N: usize> Integrator<N> for Rk4 {
    fn step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64; N],
        t_limit: f64,
    ) -> Result<(f64, [f64; N]), IntegrationError> {
        // Land exactly on t_limit when it is within a hair of a full step, so that sampling
        // at multiples of the step does not leave slivers of steps behind.
        let remaining = t_limit - t;
        let (h, t_new) = if remaining <= self.step_s * (1.0 + 1e-9) {
            (remaining, t_limit)
        } else {
            (self.step_s, t + self.step_s)
        };
        let y_new = Self::advance(sys, t, y, h);
        finite(t_new, y_new)
    }

    fn step_exact<S: OdeSystem<N>>(&self, sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
        Self::advance(sys, t, y, h)
    }
}

fn finite<const N: usize>(t: f64, y: [f64; N]) -> Result<(f64, [f64; N]), IntegrationError> {
    if y.iter().all(|v| v.is_finite()) {
        Ok((t, y))
    } else {
        Err(IntegrationError::NotFinite { t_s: t })
    }
}

/// Adaptive Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Solving
/// ODEs I, §II.5): fifth-order solution, embedded fourth-order error estimate, step-size
/// control on the mixed absolute/relative error norm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince54 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (in state units).
    pub atol: f64,
    /// Largest step (s).
    pub max_step_s: f64,
    /// Smallest step before giving up (s).
    pub min_step_s: f64,
    /// The step the controller proposes next (s).
    pub next_step_s: f64,
}

impl DormandPrince54 {
    /// Tolerances and a step ceiling; the first step is chosen small and grows.
    pub fn new(rtol: f64, atol: f64, max_step_s: f64) -> Self {
        Self {
            rtol,
            atol,
            max_step_s,
            min_step_s: 1e-12,
            next_step_s: (1e-3f64).min(max_step_s),
        }
    }

    // Butcher tableau.
    const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    const A21: f64 = 1.0 / 5.0;
    const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    // Fifth-order weights (also row 7 of A: the method is FSAL).
    const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    // Difference between the fifth- and fourth-order weights.
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];

    /// One trial step of length h: the fifth-order solution and the error-estimate vector.
    fn trial<const N: usize, S: OdeSystem<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        h: f64,
    ) -> ([f64; N], [f64; N]) {
        let c = Self::C;
        let k1 = sys.derivative(t, y);
        let k2 = sys.derivative(t + c[1] * h, &axpy(y, h, &[(Self::A21, &k1)]));
        let k3 = sys.derivative(
            t + c[2] * h,
            &axpy(y, h, &[(Self::A3[0], &k1), (Self::A3[1], &k2)]),
        );
        let k4 = sys.derivative(
            t + c[3] * h,
            &axpy(
                y,
                h,
                &[(Self::A4[0], &k1), (Self::A4[1], &k2), (Self::A4[2], &k3)],
            ),
        );
        let a5 = Self::A5;
        let k5 = sys.derivative(
            t + c[4] * h,
            &axpy(
                y,
                h,
                &[(a5[0], &k1), (a5[1], &k2), (a5[2], &k3), (a5[3], &k4)],
            ),
        );
        let a6 = Self::A6;
        let k6 = sys.derivative(
            t + c[5] * h,
            &axpy(
                y,
                h,
                &[
                    (a6[0], &k1),
                    (a6[1], &k2),
                    (a6[2], &k3),
                    (a6[3], &k4),
                    (a6[4], &k5),
                ],
            ),
        );
        let b = Self::B;
        let y5 = axpy(
            y,
            h,
            &[
                (b[0], &k1),
                (b[2], &k3),
                (b[3], &k4),
                (b[4], &k5),
                (b[5], &k6),
            ],
        );
        let k7 = sys.derivative(t + h, &y5);
        let e = Self::E;
        let mut err = [0.0; N];
        for i in 0..N {
            err[i] = h
                * (e[0] * k1[i]
                    + e[2] * k3[i]
                    + e[3] * k4[i]
                    + e[4] * k5[i]
                    + e[5] * k6[i]
                    + e[6] * k7[i]);
        }
        (y5, err)
    }
}

impl<const N: usize> Integrator<N> for DormandPrince54 {
    fn step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64; N],
        t_limit: f64,
    ) -> Result<(f64, [f64; N]), IntegrationError> {
        let mut h = self.next_step_s.min(self.max_step_s);
        loop {
            let remaining = t_limit - t;
            let landing = h >= remaining * (1.0 - 1e-12);
            let h_try = if landing { remaining } else { h };
            let (y5, err) = Self::trial(sys, t, y, h_try);
            let mut sum = 0.0;
            for i in 0..N {
                let scale = self.atol + self.rtol * y[i].abs().max(y5[i].abs());
                sum += (err[i] / scale).powi(2);
            }
            let norm = (sum / N as f64).sqrt();
            if !norm.is_finite() {
                h *= 0.2;
            } else if norm <= 1.0 {
                // Accepted: grow by at most 5×, as the classical controller does.
                let factor = if norm == 0.0 {
                    5.0
                } else {
                    (0.9 * norm.powf(-0.2)).clamp(0.2, 5.0)
                };
                // Grow from h, not from a landing step that was cut short only to land on
                // t_limit rather than because the error asked for it.
                self.next_step_s = (h * factor).min(self.max_step_s);
                let t_new = if landing { t_limit } else { t + h_try };
                return finite(t_new, y5);
            } else {
                h = h_try * (0.9 * norm.powf(-0.2)).clamp(0.2, 1.0);
            }
            if h < self.min_step_s {
                return Err(IntegrationError::StepTooSmall {
                    t_s: t,
                    step_s: h,
                    min_s: self.min_step_s,
                });
            }
        }
    }

    fn step_exact<S: OdeSystem<N>>(&self, sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
        Self::trial(sys, t, y, h).0
    }
}

/// Which way a watched quantity must cross zero to fire its event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// From negative to ≥ 0.
    Rising,
    /// From positive to ≤ 0.
    Falling,
}

/// A watched quantity g(t, y) whose zero crossing stops the integration.
pub trait StopCondition<const N: usize> {
    /// The quantity; the event fires where it crosses zero in [`StopCondition::crossing`]'s direction.
    fn value(&self, t: f64, y: &[f64; N]) -> f64;
    /// The direction that fires.
    fn crossing(&self) -> Crossing;
}

pub(crate) fn crossed(crossing: Crossing, before: f64, after: f64) -> bool {
    match crossing {
        Crossing::Rising => before < 0.0 && after >= 0.0,
        Crossing::Falling => before > 0.0 && after <= 0.0,
    }
}

/// Time resolution to which events are located (s).
pub const EVENT_TIME_TOLERANCE_S: f64 = 1e-9;

/// Integrate from (t, y) to `t_end`, stopping early at the first event that fires. Returns
/// the index of the event, if one fired; `t` and `y` are left at the stop. `on_step` sees every
/// accepted step as (t_before, t_after, y_after).
pub fn integrate<const N: usize, S, I>(
    sys: &S,
    integrator: &mut I,
    t: &mut f64,
    y: &mut [f64; N],
    t_end: f64,
    events: &[&dyn StopCondition<N>],
    mut on_step: impl FnMut(f64, f64, &[f64; N]),
) -> Result<Option<usize>, IntegrationError>
where
    S: OdeSystem<N>,
    I: Integrator<N>,
{
    let mut before: Vec<f64> = events.iter().map(|e| e.value(*t, y)).collect();
    while *t < t_end {
        let (t_new, y_new) = integrator.step(sys, *t, y, t_end)?;
        // The earliest event that fires inside this step wins.
        let mut first: Option<(usize, f64, [f64; N])> = None;
        for (i, ev) in events.iter().enumerate() {
            let after = ev.value(t_new, &y_new);
            if crossed(ev.crossing(), before[i], after) {
                let (te, ye) = locate(sys, integrator, *ev, *t, y, t_new - *t, before[i]);
                if first.as_ref().is_none_or(|f| te < f.1) {
                    first = Some((i, te, ye));
                }
            }
        }
        if let Some((i, te, ye)) = first {
            on_step(*t, te, &ye);
            *t = te;
            *y = ye;
            return Ok(Some(i));
        }
        on_step(*t, t_new, &y_new);
        *t = t_new;
        *y = y_new;
        for (b, ev) in before.iter_mut().zip(events) {
            *b = ev.value(*t, y);
        }
    }
    Ok(None)
}

/// Find the first crossing inside the accepted step [t0, t0 + h] by the Illinois variant of
/// regula falsi on the step length, re-taking the step from (t0, y0) for each trial.
pub(crate) fn locate<const N: usize, S: OdeSystem<N>, I: Integrator<N>>(
    sys: &S,
    integrator: &I,
    event: &dyn StopCondition<N>,
    t0: f64,
    y0: &[f64; N],
    h: f64,
    g0: f64,
) -> (f64, [f64; N]) {
    let (mut lo, mut hi) = (0.0, h);
    let mut y_hi = integrator.step_exact(sys, t0, y0, h);
    let (mut g_lo, mut g_hi) = (g0, event.value(t0 + h, &y_hi));
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= EVENT_TIME_TOLERANCE_S {
            break;
        }
        let mut mid = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        if !(mid > lo && mid < hi) {
            mid = 0.5 * (lo + hi);
        }
        let y_mid = integrator.step_exact(sys, t0, y0, mid);
        let g_mid = event.value(t0 + mid, &y_mid);
        if crossed(event.crossing(), g_lo, g_mid) {
            hi = mid;
            g_hi = g_mid;
            y_hi = y_mid;
            if side == -1 {
                g_lo *= 0.5;
            }
            side = -1;
        } else {
            lo = mid;
            g_lo = g_mid;
            if side == 1 {
                g_hi *= 0.5;
            }
            side = 1;
        }
    }
    // The state returned is on the far side of the crossing: the event has happened.
    (t0 + hi, y_hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator: y'' = −y, exact solution cos t.
    struct Oscillator;
    impl OdeSystem<2> for Oscillator {
        fn derivative(&self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
            [y[1], -y[0]]
        }
    }

    fn error_rk4(h: f64) -> f64 {
        let mut rk = Rk4 { step_s: h };
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        integrate(
            &Oscillator,
            &mut rk,
            &mut t,
            &mut y,
            10.0,
            &[],
            |_, _, _| {},
        )
        .unwrap();
        ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt()
    }

    #[test]
    fn rk4_is_fourth_order_on_the_oscillator() {
        let ratio = error_rk4(0.1) / error_rk4(0.05);
        assert!((ratio - 16.0).abs() < 0.25 * 16.0, "ratio {ratio}");
    }

    #[test]
    fn dopri_meets_its_tolerance() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut dp = DormandPrince54::new(tol, tol, 1.0);
            let (mut t, mut y) = (0.0, [1.0, 0.0]);
            integrate(
                &Oscillator,
                &mut dp,
                &mut t,
                &mut y,
                10.0,
                &[],
                |_, _, _| {},
            )
            .unwrap();
            assert_eq!(t, 10.0);
            let err = (y[0] - 10f64.cos()).abs();
            // Global error accumulates over ~10 s of steps: allow 100× the local tolerance.
            assert!(err < 100.0 * tol, "tol {tol}: err {err}");
        }
    }

    struct Zero(Crossing);
    impl StopCondition<2> for Zero {
        fn value(&self, _t: f64, y: &[f64; 2]) -> f64 {
            y[0]
        }
        fn crossing(&self) -> Crossing {
            self.0
        }
    }

    #[test]
    fn events_land_on_the_crossing_with_each_integrator() {
        // cos t falls through zero at π/2 and rises through it at 3π/2.
        let falling = Zero(Crossing::Falling);
        let rising = Zero(Crossing::Rising);
        let mut dp = DormandPrince54::new(1e-11, 1e-11, 0.5);
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        let hit = integrate(
            &Oscillator,
            &mut dp,
            &mut t,
            &mut y,
            10.0,
            &[&rising, &falling],
            |_, _, _| {},
        )
        .unwrap();
        assert_eq!(hit, Some(1));
        assert!((t - std::f64::consts::FRAC_PI_2).abs() < 1e-8, "{t}");
        let hit = integrate(
            &Oscillator,
            &mut dp,
            &mut t,
            &mut y,
            10.0,
            &[&rising],
            |_, _, _| {},
        )
        .unwrap();
        assert_eq!(hit, Some(0));
        assert!((t - 1.5 * std::f64::consts::PI).abs() < 1e-8, "{t}");

        let mut rk = Rk4 { step_s: 0.01 };
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        integrate(
            &Oscillator,
            &mut rk,
            &mut t,
            &mut y,
            10.0,
            &[&falling],
            |_, _, _| {},
        )
        .unwrap();
        assert!((t - std::f64::consts::FRAC_PI_2).abs() < 1e-8, "{t}");
    }

    #[test]
    fn no_event_runs_to_the_end_exactly() {
        let mut rk = Rk4 { step_s: 0.03 };
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        let mut steps = 0;
        assert_eq!(
            integrate(&Oscillator, &mut rk, &mut t, &mut y, 1.0, &[], |_, _, _| {
                steps += 1
            })
            .unwrap(),
            None
        );
        assert_eq!(t, 1.0);
        assert_eq!(steps, 34);
    }
}
