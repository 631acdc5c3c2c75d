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
    // Relative L2 pressure error ≤ 1 % at the finest level (n = 64, ΔT_v = 0.003125), the
    // issue's gate, at all of T_v = 0.05, 0.1, 0.2.
    assert!(r.extra["rel_p_l2_finest"].as_f64().unwrap() <= 0.01);
    for l in &r.levels {
        assert!(l.errors["step_balance"] <= 1e-10);
    }
}

#[test]
fn equal_order_first_step() {
    let dir = std::env::temp_dir().join(format!("vertebrox-eq-{}", std::process::id()));
    let r = run_case("equal-order", true, &dir).unwrap();
    // The control (resolved boundary layer) is monotone and within [0, q0].
    assert!(r.pass, "{:?}", r.failures);
    assert_eq!(r.levels[1].errors["sign_changes"], 0.0);
    // Reported finding (math-reference §5.5): at K = 1e-14 m², dt = 1e-6 s the first-step
    // pressure is a checkerboard (p/q0 alternating near 0 and 2 along the column). If the
    // discretisation is stabilised this assertion must be inverted.
    assert_eq!(
        r.extra["oscillates_low_permeability"],
        serde_json::json!(true)
    );
}
