use super::CaseReport;
use crate::error::{Error, Result};
pub fn run(_q: bool) -> Result<CaseReport> { Err(Error::numerical("x","todo")) }
