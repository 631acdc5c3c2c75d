//! The closed-form parts of the reproduction: the cement rheology fit (model.md §6: λ_rh and
//! n_rh from tube-flow pressures at 0.1 and 0.4 ml/s with μ_0, μ_∞ fixed) and the sensitivity
//! of the device part of the force, A_plunger Δp_device(Q), to the assumed cannula.

use std::f64::consts::PI;
use vertebrox::error::Result;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::rheology_fit::{fit_rheology, FitParams, TubeFlowPoint};
use vertebrox::physics::tube_flow::Pipe;
use vertebrox::scenario::schema::DeviceSpec;

/// The published cement (source Table 1): μ_0 = 1930 Pa s, μ_∞ = 1.93 Pa s, λ_rh = 1.38 s,
/// n_rh = 0.30.
pub fn published_cement() -> Result<Carreau> {
    Carreau::new(1930.0, 1.93, 1.38, 0.30)
}

/// Result of the round trip published law → tube-flow pressures → fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RheologyRoundTrip {
    /// Δp through the cannula at 0.1 ml/s \[Pa\].
    pub dp_q01_pa: f64,
    /// Δp through the cannula at 0.4 ml/s \[Pa\].
    pub dp_q04_pa: f64,
    /// Fitted λ_rh \[s\].
    pub lambda_s: f64,
    /// Fitted n_rh \[-\].
    pub n: f64,
    /// Newton iterations of the fit.
    pub iterations: usize,
}

/// Generate the two tube-flow points through the default cannula (DeviceSpec::default) from
/// the published law and fit λ_rh, n_rh back.
pub fn rheology_round_trip() -> Result<RheologyRoundTrip> {
    let d = DeviceSpec::default();
    let pipe = Pipe::new(d.cannula_inner_diameter_m / 2.0, d.cannula_length_m)?;
    let c = published_cement()?;
    let (q1, q4) = (1e-7, 4e-7);
    let dp1 = pipe.pressure_drop(&c, q1)?;
    let dp4 = pipe.pressure_drop(&c, q4)?;
    let fit = fit_rheology(
        &pipe,
        c.mu_0_pa_s,
        c.mu_inf_pa_s,
        [
            TubeFlowPoint {
                flow_rate_m3_per_s: q1,
                pressure_drop_pa: dp1,
            },
            TubeFlowPoint {
                flow_rate_m3_per_s: q4,
                pressure_drop_pa: dp4,
            },
        ],
        &FitParams::default(),
    )?;
    Ok(RheologyRoundTrip {
        dp_q01_pa: dp1,
        dp_q04_pa: dp4,
        lambda_s: fit.fluid.lambda_s,
        n: fit.fluid.n,
        iterations: fit.info.iterations,
    })
}

/// Device force A_plunger Δp_device \[N\] of the published cement at rate `q_m3_per_s` through a
/// cannula of inner diameter `d_m` and length `l_m`, plunger diameter `plunger_m`.
pub fn device_force_n(q_m3_per_s: f64, d_m: f64, l_m: f64, plunger_m: f64) -> Result<f64> {
    let pipe = Pipe::new(d_m / 2.0, l_m)?;
    let dp = pipe.pressure_drop(&published_cement()?, q_m3_per_s)?;
    Ok(PI * plunger_m * plunger_m / 4.0 * dp)
}

/// Cannula inner diameters of the sensitivity sweep \[m\]: 13 G … 8 G (1.5–3.4 mm).
pub const INNER_DIAMETERS_M: [f64; 9] = [
    1.5e-3, 1.75e-3, 2.0e-3, 2.2e-3, 2.39e-3, 2.6e-3, 2.8e-3, 3.1e-3, 3.4e-3,
];
/// Cannula lengths of the sensitivity sweep \[m\].
pub const LENGTHS_M: [f64; 3] = [0.08, 0.12, 0.15];

/// Device force against inner diameter for one cannula length: (length \[m\], [(d \[m\], F \[N\])]).
pub type DeviceCurve = (f64, Vec<(f64, f64)>);

/// Device force against inner diameter for each length at rate `q`.
pub fn device_sweep(q_m3_per_s: f64) -> Result<Vec<DeviceCurve>> {
    let plunger = DeviceSpec::default().plunger_diameter_m;
    LENGTHS_M
        .iter()
        .map(|&l| {
            let pts = INNER_DIAMETERS_M
                .iter()
                .map(|&d| Ok((d, device_force_n(q_m3_per_s, d, l, plunger)?)))
                .collect::<Result<Vec<_>>>()?;
            Ok((l, pts))
        })
        .collect()
}
