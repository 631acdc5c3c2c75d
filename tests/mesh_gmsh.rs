//! Gmsh MSH 4.1 ASCII input: a 2×1×1 box with named boundary groups and a named volume, and
//! malformed variants whose errors must name the file, section and line.

mod common;

use std::path::PathBuf;
use vertebrox::fe::BoxGeometry;
use vertebrox::mesh::read_msh;

/// 2 hexahedra of 1 cm³ along x; node (i, j, k) has tag 1 + i + 3(j + 2k).
/// Surfaces: 1 "inlet" (x = 0), 2 "outlet" (x = 2 cm), 3 "wall" (the 4 lateral sides);
/// volume 1 "foam" (physical tag 10).
const BOX_MSH: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
2 1 "inlet"
2 2 "outlet"
2 3 "wall"
3 10 "foam"
$EndPhysicalNames
$Entities
0 0 3 1
1 0 0 0 0 0.01 0.01 1 1 0
2 0.02 0 0 0.02 0.01 0.01 1 2 0
3 0 0 0 0.02 0.01 0.01 1 3 0
1 0 0 0 0.02 0.01 0.01 1 10 3 1 2 3
$EndEntities
$Nodes
1 12 1 12
3 1 0 12
1
2
3
4
5
6
7
8
9
10
11
12
0 0 0
0.01 0 0
0.02 0 0
0 0.01 0
0.01 0.01 0
0.02 0.01 0
0 0 0.01
0.01 0 0.01
0.02 0 0.01
0 0.01 0.01
0.01 0.01 0.01
0.02 0.01 0.01
$EndNodes
$Elements
4 12 1 12
2 1 3 1
1 1 4 10 7
2 2 3 1
2 3 6 12 9
2 3 3 8
3 1 2 8 7
4 2 3 9 8
5 4 5 11 10
6 5 6 12 11
7 1 2 5 4
8 2 3 6 5
9 7 8 11 10
10 8 9 12 11
3 1 5 2
11 1 2 5 4 7 8 11 10
12 2 3 6 5 8 9 12 11
$EndElements
"#;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = common::scratch_dir(&format!("gmsh_{name}"));
    let p = dir.join(format!("{name}.msh"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn reads_box_with_physical_groups() {
    let m = read_msh(&write("box", BOX_MSH)).unwrap();
    assert_eq!(m.cells.len(), 2);
    assert_eq!(m.vertices.len(), 12);
    assert_eq!(m.material, vec![10, 10]);
    assert_eq!(m.tag_names, vec!["inlet", "outlet", "wall"]);
    assert_eq!(m.tag_face_counts(), vec![1, 1, 8]);
    let g = BoxGeometry::new(&m).unwrap();
    // Exact areas: inlet, outlet 1 cm²; walls 4 sides × 2 cm² = 8 cm².
    assert!((g.tag_area(m.tag_id("inlet").unwrap()) - 1e-4).abs() < 1e-18);
    assert!((g.tag_area(m.tag_id("outlet").unwrap()) - 1e-4).abs() < 1e-18);
    assert!((g.tag_area(m.tag_id("wall").unwrap()) - 8e-4).abs() < 1e-17);
    let vol: f64 = g.box_volume.iter().sum();
    assert!((vol - 2e-6).abs() < 1e-20);
    // inlet face is local face 0 (ξ = 0) of the first hexahedron, outward normal −x.
    let inlet = m.tag_id("inlet").unwrap();
    let bf = m.boundary_faces.iter().find(|b| b.tag == inlet).unwrap();
    assert_eq!((bf.cell, bf.local_face), (0, 0));
    for b in g.boundary_scvf.iter().filter(|b| b.tag == inlet) {
        assert_eq!(b.unit_normal, [-1.0, 0.0, 0.0]);
    }
}

fn expect_err(name: &str, text: &str, needles: &[&str]) {
    let p = write(name, text);
    let e = read_msh(&p).unwrap_err();
    let s = e.to_string();
    assert_eq!(e.exit_code(), 2);
    assert!(s.contains(p.to_str().unwrap()), "{s}");
    for n in needles {
        assert!(s.contains(n), "'{n}' missing in: {s}");
    }
}

#[test]
fn malformed_files_are_named_with_section_and_line() {
    // Line numbers: "3 1 5 2" (hex block header) is line 61, hexahedron 12 line 63.
    expect_err(
        "tet",
        &BOX_MSH.replace("3 1 5 2", "3 1 4 2"),
        &["$Elements", "line 61", "element type 4"],
    );
    expect_err(
        "version",
        &BOX_MSH.replace("4.1 0 8", "2.2 0 8"),
        &["$MeshFormat", "line 2", "2.2"],
    );
    expect_err(
        "binary",
        &BOX_MSH.replace("4.1 0 8", "4.1 1 8"),
        &["$MeshFormat", "binary"],
    );
    expect_err(
        "bad_coord",
        &BOX_MSH.replace("0.02 0.01 0\n", "0.02 zero 0\n"),
        &["$Nodes", "line 38", "'zero'"],
    );
    expect_err(
        "unknown_node",
        &BOX_MSH.replace("12 2 3 6 5 8 9 12 11", "12 2 3 6 5 8 9 12 99"),
        &["$Elements", "line 63", "unknown node 99"],
    );
    expect_err(
        "no_end",
        &BOX_MSH.replace("$EndNodes\n", ""),
        &["$Nodes", "missing $EndNodes"],
    );
    expect_err(
        "truncated",
        &BOX_MSH.replace("12 2 3 6 5 8 9 12 11\n", ""),
        &["$Elements", "unexpected end"],
    );
    // Hexahedron 12 turned upside down: inverted, named by its element tag and line.
    expect_err(
        "inverted",
        &BOX_MSH.replace("12 2 3 6 5 8 9 12 11", "12 8 9 12 11 2 3 6 5"),
        &["$Elements", "line 63", "hexahedron 12", "inverted"],
    );
    // A tagged quad between the two hexahedra.
    expect_err(
        "interior_quad",
        &BOX_MSH.replace("1 1 4 10 7", "1 2 5 11 8"),
        &["line 49", "between two hexahedra"],
    );
    expect_err(
        "names_count",
        &BOX_MSH.replace("$PhysicalNames\n4\n", "$PhysicalNames\n5\n"),
        &["$PhysicalNames", "5 names announced, 4 found"],
    );
    expect_err(
        "name_quotes",
        &BOX_MSH.replace("2 3 \"wall\"", "2 3 wall"),
        &["$PhysicalNames", "line 8"],
    );
}

#[test]
fn missing_file_is_an_io_error() {
    let e = read_msh(std::path::Path::new("/nonexistent/x.msh")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.msh"));
    assert_eq!(e.exit_code(), 2);
}
