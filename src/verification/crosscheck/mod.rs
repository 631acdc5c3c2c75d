//! Cross-checks against independent codes (NGSolve, FiPy): reference outputs committed under
//! `verification/reference/`, produced by the Python scripts there from inputs vertebrox writes
//! ([`write_inputs`]); vertebrox's own solution is compared with them here.
//!
//! | case | reference | what must agree |
//! |---|---|---|
//! | `crosscheck-ngsolve-elasticity` | NGSolve Q1 elasticity on the exported mesh | nodal u to 1e-8 relative (same discrete problem) |
//! | `crosscheck-ngsolve-darcy` | NGSolve Q1 Galerkin Darcy, cell-wise K | box − Galerkin difference shrinks at order ≥ 1.8 |
//! | `crosscheck-ngsolve-biot` | NGSolve Q1–Q1 implicit-Euler Biot, Terzaghi column | nodal u and p to 1e-8 relative (same discrete problem) |
//! | `crosscheck-fipy-buckley-leverett` | FiPy 1D upwind FV with sweeps | both vs the exact solution (L1 order ≥ 0.6); matched saturations to 1e-6 |
//! | `crosscheck-fipy-darcy` | FiPy 1D cell-centred FV, variable K | both vs the exact solution and each other at order ≥ 1.8 |

pub mod biot;
pub mod buckley_leverett;
pub mod darcy;
pub mod elasticity;
pub mod fipy_darcy;
pub mod readme;

use super::CaseReport;
use crate::assembly::tpm_system::TpmSystem;
use crate::error::{Error, Result};
use crate::solver::newton::{Newton, NewtonParams};
use std::path::{Path, PathBuf};

/// Names of the cross-check cases.
pub const CASES: &[&str] = &[
    elasticity::CASE,
    darcy::CASE,
    biot::CASE,
    buckley_leverett::CASE,
    fipy_darcy::CASE,
];

/// Run cross-check `name` if it is one of [`CASES`], comparing with the committed reference in
/// [`reference_dir`]. `quick` keeps the coarse levels only.
pub fn run_case(name: &str, quick: bool, out_dir: &Path) -> Option<Result<CaseReport>> {
    let _ = out_dir;
    let dir = reference_dir();
    Some(match name {
        elasticity::CASE => elasticity::run(&dir),
        darcy::CASE => darcy::run(&dir),
        biot::CASE => biot::run(&dir),
        buckley_leverett::CASE => buckley_leverett::run(&dir, quick),
        fipy_darcy::CASE => fipy_darcy::run(&dir),
        _ => return None,
    })
}

/// One reference computation: `python SCRIPT ARGS… OUT` run in `verification/reference/`,
/// with inputs written by [`write_inputs`] into the same folder as `OUT`.
#[derive(Debug, Clone)]
pub struct ReferenceRun {
    /// Cross-check case the output belongs to.
    pub case: &'static str,
    /// Script file name in `verification/reference/`.
    pub script: &'static str,
    /// Input file names (written by [`write_inputs`]), passed before the output path.
    pub inputs: Vec<String>,
    /// Output file name (committed in `verification/reference/`).
    pub output: &'static str,
}

/// The reference runs of every case, in [`CASES`] order.
pub fn reference_runs() -> Vec<ReferenceRun> {
    vec![
        elasticity::reference_run(),
        darcy::reference_run(),
        biot::reference_run(),
        buckley_leverett::reference_run(),
        fipy_darcy::reference_run(),
    ]
}

/// Write the inputs of every reference run (meshes as VTU, parameters as JSON) into `dir`.
pub fn write_inputs(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    elasticity::write_inputs(dir)?;
    darcy::write_inputs(dir)?;
    biot::write_inputs(dir)?;
    buckley_leverett::write_inputs(dir)?;
    fipy_darcy::write_inputs(dir)?;
    Ok(())
}

/// `verification/reference/` of the source tree this binary was built from.
pub fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("verification/reference")
}

/// Read a reference output (JSON); the error names the file.
pub fn read_reference(dir: &Path, name: &str) -> Result<serde_json::Value> {
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
        path: path.clone(),
        source: e,
    })?;
    serde_json::from_str(&text).map_err(|e| Error::invalid(path.display().to_string(), e, "JSON"))
}

/// Write a JSON value to `dir/name` (atomically).
pub(crate) fn write_json(dir: &Path, name: &str, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::numerical("crosscheck inputs", e.to_string()))?;
    crate::io::write_atomic(&dir.join(name), text.as_bytes())
}

/// The `levels` array of the reference output `file` (read into `reference`), which must
/// hold `expected` levels (the ones vertebrox runs); the error names the file.
pub(crate) fn reference_levels<'a>(
    reference: &'a serde_json::Value,
    file: &str,
    expected: usize,
) -> Result<&'a Vec<serde_json::Value>> {
    let levels = reference
        .get("levels")
        .and_then(|v| v.as_array())
        .ok_or_else(|| Error::invalid(format!("{file}: levels"), "missing", "an array"))?;
    if levels.len() != expected {
        return Err(Error::invalid(
            format!("{file}: levels"),
            levels.len(),
            format!("{expected} levels (regenerate the reference)"),
        ));
    }
    Ok(levels)
}

/// The steady state (dt = ∞, t = 0) of `sys` from its initial state with the Dirichlet
/// values imposed, by Newton to a scaled residual of 1e-13 (the cross-checks compare with
/// reference solutions to about 1e-12).
pub(crate) fn solve_steady(sys: &mut TpmSystem<'_>) -> Result<Vec<f64>> {
    let mut newton = Newton::new(
        &*sys,
        NewtonParams {
            residual_tol: 1e-13,
            ..NewtonParams::default()
        },
    );
    let mut x = sys.initial_state();
    sys.dt_s = f64::INFINITY;
    sys.time_s = 0.0;
    sys.impose_dirichlet(&mut x, 0.0);
    newton.solve(sys, &mut x)?;
    Ok(x)
}

/// `value[key]` as f64; the error names the reference file and key.
pub(crate) fn get_f64(value: &serde_json::Value, file: &str, key: &str) -> Result<f64> {
    value
        .get(key)
        .and_then(|v| v.as_f64())
        .ok_or_else(|| Error::invalid(format!("{file}: {key}"), "missing", "a number"))
}

/// `value[key]` as a vector of f64 rows of length `width` (width 1: plain numbers).
pub(crate) fn get_rows(
    value: &serde_json::Value,
    file: &str,
    key: &str,
    width: usize,
) -> Result<Vec<Vec<f64>>> {
    let bad = || Error::invalid(format!("{file}: {key}"), "missing or malformed", "an array");
    let arr = value.get(key).and_then(|v| v.as_array()).ok_or_else(bad)?;
    arr.iter()
        .map(|row| {
            if width == 1 {
                row.as_f64().map(|x| vec![x]).ok_or_else(bad)
            } else {
                let r = row.as_array().ok_or_else(bad)?;
                if r.len() != width {
                    return Err(bad());
                }
                r.iter().map(|x| x.as_f64().ok_or_else(bad)).collect()
            }
        })
        .collect()
}

/// Largest nodal difference relative to the largest reference magnitude:
/// `max_i |a_i − b_i| / max_i |b_i|` over all components.
pub fn max_rel_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

/// `value ≤ bound`, false for NaN (so a NaN result fails its gate).
pub(crate) fn holds(value: f64, bound: f64) -> bool {
    value <= bound
}

/// The fields every cross-check report carries besides its case-specific ones (the contract
/// of `verification/README.md`'s table).
pub(crate) struct CommonFields<'a> {
    /// What is compared.
    pub quantity: &'a str,
    /// The gate, as a number or a description.
    pub tolerance: serde_json::Value,
    /// Reference code's wall time \[s\].
    pub reference_wall_seconds: f64,
    /// vertebrox's wall time \[s\].
    pub vertebrox_wall_seconds: f64,
    /// Reference code, version and method.
    pub reference: String,
}

/// Insert the [`CommonFields`] into a report's `extra` map.
pub(crate) fn common_fields(
    extra: &mut std::collections::BTreeMap<String, serde_json::Value>,
    f: CommonFields<'_>,
) {
    extra.insert("quantity".into(), serde_json::json!(f.quantity));
    extra.insert("tolerance".into(), f.tolerance);
    extra.insert(
        "reference_wall_seconds".into(),
        serde_json::json!(f.reference_wall_seconds),
    );
    extra.insert(
        "vertebrox_wall_seconds".into(),
        serde_json::json!(f.vertebrox_wall_seconds),
    );
    extra.insert("reference".into(), serde_json::json!(f.reference));
}

/// "CODE VERSION (METHOD)" with the version read from the reference output's `version_key`.
pub(crate) fn reference_label(
    reference: &serde_json::Value,
    code: &str,
    version_key: &str,
    method: &str,
) -> String {
    let version = reference
        .get(version_key)
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    format!("{code} {version} ({method})")
}
