//! Linear elasticity, `p ≡ 0`: `−div σ_E(u) = f_u`,
//! `u = (a_x, a_y, a_z) sin πx sin πy sin πz` (time independent; vanishes on ∂Ω).
//!
//! Exercises: the Q1 momentum operator alone (both Lamé terms, all cross derivatives).

use super::fields::{exact_of, momentum_source, point, wave, Dimension, Exact, Fields};
use crate::error::{non_negative, positive, Result};
use crate::scalar::Scalar;

/// Parameters of the elasticity case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elasticity {
    /// Lamé shear modulus μ_L \[Pa\].
    pub mu_l_pa: f64,
    /// Lamé first parameter λ_L \[Pa\].
    pub lambda_l_pa: f64,
    /// Amplitudes `(a_x, a_y, a_z)` \[m\]; e.g. `(0.01, 0.02, 0.03)`.
    pub amplitude_m: [f64; 3],
}

/// Source of the elasticity case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticitySource {
    /// Body force `f_u = −div σ_E` \[Pa/m = N/m³\].
    pub f_u: [f64; 3],
}

impl Elasticity {
    /// The field used by the reference-code comparison: amplitudes (0.01, 0.02, 0.03) m.
    pub fn reference(mu_l_pa: f64, lambda_l_pa: f64) -> Self {
        Elasticity {
            mu_l_pa,
            lambda_l_pa,
            amplitude_m: [0.01, 0.02, 0.03],
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        positive("mu_l_pa", self.mu_l_pa)?;
        non_negative("lambda_l_pa", self.lambda_l_pa)
    }

    /// Exact fields (`p = 0`, `s = 1`; `t` is ignored).
    pub fn exact(&self, x: [f64; 3], t: f64) -> Exact {
        exact_of(self, x, t)
    }

    /// Manufactured body force.
    pub fn source(&self, x: [f64; 3], t: f64) -> ElasticitySource {
        ElasticitySource {
            f_u: momentum_source(self, self.mu_l_pa, self.lambda_l_pa, point(x, t)),
        }
    }
}

impl Fields for Elasticity {
    fn u<T: Scalar>(&self, x: [T; 4]) -> [T; 3] {
        let w = wave(Dimension::Three, &x);
        self.amplitude_m.map(|a| w * a)
    }
    fn p<T: Scalar>(&self, _x: [T; 4]) -> T {
        T::cst(0.0)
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
    fn source_matches_hand_derivation() {
        // For u_i = a_i S, S = sin πx sin πy sin πz:
        // −div σ_E = −μ Δu − (λ+μ) ∇(div u), Δu_i = −3π² a_i S,
        // ∂_i ∂_j S = π² c_i c_j (Π_{k≠i,j} s_k) for i ≠ j, ∂_i² S = −π² S.
        let e = Elasticity::reference(2.0, 3.0);
        let x = [0.3, 0.45, 0.8];
        let (s, c) = (x.map(|v| (PI * v).sin()), x.map(|v| (PI * v).cos()));
        let big_s = s[0] * s[1] * s[2];
        let hess = |i: usize, j: usize| {
            if i == j {
                -PI * PI * big_s
            } else {
                let k = 3 - i - j;
                PI * PI * c[i] * c[j] * s[k]
            }
        };
        let a = e.amplitude_m;
        for i in 0..3 {
            let grad_div: f64 = (0..3).map(|j| a[j] * hess(i, j)).sum();
            let expected = -e.mu_l_pa * (-3.0 * PI * PI * a[i] * big_s)
                - (e.lambda_l_pa + e.mu_l_pa) * grad_div;
            let got = e.source(x, 0.0).f_u[i];
            // Same formula evaluated two ways: round-off only.
            assert!(
                (got - expected).abs() < 1e-13 * (1.0 + expected.abs()),
                "{i}: {got} {expected}"
            );
        }
    }
}
