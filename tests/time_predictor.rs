//! The linear predictor of the time stepping on the Buckley–Leverett column of the FiPy
//! cross-check: the same converged answer as starting each step from the previous state, with
//! fewer Newton iterations.

use vertebrox::time::adaptive_euler::Predictor;
use vertebrox::verification::crosscheck::buckley_leverett::{solve_with, WATCHDOG_STEPS};

/// Both runs take the same time steps and converge every step to the same tolerances (scaled
/// update ≤ 1e-11 after quadratic convergence, per-step balance ≤ 1e-10); only Newton's first
/// guess differs, so their saturations differ by far less than 1e-8 over 60 steps of a
/// contractive (monotone, implicit) scheme. The measured counts are printed.
#[test]
fn linear_predictor_gives_the_same_column_with_fewer_newton_iterations() {
    let plain = solve_with(100, WATCHDOG_STEPS, Predictor::None).unwrap();
    let predicted = solve_with(100, WATCHDOG_STEPS, Predictor::Linear).unwrap();
    for (name, run) in [("no predictor", &plain), ("linear predictor", &predicted)] {
        eprintln!(
            "{name}: {} steps, {} iterations, {} evaluations, {:.3} s",
            run.steps, run.newton_iterations, run.evaluations, run.wall_seconds
        );
    }
    assert_eq!(plain.steps, predicted.steps);
    let diff = plain
        .cement_saturation
        .iter()
        .zip(&predicted.cement_saturation)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff < 1e-8, "saturations differ by {diff:e}");
    assert!(
        predicted.newton_iterations < plain.newton_iterations,
        "{} Newton iterations with the predictor, {} without",
        predicted.newton_iterations,
        plain.newton_iterations
    );
}
