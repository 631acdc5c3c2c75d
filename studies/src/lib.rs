//! # vertebrox-studies
//!
//! Studies built on the [`vertebrox`] solver library, each a generator of a report that the
//! code writes (never typed by hand):
//!
//! | study | module | command | report |
//! |---|---|---|---|
//! | the source paper reproduced, finding by finding | [`paper`] | `vertebrox paper` | `paper/REPORT.md`, `paper/paper.md` |
//! | work against error, scaling, physics options | [`performance`] | `vertebrox performance` | `performance/performance.md` |
//! | the numerical stress matrix | [`stress`] | `vertebrox stress` | `stress.json`, `studies/src/stress/README.md` |
//!
//! [`pcg`] holds the preconditioned conjugate gradients that only the comparison with NGSolve's
//! Darcy solve uses.

#[macro_use]
extern crate vertebrox;

pub mod paper;
pub mod pcg;
pub mod performance;
pub mod stress;
