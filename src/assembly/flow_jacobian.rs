//! The flow rows × flow columns of a coupled system's Jacobian (the fluid balances' pressure
//! and saturation derivatives), in a compact CSC matrix of their own that the cells scatter
//! into, stored into the global Jacobian in one pass afterwards.
//!
//! With displacement unknowns the global Jacobian has 5 unknowns per vertex, and only the
//! 2 × 2 flow corner of each vertex block changes between assemblies (the momentum rows and
//! the deformation columns come from constant factors, [`super::tpm_system`]). Scattered
//! straight into the global values, the cells' flow entries land in 2 of every 5 rows of
//! columns 2.5 times longer: on the benchmark cylinder (2560 cells, 14 725 unknowns) the
//! scatter into the 14 MB of global values took 9.5 ns per entry, 3.6 times the 2.6 ns of
//! the rigid system's 2.3 MB, the same entries and the same cell order. Here the cells add
//! into the compact block (the rigid system's layout and size), and one pass in column order
//! sets the global values: the constant parts, then the flow block in its places.
//!
//! Every entry receives the same contributions in the same order as the direct scatter
//! (starting from zero), so the global Jacobian is bitwise the same.

use super::sparsity::BlockPattern;
use crate::solver::csc_matrix::CscMatrix;
use rayon::prelude::*;

/// The flow block of a [`BlockPattern`]'s Jacobian in CSC form: column (v, f) holds the rows
/// (w, g) of every neighbour w of v (in the pattern's adjacency order) for the flow offsets
/// g, f of `offsets`.
#[derive(Debug, Clone)]
pub struct FlowJacobian {
    /// Unknowns per vertex of the global system.
    block: usize,
    /// Offsets of the flow unknowns within a global vertex block, increasing.
    offsets: Vec<usize>,
    /// Column pointers (`n_vertices · offsets.len() + 1`).
    col_ptr: Vec<usize>,
    /// Values, `offsets.len()` rows per neighbour block.
    values: Vec<f64>,
}

impl FlowJacobian {
    /// The flow block of `pattern` for the flow `offsets` (increasing, each below the block
    /// size), zero.
    pub fn new(pattern: &BlockPattern, offsets: &[usize]) -> Self {
        assert!(
            offsets.windows(2).all(|w| w[0] < w[1]) && offsets.iter().all(|&o| o < pattern.block),
            "flow offsets increasing, inside the vertex block"
        );
        let nf = offsets.len();
        let mut col_ptr = Vec::with_capacity(pattern.adjacency.len() * nf + 1);
        col_ptr.push(0usize);
        for adj in &pattern.adjacency {
            for _ in 0..nf {
                col_ptr.push(col_ptr.last().expect("non-empty") + adj.len() * nf);
            }
        }
        let nnz = *col_ptr.last().expect("non-empty");
        FlowJacobian {
            block: pattern.block,
            offsets: offsets.to_vec(),
            col_ptr,
            values: vec![0.0; nnz],
        }
    }

    /// Flow unknowns per vertex.
    pub fn flow_block(&self) -> usize {
        self.offsets.len()
    }

    /// Offsets of the flow unknowns within a global vertex block.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// Column pointers and values, for the scatter (column (v, f) at `v · nf + f`, block
    /// slot `k` of its neighbours at rows `k · nf ..`).
    pub fn parts_mut(&mut self) -> (&[usize], &mut [f64]) {
        (&self.col_ptr, &mut self.values)
    }

    /// The values (column (v, f) at `v · nf + f`, neighbour slot `k` at rows `k · nf ..`): the
    /// flow rows × flow columns of the global Jacobian in that sub-matrix's CSC order, since
    /// the adjacency is sorted.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Position in [`Self::values`] of row (`w`, flow index `g`) in column (`v`, flow index
    /// `f`); None when w is no neighbour of v in `pattern` (the pattern of the construction).
    pub fn position(
        &self,
        pattern: &BlockPattern,
        v: usize,
        f: usize,
        w: usize,
        g: usize,
    ) -> Option<usize> {
        let nf = self.offsets.len();
        let slot = pattern.adjacency[v].binary_search(&(w as u32)).ok()?;
        Some(self.col_ptr[v * nf + f] + slot * nf + g)
    }

    /// Set the entries `row` to zero and `diagonal` to one (a Dirichlet row, as the global
    /// Jacobian gets it).
    pub fn set_dirichlet_row(&mut self, row: &[usize], diagonal: usize) {
        for &p in row {
            self.values[p] = 0.0;
        }
        self.values[diagonal] = 1.0;
    }

    /// Set every value to zero.
    pub fn zero(&mut self) {
        self.values.par_iter_mut().for_each(|v| *v = 0.0);
    }

    /// Set `global` (the Jacobian of the pattern given at construction): every value first
    /// by `fill(lo, out)` for the positions `lo .. lo + out.len()` (the entries outside the
    /// flow block), then the flow block's values in their places. In parallel over contiguous
    /// vertex ranges, a few per thread (assignments only: the result does not depend on the
    /// number of threads, as long as `fill` sets each position by its index alone).
    pub fn store_into(&self, global: &mut CscMatrix, fill: impl Fn(usize, &mut [f64]) + Sync) {
        let (bs, nf) = (self.block, self.offsets.len());
        let nv = (self.col_ptr.len() - 1) / nf.max(1);
        assert_eq!(global.n, nv * bs, "flow block: the global pattern");
        let parts = (4 * rayon::current_num_threads()).clamp(1, nv.max(1));
        let bounds: Vec<usize> = (0..=parts).map(|k| k * nv / parts).collect();
        // Split the global values at the vertex-range boundaries (a vertex's bs columns are
        // contiguous).
        let mut slices = Vec::with_capacity(parts);
        let mut rest = &mut global.values[..];
        for k in 0..parts {
            let len = global.col_ptr[bounds[k + 1] * bs] - global.col_ptr[bounds[k] * bs];
            let (head, tail) = rest.split_at_mut(len);
            slices.push(head);
            rest = tail;
        }
        let g_col_ptr = &global.col_ptr;
        slices.into_par_iter().enumerate().for_each(|(k, out)| {
            let offset = g_col_ptr[bounds[k] * bs];
            fill(offset, out);
            for v in bounds[k]..bounds[k + 1] {
                for (f, &cj) in self.offsets.iter().enumerate() {
                    let fc = v * nf + f;
                    let src = &self.values[self.col_ptr[fc]..self.col_ptr[fc + 1]];
                    let base = g_col_ptr[v * bs + cj] - offset;
                    debug_assert_eq!(
                        (g_col_ptr[v * bs + cj + 1] - g_col_ptr[v * bs + cj]) / bs,
                        src.len() / nf
                    );
                    for (slot, block) in src.chunks_exact(nf).enumerate() {
                        let at = base + slot * bs;
                        for (g, &ci) in self.offsets.iter().enumerate() {
                            out[at + ci] = block[g];
                        }
                    }
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::structured_box::structured_box;

    /// Storing writes exactly the flow rows × flow columns of the global pattern, each value
    /// at the row and column it stands for, and leaves every other entry alone.
    #[test]
    fn stores_the_flow_entries_in_place() {
        let mesh = structured_box([2, 1, 2], [1.0, 1.0, 1.0]).expect("mesh");
        let (bs, offsets) = (5, [3, 4]);
        let pattern = BlockPattern::new(&mesh, bs);
        let mut flow = FlowJacobian::new(&pattern, &offsets);
        // Encode each flow value as its global (row, column): value = row · 10⁴ + column.
        let nv = pattern.adjacency.len();
        {
            let (col_ptr, values) = flow.parts_mut();
            for v in 0..nv {
                for (f, &cj) in offsets.iter().enumerate() {
                    let fc = v * 2 + f;
                    for (slot, &w) in pattern.adjacency[v].iter().enumerate() {
                        for (g, &ci) in offsets.iter().enumerate() {
                            let row = w as usize * bs + ci;
                            values[col_ptr[fc] + slot * 2 + g] =
                                (row * 10_000 + v * bs + cj) as f64;
                        }
                    }
                }
            }
        }
        // The other entries from `fill`: their position, negated (and −0.5 for position 0).
        let mut global = pattern.matrix.clone();
        flow.store_into(&mut global, |lo, out| {
            for (i, x) in out.iter_mut().enumerate() {
                *x = if lo + i == 0 {
                    -0.5
                } else {
                    -((lo + i) as f64)
                };
            }
        });
        let mut stored = 0;
        for col in 0..global.n {
            for k in global.col_ptr[col]..global.col_ptr[col + 1] {
                let row = global.row_idx[k];
                if offsets.contains(&(row % bs)) && offsets.contains(&(col % bs)) {
                    assert_eq!(
                        global.values[k],
                        (row * 10_000 + col) as f64,
                        "({row}, {col})"
                    );
                    stored += 1;
                } else {
                    let filled = if k == 0 { -0.5 } else { -(k as f64) };
                    assert_eq!(global.values[k], filled, "({row}, {col}) not from fill");
                }
            }
        }
        assert_eq!(stored, flow.values.len());
        assert!(stored > 0);
    }
}
