//! The [`Scalar`] trait: the arithmetic the exact fields and the laws are written in, so that the
//! same code runs in `f64` (values) and in [`crate::Dual`] numbers (exact derivatives by
//! forward-mode automatic differentiation, nestable for second derivatives).

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number type with the elementary functions needed by the fields and laws.
///
/// `f64` is the base case; `Dual<T>` carries a value and a gradient in `T`.
/// Functions are only required where they are smooth; branch decisions (guards, series
/// switches) are taken on [`Scalar::re`], the innermost `f64` value.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Nesting depth: 0 for `f64`, `1 + T::DEPTH` for `Dual<T>` (= highest derivative order).
    const DEPTH: usize;
    /// Constant (all derivatives zero).
    fn cst(v: f64) -> Self;
    /// Innermost `f64` value.
    fn re(&self) -> f64;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// `exp(x) − 1`, accurate for small `x`.
    fn exp_m1(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `ln(1 + x)`, accurate for small `x`.
    fn ln_1p(self) -> Self;
    /// Square root (not differentiable at 0: callers guard).
    fn sqrt(self) -> Self;
    /// `x^a` with a constant real exponent, for `x > 0`.
    fn powf(self, a: f64) -> Self;
    /// `x^k` with an integer exponent.
    fn powi(self, k: i32) -> Self;
    /// `1/x`.
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
    /// Square.
    fn sq(self) -> Self {
        self * self
    }
}

impl Scalar for f64 {
    const DEPTH: usize = 0;
    fn cst(v: f64) -> Self {
        v
    }
    fn re(&self) -> f64 {
        *self
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn exp_m1(self) -> Self {
        f64::exp_m1(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn ln_1p(self) -> Self {
        f64::ln_1p(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn powf(self, a: f64) -> Self {
        f64::powf(self, a)
    }
    fn powi(self, k: i32) -> Self {
        f64::powi(self, k)
    }
}
