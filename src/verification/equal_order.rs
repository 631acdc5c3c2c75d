//! The equal-order regime (math-reference §5.5): Q1 displacement with Q1-like (box) pressure is
//! not inf-sup stable, so at small K·Δt the pressure near a drained, loaded boundary can show
//! checkerboard oscillations at the first step.
//!
//! Set-up: the Terzaghi column of [`super::terzaghi::column_problem`] along x with n = 40
//! cells, H = 1 m, μ_L = λ_L = 1 MPa, μ_f = 1e-3 Pa s, q_0 = 1 MPa, one implicit-Euler step.
//! - low permeability: K = 1e-14 m², Δt = 1e-6 s (diffusion length √(c_v Δt) ≈ 5e-6 m ≪ h);
//! - control: K = 1e-8 m², Δt = 1e-2 s (√(c_v Δt) ≈ 0.5 m ≫ h, resolved boundary layer).
//!
//! Measured along the column axis (x-station means): the number of sign changes of the
//! discrete second difference `p_{i+1} − 2p_i + p_{i−1}` over the 10 stations nearest the
//! loaded boundary, and the extremes of p/q_0 over the column (undrained value 1).
//! Gate: the control run is free of oscillations (no sign change) and bounded (p/q_0 ∈
//! [−1e-9, 1 + 1e-9]). The low-permeability numbers are reported (diagnostic, not gated):
//! stabilisation would be a change of the discretisation.

use super::driver::{run_fixed, timed};
use super::report::{CaseReport, LevelReport};
use super::terzaghi::column_problem;
use crate::assembly::tpm_system::{vertex_field, AssemblyOptions, TpmSystem};
use crate::error::Result;
use crate::fe::BoxGeometry;
use crate::mesh::column;
use crate::problem::Field;
use manufactured::TerzaghiParams;
use serde_json::json;
use std::collections::BTreeMap;

/// Cells along the column.
pub const CELLS: usize = 40;
/// Stations next to the loaded boundary in the oscillation count.
pub const WINDOW: usize = 10;

/// First-step pressure diagnostics.
#[derive(Debug, Clone)]
pub struct FirstStep {
    /// Sign changes of the second difference near the loaded boundary.
    pub sign_changes: usize,
    /// Smallest p/q_0.
    pub p_min_rel: f64,
    /// Largest p/q_0.
    pub p_max_rel: f64,
    /// Station pressures / q_0, from the base (x = 0) to the loaded top.
    pub profile: Vec<f64>,
    /// Unknowns.
    pub dofs: usize,
    /// Wall time [s].
    pub wall_seconds: f64,
}

/// One step of `dt_s` on the column with permeability `k_m2`.
pub fn first_step(k_m2: f64, dt_s: f64) -> Result<FirstStep> {
    let params = TerzaghiParams {
        height_m: 1.0,
        load_pa: 1e6,
        mu_l_pa: 1e6,
        lambda_l_pa: 1e6,
        permeability_m2: k_m2,
        mu_fluid_pa_s: 1e-3,
    };
    let mesh = column(CELLS, params.height_m, 0.1)?;
    let geom = BoxGeometry::new(&mesh)?;
    let problem = column_problem(&params)?;
    let ((x, dofs), wall) = timed(|| {
        let mut sys = TpmSystem::new(&mesh, &geom, &problem, AssemblyOptions::default())?;
        let mut x = sys.initial_state();
        run_fixed(&mut sys, &mut x, 0.0, dt_s, dt_s, |_, _, _| Ok(()))?;
        Ok((x, sys.dofs))
    })?;
    let p = vertex_field(&dofs, &x, Field::Pressure).expect("pressure");
    let h = params.height_m / CELLS as f64;
    let mut sum = vec![0.0; CELLS + 1];
    let mut cnt = vec![0.0; CELLS + 1];
    for (v, xv) in mesh.vertices.iter().enumerate() {
        let i = ((xv[0] / h).round() as usize).min(CELLS);
        sum[i] += p[v] / params.load_pa;
        cnt[i] += 1.0;
    }
    let profile: Vec<f64> = sum.iter().zip(&cnt).map(|(a, b)| a / b).collect();
    // Second differences at stations CELLS−WINDOW..CELLS−1 (interior, next to the top).
    let d2: Vec<f64> = (CELLS - WINDOW..CELLS)
        .map(|i| profile[i + 1] - 2.0 * profile[i] + profile[i - 1])
        .collect();
    // Differences below round-off relative to the load carry no sign.
    let tiny = 1e-12;
    let signs: Vec<f64> = d2
        .iter()
        .filter(|v| v.abs() > tiny)
        .map(|v| v.signum())
        .collect();
    let sign_changes = signs.windows(2).filter(|w| w[0] != w[1]).count();
    Ok(FirstStep {
        sign_changes,
        p_min_rel: profile.iter().cloned().fold(f64::INFINITY, f64::min),
        p_max_rel: profile.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        profile,
        dofs: dofs.len(),
        wall_seconds: wall,
    })
}

/// `equal-order` (the same in quick and full mode: one step on 40 cells).
pub fn run(_quick: bool) -> Result<CaseReport> {
    let low = first_step(1e-14, 1e-6)?;
    let control = first_step(1e-8, 1e-2)?;
    let mut fail = Vec::new();
    if control.sign_changes != 0 {
        fail.push(format!(
            "control run (K = 1e-8 m², dt = 1e-2 s) oscillates: {} sign changes",
            control.sign_changes
        ));
    }
    if !(control.p_min_rel >= -1e-9 && control.p_max_rel <= 1.0 + 1e-9) {
        fail.push(format!(
            "control run out of [0, q0]: p/q0 in [{:.3e}, {:.3e}]",
            control.p_min_rel, control.p_max_rel
        ));
    }
    let lvl = |r: &FirstStep, dt: f64, k: f64| LevelReport {
        h: 1.0 / CELLS as f64,
        dt,
        dofs: r.dofs,
        errors: BTreeMap::from([
            ("sign_changes".to_string(), r.sign_changes as f64),
            ("p_min_over_q0".to_string(), r.p_min_rel),
            ("p_max_over_q0".to_string(), r.p_max_rel),
        ]),
        wall_seconds: r.wall_seconds,
        extra: BTreeMap::from([
            ("permeability_m2".to_string(), json!(k)),
            ("profile_p_over_q0".to_string(), json!(r.profile)),
        ]),
    };
    Ok(CaseReport {
        case: "equal-order".into(),
        pass: fail.is_empty(),
        levels: vec![lvl(&low, 1e-6, 1e-14), lvl(&control, 1e-2, 1e-8)],
        observed_order: BTreeMap::new(),
        required_order: BTreeMap::new(),
        extra: BTreeMap::from([
            (
                "oscillates_low_permeability".to_string(),
                json!(low.sign_changes > 1 || low.p_max_rel > 1.0 + 1e-6 || low.p_min_rel < -1e-6),
            ),
            (
                "low_permeability_sign_changes".to_string(),
                json!(low.sign_changes),
            ),
            ("window_stations".to_string(), json!(WINDOW)),
        ]),
        failures: fail,
    })
}
