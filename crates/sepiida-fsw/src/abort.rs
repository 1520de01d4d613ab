//! The abort supervisor: always on, independent of the mission engine, latched.
//!
//! It watches the estimates, the devices and the clock, and names the first reason to give
//! up. The flight software then runs the recovery (bladder to full buoyancy, mass full aft
//! for nose up, hold until surfaced); nothing in a mission can turn it off.

use crate::estimate::{DepthEstimate, PitchEstimate, Validity};
use crate::hal::Device;
use crate::params::Params;

/// Why the vehicle gave up its mission.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum AbortReason {
    /// Deeper than DEP_ABORT.
    Overdepth {
        /// Depth (m).
        depth_m: f64,
    },
    /// The leak probe saw water.
    Leak,
    /// A sensor has no valid data.
    SensorInvalid {
        /// Which sensor (the depth estimate is the pressure sensor's, the pitch the IMU's).
        sensor: Device,
        /// What is wrong with it.
        validity: Validity,
    },
    /// An actuator does not reach its command.
    ActuatorStall {
        /// Which actuator: the mass or the pump.
        actuator: Device,
        /// How far from the command (m or m³).
        error: f64,
    },
    /// No ground-station heartbeat for LINK_TIMEOUT.
    LinkLoss {
        /// Silence (s).
        silence_s: f64,
    },
    /// The mission ran past MIS_OVERTIME × its time limit.
    MissionOvertime {
        /// Mission time (s).
        elapsed_s: f64,
        /// The limit that was passed (s).
        limit_s: f64,
    },
    /// A dive or climb made no depth progress for PROG_TIME.
    NoDepthProgress {
        /// Depth (m).
        depth_m: f64,
        /// Time without progress (s).
        for_s: f64,
    },
    /// Battery below BATT_MIN_V for BATT_TIME.
    LowBattery {
        /// Voltage (V).
        voltage_v: f64,
    },
    /// Pitch beyond ±PIT_LIMIT for PIT_LIMIT_T.
    PitchEnvelope {
        /// Pitch (deg).
        pitch_deg: f64,
    },
    /// The operator commanded it.
    Commanded,
}

impl AbortReason {
    /// Short stable name, for logs, STATUSTEXT and tests.
    pub fn code(&self) -> &'static str {
        match self {
            AbortReason::Overdepth { .. } => "OVERDEPTH",
            AbortReason::Leak => "LEAK",
            AbortReason::SensorInvalid { .. } => "SENSOR_INVALID",
            AbortReason::ActuatorStall { .. } => "ACTUATOR_STALL",
            AbortReason::LinkLoss { .. } => "LINK_LOSS",
            AbortReason::MissionOvertime { .. } => "MISSION_OVERTIME",
            AbortReason::NoDepthProgress { .. } => "NO_DEPTH_PROGRESS",
            AbortReason::LowBattery { .. } => "LOW_BATTERY",
            AbortReason::PitchEnvelope { .. } => "PITCH_ENVELOPE",
            AbortReason::Commanded => "COMMANDED",
        }
    }
}

impl std::fmt::Display for AbortReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AbortReason::Overdepth { depth_m } => write!(f, "overdepth: {depth_m:.1} m"),
            AbortReason::Leak => write!(f, "leak detected"),
            AbortReason::SensorInvalid { sensor, validity } => {
                write!(f, "{sensor} sensor invalid ({validity:?})")
            }
            AbortReason::ActuatorStall { actuator, error } => {
                let name = match actuator {
                    Device::Mass => "movable mass",
                    Device::Pump => "ballast pump",
                    d => d.name(),
                };
                write!(f, "{name} stalled ({error:.4} from its command)")
            }
            AbortReason::LinkLoss { silence_s } => write!(f, "link lost for {silence_s:.0} s"),
            AbortReason::MissionOvertime { elapsed_s, limit_s } => {
                write!(f, "mission overtime: {elapsed_s:.0} s > {limit_s:.0} s")
            }
            AbortReason::NoDepthProgress { depth_m, for_s } => {
                write!(f, "no depth progress at {depth_m:.1} m for {for_s:.0} s")
            }
            AbortReason::LowBattery { voltage_v } => write!(f, "battery low: {voltage_v:.2} V"),
            AbortReason::PitchEnvelope { pitch_deg } => {
                write!(f, "pitch outside the envelope: {pitch_deg:.1}°")
            }
            AbortReason::Commanded => write!(f, "abort commanded"),
        }
    }
}

/// What the supervisor looks at each cycle.
#[derive(Debug, Clone, Copy)]
pub struct Observations<'a> {
    /// Time (s).
    pub t: f64,
    /// Pitch estimate.
    pub pitch: &'a PitchEstimate,
    /// Depth estimate.
    pub depth: &'a DepthEstimate,
    /// Leak probe reading (None: the read failed).
    pub leak: Option<bool>,
    /// Battery voltage (None: the read failed).
    pub battery_v: Option<f64>,
    /// Movable mass: (command, measured position) when the actuator has feedback.
    pub mass: Option<(f64, f64)>,
    /// Bladder: (command, measured or estimated volume).
    pub bladder: Option<(f64, f64)>,
    /// Last ground-station heartbeat (s), if any was ever received.
    pub last_heartbeat_s: Option<f64>,
    /// Mission time and its limit (s), while a mission runs.
    pub mission_time: Option<(f64, f64)>,
    /// The active step expects the depth to change.
    pub depth_changing: bool,
}

/// Tracks whether an actuator is getting closer to its command.
#[derive(Debug, Clone, Default)]
struct ProgressTracker {
    best_error: Option<f64>,
    since_s: f64,
}

impl ProgressTracker {
    /// Returns the time without progress of at least `tol` while farther than `tol`.
    fn update(&mut self, t: f64, error: f64, tol: f64) -> f64 {
        if error <= tol {
            self.best_error = None;
            return 0.0;
        }
        match self.best_error {
            Some(best) if best - error < tol => t - self.since_s,
            _ => {
                self.best_error = Some(error);
                self.since_s = t;
                0.0
            }
        }
    }
}

/// A condition that must hold for a while before it counts.
#[derive(Debug, Clone, Default)]
struct Persistence {
    since_s: Option<f64>,
}

impl Persistence {
    fn held_for(&mut self, t: f64, condition: bool) -> f64 {
        if condition {
            t - *self.since_s.get_or_insert(t)
        } else {
            self.since_s = None;
            0.0
        }
    }
}

/// A warning the supervisor raises without aborting.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Warning {
    /// Deeper than DEP_WARN.
    Depth {
        /// Depth (m).
        depth_m: f64,
    },
}

/// The supervisor's memory between cycles.
#[derive(Debug, Clone, Default)]
pub struct AbortSupervisor {
    latched: Option<AbortReason>,
    depth_warned: bool,
    mass: ProgressTracker,
    pump: ProgressTracker,
    leak_ok_s: Option<f64>,
    battery_ok_s: Option<f64>,
    battery_low: Persistence,
    pitch_out: Persistence,
    progress_ref: Option<(f64, f64)>,
    started_s: Option<f64>,
}

impl AbortSupervisor {
    /// The reason it aborted, once it has.
    pub fn reason(&self) -> Option<&AbortReason> {
        self.latched.as_ref()
    }

    /// Latch a commanded abort (operator, ground station).
    pub fn command(&mut self) -> Option<AbortReason> {
        self.latch(AbortReason::Commanded)
    }

    fn latch(&mut self, reason: AbortReason) -> Option<AbortReason> {
        if self.latched.is_none() {
            self.latched = Some(reason.clone());
            Some(reason)
        } else {
            None
        }
    }

    /// Check everything; returns a newly latched abort (only the first is latched) and any
    /// warning raised this cycle.
    pub fn check(
        &mut self,
        o: &Observations,
        p: &Params,
    ) -> (Option<AbortReason>, Option<Warning>) {
        let t = o.t;
        let started = *self.started_s.get_or_insert(t);
        let mut warning = None;
        let mut found: Option<AbortReason> = None;
        let mut consider = |r: AbortReason| {
            if found.is_none() {
                found = Some(r);
            }
        };

        // Sensors: NoData is only tolerated for SENS_TIMEOUT after start.
        for (sensor, v) in [
            (Device::Pressure, o.depth.validity),
            (Device::Imu, o.pitch.validity),
        ] {
            let bad = match v {
                Validity::Valid => false,
                Validity::NoData => t - started > p.sensor_timeout_s,
                _ => true,
            };
            if bad {
                consider(AbortReason::SensorInvalid {
                    sensor,
                    validity: v,
                });
            }
        }
        if o.depth.validity.is_valid() {
            let z = o.depth.depth_m;
            if z >= p.depth_abort_m {
                consider(AbortReason::Overdepth { depth_m: z });
            }
            if z >= p.depth_warn_m && !self.depth_warned {
                self.depth_warned = true;
                warning = Some(Warning::Depth { depth_m: z });
            } else if z < p.depth_warn_m - 1.0 {
                self.depth_warned = false;
            }
            // No progress: the depth must move PROG_DEPTH every PROG_TIME while it should.
            if o.depth_changing && self.latched.is_none() {
                let (z_ref, t_ref) = *self.progress_ref.get_or_insert((z, t));
                if (z - z_ref).abs() >= p.progress_depth_m {
                    self.progress_ref = Some((z, t));
                } else if t - t_ref > p.progress_time_s {
                    consider(AbortReason::NoDepthProgress {
                        depth_m: z,
                        for_s: t - t_ref,
                    });
                }
            } else {
                self.progress_ref = None;
            }
        }
        match o.leak {
            Some(true) => consider(AbortReason::Leak),
            Some(false) => self.leak_ok_s = Some(t),
            None => {
                if t - self.leak_ok_s.unwrap_or(started) > p.sensor_timeout_s {
                    consider(AbortReason::SensorInvalid {
                        sensor: Device::Leak,
                        validity: Validity::Stale,
                    });
                }
            }
        }
        match o.battery_v {
            Some(v) => {
                self.battery_ok_s = Some(t);
                if self.battery_low.held_for(t, v < p.battery_min_v) >= p.battery_time_s {
                    consider(AbortReason::LowBattery { voltage_v: v });
                }
            }
            None => {
                if t - self.battery_ok_s.unwrap_or(started) > p.sensor_timeout_s {
                    consider(AbortReason::SensorInvalid {
                        sensor: Device::Battery,
                        validity: Validity::Stale,
                    });
                }
            }
        }
        if let Some((cmd, pos)) = o.mass {
            let err = (cmd - pos).abs();
            if self.mass.update(t, err, p.stall_tol_m) > p.stall_time_s {
                consider(AbortReason::ActuatorStall {
                    actuator: Device::Mass,
                    error: err,
                });
            }
        }
        if let Some((cmd, vol)) = o.bladder {
            let err = (cmd - vol).abs();
            // 5 cm³ is what the bladder estimate resolves.
            if self.pump.update(t, err, 5e-6) > p.pump_stall_time_s {
                consider(AbortReason::ActuatorStall {
                    actuator: Device::Pump,
                    error: err,
                });
            }
        }
        if let Some(last) = o.last_heartbeat_s
            && t - last > p.link_timeout_s
        {
            consider(AbortReason::LinkLoss {
                silence_s: t - last,
            });
        }
        if let Some((elapsed, limit)) = o.mission_time
            && elapsed > limit * p.overtime_factor
        {
            consider(AbortReason::MissionOvertime {
                elapsed_s: elapsed,
                limit_s: limit * p.overtime_factor,
            });
        }
        if o.pitch.validity.is_valid() {
            let deg = o.pitch.pitch_rad.to_degrees();
            if self.pitch_out.held_for(t, deg.abs() > p.pitch_limit_deg) >= p.pitch_limit_time_s {
                consider(AbortReason::PitchEnvelope { pitch_deg: deg });
            }
        }
        (found.and_then(|r| self.latch(r)), warning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pitch(rad: f64) -> PitchEstimate {
        PitchEstimate {
            pitch_rad: rad,
            rate_rad_s: 0.0,
            rate_filtered_rad_s: 0.0,
            gyro_bias_rad_s: 0.0,
            validity: Validity::Valid,
        }
    }
    fn depth(m: f64) -> DepthEstimate {
        DepthEstimate {
            depth_m: m,
            rate_m_s: 0.0,
            pressure_pa: 1e5,
            validity: Validity::Valid,
        }
    }
    fn calm<'a>(t: f64, p: &'a PitchEstimate, d: &'a DepthEstimate) -> Observations<'a> {
        Observations {
            t,
            pitch: p,
            depth: d,
            leak: Some(false),
            battery_v: Some(12.0),
            mass: None,
            bladder: None,
            last_heartbeat_s: Some(t),
            mission_time: None,
            depth_changing: false,
        }
    }

    #[test]
    fn calm_conditions_never_abort() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let (pe, de) = (pitch(0.1), depth(5.0));
        for k in 0..100_000 {
            assert_eq!(s.check(&calm(k as f64 * 0.02, &pe, &de), &p), (None, None));
        }
    }

    #[test]
    fn depth_warns_once_then_aborts_and_latches_the_first_reason() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let pe = pitch(0.0);
        let d = depth(45.0);
        assert_eq!(
            s.check(&calm(0.0, &pe, &d), &p).1,
            Some(Warning::Depth { depth_m: 45.0 })
        );
        assert_eq!(s.check(&calm(0.1, &pe, &d), &p), (None, None));
        let d = depth(61.0);
        let (a, _) = s.check(
            &Observations {
                leak: Some(true),
                ..calm(0.2, &pe, &d)
            },
            &p,
        );
        assert_eq!(a.unwrap().code(), "OVERDEPTH");
        let (a, _) = s.check(
            &Observations {
                leak: Some(true),
                ..calm(0.3, &pe, &d)
            },
            &p,
        );
        assert_eq!(a, None, "latched: no second abort");
        assert_eq!(s.reason().unwrap().code(), "OVERDEPTH");
    }

    #[test]
    fn stall_needs_no_progress_for_the_grace_time() {
        let p = Params::default();
        let mut s = AbortSupervisor::default();
        let (pe, de) = (pitch(0.0), depth(3.0));
        // Moving at 1 cm/s toward a command 5 cm away: progress, no stall.
        for k in 0..250 {
            let t = k as f64 * 0.02;
            let o = Observations {
                mass: Some((0.05, 0.01 * t)),
                ..calm(t, &pe, &de)
            };
            assert_eq!(s.check(&o, &p).0, None, "at {t}");
        }
        // Stuck 2 cm short: aborts after STALL_TIME.
        let mut fired = None;
        for k in 250..1000 {
            let t = k as f64 * 0.02;
            if let (Some(a), _) = s.check(
                &Observations {
                    mass: Some((0.05, 0.03)),
                    ..calm(t, &pe, &de)
                },
                &p,
            ) {
                fired = Some((t, a));
                break;
            }
        }
        let (t, a) = fired.expect("stall detected");
        assert_eq!(a.code(), "ACTUATOR_STALL");
        assert!(
            t > 5.0 + p.stall_time_s - 0.1 && t < 5.0 + p.stall_time_s + 0.5,
            "{t}"
        );
    }
}
