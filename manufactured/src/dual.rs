//! Forward-mode dual numbers with a fixed 4-component gradient (directions x, y, z, t), and the
//! [`jet`] helper that seeds them.
//!
//! A `Dual<T>` is `v + Σ_k g_k ε_k` with `ε_j ε_k = 0`; every operation applies the chain rule, so
//! `f(Dual)` carries the exact gradient of `f`. Because `Dual<T>: Scalar` whenever `T: Scalar`,
//! `Dual<Dual<f64>>` carries exact second derivatives: a function that internally calls [`jet`]
//! (e.g. to form `grad p` inside a flux) can itself be differentiated by an outer [`jet`].

use crate::scalar::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of derivative directions carried: x, y, z, t.
pub const DIRS: usize = 4;

/// Dual number: value `v` and gradient `g` (∂/∂x, ∂/∂y, ∂/∂z, ∂/∂t, or any 4 directions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T> {
    /// Value.
    pub v: T,
    /// Gradient components.
    pub g: [T; DIRS],
}

impl<T: Scalar> Dual<T> {
    /// Constant: zero gradient.
    pub fn constant(v: T) -> Self {
        Dual {
            v,
            g: [T::cst(0.0); DIRS],
        }
    }

    /// Independent variable number `k`: gradient = unit vector `e_k`.
    pub fn variable(v: T, k: usize) -> Self {
        let mut g = [T::cst(0.0); DIRS];
        g[k] = T::cst(1.0);
        Dual { v, g }
    }

    /// Chain rule for a scalar function with value `f` and derivative `df` at `self.v`.
    fn chain(self, f: T, df: T) -> Self {
        Dual {
            v: f,
            g: self.g.map(|gk| gk * df),
        }
    }
}

/// Evaluates `f` at `x` with `x_k` seeded as independent variable `k`: returns the outputs with
/// their gradients, `out[i].v = f_i(x)`, `out[i].g[k] = ∂f_i/∂x_k`.
pub fn jet<T: Scalar, const M: usize>(
    f: impl Fn([Dual<T>; DIRS]) -> [Dual<T>; M],
    x: [T; DIRS],
) -> [Dual<T>; M] {
    let seeded = [0, 1, 2, 3].map(|k| Dual::variable(x[k], k));
    f(seeded)
}

impl<T: Scalar> Add for Dual<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let g = std::array::from_fn(|k| self.g[k] + o.g[k]);
        Dual { v: self.v + o.v, g }
    }
}

impl<T: Scalar> Sub for Dual<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let g = std::array::from_fn(|k| self.g[k] - o.g[k]);
        Dual { v: self.v - o.v, g }
    }
}

// Product and quotient rules combine +, −, × by design.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<T: Scalar> Mul for Dual<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let g = std::array::from_fn(|k| self.g[k] * o.v + self.v * o.g[k]);
        Dual { v: self.v * o.v, g }
    }
}

#[allow(clippy::suspicious_arithmetic_impl)]
impl<T: Scalar> Div for Dual<T> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let g = std::array::from_fn(|k| (self.g[k] - q * o.g[k]) / o.v);
        Dual { v: q, g }
    }
}

impl<T: Scalar> Neg for Dual<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            g: self.g.map(|gk| -gk),
        }
    }
}

impl<T: Scalar> Add<f64> for Dual<T> {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        Dual {
            v: self.v + o,
            g: self.g,
        }
    }
}

impl<T: Scalar> Sub<f64> for Dual<T> {
    type Output = Self;
    fn sub(self, o: f64) -> Self {
        Dual {
            v: self.v - o,
            g: self.g,
        }
    }
}

impl<T: Scalar> Mul<f64> for Dual<T> {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        Dual {
            v: self.v * o,
            g: self.g.map(|gk| gk * o),
        }
    }
}

impl<T: Scalar> Div<f64> for Dual<T> {
    type Output = Self;
    fn div(self, o: f64) -> Self {
        Dual {
            v: self.v / o,
            g: self.g.map(|gk| gk / o),
        }
    }
}

impl<T: Scalar> Scalar for Dual<T> {
    const DEPTH: usize = T::DEPTH + 1;
    fn cst(v: f64) -> Self {
        Dual::constant(T::cst(v))
    }
    fn re(&self) -> f64 {
        self.v.re()
    }
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn exp_m1(self) -> Self {
        self.chain(self.v.exp_m1(), self.v.exp())
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), self.v.recip())
    }
    fn ln_1p(self) -> Self {
        self.chain(self.v.ln_1p(), (self.v + 1.0).recip())
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, (r * 2.0).recip())
    }
    fn powf(self, a: f64) -> Self {
        // d/dx x^a = a x^(a-1); written without 1/x so that x^a with a ≥ 1 stays finite at x = 0.
        self.chain(self.v.powf(a), self.v.powf(a - 1.0) * a)
    }
    fn powi(self, k: i32) -> Self {
        if k == 0 {
            return Self::cst(1.0);
        }
        self.chain(self.v.powi(k), self.v.powi(k - 1) * (k as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(x, y) = sin(x) e^{xy} / (1 + y²)^{1.5}; gradient and Hessian by hand.
    fn f<T: Scalar>(x: T, y: T) -> T {
        x.sin() * (x * y).exp() / (y * y + 1.0).powf(1.5)
    }

    #[test]
    fn second_derivatives_match_central_differences() {
        let (x, y) = (0.7, -0.4);
        // Nested seeding: outer and inner levels both seeded with the same directions.
        let inner = [x, y, 0.0, 0.0];
        let xs: [Dual<f64>; 4] = [0, 1, 2, 3].map(|k| Dual::variable(inner[k], k));
        let [h] = jet(|a| [f(a[0], a[1])], xs);
        let e = 1e-4;
        // Central FD of the exact first derivative (a smooth function): error O(e²) ~ 1e-8.
        let fx = |x: f64, y: f64| {
            let [r] = jet(|a| [f(a[0], a[1])], [x, y, 0.0, 0.0]);
            r.g
        };
        let fxx = (fx(x + e, y)[0] - fx(x - e, y)[0]) / (2.0 * e);
        let fxy = (fx(x, y + e)[0] - fx(x, y - e)[0]) / (2.0 * e);
        let fyy = (fx(x, y + e)[1] - fx(x, y - e)[1]) / (2.0 * e);
        assert!((h.g[0].g[0] - fxx).abs() < 1e-7, "{} {}", h.g[0].g[0], fxx);
        assert!((h.g[0].g[1] - fxy).abs() < 1e-7);
        assert!((h.g[1].g[0] - fxy).abs() < 1e-7);
        assert!((h.g[1].g[1] - fyy).abs() < 1e-7);
        // First derivatives against central FD of the f64 function.
        let gx = (f(x + e, y) - f(x - e, y)) / (2.0 * e);
        assert!((h.v.g[0] - gx).abs() < 1e-7);
        assert!(
            (h.g[0].v - h.v.g[0]).abs() < 1e-15,
            "inner and outer first derivatives agree"
        );
    }
}
