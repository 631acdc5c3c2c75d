//! Shared building blocks of the manufactured cases: space/time shape functions, the [`Exact`]
//! record, and the generic derivative helpers that turn fields into sources.

use crate::dual::{jet, Dual};
use crate::scalar::Scalar;
use std::f64::consts::PI;

/// Spatial dimension of the manufactured fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    /// Fully 3D fields on the unit cube.
    Three,
    /// Plane strain: fields independent of z, `u_z = 0` (the 2D fields of docs/verification.md §3.2,
    /// evaluated as 3D fields; the z-momentum source is then 0).
    PlaneStrain,
}

/// Time factor τ(t) multiplying the time-dependent part of every field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeLaw {
    /// `τ = t`: fields linear in t, so implicit Euler is exact in time (docs/verification.md §3.2).
    Linear,
    /// `τ = T (1 − e^(−t/T))`: nonlinear in time (for time-convergence studies); `τ ≈ t` for
    /// `t ≪ T` and `τ ≤ T`. With `T = 1 s` this is `1 − e^(−t)`.
    Saturating {
        /// Time constant T \[s\], > 0.
        time_constant_s: f64,
    },
}

impl TimeLaw {
    /// τ(t) \[s\].
    pub fn tau<T: Scalar>(&self, t: T) -> T {
        match *self {
            TimeLaw::Linear => t,
            TimeLaw::Saturating { time_constant_s } => {
                -(t / (-time_constant_s)).exp_m1() * time_constant_s
            }
        }
    }
}

/// `x(1−x) y(1−y) [z(1−z)]` (the z factor only in 3D).
pub(crate) fn bubble<T: Scalar>(dim: Dimension, x: &[T; 4]) -> T {
    let f = |a: T| a * (-a + 1.0);
    match dim {
        Dimension::Three => f(x[0]) * f(x[1]) * f(x[2]),
        Dimension::PlaneStrain => f(x[0]) * f(x[1]),
    }
}

/// `sin πx sin πy [sin πz]`.
pub(crate) fn wave<T: Scalar>(dim: Dimension, x: &[T; 4]) -> T {
    let f = |a: T| (a * PI).sin();
    match dim {
        Dimension::Three => f(x[0]) * f(x[1]) * f(x[2]),
        Dimension::PlaneStrain => f(x[0]) * f(x[1]),
    }
}

/// Direction of the bubble displacement: `(1, −1, 1)` in 3D, `(1, −1, 0)` in plane strain.
pub(crate) fn direction(dim: Dimension) -> [f64; 3] {
    match dim {
        Dimension::Three => [1.0, -1.0, 1.0],
        Dimension::PlaneStrain => [1.0, -1.0, 0.0],
    }
}

/// Exact fields of a case, written once over [`Scalar`]; `x = [x, y, z, t]` (m, m, m, s).
pub trait Fields {
    /// Displacement **u** \[m\].
    fn u<T: Scalar>(&self, x: [T; 4]) -> [T; 3];
    /// Pore pressure p \[Pa\] (0 for pure elasticity).
    fn p<T: Scalar>(&self, x: [T; 4]) -> T;
    /// Marrow saturation s = s^M \[-\] (1 for single-phase cases: pores full of one fluid).
    fn s<T: Scalar>(&self, x: [T; 4]) -> T;
}

/// Exact fields and derivatives at one point and time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact {
    /// Displacement \[m\].
    pub u: [f64; 3],
    /// `grad_u[i][j] = ∂u_i/∂x_j` \[-\].
    pub grad_u: [[f64; 3]; 3],
    /// Pressure \[Pa\].
    pub p: f64,
    /// `∂p/∂x_j` \[Pa/m\].
    pub grad_p: [f64; 3],
    /// Marrow saturation s^M \[-\] (cement saturation is `1 − s`).
    pub s: f64,
    /// `∂s/∂x_j` \[1/m\].
    pub grad_s: [f64; 3],
    /// `∂u/∂t` \[m/s\].
    pub du_dt: [f64; 3],
    /// `∂p/∂t` \[Pa/s\].
    pub dp_dt: f64,
    /// `∂s/∂t` \[1/s\].
    pub ds_dt: f64,
    /// `div(∂u/∂t)` \[1/s\].
    pub div_du_dt: f64,
}

/// Point `[x, y, z, t]` from the public `(x, t)` arguments.
pub(crate) fn point(x: [f64; 3], t: f64) -> [f64; 4] {
    [x[0], x[1], x[2], t]
}

/// `∂u_i/∂x_j` in `T`, by one level of dual numbers over `T`.
pub fn grad_u<F: Fields, T: Scalar>(f: &F, x: [T; 4]) -> [[T; 3]; 3] {
    let u = jet(|y: [Dual<T>; 4]| f.u(y), x);
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| u[i].g[j]))
}

/// `∇p` in `T`.
pub fn grad_p<F: Fields, T: Scalar>(f: &F, x: [T; 4]) -> [T; 3] {
    let [p] = jet(|y: [Dual<T>; 4]| [f.p(y)], x);
    [p.g[0], p.g[1], p.g[2]]
}

/// `div(∂u/∂t)` at `x` (second derivatives ∂²u_i/∂x_i∂t, nested duals).
pub fn divergence_rate<F: Fields>(f: &F, x: [f64; 4]) -> f64 {
    let [d] = jet(
        |y: [Dual<f64>; 4]| {
            let g = grad_u(f, y);
            [g[0][0] + g[1][1] + g[2][2]]
        },
        x,
    );
    d.g[3]
}

/// Momentum source `f_u = −div(σ_E(u) − p I)`, `σ_E = 2 μ_L ε + λ_L tr ε I` \[Pa/m\].
pub fn momentum_source<F: Fields>(f: &F, mu_l_pa: f64, lambda_l_pa: f64, x: [f64; 4]) -> [f64; 3] {
    let sigma = jet(
        |y: [Dual<f64>; 4]| {
            let g = grad_u(f, y);
            let p = f.p(y);
            let tr = g[0][0] + g[1][1] + g[2][2];
            let mut out = [Dual::cst(0.0); 9];
            for i in 0..3 {
                for j in 0..3 {
                    let eps = (g[i][j] + g[j][i]) * 0.5;
                    let mut s = eps * (2.0 * mu_l_pa);
                    if i == j {
                        s = s + tr * lambda_l_pa - p;
                    }
                    out[3 * i + j] = s;
                }
            }
            out
        },
        x,
    );
    [0, 1, 2].map(|i| -(sigma[3 * i].g[0] + sigma[3 * i + 1].g[1] + sigma[3 * i + 2].g[2]))
}

/// Values and first derivatives of the fields of `f` at `(x, t)`.
pub fn exact_of<F: Fields>(f: &F, x: [f64; 3], t: f64) -> Exact {
    let y = point(x, t);
    let u = jet(|a: [Dual<f64>; 4]| f.u(a), y);
    let [p] = jet(|a: [Dual<f64>; 4]| [f.p(a)], y);
    let [s] = jet(|a: [Dual<f64>; 4]| [f.s(a)], y);
    Exact {
        u: u.map(|c| c.v),
        grad_u: [0, 1, 2].map(|i| [u[i].g[0], u[i].g[1], u[i].g[2]]),
        p: p.v,
        grad_p: [p.g[0], p.g[1], p.g[2]],
        s: s.v,
        grad_s: [s.g[0], s.g[1], s.g[2]],
        du_dt: u.map(|c| c.g[3]),
        dp_dt: p.g[3],
        ds_dt: s.g[3],
        div_du_dt: divergence_rate(f, y),
    }
}
