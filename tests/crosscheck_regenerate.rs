//! The committed reference outputs of the cross-checks (verification/reference/*.json) are
//! regenerated here by running the Python scripts (NGSolve, FiPy) in the pinned reference
//! environment on inputs vertebrox writes, and must equal the committed files within
//! [`REL_TOL`]. With `VERTEBROX_RECORD_REFERENCE=1` the fresh outputs are copied over the
//! committed ones (how they were produced in the first place); the comparison still runs.

mod common;

use serde_json::Value;
use std::path::Path;
use std::time::Instant;
use vertebrox::verification::crosscheck::{reference_dir, reference_runs, write_inputs};

/// Run-to-run tolerance, relative to the largest magnitude of each numeric array (a nested one,
/// such as a vector field with one [x, y, z] per vertex, counting as one array) or to the
/// scalar itself. All reference solves are direct (sparse Cholesky in NGSolve, SuperLU via
/// scipy in FiPy) with fixed sweep counts, so repeated runs differ only by round-off
/// (threaded BLAS summation order, ~1e-14); 1e-9 leaves room for library round-off changes
/// while still catching any change of the problem (those show at 1e-3 and above).
const REL_TOL: f64 = 1e-9;

/// Keys that legitimately differ between runs.
fn ignored(key: &str) -> bool {
    key.contains("wall_seconds")
}

/// The leaves of two numeric arrays (nested to any depth, of equal shape) as pairs, or None
/// when either holds anything but numbers or their shapes differ.
fn numeric_pairs(fresh: &Value, committed: &Value) -> Option<Vec<(f64, f64)>> {
    fn walk(a: &Value, b: &Value, out: &mut Vec<(f64, f64)>) -> Option<()> {
        match (a, b) {
            (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
                for (x, y) in a.iter().zip(b) {
                    walk(x, y, out)?;
                }
                Some(())
            }
            (Value::Number(x), Value::Number(y)) => {
                out.push((x.as_f64()?, y.as_f64()?));
                Some(())
            }
            _ => None,
        }
    }
    let mut out = Vec::new();
    walk(fresh, committed, &mut out)?;
    Some(out)
}

fn compare(path: &str, fresh: &Value, committed: &Value, failures: &mut Vec<String>) {
    match (fresh, committed) {
        (Value::Object(a), Value::Object(b)) => {
            let ka: Vec<&String> = a.keys().collect();
            let kb: Vec<&String> = b.keys().collect();
            if ka != kb {
                failures.push(format!("{path}: keys {ka:?} != committed {kb:?}"));
                return;
            }
            for (k, v) in a {
                if !ignored(k) {
                    compare(&format!("{path}.{k}"), v, &b[k], failures);
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                failures.push(format!(
                    "{path}: length {} != committed {}",
                    a.len(),
                    b.len()
                ));
                return;
            }
            // A numeric array, or an array of numeric arrays (a vector field: one [x, y, z]
            // per vertex), is compared as one field against its largest magnitude: a
            // vertex's components that vanish by symmetry are round-off (1e-16 against a
            // field of 1e-3 in the Biot reference) and carry no scale of their own.
            let nums = numeric_pairs(fresh, committed);
            match nums {
                Some(pairs) => {
                    let scale = pairs.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
                    let worst = pairs.iter().fold(0.0f64, |m, p| m.max((p.0 - p.1).abs()));
                    if worst > REL_TOL * scale.max(f64::MIN_POSITIVE) {
                        failures.push(format!(
                            "{path}: max difference {worst:.3e} > {REL_TOL:e} × {scale:.3e}"
                        ));
                    }
                }
                None => {
                    for (i, (x, y)) in a.iter().zip(b).enumerate() {
                        compare(&format!("{path}[{i}]"), x, y, failures);
                    }
                }
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > REL_TOL * y.abs().max(f64::MIN_POSITIVE) {
                failures.push(format!("{path}: {x:e} != committed {y:e}"));
            }
        }
        (a, b) => {
            if a != b {
                failures.push(format!("{path}: {a} != committed {b}"));
            }
        }
    }
}

#[test]
fn regenerated_references_equal_the_committed_ones() {
    let dir = common::scratch_dir("crosscheck_regenerate");
    write_inputs(&dir).unwrap();
    let record = std::env::var("VERTEBROX_RECORD_REFERENCE").is_ok_and(|v| v == "1");
    let ref_dir = reference_dir();
    let mut failures = Vec::new();
    for run in reference_runs() {
        let out = dir.join(run.output);
        let inputs: Vec<std::path::PathBuf> = run.inputs.iter().map(|f| dir.join(f)).collect();
        let mut args: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
        args.push(&out);
        let t0 = Instant::now();
        common::run_python_file(&ref_dir.join(run.script), &args);
        eprintln!(
            "{}: {} ran in {:.2} s (incl. interpreter start)",
            run.case,
            run.script,
            t0.elapsed().as_secs_f64()
        );
        let fresh: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        if record {
            std::fs::copy(&out, ref_dir.join(run.output)).unwrap();
        }
        let committed_path = ref_dir.join(run.output);
        let committed: Value = serde_json::from_str(
            &std::fs::read_to_string(&committed_path)
                .unwrap_or_else(|e| panic!("{}: {e}", committed_path.display())),
        )
        .unwrap();
        compare(run.output, &fresh, &committed, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The comparison itself: a vector field whose symmetry zeros differ by round-off passes, a
/// change of 1e-6 relative to the field fails, and a change of shape is reported.
#[test]
fn comparison_scales_a_vector_field_by_its_largest_magnitude() {
    let committed = serde_json::json!({"u_m": [[1e-3, 0.0, 0.0], [0.0, 1.1e-16, 2e-3]]});
    let round_off = serde_json::json!({"u_m": [[1e-3, 0.0, 3e-17], [0.0, -5e-17, 2e-3]]});
    let changed = serde_json::json!({"u_m": [[1e-3, 0.0, 0.0], [0.0, 2e-9, 2e-3]]});
    let reshaped = serde_json::json!({"u_m": [[1e-3, 0.0], [0.0, 0.0, 2e-3]]});
    let failures = |fresh: &Value| {
        let mut f = Vec::new();
        compare("t", fresh, &committed, &mut f);
        f
    };
    assert!(
        failures(&round_off).is_empty(),
        "{:?}",
        failures(&round_off)
    );
    // 2e-9 against a field of 2e-3: 1e-6 relative, far above REL_TOL.
    assert_eq!(failures(&changed).len(), 1, "{:?}", failures(&changed));
    let f = failures(&reshaped);
    assert!(
        f.iter().any(|m| m.contains("length 2 != committed 3")),
        "{f:?}"
    );
}
