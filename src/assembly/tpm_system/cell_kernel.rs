//! One cell's residual and local Jacobian, and the layout of the local Jacobian.
//!
//! A cell contributes the momentum balance and the deformation term of the fluid balances
//! (Galerkin Q1, 2×2×2 Gauss), the mass-lumped storage, the volume sources integrated by
//! 2×2×2 Gauss points in each sub-control volume (the points computed once at set-up), and
//! the fluxes through its 12 interior sub-control-volume faces (upwind mobility,
//! flux-closure viscosity). Its terms depend on its own vertices only, so an assembly
//! evaluates the cells in parallel and sums them afterwards, in cell order.

use super::cell_fields::PhaseRates;
use super::phase::{phase_saturation, phase_states, FaceViscosity, PhaseAtVertex};
use super::scatter::ConstantJacobian;
use super::TpmSystem;
use crate::assembly::mechanics_element::{MechanicsElement, NU};
use crate::error::{Error, Result};
use crate::mesh::HexMesh;

/// A quadrature point inside one sub-control volume (for volume sources): position [m] and
/// weight × det J [m³].
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ScvPoint {
    x: [f64; 3],
    w: f64,
}

/// 2×2×2 Gauss points in each of the 8 sub-control volumes of cell `c` (each scv is an octant
/// of the reference cube; manufactured sources need at least 2×2 Gauss points per scv,
/// docs/verification.md §3.2).
///
/// A parallelepiped cell (every cell of a structured box) has a constant Jacobian and an
/// affine map: det J once and x = x₀ + J ξ instead of the trilinear map and Jacobian at each
/// of the 64 points, the same to round-off (Darcy 64³ box, 262 144 cells: the system set-up
/// took 0.85–1.96 s with the general path, 0.46 s with this one, 0.2 s without sources).
pub(super) fn scv_quadrature_of(mesh: &HexMesh, c: usize) -> Result<[[ScvPoint; 8]; 8]> {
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
    pub(super) row: usize,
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
    pub(super) fn of(bs: usize, constant: Option<&ConstantJacobian>) -> Self {
        match constant {
            Some(c) => LocalLayout::compact(bs, c.flow.offsets()),
            None => LocalLayout::full(bs),
        }
    }

    /// Buffer length of one cell.
    pub(super) fn len(&self) -> usize {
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
pub(super) struct AssemblyPass<'p> {
    /// Where the cells put their local Jacobian entries.
    pub(super) layout: LocalLayout,
    /// The momentum rows' Jacobian and the displacement columns of the balance rows come
    /// from [`ConstantJacobian`].
    pub(super) constant_momentum: bool,
    /// Per vertex, both phases' state (empty for one fluid: computed per face).
    pub(super) vertex_phases: &'p [[PhaseAtVertex<'p>; 2]],
}

/// One cell's share of the quantities [`TpmSystem::assemble`] sums besides residual and
/// Jacobian.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CellAccumulator {
    pub(super) rates: [PhaseRates; 2],
    pub(super) closure_calls: u64,
}

impl TpmSystem<'_> {
    /// Residual and local Jacobian of cell `c`. `jl` holds the entries where `pass.layout`
    /// puts them (row-major (8·block)², or the flow rows and columns alone); with
    /// `pass.constant_momentum` its momentum rows are left out (the assembly stores the
    /// constant ones instead, [`ConstantJacobian`]). `acc` receives the cell's share of the
    /// phase rates and its closure-call count (summed over cells in cell order by [`Self::assemble`]).
    pub(super) fn cell_terms(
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
        let stab_outflow =
            crate::assembly::stabilization::add_cell_terms(self, c, &p, &s, rl, jl, &layout);
        acc.rates[0].outflow += stab_outflow[0];
        acc.rates[1].outflow += stab_outflow[1];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
