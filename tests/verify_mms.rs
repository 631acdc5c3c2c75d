//! Quick variants of the manufactured-solution cases (the full levels run from
//! `vertebrox verify`): gates and the size of the errors.

use vertebrox::verification::mms::{two_phase_setup, CementModel};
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
    // Q1: L2 order 2, H1 order 1 (docs/verification.md §3.3); gates 1.9 / 0.95.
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
    // Q1 u and box p, both second order in L2 (docs/verification.md §3.3); gates 1.8.
    assert!(r.observed_order["u_l2"] >= 1.8);
    assert!(r.observed_order["p_l2"] >= 1.8);
    // ‖p − P‖ scale: τ S with ‖S‖_L2 = (1/2)^{3/2} = 0.354 at t = 1: relative error < 5 %.
    assert!(err(&r, 2, "p_l2") / 0.354 < 0.05);
}

#[test]
fn two_phase_quick() {
    let r = quick("mms-two-phase");
    assert!(r.pass, "{:?}", r.failures);
    // Full upwinding: s first order, p between 1 and 2 (docs/verification.md §3.3); gates 0.8 / 0.9.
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
    // Combined refinement (h and dt = 2h halved together, n = 8 → 16): at least first order
    // in every field (the gates), the error falls in each.
    for (k, min) in [
        ("combined_u_l2", 0.9),
        ("combined_p_l2", 0.9),
        ("combined_s_l2", 0.8),
    ] {
        assert!(r.observed_order[k] >= min, "{k}: {}", r.observed_order[k]);
    }
}

/// The 3D two-phase pressure study (not run by default: about 3 min in release, n = 24 has
/// 78 125 unknowns). Newtonian cement, docs/verification.md §3.2 fields in 3D, Dirichlet u, p, s on ∂Ω, dt = 0.5 s to
/// t = 1 s (`TimeLaw::Linear`: Euler exact in time).
///
/// Measured (lumped L2 p error): 2.70e-2, 2.80e-3, 3.56e-3, 3.62e-3, 3.37e-3, 3.07e-3 at
/// n = 4, 8, 12, 16, 20, 24 — local orders 3.27, −0.59, −0.06, 0.32, 0.50: the error peaks near
/// h = 1/14 and then decreases with a rising order, while the truncation errors of both balances
/// at the exact solution are first order (`two_phase_cube_pressure_anatomy`; cement rows 1.04,
/// marrow rows 0.89 from n = 16 to 24) and s converges (order ≈ 0.9). The error is dominated by
/// its volume mean (−2.97e-3 of 3.62e-3 at n = 16), which follows e(h) = A h² + B h with
/// A = 0.555, B = −0.0796 fitted on n = 4, 8 alone: predicted −2.78e-3, −2.81e-3, −2.59e-3,
/// −2.35e-3 at n = 12, 16, 20, 24, measured −2.92e-3, −2.97e-3, −2.75e-3, −2.50e-3 (within
/// 6 %). So the "stall" is the cancellation of an O(h²) component and an opposite O(h) (upwind)
/// component at h ≈ 1/8 (the 10× drop from 1/4 to 1/8) followed by the pre-asymptotic rise of
/// the O(h) part; the first-order regime starts beyond h = 1/24, out of reach of the gate's
/// budget (slabs with the plane-strain fields are gated instead).
///
/// Asserted: the p error decreases from n = 16 to 24, and the mean follows the two-term model
/// fitted on n = 4, 8 within 15 % at n = 16 and 24.
#[test]
#[ignore]
fn two_phase_cube_pressure_converges() {
    use vertebrox::verification::mms_anatomy::anatomy;
    let setup = two_phase_setup(CementModel::Newtonian, manufactured::TimeLaw::Linear).unwrap();
    let a: Vec<_> = [4, 8, 16, 24]
        .iter()
        .map(|&n| anatomy(&setup, n, 0.5, 1.0).unwrap())
        .collect();
    for x in &a {
        eprintln!("{x:?}");
    }
    assert!(a[3].p_l2 < a[2].p_l2, "{:?} {:?}", a[2], a[3]);
    // Mean error e(h) = A h² + B h through the n = 4 and n = 8 values.
    let (h1, h2) = (0.25, 0.125);
    let (m1, m2) = (a[0].p_mean_error, a[1].p_mean_error);
    let det = h1 * h1 * h2 - h1 * h2 * h2;
    let aa = (m1 * h2 - h1 * m2) / det;
    let bb = (h1 * h1 * m2 - h2 * h2 * m1) / det;
    for x in &a[2..] {
        let h = 1.0 / x.n as f64;
        let model = aa * h * h + bb * h;
        let rel = (x.p_mean_error - model).abs() / x.p_mean_error.abs();
        assert!(
            rel < 0.15,
            "n = {}: mean {:.3e}, model {model:.3e}",
            x.n,
            x.p_mean_error
        );
    }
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

/// The pressure stabilisation (option, off by default) on the two-phase MMS (not run by
/// default, ~20 s in release): Newtonian cement, plane-strain slabs n = 8, 16, 32, with and
/// without stabilisation. The perturbation is O(h²), so the gated orders (p L2 ≥ 0.9, s L2 ≥ 0.8
/// over these levels) must hold with it as without it. Measured: p L2 4.53e-3, 2.23e-3, 9.04e-4
/// plain (order 1.16) and 8.16e-3, 2.89e-3, 1.02e-3 stabilised (order 1.50: a larger O(h²)
/// constant that fades under refinement, 13 % above plain at n = 32); s L2 orders 1.42 / 1.35.
/// This is why the option stays off by default.
#[test]
#[ignore]
fn two_phase_orders_with_stabilisation() {
    use vertebrox::assembly::stabilization::PressureStabilization;
    use vertebrox::assembly::tpm_system::AssemblyOptions;
    use vertebrox::mesh::structured_box;
    use vertebrox::verification::mms::{run_mms_with, two_phase_setup_dim, Stepping};
    use vertebrox::verification::report::observed_order;
    let setup = two_phase_setup_dim(
        CementModel::Newtonian,
        manufactured::TimeLaw::Linear,
        manufactured::Dimension::PlaneStrain,
    )
    .unwrap();
    let step = Stepping::Fixed {
        dt_s: 0.5,
        t_end_s: 1.0,
    };
    for stab in [PressureStabilization::Off, PressureStabilization::STANDARD] {
        let options = AssemblyOptions {
            pressure_stabilization: stab,
            ..AssemblyOptions::default()
        };
        let (mut p, mut s) = (Vec::new(), Vec::new());
        for n in [8, 16, 32] {
            let h = 1.0 / n as f64;
            let mesh = structured_box([n, n, 1], [1.0, 1.0, h]).unwrap();
            let e = run_mms_with(&setup, mesh, step, options).unwrap();
            eprintln!(
                "{stab:?} n = {n}: p {:.4e}, s {:.4e}, u {:.4e}, balance {:.1e}",
                e.p_l2, e.s_l2, e.u_l2, e.balance.max_relative_defect
            );
            assert!(e.balance.max_relative_defect <= 1e-10);
            p.push((h, e.p_l2));
            s.push((h, e.s_l2));
        }
        let (op, os) = (observed_order(&p), observed_order(&s));
        eprintln!("{stab:?}: p order {op:.3}, s order {os:.3}");
        assert!(op >= 0.9 && os >= 0.8, "{stab:?}: p {op}, s {os}");
    }
}
