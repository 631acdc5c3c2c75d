//! Work against error of the two-phase manufactured case alone (vertebrox only): the
//! Newtonian-cement plane-strain fields of math-reference §6.2 ([`vertebrox::verification::mms`],
//! `manufactured::TwoPhase`) on n × n × 1 slabs of [0, 1]² × [0, 1/n] (z faces rollers), the
//! verification case's implicit-Euler steps (dt = 0.5 s to t = 1 s, as
//! `verification::mms::two_phase` runs them), with the solver's default Newton and linear
//! solver. Per level: unknowns, wall time of the whole run (set-up, every step and Newton
//! iteration) and the L2 errors of u, p and s at the final time.

use manufactured::{Dimension, TimeLaw};
use serde::Serialize;
use vertebrox::error::Result;
use vertebrox::mesh::structured_box;
use vertebrox::verification::mms::{
    run_mms_on, two_phase_setup_dim, CementModel, Stepping, MMS_DT_S as DT_S,
    MMS_T_END_S as T_END_S,
};

/// One level.
#[derive(Debug, Clone, Serialize)]
pub struct TwoPhaseRow {
    /// Cells per direction in x and y.
    pub n: usize,
    /// Unknowns.
    pub dofs: usize,
    /// Wall time of the run: system set-up and every step (not the box geometry) \[s\].
    pub wall_s: f64,
    /// ‖u − u_h‖_L2 \[m·m^(3/2)\].
    pub u_l2: f64,
    /// Lumped L2 error of p \[Pa·m^(3/2)\].
    pub p_l2: f64,
    /// Lumped L2 error of s \[m^(3/2)\].
    pub s_l2: f64,
}

/// Run the Newtonian two-phase manufactured case at `levels` (cells in x and y).
pub fn measure(levels: &[usize]) -> Result<Vec<TwoPhaseRow>> {
    let setup = two_phase_setup_dim(
        CementModel::Newtonian,
        TimeLaw::Linear,
        Dimension::PlaneStrain,
    )?;
    let stepping = Stepping::Fixed {
        dt_s: DT_S,
        t_end_s: T_END_S,
    };
    levels
        .iter()
        .map(|&n| {
            let h = 1.0 / n as f64;
            let e = run_mms_on(&setup, structured_box([n, n, 1], [1.0, 1.0, h])?, stepping)?;
            Ok(TwoPhaseRow {
                n,
                dofs: e.dofs,
                wall_s: e.wall_seconds,
                u_l2: e.u_l2,
                p_l2: e.p_l2,
                s_l2: e.s_l2,
            })
        })
        .collect()
}
