//! Quick variants of the Terzaghi and equal-order cases.

use vertebrox::verification::run_case;

#[test]
fn terzaghi_quick() {
    let dir = std::env::temp_dir().join(format!("vertebrox-terzaghi-{}", std::process::id()));
    let r = run_case("terzaghi", true, &dir).unwrap();
    assert!(r.pass, "{:?}", r.failures);
    // Combined refinement dt ∝ h with implicit Euler: first order (gate 0.9).
    for (k, o) in &r.observed_order {
        assert!(*o >= 0.9 && *o <= 1.3, "{k}: {o}");
    }
    // Relative L2 pressure error ≤ 1 % at the finest level (n = 64, ΔT_v = 0.003125), at all
    // of T_v = 0.05, 0.1, 0.2.
    assert!(r.extra["rel_p_l2_finest"].as_f64().unwrap() <= 0.01);
    for l in &r.levels {
        assert!(l.errors["step_balance"] <= 1e-10);
    }
}

#[test]
fn equal_order_first_step() {
    let dir = std::env::temp_dir().join(format!("vertebrox-eq-{}", std::process::id()));
    let r = run_case("equal-order", true, &dir).unwrap();
    // Gates: the controls (resolved boundary layer) are monotone within [0, q0], the
    // stabilised low-permeability step is not oscillating, and Terzaghi / Biot MMS keep their
    // gates with the stabilisation on.
    assert!(r.pass, "{:?}", r.failures);
    // Levels: 0 plain low K, 1 plain control, 2 stabilised low K, 3 stabilised control.
    assert_eq!(r.levels[1].errors["sign_changes"], 0.0);
    assert_eq!(r.levels[3].errors["sign_changes"], 0.0);
    // Reported finding (docs/numerics.md §5): at K = 1e-14 m², dt = 1e-6 s the plain
    // first-step pressure is a checkerboard (p/q0 alternating near 0 and 2 along the column).
    assert_eq!(
        r.extra["oscillates_low_permeability"],
        serde_json::json!(true)
    );
    assert!(r.levels[0].errors["p_max_over_q0"] > 1.5);
    // With the fluid-pressure Laplacian stabilisation (τ = h²/(4(λ+2μ))) the undrained first
    // step is monotone: at most the one inflection of the boundary layer and p/q0 in [0, 1]
    // up to 1e-6 (the undrained value is 1).
    assert_eq!(
        r.extra["oscillates_low_permeability_stabilised"],
        serde_json::json!(false)
    );
    assert!(r.levels[2].errors["sign_changes"] <= 1.0);
    // Orders kept with the stabilisation: Terzaghi combined refinement first order (gate 0.9),
    // Biot MMS u and p second order in L2 (gate 1.8).
    for (k, o) in &r.observed_order {
        assert!(*o >= r.required_order[k], "{k}: {o}");
    }
    assert!(r.observed_order["biot_stabilised.p_l2"] >= 1.8);
    assert!(r.observed_order["biot_stabilised.u_l2"] >= 1.8);
    assert!(
        r.extra["terzaghi_stabilised_rel_p_l2_finest"]
            .as_f64()
            .unwrap()
            <= 0.01
    );
}
