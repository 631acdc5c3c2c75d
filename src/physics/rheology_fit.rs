//! Fit of the Carreau time constant λ_rh and index n_rh to two measured tube-flow points
//! (docs/model.md §6: the cement's λ_rh, n_rh were obtained by fitting the Carreau tube-flow solution
//! to the pressures measured without foam at 0.1 and 0.4 ml/s, μ_0 and μ_∞ fixed).
//!
//! Given a pipe (radius R, length L), μ_0, μ_∞ and two points (Q_i \[m³/s\], Δp_i \[Pa\]), solve
//!
//! r_i(λ, n) = ln Δp_model(Q_i; μ_0, μ_∞, λ, n) − ln Δp_i = 0,  i = 1, 2,
//!
//! with Δp_model the inverse pipe relation of docs/rheology.md §3.1 ([`Pipe::pressure_drop`]).
//! Unknowns are reparametrised as x = (ln λ, z), n = 1/(1 + e^(−z)), which keeps λ > 0 and
//! 0 < n < 1 without constraints and balances the Jacobian columns. Newton with a central
//! finite-difference Jacobian (step 1e-6: Jacobian error ~1e-10, so the convergence stays
//! quadratic to the residual's round-off) and a backtracking line search on ½|r|².
//!
//! Before iterating, the data are checked for what a shear-thinning Carreau law can produce:
//! each Δp_i strictly between the Hagen–Poiseuille drops at μ_∞ and at μ_0, Δp rising with Q,
//! and a log–log secant slope ln(Δp₂/Δp₁)/ln(Q₂/Q₁) in (0, 1).

use super::carreau::Carreau;
use super::tube_flow::Pipe;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// One measured tube-flow point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TubeFlowPoint {
    /// Volume flow rate Q \[m³/s\], > 0.
    pub flow_rate_m3_per_s: f64,
    /// Pressure drop Δp over the pipe \[Pa\], > 0.
    pub pressure_drop_pa: f64,
}

/// Stopping rules of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Converged when max_i |ln Δp_model,i − ln Δp_i| ≤ this \[-\].
    pub tolerance: f64,
    /// Newton iterations before giving up.
    pub max_iterations: usize,
}

impl Default for FitParams {
    /// Tolerance 1e-13 on the log residuals (the model Δp is accurate to ~1e-15), 100 iterations.
    fn default() -> Self {
        FitParams {
            tolerance: 1e-13,
            max_iterations: 100,
        }
    }
}

/// What the fit did.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FitInfo {
    /// Newton iterations taken.
    pub iterations: usize,
    /// Final max_i |ln Δp_model,i − ln Δp_i| \[-\].
    pub residual: f64,
}

/// Result of [`fit_rheology`]: the fitted law (μ_0, μ_∞ as given) and the iteration record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RheologyFit {
    /// Fitted Carreau law.
    pub fluid: Carreau,
    /// Iteration record.
    pub info: FitInfo,
}

fn law(mu_0: f64, mu_inf: f64, x: [f64; 2]) -> Carreau {
    Carreau {
        mu_0_pa_s: mu_0,
        mu_inf_pa_s: mu_inf,
        lambda_s: x[0].exp(),
        n: 1.0 / (1.0 + (-x[1]).exp()),
    }
}

fn check_point(i: usize, p: &TubeFlowPoint) -> Result<()> {
    let q = p.flow_rate_m3_per_s;
    let dp = p.pressure_drop_pa;
    if !(q.is_finite() && q > 0.0) {
        return Err(Error::invalid(
            format!("point {i} flow rate"),
            q,
            "a finite flow rate > 0 m^3/s",
        ));
    }
    if !(dp.is_finite() && dp > 0.0) {
        return Err(Error::invalid(
            format!("point {i} pressure drop"),
            dp,
            "a finite pressure drop > 0 Pa",
        ));
    }
    Ok(())
}

/// Fit λ_rh and n_rh of a Carreau law with the given μ_0, μ_∞ \[Pa s\] to two (Q, Δp) points
/// measured through `pipe` (see the module documentation for the method).
///
/// Errors: invalid parameters or points (named, with value and range), data that no
/// shear-thinning Carreau law with these μ_0, μ_∞ can produce (`Error::InvalidParameter` naming
/// the point), or no convergence (`Error::Numerical` with iterations, residual and last iterate).
pub fn fit_rheology(
    pipe: &Pipe,
    mu_0_pa_s: f64,
    mu_inf_pa_s: f64,
    points: [TubeFlowPoint; 2],
    params: &FitParams,
) -> Result<RheologyFit> {
    let pipe = Pipe::new(pipe.radius_m, pipe.length_m)?;
    Carreau::new(mu_0_pa_s, mu_inf_pa_s, 1.0, 0.5)?;
    if mu_inf_pa_s >= mu_0_pa_s {
        return Err(Error::invalid(
            "mu-inf",
            mu_inf_pa_s,
            format!("a viscosity < mu0 = {mu_0_pa_s} Pa s (a shear-thinning law to fit)"),
        ));
    }
    check_point(1, &points[0])?;
    check_point(2, &points[1])?;
    let mut pts = points;
    if pts[0].flow_rate_m3_per_s > pts[1].flow_rate_m3_per_s {
        pts.swap(0, 1);
    }
    let (q1, q2) = (pts[0].flow_rate_m3_per_s, pts[1].flow_rate_m3_per_s);
    let (dp1, dp2) = (pts[0].pressure_drop_pa, pts[1].pressure_drop_pa);
    if q2 <= q1 * (1.0 + 1e-9) {
        return Err(Error::invalid(
            "point 2 flow rate",
            points[1].flow_rate_m3_per_s,
            format!(
                "a flow rate different from point 1 ({} m^3/s): two distinct flow rates are needed",
                points[0].flow_rate_m3_per_s
            ),
        ));
    }
    // Hagen–Poiseuille bounds: a shear-thinning law has μ_∞ ≤ μ ≤ μ_0 everywhere.
    let r4 = pipe.radius_m.powi(4);
    let hp = |mu: f64, q: f64| 8.0 * mu * pipe.length_m * q / (PI * r4);
    for (i, p) in points.iter().enumerate() {
        let lo = hp(mu_inf_pa_s, p.flow_rate_m3_per_s);
        let hi = hp(mu_0_pa_s, p.flow_rate_m3_per_s);
        if !(p.pressure_drop_pa > lo && p.pressure_drop_pa < hi) {
            return Err(Error::invalid(
                format!("point {} pressure drop", i + 1),
                p.pressure_drop_pa,
                format!(
                    "a pressure drop strictly between the Newtonian drops at mu-inf and mu0, \
                     ({lo:.6e}, {hi:.6e}) Pa, for a Carreau law to fit"
                ),
            ));
        }
    }
    let slope = (dp2 / dp1).ln() / (q2 / q1).ln();
    if !(slope > 0.0 && slope < 1.0) {
        return Err(Error::invalid(
            "point",
            format!("slope d ln(dp)/d ln(Q) = {slope:.6}"),
            "a pressure drop rising less than proportionally with the flow rate (log-log \
             slope in (0, 1)) for a shear-thinning Carreau law to fit",
        ));
    }

    // Initial guess: power-law reading of the higher-rate point. n₀ = secant slope; from
    // τ_w = RΔp/(2L) and the Rabinowitsch wall rate g_w = (3n+1)/(4n)·4ū/R, the wall viscosity
    // μ_w = τ_w/g_w ≈ μ_∞ + D(λg_w)^(n−1) gives λ₀.
    let n0 = slope.clamp(0.02, 0.98);
    let u2 = q2 / (PI * pipe.radius_m * pipe.radius_m);
    let g2 = (3.0 * n0 + 1.0) / (4.0 * n0) * 4.0 * u2 / pipe.radius_m;
    let mu_w = pipe.radius_m * dp2 / (2.0 * pipe.length_m) / g2;
    let ratio = ((mu_w - mu_inf_pa_s) / (mu_0_pa_s - mu_inf_pa_s)).clamp(1e-12, 0.5);
    let lambda0 = ratio.powf(1.0 / (n0 - 1.0)) / g2;
    let mut x = [lambda0.ln(), (n0 / (1.0 - n0)).ln()];

    let targets = [dp1.ln(), dp2.ln()];
    let flows = [q1, q2];
    let residual = |x: [f64; 2]| -> Result<[f64; 2]> {
        let f = law(mu_0_pa_s, mu_inf_pa_s, x);
        let mut r = [0.0; 2];
        for i in 0..2 {
            r[i] = pipe.pressure_drop(&f, flows[i])?.ln() - targets[i];
        }
        Ok(r)
    };
    let norm = |r: [f64; 2]| r[0].abs().max(r[1].abs());
    let failure = |it: usize, r: [f64; 2], x: [f64; 2], why: &str| {
        let f = law(mu_0_pa_s, mu_inf_pa_s, x);
        Error::numerical(
            "rheology fit",
            format!(
                "{why} after {it} Newton iterations: max |ln dp residual| = {:.3e} at \
                 lambda = {:.6e} s, n = {:.6}; the two points cannot be fitted by a Carreau \
                 law with mu0 = {mu_0_pa_s} Pa s, mu-inf = {mu_inf_pa_s} Pa s",
                norm(r),
                f.lambda_s,
                f.n
            ),
        )
    };

    let mut r = residual(x)?;
    for it in 0..=params.max_iterations {
        if norm(r) <= params.tolerance {
            return Ok(RheologyFit {
                fluid: law(mu_0_pa_s, mu_inf_pa_s, x),
                info: FitInfo {
                    iterations: it,
                    residual: norm(r),
                },
            });
        }
        if it == params.max_iterations {
            return Err(failure(it, r, x, "no convergence"));
        }
        // Central-difference Jacobian ∂r_i/∂x_j.
        let h = 1e-6;
        let mut jac = [[0.0; 2]; 2];
        for j in 0..2 {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let (rp, rm) = (residual(xp)?, residual(xm)?);
            for i in 0..2 {
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        let scale = (jac[0][0].abs() + jac[0][1].abs()) * (jac[1][0].abs() + jac[1][1].abs());
        if det.is_nan() || det.abs() <= 1e-14 * scale {
            return Err(failure(
                it,
                r,
                x,
                "singular Jacobian (the points do not determine lambda and n; both on the \
                 Newtonian plateau?)",
            ));
        }
        let mut dx = [
            -(jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
            -(-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
        ];
        // Cap the step: at most a factor e⁴ in λ and 4 in z per iteration.
        let cap = (dx[0].abs() / 4.0).max(dx[1].abs() / 4.0).max(1.0);
        dx = [dx[0] / cap, dx[1] / cap];
        // Backtracking line search on ½|r|² (Armijo with c = 1e-4).
        let f0 = r[0] * r[0] + r[1] * r[1];
        let mut alpha = 1.0;
        loop {
            let xt = [x[0] + alpha * dx[0], x[1] + alpha * dx[1]];
            let rt = residual(xt)?;
            let ft = rt[0] * rt[0] + rt[1] * rt[1];
            if ft <= (1.0 - 1e-4 * alpha) * f0 {
                x = xt;
                r = rt;
                break;
            }
            alpha *= 0.5;
            if alpha < 1e-10 {
                return Err(failure(it, r, x, "line search stalled"));
            }
        }
        if x[0].abs() > 60.0 || x[1].abs() > 40.0 {
            return Err(failure(it + 1, r, x, "parameters ran off to a limit"));
        }
    }
    unreachable!("the loop returns at it == max_iterations")
}
