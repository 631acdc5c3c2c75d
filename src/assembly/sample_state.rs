//! A reproducible non-trivial state of the benchmark cylinder, for timing and testing the
//! assembly and the linear solvers away from the initial state (where the saturation is
//! uniform and many terms vanish).

use super::tpm_system::TpmSystem;

/// A benchmark state: radial pressure profile and a cement cloud around the cannula tip
/// (interior vertices; Dirichlet values kept).
pub fn benchmark_state(sys: &TpmSystem<'_>) -> Vec<f64> {
    let mut x = sys.initial_state();
    let bs = sys.dofs.block;
    for (v, xv) in sys.mesh.vertices.iter().enumerate() {
        if sys.is_fixed(v * bs + sys.dofs.p) {
            continue;
        }
        let r = (xv[0].powi(2) + xv[1].powi(2) + (xv[2] - 0.015).powi(2)).sqrt();
        x[v * bs + sys.dofs.p] = 1e6 * (-r / 0.005).exp();
        if let Some(s) = sys.dofs.s {
            x[v * bs + s] = 1.0 - 0.9 * (-r / 0.004).exp();
        }
    }
    x
}
