//! vertebrox against the committed NGSolve reference outputs (verification/reference/*.json,
//! regenerated and checked by tests/crosscheck_regenerate.rs). No Python needed here.

use vertebrox::verification::crosscheck::{biot, darcy, elasticity, reference_dir, run_case};
use vertebrox::verification::CaseReport;

fn run(case: &str) -> CaseReport {
    let dir = std::env::temp_dir();
    let report = run_case(case, true, &dir)
        .expect("a cross-check case")
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    eprintln!("{}", serde_json::to_string_pretty(&serde_json::json!({
        "case": report.case, "pass": report.pass, "extra": report.extra,
        "observed_order": report.observed_order, "failures": report.failures,
        "levels": report.levels.iter().map(|l| serde_json::json!({"h": l.h, "errors": l.errors, "wall": l.wall_seconds})).collect::<Vec<_>>(),
    })).unwrap());
    report
}

/// Same discrete problem in both codes (Q1, exact quadrature, same loads and Dirichlet data):
/// the nodal displacements agree to the round-off of two direct solvers.
#[test]
fn elasticity_agrees_with_ngsolve_to_round_off() {
    let r = run(elasticity::CASE);
    let d = r.extra["max_rel_difference"].as_f64().unwrap();
    assert!(d <= elasticity::TOLERANCE, "difference {d:e}");
    assert!(r.pass, "{:?}", r.failures);
    // The reference is not trivial: a zero or wrong-mesh reference would not pass the gate,
    // and the loads give displacements of order 1e-2 m (checked so a silent zero load shows).
    let (u, _, _) = elasticity::solve().unwrap();
    let umax = u.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(umax > 1e-3, "max |u| = {umax:e}");
    let _ = reference_dir();
}

/// Box method vs Galerkin: the difference is discretization only and shrinks at O(h²).
#[test]
fn darcy_box_minus_galerkin_shrinks_at_second_order() {
    let r = run(darcy::CASE);
    assert!(r.pass, "{:?}", r.failures);
    let order = r.observed_order["p_l2_rel_difference"];
    assert!(order >= darcy::REQUIRED_ORDER, "order {order}");
}

/// Terzaghi column: same linear systems in both codes (see the module docs of
/// `verification::crosscheck::biot`), so u and p agree to round-off at every output time;
/// both are within the loose gates of the Terzaghi series.
#[test]
fn biot_agrees_with_ngsolve_to_round_off() {
    let r = run(biot::CASE);
    assert!(r.pass, "{:?}", r.failures);
    assert!(r.extra["max_rel_difference"].as_f64().unwrap() <= biot::TOLERANCE);
}
