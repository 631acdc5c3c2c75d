//! The JSON report of a verification case (a contract other tools read).

use crate::error::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One refinement level.
#[derive(Debug, Clone, Serialize)]
pub struct LevelReport {
    /// Mesh size \[m\].
    pub h: f64,
    /// Time step \[s\] (0 for a steady case).
    pub dt: f64,
    /// Number of unknowns.
    pub dofs: usize,
    /// Named errors at this level (e.g. `u_l2`, `p_l2`, `s_l1`).
    pub errors: BTreeMap<String, f64>,
    /// Wall time of the solve \[s\].
    pub wall_seconds: f64,
    /// Additional per-level fields.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

/// A verification case's result.
#[derive(Debug, Clone, Serialize)]
pub struct CaseReport {
    /// Case name.
    pub case: String,
    /// True if every gate holds.
    pub pass: bool,
    /// Levels, coarse to fine.
    pub levels: Vec<LevelReport>,
    /// Observed order per error name (fitted over the levels the gate names).
    pub observed_order: BTreeMap<String, f64>,
    /// Required order per error name (the gate).
    pub required_order: BTreeMap<String, f64>,
    /// Additional case fields (e.g. `front_position_error_m`, `max_rel_difference`).
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
    /// Human-readable reasons for failed gates (empty when passing).
    pub failures: Vec<String>,
}

impl CaseReport {
    /// Write `DIR/<case>.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        let json = serde_json::to_string_pretty(self)
            .map_err(|e| Error::numerical("report", e.to_string()))?;
        crate::io::write_atomic(&dir.join(format!("{}.json", self.case)), json.as_bytes())
    }
}

/// Least-squares slope of log(error) against log(h) over the given (h, error) pairs: the
/// observed order of convergence.
pub fn observed_order(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(h, e)| *h > 0.0 && *e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_of_exact_power_laws() {
        // e = C h^2 exactly ⇒ slope 2.
        let pts: Vec<(f64, f64)> = [0.1, 0.05, 0.025]
            .iter()
            .map(|h| (*h, 3.0 * h * h))
            .collect();
        assert!((observed_order(&pts) - 2.0).abs() < 1e-12);
    }
}
