//! Boundary conditions on named mesh tags (docs/model.md §5).
//!
//! Defaults where nothing is said: no fluid flux, traction-free.

use std::sync::Arc;

/// A value that is constant or a function of position \[m\] and time \[s\].
#[derive(Clone)]
pub enum FieldValue {
    /// The same value everywhere, at all times.
    Constant(f64),
    /// A space- and time-dependent value.
    Function(Arc<dyn Fn([f64; 3], f64) -> f64 + Send + Sync>),
}

impl FieldValue {
    /// Evaluate at `x`, `t`.
    #[inline]
    pub fn eval(&self, x: [f64; 3], t: f64) -> f64 {
        match self {
            FieldValue::Constant(v) => *v,
            FieldValue::Function(f) => f(x, t),
        }
    }
}

impl std::fmt::Debug for FieldValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FieldValue::Constant(v) => write!(f, "{v}"),
            FieldValue::Function(_) => write!(f, "<function>"),
        }
    }
}

/// A primary unknown that can carry a Dirichlet condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// Displacement component 0, 1 or 2 \[m\].
    Displacement(u8),
    /// Pore pressure \[Pa\].
    Pressure,
    /// Marrow saturation \[-\].
    Saturation,
}

/// One boundary condition on the faces carrying `tag`.
#[derive(Debug, Clone)]
pub enum BoundaryCondition {
    /// Prescribed value of one unknown at every vertex of the tagged faces.
    Dirichlet {
        tag: String,
        field: Field,
        value: FieldValue,
    },
    /// Volumetric injection rate \[m³/s\] of the first fluid (cement) through the tagged faces,
    /// distributed by area (flux Q/A).
    Injection { tag: String, rate_m3_per_s: f64 },
    /// Effective traction t̄ \[Pa\] on the tagged faces.
    Traction { tag: String, traction_pa: [f64; 3] },
}

impl BoundaryCondition {
    /// The tag this condition applies to.
    pub fn tag(&self) -> &str {
        match self {
            BoundaryCondition::Dirichlet { tag, .. }
            | BoundaryCondition::Injection { tag, .. }
            | BoundaryCondition::Traction { tag, .. } => tag,
        }
    }
}
