//! PLACEHOLDER — NOT the average-viscosity model. This file exists only so that the code that
//! refers to the average-viscosity API (the `UpscalingModel` config enum, the `rheology` CLI)
//! compiles on this branch; the real Eberhard et al. (2019) model (math-reference §3,
//! variants A, B, C) is implemented on another branch and replaces this file at merge.
//!
//! Until then [`AverageViscosity::effective_viscosity`] returns the Carreau viscosity at the
//! Newtonian wall shear rate 4|w|/R of a capillary of radius R = r_char, for every variant.
//! Its values are not the model's and are deliberately not tested.

use super::carreau::Carreau;
use super::upscaling::{EffectiveViscosity, PoreState, Upscaling};
use crate::error::{Error, Result};

/// How pressure gradient and velocity are linked inside the capillary (math-reference §3.2).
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
    /// Exact capillary kinematics (default).
    #[default]
    A,
    /// Poiseuille relation with the averaged viscosity.
    B,
    /// Wall shear stress from the macroscopic pressure gradient.
    C,
}

/// Average-viscosity upscaling with characteristic pore radius `r_char_m` (PLACEHOLDER).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AverageViscosity {
    /// Characteristic pore radius R_char [m], > 0.
    pub r_char_m: f64,
    /// Kinematic variant.
    pub variant: Variant,
}

impl AverageViscosity {
    /// Validated constructor: R_char finite and > 0 (error names `r-char`).
    pub fn new(r_char_m: f64, variant: Variant) -> Result<Self> {
        if !(r_char_m.is_finite() && r_char_m > 0.0) {
            return Err(Error::invalid("r-char", r_char_m, "a finite radius > 0 m"));
        }
        Ok(AverageViscosity { r_char_m, variant })
    }
}

impl Upscaling for AverageViscosity {
    fn name(&self) -> &'static str {
        "average-viscosity"
    }

    /// PLACEHOLDER: μ(4|w|/R) with its velocity derivative; not the average-viscosity model.
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        let rate = 4.0 / self.r_char_m;
        let g = rate * state.seepage_velocity_m_per_s.abs();
        EffectiveViscosity {
            mu_pa_s: fluid.viscosity(g),
            shear_rate_per_s: g,
            d_mu_d_velocity: fluid.d_viscosity(g) * rate,
            d_mu_d_phase_fraction: 0.0,
            d_mu_d_kr: 0.0,
            d_mu_d_grad_p: 0.0,
        }
    }
}
