//! # vertebrox
//!
//! Verification-first simulation of bone-cement injection into porous bone (vertebroplasty)
//! with the Theory of Porous Media: an elastic skeleton and two immiscible, incompressible,
//! shear-thinning pore fluids (cement and marrow), with displacement **u**, pore pressure
//! **p** and marrow saturation **s** at every vertex of a trilinear hexahedral mesh.
//!
//! How a run flows, and where each stage lives:
//!
//! | stage | module |
//! |---|---|
//! | pointwise physics (laws, rheology, tube flow) | [`physics`] |
//! | meshes and generators, Gmsh input | [`mesh`] |
//! | Q1 elements, quadrature, box-method geometry | [`fe`] |
//! | output (VTU, PVD, CSV, JSON) | [`io`] |
//! | command line | [`cli`] |

pub mod cli;
pub mod error;
pub mod fe;
pub mod io;
pub mod mesh;
pub mod physics;
pub mod solver;

pub use error::{Error, Result};
