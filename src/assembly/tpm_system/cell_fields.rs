//! Quantities derived from an evaluated state, for the balance test and for output.
//!
//! The volume rates of each phase summed over the interior boxes (storage, deformation,
//! outflow, injection, sources), whose relative defect is the volume-balance test of a step;
//! the per-cell viscosities and Darcy velocities of the fluids, display quantities averaged
//! over a cell's faces; and the unknowns of one field as a vector over vertices.

use super::phase::{phase_states, PhaseAtVertex};
use super::TpmSystem;
use crate::assembly::dof_map::DofMap;
use crate::error::Result;
use crate::physics::flux_closure::ClosureInput;
use crate::problem::Field;

/// Volume rates of one phase at the last evaluated state [m³/s], summed over interior boxes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseRates {
    /// Σ |B_i| n^F_0 (s_i − s_i,old)/Δt.
    pub storage: f64,
    /// Σ ∫ s_h div(u̇_h) N_i dΩ (the pore space opened by the skeleton).
    pub deformation: f64,
    /// Flux into Dirichlet vertices (leakage through open boundaries).
    pub outflow: f64,
    /// Injection through inlet tags.
    pub injection: f64,
    /// Σ ∫_{B_i} f_β dV: volume sources of the balance (manufactured solutions), interior boxes.
    /// Balance: storage + deformation + outflow = injection + source.
    pub source: f64,
}

impl PhaseRates {
    /// `storage + deformation + outflow − injection − source` (zero when the balance closes).
    pub fn defect(&self) -> f64 {
        self.storage + self.deformation + self.outflow - self.injection - self.source
    }

    /// The sum of the magnitudes of the balance's terms (the scale of [`Self::defect`]).
    pub fn volume_scale(&self) -> f64 {
        self.storage.abs()
            + self.deformation.abs()
            + self.outflow.abs()
            + self.injection.abs()
            + self.source.abs()
    }

    /// Relative volume-balance defect `|storage + deformation + outflow − injection − source|`
    /// over the sum of the magnitudes of those terms (Δt cancels); 0 when every term vanishes,
    /// +∞ for a non-zero (or NaN) defect without any volume term.
    pub fn relative_defect(&self) -> f64 {
        let defect = self.defect();
        let scale = self.volume_scale();
        if scale > 0.0 {
            defect.abs() / scale
        } else if defect == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

/// Per-cell fluid quantities for output: viscosity and Darcy velocity of each fluid.
#[derive(Debug, Clone, Default)]
pub struct CellFluidFields {
    /// Effective viscosity of the first fluid (cement), mean over the cell's 12 faces [Pa s].
    pub mu_first: Vec<f64>,
    /// Effective viscosity of the second fluid (marrow/air) [Pa s] (empty if single-phase).
    pub mu_second: Vec<f64>,
    /// Darcy velocity of the first fluid at the cell centre [m/s].
    pub q_first: Vec<[f64; 3]>,
    /// Darcy velocity of the second fluid [m/s] (empty if single-phase).
    pub q_second: Vec<[f64; 3]>,
}

impl TpmSystem<'_> {
    /// Viscosities and Darcy velocities per cell at state `x`: q_β = −λ̄_β K ∇p̄ with ∇p̄ and the
    /// upwind mobility λ̄_β averaged over the cell's 12 sub-control-volume faces (a display
    /// quantity; the balances use the face fluxes themselves).
    pub fn cell_fluid_fields(&self, x: &[f64]) -> Result<CellFluidFields> {
        let bs = self.dofs.block;
        let mut out = CellFluidFields::default();
        let two = self.dofs.s.is_some();
        for (c, cell) in self.mesh.cells.iter().enumerate() {
            let mat = self.problem.materials[self.mesh.material[c] as usize];
            let mut p = [0.0; 8];
            let mut s = [1.0; 8];
            for a in 0..8 {
                p[a] = x[cell[a] * bs + self.dofs.p];
                if let Some(so) = self.dofs.s {
                    s[a] = x[cell[a] * bs + so];
                }
            }
            let mut gbar = [0.0; 3];
            let mut mu_sum = [0.0; 2];
            let mut lam_sum = [0.0; 2];
            for f in &self.geometry.scvf[c] {
                let mut gp = [0.0; 3];
                for k in 0..8 {
                    for d in 0..3 {
                        gp[d] += p[k] * f.grad[k][d];
                    }
                }
                for d in 0..3 {
                    gbar[d] += gp[d] / 12.0;
                }
                let gnorm = (gp[0] * gp[0] + gp[1] * gp[1] + gp[2] * gp[2]).sqrt();
                let ft = -(gp[0] * f.area_normal[0]
                    + gp[1] * f.area_normal[1]
                    + gp[2] * f.area_normal[2]);
                let up = if ft >= 0.0 {
                    f.local[0] as usize
                } else {
                    f.local[1] as usize
                };
                let states = phase_states(&self.problem.physics.phases, s[up]);
                for (ph, &PhaseAtVertex { law, kr, sb, .. }) in
                    states[..1 + usize::from(two)].iter().enumerate()
                {
                    let mu = if law.is_newtonian() {
                        law.carreau.mu_0_pa_s
                    } else {
                        let input = ClosureInput {
                            k_r: kr,
                            phase_fraction: mat.porosity * sb.max(0.0),
                            permeability_m2: mat.permeability_m2,
                            grad_p_pa_per_m: gnorm,
                        };
                        law.closure(&input, &self.options.closure)?.mu_pa_s
                    };
                    mu_sum[ph] += mu / 12.0;
                    lam_sum[ph] += kr / mu / 12.0;
                }
            }
            let q = |l: f64| {
                [
                    -l * mat.permeability_m2 * gbar[0],
                    -l * mat.permeability_m2 * gbar[1],
                    -l * mat.permeability_m2 * gbar[2],
                ]
            };
            out.mu_first.push(mu_sum[0]);
            out.q_first.push(q(lam_sum[0]));
            if two {
                out.mu_second.push(mu_sum[1]);
                out.q_second.push(q(lam_sum[1]));
            }
        }
        Ok(out)
    }
}

/// The field of unknown `field` as a vector over vertices.
pub fn vertex_field(dofs: &DofMap, x: &[f64], field: Field) -> Option<Vec<f64>> {
    dofs.index(0, field)?;
    Some(
        (0..dofs.n_vertices)
            .map(|v| x[dofs.index(v, field).expect("field present")])
            .collect(),
    )
}
