//! Geometry of the box method (vertex-centred control volumes, docs/numerics.md §2–3.1).
//!
//! Each hexahedron splits into 8 **sub-control volumes** (scv k = image of the reference
//! sub-cube between vertex k and the cell centre) separated by 12 interior **sub-control-volume
//! faces** (scvf k = image of the reference quarter-plane on edge k's mid-plane, between the
//! edge midpoint, the centres of the two faces containing the edge and the cell centre).
//! Local numbering: [`crate::fe::q1`] (VTK vertex order, Dune edge and face order).
//!
//! Conventions, used by assembly and tests alike:
//! - **area vector** of a (possibly non-planar) face piece with physical corners `P0..P3` in
//!   cyclic order: `A = ½ (P2 − P0) × (P3 − P1)`. The trilinear map is linear along reference
//!   coordinate lines, so the pieces' edges are straight and `A` is the exact vector area
//!   `∫ n dA` of the curved piece; hence every scv is closed (Σ ±A = 0) to round-off.
//!   `area = |A|`, unit normal `A/|A|` (for a non-planar piece this is the area of its planar
//!   projection, as in DuMux).
//! - **integration point** ([`scvf_integration_point`]): the piece's **reference-space
//!   centre** mapped to physical space, e.g. scvf 6 (edge 0–1) at `ξ = (½, ¼, ¼)`; shape
//!   values and the full Q1 gradients of all 8 cell vertices are evaluated there
//!   (docs/numerics.md §2.2, §3.1). On affine cells this is the centroid of the piece, and the
//!   midpoint rule is exact for linear fields.
//! - **scv volume**: `∫ det J` over the reference sub-cube with 2×2×2 Gauss points (exact:
//!   det J of a trilinear map has degree ≤ 2 in each reference coordinate).
//! - **boundary scvfs**: every tagged boundary face is split into 4 quarters, one per face
//!   corner (reference sub-square between the corner, the two edge midpoints and the face
//!   centre), each attached to the scv of its corner; the normal points out of the cell.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use super::q1;
use crate::error::{Error, FirstError, Result};
use crate::mesh::HexMesh;

/// Interior sub-control-volume face of a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scvf {
    /// Local vertices `(i, j)` whose scvs it separates (the edge's end points).
    pub local: [u8; 2],
    /// Unit normal × area \[m²\], pointing from `local[0]`'s scv to `local[1]`'s.
    pub area_normal: [f64; 3],
    /// Area `|area_normal|` \[m²\].
    pub area: f64,
    /// Physical gradients of the 8 cell shape functions at the integration point \[1/m\]
    /// ([`scvf_integration_point`]; the shape values there, the same in every cell, are
    /// [`scvf_shape`]).
    pub grad: [[f64; 3]; 8],
}

/// Reference-space centre `ξ` of interior scvf `k` (the piece on edge k's mid-plane), e.g.
/// `(½, ¼, ¼)` for scvf 6 (edge 0–1).
pub fn scvf_reference_centre(k: usize) -> [f64; 3] {
    let a = q1::EDGE_AXIS[k];
    let (b, d) = ((a + 1) % 3, (a + 2) % 3);
    let vi = q1::REF_VERTICES[q1::EDGES[k][0]];
    let mut c = [0.5; 3];
    c[b] = 0.5 * (vi[b] + 0.5);
    c[d] = 0.5 * (vi[d] + 0.5);
    c
}

/// Integration point \[m\] of interior scvf `k` of the cell with corners `x`: its reference
/// centre mapped. Computed where needed rather than stored: the geometry of 64³ cells keeps
/// 12 faces per cell, and each stored point and shape-value set added 88 of 320 bytes.
pub fn scvf_integration_point(x: &[[f64; 3]; 8], k: usize) -> [f64; 3] {
    q1::map_point(x, scvf_reference_centre(k))
}

/// Shape values of the 8 cell vertices at interior scvf `k`'s integration point (the same
/// in every cell: they depend only on the reference centre).
pub fn scvf_shape(k: usize) -> [f64; 8] {
    q1::shape_values(scvf_reference_centre(k))
}

/// A face with all fields zero (a placeholder).
const EMPTY_SCVF: Scvf = Scvf {
    local: [0, 0],
    area_normal: [0.0; 3],
    area: 0.0,
    grad: [[0.0; 3]; 8],
};

/// One corner quarter of a tagged boundary face, attached to the scv of `local_vertex`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryScvf {
    /// Cell the face belongs to.
    pub cell: usize,
    /// Local vertex (corner of the face) whose scv owns this piece.
    pub local_vertex: u8,
    /// Global id of that vertex.
    pub vertex: usize,
    /// Boundary tag id.
    pub tag: u32,
    /// Area \[m²\].
    pub area: f64,
    /// Outward unit normal.
    pub unit_normal: [f64; 3],
    /// Integration point \[m\].
    pub ip: [f64; 3],
    /// Shape values of the 8 cell vertices at `ip`.
    pub shape: [f64; 8],
    /// Physical gradients of the 8 cell shape functions at `ip` \[1/m\].
    pub grad: [[f64; 3]; 8],
}

/// Box-method geometry of a whole mesh, precomputed once (solution independent).
#[derive(Debug, Clone)]
pub struct BoxGeometry {
    /// Sub-control volume per cell and local vertex \[m³\].
    pub scv_volume: Vec<[f64; 8]>,
    /// Box (dual cell) volume per vertex `|B_i| = Σ_{e ∋ i} |scv_{e,i}|` (lumped mass) \[m³\].
    pub box_volume: Vec<f64>,
    /// The 12 interior scvfs of each cell, in Dune edge order.
    pub scvf: Vec<[Scvf; 12]>,
    /// Corner quarters of every tagged boundary face, in `mesh.boundary_faces` order (4 each).
    pub boundary_scvf: Vec<BoundaryScvf>,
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

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Images of the 27 reference points `{0, ½, 1}³` (corners, edge midpoints, face centres,
/// centre): the corners of every scv, scvf and face quarter.
struct Lattice([[[[f64; 3]; 3]; 3]; 3]);

impl Lattice {
    fn new(x: &[[f64; 3]; 8]) -> Self {
        const W: [[f64; 2]; 3] = [[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]];
        let mut l = [[[[0.0; 3]; 3]; 3]; 3];
        for (i, wi) in W.iter().enumerate() {
            for (j, wj) in W.iter().enumerate() {
                for (k, wk) in W.iter().enumerate() {
                    let mut p = [0.0; 3];
                    for (v, r) in q1::REF_VERTICES.iter().enumerate() {
                        let w = wi[r[0] as usize] * wj[r[1] as usize] * wk[r[2] as usize];
                        if w != 0.0 {
                            for a in 0..3 {
                                p[a] += w * x[v][a];
                            }
                        }
                    }
                    l[i][j][k] = p;
                }
            }
        }
        Lattice(l)
    }
    /// Image of reference point `p` with coordinates in {0, ½, 1}.
    fn at(&self, p: [f64; 3]) -> [f64; 3] {
        let i = |c: f64| (2.0 * c).round() as usize;
        self.0[i(p[0])][i(p[1])][i(p[2])]
    }
}

/// Vector area of the image of the reference square with centre `c` and half-extents along
/// axes `b` and `d` of 0.25 (oriented by `e_b × e_d`).
fn quarter_vector_area(l: &Lattice, c: [f64; 3], b: usize, d: usize) -> [f64; 3] {
    let corner = |sb: f64, sd: f64| {
        let mut p = c;
        p[b] += 0.25 * sb;
        p[d] += 0.25 * sd;
        l.at(p)
    };
    let p0 = corner(-1.0, -1.0);
    let p1 = corner(1.0, -1.0);
    let p2 = corner(1.0, 1.0);
    let p3 = corner(-1.0, 1.0);
    let a = cross(sub(p2, p0), sub(p3, p1));
    [0.5 * a[0], 0.5 * a[1], 0.5 * a[2]]
}

fn bad_cell(cell: usize, what: &str) -> Error {
    Error::Mesh {
        message: format!("cell {cell}: det J ≤ 0 at {what} (inverted or degenerate cell)"),
    }
}

/// The 12 interior scvfs of a cell with corners `x` (cell index `cell` only for error messages).
pub fn cell_scvfs(x: &[[f64; 3]; 8], cell: usize) -> Result<[Scvf; 12]> {
    let mut out = [EMPTY_SCVF; 12];
    let lattice = Lattice::new(x);
    let edges = q1::CellEdges::new(x);
    for (k, &[i, j]) in q1::EDGES.iter().enumerate() {
        let a = q1::EDGE_AXIS[k];
        let (b, d) = ((a + 1) % 3, (a + 2) % 3); // e_b × e_d = e_a: normal from i to j
        let c = scvf_reference_centre(k);
        let area_normal = quarter_vector_area(&lattice, c, b, d);
        let (_, grad, _) = q1::shape_and_gradients_on(&edges, c)
            .ok_or_else(|| bad_cell(cell, &format!("scvf {k}")))?;
        out[k] = Scvf {
            local: [i as u8, j as u8],
            area_normal,
            area: norm(area_normal),
            grad,
        };
    }
    Ok(out)
}

/// Sub-control volumes \[m³\] of a cell with corners `x`, per local vertex (2×2×2 Gauss per
/// sub-cube, exact for the trilinear map).
pub fn scv_volumes(x: &[[f64; 3]; 8]) -> [f64; 8] {
    let edges = q1::CellEdges::new(x);
    // A parallelepiped: det J constant, each octant an eighth of the cell (the same to
    // round-off as the quadrature, which is exact for it).
    if let Some(j) = edges.affine_jacobian() {
        return [q1::det3(&j) / 8.0; 8];
    }
    scv_volumes_by_quadrature(&edges)
}

/// [`scv_volumes`] by its quadrature, for any cell.
fn scv_volumes_by_quadrature(edges: &q1::CellEdges) -> [f64; 8] {
    let g = 0.5 / 3f64.sqrt(); // Gauss points of [0, ½]: ¼ ∓ (¼)/√3
    let pts = [0.25 - 0.5 * g, 0.25 + 0.5 * g];
    let mut v = [0.0; 8];
    for (k, r) in q1::REF_VERTICES.iter().enumerate() {
        let mut s = 0.0;
        for &pz in &pts {
            for &py in &pts {
                for &px in &pts {
                    let xi = [px + 0.5 * r[0], py + 0.5 * r[1], pz + 0.5 * r[2]];
                    s += q1::det3(&edges.jacobian(xi));
                }
            }
        }
        v[k] = s / 64.0; // each sub-cube has volume ⅛, 8 points of weight 1/64 each
    }
    v
}

/// The 4 corner quarters of local face `local_face` of cell `cell`, outward normals, labelled
/// with `tag`. Also usable on untagged (interior) faces, e.g. for closure checks.
pub fn face_quarters(
    mesh: &HexMesh,
    cell: usize,
    local_face: usize,
    tag: u32,
) -> Result<[BoundaryScvf; 4]> {
    if cell >= mesh.cells.len() || local_face >= 6 {
        return Err(Error::Mesh {
            message: format!(
                "face {local_face} of cell {cell} does not exist ({} cells, faces 0..5)",
                mesh.cells.len()
            ),
        });
    }
    let x = mesh.cell_coords(cell);
    let (a, val) = q1::FACE_AXIS[local_face];
    let (b, d) = ((a + 1) % 3, (a + 2) % 3);
    let sign = if val > 0.5 { 1.0 } else { -1.0 }; // outward = sign · e_a in reference space
    let lattice = Lattice::new(&x);
    let mut out = Vec::with_capacity(4);
    for &lv in &q1::FACE_VERTICES[local_face] {
        let r = q1::REF_VERTICES[lv];
        let mut c = [0.0; 3];
        c[a] = val;
        c[b] = 0.5 * (r[b] + 0.5);
        c[d] = 0.5 * (r[d] + 0.5);
        let av = quarter_vector_area(&lattice, c, b, d);
        let area = norm(av);
        let (shape, grad, _) = q1::shape_and_gradients(&x, c)
            .ok_or_else(|| bad_cell(cell, &format!("face {local_face}")))?;
        if area.is_nan() || area <= 0.0 {
            return Err(Error::Mesh {
                message: format!("cell {cell} face {local_face}: degenerate (zero area)"),
            });
        }
        out.push(BoundaryScvf {
            cell,
            local_vertex: lv as u8,
            vertex: mesh.cells[cell][lv],
            tag,
            area,
            unit_normal: [
                sign * av[0] / area,
                sign * av[1] / area,
                sign * av[2] / area,
            ],
            ip: q1::map_point(&x, c),
            shape,
            grad,
        });
    }
    Ok([out[0], out[1], out[2], out[3]])
}

impl BoxGeometry {
    /// Precompute scv volumes, box volumes, interior and boundary scvfs of `mesh`.
    /// Errors: an inverted/degenerate cell (named), or a boundary face out of range.
    pub fn new(mesh: &HexMesh) -> Result<Self> {
        use rayon::prelude::*;
        let nc = mesh.cells.len();
        // Per-cell geometry in parallel (pure functions of the cell's corners, collected in
        // cell order); the box volumes are then summed serially in cell order and the first
        // bad cell in cell order is reported, so nothing depends on the number of threads.
        // Written in place into the two vectors (2.8 KB of faces per cell: collecting
        // `Result`s first and moving them over took two more passes over all of them, 1 GB at
        // 64³ cells when the faces still stored their integration points).
        let bad = FirstError::default();
        let mut scv_volume = Vec::new();
        let mut scvf = Vec::new();
        (0..nc)
            .into_par_iter()
            .map(|c| {
                let x = mesh.cell_coords(c);
                let det = q1::min_corner_det_j(&x);
                let faces = if det.is_nan() || det <= 0.0 {
                    Err(Error::Mesh {
                        message: format!(
                            "cell {c} is inverted or degenerate (min det J = {det:e} m³)"
                        ),
                    })
                } else {
                    cell_scvfs(&x, c)
                };
                match faces {
                    Ok(f) => (scv_volumes(&x), f),
                    Err(e) => {
                        bad.record(c, e);
                        ([0.0; 8], [EMPTY_SCVF; 12])
                    }
                }
            })
            .unzip_into_vecs(&mut scv_volume, &mut scvf);
        bad.into_result()?;
        let mut box_volume = vec![0.0; mesh.vertices.len()];
        for (cell, v) in mesh.cells.iter().zip(&scv_volume) {
            for k in 0..8 {
                box_volume[cell[k]] += v[k];
            }
        }
        let mut boundary_scvf = Vec::with_capacity(4 * mesh.boundary_faces.len());
        for bf in &mesh.boundary_faces {
            boundary_scvf.extend(face_quarters(
                mesh,
                bf.cell,
                bf.local_face as usize,
                bf.tag,
            )?);
        }
        Ok(BoxGeometry {
            scv_volume,
            box_volume,
            scvf,
            boundary_scvf,
        })
    }

    /// Total area \[m²\] of the boundary pieces carrying `tag` (0 for an unused tag).
    pub fn tag_area(&self, tag: u32) -> f64 {
        self.boundary_scvf
            .iter()
            .filter(|b| b.tag == tag)
            .map(|b| b.area)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_tables() {
        // docs/numerics.md §2.2: on the unit cube every scvf has area ¼ with normal along its
        // edge, and every scv has volume ⅛.
        let x = q1::REF_VERTICES;
        let f = cell_scvfs(&x, 0).unwrap();
        for (k, s) in f.iter().enumerate() {
            let a = q1::EDGE_AXIS[k];
            assert!((s.area - 0.25).abs() < 1e-15);
            assert!((s.area_normal[a] - 0.25).abs() < 1e-15);
        }
        // Table centres: scvf 6 (edge 0–1) at (½, ¼, ¼), scvf 3 (Dune (3,7) = VTK (2,6)) at (¾, ¾, ½).
        assert_eq!(scvf_integration_point(&x, 6), [0.5, 0.25, 0.25]);
        assert_eq!(scvf_integration_point(&x, 3), [0.75, 0.75, 0.5]);
        for v in scv_volumes(&x) {
            assert!((v - 0.125).abs() < 1e-15);
        }
    }

    /// The octant volumes of a parallelepiped by the shortcut (det A / 8 each) equal those of
    /// the quadrature on the same cell to round-off (volumes of 2e-3: 1e-17), and those of
    /// the cell with one corner moved by ε (the quadrature's path) agree to O(ε): moving a
    /// corner by ε changes a volume by at most ε times the largest face of the cell (here
    /// 0.5 × 0.25), so 1.3e-10 bounds the difference at ε = 1e-9.
    #[test]
    fn parallelepiped_octants_match_the_trilinear_quadrature() {
        let (a, x) = q1::parallelepiped([0.0; 3]);
        let det = q1::det3(&a);
        let v = scv_volumes(&x);
        assert!(v.iter().all(|&vk| (vk - det / 8.0).abs() <= 1e-17));
        let quadrature = scv_volumes_by_quadrature(&q1::CellEdges::new(&x));
        for (p, q) in v.iter().zip(&quadrature) {
            assert!((p - q).abs() <= 1e-17, "{p} vs {q}");
        }
        let mut bent = x;
        bent[6][2] += 1e-9;
        assert!(q1::CellEdges::new(&bent).affine_jacobian().is_none());
        let vb = scv_volumes(&bent);
        for (p, q) in v.iter().zip(&vb) {
            assert!((p - q).abs() <= 1.3e-10, "{p} vs {q}");
        }
        assert!(
            vb.iter().sum::<f64>() > det,
            "the moved corner enlarges the cell"
        );
    }

    /// Every cell of a structured box (the verification and Darcy meshes) takes the
    /// parallelepiped shortcut: its grid coordinates make the edge vectors equal bitwise.
    #[test]
    fn structured_box_cells_are_parallelepipeds() {
        let mesh = crate::mesh::structured_box::structured_box([7, 5, 3], [0.3, 0.7, 1.1]).unwrap();
        for c in 0..mesh.cells.len() {
            let x = mesh.cell_coords(c);
            assert!(
                q1::CellEdges::new(&x).affine_jacobian().is_some(),
                "cell {c}"
            );
        }
    }
}
