//! Newton's linear solves behind one interface.
//!
//! Newton solves, at every iteration, the scaled system (D_r J D_x) dy = −D_r r (see
//! [`crate::solver::newton`] for the scalings). Everything about *how* that system is solved —
//! which factorizations and Krylov methods, which preconditioner follows the physics, when a
//! preconditioner is rebuilt, and the fallback from an iterative solve to a direct one — lives
//! here, behind the [`LinearSolver`] trait. Newton keeps the residual, the Jacobian, the line
//! search, the watchdog and the convergence tests, and sees only the interface: a solver is
//! set up once from the Jacobian's pattern and the system's block structure
//! ([`SystemStructure`]), is told when a Newton solve starts and when the row scale changes,
//! solves to a relative tolerance (the inexact-Newton forcing term) and reports what it did
//! ([`LinearSolveInfo`]), or fails with an error that says why.
//!
//! The strategies, chosen by [`LinearSolverChoice`] and the system's structure
//! ([`linear_solver_for`]):
//!
//! | strategy | when | file |
//! |---|---|---|
//! | [`DirectLu`]: a sparse LU of every Jacobian | `direct` | [`direct`] |
//! | [`LaggedLu`]: GMRES preconditioned by the last sparse LU, refactorized when GMRES needs many iterations | `lagged-lu` without a mechanics/flow split; `cpr` where CPR cannot be built | [`direct`] |
//! | [`TridiagonalLu`]: the exact block LU of a flow system that is block tridiagonal in its unknowns' order (a 1D chain of stations) | `cpr`, rigid skeleton, 1D column | [`cpr_gmres`] |
//! | [`CprGmres`]: GMRES with the two-stage CPR preconditioner of the flow unknowns | `cpr`, rigid skeleton | [`cpr_gmres`] |
//! | [`BlockGmres`]: flexible GMRES with the mechanics/flow block preconditioner (elasticity by sparse Cholesky, the flow block by an inner CPR-GMRES or a lagged LU) | coupled systems, `cpr` or `lagged-lu` | [`block_gmres`] |
//!
//! Every preconditioned strategy falls back to the monolithic sparse LU when its GMRES fails,
//! within [`LinearSolverParams::direct_max_unknowns`]; above it CPR retries with a longer
//! GMRES budget instead ([`EXTENDED_KRYLOV_ITERATIONS`]), and a solve that still fails is a
//! Newton failure, which the time stepper answers with a shorter step.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

pub mod block_gmres;
pub mod cpr_gmres;
pub mod direct;
#[cfg(feature = "petsc")]
pub mod petsc;

pub use block_gmres::BlockGmres;
pub use cpr_gmres::{CprGmres, TridiagonalLu};
pub use direct::{DirectLu, LaggedLu};

use super::block_preconditioner::BlockPreconditioner;
use super::block_tridiagonal::BlockTridiagonal;
use super::cpr::Cpr;
use super::csc_matrix::CscMatrix;
use super::gmres::GmresParams;
use super::sparse_lu::SparseLu;
use crate::error::{Error, Result};

/// How Newton solves its linear systems (scenario key `newton.linear_solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverChoice {
    /// Sparse LU of every Jacobian.
    Direct,
    /// GMRES with the last sparse LU as preconditioner; refactorized when it degrades.
    LaggedLu,
    /// GMRES with the two-stage CPR preconditioner of the flow unknowns (ILU(0) or exact
    /// pressure stage, block ILU(0); the block ILU(0) alone where it is the exact LU; where
    /// the flow system is block tridiagonal in its unknowns' order, a 1D chain of stations,
    /// its exact block LU without GMRES); for coupled systems inside the mechanics/flow block
    /// preconditioner. With one fluid (the pressure alone) its pressure stage alone: GMRES
    /// with ILU(0) of the pressure equation (after a failed GMRES, the LU of the flow system
    /// for the rest of that Newton solve, within [`LinearSolverParams::direct_max_unknowns`];
    /// the next time step starts with ILU(0) again).
    Cpr,
}

/// Which library solves Newton's linear systems (scenario key `linear.backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// vertebrox's own solvers (`newton.linear_solver`): sparse LU (faer), CPR-GMRES, the
    /// mechanics/flow block preconditioner. Needs no system library.
    Native,
    /// A PETSc KSP configured by `linear.petsc_options` (a vertebrox built with the cargo
    /// feature `petsc`).
    Petsc,
    /// PETSc where it is built in and `linear.petsc_options` asks for a method, else native.
    #[default]
    Auto,
}

/// The `[linear]` section of a scenario: which backend, and PETSc's options.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinearBackendSpec {
    /// `native`, `petsc` or `auto` (default).
    pub backend: Backend,
    /// Options for PETSc's options database, as on a PETSc command line (`-ksp_type fgmres
    /// -pc_type hypre -pc_hypre_type boomeramg`); empty: the backend's defaults (flexible GMRES
    /// with ILU(0)). Newton sets the relative tolerance of every solve.
    pub petsc_options: String,
}

/// True when this build has the PETSc backend (cargo feature `petsc`).
pub const PETSC_BUILT_IN: bool = cfg!(feature = "petsc");

impl LinearBackendSpec {
    /// The backend this section takes: an input error for `petsc` in a build without it.
    pub fn resolve(&self) -> Result<Backend> {
        match self.backend {
            Backend::Native => Ok(Backend::Native),
            Backend::Petsc if PETSC_BUILT_IN => Ok(Backend::Petsc),
            Backend::Petsc => Err(Error::invalid(
                "linear.backend",
                "petsc",
                "native or auto: this vertebrox is built without PETSc (build it with \
                 `cargo build --release --features petsc`, which needs PETSc's development \
                 files, e.g. Debian's petsc-dev)",
            )),
            Backend::Auto if PETSC_BUILT_IN && !self.petsc_options.trim().is_empty() => {
                Ok(Backend::Petsc)
            }
            Backend::Auto => Ok(Backend::Native),
        }
    }

    /// The backend's name as `summary.json` reports it.
    pub fn name(backend: Backend) -> &'static str {
        match backend {
            Backend::Native => "native",
            Backend::Petsc => "petsc",
            Backend::Auto => "auto",
        }
    }
}

/// The strategy of `spec`'s backend for a system of `pattern` and `structure` under `params`
/// (the native one by [`linear_solver_for`]).
pub fn linear_solver_with(
    params: LinearSolverParams,
    spec: &LinearBackendSpec,
    pattern: &CscMatrix,
    structure: &SystemStructure,
) -> Result<Box<dyn LinearSolver>> {
    match spec.resolve()? {
        #[cfg(feature = "petsc")]
        Backend::Petsc => {
            // PETSc's block methods see the vertex blocks of a flow-only system.
            let block_size = structure
                .flow_blocks
                .filter(|_| structure.block_split.is_none())
                .map(|(bs, _)| bs);
            Ok(Box::new(petsc::PetscKsp::new(
                params,
                &spec.petsc_options,
                pattern,
                block_size,
            )?))
        }
        _ => Ok(linear_solver_for(params, pattern, structure)),
    }
}

/// The parameters the linear solvers take from [`crate::solver::newton::NewtonParams`] (where
/// they are documented as scenario keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSolverParams {
    /// The strategy.
    pub choice: LinearSolverChoice,
    /// GMRES iterations above which the next solve refactorizes a lagged LU; three times this
    /// is the GMRES restart length and iteration limit of every preconditioned strategy.
    pub refactor_krylov_iterations: usize,
    /// The smallest GMRES relative tolerance of the preconditioned strategies.
    pub krylov_rel_tol: f64,
    /// Largest forcing term of the outer GMRES of coupled systems.
    pub krylov_forcing_max: f64,
    /// Largest forcing term of the CPR-GMRES of systems without a mechanics/flow split.
    pub flow_krylov_forcing_max: f64,
    /// Largest system (unknowns) a preconditioned strategy may fall back to a direct LU on.
    pub direct_max_unknowns: usize,
}

impl LinearSolverParams {
    /// GMRES parameters of the preconditioned strategies: restart and limit at three times
    /// the refactorization threshold.
    pub fn krylov_params(&self) -> GmresParams {
        GmresParams {
            rel_tol: self.krylov_rel_tol,
            restart: 3 * self.refactor_krylov_iterations.max(1),
            max_iterations: 3 * self.refactor_krylov_iterations.max(1),
        }
    }

    /// GMRES parameters of the CPR-preconditioned flow solves (alone, or inner with the
    /// mechanics/flow preconditioner): [`Self::krylov_params`] for two fluids; for one fluid
    /// the budget of the retries ([`EXTENDED_KRYLOV_ITERATIONS`], restarted every
    /// [`EXTENDED_KRYLOV_RESTART`]), since ILU(0) of the elliptic pressure equation needs a
    /// number of iterations that grows with the vertices across the mesh, and the two-fluid
    /// budget would send the finer cylinders to the far costlier exact pressure stage.
    pub fn flow_krylov_params(&self, one_fluid: bool) -> GmresParams {
        let params = self.krylov_params();
        if one_fluid {
            extended_krylov_params(&params)
        } else {
            params
        }
    }

    /// An error unless a direct factorization of `unknowns` unknowns (`what`) is within
    /// [`Self::direct_max_unknowns`].
    pub fn direct_allowed(&self, unknowns: usize, what: &str) -> Result<()> {
        if unknowns <= self.direct_max_unknowns {
            return Ok(());
        }
        Err(Error::numerical(
            "linear solver",
            format!(
                "{what} would factorize {unknowns} unknowns, above newton.direct_max_unknowns = {} \
                 (the memory of a sparse LU grows much faster than the system; raise the key \
                 only with the memory for it)",
                self.direct_max_unknowns
            ),
        ))
    }
}

/// GMRES iterations of the retry that replaces a direct fallback above
/// [`LinearSolverParams::direct_max_unknowns`].
pub const EXTENDED_KRYLOV_ITERATIONS: usize = 300;

/// Restart length of that retry: its Krylov and preconditioned vectors take 2 × 60 vectors of
/// the system (0.3 GB at the rigid level-2 cylinder's 339 586 unknowns, 2.6 GB at level 3).
pub const EXTENDED_KRYLOV_RESTART: usize = 60;

/// The GMRES parameters of the retry that replaces a direct fallback (see
/// [`LinearSolverParams::direct_max_unknowns`]).
pub fn extended_krylov_params(params: &GmresParams) -> GmresParams {
    GmresParams {
        restart: params.restart.max(EXTENDED_KRYLOV_RESTART),
        max_iterations: params.max_iterations.max(EXTENDED_KRYLOV_ITERATIONS),
        ..*params
    }
}

/// A linear solve counts as exact when its relative residual is at most this: round-off, far
/// below the Krylov tolerances (1e-7 to 1e-5), so that Newton's next update is governed by its
/// quadratic term, not by the linear error.
pub const EXACT_SOLVE_RESIDUAL: f64 = 1e-12;

/// The block structure of a system, as its linear solvers use it.
#[derive(Debug, Clone, Default)]
pub struct SystemStructure {
    /// `Some((bs, p))`: the flow unknowns come in vertex blocks of `bs`, with the pressure at
    /// offset `p` ([`crate::solver::newton::NonlinearSystem::flow_blocks`]).
    pub flow_blocks: Option<(usize, usize)>,
    /// Per unknown, true for the mechanics group of a mechanics/flow split
    /// ([`crate::solver::newton::NonlinearSystem::block_split`]).
    pub block_split: Option<Vec<bool>>,
    /// The reference magnitude D_x of every unknown (Newton's variable scale).
    pub variable_scale: Vec<f64>,
}

/// What one linear solve did (also when it failed: the work done up to the failure).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinearSolveInfo {
    /// Factorizations (LU, Cholesky, ILU set-ups) in this solve.
    pub factorizations: u32,
    /// Sparse LU factorizations of matrices that hold flow unknowns.
    pub flow_lu_factorizations: u32,
    /// GMRES iterations (inner and outer ones of coupled systems with CPR).
    pub krylov_iterations: u32,
    /// Retries with the extended GMRES budget instead of a direct fallback.
    pub extended_krylov_solves: u32,
    /// Wall time in set-ups: factorizations and preconditioner builds \[s\].
    pub setup_seconds: f64,
    /// The solution is exact to round-off (a sparse or block LU, or GMRES with an exact LU as
    /// its preconditioner, each with a relative residual within [`EXACT_SOLVE_RESIDUAL`]).
    pub exact: bool,
}

/// Newton's Jacobian in CSC storage, with the row index its products read and whether it
/// holds the scaled matrix D_r J D_x (scaled in place) or the system's evaluation.
#[derive(Debug)]
pub struct Jacobian {
    matrix: CscMatrix,
    index: ProductIndex,
    scaled: bool,
}

impl Jacobian {
    /// A Jacobian of the pattern `pattern` (its values as given).
    pub fn new(pattern: CscMatrix) -> Self {
        let index = ProductIndex::of(&pattern);
        Jacobian {
            matrix: pattern,
            index,
            scaled: false,
        }
    }

    /// The matrix.
    pub fn matrix(&self) -> &CscMatrix {
        &self.matrix
    }

    /// The matrix, to be overwritten by an evaluation of the system (no longer scaled).
    pub fn evaluation_target(&mut self) -> &mut CscMatrix {
        self.scaled = false;
        &mut self.matrix
    }

    /// True when the matrix holds D_r J D_x, scaled in place by [`Self::scale`].
    pub fn is_scaled(&self) -> bool {
        self.scaled
    }

    /// Scale the matrix in place to D_r J D_x (by row runs where the pattern has them:
    /// bitwise the same).
    pub fn scale(&mut self, row_scale: &[f64], var_scale: &[f64]) {
        self.scaled = true;
        match &self.index {
            ProductIndex::Runs(bs, runs) => self.matrix.scale_runs(*bs, runs, row_scale, var_scale),
            _ => self.matrix.scale(row_scale, var_scale),
        }
    }

    /// y = J x (of the matrix as it is stored).
    pub fn product(&self, x: &[f64], y: &mut [f64]) {
        match &self.index {
            ProductIndex::Runs(bs, runs) => self.matrix.mul_vec_runs(*bs, runs, x, y),
            ProductIndex::Narrow(r) => self.matrix.mul_vec_narrow(r, x, y),
            ProductIndex::Wide => self.matrix.mul_vec(x, y),
        }
    }

    /// The row sums Σ_j |J_ij| w_j into `sum` (zeroed first).
    pub fn weighted_row_sums(&self, w: &[f64], sum: &mut [f64]) {
        sum.fill(0.0);
        match &self.index {
            ProductIndex::Runs(bs, runs) => self.matrix.weighted_row_sums_runs(*bs, runs, w, sum),
            _ => {
                let m = &self.matrix;
                for j in 0..m.n {
                    for k in m.col_ptr[j]..m.col_ptr[j + 1] {
                        sum[m.row_idx[k]] += m.values[k].abs() * w[j];
                    }
                }
            }
        }
    }
}

/// The row indices the products on the Jacobian's CSC matrix read, the most compact that fits
/// (all give bitwise the same product).
#[derive(Debug)]
enum ProductIndex {
    /// Row runs of this block size ([`CscMatrix::row_runs`]; every system pattern with two or
    /// more unknowns per vertex): fewer index bytes per entry, and a product that gathers a
    /// run of rows at a time.
    Runs(usize, Vec<u32>),
    /// The row indices in 32 bits ([`CscMatrix::mul_vec_narrow`]).
    Narrow(Vec<u32>),
    /// The matrix's own row indices.
    Wide,
}

impl ProductIndex {
    /// The most compact index of `jac`: row runs of the largest block size from 5 down to 2
    /// that the pattern has, else the 32-bit rows where they fit.
    fn of(jac: &CscMatrix) -> Self {
        if let Some((bs, runs)) = (2..=5)
            .rev()
            .find_map(|bs| jac.row_runs(bs).map(|r| (bs, r)))
        {
            return ProductIndex::Runs(bs, runs);
        }
        match jac.narrow_rows() {
            Some(r) => ProductIndex::Narrow(r),
            None => ProductIndex::Wide,
        }
    }
}

/// The scalings of Newton's system: the scaled matrix is D_r J D_x.
#[derive(Debug, Clone, Copy)]
pub struct Scaling<'a> {
    /// D_r, one entry per equation.
    pub row: &'a [f64],
    /// D_x, one entry per unknown.
    pub var: &'a [f64],
}

/// What one linear solve is asked to do.
#[derive(Debug, Clone, Copy)]
pub struct SolveRequest<'a> {
    /// The row and variable scalings of the system.
    pub scaling: Scaling<'a>,
    /// The scaled right-hand side −D_r r.
    pub rhs: &'a [f64],
    /// The inexact-Newton forcing term: iterative strategies solve to the relative tolerance
    /// `max(krylov_rel_tol, forcing)`.
    pub forcing: f64,
    /// The system's own copy of its flow block
    /// ([`crate::solver::newton::NonlinearSystem::flow_block_values`]), where it keeps one.
    pub flow_block: Option<&'a [f64]>,
}

/// One linear-solver strategy. Newton calls [`Self::start_solve`] at the start of each of its
/// solves, [`Self::row_scale_changed`] when it sets a new row scale, and [`Self::solve`] once
/// per iteration.
pub trait LinearSolver: std::fmt::Debug + Send {
    /// The strategy's name (as the scenario key spells its choice, with the variant).
    fn name(&self) -> &'static str;

    /// True when [`Self::solve`] takes the Jacobian as the system evaluated it (unscaled) and
    /// applies the scalings itself; false when Newton must scale it in place first.
    fn takes_unscaled_jacobian(&self) -> bool {
        false
    }

    /// The largest inexact-Newton forcing term this strategy admits (0: always the fixed
    /// tolerance).
    fn forcing_max(&self) -> f64 {
        0.0
    }

    /// A Newton solve starts: forget what was lagged from the last one, so that each time
    /// step's iterates depend on that step alone (a resumed or segmented run repeats an
    /// uninterrupted one exactly).
    fn start_solve(&mut self) {}

    /// Newton has set a new row scale D_r.
    fn row_scale_changed(&mut self, _row_scale: &[f64]) {}

    /// Solve (D_r J D_x) dy = `request.rhs` into `dy` (see [`SolveRequest`]). The counters in
    /// `info` are updated also when the solve fails.
    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()>;

    /// Factorizations so far (monolithic and block).
    fn factorizations(&self) -> usize;
}

/// The monolithic sparse LU of the scaled system: the `direct` strategy, and the last resort
/// of every other.
#[derive(Debug, Default)]
pub struct MonolithicLu {
    lu: SparseLu,
}

impl MonolithicLu {
    /// Factorize D_r J D_x (scaling `jac` in place if it is not yet) and solve into `dy`.
    pub fn solve(
        &mut self,
        jac: &mut Jacobian,
        scaling: Scaling<'_>,
        rhs: &[f64],
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        if !jac.is_scaled() {
            jac.scale(scaling.row, scaling.var);
        }
        let clock = std::time::Instant::now();
        let factored = self.lu.factor(jac.matrix());
        info.setup_seconds += clock.elapsed().as_secs_f64();
        factored?;
        info.factorizations += 1;
        info.flow_lu_factorizations += 1;
        dy.copy_from_slice(rhs);
        self.lu.solve_in_place(dy)?;
        info.exact = true;
        Ok(())
    }

    /// The factorization, as a preconditioner (after a [`Self::solve`]).
    pub fn lu(&self) -> &SparseLu {
        &self.lu
    }

    /// Factorizations so far.
    pub fn factorizations(&self) -> usize {
        self.lu.factorizations
    }
}

/// The strategy for a system of `pattern` and `structure` under `params`.
///
/// A mechanics/flow split (coupled systems) takes the block preconditioner unless the choice
/// is `direct`; without one, `cpr` takes the exact block tridiagonal LU where the flow system
/// is a chain of stations, else CPR where it can be built, else the lagged LU.
pub fn linear_solver_for(
    params: LinearSolverParams,
    pattern: &CscMatrix,
    structure: &SystemStructure,
) -> Box<dyn LinearSolver> {
    if params.choice == LinearSolverChoice::Direct {
        return Box::new(DirectLu::default());
    }
    let flow = structure
        .flow_blocks
        .filter(|_| params.choice == LinearSolverChoice::Cpr);
    let one_fluid = flow.is_some_and(|(bs, _)| bs == 1);
    let split = structure
        .block_split
        .clone()
        .filter(|g| g.iter().any(|&b| b) && g.iter().any(|&b| !b));
    if let Some(group) = split {
        let block = BlockPreconditioner::new(pattern, group, flow);
        return Box::new(BlockGmres::new(params, block, one_fluid));
    }
    if let Some((bs, p)) = flow {
        // A chain of stations: CPR's block ILU(0) would be the exact LU (no fill to drop), and
        // its GMRES would converge in one iteration; the block Thomas algorithm is that LU
        // without the general machinery.
        if let Some(t) = BlockTridiagonal::new(pattern, bs) {
            return Box::new(TridiagonalLu::new(params, t, &structure.variable_scale));
        }
        if let Ok(cpr) = Cpr::new(pattern, bs, p) {
            return Box::new(CprGmres::new(params, cpr, pattern, bs, one_fluid));
        }
    }
    Box::new(LaggedLu::new(params))
}
