//! Solve R K C y = t for a sparse matrix given in scaled form A = R K C (R, C diagonal row and
//! column scales) whose unscaled K is symmetric positive definite apart from Dirichlet rows
//! (rows reduced to their diagonal, their columns kept, as the assembly leaves them): the
//! Dirichlet columns are moved to the right-hand side and the rest is factorized by sparse
//! Cholesky (faer, AMD ordering),
//!
//! ```text
//!     z_f = w_f / K_ff,   K_free z = w − K_{·f} z_f,   w = R⁻¹ t,   y = C⁻¹ z.
//! ```
//!
//! Used for the elasticity block (K exactly symmetric: checked to 1e-10 relative; not for
//! CPR's pressure system, which is not symmetric and whose symmetric part is indefinite across
//! cement fronts, see `cpr.rs`). A Cholesky factorization keeps the fill of the vertex graph,
//! far below that of an LU with partial pivoting.

use super::csc_matrix::CscMatrix;
use super::sparse_cholesky::{Precision, SparseCholesky};
use crate::error::Result;

/// The factorized symmetric part with the Dirichlet elimination.
#[derive(Debug)]
pub struct SymmetricSolve {
    chol: SparseCholesky,
    /// Column scale C of the unknowns.
    col_scale: Vec<f64>,
    /// Diagonal K_ff of each Dirichlet (fixed) row, NaN for free rows.
    fixed_diag: Vec<f64>,
    /// Entries K_if of free rows in fixed columns: (row i, column f, K_if).
    fixed_cols: Vec<(usize, usize, f64)>,
}

impl SymmetricSolve {
    /// Build from the scaled matrix `a` with its row and column scales, keeping the factor in
    /// `precision` ([`Precision::Single`] for a preconditioner: when the single-precision
    /// factorization fails, the double-precision one is used). None when K is not symmetric to
    /// 1e-10 relative, when a transposed entry is missing from the pattern or when the matrix
    /// is not positive definite.
    pub fn new(
        a: &CscMatrix,
        row_scale: &[f64],
        col_scale: &[f64],
        precision: Precision,
    ) -> Option<Self> {
        let n = a.n;
        let k = |i: usize, j: usize, v: f64| v / (row_scale[i] * col_scale[j]);
        let mut off_diag = vec![false; n];
        let mut diag = vec![0.0; n];
        let mut max_abs = 0.0f64;
        for j in 0..n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[p];
                let v = k(i, j, a.values[p]);
                max_abs = max_abs.max(v.abs());
                if i == j {
                    diag[i] = v;
                } else if v != 0.0 {
                    off_diag[i] = true;
                }
            }
        }
        let fixed: Vec<bool> = off_diag.iter().map(|o| !o).collect();
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        let mut fixed_cols = Vec::new();
        for j in 0..n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[p];
                let v = k(i, j, a.values[p]);
                if fixed[i] {
                    if i == j {
                        row_idx.push(i);
                        values.push(v);
                    }
                    continue;
                }
                if fixed[j] {
                    if v != 0.0 {
                        fixed_cols.push((i, j, v));
                    }
                    continue;
                }
                let t = a.position(j, i)?;
                let vt = k(j, i, a.values[t]);
                if (v - vt).abs() > 1e-10 * max_abs {
                    return None;
                }
                if i >= j {
                    row_idx.push(i);
                    values.push(v);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let lower = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let chol = match SparseCholesky::factor_with(&lower, precision) {
            Ok(c) => c,
            // A failed double-precision factorization would fail again.
            Err(_) if precision == Precision::Single => SparseCholesky::factor(&lower).ok()?,
            Err(_) => return None,
        };
        Some(SymmetricSolve {
            chol,
            col_scale: col_scale.to_vec(),
            fixed_diag: (0..n)
                .map(|i| if fixed[i] { diag[i] } else { f64::NAN })
                .collect(),
            fixed_cols,
        })
    }

    /// Precision of the stored factor.
    pub fn precision(&self) -> Precision {
        self.chol.precision()
    }

    /// Solve (R K C) y = t for the row scale `row_scale` (t overwritten by y).
    pub fn solve(&self, t: &mut [f64], row_scale: &[f64]) -> Result<()> {
        for (v, r) in t.iter_mut().zip(row_scale) {
            *v /= r;
        }
        for &(i, f, kif) in &self.fixed_cols {
            t[i] -= kif * t[f] / self.fixed_diag[f];
        }
        self.chol.solve_in_place(t)?;
        for (v, c) in t.iter_mut().zip(&self.col_scale) {
            *v /= c;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::needless_range_loop)] // index loops mirror the matrix definition
    use super::*;
    use crate::solver::sparse_lu::SparseLu;

    /// A = R K C with K the 1D Laplacian whose first row is a Dirichlet row (diagonal only, its
    /// column kept, as the assembly leaves it): the Cholesky path with the fixed column moved to
    /// the right-hand side solves A y = t as exactly as the LU of A (round-off, cond ~ n²).
    #[test]
    fn matches_lu_with_dirichlet_rows_and_scaling() {
        let n: usize = 12;
        let (r, c): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| (1.0 + 0.3 * (i as f64).sin(), 2.0 + (i as f64 * 0.7).cos()))
            .unzip();
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            for i in j.saturating_sub(1)..(j + 2).min(n) {
                let kij = if i == 0 {
                    if j == 0 {
                        5.0
                    } else {
                        0.0
                    } // Dirichlet row: diagonal only
                } else if i == j {
                    2.0
                } else {
                    -1.0
                };
                row_idx.push(i);
                values.push(r[i] * kij * c[j]);
            }
            col_ptr.push(row_idx.len());
        }
        let a = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let t: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
        let mut y_lu = t.clone();
        let mut lu = SparseLu::new();
        lu.factor(&a).unwrap();
        lu.solve_in_place(&mut y_lu).unwrap();
        let sym =
            SymmetricSolve::new(&a, &r, &c, Precision::Double).expect("symmetric after unscaling");
        let mut y = t.clone();
        sym.solve(&mut y, &r).unwrap();
        for (u, v) in y.iter().zip(&y_lu) {
            assert!((u - v).abs() < 1e-12 * n as f64 * n as f64, "{u} vs {v}");
        }
        // The single-precision factor: the same solution to cond · 2⁻²³ with cond ≤ 4 n² (the
        // free part is a Laplacian with a Dirichlet end), relative to max |y|.
        let single = SymmetricSolve::new(&a, &r, &c, Precision::Single).unwrap();
        assert_eq!(single.precision(), Precision::Single);
        let mut y32 = t.clone();
        single.solve(&mut y32, &r).unwrap();
        let scale = y_lu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = 4.0 * (n * n) as f64 * f64::from(f32::EPSILON) * scale;
        for (u, v) in y32.iter().zip(&y_lu) {
            assert!((u - v).abs() < tol, "{u} vs {v} (tolerance {tol:e})");
        }
        // A non-symmetric K is refused.
        let mut b = a.clone();
        let p = b.position(2, 3).unwrap();
        b.values[p] *= 1.5;
        assert!(SymmetricSolve::new(&b, &r, &c, Precision::Double).is_none());
    }
}
