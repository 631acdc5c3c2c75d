//! Sparse Cholesky factorization (faer, supernodal, AMD ordering) of a symmetric positive
//! definite matrix given by its lower triangle, with failures (not positive definite, a panic
//! inside the factorization, a non-finite solution) turned into [`Error::Numerical`].
//!
//! For the elasticity block this is much cheaper than a sparse LU with partial pivoting: the
//! symmetric ordering keeps the fill of the vertex graph, where the LU's column ordering must
//! allow for any row exchange.
//!
//! The factor may be kept in single precision ([`Precision::Single`]) where it only
//! preconditions: the triangular solves stream the whole factor from memory for a handful of
//! flops per entry, so half the bytes make them about 40 % faster (cylinder level 1, 66 k
//! displacement unknowns), and the
//! factor takes half the memory. The relative error of such a solve is of order
//! cond(A) · 2⁻²⁴ (4e-6 measured there); the Krylov method around it works with the
//! double-precision matrix, so its answer is unchanged to its tolerance.

use super::csc_matrix::CscMatrix;
use super::sparse_lu::guarded_solve;
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::Side;

/// Floating-point format of the stored factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// f64 factor: a solver in its own right.
    Double,
    /// f32 factor (matrix entries rounded to f32 before factorizing): a preconditioner.
    Single,
}

enum Factor {
    Double(Llt<usize, f64>),
    Single(Llt<usize, f32>),
}

/// A Cholesky factorization L Lᵀ = A.
pub struct SparseCholesky {
    factor: Factor,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("precision", &self.precision())
            .finish_non_exhaustive()
    }
}

/// Factorize `values` on the pattern `sym`, turning panics and failures into messages.
fn llt<T: faer::traits::ComplexField>(
    sym: SymbolicSparseColMatRef<'_, usize>,
    values: &[T],
) -> std::result::Result<Llt<usize, T>, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let symbolic = SymbolicLlt::try_new(sym, Side::Lower)
            .map_err(|e| format!("symbolic analysis: {e:?}"))?;
        Llt::try_new_with_symbolic(symbolic, SparseColMatRef::new(sym, values), Side::Lower)
            .map_err(|e| format!("matrix is not positive definite: {e:?}"))
    }))
    .map_err(|_| "factorization panicked".to_string())?
}

impl SparseCholesky {
    /// Factorize the matrix whose lower triangle (row ≥ column, sorted rows per column) is
    /// `lower`, in double precision.
    pub fn factor(lower: &CscMatrix) -> Result<Self> {
        Self::factor_with(lower, Precision::Double)
    }

    /// Factorize `lower` keeping the factor in `precision`. Single precision needs every
    /// entry to be representable in f32 (finite, and nonzero entries above f32's smallest
    /// normal number): otherwise it is an error naming the entry, as is a matrix that is
    /// not positive definite once rounded.
    pub fn factor_with(lower: &CscMatrix, precision: Precision) -> Result<Self> {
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
        let factor = match precision {
            Precision::Double => llt(sym, &lower.values).map(Factor::Double),
            Precision::Single => {
                let single: Vec<f32> = lower.values.iter().map(|&v| v as f32).collect();
                if let Some((k, v)) = lower
                    .values
                    .iter()
                    .zip(&single)
                    .enumerate()
                    .find(|(_, (&v, s))| !s.is_finite() || (v != 0.0 && !s.is_normal()))
                    .map(|(k, (&v, _))| (k, v))
                {
                    return Err(Error::numerical(
                        "sparse Cholesky",
                        format!("entry {k} = {v:e} is outside the normal range of f32"),
                    ));
                }
                llt(sym, &single).map(Factor::Single)
            }
        }
        .map_err(|e| Error::numerical("sparse Cholesky", e))?;
        Ok(SparseCholesky { factor })
    }

    /// Precision of the stored factor.
    pub fn precision(&self) -> Precision {
        match self.factor {
            Factor::Double(_) => Precision::Double,
            Factor::Single(_) => Precision::Single,
        }
    }

    /// Solve A x = b in place (`rhs` holds b on entry, x on exit); with a single-precision
    /// factor, b is rounded to f32 and x computed in f32.
    pub fn solve_in_place(&self, rhs: &mut [f64]) -> Result<()> {
        match &self.factor {
            Factor::Double(l) => {
                guarded_solve("sparse Cholesky", "solution is not finite", rhs, |m| {
                    l.solve_in_place(m)
                })
            }
            Factor::Single(l) => {
                let mut single: Vec<f32> = rhs.iter().map(|&v| v as f32).collect();
                guarded_solve(
                    "sparse Cholesky",
                    "solution is not finite (single precision)",
                    &mut single,
                    |m| l.solve_in_place(m),
                )?;
                for (x, &y) in rhs.iter_mut().zip(&single) {
                    *x = f64::from(y);
                }
                Ok(())
            }
        }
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

    /// The single-precision factor solves the same system to about cond · u relative
    /// (u = 2⁻²⁴ ≈ 6e-8): the Laplacian of n = 50 has cond = (1 + cos θ)/(1 − cos θ) ≈ 1.05e3
    /// (θ = π/51), so the error is about 6e-5 of max |x| = 50; the tolerance allows 6 cond · u
    /// (f32::EPSILON = 2u, times 3 for the rounding of the entries and of the right-hand side).
    #[test]
    fn single_precision_factor_solves_to_its_accuracy() {
        let n = 50;
        let a = lower_laplacian(n);
        let mut b = vec![0.0; n];
        b[n - 1] = (n + 1) as f64;
        let c = SparseCholesky::factor_with(&a, Precision::Single).unwrap();
        assert_eq!(c.precision(), Precision::Single);
        c.solve_in_place(&mut b).unwrap();
        let theta = std::f64::consts::PI / (n + 1) as f64;
        let cond = (1.0 + theta.cos()) / (1.0 - theta.cos());
        let tol = 3.0 * cond * f64::from(f32::EPSILON) * n as f64;
        let err = b
            .iter()
            .enumerate()
            .map(|(i, v)| (v - (i + 1) as f64).abs())
            .fold(0.0, f64::max);
        assert!(err < tol, "error {err:e} against {tol:e}");
        // And it is a single-precision result: far from the double-precision round-off.
        assert!(err > 1e-10, "error {err:e}");
    }

    #[test]
    fn entries_outside_f32_range_are_named_errors() {
        // 1e39 on a diagonal (entry 2: column 1's diagonal) and 1e-39 off it (entry 1): both
        // matrices stay positive definite, so double precision takes them.
        for (k, v) in [(2, 1e39), (1, 1e-39)] {
            let mut a = lower_laplacian(4);
            a.values[k] = v;
            let e = SparseCholesky::factor_with(&a, Precision::Single).unwrap_err();
            assert!(
                e.to_string().contains(&format!("entry {k}")) && e.to_string().contains("f32"),
                "{e}"
            );
            assert!(SparseCholesky::factor(&a).is_ok());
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
