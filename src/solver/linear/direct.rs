//! The strategies built on the monolithic sparse LU: a new factorization of every Jacobian
//! ([`DirectLu`]), and GMRES preconditioned by the last factorization ([`LaggedLu`]).

use super::{
    Jacobian, LinearSolveInfo, LinearSolver, LinearSolverParams, MonolithicLu, Scaling,
    SolveRequest,
};
use crate::error::Result;
use crate::solver::gmres::gmres;

/// A sparse LU (faer) of every Jacobian: exact to round-off, and the memory of the LU grows
/// much faster than the system, so it serves small systems and reference solves.
#[derive(Debug, Default)]
pub struct DirectLu {
    lu: MonolithicLu,
}

impl LinearSolver for DirectLu {
    fn name(&self) -> &'static str {
        "direct"
    }

    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        let SolveRequest { scaling, rhs, .. } = request;
        self.lu.solve(jac, scaling, rhs, dy, info)
    }

    fn factorizations(&self) -> usize {
        self.lu.factorizations()
    }
}

/// GMRES on D_r J D_x preconditioned by the last sparse LU of the whole system, of the scaled
/// Jacobian of an earlier iteration: M⁻¹ v = LU'⁻¹ (D_r' / D_r ∘ v). The LU is refactorized at
/// the first solve of each Newton solve, after a GMRES that needed more than
/// `refactor_krylov_iterations`, and when GMRES fails.
#[derive(Debug)]
pub struct LaggedLu {
    params: LinearSolverParams,
    lu: MonolithicLu,
    /// The row scale at the last factorization (empty before the first).
    lu_row_scale: Vec<f64>,
    /// Refactorize at the next solve.
    refactor_next: bool,
}

impl LaggedLu {
    /// The strategy under `params`.
    pub fn new(params: LinearSolverParams) -> Self {
        LaggedLu {
            params,
            lu: MonolithicLu::default(),
            lu_row_scale: Vec::new(),
            refactor_next: false,
        }
    }

    /// A new LU as the lagged preconditioner, and its solve.
    fn refactor_and_solve(
        &mut self,
        jac: &mut Jacobian,
        scaling: Scaling<'_>,
        rhs: &[f64],
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        self.lu.solve(jac, scaling, rhs, dy, info)?;
        self.lu_row_scale.clear();
        self.lu_row_scale.extend_from_slice(scaling.row);
        self.refactor_next = false;
        Ok(())
    }
}

impl LinearSolver for LaggedLu {
    fn name(&self) -> &'static str {
        "lagged-lu"
    }

    fn forcing_max(&self) -> f64 {
        self.params.flow_krylov_forcing_max
    }

    fn start_solve(&mut self) {
        self.lu_row_scale.clear();
        self.refactor_next = true;
    }

    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        let SolveRequest { scaling, rhs, .. } = request;
        if self.lu_row_scale.is_empty() || self.refactor_next {
            return self.refactor_and_solve(jac, scaling, rhs, dy, info);
        }
        let n = rhs.len();
        let params = self.params.krylov_params();
        // D_r' / D_r: rescales a vector of the current scaled system to the row scale of the
        // lagged factorization.
        let ratio: Vec<f64> = self
            .lu_row_scale
            .iter()
            .zip(scaling.row)
            .map(|(a, b)| a / b)
            .collect();
        let lu = self.lu.lu();
        let jac_ref = &*jac;
        let result = gmres(
            n,
            rhs,
            dy,
            &params,
            |v, out| jac_ref.product(v, out),
            |v, out| {
                for i in 0..n {
                    out[i] = v[i] * ratio[i];
                }
                lu.solve_in_place(out)
            },
        );
        match result {
            Ok(g) => {
                info.krylov_iterations += g.iterations as u32;
                if g.iterations > self.params.refactor_krylov_iterations {
                    self.refactor_next = true;
                }
                Ok(())
            }
            Err(_) => self.refactor_and_solve(jac, scaling, rhs, dy, info),
        }
    }

    fn factorizations(&self) -> usize {
        self.lu.factorizations()
    }
}
