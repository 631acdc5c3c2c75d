//! Cross-check 5: steady 1D Darcy pressure with variable permeability, vertebrox (box method
//! on a hexahedral column) vs FiPy (cell-centred finite volumes), both against the exact
//! solution.
//!
//! `d/dx((K/μ) dp/dx) = 0` on [0, 1] m, p(0) = 1000 Pa, p(1) = 0, `K = K0/(1 + ½ sin 2πx)`,
//! K0 = 1e-12 m², μ = 1e-3 Pa s. The flux is constant, so
//! `p = p_in (1 − G(x))`, `G(x) = ∫₀ˣ K0/K = x + (1 − cos 2πx)/(4π)` (G(1) = 1).
//! vertebrox: `column(N, 1, 0.01)`, one material per cell with K at the cell centre (midpoint
//! sample: the harmonic cell average to O(h²)); FiPy: K exact at its faces. Levels
//! N = 10, 20, 40, 80. Errors: max nodal error / p_in (vertebrox at its vertices, FiPy at its
//! cell centres), and the code-to-code difference (vertebrox's linear interpolant at FiPy's
//! cell centres); all three are O(h²) (second-order two-point fluxes with smooth K): gate
//! fitted order ≥ 1.8.

use super::{common_fields, reference_label, CommonFields};
use super::{get_f64, get_rows, write_json, ReferenceRun};
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::mesh::column::{column, station_vertex};
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use crate::verification::report::observed_order;
use crate::verification::{CaseReport, LevelReport};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

/// Case name.
pub const CASE: &str = "crosscheck-fipy-darcy";
/// Reference output file.
pub const OUTPUT: &str = "fipy_darcy.json";
/// Cells of the levels.
pub const LEVELS: [usize; 4] = [10, 20, 40, 80];
/// Required order of every error (expected 2).
pub const REQUIRED_ORDER: f64 = 1.8;

const K0_M2: f64 = 1e-12;
const AMPLITUDE: f64 = 0.5;
const MU_PA_S: f64 = 1e-3;
const P_IN_PA: f64 = 1000.0;
const LENGTH_M: f64 = 1.0;
const WIDTH_M: f64 = 0.01;

/// K(x) \[m²\].
pub fn permeability(x: f64) -> f64 {
    K0_M2 / (1.0 + AMPLITUDE * (2.0 * PI * x / LENGTH_M).sin())
}

/// Exact pressure \[Pa\].
pub fn exact_pressure(x: f64) -> f64 {
    let g = x + AMPLITUDE * LENGTH_M * (1.0 - (2.0 * PI * x / LENGTH_M).cos()) / (2.0 * PI);
    P_IN_PA * (1.0 - g / LENGTH_M)
}

/// The reference run.
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "fipy_darcy.py",
        inputs: vec!["fipy_darcy.params.json".into()],
        output: OUTPUT,
    }
}

/// Write the parameters (FiPy builds its own 1D grids).
pub fn write_inputs(dir: &Path) -> Result<()> {
    write_json(
        dir,
        "fipy_darcy.params.json",
        &serde_json::json!({
            "k0_m2": K0_M2,
            "amplitude": AMPLITUDE,
            "mu_pa_s": MU_PA_S,
            "p_in_pa": P_IN_PA,
            "p_out_pa": 0.0,
            "length_m": LENGTH_M,
            "levels": LEVELS,
        }),
    )
}

/// vertebrox's pressures at the N + 1 stations \[Pa\] and wall time \[s\].
pub fn solve(n: usize) -> Result<(Vec<f64>, f64)> {
    let mut m = column(n, LENGTH_M, WIDTH_M)?;
    let h = LENGTH_M / n as f64;
    for (c, mat) in m.material.iter_mut().enumerate() {
        *mat = c as u32; // column cell c spans [c h, (c+1) h]
    }
    let t0 = Instant::now();
    let geom = BoxGeometry::new(&m)?;
    let lame = LameParameters::new(1.0, 1.0)?; // unused: rigid skeleton
    let problem = Problem {
        physics: Physics {
            mechanics: Mechanics::Rigid,
            phases: Phases::Single {
                fluid: FluidLaw::newtonian(MU_PA_S)?,
            },
        },
        materials: (0..n)
            .map(|c| Material {
                permeability_m2: permeability((c as f64 + 0.5) * h),
                porosity: 0.3,
                lame,
            })
            .collect(),
        boundary: vec![
            BoundaryCondition::Dirichlet {
                tag: "x_min".into(),
                field: Field::Pressure,
                value: FieldValue::Constant(P_IN_PA),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Pressure,
                value: FieldValue::Constant(0.0),
            },
        ],
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: P_IN_PA,
    };
    let mut sys = TpmSystem::new(&m, &geom, &problem, AssemblyOptions::default())?;
    let x = super::solve_steady(&mut sys)?;
    let wall = t0.elapsed().as_secs_f64();
    // Stations: the column's vertices on the axis y = z = 0.
    let p = (0..=n)
        .map(|i| {
            x[sys
                .dofs
                .index(station_vertex(i), Field::Pressure)
                .expect("pressure")]
        })
        .collect();
    Ok((p, wall))
}

/// Compare vertebrox and the committed FiPy output with the exact solution and each other.
pub fn run(dir: &Path) -> Result<CaseReport> {
    let reference = super::read_reference(dir, OUTPUT)?;
    let ref_levels = super::reference_levels(&reference, OUTPUT, LEVELS.len())?;
    let mut levels = Vec::new();
    let (mut pv, mut pf, mut pd) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ref_wall_total, mut vx_wall_total) = (0.0, 0.0);
    for (&n, rl) in LEVELS.iter().zip(ref_levels) {
        let p_fp: Vec<f64> = get_rows(rl, OUTPUT, "pressure_pa", 1)?
            .into_iter()
            .map(|r| r[0])
            .collect();
        if p_fp.len() != n {
            return Err(Error::invalid(
                format!("{OUTPUT}: level {n} pressure_pa"),
                p_fp.len(),
                format!("{n} cells (regenerate the reference)"),
            ));
        }
        let ref_wall = get_f64(rl, OUTPUT, "wall_seconds")?;
        let (p_vx, wall) = solve(n)?;
        let h = LENGTH_M / n as f64;
        let e_vx = p_vx.iter().enumerate().fold(0.0f64, |m, (i, p)| {
            m.max((p - exact_pressure(i as f64 * h)).abs())
        }) / P_IN_PA;
        let e_fp = p_fp.iter().enumerate().fold(0.0f64, |m, (i, p)| {
            m.max((p - exact_pressure((i as f64 + 0.5) * h)).abs())
        }) / P_IN_PA;
        let d = p_fp.iter().enumerate().fold(0.0f64, |m, (i, p)| {
            m.max((p - 0.5 * (p_vx[i] + p_vx[i + 1])).abs())
        }) / P_IN_PA;
        pv.push((h, e_vx));
        pf.push((h, e_fp));
        pd.push((h, d));
        ref_wall_total += ref_wall;
        vx_wall_total += wall;
        let mut errors = BTreeMap::new();
        errors.insert("vertebrox_p_max".to_string(), e_vx);
        errors.insert("fipy_p_max".to_string(), e_fp);
        errors.insert("vertebrox_fipy_p_max_difference".to_string(), d);
        let mut extra = BTreeMap::new();
        extra.insert("reference_wall_seconds".into(), serde_json::json!(ref_wall));
        levels.push(LevelReport {
            h,
            dt: 0.0,
            dofs: 4 * (n + 1),
            errors,
            wall_seconds: wall,
            extra,
        });
    }
    let mut failures = Vec::new();
    let mut observed = BTreeMap::new();
    let mut required = BTreeMap::new();
    for (name, pts) in [
        ("vertebrox_p_max", &pv),
        ("fipy_p_max", &pf),
        ("vertebrox_fipy_p_max_difference", &pd),
    ] {
        let o = observed_order(pts);
        if !super::holds(REQUIRED_ORDER, o) {
            failures.push(format!("{name}: observed order {o:.3} < {REQUIRED_ORDER}"));
        }
        observed.insert(name.to_string(), o);
        required.insert(name.to_string(), REQUIRED_ORDER);
    }
    let last = LEVELS.len() - 1;
    let mut extra = BTreeMap::new();
    extra.insert("max_rel_difference".into(), serde_json::json!(pd[last].1));
    extra.insert("vertebrox_p_max".into(), serde_json::json!(pv[last].1));
    extra.insert("fipy_p_max".into(), serde_json::json!(pf[last].1));
    common_fields(
        &mut extra,
        CommonFields {
            quantity: "pressure / p_in, max over nodes (finest level, N = 80)",
            tolerance: serde_json::json!(format!("orders ≥ {REQUIRED_ORDER}")),
            reference_wall_seconds: ref_wall_total,
            vertebrox_wall_seconds: vx_wall_total,
            reference: reference_label(
                &reference,
                "FiPy",
                "fipy_version",
                "cell-centred FV, DiffusionTerm, LinearLUSolver",
            ),
        },
    );
    Ok(CaseReport {
        case: CASE.into(),
        pass: failures.is_empty(),
        levels,
        observed_order: observed,
        required_order: required,
        extra,
        failures,
    })
}
