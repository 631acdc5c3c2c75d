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
//!
//! With CPR for the flow block ([`BlockPreconditioner::apply_inner`]), A₂₂⁻¹ is applied by an
//! inner GMRES on the current flow block preconditioned by CPR, to a loose relative tolerance:
//! each outer (flexible) GMRES iteration then costs one elasticity solve and a few cheap flow
//! iterations, and the outer iteration count is set by the weak coupling A₂₁ alone, where a
//! single CPR application per outer iteration made the outer count, and with it the number of
//! elasticity solves (the dominant cost), follow the CPR's own convergence.

use super::block_csr::BlockCsr;
use super::cpr::Cpr;
use super::csc_matrix::CscMatrix;
use super::gmres::{gmres, GmresParams};
use super::sparse_cholesky::Precision;
use super::sparse_lu::SparseLu;
use super::symmetric_solve::SymmetricSolve;
use crate::error::Result;

/// A sub-matrix of the global CSC matrix with a fixed map from its entries to global entries.
#[derive(Debug, Clone)]
struct SubMatrix {
    m: CscMatrix,
    /// Global position of each entry.
    source: Vec<usize>,
    /// Global column of each entry.
    source_col: Vec<u32>,
}

impl SubMatrix {
    /// Entry k of the scaled global matrix D_r J D_x, from the unscaled `global` = J
    /// (bitwise the value scaling J in place gives).
    #[inline]
    fn scaled(&self, k: usize, global: &CscMatrix, row_scale: &[f64], var_scale: &[f64]) -> f64 {
        let s = self.source[k];
        global.values[s] * (row_scale[global.row_idx[s]] * var_scale[self.source_col[k] as usize])
    }

    /// Take the values of the scaled global matrix (see [`Self::scaled`]).
    fn fill(&mut self, global: &CscMatrix, row_scale: &[f64], var_scale: &[f64]) {
        for k in 0..self.source.len() {
            self.m.values[k] = self.scaled(k, global, row_scale, var_scale);
        }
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
    /// The flow block's map from its entries to the global ones; its CSC matrix only without
    /// CPR (with CPR emptied after set-up: `a22_now` holds the values).
    a22: SubMatrix,
    /// The flow block of the current Jacobian in block rows (with CPR: the operator of the
    /// inner GMRES), loaded from the system's compact copy of it or through `a22.source`.
    a22_now: Option<BlockCsr>,
    a12: SubMatrix,
    lu11: SparseLu,
    /// Cholesky of the unscaled mechanics block when it is symmetric (with its Dirichlet rows
    /// and columns eliminated), used instead of `lu11`; its factor in single precision
    /// (double when that fails), see [`super::sparse_cholesky`].
    chol11: Option<SymmetricSolve>,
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
    let mut source_col = Vec::new();
    for &j in cols {
        for k in global.col_ptr[j]..global.col_ptr[j + 1] {
            let i = global.row_idx[k];
            if rows_in(i) {
                row_idx.push(local[i]);
                source.push(k);
                source_col.push(j as u32);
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
        source_col,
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
        let mut a22 = extract(global, |i| !group[i], &g2, &local, g2.len());
        // A₁₂: rows of group 1, columns of group 2 (not square: n = number of columns).
        let a12 = extract(global, |i| group[i], &g2, &local, g1.len());
        let cpr22 = flow_cpr.and_then(|(bs, p)| Cpr::new(&a22.m, bs, p).ok());
        // Cpr::new checked that the block size fits.
        let a22_now = flow_cpr
            .filter(|_| cpr22.is_some())
            .map(|(bs, _)| BlockCsr::new(&a22.m, bs));
        if a22_now.is_some() {
            // With CPR the flow block lives in `a22_now` (loaded from the system's compact copy
            // or through `a22.source`) and the CPR's own copies: the CSC sub-matrix and the
            // entries' columns are not needed past this point (values and row indices are 16
            // bytes per entry: 0.29 GB at cylinder level 2, 2.3 GB at level 3).
            a22.m = CscMatrix {
                n: a22.m.n,
                col_ptr: Vec::new(),
                row_idx: Vec::new(),
                values: Vec::new(),
            };
            a22.source_col = Vec::new();
        }
        BlockPreconditioner {
            group,
            local,
            g1,
            g2,
            a11,
            a22,
            a22_now,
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
    /// current matrix `jac` (unscaled) of the system scaled by `row_scale`, `var_scale`. With
    /// CPR the flow block's values come from `flow` when given (the system's own copy of
    /// them, `NonlinearSystem::flow_block_values`, in the CSC order of the block), else they
    /// are gathered from `jac`; the flow LU always gathers them.
    /// The mechanics block goes through a Cholesky factorization when it is symmetric after
    /// unscaling (linear elasticity), through a sparse LU otherwise. With CPR the flow block
    /// is loaded in block rows, which is also the operator of the inner solves.
    pub fn refactor(
        &mut self,
        jac: &CscMatrix,
        flow: Option<&[f64]>,
        row_scale: &[f64],
        var_scale: &[f64],
        both: bool,
    ) -> Result<()> {
        if both || self.scale11.is_empty() {
            self.a11.fill(jac, row_scale, var_scale);
            self.scale11 = self.g1.iter().map(|&i| row_scale[i]).collect();
            let c11: Vec<f64> = self.g1.iter().map(|&i| var_scale[i]).collect();
            // In single precision: the factor only preconditions, and its solves (two or more
            // per Newton iteration, memory bound) stream half the bytes. A refactorization of
            // both blocks is a retry after a failed solve: then in double precision.
            let precision = if both {
                Precision::Double
            } else {
                Precision::Single
            };
            self.chol11 = SymmetricSolve::new(&self.a11.m, &self.scale11, &c11, precision);
            if self.chol11.is_none() {
                self.lu11.factor(&self.a11.m)?;
            }
            // A₁₂ (the pressure terms of the momentum rows, with their constant row scales) is
            // constant with A₁₁; a changed A₁₂ would only weaken the preconditioner, never the
            // solution, which the outer GMRES takes from the true Jacobian.
            self.a12.fill(jac, row_scale, var_scale);
            self.factorizations[0] += 1;
        }
        self.scale22 = self.g2.iter().map(|&i| row_scale[i]).collect();
        match (&mut self.cpr22, &mut self.a22_now) {
            (Some(cpr), Some(now)) => {
                let c22: Vec<f64> = self.g2.iter().map(|&i| var_scale[i]).collect();
                Self::load_flow(now, jac, flow, &self.a22.source, &self.scale22, &c22);
                cpr.factor(now, &self.scale22)?
            }
            _ => {
                self.a22.fill(jac, row_scale, var_scale);
                self.lu22.factor(&self.a22.m)?
            }
        }
        self.factorizations[1] += 1;
        Ok(())
    }

    /// Load the current flow block A₂₂ (with CPR: the operator of the inner solves) from the
    /// matrix `jac` (unscaled) of the system scaled by `row_scale`, `var_scale` before
    /// applying, unless [`Self::refactor`] just did. A₁₂ is loaded with the mechanics
    /// factorization.
    pub fn update_flow_block(
        &mut self,
        jac: &CscMatrix,
        flow: Option<&[f64]>,
        row_scale: &[f64],
        var_scale: &[f64],
    ) {
        if let Some(now) = &mut self.a22_now {
            // Only the inner flow solve of `apply_inner` uses the current flow block.
            let r22: Vec<f64> = self.g2.iter().map(|&i| row_scale[i]).collect();
            let c22: Vec<f64> = self.g2.iter().map(|&i| var_scale[i]).collect();
            Self::load_flow(now, jac, flow, &self.a22.source, &r22, &c22);
        }
    }

    /// Load the scaled flow block into `now`: from `flow` (its values in the block's CSC
    /// order) when given with the block's length, else gathered from `jac` through `source`.
    /// The same values either way: taken from the compact copy, the reads are sequential in a
    /// 2.5 MB array instead of strided through the 14 MB of `jac` (coupled benchmark).
    fn load_flow(
        now: &mut BlockCsr,
        jac: &CscMatrix,
        flow: Option<&[f64]>,
        source: &[usize],
        r22: &[f64],
        c22: &[f64],
    ) {
        if let Some(values) = flow {
            debug_assert_eq!(values.len(), source.len(), "the flow block's entries");
        }
        match flow {
            Some(values) if values.len() == source.len() => {
                now.fill_entries_scaled(values, r22, c22)
            }
            _ => now.fill_gathered_scaled(&jac.values, source, r22, c22),
        }
    }

    /// True when the flow block is preconditioned by CPR (then [`Self::apply_inner`] applies).
    pub fn has_cpr(&self) -> bool {
        self.cpr22.is_some()
    }

    /// out ≈ P⁻¹ v with A₂₂⁻¹ applied by an inner GMRES (`inner`, CPR-preconditioned) on the
    /// current flow block; returns the inner iterations. An inner solve that does not reach
    /// its tolerance leaves its last iterate (still a valid, if weaker, preconditioner for the
    /// flexible outer GMRES). Without CPR this is [`Self::apply`] (0 inner iterations).
    pub fn apply_inner(
        &self,
        v: &[f64],
        out: &mut [f64],
        row_scale: &[f64],
        inner: &GmresParams,
    ) -> Result<usize> {
        let Some(cpr) = &self.cpr22 else {
            self.apply(v, out, row_scale)?;
            return Ok(0);
        };
        let n2 = self.g2.len();
        let v2: Vec<f64> = self.g2.iter().map(|&i| v[i]).collect();
        let ratio: Vec<f64> = self
            .g2
            .iter()
            .enumerate()
            .map(|(k, &i)| self.scale22[k] / row_scale[i])
            .collect();
        let mut y2 = vec![0.0; n2];
        let mut scaled = vec![0.0; n2];
        let a22 = self.a22_now.as_ref().expect("current flow block with CPR");
        let result = gmres(
            n2,
            &v2,
            &mut y2,
            inner,
            |x, o| a22.mul_vec(x, o),
            |x, o| {
                for k in 0..n2 {
                    scaled[k] = x[k] * ratio[k];
                }
                cpr.apply(&scaled, o)
            },
        );
        let iterations = match result {
            Ok(g) => g.iterations,
            Err(_) => inner.max_iterations,
        };
        if y2.iter().any(|x| !x.is_finite()) {
            for k in 0..n2 {
                scaled[k] = v2[k] * ratio[k];
            }
            cpr.apply(&scaled, &mut y2)?;
        }
        self.finish_mechanics(v, &y2, out, row_scale)?;
        Ok(iterations)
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
        self.finish_mechanics(v, &y2, out, row_scale)
    }

    /// Given the flow part y₂, set out = (A₁₁⁻¹ (v₁ − A₁₂ y₂), y₂) in global order.
    fn finish_mechanics(
        &self,
        v: &[f64],
        y2: &[f64],
        out: &mut [f64],
        row_scale: &[f64],
    ) -> Result<()> {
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
