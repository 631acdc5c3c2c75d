//! The implicit flux–viscosity closure at a flux face (docs/model.md §3, docs/rheology.md §6).
//!
//! For a fluid β with relative permeability k_r, phase fraction n^β, intrinsic permeability K
//! and pressure-gradient magnitude G = |∇p|, the Darcy-flux magnitude |q| solves
//!
//! $$R(|q|) := |q|\,\mu_{eff}\big(|w| = |q|/n^\beta,\ n^\beta,\ k_r,\ K,\ G\big) - k_r K G = 0,$$
//!
//! and the solver then uses q = −(k_r K / μ_eff) ∇p. R is strictly increasing in |q| whenever
//! the flux–gradient map is single-valued ([`FluidLaw::check_single_valued`]); it always is
//! for the capillary-bundle models (their closure reduces to the Carreau inverse).
//!
//! **Algorithm** (`closure`): safeguarded Newton on y = ln|q| for the log residual
//! f(y) = ln(|q| μ_eff / (k_r K G)), slope df/dy = 1 + |w| ∂μ/∂|w| / μ (O(1): the local
//! power-law index of the fluid), started from the Newtonian flux k_r K G / μ_0. Every
//! evaluation updates a bracket [lo, hi] (f < 0 below, f > 0 above); a Newton step that leaves
//! the bracket is replaced by bisection once both ends are known, and unbracketed steps are
//! limited to a factor e^10 in |q|. Converged when |R|/(k_r K G) ≤ `rel_tol`, or when the
//! bracket has shrunk to a few ulps of y (the equation is then solved to machine precision
//! in |q| and model round-off dominates). No allocation.
//!
//! **Total derivatives** by implicit differentiation at the root, with R_q = μ + |w| μ_w:
//!
//! d|q|/dk_r = (K G − |q| μ_kr)/R_q,   d|q|/dG = (k_r K − |q| μ_G)/R_q,
//! d|q|/dn^β = −|q| (μ_n − |w| μ_w / n^β)/R_q,
//!
//! dμ/dk_r = μ_w (d|q|/dk_r)/n^β + μ_kr,   dμ/dG = μ_w (d|q|/dG)/n^β + μ_G,
//! dμ/dn^β = μ_w [(d|q|/dn^β)/n^β − |q|/n^β²] + μ_n,
//!
//! where μ_w, μ_n, μ_kr, μ_G are the partial derivatives returned by the upscaling model.
//!
//! **Degenerate inputs (all finite, no iteration):**
//! - Newtonian (no upscaling model, or a Newtonian Carreau law): |q| = k_r K G / μ_0 exactly,
//!   μ = μ_0, zero derivatives.
//! - n^β < `min_phase_fraction` (default 1e-12, docs/rheology.md §6 guard): the phase is absent,
//!   μ = μ_0, |q| = k_r K G / μ_0, zero derivatives.
//! - k_r = 0 or G = 0: |q| = 0 and μ = the model at |w| = 0 (the zero-velocity limit, μ_0 for
//!   every Carreau-based model); the derivatives follow from the same implicit formulas at
//!   |q| = 0 (e.g. d|q|/dG = k_r K/μ_0).

use super::carreau::Carreau;
use super::upscaling::{EffectiveViscosity, PoreState, Upscaling};
use crate::error::{Error, Result};
use std::sync::Arc;

/// A fluid's rheology as the flux closure needs it: the pore-scale Carreau law and the model
/// that upscales it. `upscaling = None` or a Newtonian `carreau` ⇒ Newtonian path (μ = μ_0).
#[derive(Debug, Clone)]
pub struct FluidLaw {
    /// Pore-scale Carreau law.
    pub carreau: Carreau,
    /// Upscaling model (None: the fluid is treated as Newtonian with μ = μ_0).
    pub upscaling: Option<Arc<dyn Upscaling>>,
}

/// Pointwise input of the closure at one flux face (SI units).
#[derive(Debug, Clone, Copy)]
pub struct ClosureInput {
    /// Relative permeability k_r^β \[-\], ≥ 0.
    pub k_r: f64,
    /// Phase fraction n^β = n^F s^β \[-\], ≥ 0.
    pub phase_fraction: f64,
    /// Intrinsic permeability K \[m²\], > 0.
    pub permeability_m2: f64,
    /// Pressure-gradient magnitude |∇p| \[Pa/m\], ≥ 0.
    pub grad_p_pa_per_m: f64,
}

/// Result of the closure: flux magnitude, viscosity and total derivatives.
#[derive(Debug, Clone, Copy)]
pub struct ClosureOutput {
    /// Darcy-flux magnitude |q| \[m/s\].
    pub darcy_flux_m_per_s: f64,
    /// Effective viscosity μ_eff at the solution \[Pa s\].
    pub mu_pa_s: f64,
    /// Shear rate the model evaluated the Carreau law at \[1/s\] (0 on the Newtonian path
    /// without a model).
    pub shear_rate_per_s: f64,
    /// Total dμ_eff/dk_r \[Pa s\].
    pub d_mu_d_kr: f64,
    /// Total dμ_eff/dn^β \[Pa s\].
    pub d_mu_d_phase_fraction: f64,
    /// Total dμ_eff/d|∇p| \[Pa s m/Pa\].
    pub d_mu_d_grad_p: f64,
    /// Number of model evaluations of the Newton loop (0 on the non-iterative paths).
    pub iterations: u32,
}

/// Tolerances of the closure iteration.
#[derive(Debug, Clone, Copy)]
pub struct ClosureParams {
    /// Relative residual |R| / (k_r K G) at which the iteration stops (default 1e-13).
    pub rel_tol: f64,
    /// Maximum number of Newton iterations before [`Error::Numerical`] (default 60).
    pub max_iterations: u32,
    /// Phase fractions below this are treated as an absent phase, μ = μ_0 (default 1e-12).
    pub min_phase_fraction: f64,
}

impl Default for ClosureParams {
    fn default() -> Self {
        ClosureParams {
            rel_tol: 1e-13,
            max_iterations: 60,
            min_phase_fraction: 1e-12,
        }
    }
}

/// Iterations of the log-space Newton (see `closure_with_guess`) before the safeguarded
/// iteration takes over (from a guess within a factor 2 of the root it needs at most six; the
/// assembly starts from the Newtonian flux, see `closure`).
const LOG_SPACE_ITERATIONS: u32 = 12;

/// Largest change of y = ln|q| per step while the root is not yet bracketed.
const MAX_UNBRACKETED_STEP: f64 = 10.0;

impl FluidLaw {
    /// A Newtonian fluid of viscosity `mu_pa_s` (> 0), no upscaling model.
    pub fn newtonian(mu_pa_s: f64) -> Result<Self> {
        Ok(FluidLaw {
            carreau: Carreau::newtonian(mu_pa_s)?,
            upscaling: None,
        })
    }

    /// A fluid with an upscaling model. A non-Newtonian `carreau` without a model is an error
    /// (it would silently be treated as Newtonian); the error names `upscaling`.
    pub fn new(carreau: Carreau, upscaling: Option<Arc<dyn Upscaling>>) -> Result<Self> {
        if upscaling.is_none() && !carreau.is_newtonian() {
            return Err(Error::invalid(
                "upscaling",
                "none",
                "an upscaling model for a non-Newtonian (shear-thinning) fluid",
            ));
        }
        Ok(FluidLaw { carreau, upscaling })
    }

    /// True when the closure takes the exact Newtonian path.
    pub fn is_newtonian(&self) -> bool {
        self.upscaling.is_none() || self.carreau.is_newtonian()
    }

    /// Name of the upscaling model, or `newtonian`.
    pub fn model_name(&self) -> &'static str {
        match &self.upscaling {
            Some(m) => m.name(),
            None => "newtonian",
        }
    }

    fn describe(&self) -> String {
        let c = &self.carreau;
        format!(
            "model {} with mu0 = {} Pa s, mu-inf = {} Pa s, lambda = {} s, n = {}",
            self.model_name(),
            c.mu_0_pa_s,
            c.mu_inf_pa_s,
            c.lambda_s,
            c.n
        )
    }

    /// Model evaluation at flux magnitude `q`.
    #[inline]
    fn eval(
        model: &dyn Upscaling,
        fluid: &Carreau,
        q: f64,
        inp: &ClosureInput,
    ) -> EffectiveViscosity {
        model.effective_viscosity(
            fluid,
            &PoreState {
                seepage_velocity_m_per_s: q / inp.phase_fraction,
                phase_fraction: inp.phase_fraction,
                k_r: inp.k_r,
                permeability_m2: inp.permeability_m2,
                grad_p_pa_per_m: inp.grad_p_pa_per_m,
            },
        )
    }

    /// Solve the closure at one flux face (see the module docs for the equation, algorithm and
    /// degenerate limits). Errors: invalid input (negative or non-finite entries, K ≤ 0) and
    /// [`Error::Numerical`] when Newton does not converge or the root has R_q ≤ 0 (the
    /// flux–gradient map is not single-valued there).
    pub fn closure(&self, input: &ClosureInput, params: &ClosureParams) -> Result<ClosureOutput> {
        self.closure_with_guess(input, params, f64::NAN)
    }

    /// [`closure`](Self::closure) started from `flux_guess_m_per_s` (e.g. the flux of the
    /// previous Newton iterate at this face) instead of the Newtonian flux k_r K G / μ_0; a
    /// guess that is not finite and > 0 falls back to the Newtonian start. Same result to the
    /// tolerance, fewer iterations when the guess is close.
    pub fn closure_with_guess(
        &self,
        input: &ClosureInput,
        params: &ClosureParams,
        flux_guess_m_per_s: f64,
    ) -> Result<ClosureOutput> {
        validate(input)?;
        let mu0 = self.carreau.mu_0_pa_s;
        let target = input.k_r * input.permeability_m2 * input.grad_p_pa_per_m;
        let model = match &self.upscaling {
            Some(m)
                if !self.carreau.is_newtonian()
                    && input.phase_fraction >= params.min_phase_fraction =>
            {
                m.as_ref()
            }
            _ => {
                return Ok(ClosureOutput {
                    darcy_flux_m_per_s: target / mu0,
                    mu_pa_s: mu0,
                    shear_rate_per_s: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_grad_p: 0.0,
                    iterations: 0,
                });
            }
        };
        let fluid = &self.carreau;
        if target == 0.0 {
            let e = Self::eval(model, fluid, 0.0, input);
            return Ok(derivatives(input, 0.0, &e, 0));
        }
        let ln_target = target.ln();
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        let mut y = if flux_guess_m_per_s.is_finite() && flux_guess_m_per_s > 0.0 {
            flux_guess_m_per_s.ln()
        } else {
            ln_target - mu0.ln()
        };
        // Log-space Newton where the model offers ln μ(ln w) (the tabulated average viscosity):
        // F(y) = y + ln μ(y − ln n^β) − ln(k_r K |∇p|) = ln(1 + rel), F' = 1 + d ln μ/d ln w
        // (> 0 on a single-valued flux map), without exp or ln per iteration. It stops at the
        // same relative tolerance; outside the table, on a non-increasing branch or without
        // convergence in `LOG_SPACE_ITERATIONS` it hands over to the safeguarded iteration
        // below from its last iterate.
        let ln_nb = input.phase_fraction.ln();
        for it in 1..=LOG_SPACE_ITERATIONS.min(params.max_iterations) {
            let Some([ln_mu, slope, ln_g]) = model.ln_viscosity_at_ln_seepage(fluid, y - ln_nb)
            else {
                break;
            };
            let f = y + ln_mu - ln_target;
            if f.abs() <= 0.5 * params.rel_tol {
                // |rel| = |e^F − 1| ≤ 1.01 |F| here; the linear-space test of the returned
                // state, with the viscosity and its derivative of this evaluation (the model's
                // contract, `Upscaling::ln_viscosity_at_ln_seepage`): a second evaluation
                // through `effective_viscosity` (a ln, a table look-up and a dynamic call) took
                // the default cement's closure from 172 to 221 ns per call.
                let q = y.exp();
                let mu = ln_mu.exp();
                let e = EffectiveViscosity {
                    mu_pa_s: mu,
                    shear_rate_per_s: ln_g.exp(),
                    d_mu_d_velocity: mu * slope / (q / input.phase_fraction),
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_grad_p: 0.0,
                };
                let rel = q * e.mu_pa_s / target - 1.0;
                if rel.abs() <= params.rel_tol {
                    return finish(self, input, q, &e, it);
                }
                break;
            }
            let d = 1.0 + slope;
            if !(d > 0.0 && d.is_finite()) {
                break;
            }
            y -= f / d;
        }
        for it in 1..=params.max_iterations {
            let q = y.exp();
            let e = Self::eval(model, fluid, q, input);
            let rel = q * e.mu_pa_s / target - 1.0;
            if !rel.is_finite() {
                return Err(Error::numerical(
                    "flux closure",
                    format!(
                        "non-finite residual at |q| = {q:e} m/s ({}, k_r = {}, n^beta = {}, K = {} m^2, |grad p| = {} Pa/m)",
                        self.describe(), input.k_r, input.phase_fraction, input.permeability_m2, input.grad_p_pa_per_m
                    ),
                ));
            }
            if rel.abs() <= params.rel_tol || hi - lo <= 4.0 * f64::EPSILON * y.abs().max(1.0) {
                return finish(self, input, q, &e, it);
            }
            if rel < 0.0 {
                lo = y;
            } else {
                hi = y;
            }
            let w = q / input.phase_fraction;
            let slope = 1.0 + w * e.d_mu_d_velocity / e.mu_pa_s;
            let f = rel.ln_1p();
            let mut y_new = if slope > 0.0 && slope.is_finite() {
                y - f / slope
            } else {
                f64::NAN
            };
            let bracketed = lo.is_finite() && hi.is_finite();
            if !(y_new > lo && y_new < hi) {
                y_new = if bracketed {
                    0.5 * (lo + hi)
                } else if rel < 0.0 {
                    y + MAX_UNBRACKETED_STEP
                } else {
                    y - MAX_UNBRACKETED_STEP
                };
            } else if !bracketed {
                y_new = y_new.clamp(y - MAX_UNBRACKETED_STEP, y + MAX_UNBRACKETED_STEP);
            }
            y = y_new;
        }
        Err(Error::numerical(
            "flux closure",
            format!(
                "no convergence in {} iterations (bracket ln|q| in [{lo}, {hi}]; {}, k_r = {}, n^beta = {}, K = {} m^2, |grad p| = {} Pa/m)",
                params.max_iterations,
                self.describe(),
                input.k_r,
                input.phase_fraction,
                input.permeability_m2,
                input.grad_p_pa_per_m
            ),
        ))
    }

    /// Check that the flux–gradient map is single-valued (docs/rheology.md §6 caveat) for the
    /// given phase state over the pressure-gradient range (G_min, G_max), 0 < G_min < G_max.
    ///
    /// Samples Φ(|q|) = |q| μ_eff(|q|/n^β, …) on a log grid of 40 points per decade (at least
    /// 64) over [k_r K G_min / μ_0, q_max], where q_max = k_r K G_max / μ_∞ for μ_∞ > 0 (every
    /// Carreau-based μ_eff lies in [μ_∞, μ_0], so all roots lie in this interval) and otherwise
    /// the first q with Φ(q) ≥ 4 k_r K G_max found by doubling. Model parameters that do not
    /// depend on q (|∇p| for variant-C-type models) are taken at G_max. Returns an
    /// [`Error::InvalidParameter`] naming the fluid parameters and the seepage-velocity range in
    /// which Φ is not strictly increasing. Newtonian fluids, k_r = 0 and absent phases pass.
    pub fn check_single_valued(
        &self,
        phase_fraction: f64,
        k_r: f64,
        permeability_m2: f64,
        grad_p_range_pa_per_m: (f64, f64),
    ) -> Result<()> {
        let (g_min, g_max) = grad_p_range_pa_per_m;
        if !(g_min.is_finite() && g_max.is_finite() && g_min > 0.0 && g_min < g_max) {
            return Err(Error::invalid(
                "grad-p-range",
                format!("({g_min}, {g_max})"),
                "0 < min < max, finite, in Pa/m",
            ));
        }
        let input = ClosureInput {
            k_r,
            phase_fraction,
            permeability_m2,
            grad_p_pa_per_m: g_max,
        };
        validate(&input)?;
        let model = match &self.upscaling {
            Some(m) if !self.carreau.is_newtonian() && k_r > 0.0 && phase_fraction > 0.0 => {
                m.as_ref()
            }
            _ => return Ok(()),
        };
        let fluid = &self.carreau;
        let kk = k_r * permeability_m2;
        let phi = |q: f64| q * Self::eval(model, fluid, q, &input).mu_pa_s;
        let q_lo = kk * g_min / fluid.mu_0_pa_s;
        let q_hi = if fluid.mu_inf_pa_s > 0.0 {
            kk * g_max / fluid.mu_inf_pa_s
        } else {
            let mut q = kk * g_max / fluid.mu_0_pa_s;
            let mut k = 0;
            while phi(q) < 4.0 * kk * g_max && k < 2000 {
                q *= 2.0;
                k += 1;
            }
            q
        };
        let decades = (q_hi / q_lo).log10().max(0.0);
        let count = ((40.0 * decades).ceil() as usize).max(64);
        let (l0, l1) = (q_lo.ln(), q_hi.ln());
        let q_at = |i: usize| (l0 + (l1 - l0) * i as f64 / (count - 1) as f64).exp();
        let mut prev = phi(q_at(0));
        let mut bad: Option<(f64, f64)> = None;
        for i in 1..count {
            let q = q_at(i);
            let cur = phi(q);
            if cur.is_nan() || cur <= prev {
                let start = q_at(i - 1);
                bad = Some(match bad {
                    Some((a, _)) => (a, q),
                    None => (start, q),
                });
            } else if bad.is_some() {
                break;
            }
            prev = cur;
        }
        match bad {
            None => Ok(()),
            Some((a, b)) => Err(Error::invalid(
                "fluid",
                self.describe(),
                format!(
                    "a single-valued flux-gradient map: |q| mu_eff(|q|) is not increasing for seepage velocities |w| in [{:e}, {:e}] m/s (n^beta = {phase_fraction}, k_r = {k_r}, K = {permeability_m2:e} m^2, |grad p| in [{g_min:e}, {g_max:e}] Pa/m); use another upscaling model or less extreme shear thinning",
                    a / phase_fraction,
                    b / phase_fraction
                ),
            )),
        }
    }
}

/// Input validation: finite, k_r ≥ 0, n^β ≥ 0, K > 0, G ≥ 0.
fn validate(inp: &ClosureInput) -> Result<()> {
    if !(inp.k_r.is_finite() && inp.k_r >= 0.0) {
        return Err(Error::invalid(
            "k_r",
            inp.k_r,
            "a finite relative permeability >= 0",
        ));
    }
    if !(inp.phase_fraction.is_finite() && inp.phase_fraction >= 0.0) {
        return Err(Error::invalid(
            "phase_fraction",
            inp.phase_fraction,
            "a finite volume fraction >= 0",
        ));
    }
    if !(inp.permeability_m2.is_finite() && inp.permeability_m2 > 0.0) {
        return Err(Error::invalid(
            "permeability_m2",
            inp.permeability_m2,
            "a finite permeability > 0 m^2",
        ));
    }
    if !(inp.grad_p_pa_per_m.is_finite() && inp.grad_p_pa_per_m >= 0.0) {
        return Err(Error::invalid(
            "grad_p_pa_per_m",
            inp.grad_p_pa_per_m,
            "a finite pressure-gradient magnitude >= 0 Pa/m",
        ));
    }
    Ok(())
}

/// Check R_q > 0 at the root and assemble the output.
#[inline]
fn finish(
    law: &FluidLaw,
    inp: &ClosureInput,
    q: f64,
    e: &EffectiveViscosity,
    it: u32,
) -> Result<ClosureOutput> {
    let w = q / inp.phase_fraction;
    let r_q = e.mu_pa_s + w * e.d_mu_d_velocity;
    if r_q.is_nan() || r_q <= 0.0 {
        return Err(Error::numerical(
            "flux closure",
            format!(
                "root at |q| = {q:e} m/s is on a decreasing branch of |q| mu_eff (dR/d|q| = {r_q:e}): the flux-gradient map is not single-valued ({})",
                law.describe()
            ),
        ));
    }
    Ok(derivatives(inp, q, e, it))
}

/// Implicit differentiation at the root |q| (module docs).
#[inline]
fn derivatives(inp: &ClosureInput, q: f64, e: &EffectiveViscosity, it: u32) -> ClosureOutput {
    let nb = inp.phase_fraction;
    let w = q / nb;
    let kk = inp.k_r * inp.permeability_m2;
    let r_q = e.mu_pa_s + w * e.d_mu_d_velocity;
    let dq_dkr = (inp.permeability_m2 * inp.grad_p_pa_per_m - q * e.d_mu_d_kr) / r_q;
    let dq_dg = (kk - q * e.d_mu_d_grad_p) / r_q;
    let dq_dn = -q * (e.d_mu_d_phase_fraction - w * e.d_mu_d_velocity / nb) / r_q;
    ClosureOutput {
        darcy_flux_m_per_s: q,
        mu_pa_s: e.mu_pa_s,
        shear_rate_per_s: e.shear_rate_per_s,
        d_mu_d_kr: e.d_mu_d_velocity * dq_dkr / nb + e.d_mu_d_kr,
        d_mu_d_phase_fraction: e.d_mu_d_velocity * (dq_dn / nb - w / nb) + e.d_mu_d_phase_fraction,
        d_mu_d_grad_p: e.d_mu_d_velocity * dq_dg / nb + e.d_mu_d_grad_p,
        iterations: it,
    }
}
