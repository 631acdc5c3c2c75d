//! Block incomplete LU factorization with zero fill, ILU(0), for matrices whose unknowns are
//! interleaved per vertex in blocks of `bs` (Saad, *Iterative Methods for Sparse Linear
//! Systems*, §10.3 and §10.7 for the block form).
//!
//! The block pattern is the vertex graph of the matrix (block (v, w) present when any entry
//! couples an unknown of v with one of w). The factors keep exactly that pattern: with
//! A = \[A_vw\] in block-CSR, for every block row i in order, for every k < i with A_ik present,
//! A_ik ← A_ik U_kk⁻¹ and A_ij ← A_ij − A_ik A_kj for the j > k present in both rows i and k;
//! then U_ii⁻¹ is stored. Solving is one forward and one backward block sweep. A singular
//! diagonal block is an error, never a panic or a NaN.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::block_csr::{row_product, BlockCsr};
use super::csc_matrix::CscMatrix;
use crate::error::{Error, Result};

/// ILU(0) factors in block-CSR form, reusable for matrices of one pattern.
#[derive(Debug, Clone)]
pub struct BlockIlu0 {
    bs: usize,
    nb: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    diag: Vec<usize>,
    /// Block values, row-major bs×bs per block.
    values: Vec<f64>,
    /// Inverses of the factored diagonal blocks.
    dinv: Vec<f64>,
    /// Where CSC entry k of the source matrix goes in `values` (empty when built from
    /// blocks).
    map: Vec<u32>,
    /// The elimination schedule, fixed by the pattern: for the lower block p (row i, column
    /// k < i), the updates A_ij ← A_ij − L_ik U_kj are the pairs (q, t) in
    /// `updates[update_ptr[p]..update_ptr[p + 1]]`, q the block U_kj and t the block A_ij
    /// (the j > k present in both rows, in increasing j). Same arithmetic in the same order as
    /// looking the blocks up at every factorization, bitwise; on the benchmark's flow system
    /// (2945 vertices, 72 481 blocks, 263 448 updates, 2.1 MB) the CPR set-up took 3.2–3.6 ms
    /// with the look-ups and 2.3–2.6 ms with the schedule.
    update_ptr: Vec<usize>,
    updates: Vec<(u32, u32)>,
    /// No update of the elimination falls outside the pattern (see [`Self::is_exact`]).
    exact: bool,
}

/// Invert the dense row-major `bs`×`bs` matrix `a` into `inv` by Gauss–Jordan elimination with
/// partial pivoting. Returns false when a pivot is zero or not finite relative to the matrix.
///
/// Block sizes 1 to 5 (those of the systems: pressure, flow, displacement and coupled blocks)
/// run a copy compiled for their size on the stack; every size runs the same body
/// (`gauss_jordan`), so the same operations in the same order. The factorizations invert one
/// block per vertex: on the Buckley–Leverett column the run-time version with its heap copy
/// took 5–6 % of the samples.
pub fn invert_small(a: &[f64], inv: &mut [f64], bs: usize) -> bool {
    match bs {
        1 => invert_fixed::<1>(a, inv),
        2 => invert_fixed::<2>(a, inv),
        3 => invert_fixed::<3>(a, inv),
        4 => invert_fixed::<4>(a, inv),
        5 => invert_fixed::<5>(a, inv),
        _ => invert_any(a, inv, bs),
    }
}

/// [`invert_small`] for a block size known at compile time: the working copy on the stack,
/// and the elimination inlined with `bs = B`, so its loops are compiled for that size.
fn invert_fixed<const B: usize>(a: &[f64], inv: &mut [f64]) -> bool {
    let mut m = [0.0f64; 25];
    gauss_jordan(a, &mut m[..B * B], inv, B)
}

/// [`invert_small`] for any block size (working copy on the heap).
fn invert_any(a: &[f64], inv: &mut [f64], bs: usize) -> bool {
    gauss_jordan(a, &mut vec![0.0; bs * bs], inv, bs)
}

/// Gauss–Jordan elimination with partial pivoting of the `bs`×`bs` matrix `a` into `inv`,
/// with `m` (`bs²` entries) as its working copy: the one body of [`invert_small`] for every
/// block size.
#[inline(always)]
fn gauss_jordan(a: &[f64], m: &mut [f64], inv: &mut [f64], bs: usize) -> bool {
    m.copy_from_slice(&a[..bs * bs]);
    inv.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..bs {
        inv[i * bs + i] = 1.0;
    }
    let scale = a[..bs * bs].iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for c in 0..bs {
        let piv = (c..bs)
            .max_by(|&x, &y| m[x * bs + c].abs().total_cmp(&m[y * bs + c].abs()))
            .expect("non-empty range");
        let pivot = m[piv * bs + c].abs();
        if pivot.is_nan() || pivot <= 1e-14 * scale {
            return false;
        }
        if piv != c {
            for k in 0..bs {
                m.swap(c * bs + k, piv * bs + k);
                inv.swap(c * bs + k, piv * bs + k);
            }
        }
        let d = 1.0 / m[c * bs + c];
        for k in 0..bs {
            m[c * bs + k] *= d;
            inv[c * bs + k] *= d;
        }
        for r in 0..bs {
            if r != c {
                let f = m[r * bs + c];
                if f != 0.0 {
                    for k in 0..bs {
                        m[r * bs + k] -= f * m[c * bs + k];
                        inv[r * bs + k] -= f * inv[c * bs + k];
                    }
                }
            }
        }
    }
    true
}

impl BlockIlu0 {
    /// The block pattern of `pattern` (n = nb·bs unknowns, interleaved per vertex).
    pub fn new(pattern: &CscMatrix, bs: usize) -> Self {
        let blocks = BlockCsr::new(pattern, bs);
        let mut ilu = Self::from_blocks(&blocks);
        ilu.map = blocks.map().to_vec();
        ilu
    }

    /// The block pattern of `blocks`, to be factorized by [`Self::factor_blocks`] from
    /// matrices of that pattern.
    pub fn from_blocks(blocks: &BlockCsr) -> Self {
        let bs = blocks.block_size();
        let nb = blocks.n() / bs;
        let row_ptr = blocks.row_ptr().to_vec();
        let col = blocks.col().to_vec();
        // BlockCsr always holds the diagonal blocks.
        let diag: Vec<usize> = (0..nb)
            .map(|i| blocks.block_position(i, i).expect("diagonal block"))
            .collect();
        // The schedule: row i's blocks are looked up by column once here, not at every
        // factorization (block indices stored as u32).
        assert!(
            col.len() <= u32::MAX as usize,
            "block ILU(0): at most 2^32 blocks"
        );
        let mut where_in_row = vec![usize::MAX; nb];
        let col_of = |p: usize| col[p] as usize;
        let mut update_ptr = vec![0; col.len() + 1];
        let mut updates = Vec::new();
        let mut exact = true;
        for i in 0..nb {
            for p in row_ptr[i]..row_ptr[i + 1] {
                where_in_row[col_of(p)] = p;
            }
            for p in row_ptr[i]..row_ptr[i + 1] {
                if p < diag[i] {
                    let k = col_of(p);
                    for q in diag[k] + 1..row_ptr[k + 1] {
                        let t = where_in_row[col_of(q)];
                        if t != usize::MAX {
                            updates.push((q as u32, t as u32));
                        } else {
                            exact = false; // fill entry (i, j) dropped
                        }
                    }
                }
                update_ptr[p + 1] = updates.len();
            }
            for p in row_ptr[i]..row_ptr[i + 1] {
                where_in_row[col_of(p)] = usize::MAX;
            }
        }
        BlockIlu0 {
            bs,
            nb,
            update_ptr,
            updates,
            values: vec![0.0; col.len() * bs * bs],
            dinv: vec![0.0; nb * bs * bs],
            row_ptr,
            col,
            diag,
            map: Vec::new(),
            exact,
        }
    }

    /// True when Gaussian elimination creates no entry outside the block pattern, so the
    /// factors are the exact block LU of the matrix (no pivoting between block rows): for a
    /// block-tridiagonal pattern with full blocks, such as a column numbered station by station
    /// (`mesh::column`). Decided by the pattern alone, at construction.
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// Factorize the values of `a` (same pattern as at construction by [`Self::new`]).
    pub fn factor(&mut self, a: &CscMatrix) -> Result<()> {
        assert_eq!(
            self.map.len(),
            a.nnz(),
            "block ILU(0): the CSC pattern of the construction"
        );
        self.values.iter_mut().for_each(|v| *v = 0.0);
        for (&pos, &v) in self.map.iter().zip(&a.values) {
            self.values[pos as usize] += v;
        }
        self.eliminate_any()
    }

    /// Factorize the values of `a` (the block pattern of [`Self::from_blocks`]): a copy of
    /// its blocks, whose holes are exact zeros.
    pub fn factor_blocks(&mut self, a: &BlockCsr) -> Result<()> {
        assert_eq!(
            self.values.len(),
            a.values().len(),
            "block ILU(0): the block pattern of the construction"
        );
        self.values.copy_from_slice(a.values());
        self.eliminate_any()
    }

    fn eliminate_any(&mut self) -> Result<()> {
        match self.bs {
            1 => self.eliminate::<1>(),
            2 => self.eliminate::<2>(),
            3 => self.eliminate::<3>(),
            _ => self.eliminate_dyn(),
        }
    }

    /// The elimination of [`Self::factor`] for a block size known at compile time (the hot
    /// path: fixed-size block products the compiler unrolls).
    fn eliminate<const B: usize>(&mut self) -> Result<()> {
        let b2 = B * B;
        let mut inv = vec![0.0; b2];
        for i in 0..self.nb {
            for p in self.row_ptr[i]..self.diag[i] {
                let k = self.col[p] as usize;
                // L_ik = A_ik U_kk⁻¹
                let mut lik = [[0.0; B]; B];
                {
                    let aik = &self.values[p * b2..(p + 1) * b2];
                    let dk = &self.dinv[k * b2..(k + 1) * b2];
                    for r in 0..B {
                        for c in 0..B {
                            let mut s = 0.0;
                            for m in 0..B {
                                s += aik[r * B + m] * dk[m * B + c];
                            }
                            lik[r][c] = s;
                        }
                    }
                }
                for r in 0..B {
                    self.values[p * b2 + r * B..p * b2 + (r + 1) * B].copy_from_slice(&lik[r]);
                }
                // A_ij ← A_ij − L_ik U_kj for the j > k present in row i.
                for &(q, t) in &self.updates[self.update_ptr[p]..self.update_ptr[p + 1]] {
                    let (q, t) = (q as usize, t as usize);
                    let mut ukj = [[0.0; B]; B];
                    for r in 0..B {
                        ukj[r].copy_from_slice(&self.values[q * b2 + r * B..q * b2 + (r + 1) * B]);
                    }
                    let aij = &mut self.values[t * b2..(t + 1) * b2];
                    for r in 0..B {
                        for c in 0..B {
                            let mut s = 0.0;
                            for m in 0..B {
                                s += lik[r][m] * ukj[m][c];
                            }
                            aij[r * B + c] -= s;
                        }
                    }
                }
            }
            self.invert_diagonal(i, &mut inv)?;
        }
        Ok(())
    }

    /// The same elimination for any block size.
    fn eliminate_dyn(&mut self) -> Result<()> {
        let (bs, b2) = (self.bs, self.bs * self.bs);
        let mut lik = vec![0.0; b2];
        let mut prod = vec![0.0; b2];
        let mut inv = vec![0.0; b2];
        for i in 0..self.nb {
            for p in self.row_ptr[i]..self.diag[i] {
                let k = self.col[p] as usize;
                // L_ik = A_ik U_kk⁻¹
                mat_mul(
                    &self.values[p * b2..(p + 1) * b2],
                    &self.dinv[k * b2..(k + 1) * b2],
                    &mut lik,
                    bs,
                );
                self.values[p * b2..(p + 1) * b2].copy_from_slice(&lik);
                for &(q, t) in &self.updates[self.update_ptr[p]..self.update_ptr[p + 1]] {
                    let (q, t) = (q as usize, t as usize);
                    mat_mul(&lik, &self.values[q * b2..(q + 1) * b2], &mut prod, bs);
                    for (v, d) in self.values[t * b2..(t + 1) * b2].iter_mut().zip(&prod) {
                        *v -= d;
                    }
                }
            }
            self.invert_diagonal(i, &mut inv)?;
        }
        Ok(())
    }

    /// Store U_ii⁻¹ of the factored diagonal block of block row `i` (`inv`: scratch of b²).
    fn invert_diagonal(&mut self, i: usize, inv: &mut [f64]) -> Result<()> {
        let b2 = self.bs * self.bs;
        let d = self.diag[i];
        if !invert_small(&self.values[d * b2..(d + 1) * b2], inv, self.bs) {
            return Err(Error::numerical(
                "block ILU(0)",
                format!("singular diagonal block at block row {i}"),
            ));
        }
        self.dinv[i * b2..(i + 1) * b2].copy_from_slice(inv);
        Ok(())
    }

    /// x = (L U)⁻¹ b with the last factorization.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        x.copy_from_slice(b);
        self.solve_in_place(x);
    }

    /// x ← (L U)⁻¹ x with the last factorization.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        match self.bs {
            1 => self.sweeps::<1>(x),
            2 => self.sweeps::<2>(x),
            3 => self.sweeps::<3>(x),
            _ => self.sweeps_dyn(x),
        }
    }

    /// Forward and backward sweeps for a block size known at compile time (the hot path).
    /// The blocks of a row are visited as one slice of columns zipped with one slice of
    /// values, so that the loop carries no index arithmetic and bounds checks beyond the
    /// look-up of x, and summed in four partial sums ([`row_product`]: equal to the
    /// sequential sum of [`Self::sweeps_dyn`] up to round-off).
    fn sweeps<const B: usize>(&self, x: &mut [f64]) {
        let b2 = B * B;
        // Forward: y_i = b_i − Σ_{k<i} L_ik y_k (unit block diagonal).
        for i in 0..self.nb {
            let mut acc = [0.0; B];
            acc.copy_from_slice(&x[i * B..(i + 1) * B]);
            let range = self.row_ptr[i]..self.diag[i];
            subtract_row::<B>(
                &mut acc,
                &self.col[range.clone()],
                &self.values[range.start * b2..range.end * b2],
                x,
            );
            x[i * B..(i + 1) * B].copy_from_slice(&acc);
        }
        // Backward: x_i = U_ii⁻¹ (y_i − Σ_{j>i} U_ij x_j).
        for i in (0..self.nb).rev() {
            let mut acc = [0.0; B];
            acc.copy_from_slice(&x[i * B..(i + 1) * B]);
            let range = self.diag[i] + 1..self.row_ptr[i + 1];
            subtract_row::<B>(
                &mut acc,
                &self.col[range.clone()],
                &self.values[range.start * b2..range.end * b2],
                x,
            );
            let di = &self.dinv[i * b2..(i + 1) * b2];
            for r in 0..B {
                let mut s = 0.0;
                for c in 0..B {
                    s += di[r * B + c] * acc[c];
                }
                x[i * B + r] = s;
            }
        }
    }

    /// The same sweeps for any block size.
    fn sweeps_dyn(&self, x: &mut [f64]) {
        let (bs, b2) = (self.bs, self.bs * self.bs);
        let mut acc = vec![0.0; bs];
        for i in 0..self.nb {
            acc.copy_from_slice(&x[i * bs..(i + 1) * bs]);
            for p in self.row_ptr[i]..self.diag[i] {
                let k = self.col[p] as usize;
                let blk = &self.values[p * b2..(p + 1) * b2];
                for r in 0..bs {
                    for c in 0..bs {
                        acc[r] -= blk[r * bs + c] * x[k * bs + c];
                    }
                }
            }
            x[i * bs..(i + 1) * bs].copy_from_slice(&acc);
        }
        for i in (0..self.nb).rev() {
            acc.copy_from_slice(&x[i * bs..(i + 1) * bs]);
            for p in self.diag[i] + 1..self.row_ptr[i + 1] {
                let j = self.col[p] as usize;
                let blk = &self.values[p * b2..(p + 1) * b2];
                for r in 0..bs {
                    for c in 0..bs {
                        acc[r] -= blk[r * bs + c] * x[j * bs + c];
                    }
                }
            }
            let di = &self.dinv[i * b2..(i + 1) * b2];
            for r in 0..bs {
                let mut s = 0.0;
                for c in 0..bs {
                    s += di[r * bs + c] * acc[c];
                }
                x[i * bs + r] = s;
            }
        }
    }
}

/// acc ← acc − Σ_p A_p x_(cols p) for the row-major B×B blocks `blocks` (B² values each) in
/// the columns `cols` (the sum in partial sums, [`row_product`]).
#[inline(always)]
fn subtract_row<const B: usize>(acc: &mut [f64; B], cols: &[u32], blocks: &[f64], x: &[f64]) {
    let sum = row_product::<B>(cols, blocks, x);
    for r in 0..B {
        acc[r] -= sum[r];
    }
}

/// out = a b for dense row-major bs×bs blocks.
#[inline]
fn mat_mul(a: &[f64], b: &[f64], out: &mut [f64], bs: usize) {
    for r in 0..bs {
        for c in 0..bs {
            let mut s = 0.0;
            for k in 0..bs {
                s += a[r * bs + k] * b[k * bs + c];
            }
            out[r * bs + c] = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Block tridiagonal matrices (bs = 1, 2 and 4, the last on the generic path): ILU(0) has
    /// no fill to drop, so it is the exact LU and one solve reproduces x to round-off.
    #[test]
    fn exact_for_block_tridiagonal() {
        for bs in [1, 2, 4] {
            exact_for_block_tridiagonal_with(bs);
        }
    }

    fn exact_for_block_tridiagonal_with(bs: usize) {
        let nb = 6;
        let n = nb * bs;
        let mut dense = vec![0.0; n * n];
        for i in 0..nb {
            for (dj, scale) in [(-1i64, -0.7), (0, 4.0), (1, -1.3)] {
                let j = i as i64 + dj;
                if j < 0 || j >= nb as i64 {
                    continue;
                }
                let j = j as usize;
                for r in 0..bs {
                    for c in 0..bs {
                        let v = if dj == 0 && r == c {
                            scale
                        } else {
                            scale * 0.1 * (1 + r + 2 * c) as f64
                        };
                        dense[(i * bs + r) * n + j * bs + c] = v;
                    }
                }
            }
        }
        let a = CscMatrix::from_dense(n, &dense);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.5).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x_true, &mut b);
        let mut ilu = BlockIlu0::new(&a, bs);
        ilu.factor(&a).unwrap();
        let mut x = vec![0.0; n];
        ilu.solve(&b, &mut x);
        for (u, v) in x.iter().zip(&x_true) {
            assert!((u - v).abs() < 1e-13, "{u} vs {v}");
        }
    }

    #[test]
    fn singular_diagonal_block_is_an_error() {
        // 2×2 zero matrix with an explicit pattern: the diagonal block is singular.
        let a = CscMatrix {
            n: 2,
            col_ptr: vec![0, 2, 4],
            row_idx: vec![0, 1, 0, 1],
            values: vec![1.0, 2.0, 2.0, 4.0],
        };
        let mut ilu = BlockIlu0::new(&a, 2);
        let e = ilu.factor(&a).unwrap_err();
        assert!(e.to_string().contains("singular diagonal block"), "{e}");
    }

    #[test]
    fn fixed_size_inverses_equal_the_general_one_bitwise() {
        // The copies compiled per block size do the same operations in the same order, so
        // they must agree to the bit, including the row swaps of partial pivoting (a small
        // leading entry forces them) and the refusal of a singular block.
        let mut rng = crate::mesh::SplitMix64::new(11);
        for bs in 1..=5 {
            for trial in 0..50 {
                let mut a: Vec<f64> = (0..bs * bs).map(|_| rng.next_symmetric()).collect();
                if trial % 5 == 0 {
                    a[0] *= 1e-3;
                }
                if trial == 7 && bs > 1 {
                    let (r0, r1) = a.split_at_mut(bs);
                    r1[..bs].copy_from_slice(r0); // two equal rows
                }
                let (mut fixed, mut any) = (vec![0.0; bs * bs], vec![0.0; bs * bs]);
                let ok = invert_small(&a, &mut fixed, bs);
                assert_eq!(ok, invert_any(&a, &mut any, bs), "bs {bs} trial {trial}");
                assert!(ok || (trial == 7 && bs > 1), "bs {bs} trial {trial}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fixed), bits(&any), "bs {bs} trial {trial}");
            }
        }
    }

    #[test]
    fn small_inverse_is_exact() {
        let a = [2.0, 1.0, 0.5, 3.0];
        let mut inv = [0.0; 4];
        assert!(invert_small(&a, &mut inv, 2));
        let det = 2.0 * 3.0 - 0.5;
        let expected = [3.0 / det, -1.0 / det, -0.5 / det, 2.0 / det];
        for (u, v) in inv.iter().zip(expected) {
            assert!((u - v).abs() < 1e-15);
        }
    }
}
