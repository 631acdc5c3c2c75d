//! `vertebrox run`: run a scenario and write its results.

// The flag docs are clap help text, where placeholders are written in angle brackets
// (`<scenario name>`); rustdoc would read those as HTML tags.
#![allow(rustdoc::invalid_html_tags)]

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use vertebrox::error::{Error, Result};
use vertebrox::scenario::{builtin, load};
use vertebrox::simulation::outputs::Summary;
use vertebrox::simulation::{self, Progress, RunOptions};

/// Run a scenario: a built-in name (see `vertebrox scenarios`) or a TOML file.
///
/// Writes DIR/summary.json, DIR/history.csv (one row per accepted step) and DIR/fields.pvd
/// (VTU snapshots: displacement, pressure, cement saturation, viscosities, Darcy velocities).
/// Results are always in SI units. The folder is replaced only when the run has finished:
/// until then the run writes into PARENT/.NAME.partial-PID next to DIR, which also holds a
/// checkpoint every output.checkpoint_interval_s of simulated time (default 0.5 s).
/// An interrupted run (killed, power loss) is continued with --resume DIR and gives the same
/// results as an uninterrupted one. A run that fails (bad input: exit code 2; solver failure:
/// exit code 1) leaves no folder behind.
///
/// Examples:
///   vertebrox run
///   vertebrox run foam-benchmark-cannella --set mechanics=rigid
///   vertebrox run my-case.toml --out results/my-case --set injection.rate_m3_per_s=1e-7
///   vertebrox run --resume results/my-case
///   vertebrox run --threads 1
///
/// Threads: the assembly runs in parallel over cells on --threads N threads (default: the
/// RAYON_NUM_THREADS environment variable if set, else all logical CPUs); the results are
/// bitwise the same for any number of threads.
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Built-in scenario name or path to a scenario TOML file.
    /// [default: foam-benchmark]
    pub scenario: Option<String>,
    /// Output folder [default: results/<scenario name>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a scenario key (dotted for tables), e.g. --set mechanics=rigid,
    /// --set mesh.level=1, --set cement.upscaling.model=cannella. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Continue the interrupted run whose output folder is DIR from its last checkpoint
    /// (the scenario and overrides are the ones saved with it).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scenario", "set", "out"])]
    pub resume: Option<PathBuf>,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
    /// Threads for the parallel assembly (results do not depend on it)
    /// [default: RAYON_NUM_THREADS, else all logical CPUs].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Build rayon's global pool: `threads` if given, else rayon's own default (RAYON_NUM_THREADS,
/// else the number of logical CPUs), with a main thread's stack (8 MiB), since the commands
/// run on one of its workers. `Some(0)` is bad input; a pool that cannot be built (threads
/// that cannot be spawned, or a global pool built before) is a named error.
pub fn build_global_pool(threads: Option<usize>) -> Result<()> {
    if threads == Some(0) {
        return Err(Error::InvalidParameter {
            name: "--threads".into(),
            value: "0".into(),
            expected: "a positive number of threads".into(),
        });
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .stack_size(8 << 20)
        .thread_name(|i| format!("vertebrox-{i}"))
        .build_global()
        .map_err(|e| Error::numerical("thread pool", format!("could not be started: {e}")))
}

/// [`build_global_pool`] for library use of [`run`]: the command line has built the pool
/// already, and a second build keeps the first size, which is harmless because the results do
/// not depend on it. `Some(0)` is still bad input.
pub fn configure_threads(threads: Option<usize>) -> Result<()> {
    match build_global_pool(threads) {
        Err(e @ Error::InvalidParameter { .. }) => Err(e),
        _ => Ok(()),
    }
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    configure_threads(args.threads)?;
    let progress = if args.quiet {
        Progress::Quiet
    } else if std::io::stderr().is_terminal() {
        Progress::Bar
    } else {
        Progress::Lines
    };
    if let Some(dir) = &args.resume {
        logln!("vertebrox run: resuming {}", dir.display());
        let summary = simulation::resume(dir, progress)?;
        print_summary(&summary, dir);
        return Ok(());
    }
    let name = args.scenario.as_deref().unwrap_or(builtin::DEFAULT);
    let loaded = load::load(name, &args.set)?;
    let sc = &loaded.scenario;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    logln!(
        "vertebrox run: {} ({}), mechanics {:?}, phases {:?}, mesh {:?}, output {}",
        sc.name,
        loaded.origin,
        sc.mechanics,
        sc.phases,
        sc.mesh,
        out_dir.display()
    );
    if let Ok(stale) = simulation::checkpoint::find(&out_dir) {
        logln!(
            "note: {} holds a checkpoint of an interrupted run of {}; this run starts afresh (continue the old one with --resume {})",
            stale.display(),
            out_dir.display(),
            out_dir.display()
        );
    }
    let base = loaded
        .path
        .as_ref()
        .and_then(|p| p.parent().map(|d| d.to_path_buf()));
    let summary = simulation::run(
        sc,
        base.as_deref(),
        &RunOptions {
            out_dir: out_dir.clone(),
            progress,
        },
    )
    .map_err(|e| load::in_file(e, &loaded.origin))?;
    print_summary(&summary, &out_dir);
    Ok(())
}

fn print_summary(summary: &Summary, out_dir: &Path) {
    outln!(
        "status {}: {} cells, {} dofs, {} steps ({} rejected), {} Newton iterations, {:.2} s wall",
        summary.status,
        summary.cells,
        summary.dofs,
        summary.time_steps,
        summary.rejected_steps,
        summary.newton_iterations,
        summary.wall_seconds
    );
    outln!(
        "t_end {:.3} s: injection force {:.4} N (max {:.4} N) = plunger {:.4e} m² × (p_inlet {:.5e} Pa + device {:.5e} Pa)",
        summary.t_end_s,
        summary.final_injection_force_n,
        summary.max_injection_force_n,
        summary.plunger_area_m2,
        summary.final_inlet_pressure_pa,
        summary.device_pressure_pa
    );
    outln!(
        "cement: injected {:.6e} m³, in domain {:.6e} m³, outflow {:.3e} m³, balance error {:.2e}; max |u| {:.3e} m; s in [{:.3e}, {:.6}]",
        summary.injected_volume_m3,
        summary.cement_volume_in_domain_m3,
        summary.cement_outflow_m3,
        summary.volume_balance_rel_error,
        summary.max_displacement_m,
        summary.min_saturation,
        summary.max_saturation
    );
    outln!("results in {}", out_dir.display());
}
