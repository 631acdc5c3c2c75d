//! Preconditioned conjugate gradients (PCG) for symmetric positive definite sparse systems
//! K x = b (Hestenes & Stiefel 1952; Saad, *Iterative Methods for Sparse Linear Systems*,
//! 2nd ed., Alg. 9.1):
//!
//! ```text
//!     r₀ = b − K x₀,  z₀ = M⁻¹ r₀,  p₀ = z₀
//!     αₖ = (rₖ·zₖ) / (pₖ·K pₖ),  xₖ₊₁ = xₖ + αₖ pₖ,  rₖ₊₁ = rₖ − αₖ K pₖ
//!     zₖ₊₁ = M⁻¹ rₖ₊₁,  βₖ = (rₖ₊₁·zₖ₊₁) / (rₖ·zₖ),  pₖ₊₁ = zₖ₊₁ + βₖ pₖ
//! ```
//!
//! stopped when ‖rₖ‖₂ ≤ `rel_tol` ‖b‖₂. Preconditioners M: point Jacobi (M = diag K),
//! block Jacobi (M = the bs×bs diagonal blocks of K, e.g. the 3×3 displacement block of a
//! vertex, inverted by [`invert_small`]) and symmetric successive over-relaxation
//! (SSOR, M = (D/ω + L) (D/ω)⁻¹ (D/ω + Lᵀ) · ω/(2 − ω), Saad §4.1 / §10.2).
//!
//! The assembly leaves Dirichlet rows as diagonal-only rows with their columns kept (a
//! non-symmetric matrix). [`ReducedSpd`] eliminates them as
//! [`vertebrox::solver::symmetric_solve::SymmetricSolve`] does — z_f = b_f / K_ff, the columns K_{·f} moved
//! to the right-hand side — and keeps the free part (optionally only a selected group of
//! unknowns, e.g. the displacements of a coupled system), which CG then sees as SPD.
//!
//! [`pcg`] takes a matrix in full (both triangles) CSC form and computes K x from its strict
//! upper triangle and diagonal (`UpperTriangle`: each off-diagonal pair read once);
//! [`ReducedSpd`] builds that triangle straight from the assembled matrix and keeps the full
//! form only for the preconditioners that read it. Everything runs on one thread.

#![allow(clippy::needless_range_loop)] // index loops mirror the sparse formulas

use vertebrox::error::{Error, Result};
use vertebrox::solver::block_ilu::invert_small;
use vertebrox::solver::csc_matrix::CscMatrix;
use vertebrox::solver::vector::dot;

/// Stopping parameters of [`pcg`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcgParams {
    /// Relative tolerance on the Euclidean residual norm: stop when ‖b − K x‖₂ ≤ rel_tol ‖b‖₂.
    pub rel_tol: f64,
    /// Iterations after which PCG gives up with an error.
    pub max_iterations: usize,
}

impl Default for PcgParams {
    fn default() -> Self {
        PcgParams {
            rel_tol: 1e-8,
            max_iterations: 10_000,
        }
    }
}

/// What a converged PCG solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PcgInfo {
    /// CG iterations (matrix–vector products after the initial residual).
    pub iterations: usize,
    /// Final relative residual ‖b − K x‖₂ / ‖b‖₂ (recursively updated residual).
    pub relative_residual: f64,
}

/// A symmetric positive definite preconditioner: z = M⁻¹ r.
pub trait Preconditioner {
    /// Apply M⁻¹ to `r` into `z` (same length as the matrix).
    fn apply(&self, r: &[f64], z: &mut [f64]);
}

/// Which preconditioner to build (see [`build_preconditioner`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum PreconditionerKind {
    /// M = diag K.
    Jacobi,
    /// M = the diagonal blocks of consecutive unknowns of the same group (see
    /// [`BlockJacobi::with_groups`]), `block_size` = unknowns per vertex.
    BlockJacobi {
        /// Unknowns per block (e.g. 3 for the displacement of a vertex).
        block_size: usize,
    },
    /// Symmetric SOR with relaxation factor ω ∈ (0, 2).
    Ssor {
        /// Relaxation factor ω (1 = symmetric Gauss–Seidel).
        omega: f64,
    },
    /// Incomplete Cholesky without fill, IC(0), diagonally shifted on breakdown.
    Ic0,
}

impl PreconditionerKind {
    /// Short label for reports.
    pub fn label(&self) -> String {
        match self {
            PreconditionerKind::Jacobi => "Jacobi".into(),
            PreconditionerKind::BlockJacobi { block_size } => {
                format!("block Jacobi ({block_size}×{block_size})")
            }
            PreconditionerKind::Ssor { omega } => format!("SSOR (ω = {omega})"),
            PreconditionerKind::Ic0 => "IC(0)".into(),
        }
    }
}

/// Diagonal entry of column j (None when it is not in the pattern).
fn diagonal(a: &CscMatrix, j: usize) -> Option<f64> {
    a.position(j, j).map(|p| a.values[p])
}

/// Point Jacobi: z_i = r_i / K_ii.
#[derive(Debug, Clone)]
pub struct Jacobi {
    inv_diag: Vec<f64>,
}

impl Jacobi {
    /// From the diagonal of `a`; an error when a diagonal entry is missing, ≤ 0 or not finite
    /// (K is then not SPD).
    pub fn new(a: &CscMatrix) -> Result<Self> {
        let inv_diag = (0..a.n)
            .map(|j| match diagonal(a, j) {
                Some(d) if d > 0.0 && d.is_finite() => Ok(1.0 / d),
                d => Err(Error::numerical(
                    "Jacobi preconditioner",
                    format!("diagonal entry {j} is {d:?}, expected a positive finite value"),
                )),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Jacobi { inv_diag })
    }

    /// From the diagonal `d` itself, with the same checks.
    pub fn from_diagonal(d: &[f64]) -> Result<Self> {
        let inv_diag = d
            .iter()
            .enumerate()
            .map(|(j, &d)| {
                if d > 0.0 && d.is_finite() {
                    Ok(1.0 / d)
                } else {
                    Err(Error::numerical(
                        "Jacobi preconditioner",
                        format!("diagonal entry {j} is {d:?}, expected a positive finite value"),
                    ))
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Jacobi { inv_diag })
    }
}

impl Preconditioner for Jacobi {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        for ((zi, ri), di) in z.iter_mut().zip(r).zip(&self.inv_diag) {
            *zi = ri * di;
        }
    }
}

/// Block Jacobi: the diagonal blocks of K over runs of consecutive unknowns that share a group
/// id, each inverted densely.
#[derive(Debug, Clone)]
pub struct BlockJacobi {
    /// Start of each block; length blocks + 1.
    starts: Vec<usize>,
    /// Start of each block's inverse in `inv` (row-major size²).
    offsets: Vec<usize>,
    inv: Vec<f64>,
}

/// Largest block of [`BlockJacobi`].
pub const MAX_BLOCK: usize = 8;

impl BlockJacobi {
    /// Blocks of `block_size` consecutive unknowns (the last one may be shorter).
    pub fn new(a: &CscMatrix, block_size: usize) -> Result<Self> {
        if block_size == 0 || block_size > MAX_BLOCK {
            return Err(Error::invalid(
                "block_size",
                block_size,
                format!("1..={MAX_BLOCK}"),
            ));
        }
        let groups: Vec<usize> = (0..a.n).map(|i| i / block_size).collect();
        Self::with_groups(a, &groups)
    }

    /// Blocks = maximal runs of consecutive unknowns with equal `group[i]` (e.g. the vertex of
    /// each unknown after Dirichlet unknowns were removed). An error when a run is longer than
    /// [`MAX_BLOCK`] or a block is singular.
    pub fn with_groups(a: &CscMatrix, group: &[usize]) -> Result<Self> {
        if group.len() != a.n {
            return Err(Error::invalid(
                "block Jacobi groups",
                group.len(),
                format!("one group per unknown ({})", a.n),
            ));
        }
        let mut starts = vec![0];
        for i in 1..a.n {
            if group[i] != group[i - 1] || i - starts[starts.len() - 1] == MAX_BLOCK {
                starts.push(i);
            }
        }
        if a.n > 0 {
            starts.push(a.n);
        }
        let mut offsets = Vec::with_capacity(starts.len());
        let mut inv = Vec::new();
        let mut block = Vec::new();
        let mut block_inv = Vec::new();
        for w in starts.windows(2) {
            let (s, e) = (w[0], w[1]);
            let bs = e - s;
            block.clear();
            block.resize(bs * bs, 0.0);
            for j in s..e {
                for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                    let i = a.row_idx[k];
                    if (s..e).contains(&i) {
                        block[(i - s) * bs + (j - s)] = a.values[k];
                    }
                }
            }
            block_inv.resize(bs * bs, 0.0);
            if !invert_small(&block, &mut block_inv, bs) {
                return Err(Error::numerical(
                    "block Jacobi preconditioner",
                    format!("diagonal block of unknowns {s}..{e} is singular"),
                ));
            }
            offsets.push(inv.len());
            inv.extend_from_slice(&block_inv);
        }
        Ok(BlockJacobi {
            starts,
            offsets,
            inv,
        })
    }

    /// Number of diagonal blocks.
    pub fn blocks(&self) -> usize {
        self.offsets.len()
    }
}

impl Preconditioner for BlockJacobi {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        for (b, w) in self.starts.windows(2).enumerate() {
            let (s, e) = (w[0], w[1]);
            let bs = e - s;
            let m = &self.inv[self.offsets[b]..self.offsets[b] + bs * bs];
            for i in 0..bs {
                let row = &m[i * bs..(i + 1) * bs];
                z[s + i] = row.iter().zip(&r[s..e]).map(|(a, b)| a * b).sum();
            }
        }
    }
}

/// Symmetric SOR: forward sweep (D/ω + L) y = r, then backward sweep (D/ω + Lᵀ) z = (D/ω) y,
/// scaled by (2 − ω)/ω, with L the strict lower triangle of K (K symmetric, full storage).
#[derive(Debug, Clone)]
pub struct Ssor {
    a: CscMatrix,
    /// Position of each diagonal entry in `a.values`.
    diag_pos: Vec<usize>,
    omega: f64,
}

impl Ssor {
    /// From a symmetric matrix with a positive diagonal; ω ∈ (0, 2).
    pub fn new(a: &CscMatrix, omega: f64) -> Result<Self> {
        if !(omega > 0.0 && omega < 2.0) {
            return Err(Error::invalid("SSOR omega", omega, "a value in (0, 2)"));
        }
        let diag_pos = (0..a.n)
            .map(|j| match a.position(j, j) {
                Some(p) if a.values[p] > 0.0 && a.values[p].is_finite() => Ok(p),
                p => Err(Error::numerical(
                    "SSOR preconditioner",
                    format!(
                        "diagonal entry {j} is {:?}, expected a positive finite value",
                        p.map(|p| a.values[p])
                    ),
                )),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Ssor {
            a: a.clone(),
            diag_pos,
            omega,
        })
    }
}

impl Preconditioner for Ssor {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        let a = &self.a;
        let w = self.omega;
        // Forward: column-oriented substitution with L (column j below the diagonal).
        let mut t = r.to_vec();
        for j in 0..a.n {
            let dj = a.values[self.diag_pos[j]] / w;
            let yj = t[j] / dj;
            z[j] = yj;
            for k in self.diag_pos[j] + 1..a.col_ptr[j + 1] {
                t[a.row_idx[k]] -= a.values[k] * yj;
            }
        }
        // Right-hand side (D/ω) y, then backward substitution with Lᵀ: row i of Lᵀ is column
        // i of K below the diagonal (symmetry).
        for j in 0..a.n {
            z[j] *= a.values[self.diag_pos[j]] / w;
        }
        for i in (0..a.n).rev() {
            let mut s = z[i];
            for k in self.diag_pos[i] + 1..a.col_ptr[i + 1] {
                s -= a.values[k] * z[a.row_idx[k]];
            }
            z[i] = s / (a.values[self.diag_pos[i]] / w);
        }
        let f = (2.0 - w) / w;
        z.iter_mut().for_each(|v| *v *= f);
    }
}

/// Incomplete Cholesky factorization without fill, M = L Lᵀ with L on the pattern of the lower
/// triangle of K (Meijerink & van der Vorst 1977; Saad §10.3.2), computed left-looking column
/// by column:
///
/// ```text
///     L_jj = sqrt(K_jj (1 + α) − Σ_{k<j} L_jk²),   L_ij = (K_ij − Σ_{k<j} L_ik L_jk) / L_jj,
/// ```
///
/// updates outside the pattern dropped. IC(0) exists for M-matrices; for others (Q1
/// elasticity) a pivot may be ≤ 0: the factorization is restarted with the diagonal shift
/// α = 1e-3, 1e-2, 0.1, 1 (Manteuffel 1980) and fails with an error beyond.
#[derive(Debug, Clone)]
pub struct Ic0 {
    /// L in CSC form, diagonal first in every column.
    l: CscMatrix,
    /// The diagonal shift α that succeeded.
    pub shift: f64,
}

const NONE: usize = usize::MAX;

impl Ic0 {
    /// Factorize the symmetric `a` (full storage, sorted rows).
    pub fn new(a: &CscMatrix) -> Result<Self> {
        let n = a.n;
        // Lower triangle (rows ≥ j) of every column; the diagonal must be present.
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            let s = a.col_ptr[j]
                + a.row_idx[a.col_ptr[j]..a.col_ptr[j + 1]].partition_point(|&i| i < j);
            if s == a.col_ptr[j + 1] || a.row_idx[s] != j {
                return Err(Error::numerical(
                    "IC(0) preconditioner",
                    format!("diagonal entry {j} missing from the pattern"),
                ));
            }
            row_idx.extend_from_slice(&a.row_idx[s..a.col_ptr[j + 1]]);
            values.extend_from_slice(&a.values[s..a.col_ptr[j + 1]]);
            col_ptr.push(row_idx.len());
        }
        let lower = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let mut last = String::new();
        for shift in [0.0, 1e-3, 1e-2, 0.1, 1.0] {
            match Self::factor(&lower, shift) {
                Ok(l) => return Ok(Ic0 { l, shift }),
                Err(e) => last = e,
            }
        }
        Err(Error::numerical(
            "IC(0) preconditioner",
            format!("breakdown even with diagonal shift 1: {last}"),
        ))
    }

    fn factor(lower: &CscMatrix, shift: f64) -> std::result::Result<CscMatrix, String> {
        let n = lower.n;
        let mut l = lower.clone();
        for j in 0..n {
            l.values[l.col_ptr[j]] *= 1.0 + shift;
        }
        let mut w = vec![0.0; n];
        let mut mark = vec![NONE; n];
        // head[j]: columns k < j whose next unused entry is in row j; next_in[k]: the list link;
        // first[k]: position of that entry in column k.
        let mut head = vec![NONE; n];
        let mut next_in = vec![NONE; n];
        let mut first = vec![0usize; n];
        for j in 0..n {
            let (s, e) = (l.col_ptr[j], l.col_ptr[j + 1]);
            for p in s..e {
                w[l.row_idx[p]] = l.values[p];
                mark[l.row_idx[p]] = j;
            }
            let mut k = head[j];
            while k != NONE {
                let k_next = next_in[k];
                let p = first[k];
                let ljk = l.values[p];
                for q in p..l.col_ptr[k + 1] {
                    let i = l.row_idx[q];
                    if mark[i] == j {
                        w[i] -= l.values[q] * ljk;
                    }
                }
                if p + 1 < l.col_ptr[k + 1] {
                    first[k] = p + 1;
                    let r = l.row_idx[p + 1];
                    next_in[k] = head[r];
                    head[r] = k;
                }
                k = k_next;
            }
            let d = w[j];
            if !(d > 0.0 && d.is_finite()) {
                return Err(format!("pivot {j} = {d:e} with shift {shift}"));
            }
            let ljj = d.sqrt();
            l.values[s] = ljj;
            for p in s + 1..e {
                l.values[p] = w[l.row_idx[p]] / ljj;
            }
            if s + 1 < e {
                first[j] = s + 1;
                let r = l.row_idx[s + 1];
                next_in[j] = head[r];
                head[r] = j;
            }
        }
        Ok(l)
    }
}

impl Preconditioner for Ic0 {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        let l = &self.l;
        z.copy_from_slice(r);
        // L y = r, column-oriented.
        for j in 0..l.n {
            let s = l.col_ptr[j];
            let yj = z[j] / l.values[s];
            z[j] = yj;
            for p in s + 1..l.col_ptr[j + 1] {
                z[l.row_idx[p]] -= l.values[p] * yj;
            }
        }
        // Lᵀ z = y: row i of Lᵀ is column i of L.
        for i in (0..l.n).rev() {
            let s = l.col_ptr[i];
            let mut v = z[i];
            for p in s + 1..l.col_ptr[i + 1] {
                v -= l.values[p] * z[l.row_idx[p]];
            }
            z[i] = v / l.values[s];
        }
    }
}

/// Build the preconditioner of `kind` for the symmetric matrix `a`; `groups` (one id per
/// unknown, e.g. the vertex) refines the block Jacobi blocks, see [`BlockJacobi::with_groups`].
pub fn build_preconditioner(
    a: &CscMatrix,
    kind: PreconditionerKind,
    groups: Option<&[usize]>,
) -> Result<Box<dyn Preconditioner>> {
    Ok(match kind {
        PreconditionerKind::Jacobi => Box::new(Jacobi::new(a)?),
        PreconditionerKind::BlockJacobi { block_size } => match groups {
            Some(g) => Box::new(BlockJacobi::with_groups(a, g)?),
            None => Box::new(BlockJacobi::new(a, block_size)?),
        },
        PreconditionerKind::Ssor { omega } => Box::new(Ssor::new(a, omega)?),
        PreconditionerKind::Ic0 => Box::new(Ic0::new(a)?),
    })
}

/// y = K x for a symmetric `a` in full CSC storage (gather over columns).
pub fn symmetric_mul_vec(a: &CscMatrix, x: &[f64], y: &mut [f64]) {
    for (j, yj) in y.iter_mut().enumerate() {
        let (s, e) = (a.col_ptr[j], a.col_ptr[j + 1]);
        *yj = a.values[s..e]
            .iter()
            .zip(&a.row_idx[s..e])
            .map(|(v, &i)| v * x[i])
            .sum();
    }
}

/// The strict upper triangle of a symmetric matrix (CSC, 32-bit row indices) and its
/// diagonal. The product y = K x reads each off-diagonal pair once, half the bytes of the full
/// storage, which bound the product: column j gathers Σ_{i<j} K_ij x_i into y_j and scatters
/// K_ij x_j into y_i.
#[derive(Debug, Clone)]
struct UpperTriangle {
    col_ptr: Vec<usize>,
    rows: Vec<u32>,
    values: Vec<f64>,
    diag: Vec<f64>,
}

impl UpperTriangle {
    /// From full storage (the lower triangle is not read); None when the row indices do not
    /// fit 32 bits.
    fn new(a: &CscMatrix) -> Option<Self> {
        if a.n > u32::MAX as usize {
            return None;
        }
        let mut col_ptr = Vec::with_capacity(a.n + 1);
        col_ptr.push(0);
        let bound = a.nnz().div_ceil(2);
        let mut rows = Vec::with_capacity(bound);
        let mut values = Vec::with_capacity(bound);
        let mut diag = vec![0.0; a.n];
        for j in 0..a.n {
            for p in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[p];
                if i < j {
                    rows.push(i as u32);
                    values.push(a.values[p]);
                } else if i == j {
                    diag[j] += a.values[p];
                }
            }
            col_ptr.push(rows.len());
        }
        Some(UpperTriangle {
            col_ptr,
            rows,
            values,
            diag,
        })
    }

    /// The symmetric matrix in full storage, rows sorted in each column: column j holds the
    /// upper entries of column j, the diagonal, then the transposes of the upper entries
    /// in row j of the later columns.
    fn to_full(&self) -> CscMatrix {
        let n = self.diag.len();
        let mut lower_count = vec![0usize; n];
        for &i in &self.rows {
            lower_count[i as usize] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        for j in 0..n {
            let upper = self.col_ptr[j + 1] - self.col_ptr[j];
            col_ptr.push(col_ptr[j] + upper + 1 + lower_count[j]);
        }
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut values = vec![0.0; nnz];
        // Upper entries and the diagonal first, then the lower entries fill each column's
        // tail, column by column (their rows, the upper entries' columns, increase).
        let mut next = vec![0usize; n];
        for j in 0..n {
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let mut w = col_ptr[j];
            for (&i, &v) in self.rows[s..e].iter().zip(&self.values[s..e]) {
                row_idx[w] = i as usize;
                values[w] = v;
                w += 1;
            }
            row_idx[w] = j;
            values[w] = self.diag[j];
            next[j] = w + 1;
        }
        for j in 0..n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.rows[p] as usize;
                row_idx[next[i]] = j;
                values[next[i]] = self.values[p];
                next[i] += 1;
            }
        }
        CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        }
    }

    fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        for (yj, (d, xj)) in y.iter_mut().zip(self.diag.iter().zip(x)) {
            *yj = d * xj;
        }
        for j in 0..self.diag.len() {
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let xj = x[j];
            let mut acc = 0.0;
            for (v, &i) in self.values[s..e].iter().zip(&self.rows[s..e]) {
                let i = i as usize;
                acc += v * x[i];
                y[i] += v * xj;
            }
            y[j] += acc;
        }
    }
}

/// Solve K x = b by PCG from the initial guess in `x` (K symmetric positive definite in full
/// CSC storage, M = `pre`; the product reads the diagonal and the strict upper triangle only,
/// see `UpperTriangle`). Errors: dimension mismatch; breakdown (pᵀKp ≤ 0 or rᵀM⁻¹r ≤ 0:
/// K or M not SPD, or non-finite values); no convergence within `max_iterations`.
pub fn pcg(
    a: &CscMatrix,
    b: &[f64],
    x: &mut [f64],
    pre: &dyn Preconditioner,
    params: &PcgParams,
) -> Result<PcgInfo> {
    let n = a.n;
    if b.len() != n || x.len() != n {
        return Err(Error::invalid(
            "PCG vector length",
            format!("b {}, x {}", b.len(), x.len()),
            format!("{n} (the matrix size)"),
        ));
    }
    check_rel_tol(params)?;
    let upper = UpperTriangle::new(a);
    let matvec = |v: &[f64], out: &mut [f64]| match &upper {
        Some(u) => u.mul_vec(v, out),
        None => symmetric_mul_vec(a, v, out),
    };
    pcg_with(n, matvec, b, x, pre, params)
}

/// The relative tolerance of `params` in (0, 1), else an error naming it.
fn check_rel_tol(params: &PcgParams) -> Result<()> {
    if params.rel_tol > 0.0 && params.rel_tol < 1.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "PCG rel_tol",
            params.rel_tol,
            "a value in (0, 1)",
        ))
    }
}

/// [`pcg`] with the product y = K x given (`n` unknowns).
fn pcg_with(
    n: usize,
    matvec: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    pre: &dyn Preconditioner,
    params: &PcgParams,
) -> Result<PcgInfo> {
    debug_assert!(b.len() == n && x.len() == n, "vectors of the system's size");
    check_rel_tol(params)?;
    let b_norm = dot(b, b).sqrt();
    if !b_norm.is_finite() {
        return Err(Error::numerical("PCG", "right-hand side is not finite"));
    }
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(PcgInfo::default());
    }
    let mut r = vec![0.0; n];
    matvec(x, &mut r);
    for (ri, bi) in r.iter_mut().zip(b) {
        *ri = bi - *ri;
    }
    let target = params.rel_tol * b_norm;
    let mut r_norm = dot(&r, &r).sqrt();
    if r_norm <= target {
        return Ok(PcgInfo {
            iterations: 0,
            relative_residual: r_norm / b_norm,
        });
    }
    let mut z = vec![0.0; n];
    pre.apply(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut q = vec![0.0; n];
    let breakdown = |what: &str, v: f64, k: usize| {
        Error::numerical(
            "PCG",
            format!("breakdown at iteration {k}: {what} = {v:e} (expected > 0: matrix or preconditioner not SPD)"),
        )
    };
    for k in 1..=params.max_iterations {
        if !(rz > 0.0 && rz.is_finite()) {
            return Err(breakdown("r·M⁻¹r", rz, k));
        }
        matvec(&p, &mut q);
        let pq = dot(&p, &q);
        if !(pq > 0.0 && pq.is_finite()) {
            return Err(breakdown("p·Kp", pq, k));
        }
        let alpha = rz / pq;
        let mut rr = 0.0;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            rr += r[i] * r[i];
        }
        r_norm = rr.sqrt();
        if r_norm <= target {
            return Ok(PcgInfo {
                iterations: k,
                relative_residual: r_norm / b_norm,
            });
        }
        pre.apply(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    Err(Error::numerical(
        "PCG",
        format!(
            "no convergence in {} iterations (relative residual {:.3e} > rel_tol {:e})",
            params.max_iterations,
            r_norm / b_norm,
            params.rel_tol
        ),
    ))
}

/// K = R⁻¹ A C⁻¹ of a matrix given in the scaled form A = R K C (R, C diagonal row and column
/// scales, as Newton's scaled Jacobian): a copy with K_ij = A_ij / (r_i c_j). To solve
/// A y = t with PCG: z solves K z = R⁻¹ t (e.g. [`ReducedSpd`] of K), then y = C⁻¹ z.
pub fn unscaled(a: &CscMatrix, row_scale: &[f64], col_scale: &[f64]) -> CscMatrix {
    let mut k = a.clone();
    for j in 0..a.n {
        for p in a.col_ptr[j]..a.col_ptr[j + 1] {
            k.values[p] /= row_scale[a.row_idx[p]] * col_scale[j];
        }
    }
    k
}

/// The free part of a selected group of unknowns of an assembled matrix, with its Dirichlet
/// rows eliminated: for the selected unknowns S of A (length n), a row i ∈ S with no non-zero
/// entry off the diagonal within S is *fixed* (z_i = t_i / A_ii exactly); the rest F ⊂ S forms
/// the SPD matrix K = A_FF, and A_{F,fixed} z_fixed moves to the right-hand side.
///
/// K is kept as its strict upper triangle and diagonal, taken straight from A (the product
/// of CG reads only those); the full storage the SSOR and IC(0) preconditioners read is built
/// from them on first use ([`ReducedSpd::matrix`]). A copy of A_FF in full storage, its
/// symmetry check and then its upper triangle took 0.095 + 0.020 s at the 64³ Darcy system
/// (275 k unknowns, mostly the first touch of the copy's 118 MB), against CG iterations of
/// 0.19 s.
#[derive(Debug, Clone)]
pub struct ReducedSpd {
    /// Size of the full system.
    pub n: usize,
    /// Global index of each free unknown (increasing).
    pub free: Vec<usize>,
    /// K = A_FF: strict upper triangle and diagonal, in the order of `free`.
    upper: UpperTriangle,
    /// K in full storage, built from `upper` when first asked for.
    full: std::sync::OnceLock<CscMatrix>,
    /// Fixed unknowns: (global index, A_ii).
    fixed: Vec<(usize, f64)>,
    /// Entries of free rows in fixed columns: (local free row, global fixed column, A_if).
    coupling: Vec<(usize, usize, f64)>,
}

/// The worst asymmetric pair found: (|difference|, row, column, K_rc, K_cr) in global indices.
type Asymmetry = (f64, usize, usize, f64, f64);

impl ReducedSpd {
    /// Reduce `a` to the unknowns with `select[i]` (all when None). An error when a free
    /// column's rows are not strictly increasing (unsorted or repeated) or it stores no
    /// diagonal entry, when a fixed row has a zero or non-finite diagonal, or when K is not
    /// symmetric to 1e-10 relative to max |A_FF| (a transposed entry missing from the pattern
    /// counts as 0; the error names the pair that differs most).
    pub fn new(a: &CscMatrix, select: Option<&[bool]>) -> Result<Self> {
        let n = a.n;
        if let Some(s) = select {
            if s.len() != n {
                return Err(Error::invalid(
                    "ReducedSpd selection",
                    s.len(),
                    format!("one flag per unknown ({n})"),
                ));
            }
        }
        let sel = |i: usize| match select {
            None => true,
            Some(s) => s[i],
        };
        let mut off_diag = vec![false; n];
        let mut diag = vec![0.0; n];
        for j in (0..n).filter(|&j| sel(j)) {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[k];
                if !sel(i) {
                    continue;
                }
                if i == j {
                    diag[i] = a.values[k];
                } else if a.values[k] != 0.0 {
                    off_diag[i] = true;
                }
            }
        }
        let mut local = vec![usize::MAX; n];
        let mut free = Vec::new();
        let mut fixed = Vec::new();
        for i in (0..n).filter(|&i| sel(i)) {
            if off_diag[i] {
                local[i] = free.len();
                free.push(i);
            } else {
                if diag[i] == 0.0 || !diag[i].is_finite() {
                    return Err(Error::numerical(
                        "ReducedSpd",
                        format!(
                            "fixed row {i} has diagonal {:e}, expected non-zero",
                            diag[i]
                        ),
                    ));
                }
                fixed.push((i, diag[i]));
            }
        }
        let m = free.len();
        if m > u32::MAX as usize {
            return Err(Error::invalid(
                "ReducedSpd size",
                m,
                "at most 2^32 − 1 free unknowns (32-bit row indices)",
            ));
        }
        // The strict upper triangle and diagonal of K from the free columns of A. Each entry
        // below the diagonal is compared with its transpose, found in A's column of its row
        // by a cursor that only moves forward (the rows asked for in a column increase with
        // the column visited); `matched` counts, per column, the entries above the diagonal
        // whose transpose was found, so that those without one are looked for only in
        // columns where some are missing.
        let bound: usize = free
            .iter()
            .map(|&j| a.col_ptr[j + 1] - a.col_ptr[j])
            .sum::<usize>()
            .div_ceil(2);
        let mut col_ptr = Vec::with_capacity(m + 1);
        col_ptr.push(0);
        let mut rows = Vec::with_capacity(bound);
        let mut values = Vec::with_capacity(bound);
        let mut kdiag = vec![0.0; m];
        let mut cursor: Vec<usize> = a.col_ptr[..n].to_vec();
        let mut matched = vec![0usize; m];
        let mut max_abs = 0.0f64;
        let mut worst: Asymmetry = (0.0, 0, 0, 0.0, 0.0);
        for (lj, &j) in free.iter().enumerate() {
            let (s, e) = (a.col_ptr[j], a.col_ptr[j + 1]);
            let column = &a.row_idx[s..e];
            if column.windows(2).any(|w| w[0] >= w[1]) {
                return Err(Error::numerical(
                    "ReducedSpd",
                    format!("column {j}'s rows are not strictly increasing (unsorted or repeated)"),
                ));
            }
            if column.binary_search(&j).is_err() {
                return Err(Error::numerical(
                    "ReducedSpd",
                    format!("free column {j} stores no diagonal entry"),
                ));
            }
            for (&i, &v) in column.iter().zip(&a.values[s..e]) {
                let li = local[i];
                if li == usize::MAX {
                    continue;
                }
                max_abs = max_abs.max(v.abs());
                if li < lj {
                    rows.push(li as u32);
                    values.push(v);
                } else if li == lj {
                    kdiag[lj] = v;
                } else {
                    let end = a.col_ptr[i + 1];
                    let mut c = cursor[i];
                    while c < end && a.row_idx[c] < j {
                        c += 1;
                    }
                    let vt = if c < end && a.row_idx[c] == j {
                        matched[li] += 1;
                        c += 1;
                        a.values[c - 1]
                    } else {
                        0.0
                    };
                    cursor[i] = c;
                    if (v - vt).abs() > worst.0 {
                        worst = ((v - vt).abs(), i, j, v, vt);
                    }
                }
            }
            col_ptr.push(rows.len());
        }
        // Entries above the diagonal without a transpose in the pattern.
        for lj in 0..m {
            let (s, e) = (col_ptr[lj], col_ptr[lj + 1]);
            if matched[lj] == e - s {
                continue;
            }
            let j = free[lj];
            for (&li, &v) in rows[s..e].iter().zip(&values[s..e]) {
                let i = free[li as usize];
                let column = &a.row_idx[a.col_ptr[i]..a.col_ptr[i + 1]];
                if column.binary_search(&j).is_err() && v.abs() > worst.0 {
                    worst = (v.abs(), i, j, v, 0.0);
                }
            }
        }
        let tol = 1e-10 * max_abs;
        if worst.0 > tol {
            let (_, i, j, v, vt) = worst;
            return Err(Error::numerical(
                "ReducedSpd",
                format!("matrix not symmetric: K[{i},{j}] = {v:e} but K[{j},{i}] = {vt:e}"),
            ));
        }
        // Free rows in fixed columns.
        let mut coupling = Vec::new();
        for &(f, _) in &fixed {
            for k in a.col_ptr[f]..a.col_ptr[f + 1] {
                let i = a.row_idx[k];
                if local[i] != usize::MAX && a.values[k] != 0.0 {
                    coupling.push((local[i], f, a.values[k]));
                }
            }
        }
        Ok(ReducedSpd {
            n,
            free,
            upper: UpperTriangle {
                col_ptr,
                rows,
                values,
                diag: kdiag,
            },
            full: std::sync::OnceLock::new(),
            fixed,
            coupling,
        })
    }

    /// Number of fixed (eliminated) unknowns.
    pub fn fixed_count(&self) -> usize {
        self.fixed.len()
    }

    /// The diagonal of K.
    pub fn diagonal(&self) -> &[f64] {
        &self.upper.diag
    }

    /// K = A_FF in full storage (symmetric, rows sorted), built from the upper triangle on
    /// first use.
    pub fn matrix(&self) -> &CscMatrix {
        self.full.get_or_init(|| self.upper.to_full())
    }

    /// The preconditioner `kind` of K ([`build_preconditioner`]); Jacobi from the diagonal
    /// alone, without the full storage.
    pub fn preconditioner(
        &self,
        kind: PreconditionerKind,
        groups: Option<&[usize]>,
    ) -> Result<Box<dyn Preconditioner>> {
        match kind {
            PreconditionerKind::Jacobi => Ok(Box::new(Jacobi::from_diagonal(self.diagonal())?)),
            _ => build_preconditioner(self.matrix(), kind, groups),
        }
    }

    /// Group id of each free unknown: its global index divided by `block_size` (the vertex,
    /// for unknowns interleaved per vertex), for [`BlockJacobi::with_groups`].
    pub fn vertex_groups(&self, block_size: usize) -> Vec<usize> {
        self.free.iter().map(|&i| i / block_size.max(1)).collect()
    }

    /// Solve the selected rows of A y = t for the selected unknowns of y (length n each; the
    /// other entries of `y` are left alone and must not couple into the selected rows, i.e.
    /// the caller has moved their contribution into `t`). The free unknowns start from the
    /// values in `y`.
    pub fn solve(
        &self,
        t: &[f64],
        y: &mut [f64],
        pre: &dyn Preconditioner,
        params: &PcgParams,
    ) -> Result<PcgInfo> {
        if t.len() != self.n || y.len() != self.n {
            return Err(Error::invalid(
                "ReducedSpd vector length",
                format!("t {}, y {}", t.len(), y.len()),
                format!("{}", self.n),
            ));
        }
        for &(f, d) in &self.fixed {
            y[f] = t[f] / d;
        }
        let mut b: Vec<f64> = self.free.iter().map(|&i| t[i]).collect();
        for &(i, f, v) in &self.coupling {
            b[i] -= v * y[f];
        }
        let mut x: Vec<f64> = self.free.iter().map(|&i| y[i]).collect();
        let m = self.free.len();
        let info = pcg_with(
            m,
            |v, out| self.upper.mul_vec(v, out),
            &b,
            &mut x,
            pre,
            params,
        )?;
        for (&g, v) in self.free.iter().zip(&x) {
            y[g] = *v;
        }
        Ok(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 7-point Laplacian on an m³ grid of unknowns (h = 1), `comps` identical copies per grid
    /// point coupled by a small symmetric positive definite point matrix, interleaved per point:
    /// K = L ⊗ C with C = I + 0.3 (J − I) (eigenvalues 0.7 and 1 + 0.3 (comps − 1) > 0) is SPD.
    fn laplacian(m: usize, comps: usize) -> CscMatrix {
        let idx = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
        let n = m * m * m * comps;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        let c = |a: usize, b: usize| if a == b { 1.0 } else { 0.3 };
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    let me = idx(i, j, k);
                    let mut nb: Vec<(usize, f64)> = vec![(me, 6.0)];
                    let (i, j, k) = (i as isize, j as isize, k as isize);
                    for (di, dj, dk) in [
                        (-1, 0, 0),
                        (1, 0, 0),
                        (0, -1, 0),
                        (0, 1, 0),
                        (0, 0, -1),
                        (0, 0, 1),
                    ] {
                        let (a, b, cc) = (i + di, j + dj, k + dk);
                        let inside = |v: isize| v >= 0 && v < m as isize;
                        if inside(a) && inside(b) && inside(cc) {
                            nb.push((idx(a as usize, b as usize, cc as usize), -1.0));
                        }
                    }
                    nb.sort_by_key(|e| e.0);
                    for q in 0..comps {
                        for &(p, l) in &nb {
                            for r in 0..comps {
                                row_idx.push(p * comps + r);
                                values.push(l * c(r, q));
                            }
                        }
                        col_ptr.push(row_idx.len());
                    }
                }
            }
        }
        CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        }
    }

    fn exact(n: usize) -> Vec<f64> {
        (0..n).map(|i| (0.37 * i as f64).sin() + 0.1).collect()
    }

    fn residual(a: &CscMatrix, x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; a.n];
        a.mul_vec(x, &mut ax);
        let r: f64 = ax.iter().zip(b).map(|(u, v)| (u - v).powi(2)).sum();
        r.sqrt() / dot(b, b).sqrt()
    }

    #[test]
    fn upper_triangle_product_equals_the_full_product() {
        // The upper-triangle product adds the same terms as the full one in another order:
        // each y_i may differ by the rounding of its sum, at most n_terms · ε · Σ_j |K_ij x_j|
        // (the standard bound for recursive summation).
        let mut a = laplacian(5, 3);
        // A zero diagonal value (column 7), a diagonal missing from the pattern (column 11) and
        // a column with its rows in reverse order (column 20) must not break the product.
        for p in a.col_ptr[7]..a.col_ptr[8] {
            if a.row_idx[p] == 7 {
                a.values[p] = 0.0;
            }
        }
        let d = (a.col_ptr[11]..a.col_ptr[12])
            .find(|&p| a.row_idx[p] == 11)
            .unwrap();
        a.row_idx.remove(d);
        a.values.remove(d);
        for c in &mut a.col_ptr[12..] {
            *c -= 1;
        }
        let (s, e) = (a.col_ptr[20], a.col_ptr[21]);
        a.row_idx[s..e].reverse();
        a.values[s..e].reverse();
        let x: Vec<f64> = (0..a.n)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) / 17.0)
            .collect();
        let mut full = vec![0.0; a.n];
        symmetric_mul_vec(&a, &x, &mut full);
        let upper = UpperTriangle::new(&a).unwrap();
        let mut y = vec![f64::NAN; a.n];
        upper.mul_vec(&x, &mut y);
        for j in 0..a.n {
            let (s, e) = (a.col_ptr[j], a.col_ptr[j + 1]);
            let abs_sum: f64 = (s..e).map(|p| (a.values[p] * x[a.row_idx[p]]).abs()).sum();
            let bound = (e - s) as f64 * f64::EPSILON * abs_sum;
            assert!(
                (y[j] - full[j]).abs() <= bound,
                "row {j}: {} vs {} (bound {bound:e})",
                y[j],
                full[j]
            );
        }
    }

    /// PCG reaches the tolerance on a 3D Laplacian with a known solution x* (b = K x*
    /// constructed first): the true residual is below rel_tol (the recursive residual may
    /// drift from it by round-off only, ~1e-15 cond), and the error ‖x − x*‖ ≤ cond(K) · rel_tol ·
    /// ‖x*‖ with cond(K) ≤ 12/(2 − 2 cos(π/(m+1)))·(1.6/0.7) ≈ 480 for m = 10, 3 components.
    /// Iteration counts: block Jacobi (the exact 3×3 point block C ⊗ 6) needs fewer iterations
    /// than point Jacobi, whose M ignores C; SSOR and IC(0) (which contain the block and the
    /// neighbour couplings) fewer than block Jacobi.
    #[test]
    fn solves_a_laplacian_with_known_solution() {
        let (m, comps) = (10, 3);
        let a = laplacian(m, comps);
        let xs = exact(a.n);
        let mut b = vec![0.0; a.n];
        a.mul_vec(&xs, &mut b);
        let params = PcgParams {
            rel_tol: 1e-10,
            max_iterations: 1000,
        };
        let mut its = Vec::new();
        for kind in [
            PreconditionerKind::Jacobi,
            PreconditionerKind::BlockJacobi { block_size: 3 },
            PreconditionerKind::Ssor { omega: 1.0 },
            PreconditionerKind::Ic0,
        ] {
            let pre = build_preconditioner(&a, kind, None).unwrap();
            let mut x = vec![0.0; a.n];
            let info = pcg(&a, &b, &mut x, pre.as_ref(), &params).unwrap();
            let res = residual(&a, &x, &b);
            assert!(res <= 1.01e-10, "{kind:?}: true residual {res:e}");
            assert!(info.relative_residual <= 1e-10);
            let err = x
                .iter()
                .zip(&xs)
                .map(|(u, v)| (u - v).powi(2))
                .sum::<f64>()
                .sqrt()
                / dot(&xs, &xs).sqrt();
            assert!(err < 480.0 * 1e-10, "{kind:?}: error {err:e}");
            its.push(info.iterations);
        }
        logln!(
            "PCG iterations on the 10³×3 Laplacian (Jacobi, block Jacobi, SSOR, IC(0)): {its:?}"
        );
        assert!(
            its[3] < its[1],
            "IC(0) {} vs block Jacobi {}",
            its[3],
            its[1]
        );
        assert!(
            its[1] < its[0],
            "block Jacobi {} vs Jacobi {}",
            its[1],
            its[0]
        );
        assert!(
            its[2] < its[1],
            "SSOR {} vs block Jacobi {}",
            its[2],
            its[1]
        );
    }

    /// IC(0) of a tridiagonal matrix has no dropped fill: it is the exact Cholesky factor, and
    /// PCG converges in one iteration (to round-off).
    #[test]
    fn ic0_of_a_tridiagonal_matrix_is_exact() {
        // 1D Laplacian 20 × 20 (tridiagonal).
        let n: usize = 20;
        let mut col_ptr = vec![0];
        let (mut row_idx, mut values) = (Vec::new(), Vec::new());
        for j in 0..n {
            for i in j.saturating_sub(1)..(j + 2).min(n) {
                row_idx.push(i);
                values.push(if i == j { 2.0 } else { -1.0 });
            }
            col_ptr.push(row_idx.len());
        }
        let a = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let ic = Ic0::new(&a).unwrap();
        assert_eq!(ic.shift, 0.0, "an M-matrix needs no shift");
        let mut b = vec![0.0; n];
        a.mul_vec(&exact(n), &mut b);
        let mut x = vec![0.0; n];
        let params = PcgParams {
            rel_tol: 1e-12,
            max_iterations: 5,
        };
        let info = pcg(&a, &b, &mut x, &ic, &params).unwrap();
        assert_eq!(info.iterations, 1);
    }

    /// Too few iterations: an error naming the residual, not a panic or a silent result.
    #[test]
    fn non_convergence_is_an_error() {
        let a = laplacian(8, 1);
        let mut b = vec![0.0; a.n];
        a.mul_vec(&exact(a.n), &mut b);
        let pre = Jacobi::new(&a).unwrap();
        let mut x = vec![0.0; a.n];
        let params = PcgParams {
            rel_tol: 1e-12,
            max_iterations: 3,
        };
        let e = pcg(&a, &b, &mut x, &pre, &params).unwrap_err();
        assert!(e.to_string().contains("no convergence in 3"), "{e}");
    }

    /// An indefinite matrix (−K) breaks down at the first step (p·Kp < 0): an error.
    #[test]
    fn indefinite_matrix_is_a_breakdown_error() {
        let mut a = laplacian(4, 1);
        a.values.iter_mut().for_each(|v| *v = -*v);
        let b = vec![1.0; a.n];
        let pre = Jacobi::new(&laplacian(4, 1)).unwrap();
        let mut x = vec![0.0; a.n];
        let e = pcg(&a, &b, &mut x, &pre, &PcgParams::default()).unwrap_err();
        assert!(e.to_string().contains("breakdown"), "{e}");
        assert!(Jacobi::new(&a).is_err(), "negative diagonal refused");
    }

    /// The scaled form A = R K C of symmetric_solve's test (1D Laplacian, first row a
    /// Dirichlet row with diagonal 5): [`unscaled`] + [`ReducedSpd`] + PCG reproduce the
    /// Cholesky path of `SymmetricSolve` to cond · rel_tol (cond ≤ 4/(2 − 2 cos(π/12)) ≈ 59
    /// after scaling, bound taken as 100 · 1e-12).
    #[test]
    fn scaled_matrix_matches_symmetric_solve() {
        use vertebrox::solver::symmetric_solve::SymmetricSolve;
        let n: usize = 12;
        let (r, c): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| (1.0 + 0.3 * (i as f64).sin(), 2.0 + (i as f64 * 0.7).cos()))
            .unzip();
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            for i in j.saturating_sub(1)..(j + 2).min(n) {
                let kij = match (i, j) {
                    (0, 0) => 5.0,
                    (0, _) => 0.0,
                    _ if i == j => 2.0,
                    _ => -1.0,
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
        let mut y_ref = t.clone();
        SymmetricSolve::new(
            &a,
            &r,
            &c,
            vertebrox::solver::sparse_cholesky::Precision::Double,
        )
        .unwrap()
        .solve(&mut y_ref, &r)
        .unwrap();
        let red = ReducedSpd::new(&unscaled(&a, &r, &c), None).unwrap();
        assert_eq!(red.fixed_count(), 1);
        let tk: Vec<f64> = t.iter().zip(&r).map(|(v, ri)| v / ri).collect();
        let mut z = vec![0.0; n];
        let pre = Jacobi::new(red.matrix()).unwrap();
        let params = PcgParams {
            rel_tol: 1e-12,
            max_iterations: 100,
        };
        red.solve(&tk, &mut z, &pre, &params).unwrap();
        let scale = y_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let y = z[i] / c[i];
            assert!(
                (y - y_ref[i]).abs() <= 100.0 * 1e-12 * scale,
                "{i}: {y} vs {}",
                y_ref[i]
            );
        }
    }

    /// A 3×3 matrix in CSC from (row, column, value) triples, sorted by column then row.
    fn csc3(entries: &[(usize, usize, f64)]) -> CscMatrix {
        let mut e = entries.to_vec();
        e.sort_by_key(|&(i, j, _)| (j, i));
        let mut col_ptr = vec![0];
        for j in 0..3 {
            col_ptr.push(col_ptr[j] + e.iter().filter(|t| t.1 == j).count());
        }
        CscMatrix {
            n: 3,
            col_ptr,
            row_idx: e.iter().map(|t| t.0).collect(),
            values: e.iter().map(|t| t.2).collect(),
        }
    }

    /// The reduction's symmetry check passes symmetric matrices (also with entries below its
    /// tolerance that lack a transpose) and names the pair that differs: a value, an entry
    /// above the diagonal without its transpose, and one below. Its full storage built from
    /// the upper triangle is the matrix itself.
    #[test]
    fn symmetry_check_names_the_asymmetric_pair() {
        let diag = [(0, 0, 4.0), (1, 1, 4.0), (2, 2, 4.0)];
        let matrix = |extra: &[(usize, usize, f64)]| {
            let mut e = diag.to_vec();
            e.extend_from_slice(extra);
            csc3(&e)
        };
        let with = |extra: &[(usize, usize, f64)]| ReducedSpd::new(&matrix(extra), None);
        // A chain 0 – 1 – 2 (every row has an off-diagonal entry, so none is fixed).
        let chain = [(0, 1, -1.0), (1, 0, -1.0), (1, 2, -1.0), (2, 1, -1.0)];
        let and = |extra: &[(usize, usize, f64)]| {
            let mut e = chain.to_vec();
            e.extend_from_slice(extra);
            e
        };
        let symmetric = and(&[(0, 2, 0.5), (2, 0, 0.5)]);
        let red = with(&symmetric).unwrap();
        assert_eq!(red.fixed_count(), 0);
        let a = matrix(&symmetric);
        let full = red.matrix();
        assert_eq!(
            (&full.col_ptr, &full.row_idx, &full.values),
            (&a.col_ptr, &a.row_idx, &a.values)
        );
        assert_eq!(red.diagonal(), &[4.0, 4.0, 4.0]);
        // 1e-12 < tol = 1e-10 · 4: negligible, with or without a transpose.
        assert!(with(&and(&[(0, 2, 1e-12)])).is_ok());
        assert!(with(&and(&[(2, 0, 1e-12)])).is_ok());
        let message = |r: Result<ReducedSpd>| r.unwrap_err().to_string();
        let value = message(with(&[
            (0, 1, -1.0),
            (1, 0, -2.0),
            (1, 2, -1.0),
            (2, 1, -1.0),
        ]));
        assert!(value.contains("K[1,0] = -2e0 but K[0,1] = -1e0"), "{value}");
        let above = message(with(&and(&[(0, 2, 0.5)])));
        assert!(above.contains("K[0,2] = 5e-1 but K[2,0] = 0e0"), "{above}");
        let below = message(with(&and(&[(2, 0, 0.5)])));
        assert!(below.contains("K[2,0] = 5e-1 but K[0,2] = 0e0"), "{below}");

        // A repeated row (the assembly never stores one): refused, not summed.
        let mut repeated = matrix(&and(&[(0, 2, 0.5), (2, 0, 0.5)]));
        repeated.row_idx[1] = 0; // column 0 rows [0, 1, 2] -> [0, 0, 2]
        let e = message(ReducedSpd::new(&repeated, None));
        assert!(e.contains("not strictly increasing"), "{e}");
        // A free column without a stored diagonal: refused (K cannot be SPD).
        let no_diag = csc3(&[
            (0, 0, 4.0),
            (1, 1, 4.0),
            (0, 1, -1.0),
            (1, 0, -1.0),
            (1, 2, -1.0),
            (2, 1, -1.0),
        ]);
        let e = message(ReducedSpd::new(&no_diag, None));
        assert!(e.contains("free column 2 stores no diagonal entry"), "{e}");
    }

    /// Dirichlet rows as the assembly leaves them (row reduced to its diagonal 7.0, column
    /// kept: a non-symmetric A) on the 6³ Laplacian with 2 components; only the first
    /// component selected, the second decoupled by zeroing the cross terms. The reduced solve
    /// reproduces y* with A y* = t (t constructed from y*) to cond · rel_tol.
    #[test]
    fn dirichlet_rows_are_eliminated() {
        let mut a = laplacian(6, 2);
        // Decouple components (C = I): zero the cross-component entries.
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                if a.row_idx[k] % 2 != j % 2 {
                    a.values[k] = 0.0;
                }
            }
        }
        // Grid points 0..36 (the face i = 0) fixed for component 0.
        let fixed: Vec<usize> = (0..36).map(|p| 2 * p).collect();
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                let i = a.row_idx[k];
                if fixed.contains(&i) {
                    a.values[k] = if i == j { 7.0 } else { 0.0 };
                }
            }
        }
        let ys = exact(a.n);
        let mut t = vec![0.0; a.n];
        a.mul_vec(&ys, &mut t);
        let select: Vec<bool> = (0..a.n).map(|i| i % 2 == 0).collect();
        let red = ReducedSpd::new(&a, Some(&select)).unwrap();
        assert_eq!(red.fixed_count(), 36);
        assert_eq!(red.free.len(), 216 - 36);
        // The full storage built from the upper triangle is A_FF, entry by entry.
        let k = red.matrix();
        assert_eq!(k.n, red.free.len());
        for (lj, &j) in red.free.iter().enumerate() {
            let expected: Vec<(usize, f64)> = (a.col_ptr[j]..a.col_ptr[j + 1])
                .filter_map(|p| {
                    let li = red.free.binary_search(&a.row_idx[p]).ok()?;
                    Some((li, a.values[p]))
                })
                .collect();
            let got: Vec<(usize, f64)> = (k.col_ptr[lj]..k.col_ptr[lj + 1])
                .map(|p| (k.row_idx[p], k.values[p]))
                .collect();
            assert_eq!(got, expected, "column {j}");
        }
        let params = PcgParams {
            rel_tol: 1e-12,
            max_iterations: 500,
        };
        let groups = red.vertex_groups(2);
        for kind in [
            PreconditionerKind::Jacobi,
            PreconditionerKind::BlockJacobi { block_size: 2 },
            PreconditionerKind::Ssor { omega: 1.0 },
            PreconditionerKind::Ic0,
        ] {
            let pre = red.preconditioner(kind, Some(&groups)).unwrap();
            let mut y = vec![0.0; a.n];
            red.solve(&t, &mut y, pre.as_ref(), &params).unwrap();
            for i in (0..a.n).filter(|i| i % 2 == 0) {
                // cond of the 6³ Dirichlet Laplacian ≤ 12/(2 − 2cos(π/7)) ≈ 31.
                assert!(
                    (y[i] - ys[i]).abs() < 31.0 * 1e-12 * 20.0,
                    "{kind:?}, {i}: {} vs {}",
                    y[i],
                    ys[i]
                );
            }
            for i in (0..a.n).filter(|i| i % 2 == 1) {
                assert_eq!(y[i], 0.0, "unselected unknowns untouched");
            }
        }
        // Perturbing one free off-diagonal entry breaks the symmetry of K: reported.
        let p = a.position(72, 74).unwrap(); // grid points 36, 37: free
        let v = a.values[p];
        a.values[p] *= 1.5; // upper triangle (row < column)
        assert!(ReducedSpd::new(&a, Some(&select)).is_err());
        a.values[p] = v;
        let q = a.position(74, 72).unwrap();
        a.values[q] *= 1.5; // lower triangle
        assert!(ReducedSpd::new(&a, Some(&select)).is_err());
        a.values[q] = v;
        assert!(
            ReducedSpd::new(&a, Some(&select)).is_ok(),
            "restored: symmetric again"
        );
    }
}
