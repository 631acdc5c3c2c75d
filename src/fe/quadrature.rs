//! Gauss–Legendre rules on the reference interval `[0, 1]` and their tensor products on `[0, 1]³`.
//!
//! An n-point rule integrates polynomials of degree ≤ 2n − 1 exactly (Abramowitz & Stegun 25.4.29,
//! nodes and weights mapped from `[−1, 1]` by `ξ = (t + 1)/2`, `w = w_t / 2`).

use crate::error::{Error, Result};

/// Nodes and weights of the n-point Gauss–Legendre rule on `[0, 1]` (n = 1..=4).
pub fn gauss_legendre_01(n: usize) -> Result<Vec<(f64, f64)>> {
    let on_pm1: Vec<(f64, f64)> = match n {
        1 => vec![(0.0, 2.0)],
        2 => {
            let t = 1.0 / 3f64.sqrt();
            vec![(-t, 1.0), (t, 1.0)]
        }
        3 => {
            let t = (3.0f64 / 5.0).sqrt();
            vec![(-t, 5.0 / 9.0), (0.0, 8.0 / 9.0), (t, 5.0 / 9.0)]
        }
        4 => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            vec![(-b, wb), (-a, wa), (a, wa), (b, wb)]
        }
        _ => {
            return Err(Error::invalid(
                "points_per_direction",
                n,
                "1, 2, 3 or 4 Gauss points per direction",
            ))
        }
    };
    Ok(on_pm1
        .into_iter()
        .map(|(t, w)| (0.5 * (t + 1.0), 0.5 * w))
        .collect())
}

/// Tensor-product rule on `[0, 1]³`: points `ξ` and weights (summing to 1), ξ fastest.
pub fn gauss_legendre_cube(n: usize) -> Result<Vec<([f64; 3], f64)>> {
    let g = gauss_legendre_01(n)?;
    let mut out = Vec::with_capacity(n * n * n);
    for &(z, wz) in &g {
        for &(y, wy) in &g {
            for &(x, wx) in &g {
                out.push(([x, y, z], wx * wy * wz));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_degree_2n_minus_1() {
        // ∫_0^1 ξ^p dξ = 1/(p+1): exact for p ≤ 2n−1, not for p = 2n.
        for n in 1..=4 {
            let g = gauss_legendre_01(n).unwrap();
            for p in 0..=(2 * n) {
                let q: f64 = g.iter().map(|&(x, w)| w * x.powi(p as i32)).sum();
                let err = (q - 1.0 / (p as f64 + 1.0)).abs();
                if p < 2 * n {
                    assert!(err < 1e-15, "n={n} p={p} err={err}");
                } else {
                    assert!(err > 1e-6, "n={n} p={p} should not be exact");
                }
            }
        }
        assert!(gauss_legendre_01(5)
            .unwrap_err()
            .to_string()
            .contains("points_per_direction"));
    }
}
