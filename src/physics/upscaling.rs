//! Darcy-scale effective viscosity of a Carreau fluid: the interface every upscaling model
//! implements (capillary-bundle models of Cannella and Hirasaki–Pope, the average-viscosity
//! model of Eberhard et al.). See docs/model.md §3 and docs/rheology.md §4.
//!
//! A model maps the pore-scale state at a flux face ([`PoreState`]) to the effective viscosity
//! and its partial derivatives ([`EffectiveViscosity`]); the implicit flux closure
//! (`flux_closure`) then solves |q| μ_eff(|q|/n^β, …) = k_r K |∇p| for |q|.

use super::carreau::Carreau;

/// Pore-scale state of one fluid β at a flux integration point (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoreState {
    /// Seepage velocity magnitude |w_β| = |q_β| / n^β \[m/s\].
    pub seepage_velocity_m_per_s: f64,
    /// Volume fraction n^β = n^F s^β of the fluid \[-\].
    pub phase_fraction: f64,
    /// Relative permeability k_r^β \[-\].
    pub k_r: f64,
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Pressure-gradient magnitude |∇p| \[Pa/m\] (used only by models that take the macroscopic
    /// gradient directly, such as average-viscosity variant C).
    pub grad_p_pa_per_m: f64,
}

/// Effective viscosity and its partial derivatives with respect to each entry of [`PoreState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveViscosity {
    /// Effective (Darcy-scale) viscosity μ_eff \[Pa s\].
    pub mu_pa_s: f64,
    /// The shear rate the model evaluated the Carreau law at \[1/s\] (effective shear rate of a
    /// capillary-bundle model, wall shear rate of the average-viscosity model).
    pub shear_rate_per_s: f64,
    /// ∂μ_eff/∂|w_β| \[Pa s²/m\].
    pub d_mu_d_velocity: f64,
    /// ∂μ_eff/∂n^β \[Pa s\].
    pub d_mu_d_phase_fraction: f64,
    /// ∂μ_eff/∂k_r \[Pa s\].
    pub d_mu_d_kr: f64,
    /// ∂μ_eff/∂|∇p| \[Pa s m/Pa\].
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

    /// [ln μ_eff, d ln μ_eff / d ln w, ln γ̇] at ln w (w the seepage velocity \[m/s\], γ̇ the
    /// shear rate of [`EffectiveViscosity::shear_rate_per_s`] \[1/s\]), for models whose
    /// viscosity depends on the state through w alone and evaluates in log space without
    /// transcendental functions (the tabulated average viscosity, variants A and B): the flux
    /// closure then iterates on ln|q| with no exp or ln per iteration, and takes the viscosity
    /// at its root from the same evaluation (μ = e^(ln μ), ∂μ/∂w = μ (d ln μ/d ln w)/w, the
    /// other partial derivatives zero), as [`Self::effective_viscosity`] must give it at
    /// w = e^(ln w) up to the rounding of ln w (which may put w just outside the range where
    /// `effective_viscosity` uses the same table). None (the default): not available for this
    /// model, fluid or w, and the closure uses [`Self::effective_viscosity`].
    fn ln_viscosity_at_ln_seepage(&self, fluid: &Carreau, ln_w: f64) -> Option<[f64; 3]> {
        let _ = (fluid, ln_w);
        None
    }
}

/// Choice of upscaling model, as written in scenario files and selected on the command line.
///
/// TOML examples: `model = "cannella"`, `model = "hirasaki-pope"`,
/// `model = "capillary-bundle"` with `c = 1.5`, `model = "average-viscosity"` with
/// `r_char_m = 0.32e-3` and optionally `variant = "b"` (default `"a"`).
///
/// Unknown keys are rejected for the variants that carry fields; serde cannot do so for the
/// unit variants (`cannella`, `hirasaki-pope`) of an internally tagged enum, where a stray key
/// is ignored.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum UpscalingModel {
    /// Capillary bundle with C = 6.0 (Cannella et al. 1988).
    Cannella,
    /// Capillary bundle with C = 0.69 (Hirasaki & Pope 1974).
    HirasakiPope,
    /// Capillary bundle with a user constant C > 0.
    CapillaryBundle {
        /// Model constant C \[-\].
        c: f64,
    },
    /// Average viscosity of Eberhard et al. 2019 (docs/rheology.md §4).
    AverageViscosity {
        /// Characteristic pore radius R_char \[m\], > 0.
        r_char_m: f64,
        /// Kinematic variant (docs/rheology.md §4.2), default A.
        #[serde(default)]
        variant: crate::physics::average_viscosity::Variant,
        /// Evaluate through a table built once per fluid (cubic Hermite in ln of the input,
        /// relative error < 1e-8, about 8× cheaper per evaluation) instead of the exact model.
        /// Default true; `tabulated = false` selects the exact model.
        #[serde(default = "default_tabulated")]
        tabulated: bool,
    },
}

fn default_tabulated() -> bool {
    true
}

impl UpscalingModel {
    /// Validate the parameters and build the model.
    pub fn build(&self) -> crate::Result<std::sync::Arc<dyn Upscaling>> {
        use crate::physics::average_viscosity::AverageViscosity;
        use crate::physics::capillary_bundle::CapillaryBundle;
        Ok(match self {
            UpscalingModel::Cannella => std::sync::Arc::new(CapillaryBundle::cannella()),
            UpscalingModel::HirasakiPope => std::sync::Arc::new(CapillaryBundle::hirasaki_pope()),
            UpscalingModel::CapillaryBundle { c } => std::sync::Arc::new(CapillaryBundle::new(*c)?),
            UpscalingModel::AverageViscosity {
                r_char_m, variant, ..
            } => std::sync::Arc::new(AverageViscosity::new(*r_char_m, *variant)?),
        })
    }

    /// The model as a run uses it for `fluid`: [`Self::build`], except that a `tabulated`
    /// average-viscosity model is tabulated for this fluid once.
    pub fn build_for(
        &self,
        fluid: &crate::physics::carreau::Carreau,
    ) -> crate::Result<std::sync::Arc<dyn Upscaling>> {
        use crate::physics::average_viscosity::{AverageViscosity, AverageViscosityTable};
        match self {
            UpscalingModel::AverageViscosity {
                r_char_m,
                variant,
                tabulated: true,
            } => Ok(std::sync::Arc::new(AverageViscosityTable::new(
                AverageViscosity::new(*r_char_m, *variant)?,
                fluid,
            )?)),
            _ => self.build(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_parses_from_toml_and_builds() {
        let m: UpscalingModel = toml::from_str(r#"model = "cannella""#).unwrap();
        assert_eq!(m, UpscalingModel::Cannella);
        assert_eq!(m.build().unwrap().name(), "cannella");
        let m: UpscalingModel = toml::from_str(r#"model = "hirasaki-pope""#).unwrap();
        assert_eq!(m.build().unwrap().name(), "hirasaki-pope");
        let m: UpscalingModel = toml::from_str("model = \"capillary-bundle\"\nc = 1.5").unwrap();
        assert_eq!(m, UpscalingModel::CapillaryBundle { c: 1.5 });
        assert_eq!(m.build().unwrap().name(), "capillary-bundle");
        let m: UpscalingModel =
            toml::from_str("model = \"average-viscosity\"\nr_char_m = 0.32e-3").unwrap();
        assert_eq!(
            m,
            UpscalingModel::AverageViscosity {
                r_char_m: 0.32e-3,
                variant: crate::physics::average_viscosity::Variant::A,
                tabulated: true,
            }
        );
        assert_eq!(m.build().unwrap().name(), "average-viscosity");
        let m: UpscalingModel =
            toml::from_str("model = \"average-viscosity\"\nr_char_m = 1e-3\nvariant = \"c\"")
                .unwrap();
        assert!(matches!(
            m,
            UpscalingModel::AverageViscosity {
                variant: crate::physics::average_viscosity::Variant::C,
                ..
            }
        ));
    }

    #[test]
    fn config_rejects_unknown_keys_models_and_bad_values() {
        // Unknown keys are rejected for the variants with fields. (serde cannot reject extra
        // keys next to a unit variant of an internally tagged enum: `model = "cannella"` with
        // a stray `c = 2.0` is accepted and the key ignored.)
        assert!(
            toml::from_str::<UpscalingModel>("model = \"capillary-bundle\"\nc = 2.0\nC = 3.0")
                .is_err()
        );
        assert!(toml::from_str::<UpscalingModel>(
            "model = \"average-viscosity\"\nr_char_m = 1e-3\nradius = 2.0"
        )
        .is_err());
        assert!(toml::from_str::<UpscalingModel>("model = \"carreau-yasuda\"").is_err());
        assert!(toml::from_str::<UpscalingModel>("model = \"capillary-bundle\"").is_err());
        let e = UpscalingModel::CapillaryBundle { c: -1.0 }
            .build()
            .unwrap_err();
        assert!(
            e.to_string().contains("c") && e.to_string().contains("-1"),
            "{e}"
        );
        let e = UpscalingModel::AverageViscosity {
            r_char_m: 0.0,
            variant: Default::default(),
            tabulated: false,
        }
        .build()
        .unwrap_err();
        assert!(e.to_string().contains("r-char"), "{e}");
    }
}
