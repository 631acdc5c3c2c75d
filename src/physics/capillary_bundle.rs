//! Capillary-bundle (effective-shear-rate) upscaling of a Carreau fluid: Cannella et al. 1988
//! (C = 6.0) and Hirasaki & Pope 1974 (C = 0.69), docs/model.md §3 and docs/rheology.md §7:
//!
//! $$\dot\gamma_{eff} = C\,B(n)\,4|w_\beta|\sqrt{\frac{n^\beta}{8\,k_r^\beta K}},\qquad
//!   B(n) = \Big[\frac{3n+1}{4n}\Big]^{n/(n-1)},\qquad \mu_\beta = \mu(\dot\gamma_{eff}).$$
//!
//! Symbols: |w_β| seepage velocity \[m/s\], n^β phase fraction \[-\], k_r^β relative permeability
//! \[-\], K intrinsic permeability \[m²\], n = n_rh the Carreau index. `4|w|/R_eff` with
//! R_eff = sqrt(8 k_r K / n^β) is the Newtonian wall shear rate of the equivalent capillary.
//! B(n) → e^(−1/4) as n → 1 (series for |n − 1| < 1e-6, see [`shift_factor`]).
//!
//! Written as γ̇ = a·|w| with the *rate factor* a = C B √2 · sqrt(n^β/(k_r K)) \[1/m\], the
//! partial derivatives (w, n^β, k_r independent; K is a parameter) are
//!
//! ∂μ/∂|w| = μ'(γ̇) a,   ∂μ/∂n^β = ½ [μ'(γ̇)/γ̇] (C B √2)² |w|²/(k_r K),
//! ∂μ/∂k_r = −μ'(γ̇) γ̇ / (2 k_r),   ∂μ/∂|∇p| = 0,
//!
//! with μ'(γ̇)/γ̇ = D (n−1) λ² (1+λ²γ̇²)^((n−3)/2) evaluated without division, so all of them
//! stay finite at |w| = 0 and n^β = 0.
//!
//! **Degenerate limits (what is returned).**
//! - Newtonian fluid: μ_0 exactly, all derivatives zero.
//! - k_r K ≤ 0 (the phase has no mobility, so it does not flow and the flux closure gives
//!   |q| = 0): the zero-velocity limit μ_0, shear rate 0, all derivatives zero.
//! - n^β = 0 (with k_r K > 0): γ̇ = 0 → μ_0, ∂μ/∂|w| = 0, ∂μ/∂n^β from the finite formula above.
//! - γ̇ overflowing to +∞ (k_r K tiny with |w| > 0): the infinite-shear limit μ_∞ with zero
//!   derivatives.
//!
//! In the flux closure the model reduces to the Carreau inverse: with |w| = |q|/n^β,
//! |q| μ(γ̇) = k_r K |∇p| ⇔ τ(γ̇) = C B √2 |∇p| sqrt(k_r K / n^β), so the map |q| ↦ |q| μ_eff is
//! strictly increasing for every Carreau fluid (the closure is always single-valued).

use super::carreau::Carreau;
use super::upscaling::{EffectiveViscosity, PoreState, Upscaling};
use crate::error::{Error, Result};

/// Cannella et al. (1988) constant.
pub const C_CANNELLA: f64 = 6.0;
/// Hirasaki & Pope (1974) constant.
pub const C_HIRASAKI_POPE: f64 = 0.69;

/// The shift factor B(n) = [(3n+1)/(4n)]^(n/(n−1)) of the effective shear rate, for n > 0.
///
/// Evaluated as exp( n/(n−1) · [ln_1p(3ε/4) − ln_1p(ε)] ), ε = n − 1, for |ε| < 1/4 (full
/// precision near n = 1), as the direct power otherwise; for |ε| < 1e-6 the series ln B = −1/4 − ε/32 + 5ε²/192 + O(ε³) is used
/// (B(1) = e^(−1/4)).
pub fn shift_factor(n: f64) -> f64 {
    let eps = n - 1.0;
    if eps.abs() < 1e-6 {
        (-0.25 - eps / 32.0 + 5.0 * eps * eps / 192.0).exp()
    } else if eps.abs() < 0.25 {
        (n / eps * ((0.75 * eps).ln_1p() - eps.ln_1p())).exp()
    } else {
        // Far from n = 1 the direct power is as accurate and one transcendental cheaper.
        ((3.0 * n + 1.0) / (4.0 * n)).powf(n / eps)
    }
}

/// Capillary-bundle upscaling with constant `c` (dimensionless, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapillaryBundle {
    /// Model constant C \[-\].
    pub c: f64,
}

impl CapillaryBundle {
    /// Cannella et al. 1988: C = 6.0.
    pub fn cannella() -> Self {
        CapillaryBundle { c: C_CANNELLA }
    }

    /// Hirasaki & Pope 1974: C = 0.69.
    pub fn hirasaki_pope() -> Self {
        CapillaryBundle { c: C_HIRASAKI_POPE }
    }

    /// User constant C (finite, > 0; error names `c`).
    pub fn new(c: f64) -> Result<Self> {
        if !(c.is_finite() && c > 0.0) {
            return Err(Error::invalid("c", c, "a finite constant > 0"));
        }
        Ok(CapillaryBundle { c })
    }

    /// Effective shear rate γ̇_eff \[1/s\] at `state` for a fluid of index `n` (+∞ if k_r K = 0
    /// and |w| > 0, 0 if |w| = 0 or n^β = 0).
    pub fn effective_shear_rate(&self, n: f64, state: &PoreState) -> f64 {
        let kk = state.k_r * state.permeability_m2;
        if state.seepage_velocity_m_per_s == 0.0 {
            return 0.0;
        }
        self.c
            * shift_factor(n)
            * 4.0
            * state.seepage_velocity_m_per_s
            * (state.phase_fraction / (8.0 * kk)).sqrt()
    }
}

impl Upscaling for CapillaryBundle {
    fn name(&self) -> &'static str {
        if self.c == C_CANNELLA {
            "cannella"
        } else if self.c == C_HIRASAKI_POPE {
            "hirasaki-pope"
        } else {
            "capillary-bundle"
        }
    }

    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        let kk = state.k_r * state.permeability_m2;
        let constant = |mu: f64, g: f64| EffectiveViscosity {
            mu_pa_s: mu,
            shear_rate_per_s: g,
            d_mu_d_velocity: 0.0,
            d_mu_d_phase_fraction: 0.0,
            d_mu_d_kr: 0.0,
            d_mu_d_grad_p: 0.0,
        };
        if kk.is_nan() || kk <= 0.0 {
            // No mobility: the phase does not flow, zero-velocity limit (see module docs).
            return constant(fluid.mu_0_pa_s, 0.0);
        }
        let w = state.seepage_velocity_m_per_s.abs();
        let nb = state.phase_fraction.max(0.0);
        let cb = self.c * shift_factor(fluid.n) * std::f64::consts::SQRT_2;
        let rate = cb * (nb / kk).sqrt();
        let g = rate * w;
        if fluid.is_newtonian() {
            return constant(fluid.mu_0_pa_s, if g.is_finite() { g } else { 0.0 });
        }
        if !g.is_finite() {
            return constant(fluid.mu_inf_pa_s, g);
        }
        // One power for the law and both derivatives: p = s^((n−3)/2), s = 1 + λ²γ̇²;
        // μ = μ∞ + D s p, μ'/γ̇ = D (n−1) λ² p, μ' = (μ'/γ̇) γ̇.
        let l2 = fluid.lambda_s * fluid.lambda_s;
        let d = fluid.mu_0_pa_s - fluid.mu_inf_pa_s;
        let s = 1.0 + l2 * g * g;
        let p = s.powf(0.5 * (fluid.n - 3.0));
        let mu = fluid.mu_inf_pa_s + d * s * p;
        let mp_over_g = d * (fluid.n - 1.0) * l2 * p;
        let mp = mp_over_g * g;
        EffectiveViscosity {
            mu_pa_s: mu,
            shear_rate_per_s: g,
            d_mu_d_velocity: mp * rate,
            d_mu_d_phase_fraction: 0.5 * mp_over_g * cb * cb * w * w / kk,
            d_mu_d_kr: -mp * g / (2.0 * state.k_r),
            d_mu_d_grad_p: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cement() -> Carreau {
        // Paper's cement (docs/model.md §6): μ0 = 1930, μ∞ = 1.93 Pa s, λ = 1.38 s, n = 0.30.
        Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
    }

    fn state(w: f64, nb: f64, kr: f64) -> PoreState {
        PoreState {
            seepage_velocity_m_per_s: w,
            phase_fraction: nb,
            k_r: kr,
            permeability_m2: 2.1e-9,
            grad_p_pa_per_m: 0.0,
        }
    }

    #[test]
    fn shift_factor_values_and_limit() {
        // n = 1/2: [(5/2)/2]^(−1) = 0.8 exactly.
        assert!((shift_factor(0.5) - 0.8).abs() <= 1e-15);
        // n = 1/3: [2/(4/3)]^(−1/2) = (3/2)^(−1/2).
        assert!((shift_factor(1.0 / 3.0) - (2.0f64 / 3.0).sqrt()).abs() <= 1e-15);
        // Limit e^(−1/4) at n = 1 (docs/rheology.md §7: 0.7788008).
        assert!((shift_factor(1.0) - (-0.25f64).exp()).abs() <= 1e-16);
        // Continuity across the series switch |n−1| = 1e-6: both branches agree to round-off
        // (the neglected series term is O(ε³) = 1e-18).
        for e in [0.99e-6f64, 1.01e-6, -0.99e-6, -1.01e-6] {
            let direct = (1.0 + e) / e * ((0.75 * e).ln_1p() - e.ln_1p());
            assert!(
                (shift_factor(1.0 + e).ln() - direct).abs() <= 1e-14,
                "eps={e}"
            );
        }
        // Continuity across the switch to the direct power at |n−1| = 1/4: both forms are
        // accurate to a few ulps there.
        for e in [0.2499f64, 0.2501, -0.2499, -0.2501] {
            let n = 1.0 + e;
            let via_log = (n / e * ((0.75 * e).ln_1p() - e.ln_1p())).exp();
            let direct = ((3.0 * n + 1.0) / (4.0 * n)).powf(n / e);
            assert!(
                (shift_factor(n) - via_log).abs() <= 1e-14 * via_log,
                "eps={e}"
            );
            assert!(
                (shift_factor(n) - direct).abs() <= 1e-14 * direct,
                "eps={e}"
            );
        }
    }

    #[test]
    fn names_follow_the_constant() {
        assert_eq!(CapillaryBundle::cannella().name(), "cannella");
        assert_eq!(CapillaryBundle::hirasaki_pope().name(), "hirasaki-pope");
        assert_eq!(
            CapillaryBundle::new(1.5).unwrap().name(),
            "capillary-bundle"
        );
        for bad in [0.0, -1.0, f64::NAN] {
            assert!(CapillaryBundle::new(bad)
                .unwrap_err()
                .to_string()
                .contains("c"));
        }
    }

    #[test]
    fn hand_computed_cement_value() {
        // Independent hand evaluation of docs/model.md §3 for Cannella at w = 3e-2 m/s, n^β = 0.92,
        // k_r = 1, K = 2.1e-9 m²: B(0.3) = (1.9/1.2)^(−3/7).
        let b = (1.9f64 / 1.2).powf(0.3 / (0.3 - 1.0));
        let g = 6.0 * b * 4.0 * 3e-2 * (0.92f64 / (8.0 * 2.1e-9)).sqrt();
        let mu = 1.93 + (1930.0 - 1.93) * (1.0 + (1.38 * g).powi(2)).powf((0.3 - 1.0) / 2.0);
        let e = CapillaryBundle::cannella().effective_viscosity(&cement(), &state(3e-2, 0.92, 1.0));
        assert!((e.shear_rate_per_s - g).abs() <= 1e-13 * g);
        assert!((e.mu_pa_s - mu).abs() <= 1e-13 * mu);
        // docs/model.md §3 quotes "about 6 Pa s" for Cannella here (with φ of the foam).
        assert!(e.mu_pa_s > 5.0 && e.mu_pa_s < 7.0, "{}", e.mu_pa_s);
    }

    #[test]
    fn partial_derivatives_match_central_differences() {
        let f = cement();
        let m = CapillaryBundle::hirasaki_pope();
        // Plateau, transition and power-law range of the Carreau law (γ̇ λ ≪ 1, ~1, ≫ 1).
        for (w, nb, kr) in [
            (1e-7, 0.5, 0.8),
            (4e-5, 0.3, 0.2),
            (3e-2, 0.92, 1.0),
            (1e-3, 0.05, 0.01),
        ] {
            let e = m.effective_viscosity(&f, &state(w, nb, kr));
            let mu =
                |w: f64, nb: f64, kr: f64| m.effective_viscosity(&f, &state(w, nb, kr)).mu_pa_s;
            let h = 1e-6;
            let fd_w = (mu(w * (1.0 + h), nb, kr) - mu(w * (1.0 - h), nb, kr)) / (2.0 * h * w);
            let fd_n = (mu(w, nb * (1.0 + h), kr) - mu(w, nb * (1.0 - h), kr)) / (2.0 * h * nb);
            let fd_k = (mu(w, nb, kr * (1.0 + h)) - mu(w, nb, kr * (1.0 - h))) / (2.0 * h * kr);
            // Relative step 1e-6: truncation ~1e-12, round-off ~1e-16/1e-6 = 1e-10 of μ/x.
            let tol = |x: f64| 1e-7 * e.mu_pa_s / x;
            assert!(
                (fd_w - e.d_mu_d_velocity).abs() <= tol(w),
                "w: {fd_w} vs {}",
                e.d_mu_d_velocity
            );
            assert!(
                (fd_n - e.d_mu_d_phase_fraction).abs() <= tol(nb),
                "n: {fd_n} vs {}",
                e.d_mu_d_phase_fraction
            );
            assert!(
                (fd_k - e.d_mu_d_kr).abs() <= tol(kr),
                "kr: {fd_k} vs {}",
                e.d_mu_d_kr
            );
            assert_eq!(e.d_mu_d_grad_p, 0.0);
        }
    }

    #[test]
    fn degenerate_limits_are_finite() {
        let f = cement();
        let m = CapillaryBundle::cannella();
        // k_r = 0: no mobility → μ0, zero derivatives.
        let e = m.effective_viscosity(&f, &state(1e-2, 0.5, 0.0));
        assert_eq!(e.mu_pa_s, 1930.0);
        assert_eq!(
            (e.d_mu_d_velocity, e.d_mu_d_kr, e.d_mu_d_phase_fraction),
            (0.0, 0.0, 0.0)
        );
        // n^β = 0 → γ̇ = 0 → μ0, finite n-derivative.
        let e = m.effective_viscosity(&f, &state(1e-2, 0.0, 0.5));
        assert_eq!(e.mu_pa_s, 1930.0);
        assert_eq!(e.d_mu_d_velocity, 0.0);
        assert!(e.d_mu_d_phase_fraction.is_finite() && e.d_mu_d_phase_fraction < 0.0);
        // |w| = 0 → μ0 and ∂μ/∂|w| = μ'(0) a = 0.
        let e = m.effective_viscosity(&f, &state(0.0, 0.5, 0.5));
        assert_eq!(e.mu_pa_s, 1930.0);
        assert_eq!(e.d_mu_d_velocity, 0.0);
        // k_r tiny enough for γ̇ to overflow → μ∞.
        let e = m.effective_viscosity(&f, &state(1e300, 0.5, 1e-300));
        assert_eq!(e.mu_pa_s, 1.93);
        assert!(e.d_mu_d_kr == 0.0 && e.d_mu_d_velocity == 0.0);
    }

    #[test]
    fn newtonian_fluid_is_exact() {
        let f = Carreau::newtonian(3.5).unwrap();
        for m in [
            CapillaryBundle::cannella(),
            CapillaryBundle::hirasaki_pope(),
        ] {
            for s in [
                state(1e-3, 0.4, 0.3),
                state(0.0, 0.0, 0.0),
                state(1.0, 1.0, 1.0),
            ] {
                let e = m.effective_viscosity(&f, &s);
                assert_eq!(e.mu_pa_s, 3.5);
                assert_eq!(e.d_mu_d_velocity, 0.0);
                assert_eq!(e.d_mu_d_kr, 0.0);
                assert_eq!(e.d_mu_d_phase_fraction, 0.0);
            }
        }
    }
}
