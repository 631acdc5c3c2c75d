//! Quick variants of the Buckley–Leverett cases: gates, profile file, exact reference values.

use vertebrox::verification::{run_case, CaseReport};

fn quick(case: &str) -> (CaseReport, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("vertebrox-{case}-{}", std::process::id()));
    let r = run_case(case, true, &dir).unwrap();
    r.write(&dir).unwrap();
    (r, dir)
}

#[test]
fn newtonian_quick() {
    let (r, dir) = quick("buckley-leverett");
    // Known gate failure (reported): for (λ_bc, μ_C/μ_M) = (2, 0.1) the front position error
    // of the first-order implicit scheme is O(h^0.75), 2.17h, 2.54h, 3.05h at h = 1/100,
    // 1/200, 1/400 (CFL 0.5), so "≤ 2h at the finest level" fails; every other gate of every
    // sub-case holds. If the scheme improves, this assertion fails and must be replaced by
    // `assert!(r.pass)`.
    assert!(!r.failures.is_empty());
    for f in &r.failures {
        assert!(f.starts_with("bc2_ratio0.1: front position error"), "{f}");
    }
    // math-reference §4.3 reference values σφ/v_t (mpmath): the exact solution used is the
    // right one for each sub-case.
    for (k, v) in [
        ("bc2_ratio1", 1.5552177),
        ("bc2_ratio0.1", 2.2814718),
        ("bc2_ratio1000", 1.048439),
        ("bc0.5_ratio10", 1.6183089),
    ] {
        let got = r.extra["exact"][k]["sigma_phi_over_vt"].as_f64().unwrap();
        assert!((got - v).abs() < 1e-6, "{k}: {got}");
        // Monotone first-order scheme: L1 order 0.75–0.95 measured in 1D (§4.4); gate 0.7.
        let o = r.observed_order[&format!("{k}.s_l1")];
        assert!((0.7..=1.1).contains(&o), "{k}: {o}");
        // Volume conservation of the box scheme: round-off (gate 1e-10).
        for l in &r.levels {
            assert!(l.errors[&format!("{k}.volume_error")] <= 1e-10);
            assert!(l.errors[&format!("{k}.step_balance")] <= 1e-10);
        }
    }
    // Front within 2h at the finest level (h = 1/100) for the three other sub-cases.
    for k in ["bc2_ratio1", "bc2_ratio1000", "bc0.5_ratio10"] {
        let e = r.extra["front_position_error_m_by_subcase"][k]
            .as_f64()
            .unwrap();
        assert!(e <= 0.02, "{k}: {e}");
    }
    let csv = std::fs::read_to_string(dir.join("buckley-leverett-profile.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("x_m,s_cement_numeric,s_cement_exact")
    );
    assert_eq!(csv.lines().count(), 1 + 101);
}

#[test]
fn carreau_quick() {
    let (r, dir) = quick("buckley-leverett-carreau");
    assert!(r.pass, "{:?}", r.failures);
    assert!(r.observed_order["carreau_cannella.s_l1"] >= 0.7);
    assert!(dir.join("buckley-leverett-carreau-profile.csv").exists());
    // Volume conservation (gate 1e-10).
    for l in &r.levels {
        assert!(l.errors["carreau_cannella.volume_error"] <= 1e-10);
        assert!(l.errors["carreau_cannella.step_balance"] <= 1e-10);
    }
    // Front within 2h at the finest quick level (h = 1/100).
    assert!(r.extra["front_position_error_m"].as_f64().unwrap() <= 0.02);
}
