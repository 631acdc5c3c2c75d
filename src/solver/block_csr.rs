//! Square sparse matrix in block compressed-row form (BSR): dense `bs`×`bs` blocks on the
//! vertex graph of a [`CscMatrix`] whose unknowns are interleaved per vertex, for the products
//! of the Krylov solvers.
//!
//! The CSC product scatters every entry into `y[row]` through an 8-byte row index; the block
//! rows here gather, with one 4-byte column index per block and the block's rows summed in
//! registers. Per Krylov iteration this is the flow matrix's product with a vector and CPR's
//! partial product with a pressure correction. Entries absent from the CSC pattern are zero
//! in their blocks. For the block sizes 1 to 5 each block row is summed in four interleaved
//! partial sums (`row_product`), so the products equal the CSC product up to round-off, not
//! bitwise; larger blocks are summed in the CSC order.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::csc_matrix::CscMatrix;

/// A square block-CSR matrix with the block pattern of a CSC matrix, refilled from matrices
/// of that pattern.
#[derive(Debug, Clone)]
pub struct BlockCsr {
    bs: usize,
    nb: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    /// Block values, row-major `bs`×`bs` per block.
    values: Vec<f64>,
    /// Where CSC entry k of the source pattern goes in `values`.
    map: Vec<u32>,
}

impl BlockCsr {
    /// The block pattern of `pattern` (n = nb·bs unknowns, interleaved per vertex), always
    /// with the diagonal blocks, with zero values. Panics when `bs` does not divide n (a
    /// programming error: the dof map fixes both) or when the values do not fit 32-bit
    /// positions.
    pub fn new(pattern: &CscMatrix, bs: usize) -> Self {
        assert!(
            bs > 0 && pattern.n % bs == 0,
            "matrix size is a multiple of the block"
        );
        let nb = pattern.n / bs;
        let mut rows: Vec<Vec<usize>> = (0..nb).map(|i| vec![i]).collect();
        for j in 0..pattern.n {
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                rows[pattern.row_idx[k] / bs].push(j / bs);
            }
        }
        let mut row_ptr = vec![0];
        let mut col = Vec::new();
        for r in rows.iter_mut() {
            r.sort_unstable();
            r.dedup();
            col.extend(r.iter().map(|&c| c as u32));
            row_ptr.push(col.len());
        }
        let b2 = bs * bs;
        assert!(
            col.len() * b2 <= u32::MAX as usize,
            "block CSR: at most 2^32 values"
        );
        let mut map = vec![0u32; pattern.nnz()];
        for j in 0..pattern.n {
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                let i = pattern.row_idx[k];
                let pos = Self::find(&row_ptr, &col, i / bs, j / bs).expect("block in pattern");
                map[k] = (pos * b2 + (i % bs) * bs + (j % bs)) as u32;
            }
        }
        BlockCsr {
            bs,
            nb,
            values: vec![0.0; col.len() * b2],
            row_ptr,
            col,
            map,
        }
    }

    fn find(row_ptr: &[usize], col: &[u32], i: usize, j: usize) -> Option<usize> {
        let range = row_ptr[i]..row_ptr[i + 1];
        col[range.clone()]
            .binary_search(&(j as u32))
            .ok()
            .map(|k| range.start + k)
    }

    /// Index of block (i, j) in the block order, if present.
    pub fn block_position(&self, i: usize, j: usize) -> Option<usize> {
        Self::find(&self.row_ptr, &self.col, i, j)
    }

    /// Start of each block row in the block order (length nb + 1).
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }

    /// Block column of each block.
    pub fn col(&self) -> &[u32] {
        &self.col
    }

    /// Block values, row-major `bs`×`bs` per block, in the block order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Where entry k of the construction pattern (CSC order) lies in [`Self::values`].
    pub fn map(&self) -> &[u32] {
        &self.map
    }

    /// Block size.
    pub fn block_size(&self) -> usize {
        self.bs
    }

    /// Unknowns (rows and columns).
    pub fn n(&self) -> usize {
        self.nb * self.bs
    }

    /// Take the values of `a` (the pattern given at construction).
    pub fn fill(&mut self, a: &CscMatrix) {
        assert_eq!(
            a.nnz(),
            self.map.len(),
            "block CSR: pattern of the construction"
        );
        for (&pos, &v) in self.map.iter().zip(&a.values) {
            self.values[pos as usize] = v;
        }
    }

    /// Take the values of diag(`row`) `a` diag(`col`): each entry gets the product
    /// `a_ij · (row_i · col_j)` of [`CscMatrix::scale`], bitwise, in one pass instead of a
    /// scaling pass and a copy.
    pub fn fill_scaled(&mut self, a: &CscMatrix, row: &[f64], col: &[f64]) {
        assert_eq!(
            a.nnz(),
            self.map.len(),
            "block CSR: pattern of the construction"
        );
        assert!(
            row.len() == a.n && col.len() == a.n,
            "block CSR: scale lengths"
        );
        for j in 0..a.n {
            let cj = col[j];
            let range = a.col_ptr[j]..a.col_ptr[j + 1];
            for ((&pos, &v), &i) in self.map[range.clone()]
                .iter()
                .zip(&a.values[range.clone()])
                .zip(&a.row_idx[range])
            {
                self.values[pos as usize] = v * (row[i] * cj);
            }
        }
    }

    /// Take the values of a sub-matrix of a larger matrix, scaled: entry k of the
    /// construction pattern (row i, column j) is `global[source[k]] · (row[i] · col[j])`,
    /// bitwise the value scaling the larger matrix in place gives. Gathered first, then scaled
    /// block by block (the scales read in order; scaling each gathered entry by its row and
    /// column took twice as long on the coupled benchmark's flow block).
    pub fn fill_gathered_scaled(
        &mut self,
        global: &[f64],
        source: &[usize],
        row: &[f64],
        col: &[f64],
    ) {
        assert_eq!(
            source.len(),
            self.map.len(),
            "block CSR: pattern of the construction"
        );
        self.store_scaled(source.iter().map(|&s| global[s]), row, col);
    }

    /// Take the values of the construction pattern's entries, in its CSC order, scaled:
    /// entry k (row i, column j) is `values[k] · (row[i] · col[j])`, as
    /// [`Self::fill_gathered_scaled`] stores them.
    pub fn fill_entries_scaled(&mut self, values: &[f64], row: &[f64], col: &[f64]) {
        assert_eq!(
            values.len(),
            self.map.len(),
            "block CSR: pattern of the construction"
        );
        self.store_scaled(values.iter().copied(), row, col);
    }

    /// Store entry k of the construction pattern from `values` (one per entry, in its CSC
    /// order), then scale every block.
    fn store_scaled(&mut self, values: impl Iterator<Item = f64>, row: &[f64], col: &[f64]) {
        assert!(
            row.len() == self.nb * self.bs && col.len() == self.nb * self.bs,
            "block CSR: scale lengths"
        );
        for (&pos, v) in self.map.iter().zip(values) {
            self.values[pos as usize] = v;
        }
        self.scale_blocks(row, col);
    }

    /// Scale every block: entry (r, c) of block (i, j) by `row[i·bs + r] · col[j·bs + c]`.
    fn scale_blocks(&mut self, row: &[f64], col: &[f64]) {
        match self.bs {
            1 => self.scale_blocks_fixed::<1>(row, col),
            2 => self.scale_blocks_fixed::<2>(row, col),
            3 => self.scale_blocks_fixed::<3>(row, col),
            4 => self.scale_blocks_fixed::<4>(row, col),
            5 => self.scale_blocks_fixed::<5>(row, col),
            _ => self.scale_blocks_dyn(row, col),
        }
    }

    /// [`Self::scale_blocks`] for a block size known at compile time (the same products:
    /// on the coupled benchmark's flow block the run-time size took 0.9 ms per fill).
    fn scale_blocks_fixed<const B: usize>(&mut self, row: &[f64], col: &[f64]) {
        let b2 = B * B;
        for (i, ri) in row.chunks_exact(B).enumerate().take(self.nb) {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            for (&j, block) in self.col[s..e]
                .iter()
                .zip(self.values[s * b2..e * b2].chunks_exact_mut(b2))
            {
                let j = j as usize;
                let cj = &col[j * B..(j + 1) * B];
                for r in 0..B {
                    for c in 0..B {
                        block[r * B + c] *= ri[r] * cj[c];
                    }
                }
            }
        }
    }

    fn scale_blocks_dyn(&mut self, row: &[f64], col: &[f64]) {
        let (bs, b2) = (self.bs, self.bs * self.bs);
        for i in 0..self.nb {
            let ri = &row[i * bs..(i + 1) * bs];
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[p] as usize;
                let cj = &col[j * bs..(j + 1) * bs];
                let block = &mut self.values[p * b2..(p + 1) * b2];
                for (r, &rr) in ri.iter().enumerate() {
                    for (c, &cc) in cj.iter().enumerate() {
                        block[r * bs + c] *= rr * cc;
                    }
                }
            }
        }
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        match self.bs {
            1 => self.mul_vec_fixed::<1>(x, y),
            2 => self.mul_vec_fixed::<2>(x, y),
            3 => self.mul_vec_fixed::<3>(x, y),
            4 => self.mul_vec_fixed::<4>(x, y),
            5 => self.mul_vec_fixed::<5>(x, y),
            _ => self.mul_vec_dyn(x, y),
        }
    }

    fn mul_vec_fixed<const B: usize>(&self, x: &[f64], y: &mut [f64]) {
        let b2 = B * B;
        assert_eq!(
            y.len(),
            self.nb * B,
            "block product: output of another size"
        );
        for (i, yi) in y.chunks_exact_mut(B).enumerate() {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let acc = row_product::<B>(&self.col[s..e], &self.values[s * b2..e * b2], x);
            yi.copy_from_slice(&acc);
        }
    }

    fn mul_vec_dyn(&self, x: &[f64], y: &mut [f64]) {
        let (bs, b2) = (self.bs, self.bs * self.bs);
        for i in 0..self.nb {
            let yi = &mut y[i * bs..(i + 1) * bs];
            yi.iter_mut().for_each(|v| *v = 0.0);
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[p] as usize;
                for r in 0..bs {
                    for c in 0..bs {
                        yi[r] += self.values[p * b2 + r * bs + c] * x[j * bs + c];
                    }
                }
            }
        }
    }
}

/// Partial sums of the block-row kernels: consecutive blocks go to `LANES` independent
/// accumulators, so that the loop-carried dependence is one addition per `LANES` blocks
/// instead of one per entry (the products of a block do not wait for the previous block).
const LANES: usize = 4;

/// Σ_p A_p x_(cols p) for the row-major B×B blocks `blocks` (B² values each) in the columns
/// `cols`: block p goes to partial sum p mod 4, the sums are added pairwise at the end. The
/// same terms as the sequential sum in another order: equal to it up to round-off,
/// |Δ| ≤ γ_n Σ_p |A_p| |x_(cols p)| for n terms per row (Higham, *Accuracy and Stability of
/// Numerical Algorithms*, §3.1), but no longer bitwise.
#[inline(always)]
pub(crate) fn row_product<const B: usize>(cols: &[u32], blocks: &[f64], x: &[f64]) -> [f64; B] {
    let b2 = B * B;
    let mut part = [[0.0; B]; LANES];
    let mut c4 = cols.chunks_exact(LANES);
    let mut v4 = blocks.chunks_exact(LANES * b2);
    for (c, v) in (&mut c4).zip(&mut v4) {
        for l in 0..LANES {
            let k = c[l] as usize;
            let xk = &x[k * B..(k + 1) * B];
            let blk = &v[l * b2..(l + 1) * b2];
            for r in 0..B {
                let mut t = blk[r * B] * xk[0];
                for cc in 1..B {
                    t += blk[r * B + cc] * xk[cc];
                }
                part[l][r] += t;
            }
        }
    }
    for (&k, blk) in c4.remainder().iter().zip(v4.remainder().chunks_exact(b2)) {
        let k = k as usize;
        let xk = &x[k * B..(k + 1) * B];
        for r in 0..B {
            let mut t = blk[r * B] * xk[0];
            for cc in 1..B {
                t += blk[r * B + cc] * xk[cc];
            }
            part[0][r] += t;
        }
    }
    let mut out = [0.0; B];
    for r in 0..B {
        out[r] = (part[0][r] + part[1][r]) + (part[2][r] + part[3][r]);
    }
    out
}

/// Column `c` of every block of a [`BlockCsr`] pattern: the product with vectors that vanish
/// outside offset `c` of each block (CPR's product with a pressure correction) reads `bs`
/// values per block instead of `bs²`.
#[derive(Debug, Clone)]
pub struct BlockColumn {
    bs: usize,
    c: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    /// `bs` values per block: rows 0..bs of the block's column `c`.
    values: Vec<f64>,
}

impl BlockColumn {
    /// Column `c` of the blocks of `pattern`, zero.
    pub fn new(pattern: &BlockCsr, c: usize) -> Self {
        assert!(c < pattern.bs, "column offset inside the block");
        BlockColumn {
            bs: pattern.bs,
            c,
            row_ptr: pattern.row_ptr.clone(),
            col: pattern.col.clone(),
            values: vec![0.0; pattern.col.len() * pattern.bs],
        }
    }

    /// True when `a` has the blocks of the construction.
    pub fn matches(&self, a: &BlockCsr) -> bool {
        a.bs == self.bs && a.row_ptr == self.row_ptr && a.col == self.col
    }

    /// Take the values of `a` (the pattern given at construction).
    pub fn fill(&mut self, a: &BlockCsr) {
        assert_eq!(
            a.values.len(),
            self.values.len() * self.bs,
            "block column: pattern of the construction"
        );
        debug_assert!(self.matches(a));
        let (bs, b2) = (self.bs, self.bs * self.bs);
        for (pb, out) in self.values.chunks_exact_mut(bs).enumerate() {
            for (r, o) in out.iter_mut().enumerate() {
                *o = a.values[pb * b2 + r * bs + self.c];
            }
        }
    }

    /// y ← y − A C z, where C injects the per-vertex values `z` (length nb) at offset `c` of
    /// each block (only those columns of A act).
    pub fn sub_mul(&self, z: &[f64], y: &mut [f64]) {
        match self.bs {
            1 => self.sub_mul_fixed::<1>(z, y),
            2 => self.sub_mul_fixed::<2>(z, y),
            3 => self.sub_mul_fixed::<3>(z, y),
            4 => self.sub_mul_fixed::<4>(z, y),
            5 => self.sub_mul_fixed::<5>(z, y),
            _ => self.sub_mul_dyn(z, y),
        }
    }

    fn sub_mul_fixed<const B: usize>(&self, z: &[f64], y: &mut [f64]) {
        let rows = self.row_ptr.len() - 1;
        assert_eq!(
            y.len(),
            rows * B,
            "pressure-column update: output of another size"
        );
        for (i, yi) in y.chunks_exact_mut(B).enumerate() {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let cols = &self.col[s..e];
            let values = &self.values[s * B..e * B];
            // Four interleaved partial sums (see `row_product`).
            let mut part = [[0.0; B]; LANES];
            let mut c4 = cols.chunks_exact(LANES);
            let mut v4 = values.chunks_exact(LANES * B);
            for (c, v) in (&mut c4).zip(&mut v4) {
                for l in 0..LANES {
                    let zj = z[c[l] as usize];
                    for r in 0..B {
                        part[l][r] += v[l * B + r] * zj;
                    }
                }
            }
            for (&j, v) in c4.remainder().iter().zip(v4.remainder().chunks_exact(B)) {
                let zj = z[j as usize];
                for r in 0..B {
                    part[0][r] += v[r] * zj;
                }
            }
            for r in 0..B {
                yi[r] -= (part[0][r] + part[1][r]) + (part[2][r] + part[3][r]);
            }
        }
    }

    fn sub_mul_dyn(&self, z: &[f64], y: &mut [f64]) {
        let bs = self.bs;
        for i in 0..self.row_ptr.len() - 1 {
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let zj = z[self.col[p] as usize];
                for r in 0..bs {
                    y[i * bs + r] -= self.values[p * bs + r] * zj;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix with an irregular pattern that leaves holes inside blocks: n = nb · bs.
    fn irregular(nb: usize, bs: usize) -> CscMatrix {
        let n = nb * bs;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            let mut rows: Vec<usize> = (0..n)
                .filter(|&i| i == j || (i * 7 + j * 3) % 5 == 0 || (i + 2 * j) % 11 == 1)
                .collect();
            rows.dedup();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        let values = (0..row_idx.len())
            .map(|k| ((k * 7919) % 1000) as f64 * 0.013 - 6.1)
            .collect();
        CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        }
    }

    /// Largest |u − v| allowed between two sums of the same `terms` terms whose absolute
    /// values sum to `abs_sum`: the forward error bound γ_n Σ|a_j x_j| of a summation in any
    /// order, γ_n = n u / (1 − n u) with u = 2⁻⁵³ (Higham, *Accuracy and Stability of
    /// Numerical Algorithms*, 2nd ed., §3.1), for each of the two sums.
    fn reordering_bound(terms: usize, abs_sum: f64) -> f64 {
        let nu = (terms + 1) as f64 * f64::EPSILON / 2.0;
        2.0 * nu / (1.0 - nu) * abs_sum
    }

    /// The product equals the CSC product up to the round-off of a reordered sum (the same
    /// products in partial sums; the blocks' holes add exact zeros), for the fixed block sizes
    /// and the general one.
    #[test]
    fn product_equals_the_csc_product_to_round_off() {
        for bs in 1..=6 {
            let a = irregular(13, bs);
            let mut b = BlockCsr::new(&a, bs);
            b.fill(&a);
            let x: Vec<f64> = (0..a.n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
            let (mut y_csc, mut y_bsr) = (vec![0.0; a.n], vec![f64::NAN; a.n]);
            a.mul_vec(&x, &mut y_csc);
            b.mul_vec(&x, &mut y_bsr);
            // Σ_j |a_ij x_j| and the number of blocks of each row.
            let mut abs_sum = vec![0.0; a.n];
            for j in 0..a.n {
                for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                    abs_sum[a.row_idx[k]] += (a.values[k] * x[j]).abs();
                }
            }
            for i in 0..a.n {
                let row_blocks = b.row_ptr[i / bs + 1] - b.row_ptr[i / bs];
                let bound = reordering_bound(row_blocks * bs, abs_sum[i]);
                let d = (y_csc[i] - y_bsr[i]).abs();
                assert!(d <= bound, "bs {bs}, row {i}: |Δ| {d:e} above {bound:e}");
            }
        }
    }

    /// The partial product with the offset columns equals y − A (C z) computed with the CSC
    /// product of the injected vector, up to the round-off of the reordered sum.
    #[test]
    fn offset_column_product_equals_the_csc_product_to_round_off() {
        for bs in 1..=6 {
            let a = irregular(11, bs);
            let mut b = BlockCsr::new(&a, bs);
            b.fill(&a);
            for c in 0..bs {
                let z: Vec<f64> = (0..11).map(|w| (w as f64 * 0.71).cos()).collect();
                let y0: Vec<f64> = (0..a.n).map(|i| i as f64 * 0.5 - 3.0).collect();
                let mut expected = y0.clone();
                let mut abs_sum: Vec<f64> = y0.iter().map(|v| v.abs()).collect();
                for (w, &zw) in z.iter().enumerate() {
                    let j = w * bs + c;
                    for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                        expected[a.row_idx[k]] -= a.values[k] * zw;
                        abs_sum[a.row_idx[k]] += (a.values[k] * zw).abs();
                    }
                }
                let mut column = BlockColumn::new(&b, c);
                column.fill(&b);
                let mut y = y0.clone();
                column.sub_mul(&z, &mut y);
                for i in 0..a.n {
                    let row_blocks = b.row_ptr[i / bs + 1] - b.row_ptr[i / bs];
                    let bound = reordering_bound(row_blocks + 1, abs_sum[i]);
                    let d = (y[i] - expected[i]).abs();
                    assert!(
                        d <= bound,
                        "bs {bs}, offset {c}, row {i}: |Δ| {d:e} above {bound:e}"
                    );
                }
            }
        }
    }

    /// The one-pass scaled fill and the gathered scaled fill store exactly what scaling the
    /// CSC matrix and then filling stores (the same product per entry), for every block size.
    #[test]
    fn scaled_fill_equals_scale_then_fill_bitwise() {
        for bs in 1..=6 {
            let a = irregular(11, bs);
            let row: Vec<f64> = (0..a.n).map(|i| 1.0 / (1.0 + i as f64 * 0.37)).collect();
            let col: Vec<f64> = (0..a.n).map(|j| (j as f64 * 0.53).exp()).collect();
            let mut scaled = a.clone();
            scaled.scale(&row, &col);
            let mut expected = BlockCsr::new(&a, bs);
            expected.fill(&scaled);
            let mut b = BlockCsr::new(&a, bs);
            b.fill_scaled(&a, &row, &col);
            let bits = |m: &BlockCsr| m.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&b), bits(&expected), "bs {bs}");
            // Gathered from a larger vector holding the values in reverse order, then scaled.
            let global: Vec<f64> = a.values.iter().rev().copied().collect();
            let source: Vec<usize> = (0..a.nnz()).map(|k| a.nnz() - 1 - k).collect();
            let mut g = BlockCsr::new(&a, bs);
            g.fill_gathered_scaled(&global, &source, &row, &col);
            assert_eq!(bits(&g), bits(&expected), "bs {bs}: gathered");
        }
    }

    /// A refill replaces every stored value (no trace of the previous matrix).
    #[test]
    fn refill_replaces_the_values() {
        let mut a = irregular(9, 2);
        let mut b = BlockCsr::new(&a, 2);
        b.fill(&a);
        a.values.iter_mut().for_each(|v| *v *= -3.0);
        b.fill(&a);
        let x = vec![1.0; a.n];
        // The gathered fill from a "global" vector holding the values in reverse order.
        let mut c = BlockCsr::new(&a, 2);
        let global: Vec<f64> = a.values.iter().rev().copied().collect();
        let source: Vec<usize> = (0..a.nnz()).map(|k| a.nnz() - 1 - k).collect();
        let ones = vec![1.0; a.n];
        c.fill_gathered_scaled(&global, &source, &ones, &ones);
        assert_eq!(c.values, b.values);
        let (mut y1, mut y2) = (vec![0.0; a.n], vec![0.0; a.n]);
        a.mul_vec(&x, &mut y1);
        b.mul_vec(&x, &mut y2);
        // The refilled values act, not their sum with the first fill (−2 a₀ against −3 a₀: it
        // would differ by 1/3 of |y|): equal to round-off.
        let mut abs_sum = vec![0.0; a.n];
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                abs_sum[a.row_idx[k]] += a.values[k].abs();
            }
        }
        for i in 0..a.n {
            let bound = reordering_bound(a.n, abs_sum[i]);
            assert!(
                (y1[i] - y2[i]).abs() <= bound,
                "row {i}: {} vs {}",
                y1[i],
                y2[i]
            );
        }
    }
}
