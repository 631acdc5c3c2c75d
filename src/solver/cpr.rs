//! Constrained-pressure-residual (CPR) two-stage preconditioner for the fluid balances
//! (Wallis 1983; Lacroix, Vassilevski & Wheeler 2001), with true-IMPES decoupling.
//!
//! The flow unknowns are interleaved per vertex in blocks of `bs` (pressure at offset `p`,
//! then the saturation); A is the row-scaled Jacobian D_r J D_x. The restriction R sums the
//! *unscaled* balance rows of each vertex (R = Σ_rows D_r⁻¹: cement + marrow volume balance,
//! in which the storage terms n ∂s/∂t cancel exactly), the prolongation C injects a pressure
//! correction, and the pressure system
//!
//! ```text
//!     A_pp = R A C
//! ```
//!
//! is the total-volume balance, elliptic in p with the total mobility, where the viscosity
//! contrast (up to 1e8 between cement and air) lives. It is not symmetric: a box face's flux
//! uses the Q1 gradient of its whole cell, so a face upwinded on the mobile (air) side couples
//! its two vertices to all eight corners with the large mobility, while the corners' own faces
//! may be upwinded on the cement side (measured on the benchmark: the symmetric part is
//! indefinite in 361 of 363 factorizations, so a Cholesky of it is no option). The pressure
//! stage is therefore either ILU(0) of A_pp ([`PressureStage::Ilu0`], the default: 2.4 ms to
//! set up on the 2945-vertex benchmark against 23 ms for a sparse LU, with 1.5× the GMRES
//! iterations and 2.2× less linear-solver time over the benchmark run) or its exact sparse LU
//! ([`PressureStage::Direct`]). The second stage is block ILU(0) of the whole flow matrix,
//! which handles the upwind transport of saturation:
//!
//! ```text
//!     M⁻¹ r = x₁ + ILU⁻¹ (r − A x₁),    x₁ = C A_pp⁻¹ R r.
//! ```
//!
//! When block ILU(0) of the flow matrix is its exact LU ([`BlockIlu0::is_exact`]: no fill
//! outside the pattern, as on a column numbered station by station), M⁻¹ = (LU)⁻¹ = A⁻¹ with
//! or without the first stage, and the pressure stage is skipped: neither A_pp nor its
//! factorization is built, and an application is one ILU sweep (on the Buckley–Leverett
//! column a quarter less run time, one GMRES iteration per solve either way).
//!
//! With one fluid (`bs` = 1, the pressure alone) the flow system is its own pressure system,
//! A_pp = R A C = D_r⁻¹ A, and the preconditioner is the pressure stage alone: one ILU(0)
//! sweep of A ([`PressureStage::Ilu0`]; ILU(0) of D_r⁻¹ A is D_r⁻¹ times that of A, so the
//! block ILU(0) with 1×1 blocks serves, and A_pp is not assembled) or the exact LU of A_pp
//! ([`PressureStage::Direct`], M⁻¹ = A⁻¹); a second stage would repeat the first.
//!
//! M⁻¹ is a fixed linear operator between refactorizations, so it preconditions GMRES
//! (right preconditioning) at the cost of one pressure solve, one ILU sweep and one partial
//! product per iteration, instead of a factorization of the whole flow matrix whose fill in
//! three dimensions dominates the run time.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::block_csr::{BlockColumn, BlockCsr};
use super::block_ilu::BlockIlu0;
use super::csc_matrix::CscMatrix;
use super::sparse_lu::SparseLu;
use crate::error::{Error, Result};

/// How the first (pressure) stage of CPR solves A_pp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PressureStage {
    /// One ILU(0) solve of A_pp (inexact; the default).
    #[default]
    Ilu0,
    /// Sparse LU of A_pp (exact; its fill grows fast with the mesh).
    Direct,
}

/// The CPR preconditioner with its factorizations (set up by [`Cpr::factor`]).
#[derive(Debug)]
pub struct Cpr {
    bs: usize,
    p: usize,
    nv: usize,
    /// The pressure columns of the flow matrix at the last two-stage factorization (the
    /// operator the preconditioner belongs to), in block rows, for the partial product of
    /// every application (unused when the block ILU(0) is exact, as are `row_scale`, `app`
    /// and the pressure factorizations).
    a_p: BlockColumn,
    /// Row scale of A at the last two-stage factorization (R sums the rows divided by it).
    row_scale: Vec<f64>,
    /// Pressure matrix with the vertex-graph pattern.
    app: CscMatrix,
    /// For each block of A (block order): its entry of A_pp (`u32::MAX`: none, the block has no
    /// pressure-column entry). A_pp(v, w) sums the block's pressure column over its rows.
    app_slot: Vec<u32>,
    /// How A_pp is solved.
    stage: PressureStage,
    /// ILU(0) of A_pp (`PressureStage::Ilu0`).
    pressure_ilu: BlockIlu0,
    /// LU of A_pp (`PressureStage::Direct`).
    lu: SparseLu,
    ilu: BlockIlu0,
    /// Factorizations so far.
    pub factorizations: usize,
}

impl Cpr {
    /// The preconditioner for matrices with the pattern of `pattern`: `bs` unknowns per vertex,
    /// the pressure at offset `p` of each block; the default pressure stage.
    pub fn new(pattern: &CscMatrix, bs: usize, p: usize) -> Result<Self> {
        Self::with_pressure_stage(pattern, bs, p, PressureStage::default())
    }

    /// [`Self::new`] with the pressure stage `stage`.
    pub fn with_pressure_stage(
        pattern: &CscMatrix,
        bs: usize,
        p: usize,
        stage: PressureStage,
    ) -> Result<Self> {
        if bs == 0 || p >= bs || pattern.n % bs != 0 {
            return Err(Error::numerical(
                "CPR",
                format!(
                    "block size {bs} with pressure offset {p} does not fit {} unknowns",
                    pattern.n
                ),
            ));
        }
        let nv = pattern.n / bs;
        // Vertex graph of the pressure columns.
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); nv];
        for w in 0..nv {
            let j = w * bs + p;
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                cols[w].push(pattern.row_idx[k] / bs);
            }
            cols[w].push(w);
            cols[w].sort_unstable();
            cols[w].dedup();
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for c in &cols {
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        let app = CscMatrix {
            n: nv,
            values: vec![0.0; row_idx.len()],
            col_ptr,
            row_idx,
        };
        let blocks = BlockCsr::new(pattern, bs);
        let app_slot = (0..nv)
            .flat_map(|v| {
                let row = blocks.row_ptr()[v]..blocks.row_ptr()[v + 1];
                let (app, cols) = (&app, blocks.col());
                row.map(move |pb| {
                    let w = cols[pb] as usize;
                    let range = app.col_ptr[w]..app.col_ptr[w + 1];
                    match app.row_idx[range.clone()].binary_search(&v) {
                        Ok(k) => (range.start + k) as u32,
                        Err(_) => u32::MAX,
                    }
                })
            })
            .collect();
        let pressure_ilu = BlockIlu0::new(&app, 1);
        Ok(Cpr {
            stage,
            pressure_ilu,
            bs,
            p,
            nv,
            a_p: BlockColumn::new(&blocks, p),
            row_scale: vec![1.0; pattern.n],
            app,
            app_slot,
            lu: SparseLu::new(),
            ilu: BlockIlu0::from_blocks(&blocks),
            factorizations: 0,
        })
    }

    /// Unknowns of the pressure system A_pp (one per vertex), the size of the exact pressure
    /// stage's LU.
    pub fn pressure_unknowns(&self) -> usize {
        self.nv
    }

    /// The pressure stage in use.
    pub fn pressure_stage(&self) -> PressureStage {
        self.stage
    }

    /// Use `stage` from the next [`Self::factor`] on (e.g. the exact stage when GMRES does not
    /// converge with ILU(0) even after a fresh set-up).
    pub fn set_pressure_stage(&mut self, stage: PressureStage) {
        self.stage = stage;
    }

    /// Set up both stages from the values of `a` (only the block ILU(0) when it is exact, see
    /// the module docs), in block rows of the construction's pattern
    /// (`BlockCsr::new(pattern, bs)`), whose rows carry the scale `row_scale`
    /// (A = D_r J D_x, `row_scale` = D_r).
    pub fn factor(&mut self, a: &BlockCsr, row_scale: &[f64]) -> Result<()> {
        if !self.a_p.matches(a) {
            return Err(Error::numerical(
                "CPR",
                "the matrix does not have the block pattern of the construction",
            ));
        }
        if self.ilu_alone() {
            // M⁻¹ = (LU)⁻¹ = A⁻¹: the pressure stage would add work and nothing else; or one
            // fluid with the ILU(0) pressure stage, which is this ILU(0) (module docs).
            self.ilu.factor_blocks(a)?;
            self.factorizations += 1;
            return Ok(());
        }
        self.a_p.fill(a);
        self.row_scale.copy_from_slice(row_scale);
        self.app.values.iter_mut().for_each(|x| *x = 0.0);
        let (bs, b2) = (self.bs, self.bs * self.bs);
        let values = a.values();
        for v in 0..self.nv {
            for pb in a.row_ptr()[v]..a.row_ptr()[v + 1] {
                let slot = self.app_slot[pb];
                if slot == u32::MAX {
                    continue;
                }
                let target = &mut self.app.values[slot as usize];
                for r in 0..bs {
                    *target += values[pb * b2 + r * bs + self.p] / row_scale[v * bs + r];
                }
            }
        }
        match self.stage {
            PressureStage::Ilu0 => self.pressure_ilu.factor(&self.app)?,
            PressureStage::Direct => self.lu.factor(&self.app)?,
        }
        if self.bs > 1 {
            self.ilu.factor_blocks(a)?;
        }
        self.factorizations += 1;
        Ok(())
    }

    /// True when an application is the block ILU(0) alone: where it is exact, and for one
    /// fluid with the ILU(0) pressure stage (see the module docs).
    fn ilu_alone(&self) -> bool {
        self.ilu.is_exact() || (self.bs == 1 && self.stage == PressureStage::Ilu0)
    }

    /// out = M⁻¹ v (the two-stage preconditioner of the last factorization, or its ILU(0)
    /// alone when that is exact).
    pub fn apply(&self, v: &[f64], out: &mut [f64]) -> Result<()> {
        let bs = self.bs;
        if self.ilu_alone() {
            self.ilu.solve(v, out);
            return finite(out);
        }
        // Stage 1: pressure correction x₁ = C A_pp⁻¹ R v.
        let mut dp: Vec<f64> = (0..self.nv)
            .map(|w| {
                (0..bs)
                    .map(|c| v[w * bs + c] / self.row_scale[w * bs + c])
                    .sum()
            })
            .collect();
        match self.stage {
            PressureStage::Ilu0 => self.pressure_ilu.solve_in_place(&mut dp),
            PressureStage::Direct => self.lu.solve_in_place(&mut dp)?,
        }
        if bs == 1 {
            // One fluid: A_pp⁻¹ R = A⁻¹, nothing left for a second stage.
            out.copy_from_slice(&dp);
            return finite(out);
        }
        // r₂ = v − A x₁ (only the pressure columns of A act on x₁).
        let mut r2 = v.to_vec();
        self.a_p.sub_mul(&dp, &mut r2);
        // Stage 2: x₂ = ILU⁻¹ r₂; out = x₁ + x₂.
        self.ilu.solve(&r2, out);
        for w in 0..self.nv {
            out[w * bs + self.p] += dp[w];
        }
        finite(out)
    }

    /// Whether a set-up factorizes by a sparse LU (the exact pressure stage, unless skipped).
    pub fn factorizes_directly(&self) -> bool {
        self.stage == PressureStage::Direct && !self.ilu.is_exact()
    }

    /// Whether the pressure stage is skipped because the block ILU(0) is the exact LU (see the
    /// module docs).
    pub fn is_exact(&self) -> bool {
        self.ilu.is_exact()
    }
}

/// An error unless every entry of the preconditioned vector is finite.
fn finite(out: &[f64]) -> Result<()> {
    if out.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::numerical(
            "CPR",
            "preconditioner produced a non-finite vector",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::gmres::{gmres, GmresParams};

    /// A 1D two-unknown-per-vertex system shaped like the fluid balances: pressure rows with a
    /// mobility-weighted Laplacian, saturation rows with storage and upwind transport; chain
    /// vertex i is block `order(i)`. Returns the matrix, b = A x and x.
    fn chain_system(order: &dyn Fn(usize) -> usize) -> (CscMatrix, Vec<f64>, Vec<f64>) {
        let nv = 40;
        let bs = 2;
        let n = nv * bs;
        let mut dense = vec![0.0; n * n];
        let mob = |i: usize| if i < 10 { 1e-6 } else { 1.0 }; // 1e6 mobility contrast
        for i in 0..nv {
            let (pi, si) = (order(i) * bs, order(i) * bs + 1);
            for j in [i.wrapping_sub(1), i + 1] {
                if j >= nv {
                    continue;
                }
                let t = mob(i.min(j)) + 1e-3;
                let (pj, sj) = (order(j) * bs, order(j) * bs + 1);
                dense[pi * n + pi] += t;
                dense[pi * n + pj] -= t;
                dense[si * n + si] += 0.1 * t;
                dense[si * n + sj] -= 0.05 * t;
                dense[pi * n + sj] += 0.02;
            }
            dense[si * n + si] += 1.0; // storage
            dense[si * n + pi] += 0.3;
            dense[pi * n + si] -= 0.5;
        }
        let p0 = order(0) * bs;
        dense[p0 * n + p0] += 1.0; // a Dirichlet-like anchor for the pressure
                                   // Whole vertex blocks (explicit zeros within them), as the systems' patterns have.
        let a = CscMatrix::from_dense_with(n, &dense, |i, j| i / bs == j / bs);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.21).cos()).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x_true, &mut b);
        (a, b, x_true)
    }

    /// Factor `cpr` for `a` (row scale `row_scale`), solve A x = b by GMRES preconditioned
    /// with it (relative residual 1e-12, at most 60 iterations, no restart) and return the
    /// GMRES iterations and the largest error against `x_true`.
    fn gmres_error(
        a: &CscMatrix,
        b: &[f64],
        x_true: &[f64],
        cpr: &mut Cpr,
        bs: usize,
        row_scale: &[f64],
    ) -> (usize, f64) {
        let n = a.n;
        let mut blocks = BlockCsr::new(a, bs);
        blocks.fill(a);
        cpr.factor(&blocks, row_scale).unwrap();
        let mut x = vec![0.0; n];
        let params = GmresParams {
            rel_tol: 1e-12,
            restart: 60,
            max_iterations: 60,
        };
        let cpr = &*cpr;
        let info = gmres(
            n,
            b,
            &mut x,
            &params,
            |v, o| a.mul_vec(v, o),
            |v, o| cpr.apply(v, o),
        )
        .unwrap();
        let err = x
            .iter()
            .zip(x_true)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        (info.iterations, err)
    }

    /// GMRES preconditioned by CPR reproduces the exact solution of [`chain_system`], with
    /// both pressure stages, in natural order (block tridiagonal: block ILU(0) is the exact LU
    /// and the pressure stage is skipped) and in red–black order (evens first: eliminating a
    /// red vertex couples its two black neighbours, fill ILU(0) drops, so both stages run).
    #[test]
    fn gmres_with_cpr_solves_a_two_phase_like_system() {
        let bs = 2;
        let natural = |i: usize| i;
        let red_black = |i: usize| if i % 2 == 0 { i / 2 } else { 20 + i / 2 };
        for (name, order, exact) in [
            ("natural", &natural as &dyn Fn(usize) -> usize, true),
            ("red-black", &red_black, false),
        ] {
            let (a, b, x_true) = chain_system(order);
            let n = a.n;
            for stage in [PressureStage::Ilu0, PressureStage::Direct] {
                let mut cpr = Cpr::with_pressure_stage(&a, bs, 0, stage).unwrap();
                assert_eq!(cpr.is_exact(), exact, "{name}");
                let (iterations, err) = gmres_error(&a, &b, &x_true, &mut cpr, bs, &vec![1.0; n]);
                // The relative residual 1e-12 bounds the error by cond(A)·1e-12; cond ≈ 1e6.
                assert!(
                    err < 1e-5,
                    "{name}, {stage:?}: max error {err}, {iterations} iterations"
                );
                // Exact: M⁻¹ = A⁻¹ up to round-off (measured: one iteration; two allowed for
                // round-off of cond(A)·ε ≈ 1e-10). Red–black: a preconditioner, not a solver
                // (measured 15 iterations with the ILU(0) pressure stage, 12 with the exact
                // one; 30 leaves room for round-off, half the 80 unknowns).
                let bound = if exact { 2 } else { 30 };
                assert!(
                    iterations <= bound,
                    "{name}, {stage:?}: {iterations} iterations"
                );
            }
        }
    }

    /// One fluid (bs = 1): the pressure stage alone. On a 12 × 12 grid convection–diffusion
    /// operator (5-point, upwind convection: non-symmetric, an M-matrix) with rows scaled by
    /// factors from 1e-3 to 1e3 (as D_r scales the Jacobian), the exact stage is A⁻¹ itself
    /// (GMRES: one iteration, two for round-off), and the ILU(0) stage, which drops the fill
    /// of the grid's bandwidth, preconditions GMRES to the exact solution in far fewer
    /// iterations than the 144 unknowns (measured: 19; 40 allowed).
    #[test]
    fn one_fluid_is_the_pressure_stage_alone() {
        let m = 12;
        let n = m * m;
        let mut dense = vec![0.0; n * n];
        let scale = |i: usize| 10f64.powf(3.0 * ((i as f64 * 0.73).sin()));
        for (i, j) in (0..m).flat_map(|i| (0..m).map(move |j| (i, j))) {
            let row = i * m + j;
            let mut add = |c: usize, v: f64| dense[row * n + c] += v * scale(row);
            add(row, 4.0 + 0.5); // diffusion, and convection in +x out of the cell
            if i > 0 {
                add(row - m, -1.0 - 0.5); // upwind neighbour
            }
            if i + 1 < m {
                add(row + m, -1.0);
            }
            if j > 0 {
                add(row - 1, -1.0);
            }
            if j + 1 < m {
                add(row + 1, -1.0);
            }
        }
        let a = CscMatrix::from_dense(n, &dense);
        let row_scale: Vec<f64> = (0..n).map(scale).collect();
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x_true, &mut b);
        for (stage, bound) in [(PressureStage::Direct, 2), (PressureStage::Ilu0, 40)] {
            let mut cpr = Cpr::with_pressure_stage(&a, 1, 0, stage).unwrap();
            assert!(!cpr.is_exact(), "the grid's ILU(0) drops fill");
            let (iterations, err) = gmres_error(&a, &b, &x_true, &mut cpr, 1, &row_scale);
            // Relative 2-norm residual 1e-12 of the row-scaled operator D A₀ (cond₂(A₀) ≈ 1e2,
            // the scales within [1e-3, 1e3], ‖x‖₂ ≤ √144 = 12): ‖e‖∞ ≤ ‖e‖₂ ≤ 1e-12 · 1e6 ·
            // 1e2 · 12 = 1.2e-3 (measured 1.9e-15 with the exact stage, 1.5e-11 with ILU(0)).
            eprintln!("{stage:?}: {iterations} iterations, error {err:.1e}");
            assert!(err < 1.2e-3, "{stage:?}: max error {err}");
            assert!(iterations <= bound, "{stage:?}: {iterations} iterations");
        }
    }

    #[test]
    fn rejects_a_block_size_that_does_not_fit() {
        let a = CscMatrix {
            n: 3,
            col_ptr: vec![0, 1, 2, 3],
            row_idx: vec![0, 1, 2],
            values: vec![1.0; 3],
        };
        let e = Cpr::new(&a, 2, 0).unwrap_err();
        assert!(e.to_string().contains("block size 2"), "{e}");
    }
}
