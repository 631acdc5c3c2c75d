//! Reproduction of the source paper (model.md §6–7): run the benchmark, marrow and parameter
//! studies through scenario files, read the results back, compare each published finding with
//! ours, draw the figures (PNG + CSV) and write `REPORT.md` and the manuscript `paper.md`
//! from the generated numbers.
//!
//! Layout of the output folder `OUT`: `runs/<id>/` (one scenario run each, with
//! `overrides.txt` recording the scenario and `--set` overrides it was run with),
//! `figures/*.png|csv`, `findings.json`, `REPORT.md`, `paper.md`.

pub mod device_study;
pub mod figure;
pub mod findings;
pub mod manuscript;
pub mod run_data;
pub mod run_set;

use run_data::{read_history, read_pvd, read_snapshot, read_summary, HistoryPoint, Snapshot};
use run_set::RunSpec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vertebrox::error::{Error, Result};
use vertebrox::scenario::build::build;
use vertebrox::scenario::load::load;
use vertebrox::simulation::{self, Progress, RunOptions};

/// How to run the reproduction.
#[derive(Debug, Clone)]
pub struct PaperOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Quick (coarse 1D column) set instead of the full benchmark-cylinder set.
    pub quick: bool,
    /// Reuse a run whose folder holds `summary.json` and an `overrides.txt` equal to its spec.
    pub reuse: bool,
    /// Only analyse runs already present (skip missing ones instead of running them).
    pub analyse_only: bool,
    /// One log line per run on stderr.
    pub verbose: bool,
}

/// A finished run, read back.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Its spec.
    pub spec: RunSpec,
    /// Its folder.
    pub dir: PathBuf,
    /// `history.csv`.
    pub history: Vec<HistoryPoint>,
    /// `summary.json`.
    pub summary: serde_json::Value,
    /// Snapshots (time \[s\], VTU path).
    pub snapshots: Vec<(f64, PathBuf)>,
    /// Control volume of every vertex \[m³\] (lumped mass of the box method).
    pub box_volume_m3: Vec<f64>,
    /// Centroid of the inlet face \[m\].
    pub injection_point_m: [f64; 3],
}

impl RunResult {
    /// A number from `summary.json`.
    pub fn summary_f64(&self, key: &str) -> Result<f64> {
        run_data::summary_f64(&self.summary, key, &self.dir.join("summary.json"))
    }
    /// The last snapshot.
    pub fn last_snapshot(&self) -> Result<Option<Snapshot>> {
        match self.snapshots.last() {
            Some((_, p)) => read_snapshot(p).map(Some),
            None => Ok(None),
        }
    }
    /// Force at the last step \[N\].
    pub fn end_force_n(&self) -> f64 {
        self.history
            .last()
            .map_or(f64::NAN, |h| h.injection_force_n)
    }
}

/// Everything the reproduction produced.
#[derive(Debug, Clone)]
pub struct PaperOutcome {
    /// Runs by id.
    pub runs: BTreeMap<String, RunResult>,
    /// Findings and the numbers behind them.
    pub findings: findings::Findings,
    /// Output folder.
    pub out_dir: PathBuf,
}

fn spec_text(spec: &RunSpec) -> String {
    let mut s = spec.scenario.clone();
    s.push('\n');
    for o in &spec.overrides {
        s.push_str(o);
        s.push('\n');
    }
    s
}

fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Run `spec` into `dir` unless a matching finished run is there (with `reuse`); read it back.
/// Returns None when `analyse_only` and the run is absent.
pub fn run_one(spec: &RunSpec, dir: &Path, options: &PaperOptions) -> Result<Option<RunResult>> {
    let loaded = load(&spec.scenario, &spec.overrides)?;
    let marker = dir.join("overrides.txt");
    let done = dir.join("summary.json").exists()
        && std::fs::read_to_string(&marker).is_ok_and(|t| t == spec_text(spec));
    if !(done && options.reuse) {
        if options.analyse_only {
            return Ok(None);
        }
        let wall = std::time::Instant::now();
        simulation::run(
            &loaded.scenario,
            loaded.path.as_deref().and_then(Path::parent),
            &RunOptions {
                out_dir: dir.to_path_buf(),
                progress: Progress::Quiet,
            },
        )?;
        std::fs::write(&marker, spec_text(spec)).map_err(|e| io_err(&marker, e))?;
        if options.verbose {
            logln!(
                "vertebrox paper: {} done in {:.1} s",
                spec.id,
                wall.elapsed().as_secs_f64()
            );
        }
    } else if options.verbose {
        logln!("vertebrox paper: {} reused", spec.id);
    }
    let built = build(
        &loaded.scenario,
        loaded.path.as_deref().and_then(Path::parent),
    )?;
    let tag = built.mesh.tag_id(&loaded.scenario.injection.tag)?;
    let mut sum = [0.0; 3];
    let mut count = 0.0_f64;
    for f in built.mesh.boundary_faces.iter().filter(|f| f.tag == tag) {
        for v in built.mesh.face_vertices(f.cell, f.local_face as usize) {
            let x = built.mesh.vertices[v];
            for k in 0..3 {
                sum[k] += x[k];
            }
            count += 1.0;
        }
    }
    let l = loaded.scenario.units.length_m();
    let injection_point_m = sum.map(|s| s / count.max(1.0) * l);
    let box_volume_m3 = built
        .geometry
        .box_volume
        .iter()
        .map(|v| v * l.powi(3))
        .collect();
    let pvd = dir.join("fields.pvd");
    Ok(Some(RunResult {
        spec: spec.clone(),
        dir: dir.to_path_buf(),
        history: read_history(&dir.join("history.csv"))?,
        summary: read_summary(&dir.join("summary.json"))?,
        snapshots: if pvd.exists() {
            read_pvd(&pvd)?
        } else {
            vec![]
        },
        box_volume_m3,
        injection_point_m,
    }))
}

/// Run (or reuse) the run set, analyse it, write figures, `findings.json`, `REPORT.md` and
/// `paper.md` into `options.out_dir`.
pub fn run_paper(options: &PaperOptions) -> Result<PaperOutcome> {
    let specs = if options.quick {
        run_set::quick()
    } else {
        run_set::full()
    };
    let runs_dir = options.out_dir.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(|e| io_err(&runs_dir, e))?;
    let mut runs = BTreeMap::new();
    for spec in &specs {
        if let Some(r) = run_one(spec, &runs_dir.join(&spec.id), options)? {
            runs.insert(spec.id.clone(), r);
        }
    }
    let findings = findings::analyse(&runs)?;
    let json = options.out_dir.join("findings.json");
    let text = serde_json::to_string_pretty(&findings)
        .map_err(|e| Error::numerical("findings.json", e.to_string()))?;
    simulation::outputs::write_file(&json, text.as_bytes())?;
    let fig_dir = options.out_dir.join("figures");
    let figures = manuscript::figures(&runs, &findings, &fig_dir)?;
    let missing: Vec<String> = specs
        .iter()
        .filter(|s| !runs.contains_key(&s.id))
        .map(|s| s.id.clone())
        .collect();
    manuscript::write_report(
        &options.out_dir,
        &runs,
        &findings,
        &figures,
        options.quick,
        &missing,
    )?;
    manuscript::write_paper(&options.out_dir, &runs, &findings, &figures, options.quick)?;
    Ok(PaperOutcome {
        runs,
        findings,
        out_dir: options.out_dir.clone(),
    })
}
