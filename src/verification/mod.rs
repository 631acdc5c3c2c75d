//! Verification cases: each runs the real solver on a problem with a known answer and reports
//! errors per refinement level, observed orders and whether the case passes its gate.
//!
//! Every case writes `DIR/<case>.json` with the contract
//! `{"case", "pass", "levels": [{"h", "dt", "dofs", "errors": {…}, "wall_seconds"}],
//!   "observed_order": {…}, "required_order": {…}}` plus case-specific fields.

pub mod crosscheck;
pub mod report;

pub use report::{CaseReport, LevelReport};

use crate::error::{Error, Result};
use std::path::Path;

/// Names of all cases, in the order `verify all` runs them.
pub const CASES: &[&str] = &[];

/// Run one case and write its files into `out_dir`.
pub fn run_case(name: &str, quick: bool, out_dir: &Path) -> Result<CaseReport> {
    let _ = (quick, out_dir);
    Err(Error::invalid(
        "CASE",
        name,
        format!("one of: all, {}", CASES.join(", ")),
    ))
}
