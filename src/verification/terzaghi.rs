//! Terzaghi one-dimensional consolidation against the analytic series of
//! `manufactured::Terzaghi` (single phase, coupled, incompressible constituents).
//!
//! Column `column(n, H, W)` along x: manufactured's z (up from the base) is the solver's x.
//! - base x_min: u_x = 0 (fixed), no flux (no pressure condition: impermeable);
//! - top x_max: p = 0 (drained), total traction (σ_E − pI)·e_x = −q_0 e_x (`Traction`);
//! - lateral walls: rollers, u_y = 0 on y_min/y_max and u_z = 0 on z_min/z_max, no flux.
//!
//! The solver starts from u = 0, p = 0 and the load acts from the first step; with
//! incompressible constituents the first step gives (nearly) the undrained state p ≈ q_0, so
//! the comparison is made after several steps, at T_v = 0.05, 0.1, 0.2. Combined refinement:
//! ΔT_v = 0.2/n, i.e. dt ∝ h. Error: relative lumped L2 pressure error
//! ‖p_h − p‖ / ‖p‖ at each comparison time; the gate (≤ 1 % at the finest level) is on the
//! largest of the three.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // gates are written `!(x >= bound)` so that NaN fails them

use super::driver::{exact_err, run_fixed, timed, BalanceMonitor};
use super::mms::gate;
use super::norms::{lumped_l2_error, lumped_l2_norm};
use super::report::{CaseReport, LevelReport};
use crate::assembly::tpm_system::{vertex_field, AssemblyOptions, TpmSystem};
use crate::error::Result;
use crate::fe::BoxGeometry;
use crate::mesh::{column, HexMesh};
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use manufactured::{Terzaghi, TerzaghiParams};
use serde_json::json;
use std::collections::BTreeMap;

/// The loaded, drained column problem (shared with the equal-order study).
pub fn column_problem(params: &TerzaghiParams) -> Result<Problem> {
    let zero = || FieldValue::Constant(0.0);
    let dir = |tag: &str, field| BoundaryCondition::Dirichlet {
        tag: tag.into(),
        field,
        value: zero(),
    };
    Ok(Problem {
        physics: Physics {
            mechanics: Mechanics::Coupled,
            phases: Phases::Single {
                fluid: FluidLaw::newtonian(params.mu_fluid_pa_s)?,
            },
        },
        materials: vec![Material {
            permeability_m2: params.permeability_m2,
            porosity: 0.3,
            lame: LameParameters::new(params.mu_l_pa, params.lambda_l_pa)?,
        }],
        boundary: vec![
            dir("x_min", Field::Displacement(0)),
            dir("y_min", Field::Displacement(1)),
            dir("y_max", Field::Displacement(1)),
            dir("z_min", Field::Displacement(2)),
            dir("z_max", Field::Displacement(2)),
            dir("x_max", Field::Pressure),
            BoundaryCondition::Traction {
                tag: "x_max".into(),
                traction_pa: [-params.load_pa, 0.0, 0.0],
            },
        ],
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: params.load_pa,
    })
}

/// Column of the case: H = 1 m, q_0 = 1 Pa, μ_L = λ_L = 1 Pa (M = 3 Pa), K = 1 m²,
/// μ_f = 1 Pa s, so c_v = 3 m²/s and T_v = 3 t.
pub fn case_params() -> TerzaghiParams {
    TerzaghiParams {
        height_m: 1.0,
        load_pa: 1.0,
        mu_l_pa: 1.0,
        lambda_l_pa: 1.0,
        permeability_m2: 1.0,
        mu_fluid_pa_s: 1.0,
    }
}

/// Comparison times as T_v.
pub const TV_COMPARE: [f64; 3] = [0.05, 0.1, 0.2];

/// Width of the column \[m\] (one cell across).
const WIDTH_M: f64 = 0.1;

/// Relative pressure errors at [`TV_COMPARE`], settlement error and volume balance.
struct TerzaghiLevel {
    rel_p: Vec<f64>,
    settlement_rel: f64,
    balance: f64,
    dt: f64,
    dofs: usize,
    wall: f64,
}

fn run_level(exact: &Terzaghi, n: usize, options: AssemblyOptions) -> Result<TerzaghiLevel> {
    let p = exact.params;
    let mesh: HexMesh = column(n, p.height_m, WIDTH_M)?;
    let geom = BoxGeometry::new(&mesh)?;
    let problem = column_problem(&p)?;
    let cv = exact.consolidation_coefficient_m2_per_s();
    let dtv = 0.2 / n as f64;
    let dt = dtv * p.height_m.powi(2) / cv;
    let t_of = |tv: f64| tv * p.height_m.powi(2) / cv;
    let mut rel_p = vec![f64::NAN; TV_COMPARE.len()];
    let mut settlement_rel = 0.0;
    let mut balance = BalanceMonitor::default();
    let ((_, dofs), wall) = timed(|| {
        let mut sys = TpmSystem::new(&mesh, &geom, &problem, options)?;
        let mut x = sys.initial_state();
        let t_end = t_of(*TV_COMPARE.last().expect("times"));
        run_fixed(&mut sys, &mut x, 0.0, t_end, dt, |s, x, st| {
            balance.record(s, 1);
            for (k, &tv) in TV_COMPARE.iter().enumerate() {
                if (st.time_s - t_of(tv)).abs() <= 1e-9 * t_of(tv) {
                    // Surface an error of the series once; the closures below then cannot fail.
                    exact.pressure(0.0, st.time_s).map_err(exact_err)?;
                    let pe = |q: [f64; 3]| {
                        exact
                            .pressure(q[0].clamp(0.0, p.height_m), st.time_s)
                            .unwrap_or(f64::NAN)
                    };
                    let ph = vertex_field(&s.dofs, x, Field::Pressure).expect("p");
                    let e = lumped_l2_error(&mesh, &geom, &ph, pe);
                    let norm = lumped_l2_norm(&mesh, &geom, pe);
                    rel_p[k] = e / norm;
                    if k == TV_COMPARE.len() - 1 {
                        // Settlement: mean −u_x over the top vertices.
                        let ux = vertex_field(&s.dofs, x, Field::Displacement(0)).expect("u");
                        let top: Vec<f64> = (0..mesh.vertices.len())
                            .filter(|&v| (mesh.vertices[v][0] - p.height_m).abs() < 1e-12)
                            .map(|v| -ux[v])
                            .collect();
                        let w = top.iter().sum::<f64>() / top.len() as f64;
                        let we = exact.settlement(st.time_s).map_err(exact_err)?;
                        settlement_rel = (w - we).abs() / we;
                    }
                }
            }
            Ok(())
        })?;
        Ok((x, sys.dofs.len()))
    })?;
    Ok(TerzaghiLevel {
        rel_p,
        settlement_rel,
        balance: balance.max_relative_defect,
        dt,
        dofs,
        wall,
    })
}

/// Gate: relative L2 pressure error at the finest level \[-\].
pub const REL_P_TOL: f64 = 0.01;

/// `terzaghi`: levels n = 8, 16, 32, 64, dt ∝ h (quick and full alike: 1 s in total).
pub fn run(quick: bool) -> Result<CaseReport> {
    run_with(quick, AssemblyOptions::default())
}

/// [`run`] with assembly `options` (the equal-order study runs it with the pressure
/// stabilisation).
pub fn run_with(_quick: bool, options: AssemblyOptions) -> Result<CaseReport> {
    let exact = Terzaghi::new(case_params()).map_err(exact_err)?;
    let ns: Vec<usize> = vec![8, 16, 32, 64];
    let mut levels = Vec::new();
    let mut pts: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut fail = Vec::new();
    let mut worst_fine = 0.0;
    let mut balance_max = 0.0f64;
    for &n in &ns {
        let l = run_level(&exact, n, options)?;
        let h = exact.params.height_m / n as f64;
        let mut errors = BTreeMap::new();
        for (k, tv) in TV_COMPARE.iter().enumerate() {
            let name = format!("p_rel_l2_tv{tv}");
            errors.insert(name.clone(), l.rel_p[k]);
            pts.entry(name).or_default().push((h, l.rel_p[k]));
        }
        errors.insert("settlement_rel_tv0.2".into(), l.settlement_rel);
        errors.insert("step_balance".into(), l.balance);
        balance_max = balance_max.max(l.balance);
        worst_fine = l.rel_p.iter().fold(0.0f64, |m, v| m.max(*v));
        levels.push(LevelReport {
            h,
            dt: l.dt,
            dofs: l.dofs,
            errors,
            wall_seconds: l.wall,
            extra: BTreeMap::new(),
        });
    }
    if !(worst_fine <= REL_P_TOL) {
        fail.push(format!(
            "relative L2 pressure error {worst_fine:.3e} at the finest level > {REL_P_TOL}"
        ));
    }
    if !(balance_max <= 1e-10) {
        fail.push(format!("per-step volume balance {balance_max:.3e} > 1e-10"));
    }
    // Combined refinement (dt ∝ h): implicit Euler limits the order to 1.
    let (mut obs, mut req) = (BTreeMap::new(), BTreeMap::new());
    for (name, p) in &pts {
        gate(name, &p[p.len() - 3..], 0.9, &mut obs, &mut req, &mut fail);
    }
    Ok(CaseReport {
        case: "terzaghi".into(),
        pass: fail.is_empty(),
        levels,
        observed_order: obs,
        required_order: req,
        extra: BTreeMap::from([
            ("rel_p_l2_finest".to_string(), json!(worst_fine)),
            ("rel_p_l2_tolerance".to_string(), json!(REL_P_TOL)),
            ("compare_at_tv".to_string(), json!(TV_COMPARE)),
        ]),
        failures: fail,
    })
}
