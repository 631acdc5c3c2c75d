//! Brooks–Corey relative permeabilities (docs/model.md §3), marrow saturation `s = s^M`:
//! `k_r^C = (1 − s)² [1 − s^((2+λ)/λ)]`, `k_r^M = s^((2+3λ)/λ)`, λ = λ_bc > 0.

use crate::scalar::Scalar;

/// Cement relative permeability `k_r^C(s^M)` \[-\].
pub fn kr_cement<T: Scalar>(s_marrow: T, lambda_bc: f64) -> T {
    let one_minus = -s_marrow + 1.0;
    one_minus.sq() * (-s_marrow.powf((2.0 + lambda_bc) / lambda_bc) + 1.0)
}

/// Marrow relative permeability `k_r^M(s^M)` \[-\].
pub fn kr_marrow<T: Scalar>(s_marrow: T, lambda_bc: f64) -> T {
    s_marrow.powf((2.0 + 3.0 * lambda_bc) / lambda_bc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;

    #[test]
    fn end_points_and_fd_derivatives() {
        // k_r^C(1) = 0, k_r^C(0) = 1; k_r^M(0) = 0, k_r^M(1) = 1 (definitions).
        assert_eq!(kr_cement(1.0, 2.0), 0.0);
        assert_eq!(kr_cement(0.0, 2.0), 1.0);
        assert_eq!(kr_marrow(0.0, 2.0), 0.0);
        assert_eq!(kr_marrow(1.0, 2.0), 1.0);
        // Hand value: λ = 2, s = 0.5: k_r^M = 0.5^4 = 0.0625; k_r^C = 0.25 (1 − 0.25) = 0.1875.
        assert!((kr_marrow(0.5, 2.0) - 0.0625).abs() < 1e-16);
        assert!((kr_cement(0.5, 2.0) - 0.1875).abs() < 1e-16);
        for lam in [0.1, 2.0, 10.0] {
            for s in [0.05, 0.5, 0.95] {
                let h = 1e-6;
                let fd_c = (kr_cement(s + h, lam) - kr_cement(s - h, lam)) / (2.0 * h);
                let fd_m = (kr_marrow(s + h, lam) - kr_marrow(s - h, lam)) / (2.0 * h);
                let ad_c = kr_cement(Dual::variable(s, 0), lam).g[0];
                let ad_m = kr_marrow(Dual::variable(s, 0), lam).g[0];
                // FD step 1e-6: error ≲ 1e-9 absolute for these O(1..100)-slope functions.
                assert!((fd_c - ad_c).abs() < 1e-7 * (1.0 + ad_c.abs()), "{lam} {s}");
                assert!((fd_m - ad_m).abs() < 1e-7 * (1.0 + ad_m.abs()), "{lam} {s}");
            }
        }
    }
}
