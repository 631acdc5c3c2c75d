//! The PETSc backend on this machine, from the default build's test suite: installs PETSc where
//! it is missing ([`common::ensure_petsc`]), then builds with the cargo feature `petsc` into
//! `target/petsc` (so that the default build is left alone) and checks
//!
//! - `tests/petsc_backend.rs`: PETSc's KSP against the sparse LU on the lab benchmark's
//!   Jacobians, and its options errors;
//! - whole runs of the lab benchmark (level-0 cylinder, rigid, the first 0.1 ml) with
//!   `linear.backend = native` (its sparse LU) and `petsc` (PETSc's LU by MUMPS): the same
//!   accepted steps and Newton iterations, and the injection force within 1e-8 relative at
//!   every step (both solves are exact to round-off, so Newton takes the same path); and with
//!   PETSc's default method, which completes the run by Krylov iterations alone;
//! - a `linear.petsc_options` PETSc rejects is exit code 2, naming the key, before any step,
//!   and leaves no output folder.
//!
//! (That the default build refuses `linear.backend = petsc` with a reason is checked in
//! `cli/tests/cli_run_bad_input.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn petsc_target() -> PathBuf {
    common::workspace_root().join("target/petsc")
}

fn checked(out: Output, what: &str) -> Output {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout ---\n{}\n--- stderr ---\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `history.csv` of a run: (t_s, newton_iterations, injection_force_n) per accepted step.
fn history(dir: &Path) -> Vec<(f64, u32, f64)> {
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, n, f) = (
        col("t_s"),
        col("newton_iterations"),
        col("injection_force_n"),
    );
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[t].parse().unwrap(),
                v[n].parse().unwrap(),
                v[f].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn petsc_backend_builds_agrees_and_reports_bad_options() {
    common::ensure_petsc();
    let root = common::workspace_root();
    let out = checked(
        cargo()
            .current_dir(root)
            .env("CARGO_TARGET_DIR", petsc_target())
            .args([
                "test",
                "--release",
                "-p",
                "vertebrox",
                "--features",
                "petsc",
                "--test",
                "petsc_backend",
                "--",
                "--nocapture",
            ])
            .output()
            .unwrap(),
        "cargo test --features petsc --test petsc_backend",
    );
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("test result: ok. 3 passed; 0 failed"),
        "tests/petsc_backend.rs did not run its 3 tests:\n{stdout}"
    );
    checked(
        cargo()
            .current_dir(root)
            .env("CARGO_TARGET_DIR", petsc_target())
            .args([
                "build",
                "--release",
                "-p",
                "vertebrox-cli",
                "--features",
                "petsc",
            ])
            .output()
            .unwrap(),
        "cargo build --features petsc -p vertebrox-cli",
    );
    let bin = petsc_target().join("release/vertebrox");
    let scratch = common::scratch_dir("petsc-runs");
    let run = |name: &str, backend: &str, extra: &[&str]| {
        let dir = scratch.join(name);
        let mut cmd = Command::new(&bin);
        cmd.args(["run", "-q", "--out"]).arg(&dir).args([
            "--set",
            "mechanics=rigid",
            "--set",
            "injection.volume_m3=1e-7",
            "--set",
            "output.field_interval_s=0",
            "--set",
            &format!("linear.backend={backend}"),
        ]);
        for e in extra {
            cmd.args(["--set", e]);
        }
        (dir, cmd.output().unwrap())
    };
    // Exact solves on both sides: the native sparse LU (faer) and PETSc's LU (MUMPS). Newton
    // then takes the same path to round-off.
    let (native_dir, out) = run("native", "native", &["newton.linear_solver=direct"]);
    checked(out, "vertebrox run (native LU)");
    let (petsc_dir, out) = run(
        "petsc-lu",
        "petsc",
        &["linear.petsc_options=\"-ksp_type preonly -pc_type lu -pc_factor_mat_solver_type mumps\""],
    );
    checked(out, "vertebrox run (PETSc LU)");
    let summary = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let s = summary(&petsc_dir);
    assert_eq!(s["linear_backend"], "petsc");
    assert_eq!(s["linear_solver"], "petsc");
    assert_eq!(s["status"], "ok");
    let (a, b) = (history(&native_dir), history(&petsc_dir));
    assert_eq!(a.len(), b.len(), "accepted steps");
    for (i, ((ta, na, fa), (tb, nb, fb))) in a.iter().zip(&b).enumerate() {
        assert_eq!(ta, tb, "step {i}: time");
        assert_eq!(na, nb, "step {i}: Newton iterations");
        let rel = (fa - fb).abs() / fa.abs();
        assert!(
            rel <= 1e-8,
            "step {i}: force {fa} vs {fb} ({rel:.1e} relative)"
        );
    }

    // PETSc's default (FGMRES with ILU(0) to Newton's tolerance) completes the same run by
    // Krylov iterations alone: no solve falls back to the LU. Its time steps follow its own
    // Newton iterations, so its forces are not those of the exact solves.
    let (default_dir, out) = run("petsc-default", "petsc", &[]);
    checked(out, "vertebrox run (PETSc default)");
    let s = summary(&default_dir);
    assert_eq!(s["status"], "ok");
    let num = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("summary.json {k}"));
    assert!(num("krylov_iterations_per_newton") >= 1.0);
    assert_eq!(
        num("flow_lu_factorizations"),
        0.0,
        "a PETSc solve fell back to the LU"
    );
    assert!(num("linear_setup_wall_seconds") > 0.0);
    let parts = num("linear_setup_wall_seconds") + num("linear_solve_wall_seconds");
    assert!((parts - num("linear_solver_wall_seconds")).abs() <= 1e-9 * parts.max(1.0));

    // A preconditioner PETSc does not know: exit 2 naming the key, before any step.
    let (bad_dir, out) = run(
        "bad-options",
        "petsc",
        &["linear.petsc_options=\"-pc_type no_such_preconditioner\""],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("linear.petsc_options"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!bad_dir.exists(), "a failed run left {}", bad_dir.display());
    let partial = std::fs::read_dir(&scratch)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .count();
    assert_eq!(partial, 0, "a failed run left its staging folder");
}
