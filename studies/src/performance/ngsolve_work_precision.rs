//! Work against error, vertebrox vs NGSolve, for Q1 elasticity and Q1 Darcy on uniform
//! hexahedral unit cubes (n³ cells of [`fn@structured_box`]), measured side by side in one run,
//! one thread each (issue 9).
//!
//! - **elasticity**: μ = λ = 1 Pa, exact u = (0.01, 0.02, 0.03) m · sin πx sin πy sin πz
//!   (u = 0 on the whole boundary), body force f = −div σ(u) ([`elasticity_body_force`]).
//!   vertebrox solves it as the coupled single-phase model with dt = ∞ and p = 0 on the
//!   boundary (p ≡ 0), as the elasticity cross-check does.
//! - **darcy**: −div(K ∇p) = f with K = 1 + ½ sin 2πx \[m²\], μ = 1 Pa s, exact
//!   p = sin πx sin πy sin πz \[Pa\], p = exact on the boundary ([`darcy_source`]). vertebrox:
//!   rigid single-phase steady box method, K evaluated at each cell centre.
//!
//! vertebrox's run per level: set-up (geometry, `TpmSystem::new`), one assembly of residual
//! and Jacobian at the initial state, then the linear Newton step J dx = −r solved (a) by the
//! existing Newton path with `LinearSolverChoice::Direct` (sparse LU of the whole Jacobian;
//! only up to `direct_max_dofs`) and (b) by [`crate::pcg`] on the assembled Jacobian:
//! with dt = ∞ the pressure rows do not depend on u, so J is block lower triangular
//! (pressure first, then displacement: [`block_triangular_pcg`]), and each diagonal block, its
//! Dirichlet rows eliminated, is SPD. Everything of vertebrox runs in a one-thread rayon pool.
//! L2 errors sqrt(∫ |u_h − u|² dx) with 4 Gauss points per direction on every cell, the same
//! rule as NGSolve's (integration order 7). Time ratios at equal error interpolate NGSolve's
//! times in log–log at vertebrox's error ([`super::work_precision::time_at_error`]).

use super::work_precision::{reference_python, time_at_error};
use crate::pcg::{PcgInfo, PcgParams, PreconditionerKind, ReducedSpd};
use serde::Serialize;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::error::{Error, Result};
use vertebrox::fe::{cell_quadrature, BoxGeometry};
use vertebrox::mesh::{structured_box, HexMesh, BOX_TAGS};
use vertebrox::physics::flux_closure::FluidLaw;
use vertebrox::physics::hooke::LameParameters;
use vertebrox::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem, VolumeSources,
};
use vertebrox::solver::csc_matrix::CscMatrix;
use vertebrox::solver::newton::{LinearSolverChoice, Newton, NewtonParams, NonlinearSystem};

/// Amplitudes of the exact displacement \[m\].
pub const ELASTICITY_AMPLITUDE_M: [f64; 3] = [0.01, 0.02, 0.03];
/// Lamé parameters μ = λ \[Pa\] of the elasticity case.
const LAME_PA: f64 = 1.0;

/// The two cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Case {
    /// Q1 elasticity (coupled model with p ≡ 0).
    Elasticity,
    /// Q1 Darcy (rigid single phase).
    Darcy,
}

impl Case {
    /// Name used by the NGSolve script.
    pub fn name(self) -> &'static str {
        match self {
            Case::Elasticity => "elasticity",
            Case::Darcy => "darcy",
        }
    }
}

/// S(x) = sin πx sin πy sin πz.
fn sines(x: [f64; 3]) -> f64 {
    (PI * x[0]).sin() * (PI * x[1]).sin() * (PI * x[2]).sin()
}

/// Exact displacement u = a S(x) \[m\].
pub fn elasticity_exact(x: [f64; 3]) -> [f64; 3] {
    let s = sines(x);
    ELASTICITY_AMPLITUDE_M.map(|a| a * s)
}

/// f = −div σ(u) = −(μ Δu + (μ + λ) ∇ div u) for u = a S \[N/m³\], μ = λ = 1: with the Hessian
/// H of S (H_ii = −π² S, H_ij = π² cos πx_i cos πx_j sin πx_k, k ∉ {i, j}) and ΔS = −3π² S,
/// f_i = 3π² μ a_i S − (μ + λ) Σ_j H_ij a_j.
pub fn elasticity_body_force(x: [f64; 3]) -> [f64; 3] {
    let (mu, lam) = (LAME_PA, LAME_PA);
    let s = sines(x);
    let c = x.map(|v| (PI * v).cos());
    let sn = x.map(|v| (PI * v).sin());
    let a = ELASTICITY_AMPLITUDE_M;
    std::array::from_fn(|i| {
        let mut hdot = 0.0;
        for j in 0..3 {
            let h = if i == j {
                -PI * PI * s
            } else {
                let k = 3 - i - j;
                PI * PI * c[i] * c[j] * sn[k]
            };
            hdot += h * a[j];
        }
        3.0 * PI * PI * mu * a[i] * s - (mu + lam) * hdot
    })
}

/// K(x) = 1 + ½ sin 2πx \[m²\].
pub fn darcy_permeability(x: [f64; 3]) -> f64 {
    1.0 + 0.5 * (2.0 * PI * x[0]).sin()
}

/// Exact pressure p = S(x) \[Pa\].
pub fn darcy_exact(x: [f64; 3]) -> f64 {
    sines(x)
}

/// f = −div(K ∇p) = −K'(x) ∂p/∂x + 3π² K S for p = S, K' = π cos 2πx \[1/s with μ = 1 Pa s\].
pub fn darcy_source(x: [f64; 3]) -> f64 {
    let dk = PI * (2.0 * PI * x[0]).cos();
    let dpdx = PI * (PI * x[0]).cos() * (PI * x[1]).sin() * (PI * x[2]).sin();
    -dk * dpdx + 3.0 * PI * PI * darcy_permeability(x) * sines(x)
}

struct Sources(Case);

impl VolumeSources for Sources {
    fn momentum(&self, x: [f64; 3], _t: f64) -> [f64; 3] {
        match self.0 {
            Case::Elasticity => elasticity_body_force(x),
            Case::Darcy => [0.0; 3],
        }
    }
    fn first_fluid(&self, x: [f64; 3], _t: f64) -> f64 {
        match self.0 {
            Case::Elasticity => 0.0,
            Case::Darcy => darcy_source(x),
        }
    }
    fn second_fluid(&self, _x: [f64; 3], _t: f64) -> f64 {
        0.0
    }
}

/// The level mesh (for Darcy: material id = cell index, K at the cell centre) and problem.
pub fn problem(case: Case, n: usize) -> Result<(HexMesh, Problem)> {
    let mut mesh = structured_box([n, n, n], [1.0, 1.0, 1.0])?;
    let lame = LameParameters::new(LAME_PA, LAME_PA)?;
    let mut boundary = Vec::new();
    let (mechanics, materials) = match case {
        Case::Elasticity => {
            for tag in BOX_TAGS {
                for k in 0..3 {
                    boundary.push(BoundaryCondition::Dirichlet {
                        tag: tag.into(),
                        field: Field::Displacement(k),
                        value: FieldValue::Constant(0.0),
                    });
                }
                boundary.push(BoundaryCondition::Dirichlet {
                    tag: tag.into(),
                    field: Field::Pressure,
                    value: FieldValue::Constant(0.0),
                });
            }
            let m = Material {
                permeability_m2: 1.0,
                porosity: 0.3,
                lame,
            };
            (Mechanics::Coupled, vec![m])
        }
        Case::Darcy => {
            let exact = FieldValue::Function(Arc::new(|x, _t| darcy_exact(x)));
            for tag in BOX_TAGS {
                boundary.push(BoundaryCondition::Dirichlet {
                    tag: tag.into(),
                    field: Field::Pressure,
                    value: exact.clone(),
                });
            }
            let mut mats = Vec::with_capacity(mesh.cells.len());
            for c in 0..mesh.cells.len() {
                let xs = mesh.cell_coords(c);
                let xc = std::array::from_fn(|d| xs.iter().map(|v| v[d]).sum::<f64>() / 8.0);
                mats.push(Material {
                    permeability_m2: darcy_permeability(xc),
                    porosity: 0.3,
                    lame,
                });
                mesh.material[c] = c as u32;
            }
            (Mechanics::Rigid, mats)
        }
    };
    let problem = Problem {
        physics: Physics {
            mechanics,
            phases: Phases::Single {
                fluid: FluidLaw::newtonian(1.0)?,
            },
        },
        materials,
        boundary,
        sources: Some(Arc::new(Sources(case))),
        initial: InitialState::default(),
        pressure_scale_pa: 1.0,
    };
    Ok((mesh, problem))
}

/// Solve J dx = t by PCG for a J that is block lower triangular in the unknown groups
/// `groups` (in solve order): group g's rows do not depend on the unknowns of later groups
/// (checked: an error otherwise). Each group's diagonal block is reduced by [`ReducedSpd`]
/// (Dirichlet rows eliminated) and solved by PCG with `kind` (block Jacobi blocks = the group's
/// unknowns of a vertex, `block` unknowns per vertex). Returns one [`PcgInfo`] per group.
pub fn block_triangular_pcg(
    j: &CscMatrix,
    t: &[f64],
    dx: &mut [f64],
    groups: &[Vec<bool>],
    block: usize,
    kind: PreconditionerKind,
    params: &PcgParams,
) -> Result<Vec<BlockSolve>> {
    let n = j.n;
    let mut order = vec![usize::MAX; n];
    for (g, sel) in groups.iter().enumerate() {
        for (i, _) in sel.iter().enumerate().filter(|(_, s)| **s) {
            order[i] = g;
        }
    }
    if order.contains(&usize::MAX) {
        return Err(Error::invalid(
            "block_triangular_pcg groups",
            "an unknown in no group",
            "groups covering every unknown",
        ));
    }
    for c in 0..n {
        for k in j.col_ptr[c]..j.col_ptr[c + 1] {
            let r = j.row_idx[k];
            if order[r] < order[c] && j.values[k] != 0.0 {
                return Err(Error::numerical(
                    "block_triangular_pcg",
                    format!(
                        "J[{r},{c}] = {:e}: rows of group {} depend on group {} (not block lower triangular)",
                        j.values[k], order[r], order[c]
                    ),
                ));
            }
        }
    }
    dx.iter_mut().for_each(|v| *v = 0.0);
    let mut infos = Vec::new();
    let mut jdx = vec![0.0; n];
    for sel in groups {
        // Right-hand side of this group: t − J dx with the earlier groups' dx (this group's
        // and the later groups' dx are still zero; before the first group all of dx is).
        if dx.iter().any(|&v| v != 0.0) {
            j.mul_vec(dx, &mut jdx);
        }
        let rhs: Vec<f64> = t.iter().zip(&jdx).map(|(a, b)| a - b).collect();
        let t0 = Instant::now();
        let red = ReducedSpd::new(j, Some(sel))?;
        let vg = red.vertex_groups(block);
        let pre = red.preconditioner(kind, Some(&vg))?;
        let setup_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let pcg = red.solve(&rhs, dx, pre.as_ref(), params)?;
        infos.push(BlockSolve {
            pcg,
            setup_s,
            cg_s: t1.elapsed().as_secs_f64(),
        });
    }
    Ok(infos)
}

/// One diagonal block of [`block_triangular_pcg`].
#[derive(Debug, Clone, Copy)]
pub struct BlockSolve {
    /// The PCG result.
    pub pcg: PcgInfo,
    /// Reduction (Dirichlet elimination, symmetry check) and preconditioner set-up \[s\].
    pub setup_s: f64,
    /// CG iterations \[s\].
    pub cg_s: f64,
}

/// One PCG solve of one level.
#[derive(Debug, Clone, Serialize)]
pub struct PcgRun {
    /// Preconditioner label.
    pub preconditioner: String,
    /// Wall time of the whole solve (right-hand sides, reduction, preconditioner set-up and
    /// iterations of every block) \[s\].
    pub solve_s: f64,
    /// Of which: reduction and preconditioner set-up, all blocks \[s\].
    pub setup_s: f64,
    /// Of which: CG iterations, all blocks \[s\].
    pub cg_s: f64,
    /// CG iterations of the displacement (elasticity) or pressure (Darcy) block.
    pub iterations: usize,
    /// CG iterations of the other (pressure) block of the elasticity case (p ≡ 0: zero).
    pub other_block_iterations: usize,
    /// Final relative residual of the main block.
    pub relative_residual: f64,
    /// L2 error of the solution against the exact field.
    pub l2_error: f64,
    /// ‖x_pcg − x_direct‖₂ / ‖x_direct‖₂ over the field's unknowns, when the direct run exists.
    pub rel_difference_to_direct: Option<f64>,
}

/// vertebrox at one level.
#[derive(Debug, Clone, Serialize)]
pub struct VertebroxLevel {
    /// Cells per direction.
    pub n: usize,
    /// Unknowns of the solved field (3 per vertex for elasticity, 1 for Darcy), as NGSolve
    /// counts them.
    pub field_dofs: usize,
    /// Unknowns of vertebrox's system (the coupled model adds p per vertex).
    pub system_dofs: usize,
    /// Geometry and `TpmSystem::new` \[s\].
    pub setup_s: f64,
    /// One residual + Jacobian assembly \[s\].
    pub assembly_s: f64,
    /// PCG runs, one per preconditioner.
    pub pcg: Vec<PcgRun>,
    /// Wall time of Newton with the direct LU (includes its own assemblies) \[s\].
    pub direct_newton_s: Option<f64>,
    /// LU factorization and solves inside it \[s\].
    pub direct_solve_s: Option<f64>,
    /// Newton iterations of the direct run.
    pub direct_newton_iterations: Option<u32>,
    /// L2 error of the direct solution.
    pub direct_l2_error: Option<f64>,
}

impl VertebroxLevel {
    /// The fastest PCG run.
    pub fn best_pcg(&self) -> Option<&PcgRun> {
        self.pcg
            .iter()
            .min_by(|a, b| a.solve_s.total_cmp(&b.solve_s))
    }
}

/// L2 error of the Q1 field of `field` (vertex values) against `exact` (4 Gauss points per
/// direction); `comps` components per vertex.
fn l2_error(
    mesh: &HexMesh,
    values: &[Vec<f64>],
    exact: &dyn Fn([f64; 3]) -> Vec<f64>,
) -> Result<f64> {
    let mut e2 = 0.0;
    for c in 0..mesh.cells.len() {
        for q in cell_quadrature(mesh, c, 4)? {
            let ex = exact(q.x);
            for (k, vk) in values.iter().enumerate() {
                let uh: f64 = (0..8).map(|a| q.shape[a] * vk[mesh.cells[c][a]]).sum();
                e2 += q.weight * (uh - ex[k]).powi(2);
            }
        }
    }
    Ok(e2.sqrt())
}

fn fields_of(sys: &TpmSystem, case: Case, x: &[f64]) -> Vec<Vec<f64>> {
    let fields: Vec<Field> = match case {
        Case::Elasticity => (0..3).map(Field::Displacement).collect(),
        Case::Darcy => vec![Field::Pressure],
    };
    fields
        .iter()
        .map(|&f| {
            (0..sys.dofs.n_vertices)
                .map(|v| sys.dofs.index(v, f).map_or(0.0, |i| x[i]))
                .collect()
        })
        .collect()
}

fn exact_of(case: Case) -> impl Fn([f64; 3]) -> Vec<f64> {
    move |x| match case {
        Case::Elasticity => elasticity_exact(x).to_vec(),
        Case::Darcy => vec![darcy_exact(x)],
    }
}

/// Preconditioners tried for a case.
pub fn preconditioners(case: Case) -> Vec<PreconditionerKind> {
    match case {
        Case::Elasticity => vec![
            PreconditionerKind::Jacobi,
            PreconditionerKind::BlockJacobi { block_size: 3 },
            PreconditionerKind::Ssor { omega: 1.0 },
            PreconditionerKind::Ic0,
        ],
        Case::Darcy => vec![
            PreconditionerKind::Jacobi,
            PreconditionerKind::Ssor { omega: 1.0 },
            PreconditionerKind::Ic0,
        ],
    }
}

/// Measure vertebrox at level `n` (one thread): PCG with every preconditioner of
/// [`preconditioners`] at `rel_tol`, and the direct Newton path when the system has at most
/// `direct_max_dofs` unknowns.
pub fn measure_vertebrox(
    case: Case,
    n: usize,
    rel_tol: f64,
    direct_max_dofs: usize,
) -> Result<VertebroxLevel> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::numerical("thread pool", e.to_string()))?;
    pool.install(|| measure_serial(case, n, rel_tol, direct_max_dofs))
}

fn measure_serial(
    case: Case,
    n: usize,
    rel_tol: f64,
    direct_max_dofs: usize,
) -> Result<VertebroxLevel> {
    let (mesh, problem) = problem(case, n)?;
    let t0 = Instant::now();
    let geom = BoxGeometry::new(&mesh)?;
    let mut sys = TpmSystem::new(&mesh, &geom, &problem, AssemblyOptions::default())?;
    sys.dt_s = f64::INFINITY;
    sys.time_s = 0.0;
    let setup_s = t0.elapsed().as_secs_f64();
    let mut x0 = sys.initial_state();
    sys.impose_dirichlet(&mut x0, 0.0);
    let nd = sys.len();
    let mut r = vec![0.0; nd];
    let mut jac = sys.jacobian_pattern();
    let t1 = Instant::now();
    sys.evaluate(&x0, &mut r, Some(&mut jac))?;
    let assembly_s = t1.elapsed().as_secs_f64();
    let exact = exact_of(case);
    // (a) Direct Newton.
    let mut direct = None;
    if nd <= direct_max_dofs {
        let mut newton = Newton::new(
            &sys,
            NewtonParams {
                residual_tol: 1e-12,
                linear_solver: LinearSolverChoice::Direct,
                ..NewtonParams::default()
            },
        );
        let mut x = x0.clone();
        let t = Instant::now();
        let info = newton.solve(&mut sys, &mut x)?;
        let wall = t.elapsed().as_secs_f64();
        direct = Some((x, info, wall));
    }
    // (b) PCG on the assembled Jacobian: J dx = −r.
    let bs = sys.dofs.block;
    let groups: Vec<Vec<bool>> = match sys.dofs.u {
        Some(u) => vec![
            (0..nd).map(|i| i % bs == sys.dofs.p).collect(),
            (0..nd).map(|i| (u..u + 3).contains(&(i % bs))).collect(),
        ],
        None => vec![vec![true; nd]],
    };
    let t_rhs: Vec<f64> = r.iter().map(|v| -v).collect();
    let params = PcgParams {
        rel_tol,
        max_iterations: 20_000,
    };
    let field_ref = direct.as_ref().map(|(x, _, _)| fields_of(&sys, case, x));
    let mut pcg = Vec::new();
    for kind in preconditioners(case) {
        let mut dx = vec![0.0; nd];
        let t = Instant::now();
        let infos = block_triangular_pcg(&jac, &t_rhs, &mut dx, &groups, bs, kind, &params)?;
        let solve_s = t.elapsed().as_secs_f64();
        let x: Vec<f64> = x0.iter().zip(&dx).map(|(a, b)| a + b).collect();
        let fields = fields_of(&sys, case, &x);
        let main = infos.last().map(|b| b.pcg).unwrap_or_default();
        let rel_difference_to_direct = field_ref.as_ref().map(|fr| {
            let (mut num, mut den) = (0.0, 0.0);
            for (a, b) in fields.iter().flatten().zip(fr.iter().flatten()) {
                num += (a - b) * (a - b);
                den += b * b;
            }
            (num / den).sqrt()
        });
        pcg.push(PcgRun {
            preconditioner: kind.label(),
            solve_s,
            setup_s: infos.iter().map(|b| b.setup_s).sum(),
            cg_s: infos.iter().map(|b| b.cg_s).sum(),
            iterations: main.iterations,
            other_block_iterations: if infos.len() > 1 {
                infos[0].pcg.iterations
            } else {
                0
            },
            relative_residual: main.relative_residual,
            l2_error: l2_error(&mesh, &fields, &exact)?,
            rel_difference_to_direct,
        });
    }
    let field_dofs = match case {
        Case::Elasticity => 3 * mesh.vertices.len(),
        Case::Darcy => mesh.vertices.len(),
    };
    let (direct_newton_s, direct_solve_s, direct_newton_iterations, direct_l2_error) = match &direct
    {
        Some((x, info, wall)) => (
            Some(*wall),
            Some(info.linear_solver_seconds),
            Some(info.iterations),
            Some(l2_error(&mesh, &fields_of(&sys, case, x), &exact)?),
        ),
        None => (None, None, None, None),
    };
    Ok(VertebroxLevel {
        n,
        field_dofs,
        system_dofs: nd,
        setup_s,
        assembly_s,
        pcg,
        direct_newton_s,
        direct_solve_s,
        direct_newton_iterations,
        direct_l2_error,
    })
}

/// NGSolve at one level (its own timings).
#[derive(Debug, Clone, Serialize)]
pub struct NgsolveLevel {
    /// Cells per direction.
    pub n: usize,
    /// Unknowns (H1 order 1, including Dirichlet ones).
    pub dofs: usize,
    /// Space, forms, assembly, boundary values \[s\].
    pub assembly_s: f64,
    /// Jacobi-CG solve \[s\].
    pub cg_s: f64,
    /// CG iterations.
    pub cg_iterations: usize,
    /// L2 error of the CG solution.
    pub cg_l2_error: f64,
    /// sparsecholesky factorization + solve \[s\] (small levels only).
    pub cholesky_s: Option<f64>,
    /// L2 error of the sparsecholesky solution.
    pub cholesky_l2_error: Option<f64>,
}

/// One case: both codes at all levels.
#[derive(Debug, Clone, Serialize)]
pub struct CaseComparison {
    /// Case.
    pub case: Case,
    /// Cells per direction.
    pub levels: Vec<usize>,
    /// vertebrox per level.
    pub vertebrox: Vec<VertebroxLevel>,
    /// NGSolve per level (empty when it did not run).
    pub ngsolve: Vec<NgsolveLevel>,
    /// NGSolve version.
    pub ngsolve_version: Option<String>,
    /// For each vertebrox level whose error lies inside NGSolve's error range: (vertebrox L2
    /// error, NGSolve CG solve time interpolated at that error / vertebrox's fastest PCG solve).
    pub solve_ratio_at_equal_error: Vec<(f64, f64)>,
    /// The same for the whole: NGSolve assembly + CG against vertebrox set-up + assembly + PCG.
    pub total_ratio_at_equal_error: Vec<(f64, f64)>,
    /// Why NGSolve did not run, if it did not.
    pub ngsolve_note: Option<String>,
}

/// Both cases.
#[derive(Debug, Clone, Serialize)]
pub struct NgsolveWorkPrecision {
    /// Relative CG tolerance of both codes (vertebrox: ‖r‖₂/‖b‖₂; NGSolve: its preconditioned
    /// residual norm relative to the initial one).
    pub rel_tol: f64,
    /// Elasticity.
    pub elasticity: CaseComparison,
    /// Darcy.
    pub darcy: CaseComparison,
}

/// Sizes of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct NgsolvePlan {
    /// Cells per direction of the elasticity levels.
    pub elasticity_levels: Vec<usize>,
    /// Cells per direction of the Darcy levels.
    pub darcy_levels: Vec<usize>,
    /// Largest vertebrox system solved also by the direct Newton path \[unknowns\].
    pub direct_max_dofs: usize,
    /// Largest NGSolve system solved also by sparsecholesky \[unknowns\].
    pub cholesky_max_dofs: usize,
    /// CG tolerance.
    pub rel_tol: f64,
}

impl NgsolvePlan {
    /// Full: elasticity 8³, 16³, 32³ and Darcy 16³, 32³, 64³; quick: the two smallest of each.
    pub fn new(quick: bool) -> Self {
        let (e, d) = if quick {
            (vec![8, 16], vec![16, 32])
        } else {
            (vec![8, 16, 32], vec![16, 32, 64])
        };
        NgsolvePlan {
            elasticity_levels: e,
            darcy_levels: d,
            direct_max_dofs: 40_000,
            cholesky_max_dofs: 40_000,
            rel_tol: 1e-8,
        }
    }
}

fn run_ngsolve(
    python: &Path,
    case: Case,
    plan: &NgsolvePlan,
    levels: &[usize],
    dir: &Path,
) -> Result<serde_json::Value> {
    let params = dir.join(format!("ngsolve_wp_{}.params.json", case.name()));
    let out = dir.join(format!("ngsolve_wp_{}.json", case.name()));
    let v = serde_json::json!({
        "case": case.name(),
        "levels": levels,
        "rel_tol": plan.rel_tol,
        "max_iterations": 20_000,
        "cholesky_max_dofs": plan.cholesky_max_dofs,
    });
    std::fs::write(&params, v.to_string()).map_err(|e| Error::Io {
        path: params.clone(),
        source: e,
    })?;
    super::work_precision::run_reference_script(
        python,
        "ngsolve_work_precision.py",
        &params,
        &out,
        "NGSolve reference run",
    )?;
    vertebrox::verification::crosscheck::read_reference(
        dir,
        &format!("ngsolve_wp_{}.json", case.name()),
    )
}

fn parse_levels(v: &serde_json::Value, file: &str) -> Result<Vec<NgsolveLevel>> {
    let bad =
        |key: &str| Error::invalid(format!("{file}: {key}"), "missing or malformed", "a number");
    let levels = v
        .get("levels")
        .and_then(|l| l.as_array())
        .ok_or_else(|| bad("levels"))?;
    levels
        .iter()
        .map(|l| {
            let f = |path: &[&str]| -> Option<f64> {
                let mut x = l;
                for p in path {
                    x = x.get(p)?;
                }
                x.as_f64()
            };
            let need = |path: &[&str]| f(path).ok_or_else(|| bad(&path.join(".")));
            Ok(NgsolveLevel {
                n: need(&["n"])? as usize,
                dofs: need(&["dofs"])? as usize,
                assembly_s: need(&["assembly_seconds"])?,
                cg_s: need(&["cg", "seconds"])?,
                cg_iterations: need(&["cg", "iterations"])? as usize,
                cg_l2_error: need(&["cg", "l2_error"])?,
                cholesky_s: f(&["cholesky", "seconds"]),
                cholesky_l2_error: f(&["cholesky", "l2_error"]),
            })
        })
        .collect()
}

/// Measure one case: vertebrox at every level, then NGSolve (files in `work_dir`).
pub fn measure_case(
    case: Case,
    levels: &[usize],
    plan: &NgsolvePlan,
    work_dir: &Path,
) -> Result<CaseComparison> {
    let vertebrox = levels
        .iter()
        .map(|&n| measure_vertebrox(case, n, plan.rel_tol, plan.direct_max_dofs))
        .collect::<Result<Vec<_>>>()?;
    let (mut ngsolve, mut ngsolve_note, mut ngsolve_version) = (Vec::new(), None, None);
    match reference_python() {
        None => {
            ngsolve_note = Some(
                "NGSolve not run: no reference environment at target/python-reference \
                 (created by `cargo test --test performance_ngsolve`)"
                    .into(),
            )
        }
        Some(py) => match run_ngsolve(&py, case, plan, levels, work_dir) {
            Err(e) => {
                // The last line of the message (a Python traceback ends with the exception).
                let e = e.to_string();
                let last = e.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
                ngsolve_note = Some(format!("NGSolve failed: {}", last.trim()))
            }
            Ok(v) => {
                ngsolve_version = v
                    .get("ngsolve_version")
                    .and_then(|s| s.as_str())
                    .map(String::from);
                match parse_levels(&v, "ngsolve_work_precision.py output") {
                    Ok(l) => ngsolve = l,
                    Err(e) => ngsolve_note = Some(format!("NGSolve output malformed: {e}")),
                }
            }
        },
    }
    let ng_solve: Vec<(f64, f64)> = ngsolve.iter().map(|l| (l.cg_l2_error, l.cg_s)).collect();
    let ng_total: Vec<(f64, f64)> = ngsolve
        .iter()
        .map(|l| (l.cg_l2_error, l.assembly_s + l.cg_s))
        .collect();
    let mut solve_ratio_at_equal_error = Vec::new();
    let mut total_ratio_at_equal_error = Vec::new();
    for v in &vertebrox {
        let Some(best) = v.best_pcg() else { continue };
        let e = best.l2_error;
        if let Some(t) = time_at_error(&ng_solve, e) {
            solve_ratio_at_equal_error.push((e, t / best.solve_s));
        }
        if let Some(t) = time_at_error(&ng_total, e) {
            total_ratio_at_equal_error.push((e, t / (v.setup_s + v.assembly_s + best.solve_s)));
        }
    }
    Ok(CaseComparison {
        case,
        levels: levels.to_vec(),
        vertebrox,
        ngsolve,
        ngsolve_version,
        solve_ratio_at_equal_error,
        total_ratio_at_equal_error,
        ngsolve_note,
    })
}

/// Measure both cases of `plan`.
pub fn measure(plan: &NgsolvePlan, work_dir: &Path) -> Result<NgsolveWorkPrecision> {
    Ok(NgsolveWorkPrecision {
        rel_tol: plan.rel_tol,
        elasticity: measure_case(Case::Elasticity, &plan.elasticity_levels, plan, work_dir)?,
        darcy: measure_case(Case::Darcy, &plan.darcy_levels, plan, work_dir)?,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::needless_range_loop)] // index loops mirror the tensor formulas
    use super::*;

    /// σ(u) = μ (∇u + ∇uᵀ) + λ div u I of the exact field by central differences (step h):
    /// −div σ by central differences of σ must match [`elasticity_body_force`] to O(h²)
    /// (h = 1e-4: truncation ~ π⁴ h² a ~ 1e-8 · 0.03, round-off ~ 1e-16 · 0.03 / h² ~ 3e-10).
    #[test]
    fn body_force_matches_finite_differences() {
        let h = 1e-4;
        let grad = |x: [f64; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    let (mut a, mut b) = (x, x);
                    a[j] += h;
                    b[j] -= h;
                    (elasticity_exact(a)[i] - elasticity_exact(b)[i]) / (2.0 * h)
                })
            })
        };
        let sigma = |x: [f64; 3]| -> [[f64; 3]; 3] {
            let g = grad(x);
            let div = g[0][0] + g[1][1] + g[2][2];
            std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    LAME_PA * (g[i][j] + g[j][i]) + if i == j { LAME_PA * div } else { 0.0 }
                })
            })
        };
        for x in [[0.3, 0.6, 0.2], [0.77, 0.1, 0.45], [0.5, 0.5, 0.9]] {
            let f = elasticity_body_force(x);
            for i in 0..3 {
                let mut d = 0.0;
                for j in 0..3 {
                    let (mut a, mut b) = (x, x);
                    a[j] += h;
                    b[j] -= h;
                    d += (sigma(a)[i][j] - sigma(b)[i][j]) / (2.0 * h);
                }
                assert!((f[i] + d).abs() < 1e-6, "x {x:?} i {i}: {} vs {}", f[i], -d);
            }
        }
    }

    /// −div(K ∇p) of the exact pressure by central differences of the flux K ∇p matches
    /// [`darcy_source`] (same step and error budget as above, amplitude 1).
    #[test]
    fn darcy_source_matches_finite_differences() {
        let h = 1e-4;
        let flux = |x: [f64; 3], j: usize| {
            let (mut a, mut b) = (x, x);
            a[j] += h;
            b[j] -= h;
            darcy_permeability(x) * (darcy_exact(a) - darcy_exact(b)) / (2.0 * h)
        };
        for x in [[0.3, 0.6, 0.2], [0.77, 0.1, 0.45]] {
            let mut d = 0.0;
            for j in 0..3 {
                let (mut a, mut b) = (x, x);
                a[j] += h;
                b[j] -= h;
                d += (flux(a, j) - flux(b, j)) / (2.0 * h);
            }
            let f = darcy_source(x);
            assert!((f + d).abs() < 1e-5 * f.abs().max(1.0), "{f} vs {}", -d);
        }
    }
}
