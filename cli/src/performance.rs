//! `vertebrox performance`: measure the performance report side by side on this machine.

use std::path::PathBuf;
use vertebrox::error::{Error, Result};
use vertebrox_studies::performance::{markdown, run, PerformanceOptions};

/// Measure the performance report: work against error, scaling, physics options.
///
/// Everything side by side in one run on this machine: Buckley–Leverett work against error
/// (vertebrox on a 1D grid and FiPy, one thread each, at the same cell counts and steps, with
/// vertebrox's hexahedral column alongside), vertebrox's column at 1600 cells over Courant
/// numbers 0.125–4 (FiPy too at the one that reaches the error, L1 ≤ 1.4e-3) and at
/// 100–1600 cells at one time step (cost against N), each with and without the transport
/// sweep's first guess; Q1 elasticity and Darcy against NGSolve (vertebrox's PCG against
/// Jacobi-CG and sparse Cholesky, at equal error); the two-phase manufactured case's run
/// time against error; cylinder scaling (at every level: assembly on 1 and 2 threads, peak
/// RSS, assembly bytes per second against the measured memory bandwidth; the first Newton
/// step's time per iteration up to 400 000 unknowns; the monolithic LU's factorization and
/// solve up to 50 000; a labelled extrapolation of where direct LU reaches 24 GiB); and each
/// physics option of the default scenario (per assembly and per shortened run).
///
/// Writes DIR/performance.json, DIR/scaling.csv, DIR/variants.csv,
/// DIR/ngsolve-work-precision.csv, DIR/work-precision-points.csv, DIR/work-precision.png
/// (+ .csv, the plotted data) and DIR/performance.md. FiPy and NGSolve run from
/// target/python-reference (the pinned environment the cross-check tests create); without it
/// the report says so in place of their columns.
/// The full report takes about 6.5 min on 2 cores (382 s on the fast machine of 2026-12-24,
/// 148 s of it FiPy's column at the error), up to about 17 min in the slower phases
/// of earlier sessions; --quick about 1–2 min.
///
/// Examples:
///   vertebrox performance --quick --out results/performance-quick
///   vertebrox performance --readme README.md
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Small sizes only (levels 0–1, 100 and 200 cells, runs of 1.2e-8 m³).
    #[arg(long)]
    pub quick: bool,
    /// Output folder [default: results/performance, or results/performance-quick].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also replace the generated section of FILE (between the performance markers) with
    /// DIR/performance.md and link the figure relative to FILE's folder.
    #[arg(long, value_name = "FILE")]
    pub readme: Option<PathBuf>,
}

/// Run the subcommand.
pub fn run_cli(args: &Args) -> Result<()> {
    let out_dir = super::report_dir(
        args.out.as_deref(),
        args.quick,
        "results/performance",
        "results/performance-quick",
    );
    let report = run(
        &PerformanceOptions {
            out_dir: out_dir.clone(),
            quick: args.quick,
        },
        &mut |line| logln!("vertebrox performance: {line}"),
    )?;
    if let Some(file) = &args.readme {
        let io = |e: std::io::Error| Error::Io {
            path: file.clone(),
            source: e,
        };
        let text = std::fs::read_to_string(file).map_err(io)?;
        let base = file.parent().unwrap_or(std::path::Path::new("."));
        let png = out_dir.join("work-precision.png");
        let rel = png.strip_prefix(base).unwrap_or(&png);
        let section = format!(
            "{}\n![work against error]({})\n",
            markdown::render(&report),
            rel.display()
        );
        let new = markdown::splice(&text, &section, &file.display().to_string())?;
        vertebrox::io::write_atomic(file, new.as_bytes())?;
    }
    logln!(
        "vertebrox performance: report in {} ({:.0} s)",
        out_dir.join("performance.md").display(),
        report.report_wall_s
    );
    Ok(())
}
