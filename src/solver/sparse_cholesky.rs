//! Sparse Cholesky factorization (faer, supernodal, AMD ordering) of a symmetric positive
//! definite matrix given by its lower triangle, with failures (not positive definite, a panic
//! inside the factorization, a non-finite solution) turned into [`Error::Numerical`].
//!
//! For the elasticity block this is much cheaper than a sparse LU with partial pivoting: the
//! symmetric ordering keeps the fill of the vertex graph, where the LU's column ordering must
//! allow for any row exchange.

use super::csc_matrix::CscMatrix;
use super::sparse_lu::guarded_solve;
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::Side;

/// A Cholesky factorization L Lᵀ = A.
pub struct SparseCholesky {
    llt: Llt<usize, f64>,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky").finish_non_exhaustive()
    }
}

impl SparseCholesky {
    /// Factorize the matrix whose lower triangle (row ≥ column, sorted rows per column) is
    /// `lower`.
    pub fn factor(lower: &CscMatrix) -> Result<Self> {
        if lower.values.iter().any(|v| !v.is_finite()) {
            return Err(Error::numerical(
                "sparse Cholesky",
                "matrix has non-finite entries",
            ));
        }
        let sym = SymbolicSparseColMatRef::new_checked(
            lower.n,
            lower.n,
            &lower.col_ptr,
            None,
            &lower.row_idx,
        );
        let llt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let symbolic = SymbolicLlt::try_new(sym, Side::Lower)
                .map_err(|e| format!("symbolic analysis: {e:?}"))?;
            Llt::try_new_with_symbolic(
                symbolic,
                SparseColMatRef::new(sym, &lower.values),
                Side::Lower,
            )
            .map_err(|e| format!("matrix is not positive definite: {e:?}"))
        }))
        .map_err(|_| Error::numerical("sparse Cholesky", "factorization panicked"))?
        .map_err(|e| Error::numerical("sparse Cholesky", e))?;
        Ok(SparseCholesky { llt })
    }

    /// Solve A x = b in place (`rhs` holds b on entry, x on exit).
    pub fn solve_in_place(&self, rhs: &mut [f64]) -> Result<()> {
        guarded_solve("sparse Cholesky", "solution is not finite", rhs, |m| {
            self.llt.solve_in_place(m)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lower triangle of the 1D Laplacian (2, −1): SPD with a known solution x_i = i + 1.
    fn lower_laplacian(n: usize) -> CscMatrix {
        let mut col_ptr = vec![0];
        let mut row_idx = vec![];
        let mut values = vec![];
        for j in 0..n {
            row_idx.push(j);
            values.push(2.0);
            if j + 1 < n {
                row_idx.push(j + 1);
                values.push(-1.0);
            }
            col_ptr.push(row_idx.len());
        }
        CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        }
    }

    #[test]
    fn solves_the_laplacian() {
        let n = 50;
        let a = lower_laplacian(n);
        // b = A x for x_i = i + 1: b_0 = 2·1 − 2 = 0, interior 0, b_{n−1} = 2n − (n − 1) = n + 1.
        let mut b = vec![0.0; n];
        b[n - 1] = (n + 1) as f64;
        let c = SparseCholesky::factor(&a).unwrap();
        c.solve_in_place(&mut b).unwrap();
        // Condition number ~ n², so round-off of order 1e-16 · n² · |x|.
        for (i, v) in b.iter().enumerate() {
            assert!((v - (i + 1) as f64).abs() < 1e-10 * n as f64, "{i}: {v}");
        }
    }

    #[test]
    fn indefinite_matrix_is_an_error() {
        let mut a = lower_laplacian(4);
        a.values.iter_mut().for_each(|v| *v = -*v);
        let e = SparseCholesky::factor(&a).unwrap_err();
        assert!(e.to_string().contains("positive definite"), "{e}");
    }
}
