//! `vertebrox tube-flow`: pressure drop of a Carreau fluid pushed through a straight circular
//! tube (cannula) at a given flow rate, or the flow rate a given pressure drop drives
//! (docs/rheology.md §3.1, [`vertebrox::physics::tube_flow::Pipe`]).
//!
//! ```text
//! vertebrox tube-flow --radius 1.35e-3 --length 0.12 --flow-rate 1e-7
//! vertebrox tube-flow --radius 1.35e-3 --length 0.12 --pressure-drop 1e6 --json
//! ```

// The flag docs are clap help text, where units are written in brackets (`[m]`, `[Pa]`);
// rustdoc would read those as intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]
use vertebrox::error::{Error, Result};
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::tube_flow::{Pipe, PipeFlow};

/// Command-line arguments of `tube-flow` (SI units; fluid defaults: the cement of the source
/// paper, μ_0 1930 Pa s, μ_∞ 1.93 Pa s, λ_rh 1.38 s, n_rh 0.30).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Inner tube radius R [m], > 0.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub radius: f64,
    /// Tube length L [m], > 0.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub length: f64,
    /// Volume flow rate Q [m^3/s], > 0: prints the pressure drop (1 ml/s = 1e-6 m^3/s).
    #[arg(
        long,
        value_name = "M3_PER_S",
        allow_hyphen_values = true,
        required_unless_present = "pressure_drop",
        conflicts_with = "pressure_drop"
    )]
    pub flow_rate: Option<f64>,
    /// Pressure drop Δp over the tube [Pa], > 0: prints the flow rate instead.
    #[arg(long, value_name = "PA", allow_hyphen_values = true)]
    pub pressure_drop: Option<f64>,
    /// Zero-shear viscosity μ_0 [Pa s], > 0.
    #[arg(
        long,
        value_name = "PA_S",
        default_value_t = 1930.0,
        allow_hyphen_values = true
    )]
    pub mu0: f64,
    /// Infinite-shear viscosity μ_∞ [Pa s], 0 ≤ μ_∞ ≤ μ_0.
    #[arg(
        long,
        value_name = "PA_S",
        default_value_t = 1.93,
        allow_hyphen_values = true
    )]
    pub mu_inf: f64,
    /// Carreau time constant λ_rh [s], ≥ 0.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.38,
        allow_hyphen_values = true
    )]
    pub lambda: f64,
    /// Carreau power-law index n_rh [-], in (0, 1].
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0.30,
        allow_hyphen_values = true
    )]
    pub n: f64,
    /// Print one JSON object instead of a human-readable line.
    #[arg(long)]
    pub json: bool,
}

fn positive(name: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("a finite value > 0 {unit}"),
        ))
    }
}

/// Run `tube-flow`: validate, solve the pipe relation, print.
pub fn run(args: &Args) -> Result<()> {
    let fluid = Carreau::new(args.mu0, args.mu_inf, args.lambda, args.n)?;
    let pipe = Pipe::new(
        positive("--radius", args.radius, "m")?,
        positive("--length", args.length, "m")?,
    )?;
    let flow: PipeFlow = match (args.flow_rate, args.pressure_drop) {
        (Some(q), None) => {
            pipe.flow_from_flow_rate(&fluid, positive("--flow-rate", q, "m^3/s")?)?
        }
        (None, Some(dp)) => {
            pipe.flow_from_pressure_drop(&fluid, positive("--pressure-drop", dp, "Pa")?)?
        }
        _ => {
            return Err(Error::invalid(
                "--flow-rate/--pressure-drop",
                "both or neither",
                "exactly one of --flow-rate and --pressure-drop",
            ))
        }
    };
    if args.json {
        let v = serde_json::json!({
            "pressure_drop_pa": flow.pressure_drop_pa,
            "flow_rate_m3_per_s": flow.flow_rate_m3_per_s,
            "wall_shear_rate_per_s": flow.wall_shear_rate_per_s,
            "mean_velocity_m_per_s": flow.mean_velocity_m_per_s,
            "wall_shear_stress_pa": flow.wall_shear_stress_pa,
            "area_mean_viscosity_pa_s": flow.area_mean_viscosity_pa_s,
        });
        outln!("{v}");
    } else if args.flow_rate.is_some() {
        outln!(
            "pressure drop {:.6e} Pa ({:.6} bar) at flow rate {:.6e} m^3/s \
             (wall shear rate {:.6e} 1/s, mean velocity {:.6e} m/s)",
            flow.pressure_drop_pa,
            flow.pressure_drop_pa * 1e-5,
            flow.flow_rate_m3_per_s,
            flow.wall_shear_rate_per_s,
            flow.mean_velocity_m_per_s
        );
    } else {
        outln!(
            "flow rate {:.6e} m^3/s ({:.6e} ml/s) at pressure drop {:.6e} Pa \
             (wall shear rate {:.6e} 1/s, mean velocity {:.6e} m/s)",
            flow.flow_rate_m3_per_s,
            flow.flow_rate_m3_per_s * 1e6,
            flow.pressure_drop_pa,
            flow.wall_shear_rate_per_s,
            flow.mean_velocity_m_per_s
        );
    }
    Ok(())
}
