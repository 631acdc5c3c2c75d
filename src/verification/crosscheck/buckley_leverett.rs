//! WIP
use super::ReferenceRun;
use crate::error::{Error, Result};
use crate::verification::CaseReport;
use std::path::Path;
pub const CASE: &str = "crosscheck-buckley_leverett";
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "x",
        inputs: vec![],
        output: "x",
    }
}
pub fn write_inputs(_dir: &Path) -> Result<()> {
    Ok(())
}
pub fn run(_dir: &Path, _q: bool) -> Result<CaseReport> {
    Err(Error::numerical("wip", "wip"))
}
