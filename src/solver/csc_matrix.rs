//! Square sparse matrix in compressed sparse column (CSC) form with a fixed pattern.
//!
//! The pattern is built once per mesh and physics choice; assembly only overwrites `values`.

use rayon::prelude::*;

/// A square sparse matrix with sorted row indices in every column.
#[derive(Debug, Clone)]
pub struct CscMatrix {
    /// Number of rows and columns.
    pub n: usize,
    /// Start of each column in `row_idx`/`values`; length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row index of each stored entry, sorted within a column.
    pub row_idx: Vec<usize>,
    /// Value of each stored entry.
    pub values: Vec<f64>,
}

impl CscMatrix {
    /// The `n` × `n` matrix of the row-major `dense` array, storing its nonzero entries and
    /// those (i, j) for which `keep(i, j)` holds (explicit zeros of a wider pattern).
    pub fn from_dense_with(n: usize, dense: &[f64], keep: impl Fn(usize, usize) -> bool) -> Self {
        assert_eq!(dense.len(), n * n, "dense array of another size");
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let v = dense[i * n + j];
                if v != 0.0 || keep(i, j) {
                    row_idx.push(i);
                    values.push(v);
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

    /// [`Self::from_dense_with`] storing the nonzero entries alone.
    pub fn from_dense(n: usize, dense: &[f64]) -> Self {
        Self::from_dense_with(n, dense, |_, _| false)
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry (row, col) in `values`, if it is part of the pattern.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let range = self.col_ptr[col]..self.col_ptr[col + 1];
        self.row_idx[range.clone()]
            .binary_search(&row)
            .ok()
            .map(|k| range.start + k)
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (col, &xc) in x.iter().enumerate() {
            for k in self.col_ptr[col]..self.col_ptr[col + 1] {
                y[self.row_idx[k]] += self.values[k] * xc;
            }
        }
    }

    /// The row indices narrowed to 32 bits (None when the matrix has 2³² rows or more), for
    /// [`Self::mul_vec_narrow`]; a copy of 4 bytes per entry next to the usize indices.
    pub fn narrow_rows(&self) -> Option<Vec<u32>> {
        u32::try_from(self.n)
            .is_ok()
            .then(|| self.row_idx.iter().map(|&i| i as u32).collect())
    }

    /// y = A x with the row indices `rows32` of [`Self::narrow_rows`]: the product streams 12
    /// instead of 16 bytes per entry (it is bound by that traffic) and sums in the same order
    /// as [`Self::mul_vec`], so the result is bitwise the same.
    pub fn mul_vec_narrow(&self, rows32: &[u32], x: &[f64], y: &mut [f64]) {
        assert_eq!(
            rows32.len(),
            self.row_idx.len(),
            "32-bit rows of another pattern"
        );
        y.iter_mut().for_each(|v| *v = 0.0);
        for (col, &xc) in x.iter().enumerate() {
            let (s, e) = (self.col_ptr[col], self.col_ptr[col + 1]);
            for (&r, &v) in rows32[s..e].iter().zip(&self.values[s..e]) {
                y[r as usize] += v * xc;
            }
        }
    }

    /// The row runs of a pattern whose columns consist of aligned runs of `bs` consecutive
    /// rows (dense `bs` × `bs` blocks on a vertex graph, as every system pattern here with
    /// two or more unknowns per vertex): for
    /// each run in storage order its first row divided by `bs`. None when the pattern is not
    /// so made (or `bs` < 2, or the rows do not fit 32 bits). For [`Self::mul_vec_runs`]: one
    /// 4-byte index per `bs` entries instead of one per entry.
    pub fn row_runs(&self, bs: usize) -> Option<Vec<u32>> {
        if bs < 2 || self.n % bs != 0 || u32::try_from(self.n).is_err() {
            return None;
        }
        let mut runs = Vec::with_capacity(self.nnz() / bs);
        for j in 0..self.n {
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            if (e - s) % bs != 0 {
                return None;
            }
            for k in (s..e).step_by(bs) {
                let r0 = self.row_idx[k];
                if r0 % bs != 0 || (1..bs).any(|t| self.row_idx[k + t] != r0 + t) {
                    return None;
                }
                runs.push((r0 / bs) as u32);
            }
        }
        Some(runs)
    }

    /// y = A x with the row runs `runs` of [`Self::row_runs`]`(bs)`: each run adds `bs`
    /// contiguous values into `bs` contiguous rows. Every y_i receives the same products in
    /// the same (column) order as in [`Self::mul_vec`], so the result is bitwise the same;
    /// on the coupled benchmark's 1.8 M entries it streams 8.8 instead of 12 bytes per entry
    /// and needs no per-entry index arithmetic.
    pub fn mul_vec_runs(&self, bs: usize, runs: &[u32], x: &[f64], y: &mut [f64]) {
        assert_eq!(runs.len() * bs, self.nnz(), "row runs of another pattern");
        y.iter_mut().for_each(|v| *v = 0.0);
        self.add_runs_sized(bs, runs, x, y, |v| v);
    }

    /// [`Self::add_runs`] with the block size as a constant in each arm, so that the inlined
    /// loop is compiled for it (Buckley–Leverett column, 3202 unknowns: the row sums took
    /// 22 µs per call with the run-time size).
    #[inline(always)]
    fn add_runs_sized(
        &self,
        bs: usize,
        runs: &[u32],
        w: &[f64],
        out: &mut [f64],
        g: impl Fn(f64) -> f64,
    ) {
        match bs {
            2 => self.add_runs(2, runs, w, out, g),
            3 => self.add_runs(3, runs, w, out, g),
            4 => self.add_runs(4, runs, w, out, g),
            5 => self.add_runs(5, runs, w, out, g),
            _ => self.add_runs(bs, runs, w, out, g),
        }
    }

    /// out_i += Σ_j g(a_ij) w_j by the row runs, column by column (each row's terms in the
    /// order of a loop over the entries).
    #[inline(always)]
    fn add_runs(
        &self,
        bs: usize,
        runs: &[u32],
        w: &[f64],
        out: &mut [f64],
        g: impl Fn(f64) -> f64,
    ) {
        for (j, &wj) in w.iter().enumerate() {
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            for (&r, v) in runs[s / bs..e / bs]
                .iter()
                .zip(self.values[s..e].chunks_exact(bs))
            {
                let o = &mut out[r as usize * bs..(r as usize + 1) * bs];
                for t in 0..bs {
                    o[t] += g(v[t]) * wj;
                }
            }
        }
    }

    /// Scale row i by `row[i]` and column j by `col[j]`: A ← diag(row) A diag(col). Runs over
    /// contiguous column ranges on the threads of the current pool; every entry gets the
    /// same product as in a serial loop, so the result does not depend on the thread count.
    pub fn scale(&mut self, row: &[f64], col: &[f64]) {
        let (col_ptr, row_idx) = (&self.col_ptr, &self.row_idx);
        column_ranges(col_ptr, self.n, &mut self.values)
            .into_par_iter()
            .for_each(|(c0, c1, values)| {
                let offset = col_ptr[c0];
                for j in c0..c1 {
                    let cj = col[j];
                    for k in col_ptr[j]..col_ptr[j + 1] {
                        values[k - offset] *= row[row_idx[k]] * cj;
                    }
                }
            });
    }

    /// [`Self::scale`] with the row runs `runs` of [`Self::row_runs`]`(bs)`: the row of each
    /// entry from its run instead of its 8-byte row index (a third less memory traffic); the
    /// same product per entry, so bitwise the same.
    pub fn scale_runs(&mut self, bs: usize, runs: &[u32], row: &[f64], col: &[f64]) {
        assert_eq!(runs.len() * bs, self.nnz(), "row runs of another pattern");
        let col_ptr = &self.col_ptr;
        column_ranges(col_ptr, self.n, &mut self.values)
            .into_par_iter()
            .for_each(|(c0, c1, values)| {
                let offset = col_ptr[c0];
                for j in c0..c1 {
                    let cj = col[j];
                    let (s, e) = (col_ptr[j], col_ptr[j + 1]);
                    for (&r, v) in runs[s / bs..e / bs]
                        .iter()
                        .zip(values[s - offset..e - offset].chunks_exact_mut(bs))
                    {
                        let rows = &row[r as usize * bs..(r as usize + 1) * bs];
                        for t in 0..bs {
                            v[t] *= rows[t] * cj;
                        }
                    }
                }
            });
    }

    /// Σ_j |a_ij| w_j for every row i, into `sum` (zeroed first), with the row runs `runs` of
    /// [`Self::row_runs`]`(bs)`: each row's terms in column order, as a loop over the row
    /// indices adds them.
    pub fn weighted_row_sums_runs(&self, bs: usize, runs: &[u32], w: &[f64], sum: &mut [f64]) {
        assert_eq!(runs.len() * bs, self.nnz(), "row runs of another pattern");
        sum.iter_mut().for_each(|v| *v = 0.0);
        self.add_runs_sized(bs, runs, w, sum, f64::abs);
    }

    /// Replace row `row` by the identity row (Dirichlet condition), keeping the pattern.
    /// Costs one pass over the columns that hold the row: use [`CscMatrix::row_positions`]
    /// to precompute them when this is done repeatedly.
    pub fn row_positions(&self, row: usize) -> Vec<usize> {
        (0..self.n).filter_map(|c| self.position(row, c)).collect()
    }
}

/// Contiguous column ranges of about 64k entries each, at most four per thread of the current
/// pool (the task overhead, microseconds, stays small), with their values: the split of the
/// parallel passes over a CSC matrix's values.
fn column_ranges<'v>(
    col_ptr: &[usize],
    n: usize,
    values: &'v mut [f64],
) -> Vec<(usize, usize, &'v mut [f64])> {
    let nnz = col_ptr[n];
    let parts = (nnz / (1 << 16)).clamp(1, 4 * rayon::current_num_threads());
    let mut ranges = Vec::with_capacity(parts);
    let mut rest = values;
    let mut first_col = 0;
    for t in 1..=parts {
        let last_col = if t == parts {
            n
        } else {
            let target = nnz * t / parts;
            col_ptr.partition_point(|&p| p < target).clamp(first_col, n)
        };
        let len = col_ptr[last_col] - col_ptr[first_col];
        let (head, tail) = rest.split_at_mut(len);
        ranges.push((first_col, last_col, head));
        rest = tail;
        first_col = last_col;
    }
    ranges
}

#[cfg(test)]
mod tests {
    use super::*;

    /// From a dense array: the nonzeros in column order with sorted rows, the kept zeros
    /// added to the pattern, and the product that of the dense matrix.
    #[test]
    fn from_dense_keeps_the_nonzeros_and_the_asked_pattern() {
        let dense = [2.0, 0.0, -1.0, 0.0, 3.0, 0.0, 4.0, 0.0, 5.0];
        let a = CscMatrix::from_dense(3, &dense);
        assert_eq!(a.col_ptr, vec![0, 2, 3, 5]);
        assert_eq!(a.row_idx, vec![0, 2, 1, 0, 2]);
        assert_eq!(a.values, vec![2.0, 4.0, 3.0, -1.0, 5.0]);
        let mut y = vec![0.0; 3];
        a.mul_vec(&[1.0, 2.0, 3.0], &mut y);
        assert_eq!(y, vec![2.0 - 3.0, 6.0, 4.0 + 15.0]);
        let b = CscMatrix::from_dense_with(3, &dense, |i, j| i == 1 && j == 0);
        assert_eq!(b.row_idx, vec![0, 1, 2, 1, 0, 2]);
        assert_eq!(b.values[1], 0.0);
    }

    /// The product with 32-bit row indices is bitwise the product with the usize ones (the
    /// same additions in the same order), on a matrix with repeated rows per column range.
    #[test]
    fn narrow_product_is_bitwise_the_product() {
        let n = 500;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            let mut rows: Vec<usize> = (0..(j % 9 + 1)).map(|k| (j * 31 + k * 17) % n).collect();
            rows.sort_unstable();
            rows.dedup();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        let values: Vec<f64> = (0..row_idx.len())
            .map(|k| (k as f64 * 0.731).sin())
            .collect();
        let a = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.113).cos() * 1e3).collect();
        let (mut y, mut y32) = (vec![0.0; n], vec![1.0; n]);
        a.mul_vec(&x, &mut y);
        a.mul_vec_narrow(&a.narrow_rows().unwrap(), &x, &mut y32);
        assert!(y.iter().zip(&y32).all(|(p, q)| p.to_bits() == q.to_bits()));
        assert!(y.iter().any(|v| *v != 0.0));
    }

    /// The product by row runs equals the plain product bitwise on a block pattern, for the
    /// fixed block sizes and the general one, and so do the scaling (on a pattern large
    /// enough to be split into several column ranges) and the weighted row sums by runs;
    /// patterns without aligned runs have none.
    #[test]
    fn run_product_is_bitwise_the_product() {
        use crate::assembly::sparsity::BlockPattern;
        use crate::mesh::structured_box::structured_box;
        let mesh = structured_box([3, 2, 2], [1.0, 1.0, 1.0]).expect("mesh");
        let large = structured_box([12, 12, 12], [1.0, 1.0, 1.0]).expect("mesh");
        for bs in 2..=6 {
            let mut a = BlockPattern::new(&mesh, bs).matrix;
            for (k, v) in a.values.iter_mut().enumerate() {
                *v = ((k * 7919) % 1000) as f64 * 0.013 - 6.1;
            }
            let runs = a.row_runs(bs).expect("aligned runs");
            let x: Vec<f64> = (0..a.n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
            let (mut y, mut y_runs) = (vec![0.0; a.n], vec![f64::NAN; a.n]);
            a.mul_vec(&x, &mut y);
            a.mul_vec_runs(bs, &runs, &x, &mut y_runs);
            assert!(
                y.iter()
                    .zip(&y_runs)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "bs {bs}"
            );
            // Scaling and weighted row sums by runs: bitwise those by row indices, the scaling
            // on a pattern of 2 · 2197 · 27 · bs entries (at least 237 276: several ranges).
            let mut big = BlockPattern::new(&large, bs).matrix;
            for (k, v) in big.values.iter_mut().enumerate() {
                *v = ((k * 7919) % 1000) as f64 * 0.013 - 6.1;
            }
            assert!(big.nnz() > 2 << 16);
            let big_runs = big.row_runs(bs).expect("aligned runs");
            let row: Vec<f64> = (0..big.n).map(|i| 1.0 / (1.0 + i as f64 * 0.37)).collect();
            let col: Vec<f64> = (0..big.n).map(|j| (j as f64 * 0.53).exp()).collect();
            let (mut by_rows, mut by_runs) = (big.clone(), big.clone());
            by_rows.scale(&row, &col);
            by_runs.scale_runs(bs, &big_runs, &row, &col);
            assert!(
                by_rows
                    .values
                    .iter()
                    .zip(&by_runs.values)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "scale, bs {bs}"
            );
            let col: Vec<f64> = (0..a.n).map(|j| (j as f64 * 0.53).exp()).collect();
            let mut expected = vec![0.0; a.n];
            for (j, &cj) in col.iter().enumerate() {
                for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                    expected[a.row_idx[k]] += a.values[k].abs() * cj;
                }
            }
            let mut sums = vec![f64::NAN; a.n];
            a.weighted_row_sums_runs(bs, &runs, &col, &mut sums);
            assert!(
                expected
                    .iter()
                    .zip(&sums)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "row sums, bs {bs}"
            );
        }
        // A tridiagonal matrix has no aligned runs: column 1 holds the three rows 0, 1, 2 (not
        // runs of 2), column 0 two rows (not a run of 5, the only other divisor of n = 5).
        let n: usize = 5;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            row_idx.extend((j.saturating_sub(1)..(j + 2).min(n)).collect::<Vec<_>>());
            col_ptr.push(row_idx.len());
        }
        let tri = CscMatrix {
            n,
            col_ptr,
            values: vec![1.0; row_idx.len()],
            row_idx,
        };
        assert!(tri.row_runs(2).is_none() && tri.row_runs(5).is_none());
        assert!(tri.row_runs(1).is_none());
    }

    /// The scaling over column ranges gives every entry the serial product, bitwise, on one
    /// thread and on three (a matrix of 300 000 entries, so it is split into several ranges).
    #[test]
    fn scale_equals_the_serial_product_on_any_thread_count() {
        let n = 3000;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            // 100 rows per column, some columns shorter, so the ranges are uneven.
            let len = if j % 7 == 0 { 37 } else { 100 };
            row_idx.extend((0..len).map(|k| (j * 13 + k * 29) % n));
            let start = *col_ptr.last().unwrap();
            row_idx[start..].sort_unstable();
            col_ptr.push(row_idx.len());
        }
        let values: Vec<f64> = (0..row_idx.len())
            .map(|k| ((k * 7919) % 1000) as f64 * 0.37 - 150.0)
            .collect();
        let a = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values,
        };
        let row: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let col: Vec<f64> = (0..n).map(|j| (j as f64 * 0.01).exp()).collect();
        let mut expected = a.values.clone();
        for (j, cj) in col.iter().enumerate() {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                expected[k] *= row[a.row_idx[k]] * cj;
            }
        }
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut b = a.clone();
            pool.install(|| b.scale(&row, &col));
            assert!(
                b.values
                    .iter()
                    .zip(&expected)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "{threads} threads"
            );
        }
    }
}
