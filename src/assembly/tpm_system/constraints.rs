//! The initial and boundary conditions on the unknowns, and their terms in an assembly.
//!
//! Set-up: the Dirichlet-constrained unknowns of the tagged boundary vertices with the
//! positions of their Jacobian rows, the injection rate of each boundary piece of an inlet
//! (the tag's rate shared by area) and the loaded boundary pieces of traction tags. In an
//! assembly, after the cells: the injection enters the first fluid's rows, the traction the
//! momentum rows, and each Dirichlet row becomes x − x̄ with a unit Jacobian row, replacing
//! what the cells added to it.

use super::TpmSystem;
use crate::assembly::dof_map::DofMap;
use crate::assembly::flow_jacobian::FlowJacobian;
use crate::assembly::sparsity::BlockPattern;
use crate::error::{Error, Result};
use crate::fe::box_geometry::BoxGeometry;
use crate::mesh::HexMesh;
use crate::problem::{BoundaryCondition, FieldValue, Problem};
use crate::solver::csc_matrix::CscMatrix;

/// A Dirichlet-constrained unknown.
#[derive(Debug, Clone)]
pub(super) struct FixedDof {
    dof: usize,
    vertex: usize,
    value: FieldValue,
    row_positions: Vec<usize>,
    diagonal: usize,
}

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

/// The boundary data of a system, from the problem's boundary conditions in their order (an
/// unknown constrained by several Dirichlet conditions keeps the first).
pub(super) struct BoundaryData {
    /// The Dirichlet-constrained unknowns.
    pub(super) fixed: Vec<FixedDof>,
    /// Per unknown, whether it is constrained.
    pub(super) is_fixed: Vec<bool>,
    /// Injection of the first fluid: vertex and rate \[m³/s\].
    pub(super) injection: Vec<(usize, f64)>,
    /// Traction: boundary piece (index into `BoxGeometry::boundary_scvf`) and traction \[Pa\].
    pub(super) traction: Vec<(usize, [f64; 3])>,
}

impl BoundaryData {
    /// The boundary data of `problem` on `mesh` for the unknowns `dofs`, with the Jacobian
    /// positions of the constrained rows in `pattern`.
    pub(super) fn new(
        mesh: &HexMesh,
        geometry: &BoxGeometry,
        problem: &Problem,
        dofs: &DofMap,
        pattern: &BlockPattern,
    ) -> Result<Self> {
        let nv = mesh.vertices.len();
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
        Ok(BoundaryData {
            fixed,
            is_fixed,
            injection,
            traction,
        })
    }
}

/// The Dirichlet rows of the flow unknowns among `fixed` in the flow block `flow` of the
/// flow unknowns at the vertex offsets `offsets` (vertex block `bs`): per row the positions
/// of its entries and of its diagonal (the `fixed_flow` of the constant Jacobian parts).
pub(super) fn flow_block_rows(
    fixed: &[FixedDof],
    pattern: &BlockPattern,
    flow: &FlowJacobian,
    offsets: &[usize],
    bs: usize,
) -> Vec<(Vec<usize>, usize)> {
    fixed
        .iter()
        .filter_map(|f| {
            let (v, c) = (f.vertex, f.dof % bs);
            let g = offsets.iter().position(|&o| o == c)?;
            let row = pattern.adjacency[v]
                .iter()
                .flat_map(|&j| {
                    (0..offsets.len()).map(move |fj| {
                        flow.position(pattern, j as usize, fj, v, g)
                            .expect("symmetric adjacency")
                    })
                })
                .collect();
            let diagonal = flow
                .position(pattern, v, g, v, g)
                .expect("diagonal in pattern");
            Some((row, diagonal))
        })
        .collect()
}

impl TpmSystem<'_> {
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

    /// The boundary terms of an assembly at state `x`, added after the cells': injection of
    /// the first fluid through inlet tags (and its rate), the effective traction on loaded
    /// tags, then the Dirichlet rows of `r` and, if given, of `jac`.
    pub(super) fn add_boundary_terms(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        mut jac: Option<&mut CscMatrix>,
    ) {
        let bs = self.dofs.block;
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
    }
}
