//! Square sparse matrix in block compressed-row form (BSR): dense `bs`×`bs` blocks on the
//! vertex graph of a [`CscMatrix`] whose unknowns are interleaved per vertex, for the products
//! of the Krylov solvers.
//!
//! The CSC product scatters every entry into `y[row]` through an 8-byte row index; the block
//! rows here gather, with one 4-byte column index per block and the block's rows summed in
//! registers. Per Krylov iteration this is the flow matrix's product with a vector and CPR's
//! partial product with a pressure correction. Entries absent from the CSC pattern are zero
//! in their blocks. The sums run over the columns in the same increasing order as the CSC
//! product, so for finite vectors the results are bitwise equal to it.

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

    /// Take the values of a sub-matrix of a larger matrix: entry k of the construction pattern
    /// is `global[source[k]]`.
    pub fn fill_gathered(&mut self, global: &[f64], source: &[usize]) {
        assert_eq!(
            source.len(),
            self.map.len(),
            "block CSR: pattern of the construction"
        );
        for (&pos, &s) in self.map.iter().zip(source) {
            self.values[pos as usize] = global[s];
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
        // Each row's blocks as one slice of columns zipped with one of values: no index
        // arithmetic or bounds checks in the loop but the look-up of x.
        for (i, yi) in y.chunks_exact_mut(B).enumerate() {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let mut acc = [0.0; B];
            for (&j, blk) in self.col[s..e]
                .iter()
                .zip(self.values[s * b2..e * b2].chunks_exact(b2))
            {
                let xj = &x[j as usize * B..(j as usize + 1) * B];
                for r in 0..B {
                    for c in 0..B {
                        acc[r] += blk[r * B + c] * xj[c];
                    }
                }
            }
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
            let mut acc = [0.0; B];
            acc.copy_from_slice(yi);
            for (&j, v) in self.col[s..e]
                .iter()
                .zip(self.values[s * B..e * B].chunks_exact(B))
            {
                let zj = z[j as usize];
                for r in 0..B {
                    acc[r] -= v[r] * zj;
                }
            }
            yi.copy_from_slice(&acc);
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

    /// The product equals the CSC product bitwise (the same sums in the same order; the
    /// blocks' holes add exact zeros), for the fixed block sizes and the general one.
    #[test]
    fn product_equals_the_csc_product_bitwise() {
        for bs in 1..=6 {
            let a = irregular(13, bs);
            let mut b = BlockCsr::new(&a, bs);
            b.fill(&a);
            let x: Vec<f64> = (0..a.n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
            let (mut y_csc, mut y_bsr) = (vec![0.0; a.n], vec![f64::NAN; a.n]);
            a.mul_vec(&x, &mut y_csc);
            b.mul_vec(&x, &mut y_bsr);
            assert!(
                y_csc
                    .iter()
                    .zip(&y_bsr)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "bs {bs}"
            );
        }
    }

    /// The partial product with the offset columns equals y − A (C z) computed with the CSC
    /// product of the injected vector, bitwise.
    #[test]
    fn offset_column_product_equals_the_csc_product_bitwise() {
        for bs in 1..=6 {
            let a = irregular(11, bs);
            let mut b = BlockCsr::new(&a, bs);
            b.fill(&a);
            for c in 0..bs {
                let z: Vec<f64> = (0..11).map(|w| (w as f64 * 0.71).cos()).collect();
                let y0: Vec<f64> = (0..a.n).map(|i| i as f64 * 0.5 - 3.0).collect();
                let mut expected = y0.clone();
                for (w, &zw) in z.iter().enumerate() {
                    let j = w * bs + c;
                    for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                        expected[a.row_idx[k]] -= a.values[k] * zw;
                    }
                }
                let mut column = BlockColumn::new(&b, c);
                column.fill(&b);
                let mut y = y0.clone();
                column.sub_mul(&z, &mut y);
                assert!(
                    y.iter()
                        .zip(&expected)
                        .all(|(u, v)| u.to_bits() == v.to_bits()),
                    "bs {bs}, offset {c}"
                );
            }
        }
    }

    /// The one-pass scaled fill stores exactly what scaling the CSC matrix and then filling
    /// stores (the same product per entry), for every block size.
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
        c.fill_gathered(&global, &source);
        assert_eq!(c.values, b.values);
        let (mut y1, mut y2) = (vec![0.0; a.n], vec![0.0; a.n]);
        a.mul_vec(&x, &mut y1);
        b.mul_vec(&x, &mut y2);
        assert_eq!(y1, y2);
    }
}
