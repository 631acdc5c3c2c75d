//! The constant element operators of the momentum balance and of the deformation term on one
//! Q1 hexahedron (docs/model.md §4), computed once per cell instead of at every assembly.
//!
//! With local unknowns u_(b,m) (vertex b, component m) and p_b, 2×2×2 Gauss points q with
//! weights w_q (det J included), shape values N_a and gradients ∇N_a:
//!
//! ```text
//!     K_(a,k),(b,m) = Σ_q w_q [ μ ∂_m N_a ∂_k N_b + λ ∂_k N_a ∂_m N_b + δ_km μ ∇N_a·∇N_b ]
//!     C_(a,k),b     = −Σ_q w_q N_b ∂_k N_a
//! ```
//!
//! so that the momentum residual of the cell is K u + C p (minus the body force), and the
//! deformation rate tested with N_a, ∫ N_a div(u − u_old)/Δt, is (D (u − u_old))_a / Δt with
//! D_a,(b,m) = Σ_q w_q N_a ∂_m N_b = −C_(b,m),a. Both are linear in the unknowns with
//! coefficients that depend only on the cell's geometry and Lamé parameters, so caching them
//! turns the per-assembly cost of the momentum terms from a quadrature loop (8 points × 8 × 8
//! vertex pairs × 9 components) into two small matrix–vector products.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use crate::fe::cell_quadrature::QuadPoint;

/// Local displacement unknowns of a cell (8 vertices × 3 components).
pub const NU: usize = 24;

/// The cached operators of one cell (row-major, local index 3 a + k).
#[derive(Debug, Clone, PartialEq)]
pub struct MechanicsElement {
    /// Stiffness K \[N/m\], NU × NU.
    pub k: Vec<f64>,
    /// Pressure coupling C \[m²\], NU × 8.
    pub c: Vec<f64>,
}

impl MechanicsElement {
    /// The operators of a cell from its quadrature points and Lamé parameters μ, λ \[Pa\].
    pub fn new(quadrature: &[QuadPoint], mu_pa: f64, lambda_pa: f64) -> Self {
        let mut k = vec![0.0; NU * NU];
        let mut c = vec![0.0; NU * 8];
        for q in quadrature {
            let w = q.weight;
            for a in 0..8 {
                let ga = q.grad[a];
                for b in 0..8 {
                    let gb = q.grad[b];
                    let dot = ga[0] * gb[0] + ga[1] * gb[1] + ga[2] * gb[2];
                    for kk in 0..3 {
                        for m in 0..3 {
                            let mut v = mu_pa * ga[m] * gb[kk] + lambda_pa * ga[kk] * gb[m];
                            if kk == m {
                                v += mu_pa * dot;
                            }
                            k[(3 * a + kk) * NU + 3 * b + m] += w * v;
                        }
                        c[(3 * a + kk) * 8 + b] -= w * q.shape[b] * ga[kk];
                    }
                }
            }
        }
        MechanicsElement { k, c }
    }

    /// Bytes held by one element (for the cache's memory budget).
    pub const BYTES: usize = (NU * NU + NU * 8) * std::mem::size_of::<f64>();

    /// (K u + C p)_(a,k): the momentum residual of the cell without body force. Each row is
    /// summed in one accumulator over K's row and then C's, and four rows at a time: the
    /// four sums do not wait for each other (one row after another, each row's 32 dependent
    /// additions set the pace), and each row's sum is bitwise the row-by-row one.
    pub fn momentum(&self, u: &[f64; NU], p: &[f64; 8]) -> [f64; NU] {
        const ROWS: usize = 4;
        let mut r = [0.0; NU];
        for (i0, (k4, c4)) in self
            .k
            .chunks_exact(ROWS * NU)
            .zip(self.c.chunks_exact(ROWS * 8))
            .enumerate()
        {
            let kr: [&[f64; NU]; ROWS] =
                std::array::from_fn(|t| k4[t * NU..(t + 1) * NU].try_into().expect("NU"));
            let cr: [&[f64; 8]; ROWS] =
                std::array::from_fn(|t| c4[t * 8..(t + 1) * 8].try_into().expect("8"));
            let mut s = [0.0; ROWS];
            for j in 0..NU {
                for t in 0..ROWS {
                    s[t] += kr[t][j] * u[j];
                }
            }
            for b in 0..8 {
                for t in 0..ROWS {
                    s[t] += cr[t][b] * p[b];
                }
            }
            r[i0 * ROWS..(i0 + 1) * ROWS].copy_from_slice(&s);
        }
        r
    }

    /// (D v)_a = Σ_(b,m) D_a,(b,m) v_(b,m) with D_a,(b,m) = −C_(b,m),a: the divergence of the
    /// displacement field `v` tested with N_a \[m³\].
    pub fn divergence(&self, v: &[f64; NU]) -> [f64; 8] {
        let mut d = [0.0; 8];
        for j in 0..NU {
            let cr = &self.c[j * 8..(j + 1) * 8];
            for a in 0..8 {
                d[a] -= cr[a] * v[j];
            }
        }
        d
    }

    /// D_a,(b,m) (the entry of [`Self::divergence`]'s operator).
    #[inline]
    pub fn d(&self, a: usize, j: usize) -> f64 {
        -self.c[j * 8 + a]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::cell_quadrature::cell_quadrature;
    use crate::mesh::structured_box;

    /// On an affine cell a rigid translation has no strain (K t = 0) and a linear field
    /// u = G x has ∫ N_a div u = tr(G) ∫ N_a (the shape functions sum to one).
    #[test]
    fn rigid_translation_is_strain_free_and_divergence_is_exact_for_linear_fields() {
        let mesh = structured_box([1, 1, 1], [0.3, 0.2, 0.5]).unwrap();
        let q = cell_quadrature(&mesh, 0, 2).unwrap();
        let e = MechanicsElement::new(&q, 2.0e6, 3.0e6);
        let mut t = [0.0; NU];
        for a in 0..8 {
            t[3 * a] = 1.0;
            t[3 * a + 1] = -2.0;
            t[3 * a + 2] = 0.5;
        }
        let r = e.momentum(&t, &[0.0; 8]);
        let kmax = e.k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for v in r {
            // Round-off of sums of 24 terms of size kmax.
            assert!(v.abs() <= 1e-12 * kmax, "{v}");
        }
        let g = [[0.1, 0.2, -0.3], [0.0, -0.4, 0.5], [0.7, 0.1, 0.25]];
        let cell = mesh.cells[0];
        let mut u = [0.0; NU];
        for a in 0..8 {
            let x = mesh.vertices[cell[a]];
            for k in 0..3 {
                u[3 * a + k] = (0..3).map(|l| g[k][l] * x[l]).sum();
            }
        }
        let d = e.divergence(&u);
        let trace = g[0][0] + g[1][1] + g[2][2];
        for a in 0..8 {
            let int_na: f64 = q.iter().map(|p| p.weight * p.shape[a]).sum();
            assert!((d[a] - trace * int_na).abs() <= 1e-14 * int_na.abs().max(1e-30) * 10.0);
        }
    }

    /// The interleaved rows of `momentum` sum exactly as one row after another: bitwise the
    /// plain row-by-row K u + C p, on a distorted cell with arbitrary u and p.
    #[test]
    fn momentum_equals_the_row_by_row_sum_bitwise() {
        let mut mesh = structured_box([1, 1, 1], [0.3, 0.2, 0.5]).unwrap();
        mesh.vertices[7][0] += 0.05;
        mesh.vertices[3][2] -= 0.04;
        let q = cell_quadrature(&mesh, 0, 2).unwrap();
        let e = MechanicsElement::new(&q, 2.0e6, 3.0e6);
        let u: [f64; NU] = std::array::from_fn(|j| (j as f64 * 0.77).sin() * 1e-3);
        let p: [f64; 8] = std::array::from_fn(|b| 1e5 * (b as f64 * 1.3).cos());
        let r = e.momentum(&u, &p);
        for i in 0..NU {
            let mut s = 0.0;
            for j in 0..NU {
                s += e.k[i * NU + j] * u[j];
            }
            for b in 0..8 {
                s += e.c[i * 8 + b] * p[b];
            }
            assert_eq!(r[i].to_bits(), s.to_bits(), "row {i}");
        }
    }

    /// K is symmetric (the bilinear form of linear elasticity).
    #[test]
    fn stiffness_is_symmetric() {
        let mesh = structured_box([1, 1, 1], [0.3, 0.2, 0.5]).unwrap();
        let q = cell_quadrature(&mesh, 0, 2).unwrap();
        let e = MechanicsElement::new(&q, 2.0e6, 3.0e6);
        let kmax = e.k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..NU {
            for j in 0..NU {
                assert!((e.k[i * NU + j] - e.k[j * NU + i]).abs() <= 1e-13 * kmax);
            }
        }
    }
}
