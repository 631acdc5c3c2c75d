//! The monolithic TPM system: residual and exact Jacobian of momentum (Galerkin Q1) and the
//! two fluid balances (box method, full upwinding, mass lumping, implicit Euler), model.md §2–5.
//!
//! Residual rows per vertex i (only those the physics needs):
//!
//! - momentum (δu): ∫ σ_E(u_h) : ε(δu) − p_h div δu dΩ − ∫ f_u·δu dΩ − ∫_Γ t̄·δu dΓ
//! - first fluid, cement (δp): |B_i| n^F_0 (s^C_i − s^C_i,old)/Δt + s^C_i ∫ div(u_h − u_h,old)/Δt N_i dΩ
//!   + Σ_f F_C,f − Q_i − ∫_{B_i} f_C dV
//! - second fluid, marrow (δs): the same with s^M = s and no injection.
//!
//! Flux through a sub-control-volume face f from box i to box j:
//! F̃_f = −K ∇p_h(x_f)·n_f A_f, F_β,f = λ_β(s_up) F̃_f with the upwind vertex `up` the one the
//! phase flows out of (i if F̃ ≥ 0, else j) and λ_β = k_r^β/μ_β, μ_β from the implicit flux
//! closure (Newtonian fluids skip it). The single-phase system is the same with s^C ≡ 1,
//! k_r = 1 and no storage term (incompressible constituents).
//!
//! Dirichlet rows are replaced by x − x̄; fluxes into Dirichlet vertices are computed from the
//! interior side like any other and summed as the outflow of each phase, so every interior box
//! conserves exactly and the volume balance closes (model.md §5).

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use super::dof_map::DofMap;
use super::flow_jacobian::FlowJacobian;
use super::mechanics_cache::MechanicsCache;
use super::mechanics_element::{MechanicsElement, NU};
use super::sparsity::BlockPattern;
use crate::error::{Error, FirstError, Result};
use crate::fe::box_geometry::BoxGeometry;
use crate::fe::cell_quadrature::{cell_quadrature, QuadPoint};
use crate::mesh::HexMesh;
use crate::physics::flux_closure::{ClosureInput, ClosureParams, FluidLaw};
use crate::problem::{BoundaryCondition, Field, FieldValue, Phases, Problem};
use crate::solver::csc_matrix::CscMatrix;
use crate::solver::newton::NonlinearSystem;
use rayon::prelude::*;

/// Volume rates of one phase at the last evaluated state [m³/s], summed over interior boxes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseRates {
    /// Σ |B_i| n^F_0 (s_i − s_i,old)/Δt.
    pub storage: f64,
    /// Σ ∫ s_h div(u̇_h) N_i dΩ (the pore space opened by the skeleton).
    pub deformation: f64,
    /// Flux into Dirichlet vertices (leakage through open boundaries).
    pub outflow: f64,
    /// Injection through inlet tags.
    pub injection: f64,
    /// Σ ∫_{B_i} f_β dV: volume sources of the balance (manufactured solutions), interior boxes.
    /// Balance: storage + deformation + outflow = injection + source.
    pub source: f64,
}

impl PhaseRates {
    /// `storage + deformation + outflow − injection − source` (zero when the balance closes).
    pub fn defect(&self) -> f64 {
        self.storage + self.deformation + self.outflow - self.injection - self.source
    }

    /// The sum of the magnitudes of the balance's terms (the scale of [`Self::defect`]).
    pub fn volume_scale(&self) -> f64 {
        self.storage.abs()
            + self.deformation.abs()
            + self.outflow.abs()
            + self.injection.abs()
            + self.source.abs()
    }

    /// Relative volume-balance defect `|storage + deformation + outflow − injection − source|`
    /// over the sum of the magnitudes of those terms (Δt cancels); 0 when every term vanishes,
    /// +∞ for a non-zero (or NaN) defect without any volume term.
    pub fn relative_defect(&self) -> f64 {
        let defect = self.defect();
        let scale = self.volume_scale();
        if scale > 0.0 {
            defect.abs() / scale
        } else if defect == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

/// A quadrature point inside one sub-control volume (for volume sources): position [m] and
/// weight × det J [m³].
#[derive(Debug, Clone, Copy, Default)]
struct ScvPoint {
    x: [f64; 3],
    w: f64,
}

/// 2×2×2 Gauss points in each of the 8 sub-control volumes of cell `c` (each scv is an octant
/// of the reference cube; math-reference §6.2 asks for at least 2×2 Gauss points per scv).
///
/// A parallelepiped cell (every cell of a structured box) has a constant Jacobian and an
/// affine map: det J once and x = x₀ + J ξ instead of the trilinear map and Jacobian at each
/// of the 64 points, the same to round-off (Darcy 64³ box, 262 144 cells: the system set-up
/// took 0.85–1.96 s with the general path, 0.46 s with this one, 0.2 s without sources).
fn scv_quadrature_of(mesh: &HexMesh, c: usize) -> Result<[[ScvPoint; 8]; 8]> {
    scv_quadrature_with(mesh, c, true)
}

/// [`scv_quadrature_of`], with the parallelepiped shortcut only where `shortcut`.
fn scv_quadrature_with(mesh: &HexMesh, c: usize, shortcut: bool) -> Result<[[ScvPoint; 8]; 8]> {
    let x = mesh.cell_coords(c);
    let edges = crate::fe::q1::CellEdges::new(&x);
    let inverted = || Error::Mesh {
        message: format!("cell {c} is inverted or degenerate"),
    };
    let affine = match edges.affine_jacobian().filter(|_| shortcut) {
        Some(j) => Some((j, crate::fe::q1::positive_det(&j).ok_or_else(inverted)?)),
        None => None,
    };
    let g = crate::fe::quadrature::gauss_legendre_01(2)?;
    let mut out = [[ScvPoint::default(); 8]; 8];
    for (a, corner) in crate::fe::q1::REF_VERTICES.iter().enumerate() {
        let mut k = 0;
        for &(gx, wx) in &g {
            for &(gy, wy) in &g {
                for &(gz, wz) in &g {
                    let xi = [
                        0.5 * (corner[0] + gx),
                        0.5 * (corner[1] + gy),
                        0.5 * (corner[2] + gz),
                    ];
                    let (point, det) = match &affine {
                        Some((j, det)) => (
                            std::array::from_fn(|r| {
                                x[0][r] + j[r][0] * xi[0] + j[r][1] * xi[1] + j[r][2] * xi[2]
                            }),
                            *det,
                        ),
                        // det J alone (what `shape_and_gradients` checks and returns,
                        // without the gradients it would compute for 64 points per cell).
                        None => (
                            crate::fe::q1::map_point(&x, xi),
                            crate::fe::q1::positive_det(&edges.jacobian(xi))
                                .ok_or_else(inverted)?,
                        ),
                    };
                    out[a][k] = ScvPoint {
                        x: point,
                        w: wx * wy * wz * 0.125 * det,
                    };
                    k += 1;
                }
            }
        }
    }
    Ok(out)
}

/// Both fluids (0: cement or the single fluid, 1: marrow; with one fluid the second entry
/// repeats the first) at the marrow saturation `s` of a vertex: law, k_r, dk_r/ds, the fluid's
/// own saturation s^β and ds^β/ds. The two relative permeabilities come from one
/// [`BrooksCorey::evaluate`](crate::physics::brooks_corey::BrooksCorey::evaluate).
#[inline]
pub(crate) fn phase_states(phases: &Phases, s: f64) -> [PhaseAtVertex<'_>; 2] {
    match phases {
        Phases::Single { fluid } => {
            let one = PhaseAtVertex {
                law: fluid,
                kr: 1.0,
                dkr: 0.0,
                sb: 1.0,
                dsb: 0.0,
            };
            [one, one]
        }
        Phases::Two {
            cement,
            marrow,
            relative_permeability: bc,
        } => {
            let k = bc.evaluate(s);
            [
                PhaseAtVertex {
                    law: cement,
                    kr: k.cement,
                    dkr: k.d_cement,
                    sb: 1.0 - s,
                    dsb: -1.0,
                },
                PhaseAtVertex {
                    law: marrow,
                    kr: k.marrow,
                    dkr: k.d_marrow,
                    sb: s,
                    dsb: 1.0,
                },
            ]
        }
    }
}

/// A phase's viscosity at a flux face and its derivatives: μ_0 for a Newtonian law, else the
/// law's flux closure at the upwind k_r, the phase fraction n s^β and |∇p| (shared by the
/// hexahedral system and the 1D column system, which must assemble the same terms).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceViscosity {
    /// μ \[Pa s\].
    pub(crate) mu: f64,
    d_kr: f64,
    d_phase_fraction: f64,
    d_grad_p: f64,
}

impl FaceViscosity {
    /// The viscosity of `law` at the face (the closure's error unchanged).
    #[inline]
    pub(crate) fn of(
        law: &FluidLaw,
        kr: f64,
        phase_fraction: f64,
        permeability_m2: f64,
        grad_p_pa_per_m: f64,
        params: &ClosureParams,
    ) -> Result<Self> {
        if law.is_newtonian() {
            return Ok(FaceViscosity {
                mu: law.carreau.mu_0_pa_s,
                d_kr: 0.0,
                d_phase_fraction: 0.0,
                d_grad_p: 0.0,
            });
        }
        let input = ClosureInput {
            k_r: kr,
            phase_fraction,
            permeability_m2,
            grad_p_pa_per_m,
        };
        let out = law.closure(&input, params)?;
        Ok(FaceViscosity {
            mu: out.mu_pa_s,
            d_kr: out.d_mu_d_kr,
            d_phase_fraction: out.d_mu_d_phase_fraction,
            d_grad_p: out.d_mu_d_grad_p,
        })
    }

    /// ∂λ/∂|∇p| of the mobility λ = k_r/μ.
    #[inline]
    pub(crate) fn d_lambda_d_grad_p(&self, kr: f64) -> f64 {
        -kr / (self.mu * self.mu) * self.d_grad_p
    }

    /// dλ/ds of λ = k_r/μ through k_r(s) and the phase fraction n s^β(s) (`dkr` = dk_r/ds,
    /// `dsb` = ds^β/ds, `n0` the porosity).
    #[inline]
    pub(crate) fn d_lambda_d_s(&self, kr: f64, dkr: f64, n0: f64, dsb: f64) -> f64 {
        let mu = self.mu;
        (dkr * mu - kr * (self.d_kr * dkr + self.d_phase_fraction * n0 * dsb)) / (mu * mu)
    }
}

/// A saturation step `ds` from the marrow saturation `s` taken toward a degenerate end of the
/// relative permeabilities in ψ = s^m (see `TpmSystem`'s `trial_point`): toward s = 0 with
/// the marrow exponent, toward s = 1 with the cement's m = 3.
#[inline]
pub(crate) fn saturation_step(
    bc: &crate::physics::brooks_corey::BrooksCorey,
    s: f64,
    ds: f64,
) -> f64 {
    const M_CEMENT: f64 = 3.0;
    if ds < 0.0 {
        degenerate_step(s, ds, bc.marrow_exponent())
    } else {
        1.0 - degenerate_step(1.0 - s, -ds, M_CEMENT)
    }
}

/// The step factor that keeps the largest saturation change `max_ds` of a Newton update within
/// `max_change` (1 when it is).
#[inline]
pub(crate) fn saturation_step_limit(max_change: f64, max_ds: f64) -> f64 {
    if max_ds > max_change {
        max_change / max_ds
    } else {
        1.0
    }
}

/// One fluid's state at one vertex's saturation (see [`phase_states`]), computed once per
/// vertex and assembly instead of at each of the up to 36 faces upwinded on it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PhaseAtVertex<'a> {
    pub(crate) law: &'a FluidLaw,
    pub(crate) kr: f64,
    pub(crate) dkr: f64,
    pub(crate) sb: f64,
    pub(crate) dsb: f64,
}

/// Largest vertex block: three displacements, the pressure and the saturation.
const MAX_BLOCK: usize = 5;

/// Where a cell's local Jacobian entries lie in its buffer: entry (r, c) of the full local
/// numbering (8 vertices × the vertex block, vertex-major) at `ix[r] · row + ix[c]`. The full
/// layout maps every index to itself; when the momentum rows and the balance rows'
/// displacement columns come from their constant values the cells compute the flow rows and
/// columns only, and the compact layout packs those into (8 · flow unknowns)² (for the coupled
/// two-phase block of 5, 256 of the 1600 entries: less to zero and to read back). Indices
/// outside the layout (displacements, compact) map far out of range: never written.
#[derive(Debug, Clone, Copy)]
pub struct LocalLayout {
    row: usize,
    ix: [usize; 8 * MAX_BLOCK],
}

impl LocalLayout {
    /// Every local index where it is: rows of 8 · `bs`.
    fn full(bs: usize) -> Self {
        assert!(bs <= MAX_BLOCK, "vertex block {bs} above {MAX_BLOCK}");
        LocalLayout {
            row: 8 * bs,
            ix: std::array::from_fn(|i| i),
        }
    }

    /// The vertex offsets `offsets` of each vertex block only, in their order.
    fn compact(bs: usize, offsets: &[usize]) -> Self {
        assert!(bs <= MAX_BLOCK, "vertex block {bs} above {MAX_BLOCK}");
        let nf = offsets.len();
        let mut ix = [1 << 40; 8 * MAX_BLOCK];
        for a in 0..8 {
            for (f, &c) in offsets.iter().enumerate() {
                ix[a * bs + c] = a * nf + f;
            }
        }
        LocalLayout { row: 8 * nf, ix }
    }

    /// The layout of an assembly that uses the constant parts `constant` (compact over their
    /// flow block's offsets) or computes every entry (`None`: full).
    fn of(bs: usize, constant: Option<&ConstantJacobian>) -> Self {
        match constant {
            Some(c) => LocalLayout::compact(bs, c.flow.offsets()),
            None => LocalLayout::full(bs),
        }
    }

    /// Buffer length of one cell.
    fn len(&self) -> usize {
        self.row * self.row
    }

    /// Position of local entry (`r`, `c`) (full numbering) in the cell's buffer.
    #[inline(always)]
    pub fn at(&self, r: usize, c: usize) -> usize {
        self.ix[r] * self.row + self.ix[c]
    }
}

/// What one assembly computed once for all cells.
#[derive(Debug, Clone, Copy)]
struct AssemblyPass<'p> {
    /// Where the cells put their local Jacobian entries.
    layout: LocalLayout,
    /// The momentum rows' Jacobian and the displacement columns of the balance rows come
    /// from [`ConstantJacobian`].
    constant_momentum: bool,
    /// Per vertex, both phases' state (empty for one fluid: computed per face).
    vertex_phases: &'p [[PhaseAtVertex<'p>; 2]],
}

/// A Dirichlet-constrained unknown.
#[derive(Debug, Clone)]
struct FixedDof {
    dof: usize,
    vertex: usize,
    value: FieldValue,
    row_positions: Vec<usize>,
    diagonal: usize,
}

/// Assembly options.
#[derive(Debug, Clone, Copy)]
pub struct AssemblyOptions {
    /// Parameters of the rheology closure at every flux face.
    pub closure: ClosureParams,
    /// Largest saturation change per Newton iteration (limits the update, math-reference §4.4).
    pub max_saturation_change: f64,
    /// Pressure stabilisation of the equal-order u–p pair (coupled mechanics only; default
    /// off), see [`super::stabilization`].
    pub pressure_stabilization: super::stabilization::PressureStabilization,
    /// Keep the constant element operators of the momentum balance and the constant parts
    /// of the Jacobian (momentum rows, the deformation term's displacement columns) in
    /// memory, within [`MECHANICS_CACHE_BYTES`] (default true). False recomputes them at
    /// every assembly, as meshes beyond that budget do; the two give the same system up to
    /// round-off (`tests/assembly_jacobian.rs`).
    pub cache_mechanics: bool,
}

impl Default for AssemblyOptions {
    fn default() -> Self {
        AssemblyOptions {
            closure: ClosureParams::default(),
            max_saturation_change: 0.2,
            pressure_stabilization: Default::default(),
            cache_mechanics: true,
        }
    }
}

/// The nonlinear system of one implicit Euler step.
pub struct TpmSystem<'a> {
    /// Mesh.
    pub mesh: &'a HexMesh,
    /// Box geometry of the mesh.
    pub geometry: &'a BoxGeometry,
    /// Physics, materials, boundary conditions.
    pub problem: &'a Problem,
    /// Unknown layout.
    pub dofs: DofMap,
    /// Options.
    pub options: AssemblyOptions,
    pattern: BlockPattern,
    quadrature: Vec<Vec<QuadPoint>>,
    /// The constant momentum/deformation operators of the cells, each distinct one stored once
    /// (empty when over the memory budget [`MECHANICS_CACHE_BYTES`]: then computed at each
    /// assembly).
    mechanics: MechanicsCache,
    /// The constant parts of the Jacobian and the flow block the cells scatter into instead
    /// ([`ConstantJacobian`]). `None` without displacement unknowns, without the element cache
    /// or beyond [`MECHANICS_CACHE_BYTES`]: then the cells scatter everything.
    constant_jacobian: Option<ConstantJacobian>,
    scv_quadrature: Vec<[[ScvPoint; 8]; 8]>,
    fixed: Vec<FixedDof>,
    is_fixed: Vec<bool>,
    injection: Vec<(usize, f64)>,
    traction: Vec<(usize, [f64; 3])>,
    /// Time at the end of the step \[s\].
    pub time_s: f64,
    /// Step length \[s\] (`f64::INFINITY` for a steady problem).
    pub dt_s: f64,
    /// State at the beginning of the step.
    pub x_old: Vec<f64>,
    /// Rates of the first (cement) and second (marrow) fluid at the last evaluated state.
    pub rates: [PhaseRates; 2],
    /// Number of rheology-closure evaluations so far (0 for Newtonian fluids).
    pub closure_calls: u64,
    /// Element residual and Jacobian buffers of one assembly batch, kept between evaluations
    /// (allocating and zeroing them anew took 2 % of the samples of a Buckley–Leverett column
    /// run at 1600 cells). Each cell zeroes the parts the scatter reads before it writes them.
    element_buffers: (Vec<f64>, Vec<f64>),
    /// The flow block of `constant_jacobian` holds the last evaluation with a Jacobian,
    /// Dirichlet rows included ([`NonlinearSystem::flow_block_values`]).
    flow_block_current: bool,
}

/// Memory budget of the cached element operators of the momentum balance \[bytes\]: 6 KiB per
/// distinct operator ([`MechanicsCache`]) and 4 bytes per cell, so meshes with up to about
/// 350 000 distinct operators keep them (2 GiB); larger ones recompute them at every
/// assembly.
pub const MECHANICS_CACHE_BYTES: usize = 2 << 30;

/// Vertices of the boundary faces carrying `tag` (via the per-corner boundary pieces).
fn tag_vertices(geometry: &BoxGeometry, tag: u32, n_vertices: usize) -> Vec<usize> {
    let mut mark = vec![false; n_vertices];
    for b in &geometry.boundary_scvf {
        if b.tag == tag {
            mark[b.vertex] = true;
        }
    }
    (0..n_vertices).filter(|&v| mark[v]).collect()
}

impl<'a> TpmSystem<'a> {
    /// Set up the system: unknown layout, pattern, quadrature, boundary data.
    pub fn new(
        mesh: &'a HexMesh,
        geometry: &'a BoxGeometry,
        problem: &'a Problem,
        options: AssemblyOptions,
    ) -> Result<Self> {
        let nv = mesh.vertices.len();
        let dofs = DofMap::new(&problem.physics, nv);
        for (c, &m) in mesh.material.iter().enumerate() {
            if m as usize >= problem.materials.len() {
                return Err(Error::Mesh {
                    message: format!(
                        "cell {c} has material id {m} but only {} material(s) are defined",
                        problem.materials.len()
                    ),
                });
            }
        }
        let pattern = BlockPattern::new(mesh, dofs.block);
        let needs_quadrature = dofs.u.is_some();
        // Per-cell set-up in parallel, written in cell order, the first failing cell in cell
        // order reported (independent of the number of threads; see [`FirstError`]).
        let mut quadrature = Vec::new();
        if needs_quadrature {
            let bad = FirstError::default();
            (0..mesh.cells.len())
                .into_par_iter()
                .map(|c| {
                    cell_quadrature(mesh, c, 2).unwrap_or_else(|e| {
                        bad.record(c, e);
                        Vec::new()
                    })
                })
                .collect_into_vec(&mut quadrature);
            bad.into_result()?;
        }
        let mechanics = if needs_quadrature && options.cache_mechanics {
            MechanicsCache::build(mesh.cells.len(), MECHANICS_CACHE_BYTES, |c| {
                let lame = problem.materials[mesh.material[c] as usize].lame;
                MechanicsElement::new(&quadrature[c], lame.mu_pa, lame.lambda_pa)
            })
            .unwrap_or_default()
        } else {
            MechanicsCache::default()
        };
        // Written in place (2 KiB per cell; see [`FirstError`]).
        let mut scv_quadrature = Vec::new();
        if problem.sources.is_some() {
            let bad = FirstError::default();
            (0..mesh.cells.len())
                .into_par_iter()
                .map(|c| {
                    scv_quadrature_of(mesh, c).unwrap_or_else(|e| {
                        bad.record(c, e);
                        [[ScvPoint::default(); 8]; 8]
                    })
                })
                .collect_into_vec(&mut scv_quadrature);
            bad.into_result()?;
        }
        let mut is_fixed = vec![false; dofs.len()];
        let mut fixed = Vec::new();
        let mut injection = Vec::new();
        let mut traction = Vec::new();
        for bc in &problem.boundary {
            let tag = mesh.tag_id(bc.tag())?;
            match bc {
                BoundaryCondition::Dirichlet { field, value, .. } => {
                    for v in tag_vertices(geometry, tag, nv) {
                        let Some(dof) = dofs.index(v, *field) else {
                            continue;
                        };
                        if is_fixed[dof] {
                            continue;
                        }
                        is_fixed[dof] = true;
                        let comp = dof % dofs.block;
                        let row_positions = pattern.row_positions(v, comp);
                        let diagonal = pattern
                            .matrix
                            .position(dof, dof)
                            .expect("diagonal in pattern");
                        fixed.push(FixedDof {
                            dof,
                            vertex: v,
                            value: value.clone(),
                            row_positions,
                            diagonal,
                        });
                    }
                }
                BoundaryCondition::Injection { rate_m3_per_s, .. } => {
                    let area = geometry.tag_area(tag);
                    if area <= 0.0 {
                        return Err(Error::Mesh {
                            message: format!("injection tag '{}' has zero area", bc.tag()),
                        });
                    }
                    for b in geometry.boundary_scvf.iter().filter(|b| b.tag == tag) {
                        injection.push((b.vertex, rate_m3_per_s * b.area / area));
                    }
                }
                BoundaryCondition::Traction { traction_pa, .. } => {
                    if dofs.u.is_some() {
                        for (k, b) in geometry.boundary_scvf.iter().enumerate() {
                            if b.tag == tag {
                                traction.push((k, *traction_pa));
                            }
                        }
                    }
                }
            }
        }
        // Within the same memory budget as the element operators (8 bytes per Jacobian entry:
        // 16 MB for the benchmark, about 0.9 GB at cylinder level 2).
        let within_budget = pattern.matrix.values.len().saturating_mul(8) <= MECHANICS_CACHE_BYTES;
        let constant_jacobian = match dofs.u {
            Some(uo) if !mechanics.is_empty() && within_budget => {
                let offsets: Vec<usize> = (0..dofs.block)
                    .filter(|c| !(uo..uo + 3).contains(c))
                    .collect();
                let flow = FlowJacobian::new(&pattern, &offsets);
                let fixed_flow = fixed
                    .iter()
                    .filter_map(|f| {
                        let (v, c) = (f.vertex, f.dof % dofs.block);
                        let g = offsets.iter().position(|&o| o == c)?;
                        let row = pattern.adjacency[v]
                            .iter()
                            .flat_map(|&j| {
                                let (flow, pattern) = (&flow, &pattern);
                                (0..offsets.len()).map(move |fj| {
                                    flow.position(pattern, j as usize, fj, v, g)
                                        .expect("symmetric adjacency")
                                })
                            })
                            .collect();
                        let diagonal = flow
                            .position(&pattern, v, g, v, g)
                            .expect("diagonal in pattern");
                        Some((row, diagonal))
                    })
                    .collect();
                Some(ConstantJacobian {
                    momentum: momentum_jacobian_values(
                        &pattern,
                        &mesh.cells,
                        &mechanics,
                        dofs.block,
                        uo,
                        dofs.p,
                    ),
                    deformation: DeformationJacobian::new(
                        &pattern,
                        &mesh.cells,
                        &mechanics,
                        &dofs,
                        uo,
                    ),
                    flow,
                    fixed_flow,
                })
            }
            _ => None,
        };
        let x_old = vec![0.0; dofs.len()];
        Ok(TpmSystem {
            mesh,
            geometry,
            problem,
            dofs,
            options,
            pattern,
            quadrature,
            mechanics,
            constant_jacobian,
            scv_quadrature,
            fixed,
            is_fixed,
            injection,
            traction,
            time_s: 0.0,
            dt_s: f64::INFINITY,
            x_old,
            rates: [PhaseRates::default(); 2],
            closure_calls: 0,
            element_buffers: (Vec::new(), Vec::new()),
            flow_block_current: false,
        })
    }

    /// Distinct momentum element operators kept for the cells (0: not kept, computed at every
    /// assembly; see [`MechanicsCache`]).
    pub fn distinct_mechanics_operators(&self) -> usize {
        self.mechanics.distinct_len()
    }

    /// Entries of one cell's Jacobian buffer in an assembly with Jacobian: the flow rows and
    /// columns alone, (8 · flow unknowns)², where the constant momentum parts are kept
    /// ([`LocalLayout`]), else (8 · block)².
    pub fn local_jacobian_len(&self) -> usize {
        LocalLayout::of(self.dofs.block, self.constant_jacobian.as_ref()).len()
    }

    /// True if unknown `dof` carries a Dirichlet condition.
    pub fn is_fixed(&self, dof: usize) -> bool {
        self.is_fixed[dof]
    }

    /// The initial state of the problem, with Dirichlet values imposed at t = 0.
    pub fn initial_state(&self) -> Vec<f64> {
        let ini = &self.problem.initial;
        let mut x = vec![0.0; self.dofs.len()];
        for (v, &xv) in self.mesh.vertices.iter().enumerate() {
            x[v * self.dofs.block + self.dofs.p] = ini.pressure.eval(xv, 0.0);
            if let Some(s) = self.dofs.s {
                x[v * self.dofs.block + s] = ini.saturation.eval(xv, 0.0);
            }
            if let Some(u) = self.dofs.u {
                for k in 0..3 {
                    x[v * self.dofs.block + u + k] = ini.displacement[k].eval(xv, 0.0);
                }
            }
        }
        self.impose_dirichlet(&mut x, 0.0);
        x
    }

    /// Overwrite the constrained unknowns of `x` with their Dirichlet values at time `t`.
    pub fn impose_dirichlet(&self, x: &mut [f64], t: f64) {
        for f in &self.fixed {
            x[f.dof] = f.value.eval(self.mesh.vertices[f.vertex], t);
        }
    }

    fn reference_length(&self) -> f64 {
        let (lo, hi) = self.mesh.bounding_box();
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    }

    /// Residual and local Jacobian of cell `c`. `jl` holds the entries where `pass.layout`
    /// puts them (row-major (8·block)², or the flow rows and columns alone); with
    /// `pass.constant_momentum` its momentum rows are left out (the assembly stores the
    /// constant ones instead, [`ConstantJacobian`]). `acc` receives the cell's share of the
    /// phase rates and its closure-call count (summed over cells in cell order by [`Self::assemble`]).
    fn cell_terms(
        &self,
        c: usize,
        x: &[f64],
        rl: &mut [f64],
        mut jl: Option<&mut [f64]>,
        pass: &AssemblyPass<'_>,
        acc: &mut CellAccumulator,
    ) -> Result<()> {
        let AssemblyPass {
            layout,
            constant_momentum,
            vertex_phases,
        } = *pass;
        let bs = self.dofs.block;
        let cell = self.mesh.cells[c];
        let mat = self.problem.materials[self.mesh.material[c] as usize];
        let inv_dt = if self.dt_s.is_finite() {
            1.0 / self.dt_s
        } else {
            0.0
        };
        let po = self.dofs.p;
        let so = self.dofs.s;
        let mut p = [0.0; 8];
        let mut s = [1.0; 8];
        let mut s_old = [1.0; 8];
        for a in 0..8 {
            p[a] = x[cell[a] * bs + po];
            if let Some(so) = so {
                s[a] = x[cell[a] * bs + so];
                s_old[a] = self.x_old[cell[a] * bs + so];
            }
        }
        // Rows of the two balances and their saturations: first fluid s^C = 1 − s (two-phase)
        // or 1 (single-phase); second fluid s^M = s.
        let two_phase = so.is_some();
        let fixed_row = |a: usize, off: usize| self.is_fixed[cell[a] * bs + off];
        let t = self.time_s;
        macro_rules! jadd {
            ($r:expr, $c:expr, $v:expr) => {
                if let Some(j) = jl.as_deref_mut() {
                    j[layout.at($r, $c)] += $v;
                }
            };
        }

        // --- Momentum and the deformation term (Galerkin Q1, 2×2×2 Gauss) ---
        if let Some(uo) = self.dofs.u {
            let computed;
            let me = match self.mechanics.get(c) {
                Some(m) => m,
                None => {
                    computed = MechanicsElement::new(
                        &self.quadrature[c],
                        mat.lame.mu_pa,
                        mat.lame.lambda_pa,
                    );
                    &computed
                }
            };
            let mut u = [0.0; NU];
            let mut du = [0.0; NU];
            for a in 0..8 {
                for k in 0..3 {
                    let g = cell[a] * bs + uo + k;
                    u[3 * a + k] = x[g];
                    du[3 * a + k] = x[g] - self.x_old[g];
                }
            }
            // Momentum: K u + C p − ∫ f_u N_a.
            let mom = me.momentum(&u, &p);
            for a in 0..8 {
                for k in 0..3 {
                    rl[a * bs + uo + k] += mom[3 * a + k];
                }
            }
            if let Some(src) = &self.problem.sources {
                for q in &self.quadrature[c] {
                    let f_u = src.momentum(q.x, t);
                    for a in 0..8 {
                        for k in 0..3 {
                            rl[a * bs + uo + k] -= q.weight * f_u[k] * q.shape[a];
                        }
                    }
                }
            }
            // Deformation term of each balance, with the saturation lumped at the test
            // vertex like the storage term: s^β_a ∫ div(u − u_old)/Δt N_a. Lumping keeps a
            // box that holds only one fluid from gaining the other through skeleton motion
            // (with the interpolated s^β_h a soft skeleton drove s out of [0, 1]).
            let div = me.divergence(&du);
            let phase_sat = |a: usize, ph: usize| phase_saturation(&self.dofs, ph, s[a]);
            let n_phases = if so.is_some() { 2 } else { 1 };
            for ph in 0..n_phases {
                for a in 0..8 {
                    let (row, sb, _) = phase_sat(a, ph);
                    let d = sb * div[a] * inv_dt;
                    rl[a * bs + row] += d;
                    if !fixed_row(a, row) {
                        acc.rates[ph].deformation += d;
                    }
                }
            }
            if jl.is_some() {
                for a in 0..8 {
                    for k in (0..3).filter(|_| !constant_momentum) {
                        let i = 3 * a + k;
                        for b in 0..8 {
                            for m in 0..3 {
                                jadd!(a * bs + uo + k, b * bs + uo + m, me.k[i * NU + 3 * b + m]);
                            }
                            jadd!(a * bs + uo + k, b * bs + po, me.c[i * 8 + b]);
                        }
                    }
                    for ph in 0..n_phases {
                        let (row, sb, dsb) = phase_sat(a, ph);
                        for j in (0..NU).filter(|_| !constant_momentum) {
                            let b = j / 3;
                            let m = j % 3;
                            jadd!(a * bs + row, b * bs + uo + m, sb * me.d(a, j) * inv_dt);
                        }
                        if let Some(so) = so {
                            jadd!(a * bs + row, a * bs + so, dsb * div[a] * inv_dt);
                        }
                    }
                }
            }
        }

        // --- Storage (mass-lumped), two-phase only ---
        if let Some(so) = so {
            let n0 = mat.porosity;
            for a in 0..8 {
                let v = self.geometry.scv_volume[c][a] * n0 * inv_dt;
                let ds = s[a] - s_old[a];
                rl[a * bs + po] -= v * ds;
                rl[a * bs + so] += v * ds;
                if !fixed_row(a, po) {
                    acc.rates[0].storage -= v * ds;
                }
                if !fixed_row(a, so) {
                    acc.rates[1].storage += v * ds;
                }
                jadd!(a * bs + po, a * bs + so, -v);
                jadd!(a * bs + so, a * bs + so, v);
            }
        }

        // --- Volume sources of the balances (manufactured solutions), per scv ---
        if let Some(src) = &self.problem.sources {
            for a in 0..8 {
                for q in &self.scv_quadrature[c][a] {
                    let f_first = q.w * src.first_fluid(q.x, t);
                    rl[a * bs + po] -= f_first;
                    if !fixed_row(a, po) {
                        acc.rates[0].source += f_first;
                    }
                    if let Some(so) = so {
                        let f_second = q.w * src.second_fluid(q.x, t);
                        rl[a * bs + so] -= f_second;
                        if !fixed_row(a, so) {
                            acc.rates[1].source += f_second;
                        }
                    }
                }
            }
        }

        // --- Fluxes through the 12 interior sub-control-volume faces (full upwinding) ---
        let k_perm = mat.permeability_m2;
        let n0 = mat.porosity;
        let closure_params = self.options.closure;
        for f in &self.geometry.scvf[c] {
            let (i, j) = (f.local[0] as usize, f.local[1] as usize);
            let mut gp = [0.0; 3];
            for k in 0..8 {
                for d in 0..3 {
                    gp[d] += p[k] * f.grad[k][d];
                }
            }
            let gnorm = (gp[0] * gp[0] + gp[1] * gp[1] + gp[2] * gp[2]).sqrt();
            let ft = -k_perm
                * (gp[0] * f.area_normal[0] + gp[1] * f.area_normal[1] + gp[2] * f.area_normal[2]);
            let up = if ft >= 0.0 { i } else { j };
            // ∂(K∇p·n)/∂p_k, shared by the phases (geometry and permeability only).
            let mut dft = [0.0; 8];
            if jl.is_some() {
                for k in 0..8 {
                    let gk = f.grad[k];
                    dft[k] = -k_perm
                        * (gk[0] * f.area_normal[0]
                            + gk[1] * f.area_normal[1]
                            + gk[2] * f.area_normal[2]);
                }
            }
            let n_phases = if two_phase { 2 } else { 1 };
            for ph in 0..n_phases {
                let PhaseAtVertex {
                    law,
                    kr,
                    dkr,
                    sb,
                    dsb,
                } = match vertex_phases.get(cell[up]) {
                    // The same function of the same saturation, evaluated once per vertex.
                    Some(v) => v[ph],
                    None => phase_states(&self.problem.physics.phases, s[up])[ph],
                };
                if kr == 0.0 && dkr == 0.0 {
                    // A phase without mobility at the upwind vertex, to first order too (the
                    // fluid has not reached it): λ = k_r/μ, its pressure derivatives (∝ k_r)
                    // and its saturation derivative (k_r'/μ − k_r(…)/μ²) all vanish whatever
                    // the viscosity, so the face adds nothing for this phase and its rheology
                    // closure is not needed.
                    continue;
                }
                let row = if ph == 0 { po } else { so.expect("two-phase") };
                acc.closure_calls += u64::from(!law.is_newtonian());
                let visc =
                    FaceViscosity::of(law, kr, n0 * sb.max(0.0), k_perm, gnorm, &closure_params)
                        .map_err(|e| {
                            Error::numerical("flux closure", format!("cell {c}, face {i}-{j}: {e}"))
                        })?;
                let mu = visc.mu;
                let lam_b = kr / mu;
                let flux = lam_b * ft;
                rl[i * bs + row] += flux;
                rl[j * bs + row] -= flux;
                let (fi, fj) = (fixed_row(i, row), fixed_row(j, row));
                if fj && !fi {
                    acc.rates[ph].outflow += flux;
                } else if fi && !fj {
                    acc.rates[ph].outflow -= flux;
                }
                if jl.is_some() {
                    let dlam_dg = visc.d_lambda_d_grad_p(kr);
                    for k in 0..8 {
                        let gk = f.grad[k];
                        let mut d = lam_b * dft[k];
                        if gnorm > 0.0 && dlam_dg != 0.0 {
                            d += ft * dlam_dg * (gp[0] * gk[0] + gp[1] * gk[1] + gp[2] * gk[2])
                                / gnorm;
                        }
                        jadd!(i * bs + row, k * bs + po, d);
                        jadd!(j * bs + row, k * bs + po, -d);
                    }
                    if let Some(so) = so {
                        let d = ft * visc.d_lambda_d_s(kr, dkr, n0, dsb);
                        jadd!(i * bs + row, up * bs + so, d);
                        jadd!(j * bs + row, up * bs + so, -d);
                    }
                }
            }
        }
        // --- Pressure stabilisation of the equal-order u–p pair (option, own file) ---
        let stab_outflow = super::stabilization::add_cell_terms(self, c, &p, &s, rl, jl, &layout);
        acc.rates[0].outflow += stab_outflow[0];
        acc.rates[1].outflow += stab_outflow[1];
        Ok(())
    }

    /// Full assembly of residual and (optionally) Jacobian at state `x`.
    ///
    /// Parallel over cells on the current rayon pool, with results bitwise independent of the
    /// number of threads: cells are taken in fixed batches (in cell order); the element terms
    /// of a batch are computed in parallel into private buffers, then scattered by contiguous
    /// vertex ranges (each range owns its residual rows and its Jacobian columns), every range
    /// visiting the batch's cells in cell order. Each residual and Jacobian entry is therefore
    /// summed in cell order exactly as a serial loop would sum it; the phase rates and closure
    /// counts are summed per cell, in cell order. The first failing cell (in cell order)
    /// determines the error.
    pub fn assemble(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut CscMatrix>,
    ) -> Result<()> {
        self.assemble_with(x, r, jac, false)
    }

    /// [`Self::assemble`]; with `refresh`, `jac` holds an earlier assembly of this system,
    /// unmodified since, and the constant momentum rows are left as they are (every other
    /// entry is set as `assemble` sets it, so the values are bitwise the same): it spares
    /// copying the whole constant array (16 MB on the coupled benchmark) per evaluation.
    fn assemble_with(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        mut jac: Option<&mut CscMatrix>,
        refresh: bool,
    ) -> Result<()> {
        let bs = self.dofs.block;
        let nl = 8 * bs;
        r.iter_mut().for_each(|v| *v = 0.0);
        // The momentum rows' Jacobian is constant: take it as it is (bitwise the sum the cells
        // would scatter, in the same cell order), set the balance rows' displacement columns
        // from their constant factors (the cell-by-cell sums up to round-off: the vertex
        // factor s^β/Δt multiplies the summed G once) and scatter the balance rows' flow
        // columns only, into the flow block; all three are stored after the cells' scatter,
        // in one pass (`FlowJacobian::store_into`).
        if jac.is_some() {
            // Set again once the flow block holds this evaluation.
            self.flow_block_current = false;
        }
        let constant_momentum = match (jac.as_deref_mut(), &self.constant_jacobian) {
            (Some(j), Some(c)) if c.momentum.len() == j.values.len() => true,
            (Some(j), _) => {
                j.values.iter_mut().for_each(|v| *v = 0.0);
                false
            }
            (None, _) => false,
        };
        // Offsets within a vertex block whose rows and columns the scatter adds to the
        // Jacobian: all, or with the constant parts the flow unknowns alone (the momentum rows
        // and the balance rows' displacement columns are set with the flow block below).
        let jacobian_offsets: Vec<usize> = (0..bs)
            .filter(|&c| {
                !(constant_momentum && self.dofs.u.is_some_and(|u| (u..u + 3).contains(&c)))
            })
            .collect();
        // With the constant parts, the cells' flow entries go to the compact flow block,
        // stored into the Jacobian with the constant parts after the last batch.
        let mut constant = if constant_momentum {
            self.constant_jacobian.take()
        } else {
            None
        };
        if let Some(c) = &mut constant {
            debug_assert_eq!(c.flow.offsets(), &jacobian_offsets[..]);
            c.flow.zero();
        }
        let target_offsets: Vec<usize> = match &constant {
            Some(c) => (0..c.flow.flow_block()).collect(),
            None => jacobian_offsets.clone(),
        };
        let target_offsets = &target_offsets[..];
        let want_j = jac.is_some();
        let n_cells = self.mesh.cells.len();
        // With the constant parts the cells compute flow rows and columns only: compact.
        let layout = LocalLayout::of(bs, constant.as_ref());
        // The local offsets the scatter reads, in the layout's numbering.
        let local_offsets: Vec<usize> = if constant_momentum {
            (0..jacobian_offsets.len()).collect()
        } else {
            jacobian_offsets.clone()
        };
        let batch = assembly_batch_cells(nl, layout.len(), want_j).min(n_cells.max(1));
        // Length of one cell's Jacobian buffer (1 when unused: chunks must not be empty).
        let nlj = if want_j { layout.len() } else { 1 };
        let (mut rl_buf, mut jl_buf) = std::mem::take(&mut self.element_buffers);
        rl_buf.resize(batch * nl, 0.0);
        jl_buf.resize(batch * nlj, 0.0);
        let mut accs = vec![CellAccumulator::default(); batch];
        let mut rates = [PhaseRates::default(); 2];
        let mut closure_calls = 0u64;
        let n_parts = rayon::current_num_threads().clamp(1, self.dofs.n_vertices.max(1));
        // Relative permeabilities per vertex (two-phase only; empty: computed per face).
        let phases = &self.problem.physics.phases;
        let vertex_phases: Vec<[PhaseAtVertex; 2]> = match self.dofs.s {
            Some(so) => (0..self.dofs.n_vertices)
                .into_par_iter()
                .map(|v| phase_states(phases, x[v * bs + so]))
                .collect(),
            None => Vec::new(),
        };
        let pass = AssemblyPass {
            layout,
            constant_momentum,
            vertex_phases: &vertex_phases,
        };
        for start in (0..n_cells).step_by(batch) {
            let m = batch.min(n_cells - start);
            let this = &*self;
            let results: Vec<Result<()>> = rl_buf[..m * nl]
                .par_chunks_mut(nl)
                .zip(jl_buf[..m * nlj].par_chunks_mut(nlj))
                .zip(accs[..m].par_iter_mut())
                .enumerate()
                .map(|(k, ((rl, jl), acc))| {
                    rl.iter_mut().for_each(|v| *v = 0.0);
                    *acc = CellAccumulator::default();
                    let jl = if want_j {
                        // Every entry of the layout is one the scatter reads.
                        jl.iter_mut().for_each(|v| *v = 0.0);
                        Some(jl)
                    } else {
                        None
                    };
                    this.cell_terms(start + k, x, rl, jl, &pass, acc)
                })
                .collect();
            if let Some(e) = results.into_iter().find_map(|r| r.err()) {
                self.element_buffers = (rl_buf, jl_buf);
                self.constant_jacobian = constant;
                return Err(e);
            }
            for acc in &accs[..m] {
                for ph in 0..2 {
                    rates[ph].storage += acc.rates[ph].storage;
                    rates[ph].deformation += acc.rates[ph].deformation;
                    rates[ph].outflow += acc.rates[ph].outflow;
                    rates[ph].source += acc.rates[ph].source;
                }
                closure_calls += acc.closure_calls;
            }
            let cells = &self.mesh.cells[start..start + m];
            let slots = &self.pattern.cell_slot[start..start + m];
            let target = match (&mut constant, jac.as_deref_mut()) {
                (Some(c), Some(_)) => {
                    let tbs = c.flow.flow_block();
                    let (col_ptr, values) = c.flow.parts_mut();
                    Some(ScatterTarget {
                        col_ptr,
                        values,
                        block: tbs,
                    })
                }
                (None, Some(j)) => Some(ScatterTarget {
                    col_ptr: &j.col_ptr,
                    values: &mut j.values,
                    block: bs,
                }),
                (_, None) => None,
            };
            scatter_batch(
                cells,
                slots,
                bs,
                (layout.row / 8, &local_offsets, target_offsets),
                &rl_buf[..m * nl],
                want_j.then_some(&jl_buf[..m * nlj]),
                r,
                target,
                n_parts,
            );
        }
        self.element_buffers = (rl_buf, jl_buf);
        if let Some(mut c) = constant {
            if let Some(j) = jac.as_deref_mut() {
                // The flow unknowns' Dirichlet rows in the flow block (zeroed again in the
                // global Jacobian below, with their other entries).
                for (row, diagonal) in &c.fixed_flow {
                    c.flow.set_dirichlet_row(row, *diagonal);
                }
                self.flow_block_current = true;
                // Momentum rows, the deformation columns and the flow block, range by range.
                let sat = DeformationJacobian::saturations(&self.dofs, x);
                let dt_s = self.dt_s;
                let constant = (!refresh).then_some(&c.momentum[..]);
                c.flow.store_into(j, |lo, out| {
                    c.deformation.fill(constant, &sat, dt_s, lo, out)
                });
            }
            self.constant_jacobian = Some(c);
        }
        self.rates = rates;
        self.closure_calls += closure_calls;
        // Injection of the first fluid through inlet tags.
        for &(v, q) in &self.injection {
            let dof = v * bs + self.dofs.p;
            r[dof] -= q;
            if !self.is_fixed[dof] {
                self.rates[0].injection += q;
            }
        }
        // Effective traction on loaded tags: −∫ t̄·N_b dΓ, one point per corner piece.
        if let Some(uo) = self.dofs.u {
            for &(k, tr) in &self.traction {
                let b = &self.geometry.boundary_scvf[k];
                let cell = self.mesh.cells[b.cell];
                for a in 0..8 {
                    for d in 0..3 {
                        r[cell[a] * bs + uo + d] -= tr[d] * b.area * b.shape[a];
                    }
                }
            }
        }
        // Dirichlet rows.
        for f in &self.fixed {
            r[f.dof] = x[f.dof] - f.value.eval(self.mesh.vertices[f.vertex], self.time_s);
            if let Some(j) = jac.as_deref_mut() {
                for &p in &f.row_positions {
                    j.values[p] = 0.0;
                }
                j.values[f.diagonal] = 1.0;
            }
        }
        Ok(())
    }
}

/// One cell's share of the quantities [`TpmSystem::assemble`] sums besides residual and
/// Jacobian.
#[derive(Debug, Clone, Copy, Default)]
struct CellAccumulator {
    rates: [PhaseRates; 2],
    closure_calls: u64,
}

/// Cells per assembly batch: element buffers (`nl` residual and `nlj` Jacobian entries per
/// cell) of about 4 MiB (cache-sized, bounded memory). The results do not depend on it
/// (every entry is summed in cell order).
fn assembly_batch_cells(nl: usize, nlj: usize, want_j: bool) -> usize {
    let per_cell_bytes = 8 * (nl + if want_j { nlj } else { 0 });
    ((4 << 20) / per_cell_bytes).clamp(64, 8192)
}

/// The Jacobian values of the momentum rows alone: K (displacement columns) and C (pressure
/// columns) of every cell added in cell order, each entry receiving the same additions in the
/// same order as the full scatter of [`scatter_batch`] gives it, so an assembly that stores
/// these values is bitwise the one that scatters them.
fn momentum_jacobian_values(
    pattern: &BlockPattern,
    cells: &[[usize; 8]],
    mechanics: &MechanicsCache,
    bs: usize,
    uo: usize,
    po: usize,
) -> Vec<f64> {
    let m = &pattern.matrix;
    let mut values = vec![0.0; m.values.len()];
    for (e, (cell, me)) in cells.iter().zip(mechanics.per_cell()).enumerate() {
        for b in 0..8 {
            for cj in 0..bs {
                let col = cell[b] * bs + cj;
                for a in 0..8 {
                    let pos = m.col_ptr[col] + pattern.cell_slot[e][a][b] as usize * bs;
                    for k in 0..3 {
                        let i = 3 * a + k;
                        let v = if (uo..uo + 3).contains(&cj) {
                            me.k[i * NU + 3 * b + (cj - uo)]
                        } else if cj == po {
                            me.c[i * 8 + b]
                        } else {
                            continue;
                        };
                        values[pos + uo + k] += v;
                    }
                }
            }
        }
    }
    values
}

/// Phase `ph`'s balance (0: the first fluid, cement, tested with δp; 1: marrow, tested with
/// δs) at a vertex whose marrow saturation is `s` (unused with one fluid): its row offset in
/// the vertex block, its saturation s^β (1 − s, s, or 1 with one fluid) and ds^β/ds.
#[inline]
fn phase_saturation(dofs: &DofMap, ph: usize, s: f64) -> (usize, f64, f64) {
    match (dofs.s, ph) {
        (Some(_), 0) => (dofs.p, 1.0 - s, -1.0),
        (Some(so), _) => (so, s, 1.0),
        (None, _) => (dofs.p, 1.0, 0.0),
    }
}

/// The parts of a coupled system's Jacobian that the cells need not scatter, and the flow
/// block they scatter into instead; an assembly stores all three in one pass
/// ([`FlowJacobian::store_into`]), the global Jacobian bitwise the one a full scatter gives.
#[derive(Debug, Clone)]
struct ConstantJacobian {
    /// Jacobian values of the momentum rows alone (K and C of every cell, summed in cell
    /// order), constant in a run.
    momentum: Vec<f64>,
    /// The displacement columns of the balance rows (the deformation term): entry
    /// (row (a, β), column u_b) is s^β_a / Δt · G, where G = Σ_cells ∫ N_a ∂N_b/∂x_m is
    /// constant and s^β_a the lumped saturation of the row's vertex, so an assembly sets
    /// these entries from the row factors instead of computing and scattering them cell by
    /// cell.
    deformation: DeformationJacobian,
    /// The flow rows × flow columns, which the cells scatter into (the scatter touches 4/25
    /// of the entries with two fluids, 5 unknowns per vertex, and 1/16 with one, 4).
    flow: FlowJacobian,
    /// The Dirichlet rows of flow unknowns in the flow block: their positions and their
    /// diagonal's, set there before storing as the global Jacobian gets them afterwards, so
    /// that the flow block is the global one's ([`NonlinearSystem::flow_block_values`]).
    fixed_flow: Vec<(Vec<usize>, usize)>,
}

/// The constant factors of the deformation term's Jacobian (see
/// [`ConstantJacobian::deformation`]): for every entry of the balance rows in a
/// displacement column, its position in the Jacobian values, its row's vertex and phase
/// (2 · vertex + phase, the index into [`DeformationJacobian::saturations`]) and G.
#[derive(Debug, Clone)]
struct DeformationJacobian {
    position: Vec<usize>,
    vertex_phase: Vec<u32>,
    g: Vec<f64>,
}

impl DeformationJacobian {
    fn new(
        pattern: &BlockPattern,
        cells: &[[usize; 8]],
        mechanics: &MechanicsCache,
        dofs: &DofMap,
        uo: usize,
    ) -> Self {
        let m = &pattern.matrix;
        let bs = dofs.block;
        let rows: Vec<usize> = std::iter::once(dofs.p).chain(dofs.s).collect();
        let mut sum = vec![0.0; m.values.len()];
        for (e, (cell, me)) in cells.iter().zip(mechanics.per_cell()).enumerate() {
            for a in 0..8 {
                for j in 0..NU {
                    let (b, k) = (j / 3, j % 3);
                    let col = cell[b] * bs + uo + k;
                    let pos = m.col_ptr[col] + pattern.cell_slot[e][a][b] as usize * bs;
                    for &row in &rows {
                        sum[pos + row] += me.d(a, j);
                    }
                }
            }
        }
        let (mut position, mut vertex_phase, mut g) = (Vec::new(), Vec::new(), Vec::new());
        for col in (0..m.n).filter(|c| (uo..uo + 3).contains(&(c % bs))) {
            for k in m.col_ptr[col]..m.col_ptr[col + 1] {
                let r = m.row_idx[k];
                if rows.contains(&(r % bs)) && sum[k] != 0.0 {
                    position.push(k);
                    let ph = usize::from(r % bs != dofs.p);
                    vertex_phase.push(u32::try_from(2 * (r / bs) + ph).expect("2 nv < 2^32"));
                    g.push(sum[k]);
                }
            }
        }
        DeformationJacobian {
            position,
            vertex_phase,
            g,
        }
    }

    /// The lumped saturations s^β of every vertex and phase at state `x`
    /// ([`phase_saturation`]; index 2 · vertex + phase), the row factors of [`Self::fill`].
    fn saturations(dofs: &DofMap, x: &[f64]) -> Vec<f64> {
        let bs = dofs.block;
        (0..dofs.n_vertices)
            .flat_map(|v| {
                let s = dofs.s.map_or(1.0, |so| x[v * bs + so]);
                [0, 1].map(|ph| phase_saturation(dofs, ph, s).1)
            })
            .collect()
    }

    /// Set the Jacobian values `out` = positions `lo .. lo + out.len()` of an assembly with
    /// step `dt_s`: the constant momentum rows `constant` everywhere (None: `out` holds them
    /// already, from an earlier assembly), then these entries as
    /// s^β of the row's vertex (`saturations`, [`Self::saturations`]) times G / Δt
    /// (assignments only: called per range in parallel, the result does not depend on the
    /// ranges). The row factors come from a table: computing them here took a 64-bit
    /// division per entry (the row's vertex), 435 000 entries per assembly on the benchmark.
    fn fill(
        &self,
        constant: Option<&[f64]>,
        saturations: &[f64],
        dt_s: f64,
        lo: usize,
        out: &mut [f64],
    ) {
        let inv_dt = if dt_s.is_finite() { 1.0 / dt_s } else { 0.0 };
        let hi = lo + out.len();
        if let Some(constant) = constant {
            out.copy_from_slice(&constant[lo..hi]);
        }
        let first = self.position.partition_point(|&p| p < lo);
        let last = self.position.partition_point(|&p| p < hi);
        for k in first..last {
            let sb = saturations[self.vertex_phase[k] as usize];
            out[self.position[k] - lo] = sb * self.g[k] * inv_dt;
        }
    }
}

/// Where [`scatter_batch`] adds the element Jacobians: a CSC matrix with `block` unknowns per
/// vertex on the pattern's vertex graph (column (v, c) at `v · block + c`, neighbour slot `k`
/// at rows `k · block ..` of it): the global Jacobian or its flow block ([`FlowJacobian`]).
struct ScatterTarget<'m> {
    col_ptr: &'m [usize],
    values: &'m mut [f64],
    block: usize,
}

/// Add the element residuals `rl` (nl = 8 · `bs` per cell) and Jacobians `jl` (row-major,
/// vertex blocks of `offsets.0` entries, per cell: the full or the compact [`LocalLayout`])
/// of a batch of cells into `r` and `target`, in parallel over `n_parts` contiguous vertex
/// ranges. A range owns the residual rows and the Jacobian columns (CSC: contiguous values)
/// of its vertices and visits the cells in their order, so every entry receives its
/// contributions in cell order whatever `n_parts` is. Only the Jacobian entries whose row and
/// column offsets within their local vertex blocks are both in the list `offsets.1` are
/// added, at the offsets of the list `offsets.2` (the same offsets for the global Jacobian,
/// their indices for the flow block).
#[allow(clippy::too_many_arguments)]
fn scatter_batch(
    cells: &[[usize; 8]],
    slots: &[[[u32; 8]; 8]],
    bs: usize,
    offsets: (usize, &[usize], &[usize]),
    rl: &[f64],
    jl: Option<&[f64]>,
    r: &mut [f64],
    target: Option<ScatterTarget<'_>>,
    n_parts: usize,
) {
    let (lbs, jacobian_offsets, target_offsets) = offsets;
    debug_assert_eq!(jacobian_offsets.len(), target_offsets.len());
    let nl = 8 * bs;
    let lnl = 8 * lbs;
    let n_vertices = r.len() / bs;
    let bounds: Vec<usize> = (0..=n_parts).map(|k| k * n_vertices / n_parts).collect();
    // Split the residual by vertex ranges.
    let mut r_parts = Vec::with_capacity(n_parts);
    let mut rest = r;
    for k in 0..n_parts {
        let (head, tail) = rest.split_at_mut((bounds[k + 1] - bounds[k]) * bs);
        r_parts.push(head);
        rest = tail;
    }
    // Split the Jacobian values by the same ranges of columns.
    let (col_ptr, tbs, mut v_parts): (&[usize], usize, Vec<Option<&mut [f64]>>) = match target {
        Some(t) => {
            let tbs = t.block;
            let mut parts = Vec::with_capacity(n_parts);
            let mut rest = t.values;
            for k in 0..n_parts {
                let len = t.col_ptr[bounds[k + 1] * tbs] - t.col_ptr[bounds[k] * tbs];
                let (head, tail) = rest.split_at_mut(len);
                parts.push(Some(head));
                rest = tail;
            }
            (t.col_ptr, tbs, parts)
        }
        None => (&[][..], bs, (0..n_parts).map(|_| None).collect()),
    };
    r_parts
        .into_par_iter()
        .zip(v_parts.par_iter_mut())
        .enumerate()
        .for_each(|(k, (r_part, v_part))| {
            let (lo, hi) = (bounds[k], bounds[k + 1]);
            for (e, cell) in cells.iter().enumerate() {
                let rl = &rl[e * nl..(e + 1) * nl];
                for a in 0..8 {
                    if (lo..hi).contains(&cell[a]) {
                        let base = (cell[a] - lo) * bs;
                        for ci in 0..bs {
                            r_part[base + ci] += rl[a * bs + ci];
                        }
                    }
                }
                let (Some(values), Some(jl)) = (v_part.as_deref_mut(), jl) else {
                    continue;
                };
                let jl = &jl[e * lnl * lnl..(e + 1) * lnl * lnl];
                let cell_jacobian = CellJacobian {
                    cell,
                    slots: &slots[e],
                    jl,
                    bs: lbs,
                    col_ptr,
                    tbs,
                    offset: col_ptr[lo * tbs],
                    range: lo..hi,
                };
                // The same additions in the same order for every offset count; one or two
                // offsets (the flow unknowns: p, or p and s) with the offset loops unrolled.
                match (jacobian_offsets, target_offsets) {
                    (&[c0], &[t0]) => cell_jacobian.add_to::<1>([c0], [t0], values),
                    (&[c0, c1], &[t0, t1]) => cell_jacobian.add_to::<2>([c0, c1], [t0, t1], values),
                    _ => cell_jacobian.add_to_any(jacobian_offsets, target_offsets, values),
                }
            }
        });
}

/// One cell's local Jacobian and where its columns lie in one vertex range of the target
/// ([`scatter_batch`]).
struct CellJacobian<'a> {
    cell: &'a [usize; 8],
    slots: &'a [[u32; 8]; 8],
    /// Row-major (8·bs)².
    jl: &'a [f64],
    /// Block of the local layout (the full vertex block, or the flow unknowns alone).
    bs: usize,
    col_ptr: &'a [usize],
    /// Block size of the target.
    tbs: usize,
    /// First value of the range's columns.
    offset: usize,
    range: std::ops::Range<usize>,
}

impl CellJacobian<'_> {
    /// Add the entries of the local offsets `ci` (rows and columns) to the target offsets `ti`
    /// of the columns inside the range, column by column.
    #[inline]
    fn add_to<const N: usize>(&self, ci: [usize; N], ti: [usize; N], values: &mut [f64]) {
        let (bs, tbs, nl) = (self.bs, self.tbs, 8 * self.bs);
        for b in 0..8 {
            if !self.range.contains(&self.cell[b]) {
                continue;
            }
            for (&cj, &tj) in ci.iter().zip(&ti) {
                let base = self.col_ptr[self.cell[b] * tbs + tj] - self.offset;
                for a in 0..8 {
                    let pos = base + self.slots[a][b] as usize * tbs;
                    let col = &self.jl[a * bs * nl + b * bs + cj..];
                    for r in 0..N {
                        values[pos + ti[r]] += col[ci[r] * nl];
                    }
                }
            }
        }
    }

    /// [`Self::add_to`] for any number of offsets.
    fn add_to_any(&self, ci: &[usize], ti: &[usize], values: &mut [f64]) {
        let (bs, tbs, nl) = (self.bs, self.tbs, 8 * self.bs);
        for b in 0..8 {
            if !self.range.contains(&self.cell[b]) {
                continue;
            }
            for (&cj, &tj) in ci.iter().zip(ti) {
                let base = self.col_ptr[self.cell[b] * tbs + tj] - self.offset;
                for a in 0..8 {
                    let pos = base + self.slots[a][b] as usize * tbs;
                    for (&c, &t) in ci.iter().zip(ti) {
                        values[pos + t] += self.jl[(a * bs + c) * nl + b * bs + cj];
                    }
                }
            }
        }
    }
}

/// Per-cell fluid quantities for output: viscosity and Darcy velocity of each fluid.
#[derive(Debug, Clone, Default)]
pub struct CellFluidFields {
    /// Effective viscosity of the first fluid (cement), mean over the cell's 12 faces [Pa s].
    pub mu_first: Vec<f64>,
    /// Effective viscosity of the second fluid (marrow/air) [Pa s] (empty if single-phase).
    pub mu_second: Vec<f64>,
    /// Darcy velocity of the first fluid at the cell centre [m/s].
    pub q_first: Vec<[f64; 3]>,
    /// Darcy velocity of the second fluid [m/s] (empty if single-phase).
    pub q_second: Vec<[f64; 3]>,
}

impl TpmSystem<'_> {
    /// Viscosities and Darcy velocities per cell at state `x`: q_β = −λ̄_β K ∇p̄ with ∇p̄ and the
    /// upwind mobility λ̄_β averaged over the cell's 12 sub-control-volume faces (a display
    /// quantity; the balances use the face fluxes themselves).
    pub fn cell_fluid_fields(&self, x: &[f64]) -> Result<CellFluidFields> {
        let bs = self.dofs.block;
        let mut out = CellFluidFields::default();
        let two = self.dofs.s.is_some();
        for (c, cell) in self.mesh.cells.iter().enumerate() {
            let mat = self.problem.materials[self.mesh.material[c] as usize];
            let mut p = [0.0; 8];
            let mut s = [1.0; 8];
            for a in 0..8 {
                p[a] = x[cell[a] * bs + self.dofs.p];
                if let Some(so) = self.dofs.s {
                    s[a] = x[cell[a] * bs + so];
                }
            }
            let mut gbar = [0.0; 3];
            let mut mu_sum = [0.0; 2];
            let mut lam_sum = [0.0; 2];
            for f in &self.geometry.scvf[c] {
                let mut gp = [0.0; 3];
                for k in 0..8 {
                    for d in 0..3 {
                        gp[d] += p[k] * f.grad[k][d];
                    }
                }
                for d in 0..3 {
                    gbar[d] += gp[d] / 12.0;
                }
                let gnorm = (gp[0] * gp[0] + gp[1] * gp[1] + gp[2] * gp[2]).sqrt();
                let ft = -(gp[0] * f.area_normal[0]
                    + gp[1] * f.area_normal[1]
                    + gp[2] * f.area_normal[2]);
                let up = if ft >= 0.0 {
                    f.local[0] as usize
                } else {
                    f.local[1] as usize
                };
                let states = phase_states(&self.problem.physics.phases, s[up]);
                for (ph, &PhaseAtVertex { law, kr, sb, .. }) in
                    states[..1 + usize::from(two)].iter().enumerate()
                {
                    let mu = if law.is_newtonian() {
                        law.carreau.mu_0_pa_s
                    } else {
                        let input = ClosureInput {
                            k_r: kr,
                            phase_fraction: mat.porosity * sb.max(0.0),
                            permeability_m2: mat.permeability_m2,
                            grad_p_pa_per_m: gnorm,
                        };
                        law.closure(&input, &self.options.closure)?.mu_pa_s
                    };
                    mu_sum[ph] += mu / 12.0;
                    lam_sum[ph] += kr / mu / 12.0;
                }
            }
            let q = |l: f64| {
                [
                    -l * mat.permeability_m2 * gbar[0],
                    -l * mat.permeability_m2 * gbar[1],
                    -l * mat.permeability_m2 * gbar[2],
                ]
            };
            out.mu_first.push(mu_sum[0]);
            out.q_first.push(q(lam_sum[0]));
            if two {
                out.mu_second.push(mu_sum[1]);
                out.q_second.push(q(lam_sum[1]));
            }
        }
        Ok(out)
    }
}

impl NonlinearSystem for TpmSystem<'_> {
    fn len(&self) -> usize {
        self.dofs.len()
    }

    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: Option<&mut CscMatrix>,
    ) -> Result<()> {
        self.assemble(x, r, jacobian)
    }

    /// The compact flow block of coupled systems with the constant Jacobian parts (see
    /// `ConstantJacobian::flow`).
    fn flow_block_values(&self) -> Option<&[f64]> {
        match &self.constant_jacobian {
            Some(c) if self.flow_block_current => Some(c.flow.values()),
            _ => None,
        }
    }

    /// The constant momentum rows stay as an earlier evaluation left them (see
    /// `TpmSystem::assemble_with`).
    fn evaluate_refresh(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: &mut CscMatrix,
    ) -> Result<()> {
        self.assemble_with(x, r, Some(jacobian), true)
    }

    /// The largest relative volume-balance defect over the phases, at the last evaluated state.
    fn balance_defect(&self) -> f64 {
        let phases = if self.dofs.s.is_some() { 2 } else { 1 };
        self.rates[..phases]
            .iter()
            .map(PhaseRates::relative_defect)
            .fold(0.0, f64::max)
    }

    fn jacobian_pattern(&self) -> CscMatrix {
        self.pattern.matrix.clone()
    }

    fn variable_scale(&self) -> Vec<f64> {
        let p_ref = self.problem.pressure_scale_pa;
        let lame = self.problem.materials[0].lame;
        let u_ref = p_ref * self.reference_length() / (2.0 * lame.mu_pa + lame.lambda_pa);
        let mut v = vec![1.0; self.dofs.len()];
        for vert in 0..self.dofs.n_vertices {
            let base = vert * self.dofs.block;
            v[base + self.dofs.p] = p_ref;
            if let Some(u) = self.dofs.u {
                for k in 0..3 {
                    v[base + u + k] = u_ref;
                }
            }
        }
        v
    }

    fn flow_blocks(&self) -> Option<(usize, usize)> {
        // Per vertex the flow unknowns are (p) or (p, s), pressure first.
        Some((1 + usize::from(self.dofs.s.is_some()), 0))
    }

    fn block_split(&self) -> Option<Vec<bool>> {
        let u = self.dofs.u?;
        Some(
            (0..self.dofs.len())
                .map(|i| (u..u + 3).contains(&(i % self.dofs.block)))
                .collect(),
        )
    }

    /// Saturation steps toward a degenerate end of the relative permeability are taken in the
    /// variable ψ = s^m in which the vanishing mobility is linear (m the Brooks–Corey exponent
    /// at that end: k_r^M ~ s^b as s → 0, k_r^C ~ a (1 − s)^3 as s → 1). Newton in s needs
    /// about ln(s_end/s_start)/ln(1 − 1/m) iterations to drain a box (linear convergence with
    /// ratio 0.73 at λ_bc = 3); in ψ it needs one or two. The mapped step
    /// s (1 + m Δs/s)^(1/m) equals s + Δs + O(Δs²/s), so quadratic convergence is kept; steps
    /// away from the end and all other unknowns are straight.
    fn trial_point(&self, x: &[f64], dx: &[f64], alpha: f64, out: &mut [f64]) {
        for ((o, xi), di) in out.iter_mut().zip(x).zip(dx) {
            *o = xi + alpha * di;
        }
        let (
            Some(so),
            Phases::Two {
                relative_permeability: bc,
                ..
            },
        ) = (self.dofs.s, &self.problem.physics.phases)
        else {
            return;
        };
        let bs = self.dofs.block;
        for v in 0..self.dofs.n_vertices {
            let i = v * bs + so;
            out[i] = saturation_step(bc, x[i], alpha * dx[i]);
        }
    }

    fn max_step(&self, _x: &[f64], dx: &[f64]) -> f64 {
        let Some(so) = self.dofs.s else { return 1.0 };
        let bs = self.dofs.block;
        let max_ds = (0..self.dofs.n_vertices).fold(0.0f64, |m, v| m.max(dx[v * bs + so].abs()));
        saturation_step_limit(self.options.max_saturation_change, max_ds)
    }
}

/// A decrease `dz < 0` of a saturation-like `z ∈ (0, 1]` taken in ψ = z^m:
/// ψ_new = ψ g(t), t = 1 + m dz/z, z_new = z g(t)^(1/m), with g(t) = t for t ≥ τ = 0.1 and the
/// C¹ continuation g(t) = τ²/(2τ − t) below (where the linearised ψ would not stay
/// positive): z_new stays positive, where k_r and its derivative do not vanish, and depends
/// smoothly on the line-search factor that scales `dz`. Increases, and z ≤ 0, are straight.
#[inline]
pub(crate) fn degenerate_step(z: f64, dz: f64, m: f64) -> f64 {
    const TAU: f64 = 0.1;
    if dz >= 0.0 || z <= 0.0 {
        return z + dz;
    }
    let t = 1.0 + m * dz / z;
    let g = if t >= TAU {
        t
    } else {
        TAU * TAU / (2.0 * TAU - t)
    };
    // g^(1/m): closed forms for the cement end (m = 3) and the marrow end at λ_bc = 2
    // (m = b = 4, the Buckley–Leverett cases), correctly rounded or within an ulp of powf
    // (whose exponent 1/m is itself rounded); powf took 8 % of the 1D Buckley–Leverett
    // column's run time.
    let root = if m == 3.0 {
        g.cbrt()
    } else if m == 4.0 {
        g.sqrt().sqrt()
    } else {
        g.powf(1.0 / m)
    };
    z * root
}

/// The field of unknown `field` as a vector over vertices.
pub fn vertex_field(dofs: &DofMap, x: &[f64], field: Field) -> Option<Vec<f64>> {
    dofs.index(0, field)?;
    Some(
        (0..dofs.n_vertices)
            .map(|v| x[dofs.index(v, field).expect("field present")])
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::SplitMix64;

    /// The saturation step in ψ = z^m: the closed-form roots (m = 3, 4) equal powf's to
    /// round-off (both within an ulp or two of g^(1/m); powf's exponent 1/m is itself
    /// rounded, 2e-16 relative), every m keeps z positive, the step agrees with the straight
    /// one to first order, and increases are straight. First order: z_new = z (1 + m δ)^(1/m)
    /// with δ = dz/z, whose second δ-derivative is −(m − 1)(1 + m δ)^(1/m − 2), at most
    /// 4 (m − 1) in size for m |δ| ≤ 1/2; so |z_new − (z + dz)| ≤ 2 (m − 1) dz²/z there.
    /// The sources' quadrature of a structured box's cells (parallelepipeds) by the affine
    /// shortcut equals the general trilinear path to round-off: points within 1e-15 of the
    /// box size, weights within 1e-15 relative (both are exact formulas for such a cell).
    #[test]
    fn scv_quadrature_shortcut_equals_the_trilinear_path() {
        let mesh = crate::mesh::structured_box::structured_box([3, 2, 2], [0.3, 0.7, 1.1]).unwrap();
        for c in 0..mesh.cells.len() {
            let fast = scv_quadrature_with(&mesh, c, true).unwrap();
            let general = scv_quadrature_with(&mesh, c, false).unwrap();
            for (a, b) in fast.iter().flatten().zip(general.iter().flatten()) {
                for r in 0..3 {
                    assert!((a.x[r] - b.x[r]).abs() <= 1e-15 * 1.1, "cell {c}");
                }
                assert!(
                    (a.w - b.w).abs() <= 1e-15 * b.w,
                    "cell {c}: {} vs {}",
                    a.w,
                    b.w
                );
            }
        }
    }

    #[test]
    fn degenerate_step_roots_and_first_order() {
        let mut rng = SplitMix64::new(23);
        for m in [3.0, 4.0, 11.0 / 3.0, 5.0] {
            for _ in 0..2000 {
                let z = 0.5 * (rng.next_symmetric() + 1.0) + 1e-6;
                let dz = -z * 1.5 * 0.5 * (rng.next_symmetric() + 1.0);
                let new = degenerate_step(z, dz, m);
                let t = 1.0 + m * dz / z;
                let g = if t >= 0.1 { t } else { 0.01 / (0.2 - t) };
                let reference = z * g.powf(1.0 / m);
                assert!(
                    (new - reference).abs() <= 1e-15 * reference,
                    "m {m}, z {z}, dz {dz}: {new} vs {reference}"
                );
                assert!(new > 0.0, "m {m}, z {z}, dz {dz}");
                if m * dz.abs() / z <= 0.5 {
                    let second = 2.0 * (m - 1.0) * dz * dz / z;
                    assert!(
                        (new - (z + dz)).abs() <= second + 1e-15,
                        "m {m}, z {z}, dz {dz}"
                    );
                }
                assert_eq!(degenerate_step(z, -dz, m), z - dz, "increase");
            }
        }
    }
}
