//! Parameters of a fit: value, free or fixed, bounds, typical size, and the transform that
//! keeps the optimiser inside the bounds.
//!
//! The Levenberg–Marquardt solver works on unbounded internal variables `u`. Each free
//! parameter `x` is mapped from its `u` with the transforms MINUIT uses (James & Roos,
//! *Comput. Phys. Commun.* 10, 1975), written here with the parameter's typical size `s` so
//! that `u` is dimensionless:
//!
//! | bounds | x(u) |
//! |---|---|
//! | none | x = s·u |
//! | lower a | x = a + s(√(u²+1) − 1) |
//! | upper b | x = b − s(√(u²+1) − 1) |
//! | both a, b | x = a + (b − a)(sin u + 1)/2 |
//!
//! Every `u` gives an `x` inside the bounds, so the model is never evaluated outside them,
//! and a bound is reached at a finite `u` (where dx/du = 0), so an optimum on a bound is
//! found exactly. The standard errors are not computed through the transform: they come from
//! the Jacobian with respect to `x` itself at the optimum (see [`mod@crate::fit`]).

use crate::error::FitError;

/// One model parameter as the fit sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name, as printed in tables and accepted on command lines (`cd0`, `mass_kg`, …).
    pub name: String,
    /// Start value of a free parameter, or the value of a fixed one (SI units).
    pub value: f64,
    /// Whether the fit adjusts it.
    pub free: bool,
    /// Lower bound (`f64::NEG_INFINITY` for none).
    pub lower: f64,
    /// Upper bound (`f64::INFINITY` for none).
    pub upper: f64,
    /// Typical size of the parameter (> 0), in its own unit: sets the finite-difference step,
    /// the internal scaling and the snap tolerance of a bound.
    pub scale: f64,
}

impl Parameter {
    /// A free, unbounded parameter starting at `value`, of typical size `scale`.
    pub fn free(name: impl Into<String>, value: f64, scale: f64) -> Self {
        Self {
            name: name.into(),
            value,
            free: true,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            scale,
        }
    }

    /// A fixed parameter (typical size taken from the value, or 1 for zero).
    pub fn fixed(name: impl Into<String>, value: f64) -> Self {
        let scale = if value != 0.0 { value.abs() } else { 1.0 };
        Self {
            free: false,
            ..Self::free(name, value, scale)
        }
    }

    /// The same parameter with bounds `lower ≤ x ≤ upper` (either may be infinite).
    pub fn bounded(mut self, lower: f64, upper: f64) -> Self {
        self.lower = lower;
        self.upper = upper;
        self
    }

    /// The same parameter, fixed or free.
    pub fn with_free(mut self, free: bool) -> Self {
        self.free = free;
        self
    }

    /// The same parameter with another start (or fixed) value.
    pub fn with_value(mut self, value: f64) -> Self {
        self.value = value;
        self
    }

    /// Checks the numbers: finite value and scale, lower < upper, value inside the bounds.
    pub fn validate(&self) -> Result<(), FitError> {
        let bad = |why: String| {
            Err(FitError::BadParameter {
                name: self.name.clone(),
                why,
            })
        };
        if !self.value.is_finite() {
            return bad(format!("value {} is not a finite number", self.value));
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return bad(format!(
                "typical size {} must be a finite number > 0",
                self.scale
            ));
        }
        if self.lower.is_nan() || self.upper.is_nan() || self.lower >= self.upper {
            return bad(format!(
                "bounds [{}, {}] must satisfy lower < upper",
                self.lower, self.upper
            ));
        }
        if self.value < self.lower || self.value > self.upper {
            return bad(format!(
                "value {} is outside its bounds [{}, {}]",
                self.value, self.lower, self.upper
            ));
        }
        Ok(())
    }

    /// The bound transform of this parameter (meaningful for free parameters).
    pub(crate) fn transform(&self) -> Transform {
        match (self.lower.is_finite(), self.upper.is_finite()) {
            (false, false) => Transform::Free { s: self.scale },
            (true, false) => Transform::Lower {
                a: self.lower,
                s: self.scale,
            },
            (false, true) => Transform::Upper {
                b: self.upper,
                s: self.scale,
            },
            (true, true) => Transform::Both {
                a: self.lower,
                b: self.upper,
            },
        }
    }

    /// Distance below which a fitted value counts as on its bound (relative to the width of
    /// a two-sided interval, or to the typical size).
    pub(crate) fn bound_tolerance(&self) -> f64 {
        let width = self.upper - self.lower;
        if width.is_finite() {
            1e-6 * width
        } else {
            1e-6 * self.scale
        }
    }
}

/// Map between an internal unbounded variable `u` and the parameter `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Transform {
    Free { s: f64 },
    Lower { a: f64, s: f64 },
    Upper { b: f64, s: f64 },
    Both { a: f64, b: f64 },
}

impl Transform {
    /// x(u).
    pub(crate) fn to_external(self, u: f64) -> f64 {
        match self {
            Transform::Free { s } => s * u,
            Transform::Lower { a, s } => a + s * ((u * u + 1.0).sqrt() - 1.0),
            Transform::Upper { b, s } => b - s * ((u * u + 1.0).sqrt() - 1.0),
            // Clamped because sin can round a hair past ±1 times the width.
            Transform::Both { a, b } => (a + (b - a) * (u.sin() + 1.0) * 0.5).clamp(a, b),
        }
    }

    /// dx/du.
    pub(crate) fn derivative(self, u: f64) -> f64 {
        match self {
            Transform::Free { s } => s,
            Transform::Lower { s, .. } => s * u / (u * u + 1.0).sqrt(),
            Transform::Upper { s, .. } => -s * u / (u * u + 1.0).sqrt(),
            Transform::Both { a, b } => (b - a) * 0.5 * u.cos(),
        }
    }

    /// u(x), for a start value. A start exactly on a bound would sit where dx/du = 0, where
    /// the solver cannot move, so it is moved inside by `nudge` (a small fraction of the
    /// interval or of the typical size).
    pub(crate) fn to_internal(self, x: f64) -> f64 {
        match self {
            Transform::Free { s } => x / s,
            Transform::Lower { a, s } => {
                let d = ((x - a) / s).max(1e-3);
                ((d + 1.0).powi(2) - 1.0).sqrt()
            }
            Transform::Upper { b, s } => {
                let d = ((b - x) / s).max(1e-3);
                ((d + 1.0).powi(2) - 1.0).sqrt()
            }
            Transform::Both { a, b } => {
                let t = (2.0 * (x - a) / (b - a) - 1.0).clamp(-0.999, 0.999);
                t.asin()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_round_trip_and_stay_inside() {
        let cases = [
            Transform::Free { s: 2.0 },
            Transform::Lower { a: 1.0, s: 0.5 },
            Transform::Upper { b: -1.0, s: 0.5 },
            Transform::Both { a: -2.0, b: 3.0 },
        ];
        for t in cases {
            for x in [-1.7_f64, -1.2, 0.3, 2.1, 5.0] {
                let inside = match t {
                    Transform::Free { .. } => true,
                    Transform::Lower { a, .. } => x > a + 0.01,
                    Transform::Upper { b, .. } => x < b - 0.01,
                    Transform::Both { a, b } => x > a + 0.01 && x < b - 0.01,
                };
                if inside {
                    let back = t.to_external(t.to_internal(x));
                    assert!((back - x).abs() < 1e-12, "{t:?} {x} -> {back}");
                }
            }
            for u in [-40.0, -3.0, -0.2, 0.0, 0.7, 9.0, 100.0] {
                let x = t.to_external(u);
                match t {
                    Transform::Lower { a, .. } => assert!(x >= a),
                    Transform::Upper { b, .. } => assert!(x <= b),
                    Transform::Both { a, b } => assert!(x >= a && x <= b),
                    Transform::Free { .. } => {}
                }
                let h = 1e-6;
                let fd = (t.to_external(u + h) - t.to_external(u - h)) / (2.0 * h);
                assert!((fd - t.derivative(u)).abs() < 1e-6, "{t:?} at {u}");
            }
        }
    }

    #[test]
    fn validation_names_the_parameter() {
        let p = Parameter::free("cd0", 0.5, 0.1).bounded(0.0, 0.3);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("cd0") && e.contains("outside"), "{e}");
        assert!(
            Parameter::free("x", 1.0, 0.0)
                .validate()
                .unwrap_err()
                .to_string()
                .contains("typical size")
        );
    }
}
