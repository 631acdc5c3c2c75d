use super::CaseReport;
use crate::error::{Error, Result};
use std::path::Path;
pub fn newtonian(_q: bool, _d: &Path) -> Result<CaseReport> { Err(Error::numerical("x","todo")) }
pub fn carreau(_q: bool, _d: &Path) -> Result<CaseReport> { Err(Error::numerical("x","todo")) }
