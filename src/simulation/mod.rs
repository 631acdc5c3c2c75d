//! A scenario run from start to finish. The driver reads like the table of contents of a run:
//!
//! 1. build the scenario: mesh → box geometry → problem (physics, materials, boundary);
//! 2. check that each non-Newtonian fluid's flux closure is single-valued;
//! 3. set up the monolithic system and Newton (sparse LU, symbolic analysis reused);
//! 4. integrate in time with adaptive implicit Euler, recording the injection force, the
//!    volume balance and the fields after every step;
//! 5. write `summary.json`, `history.csv` and `fields.pvd` atomically into the output folder.

pub mod observables;
pub mod outputs;

use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::Result;
use crate::problem::Phases;
use crate::scenario::build::{build, BuiltScenario};
use crate::scenario::Scenario;
use crate::solver::newton::Newton;
use crate::time::adaptive_euler::integrate;
use observables::Observer;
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
    let wall = Instant::now();
    let built = build(scenario, base)?;
    check_closures(&built)?;
    let folder = OutputFolder::create(&options.out_dir)?;
    let mut system = TpmSystem::new(
        &built.mesh,
        &built.geometry,
        &built.problem,
        AssemblyOptions::default(),
    )?;
    let mut newton = Newton::new(&system, scenario.newton);
    let mut x = system.initial_state();
    let mut observer = Observer::new(scenario, &built, &folder, options.progress)?;
    observer.record_initial(&mut system, &x)?;
    let stops = observer.output_times();
    let info = integrate(
        &mut system,
        &mut newton,
        &mut x,
        0.0,
        built.t_end_s,
        &scenario.time,
        &stops,
        |sys, x, step| observer.record_step(sys, x, step),
    )?;
    let summary = observer.finish(&mut system, &x, &info, wall.elapsed().as_secs_f64())?;
    folder.commit()?;
    Ok(summary)
}

/// Each non-Newtonian fluid's flux closure must be single-valued over the velocities the run
/// can reach (math-reference §3.5); fail before the first step if it is not.
fn check_closures(b: &BuiltScenario) -> Result<()> {
    let mat = b.problem.materials[0];
    let inlet_area = b.geometry.tag_area(b.mesh.tag_id("inlet").unwrap_or(0));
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
