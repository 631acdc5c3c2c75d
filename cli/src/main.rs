//! The `vertebrox` command line: one file per subcommand, each with an `Args` struct (clap) and
//! a `run` function. Errors print one line to stderr and map to the exit codes of
//! [`vertebrox::error::Error::exit_code`] (2 for bad input, like clap's own usage errors).

#[macro_use]
extern crate vertebrox;

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub mod fit_rheology;
pub mod mesh;
pub mod paper;
pub mod performance;
pub mod rheology;
pub mod run;
pub mod scenarios;
pub mod stress;
pub mod tube_flow;
pub mod verify;

/// vertebrox: Theory-of-Porous-Media simulation of bone-cement injection (vertebroplasty).
///
/// SI units throughout (m, s, Pa, Pa s, m², m³/s) unless a flag says otherwise.
#[derive(Debug, Parser)]
#[command(name = "vertebrox", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

// The subcommands. Those with a long help take it, and their one-line summary (the first
// paragraph), from the doc comment of their `Args`; a doc comment on a variant would replace
// both (and one on the enum would be read as help text too).
#[derive(Debug, Subcommand)]
enum Command {
    /// Effective (Darcy-scale) viscosity of a Carreau fluid against seepage velocity, as CSV.
    Rheology(rheology::Args),
    /// Pressure drop of a Carreau fluid pushed through a straight circular tube (cannula).
    TubeFlow(tube_flow::Args),
    /// Fit the Carreau time constant λ_rh and index n_rh to two measured tube-flow points.
    FitRheology(fit_rheology::Args),
    /// Generate a hexahedral mesh (lab-benchmark cylinder or structured box), report or write it.
    Mesh(mesh::Args),
    Run(run::Args),
    /// List the built-in scenarios, or print one as TOML.
    Scenarios(scenarios::Args),
    Stress(stress::Args),
    Verify(verify::Args),
    Paper(paper::Args),
    Performance(performance::Args),
}

/// The output folder of a report command: `--out` when given, else `quick_default` with
/// `--quick` and `default` without.
fn report_dir(out: Option<&Path>, quick: bool, default: &str, quick_default: &str) -> PathBuf {
    out.map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(if quick { quick_default } else { default }))
}

/// Parse the command line, run the subcommand, and turn any error into a message and exit code.
fn main() -> ExitCode {
    let cli = Cli::parse();
    // The command runs on a worker of rayon's global pool, not beside it. From outside, every
    // parallel loop (assembly, scatter) hands its work to both workers and the calling thread
    // waits; afterwards both workers spin for work (sched_yield) while the caller goes on with
    // serial work (the linear solves): three runnable threads on two cores. Inside the pool
    // the caller is one of the two workers and takes part in each loop; one worker is left
    // to spin, on the other core: two runnable threads on two cores, which saves 5–15 % of
    // the run time of the built-in scenes, with bitwise the same results.
    let threads = match &cli.command {
        Command::Run(a) => a.threads,
        _ => None,
    };
    if let Err(e) = run::build_global_pool(threads) {
        logln!("error: {e}");
        return ExitCode::from(e.exit_code());
    }
    let result = rayon::scope(|_| dispatch(&cli));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            logln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn dispatch(cli: &Cli) -> vertebrox::error::Result<()> {
    match &cli.command {
        Command::Rheology(a) => rheology::run(a),
        Command::TubeFlow(a) => tube_flow::run(a),
        Command::FitRheology(a) => fit_rheology::run(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Run(a) => run::run(a),
        Command::Scenarios(a) => scenarios::run(a),
        Command::Stress(a) => stress::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Paper(a) => paper::run(a),
        Command::Performance(a) => performance::run_cli(a),
    }
}
