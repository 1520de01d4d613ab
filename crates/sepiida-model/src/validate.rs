//! One validation vocabulary for every input: vehicle file, scenario, mission, parameters,
//! sweep spec, device file, identification settings, command-line values, the web station's
//! requests.
//!
//! A value that parsed but is not allowed, or a name that is not one of those known, is an
//! [`Invalid`], with one message form everywhere:
//!
//! ```text
//! WHERE: `KEY` = VALUE is not allowed: ALLOWED (WHY)
//! ```
//!
//! WHERE is the file (`vehicle file vehicles/x.toml`), the option (`--param`) or the request
//! (`POST /api/params`), left out when the key is itself the option (`--depth`); KEY the
//! dotted key with an index for list entries (`lifting_surface[0].span_mm`); VALUE as written
//! (strings in quotes); ALLOWED the range with its unit, read as an interval, `(0, 10.16]
//! cm` with an open end for a strict bound, or the set, `one of "a", "b"`; WHY, when there is
//! one, in parentheses. [`check`] is the one range check that makes it; [`Invalid::one_of`]
//! the one for names.

use std::fmt::{self, Display};

/// A value that parsed but is not allowed, or a name that is not known.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Where the value came from: the file, the option or the request; `None` until the
    /// code that knows it says so ([`Invalid::at`]).
    pub at: Option<String>,
    /// Dotted key, with an index for list entries (`step[2].bottom_m`).
    pub key: String,
    /// The value as written.
    pub value: String,
    /// What is allowed instead, with its unit.
    pub allowed: String,
    /// Why that is the limit, when it is not plain.
    pub why: Option<String>,
}

impl Invalid {
    /// `key` = `value` is not allowed: `allowed`.
    pub fn new(key: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        Invalid {
            at: None,
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
            why: None,
        }
    }

    /// A name that is not one of `known`: `key` = "value" is not allowed: one of "a", "b".
    pub fn one_of<S: AsRef<str>>(key: impl Into<String>, value: &str, known: &[S]) -> Self {
        let names: Vec<String> = known
            .iter()
            .map(|k| format!("\"{}\"", k.as_ref()))
            .collect();
        Invalid::new(key, quoted(value), format!("one of {}", names.join(", ")))
    }

    /// The same, from `at` (a file, an option, a request). A where already named is kept
    /// inside the new one (`sweep spec s.toml: vehicle file v.toml`).
    pub fn at(mut self, at: impl Display) -> Self {
        self.at = Some(match self.at.take() {
            None => at.to_string(),
            Some(inner) => format!("{at}: {inner}"),
        });
        self
    }

    /// The same, with the reason for the limit.
    pub fn because(mut self, why: impl Into<String>) -> Self {
        self.why = Some(why.into());
        self
    }
}

impl Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(at) = &self.at {
            write!(f, "{at}: ")?;
        }
        write!(
            f,
            "`{}` = {} is not allowed: {}",
            self.key, self.value, self.allowed
        )?;
        if let Some(why) = &self.why {
            write!(f, " ({why})")?;
        }
        Ok(())
    }
}

impl std::error::Error for Invalid {}

/// A string value as a file would have it written: in double quotes.
pub fn quoted(s: &str) -> String {
    format!("{s:?}")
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

/// An end as people write it: infinite ends as ∞.
fn bound(x: f64) -> String {
    match x {
        f64::INFINITY => "∞".into(),
        f64::NEG_INFINITY => "−∞".into(),
        x => tidy(x).to_string(),
    }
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
    let allowed = format!("{lb}{}, {}{hb} {unit}", bound(l), bound(h));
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
        let e = check(
            "--speed",
            0.0,
            End::Open(0.0),
            End::Open(f64::INFINITY),
            "m/s",
        );
        assert_eq!(
            e.unwrap_err().to_string(),
            "`--speed` = 0 is not allowed: (0, ∞) m/s"
        );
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

    #[test]
    fn where_and_why_frame_the_one_form() {
        let e = positive("lifting_surface[0].span_mm", -3.0, 10_000.0, "mm")
            .unwrap_err()
            .because("one panel, hull surface to tip")
            .at("vehicle file v.toml");
        assert_eq!(
            e.to_string(),
            "vehicle file v.toml: `lifting_surface[0].span_mm` = -3 is not allowed: \
             (0, 10000] mm (one panel, hull surface to tip)"
        );
        let e = Invalid::one_of("orientation", "diagonal", &["horizontal", "vertical"])
            .at("vehicle file v.toml")
            .at("sweep spec s.toml");
        assert_eq!(
            e.to_string(),
            "sweep spec s.toml: vehicle file v.toml: `orientation` = \"diagonal\" is not \
             allowed: one of \"horizontal\", \"vertical\""
        );
    }
}
