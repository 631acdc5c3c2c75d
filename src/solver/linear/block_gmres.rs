//! Coupled systems: flexible GMRES preconditioned by the mechanics/flow block preconditioner
//! ([`crate::solver::block_preconditioner`]): the elasticity block by a sparse Cholesky
//! factorization (its scaled values are constant, so it is factorized once), the flow block
//! by an inner CPR-GMRES (`cpr`) or a lagged sparse LU (`lagged-lu`).

use super::{
    Jacobian, LinearSolveInfo, LinearSolver, LinearSolverParams, MonolithicLu, SolveRequest,
};
use crate::error::Result;
use crate::solver::block_preconditioner::BlockPreconditioner;
use crate::solver::gmres::{gmres, GmresParams};

/// Relative tolerance of the inner CPR-GMRES flow solves: tight enough that the outer
/// iterations are governed by the weak mechanics/flow coupling (looser inner solves cost
/// more outer iterations, each with an elasticity solve, than they save).
const INNER_FLOW_REL_TOL: f64 = 1e-5;

/// GMRES with the block preconditioner; refactorizes the flow block when GMRES degrades, both
/// blocks if it fails, and falls back to the monolithic LU last.
#[derive(Debug)]
pub struct BlockGmres {
    params: LinearSolverParams,
    block: BlockPreconditioner,
    /// The flow unknowns are the pressure alone (see [`LinearSolverParams::flow_krylov_params`]).
    one_fluid: bool,
    /// Refactorize the flow block at the next solve.
    refactor_next: bool,
    /// Work vector of the scaled products (D_x v).
    product_work: Vec<f64>,
    fallback: MonolithicLu,
}

impl BlockGmres {
    /// The strategy with the block preconditioner `block`.
    pub fn new(params: LinearSolverParams, block: BlockPreconditioner, one_fluid: bool) -> Self {
        BlockGmres {
            params,
            block,
            one_fluid,
            refactor_next: false,
            product_work: Vec::new(),
            fallback: MonolithicLu::default(),
        }
    }
}

impl LinearSolver for BlockGmres {
    fn name(&self) -> &'static str {
        if self.block.has_cpr() {
            "block-gmres-cpr"
        } else {
            "block-gmres-lagged-lu"
        }
    }

    fn takes_unscaled_jacobian(&self) -> bool {
        // The products and the gathered blocks are scaled on the fly, so the Jacobian keeps its
        // constant momentum rows from one evaluation to the next
        // (`NonlinearSystem::evaluate_refresh`).
        true
    }

    fn forcing_max(&self) -> f64 {
        self.params.krylov_forcing_max
    }

    fn start_solve(&mut self) {
        self.refactor_next = true;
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
            flow_block,
        } = request;
        let n = rhs.len();
        let mut params = self.params.krylov_params();
        if self.block.has_cpr() {
            // The adaptive forcing term, never below the fixed tolerance; only with the CPR
            // flow stage, which is rebuilt for every Newton iteration. A lagged flow LU is
            // refreshed when GMRES needs many iterations, and a loose tolerance hides that: a
            // stale LU then passes the loose test in one GMRES iteration with poor directions.
            params.rel_tol = params.rel_tol.max(forcing);
        }
        let flow_params = self.params.flow_krylov_params(self.one_fluid);
        let (row_scale, var_scale) = (scaling.row, scaling.var);
        for attempt in 0..3 {
            let block = &mut self.block;
            if block.is_empty() || self.refactor_next || attempt > 0 {
                // Loads the current flow block as well.
                let clock = std::time::Instant::now();
                let built =
                    block.refactor(jac.matrix(), flow_block, row_scale, var_scale, attempt > 1);
                info.setup_seconds += clock.elapsed().as_secs_f64();
                built?;
                info.factorizations += 1;
                info.flow_lu_factorizations += u32::from(!block.has_cpr());
                self.refactor_next = false;
            } else {
                block.update_flow_block(jac.matrix(), flow_block, row_scale, var_scale);
            }
            let block = &self.block;
            let jac_ref = &*jac;
            let work = &mut self.product_work;
            work.resize(n, 0.0);
            let inner = GmresParams {
                rel_tol: INNER_FLOW_REL_TOL,
                ..flow_params
            };
            let mut inner_total = 0usize;
            let result = gmres(
                n,
                rhs,
                dy,
                &params,
                // (D_r J D_x) v with the Jacobian unscaled.
                |v, out| {
                    for j in 0..n {
                        work[j] = v[j] * var_scale[j];
                    }
                    jac_ref.product(work, out);
                    for i in 0..n {
                        out[i] *= row_scale[i];
                    }
                },
                |v, out| {
                    inner_total += block.apply_inner(v, out, row_scale, &inner)?;
                    Ok(())
                },
            );
            if let Ok(g) = result {
                info.krylov_iterations += inner_total as u32;
                if block.has_cpr() {
                    info.krylov_iterations += g.iterations as u32;
                    // The CPR of the flow block is rebuilt for every Newton iteration: a CPR
                    // reused until an inner solve needs many iterations lets a stale CPR stall
                    // the inner solves at their limit, and the outer iteration then needs
                    // many steps, each with an elasticity solve.
                    self.refactor_next = true;
                } else {
                    info.krylov_iterations += g.iterations as u32;
                    if g.iterations > self.params.refactor_krylov_iterations {
                        self.refactor_next = true;
                    }
                }
                return Ok(());
            }
        }
        // Last resort: the monolithic factorization, of the scaled matrix, where it fits.
        self.params.direct_allowed(
            n,
            "GMRES with the mechanics/flow preconditioner did not converge, and the monolithic LU fallback",
        )?;
        self.fallback.solve(jac, scaling, rhs, dy, info)
    }

    fn factorizations(&self) -> usize {
        self.fallback.factorizations() + self.block.factorizations[0] + self.block.factorizations[1]
    }
}
