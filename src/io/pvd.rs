//! ParaView collection (`.pvd`) of a time series of VTU files.

use super::atomic::write_atomic;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Time-series index: each [`PvdWriter::add`] appends `(time, file)` and rewrites the `.pvd`
/// atomically, so the collection on disk is always complete and readable.
#[derive(Debug, Clone)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// Collection to be written at `path` (nothing is written before the first `add`).
    pub fn new(path: &Path) -> Self {
        PvdWriter {
            path: path.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// Append the VTU file `vtu_file_name` (relative to the `.pvd`'s directory) at `time_s` \[s\]
    /// and rewrite the collection. Errors: non-finite or decreasing time, or a bad name.
    pub fn add(&mut self, time_s: f64, vtu_file_name: &str) -> Result<()> {
        if !time_s.is_finite() {
            return Err(Error::invalid("time_s", time_s, "a finite time in seconds"));
        }
        if let Some(&(last, _)) = self.entries.last() {
            if time_s < last {
                return Err(Error::invalid(
                    "time_s",
                    time_s,
                    format!("a time ≥ the previous one ({last} s)"),
                ));
            }
        }
        if vtu_file_name.is_empty() || vtu_file_name.contains(['"', '<', '>', '&']) {
            return Err(Error::invalid(
                "vtu_file_name",
                vtu_file_name,
                "a non-empty file name without quotes, <, > or &",
            ));
        }
        self.entries.push((time_s, vtu_file_name.to_string()));
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }

    /// Entries written so far `(time_s, file)`.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
}
