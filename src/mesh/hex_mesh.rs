//! The unstructured trilinear hexahedral mesh every discretization works on.
//!
//! Local numbering (see [`crate::fe::q1`] for the full tables):
//! - **cell vertices**: VTK_HEXAHEDRON order, reference coordinates
//!   0 (0,0,0), 1 (1,0,0), 2 (1,1,0), 3 (0,1,0), 4 (0,0,1), 5 (1,0,1), 6 (1,1,1), 7 (0,1,1):
//!   0..3 the bottom face counter-clockwise seen from above (from +ζ), 4..7 directly above them.
//!   A valid cell has `det J > 0`, i.e. (x1−x0, x3−x0, x4−x0) is right-handed.
//! - **local faces** (Dune order): 0: ξ = 0 {0,4,7,3}, 1: ξ = 1 {1,2,6,5}, 2: η = 0 {0,1,5,4},
//!   3: η = 1 {3,7,6,2}, 4: ζ = 0 {0,3,2,1}, 5: ζ = 1 {4,5,6,7}
//!   ([`crate::fe::q1::FACE_VERTICES`], listed counter-clockwise seen from outside).

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use crate::error::{Error, Result};
use crate::fe::q1;

/// A boundary face: local face `local_face` (0..6, numbering above) of cell `cell`, carrying
/// boundary tag `tag` (an index into [`HexMesh::tag_names`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundaryFace {
    /// Cell index.
    pub cell: usize,
    /// Local face 0..6 (Dune order: ξ=0, ξ=1, η=0, η=1, ζ=0, ζ=1).
    pub local_face: u8,
    /// Boundary tag id (index into `tag_names`).
    pub tag: u32,
}

/// Hexahedral mesh: vertex coordinates, hex8 connectivity, material ids and tagged boundary faces.
#[derive(Debug, Clone, Default)]
pub struct HexMesh {
    /// Vertex coordinates \[m\].
    pub vertices: Vec<[f64; 3]>,
    /// Hex8 cells, VTK_HEXAHEDRON local order (module docs).
    pub cells: Vec<[usize; 8]>,
    /// Material id per cell.
    pub material: Vec<u32>,
    /// Tagged boundary faces.
    pub boundary_faces: Vec<BoundaryFace>,
    /// Boundary tag names; tag id = index into this vector.
    pub tag_names: Vec<String>,
}

impl HexMesh {
    /// Id of the boundary tag called `name`; the error names the tag and lists the existing ones.
    pub fn tag_id(&self, name: &str) -> Result<u32> {
        self.tag_names
            .iter()
            .position(|t| t == name)
            .map(|i| i as u32)
            .ok_or_else(|| Error::Mesh {
                message: format!(
                    "unknown boundary tag '{name}' (existing tags: {})",
                    if self.tag_names.is_empty() {
                        "none".to_string()
                    } else {
                        self.tag_names.join(", ")
                    }
                ),
            })
    }

    /// The 8 corner coordinates of cell `c` \[m\], in local order.
    pub fn cell_coords(&self, c: usize) -> [[f64; 3]; 8] {
        let ids = &self.cells[c];
        std::array::from_fn(|k| self.vertices[ids[k]])
    }

    /// Global vertex ids of local face `f` of cell `c`.
    pub fn face_vertices(&self, c: usize, f: usize) -> [usize; 4] {
        let ids = &self.cells[c];
        q1::FACE_VERTICES[f].map(|k| ids[k])
    }

    /// Check the mesh: vertex indices in range, finite coordinates, one material per cell,
    /// boundary faces referring to existing cells/faces/tags, every vertex used, and no
    /// inverted or degenerate cell (`det J > 0` at the 8 corners and the centre). The error
    /// names the first offending cell, vertex or face.
    pub fn validate(&self) -> Result<()> {
        let nv = self.vertices.len();
        for (i, v) in self.vertices.iter().enumerate() {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(Error::Mesh {
                    message: format!("vertex {i} has non-finite coordinates {v:?}"),
                });
            }
        }
        if self.material.len() != self.cells.len() {
            return Err(Error::Mesh {
                message: format!(
                    "{} material ids for {} cells (expected one per cell)",
                    self.material.len(),
                    self.cells.len()
                ),
            });
        }
        let mut used = vec![false; nv];
        for (c, cell) in self.cells.iter().enumerate() {
            for &v in cell {
                if v >= nv {
                    return Err(Error::Mesh {
                        message: format!(
                            "cell {c} refers to vertex {v}, but the mesh has {nv} vertices"
                        ),
                    });
                }
                used[v] = true;
            }
            let det = q1::min_corner_det_j(&self.cell_coords(c));
            if det.is_nan() || det <= 0.0 {
                return Err(Error::Mesh {
                    message: format!(
                        "cell {c} is inverted or degenerate (min det J = {det:e} m³ at its \
                         corners/centre; vertices {cell:?})"
                    ),
                });
            }
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(Error::Mesh {
                message: format!("vertex {v} is not used by any cell"),
            });
        }
        for (i, bf) in self.boundary_faces.iter().enumerate() {
            if bf.cell >= self.cells.len() || bf.local_face >= 6 {
                return Err(Error::Mesh {
                    message: format!(
                        "boundary face {i} refers to cell {} local face {} (mesh has {} cells, \
                         faces 0..5)",
                        bf.cell,
                        bf.local_face,
                        self.cells.len()
                    ),
                });
            }
            if bf.tag as usize >= self.tag_names.len() {
                return Err(Error::Mesh {
                    message: format!(
                        "boundary face {i} has tag {} but only {} tag names exist",
                        bf.tag,
                        self.tag_names.len()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices \[m\] (zeros for an empty mesh).
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        if self.vertices.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for a in 0..3 {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
        }
        (lo, hi)
    }

    /// Minimum of `det J` \[m³\] over the corners and centres of all cells (reference cell
    /// `[0,1]³`, so `det J` = 1 for a unit cube); `+∞` for an empty mesh.
    pub fn min_det_j(&self) -> f64 {
        (0..self.cells.len())
            .map(|c| q1::min_corner_det_j(&self.cell_coords(c)))
            .fold(f64::INFINITY, f64::min)
    }

    /// Number of boundary faces carrying each tag (indexed by tag id).
    pub fn tag_face_counts(&self) -> Vec<usize> {
        let mut n = vec![0; self.tag_names.len()];
        for bf in &self.boundary_faces {
            if let Some(x) = n.get_mut(bf.tag as usize) {
                *x += 1;
            }
        }
        n
    }

    /// Drop vertices no cell uses and renumber the rest (keeps their order).
    pub fn remove_unused_vertices(&mut self) {
        let mut new_id = vec![usize::MAX; self.vertices.len()];
        for cell in &self.cells {
            for &v in cell {
                new_id[v] = 0;
            }
        }
        let mut verts = Vec::new();
        for (i, id) in new_id.iter_mut().enumerate() {
            if *id == 0 {
                *id = verts.len();
                verts.push(self.vertices[i]);
            }
        }
        for cell in &mut self.cells {
            for v in cell.iter_mut() {
                *v = new_id[*v];
            }
        }
        self.vertices = verts;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> HexMesh {
        HexMesh {
            vertices: q1::REF_VERTICES.to_vec(),
            cells: vec![[0, 1, 2, 3, 4, 5, 6, 7]],
            material: vec![0],
            boundary_faces: vec![BoundaryFace {
                cell: 0,
                local_face: 4,
                tag: 0,
            }],
            tag_names: vec!["bottom".into()],
        }
    }

    #[test]
    fn validate_accepts_unit_cube_and_names_bad_cells() {
        let m = unit_cube();
        m.validate().unwrap();
        assert_eq!(m.min_det_j(), 1.0); // unit cube: J = I
        let mut inv = m.clone();
        inv.cells[0] = [4, 5, 6, 7, 0, 1, 2, 3]; // upside down: det J = −1
        let e = inv.validate().unwrap_err().to_string();
        assert!(e.contains("cell 0") && e.contains("inverted"), "{e}");
        let mut oob = m.clone();
        oob.cells[0][3] = 99;
        assert!(oob
            .validate()
            .unwrap_err()
            .to_string()
            .contains("vertex 99"));
    }

    #[test]
    fn tag_id_lists_existing_tags() {
        let m = unit_cube();
        assert_eq!(m.tag_id("bottom").unwrap(), 0);
        let e = m.tag_id("inlet").unwrap_err().to_string();
        assert!(e.contains("'inlet'") && e.contains("bottom"), "{e}");
    }
}
