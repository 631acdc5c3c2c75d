//! Buckley–Leverett exact solution: reference values of docs/verification.md §6.3, mass
//! conservation, cell averages, and the rate-dependent extension.

use manufactured::laws::carreau::Carreau;
use manufactured::{BuckleyLeverett, BuckleyLeverettParams, Rheology, Upscaling};

fn newtonian(lambda_bc: f64, ratio_c_over_m: f64) -> BuckleyLeverettParams {
    BuckleyLeverettParams {
        lambda_bc,
        cement: Rheology::Newtonian {
            mu_pa_s: ratio_c_over_m,
        },
        marrow: Rheology::Newtonian { mu_pa_s: 1.0 },
        porosity: 0.5,
        permeability_m2: 1e-9,
        total_velocity_m_per_s: 1e-3,
        s_left: 1.0,
        s_right: 0.0,
        samples: 20_000,
    }
}

/// Gauss–Legendre 10 on `[a, b]`.
fn gl10(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const N: [(f64, f64); 5] = [
        (0.148_874_338_981_631_2, 0.295_524_224_714_752_9),
        (0.433_395_394_129_247_2, 0.269_266_719_309_996_4),
        (0.679_409_568_299_024_4, 0.219_086_362_515_982),
        (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
        (0.973_906_528_517_171_7, 0.066_671_344_308_688_1),
    ];
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
    N.iter()
        .map(|(x, w)| w * (f(m + h * x) + f(m - h * x)))
        .sum::<f64>()
        * h
}

/// `∫_a^b f` for f smooth on (a, b) with possible power singularities at both ends:
/// panels graded geometrically (ratio 2, 50 levels) towards both ends.
fn integrate(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let mut sum = 0.0;
    let mut h = 0.5 * (b - a);
    for _ in 0..50 {
        sum += gl10(f, a + 0.5 * h, a + h) + gl10(f, b - h, b - 0.5 * h);
        h *= 0.5;
    }
    sum
}

#[test]
fn reference_values_math_reference_4_3() {
    // (ℓ, μ_C/μ_M) → s*, σφ/v_t  [docs/verification.md §6.3, mpmath], tolerance half a unit of the
    // last printed digit.
    let table = [
        (2.0, 1.0, 0.5593803, 1.5552177, 5e-8, 5e-8),
        (2.0, 0.1, 0.34954591, 2.2814718, 5e-9, 5e-8),
        (2.0, 1000.0, 0.93876328, 1.048439, 5e-9, 5e-7),
        (0.5, 10.0, 0.56223601, 1.6183089, 5e-9, 5e-8),
    ];
    for (l, ratio, s_ref, sigma_ref, tol_s, tol_sigma) in table {
        let p = newtonian(l, ratio);
        let bl = BuckleyLeverett::new(p).unwrap();
        let s = bl.shock_saturation().expect("leading shock");
        let sigma = bl.front_speed() * p.porosity / p.total_velocity_m_per_s;
        assert!(
            (s - s_ref).abs() <= tol_s,
            "({l}, {ratio}): s* = {s:.10} vs {s_ref}"
        );
        assert!(
            (sigma - sigma_ref).abs() <= tol_sigma,
            "({l}, {ratio}): σ = {sigma:.10}"
        );
        // Welge tangency checked with FD of f (independent of the dual derivative):
        // f'(s*) s* = f(s*) (s_R = 0, f(0) = 0); FD step 1e-6, error ~1e-11.
        let h = 1e-6;
        let fd =
            (p.fractional_flow(s + h).unwrap() - p.fractional_flow(s - h).unwrap()) / (2.0 * h);
        assert!((fd * s - p.fractional_flow(s).unwrap()).abs() < 1e-8);
    }
}

#[test]
fn mass_is_conserved() {
    // ∫_0^X s dx = X s_R + (v_t t/φ)(f(s_L) − f(s_R)) = v_t t/φ for s_R = 0, s_L = 1
    // (integral of the balance law with inflow flux v_t f(s_L)); X beyond the front.
    for (l, ratio) in [(2.0, 1.0), (2.0, 1000.0), (0.5, 10.0), (2.0, 0.1)] {
        let p = newtonian(l, ratio);
        let bl = BuckleyLeverett::new(p).unwrap();
        let t = 250.0;
        let x_front = bl.front_speed() * t;
        let sat = |x: f64| bl.saturation(x, t).unwrap();
        // Smooth on (0, x_front) (fan + plateau, cube-root-type singularity at 0), s_R beyond.
        let total = integrate(&sat, 0.0, x_front);
        let expected = p.total_velocity_m_per_s * t / p.porosity;
        // Quadrature of a piecewise-smooth function split at its kinks: ~1e-10 relative.
        assert!(
            (total / expected - 1.0).abs() < 1e-8,
            "({l}, {ratio}): {total} vs {expected}"
        );
        // The exact-antiderivative average over [0, 1.5 x_front] must say the same.
        let avg = bl.average_over(0.0, 1.5 * x_front, t).unwrap() * 1.5 * x_front;
        assert!((avg / expected - 1.0).abs() < 1e-12, "{avg} vs {expected}");
    }
}

#[test]
fn cell_averages_match_quadrature_across_the_shock() {
    let p = newtonian(2.0, 1.0);
    let bl = BuckleyLeverett::new(p).unwrap();
    let t = 100.0;
    let xf = bl.front_speed() * t;
    let sat = |x: f64| bl.saturation(x, t).unwrap();
    // Cells: one straddling the shock, one inside the fan, one ahead of the front.
    for (a, b) in [
        (0.9 * xf, 1.1 * xf),
        (0.3 * xf, 0.5 * xf),
        (1.2 * xf, 1.4 * xf),
    ] {
        let reference = if a < xf && xf < b {
            (integrate(&sat, a, xf) + sat(0.5 * (xf + b)) * (b - xf)) / (b - a)
        } else {
            integrate(&sat, a, b) / (b - a)
        };
        let avg = bl.average_over(a, b, t).unwrap();
        assert!(
            (avg - reference).abs() < 1e-9,
            "[{a}, {b}]: {avg} vs {reference}"
        );
    }
    // Profile sanity: s_L behind, s_R ahead, s* just behind the front.
    assert_eq!(bl.saturation(1.01 * xf, t).unwrap(), 0.0);
    let s_star = bl.shock_saturation().unwrap();
    assert!((bl.saturation(0.999_999 * xf, t).unwrap() - s_star).abs() < 1e-4);
    assert!(bl.saturation(1e-9 * xf, t).unwrap() > 0.99);
}

#[test]
fn bad_input_is_an_error() {
    let mut p = newtonian(2.0, 1.0);
    p.s_right = 1.0;
    assert!(BuckleyLeverett::new(p).is_err());
    let bl = BuckleyLeverett::new(newtonian(2.0, 1.0)).unwrap();
    assert!(bl.saturation(-1.0, 1.0).is_err());
    assert!(bl.average_over(0.5, 0.1, 1.0).is_err());
}

const CEMENT: Carreau = Carreau {
    mu_0_pa_s: 1930.0,
    mu_inf_pa_s: 1.93,
    lambda_s: 1.38,
    n: 0.30,
};

fn carreau(upscaling: Upscaling, v_t: f64) -> BuckleyLeverettParams {
    BuckleyLeverettParams {
        lambda_bc: 3.0,
        cement: Rheology::Carreau {
            law: CEMENT,
            upscaling,
        },
        marrow: Rheology::Newtonian { mu_pa_s: 100.0 },
        porosity: 0.92,
        permeability_m2: 2.1e-9,
        total_velocity_m_per_s: v_t,
        s_left: 1.0,
        s_right: 0.0,
        samples: 2_000,
    }
}

const MODELS: [Upscaling; 3] = [
    Upscaling::Cannella,
    Upscaling::HirasakiPope,
    Upscaling::AverageViscosity {
        char_radius_m: 0.32e-3,
    },
];

#[test]
fn rate_dependent_plateau_limit_equals_newtonian() {
    // At v_t = 1e-9 m/s the cement shear rate is ≲ 1e-4 1/s (λγ̇ ≲ 1e-4), so μ_C = μ_0 (1 −
    // O(1e-8)) and the solution equals the Newtonian one with μ_C = μ_0 to ~1e-7.
    let mut newt = carreau(Upscaling::Cannella, 1e-9);
    newt.cement = Rheology::Newtonian {
        mu_pa_s: CEMENT.mu_0_pa_s,
    };
    let reference = BuckleyLeverett::new(newt).unwrap();
    for up in MODELS {
        let bl = BuckleyLeverett::new(carreau(up, 1e-9)).unwrap();
        let (s, s_ref) = (
            bl.shock_saturation().unwrap(),
            reference.shock_saturation().unwrap(),
        );
        assert!((s - s_ref).abs() < 1e-6, "{up:?}: {s} vs {s_ref}");
        assert!((bl.front_speed() / reference.front_speed() - 1.0).abs() < 1e-6);
    }
}

#[test]
fn rate_dependent_solution_is_consistent() {
    // Shear-thinning regime (v_t = 1e-3 m/s): f solves its defining equation, the leading
    // shock satisfies Welge's tangency with FD slopes of the implicit f, mass is conserved.
    for up in MODELS {
        let p = carreau(up, 1e-3);
        let bl = BuckleyLeverett::new(p).unwrap();
        let s = bl.shock_saturation().unwrap();
        let f = |x: f64| p.fractional_flow(x).unwrap();
        let h = 1e-6;
        let fd = (f(s + h) - f(s - h)) / (2.0 * h);
        assert!((fd - p.fractional_flow_derivative(s).unwrap()).abs() < 1e-6 * fd.abs());
        assert!(
            (fd * s - f(s)).abs() < 1e-7,
            "{up:?}: Welge residual {}",
            fd * s - f(s)
        );
        // Effective cement viscosity at s* is well below μ_0 (the case is non-Newtonian).
        let w_c = f(s) * p.total_velocity_m_per_s / (p.porosity * s);
        let kr = manufactured::laws::brooks_corey::kr_cement(1.0 - s, p.lambda_bc);
        let mu = p
            .cement
            .viscosity_at_seepage(w_c, p.porosity * s, kr, p.permeability_m2)
            .unwrap();
        assert!(mu < 0.5 * CEMENT.mu_0_pa_s, "{up:?}: mu_C = {mu}");
        let t = 10.0;
        let avg = bl.average_over(0.0, 2.0 * bl.front_speed() * t, t).unwrap();
        let mass = avg * 2.0 * bl.front_speed() * t;
        let expected = p.total_velocity_m_per_s * t / p.porosity;
        assert!((mass / expected - 1.0).abs() < 1e-12);
        let xf = bl.front_speed() * t;
        let numeric = integrate(&|x: f64| bl.saturation(x, t).unwrap(), 0.0, xf);
        assert!(
            (numeric / expected - 1.0).abs() < 1e-7,
            "{up:?}: {numeric} vs {expected}"
        );
    }
}
