//! Area-averaged Carreau viscosity across a straight capillary, variant A (exact capillary
//! kinematics), docs/rheology.md §2, §4.1, §4.4:
//!
//! - wall shear rate `g_w` ↔ mean velocity `ū = R J(g_w)/τ_w³`,
//!   `J(g_w) = ∫_0^{g_w} τ(g)² g τ'(g) dg`  (2.1)
//! - `<μ> = (2/τ_w²) ∫_0^{g_w} τ(g) μ(g) τ'(g) dg`  (2.2)
//!
//! evaluated in closed form (2.3)/(2.4) for `λ g_w ≥ 0.1` and by 10-point Gauss–Legendre in `g`
//! below (docs/rheology.md §2.4). `R` \[m\], `ū` \[m/s\], `g_w` \[1/s\], `<μ>` \[Pa s\].

use crate::dual::Dual;
use crate::error::Result;
use crate::laws::carreau::Carreau;
use crate::roots::{polish, solve_increasing};
use crate::scalar::Scalar;

/// 10-point Gauss–Legendre nodes on \[−1, 1\] (positive half) and weights.
pub(crate) const GL10: [(f64, f64); 5] = [
    (0.148_874_338_981_631_2, 0.295_524_224_714_752_9),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_4),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_1),
];

/// `∫_a^b f` by 10-point Gauss–Legendre.
pub(crate) fn gauss10<T: Scalar>(f: impl Fn(T) -> T, a: T, b: T) -> T {
    let mid = (a + b) * 0.5;
    let half = (b - a) * 0.5;
    let mut sum = T::cst(0.0);
    for (x, w) in GL10 {
        sum = sum + (f(mid + half * x) + f(mid - half * x)) * w;
    }
    sum * half
}

/// `exprel(x) = (e^x − 1)/x`, series below |x| < 1e-5.
fn exprel<T: Scalar>(x: T) -> T {
    if x.re().abs() < 1e-5 {
        x * (x * (x / 24.0 + 1.0 / 6.0) + 0.5) + 1.0
    } else {
        x.exp_m1() / x
    }
}

/// The two integrals `(J, I_μ)` with `I_μ = ∫_0^{g_w} τ μ τ' dg`, so `<μ> = 2 I_μ / τ_w²`.
pub fn integrals<T: Scalar>(c: &Carreau, g_w: T) -> (T, T) {
    let lam = c.lambda_s;
    if lam * g_w.re() >= 0.1 {
        // Closed form (2.3)/(2.4): K1 = Σ c_k P_{p_k}, K2 = Σ c_k P_{p_k+1}, P_p(s) = L exprel((p+1) L).
        let (mi, d, n) = (c.mu_inf_pa_s, c.mu_0_pa_s - c.mu_inf_pa_s, c.n);
        let m = 0.5 * (n - 1.0);
        let table = [
            (0.0, mi * mi * mi),
            (m, (n + 2.0) * mi * mi * d),
            (m - 1.0, -(n - 1.0) * mi * mi * d),
            (2.0 * m, (2.0 * n + 1.0) * mi * d * d),
            (2.0 * m - 1.0, -2.0 * (n - 1.0) * mi * d * d),
            (3.0 * m, n * d * d * d),
            (3.0 * m - 1.0, -(n - 1.0) * d * d * d),
        ];
        let l = (g_w * lam).sq().ln_1p();
        let p_int = |p: f64| l * exprel(l * (p + 1.0));
        let mut k1 = T::cst(0.0);
        let mut k2 = T::cst(0.0);
        for (p, ck) in table {
            if ck != 0.0 {
                k1 = k1 + p_int(p) * ck;
                k2 = k2 + p_int(p + 1.0) * ck;
            }
        }
        let l2 = lam * lam;
        // J = (K2 − K1)/(2λ⁴); <μ> = K1/(λ² τ_w²) ⇒ I_μ = K1/(2λ²).
        ((k2 - k1) / (2.0 * l2 * l2), k1 / (2.0 * l2))
    } else {
        let tp = |g: T| {
            let s = (g * lam).sq() + 1.0;
            s.powf(0.5 * (c.n - 1.0) - 1.0)
                * ((g * lam).sq() * c.n + 1.0)
                * (c.mu_0_pa_s - c.mu_inf_pa_s)
                + c.mu_inf_pa_s
        };
        let j = gauss10(|g: T| c.shear_stress(g).sq() * g * tp(g), T::cst(0.0), g_w);
        let i_mu = gauss10(
            |g: T| c.shear_stress(g) * c.viscosity(g) * tp(g),
            T::cst(0.0),
            g_w,
        );
        (j, i_mu)
    }
}

/// Mean velocity `ū = R J(g_w)/τ_w³` \[m/s\] and `<μ>(g_w)` \[Pa s\], for `g_w > 0`.
pub fn velocity_and_viscosity<T: Scalar>(c: &Carreau, radius_m: f64, g_w: T) -> (T, T) {
    let (j, i_mu) = integrals(c, g_w);
    let tau = c.shear_stress(g_w);
    (j * radius_m / (tau * tau * tau), i_mu * 2.0 / (tau * tau))
}

/// Below this `λ g_w` the fluid is on its zero-shear plateau to round-off: `<μ> = μ_0`.
const PLATEAU: f64 = 1e-8;

/// `<μ>` \[Pa s\] at mean capillary velocity `u_mean_m_per_s ≥ 0` (solves (2.1) for `g_w`).
pub fn viscosity_at_velocity<T: Scalar>(
    c: &Carreau,
    radius_m: f64,
    u_mean_m_per_s: T,
) -> Result<T> {
    let u = u_mean_m_per_s.re();
    if c.is_newtonian() || c.lambda_s * 4.0 * u / radius_m < PLATEAU {
        return Ok(T::cst(c.mu_0_pa_s) + u_mean_m_per_s * 0.0);
    }
    let r = |g: Dual<f64>| velocity_and_viscosity(c, radius_m, g).0.ln() - u.ln();
    let y = solve_increasing(
        "average viscosity: wall shear rate from mean velocity",
        |y| {
            let v = r(Dual::variable(y.exp(), 0));
            (v.v, v.g[0] * y.exp())
        },
        (4.0 * u / radius_m).ln(),
        std::f64::consts::LN_2,
    )?;
    let g = polish(y.exp(), |g: Dual<T>| {
        velocity_and_viscosity(c, radius_m, g).0.ln() - Dual::constant(u_mean_m_per_s).ln()
    });
    Ok(velocity_and_viscosity(c, radius_m, g).1)
}

/// Darcy-scale closure for the average-viscosity model: given `Ψ = k_r K |∇p| / n^β` [Pa m/s...,
/// i.e. ū <μ>], solves `ū(g_w) <μ>(g_w) = Ψ` (docs/rheology.md §6) and returns `<μ>` \[Pa s\].
pub fn viscosity_at_psi<T: Scalar>(c: &Carreau, radius_m: f64, psi: T) -> Result<T> {
    let ps = psi.re();
    if c.is_newtonian() || c.lambda_s * 4.0 * ps / (c.mu_0_pa_s * radius_m) < PLATEAU {
        return Ok(T::cst(c.mu_0_pa_s) + psi * 0.0);
    }
    let r = |g: Dual<f64>| {
        let (u, mu) = velocity_and_viscosity(c, radius_m, g);
        (u * mu).ln() - ps.ln()
    };
    let y = solve_increasing(
        "average viscosity: flux closure u<mu> = k_r K |grad p| / n",
        |y| {
            let v = r(Dual::variable(y.exp(), 0));
            (v.v, v.g[0] * y.exp())
        },
        (4.0 * ps / (c.mu_0_pa_s * radius_m)).ln(),
        std::f64::consts::LN_2,
    )?;
    let g = polish(y.exp(), |g: Dual<T>| {
        let (u, mu) = velocity_and_viscosity(c, radius_m, g);
        (u * mu).ln() - Dual::constant(psi).ln()
    });
    Ok(velocity_and_viscosity(c, radius_m, g).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent oracle (docs/rheology.md §2.4): composite GL in `y = ln g` on
    /// `[ln(1/λ), ln g_w]` (40 panels) plus GL on `[0, 1/λ]`, of the defining integrals.
    fn oracle(c: &Carreau, g_w: f64) -> (f64, f64) {
        let tp = |g: f64| c.shear_stress_derivative(g);
        let fj = |g: f64| c.shear_stress(g).powi(2) * g * tp(g);
        let fm = |g: f64| c.shear_stress(g) * c.viscosity(g) * tp(g);
        let g0 = (1.0 / c.lambda_s).min(g_w);
        let mut j = gauss10(fj, 0.0, g0);
        let mut m = gauss10(fm, 0.0, g0);
        if g_w > g0 {
            let (a, b) = (g0.ln(), g_w.ln());
            let panels = 40;
            for k in 0..panels {
                let ya = a + (b - a) * k as f64 / panels as f64;
                let yb = a + (b - a) * (k + 1) as f64 / panels as f64;
                j += gauss10(|y: f64| fj(y.exp()) * y.exp(), ya, yb);
                m += gauss10(|y: f64| fm(y.exp()) * y.exp(), ya, yb);
            }
        }
        (j, m)
    }

    const FLUID_A: Carreau = Carreau {
        mu_0_pa_s: 100.0,
        mu_inf_pa_s: 0.0,
        lambda_s: 1.0,
        n: 0.5,
    };
    const FLUID_B: Carreau = Carreau {
        mu_0_pa_s: 200.0,
        mu_inf_pa_s: 5.0,
        lambda_s: 0.5,
        n: 0.4,
    };

    #[test]
    fn closed_form_matches_quadrature_oracle() {
        // Includes n = 1/3 (exponent −1 in the table) and the switch point λ g_w = 0.1.
        let third = Carreau {
            n: 1.0 / 3.0,
            ..FLUID_B
        };
        for c in [FLUID_A, FLUID_B, third] {
            for lg in [0.05, 0.1, 0.5, 3.0, 100.0, 1e4] {
                let g = lg / c.lambda_s;
                let (j, m) = integrals(&c, g);
                let (jo, mo) = oracle(&c, g);
                // Closed form ≤ 1e-12 relative for λ g_w ≥ 0.5 (docs/rheology.md §2.2); the
                // cancellation near λ g_w = 0.1 costs ~1e-16/(λg)² ≈ 1e-14.
                assert!((j - jo).abs() < 1e-11 * jo.abs(), "{c:?} {lg}: {j} {jo}");
                assert!((m - mo).abs() < 1e-11 * mo.abs(), "{c:?} {lg}: {m} {mo}");
            }
        }
    }

    #[test]
    fn table_3_6_values() {
        // docs/rheology.md §8.2 (R = 0.32 mm, variant A): (fluid, ū, g_w, <μ>), printed to 7 digits.
        let r = 0.32e-3;
        let rows = [
            (FLUID_A, 1e-5, 1.251620e-01, 9.980595e+01),
            (FLUID_A, 1e-4, 1.357023e+00, 8.775985e+01),
            (FLUID_A, 1e-3, 1.553925e+01, 4.222522e+01),
            (FLUID_A, 1e-2, 1.562386e+02, 1.514745e+01),
            (FLUID_B, 1e-4, 1.293315e+00, 1.901995e+02),
            (FLUID_B, 1e-3, 1.606491e+01, 1.037722e+02),
            (FLUID_B, 1e-2, 1.526487e+02, 3.658501e+01),
        ];
        for (c, u, g_ref, mu_ref) in rows {
            let mu = viscosity_at_velocity(&c, r, u).unwrap();
            // 7 printed digits ⇒ relative 5e-7.
            assert!((mu - mu_ref).abs() < 6e-7 * mu_ref, "{u}: {mu} vs {mu_ref}");
            // g_w: recover it through ū(g_ref) ≈ u.
            let (u_of_g, _) = velocity_and_viscosity(&c, r, g_ref);
            assert!((u_of_g - u).abs() < 2e-6 * u, "{u}: {u_of_g}");
        }
    }

    #[test]
    fn derivatives_through_closures_match_fd() {
        let r = 0.32e-3;
        for (c, u) in [(FLUID_A, 1e-3), (FLUID_B, 3e-2)] {
            let h = 1e-6 * u;
            let fd = (viscosity_at_velocity(&c, r, u + h).unwrap()
                - viscosity_at_velocity(&c, r, u - h).unwrap())
                / (2.0 * h);
            let ad = viscosity_at_velocity(&c, r, Dual::variable(u, 0))
                .unwrap()
                .g[0];
            // Root solved to ~1e-15: FD error ~ 1e-15 μ/h + O(h²) ⇒ 1e-6 relative is safe.
            assert!((fd - ad).abs() < 1e-6 * ad.abs(), "{fd} {ad}");
            // Second derivative: FD of the AD first derivative.
            let d1 = |u: f64| {
                viscosity_at_velocity(&c, r, Dual::variable(u, 0))
                    .unwrap()
                    .g[0]
            };
            let fd2 = (d1(u + h) - d1(u - h)) / (2.0 * h);
            let x: Dual<Dual<f64>> = Dual::variable(Dual::variable(u, 0), 0);
            let ad2 = viscosity_at_velocity(&c, r, x).unwrap().g[0].g[0];
            assert!((fd2 - ad2).abs() < 1e-5 * ad2.abs(), "{fd2} {ad2}");
            // Ψ closure: the viscosity at Ψ = ū <μ>(ū) is <μ>(ū).
            let mu = viscosity_at_velocity(&c, r, u).unwrap();
            let mu_psi = viscosity_at_psi(&c, r, u * mu).unwrap();
            assert!((mu_psi - mu).abs() < 1e-12 * mu);
        }
    }

    #[test]
    fn closure_is_monotone_for_table_1_cement() {
        // docs/rheology.md §6 caveat: Ψ(g_w) = ū <μ> need not be monotone when μ_∞ > 0. For the
        // docs/model.md §6.2 cement it must be, or the Darcy closure is multivalued: check on a
        // log grid λg_w = 1e-3 … 1e7 (R = 0.32 mm).
        let cement = Carreau {
            mu_0_pa_s: 1930.0,
            mu_inf_pa_s: 1.93,
            lambda_s: 1.38,
            n: 0.30,
        };
        let mut prev = 0.0;
        for k in 0..=200 {
            let g = 10f64.powf(-3.0 + 10.0 * k as f64 / 200.0) / cement.lambda_s;
            let (u, mu) = velocity_and_viscosity(&cement, 0.32e-3, g);
            assert!(u * mu > prev, "not increasing at g = {g}");
            prev = u * mu;
        }
    }
}
