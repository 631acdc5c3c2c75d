//! Result files of a run: `summary.json`, `history.csv`, `fields.pvd` + VTU files.
//!
//! Everything is written into a temporary sibling folder that replaces the output folder only
//! when the run has finished, so an interrupted or failed run never leaves a half-written
//! result folder behind.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The temporary folder a run writes into, and its final name.
#[derive(Debug)]
pub struct OutputFolder {
    /// Final location.
    pub target: PathBuf,
    /// Where files are written during the run.
    pub staging: PathBuf,
    /// Ancestor folders this run created (removed again, if empty, when the run fails).
    created: Vec<PathBuf>,
}

/// Parent folder of `target` (`.` for a bare name) and its file name.
fn split_target(target: &Path) -> (PathBuf, String) {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "results".into());
    let parent = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    (parent.to_path_buf(), name)
}

/// Staging folder name of `target` for process `pid`: `PARENT/.NAME.partial-PID`.
pub fn staging_path(target: &Path, pid: u32) -> PathBuf {
    let (parent, name) = split_target(target);
    parent.join(format!(".{name}.partial-{pid}"))
}

/// Create `dir` and its missing ancestors; return the ones created (outermost first).
fn create_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut cur = Some(dir);
    while let Some(d) = cur {
        if d.as_os_str().is_empty() || d.exists() {
            break;
        }
        missing.push(d.to_path_buf());
        cur = d.parent();
    }
    missing.reverse();
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    Ok(missing)
}

impl OutputFolder {
    /// Create a fresh staging folder next to `target`.
    pub fn create(target: &Path) -> Result<Self> {
        let (parent, _) = split_target(target);
        let created = create_dirs(&parent)?;
        let staging = staging_path(target, std::process::id());
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| Error::Io {
                path: staging.clone(),
                source: e,
            })?;
        }
        std::fs::create_dir_all(&staging).map_err(|e| Error::Io {
            path: staging.clone(),
            source: e,
        })?;
        Ok(OutputFolder {
            target: target.to_path_buf(),
            staging,
            created,
        })
    }

    /// Take over the staging folder `existing` of an interrupted run (renamed to this
    /// process's staging name), to continue writing into it.
    pub fn adopt(target: &Path, existing: &Path) -> Result<Self> {
        let staging = staging_path(target, std::process::id());
        if staging != existing {
            if staging.exists() {
                std::fs::remove_dir_all(&staging).map_err(|e| Error::Io {
                    path: staging.clone(),
                    source: e,
                })?;
            }
            std::fs::rename(existing, &staging).map_err(|e| Error::Io {
                path: existing.to_path_buf(),
                source: e,
            })?;
        }
        Ok(OutputFolder {
            target: target.to_path_buf(),
            staging,
            created: Vec::new(),
        })
    }

    /// Path of `file` inside the staging folder.
    pub fn path(&self, file: &str) -> PathBuf {
        self.staging.join(file)
    }

    /// Replace the target folder with the staging folder (its checkpoint subfolder, if any,
    /// is removed first: a finished run keeps only its results).
    pub fn commit(&self) -> Result<()> {
        let cp = self.staging.join(super::checkpoint::CHECKPOINT_DIR);
        if cp.exists() {
            std::fs::remove_dir_all(&cp).map_err(|e| Error::Io {
                path: cp.clone(),
                source: e,
            })?;
        }
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target).map_err(|e| Error::Io {
                path: self.target.clone(),
                source: e,
            })?;
        }
        std::fs::rename(&self.staging, &self.target).map_err(|e| Error::Io {
            path: self.target.clone(),
            source: e,
        })
    }
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        // A run that failed leaves no staging folder behind.
        if self.staging.exists() {
            let _ = std::fs::remove_dir_all(&self.staging);
            // ... nor the folders created for it (only if still empty).
            for d in self.created.iter().rev() {
                let _ = std::fs::remove_dir(d);
            }
        }
    }
}

/// One accepted step, in SI units (`history.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    pub t_s: f64,
    pub dt_s: f64,
    pub newton_iterations: u32,
    pub inlet_pressure_pa: f64,
    pub device_pressure_pa: f64,
    pub injection_force_n: f64,
    pub injected_volume_m3: f64,
    pub cement_volume_m3: f64,
    pub cement_outflow_m3: f64,
    pub volume_balance_rel_error: f64,
}

/// Header of `history.csv` (the contract other tools read).
pub const HISTORY_HEADER: &str = "t_s,dt_s,newton_iterations,inlet_pressure_pa,device_pressure_pa,injection_force_n,injected_volume_m3,cement_volume_m3,cement_outflow_m3,volume_balance_rel_error";

/// CSV text of the history.
pub fn history_csv(rows: &[HistoryRow]) -> String {
    let mut table = crate::io::CsvTable::new(HISTORY_HEADER.split(','));
    for r in rows {
        let e9 = |v: f64| format!("{v:.9e}");
        table.row([
            e9(r.t_s),
            e9(r.dt_s),
            r.newton_iterations.to_string(),
            e9(r.inlet_pressure_pa),
            e9(r.device_pressure_pa),
            e9(r.injection_force_n),
            e9(r.injected_volume_m3),
            e9(r.cement_volume_m3),
            e9(r.cement_outflow_m3),
            format!("{:.3e}", r.volume_balance_rel_error),
        ]);
    }
    table.finish()
}

/// Where a run's solver work went, summed over every Newton solve (rejected attempts included).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverWork {
    /// Residual and Jacobian evaluations (line-search trials included).
    pub residual_evaluations: u64,
    /// GMRES iterations.
    pub krylov_iterations: u64,
    /// Line-search step halvings.
    pub line_search_backtracks: u64,
    /// Wall time in residual and Jacobian assembly \[s\].
    pub assembly_wall_seconds: f64,
    /// Wall time in linear solves (factorizations, preconditioners, GMRES) \[s\].
    pub linear_solver_wall_seconds: f64,
    /// The part of it in set-ups: factorizations and preconditioner builds \[s\].
    pub linear_setup_wall_seconds: f64,
    /// Linear solves retried with the longer GMRES budget instead of a direct fallback above
    /// `newton.direct_max_unknowns` (`NewtonInfo::extended_krylov_solves`).
    pub extended_krylov_solves: u64,
    /// Sparse LU factorizations of matrices holding flow unknowns (monolithic, flow block,
    /// CPR's exact pressure stage; `NewtonInfo::flow_lu_factorizations`): 0 when every flow
    /// solve was iterative.
    pub flow_lu_factorizations: u64,
}

impl SolverWork {
    /// `self` plus the totals of a Newton solver.
    pub fn plus(&self, n: &crate::solver::newton::NewtonInfo) -> SolverWork {
        SolverWork {
            residual_evaluations: self.residual_evaluations + u64::from(n.evaluations),
            krylov_iterations: self.krylov_iterations + u64::from(n.krylov_iterations),
            line_search_backtracks: self.line_search_backtracks + u64::from(n.backtracks),
            assembly_wall_seconds: self.assembly_wall_seconds + n.assembly_seconds,
            linear_solver_wall_seconds: self.linear_solver_wall_seconds + n.linear_solver_seconds,
            linear_setup_wall_seconds: self.linear_setup_wall_seconds + n.linear_setup_seconds,
            extended_krylov_solves: self.extended_krylov_solves
                + u64::from(n.extended_krylov_solves),
            flow_lu_factorizations: self.flow_lu_factorizations
                + u64::from(n.flow_lu_factorizations),
        }
    }
}

/// `summary.json` of a run (SI units).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub status: String,
    pub units_of_scenario: String,
    pub cells: usize,
    pub vertices: usize,
    pub dofs: usize,
    pub mechanics: String,
    pub phases: String,
    pub cement_model: String,
    pub resident_model: String,
    pub time_steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: u64,
    pub closure_evaluations: u64,
    pub lu_factorizations: usize,
    /// The linear-solver backend: `native` or `petsc` (scenario key `linear.backend`).
    pub linear_backend: String,
    /// GMRES (or PETSc KSP) iterations per Newton iteration.
    pub krylov_iterations_per_newton: f64,
    /// Wall time in linear solves outside their set-ups (Krylov iterations, triangular
    /// solves, scalings): `linear_solver_wall_seconds − linear_setup_wall_seconds` \[s\].
    pub linear_solve_wall_seconds: f64,
    /// The strategy that solved Newton's linear systems (`direct`, `lagged-lu`,
    /// `block-tridiagonal-lu`, `cpr-gmres`, `block-gmres-cpr`, `block-gmres-lagged-lu`, `petsc`).
    pub linear_solver: String,
    /// Residual evaluations, GMRES iterations, backtracks and the wall time in assembly and in
    /// linear solves (flattened into the summary).
    #[serde(flatten)]
    pub solver_work: SolverWork,
    pub wall_seconds: f64,
    /// Threads of the pool the run (its last segment, if resumed) ran on: `--threads`, else
    /// RAYON_NUM_THREADS, else the logical CPUs. The results do not depend on it.
    pub threads: usize,
    pub t_end_s: f64,
    pub injected_volume_m3: f64,
    pub cement_volume_in_domain_m3: f64,
    pub cement_outflow_m3: f64,
    /// Max over steps of |injected − in domain − outflow| / injected.
    pub volume_balance_rel_error: f64,
    pub final_inlet_pressure_pa: f64,
    pub max_inlet_pressure_pa: f64,
    pub device_pressure_pa: f64,
    pub final_injection_force_n: f64,
    pub max_injection_force_n: f64,
    pub max_displacement_m: f64,
    /// Min over vertices and steps of the saturation unknown s = s^M (1 − cement saturation).
    pub min_saturation: f64,
    /// Max over vertices and steps of s = s^M.
    pub max_saturation: f64,
    pub plunger_area_m2: f64,
    pub cannula_inner_radius_m: f64,
    pub cannula_length_m: f64,
}

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::io::atomic::write_atomic(path, bytes)
}
