//! Cross-check 4: 1D Buckley–Leverett, vertebrox (box method on a hexahedral column) vs FiPy
//! (cell-centred upwind finite volumes, Newton-linearised sweeps), both against the exact entropy
//! solution (`manufactured::BuckleyLeverett`).
//!
//! Brooks–Corey ℓ = 2, μ_C = μ_M = 0.01 Pa s, φ = 0.3, K = 1e-9 m², v_t = 1e-4 m/s, L = 1 m;
//! pure cement injected at x = 0 into pure marrow; t_end puts the front at x = 0.6 m.
//! Levels N = 50, 100, 200 cells, implicit Euler with dt = CFL · h / front speed (CFL 1) in
//! both codes. vertebrox: rigid, two-phase, Newtonian; `column(N, L, 0.01)`, injection
//! Q = v_t A on `x_min` with marrow saturation 0 there (Dirichlet inflow node), p = 0 and
//! s = 1 on `x_max` (fully upwind, so the outflow values do not act upstream before
//! breakthrough); Newton with [`WATCHDOG_STEPS`] watchdog steps, from the linear
//! [`PREDICTOR`].
//!
//! Errors: L1 against exact averages over each code's control volumes (vertebrox: dual cells
//! around the vertices, halved at the ends; FiPy: its cells). Monotone first-order schemes
//! converge at L1 order 1/2 … 1 for a shock (docs/verification.md §6.4; measured 0.76–0.82 for this
//! case on h = 1/50…1/800); gate for each code: fitted order ≥ 0.6 and finest L1 error ≤ 0.02.
//!
//! Code-to-code: in 1D the box scheme with a Dirichlet inflow node *is* the cell-centred
//! upwind scheme on cells shifted by h/2 (see `matched_difference`), so with the same dt the
//! matched saturations must agree to the nonlinear-solver tolerances: gate ≤ [`MATCHED_TOL`].
//! The L1 distance of the two profiles on [0, L] (staggered by h/2) is reported as well; it is
//! h/2 × (total variation 1) when the matched values agree, so its gate (order ≥ 0.5) only
//! guards against a different shift.

use super::{common_fields, reference_label, CommonFields};
use super::{get_f64, get_rows, write_json, ReferenceRun};
use crate::assembly::column_system::ColumnSystem;
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::mesh::column::{column, station_vertex};
use crate::physics::brooks_corey::BrooksCorey;
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use crate::solver::newton::{Newton, NewtonInfo, NewtonParams, NonlinearSystem};
use crate::time::adaptive_euler::{integrate, Predictor, SteppedSystem, TimeInfo, TimeStepParams};
use crate::verification::report::observed_order;
use crate::verification::{CaseReport, LevelReport};
use manufactured::{BuckleyLeverett, BuckleyLeverettParams};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Case name.
pub const CASE: &str = "crosscheck-fipy-buckley-leverett";
/// Reference output file.
pub const OUTPUT: &str = "fipy_buckley_leverett.json";
/// Cells of the levels.
pub const LEVELS: [usize; 3] = [50, 100, 200];
/// Required L1 order of each code against the exact solution.
pub const REQUIRED_ORDER: f64 = 0.6;
/// Required order of the code-to-code L1 distance.
pub const REQUIRED_DIFFERENCE_ORDER: f64 = 0.5;
/// Gate on the matched saturations (see `matched_difference`): Newton (scaled update ≤ 1e-11)
/// and FiPy's Newton sweeps (max |ΔS| < 1e-11) both stop at ~1e-11 per step (after quadratic
/// convergence, so the true error is smaller still); over ≤ 120 steps of a contractive
/// (monotone, implicit) scheme the difference stays far below 1e-6.
pub const MATCHED_TOL: f64 = 1e-6;
/// Largest admitted L1 error on the finest level (both codes) \[m·(saturation)\].
pub const FINEST_L1_TOL: f64 = 0.02;

const LAMBDA_BC: f64 = 2.0;
const MU_PA_S: f64 = 0.01;
const POROSITY: f64 = 0.3;
const K_M2: f64 = 1e-9;
const V_T_M_PER_S: f64 = 1e-4;
/// Length of the column \[m\].
pub const LENGTH_M: f64 = 1.0;
const WIDTH_M: f64 = 0.01;
const FRONT_AT_M: f64 = 0.6;
const CFL: f64 = 1.0;

/// The exact solution.
pub fn exact() -> Result<BuckleyLeverett> {
    BuckleyLeverett::new(BuckleyLeverettParams::newtonian(
        LAMBDA_BC,
        MU_PA_S,
        MU_PA_S,
        POROSITY,
        V_T_M_PER_S,
    ))
    .map_err(|e| Error::numerical("Buckley-Leverett solution", e.to_string()))
}

fn bl_err(e: manufactured::Error) -> Error {
    Error::numerical("Buckley-Leverett solution", e.to_string())
}

/// End time \[s\] (front at `FRONT_AT_M`) and the time step of `n` cells \[s\] (CFL 1).
pub fn times(bl: &BuckleyLeverett, n: usize) -> (f64, f64) {
    steps_at(bl, n, CFL)
}

/// End time \[s\] and the time step of `n` cells at the Courant number `cfl` (front speed ×
/// dt / h, finite and > 0) \[s\]: the largest step at most `cfl` h / speed that divides t_end
/// evenly.
pub fn times_at(bl: &BuckleyLeverett, n: usize, cfl: f64) -> Result<(f64, f64)> {
    if !(cfl.is_finite() && cfl > 0.0) {
        return Err(Error::invalid(
            "Buckley-Leverett column: Courant number",
            cfl,
            "a finite number > 0",
        ));
    }
    Ok(steps_at(bl, n, cfl))
}

fn steps_at(bl: &BuckleyLeverett, n: usize, cfl: f64) -> (f64, f64) {
    let speed = bl.front_speed();
    let t_end = FRONT_AT_M / speed;
    let h = LENGTH_M / n as f64;
    let steps = (t_end / (cfl * h / speed) - 1e-9).ceil().max(1.0);
    (t_end, t_end / steps)
}

/// The reference run.
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "fipy_buckley_leverett.py",
        inputs: vec!["buckley_leverett.params.json".into()],
        output: OUTPUT,
    }
}

/// Write the parameters (FiPy builds its own 1D grid of N cells on [0, L]).
pub fn write_inputs(dir: &Path) -> Result<()> {
    let bl = exact()?;
    let (t_end, _) = times(&bl, LEVELS[0]);
    write_json(
        dir,
        "buckley_leverett.params.json",
        &serde_json::json!({
            "lambda_bc": LAMBDA_BC,
            "mu_cement_pa_s": MU_PA_S,
            "mu_marrow_pa_s": MU_PA_S,
            "porosity": POROSITY,
            "total_velocity_m_per_s": V_T_M_PER_S,
            "length_m": LENGTH_M,
            "front_speed_m_per_s": bl.front_speed(),
            "t_end_s": t_end,
            "cfl": CFL,
            "levels": LEVELS,
            "sweep_tol": 1e-11,
            "max_sweeps": 100,
        }),
    )
}

/// What a vertebrox column run returns.
#[derive(Debug, Clone)]
pub struct ColumnRun {
    /// Cement saturation at the N + 1 stations at t_end.
    pub cement_saturation: Vec<f64>,
    /// Wall time of the geometry, the system set-up and the time loop \[s\].
    pub wall_seconds: f64,
    /// Unknowns.
    pub dofs: usize,
    /// Accepted time steps.
    pub steps: usize,
    /// Rejected step attempts (retried with half the step).
    pub rejected_steps: usize,
    /// Newton iterations over all steps (those of rejected attempts included).
    pub newton_iterations: u64,
    /// Residual/Jacobian evaluations over all steps (line-search trials included).
    pub evaluations: u64,
    /// Line-search step halvings over all steps.
    pub backtracks: u64,
}

/// Watchdog steps of the column runs ([`NewtonParams::watchdog_steps`]). Where the front
/// enters a fresh box, Newton's residual stays above that of the step's start for up to four
/// or five iterations before it converges (the full step from a box of zero cement mobility
/// lands on the convex side of the root); backtracking there cut the steps to 1/4–1/8 and
/// took 10–26 iterations per step at 1600 cells instead of 7–10. Measured on the first 200
/// cells' run: 5 watchdog steps still returned 14 times, 8 never (nor at 400–1600 cells;
/// measured without the [`PREDICTOR`], and at 400 cells with it: no return either).
pub const WATCHDOG_STEPS: u32 = 8;

/// Newton's first guess of each step in the column runs ([`Predictor::Linear`]): at 400 cells
/// 1532 instead of 2012 Newton iterations, at 800 cells 3192 instead of 3771 (with the
/// watchdog steps; the same 240 and 480 steps).
pub const PREDICTOR: Predictor = Predictor::Linear;

/// Whether the 1D column runs start Newton from a transport sweep
/// ([`TimeStepParams::transport_sweep`], after the [`PREDICTOR`]): on this injection-driven
/// column of Newtonian fluids the sweep's saturations are the step's solution (see
/// [`ColumnSystem::transport_guess`]), so Newton takes two iterations per step at any
/// Courant number instead of one per box the front crosses. Measured at 1600 cells in
/// alternating runs: CFL 1, 1920 instead of 6197 iterations, 0.23 instead of 0.46–0.47 s;
/// CFL 0.16, 12 000 instead of 19 713, 1.36–1.40 instead of 1.60–1.63 s; one step length at
/// 100–1600 cells (CFL 1–16), 120 iterations over the 60 steps at every N instead of
/// 385–5475 with 11 rejected steps at 1600 cells. The performance report measures both.
pub const TRANSPORT_SWEEP: bool = true;

/// Which discretization of the column a run solves: the same box scheme either way (see
/// [`crate::assembly::column_system`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnScheme {
    /// The hexahedral column `column(N, L, 0.01)` with the 3D system (four vertices per
    /// station): what the cross-check verifies.
    Hexahedral,
    /// One (p, s) pair per station ([`ColumnSystem`]), as FiPy's 1D grid: what the
    /// performance report times against FiPy.
    OneDimensional,
}

/// vertebrox's run on `n` cells (hexahedral column).
pub fn solve(n: usize) -> Result<ColumnRun> {
    solve_with(n, WATCHDOG_STEPS, PREDICTOR)
}

/// [`solve`] with `watchdog_steps` watchdog steps (0: plain backtracking) and `predictor`.
pub fn solve_with(n: usize, watchdog_steps: u32, predictor: Predictor) -> Result<ColumnRun> {
    solve_case(
        n,
        CFL,
        watchdog_steps,
        predictor,
        ColumnScheme::Hexahedral,
        false,
    )
}

/// [`solve`] at the Courant number `cfl` instead of 1 (time steps of [`times_at`]).
pub fn solve_at(n: usize, cfl: f64) -> Result<ColumnRun> {
    solve_scheme_at(n, cfl, ColumnScheme::Hexahedral)
}

/// The run on `n` cells at the Courant number `cfl` with the discretization `scheme`, the 1D
/// column from the [`TRANSPORT_SWEEP`]'s first guess (the hexahedral system has none).
pub fn solve_scheme_at(n: usize, cfl: f64, scheme: ColumnScheme) -> Result<ColumnRun> {
    let sweep = scheme == ColumnScheme::OneDimensional && TRANSPORT_SWEEP;
    solve_scheme_with(n, cfl, scheme, sweep)
}

/// [`solve_scheme_at`] with the transport sweep on or off (on: 1D column only).
pub fn solve_scheme_with(
    n: usize,
    cfl: f64,
    scheme: ColumnScheme,
    transport_sweep: bool,
) -> Result<ColumnRun> {
    times_at(&exact()?, n, cfl)?;
    solve_case(n, cfl, WATCHDOG_STEPS, PREDICTOR, scheme, transport_sweep)
}

/// The column's problem: rigid, two Newtonian fluids, injection at `x_min`.
fn column_problem() -> Result<Problem> {
    let fluid = FluidLaw::newtonian(MU_PA_S)?;
    Ok(Problem {
        physics: Physics {
            mechanics: Mechanics::Rigid,
            phases: Phases::Two {
                cement: fluid.clone(),
                marrow: fluid,
                relative_permeability: BrooksCorey::new(LAMBDA_BC)?,
            },
        },
        materials: vec![Material {
            permeability_m2: K_M2,
            porosity: POROSITY,
            lame: LameParameters::new(1.0, 1.0)?, // unused: rigid skeleton
        }],
        boundary: vec![
            BoundaryCondition::Injection {
                tag: "x_min".into(),
                rate_m3_per_s: V_T_M_PER_S * WIDTH_M * WIDTH_M,
            },
            BoundaryCondition::Dirichlet {
                tag: "x_min".into(),
                field: Field::Saturation,
                value: FieldValue::Constant(0.0),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Pressure,
                value: FieldValue::Constant(0.0),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Saturation,
                value: FieldValue::Constant(1.0),
            },
        ],
        sources: None,
        // Marrow-filled column with the flow already established: the steady marrow pressure
        // p = v_t μ_M (L − x)/K (k_r^M(1) = 1) as initial state and first Newton guess.
        initial: InitialState {
            pressure: FieldValue::Function(Arc::new(|x: [f64; 3], _t: f64| {
                V_T_M_PER_S * MU_PA_S * (LENGTH_M - x[0]) / K_M2
            })),
            ..InitialState::default()
        },
        // Δp ≈ v_t μ L / K (unit total mobility).
        pressure_scale_pa: V_T_M_PER_S * MU_PA_S * LENGTH_M / K_M2,
    })
}

fn solve_case(
    n: usize,
    cfl: f64,
    watchdog_steps: u32,
    predictor: Predictor,
    scheme: ColumnScheme,
    transport_sweep: bool,
) -> Result<ColumnRun> {
    let bl = exact()?;
    let (t_end, dt) = times_at(&bl, n, cfl)?;
    let problem = column_problem()?;
    // The saturation update limit (0.2 per iteration) needs more than the default 20 iterations
    // where the front enters a fresh cell at CFL 1, and the codes are compared at the same dt.
    // Where even 150 do not suffice (at 800 cells the first step: cement entering boxes of
    // zero cement mobility), the step is retried in halves and dt grows back to the common
    // step after the next easy step (growth 2). With growth 1 dt stayed halved for the rest of
    // the run: 960 instead of 481 steps at 800 cells (5805 instead of 5329 Newton iterations).
    let newton_params = NewtonParams {
        max_iterations: 150,
        residual_tol: 1e-12,
        update_tol: 1e-11,
        watchdog_steps,
        ..NewtonParams::default()
    };
    let params = TimeStepParams {
        dt_initial_s: dt,
        dt_max_s: dt,
        growth: 2.0,
        predictor,
        transport_sweep,
        ..TimeStepParams::default()
    };
    // The wall time counts the geometry, the system set-up and the time loop (not the mesh).
    let (s_c, dofs, info, totals, wall) = match scheme {
        ColumnScheme::Hexahedral => {
            let m = column(n, LENGTH_M, WIDTH_M)?;
            let t0 = Instant::now();
            let geom = BoxGeometry::new(&m)?;
            let mut sys = TpmSystem::new(&m, &geom, &problem, AssemblyOptions::default())?;
            let x0 = sys.initial_state();
            let (x, info, totals) = run_column(&mut sys, x0, newton_params, t_end, &params)?;
            let wall = t0.elapsed().as_secs_f64();
            // Stations: the column's vertices on the axis y = z = 0.
            let s_c = (0..=n)
                .map(|i| {
                    1.0 - x[sys
                        .dofs
                        .index(station_vertex(i), Field::Saturation)
                        .expect("two-phase")]
                })
                .collect();
            (s_c, sys.dofs.len(), info, totals, wall)
        }
        ColumnScheme::OneDimensional => {
            let area = WIDTH_M * WIDTH_M;
            let t0 = Instant::now();
            let mut sys =
                ColumnSystem::new(n, LENGTH_M, area, &problem, AssemblyOptions::default())?;
            let x0 = sys.initial_state();
            let (x, info, totals) = run_column(&mut sys, x0, newton_params, t_end, &params)?;
            let wall = t0.elapsed().as_secs_f64();
            let s_c = sys.saturations(&x).iter().map(|s| 1.0 - s).collect();
            (s_c, sys.len(), info, totals, wall)
        }
    };
    Ok(ColumnRun {
        cement_saturation: s_c,
        wall_seconds: wall,
        dofs,
        steps: info.steps,
        rejected_steps: info.rejected_steps,
        newton_iterations: info.newton_iterations,
        evaluations: totals.evaluations.into(),
        backtracks: totals.backtracks.into(),
    })
}

/// Integrate `sys` from `x` at t = 0 to `t_end` with a fresh Newton solver: the final state,
/// the time stepper's counts and Newton's totals.
fn run_column<S: SteppedSystem>(
    sys: &mut S,
    mut x: Vec<f64>,
    newton_params: NewtonParams,
    t_end: f64,
    params: &TimeStepParams,
) -> Result<(Vec<f64>, TimeInfo, NewtonInfo)> {
    let mut newton = Newton::new(sys, newton_params);
    let info = integrate(
        sys,
        &mut newton,
        &mut x,
        0.0,
        t_end,
        params,
        &[],
        |_, _, _| Ok(()),
    )?;
    Ok((x, info, newton.totals))
}

/// L1 error of a piecewise-constant profile with values `vals` on the control volumes
/// `[edges[k], edges[k+1]]` against the exact averages.
fn l1_error(bl: &BuckleyLeverett, t: f64, edges: &[f64], vals: &[f64]) -> Result<f64> {
    let mut e = 0.0;
    for (k, v) in vals.iter().enumerate() {
        let (a, b) = (edges[k], edges[k + 1]);
        e += (v - bl.average_over(a, b, t).map_err(bl_err)?).abs() * (b - a);
    }
    Ok(e)
}

/// L1 error of a column run's cement saturations at the N + 1 stations
/// ([`ColumnRun::cement_saturation`], `n` cells) at t_end against the exact averages over the
/// dual cells (the cross-check's measure) \[m\].
pub fn vertex_l1_error(bl: &BuckleyLeverett, n: usize, cement_saturation: &[f64]) -> Result<f64> {
    if cement_saturation.len() != n + 1 {
        return Err(Error::invalid(
            "Buckley-Leverett column: station saturations",
            cement_saturation.len(),
            format!("{} values (n + 1 stations)", n + 1),
        ));
    }
    let (t_end, _) = times(bl, n);
    l1_error(bl, t_end, &dual_edges(n), cement_saturation)
}

/// Control-volume edges of the vertex-centred (dual) cells of `n` cells on [0, L].
fn dual_edges(n: usize) -> Vec<f64> {
    let h = LENGTH_M / n as f64;
    let mut e = vec![0.0];
    e.extend((0..n).map(|i| (i as f64 + 0.5) * h));
    e.push(LENGTH_M);
    e
}

/// L1 distance of vertebrox's dual-cell profile and FiPy's cell profile (exact: both are
/// constant on the half-cells).
fn l1_distance(vx: &[f64], fipy: &[f64], n: usize) -> f64 {
    let h = LENGTH_M / n as f64;
    (0..2 * n)
        .map(|k| {
            let node = k.div_ceil(2); // half-cell k lies in the dual cell of vertex ⌈k/2⌉
            let cell = k / 2;
            (vx[node] - fipy[cell]).abs() * h / 2.0
        })
        .sum()
}

/// `max_i |s_vx[i+1] − s_fipy[i]|`: in 1D the box scheme with a Dirichlet inflow node is the
/// cell-centred upwind scheme on the cells `[(i+½)h, (i+3/2)h]` (the dual cells of vertices
/// 1…N), i.e. FiPy's cells shifted by h/2: vertex 1's box receives the inflow flux
/// v_t f(1) from vertex 0 exactly as FiPy's cell 0 does from the inflow face. With the same dt
/// and both nonlinear solves converged, the matched values agree to the solver tolerances.
fn matched_difference(vx: &[f64], fipy: &[f64]) -> f64 {
    fipy.iter()
        .zip(&vx[1..])
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
}

/// Compare vertebrox and the committed FiPy output with the exact solution and each other.
pub fn run(dir: &Path, quick: bool) -> Result<CaseReport> {
    let _ = quick; // the three levels are cheap; quick and full runs are the same
    let reference = super::read_reference(dir, OUTPUT)?;
    let ref_levels = super::reference_levels(&reference, OUTPUT, LEVELS.len())?;
    let bl = exact()?;
    let mut levels = Vec::new();
    let mut failures = Vec::new();
    let (mut pts_vx, mut pts_fp, mut pts_d) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ref_wall_total, mut vx_wall_total) = (0.0, 0.0);
    let mut same_scheme_max = 0.0f64;
    for (&n, rl) in LEVELS.iter().zip(ref_levels) {
        let (t_end, dt) = times(&bl, n);
        let s_fp: Vec<f64> = get_rows(rl, OUTPUT, "saturation", 1)?
            .into_iter()
            .map(|r| r[0])
            .collect();
        if s_fp.len() != n {
            return Err(Error::invalid(
                format!("{OUTPUT}: level {n} saturation"),
                s_fp.len(),
                format!("{n} cells (regenerate the reference)"),
            ));
        }
        let fp_dt = get_f64(rl, OUTPUT, "dt_s")?;
        if (fp_dt - dt).abs() > 1e-9 * dt {
            failures.push(format!("level {n}: FiPy dt {fp_dt} != vertebrox dt {dt}"));
        }
        let ref_wall = get_f64(rl, OUTPUT, "wall_seconds")?;
        let ColumnRun {
            cement_saturation: s_vx,
            wall_seconds: wall,
            dofs,
            steps,
            newton_iterations: newton_its,
            ..
        } = solve(n)?;
        let fp_steps = rl.get("steps").and_then(|v| v.as_u64()).unwrap_or(0);
        if steps as u64 != fp_steps {
            failures.push(format!(
                "level {n}: vertebrox took {steps} steps, FiPy {fp_steps} (same dt required)"
            ));
        }
        let h = LENGTH_M / n as f64;
        let cell_edges: Vec<f64> = (0..=n).map(|i| i as f64 * h).collect();
        let e_vx = l1_error(&bl, t_end, &dual_edges(n), &s_vx)?;
        let e_fp = l1_error(&bl, t_end, &cell_edges, &s_fp)?;
        let d = l1_distance(&s_vx, &s_fp, n);
        let same = matched_difference(&s_vx, &s_fp);
        same_scheme_max = same_scheme_max.max(same);
        // FiPy's cement volume balance (no outflow before breakthrough).
        let vol = get_f64(rl, OUTPUT, "cement_volume_per_area_m")?;
        let inj = get_f64(rl, OUTPUT, "injected_volume_per_area_m")?;
        if (vol - inj).abs() > 1e-8 * inj {
            failures.push(format!(
                "level {n}: FiPy cement volume {vol:e} != injected {inj:e}"
            ));
        }
        pts_vx.push((h, e_vx));
        pts_fp.push((h, e_fp));
        pts_d.push((h, d));
        ref_wall_total += ref_wall;
        vx_wall_total += wall;
        let mut errors = BTreeMap::new();
        errors.insert("vertebrox_s_l1".to_string(), e_vx);
        errors.insert("fipy_s_l1".to_string(), e_fp);
        errors.insert("vertebrox_fipy_s_l1_distance".to_string(), d);
        errors.insert("vertebrox_fipy_matched_max_difference".to_string(), same);
        let mut extra = BTreeMap::new();
        extra.insert("reference_wall_seconds".into(), serde_json::json!(ref_wall));
        extra.insert("steps".into(), serde_json::json!(steps));
        extra.insert("newton_iterations".into(), serde_json::json!(newton_its));
        extra.insert(
            "fipy_sweeps_total".into(),
            rl.get("sweeps_total").cloned().unwrap_or_default(),
        );
        levels.push(LevelReport {
            h,
            dt,
            dofs,
            errors,
            wall_seconds: wall,
            extra,
        });
    }
    let o_vx = observed_order(&pts_vx);
    let o_fp = observed_order(&pts_fp);
    let o_d = observed_order(&pts_d);
    for (name, o, req) in [
        ("vertebrox", o_vx, REQUIRED_ORDER),
        ("FiPy", o_fp, REQUIRED_ORDER),
        ("vertebrox − FiPy distance", o_d, REQUIRED_DIFFERENCE_ORDER),
    ] {
        if !super::holds(req, o) {
            failures.push(format!("{name}: observed L1 order {o:.3} < {req}"));
        }
    }
    let (fin_vx, fin_fp, fin_d) = (pts_vx[2].1, pts_fp[2].1, pts_d[2].1);
    for (name, e) in [("vertebrox", fin_vx), ("FiPy", fin_fp)] {
        if !super::holds(e, FINEST_L1_TOL) {
            failures.push(format!("{name}: finest L1 error {e:.3e} > {FINEST_L1_TOL}"));
        }
    }
    if !super::holds(same_scheme_max, MATCHED_TOL) {
        failures.push(format!(
            "matched vertebrox/FiPy saturations differ by {same_scheme_max:.3e} > {MATCHED_TOL:e}"
        ));
    }
    let mut observed = BTreeMap::new();
    observed.insert("vertebrox_s_l1".to_string(), o_vx);
    observed.insert("fipy_s_l1".to_string(), o_fp);
    observed.insert("vertebrox_fipy_s_l1_distance".to_string(), o_d);
    let mut required = BTreeMap::new();
    required.insert("vertebrox_s_l1".to_string(), REQUIRED_ORDER);
    required.insert("fipy_s_l1".to_string(), REQUIRED_ORDER);
    required.insert(
        "vertebrox_fipy_s_l1_distance".to_string(),
        REQUIRED_DIFFERENCE_ORDER,
    );
    let mut extra = BTreeMap::new();
    extra.insert(
        "max_rel_difference".into(),
        serde_json::json!(same_scheme_max),
    );
    extra.insert(
        "matched_max_difference".into(),
        serde_json::json!(same_scheme_max),
    );
    extra.insert(
        "vertebrox_fipy_s_l1_distance".into(),
        serde_json::json!(fin_d),
    );
    extra.insert("vertebrox_s_l1".into(), serde_json::json!(fin_vx));
    extra.insert("fipy_s_l1".into(), serde_json::json!(fin_fp));
    common_fields(&mut extra, CommonFields {
        quantity: "cement saturation at t_end: vertebrox vertex i+1 vs FiPy cell i (same scheme, all levels)",
        tolerance: serde_json::json!(format!(
            "matched ≤ {MATCHED_TOL:e}; L1 orders ≥ {REQUIRED_ORDER}, finest L1 ≤ {FINEST_L1_TOL}"
        )),
        reference_wall_seconds: ref_wall_total,
        vertebrox_wall_seconds: vx_wall_total,
        reference: reference_label(&reference, "FiPy", "fipy_version", "cell-centred upwind FV, Newton sweeps, LinearLUSolver"),
    });
    Ok(CaseReport {
        case: CASE.into(),
        pass: failures.is_empty(),
        levels,
        observed_order: observed,
        required_order: required,
        extra,
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CFL 1 is the cross-check's step; halving the Courant number doubles the steps of the
    /// fixed t_end (0.6 N steps at CFL 1: the front moves 0.6 m at one cell per step).
    #[test]
    fn courant_number_sets_the_steps() {
        let bl = exact().unwrap();
        assert_eq!(times_at(&bl, 100, CFL).unwrap(), times(&bl, 100));
        let (t_end, dt1) = times_at(&bl, 100, 1.0).unwrap();
        let (_, dt_half) = times_at(&bl, 100, 0.5).unwrap();
        assert!(((t_end / dt1) - 60.0).abs() < 1e-9, "{}", t_end / dt1);
        assert!(
            ((t_end / dt_half) - 120.0).abs() < 1e-9,
            "{}",
            t_end / dt_half
        );
    }

    #[test]
    fn bad_courant_numbers_and_station_counts_are_refused() {
        let bl = exact().unwrap();
        for cfl in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = solve_at(10, cfl).unwrap_err().to_string();
            assert!(e.contains("Courant number"), "{e}");
            assert!(times_at(&bl, 10, cfl).is_err());
        }
        let e = vertex_l1_error(&bl, 10, &[0.0; 10])
            .unwrap_err()
            .to_string();
        assert!(e.contains("11 values"), "{e}");
    }
}
