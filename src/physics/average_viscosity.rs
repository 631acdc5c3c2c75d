//! Average-viscosity upscaling of Eberhard et al. 2019 (Front. Phys. 7:71), as implemented in
//! math-reference §3.
//!
//! A pore is a straight capillary of characteristic radius R_char [m]. The local Carreau
//! viscosity μ(g(r)) is resolved across its cross-section and the Darcy-scale viscosity is its
//! area average (math-reference (1.2)):
//!
//! $$\mu_{eff} = \langle\mu\rangle(g_w) = \frac{2}{\tau_w^2}\int_0^{g_w}\tau\,\mu\,\tau'\,dg .$$
//!
//! How the wall shear rate g_w is obtained is not fixed by the readable source
//! (math-reference §3.2, ambiguity 1); the [`Variant`] switch selects:
//!
//! - **A** (default): exact capillary kinematics, the capillary carries the seepage velocity
//!   ū = |w_β| [m/s]: R J(g_w)/τ(g_w)³ = ū (math-reference (1.1), §3.4).
//! - **B**: self-consistent Poiseuille relation τ(g_w) = 4⟨μ⟩(g_w) ū/R.
//! - **C**: wall stress from the macroscopic gradient, τ_w = R|∇p|/2.
//!
//! The velocity is the seepage velocity, so μ_eff does not depend on n^β, k_r or K directly:
//! those partial derivatives are zero; A and B depend on |w_β| only, C on |∇p| only.

use super::carreau::Carreau;
use super::tube_flow::{kernel_from_mean_velocity, kernel_poiseuille_consistent, TubeKernel};
use super::upscaling::{EffectiveViscosity, PoreState, Upscaling};
use crate::error::{Error, Result};

/// How the capillary's wall shear rate is linked to the Darcy-scale state (math-reference §3.2).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Exact capillary kinematics: R J(g_w)/τ_w³ = |w_β| (math-reference §3.4).
    #[default]
    A,
    /// Self-consistent Poiseuille relation τ_w = 4⟨μ⟩(τ_w)|w_β|/R.
    B,
    /// Macroscopic gradient: τ_w = R|∇p|/2.
    C,
}

/// The Eberhard average-viscosity model with characteristic pore radius `r_char_m` [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AverageViscosity {
    /// Characteristic capillary (pore) radius R_char [m], > 0 (0.32 mm in the source paper).
    pub r_char_m: f64,
    /// Link between wall shear rate and Darcy-scale state.
    pub variant: Variant,
}

impl AverageViscosity {
    /// Validated constructor: `r_char_m` finite and > 0 (error names `r-char`).
    pub fn new(r_char_m: f64, variant: Variant) -> Result<Self> {
        if !(r_char_m.is_finite() && r_char_m > 0.0) {
            return Err(Error::invalid(
                "r-char",
                r_char_m,
                "a finite pore radius > 0 m",
            ));
        }
        Ok(AverageViscosity { r_char_m, variant })
    }
}

fn constant(mu: f64, shear_rate: f64) -> EffectiveViscosity {
    EffectiveViscosity {
        mu_pa_s: mu,
        shear_rate_per_s: shear_rate,
        d_mu_d_velocity: 0.0,
        d_mu_d_phase_fraction: 0.0,
        d_mu_d_kr: 0.0,
        d_mu_d_grad_p: 0.0,
    }
}

impl Upscaling for AverageViscosity {
    fn name(&self) -> &'static str {
        "average-viscosity"
    }

    /// μ_eff = ⟨μ⟩(g_w) with g_w from the [`Variant`]; `shear_rate_per_s` is g_w.
    ///
    /// Limits: a Newtonian `fluid` returns μ_0 exactly with zero derivatives; |w| → 0 (below
    /// 1e-14 R/λ, math-reference §3.4 step 1) or |∇p| → 0 (variant C) returns the plateau μ_0
    /// with zero derivative (⟨μ⟩ = μ_0 − O(ū²)); a non-finite input returns the high-shear
    /// limit μ_∞ with zero derivatives. Cost: a few closed-form evaluations, no allocation.
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        let r = self.r_char_m;
        if fluid.is_newtonian() {
            let g = match self.variant {
                Variant::A | Variant::B => 4.0 * state.seepage_velocity_m_per_s / r,
                Variant::C => 0.5 * r * state.grad_p_pa_per_m / fluid.mu_0_pa_s,
            };
            return constant(
                fluid.mu_0_pa_s,
                if g.is_finite() { g.max(0.0) } else { 0.0 },
            );
        }
        match self.variant {
            Variant::A | Variant::B => {
                let u = state.seepage_velocity_m_per_s;
                if u.is_infinite() {
                    return constant(fluid.mu_inf_pa_s, f64::INFINITY);
                }
                // Step 1 of §3.4: below this the viscosity is μ_0 to round-off.
                if u.is_nan() || u <= 1e-14 * r / fluid.lambda_s {
                    return constant(fluid.mu_0_pa_s, 0.0);
                }
                let (k, slope): (TubeKernel, f64) = match self.variant {
                    Variant::A => {
                        let k = kernel_from_mean_velocity(fluid, r, u);
                        (k, k.d_ln_mean_velocity_d_ln_wall_shear_rate())
                    }
                    _ => kernel_poiseuille_consistent(fluid, r, u),
                };
                // d⟨μ⟩/dū = (d⟨μ⟩/dg_w)/(dū/dg_w), dū/dg_w = (ū/g_w)·d ln ū/d ln g_w (§3.4 step 4;
                // for B, ū = Rτ/(4⟨μ⟩) has the slope d ln(τ/⟨μ⟩)/d ln g_w).
                let g = k.wall_shear_rate_per_s;
                let d_mu = k.d_area_mean_viscosity() * g / (u * slope);
                EffectiveViscosity {
                    mu_pa_s: k.area_mean_viscosity_pa_s,
                    shear_rate_per_s: g,
                    d_mu_d_velocity: d_mu,
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_grad_p: 0.0,
                }
            }
            Variant::C => {
                let grad_p = state.grad_p_pa_per_m;
                if grad_p.is_infinite() {
                    return constant(fluid.mu_inf_pa_s, f64::INFINITY);
                }
                if grad_p.is_nan() || grad_p <= 0.0 {
                    return constant(fluid.mu_0_pa_s, 0.0);
                }
                let tau_w = 0.5 * r * grad_p;
                let g = fluid.shear_rate_from_stress(tau_w);
                let k = TubeKernel::new(fluid, g);
                // d⟨μ⟩/d|∇p| = (d⟨μ⟩/dg_w)(dg_w/dτ_w)(dτ_w/d|∇p|) = ⟨μ⟩'/τ'(g_w) · R/2.
                let d_mu = k.d_area_mean_viscosity() / k.d_wall_shear_stress_pa_s * 0.5 * r;
                EffectiveViscosity {
                    mu_pa_s: k.area_mean_viscosity_pa_s,
                    shear_rate_per_s: g,
                    d_mu_d_velocity: 0.0,
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_grad_p: d_mu,
                }
            }
        }
    }
}
