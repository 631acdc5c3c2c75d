//! The discrete problem a run solves, independent of how it was specified (scenario file,
//! verification case): which physics, material parameters per material id, boundary
//! conditions on mesh tags, optional volume sources and the initial state.

pub mod boundary;
pub mod physics;

pub use boundary::{BoundaryCondition, Field, FieldValue};
pub use physics::{Material, Mechanics, Phases, Physics};

use std::sync::Arc;

/// Volume source terms (for manufactured solutions): strong-form right-hand sides at a point.
pub trait VolumeSources: Send + Sync {
    /// Momentum source f_u \[N/m³\] at `x` \[m\], time `t` \[s\].
    fn momentum(&self, x: [f64; 3], t: f64) -> [f64; 3];
    /// Volume source of the balance tested with δp (cement, or the single fluid) \[1/s\].
    fn first_fluid(&self, x: [f64; 3], t: f64) -> f64;
    /// Volume source of the marrow balance (two-phase only) \[1/s\].
    fn second_fluid(&self, x: [f64; 3], t: f64) -> f64;
}

/// Initial values of the unknowns.
#[derive(Clone)]
pub struct InitialState {
    /// Pressure p(x, 0) \[Pa\].
    pub pressure: FieldValue,
    /// Marrow (second-fluid) saturation s(x, 0) \[-\].
    pub saturation: FieldValue,
    /// Displacement u(x, 0) \[m\], per component.
    pub displacement: [FieldValue; 3],
}

impl Default for InitialState {
    /// docs/model.md §5: s = 1 (pores full of the resident fluid), p = 0, u = 0.
    fn default() -> Self {
        InitialState {
            pressure: FieldValue::Constant(0.0),
            saturation: FieldValue::Constant(1.0),
            displacement: [
                FieldValue::Constant(0.0),
                FieldValue::Constant(0.0),
                FieldValue::Constant(0.0),
            ],
        }
    }
}

/// Everything the assembly needs besides the mesh.
#[derive(Clone)]
pub struct Problem {
    /// Physics choice and fluid laws.
    pub physics: Physics,
    /// Material parameters indexed by the mesh's material id.
    pub materials: Vec<Material>,
    /// Boundary conditions on tags.
    pub boundary: Vec<BoundaryCondition>,
    /// Optional volume sources.
    pub sources: Option<Arc<dyn VolumeSources>>,
    /// Initial state.
    pub initial: InitialState,
    /// Reference pressure \[Pa\] used to scale the pressure unknowns (any dimensionally consistent
    /// estimate of the pressures in the run; it affects conditioning, not the answer).
    pub pressure_scale_pa: f64,
}
