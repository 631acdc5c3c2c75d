//! Manufactured solutions on the unit cube `[0, 1]³` (x in m, t in s), for the equations
//! vertebrox discretises (see README.md for the strong forms and sign conventions).
//!
//! Every case defines its exact fields once, generically over [`Scalar`](crate::Scalar) (the [`Fields`]
//! trait); values, gradients, time derivatives and sources all come from evaluating these same
//! functions in nested dual numbers ([`crate::jet`]).

mod biot;
mod elasticity;
mod fields;
mod two_phase;

pub use biot::{Biot, BiotSource};
pub use elasticity::{Elasticity, ElasticitySource};
pub use fields::{
    divergence_rate, exact_of, grad_p, grad_u, momentum_source, Dimension, Exact, Fields, TimeLaw,
};
pub use two_phase::{TwoPhase, TwoPhaseFluxes, TwoPhaseSource};
