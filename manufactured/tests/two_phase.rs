//! Two-phase manufactured case: reference values of docs/verification.md §3.2, the sympy cross-check,
//! and derivative consistency of the sources.

use manufactured::laws::carreau::Carreau;
use manufactured::{Dimension, Rheology, TimeLaw, TwoPhase, Upscaling};

#[test]
fn plane_strain_matches_math_reference_6_2() {
    // docs/verification.md §3.2 (sympy, 2D plane strain) at (x, y, t) = (0.3, 0.6, 0.5):
    // f_u = (1.72810, −1.18270), f_V = 0.942168, f_M = 0.901953 (6 significant digits,
    // so tolerance = half a unit of the last digit).
    let case = TwoPhase::spec_6_2(Dimension::PlaneStrain, TimeLaw::Linear);
    let f = case.source([0.3, 0.6, 0.123], 0.5).unwrap();
    assert!((f.f_u[0] - 1.72810).abs() <= 5e-6, "{}", f.f_u[0]);
    assert!((f.f_u[1] + 1.18270).abs() <= 5e-6, "{}", f.f_u[1]);
    assert_eq!(f.f_u[2], 0.0, "plane strain: no z-momentum source");
    assert!(
        (f.f_mixture() - 0.942168).abs() <= 5e-7,
        "{}",
        f.f_mixture()
    );
    assert!((f.f_marrow - 0.901953).abs() <= 5e-7, "{}", f.f_marrow);
}

const CEMENT: Carreau = Carreau {
    mu_0_pa_s: 1930.0,
    mu_inf_pa_s: 1.93,
    lambda_s: 1.38,
    n: 0.30,
};

/// Case with docs/model.md §6.2 cement and foam-like K, pressure scale chosen so the cement is
/// well into shear thinning (checked below).
fn carreau_case(upscaling: Upscaling) -> TwoPhase {
    TwoPhase {
        mu_l_pa: 2.0,
        lambda_l_pa: 3.0,
        permeability_m2: 2.1e-9,
        porosity: 0.8,
        lambda_bc: 3.0,
        cement: Rheology::Carreau {
            law: CEMENT,
            upscaling,
        },
        marrow: Rheology::Newtonian { mu_pa_s: 0.1 },
        u_scale_m_per_s: 1e-3,
        p_scale_pa: 1e9,
        ..TwoPhase::spec_6_2(Dimension::Three, TimeLaw::Linear)
    }
}

#[test]
fn carreau_sources_match_finite_differences_of_exact_fluxes() {
    // f_C = −n0 ∂t s + (1−s) div ∂t u + div q_C, with div q_C here by central differences of
    // the f64 flux (own closure solve at each point) and the rest from `exact`. AD and FD must
    // agree to the FD error: h = 1e-5 m, O(h²) truncation ~1e-10 and closure round-off
    // 1e-15/h = 1e-10, relative to the largest term.
    for up in [
        Upscaling::Cannella,
        Upscaling::HirasakiPope,
        Upscaling::AverageViscosity {
            char_radius_m: 0.32e-3,
        },
    ] {
        let case = carreau_case(up);
        case.validate().unwrap();
        let (x, t) = ([0.31, 0.62, 0.47], 0.7);
        let fl = case.fluxes(x, t).unwrap();
        assert!(
            fl.mu_cement_pa_s < 0.5 * CEMENT.mu_0_pa_s,
            "{up:?}: test must exercise shear thinning, mu = {}",
            fl.mu_cement_pa_s
        );
        let h = 1e-5;
        let mut div_c = 0.0;
        let mut div_m = 0.0;
        for k in 0..3 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            let (fp, fm) = (case.fluxes(xp, t).unwrap(), case.fluxes(xm, t).unwrap());
            div_c += (fp.q_cement[k] - fm.q_cement[k]) / (2.0 * h);
            div_m += (fp.q_marrow[k] - fm.q_marrow[k]) / (2.0 * h);
        }
        let e = case.exact(x, t);
        let fc = -0.8 * e.ds_dt + (1.0 - e.s) * e.div_du_dt + div_c;
        let fm = 0.8 * e.ds_dt + e.s * e.div_du_dt + div_m;
        let f = case.source(x, t).unwrap();
        let scale_c = div_c.abs() + e.ds_dt.abs();
        let scale_m = div_m.abs() + e.ds_dt.abs();
        assert!(
            (f.f_cement - fc).abs() < 1e-7 * scale_c,
            "{up:?}: {} vs {fc}",
            f.f_cement
        );
        assert!(
            (f.f_marrow - fm).abs() < 1e-7 * scale_m,
            "{up:?}: {} vs {fm}",
            f.f_marrow
        );
    }
}

#[test]
fn exact_time_derivatives_match_finite_differences() {
    // Saturating law: the AD time derivatives vs central FD in t (h = 1e-5 s, error ~1e-10).
    let case = TwoPhase::spec_6_2(
        Dimension::Three,
        TimeLaw::Saturating {
            time_constant_s: 1.0,
        },
    );
    let (x, t, h) = ([0.2, 0.35, 0.9], 0.4, 1e-5);
    let (ep, em, e) = (case.exact(x, t + h), case.exact(x, t - h), case.exact(x, t));
    assert!((e.ds_dt - (ep.s - em.s) / (2.0 * h)).abs() < 1e-9);
    assert!((e.dp_dt - (ep.p - em.p) / (2.0 * h)).abs() < 1e-9);
    for i in 0..3 {
        assert!((e.du_dt[i] - (ep.u[i] - em.u[i]) / (2.0 * h)).abs() < 1e-9);
    }
    let div = |e: &manufactured::Exact| e.grad_u[0][0] + e.grad_u[1][1] + e.grad_u[2][2];
    assert!((e.div_du_dt - (div(&ep) - div(&em)) / (2.0 * h)).abs() < 1e-9);
    // Saturation bounds of the documented field: s ∈ [0.3, 0.7] (τ ≤ 1).
    assert!(e.s >= 0.3 && e.s <= 0.7);
}

#[test]
fn marrow_carreau_and_zero_gradient_are_finite() {
    // At t = 0, ∇p = 0 everywhere: the closures take the zero-shear plateau, no NaN.
    let mut case = carreau_case(Upscaling::Cannella);
    case.marrow = Rheology::Carreau {
        law: Carreau {
            mu_0_pa_s: 1.0,
            mu_inf_pa_s: 0.1,
            lambda_s: 10.0,
            n: 0.5,
        },
        upscaling: Upscaling::HirasakiPope,
    };
    let f = case.source([0.4, 0.5, 0.6], 0.0).unwrap();
    for v in [f.f_u[0], f.f_u[1], f.f_u[2], f.f_cement, f.f_marrow] {
        assert!(v.is_finite());
    }
    let g = case.source([0.4, 0.5, 0.6], 0.3).unwrap();
    assert!(g.f_cement.is_finite() && g.f_marrow.is_finite());
}
