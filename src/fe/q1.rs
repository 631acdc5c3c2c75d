//! The trilinear (Q1) hexahedron: reference cell, local numbering, shape functions, Jacobian.
//!
//! Reference cell `[0, 1]³` with coordinates `ξ = (ξ, η, ζ)`. Local vertices follow the
//! **VTK_HEXAHEDRON** order (also Gmsh's hexahedron order), which is the order of
//! [`crate::mesh::HexMesh::cells`]:
//!
//! | local vertex | 0 | 1 | 2 | 3 | 4 | 5 | 6 | 7 |
//! |---|---|---|---|---|---|---|---|---|
//! | ξ | 0 | 1 | 1 | 0 | 0 | 1 | 1 | 0 |
//! | η | 0 | 0 | 1 | 1 | 0 | 0 | 1 | 1 |
//! | ζ | 0 | 0 | 0 | 0 | 1 | 1 | 1 | 1 |
//!
//! i.e. 0..3 the bottom face (ζ = 0) counter-clockwise seen from above, 4..7 the vertices above
//! them. Dune numbering (`i = x + 2y + 4z`, docs/numerics.md §2.2) differs by swapping 2↔3 and
//! 6↔7: [`DUNE_TO_VTK`].
//!
//! Local faces follow the Dune face order (docs/numerics.md §2.2), vertices given in VTK numbers:
//! 0: ξ = 0, 1: ξ = 1, 2: η = 0, 3: η = 1, 4: ζ = 0, 5: ζ = 1 ([`FACE_VERTICES`]).
//!
//! Shape functions `N_k(ξ) = Π_d (ξ_d if ξ_{k,d} = 1 else 1 − ξ_d)`; the isoparametric map
//! `x(ξ) = Σ_k N_k(ξ) x_k`, Jacobian `J_{ad} = ∂x_a/∂ξ_d`, physical gradients
//! `∇N_k = J^{−T} ∇_ξ N_k`.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

/// Reference coordinates of the 8 local vertices (VTK order).
pub const REF_VERTICES: [[f64; 3]; 8] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [1.0, 1.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// Dune local vertex `d` (`d = x + 2y + 4z`) is VTK local vertex `DUNE_TO_VTK[d]`.
pub const DUNE_TO_VTK: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];

/// Vertices of local face `f` (Dune face order: ξ=0, ξ=1, η=0, η=1, ζ=0, ζ=1), VTK numbers,
/// listed counter-clockwise when seen from outside the cell (outward normal by the right-hand rule).
pub const FACE_VERTICES: [[usize; 4]; 6] = [
    [0, 4, 7, 3],
    [1, 2, 6, 5],
    [0, 1, 5, 4],
    [3, 7, 6, 2],
    [0, 3, 2, 1],
    [4, 5, 6, 7],
];

/// Reference axis normal to local face `f` and the value of that coordinate on the face.
pub const FACE_AXIS: [(usize, f64); 6] =
    [(0, 0.0), (0, 1.0), (1, 0.0), (1, 1.0), (2, 0.0), (2, 1.0)];

/// The 12 edges in Dune edge order (docs/numerics.md §2.2 table), VTK vertex numbers `(i, j)`,
/// always with `ξ_i < ξ_j` along the edge's axis ([`EDGE_AXIS`]). Edge k carries interior
/// sub-control-volume face k, separating the scvs of `i` and `j`.
pub const EDGES: [[usize; 2]; 12] = [
    [0, 4],
    [1, 5],
    [3, 7],
    [2, 6],
    [0, 3],
    [1, 2],
    [0, 1],
    [3, 2],
    [4, 7],
    [5, 6],
    [4, 5],
    [7, 6],
];

/// Reference axis along which edge k runs (0: ξ, 1: η, 2: ζ).
pub const EDGE_AXIS: [usize; 12] = [2, 2, 2, 2, 1, 1, 0, 0, 1, 1, 0, 0];

/// Shape function values `N_k(ξ)` at reference point `xi`.
pub fn shape_values(xi: [f64; 3]) -> [f64; 8] {
    let mut n = [0.0; 8];
    for (k, v) in REF_VERTICES.iter().enumerate() {
        let mut p = 1.0;
        for d in 0..3 {
            p *= if v[d] > 0.5 { xi[d] } else { 1.0 - xi[d] };
        }
        n[k] = p;
    }
    n
}

/// Reference gradients `∂N_k/∂ξ_d` at reference point `xi`.
pub fn shape_ref_gradients(xi: [f64; 3]) -> [[f64; 3]; 8] {
    let mut g = [[0.0; 3]; 8];
    for (k, v) in REF_VERTICES.iter().enumerate() {
        // 1D factors and their derivatives.
        let mut f = [0.0; 3];
        let mut df = [0.0; 3];
        for d in 0..3 {
            if v[d] > 0.5 {
                f[d] = xi[d];
                df[d] = 1.0;
            } else {
                f[d] = 1.0 - xi[d];
                df[d] = -1.0;
            }
        }
        g[k] = [
            df[0] * f[1] * f[2],
            f[0] * df[1] * f[2],
            f[0] * f[1] * df[2],
        ];
    }
    g
}

/// Physical position `x(ξ) = Σ N_k(ξ) x_k` of reference point `xi` in a cell with corners `x`.
pub fn map_point(x: &[[f64; 3]; 8], xi: [f64; 3]) -> [f64; 3] {
    let n = shape_values(xi);
    let mut p = [0.0; 3];
    for k in 0..8 {
        for a in 0..3 {
            p[a] += n[k] * x[k][a];
        }
    }
    p
}

/// Jacobian `J_{ad} = ∂x_a/∂ξ_d = Σ_k x_{k,a} ∂N_k/∂ξ_d` \[m\] at reference point `xi`,
/// evaluated edge-wise: column d is the bilinear blend of the 4 edge vectors along axis d,
/// e.g. `∂x/∂ξ = (1−η)(1−ζ)(x1−x0) + η(1−ζ)(x2−x3) + (1−η)ζ(x5−x4) + ηζ(x6−x7)`.
pub fn jacobian(x: &[[f64; 3]; 8], xi: [f64; 3]) -> [[f64; 3]; 3] {
    CellEdges::new(x).jacobian(xi)
}

/// The 12 edge vectors of a cell, by reference axis, in the order [`jacobian`] blends them:
/// computed once by each set-up step that evaluates several Jacobians of one cell (9 in the
/// validity check, 64 for the scv volumes, 12 for the faces, 8 for the cell quadrature, 64
/// for the sources' quadrature) instead of for every Jacobian. [`jacobian`] is this for a
/// single point, so both give the same bits.
#[derive(Debug, Clone, Copy)]
pub struct CellEdges([[[f64; 3]; 4]; 3]);

impl CellEdges {
    /// The edge vectors of the cell with corners `x`.
    pub fn new(x: &[[f64; 3]; 8]) -> Self {
        const E: [[[usize; 2]; 4]; 3] = [
            [[0, 1], [3, 2], [4, 5], [7, 6]], // ξ-edges
            [[0, 3], [1, 2], [4, 7], [5, 6]], // η-edges
            [[0, 4], [1, 5], [3, 7], [2, 6]], // ζ-edges
        ];
        CellEdges(std::array::from_fn(|d| {
            std::array::from_fn(|e| {
                let [p, q] = E[d][e];
                std::array::from_fn(|a| x[q][a] - x[p][a])
            })
        }))
    }

    /// The constant Jacobian of a parallelepiped cell (the four edge vectors along each
    /// reference axis equal, bitwise: the cells of a structured box), whose map is affine,
    /// x(ξ) = x₀ + J ξ; None for any other cell. [`Self::jacobian`] gives the same matrix to
    /// round-off at every point of such a cell (its weights sum to 1).
    pub fn affine_jacobian(&self) -> Option<[[f64; 3]; 3]> {
        let e = &self.0;
        (0..3)
            .all(|d| e[d][1..].iter().all(|v| *v == e[d][0]))
            .then(|| std::array::from_fn(|a| std::array::from_fn(|d| e[d][0][a])))
    }

    /// The Jacobian at reference point `xi` ([`jacobian`]).
    pub fn jacobian(&self, xi: [f64; 3]) -> [[f64; 3]; 3] {
        let [s, t, u] = xi;
        let (s0, t0, u0) = (1.0 - s, 1.0 - t, 1.0 - u);
        let w = [
            [t0 * u0, t * u0, t0 * u, t * u], // ξ-edges (0,1) (3,2) (4,5) (7,6)
            [s0 * u0, s * u0, s0 * u, s * u], // η-edges (0,3) (1,2) (4,7) (5,6)
            [s0 * t0, s * t0, s0 * t, s * t], // ζ-edges (0,4) (1,5) (3,7) (2,6)
        ];
        let mut j = [[0.0; 3]; 3];
        for d in 0..3 {
            for e in 0..4 {
                for a in 0..3 {
                    j[a][d] += w[d][e] * self.0[d][e][a];
                }
            }
        }
        j
    }
}

/// Determinant of a 3×3 matrix.
pub fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// `J^{−T}` and `det J` at reference point `xi`; `None` if `det J ≤ 0` (inverted or degenerate).
pub fn inverse_transpose_jacobian(x: &[[f64; 3]; 8], xi: [f64; 3]) -> Option<([[f64; 3]; 3], f64)> {
    inverse_transpose(jacobian(x, xi))
}

/// `det J` of the Jacobian `j` when it is positive and finite (`None`: the map is inverted or
/// degenerate there).
pub fn positive_det(j: &[[f64; 3]; 3]) -> Option<f64> {
    let det = det3(j);
    (det > 0.0 && det.is_finite()).then_some(det)
}

/// `J^{−T}` and `det J` of the Jacobian `j`; `None` if `det J ≤ 0` or not finite.
fn inverse_transpose(j: [[f64; 3]; 3]) -> Option<([[f64; 3]; 3], f64)> {
    let det = positive_det(&j)?;
    // inverse = adj / det; J^{-T}_{ab} = (J^{-1})_{ba} = cof(J)_{ab} / det.
    let mut cof = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            let (a1, a2) = ((a + 1) % 3, (a + 2) % 3);
            let (b1, b2) = ((b + 1) % 3, (b + 2) % 3);
            cof[a][b] = j[a1][b1] * j[a2][b2] - j[a1][b2] * j[a2][b1];
        }
    }
    let mut jit = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            jit[a][b] = cof[a][b] / det;
        }
    }
    Some((jit, det))
}

/// Shape values, physical gradients `∇N_k = J^{−T} ∇_ξ N_k` \[1/m\] and `det J` \[m³\] at `xi`;
/// `None` if `det J ≤ 0` there.
pub fn shape_and_gradients(
    x: &[[f64; 3]; 8],
    xi: [f64; 3],
) -> Option<([f64; 8], [[f64; 3]; 8], f64)> {
    shape_and_gradients_on(&CellEdges::new(x), xi)
}

/// [`shape_and_gradients`] from the cell's [`CellEdges`] (bitwise the same).
pub fn shape_and_gradients_on(
    edges: &CellEdges,
    xi: [f64; 3],
) -> Option<([f64; 8], [[f64; 3]; 8], f64)> {
    let (jit, det) = inverse_transpose(edges.jacobian(xi))?;
    let n = shape_values(xi);
    let gr = shape_ref_gradients(xi);
    let mut g = [[0.0; 3]; 8];
    for k in 0..8 {
        for a in 0..3 {
            g[k][a] = jit[a][0] * gr[k][0] + jit[a][1] * gr[k][1] + jit[a][2] * gr[k][2];
        }
    }
    Some((n, g, det))
}

/// `det J` at the 8 corners and the centre of the cell: the minimum, used as the validity
/// check of a cell (positive at all corners and the centre).
pub fn min_corner_det_j(x: &[[f64; 3]; 8]) -> f64 {
    let edges = CellEdges::new(x);
    let mut m = det3(&edges.jacobian([0.5, 0.5, 0.5]));
    for v in REF_VERTICES.iter() {
        m = m.min(det3(&edges.jacobian(*v)));
    }
    m
}

/// A sheared, stretched parallelepiped cell x = x₀ + A ξ for tests: its matrix A and its
/// corners. Dyadic entries make every corner and edge vector exact, so the four edges along
/// each axis are equal bitwise (as on a structured box's grid).
#[cfg(test)]
pub(crate) fn parallelepiped(x0: [f64; 3]) -> ([[f64; 3]; 3], [[f64; 3]; 8]) {
    let a = [
        [0.5, 0.125, 0.0],
        [0.0625, 0.25, 0.03125],
        [0.0, -0.03125, 0.125],
    ];
    let x = std::array::from_fn(|k| {
        let v = REF_VERTICES[k];
        std::array::from_fn(|r| x0[r] + a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2])
    });
    (a, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sheared, stretched parallelepiped (x = x₀ + A ξ) is recognised as affine, with the
    /// constant Jacobian A, equal to the pointwise Jacobian to round-off; moving one corner
    /// off the parallelepiped makes it trilinear (None).
    #[test]
    fn parallelepipeds_have_a_constant_jacobian() {
        let (a, x) = parallelepiped([0.25, -0.5, 0.375]);
        let edges = CellEdges::new(&x);
        let j = edges.affine_jacobian().expect("a parallelepiped");
        for xi in [[0.2, 0.7, 0.4], [0.0, 1.0, 0.5], [0.9, 0.1, 0.3]] {
            let jp = edges.jacobian(xi);
            for r in 0..3 {
                for c in 0..3 {
                    // Entries of size ≤ 0.5 blended with weights summing to 1: a few ulps.
                    assert!((jp[r][c] - j[r][c]).abs() <= 1e-15, "{xi:?} [{r}][{c}]");
                    assert!((j[r][c] - a[r][c]).abs() <= 1e-15);
                }
            }
        }
        let mut bent = x;
        bent[6][2] += 1e-3;
        assert!(CellEdges::new(&bent).affine_jacobian().is_none());
    }

    #[test]
    fn partition_of_unity_and_kronecker() {
        // N_k(ξ_j) = δ_kj by construction of the nodal basis; Σ N_k = 1, Σ ∇N_k = 0 everywhere.
        for (j, v) in REF_VERTICES.iter().enumerate() {
            let n = shape_values(*v);
            for k in 0..8 {
                assert_eq!(n[k], if k == j { 1.0 } else { 0.0 });
            }
        }
        let xi = [0.3, 0.7, 0.1];
        let n = shape_values(xi);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let g = shape_ref_gradients(xi);
        for d in 0..3 {
            assert!(g.iter().map(|r| r[d]).sum::<f64>().abs() < 1e-15);
        }
    }

    #[test]
    fn ref_gradients_match_central_differences() {
        // Central differences are exact up to round-off for functions quadratic in each
        // direction; N_k is linear per direction, so the error is ~ eps / h.
        let xi = [0.21, 0.63, 0.47];
        let h = 1e-6;
        let g = shape_ref_gradients(xi);
        for d in 0..3 {
            let mut p = xi;
            let mut m = xi;
            p[d] += h;
            m[d] -= h;
            let (np, nm) = (shape_values(p), shape_values(m));
            for k in 0..8 {
                let fd = (np[k] - nm[k]) / (2.0 * h);
                assert!((fd - g[k][d]).abs() < 1e-9, "k={k} d={d}");
            }
        }
    }

    #[test]
    fn faces_and_edges_consistent_with_reference_coordinates() {
        for (f, verts) in FACE_VERTICES.iter().enumerate() {
            let (axis, val) = FACE_AXIS[f];
            for &v in verts {
                assert_eq!(REF_VERTICES[v][axis], val, "face {f} vertex {v}");
            }
            // Right-hand rule on the reference face gives the outward normal.
            let p: Vec<[f64; 3]> = verts.iter().map(|&v| REF_VERTICES[v]).collect();
            let d1 = sub(p[2], p[0]);
            let d2 = sub(p[3], p[1]);
            let n = cross(d1, d2);
            let outward = if val > 0.5 { 1.0 } else { -1.0 };
            assert!(n[axis] * outward > 0.0, "face {f} orientation");
        }
        for (e, &[i, j]) in EDGES.iter().enumerate() {
            let a = EDGE_AXIS[e];
            assert_eq!(REF_VERTICES[i][a], 0.0);
            assert_eq!(REF_VERTICES[j][a], 1.0);
            for d in 0..3 {
                if d != a {
                    assert_eq!(REF_VERTICES[i][d], REF_VERTICES[j][d]);
                }
            }
        }
        // Dune numbering: d = x + 2y + 4z.
        for (d, &v) in DUNE_TO_VTK.iter().enumerate() {
            let r = REF_VERTICES[v];
            assert_eq!(r[0] as usize + 2 * r[1] as usize + 4 * r[2] as usize, d);
        }
    }

    #[test]
    fn jacobian_equals_sum_of_vertex_gradients() {
        // J = Σ_k x_k ⊗ ∇_ξ N_k (definition) on a distorted cell at an arbitrary point.
        let mut x = REF_VERTICES;
        let shift = [0.1, -0.07, 0.05, 0.12, -0.03, 0.08, -0.11, 0.04];
        for k in 0..8 {
            for a in 0..3 {
                x[k][a] = 2.0 * x[k][a] + shift[(k + 3 * a) % 8];
            }
        }
        let xi = [0.27, 0.81, 0.42];
        let g = shape_ref_gradients(xi);
        let j = jacobian(&x, xi);
        for a in 0..3 {
            for d in 0..3 {
                let r: f64 = (0..8).map(|k| x[k][a] * g[k][d]).sum();
                assert!((j[a][d] - r).abs() < 1e-14, "J[{a}][{d}]");
            }
        }
    }

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
}
