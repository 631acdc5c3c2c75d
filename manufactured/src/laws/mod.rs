//! The constitutive laws, copied independently of vertebrox (docs/model.md §3, docs/rheology.md §2, §4).
//!
//! All are written over [`crate::Scalar`], so their derivatives come from automatic
//! differentiation; each file tests them against central finite differences.

pub mod average_viscosity;
pub mod brooks_corey;
pub mod capillary_bundle;
pub mod carreau;
pub mod rheology;
