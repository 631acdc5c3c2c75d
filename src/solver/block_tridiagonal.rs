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
//! the closed-form inverse of 2×2 blocks; 2×2 blocks (the two-fluid column) are eliminated
//! from both ends at once (see `factor_2`). A singular or non-finite pivot block is an error,
//! never a NaN.
//!
//! The factorization and the sweeps are chains of dependent operations, so their latency is
//! what they cost. Measured on the 1600-cell Buckley–Leverett column (1601 blocks of 2), per
//! call, alternating builds: the block ILU(0) set-up with its scaled block rows 25 µs and
//! its solve 19 µs before; here, first loading then factorizing from one end 10.6 + 24 µs
//! (the generic 2×2 kernel), 10.6 + 15 µs (written out), loads interleaved with the
//! elimination 14.8 µs, from both ends with the scaled loads 16.6 µs, unscaled 9.5 µs; the
//! solve 8.6 µs from one end, 5.4 µs from both; the residual check 3.7 µs.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::block_ilu::invert_small;
use super::csc_matrix::CscMatrix;
use crate::error::{Error, Result};

/// Largest block size with a compiled kernel (the flow systems have 1 or 2).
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
    /// The matrix of the last factorization: per block row i the blocks L_i, D_i, U_i, each
    /// row-major bs×bs (L_0 and U_{nb−1} stay zero).
    blocks: Vec<f64>,
    /// The inverse pivot block of each block row: D'_i⁻¹ (one-sided kernel; for 2×2 blocks,
    /// twisted, D'_i⁻¹ above the middle row m, E'_i⁻¹ below it and M⁻¹ at it).
    inv: Vec<f64>,
    /// The eliminated coupling of each block row: W_i = D'_i⁻¹ U_i (for 2×2 blocks above m;
    /// below m V_i = E'_i⁻¹ L_i, at m zero).
    w: Vec<f64>,
    /// Successful factorizations so far.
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
                if i >= n {
                    return None; // not a square pattern of size n
                }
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

    /// Load the blocks of `a` (of the pattern given to [`Self::new`]) and factorize them.
    /// Errors on a pivot block that is singular relative to its entries or not finite (the
    /// factors are then unusable until the next factorization). Each block row is loaded as
    /// the elimination reaches it: the loads do not depend on the elimination's chain and run
    /// alongside it.
    ///
    /// A system scaled by diagonal matrices, D_r A D_x, needs no factorization of its own
    /// for blocks of 1 and 2: the block LU without pivoting across blocks commutes with
    /// diagonal scaling (its blocks and factors are those of A scaled, entry by entry, so
    /// their relative rounding is the same, and the closed-form pivot tests of 1×1 and 2×2
    /// blocks are invariant), so it is solved as A z = D_r⁻¹ b, y = D_x⁻¹ z. (Blocks of 3 to
    /// 5 are inverted by Gauss–Jordan elimination with partial pivoting, whose pivot choice
    /// and test are not scaling-invariant.) Loading the scaled entries instead took 16.6
    /// rather than 9.5 µs per factorization of the 1600-cell column.
    ///
    /// # Panics
    /// When `a` has another size or number of entries than the pattern (a programming error;
    /// a pattern of the same size and count with other rows is not detected).
    pub fn factor(&mut self, a: &CscMatrix) -> Result<()> {
        assert_eq!(a.n, self.nb * self.bs, "matrix of another size");
        assert_eq!(a.nnz(), self.nnz, "matrix of another pattern");
        let result = match self.bs {
            1 => self.factor_fixed::<1>(a),
            2 => self.factor_2(a),
            3 => self.factor_fixed::<3>(a),
            4 => self.factor_fixed::<4>(a),
            _ => self.factor_fixed::<5>(a),
        };
        self.factorizations += usize::from(result.is_ok());
        result
    }

    /// Load block row `i` of `a` into `row` (its L, D and U blocks).
    #[inline(always)]
    fn load_row<const B: usize>(gather: &[u32], i: usize, a: &CscMatrix, row: &mut [f64]) {
        let g = &gather[3 * i * B * B..3 * (i + 1) * B * B];
        for (v, &k) in row.iter_mut().zip(g) {
            *v = if k == MISSING {
                0.0
            } else {
                a.values[k as usize]
            };
        }
    }

    /// [`Self::factor_fixed`] for 2×2 blocks, written out and twisted: the recurrence is a
    /// chain of dependent operations (each pivot block needs the previous one), so its
    /// length is what the factorization costs. Here it runs from both ends at once, two
    /// independent chains the processor overlaps, to meet at the middle block row m = ⌊nb/2⌋
    /// (the twisted, or "burn at both ends", factorization; e.g. Meurant, SIAM J. Matrix
    /// Anal. Appl. 13, 1992): above m as in the module docs, D'_i = D_i − L_i W_{i−1} and
    /// W_i = D'_i⁻¹ U_i; below m from the last row up, E'_i = D_i − U_i V_{i+1} and
    /// V_i = E'_i⁻¹ L_i; at m, M = D_m − L_m W_{m−1} − U_m V_{m+1}. Each W (or V) as
    /// adj(D') U / det D', the adjugate product alongside the determinant's division rather
    /// than after it. 1601 blocks (the 1600-cell column), per factorization: 24 µs with the
    /// general kernel, 15 µs written out and from one end, 9.5 µs twisted.
    fn factor_2(&mut self, a: &CscMatrix) -> Result<()> {
        let nb = self.nb;
        let m = nb / 2;
        let (gather, blocks) = (&self.gather, &mut self.blocks);
        let (inv, w) = (&mut self.inv, &mut self.w);
        let singular = |i: usize| {
            Error::numerical(
                "block tridiagonal LU",
                format!("singular or non-finite pivot block at block row {i}"),
            )
        };
        // W_{i−1} of the upper chain, V_{j+1} of the lower one.
        let (mut w_up, mut v_down) = ([0.0f64; 4], [0.0f64; 4]);
        for t in 0..m {
            let i = t;
            let row = &mut blocks[12 * i..12 * i + 12];
            Self::load_row::<2>(gather, i, a, row);
            let d = minus_product_2(&row[4..8], &row[..4], &w_up);
            let (di, wi) = eliminate_2(&d, &row[8..12]).ok_or_else(|| singular(i))?;
            inv[4 * i..4 * i + 4].copy_from_slice(&di);
            w[4 * i..4 * i + 4].copy_from_slice(&wi);
            w_up = wi;
            let j = nb - 1 - t;
            if j > m {
                let row = &mut blocks[12 * j..12 * j + 12];
                Self::load_row::<2>(gather, j, a, row);
                let e = minus_product_2(&row[4..8], &row[8..12], &v_down);
                let (ej, vj) = eliminate_2(&e, &row[..4]).ok_or_else(|| singular(j))?;
                inv[4 * j..4 * j + 4].copy_from_slice(&ej);
                w[4 * j..4 * j + 4].copy_from_slice(&vj);
                v_down = vj;
            }
        }
        let row = &mut blocks[12 * m..12 * m + 12];
        Self::load_row::<2>(gather, m, a, row);
        // Absent neighbours leave w_up or v_down zero (and their blocks are zero).
        let d = minus_product_2(&row[4..8], &row[..4], &w_up);
        let d = minus_product_2(&d, &row[8..12], &v_down);
        let (dm, _) = eliminate_2(&d, &[0.0; 4]).ok_or_else(|| singular(m))?;
        inv[4 * m..4 * m + 4].copy_from_slice(&dm);
        w[4 * m..4 * m + 4].fill(0.0);
        Ok(())
    }

    /// The solve with the twisted factors of [`Self::factor_2`]: forward from both ends to
    /// the middle row (z_i = D'_i⁻¹ (b_i − L_i z_{i−1}) above it, z_j = E'_j⁻¹ (b_j −
    /// U_j z_{j+1}) below), x_m there, and back out to both ends (x_i = z_i − W_i x_{i+1},
    /// x_j = z_j − V_j x_{j−1}).
    fn solve_2(&self, b: &[f64], x: &mut [f64]) {
        let nb = self.nb;
        assert_eq!(b.len(), 2 * nb, "right-hand side of another size");
        assert_eq!(x.len(), 2 * nb, "solution of another size");
        let m = nb / 2;
        let (blocks, inv, w) = (&self.blocks, &self.inv, &self.w);
        let (mut z_up, mut z_down) = ([0.0f64; 2], [0.0f64; 2]);
        for t in 0..m {
            let i = t;
            let y = minus_apply_2(&b[2 * i..2 * i + 2], &blocks[12 * i..12 * i + 4], &z_up);
            z_up = apply_2(&inv[4 * i..4 * i + 4], &y);
            x[2 * i..2 * i + 2].copy_from_slice(&z_up);
            let j = nb - 1 - t;
            if j > m {
                let u = &blocks[12 * j + 8..12 * j + 12];
                let y = minus_apply_2(&b[2 * j..2 * j + 2], u, &z_down);
                z_down = apply_2(&inv[4 * j..4 * j + 4], &y);
                x[2 * j..2 * j + 2].copy_from_slice(&z_down);
            }
        }
        let row = &blocks[12 * m..12 * m + 12];
        let y = minus_apply_2(&b[2 * m..2 * m + 2], &row[..4], &z_up);
        let y = minus_apply_2(&y, &row[8..12], &z_down);
        let xm = apply_2(&inv[4 * m..4 * m + 4], &y);
        x[2 * m..2 * m + 2].copy_from_slice(&xm);
        let (mut x_up, mut x_down) = (xm, xm);
        for t in 1..=m {
            let i = m - t;
            x_up = minus_apply_2(&x[2 * i..2 * i + 2], &w[4 * i..4 * i + 4], &x_up);
            x[2 * i..2 * i + 2].copy_from_slice(&x_up);
            let j = m + t;
            if j < nb {
                x_down = minus_apply_2(&x[2 * j..2 * j + 2], &w[4 * j..4 * j + 4], &x_down);
                x[2 * j..2 * j + 2].copy_from_slice(&x_down);
            }
        }
    }

    fn factor_fixed<const B: usize>(&mut self, a: &CscMatrix) -> Result<()> {
        let bb = B * B;
        let mut w_prev = [0.0f64; 25];
        let rows = self.blocks.chunks_exact_mut(3 * bb);
        let factors = self
            .inv
            .chunks_exact_mut(bb)
            .zip(self.w.chunks_exact_mut(bb));
        for (i, (row, (inv, w))) in rows.zip(factors).enumerate() {
            Self::load_row::<B>(&self.gather, i, a, row);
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

    /// x = A⁻¹ b with the factors of the last successful [`Self::factor`].
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        match self.bs {
            1 => self.solve_fixed::<1>(b, x),
            2 => self.solve_2(b, x),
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

    /// ‖D (b − A x)‖₂ with the matrix of the last factorization and the row weights `d`
    /// (the residual of the scaled system D A D_x y = D b at y = D_x⁻¹ x).
    pub fn residual_norm(&self, x: &[f64], b: &[f64], d: &[f64]) -> f64 {
        assert_eq!(d.len(), self.nb * self.bs, "row weights of another size");
        match self.bs {
            1 => self.residual_fixed::<1>(x, b, d),
            2 => self.residual_fixed::<2>(x, b, d),
            3 => self.residual_fixed::<3>(x, b, d),
            4 => self.residual_fixed::<4>(x, b, d),
            _ => self.residual_fixed::<5>(x, b, d),
        }
    }

    fn residual_fixed<const B: usize>(&self, x: &[f64], b: &[f64], d: &[f64]) -> f64 {
        let bb = B * B;
        assert_eq!(b.len(), self.nb * B, "right-hand side of another size");
        assert_eq!(x.len(), self.nb * B, "solution of another size");
        let mut sum = 0.0;
        for (i, ((row, bi), di)) in self
            .blocks
            .chunks_exact(3 * bb)
            .zip(b.chunks_exact(B))
            .zip(d.chunks_exact(B))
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
            sum += v[..B]
                .iter()
                .zip(di)
                .map(|(t, w)| (t * w) * (t * w))
                .sum::<f64>();
        }
        sum.sqrt()
    }
}

/// d − l w for row-major 2×2 blocks.
#[inline(always)]
fn minus_product_2(d: &[f64], l: &[f64], w: &[f64; 4]) -> [f64; 4] {
    [
        d[0] - (l[0] * w[0] + l[1] * w[2]),
        d[1] - (l[0] * w[1] + l[1] * w[3]),
        d[2] - (l[2] * w[0] + l[3] * w[2]),
        d[3] - (l[2] * w[1] + l[3] * w[3]),
    ]
}

/// (d⁻¹, d⁻¹ u) of a 2×2 pivot block d, the product as adj(d) u / det d; None when d is
/// singular ([`regular_2x2`]).
#[inline(always)]
fn eliminate_2(d: &[f64; 4], u: &[f64]) -> Option<([f64; 4], [f64; 4])> {
    let (p, q) = (d[0] * d[3], d[1] * d[2]);
    let det = p - q;
    if !regular_2x2(p, q, det) {
        return None;
    }
    let r = 1.0 / det;
    let a = [
        d[3] * u[0] - d[1] * u[2],
        d[3] * u[1] - d[1] * u[3],
        d[0] * u[2] - d[2] * u[0],
        d[0] * u[3] - d[2] * u[1],
    ];
    Some((
        [d[3] * r, -d[1] * r, -d[2] * r, d[0] * r],
        [a[0] * r, a[1] * r, a[2] * r, a[3] * r],
    ))
}

/// b − l z for a row-major 2×2 block l.
#[inline(always)]
fn minus_apply_2(b: &[f64], l: &[f64], z: &[f64; 2]) -> [f64; 2] {
    [
        b[0] - (l[0] * z[0] + l[1] * z[1]),
        b[1] - (l[2] * z[0] + l[3] * z[1]),
    ]
}

/// a y for a row-major 2×2 block a.
#[inline(always)]
fn apply_2(a: &[f64], y: &[f64; 2]) -> [f64; 2] {
    [a[0] * y[0] + a[1] * y[1], a[2] * y[0] + a[3] * y[1]]
}

/// A 2×2 block with the products p = a₀₀a₁₁ and q = a₀₁a₁₀ of its determinant det = p − q is
/// regular unless det is cancellation noise of p and q (as Gauss–Jordan elimination's second
/// pivot against 1e-14 of the block); NaN and infinite entries fail the test too.
#[inline(always)]
fn regular_2x2(p: f64, q: f64, det: f64) -> bool {
    det.abs() > 1e-14 * (p.abs() + q.abs())
}

/// Inverse of a `B`×`B` block of the one-sided kernel (blocks of 1, 3, 4 and 5; 2×2 blocks
/// go through [`eliminate_2`]): closed form for 1×1, [`invert_small`] (Gauss–Jordan
/// elimination with partial pivoting) otherwise. False when the block is singular relative
/// to its entries or not finite.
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
        chain_with(nb, bs, rng, false)
    }

    /// [`chain`], with `sparse` about a third of the off-diagonal entries zero (structural
    /// zeros inside the blocks, absent from the CSC pattern). Off-diagonal entries in
    /// [−1, 1), at most 3 bs − 1 per row, and a diagonal of 3 bs + 1 ± 1: strictly
    /// diagonally dominant, so every pivot block is regular and well-conditioned.
    fn chain_with(
        nb: usize,
        bs: usize,
        rng: &mut SplitMix64,
        sparse: bool,
    ) -> (Vec<f64>, CscMatrix) {
        let n = nb * bs;
        let mut dense = vec![0.0; n * n];
        for i in 0..nb {
            for j in i.saturating_sub(1)..(i + 2).min(nb) {
                for r in 0..bs {
                    for c in 0..bs {
                        let mut v = rng.next_symmetric();
                        if i == j && r == c {
                            v += 3.0 * bs as f64 + 1.0;
                        } else if sparse && rng.next_u64() % 3 == 0 {
                            v = 0.0;
                        }
                        dense[(i * bs + r) * n + j * bs + c] = v;
                    }
                }
            }
        }
        (dense.clone(), csc_of(&dense, n))
    }

    fn csc_of(dense: &[f64], n: usize) -> CscMatrix {
        CscMatrix::from_dense(n, dense)
    }

    /// The solve reproduces a known x to round-off (the factorization is exact: block
    /// tridiagonal matrices have no fill), for every compiled block size (2: the twisted
    /// kernel, at odd and even block counts), with full blocks and with structural zeros
    /// inside them; the weighted residual norm.
    #[test]
    fn solves_block_tridiagonal_systems_exactly() {
        let mut rng = SplitMix64::new(5);
        for (bs, nb, sparse) in (1..=5)
            .flat_map(|bs| [1, 2, 3, 7, 8].map(|nb| (bs, nb)))
            .flat_map(|(bs, nb)| [false, true].map(|sparse| (bs, nb, sparse)))
        {
            let (_, a) = chain_with(nb, bs, &mut rng, sparse);
            let n = nb * bs;
            let x_true: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin() + 0.5).collect();
            let mut b = vec![0.0; n];
            a.mul_vec(&x_true, &mut b);
            let mut t = BlockTridiagonal::new(&a, bs).expect("block tridiagonal");
            t.factor(&a).unwrap();
            let mut x = vec![0.0; n];
            t.solve(&b, &mut x);
            // Strictly diagonally dominant (condition number O(1)): round-off of a few
            // ulps per sweep.
            for (u, v) in x.iter().zip(&x_true) {
                assert!((u - v).abs() < 1e-13, "bs {bs} nb {nb}: {u} vs {v}");
            }
            let ones = vec![1.0; n];
            assert!(t.residual_norm(&x, &b, &ones) < 1e-13, "bs {bs} nb {nb}");
            // The weighted residual is the weighted ℓ2 norm of b − A x.
            let e: Vec<f64> = x.iter().map(|v| v + 1e-3).collect();
            let mut ae = vec![0.0; n];
            a.mul_vec(&e, &mut ae);
            let d: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32 % 5 - 2)).collect();
            let direct = b
                .iter()
                .zip(&ae)
                .zip(&d)
                .map(|((bi, ai), di)| ((bi - ai) * di).powi(2))
                .sum::<f64>()
                .sqrt();
            let weighted = t.residual_norm(&e, &b, &d);
            assert!(
                (weighted - direct).abs() <= 1e-12 * direct,
                "bs {bs} nb {nb}"
            );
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

    /// A singular pivot block (rank one; the first, and the last, where the twisted kernel's
    /// lower chain starts) and a NaN are errors.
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
        let e = t.factor(&a).unwrap_err();
        assert!(e.to_string().contains("block row 0"), "{e}");
        // The twisted kernel's lower chain starts at the last block row (here 6 of 7).
        let (mut dense, _) = chain(7, 2, &mut rng);
        let n = 14;
        let (r, c) = (12, 12);
        dense[r * n + c] = 1.0;
        dense[r * n + c + 1] = 2.0;
        dense[(r + 1) * n + c] = 2.0;
        dense[(r + 1) * n + c + 1] = 4.0;
        let a = csc_of(&dense, n);
        let mut t = BlockTridiagonal::new(&a, 2).unwrap();
        let e = t.factor(&a).unwrap_err();
        assert!(e.to_string().contains("block row 6"), "{e}");
        assert_eq!(t.factorizations, 0, "failed factorizations are not counted");
        let (_, mut a) = chain(3, 2, &mut rng);
        let mut t = BlockTridiagonal::new(&a, 2).unwrap();
        a.values[4] = f64::NAN;
        assert!(t.factor(&a).is_err());
        // A pattern with a row index outside the matrix is refused, not a panic.
        let mut bad = chain(3, 2, &mut rng).1;
        bad.row_idx[0] = 6;
        assert!(BlockTridiagonal::new(&bad, 2).is_none());
    }

    /// The closed-form 2×2 inverse of the twisted kernel (`eliminate_2`) agrees with
    /// Gauss–Jordan elimination to round-off and refuses what it refuses (two equal rows; a
    /// zero column).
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
            let mut gj = [0.0; 4];
            // The twisted kernel's elimination, with U = I: (d⁻¹, d⁻¹ I).
            let d = [a[0], a[1], a[2], a[3]];
            let closed = eliminate_2(&d, &[1.0, 0.0, 0.0, 1.0]);
            assert_eq!(
                closed.is_some(),
                invert_small(&a, &mut gj, 2),
                "trial {trial}"
            );
            if let Some((closed, w)) = closed {
                assert_eq!(closed, w, "trial {trial}: adj(d) I / det is d⁻¹");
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
