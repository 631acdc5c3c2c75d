//! vertebrox and FiPy (committed reference output, verification/reference/) against the exact
//! Buckley–Leverett solution and against each other. No Python needed here.

use vertebrox::verification::crosscheck::{buckley_leverett, run_case};

/// Gates in `verification::crosscheck::buckley_leverett`: both codes converge in L1 at order
/// ≥ 0.6 with finest error ≤ 0.02; the box scheme equals FiPy's cell-centred upwind scheme on
/// cells shifted by h/2, so matched saturations agree to ≤ 1e-6 (solver tolerances); FiPy
/// conserves the injected cement volume; both took the same time steps.
#[test]
fn buckley_leverett_vertebrox_and_fipy_converge_to_the_exact_solution() {
    let r = run_case(buckley_leverett::CASE, true, &std::env::temp_dir())
        .expect("a cross-check case")
        .unwrap();
    for l in &r.levels {
        eprintln!(
            "h = {:.4}  dt = {:.3} s  {:?}  vertebrox {:.3} s  {:?}",
            l.h, l.dt, l.errors, l.wall_seconds, l.extra
        );
    }
    eprintln!("orders {:?}", r.observed_order);
    assert!(r.pass, "{:?}", r.failures);
    let matched = r.extra["matched_max_difference"].as_f64().unwrap();
    assert!(matched <= buckley_leverett::MATCHED_TOL, "{matched:e}");
}

/// Steady 1D Darcy with variable K: vertebrox, FiPy and their difference all converge at
/// second order (gate 1.8) against the closed-form pressure.
#[test]
fn darcy_1d_vertebrox_and_fipy_converge_at_second_order() {
    use vertebrox::verification::crosscheck::fipy_darcy;
    let r = run_case(fipy_darcy::CASE, true, &std::env::temp_dir())
        .expect("a cross-check case")
        .unwrap();
    for l in &r.levels {
        eprintln!(
            "h = {:.4}  {:?}  vertebrox {:.4} s  {:?}",
            l.h, l.errors, l.wall_seconds, l.extra
        );
    }
    eprintln!("orders {:?}", r.observed_order);
    assert!(r.pass, "{:?}", r.failures);
}
