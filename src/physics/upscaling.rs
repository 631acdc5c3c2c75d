//! Darcy-scale effective viscosity of a Carreau fluid: the interface every upscaling model
//! implements (capillary-bundle models of Cannella and Hirasaki–Pope, the average-viscosity
//! model of Eberhard et al.). See model.md §3 and math-reference §3.
//!
//! A model maps the pore-scale state at a flux face ([`PoreState`]) to the effective viscosity
//! and its partial derivatives ([`EffectiveViscosity`]); the implicit flux closure
//! (`flux_closure`) then solves |q| μ_eff(|q|/n^β, …) = k_r K |∇p| for |q|.

use super::carreau::Carreau;

/// Pore-scale state of one fluid β at a flux integration point (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoreState {
    /// Seepage velocity magnitude |w_β| = |q_β| / n^β [m/s].
    pub seepage_velocity_m_per_s: f64,
    /// Volume fraction n^β = n^F s^β of the fluid [-].
    pub phase_fraction: f64,
    /// Relative permeability k_r^β [-].
    pub k_r: f64,
    /// Intrinsic permeability K [m²].
    pub permeability_m2: f64,
    /// Pressure-gradient magnitude |∇p| [Pa/m] (used only by models that take the macroscopic
    /// gradient directly, such as average-viscosity variant C).
    pub grad_p_pa_per_m: f64,
}

/// Effective viscosity and its partial derivatives with respect to each entry of [`PoreState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveViscosity {
    /// Effective (Darcy-scale) viscosity μ_eff [Pa s].
    pub mu_pa_s: f64,
    /// The shear rate the model evaluated the Carreau law at [1/s] (effective shear rate of a
    /// capillary-bundle model, wall shear rate of the average-viscosity model).
    pub shear_rate_per_s: f64,
    /// ∂μ_eff/∂|w_β| [Pa s²/m].
    pub d_mu_d_velocity: f64,
    /// ∂μ_eff/∂n^β [Pa s].
    pub d_mu_d_phase_fraction: f64,
    /// ∂μ_eff/∂k_r [Pa s].
    pub d_mu_d_kr: f64,
    /// ∂μ_eff/∂|∇p| [Pa s m/Pa].
    pub d_mu_d_grad_p: f64,
}

/// A rheology upscaling model: pore-scale Carreau law → Darcy-scale effective viscosity.
pub trait Upscaling: Send + Sync + std::fmt::Debug {
    /// Short name as used on the command line and in scenario files (e.g. `cannella`).
    fn name(&self) -> &'static str;

    /// Effective viscosity of `fluid` at `state`, with partial derivatives.
    ///
    /// Must stay finite in the degenerate limits k_r → 0, n^β → 0, |w| → 0, and must return
    /// exactly the constant viscosity (derivatives zero) for a Newtonian `fluid`.
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity;
}
