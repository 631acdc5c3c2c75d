//! `vertebrox verify`: run verification cases and write their JSON reports.

// The doc comment of `Args` is clap help text, where placeholders are written in angle
// brackets (`<case>`); rustdoc would read those as HTML tags.
#![allow(rustdoc::invalid_html_tags)]

use std::path::PathBuf;
use vertebrox::error::{Error, Result};
use vertebrox::verification;

/// Run verification cases (manufactured solutions, Buckley–Leverett, Terzaghi, cross-checks).
///
/// Each case runs the real solver against a known answer (an exact or manufactured solution,
/// or a committed reference run of FiPy or NGSolve) at one or more levels, checks its gates
/// (observed convergence orders, error bounds, balances) and writes DIR/<case>.json and its
/// convergence table DIR/<case>.csv (the Buckley–Leverett cases also their saturation
/// profiles, DIR/*-profile.csv), then regenerates DIR/README.md from all tables there. One
/// line per case on standard output says pass or FAIL with its observed orders, followed by
/// one indented line per failed gate. `all` runs every case in turn.
///
/// The exit code is non-zero if any case fails its gate.
///
/// Examples:
///   vertebrox verify all --quick
///   vertebrox verify buckley-leverett --out results/verify
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Case name, or `all`: mms-elasticity, mms-biot, mms-two-phase, time-convergence,
    /// terzaghi, buckley-leverett, buckley-leverett-carreau, equal-order, and the cross-checks
    /// crosscheck-ngsolve-elasticity, crosscheck-ngsolve-darcy, crosscheck-ngsolve-biot,
    /// crosscheck-fipy-buckley-leverett, crosscheck-fipy-darcy.
    pub case: String,
    /// Coarse levels only (what the test suite runs).
    #[arg(long)]
    pub quick: bool,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "results/verify")]
    pub out: PathBuf,
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    let cases: Vec<&str> = if args.case == "all" {
        verification::CASES
            .iter()
            .chain(verification::crosscheck::CASES)
            .copied()
            .collect()
    } else {
        vec![args.case.as_str()]
    };
    let mut failed = Vec::new();
    for case in cases {
        let report = verification::run_case(case, args.quick, &args.out)?;
        report.write(&args.out)?;
        let orders: Vec<String> = report
            .observed_order
            .iter()
            .map(|(k, v)| {
                format!(
                    "{k} {v:.3} (required {})",
                    report
                        .required_order
                        .get(k)
                        .map(|r| format!("{r}"))
                        .unwrap_or("-".into())
                )
            })
            .collect();
        outln!(
            "{:40} {}  {}",
            case,
            if report.pass { "pass" } else { "FAIL" },
            orders.join(", ")
        );
        for f in &report.failures {
            outln!("    {f}");
        }
        if !report.pass {
            failed.push(case.to_string());
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::numerical(
            "verification",
            format!("cases failed their gates: {}", failed.join(", ")),
        ))
    }
}
