//! A scenario run from start to finish. The driver reads like the table of contents of a run:
//!
//! 1. build the scenario: mesh → box geometry → problem (physics, materials, boundary);
//! 2. check that each non-Newtonian fluid's flux closure is single-valued;
//! 3. set up the monolithic system and Newton (sparse LU, symbolic analysis reused);
//! 4. integrate in time with adaptive implicit Euler, in segments between checkpoint times
//!    (`output.checkpoint_interval_s`), recording the injection force, the volume balance and
//!    the fields after every step and saving a checkpoint after every segment;
//! 5. write `summary.json`, `history.csv` and `fields.pvd` atomically into the output folder.
//!
//! [`resume`] continues an interrupted run from its last checkpoint (see [`checkpoint`]).

pub mod checkpoint;
pub mod observables;
pub mod outputs;

use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::problem::Phases;
use crate::scenario::build::{build, BuiltScenario};
use crate::scenario::Scenario;
use crate::solver::linear::LinearBackendSpec;
use crate::solver::newton::Newton;
use crate::time::adaptive_euler::{integrate, StepInfo, TimeInfo, TimeStepParams};
use checkpoint::{Checkpoint, Restored, SavedScenario, CHECKPOINT_VERSION};
use observables::{Observer, RunTotals};
use outputs::{OutputFolder, Summary};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (replaced atomically when the run finishes).
    pub out_dir: PathBuf,
    /// Progress display: a one-line bar on a terminal, plain log lines otherwise, or nothing.
    pub progress: Progress,
}

/// Progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// One log line per accepted step.
    Lines,
    /// A single updating line (terminal).
    Bar,
}

/// Run `scenario` (`base`: folder of the scenario file, for relative paths) and write results.
pub fn run(scenario: &Scenario, base: Option<&Path>, options: &RunOptions) -> Result<Summary> {
    let base_abs = match base.filter(|b| !b.as_os_str().is_empty()) {
        Some(b) => Some(std::path::absolute(b).map_err(|e| Error::Io {
            path: b.to_path_buf(),
            source: e,
        })?),
        None => base.map(|_| std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))),
    };
    drive(scenario, base_abs.as_deref(), options, None)
}

/// Continue the interrupted run whose output folder is `out_dir` from its last checkpoint
/// (found in the staging folder `.NAME.partial-PID` next to `out_dir`, see
/// [`checkpoint::find`]). The scenario is the one saved with the checkpoint.
pub fn resume(out_dir: &Path, progress: Progress) -> Result<Summary> {
    let staging = checkpoint::find(out_dir)?;
    let restored = checkpoint::load(&staging)?;
    let scenario = restored.saved.scenario.clone();
    let base = restored.saved.base_dir.clone();
    drive(
        &scenario,
        base.as_deref(),
        &RunOptions {
            out_dir: out_dir.to_path_buf(),
            progress,
        },
        Some(restored),
    )
}

/// Ends of the integration segments: checkpoint times k·Δt_cp below `t_end`, then `t_end`.
pub fn segment_ends(t_end_s: f64, checkpoint_interval_s: f64) -> Vec<f64> {
    let mut ends = Vec::new();
    if checkpoint_interval_s > 0.0 {
        let mut k = 1u64;
        loop {
            let t = k as f64 * checkpoint_interval_s;
            if t >= t_end_s * (1.0 - 1e-9) || ends.len() > 100_000 {
                break;
            }
            ends.push(t);
            k += 1;
        }
    }
    ends.push(t_end_s);
    ends
}

/// Mirror of the step-size rule of [`integrate`] (same order of operations), fed with the
/// accepted steps, so a segment can hand the next one the step the integrator would have
/// tried next. Exactness is not needed for reproducibility (uninterrupted and resumed runs
/// both restart every segment with this value); it only keeps a segment boundary from
/// changing the step sequence of an unsegmented run with the same stops.
struct DtTracker {
    p: TimeStepParams,
    dt: f64,
    t: f64,
    t_end: f64,
    eps: f64,
    stops: Vec<f64>,
    accepted: usize,
}

impl DtTracker {
    fn new(p: &TimeStepParams, t_start: f64, t_end: f64, stops: &[f64]) -> Self {
        DtTracker {
            p: *p,
            dt: p.dt_initial_s.min(p.dt_max_s),
            t: t_start,
            t_end,
            eps: 1e-12 * (t_end - t_start).abs().max(f64::MIN_POSITIVE),
            stops: stops.to_vec(),
            accepted: 0,
        }
    }

    fn accept(&mut self, step: &StepInfo) {
        let (t, eps) = (self.t, self.eps);
        let next_stop = self
            .stops
            .iter()
            .copied()
            .filter(|&s| s > t + eps)
            .fold(self.t_end, f64::min);
        let clamp = |dt: f64| {
            let mut h = dt.min(next_stop - t);
            if next_stop - (t + h) < 0.05 * h {
                h = next_stop - t;
            }
            h
        };
        let mut dt = self.dt;
        for _ in 0..step.retries {
            dt = clamp(dt) * self.p.shrink;
        }
        let h = step.dt_s;
        if step.newton.iterations <= self.p.easy_iterations && h >= 0.999 * dt {
            dt = (dt * self.p.growth).min(self.p.dt_max_s);
        }
        self.dt = dt;
        self.t = step.time_s;
        self.accepted += 1;
    }
}

fn drive(
    scenario: &Scenario,
    base: Option<&Path>,
    options: &RunOptions,
    restored: Option<Restored>,
) -> Result<Summary> {
    let wall = Instant::now();
    let built = build(scenario, base)?;
    check_closures(scenario, &built)?;
    let ci = scenario.output.checkpoint_interval_s;
    if !(ci.is_finite() && ci >= 0.0) {
        return Err(Error::invalid(
            "output.checkpoint_interval_s",
            ci,
            "a finite interval >= 0 s (0: no checkpoints)",
        ));
    }
    let folder = match &restored {
        Some(r) => OutputFolder::adopt(&options.out_dir, &r.staging)?,
        None => OutputFolder::create(&options.out_dir)?,
    };
    let stabilization = scenario.discretization.pressure_stabilization;
    if let crate::assembly::stabilization::PressureStabilization::FluidPressureLaplacian {
        factor,
    } = stabilization
    {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(Error::invalid(
                "discretization.pressure_stabilization.factor",
                factor,
                "a finite dimensionless factor > 0",
            ));
        }
    }
    let mut system = TpmSystem::new(
        &built.mesh,
        &built.geometry,
        &built.problem,
        AssemblyOptions {
            pressure_stabilization: stabilization,
            ..AssemblyOptions::default()
        },
    )?;
    let mut newton = Newton::with_backend(&system, scenario.newton, &scenario.linear)?;
    let linear_backend = LinearBackendSpec::name(scenario.linear.resolve()?);
    let mut observer = Observer::new(scenario, &built, &folder, options.progress)?;
    let ends = segment_ends(built.t_end_s, ci);
    // State at the start of the first segment to integrate.
    let mut x;
    let mut totals = TimeInfo::default();
    let (first_segment, mut t0, mut dt_next);
    let (closure_before, lu_before, wall_before, work_before);
    match restored {
        Some(r) => {
            let cp = r.checkpoint;
            if cp.dofs != system.dofs.len() || cp.index >= ends.len() {
                return Err(Error::Input {
                    file: folder.staging.join(checkpoint::CHECKPOINT_DIR),
                    location: "checkpoint".into(),
                    message: format!(
                        "does not match the rebuilt run ({} unknowns, checkpoint {} of {}; expected {} unknowns)",
                        cp.dofs,
                        cp.index,
                        ends.len(),
                        system.dofs.len()
                    ),
                });
            }
            x = r.x;
            observer.restore(&cp.observer)?;
            totals.steps = cp.steps;
            totals.rejected_steps = cp.rejected_steps;
            totals.newton_iterations = cp.newton_iterations;
            first_segment = cp.index;
            t0 = cp.t_s;
            dt_next = cp.dt_next_s;
            closure_before = cp.closure_evaluations;
            lu_before = cp.lu_factorizations;
            wall_before = cp.wall_seconds;
            work_before = cp.solver_work;
        }
        None => {
            x = system.initial_state();
            observer.record_initial(&mut system, &x)?;
            checkpoint::save_scenario(
                &folder.staging,
                &SavedScenario {
                    base_dir: base.map(Path::to_path_buf),
                    scenario: scenario.clone(),
                },
            )?;
            first_segment = 0;
            t0 = 0.0;
            dt_next = scenario.time.dt_initial_s;
            closure_before = 0;
            lu_before = 0;
            wall_before = 0.0;
            work_before = outputs::SolverWork::default();
        }
    }
    let stops = observer.output_times();
    for (k, &t1) in ends.iter().enumerate().skip(first_segment) {
        let mut params = scenario.time;
        params.dt_initial_s = dt_next;
        let mut tracker = DtTracker::new(&params, t0, t1, &stops);
        let steps_before = totals.steps;
        let seg = integrate(
            &mut system,
            &mut newton,
            &mut x,
            t0,
            t1,
            &params,
            &stops,
            |sys, x, step| {
                let global = StepInfo {
                    step: steps_before + step.step,
                    ..*step
                };
                observer.record_step(sys, x, &global)?;
                tracker.accept(step);
                Ok(())
            },
        )
        .map_err(|e| match e {
            Error::Numerical { context, message } => Error::Numerical {
                context,
                message: format!(
                    "run step {} from t = {:.6e} s: {message}",
                    steps_before + tracker.accepted + 1,
                    tracker.t
                ),
            },
            other => other,
        })?;
        totals.steps += seg.steps;
        totals.rejected_steps += seg.rejected_steps;
        totals.newton_iterations += seg.newton_iterations;
        t0 = t1;
        dt_next = tracker.dt;
        if k + 1 < ends.len() {
            let cp = Checkpoint {
                version: CHECKPOINT_VERSION,
                scenario: scenario.name.clone(),
                dofs: system.dofs.len(),
                index: k + 1,
                t_s: t1,
                dt_next_s: dt_next,
                steps: totals.steps,
                rejected_steps: totals.rejected_steps,
                newton_iterations: totals.newton_iterations,
                closure_evaluations: closure_before + system.closure_calls,
                lu_factorizations: lu_before + newton.factorizations(),
                wall_seconds: wall_before + wall.elapsed().as_secs_f64(),
                solver_work: work_before.plus(&newton.totals),
                state_file: format!("state-{}.bin", k + 1),
                observer: observer.state(),
            };
            checkpoint::save(&folder.staging, &cp, &x)?;
        }
    }
    let run_totals = RunTotals {
        closure_evaluations: closure_before + system.closure_calls,
        lu_factorizations: lu_before + newton.factorizations(),
        wall_seconds: wall_before + wall.elapsed().as_secs_f64(),
        solver_work: work_before.plus(&newton.totals),
        linear_backend,
        linear_solver: newton.linear_solver_name(),
    };
    let summary = observer.finish(&mut system, &x, &totals, &run_totals)?;
    folder.commit()?;
    Ok(summary)
}

/// Each non-Newtonian fluid's flux closure must be single-valued over the velocities the run
/// can reach (docs/rheology.md §6); fail before the first step if it is not.
fn check_closures(sc: &Scenario, b: &BuiltScenario) -> Result<()> {
    let mat = b.problem.materials[0];
    let inlet_area = b
        .geometry
        .tag_area(b.mesh.tag_id(&sc.injection.tag).unwrap_or(0));
    let v_in = if inlet_area > 0.0 {
        b.rate / inlet_area
    } else {
        1.0
    };
    // |∇p| range: from far-field creeping flow up to 1e3 × the inlet Darcy gradient estimate.
    let mu0 = b.cement.mu_0_pa_s;
    let g_hi = 1e3 * mu0 * v_in / mat.permeability_m2;
    let g_lo = 1e-9 * g_hi;
    let laws: Vec<&crate::physics::flux_closure::FluidLaw> = match &b.problem.physics.phases {
        Phases::Single { fluid } => vec![fluid],
        Phases::Two { cement, marrow, .. } => vec![cement, marrow],
    };
    for law in laws {
        if !law.is_newtonian() {
            law.check_single_valued(mat.porosity, 1.0, mat.permeability_m2, (g_lo, g_hi))?;
        }
    }
    Ok(())
}
