//! Terzaghi 1D consolidation of a single-phase Biot column with incompressible constituents.
//!
//! Column `0 ≤ z ≤ H` (z up from the base), uniaxial strain (`u = (0, 0, u_z(z, t))`):
//! - base `z = 0`: fixed (`u_z = 0`) and impermeable (`∂p/∂z = 0`);
//! - top `z = H`: drained (`p = 0`) and loaded by a compressive traction of magnitude `q_0`,
//!   i.e. `(σ_E − p I)·e_z = −q_0 e_z`; since `p = 0` there this is also the effective traction;
//! - lateral walls (in 3D): roller, no normal displacement, no flux;
//! - load applied at `t = 0⁺` and held; `u = 0`, `p = 0` before. With incompressible
//!   constituents the instantaneous response is undrained: no deformation, `p(z, 0⁺) = q_0`.
//!
//! Equations: `∂z(M ∂z u_z − p) = 0` ⇒ `M ∂z u_z = p − q_0` (`M = λ_L + 2μ_L`), and
//! `∂t ∂z u_z + ∂z q = 0`, `q = −(K/μ_f) ∂z p` ⇒ `∂t p = c_v ∂zz p`, `c_v = K M / μ_f`.
//! Solution with `α_k = (2k+1)π/2`, `T_v = c_v t/H²`:
//!
//! `p(z, t) = q_0 Σ_k (2(−1)^k/α_k) cos(α_k z/H) e^(−α_k² T_v)`
//!
//! `u_z(z, t) = −(q_0/M) [z − Σ_k (2(−1)^k H/α_k²) sin(α_k z/H) e^(−α_k² T_v)]`
//!
//! settlement `w(t) = −u_z(H, t) = (q_0 H/M) [1 − Σ_k (2/α_k²) e^(−α_k² T_v)]`.

use crate::error::{positive, Error, Result};
use std::f64::consts::PI;

/// Parameters of the Terzaghi column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerzaghiParams {
    /// Column height H \[m\].
    pub height_m: f64,
    /// Load magnitude q_0 \[Pa\] (compressive traction at the top).
    pub load_pa: f64,
    /// Lamé shear modulus μ_L \[Pa\].
    pub mu_l_pa: f64,
    /// Lamé first parameter λ_L \[Pa\].
    pub lambda_l_pa: f64,
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Fluid viscosity μ_f \[Pa s\].
    pub mu_fluid_pa_s: f64,
}

/// The Terzaghi solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terzaghi {
    /// Parameters.
    pub params: TerzaghiParams,
}

/// Series terms are summed until `e^(−α_k² T_v)` drops below this.
const TAIL: f64 = 1e-18;
/// Cap on series terms (reached for `T_v` below ~1e-11).
const MAX_TERMS: usize = 2_000_000;

impl Terzaghi {
    /// Validates the parameters.
    pub fn new(params: TerzaghiParams) -> Result<Self> {
        positive("height_m", params.height_m)?;
        if !params.load_pa.is_finite() {
            return Err(Error::invalid("load_pa", params.load_pa, "a finite number"));
        }
        positive("mu_l_pa", params.mu_l_pa)?;
        if !(params.lambda_l_pa.is_finite() && params.lambda_l_pa > -2.0 / 3.0 * params.mu_l_pa) {
            return Err(Error::invalid(
                "lambda_l_pa",
                params.lambda_l_pa,
                "a finite number > -2/3 mu_l_pa",
            ));
        }
        positive("permeability_m2", params.permeability_m2)?;
        positive("mu_fluid_pa_s", params.mu_fluid_pa_s)?;
        Ok(Terzaghi { params })
    }

    /// Constrained (oedometric) modulus `M = λ_L + 2μ_L` \[Pa\].
    pub fn oedometric_modulus_pa(&self) -> f64 {
        self.params.lambda_l_pa + 2.0 * self.params.mu_l_pa
    }

    /// Consolidation coefficient `c_v = K M/μ_f` \[m²/s\].
    pub fn consolidation_coefficient_m2_per_s(&self) -> f64 {
        self.params.permeability_m2 * self.oedometric_modulus_pa() / self.params.mu_fluid_pa_s
    }

    /// Dimensionless time `T_v = c_v t/H²`.
    pub fn time_factor(&self, t_s: f64) -> f64 {
        self.consolidation_coefficient_m2_per_s() * t_s / (self.params.height_m.powi(2))
    }

    /// Number of terms so that the first neglected exponential is below `TAIL`.
    fn terms(&self, tv: f64) -> Result<usize> {
        // α_K² T_v ≥ −ln TAIL ⇒ K ≥ (sqrt(−ln TAIL / T_v) − π/2)/π.
        let k = ((-TAIL.ln() / tv).sqrt() / PI).ceil() as usize + 1;
        if k > MAX_TERMS {
            return Err(Error::numerical(
                "Terzaghi series",
                format!("T_v = {tv} needs {k} terms (more than {MAX_TERMS}); use a later time"),
            ));
        }
        Ok(k)
    }

    fn check(&self, z_m: f64, t_s: f64) -> Result<f64> {
        let h = self.params.height_m;
        if !(z_m.is_finite() && (0.0..=h).contains(&z_m)) {
            return Err(Error::invalid("z_m", z_m, &format!("a number in [0, {h}]")));
        }
        if !(t_s.is_finite() && t_s >= 0.0) {
            return Err(Error::invalid("t_s", t_s, "a finite number >= 0"));
        }
        Ok(self.time_factor(t_s))
    }

    /// Pore pressure `p(z, t)` \[Pa\]; `t = 0` gives the undrained value `q_0` (0 at the top).
    pub fn pressure(&self, z_m: f64, t_s: f64) -> Result<f64> {
        let tv = self.check(z_m, t_s)?;
        let (h, q0) = (self.params.height_m, self.params.load_pa);
        if tv == 0.0 {
            return Ok(if z_m < h { q0 } else { 0.0 });
        }
        let mut sum = 0.0;
        for k in 0..self.terms(tv)? {
            let a = (2 * k + 1) as f64 * PI / 2.0;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * 2.0 / a * (a * z_m / h).cos() * (-a * a * tv).exp();
        }
        Ok(q0 * sum)
    }

    /// Vertical displacement `u_z(z, t)` \[m\] (negative: downward).
    pub fn displacement(&self, z_m: f64, t_s: f64) -> Result<f64> {
        let tv = self.check(z_m, t_s)?;
        let (h, q0, m) = (
            self.params.height_m,
            self.params.load_pa,
            self.oedometric_modulus_pa(),
        );
        if tv == 0.0 {
            return Ok(0.0);
        }
        let mut sum = 0.0;
        for k in 0..self.terms(tv)? {
            let a = (2 * k + 1) as f64 * PI / 2.0;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * 2.0 * h / (a * a) * (a * z_m / h).sin() * (-a * a * tv).exp();
        }
        Ok(-(q0 / m) * (z_m - sum))
    }

    /// Settlement of the top `w(t) = −u_z(H, t)` \[m\], `w(∞) = q_0 H/M`.
    pub fn settlement(&self, t_s: f64) -> Result<f64> {
        let tv = self.check(0.0, t_s)?;
        let (h, q0, m) = (
            self.params.height_m,
            self.params.load_pa,
            self.oedometric_modulus_pa(),
        );
        if tv == 0.0 {
            return Ok(0.0);
        }
        let mut sum = 0.0;
        for k in 0..self.terms(tv)? {
            let a = (2 * k + 1) as f64 * PI / 2.0;
            sum += 2.0 / (a * a) * (-a * a * tv).exp();
        }
        Ok(q0 * h / m * (1.0 - sum))
    }

    /// Degree of consolidation `U = w(t)/w(∞)` \[-\].
    pub fn degree_of_consolidation(&self, t_s: f64) -> Result<f64> {
        let w_inf = self.params.load_pa * self.params.height_m / self.oedometric_modulus_pa();
        Ok(self.settlement(t_s)? / w_inf)
    }
}
