//! `vertebrox performance`: a performance report measured side by side in one run on this
//! machine — work against error (Buckley–Leverett, vertebrox vs FiPy, and vertebrox's column
//! over Courant numbers; Q1 elasticity and
//! Darcy, vertebrox's PCG vs NGSolve's Jacobi-CG and sparse Cholesky), cylinder scaling (time
//! per Newton iteration split into assembly, factorization and solve; peak memory; assembly
//! throughput against the measured memory bandwidth; where direct LU stops), and the cost of
//! each physics option of the default scenario. Writes DIR/performance.json, DIR/*.csv,
//! DIR/work-precision.png and DIR/performance.md (the README's generated section).

pub mod machine;
pub mod markdown;
pub mod ngsolve_work_precision;
pub mod scaling;
pub mod two_phase_work_precision;
pub mod variants;
pub mod work_precision;

use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vertebrox::error::{Error, Result};

/// What to measure.
#[derive(Debug, Clone)]
pub struct PerformanceOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// The ~2 min variant: levels 0–1, two Buckley–Leverett levels and the time-step study at
    /// 100 cells, very short runs, the two smallest levels of the NGSolve and two-phase
    /// work–precision studies.
    pub quick: bool,
}

/// Sizes of a report (chosen by [`PerformanceOptions::quick`]).
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// Buckley–Leverett cell counts.
    pub buckley_leverett_cells: Vec<usize>,
    /// Cells of the Buckley–Leverett time-step study.
    pub buckley_leverett_cfl_cells: usize,
    /// Courant numbers of the Buckley–Leverett time-step study.
    pub buckley_leverett_cfls: Vec<f64>,
    /// Cell counts of the Buckley–Leverett study at one fixed time step (the CFL-1 step of
    /// the first count).
    pub buckley_leverett_fixed_dt_cells: Vec<usize>,
    /// Cylinder levels. A level is not attempted for a mechanics whose peak memory, estimated
    /// from the last level measured without the monolithic LU as 8 times (the cells' ratio)
    /// per level, exceeds 90 % of the machine's.
    pub cylinder_levels: Vec<u32>,
    /// Largest system factorized by the monolithic LU \[unknowns\].
    pub lu_max_dofs: usize,
    /// Largest system solved by one Newton step \[unknowns\].
    pub newton_max_dofs: usize,
    /// Injected volume of the shortened default-scenario runs \[m³\] (the scenario: 2e-6).
    pub run_volume_m3: f64,
    /// Sizes of the elasticity and Darcy work–precision comparison with NGSolve.
    pub ngsolve: ngsolve_work_precision::NgsolvePlan,
    /// Cells in x and y of the two-phase manufactured slabs.
    pub two_phase_levels: Vec<usize>,
}

impl Plan {
    /// The plan of a quick or full report.
    pub fn new(quick: bool) -> Self {
        if quick {
            Plan {
                buckley_leverett_cells: vec![100, 200],
                buckley_leverett_cfl_cells: 100,
                buckley_leverett_cfls: vec![0.5, 1.0, 2.0],
                buckley_leverett_fixed_dt_cells: vec![100, 200],
                cylinder_levels: vec![0, 1],
                lu_max_dofs: 20_000,
                newton_max_dofs: 20_000,
                run_volume_m3: 1.2e-8,
                ngsolve: ngsolve_work_precision::NgsolvePlan::new(true),
                two_phase_levels: vec![8, 16],
            }
        } else {
            Plan {
                buckley_leverett_cells: vec![100, 200, 400, 800, 1600],
                // The cell count, down to the Courant number that reaches its error:
                // 0.16 is the largest that does (measured at 0.15 / 0.16 / 0.17: L1
                // 1.382e-3 / 1.392e-3 / 1.402e-3 against the 1.4e-3).
                buckley_leverett_cfl_cells: 1600,
                buckley_leverett_cfls: vec![0.125, 0.16, 0.25, 0.5, 1.0, 2.0, 4.0],
                buckley_leverett_fixed_dt_cells: vec![100, 200, 400, 800, 1600],
                cylinder_levels: vec![0, 1, 2, 3],
                lu_max_dofs: 50_000,
                // Rigid level 2 (339 586 unknowns, about 90 s and 2.2 GiB since the direct
                // fallbacks are capped), not coupled level 2 (848 965, 6.9 GiB to assemble).
                newton_max_dofs: 400_000,
                run_volume_m3: 2e-7,
                ngsolve: ngsolve_work_precision::NgsolvePlan::new(false),
                two_phase_levels: vec![8, 16, 32, 64],
            }
        }
    }
}

/// The whole report (DIR/performance.json).
#[derive(Debug, Clone, Serialize)]
pub struct PerformanceReport {
    /// The command that reproduces it.
    pub command: String,
    /// Quick variant.
    pub quick: bool,
    /// The sizes measured.
    pub plan: Plan,
    /// This machine.
    pub machine: machine::Machine,
    /// Buckley–Leverett work against error.
    pub work_precision: work_precision::WorkPrecision,
    /// Buckley–Leverett at one cell count and several time steps (vertebrox alone).
    pub buckley_leverett_cfl: Vec<work_precision::CflPoint>,
    /// FiPy at the time-step table's point of the error
    /// ([`work_precision::fipy_target`]), alongside vertebrox's run there.
    pub buckley_leverett_fipy_at_cfl: Option<work_precision::FipyAtCfl>,
    /// Why `buckley_leverett_fipy_at_cfl` is missing, if it is.
    pub buckley_leverett_fipy_at_cfl_note: Option<String>,
    /// Buckley–Leverett at several cell counts and one time step (vertebrox alone).
    pub buckley_leverett_fixed_dt: Vec<work_precision::CflPoint>,
    /// Q1 elasticity and Darcy work against error, vertebrox (PCG) vs NGSolve.
    pub ngsolve_work_precision: ngsolve_work_precision::NgsolveWorkPrecision,
    /// Two-phase manufactured case, run time against error (vertebrox only).
    pub two_phase_work_precision: Vec<two_phase_work_precision::TwoPhaseRow>,
    /// Cylinder scaling rows.
    pub scaling: Vec<scaling::ScalingRow>,
    /// (level, mechanics, why) of the cylinder measurements not attempted (memory).
    pub scaling_skipped: Vec<(u32, String, String)>,
    /// Direct-LU extrapolation to 24 GiB (EXTRAPOLATION of the measured growth).
    pub lu_extrapolation: Vec<scaling::LuExtrapolation>,
    /// Physics options of the default scenario.
    pub variants: Vec<variants::VariantRow>,
    /// Wall time of the whole report \[s\].
    pub report_wall_s: f64,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    }
}

/// Measure everything and write the report files; `log` receives one line per stage.
pub fn run(opts: &PerformanceOptions, log: &mut dyn FnMut(&str)) -> Result<PerformanceReport> {
    let t0 = Instant::now();
    let plan = Plan::new(opts.quick);
    std::fs::create_dir_all(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let work = opts.out_dir.join(".work");
    std::fs::create_dir_all(&work).map_err(io_err(&work))?;
    log("machine and memory bandwidth");
    let machine = machine::describe();
    log(&format!(
        "Buckley–Leverett work–precision at {:?} cells",
        plan.buckley_leverett_cells
    ));
    let work_precision = work_precision::measure(&plan.buckley_leverett_cells, &work)?;
    log(&format!(
        "Buckley–Leverett at {} cells, Courant numbers {:?}",
        plan.buckley_leverett_cfl_cells, plan.buckley_leverett_cfls
    ));
    let buckley_leverett_cfl =
        work_precision::measure_cfl(plan.buckley_leverett_cfl_cells, &plan.buckley_leverett_cfls)?;
    let (mut buckley_leverett_fipy_at_cfl, mut buckley_leverett_fipy_at_cfl_note) = (None, None);
    if let Some(target) = work_precision::fipy_target(&buckley_leverett_cfl) {
        log(&format!(
            "FiPy's Buckley–Leverett at {} cells and CFL {}",
            target.cells, target.cfl
        ));
        match work_precision::measure_fipy_at(target, &work)? {
            Ok(f) => buckley_leverett_fipy_at_cfl = Some(f),
            Err(note) => buckley_leverett_fipy_at_cfl_note = Some(note),
        }
    }
    log(&format!(
        "Buckley–Leverett at {:?} cells and one time step",
        plan.buckley_leverett_fixed_dt_cells
    ));
    let buckley_leverett_fixed_dt =
        work_precision::measure_fixed_dt(&plan.buckley_leverett_fixed_dt_cells)?;
    log(&format!(
        "Q1 elasticity ({:?} cells per direction) and Darcy ({:?}) work–precision against NGSolve",
        plan.ngsolve.elasticity_levels, plan.ngsolve.darcy_levels
    ));
    let ngsolve_work_precision = ngsolve_work_precision::measure(&plan.ngsolve, &work)?;
    log(&format!(
        "two-phase manufactured case, run time against error at {:?} cells",
        plan.two_phase_levels
    ));
    let two_phase_work_precision = two_phase_work_precision::measure(&plan.two_phase_levels)?;
    let mut scaling_rows: Vec<scaling::ScalingRow> = Vec::new();
    let mut scaling_skipped = Vec::new();
    for &level in &plan.cylinder_levels {
        for mech in ["rigid", "coupled"] {
            // The last level of this mechanics measured without the monolithic LU (whose fill
            // dominates the peak where it runs, and which is capped by size anyway).
            let previous = scaling_rows
                .iter()
                .rev()
                .find(|r| r.mechanics == mech && r.lu_factor_s.is_none());
            if let Some(why) = previous.and_then(|p| scaling::memory_guard(p, level, &machine)) {
                log(&format!("cylinder level {level}, {mech}: {why}"));
                scaling_skipped.push((level, mech.to_string(), why));
                continue;
            }
            log(&format!("cylinder level {level}, {mech}"));
            scaling_rows.push(scaling::measure(
                level,
                mech,
                plan.lu_max_dofs,
                plan.newton_max_dofs,
            )?);
        }
    }
    let lu_extrapolation = scaling::extrapolate(&scaling_rows);
    log(&format!(
        "physics options of the default scenario (runs of {:e} m³)",
        plan.run_volume_m3
    ));
    let variant_rows = variants::measure(plan.run_volume_m3, &work)?;
    let _ = std::fs::remove_dir_all(&work);
    let report = PerformanceReport {
        command: if opts.quick {
            "vertebrox performance --quick".into()
        } else {
            "vertebrox performance".into()
        },
        quick: opts.quick,
        plan,
        machine,
        work_precision,
        buckley_leverett_cfl,
        buckley_leverett_fipy_at_cfl,
        buckley_leverett_fipy_at_cfl_note,
        buckley_leverett_fixed_dt,
        ngsolve_work_precision,
        two_phase_work_precision,
        scaling: scaling_rows,
        scaling_skipped,
        lu_extrapolation,
        variants: variant_rows,
        report_wall_s: t0.elapsed().as_secs_f64(),
    };
    write(&report, &opts.out_dir)?;
    Ok(report)
}

/// Write performance.json, the CSV tables, work-precision.png and performance.md into `dir`.
pub fn write(report: &PerformanceReport, dir: &Path) -> Result<()> {
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| Error::numerical("performance report", e.to_string()))?;
    vertebrox::io::write_atomic(&dir.join("performance.json"), json.as_bytes())?;
    vertebrox::io::write_atomic(
        &dir.join("scaling.csv"),
        markdown::scaling_csv(&report.scaling).as_bytes(),
    )?;
    vertebrox::io::write_atomic(
        &dir.join("variants.csv"),
        markdown::variants_csv(&report.variants).as_bytes(),
    )?;
    vertebrox::io::write_atomic(
        &dir.join("ngsolve-work-precision.csv"),
        markdown::ngsolve_work_csv(&report.ngsolve_work_precision).as_bytes(),
    )?;
    vertebrox::io::write_atomic(
        &dir.join("work-precision-points.csv"),
        markdown::work_csv(&report.work_precision).as_bytes(),
    )?;
    markdown::work_precision_figure(&report.work_precision, dir)?;
    vertebrox::io::write_atomic(
        &dir.join("performance.md"),
        markdown::render(report).as_bytes(),
    )?;
    Ok(())
}
