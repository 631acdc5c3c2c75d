//! Sparsity pattern of the monolithic Jacobian: vertex blocks coupled through shared cells,
//! stored as CSC with, per cell, the position of each (row vertex, column vertex) block so
//! that element matrices scatter without searching.

use crate::mesh::HexMesh;
use crate::solver::csc_matrix::CscMatrix;

/// The Jacobian's pattern and the per-cell scatter table.
#[derive(Debug, Clone)]
pub struct BlockPattern {
    /// Unknowns per vertex.
    pub block: usize,
    /// Sorted neighbour vertices of each vertex (itself included).
    pub adjacency: Vec<Vec<u32>>,
    /// For cell c and local vertices (a, b): index of vertex `cells[c][a]` in
    /// `adjacency[cells[c][b]]`.
    pub cell_slot: Vec<[[u32; 8]; 8]>,
    /// Empty CSC matrix (zeros) with the pattern.
    pub matrix: CscMatrix,
}

impl BlockPattern {
    /// Build the pattern of `mesh` with `block` unknowns per vertex.
    pub fn new(mesh: &HexMesh, block: usize) -> Self {
        let nv = mesh.vertices.len();
        let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for cell in &mesh.cells {
            for &a in cell {
                adjacency[a].extend(cell.iter().map(|&b| b as u32));
            }
        }
        for adj in &mut adjacency {
            adj.sort_unstable();
            adj.dedup();
        }
        let cell_slot = mesh
            .cells
            .iter()
            .map(|cell| {
                let mut t = [[0u32; 8]; 8];
                for a in 0..8 {
                    for b in 0..8 {
                        let col = &adjacency[cell[b]];
                        t[a][b] = col
                            .binary_search(&(cell[a] as u32))
                            .expect("neighbour in adjacency")
                            as u32;
                    }
                }
                t
            })
            .collect();
        let n = nv * block;
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0usize);
        let nnz: usize = adjacency.iter().map(|a| a.len() * block * block).sum();
        let mut row_idx = Vec::with_capacity(nnz);
        for adj in &adjacency {
            for _cj in 0..block {
                for &i in adj {
                    for ci in 0..block {
                        row_idx.push(i as usize * block + ci);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let matrix = CscMatrix {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
        };
        BlockPattern {
            block,
            adjacency,
            cell_slot,
            matrix,
        }
    }

    /// Position in `values` of the entry (row = vertex `cells[c][a]` component `ci`,
    /// column = vertex `cells[c][b]` component `cj`).
    #[inline]
    pub fn position(&self, col_vertex: usize, slot: u32, ci: usize, cj: usize) -> usize {
        self.matrix.col_ptr[col_vertex * self.block + cj] + slot as usize * self.block + ci
    }

    /// Positions of all entries of row (vertex, component).
    pub fn row_positions(&self, vertex: usize, ci: usize) -> Vec<usize> {
        let mut out = Vec::new();
        for &j in &self.adjacency[vertex] {
            let slot = self.adjacency[j as usize]
                .binary_search(&(vertex as u32))
                .expect("symmetric adjacency") as u32;
            for cj in 0..self.block {
                out.push(self.position(j as usize, slot, ci, cj));
            }
        }
        out
    }
}
