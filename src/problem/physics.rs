//! Which physics a scene solves; a scene pays only for what it needs.
//!
//! | choice | unknowns per vertex |
//! |---|---|
//! | coupled, two-phase | u_x, u_y, u_z, p, s |
//! | coupled, single-phase | u_x, u_y, u_z, p |
//! | rigid, two-phase | p, s |
//! | rigid, single-phase | p |
//!
//! A Newtonian fluid skips the rheology closure altogether (`FluidLaw::is_newtonian`).

use crate::physics::brooks_corey::BrooksCorey;
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;

/// Skeleton mechanics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mechanics {
    /// Linear-elastic skeleton coupled to the flow (displacement unknowns).
    Coupled,
    /// Rigid skeleton: no displacement unknowns at all.
    Rigid,
}

/// Pore fluids.
#[derive(Debug, Clone)]
pub enum Phases {
    /// One fluid filling the pores (saturation 1, no saturation unknown).
    Single { fluid: FluidLaw },
    /// Cement (tested with δp) displacing the resident fluid/marrow (tested with δs).
    Two {
        cement: FluidLaw,
        marrow: FluidLaw,
        relative_permeability: BrooksCorey,
    },
}

/// The physics choice of a run.
#[derive(Debug, Clone)]
pub struct Physics {
    /// Skeleton mechanics.
    pub mechanics: Mechanics,
    /// Pore fluids.
    pub phases: Phases,
}

/// Material parameters of one material id.
#[derive(Debug, Clone, Copy)]
pub struct Material {
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Initial porosity n^F_0 \[-\] (frozen in the linearised model).
    pub porosity: f64,
    /// Lamé parameters of the skeleton (used when mechanics is coupled).
    pub lame: LameParameters,
}
