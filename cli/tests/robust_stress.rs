//! The quick stress matrix (`vertebrox stress --quick`) against the built binary: every run
//! passes (bounds, balance ≤ 1e-10, finite outputs) or stops with a diagnostic naming step
//! and time; none fails; stress.json lists every run with parameters, outcome, steps and
//! wall time.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::process::Command;

#[test]
fn quick_stress_matrix_has_no_failure() {
    let dir = common::scratch_dir("robust_stress");
    let out = dir.join("stress");
    let o = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(["stress", "--quick", "-q", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "stress matrix failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stress.json")).unwrap()).unwrap();
    let runs = report["runs"].as_array().unwrap();
    let cases = vertebrox_studies::stress::matrix(true);
    assert_eq!(runs.len(), cases.len(), "every case is listed");
    assert_eq!(report["failed"], 0);
    let mut passed = 0;
    for (r, c) in runs.iter().zip(&cases) {
        assert_eq!(r["name"], c.name.as_str());
        for k in [
            "parameters",
            "outcome",
            "steps",
            "wall_seconds",
            "diagnostic",
        ] {
            assert!(r.get(k).is_some(), "{}: field {k} missing", c.name);
        }
        match r["outcome"].as_str().unwrap() {
            "pass" => {
                passed += 1;
                // The contract, re-checked from the report: bounds (driver tolerance
                // 10 × update_tol = 1e-7) and the volume balance.
                let smin = r["min_saturation"].as_f64().unwrap();
                let smax = r["max_saturation"].as_f64().unwrap();
                assert!(
                    smin >= -1e-7 && smax <= 1.0 + 1e-7,
                    "{}: s in [{smin}, {smax}]",
                    c.name
                );
                assert!(r["volume_balance_rel_error"].as_f64().unwrap() <= 1e-10);
                assert!(r["steps"].as_u64().unwrap() >= 1);
                let summary = out.join("runs").join(&c.name).join("summary.json");
                assert!(summary.exists(), "{}: results kept", c.name);
            }
            "diagnosed-stop" => {
                let d = r["diagnostic"].as_str().unwrap();
                assert!(d.contains("step") && d.contains("t = "), "{}: {d}", c.name);
                assert!(
                    !out.join("runs").join(&c.name).exists(),
                    "{}: no folder",
                    c.name
                );
            }
            other => panic!("{}: outcome {other}", c.name),
        }
    }
    // The forced Newton failure must stop (it cannot pass: Newton gets 2 iterations and the
    // minimum step is longer than what the retries reach).
    let forced = runs
        .iter()
        .find(|r| r["name"] == "forced-newton-failure")
        .unwrap();
    assert_eq!(forced["outcome"], "diagnosed-stop");
    assert!(
        passed >= cases.len() - 2,
        "{passed} of {} passed",
        cases.len()
    );
    assert!(std::fs::read_to_string(out.join("stress.md"))
        .unwrap()
        .contains("| case |"));
}
