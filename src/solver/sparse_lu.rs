//! Sparse LU factorization (faer), reusing the symbolic analysis across Newton iterations and
//! time steps, with failures (structural or numerical singularity, a panic inside the
//! factorization, a non-finite solution) turned into [`Error::Numerical`].

use super::csc_matrix::CscMatrix;
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::MatMut;

/// A reusable sparse LU solver for matrices that share one sparsity pattern.
#[derive(Default)]
pub struct SparseLu {
    symbolic: Option<SymbolicLu<usize>>,
    numeric: Option<Lu<usize, f64>>,
    /// Number of numeric factorizations performed.
    pub factorizations: usize,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("has_symbolic", &self.symbolic.is_some())
            .field("factorizations", &self.factorizations)
            .finish()
    }
}

impl SparseLu {
    /// A solver with no factorization yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Factorize `a`; the symbolic analysis of the first call is reused for later calls (the
    /// pattern must not change).
    pub fn factor(&mut self, a: &CscMatrix) -> Result<()> {
        if a.values.iter().any(|v| !v.is_finite()) {
            return Err(Error::numerical(
                "sparse LU",
                "matrix has non-finite entries",
            ));
        }
        let sym = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.col_ptr, None, &a.row_idx);
        if self.symbolic.is_none() {
            let s =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| SymbolicLu::try_new(sym)))
                    .map_err(|_| Error::numerical("sparse LU", "symbolic analysis panicked"))?
                    .map_err(|e| {
                        Error::numerical("sparse LU", format!("symbolic analysis: {e:?}"))
                    })?;
            self.symbolic = Some(s);
        }
        let symbolic = self
            .symbolic
            .clone()
            .expect("symbolic factorization present");
        let mat = SparseColMatRef::new(sym, &a.values);
        let lu = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            Lu::try_new_with_symbolic(symbolic, mat)
        }))
        .map_err(|_| Error::numerical("sparse LU", "numeric factorization panicked (zero pivot)"))?
        .map_err(|e| Error::numerical("sparse LU", format!("matrix is singular: {e:?}")))?;
        self.numeric = Some(lu);
        self.factorizations += 1;
        Ok(())
    }

    /// Solve A x = b in place (`rhs` holds b on entry, x on exit) with the last factorization.
    pub fn solve_in_place(&self, rhs: &mut [f64]) -> Result<()> {
        let lu = self
            .numeric
            .as_ref()
            .ok_or_else(|| Error::numerical("sparse LU", "solve called before factor"))?;
        guarded_solve(
            "sparse LU",
            "solution is not finite (singular matrix)",
            rhs,
            |m| lu.solve_in_place(m),
        )
    }
}

/// Run a factorization's in-place triangular solve on `rhs` as one column, turning a panic
/// inside it or a non-finite solution into [`Error::Numerical`] (`context`, `not_finite`).
pub(crate) fn guarded_solve<T: Copy + Into<f64>>(
    context: &'static str,
    not_finite: &'static str,
    rhs: &mut [T],
    solve: impl FnOnce(MatMut<'_, T>),
) -> Result<()> {
    let n = rhs.len();
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        solve(MatMut::from_column_major_slice_mut(rhs, n, 1));
    }))
    .map_err(|_| Error::numerical(context, "triangular solve panicked"))?;
    if rhs.iter().any(|&v| !v.into().is_finite()) {
        return Err(Error::numerical(context, not_finite));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1D Laplacian (tridiagonal 2, −1) with a known solution x_i = i + 1.
    fn laplacian(n: usize) -> CscMatrix {
        let mut col_ptr = vec![0];
        let mut row_idx = vec![];
        let mut values = vec![];
        for j in 0..n {
            for i in j.saturating_sub(1)..(j + 2).min(n) {
                row_idx.push(i);
                values.push(if i == j { 2.0 } else { -1.0 });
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
    fn solves_tridiagonal_and_reuses_symbolic() {
        let mut a = laplacian(50);
        let x: Vec<f64> = (0..50).map(|i| i as f64 + 1.0).collect();
        let mut lu = SparseLu::new();
        for scale in [1.0, 3.0] {
            a.values.iter_mut().for_each(|v| *v *= scale);
            let mut b = vec![0.0; 50];
            a.mul_vec(&x, &mut b);
            lu.factor(&a).unwrap();
            lu.solve_in_place(&mut b).unwrap();
            // Condition number ~ n², so round-off of order 1e-16 · n² · |x|.
            for (xi, bi) in x.iter().zip(&b) {
                assert!((xi - bi).abs() < 1e-10 * 50.0, "{xi} vs {bi}");
            }
        }
        assert_eq!(lu.factorizations, 2);
    }

    #[test]
    fn singular_matrix_is_an_error_not_a_panic() {
        let mut a = laplacian(4);
        a.values.iter_mut().for_each(|v| *v = 0.0);
        let mut lu = SparseLu::new();
        let r = lu.factor(&a).and_then(|_| lu.solve_in_place(&mut [1.0; 4]));
        assert!(r.is_err());
    }
}
