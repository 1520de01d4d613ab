//! State estimation: pitch and pitch rate from the IMU, depth and vertical speed from
//! pressure, each with a validity flag.

use crate::hal::{ImuSample, PressureSample};
use crate::params::Params;

/// Why an estimate cannot be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
pub enum Validity {
    /// Fresh samples that pass every check.
    Valid,
    /// No valid sample for longer than SENS_TIMEOUT (the device fails or is missing).
    Stale,
    /// The sample is physically impossible (e.g. negative absolute pressure).
    OutOfRange,
    /// The raw value has not changed for SENS_FROZEN samples: a hung device or bus.
    Frozen,
    /// Not yet initialised (no sample since start).
    NoData,
}

impl Validity {
    /// True when the estimate may be used.
    pub fn is_valid(self) -> bool {
        self == Validity::Valid
    }
}

/// Tracks freshness and freezing of one sensor's raw samples.
#[derive(Debug, Clone)]
struct SensorHealth {
    last_good_s: Option<f64>,
    last_raw: Option<[u64; 3]>,
    repeats: u32,
    out_of_range: bool,
}

impl SensorHealth {
    fn new() -> Self {
        Self {
            last_good_s: None,
            last_raw: None,
            repeats: 0,
            out_of_range: false,
        }
    }

    /// Record a sample; returns true when it may be used.
    fn accept(&mut self, t: f64, raw: [f64; 3], in_range: bool, p: &Params) -> bool {
        let bits = raw.map(f64::to_bits);
        if self.last_raw == Some(bits) {
            self.repeats += 1;
        } else {
            self.repeats = 0;
            self.last_raw = Some(bits);
        }
        self.out_of_range = !in_range;
        let ok = in_range && (self.repeats as f64) < p.frozen_samples;
        if ok {
            self.last_good_s = Some(t);
        }
        ok
    }

    fn validity(&self, t: f64, p: &Params) -> Validity {
        if (self.repeats as f64) >= p.frozen_samples {
            return Validity::Frozen;
        }
        match self.last_good_s {
            None if self.out_of_range => Validity::OutOfRange,
            None => Validity::NoData,
            Some(last) if t - last > p.sensor_timeout_s => {
                if self.out_of_range {
                    Validity::OutOfRange
                } else {
                    Validity::Stale
                }
            }
            Some(_) => Validity::Valid,
        }
    }
}

/// Pitch and gyro bias from the IMU: a two-state Kalman filter (θ, b) driven by the gyro and
/// corrected by the accelerometer's gravity direction when the vehicle is not accelerating.
#[derive(Debug, Clone)]
pub struct PitchEstimator {
    theta: f64,
    bias: f64,
    // Covariance [[p00, p01], [p01, p11]].
    p00: f64,
    p01: f64,
    p11: f64,
    rate: f64,
    rate_filtered: f64,
    initialised: bool,
    health: SensorHealth,
    last_t: Option<f64>,
}

/// What the pitch estimator says.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct PitchEstimate {
    /// Pitch (rad, nose up).
    pub pitch_rad: f64,
    /// Pitch rate, gyro minus estimated bias (rad/s).
    pub rate_rad_s: f64,
    /// Pitch rate through the derivative filter (rad/s).
    pub rate_filtered_rad_s: f64,
    /// Estimated gyro bias (rad/s).
    pub gyro_bias_rad_s: f64,
    /// Can it be used?
    pub validity: Validity,
}

const G: f64 = 9.80665;

impl Default for PitchEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl PitchEstimator {
    /// Uninitialised; the first good sample sets the pitch from the accelerometer.
    pub fn new() -> Self {
        Self {
            theta: 0.0,
            bias: 0.0,
            p00: 1.0,
            p01: 0.0,
            p11: 1e-4,
            rate: 0.0,
            rate_filtered: 0.0,
            initialised: false,
            health: SensorHealth::new(),
            last_t: None,
        }
    }

    /// Update with a sample (or a failed read) at time t.
    pub fn update(&mut self, t: f64, sample: Option<ImuSample>, p: &Params) -> PitchEstimate {
        let dt = self.last_t.map_or(0.0, |last| (t - last).clamp(0.0, 1.0));
        self.last_t = Some(t);
        if let Some(s) = sample {
            let raw = [s.accel_m_s2[0], s.accel_m_s2[1], s.gyro_y_rad_s];
            let finite = raw.iter().all(|v| v.is_finite());
            let in_range = finite
                && s.gyro_y_rad_s.abs() < 35.0
                && s.accel_m_s2.iter().all(|a| a.abs() < 160.0);
            if self.health.accept(t, raw, in_range, p) {
                self.fuse(dt, s, p);
            }
        }
        PitchEstimate {
            pitch_rad: self.theta,
            rate_rad_s: self.rate,
            rate_filtered_rad_s: self.rate_filtered,
            gyro_bias_rad_s: self.bias,
            validity: if self.initialised {
                self.health.validity(t, p)
            } else {
                Validity::NoData
            },
        }
    }

    fn fuse(&mut self, dt: f64, s: ImuSample, p: &Params) {
        let [fx, fz] = s.accel_m_s2;
        // At rest the accelerometer reads g·(sinθ, −cosθ).
        let accel_pitch = fx.atan2(-fz);
        let norm = fx.hypot(fz);
        let accel_usable = (norm - G).abs() < p.est_accel_gate;
        if !self.initialised {
            if !accel_usable {
                return;
            }
            self.theta = accel_pitch;
            self.initialised = true;
        }
        // Predict: θ ← θ + (ω − b) dt, b a random walk.
        let rate = s.gyro_y_rad_s - self.bias;
        self.theta += rate * dt;
        let qg = p.est_gyro_sigma.powi(2) * dt;
        let qb = p.est_bias_sigma.powi(2) * dt;
        let (p00, p01, p11) = (self.p00, self.p01, self.p11);
        self.p00 = p00 - 2.0 * dt * p01 + dt * dt * p11 + qg;
        self.p01 = p01 - dt * p11;
        self.p11 = p11 + qb;
        // Correct with the accelerometer's pitch when it sees only gravity.
        if accel_usable {
            let innovation = wrap_pi(accel_pitch - self.theta);
            let r = p.est_accel_sigma.powi(2);
            let s_inv = 1.0 / (self.p00 + r);
            let (k0, k1) = (self.p00 * s_inv, self.p01 * s_inv);
            self.theta = wrap_pi(self.theta + k0 * innovation);
            self.bias += k1 * innovation;
            let (p00, p01, p11) = (self.p00, self.p01, self.p11);
            self.p00 = (1.0 - k0) * p00;
            self.p01 = (1.0 - k0) * p01;
            self.p11 = p11 - k1 * p01;
        }
        self.rate = s.gyro_y_rad_s - self.bias;
        // First-order filter for the derivative term (PIT_D_TAU).
        let a = if p.pitch_d_tau_s > 0.0 {
            dt / (p.pitch_d_tau_s + dt)
        } else {
            1.0
        };
        self.rate_filtered += a * (self.rate - self.rate_filtered);
    }
}

fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI
}

/// Depth and vertical speed from the pressure sensor.
#[derive(Debug, Clone)]
pub struct DepthEstimator {
    surface_pa: Option<f64>,
    depth: f64,
    rate: f64,
    initialised: bool,
    health: SensorHealth,
    last_t: Option<f64>,
    last_pressure_pa: f64,
}

/// What the depth estimator says.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct DepthEstimate {
    /// Depth below the surface (m, positive down).
    pub depth_m: f64,
    /// Vertical speed (m/s, positive down).
    pub rate_m_s: f64,
    /// Last accepted absolute pressure (Pa).
    pub pressure_pa: f64,
    /// Can it be used?
    pub validity: Validity,
}

impl Default for DepthEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl DepthEstimator {
    /// Uninitialised; the surface pressure is SURF_PA until [`DepthEstimator::tare`].
    pub fn new() -> Self {
        Self {
            surface_pa: None,
            depth: 0.0,
            rate: 0.0,
            initialised: false,
            health: SensorHealth::new(),
            last_t: None,
            last_pressure_pa: 0.0,
        }
    }

    /// Take the last accepted pressure as the surface pressure (call at the surface).
    pub fn tare(&mut self) {
        if self.initialised {
            self.surface_pa = Some(self.last_pressure_pa);
        }
    }

    /// Update with a sample (or a failed read) at time t.
    pub fn update(&mut self, t: f64, sample: Option<PressureSample>, p: &Params) -> DepthEstimate {
        let dt = self.last_t.map_or(0.0, |last| (t - last).clamp(0.0, 1.0));
        self.last_t = Some(t);
        if let Some(s) = sample {
            // 0–30 bar covers the Bar30 (MS5837-30BA); anything else is a broken reading.
            let in_range = s.pressure_pa.is_finite() && (1_000.0..=3.0e6).contains(&s.pressure_pa);
            if self
                .health
                .accept(t, [s.pressure_pa, s.temperature_c, 0.0], in_range, p)
            {
                let surface = self.surface_pa.unwrap_or(p.surface_pa);
                let z = (s.pressure_pa - surface) / (p.water_rho * G);
                if self.initialised && dt > 0.0 {
                    // Critically damped α–β ("fading memory") filter with memory DEP_TAU:
                    // θ = e^(−dt/τ), α = 1 − θ², β = (1 − θ)².
                    let th = (-dt / p.depth_tau_s).exp();
                    let (alpha, beta) = (1.0 - th * th, (1.0 - th).powi(2));
                    let predicted = self.depth + self.rate * dt;
                    let residual = z - predicted;
                    self.depth = predicted + alpha * residual;
                    self.rate += beta * residual / dt;
                } else {
                    self.depth = z;
                    self.initialised = true;
                }
                self.last_pressure_pa = s.pressure_pa;
            }
        }
        DepthEstimate {
            depth_m: self.depth,
            rate_m_s: self.rate,
            pressure_pa: self.last_pressure_pa,
            validity: if self.initialised {
                self.health.validity(t, p)
            } else {
                self.health.validity(t, p).min_no_data()
            },
        }
    }
}

impl Validity {
    fn min_no_data(self) -> Validity {
        match self {
            Validity::OutOfRange | Validity::Frozen => self,
            _ => Validity::NoData,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu_at(theta: f64, gyro: f64) -> ImuSample {
        ImuSample {
            accel_m_s2: [G * theta.sin(), -G * theta.cos()],
            gyro_y_rad_s: gyro,
        }
    }

    #[test]
    fn pitch_follows_a_rotation_and_learns_the_gyro_bias() {
        let p = Params::default();
        let mut est = PitchEstimator::new();
        let bias = 0.01;
        let mut last = None;
        // 0.05 rad/s for 10 s, then still for 200 s, sampled at 50 Hz.
        for k in 0..=10_500 {
            let t = k as f64 * 0.02;
            let rate = if t < 10.0 { 0.05 } else { 0.0 };
            let theta = 0.05 * t.min(10.0);
            // A real IMU is never bit-identical twice: a little dither keeps it from "frozen".
            let dither = if k % 2 == 0 { 1e-5 } else { -1e-5 };
            last = Some(est.update(t, Some(imu_at(theta + dither, rate + bias)), &p));
        }
        let e = last.unwrap();
        assert!(e.validity.is_valid());
        assert!((e.pitch_rad - 0.5).abs() < 1e-3, "{}", e.pitch_rad);
        assert!(
            (e.gyro_bias_rad_s - bias).abs() < 5e-4,
            "bias {}",
            e.gyro_bias_rad_s
        );
        assert!(e.rate_rad_s.abs() < 5e-4);
    }

    #[test]
    fn pitch_goes_stale_then_frozen() {
        let p = Params::default();
        let mut est = PitchEstimator::new();
        est.update(0.0, Some(imu_at(0.1, 0.0)), &p);
        // Reads fail: valid until the timeout, then stale.
        assert!(est.update(1.0, None, &p).validity.is_valid());
        assert_eq!(est.update(2.5, None, &p).validity, Validity::Stale);
        // Identical raw samples: frozen after SENS_FROZEN of them.
        let mut est = PitchEstimator::new();
        let mut v = Validity::NoData;
        for k in 0..150 {
            v = est
                .update(k as f64 * 0.02, Some(imu_at(0.1, 0.0)), &p)
                .validity;
        }
        assert_eq!(v, Validity::Frozen);
    }

    #[test]
    fn depth_from_pressure_in_fresh_and_salt_water() {
        let mut p = Params::default();
        for rho in [1000.0, 1025.0] {
            p.water_rho = rho;
            let mut est = DepthEstimator::new();
            let mut e = None;
            for k in 0..500 {
                let t = k as f64 * 0.02;
                let z = 5.0 + 0.1 * t; // descending at 0.1 m/s
                let pa = p.surface_pa + rho * G * z + if k % 2 == 0 { 0.3 } else { -0.3 };
                e = Some(est.update(
                    t,
                    Some(PressureSample {
                        pressure_pa: pa,
                        temperature_c: 15.0,
                    }),
                    &p,
                ));
            }
            let e = e.unwrap();
            assert!(e.validity.is_valid());
            assert!(
                (e.depth_m - (5.0 + 0.1 * 9.98)).abs() < 0.01,
                "ρ {rho}: {}",
                e.depth_m
            );
            assert!((e.rate_m_s - 0.1).abs() < 0.005, "ρ {rho}: {}", e.rate_m_s);
        }
    }

    #[test]
    fn surface_tare_zeroes_the_depth() {
        let p = Params::default();
        let mut est = DepthEstimator::new();
        let weather = 102_000.0;
        for k in 0..10 {
            est.update(
                k as f64 * 0.02,
                Some(PressureSample {
                    pressure_pa: weather + k as f64 * 0.01,
                    temperature_c: 15.0,
                }),
                &p,
            );
        }
        est.tare();
        let mut e = None;
        for k in 10..300 {
            let pa = weather + 0.09 + 1000.0 * G * 2.0 + k as f64 * 1e-3;
            e = Some(est.update(
                k as f64 * 0.02,
                Some(PressureSample {
                    pressure_pa: pa,
                    temperature_c: 15.0,
                }),
                &p,
            ));
        }
        let e = e.unwrap();
        // With SURF_PA = 101 325 Pa instead of the tare the depth would be 0.07 m deeper.
        assert!((e.depth_m - 2.0).abs() < 0.005, "{}", e.depth_m);
    }

    #[test]
    fn impossible_pressure_is_out_of_range() {
        let p = Params::default();
        let mut est = DepthEstimator::new();
        let e = est.update(
            0.0,
            Some(PressureSample {
                pressure_pa: -5.0,
                temperature_c: 15.0,
            }),
            &p,
        );
        assert_eq!(e.validity, Validity::OutOfRange);
    }
}
