//! The user's choices of a vehicle fit (`sepiida ident vehicle`'s options, the keywords of
//! `sepiida.ident_vehicle`), checked and turned into [`VehicleFitOptions`]: one place for
//! both front ends.

use super::experiment::{Channel, ChannelNoise};
use super::identify::VehicleFitOptions;
use super::params::VehicleParam;
use crate::error::SettingError;
use sepiida_model::validate::{End, Invalid, check};

/// What the user chooses about a vehicle fit; the defaults are the command line's.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleFitSettings {
    /// The parameters to fit, by name; `None`: all.
    pub free: Option<Vec<String>>,
    /// The logged channels to fit, by name; `None`: pitch and mass position.
    pub channels: Option<Vec<String>>,
    /// Noise (1σ) of the logged pitch, degrees: its weight in the fit.
    pub pitch_sigma_deg: f64,
    /// Noise (1σ) of the logged pitch rate, deg/s.
    pub rate_sigma_deg_s: f64,
    /// Noise (1σ) of the mass position feedback, cm.
    pub mass_sigma_cm: f64,
    /// Largest integration step of the simulation inside the fit, s.
    pub step_s: f64,
}

impl Default for VehicleFitSettings {
    fn default() -> Self {
        Self {
            free: None,
            channels: None,
            pitch_sigma_deg: 0.1,
            rate_sigma_deg_s: 0.003_f64.to_degrees(),
            mass_sigma_cm: 0.03,
            step_s: 0.01,
        }
    }
}

impl VehicleFitSettings {
    /// The fit's options; the error names the setting and what is allowed.
    pub fn options(&self) -> Result<VehicleFitOptions, SettingError> {
        let mut o = VehicleFitOptions::default();
        if let Some(names) = &self.free {
            let mut free = Vec::new();
            for n in names {
                let p = VehicleParam::parse(n).ok_or_else(|| {
                    SettingError(Invalid::one_of(
                        "free",
                        n,
                        &VehicleParam::ALL.map(|p| p.name()),
                    ))
                })?;
                free.push(p);
            }
            o.free = free;
        }
        if let Some(names) = &self.channels {
            let mut cs = Vec::new();
            for n in names {
                let c = Channel::ALL
                    .into_iter()
                    .find(|c| c.name() == n.trim())
                    .ok_or_else(|| {
                        SettingError(Invalid::one_of(
                            "channels",
                            n,
                            &Channel::ALL.map(|c| c.name()),
                        ))
                    })?;
                cs.push(c);
            }
            o.channels = cs;
        }
        let positive = |setting: &str, v: f64, unit: &str| {
            check(setting, v, End::Open(0.0), End::Open(f64::INFINITY), unit)
        };
        let deg = std::f64::consts::PI / 180.0;
        o.noise = ChannelNoise {
            pitch_rad: positive("pitch_sigma_deg", self.pitch_sigma_deg, "deg")? * deg,
            pitch_rate_rad_s: positive("rate_sigma_deg_s", self.rate_sigma_deg_s, "deg/s")? * deg,
            mass_position_m: positive("mass_sigma_cm", self.mass_sigma_cm, "cm")? * 0.01,
        };
        check("step_s", self.step_s, End::Open(0.0), End::Closed(0.1), "s")?;
        o.max_step_s = self.step_s;
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_fits_and_bad_values_are_named() {
        let o = VehicleFitSettings::default().options().unwrap();
        assert_eq!(o.free, VehicleParam::ALL.to_vec());
        assert_eq!(o.channels, VehicleFitOptions::default().channels);
        let e = VehicleFitSettings {
            step_s: 0.5,
            ..VehicleFitSettings::default()
        }
        .options()
        .unwrap_err()
        .to_string();
        assert_eq!(e, "`step_s` = 0.5 is not allowed: (0, 0.1] s");
        let e = VehicleFitSettings {
            channels: Some(vec!["roll".into()]),
            ..VehicleFitSettings::default()
        }
        .options()
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("`channels` = \"roll\" is not allowed: one of \"pitch"),
            "{e}"
        );
    }
}
