//! Brooks–Corey relative permeabilities of cement (C) and marrow (M), docs/model.md §3,
//! docs/verification.md §6.1, with s = s^M the marrow saturation and λ_bc > 0 the uniformity
//! parameter:
//!
//! $$k_r^C(s) = (1-s)^2\,[1 - s^{(2+\lambda)/\lambda}],\qquad
//!   k_r^M(s) = s^{(2+3\lambda)/\lambda}.$$
//!
//! These equal DuMux `BrooksCorey` with marrow as the wetting phase and S_e = s^M
//! (k_rw = S_e^{2/λ+3}, k_rn = (1−S_e)²(1−S_e^{2/λ+1})).
//!
//! Derivatives with respect to s (a = (2+λ)/λ, b = (2+3λ)/λ):
//!
//! dk_r^C/ds = −2(1−s)(1−s^a) − a (1−s)² s^(a−1),   dk_r^M/ds = b s^(b−1).
//!
//! **Extension outside [0, 1].** Newton iterates may step slightly outside the physical range
//! by round-off. Every function here evaluates at the clamped saturation clamp(s, 0, 1) and
//! the derivatives are zero for s < 0 and s > 1 (the constant continuation): values stay in
//! [0, 1] and finite for every finite s (a NaN saturation propagates as NaN, it is a caller
//! bug). The continuation is C¹ where the one-sided derivative at the clamp point is zero
//! (k_r^C at s = 1, k_r^M at s = 0) and only C⁰ elsewhere (k_r^C at s = 0 has slope −2,
//! k_r^M at s = 1 has slope b); the physical range itself is unaffected.

use crate::error::{Error, Result};

/// Both relative permeabilities and their derivatives at one saturation
/// ([`BrooksCorey::evaluate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativePermeabilities {
    /// k_r^C \[-\].
    pub cement: f64,
    /// dk_r^C/ds \[-\].
    pub d_cement: f64,
    /// k_r^M \[-\].
    pub marrow: f64,
    /// dk_r^M/ds \[-\].
    pub d_marrow: f64,
}

/// Brooks–Corey relative-permeability law. Construct with [`BrooksCorey::new`] (validated).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrooksCorey {
    /// Pore-size distribution (uniformity) index λ_bc \[-\], > 0.
    pub lambda_bc: f64,
}

impl BrooksCorey {
    /// Validated constructor: λ_bc finite and > 0 (error names `lambda-bc`).
    pub fn new(lambda_bc: f64) -> Result<Self> {
        if !(lambda_bc.is_finite() && lambda_bc > 0.0) {
            return Err(Error::invalid(
                "lambda-bc",
                lambda_bc,
                "a finite uniformity index > 0",
            ));
        }
        Ok(BrooksCorey { lambda_bc })
    }

    /// Exponent a = (2+λ)/λ of the cement law.
    #[inline]
    fn a(&self) -> f64 {
        1.0 + 2.0 / self.lambda_bc
    }

    /// Exponent b = (2+3λ)/λ of the marrow law k_r^M = s^b.
    #[inline]
    pub fn marrow_exponent(&self) -> f64 {
        self.b()
    }

    /// Exponent b = (2+3λ)/λ of the marrow law.
    #[inline]
    fn b(&self) -> f64 {
        3.0 + 2.0 / self.lambda_bc
    }

    /// Cement relative permeability k_r^C(s) ∈ [0, 1], s = marrow saturation (clamped to [0, 1]).
    #[inline]
    pub fn kr_cement(&self, s_m: f64) -> f64 {
        let s = s_m.clamp(0.0, 1.0);
        let one_m = 1.0 - s;
        one_m * one_m * (1.0 - s.powf(self.a()))
    }

    /// dk_r^C/ds \[-\]; zero outside [0, 1].
    #[inline]
    pub fn d_kr_cement(&self, s_m: f64) -> f64 {
        if !(0.0..=1.0).contains(&s_m) {
            return 0.0;
        }
        let s = s_m;
        let a = self.a();
        let one_m = 1.0 - s;
        -2.0 * one_m * (1.0 - s.powf(a)) - a * one_m * one_m * s.powf(a - 1.0)
    }

    /// Marrow relative permeability k_r^M(s) ∈ [0, 1], s = marrow saturation (clamped to [0, 1]).
    #[inline]
    pub fn kr_marrow(&self, s_m: f64) -> f64 {
        s_m.clamp(0.0, 1.0).powf(self.b())
    }

    /// All four of [`kr_cement`](Self::kr_cement), [`d_kr_cement`](Self::d_kr_cement),
    /// [`kr_marrow`](Self::kr_marrow) and [`d_kr_marrow`](Self::d_kr_marrow) at `s_m`, with one
    /// power instead of five: s^(a−1) = s^(2/λ), and since b − 1 = (a − 1) + 2,
    /// s^(b−1) = s^(a−1) s², s^a = s^(a−1) s, s^b = s^(b−1) s. The powers equal those of the
    /// four functions to a few ulp, so the values agree to a few ulp absolute (relatively
    /// less near s = 1, where 1 − s^a cancels).
    #[inline]
    pub fn evaluate(&self, s_m: f64) -> RelativePermeabilities {
        let inside = (0.0..=1.0).contains(&s_m);
        let s = s_m.clamp(0.0, 1.0);
        let (a, b) = (self.a(), self.b());
        // s^(2/λ); at λ = 2 (the Buckley–Leverett cases) the power is s itself (what powf
        // returns for the exponent 1, without its cost: a fifth of the 1D column's run time).
        let s_a1 = if a == 2.0 { s } else { s.powf(a - 1.0) };
        let s_a = s_a1 * s;
        let s_b1 = s_a1 * s * s;
        let one_m = 1.0 - s;
        let (d_cement, d_marrow) = if inside {
            (
                -2.0 * one_m * (1.0 - s_a) - a * one_m * one_m * s_a1,
                b * s_b1,
            )
        } else {
            (0.0, 0.0)
        };
        RelativePermeabilities {
            cement: one_m * one_m * (1.0 - s_a),
            d_cement,
            marrow: s_b1 * s,
            d_marrow,
        }
    }

    /// dk_r^M/ds \[-\]; zero outside [0, 1].
    #[inline]
    pub fn d_kr_marrow(&self, s_m: f64) -> f64 {
        if !(0.0..=1.0).contains(&s_m) {
            return 0.0;
        }
        let b = self.b();
        b * s_m.powf(b - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn endpoints_and_lambda_two_closed_form() {
        let bc = BrooksCorey::new(2.0).unwrap();
        // Endpoints: cement fills the pores at s = 0, marrow at s = 1.
        assert_eq!(bc.kr_cement(0.0), 1.0);
        assert_eq!(bc.kr_cement(1.0), 0.0);
        assert_eq!(bc.kr_marrow(0.0), 0.0);
        assert_eq!(bc.kr_marrow(1.0), 1.0);
        // λ = 2: a = 2, b = 4. At s = 1/2: k_r^C = (1/4)(1 − 1/4) = 3/16, k_r^M = 1/16.
        assert!((bc.kr_cement(0.5) - 3.0 / 16.0).abs() <= 1e-15);
        assert!((bc.kr_marrow(0.5) - 1.0 / 16.0).abs() <= 1e-15);
        // Derivatives there: −2(1/2)(3/4) − 2(1/4)(1/2) = −1, and 4 (1/2)³ = 1/2.
        assert!((bc.d_kr_cement(0.5) + 1.0).abs() <= 1e-15);
        assert!((bc.d_kr_marrow(0.5) - 0.5).abs() <= 1e-15);
    }

    #[test]
    fn extension_outside_unit_interval_is_constant_and_finite() {
        let bc = BrooksCorey::new(0.7).unwrap();
        for s in [-1e-14, -0.3, -1e300] {
            assert_eq!(bc.kr_cement(s), 1.0);
            assert_eq!(bc.kr_marrow(s), 0.0);
            assert_eq!(bc.d_kr_cement(s), 0.0);
            assert_eq!(bc.d_kr_marrow(s), 0.0);
        }
        for s in [1.0 + 1e-14, 1.5, 1e300] {
            assert_eq!(bc.kr_cement(s), 0.0);
            assert_eq!(bc.kr_marrow(s), 1.0);
            assert_eq!(bc.d_kr_cement(s), 0.0);
            assert_eq!(bc.d_kr_marrow(s), 0.0);
        }
    }

    #[test]
    fn rejects_nonpositive_lambda_by_name() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = BrooksCorey::new(bad).unwrap_err().to_string();
            assert!(e.contains("lambda-bc"), "{e}");
        }
    }

    proptest! {
        #[test]
        fn bounded_and_monotone(lambda in 0.1f64..10.0, s1 in 0.0f64..1.0, s2 in 0.0f64..1.0) {
            let bc = BrooksCorey::new(lambda).unwrap();
            let (lo, hi) = if s1 <= s2 { (s1, s2) } else { (s2, s1) };
            for s in [lo, hi] {
                prop_assert!((0.0..=1.0).contains(&bc.kr_cement(s)));
                prop_assert!((0.0..=1.0).contains(&bc.kr_marrow(s)));
                prop_assert!(bc.d_kr_cement(s) <= 0.0);
                prop_assert!(bc.d_kr_marrow(s) >= 0.0);
            }
            prop_assert!(bc.kr_cement(lo) >= bc.kr_cement(hi));
            prop_assert!(bc.kr_marrow(lo) <= bc.kr_marrow(hi));
        }

        #[test]
        fn evaluate_equals_the_four_functions(lambda in 0.1f64..10.0, s in prop_oneof![-0.5f64..1.5, Just(0.0), Just(1.0), Just(-0.0), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]) {
            // The same formulas with s^a, s^(a−1), s^b, s^(b−1) from one power and products:
            // each differs from its own powf by a few roundings (≤ 4 ulp relative); the terms
            // are at most b ≤ 23 (λ ≥ 0.1) in size, so 1e-14 of max(1, |value|) covers them.
            let bc = BrooksCorey::new(lambda).unwrap();
            let e = bc.evaluate(s);
            for (x, y) in [
                (e.cement, bc.kr_cement(s)),
                (e.d_cement, bc.d_kr_cement(s)),
                (e.marrow, bc.kr_marrow(s)),
                (e.d_marrow, bc.d_kr_marrow(s)),
            ] {
                prop_assert!((x - y).abs() <= 1e-14 * y.abs().max(1.0), "{x} vs {y} at s = {s}, lambda = {lambda}");
            }
        }

        #[test]
        fn derivatives_match_central_differences(lambda in 0.1f64..10.0, s in 0.01f64..0.99) {
            let bc = BrooksCorey::new(lambda).unwrap();
            let h = 1e-6;
            let fd_c = (bc.kr_cement(s + h) - bc.kr_cement(s - h)) / (2.0 * h);
            let fd_m = (bc.kr_marrow(s + h) - bc.kr_marrow(s - h)) / (2.0 * h);
            // Central differences: truncation h² f'''/6 with f''' = O(b³ s^(b−3)) ≤ ~1e4 for
            // λ ≥ 0.1 on [0.01, 0.99] (b ≤ 23) → ≤ 1e-8; round-off 1e-16/h = 1e-10.
            let tol_c = 1e-7 * (1.0 + bc.d_kr_cement(s).abs());
            let tol_m = 1e-7 * (1.0 + bc.d_kr_marrow(s).abs());
            prop_assert!((fd_c - bc.d_kr_cement(s)).abs() <= tol_c, "{} vs {}", fd_c, bc.d_kr_cement(s));
            prop_assert!((fd_m - bc.d_kr_marrow(s)).abs() <= tol_m, "{} vs {}", fd_m, bc.d_kr_marrow(s));
        }
    }
}
