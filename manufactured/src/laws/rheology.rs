//! Darcy-scale phase viscosity and the implicit Darcy flux closure (docs/model.md §2–3,
//! docs/rheology.md §4, §6, §7).
//!
//! A phase is Newtonian (constant μ) or Carreau with an upscaling model mapping the seepage
//! velocity `|w| = |q|/n^β` to the effective viscosity `μ_eff(|w|)`. The flux
//! `q = −(k_r K/μ_eff) ∇p` is implicit: `|q| μ_eff(|q|/n^β) = k_r K |∇p|`, solved here in `f64`
//! and lifted to dual numbers by [`crate::roots::polish`].

use crate::dual::Dual;
use crate::error::{positive, Result};
use crate::laws::average_viscosity;
use crate::laws::capillary_bundle::{self, C_CANNELLA, C_HIRASAKI_POPE};
use crate::laws::carreau::Carreau;
use crate::roots::{polish, solve_increasing};
use crate::scalar::Scalar;

/// Upscaling of a pore-scale Carreau law to the Darcy scale (docs/model.md §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Upscaling {
    /// Capillary bundle, `C = 6.0` (Cannella et al. 1988).
    Cannella,
    /// Capillary bundle, `C = 0.69` (Hirasaki & Pope 1974).
    HirasakiPope,
    /// Area-averaged viscosity in a capillary of radius `char_radius_m` carrying the seepage
    /// velocity, variant A (docs/rheology.md §4.2, §4.4).
    AverageViscosity {
        /// Characteristic pore radius R_char \[m\].
        char_radius_m: f64,
    },
}

/// Rheology of one fluid phase at the Darcy scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rheology {
    /// Constant viscosity.
    Newtonian {
        /// Viscosity μ \[Pa s\].
        mu_pa_s: f64,
    },
    /// Carreau fluid with an upscaling model.
    Carreau {
        /// Pore-scale Carreau law.
        law: Carreau,
        /// Darcy-scale upscaling.
        upscaling: Upscaling,
    },
}

/// Below this `λ γ̇` (Newtonian estimate) the phase is on its zero-shear plateau to round-off.
const PLATEAU: f64 = 1e-8;

impl Rheology {
    /// Checks the parameters (names the offending field).
    pub fn validate(&self) -> Result<()> {
        match self {
            Rheology::Newtonian { mu_pa_s } => positive("mu_pa_s", *mu_pa_s),
            Rheology::Carreau { law, upscaling } => {
                law.validate()?;
                if let Upscaling::AverageViscosity { char_radius_m } = upscaling {
                    positive("char_radius_m", *char_radius_m)?;
                }
                Ok(())
            }
        }
    }

    /// Zero-rate viscosity \[Pa s\].
    pub fn mu_zero_pa_s(&self) -> f64 {
        match self {
            Rheology::Newtonian { mu_pa_s } => *mu_pa_s,
            Rheology::Carreau { law, .. } => law.mu_0_pa_s,
        }
    }

    /// `μ_eff` \[Pa s\] at seepage velocity `w ≥ 0` \[m/s\], volume fraction `n_beta`, relative
    /// permeability `kr` and intrinsic permeability `k_m2` (the latter three are used by the
    /// capillary-bundle models only). Explicit in `w` (used by Buckley–Leverett).
    pub fn viscosity_at_seepage<T: Scalar>(&self, w: T, n_beta: T, kr: T, k_m2: f64) -> Result<T> {
        match self {
            Rheology::Newtonian { mu_pa_s } => Ok(T::cst(*mu_pa_s)),
            Rheology::Carreau { law, upscaling } => {
                if law.is_newtonian() {
                    return Ok(T::cst(law.mu_0_pa_s));
                }
                match upscaling {
                    Upscaling::Cannella | Upscaling::HirasakiPope => {
                        if w.re() == 0.0 || kr.re() <= 0.0 {
                            return Ok(T::cst(law.mu_0_pa_s));
                        }
                        let c = bundle_constant(upscaling);
                        let g = capillary_bundle::shear_rate(c, law.n, w, n_beta, kr, k_m2);
                        Ok(law.viscosity(g))
                    }
                    Upscaling::AverageViscosity { char_radius_m } => {
                        average_viscosity::viscosity_at_velocity(law, *char_radius_m, w)
                    }
                }
            }
        }
    }

    /// Darcy flux `q = −(k_r K/μ_eff) ∇p` \[m/s\] with `μ_eff` from the implicit closure
    /// `|q| μ_eff(|q|/n^β) = k_r K |∇p|`; returns `(q, μ_eff)`.
    ///
    /// `kr ≤ 0` gives `q = 0`. On the zero-shear plateau (Newtonian estimate `λ γ̇ < 1e-8`,
    /// including `∇p = 0`) `μ_eff = μ_0` with zero derivative: the neglected dependence is
    /// `O((λγ̇)²)` relative, below round-off.
    pub fn darcy_flux<T: Scalar>(
        &self,
        kr: T,
        n_beta: T,
        k_m2: f64,
        grad_p: [T; 3],
    ) -> Result<([T; 3], T)> {
        let mu = self.closure_viscosity(kr, n_beta, k_m2, grad_p)?;
        let mob = kr * k_m2 / mu;
        Ok((grad_p.map(|g| -(mob * g)), mu))
    }

    fn closure_viscosity<T: Scalar>(
        &self,
        kr: T,
        n_beta: T,
        k_m2: f64,
        grad_p: [T; 3],
    ) -> Result<T> {
        let law = match self {
            Rheology::Newtonian { mu_pa_s } => return Ok(T::cst(*mu_pa_s)),
            Rheology::Carreau { law, .. } if law.is_newtonian() => {
                return Ok(T::cst(law.mu_0_pa_s))
            }
            Rheology::Carreau { law, .. } => law,
        };
        let upscaling = match self {
            Rheology::Carreau { upscaling, .. } => upscaling,
            Rheology::Newtonian { .. } => unreachable!("handled above"),
        };
        let mu0 = law.mu_0_pa_s;
        if kr.re() <= 0.0 {
            return Ok(T::cst(mu0));
        }
        let gp2 = grad_p[0].sq() + grad_p[1].sq() + grad_p[2].sq();
        if gp2.re() == 0.0 {
            return Ok(T::cst(mu0));
        }
        let q_newt = kr * k_m2 * gp2.sqrt() / mu0; // Newtonian flux estimate |q| at μ_0
        match upscaling {
            Upscaling::Cannella | Upscaling::HirasakiPope => {
                // γ̇ = a |q|, a = 4 C B / sqrt(8 n^β k_r K); |q| μ(a|q|) = k_r K|∇p|
                // ⇔ τ(γ̇) = a k_r K |∇p| =: τ_t (τ increasing).
                let c = bundle_constant(upscaling);
                let a = (n_beta * kr * (8.0 * k_m2)).sqrt().recip()
                    * (4.0 * c * capillary_bundle::bracket_factor(law.n));
                let g_newt = a * q_newt;
                if law.lambda_s * g_newt.re() < PLATEAU {
                    return Ok(T::cst(mu0));
                }
                let tau_t = a * kr * k_m2 * gp2.sqrt();
                let tt = tau_t.re();
                let y = solve_increasing(
                    "flux closure (capillary bundle): tau(g) = a k_r K |grad p|",
                    |y| {
                        let v = law.shear_stress(Dual::variable(y.exp(), 0));
                        (v.v.ln() - tt.ln(), v.g[0] * y.exp() / v.v)
                    },
                    g_newt.re().ln(),
                    std::f64::consts::LN_2,
                )?;
                let g = polish(y.exp(), |g: Dual<T>| {
                    law.shear_stress(g).ln() - Dual::constant(tau_t).ln()
                });
                Ok(law.viscosity(g))
            }
            Upscaling::AverageViscosity { char_radius_m } => {
                let psi = kr * k_m2 * gp2.sqrt() / n_beta;
                average_viscosity::viscosity_at_psi(law, *char_radius_m, psi)
            }
        }
    }
}

fn bundle_constant(u: &Upscaling) -> f64 {
    match u {
        Upscaling::Cannella => C_CANNELLA,
        Upscaling::HirasakiPope => C_HIRASAKI_POPE,
        Upscaling::AverageViscosity { .. } => unreachable!("not a capillary-bundle model"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CEMENT: Carreau = Carreau {
        mu_0_pa_s: 1930.0,
        mu_inf_pa_s: 1.93,
        lambda_s: 1.38,
        n: 0.30,
    };

    fn all() -> [Rheology; 3] {
        [
            Rheology::Carreau {
                law: CEMENT,
                upscaling: Upscaling::Cannella,
            },
            Rheology::Carreau {
                law: CEMENT,
                upscaling: Upscaling::HirasakiPope,
            },
            Rheology::Carreau {
                law: CEMENT,
                upscaling: Upscaling::AverageViscosity {
                    char_radius_m: 0.32e-3,
                },
            },
        ]
    }

    #[test]
    fn closure_is_consistent_with_explicit_viscosity() {
        // |q| μ_eff(|q|/n^β) = k_r K |∇p| must hold at the returned flux, for each model, from
        // the plateau to the power-law range (|∇p| = 1e2 … 1e8 Pa/m with K = 2.1e-9 m²).
        let (kr, nb, k) = (0.3, 0.46, 2.1e-9);
        for r in all() {
            for gp in [1e2, 1e5, 1e8] {
                let grad = [gp * 0.6, -gp * 0.8, 0.0];
                let (q, mu) = r.darcy_flux(kr, nb, k, grad).unwrap();
                let qn = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                let mu_explicit = r.viscosity_at_seepage(qn / nb, nb, kr, k).unwrap();
                assert!(
                    (mu - mu_explicit).abs() < 1e-11 * mu,
                    "{r:?} {gp}: {mu} {mu_explicit}"
                );
                assert!((qn * mu - kr * k * gp).abs() < 1e-11 * kr * k * gp);
            }
        }
    }

    #[test]
    fn paper_viscosities_at_3e_2_m_per_s() {
        // docs/model.md §3 (computed independently there): at |w| = 3e-2 m/s, variant A with
        // R = 0.32 mm ≈ 115 Pa s, Hirasaki–Pope ≈ 22 Pa s, Cannella ≈ 6 Pa s. The bundle values
        // are reproduced with the cement filling the pores: k_r = 1, n^β = n^F = 0.92,
        // K = 2.1e-9 m² (docs/model.md §6.2). Tolerance: half a unit of the last quoted digit.
        let (nb, k, kr) = (0.92, 2.1e-9, 1.0);
        let w = 3e-2;
        let [c, hp, av] = all().map(|r| r.viscosity_at_seepage(w, nb, kr, k).unwrap());
        assert!((av - 115.0).abs() <= 0.5, "average {av}");
        assert!((hp - 22.0).abs() <= 0.5, "Hirasaki-Pope {hp}");
        assert!((c - 6.0).abs() <= 0.5, "Cannella {c}");
    }

    #[test]
    fn flux_derivatives_match_fd() {
        // ∂q/∂(∇p) and ∂q/∂k_r by AD (first and second order) vs central FD of the f64 path.
        let (kr, nb, k) = (0.3, 0.46, 2.1e-9);
        for r in all() {
            let gp = [3e5, -2e5, 1e5];
            let f = |kr: f64, gx: f64| r.darcy_flux(kr, nb, k, [gx, gp[1], gp[2]]).unwrap().0[0];
            let x: Dual<Dual<f64>> = Dual::variable(Dual::variable(gp[0], 0), 0);
            let krd: Dual<Dual<f64>> = Dual::variable(Dual::variable(kr, 1), 1);
            let (q, _) = r
                .darcy_flux(
                    krd,
                    Dual::cst(nb),
                    k,
                    [x, Dual::cst(gp[1]), Dual::cst(gp[2])],
                )
                .unwrap();
            let h = 1e-5 * gp[0];
            let fd = (f(kr, gp[0] + h) - f(kr, gp[0] - h)) / (2.0 * h);
            assert!(
                (q[0].g[0].v - fd).abs() < 1e-6 * fd.abs(),
                "{r:?}: {} {fd}",
                q[0].g[0].v
            );
            let hk = 1e-6;
            let fdk = (f(kr + hk, gp[0]) - f(kr - hk, gp[0])) / (2.0 * hk);
            assert!((q[0].g[1].v - fdk).abs() < 1e-6 * fdk.abs());
            // Second derivative ∂²q_x/∂g_x² against FD of the AD first derivative.
            let d1 = |gx: f64| {
                let xd = Dual::variable(gx, 0);
                r.darcy_flux(
                    Dual::cst(kr),
                    Dual::cst(nb),
                    k,
                    [xd, Dual::cst(gp[1]), Dual::cst(gp[2])],
                )
                .unwrap()
                .0[0]
                    .g[0]
            };
            let fd2 = (d1(gp[0] + h) - d1(gp[0] - h)) / (2.0 * h);
            let ad2 = q[0].g[0].g[0];
            assert!((ad2 - fd2).abs() < 1e-5 * ad2.abs(), "{r:?}: {ad2} {fd2}");
        }
    }
}
