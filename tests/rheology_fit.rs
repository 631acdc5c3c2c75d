//! Tests of the (λ_rh, n_rh) fit to two tube-flow points (docs/model.md §6).

use proptest::prelude::*;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::rheology_fit::*;
use vertebrox::physics::tube_flow::Pipe;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Synthetic data: the pressure drops the pipe relation gives for `f` at the two flow rates.
/// (The fit inverts the same relation, so this checks the inversion, not the pipe relation,
/// which tests/tube_flow.rs checks against the spec table and an independent oracle.)
fn points(pipe: &Pipe, f: &Carreau, q: [f64; 2]) -> [TubeFlowPoint; 2] {
    q.map(|q| TubeFlowPoint {
        flow_rate_m3_per_s: q,
        pressure_drop_pa: pipe.pressure_drop(f, q).unwrap(),
    })
}

#[test]
fn recovers_the_published_cement_through_a_cannula() {
    // Cement of the source paper (μ0 1930, μ∞ 1.93 Pa s, λ 1.38 s, n 0.30) at 0.1 and 0.4 ml/s
    // through R = 1.35 mm, L = 0.12 m. Recovery bound 1e-8 relative (far below the fit's use: the cement's
    // parameters are published to three digits); the residual
    // tolerance 1e-13 and a Jacobian condition of O(10) put the actual error near 1e-12.
    let cement = Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap();
    let pipe = Pipe::new(1.35e-3, 0.12).unwrap();
    let pts = points(&pipe, &cement, [1e-7, 4e-7]);
    let fit = fit_rheology(&pipe, 1930.0, 1.93, pts, &FitParams::default()).unwrap();
    println!(
        "cement fit: dp = {:.6e} Pa, {:.6e} Pa; lambda = {:.15} s, n = {:.15}, {:?}",
        pts[0].pressure_drop_pa, pts[1].pressure_drop_pa, fit.fluid.lambda_s, fit.fluid.n, fit.info
    );
    assert!(rel(fit.fluid.lambda_s, 1.38) < 1e-8, "{fit:?}");
    assert!(rel(fit.fluid.n, 0.30) < 1e-8, "{fit:?}");
    assert!(fit.info.residual <= 1e-13);
    assert_eq!((fit.fluid.mu_0_pa_s, fit.fluid.mu_inf_pa_s), (1930.0, 1.93));
    // Point order does not matter.
    let swapped =
        fit_rheology(&pipe, 1930.0, 1.93, [pts[1], pts[0]], &FitParams::default()).unwrap();
    assert!(rel(swapped.fluid.lambda_s, 1.38) < 1e-8 && rel(swapped.fluid.n, 0.30) < 1e-8);
}

#[test]
fn rejects_data_no_carreau_law_can_produce() {
    let pipe = Pipe::new(1.35e-3, 0.12).unwrap();
    let p = |q: f64, dp: f64| TubeFlowPoint {
        flow_rate_m3_per_s: q,
        pressure_drop_pa: dp,
    };
    let params = FitParams::default();
    // Newtonian data at μ0 (on the upper Hagen–Poiseuille bound): slope 1, not shear-thinning.
    let hp = |mu: f64, q: f64| 8.0 * mu * 0.12 * q / (std::f64::consts::PI * 1.35e-3f64.powi(4));
    let e = fit_rheology(
        &pipe,
        1930.0,
        1.93,
        [p(1e-7, hp(1000.0, 1e-7)), p(4e-7, hp(1000.0, 4e-7))],
        &params,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("slope"), "{e}");
    // Pressure above the μ0 Newtonian drop.
    let e = fit_rheology(
        &pipe,
        1930.0,
        1.93,
        [p(1e-7, hp(2000.0, 1e-7)), p(4e-7, 1e5)],
        &params,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("point 1 pressure drop"), "{e}");
    // Pressure falling with flow rate.
    let e = fit_rheology(&pipe, 1930.0, 1.93, [p(1e-7, 2e5), p(4e-7, 1e5)], &params)
        .unwrap_err()
        .to_string();
    assert!(e.contains("slope"), "{e}");
    // Equal flow rates, bad values, μ∞ ≥ μ0.
    let e = fit_rheology(&pipe, 1930.0, 1.93, [p(1e-7, 2e5), p(1e-7, 3e5)], &params)
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 2 flow rate"), "{e}");
    let e = fit_rheology(&pipe, 1930.0, 1.93, [p(-1e-7, 2e5), p(4e-7, 3e5)], &params)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("point 1 flow rate") && e.contains("-0.0000001"),
        "{e}"
    );
    let e = fit_rheology(&pipe, 1930.0, 1930.0, [p(1e-7, 2e5), p(4e-7, 3e5)], &params)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mu-inf"), "{e}");
    let e = fit_rheology(
        &Pipe {
            radius_m: 0.0,
            length_m: 0.1,
        },
        1930.0,
        1.93,
        [p(1e-7, 2e5), p(4e-7, 3e5)],
        &params,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("radius"), "{e}");
}

#[test]
fn reports_no_convergence_with_iterations() {
    // One Newton iteration is not enough from the power-law guess: a Numerical error that says
    // how far it got (exit code 1), not a wrong answer.
    let cement = Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap();
    let pipe = Pipe::new(1.35e-3, 0.12).unwrap();
    let pts = points(&pipe, &cement, [1e-7, 4e-7]);
    let params = FitParams {
        tolerance: 1e-13,
        max_iterations: 1,
    };
    let e = fit_rheology(&pipe, 1930.0, 1.93, pts, &params).unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("after 1 Newton iterations"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn prop_recovers_lambda_and_n(
        mu0 in 10.0f64..1e4, ratio in 0.0f64..1e-2, lam in 0.05f64..20.0, n in 0.15f64..0.85,
        lg in 0.0f64..2.0, fac in 2.0f64..8.0,
    ) {
        // Flow rates chosen so that λ·4ū/R spans 1 … 100 (transition to power law, where both
        // λ and n are determined); recovery to 1e-8 relative.
        let f = Carreau::new(mu0, ratio * mu0, lam, n).unwrap();
        let pipe = Pipe::new(1e-3, 0.1).unwrap();
        let u = 10f64.powf(lg) / lam * 1e-3 / 4.0;
        let q1 = std::f64::consts::PI * 1e-6 * u;
        let pts = points(&pipe, &f, [q1, fac * q1]);
        let fit = fit_rheology(&pipe, mu0, ratio * mu0, pts, &FitParams::default());
        prop_assert!(fit.is_ok(), "{:?}", fit);
        let fit = fit.unwrap();
        prop_assert!(rel(fit.fluid.lambda_s, lam) < 1e-8, "{:?}", fit);
        prop_assert!(rel(fit.fluid.n, n) < 1e-8, "{:?}", fit);
    }
}
