//! Linear and nonlinear solvers: sparse LU (faer) and a damped Newton method.

pub mod block_preconditioner;
pub mod csc_matrix;
pub mod gmres;
pub mod newton;
pub mod sparse_lu;
