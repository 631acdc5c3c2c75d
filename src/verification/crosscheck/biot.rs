//! Cross-check 3: transient single-phase Biot (Terzaghi consolidation), vertebrox vs NGSolve.
//!
//! Column `[0, 0.2]² × [0, 1]` m (z up), 2 × 2 × 16 cells; μ_L = λ_L = 1e6 Pa, K = 1e-10 m²,
//! μ_f = 1e-3 Pa s (c_v = 0.3 m²/s); load q0 = 1e4 Pa on `z_max` (drained, p = 0), rollers
//! on the sides (u_x = 0 on x_min|x_max, u_y = 0 on y_min|y_max) and the base (u_z = 0),
//! no flux except at the top. Implicit Euler, dt = 0.05 s, 20 steps, from u = 0.
//!
//! Both codes discretise u and p with Q1 and the deformation term `div ∂u/∂t` by Galerkin.
//! vertebrox's box fluxes equal the Galerkin stiffness for a pressure that is linear in each
//! affine cell (on each cell face `∫ N_a n dΓ` is a quarter of the face vector, which is the
//! box's share), and the discrete solution here is one-dimensional (p linear in z per cell).
//! So the two codes solve the same linear systems: gate on the nodal u and p differences at
//! t = 0.1, 0.5, 1.0 s relative to max |u|, max |p|: ≤ 1e-8 (two direct solvers).
//! Both are also compared with the Terzaghi series (`manufactured::Terzaghi`): the
//! discretization error (first order in dt, Q1–Q1 near the drained top at early times) is
//! reported, and gated loosely (≤ 5 % of q0 in p, ≤ 2 % of the final settlement in u at
//! t = 1 s) so that a problem set up wrongly in both codes alike cannot pass.

use super::{common_fields, reference_label, CommonFields};
use super::{get_f64, get_rows, max_rel_difference, write_json, ReferenceRun};
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::io::write_vtu;
use crate::mesh::{structured_box, HexMesh};
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use crate::solver::newton::{Newton, NewtonParams};
use crate::time::adaptive_euler::{integrate, TimeStepParams};
use crate::verification::{CaseReport, LevelReport};
use manufactured::{Terzaghi, TerzaghiParams};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Case name.
pub const CASE: &str = "crosscheck-ngsolve-biot";
/// Reference output file.
pub const OUTPUT: &str = "ngsolve_biot.json";
/// Gate on the code-to-code nodal differences (same linear systems, direct solvers).
pub const TOLERANCE: f64 = 1e-8;
/// Loose gates against the Terzaghi series at the last output (see module docs).
pub const P_EXACT_TOL: f64 = 0.05;
/// See [`P_EXACT_TOL`].
pub const U_EXACT_TOL: f64 = 0.02;

const CELLS: [usize; 3] = [2, 2, 16];
const SIZE_M: [f64; 3] = [0.2, 0.2, 1.0];
const MU_L_PA: f64 = 1e6;
const LAMBDA_L_PA: f64 = 1e6;
const K_M2: f64 = 1e-10;
const MU_F_PA_S: f64 = 1e-3;
const LOAD_PA: f64 = 1e4;
const DT_S: f64 = 0.05;
const STEPS: usize = 20;
const OUTPUT_STEPS: [usize; 3] = [2, 10, 20];

/// The column mesh.
pub fn mesh() -> Result<HexMesh> {
    structured_box(CELLS, SIZE_M)
}

/// The reference run.
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "ngsolve_biot.py",
        inputs: vec!["biot.vtu".into(), "biot.params.json".into()],
        output: OUTPUT,
    }
}

/// Write the mesh and the parameters.
pub fn write_inputs(dir: &Path) -> Result<()> {
    write_vtu(&dir.join("biot.vtu"), &mesh()?, &[], &[])?;
    write_json(
        dir,
        "biot.params.json",
        &serde_json::json!({
            "dt_s": DT_S,
            "steps": STEPS,
            "output_steps": OUTPUT_STEPS,
            "load_pa": LOAD_PA,
            "mu_l_pa": MU_L_PA,
            "lambda_l_pa": LAMBDA_L_PA,
            "permeability_m2": K_M2,
            "mu_fluid_pa_s": MU_F_PA_S,
        }),
    )
}

/// Nodal state at one output time.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Time \[s\].
    pub time_s: f64,
    /// Displacement per vertex \[m\].
    pub u_m: Vec<[f64; 3]>,
    /// Pressure per vertex \[Pa\].
    pub p_pa: Vec<f64>,
}

/// vertebrox's states at the output steps, wall time \[s\] and unknown count.
pub fn solve() -> Result<(Vec<Snapshot>, f64, usize)> {
    let m = mesh()?;
    let t0 = Instant::now();
    let geom = BoxGeometry::new(&m)?;
    let fix = |tag: &str, field: Field| BoundaryCondition::Dirichlet {
        tag: tag.into(),
        field,
        value: FieldValue::Constant(0.0),
    };
    let problem = Problem {
        physics: Physics {
            mechanics: Mechanics::Coupled,
            phases: Phases::Single {
                fluid: FluidLaw::newtonian(MU_F_PA_S)?,
            },
        },
        materials: vec![Material {
            permeability_m2: K_M2,
            porosity: 0.3,
            lame: LameParameters::new(MU_L_PA, LAMBDA_L_PA)?,
        }],
        boundary: vec![
            fix("x_min", Field::Displacement(0)),
            fix("x_max", Field::Displacement(0)),
            fix("y_min", Field::Displacement(1)),
            fix("y_max", Field::Displacement(1)),
            fix("z_min", Field::Displacement(2)),
            fix("z_max", Field::Pressure),
            BoundaryCondition::Traction {
                tag: "z_max".into(),
                traction_pa: [0.0, 0.0, -LOAD_PA],
            },
        ],
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: LOAD_PA,
    };
    let mut sys = TpmSystem::new(&m, &geom, &problem, AssemblyOptions::default())?;
    let mut newton = Newton::new(
        &sys,
        NewtonParams {
            residual_tol: 1e-13,
            ..NewtonParams::default()
        },
    );
    let mut x = sys.initial_state();
    let params = TimeStepParams {
        dt_initial_s: DT_S,
        dt_max_s: DT_S,
        growth: 1.0,
        ..TimeStepParams::default()
    };
    let stops: Vec<f64> = OUTPUT_STEPS.iter().map(|&s| s as f64 * DT_S).collect();
    let nv = m.vertices.len();
    let mut snaps = Vec::new();
    integrate(
        &mut sys,
        &mut newton,
        &mut x,
        0.0,
        STEPS as f64 * DT_S,
        &params,
        &stops,
        |sys, x, step| {
            if OUTPUT_STEPS.contains(&step.step) {
                let dof = |v: usize, f: Field| x[sys.dofs.index(v, f).expect("coupled")];
                snaps.push(Snapshot {
                    time_s: step.time_s,
                    u_m: (0..nv)
                        .map(|v| std::array::from_fn(|k| dof(v, Field::Displacement(k as u8))))
                        .collect(),
                    p_pa: (0..nv).map(|v| dof(v, Field::Pressure)).collect(),
                });
            }
            Ok(())
        },
    )?;
    let wall = t0.elapsed().as_secs_f64();
    Ok((snaps, wall, sys.dofs.len()))
}

fn terzaghi() -> Result<Terzaghi> {
    Terzaghi::new(TerzaghiParams {
        height_m: SIZE_M[2],
        load_pa: LOAD_PA,
        mu_l_pa: MU_L_PA,
        lambda_l_pa: LAMBDA_L_PA,
        permeability_m2: K_M2,
        mu_fluid_pa_s: MU_F_PA_S,
    })
    .map_err(|e| Error::numerical("Terzaghi solution", e.to_string()))
}

/// Max nodal errors against the Terzaghi series: (p error / q0, u_z error / settlement).
fn exact_errors(m: &HexMesh, s: &Snapshot, tz: &Terzaghi) -> Result<(f64, f64)> {
    let err = |e: manufactured::Error| Error::numerical("Terzaghi solution", e.to_string());
    let w = tz.settlement(s.time_s).map_err(err)?;
    let (mut ep, mut eu) = (0.0f64, 0.0f64);
    for (v, xv) in m.vertices.iter().enumerate() {
        ep = ep.max((s.p_pa[v] - tz.pressure(xv[2], s.time_s).map_err(err)?).abs() / LOAD_PA);
        eu = eu.max((s.u_m[v][2] - tz.displacement(xv[2], s.time_s).map_err(err)?).abs() / w);
    }
    Ok((ep, eu))
}

/// Compare vertebrox with the committed NGSolve output in `dir`.
pub fn run(dir: &Path) -> Result<CaseReport> {
    let reference = super::read_reference(dir, OUTPUT)?;
    let ref_wall = get_f64(&reference, OUTPUT, "wall_seconds")?;
    let outs = reference
        .get("outputs")
        .and_then(|v| v.as_array())
        .ok_or_else(|| Error::invalid(format!("{OUTPUT}: outputs"), "missing", "an array"))?;
    let (snaps, wall, dofs) = solve()?;
    if outs.len() != snaps.len() {
        return Err(Error::invalid(
            format!("{OUTPUT}: outputs"),
            outs.len(),
            format!("{} output times (regenerate the reference)", snaps.len()),
        ));
    }
    let m = mesh()?;
    let tz = terzaghi()?;
    let mut failures = Vec::new();
    let mut errors = BTreeMap::new();
    let (mut du_max, mut dp_max) = (0.0f64, 0.0f64);
    let mut last = (0.0, 0.0, 0.0, 0.0);
    for (s, o) in snaps.iter().zip(outs) {
        let t_ref = get_f64(o, OUTPUT, "time_s")?;
        if (t_ref - s.time_s).abs() > 1e-12 {
            failures.push(format!("output time {t_ref} != {}", s.time_s));
        }
        let u_ref = get_rows(o, OUTPUT, "u_m", 3)?;
        let p_ref: Vec<f64> = get_rows(o, OUTPUT, "p_pa", 1)?
            .into_iter()
            .map(|r| r[0])
            .collect();
        if u_ref.len() != s.u_m.len() || p_ref.len() != s.p_pa.len() {
            return Err(Error::invalid(
                format!("{OUTPUT}: outputs at t = {t_ref}"),
                u_ref.len(),
                format!("{} vertices (regenerate the reference)", s.u_m.len()),
            ));
        }
        let a: Vec<f64> = s.u_m.iter().flatten().copied().collect();
        let b: Vec<f64> = u_ref.iter().flatten().copied().collect();
        let du = max_rel_difference(&a, &b);
        let dp = max_rel_difference(&s.p_pa, &p_ref);
        du_max = du_max.max(du);
        dp_max = dp_max.max(dp);
        errors.insert(format!("u_max_rel_difference_t{t_ref}"), du);
        errors.insert(format!("p_max_rel_difference_t{t_ref}"), dp);
        let (ep, eu) = exact_errors(&m, s, &tz)?;
        let ng = Snapshot {
            time_s: t_ref,
            u_m: u_ref.iter().map(|r| [r[0], r[1], r[2]]).collect(),
            p_pa: p_ref,
        };
        let (ep_ng, eu_ng) = exact_errors(&m, &ng, &tz)?;
        errors.insert(format!("vertebrox_p_exact_error_t{t_ref}"), ep);
        errors.insert(format!("vertebrox_u_exact_error_t{t_ref}"), eu);
        errors.insert(format!("ngsolve_p_exact_error_t{t_ref}"), ep_ng);
        errors.insert(format!("ngsolve_u_exact_error_t{t_ref}"), eu_ng);
        last = (ep, eu, ep_ng, eu_ng);
    }
    if !super::holds(du_max, TOLERANCE) {
        failures.push(format!(
            "max relative u difference {du_max:.3e} > {TOLERANCE:e}"
        ));
    }
    if !super::holds(dp_max, TOLERANCE) {
        failures.push(format!(
            "max relative p difference {dp_max:.3e} > {TOLERANCE:e}"
        ));
    }
    for (code, ep, eu) in [("vertebrox", last.0, last.1), ("NGSolve", last.2, last.3)] {
        if !(super::holds(ep, P_EXACT_TOL) && super::holds(eu, U_EXACT_TOL)) {
            failures.push(format!(
                "{code} vs Terzaghi at t = 1 s: p error {ep:.3e} q0 (gate {P_EXACT_TOL}), u error {eu:.3e} w (gate {U_EXACT_TOL})"
            ));
        }
    }
    let diff = du_max.max(dp_max);
    let mut extra = BTreeMap::new();
    extra.insert("max_rel_difference".into(), serde_json::json!(diff));
    extra.insert("u_max_rel_difference".into(), serde_json::json!(du_max));
    extra.insert("p_max_rel_difference".into(), serde_json::json!(dp_max));
    common_fields(
        &mut extra,
        CommonFields {
            quantity: "nodal u and p at t = 0.1, 0.5, 1 s",
            tolerance: serde_json::json!(TOLERANCE),
            reference_wall_seconds: ref_wall,
            vertebrox_wall_seconds: wall,
            reference: reference_label(
                &reference,
                "NGSolve",
                "ngsolve_version",
                "Q1-Q1, implicit Euler, scipy splu",
            ),
        },
    );
    let mut level_extra = BTreeMap::new();
    level_extra.insert("reference_wall_seconds".into(), serde_json::json!(ref_wall));
    Ok(CaseReport {
        case: CASE.into(),
        pass: failures.is_empty(),
        levels: vec![LevelReport {
            h: SIZE_M[2] / CELLS[2] as f64,
            dt: DT_S,
            dofs,
            errors,
            wall_seconds: wall,
            extra: level_extra,
        }],
        observed_order: BTreeMap::new(),
        required_order: BTreeMap::new(),
        extra,
        failures,
    })
}
