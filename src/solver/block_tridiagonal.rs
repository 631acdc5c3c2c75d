//! Exact LU of a block tridiagonal matrix (the block Thomas algorithm), for systems whose
//! unknowns form a chain of blocks of `bs`: block row i couples only with block rows i − 1, i
//! and i + 1 (a 1D column of stations, each with its (p, s) pair).
//!
//! With the blocks L_i (coupling to i − 1), D_i and U_i (to i + 1), the factorization is the
//! LU without pivoting across blocks (Golub & Van Loan, *Matrix Computations*, §4.5.1):
//! D'_0 = D_0, D'_i = D_i − L_i W_{i−1}, with W_i = D'_i⁻¹ U_i; solving is the forward sweep
//! z_i = D'_i⁻¹ (b_i − L_i z_{i−1}) and the backward sweep x_i = z_i − W_i x_{i+1}. It is the
//! block ILU(0) of such a matrix ([`super::block_ilu`], which drops no fill there) without the
//! general block-CSR machinery: no schedule, no column look-ups, fixed-size block kernels and
//! the closed-form inverse of 2×2 blocks. A singular or non-finite pivot block is an error,
//! never a NaN.
//!
//! Measured on the 1600-cell Buckley–Leverett column (1601 blocks of 2), per call: loading
//! the scaled blocks 10.6 µs, factorization 15 µs, solve 8.6 µs, residual 3.7 µs; the
//! factorization and the sweeps are chains of dependent operations, so their latency, not
//! the memory traffic, is what they cost.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::block_ilu::invert_small;
use super::csc_matrix::CscMatrix;
use crate::error::{Error, Result};

/// Largest block size with a compiled kernel (that of the flow systems: 1 or 2).
const MAX_BLOCK: usize = 5;

/// A block entry outside the source pattern.
const MISSING: u32 = u32::MAX;

/// The blocks and factors of a block tridiagonal matrix of a fixed pattern.
#[derive(Debug, Clone)]
pub struct BlockTridiagonal {
    bs: usize,
    nb: usize,
    /// For every entry of `blocks`, the CSC entry of the source pattern it holds
    /// ([`MISSING`]: none, a structural zero).
    gather: Vec<u32>,
    /// Entries of the source pattern.
    nnz: usize,
    /// The (scaled) matrix: per block row i the blocks L_i, D_i, U_i, each row-major bs×bs
    /// (L_0 and U_{nb−1} stay zero).
    blocks: Vec<f64>,
    /// D'_i⁻¹ per block row.
    inv: Vec<f64>,
    /// W_i = D'_i⁻¹ U_i per block row.
    w: Vec<f64>,
    /// Factorizations so far.
    pub factorizations: usize,
}

impl BlockTridiagonal {
    /// The solver for matrices of the pattern of `pattern` in blocks of `bs`, or None when
    /// the pattern is not block tridiagonal in its unknowns' order (an entry couples block
    /// rows more than one apart), `bs` does not divide its size, or `bs` exceeds the compiled
    /// kernels (5).
    pub fn new(pattern: &CscMatrix, bs: usize) -> Option<Self> {
        let n = pattern.n;
        if bs == 0 || bs > MAX_BLOCK || n == 0 || n % bs != 0 || u32::try_from(3 * n * bs).is_err()
        {
            return None;
        }
        let bb = bs * bs;
        let nb = n / bs;
        if u32::try_from(pattern.nnz()).is_err() {
            return None;
        }
        let mut gather = vec![MISSING; 3 * nb * bb];
        for j in 0..n {
            let bj = j / bs;
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                let i = pattern.row_idx[k];
                let bi = i / bs;
                // Slot 0: L (column block bi − 1), 1: D, 2: U (bi + 1).
                let slot = (bj + 1).checked_sub(bi).filter(|&s| s <= 2)?;
                gather[(3 * bi + slot) * bb + (i % bs) * bs + j % bs] = k as u32;
            }
        }
        Some(BlockTridiagonal {
            bs,
            nb,
            gather,
            nnz: pattern.nnz(),
            blocks: vec![0.0; 3 * nb * bb],
            inv: vec![0.0; nb * bb],
            w: vec![0.0; nb * bb],
            factorizations: 0,
        })
    }

    /// Block size.
    pub fn block_size(&self) -> usize {
        self.bs
    }

    /// Load the blocks of `D_r A D_x` (`a` of the pattern given to [`Self::new`], row scale
    /// `row_scale`, column scale `col_scale`) and factorize them. Errors on a pivot block that
    /// is singular relative to its entries or not finite (the factors are then unusable until
    /// the next factorization). Each block row is loaded as the elimination reaches it: the
    /// loads do not depend on the elimination's chain and run alongside it.
    pub fn factor_scaled(
        &mut self,
        a: &CscMatrix,
        row_scale: &[f64],
        col_scale: &[f64],
    ) -> Result<()> {
        assert_eq!(a.nnz(), self.nnz, "matrix of another pattern");
        assert_eq!(row_scale.len(), a.n, "row scale of another size");
        assert_eq!(col_scale.len(), a.n, "column scale of another size");
        self.factorizations += 1;
        match self.bs {
            1 => self.factor_fixed::<1>(a, row_scale, col_scale),
            2 => self.factor_2(a, row_scale, col_scale),
            3 => self.factor_fixed::<3>(a, row_scale, col_scale),
            4 => self.factor_fixed::<4>(a, row_scale, col_scale),
            _ => self.factor_fixed::<5>(a, row_scale, col_scale),
        }
    }

    /// Load block row `i` of D_r A D_x into `row` (its L, D and U blocks).
    #[inline(always)]
    fn load_row<const B: usize>(
        gather: &[u32],
        i: usize,
        a: &CscMatrix,
        row_scale: &[f64],
        col_scale: &[f64],
        row: &mut [f64],
    ) {
        let bb = B * B;
        let g = &gather[3 * i * bb..3 * (i + 1) * bb];
        for slot in 0..3 {
            for r in 0..B {
                for c in 0..B {
                    let t = slot * bb + r * B + c;
                    let k = g[t];
                    row[t] = if k == MISSING {
                        0.0
                    } else {
                        // Block column i − 1 + slot (present wherever an entry is).
                        let col = (i + slot - 1) * B + c;
                        row_scale[i * B + r] * a.values[k as usize] * col_scale[col]
                    };
                }
            }
        }
    }

    /// [`Self::factor_fixed`] for 2×2 blocks, written out: the recurrence is a chain of
    /// dependent operations (each pivot block needs the previous W), so its length is what
    /// the factorization costs. Here W_i = adj(D'_i) U_i / det D'_i, the adjugate product
    /// alongside the determinant's division rather than after it, and W_{i−1} in registers
    /// (1601 blocks, the 1600-cell column: 24 µs per factorization with the general
    /// kernel, 15 µs with this one).
    fn factor_2(&mut self, a: &CscMatrix, row_scale: &[f64], col_scale: &[f64]) -> Result<()> {
        let (mut w0, mut w1, mut w2, mut w3) = (0.0, 0.0, 0.0, 0.0);
        let rows = self.blocks.chunks_exact_mut(12);
        let factors = self.inv.chunks_exact_mut(4).zip(self.w.chunks_exact_mut(4));
        for (i, (row, (inv, w))) in rows.zip(factors).enumerate() {
            Self::load_row::<2>(&self.gather, i, a, row_scale, col_scale, row);
            let (l, dg, u) = (&row[..4], &row[4..8], &row[8..12]);
            let d0 = dg[0] - (l[0] * w0 + l[1] * w2);
            let d1 = dg[1] - (l[0] * w1 + l[1] * w3);
            let d2 = dg[2] - (l[2] * w0 + l[3] * w2);
            let d3 = dg[3] - (l[2] * w1 + l[3] * w3);
            let (p, q) = (d0 * d3, d1 * d2);
            let det = p - q;
            if !regular_2x2(p, q, det) {
                return Err(Error::numerical(
                    "block tridiagonal LU",
                    format!("singular or non-finite pivot block at block row {i}"),
                ));
            }
            let r = 1.0 / det;
            let a0 = d3 * u[0] - d1 * u[2];
            let a1 = d3 * u[1] - d1 * u[3];
            let a2 = d0 * u[2] - d2 * u[0];
            let a3 = d0 * u[3] - d2 * u[1];
            inv.copy_from_slice(&[d3 * r, -d1 * r, -d2 * r, d0 * r]);
            (w0, w1, w2, w3) = (a0 * r, a1 * r, a2 * r, a3 * r);
            w.copy_from_slice(&[w0, w1, w2, w3]);
        }
        Ok(())
    }

    fn factor_fixed<const B: usize>(
        &mut self,
        a: &CscMatrix,
        row_scale: &[f64],
        col_scale: &[f64],
    ) -> Result<()> {
        let bb = B * B;
        let mut w_prev = [0.0f64; 25];
        let rows = self.blocks.chunks_exact_mut(3 * bb);
        let factors = self
            .inv
            .chunks_exact_mut(bb)
            .zip(self.w.chunks_exact_mut(bb));
        for (i, (row, (inv, w))) in rows.zip(factors).enumerate() {
            Self::load_row::<B>(&self.gather, i, a, row_scale, col_scale, row);
            let row = &*row;
            let (l, rest) = row.split_at(bb);
            let (diag, u) = rest.split_at(bb);
            // D'_i = D_i − L_i W_{i−1} (W_{−1} = 0).
            let mut d = [0.0f64; 25];
            for r in 0..B {
                for c in 0..B {
                    let mut s = diag[r * B + c];
                    for k in 0..B {
                        s -= l[r * B + k] * w_prev[k * B + c];
                    }
                    d[r * B + c] = s;
                }
            }
            if !invert::<B>(&d[..bb], inv) {
                return Err(Error::numerical(
                    "block tridiagonal LU",
                    format!("singular or non-finite pivot block at block row {i}"),
                ));
            }
            // W_i = D'_i⁻¹ U_i.
            for r in 0..B {
                for c in 0..B {
                    let mut s = 0.0;
                    for k in 0..B {
                        s += inv[r * B + k] * u[k * B + c];
                    }
                    w[r * B + c] = s;
                }
            }
            w_prev[..bb].copy_from_slice(w);
        }
        Ok(())
    }

    /// x = A⁻¹ b with the factors of the last successful [`Self::factor_scaled`].
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        match self.bs {
            1 => self.solve_fixed::<1>(b, x),
            2 => self.solve_fixed::<2>(b, x),
            3 => self.solve_fixed::<3>(b, x),
            4 => self.solve_fixed::<4>(b, x),
            _ => self.solve_fixed::<5>(b, x),
        }
    }

    fn solve_fixed<const B: usize>(&self, b: &[f64], x: &mut [f64]) {
        let bb = B * B;
        assert_eq!(b.len(), self.nb * B, "right-hand side of another size");
        assert_eq!(x.len(), self.nb * B, "solution of another size");
        // Forward: z_i = D'_i⁻¹ (b_i − L_i z_{i−1}) (z_{−1} = 0), into x.
        let mut z = [0.0f64; 5];
        let rows = self
            .blocks
            .chunks_exact(3 * bb)
            .zip(self.inv.chunks_exact(bb));
        for ((row, inv), (bi, xi)) in rows.zip(b.chunks_exact(B).zip(x.chunks_exact_mut(B))) {
            let l = &row[..bb];
            let mut t = [0.0f64; 5];
            for r in 0..B {
                let mut s = bi[r];
                for k in 0..B {
                    s -= l[r * B + k] * z[k];
                }
                t[r] = s;
            }
            for r in 0..B {
                let mut s = 0.0;
                for k in 0..B {
                    s += inv[r * B + k] * t[k];
                }
                xi[r] = s;
                z[r] = s;
            }
        }
        // Backward: x_i = z_i − W_i x_{i+1}.
        let mut next = [0.0f64; 5];
        next[..B].copy_from_slice(&x[(self.nb - 1) * B..]);
        for (w, xi) in self
            .w
            .chunks_exact(bb)
            .zip(x.chunks_exact_mut(B))
            .rev()
            .skip(1)
        {
            for r in 0..B {
                let mut s = xi[r];
                for k in 0..B {
                    s -= w[r * B + k] * next[k];
                }
                xi[r] = s;
            }
            next[..B].copy_from_slice(xi);
        }
    }

    /// ‖b − A x‖₂ with the blocks of the last factorization (A = D_r A D_x there).
    pub fn residual_norm(&self, x: &[f64], b: &[f64]) -> f64 {
        match self.bs {
            1 => self.residual_fixed::<1>(x, b),
            2 => self.residual_fixed::<2>(x, b),
            3 => self.residual_fixed::<3>(x, b),
            4 => self.residual_fixed::<4>(x, b),
            _ => self.residual_fixed::<5>(x, b),
        }
    }

    fn residual_fixed<const B: usize>(&self, x: &[f64], b: &[f64]) -> f64 {
        let bb = B * B;
        assert_eq!(b.len(), self.nb * B, "right-hand side of another size");
        assert_eq!(x.len(), self.nb * B, "solution of another size");
        let mut sum = 0.0;
        for (i, (row, bi)) in self
            .blocks
            .chunks_exact(3 * bb)
            .zip(b.chunks_exact(B))
            .enumerate()
        {
            // Block columns i − 1, i, i + 1 where they exist.
            let first = if i == 0 { 1 } else { 0 };
            let last = if i + 1 == self.nb { 2 } else { 3 };
            let mut v = [0.0f64; 5];
            v[..B].copy_from_slice(bi);
            for slot in first..last {
                let blk = &row[slot * bb..(slot + 1) * bb];
                let xj = &x[(i + slot - 1) * B..(i + slot) * B];
                for r in 0..B {
                    for c in 0..B {
                        v[r] -= blk[r * B + c] * xj[c];
                    }
                }
            }
            sum += v[..B].iter().map(|t| t * t).sum::<f64>();
        }
        sum.sqrt()
    }
}

/// A 2×2 block with the products p = a₀₀a₁₁ and q = a₀₁a₁₀ of its determinant det = p − q is
/// regular unless det is cancellation noise of p and q (as Gauss–Jordan elimination's second
/// pivot against 1e-14 of the block); NaN and infinite entries fail the test too.
#[inline(always)]
fn regular_2x2(p: f64, q: f64, det: f64) -> bool {
    det.abs() > 1e-14 * (p.abs() + q.abs())
}

/// Inverse of a `B`×`B` block: closed form for 1×1 and 2×2, [`invert_small`] (Gauss–Jordan
/// elimination with partial pivoting) otherwise. False when the
/// block is singular relative to its entries or not finite.
#[inline(always)]
fn invert<const B: usize>(a: &[f64], inv: &mut [f64]) -> bool {
    match B {
        1 => {
            let v = a[0];
            if !(v != 0.0 && v.is_finite()) {
                return false;
            }
            inv[0] = 1.0 / v;
            true
        }
        2 => {
            let [a00, a01, a10, a11] = [a[0], a[1], a[2], a[3]];
            let (p, q) = (a00 * a11, a01 * a10);
            let det = p - q;
            if !regular_2x2(p, q, det) {
                return false;
            }
            let r = 1.0 / det;
            inv[0] = a11 * r;
            inv[1] = -a01 * r;
            inv[2] = -a10 * r;
            inv[3] = a00 * r;
            true
        }
        _ => invert_small(a, inv, B),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::SplitMix64;

    /// A dense block tridiagonal matrix of `nb` blocks of `bs` (diagonally weighted so that
    /// no pivot block is near singular) and its CSC form.
    fn chain(nb: usize, bs: usize, rng: &mut SplitMix64) -> (Vec<f64>, CscMatrix) {
        let n = nb * bs;
        let mut dense = vec![0.0; n * n];
        for i in 0..nb {
            for j in i.saturating_sub(1)..(i + 2).min(nb) {
                for r in 0..bs {
                    for c in 0..bs {
                        let mut v = rng.next_symmetric();
                        if i == j && r == c {
                            v += 4.0;
                        }
                        dense[(i * bs + r) * n + j * bs + c] = v;
                    }
                }
            }
        }
        (dense.clone(), csc_of(&dense, n))
    }

    fn csc_of(dense: &[f64], n: usize) -> CscMatrix {
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if dense[i * n + j] != 0.0 {
                    row_idx.push(i);
                    values.push(dense[i * n + j]);
                }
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

    /// The solve reproduces a known x to round-off (the factorization is exact: block
    /// tridiagonal matrices have no fill), for every compiled block size, scaled and not.
    #[test]
    fn solves_block_tridiagonal_systems_exactly() {
        let mut rng = SplitMix64::new(5);
        for bs in 1..=5 {
            for nb in [1, 2, 7] {
                let (_, a) = chain(nb, bs, &mut rng);
                let n = nb * bs;
                let x_true: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin() + 0.5).collect();
                let mut b = vec![0.0; n];
                a.mul_vec(&x_true, &mut b);
                let mut t = BlockTridiagonal::new(&a, bs).expect("block tridiagonal");
                let ones = vec![1.0; n];
                t.factor_scaled(&a, &ones, &ones).unwrap();
                let mut x = vec![0.0; n];
                t.solve(&b, &mut x);
                // Diagonally dominant blocks (condition number O(1)): round-off of a few ulps
                // per sweep.
                for (u, v) in x.iter().zip(&x_true) {
                    assert!((u - v).abs() < 1e-13, "bs {bs} nb {nb}: {u} vs {v}");
                }
                assert!(t.residual_norm(&x, &b) < 1e-13, "bs {bs} nb {nb}");
                // Scaled: D_r A D_x y = D_r b has the solution y = D_x⁻¹ x.
                let rs: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32 % 5 - 2)).collect();
                let cs: Vec<f64> = (0..n).map(|i| 10f64.powi(2 - i as i32 % 3)).collect();
                t.factor_scaled(&a, &rs, &cs).unwrap();
                let rb: Vec<f64> = b.iter().zip(&rs).map(|(v, s)| v * s).collect();
                let mut y = vec![0.0; n];
                t.solve(&rb, &mut y);
                for ((yi, ci), xi) in y.iter().zip(&cs).zip(&x_true) {
                    assert!(
                        (yi * ci - xi).abs() < 1e-12 * xi.abs().max(1.0),
                        "bs {bs} nb {nb} scaled"
                    );
                }
            }
        }
    }

    /// Patterns it cannot factor exactly are refused: an entry two block rows away, a block
    /// size that does not divide the size, block sizes without a kernel.
    #[test]
    fn refuses_other_patterns() {
        let mut rng = SplitMix64::new(9);
        let (mut dense, a) = chain(4, 2, &mut rng);
        assert!(BlockTridiagonal::new(&a, 2).is_some());
        assert!(
            BlockTridiagonal::new(&a, 3).is_none(),
            "3 does not divide 8"
        );
        // In blocks of 1 the 2×2 blocks' corners couple unknowns up to 3 apart.
        assert!(BlockTridiagonal::new(&a, 1).is_none());
        assert!(BlockTridiagonal::new(&a, 8).is_none(), "no kernel for 8");
        dense[8 + 5] = 1.0; // row 1 (block 0) couples column 5 (block 2)
        assert!(BlockTridiagonal::new(&csc_of(&dense, 8), 2).is_none());
    }

    /// A singular pivot block (here the first, rank one) and a NaN are errors.
    #[test]
    fn singular_or_nan_pivot_is_an_error() {
        let mut rng = SplitMix64::new(3);
        let (mut dense, _) = chain(3, 2, &mut rng);
        let n = 6;
        dense[0] = 1.0;
        dense[1] = 2.0;
        dense[n] = 2.0;
        dense[n + 1] = 4.0;
        let a = csc_of(&dense, n);
        let mut t = BlockTridiagonal::new(&a, 2).unwrap();
        let ones = vec![1.0; n];
        let e = t.factor_scaled(&a, &ones, &ones).unwrap_err();
        assert!(e.to_string().contains("block row 0"), "{e}");
        let (_, mut a) = chain(3, 2, &mut rng);
        let mut t = BlockTridiagonal::new(&a, 2).unwrap();
        a.values[4] = f64::NAN;
        assert!(t.factor_scaled(&a, &ones, &ones).is_err());
    }

    /// The closed-form 2×2 inverse agrees with Gauss–Jordan elimination to round-off and
    /// refuses what it refuses (two equal rows; a zero column).
    #[test]
    fn two_by_two_inverse_agrees_with_gauss_jordan() {
        let mut rng = SplitMix64::new(17);
        for trial in 0..200 {
            let mut a: Vec<f64> = (0..4).map(|_| rng.next_symmetric()).collect();
            if trial % 7 == 0 {
                a[0] *= 1e-6;
            }
            if trial == 3 {
                a[2] = a[0];
                a[3] = a[1];
            }
            if trial == 5 {
                a[0] = 0.0;
                a[2] = 0.0;
            }
            let (mut closed, mut gj) = ([0.0; 4], [0.0; 4]);
            let ok = invert::<2>(&a, &mut closed);
            assert_eq!(ok, invert_small(&a, &mut gj, 2), "trial {trial}");
            if ok {
                let cond = closed.iter().fold(0.0f64, |m, v| m.max(v.abs()))
                    * a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (c, g) in closed.iter().zip(&gj) {
                    // Both backward stable: they differ by O(cond · ε) relative to the inverse.
                    assert!(
                        (c - g).abs()
                            <= 1e-14 * cond * gj.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                        "trial {trial}: {c} vs {g}"
                    );
                }
            }
        }
    }
}
