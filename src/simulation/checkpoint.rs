//! Checkpoints of a run in progress, so that an interrupted run can be continued with
//! `vertebrox run --resume DIR` and reach the same result as an uninterrupted one.
//!
//! Where: a run writes into its staging folder `PARENT/.NAME.partial-PID` (see
//! [`super::outputs::OutputFolder`]); checkpoints live in its subfolder `checkpoint/`:
//! - `scenario.toml`: the resolved scenario (after `--set` overrides) and the folder relative
//!   mesh paths refer to, so that `--resume` needs nothing but DIR;
//! - `state-K.bin`: the state vector x at the K-th checkpoint (little-endian f64, preceded by
//!   its length as u64);
//! - `checkpoint.toml`: time, next step length, step counters, the recorder's accumulated
//!   observables and history rows, and the name of the state file. It is written last and
//!   atomically (temporary file + rename), so it always describes a complete checkpoint; the
//!   previous state file is removed only afterwards.
//!
//! Floats are stored in TOML, whose writer prints the shortest decimal that parses back to
//! the same f64 and whose reader parses correctly rounded, so a checkpoint restores every
//! number bit for bit (tested in `tests/robust_checkpoint.rs`).
//!
//! The run is integrated in segments between checkpoint times both when it is uninterrupted
//! and when it is resumed, so both take the same steps and give identical numbers.

use super::observables::ObserverState;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomic;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the checkpoint subfolder of a staging folder.
pub const CHECKPOINT_DIR: &str = "checkpoint";

/// Format version written into every checkpoint.
pub const CHECKPOINT_VERSION: u32 = 1;

/// The scenario a checkpointed run was started with (`checkpoint/scenario.toml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedScenario {
    /// Folder relative paths of the scenario refer to (absolute), if any.
    pub base_dir: Option<PathBuf>,
    /// The resolved scenario.
    pub scenario: Scenario,
}

/// Everything but the state vector (`checkpoint/checkpoint.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Format version ([`CHECKPOINT_VERSION`]).
    pub version: u32,
    /// Scenario name (a check against the resolved scenario).
    pub scenario: String,
    /// Number of unknowns (a check against the rebuilt system).
    pub dofs: usize,
    /// Index of this checkpoint (1, 2, …); the run continues with segment `index`.
    pub index: usize,
    /// Simulated time of the state \[s\].
    pub t_s: f64,
    /// Step length the next segment starts with \[s\].
    pub dt_next_s: f64,
    /// Accepted steps so far.
    pub steps: usize,
    /// Rejected attempts so far.
    pub rejected_steps: usize,
    /// Newton iterations so far.
    pub newton_iterations: u64,
    /// Rheology-closure evaluations so far.
    pub closure_evaluations: u64,
    /// LU factorizations so far.
    pub lu_factorizations: usize,
    /// Wall time spent so far \[s\] (informative; excluded from result comparisons).
    pub wall_seconds: f64,
    /// Newton's work so far (informative, like the wall time).
    #[serde(default)]
    pub solver_work: super::outputs::SolverWork,
    /// File (in `checkpoint/`) holding x.
    pub state_file: String,
    /// The recorder's state.
    pub observer: ObserverState,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn corrupt(path: &Path, message: impl Into<String>) -> Error {
    Error::Input {
        file: path.to_path_buf(),
        location: "checkpoint".into(),
        message: message.into(),
    }
}

/// Encode a state vector (u64 length, then little-endian f64s).
pub fn encode_state(x: &[f64]) -> Vec<u8> {
    let mut b = Vec::with_capacity(8 * (x.len() + 1));
    b.extend_from_slice(&(x.len() as u64).to_le_bytes());
    for v in x {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b
}

/// Decode a state vector written by [`encode_state`]; `path` names the file in errors.
pub fn decode_state(bytes: &[u8], path: &Path) -> Result<Vec<f64>> {
    if bytes.len() < 8 {
        return Err(corrupt(path, "state file shorter than its header"));
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let expected = n.checked_mul(8).and_then(|b| b.checked_add(8));
    if expected != Some(bytes.len()) {
        return Err(corrupt(
            path,
            format!(
                "state file has {} bytes, expected 8 + 8 × {n} for {n} values",
                bytes.len()
            ),
        ));
    }
    let x: Vec<f64> = bytes[8..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    if x.iter().any(|v| !v.is_finite()) {
        return Err(corrupt(path, "state file holds a non-finite value"));
    }
    Ok(x)
}

/// Write the resolved scenario into `staging/checkpoint/scenario.toml`.
pub fn save_scenario(staging: &Path, saved: &SavedScenario) -> Result<()> {
    let dir = staging.join(CHECKPOINT_DIR);
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let text = toml::to_string(saved)
        .map_err(|e| Error::numerical("checkpoint", format!("scenario to TOML: {e}")))?;
    write_atomic(&dir.join("scenario.toml"), text.as_bytes())
}

/// Write checkpoint `cp` with state `x` into `staging/checkpoint/` (state first, then the
/// description atomically, then the previous state file is removed).
pub fn save(staging: &Path, cp: &Checkpoint, x: &[f64]) -> Result<()> {
    let dir = staging.join(CHECKPOINT_DIR);
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let previous = load_description(staging).ok().map(|c| c.state_file);
    write_atomic(&dir.join(&cp.state_file), &encode_state(x))?;
    let text = toml::to_string(cp)
        .map_err(|e| Error::numerical("checkpoint", format!("checkpoint to TOML: {e}")))?;
    write_atomic(&dir.join("checkpoint.toml"), text.as_bytes())?;
    if let Some(p) = previous.filter(|p| *p != cp.state_file) {
        let _ = std::fs::remove_file(dir.join(p));
    }
    Ok(())
}

fn load_description(staging: &Path) -> Result<Checkpoint> {
    let path = staging.join(CHECKPOINT_DIR).join("checkpoint.toml");
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let cp: Checkpoint =
        toml::from_str(&text).map_err(|e| corrupt(&path, e.message().to_string()))?;
    if cp.version != CHECKPOINT_VERSION {
        return Err(corrupt(
            &path,
            format!(
                "format version {} (expected {CHECKPOINT_VERSION})",
                cp.version
            ),
        ));
    }
    Ok(cp)
}

/// A checkpoint read back: scenario, description and state.
#[derive(Debug, Clone)]
pub struct Restored {
    /// The staging folder it was found in.
    pub staging: PathBuf,
    /// The resolved scenario.
    pub saved: SavedScenario,
    /// The description.
    pub checkpoint: Checkpoint,
    /// The state vector.
    pub x: Vec<f64>,
}

/// Read the checkpoint of the staging folder `staging`.
pub fn load(staging: &Path) -> Result<Restored> {
    let dir = staging.join(CHECKPOINT_DIR);
    let sp = dir.join("scenario.toml");
    let text = std::fs::read_to_string(&sp).map_err(io_err(&sp))?;
    let saved: SavedScenario =
        toml::from_str(&text).map_err(|e| corrupt(&sp, e.message().to_string()))?;
    let checkpoint = load_description(staging)?;
    let xp = dir.join(&checkpoint.state_file);
    let bytes = std::fs::read(&xp).map_err(io_err(&xp))?;
    let x = decode_state(&bytes, &xp)?;
    if x.len() != checkpoint.dofs {
        return Err(corrupt(
            &xp,
            format!("{} values, expected {} unknowns", x.len(), checkpoint.dofs),
        ));
    }
    Ok(Restored {
        staging: staging.to_path_buf(),
        saved,
        checkpoint,
        x,
    })
}

fn pid_alive(pid: u32) -> bool {
    pid != std::process::id() && Path::new(&format!("/proc/{pid}")).exists()
}

/// Find the checkpointed staging folder of the output folder `out_dir`: a folder
/// `.NAME.partial-PID` next to it with a `checkpoint/checkpoint.toml`, whose process is no
/// longer running. With several, the one furthest in simulated time. Errors (exit code 2)
/// say what was looked for.
pub fn find(out_dir: &Path) -> Result<PathBuf> {
    let name = out_dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .ok_or_else(|| Error::invalid("--resume", out_dir.display(), "an output folder path"))?;
    let parent = out_dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let prefix = format!(".{name}.partial-");
    let mut best: Option<(f64, PathBuf)> = None;
    let mut running: Vec<u32> = Vec::new();
    if let Ok(entries) = std::fs::read_dir(parent) {
        for e in entries.flatten() {
            let fname = e.file_name().to_string_lossy().to_string();
            let Some(pid) = fname.strip_prefix(&prefix) else {
                continue;
            };
            let path = e.path();
            if !path.join(CHECKPOINT_DIR).join("checkpoint.toml").exists() {
                continue;
            }
            if let Ok(pid) = pid.parse::<u32>() {
                if pid_alive(pid) {
                    running.push(pid);
                    continue;
                }
            }
            if let Ok(cp) = load_description(&path) {
                if best.as_ref().map_or(true, |(t, _)| cp.t_s > *t) {
                    best = Some((cp.t_s, path));
                }
            }
        }
    }
    if let Some((_, p)) = best {
        return Ok(p);
    }
    let finished = out_dir.join("summary.json").exists();
    let expected = if !running.is_empty() {
        format!(
            "an interrupted run; the run writing {} is still in progress (process {})",
            out_dir.display(),
            running[0]
        )
    } else if finished {
        format!(
            "an interrupted run, but {} holds a finished run (summary.json) and no checkpoint",
            out_dir.display()
        )
    } else {
        format!(
            "an output folder of an interrupted run: a checkpoint {}/{prefix}PID/{CHECKPOINT_DIR}/checkpoint.toml",
            parent.display()
        )
    };
    Err(Error::invalid("--resume", out_dir.display(), expected))
}
