//! Carreau viscosity (docs/model.md §3, docs/rheology.md §1):
//! `μ(γ̇) = μ_∞ + (μ_0 − μ_∞) [1 + (λ γ̇)²]^((n−1)/2)`, shear stress `τ(γ̇) = γ̇ μ(γ̇)`.
//!
//! Units: viscosities in Pa s, λ in s, γ̇ in 1/s, τ in Pa.

use crate::error::{non_negative, positive, Error, Result};
use crate::scalar::Scalar;

/// Parameters of the Carreau law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Carreau {
    /// Zero-shear viscosity μ_0 \[Pa s\].
    pub mu_0_pa_s: f64,
    /// Infinite-shear viscosity μ_∞ \[Pa s\], `0 ≤ μ_∞ ≤ μ_0`.
    pub mu_inf_pa_s: f64,
    /// Time constant λ \[s\].
    pub lambda_s: f64,
    /// Flow index n \[-\], `> 0`.
    pub n: f64,
}

impl Carreau {
    /// Checks the ranges above.
    pub fn validate(&self) -> Result<()> {
        positive("mu_0_pa_s", self.mu_0_pa_s)?;
        non_negative("mu_inf_pa_s", self.mu_inf_pa_s)?;
        if self.mu_inf_pa_s > self.mu_0_pa_s {
            return Err(Error::invalid(
                "mu_inf_pa_s",
                self.mu_inf_pa_s,
                "a value <= mu_0_pa_s",
            ));
        }
        non_negative("lambda_s", self.lambda_s)?;
        positive("n", self.n)
    }

    /// True if the law reduces to the constant μ_0 (μ_0 = μ_∞, λ = 0 or n = 1).
    pub fn is_newtonian(&self) -> bool {
        self.mu_0_pa_s == self.mu_inf_pa_s || self.lambda_s == 0.0 || self.n == 1.0
    }

    /// `μ(γ̇)` \[Pa s\] for `γ̇ ≥ 0` \[1/s\].
    pub fn viscosity<T: Scalar>(&self, g: T) -> T {
        let d = self.mu_0_pa_s - self.mu_inf_pa_s;
        let m = 0.5 * (self.n - 1.0);
        let s = (g * self.lambda_s).sq() + 1.0;
        s.powf(m) * d + self.mu_inf_pa_s
    }

    /// `τ(γ̇) = γ̇ μ(γ̇)` \[Pa\].
    pub fn shear_stress<T: Scalar>(&self, g: T) -> T {
        g * self.viscosity(g)
    }

    /// Analytic `dμ/dγ̇ = (n−1) D λ² γ̇ s^(m−1)` \[Pa s²\], `s = 1 + λ²γ̇²`.
    pub fn viscosity_derivative(&self, g: f64) -> f64 {
        let d = self.mu_0_pa_s - self.mu_inf_pa_s;
        let m = 0.5 * (self.n - 1.0);
        let l2 = self.lambda_s * self.lambda_s;
        (self.n - 1.0) * d * l2 * g * (1.0 + l2 * g * g).powf(m - 1.0)
    }

    /// Analytic `dτ/dγ̇ = μ_∞ + D s^(m−1) (1 + n λ² γ̇²)` \[Pa s\] (docs/rheology.md §1), `> 0`.
    pub fn shear_stress_derivative(&self, g: f64) -> f64 {
        let d = self.mu_0_pa_s - self.mu_inf_pa_s;
        let m = 0.5 * (self.n - 1.0);
        let l2 = self.lambda_s * self.lambda_s;
        self.mu_inf_pa_s + d * (1.0 + l2 * g * g).powf(m - 1.0) * (1.0 + self.n * l2 * g * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;

    /// Cement of docs/model.md §6, Table 1.
    pub(crate) const CEMENT: Carreau = Carreau {
        mu_0_pa_s: 1930.0,
        mu_inf_pa_s: 1.93,
        lambda_s: 1.38,
        n: 0.30,
    };

    #[test]
    fn limits() {
        // μ(0) = μ_0; μ(γ̇ → ∞) → μ_∞ (here λγ̇ = 1.38e8: D (λγ̇)^(n−1) = 1928 · 1.38e8^(−0.7) ≈ 4e-3).
        assert_eq!(CEMENT.viscosity(0.0), 1930.0);
        let big = CEMENT.viscosity(1e8);
        assert!((big - 1.93).abs() < 5e-3, "{big}");
    }

    #[test]
    fn derivatives_match_fd_and_ad() {
        // Plateau, transition and power-law range (λγ̇ = 0.0138, 1.38, 1380).
        for g in [1e-2f64, 1.0, 1e3] {
            // Step 1e-5·max(γ̇, 1 s⁻¹): truncation ~h² μ''' ≲ 1e-8 relative, round-off ~1e-9.
            let h = 1e-5 * g.max(1.0);
            let fd_mu = (CEMENT.viscosity(g + h) - CEMENT.viscosity(g - h)) / (2.0 * h);
            let fd_tau = (CEMENT.shear_stress(g + h) - CEMENT.shear_stress(g - h)) / (2.0 * h);
            let an_mu = CEMENT.viscosity_derivative(g);
            let an_tau = CEMENT.shear_stress_derivative(g);
            assert!(
                (fd_mu - an_mu).abs() <= 1e-7 * an_mu.abs().max(1e-3),
                "{g}: {fd_mu} {an_mu}"
            );
            assert!(
                (fd_tau - an_tau).abs() <= 1e-7 * an_tau.abs(),
                "{g}: {fd_tau} {an_tau}"
            );
            let ad = CEMENT.viscosity(Dual::variable(g, 0)).g[0];
            assert!((ad - an_mu).abs() <= 1e-13 * an_mu.abs(), "{ad} {an_mu}");
        }
    }

    #[test]
    fn validation_names_parameter() {
        let bad = Carreau { n: -1.0, ..CEMENT };
        match bad.validate() {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "n"),
            other => panic!("{other:?}"),
        }
    }
}
