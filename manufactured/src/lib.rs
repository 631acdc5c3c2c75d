//! Exact solutions for verifying vertebrox, independent of it.
//!
//! This crate has its own copy of the laws (Carreau, Brooks–Corey, capillary-bundle and
//! average-viscosity upscaling, [`laws`]) so that a bug in the solver's laws cannot cancel out
//! of a manufactured source term. Sources are computed by forward-mode automatic
//! differentiation ([`Scalar`], [`Dual`]) of the exact fields and the laws: no finite
//! differences, no hand-derived formulas.
//!
//! - [`cases`]: manufactured solutions on the unit cube — [`Elasticity`], [`Biot`], [`TwoPhase`].
//! - [`buckley_leverett`]: exact entropy solution of 1D cement-displacing-marrow flow, Newtonian
//!   or with rate-dependent (implicit) fractional flow.
//! - [`terzaghi`]: 1D consolidation series.
//!
//! See `README.md` beside `Cargo.toml` for the fields, the terms they exercise and the sign
//! conventions.

pub mod buckley_leverett;
pub mod cases;
pub mod dual;
pub mod error;
pub mod laws;
pub mod roots;
pub mod scalar;
pub mod terzaghi;

pub use buckley_leverett::{BuckleyLeverett, BuckleyLeverettParams, Wave};
pub use cases::{Biot, Dimension, Elasticity, Exact, TimeLaw, TwoPhase};
pub use dual::{jet, Dual};
pub use error::{Error, Result};
pub use laws::rheology::{Rheology, Upscaling};
pub use scalar::Scalar;
pub use terzaghi::{Terzaghi, TerzaghiParams};
