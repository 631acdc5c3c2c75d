//! Structured box meshes `[0, L_x] × [0, L_y] × [0, L_z]` and their seeded interior distortion.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use super::hex_mesh::{BoundaryFace, HexMesh};
use crate::error::{Error, Result};

/// Boundary tags of a box, in tag-id order; tag id `f` is local face `f` of the cells on it
/// (Dune face order ξ=0, ξ=1, η=0, η=1, ζ=0, ζ=1 with ξ ∥ x, η ∥ y, ζ ∥ z).
pub const BOX_TAGS: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// Uniform `n_x × n_y × n_z` hexahedral mesh of the box `[0, size_m[0]] × … ` (origin at 0).
///
/// Vertex `(i, j, k)` has id `i + (n_x+1)(j + (n_y+1) k)`; cell `(i, j, k)` has id
/// `i + n_x (j + n_y k)` and its local ξ, η, ζ axes along x, y, z. Tags: [`BOX_TAGS`].
/// Errors: a zero cell count, or a size that is not finite and positive.
pub fn structured_box(cells: [usize; 3], size_m: [f64; 3]) -> Result<HexMesh> {
    let axes = ["x", "y", "z"];
    for a in 0..3 {
        if cells[a] == 0 {
            return Err(Error::invalid(
                format!("cells[{}] (n_{})", a, axes[a]),
                cells[a],
                "at least 1 cell per direction",
            ));
        }
        if !(size_m[a].is_finite() && size_m[a] > 0.0) {
            return Err(Error::invalid(
                format!("size_m[{}] (L_{})", a, axes[a]),
                size_m[a],
                "a finite positive length in metres",
            ));
        }
    }
    let [nx, ny, nz] = cells;
    let n_cells = nx
        .checked_mul(ny)
        .and_then(|v| v.checked_mul(nz))
        .filter(|&n| n <= 200_000_000)
        .ok_or_else(|| {
            Error::invalid(
                "cells",
                format!("{nx},{ny},{nz}"),
                "at most 2e8 cells in total",
            )
        })?;
    let vid = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                vertices.push([
                    size_m[0] * i as f64 / nx as f64,
                    size_m[1] * j as f64 / ny as f64,
                    size_m[2] * k as f64 / nz as f64,
                ]);
            }
        }
    }
    let mut cells_v = Vec::with_capacity(n_cells);
    let mut boundary_faces = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = cells_v.len();
                cells_v.push([
                    vid(i, j, k),
                    vid(i + 1, j, k),
                    vid(i + 1, j + 1, k),
                    vid(i, j + 1, k),
                    vid(i, j, k + 1),
                    vid(i + 1, j, k + 1),
                    vid(i + 1, j + 1, k + 1),
                    vid(i, j + 1, k + 1),
                ]);
                let on = [
                    i == 0,
                    i + 1 == nx,
                    j == 0,
                    j + 1 == ny,
                    k == 0,
                    k + 1 == nz,
                ];
                for (f, &b) in on.iter().enumerate() {
                    if b {
                        boundary_faces.push(BoundaryFace {
                            cell: c,
                            local_face: f as u8,
                            tag: f as u32,
                        });
                    }
                }
            }
        }
    }
    Ok(HexMesh {
        vertices,
        material: vec![0; cells_v.len()],
        cells: cells_v,
        boundary_faces,
        tag_names: BOX_TAGS.iter().map(|s| s.to_string()).collect(),
    })
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, seeded, reproducible generator.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform number in `[−1, 1)`.
    pub fn next_symmetric(&mut self) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
        2.0 * u - 1.0
    }
}

/// Move every interior vertex (one on no boundary face) by a seeded random vector whose
/// components are uniform in `[−a h_v, a h_v]`, `a = amplitude_fraction`, `h_v` the shortest
/// cell edge touching the vertex. Boundary vertices stay, so the domain is unchanged.
/// `a < 0.25` keeps structured cells valid (each edge shrinks by less than half); the result
/// is not checked here, call [`HexMesh::validate`].
pub fn perturb_interior(mesh: &mut HexMesh, amplitude_fraction: f64, seed: u64) {
    let nv = mesh.vertices.len();
    let mut h = vec![f64::INFINITY; nv];
    for cell in &mesh.cells {
        for &[i, j] in crate::fe::q1::EDGES.iter() {
            let (a, b) = (cell[i], cell[j]);
            let (pa, pb) = (mesh.vertices[a], mesh.vertices[b]);
            let l = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2))
                .sqrt();
            h[a] = h[a].min(l);
            h[b] = h[b].min(l);
        }
    }
    let mut on_boundary = vec![false; nv];
    for bf in &mesh.boundary_faces {
        for v in mesh.face_vertices(bf.cell, bf.local_face as usize) {
            on_boundary[v] = true;
        }
    }
    let mut rng = SplitMix64::new(seed);
    for v in 0..nv {
        // Draw for every vertex so the pattern depends only on the seed and vertex numbering.
        let d = [
            rng.next_symmetric(),
            rng.next_symmetric(),
            rng.next_symmetric(),
        ];
        if on_boundary[v] || !h[v].is_finite() {
            continue;
        }
        for a in 0..3 {
            mesh.vertices[v][a] += amplitude_fraction * h[v] * d[a];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_tags_and_volume() {
        let m = structured_box([3, 2, 4], [0.3, 0.2, 0.8]).unwrap();
        m.validate().unwrap();
        assert_eq!(m.cells.len(), 24);
        assert_eq!(m.vertices.len(), 4 * 3 * 5);
        // Boundary faces: 2(n_y n_z + n_x n_z + n_x n_y) = 2(8 + 12 + 6) = 52.
        assert_eq!(m.boundary_faces.len(), 52);
        assert_eq!(m.tag_face_counts(), vec![8, 8, 12, 12, 6, 6]);
        // Uniform cells 0.1 × 0.1 × 0.2: det J = cell volume = 2e-3 m³.
        assert!((m.min_det_j() - 2e-3).abs() < 1e-15);
        let (lo, hi) = m.bounding_box();
        assert_eq!(lo, [0.0; 3]);
        assert_eq!(hi, [0.3, 0.2, 0.8]);
    }

    #[test]
    fn bad_input_named() {
        let e = structured_box([0, 1, 1], [1.0; 3]).unwrap_err().to_string();
        assert!(e.contains("cells[0]"), "{e}");
        let e = structured_box([1, 1, 1], [1.0, f64::NAN, 1.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("size_m[1]"), "{e}");
    }

    #[test]
    fn perturbation_keeps_boundary_and_is_seeded() {
        let m0 = structured_box([4, 4, 4], [1.0; 3]).unwrap();
        let mut a = m0.clone();
        let mut b = m0.clone();
        perturb_interior(&mut a, 0.2, 7);
        perturb_interior(&mut b, 0.2, 7);
        assert_eq!(a.vertices, b.vertices);
        a.validate().unwrap();
        let mut moved = 0;
        for (p, q) in a.vertices.iter().zip(&m0.vertices) {
            let interior = q.iter().all(|&x| x > 1e-12 && x < 1.0 - 1e-12);
            if interior {
                moved += (p != q) as usize;
                for d in 0..3 {
                    assert!((p[d] - q[d]).abs() <= 0.2 * 0.25 + 1e-15);
                }
            } else {
                assert_eq!(p, q);
            }
        }
        assert_eq!(moved, 27); // all 3³ interior vertices moved
    }
}
