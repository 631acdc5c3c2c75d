//! Damped Newton method on a scaled monolithic system, with a residual-based backtracking line
//! search (non-monotone: a trial is compared with the largest residual of the last few
//! iterates) and a problem-supplied step limit (used for saturation updates).
//!
//! Scaling: the system supplies a reference magnitude per unknown (`D_x`, e.g. a reference
//! pressure for p, 1 for s); at the first Jacobian of each solve Newton sets the row scale
//! `D_r,i = 1 / Σ_j |J_ij| D_x,j`, so each scaled residual entry is the residual relative to
//! the size of the terms of its own equation. Both scalings are built from dimensionally
//! consistent quantities, so iterates and convergence decisions do not depend on the unit
//! system. The linear solve uses the scaled matrix `D_r J D_x` (better pivoting).
//!
//! Convergence: `‖D_r r‖_∞ ≤ residual_tol` and `‖D_x⁻¹ Δx‖_∞ ≤ update_tol` (the last update).
//! A plain Newton with clipping is known to converge to a wrong front when the injected fluid
//! is much more viscous than the resident one (docs/verification.md §6.4); the line search below is
//! what prevents that.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::csc_matrix::CscMatrix;
use super::linear::{
    linear_solver_for, linear_solver_with, Jacobian, LinearBackendSpec, LinearSolveInfo,
    LinearSolver, LinearSolverParams, Scaling, SolveRequest, SystemStructure,
};
pub use super::linear::{LinearSolverChoice, EXTENDED_KRYLOV_ITERATIONS, EXTENDED_KRYLOV_RESTART};
use crate::error::{Error, Result};

/// A nonlinear system r(x) = 0 with a Jacobian of fixed sparsity pattern.
pub trait NonlinearSystem {
    /// Number of unknowns.
    fn len(&self) -> usize;
    /// True when there are no unknowns.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Evaluate the residual `r(x)` and, when `jacobian` is given, its values (physical units).
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: Option<&mut CscMatrix>,
    ) -> Result<()>;
    /// [`Self::evaluate`] with the Jacobian, into a `jacobian` that holds the values of an
    /// earlier evaluation of this system, unmodified since: a system may leave the entries
    /// that no state or step changes as they are (`TpmSystem`: the constant momentum rows).
    /// The values must be those `evaluate` would give. Default: `evaluate`.
    fn evaluate_refresh(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: &mut CscMatrix,
    ) -> Result<()> {
        self.evaluate(x, r, Some(jacobian))
    }
    /// A matrix with the Jacobian's pattern (values are overwritten by `evaluate`).
    fn jacobian_pattern(&self) -> CscMatrix;
    /// Reference magnitude of each unknown (`D_x`, > 0).
    fn variable_scale(&self) -> Vec<f64>;
    /// Largest admissible fraction α ∈ (0, 1] of the Newton update `dx` from `x` (e.g. to limit
    /// saturation changes per iteration). Default: 1.
    fn max_step(&self, _x: &[f64], _dx: &[f64]) -> f64 {
        1.0
    }
    /// The trial point of the line search, `x + α dx` by default. A system may bend the path
    /// (for instance to take saturation steps in a variable in which a degenerate mobility is
    /// linear, see `TpmSystem`), provided the bent step agrees with `α dx` to first order, so
    /// that Newton's local quadratic convergence is kept.
    fn trial_point(&self, x: &[f64], dx: &[f64], alpha: f64, out: &mut [f64]) {
        for ((o, xi), di) in out.iter_mut().zip(x).zip(dx) {
            *o = xi + alpha * di;
        }
    }
    /// Layout of the flow unknowns (after the mechanics group of [`Self::block_split`] is
    /// removed): unknowns per vertex and the pressure's offset in that block, for the CPR
    /// preconditioner. Default: none (CPR unavailable, the LU strategies are used).
    fn flow_blocks(&self) -> Option<(usize, usize)> {
        None
    }
    /// Relative conservation defect of the state last evaluated (for a system of balance
    /// equations: |net volume change − sources| over the sum of the magnitudes of its terms),
    /// an extra convergence test (`NewtonParams::balance_tol`). Default 0: no such test.
    fn balance_defect(&self) -> f64 {
        0.0
    }
    /// The group-2 rows × group-2 columns of the Jacobian of the last evaluation with a
    /// Jacobian (the flow block of [`Self::block_split`]), when the system keeps them in a
    /// compact array of their own: the values in the CSC order of that sub-matrix (its columns
    /// and, within a column, its rows in increasing global order), Dirichlet rows included,
    /// bitwise those of the Jacobian. The block preconditioner with the CPR flow stage then
    /// takes them from here instead of gathering them from the Jacobian. Default: None.
    fn flow_block_values(&self) -> Option<&[f64]> {
        None
    }
    /// Optional split of the unknowns into two groups (true = group 1, e.g. mechanics) for the
    /// block preconditioner of the lagged strategy. Default: no split.
    fn block_split(&self) -> Option<Vec<bool>> {
        None
    }
}

/// Newton parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonParams {
    /// Tolerance on the scaled residual ∞-norm.
    pub residual_tol: f64,
    /// Tolerance on the scaled update ∞-norm.
    pub update_tol: f64,
    /// Maximum Newton iterations.
    pub max_iterations: u32,
    /// Maximum step halvings in the line search.
    pub max_backtracks: u32,
    /// Tolerance on the system's relative conservation defect
    /// ([`NonlinearSystem::balance_defect`]), tested with the residual and update: the row
    /// scaling measures each equation against its largest terms, which for a mobile resident
    /// fluid can exceed the step's volume changes by 10⁵, so scaled residuals of 10⁻¹⁵ still
    /// left per-step balance defects of 3e-10 (Buckley–Leverett, viscosity ratio 1000) and
    /// of 5.7e-9 in the air of the foam benchmark. Default 1e-10, the per-step balance the
    /// runs promise: the benchmark's air balance sits at a round-off floor of 3e-11 to 7e-11
    /// per step, so 1e-11 would force iterations down to round-off (and shorter steps). Not
    /// required once the update is below round-off ([`ROUNDOFF_UPDATE`]), where further
    /// iterations cannot change the state.
    pub balance_tol: f64,
    /// Accepted iterates the (non-monotone) line search compares with: a trial point passes
    /// the Armijo test `‖r(x + α dx)‖ ≤ (1 − 10⁻⁴ α) max(‖r‖ of the last M iterates)`
    /// (Grippo, Lampariello & Lucidi, SIAM J. Numer. Anal. 23, 1986). M = 1 is the monotone
    /// test. Default 3: on the foam benchmark the monotone test repeatedly cut full steps to
    /// α = 1/4 where the residual rose only briefly at the cement front (rigid run, without
    /// the balance test: 91 steps with 11 rejected, 837 iterations; with M = 3, 63 steps,
    /// none rejected, 511 iterations; M = 5 and 10 no better).
    pub line_search_memory: u32,
    /// Watchdog steps (Chamberlain, Powell, Lemaréchal & Pedersen, Math. Programming Study 16,
    /// 1982; Nocedal & Wright, *Numerical Optimization*, §15.6): when a full step (the longest
    /// the step limit admits) fails the line-search test, up to this many consecutive full
    /// steps are taken anyway. If none of the points reached passes the test against the
    /// line-search reference of the point where they started, or a full step is not finite,
    /// Newton returns to that point, drops the abandoned points from the non-monotone window
    /// and halves its step as plain backtracking would. The converged state must still satisfy
    /// every tolerance; only the path changes. At a saturation front
    /// the full step from a box of vanishing cement mobility overshoots to the far, convex
    /// side of the root, where the residual is briefly larger although Newton then converges
    /// monotonically; backtracking instead crawls at steps of 1/4–1/8. Default 0 (off: the
    /// verified path of the scenarios); the Buckley–Leverett column runs use 8.
    pub watchdog_steps: u32,
    /// Linear solves: `cpr` (default: GMRES preconditioned by the two-stage CPR preconditioner
    /// of the flow unknowns, set up at every Newton iteration; inside the mechanics/flow block
    /// preconditioner for coupled systems),
    /// `lagged-lu` (the same with a sparse LU of the flow unknowns instead of CPR) or `direct`
    /// (a new LU of the whole system every iteration).
    pub linear_solver: LinearSolverChoice,
    /// GMRES iterations above which the next iteration refactorizes (`lagged-lu`, alone or as
    /// the flow stage of coupled systems); three times this is the GMRES restart length and
    /// iteration limit of every preconditioned strategy (with one fluid, CPR's GMRES runs at
    /// the longer budget of [`EXTENDED_KRYLOV_ITERATIONS`] from the start).
    pub refactor_krylov_iterations: usize,
    /// GMRES relative tolerance of the preconditioned strategies: the inexact-Newton forcing
    /// term, and the floor of the adaptive ones (coupled systems, [`Self::krylov_forcing_max`];
    /// uncoupled CPR, [`Self::flow_krylov_forcing_max`]).
    pub krylov_rel_tol: f64,
    /// Largest forcing term of the outer GMRES of coupled systems (mechanics/flow block
    /// preconditioner; 0: always `krylov_rel_tol`). Iteration k solves to the relative
    /// tolerance max(`krylov_rel_tol`, η_k), η_k = min(this, 0.9 (‖r_k‖/‖r_{k−1}‖)²), with
    /// η_k ≥ 0.9 η_{k−1}² (before the minimum) where that exceeds 0.1 (Eisenstat & Walker, SIAM J. Sci. Comput. 17, 1996,
    /// choice 2; scaled residual 2-norms; the first iteration of a solve uses this maximum).
    /// While Newton's residual falls slowly the direction need not be exact; in the quadratic
    /// phase η_k reaches `krylov_rel_tol` again. Each outer iteration pays one elasticity
    /// solve and an inner CPR-GMRES; one outer iteration already reaches 1e-4 on the
    /// benchmark scenes, two are needed for 1e-7. Default 1e-4 (1e-2 and 1e-3 behave the
    /// same): against the fixed tolerance, the coupled foam benchmark takes 4 % more Newton
    /// iterations and a third less linear-solve time, with the force within 4e-8 relative
    /// (well inside the 5e-7 by which runs on different time steps differ); vertebra-marrow
    /// and Cannella take about half the GMRES iterations with the same force. Used only with the CPR flow stage (`linear_solver = cpr`), rebuilt for
    /// every Newton iteration, not with a lagged flow LU (`lagged-lu`: a stale LU then passed
    /// the loose test in one GMRES iteration with poor directions, and the shortened coupled
    /// run rejected a step), nor for the uncoupled CPR and lagged-LU solves: with a forcing of
    /// up to 1e-2 the rigid benchmark took 3403 Newton iterations and 110 rejected steps (519
    /// and 2 without; the uncoupled CPR has its own, smaller cap,
    /// [`Self::flow_krylov_forcing_max`]).
    pub krylov_forcing_max: f64,
    /// Largest forcing term of the GMRES of systems without a mechanics/flow split
    /// preconditioned by CPR (`linear_solver = cpr`, rigid skeleton; 0: always
    /// `krylov_rel_tol`): the same
    /// adaptive choice as [`Self::krylov_forcing_max`], capped lower. Default 1e-5: against
    /// the fixed tolerance the rigid foam benchmark takes 4 % more Newton and a quarter fewer
    /// GMRES iterations, a little less wall time, the force 7.7e-8 relative away;
    /// a cap of 1e-4 took 582 Newton iterations, 3 rejected steps instead of 2, and no
    /// less time; rigid Cannella and Hirasaki–Pope take 2 % more Newton and a quarter fewer
    /// GMRES iterations, their forces unchanged to 1e-15.
    /// Irrelevant where CPR is exact (one GMRES iteration: the Buckley–Leverett column).
    pub flow_krylov_forcing_max: f64,
    /// Largest system (unknowns) on which a preconditioned strategy may fall back to a direct
    /// sparse LU when its GMRES fails: CPR's exact pressure stage counts the pressure unknowns
    /// (one per vertex), the monolithic LU after a failed CPR or mechanics/flow GMRES all of
    /// them. Above it CPR's failed GMRES is retried with a longer budget
    /// ([`EXTENDED_KRYLOV_ITERATIONS`] iterations, restarted every
    /// [`EXTENDED_KRYLOV_RESTART`]) on the same preconditioner (instead of the exact pressure
    /// stage, or after it where only the monolithic LU is too large; with one fluid GMRES
    /// already ran at that budget, so there is no retry), and a solve that still
    /// fails, or a failed mechanics/flow GMRES after its refactorizations, is a Newton
    /// failure, which the time stepper answers with a shorter step; the run ends with an error
    /// naming this key if that does not help. 0: no direct fallback at all. Not limited: an
    /// explicit `linear_solver = direct` or `lagged-lu`, whose LU is the strategy rather than
    /// a fallback. With one fluid, CPR's exact pressure stage is the LU of the whole flow
    /// system, so it counts all flow unknowns. The exact pressure
    /// stage within the cap may still be slow (rigid cylinder level 1, 21 985 pressure
    /// unknowns: a run with it did not finish in 300 s). Default 50 000: the monolithic LU of
    /// the rigid cylinder at level 1 (43 970 unknowns) peaked at 6.7 GiB and took 31–48 s to
    /// factorize; extrapolated, 24 GiB is reached at about 1.1e5 unknowns (the performance
    /// report's fit), and a rigid level-2 run (339 586 unknowns), whose GMRES failed during
    /// its first step, was killed by the kernel's out-of-memory killer at 24 GB after
    /// 8 minutes instead of cutting its step.
    pub direct_max_unknowns: usize,
}

impl Default for NewtonParams {
    fn default() -> Self {
        NewtonParams {
            residual_tol: 1e-10,
            update_tol: 1e-8,
            max_iterations: 20,
            max_backtracks: 10,
            line_search_memory: 3,
            watchdog_steps: 0,
            balance_tol: 1e-10,
            linear_solver: LinearSolverChoice::Cpr,
            refactor_krylov_iterations: 8,
            krylov_rel_tol: 1e-7,
            krylov_forcing_max: 1e-4,
            flow_krylov_forcing_max: 1e-5,
            direct_max_unknowns: 50_000,
        }
    }
}

/// What a converged Newton solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NewtonInfo {
    /// Newton iterations (linear solves).
    pub iterations: u32,
    /// Final scaled residual ∞-norm.
    pub residual_norm: f64,
    /// Last scaled update ∞-norm.
    pub update_norm: f64,
    /// Step halvings taken by the line search over all iterations.
    pub backtracks: u32,
    /// Iterations whose step was shortened by the problem's step limit.
    pub limited_steps: u32,
    /// Residual/Jacobian evaluations (including line-search trials).
    pub evaluations: u32,
    /// Wall time in residual/Jacobian evaluation \[s\].
    pub assembly_seconds: f64,
    /// Wall time in LU factorization and solves \[s\].
    pub linear_solver_seconds: f64,
    /// The part of it in set-ups: factorizations and preconditioner builds \[s\].
    pub linear_setup_seconds: f64,
    /// LU factorizations in this solve.
    pub factorizations: u32,
    /// GMRES iterations in this solve (every GMRES strategy; inner and outer ones of coupled
    /// systems with CPR).
    pub krylov_iterations: u32,
    /// Returns to the start of unsuccessful watchdog steps.
    pub watchdog_returns: u32,
    /// Linear solves retried with the extended GMRES budget instead of a direct fallback
    /// above [`NewtonParams::direct_max_unknowns`].
    pub extended_krylov_solves: u32,
    /// Sparse LU factorizations of matrices that hold flow unknowns: the monolithic LU, the
    /// flow block's (`lagged-lu` in coupled runs) and CPR's exact pressure stage; 0 when
    /// every flow solve was iterative. (Not the mechanics block's factorization, once per run.)
    pub flow_lu_factorizations: u32,
}

impl NewtonInfo {
    /// Add the counters and times of `other` (norms are not summed: they keep `self`'s).
    pub fn accumulate(&mut self, other: &NewtonInfo) {
        self.iterations += other.iterations;
        self.backtracks += other.backtracks;
        self.limited_steps += other.limited_steps;
        self.evaluations += other.evaluations;
        self.assembly_seconds += other.assembly_seconds;
        self.linear_solver_seconds += other.linear_solver_seconds;
        self.linear_setup_seconds += other.linear_setup_seconds;
        self.factorizations += other.factorizations;
        self.krylov_iterations += other.krylov_iterations;
        self.watchdog_returns += other.watchdog_returns;
        self.extended_krylov_solves += other.extended_krylov_solves;
        self.flow_lu_factorizations += other.flow_lu_factorizations;
    }
}

/// Where pending watchdog steps started: the point, its step and the line-search reference.
struct Watchdog {
    x: Vec<f64>,
    dx: Vec<f64>,
    alpha_max: f64,
    dx_scaled_inf: f64,
    reference: f64,
    /// The start's scaled residual ∞-norm (reported if the line search fails after a return).
    res_inf: f64,
    /// Length of the non-monotone window's history at the start.
    history_len: usize,
    steps: u32,
}

/// Newton failure, with how far it got.
#[derive(Debug)]
pub enum NewtonError {
    /// Iteration limit reached.
    NoConvergence {
        iterations: u32,
        residual_norm: f64,
        update_norm: f64,
    },
    /// The line search could not reduce the residual.
    LineSearch { iteration: u32, residual_norm: f64 },
    /// The linear solver or the residual evaluation failed.
    Failed { iteration: u32, source: Error },
}

impl std::fmt::Display for NewtonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NewtonError::NoConvergence { iterations, residual_norm, update_norm } => write!(
                f,
                "no convergence in {iterations} iterations (scaled residual {residual_norm:.3e}, update {update_norm:.3e})"
            ),
            NewtonError::LineSearch { iteration, residual_norm } => write!(
                f,
                "line search failed at iteration {iteration} (scaled residual {residual_norm:.3e})"
            ),
            NewtonError::Failed { iteration, source } => write!(f, "iteration {iteration}: {source}"),
        }
    }
}

impl From<NewtonError> for Error {
    fn from(e: NewtonError) -> Self {
        Error::numerical("Newton", e.to_string())
    }
}

/// The a posteriori error estimate may end the iteration only when the residual is also this
/// fraction of its tolerance: the update test protects the volume balance (a run's balance
/// closes to about the residual tolerance per step), and stopping on the estimate at a
/// residual just below tolerance left balance defects of 1.3e-10 and 1.8e-10 in two stress
/// cases (gate 1e-10); in the quadratic regime where the estimate saves an iteration the
/// residual is far smaller (1e-14 to 1e-16 on the benchmark).
const ESTIMATE_RESIDUAL_FACTOR: f64 = 1e-2;

/// Margin of the quadratic error estimate θ² ‖Δx_k‖ of Newton with exact linear solves (the
/// next update, with θ = ‖Δx_k‖/‖Δx_{k−1}‖). On the 1D Buckley–Leverett column (1600 cells,
/// CFL 0.17, 4980 pairs of iterations with θ ≤ 1/100 and a next update above round-off) the
/// next update was at most 19.8 times θ² ‖Δx_k‖ (median 2.8): the constant of quadratic
/// convergence varies from one iteration to the next where a saturation front sits in a box.
/// It applies wherever both linear solves were exact (the block tridiagonal LU, the sparse
/// LU of the `direct` strategy and of every fallback), with the residual test of
/// [`ESTIMATE_RESIDUAL_FACTOR`]; the margin is that measured on the column.
const QUADRATIC_ESTIMATE_SAFETY: f64 = 100.0;

/// A scaled update below which the state no longer changes but by round-off (a few ulps of
/// unknowns of order one): the balance test is then waived, as iterating cannot help.
pub const ROUNDOFF_UPDATE: f64 = 1e-13;

/// Reusable Newton solver state (the Jacobian's storage, the linear solver with its set-ups,
/// the scalings).
#[derive(Debug)]
pub struct Newton {
    /// Parameters.
    pub params: NewtonParams,
    jac: Jacobian,
    /// The linear-solver strategy, chosen at construction from `params.linear_solver` and the
    /// system's block structure.
    linear: Box<dyn LinearSolver>,
    var_scale: Vec<f64>,
    row_scale: Vec<f64>,
    /// Print every iteration to stderr (set by the environment variable VERTEBROX_TRACE_NEWTON).
    pub trace: bool,
    /// `jac` holds the system's last evaluation in this solve, unscaled and unmodified (the
    /// next evaluation may refresh it, [`NonlinearSystem::evaluate_refresh`]).
    jac_evaluated: bool,
    /// The last linear solve was exact to round-off
    /// ([`LinearSolveInfo::exact`]): Newton's convergence is then quadratic (see
    /// [`QUADRATIC_ESTIMATE_SAFETY`]).
    exact_solve: bool,
    /// Counters summed over every solve so far, converged or not (iterations, evaluations,
    /// time in assembly and in linear solves, GMRES iterations, backtracks).
    pub totals: NewtonInfo,
}

fn norm_inf_scaled(v: &[f64], s: &[f64]) -> f64 {
    v.iter().zip(s).fold(0.0, |m, (a, b)| m.max((a * b).abs()))
}

fn norm2_scaled(v: &[f64], s: &[f64]) -> f64 {
    v.iter()
        .zip(s)
        .map(|(a, b)| (a * b) * (a * b))
        .sum::<f64>()
        .sqrt()
}

impl NewtonParams {
    /// The parameters of the linear solvers.
    pub fn linear_solver_params(&self) -> LinearSolverParams {
        LinearSolverParams {
            choice: self.linear_solver,
            refactor_krylov_iterations: self.refactor_krylov_iterations,
            krylov_rel_tol: self.krylov_rel_tol,
            krylov_forcing_max: self.krylov_forcing_max,
            flow_krylov_forcing_max: self.flow_krylov_forcing_max,
            direct_max_unknowns: self.direct_max_unknowns,
        }
    }
}

impl Newton {
    /// A solver for `system` (takes its pattern, variable scale and block structure).
    pub fn new(system: &impl NonlinearSystem, params: NewtonParams) -> Self {
        let (pattern, structure) = Self::structure(system);
        let linear = linear_solver_for(params.linear_solver_params(), &pattern, &structure);
        Self::with_linear(params, pattern, structure, linear)
    }

    /// Newton with the linear solvers of the backend `spec` (`[linear]` of a scenario):
    /// an error when the backend is not built in or cannot be set up.
    pub fn with_backend(
        system: &impl NonlinearSystem,
        params: NewtonParams,
        spec: &LinearBackendSpec,
    ) -> Result<Self> {
        let (pattern, structure) = Self::structure(system);
        let linear = linear_solver_with(params.linear_solver_params(), spec, &pattern, &structure)?;
        Ok(Self::with_linear(params, pattern, structure, linear))
    }

    /// The Jacobian's pattern (built once: the linear solvers' set-ups read it) and the
    /// system's block structure.
    fn structure(system: &impl NonlinearSystem) -> (CscMatrix, SystemStructure) {
        let structure = SystemStructure {
            flow_blocks: system.flow_blocks(),
            block_split: system.block_split(),
            variable_scale: system.variable_scale(),
        };
        (system.jacobian_pattern(), structure)
    }

    fn with_linear(
        params: NewtonParams,
        pattern: CscMatrix,
        structure: SystemStructure,
        linear: Box<dyn LinearSolver>,
    ) -> Self {
        let var_scale = structure.variable_scale;
        Newton {
            params,
            jac: Jacobian::new(pattern),
            linear,
            row_scale: vec![1.0; var_scale.len()],
            var_scale,
            trace: std::env::var_os("VERTEBROX_TRACE_NEWTON").is_some(),
            jac_evaluated: false,
            exact_solve: false,
            totals: NewtonInfo::default(),
        }
    }

    /// Number of LU factorizations so far (monolithic and block).
    pub fn factorizations(&self) -> usize {
        self.linear.factorizations()
    }

    /// The linear-solver strategy's name.
    pub fn linear_solver_name(&self) -> &'static str {
        self.linear.name()
    }

    /// Newton's row scale `D_r,i = 1 / Σ_j |J_ij| D_x,j` of the current Jacobian (1 for an
    /// empty or non-finite row).
    fn update_row_scale(&mut self) {
        let mut sum = vec![0.0; self.jac.matrix().n];
        self.jac.weighted_row_sums(&self.var_scale, &mut sum);
        for (rs, s) in self.row_scale.iter_mut().zip(&sum) {
            *rs = if *s > 0.0 && s.is_finite() {
                1.0 / s
            } else {
                1.0
            };
        }
        self.linear.row_scale_changed(&self.row_scale);
    }

    /// Evaluate the residual and Jacobian at `x` into `r` and `self.jac`, refreshing the
    /// Jacobian when it holds this solve's last evaluation unmodified.
    fn evaluate_jacobian(
        &mut self,
        system: &mut impl NonlinearSystem,
        x: &[f64],
        r: &mut [f64],
    ) -> Result<()> {
        let refresh = self.jac_evaluated && !self.jac.is_scaled();
        let target = self.jac.evaluation_target();
        let result = if refresh {
            system.evaluate_refresh(x, r, target)
        } else {
            system.evaluate(x, r, Some(target))
        };
        self.jac_evaluated = result.is_ok();
        result
    }

    /// Solve the scaled system D_r J D_x dy = `rhs` into `dy` with the linear solver (`self.jac`
    /// holds it scaled unless the solver takes it unscaled); `forcing` is the inexact-Newton
    /// forcing term; `flow_block` the system's copy of its flow block
    /// ([`NonlinearSystem::flow_block_values`]).
    fn linear_solve(
        &mut self,
        rhs: &[f64],
        dy: &mut [f64],
        forcing: f64,
        flow_block: Option<&[f64]>,
        info: &mut NewtonInfo,
    ) -> Result<()> {
        let mut linear = LinearSolveInfo::default();
        let scaling = Scaling {
            row: &self.row_scale,
            var: &self.var_scale,
        };
        let request = SolveRequest {
            scaling,
            rhs,
            forcing,
            flow_block,
        };
        let result = self.linear.solve(&mut self.jac, request, dy, &mut linear);
        info.factorizations += linear.factorizations;
        info.flow_lu_factorizations += linear.flow_lu_factorizations;
        info.krylov_iterations += linear.krylov_iterations;
        info.extended_krylov_solves += linear.extended_krylov_solves;
        info.linear_setup_seconds += linear.setup_seconds;
        self.exact_solve = result.is_ok() && linear.exact;
        result
    }

    /// Solve `system` from the initial guess `x` (overwritten with the solution).
    pub fn solve(
        &mut self,
        system: &mut impl NonlinearSystem,
        x: &mut [f64],
    ) -> std::result::Result<NewtonInfo, NewtonError> {
        let mut info = NewtonInfo::default();
        let result = self.solve_counted(system, x, &mut info);
        self.totals.accumulate(&info);
        result
    }

    /// [`Self::solve`], counting into `info` whether or not it converges.
    fn solve_counted(
        &mut self,
        system: &mut impl NonlinearSystem,
        x: &mut [f64],
        info: &mut NewtonInfo,
    ) -> std::result::Result<NewtonInfo, NewtonError> {
        let n = system.len();
        let mut r = vec![0.0; n];
        self.linear.start_solve();
        // Every solve starts with a full evaluation (the system may differ from the last
        // solve's).
        self.jac_evaluated = false;
        let fail = |iteration, source| NewtonError::Failed { iteration, source };
        let clock = std::time::Instant::now();
        self.evaluate_jacobian(system, x, &mut r)
            .map_err(|e| fail(0, e))?;
        info.assembly_seconds += clock.elapsed().as_secs_f64();
        info.evaluations += 1;
        self.update_row_scale();
        let mut res_inf = norm_inf_scaled(&r, &self.row_scale);
        let mut res_2 = norm2_scaled(&r, &self.row_scale);
        if !res_2.is_finite() {
            return Err(fail(
                0,
                Error::numerical("residual", "not finite at the initial guess"),
            ));
        }
        let mut dx = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        let mut x_trial = vec![0.0; n];
        let mut r_trial = vec![0.0; n];
        let mut update_inf = f64::INFINITY;
        // Estimated scaled distance of the current iterate from the solution (see below).
        let mut error_estimate = f64::INFINITY;
        // Scaled residual 2-norms of the accepted iterates (the non-monotone line search).
        let mut history: Vec<f64> = vec![res_2];
        // Pending watchdog steps (see `NewtonParams::watchdog_steps`).
        let mut watchdog: Option<Watchdog> = None;
        // The previous iteration's scaled residual 2-norm and forcing term (coupled outer GMRES
        // and uncoupled CPR-GMRES, `NewtonParams::krylov_forcing_max` and
        // `flow_krylov_forcing_max`).
        let mut previous_forcing: Option<(f64, f64)> = None;
        // The previous iteration's linear solve was exact.
        let mut previous_exact = false;
        loop {
            // The update test is kept even when the residual is far below its tolerance: the
            // row scaling measures each equation against its largest terms, and small terms
            // (the volume balance of a low-permeability, short step) still move in the next
            // iteration (measured in `equal-order`: 9e-10 balance defect after one iteration
            // with a scaled residual of 4e-18).
            let balanced = system.balance_defect() <= self.params.balance_tol
                || (info.iterations > 0 && update_inf <= ROUNDOFF_UPDATE);
            if res_inf <= self.params.residual_tol
                && balanced
                && (info.iterations == 0
                    || update_inf <= self.params.update_tol
                    || (error_estimate <= self.params.update_tol
                        && res_inf <= ESTIMATE_RESIDUAL_FACTOR * self.params.residual_tol))
            {
                info.residual_norm = res_inf;
                info.update_norm = if info.iterations == 0 {
                    0.0
                } else {
                    update_inf
                };
                return Ok(*info);
            }
            if info.iterations >= self.params.max_iterations {
                return Err(NewtonError::NoConvergence {
                    iterations: info.iterations,
                    residual_norm: res_inf,
                    update_norm: update_inf,
                });
            }
            info.iterations += 1;
            let it = info.iterations;
            // Scaled linear system: (D_r J D_x) dy = −D_r r,  dx = D_x dy.
            let clock = std::time::Instant::now();
            // The uncoupled CPR takes the scaled values into its block rows in one pass
            // (`BlockCsr::fill_scaled`: one pass over the values instead of two; bitwise the
            // same),
            // and the block preconditioner's path scales its products and gathered blocks on
            // the fly: there the CSC matrix stays unscaled (scaled only for the monolithic LU
            // they may fall back to), so that the next evaluation may refresh it
            // (`NonlinearSystem::evaluate_refresh`); the block tridiagonal LU factorizes the
            // unscaled matrix and scales the right-hand side and the solution instead.
            if !self.linear.takes_unscaled_jacobian() {
                self.jac.scale(&self.row_scale, &self.var_scale);
            }
            for i in 0..n {
                rhs[i] = -r[i] * self.row_scale[i];
            }
            let forcing_max = self.linear.forcing_max();
            let forcing = match previous_forcing {
                None => forcing_max,
                Some((res_previous, eta_previous)) => {
                    let eta = 0.9 * (res_2 / res_previous).powi(2);
                    let safeguard = 0.9 * eta_previous * eta_previous;
                    let eta = if safeguard > 0.1 {
                        eta.max(safeguard)
                    } else {
                        eta
                    };
                    eta.min(forcing_max)
                }
            };
            previous_forcing = Some((res_2, forcing));
            self.linear_solve(&rhs, &mut dx, forcing, system.flow_block_values(), info)
                .map_err(|e| fail(it, e))?;
            info.linear_solver_seconds += clock.elapsed().as_secs_f64();
            // The scaled update's ∞-norm, of dy before it is scaled to dx = D_x dy.
            let mut dx_scaled_inf = dx.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            for i in 0..n {
                dx[i] *= self.var_scale[i];
            }
            let mut alpha_max = system.max_step(x, &dx).clamp(1e-12, 1.0);
            if alpha_max < 1.0 {
                info.limited_steps += 1;
            }
            let mut alpha = alpha_max;
            let mut accepted = false;
            let memory = self.params.line_search_memory.max(1) as usize;
            // The line search's reference: while watchdog steps are pending, the reference
            // of the point they started from.
            let mut reference = match &watchdog {
                Some(w) => w.reference,
                None => history[history.len().saturating_sub(memory)..]
                    .iter()
                    .fold(res_2, |m, &v| m.max(v)),
            };
            let (mut relaxed, mut returned) = (false, false);
            // The scaled residual 2-norm of the last trial point (the accepted one after the
            // loop).
            let mut trial_norm = f64::NAN;
            for attempt in 0..=self.params.max_backtracks {
                system.trial_point(x, &dx, alpha, &mut x_trial);
                let clock = std::time::Instant::now();
                self.evaluate_jacobian(system, &x_trial, &mut r_trial)
                    .map_err(|e| fail(it, e))?;
                info.assembly_seconds += clock.elapsed().as_secs_f64();
                info.evaluations += 1;
                let trial_2 = norm2_scaled(&r_trial, &self.row_scale);
                trial_norm = trial_2;
                if trial_2.is_finite() && trial_2 <= (1.0 - 1e-4 * alpha) * reference {
                    accepted = true;
                    watchdog = None;
                    break;
                }
                // Near convergence round-off can stall the decrease: accept a full, tiny step.
                let step_small = alpha * dx_scaled_inf <= self.params.update_tol;
                if trial_2.is_finite() && step_small {
                    accepted = true;
                    break;
                }
                if attempt == 0 {
                    let steps_taken = watchdog.as_ref().map_or(0, |w| w.steps);
                    if trial_2.is_finite() && steps_taken < self.params.watchdog_steps {
                        // A watchdog step: take the full step anyway, remembering where the
                        // steps started.
                        let w = watchdog.get_or_insert_with(|| Watchdog {
                            x: x.to_vec(),
                            dx: dx.clone(),
                            alpha_max,
                            dx_scaled_inf,
                            reference,
                            res_inf,
                            history_len: history.len(),
                            steps: 0,
                        });
                        w.steps += 1;
                        accepted = true;
                        relaxed = true;
                        break;
                    }
                    if let Some(w) = watchdog.take() {
                        // No point since the watchdog started passed the test (or this full
                        // step is not finite): back to its start, where the full step failed,
                        // and on with the halvings from there; the abandoned points leave the
                        // non-monotone window.
                        x.copy_from_slice(&w.x);
                        dx.copy_from_slice(&w.dx);
                        if alpha_max < 1.0 {
                            info.limited_steps -= 1;
                        }
                        if w.alpha_max < 1.0 {
                            info.limited_steps += 1;
                        }
                        dx_scaled_inf = w.dx_scaled_inf;
                        alpha_max = w.alpha_max;
                        reference = w.reference;
                        res_inf = w.res_inf;
                        history.truncate(w.history_len);
                        info.watchdog_returns += 1;
                        returned = true;
                        // The direction restored is not the last solve's.
                        previous_exact = false;
                        alpha = w.alpha_max * 0.5;
                        info.backtracks += 1;
                        continue;
                    }
                }
                alpha *= 0.5;
                info.backtracks += 1;
            }
            if !accepted {
                return Err(NewtonError::LineSearch {
                    iteration: it,
                    residual_norm: res_inf,
                });
            }
            // A posteriori error estimate (Deuflhard, *Newton Methods for Nonlinear Problems*,
            // §2.1): with the contraction θ = ‖Δx_k‖ / ‖Δx_{k−1}‖ of two successive full
            // steps, the remaining updates sum to at most θ / (1 − θ) ‖Δx_k‖ while θ < 1; under
            // quadratic convergence they are smaller still. Used only for θ ≤ 1/2 and full
            // steps, it spares the iteration that would only confirm an update already
            // below the tolerance.
            // With exact linear solves in both iterations, Newton with its exact Jacobian
            // converges quadratically near the root, θ_{k+1} ≈ θ_k², so the next update is
            // about θ² ‖Δx_k‖: the estimate takes the smaller of the two (the quadratic one is
            // the smaller only for θ below about 1/100, deep in the quadratic regime), with
            // the margin [`QUADRATIC_ESTIMATE_SAFETY`].
            let full_step = alpha >= 1.0;
            let previous_update = update_inf;
            update_inf = alpha * dx_scaled_inf;
            let both_exact = previous_exact && self.exact_solve;
            previous_exact = self.exact_solve;
            error_estimate = if full_step && previous_update.is_finite() {
                let theta = update_inf / previous_update;
                if theta <= 0.5 {
                    let linear = theta / (1.0 - theta) * update_inf;
                    if both_exact {
                        linear.min(QUADRATIC_ESTIMATE_SAFETY * theta * theta * update_inf)
                    } else {
                        linear
                    }
                } else {
                    f64::INFINITY
                }
            } else {
                f64::INFINITY
            };
            x.copy_from_slice(&x_trial);
            std::mem::swap(&mut r, &mut r_trial);
            res_inf = norm_inf_scaled(&r, &self.row_scale);
            res_2 = trial_norm;
            // A watchdog step's point enters the non-monotone reference with the reference it
            // was allowed under, so that it never raises the reference.
            history.push(if relaxed { reference.min(res_2) } else { res_2 });
            if self.trace {
                // Where the largest scaled update and residual are (dof index and value).
                let argmax = |v: &[f64], w: &[f64]| {
                    (0..n).fold(0, |b, i| {
                        if (v[i] * w[i]).abs() > (v[b] * w[b]).abs() {
                            i
                        } else {
                            b
                        }
                    })
                };
                let inv_scale: Vec<f64> = self.var_scale.iter().map(|s| 1.0 / s).collect();
                let (iu, ir) = (argmax(&dx, &inv_scale), argmax(&r, &self.row_scale));
                logln!(
                    "    largest update at dof {iu} (x {:.4e}, dx {:.3e}); largest residual at dof {ir} (x {:.4e})",
                    x[iu], alpha * dx[iu], x[ir]
                );
                let watchdog_note = match (relaxed, returned) {
                    (true, _) => ", watchdog step",
                    (_, true) => ", after a watchdog return",
                    _ => "",
                };
                logln!(
                    "  newton {it:2}: residual {res_inf:.3e} (l2 {res_2:.3e}), update {update_inf:.3e}, step {alpha:.3e} (limit {alpha_max:.3e}), balance {:.2e}, LU {} GMRES {}{watchdog_note}",
                    system.balance_defect(), info.factorizations, info.krylov_iterations
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// r_i = x_i³ + x_i − b_i (decoupled cubics): Newton converges quadratically to the root.
    struct Cubic {
        b: Vec<f64>,
    }

    impl NonlinearSystem for Cubic {
        fn len(&self) -> usize {
            self.b.len()
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            r: &mut [f64],
            jac: Option<&mut CscMatrix>,
        ) -> Result<()> {
            for i in 0..x.len() {
                r[i] = x[i].powi(3) + x[i] - self.b[i];
            }
            if let Some(j) = jac {
                for i in 0..x.len() {
                    j.values[i] = 3.0 * x[i] * x[i] + 1.0;
                }
            }
            Ok(())
        }
        fn jacobian_pattern(&self) -> CscMatrix {
            let n = self.b.len();
            CscMatrix {
                n,
                col_ptr: (0..=n).collect(),
                row_idx: (0..n).collect(),
                values: vec![0.0; n],
            }
        }
        fn variable_scale(&self) -> Vec<f64> {
            vec![1.0; self.b.len()]
        }
    }

    #[test]
    fn converges_to_the_roots_of_cubics() {
        // Roots chosen first, b computed from them: x³ + x is monotone so the root is unique.
        let roots = [0.5, -2.0, 10.0];
        let mut sys = Cubic {
            b: roots.iter().map(|x: &f64| x.powi(3) + x).collect(),
        };
        let mut newton = Newton::new(&sys, NewtonParams::default());
        let mut x = vec![0.0; 3];
        let info = newton.solve(&mut sys, &mut x).unwrap();
        for (a, b) in x.iter().zip(roots) {
            assert!((a - b).abs() < 1e-9 * b.abs());
        }
        assert!(info.iterations < 20);
    }

    /// x³ + x = 1010 (root 10) from 9 with the direct LU (exact solves): Newton stops on the
    /// quadratic error estimate one iteration before the Deuflhard estimate θ/(1 − θ)‖Δx‖
    /// alone would let it, at an iterate within the update tolerance of the root. The
    /// iteration each rule stops at comes from the same scalar Newton iteration done here by
    /// hand (full steps; the row scale 1/|J(9)| = 1/244 of Newton's first Jacobian).
    #[test]
    fn quadratic_estimate_spares_the_confirming_iteration_of_exact_solves() {
        let (root, x0) = (10.0f64, 9.0f64);
        let b = root.powi(3) + root;
        let (residual_tol, update_tol) = (1e-10, 1e-12);
        let row_scale = 1.0 / (3.0 * x0 * x0 + 1.0);
        // Iterates: scaled residual and update of each iteration.
        let (mut x, mut steps) = (x0, Vec::new());
        for _ in 0..8 {
            let dx = -(x.powi(3) + x - b) / (3.0 * x * x + 1.0);
            x += dx;
            steps.push(((x.powi(3) + x - b).abs() * row_scale, dx.abs()));
        }
        let stop = |quadratic: bool| {
            (1..steps.len())
                .find(|&k| {
                    let (res, u) = steps[k];
                    let theta = u / steps[k - 1].1;
                    let mut est = if theta <= 0.5 {
                        theta / (1.0 - theta) * u
                    } else {
                        f64::INFINITY
                    };
                    if quadratic {
                        est = est.min(QUADRATIC_ESTIMATE_SAFETY * theta * theta * u);
                    }
                    res <= residual_tol
                        && (u <= update_tol
                            || (est <= update_tol
                                && res <= ESTIMATE_RESIDUAL_FACTOR * residual_tol))
                })
                .map(|k| k as u32 + 1)
                .unwrap()
        };
        let (with, without) = (stop(true), stop(false));
        assert_eq!(with + 1, without, "the case separates the two rules");
        let mut sys = Cubic { b: vec![b] };
        let params = NewtonParams {
            linear_solver: LinearSolverChoice::Direct,
            residual_tol,
            update_tol,
            ..NewtonParams::default()
        };
        let mut newton = Newton::new(&sys, params);
        let mut x = vec![x0];
        let info = newton.solve(&mut sys, &mut x).unwrap();
        assert_eq!(info.iterations, with);
        assert!((x[0] - root).abs() <= update_tol, "{}", x[0] - root);
    }

    /// r = (atan x₀, 3 (x₁ − 1)) from (1.4, 0): Newton on atan overshoots from |x| > 1.39,
    /// so its residual grows by about 1 % per full step (|atan| 0.9505 → 0.9551 → 0.9671)
    /// while the linear part is solved in the first step (‖r‖ 3.147 → 0.9551).
    fn atan_and_line() -> Decoupled {
        Decoupled(vec![|x| (x.atan(), 1.0 / (1.0 + x * x)), |x| {
            (3.0 * (x - 1.0), 3.0)
        }])
    }

    #[test]
    fn non_monotone_line_search_accepts_a_rise_below_the_recent_maximum() {
        // Two iterations: the second full step raises ‖r‖ from 0.9551 to 0.9671, below the
        // initial 3.147. The monotone test (memory 1) halves it once; memory 3 accepts it.
        let backtracks = |memory| {
            let params = NewtonParams {
                max_iterations: 2,
                line_search_memory: memory,
                linear_solver: LinearSolverChoice::Direct,
                ..Default::default()
            };
            let mut sys = atan_and_line();
            let mut newton = Newton::new(&sys, params);
            let mut x = vec![1.4, 0.0];
            assert!(newton.solve(&mut sys, &mut x).is_err());
            newton.totals.backtracks
        };
        assert_eq!(backtracks(1), 1);
        assert_eq!(backtracks(3), 0);
        // Given enough iterations both reach the root (0, 1).
        for memory in [1, 3] {
            let params = NewtonParams {
                line_search_memory: memory,
                linear_solver: LinearSolverChoice::Direct,
                ..Default::default()
            };
            let mut sys = atan_and_line();
            let mut newton = Newton::new(&sys, params);
            let mut x = vec![1.4, 0.0];
            newton.solve(&mut sys, &mut x).unwrap();
            assert!(x[0].abs() < 1e-10 && (x[1] - 1.0).abs() < 1e-10, "{x:?}");
        }
    }

    /// Decoupled scalar equations r_i(x_i) with their derivatives dr_i/dx_i.
    struct Decoupled(Vec<fn(f64) -> (f64, f64)>);

    impl NonlinearSystem for Decoupled {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            r: &mut [f64],
            mut jac: Option<&mut CscMatrix>,
        ) -> Result<()> {
            for (i, f) in self.0.iter().enumerate() {
                let (value, slope) = f(x[i]);
                r[i] = value;
                if let Some(j) = jac.as_deref_mut() {
                    j.values[i] = slope;
                }
            }
            Ok(())
        }
        fn jacobian_pattern(&self) -> CscMatrix {
            let n = self.0.len();
            CscMatrix {
                n,
                col_ptr: (0..=n).collect(),
                row_idx: (0..n).collect(),
                values: vec![0.0; n],
            }
        }
        fn variable_scale(&self) -> Vec<f64> {
            vec![1.0; self.0.len()]
        }
    }

    /// Solve `r` from `x0` with `watchdog_steps`: (root, backtracks, watchdog returns).
    fn watchdog_run(r: fn(f64) -> (f64, f64), x0: f64, watchdog_steps: u32) -> (f64, u32, u32) {
        let params = NewtonParams {
            watchdog_steps,
            max_iterations: 50,
            linear_solver: LinearSolverChoice::Direct,
            ..Default::default()
        };
        let mut sys = Decoupled(vec![r]);
        let mut newton = Newton::new(&sys, params);
        let mut x = vec![x0];
        newton.solve(&mut sys, &mut x).unwrap();
        (
            x[0],
            newton.totals.backtracks,
            newton.totals.watchdog_returns,
        )
    }

    #[test]
    fn watchdog_steps_cross_a_residual_rise_that_backtracking_cuts() {
        // r = 10 x³ + x − 1 from 0 (a box of zero mobility receiving inflow in miniature):
        // Newton goes 0 → 1 → 0.677 → 0.489 → root 0.3930, with |r| 1 → 10 → 2.79 → 0.657: two
        // points above the start's |r| = 1, then monotone convergence from the convex side.
        let cubic = |x: f64| (10.0 * x.powi(3) + x - 1.0, 30.0 * x * x + 1.0);
        let root = 0.393_002_74; // the real root of 10 x³ + x − 1
                                 // Plain backtracking halves the first step once (x = 1/2, |r| = 0.75).
        let (x, backtracks, returns) = watchdog_run(cubic, 0.0, 0);
        assert!((x - root).abs() < 1e-7, "{x}");
        assert_eq!((backtracks, returns), (1, 0));
        // Two watchdog steps reach 0.489, which passes against the start: no halving.
        let (x, backtracks, returns) = watchdog_run(cubic, 0.0, 2);
        assert!((x - root).abs() < 1e-7, "{x}");
        assert_eq!((backtracks, returns), (0, 0));
        // One is not enough: back to 0, and the halving of plain backtracking.
        let (x, backtracks, returns) = watchdog_run(cubic, 0.0, 1);
        assert!((x - root).abs() < 1e-7, "{x}");
        assert_eq!((backtracks, returns), (1, 1));
    }

    #[test]
    fn watchdog_returns_when_its_full_steps_diverge() {
        // Full Newton steps on atan diverge from 1.5: 1.5 → −1.69 → 2.32 → −5.11 → 32.3 with
        // |r| 0.983 → 1.04 → 1.16 → 1.38 → 1.54. After three watchdog steps the fourth full
        // step fails too; Newton returns to 1.5 and halves (x = −0.097), then converges to 0.
        let atan = |x: f64| (x.atan(), 1.0 / (1.0 + x * x));
        let (x, backtracks, returns) = watchdog_run(atan, 1.5, 3);
        assert!(x.abs() < 1e-9, "{x}");
        assert_eq!((backtracks, returns), (1, 1));
        // The same with an inadmissible region |x| > 10 (a residual of NaN there) and a budget
        // of five: the fourth full step lands at 32.3, and the non-finite trial returns too.
        let guarded = |x: f64| {
            if x.abs() > 10.0 {
                (f64::NAN, f64::NAN)
            } else {
                (x.atan(), 1.0 / (1.0 + x * x))
            }
        };
        let (x, backtracks, returns) = watchdog_run(guarded, 1.5, 5);
        assert!(x.abs() < 1e-9, "{x}");
        assert_eq!((backtracks, returns), (1, 1));
    }

    /// The cubics with a conservation defect 10⁶ × ‖r‖_∞ (a balance whose terms are far
    /// smaller than the equations' own, as for a mobile resident fluid).
    struct CubicWithBalance {
        cubic: Cubic,
        last_residual: f64,
    }

    impl NonlinearSystem for CubicWithBalance {
        fn len(&self) -> usize {
            self.cubic.len()
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            r: &mut [f64],
            jac: Option<&mut CscMatrix>,
        ) -> Result<()> {
            self.cubic.evaluate(x, r, jac)?;
            self.last_residual = r.iter().fold(0.0, |m, v| m.max(v.abs()));
            Ok(())
        }
        fn jacobian_pattern(&self) -> CscMatrix {
            self.cubic.jacobian_pattern()
        }
        fn variable_scale(&self) -> Vec<f64> {
            self.cubic.variable_scale()
        }
        fn balance_defect(&self) -> f64 {
            1e6 * self.last_residual
        }
    }

    #[test]
    fn iterates_until_the_balance_closes() {
        let solve = |balance_tol| {
            let mut sys = CubicWithBalance {
                cubic: Cubic {
                    b: [0.5f64, -2.0, 10.0].iter().map(|x| x.powi(3) + x).collect(),
                },
                last_residual: f64::INFINITY,
            };
            let params = NewtonParams {
                balance_tol,
                linear_solver: LinearSolverChoice::Direct,
                ..Default::default()
            };
            let mut newton = Newton::new(&sys, params);
            let mut x = vec![0.0; 3];
            let info = newton.solve(&mut sys, &mut x).unwrap();
            (info.iterations, sys.balance_defect())
        };
        // Residual and update tests alone stop at ‖r‖ ≈ 2.5e-13 (defect 2.5e-7); the balance
        // test takes the one more (quadratic) iteration that closes it.
        let (plain, plain_defect) = solve(f64::INFINITY);
        let (balanced, defect) = solve(1e-10);
        assert!(plain_defect > 1e-10, "{plain_defect:e}");
        assert!(defect <= 1e-10, "{defect:e}");
        assert_eq!(balanced, plain + 1);
    }

    /// r = A x − b with a dense 2×2 A, offered as a one-fluid flow system (blocks of 1): in
    /// blocks of 1 the pattern is tridiagonal, so `linear_solver = cpr` takes the block
    /// tridiagonal LU.
    struct Linear2 {
        a: [f64; 4],
        b: [f64; 2],
    }

    impl NonlinearSystem for Linear2 {
        fn len(&self) -> usize {
            2
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            r: &mut [f64],
            jac: Option<&mut CscMatrix>,
        ) -> Result<()> {
            let a = self.a;
            r[0] = a[0] * x[0] + a[1] * x[1] - self.b[0];
            r[1] = a[2] * x[0] + a[3] * x[1] - self.b[1];
            if let Some(j) = jac {
                // Column-major: (0,0), (1,0), (0,1), (1,1).
                j.values.copy_from_slice(&[a[0], a[2], a[1], a[3]]);
            }
            Ok(())
        }
        fn jacobian_pattern(&self) -> CscMatrix {
            CscMatrix {
                n: 2,
                col_ptr: vec![0, 2, 4],
                row_idx: vec![0, 1, 0, 1],
                values: vec![0.0; 4],
            }
        }
        fn variable_scale(&self) -> Vec<f64> {
            vec![1.0; 2]
        }
        fn flow_blocks(&self) -> Option<(usize, usize)> {
            Some((1, 0))
        }
    }

    /// The block tridiagonal LU pivots within blocks alone. A well-conditioned matrix is
    /// solved by it (one Newton iteration of a linear system, no GMRES, no sparse LU); one
    /// whose first pivot is zero (refused) or tiny (accepted, but the elimination's growth
    /// 1e13 leaves a linear residual of ~1e-3, above `krylov_rel_tol`) goes to the sparse LU
    /// with pivoting, which solves it. Without the residual check the tiny pivot would give
    /// no sparse LU and a wrong first update.
    #[test]
    fn block_tridiagonal_lu_falls_back_to_the_pivoting_lu() {
        let x_true = [0.3, -1.7];
        for (a, fallback) in [
            ([4.0, 1.0, -1.0, 3.0], false),
            ([0.0, 1.0, 1.0, 0.0], true),
            ([1e-13, 1.0, 1.0, 1.0], true),
        ] {
            let b = [
                a[0] * x_true[0] + a[1] * x_true[1],
                a[2] * x_true[0] + a[3] * x_true[1],
            ];
            let mut sys = Linear2 { a, b };
            let mut newton = Newton::new(&sys, NewtonParams::default());
            assert_eq!(newton.linear_solver_name(), "block-tridiagonal-lu");
            let mut x = vec![0.0; 2];
            let info = newton.solve(&mut sys, &mut x).unwrap();
            // The fallback is decided per linear solve (the first one at least; a confirming
            // solve of a round-off residual may pass the check).
            let flow_lus = info.flow_lu_factorizations;
            assert_eq!(flow_lus > 0, fallback, "{a:?}: {flow_lus} sparse LUs");
            assert_eq!(info.krylov_iterations, 0, "{a:?}");
            // One iteration solves a linear system to round-off (entries O(1), condition
            // number ≤ 10): a second one only confirms the update.
            assert!(info.iterations <= 2, "{a:?}: {}", info.iterations);
            for (u, v) in x.iter().zip(x_true) {
                assert!((u - v).abs() <= 1e-14, "{a:?}: {u} vs {v}");
            }
        }
    }

    #[test]
    fn reports_no_convergence_with_too_few_iterations() {
        let mut sys = Cubic {
            b: vec![1000.0 + 10.0],
        };
        let params = NewtonParams {
            max_iterations: 2,
            ..Default::default()
        };
        let mut newton = Newton::new(&sys, params);
        let mut x = vec![0.0];
        assert!(matches!(
            newton.solve(&mut sys, &mut x),
            Err(NewtonError::NoConvergence { .. })
        ));
    }
}
