//! The assembly over all cells: batches, the scatter into the global residual and Jacobian,
//! and the constant parts of the Jacobian.
//!
//! Cells are taken in fixed batches; their local terms are computed in parallel and added by
//! contiguous vertex ranges, each range owning its residual rows and Jacobian columns and
//! visiting the cells in cell order, so every entry is summed as a serial loop would sum it
//! whatever the number of threads. With displacement unknowns and the element operators
//! kept, the momentum rows of the Jacobian are constant and its balance rows' displacement
//! columns a constant factor times s^β/Δt: both are set from values computed once, and the
//! cells scatter the flow rows and columns only, into the compact flow block (4/25 of the
//! entries with two fluids, 1/16 with one).

use super::cell_fields::PhaseRates;
use super::cell_kernel::{AssemblyPass, CellAccumulator, LocalLayout};
use super::constraints::{flow_block_rows, FixedDof};
use super::phase::{phase_saturation, phase_states, PhaseAtVertex};
use super::{TpmSystem, MECHANICS_CACHE_BYTES};
use crate::assembly::dof_map::DofMap;
use crate::assembly::flow_jacobian::FlowJacobian;
use crate::assembly::mechanics_cache::MechanicsCache;
use crate::assembly::mechanics_element::NU;
use crate::assembly::sparsity::BlockPattern;
use crate::error::Result;
use crate::solver::csc_matrix::CscMatrix;
use rayon::prelude::*;

impl TpmSystem<'_> {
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
    pub(super) fn assemble_with(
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
        self.add_boundary_terms(x, r, jac);
        Ok(())
    }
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

/// The parts of a coupled system's Jacobian that the cells need not scatter, and the flow
/// block they scatter into instead; an assembly stores all three in one pass
/// ([`FlowJacobian::store_into`]), the global Jacobian bitwise the one a full scatter gives.
#[derive(Debug, Clone)]
pub(super) struct ConstantJacobian {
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
    pub(super) flow: FlowJacobian,
    /// The Dirichlet rows of flow unknowns in the flow block: their positions and their
    /// diagonal's, set there before storing as the global Jacobian gets them afterwards, so
    /// that the flow block is the global one's ([`NonlinearSystem::flow_block_values`](crate::solver::newton::NonlinearSystem::flow_block_values)).
    fixed_flow: Vec<(Vec<usize>, usize)>,
}

impl ConstantJacobian {
    /// The constant parts for the cells `cells` with the element operators `mechanics` on
    /// `pattern`, the unknowns `dofs` and the Dirichlet-constrained unknowns `fixed`; `None`
    /// without displacement unknowns, without the element operators or beyond
    /// [`MECHANICS_CACHE_BYTES`].
    pub(super) fn of(
        pattern: &BlockPattern,
        cells: &[[usize; 8]],
        mechanics: &MechanicsCache,
        dofs: &DofMap,
        fixed: &[FixedDof],
    ) -> Option<Self> {
        // Within the same memory budget as the element operators (8 bytes per Jacobian entry:
        // 16 MB for the benchmark, about 0.9 GB at cylinder level 2).
        let within_budget = pattern.matrix.values.len().saturating_mul(8) <= MECHANICS_CACHE_BYTES;
        match dofs.u {
            Some(uo) if !mechanics.is_empty() && within_budget => {
                let offsets: Vec<usize> = (0..dofs.block)
                    .filter(|c| !(uo..uo + 3).contains(c))
                    .collect();
                let flow = FlowJacobian::new(pattern, &offsets);
                let fixed_flow = flow_block_rows(fixed, pattern, &flow, &offsets, dofs.block);
                Some(ConstantJacobian {
                    momentum: momentum_jacobian_values(
                        pattern, cells, mechanics, dofs.block, uo, dofs.p,
                    ),
                    deformation: DeformationJacobian::new(pattern, cells, mechanics, dofs, uo),
                    flow,
                    fixed_flow,
                })
            }
            _ => None,
        }
    }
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
