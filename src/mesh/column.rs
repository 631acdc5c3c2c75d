//! One-cell-thick column along x: the 1D (Buckley–Leverett, Terzaghi) test geometry.

use super::hex_mesh::HexMesh;
use super::structured_box::structured_box;
use crate::error::{Error, Result};

/// `n × 1 × 1` hexahedral column `[0, length_m] × [0, width_m]²` along x, tags as
/// [`super::structured_box::BOX_TAGS`] (`x_min` inflow end, `x_max` outflow end, the other four
/// the lateral walls). With no-flow lateral walls and x-only data the box scheme on it
/// reproduces the 1D scheme (docs/verification.md §6.4).
///
/// Cells are those of [`structured_box`] (cell `i` spans `[i h, (i+1) h]`), but the vertices
/// are numbered station by station: vertex `(i, j, k)` (at x = i h, y = j W, z = k W) has id
/// `4 i + j + 2 k`, so [`station_vertex`]`(i) = 4 i` lies on the axis y = z = 0. Every vertex
/// couples only with the (up to twelve) vertices of its own and the two neighbouring stations,
/// and the vertices of two adjacent stations all couple with each other, so the block pattern
/// is block tridiagonal with full blocks in this order and block ILU(0) of a flow Jacobian on
/// it is its exact LU (no fill falls outside the pattern): with the box's x-fastest order the
/// CPR-GMRES of the Buckley–Leverett column took 1.4× the wall time (800 cells, the same
/// Newton iterations).
pub fn column(n: usize, length_m: f64, width_m: f64) -> Result<HexMesh> {
    validate_column(n, length_m)?;
    if !(width_m.is_finite() && width_m > 0.0) {
        return Err(Error::invalid(
            "width_m",
            width_m,
            "a finite positive length in metres",
        ));
    }
    let mut mesh = structured_box([n, 1, 1], [length_m, width_m, width_m])?;
    // structured_box numbers vertex (i, j, k) i + (n+1)(j + 2k).
    let station_major = |old: usize| {
        let (i, jk) = (old % (n + 1), old / (n + 1));
        4 * i + jk
    };
    let mut vertices = vec![[0.0; 3]; mesh.vertices.len()];
    for (old, x) in mesh.vertices.iter().enumerate() {
        vertices[station_major(old)] = *x;
    }
    mesh.vertices = vertices;
    for cell in mesh.cells.iter_mut() {
        for v in cell.iter_mut() {
            *v = station_major(*v);
        }
    }
    mesh.validate()?;
    Ok(mesh)
}

/// An error unless a column has `n` ≥ 1 cells and a finite positive length `length_m`
/// (shared with the 1D column system, `crate::assembly::column_system`).
pub fn validate_column(n: usize, length_m: f64) -> Result<()> {
    if n == 0 {
        return Err(Error::invalid("n (column cells)", n, "at least 1"));
    }
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(Error::invalid(
            "length_m",
            length_m,
            "a finite positive length in metres",
        ));
    }
    Ok(())
}

/// Id of the vertex of station `i` (x = i h) on the axis y = z = 0 of a [`column()`].
pub fn station_vertex(i: usize) -> usize {
    4 * i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_shape() {
        let m = column(10, 1.0, 0.01).unwrap();
        assert_eq!(m.cells.len(), 10);
        assert_eq!(m.vertices.len(), 44);
        assert_eq!(m.tag_face_counts(), vec![1, 1, 10, 10, 10, 10]);
        // Station-major numbering: vertex 4i + j + 2k at (i h, j W, k W).
        for i in 0..=10 {
            for (jk, [y, z]) in [[0.0, 0.0], [0.01, 0.0], [0.0, 0.01], [0.01, 0.01]]
                .into_iter()
                .enumerate()
            {
                let v = m.vertices[4 * i + jk];
                assert!((v[0] - 0.1 * i as f64).abs() < 1e-15 && v[1] == y && v[2] == z);
            }
            assert_eq!(station_vertex(i), 4 * i);
        }
        // Every cell joins stations i and i + 1 only, with positive volume.
        for (c, cell) in m.cells.iter().enumerate() {
            let mut st: Vec<usize> = cell.iter().map(|v| v / 4).collect();
            st.sort_unstable();
            st.dedup();
            assert_eq!(st, vec![c, c + 1]);
        }
        assert!(m.min_det_j() > 0.0);
        assert!(column(0, 1.0, 0.1)
            .unwrap_err()
            .to_string()
            .contains("n (column cells)"));
        assert!(column(3, -1.0, 0.1)
            .unwrap_err()
            .to_string()
            .contains("length_m"));
    }
}
