//! Quadrature points of one hexahedral cell with physical weights, shape values and gradients.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use super::q1;
use super::quadrature::gauss_legendre_cube;
use crate::error::{Error, Result};
use crate::mesh::HexMesh;

/// One quadrature point in a cell: `∫_cell f dx ≈ Σ_q weight_q f(x_q)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadPoint {
    /// Gauss weight × det J \[m³\].
    pub weight: f64,
    /// Physical position \[m\].
    pub x: [f64; 3],
    /// Shape values `N_j(x)` of the 8 cell vertices (local order).
    pub shape: [f64; 8],
    /// Physical gradients `∇N_j = J^{−T} ∇_ξ N_j` \[1/m\].
    pub grad: [[f64; 3]; 8],
}

/// Tensor Gauss–Legendre points (`points_per_direction`³, 1..=4 per direction) of cell `cell`.
/// 2×2×2 (docs/model.md §4) integrates the Q1 stiffness exactly on parallelepipeds.
/// Errors: unknown cell, unsupported rule, or `det J ≤ 0` at a point (names the cell).
pub fn cell_quadrature(
    mesh: &HexMesh,
    cell: usize,
    points_per_direction: usize,
) -> Result<Vec<QuadPoint>> {
    if cell >= mesh.cells.len() {
        return Err(Error::invalid(
            "cell",
            cell,
            format!("a cell index below {}", mesh.cells.len()),
        ));
    }
    let rule = gauss_legendre_cube(points_per_direction)?;
    let x = mesh.cell_coords(cell);
    let edges = q1::CellEdges::new(&x);
    rule.iter()
        .map(|&(xi, w)| {
            let (shape, grad, det) =
                q1::shape_and_gradients_on(&edges, xi).ok_or_else(|| Error::Mesh {
                    message: format!(
                        "cell {cell}: det J ≤ 0 at reference point {xi:?} (inverted or degenerate)"
                    ),
                })?;
            Ok(QuadPoint {
                weight: w * det,
                x: q1::map_point(&x, xi),
                shape,
                grad,
            })
        })
        .collect()
}

/// Quadrature points of every cell, precomputed once per mesh (solution independent):
/// `points_per_direction`³ [`QuadPoint`]s per cell, stored contiguously.
/// Memory: 296 B per point, e.g. 2.4 GB for 10⁶ cells with 2×2×2 points.
#[derive(Debug, Clone)]
pub struct CellQuadratureCache {
    /// Points per cell (`points_per_direction`³).
    pub points_per_cell: usize,
    /// All points, cell by cell.
    pub points: Vec<QuadPoint>,
}

impl CellQuadratureCache {
    /// Precompute [`cell_quadrature`] for all cells of `mesh`; errors as there.
    pub fn new(mesh: &HexMesh, points_per_direction: usize) -> Result<Self> {
        let per = gauss_legendre_cube(points_per_direction)?.len();
        let mut points = Vec::with_capacity(per * mesh.cells.len());
        for c in 0..mesh.cells.len() {
            points.extend(cell_quadrature(mesh, c, points_per_direction)?);
        }
        Ok(CellQuadratureCache {
            points_per_cell: per,
            points,
        })
    }

    /// The quadrature points of cell `c`.
    pub fn cell(&self, c: usize) -> &[QuadPoint] {
        &self.points[c * self.points_per_cell..(c + 1) * self.points_per_cell]
    }
}
