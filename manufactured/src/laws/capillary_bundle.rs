//! Effective shear rate of the capillary-bundle upscaling (docs/model.md §3, docs/rheology.md §7):
//! `γ̇_eff = C B(n) 4 |w| sqrt(n^β / (8 k_r K))`, `B(n) = [(3n+1)/(4n)]^(n/(n−1))`,
//! with `C = 6.0` (Cannella et al. 1988) or `C = 0.69` (Hirasaki & Pope 1974).
//!
//! `|w|` seepage velocity \[m/s\], `n^β` volume fraction \[-\], `k_r` \[-\], `K` \[m²\], `γ̇` \[1/s\].

use crate::scalar::Scalar;

/// Cannella et al. (1988) constant.
pub const C_CANNELLA: f64 = 6.0;
/// Hirasaki & Pope (1974) constant.
pub const C_HIRASAKI_POPE: f64 = 0.69;

/// `B(n) = [(3n+1)/(4n)]^(n/(n−1))`, evaluated as `exp(n/(n−1) · ln1p(−(n−1)/(4n)))` so that it
/// stays accurate as `n → 1`, where it tends to `e^(−1/4)`.
pub fn bracket_factor(n: f64) -> f64 {
    if n == 1.0 {
        (-0.25f64).exp()
    } else {
        (n / (n - 1.0) * (-(n - 1.0) / (4.0 * n)).ln_1p()).exp()
    }
}

/// `γ̇_eff` \[1/s\] for seepage velocity `w_m_per_s ≥ 0`, `n_beta > 0`, `kr > 0`, `k_m2 > 0`.
pub fn shear_rate<T: Scalar>(c: f64, n: f64, w_m_per_s: T, n_beta: T, kr: T, k_m2: f64) -> T {
    w_m_per_s * (n_beta / (kr * (8.0 * k_m2))).sqrt() * (4.0 * c * bracket_factor(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracket_factor_values() {
        // n → 1: e^(−1/4) = 0.7788007830714049; continuity at n = 1 ± 1e-9 (O(δ) = 3e-11 change).
        assert!((bracket_factor(1.0) - 0.778_800_783_071_404_9).abs() < 1e-16);
        assert!((bracket_factor(1.0 + 1e-9) - bracket_factor(1.0)).abs() < 1e-10);
        // n = 0.5: (2.5/2)^(−1) = 0.8 exactly; n = 0.3: (1.9/1.2)^(−3/7) by hand = 0.82118...
        assert!((bracket_factor(0.5) - 0.8).abs() < 1e-15);
        let b03 = (1.9f64 / 1.2).powf(-3.0 / 7.0);
        assert!((bracket_factor(0.3) - b03).abs() < 1e-15);
    }

    #[test]
    fn shear_rate_is_newtonian_wall_rate_times_constants() {
        // R_eff = sqrt(8 k_r K / n^β); with C B = 1 it is 4|w|/R_eff (docs/rheology.md §7).
        let (w, nb, kr, k) = (1e-3, 0.5, 0.2, 1e-9);
        let r_eff = (8.0 * kr * k / nb).sqrt();
        let g = shear_rate(1.0 / bracket_factor(0.4), 0.4, w, nb, kr, k);
        assert!((g - 4.0 * w / r_eff).abs() < 1e-12 * g);
    }
}
