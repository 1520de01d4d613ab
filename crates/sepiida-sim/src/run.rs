//! The run loop: a scenario on a vehicle, sampled for output, with a summary.

use crate::integrate::{
    Crossing, IntegrationError, Integrator, OdeSystem, Rk4, StopCondition, crossed, integrate,
    locate,
};
use crate::scenario::{IntegratorChoice, Scenario};
use sepiida_model::{ModelOptions, Observation, Plant, STATE_LEN, State, Vehicle, idx};

impl OdeSystem<STATE_LEN> for Plant {
    #[inline]
    fn derivative(&self, _t: f64, y: &State) -> State {
        // The commands are held constant over each call of `integrate` (zero-order hold), so
        // the plant does not depend on t explicitly.
        Plant::derivative(self, y)
    }
}

impl<const N: usize> Integrator<N> for IntegratorChoice {
    fn step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &[f64; N],
        t_limit: f64,
    ) -> Result<(f64, [f64; N]), IntegrationError> {
        match self {
            IntegratorChoice::Rk4(i) => Integrator::<N>::step(i, sys, t, y, t_limit),
            IntegratorChoice::DormandPrince(i) => Integrator::<N>::step(i, sys, t, y, t_limit),
        }
    }
    fn step_exact<S: OdeSystem<N>>(&self, sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
        match self {
            IntegratorChoice::Rk4(i) => Integrator::<N>::step_exact(i, sys, t, y, h),
            IntegratorChoice::DormandPrince(i) => Integrator::<N>::step_exact(i, sys, t, y, h),
        }
    }
}

/// Fires when the vehicle reaches the surface going up.
pub struct Surfaced;
impl StopCondition<STATE_LEN> for Surfaced {
    fn value(&self, _t: f64, y: &State) -> f64 {
        y[idx::Z]
    }
    fn crossing(&self) -> Crossing {
        Crossing::Falling
    }
}

/// Fires when the vehicle reaches a depth going down.
pub struct DepthReached(pub f64);
impl StopCondition<STATE_LEN> for DepthReached {
    fn value(&self, _t: f64, y: &State) -> f64 {
        y[idx::Z] - self.0
    }
    fn crossing(&self) -> Crossing {
        Crossing::Rising
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// The scenario's duration elapsed.
    EndOfScenario,
    /// The vehicle reached the surface.
    Surfaced,
    /// The vehicle reached the stop depth (m).
    DepthReached(f64),
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::EndOfScenario => write!(f, "end of scenario"),
            StopReason::Surfaced => write!(f, "surfaced"),
            StopReason::DepthReached(d) => write!(f, "reached {d} m depth"),
        }
    }
}

/// One output sample, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t_s: f64,
    /// The full state.
    pub state: State,
    /// Body velocity v1 (m/s).
    pub v1: f64,
    /// Body velocity v3 (m/s).
    pub v3: f64,
    /// Pitch rate (rad/s).
    pub q: f64,
    /// Speed through the water (m/s).
    pub speed_m_s: f64,
    /// Angle of attack (rad).
    pub alpha_rad: f64,
    /// Glide-path angle (rad).
    pub glide_path_rad: f64,
    /// Net heaviness (kg).
    pub net_heaviness_kg: f64,
    /// Commanded stroke position (m).
    pub mass_command_m: f64,
    /// Commanded bladder volume (m³).
    pub bladder_command_m3: f64,
    /// Vertical speed ż (m/s, positive down).
    pub z_dot: f64,
}

/// What a run did, in a few numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Time reached (s).
    pub duration_s: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// The last sample.
    pub last: Sample,
    /// Lowest pitch (rad).
    pub pitch_min_rad: f64,
    /// Highest pitch (rad).
    pub pitch_max_rad: f64,
    /// Time with |α| beyond α_max at speed (s), counted at integration-step resolution.
    pub time_outside_envelope_s: f64,
    /// Time with the drag polynomial held at zero (s).
    pub time_drag_clamped_s: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// Shallowest depth of the run (m, at sample resolution); negative: above the surface.
    pub shallowest_depth_m: f64,
    /// The first sample above the surface (z < −1 µm), if any (s). The open-loop model has no
    /// free surface: it treats the water as unbounded, so a scenario without
    /// `stop.surfaced` flies on through z = 0 as if still submerged. Reported, not hidden.
    pub first_above_surface_s: Option<f64>,
}

/// A finished run: samples and summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Samples every `sample_interval_s`, plus the stop.
    pub samples: Vec<Sample>,
    /// The summary.
    pub summary: Summary,
}

/// A scenario bound to a vehicle, ready to run.
pub struct Simulation {
    pub(crate) plant: Plant,
    pub(crate) scenario: Scenario,
}

impl Simulation {
    /// Bind a validated scenario to its vehicle.
    pub fn new(vehicle: Vehicle, scenario: Scenario) -> Self {
        Self::with_options(vehicle, scenario, ModelOptions::default())
    }

    /// As [`Simulation::new`], with model switches (for physics checks).
    pub fn with_options(vehicle: Vehicle, scenario: Scenario, options: ModelOptions) -> Self {
        Self {
            plant: Plant::new(vehicle, options),
            scenario,
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The initial state: at rest, at the scenario's depth and pitch, the actuators where the
    /// first commands put them.
    pub fn initial_state(&self) -> State {
        let c = self.scenario.schedule[0].commands;
        self.plant.state_at_rest(
            self.scenario.initial_depth_m,
            self.scenario.initial_pitch_rad,
            c.mass_position_m,
            c.bladder_volume_m3,
        )
    }

    /// Run to the end (or the first stop event). `progress` is called with the fraction done
    /// after each sample. Holds every sample in memory; [`Simulation::run_streaming`] hands
    /// them out one at a time instead.
    pub fn run(&mut self, progress: impl FnMut(f64)) -> Result<Run, IntegrationError> {
        let n_samples = (self.scenario.duration_s / self.scenario.sample_interval_s - 1e-9).ceil();
        let mut samples = Vec::with_capacity(n_samples as usize + 2);
        let summary = self.run_streaming(progress, |s| samples.push(*s))?;
        Ok(Run { samples, summary })
    }

    /// Run to the end (or the first stop event), handing each sample to `on_sample` as it is
    /// taken (every `sample_interval_s`, plus the stop), so that memory does not grow with the
    /// duration. `progress` is called with the fraction done after each sample.
    ///
    /// With RK4 the loop evaluates the right-hand side four times a step: the first stage of
    /// a step is f at the end of the previous one, which also gives that step's envelope
    /// flags and the samples' observations. Time within a segment between command changes
    /// and samples is t₀ + n·h, never a running sum, so no sliver steps appear however long
    /// the run.
    pub fn run_streaming(
        &mut self,
        progress: impl FnMut(f64),
        on_sample: impl FnMut(&Sample),
    ) -> Result<Summary, IntegrationError> {
        match self.scenario.integrator {
            IntegratorChoice::Rk4(rk) => self.run_rk4(rk.step_s, progress, on_sample),
            IntegratorChoice::DormandPrince(_) => self.run_general(progress, on_sample),
        }
    }

    /// The stop events of the scenario, with the reason each one gives.
    fn stop_events(&self) -> Vec<(StopReason, Box<dyn StopCondition<STATE_LEN>>)> {
        let sc = &self.scenario;
        let mut stops: Vec<(StopReason, Box<dyn StopCondition<STATE_LEN>>)> = Vec::new();
        if sc.stop_at_surface {
            stops.push((StopReason::Surfaced, Box::new(Surfaced)));
        }
        if let Some(d) = sc.stop_at_depth_m {
            stops.push((StopReason::DepthReached(d), Box::new(DepthReached(d))));
        }
        stops
    }

    /// The fixed-step loop (see [`Simulation::run_streaming`]).
    fn run_rk4(
        &mut self,
        step_s: f64,
        mut progress: impl FnMut(f64),
        mut on_sample: impl FnMut(&Sample),
    ) -> Result<Summary, IntegrationError> {
        let sc = self.scenario.clone();
        let stops = self.stop_events();
        let events: Vec<&dyn StopCondition<STATE_LEN>> =
            stops.iter().map(|s| s.1.as_ref()).collect();
        let rk = Rk4 { step_s };

        let mut t = 0.0;
        let mut y = self.initial_state();
        let mut next_change = 1;
        self.plant.set_commands(sc.schedule[0].commands);
        // f(y) under the commands in force: the next step's first stage (and, evaluated at
        // the end of a step, that step's envelope flags).
        let mut k1 = self.plant.derivative(&y);
        let mut stats = Stats::new(self.sample(t, &y));
        on_sample(&stats.last);
        let n_samples = (sc.duration_s / sc.sample_interval_s - 1e-9).ceil() as usize;
        let mut stop = StopReason::EndOfScenario;
        let mut before: Vec<f64> = events.iter().map(|e| e.value(t, &y)).collect();

        'samples: for k in 1..=n_samples {
            let t_sample = (k as f64 * sc.sample_interval_s).min(sc.duration_s);
            while t < t_sample {
                let change_at = sc.schedule.get(next_change).map(|c| c.t_s);
                let seg_end = change_at.map_or(t_sample, |c| c.min(t_sample));
                let seg_start = t;
                let (n, whole) = segment_steps(seg_start, seg_end, step_s);
                for j in 1..=n {
                    let (h, t_new) = segment_step(j, n, whole, seg_start, seg_end, t, step_s);
                    let y_new = Rk4::advance_with_first_stage(&self.plant, t, &y, &k1, h);
                    if !y_new.iter().all(|v| v.is_finite()) {
                        return Err(IntegrationError::NotFinite { t_s: t_new });
                    }
                    if !events.is_empty() {
                        // The earliest event that fires inside this step wins.
                        let mut first: Option<(usize, f64, State)> = None;
                        for (i, ev) in events.iter().enumerate() {
                            let after = ev.value(t_new, &y_new);
                            if crossed(ev.crossing(), before[i], after) {
                                let (te, ye) =
                                    locate(&self.plant, &rk, *ev, t, &y, t_new - t, before[i]);
                                if first.as_ref().is_none_or(|f| te < f.1) {
                                    first = Some((i, te, ye));
                                }
                            }
                        }
                        if let Some((i, te, ye)) = first {
                            let (_, obs_end) = self.plant.evaluate(&ye);
                            stats.count_step(te - t, &obs_end);
                            t = te;
                            y = ye;
                            stop = stops[i].0;
                            stats.take(self.sample(t, &y));
                            on_sample(&stats.last);
                            break 'samples;
                        }
                        for (b, ev) in before.iter_mut().zip(&events) {
                            *b = ev.value(t_new, &y_new);
                        }
                    }
                    // Only the flags of this evaluation are kept, so the compiler builds
                    // no observation here; a sample evaluates again (once in 10 steps).
                    let (k, obs_end) = self.plant.evaluate(&y_new);
                    k1 = k;
                    stats.count_step(h, &obs_end);
                    t = t_new;
                    y = y_new;
                }
                if change_at.is_some_and(|c| t >= c) {
                    self.plant.set_commands(sc.schedule[next_change].commands);
                    next_change += 1;
                    k1 = self.plant.derivative(&y);
                }
            }
            stats.take(self.sample(t, &y));
            on_sample(&stats.last);
            progress(t / sc.duration_s);
        }
        Ok(stats.summary(t, stop))
    }

    /// The loop for any integrator, through [`integrate`]: one extra evaluation a step for
    /// the envelope flags (an adaptive step's stages are not at its end).
    fn run_general(
        &mut self,
        mut progress: impl FnMut(f64),
        mut on_sample: impl FnMut(&Sample),
    ) -> Result<Summary, IntegrationError> {
        let sc = self.scenario.clone();
        let mut integrator = sc.integrator;
        let stops = self.stop_events();
        let events: Vec<&dyn StopCondition<STATE_LEN>> =
            stops.iter().map(|s| s.1.as_ref()).collect();

        let mut t = 0.0;
        let mut y = self.initial_state();
        let mut next_change = 1;
        self.plant.set_commands(sc.schedule[0].commands);
        let n_samples = (sc.duration_s / sc.sample_interval_s - 1e-9).ceil() as usize;
        let mut stats = Stats::new(self.sample(t, &y));
        on_sample(&stats.last);
        let mut stop = StopReason::EndOfScenario;

        'samples: for k in 1..=n_samples {
            let t_sample = (k as f64 * sc.sample_interval_s).min(sc.duration_s);
            while t < t_sample {
                let change_at = sc.schedule.get(next_change).map(|c| c.t_s);
                let seg_end = change_at.map_or(t_sample, |c| c.min(t_sample));
                let plant = &self.plant;
                let hit = integrate(
                    plant,
                    &mut integrator,
                    &mut t,
                    &mut y,
                    seg_end,
                    &events,
                    |t0, t1, y1| {
                        let (_, obs) = plant.evaluate(y1);
                        stats.count_step(t1 - t0, &obs);
                    },
                )?;
                if let Some(i) = hit {
                    stop = stops[i].0;
                    stats.take(self.sample(t, &y));
                    on_sample(&stats.last);
                    break 'samples;
                }
                if change_at.is_some_and(|c| t >= c) {
                    self.plant.set_commands(sc.schedule[next_change].commands);
                    next_change += 1;
                }
            }
            stats.take(self.sample(t, &y));
            on_sample(&stats.last);
            progress(t / sc.duration_s);
        }
        Ok(stats.summary(t, stop))
    }

    pub(crate) fn sample(&self, t: f64, y: &State) -> Sample {
        let (dy, obs) = self.plant.evaluate(y);
        self.sample_from(t, y, &dy, &obs)
    }

    /// The sample at (t, y) from an evaluation of f there under the commands in force.
    fn sample_from(&self, t: f64, y: &State, dy: &State, obs: &Observation) -> Sample {
        let c = self.plant.commands();
        Sample {
            t_s: t,
            state: *y,
            v1: obs.v1,
            v3: obs.v3,
            q: obs.q,
            speed_m_s: obs.v1.hypot(obs.v3),
            alpha_rad: obs.hydro.alpha_rad,
            glide_path_rad: obs.glide_path_rad,
            net_heaviness_kg: obs.net_heaviness_kg,
            mass_command_m: c.mass_position_m,
            bladder_command_m3: c.bladder_volume_m3,
            z_dot: dy[idx::Z],
        }
    }
}

/// How many steps of `step_s` cover [start, end], and whether they are all whole steps (else
/// the last is shorter). Whole to 1e-7 of a step, far above the round-off of t at the longest
/// scenario (1e6 s: 1.2e-10 s), so a long run never grows sliver steps at its samples.
pub(crate) fn segment_steps(start: f64, end: f64, step_s: f64) -> (u64, bool) {
    let steps_f = (end - start) / step_s;
    let n = ((steps_f - 1e-7).ceil() as u64).max(1);
    (n, (steps_f - n as f64).abs() <= 1e-7)
}

/// Step `j` (1-based) of the `steps` that [`segment_steps`] gave for [seg_start, seg_end],
/// taken from `t`: its length and the time it ends at, as t0 + j·h so that no round-off
/// accumulates; the last step lands exactly on `seg_end`. The scalar and the batch run loops
/// both take their steps from here, so their times are the same bits.
#[inline]
pub(crate) fn segment_step(
    j: u64,
    steps: u64,
    whole: bool,
    seg_start: f64,
    seg_end: f64,
    t: f64,
    step_s: f64,
) -> (f64, f64) {
    if j < steps {
        (step_s, seg_start + j as f64 * step_s)
    } else if whole {
        (step_s, seg_end)
    } else {
        (seg_end - t, seg_end)
    }
}

/// How far above z = 0 a sample must be to count as above the surface (m): a surface stop
/// lands on z = 0 to the event tolerance (1e-9 s, well under a micrometre at glider speeds)
/// and is at the surface, not above it.
const ABOVE_SURFACE_M: f64 = 1e-6;

/// What the summary accumulates while the samples go by.
pub(crate) struct Stats {
    pub(crate) last: Sample,
    pitch_min_rad: f64,
    pitch_max_rad: f64,
    outside_s: f64,
    clamped_s: f64,
    steps: u64,
    shallowest_m: f64,
    first_above_s: Option<f64>,
}

impl Stats {
    pub(crate) fn new(first: Sample) -> Self {
        let th = first.state[idx::THETA];
        Self {
            last: first,
            pitch_min_rad: th,
            pitch_max_rad: th,
            outside_s: 0.0,
            clamped_s: 0.0,
            steps: 0,
            shallowest_m: first.state[idx::Z],
            first_above_s: (first.state[idx::Z] < -ABOVE_SURFACE_M).then_some(first.t_s),
        }
    }

    #[inline]
    fn count_step(&mut self, h: f64, obs_at_end: &Observation) {
        self.count_flags(
            h,
            obs_at_end.hydro.outside_envelope,
            obs_at_end.hydro.drag_clamped,
        );
    }

    /// A step of `h` with the envelope flags of the evaluation at its end.
    #[inline]
    pub(crate) fn count_flags(&mut self, h: f64, outside_envelope: bool, drag_clamped: bool) {
        self.steps += 1;
        if outside_envelope {
            self.outside_s += h;
        }
        if drag_clamped {
            self.clamped_s += h;
        }
    }

    pub(crate) fn take(&mut self, s: Sample) {
        let th = s.state[idx::THETA];
        self.pitch_min_rad = self.pitch_min_rad.min(th);
        self.pitch_max_rad = self.pitch_max_rad.max(th);
        let z = s.state[idx::Z];
        self.shallowest_m = self.shallowest_m.min(z);
        if z < -ABOVE_SURFACE_M && self.first_above_s.is_none() {
            self.first_above_s = Some(s.t_s);
        }
        self.last = s;
    }

    pub(crate) fn summary(&self, t: f64, stop: StopReason) -> Summary {
        Summary {
            duration_s: t,
            stop,
            last: self.last,
            pitch_min_rad: self.pitch_min_rad,
            pitch_max_rad: self.pitch_max_rad,
            time_outside_envelope_s: self.outside_s,
            time_drag_clamped_s: self.clamped_s,
            steps: self.steps,
            shallowest_depth_m: self.shallowest_m,
            first_above_surface_s: self.first_above_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::segment_steps;

    #[test]
    fn segments_between_samples_are_whole_steps_at_any_time() {
        // Samples every 0.1 s with 0.01 s steps: 10 whole steps between any two samples, up
        // to the longest scenario, where a running sum of t would leave slivers.
        for k in (1..10_000_000u64).step_by(9_973) {
            let (a, b) = ((k - 1) as f64 * 0.1, k as f64 * 0.1);
            assert_eq!(segment_steps(a, b, 0.01), (10, true), "sample {k} at {b} s");
        }
        // A command change inside a sample interval, off the step grid.
        assert_eq!(segment_steps(20.0, 20.105, 0.01), (11, false));
        assert_eq!(segment_steps(0.0, 0.005, 0.01), (1, false));
    }
}
