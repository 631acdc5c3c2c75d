//! Two-phase TPM (cement C, marrow M, one pressure), porosity frozen at n^F_0:
//!
//! - momentum  `−div(σ_E(u) − p I) = f_u`
//! - cement    `n^F_0 ∂s^C/∂t + s^C div(∂u/∂t) + div q_C = f_C`,  `s^C = 1 − s`
//! - marrow    `n^F_0 ∂s^M/∂t + s^M div(∂u/∂t) + div q_M = f_M`,  `s^M = s`
//! - Darcy     `q_β = −(k_r^β(s) K / μ_β) ∇p`, Brooks–Corey `k_r`, `μ_β` constant or the
//!   Darcy-scale Carreau viscosity at `|w_β| = |q_β|/n^β`, `n^β = n^F_0 s^β` (implicit closure).
//!
//! Fields: `u = U τ x(1−x)y(1−y)z(1−z)(1,−1,1)`, `p = P(1 + τ S)`, `s = 1/2 + τ S/5`,
//! `S = sin πx sin πy sin πz`; `s ∈ [0.3, 0.7]` while `τ ≤ 1`.
//! Exercises every term: storage, deformation coupling with both saturations, both Darcy
//! fluxes with saturation-dependent mobilities, and (Carreau) the flux closure.

use super::fields::{
    bubble, direction, divergence_rate, exact_of, grad_p, momentum_source, point, wave, Dimension,
    Exact, Fields, TimeLaw,
};
use crate::dual::{jet, Dual};
use crate::error::{in_open, non_negative, positive, Error, Result};
use crate::laws::brooks_corey::{kr_cement, kr_marrow};
use crate::laws::rheology::Rheology;
use crate::scalar::Scalar;
use std::cell::RefCell;

/// Parameters of the two-phase case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPhase {
    /// Lamé shear modulus μ_L \[Pa\].
    pub mu_l_pa: f64,
    /// Lamé first parameter λ_L \[Pa\].
    pub lambda_l_pa: f64,
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Frozen porosity n^F_0 \[-\].
    pub porosity: f64,
    /// Brooks–Corey λ_bc \[-\].
    pub lambda_bc: f64,
    /// Cement rheology.
    pub cement: Rheology,
    /// Marrow rheology.
    pub marrow: Rheology,
    /// Displacement scale U \[m/s\] (multiplies τ(t)).
    pub u_scale_m_per_s: f64,
    /// Pressure scale P \[Pa\]: `p = P (1 + τ(t)/(1 s) · S)`.
    pub p_scale_pa: f64,
    /// 3D or plane strain.
    pub dimension: Dimension,
    /// Time factor.
    pub time_law: TimeLaw,
}

/// Sources of the two-phase case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPhaseSource {
    /// Momentum source \[N/m³\].
    pub f_u: [f64; 3],
    /// Cement balance source f_C \[1/s\].
    pub f_cement: f64,
    /// Marrow balance source f_M \[1/s\].
    pub f_marrow: f64,
}

impl TwoPhaseSource {
    /// Mixture balance source `f_C + f_M` (balance `div ∂u/∂t + div(q_C + q_M)`) \[1/s\].
    pub fn f_mixture(&self) -> f64 {
        self.f_cement + self.f_marrow
    }
}

/// Exact Darcy fluxes and effective viscosities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPhaseFluxes {
    /// Cement Darcy flux q_C \[m/s\].
    pub q_cement: [f64; 3],
    /// Marrow Darcy flux q_M \[m/s\].
    pub q_marrow: [f64; 3],
    /// Cement effective viscosity \[Pa s\].
    pub mu_cement_pa_s: f64,
    /// Marrow effective viscosity \[Pa s\].
    pub mu_marrow_pa_s: f64,
}

impl TwoPhase {
    /// Parameters of docs/verification.md §3.2: λ_L = μ_L = K = 1, μ_M = 1, μ_C = 10 (Newtonian),
    /// n^F = 0.8, λ_bc = 2, U = P = 1.
    pub fn spec_6_2(dimension: Dimension, time_law: TimeLaw) -> Self {
        TwoPhase {
            mu_l_pa: 1.0,
            lambda_l_pa: 1.0,
            permeability_m2: 1.0,
            porosity: 0.8,
            lambda_bc: 2.0,
            cement: Rheology::Newtonian { mu_pa_s: 10.0 },
            marrow: Rheology::Newtonian { mu_pa_s: 1.0 },
            u_scale_m_per_s: 1.0,
            p_scale_pa: 1.0,
            dimension,
            time_law,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        positive("mu_l_pa", self.mu_l_pa)?;
        non_negative("lambda_l_pa", self.lambda_l_pa)?;
        positive("permeability_m2", self.permeability_m2)?;
        in_open("porosity", self.porosity, 0.0, 1.0)?;
        positive("lambda_bc", self.lambda_bc)?;
        self.cement.validate()?;
        self.marrow.validate()?;
        if let TimeLaw::Saturating { time_constant_s } = self.time_law {
            positive("time_constant_s", time_constant_s)?;
        }
        Ok(())
    }

    /// Exact fields.
    pub fn exact(&self, x: [f64; 3], t: f64) -> Exact {
        exact_of(self, x, t)
    }

    /// `(q_C, q_M, μ_C, μ_M)` in `T` at `x = [x, y, z, t]`.
    pub fn fluxes_generic<T: Scalar>(&self, x: [T; 4]) -> Result<([T; 3], [T; 3], T, T)> {
        let s = self.s(x);
        let gp = grad_p(self, x);
        let k = self.permeability_m2;
        let n_c = (-s + 1.0) * self.porosity;
        let n_m = s * self.porosity;
        let (qc, mc) = self
            .cement
            .darcy_flux(kr_cement(s, self.lambda_bc), n_c, k, gp)?;
        let (qm, mm) = self
            .marrow
            .darcy_flux(kr_marrow(s, self.lambda_bc), n_m, k, gp)?;
        Ok((qc, qm, mc, mm))
    }

    /// Exact fluxes and effective viscosities at `(x, t)`.
    pub fn fluxes(&self, x: [f64; 3], t: f64) -> Result<TwoPhaseFluxes> {
        let (q_cement, q_marrow, mu_cement_pa_s, mu_marrow_pa_s) =
            self.fluxes_generic(point(x, t))?;
        Ok(TwoPhaseFluxes {
            q_cement,
            q_marrow,
            mu_cement_pa_s,
            mu_marrow_pa_s,
        })
    }

    /// Manufactured sources. Errors on invalid parameters or if a flux closure fails.
    pub fn source(&self, x: [f64; 3], t: f64) -> Result<TwoPhaseSource> {
        self.validate()?;
        let y = point(x, t);
        let failure: RefCell<Option<Error>> = RefCell::new(None);
        let q = jet(
            |a: [Dual<f64>; 4]| match self.fluxes_generic(a) {
                Ok((qc, qm, _, _)) => [qc[0], qc[1], qc[2], qm[0], qm[1], qm[2]],
                Err(e) => {
                    *failure.borrow_mut() = Some(e);
                    [Dual::cst(0.0); 6]
                }
            },
            y,
        );
        if let Some(e) = failure.into_inner() {
            return Err(e);
        }
        let div_qc = q[0].g[0] + q[1].g[1] + q[2].g[2];
        let div_qm = q[3].g[0] + q[4].g[1] + q[5].g[2];
        let [s] = jet(|a: [Dual<f64>; 4]| [self.s(a)], y);
        let (s_m, ds_m_dt) = (s.v, s.g[3]);
        let div_rate = divergence_rate(self, y);
        let n0 = self.porosity;
        Ok(TwoPhaseSource {
            f_u: momentum_source(self, self.mu_l_pa, self.lambda_l_pa, y),
            f_cement: -n0 * ds_m_dt + (1.0 - s_m) * div_rate + div_qc,
            f_marrow: n0 * ds_m_dt + s_m * div_rate + div_qm,
        })
    }
}

impl Fields for TwoPhase {
    fn u<T: Scalar>(&self, x: [T; 4]) -> [T; 3] {
        let b = bubble(self.dimension, &x) * self.time_law.tau(x[3]) * self.u_scale_m_per_s;
        direction(self.dimension).map(|d| b * d)
    }
    fn p<T: Scalar>(&self, x: [T; 4]) -> T {
        (wave(self.dimension, &x) * self.time_law.tau(x[3]) + 1.0) * self.p_scale_pa
    }
    fn s<T: Scalar>(&self, x: [T; 4]) -> T {
        wave(self.dimension, &x) * self.time_law.tau(x[3]) * 0.2 + 0.5
    }
}
