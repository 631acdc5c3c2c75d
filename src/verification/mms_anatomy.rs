//! Anatomy of a manufactured-solution pressure error (for the 3D two-phase pressure study of
//! `verification/cases/mms-two-phase`): where the error sits and how consistent the discrete
//! equations are at the exact solution.
//!
//! - Local truncation error of each balance: the residual of the discrete system at the nodal
//!   interpolant of the exact fields (x = exact at t_end, x_old = exact at t_end − Δt), per unit
//!   box volume, in the lumped L2 norm over the unconstrained rows:
//!   `τ = (Σ_i |B_i| (r_i/|B_i|)²)^{1/2}` \[1/s\]. A consistent scheme has τ → 0.
//! - Pressure error split: the volume-weighted mean of p_h − p (a uniform shift), the lumped L2
//!   of the error with the mean removed, and the lumped L2 over the interior vertices (all
//!   coordinates in [1/4, 3/4]) against the rest.

use super::mms::{mms_problem, run_mms, MmsSetup, Stepping};
use crate::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use crate::error::Result;
use crate::fe::BoxGeometry;
use crate::mesh::structured_box;
use crate::problem::Field;

/// Measured quantities of one level.
#[derive(Debug, Clone, Copy)]
pub struct Anatomy {
    /// Cells per direction.
    pub n: usize,
    /// Lumped L2 pressure error.
    pub p_l2: f64,
    /// Volume-weighted mean of p_h − p \[Pa\].
    pub p_mean_error: f64,
    /// Lumped L2 of p_h − p − mean.
    pub p_l2_mean_free: f64,
    /// Lumped L2 of the p error over the interior vertices (all coordinates in [1/4, 3/4]).
    pub p_l2_interior: f64,
    /// Lumped L2 of the p error over the other vertices.
    pub p_l2_outer: f64,
    /// Lumped L2 saturation error.
    pub s_l2: f64,
    /// Truncation error of the cement (p) rows \[1/s\].
    pub tau_cement: f64,
    /// Truncation error of the marrow (s) rows \[1/s\].
    pub tau_marrow: f64,
}

/// Truncation errors (cement rows, marrow rows) of `setup` on the n³ cube at `t_s` with step
/// `dt_s`.
pub fn truncation(setup: &MmsSetup, n: usize, dt_s: f64, t_s: f64) -> Result<(f64, f64)> {
    let mesh = structured_box([n, n, n], [1.0, 1.0, 1.0])?;
    let geom = BoxGeometry::new(&mesh)?;
    let problem = mms_problem(setup);
    let mut sys = TpmSystem::new(&mesh, &geom, &problem, AssemblyOptions::default())?;
    let bs = sys.dofs.block;
    let nodal = |t: f64| {
        let mut x = vec![0.0; sys.dofs.len()];
        for (v, &xv) in mesh.vertices.iter().enumerate() {
            let e = (setup.exact)(xv, t);
            x[v * bs + sys.dofs.p] = e.p;
            if let Some(so) = sys.dofs.s {
                x[v * bs + so] = e.s;
            }
            if let Some(uo) = sys.dofs.u {
                for k in 0..3 {
                    x[v * bs + uo + k] = e.u[k];
                }
            }
        }
        x
    };
    sys.x_old = nodal(t_s - dt_s);
    let x = nodal(t_s);
    sys.dt_s = dt_s;
    sys.time_s = t_s;
    let mut r = vec![0.0; x.len()];
    sys.assemble(&x, &mut r, None)?;
    let norm = |field: Field| {
        (0..mesh.vertices.len())
            .filter_map(|v| {
                let i = sys.dofs.index(v, field)?;
                (!sys.is_fixed(i)).then(|| r[i] * r[i] / geom.box_volume[v])
            })
            .sum::<f64>()
            .sqrt()
    };
    Ok((norm(Field::Pressure), norm(Field::Saturation)))
}

/// Error anatomy of `setup` on the n³ cube with `stepping` (fixed steps).
pub fn anatomy(setup: &MmsSetup, n: usize, dt_s: f64, t_end_s: f64) -> Result<Anatomy> {
    let e = run_mms(setup, n, Stepping::Fixed { dt_s, t_end_s })?;
    let mesh = structured_box([n, n, n], [1.0, 1.0, 1.0])?;
    let geom = BoxGeometry::new(&mesh)?;
    let dofs = crate::assembly::dof_map::DofMap::new(&setup.physics, mesh.vertices.len());
    let err: Vec<f64> = (0..mesh.vertices.len())
        .map(|v| {
            let i = dofs.index(v, Field::Pressure).expect("p");
            e.state[i] - (setup.exact)(mesh.vertices[v], t_end_s).p
        })
        .collect();
    let vol: f64 = geom.box_volume.iter().sum();
    let mean = err
        .iter()
        .zip(&geom.box_volume)
        .map(|(e, b)| e * b)
        .sum::<f64>()
        / vol;
    let inside = |x: [f64; 3]| x.iter().all(|c| (0.25..=0.75).contains(c));
    let (mut mf, mut pin, mut pout) = (0.0, 0.0, 0.0);
    for (v, ev) in err.iter().enumerate() {
        let b = geom.box_volume[v];
        mf += b * (ev - mean).powi(2);
        if inside(mesh.vertices[v]) {
            pin += b * ev * ev;
        } else {
            pout += b * ev * ev;
        }
    }
    let (tau_cement, tau_marrow) = truncation(setup, n, dt_s, t_end_s)?;
    Ok(Anatomy {
        n,
        p_l2: e.p_l2,
        p_mean_error: mean,
        p_l2_mean_free: mf.sqrt(),
        p_l2_interior: pin.sqrt(),
        p_l2_outer: pout.sqrt(),
        s_l2: e.s_l2,
        tau_cement,
        tau_marrow,
    })
}
