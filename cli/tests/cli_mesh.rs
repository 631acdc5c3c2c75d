//! `vertebrox mesh`: JSON report, VTU output, and exit code 2 with a named parameter on bad input.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::f64::consts::PI;
use std::process::Command;

fn vertebrox(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = vertebrox(args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

#[test]
fn cylinder_json_report() {
    let j = json(&["mesh", "cylinder", "--json"]);
    assert_eq!(j["cells"], 2560);
    let inlet = &j["tags"]["inlet"];
    assert_eq!(inlet["faces"], 32);
    // Level 0 inlet = regular 16-gon inscribed in r_c = 1.5 mm: (16/2) r_c² sin(2π/16).
    let polygon = 8.0 * 1.5e-3f64.powi(2) * (PI / 8.0).sin();
    assert!((inlet["area_m2"].as_f64().unwrap() - polygon).abs() < 1e-15);
    let v = j["volume_m3"].as_f64().unwrap();
    let exact = PI * 0.02f64.powi(2) * 0.03 - PI * 1.5e-3f64.powi(2) * 0.015;
    assert!((v / exact - 1.0).abs() < 0.03, "{v} vs {exact}"); // 16-gon: ≈ 2.6 % low
    assert!(j["min_det_j"].as_f64().unwrap() > 0.0);
    for t in ["outer_side", "top", "bottom", "cannula_wall", "inlet"] {
        assert!(j["tags"][t]["faces"].as_u64().unwrap() > 0, "{t}");
    }
}

#[test]
fn box_json_and_vtu() {
    let dir = common::scratch_dir("cli_mesh_box");
    let out = dir.join("b.vtu");
    let j = json(&[
        "mesh",
        "box",
        "--cells",
        "4,3,2",
        "--size",
        "0.4,0.3,0.2",
        "--perturb",
        "0.2",
        "--seed",
        "5",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(j["cells"], 24);
    assert_eq!(j["vertices"], 60);
    // Boundary vertices fixed: volume = 0.4 · 0.3 · 0.2 exactly up to round-off.
    assert!((j["volume_m3"].as_f64().unwrap() - 0.024).abs() < 1e-15);
    assert!((j["tags"]["x_min"]["area_m2"].as_f64().unwrap() - 0.06).abs() < 1e-15);
    assert_eq!(j["tags"]["z_max"]["faces"], 12);
    let s = std::fs::read_to_string(&out).unwrap();
    assert!(s.contains("NumberOfCells=\"24\"") && s.contains("Name=\"box_volume_m3\""));
    // Human summary mentions the counts.
    let (code, text, _) = vertebrox(&["mesh", "box", "--cells", "2,2,2", "--size", "1,1,1"]);
    assert_eq!(code, 0);
    assert!(text.contains("8 cells") && text.contains("x_min"), "{text}");
}

#[test]
fn bad_input_exits_2_naming_the_parameter() {
    for (args, needle) in [
        (
            vec!["mesh", "box", "--cells", "0,1,1", "--size", "1,1,1"],
            "--cells",
        ),
        (
            vec!["mesh", "box", "--cells", "2,x,1", "--size", "1,1,1"],
            "--cells",
        ),
        (
            vec!["mesh", "box", "--cells", "2,2,2", "--size", "1,-1,1"],
            "--size",
        ),
        (
            vec!["mesh", "box", "--cells", "2,2,2", "--size", "1,1"],
            "--size",
        ),
        (
            vec![
                "mesh",
                "box",
                "--cells",
                "2,2,2",
                "--size",
                "1,1,1",
                "--perturb",
                "0.3",
            ],
            "--perturb",
        ),
        (
            vec!["mesh", "cylinder", "--tip-depth", "0.04"],
            "--tip-depth",
        ),
        (
            vec!["mesh", "cylinder", "--cannula-diameter", "-1e-3"],
            "--cannula-diameter",
        ),
        (vec!["mesh", "cylinder", "--level", "9"], "--level"),
        (
            vec!["mesh", "gmsh", "/nonexistent/m.msh"],
            "/nonexistent/m.msh",
        ),
    ] {
        let (code, out, err) = vertebrox(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?} printed {out}");
    }
}
