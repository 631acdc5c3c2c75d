//! `vertebrox rheology`: effective (Darcy-scale) viscosity of a Carreau fluid against seepage
//! velocity, as CSV (model.md §3, math-reference §3.7).
//!
//! For each seepage velocity |w| of a log-spaced list, the chosen upscaling model is evaluated
//! at the pore state (|w|, n^β = porosity (single phase, s = 1), k_r, K, |∇p|) and one row
//! `seepage_velocity_m_per_s,shear_rate_per_s,viscosity_pa_s` is written. |∇p| is the Darcy-
//! consistent value |∇p| = n^β |w| μ_eff / (k_r K) (only models that use |∇p| depend on it;
//! it is found by fixed-point iteration, exact after one step for all other models).
//!
//! Example (the paper's cement in the aluminium foam, Hirasaki–Pope):
//!
//! ```text
//! vertebrox rheology --model hirasaki-pope --velocities 1e-5:1e-1:9 --out hp.csv
//! ```

// The flag docs are clap help text, where units are written in brackets (`[s]`, `[m]`);
// rustdoc would read those as intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

use std::io::Write;
use std::path::{Path, PathBuf};
use vertebrox::error::{Error, Result};
use vertebrox::physics::average_viscosity::Variant;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::upscaling::{PoreState, Upscaling, UpscalingModel};

/// CSV header written by this command.
pub const HEADER: &str = "seepage_velocity_m_per_s,shear_rate_per_s,viscosity_pa_s";

/// Upscaling model names on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelName {
    /// Capillary bundle, C = 6.0 (Cannella et al. 1988).
    Cannella,
    /// Capillary bundle, C = 0.69 (Hirasaki & Pope 1974).
    HirasakiPope,
    /// Capillary bundle with the constant given by --c.
    CapillaryBundle,
    /// Average viscosity (Eberhard et al. 2019), radius --r-char, variant --variant.
    AverageViscosity,
}

/// Command-line arguments of `vertebrox rheology`. Defaults: the paper's cement and foam.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Upscaling model.
    #[arg(long, value_enum)]
    pub model: ModelName,
    /// Average-viscosity variant (math-reference §3.2): a = exact capillary kinematics,
    /// b = Poiseuille with the averaged viscosity, c = wall stress from |grad p|.
    #[arg(long, value_enum, default_value = "a")]
    pub variant: Variant,
    /// Capillary-bundle constant C [-] (> 0), required with --model capillary-bundle.
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub c: Option<f64>,
    /// Zero-shear viscosity mu_0 [Pa s] (> 0).
    #[arg(
        long,
        default_value_t = 1930.0,
        value_name = "PA_S",
        allow_hyphen_values = true
    )]
    pub mu0: f64,
    /// Infinite-shear viscosity mu_inf [Pa s] (0 <= mu_inf <= mu0).
    #[arg(
        long = "mu-inf",
        default_value_t = 1.93,
        value_name = "PA_S",
        allow_hyphen_values = true
    )]
    pub mu_inf: f64,
    /// Carreau time constant lambda_rh [s] (>= 0).
    #[arg(
        long,
        default_value_t = 1.38,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub lambda: f64,
    /// Carreau power-law index n_rh [-] (0 < n <= 1).
    #[arg(
        long,
        default_value_t = 0.30,
        value_name = "N",
        allow_hyphen_values = true
    )]
    pub n: f64,
    /// Intrinsic permeability K [m^2] (> 0).
    #[arg(
        long,
        default_value = "2.1e-9",
        value_name = "M2",
        allow_hyphen_values = true
    )]
    pub permeability: f64,
    /// Porosity = phase fraction n^beta [-] (single phase, s = 1), in (0, 1).
    #[arg(
        long,
        default_value_t = 0.92,
        value_name = "PHI",
        allow_hyphen_values = true
    )]
    pub porosity: f64,
    /// Characteristic pore radius R_char [m] (> 0), average-viscosity model only.
    #[arg(
        long = "r-char",
        default_value = "0.32e-3",
        value_name = "M",
        allow_hyphen_values = true
    )]
    pub r_char: f64,
    /// Relative permeability k_r [-], in (0, 1].
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "KR",
        allow_hyphen_values = true
    )]
    pub kr: f64,
    /// Seepage velocities |w| [m/s], log-spaced MIN:MAX:COUNT (0 < MIN < MAX, COUNT >= 2).
    #[arg(
        long,
        default_value = "1e-6:1e-1:11",
        value_name = "MIN:MAX:COUNT",
        allow_hyphen_values = true
    )]
    pub velocities: String,
    /// Output CSV file (written atomically); standard output if absent.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    let fluid = Carreau::new(args.mu0, args.mu_inf, args.lambda, args.n).map_err(flag_name)?;
    let model = upscaling_model(args)?.build().map_err(flag_name)?;
    check_open_unit("--porosity", args.porosity, "a porosity in (0, 1)")?;
    if !(args.kr.is_finite() && args.kr > 0.0 && args.kr <= 1.0) {
        return Err(Error::invalid(
            "--kr",
            args.kr,
            "a relative permeability in (0, 1]",
        ));
    }
    if !(args.permeability.is_finite() && args.permeability > 0.0) {
        return Err(Error::invalid(
            "--permeability",
            args.permeability,
            "a finite permeability > 0 m^2",
        ));
    }
    let velocities = parse_log_range("--velocities", &args.velocities)?;
    let mut csv = String::with_capacity(64 * (velocities.len() + 1));
    csv.push_str(HEADER);
    csv.push('\n');
    for w in velocities {
        let (g, mu) = evaluate(model.as_ref(), &fluid, args, w)?;
        csv.push_str(&format!("{w:e},{g:e},{mu:e}\n"));
    }
    match &args.out {
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(csv.as_bytes()).map_err(|e| Error::Io {
                path: PathBuf::from("<stdout>"),
                source: e,
            })
        }
        Some(path) => write_atomically(path, csv.as_bytes()),
    }
}

/// The model configuration selected by the flags.
fn upscaling_model(args: &Args) -> Result<UpscalingModel> {
    if args.c.is_some() && args.model != ModelName::CapillaryBundle {
        return Err(Error::invalid(
            "--c",
            args.c.unwrap_or_default(),
            "no --c unless --model capillary-bundle",
        ));
    }
    Ok(match args.model {
        ModelName::Cannella => UpscalingModel::Cannella,
        ModelName::HirasakiPope => UpscalingModel::HirasakiPope,
        ModelName::CapillaryBundle => match args.c {
            Some(c) => UpscalingModel::CapillaryBundle { c },
            None => {
                return Err(Error::invalid(
                    "--c",
                    "missing",
                    "a constant C > 0 with --model capillary-bundle",
                ))
            }
        },
        ModelName::AverageViscosity => UpscalingModel::AverageViscosity {
            r_char_m: args.r_char,
            variant: args.variant,
            tabulated: false,
        },
    })
}

/// (shear rate, viscosity) at seepage velocity `w`, with the Darcy-consistent |∇p|: the
/// gradient g solving k_r K g / μ_eff(w, g) = n^β w (Darcy's law). The left side increases with
/// g wherever the closure is single-valued, so g is found by bisection in ln g between the
/// Newtonian gradients at μ_0 (where the left side is ≥ n^β w, since μ_eff ≤ μ_0) and at μ_∞
/// (≤ n^β w), expanding downwards if μ_∞ = 0. Models that ignore |∇p| (capillary bundles,
/// average-viscosity variants A and B) satisfy it at the first evaluation.
fn evaluate(model: &dyn Upscaling, fluid: &Carreau, args: &Args, w: f64) -> Result<(f64, f64)> {
    let target = args.porosity * w;
    let darcy_gradient = |mu: f64| target * mu / (args.kr * args.permeability);
    let state = |g: f64| PoreState {
        seepage_velocity_m_per_s: w,
        phase_fraction: args.porosity,
        k_r: args.kr,
        permeability_m2: args.permeability,
        grad_p_pa_per_m: g,
    };
    let fail = || {
        Error::numerical(
            "rheology",
            format!(
                "model {} did not give a finite, Darcy-consistent viscosity at seepage velocity {w:e} m/s",
                model.name()
            ),
        )
    };
    // Residual in log form: ln(k_r K g / μ) − ln(n^β w).
    let residual = |y: f64| -> Option<(f64, f64, f64)> {
        let g = y.exp();
        let e = model.effective_viscosity(fluid, &state(g));
        let ok = e.mu_pa_s.is_finite() && e.mu_pa_s > 0.0 && e.shear_rate_per_s.is_finite();
        ok.then(|| {
            (
                (args.kr * args.permeability * g / e.mu_pa_s).ln() - target.ln(),
                e.shear_rate_per_s,
                e.mu_pa_s,
            )
        })
    };
    let mut hi = darcy_gradient(fluid.mu_0_pa_s).ln();
    let (r_hi, g_hi, mu_hi) = residual(hi).ok_or_else(fail)?;
    if r_hi.abs() <= 1e-13 {
        return Ok((g_hi, mu_hi));
    }
    let mut lo = if fluid.mu_inf_pa_s > 0.0 {
        darcy_gradient(fluid.mu_inf_pa_s).ln()
    } else {
        hi - 1.0
    };
    let mut expansions = 0;
    while residual(lo).ok_or_else(fail)?.0 > 0.0 {
        lo -= 2.0;
        expansions += 1;
        if expansions > 200 {
            return Err(fail());
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let (r, g, mu) = residual(mid).ok_or_else(fail)?;
        if r.abs() <= 1e-13 || hi - lo <= 1e-15 * mid.abs().max(1.0) {
            return Ok((g, mu));
        }
        if r > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Err(fail())
}

/// Parameter names from the physics constructors (`mu0`) → command-line flags (`--mu0`).
fn flag_name(e: Error) -> Error {
    match e {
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
    }
}

fn check_open_unit(name: &str, v: f64, expected: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, v, expected))
    }
}

/// Parse `MIN:MAX:COUNT` into COUNT log-spaced values from MIN to MAX (endpoints exact).
pub fn parse_log_range(name: &str, text: &str) -> Result<Vec<f64>> {
    let expected = "MIN:MAX:COUNT with finite numbers 0 < MIN < MAX and an integer COUNT >= 2";
    let bad = || Error::invalid(name, text, expected);
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let min: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let max: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
    if !(min.is_finite() && max.is_finite() && min > 0.0 && min < max && count >= 2) {
        return Err(bad());
    }
    if count > 1_000_000 {
        return Err(Error::invalid(name, text, "COUNT <= 1000000"));
    }
    let (l0, l1) = (min.ln(), max.ln());
    Ok((0..count)
        .map(|i| match i {
            0 => min,
            i if i == count - 1 => max,
            i => (l0 + (l1 - l0) * i as f64 / (count - 1) as f64).exp(),
        })
        .collect())
}

/// Write `bytes` to a temporary file beside `path`, then rename it into place.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::invalid("--out", path.display(), "a file path"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".tmp.{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| Error::Io { path: p, source }
    };
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .map_err(io(&tmp))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(io(path)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
