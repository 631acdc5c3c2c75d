//! `vertebrox stress`: run the numerical stress matrix and write its report.

use std::path::PathBuf;
use vertebrox::error::{Error, Result};
use vertebrox_studies::stress::{self, Outcome};

/// Run the numerical stress matrix (extreme rheologies, meshes, steps) and report it.
///
/// The matrix: viscosity ratio resident/cement 1e-7 … 1e3, λ_bc 0.1 … 10, flow rate
/// 0.01 … 2 ml/s, permeability 1e-12 … 1e-7 m², porosity 0.3 … 0.98, distorted and elongated
/// meshes, a time step as long as the injection, shear-thinning cement, elastic skeleton, and
/// combinations of extremes (full matrix).
///
/// A run passes when it completes with saturations in [0, 1] (± 1e-8), a relative volume
/// balance ≤ 1e-10 and only finite numbers in its outputs; it may instead stop with a
/// diagnostic naming the step, the time and what failed (and leave no folder). Anything else
/// (panic, NaN, violated bound) is a failure: exit code 1.
///
/// Writes DIR/stress.json (every run: parameters, outcome, steps, wall time), DIR/stress.md
/// (the pass table) and DIR/runs/NAME/ (summary.json, history.csv of each completed run).
///
/// Examples:
///   vertebrox stress --quick
///   vertebrox stress --out results/stress-full
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Only the extremes of each parameter (about 20 runs, seconds in release).
    #[arg(long)]
    pub quick: bool,
    /// Output folder [default: results/stress].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No per-run log lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join("stress"));
    let report = stress::run_matrix(args.quick, &out, !args.quiet)?;
    out!("{}", stress::markdown_table(&report));
    outln!("report in {}", out.join("stress.json").display());
    if report.failed > 0 {
        let names: Vec<&str> = report
            .runs
            .iter()
            .filter(|r| r.outcome == Outcome::Fail)
            .map(|r| r.name.as_str())
            .collect();
        return Err(Error::numerical(
            "stress matrix",
            format!(
                "{} of {} runs failed: {}",
                report.failed,
                report.runs.len(),
                names.join(", ")
            ),
        ));
    }
    Ok(())
}
