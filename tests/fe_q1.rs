//! Q1 element: exact reproduction of linear fields on distorted cells and of trilinear fields
//! on rectilinear cells, with gradients, at cell quadrature points and box integration points.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use vertebrox::fe::box_geometry::{scvf_integration_point, scvf_shape};
use vertebrox::fe::{cell_quadrature, BoxGeometry, CellQuadratureCache};
use vertebrox::mesh::{perturb_interior, structured_box, HexMesh};

fn interp(
    m: &HexMesh,
    c: usize,
    f: &impl Fn([f64; 3]) -> f64,
    n: &[f64; 8],
    g: &[[f64; 3]; 8],
) -> (f64, [f64; 3]) {
    let mut v = 0.0;
    let mut gr = [0.0; 3];
    for k in 0..8 {
        let fk = f(m.vertices[m.cells[c][k]]);
        v += n[k] * fk;
        for a in 0..3 {
            gr[a] += g[k][a] * fk;
        }
    }
    (v, gr)
}

#[test]
fn linear_fields_exact_on_distorted_cells() {
    // The isoparametric Q1 space contains every affine function of x, on any valid hexahedron.
    let mut m = structured_box([4, 3, 3], [1.0, 0.6, 0.9]).unwrap();
    perturb_interior(&mut m, 0.24, 42);
    m.validate().unwrap();
    let grad = [1.5, -2.0, 0.75];
    let f = |x: [f64; 3]| 0.3 + grad[0] * x[0] + grad[1] * x[1] + grad[2] * x[2];
    let g = BoxGeometry::new(&m).unwrap();
    for c in 0..m.cells.len() {
        for q in cell_quadrature(&m, c, 2).unwrap() {
            let (v, gr) = interp(&m, c, &f, &q.shape, &q.grad);
            assert!((v - f(q.x)).abs() < 1e-14, "cell {c}");
            for a in 0..3 {
                // Gradient error ~ eps · |f| / h with h ~ 0.2.
                assert!((gr[a] - grad[a]).abs() < 1e-12, "cell {c}: {gr:?}");
            }
        }
        let x = m.cell_coords(c);
        for (k, s) in g.scvf[c].iter().enumerate() {
            let (v, gr) = interp(&m, c, &f, &scvf_shape(k), &s.grad);
            assert!((v - f(scvf_integration_point(&x, k))).abs() < 1e-14);
            for a in 0..3 {
                assert!((gr[a] - grad[a]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn trilinear_fields_exact_on_rectilinear_cells() {
    // On axis-aligned (non-uniform) cells the map is separable and x ↦ ξ is affine per axis, so
    // f = Σ c_abc x^a y^b z^c (a, b, c ∈ {0, 1}) lies in the Q1 space.
    let mut m = structured_box([3, 4, 2], [1.0, 1.0, 1.0]).unwrap();
    for v in m.vertices.iter_mut() {
        *v = [
            v[0] * v[0] + 0.2 * v[0],
            2.0 * v[1].powi(3) + v[1],
            0.5 * v[2].sqrt() + 0.5 * v[2],
        ];
    }
    m.validate().unwrap();
    let f = |x: [f64; 3]| {
        1.0 + 2.0 * x[0] - x[1] + 0.5 * x[2] + 3.0 * x[0] * x[1] - x[1] * x[2]
            + 0.7 * x[0] * x[2]
            + 4.0 * x[0] * x[1] * x[2]
    };
    let df = |x: [f64; 3]| {
        [
            2.0 + 3.0 * x[1] + 0.7 * x[2] + 4.0 * x[1] * x[2],
            -1.0 + 3.0 * x[0] - x[2] + 4.0 * x[0] * x[2],
            0.5 - x[1] + 0.7 * x[0] + 4.0 * x[0] * x[1],
        ]
    };
    for c in 0..m.cells.len() {
        for q in cell_quadrature(&m, c, 3).unwrap() {
            let (v, gr) = interp(&m, c, &f, &q.shape, &q.grad);
            assert!((v - f(q.x)).abs() < 1e-13, "cell {c}");
            let e = df(q.x);
            for a in 0..3 {
                // |f| ≤ ~30 on [0,1.2]×[0,3]×[0,1], cells ≥ 0.1 wide: round-off ≤ ~1e-13.
                assert!((gr[a] - e[a]).abs() < 1e-11, "cell {c}: {gr:?} vs {e:?}");
            }
        }
    }
}

#[test]
fn quadrature_integrates_trilinear_jacobian_terms() {
    // ∫_cell 1 dx = volume; 2×2×2 Gauss weights must sum to the cell volume computed by 3×3×3
    // (both exact for det J of degree ≤ 2 per reference direction).
    let mut m = structured_box([3, 3, 3], [1.0; 3]).unwrap();
    perturb_interior(&mut m, 0.2, 3);
    let mut total = 0.0;
    for c in 0..m.cells.len() {
        let v2: f64 = cell_quadrature(&m, c, 2)
            .unwrap()
            .iter()
            .map(|q| q.weight)
            .sum();
        let v3: f64 = cell_quadrature(&m, c, 3)
            .unwrap()
            .iter()
            .map(|q| q.weight)
            .sum();
        assert!((v2 - v3).abs() < 1e-15);
        total += v2;
    }
    assert!((total - 1.0).abs() < 1e-14); // boundary fixed: volume of the unit cube
}

#[test]
fn quadrature_cache_matches_per_cell_rule() {
    let mut m = structured_box([2, 3, 2], [1.0; 3]).unwrap();
    perturb_interior(&mut m, 0.2, 8);
    let cache = CellQuadratureCache::new(&m, 2).unwrap();
    assert_eq!(cache.points_per_cell, 8);
    for c in 0..m.cells.len() {
        assert_eq!(cache.cell(c), cell_quadrature(&m, c, 2).unwrap().as_slice());
    }
}
