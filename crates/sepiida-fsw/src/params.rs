//! The parameter registry: every gain and limit of the flight software, typed, documented,
//! bounded, with a default.
//!
//! Names are at most 16 characters so that they go over MAVLink's PARAM_* messages
//! unchanged. A set outside the bounds is refused with the reason and leaves the value as it
//! was. Persistence is text (TOML) produced and parsed here; the host writes it atomically
//! (write to a temporary file, then rename), since the flight software does no I/O.

use sepiida_model::validate::Invalid;
use serde::Deserialize;
use std::collections::BTreeMap;
use thiserror::Error;

/// The type of a parameter's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number.
    Real,
    /// A whole number.
    Integer,
    /// 0 or 1.
    Flag,
}

/// What a parameter is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Name (≤ 16 characters, upper case).
    pub name: &'static str,
    /// Value type.
    pub kind: ParamKind,
    /// Unit of the value.
    pub unit: &'static str,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Default value, and why it is that.
    pub default: f64,
    /// What it does.
    pub description: &'static str,
    /// A new value needs the model-based pitch controller designed again: its LQR gains are
    /// computed once, for the loop period and the LQR weights, not at every step.
    pub redesigns_model_based: bool,
}

/// Why a parameter set or a parameter file was refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    /// No parameter has that name, or the value is outside its bounds or of the wrong kind:
    /// the one form of every invalid input (`sepiida_model::validate`).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// A parameter file's refused entries, every one of them, joined by "; ".
    #[error("{}", join(.0))]
    Entries(Vec<Invalid>),
    /// A parameter file did not parse.
    #[error("{0}")]
    Parse(String),
}

fn join(entries: &[Invalid]) -> String {
    let texts: Vec<String> = entries.iter().map(Invalid::to_string).collect();
    texts.join("; ")
}

/// What a name that is no parameter's is told: where the names are.
pub const KNOWN_NAMES: &str = "a flight-software parameter: see `sepiida params list`";

/// `name` is no parameter's.
fn unknown(name: &str, value: f64) -> Invalid {
    Invalid::new(name, value, KNOWN_NAMES)
}

macro_rules! parameters {
    // A row marked `#[redesigns_model_based]` is an input of the model-based controller's
    // design; any other marker is a compile error.
    (@redesigns) => { false };
    (@redesigns redesigns_model_based) => { true };
    ($( $(#[$marker:ident])? $field:ident : $name:literal, $kind:ident, $unit:literal, [$min:expr, $max:expr], $default:expr, $desc:literal; )*) => {
        /// The current value of every parameter, by field.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Params {
            $( #[doc = $desc] pub $field: f64, )*
        }

        /// Every parameter's specification, in registry order.
        pub const SPECS: &[ParamSpec] = &[
            $( ParamSpec {
                name: $name, kind: ParamKind::$kind, unit: $unit, min: $min, max: $max, default: $default, description: $desc,
                redesigns_model_based: parameters!(@redesigns $($marker)?),
            }, )*
        ];

        impl Default for Params {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        impl Params {
            fn slot(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $( $name => Some(&mut self.$field), )*
                    _ => None,
                }
            }

            /// The value of the parameter `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( $name => Some(self.$field), )*
                    _ => None,
                }
            }
        }
    };
}

parameters! {
    #[redesigns_model_based]
    loop_hz: "LOOP_HZ", Integer, "Hz", [10.0, 200.0], 50.0,
        "Control loop rate; the host calls the step at this rate.";
    pitch_kp: "PIT_KP", Real, "m/rad", [0.0, 2.0], 0.3,
        "Pitch PID proportional gain: movable-mass offset per radian of pitch error. Defaults tuned in SITL on the Fig. 22 sine (docs/flight-software.md); past ~0.5 m/rad the 1 cm/s actuator rate limit makes the loop oscillate.";
    pitch_ki: "PIT_KI", Real, "m/(rad·s)", [0.0, 1.0], 0.15,
        "Pitch PID integral gain.";
    pitch_kd: "PIT_KD", Real, "m·s/rad", [0.0, 5.0], 0.5,
        "Pitch PID derivative gain, on the measured pitch rate (not the error), so reference steps do not kick the actuator.";
    pitch_d_tau_s: "PIT_D_TAU", Real, "s", [0.0, 5.0], 0.2,
        "Time constant of the first-order filter on the pitch rate used by the derivative term.";
    pitch_i_max_m: "PIT_I_MAX", Real, "m", [0.0, 0.1], 0.02,
        "Largest movable-mass offset the integral term may contribute (anti-windup clamp).";
    #[redesigns_model_based]
    lqr_q_pitch: "LQR_Q_PIT", Real, "1/rad²", [0.0, 1.0e6], 100.0,
        "Model-based controller: weight on the pitch error.";
    #[redesigns_model_based]
    lqr_q_rate: "LQR_Q_RATE", Real, "s²/rad²", [0.0, 1.0e6], 100.0,
        "Model-based controller: weight on the pitch-rate error.";
    #[redesigns_model_based]
    lqr_r: "LQR_R", Real, "1/m²", [1.0e-6, 1.0e9], 1.0e4,
        "Model-based controller: weight on the movable-mass offset (larger: gentler actuator).";
    est_gyro_sigma: "EST_GYRO_SIG", Real, "rad/s", [1.0e-6, 1.0], 0.005,
        "Pitch estimator: gyro noise (rad/s) — process noise of the pitch state.";
    est_bias_sigma: "EST_BIAS_SIG", Real, "rad/s²", [1.0e-9, 0.1], 1.0e-4,
        "Pitch estimator: random walk of the gyro bias.";
    est_accel_sigma: "EST_ACC_SIG", Real, "rad", [1.0e-4, 1.0], 0.02,
        "Pitch estimator: noise of the accelerometer pitch (rad).";
    est_accel_gate: "EST_ACC_GATE", Real, "m/s²", [0.05, 5.0], 0.5,
        "Accelerometer samples whose norm differs from g by more are not used for pitch (the vehicle is accelerating).";
    depth_tau_s: "DEP_TAU", Real, "s", [0.01, 10.0], 0.5,
        "Time constant of the depth-rate filter.";
    water_rho: "WATER_RHO", Real, "kg/m³", [990.0, 1050.0], 1000.0,
        "Water density for depth from pressure (1000 fresh, ~1025 sea water).";
    surface_pa: "SURF_PA", Real, "Pa", [50_000.0, 120_000.0], 101_325.0,
        "Pressure at the surface; replaced by a tare at the surface.";
    sensor_timeout_s: "SENS_TIMEOUT", Real, "s", [0.1, 30.0], 2.0,
        "A sensor without a valid sample for this long is invalid (stale).";
    frozen_samples: "SENS_FROZEN", Integer, "samples", [5.0, 10_000.0], 100.0,
        "A sensor repeating exactly the same raw value this many times is frozen.";
    depth_warn_m: "DEP_WARN", Real, "m", [0.5, 100.0], 40.0,
        "Depth that raises a warning (hull rated 100 m, paper §4.1).";
    depth_abort_m: "DEP_ABORT", Real, "m", [0.5, 100.0], 60.0,
        "Depth that aborts the mission; cannot exceed the 100 m hull rating.";
    stall_tol_m: "STALL_TOL", Real, "m", [0.0005, 0.02], 0.003,
        "Movable mass: how far from its command counts as not there.";
    stall_time_s: "STALL_TIME", Real, "s", [0.5, 60.0], 3.0,
        "Movable mass: grace beyond the travel time at full speed before a stall aborts.";
    pump_stall_time_s: "PUMP_STALL", Real, "s", [1.0, 600.0], 20.0,
        "Ballast: grace beyond the pumping time at full flow before a stall aborts.";
    link_timeout_s: "LINK_TIMEOUT", Real, "s", [5.0, 86_400.0], 600.0,
        "No ground-station heartbeat for this long aborts (long: a submerged glider has no link).";
    overtime_factor: "MIS_OVERTIME", Real, "", [1.0, 10.0], 1.5,
        "A mission running longer than its declared time limit times this aborts.";
    progress_time_s: "PROG_TIME", Real, "s", [10.0, 3600.0], 60.0,
        "During dives, climbs and surfacing, no PROG_DEPTH of progress toward the leg's target in this time aborts.";
    progress_depth_m: "PROG_DEPTH", Real, "m", [0.05, 10.0], 0.5,
        "Depth change toward the target that counts as progress; once the bladder has reached its trim, moving this far the other way aborts (WRONG_DIRECTION).";
    depth_margin_m: "DEP_MARGIN", Real, "m", [0.5, 50.0], 5.0,
        "A mission may go this much deeper than its deepest target (dive depth, yo bottom) or, without one, than where it started; deeper aborts (DEPTH_BAND). 5 m: the missions in missions/ overshoot by at most 3.9 m (a 20 s wait after a dive).";
    depth_hold_m: "DEP_HOLD", Real, "m", [0.2, 20.0], 2.0,
        "At-rest steps at neutral ballast (mass programs, hold_pitch, pitch_sine) must stay within ± this of the depth where they began (DEPTH_BAND).";
    recovery_ascent_m_s: "RECOV_ASC_MIN", Real, "m/s", [0.01, 1.0], 0.05,
        "Slowest ascent the recovery is trusted to make: without a valid depth, the vehicle is presumed surfaced once it had the time to fill the bladder and rise from its last known depth at this rate.";
    battery_min_v: "BATT_MIN_V", Real, "V", [0.0, 60.0], 10.5,
        "Battery voltage below which the mission aborts (3S Li-ion pack).";
    battery_time_s: "BATT_TIME", Real, "s", [0.0, 60.0], 5.0,
        "Voltage must stay low this long (load sags are not aborts).";
    pitch_limit_deg: "PIT_LIMIT", Real, "deg", [10.0, 89.0], 70.0,
        "Pitch beyond ± this for PIT_LIMIT_T aborts (outside the flight envelope).";
    pitch_limit_time_s: "PIT_LIMIT_T", Real, "s", [0.1, 60.0], 5.0,
        "Time beyond the pitch limit before the abort.";
    surfaced_depth_m: "SURF_DEPTH", Real, "m", [0.05, 2.0], 0.3,
        "Depth shallower than this counts as at the surface.";
    yo_lead_gain: "YO_LEAD", Real, "", [0.0, 5.0], 0.7,
        "Yo inflection: start turning this fraction of the predicted overshoot (½|ż|·pumping time) before the target; 0.7 measured in SITL on the paper vehicle.";
}

/// The registry: values, with validated set, list and persistence.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Registry {
    values: Params,
}

/// Bounds and kind of one value.
fn check_value(spec: &ParamSpec, value: f64) -> Result<(), Invalid> {
    sepiida_model::validate::within(spec.name, value, spec.min, spec.max, spec.unit)?;
    let whole = match spec.kind {
        ParamKind::Real => return Ok(()),
        ParamKind::Integer if value.fract() == 0.0 => return Ok(()),
        ParamKind::Flag if value == 0.0 || value == 1.0 => return Ok(()),
        ParamKind::Integer => "whole number",
        ParamKind::Flag => "0 or 1",
    };
    let range = format!("[{}, {}] {}", spec.min, spec.max, spec.unit);
    Err(Invalid::new(spec.name, value, range.trim_end()).because(whole))
}

/// Rules across parameters: the depth warning comes before the abort.
fn check_consistency(p: &Params, name: &str, value: f64) -> Result<(), Invalid> {
    if p.depth_warn_m >= p.depth_abort_m {
        let allowed = if name == "DEP_WARN" {
            format!("less than DEP_ABORT = {} m", p.depth_abort_m)
        } else {
            format!("more than DEP_WARN = {} m", p.depth_warn_m)
        };
        return Err(
            Invalid::new(name, value, allowed).because("the depth warning comes before the abort")
        );
    }
    Ok(())
}

impl Registry {
    /// The values, for the flight software to read.
    pub fn values(&self) -> &Params {
        &self.values
    }

    /// Every parameter's spec and current value, in registry order.
    pub fn list(&self) -> impl Iterator<Item = (&'static ParamSpec, f64)> + '_ {
        SPECS
            .iter()
            .map(|s| (s, self.values.get(s.name).expect("every spec has a field")))
    }

    /// The spec of `name`.
    pub fn spec(name: &str) -> Option<&'static ParamSpec> {
        SPECS.iter().find(|s| s.name == name)
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.get(name)
    }

    /// Set `name` to `value` if it is within bounds and of the right kind; otherwise the
    /// value is unchanged and the error says why.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let spec = Self::spec(name).ok_or_else(|| unknown(name, value))?;
        check_value(spec, value)?;
        let mut next = self.values.clone();
        *next.slot(name).expect("spec and field agree") = value;
        check_consistency(&next, name, value)?;
        self.values = next;
        Ok(())
    }

    /// The registry as TOML text: one `NAME = value` line per parameter, with its unit and
    /// description as a comment. Values round-trip exactly.
    pub fn to_toml(&self) -> String {
        let mut out =
            String::from("# Sepiida flight-software parameters (written by the flight software)\n");
        for (spec, value) in self.list() {
            out.push_str(&format!(
                "# {} [{}]\n{} = {:?}\n",
                spec.description, spec.unit, spec.name, value
            ));
        }
        out
    }

    /// Parse a parameter file: every key must be a parameter and every value within bounds;
    /// parameters the file does not mention keep their defaults. All errors are reported
    /// together, each naming its key.
    pub fn from_toml(text: &str) -> Result<Self, ParamError> {
        let table: BTreeMap<String, TomlNumber> =
            toml::from_str(text).map_err(|e| ParamError::Parse(e.to_string()))?;
        let mut values = Params::default();
        let mut errors = Vec::new();
        for (name, value) in &table {
            match Self::spec(name) {
                None => errors.push(unknown(name, value.0)),
                Some(spec) => match check_value(spec, value.0) {
                    Ok(()) => *values.slot(name).expect("spec and field agree") = value.0,
                    Err(e) => errors.push(e),
                },
            }
        }
        // Rules across parameters are checked on the file as a whole, so the order of its
        // lines does not matter.
        if errors.is_empty()
            && let Err(e) = check_consistency(&values, "DEP_WARN", values.depth_warn_m)
        {
            errors.push(e);
        }
        if errors.is_empty() {
            Ok(Registry { values })
        } else {
            Err(ParamError::Entries(errors))
        }
    }
}

/// A TOML integer or float, as f64.
#[derive(Debug, Clone, Copy)]
struct TomlNumber(f64);

impl<'de> Deserialize<'de> for TomlNumber {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // A visitor rather than an untagged enum, so that `PIT_KP = "x"` reads
        // "invalid type: string "x", expected a number" instead of a serde internal.
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TomlNumber;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TomlNumber, E> {
                Ok(TomlNumber(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TomlNumber, E> {
                Ok(TomlNumber(v as f64))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TomlNumber, E> {
                Ok(TomlNumber(v))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_fit_mavlink_and_defaults_are_within_bounds() {
        let mut seen = std::collections::HashSet::new();
        for s in SPECS {
            assert!(
                s.name.len() <= 16,
                "{} is longer than 16 characters",
                s.name
            );
            assert!(seen.insert(s.name), "{} twice", s.name);
            assert!(
                s.min <= s.default && s.default <= s.max,
                "{} default out of bounds",
                s.name
            );
            assert!(!s.description.is_empty());
        }
        let p = Params::default();
        assert!(p.depth_warn_m < p.depth_abort_m);
    }

    #[test]
    fn out_of_range_set_is_refused_and_leaves_the_value() {
        let mut r = Registry::default();
        let e = r.set("PIT_KP", 5.0).unwrap_err();
        assert_eq!(e.to_string(), "`PIT_KP` = 5 is not allowed: [0, 2] m/rad");
        assert_eq!(r.get("PIT_KP"), Some(0.3));
        let e = r.set("LOOP_HZ", 50.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`LOOP_HZ` = 50.5 is not allowed: [10, 200] Hz (whole number)"
        );
        let e = r.set("DEP_ABORT", 150.0).unwrap_err();
        assert!(e.to_string().contains("[0.5, 100] m"), "{e}");
        let e = r.set("PIT_KD", f64::NAN).unwrap_err();
        assert!(
            e.to_string().starts_with("`PIT_KD` = NaN is not allowed"),
            "{e}"
        );
        assert_eq!(
            r.set("NOPE", 1.0).unwrap_err().to_string(),
            "`NOPE` = 1 is not allowed: a flight-software parameter: see `sepiida params list`"
        );
    }

    #[test]
    fn warning_depth_must_stay_above_abort_depth() {
        let mut r = Registry::default();
        let e = r.set("DEP_WARN", 70.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`DEP_WARN` = 70 is not allowed: less than DEP_ABORT = 60 m (the depth warning \
             comes before the abort)"
        );
        r.set("DEP_ABORT", 90.0).unwrap();
        r.set("DEP_WARN", 70.0).unwrap();
    }

    #[test]
    fn toml_round_trips_exactly() {
        let mut r = Registry::default();
        r.set("PIT_KP", 0.1 + 0.2).unwrap();
        r.set("WATER_RHO", 1025.0).unwrap();
        let back = Registry::from_toml(&r.to_toml()).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn bad_files_name_every_bad_key() {
        let e = Registry::from_toml("PIT_KP = 9.0\nWATER_RHO = 1200\nFOO = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`PIT_KP` = 9 is not allowed"), "{e}");
        assert!(
            e.contains("`WATER_RHO` = 1200 is not allowed: [990, 1050] kg/m³"),
            "{e}"
        );
        assert!(
            e.contains("`FOO` = 1 is not allowed: a flight-software parameter"),
            "{e}"
        );
        let e = Registry::from_toml("PIT_KP = \"high\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1") && e.contains("expected a number"),
            "{e}"
        );
        // A file may set both depth limits past the defaults, in any order.
        let r = Registry::from_toml("DEP_WARN = 80.0\nDEP_ABORT = 95.0\n").unwrap();
        assert_eq!(r.values().depth_warn_m, 80.0);
        let r = Registry::from_toml("DEP_ABORT = 20.0\nDEP_WARN = 10.0\n").unwrap();
        assert_eq!(r.values().depth_abort_m, 20.0);
        let e = Registry::from_toml("DEP_ABORT = 20.0\nDEP_WARN = 30.0\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "`DEP_WARN` = 30 is not allowed: less than DEP_ABORT = 20 m (the depth warning \
             comes before the abort)"
        );
    }
}
