//! Scenarios: the TOML schema, the built-in scenarios, `--set` overrides and the translation
//! of a scenario into a mesh and a [`crate::problem::Problem`].

pub mod build;
pub mod builtin;
pub mod load;
pub mod schema;

pub use schema::Scenario;
