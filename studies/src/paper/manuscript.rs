//! Figures, `REPORT.md` and the manuscript draft `paper.md`, generated from the runs and the
//! findings (no number in them is typed by hand).

use super::device_study;
use super::figure::{write_figure, Panel, Series};
use super::findings::{fmt, Findings, Verdict};
use super::run_data::{profile_x, profile_z, read_snapshot, Snapshot};
use super::run_set::{self, lbc_id};
use super::RunResult;
use std::collections::BTreeMap;
use std::path::Path;
use vertebrox::error::{Error, Result};
use vertebrox::physics::upscaling::{PoreState, UpscalingModel};

fn label(model: &str) -> &str {
    match model {
        "cannella" => "Cannella",
        "hirasaki-pope" => "Hirasaki-Pope",
        "avg-a" => "average viscosity A",
        "avg-b" => "average viscosity B",
        "avg-c" => "average viscosity C",
        m => m,
    }
}

fn curve(r: &RunResult, f: impl Fn(&super::run_data::HistoryPoint) -> f64) -> Vec<(f64, f64)> {
    r.history.iter().map(|h| (h.t_s, f(h))).collect()
}

/// Points of a profile along a line through the injection point: vertices within a tolerance
/// of the line, the tolerance growing (1 µm … 5 mm) until the vertices found lie at 4 or more distinct
/// positions along it (a 1-cell-thick column has no line across its thickness: empty).
fn profile(s: &Snapshot, origin: [f64; 3], along_z: bool) -> Vec<(f64, f64)> {
    for tol in [1e-6, 1e-4, 5e-4, 1e-3, 2.5e-3, 5e-3] {
        let p = if along_z {
            profile_z(s, origin, tol)
        } else {
            profile_x(s, origin, tol)
        };
        let mut xs: Vec<f64> = p.iter().map(|q| (q.0 * 1e7).round()).collect();
        xs.dedup();
        if xs.len() >= 4 {
            return p.into_iter().map(|(x, v)| (x * 1e3, v)).collect();
        }
    }
    vec![]
}

/// A generated figure: file stem and caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem under `figures/`.
    pub name: String,
    /// Caption.
    pub caption: String,
}

/// Draw every figure whose runs are present; returns the list written.
pub fn figures(
    runs: &BTreeMap<String, RunResult>,
    f: &Findings,
    dir: &Path,
) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    // Benchmark forces.
    for (rate, rl) in [("q04", "0.4 ml/s"), ("q01", "0.1 ml/s")] {
        let mut pf = Vec::new();
        let mut pi = Vec::new();
        let mut pd = Vec::new();
        for (m, _, _) in run_set::benchmark_models() {
            if let Some(r) = runs.get(&format!("bench-{rate}-{m}")) {
                pf.push(Series::line(label(m), curve(r, |h| h.injection_force_n)));
                pi.push(Series::line(
                    label(m),
                    curve(r, |h| h.inlet_pressure_pa * 1e-3),
                ));
                pd.push(Series::line(
                    label(m),
                    curve(r, |h| h.device_pressure_pa * 1e-3),
                ));
            }
        }
        if pf.is_empty() {
            continue;
        }
        let name = format!("bench_force_{rate}");
        write_figure(
            dir,
            &name,
            &format!("Air-filled foam, {rl}: injection force and its two parts"),
            &[
                Panel {
                    title: "injection force F".into(),
                    x_label: "t [s]".into(),
                    y_label: "F [N]".into(),
                    series: pf,
                },
                Panel {
                    title: "mean pore pressure on the inlet".into(),
                    x_label: "t [s]".into(),
                    y_label: "p_inlet [kPa]".into(),
                    series: pi,
                },
                Panel {
                    title: "cannula pressure loss".into(),
                    x_label: "t [s]".into(),
                    y_label: "Δp_device [kPa]".into(),
                    series: pd,
                },
            ],
            3,
        )?;
        out.push(Figure {
            name,
            caption: format!("Air-filled foam at {rl}, each upscaling model: F = A_plunger (p_inlet + Δp_device) against time, and the two pressures separately."),
        });
    }
    // Saturation snapshots of the foam run.
    for id in ["bench-q04-cannella", "bench-q04-avg-a"] {
        let Some(r) = runs.get(id) else { continue };
        let mut px = Vec::new();
        let mut pz = Vec::new();
        for (t, p) in &r.snapshots {
            if *t <= 0.0 {
                continue;
            }
            let s = read_snapshot(p)?;
            px.push(Series::line(
                format!("t = {} s", fmt(*t)),
                profile(&s, r.injection_point_m, false),
            ));
            pz.push(Series::line(
                format!("t = {} s", fmt(*t)),
                profile(&s, r.injection_point_m, true),
            ));
        }
        let keep = |v: Vec<Series>| -> Vec<Series> {
            let n = v.len();
            let step = n.div_ceil(5).max(1);
            v.into_iter()
                .enumerate()
                .filter(|(i, _)| i % step == step - 1 || *i + 1 == n)
                .map(|(_, s)| s)
                .collect()
        };
        let (px, pz) = (keep(px), keep(pz));
        if px.is_empty() {
            continue;
        }
        let name = format!("saturation_{id}");
        let mut panels = vec![Panel {
            title: "along x through the injection point".into(),
            x_label: "x − x_tip [mm]".into(),
            y_label: "s^C [-]".into(),
            series: px,
        }];
        if pz.iter().any(|s| !s.points.is_empty()) {
            panels.push(Panel {
                title: "along the axis through the injection point".into(),
                x_label: "z − z_tip [mm]".into(),
                y_label: "s^C [-]".into(),
                series: pz,
            });
        }
        let cols = panels.len();
        write_figure(
            dir,
            &name,
            &format!("Cement saturation snapshots, {id}"),
            &panels,
            cols,
        )?;
        out.push(Figure { name, caption: format!("Cement saturation along two lines through the injection point at several times ({id}); s^C = 1 behind a front one or two cells wide.") });
    }
    // Rheology fit.
    {
        let d = vertebrox::scenario::schema::DeviceSpec::default();
        let pipe = vertebrox::physics::tube_flow::Pipe::new(
            d.cannula_inner_diameter_m / 2.0,
            d.cannula_length_m,
        )?;
        let published = device_study::published_cement()?;
        let fitted = vertebrox::physics::carreau::Carreau::new(
            1930.0,
            1.93,
            f.rheology.lambda_s,
            f.rheology.n,
        )?;
        let qs: Vec<f64> = (1..=50).map(|k| 0.01e-6 * k as f64).collect();
        let pc = |c: &vertebrox::physics::carreau::Carreau| -> Result<Vec<(f64, f64)>> {
            qs.iter()
                .map(|&q| Ok((q * 1e6, pipe.pressure_drop(c, q)? * 1e-6)))
                .collect()
        };
        write_figure(
            dir,
            "rheology_fit",
            "Carreau tube flow through the assumed cannula (2.39 mm × 120 mm)",
            &[Panel {
                title: "pressure loss against flow rate".into(),
                x_label: "Q [ml/s]".into(),
                y_label: "Δp [MPa]".into(),
                series: vec![
                    Series::line("published law (1.38 s, 0.30)", pc(&published)?),
                    Series::line(
                        format!(
                            "fitted law ({} s, {})",
                            fmt(f.rheology.lambda_s),
                            fmt(f.rheology.n)
                        ),
                        pc(&fitted)?,
                    ),
                    Series::points(
                        "fit data",
                        vec![
                            (0.1, f.rheology.dp_q01_pa * 1e-6),
                            (0.4, f.rheology.dp_q04_pa * 1e-6),
                        ],
                    ),
                ],
            }],
            1,
        )?;
        out.push(Figure { name: "rheology_fit".into(), caption: "The rheology fit: pressures generated from the published law at 0.1 and 0.4 ml/s and the law fitted to them.".into() });
    }
    // Device sensitivity.
    {
        let mut panels = Vec::new();
        for (q, rl) in [(4e-7, "0.4 ml/s"), (1e-7, "0.1 ml/s")] {
            let series = device_study::device_sweep(q)?
                .into_iter()
                .map(|(l, pts)| {
                    Series::marked(
                        format!("L = {} mm", fmt(l * 1e3)),
                        pts.into_iter().map(|(d, fo)| (d * 1e3, fo)).collect(),
                    )
                })
                .collect();
            panels.push(Panel {
                title: format!("device force at {rl}"),
                x_label: "cannula inner diameter [mm]".into(),
                y_label: "A_plunger Δp_device [N]".into(),
                series,
            });
        }
        write_figure(
            dir,
            "device_sensitivity",
            "Sensitivity of the device part of the force to the assumed cannula (plunger 9 mm)",
            &panels,
            2,
        )?;
        out.push(Figure { name: "device_sensitivity".into(), caption: "Device part of the injection force against the cannula inner diameter for three lengths (closed-form Carreau tube flow).".into() });
    }
    // Marrow study.
    {
        let mut panels = Vec::new();
        for (kind, values, sym) in [
            ("newtonian", &run_set::MARROW_NEWTONIAN_PA_S[..], "μ_M"),
            ("carreau", &run_set::MARROW_CARREAU_PA_S[..], "μ_0"),
        ] {
            let mut pf = Vec::new();
            let mut pp = Vec::new();
            for mu in values {
                if let Some(r) = runs.get(&format!("marrow-{kind}-mu{mu}")) {
                    pf.push(Series::line(
                        format!("{sym} = {mu} Pa s"),
                        curve(r, |h| h.injection_force_n),
                    ));
                    pp.push(Series::line(
                        format!("{sym} = {mu} Pa s"),
                        curve(r, |h| h.inlet_pressure_pa * 1e-3),
                    ));
                }
            }
            if !pf.is_empty() {
                panels.push(Panel {
                    title: format!("{kind} marrow: force"),
                    x_label: "t [s]".into(),
                    y_label: "F [N]".into(),
                    series: pf,
                });
                panels.push(Panel {
                    title: format!("{kind} marrow: inlet pore pressure"),
                    x_label: "t [s]".into(),
                    y_label: "p_inlet [kPa]".into(),
                    series: pp,
                });
            }
        }
        if !panels.is_empty() {
            write_figure(
                dir,
                "marrow_force",
                "Bone with marrow, Cannella cement, 0.4 ml/s: injection force",
                &panels,
                2,
            )?;
            out.push(Figure { name: "marrow_force".into(), caption: "Injection force and inlet pore pressure against time for Newtonian and Carreau marrow of several viscosities (the device part of F is constant in time).".into() });
        }
        let metric =
            |kind: &str, g: &dyn Fn(&super::run_data::CloudMetrics) -> f64| -> Vec<(f64, f64)> {
                f.marrow
                    .iter()
                    .filter(|m| m.kind == kind)
                    .filter_map(|m| m.cloud.map(|c| (m.mu0_pa_s.log10(), g(&c))))
                    .collect()
            };
        let mk = |t: &str, y: &str, g: &dyn Fn(&super::run_data::CloudMetrics) -> f64| Panel {
            title: t.into(),
            x_label: "log10 marrow viscosity μ_M (μ_0) [Pa s]".into(),
            y_label: y.into(),
            series: vec![
                Series::marked("Newtonian", metric("newtonian", g)),
                Series::marked("Carreau", metric("carreau", g)),
            ],
        };
        if f.marrow.iter().any(|m| m.cloud.is_some()) {
            write_figure(
                dir,
                "marrow_cloud",
                "Bone with marrow: cement cloud at the end of injection",
                &[
                    mk(
                        "filling ratio (cement / pore volume reached)",
                        "filling ratio [-]",
                        &|c| c.filling_ratio,
                    ),
                    mk(
                        "farthest reach from the tip (s^C > 0.01)",
                        "reach [mm]",
                        &|c| c.reach_m * 1e3,
                    ),
                    mk("bulk volume with s^C > 0.9", "volume [ml]", &|c| {
                        c.saturated_volume_m3 * 1e6
                    }),
                ],
                3,
            )?;
            out.push(Figure { name: "marrow_cloud".into(), caption: "Cloud metrics against marrow viscosity: filling ratio (1 = compact and saturated), farthest reach, saturated volume.".into() });
        }
    }
    // Sweeps.
    {
        let pts = |p: &str, tr: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            f.sweeps
                .iter()
                .filter(|s| s.parameter == p)
                .map(|s| (tr(s.value), s.end_force_n))
                .collect()
        };
        if f.sweeps.len() >= 2 {
            write_figure(
                dir,
                "sweeps",
                "Bone with marrow (1 Pa s): end force against one parameter at a time",
                &[
                    Panel {
                        title: "permeability".into(),
                        x_label: "log10 K [m²]".into(),
                        y_label: "F_end [N]".into(),
                        series: vec![Series::marked("", pts("perm", &|v| v.log10()))],
                    },
                    Panel {
                        title: "porosity".into(),
                        x_label: "n^F [-]".into(),
                        y_label: "F_end [N]".into(),
                        series: vec![Series::marked("", pts("poro", &|v| v))],
                    },
                    Panel {
                        title: "Brooks–Corey uniformity".into(),
                        x_label: "λ_bc [-]".into(),
                        y_label: "F_end [N]".into(),
                        series: vec![Series::marked("", pts("lbc", &|v| v))],
                    },
                ],
                3,
            )?;
            out.push(Figure { name: "sweeps".into(), caption: "End force against permeability, porosity and λ_bc, one at a time around the base case.".into() });
        }
    }
    // λ_bc study.
    {
        let mut panels = Vec::new();
        for (mu, ml) in [("1e3", "1e3"), ("1e-5", "1e-5")] {
            let mut force = Vec::new();
            let mut prof = Vec::new();
            for l in run_set::LAMBDA_BC {
                if let Some(r) = runs.get(&lbc_id(mu, l)) {
                    force.push(Series::line(
                        format!("λ_bc = {l}"),
                        curve(r, |h| h.injection_force_n),
                    ));
                    if let Some(s) = r.last_snapshot()? {
                        prof.push(Series::line(
                            format!("λ_bc = {l}"),
                            profile(&s, r.injection_point_m, false),
                        ));
                    }
                }
            }
            if !force.is_empty() {
                panels.push(Panel {
                    title: format!("force, marrow {ml} Pa s"),
                    x_label: "t [s]".into(),
                    y_label: "F [N]".into(),
                    series: force,
                });
                panels.push(Panel {
                    title: format!("s^C along x at the end, marrow {ml} Pa s"),
                    x_label: "x − x_tip [mm]".into(),
                    y_label: "s^C [-]".into(),
                    series: prof,
                });
            }
        }
        if !panels.is_empty() {
            write_figure(dir, "lbc_study", "Brooks–Corey λ_bc with marrow more (1e3 Pa s) and less (1e-5 Pa s) viscous than the cement", &panels, 2)?;
            out.push(Figure { name: "lbc_study".into(), caption: "Force and final cement saturation along x through the injection point for several λ_bc.".into() });
        }
    }
    Ok(out)
}

/// Effective cement viscosity of each upscaling model at a seepage velocity (n^β = 0.92,
/// k_r = 1, K = 2.1e-9 m²); |∇p| for variant C from the Darcy law by fixed-point iteration.
pub fn effective_viscosities(w_m_per_s: f64) -> Result<Vec<(String, f64)>> {
    let cement = device_study::published_cement()?;
    let models: Vec<(&str, UpscalingModel)> = vec![
        ("Cannella", UpscalingModel::Cannella),
        ("Hirasaki–Pope", UpscalingModel::HirasakiPope),
        ("average viscosity A", toml_model("a")?),
        ("average viscosity B", toml_model("b")?),
        ("average viscosity C", toml_model("c")?),
    ];
    let mut out = Vec::new();
    for (name, m) in models {
        let up = m.build()?;
        let (n, k) = (0.92, 2.1e-9);
        let mut mu = 10.0_f64;
        for _ in 0..200 {
            let st = PoreState {
                seepage_velocity_m_per_s: w_m_per_s,
                phase_fraction: n,
                k_r: 1.0,
                permeability_m2: k,
                grad_p_pa_per_m: mu * n * w_m_per_s / k,
            };
            let new = up.effective_viscosity(&cement, &st).mu_pa_s;
            mu = (0.5 * (mu.ln() + new.ln())).exp();
        }
        out.push((name.to_string(), mu));
    }
    Ok(out)
}

fn toml_model(v: &str) -> Result<UpscalingModel> {
    toml::from_str(&format!(
        "model = \"average-viscosity\"\nr_char_m = 0.32e-3\nvariant = \"{v}\""
    ))
    .map_err(|e| Error::numerical("upscaling model", e.to_string()))
}

fn verdict_word(v: Verdict) -> &'static str {
    match v {
        Verdict::Agrees => "agrees",
        Verdict::Disagrees => "**disagrees**",
        Verdict::NotRun => "not run",
    }
}

fn runs_table(runs: &BTreeMap<String, RunResult>) -> String {
    let mut s = String::from("| run | scenario + overrides | cells | steps | Newton its | wall [s] | max vol. balance error |\n|---|---|---|---|---|---|---|\n");
    for (id, r) in runs {
        let v = |k: &str| r.summary_f64(k).map(fmt).unwrap_or_else(|_| "-".into());
        s.push_str(&format!(
            "| {id} | `{}` {} | {} | {} | {} | {} | {} |\n",
            r.spec.scenario,
            r.spec
                .overrides
                .iter()
                .filter(|o| !o.starts_with("mesh=") && !o.starts_with("boundary."))
                .map(|o| format!("`{o}`"))
                .collect::<Vec<_>>()
                .join(" "),
            v("cells"),
            v("time_steps"),
            v("newton_iterations"),
            v("wall_seconds"),
            v("volume_balance_rel_error")
        ));
    }
    s
}

fn bench_table(f: &Findings) -> String {
    let mut s = String::from("| model | rate | F_end [N] | mean F (0.1–0.9 t_end) [N] | p_inlet,end [kPa] | Δp_device [kPa] | device share of F_end | F(0.9)/F(0.1) |\n|---|---|---|---|---|---|---|---|\n");
    for m in &f.benchmark {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            label(&m.model),
            if m.rate == "q01" {
                "0.1 ml/s"
            } else {
                "0.4 ml/s"
            },
            fmt(m.end_force_n),
            fmt(m.mean_force_n),
            fmt(m.end_inlet_pressure_pa * 1e-3),
            fmt(m.device_pressure_pa * 1e-3),
            fmt(m.device_pressure_pa / (m.device_pressure_pa + m.end_inlet_pressure_pa)),
            fmt(m.rise_ratio)
        ));
    }
    s
}

fn marrow_table(f: &Findings) -> String {
    let mut s = String::from("| marrow | μ_0 [Pa s] | F_end [N] | F_max [N] | t_peak/t_end | filling ratio | saturated share | reach [mm] | V(s^C>0.9) [ml] |\n|---|---|---|---|---|---|---|---|---|\n");
    for m in &f.marrow {
        let c = m.cloud;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.kind,
            fmt(m.mu0_pa_s),
            fmt(m.end_force_n),
            fmt(m.max_force_n),
            fmt(m.peak_time_rel),
            c.map_or("-".into(), |c| fmt(c.filling_ratio)),
            c.map_or("-".into(), |c| fmt(c.saturated_cement_fraction)),
            c.map_or("-".into(), |c| fmt(c.reach_m * 1e3)),
            c.map_or("-".into(), |c| fmt(c.saturated_volume_m3 * 1e6))
        ));
    }
    s
}

fn device_table() -> Result<String> {
    let mut s = String::from("| cannula inner diameter [mm] | length [mm] | A_plunger Δp_device at 0.1 ml/s [N] | at 0.4 ml/s [N] |\n|---|---|---|---|\n");
    let lo = device_study::device_sweep(1e-7)?;
    let hi = device_study::device_sweep(4e-7)?;
    for ((l, a), (_, b)) in lo.iter().zip(&hi) {
        for ((d, fa), (_, fb)) in a.iter().zip(b) {
            if [1.5e-3, 2.0e-3, 2.39e-3, 2.8e-3, 3.4e-3]
                .iter()
                .any(|x| (x - d).abs() < 1e-9)
            {
                s.push_str(&format!(
                    "| {} | {} | {} | {} |\n",
                    fmt(d * 1e3),
                    fmt(l * 1e3),
                    fmt(*fa),
                    fmt(*fb)
                ));
            }
        }
    }
    Ok(s)
}

fn statements_table(f: &Findings) -> String {
    let mut s = String::from("| finding | source paper | ours | verdict |\n|---|---|---|---|\n");
    for st in &f.statements {
        s.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            st.finding,
            st.paper,
            st.ours.replace('|', "/"),
            verdict_word(st.verdict)
        ));
    }
    s
}

fn figure_list(figs: &[Figure]) -> String {
    figs.iter()
        .map(|g| {
            format!(
                "![{}](figures/{}.png)\n\n*{}* (data: `figures/{}.csv`)\n\n",
                g.name, g.name, g.caption, g.name
            )
        })
        .collect()
}

fn write(path: &Path, text: &str) -> Result<()> {
    vertebrox::simulation::outputs::write_file(path, text.as_bytes())
}

/// Which average-viscosity variants reproduce the inferred ranking (from the statements).
pub fn reproducing_variants(f: &Findings) -> Vec<String> {
    f.statements
        .iter()
        .filter(|s| {
            s.finding.starts_with("ranking with average viscosity") && s.verdict == Verdict::Agrees
        })
        .map(|s| {
            s.finding
                .trim_start_matches("ranking with average viscosity, ")
                .to_string()
        })
        .collect()
}

/// Write `REPORT.md`.
pub fn write_report(
    dir: &Path,
    runs: &BTreeMap<String, RunResult>,
    f: &Findings,
    figs: &[Figure],
    quick: bool,
    missing: &[String],
) -> Result<()> {
    let mut s = String::new();
    s.push_str("# Reproduction report\n\n");
    s.push_str("Generated by `vertebrox paper");
    s.push_str(if quick { " --quick" } else { "" });
    s.push_str(
        "` from the runs under `runs/`; every number below is read from the run outputs.\n\n",
    );
    if quick {
        s.push_str("**Quick mode**: the runs use a coarse 1D column (24 × 1 × 1 box cells, 30 × 10 × 10 mm, cement injected through the face x = 0, the face x = 30 mm open) instead of the benchmark cylinder, 1 ml injected. The qualitative findings are checked; the numbers are not the paper's geometry.\n\n");
    } else {
        s.push_str("Geometry: the benchmark cylinder (40 mm × 30 mm, cannula tip at mid-height), level 0. Rigid skeleton in every run except the `coupled-*` runs (the source reports displacements of 1e-10–1e-9 m; the coupled runs check that).\n\n");
    }
    s.push_str("The injection force is F = A_plunger (p_inlet + Δp_device(Q)), p_inlet the mean pore pressure on the inlet face and Δp_device the closed-form Carreau tube-flow loss through the cannula. The paper compares RMS errors against measured forces that we do not have; we compare rankings and ratios instead.\n\n");
    s.push_str(&format!(
        "Runs done: {} (listed at the end). Runs of the set not done (their findings read \"not run\"): {}.\n\n",
        runs.len(),
        if missing.is_empty() { "none".to_string() } else { missing.join(", ") }
    ));
    s.push_str("## Findings of the source paper beside ours\n\n");
    s.push_str(&statements_table(f));
    s.push_str("\n## Benchmark forces\n\n");
    s.push_str(&bench_table(f));
    let rv = reproducing_variants(f);
    s.push_str(&format!(
        "\nAverage-viscosity variants that reproduce the inferred ranking Cannella < average viscosity < Hirasaki–Pope at every rate run: {}.\n\n",
        if rv.is_empty() { "none".to_string() } else { rv.join(", ") }
    ));
    s.push_str("Effective (Darcy-scale) cement viscosity of each model at a seepage velocity of 3e-2 m/s (n^F = 0.92, k_r = 1, K = 2.1e-9 m²), which explains the ranking of the porous part p_inlet:\n\n| model | μ_eff [Pa s] |\n|---|---|\n");
    for (name, mu) in effective_viscosities(3e-2)? {
        s.push_str(&format!("| {name} | {} |\n", fmt(mu)));
    }
    s.push_str("\n## Bone with marrow\n\n");
    if let Some((m, lo, hi, id)) = &f.cement_viscosity_pa_s {
        s.push_str(&format!("Sheared cement viscosity ({id}, cells with s^C > 0.5): median {} Pa s, 10–90 % {}–{} Pa s.\n\n", fmt(*m), fmt(*lo), fmt(*hi)));
    }
    s.push_str(&marrow_table(f));
    s.push_str("\n## Parameter sweeps\n\n| parameter | value | F_end [N] |\n|---|---|---|\n");
    for p in &f.sweeps {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            p.parameter,
            fmt(p.value),
            fmt(p.end_force_n)
        ));
    }
    s.push_str("\n| marrow [Pa s] | λ_bc | F_end [N] | filling ratio | reach [mm] |\n|---|---|---|---|---|\n");
    for c in &f.lbc {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            fmt(c.marrow_pa_s),
            fmt(c.lambda_bc),
            fmt(c.end_force_n),
            c.cloud.map_or("-".into(), |k| fmt(k.filling_ratio)),
            c.cloud.map_or("-".into(), |k| fmt(k.reach_m * 1e3))
        ));
    }
    s.push_str("\n## Assumptions and their weight\n\n");
    s.push_str("The source gives neither the cannula nor the syringe. Assumed (scenario `[device]`): an 11 G cannula of 2.39 mm inner diameter and 120 mm length, a 2 ml syringe with a 9 mm plunger; the cannula's outer diameter (3 mm hole) and the tip at mid-height. The device part of the force is a closed-form tube-flow computation; its sensitivity:\n\n");
    s.push_str(&device_table()?);
    s.push_str("\nThe device force scales with the plunger area (∝ D_plunger²) and, for this strongly shear-thinning cement (n_rh = 0.3), roughly with L / D^(1+3 n_rh); the porous part does not depend on the cannula at all.\n\n");
    let disc = dir.join("discussion.md");
    if let Ok(t) = std::fs::read_to_string(&disc) {
        s.push_str("## Discussion\n\n");
        s.push_str(&t);
        s.push('\n');
    }
    s.push_str("\n## Figures\n\n");
    s.push_str(&figure_list(figs));
    s.push_str("\n## Runs\n\n");
    s.push_str(&runs_table(runs));
    write(&dir.join("REPORT.md"), &s)
}

/// Write the manuscript draft `paper.md`.
pub fn write_paper(
    dir: &Path,
    runs: &BTreeMap<String, RunResult>,
    f: &Findings,
    figs: &[Figure],
    quick: bool,
) -> Result<()> {
    let mut s = String::new();
    s.push_str("# Bone-cement injection into porous bone with the Theory of Porous Media: a verified reproduction\n\n");
    s.push_str("*Draft generated by `vertebrox paper`; numbers and figures come from the run outputs.*\n\n");
    let agree = f
        .statements
        .iter()
        .filter(|x| x.verdict == Verdict::Agrees)
        .count();
    let dis = f
        .statements
        .iter()
        .filter(|x| x.verdict == Verdict::Disagrees)
        .count();
    s.push_str(&format!("## Abstract\n\nWe reproduce the vertebroplasty simulations of the source paper with an independent implementation (vertebrox): a three-phase Theory-of-Porous-Media model (elastic skeleton, shear-thinning cement, resident air or marrow) discretised by Q1 finite elements for the momentum balance and the box method for the fluid balances. Of {} published findings checked, {agree} agree and {dis} disagree with our runs{}.\n\n", f.statements.len(), if quick { " (quick, coarse 1D column)" } else { "" }));
    s.push_str("## Method\n\nUnknowns u, p and the marrow saturation s at every vertex; fluid balances n^F_0 ∂s^β/∂t + s^β div ∂u/∂t + div q_β = 0 with Darcy fluxes q_β = −(k_r^β/μ_β) K ∇p, Brooks–Corey relative permeabilities, Carreau viscosities upscaled by the Cannella (C = 6.0), Hirasaki–Pope (C = 0.69) or average-viscosity (R_char = 0.32 mm, variants A–C) model through an implicit flux closure; box method with full upwinding, mass lumping, implicit Euler with adaptive steps, Newton on the monolithic system with the exact Jacobian. The injection force is F = A_plunger (p_inlet + Δp_device).\n\n");
    s.push_str("Parameters (source Table 1): cement μ_0 = 1930 Pa s, μ_∞ = 1.93 Pa s, λ_rh = 1.38 s, n_rh = 0.30; foam K = 2.1e-9 m², n^F = 0.92, λ_bc = 3; device assumed (11 G cannula 2.39 mm × 120 mm, 9 mm plunger).\n\n");
    s.push_str("## Verification\n\n");
    let maxbal = runs
        .values()
        .filter_map(|r| r.summary_f64("volume_balance_rel_error").ok())
        .fold(0.0, f64::max);
    s.push_str(&format!("Volume balance: the largest relative error |injected − held − outflow| / injected over all {} runs is {}. Rheology fit: pressures generated from the published law through the assumed cannula ({} Pa at 0.1 ml/s, {} Pa at 0.4 ml/s) give back λ_rh = {:.9} s and n_rh = {:.9}. The solver's own verification cases (manufactured solutions, Buckley–Leverett, Terzaghi) run with `vertebrox verify`.\n\n", runs.len(), fmt(maxbal), fmt(f.rheology.dp_q01_pa), fmt(f.rheology.dp_q04_pa), f.rheology.lambda_s, f.rheology.n));
    s.push_str("## Performance\n\nWall time as recorded by each run (`summary.json`); runs may have shared the machine with others, so the times are upper bounds for the hardware.\n\n");
    s.push_str(&runs_table(runs));
    s.push_str("\n## Results\n\n### Lab benchmark\n\n");
    s.push_str(&bench_table(f));
    let rv = reproducing_variants(f);
    s.push_str(&format!(
        "\nAverage-viscosity variants giving the paper's ranking: {}.\n\n",
        if rv.is_empty() {
            "none".into()
        } else {
            rv.join(", ")
        }
    ));
    s.push_str("### Bone with marrow and parameter studies\n\n");
    s.push_str(&marrow_table(f));
    s.push_str("\n### Findings\n\n");
    s.push_str(&statements_table(f));
    s.push_str("\n### Figures\n\n");
    s.push_str(&figure_list(figs));
    s.push_str("## Limitations\n\nCuring (viscosity rising about 0.32 Pa s per second between 3 and 12 minutes after mixing) and temperature are neglected, as in the source; the device geometry is assumed; no measured forces are available, so accuracy against experiment is not assessed.\n");
    write(&dir.join("paper.md"), &s)
}
