//! Cross-check 2: steady single-phase Darcy pressure, vertebrox's box method vs NGSolve's
//! Galerkin Q1 on the same meshes with the same cell-wise permeability.
//!
//! Unit cube, n³ cells (n = 4, 8, 16), `K = K_0 (1 + ½ sin 2πx_c cos 2πy_c sin πz_c)` evaluated
//! at each cell centre (one material per cell in vertebrox, an L2 order-0 field in NGSolve),
//! μ = 1e-3 Pa s, p = 1000 Pa on `x_min`, 0 on `x_max`, no flow elsewhere, no volume source
//! (so the box method's lumped sources play no role). The solution is genuinely 3D.
//!
//! The two schemes differ by the discretization only (box fluxes through sub-control-volume
//! faces vs Galerkin stiffness). Both converge at O(h²) in the nodal/L2 sense for this smooth
//! coefficient (box method: Ewing, Lin & Lin 2002, FVE L2 estimates; Galerkin Q1: Aubin–Nitsche),
//! so their difference must shrink at order ≈ 2. Gate: fitted order of the relative nodal L2
//! difference ≥ 1.8 over the three levels.

use super::{common_fields, reference_label, CommonFields};
use super::{get_f64, write_json, ReferenceRun};
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::io::{write_vtu, FieldData};
use crate::mesh::{structured_box, HexMesh};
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
pub const CASE: &str = "crosscheck-ngsolve-darcy";
/// Reference output file.
pub const OUTPUT: &str = "ngsolve_darcy.json";
/// Cells per direction of the levels.
pub const LEVELS: [usize; 3] = [4, 8, 16];
/// Required order of the box − Galerkin difference (expected 2; 0.2 margin for the
/// pre-asymptotic coarse level).
pub const REQUIRED_ORDER: f64 = 1.8;

const K0_M2: f64 = 1e-12;
const MU_PA_S: f64 = 1e-3;
const P_IN_PA: f64 = 1000.0;
const P_OUT_PA: f64 = 0.0;

/// Permeability \[m²\] at a cell centre `x`.
pub fn permeability(x: [f64; 3]) -> f64 {
    K0_M2 * (1.0 + 0.5 * (2.0 * PI * x[0]).sin() * (2.0 * PI * x[1]).cos() * (PI * x[2]).sin())
}

/// Level mesh (material id = cell index) and its cell permeabilities.
pub fn mesh(n: usize) -> Result<(HexMesh, Vec<f64>)> {
    let mut m = structured_box([n, n, n], [1.0, 1.0, 1.0])?;
    let k: Vec<f64> = (0..m.cells.len())
        .map(|c| {
            let xs = m.cell_coords(c);
            let xc = std::array::from_fn(|d| xs.iter().map(|v| v[d]).sum::<f64>() / 8.0);
            permeability(xc)
        })
        .collect();
    for (c, mat) in m.material.iter_mut().enumerate() {
        *mat = c as u32;
    }
    Ok((m, k))
}

fn mesh_file(n: usize) -> String {
    format!("darcy_{n}.vtu")
}

/// The reference run.
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "ngsolve_darcy.py",
        inputs: vec!["darcy.params.json".into()],
        output: OUTPUT,
    }
}

/// Write the level meshes (cell data `permeability_m2`) and the parameters.
pub fn write_inputs(dir: &Path) -> Result<()> {
    for n in LEVELS {
        let (m, k) = mesh(n)?;
        write_vtu(
            &dir.join(mesh_file(n)),
            &m,
            &[],
            &[("permeability_m2", FieldData::Scalar(&k))],
        )?;
    }
    write_json(
        dir,
        "darcy.params.json",
        &serde_json::json!({
            "meshes": LEVELS.iter().map(|&n| mesh_file(n)).collect::<Vec<_>>(),
            "mu_pa_s": MU_PA_S,
            "p_in_pa": P_IN_PA,
            "p_out_pa": P_OUT_PA,
        }),
    )
}

/// vertebrox's nodal pressures \[Pa\] on level `n`, the lumped box volumes \[m³\] and wall time \[s\].
pub fn solve(n: usize) -> Result<(Vec<f64>, Vec<f64>, f64)> {
    let (m, k) = mesh(n)?;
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
        materials: k
            .iter()
            .map(|&kc| Material {
                permeability_m2: kc,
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
                value: FieldValue::Constant(P_OUT_PA),
            },
        ],
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: P_IN_PA,
    };
    let mut sys = TpmSystem::new(&m, &geom, &problem, AssemblyOptions::default())?;
    let x = super::solve_steady(&mut sys)?;
    let wall = t0.elapsed().as_secs_f64();
    let p = (0..m.vertices.len())
        .map(|v| x[sys.dofs.index(v, Field::Pressure).expect("pressure")])
        .collect();
    Ok((p, geom.box_volume.clone(), wall))
}

/// Compare vertebrox with the committed NGSolve output in `dir`.
pub fn run(dir: &Path) -> Result<CaseReport> {
    let reference = super::read_reference(dir, OUTPUT)?;
    let ref_levels = super::reference_levels(&reference, OUTPUT, LEVELS.len())?;
    let mut levels = Vec::new();
    let mut failures = Vec::new();
    let (mut l2_pts, mut max_pts) = (Vec::new(), Vec::new());
    let (mut ref_wall_total, mut vx_wall_total) = (0.0, 0.0);
    for (&n, rl) in LEVELS.iter().zip(ref_levels) {
        let p_ref = super::get_rows(rl, OUTPUT, "pressure_pa", 1)?;
        let ref_wall = get_f64(rl, OUTPUT, "wall_seconds")?;
        let (p, vol, wall) = solve(n)?;
        if p_ref.len() != p.len() {
            return Err(Error::invalid(
                format!("{OUTPUT}: level n = {n} pressure_pa"),
                p_ref.len(),
                format!("{} values (regenerate the reference)", p.len()),
            ));
        }
        // Differences relative to the applied pressure drop.
        let dp = P_IN_PA - P_OUT_PA;
        let (mut num, mut den, mut mx) = (0.0, 0.0, 0.0f64);
        for v in 0..p.len() {
            let d = (p[v] - p_ref[v][0]) / dp;
            num += vol[v] * d * d;
            den += vol[v];
            mx = mx.max(d.abs());
        }
        let l2 = (num / den).sqrt();
        let h = 1.0 / n as f64;
        l2_pts.push((h, l2));
        max_pts.push((h, mx));
        ref_wall_total += ref_wall;
        vx_wall_total += wall;
        let mut errors = BTreeMap::new();
        errors.insert("p_l2_rel_difference".to_string(), l2);
        errors.insert("p_max_rel_difference".to_string(), mx);
        let mut extra = BTreeMap::new();
        extra.insert("reference_wall_seconds".into(), serde_json::json!(ref_wall));
        levels.push(LevelReport {
            h,
            dt: 0.0,
            dofs: p.len(),
            errors,
            wall_seconds: wall,
            extra,
        });
    }
    let order_l2 = observed_order(&l2_pts);
    let order_max = observed_order(&max_pts);
    if !super::holds(REQUIRED_ORDER, order_l2) {
        failures.push(format!(
            "observed order of the box − Galerkin L2 difference {order_l2:.3} < {REQUIRED_ORDER}"
        ));
    }
    let finest = l2_pts.last().map_or(f64::NAN, |p| p.1);
    let max_finest = max_pts.last().map_or(f64::NAN, |p| p.1);
    let mut observed = BTreeMap::new();
    observed.insert("p_l2_rel_difference".to_string(), order_l2);
    observed.insert("p_max_rel_difference".to_string(), order_max);
    let mut required = BTreeMap::new();
    required.insert("p_l2_rel_difference".to_string(), REQUIRED_ORDER);
    let mut extra = BTreeMap::new();
    extra.insert("max_rel_difference".into(), serde_json::json!(max_finest));
    extra.insert("l2_rel_difference".into(), serde_json::json!(finest));
    common_fields(
        &mut extra,
        CommonFields {
            quantity: "nodal pressure, box vs Galerkin, relative to Δp (finest level)",
            tolerance: serde_json::json!(format!("order ≥ {REQUIRED_ORDER}")),
            reference_wall_seconds: ref_wall_total,
            vertebrox_wall_seconds: vx_wall_total,
            reference: reference_label(
                &reference,
                "NGSolve",
                "ngsolve_version",
                "H1 order 1 Galerkin, sparsecholesky",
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
