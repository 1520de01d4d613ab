//! A whole glider fit as the user asks for it: the settings of `sepiida ident glider` (and of
//! `sepiida.ident_glider` in Python) turned into a parameter list, a model configuration and
//! sample masks, the fit, and its predictions and residual statistics.
//!
//! Both front ends call [`fit_glider`] with the same [`GliderFitSettings`], so they give the
//! same numbers to the last digit. No I/O here: the series come from
//! [`files`](super::files) (Slocum and Seaglider files) or from the caller's arrays.

use std::time::Instant;

use sepiida_model::validate::Invalid;
use thiserror::Error;

use super::GliderError;
use super::model::{GliderConfig, GliderModel, ModelKind, Prediction, Selection, Stats};
use super::params::{Family, ParamId, default_parameters};
use super::series::FlightSeries;
use crate::error::{FitError, ModelError, SettingError};
use crate::fit::{FitOptions, FitReport, fit};
use crate::param::Parameter;

/// Which part of the data the fit uses when the data are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    /// Fit the earlier part, score the later.
    First,
    /// Fit the later part, score the earlier.
    Second,
}

/// What a Seaglider's basestation stored about its own flight model (its `sg_cal_*` values),
/// in SI units: the start of a Seaglider fit and the geometry of its lift/drag law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasestationValues {
    /// Vehicle mass, kg.
    pub mass_kg: f64,
    /// Lift coefficient, per degree.
    pub hd_a: f64,
    /// Parasitic drag coefficient.
    pub hd_b: f64,
    /// Induced drag coefficient, per degree².
    pub hd_c: f64,
    /// Exponent of the dynamic pressure in the parasitic drag.
    pub hd_s: f64,
    /// Hull compressibility, per Pa.
    pub compress_per_pa: f64,
    /// Thermal expansion, per K.
    pub expan_per_k: f64,
    /// Density that converts dP/dt into vertical velocity, kg/m³.
    pub rho0_kg_m3: f64,
    /// Reference temperature of the thermal expansion, °C.
    pub temperature_ref_c: f64,
    /// Displaced volume at ΔV = 0, p = 0, T = T_ref, m³, when the file has the constants.
    pub volume0_m3: Option<f64>,
    /// Hull length of the lift/drag law, m, when stored.
    pub length_m: Option<f64>,
}

/// Which glider flew the series, with what its files say about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Glider {
    /// A Slocum (gliderflight's lift/drag form; volume 60 L at 1024 kg/m³ to fit the mass
    /// against, as gliderflight does).
    Slocum,
    /// A Seaglider (the basestation's lift/drag form). With the basestation's values, the fit
    /// starts from them and fits the volume with the mass fixed at the stored mass; without,
    /// from the family's defaults (mass, hd_a and hd_b free).
    Seaglider(Option<BasestationValues>),
}

impl Glider {
    /// The lift/drag family with its geometry (the basestation's hull length and hd_s when
    /// known).
    pub fn family(&self) -> Family {
        match self {
            Glider::Slocum => Family::slocum(),
            Glider::Seaglider(None) => Family::seaglider(),
            Glider::Seaglider(Some(b)) => Family::Seaglider {
                length_m: b.length_m.unwrap_or(1.8),
                hd_s: b.hd_s,
            },
        }
    }

    /// The basestation's values, for a Seaglider whose files had them.
    pub fn basestation(&self) -> Option<&BasestationValues> {
        match self {
            Glider::Seaglider(b) => b.as_ref(),
            Glider::Slocum => None,
        }
    }
}

/// Everything the user chooses about a glider fit; the defaults are the command line's.
#[derive(Debug, Clone, PartialEq)]
pub struct GliderFitSettings {
    /// Steady or dynamic flight model.
    pub model: ModelKind,
    /// The free parameters (all others fixed); `None`: the family's defaults.
    pub free: Option<Vec<ParamId>>,
    /// Parameters fixed at values (SI units).
    pub fix: Vec<(ParamId, f64)>,
    /// Start values of free parameters (SI units).
    pub start: Vec<(ParamId, f64)>,
    /// Bounds of parameters (either may be infinite).
    pub bound: Vec<(ParamId, f64, f64)>,
    /// Depth window of the fitted samples, m (sea pressure in dbar).
    pub depth: (f64, f64),
    /// Depth window of the scored samples; `None`: the `depth` window.
    pub score_depth: Option<(f64, f64)>,
    /// Samples with |pitch| below this are left out of the fit, degrees.
    pub min_pitch_deg: f64,
    /// Samples while the buoyancy engine runs and this long after are left out, s.
    pub pump_guard_s: f64,
    /// Fraction (by time) of the scored samples in the fitted part; with `fit_half`, 0.5
    /// when `None`.
    pub split: Option<f64>,
    /// Which part is fitted when the data are split (the first when `None`).
    pub fit_half: Option<Half>,
    /// Added mass along and across the body axis, fractions of the mass (dynamic model).
    pub added_mass: (f64, f64),
    /// Dynamic model: include the turning of the added-mass tensor (M v̇ = F − Ṁ v).
    pub momentum: bool,
    /// Density that converts dP/dt into vertical velocity, kg/m³; `None`: Slocum 1024, a
    /// Seaglider its basestation's (1027.5 without).
    pub rho0: Option<f64>,
    /// Series are cut where samples are more than this far apart, s (used where series are
    /// made: [`FlightSeries::usable_pieces`]).
    pub max_gap_s: f64,
}

impl Default for GliderFitSettings {
    fn default() -> Self {
        Self {
            model: ModelKind::Steady,
            free: None,
            fix: Vec::new(),
            start: Vec::new(),
            bound: Vec::new(),
            depth: (5.0, f64::INFINITY),
            score_depth: None,
            min_pitch_deg: 0.0,
            pump_guard_s: 0.0,
            split: None,
            fit_half: None,
            added_mass: (0.2, 0.92),
            momentum: false,
            rho0: None,
            max_gap_s: 60.0,
        }
    }
}

/// The parameter of `family` with this name or alias; the error names the setting it was
/// given to and lists the family's parameters.
pub fn parameter_named(
    setting: &'static str,
    name: &str,
    family: &Family,
) -> Result<ParamId, SettingError> {
    let names: Vec<&str> = family.parameter_ids().iter().map(|p| p.name()).collect();
    let unknown = || SettingError(Invalid::one_of(setting, name, &names));
    let id = ParamId::parse(name).ok_or_else(unknown)?;
    if !family.parameter_ids().contains(&id) {
        return Err(SettingError(
            Invalid::one_of(setting, name, &names)
                .because(format!("the parameters of the {} model", family.name())),
        ));
    }
    Ok(id)
}

fn check_window(setting: &'static str, (lo, hi): (f64, f64)) -> Result<(), SettingError> {
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return Err(SettingError(window_refused(
            setting,
            &format!("{lo}..{hi}"),
        )));
    }
    Ok(())
}

/// A depth window that is not MIN..MAX with MIN < MAX, for the library and the command line.
pub fn window_refused(key: &str, written: &str) -> Invalid {
    Invalid::new(key, written, "MIN..MAX with MIN < MAX, in m")
        .because("either side may be left open, e.g. 10..30 or 5..")
}

impl GliderFitSettings {
    /// Checks every setting that needs no data (the parameters of `family`, the windows and
    /// the ranges); the error names the setting and the allowed range.
    pub fn validate(&self, family: &Family) -> Result<(), SettingError> {
        let ids = family.parameter_ids();
        let foreign = self
            .free
            .iter()
            .flatten()
            .map(|id| ("free", *id))
            .chain(self.fix.iter().map(|(id, _)| ("fix", *id)))
            .chain(self.start.iter().map(|(id, _)| ("start", *id)))
            .chain(self.bound.iter().map(|(id, _, _)| ("bound", *id)))
            .find(|(_, id)| !ids.contains(id));
        if let Some((setting, id)) = foreign {
            parameter_named(setting, id.name(), family)?;
        }
        if let Some(free) = &self.free
            && free.iter().all(|id| self.fix.iter().any(|(f, _)| f == id))
        {
            let names: Vec<&str> = free.iter().map(|id| id.name()).collect();
            return Err(SettingError(Invalid::new(
                "free",
                format!("{names:?}"),
                "at least one parameter that is not also fixed",
            )));
        }
        check_window("depth", self.depth)?;
        if let Some(w) = self.score_depth {
            check_window("score_depth", w)?;
        }
        use sepiida_model::validate::{End, check, within};
        let unbounded = End::Open(f64::INFINITY);
        within("min_pitch_deg", self.min_pitch_deg, 0.0, 90.0, "deg")?;
        check(
            "pump_guard_s",
            self.pump_guard_s,
            End::Closed(0.0),
            unbounded,
            "s",
        )?;
        check("max_gap_s", self.max_gap_s, End::Open(0.0), unbounded, "s")?;
        if let Some(f) = self.split {
            check("split", f, End::Open(0.0), End::Open(1.0), "")
                .map_err(|e| e.because("the fitted share of the samples, e.g. 0.5"))?;
        }
        if let Some(r) = self.rho0 {
            within("rho0", r, 900.0, 1100.0, "kg/m³")?;
        }
        Ok(())
    }

    /// The split as (fraction, half), when the data are split.
    pub fn split_half(&self) -> Option<(f64, Half)> {
        match (self.split, self.fit_half) {
            (None, None) => None,
            (f, half) => Some((f.unwrap_or(0.5), half.unwrap_or(Half::First))),
        }
    }

    /// The model configuration for `glider`: its family's conventions, the basestation's
    /// density and reference temperature for a Seaglider, then these settings.
    pub fn config(&self, glider: &Glider) -> GliderConfig {
        let mut config = match glider {
            Glider::Slocum => GliderConfig::slocum(self.model),
            Glider::Seaglider(b) => {
                let mut c = GliderConfig::seaglider(self.model);
                c.family = glider.family();
                if let Some(b) = b {
                    c.rho0_kg_m3 = b.rho0_kg_m3;
                    c.temperature_ref_c = b.temperature_ref_c;
                }
                c
            }
        };
        if let Some(r) = self.rho0 {
            config.rho0_kg_m3 = r;
        }
        (config.added_mass_axial, config.added_mass_normal) = self.added_mass;
        config.momentum_form = self.momentum;
        config
    }

    /// The parameter list: the family's defaults, the Slocum volume or the basestation's
    /// values, then these settings. Returns it with the parameters whose value the user gave
    /// (those keep it; the others of mass and volume may start from the data).
    pub fn parameters(
        &self,
        glider: &Glider,
    ) -> Result<(Vec<Parameter>, Vec<ParamId>), GliderFitError> {
        let params = self.assigned_parameters(glider)?;
        if !params.iter().any(|p| p.free) {
            return Err(GliderFitError::Setting(SettingError(Invalid::new(
                "free",
                "[]",
                "at least one parameter",
            ))));
        }
        let explicit = self
            .fix
            .iter()
            .chain(&self.start)
            .map(|(id, _)| *id)
            .collect();
        Ok((params, explicit))
    }

    /// [`parameters`](Self::parameters) without the demand for a free one.
    fn assigned_parameters(&self, glider: &Glider) -> Result<Vec<Parameter>, GliderFitError> {
        let family = glider.family();
        let ids = family.parameter_ids();
        let mut params = default_parameters(&family);
        let idx = |id: ParamId| ids.iter().position(|&x| x == id).expect("family parameter");
        match glider {
            Glider::Slocum => {
                // gliderflight's volume for a 60-litre Slocum: the mass is fitted against it.
                params[idx(ParamId::VolumeM3)].value = 60.0 / 1024.0;
            }
            Glider::Seaglider(None) => {}
            Glider::Seaglider(Some(b)) => {
                for (id, v) in [
                    (ParamId::MassKg, Some(b.mass_kg)),
                    (ParamId::HdA, Some(b.hd_a)),
                    (ParamId::HdB, Some(b.hd_b)),
                    (ParamId::HdC, Some(b.hd_c)),
                    (ParamId::CompressPerPa, Some(b.compress_per_pa)),
                    (ParamId::ExpanPerK, Some(b.expan_per_k)),
                    (ParamId::VolumeM3, b.volume0_m3),
                ] {
                    if let Some(v) = v.filter(|v| v.is_finite()) {
                        let p = &mut params[idx(id)];
                        p.value = v.clamp(p.lower, p.upper);
                    }
                }
                params[idx(ParamId::MassKg)].free = false;
                params[idx(ParamId::VolumeM3)].free = true;
            }
        }
        if let Some(free) = &self.free {
            for (p, id) in params.iter_mut().zip(ids) {
                p.free = free.contains(id);
            }
        }
        for &(id, v) in &self.fix {
            let p = &mut params[idx(id)];
            p.free = false;
            p.value = v;
        }
        for &(id, v) in &self.start {
            params[idx(id)].value = v;
        }
        for &(id, lo, hi) in &self.bound {
            let p = &mut params[idx(id)];
            p.lower = lo;
            p.upper = hi;
        }
        for p in &params {
            p.validate().map_err(GliderFitError::Parameters)?;
        }
        Ok(params)
    }
}

/// Why a glider fit could not be made. [`is_bad_input`](Self::is_bad_input) tells the user's
/// mistakes (settings, parameters, data) from a fit that failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GliderFitError {
    /// A setting is out of range.
    #[error(transparent)]
    Setting(#[from] SettingError),
    /// The parameters' numbers are inconsistent (a start outside the bounds, …).
    #[error("the parameters: {0}")]
    Parameters(FitError),
    /// The series or the model configuration cannot be fitted.
    #[error(transparent)]
    Data(#[from] GliderError),
    /// The selection leaves nothing to fit.
    #[error("the fitted samples: {0}")]
    Samples(GliderError),
    /// The fit could not be made.
    #[error("the fit: {0}")]
    Fit(FitError),
    /// The model fails at the fitted values.
    #[error("the fitted model: {0}")]
    Predict(ModelError),
}

impl GliderFitError {
    /// Whether the user's input is at fault (rather than the fit itself).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, GliderFitError::Fit(_) | GliderFitError::Predict(_))
    }
}

/// A finished glider fit: the model with its series, the fit's report, the predictions at
/// the fitted values and the residual statistics on the fitted and the scored samples.
#[derive(Debug, Clone)]
pub struct GliderFit {
    /// The model configuration.
    pub config: GliderConfig,
    /// The model over the series (its residual samples: the fitted ones).
    pub model: GliderModel,
    /// The fit: parameters with standard errors, correlations, constraint verdict.
    pub report: FitReport,
    /// The model at the fitted values, per series, every sample.
    pub predictions: Vec<Prediction>,
    /// Per series, per sample: fitted.
    pub fit_flags: Vec<Vec<bool>>,
    /// Per series, per sample: scored (the held-out samples with a split; else the fitted).
    pub score_flags: Vec<Vec<bool>>,
    /// Residual (model − measured w) on the fitted samples.
    pub fit_stats: Stats,
    /// Residual on the scored samples.
    pub score_stats: Stats,
    /// Whether the scored samples are held out of the fit.
    pub held_out: bool,
    /// With a split: the time of the first scored sample of the second part, s.
    pub cut_time_s: Option<f64>,
    /// Wall time of the minimiser, s.
    pub fit_seconds: f64,
}

/// Fits the glider flight model to `series` (validated here) as `settings` ask.
pub fn fit_glider(
    series: &[FlightSeries],
    glider: &Glider,
    settings: &GliderFitSettings,
) -> Result<GliderFit, GliderFitError> {
    settings.validate(&glider.family())?;
    let config = settings.config(glider);
    let (mut params, explicit) = settings.parameters(glider)?;
    let mut model = GliderModel::new(series, config.clone())?;
    let (dmin, dmax) = settings.depth;
    let (smin, smax) = settings.score_depth.unwrap_or(settings.depth);
    let fit_selection = Selection {
        depth_min_m: dmin,
        depth_max_m: dmax,
        min_abs_pitch_rad: settings.min_pitch_deg.to_radians(),
        pump_guard_s: settings.pump_guard_s,
        ..Selection::default()
    };
    let score_selection = Selection {
        depth_min_m: smin,
        depth_max_m: smax,
        ..Selection::default()
    };
    let fit_flags_all = model.select(&fit_selection);
    let score_flags_all = model.select(&score_selection);
    // With a split, the cut is placed in the scored samples (so that every model is scored on
    // the same held-out samples whatever its fit mask), and the fit takes its own selection
    // on the other side of the cut.
    let split = settings.split_half();
    let (fit_flags, score_flags, cut_time_s) = match split {
        None => (fit_flags_all.clone(), fit_flags_all.clone(), None),
        Some((fraction, half)) => {
            let (first, second) = model.split(&score_flags_all, fraction);
            let cut = (0..model.series_count())
                .flat_map(|s| {
                    let t = model.time_s(s);
                    second[s]
                        .iter()
                        .zip(t)
                        .filter(|(f, _)| **f)
                        .map(|(_, &t)| t)
                        .collect::<Vec<_>>()
                })
                .fold(f64::INFINITY, f64::min);
            let fit: Vec<Vec<bool>> = (0..model.series_count())
                .map(|s| {
                    let t = model.time_s(s);
                    fit_flags_all[s]
                        .iter()
                        .zip(t)
                        .map(|(&f, &t)| f && ((t < cut) == (half == Half::First)))
                        .collect()
                })
                .collect();
            let score = if half == Half::First { second } else { first };
            (fit, score, Some(cut))
        }
    };
    model
        .set_samples(&fit_flags)
        .map_err(GliderFitError::Samples)?;
    // Start values of mass or volume from the data, unless the user or the basestation gave one.
    let mut values: Vec<f64> = params.iter().map(|p| p.value).collect();
    let ids = config.family.parameter_ids();
    let is_free = |id: ParamId| {
        ids.iter()
            .position(|&x| x == id)
            .is_some_and(|j| params[j].free && !explicit.contains(&id))
    };
    let (mass_free, volume_free) = (is_free(ParamId::MassKg), is_free(ParamId::VolumeM3));
    let basestation_volume = glider.basestation().is_some_and(|b| b.volume0_m3.is_some());
    if mass_free || (volume_free && !basestation_volume) {
        model.neutral_start(&mut values, mass_free, volume_free && !basestation_volume);
    }
    for (p, v) in params.iter_mut().zip(&values) {
        p.value = v.clamp(p.lower, p.upper);
    }

    let started = Instant::now();
    let report =
        fit(&mut model, &params, None, &FitOptions::default()).map_err(GliderFitError::Fit)?;
    let fit_seconds = started.elapsed().as_secs_f64();
    let predictions = model
        .predict(&report.values())
        .map_err(GliderFitError::Predict)?;
    let fit_stats = model.stats(&predictions, &fit_flags);
    let score_stats = model.stats(&predictions, &score_flags);
    Ok(GliderFit {
        config,
        model,
        report,
        predictions,
        fit_flags,
        score_flags,
        fit_stats,
        score_stats,
        held_out: split.is_some(),
        cut_time_s,
        fit_seconds,
    })
}

/// The model's output at given parameter values, without a fit: the parameters a fit would
/// start from (the family's defaults, the Slocum volume or the basestation's values) with the
/// settings' `fix` and `start` values and bounds. The forward model the fit uses, for
/// synthesising data and checking a fit by hand.
pub fn predict_glider(
    series: &[FlightSeries],
    glider: &Glider,
    settings: &GliderFitSettings,
) -> Result<(GliderModel, Vec<Prediction>), GliderFitError> {
    settings.validate(&glider.family())?;
    let config = settings.config(glider);
    let params = settings.assigned_parameters(glider)?;
    let values: Vec<f64> = params.iter().map(|p| p.value).collect();
    let mut model = GliderModel::new(series, config)?;
    let predictions = model.predict(&values).map_err(GliderFitError::Predict)?;
    Ok((model, predictions))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(s: &GliderFitSettings) -> String {
        s.validate(&Family::slocum()).unwrap_err().to_string()
    }

    #[test]
    fn settings_out_of_range_name_the_setting_the_value_and_the_range() {
        let base = GliderFitSettings::default();
        base.validate(&Family::slocum()).unwrap();
        for (s, needles) in [
            (
                GliderFitSettings {
                    min_pitch_deg: 120.0,
                    ..base.clone()
                },
                vec!["`min_pitch_deg` = 120 is not allowed: [0, 90] deg"],
            ),
            (
                GliderFitSettings {
                    split: Some(1.5),
                    ..base.clone()
                },
                vec![
                    "`split` = 1.5 is not allowed: (0, 1) (the fitted share of the samples, e.g. 0.5)",
                ],
            ),
            (
                GliderFitSettings {
                    depth: (30.0, 10.0),
                    ..base.clone()
                },
                vec![
                    "`depth` = 30..10 is not allowed: MIN..MAX with MIN < MAX, in m (either side may be left open, e.g. 10..30 or 5..)",
                ],
            ),
            (
                GliderFitSettings {
                    rho0: Some(2000.0),
                    ..base.clone()
                },
                vec!["`rho0` = 2000 is not allowed: [900, 1100] kg/m³"],
            ),
            (
                GliderFitSettings {
                    max_gap_s: 0.0,
                    ..base.clone()
                },
                vec!["`max_gap_s` = 0 is not allowed: (0, ∞) s"],
            ),
            (
                GliderFitSettings {
                    free: Some(vec![ParamId::Cd0]),
                    fix: vec![(ParamId::Cd0, 0.1)],
                    ..base.clone()
                },
                vec![
                    "`free` = [\"cd0\"] is not allowed: at least one parameter that is not also fixed",
                ],
            ),
            (
                GliderFitSettings {
                    free: Some(vec![ParamId::HdA]),
                    ..base.clone()
                },
                vec![
                    "`free` = \"hd_a\" is not allowed: one of \"",
                    "\"cd0\"",
                    "(the parameters of the Slocum (gliderflight lift/drag form) model)",
                ],
            ),
        ] {
            let m = message(&s);
            for n in needles {
                assert!(m.contains(n), "{m}");
            }
        }
    }

    #[test]
    fn names_resolve_for_the_family_only() {
        let f = Family::seaglider();
        assert_eq!(parameter_named("fix", "volume", &f), Ok(ParamId::VolumeM3));
        let e = parameter_named("fix", "cd0", &f).unwrap_err();
        assert_eq!(e.setting(), "fix");
        assert!(
            e.to_string()
                .ends_with("(the parameters of the Seaglider (basestation lift/drag form) model)"),
            "{e}"
        );
        let e = parameter_named("free", "wings", &f)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`free` = \"wings\" is not allowed: one of \"volume_m3\""),
            "{e}"
        );
    }

    #[test]
    fn a_seaglider_with_its_basestation_fits_the_volume_against_its_mass() {
        let b = BasestationValues {
            mass_kg: 52.0,
            hd_a: 0.004,
            hd_b: 0.01,
            hd_c: 1e-5,
            hd_s: -0.25,
            compress_per_pa: 4e-10,
            expan_per_k: 7e-5,
            rho0_kg_m3: 1027.5,
            temperature_ref_c: 12.0,
            volume0_m3: Some(0.0505),
            length_m: Some(2.0),
        };
        let glider = Glider::Seaglider(Some(b));
        let s = GliderFitSettings::default();
        let (params, explicit) = s.parameters(&glider).unwrap();
        assert!(explicit.is_empty());
        let get = |n: &str| params.iter().find(|p| p.name == n).unwrap();
        assert_eq!((get("mass_kg").value, get("mass_kg").free), (52.0, false));
        assert_eq!(
            (get("volume_m3").value, get("volume_m3").free),
            (0.0505, true)
        );
        assert_eq!(get("expan_per_k").value, 7e-5);
        let c = s.config(&glider);
        assert_eq!(
            c.family,
            Family::Seaglider {
                length_m: 2.0,
                hd_s: -0.25
            }
        );
        assert_eq!((c.rho0_kg_m3, c.temperature_ref_c), (1027.5, 12.0));
        // A Slocum: gliderflight's 60-litre volume, fixed; mass and Cd0 free.
        let (params, _) = s.parameters(&Glider::Slocum).unwrap();
        let free: Vec<&str> = params
            .iter()
            .filter(|p| p.free)
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(free, ["mass_kg", "cd0"]);
        assert_eq!(params[0].value, 60.0 / 1024.0);
    }

    #[test]
    fn a_split_defaults_to_half_and_to_the_first_part() {
        let s = GliderFitSettings {
            fit_half: Some(Half::Second),
            ..GliderFitSettings::default()
        };
        assert_eq!(s.split_half(), Some((0.5, Half::Second)));
        let s = GliderFitSettings {
            split: Some(0.3),
            ..GliderFitSettings::default()
        };
        assert_eq!(s.split_half(), Some((0.3, Half::First)));
        assert_eq!(GliderFitSettings::default().split_half(), None);
    }

    #[test]
    fn series_of_unequal_columns_are_refused_before_cleaning() {
        let s = FlightSeries {
            name: "mine".into(),
            time_s: vec![0.0, 1.0, 2.0],
            pressure_pa: vec![1e5; 3],
            pitch_rad: vec![-0.4; 2],
            buoyancy_change_m3: vec![0.0; 3],
            temperature_c: vec![10.0; 3],
            density_kg_m3: vec![1025.0; 3],
        };
        let e = s.usable_pieces(60.0).unwrap_err().to_string();
        assert!(
            e.contains("mine") && e.contains("pitch_rad has 2 samples"),
            "{e}"
        );
    }
}
