//! The equal-order regime (docs/numerics.md §5): Q1 displacement with Q1-like (box) pressure is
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
//! loaded boundary, and the extremes of p/q_0 over the column (undrained value 1). The
//! oscillation indicator is `sign_changes > 1 || p/q_0 ∉ [−1e-6, 1 + 1e-6]` (one sign change
//! is the physical boundary layer's inflection).
//!
//! Finding: the plain equal-order scheme oscillates at low permeability (p/q_0 alternating
//! near 0 and 2). The fix is the fluid-pressure Laplacian stabilisation
//! ([`crate::assembly::stabilization`], τ = h²/(4(λ_L + 2μ_L)), c_τ = 1), an assembly option.
//!
//! Gates:
//! - the control run (plain and stabilised) is free of oscillations (no sign change) and
//!   bounded (p/q_0 ∈ [−1e-9, 1 + 1e-9]);
//! - the stabilised low-permeability run is not oscillating by the indicator above;
//! - with the stabilisation the other coupled cases keep their gates: Terzaghi (relative L2
//!   pressure error ≤ 1 % at the finest level, order ≥ 0.9, per-step balance ≤ 1e-10) and the
//!   Biot MMS (u L2 ≥ 1.8, u H1 ≥ 0.9, p L2 ≥ 1.8), run here with the stabilisation on.
//!
//! The plain low-permeability run is reported (`oscillates_low_permeability`, expected true).

use super::driver::{check_balance, run_fixed, timed, BalanceMonitor};
use super::report::{CaseReport, LevelReport};
use super::terzaghi::column_problem;
use crate::assembly::stabilization::PressureStabilization;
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
    /// Wall time \[s\].
    pub wall_seconds: f64,
    /// Volume balance of the step.
    pub balance: BalanceMonitor,
}

impl FirstStep {
    /// The oscillation indicator: more than one sign change of the second difference near the
    /// loaded boundary, or p/q_0 outside [−1e-6, 1 + 1e-6].
    pub fn oscillates(&self) -> bool {
        self.sign_changes > 1 || self.p_max_rel > 1.0 + 1e-6 || self.p_min_rel < -1e-6
    }
}

/// Assembly options with the standard pressure stabilisation (c_τ = 1).
pub fn stabilised() -> AssemblyOptions {
    AssemblyOptions {
        pressure_stabilization: PressureStabilization::STANDARD,
        ..AssemblyOptions::default()
    }
}

/// One step of `dt_s` on the column with permeability `k_m2`, assembly `options`.
pub fn first_step(k_m2: f64, dt_s: f64, options: AssemblyOptions) -> Result<FirstStep> {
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
    let mut balance = BalanceMonitor::default();
    let ((x, dofs), wall) = timed(|| {
        let mut sys = TpmSystem::new(&mesh, &geom, &problem, options)?;
        let mut x = sys.initial_state();
        run_fixed(&mut sys, &mut x, 0.0, dt_s, dt_s, |s, _, _| {
            balance.record(s, 1);
            Ok(())
        })?;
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
        balance,
    })
}

/// `equal-order`: one step on 40 cells, plain and stabilised, low permeability and control;
/// then the Terzaghi case and the Biot MMS (quick or full levels) with the stabilisation.
pub fn run(quick: bool) -> Result<CaseReport> {
    let plain = AssemblyOptions::default();
    let stab = stabilised();
    let low = first_step(1e-14, 1e-6, plain)?;
    let low_stab = first_step(1e-14, 1e-6, stab)?;
    let control = first_step(1e-8, 1e-2, plain)?;
    let control_stab = first_step(1e-8, 1e-2, stab)?;
    let mut fail = Vec::new();
    for (label, r) in [("control", &control), ("stabilised control", &control_stab)] {
        if r.sign_changes != 0 {
            fail.push(format!(
                "{label} run (K = 1e-8 m², dt = 1e-2 s) oscillates: {} sign changes",
                r.sign_changes
            ));
        }
        if !(r.p_min_rel >= -1e-9 && r.p_max_rel <= 1.0 + 1e-9) {
            fail.push(format!(
                "{label} run out of [0, q0]: p/q0 in [{:.3e}, {:.3e}]",
                r.p_min_rel, r.p_max_rel
            ));
        }
    }
    if low_stab.oscillates() {
        fail.push(format!(
            "stabilised low-permeability run oscillates: {} sign changes, p/q0 in [{:.3e}, {:.3e}]",
            low_stab.sign_changes, low_stab.p_min_rel, low_stab.p_max_rel
        ));
    }
    for (label, r) in [
        ("plain low", &low),
        ("stabilised low", &low_stab),
        ("plain control", &control),
        ("stabilised control", &control_stab),
    ] {
        check_balance(label, &r.balance, &mut fail);
    }
    // The other coupled cases with the stabilisation on: their gates must hold.
    let terz = super::terzaghi::run_with(quick, stab)?;
    let biot = super::mms::biot_with(quick, stab)?;
    for r in [&terz, &biot] {
        for f in &r.failures {
            fail.push(format!("{} with stabilisation: {f}", r.case));
        }
    }
    let lvl = |r: &FirstStep, dt: f64, k: f64, stabilised: bool| LevelReport {
        h: 1.0 / CELLS as f64,
        dt,
        dofs: r.dofs,
        errors: BTreeMap::from([
            ("sign_changes".to_string(), r.sign_changes as f64),
            ("p_min_over_q0".to_string(), r.p_min_rel),
            ("p_max_over_q0".to_string(), r.p_max_rel),
            ("step_balance".to_string(), r.balance.max_relative_defect),
        ]),
        wall_seconds: r.wall_seconds,
        extra: BTreeMap::from([
            ("permeability_m2".to_string(), json!(k)),
            ("stabilised".to_string(), json!(stabilised)),
            ("oscillates".to_string(), json!(r.oscillates())),
            ("profile_p_over_q0".to_string(), json!(r.profile)),
        ]),
    };
    let mut observed = BTreeMap::new();
    let mut required = BTreeMap::new();
    for (prefix, r) in [("terzaghi_stabilised", &terz), ("biot_stabilised", &biot)] {
        for (k, v) in &r.observed_order {
            observed.insert(format!("{prefix}.{k}"), *v);
        }
        for (k, v) in &r.required_order {
            required.insert(format!("{prefix}.{k}"), *v);
        }
    }
    Ok(CaseReport {
        case: "equal-order".into(),
        pass: fail.is_empty(),
        levels: vec![
            lvl(&low, 1e-6, 1e-14, false),
            lvl(&control, 1e-2, 1e-8, false),
            lvl(&low_stab, 1e-6, 1e-14, true),
            lvl(&control_stab, 1e-2, 1e-8, true),
        ],
        observed_order: observed,
        required_order: required,
        extra: BTreeMap::from([
            (
                "oscillates_low_permeability".to_string(),
                json!(low.oscillates()),
            ),
            (
                "low_permeability_sign_changes".to_string(),
                json!(low.sign_changes),
            ),
            (
                "oscillates_low_permeability_stabilised".to_string(),
                json!(low_stab.oscillates()),
            ),
            (
                "low_permeability_sign_changes_stabilised".to_string(),
                json!(low_stab.sign_changes),
            ),
            (
                "stabilisation".to_string(),
                json!("fluid-pressure Laplacian, tau = h^2/(4(lambda+2mu)) with h^2 -> J J^T (Aguilar et al. 2008), AssemblyOptions::pressure_stabilization"),
            ),
            (
                "terzaghi_stabilised_rel_p_l2_finest".to_string(),
                terz.extra["rel_p_l2_finest"].clone(),
            ),
            (
                "terzaghi_stabilised_levels".to_string(),
                json!(terz.levels),
            ),
            ("biot_stabilised_levels".to_string(), json!(biot.levels)),
            ("window_stations".to_string(), json!(WINDOW)),
        ]),
        failures: fail,
    })
}
