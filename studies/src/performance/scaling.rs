//! Cylinder scaling: per mesh level and mechanics, the cost of one Newton iteration split into
//! assembly (1 and 2 threads), sparse LU factorization and solve; peak memory; assembly
//! throughput in bytes moved per second; a power-law extrapolation of direct LU.

use super::machine::{peak_rss_bytes, reset_peak_rss};
use serde::Serialize;
use std::time::Instant;
use vertebrox::assembly::sample_state::benchmark_state;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::error::{Error, Result};
use vertebrox::scenario::{build::build, load::load};
use vertebrox::solver::newton::{Newton, NewtonParams, NonlinearSystem};
use vertebrox::solver::sparse_lu::SparseLu;

/// One (level, mechanics) measurement.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ScalingRow {
    /// Cylinder refinement level (`mesh.level`).
    pub level: u32,
    /// `rigid` or `coupled` (two-phase, average-viscosity cement as in the default scenario).
    pub mechanics: String,
    /// Hexahedra.
    pub cells: usize,
    /// Unknowns.
    pub dofs: usize,
    /// Non-zeros of the Jacobian.
    pub nnz: usize,
    /// Residual + Jacobian assembly on 1 thread, best of the repeats \[s\].
    pub assembly_1_thread_s: f64,
    /// The same on 2 threads \[s\].
    pub assembly_2_threads_s: f64,
    /// `assembly_1_thread_s / assembly_2_threads_s`.
    pub assembly_speedup_2_threads: f64,
    /// The 1- and 2-thread residuals and Jacobians are bitwise equal.
    pub assembly_bitwise_equal: bool,
    /// Modelled bytes moved by one assembly (see [`bytes_moved`]).
    pub assembly_bytes_moved: f64,
    /// `assembly_bytes_moved / assembly_2_threads_s` \[bytes/s\].
    pub assembly_throughput_bytes_per_s: f64,
    /// Numeric LU factorization (symbolic analysis reused, as in Newton) \[s\]; `None` when
    /// not attempted (above the size cap) or failed.
    pub lu_factor_s: Option<f64>,
    /// First factorization including the symbolic analysis \[s\].
    pub lu_first_factor_s: Option<f64>,
    /// One LU solve \[s\].
    pub lu_solve_s: Option<f64>,
    /// One Newton iteration with the monolithic LU: 2-thread assembly + numeric
    /// factorization + solve \[s\].
    pub newton_iteration_s: Option<f64>,
    /// Why LU was not measured, if it was not.
    pub lu_note: Option<String>,
    /// Process CPU time / wall time during the 2-thread assemblies (≈ 2 when both threads
    /// ran; less on a loaded machine, which caps the speed-up).
    pub assembly_2_threads_cpu_per_wall: f64,
    /// The first implicit Euler step from the initial state (dt = 0.01 s, else 1e-3 or 1e-4 s,
    /// the first that converges) solved by the solver's
    /// default Newton (`NewtonParams::default()`); `None` above the size cap.
    pub newton_step: Option<NewtonStep>,
    /// Why the Newton step was not measured, if it was not.
    pub newton_note: Option<String>,
    /// Peak RSS of the process during this measurement (reset before it when the kernel
    /// allows, see `peak_rss_reset`) \[bytes\].
    pub peak_rss_bytes: u64,
    /// The peak was reset before this row (else it is the process peak so far).
    pub peak_rss_reset: bool,
}

/// One Newton solve of the first time step, per iteration.
#[derive(Debug, Clone, Serialize)]
pub struct NewtonStep {
    /// Step length of the solved step \[s\].
    pub dt_s: f64,
    /// Newton iterations.
    pub iterations: u32,
    /// Residual/Jacobian evaluations (line search included).
    pub evaluations: u32,
    /// Preconditioner set-ups and factorizations (CPR set-ups included).
    pub factorizations: u32,
    /// Sparse LU factorizations of matrices holding flow unknowns
    /// (`NewtonInfo::flow_lu_factorizations`).
    pub flow_lu_factorizations: u32,
    /// GMRES iterations.
    pub krylov_iterations: u32,
    /// Wall time of the solve \[s\].
    pub wall_s: f64,
    /// Assembly time per iteration \[s\].
    pub assembly_s_per_iteration: f64,
    /// Linear-solver time (factorizations + solves) per iteration \[s\].
    pub linear_s_per_iteration: f64,
    /// Wall time per iteration \[s\].
    pub wall_s_per_iteration: f64,
}

/// Process CPU time (user + system) from `/proc/self/stat` \[s\] (clock ticks of 10 ms).
pub fn process_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses and may contain spaces).
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15 of stat, i.e. 11 and 12 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

/// Power-law fit `y = a · dofs^b` over the measured LU rows, extrapolated to 24 GB.
#[derive(Debug, Clone, Serialize)]
pub struct LuExtrapolation {
    /// Mechanics of the fitted rows.
    pub mechanics: String,
    /// Measured points (dofs) the fit uses.
    pub fitted_dofs: Vec<usize>,
    /// Exponent of the factorization time against dofs.
    pub factor_time_exponent: f64,
    /// Exponent of the peak RSS against dofs.
    pub memory_exponent: f64,
    /// Dofs at which the extrapolated peak RSS reaches 24 GiB (EXTRAPOLATION).
    pub dofs_at_24_gib: f64,
    /// Extrapolated factorization time at that size \[s\] (EXTRAPOLATION).
    pub factor_s_at_24_gib: f64,
}

/// Why `level` (8 times the cells per level) is not attempted on `machine` after the
/// measurement `previous` of a lower level, if it is not: its peak memory, estimated as
/// 8^(level − previous level) times `previous`'s, above 90 % of the machine's memory (None
/// when `previous`'s peak was not reset before it and so bounds nothing).
pub fn memory_guard(
    previous: &ScalingRow,
    level: u32,
    machine: &super::machine::Machine,
) -> Option<String> {
    let factor = 8f64.powi(level.saturating_sub(previous.level) as i32);
    let estimate = factor * previous.peak_rss_bytes as f64;
    let limit = 0.9 * machine.memory_total_bytes as f64;
    let gib = |b: f64| b / (1u64 << 30) as f64;
    (previous.peak_rss_reset && machine.memory_total_bytes > 0 && estimate > limit).then(|| {
        format!(
            "not attempted: estimated peak memory {:.0} GiB ({factor} × level {}'s {:.1} GiB without the monolithic LU) above 90 % of the machine's {:.1} GiB",
            gib(estimate),
            previous.level,
            gib(previous.peak_rss_bytes as f64),
            gib(machine.memory_total_bytes as f64)
        )
    })
}

/// Modelled memory traffic of one residual + Jacobian assembly \[bytes\], a lower bound of
/// compulsory traffic: element buffers written and read once (2 · 8 B · cells · (nlj + nl),
/// nl = 8 · block, nlj = the entries of a cell's Jacobian buffer,
/// [`TpmSystem::local_jacobian_len`]), global Jacobian values and residual read and written once
/// (2 · 8 B · (nnz + dofs)), the cell's unknowns and old unknowns read (2 · 8 B · cells · nl),
/// and the per-cell geometry read once: 12 face records (8 × 3 gradients, normal, area:
/// 28 doubles) and, with mechanics, 8 quadrature points (weight, x, 8 shapes, 8 × 3
/// gradients: 36 doubles).
pub fn bytes_moved(
    cells: usize,
    block: usize,
    local_jacobian_len: usize,
    nnz: usize,
    dofs: usize,
    mechanics: bool,
) -> f64 {
    let nl = (8 * block) as f64;
    let nlj = local_jacobian_len as f64;
    let c = cells as f64;
    let geometry = 12.0 * 28.0 + if mechanics { 8.0 * 36.0 } else { 0.0 };
    8.0 * (2.0 * c * (nlj + nl) + 2.0 * (nnz + dofs) as f64 + 2.0 * c * nl + c * geometry)
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::numerical("thread pool", e.to_string()))
}

/// Measure one level and mechanics. Monolithic LU only up to `lu_max_dofs` unknowns, the
/// Newton step only up to `newton_max_dofs`.
pub fn measure(
    level: u32,
    mechanics: &str,
    lu_max_dofs: usize,
    newton_max_dofs: usize,
) -> Result<ScalingRow> {
    let reset = reset_peak_rss();
    let sc = load(
        "foam-benchmark",
        &[
            format!("mesh.level={level}"),
            format!("mechanics={mechanics}"),
        ],
    )?
    .scenario;
    let b = build(&sc, None)?;
    let mut sys = TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default())?;
    sys.x_old = sys.initial_state();
    sys.dt_s = 0.01;
    sys.time_s = 0.01;
    let x = benchmark_state(&sys);
    let n = sys.len();
    let mut r1 = vec![0.0; n];
    let mut j1 = sys.jacobian_pattern();
    let mut r2 = vec![0.0; n];
    let mut j2 = sys.jacobian_pattern();
    let cells = b.mesh.cells.len();
    let repeats = if cells <= 5000 {
        5
    } else if cells <= 50_000 {
        2
    } else {
        1
    };
    let mut time =
        |threads: usize, r: &mut [f64], j: &mut vertebrox::solver::csc_matrix::CscMatrix| {
            let p = pool(threads)?;
            let mut best = f64::INFINITY;
            let (cpu0, wall0) = (process_cpu_seconds(), Instant::now());
            for _ in 0..repeats {
                let t0 = Instant::now();
                p.install(|| sys.evaluate(&x, r, Some(j)))?;
                best = best.min(t0.elapsed().as_secs_f64());
            }
            let cpu_per_wall = (process_cpu_seconds() - cpu0) / wall0.elapsed().as_secs_f64();
            Ok::<(f64, f64), Error>((best, cpu_per_wall))
        };
    let (a1, _) = time(1, &mut r1, &mut j1)?;
    let (a2, cpu_per_wall) = time(2, &mut r2, &mut j2)?;
    let bitwise = r1.iter().zip(&r2).all(|(a, b)| a.to_bits() == b.to_bits())
        && j1
            .values
            .iter()
            .zip(&j2.values)
            .all(|(a, b)| a.to_bits() == b.to_bits());
    let nnz = j1.values.len();
    let bytes = bytes_moved(
        cells,
        sys.dofs.block,
        sys.local_jacobian_len(),
        nnz,
        n,
        sys.dofs.u.is_some(),
    );
    drop(j2);
    let (mut lu_factor_s, mut lu_first_factor_s, mut lu_solve_s, mut lu_note) =
        (None, None, None, None);
    if n <= lu_max_dofs {
        let mut lu = SparseLu::new();
        let t0 = Instant::now();
        match lu.factor(&j1) {
            Ok(()) => {
                lu_first_factor_s = Some(t0.elapsed().as_secs_f64());
                let t0 = Instant::now();
                lu.factor(&j1)?;
                lu_factor_s = Some(t0.elapsed().as_secs_f64());
                let mut rhs = r1.clone();
                let t0 = Instant::now();
                lu.solve_in_place(&mut rhs)?;
                lu_solve_s = Some(t0.elapsed().as_secs_f64());
            }
            Err(e) => lu_note = Some(format!("LU failed: {e}")),
        }
    } else {
        lu_note = Some(format!(
            "not attempted: {n} unknowns above the cap of {lu_max_dofs} for this report"
        ));
    }
    drop(j1);
    let (mut newton_step, mut newton_note) = (None, None);
    if n <= newton_max_dofs {
        // The first step from rest, dt = 0.01 s as in the scenario; like the time stepper,
        // retry with dt / 10 when Newton fails (finer meshes need shorter first steps).
        let mut failures = Vec::new();
        for dt in [1e-2, 1e-3, 1e-4] {
            sys.x_old = sys.initial_state();
            sys.dt_s = dt;
            sys.time_s = dt;
            let mut x = sys.initial_state();
            sys.impose_dirichlet(&mut x, dt);
            let mut newton = Newton::new(&sys, NewtonParams::default());
            let t0 = Instant::now();
            match newton.solve(&mut sys, &mut x) {
                Ok(info) => {
                    let wall = t0.elapsed().as_secs_f64();
                    let it = f64::from(info.iterations.max(1));
                    newton_step = Some(NewtonStep {
                        dt_s: dt,
                        iterations: info.iterations,
                        evaluations: info.evaluations,
                        factorizations: info.factorizations,
                        flow_lu_factorizations: info.flow_lu_factorizations,
                        krylov_iterations: info.krylov_iterations,
                        wall_s: wall,
                        assembly_s_per_iteration: info.assembly_seconds / it,
                        linear_s_per_iteration: info.linear_solver_seconds / it,
                        wall_s_per_iteration: wall / it,
                    });
                    break;
                }
                Err(e) => failures.push(format!("dt = {dt:e} s: {e}")),
            }
        }
        if !failures.is_empty() {
            newton_note = Some(format!("Newton failed at {}", failures.join("; ")));
        }
    } else {
        newton_note = Some(format!(
            "not attempted: {n} unknowns above the cap of {newton_max_dofs} for this report"
        ));
    }
    let newton_iteration_s = match (lu_factor_s, lu_solve_s) {
        (Some(f), Some(s)) => Some(a2 + f + s),
        _ => None,
    };
    Ok(ScalingRow {
        level,
        mechanics: mechanics.to_string(),
        cells,
        dofs: n,
        nnz,
        assembly_1_thread_s: a1,
        assembly_2_threads_s: a2,
        assembly_speedup_2_threads: a1 / a2,
        assembly_bitwise_equal: bitwise,
        assembly_bytes_moved: bytes,
        assembly_throughput_bytes_per_s: bytes / a2,
        lu_factor_s,
        lu_first_factor_s,
        lu_solve_s,
        newton_iteration_s,
        lu_note,
        assembly_2_threads_cpu_per_wall: cpu_per_wall,
        newton_step,
        newton_note,
        peak_rss_bytes: peak_rss_bytes(),
        peak_rss_reset: reset,
    })
}

/// Least-squares slope and intercept of `ln y` against `ln x`.
fn loglog_fit(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (sx, sy) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x.ln(), b + y.ln()));
    let (mx, my) = (sx / n, sy / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (x, y) in pts {
        sxy += (x.ln() - mx) * (y.ln() - my);
        sxx += (x.ln() - mx).powi(2);
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (b, my - b * mx)
}

/// Fit and extrapolate direct LU per mechanics (needs ≥ 2 measured LU rows with reset
/// peaks); `None` for a mechanics with fewer.
pub fn extrapolate(rows: &[ScalingRow]) -> Vec<LuExtrapolation> {
    let mut out = Vec::new();
    for mech in ["rigid", "coupled"] {
        let pts: Vec<&ScalingRow> = rows
            .iter()
            .filter(|r| r.mechanics == mech && r.lu_factor_s.is_some() && r.peak_rss_reset)
            .collect();
        if pts.len() < 2 {
            continue;
        }
        let t: Vec<(f64, f64)> = pts
            .iter()
            .map(|r| (r.dofs as f64, r.lu_factor_s.unwrap_or(f64::NAN)))
            .collect();
        let m: Vec<(f64, f64)> = pts
            .iter()
            .map(|r| (r.dofs as f64, r.peak_rss_bytes as f64))
            .collect();
        let (bt, at) = loglog_fit(&t);
        let (bm, am) = loglog_fit(&m);
        if bm <= 0.0 {
            continue;
        }
        let limit = 24.0 * (1u64 << 30) as f64;
        let dofs = ((limit.ln() - am) / bm).exp();
        out.push(LuExtrapolation {
            mechanics: mech.into(),
            fitted_dofs: pts.iter().map(|r| r.dofs).collect(),
            factor_time_exponent: bt,
            memory_exponent: bm,
            dofs_at_24_gib: dofs,
            factor_s_at_24_gib: (at + bt * dofs.ln()).exp(),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loglog_fit_recovers_a_power_law() {
        // y = 3 x^1.5 exactly: slope 1.5, intercept ln 3.
        let pts: Vec<(f64, f64)> = [1.0, 10.0, 100.0]
            .iter()
            .map(|&x: &f64| (x, 3.0 * x.powf(1.5)))
            .collect();
        let (b, a) = loglog_fit(&pts);
        assert!((b - 1.5).abs() < 1e-12 && (a - 3f64.ln()).abs() < 1e-12);
    }

    /// A level is skipped exactly when 8 times per level the measured peak exceeds 90 % of the
    /// machine's memory, and never on a peak that was not reset before its row.
    #[test]
    fn memory_guard_skips_levels_beyond_the_machine() {
        let gib = 1u64 << 30;
        let machine = crate::performance::machine::Machine {
            cpu_model: String::new(),
            logical_cpus: 2,
            rayon_threads: 2,
            memory_total_bytes: 24 * gib,
            load_average_1min: 0.0,
            date_utc: String::new(),
            triad_bandwidth_bytes_per_s: 0.0,
        };
        let row = |peak: u64, reset: bool| ScalingRow {
            level: 2,
            mechanics: "coupled".into(),
            peak_rss_bytes: peak,
            peak_rss_reset: reset,
            ..ScalingRow::default()
        };
        // Level 3 after level 2: 8 × 2.5 GiB = 20 GiB < 21.6 GiB: attempted.
        assert_eq!(memory_guard(&row(5 * gib / 2, true), 3, &machine), None);
        // Level 4 after level 2: 64 × 2.5 GiB = 160 GiB: skipped.
        assert!(memory_guard(&row(5 * gib / 2, true), 4, &machine).is_some());
        // 8 × 8 GiB = 64 GiB: skipped, and the note says why.
        let why = memory_guard(&row(8 * gib, true), 3, &machine).expect("skipped");
        assert!(why.contains("64 GiB") && why.contains("level 2"), "{why}");
        // A peak that was not reset bounds nothing.
        assert_eq!(memory_guard(&row(8 * gib, false), 3, &machine), None);
    }
}
