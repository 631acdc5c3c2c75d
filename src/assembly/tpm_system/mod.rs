//! The monolithic TPM system: residual and exact Jacobian of momentum (Galerkin Q1) and the
//! two fluid balances (box method, full upwinding, mass lumping, implicit Euler), docs/model.md §2–5.
//!
//! Residual rows per vertex i (only those the physics needs):
//!
//! - momentum (δu): ∫ σ_E(u_h) : ε(δu) − p_h div δu dΩ − ∫ f_u·δu dΩ − ∫_Γ t̄·δu dΓ
//! - first fluid, cement (δp): |B_i| n^F_0 (s^C_i − s^C_i,old)/Δt + s^C_i ∫ div(u_h − u_h,old)/Δt N_i dΩ
//!   + Σ_f F_C,f − Q_i − ∫_{B_i} f_C dV
//! - second fluid, marrow (δs): the same with s^M = s and no injection.
//!
//! Flux through a sub-control-volume face f from box i to box j:
//! F̃_f = −K ∇p_h(x_f)·n_f A_f, F_β,f = λ_β(s_up) F̃_f with the upwind vertex `up` the one the
//! phase flows out of (i if F̃ ≥ 0, else j) and λ_β = k_r^β/μ_β, μ_β from the implicit flux
//! closure (Newtonian fluids skip it). The single-phase system is the same with s^C ≡ 1,
//! k_r = 1 and no storage term (incompressible constituents).
//!
//! Dirichlet rows are replaced by x − x̄; fluxes into Dirichlet vertices are computed from the
//! interior side like any other and summed as the outflow of each phase, so every interior box
//! conserves exactly and the volume balance closes (docs/model.md §5).
//!
//! The parts, by what they compute:
//!
//! - this file: the system ([`TpmSystem`], [`AssemblyOptions`]), its set-up, and what Newton
//!   and the time stepping ask of it ([`NonlinearSystem`], [`SteppedSystem`]);
//! - `phase.rs`: the fluids' state at a vertex, the face viscosity and mobility derivatives,
//!   and the saturation steps taken in ψ = z^m toward a degenerate k_r;
//! - `constraints.rs`: the initial state, the Dirichlet, injection and traction data and
//!   their terms in an assembly;
//! - `cell_kernel.rs`: one cell's residual and local Jacobian (momentum, deformation,
//!   storage, sources, face fluxes) and where it puts the local entries ([`LocalLayout`]);
//! - `scatter.rs`: the assembly over cells in batches, the scatter by vertex ranges that
//!   keeps every sum in cell order, and the constant parts of the Jacobian;
//! - `cell_fields.rs`: the phases' volume rates ([`PhaseRates`]), per-cell viscosities and
//!   Darcy velocities ([`CellFluidFields`]) and vertex fields.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

mod cell_fields;
mod cell_kernel;
mod constraints;
mod phase;
mod scatter;

pub use cell_fields::{vertex_field, CellFluidFields, PhaseRates};
pub use cell_kernel::LocalLayout;
pub(crate) use phase::{phase_states, saturation_step, saturation_step_limit, FaceViscosity};

use cell_kernel::{scv_quadrature_of, ScvPoint};
use constraints::{BoundaryData, FixedDof};
use scatter::ConstantJacobian;

use super::dof_map::DofMap;
use super::mechanics_cache::MechanicsCache;
use super::mechanics_element::MechanicsElement;
use super::sparsity::BlockPattern;
use crate::error::{Error, FirstError, Result};
use crate::fe::box_geometry::BoxGeometry;
use crate::fe::cell_quadrature::{cell_quadrature, QuadPoint};
use crate::mesh::HexMesh;
use crate::physics::flux_closure::ClosureParams;
use crate::problem::{Phases, Problem};
use crate::solver::csc_matrix::CscMatrix;
use crate::solver::newton::NonlinearSystem;
use crate::time::adaptive_euler::SteppedSystem;
use rayon::prelude::*;

/// Assembly options.
#[derive(Debug, Clone, Copy)]
pub struct AssemblyOptions {
    /// Parameters of the rheology closure at every flux face.
    pub closure: ClosureParams,
    /// Largest saturation change per Newton iteration (limits the update, docs/verification.md §6.4).
    pub max_saturation_change: f64,
    /// Pressure stabilisation of the equal-order u–p pair (coupled mechanics only; default
    /// off), see [`super::stabilization`].
    pub pressure_stabilization: super::stabilization::PressureStabilization,
    /// Keep the constant element operators of the momentum balance and the constant parts
    /// of the Jacobian (momentum rows, the deformation term's displacement columns) in
    /// memory, within [`MECHANICS_CACHE_BYTES`] (default true). False recomputes them at
    /// every assembly, as meshes beyond that budget do; the two give the same system up to
    /// round-off (`tests/assembly_jacobian.rs`).
    pub cache_mechanics: bool,
}

impl Default for AssemblyOptions {
    fn default() -> Self {
        AssemblyOptions {
            closure: ClosureParams::default(),
            max_saturation_change: 0.2,
            pressure_stabilization: Default::default(),
            cache_mechanics: true,
        }
    }
}

/// The nonlinear system of one implicit Euler step.
pub struct TpmSystem<'a> {
    /// Mesh.
    pub mesh: &'a HexMesh,
    /// Box geometry of the mesh.
    pub geometry: &'a BoxGeometry,
    /// Physics, materials, boundary conditions.
    pub problem: &'a Problem,
    /// Unknown layout.
    pub dofs: DofMap,
    /// Options.
    pub options: AssemblyOptions,
    pattern: BlockPattern,
    quadrature: Vec<Vec<QuadPoint>>,
    /// The constant momentum/deformation operators of the cells, each distinct one stored once
    /// (empty when over the memory budget [`MECHANICS_CACHE_BYTES`]: then computed at each
    /// assembly).
    mechanics: MechanicsCache,
    /// The constant parts of the Jacobian and the flow block the cells scatter into instead
    /// ([`ConstantJacobian`]). `None` without displacement unknowns, without the element cache
    /// or beyond [`MECHANICS_CACHE_BYTES`]: then the cells scatter everything.
    constant_jacobian: Option<ConstantJacobian>,
    scv_quadrature: Vec<[[ScvPoint; 8]; 8]>,
    fixed: Vec<FixedDof>,
    is_fixed: Vec<bool>,
    injection: Vec<(usize, f64)>,
    traction: Vec<(usize, [f64; 3])>,
    /// Time at the end of the step \[s\].
    pub time_s: f64,
    /// Step length \[s\] (`f64::INFINITY` for a steady problem).
    pub dt_s: f64,
    /// State at the beginning of the step.
    pub x_old: Vec<f64>,
    /// Rates of the first (cement) and second (marrow) fluid at the last evaluated state.
    pub rates: [PhaseRates; 2],
    /// Number of rheology-closure evaluations so far (0 for Newtonian fluids).
    pub closure_calls: u64,
    /// Element residual and Jacobian buffers of one assembly batch, kept between evaluations
    /// (allocating and zeroing them anew took 2 % of the samples of a Buckley–Leverett column
    /// run at 1600 cells). Each cell zeroes the parts the scatter reads before it writes them.
    element_buffers: (Vec<f64>, Vec<f64>),
    /// The flow block of `constant_jacobian` holds the last evaluation with a Jacobian,
    /// Dirichlet rows included ([`NonlinearSystem::flow_block_values`]).
    flow_block_current: bool,
}

/// Memory budget of the cached element operators of the momentum balance \[bytes\]: 6 KiB per
/// distinct operator ([`MechanicsCache`]) and 4 bytes per cell, so meshes with up to about
/// 350 000 distinct operators keep them (2 GiB); larger ones recompute them at every
/// assembly.
pub const MECHANICS_CACHE_BYTES: usize = 2 << 30;

impl<'a> TpmSystem<'a> {
    /// Set up the system: unknown layout, pattern, quadrature, boundary data.
    pub fn new(
        mesh: &'a HexMesh,
        geometry: &'a BoxGeometry,
        problem: &'a Problem,
        options: AssemblyOptions,
    ) -> Result<Self> {
        let nv = mesh.vertices.len();
        let dofs = DofMap::new(&problem.physics, nv);
        for (c, &m) in mesh.material.iter().enumerate() {
            if m as usize >= problem.materials.len() {
                return Err(Error::Mesh {
                    message: format!(
                        "cell {c} has material id {m} but only {} material(s) are defined",
                        problem.materials.len()
                    ),
                });
            }
        }
        let pattern = BlockPattern::new(mesh, dofs.block);
        let needs_quadrature = dofs.u.is_some();
        // Per-cell set-up in parallel, written in cell order, the first failing cell in cell
        // order reported (independent of the number of threads; see [`FirstError`]).
        let mut quadrature = Vec::new();
        if needs_quadrature {
            let bad = FirstError::default();
            (0..mesh.cells.len())
                .into_par_iter()
                .map(|c| {
                    cell_quadrature(mesh, c, 2).unwrap_or_else(|e| {
                        bad.record(c, e);
                        Vec::new()
                    })
                })
                .collect_into_vec(&mut quadrature);
            bad.into_result()?;
        }
        let mechanics = if needs_quadrature && options.cache_mechanics {
            MechanicsCache::build(mesh.cells.len(), MECHANICS_CACHE_BYTES, |c| {
                let lame = problem.materials[mesh.material[c] as usize].lame;
                MechanicsElement::new(&quadrature[c], lame.mu_pa, lame.lambda_pa)
            })
            .unwrap_or_default()
        } else {
            MechanicsCache::default()
        };
        // Written in place (2 KiB per cell; see [`FirstError`]).
        let mut scv_quadrature = Vec::new();
        if problem.sources.is_some() {
            let bad = FirstError::default();
            (0..mesh.cells.len())
                .into_par_iter()
                .map(|c| {
                    scv_quadrature_of(mesh, c).unwrap_or_else(|e| {
                        bad.record(c, e);
                        [[ScvPoint::default(); 8]; 8]
                    })
                })
                .collect_into_vec(&mut scv_quadrature);
            bad.into_result()?;
        }
        let BoundaryData {
            fixed,
            is_fixed,
            injection,
            traction,
        } = BoundaryData::new(mesh, geometry, problem, &dofs, &pattern)?;
        let constant_jacobian =
            ConstantJacobian::of(&pattern, &mesh.cells, &mechanics, &dofs, &fixed);
        let x_old = vec![0.0; dofs.len()];
        Ok(TpmSystem {
            mesh,
            geometry,
            problem,
            dofs,
            options,
            pattern,
            quadrature,
            mechanics,
            constant_jacobian,
            scv_quadrature,
            fixed,
            is_fixed,
            injection,
            traction,
            time_s: 0.0,
            dt_s: f64::INFINITY,
            x_old,
            rates: [PhaseRates::default(); 2],
            closure_calls: 0,
            element_buffers: (Vec::new(), Vec::new()),
            flow_block_current: false,
        })
    }

    /// Distinct momentum element operators kept for the cells (0: not kept, computed at every
    /// assembly; see [`MechanicsCache`]).
    pub fn distinct_mechanics_operators(&self) -> usize {
        self.mechanics.distinct_len()
    }

    /// Entries of one cell's Jacobian buffer in an assembly with Jacobian: the flow rows and
    /// columns alone, (8 · flow unknowns)², where the constant momentum parts are kept
    /// ([`LocalLayout`]), else (8 · block)².
    pub fn local_jacobian_len(&self) -> usize {
        LocalLayout::of(self.dofs.block, self.constant_jacobian.as_ref()).len()
    }

    fn reference_length(&self) -> f64 {
        let (lo, hi) = self.mesh.bounding_box();
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    }
}

impl NonlinearSystem for TpmSystem<'_> {
    fn len(&self) -> usize {
        self.dofs.len()
    }

    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: Option<&mut CscMatrix>,
    ) -> Result<()> {
        self.assemble(x, r, jacobian)
    }

    /// The compact flow block of coupled systems with the constant Jacobian parts (see
    /// `ConstantJacobian::flow`).
    fn flow_block_values(&self) -> Option<&[f64]> {
        match &self.constant_jacobian {
            Some(c) if self.flow_block_current => Some(c.flow.values()),
            _ => None,
        }
    }

    /// The constant momentum rows stay as an earlier evaluation left them (see
    /// `TpmSystem::assemble_with`).
    fn evaluate_refresh(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: &mut CscMatrix,
    ) -> Result<()> {
        self.assemble_with(x, r, Some(jacobian), true)
    }

    /// The largest relative volume-balance defect over the phases, at the last evaluated state.
    fn balance_defect(&self) -> f64 {
        let phases = if self.dofs.s.is_some() { 2 } else { 1 };
        self.rates[..phases]
            .iter()
            .map(PhaseRates::relative_defect)
            .fold(0.0, f64::max)
    }

    fn jacobian_pattern(&self) -> CscMatrix {
        self.pattern.matrix.clone()
    }

    fn variable_scale(&self) -> Vec<f64> {
        let p_ref = self.problem.pressure_scale_pa;
        let lame = self.problem.materials[0].lame;
        let u_ref = p_ref * self.reference_length() / (2.0 * lame.mu_pa + lame.lambda_pa);
        let mut v = vec![1.0; self.dofs.len()];
        for vert in 0..self.dofs.n_vertices {
            let base = vert * self.dofs.block;
            v[base + self.dofs.p] = p_ref;
            if let Some(u) = self.dofs.u {
                for k in 0..3 {
                    v[base + u + k] = u_ref;
                }
            }
        }
        v
    }

    fn flow_blocks(&self) -> Option<(usize, usize)> {
        // Per vertex the flow unknowns are (p) or (p, s), pressure first.
        Some((1 + usize::from(self.dofs.s.is_some()), 0))
    }

    fn block_split(&self) -> Option<Vec<bool>> {
        let u = self.dofs.u?;
        Some(
            (0..self.dofs.len())
                .map(|i| (u..u + 3).contains(&(i % self.dofs.block)))
                .collect(),
        )
    }

    /// Saturation steps toward a degenerate end of the relative permeability are taken in the
    /// variable ψ = s^m in which the vanishing mobility is linear (m the Brooks–Corey exponent
    /// at that end: k_r^M ~ s^b as s → 0, k_r^C ~ a (1 − s)^3 as s → 1). Newton in s needs
    /// about ln(s_end/s_start)/ln(1 − 1/m) iterations to drain a box (linear convergence with
    /// ratio 0.73 at λ_bc = 3); in ψ it needs one or two. The mapped step
    /// s (1 + m Δs/s)^(1/m) equals s + Δs + O(Δs²/s), so quadratic convergence is kept; steps
    /// away from the end and all other unknowns are straight.
    fn trial_point(&self, x: &[f64], dx: &[f64], alpha: f64, out: &mut [f64]) {
        for ((o, xi), di) in out.iter_mut().zip(x).zip(dx) {
            *o = xi + alpha * di;
        }
        let (
            Some(so),
            Phases::Two {
                relative_permeability: bc,
                ..
            },
        ) = (self.dofs.s, &self.problem.physics.phases)
        else {
            return;
        };
        let bs = self.dofs.block;
        for v in 0..self.dofs.n_vertices {
            let i = v * bs + so;
            out[i] = saturation_step(bc, x[i], alpha * dx[i]);
        }
    }

    fn max_step(&self, _x: &[f64], dx: &[f64]) -> f64 {
        let Some(so) = self.dofs.s else { return 1.0 };
        let bs = self.dofs.block;
        let max_ds = (0..self.dofs.n_vertices).fold(0.0f64, |m, v| m.max(dx[v * bs + so].abs()));
        saturation_step_limit(self.options.max_saturation_change, max_ds)
    }
}

impl SteppedSystem for TpmSystem<'_> {
    fn set_step(&mut self, x_old: &[f64], t_s: f64, dt_s: f64) {
        self.x_old.copy_from_slice(x_old);
        self.time_s = t_s;
        self.dt_s = dt_s;
    }

    fn impose_dirichlet_at(&self, x: &mut [f64], t_s: f64) {
        self.impose_dirichlet(x, t_s);
    }
}
