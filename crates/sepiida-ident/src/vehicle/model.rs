//! The vehicle as a [`ResidualModel`]: our plant, driven by the logged commands, against the
//! logged outputs.
//!
//! For each experiment the plant (`sepiida_model::Plant`, the simulator's equations) starts
//! at rest at the experiment's depth, mass position and bladder volume, with a pitch and a
//! pitch rate that are fitted too (nuisance parameters: a log rarely starts exactly at rest,
//! and the logged first pitch has the sensor's error). Each sample's PWM count becomes a
//! stroke target through the scale being fitted, the commands are held to the next sample
//! (zero-order hold) and the plant is integrated with classical RK4 (`sepiida_sim::Rk4`) in
//! equal steps of at most `max_step_s`, as the SITL runner does. The residual of a channel
//! at a sample is modelled − measured.
//!
//! Several experiments are stacked: the vehicle's parameters are shared, each experiment
//! adds its own initial pitch and rate, and the residuals follow one another. The Jacobian
//! re-simulates only the experiments a parameter acts on.

use nalgebra::DMatrix;
use sepiida_model::{Commands, ModelOptions, Plant, State, Vehicle, idx};
use sepiida_sim::Rk4;

use super::experiment::{Channel, ChannelNoise, Experiment};
use super::params::VehicleParam;
use crate::error::ModelError;
use crate::model::ResidualModel;

/// What a parameter of the stacked model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// A vehicle parameter, shared by all experiments.
    Vehicle(VehicleParam),
    /// The initial pitch of experiment `k` (rad).
    InitialPitch(usize),
    /// The initial pitch rate of experiment `k` (rad/s).
    InitialRate(usize),
}

/// Where one experiment's residuals sit in the stacked vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// First residual.
    pub start: usize,
    /// The channels fitted, in the order they are laid out: residual
    /// `start + c·len + i` is channel `channels[c]` at sample `i`.
    pub channels: Vec<Channel>,
    /// Samples.
    pub len: usize,
}

/// Our vehicle's pitch dynamics against one or more experiments.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    base: Vehicle,
    experiments: Vec<Experiment>,
    slots: Vec<Slot>,
    blocks: Vec<Block>,
    weights: Vec<f64>,
    max_step_s: f64,
    count: usize,
}

impl VehicleModel {
    /// The model of `experiments` (already validated) on `base`, fitting the channels that
    /// are logged and in `channels`, weighted by `noise`.
    pub fn new(
        base: Vehicle,
        experiments: Vec<Experiment>,
        channels: &[Channel],
        noise: &ChannelNoise,
        max_step_s: f64,
    ) -> Self {
        let mut slots: Vec<Slot> = VehicleParam::ALL
            .iter()
            .map(|&p| Slot::Vehicle(p))
            .collect();
        for k in 0..experiments.len() {
            slots.push(Slot::InitialPitch(k));
            slots.push(Slot::InitialRate(k));
        }
        let mut blocks = Vec::new();
        let mut weights = Vec::new();
        for e in &experiments {
            let used: Vec<Channel> = Channel::ALL
                .into_iter()
                .filter(|c| channels.contains(c) && e.channel(*c).is_some())
                .collect();
            blocks.push(Block {
                start: weights.len(),
                channels: used.clone(),
                len: e.len(),
            });
            for c in used {
                let w = noise.sigma(c).powi(-2);
                let data = e.channel(c).expect("only logged channels are used");
                weights.extend(data.iter().map(|y| if y.is_nan() { 0.0 } else { w }));
            }
        }
        Self {
            base,
            count: weights.len(),
            experiments,
            slots,
            blocks,
            weights,
            max_step_s,
        }
    }

    /// The parameter layout: the vehicle's eight, then each experiment's initial pitch and
    /// rate.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// The residual layout of each experiment.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// The weights 1/σ² (0 where nothing was measured).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The experiments.
    pub fn experiments(&self) -> &[Experiment] {
        &self.experiments
    }

    /// The base vehicle with the vehicle parameters of `params` put in.
    pub fn vehicle_for(&self, params: &[f64]) -> Vehicle {
        let mut v = self.base.clone();
        for (slot, &x) in self.slots.iter().zip(params) {
            if let Slot::Vehicle(p) = slot {
                p.set_in(&mut v, x);
            }
        }
        v
    }

    /// Simulate experiment `k` with `params`: the modelled channels at every sample, in
    /// the block's channel order (channel-major).
    pub fn simulate(&self, k: usize, params: &[f64]) -> Result<Vec<Vec<f64>>, ModelError> {
        let e = &self.experiments[k];
        let block = &self.blocks[k];
        let vehicle = self.vehicle_for(params);
        let (mut theta0, mut q0) = (e.initial.pitch_rad, e.initial.pitch_rate_rad_s);
        for (slot, &x) in self.slots.iter().zip(params) {
            match *slot {
                Slot::InitialPitch(j) if j == k => theta0 = x,
                Slot::InitialRate(j) if j == k => q0 = x,
                _ => {}
            }
        }
        let scale = VehicleParam::PwmScale.value_in(&vehicle);
        let stroke = vehicle.movable.stroke_m;
        let mut plant = Plant::new(vehicle, ModelOptions::default());
        let s = &e.initial;
        let y0 = plant.state_at_rest(s.depth_m, theta0, s.mass_position_m, s.bladder_m3);
        let mut y: State = plant.state_with_velocity(y0, 0.0, 0.0, q0);
        let mut out: Vec<Vec<f64>> = block
            .channels
            .iter()
            .map(|_| Vec::with_capacity(e.len()))
            .collect();
        for i in 0..e.len() {
            plant.set_commands(Commands {
                mass_position_m: (scale * e.pwm[i]).clamp(0.0, stroke),
                bladder_volume_m3: e.bladder_command_m3[i],
            });
            let q = if block.channels.contains(&Channel::PitchRate) {
                plant.evaluate(&y).1.q
            } else {
                0.0
            };
            for (c, series) in block.channels.iter().zip(out.iter_mut()) {
                series.push(match c {
                    Channel::Pitch => y[idx::THETA],
                    Channel::PitchRate => q,
                    Channel::MassPosition => y[idx::R_M],
                });
            }
            if let Some(&t1) = e.time_s.get(i + 1) {
                let t0 = e.time_s[i];
                let span = t1 - t0;
                let n = ((span / self.max_step_s) - 1e-9).ceil().max(1.0) as usize;
                let h = span / n as f64;
                for j in 0..n {
                    y = Rk4::advance(&plant, t0 + j as f64 * h, &y, h);
                }
                if !y.iter().all(|v| v.is_finite()) {
                    return Err(ModelError::new(format!(
                        "experiment `{}`: the simulation diverged at t = {t1} s",
                        e.label
                    )));
                }
            }
        }
        Ok(out)
    }

    /// The residuals of experiment `k` into its block of `out`.
    fn residuals_of(&self, k: usize, params: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        let e = &self.experiments[k];
        let block = &self.blocks[k];
        let sim = self.simulate(k, params)?;
        for (c, (channel, modelled)) in block.channels.iter().zip(&sim).enumerate() {
            let data = e.channel(*channel).expect("only logged channels are used");
            let base = block.start + c * block.len;
            for i in 0..block.len {
                // A missing sample has weight 0; its residual is set to 0 so that sums stay
                // finite.
                out[base + i] = if data[i].is_nan() {
                    0.0
                } else {
                    modelled[i] - data[i]
                };
            }
        }
        Ok(())
    }

    /// The residual range of experiment `k`.
    fn range(&self, k: usize) -> std::ops::Range<usize> {
        let b = &self.blocks[k];
        b.start..b.start + b.channels.len() * b.len
    }

    /// Whether parameter `j` acts on experiment `k`.
    fn acts_on(&self, j: usize, k: usize) -> bool {
        match self.slots[j] {
            Slot::Vehicle(_) => true,
            Slot::InitialPitch(e) | Slot::InitialRate(e) => e == k,
        }
    }
}

impl ResidualModel for VehicleModel {
    fn parameter_count(&self) -> usize {
        self.slots.len()
    }

    fn residual_count(&self) -> usize {
        self.count
    }

    fn residuals(&mut self, params: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        for k in 0..self.experiments.len() {
            self.residuals_of(k, params, out)?;
        }
        Ok(())
    }

    /// Forward differences, re-simulating only the experiments the parameter acts on (an
    /// initial condition acts on one experiment; the rest of its column is zero).
    fn jacobian(
        &mut self,
        params: &[f64],
        columns: &[usize],
        steps: &[f64],
        r0: &[f64],
        out: &mut DMatrix<f64>,
    ) -> Result<(), ModelError> {
        let mut x = params.to_vec();
        let mut r = vec![0.0; self.count];
        for (col, (&j, &h)) in columns.iter().zip(steps).enumerate() {
            x[j] = params[j] + h;
            let taken = x[j] - params[j];
            let mut column = out.column_mut(col);
            column.fill(0.0);
            for k in 0..self.experiments.len() {
                if !self.acts_on(j, k) {
                    continue;
                }
                self.residuals_of(k, &x, &mut r)?;
                for i in self.range(k) {
                    column[i] = (r[i] - r0[i]) / taken;
                }
            }
            x[j] = params[j];
        }
        Ok(())
    }
}
