//! Exact entropy solution of 1D Buckley–Leverett flow, cement displacing marrow
//! (docs/verification.md §6).
//!
//! Rigid skeleton, incompressible fluids, no gravity or capillary pressure: with `s = s^C`
//! (cement saturation, **not** the marrow saturation of the cases),
//! `φ ∂s/∂t + v_t ∂f(s)/∂x = 0`, `f = λ_C/(λ_C + λ_M)`, `λ_β = k_r^β/μ_β`,
//! `k_r^C = s² [1 − (1−s)^((2+ℓ)/ℓ)]`, `k_r^M = (1−s)^((2+3ℓ)/ℓ)` (ℓ = λ_bc).
//! Riemann data `s(x, 0) = s_R` for `x > 0`, `s(0, t) = s_L > s_R`. The solution is
//! `s = S(x/t)` with `S` the generalized inverse of `(v_t/φ) f̂'`, `f̂` the upper concave
//! envelope of `f` on `[s_R, s_L]` (docs/verification.md §6.2), built by the algorithm of docs/verification.md §6.3: sampled hull
//! (Andrew's monotone chain), tangent points polished by Brent, fans inverted by Brent.
//!
//! Rate-dependent viscosities (docs/verification.md §6.3 end): with fixed `v_t`, `|w_C| = f v_t/(φ s)`,
//! `|w_M| = (1−f) v_t/(φ(1−s))`, so `f(s)` solves the scalar equation
//! `f (λ_C(f) + λ_M(f)) − λ_C(f) = 0` (Brent on `[0, 1]`), derivatives by dual-number polish.

use crate::dual::Dual;
use crate::error::{in_open, positive, Error, Result};
use crate::laws::brooks_corey::{kr_cement, kr_marrow};
use crate::laws::rheology::Rheology;
use crate::roots::{brent, polish};
use crate::scalar::Scalar;
use std::f64::consts::PI;

/// Parameters of the Buckley–Leverett problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuckleyLeverettParams {
    /// Brooks–Corey λ_bc \[-\].
    pub lambda_bc: f64,
    /// Cement rheology (Newtonian or Carreau with any upscaling).
    pub cement: Rheology,
    /// Marrow rheology.
    pub marrow: Rheology,
    /// Porosity φ \[-\].
    pub porosity: f64,
    /// Intrinsic permeability K \[m²\] (used by the capillary-bundle upscaling only).
    pub permeability_m2: f64,
    /// Total Darcy velocity v_t = q_C + q_M \[m/s\], > 0 (flow towards +x).
    pub total_velocity_m_per_s: f64,
    /// Injected cement saturation s_L at x = 0 (usually 1).
    pub s_left: f64,
    /// Initial cement saturation s_R (usually 0), `< s_left`.
    pub s_right: f64,
    /// Number of hull samples on `[s_R, s_L]` (docs/verification.md §6.3 suggests 2e4), ≥ 16.
    pub samples: usize,
}

/// One wave of the Riemann solution, in cement saturation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wave {
    /// Shock between `lower` (downstream, ahead) and `upper` (upstream, behind), speed
    /// `speed_m_per_s` (Rankine–Hugoniot).
    Shock {
        /// Downstream state.
        lower: f64,
        /// Upstream state.
        upper: f64,
        /// Shock speed \[m/s\].
        speed_m_per_s: f64,
    },
    /// Rarefaction fan over `[lower, upper]` where `f̂ = f`.
    Fan {
        /// Downstream end state (fastest characteristic).
        lower: f64,
        /// Upstream end state (slowest characteristic).
        upper: f64,
    },
}

/// The solved Riemann problem.
#[derive(Clone, Debug)]
pub struct BuckleyLeverett {
    /// Parameters.
    pub params: BuckleyLeverettParams,
    /// Waves ordered from `s_R` (leading) to `s_L` (trailing).
    pub waves: Vec<Wave>,
    /// Speed of the leading wave edge \[m/s\].
    front_speed_m_per_s: f64,
}

impl BuckleyLeverettParams {
    /// Newtonian phases, pure cement injected into pure marrow (`s_L = 1`, `s_R = 0`), 2e4
    /// hull samples; K only matters for rate-dependent phases and is set to 1e-9 m².
    pub fn newtonian(
        lambda_bc: f64,
        mu_cement_pa_s: f64,
        mu_marrow_pa_s: f64,
        porosity: f64,
        total_velocity_m_per_s: f64,
    ) -> Self {
        BuckleyLeverettParams {
            lambda_bc,
            cement: Rheology::Newtonian {
                mu_pa_s: mu_cement_pa_s,
            },
            marrow: Rheology::Newtonian {
                mu_pa_s: mu_marrow_pa_s,
            },
            porosity,
            permeability_m2: 1e-9,
            total_velocity_m_per_s,
            s_left: 1.0,
            s_right: 0.0,
            samples: 20_000,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        positive("lambda_bc", self.lambda_bc)?;
        self.cement.validate()?;
        self.marrow.validate()?;
        in_open("porosity", self.porosity, 0.0, 1.0)?;
        positive("permeability_m2", self.permeability_m2)?;
        positive("total_velocity_m_per_s", self.total_velocity_m_per_s)?;
        if !(0.0..=1.0).contains(&self.s_left) {
            return Err(Error::invalid("s_left", self.s_left, "a number in [0, 1]"));
        }
        if !(0.0..self.s_left).contains(&self.s_right) {
            return Err(Error::invalid(
                "s_right",
                self.s_right,
                "a number in [0, s_left) (cement displacing marrow)",
            ));
        }
        if self.samples < 16 {
            return Err(Error::invalid("samples", self.samples, "an integer >= 16"));
        }
        Ok(())
    }

    /// `v_t/φ` \[m/s\].
    fn c(&self) -> f64 {
        self.total_velocity_m_per_s / self.porosity
    }

    /// Fractional flow `f(s)` of cement at cement saturation `s ∈ [0, 1]`, in `T` (derivatives
    /// with respect to whatever `s` carries).
    pub fn fractional_flow<T: Scalar>(&self, s: T) -> Result<T> {
        let sv = s.re();
        if sv <= 0.0 {
            return Ok(T::cst(0.0));
        }
        if sv >= 1.0 {
            return Ok(T::cst(1.0));
        }
        let rate_dependent = |r: &Rheology| match r {
            Rheology::Newtonian { .. } => false,
            Rheology::Carreau { law, .. } => !law.is_newtonian(),
        };
        if !rate_dependent(&self.cement) && !rate_dependent(&self.marrow) {
            let lc = self.mobility_cement(s, T::cst(0.0))?;
            let lm = self.mobility_marrow(s, T::cst(0.0))?;
            return Ok(lc / (lc + lm));
        }
        let f0 = brent(
            "Buckley-Leverett: implicit fractional flow",
            |f| self.residual(sv, f).unwrap_or(f64::NAN),
            0.0,
            1.0,
            1e-16,
        )?;
        // Check the residual evaluates (an error inside the closure would have shown as NaN).
        self.residual(sv, f0)?;
        let mut failure = None;
        let f = polish(f0, |f: Dual<T>| {
            self.residual(Dual::constant(s), f).unwrap_or_else(|e| {
                failure = Some(e);
                Dual::cst(0.0)
            })
        });
        match failure {
            Some(e) => Err(e),
            None => Ok(f),
        }
    }

    /// `G(f) = f (λ_C + λ_M) − λ_C`, viscosities at the seepage velocities implied by `f`.
    fn residual<T: Scalar>(&self, s: T, f: T) -> Result<T> {
        let lc = self.mobility_cement(s, f)?;
        let lm = self.mobility_marrow(s, f)?;
        Ok(f * (lc + lm) - lc)
    }

    fn mobility_cement<T: Scalar>(&self, s: T, f: T) -> Result<T> {
        let kr = kr_cement(-s + 1.0, self.lambda_bc);
        let n_c = s * self.porosity;
        let w = f * self.total_velocity_m_per_s / n_c;
        let mu = self
            .cement
            .viscosity_at_seepage(w, n_c, kr, self.permeability_m2)?;
        Ok(kr / mu)
    }

    fn mobility_marrow<T: Scalar>(&self, s: T, f: T) -> Result<T> {
        let kr = kr_marrow(-s + 1.0, self.lambda_bc);
        let n_m = (-s + 1.0) * self.porosity;
        let w = (-f + 1.0) * self.total_velocity_m_per_s / n_m;
        let mu = self
            .marrow
            .viscosity_at_seepage(w, n_m, kr, self.permeability_m2)?;
        Ok(kr / mu)
    }

    /// `f'(s)` (exact, by dual numbers).
    pub fn fractional_flow_derivative(&self, s: f64) -> Result<f64> {
        Ok(self.fractional_flow(Dual::variable(s, 0))?.g[0])
    }
}

impl BuckleyLeverett {
    /// Solves the Riemann problem (builds and polishes the upper concave hull).
    pub fn new(params: BuckleyLeverettParams) -> Result<Self> {
        params.validate()?;
        let (sr, sl, n) = (params.s_right, params.s_left, params.samples);
        // 1. Samples graded towards both ends (Chebyshev–Lobatto points).
        let s: Vec<f64> = (0..=n)
            .map(|k| sr + (sl - sr) * 0.5 * (1.0 - (PI * k as f64 / n as f64).cos()))
            .collect();
        let f: Vec<f64> = s
            .iter()
            .map(|&v| params.fractional_flow(v))
            .collect::<Result<_>>()?;
        // 2. Upper hull, Andrew's monotone chain.
        let mut hull: Vec<usize> = Vec::new();
        for c in 0..=n {
            while hull.len() >= 2 {
                let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
                let cross = (s[b] - s[a]) * (f[c] - f[a]) - (f[b] - f[a]) * (s[c] - s[a]);
                if cross >= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(c);
        }
        // 3. Pieces: edges spanning > 1 sample interval are shocks, the rest fans. An edge whose
        //    chord lies within GAP_TOL of f at every skipped sample is a fan whose samples were
        //    dropped by round-off in the cross product (f is extremely flat near the ends).
        let is_shock = |a: usize, b: usize| {
            b - a > 1
                && (a + 1..b).any(|k| {
                    let chord = f[a] + (f[b] - f[a]) * (s[k] - s[a]) / (s[b] - s[a]);
                    chord - f[k] > GAP_TOL
                })
        };
        let mut waves = Vec::new();
        let mut j = 0;
        while j + 1 < hull.len() {
            let (a, b) = (hull[j], hull[j + 1]);
            if is_shock(a, b) {
                let (lo, up) = polish_chord(&params, &s, a, b)?;
                waves.push(Wave::Shock {
                    lower: lo,
                    upper: up,
                    speed_m_per_s: 0.0,
                });
                j += 1;
            } else {
                let start = a;
                while j + 1 < hull.len() && !is_shock(hull[j], hull[j + 1]) {
                    j += 1;
                }
                waves.push(Wave::Fan {
                    lower: s[start],
                    upper: s[hull[j]],
                });
            }
        }
        // Fans take their ends from the polished shocks next to them; shocks get their speeds.
        let c = params.c();
        for i in 0..waves.len() {
            if let Wave::Fan { .. } = waves[i] {
                let lower = if i > 0 { upper_of(&waves[i - 1]) } else { sr };
                let upper = if i + 1 < waves.len() {
                    lower_of(&waves[i + 1])
                } else {
                    sl
                };
                waves[i] = Wave::Fan {
                    lower,
                    upper: upper.max(lower),
                };
            } else if let Wave::Shock { lower, upper, .. } = waves[i] {
                let slope = (params.fractional_flow(upper)? - params.fractional_flow(lower)?)
                    / (upper - lower);
                waves[i] = Wave::Shock {
                    lower,
                    upper,
                    speed_m_per_s: c * slope,
                };
            }
        }
        let front_speed_m_per_s = match waves[0] {
            Wave::Shock { speed_m_per_s, .. } => speed_m_per_s,
            Wave::Fan { lower, .. } => c * params.fractional_flow_derivative(lower)?,
        };
        Ok(BuckleyLeverett {
            params,
            waves,
            front_speed_m_per_s,
        })
    }

    /// Speed of the leading wave edge \[m/s\] (the leading shock, for the usual s_R = 0).
    pub fn front_speed(&self) -> f64 {
        self.front_speed_m_per_s
    }

    /// Upstream state `s*` of the leading shock, if the leading wave is a shock.
    pub fn shock_saturation(&self) -> Option<f64> {
        match self.waves[0] {
            Wave::Shock { upper, .. } => Some(upper),
            Wave::Fan { .. } => None,
        }
    }

    /// Self-similar profile `S(ξ)`, `ξ = x/t` \[m/s\]; `ξ ≤ 0` gives `s_L`.
    pub fn profile(&self, xi: f64) -> Result<f64> {
        let c = self.params.c();
        if xi <= 0.0 {
            return Ok(self.params.s_left);
        }
        for w in self.waves.iter().rev() {
            match *w {
                Wave::Shock {
                    upper,
                    speed_m_per_s,
                    ..
                } => {
                    if xi < speed_m_per_s {
                        return Ok(upper);
                    }
                }
                Wave::Fan { lower, upper } => {
                    if upper <= lower {
                        continue;
                    }
                    let slow = c * self.params.fractional_flow_derivative(upper)?;
                    let fast = c * self.params.fractional_flow_derivative(lower)?;
                    if xi <= slow {
                        return Ok(upper);
                    }
                    if xi < fast {
                        let g = |s: f64| {
                            c * self
                                .params
                                .fractional_flow_derivative(s)
                                .unwrap_or(f64::NAN)
                                - xi
                        };
                        return brent("Buckley-Leverett: fan inversion", g, lower, upper, 1e-16);
                    }
                }
            }
        }
        Ok(self.params.s_right)
    }

    /// Cement saturation at `x_m ≥ 0` \[m\] and `t_s ≥ 0` \[s\].
    pub fn saturation(&self, x_m: f64, t_s: f64) -> Result<f64> {
        check_xt(x_m, t_s)?;
        if t_s == 0.0 {
            return Ok(if x_m > 0.0 {
                self.params.s_right
            } else {
                self.params.s_left
            });
        }
        self.profile(x_m / t_s)
    }

    /// Mean of the saturation over `[a_m, b_m]` at `t_s`, exact across shocks and fans:
    /// `∫ S(ξ) dξ = A(ξ)` with `A(ξ) = ξ S(ξ) − (v_t/φ) f(S(ξ))`, which is continuous across
    /// shocks by Rankine–Hugoniot and satisfies `A' = S` in fans (integration by parts with
    /// `ξ = (v_t/φ) f'(S)`) and constant states. So `∫_a^b s dx = t [A(b/t) − A(a/t)]`.
    pub fn average_over(&self, a_m: f64, b_m: f64, t_s: f64) -> Result<f64> {
        check_xt(a_m, t_s)?;
        if !(b_m.is_finite() && b_m > a_m) {
            return Err(Error::invalid("b_m", b_m, "a finite number > a_m"));
        }
        if t_s == 0.0 {
            return Ok(if a_m > 0.0 || b_m > 0.0 {
                self.params.s_right
            } else {
                self.params.s_left
            });
        }
        let anti = |xi: f64| -> Result<f64> {
            let s = self.profile(xi)?;
            Ok(xi * s - self.params.c() * self.params.fractional_flow(s)?)
        };
        Ok(t_s * (anti(b_m / t_s)? - anti(a_m / t_s)?) / (b_m - a_m))
    }
}

fn check_xt(x_m: f64, t_s: f64) -> Result<()> {
    if !(x_m.is_finite() && x_m >= 0.0) {
        return Err(Error::invalid("x_m", x_m, "a finite number >= 0"));
    }
    if !(t_s.is_finite() && t_s >= 0.0) {
        return Err(Error::invalid("t_s", t_s, "a finite number >= 0"));
    }
    Ok(())
}

fn upper_of(w: &Wave) -> f64 {
    match *w {
        Wave::Shock { upper, .. } | Wave::Fan { upper, .. } => upper,
    }
}

fn lower_of(w: &Wave) -> f64 {
    match *w {
        Wave::Shock { lower, .. } | Wave::Fan { lower, .. } => lower,
    }
}

/// Largest gap between a hull chord and `f` still treated as round-off (f ∈ \[0, 1\]).
const GAP_TOL: f64 = 1e-12;

/// Polishes the ends of the hull chord between samples `a < b` (docs/verification.md §6.3 step 3):
/// an end inside `(s_R, s_L)` is a tangent point, `r(s) = f'(s)(s − s_o) − (f(s) − f(s_o))`
/// with `s_o` the other end; alternating the two polishes handles double tangents.
fn polish_chord(p: &BuckleyLeverettParams, s: &[f64], a: usize, b: usize) -> Result<(f64, f64)> {
    let n = s.len() - 1;
    let (mut lo, mut up) = (s[a], s[b]);
    let f = |x: f64| p.fractional_flow(x).unwrap_or(f64::NAN);
    let df = |x: f64| p.fractional_flow_derivative(x).unwrap_or(f64::NAN);
    let tangent = |k: usize, other: f64| -> Result<f64> {
        let r = |x: f64| df(x) * (x - other) - (f(x) - f(other));
        // Bracket [s_{k−w}, s_{k+w}], widened until r changes sign (w = 1, 2, 4, 8).
        let mut w = 1;
        loop {
            let (l, h) = (s[k.saturating_sub(w)], s[(k + w).min(n)]);
            if r(l) * r(h) <= 0.0 {
                return brent("Buckley-Leverett: tangent polish", r, l, h, 1e-16);
            }
            if w >= 8 {
                return Err(Error::numerical(
                    "Buckley-Leverett: tangent polish",
                    format!("no tangent point near s = {}", s[k]),
                ));
            }
            w *= 2;
        }
    };
    for _ in 0..50 {
        let (lo_old, up_old) = (lo, up);
        if b < n {
            up = tangent(b, lo)?;
        }
        if a > 0 {
            lo = tangent(a, up)?;
        }
        if (lo - lo_old).abs() < 1e-15 && (up - up_old).abs() < 1e-15 {
            break;
        }
    }
    Ok((lo, up))
}
