//! The run loop: a scenario on a vehicle, sampled for output, with a summary.

use crate::integrate::{
    Crossing, IntegrationError, Integrator, OdeSystem, StopCondition, integrate,
};
use crate::scenario::{IntegratorChoice, Scenario};
use sepiida_model::{ModelOptions, Plant, STATE_LEN, State, Vehicle, idx};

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
    plant: Plant,
    scenario: Scenario,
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
    /// after each sample.
    pub fn run(&mut self, mut progress: impl FnMut(f64)) -> Result<Run, IntegrationError> {
        let sc = self.scenario.clone();
        let mut integrator = sc.integrator;
        let surfaced = Surfaced;
        let depth = sc.stop_at_depth_m.map(DepthReached);
        let mut stops: Vec<(StopReason, &dyn StopCondition<STATE_LEN>)> = Vec::new();
        if sc.stop_at_surface {
            stops.push((StopReason::Surfaced, &surfaced));
        }
        if let Some(d) = &depth {
            stops.push((StopReason::DepthReached(d.0), d));
        }
        let events: Vec<&dyn StopCondition<STATE_LEN>> = stops.iter().map(|s| s.1).collect();

        let mut t = 0.0;
        let mut y = self.initial_state();
        let mut next_change = 1;
        self.plant.set_commands(sc.schedule[0].commands);
        let n_samples = (sc.duration_s / sc.sample_interval_s - 1e-9).ceil() as usize;
        let mut samples = Vec::with_capacity(n_samples + 1);
        samples.push(self.sample(t, &y));
        let (mut outside, mut clamped, mut steps) = (0.0, 0.0, 0u64);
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
                        steps += 1;
                        let (_, obs) = plant.evaluate(y1);
                        if obs.hydro.outside_envelope {
                            outside += t1 - t0;
                        }
                        if obs.hydro.drag_clamped {
                            clamped += t1 - t0;
                        }
                    },
                )?;
                if let Some(i) = hit {
                    stop = stops[i].0;
                    samples.push(self.sample(t, &y));
                    break 'samples;
                }
                if change_at.is_some_and(|c| t >= c) {
                    self.plant.set_commands(sc.schedule[next_change].commands);
                    next_change += 1;
                }
            }
            samples.push(self.sample(t, &y));
            progress(t / sc.duration_s);
        }

        let (lo, hi) = samples
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                let th = s.state[idx::THETA];
                (lo.min(th), hi.max(th))
            });
        let last = *samples.last().expect("the initial sample is always there");
        Ok(Run {
            summary: Summary {
                duration_s: t,
                stop,
                last,
                pitch_min_rad: lo,
                pitch_max_rad: hi,
                time_outside_envelope_s: outside,
                time_drag_clamped_s: clamped,
                steps,
            },
            samples,
        })
    }

    fn sample(&self, t: f64, y: &State) -> Sample {
        let (dy, obs) = self.plant.evaluate(y);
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
