//! Time convergence of implicit Euler, separated from the spatial error (docs/verification.md §3.2):
//! the two-phase Newtonian manufactured solution with the nonlinear time law
//! `TimeLaw::Saturating { T = 1 s }` (τ = 1 − e^(−t)) in plane strain on a fixed slab mesh
//! (n × n × 1 cells of [0, 1]² × [0, 1/n], z faces rollers), t_end = 1 s, dt halved.
//!
//! Two measures per dt: the error against the exact fields (spatial plus temporal; it levels
//! off at the spatial error of the fixed mesh) and the difference to a reference run on the
//! same mesh with dt_ref = dt_min/4 (the spatial error cancels, leaving the temporal error
//! e(dt) − e(dt_ref) ≈ C (dt − dt_ref)). Orders are fitted against dt; the gate is on the
//! self-difference: first order (≥ 0.9) for u, p and s. The spatial studies use
//! `TimeLaw::Linear`, for which implicit Euler is exact in time.
//!
//! Combined refinement: the same problem with h and dt refined together (n = 8, 16, 32, quick
//! 8, 16; dt = 2/n), errors against the exact fields. Asymptotically the first-order time
//! error dominates, so the gates are first order: u ≥ 0.9, p ≥ 0.9, s ≥ 0.8 (the gates of the
//! two-phase manufactured case). Measured on these levels: u 2.07, p 1.33, s 1.43, the spatial
//! orders of the slab study: at dt = 2h the spatial error still outweighs the temporal one.

use super::mms::{gate, run_mms_on, two_phase_setup_dim, CementModel, Stepping};
use super::norms::displacement_errors;
use super::report::{CaseReport, LevelReport};
use crate::assembly::dof_map::DofMap;
use crate::error::Result;
use crate::fe::BoxGeometry;
use crate::mesh::{structured_box, HexMesh};
use manufactured::{Dimension, TimeLaw};
use serde_json::json;
use std::collections::BTreeMap;

/// Final time \[s\].
pub const T_END_S: f64 = 1.0;

fn slab(n: usize) -> Result<HexMesh> {
    structured_box([n, n, 1], [1.0, 1.0, 1.0 / n as f64])
}

/// Differences (u FE L2, p and s lumped L2) between two states on `mesh`.
fn differences(mesh: &HexMesh, dofs: &DofMap, a: &[f64], b: &[f64]) -> Result<[f64; 3]> {
    let geom = BoxGeometry::new(mesh)?;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let u = displacement_errors(mesh, dofs, &d, |_| ([0.0; 3], [[0.0; 3]; 3]))?.l2;
    let bs = dofs.block;
    let (mut p, mut s) = (0.0, 0.0);
    for v in 0..mesh.vertices.len() {
        p += geom.box_volume[v] * d[v * bs + dofs.p].powi(2);
        if let Some(so) = dofs.s {
            s += geom.box_volume[v] * d[v * bs + so].powi(2);
        }
    }
    Ok([u, p.sqrt(), s.sqrt()])
}

/// `time-convergence`: n = 16 (quick: 8), dt = 1/2 … 1/16 (quick: … 1/8), reference dt/4;
/// then the combined refinement (module docs).
pub fn run(quick: bool) -> Result<CaseReport> {
    let setup = two_phase_setup_dim(
        CementModel::Newtonian,
        TimeLaw::Saturating {
            time_constant_s: 1.0,
        },
        Dimension::PlaneStrain,
    )?;
    let (n, dts): (usize, Vec<f64>) = if quick {
        (8, vec![0.5, 0.25, 0.125])
    } else {
        (16, vec![0.5, 0.25, 0.125, 0.0625])
    };
    let dt_ref = dts.last().expect("dts") / 4.0;
    let run = |dt: f64| {
        run_mms_on(
            &setup,
            slab(n)?,
            Stepping::Fixed {
                dt_s: dt,
                t_end_s: T_END_S,
            },
        )
    };
    let reference = run(dt_ref)?;
    let mesh = slab(n)?;
    let dofs = DofMap::new(&setup.physics, mesh.vertices.len());
    let mut levels = Vec::new();
    let mut balances = vec![(dt_ref, reference.balance)];
    let mut pts: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for &dt in &dts {
        let e = run(dt)?;
        let [du, dp, ds] = differences(&mesh, &dofs, &e.state, &reference.state)?;
        let errors = BTreeMap::from([
            ("u_l2".to_string(), e.u_l2),
            ("p_l2".to_string(), e.p_l2),
            ("s_l2".to_string(), e.s_l2),
            ("u_l2_vs_ref".to_string(), du),
            ("p_l2_vs_ref".to_string(), dp),
            ("s_l2_vs_ref".to_string(), ds),
            ("step_balance".to_string(), e.balance.max_relative_defect),
        ]);
        balances.push((dt, e.balance));
        for (k, v) in &errors {
            pts.entry(k.clone()).or_default().push((dt, *v));
        }
        levels.push(LevelReport {
            h: 1.0 / n as f64,
            dt,
            dofs: e.dofs,
            errors,
            wall_seconds: e.wall_seconds,
            extra: BTreeMap::new(),
        });
    }
    // Combined refinement: h and dt halved together.
    let combined_n: &[usize] = if quick { &[8, 16] } else { &[8, 16, 32] };
    let mut combined: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for &nc in combined_n {
        let dt = 2.0 / nc as f64;
        let e = run_mms_on(
            &setup,
            slab(nc)?,
            Stepping::Fixed {
                dt_s: dt,
                t_end_s: T_END_S,
            },
        )?;
        let errors = BTreeMap::from([
            ("combined_u_l2".to_string(), e.u_l2),
            ("combined_p_l2".to_string(), e.p_l2),
            ("combined_s_l2".to_string(), e.s_l2),
            ("step_balance".to_string(), e.balance.max_relative_defect),
        ]);
        balances.push((dt, e.balance));
        for (k, v) in &errors {
            combined
                .entry(k.clone())
                .or_default()
                .push((1.0 / nc as f64, *v));
        }
        levels.push(LevelReport {
            h: 1.0 / nc as f64,
            dt,
            dofs: e.dofs,
            errors,
            wall_seconds: e.wall_seconds,
            extra: BTreeMap::from([("study".to_string(), json!("combined h and dt"))]),
        });
    }
    let (mut obs, mut req, mut fail) = (BTreeMap::new(), BTreeMap::new(), Vec::new());
    for (k, min) in [
        ("combined_u_l2", 0.9),
        ("combined_p_l2", 0.9),
        ("combined_s_l2", 0.8),
    ] {
        gate(k, &combined[k], min, &mut obs, &mut req, &mut fail);
    }
    for (dt, b) in &balances {
        super::driver::check_balance(&format!("dt = {dt}"), b, &mut fail);
    }
    for k in ["u_l2_vs_ref", "p_l2_vs_ref", "s_l2_vs_ref"] {
        gate(k, &pts[k], 0.9, &mut obs, &mut req, &mut fail);
    }
    // Reported, not gated: against the exact fields the error levels off at the spatial error.
    for k in ["u_l2", "p_l2", "s_l2"] {
        obs.insert(k.to_string(), super::report::observed_order(&pts[k]));
    }
    Ok(CaseReport {
        case: "time-convergence".into(),
        pass: fail.is_empty(),
        levels,
        observed_order: obs,
        required_order: req,
        extra: BTreeMap::from([
            (
                "order_fitted_against".to_string(),
                json!("dt (combined_*: h, with dt = 2h)"),
            ),
            (
                "volume_balance".to_string(),
                json!(super::mms::BALANCE_NOTE),
            ),
            ("dt_reference".to_string(), json!(dt_ref)),
            (
                "reference_errors_vs_exact".to_string(),
                json!({"u_l2": reference.u_l2, "p_l2": reference.p_l2, "s_l2": reference.s_l2}),
            ),
        ]),
        failures: fail,
    })
}
