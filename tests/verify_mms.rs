//! Quick variants of the manufactured-solution cases (the full levels run from
//! `vertebrox verify`): gates and the size of the errors.

use vertebrox::verification::mms::{run_mms, two_phase_setup, CementModel, Stepping};
use vertebrox::verification::{run_case, CaseReport};

fn quick(case: &str) -> CaseReport {
    let dir = std::env::temp_dir().join(format!("vertebrox-{case}-{}", std::process::id()));
    let r = run_case(case, true, &dir).unwrap();
    r.write(&dir).unwrap();
    assert!(dir.join(format!("{case}.csv")).exists());
    r
}

fn err(r: &CaseReport, level: usize, name: &str) -> f64 {
    r.levels[level].errors[name]
}

#[test]
fn elasticity_quick() {
    let r = quick("mms-elasticity");
    assert!(r.pass, "{:?}", r.failures);
    // Q1: L2 order 2, H1 order 1 (math-reference §6.3); gates 1.9 / 0.95.
    assert!(r.observed_order["u_l2"] >= 1.9 && r.observed_order["u_l2"] <= 2.2);
    assert!(r.observed_order["u_h1"] >= 0.95 && r.observed_order["u_h1"] <= 1.2);
    // ‖u‖_L2 = |a| (1/2)^{3/2} = 0.0374 · 0.354 = 0.01323 m: at h = 1/8 the Q1 error is a few
    // times the interpolation error h²π²/8 ≈ 1.9 % relative, so below 3 %.
    let rel = err(&r, 2, "u_l2") / (0.0374166 * 0.5f64.powf(1.5));
    assert!(rel < 0.03, "relative L2 error {rel}");
    // p ≡ 0 exactly (Dirichlet 0, no source, steady).
    assert!(r.levels.iter().all(|l| l.errors["p_l2"] < 1e-12));
}

#[test]
fn biot_quick() {
    let r = quick("mms-biot");
    assert!(r.pass, "{:?}", r.failures);
    // Q1 u and box p, both second order in L2 (§6.3); gates 1.8.
    assert!(r.observed_order["u_l2"] >= 1.8);
    assert!(r.observed_order["p_l2"] >= 1.8);
    // ‖p − P‖ scale: τ S with ‖S‖_L2 = (1/2)^{3/2} = 0.354 at t = 1: relative error < 5 %.
    assert!(err(&r, 2, "p_l2") / 0.354 < 0.05);
}

#[test]
fn two_phase_quick() {
    let r = quick("mms-two-phase");
    assert!(r.pass, "{:?}", r.failures);
    // Full upwinding: s first order, p between 1 and 2 (§6.3); gates 0.8 / 0.9.
    assert!(r.observed_order["newtonian.p_l2"] >= 0.9);
    for m in ["newtonian", "cannella", "average_viscosity_a"] {
        assert!(r.observed_order[&format!("{m}.s_l2")] >= 0.8, "{m}");
        // ‖s − 1/2‖ = ‖S‖/5 = (1/2)/5 = 0.1 at t = 1 (plane strain, ‖sin πx sin πy‖ = 1/2):
        // relative s error below 5 % at h = 1/16.
        assert!(err(&r, 1, &format!("{m}.s_l2")) / 0.1 < 0.05, "{m}");
        // Quick levels 8, 16 for the Carreau cements: p is pre-asymptotic there (its order is
        // gated in the full run); it must still decrease.
        assert!(
            err(&r, 1, &format!("{m}.p_l2")) < err(&r, 0, &format!("{m}.p_l2")),
            "{m}"
        );
    }
    // The Carreau cases are genuinely shear-thinning in the exact solution (closure exercised).
    assert!(r.extra["cannella.min_mu_ratio_at_t_end"].as_f64().unwrap() < 0.8);
    assert!(
        r.extra["average_viscosity_a.min_mu_ratio_at_t_end"]
            .as_f64()
            .unwrap()
            < 0.8
    );
}

#[test]
fn time_convergence_quick() {
    let r = quick("time-convergence");
    assert!(r.pass, "{:?}", r.failures);
    // Implicit Euler is first order: the self-difference halves with dt (order 1 ± 0.15).
    for k in ["u_l2_vs_ref", "p_l2_vs_ref", "s_l2_vs_ref"] {
        let o = r.observed_order[k];
        assert!((0.9..=1.15).contains(&o), "{k}: {o}");
    }
}

/// Reproduction of an open issue (not run by default: about 30 s in release; it fails with
/// "order -0.59").
///
/// Evidence (full run, Newtonian cement, §6.2 fields in 3D, Dirichlet u, p, s on ∂Ω, dt = 0.5 s
/// to t = 1 s, `TimeLaw::Linear`): lumped L2 pressure error 2.70e-2, 2.80e-3, 3.56e-3,
/// 3.62e-3 at h = 1/4, 1/8, 1/12, 1/16 — no convergence beyond h = 1/8 — while s converges
/// (2.12e-2, 1.31e-2, 9.31e-3, 7.19e-3), single-phase Biot p converges at order 2 on the same
/// meshes, and the same two-phase problem with the plane-strain fields converges (p order
/// 1.0 → 1.4 from h = 1/8 to 1/64). Expected: order ≥ 0.9 (math-reference §6.3).
/// Unresolved whether this is a defect: the 10× drop from h = 1/4 to 1/8 suggests a
/// cancellation between an O(h) (upwind) and an O(h²) error component near h = 1/8, after which
/// the error would rise before decreasing like h; deciding needs h ≤ 1/24 in 3D (≈ 80 s per
/// linear solve on this machine).
#[test]
#[ignore]
fn two_phase_cube_pressure_converges() {
    let setup = two_phase_setup(CementModel::Newtonian, manufactured::TimeLaw::Linear).unwrap();
    let step = Stepping::Fixed {
        dt_s: 0.5,
        t_end_s: 1.0,
    };
    let e8 = run_mms(&setup, 8, step).unwrap();
    let e12 = run_mms(&setup, 12, step).unwrap();
    let order = (e8.p_l2 / e12.p_l2).ln() / (12.0f64 / 8.0).ln();
    assert!(
        order >= 0.9,
        "p_l2 {:.3e} (h = 1/8) -> {:.3e} (h = 1/12): order {order:.2}",
        e8.p_l2,
        e12.p_l2
    );
}

/// Measurement behind the 3D pressure study (not run by default; prints the anatomy of the
/// Newtonian 3D two-phase pressure error for n = 4, 8, 12, 16). Asserts only what consistency
/// requires: the truncation error of both balances decreases under refinement.
#[test]
#[ignore]
fn two_phase_cube_pressure_anatomy() {
    use vertebrox::verification::mms_anatomy::anatomy;
    let setup = two_phase_setup(CementModel::Newtonian, manufactured::TimeLaw::Linear).unwrap();
    let mut prev: Option<(f64, f64)> = None;
    for n in [4, 8, 12, 16] {
        let a = anatomy(&setup, n, 0.5, 1.0).unwrap();
        eprintln!("{a:?}");
        if let Some((tc, tm)) = prev {
            assert!(a.tau_cement < tc && a.tau_marrow < tm, "{a:?}");
        }
        prev = Some((a.tau_cement, a.tau_marrow));
    }
}

/// The finer 3D levels of the anatomy (not run by default; minutes in release): n = 20, 24.
#[test]
#[ignore]
fn two_phase_cube_pressure_anatomy_fine() {
    use vertebrox::verification::mms_anatomy::anatomy;
    let setup = two_phase_setup(CementModel::Newtonian, manufactured::TimeLaw::Linear).unwrap();
    for n in [20, 24] {
        let t0 = std::time::Instant::now();
        let a = anatomy(&setup, n, 0.5, 1.0).unwrap();
        eprintln!("{a:?} ({:.0} s)", t0.elapsed().as_secs_f64());
    }
}
