//! One validation vocabulary for every input file (vehicle, scenario, mission, device file).
//!
//! A value that parsed but is not allowed is an [`Invalid`]: the key, the value as written
//! and what is allowed. [`check`] is the one range check that makes it; the ranges read
//! as intervals, `(0, 10.16] cm`, an open end for a strict bound.

use std::fmt::Display;
use thiserror::Error;

/// A value that parsed but is not allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{key}` = {value} is not allowed: {allowed}")]
pub struct Invalid {
    /// Dotted key, with an index for list entries (`step[2].bottom_m`).
    pub key: String,
    /// The value as written.
    pub value: String,
    /// What is allowed instead, with its unit.
    pub allowed: String,
}

impl Invalid {
    /// `key` = `value` is not allowed: `allowed`.
    pub fn new(key: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        Invalid {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// How an end of a range is bounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// The bound itself is not allowed.
    Open(f64),
    /// The bound itself is allowed.
    Closed(f64),
}

/// A limit converted between file units and SI (1000 cm³ → 1e-3 m³ → 1000.0000000000001 cm³)
/// carries round-off; 12 significant digits are what a person wrote.
fn tidy(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// `value` if it is finite and within `lo` … `hi`; otherwise an [`Invalid`] whose allowed
/// range is the interval followed by `unit` (which may carry a reason: "kg (less than
/// mass.total_kg)").
pub fn check(key: &str, value: f64, lo: End, hi: End, unit: &str) -> Result<f64, Invalid> {
    let above = match lo {
        End::Open(l) => value > l,
        End::Closed(l) => value >= l,
    };
    let below = match hi {
        End::Open(h) => value < h,
        End::Closed(h) => value <= h,
    };
    if value.is_finite() && above && below {
        return Ok(value);
    }
    let (lb, l) = match lo {
        End::Open(l) => ("(", l),
        End::Closed(l) => ("[", l),
    };
    let (hb, h) = match hi {
        End::Open(h) => (")", h),
        End::Closed(h) => ("]", h),
    };
    let allowed = format!("{lb}{}, {}{hb} {unit}", tidy(l), tidy(h));
    Err(Invalid::new(key, value, allowed.trim_end()))
}

/// [`check`] with both ends allowed: `[lo, hi]`.
pub fn within(key: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, Invalid> {
    check(key, value, End::Closed(lo), End::Closed(hi), unit)
}

/// [`check`] for a positive value up to `hi`: `(0, hi]`.
pub fn positive(key: &str, value: f64, hi: f64, unit: &str) -> Result<f64, Invalid> {
    check(key, value, End::Open(0.0), End::Closed(hi), unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_key_value_and_interval() {
        let e = check("a.b_cm", 12.0, End::Open(0.0), End::Closed(10.16), "cm").unwrap_err();
        assert_eq!(e.to_string(), "`a.b_cm` = 12 is not allowed: (0, 10.16] cm");
        let e = within("k", -1.0, 0.0, 22.0, "").unwrap_err();
        assert_eq!(e.to_string(), "`k` = -1 is not allowed: [0, 22]");
    }

    #[test]
    fn ends_are_open_or_closed_and_nan_is_never_allowed() {
        assert_eq!(within("k", 0.0, 0.0, 1.0, ""), Ok(0.0));
        assert!(positive("k", 0.0, 1.0, "").is_err());
        assert_eq!(positive("k", 1.0, 1.0, ""), Ok(1.0));
        assert!(check("k", 1.0, End::Closed(0.0), End::Open(1.0), "").is_err());
        assert!(within("k", f64::NAN, f64::NEG_INFINITY, f64::INFINITY, "").is_err());
        assert!(within("k", f64::INFINITY, 0.0, f64::INFINITY, "").is_err());
    }

    #[test]
    fn limits_converted_from_si_print_as_written() {
        let e = within("v_cm3", 1200.0, 0.0, 1e-3 / 1e-6, "cm³").unwrap_err();
        assert_eq!(e.allowed, "[0, 1000] cm³");
    }
}
