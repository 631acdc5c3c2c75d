//! Linear and nonlinear solvers: sparse LU (faer), block ILU(0), block tridiagonal LU, the
//! CPR and mechanics/flow block preconditioners, GMRES and a damped Newton method.

pub mod block_csr;
pub mod block_ilu;
pub mod block_preconditioner;
pub mod block_tridiagonal;
pub mod cpr;
pub mod csc_matrix;
pub mod gmres;
pub mod linear;
pub mod newton;
pub mod sparse_cholesky;
pub mod sparse_lu;
pub mod symmetric_solve;
pub mod vector;
