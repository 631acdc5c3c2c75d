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
    assert!(r.pass, "{:?}", r.failures);
    // docs/verification.md §6.3 reference values σφ/v_t (mpmath): the exact solution used is the
    // right one for each sub-case.
    for (k, v) in [
        ("bc2_ratio1", 1.5552177),
        ("bc2_ratio0.1", 2.2814718),
        ("bc2_ratio1000", 1.048439),
        ("bc0.5_ratio10", 1.6183089),
    ] {
        let got = r.extra["exact"][k]["sigma_phi_over_vt"].as_f64().unwrap();
        assert!((got - v).abs() < 1e-6, "{k}: {got}");
        // Monotone first-order scheme: L1 order 0.75–0.95 measured in 1D (docs/verification.md §6.4); gate 0.7.
        let o = r.observed_order[&format!("{k}.s_l1")];
        assert!((0.7..=1.1).contains(&o), "{k}: {o}");
        // Volume conservation of the box scheme: round-off (gate 1e-10).
        for l in &r.levels {
            assert!(l.errors[&format!("{k}.volume_error")] <= 1e-10);
            assert!(l.errors[&format!("{k}.step_balance")] <= 1e-10);
        }
    }
    // Gated front error (equal-area location) within 2h at the finest quick level
    // (h = 1/100) for every sub-case; measured 0.36h, 0.84h, 0.52h, 0.06h.
    let h = 0.01;
    for k in [
        "bc2_ratio1",
        "bc2_ratio0.1",
        "bc2_ratio1000",
        "bc0.5_ratio10",
    ] {
        let e = r.extra["front_position_error_m_by_subcase"][k]
            .as_f64()
            .unwrap();
        assert!(e <= 2.0 * h, "{k}: {e}");
        // The equal-area location is not dominated by the smearing: it is closer to σt than
        // the s*/2 threshold crossing (reported, not gated) in every sub-case.
        let fine = r.levels.last().unwrap();
        let thr = fine.errors[&format!("{k}.front_threshold_error_m")];
        assert!(e < thr, "{k}: equal-area {e} vs threshold {thr}");
    }
    // The documented reason for not gating the threshold crossing: for (2, 0.1) it lies
    // 2.17h from σt at h = 1/100 (smearing of the tangent upper side of the shock).
    let thr = r.levels.last().unwrap().errors["bc2_ratio0.1.front_threshold_error_m"];
    assert!(thr > 2.0 * h, "{thr}");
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

/// Measurement behind the choice of the front definition (not run by default, ~1 min in
/// release): (λ_bc, μ_C/μ_M) = (2, 0.1) at h = 1/200 with Courant numbers 0.5 and 0.1 on the
/// front speed. A smaller time step reduces the numerical diffusion σh(1 + ν)/2 of implicit
/// upwinding, so the smearing-dominated s*/2 crossing moves closer to σt, but the equal-area
/// location is within 2h at both.
#[test]
#[ignore]
fn front_error_against_courant_number() {
    use vertebrox::verification::buckley_leverett::{newtonian_setup, run_level_cfl};
    let setup = newtonian_setup(2.0, 0.1).unwrap();
    let n = 200;
    let h = 1.0 / n as f64;
    let mut thr = Vec::new();
    for cfl in [0.5, 0.1] {
        let l = run_level_cfl(&setup, n, cfl).unwrap();
        eprintln!(
            "CFL {cfl}: threshold front error {:.3}h, equal-area {:.3}h, L1 {:.3e}, {:.1} s",
            l.front_threshold_error_m / h,
            l.front_error_m / h,
            l.s_l1,
            l.wall_seconds
        );
        assert!(l.front_error_m <= 2.0 * h);
        thr.push(l.front_threshold_error_m);
    }
    assert!(thr[1] < thr[0]);
}
