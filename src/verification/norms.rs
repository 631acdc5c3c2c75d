//! Error norms of the verification studies (docs/verification.md §3.3).
//!
//! - Displacement (Q1 finite element): `‖u − u_h‖_L2 = (∫_Ω |u − u_h|² dx)^{1/2}` \[m·m^{3/2}\]
//!   and the H1 seminorm `|u − u_h|_H1 = (∫_Ω |∇u − ∇u_h|² dx)^{1/2}` \[m^{3/2}\], by 4×4×4
//!   Gauss quadrature per cell (higher than the 2×2×2 of the assembly, so the quadrature error
//!   of the norm is below the discretisation error it measures).
//! - Box unknowns p, s: the lumped discrete L2 norm `(Σ_i |B_i| e_i²)^{1/2}`, `e_i` the nodal
//!   error and `|B_i|` the box (dual-cell) volume.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor/station notation

use crate::assembly::dof_map::DofMap;
use crate::error::Result;
use crate::fe::box_geometry::BoxGeometry;
use crate::fe::cell_quadrature::cell_quadrature;
use crate::mesh::HexMesh;

/// Displacement errors of one solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplacementErrors {
    /// `‖u − u_h‖_L2` \[m·m^{3/2}\].
    pub l2: f64,
    /// `|u − u_h|_H1` seminorm \[m^{3/2}\].
    pub h1: f64,
}

/// FE L2 and H1-seminorm errors of the displacement in `x` against `exact(x) = (u, ∇u)` with
/// `grad_u[i][j] = ∂u_i/∂x_j`, by 4×4×4 Gauss quadrature per cell.
///
/// Errors: a layout without displacement unknowns (rigid skeleton), or a degenerate cell (the
/// error of [`cell_quadrature`]).
pub fn displacement_errors(
    mesh: &HexMesh,
    dofs: &DofMap,
    x: &[f64],
    exact: impl Fn([f64; 3]) -> ([f64; 3], [[f64; 3]; 3]),
) -> Result<DisplacementErrors> {
    let uo = dofs.u.ok_or_else(|| {
        crate::error::Error::invalid(
            "physics",
            "rigid",
            "coupled mechanics (displacement unknowns) for a displacement error",
        )
    })?;
    let bs = dofs.block;
    let (mut l2, mut h1) = (0.0, 0.0);
    for (c, cell) in mesh.cells.iter().enumerate() {
        let mut u = [[0.0; 3]; 8];
        for a in 0..8 {
            for k in 0..3 {
                u[a][k] = x[cell[a] * bs + uo + k];
            }
        }
        for q in cell_quadrature(mesh, c, 4)? {
            let (ue, ge) = exact(q.x);
            let mut uh = [0.0; 3];
            let mut gh = [[0.0; 3]; 3];
            for a in 0..8 {
                for k in 0..3 {
                    uh[k] += q.shape[a] * u[a][k];
                    for l in 0..3 {
                        gh[k][l] += u[a][k] * q.grad[a][l];
                    }
                }
            }
            for k in 0..3 {
                l2 += q.weight * (uh[k] - ue[k]).powi(2);
                for l in 0..3 {
                    h1 += q.weight * (gh[k][l] - ge[k][l]).powi(2);
                }
            }
        }
    }
    Ok(DisplacementErrors {
        l2: l2.sqrt(),
        h1: h1.sqrt(),
    })
}

/// Lumped discrete L2 norm `(Σ_i |B_i| (v_i − exact(x_i))²)^{1/2}` of nodal values `v`.
pub fn lumped_l2_error(
    mesh: &HexMesh,
    geometry: &BoxGeometry,
    values: &[f64],
    exact: impl Fn([f64; 3]) -> f64,
) -> f64 {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| geometry.box_volume[i] * (v - exact(mesh.vertices[i])).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Lumped discrete L2 norm `(Σ_i |B_i| f(x_i)²)^{1/2}` of a nodal function.
pub fn lumped_l2_norm(mesh: &HexMesh, geometry: &BoxGeometry, f: impl Fn([f64; 3]) -> f64) -> f64 {
    (0..mesh.vertices.len())
        .map(|i| geometry.box_volume[i] * f(mesh.vertices[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::structured_box;
    use crate::problem::{Mechanics, Phases, Physics};

    fn layout(n: usize) -> DofMap {
        let physics = Physics {
            mechanics: Mechanics::Coupled,
            phases: Phases::Single {
                fluid: crate::physics::flux_closure::FluidLaw::newtonian(1.0).unwrap(),
            },
        };
        DofMap::new(&physics, n)
    }

    #[test]
    fn trilinear_field_has_zero_error_and_constant_offset_has_known_norm() {
        // A trilinear u is represented exactly by Q1: both errors vanish to round-off.
        let mesh = structured_box([3, 2, 2], [1.0, 2.0, 0.5]).unwrap();
        let dofs = layout(mesh.vertices.len());
        let f = |p: [f64; 3]| [p[0] * p[1], 2.0 * p[2] - p[0], p[0] * p[1] * p[2]];
        let g = |p: [f64; 3]| {
            [
                [p[1], p[0], 0.0],
                [-1.0, 0.0, 2.0],
                [p[1] * p[2], p[0] * p[2], p[0] * p[1]],
            ]
        };
        let mut x = vec![0.0; dofs.len()];
        for (v, p) in mesh.vertices.iter().enumerate() {
            for k in 0..3 {
                x[v * dofs.block + k] = f(*p)[k];
            }
        }
        let e = displacement_errors(&mesh, &dofs, &x, |p| (f(p), g(p))).unwrap();
        assert!(e.l2 < 1e-14 && e.h1 < 1e-13, "{e:?}");
        // Offset u_x by 1: L2 error = sqrt(|Ω|) = 1 (volume 1·2·0.5), H1 error 0.
        let e = displacement_errors(&mesh, &dofs, &x, |p| {
            let mut u = f(p);
            u[0] += 1.0;
            (u, g(p))
        })
        .unwrap();
        assert!((e.l2 - 1.0).abs() < 1e-12 && e.h1 < 1e-13, "{e:?}");
        // Lumped norm of the constant 1 is sqrt(Σ|B_i|) = sqrt(|Ω|) = 1.
        let geom = BoxGeometry::new(&mesh).unwrap();
        assert!((lumped_l2_norm(&mesh, &geom, |_| 1.0) - 1.0).abs() < 1e-12);
        let zeros = vec![0.0; mesh.vertices.len()];
        assert!((lumped_l2_error(&mesh, &geom, &zeros, |_| 2.0) - 2.0).abs() < 1e-12);
    }
}
