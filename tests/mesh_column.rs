//! The column's station-by-station vertex numbering makes block ILU(0) exact (`mesh::column`).
//!
//! Every vertex of the column couples only with the vertices of its own and the two
//! neighbouring stations, and the vertices of two adjacent stations all couple with each
//! other. In station order the vertex graph is block tridiagonal with full blocks, so Gaussian
//! elimination creates no entry outside the pattern and ILU(0) is the exact LU. Checked on a
//! matrix with the pattern of a two-phase Jacobian (2×2 blocks) and random, diagonally dominant
//! values: with the column, ILU(0)⁻¹ A x returns x to round-off (exact LU of a well-conditioned
//! matrix: relative error ~1e-15, 1e-12 asserted); with the x-fastest numbering of
//! `structured_box([n, 1, 1], …)`, the same mesh, each fill entry ILU(0) drops is of the order
//! (off-diagonal)²/pivot (0.5²/15.5 ≈ 0.016 at most here), so the error is well above
//! round-off (measured 4.5e-3, against 1.0e-15 for the column; > 1e-6 asserted). The
//! factorization's own symbolic verdict (`BlockIlu0::is_exact`, which lets CPR skip its
//! pressure stage) must agree: exact on the column, not on the box.

use vertebrox::assembly::sparsity::BlockPattern;
use vertebrox::mesh::{column, structured_box, HexMesh, SplitMix64};
use vertebrox::solver::block_ilu::BlockIlu0;

/// Relative error ‖ILU(0)⁻¹ A x − x‖_∞ / ‖x‖_∞ for random diagonally dominant values on the
/// 2×2-block pattern of `mesh`, and whether the factorization reports itself exact.
fn ilu_error(mesh: &HexMesh) -> (f64, bool) {
    let bs = 2;
    let mut a = BlockPattern::new(mesh, bs).matrix;
    // Deterministic values in [-0.5, 0.5).
    let mut rng = SplitMix64::new(7);
    let mut next = || 0.5 * rng.next_symmetric();
    for j in 0..a.n {
        for k in a.col_ptr[j]..a.col_ptr[j + 1] {
            let i = a.row_idx[k];
            // Each unknown couples with at most 12 vertices × 2 unknowns: 23 off-diagonal
            // entries of at most 0.5 sum to at most 11.5 < 16 − 0.5, so every row is strictly
            // diagonally dominant (regular diagonal blocks, a well-conditioned matrix).
            a.values[k] = next() + if i == j { 16.0 } else { 0.0 };
        }
    }
    let x: Vec<f64> = (0..a.n).map(|_| next() + 1.0).collect();
    let mut b = vec![0.0; a.n];
    a.mul_vec(&x, &mut b);
    let mut ilu = BlockIlu0::new(&a, bs);
    // The pattern alone decides whether elimination drops fill (what CPR reads to skip its
    // pressure stage); it must agree with the numbers.
    let exact = ilu.is_exact();
    ilu.factor(&a).expect("regular diagonal blocks");
    ilu.solve_in_place(&mut b);
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let error = b
        .iter()
        .zip(&x)
        .fold(0.0f64, |m, (y, x)| m.max((y - x).abs()))
        / scale;
    (error, exact)
}

#[test]
fn block_ilu0_is_the_exact_lu_on_the_column() {
    let n = 50;
    let (station_order, exact) = ilu_error(&column(n, 1.0, 0.01).unwrap());
    assert!(
        station_order < 1e-12,
        "column: ILU(0) error {station_order:e}"
    );
    assert!(exact, "column: the pattern drops no fill");
    let (x_fastest, exact) = ilu_error(&structured_box([n, 1, 1], [1.0, 0.01, 0.01]).unwrap());
    assert!(
        x_fastest > 1e-6,
        "x-fastest box: ILU(0) error {x_fastest:e} (the check would not see the ordering)"
    );
    assert!(!exact, "x-fastest box: elimination drops fill");
}
