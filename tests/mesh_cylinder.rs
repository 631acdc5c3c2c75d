//! The lab-benchmark cylinder (docs/model.md §6): cell count, watertight tagging, convergence of
//! volume and tag areas to the exact values with refinement, positive Jacobians, cell quality.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use std::collections::HashMap;
use std::f64::consts::PI;
use vertebrox::fe::box_geometry::face_quarters;
use vertebrox::fe::{cell_quadrature, q1};
use vertebrox::mesh::{benchmark_cylinder, CylinderSpec, HexMesh};

fn tag_areas(m: &HexMesh) -> Vec<f64> {
    let mut a = vec![0.0; m.tag_names.len()];
    for bf in &m.boundary_faces {
        for q in face_quarters(m, bf.cell, bf.local_face as usize, bf.tag).unwrap() {
            a[bf.tag as usize] += q.area;
        }
    }
    a
}

fn volume(m: &HexMesh) -> f64 {
    (0..m.cells.len())
        .map(|c| {
            cell_quadrature(m, c, 2)
                .unwrap()
                .iter()
                .map(|q| q.weight)
                .sum::<f64>()
        })
        .sum()
}

/// Minimum scaled Jacobian det J / (|J e_ξ| |J e_η| |J e_ζ|) over the corners of all cells
/// (1 for a cube, 0 for a degenerate corner).
fn min_scaled_jacobian(m: &HexMesh) -> f64 {
    let mut s = f64::INFINITY;
    for c in 0..m.cells.len() {
        let x = m.cell_coords(c);
        for v in q1::REF_VERTICES {
            let j = q1::jacobian(&x, v);
            let col = |d: usize| (j[0][d] * j[0][d] + j[1][d] * j[1][d] + j[2][d] * j[2][d]).sqrt();
            s = s.min(q1::det3(&j) / (col(0) * col(1) * col(2)));
        }
    }
    s
}

#[test]
fn level0_matches_the_paper_and_is_watertight() {
    let m = benchmark_cylinder(&CylinderSpec::default()).unwrap();
    // Source paper: 2540 trilinear hexahedra; ours within 1 %.
    assert!(
        (m.cells.len() as f64 / 2540.0 - 1.0).abs() < 0.01,
        "{} cells",
        m.cells.len()
    );
    // Every cell face is either shared by exactly two cells, or on the boundary and tagged
    // exactly once; shared faces are never tagged.
    let mut faces: HashMap<[usize; 4], (usize, usize)> = HashMap::new(); // (count, (cell·6+face))
    for c in 0..m.cells.len() {
        for f in 0..6 {
            let mut k = m.face_vertices(c, f);
            k.sort();
            let e = faces.entry(k).or_insert((0, c * 6 + f));
            e.0 += 1;
        }
    }
    let mut tagged: HashMap<usize, usize> = HashMap::new();
    for bf in &m.boundary_faces {
        *tagged
            .entry(bf.cell * 6 + bf.local_face as usize)
            .or_default() += 1;
    }
    for (k, &(count, id)) in &faces {
        assert!(count <= 2, "face {k:?} shared by {count} cells");
        let t = tagged.get(&id).copied().unwrap_or(0);
        if count == 1 {
            assert_eq!(t, 1, "boundary face {k:?} tagged {t} times");
        } else {
            assert_eq!(t, 0, "interior face {k:?} is tagged");
        }
    }
    assert_eq!(tagged.values().sum::<usize>(), m.boundary_faces.len());
    // Tip geometry: the inlet lies in the plane z = H − depth, the cannula wall at r = r_c.
    let spec = CylinderSpec::default();
    let z_tip = spec.height_m - spec.tip_depth_m;
    for bf in &m.boundary_faces {
        let name = m.tag_names[bf.tag as usize].as_str();
        for v in m.face_vertices(bf.cell, bf.local_face as usize) {
            let p = m.vertices[v];
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            match name {
                "inlet" => assert!((p[2] - z_tip).abs() < 1e-15 && r <= 1.5e-3 + 1e-15),
                "cannula_wall" => assert!((r - 1.5e-3).abs() < 1e-15 && p[2] >= z_tip - 1e-15),
                "outer_side" => assert!((r - 0.02).abs() < 1e-15),
                "top" => assert!((p[2] - 0.03).abs() < 1e-15),
                "bottom" => assert!(p[2].abs() < 1e-15),
                _ => panic!("unexpected tag {name}"),
            }
        }
    }
    let q = min_scaled_jacobian(&m);
    println!(
        "level 0: {} cells, {} vertices, min scaled Jacobian {q:.3}",
        m.cells.len(),
        m.vertices.len()
    );
    // Well-shaped cells around the hole (a design requirement of the O-grid, not a fitted value).
    assert!(q > 0.5, "min scaled Jacobian {q}");
}

#[test]
fn volume_and_areas_converge_at_second_order() {
    let spec0 = CylinderSpec::default();
    let (rr, rc, h, d) = (0.02, 1.5e-3, 0.03, 0.015);
    let exact_v = PI * rr * rr * h - PI * rc * rc * d;
    assert!((spec0.exact_volume_m3() - exact_v).abs() < 1e-18);
    // outer_side, top, bottom, cannula_wall, inlet
    let exact_a = [
        2.0 * PI * rr * h,
        PI * (rr * rr - rc * rc),
        PI * rr * rr,
        2.0 * PI * rc * d,
        PI * rc * rc,
    ];
    let mut err_v = Vec::new();
    let mut err_a = Vec::new();
    for level in 0..=2 {
        let m = benchmark_cylinder(&CylinderSpec { level, ..spec0 }).unwrap();
        m.validate().unwrap();
        assert!(m.min_det_j() > 0.0);
        assert_eq!(m.cells.len(), 2560 << (3 * level));
        let v = volume(&m);
        let a = tag_areas(&m);
        err_v.push((v - exact_v).abs() / exact_v);
        err_a.push(
            (0..5)
                .map(|t| (a[t] - exact_a[t]).abs() / exact_a[t])
                .collect::<Vec<_>>(),
        );
        println!(
            "level {level}: cells {}, rel. volume error {:.3e}, rel. area errors {:?}",
            m.cells.len(),
            err_v[level as usize],
            err_a[level as usize]
        );
    }
    // Polygonal approximation of circles with N = 16·2^k sides: relative error
    // ≈ (2π/N)²/6 (area) or (π/N)²/6 (perimeter), i.e. order 2 (error ratio 4 per level).
    for l in 1..=2 {
        let order = (err_v[l - 1] / err_v[l]).log2();
        println!("volume order level {}→{l}: {order:.3}", l - 1);
        assert!((order - 2.0).abs() < 0.05, "volume order {order}");
        for t in 0..5 {
            let order = (err_a[l - 1][t] / err_a[l][t]).log2();
            assert!((order - 2.0).abs() < 0.05, "tag {t} order {order}");
        }
    }
    // Level 0 inlet: regular 16-gon inscribed in r_c, area (N/2) r_c² sin(2π/N).
    let n = 16.0;
    let polygon = 0.5 * n * rc * rc * (2.0 * PI / n).sin();
    assert!((err_a[0][4] - (PI * rc * rc - polygon) / (PI * rc * rc)).abs() < 1e-12);
}

#[test]
fn tip_depth_and_cannula_diameter_are_honoured() {
    let spec = CylinderSpec {
        cannula_diameter_m: 2.0e-3,
        tip_depth_m: 0.02,
        ..Default::default()
    };
    let m = benchmark_cylinder(&spec).unwrap();
    let inlet = m.tag_id("inlet").unwrap();
    let z_tip = 0.03 - 0.02;
    for bf in m.boundary_faces.iter().filter(|b| b.tag == inlet) {
        for v in m.face_vertices(bf.cell, bf.local_face as usize) {
            let p = m.vertices[v];
            assert!((p[2] - z_tip).abs() < 1e-15);
            assert!((p[0] * p[0] + p[1] * p[1]).sqrt() <= 1.0e-3 + 1e-15);
        }
    }
    // 16 layers split by height: round(16 · 10/30) = 5 below the tip, 11 above.
    let (lo, hi) = m.bounding_box();
    assert!((hi[2] - 0.03).abs() < 1e-15 && lo[2] == 0.0);
    assert_eq!(m.cells.len(), 176 * 5 + 144 * 11);
    let v = volume(&m);
    let rel = (v - spec.exact_volume_m3()).abs() / spec.exact_volume_m3();
    // Level-0 polygon (N = 16) error ≈ (2π/16)²/6 = 2.6 %: same order here.
    assert!(rel < 0.03, "relative volume error {rel}");
}

#[test]
fn extreme_parameters_still_give_valid_cells() {
    // Widest allowed cannula (D/4), tips just below the top and just above the bottom.
    for (dc, depth) in [(0.01, 0.001), (0.01, 0.029), (0.5e-3, 0.015)] {
        let spec = CylinderSpec {
            cannula_diameter_m: dc,
            tip_depth_m: depth,
            level: 1,
            ..Default::default()
        };
        let m = benchmark_cylinder(&spec).unwrap();
        let q = min_scaled_jacobian(&m);
        println!("d_c = {dc}, depth = {depth}: min scaled Jacobian {q:.3}");
        assert!(
            q > 0.3,
            "d_c = {dc}, depth = {depth}: min scaled Jacobian {q}"
        );
        let v = volume(&m);
        let rel = (v - spec.exact_volume_m3()).abs() / spec.exact_volume_m3();
        // Level 1: N = 32-gon, relative area error ≈ (2π/32)²/6 = 0.64 %.
        assert!(rel < 0.0065, "relative volume error {rel}");
    }
}
