//! Terzaghi consolidation: limits, textbook values, PDE and boundary conditions.

use manufactured::{Terzaghi, TerzaghiParams};

fn column() -> Terzaghi {
    Terzaghi::new(TerzaghiParams {
        height_m: 2.0,
        load_pa: 1e4,
        mu_l_pa: 3e6,
        lambda_l_pa: 4e6,
        permeability_m2: 1e-12,
        mu_fluid_pa_s: 1e-3,
    })
    .unwrap()
}

/// Time at which the dimensionless time factor is `tv`.
fn time_of(c: &Terzaghi, tv: f64) -> f64 {
    tv * c.params.height_m.powi(2) / c.consolidation_coefficient_m2_per_s()
}

#[test]
fn coefficient() {
    // c_v = K (λ + 2μ)/μ_f = 1e-12 · 1e7 / 1e-3 = 1e-2 m²/s.
    assert!((column().consolidation_coefficient_m2_per_s() - 1e-2).abs() < 1e-16);
}

#[test]
fn early_time_limit() {
    let c = column();
    let q0 = c.params.load_pa;
    // T_v = 1e-4: diffusion length sqrt(c_v t) = 0.01 H, so at mid-height p = q_0 up to
    // erfc(0.5/(2·0.01)) ≈ 1e-273: the series (≈ 600 terms) must reproduce q_0 to round-off
    // accumulation (~1e-13 relative).
    let t = time_of(&c, 1e-4);
    let p = c.pressure(1.0, t).unwrap();
    assert!((p / q0 - 1.0).abs() < 1e-12, "{p}");
    // Short-time settlement w ≈ (q_0 H/M) 2 sqrt(T_v/π) (half-space diffusion), exact to
    // exponentially small terms e^{−1/T_v} for T_v = 1e-4.
    let w_inf = q0 * c.params.height_m / c.oedometric_modulus_pa();
    let w = c.settlement(t).unwrap();
    let w_short = w_inf * 2.0 * (1e-4 / std::f64::consts::PI).sqrt();
    assert!((w / w_short - 1.0).abs() < 1e-9, "{w} vs {w_short}");
    // t = 0: undrained response.
    assert_eq!(c.pressure(0.5, 0.0).unwrap(), q0);
    assert_eq!(c.settlement(0.0).unwrap(), 0.0);
}

#[test]
fn late_time_limit_and_hand_value() {
    let c = column();
    let q0 = c.params.load_pa;
    // T_v = 1: leading term only (the next is e^{−9π²/4} ≈ 2e-10 relative):
    // p(0)/q_0 = (4/π) e^{−π²/4} = 1.2732395 × 0.0848050 = 0.1079770 (7 digits; e^{−2.4674011}
    // by e^{−2} × Taylor series of e^{−0.4674011}, confirmed with a desk calculator).
    let p = c.pressure(0.0, time_of(&c, 1.0)).unwrap();
    assert!((p / q0 - 0.1079770).abs() < 1e-7, "{}", p / q0);
    // T_v = 10: p ≈ 0 and w = w_∞ to e^{−π²·10/4} ≈ 2e-11.
    let t = time_of(&c, 10.0);
    let w_inf = q0 * c.params.height_m / c.oedometric_modulus_pa();
    assert!(c.pressure(0.0, t).unwrap().abs() < 1e-10 * q0);
    assert!((c.settlement(t).unwrap() / w_inf - 1.0).abs() < 1e-10);
}

#[test]
fn textbook_degree_of_consolidation() {
    // Terzaghi's table: U = 50 % at T_v = 0.197, U = 90 % at T_v = 0.848 (3 digits, so the
    // tolerance on U is the change of U over ±0.0005 in T_v, < 1e-3).
    let c = column();
    let u50 = c.degree_of_consolidation(time_of(&c, 0.197)).unwrap();
    let u90 = c.degree_of_consolidation(time_of(&c, 0.848)).unwrap();
    assert!((u50 - 0.5).abs() < 1e-3, "{u50}");
    assert!((u90 - 0.9).abs() < 1e-3, "{u90}");
}

#[test]
fn satisfies_pde_and_boundary_conditions() {
    let c = column();
    let cv = c.consolidation_coefficient_m2_per_s();
    let (h, q0, m) = (
        c.params.height_m,
        c.params.load_pa,
        c.oedometric_modulus_pa(),
    );
    let t = time_of(&c, 0.1);
    let (dz, dt) = (1e-3, 1e-3 * t);
    for z in [0.3, 1.0, 1.7] {
        let p = |z: f64, t: f64| c.pressure(z, t).unwrap();
        let p_t = (p(z, t + dt) - p(z, t - dt)) / (2.0 * dt);
        let p_zz = (p(z + dz, t) - 2.0 * p(z, t) + p(z - dz, t)) / (dz * dz);
        // FD truncation O(dz², dt²) ~ 1e-6 relative to the terms (~q_0 c_v/H²).
        let scale = q0 * cv / (h * h);
        assert!(
            (p_t - cv * p_zz).abs() < 1e-5 * scale,
            "{z}: {p_t} {}",
            cv * p_zz
        );
        // Equilibrium: M ∂z u_z = p − q_0.
        let u = |z: f64| c.displacement(z, t).unwrap();
        let u_z = (u(z + dz) - u(z - dz)) / (2.0 * dz);
        assert!((m * u_z - (p(z, t) - q0)).abs() < 1e-5 * q0);
    }
    // p(H) = 0, ∂p/∂z(0) = 0, u(0) = 0, w = −u(H).
    assert!(c.pressure(h, t).unwrap().abs() < 1e-12 * q0);
    let dpdz0 = (c.pressure(dz, t).unwrap() - c.pressure(0.0, t).unwrap()) / dz;
    assert!(
        dpdz0.abs() < 1e-3 * q0 / h,
        "symmetric about z = 0: O(dz) one-sided slope"
    );
    assert_eq!(c.displacement(0.0, t).unwrap(), 0.0);
    assert!((c.settlement(t).unwrap() + c.displacement(h, t).unwrap()).abs() < 1e-15);
}

#[test]
fn bad_input_is_an_error() {
    let mut p = column().params;
    p.permeability_m2 = -1.0;
    assert!(Terzaghi::new(p).is_err());
    assert!(column().pressure(5.0, 1.0).is_err());
    assert!(column().pressure(1.0, -1.0).is_err());
}
