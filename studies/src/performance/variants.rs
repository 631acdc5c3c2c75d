//! Skip what the scene does not need: the default scenario (`foam-benchmark`) with one physics
//! option changed at a time — rigid vs coupled, single- vs two-phase, Newtonian vs Carreau,
//! tabulated vs direct average-viscosity closure — timed per assembly and per (shortened) run.

use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::error::Result;
use vertebrox::scenario::{build::build, load::load};
use vertebrox::simulation::{self, Progress, RunOptions};
use vertebrox::solver::newton::NonlinearSystem;

/// The variants: label and the `--set` overrides of the default scenario.
pub fn variants() -> Vec<(&'static str, Vec<&'static str>)> {
    vec![
        ("default (coupled, two-phase, Carreau, tabulated)", vec![]),
        ("rigid", vec!["mechanics=rigid"]),
        ("single-phase", vec!["phases=single-phase"]),
        ("Newtonian cement (n = 1)", vec!["cement.n=1.0"]),
        (
            "direct average-viscosity closure",
            vec![
                "cement.upscaling={ model = \"average-viscosity\", r_char_m = 0.32e-3, variant = \"a\", tabulated = false }",
            ],
        ),
        (
            "rigid, single-phase, Newtonian",
            vec!["mechanics=rigid", "phases=single-phase", "cement.n=1.0"],
        ),
    ]
}

/// One variant's measurements.
#[derive(Debug, Clone, Serialize)]
pub struct VariantRow {
    /// What differs from the default scenario.
    pub label: String,
    /// The `--set` overrides.
    pub overrides: Vec<String>,
    /// Unknowns.
    pub dofs: usize,
    /// Residual + Jacobian assembly at a non-trivial state, best of 5, current pool \[s\].
    pub assembly_s: f64,
    /// Residual-only assembly, best of 5 \[s\].
    pub residual_s: f64,
    /// Injected volume of the shortened run \[m³\] (`injection.volume_m3`).
    pub run_volume_m3: f64,
    /// Wall time of the shortened run \[s\].
    pub run_wall_s: f64,
    /// Accepted steps, rejected steps, Newton iterations of the run.
    pub run_steps: usize,
    /// Rejected steps.
    pub run_rejected_steps: usize,
    /// Newton iterations.
    pub run_newton_iterations: u64,
    /// Run status (`ok` or the failure).
    pub run_status: String,
}

/// Measure every variant; runs inject `volume_m3` (the default scenario injects 2e-6 m³) and
/// write into `work_dir` (removed afterwards).
pub fn measure(volume_m3: f64, work_dir: &Path) -> Result<Vec<VariantRow>> {
    let mut rows = Vec::new();
    for (k, (label, sets)) in variants().into_iter().enumerate() {
        let overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let sc = load("foam-benchmark", &overrides)?.scenario;
        let b = build(&sc, None)?;
        let mut sys = TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default())?;
        sys.x_old = sys.initial_state();
        sys.dt_s = 0.01;
        sys.time_s = 0.01;
        let x = vertebrox::assembly::sample_state::benchmark_state(&sys);
        let mut r = vec![0.0; sys.len()];
        let mut jac = sys.jacobian_pattern();
        let (mut assembly_s, mut residual_s) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            let t0 = Instant::now();
            sys.evaluate(&x, &mut r, Some(&mut jac))?;
            assembly_s = assembly_s.min(t0.elapsed().as_secs_f64());
            let t0 = Instant::now();
            sys.evaluate(&x, &mut r, None)?;
            residual_s = residual_s.min(t0.elapsed().as_secs_f64());
        }
        let dofs = sys.len();
        drop(sys);
        let mut run_overrides = overrides.clone();
        run_overrides.push(format!("injection.volume_m3={volume_m3:e}"));
        run_overrides.push("output.fields=false".into());
        let sc = load("foam-benchmark", &run_overrides)?.scenario;
        let out_dir = work_dir.join(format!("variant-{k}"));
        let t0 = Instant::now();
        let summary = simulation::run(
            &sc,
            None,
            &RunOptions {
                out_dir: out_dir.clone(),
                progress: Progress::Quiet,
            },
        );
        let wall = t0.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&out_dir);
        let (steps, rejected, newton, status) = match summary {
            Ok(s) => (
                s.time_steps,
                s.rejected_steps,
                s.newton_iterations,
                s.status,
            ),
            Err(e) => (0, 0, 0, format!("failed: {e}")),
        };
        rows.push(VariantRow {
            label: label.to_string(),
            overrides,
            dofs,
            assembly_s,
            residual_s,
            run_volume_m3: volume_m3,
            run_wall_s: wall,
            run_steps: steps,
            run_rejected_steps: rejected,
            run_newton_iterations: newton,
            run_status: status,
        });
    }
    Ok(rows)
}
