//! Degrees of freedom: one block per vertex, interleaved, holding only the unknowns the
//! physics needs: `[u_x, u_y, u_z]` (coupled), `p` (always), `s` (two-phase).

use crate::problem::{Field, Mechanics, Phases, Physics};

/// Layout of the unknowns of one vertex block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofMap {
    /// Number of mesh vertices.
    pub n_vertices: usize,
    /// Unknowns per vertex.
    pub block: usize,
    /// Offset of u_x in the block (u_y, u_z follow), if the skeleton is coupled.
    pub u: Option<usize>,
    /// Offset of p in the block.
    pub p: usize,
    /// Offset of s in the block, if two-phase.
    pub s: Option<usize>,
}

impl DofMap {
    /// Layout for `physics` on a mesh of `n_vertices` vertices.
    pub fn new(physics: &Physics, n_vertices: usize) -> Self {
        let u = matches!(physics.mechanics, Mechanics::Coupled).then_some(0);
        let p = if u.is_some() { 3 } else { 0 };
        let s = matches!(physics.phases, Phases::Two { .. }).then_some(p + 1);
        let block = p + 1 + usize::from(s.is_some());
        DofMap {
            n_vertices,
            block,
            u,
            p,
            s,
        }
    }

    /// Total number of unknowns.
    pub fn len(&self) -> usize {
        self.n_vertices * self.block
    }

    /// True for an empty mesh.
    pub fn is_empty(&self) -> bool {
        self.n_vertices == 0
    }

    /// Global index of `field` at `vertex`, if the physics has that unknown.
    pub fn index(&self, vertex: usize, field: Field) -> Option<usize> {
        let off = match field {
            Field::Displacement(c) => self.u.map(|o| o + c as usize)?,
            Field::Pressure => self.p,
            Field::Saturation => self.s?,
        };
        Some(vertex * self.block + off)
    }
}
