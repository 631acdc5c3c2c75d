//! Pointwise physics: constitutive and rheology laws that never see a mesh.
//!
//! | file | defines |
//! |---|---|
//! | `hooke` | linear elasticity (Lamé ↔ Young/Poisson), stress and tangent |
//! | `carreau` | Carreau viscosity law, shear stress and its inverse |
//! | `brooks_corey` | Brooks–Corey relative permeabilities of cement and marrow |
//! | `upscaling` | the [`upscaling::Upscaling`] trait: pore-scale law → Darcy-scale viscosity |
//! | `capillary_bundle` | Cannella (C = 6.0), Hirasaki–Pope (C = 0.69), user C |
//! | `average_viscosity` | Eberhard et al. average viscosity, variants A, B, C |
//! | `flux_closure` | the implicit flux–viscosity closure at a flux face |
//! | `tube_flow` | Carreau flow in a pipe and a slit (Weissenberg–Rabinowitsch–Mooney) |
//! | `rheology_fit` | fit of (λ_rh, n_rh) to two measured tube-flow points |

pub mod average_viscosity;
pub mod brooks_corey;
pub mod capillary_bundle;
pub mod carreau;
pub mod flux_closure;
pub mod hooke;
pub mod rheology_fit;
pub mod tube_flow;
pub mod upscaling;
