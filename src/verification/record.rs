//! stub
use super::CaseReport;
use crate::error::Result;
use std::path::Path;
pub fn write_table(_r: &CaseReport, _d: &Path) -> Result<()> { Ok(()) }
pub fn write_readme(_d: &Path, _q: bool) -> Result<()> { Ok(()) }
