//! Shared helpers of the integration tests.
//!
//! [`python_reference`] provides a Python interpreter in a virtual environment at
//! `target/python-reference`, built from the pinned `verification/reference/requirements.txt`.
//! It is created on first use, re-created when the requirements file changes (a copy is kept in
//! the venv as `requirements.installed.txt`), and guarded against concurrent test binaries by a
//! lock directory (`target/python-reference.lock`, created atomically with `mkdir`). Any failure
//! to create it panics with the command's output: a test that needs the reference never skips.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The workspace root, from whichever member's tests include this module (the library at the
/// root, `cli/` or `studies/` one folder below it).
pub fn workspace_root() -> &'static Path {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    if here
        .join("verification/reference/requirements.txt")
        .exists()
    {
        here
    } else {
        here.parent()
            .expect("a workspace member sits inside the workspace")
    }
}
use std::process::Command;
use std::time::{Duration, Instant};

/// Path of the reference environment's Python interpreter (creating the venv if needed).
pub fn python_reference() -> PathBuf {
    let root = workspace_root();
    let req_path = root.join("verification/reference/requirements.txt");
    let req = std::fs::read_to_string(&req_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", req_path.display()));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    std::fs::create_dir_all(&target).unwrap();
    let venv = target.join("python-reference");
    let python = venv.join("bin/python");
    let stamp = venv.join("requirements.installed.txt");
    let up_to_date =
        || python.exists() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(req.as_str());
    if up_to_date() {
        return python;
    }
    let _lock = Lock::acquire(&target.join("python-reference.lock"));
    if up_to_date() {
        return python; // another test binary built it while we waited
    }
    if venv.exists() {
        std::fs::remove_dir_all(&venv)
            .unwrap_or_else(|e| panic!("cannot remove stale {}: {e}", venv.display()));
    }
    run(
        Command::new("python3").arg("-m").arg("venv").arg(&venv),
        "python3 -m venv",
    );
    run(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--disable-pip-version-check",
                "--no-input",
                "-r",
            ])
            .arg(&req_path),
        "pip install -r verification/reference/requirements.txt",
    );
    std::fs::write(&stamp, &req).unwrap();
    python
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: could not start: {e}"));
    if !out.status.success() {
        panic!(
            "{what} failed ({}):\n--- stdout ---\n{}\n--- stderr ---\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Make sure the system's PETSc (pkg-config module `PETSc`, Debian's `petsc-dev`) is installed,
/// installing it through apt-get where it is missing (under an inter-process lock, with a
/// package-list update first if the plain install fails). Panics with apt's output if it
/// cannot: a test that needs PETSc never skips.
pub fn ensure_petsc() {
    let present = || {
        Command::new("pkg-config")
            .args(["--exists", "PETSc"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if present() {
        return;
    }
    let target = workspace_root().join("target");
    std::fs::create_dir_all(&target).unwrap();
    let _lock = Lock::acquire(&target.join("petsc-install.lock"));
    if present() {
        return;
    }
    let apt = |args: &[&str]| {
        Command::new("apt-get")
            .args(["-y", "-o", "DPkg::Lock::Timeout=600"])
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .output()
    };
    let install = ["install", "petsc-dev", "pkg-config"];
    let first = apt(&install).is_ok_and(|o| o.status.success());
    if !first {
        run(
            Command::new("apt-get")
                .args(["-o", "DPkg::Lock::Timeout=600", "update"])
                .env("DEBIAN_FRONTEND", "noninteractive"),
            "apt-get update",
        );
        run(
            Command::new("apt-get")
                .args(["-y", "-o", "DPkg::Lock::Timeout=600"])
                .args(install)
                .env("DEBIAN_FRONTEND", "noninteractive"),
            "apt-get install petsc-dev pkg-config",
        );
    }
    assert!(
        present(),
        "petsc-dev is installed but pkg-config finds no module PETSc"
    );
}

/// Inter-process lock: a directory created atomically; removed on drop. A lock older than
/// 30 minutes is taken to be left over from a killed run and broken.
struct Lock(PathBuf);

impl Lock {
    fn acquire(path: &Path) -> Lock {
        let start = Instant::now();
        loop {
            match std::fs::create_dir(path) {
                Ok(()) => return Lock(path.to_path_buf()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let stale = std::fs::metadata(path)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|age| age > Duration::from_secs(1800));
                    if stale {
                        let _ = std::fs::remove_dir(path);
                        continue;
                    }
                    if start.elapsed() > Duration::from_secs(1800) {
                        panic!("timed out waiting for lock {}", path.display());
                    }
                    std::thread::sleep(Duration::from_millis(200));
                }
                Err(e) => panic!("cannot create lock {}: {e}", path.display()),
            }
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// Run a Python script with the reference interpreter; returns stdout, panics with the
/// script's stderr on failure.
pub fn run_python(script: &str, args: &[&str]) -> String {
    let py = python_reference();
    let out = Command::new(py)
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("cannot start the reference python");
    if !out.status.success() {
        panic!(
            "python script failed ({}):\n{}\n--- stderr ---\n{}",
            out.status,
            script,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    String::from_utf8(out.stdout).unwrap()
}

/// A fresh empty scratch directory under `target/test-scratch/<name>`.
pub fn scratch_dir(name: &str) -> PathBuf {
    let d = workspace_root().join("target/test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run a Python script file with the reference interpreter (its folder first on `sys.path`);
/// returns stdout, panics with the script's stderr on failure.
pub fn run_python_file(script: &Path, args: &[&Path]) -> String {
    let py = python_reference();
    let out = Command::new(py)
        .arg(script)
        .args(args)
        .output()
        .expect("cannot start the reference python");
    if !out.status.success() {
        panic!(
            "python {} failed ({}):\n--- stdout ---\n{}\n--- stderr ---\n{}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    String::from_utf8(out.stdout).unwrap()
}

/// Settings of a shortened benchmark run: 0.02 ml injected in five fixed steps of 0.01 s.
pub const SHORT_RUN: &[&str] = &[
    "injection.volume_m3=2.0e-8",
    "time.dt_initial_s=0.01",
    "time.dt_max_s=0.01",
    "time.growth=1.0",
];

/// The built-in lab benchmark (`foam-benchmark`) with the `overrides`, built (mesh, geometry,
/// problem), for tests that assemble or solve its systems directly.
pub fn built_benchmark(overrides: &[&str]) -> vertebrox::scenario::build::BuiltScenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let sc = vertebrox::scenario::load::load("foam-benchmark", &o)
        .unwrap()
        .scenario;
    vertebrox::scenario::build::build(&sc, None).unwrap()
}

/// Run the built-in lab benchmark (`foam-benchmark`) quietly with field output off, the
/// `settings` (e.g. a shortened injection and fixed steps) and then the `overrides`, in a
/// temporary folder named after `tag` (removed afterwards).
pub fn run_benchmark(
    settings: &[&str],
    overrides: &[&str],
    tag: &str,
) -> vertebrox::Result<vertebrox::simulation::outputs::Summary> {
    use vertebrox::simulation::{run, Progress, RunOptions};
    let o: Vec<String> = std::iter::once("output.fields=false")
        .chain(settings.iter().copied())
        .chain(overrides.iter().copied())
        .map(str::to_string)
        .collect();
    let sc = vertebrox::scenario::load::load("foam-benchmark", &o)?.scenario;
    let dir = std::env::temp_dir().join(format!("vertebrox-{tag}-{}", std::process::id()));
    let s = run(
        &sc,
        None,
        &RunOptions {
            out_dir: dir.clone(),
            progress: Progress::Quiet,
        },
    );
    let _ = std::fs::remove_dir_all(dir);
    s
}
