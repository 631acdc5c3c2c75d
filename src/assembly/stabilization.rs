//! Pressure stabilisation of the equal-order pair (Q1 Galerkin displacement, Q1 box pressure),
//! docs/numerics.md §5.
//!
//! The pair is not inf-sup stable: at small K·Δt (a pressure boundary layer thinner than one
//! cell) the first-step pressure next to a drained, loaded boundary is a checkerboard
//! (`verification/cases/equal-order`). The fluid-pressure Laplacian stabilisation of Aguilar,
//! Gaspar, Lisbona & Rodrigo (Int. J. Numer. Meth. Engng 75, 2008, "Numerical stabilization of
//! Biot's consolidation model by a perturbation on the flow equation") adds to the fluid
//! balance the consistent perturbation
//!
//! ```text
//!   − div( τ ∇(∂p/∂t) ),   τ = c_τ h² / (4 (λ_L + 2 μ_L))            [m²/Pa]
//! ```
//!
//! which vanishes like h² for smooth p, so the convergence orders of the scheme are kept;
//! c_τ = 1 is the value for which their 1D analysis of linear elements gives a monotone
//! first-step pressure (λ_L + 2μ_L the P-wave/oedometric modulus \[Pa\]).
//!
//! Discretisation (the box form of the Darcy flux, docs/model.md §4): through every interior
//! sub-control-volume face f of a cell, from box i to box j, the volume flux \[m³/s\]
//!
//! ```text
//!   F_f = − (1/Δt) (1/(4 (λ_L + 2 μ_L))) c_τ (G ∇(p_h − p_h,old))(x_f) · n_f A_f,
//!   G = J Jᵀ at the cell centre,
//! ```
//!
//! with J = ∂x/∂ξ the Jacobian of the map from the reference cube [0, 1]³: on an axis-parallel
//! cell of edges h_x, h_y, h_z, G = diag(h_x², h_y², h_z²), i.e. h² taken along each direction
//! (a column of long thin cells is stabilised with its short axial h), and G transforms like a
//! tensor on distorted cells. The flux enters the residual like a Darcy flux (+F in row i,
//! −F in row j) and is linear in p: ∂F/∂p_k = −(c_τ/(4(λ+2μ)Δt)) ∇N_k · (G n_f A_f).
//!
//! Two-phase: the flux is a total volume flux; it is split between the cement (row of p) and
//! marrow (row of s) balances by the saturations s^C = 1 − s, s^M = s at the upwind vertex of
//! F (the vertex it leaves), like the phase fluxes, so the sum of the two balances carries the
//! single-phase perturbation and a box holding one fluid does not receive the other.
//! Into a Dirichlet (constrained) row the flux counts as outflow of the phase (the per-step
//! volume balance closes, docs/model.md §5). A steady solve (Δt = ∞) and a rigid skeleton have no
//! perturbation.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::tpm_system::{LocalLayout, TpmSystem};

/// Which pressure stabilisation the assembly adds (an [`super::tpm_system::AssemblyOptions`]
/// field; default off: it keeps the measured orders of Terzaghi, Biot and two-phase MMS but
/// raises the two-phase MMS pressure error constant, 13 % at h = 1/32, see
/// `verification/cases/equal-order/README.md`).
///
/// In a scenario: `[discretization] pressure_stabilization = { method = "off" }` (default) or
/// `{ method = "fluid-pressure-laplacian", factor = 1.0 }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PressureStabilization {
    /// No stabilisation (the plain equal-order scheme).
    #[default]
    Off,
    /// Fluid-pressure Laplacian of Aguilar et al. (2008), τ = `factor` · h²/(4(λ_L + 2μ_L));
    /// `factor` = 1 is the standard choice.
    FluidPressureLaplacian {
        /// c_τ \[-\] (> 0).
        factor: f64,
    },
}

impl PressureStabilization {
    /// The standard fluid-pressure Laplacian stabilisation (c_τ = 1).
    pub const STANDARD: PressureStabilization =
        PressureStabilization::FluidPressureLaplacian { factor: 1.0 };

    /// True if a term is added.
    pub fn is_active(&self) -> bool {
        matches!(self, PressureStabilization::FluidPressureLaplacian { factor } if *factor > 0.0)
    }
}

/// G = J Jᵀ at the cell centre \[m²\].
pub fn metric(coords: &[[f64; 3]; 8]) -> [[f64; 3]; 3] {
    let j = crate::fe::q1::jacobian(coords, [0.5; 3]);
    let mut g = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            g[a][b] = (0..3).map(|d| j[a][d] * j[b][d]).sum();
        }
    }
    g
}

/// Add the stabilisation flux of the 12 interior scvfs of cell `c` of `sys` to the local
/// residual `rl` (8 vertices × block rows, the layout of `TpmSystem::cell_terms`) and its exact
/// derivative to the local Jacobian `jl` (entries where `layout` puts them), at the cell's vertex
/// pressures `p` \[Pa\] and marrow saturations `s` (1 single-phase) of the evaluated state (the
/// old pressures from `sys.x_old`). Returns the flux into constrained rows per phase \[m³/s\]
/// (to add to [`super::tpm_system::PhaseRates::outflow`]). Does nothing (returns zeros) if the option is off,
/// the skeleton is rigid or the solve is steady.
pub fn add_cell_terms(
    sys: &TpmSystem<'_>,
    c: usize,
    p: &[f64; 8],
    s: &[f64; 8],
    rl: &mut [f64],
    mut jl: Option<&mut [f64]>,
    layout: &LocalLayout,
) -> [f64; 2] {
    let mut outflow = [0.0; 2];
    let PressureStabilization::FluidPressureLaplacian { factor } =
        sys.options.pressure_stabilization
    else {
        return outflow;
    };
    if factor <= 0.0 || sys.dofs.u.is_none() || !sys.dt_s.is_finite() {
        return outflow;
    }
    let (bs, po, so) = (sys.dofs.block, sys.dofs.p, sys.dofs.s);
    let cell = sys.mesh.cells[c];
    let lame = sys.problem.materials[sys.mesh.material[c] as usize].lame;
    let m = lame.lambda_pa + 2.0 * lame.mu_pa;
    let coef = factor / (sys.dt_s * 4.0 * m);
    let g = metric(&sys.mesh.cell_coords(c));
    let p_old: [f64; 8] = std::array::from_fn(|a| sys.x_old[cell[a] * bs + po]);
    let fixed = |a: usize, ph: usize| match (ph, so) {
        (0, _) => sys.is_fixed(cell[a] * bs + po),
        (_, Some(so)) => sys.is_fixed(cell[a] * bs + so),
        _ => false,
    };
    for f in &sys.geometry.scvf[c] {
        let (i, j) = (f.local[0] as usize, f.local[1] as usize);
        // G n A (G symmetric).
        let mut gn = [0.0; 3];
        for a in 0..3 {
            for b in 0..3 {
                gn[a] += g[a][b] * f.area_normal[b];
            }
        }
        // dF/dp_k and F.
        let mut d = [0.0; 8];
        let mut flux = 0.0;
        for k in 0..8 {
            let gk = f.grad[k];
            d[k] = -coef * (gk[0] * gn[0] + gk[1] * gn[1] + gk[2] * gn[2]);
            flux += d[k] * (p[k] - p_old[k]);
        }
        let up = if flux >= 0.0 { i } else { j };
        // (row, weight, d weight / d s_up) per phase.
        let parts = match so {
            Some(so) => [(po, 1.0 - s[up], -1.0), (so, s[up], 1.0)],
            None => [(po, 1.0, 0.0), (po, 0.0, 0.0)],
        };
        let n_phases = if so.is_some() { 2 } else { 1 };
        for (ph, &(row, w, dw)) in parts[..n_phases].iter().enumerate() {
            let fl = w * flux;
            rl[i * bs + row] += fl;
            rl[j * bs + row] -= fl;
            let (fi, fj) = (fixed(i, ph), fixed(j, ph));
            if fj && !fi {
                outflow[ph] += fl;
            } else if fi && !fj {
                outflow[ph] -= fl;
            }
            if let Some(jl) = jl.as_deref_mut() {
                for k in 0..8 {
                    jl[layout.at(i * bs + row, k * bs + po)] += w * d[k];
                    jl[layout.at(j * bs + row, k * bs + po)] -= w * d[k];
                }
                if let Some(so) = so {
                    jl[layout.at(i * bs + row, up * bs + so)] += dw * flux;
                    jl[layout.at(j * bs + row, up * bs + so)] -= dw * flux;
                }
            }
        }
    }
    outflow
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_of_a_box_is_the_squared_edges() {
        // Axis-parallel cell 0.025 × 0.1 × 0.2 m: G = diag(h_x², h_y², h_z²).
        let (hx, hy, hz) = (0.025, 0.1, 0.2);
        let coords: [[f64; 3]; 8] = std::array::from_fn(|k| {
            let r = crate::fe::q1::REF_VERTICES[k];
            [r[0] * hx, r[1] * hy, r[2] * hz]
        });
        let g = metric(&coords);
        let want = [
            [hx * hx, 0.0, 0.0],
            [0.0, hy * hy, 0.0],
            [0.0, 0.0, hz * hz],
        ];
        for a in 0..3 {
            for b in 0..3 {
                assert!((g[a][b] - want[a][b]).abs() < 1e-15, "{a}{b}: {}", g[a][b]);
            }
        }
    }

    #[test]
    fn only_a_positive_factor_is_active() {
        assert!(!PressureStabilization::Off.is_active());
        assert!(PressureStabilization::STANDARD.is_active());
        assert!(!PressureStabilization::FluidPressureLaplacian { factor: 0.0 }.is_active());
    }
}
