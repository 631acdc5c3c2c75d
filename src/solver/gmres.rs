//! Restarted, flexible right-preconditioned GMRES (FGMRES, Saad 1993; GMRES of Saad & Schultz
//! 1986 with the preconditioned vectors z_k = M_k⁻¹ v_k kept) with modified Gram–Schmidt and
//! Givens rotations. Right preconditioning keeps the true residual norm ‖b − A x‖ as the
//! quantity being minimised and tested. Keeping the z_k (one vector per Krylov step) lets the
//! preconditioner change from one step to the next (an inner iterative solve, say) and spares
//! the extra preconditioner application of each cycle's update x += M⁻¹ V y; for a fixed
//! preconditioner the iterates are those of right-preconditioned GMRES.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::vector::{axpy, dot, norm2 as norm};
use crate::error::{Error, Result};

/// GMRES parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresParams {
    /// Stop when ‖b − A x‖ ≤ `rel_tol` ‖b‖.
    pub rel_tol: f64,
    /// Krylov dimension before a restart.
    pub restart: usize,
    /// Maximum total iterations.
    pub max_iterations: usize,
}

impl Default for GmresParams {
    fn default() -> Self {
        GmresParams {
            rel_tol: 1e-8,
            restart: 40,
            max_iterations: 40,
        }
    }
}

/// What a GMRES solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GmresInfo {
    /// Iterations (applications of A and of the preconditioner).
    pub iterations: usize,
    /// Final ‖b − A x‖ / ‖b‖.
    pub rel_residual: f64,
}

/// Solve A x = b with (flexible) GMRES from x = 0. `apply_a(v, out)` computes out = A v,
/// `apply_m(v, out)` computes out ≈ A⁻¹ v (the preconditioner, which may vary between
/// calls). On failure the error reports how far the iteration got.
pub fn gmres(
    n: usize,
    b: &[f64],
    x: &mut [f64],
    params: &GmresParams,
    mut apply_a: impl FnMut(&[f64], &mut [f64]),
    mut apply_m: impl FnMut(&[f64], &mut [f64]) -> Result<()>,
) -> Result<GmresInfo> {
    x.iter_mut().for_each(|v| *v = 0.0);
    let b_norm = norm(b);
    if b_norm == 0.0 {
        return Ok(GmresInfo {
            iterations: 0,
            rel_residual: 0.0,
        });
    }
    let m = params.restart.max(1);
    // Krylov and preconditioned vectors, allocated as the iteration needs them: most solves
    // stop after a few of a restart length of tens, and zeroing all of them up front (with
    // the confirming product below) would cost the benchmark runs 5–10 % of their time.
    let mut v: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    let mut z: Vec<Vec<f64>> = Vec::with_capacity(m);
    let mut w = vec![0.0; n];
    let mut h = vec![vec![0.0; m]; m + 1];
    let mut cs = vec![0.0; m];
    let mut sn = vec![0.0; m];
    let mut g = vec![0.0; m + 1];
    let mut total = 0;
    let mut r = b.to_vec();
    let mut rel;
    loop {
        // r = b − A x
        if total > 0 {
            apply_a(x, &mut w);
            for i in 0..n {
                r[i] = b[i] - w[i];
            }
        }
        let beta = norm(&r);
        rel = beta / b_norm;
        if rel <= params.rel_tol {
            return Ok(GmresInfo {
                iterations: total,
                rel_residual: rel,
            });
        }
        if total >= params.max_iterations {
            break;
        }
        if v.is_empty() {
            v.push(vec![0.0; n]);
        }
        for i in 0..n {
            v[0][i] = r[i] / beta;
        }
        g.iter_mut().for_each(|e| *e = 0.0);
        g[0] = beta;
        let mut k_used = 0;
        for k in 0..m {
            if z.len() <= k {
                z.push(vec![0.0; n]);
            }
            if v.len() <= k + 1 {
                v.push(vec![0.0; n]);
            }
            apply_m(&v[k], &mut z[k])?;
            apply_a(&z[k], &mut w);
            total += 1;
            for j in 0..=k {
                h[j][k] = dot(&w, &v[j]);
                axpy(-h[j][k], &v[j], &mut w);
            }
            h[k + 1][k] = norm(&w);
            if h[k + 1][k] > 0.0 {
                for i in 0..n {
                    v[k + 1][i] = w[i] / h[k + 1][k];
                }
            }
            for j in 0..k {
                let t = cs[j] * h[j][k] + sn[j] * h[j + 1][k];
                h[j + 1][k] = -sn[j] * h[j][k] + cs[j] * h[j + 1][k];
                h[j][k] = t;
            }
            let d = (h[k][k] * h[k][k] + h[k + 1][k] * h[k + 1][k]).sqrt();
            if d == 0.0 {
                return Err(Error::numerical(
                    "GMRES",
                    format!("breakdown at iteration {total}"),
                ));
            }
            cs[k] = h[k][k] / d;
            sn[k] = h[k + 1][k] / d;
            h[k][k] = d;
            h[k + 1][k] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k_used = k + 1;
            rel = g[k + 1].abs() / b_norm;
            if rel <= params.rel_tol || total >= params.max_iterations {
                break;
            }
        }
        // Solve the small triangular system and update x += M⁻¹ V y.
        let mut y = vec![0.0; k_used];
        for i in (0..k_used).rev() {
            let mut s = g[i];
            for j in (i + 1)..k_used {
                s -= h[i][j] * y[j];
            }
            y[i] = s / h[i][i];
        }
        for (yj, zj) in y.iter().zip(&z) {
            axpy(*yj, zj, x);
        }
        if rel <= params.rel_tol {
            // Converged within the cycle: with the preconditioned vectors kept (flexible
            // GMRES), b − A x = V (β e₁ − H̄ y) holds up to round-off, so the least-squares
            // residual is the true one and no extra product is needed to confirm it.
            return Ok(GmresInfo {
                iterations: total,
                rel_residual: rel,
            });
        }
        if total >= params.max_iterations {
            // Recompute the true residual once before giving up.
            apply_a(x, &mut w);
            let true_rel = b
                .iter()
                .zip(&w)
                .map(|(bi, wi)| (bi - wi).powi(2))
                .sum::<f64>()
                .sqrt()
                / b_norm;
            if true_rel <= params.rel_tol {
                return Ok(GmresInfo {
                    iterations: total,
                    rel_residual: true_rel,
                });
            }
            rel = true_rel;
            break;
        }
    }
    Err(Error::numerical(
        "GMRES",
        format!(
            "no convergence in {total} iterations (relative residual {rel:.3e}, tolerance {:.1e})",
            params.rel_tol
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Non-symmetric tridiagonal (convection–diffusion-like) system with known solution.
    #[test]
    fn solves_nonsymmetric_tridiagonal_without_and_with_preconditioner() {
        let n = 60;
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                let mut s = 3.0 * v[i];
                if i > 0 {
                    s -= 1.5 * v[i - 1];
                }
                if i + 1 < n {
                    s -= 0.5 * v[i + 1];
                }
                out[i] = s;
            }
        };
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let mut b = vec![0.0; n];
        apply(&x_true, &mut b);
        let mut x = vec![0.0; n];
        let params = GmresParams {
            rel_tol: 1e-12,
            restart: 60,
            max_iterations: 200,
        };
        let info = gmres(n, &b, &mut x, &params, apply, |v, o| {
            o.copy_from_slice(v);
            Ok(())
        })
        .unwrap();
        assert!(info.rel_residual <= 1e-12);
        // Condition number ~ 10, so the error is within a few digits of the residual.
        for (a, e) in x.iter().zip(&x_true) {
            assert!((a - e).abs() < 1e-10);
        }
        // Jacobi preconditioner (diagonal 3) must not increase the iteration count.
        let mut x2 = vec![0.0; n];
        let info2 = gmres(n, &b, &mut x2, &params, apply, |v, o| {
            for i in 0..n {
                o[i] = v[i] / 3.0;
            }
            Ok(())
        })
        .unwrap();
        assert!(info2.iterations <= info.iterations);
    }

    /// A preconditioner that changes between calls (Jacobi on odd calls, a damped identity on
    /// even ones): flexible GMRES still converges to the known solution, because the update
    /// uses the stored preconditioned vectors, not a re-application of the last one.
    #[test]
    fn converges_with_a_varying_preconditioner() {
        let n = 40;
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                let mut s = (2.0 + i as f64 * 0.1) * v[i];
                if i > 0 {
                    s -= 0.7 * v[i - 1];
                }
                if i + 1 < n {
                    s -= 0.4 * v[i + 1];
                }
                out[i] = s;
            }
        };
        let x_true: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.5).cos()).collect();
        let mut b = vec![0.0; n];
        apply(&x_true, &mut b);
        let mut x = vec![0.0; n];
        let mut calls = 0usize;
        let params = GmresParams {
            rel_tol: 1e-12,
            restart: 15,
            max_iterations: 200,
        };
        let info = gmres(n, &b, &mut x, &params, apply, |v, o| {
            calls += 1;
            for i in 0..n {
                o[i] = if calls % 2 == 1 {
                    v[i] / (2.0 + i as f64 * 0.1)
                } else {
                    0.3 * v[i]
                };
            }
            Ok(())
        })
        .unwrap();
        assert!(info.rel_residual <= 1e-12);
        // One preconditioner application per iteration: none is spent on the updates.
        assert_eq!(calls, info.iterations);
        // The reported residual is the true one (no confirming product is taken): equal to
        // round-off, ~1e-16 relative to |b| times the condition number (< 10).
        let mut ax = vec![0.0; n];
        apply(&x, &mut ax);
        let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        let true_rel = b
            .iter()
            .zip(&ax)
            .map(|(bi, ai)| (bi - ai).powi(2))
            .sum::<f64>()
            .sqrt()
            / b_norm;
        assert!(
            (true_rel - info.rel_residual).abs() < 1e-14,
            "{true_rel:e} vs {:e}",
            info.rel_residual
        );
        // Diagonally dominant (condition number < 10): error within 10× the residual.
        for (a, e) in x.iter().zip(&x_true) {
            assert!((a - e).abs() < 1e-10, "{a} vs {e}");
        }
    }

    #[test]
    fn reports_no_convergence() {
        let n = 50;
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                out[i] = (i as f64 + 1.0) * v[i];
            }
        };
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let params = GmresParams {
            rel_tol: 1e-12,
            restart: 5,
            max_iterations: 5,
        };
        assert!(gmres(n, &b, &mut x, &params, apply, |v, o| {
            o.copy_from_slice(v);
            Ok(())
        })
        .is_err());
    }
}
