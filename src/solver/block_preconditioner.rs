//! Block upper-triangular preconditioner for the coupled system, treating mechanics (group 1,
//! the displacement unknowns) and flow (group 2, pressure and saturation) separately:
//!
//! ```text
//!     P = [ A₁₁  A₁₂ ]      P⁻¹ v:  y₂ = A₂₂⁻¹ v₂,   y₁ = A₁₁⁻¹ (v₁ − A₁₂ y₂)
//!         [  0   A₂₂ ]
//! ```
//!
//! A₁₁ (linear elasticity) is constant in a run and factorized once; A₂₂ (the flow block) is
//! refactorized only when GMRES degrades. The neglected block A₂₁ is the deformation term
//! s div(u̇) of the fluid balances, weak for a stiff skeleton, so GMRES needs few iterations.
//! Both factorizations are of diagonal blocks, much smaller than the monolithic LU.

use super::cpr::Cpr;
use super::csc_matrix::CscMatrix;
use super::sparse_cholesky::SparseCholesky;
use super::sparse_lu::SparseLu;
use crate::error::Result;

/// A sub-matrix of the global CSC matrix with a fixed map from its entries to global entries.
#[derive(Debug, Clone)]
struct SubMatrix {
    m: CscMatrix,
    source: Vec<usize>,
}

impl SubMatrix {
    fn fill(&mut self, global: &CscMatrix) {
        for (k, &s) in self.source.iter().enumerate() {
            self.m.values[k] = global.values[s];
        }
    }
}

/// The mechanics block A₁₁ = R K C (row scale R, column scale C, K the stiffness matrix with
/// Dirichlet rows replaced by their diagonal) solved through a Cholesky factorization of K with
/// the Dirichlet columns moved to the right-hand side: K z = R⁻¹ v, y = C⁻¹ z.
#[derive(Debug)]
struct Mechanics {
    chol: SparseCholesky,
    /// Column scale C of the block's unknowns.
    col_scale: Vec<f64>,
    /// Diagonal K_ff of each Dirichlet (fixed) row, NaN for free rows.
    fixed_diag: Vec<f64>,
    /// Entries K_if of free rows in fixed columns: (row i, column f, K_if).
    fixed_cols: Vec<(usize, usize, f64)>,
}

impl Mechanics {
    /// Build from the scaled block `a` with its row and column scales; None when K is not
    /// symmetric to 1e-10 relative (then the LU is used).
    fn new(a: &CscMatrix, row_scale: &[f64], col_scale: &[f64]) -> Option<Self> {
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
                // Symmetry of the free part: K_ij = K_ji.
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
        let chol = SparseCholesky::factor(&lower).ok()?;
        Some(Mechanics {
            chol,
            col_scale: col_scale.to_vec(),
            fixed_diag: (0..n)
                .map(|i| if fixed[i] { diag[i] } else { f64::NAN })
                .collect(),
            fixed_cols,
        })
    }

    /// Solve (R K C) y = t for the current row scale `row_scale` (t overwritten by y).
    fn solve(&self, t: &mut [f64], row_scale: &[f64]) -> Result<()> {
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

/// The block preconditioner with its (lagged) factorizations.
#[derive(Debug)]
pub struct BlockPreconditioner {
    group: Vec<bool>,
    local: Vec<usize>,
    g1: Vec<usize>,
    g2: Vec<usize>,
    a11: SubMatrix,
    a22: SubMatrix,
    a12: SubMatrix,
    lu11: SparseLu,
    /// Cholesky of the unscaled mechanics block when it is symmetric (with its Dirichlet rows
    /// and columns eliminated), used instead of `lu11`.
    chol11: Option<Mechanics>,
    lu22: SparseLu,
    /// CPR instead of the LU of the flow block, when chosen.
    cpr22: Option<Cpr>,
    scale11: Vec<f64>,
    scale22: Vec<f64>,
    /// Factorizations of the two blocks so far.
    pub factorizations: [usize; 2],
}

fn extract(
    global: &CscMatrix,
    rows_in: impl Fn(usize) -> bool,
    cols: &[usize],
    local: &[usize],
    n_rows: usize,
) -> SubMatrix {
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    let mut source = Vec::new();
    for &j in cols {
        for k in global.col_ptr[j]..global.col_ptr[j + 1] {
            let i = global.row_idx[k];
            if rows_in(i) {
                row_idx.push(local[i]);
                source.push(k);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    let _ = n_rows;
    SubMatrix {
        m: CscMatrix {
            n: cols.len(),
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
        },
        source,
    }
}

impl BlockPreconditioner {
    /// Split the pattern of `global` by `group` (true = group 1). `flow_cpr = Some((bs, p))`
    /// preconditions the flow block by CPR (bs unknowns per vertex, pressure at offset p)
    /// instead of factorizing it.
    pub fn new(global: &CscMatrix, group: Vec<bool>, flow_cpr: Option<(usize, usize)>) -> Self {
        let mut local = vec![0; group.len()];
        let (mut g1, mut g2) = (Vec::new(), Vec::new());
        for (i, &g) in group.iter().enumerate() {
            if g {
                local[i] = g1.len();
                g1.push(i);
            } else {
                local[i] = g2.len();
                g2.push(i);
            }
        }
        let a11 = extract(global, |i| group[i], &g1, &local, g1.len());
        let a22 = extract(global, |i| !group[i], &g2, &local, g2.len());
        // A₁₂: rows of group 1, columns of group 2 (not square: n = number of columns).
        let a12 = extract(global, |i| group[i], &g2, &local, g1.len());
        let cpr22 = flow_cpr.and_then(|(bs, p)| Cpr::new(&a22.m, bs, p).ok());
        BlockPreconditioner {
            group,
            local,
            g1,
            g2,
            a11,
            a22,
            a12,
            lu11: SparseLu::new(),
            chol11: None,
            lu22: SparseLu::new(),
            cpr22,
            scale11: Vec::new(),
            scale22: Vec::new(),
            factorizations: [0, 0],
        }
    }

    /// True before the first factorization.
    pub fn is_empty(&self) -> bool {
        self.scale11.is_empty() || self.scale22.is_empty()
    }

    /// Refactorize the flow block (and the mechanics block if `both` or never done) from the
    /// current scaled matrix `jac` whose row and column scales are `row_scale`, `var_scale`.
    /// The mechanics block goes through a Cholesky factorization when it is symmetric after
    /// unscaling (linear elasticity), through a sparse LU otherwise.
    pub fn refactor(
        &mut self,
        jac: &CscMatrix,
        row_scale: &[f64],
        var_scale: &[f64],
        both: bool,
    ) -> Result<()> {
        if both || self.scale11.is_empty() {
            self.a11.fill(jac);
            self.scale11 = self.g1.iter().map(|&i| row_scale[i]).collect();
            let c11: Vec<f64> = self.g1.iter().map(|&i| var_scale[i]).collect();
            self.chol11 = Mechanics::new(&self.a11.m, &self.scale11, &c11);
            if self.chol11.is_none() {
                self.lu11.factor(&self.a11.m)?;
            }
            self.factorizations[0] += 1;
        }
        self.a22.fill(jac);
        match &mut self.cpr22 {
            Some(cpr) => cpr.factor(&self.a22.m)?,
            None => self.lu22.factor(&self.a22.m)?,
        }
        self.scale22 = self.g2.iter().map(|&i| row_scale[i]).collect();
        self.factorizations[1] += 1;
        Ok(())
    }

    /// Load the current coupling block A₁₂ from the scaled matrix (before applying).
    pub fn update_coupling(&mut self, jac: &CscMatrix) {
        self.a12.fill(jac);
    }

    /// out = P⁻¹ v for the system scaled with `row_scale` (the lagged factors were computed
    /// with their own row scales: each block is rescaled by the ratio).
    pub fn apply(&self, v: &[f64], out: &mut [f64], row_scale: &[f64]) -> Result<()> {
        let mut y2: Vec<f64> = self
            .g2
            .iter()
            .enumerate()
            .map(|(k, &i)| v[i] * self.scale22[k] / row_scale[i])
            .collect();
        match &self.cpr22 {
            Some(cpr) => {
                let v2 = y2.clone();
                cpr.apply(&v2, &mut y2)?;
            }
            None => self.lu22.solve_in_place(&mut y2)?,
        }
        let mut t1: Vec<f64> = self.g1.iter().map(|&i| v[i]).collect();
        // t1 −= A₁₂ y₂
        for (jl, &yj) in y2.iter().enumerate() {
            for k in self.a12.m.col_ptr[jl]..self.a12.m.col_ptr[jl + 1] {
                t1[self.a12.m.row_idx[k]] -= self.a12.m.values[k] * yj;
            }
        }
        match &self.chol11 {
            Some(mech) => {
                let rs: Vec<f64> = self.g1.iter().map(|&i| row_scale[i]).collect();
                mech.solve(&mut t1, &rs)?;
            }
            None => {
                for (k, &i) in self.g1.iter().enumerate() {
                    t1[k] *= self.scale11[k] / row_scale[i];
                }
                self.lu11.solve_in_place(&mut t1)?;
            }
        }
        for (k, &i) in self.g1.iter().enumerate() {
            out[i] = t1[k];
        }
        for (k, &i) in self.g2.iter().enumerate() {
            out[i] = y2[k];
        }
        let _ = (&self.group, &self.local);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::needless_range_loop)] // index loops mirror the matrix definition
    use super::*;

    /// A = R K C with K the 1D Laplacian whose first row is a Dirichlet row (diagonal only, its
    /// column kept, as the assembly leaves it): the Cholesky path with the fixed column moved to
    /// the right-hand side solves A y = t as exactly as the LU of A (round-off, cond ~ n²).
    #[test]
    fn mechanics_cholesky_matches_lu_with_dirichlet_rows_and_scaling() {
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
        let mech = Mechanics::new(&a, &r, &c).expect("symmetric after unscaling");
        let mut y = t.clone();
        mech.solve(&mut y, &r).unwrap();
        for (u, v) in y.iter().zip(&y_lu) {
            assert!((u - v).abs() < 1e-12 * n as f64 * n as f64, "{u} vs {v}");
        }
        // A non-symmetric K is refused (the LU is used instead).
        let mut b = a.clone();
        let p = b.position(2, 3).unwrap();
        b.values[p] *= 1.5;
        assert!(Mechanics::new(&b, &r, &c).is_none());
    }
}
