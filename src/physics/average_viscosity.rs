//! Average-viscosity upscaling of Eberhard et al. 2019 (Front. Phys. 7:71), as implemented in
//! docs/rheology.md §4.
//!
//! A pore is a straight capillary of characteristic radius R_char \[m\]. The local Carreau
//! viscosity μ(g(r)) is resolved across its cross-section and the Darcy-scale viscosity is its
//! area average (docs/rheology.md (2.2)):
//!
//! $$\mu_{eff} = \langle\mu\rangle(g_w) = \frac{2}{\tau_w^2}\int_0^{g_w}\tau\,\mu\,\tau'\,dg .$$
//!
//! How the wall shear rate g_w is obtained is not fixed by the readable source
//! (docs/rheology.md §4.2, ambiguity 1); the [`Variant`] switch selects:
//!
//! - **A** (default): exact capillary kinematics, the capillary carries the seepage velocity
//!   ū = |w_β| \[m/s\]: R J(g_w)/τ(g_w)³ = ū (docs/rheology.md (2.1), §4.4).
//! - **B**: self-consistent Poiseuille relation τ(g_w) = 4⟨μ⟩(g_w) ū/R.
//! - **C**: wall stress from the macroscopic gradient, τ_w = R|∇p|/2.
//!
//! The velocity is the seepage velocity, so μ_eff does not depend on n^β, k_r or K directly:
//! those partial derivatives are zero; A and B depend on |w_β| only, C on |∇p| only.
//!
//! [`AverageViscosityTable`] is the same model tabulated once per fluid (cubic Hermite in
//! ln–ln, relative error measured at construction, ≲ 4e-9 for the cement).

use super::carreau::Carreau;
use super::tube_flow::{kernel_from_mean_velocity, kernel_poiseuille_consistent, TubeKernel};
use super::upscaling::{EffectiveViscosity, PoreState, Upscaling};
use crate::error::{Error, Result};

/// How the capillary's wall shear rate is linked to the Darcy-scale state (docs/rheology.md §4.2).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Exact capillary kinematics: R J(g_w)/τ_w³ = |w_β| (docs/rheology.md §4.4).
    #[default]
    A,
    /// Self-consistent Poiseuille relation τ_w = 4⟨μ⟩(τ_w)|w_β|/R.
    B,
    /// Macroscopic gradient: τ_w = R|∇p|/2.
    C,
}

/// The Eberhard average-viscosity model with characteristic pore radius `r_char_m` \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AverageViscosity {
    /// Characteristic capillary (pore) radius R_char \[m\], > 0 (0.32 mm in the source paper).
    pub r_char_m: f64,
    /// Link between wall shear rate and Darcy-scale state.
    pub variant: Variant,
}

impl AverageViscosity {
    /// Validated constructor: `r_char_m` finite and > 0 (error names `r-char`).
    pub fn new(r_char_m: f64, variant: Variant) -> Result<Self> {
        if !(r_char_m.is_finite() && r_char_m > 0.0) {
            return Err(Error::invalid(
                "r-char",
                r_char_m,
                "a finite pore radius > 0 m",
            ));
        }
        Ok(AverageViscosity { r_char_m, variant })
    }
}

fn constant(mu: f64, shear_rate: f64) -> EffectiveViscosity {
    EffectiveViscosity {
        mu_pa_s: mu,
        shear_rate_per_s: shear_rate,
        d_mu_d_velocity: 0.0,
        d_mu_d_phase_fraction: 0.0,
        d_mu_d_kr: 0.0,
        d_mu_d_grad_p: 0.0,
    }
}

impl Upscaling for AverageViscosity {
    fn name(&self) -> &'static str {
        "average-viscosity"
    }

    /// μ_eff = ⟨μ⟩(g_w) with g_w from the [`Variant`]; `shear_rate_per_s` is g_w.
    ///
    /// Limits: a Newtonian `fluid` returns μ_0 exactly with zero derivatives; |w| → 0 (below
    /// 1e-14 R/λ, docs/rheology.md §4.4 step 1) or |∇p| → 0 (variant C) returns the plateau μ_0
    /// with zero derivative (⟨μ⟩ = μ_0 − O(ū²)); a non-finite input returns the high-shear
    /// limit μ_∞ with zero derivatives. Cost: a few closed-form evaluations, no allocation.
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        let r = self.r_char_m;
        if fluid.is_newtonian() {
            let g = match self.variant {
                Variant::A | Variant::B => 4.0 * state.seepage_velocity_m_per_s / r,
                Variant::C => 0.5 * r * state.grad_p_pa_per_m / fluid.mu_0_pa_s,
            };
            return constant(
                fluid.mu_0_pa_s,
                if g.is_finite() { g.max(0.0) } else { 0.0 },
            );
        }
        match self.variant {
            Variant::A | Variant::B => {
                let u = state.seepage_velocity_m_per_s;
                if u.is_infinite() {
                    return constant(fluid.mu_inf_pa_s, f64::INFINITY);
                }
                // Step 1 of docs/rheology.md §4.4: below this the viscosity is μ_0 to round-off.
                if u.is_nan() || u <= 1e-14 * r / fluid.lambda_s {
                    return constant(fluid.mu_0_pa_s, 0.0);
                }
                let (k, slope): (TubeKernel, f64) = match self.variant {
                    Variant::A => {
                        let k = kernel_from_mean_velocity(fluid, r, u);
                        (k, k.d_ln_mean_velocity_d_ln_wall_shear_rate())
                    }
                    _ => kernel_poiseuille_consistent(fluid, r, u),
                };
                // d⟨μ⟩/dū = (d⟨μ⟩/dg_w)/(dū/dg_w), dū/dg_w = (ū/g_w)·d ln ū/d ln g_w (docs/rheology.md §4.4 step 4;
                // for B, ū = Rτ/(4⟨μ⟩) has the slope d ln(τ/⟨μ⟩)/d ln g_w).
                let g = k.wall_shear_rate_per_s;
                let d_mu = k.d_area_mean_viscosity() * g / (u * slope);
                EffectiveViscosity {
                    mu_pa_s: k.area_mean_viscosity_pa_s,
                    shear_rate_per_s: g,
                    d_mu_d_velocity: d_mu,
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_grad_p: 0.0,
                }
            }
            Variant::C => {
                let grad_p = state.grad_p_pa_per_m;
                if grad_p.is_infinite() {
                    return constant(fluid.mu_inf_pa_s, f64::INFINITY);
                }
                if grad_p.is_nan() || grad_p <= 0.0 {
                    return constant(fluid.mu_0_pa_s, 0.0);
                }
                let tau_w = 0.5 * r * grad_p;
                let g = fluid.shear_rate_from_stress(tau_w);
                let k = TubeKernel::new(fluid, g);
                // d⟨μ⟩/d|∇p| = (d⟨μ⟩/dg_w)(dg_w/dτ_w)(dτ_w/d|∇p|) = ⟨μ⟩'/τ'(g_w) · R/2.
                let d_mu = k.d_area_mean_viscosity() / k.d_wall_shear_stress_pa_s * 0.5 * r;
                EffectiveViscosity {
                    mu_pa_s: k.area_mean_viscosity_pa_s,
                    shear_rate_per_s: g,
                    d_mu_d_velocity: 0.0,
                    d_mu_d_phase_fraction: 0.0,
                    d_mu_d_kr: 0.0,
                    d_mu_d_grad_p: d_mu,
                }
            }
        }
    }
}

/// Nodes per decade of the input of [`AverageViscosityTable`] for variants A, B (|w|) and for
/// variant C (|∇p|: τ_w spans fewer decades than g_w, d ln g_w/d ln τ_w → 1/n, so the
/// transition is sharper in ln|∇p| and needs twice the density for the same error).
const TABLE_NODES_PER_DECADE: [f64; 2] = [64.0, 128.0];

/// [`AverageViscosity`] tabulated once per fluid (docs/model.md §3: "expensive models may be
/// tabulated once per fluid, if the table's error is bounded and tested").
///
/// ln μ_eff is tabulated against x = ln(input), input = |w_β| (variants A, B) or |∇p|
/// (variant C), with the exact value and slope d ln μ/d x at nodes 64 per decade (128 for C), and
/// interpolated by cubic Hermite polynomials; the derivative returned is the interpolant's own
/// (consistent with the value, as Newton needs). The range covers λ·(Newtonian wall shear
/// rate) from 1e-4 (plateau: ⟨μ⟩/μ_0 − 1 ≈ (n−1)/4·1e-8) to 1e6 (deep power law); outside it,
/// and for any fluid other than the one tabulated, the exact model is evaluated.
///
/// Error: the cubic Hermite remainder is f⁗(ξ) s²(1−s)² h⁴/24 on an interval of width h,
/// largest at the midpoint s = ½, so the construction measures the exact-vs-table relative
/// error at every interval midpoint and reports the maximum ([`Self::max_midpoint_relative_error`]).
#[derive(Debug, Clone)]
pub struct AverageViscosityTable {
    model: AverageViscosity,
    fluid: Carreau,
    ln_x0: f64,
    h: f64,
    /// [ln μ, d ln μ/d ln input, ln g_w, d ln g_w/d ln input] at the nodes.
    nodes: Vec<[f64; 4]>,
    max_midpoint_relative_error: f64,
}

impl AverageViscosityTable {
    /// Tabulate `model` for `fluid` (≈ 640 exact evaluations at the nodes and as many at the
    /// midpoints: well under a millisecond). A Newtonian fluid gets an empty table (the exact
    /// model is already a constant).
    pub fn new(model: AverageViscosity, fluid: &Carreau) -> Result<Self> {
        let mut table = AverageViscosityTable {
            model,
            fluid: *fluid,
            ln_x0: 0.0,
            h: std::f64::consts::LN_10
                / TABLE_NODES_PER_DECADE[usize::from(model.variant == Variant::C)],
            nodes: Vec::new(),
            max_midpoint_relative_error: 0.0,
        };
        if fluid.is_newtonian() {
            return Ok(table);
        }
        let r = model.r_char_m;
        let lam = fluid.lambda_s;
        // Inputs at which λ·g_Newtonian = 1e-4 and 1e6.
        let (x_lo, x_hi) = match model.variant {
            Variant::A | Variant::B => (1e-4 * r / (4.0 * lam), 1e6 * r / (4.0 * lam)),
            Variant::C => (
                2.0 * fluid.shear_stress(1e-4 / lam) / r,
                2.0 * fluid.shear_stress(1e6 / lam) / r,
            ),
        };
        table.ln_x0 = x_lo.ln();
        let intervals = ((x_hi.ln() - table.ln_x0) / table.h).ceil() as usize;
        table.nodes = (0..=intervals)
            .map(|i| {
                let x = (table.ln_x0 + i as f64 * table.h).exp();
                let e = model.effective_viscosity(fluid, &table.state(x));
                let g = e.shear_rate_per_s;
                // d ln g_w/d ln input: 1/(d ln ū/d ln g_w) for A, 1/(d ln(τ/⟨μ⟩)/d ln g_w) for
                // B (docs/rheology.md §2.3), τ_w/(g_w τ'(g_w)) for C (τ_w ∝ |∇p|).
                let (d, dlng) = match model.variant {
                    Variant::A => (
                        e.d_mu_d_velocity,
                        1.0 / kernel_from_mean_velocity(fluid, r, x)
                            .d_ln_mean_velocity_d_ln_wall_shear_rate(),
                    ),
                    Variant::B => (
                        e.d_mu_d_velocity,
                        1.0 / kernel_poiseuille_consistent(fluid, r, x).1,
                    ),
                    Variant::C => (
                        e.d_mu_d_grad_p,
                        fluid.shear_stress(g) / (g * fluid.d_shear_stress(g)),
                    ),
                };
                [e.mu_pa_s.ln(), x * d / e.mu_pa_s, g.ln(), dlng]
            })
            .collect();
        for i in 0..intervals {
            let x = (table.ln_x0 + (i as f64 + 0.5) * table.h).exp();
            let exact = model.effective_viscosity(fluid, &table.state(x)).mu_pa_s;
            let [ln_mu, ..] = table
                .interpolate(x.ln())
                .expect("midpoint inside the table");
            let err = (ln_mu.exp() - exact).abs() / exact;
            if !err.is_finite() {
                return Err(Error::numerical(
                    "average-viscosity table",
                    format!("non-finite interpolation error at input {x:e}"),
                ));
            }
            table.max_midpoint_relative_error = table.max_midpoint_relative_error.max(err);
        }
        Ok(table)
    }

    /// Largest relative error |μ_table − μ_exact|/μ_exact found at the interval midpoints.
    pub fn max_midpoint_relative_error(&self) -> f64 {
        self.max_midpoint_relative_error
    }

    /// Number of table nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True for the empty table of a Newtonian fluid.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn state(&self, x: f64) -> PoreState {
        PoreState {
            seepage_velocity_m_per_s: x,
            phase_fraction: 1.0,
            k_r: 1.0,
            permeability_m2: 1.0,
            grad_p_pa_per_m: x,
        }
    }

    /// Cubic Hermite interpolation at t = ln(input): [ln μ, d ln μ/d t, ln g_w], None outside.
    #[inline]
    fn interpolate(&self, t: f64) -> Option<[f64; 3]> {
        let u = (t - self.ln_x0) / self.h;
        if u.is_nan() || u < 0.0 || self.nodes.len() < 2 {
            return None;
        }
        let i = (u as usize).min(self.nodes.len() - 2);
        let s = u - i as f64;
        if s > 1.0 {
            return None;
        }
        let [y0, d0, g0, dg0] = self.nodes[i];
        let [y1, d1, g1, dg1] = self.nodes[i + 1];
        let (m0, m1) = (d0 * self.h, d1 * self.h);
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let value = h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1;
        let dh00 = 6.0 * s2 - 6.0 * s;
        let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
        let dh01 = -dh00;
        let dh11 = 3.0 * s2 - 2.0 * s;
        let slope = (dh00 * y0 + dh10 * m0 + dh01 * y1 + dh11 * m1) / self.h;
        let ln_g = h00 * g0 + h10 * dg0 * self.h + h01 * g1 + h11 * dg1 * self.h;
        Some([value, slope, ln_g])
    }
}

impl Upscaling for AverageViscosityTable {
    fn name(&self) -> &'static str {
        "average-viscosity"
    }

    /// Table lookup for the tabulated fluid inside the range, exact model otherwise.
    fn effective_viscosity(&self, fluid: &Carreau, state: &PoreState) -> EffectiveViscosity {
        if *fluid != self.fluid || self.nodes.is_empty() {
            return self.model.effective_viscosity(fluid, state);
        }
        let x = match self.model.variant {
            Variant::A | Variant::B => state.seepage_velocity_m_per_s,
            Variant::C => state.grad_p_pa_per_m,
        };
        let Some([ln_mu, slope, ln_g]) = (if x > 0.0 && x.is_finite() {
            self.interpolate(x.ln())
        } else {
            None
        }) else {
            return self.model.effective_viscosity(fluid, state);
        };
        let mu = ln_mu.exp();
        let d = mu * slope / x;
        let mut e = constant(mu, ln_g.exp());
        match self.model.variant {
            Variant::A | Variant::B => e.d_mu_d_velocity = d,
            Variant::C => e.d_mu_d_grad_p = d,
        }
        e
    }

    /// The table in log space for variants A and B (μ depends on the seepage velocity alone).
    fn ln_viscosity_at_ln_seepage(&self, fluid: &Carreau, ln_w: f64) -> Option<[f64; 3]> {
        if *fluid != self.fluid || self.model.variant == Variant::C || !ln_w.is_finite() {
            return None;
        }
        self.interpolate(ln_w)
    }
}
