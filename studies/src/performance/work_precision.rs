//! Work against error: the Buckley–Leverett column of the FiPy cross-check
//! ([`vertebrox::verification::crosscheck::buckley_leverett`]) at the same cell counts in vertebrox
//! and in FiPy (run here, one thread, from the pinned reference environment), L1 error against
//! the exact solution and wall time of each, and the ratio of run times at equal error.
//!
//! vertebrox runs the column as FiPy does, on a 1D grid: the 1D column system
//! ([`vertebrox::assembly::column_system`], one (p, s) pair per station). The hexahedral column the
//! cross-check verifies (the same scheme on N × 1 × 1 hexahedra, four vertices per station) is
//! timed alongside, with the largest difference of its saturations from the 1D ones.

use bl_case::ColumnScheme;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use vertebrox::error::{Error, Result};
use vertebrox::verification::crosscheck::buckley_leverett as bl_case;

/// One code at one cell count.
#[derive(Debug, Clone, Serialize)]
pub struct WorkPoint {
    /// `vertebrox` (the 1D column system), `vertebrox-hexahedral` (the hexahedral column) or
    /// `FiPy`.
    pub code: String,
    /// Cells of the column.
    pub cells: usize,
    /// L1 error of the cement saturation at t_end against the exact cell averages \[m\].
    pub l1_error_m: f64,
    /// Wall time \[s\] (vertebrox: geometry, system set-up and time loop; FiPy: as its script
    /// reports it).
    pub wall_s: f64,
    /// Hexahedral column only: the largest |s_C| difference from the 1D run at the same cells
    /// (the two solve the same discrete equations).
    pub max_difference_to_1d: Option<f64>,
}

/// Code label of the 1D column runs.
pub const VERTEBROX: &str = "vertebrox";
/// The L1 error at 1600 cells the performance issue sets the goal at (that of a mature C++
/// box-method code, ≈ 1.4e-3; it quotes 60 s for it) \[m\].
pub const ISSUE_L1_M: f64 = 1.4e-3;
/// The issue's run time for that error (the C++ code's, quoted, not run here) \[s\].
pub const ISSUE_CPP_SECONDS: f64 = 60.0;
/// The issue's run-time goal at that error \[s\].
pub const ISSUE_GOAL_SECONDS: f64 = 2.0;
/// Code label of the hexahedral column runs.
pub const VERTEBROX_HEXAHEDRAL: &str = "vertebrox-hexahedral";

/// The Buckley–Leverett work–precision study.
#[derive(Debug, Clone, Serialize)]
pub struct WorkPrecision {
    /// Case (the cross-check it reuses).
    pub case: String,
    /// Points of both codes.
    pub points: Vec<WorkPoint>,
    /// For each vertebrox point whose error lies inside FiPy's measured error range: FiPy's
    /// wall time interpolated in log–log at that error divided by vertebrox's wall time.
    pub time_ratio_at_equal_error: Vec<(f64, f64)>,
    /// Why FiPy did not run, if it did not.
    pub fipy_note: Option<String>,
}

/// The pinned reference interpreter `target/python-reference/bin/python` (created by the
/// integration tests' `tests/common/mod.rs` from `verification/reference/requirements.txt`);
/// `None` if it does not exist.
pub fn reference_python() -> Option<PathBuf> {
    // The workspace root: this crate's manifest sits one folder below it.
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let p = target.join("python-reference/bin/python");
    p.exists().then_some(p)
}

/// L1 error of piecewise-constant values on `[edges[k], edges[k+1]]` against the exact cell
/// averages (the cross-check's definition).
fn l1_error(
    bl: &manufactured::BuckleyLeverett,
    t: f64,
    edges: &[f64],
    vals: &[f64],
) -> Result<f64> {
    let mut e = 0.0;
    for (k, v) in vals.iter().enumerate() {
        let (a, b) = (edges[k], edges[k + 1]);
        let avg = bl
            .average_over(a, b, t)
            .map_err(|e| Error::numerical("Buckley-Leverett solution", e.to_string()))?;
        e += (v - avg).abs() * (b - a);
    }
    Ok(e)
}

/// Run the reference script `script` (in verification/reference/) as `python script PARAMS OUT`
/// on one thread (OpenMP, OpenBLAS and MKL pinned to 1); a failure names `what` and carries the
/// script's standard error.
pub fn run_reference_script(
    python: &Path,
    script: &str,
    params: &Path,
    out: &Path,
    what: &str,
) -> Result<()> {
    let script = vertebrox::verification::crosscheck::reference_dir().join(script);
    let status = Command::new(python)
        .arg(&script)
        .arg(params)
        .arg(out)
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output()
        .map_err(|e| Error::numerical(what, e.to_string()))?;
    if !status.status.success() {
        return Err(Error::numerical(
            what,
            String::from_utf8_lossy(&status.stderr).to_string(),
        ));
    }
    Ok(())
}

/// Run FiPy at `levels` in `dir`: the cross-check's parameters with these levels (and the
/// Courant number `cfl` instead of the cross-check's 1 if given), one thread.
fn run_fipy(
    python: &Path,
    levels: &[usize],
    cfl: Option<f64>,
    dir: &Path,
) -> Result<serde_json::Value> {
    bl_case::write_inputs(dir)?;
    let params = dir.join("buckley_leverett.params.json");
    let io = |e: std::io::Error| Error::Io {
        path: params.clone(),
        source: e,
    };
    let text = std::fs::read_to_string(&params).map_err(io)?;
    let mut v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::invalid(params.display().to_string(), e, "JSON"))?;
    v["levels"] = serde_json::json!(levels);
    if let Some(cfl) = cfl {
        v["cfl"] = serde_json::json!(cfl);
    }
    std::fs::write(&params, v.to_string()).map_err(io)?;
    let out = dir.join("fipy_work_precision.json");
    run_reference_script(
        python,
        "fipy_buckley_leverett.py",
        &params,
        &out,
        "FiPy reference run",
    )?;
    vertebrox::verification::crosscheck::read_reference(dir, "fipy_work_precision.json")
}

/// FiPy's L1 error against the exact cell averages and wall time at one level `l` of its
/// output (`n` cells); the note that takes their place if the level lacks its `n`
/// saturations or a positive wall time, or its error cannot be evaluated.
fn fipy_level(
    bl: &manufactured::BuckleyLeverett,
    n: usize,
    l: &serde_json::Value,
) -> std::result::Result<(f64, f64), String> {
    let s: Vec<f64> = l
        .get("saturation")
        .and_then(|s| s.as_array())
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    let wall = l.get("wall_seconds").and_then(|w| w.as_f64());
    let (true, Some(wall)) = (s.len() == n, wall.filter(|w| *w > 0.0)) else {
        return Err(format!(
            "FiPy output at {n} cells malformed (expected {n} saturations and a positive wall time)"
        ));
    };
    let (t_end, _) = bl_case::times(bl, n);
    let h = bl_case::LENGTH_M / n as f64;
    let edges: Vec<f64> = (0..=n).map(|i| i as f64 * h).collect();
    let l1 = l1_error(bl, t_end, &edges, &s)
        .map_err(|e| format!("FiPy's L1 error at {n} cells: {e}"))?;
    Ok((l1, wall))
}

/// FiPy run alongside vertebrox at one point of the time-step table (same cells, same
/// Courant number, so about the same error: the two schemes agree to the solvers'
/// tolerances on cells shifted by h/2).
#[derive(Debug, Clone, Serialize)]
pub struct FipyAtCfl {
    /// Cells of the column.
    pub cells: usize,
    /// Courant number of both runs.
    pub cfl: f64,
    /// FiPy's L1 error at t_end \[m\].
    pub fipy_l1_error_m: f64,
    /// FiPy's wall time (as its script reports it) \[s\].
    pub fipy_wall_s: f64,
    /// vertebrox's L1 error (the table's run) \[m\].
    pub vertebrox_l1_error_m: f64,
    /// vertebrox's wall time (the table's run) \[s\].
    pub vertebrox_wall_s: f64,
    /// `fipy_wall_s / vertebrox_wall_s` (none for a zero vertebrox wall time).
    pub time_ratio: Option<f64>,
    /// Whether the point reaches the issue's error ([`ISSUE_L1_M`]); otherwise it is the
    /// table's most accurate one ([`fipy_target`]).
    pub reaches_issue_error: bool,
}

/// The note that replaces FiPy's results where the reference environment is missing.
const NO_REFERENCE_NOTE: &str = "FiPy not run: no reference environment at \
     target/python-reference (created by `cargo test --test crosscheck_fipy`)";

/// The time-step table's point of the issue's error: the largest Courant number with L1 ≤
/// [`ISSUE_L1_M`] (none if no point reaches it).
pub fn at_issue_error(points: &[CflPoint]) -> Option<&CflPoint> {
    points
        .iter()
        .filter(|p| p.l1_error_m <= ISSUE_L1_M)
        .max_by(|a, b| a.cfl.total_cmp(&b.cfl))
}

/// The point of the time-step table FiPy is run at: [`at_issue_error`], else the most
/// accurate point.
pub fn fipy_target(points: &[CflPoint]) -> Option<&CflPoint> {
    at_issue_error(points).or_else(|| {
        points
            .iter()
            .min_by(|a, b| a.l1_error_m.total_cmp(&b.l1_error_m))
    })
}

/// Run FiPy at `point` (files in `work_dir`): the comparison, or why there is none (no
/// reference environment, FiPy failed, malformed output).
pub fn measure_fipy_at(
    point: &CflPoint,
    work_dir: &Path,
) -> Result<std::result::Result<FipyAtCfl, String>> {
    let bl = bl_case::exact()?;
    let Some(py) = reference_python() else {
        return Ok(Err(NO_REFERENCE_NOTE.into()));
    };
    let v = match run_fipy(&py, &[point.cells], Some(point.cfl), work_dir) {
        Ok(v) => v,
        Err(e) => return Ok(Err(format!("FiPy failed: {e}"))),
    };
    let level = v
        .get("levels")
        .and_then(|l| l.as_array())
        .and_then(|l| l.first())
        .cloned()
        .unwrap_or_default();
    Ok(
        fipy_level(&bl, point.cells, &level).map(|(l1, wall)| FipyAtCfl {
            cells: point.cells,
            cfl: point.cfl,
            fipy_l1_error_m: l1,
            fipy_wall_s: wall,
            vertebrox_l1_error_m: point.l1_error_m,
            vertebrox_wall_s: point.wall_s,
            time_ratio: (point.wall_s > 0.0).then(|| wall / point.wall_s),
            reaches_issue_error: point.l1_error_m <= ISSUE_L1_M,
        }),
    )
}

/// Interpolate `ln t` at `ln e` over points sorted by error (piecewise linear in log–log);
/// `None` outside the measured range.
pub fn time_at_error(points: &[(f64, f64)], e: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in p.windows(2) {
        let ((e0, t0), (e1, t1)) = (w[0], w[1]);
        if e >= e0 && e <= e1 && e1 > e0 {
            let s = (e.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return Some((t0.ln() + s * (t1.ln() - t0.ln())).exp());
        }
    }
    None
}

/// Measure vertebrox and FiPy at `levels` cells; FiPy's files go to `work_dir`.
pub fn measure(levels: &[usize], work_dir: &Path) -> Result<WorkPrecision> {
    let bl = bl_case::exact()?;
    let mut points = Vec::new();
    for &n in levels {
        let line = bl_case::solve_scheme_at(n, 1.0, ColumnScheme::OneDimensional)?;
        let hex = bl_case::solve_scheme_at(n, 1.0, ColumnScheme::Hexahedral)?;
        let difference = line
            .cement_saturation
            .iter()
            .zip(&hex.cement_saturation)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        for (code, run, diff) in [
            (VERTEBROX, line, None),
            (VERTEBROX_HEXAHEDRAL, hex, Some(difference)),
        ] {
            points.push(WorkPoint {
                code: code.into(),
                cells: n,
                l1_error_m: bl_case::vertex_l1_error(&bl, n, &run.cement_saturation)?,
                wall_s: run.wall_seconds,
                max_difference_to_1d: diff,
            });
        }
    }
    let mut fipy_note = None;
    match reference_python() {
        None => fipy_note = Some(NO_REFERENCE_NOTE.into()),
        Some(py) => match run_fipy(&py, levels, None, work_dir) {
            Err(e) => fipy_note = Some(format!("FiPy failed: {e}")),
            Ok(v) => {
                let lv = v.get("levels").and_then(|l| l.as_array()).cloned();
                for (&n, l) in levels.iter().zip(lv.unwrap_or_default()) {
                    match fipy_level(&bl, n, &l) {
                        Err(e) => fipy_note = Some(e),
                        Ok((l1_error_m, wall_s)) => points.push(WorkPoint {
                            code: "FiPy".into(),
                            cells: n,
                            l1_error_m,
                            wall_s,
                            max_difference_to_1d: None,
                        }),
                    }
                }
            }
        },
    }
    let fipy: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.code == "FiPy")
        .map(|p| (p.l1_error_m, p.wall_s))
        .collect();
    let time_ratio_at_equal_error = points
        .iter()
        .filter(|p| p.code == VERTEBROX)
        .filter_map(|p| time_at_error(&fipy, p.l1_error_m).map(|t| (p.l1_error_m, t / p.wall_s)))
        .collect();
    Ok(WorkPrecision {
        case: bl_case::CASE.into(),
        points,
        time_ratio_at_equal_error,
        fipy_note,
    })
}

/// One run of the column at one Courant number (vertebrox alone).
#[derive(Debug, Clone, Serialize)]
pub struct CflPoint {
    /// Courant number of the steps (front speed × dt / h).
    pub cfl: f64,
    /// Cells of the column.
    pub cells: usize,
    /// Nominal (largest) time step \[s\]; rejected attempts retry with half of it.
    pub dt_s: f64,
    /// Steps of the nominal length to t_end (the accepted steps where none was halved).
    pub nominal_steps: usize,
    /// Accepted time steps.
    pub steps: usize,
    /// Rejected step attempts.
    pub rejected_steps: usize,
    /// Newton iterations over all steps (those of rejected attempts included).
    pub newton_iterations: u64,
    /// L1 error of the cement saturation at t_end against the exact averages \[m\].
    pub l1_error_m: f64,
    /// Wall time of the geometry, the system set-up and the time loop \[s\].
    pub wall_s: f64,
    /// Whether Newton started each step from the transport sweep
    /// ([`bl_case::TRANSPORT_SWEEP`]).
    pub transport_sweep: bool,
    /// The same run without the transport sweep, measured alongside (runs with the sweep
    /// only).
    pub without_sweep: Option<Box<CflPoint>>,
}

/// The column (1D column system) at `cells` cells at each Courant number of `cfls`: implicit
/// Euler's time error (numerical diffusion growing with the step) against the cost of more,
/// easier steps.
pub fn measure_cfl(cells: usize, cfls: &[f64]) -> Result<Vec<CflPoint>> {
    let bl = bl_case::exact()?;
    cfls.iter().map(|&cfl| cfl_point(&bl, cells, cfl)).collect()
}

/// The column (1D column system) at each cell count of `cells` with one time step, the CFL-1
/// step of the first count (so the Courant number grows with the cells): the cost per step
/// grows with N, the nominal steps do not, so a solver that keeps the nominal step and whose
/// Newton iterations per step do not grow with the Courant number costs about linearly in N.
pub fn measure_fixed_dt(cells: &[usize]) -> Result<Vec<CflPoint>> {
    let Some(&first) = cells.first() else {
        return Ok(Vec::new());
    };
    let bl = bl_case::exact()?;
    cells
        .iter()
        .map(|&n| cfl_point(&bl, n, n as f64 / first as f64))
        .collect()
}

/// One run of the 1D column at `cells` cells and Courant number `cfl` as the report runs it
/// (with the transport sweep if [`bl_case::TRANSPORT_SWEEP`]), and then without the sweep.
fn cfl_point(bl: &manufactured::BuckleyLeverett, cells: usize, cfl: f64) -> Result<CflPoint> {
    let mut point = cfl_run(bl, cells, cfl, bl_case::TRANSPORT_SWEEP)?;
    if point.transport_sweep {
        point.without_sweep = Some(Box::new(cfl_run(bl, cells, cfl, false)?));
    }
    Ok(point)
}

/// One run of the 1D column with the transport sweep on or off.
fn cfl_run(
    bl: &manufactured::BuckleyLeverett,
    cells: usize,
    cfl: f64,
    transport_sweep: bool,
) -> Result<CflPoint> {
    let run =
        bl_case::solve_scheme_with(cells, cfl, ColumnScheme::OneDimensional, transport_sweep)?;
    let (t_end, dt_s) = bl_case::times_at(bl, cells, cfl)?;
    Ok(CflPoint {
        cfl,
        cells,
        dt_s,
        nominal_steps: (t_end / dt_s).round() as usize,
        steps: run.steps,
        rejected_steps: run.rejected_steps,
        newton_iterations: run.newton_iterations,
        l1_error_m: bl_case::vertex_l1_error(bl, cells, &run.cement_saturation)?,
        wall_s: run.wall_seconds,
        transport_sweep,
        without_sweep: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_exact_for_a_power_law() {
        // t = e^-2 is a straight line in log–log: interpolation reproduces it inside the range
        // and refuses outside.
        let pts: Vec<(f64, f64)> = [1e-3, 1e-2, 1e-1]
            .iter()
            .map(|&e: &f64| (e, e.powi(-2)))
            .collect();
        let t = time_at_error(&pts, 3e-2).unwrap();
        assert!((t / (3e-2f64).powi(-2) - 1.0).abs() < 1e-12);
        assert!(time_at_error(&pts, 1.0).is_none());
    }
}
