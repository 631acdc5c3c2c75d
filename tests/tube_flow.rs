//! Tests of the Carreau pipe/slit relations (docs/rheology.md §2, §3).

mod tube_flow_oracle;

use proptest::prelude::*;
use std::f64::consts::PI;
use tube_flow_oracle as oracle;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::tube_flow::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn oracle_fluid(f: &Carreau) -> oracle::Fluid {
    oracle::Fluid {
        mu0: f.mu_0_pa_s,
        mu_inf: f.mu_inf_pa_s,
        lam: f.lambda_s,
        n: f.n,
    }
}

fn cement() -> Carreau {
    // Source paper Table 1 (docs/model.md §6).
    Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
}

/// docs/rheology.md §8.1 table: (mu0, mu_inf, lam, n, R = B, G, g_w, Q_pipe, q_slit).
const TABLE_2_4: [[f64; 9]; 4] = [
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1e-3,
        1e6,
        2.501996013e+01,
        1.575743282e-08,
        1.256826043e-05,
    ],
    [
        100.0,
        0.0,
        1.0,
        0.5,
        1.35e-3,
        1e7,
        4.556250110e+03,
        7.043504088e-06,
        4.151884536e-03,
    ],
    [
        100.0,
        1.0,
        0.3,
        0.3,
        1e-3,
        1e6,
        1.311178002e+01,
        7.631029551e-09,
        6.099518734e-06,
    ],
    [
        50.0,
        2.0,
        2.0,
        1.0 / 3.0,
        1e-3,
        1e6,
        1.667783206e+02,
        1.206546778e-07,
        9.920513387e-05,
    ],
];

#[test]
fn reproduces_table_2_4_pipe_and_slit() {
    // The table has 10 significant digits (rounding ≤ 5e-10 relative); 1e-8 leaves a
    // margin of 20 over that rounding.
    for row in TABLE_2_4 {
        let [mu0, mu_inf, lam, n, r, grad, g_w, q_pipe, q_slit] = row;
        let f = Carreau::new(mu0, mu_inf, lam, n).unwrap();
        // Length 1 m, so Δp [Pa] = G [Pa/m].
        let pipe = Pipe::new(r, 1.0).unwrap();
        let flow = pipe.flow_from_pressure_drop(&f, grad).unwrap();
        assert!(
            rel(flow.wall_shear_rate_per_s, g_w) < 1e-8,
            "{row:?} g_w {}",
            flow.wall_shear_rate_per_s
        );
        assert!(
            rel(flow.flow_rate_m3_per_s, q_pipe) < 1e-8,
            "{row:?} Q {}",
            flow.flow_rate_m3_per_s
        );
        // The table's q_slit column was computed with the pipe's wall stress τ_w = BG/2, not
        // with the slit's τ_w = BG of docs/rheology.md §3.3 (whose Newtonian check q = 2B³G/(3μ_0) holds only
        // for τ_w = BG; the force balance 2τ_w = 2BG per unit width and length says the same).
        // So the column equals the slit flow at half the gradient, G/2; reproduced here at
        // G/2 to 1e-8. At G the slit flow is 2.4–6.5× larger (independent oracle agrees).
        let slit = Slit::new(r, 1.0).unwrap();
        let q = slit.flow_rate_per_width(&f, 0.5 * grad).unwrap();
        assert!(rel(q, q_slit) < 1e-8, "{row:?} q {q}");
        // The inverse problem returns the pressure drop the row started from.
        let dp = pipe.pressure_drop(&f, q_pipe).unwrap();
        assert!(rel(dp, grad) < 1e-8, "{row:?} dp {dp}");
    }
}

#[test]
fn table_2_4_rows_against_independent_oracle_to_1e10() {
    // Oracle: composite 20-point GL in g and ln g with bisection inverses (tests/tube_flow_oracle),
    // accurate to ~1e-14; 1e-10 leaves room for the oracle's own rounding over many panels.
    for row in TABLE_2_4 {
        let [mu0, mu_inf, lam, n, r, grad, ..] = row;
        let f = Carreau::new(mu0, mu_inf, lam, n).unwrap();
        let of = oracle_fluid(&f);
        let (g_o, q_o) = oracle::pipe_flow_rate(&of, r, grad);
        let flow = Pipe::new(r, 1.0)
            .unwrap()
            .flow_from_pressure_drop(&f, grad)
            .unwrap();
        assert!(rel(flow.wall_shear_rate_per_s, g_o) < 1e-12);
        assert!(
            rel(flow.flow_rate_m3_per_s, q_o) < 1e-10,
            "{} vs {q_o}",
            flow.flow_rate_m3_per_s
        );
        let q = Slit::new(r, 1.0)
            .unwrap()
            .flow_rate_per_width(&f, grad)
            .unwrap();
        assert!(rel(q, oracle::slit_flow_rate(&of, r, grad)) < 1e-10);
    }
}

#[test]
fn kernel_matches_oracle_across_both_branches() {
    // λg_w from 1e-7 (plateau series) through the switch at 1e-3 (quadrature branch) and at
    // 0.1 to 1e5 (closed form):
    // J-based mean velocity and ⟨μ⟩ against the independent oracle at 1e-12 (observed ≤ 1e-13: the oracle is good to ~1e-14, the closed form loses
    // ≈ 1e-16/(λg_w)² ≤ 1e-14 at the switch λg_w = 0.1).
    let fluids = [
        cement(),
        Carreau::new(100.0, 0.0, 1.0, 0.5).unwrap(),
        Carreau::new(50.0, 2.0, 2.0, 1.0 / 3.0).unwrap(),
        Carreau::new(10.0, 0.1, 0.5, 0.9).unwrap(),
        Carreau::new(10.0, 0.0, 0.5, 0.05).unwrap(),
    ];
    let r = 1e-3;
    for f in fluids {
        let of = oracle_fluid(&f);
        for lg in [
            1e-7, 1e-4, 9.99e-4, 1e-3, 0.05, 0.0999, 0.1, 0.1001, 0.7, 3.0, 1e2, 1e5,
        ] {
            let g = lg / f.lambda_s;
            let u = mean_velocity_from_wall_shear_rate(&f, r, g);
            let mu = area_mean_viscosity(&f, g);
            let u_o = oracle::mean_velocity(&of, r, g);
            let mu_o = oracle::area_mean_viscosity(&of, g);
            assert!(rel(u, u_o) < 1e-12, "{f:?} λg={lg}: ū {u} vs {u_o}");
            assert!(rel(mu, mu_o) < 1e-12, "{f:?} λg={lg}: <mu> {mu} vs {mu_o}");
            let k = TubeKernel::new(&f, g);
            assert!(rel(k.area_mean_viscosity_pa_s, mu) < 1e-14);
        }
    }
}

#[test]
fn newtonian_is_hagen_poiseuille_exactly() {
    // Q = πR⁴Δp/(8μL) (Hagen–Poiseuille) for every Newtonian representation of the law.
    let (r, l, mu, dp): (f64, f64, f64, f64) = (1.35e-3, 0.12, 2.5, 3.0e4);
    let exact = PI * r.powi(4) * dp / (8.0 * mu * l);
    let pipe = Pipe::new(r, l).unwrap();
    for f in [
        Carreau::newtonian(mu).unwrap(),
        Carreau::new(mu, 0.5, 1.0, 1.0).unwrap(),
        Carreau::new(mu, 0.5, 0.0, 0.4).unwrap(),
    ] {
        let q = pipe.flow_rate(&f, dp).unwrap();
        assert!(rel(q, exact) < 1e-15, "{f:?}: {q} vs {exact}");
        assert!(rel(pipe.pressure_drop(&f, exact).unwrap(), dp) < 1e-15);
        let slit = Slit::new(r, l)
            .unwrap()
            .flow_rate_per_width(&f, dp)
            .unwrap();
        // Newtonian slit: q = 2B³G/(3μ) (docs/rheology.md §3.3).
        assert!(rel(slit, 2.0 * r.powi(3) * dp / l / (3.0 * mu)) < 1e-15);
        assert_eq!(area_mean_viscosity(&f, 123.0), mu);
    }
}

#[test]
fn nearly_newtonian_tends_to_hagen_poiseuille() {
    // n = 1 − ε: Q differs from Hagen–Poiseuille by O(ε), so the ratio of the deviation to ε
    // stays bounded and the deviation itself shrinks linearly (continuity as n → 1).
    let (r, l, dp): (f64, f64, f64) = (1e-3, 0.1, 1e5);
    let pipe = Pipe::new(r, l).unwrap();
    let mut prev = f64::INFINITY;
    for eps in [1e-2, 1e-4, 1e-6, 1e-8] {
        let f = Carreau::new(10.0, 0.0, 1.0, 1.0 - eps).unwrap();
        let q = pipe.flow_rate(&f, dp).unwrap();
        let hp = PI * r.powi(4) * dp / (8.0 * 10.0 * l);
        let dev = rel(q, hp);
        assert!(dev < prev, "deviation must shrink: {dev} after {prev}");
        assert!(dev / eps < 20.0, "eps={eps} dev={dev}");
        prev = dev;
    }
}

#[test]
fn mu_inf_zero_closed_form_equals_general_path() {
    // docs/rheology.md §3.2 closed form vs the general 7-term path, for λg_w ≥ 0.1 where the docs/rheology.md §3.2 bracket's
    // cancellation (≈1e-16/(λg_w)²) stays below 1e-13; includes n = 1/3 (exprel branch).
    let pipe = Pipe::new(1e-3, 1.0).unwrap();
    for n in [0.1, 0.3, 1.0 / 3.0, 0.5, 0.8, 0.999] {
        let f = Carreau::new(100.0, 0.0, 1.0, n).unwrap();
        for grad in [3e4, 1e5, 1e6, 1e7, 1e9] {
            let g = pipe.flow_from_pressure_drop(&f, grad).unwrap();
            assert!(f.lambda_s * g.wall_shear_rate_per_s >= 0.1);
            let q = pipe.flow_rate_mu_inf_zero(&f, grad).unwrap();
            assert!(
                rel(q, g.flow_rate_m3_per_s) < 1e-12,
                "n={n} G={grad}: {q} vs {}",
                g.flow_rate_m3_per_s
            );
        }
    }
    let e = pipe
        .flow_rate_mu_inf_zero(&cement(), 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mu-inf"), "{e}");
}

/// Central difference of f at x with relative step h.
fn central(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x * (1.0 + h)) - f(x * (1.0 - h))) / (2.0 * h * x)
}

#[test]
fn kernel_derivatives_match_central_differences() {
    // Plateau (λg ~ 1e-2, quadrature branch), transition (λg ~ 1) and power-law range
    // (λg ~ 1e3). Relative step 1e-5: truncation O(h²) ~ 1e-10, rounding ~1e-16/1e-5 = 1e-11,
    // so 1e-7 relative (or absolute against the scale of the quantity) is a safe, failing bound.
    let r = 0.32e-3;
    for f in [cement(), Carreau::new(100.0, 0.0, 1.0, 0.5).unwrap()] {
        for lg in [1e-2, 1.0, 1e3] {
            let g = lg / f.lambda_s;
            let k = TubeKernel::new(&f, g);
            // d ln ū / d ln g = g/ū · dū/dg
            let fd = central(|x| mean_velocity_from_wall_shear_rate(&f, r, x), g, 1e-5) * g
                / mean_velocity_from_wall_shear_rate(&f, r, g);
            let an = k.d_ln_mean_velocity_d_ln_wall_shear_rate();
            assert!((fd - an).abs() < 1e-7, "{f:?} λg={lg}: {fd} vs {an}");
            let fd = central(|x| area_mean_viscosity(&f, x), g, 1e-5);
            let an = d_area_mean_viscosity(&f, g);
            // Scale: ⟨μ⟩/g (the derivative is O(⟨μ⟩/g) or smaller).
            let scale = area_mean_viscosity(&f, g) / g;
            assert!(
                (fd - an).abs() < 1e-7 * scale,
                "{f:?} λg={lg}: {fd} vs {an}"
            );
            assert!(an <= 0.0);
        }
    }
}

#[test]
fn pipe_derivatives_match_central_differences() {
    // dQ/dΔp and dΔp/dQ in the three regimes of the cement through a cannula; same step/bound
    // reasoning as above, and the two must be reciprocal.
    let f = cement();
    let pipe = Pipe::new(1.35e-3, 0.12).unwrap();
    for q in [1e-12, 1e-9, 1e-7, 4e-7, 1e-4] {
        let dp = pipe.pressure_drop(&f, q).unwrap();
        let fd = central(|x| pipe.pressure_drop(&f, x).unwrap(), q, 1e-5);
        let an = pipe.d_pressure_drop_d_flow_rate(&f, q).unwrap();
        assert!(rel(fd, an) < 1e-7, "Q={q}: {fd} vs {an}");
        let fd = central(|x| pipe.flow_rate(&f, x).unwrap(), dp, 1e-5);
        let an2 = pipe.d_flow_rate_d_pressure_drop(&f, dp).unwrap();
        assert!(rel(fd, an2) < 1e-7, "dp={dp}: {fd} vs {an2}");
        assert!(rel(an * an2, 1.0) < 1e-12);
    }
}

#[test]
fn slit_derivative_matches_central_differences() {
    // Plateau, transition and power-law range of the cement in a 0.5 mm half-gap slit; relative
    // step 1e-5 (truncation ~1e-10, rounding ~1e-11), bound 1e-7 relative.
    let f = cement();
    let slit = Slit::new(0.5e-3, 0.1).unwrap();
    for dp in [1e-2, 1e2, 1e4, 1e6, 1e8] {
        let fd = central(|x| slit.flow_rate_per_width(&f, x).unwrap(), dp, 1e-5);
        let an = slit.d_flow_rate_per_width_d_pressure_drop(&f, dp).unwrap();
        assert!(rel(fd, an) < 1e-7, "dp={dp}: {fd} vs {an}");
    }
}

#[test]
fn poiseuille_consistent_kernel_solves_its_relation() {
    // Variant-B kernel: τ(g_w) = 4⟨μ⟩(g_w)ū/R to round-off (1e-13), a complete kernel (its
    // mean velocity equals the direct evaluation at the same g_w) and the slope d ln(τ/⟨μ⟩)/d ln g
    // against central differences (step 1e-5, bound 1e-7).
    let f = cement();
    let r = 0.32e-3;
    for u in [1e-6, 1e-3, 3e-2, 1.0] {
        let (k, slope) = kernel_poiseuille_consistent(&f, r, u);
        let g = k.wall_shear_rate_per_s;
        let rhs = 4.0 * area_mean_viscosity(&f, g) * u / r;
        assert!(rel(f.shear_stress(g), rhs) < 1e-13, "u={u}");
        assert!(
            rel(
                k.mean_velocity_m_per_s(r),
                mean_velocity_from_wall_shear_rate(&f, r, g)
            ) < 1e-15
        );
        let h = |x: f64| (f.shear_stress(x) / area_mean_viscosity(&f, x)).ln();
        let fd = (h(g * (1.0 + 1e-5)) - h(g * (1.0 - 1e-5)))
            / ((1.0 + 1e-5f64).ln() - (1.0 - 1e-5f64).ln());
        assert!((fd - slope).abs() < 1e-7, "u={u}: {fd} vs {slope}");
    }
}

#[test]
fn inverse_round_trip_over_many_decades() {
    let f = cement();
    let pipe = Pipe::new(1.35e-3, 0.12).unwrap();
    for k in -14..=-2 {
        let q = 10f64.powi(k);
        let dp = pipe.pressure_drop(&f, q).unwrap();
        let back = pipe.flow_rate(&f, dp).unwrap();
        assert!(rel(back, q) < 1e-12, "Q={q}: back {back}");
    }
    assert_eq!(pipe.pressure_drop(&f, 0.0).unwrap(), 0.0);
    assert_eq!(pipe.flow_rate(&f, 0.0).unwrap(), 0.0);
}

#[test]
fn power_law_wall_shear_rate_limit() {
    // Deep in the power-law range (λg ≫ 1, μ_∞ = 0) the Rabinowitsch correction gives
    // g_w = (3n+1)/(4n) · 4ū/R (docs/rheology.md §2); the Carreau correction is O((λg)^{-2}).
    let f = Carreau::new(100.0, 0.0, 1.0, 0.5).unwrap();
    let r = 1e-3;
    let u = 1e4; // 4ū/R = 4e7 1/s, λg ~ 5e7
    let g = wall_shear_rate_from_mean_velocity(&f, r, u);
    let pl = (3.0 * 0.5 + 1.0) / (4.0 * 0.5) * 4.0 * u / r;
    assert!(rel(g, pl) < 1e-6, "{g} vs {pl}");
}

#[test]
fn rejects_bad_geometry_and_flow_by_name() {
    assert!(Pipe::new(0.0, 1.0)
        .unwrap_err()
        .to_string()
        .contains("radius"));
    assert!(Pipe::new(1.0, -1.0)
        .unwrap_err()
        .to_string()
        .contains("length"));
    assert!(Pipe::new(f64::NAN, 1.0).is_err());
    let pipe = Pipe::new(1e-3, 0.1).unwrap();
    let e = pipe.pressure_drop(&cement(), -1.0).unwrap_err().to_string();
    assert!(e.contains("flow-rate") && e.contains("-1"), "{e}");
    let e = pipe
        .flow_rate(&cement(), f64::INFINITY)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pressure-drop"), "{e}");
    assert!(Slit::new(-1.0, 1.0)
        .unwrap_err()
        .to_string()
        .contains("half-gap"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn prop_round_trip_and_newtonian_bounds(
        mu0 in 1.0f64..1e4, ratio in 0.0f64..0.5, lam in 1e-2f64..1e2,
        n in 0.1f64..1.0, lq in -12.0f64..-4.0,
    ) {
        // Shear thinning: the pressure drop lies between the Newtonian ones at μ_∞ and μ_0,
        // and the inverse round-trips.
        let f = Carreau::new(mu0, ratio * mu0, lam, n).unwrap();
        let pipe = Pipe::new(1e-3, 0.1).unwrap();
        let q = 10f64.powf(lq);
        let dp = pipe.pressure_drop(&f, q).unwrap();
        let hp = |mu: f64| 8.0 * mu * 0.1 * q / (PI * 1e-12);
        prop_assert!(dp <= hp(mu0) * (1.0 + 1e-13));
        prop_assert!(dp >= hp(ratio * mu0) * (1.0 - 1e-13));
        let back = pipe.flow_rate(&f, dp).unwrap();
        prop_assert!(rel(back, q) < 1e-11, "back {} q {}", back, q);
    }

    #[test]
    fn prop_lambda_to_zero_is_newtonian(mu0 in 1.0f64..1e3, n in 0.1f64..1.0) {
        // λ → 0 at fixed Δp: the law tends to μ_0, Q to Hagen–Poiseuille with deviation O(λ²).
        let f = Carreau::new(mu0, 0.0, 1e-9, n).unwrap();
        let pipe = Pipe::new(1e-3, 0.1).unwrap();
        let dp = 1e4;
        let q = pipe.flow_rate(&f, dp).unwrap();
        let hp = PI * 1e-12 * dp / (8.0 * mu0 * 0.1);
        prop_assert!(rel(q, hp) < 1e-12);
    }
}
