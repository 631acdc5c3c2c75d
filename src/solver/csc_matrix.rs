//! Square sparse matrix in compressed sparse column (CSC) form with a fixed pattern.
//!
//! The pattern is built once per mesh and physics choice; assembly only overwrites `values`.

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

    /// Scale row i by `row[i]` and column j by `col[j]`: A ← diag(row) A diag(col).
    pub fn scale(&mut self, row: &[f64], col: &[f64]) {
        for (j, &cj) in col.iter().enumerate() {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                self.values[k] *= row[self.row_idx[k]] * cj;
            }
        }
    }

    /// Replace row `row` by the identity row (Dirichlet condition), keeping the pattern.
    /// Costs one pass over the columns that hold the row: use [`CscMatrix::row_positions`]
    /// to precompute them when this is done repeatedly.
    pub fn row_positions(&self, row: usize) -> Vec<usize> {
        (0..self.n).filter_map(|c| self.position(row, c)).collect()
    }
}
