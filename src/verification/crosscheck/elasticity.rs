//! Cross-check 1: linear elasticity, vertebrox vs NGSolve on the same hexahedral mesh.
//!
//! Box `[0, 1] × [0, 0.8] × [0, 0.6]` m, 6 × 5 × 4 cells (anisotropic, so a permuted vertex
//! or dof order shows), two materials (x < 0.5: μ = 3e5, λ = 5e5 Pa; x > 0.5: μ = 1e6,
//! λ = 2e6 Pa). u = 0 on `x_min`, traction t = (200, −1000, 500) Pa on `x_max`, the rest
//! traction-free, body force f = (b0 y z, b1 x², b2 (x + y z)) with b = (4e3, −6e3, 2.5e3) N/m³.
//! vertebrox solves it as the coupled single-phase model with dt = ∞ and p = 0 on every
//! boundary tag (so p ≡ 0 and the momentum balance is plain elasticity).
//!
//! Both codes use Q1 on the same affine cells, and every integrand is a polynomial of degree
//! ≤ 3 per direction that 2×2×2 Gauss (vertebrox) and NGSolve's rule (bonus_intorder = 3) integrate
//! exactly; the traction is constant, which vertebrox's one-point-per-corner-piece rule also
//! integrates exactly. Same discrete problem ⇒ nodal displacements agree to the round-off of
//! two direct solvers: gate `max |u_vx − u_ng| / max |u_ng| ≤ 1e-8`.

use super::{common_fields, reference_label, CommonFields};
use super::{get_f64, get_rows, max_rel_difference, write_json, ReferenceRun};
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::Result;
use crate::fe::BoxGeometry;
use crate::io::{write_vtu, FieldData};
use crate::mesh::{structured_box, HexMesh, BOX_TAGS};
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem, VolumeSources,
};
use crate::verification::{CaseReport, LevelReport};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Case name.
pub const CASE: &str = "crosscheck-ngsolve-elasticity";
/// Reference output file.
pub const OUTPUT: &str = "ngsolve_elasticity.json";
/// Gate on the nodal displacement difference (two direct solves of the same system; the
/// condition number here is ~1e4, so round-off differences are ~1e-12).
pub const TOLERANCE: f64 = 1e-8;

const CELLS: [usize; 3] = [6, 5, 4];
const SIZE_M: [f64; 3] = [1.0, 0.8, 0.6];
/// (μ, λ) \[Pa\] of material 0 (x < 0.5) and 1 (x > 0.5).
const LAME_PA: [(f64, f64); 2] = [(3e5, 5e5), (1e6, 2e6)];
const TRACTION_PA: [f64; 3] = [200.0, -1000.0, 500.0];
const BODY_FORCE: [f64; 3] = [4e3, -6e3, 2.5e3];

/// The mesh (material 1 where the cell centre has x > 0.5).
pub fn mesh() -> Result<HexMesh> {
    let mut m = structured_box(CELLS, SIZE_M)?;
    for c in 0..m.cells.len() {
        let xc: f64 = m.cell_coords(c).iter().map(|v| v[0]).sum::<f64>() / 8.0;
        m.material[c] = u32::from(xc > 0.5);
    }
    Ok(m)
}

/// f \[N/m³\] at `x`.
fn body_force(x: [f64; 3]) -> [f64; 3] {
    let b = BODY_FORCE;
    [
        b[0] * x[1] * x[2],
        b[1] * x[0] * x[0],
        b[2] * (x[0] + x[1] * x[2]),
    ]
}

struct BodyForce;

impl VolumeSources for BodyForce {
    fn momentum(&self, x: [f64; 3], _t: f64) -> [f64; 3] {
        body_force(x)
    }
    fn first_fluid(&self, _x: [f64; 3], _t: f64) -> f64 {
        0.0
    }
    fn second_fluid(&self, _x: [f64; 3], _t: f64) -> f64 {
        0.0
    }
}

/// The reference run.
pub fn reference_run() -> ReferenceRun {
    ReferenceRun {
        case: CASE,
        script: "ngsolve_elasticity.py",
        inputs: vec!["elasticity.vtu".into(), "elasticity.params.json".into()],
        output: OUTPUT,
    }
}

/// Write the mesh (with cell data `mu_pa`, `lambda_pa`) and the load parameters.
pub fn write_inputs(dir: &Path) -> Result<()> {
    let m = mesh()?;
    let mu: Vec<f64> = m.material.iter().map(|&k| LAME_PA[k as usize].0).collect();
    let lam: Vec<f64> = m.material.iter().map(|&k| LAME_PA[k as usize].1).collect();
    write_vtu(
        &dir.join("elasticity.vtu"),
        &m,
        &[],
        &[
            ("mu_pa", FieldData::Scalar(&mu)),
            ("lambda_pa", FieldData::Scalar(&lam)),
        ],
    )?;
    write_json(
        dir,
        "elasticity.params.json",
        &serde_json::json!({
            "body_force_coefficients": BODY_FORCE,
            "traction_pa": TRACTION_PA,
        }),
    )
}

/// vertebrox's nodal displacements \[m\] and the solve's wall time \[s\].
pub fn solve() -> Result<(Vec<[f64; 3]>, f64, usize)> {
    let m = mesh()?;
    let t0 = Instant::now();
    let geom = BoxGeometry::new(&m)?;
    let materials = LAME_PA
        .iter()
        .map(|&(mu, lam)| {
            Ok(Material {
                permeability_m2: 1e-12,
                porosity: 0.3,
                lame: LameParameters::new(mu, lam)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut boundary: Vec<BoundaryCondition> = (0..3)
        .map(|k| BoundaryCondition::Dirichlet {
            tag: "x_min".into(),
            field: Field::Displacement(k),
            value: FieldValue::Constant(0.0),
        })
        .collect();
    boundary.push(BoundaryCondition::Traction {
        tag: "x_max".into(),
        traction_pa: TRACTION_PA,
    });
    for tag in BOX_TAGS {
        boundary.push(BoundaryCondition::Dirichlet {
            tag: tag.into(),
            field: Field::Pressure,
            value: FieldValue::Constant(0.0),
        });
    }
    let problem = Problem {
        physics: Physics {
            mechanics: Mechanics::Coupled,
            phases: Phases::Single {
                fluid: FluidLaw::newtonian(1e-3)?,
            },
        },
        materials,
        boundary,
        sources: Some(Arc::new(BodyForce)),
        initial: InitialState::default(),
        pressure_scale_pa: 1e3,
    };
    let mut sys = TpmSystem::new(&m, &geom, &problem, AssemblyOptions::default())?;
    let x = super::solve_steady(&mut sys)?;
    let wall = t0.elapsed().as_secs_f64();
    let u = (0..m.vertices.len())
        .map(|v| {
            std::array::from_fn(|k| {
                x[sys
                    .dofs
                    .index(v, Field::Displacement(k as u8))
                    .expect("coupled physics has displacement")]
            })
        })
        .collect();
    Ok((u, wall, sys.dofs.len()))
}

/// Compare vertebrox with the committed NGSolve output in `dir`.
pub fn run(dir: &Path) -> Result<CaseReport> {
    let reference = super::read_reference(dir, OUTPUT)?;
    let u_ref = get_rows(&reference, OUTPUT, "displacement_m", 3)?;
    let ref_wall = get_f64(&reference, OUTPUT, "wall_seconds")?;
    let (u, wall, dofs) = solve()?;
    let mut failures = Vec::new();
    if u_ref.len() != u.len() {
        failures.push(format!(
            "reference has {} vertices, the mesh {}: regenerate {OUTPUT}",
            u_ref.len(),
            u.len()
        ));
    }
    let a: Vec<f64> = u.iter().flatten().copied().collect();
    let b: Vec<f64> = u_ref.iter().flatten().copied().collect();
    let diff = if a.len() == b.len() {
        max_rel_difference(&a, &b)
    } else {
        f64::INFINITY
    };
    if !super::holds(diff, TOLERANCE) {
        failures.push(format!(
            "max relative nodal displacement difference {diff:.3e} > {TOLERANCE:e}"
        ));
    }
    let h = SIZE_M[0] / CELLS[0] as f64;
    let mut errors = BTreeMap::new();
    errors.insert("u_max_rel_difference".to_string(), diff);
    let mut extra = BTreeMap::new();
    extra.insert("max_rel_difference".into(), serde_json::json!(diff));
    common_fields(
        &mut extra,
        CommonFields {
            quantity: "nodal displacement u",
            tolerance: serde_json::json!(TOLERANCE),
            reference_wall_seconds: ref_wall,
            vertebrox_wall_seconds: wall,
            reference: reference_label(
                &reference,
                "NGSolve",
                "ngsolve_version",
                "H1 order 1, sparsecholesky",
            ),
        },
    );
    let mut level_extra = BTreeMap::new();
    level_extra.insert("reference_wall_seconds".into(), serde_json::json!(ref_wall));
    Ok(CaseReport {
        case: CASE.into(),
        pass: failures.is_empty(),
        levels: vec![LevelReport {
            h,
            dt: 0.0,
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
