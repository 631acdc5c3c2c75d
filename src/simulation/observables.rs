//! What a run records after every accepted step: inlet pressure, device pressure loss and
//! injection force (docs/model.md §6), the cement volume balance (docs/model.md §5), saturation bounds,
//! displacement, and the VTU field snapshots.

use super::outputs::{history_csv, write_file, HistoryRow, OutputFolder, Summary};
use super::Progress;
use crate::assembly::tpm_system::{vertex_field, TpmSystem};
use crate::error::{Error, Result};
use crate::io::pvd::PvdWriter;
use crate::io::vtu::{write_vtu, FieldData};
use crate::problem::{Field, Phases};
use crate::scenario::build::BuiltScenario;
use crate::scenario::schema::{MechanicsChoice, PhasesChoice, Scenario};
use crate::time::adaptive_euler::{StepInfo, TimeInfo};
use serde::{Deserialize, Serialize};

/// What the recorder has accumulated, for checkpoints (see [`super::checkpoint`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverState {
    /// Injected cement volume \[scenario length³\].
    pub injected: f64,
    /// Cement volume stored in the domain \[scenario length³\].
    pub in_domain: f64,
    /// Cement outflow \[scenario length³\].
    pub outflow: f64,
    /// Largest relative volume-balance error so far.
    pub max_balance: f64,
    /// Largest inlet pressure so far \[Pa\].
    pub max_inlet_pressure_pa: f64,
    /// Largest injection force so far \[N\].
    pub max_force_n: f64,
    /// Smallest saturation unknown so far.
    pub min_s: f64,
    /// Largest saturation unknown so far.
    pub max_s: f64,
    /// Largest displacement norm so far \[scenario length\].
    pub max_u: f64,
    /// Next field output time \[s\].
    pub next_field_time_s: f64,
    /// VTU files written so far.
    pub field_count: usize,
    /// Entries of fields.pvd (time \[s\], file).
    pub pvd_entries: Vec<(f64, String)>,
    /// History rows so far.
    pub rows: Vec<HistoryRow>,
}

/// How far a converged saturation may lie outside [0, 1] before the run stops: the discrete
/// scheme (implicit Euler, full upwinding, rigid skeleton) keeps s in [0, 1]; a converged
/// Newton iterate differs from the discrete solution by about the last scaled update
/// (saturation scale 1), below `update_tol`; the factor 10 is the margin for a last update
/// that underestimates the error.
pub fn saturation_tolerance(update_tol: f64) -> f64 {
    10.0 * update_tol
}

/// Counters of a run that survive a resume (the system and Newton are rebuilt).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunTotals {
    /// Rheology-closure evaluations.
    pub closure_evaluations: u64,
    /// LU factorizations.
    pub lu_factorizations: usize,
    /// Wall time \[s\].
    pub wall_seconds: f64,
    /// Newton's work (evaluations, GMRES iterations, time in assembly and linear solves).
    pub solver_work: super::outputs::SolverWork,
    /// The linear-solver backend (`native` or `petsc`).
    pub linear_backend: &'static str,
    /// The linear-solver strategy within it (e.g. `block-gmres`, `petsc`).
    pub linear_solver: &'static str,
}

/// Resolution of the progress bar: simulated time in thousandths of the end time.
const PROGRESS_TICKS: u64 = 1000;

/// The progress bar of a run on a terminal, on standard error (which indicatif redraws at most
/// a few times a second, whatever the step rate).
fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(PROGRESS_TICKS),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let style = indicatif::ProgressStyle::with_template(
        "[{bar:30}] {msg}  ({elapsed} elapsed, about {eta} left)",
    )
    .map(|s| s.progress_chars("#>-"))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// Records a run.
pub struct Observer<'a> {
    scenario: &'a Scenario,
    built: &'a BuiltScenario,
    folder: &'a OutputFolder,
    progress: Progress,
    /// The terminal's progress bar ([`Progress::Bar`]): simulated time against the end time,
    /// with the elapsed wall time and an estimate of the rest.
    bar: Option<indicatif::ProgressBar>,
    inlet_pieces: Vec<usize>,
    inlet_area: f64,
    device_pressure: f64,
    injected: f64,
    in_domain: f64,
    outflow: f64,
    rows: Vec<HistoryRow>,
    max_balance: f64,
    max_inlet_pressure: f64,
    max_force: f64,
    min_s: f64,
    max_s: f64,
    max_u: f64,
    pvd: Option<PvdWriter>,
    next_field_time: f64,
    field_count: usize,
}

impl<'a> Observer<'a> {
    /// Set up the recorder: inlet faces, device pressure loss (constant rate ⇒ constant loss).
    pub fn new(
        scenario: &'a Scenario,
        built: &'a BuiltScenario,
        folder: &'a OutputFolder,
        progress: Progress,
    ) -> Result<Self> {
        let tag = built.mesh.tag_id(&scenario.injection.tag)?;
        let inlet_pieces: Vec<usize> = built
            .geometry
            .boundary_scvf
            .iter()
            .enumerate()
            .filter(|(_, b)| b.tag == tag)
            .map(|(k, _)| k)
            .collect();
        let inlet_area = built.geometry.tag_area(tag);
        let device_pressure = built
            .device
            .cannula
            .pressure_drop(&built.cement, built.rate)?;
        let pvd = if scenario.output.fields {
            Some(PvdWriter::new(&folder.path("fields.pvd")))
        } else {
            None
        };
        let bar = (progress == Progress::Bar).then(progress_bar);
        Ok(Observer {
            scenario,
            built,
            folder,
            progress,
            bar,
            inlet_pieces,
            inlet_area,
            device_pressure,
            injected: 0.0,
            in_domain: 0.0,
            outflow: 0.0,
            rows: Vec::new(),
            max_balance: 0.0,
            max_inlet_pressure: f64::NEG_INFINITY,
            max_force: f64::NEG_INFINITY,
            min_s: f64::INFINITY,
            max_s: f64::NEG_INFINITY,
            max_u: 0.0,
            pvd,
            next_field_time: 0.0,
            field_count: 0,
        })
    }

    /// The accumulated state (for a checkpoint).
    pub fn state(&self) -> ObserverState {
        ObserverState {
            injected: self.injected,
            in_domain: self.in_domain,
            outflow: self.outflow,
            max_balance: self.max_balance,
            max_inlet_pressure_pa: self.max_inlet_pressure,
            max_force_n: self.max_force,
            min_s: self.min_s,
            max_s: self.max_s,
            max_u: self.max_u,
            next_field_time_s: self.next_field_time,
            field_count: self.field_count,
            pvd_entries: self
                .pvd
                .as_ref()
                .map(|p| p.entries().to_vec())
                .unwrap_or_default(),
            rows: self.rows.clone(),
        }
    }

    /// Continue from a checkpointed state (rewrites fields.pvd with its saved entries).
    pub fn restore(&mut self, st: &ObserverState) -> Result<()> {
        self.injected = st.injected;
        self.in_domain = st.in_domain;
        self.outflow = st.outflow;
        self.max_balance = st.max_balance;
        self.max_inlet_pressure = st.max_inlet_pressure_pa;
        self.max_force = st.max_force_n;
        self.min_s = st.min_s;
        self.max_s = st.max_s;
        self.max_u = st.max_u;
        self.next_field_time = st.next_field_time_s;
        self.field_count = st.field_count;
        self.rows = st.rows.clone();
        if self.scenario.output.fields {
            let mut pvd = PvdWriter::new(&self.folder.path("fields.pvd"));
            for (t, f) in &st.pvd_entries {
                pvd.add(*t, f)?;
            }
            self.pvd = Some(pvd);
        }
        Ok(())
    }

    /// Times the integrator must hit (field output times).
    pub fn output_times(&self) -> Vec<f64> {
        let dt = self.scenario.output.field_interval_s;
        if !self.scenario.output.fields || dt <= 0.0 {
            return Vec::new();
        }
        let n = (self.built.t_end_s / dt).floor() as usize;
        (1..=n).map(|k| k as f64 * dt).collect()
    }

    /// Area mean of p_h over the inlet faces \[scenario pressure unit\].
    fn inlet_pressure(&self, sys: &TpmSystem<'_>, x: &[f64]) -> f64 {
        let bs = sys.dofs.block;
        let mut acc = 0.0;
        for &k in &self.inlet_pieces {
            let b = &sys.geometry.boundary_scvf[k];
            let cell = sys.mesh.cells[b.cell];
            let ph: f64 = (0..8)
                .map(|a| b.shape[a] * x[cell[a] * bs + sys.dofs.p])
                .sum();
            acc += b.area * ph;
        }
        acc / self.inlet_area
    }

    fn write_fields(&mut self, sys: &TpmSystem<'_>, x: &[f64], t: f64) -> Result<()> {
        let Some(pvd) = self.pvd.as_mut() else {
            return Ok(());
        };
        let units = self.built.units;
        let l = units.length_m();
        let pa = units.pressure_pa();
        let nv = sys.dofs.n_vertices;
        let p: Vec<f64> = vertex_field(&sys.dofs, x, Field::Pressure)
            .expect("pressure")
            .iter()
            .map(|v| v * pa)
            .collect();
        let s_c: Vec<f64> = match vertex_field(&sys.dofs, x, Field::Saturation) {
            Some(s) => s.iter().map(|v| 1.0 - v).collect(),
            None => vec![1.0; nv],
        };
        let u: Vec<[f64; 3]> = (0..nv)
            .map(|v| match sys.dofs.u {
                Some(o) => [
                    x[v * sys.dofs.block + o] * l,
                    x[v * sys.dofs.block + o + 1] * l,
                    x[v * sys.dofs.block + o + 2] * l,
                ],
                None => [0.0; 3],
            })
            .collect();
        let cf = sys.cell_fluid_fields(x)?;
        let scale_q = |q: &[[f64; 3]]| -> Vec<[f64; 3]> {
            q.iter().map(|v| [v[0] * l, v[1] * l, v[2] * l]).collect()
        };
        let q_c = scale_q(&cf.q_first);
        let q_m = scale_q(&cf.q_second);
        let mut cell_data: Vec<(&str, FieldData)> = vec![
            ("cement_viscosity_pa_s", FieldData::Scalar(&cf.mu_first)),
            ("cement_darcy_velocity_m_per_s", FieldData::Vector(&q_c)),
        ];
        if !cf.mu_second.is_empty() {
            cell_data.push(("resident_viscosity_pa_s", FieldData::Scalar(&cf.mu_second)));
            cell_data.push(("resident_darcy_velocity_m_per_s", FieldData::Vector(&q_m)));
        }
        let name = format!("fields_{:04}.vtu", self.field_count);
        write_vtu(
            &self.folder.path(&name),
            sys.mesh,
            &[
                ("displacement_m", FieldData::Vector(&u)),
                ("pressure_pa", FieldData::Scalar(&p)),
                ("cement_saturation", FieldData::Scalar(&s_c)),
            ],
            &cell_data,
        )?;
        pvd.add(t, &name)?;
        self.field_count += 1;
        Ok(())
    }

    /// Record the initial state (fields at t = 0).
    pub fn record_initial(&mut self, sys: &mut TpmSystem<'_>, x: &[f64]) -> Result<()> {
        self.track_bounds(sys, x);
        self.write_fields(sys, x, 0.0)?;
        self.next_field_time = self.scenario.output.field_interval_s;
        Ok(())
    }

    fn track_bounds(&mut self, sys: &TpmSystem<'_>, x: &[f64]) {
        let bs = sys.dofs.block;
        for v in 0..sys.dofs.n_vertices {
            if let Some(so) = sys.dofs.s {
                self.min_s = self.min_s.min(x[v * bs + so]);
                self.max_s = self.max_s.max(x[v * bs + so]);
            } else {
                self.min_s = self.min_s.min(1.0);
                self.max_s = self.max_s.max(1.0);
            }
            if let Some(o) = sys.dofs.u {
                let n =
                    (x[v * bs + o].powi(2) + x[v * bs + o + 1].powi(2) + x[v * bs + o + 2].powi(2))
                        .sqrt();
                self.max_u = self.max_u.max(n);
            }
        }
    }

    /// Record one accepted step.
    pub fn record_step(&mut self, sys: &TpmSystem<'_>, x: &[f64], step: &StepInfo) -> Result<()> {
        let r = sys.rates[0];
        let where_ = || format!("step {} at t = {:.6e} s", step.step, step.time_s);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::numerical(
                "time stepping",
                format!(
                    "{}: unknown {i} (vertex {}) is {} after a converged Newton solve",
                    where_(),
                    i / sys.dofs.block,
                    x[i]
                ),
            ));
        }
        if ![r.storage, r.deformation, r.outflow, r.injection]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(Error::numerical(
                "volume balance",
                format!("{}: cement volume rates not finite ({r:?})", where_()),
            ));
        }
        self.injected += step.dt_s * r.injection;
        self.in_domain += step.dt_s * (r.storage + r.deformation);
        self.outflow += step.dt_s * r.outflow;
        let balance = if self.injected > 0.0 {
            (self.injected - self.in_domain - self.outflow).abs() / self.injected
        } else {
            0.0
        };
        let units = self.built.units;
        let (l3, pa, n) = (
            units.length_m().powi(3),
            units.pressure_pa(),
            units.force_n(),
        );
        let p_in = self.inlet_pressure(sys, x);
        let force = self.built.device.plunger_area * (p_in + self.device_pressure);
        if !(p_in.is_finite() && force.is_finite()) {
            return Err(Error::numerical(
                "injection force",
                format!("{}: not finite (inlet pressure {p_in:e})", where_()),
            ));
        }
        if let Some(so) = sys.dofs.s {
            let bs = sys.dofs.block;
            let tol = saturation_tolerance(self.scenario.newton.update_tol);
            let worst = (0..sys.dofs.n_vertices)
                .map(|v| (v, x[v * bs + so]))
                .map(|(v, s)| (v, s, (-s).max(s - 1.0)))
                .fold(
                    (0, 0.5, f64::NEG_INFINITY),
                    |a, b| if b.2 > a.2 { b } else { a },
                );
            if worst.2 > tol {
                let xv = sys.mesh.vertices[worst.0];
                return Err(Error::numerical(
                    "saturation bounds",
                    format!(
                        "{}: resident saturation s = {:.6e} at vertex {} ({:.4e}, {:.4e}, {:.4e}) lies outside [0, 1] by {:.3e} (tolerance {tol:.1e}); the result would be unphysical",
                        where_(),
                        worst.1,
                        worst.0,
                        xv[0],
                        xv[1],
                        xv[2],
                        worst.2
                    ),
                ));
            }
        }
        self.max_balance = self.max_balance.max(balance);
        self.max_inlet_pressure = self.max_inlet_pressure.max(p_in * pa);
        self.max_force = self.max_force.max(force * n);
        self.track_bounds(sys, x);
        self.rows.push(HistoryRow {
            t_s: step.time_s,
            dt_s: step.dt_s,
            newton_iterations: step.newton.iterations,
            inlet_pressure_pa: p_in * pa,
            device_pressure_pa: self.device_pressure * pa,
            injection_force_n: force * n,
            injected_volume_m3: self.injected * l3,
            cement_volume_m3: self.in_domain * l3,
            cement_outflow_m3: self.outflow * l3,
            volume_balance_rel_error: balance,
        });
        let interval = self.scenario.output.field_interval_s;
        if interval <= 0.0
            || step.time_s >= self.next_field_time * (1.0 - 1e-12)
            || step.time_s >= self.built.t_end_s * (1.0 - 1e-12)
        {
            self.write_fields(sys, x, step.time_s)?;
            while interval > 0.0 && self.next_field_time <= step.time_s * (1.0 + 1e-12) {
                self.next_field_time += interval;
            }
        }
        match self.progress {
            Progress::Quiet => {}
            Progress::Lines => logln!(
                "step {:4}  t = {:.4e} s  dt = {:.3e} s  newton = {:2}  force = {:.4e} N",
                step.step,
                step.time_s,
                step.dt_s,
                step.newton.iterations,
                force * n
            ),
            Progress::Bar => {
                if let Some(bar) = &self.bar {
                    let frac = (step.time_s / self.built.t_end_s).clamp(0.0, 1.0);
                    bar.set_position((frac * PROGRESS_TICKS as f64).round() as u64);
                    bar.set_message(format!(
                        "t = {:.3} / {:.3} s  dt = {:.2e} s  newton = {:2}  F = {:.3e} N",
                        step.time_s,
                        self.built.t_end_s,
                        step.dt_s,
                        step.newton.iterations,
                        force * n
                    ));
                }
            }
        }
        Ok(())
    }

    /// Write history and summary; return the summary.
    pub fn finish(
        &mut self,
        sys: &mut TpmSystem<'_>,
        _x: &[f64],
        info: &TimeInfo,
        totals: &RunTotals,
    ) -> Result<Summary> {
        let info_lu = totals.lu_factorizations;
        let wall_seconds = totals.wall_seconds;
        if let Some(bar) = self.bar.take() {
            // The bar's last state stays on screen, the cursor at its end: the summary starts
            // on the next line.
            bar.finish();
            logln!();
        }
        let units = self.built.units;
        let (l, l3, pa) = (
            units.length_m(),
            units.length_m().powi(3),
            units.pressure_pa(),
        );
        let last = self
            .rows
            .last()
            .copied()
            .ok_or_else(|| Error::numerical("run", "no time step was taken"))?;
        let fluid_name = |law: &crate::physics::flux_closure::FluidLaw| match &law.upscaling {
            Some(u) if !law.is_newtonian() => format!("carreau/{}", u.name()),
            _ => "newtonian".to_string(),
        };
        let (cement_model, resident_model) = match &sys.problem.physics.phases {
            Phases::Single { fluid } => (fluid_name(fluid), "none".to_string()),
            Phases::Two { cement, marrow, .. } => (fluid_name(cement), fluid_name(marrow)),
        };
        let summary = Summary {
            scenario: self.scenario.name.clone(),
            status: "ok".into(),
            units_of_scenario: format!("{:?}", units).to_lowercase(),
            cells: sys.mesh.cells.len(),
            vertices: sys.mesh.vertices.len(),
            dofs: sys.dofs.len(),
            mechanics: match self.scenario.mechanics {
                MechanicsChoice::Coupled => "coupled",
                MechanicsChoice::Rigid => "rigid",
            }
            .into(),
            phases: match self.scenario.phases {
                PhasesChoice::TwoPhase => "two-phase",
                PhasesChoice::SinglePhase => "single-phase",
            }
            .into(),
            cement_model,
            resident_model,
            time_steps: info.steps,
            rejected_steps: info.rejected_steps,
            newton_iterations: info.newton_iterations,
            closure_evaluations: totals.closure_evaluations,
            lu_factorizations: info_lu,
            linear_backend: totals.linear_backend.to_string(),
            krylov_iterations_per_newton: totals.solver_work.krylov_iterations as f64
                / (info.newton_iterations.max(1)) as f64,
            linear_solve_wall_seconds: (totals.solver_work.linear_solver_wall_seconds
                - totals.solver_work.linear_setup_wall_seconds)
                .max(0.0),
            linear_solver: totals.linear_solver.to_string(),
            solver_work: totals.solver_work,
            wall_seconds,
            threads: rayon::current_num_threads(),
            t_end_s: last.t_s,
            injected_volume_m3: last.injected_volume_m3,
            cement_volume_in_domain_m3: last.cement_volume_m3,
            cement_outflow_m3: last.cement_outflow_m3,
            volume_balance_rel_error: self.max_balance,
            final_inlet_pressure_pa: last.inlet_pressure_pa,
            max_inlet_pressure_pa: self.max_inlet_pressure,
            device_pressure_pa: self.device_pressure * pa,
            final_injection_force_n: last.injection_force_n,
            max_injection_force_n: self.max_force,
            max_displacement_m: self.max_u * l,
            min_saturation: self.min_s,
            max_saturation: self.max_s,
            plunger_area_m2: self.built.device.plunger_area * l * l,
            cannula_inner_radius_m: self.built.device.cannula.radius_m * l,
            cannula_length_m: self.built.device.cannula.length_m * l,
        };
        let _ = l3;
        write_file(
            &self.folder.path("history.csv"),
            history_csv(&self.rows).as_bytes(),
        )?;
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Error::numerical("summary", e.to_string()))?;
        write_file(&self.folder.path("summary.json"), json.as_bytes())?;
        Ok(summary)
    }
}
