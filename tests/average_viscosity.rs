//! Tests of the Eberhard average-viscosity upscaling (docs/rheology.md §4).

mod tube_flow_oracle;

use proptest::prelude::*;
use tube_flow_oracle as oracle;
use vertebrox::physics::average_viscosity::{AverageViscosity, AverageViscosityTable, Variant};
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::upscaling::{PoreState, Upscaling};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn state(u: f64, grad_p: f64) -> PoreState {
    PoreState {
        seepage_velocity_m_per_s: u,
        phase_fraction: 0.5,
        k_r: 0.3,
        permeability_m2: 2.1e-9,
        grad_p_pa_per_m: grad_p,
    }
}

fn model(variant: Variant) -> AverageViscosity {
    AverageViscosity::new(0.32e-3, variant).unwrap()
}

fn cement() -> Carreau {
    // Source paper Table 1 (docs/model.md §6).
    Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
}

fn oracle_fluid(f: &Carreau) -> oracle::Fluid {
    oracle::Fluid {
        mu0: f.mu_0_pa_s,
        mu_inf: f.mu_inf_pa_s,
        lam: f.lambda_s,
        n: f.n,
    }
}

/// docs/rheology.md §8.2, R = 0.32 mm: (mu0, mu_inf, lam, n, ū, g_w, tau_w, <mu>, mu_app, <mu>_B);
/// NaN where the table has "–".
const TABLE_3_6: [[f64; 10]; 7] = [
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1e-5,
        1.251620e-01,
        1.246765e+01,
        9.980595e+01,
        9.974122e+01,
        f64::NAN,
    ],
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1e-4,
        1.357023e+00,
        1.045201e+02,
        8.775985e+01,
        8.361609e+01,
        8.69075e+01,
    ],
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1e-3,
        1.553925e+01,
        3.937915e+02,
        4.222522e+01,
        3.150332e+01,
        3.70140e+01,
    ],
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1e-2,
        1.562386e+02,
        1.249941e+03,
        1.514745e+01,
        9.999532e+00,
        1.23735e+01,
    ],
    [
        200.0,
        5.0,
        0.5,
        0.4,
        1e-4,
        1.293315e+00,
        2.335685e+02,
        1.901995e+02,
        1.868548e+02,
        1.89886e+02,
    ],
    [
        200.0,
        5.0,
        0.5,
        0.4,
        1e-3,
        1.606491e+01,
        9.736301e+02,
        1.037722e+02,
        7.789041e+01,
        9.08751e+01,
    ],
    [
        200.0,
        5.0,
        0.5,
        0.4,
        1e-2,
        1.526487e+02,
        2.971795e+03,
        3.658501e+01,
        2.377436e+01,
        2.97664e+01,
    ],
];

#[test]
fn reproduces_table_3_6() {
    // The table gives 7 significant digits (6 for <mu>_B): rounding up to 5e-7 (5e-6)
    // relative, so 1e-6 (1e-5 for <mu>_B) is the honest bound for this table. Full accuracy
    // is checked against the independent oracle below.
    let r = 0.32e-3;
    for row in TABLE_3_6 {
        let [mu0, mu_inf, lam, n, u, g_w, tau_w, mu_a, mu_app, mu_b] = row;
        let f = Carreau::new(mu0, mu_inf, lam, n).unwrap();
        let a = model(Variant::A).effective_viscosity(&f, &state(u, 0.0));
        assert!(
            rel(a.shear_rate_per_s, g_w) < 1e-6,
            "{row:?}: g_w {}",
            a.shear_rate_per_s
        );
        let tau = f.shear_stress(a.shear_rate_per_s);
        assert!(rel(tau, tau_w) < 1e-6, "{row:?}: tau_w {tau}");
        assert!(rel(a.mu_pa_s, mu_a) < 1e-6, "{row:?}: <mu> {}", a.mu_pa_s);
        // μ_app = τ_w R/(4ū) (docs/rheology.md §2).
        assert!(rel(tau * r / (4.0 * u), mu_app) < 1e-6, "{row:?}: mu_app");
        if mu_b.is_finite() {
            let b = model(Variant::B).effective_viscosity(&f, &state(u, 0.0));
            assert!(rel(b.mu_pa_s, mu_b) < 1e-5, "{row:?}: <mu>_B {}", b.mu_pa_s);
        }
    }
}

#[test]
fn table_3_6_rows_against_independent_oracle_to_1e10() {
    // The oracle solves for g_w by bisection on its own composite-GL ū(g_w) (and τR/(4⟨μ⟩)
    // for variant B); both accurate to ~1e-14, so 1e-10 is a bound with margin that a
    // formula or convergence bug would break.
    let r = 0.32e-3;
    for row in TABLE_3_6 {
        let [mu0, mu_inf, lam, n, u, ..] = row;
        let f = Carreau::new(mu0, mu_inf, lam, n).unwrap();
        let of = oracle_fluid(&f);
        let g_a = oracle::wall_rate_variant_a(&of, r, u);
        let a = model(Variant::A).effective_viscosity(&f, &state(u, 0.0));
        assert!(rel(a.shear_rate_per_s, g_a) < 1e-10, "{row:?}");
        assert!(
            rel(a.mu_pa_s, oracle::area_mean_viscosity(&of, g_a)) < 1e-10,
            "{row:?}"
        );
        let g_b = oracle::wall_rate_variant_b(&of, r, u);
        let b = model(Variant::B).effective_viscosity(&f, &state(u, 0.0));
        assert!(rel(b.shear_rate_per_s, g_b) < 1e-10, "{row:?}");
        assert!(
            rel(b.mu_pa_s, oracle::area_mean_viscosity(&of, g_b)) < 1e-10,
            "{row:?}"
        );
        // Variant C at the gradient whose wall stress is the oracle's A wall stress:
        // τ_w = R|∇p|/2 ⇒ the same g_w and ⟨μ⟩ as variant A.
        let grad = 2.0 * of.tau(g_a) / r;
        let c = model(Variant::C).effective_viscosity(&f, &state(0.0, grad));
        assert!(rel(c.shear_rate_per_s, g_a) < 1e-10, "{row:?}");
        assert!(rel(c.mu_pa_s, a.mu_pa_s) < 1e-10, "{row:?}");
    }
}

#[test]
fn cement_at_seepage_velocity_3e_2() {
    // docs/model.md §3 claim: variant A, R = 0.32 mm, |w| = 3e-2 m/s gives about 115 Pa s.
    // Checked against the oracle to 1e-10 and against the claim's "about" (3 digits, 1 %).
    let f = cement();
    let a = model(Variant::A).effective_viscosity(&f, &state(3e-2, 0.0));
    let of = oracle_fluid(&f);
    let g = oracle::wall_rate_variant_a(&of, 0.32e-3, 3e-2);
    assert!(rel(a.mu_pa_s, oracle::area_mean_viscosity(&of, g)) < 1e-10);
    assert!(
        rel(a.mu_pa_s, 115.0) < 0.01,
        "variant A: {} Pa s",
        a.mu_pa_s
    );
    let b = model(Variant::B).effective_viscosity(&f, &state(3e-2, 0.0));
    println!(
        "cement, R = 0.32 mm, |w| = 3e-2 m/s: A <mu> = {:.6} Pa s (g_w = {:.6} 1/s), B <mu> = {:.6} Pa s",
        a.mu_pa_s, a.shear_rate_per_s, b.mu_pa_s
    );
}

#[test]
fn newtonian_fluid_is_exact_with_zero_derivatives() {
    for f in [
        Carreau::newtonian(1.8e-5).unwrap(),
        Carreau::new(3.0, 3.0, 1.0, 0.5).unwrap(),
        Carreau::new(3.0, 1.0, 1.0, 1.0).unwrap(),
        Carreau::new(3.0, 1.0, 0.0, 0.3).unwrap(),
    ] {
        for v in [Variant::A, Variant::B, Variant::C] {
            for (u, gp) in [(0.0, 0.0), (1e-3, 1e5), (10.0, 1e9)] {
                let e = model(v).effective_viscosity(&f, &state(u, gp));
                assert_eq!(e.mu_pa_s, f.mu_0_pa_s);
                assert_eq!(
                    (
                        e.d_mu_d_velocity,
                        e.d_mu_d_grad_p,
                        e.d_mu_d_kr,
                        e.d_mu_d_phase_fraction
                    ),
                    (0.0, 0.0, 0.0, 0.0)
                );
            }
        }
    }
}

#[test]
fn degenerate_states_stay_finite() {
    // |w| = 0, |∇p| = 0, tiny and huge values, and a NaN input: finite viscosity in [μ_∞, μ_0].
    let f = cement();
    for v in [Variant::A, Variant::B, Variant::C] {
        for (u, gp) in [
            (0.0, 0.0),
            (1e-300, 1e-300),
            (1e-16, 1e-10),
            (1e6, 1e15),
            (f64::NAN, f64::NAN),
            (f64::INFINITY, f64::INFINITY),
        ] {
            let e = model(v).effective_viscosity(&f, &state(u, gp));
            assert!(
                e.mu_pa_s.is_finite()
                    && e.d_mu_d_velocity.is_finite()
                    && e.d_mu_d_grad_p.is_finite(),
                "{v:?} {u} {gp}: {e:?}"
            );
            assert!(
                e.mu_pa_s >= f.mu_inf_pa_s && e.mu_pa_s <= f.mu_0_pa_s,
                "{v:?} {u}: {e:?}"
            );
        }
        // At zero velocity / gradient the plateau value.
        assert_eq!(
            model(v).effective_viscosity(&f, &state(0.0, 0.0)).mu_pa_s,
            f.mu_0_pa_s
        );
    }
}

#[test]
fn derivatives_match_central_differences() {
    // Plateau (|w| = 1e-7 m/s, λg_w ~ 2e-3, quadrature branch), transition (|w| = 1e-4) and
    // power-law range (|w| = 3e-2 and 1). Relative step 1e-5: truncation ~1e-10, rounding
    // ~1e-11 relative to μ; bound 1e-7 of the scale μ/|w| (the derivative is O(μ/|w|)).
    for f in [cement(), Carreau::new(100.0, 0.0, 1.0, 0.5).unwrap()] {
        for v in [Variant::A, Variant::B] {
            let m = model(v);
            for u in [1e-7, 1e-4, 3e-2, 1.0] {
                let h = 1e-5 * u;
                let fd = (m.effective_viscosity(&f, &state(u + h, 0.0)).mu_pa_s
                    - m.effective_viscosity(&f, &state(u - h, 0.0)).mu_pa_s)
                    / (2.0 * h);
                let e = m.effective_viscosity(&f, &state(u, 0.0));
                assert!(
                    (fd - e.d_mu_d_velocity).abs() < 1e-7 * e.mu_pa_s / u,
                    "{v:?} u={u}: {fd} vs {}",
                    e.d_mu_d_velocity
                );
                assert!(e.d_mu_d_velocity <= 0.0);
                assert_eq!(e.d_mu_d_grad_p, 0.0);
            }
        }
        let m = model(Variant::C);
        for gp in [1e2, 1e5, 1e7, 1e9] {
            let h = 1e-5 * gp;
            let fd = (m.effective_viscosity(&f, &state(0.0, gp + h)).mu_pa_s
                - m.effective_viscosity(&f, &state(0.0, gp - h)).mu_pa_s)
                / (2.0 * h);
            let e = m.effective_viscosity(&f, &state(0.0, gp));
            assert!(
                (fd - e.d_mu_d_grad_p).abs() < 1e-7 * e.mu_pa_s / gp,
                "C gp={gp}: {fd} vs {}",
                e.d_mu_d_grad_p
            );
            assert_eq!(e.d_mu_d_velocity, 0.0);
        }
    }
}

#[test]
fn name_and_validation() {
    assert_eq!(model(Variant::A).name(), "average-viscosity");
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = AverageViscosity::new(bad, Variant::A)
            .unwrap_err()
            .to_string();
        assert!(e.contains("r-char"), "{e}");
    }
    assert_eq!(Variant::default(), Variant::A);
    // serde spelling used in scenario files.
    assert_eq!(serde_json::to_string(&Variant::B).unwrap(), "\"b\"");
}

#[test]
fn area_average_exceeds_apparent_viscosity_and_b_lies_between() {
    // docs/rheology.md §8.2 note: ⟨μ⟩ > μ_app for a shear-thinning fluid (area weighting favours the core).
    // Variant B solves τ_w = 4⟨μ⟩ū/R; on the docs/rheology.md §8.2 rows its ⟨μ⟩_B lies between μ_app and ⟨μ⟩_A.
    let f = cement();
    let r = 0.32e-3;
    for u in [1e-5, 1e-3, 3e-2, 1.0] {
        let a = model(Variant::A).effective_viscosity(&f, &state(u, 0.0));
        let b = model(Variant::B).effective_viscosity(&f, &state(u, 0.0));
        let mu_app = f.shear_stress(a.shear_rate_per_s) * r / (4.0 * u);
        assert!(
            a.mu_pa_s > mu_app && b.mu_pa_s < a.mu_pa_s && b.mu_pa_s > mu_app,
            "u={u}"
        );
    }
}

#[test]
fn flux_closure_map_is_monotone_for_the_cement() {
    // docs/rheology.md §6: the closure solves Ψ = ū·⟨μ⟩(ū) = k_r K|∇p|/n^β, which has a unique
    // solution only if Ψ increases with ū. Sampled on 20 points per decade over ū = 1e-8 … 10 m/s
    // for the cement (R = 0.32 mm), variants A and B: strictly increasing.
    let f = cement();
    for v in [Variant::A, Variant::B] {
        let m = model(v);
        let mut prev = 0.0;
        for k in 0..=180 {
            let u = 10f64.powf(-8.0 + k as f64 / 20.0);
            let psi = u * m.effective_viscosity(&f, &state(u, 0.0)).mu_pa_s;
            assert!(psi > prev, "{v:?}: Psi not increasing at u = {u}");
            prev = psi;
        }
    }
}

#[test]
fn flux_closure_map_is_not_monotone_for_extreme_thinning() {
    // docs/rheology.md §6 caveat: μ0 = 1000, μ∞ = 1, λ = 10, n = 0.05 makes Ψ fall between
    // g_w ≈ 300 and 2000 (variant A). Reproduced: Ψ at g_w = 2000 is below Ψ at g_w = 300.
    let f = Carreau::new(1000.0, 1.0, 10.0, 0.05).unwrap();
    let r = 0.32e-3;
    let psi = |g: f64| {
        let u = vertebrox::physics::tube_flow::mean_velocity_from_wall_shear_rate(&f, r, g);
        u * vertebrox::physics::tube_flow::area_mean_viscosity(&f, g)
    };
    assert!(
        psi(2000.0) < psi(300.0),
        "{} vs {}",
        psi(2000.0),
        psi(300.0)
    );
    // …while ū itself stays increasing in g_w (F strictly increasing, docs/rheology.md §4.4).
    let u = |g: f64| vertebrox::physics::tube_flow::mean_velocity_from_wall_shear_rate(&f, r, g);
    assert!(u(2000.0) > u(300.0));
}

fn table_fluids() -> [Carreau; 3] {
    [
        cement(),
        Carreau::new(100.0, 0.0, 1.0, 0.5).unwrap(),
        Carreau::new(200.0, 5.0, 0.5, 0.4).unwrap(),
    ]
}

#[test]
fn table_error_is_bounded_by_its_midpoint_estimate() {
    // Cubic Hermite remainder ∝ s²(1−s)² peaks at the interval midpoint, so a dense check
    // (9 interior points per interval over the whole table) must stay within the measured
    // midpoint maximum (factor 1.5 for the variation of f⁗ across an interval), and that
    // maximum must be small: h = ln10/64, h⁴/384 ≈ 7e-8 times |f⁗| of ln μ(ln x) ≲ 0.1 here,
    // so 1e-8 is the bound asserted. The wall shear rate is interpolated the same way.
    for f in table_fluids() {
        for v in [Variant::A, Variant::B, Variant::C] {
            let m = model(v);
            let t = AverageViscosityTable::new(m, &f).unwrap();
            let mid = t.max_midpoint_relative_error();
            println!(
                "{v:?} {f:?}: {} nodes, max midpoint error {mid:.2e}",
                t.len()
            );
            assert!(mid < 1e-8, "{v:?} {f:?}: {mid}");
            let r = 0.32e-3;
            let lam = f.lambda_s;
            let (lo, hi) = match v {
                Variant::C => (
                    2.0 * f.shear_stress(1e-4 / lam) / r,
                    2.0 * f.shear_stress(1e6 / lam) / r,
                ),
                _ => (1e-4 * r / (4.0 * lam), 1e6 * r / (4.0 * lam)),
            };
            let (mut worst, mut worst_g) = (0.0f64, 0.0f64);
            let steps = (t.len() - 1) * 10;
            for k in 1..steps {
                let x = lo * (hi / lo).powf(k as f64 / steps as f64);
                let st = state(x, x);
                let a = t.effective_viscosity(&f, &st);
                let b = m.effective_viscosity(&f, &st);
                worst = worst.max(rel(a.mu_pa_s, b.mu_pa_s));
                worst_g = worst_g.max(rel(a.shear_rate_per_s, b.shear_rate_per_s));
            }
            assert!(
                worst <= 1.5 * mid + 1e-14,
                "{v:?}: dense {worst} vs midpoint {mid}"
            );
            assert!(worst_g < 1e-7, "{v:?}: shear rate {worst_g}");
        }
    }
}

#[test]
fn table_derivative_is_that_of_the_interpolant() {
    // The returned derivative is the interpolant's own, so a central difference of the table
    // (step 1e-6 relative, inside one interval) agrees to ~1e-8 of μ/x; it also agrees with
    // the exact model's derivative to the interpolation accuracy of the slope (~1e-5 of μ/x).
    for f in table_fluids() {
        for v in [Variant::A, Variant::B, Variant::C] {
            let m = model(v);
            let t = AverageViscosityTable::new(m, &f).unwrap();
            for x in [3e-6, 1e-4, 3e-2, 1.0, 1e3, 1e6] {
                let x = if v == Variant::C { x * 1e5 } else { x };
                let e = t.effective_viscosity(&f, &state(x, x));
                let (d, d_exact) = match v {
                    Variant::C => (
                        e.d_mu_d_grad_p,
                        m.effective_viscosity(&f, &state(x, x)).d_mu_d_grad_p,
                    ),
                    _ => (
                        e.d_mu_d_velocity,
                        m.effective_viscosity(&f, &state(x, x)).d_mu_d_velocity,
                    ),
                };
                let h = 1e-6 * x;
                let fd = (t.effective_viscosity(&f, &state(x + h, x + h)).mu_pa_s
                    - t.effective_viscosity(&f, &state(x - h, x - h)).mu_pa_s)
                    / (2.0 * h);
                let scale = e.mu_pa_s / x;
                assert!((fd - d).abs() < 1e-8 * scale, "{v:?} x={x}: {fd} vs {d}");
                assert!(
                    (d - d_exact).abs() < 1e-5 * scale,
                    "{v:?} x={x}: {d} vs exact {d_exact}"
                );
            }
        }
    }
}

#[test]
fn table_falls_back_to_the_exact_model() {
    // Outside the tabulated range, for another fluid and for a Newtonian fluid the table
    // returns exactly what the model returns.
    let f = cement();
    let m = model(Variant::A);
    let t = AverageViscosityTable::new(m, &f).unwrap();
    let other = Carreau::new(1930.0, 1.93, 1.38, 0.31).unwrap();
    for u in [0.0, 1e-12, 1e3, f64::NAN] {
        let st = state(u, 0.0);
        assert_eq!(
            format!("{:?}", t.effective_viscosity(&f, &st)),
            format!("{:?}", m.effective_viscosity(&f, &st))
        );
    }
    let st = state(1e-2, 0.0);
    assert_eq!(
        t.effective_viscosity(&other, &st),
        m.effective_viscosity(&other, &st)
    );
    let newt = Carreau::newtonian(1.8e-5).unwrap();
    let tn = AverageViscosityTable::new(m, &newt).unwrap();
    assert!(tn.is_empty());
    assert_eq!(tn.effective_viscosity(&newt, &st).mu_pa_s, 1.8e-5);
    assert_eq!(t.name(), "average-viscosity");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn prop_bounds_and_monotone_in_velocity(
        mu0 in 1e-2f64..1e4, ratio in 0.0f64..1.0, lam in 1e-3f64..1e2,
        n in 0.05f64..1.0, lu in -8.0f64..1.0, variant in 0usize..3,
    ) {
        let f = Carreau::new(mu0, ratio * mu0, lam, n).unwrap();
        let v = [Variant::A, Variant::B, Variant::C][variant];
        let m = model(v);
        let u = 10f64.powf(lu);
        // For C drive with a gradient spanning the same range of wall stresses.
        let gp = u * 1e6;
        let e1 = m.effective_viscosity(&f, &state(u, gp));
        let e2 = m.effective_viscosity(&f, &state(2.0 * u, 2.0 * gp));
        let tol = 1e-13 * mu0;
        prop_assert!(e1.mu_pa_s <= mu0 + tol && e1.mu_pa_s >= ratio * mu0 - tol);
        // Non-increasing in the velocity (gradient for C): shear thinning.
        prop_assert!(e2.mu_pa_s <= e1.mu_pa_s + tol, "{:?} {} {}", v, e1.mu_pa_s, e2.mu_pa_s);
        prop_assert!(e1.d_mu_d_velocity <= 0.0 && e1.d_mu_d_grad_p <= 0.0);
        prop_assert!(e1.d_mu_d_velocity.is_finite() && e1.d_mu_d_grad_p.is_finite());
    }

    #[test]
    fn prop_continuity_as_n_to_one(mu0 in 1.0f64..1e3, lu in -6.0f64..0.0) {
        // n = 1 − ε: ⟨μ⟩ deviates from μ_0 by O(ε ln(1+λ²g²)), so it shrinks with ε.
        let u = 10f64.powf(lu);
        let mut prev = f64::INFINITY;
        for eps in [1e-3, 1e-6, 1e-9] {
            let f = Carreau::new(mu0, 0.0, 1.0, 1.0 - eps).unwrap();
            let e = model(Variant::A).effective_viscosity(&f, &state(u, 0.0));
            let dev = rel(e.mu_pa_s, mu0);
            prop_assert!(dev <= prev && dev < 50.0 * eps, "eps {} dev {}", eps, dev);
            prev = dev;
        }
    }

    #[test]
    fn prop_exact_newtonian_for_equal_viscosities(mu in 1e-5f64..1e4, lam in 0.0f64..10.0, n in 0.05f64..1.0, lu in -8.0f64..2.0) {
        let f = Carreau::new(mu, mu, lam, n).unwrap();
        for v in [Variant::A, Variant::B, Variant::C] {
            let e = model(v).effective_viscosity(&f, &state(10f64.powf(lu), 1e5));
            prop_assert_eq!(e.mu_pa_s, mu);
            prop_assert_eq!(e.d_mu_d_velocity, 0.0);
            prop_assert_eq!(e.d_mu_d_grad_p, 0.0);
        }
    }

    #[test]
    fn prop_lambda_to_zero_limit(mu0 in 1.0f64..1e3, n in 0.05f64..1.0, lu in -6.0f64..0.0) {
        // λ → 0 with ū fixed (λ·4ū/R ≤ 1.25e-3, plateau): ⟨μ⟩ → μ_0 with leading deviation
        // (|m|/2)(λg_w)² (plateau expansion μ = μ_0(1 + m(λg)²), area average of (r/R)² = 1/2,
        // m = (n−1)/2), so the deviation shrinks 100× per decade of λ and stays below that bound.
        let u = 10f64.powf(lu);
        let mut prev = f64::INFINITY;
        for lam in [1e-7, 1e-8, 1e-9] {
            let f = Carreau::new(mu0, 0.0, lam, n).unwrap();
            for v in [Variant::A, Variant::B] {
                let e = model(v).effective_viscosity(&f, &state(u, 0.0));
                let x = (lam * e.shear_rate_per_s).powi(2);
                let dev = rel(e.mu_pa_s, mu0);
                prop_assert!(dev <= 0.5 * (1.0 - n) / 2.0 * x * (1.0 + 1e-6) + 1e-15, "lam {} dev {} x {}", lam, dev, x);
                prop_assert!(dev <= prev * 0.02 + 1e-15);
                if v == Variant::B { prev = dev; }
            }
        }
    }
}

/// Timing of one `effective_viscosity` call (not a correctness test; run with
/// `cargo test --release --test average_viscosity -- --ignored --nocapture timing`).
#[test]
#[ignore = "timing measurement, run on demand in release mode"]
fn timing_ns_per_call() {
    let f = cement();
    for v in [Variant::A, Variant::B, Variant::C] {
        let m = model(v);
        let n = 200_000;
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            // Seepage velocities 1e-6 … 1e-1 m/s (gradients 1e2 … 1e7 Pa/m for C).
            let x = 10f64.powf(-6.0 + 5.0 * (i % 1000) as f64 / 1000.0);
            acc += m.effective_viscosity(&f, &state(x, x * 1e8)).mu_pa_s;
        }
        let ns = t.elapsed().as_nanos() as f64 / n as f64;
        println!("variant {v:?}: {ns:.0} ns/call (checksum {acc:.6e})");
        let t = std::time::Instant::now();
        let table = AverageViscosityTable::new(m, &f).unwrap();
        let build = t.elapsed().as_secs_f64() * 1e3;
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            let x = 10f64.powf(-6.0 + 5.0 * (i % 1000) as f64 / 1000.0);
            acc += table.effective_viscosity(&f, &state(x, x * 1e8)).mu_pa_s;
        }
        let ns = t.elapsed().as_nanos() as f64 / n as f64;
        println!("  table: {ns:.0} ns/call, built in {build:.2} ms (checksum {acc:.6e})");
    }
}
