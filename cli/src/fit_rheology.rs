//! `vertebrox fit-rheology`: fit the Carreau time constant λ_rh and index n_rh to two measured
//! (flow rate, pressure drop) points through a tube of known radius and length, μ_0 and μ_∞
//! fixed (docs/model.md §6, [`vertebrox::physics::rheology_fit`]).
//!
//! ```text
//! vertebrox fit-rheology --radius 1.35e-3 --length 0.12 --mu0 1930 --mu-inf 1.93 \
//!     --point 1e-7:1.046e6 --point 4e-7:1.636e6 --json
//! ```

// The flag docs are clap help text, where units are written in brackets (`[m]`, `[Pa]`);
// rustdoc would read those as intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]
use vertebrox::error::{Error, Result};
use vertebrox::physics::rheology_fit::{fit_rheology, FitParams, TubeFlowPoint};
use vertebrox::physics::tube_flow::Pipe;

/// Command-line arguments of `fit-rheology` (SI units).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Inner tube radius R [m], > 0.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub radius: f64,
    /// Tube length L [m], > 0.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub length: f64,
    /// Zero-shear viscosity μ_0 [Pa s], > 0 (held fixed).
    #[arg(long, value_name = "PA_S", allow_hyphen_values = true)]
    pub mu0: f64,
    /// Infinite-shear viscosity μ_∞ [Pa s], 0 ≤ μ_∞ < μ_0 (held fixed).
    #[arg(long, value_name = "PA_S", allow_hyphen_values = true)]
    pub mu_inf: f64,
    /// A measured point Q:DP, flow rate Q [m^3/s] and pressure drop DP [Pa], both > 0; give
    /// exactly two with different flow rates.
    #[arg(
        long = "point",
        value_name = "Q:DP",
        required = true,
        allow_hyphen_values = true
    )]
    pub points: Vec<String>,
    /// Print one JSON object {"lambda_s", "n", ...} instead of a human-readable line.
    #[arg(long)]
    pub json: bool,
}

fn parse_point(s: &str) -> Result<TubeFlowPoint> {
    let bad = || {
        Error::invalid(
            "--point",
            s,
            "Q:DP, two numbers separated by ':', Q in m^3/s > 0 and DP in Pa > 0",
        )
    };
    let (q, dp) = s.split_once(':').ok_or_else(bad)?;
    let q: f64 = q.trim().parse().map_err(|_| bad())?;
    let dp: f64 = dp.trim().parse().map_err(|_| bad())?;
    if !(q.is_finite() && q > 0.0 && dp.is_finite() && dp > 0.0) {
        return Err(bad());
    }
    Ok(TubeFlowPoint {
        flow_rate_m3_per_s: q,
        pressure_drop_pa: dp,
    })
}

/// Run `fit-rheology`: parse the points, fit, print λ_rh and n_rh.
pub fn run(args: &Args) -> Result<()> {
    if args.points.len() != 2 {
        return Err(Error::invalid(
            "--point",
            format!("{} points given", args.points.len()),
            "exactly two --point Q:DP",
        ));
    }
    let points = [parse_point(&args.points[0])?, parse_point(&args.points[1])?];
    let pipe = Pipe::new(args.radius, args.length).map_err(|e| match e {
        Error::InvalidParameter {
            name,
            value,
            expected,
        } => Error::InvalidParameter {
            name: format!("--{name}"),
            value,
            expected,
        },
        other => other,
    })?;
    let fit = fit_rheology(&pipe, args.mu0, args.mu_inf, points, &FitParams::default())?;
    if args.json {
        let v = serde_json::json!({
            "lambda_s": fit.fluid.lambda_s,
            "n": fit.fluid.n,
            "mu0_pa_s": fit.fluid.mu_0_pa_s,
            "mu_inf_pa_s": fit.fluid.mu_inf_pa_s,
            "iterations": fit.info.iterations,
            "residual": fit.info.residual,
        });
        outln!("{v}");
    } else {
        outln!(
            "lambda_rh = {:.10} s, n_rh = {:.10} (mu0 {} Pa s, mu_inf {} Pa s; {} Newton iterations, \
             max |ln dp residual| {:.1e})",
            fit.fluid.lambda_s,
            fit.fluid.n,
            fit.fluid.mu_0_pa_s,
            fit.fluid.mu_inf_pa_s,
            fit.info.iterations,
            fit.info.residual
        );
    }
    Ok(())
}
