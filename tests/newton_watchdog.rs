//! The Newton watchdog on the Buckley–Leverett column of the FiPy cross-check: the same
//! converged answer as plain backtracking, with fewer evaluations.

use vertebrox::time::adaptive_euler::Predictor;
use vertebrox::verification::crosscheck::buckley_leverett::{solve_with, WATCHDOG_STEPS};

/// Both runs take the same time steps and converge every step to the same tolerances (scaled
/// update ≤ 1e-11 after quadratic convergence, per-step balance ≤ 1e-10), so their saturations
/// differ by far less than 1e-8 over 60 steps of a contractive (monotone, implicit) scheme.
/// Backtracking cuts the full steps at the front, where the watchdog takes them (the
/// measured evaluation counts are printed).
#[test]
fn watchdog_gives_the_same_column_with_fewer_evaluations() {
    let plain = solve_with(100, 0, Predictor::None).unwrap();
    let watchdog = solve_with(100, WATCHDOG_STEPS, Predictor::None).unwrap();
    eprintln!(
        "plain: {} steps, {} iterations, {} evaluations, {} backtracks, {:.3} s",
        plain.steps,
        plain.newton_iterations,
        plain.evaluations,
        plain.backtracks,
        plain.wall_seconds
    );
    eprintln!(
        "watchdog: {} steps, {} iterations, {} evaluations, {} backtracks, {:.3} s",
        watchdog.steps,
        watchdog.newton_iterations,
        watchdog.evaluations,
        watchdog.backtracks,
        watchdog.wall_seconds
    );
    assert_eq!(plain.steps, watchdog.steps);
    let diff = plain
        .cement_saturation
        .iter()
        .zip(&watchdog.cement_saturation)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff < 1e-8, "saturations differ by {diff:e}");
    assert!(plain.backtracks > 0, "the plain run never backtracked");
    assert!(
        watchdog.evaluations < plain.evaluations,
        "{} evaluations with the watchdog, {} without",
        watchdog.evaluations,
        plain.evaluations
    );
}
