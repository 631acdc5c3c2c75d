//! Time integration: adaptive implicit Euler.

pub mod adaptive_euler;
