//! The constant element operators of the momentum balance ([`MechanicsElement`]) of every cell
//! of a mesh, each distinct operator stored once.
//!
//! The benchmark cylinder is built from rings and layers, so many cells are translated copies
//! of one another, and their operators, computed from the same coordinate differences, come
//! out bitwise equal: 464 distinct operators for the 2560 cells of level 0, 2688 for the
//! 20 480 of level 1. Cells that share an operator share its storage, and an assembly that
//! reads a shared operator computes with exactly the numbers it would have computed with its
//! own copy. Sharing only bitwise-equal operators keeps every result the same as with one
//! operator per cell; it cuts the memory the momentum residual streams at every assembly
//! (15.7 MB → 2.8 MB on the benchmark) and lets finer meshes keep their operators within
//! the memory budget.

use super::mechanics_element::MechanicsElement;
use rayon::prelude::*;
use std::collections::HashMap;

/// Cells whose operators are computed in parallel before they are compared with the stored
/// ones (bounds the memory of operators not yet compared to 4096 × 6 KiB = 24 MiB).
const CHUNK_CELLS: usize = 4096;

/// The operators of the cells of a mesh, each distinct one stored once.
#[derive(Debug, Clone, Default)]
pub struct MechanicsCache {
    distinct: Vec<MechanicsElement>,
    /// For each cell, its operator in `distinct`.
    of_cell: Vec<u32>,
}

/// A hash of the bits of an operator (the FNV-1a recurrence applied to whole 64-bit words,
/// not bytes): equal operators have equal hashes; the stored operators with the same hash are
/// then compared bit by bit.
fn bits_hash(e: &MechanicsElement) -> u64 {
    e.k.iter()
        .chain(&e.c)
        .fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
            (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
        })
}

/// True when the two operators are equal bit for bit (so -0.0 and 0.0 differ, and a NaN
/// equals only the same NaN).
fn bitwise_equal(a: &MechanicsElement, b: &MechanicsElement) -> bool {
    let same = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits())
    };
    same(&a.k, &b.k) && same(&a.c, &b.c)
}

impl MechanicsCache {
    /// The operators `element(c)` of cells `0..n_cells`, computed in parallel on the current
    /// rayon pool, or `None` once the distinct operators and the per-cell index would exceed
    /// `budget_bytes`. Operators are numbered in the order of their first cell, so the cache
    /// does not depend on the number of threads. How many operators are distinct is known only
    /// once they are computed: a mesh beyond the budget pays for computing (and briefly
    /// holding) operators up to the budget before it gives up and its assemblies recompute
    /// them. The budget counts the per-cell index (4 bytes per cell) besides the operators.
    pub fn build(
        n_cells: usize,
        budget_bytes: usize,
        element: impl Fn(usize) -> MechanicsElement + Sync,
    ) -> Option<Self> {
        if n_cells > u32::MAX as usize {
            return None;
        }
        let index_bytes = n_cells.saturating_mul(std::mem::size_of::<u32>());
        let mut cache = MechanicsCache {
            distinct: Vec::new(),
            of_cell: Vec::with_capacity(n_cells),
        };
        let mut by_hash: HashMap<u64, Vec<u32>> = HashMap::new();
        for start in (0..n_cells).step_by(CHUNK_CELLS) {
            let end = (start + CHUNK_CELLS).min(n_cells);
            let computed: Vec<(MechanicsElement, u64)> = (start..end)
                .into_par_iter()
                .map(|c| {
                    let e = element(c);
                    let h = bits_hash(&e);
                    (e, h)
                })
                .collect();
            for (e, h) in computed {
                let candidates = by_hash.entry(h).or_default();
                let found = candidates
                    .iter()
                    .copied()
                    .find(|&i| bitwise_equal(&cache.distinct[i as usize], &e));
                let id = match found {
                    Some(i) => i,
                    None => {
                        let i = cache.distinct.len() as u32;
                        cache.distinct.push(e);
                        candidates.push(i);
                        let bytes = cache
                            .distinct
                            .len()
                            .saturating_mul(MechanicsElement::BYTES)
                            .saturating_add(index_bytes);
                        if bytes > budget_bytes {
                            return None;
                        }
                        i
                    }
                };
                cache.of_cell.push(id);
            }
        }
        Some(cache)
    }

    /// The operator of cell `c` (`None` for an empty cache or a cell beyond it).
    #[inline]
    pub fn get(&self, c: usize) -> Option<&MechanicsElement> {
        self.of_cell.get(c).map(|&i| &self.distinct[i as usize])
    }

    /// True when no cell has an operator (not cached).
    pub fn is_empty(&self) -> bool {
        self.of_cell.is_empty()
    }

    /// Distinct operators stored.
    pub fn distinct_len(&self) -> usize {
        self.distinct.len()
    }

    /// The operators of the cells in cell order.
    pub fn per_cell(&self) -> impl Iterator<Item = &MechanicsElement> + '_ {
        self.of_cell.iter().map(|&i| &self.distinct[i as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::cell_quadrature::cell_quadrature;
    use crate::mesh::structured_box;

    fn element(k0: f64) -> MechanicsElement {
        MechanicsElement {
            k: vec![k0; 4],
            c: vec![1.0; 2],
        }
    }

    /// Equal operators are stored once and every cell reads back exactly its own; a -0.0
    /// that differs from 0.0 only in its sign bit counts as different.
    #[test]
    fn shares_bitwise_equal_operators_only() {
        let values = [1.0, 2.0, 1.0, 0.0, -0.0, 2.0, 1.0];
        let cache = MechanicsCache::build(values.len(), usize::MAX, |c| element(values[c]))
            .expect("within budget");
        assert_eq!(cache.distinct_len(), 4);
        for (c, &v) in values.iter().enumerate() {
            let e = cache.get(c).expect("cached");
            assert_eq!(e.k[0].to_bits(), v.to_bits(), "cell {c}");
        }
        assert!(cache.get(values.len()).is_none());
        let per_cell: Vec<u64> = cache.per_cell().map(|e| e.k[0].to_bits()).collect();
        let expected: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        assert_eq!(per_cell, expected);
    }

    /// The budget counts the distinct operators and the per-cell index: two distinct
    /// operators of 6 KiB each and 4 bytes per cell.
    #[test]
    fn gives_up_beyond_the_budget() {
        let n = 10;
        let two = 2 * MechanicsElement::BYTES + 4 * n;
        let alternating = |c: usize| element((c % 2) as f64);
        assert!(MechanicsCache::build(n, two, alternating).is_some());
        assert!(MechanicsCache::build(n, two - 1, alternating).is_none());
    }

    /// On a uniform box every cell is a translated copy of the first and its operator is
    /// computed from the same coordinate differences, so one operator serves all (the box
    /// spacing 0.25 is exact in binary); across chunks as well (5000 cells > one chunk).
    #[test]
    fn a_uniform_box_needs_one_operator() {
        let mesh = structured_box([25, 20, 10], [6.25, 5.0, 2.5]).unwrap();
        let n = mesh.cells.len();
        assert!(n > CHUNK_CELLS);
        let cache = MechanicsCache::build(n, usize::MAX, |c| {
            MechanicsElement::new(&cell_quadrature(&mesh, c, 2).unwrap(), 2.0e6, 3.0e6)
        })
        .unwrap();
        assert_eq!(cache.distinct_len(), 1);
        let own = MechanicsElement::new(&cell_quadrature(&mesh, n - 1, 2).unwrap(), 2.0e6, 3.0e6);
        assert!(bitwise_equal(cache.get(n - 1).unwrap(), &own));
    }
}
