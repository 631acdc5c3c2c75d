//! Single-phase Biot (incompressible constituents): `−div(σ_E(u) − p I) = f_u`,
//! `div(∂u/∂t) + div q = f_p`, `q = −(K/μ) ∇p`, with
//! `u = U τ(t) x(1−x)y(1−y)z(1−z) (1, −1, 1)`, `p = P (1 + τ(t) sin πx sin πy sin πz)`.
//!
//! Exercises: momentum with the pressure coupling `−∇p`, the deformation-rate term
//! `div ∂u/∂t`, and the Darcy flux; `u = 0` on ∂Ω, `p = P` on ∂Ω.

use super::fields::{
    bubble, direction, divergence_rate, exact_of, grad_p, momentum_source, point, wave, Dimension,
    Exact, Fields, TimeLaw,
};
use crate::dual::{jet, Dual};
use crate::error::{non_negative, positive, Result};
use crate::scalar::Scalar;

/// Parameters of the Biot case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biot {
    /// Lamé shear modulus μ_L \[Pa\].
    pub mu_l_pa: f64,
    /// Lamé first parameter λ_L \[Pa\].
    pub lambda_l_pa: f64,
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Fluid viscosity μ \[Pa s\].
    pub mu_fluid_pa_s: f64,
    /// Displacement scale U \[m/s\] (multiplies τ(t), which is in s).
    pub u_scale_m_per_s: f64,
    /// Pressure scale P \[Pa\]: `p = P (1 + τ(t)/(1 s) · wave)`.
    pub p_scale_pa: f64,
    /// 3D or plane strain.
    pub dimension: Dimension,
    /// Time factor.
    pub time_law: TimeLaw,
}

/// Sources of the Biot case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiotSource {
    /// Momentum source \[N/m³\].
    pub f_u: [f64; 3],
    /// Fluid (mixture volume) balance source \[1/s\].
    pub f_p: f64,
}

impl Biot {
    /// All moduli, K, μ and scales 1, 3D, linear in time.
    pub fn unit(dimension: Dimension, time_law: TimeLaw) -> Self {
        Biot {
            mu_l_pa: 1.0,
            lambda_l_pa: 1.0,
            permeability_m2: 1.0,
            mu_fluid_pa_s: 1.0,
            u_scale_m_per_s: 1.0,
            p_scale_pa: 1.0,
            dimension,
            time_law,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        positive("mu_l_pa", self.mu_l_pa)?;
        non_negative("lambda_l_pa", self.lambda_l_pa)?;
        positive("permeability_m2", self.permeability_m2)?;
        positive("mu_fluid_pa_s", self.mu_fluid_pa_s)?;
        if let TimeLaw::Saturating { time_constant_s } = self.time_law {
            positive("time_constant_s", time_constant_s)?;
        }
        Ok(())
    }

    /// Exact fields (`s = 1`).
    pub fn exact(&self, x: [f64; 3], t: f64) -> Exact {
        exact_of(self, x, t)
    }

    /// Darcy flux `q = −(K/μ) ∇p` \[m/s\] in `T`.
    pub fn flux<T: Scalar>(&self, x: [T; 4]) -> [T; 3] {
        let m = self.permeability_m2 / self.mu_fluid_pa_s;
        grad_p(self, x).map(|g| -(g * m))
    }

    /// Manufactured sources.
    pub fn source(&self, x: [f64; 3], t: f64) -> BiotSource {
        let y = point(x, t);
        let q = jet(|a: [Dual<f64>; 4]| self.flux(a), y);
        let div_q = q[0].g[0] + q[1].g[1] + q[2].g[2];
        BiotSource {
            f_u: momentum_source(self, self.mu_l_pa, self.lambda_l_pa, y),
            f_p: divergence_rate(self, y) + div_q,
        }
    }
}

impl Fields for Biot {
    fn u<T: Scalar>(&self, x: [T; 4]) -> [T; 3] {
        let b = bubble(self.dimension, &x) * self.time_law.tau(x[3]) * self.u_scale_m_per_s;
        direction(self.dimension).map(|d| b * d)
    }
    fn p<T: Scalar>(&self, x: [T; 4]) -> T {
        (wave(self.dimension, &x) * self.time_law.tau(x[3]) + 1.0) * self.p_scale_pa
    }
    fn s<T: Scalar>(&self, _x: [T; 4]) -> T {
        T::cst(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn fluid_source_matches_hand_derivation() {
        // 3D, linear in t, unit parameters:
        // div ∂u/∂t = b'(x) − b'(y)·… : ∂_x[x(1−x)]·Y·Z − X·∂_y[y(1−y)]·Z + X·Y·∂_z[z(1−z)],
        // div q = −Δp = 3π² t S.
        let b = Biot::unit(Dimension::Three, TimeLaw::Linear);
        let (x, t) = ([0.2, 0.7, 0.4], 0.6);
        let f = |a: f64| a * (1.0 - a);
        let df = |a: f64| 1.0 - 2.0 * a;
        let div_rate = df(x[0]) * f(x[1]) * f(x[2]) - f(x[0]) * df(x[1]) * f(x[2])
            + f(x[0]) * f(x[1]) * df(x[2]);
        let s: f64 = x.iter().map(|v| (PI * v).sin()).product();
        let expected = div_rate + 3.0 * PI * PI * t * s;
        let got = b.source(x, t).f_p;
        assert!((got - expected).abs() < 1e-13, "{got} {expected}");
        let e = b.exact(x, t);
        assert!((e.div_du_dt - div_rate).abs() < 1e-15);
        assert!((e.dp_dt - s).abs() < 1e-15);
    }

    #[test]
    fn saturating_time_law_derivative() {
        // τ = 1 − e^{−t}: ∂p/∂t = e^{−t} S; ∂u/∂t = e^{−t} × bubble × direction.
        let b = Biot::unit(
            Dimension::Three,
            TimeLaw::Saturating {
                time_constant_s: 1.0,
            },
        );
        let (x, t) = ([0.2, 0.7, 0.4], 0.6);
        let s: f64 = x.iter().map(|v| (PI * v).sin()).product();
        let e = b.exact(x, t);
        assert!((e.p - (1.0 + (1.0 - (-t).exp()) * s)).abs() < 1e-15);
        assert!((e.dp_dt - (-t).exp() * s).abs() < 1e-15);
    }
}
