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
//! | scenario file → mesh + problem | [`scenario`], [`problem`] |
//! | meshes and generators, Gmsh input | [`mesh`] |
//! | Q1 elements, quadrature, box-method geometry | [`fe`] |
//! | pointwise physics (laws, rheology closure, tube flow) | [`physics`] |
//! | residual and exact Jacobian of the monolithic system | [`assembly`] |
//! | Newton; the linear solvers behind one interface (sparse LU, CPR-GMRES, block GMRES) | [`solver`], [`solver::linear`] |
//! | adaptive implicit Euler | [`time`] |
//! | the run driver: force, volume balance, outputs | [`simulation`] |
//! | file output (VTU, PVD, atomic writes) | [`io`] |
//! | verification cases (MMS, Buckley–Leverett, Terzaghi, cross-checks) | [`verification`] |
//! | printing that survives a closed pipe | [`console`] |
//!
//! The `vertebrox` command line is the workspace member `cli/` (crate `vertebrox-cli`), and the
//! report generators behind `vertebrox paper`, `vertebrox performance` and `vertebrox stress`
//! are `studies/` (crate `vertebrox-studies`); both depend on this library alone.

#[macro_use]
pub mod console;

pub mod assembly;
pub mod error;
pub mod fe;
pub mod io;
pub mod mesh;
pub mod physics;
pub mod problem;
pub mod scenario;
pub mod simulation;
pub mod solver;
pub mod time;
pub mod verification;

pub use error::{Error, Result};
