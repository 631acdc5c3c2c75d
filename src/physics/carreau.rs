//! Carreau generalized-Newtonian viscosity law.
//!
//! $$\mu(\dot\gamma) = \mu_\infty + (\mu_0 - \mu_\infty)\,[1 + (\lambda_{rh}\dot\gamma)^2]^{(n_{rh}-1)/2}$$
//!
//! Shear stress $\tau(\dot\gamma) = \mu(\dot\gamma)\,\dot\gamma$, strictly increasing for
//! $n_{rh} > 0$, $\mu_\infty \ge 0$ (docs/rheology.md §1), so it has a unique inverse.
//! Units: viscosities in Pa s, $\lambda_{rh}$ in s, shear rate in 1/s, stress in Pa.
//!
//! The Newtonian case ($\mu_0 = \mu_\infty$, $n_{rh} = 1$ or $\lambda_{rh} = 0$) takes exact,
//! non-iterative paths everywhere ([`Carreau::is_newtonian`]).

use crate::error::{Error, Result};

/// Parameters of the Carreau law. Construct with [`Carreau::new`] (validated) or
/// [`Carreau::newtonian`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Carreau {
    /// Zero-shear viscosity μ_0 \[Pa s\], > 0.
    pub mu_0_pa_s: f64,
    /// Infinite-shear viscosity μ_∞ \[Pa s\], 0 ≤ μ_∞ ≤ μ_0.
    pub mu_inf_pa_s: f64,
    /// Time constant λ_rh \[s\], ≥ 0.
    pub lambda_s: f64,
    /// Power-law index n_rh, 0 < n ≤ 1 (shear-thinning or Newtonian).
    pub n: f64,
}

impl Carreau {
    /// Validated constructor. Errors name the parameter, its value and the allowed range.
    pub fn new(mu_0_pa_s: f64, mu_inf_pa_s: f64, lambda_s: f64, n: f64) -> Result<Self> {
        if !(mu_0_pa_s.is_finite() && mu_0_pa_s > 0.0) {
            return Err(Error::invalid(
                "mu0",
                mu_0_pa_s,
                "a finite viscosity > 0 Pa s",
            ));
        }
        if !(mu_inf_pa_s.is_finite() && mu_inf_pa_s >= 0.0) {
            return Err(Error::invalid(
                "mu-inf",
                mu_inf_pa_s,
                "a finite viscosity >= 0 Pa s",
            ));
        }
        if mu_inf_pa_s > mu_0_pa_s {
            return Err(Error::invalid(
                "mu-inf",
                mu_inf_pa_s,
                format!("a viscosity <= mu0 = {mu_0_pa_s} Pa s (shear-thinning Carreau law)"),
            ));
        }
        if !(lambda_s.is_finite() && lambda_s >= 0.0) {
            return Err(Error::invalid(
                "lambda",
                lambda_s,
                "a finite time constant >= 0 s",
            ));
        }
        if !(n.is_finite() && n > 0.0 && n <= 1.0) {
            return Err(Error::invalid("n", n, "a power-law index in (0, 1]"));
        }
        Ok(Carreau {
            mu_0_pa_s,
            mu_inf_pa_s,
            lambda_s,
            n,
        })
    }

    /// A Newtonian fluid of constant viscosity `mu_pa_s` (> 0).
    pub fn newtonian(mu_pa_s: f64) -> Result<Self> {
        Self::new(mu_pa_s, mu_pa_s, 0.0, 1.0)
    }

    /// True when the law is exactly Newtonian (μ_0 = μ_∞, n = 1 or λ = 0).
    pub fn is_newtonian(&self) -> bool {
        self.mu_0_pa_s == self.mu_inf_pa_s || self.n == 1.0 || self.lambda_s == 0.0
    }

    /// `D = μ_0 − μ_∞` \[Pa s\].
    #[inline]
    fn d(&self) -> f64 {
        self.mu_0_pa_s - self.mu_inf_pa_s
    }

    /// Viscosity μ(γ̇) \[Pa s\] at shear rate `g` ≥ 0 \[1/s\].
    #[inline]
    pub fn viscosity(&self, g: f64) -> f64 {
        if self.is_newtonian() {
            return self.mu_0_pa_s;
        }
        let s = 1.0 + (self.lambda_s * g).powi(2);
        self.mu_inf_pa_s + self.d() * s.powf(0.5 * (self.n - 1.0))
    }

    /// dμ/dγ̇ \[Pa s²\] = D (n−1) λ² γ̇ s^(m−1), s = 1 + λ²γ̇², m = (n−1)/2.
    #[inline]
    pub fn d_viscosity(&self, g: f64) -> f64 {
        if self.is_newtonian() {
            return 0.0;
        }
        let l2 = self.lambda_s * self.lambda_s;
        let s = 1.0 + l2 * g * g;
        self.d() * (self.n - 1.0) * l2 * g * s.powf(0.5 * (self.n - 1.0) - 1.0)
    }

    /// Shear stress τ(γ̇) = μ(γ̇) γ̇ \[Pa\].
    #[inline]
    pub fn shear_stress(&self, g: f64) -> f64 {
        self.viscosity(g) * g
    }

    /// dτ/dγ̇ \[Pa s\] = μ_∞ + D s^(m−1) (1 + n λ² γ̇²) > 0.
    #[inline]
    pub fn d_shear_stress(&self, g: f64) -> f64 {
        if self.is_newtonian() {
            return self.mu_0_pa_s;
        }
        let l2 = self.lambda_s * self.lambda_s;
        let s = 1.0 + l2 * g * g;
        self.mu_inf_pa_s
            + self.d() * s.powf(0.5 * (self.n - 1.0) - 1.0) * (1.0 + self.n * l2 * g * g)
    }

    /// Inverse of the shear stress: the shear rate γ̇ ≥ 0 with τ(γ̇) = `tau` (≥ 0 Pa).
    ///
    /// Newtonian: exact, γ̇ = τ/μ_0. Otherwise safeguarded Newton on y = ln γ̇ inside the
    /// bracket [τ/μ_0, τ/μ_∞] (μ_∞ > 0) or an expanding bracket (μ_∞ = 0); converges to
    /// ~1e-15 relative in a handful of iterations.
    pub fn shear_rate_from_stress(&self, tau: f64) -> f64 {
        if tau <= 0.0 {
            return 0.0;
        }
        if self.is_newtonian() {
            return tau / self.mu_0_pa_s;
        }
        // Bracket in log space: tau is increasing, mu <= mu_0 so g >= tau/mu_0.
        let mut lo = (tau / self.mu_0_pa_s).ln();
        let mut hi = if self.mu_inf_pa_s > 0.0 {
            (tau / self.mu_inf_pa_s).ln()
        } else {
            let mut h = lo + std::f64::consts::LN_2;
            while self.shear_stress(h.exp()) < tau {
                h += 2.0 * (h - lo).max(std::f64::consts::LN_2);
            }
            h
        };
        // Start from the Newtonian guess, the low end, and Newton in y = ln g.
        let mut y = lo;
        for _ in 0..200 {
            let g = y.exp();
            let r = self.shear_stress(g) - tau;
            if r == 0.0 {
                return g;
            }
            if r < 0.0 {
                lo = y;
            } else {
                hi = y;
            }
            // d tau / d y = g tau'(g)
            let slope = g * self.d_shear_stress(g);
            let mut y_new = y - r / slope;
            if !(y_new > lo && y_new < hi) {
                y_new = 0.5 * (lo + hi);
            }
            if (y_new - y).abs() <= 1e-15 * y.abs().max(1.0)
                || (hi - lo) <= 1e-15 * hi.abs().max(1.0)
            {
                return y_new.exp();
            }
            y = y_new;
        }
        y.exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cement() -> Carreau {
        Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
    }

    #[test]
    fn newtonian_is_constant_and_exact() {
        let f = Carreau::newtonian(2.5).unwrap();
        for g in [0.0, 1e-6, 1.0, 1e6] {
            assert_eq!(f.viscosity(g), 2.5);
            assert_eq!(f.shear_rate_from_stress(2.5 * g), g);
        }
    }

    #[test]
    fn inverse_round_trips_over_twelve_decades() {
        let f = cement();
        for k in -6..=6 {
            let g = 10f64.powi(k);
            let back = f.shear_rate_from_stress(f.shear_stress(g));
            assert!((back - g).abs() <= 1e-12 * g, "g={g} back={back}");
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        // Plateau (λγ̇ ≪ 1), transition (λγ̇ ~ 1), power-law range (λγ̇ ≫ 1).
        let f = cement();
        for g in [1e-3, 0.7, 3e2] {
            let h = 1e-4 * g;
            let fd_mu = (f.viscosity(g + h) - f.viscosity(g - h)) / (2.0 * h);
            let fd_tau = (f.shear_stress(g + h) - f.shear_stress(g - h)) / (2.0 * h);
            // Central differences: truncation O(h²) relative (≤ 1e-7 at h = 1e-4 γ̇) plus
            // round-off ≈ 4 ε |f| / h, which dominates on the plateau where dμ/dγ̇ → 0.
            let round_mu = 4.0 * f64::EPSILON * f.viscosity(g) / h;
            let round_tau = 4.0 * f64::EPSILON * f.shear_stress(g) / h;
            assert!(
                (fd_mu - f.d_viscosity(g)).abs() <= 1e-6 * f.d_viscosity(g).abs() + round_mu,
                "g={g}"
            );
            assert!(
                (fd_tau - f.d_shear_stress(g)).abs() <= 1e-6 * f.d_shear_stress(g) + round_tau,
                "g={g}"
            );
        }
    }

    #[test]
    fn rejects_invalid_parameters_by_name() {
        let e = Carreau::new(1.0, 2.0, 1.0, 0.5).unwrap_err().to_string();
        assert!(e.contains("mu-inf") && e.contains('2'), "{e}");
        assert!(Carreau::new(-1.0, 0.0, 1.0, 0.5)
            .unwrap_err()
            .to_string()
            .contains("mu0"));
        assert!(Carreau::new(1.0, 0.0, 1.0, 0.0)
            .unwrap_err()
            .to_string()
            .contains("n"));
    }
}
