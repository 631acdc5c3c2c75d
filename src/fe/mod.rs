//! Finite-element building blocks on the trilinear hexahedron (docs/model.md §4, docs/numerics.md §2).
//!
//! | file | defines |
//! |---|---|
//! | `q1` | reference cell, local numbering tables, Q1 shape functions, Jacobian |
//! | `quadrature` | Gauss–Legendre rules on `[0,1]` and `[0,1]³` |
//! | `cell_quadrature` | [`QuadPoint`]s of a cell: physical weights, shape values, gradients |
//! | `box_geometry` | [`BoxGeometry`]: sub-control volumes and faces of the box method |

pub mod box_geometry;
pub mod cell_quadrature;
pub mod q1;
pub mod quadrature;

pub use box_geometry::{BoundaryScvf, BoxGeometry, Scvf};
pub use cell_quadrature::{cell_quadrature, CellQuadratureCache, QuadPoint};
