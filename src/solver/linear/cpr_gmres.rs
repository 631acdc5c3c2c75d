//! The strategies of flow systems without a mechanics/flow split (rigid skeleton): GMRES with
//! the two-stage CPR preconditioner ([`CprGmres`]), and the exact block LU of a flow system
//! that is a chain of stations ([`TridiagonalLu`]).

use super::{
    extended_krylov_params, Jacobian, LinearSolveInfo, LinearSolver, LinearSolverParams,
    MonolithicLu, SolveRequest, EXACT_SOLVE_RESIDUAL,
};
use crate::error::Result;
use crate::solver::block_csr::BlockCsr;
use crate::solver::block_tridiagonal::BlockTridiagonal;
use crate::solver::cpr::{Cpr, PressureStage};
use crate::solver::csc_matrix::CscMatrix;
use crate::solver::gmres::gmres;

/// GMRES on the scaled flow system with the CPR preconditioner (a pressure stage, ILU(0) or
/// exact, then block ILU(0) of the whole flow system), set up afresh for every solve: its
/// set-up costs a few GMRES iterations, while a CPR lagged across Newton iterations needs many
/// more once a saturation front has moved.
///
/// When GMRES fails, the CPR switches to its exact pressure stage for good (unless its block
/// ILU(0) is exact and it has no pressure stage; with one fluid, whose exact stage is the LU
/// of the whole flow system, for the rest of that Newton solve); the monolithic LU is the last
/// resort. Both direct steps only within [`LinearSolverParams::direct_max_unknowns`]; where
/// the monolithic LU is above it, a longer GMRES on the last preconditioner instead (not for
/// one fluid, whose GMRES has that budget already).
#[derive(Debug)]
pub struct CprGmres {
    params: LinearSolverParams,
    cpr: Cpr,
    /// The scaled Jacobian in block rows: GMRES's operator and the CPR's input (refilled at
    /// every solve; its product gathers per block row instead of scattering per entry).
    jac_blocks: BlockCsr,
    /// The flow unknowns are the pressure alone: CPR is ILU(0) of the pressure equation, with
    /// the longer GMRES budget of [`LinearSolverParams::flow_krylov_params`].
    one_fluid: bool,
    fallback: MonolithicLu,
}

impl CprGmres {
    /// The strategy for `pattern` (`bs` unknowns per vertex), with the CPR `cpr` built on it.
    pub fn new(
        params: LinearSolverParams,
        cpr: Cpr,
        pattern: &CscMatrix,
        bs: usize,
        one_fluid: bool,
    ) -> Self {
        CprGmres {
            params,
            cpr,
            jac_blocks: BlockCsr::new(pattern, bs),
            one_fluid,
            fallback: MonolithicLu::default(),
        }
    }
}

impl LinearSolver for CprGmres {
    fn name(&self) -> &'static str {
        "cpr-gmres"
    }

    fn takes_unscaled_jacobian(&self) -> bool {
        // The scaled values go into the block rows in one pass (`BlockCsr::fill_scaled`).
        true
    }

    fn forcing_max(&self) -> f64 {
        self.params.flow_krylov_forcing_max
    }

    fn start_solve(&mut self) {
        if self.one_fluid {
            // One fluid: the exact stage is the LU of the whole flow system, a remedy for the
            // Newton solve whose GMRES failed (kept for the rest of it, so that a persistently
            // failing ILU(0) costs one failed GMRES per solve), not for the rest of the run.
            self.cpr.set_pressure_stage(PressureStage::Ilu0);
        }
    }

    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        let SolveRequest {
            scaling,
            rhs,
            forcing,
            ..
        } = request;
        let mut params = self.params.flow_krylov_params(self.one_fluid);
        // The adaptive forcing term, never below the fixed tolerance.
        params.rel_tol = params.rel_tol.max(forcing);
        self.jac_blocks
            .fill_scaled(jac.matrix(), scaling.row, scaling.var);
        let cap = self.params.direct_max_unknowns;
        let mut refactor = true;
        let mut extended = false;
        loop {
            if refactor {
                let clock = std::time::Instant::now();
                let factored = self.cpr.factor(&self.jac_blocks, scaling.row);
                info.setup_seconds += clock.elapsed().as_secs_f64();
                if factored.is_err() {
                    break;
                }
                info.factorizations += 1;
                info.flow_lu_factorizations += u32::from(self.cpr.factorizes_directly());
            }
            let cpr = &self.cpr;
            let jac_blocks = &self.jac_blocks;
            let result = gmres(
                rhs.len(),
                rhs,
                dy,
                &params,
                |v, out| jac_blocks.mul_vec(v, out),
                |v, out| cpr.apply(v, out),
            );
            if let Ok(g) = result {
                info.krylov_iterations += g.iterations as u32;
                // With the exact LU as preconditioner GMRES's solution is exact to round-off
                // (its residual says so; it may stop anywhere below its tolerance).
                info.exact = cpr.is_exact() && g.rel_residual <= EXACT_SOLVE_RESIDUAL;
                return Ok(());
            }
            // GMRES failed. With the ILU(0) pressure stage (for instance a long, thin domain
            // numbered across its length, where ILU(0) of the pressure Laplacian drops much
            // fill) the exact pressure stage from now on (one fluid: for the rest of this
            // Newton solve, see `start_solve`), where its LU fits; an exact block ILU(0) has
            // no pressure stage to change. Then the monolithic LU where it fits, else, once, a
            // longer GMRES on the preconditioner as it is (not for one fluid, whose GMRES ran
            // at that budget already).
            if extended {
                break;
            }
            let cpr = &mut self.cpr;
            if !cpr.is_exact()
                && cpr.pressure_stage() == PressureStage::Ilu0
                && cpr.pressure_unknowns() <= cap
            {
                cpr.set_pressure_stage(PressureStage::Direct);
                refactor = true;
                continue;
            }
            let longer = extended_krylov_params(&params);
            if cpr.is_exact() || rhs.len() <= cap || longer == params {
                break;
            }
            extended = true;
            refactor = false;
            params = longer;
            info.extended_krylov_solves += 1;
        }
        self.params.direct_allowed(
            rhs.len(),
            "GMRES with CPR did not converge, and the monolithic LU fallback",
        )?;
        self.fallback.solve(jac, scaling, rhs, dy, info)
    }

    fn factorizations(&self) -> usize {
        self.fallback.factorizations() + self.cpr.factorizations
    }
}

/// The exact block LU (block Thomas algorithm) of a flow system that is block tridiagonal in
/// its unknowns' order, a 1D chain of stations, checked as GMRES's first iteration would check
/// it: the scaled linear residual must be within `krylov_rel_tol` of the right-hand side
/// (round-off unless a pivot block is ill-conditioned; there is no pivoting across blocks).
/// Otherwise, or on a singular pivot block, the monolithic LU (with pivoting) where it fits.
///
/// The unscaled Jacobian's factors solve the scaled system: J z = D_r⁻¹ rhs, dy = D_x⁻¹ z.
#[derive(Debug)]
pub struct TridiagonalLu {
    params: LinearSolverParams,
    tridiagonal: BlockTridiagonal,
    /// 1/D_r (set with the row scale) and 1/D_x.
    inv_row_scale: Vec<f64>,
    inv_var_scale: Vec<f64>,
    /// The unscaled right-hand side D_r⁻¹ rhs.
    rhs: Vec<f64>,
    fallback: MonolithicLu,
}

impl TridiagonalLu {
    /// The strategy with the block LU `tridiagonal`, for the variable scale `var_scale`.
    pub fn new(
        params: LinearSolverParams,
        tridiagonal: BlockTridiagonal,
        var_scale: &[f64],
    ) -> Self {
        TridiagonalLu {
            params,
            tridiagonal,
            inv_row_scale: Vec::new(),
            inv_var_scale: var_scale.iter().map(|s| 1.0 / s).collect(),
            rhs: Vec::new(),
            fallback: MonolithicLu::default(),
        }
    }
}

impl LinearSolver for TridiagonalLu {
    fn name(&self) -> &'static str {
        "block-tridiagonal-lu"
    }

    fn takes_unscaled_jacobian(&self) -> bool {
        // It factorizes the unscaled matrix and scales the right-hand side and the solution.
        true
    }

    fn forcing_max(&self) -> f64 {
        self.params.flow_krylov_forcing_max
    }

    fn row_scale_changed(&mut self, row_scale: &[f64]) {
        self.inv_row_scale.clear();
        self.inv_row_scale
            .extend(row_scale.iter().map(|rs| 1.0 / rs));
    }

    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        let SolveRequest { scaling, rhs, .. } = request;
        let t = &mut self.tridiagonal;
        let clock = std::time::Instant::now();
        let factored = t.factor(jac.matrix());
        info.setup_seconds += clock.elapsed().as_secs_f64();
        if factored.is_ok() {
            info.factorizations += 1;
            debug_assert_eq!(self.inv_row_scale.len(), rhs.len(), "row scale not set");
            let b = &mut self.rhs;
            b.resize(rhs.len(), 0.0);
            for ((bi, ri), si) in b.iter_mut().zip(rhs).zip(&self.inv_row_scale) {
                *bi = ri * si;
            }
            t.solve(b, dy);
            let residual = t.residual_norm(dy, b, scaling.row);
            for (d, si) in dy.iter_mut().zip(&self.inv_var_scale) {
                *d *= si;
            }
            let rhs_norm = rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
            if residual <= self.params.krylov_rel_tol * rhs_norm {
                info.exact = residual <= EXACT_SOLVE_RESIDUAL * rhs_norm;
                return Ok(());
            }
        }
        self.params.direct_allowed(
            rhs.len(),
            "the block tridiagonal LU failed (a singular or ill-conditioned pivot block), and the monolithic LU fallback",
        )?;
        self.fallback.solve(jac, scaling, rhs, dy, info)
    }

    fn factorizations(&self) -> usize {
        self.fallback.factorizations() + self.tridiagonal.factorizations
    }
}
