//! Verification cases: each runs the real solver on a problem with a known answer and reports
//! errors per refinement level, observed orders and whether the case passes its gate.
//!
//! Every case writes `DIR/<case>.json` with the contract
//! `{"case", "pass", "levels": [{"h", "dt", "dofs", "errors": {…}, "wall_seconds"}],
//!   "observed_order": {…}, "required_order": {…}}` plus case-specific fields, and the
//! convergence table `DIR/<case>.csv` ([`record`]); `DIR/README.md` is regenerated from the
//! tables present in DIR after every case.
//!
//! | file | defines |
//! |---|---|
//! | `report` | [`CaseReport`], [`LevelReport`], `observed_order` |
//! | `norms` | FE L2/H1 displacement errors, lumped discrete L2 |
//! | `driver` | fixed-step runs, steady solves, cached manufactured sources, volume balance |
//! | `mms` | `mms-elasticity`, `mms-biot`, `mms-two-phase` |
//! | `mms_anatomy` | truncation error and split of a manufactured pressure error |
//! | `time_convergence` | `time-convergence` (implicit Euler order, combined refinement) |
//! | `buckley_leverett` | `buckley-leverett`, `buckley-leverett-carreau` |
//! | `terzaghi` | `terzaghi` |
//! | `equal_order` | `equal-order` (Q1/Q1 pressure oscillations at small K·Δt) |
//! | `record` | convergence CSV tables and their README |

pub mod buckley_leverett;
pub mod crosscheck;
pub mod driver;
pub mod equal_order;
pub mod mms;
pub mod mms_anatomy;
pub mod norms;
pub mod record;
pub mod report;
pub mod terzaghi;
pub mod time_convergence;

pub use report::{CaseReport, LevelReport};

use crate::error::{Error, Result};
use std::path::Path;

/// Names of all cases, in the order `verify all` runs them.
pub const CASES: &[&str] = &[
    "mms-elasticity",
    "mms-biot",
    "mms-two-phase",
    "time-convergence",
    "terzaghi",
    "buckley-leverett",
    "buckley-leverett-carreau",
    "equal-order",
];

/// Run one case and write its files into `out_dir`: `<case>.json`, `<case>.csv` (and the
/// case's profile files), then regenerate `out_dir/README.md` from all tables there.
pub fn run_case(name: &str, quick: bool, out_dir: &Path) -> Result<CaseReport> {
    if let Some(r) = crosscheck::run_case(name, quick, out_dir) {
        return r;
    }
    let report = match name {
        "mms-elasticity" => mms::elasticity(quick)?,
        "mms-biot" => mms::biot(quick)?,
        "mms-two-phase" => mms::two_phase(quick)?,
        "time-convergence" => time_convergence::run(quick)?,
        "terzaghi" => terzaghi::run(quick)?,
        "buckley-leverett" => buckley_leverett::newtonian(quick, out_dir)?,
        "buckley-leverett-carreau" => buckley_leverett::carreau(quick, out_dir)?,
        "equal-order" => equal_order::run(quick)?,
        _ => {
            let mut all: Vec<&str> = CASES.to_vec();
            all.extend_from_slice(crosscheck::CASES);
            return Err(Error::invalid(
                "CASE",
                name,
                format!("one of: all, {}", all.join(", ")),
            ));
        }
    };
    // The JSON first (the caller writes it again), so the README sees this case's gate.
    report.write(out_dir)?;
    record::write_table(&report, out_dir)?;
    record::write_readme(out_dir, quick)?;
    Ok(report)
}
