//! Numerical stress matrix (`vertebrox stress`): the run driver pushed to extreme rheologies,
//! relative permeabilities, flow rates, permeabilities, porosities, distorted meshes and
//! large time steps.
//!
//! Every case is the base scenario `src/stress/base.toml` (a rigid 8×2×2 column, injection
//! through x_min, free outflow at x_max) with a few `--set` overrides. A case **passes** when
//! the run completes with
//! - saturations within [0, 1] up to [`SATURATION_TOL`],
//! - a relative cement volume balance ≤ [`BALANCE_TOL`] at every step,
//! - every number of summary.json and history.csv finite, and the end time reached;
//!
//! it is a **diagnosed stop** when the run returns a numerical error whose message names the
//! step, the time and what failed, and leaves no output folder behind (the contract allows
//! this outcome). Anything else — a panic, a NaN, a bound or balance violation, an error
//! without step and time, a left-over folder — is a **failure**.

use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use vertebrox::error::{Error, Result};
use vertebrox::scenario::load::apply_override;
use vertebrox::scenario::Scenario;
use vertebrox::simulation::observables::saturation_tolerance;
use vertebrox::simulation::{self, Progress, RunOptions};

/// TOML text of the base scenario of every case.
pub const BASE_SCENARIO: &str = include_str!("base.toml");

/// Tolerance on the saturation bounds for the base scenario's Newton update tolerance 1e-8:
/// [`saturation_tolerance`]`(1e-8)` (a converged s can miss the bounded discrete solution by
/// about the last scaled update). Each case is judged with the tolerance of its own scenario.
pub const SATURATION_TOL: f64 = 1e-7;

/// Tolerance on the relative cement volume balance (the contract).
pub const BALANCE_TOL: f64 = 1e-10;

/// One run of the matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct StressCase {
    /// Unique name (also the folder of its results).
    pub name: String,
    /// What is being stressed (`viscosity-ratio`, `lambda-bc`, …).
    pub group: &'static str,
    /// Readable parameter description, e.g. `μ_res/μ_cem = 1e-7`.
    pub label: String,
    /// `key=value` overrides of the base scenario.
    pub overrides: Vec<String>,
}

/// Outcome of one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Completed within bounds and balance.
    Pass,
    /// Stopped with a diagnostic naming step, time and cause.
    DiagnosedStop,
    /// Panic, NaN, violated bound or balance, or an undiagnosed error.
    Fail,
}

/// Result of one case (one entry of `stress.json`).
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// Stressed quantity.
    pub group: String,
    /// Readable parameters.
    pub label: String,
    /// Overrides of the base scenario (key → value).
    pub parameters: BTreeMap<String, String>,
    /// Outcome.
    pub outcome: Outcome,
    /// Why it failed or stopped (empty for a pass).
    pub diagnostic: String,
    /// Accepted time steps (0 if it did not complete).
    pub steps: usize,
    /// Rejected attempts.
    pub rejected_steps: usize,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Wall time of the case \[s\].
    pub wall_seconds: f64,
    /// End time reached \[s\] (completed runs).
    pub t_end_s: Option<f64>,
    /// Smallest marrow/resident saturation over vertices and steps.
    pub min_saturation: Option<f64>,
    /// Largest one.
    pub max_saturation: Option<f64>,
    /// Largest relative volume-balance error over the steps.
    pub volume_balance_rel_error: Option<f64>,
    /// Final injection force \[N\].
    pub final_injection_force_n: Option<f64>,
}

/// The whole matrix (`stress.json`).
#[derive(Debug, Clone, Serialize)]
pub struct StressReport {
    /// `quick` or `full`.
    pub matrix: String,
    /// Base scenario TOML the overrides apply to.
    pub base_scenario: String,
    /// Saturation tolerance used.
    pub saturation_tol: f64,
    /// Balance tolerance used.
    pub balance_tol: f64,
    /// Cases that passed.
    pub passed: usize,
    /// Cases that stopped with a diagnostic.
    pub diagnosed_stops: usize,
    /// Cases that failed.
    pub failed: usize,
    /// Total wall time \[s\].
    pub wall_seconds: f64,
    /// Every case.
    pub runs: Vec<CaseResult>,
}

fn case(name: &str, group: &'static str, label: String, overrides: &[String]) -> StressCase {
    StressCase {
        name: name.to_string(),
        group,
        label,
        overrides: overrides.to_vec(),
    }
}

/// Time-step overrides for an injection of duration `t_end` \[s\]: start at t_end/50, at most
/// t_end/10 per step (so every case takes a similar number of steps).
fn steps_for(t_end: f64) -> Vec<String> {
    vec![
        format!("time.dt_initial_s={:e}", t_end / 50.0),
        format!("time.dt_max_s={:e}", t_end / 10.0),
    ]
}

/// The cases: one parameter at a time around the base (extremes only with `quick`), then
/// combinations of extremes (full matrix only).
pub fn matrix(quick: bool) -> Vec<StressCase> {
    let mut cases = Vec::new();
    let mu_cement = 100.0; // base cement viscosity [Pa s]
    let ratios: &[f64] = if quick {
        &[1e-7, 1e-3, 1.0, 1e3]
    } else {
        &[1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3]
    };
    for &r in ratios {
        cases.push(case(
            &format!("ratio-{r:e}"),
            "viscosity-ratio",
            format!("μ_res/μ_cem = {r:e}"),
            &[format!("resident.mu0_pa_s={:e}", mu_cement * r)],
        ));
    }
    let lambdas: &[f64] = if quick {
        &[0.1, 10.0]
    } else {
        &[0.1, 0.3, 1.0, 3.0, 10.0]
    };
    for &l in lambdas {
        cases.push(case(
            &format!("lambda-bc-{l}"),
            "lambda-bc",
            format!("λ_bc = {l}"),
            &[format!("relative_permeability.lambda_bc={l:?}")],
        ));
    }
    // Flow rate [ml/s]; injected volume 0.2 ml, so t_end = 0.2 / rate.
    let rates: &[f64] = if quick {
        &[0.01, 2.0]
    } else {
        &[0.01, 0.1, 0.4, 1.0, 2.0]
    };
    for &q in rates {
        let mut o = vec![format!("injection.rate_m3_per_s={:e}", q * 1e-6)];
        o.extend(steps_for(0.2 / q));
        cases.push(case(
            &format!("rate-{q}ml-s"),
            "flow-rate",
            format!("Q = {q} ml/s"),
            &o,
        ));
    }
    let perms: &[f64] = if quick {
        &[1e-12, 1e-7]
    } else {
        &[1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7]
    };
    for &k in perms {
        cases.push(case(
            &format!("permeability-{k:e}"),
            "permeability",
            format!("K = {k:e} m²"),
            &[format!("skeleton.permeability_m2={k:e}")],
        ));
    }
    let poros: &[f64] = if quick {
        &[0.3, 0.98]
    } else {
        &[0.3, 0.5, 0.7, 0.92, 0.98]
    };
    for &n in poros {
        cases.push(case(
            &format!("porosity-{n}"),
            "porosity",
            format!("n_0 = {n}"),
            &[format!("skeleton.porosity={n:?}")],
        ));
    }
    let distorted = |d: f64, seed: u64| {
        vec![
            "mesh.cells=[8, 3, 3]".to_string(),
            format!("mesh.distortion={d:?}"),
            format!("mesh.seed={seed}"),
        ]
    };
    let seeds: &[u64] = if quick { &[1] } else { &[1, 2, 3] };
    for &seed in seeds {
        cases.push(case(
            &format!("distorted-0.2-seed{seed}"),
            "distorted-mesh",
            format!("8×3×3, interior vertices moved up to 0.2 h (seed {seed})"),
            &distorted(0.2, seed),
        ));
    }
    // Elongated cells: aspect ratio 40 (0.02 m / 8 cells along x vs. 0.0625 mm across).
    cases.push(case(
        "aspect-40",
        "distorted-mesh",
        "8×2×2 cells of aspect ratio 40".into(),
        &[
            "mesh.size_m=[0.02, 1.25e-4, 1.25e-4]".into(),
            "injection.volume_m3=1.25e-10".into(),
            "injection.rate_m3_per_s=2.5e-10".into(),
        ],
    ));
    // Large maximum step: the whole injection in one step, or steps growing ×2 up to t_end.
    cases.push(case(
        "dt-one-step",
        "large-dt",
        "dt_initial = dt_max = t_end = 0.5 s".into(),
        &["time.dt_initial_s=0.5".into(), "time.dt_max_s=0.5".into()],
    ));
    if !quick {
        cases.push(case(
            "dt-growth-2",
            "large-dt",
            "dt_max = t_end, growth 2".into(),
            &["time.dt_max_s=0.5".into(), "time.growth=2.0".into()],
        ));
    }
    // Shear-thinning PMMA cement (Carreau, Cannella upscaling) displacing air.
    cases.push(case(
        "carreau-cement-air",
        "rheology",
        "Carreau cement (μ_0 = 1930 Pa s, n = 0.3) into air (1.8e-5 Pa s)".into(),
        &[
            "cement.mu0_pa_s=1930.0".into(),
            "cement.mu_inf_pa_s=1.93".into(),
            "cement.lambda_s=1.38".into(),
            "cement.n=0.3".into(),
            "cement.upscaling={ model = \"cannella\" }".into(),
            "resident.mu0_pa_s=1.8e-5".into(),
        ],
    ));
    cases.push(case(
        "coupled-mechanics",
        "mechanics",
        "elastic skeleton (bone Lamé parameters), clamped at x_max".into(),
        &[
            "mechanics=\"coupled\"".into(),
            "skeleton.lame_mu_pa=3.85e9".into(),
            "skeleton.lame_lambda_pa=5.77e9".into(),
        ],
    ));
    // Beyond breakthrough: 1.5 pore volumes, so cement leaves through x_max.
    cases.push(case(
        "breakthrough-1.5pv",
        "outflow",
        "1.5 pore volumes, μ_res/μ_cem = 1e-7, λ_bc = 0.1, dt_max = t_end".into(),
        &[
            "injection.volume_m3=0.7e-6".into(),
            format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
            "relative_permeability.lambda_bc=0.1".into(),
            "time.dt_max_s=1.75".into(),
        ],
    ));
    cases.push(case(
        "carreau-hp-air-rate2-dt-tend",
        "rheology",
        "Carreau cement (Hirasaki–Pope) into air, Q = 2 ml/s, 1.5 pore volumes, dt = t_end".into(),
        &[
            "cement.mu0_pa_s=1930.0".into(),
            "cement.mu_inf_pa_s=1.93".into(),
            "cement.lambda_s=1.38".into(),
            "cement.n=0.3".into(),
            "cement.upscaling={ model = \"hirasaki-pope\" }".into(),
            "resident.mu0_pa_s=1.8e-5".into(),
            "injection.rate_m3_per_s=2e-6".into(),
            "injection.volume_m3=0.7e-6".into(),
            "time.dt_initial_s=0.35".into(),
            "time.dt_max_s=0.35".into(),
        ],
    ));
    // A soft skeleton (μ_L = λ_L = 1e8 Pa) deformed by a fast injection of cement into a
    // thin resident fluid.
    cases.push(case(
        "soft-skeleton-coupled",
        "mechanics",
        "elastic skeleton μ_L = λ_L = 1e8 Pa, μ_res/μ_cem = 1e-7, Q = 2 ml/s".into(),
        &[
            "mechanics=\"coupled\"".into(),
            "skeleton.lame_mu_pa=1e8".into(),
            "skeleton.lame_lambda_pa=1e8".into(),
            format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
            "injection.rate_m3_per_s=2e-6".into(),
            "time.dt_max_s=0.1".into(),
        ],
    ));
    // A run that cannot be completed (Newton limited to 2 iterations, dt_min = 0.05 s): it
    // must stop with a diagnostic and leave no folder.
    cases.push(case(
        "forced-newton-failure",
        "diagnostics",
        "Newton ≤ 2 iterations, dt_min = 0.05 s, μ_res/μ_cem = 1e-7".into(),
        &[
            "newton.max_iterations=2".into(),
            "time.dt_min_s=0.05".into(),
            "time.dt_initial_s=0.5".into(),
            "time.dt_max_s=0.5".into(),
            format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
        ],
    ));
    if !quick {
        cases.push(case(
            "carreau-resident",
            "rheology",
            "shear-thinning resident (Carreau μ_0 = 10, μ_∞ = 0.01 Pa s, n = 0.4, Cannella)".into(),
            &[
                "resident.mu0_pa_s=10.0".into(),
                "resident.mu_inf_pa_s=0.01".into(),
                "resident.lambda_s=1.0".into(),
                "resident.n=0.4".into(),
                "resident.upscaling={ model = \"cannella\" }".into(),
            ],
        ));
        cases.push(case(
            "refined-distorted-0.24",
            "distorted-mesh",
            "16×4×4, distortion 0.24 h, μ_res/μ_cem = 1e-7, λ_bc = 0.1, dt_max = t_end".into(),
            &[
                "mesh.cells=[16, 4, 4]".into(),
                "mesh.distortion=0.24".into(),
                "mesh.seed=7".into(),
                format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
                "relative_permeability.lambda_bc=0.1".into(),
                "time.dt_max_s=0.5".into(),
            ],
        ));
        cases.push(case(
            "soft-skeleton-single-phase",
            "mechanics",
            "single-phase cement, elastic skeleton μ_L = λ_L = 1e4 Pa".into(),
            &[
                "mechanics=\"coupled\"".into(),
                "phases=\"single-phase\"".into(),
                "skeleton.lame_mu_pa=1e4".into(),
                "skeleton.lame_lambda_pa=1e4".into(),
            ],
        ));
        cases.push(case(
            "cylinder-rigid",
            "geometry",
            "benchmark cylinder (2560 cells), rigid, Newtonian cement 100 Pa s into air, 0.1 ml"
                .into(),
            &[
                "mesh={ kind = \"cylinder\", level = 0 }".into(),
                "injection.tag=\"inlet\"".into(),
                "injection.volume_m3=1e-7".into(),
                "boundary.outlet_tags=[\"outer_side\", \"top\", \"bottom\"]".into(),
                "boundary.clamped_tags=[\"cannula_wall\"]".into(),
                "resident.mu0_pa_s=1.8e-5".into(),
            ],
        ));
        cases.push(case(
            "single-phase",
            "phases",
            "single-phase cement".into(),
            &["phases=\"single-phase\"".into()],
        ));
        cases.push(case(
            "corner-ratio1e-7-lambda0.1-dt",
            "corner",
            "μ_res/μ_cem = 1e-7, λ_bc = 0.1, dt_max = t_end".into(),
            &[
                format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
                "relative_permeability.lambda_bc=0.1".into(),
                "time.dt_max_s=0.5".into(),
            ],
        ));
        cases.push(case(
            "corner-ratio1e3-lambda10-rate2",
            "corner",
            "μ_res/μ_cem = 1e3, λ_bc = 10, Q = 2 ml/s".into(),
            &[
                format!("resident.mu0_pa_s={:e}", mu_cement * 1e3),
                "relative_permeability.lambda_bc=10.0".into(),
                "injection.rate_m3_per_s=2e-6".into(),
                "time.dt_initial_s=0.002".into(),
                "time.dt_max_s=0.01".into(),
            ],
        ));
        cases.push(case(
            "corner-K1e-12-n0.3-rate2-ratio1e-7",
            "corner",
            "K = 1e-12 m², n_0 = 0.3, Q = 2 ml/s, μ_res/μ_cem = 1e-7".into(),
            &[
                "skeleton.permeability_m2=1e-12".into(),
                "skeleton.porosity=0.3".into(),
                "injection.rate_m3_per_s=2e-6".into(),
                format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7),
                "time.dt_initial_s=0.002".into(),
                "time.dt_max_s=0.01".into(),
            ],
        ));
        let mut o = distorted(0.2, 4);
        o.push(format!("resident.mu0_pa_s={:e}", mu_cement * 1e-7));
        o.push("relative_permeability.lambda_bc=0.1".into());
        cases.push(case(
            "corner-distorted-ratio1e-7-lambda0.1",
            "corner",
            "distorted 8×3×3 (0.2 h), μ_res/μ_cem = 1e-7, λ_bc = 0.1".into(),
            &o,
        ));
        let mut o = distorted(0.2, 5);
        o.extend([
            "cement.mu0_pa_s=1930.0".into(),
            "cement.mu_inf_pa_s=1.93".into(),
            "cement.lambda_s=1.38".into(),
            "cement.n=0.3".into(),
            "cement.upscaling={ model = \"average-viscosity\", r_char_m = 0.32e-3 }".into(),
            "resident.mu0_pa_s=1.8e-5".into(),
            "injection.rate_m3_per_s=2e-6".into(),
            "time.dt_initial_s=0.002".into(),
            "time.dt_max_s=0.1".into(),
        ]);
        cases.push(case(
            "corner-distorted-carreau-air-rate2",
            "corner",
            "distorted 8×3×3, Carreau cement (average viscosity) into air, Q = 2 ml/s, dt_max = t_end"
                .into(),
            &o,
        ));
    }
    cases
}

/// The scenario of a case (base + overrides).
pub fn scenario_of(case: &StressCase) -> Result<Scenario> {
    let mut table: toml::Table = BASE_SCENARIO
        .parse()
        .map_err(|e: toml::de::Error| Error::numerical("stress base scenario", e.to_string()))?;
    table.insert("name".into(), toml::Value::String(case.name.clone()));
    for o in &case.overrides {
        apply_override(&mut table, o)?;
    }
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| Error::invalid("stress case", &case.name, e.to_string()))
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".into()
    }
}

/// Every numeric token of a CSV text is a finite number.
fn csv_all_finite(text: &str) -> std::result::Result<(), String> {
    for (i, line) in text.lines().enumerate().skip(1) {
        for tok in line.split(',') {
            match tok.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => {}
                _ => return Err(format!("history.csv line {}: value '{tok}'", i + 1)),
            }
        }
    }
    Ok(())
}

/// Run one case, writing its results to `runs_dir/NAME`, and judge it.
pub fn run_case(case: &StressCase, runs_dir: &Path) -> CaseResult {
    let wall = Instant::now();
    let parameters: BTreeMap<String, String> = case
        .overrides
        .iter()
        .filter_map(|o| o.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let mut res = CaseResult {
        name: case.name.clone(),
        group: case.group.to_string(),
        label: case.label.clone(),
        parameters,
        outcome: Outcome::Fail,
        diagnostic: String::new(),
        steps: 0,
        rejected_steps: 0,
        newton_iterations: 0,
        wall_seconds: 0.0,
        t_end_s: None,
        min_saturation: None,
        max_saturation: None,
        volume_balance_rel_error: None,
        final_injection_force_n: None,
    };
    let out = runs_dir.join(&case.name);
    let outcome = scenario_of(case).map(|sc| {
        let t_expected = sc.injection.volume_m3 / sc.injection.rate_m3_per_s;
        let newton_update_tol = sc.newton.update_tol;
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            simulation::run(
                &sc,
                None,
                &RunOptions {
                    out_dir: out.clone(),
                    progress: Progress::Quiet,
                },
            )
        }));
        (t_expected, newton_update_tol, r)
    });
    res.wall_seconds = wall.elapsed().as_secs_f64();
    let (t_expected, newton_update_tol, run) = match outcome {
        Ok(v) => v,
        Err(e) => {
            res.diagnostic = format!("case does not build a scenario: {e}");
            return res;
        }
    };
    match run {
        Err(p) => {
            res.diagnostic = format!("panic: {}", panic_message(p.as_ref()));
        }
        Ok(Err(e)) => {
            let msg = e.to_string();
            let left_over = out.exists() || left_over_staging(runs_dir, &case.name);
            let names_step_time = msg.contains("step") && msg.contains("t = ");
            if matches!(e, Error::Numerical { .. }) && names_step_time && !left_over {
                res.outcome = Outcome::DiagnosedStop;
                res.diagnostic = msg;
            } else if left_over {
                res.diagnostic = format!("stopped but left an output folder behind: {msg}");
            } else {
                res.diagnostic = format!("error without step and time: {msg}");
            }
        }
        Ok(Ok(s)) => {
            res.steps = s.time_steps;
            res.rejected_steps = s.rejected_steps;
            res.newton_iterations = s.newton_iterations;
            res.t_end_s = Some(s.t_end_s);
            res.min_saturation = Some(s.min_saturation);
            res.max_saturation = Some(s.max_saturation);
            res.volume_balance_rel_error = Some(s.volume_balance_rel_error);
            res.final_injection_force_n = Some(s.final_injection_force_n);
            let mut problems = Vec::new();
            let json = serde_json::to_value(&s).unwrap_or_default();
            if let Some(obj) = json.as_object() {
                for (k, v) in obj {
                    if let Some(f) = v.as_f64() {
                        if !f.is_finite() {
                            problems.push(format!("summary {k} = {f}"));
                        }
                    } else if v.is_null() {
                        problems.push(format!("summary {k} is null (non-finite)"));
                    }
                }
            }
            match std::fs::read_to_string(out.join("history.csv")) {
                Ok(t) => {
                    if let Err(m) = csv_all_finite(&t) {
                        problems.push(m);
                    }
                }
                Err(e) => problems.push(format!("history.csv unreadable: {e}")),
            }
            let s_tol = saturation_tolerance(newton_update_tol);
            if !(s.min_saturation >= -s_tol && s.max_saturation <= 1.0 + s_tol) {
                problems.push(format!(
                    "saturation outside [0, 1]: [{:e}, {:e}] (tolerance {s_tol:e})",
                    s.min_saturation, s.max_saturation
                ));
            }
            if s.volume_balance_rel_error.is_nan() || s.volume_balance_rel_error > BALANCE_TOL {
                problems.push(format!(
                    "volume balance {:e} > {BALANCE_TOL:e}",
                    s.volume_balance_rel_error
                ));
            }
            let dt_end = (s.t_end_s - t_expected).abs();
            if dt_end.is_nan() || dt_end > 1e-9 * t_expected {
                problems.push(format!("end time {} s, expected {t_expected} s", s.t_end_s));
            }
            if problems.is_empty() {
                res.outcome = Outcome::Pass;
            } else {
                res.diagnostic = problems.join("; ");
            }
        }
    }
    res
}

fn left_over_staging(dir: &Path, name: &str) -> bool {
    let prefix = format!(".{name}.partial-");
    std::fs::read_dir(dir)
        .map(|it| {
            it.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        })
        .unwrap_or(false)
}

/// Markdown pass table of a report.
pub fn markdown_table(r: &StressReport) -> String {
    let mut s = format!(
        "Stress matrix ({}): {} passed, {} stopped with a diagnostic, {} failed ({:.1} s wall).\n\n",
        r.matrix, r.passed, r.diagnosed_stops, r.failed, r.wall_seconds
    );
    s.push_str("| case | parameters | outcome | steps (rejected) | Newton | s range | balance | wall [s] | diagnostic |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for c in &r.runs {
        let outcome = match c.outcome {
            Outcome::Pass => "pass",
            Outcome::DiagnosedStop => "stop (diagnosed)",
            Outcome::Fail => "**FAIL**",
        };
        let srange = match (c.min_saturation, c.max_saturation) {
            (Some(a), Some(b)) => format!("[{a:.3e}, {b:.6}]"),
            _ => "–".into(),
        };
        let bal = c
            .volume_balance_rel_error
            .map(|b| format!("{b:.1e}"))
            .unwrap_or_else(|| "–".into());
        s.push_str(&format!(
            "| {} | {} | {} | {} ({}) | {} | {} | {} | {:.2} | {} |\n",
            c.name,
            c.label,
            outcome,
            c.steps,
            c.rejected_steps,
            c.newton_iterations,
            srange,
            bal,
            c.wall_seconds,
            c.diagnostic.replace('|', "\\|")
        ));
    }
    s
}

/// Run the matrix into `out` (`out/runs/NAME/` per case, `out/stress.json`, `out/stress.md`).
/// `log`: one line per case on stderr.
pub fn run_matrix(quick: bool, out: &Path, log: bool) -> Result<StressReport> {
    let wall = Instant::now();
    let runs_dir = out.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(|e| Error::Io {
        path: runs_dir.clone(),
        source: e,
    })?;
    let cases = matrix(quick);
    let mut runs = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        let r = run_case(c, &runs_dir);
        if log {
            logln!(
                "[{:2}/{}] {:40} {:16} {:4} steps {:7.2} s  {}",
                i + 1,
                cases.len(),
                r.name,
                format!("{:?}", r.outcome),
                r.steps,
                r.wall_seconds,
                r.diagnostic
            );
        }
        runs.push(r);
    }
    let count = |o: Outcome| runs.iter().filter(|r| r.outcome == o).count();
    let report = StressReport {
        matrix: if quick { "quick" } else { "full" }.into(),
        base_scenario: BASE_SCENARIO.into(),
        saturation_tol: SATURATION_TOL,
        balance_tol: BALANCE_TOL,
        passed: count(Outcome::Pass),
        diagnosed_stops: count(Outcome::DiagnosedStop),
        failed: count(Outcome::Fail),
        wall_seconds: wall.elapsed().as_secs_f64(),
        runs,
    };
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::numerical("stress report", e.to_string()))?;
    vertebrox::io::atomic::write_atomic(&out.join("stress.json"), json.as_bytes())?;
    vertebrox::io::atomic::write_atomic(
        &out.join("stress.md"),
        markdown_table(&report).as_bytes(),
    )?;
    Ok(report)
}
