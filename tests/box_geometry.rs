//! Box-method geometry (docs/numerics.md §2): volumes, closure of every sub-control volume, the
//! discrete divergence theorem, and tag areas, on uniform, perturbed and affine meshes.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use vertebrox::fe::box_geometry::{face_quarters, scvf_integration_point, scvf_shape};
use vertebrox::fe::{cell_quadrature, q1, BoxGeometry};
use vertebrox::mesh::{perturb_interior, structured_box, HexMesh};

fn perturbed_box(n: [usize; 3], size: [f64; 3], seed: u64) -> HexMesh {
    let mut m = structured_box(n, size).unwrap();
    perturb_interior(&mut m, 0.2, seed);
    m.validate().unwrap();
    m
}

/// Affine image `x ↦ A x + b` of a rectilinear, non-uniformly spaced box: every cell is a
/// parallelepiped, so every scvf is a planar parallelogram with its ip at the centroid.
fn affine_box() -> HexMesh {
    let mut m = structured_box([4, 3, 5], [1.0, 1.0, 1.0]).unwrap();
    let a = [[1.0, 0.3, -0.2], [0.1, 0.8, 0.25], [-0.15, 0.2, 1.2]]; // det > 0
    for v in m.vertices.iter_mut() {
        // Monotone re-spacing per axis (keeps cells rectilinear before the affine map).
        let s = [v[0] * v[0], 0.5 * v[1] + 0.5 * v[1].powi(3), v[2].sqrt()];
        *v = std::array::from_fn(|r| a[r][0] * s[0] + a[r][1] * s[1] + a[r][2] * s[2] + 0.1);
    }
    m.validate().unwrap();
    m
}

#[test]
fn scv_volumes_sum_to_cell_and_mesh_volume() {
    let size = [0.3, 0.2, 0.5];
    let m = perturbed_box([5, 4, 6], size, 11);
    let g = BoxGeometry::new(&m).unwrap();
    let exact = size[0] * size[1] * size[2]; // boundary vertices are not moved
    let mut total = 0.0;
    for c in 0..m.cells.len() {
        // Cell volume by an independent rule: 3×3×3 Gauss on the whole cell (exact, det J is
        // of degree ≤ 2 per reference direction).
        let vol: f64 = cell_quadrature(&m, c, 3)
            .unwrap()
            .iter()
            .map(|q| q.weight)
            .sum();
        let scv: f64 = g.scv_volume[c].iter().sum();
        assert!((scv - vol).abs() <= 1e-14 * vol, "cell {c}: {scv} vs {vol}");
        assert!(g.scv_volume[c].iter().all(|&v| v > 0.0));
        total += vol;
    }
    let boxes: f64 = g.box_volume.iter().sum();
    assert!((total - exact).abs() <= 1e-13 * exact, "{total} vs {exact}");
    assert!((boxes - exact).abs() <= 1e-13 * exact, "{boxes} vs {exact}");
}

#[test]
fn every_scv_is_closed() {
    // Σ over the scv's faces of (signed) area vectors = 0: 3 interior scvfs + 3 outer-face
    // quarters, for every cell, whether the outer faces are on the boundary or not.
    for m in [perturbed_box([4, 4, 4], [1.0, 2.0, 0.5], 3), affine_box()] {
        let g = BoxGeometry::new(&m).unwrap();
        for c in 0..m.cells.len() {
            let mut sum = [[0.0f64; 3]; 8];
            let mut scale = 0.0f64;
            for f in &g.scvf[c] {
                let (i, j) = (f.local[0] as usize, f.local[1] as usize);
                for d in 0..3 {
                    sum[i][d] += f.area_normal[d];
                    sum[j][d] -= f.area_normal[d];
                }
                scale = scale.max(f.area);
            }
            for face in 0..6 {
                for q in face_quarters(&m, c, face, 0).unwrap() {
                    for d in 0..3 {
                        sum[q.local_vertex as usize][d] += q.unit_normal[d] * q.area;
                    }
                }
            }
            for (k, s) in sum.iter().enumerate() {
                let err = s.iter().map(|x| x.abs()).fold(0.0, f64::max);
                // Round-off of a few area-sized terms.
                assert!(
                    err <= 1e-14 * scale * 8.0,
                    "cell {c} scv {k}: residual {err:e}"
                );
            }
        }
    }
}

/// Σ over the faces of box i of v(x_f)·A_f (interior scvfs with sign, plus boundary
/// quarters), for a vector field v.
fn box_fluxes(m: &HexMesh, g: &BoxGeometry, v: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
    let mut flux = vec![0.0; m.vertices.len()];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    for c in 0..m.cells.len() {
        let x = m.cell_coords(c);
        for (k, f) in g.scvf[c].iter().enumerate() {
            let q = dot(v(scvf_integration_point(&x, k)), f.area_normal);
            flux[m.cells[c][f.local[0] as usize]] += q;
            flux[m.cells[c][f.local[1] as usize]] -= q;
        }
    }
    for b in &g.boundary_scvf {
        flux[b.vertex] += dot(v(b.ip), b.unit_normal) * b.area;
    }
    flux
}

#[test]
fn divergence_theorem_exact_for_linear_fields_on_affine_cells() {
    // v = a + B x with div v = tr B: on parallelepipeds the midpoint rule at the scvf centroid
    // is exact, so Σ_f v·A = tr B · |B_i| to round-off for every box.
    let m = affine_box();
    let g = BoxGeometry::new(&m).unwrap();
    let b = [[0.7, -1.2, 0.4], [2.0, 0.3, -0.5], [0.9, 1.1, -1.6]];
    let tr = b[0][0] + b[1][1] + b[2][2];
    let v = |x: [f64; 3]| {
        std::array::from_fn(|r| 0.5 + b[r][0] * x[0] + b[r][1] * x[1] + b[r][2] * x[2])
    };
    let flux = box_fluxes(&m, &g, v);
    let vmax = 5.0; // |v| ≤ ~5 on this domain; flux terms are ≤ |v| · face area
    for (i, &f) in flux.iter().enumerate() {
        let exact = tr * g.box_volume[i];
        let area_scale = g.box_volume[i].powf(2.0 / 3.0);
        assert!(
            (f - exact).abs() <= 1e-13 * vmax * area_scale,
            "box {i}: {f:e} vs {exact:e}"
        );
    }
    // A constant field has zero net flux out of every box, also on perturbed (trilinear) cells,
    // because every scv is closed.
    let mp = perturbed_box([4, 4, 4], [1.0; 3], 5);
    let gp = BoxGeometry::new(&mp).unwrap();
    for (i, f) in box_fluxes(&mp, &gp, |_| [1.0, -2.0, 0.5])
        .iter()
        .enumerate()
    {
        assert!(f.abs() < 1e-14 * 10.0, "box {i}: {f:e}");
    }
}

#[test]
fn tag_areas_of_box_faces() {
    let size = [0.3, 0.2, 0.5];
    let m = perturbed_box([3, 4, 5], size, 1);
    let g = BoxGeometry::new(&m).unwrap();
    let exact = [
        size[1] * size[2],
        size[1] * size[2],
        size[0] * size[2],
        size[0] * size[2],
        size[0] * size[1],
        size[0] * size[1],
    ];
    for (t, name) in ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]
        .iter()
        .enumerate()
    {
        let id = m.tag_id(name).unwrap();
        let a = g.tag_area(id);
        assert!((a - exact[t]).abs() < 1e-14, "{name}: {a} vs {}", exact[t]);
        // Outward normals: x_min → −x, ..., z_max → +z (planar faces, boundary vertices fixed).
        let axis = t / 2;
        let sign = if t % 2 == 0 { -1.0 } else { 1.0 };
        for b in g.boundary_scvf.iter().filter(|b| b.tag == id) {
            assert!(
                (b.unit_normal[axis] - sign).abs() < 1e-14,
                "{name}: {:?}",
                b.unit_normal
            );
        }
    }
    assert_eq!(g.boundary_scvf.len(), 4 * m.boundary_faces.len());
}

#[test]
fn scvf_normals_point_from_first_to_second_vertex() {
    let m = perturbed_box([3, 3, 3], [1.0; 3], 9);
    let g = BoxGeometry::new(&m).unwrap();
    for c in 0..m.cells.len() {
        for (k, f) in g.scvf[c].iter().enumerate() {
            let xi = m.vertices[m.cells[c][f.local[0] as usize]];
            let xj = m.vertices[m.cells[c][f.local[1] as usize]];
            let d: f64 = (0..3).map(|a| f.area_normal[a] * (xj[a] - xi[a])).sum();
            assert!(d > 0.0, "cell {c} scvf {:?}", f.local);
            // ip shape values are a partition of unity.
            assert!((scvf_shape(k).iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }
}

/// On an affine (sheared, stretched) cell the integration point of each scvf is the centroid
/// of its piece: the mean of the edge midpoint, the two face centres on the edge and the cell
/// centre, computed from the vertex coordinates alone; and the shape values there reproduce
/// that point.
#[test]
fn scvf_integration_points_are_piece_centroids_on_affine_cells() {
    let m = structured_box([1, 1, 1], [1.0, 1.0, 1.0]).unwrap();
    let affine = |p: [f64; 3]| {
        [
            0.3 + 2.0 * p[0] + 0.4 * p[1] - 0.2 * p[2],
            -0.1 + 0.3 * p[0] + 1.5 * p[1] + 0.1 * p[2],
            0.7 - 0.2 * p[0] + 0.25 * p[1] + 0.8 * p[2],
        ]
    };
    let x: [[f64; 3]; 8] = std::array::from_fn(|k| affine(m.vertices[m.cells[0][k]]));
    let mean = |ids: &[usize]| -> [f64; 3] {
        std::array::from_fn(|a| ids.iter().map(|&v| x[v][a]).sum::<f64>() / ids.len() as f64)
    };
    let all: Vec<usize> = (0..8).collect();
    for (k, &[i, j]) in q1::EDGES.iter().enumerate() {
        // The two faces containing edge (i, j): the faces whose vertex lists hold both.
        let faces: Vec<[usize; 4]> = q1::FACE_VERTICES
            .iter()
            .filter(|f| f.contains(&i) && f.contains(&j))
            .copied()
            .collect();
        assert_eq!(faces.len(), 2, "edge {k}");
        let pts = [mean(&[i, j]), mean(&faces[0]), mean(&faces[1]), mean(&all)];
        let centroid: [f64; 3] =
            std::array::from_fn(|a| pts.iter().map(|p| p[a]).sum::<f64>() / 4.0);
        let ip = scvf_integration_point(&x, k);
        let shape = scvf_shape(k);
        for a in 0..3 {
            assert!(
                (ip[a] - centroid[a]).abs() < 1e-14,
                "scvf {k}: {ip:?} vs {centroid:?}"
            );
            let from_shape: f64 = (0..8).map(|v| shape[v] * x[v][a]).sum();
            assert!((from_shape - centroid[a]).abs() < 1e-14, "scvf {k}");
        }
    }
}

#[test]
fn inverted_cell_is_named() {
    let mut m = structured_box([2, 1, 1], [2.0, 1.0, 1.0]).unwrap();
    let c = m.cells[1];
    m.cells[1] = [c[4], c[5], c[6], c[7], c[0], c[1], c[2], c[3]];
    let e = BoxGeometry::new(&m).unwrap_err().to_string();
    assert!(e.contains("cell 1"), "{e}");
    let e = cell_quadrature(&m, 1, 2).unwrap_err().to_string();
    assert!(e.contains("cell 1"), "{e}");
}

/// With several bad cells the lowest-numbered one is named, whichever thread meets its cell
/// first (the cells are set up in parallel): the same error on pools of 1 and 2 threads.
#[test]
fn the_first_of_several_inverted_cells_is_named() {
    let mut m = structured_box([64, 1, 1], [64.0, 1.0, 1.0]).unwrap();
    for bad in [40, 17, 63] {
        let c = m.cells[bad];
        m.cells[bad] = [c[4], c[5], c[6], c[7], c[0], c[1], c[2], c[3]];
    }
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let e = pool
            .install(|| BoxGeometry::new(&m))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell 17 "), "{threads} threads: {e}");
    }
}
