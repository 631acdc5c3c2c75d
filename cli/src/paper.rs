//! `vertebrox paper`: reproduce the source paper's runs, figures and findings.

use std::path::PathBuf;
use vertebrox::error::Result;
use vertebrox_studies::paper::{run_paper, PaperOptions};

/// Reproduce the source paper: benchmark, marrow and parameter studies, figures, report.
///
/// Runs the lab benchmark (0.1 and 0.4 ml/s, every upscaling model), the rheology fit, the
/// bone-with-marrow study and the parameter sweeps.
///
/// Writes `OUT/runs/<id>/` (one scenario run each), OUT/figures/*.png and *.csv,
/// OUT/findings.json, OUT/REPORT.md and OUT/paper.md. Finished runs are reused when their
/// recorded overrides match, so an interrupted reproduction resumes.
///
/// Examples:
///   vertebrox paper --quick
///   vertebrox paper --out paper
///   vertebrox paper --analyse-only
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Coarse 1D-column runs (seconds each) instead of the benchmark cylinder.
    #[arg(long)]
    pub quick: bool,
    /// Output folder [default: paper, or results/paper-quick with --quick].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Rerun every run even if a matching finished one is present.
    #[arg(long)]
    pub rerun: bool,
    /// Do not run anything: analyse the runs present, skip the missing ones.
    #[arg(long)]
    pub analyse_only: bool,
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    let out_dir = super::report_dir(
        args.out.as_deref(),
        args.quick,
        "paper",
        "results/paper-quick",
    );
    let outcome = run_paper(&PaperOptions {
        out_dir,
        quick: args.quick,
        reuse: !args.rerun,
        analyse_only: args.analyse_only,
        verbose: true,
    })?;
    for s in &outcome.findings.statements {
        logln!("{:?}: {}", s.verdict, s.finding);
    }
    logln!(
        "vertebrox paper: {} runs, report in {}",
        outcome.runs.len(),
        outcome.out_dir.join("REPORT.md").display()
    );
    Ok(())
}
