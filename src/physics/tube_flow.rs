//! Steady, fully developed, inertia-free flow of a Carreau fluid in a straight circular pipe
//! and in a thin slit (docs/rheology.md §2, §3; Sochi 2015, Rheol Acta 54:745, derived along the
//! Weissenberg–Rabinowitsch–Mooney route).
//!
//! **Pipe kernel** (docs/rheology.md §2). The shear stress is linear in the radius,
//! τ(r) = τ_w r/R with τ_w = R G/2 (G = Δp/L > 0 the axial pressure gradient \[Pa/m\]). With the
//! wall shear rate g_w \[1/s\] defined by τ(g_w) = τ_w,
//!
//! - mean velocity (2.1): ū = R J(g_w)/τ_w³, J(g_w) = ∫₀^{g_w} τ(g)² g τ'(g) dg \[Pa³/s\];
//! - area-averaged viscosity (2.2): ⟨μ⟩ = (2/τ_w²) ∫₀^{g_w} τ μ τ' dg \[Pa s\];
//! - flow rate Q = π R² ū \[m³/s\]; apparent viscosity μ_app = τ_w R/(4ū).
//!
//! Both integrals have closed forms (2.3)/(2.4) in s = 1 + λ²g² (the 7-term table of docs/rheology.md §2.2),
//! evaluated with P_p(s) = L·exprel((p+1)L), L = ln(1+λ²g²) (docs/rheology.md §2.4). The difference K2 − K1 in
//! J loses ≈ 1e-16/(λg_w)² relative, so for λg_w < 0.1 both integrals are instead computed by
//! a 10-point Gauss–Legendre rule on [0, g_w] (integrands analytic, nearest singularity at
//! g = ±i/λ, at least 10 g_w away: error far below round-off). A Newtonian law takes the
//! exact shortcut J = μ_0³ g_w⁴/4, ⟨μ⟩ = μ_0.
//!
//! **Slit** (docs/rheology.md §3.3): τ_w = B G, flow per unit width
//! q = (2B²/τ_w²) ∫₀^{g_w} g² μ τ' dg \[m²/s\], by log-split Gauss–Legendre quadrature.
//!
//! All quantities are SI: m, s, Pa, Pa s, m³/s.

use super::carreau::Carreau;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Positive nodes of the 10-point Gauss–Legendre rule on [−1, 1] (the rule is symmetric;
/// digits as tabulated, rounded to f64 by the compiler).
#[allow(clippy::excessive_precision)]
const GL10_X: [f64; 5] = [
    0.148_874_338_981_631_210_9,
    0.433_395_394_129_247_190_8,
    0.679_409_568_299_024_406_2,
    0.865_063_366_688_984_510_7,
    0.973_906_528_517_171_720_1,
];
/// Weights belonging to [`GL10_X`].
#[allow(clippy::excessive_precision)]
const GL10_W: [f64; 5] = [
    0.295_524_224_714_752_870_2,
    0.269_266_719_309_996_355_1,
    0.219_086_362_515_982_044_0,
    0.149_451_349_150_580_593_1,
    0.066_671_344_308_688_137_6,
];

/// 10-point Gauss–Legendre quadrature of `f` over [a, b].
#[inline]
fn gauss_legendre_10(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let mut sum = 0.0;
    for k in 0..5 {
        let dx = h * GL10_X[k];
        sum += GL10_W[k] * (f(c - dx) + f(c + dx));
    }
    sum * h
}

/// exprel(x) = (eˣ − 1)/x, with the series 1 + x/2 + x²/6 for |x| < 1e-5 (docs/rheology.md §2.4).
#[inline]
fn exprel(x: f64) -> f64 {
    if x.abs() < 1e-5 {
        1.0 + x * (0.5 + x / 6.0)
    } else {
        x.exp_m1() / x
    }
}

/// E(a) = ∫₁^s t^(a−1) dt = (s^a − 1)/a = L·exprel(aL), L = ln s (→ L as a → 0).
#[inline]
fn e_int(a: f64, l: f64) -> f64 {
    l * exprel(a * l)
}

/// The pipe integrals of a Carreau fluid at one wall shear rate (docs/rheology.md §2).
///
/// Everything the pipe relations, the average-viscosity model and their derivatives need,
/// from one evaluation of the closed forms (or of the quadrature / plateau series).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeKernel {
    /// Wall shear rate g_w \[1/s\].
    pub wall_shear_rate_per_s: f64,
    /// Wall shear stress τ_w = τ(g_w) \[Pa\].
    pub wall_shear_stress_pa: f64,
    /// τ'(g_w) = dτ/dg at the wall \[Pa s\].
    pub d_wall_shear_stress_pa_s: f64,
    /// Local viscosity at the wall μ(g_w) \[Pa s\].
    pub wall_viscosity_pa_s: f64,
    /// ū/R = J(g_w)/τ_w³ \[1/s\] (2.1), computed without forming J (no underflow at tiny g_w).
    pub mean_velocity_per_radius_per_s: f64,
    /// Area-averaged viscosity ⟨μ⟩(g_w) \[Pa s\] (2.2)/(2.4).
    pub area_mean_viscosity_pa_s: f64,
    /// μ(g_w) − ⟨μ⟩ \[Pa s\], computed without cancellation on the plateau (≤ 0).
    wall_minus_mean_pa_s: f64,
}

/// Below this λg_w the plateau series of [`integrals`] is used (truncation O((λg_w)⁶) ≲ 1e-18).
const SERIES_MAX_LAMBDA_G: f64 = 1e-3;
/// From this λg_w on the closed forms (2.3)/(2.4) are used (docs/rheology.md §2.4).
const CLOSED_FORM_MIN_LAMBDA_G: f64 = 0.1;

/// Dimensionless pipe integrals (viscosities divided by μ_0): φ = J/τ_w³ \[1/s\], ⟨μ̂⟩,
/// μ̂_w − ⟨μ̂⟩, μ̂_w, τ̂'_w.
struct Integrals {
    phi: f64,
    mean: f64,
    wall_minus_mean: f64,
    mu_w: f64,
    dtau_w: f64,
}

/// The pipe integrals of a non-Newtonian `fluid` at g_w > 0, three branches by λg_w:
///
/// - λg_w < 1e-3, plateau series in X = (λg_w)², with μ̂ = 1 + a₁x + a₂x² + O(x³),
///   a₁ = D̂m, a₂ = D̂m(m−1)/2 (D̂ = 1 − μ_∞/μ_0, m = (n−1)/2), from (2.1)/(2.2) term by term:
///   ⟨μ̂⟩ = 1 + a₁X/2 + (a₁² + a₂)X²/3, φ = g_w [1/4 + a₁X/12 + (a₂ − a₁²)X²/8];
///   here round-off in μ̂_w − ⟨μ̂⟩ would otherwise swamp the O(X) difference.
/// - 1e-3 ≤ λg_w < 0.1, 10-point Gauss–Legendre in t = g/g_w on [0, 1] (docs/rheology.md §2.4).
/// - λg_w ≥ 0.1, closed forms (2.3)/(2.4) with the stable E(a) (docs/rheology.md §2.2, §2.4).
///
/// `want_phi = false` skips the K2 sum where only ⟨μ⟩ is needed (φ is NaN then).
fn integrals(fluid: &Carreau, g_w: f64, want_phi: bool) -> Integrals {
    let mu_inf = fluid.mu_inf_pa_s / fluid.mu_0_pa_s;
    let d = 1.0 - mu_inf;
    let n = fluid.n;
    let m = 0.5 * (n - 1.0);
    let l2 = fluid.lambda_s * fluid.lambda_s;
    let lg = fluid.lambda_s * g_w;
    let x_w = lg * lg;
    // Wall values μ̂(g_w) = μ̂_∞ + D̂ s^m and τ̂'(g_w).
    let l = x_w.ln_1p();
    let sm_w = (m * l).exp();
    let mu_w = mu_inf + d * sm_w;
    let dtau_w = mu_inf + d * sm_w / (1.0 + x_w) * (1.0 + n * x_w);

    if lg < SERIES_MAX_LAMBDA_G {
        // μ̂_w − 1 = D̂ (s^m − 1) without cancellation.
        let mu_w_m1 = d * (m * l).exp_m1();
        let a1 = d * m;
        let a2 = 0.5 * d * m * (m - 1.0);
        let mean_m1 = x_w * (0.5 * a1 + x_w * (a1 * a1 + a2) / 3.0);
        return Integrals {
            phi: g_w * (0.25 + x_w * (a1 / 12.0 + x_w * (a2 - a1 * a1) / 8.0)),
            mean: 1.0 + mean_m1,
            wall_minus_mean: mu_w_m1 - mean_m1,
            mu_w,
            dtau_w,
        };
    }

    if lg < CLOSED_FORM_MIN_LAMBDA_G {
        // g = g_w t: φ = g_w ∫₀¹ t³ μ̂² τ̂' dt / μ̂_w³, ⟨μ̂⟩ = 2 ∫₀¹ t μ̂² τ̂' dt / μ̂_w².
        let (mut jt, mut it) = (0.0, 0.0);
        for k in 0..5 {
            for t in [0.5 * (1.0 - GL10_X[k]), 0.5 * (1.0 + GL10_X[k])] {
                let x = x_w * t * t;
                let s = 1.0 + x;
                let sm = s.powf(m);
                let mu = mu_inf + d * sm;
                let dtau = mu_inf + d * sm / s * (1.0 + n * x);
                let w = GL10_W[k] * mu * mu * dtau * t;
                it += w;
                jt += w * t * t;
            }
        }
        let mean = it / (mu_w * mu_w);
        return Integrals {
            phi: 0.5 * g_w * jt / (mu_w * mu_w * mu_w),
            mean,
            wall_minus_mean: mu_w - mean,
            mu_w,
            dtau_w,
        };
    }

    // Closed forms (2.3)/(2.4) with the stable E(a) = (s^a − 1)/a (docs/rheology.md §2.2, §2.4).
    // All nine powers s^(jm+k), j = 1..3, k = 0..2, come from the one exponential s^m = sm_w by
    // products; E(a) = (s^a − 1)/a is formed from them where |aL| ≥ 1/2 (then |s^a − 1| ≥ 0.39,
    // so a few ulp), and from exprel where |aL| < 1/2 (docs/rheology.md §2.4: no loss near a = 0,
    // e.g. 3m + 1 = 0 at n = 1/3). For L > 300 (λg_w > 1e65) the products could overflow, so
    // every E(a) is taken from exprel there.
    let s_w = 1.0 + x_w;
    let direct = l <= 300.0;
    let e_pow = |a: f64, s_pow_a: f64| {
        if direct && (a * l).abs() >= 0.5 {
            (s_pow_a - 1.0) / a
        } else {
            e_int(a, l)
        }
    };
    let p1 = sm_w;
    let p2 = p1 * p1;
    let p3 = p2 * p1;
    let s2 = s_w * s_w;
    // E(1) = s − 1 and E(2) = (s² − 1)/2 exactly.
    let e1 = x_w;
    let e2 = 0.5 * x_w * (2.0 + x_w);
    // Coefficients c_k of the table of docs/rheology.md §2.2 (scaled by μ_0³); terms with c_k = 0 are skipped
    // (μ_∞ = 0 leaves only k = 6, 7).
    let mut k1 = 0.0;
    let mut k2 = 0.0;
    if mu_inf > 0.0 {
        let em = e_pow(m, p1);
        let em1 = e_pow(m + 1.0, s_w * p1);
        let e2m = e_pow(2.0 * m, p2);
        let e2m1 = e_pow(2.0 * m + 1.0, s_w * p2);
        let c1 = mu_inf * mu_inf * mu_inf;
        let c2 = (n + 2.0) * mu_inf * mu_inf * d;
        let c3 = -(n - 1.0) * mu_inf * mu_inf * d;
        let c4 = (2.0 * n + 1.0) * mu_inf * d * d;
        let c5 = -2.0 * (n - 1.0) * mu_inf * d * d;
        // K1 = Σ c_k P_{p_k} = Σ c_k E(p_k + 1); K2 = Σ c_k E(p_k + 2).
        k1 += c1 * e1 + c2 * em1 + c3 * em + c4 * e2m1 + c5 * e2m;
        if want_phi {
            let em2 = e_pow(m + 2.0, s2 * p1);
            let e2m2 = e_pow(2.0 * m + 2.0, s2 * p2);
            k2 += c1 * e2 + c2 * em2 + c3 * em1 + c4 * e2m2 + c5 * e2m1;
        }
    }
    let c6 = n * d * d * d;
    let c7 = -(n - 1.0) * d * d * d;
    let e3m = e_pow(3.0 * m, p3);
    let e3m1 = e_pow(3.0 * m + 1.0, s_w * p3);
    k1 += c6 * e3m1 + c7 * e3m;
    let tau_w = mu_w * g_w;
    let phi = if want_phi {
        let e3m2 = e_pow(3.0 * m + 2.0, s2 * p3);
        k2 += c6 * e3m2 + c7 * e3m1;
        // φ = J/τ_w³, J = (K2 − K1)/(2λ⁴) (2.3).
        (k2 - k1) / (2.0 * l2 * l2) / (tau_w * tau_w * tau_w)
    } else {
        f64::NAN
    };
    // ⟨μ⟩ = K1/(λ² τ_w²) (2.4).
    let mean = k1 / (l2 * tau_w * tau_w);
    Integrals {
        phi,
        mean,
        wall_minus_mean: mu_w - mean,
        mu_w,
        dtau_w,
    }
}

impl TubeKernel {
    /// Evaluate the kernel of `fluid` at wall shear rate `g_w` ≥ 0 \[1/s\].
    pub fn new(fluid: &Carreau, g_w: f64) -> Self {
        Self::evaluate(fluid, g_w, true)
    }

    /// As [`TubeKernel::new`]; with `want_phi = false` the mean-velocity integral is skipped on
    /// the closed-form branch (φ left NaN there).
    fn evaluate(fluid: &Carreau, g_w: f64, want_phi: bool) -> Self {
        let mu_0 = fluid.mu_0_pa_s;
        if fluid.is_newtonian() || g_w <= 0.0 {
            let g = g_w.max(0.0);
            return TubeKernel {
                wall_shear_rate_per_s: g,
                wall_shear_stress_pa: mu_0 * g,
                // τ'(0) = μ_∞ + D = μ_0 for every Carreau law.
                d_wall_shear_stress_pa_s: mu_0,
                wall_viscosity_pa_s: mu_0,
                mean_velocity_per_radius_per_s: 0.25 * g,
                area_mean_viscosity_pa_s: mu_0,
                wall_minus_mean_pa_s: 0.0,
            };
        }
        let r = integrals(fluid, g_w, want_phi);
        TubeKernel {
            wall_shear_rate_per_s: g_w,
            wall_shear_stress_pa: mu_0 * r.mu_w * g_w,
            d_wall_shear_stress_pa_s: mu_0 * r.dtau_w,
            wall_viscosity_pa_s: mu_0 * r.mu_w,
            mean_velocity_per_radius_per_s: r.phi,
            area_mean_viscosity_pa_s: mu_0 * r.mean,
            wall_minus_mean_pa_s: mu_0 * r.wall_minus_mean,
        }
    }

    /// J(g_w) = ∫₀^{g_w} τ² g τ' dg = τ_w³ · ū/R \[Pa³/s\] (2.1) (underflows for tiny g_w).
    pub fn j_pa3_per_s(&self) -> f64 {
        self.wall_shear_stress_pa.powi(3) * self.mean_velocity_per_radius_per_s
    }

    /// Cross-section mean velocity ū = R J/τ_w³ \[m/s\] in a pipe of radius `radius_m` (2.1).
    pub fn mean_velocity_m_per_s(&self, radius_m: f64) -> f64 {
        radius_m * self.mean_velocity_per_radius_per_s
    }

    /// d ln ū / d ln g_w = g_w τ'_w (g_w τ_w²/J − 3/τ_w) = (g_w τ'_w/τ_w)(g_w/φ − 3), φ = ū/R
    /// (docs/rheology.md §2.3; = 1 Newtonian).
    pub fn d_ln_mean_velocity_d_ln_wall_shear_rate(&self) -> f64 {
        let g = self.wall_shear_rate_per_s;
        if g <= 0.0 {
            return 1.0;
        }
        g * self.d_wall_shear_stress_pa_s / self.wall_shear_stress_pa
            * (g / self.mean_velocity_per_radius_per_s - 3.0)
    }

    /// d⟨μ⟩/dg_w = (2τ'_w/τ_w)(μ(g_w) − ⟨μ⟩) \[Pa s²\] (docs/rheology.md §2.3; ≤ 0 shear thinning).
    pub fn d_area_mean_viscosity(&self) -> f64 {
        if self.wall_shear_rate_per_s <= 0.0 {
            return 0.0;
        }
        2.0 * self.d_wall_shear_stress_pa_s / self.wall_shear_stress_pa * self.wall_minus_mean_pa_s
    }
}

/// J(g_w) = ∫₀^{g_w} τ² g τ' dg \[Pa³/s\] of `fluid` (docs/rheology.md (2.1), (2.3)).
pub fn wall_integral_j(fluid: &Carreau, g_w: f64) -> f64 {
    TubeKernel::new(fluid, g_w).j_pa3_per_s()
}

/// Area-averaged viscosity ⟨μ⟩(g_w) = (2/τ_w²) ∫₀^{g_w} τ μ τ' dg \[Pa s\] across a pipe whose
/// wall shear rate is `g_w` \[1/s\] (docs/rheology.md (2.2), (2.4)); μ_0 at g_w = 0.
///
/// Only the K1 sum is needed here, so this skips the J evaluation.
pub fn area_mean_viscosity(fluid: &Carreau, g_w: f64) -> f64 {
    if fluid.is_newtonian() || g_w <= 0.0 {
        return fluid.mu_0_pa_s;
    }
    fluid.mu_0_pa_s * integrals(fluid, g_w, false).mean
}

/// d⟨μ⟩/dg_w \[Pa s²\] (docs/rheology.md §2.3).
pub fn d_area_mean_viscosity(fluid: &Carreau, g_w: f64) -> f64 {
    TubeKernel::new(fluid, g_w).d_area_mean_viscosity()
}

/// Cross-section mean velocity ū = R J(g_w)/τ_w³ \[m/s\] in a pipe of radius `radius_m` \[m\] at
/// wall shear rate `g_w` \[1/s\] (docs/rheology.md (2.1)).
pub fn mean_velocity_from_wall_shear_rate(fluid: &Carreau, radius_m: f64, g_w: f64) -> f64 {
    TubeKernel::new(fluid, g_w).mean_velocity_m_per_s(radius_m)
}

/// d ln ū/d ln g_w (docs/rheology.md §2.3), independent of the radius.
pub fn d_ln_mean_velocity_d_ln_wall_shear_rate(fluid: &Carreau, g_w: f64) -> f64 {
    TubeKernel::new(fluid, g_w).d_ln_mean_velocity_d_ln_wall_shear_rate()
}

/// Safeguarded Newton in y = ln g_w for an increasing function of g_w, with the lower bound
/// `y_lo` (where the residual is ≤ 0) and the start `y_start` ≥ `y_lo`. `eval(g)` returns (kernel, residual ln f − ln f*,
/// d residual/dy). Returns the kernel at the root (|Δy| ≲ 1e-16 after the last step).
#[inline]
fn log_newton(
    y_lo: f64,
    y_start: f64,
    mut eval: impl FnMut(f64, bool) -> (TubeKernel, f64, f64),
) -> (TubeKernel, u32) {
    let mut lo = y_lo;
    let mut hi = f64::INFINITY;
    let mut y = y_start.max(y_lo);
    let mut last_small = false;
    for it in 1..=100u32 {
        let (k, r, slope) = eval(y.exp(), last_small);
        if last_small || r == 0.0 {
            return (k, it);
        }
        if r < 0.0 {
            lo = y;
        } else {
            hi = y;
        }
        let step = if slope > 0.0 && slope.is_finite() {
            -r / slope
        } else {
            f64::NAN
        };
        // Already at the root to round-off (a root exactly at a bracket end lands here).
        if step.abs() <= 1e-15 * y.abs().max(1.0) {
            return (k, it);
        }
        let mut y_new = y + step;
        if y_new > lo && y_new < hi {
            // Quadratic convergence with O(1) curvature in log–log coordinates: once the
            // Newton step is below 1e-8 the next iterate is accurate to ~1e-16, so evaluate
            // there and stop.
            last_small = step.abs() <= 1e-8;
        } else {
            y_new = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                y + 4.0 * std::f64::consts::LN_2
            };
            if hi - lo <= 1e-15 * y.abs().max(1.0) {
                last_small = true;
            }
        }
        y = y_new;
    }
    (eval(y.exp(), true).0, 100)
}

/// Wall shear rate g_w \[1/s\] of `fluid` in a pipe of radius `radius_m` \[m\] carrying the
/// cross-section mean velocity `mean_velocity_m_per_s` \[m/s\]: the root of R J(g_w)/τ(g_w)³ = ū
/// (docs/rheology.md §4.4 step 2). 0 for ū ≤ 0.
pub fn wall_shear_rate_from_mean_velocity(
    fluid: &Carreau,
    radius_m: f64,
    mean_velocity_m_per_s: f64,
) -> f64 {
    kernel_from_mean_velocity(fluid, radius_m, mean_velocity_m_per_s).wall_shear_rate_per_s
}

/// The [`TubeKernel`] at the wall shear rate for which a pipe of radius `radius_m` \[m\] carries
/// the mean velocity `mean_velocity_m_per_s` \[m/s\] (docs/rheology.md §4.4 step 2).
///
/// Newtonian: exact, g_w = 4ū/R. Otherwise safeguarded Newton in y = ln g_w starting from the
/// Newtonian value 4ū/R, which is a lower bound for a shear-thinning fluid (its velocity
/// profile is blunter: ū ≤ R g_w/4); slope from docs/rheology.md §2.3; 3–6 iterations to ~1e-15.
pub fn kernel_from_mean_velocity(
    fluid: &Carreau,
    radius_m: f64,
    mean_velocity_m_per_s: f64,
) -> TubeKernel {
    let g_newton = 4.0 * mean_velocity_m_per_s / radius_m;
    if fluid.is_newtonian() || g_newton.is_nan() || g_newton <= 0.0 {
        return TubeKernel::new(fluid, g_newton.max(0.0));
    }
    let ln_u = mean_velocity_m_per_s.ln();
    // Start: the power-law Rabinowitsch wall rate (3n'+1)/(4n')·4ū/R with the local index
    // n' = d ln τ/d ln g at 4ū/R (saves about one Newton iteration over starting at 4ū/R).
    let n_loc =
        (g_newton * fluid.d_shear_stress(g_newton) / fluid.shear_stress(g_newton)).clamp(0.05, 1.0);
    let start = g_newton * (3.0 * n_loc + 1.0) / (4.0 * n_loc);
    log_newton(g_newton.ln(), start.ln(), |g, _| {
        let k = TubeKernel::new(fluid, g);
        let r = k.mean_velocity_m_per_s(radius_m).ln() - ln_u;
        (k, r, k.d_ln_mean_velocity_d_ln_wall_shear_rate())
    })
    .0
}

/// Kernel at the wall shear rate solving the self-consistent Poiseuille relation
/// τ(g_w) = 4⟨μ⟩(g_w) ū/R (docs/rheology.md §4.2 variant B), with d ln(τ/⟨μ⟩)/d ln g_w.
///
/// τ/⟨μ⟩ is strictly increasing for a shear-thinning fluid and 4ū/R is a lower bound
/// (⟨μ⟩ ≥ μ(g_w)), so the same safeguarded log-Newton applies. The returned kernel carries J
/// as well (not needed by the relation, but part of the kernel).
pub fn kernel_poiseuille_consistent(
    fluid: &Carreau,
    radius_m: f64,
    mean_velocity_m_per_s: f64,
) -> (TubeKernel, f64) {
    let g_newton = 4.0 * mean_velocity_m_per_s / radius_m;
    if fluid.is_newtonian() || g_newton.is_nan() || g_newton <= 0.0 {
        return (TubeKernel::new(fluid, g_newton.max(0.0)), 1.0);
    }
    let ln_target = (4.0 * mean_velocity_m_per_s / radius_m).ln();
    let slope_of = |k: &TubeKernel| {
        let g = k.wall_shear_rate_per_s;
        g * k.d_wall_shear_stress_pa_s / k.wall_shear_stress_pa
            - g * k.d_area_mean_viscosity() / k.area_mean_viscosity_pa_s
    };
    // Iterations need only ⟨μ⟩ (K1); the J sum (K2) is evaluated at the final iterate only.
    let (mut k, _) = log_newton(g_newton.ln(), g_newton.ln(), |g, last| {
        let k = TubeKernel::evaluate(fluid, g, last);
        // ln(τ/⟨μ⟩) − ln(4ū/R)
        let r = (k.wall_shear_stress_pa / k.area_mean_viscosity_pa_s).ln() - ln_target;
        (k, r, slope_of(&k))
    });
    if k.mean_velocity_per_radius_per_s.is_nan() {
        k = TubeKernel::new(fluid, k.wall_shear_rate_per_s);
    }
    let slope = slope_of(&k);
    (k, slope)
}

/// A straight circular pipe (cannula), the geometry of docs/rheology.md §3.1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pipe {
    /// Inner radius R \[m\], > 0.
    pub radius_m: f64,
    /// Length L \[m\], > 0.
    pub length_m: f64,
}

/// The full flow state of a pipe (all SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PipeFlow {
    /// Pressure drop Δp over the pipe length \[Pa\].
    pub pressure_drop_pa: f64,
    /// Volume flow rate Q \[m³/s\].
    pub flow_rate_m3_per_s: f64,
    /// Cross-section mean velocity ū = Q/(πR²) \[m/s\].
    pub mean_velocity_m_per_s: f64,
    /// Wall shear rate g_w \[1/s\].
    pub wall_shear_rate_per_s: f64,
    /// Wall shear stress τ_w = RΔp/(2L) \[Pa\].
    pub wall_shear_stress_pa: f64,
    /// Area-averaged viscosity ⟨μ⟩ \[Pa s\].
    pub area_mean_viscosity_pa_s: f64,
    /// d ln Q / d ln Δp \[-\] (1 Newtonian, ≈ 1/n in the power-law range).
    pub d_ln_flow_rate_d_ln_pressure_drop: f64,
}

fn check_nonnegative(name: &str, value: f64, unit: &str) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("a finite value >= 0 {unit}"),
        ))
    }
}

fn check_positive(name: &str, value: f64, unit: &str) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("a finite value > 0 {unit}"),
        ))
    }
}

impl Pipe {
    /// Validated constructor: radius and length finite and > 0 (errors name `radius`, `length`).
    pub fn new(radius_m: f64, length_m: f64) -> Result<Self> {
        check_positive("radius", radius_m, "m")?;
        check_positive("length", length_m, "m")?;
        Ok(Pipe { radius_m, length_m })
    }

    fn validate(&self) -> Result<()> {
        check_positive("radius", self.radius_m, "m")?;
        check_positive("length", self.length_m, "m")
    }

    fn state_from_kernel(&self, k: &TubeKernel) -> PipeFlow {
        let r = self.radius_m;
        let u = k.mean_velocity_m_per_s(r);
        let g = k.wall_shear_rate_per_s;
        // d ln τ_w / d ln g_w = g τ'/τ (→ 1 at g = 0).
        let dlntau = if g > 0.0 {
            g * k.d_wall_shear_stress_pa_s / k.wall_shear_stress_pa
        } else {
            1.0
        };
        PipeFlow {
            pressure_drop_pa: 2.0 * self.length_m * k.wall_shear_stress_pa / r,
            flow_rate_m3_per_s: PI * r * r * u,
            mean_velocity_m_per_s: u,
            wall_shear_rate_per_s: g,
            wall_shear_stress_pa: k.wall_shear_stress_pa,
            area_mean_viscosity_pa_s: k.area_mean_viscosity_pa_s,
            d_ln_flow_rate_d_ln_pressure_drop: k.d_ln_mean_velocity_d_ln_wall_shear_rate() / dlntau,
        }
    }

    /// Flow state for a given pressure drop Δp ≥ 0 \[Pa\] (docs/rheology.md §3.1): τ_w = RΔp/(2L),
    /// g_w = τ⁻¹(τ_w), Q = πR³J(g_w)/τ_w³.
    pub fn flow_from_pressure_drop(
        &self,
        fluid: &Carreau,
        pressure_drop_pa: f64,
    ) -> Result<PipeFlow> {
        self.validate()?;
        check_nonnegative("pressure-drop", pressure_drop_pa, "Pa")?;
        let tau_w = self.radius_m * pressure_drop_pa / (2.0 * self.length_m);
        let g_w = fluid.shear_rate_from_stress(tau_w);
        let mut k = TubeKernel::new(fluid, g_w);
        // Keep the given stress exactly (the inverse is accurate to ~1e-15 anyway).
        k.wall_shear_stress_pa = tau_w;
        let mut flow = self.state_from_kernel(&k);
        flow.pressure_drop_pa = pressure_drop_pa;
        Ok(flow)
    }

    /// Flow state for a given flow rate Q ≥ 0 \[m³/s\] (inverse problem of docs/rheology.md §3.1):
    /// g_w from R J(g_w)/τ(g_w)³ = Q/(πR²), then Δp = 2Lτ(g_w)/R.
    pub fn flow_from_flow_rate(
        &self,
        fluid: &Carreau,
        flow_rate_m3_per_s: f64,
    ) -> Result<PipeFlow> {
        self.validate()?;
        check_nonnegative("flow-rate", flow_rate_m3_per_s, "m^3/s")?;
        let r = self.radius_m;
        let u = flow_rate_m3_per_s / (PI * r * r);
        let k = kernel_from_mean_velocity(fluid, r, u);
        let mut flow = self.state_from_kernel(&k);
        flow.flow_rate_m3_per_s = flow_rate_m3_per_s;
        flow.mean_velocity_m_per_s = u;
        Ok(flow)
    }

    /// Flow rate Q \[m³/s\] driven by the pressure drop `pressure_drop_pa` ≥ 0 \[Pa\].
    pub fn flow_rate(&self, fluid: &Carreau, pressure_drop_pa: f64) -> Result<f64> {
        Ok(self
            .flow_from_pressure_drop(fluid, pressure_drop_pa)?
            .flow_rate_m3_per_s)
    }

    /// dQ/dΔp \[m³/(s Pa)\] = (Q/Δp) d ln Q/d ln Δp, with d ln Q/d ln Δp = (d ln ū/d ln g_w)/(d ln
    /// τ_w/d ln g_w) (docs/rheology.md §2.3). At Δp = 0 the Newtonian-plateau limit πR⁴/(8μ_0L).
    pub fn d_flow_rate_d_pressure_drop(
        &self,
        fluid: &Carreau,
        pressure_drop_pa: f64,
    ) -> Result<f64> {
        let f = self.flow_from_pressure_drop(fluid, pressure_drop_pa)?;
        if pressure_drop_pa == 0.0 {
            return Ok(PI * self.radius_m.powi(4) / (8.0 * fluid.mu_0_pa_s * self.length_m));
        }
        Ok(f.flow_rate_m3_per_s / pressure_drop_pa * f.d_ln_flow_rate_d_ln_pressure_drop)
    }

    /// Pressure drop Δp \[Pa\] needed to push the flow rate `flow_rate_m3_per_s` ≥ 0 \[m³/s\]
    /// (the device loss Δp_device of the injection-force model, docs/model.md §6).
    pub fn pressure_drop(&self, fluid: &Carreau, flow_rate_m3_per_s: f64) -> Result<f64> {
        Ok(self
            .flow_from_flow_rate(fluid, flow_rate_m3_per_s)?
            .pressure_drop_pa)
    }

    /// dΔp/dQ \[Pa s/m³\] = (Δp/Q) / (d ln Q/d ln Δp); at Q = 0 the limit 8μ_0L/(πR⁴).
    pub fn d_pressure_drop_d_flow_rate(
        &self,
        fluid: &Carreau,
        flow_rate_m3_per_s: f64,
    ) -> Result<f64> {
        let f = self.flow_from_flow_rate(fluid, flow_rate_m3_per_s)?;
        if flow_rate_m3_per_s == 0.0 {
            return Ok(8.0 * fluid.mu_0_pa_s * self.length_m / (PI * self.radius_m.powi(4)));
        }
        Ok(f.pressure_drop_pa / flow_rate_m3_per_s / f.d_ln_flow_rate_d_ln_pressure_drop)
    }

    /// Flow rate Q \[m³/s\] by the μ_∞ = 0 closed form of docs/rheology.md §3.2:
    ///
    /// Q = (πR³μ_0³/(λ⁴τ_w³)) [n(s_w^{(3n+1)/2}−1)/(3n+1) − (2n−1)(s_w^{(3n−1)/2}−1)/(3n−1)
    ///     + (s_w^{3(n−1)/2}−1)/3],  s_w = 1 + λ²g_w²,
    ///
    /// written with E(a) = (s^a − 1)/a as [n E(a₁) − (2n−1) E(a₂) + (n−1) E(a₃)]/2, a₁ = (3n+1)/2,
    /// a₂ = (3n−1)/2, a₃ = 3(n−1)/2 (finite at n = 1/3). The bracket cancels to ≈ (λg_w)⁴/4, so
    /// this form loses ≈ 1e-16/(λg_w)² relative for small λg_w (the general path does not).
    /// An independent check of the general path; errors if μ_∞ ≠ 0. Newtonian: Hagen–Poiseuille.
    pub fn flow_rate_mu_inf_zero(&self, fluid: &Carreau, pressure_drop_pa: f64) -> Result<f64> {
        self.validate()?;
        check_nonnegative("pressure-drop", pressure_drop_pa, "Pa")?;
        if fluid.mu_inf_pa_s != 0.0 {
            return Err(Error::invalid(
                "mu-inf",
                fluid.mu_inf_pa_s,
                "0 Pa s for the mu_inf = 0 closed form",
            ));
        }
        let r = self.radius_m;
        let mu_0 = fluid.mu_0_pa_s;
        let tau_w = r * pressure_drop_pa / (2.0 * self.length_m);
        if fluid.is_newtonian() || tau_w == 0.0 {
            return Ok(PI * r.powi(3) * tau_w / (4.0 * mu_0));
        }
        let n = fluid.n;
        let lam = fluid.lambda_s;
        let g_w = fluid.shear_rate_from_stress(tau_w);
        let x = (lam * g_w).powi(2);
        let l = x.ln_1p();
        let bracket = 0.5
            * (n * e_int(0.5 * (3.0 * n + 1.0), l)
                - (2.0 * n - 1.0) * e_int(0.5 * (3.0 * n - 1.0), l)
                + (n - 1.0) * e_int(1.5 * (n - 1.0), l));
        // Written as (μ_0/τ_w)³ to keep the magnitudes moderate.
        Ok(PI * r.powi(3) * (mu_0 / tau_w).powi(3) * bracket / lam.powi(4))
    }
}

/// A thin slit of half-gap B between parallel plates, flow per unit width (docs/rheology.md §3.3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Slit {
    /// Half-gap B \[m\], > 0.
    pub half_gap_m: f64,
    /// Length L \[m\], > 0.
    pub length_m: f64,
}

impl Slit {
    /// Validated constructor (errors name `half-gap`, `length`).
    pub fn new(half_gap_m: f64, length_m: f64) -> Result<Self> {
        check_positive("half-gap", half_gap_m, "m")?;
        check_positive("length", length_m, "m")?;
        Ok(Slit {
            half_gap_m,
            length_m,
        })
    }

    /// Flow rate per unit width q \[m²/s\] driven by the pressure drop Δp ≥ 0 \[Pa\]:
    /// τ_w = BΔp/L, q = (2B²/τ_w²) ∫₀^{g_w} g² μ τ' dg (docs/rheology.md §3.3).
    ///
    /// Quadrature ("log-split" Gauss–Legendre): 10-point GL in g on [0, ½g_c] and [½g_c, g_c],
    /// g_c = min(g_w, 1/λ), and above 1/λ composite 10-point GL in y = ln g on panels of width
    /// ≤ 1 (integrand singular at y = ln(1/λ) ± iπ/2, so each panel converges like 6.7⁻²⁰).
    /// Newtonian: exact q = 2B³G/(3μ_0).
    pub fn flow_rate_per_width(&self, fluid: &Carreau, pressure_drop_pa: f64) -> Result<f64> {
        check_positive("half-gap", self.half_gap_m, "m")?;
        check_positive("length", self.length_m, "m")?;
        check_nonnegative("pressure-drop", pressure_drop_pa, "Pa")?;
        let b = self.half_gap_m;
        let tau_w = b * pressure_drop_pa / self.length_m;
        if fluid.is_newtonian() || tau_w == 0.0 {
            return Ok(2.0 * b * b * tau_w / (3.0 * fluid.mu_0_pa_s));
        }
        let g_w = fluid.shear_rate_from_stress(tau_w);
        let integrand = |g: f64| g * g * fluid.viscosity(g) * fluid.d_shear_stress(g);
        let g_c = g_w.min(1.0 / fluid.lambda_s);
        let mut sum = gauss_legendre_10(0.0, 0.5 * g_c, integrand)
            + gauss_legendre_10(0.5 * g_c, g_c, integrand);
        if g_w > g_c {
            let (y0, y1) = (g_c.ln(), g_w.ln());
            let panels = ((y1 - y0).ceil() as usize).max(1);
            let h = (y1 - y0) / panels as f64;
            for p in 0..panels {
                let a = y0 + p as f64 * h;
                sum += gauss_legendre_10(a, a + h, |y| {
                    let g = y.exp();
                    g * integrand(g)
                });
            }
        }
        Ok(2.0 * b * b * sum / (tau_w * tau_w))
    }

    /// dq/dΔp \[m²/(s Pa)\] of [`Slit::flow_rate_per_width`]: with S(g_w) = ∫₀^{g_w} g² μ τ' dg,
    /// q = 2B²S/τ_w² and dS/dτ_w = g_w² μ(g_w) (since dg_w/dτ_w = 1/τ'(g_w)), so
    /// dq/dτ_w = (2B²/τ_w²) g_w² μ(g_w) − 2q/τ_w and dτ_w/dΔp = B/L. Newtonian: 2B³/(3μ_0L).
    pub fn d_flow_rate_per_width_d_pressure_drop(
        &self,
        fluid: &Carreau,
        pressure_drop_pa: f64,
    ) -> Result<f64> {
        let q = self.flow_rate_per_width(fluid, pressure_drop_pa)?;
        let b = self.half_gap_m;
        let tau_w = b * pressure_drop_pa / self.length_m;
        if fluid.is_newtonian() || tau_w == 0.0 {
            return Ok(2.0 * b * b * b / (3.0 * fluid.mu_0_pa_s * self.length_m));
        }
        let g_w = fluid.shear_rate_from_stress(tau_w);
        let dq_dtau =
            2.0 * b * b / (tau_w * tau_w) * g_w * g_w * fluid.viscosity(g_w) - 2.0 * q / tau_w;
        Ok(dq_dtau * b / self.length_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_10_is_exact_to_degree_19() {
        // An n-point GL rule integrates polynomials of degree ≤ 2n − 1 exactly:
        // ∫_{-1}^{1} x^k dx = 2/(k+1) for even k, 0 for odd k.
        for k in 0..=19 {
            let q = gauss_legendre_10(-1.0, 1.0, |x| x.powi(k));
            let exact = if k % 2 == 0 {
                2.0 / (k as f64 + 1.0)
            } else {
                0.0
            };
            assert!(
                (q - exact).abs() <= 2e-16 * 4.0,
                "k={k} q={q} exact={exact}"
            );
        }
    }

    #[test]
    fn exprel_series_and_direct_agree_at_the_switch() {
        // Both branches approximate (e^x−1)/x; at |x| = 1e-5 the series error is x³/24 ≈ 4e-17.
        for x in [1e-5f64, -1e-5] {
            let series = 1.0 + x * (0.5 + x / 6.0);
            assert!((series - x.exp_m1() / x).abs() <= 1e-15);
        }
    }
}
