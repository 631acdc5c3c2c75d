//! Property tests of the implicit Darcy flux closure over generated states.

use manufactured::laws::brooks_corey::kr_cement;
use manufactured::laws::carreau::Carreau;
use manufactured::{Rheology, Upscaling};
use proptest::prelude::*;

const CEMENT: Carreau = Carreau {
    mu_0_pa_s: 1930.0,
    mu_inf_pa_s: 1.93,
    lambda_s: 1.38,
    n: 0.30,
};

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// For every upscaling, marrow saturation s ∈ (0.02, 0.98) and |∇p| from 1 Pa/m to
    /// 1e10 Pa/m: q is antiparallel to ∇p, μ_∞ ≤ μ_eff ≤ μ_0, and the closure equation
    /// |q| μ_eff(|q|/n^β) = k_r K |∇p| holds to 1e-11 relative (root solved to 1e-15).
    #[test]
    fn closure_holds(model in 0usize..3, s in 0.02f64..0.98, log_gp in 0.0f64..10.0,
                     theta in 0.0f64..std::f64::consts::TAU) {
        let up = [Upscaling::Cannella, Upscaling::HirasakiPope,
                  Upscaling::AverageViscosity { char_radius_m: 0.32e-3 }][model];
        let r = Rheology::Carreau { law: CEMENT, upscaling: up };
        let (k, phi) = (2.1e-9, 0.9);
        let gp = 10f64.powf(log_gp);
        let grad = [gp * theta.cos(), gp * theta.sin(), 0.3 * gp];
        let kr = kr_cement(s, 3.0);
        let n_c = phi * (1.0 - s);
        let (q, mu) = r.darcy_flux(kr, n_c, k, grad).unwrap();
        prop_assert!((CEMENT.mu_inf_pa_s..=CEMENT.mu_0_pa_s * (1.0 + 1e-14)).contains(&mu));
        let qn = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        let gn = (grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]).sqrt();
        let dot = q[0] * grad[0] + q[1] * grad[1] + q[2] * grad[2];
        prop_assert!((dot / (qn * gn) + 1.0).abs() < 1e-14);
        let mu_w = r.viscosity_at_seepage(qn / n_c, n_c, kr, k).unwrap();
        prop_assert!((qn * mu_w / (kr * k * gn) - 1.0).abs() < 1e-11, "{} {}", mu, mu_w);
    }
}
