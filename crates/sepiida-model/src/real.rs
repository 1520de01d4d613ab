//! The number type the equations of motion are written in.
//!
//! The right-hand side ([`crate::dynamics::Coefficients::evaluate`]) and the hydrodynamic
//! loads ([`crate::hydro::HydroTerms::loads`]) are written once, generic over [`Real`]:
//! `f64` for one vehicle ([`crate::Plant`]), and a vector with one member per lane for the
//! batch integrator of `sepiida-sim`, which implements [`Real`] for its lane type. Branches
//! on a value become masks ([`Real::select`]) so that every lane can take its own side.
//!
//! This crate knows no SIMD type: the lane type lives beside the batch integrator, the only
//! place that uses it (docs/decisions.md).

use std::fmt::Debug;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};

/// A number the equations of motion can be evaluated in: IEEE `f64` arithmetic, one value
/// or several lanes at once.
///
/// The comparisons and [`Real::min`], [`Real::max`], [`Real::clamp`] follow `f64`'s
/// methods of the same name lane by lane, so that a lane gives `f64`'s result wherever the
/// two can agree (they may differ only where a NaN is compared).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The outcome of a comparison: `bool` for `f64`, one flag per lane for a vector.
    type Mask: Copy
        + Debug
        + PartialEq
        + Default
        + BitAnd<Output = Self::Mask>
        + Not<Output = Self::Mask>;

    /// The same value in every lane.
    fn splat(x: f64) -> Self;
    /// √x.
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// atan2(self, x): the angle of the vector (x, self).
    fn atan2(self, x: Self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// The smaller (`f64::min`).
    fn min(self, other: Self) -> Self;
    /// The larger (`f64::max`: the other where one is NaN).
    fn max(self, other: Self) -> Self;
    /// `lo` below `lo`, `hi` above `hi` (`f64::clamp`).
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// self == other.
    fn eq_mask(self, other: Self) -> Self::Mask;
    /// self != other.
    fn ne_mask(self, other: Self) -> Self::Mask;
    /// self < other.
    fn lt_mask(self, other: Self) -> Self::Mask;
    /// self ≥ other.
    fn ge_mask(self, other: Self) -> Self::Mask;
    /// `if_true` where the mask is set, `if_false` elsewhere.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos_in_place(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn eq_mask(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn ne_mask(self, other: Self) -> bool {
        self != other
    }
    #[inline(always)]
    fn lt_mask(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn ge_mask(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
}

/// sin θ and cos θ, computed where they are written.
///
/// The right-hand side asks for them before anything else of an evaluation. LLVM treats
/// `f64::sin_cos` as free of side effects and sinks it past the `atan2` call of the
/// hydrodynamic loads, to the place of first use; the pitch terms then wait for the chain
/// divisions → atan2 instead of overlapping with it (about 10 % of an evaluation). glibc's
/// `sincos`, called through its C name, is an opaque call that stays where it is written,
/// and it is the same function `sin_cos` ends up calling on glibc, so the results are the
/// same bits. Elsewhere `sin_cos` is used.
#[inline(always)]
fn sin_cos_in_place(theta: f64) -> (f64, f64) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn sincos(x: f64, sin: *mut f64, cos: *mut f64);
        }
        let (mut s, mut c) = (0.0, 0.0);
        // SAFETY: glibc's sincos(3) writes one f64 through each pointer and nothing else.
        unsafe { sincos(theta, &mut s, &mut c) };
        (s, c)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        theta.sin_cos()
    }
}
