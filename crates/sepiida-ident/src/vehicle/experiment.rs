//! One experiment: the inputs the vehicle was given and the outputs that were logged, as
//! plain time series (the command line reads them from flight logs and CSV files).

use thiserror::Error;

/// A logged output the fit compares with the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// Pitch θ (rad, nose up).
    Pitch,
    /// Pitch rate q (rad/s).
    PitchRate,
    /// Stroke position of the movable mass r_m (m), from its position feedback.
    MassPosition,
}

impl Channel {
    /// Every channel, in table order.
    pub const ALL: [Channel; 3] = [Channel::Pitch, Channel::PitchRate, Channel::MassPosition];

    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Pitch => "pitch",
            Channel::PitchRate => "pitch_rate",
            Channel::MassPosition => "mass_position",
        }
    }

    /// Display unit and that unit per SI unit.
    pub fn display_unit(self) -> (&'static str, f64) {
        match self {
            Channel::Pitch => ("deg", 180.0 / std::f64::consts::PI),
            Channel::PitchRate => ("deg/s", 180.0 / std::f64::consts::PI),
            Channel::MassPosition => ("cm", 100.0),
        }
    }
}

/// The measurement noise of each channel, 1σ (SI): the weights are 1/σ².
///
/// The defaults are those of the SITL sensors as the flight software logs them (see
/// docs/identification.md, "Our vehicle" for how they were measured): the pitch estimate of the
/// two-state filter, the gyro rate with its estimated bias removed, and the potentiometer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelNoise {
    /// Pitch (rad).
    pub pitch_rad: f64,
    /// Pitch rate (rad/s).
    pub pitch_rate_rad_s: f64,
    /// Mass position (m).
    pub mass_position_m: f64,
}

impl Default for ChannelNoise {
    fn default() -> Self {
        Self {
            pitch_rad: 0.1_f64.to_radians(),
            pitch_rate_rad_s: 0.003,
            mass_position_m: 0.0003,
        }
    }
}

impl ChannelNoise {
    /// σ of a channel.
    pub fn sigma(&self, c: Channel) -> f64 {
        match c {
            Channel::Pitch => self.pitch_rad,
            Channel::PitchRate => self.pitch_rate_rad_s,
            Channel::MassPosition => self.mass_position_m,
        }
    }
}

/// An experiment as logged: sample `i` holds what was measured at `time_s[i]` and the
/// commands given then, which hold until `time_s[i + 1]` (zero-order hold, as the flight
/// software and the simulator apply them). A measurement that is missing is NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Name in tables (the file, or the mission).
    pub label: String,
    /// Sample times (s), strictly increasing.
    pub time_s: Vec<f64>,
    /// Mass command as a PWM count (the input the actuator acts on; eq. 29 turns it into a
    /// stroke position with the scale being fitted).
    pub pwm: Vec<f64>,
    /// Bladder command (m³).
    pub bladder_command_m3: Vec<f64>,
    /// Measured pitch (rad).
    pub pitch_rad: Vec<f64>,
    /// Measured pitch rate (rad/s), if logged.
    pub pitch_rate_rad_s: Option<Vec<f64>>,
    /// Measured mass position r_m (m), if logged.
    pub mass_position_m: Option<Vec<f64>>,
    /// Where the simulation starts.
    pub initial: InitialState,
}

/// The state the simulation of an experiment starts from: at rest but for the pitch rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    /// Depth (m).
    pub depth_m: f64,
    /// Pitch (rad): the start of the fitted initial pitch.
    pub pitch_rad: f64,
    /// Pitch rate (rad/s): the start of the fitted initial rate.
    pub pitch_rate_rad_s: f64,
    /// Mass stroke position r_m (m).
    pub mass_position_m: f64,
    /// Bladder volume (m³).
    pub bladder_m3: f64,
}

/// An experiment that cannot be fitted, with the sample and the series at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExperimentError {
    /// Too few samples.
    #[error("experiment `{label}`: {count} sample(s); at least {min} are needed")]
    TooShort {
        /// The experiment.
        label: String,
        /// Samples it has.
        count: usize,
        /// Samples needed.
        min: usize,
    },
    /// A series of another length than the time axis.
    #[error("experiment `{label}`: `{series}` has {got} values for {expected} times")]
    Length {
        /// The experiment.
        label: String,
        /// The series.
        series: &'static str,
        /// Values it has.
        got: usize,
        /// Times.
        expected: usize,
    },
    /// A value out of its range.
    #[error("experiment `{label}`, sample {index} (t = {t_s} s): `{series}` = {value}: {why}")]
    Value {
        /// The experiment.
        label: String,
        /// Sample index.
        index: usize,
        /// Its time (s).
        t_s: f64,
        /// The series.
        series: &'static str,
        /// The value.
        value: f64,
        /// The rule it breaks.
        why: &'static str,
    },
    /// The initial state is not finite.
    #[error("experiment `{label}`: the initial {what} is {value}, not a finite number")]
    Initial {
        /// The experiment.
        label: String,
        /// Which part.
        what: &'static str,
        /// The value.
        value: f64,
    },
}

/// Samples an experiment must have at least.
pub const MIN_SAMPLES: usize = 10;

impl Experiment {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether it has no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The measurements of a channel, if logged.
    pub fn channel(&self, c: Channel) -> Option<&[f64]> {
        match c {
            Channel::Pitch => Some(&self.pitch_rad),
            Channel::PitchRate => self.pitch_rate_rad_s.as_deref(),
            Channel::MassPosition => self.mass_position_m.as_deref(),
        }
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Checks lengths, times, commands and the initial state.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let label = || self.label.clone();
        let n = self.len();
        if n < MIN_SAMPLES {
            return Err(ExperimentError::TooShort {
                label: label(),
                count: n,
                min: MIN_SAMPLES,
            });
        }
        let mut series: Vec<(&'static str, &[f64])> = vec![
            ("pwm", &self.pwm),
            ("bladder_command", &self.bladder_command_m3),
            ("pitch", &self.pitch_rad),
        ];
        if let Some(r) = &self.pitch_rate_rad_s {
            series.push(("pitch_rate", r));
        }
        if let Some(m) = &self.mass_position_m {
            series.push(("mass_position", m));
        }
        for (name, s) in &series {
            if s.len() != n {
                return Err(ExperimentError::Length {
                    label: label(),
                    series: name,
                    got: s.len(),
                    expected: n,
                });
            }
        }
        let bad = |index: usize, series: &'static str, value: f64, why: &'static str| {
            Err(ExperimentError::Value {
                label: label(),
                index,
                t_s: self.time_s[index],
                series,
                value,
                why,
            })
        };
        for i in 0..n {
            let t = self.time_s[i];
            if !t.is_finite() {
                return bad(i, "time", t, "not a finite number");
            }
            if i > 0 && t <= self.time_s[i - 1] {
                return bad(i, "time", t, "times must increase from sample to sample");
            }
            if !(self.pwm[i].is_finite() && self.pwm[i] >= 0.0) {
                return bad(i, "pwm", self.pwm[i], "must be a finite count ≥ 0");
            }
            let b = self.bladder_command_m3[i];
            if !(b.is_finite() && b >= 0.0) {
                return bad(i, "bladder_command", b, "must be a finite volume ≥ 0");
            }
            // Missing measurements are NaN; infinities are corrupt data.
            for (name, s) in &series[2..] {
                if s[i].is_infinite() {
                    return bad(i, name, s[i], "infinite (a missing value must be NaN)");
                }
            }
        }
        if self.pitch_rad.iter().all(|p| p.is_nan()) {
            return bad(
                0,
                "pitch",
                f64::NAN,
                "no pitch measured in the whole experiment",
            );
        }
        let s = &self.initial;
        for (what, value) in [
            ("depth", s.depth_m),
            ("pitch", s.pitch_rad),
            ("pitch rate", s.pitch_rate_rad_s),
            ("mass position", s.mass_position_m),
            ("bladder volume", s.bladder_m3),
        ] {
            if !value.is_finite() {
                return Err(ExperimentError::Initial {
                    label: label(),
                    what,
                    value,
                });
            }
        }
        Ok(())
    }

    /// The fastest rate at which the command moves the mass target (m/s), with `scale` m per
    /// count: a servo rate limit above it is invisible in this experiment.
    pub fn fastest_command_rate_m_s(&self, scale: f64) -> f64 {
        self.time_s
            .windows(2)
            .zip(self.pwm.windows(2))
            .map(|(t, p)| scale * (p[1] - p[0]).abs() / (t[1] - t[0]))
            .fold(0.0, f64::max)
    }
}
