//! Property tests of the Buckley–Leverett solution over generated parameters (seeded by
//! proptest's default deterministic configuration).

use manufactured::{BuckleyLeverett, BuckleyLeverettParams};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// For any ℓ, viscosity ratio and Riemann data s_R < s_L: the profile is non-increasing in
    /// x, takes values in [s_R, s_L], and ∫_0^X s dx = X s_R + (v_t t/φ)(f(s_L) − f(s_R))
    /// (integral balance; X beyond the front) both through `average_over` and by midpoint sums
    /// of `saturation` (O(h²) away from the shock, O(h) at it: 4000 cells ⇒ 1e-3 relative).
    #[test]
    fn profile_is_monotone_and_conserves_mass(
        lambda_bc in 0.3f64..6.0,
        log_ratio in -2.0f64..3.0,
        s_right in 0.0f64..0.4,
        s_left in 0.6f64..1.0,
    ) {
        let mut p = BuckleyLeverettParams::newtonian(lambda_bc, 10f64.powf(log_ratio), 1.0, 0.4, 1e-3);
        p.s_right = s_right;
        p.s_left = s_left;
        p.samples = 4000;
        let bl = BuckleyLeverett::new(p).unwrap();
        let t = 50.0;
        let x_end = 1.2 * bl.front_speed() * t;
        let expected = x_end * s_right + p.total_velocity_m_per_s * t / p.porosity
            * (p.fractional_flow(s_left).unwrap() - p.fractional_flow(s_right).unwrap());
        let exact = bl.average_over(0.0, x_end, t).unwrap() * x_end;
        prop_assert!((exact / expected - 1.0).abs() < 1e-10, "{} vs {}", exact, expected);
        let n = 4000;
        let h = x_end / n as f64;
        let mut prev = s_left;
        let mut sum = 0.0;
        for i in 0..n {
            let s = bl.saturation((i as f64 + 0.5) * h, t).unwrap();
            prop_assert!(s <= prev + 1e-12 && s >= s_right - 1e-12 && s <= s_left + 1e-12);
            prev = s;
            sum += s * h;
        }
        prop_assert!((sum / expected - 1.0).abs() < 1e-3, "{} vs {}", sum, expected);
    }
}
