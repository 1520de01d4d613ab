//! The glider flight models as [`ResidualModel`]s: steady-state and dynamic planar flight,
//! compared with the vertical velocity measured from dP/dt.

use super::GliderError;
use super::hydro::{Glide, Hydro};
use super::params::{Family, ParamId};
use super::series::{FlightSeries, central_derivative};
use crate::error::ModelError;
use crate::model::ResidualModel;
use sepiida_model::validate::{
    self,
    End::{Closed, Open},
};

/// Standard atmosphere, Pa: the absolute pressure on free air at the surface.
const ATMOSPHERE_PA: f64 = 101_325.0;

/// Steady-state or dynamic flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// Each sample in steady glide at its own pitch, buoyancy and density.
    Steady,
    /// Planar equations of motion with added mass, integrated over the whole series.
    Dynamic,
}

impl ModelKind {
    /// The name, for tables and the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Steady => "steady",
            ModelKind::Dynamic => "dynamic",
        }
    }
}

/// Settings of the flight models that are not fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct GliderConfig {
    /// Lift/drag law and geometry.
    pub family: Family,
    /// Steady or dynamic.
    pub kind: ModelKind,
    /// Gravity, m/s².
    pub g_m_s2: f64,
    /// Density that converts dP/dt into the measured vertical velocity, kg/m³.
    pub rho0_kg_m3: f64,
    /// Reference temperature of the thermal expansion term, °C.
    pub temperature_ref_c: f64,
    /// Added mass along the body axis, as a fraction of the mass (k1).
    pub added_mass_axial: f64,
    /// Added mass across the body axis, as a fraction of the mass (k2).
    pub added_mass_normal: f64,
    /// Dynamic model: include the rate of change of the added-mass tensor as the pitch turns
    /// (d(M v)/dt = F, so M v̇ = F − Ṁ v), which the momentum of the entrained water requires.
    pub momentum_form: bool,
    /// Dynamic model: longest integration step, s.
    pub max_step_s: f64,
    /// Dynamic model: below this sea pressure the glider is at the surface, Pa; its speed
    /// relaxes to zero there.
    pub surface_pressure_pa: f64,
    /// Dynamic model: time constant of that relaxation, s.
    pub surface_time_constant_s: f64,
}

impl GliderConfig {
    /// gliderflight's settings for a Slocum: g 9.81, ρ0 1024 (dP/dt), k1 0.2, k2 0.92,
    /// surface above 0.5 dbar, 5 s relaxation.
    pub fn slocum(kind: ModelKind) -> Self {
        Self {
            family: Family::slocum(),
            kind,
            g_m_s2: 9.81,
            rho0_kg_m3: 1024.0,
            temperature_ref_c: 15.0,
            added_mass_axial: 0.2,
            added_mass_normal: 0.92,
            momentum_form: false,
            max_step_s: 1.0,
            surface_pressure_pa: 5000.0,
            surface_time_constant_s: 5.0,
        }
    }

    /// The basestation's conventions for a Seaglider (ρ0 1027.5, T_ref 15 °C).
    pub fn seaglider(kind: ModelKind) -> Self {
        Self {
            family: Family::seaglider(),
            rho0_kg_m3: 1027.5,
            ..Self::slocum(kind)
        }
    }

    fn validate(&self) -> Result<(), GliderError> {
        let checks: [(&str, f64, f64, f64, &str); 8] = [
            ("g_m_s2", self.g_m_s2, 1.0, 20.0, "m/s²"),
            ("rho0_kg_m3", self.rho0_kg_m3, 900.0, 1100.0, "kg/m³"),
            (
                "temperature_ref_c",
                self.temperature_ref_c,
                -5.0,
                45.0,
                "°C",
            ),
            ("added_mass_axial", self.added_mass_axial, 0.0, 10.0, ""),
            ("added_mass_normal", self.added_mass_normal, 0.0, 10.0, ""),
            ("max_step_s", self.max_step_s, 1e-3, 60.0, "s"),
            (
                "surface_pressure_pa",
                self.surface_pressure_pa,
                -1e5,
                1e6,
                "Pa",
            ),
            (
                "surface_time_constant_s",
                self.surface_time_constant_s,
                0.1,
                1e4,
                "s",
            ),
        ];
        for (field, v, lo, hi, unit) in checks {
            validate::within(field, v, lo, hi, unit)?;
        }
        match self.family {
            Family::Slocum { area_m2 } => {
                validate::check("area_m2", area_m2, Open(0.0), Open(10.0), "m²")?;
            }
            Family::Seaglider { length_m, hd_s } => {
                validate::check("length_m", length_m, Open(0.0), Open(20.0), "m")?;
                validate::check("hd_s", hd_s, Open(-1.0), Closed(0.0), "")?;
            }
        }
        Ok(())
    }
}

/// Which samples take part in a fit (or a score).
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Shallowest sample, m (sea pressure in dbar, the oceanographers' metre).
    pub depth_min_m: f64,
    /// Deepest sample, m (same convention).
    pub depth_max_m: f64,
    /// Samples with |pitch| below this are left out, rad (0: none); near-level pitch means a
    /// turnaround or a stall, where no glide model holds.
    pub min_abs_pitch_rad: f64,
    /// Samples while the buoyancy engine runs (|dΔV/dt| above `pump_rate_m3_s`) and this long
    /// after it stops are left out, s (0: none).
    pub pump_guard_s: f64,
    /// Rate above which the buoyancy engine counts as running, m³/s.
    pub pump_rate_m3_s: f64,
}

impl Default for Selection {
    /// Everything below 5 m; no pitch or pump mask.
    fn default() -> Self {
        Self {
            depth_min_m: 5.0,
            depth_max_m: f64::INFINITY,
            min_abs_pitch_rad: 0.0,
            pump_guard_s: 0.0,
            pump_rate_m3_s: 5e-7,
        }
    }
}

/// RMS and mean of a set of residuals (model − measured vertical velocity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Number of samples.
    pub n: usize,
    /// Root mean square, m/s.
    pub rms_m_s: f64,
    /// Mean, m/s.
    pub mean_m_s: f64,
}

impl Stats {
    /// Of the given residuals.
    pub fn of(residuals: impl IntoIterator<Item = f64>) -> Stats {
        let (mut n, mut s, mut s2) = (0usize, 0.0, 0.0);
        for r in residuals {
            n += 1;
            s += r;
            s2 += r * r;
        }
        let nf = n.max(1) as f64;
        Stats {
            n,
            rms_m_s: (s2 / nf).sqrt(),
            mean_m_s: s / nf,
        }
    }
}

/// The model's output for one series, sample by sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prediction {
    /// Modelled vertical velocity, m/s, positive up.
    pub w_m_s: Vec<f64>,
    /// Modelled horizontal speed, m/s.
    pub u_m_s: Vec<f64>,
    /// Modelled speed through the water, m/s.
    pub speed_m_s: Vec<f64>,
    /// Modelled angle of attack, rad.
    pub alpha_rad: Vec<f64>,
}

/// One series, prepared: derived inputs and scratch space for the evaluations.
#[derive(Debug, Clone)]
struct Prepared {
    name: String,
    t: Vec<f64>,
    p: Vec<f64>,
    th: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    th_dot: Vec<f64>,
    rho: Vec<f64>,
    dv: Vec<f64>,
    temp: Vec<f64>,
    w_meas: Vec<f64>,
    dv_rate: Vec<f64>,
    // Scratch, written by each evaluation.
    fb: Vec<f64>,
    fdrag: Vec<f64>,
    w: Vec<f64>,
    u: Vec<f64>,
    /// Integration substeps per interval (dynamic model), fixed at the first evaluation so
    /// that the model is a smooth function of the parameters.
    substeps: Vec<u32>,
}

/// Parameter vector decoded into physics.
#[derive(Debug, Clone, Copy)]
struct Physics {
    hydro: Hydro,
    volume: f64,
    mass: f64,
    compress: f64,
    expan: f64,
    air: f64,
    drift_per_s: f64,
}

/// A glider flight model over one or more series, comparing modelled with measured vertical
/// velocity at a chosen set of samples.
#[derive(Debug, Clone)]
pub struct GliderModel {
    config: GliderConfig,
    ids: Vec<ParamId>,
    series: Vec<Prepared>,
    /// (series, sample) of each residual.
    samples: Vec<(usize, usize)>,
    /// Per series: how many samples an evaluation must compute (1 + last residual sample).
    needed: Vec<usize>,
    /// Time origin of the drag drift, s (the first sample of all series).
    t0: f64,
}

impl GliderModel {
    /// A model over `series` (each validated; each integrated on its own by the dynamic
    /// model). No residual samples yet: see [`set_samples`](Self::set_samples).
    pub fn new(series: &[FlightSeries], config: GliderConfig) -> Result<Self, GliderError> {
        config.validate()?;
        if series.is_empty() {
            return Err(GliderError::NoData("no series given".into()));
        }
        let mut prepared = Vec::with_capacity(series.len());
        for s in series {
            s.validate()?;
            let n = s.len();
            let dpdt = central_derivative(&s.time_s, &s.pressure_pa);
            let w_meas = dpdt
                .iter()
                .map(|d| -d / (config.rho0_kg_m3 * config.g_m_s2))
                .collect();
            prepared.push(Prepared {
                name: s.name.clone(),
                t: s.time_s.clone(),
                p: s.pressure_pa.clone(),
                th: s.pitch_rad.clone(),
                cos: s.pitch_rad.iter().map(|t| t.cos()).collect(),
                sin: s.pitch_rad.iter().map(|t| t.sin()).collect(),
                th_dot: central_derivative(&s.time_s, &s.pitch_rad),
                rho: s.density_kg_m3.clone(),
                dv: s.buoyancy_change_m3.clone(),
                temp: s.temperature_c.clone(),
                w_meas,
                dv_rate: central_derivative(&s.time_s, &s.buoyancy_change_m3),
                fb: vec![0.0; n],
                fdrag: vec![1.0; n],
                w: vec![0.0; n],
                u: vec![0.0; n],
                substeps: Vec::new(),
            });
        }
        let t0 = prepared
            .iter()
            .map(|p| p.t[0])
            .fold(f64::INFINITY, f64::min);
        let n = prepared.len();
        Ok(Self {
            ids: config.family.parameter_ids().to_vec(),
            config,
            series: prepared,
            samples: Vec::new(),
            needed: vec![0; n],
            t0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GliderConfig {
        &self.config
    }

    /// The parameters of the model, in the order of its parameter vector.
    pub fn parameter_ids(&self) -> &[ParamId] {
        &self.ids
    }

    /// Number of series.
    pub fn series_count(&self) -> usize {
        self.series.len()
    }

    /// Name of series `s`.
    pub fn series_name(&self, s: usize) -> &str {
        &self.series[s].name
    }

    /// Times of series `s`, s.
    pub fn time_s(&self, s: usize) -> &[f64] {
        &self.series[s].t
    }

    /// Depth of series `s` in the selection's convention (sea pressure in dbar), m.
    pub fn depth_m(&self, s: usize) -> Vec<f64> {
        self.series[s].p.iter().map(|p| p / 1e4).collect()
    }

    /// Measured vertical velocity of series `s` (−dP/dt / (ρ0 g)), m/s.
    pub fn measured_w(&self, s: usize) -> &[f64] {
        &self.series[s].w_meas
    }

    /// The samples a selection keeps: one flag per sample of each series.
    pub fn select(&self, sel: &Selection) -> Vec<Vec<bool>> {
        self.series
            .iter()
            .map(|p| {
                let n = p.t.len();
                // Samples under the pump guard: from each running sample up to `guard` later.
                let mut pumping = vec![false; n];
                if sel.pump_guard_s > 0.0 {
                    let mut until = f64::NEG_INFINITY;
                    for ((flag, &t), &rate) in pumping.iter_mut().zip(&p.t).zip(&p.dv_rate) {
                        if rate.abs() > sel.pump_rate_m3_s {
                            until = t + sel.pump_guard_s;
                        }
                        *flag = t <= until;
                    }
                }
                (0..n)
                    .map(|i| {
                        let depth = p.p[i] / 1e4;
                        depth >= sel.depth_min_m
                            && depth <= sel.depth_max_m
                            && p.th[i].abs() >= sel.min_abs_pitch_rad
                            && !pumping[i]
                    })
                    .collect()
            })
            .collect()
    }

    /// Splits selected samples by time: the first `fraction` of them (rounded up) in the
    /// first set, the rest in the second.
    pub fn split(&self, selected: &[Vec<bool>], fraction: f64) -> (Vec<Vec<bool>>, Vec<Vec<bool>>) {
        let mut all: Vec<(f64, usize, usize)> = Vec::new();
        for (s, flags) in selected.iter().enumerate() {
            for (i, &f) in flags.iter().enumerate() {
                if f {
                    all.push((self.series[s].t[i], s, i));
                }
            }
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let cut = ((all.len() as f64) * fraction.clamp(0.0, 1.0)).ceil() as usize;
        let mut first: Vec<Vec<bool>> = selected.iter().map(|f| vec![false; f.len()]).collect();
        let mut second = first.clone();
        for (k, &(_, s, i)) in all.iter().enumerate() {
            if k < cut {
                first[s][i] = true;
            } else {
                second[s][i] = true;
            }
        }
        (first, second)
    }

    /// Sets the samples whose residuals the model produces.
    pub fn set_samples(&mut self, flags: &[Vec<bool>]) -> Result<(), GliderError> {
        if flags.len() != self.series.len()
            || flags
                .iter()
                .zip(&self.series)
                .any(|(f, s)| f.len() != s.t.len())
        {
            return Err(GliderError::NoData(
                "sample flags do not match the series".into(),
            ));
        }
        self.samples.clear();
        for (s, f) in flags.iter().enumerate() {
            let mut last = 0;
            for (i, &keep) in f.iter().enumerate() {
                if keep {
                    self.samples.push((s, i));
                    last = i + 1;
                }
            }
            self.needed[s] = last;
        }
        if self.samples.is_empty() {
            return Err(GliderError::NoData(
                "no sample is selected (check the depth window and masks against the data)".into(),
            ));
        }
        Ok(())
    }

    /// The (series, sample) pairs of the residuals, in order.
    pub fn samples(&self) -> &[(usize, usize)] {
        &self.samples
    }

    /// Start values for mass and volume from the data: the mass that makes the vehicle
    /// neutral at the median density and pressure of the selected samples with ΔV = 0, or
    /// the volume, whichever is free. `values` is the full parameter vector.
    pub fn neutral_start(&self, values: &mut [f64], mass_free: bool, volume_free: bool) {
        let mut rho = Vec::new();
        let mut p = Vec::new();
        let mut temp = Vec::new();
        for &(s, i) in &self.samples {
            rho.push(self.series[s].rho[i]);
            p.push(self.series[s].p[i]);
            temp.push(self.series[s].temp[i]);
        }
        let (rho, p, temp) = (median(&mut rho), median(&mut p), median(&mut temp));
        let idx = |id: ParamId| self.ids.iter().position(|&x| x == id);
        let (Some(iv), Some(im), Some(ic), Some(ie)) = (
            idx(ParamId::VolumeM3),
            idx(ParamId::MassKg),
            idx(ParamId::CompressPerPa),
            idx(ParamId::ExpanPerK),
        ) else {
            return;
        };
        let factor = (-values[ic] * p + values[ie] * (temp - self.config.temperature_ref_c)).exp();
        if mass_free && !volume_free {
            values[im] = rho * values[iv] * factor;
        } else if volume_free && !mass_free {
            values[iv] = values[im] / (rho * factor);
        }
    }

    fn physics(&self, x: &[f64]) -> Physics {
        let mut ph = Physics {
            hydro: Hydro {
                area: 0.0,
                k: 1.0,
                cl: 0.0,
                c0: 0.0,
                s: 0.0,
                c2: 0.0,
            },
            volume: 0.0,
            mass: 0.0,
            compress: 0.0,
            expan: 0.0,
            air: 0.0,
            drift_per_s: 0.0,
        };
        let (mut ah, mut aw) = (0.0, 0.0);
        for (id, &v) in self.ids.iter().zip(x) {
            match id {
                ParamId::VolumeM3 => ph.volume = v,
                ParamId::MassKg => ph.mass = v,
                ParamId::Cd0 | ParamId::HdB => ph.hydro.c0 = v,
                ParamId::Cd1 | ParamId::HdC => ph.hydro.c2 = v,
                ParamId::Ah => ah = v,
                ParamId::Aw => aw = v,
                ParamId::HdA => ph.hydro.cl = v,
                ParamId::CompressPerPa => ph.compress = v,
                ParamId::ExpanPerK => ph.expan = v,
                ParamId::AirVolumeM3 => ph.air = v,
                ParamId::DragDriftPerDay => ph.drift_per_s = v / 86400.0,
            }
        }
        match self.config.family {
            Family::Slocum { area_m2 } => {
                ph.hydro.area = area_m2;
                ph.hydro.cl = ah + aw;
            }
            Family::Seaglider { length_m, hd_s } => {
                ph.hydro.area = length_m * length_m;
                ph.hydro.k = 180.0 / std::f64::consts::PI;
                ph.hydro.s = hd_s;
            }
        }
        ph
    }

    /// Evaluates the model for parameters `x` over the first `needed[s]` samples of each
    /// series (all samples when `all`), into the series' scratch `w`/`u`.
    fn evaluate(&mut self, x: &[f64], all: bool) -> Result<(), ModelError> {
        let ph = self.physics(x);
        let cfg = self.config.clone();
        let t0 = self.t0;
        for (s, p) in self.series.iter_mut().enumerate() {
            let upto = if all { p.t.len() } else { self.needed[s] };
            if upto == 0 {
                continue;
            }
            for i in 0..p.t.len() {
                let v = (ph.volume + p.dv[i])
                    * (-ph.compress * p.p[i] + ph.expan * (p.temp[i] - cfg.temperature_ref_c))
                        .exp()
                    + ph.air * ATMOSPHERE_PA / (ATMOSPHERE_PA + p.p[i].max(0.0));
                p.fb[i] = cfg.g_m_s2 * (p.rho[i] * v - ph.mass);
                p.fdrag[i] = (1.0 + ph.drift_per_s * (p.t[i] - t0)).max(0.01);
            }
            match cfg.kind {
                ModelKind::Steady => {
                    for i in 0..upto {
                        let g = ph.hydro.steady(p.th[i], p.fb[i], p.rho[i], p.fdrag[i]);
                        p.w[i] = g.w();
                        p.u[i] = g.speed * g.path.cos();
                    }
                }
                ModelKind::Dynamic => integrate(p, &ph, &cfg, upto)?,
            }
        }
        Ok(())
    }

    /// The model's output over every sample of every series, for parameters `x`.
    pub fn predict(&mut self, x: &[f64]) -> Result<Vec<Prediction>, ModelError> {
        self.evaluate(x, true)?;
        Ok(self
            .series
            .iter()
            .map(|p| {
                let n = p.t.len();
                let mut out = Prediction {
                    w_m_s: p.w.clone(),
                    u_m_s: p.u.clone(),
                    speed_m_s: Vec::with_capacity(n),
                    alpha_rad: Vec::with_capacity(n),
                };
                for i in 0..n {
                    let (u, w) = (p.u[i], p.w[i]);
                    out.speed_m_s.push((u * u + w * w).sqrt());
                    out.alpha_rad.push(if u == 0.0 && w == 0.0 {
                        0.0
                    } else {
                        wrap(p.th[i] - w.atan2(u))
                    });
                }
                out
            })
            .collect())
    }

    /// Residual statistics (model − measured) of predictions over flagged samples.
    pub fn stats(&self, predictions: &[Prediction], flags: &[Vec<bool>]) -> Stats {
        let mut r = Vec::new();
        for (s, (pred, f)) in predictions.iter().zip(flags).enumerate() {
            for (i, &keep) in f.iter().enumerate() {
                if keep {
                    r.push(pred.w_m_s[i] - self.series[s].w_meas[i]);
                }
            }
        }
        Stats::of(r)
    }
}

/// Wraps an angle into (−π, π].
fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut a = a % tau;
    if a > std::f64::consts::PI {
        a -= tau;
    } else if a <= -std::f64::consts::PI {
        a += tau;
    }
    a
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Inputs of the equations of motion at one instant.
#[derive(Debug, Clone, Copy)]
struct Inputs {
    cos: f64,
    sin: f64,
    th_dot: f64,
    rho: f64,
    fb: f64,
    fdrag: f64,
    surface: bool,
}

/// Accelerations (u̇, ẇ) of the planar glider: (m + M_a(θ)) v̇ = F − Ṁ_a v (the last term
/// with the momentum form), with M_a = k1 m e1e1ᵀ + k2 m e2e2ᵀ in the body axes e1 (nose),
/// e2 (normal), and F lift, drag and net buoyancy.
#[inline]
fn accel(u: f64, w: f64, inp: &Inputs, ph: &Physics, cfg: &GliderConfig) -> (f64, f64) {
    if inp.surface {
        let k = 1.0 / cfg.surface_time_constant_s;
        return (-u * k, -w * k);
    }
    let u2 = u * u + w * w;
    let (mut fx, mut fz) = (0.0, inp.fb);
    if u2 > 1e-18 {
        let speed = u2.sqrt();
        let (cg, sg) = (u / speed, w / speed);
        // α = θ − γ, γ the direction of motion.
        let alpha = (inp.sin * cg - inp.cos * sg).atan2(inp.cos * cg + inp.sin * sg);
        let (lift, drag) = ph.hydro.lift_drag(inp.rho, u2, alpha, inp.fdrag);
        fx += -drag * cg - lift * sg;
        fz += -drag * sg + lift * cg;
    }
    let (c, s) = (inp.cos, inp.sin);
    let m1 = cfg.added_mass_axial * ph.mass;
    let m2 = cfg.added_mass_normal * ph.mass;
    // Components along the body axes e1 = (c, s), e2 = (−s, c).
    let mut f1 = c * fx + s * fz;
    let mut f2 = -s * fx + c * fz;
    if cfg.momentum_form {
        // Ṁ_a = θ̇ (m1 − m2)(e1 e2ᵀ + e2 e1ᵀ): its product with v, in body components.
        let v1 = c * u + s * w;
        let v2 = -s * u + c * w;
        let k = inp.th_dot * (m1 - m2);
        f1 -= k * v2;
        f2 -= k * v1;
    }
    let a1 = f1 / (ph.mass + m1);
    let a2 = f2 / (ph.mass + m2);
    (c * a1 - s * a2, s * a1 + c * a2)
}

/// Linear interpolation of the inputs at fraction `tau` of interval `i`.
#[inline]
fn inputs_at(p: &Prepared, i: usize, tau: f64, cfg: &GliderConfig) -> Inputs {
    let j = (i + 1).min(p.t.len() - 1);
    let lerp = |a: &[f64]| a[i] + (a[j] - a[i]) * tau;
    // The pitch direction (cos θ, sin θ) interpolated on the unit circle (normalised linear
    // interpolation): between samples a few degrees apart it differs from interpolating θ
    // by far less than the pitch sensor's resolution, and it needs no trigonometry.
    let (c, s) = (lerp(&p.cos), lerp(&p.sin));
    let norm = 1.0 / (c * c + s * s).sqrt();
    Inputs {
        cos: c * norm,
        sin: s * norm,
        th_dot: lerp(&p.th_dot),
        rho: lerp(&p.rho),
        fb: lerp(&p.fb),
        fdrag: lerp(&p.fdrag),
        surface: lerp(&p.p) < cfg.surface_pressure_pa,
    }
}

/// Integrates the dynamic model with classical RK4 over samples `0..upto`, the inputs
/// linear in time between samples, starting from the steady glide of the first sample (at
/// rest at the surface).
fn integrate(
    p: &mut Prepared,
    ph: &Physics,
    cfg: &GliderConfig,
    upto: usize,
) -> Result<(), ModelError> {
    let n = p.t.len();
    if p.substeps.len() != n.saturating_sub(1) {
        plan_substeps(p, ph, cfg);
    }
    let start = inputs_at(p, 0, 0.0, cfg);
    let (mut u, mut w) = if start.surface {
        (0.0, 0.0)
    } else {
        let g: Glide = ph.hydro.steady(p.th[0], p.fb[0], p.rho[0], p.fdrag[0]);
        (g.speed * g.path.cos(), g.w())
    };
    p.u[0] = u;
    p.w[0] = w;
    for i in 0..upto.saturating_sub(1) {
        let ns = p.substeps[i];
        let h = (p.t[i + 1] - p.t[i]) / f64::from(ns);
        let mut a = inputs_at(p, i, 0.0, cfg);
        for k in 0..ns {
            let tau0 = f64::from(k) / f64::from(ns);
            let tau1 = f64::from(k + 1) / f64::from(ns);
            let mid = inputs_at(p, i, 0.5 * (tau0 + tau1), cfg);
            let b = inputs_at(p, i, tau1, cfg);
            let (k1u, k1w) = accel(u, w, &a, ph, cfg);
            let (k2u, k2w) = accel(u + 0.5 * h * k1u, w + 0.5 * h * k1w, &mid, ph, cfg);
            let (k3u, k3w) = accel(u + 0.5 * h * k2u, w + 0.5 * h * k2w, &mid, ph, cfg);
            let (k4u, k4w) = accel(u + h * k3u, w + h * k3w, &b, ph, cfg);
            u += h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
            w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
            a = b;
        }
        if !(u.is_finite() && w.is_finite()) || u * u + w * w > 100.0 {
            return Err(ModelError::new(format!(
                "{}: the dynamic model diverged at t = {:.1} s (speed {:.3} m/s); the parameters are unphysical or max_step_s is too long",
                p.name,
                p.t[i + 1],
                (u * u + w * w).sqrt()
            )));
        }
        p.u[i + 1] = u;
        p.w[i + 1] = w;
    }
    Ok(())
}

/// Substeps per interval: at most `max_step_s` long, and short enough that λh ≤ 2 (inside RK4's stability limit of 2.8) for the
/// fastest mode of the linearised equations, λ ≈ ρ A U (c_L k + 2 c_0) / (m(1 + min(k1, k2)))
/// with U 1.5× the fastest steady glide of the series (at least 0.3 m/s). Fixed once, at the
/// first evaluation, so that the integration is the same smooth function of the parameters
/// for every evaluation of a fit.
fn plan_substeps(p: &mut Prepared, ph: &Physics, cfg: &GliderConfig) {
    let n = p.t.len();
    let mut umax: f64 = 0.3;
    for i in 0..n {
        let g = ph.hydro.steady(p.th[i], p.fb[i], p.rho[i], p.fdrag[i]);
        umax = umax.max(1.5 * g.speed);
    }
    let rho = p.rho.iter().cloned().fold(1000.0, f64::max);
    let kmin = cfg.added_mass_axial.min(cfg.added_mass_normal);
    let m = ph.mass.max(1e-3);
    let lambda = rho * ph.hydro.area * umax * (ph.hydro.cl * ph.hydro.k + 2.0 * ph.hydro.c0)
        / (m * (1.0 + kmin));
    let h = cfg.max_step_s.min(2.0 / lambda.max(1e-9));
    p.substeps = (0..n - 1)
        .map(|i| (((p.t[i + 1] - p.t[i]) / h).ceil() as u32).clamp(1, 100_000))
        .collect();
}

impl ResidualModel for GliderModel {
    fn parameter_count(&self) -> usize {
        self.ids.len()
    }

    fn residual_count(&self) -> usize {
        self.samples.len()
    }

    fn residuals(&mut self, params: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        self.evaluate(params, false)?;
        for (o, &(s, i)) in out.iter_mut().zip(&self.samples) {
            let p = &self.series[s];
            *o = p.w[i] - p.w_meas[i];
        }
        Ok(())
    }
}
