//! `vertebrox run` on bad input, against the built binary: every case must exit with code 2,
//! name the file and the key or value and say what was expected, and leave no output folder
//! (nor a staging folder `.NAME.partial-PID`, nor a created parent folder) behind.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A valid small scenario (rigid 4×1×1 column, injection through x_min); each case breaks
/// one thing in it.
const GOOD: &str = r#"name = "bad-input"
mechanics = "rigid"
phases = "two-phase"

[mesh]
kind = "box"
cells = [4, 1, 1]
size_m = [0.02, 0.005, 0.005]

[skeleton]
lame_mu_pa = 28.2e9
lame_lambda_pa = 54.7e9
permeability_m2 = 2.1e-9
porosity = 0.92

[cement]
mu0_pa_s = 100.0

[resident]
mu0_pa_s = 1.0

[injection]
rate_m3_per_s = 0.4e-6
volume_m3 = 0.02e-6
tag = "x_min"

[boundary]
outlet_tags = ["x_max"]
clamped_tags = ["x_max"]

[output]
fields = false
"#;

/// A 2-hexahedron Gmsh file (from tests/mesh_gmsh.rs): surfaces "inlet", "outlet", "wall".
const BOX_MSH: &str = include_str!("../../tests/fixtures/box2.msh");

struct Outcome {
    code: Option<i32>,
    stderr: String,
}

/// Run `vertebrox run FILE --out DIR/out/nested/res ARGS…` in a fresh scratch dir holding
/// `scenario.toml` with `text` (and `box2.msh`); check that nothing was left behind.
fn run_case(name: &str, text: &str, args: &[&str]) -> Outcome {
    let dir = common::scratch_dir(&format!("cli_bad_{name}"));
    std::fs::write(dir.join("scenario.toml"), text).unwrap();
    std::fs::write(dir.join("box2.msh"), BOX_MSH).unwrap();
    let out = dir.join("out/nested/res");
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .current_dir(&dir)
        .arg("run")
        .arg("scenario.toml")
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .args(args)
        .output()
        .unwrap();
    let left: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n != "scenario.toml" && n != "box2.msh"
        })
        .collect();
    assert!(
        left.is_empty(),
        "case {name}: left behind {left:?}; stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Outcome {
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).to_string(),
    }
}

/// Exit code 2 and every needle in the error message.
fn expect(name: &str, text: &str, args: &[&str], needles: &[&str]) {
    let o = run_case(name, text, args);
    assert_eq!(o.code, Some(2), "case {name}: {}", o.stderr);
    let err = o
        .stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("case {name}: no error line in {}", o.stderr));
    for n in needles {
        assert!(err.contains(n), "case {name}: '{n}' missing in: {err}");
    }
}

#[test]
fn the_good_scenario_runs() {
    // The baseline the bad cases are derived from must itself succeed (exit 0, results).
    let dir = common::scratch_dir("cli_bad_baseline");
    std::fs::write(dir.join("scenario.toml"), GOOD).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .current_dir(&dir)
        .args(["run", "scenario.toml", "--out", "res", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("res/summary.json").exists());
    assert!(dir.join("res/history.csv").exists());
    assert!(!dir.join("res/checkpoint").exists(), "checkpoints removed");
}

/// This build has no PETSc (the default features): asking for it is an input error that says
/// how to build with it.
#[test]
fn petsc_backend_without_the_feature_says_how_to_build_it() {
    expect(
        "petsc_not_built",
        GOOD,
        &["--set", "linear.backend=petsc"],
        &["linear.backend", "petsc", "--features petsc"],
    );
}

#[test]
fn malformed_toml_names_file_and_line() {
    // Line 14 (porosity) breaks: not a number.
    let text = GOOD.replace("porosity = 0.92", "porosity = 0.92.5");
    expect("malformed", &text, &[], &["scenario.toml", "line 14"]);
    // An unterminated array on line 2 is detected where the next line starts (line 3).
    let text = GOOD.replace("mechanics = \"rigid\"", "mechanics = [\"rigid\"");
    expect(
        "malformed_array",
        &text,
        &[],
        &["scenario.toml", "line 3", "array"],
    );
}

#[test]
fn unknown_keys_are_named() {
    let text = GOOD.replace("porosity = 0.92", "porosty = 0.92");
    expect(
        "unknown_key",
        &text,
        &[],
        &["scenario.toml", "line 14", "skeleton.porosty", "porosity"],
    );
    expect(
        "unknown_key_set",
        GOOD,
        &["--set", "cement.viscosity=3"],
        &["scenario.toml", "cement.viscosity", "mu0_pa_s"],
    );
    expect(
        "unknown_top_level",
        &format!("colour = \"red\"\n{GOOD}"),
        &[],
        &["scenario.toml", "line 1", "colour"],
    );
}

#[test]
fn wrong_types_are_named() {
    let text = GOOD.replace("permeability_m2 = 2.1e-9", "permeability_m2 = \"high\"");
    expect(
        "wrong_type",
        &text,
        &[],
        &["scenario.toml", "skeleton.permeability_m2", "f64"],
    );
    expect(
        "wrong_type_set",
        GOOD,
        &["--set", "injection.tag=3"],
        &["scenario.toml", "injection.tag", "string"],
    );
    expect(
        "wrong_enum",
        GOOD,
        &["--set", "mechanics=elastic"],
        &["scenario.toml", "mechanics", "elastic", "coupled", "rigid"],
    );
}

#[test]
fn zero_or_negative_physical_values_are_named_with_the_expected_range() {
    // (override, key named, value named, expected range named)
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "skeleton.permeability_m2=0",
            "skeleton.permeability_m2",
            "0",
            "> 0",
        ),
        (
            "skeleton.permeability_m2=-1e-9",
            "skeleton.permeability_m2",
            "-1e-9",
            "> 0",
        ),
        ("skeleton.porosity=0", "skeleton.porosity", "0", "(0, 1)"),
        (
            "skeleton.porosity=1.2",
            "skeleton.porosity",
            "1.2",
            "(0, 1)",
        ),
        ("skeleton.lame_mu_pa=-1", "skeleton.lame_mu_pa", "-1", "> 0"),
        ("cement.mu0_pa_s=0", "cement.mu0_pa_s", "0", "> 0"),
        ("resident.mu0_pa_s=-1", "resident.mu0_pa_s", "-1", "> 0"),
        (
            "injection.rate_m3_per_s=0",
            "injection.rate_m3_per_s",
            "0",
            "> 0",
        ),
        (
            "injection.volume_m3=-1e-6",
            "injection.volume_m3",
            "-1e-6",
            "> 0",
        ),
        (
            "relative_permeability.lambda_bc=0",
            "relative_permeability.lambda_bc",
            "0",
            "> 0",
        ),
        (
            "device.cannula_length_m=0",
            "device.cannula_length_m",
            "0",
            "> 0",
        ),
        (
            "device.plunger_diameter_m=-0.009",
            "device.plunger_diameter_m",
            "-0.009",
            "> 0",
        ),
        ("time.dt_max_s=0", "time.dt_max_s", "0", "> 0"),
        ("time.shrink=1.5", "time.shrink", "1.5", "(0, 1)"),
        (
            "newton.max_iterations=0",
            "newton.max_iterations",
            "0",
            "at least 1",
        ),
        ("newton.residual_tol=-1", "newton.residual_tol", "-1", "> 0"),
        (
            "newton.line_search_memory=0",
            "newton.line_search_memory",
            "0",
            "at least 1",
        ),
        ("newton.balance_tol=0", "newton.balance_tol", "0", "> 0"),
        (
            "newton.krylov_rel_tol=0",
            "newton.krylov_rel_tol",
            "0",
            "(0, 1)",
        ),
        (
            "newton.krylov_forcing_max=-1e-3",
            "newton.krylov_forcing_max",
            "-0.001",
            "[0, 1)",
        ),
        (
            "newton.flow_krylov_forcing_max=1",
            "newton.flow_krylov_forcing_max",
            "1",
            "[0, 1)",
        ),
        (
            "output.checkpoint_interval_s=-1",
            "output.checkpoint_interval_s",
            "-1",
            ">= 0",
        ),
        ("mesh.cells=[0, 1, 1]", "mesh.cells[0]", "0", "at least 1"),
        (
            "mesh.size_m=[-0.02, 0.005, 0.005]",
            "mesh.size_m[0]",
            "-0.02",
            "positive",
        ),
        ("mesh.distortion=0.3", "mesh.distortion", "0.3", "[0, 0.25)"),
        (
            "mesh.cells=[1000, 1000, 1000]",
            "mesh.cells",
            "1000000000 cells",
            "at most",
        ),
    ];
    for (i, (set, key, value, expected)) in cases.iter().enumerate() {
        expect(
            &format!("value_{i}"),
            GOOD,
            &["--set", set],
            &["scenario.toml", key, value, expected],
        );
    }
}

#[test]
fn mu_inf_above_mu_0_is_refused() {
    expect(
        "mu_inf",
        GOOD,
        &["--set", "cement.mu_inf_pa_s=200.0"],
        &[
            "scenario.toml",
            "cement.mu_inf_pa_s",
            "200",
            "mu0_pa_s = 100",
        ],
    );
}

#[test]
fn missing_files_are_named() {
    // The scenario itself.
    let dir = common::scratch_dir("cli_bad_missing_scenario");
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .current_dir(&dir)
        .args(["run", "nope.toml", "--out", "res", "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("nope.toml") && err.contains("existing TOML file"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing created"
    );
    // The mesh file of a gmsh scenario.
    let text = GOOD.replace(
        "kind = \"box\"\ncells = [4, 1, 1]\nsize_m = [0.02, 0.005, 0.005]",
        "kind = \"gmsh\"\nfile = \"missing.msh\"",
    );
    expect(
        "missing_mesh",
        &text,
        &[],
        &["scenario.toml", "mesh.file", "missing.msh", "existing Gmsh"],
    );
}

fn gmsh_scenario(inlet: &str) -> String {
    GOOD.replace(
        "kind = \"box\"\ncells = [4, 1, 1]\nsize_m = [0.02, 0.005, 0.005]",
        "kind = \"gmsh\"\nfile = \"box2.msh\"",
    )
    .replace("tag = \"x_min\"", &format!("tag = \"{inlet}\""))
    .replace("[\"x_max\"]", "[\"outlet\"]")
}

#[test]
fn a_gmsh_scenario_runs() {
    // Baseline of the mesh cases: the fixture is read and the run succeeds.
    let dir = common::scratch_dir("cli_bad_gmsh_ok");
    std::fs::write(dir.join("s.toml"), gmsh_scenario("inlet")).unwrap();
    std::fs::write(dir.join("box2.msh"), BOX_MSH).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .current_dir(&dir)
        .args(["run", "s.toml", "--out", "res", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn unsupported_gmsh_elements_and_inverted_cells_are_named() {
    // A tetrahedron block type (4) instead of hexahedra (5): names the msh file, section, line.
    let dir_text = gmsh_scenario("inlet");
    let run_with_msh = |name: &str, msh: &str, needles: &[&str]| {
        let dir = common::scratch_dir(&format!("cli_bad_{name}"));
        std::fs::write(dir.join("scenario.toml"), &dir_text).unwrap();
        std::fs::write(dir.join("box2.msh"), msh).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
            .current_dir(&dir)
            .args(["run", "scenario.toml", "--out", "out/res", "-q"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: '{n}' missing in {err}");
        }
        let n = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(n, 2, "{name}: only the two inputs remain");
    };
    run_with_msh(
        "tet",
        &BOX_MSH.replace("3 1 5 2", "3 1 4 2"),
        &["box2.msh", "$Elements", "element type 4"],
    );
    run_with_msh(
        "inverted",
        &BOX_MSH.replace("12 2 3 6 5 8 9 12 11", "12 8 9 12 11 2 3 6 5"),
        &["box2.msh", "hexahedron 12", "inverted"],
    );
}

#[test]
fn tags_that_do_not_exist_are_named() {
    expect(
        "tag_injection",
        &gmsh_scenario("inlett"),
        &[],
        &[
            "scenario.toml",
            "injection.tag",
            "inlett",
            "inlet",
            "outlet",
        ],
    );
    expect(
        "tag_outlet",
        GOOD,
        &["--set", "boundary.outlet_tags=[\"x_max\", \"top\"]"],
        &["scenario.toml", "boundary.outlet_tags", "top", "x_min"],
    );
    expect(
        "tag_clamped",
        GOOD,
        &[
            "--set",
            "mechanics=coupled",
            "--set",
            "boundary.clamped_tags=[\"wall\"]",
        ],
        &["scenario.toml", "boundary.clamped_tags", "wall"],
    );
}

#[test]
fn zero_threads_are_named() {
    expect(
        "threads_zero",
        GOOD,
        &["--threads", "0"],
        &["--threads", "0", "positive"],
    );
}

#[test]
fn bad_set_syntax_is_named() {
    expect(
        "set_syntax",
        GOOD,
        &["--set", "mechanics"],
        &["--set", "KEY=VALUE"],
    );
}

#[test]
fn a_failed_computation_exits_1_and_leaves_nothing() {
    // Newton limited to 1 iteration with a minimum step equal to the whole run: the first
    // step cannot be completed; the diagnostic names the step and the time.
    let o = run_case(
        "numerical",
        GOOD,
        &[
            "--set",
            "newton.max_iterations=1",
            "--set",
            "time.dt_min_s=0.05",
            "--set",
            "time.dt_max_s=0.05",
            "--set",
            "time.dt_initial_s=0.05",
        ],
    );
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(
        o.stderr.contains("step 1") && o.stderr.contains("t = 0"),
        "{}",
        o.stderr
    );
}

#[test]
fn resume_without_a_checkpoint_is_bad_input() {
    let dir = common::scratch_dir("cli_bad_resume");
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .current_dir(&dir)
        .args(["run", "--resume", "nothing-here"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--resume") && err.contains("nothing-here"),
        "{err}"
    );
    assert!(err.contains("checkpoint"), "{err}");
    let _ = Path::new(&dir);
}
