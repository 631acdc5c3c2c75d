//! Work against error, vertebrox vs NGSolve (Q1 elasticity and Q1 Darcy on the unit cube), at
//! the quick report's sizes (elasticity 8³, 16³; Darcy 16³, 32³). Needs the pinned Python
//! reference environment, built here by tests/common (never skipped).

#[path = "../../tests/common/mod.rs"]
mod common;

use vertebrox_studies::performance::ngsolve_work_precision::{
    measure_case, Case, CaseComparison, NgsolvePlan,
};

fn run(case: Case, levels: &[usize]) -> CaseComparison {
    common::python_reference();
    let plan = NgsolvePlan::new(true);
    let dir = common::scratch_dir(&format!("performance_ngsolve_{}", case.name()));
    let c = measure_case(case, levels, &plan, &dir).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{}", serde_json::to_string_pretty(&c).unwrap());
    assert!(c.ngsolve_note.is_none(), "{:?}", c.ngsolve_note);
    assert_eq!(c.ngsolve.len(), levels.len(), "NGSolve ran every level");
    c
}

/// Fitted order log2(e_coarse / e_fine) between consecutive levels (h halves).
fn orders(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn check(c: &CaseComparison, agreement: f64) {
    let plan = NgsolvePlan::new(true);
    for v in &c.vertebrox {
        for p in &v.pcg {
            // PCG against the direct LU of the same system. The CG stopping test bounds the
            // relative residual by rel_tol, so the relative error is at most cond(K)·rel_tol;
            // for these Q1 operators on n³ cells of the unit cube cond(K) ≤ 10 n² (extreme
            // eigenvalues ~ h and ~ π² h³ times the coefficients, μ = λ = 1 or 0.5 ≤ K ≤ 1.5).
            let bound = 10.0 * (v.n * v.n) as f64 * plan.rel_tol;
            let d = p
                .rel_difference_to_direct
                .expect("direct run at the quick sizes");
            assert!(
                d <= bound,
                "n = {} {}: |x_pcg − x_lu| = {d:e} > {bound:e}",
                v.n,
                p.preconditioner
            );
            // The algebraic error is negligible next to the discretization error (0.1 %).
            let el = v.direct_l2_error.unwrap();
            assert!(
                (p.l2_error - el).abs() <= 1e-3 * el,
                "{} vs {el}",
                p.l2_error
            );
            assert!(p.relative_residual <= plan.rel_tol);
        }
    }
    // Q1 converges at order 2 in L2 for these smooth solutions (Aubin–Nitsche for Galerkin
    // elasticity and Darcy; box method: Ewing, Lin & Lin 2002; the cell-centre K and the
    // quadrature of the loads are O(h²) consistent): the fitted order between levels must be
    // ≥ 1.8 (0.2 margin for the coarse pre-asymptotic level), in both codes.
    let evx: Vec<f64> = c
        .vertebrox
        .iter()
        .map(|v| v.best_pcg().unwrap().l2_error)
        .collect();
    let eng: Vec<f64> = c.ngsolve.iter().map(|l| l.cg_l2_error).collect();
    for (code, e) in [("vertebrox", &evx), ("NGSolve", &eng)] {
        for o in orders(e) {
            assert!(o >= 1.8, "{code} {:?}: order {o:.3} ({e:?})", c.case);
        }
    }
    // Same Q1 space on the same mesh: the errors agree up to quadrature (and, for Darcy, the
    // box method vs Galerkin and K at cell centres vs exact K), relative difference ≤ `agreement`
    // (see the callers for the reason of each value).
    for (a, b) in evx.iter().zip(&eng) {
        assert!(
            (a / b - 1.0).abs() <= agreement,
            "{:?}: vertebrox {a:e} vs NGSolve {b:e}",
            c.case
        );
    }
    // Dof counts as NGSolve counts them (all vertices, 3 components for elasticity).
    for (v, l) in c.vertebrox.iter().zip(&c.ngsolve) {
        assert_eq!(v.field_dofs, l.dofs);
    }
}

#[test]
fn elasticity_work_precision_against_ngsolve() {
    let c = run(Case::Elasticity, &NgsolvePlan::new(true).elasticity_levels);
    // Both Galerkin Q1 with the same stiffness (exact for Q1 on cubes); they differ only in
    // the quadrature of the sinusoidal load (2×2×2 Gauss vs NGSolve's order-4 rule), an O(h²)
    // perturbation of the load much smaller than the discretization error: within 1 %.
    check(&c, 0.01);
}

#[test]
fn darcy_work_precision_against_ngsolve() {
    let c = run(Case::Darcy, &NgsolvePlan::new(true).darcy_levels);
    // Box method (vertebrox) vs Galerkin (NGSolve) on the same Q1 space, K at the cell
    // centres vs exact K: both O(h²) in L2 but with different error constants; their errors
    // must agree within 15 % (the constants of two consistent second-order schemes, not the
    // same discrete problem).
    check(&c, 0.15);
}
