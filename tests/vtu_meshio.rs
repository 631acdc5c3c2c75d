//! VTU output read back by an independent reader (Python meshio 5.3.5): points, hex
//! connectivity, point and cell fields must round-trip exactly; PVD and atomic writes.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

mod common;

use vertebrox::io::{write_vtu, FieldData, PvdWriter};
use vertebrox::mesh::{perturb_interior, structured_box};

#[test]
fn vtu_round_trip_through_meshio() {
    let dir = common::scratch_dir("vtu_meshio");
    let mut m = structured_box([3, 2, 2], [0.03, 0.02, 0.02]).unwrap();
    perturb_interior(&mut m, 0.2, 17);
    let p: Vec<f64> = m.vertices.iter().map(|x| 1e5 * x[0] + x[1] / 3.0).collect();
    let u: Vec<[f64; 3]> = m
        .vertices
        .iter()
        .map(|x| [x[2], -x[0] * 1e-7, 1.0 / 7.0])
        .collect();
    let mat: Vec<f64> = m.material.iter().map(|&x| x as f64 + 0.5).collect();
    let path = dir.join("box.vtu");
    write_vtu(
        &path,
        &m,
        &[("p", FieldData::Scalar(&p)), ("u", FieldData::Vector(&u))],
        &[("mat", FieldData::Scalar(&mat))],
    )
    .unwrap();
    // meshio prints everything with repr() (shortest round-trip), so exact comparison is fair.
    let script = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
assert len(m.cells) == 1 and m.cells[0].type == "hexahedron", m.cells
print(len(m.points), len(m.cells[0].data))
for x in m.points: print(repr(float(x[0])), repr(float(x[1])), repr(float(x[2])))
for c in m.cells[0].data: print(*[int(i) for i in c])
for x in m.point_data["p"]: print(repr(float(x)))
for x in m.point_data["u"]: print(*[repr(float(y)) for y in x])
for x in m.cell_data["mat"][0]: print(repr(float(x)))
"#;
    let out = common::run_python(script, &[path.to_str().unwrap()]);
    let mut lines = out.lines();
    let head: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(head, vec![m.vertices.len(), m.cells.len()]);
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|s| s.parse().unwrap()).collect() };
    for v in &m.vertices {
        assert_eq!(nums(lines.next().unwrap()), v.to_vec());
    }
    for c in &m.cells {
        let ids: Vec<usize> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(ids, c.to_vec());
    }
    for x in &p {
        assert_eq!(nums(lines.next().unwrap()), vec![*x]);
    }
    for x in &u {
        assert_eq!(nums(lines.next().unwrap()), x.to_vec());
    }
    for x in &mat {
        assert_eq!(nums(lines.next().unwrap()), vec![*x]);
    }
    assert!(lines.next().is_none());
    // No temp files left behind by the atomic write.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["box.vtu".to_string()]);
}

#[test]
fn vtu_rejects_bad_fields() {
    let dir = common::scratch_dir("vtu_bad");
    let m = structured_box([1, 1, 1], [1.0; 3]).unwrap();
    let path = dir.join("bad.vtu");
    let short = vec![0.0; 3];
    let e = write_vtu(&path, &m, &[("p", FieldData::Scalar(&short))], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'p'") && e.contains("8 values"), "{e}");
    let nan = vec![f64::NAN];
    let e = write_vtu(&path, &m, &[], &[("k", FieldData::Scalar(&nan))])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'k'") && e.contains("NaN"), "{e}");
    assert!(!path.exists());
}

#[test]
fn pvd_lists_every_step() {
    let dir = common::scratch_dir("pvd");
    let pvd = dir.join("run.pvd");
    let mut w = PvdWriter::new(&pvd);
    w.add(0.0, "step_0000.vtu").unwrap();
    w.add(0.5, "step_0001.vtu").unwrap();
    let s = std::fs::read_to_string(&pvd).unwrap();
    assert_eq!(s.matches("<DataSet").count(), 2);
    assert!(
        s.contains("timestep=\"5e-1\"") && s.contains("file=\"step_0001.vtu\""),
        "{s}"
    );
    assert!(w
        .add(0.25, "x.vtu")
        .unwrap_err()
        .to_string()
        .contains("time_s"));
    assert_eq!(std::fs::read_to_string(&pvd).unwrap(), s); // a rejected add leaves the file as it was
}
