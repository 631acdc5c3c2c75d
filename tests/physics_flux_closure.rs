//! Integration tests of the implicit flux closure (docs/model.md §3, docs/rheology.md §6) with the
//! capillary-bundle models, and of the single-valuedness check on the non-monotone example of
//! docs/rheology.md §6 using an independent, test-local quadrature implementation of the
//! average-viscosity model (variant A, docs/rheology.md §2, §4.1).

use proptest::prelude::*;
use std::sync::Arc;
use vertebrox::physics::capillary_bundle::{shift_factor, CapillaryBundle};
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::flux_closure::{ClosureInput, ClosureParams, FluidLaw};
use vertebrox::physics::upscaling::{EffectiveViscosity, PoreState, Upscaling, UpscalingModel};

fn cement() -> Carreau {
    // Paper's cement (docs/model.md §6): μ0 = 1930, μ∞ = 1.93 Pa s, λ = 1.38 s, n = 0.30.
    Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
}

fn law(c: Carreau, m: impl Upscaling + 'static) -> FluidLaw {
    FluidLaw::new(c, Some(Arc::new(m))).unwrap()
}

fn input(k_r: f64, nb: f64, k: f64, g: f64) -> ClosureInput {
    ClosureInput {
        k_r,
        phase_fraction: nb,
        permeability_m2: k,
        grad_p_pa_per_m: g,
    }
}

/// Independent solution for the capillary bundle: the closure is equivalent to the Carreau
/// inverse τ(γ̇) = C B √2 G sqrt(k_r K / n^β), then |q| = γ̇ sqrt(n^β k_r K)/(C B √2)
/// (capillary_bundle module docs; follows from γ̇ = C B √2 (|q|/n^β) sqrt(n^β/(k_r K))).
fn bundle_flux_by_inversion(c: f64, f: &Carreau, inp: &ClosureInput) -> f64 {
    let a = c * shift_factor(f.n) * std::f64::consts::SQRT_2;
    let kk = inp.k_r * inp.permeability_m2;
    let tau = a * inp.grad_p_pa_per_m * (kk / inp.phase_fraction).sqrt();
    f.shear_rate_from_stress(tau) * (inp.phase_fraction * kk).sqrt() / a
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn closure_satisfies_its_equation(
        log_kr in -6.0f64..0.0, nb in 1e-4f64..1.0, log_k in -12.0f64..-7.0, log_g in 0.0f64..8.0,
        log_mu0 in -3.0f64..4.0, ratio in prop_oneof![Just(0.0), 1e-4f64..0.5], log_lam in -3.0f64..2.0,
        n in 0.1f64..0.999, c in prop_oneof![Just(6.0), Just(0.69), 0.1f64..10.0],
    ) {
        let mu0 = 10f64.powf(log_mu0);
        let f = Carreau::new(mu0, ratio * mu0, 10f64.powf(log_lam), n).unwrap();
        let m = CapillaryBundle::new(c).unwrap();
        let fl = law(f, m);
        let inp = input(10f64.powf(log_kr), nb, 10f64.powf(log_k), 10f64.powf(log_g));
        let out = fl.closure(&inp, &ClosureParams::default()).unwrap();
        let q = out.darcy_flux_m_per_s;
        // Re-evaluate μ_eff at the returned flux through the trait, independently of the loop.
        let mu = m.effective_viscosity(&f, &PoreState {
            seepage_velocity_m_per_s: q / nb, phase_fraction: nb, k_r: inp.k_r,
            permeability_m2: inp.permeability_m2, grad_p_pa_per_m: inp.grad_p_pa_per_m,
        }).mu_pa_s;
        let target = inp.k_r * inp.permeability_m2 * inp.grad_p_pa_per_m;
        prop_assert_eq!(mu, out.mu_pa_s);
        // Stopping test is 1e-13 relative; the spec asks for 1e-12.
        prop_assert!((q * mu - target).abs() <= 1e-12 * target, "rel residual {}", (q * mu - target) / target);
        // Agreement with the independent Carreau inversion: residual 1e-13 over a log slope
        // ≥ n ≥ 0.1 gives ≤ 1e-12 in |q|, plus ~1e-15 from the inversion.
        let q_ref = bundle_flux_by_inversion(c, &f, &inp);
        prop_assert!((q - q_ref).abs() <= 2e-12 * q_ref, "q {} vs {}", q, q_ref);
        prop_assert!(out.iterations <= 30, "iterations {}", out.iterations);
    }
}

/// Central differences of the closure μ_eff against its total derivatives.
fn check_total_derivatives(fl: &FluidLaw, inp: ClosureInput) {
    // Tight tolerance for the perturbed solves so that solver noise (≈ 1e-15 μ) stays well
    // below the finite-difference signal.
    let tight = ClosureParams {
        rel_tol: 1e-15,
        ..ClosureParams::default()
    };
    let out = fl.closure(&inp, &ClosureParams::default()).unwrap();
    let mu = |i: ClosureInput| fl.closure(&i, &tight).unwrap().mu_pa_s;
    let h = 1e-5;
    let fd = |x: f64, set: &dyn Fn(f64) -> ClosureInput| {
        (mu(set(x * (1.0 + h))) - mu(set(x * (1.0 - h)))) / (2.0 * h * x)
    };
    let d_kr = fd(inp.k_r, &|v| ClosureInput { k_r: v, ..inp });
    let d_n = fd(inp.phase_fraction, &|v| ClosureInput {
        phase_fraction: v,
        ..inp
    });
    let d_g = fd(inp.grad_p_pa_per_m, &|v| ClosureInput {
        grad_p_pa_per_m: v,
        ..inp
    });
    // Truncation (h² relative) ≈ 1e-10, noise 1e-15/h = 1e-10 of μ/x: 1e-7 μ/x is generous
    // by three orders and still far below the derivative values (O(μ/x)).
    let tol = |x: f64| 1e-7 * out.mu_pa_s / x;
    assert!(
        (d_kr - out.d_mu_d_kr).abs() <= tol(inp.k_r),
        "kr: {d_kr} vs {} at {inp:?}",
        out.d_mu_d_kr
    );
    assert!(
        (d_n - out.d_mu_d_phase_fraction).abs() <= tol(inp.phase_fraction),
        "n: {d_n} vs {} at {inp:?}",
        out.d_mu_d_phase_fraction
    );
    assert!(
        (d_g - out.d_mu_d_grad_p).abs() <= tol(inp.grad_p_pa_per_m),
        "G: {d_g} vs {} at {inp:?}",
        out.d_mu_d_grad_p
    );
}

#[test]
fn total_derivatives_match_central_differences_capillary_bundle() {
    let f = cement();
    for m in [
        CapillaryBundle::cannella(),
        CapillaryBundle::hirasaki_pope(),
    ] {
        let fl = law(f, m);
        // Low gradient (Carreau plateau), mid (transition) and high (power-law range), with
        // small and large k_r and phase fraction.
        for g in [1e2, 1e5, 1e7, 1e9] {
            for (kr, nb) in [(1.0, 0.92), (0.05, 0.3), (1e-4, 0.02)] {
                check_total_derivatives(&fl, input(kr, nb, 2.1e-9, g));
            }
        }
    }
}

#[test]
fn total_derivatives_match_central_differences_quadrature_average_viscosity() {
    // A model whose μ_eff depends on |w| in a different way (variant A, test-local quadrature).
    let fl = law(cement(), QuadratureAverageViscosity { r_m: 0.32e-3 });
    for g in [1e4, 1e6, 1e8] {
        check_total_derivatives(&fl, input(0.7, 0.5, 2.1e-9, g));
    }
}

#[test]
fn newtonian_fluid_gives_mu_for_every_model() {
    let f = Carreau::newtonian(0.004).unwrap(); // marrow-like 4 mPa s
    let models: Vec<Arc<dyn Upscaling>> = [
        UpscalingModel::Cannella,
        UpscalingModel::HirasakiPope,
        UpscalingModel::CapillaryBundle { c: 2.5 },
        UpscalingModel::AverageViscosity {
            r_char_m: 0.32e-3,
            variant: Default::default(),
            tabulated: false,
        },
    ]
    .iter()
    .map(|m| m.build().unwrap())
    .collect();
    let inp = input(0.3, 0.4, 2.1e-9, 1e5);
    for m in models {
        let fl = FluidLaw::new(f, Some(m.clone())).unwrap();
        assert!(fl.is_newtonian());
        let out = fl.closure(&inp, &ClosureParams::default()).unwrap();
        assert_eq!(out.mu_pa_s, 0.004, "{}", m.name());
        // Exactly Darcy's law: same arithmetic k_r K G / μ.
        assert_eq!(out.darcy_flux_m_per_s, 0.3 * 2.1e-9 * 1e5 / 0.004);
        assert_eq!(out.iterations, 0);
        assert_eq!(
            (out.d_mu_d_kr, out.d_mu_d_phase_fraction, out.d_mu_d_grad_p),
            (0.0, 0.0, 0.0)
        );
    }
    let fl = FluidLaw::newtonian(0.004).unwrap();
    let out = fl.closure(&inp, &ClosureParams::default()).unwrap();
    assert_eq!(out.mu_pa_s, 0.004);
    assert_eq!(out.iterations, 0);
}

#[test]
fn degenerate_limits_are_finite_and_consistent() {
    let fl = law(cement(), CapillaryBundle::cannella());
    let p = ClosureParams::default();
    // k_r = 0: no flow, zero-velocity limit μ0.
    let o = fl.closure(&input(0.0, 0.5, 2.1e-9, 1e6), &p).unwrap();
    assert_eq!((o.darcy_flux_m_per_s, o.mu_pa_s), (0.0, 1930.0));
    // |∇p| = 0: μ0.
    let o = fl.closure(&input(0.5, 0.5, 2.1e-9, 0.0), &p).unwrap();
    assert_eq!((o.darcy_flux_m_per_s, o.mu_pa_s), (0.0, 1930.0));
    assert_eq!(o.d_mu_d_grad_p, 0.0); // ∂μ/∂|w| = μ'(0)·a = 0 at rest
                                      // n^β = 0 and below the 1e-12 guard: absent phase, μ0, Newtonian flux.
    for nb in [0.0, 1e-13] {
        let o = fl.closure(&input(0.5, nb, 2.1e-9, 1e6), &p).unwrap();
        assert_eq!(o.mu_pa_s, 1930.0);
        assert_eq!(o.darcy_flux_m_per_s, 0.5 * 2.1e-9 * 1e6 / 1930.0);
    }
    // Near-degenerate but valid states converge with finite derivatives.
    for inp in [
        input(1e-30, 0.5, 2.1e-9, 1e6),
        input(0.5, 1e-11, 2.1e-9, 1e6),
        input(1.0, 1.0, 1e-7, 1e12),
        input(1.0, 1.0, 1e-14, 1e-6),
    ] {
        let o = fl.closure(&inp, &p).unwrap();
        assert!(
            o.darcy_flux_m_per_s.is_finite() && o.darcy_flux_m_per_s > 0.0,
            "{inp:?}"
        );
        assert!(o.mu_pa_s >= 1.93 && o.mu_pa_s <= 1930.0, "{inp:?}");
        assert!(
            o.d_mu_d_kr.is_finite()
                && o.d_mu_d_phase_fraction.is_finite()
                && o.d_mu_d_grad_p.is_finite(),
            "{o:?}"
        );
    }
}

#[test]
fn invalid_inputs_are_named_errors() {
    let fl = law(cement(), CapillaryBundle::cannella());
    let p = ClosureParams::default();
    for (inp, name) in [
        (input(-0.1, 0.5, 1e-9, 1.0), "k_r"),
        (input(0.5, f64::NAN, 1e-9, 1.0), "phase_fraction"),
        (input(0.5, 0.5, 0.0, 1.0), "permeability_m2"),
        (input(0.5, 0.5, 1e-9, -1.0), "grad_p_pa_per_m"),
    ] {
        let e = fl.closure(&inp, &p).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(name), "{e}");
    }
    let e = FluidLaw::new(cement(), None).unwrap_err();
    assert!(e.to_string().contains("upscaling"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Test-local average-viscosity model (variant A), by quadrature — an oracle independent of any
// closed form: ū = R J(g_w)/τ_w³ with J = ∫_0^{g_w} τ² g τ' dg (docs/rheology.md (2.1)) and
// <μ> = (2/τ_w²) ∫_0^{g_w} τ μ τ' dg (2.2), composite 8-point Gauss–Legendre on dyadic panels
// [g_w 2^-(j+1), g_w 2^-j], j < 48 (the integrands vanish like g³ at 0, so the neglected
// [0, g_w 2^-48] contributes < 1e-40 relative).

const GL8_X: [f64; 4] = [
    0.1834346424956498,
    0.525532409916329,
    0.7966664774136267,
    0.9602898564975363,
];
const GL8_W: [f64; 4] = [
    0.362683783378362,
    0.3137066458778873,
    0.2223810344533745,
    0.1012285362903763,
];

fn quad(f: &dyn Fn(f64) -> f64, g_w: f64) -> f64 {
    let mut sum = 0.0;
    let mut b = g_w;
    for _ in 0..48 {
        let a = 0.5 * b;
        let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
        for k in 0..4 {
            sum += GL8_W[k] * h * (f(c - h * GL8_X[k]) + f(c + h * GL8_X[k]));
        }
        b = a;
    }
    sum
}

/// (ū, <μ>, J) at wall shear rate g_w for radius r.
fn capillary(f: &Carreau, r: f64, g_w: f64) -> (f64, f64, f64) {
    let j = quad(
        &|g| f.shear_stress(g).powi(2) * g * f.d_shear_stress(g),
        g_w,
    );
    let m = quad(
        &|g| f.shear_stress(g) * f.viscosity(g) * f.d_shear_stress(g),
        g_w,
    );
    let tw = f.shear_stress(g_w);
    (r * j / tw.powi(3), 2.0 * m / (tw * tw), j)
}

/// Wall shear rate for mean velocity u (bisection in ln g_w; F increasing).
fn wall_rate(f: &Carreau, r: f64, u: f64) -> f64 {
    let g_n = 4.0 * u / r; // Newtonian wall rate; power law gives (3n+1)/(4n) ≥ 1 times it
    let (mut lo, mut hi) = ((0.5 * g_n).ln(), (50.0 * g_n).ln());
    while capillary(f, r, hi.exp()).0 < u {
        hi += 2.0;
    }
    for _ in 0..70 {
        let mid = 0.5 * (lo + hi);
        if capillary(f, r, mid.exp()).0 < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

#[derive(Debug)]
struct QuadratureAverageViscosity {
    r_m: f64,
}

impl Upscaling for QuadratureAverageViscosity {
    fn name(&self) -> &'static str {
        "average-viscosity-quadrature-test"
    }
    fn effective_viscosity(&self, f: &Carreau, s: &PoreState) -> EffectiveViscosity {
        let u = s.seepage_velocity_m_per_s;
        let (mu, g_w, dmu_du) = if u <= 0.0 || f.is_newtonian() {
            (f.mu_0_pa_s, 0.0, 0.0)
        } else {
            let g_w = wall_rate(f, self.r_m, u);
            let (_, mu, j) = capillary(f, self.r_m, g_w);
            let (tw, tpw) = (f.shear_stress(g_w), f.d_shear_stress(g_w));
            // docs/rheology.md §2.3: d ln ū/d ln g_w and d<μ>/dg_w.
            let dlnu = g_w * tpw * (g_w * tw * tw / j - 3.0 / tw);
            let dmu_dg = 2.0 * tpw / tw * (f.viscosity(g_w) - mu);
            (mu, g_w, dmu_dg * g_w / (dlnu * u))
        };
        EffectiveViscosity {
            mu_pa_s: mu,
            shear_rate_per_s: g_w,
            d_mu_d_velocity: dmu_du,
            d_mu_d_phase_fraction: 0.0,
            d_mu_d_kr: 0.0,
            d_mu_d_grad_p: 0.0,
        }
    }
}

#[test]
fn quadrature_oracle_reproduces_math_reference_table_3_6() {
    // Rows of docs/rheology.md §8.2 (R = 0.32 mm, variant A): (μ0, μ∞, λ, n, ū, g_w, <μ>),
    // 7 digits as printed.
    let rows = [
        (100.0, 0.0, 1.0, 0.5, 1e-3, 1.553925e+01, 4.222522e+01),
        (100.0, 0.0, 1.0, 0.5, 1e-2, 1.562386e+02, 1.514745e+01),
        (200.0, 5.0, 0.5, 0.4, 1e-3, 1.606491e+01, 1.037722e+02),
    ];
    for (mu0, mi, lam, n, u, g_ref, mu_ref) in rows {
        let f = Carreau::new(mu0, mi, lam, n).unwrap();
        let g = wall_rate(&f, 0.32e-3, u);
        let (_, mu, _) = capillary(&f, 0.32e-3, g);
        // Table values carry 7 significant digits: 1e-6 relative.
        assert!((g - g_ref).abs() <= 1e-6 * g_ref, "g_w {g} vs {g_ref}");
        assert!(
            (mu - mu_ref).abs() <= 1e-6 * mu_ref,
            "<mu> {mu} vs {mu_ref}"
        );
    }
}

/// The extreme shear-thinning fluid of docs/rheology.md §6.
fn extreme() -> Carreau {
    Carreau::new(1000.0, 1.0, 10.0, 0.05).unwrap()
}

#[test]
fn section_3_5_example_average_viscosity_is_not_single_valued() {
    let f = extreme();
    let r = 0.32e-3;
    // Ψ(g_w) = ū <μ> at g_w = 300 and 2000 (docs/rheology.md §6: Ψ falls in between).
    let psi = |g: f64| {
        let (u, mu, _) = capillary(&f, r, g);
        u * mu
    };
    assert!(
        psi(2000.0) < psi(300.0),
        "Ψ(300) = {}, Ψ(2000) = {}",
        psi(300.0),
        psi(2000.0)
    );
    let fl = law(f, QuadratureAverageViscosity { r_m: r });
    let e = fl
        .check_single_valued(0.92, 1.0, 2.1e-9, (1e5, 1e9))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mu0 = 1000") && e.contains("n = 0.05") && e.contains("seepage velocities"),
        "{e}"
    );
    eprintln!("check_single_valued: {e}");
}

#[test]
fn section_3_5_example_capillary_bundles_are_single_valued() {
    // The capillary-bundle closure reduces to the Carreau inverse, whose stress is strictly
    // increasing (docs/rheology.md §1), so the check must pass even for this fluid…
    for m in [
        CapillaryBundle::cannella(),
        CapillaryBundle::hirasaki_pope(),
    ] {
        let fl = law(extreme(), m);
        fl.check_single_valued(0.92, 1.0, 2.1e-9, (1e-2, 1e12))
            .unwrap();
        fl.check_single_valued(0.01, 1e-3, 1e-12, (1.0, 1e12))
            .unwrap();
        // …and the closure converges there, over the whole range.
        for g in [1e2, 1e5, 1e7, 1e8, 1e9, 1e11] {
            let o = fl
                .closure(&input(1.0, 0.92, 2.1e-9, g), &ClosureParams::default())
                .unwrap();
            let q_ref = bundle_flux_by_inversion(m.c, &extreme(), &input(1.0, 0.92, 2.1e-9, g));
            assert!((o.darcy_flux_m_per_s - q_ref).abs() <= 2e-12 * q_ref);
        }
    }
    // The paper's cement is single-valued with the quadrature average-viscosity model too.
    let fl = law(cement(), QuadratureAverageViscosity { r_m: 0.32e-3 });
    fl.check_single_valued(0.92, 1.0, 2.1e-9, (1e4, 1e8))
        .unwrap();
}

#[test]
fn check_single_valued_rejects_bad_range() {
    let fl = law(cement(), CapillaryBundle::cannella());
    for r in [(0.0, 1.0), (2.0, 1.0), (1.0, f64::INFINITY)] {
        let e = fl.check_single_valued(0.5, 0.5, 1e-9, r).unwrap_err();
        assert!(e.to_string().contains("grad-p-range"), "{e}");
    }
}

#[test]
fn guess_changes_iterations_not_result() {
    let fl = law(cement(), CapillaryBundle::cannella());
    let p = ClosureParams::default();
    for g in [1e3, 1e6, 1e9] {
        let inp = input(0.6, 0.5, 2.1e-9, g);
        let cold = fl.closure(&inp, &p).unwrap();
        // A guess 1 % off (a previous Newton iterate) and absurd guesses.
        for guess in [1.01 * cold.darcy_flux_m_per_s, 1e-30, 1e30, -1.0, f64::NAN] {
            let warm = fl.closure_with_guess(&inp, &p, guess).unwrap();
            // Both solve to 1e-13 relative residual with log slope ≥ n = 0.3: ≤ 1e-12 apart.
            let q = cold.darcy_flux_m_per_s;
            assert!(
                (warm.darcy_flux_m_per_s - q).abs() <= 1e-12 * q,
                "guess {guess}"
            );
        }
        let warm = fl
            .closure_with_guess(&inp, &p, 1.01 * cold.darcy_flux_m_per_s)
            .unwrap();
        // From 1 % off, log-space Newton (quadratic, O(1) slope) evaluates at errors ≈ 1e-2,
        // 1e-4, 1e-8 and ≈ 1e-16; the fourth evaluation confirms convergence: ≤ 4.
        assert!(
            warm.iterations <= 4,
            "{} iterations from a 1 % guess",
            warm.iterations
        );
    }
}

#[test]
fn closure_on_non_monotone_model_returns_a_root_or_a_named_error() {
    // docs/rheology.md §6 fluid with the quadrature average-viscosity model: across the gradients where
    // |q| μ_eff is not monotone the closure must either find a root on an increasing branch
    // (equation satisfied, finite derivatives) or fail with Error::Numerical — never NaN/panic.
    let fl = law(extreme(), QuadratureAverageViscosity { r_m: 0.32e-3 });
    let (mut roots, mut errors) = (0, 0);
    for g in [1e6, 3e6, 1e7, 3e7, 1e8] {
        let inp = input(1.0, 0.92, 2.1e-9, g);
        match fl.closure(&inp, &ClosureParams::default()) {
            Ok(o) => {
                let target = 2.1e-9 * g;
                assert!((o.darcy_flux_m_per_s * o.mu_pa_s - target).abs() <= 1e-12 * target);
                assert!(o.d_mu_d_grad_p.is_finite() && o.d_mu_d_kr.is_finite());
                roots += 1;
            }
            Err(e) => {
                assert_eq!(e.exit_code(), 1, "{e}");
                assert!(e.to_string().contains("flux closure"), "{e}");
                errors += 1;
            }
        }
    }
    eprintln!("non-monotone example: {roots} roots, {errors} errors");
}

/// The tabulated average viscosity with its log-space evaluation hidden: the closure then
/// takes the safeguarded iteration on the same viscosity function.
#[derive(Debug)]
struct WithoutLogSpace(vertebrox::physics::average_viscosity::AverageViscosityTable);

impl Upscaling for WithoutLogSpace {
    fn name(&self) -> &'static str {
        "average-viscosity (safeguarded closure only)"
    }
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        self.0.effective_viscosity(fluid, state)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The log-space Newton of the tabulated average viscosity (variants A and B) returns the
    /// root of the safeguarded iteration on the same table. Both stop at
    /// |q μ/(k_r K |∇p|) − 1| ≤ 1e-13 (the safeguarded one also when its bracket has shrunk to
    /// 4ε |ln q|, a root within about 2e-14), and near the root Δ ln q = Δ ln(q μ) / (1 + s) with
    /// s = d ln μ/d ln w the table's slope at the root, so the fluxes agree to
    /// (2e-13 + rounding)/(1 + s). 1 + s is not bounded below by the cement's n = 0.3: the
    /// average viscosity of variant A falls faster than the power law, down to 1 + s = 0.226 at
    /// w ≈ 0.69 m/s (scanned on this table), which is why the bound is taken at the root. The
    /// viscosity and the shear rate are the table's at those fluxes (the log-space path takes
    /// them from its last evaluation, the safeguarded one from `effective_viscosity`), so they
    /// agree like the fluxes, times d ln/d ln w of order 1 (1e-10).
    ///
    /// The derivatives are compared as logarithmic derivatives L (d ln μ/d ln G, d ln μ/d ln k_r,
    /// d ln μ/d ln n^β), each ±s/(1 + s), so |ΔL| ≤ |Δs|/(1 + s)². Δs has two parts: the change
    /// of s between the two roots, |s'| |Δ ln q| (s' = d s/d ln w, differenced on the table),
    /// and the rounding of the table's Hermite slope, a four-term sum of terms up to
    /// 1.5 · ln μ_0 ≈ 11.4 divided by the node spacing h = ln 10 / 64, so at most
    /// 4 u · 2 · 11.4 / h ≈ 2.8e-13 (u = 2^-53) in each of the two evaluations. A relative
    /// comparison would fail on the Newtonian plateau, where the derivatives are ~1e-5. From a
    /// guess of 0.5–2 times the root (as a caller of `closure_with_guess` holding the previous
    /// iterate's flux would pass), the log-space iteration needs at most 6 steps.
    #[test]
    fn log_space_closure_equals_the_safeguarded_iteration(
        log_kr in -6.0f64..0.0, nb in 1e-3f64..1.0, log_k in -12.0f64..-8.0,
        log_w in -8.0f64..1.5, variant_b in any::<bool>(), guess_factor in 0.5f64..2.0,
    ) {
        use vertebrox::physics::average_viscosity::{AverageViscosity, AverageViscosityTable, Variant};
        let f = cement();
        let variant = if variant_b { Variant::B } else { Variant::A };
        let table = || AverageViscosityTable::new(AverageViscosity::new(0.32e-3, variant).unwrap(), &f).unwrap();
        let fast = law(f, table());
        let safe = law(f, WithoutLogSpace(table()));
        // The gradient whose root lies at the seepage velocity w (inside the table, which
        // spans 5.8e-9 … 58 m/s for this cement): |∇p| = w n^β μ(w) / (k_r K).
        let (k_r, k) = (10f64.powf(log_kr), 10f64.powf(log_k));
        let w = 10f64.powf(log_w);
        let mu_w = table().effective_viscosity(&f, &PoreState {
            seepage_velocity_m_per_s: w, phase_fraction: nb, k_r, permeability_m2: k, grad_p_pa_per_m: 1.0,
        }).mu_pa_s;
        let inp = input(k_r, nb, k, w * nb * mu_w / (k_r * k));
        let p = ClosureParams::default();
        let a = safe.closure(&inp, &p).unwrap();
        let b = fast.closure_with_guess(&inp, &p, a.darcy_flux_m_per_s * guess_factor).unwrap();
        let c = fast.closure(&inp, &p).unwrap();
        // The table's slope s at the root and its rate of change s' on either side of it.
        let ln_w = (a.darcy_flux_m_per_s / nb).ln();
        let slope = |x: f64| table().ln_viscosity_at_ln_seepage(&f, x).map(|[_, s, _]| s);
        // The log-space evaluation applies at the root (inside the table), so `fast` took it.
        let s = slope(ln_w);
        prop_assert!(s.is_some(), "root w = {:e} m/s outside the table", ln_w.exp());
        let s = s.unwrap();
        let dx = 1e-4;
        let s_prime = ((slope(ln_w + dx).unwrap() - s) / dx).abs().max(((s - slope(ln_w - dx).unwrap()) / dx).abs());
        let u = 0.5 * f64::EPSILON;
        let slope_rounding = 4.0 * u * 2.0 * 1.5 * 1930f64.ln() / (std::f64::consts::LN_10 / 64.0);
        for out in [&b, &c] {
            let r = |x: f64, y: f64| (x - y).abs() / y.abs().max(f64::MIN_POSITIVE);
            let dlnq = r(out.darcy_flux_m_per_s, a.darcy_flux_m_per_s);
            prop_assert!(dlnq <= (2e-13 + 8.0 * u) / (1.0 + s),
                "flux {} vs {} (1 + s = {})", out.darcy_flux_m_per_s, a.darcy_flux_m_per_s, 1.0 + s);
            prop_assert!(r(out.mu_pa_s, a.mu_pa_s) < 1e-10);
            prop_assert!(r(out.shear_rate_per_s, a.shear_rate_per_s) < 1e-10,
                "shear rate {} vs {}", out.shear_rate_per_s, a.shear_rate_per_s);
            // Each closure's logarithmic derivative, with its own viscosity.
            let to_log = |d: f64, v: f64, mu: f64| d * v / mu;
            let tol = (s_prime * dlnq + 2.0 * slope_rounding) / (1.0 + s).powi(2);
            for (x, y, v) in [
                (out.d_mu_d_grad_p, a.d_mu_d_grad_p, inp.grad_p_pa_per_m),
                (out.d_mu_d_kr, a.d_mu_d_kr, inp.k_r),
                (out.d_mu_d_phase_fraction, a.d_mu_d_phase_fraction, nb),
            ] {
                let (lx, ly) = (to_log(x, v, out.mu_pa_s), to_log(y, v, a.mu_pa_s));
                prop_assert!((lx - ly).abs() <= tol, "{lx} vs {ly} (tolerance {tol:e})");
            }
        }
        prop_assert!(b.iterations <= 6, "{} log-space iterations from a guess within a factor 2", b.iterations);
    }
}
