//! Buckley–Leverett verification (docs/verification.md §6): the real 3D solver on a one-cell-thick
//! column against the exact entropy solution of `manufactured::BuckleyLeverett`.
//!
//! Set-up (reproduces the 1D Riemann problem of docs/verification.md §6.1 exactly):
//! - mesh `column(n, L = 1 m, W = 0.1 m)`, rigid skeleton, two-phase, porosity φ = 0.5,
//!   K = 1 m², μ_M = 1 Pa s (only the mobility ratio matters for the saturation);
//! - inlet x_min: `Injection` of cement at Q = v_t W² (v_t = 1 m/s), distributed by area. The
//!   boundary flux into the inlet box is then pure cement at the total rate, i.e. the upwind
//!   flux v_t f(s_L = 1) of the Riemann problem; the inlet box is a half box [0, h/2];
//! - outlet x_max: Dirichlet p = 0 and s = 1 (marrow; outflow only, so s there is never used
//!   upwind while the front is inside);
//! - lateral walls: nothing (no flow); x-only data make the lateral scvf fluxes vanish;
//! - initial s = 1 (pure marrow), p = 0;
//! - implicit Euler with fixed steps, CFL = 0.5 on the front speed σ (dt = h/(2σ), adjusted so that
//!   an integer number of steps ends at t = 0.5 m/σ: the front is at mid-column).
//!
//! Errors (cement saturation s^C = 1 − s, per x-station, mean of its 4 vertices):
//! - `s_l1`: Σ_i |B_i|₁D |s^C_i − ⟨S⟩_{B_i}| with ⟨S⟩ the exact dual-cell average
//!   (`average_over`, exact across the shock), \[m\];
//! - front position error (gated, ≤ 2h at the finest level): |x_f,num − σ t| \[m\] with x_f,num
//!   the equal-area (mass-balance) front location of [`equal_area_front`]: the position of
//!   the exact profile's shock that holds the scheme's cement volume between a point x_a
//!   halfway behind the front and the outlet (Whitham's equal-area rule for a smeared shock);
//! - threshold front error (reported, `front_threshold_error_m`): x_f,num where s^C crosses
//!   s*/2 (linear interpolation between stations, searched from downstream).
//!
//! Why the threshold crossing is not the gated definition. The implicit first-order upwind
//! scheme is conservative, so the smeared shock travels at the Rankine–Hugoniot speed and the
//! cement volume ahead of any point behind it is right up to the (small) flux error there;
//! but its numerical diffusion D ≈ σh(1 + ν)/2 (ν the Courant number) widens the profile, and
//! the Buckley–Leverett shock is not compressive on its upper side: Welge's tangency
//! f'(s*) = σ makes the characteristics behind it run parallel to it, so the shoulder at s*
//! spreads like a contact, √(D t) ∝ √(h x_f), while the foot stays O(h) sharp: the smearing
//! is asymmetric. The s*/2 crossing therefore lags or leads by a multiple of
//! the smearing width: measured (CFL 0.5, h = 1/100 … 1/800) it shrinks like h^0.75–0.8, i.e.
//! 1.5h → 2.3h for (λ_bc, μ_C/μ_M) = (2, 1), 2.2h → 3.4h for (2, 0.1), so "≤ 2h" fails at
//! h = 1/800 not because the front is misplaced but because the threshold measures width.
//! A smaller Courant number lowers D only by the factor (1 + ν)/1.5 (ν = 0.5 → 0.1: √(1.1/1.5)
//! = 0.86 in the width) at 5× the steps, and does not change the √h scaling; measured for
//! (2, 0.1) at h = 1/200 (ignored test `front_error_against_courant_number`): threshold error
//! 2.54h at CFL 0.5, 2.04h at CFL 0.1 (3.4× the wall time), still above 2h. The equal-area
//! location is the standard position of a captured shock (the shock fitted to the smeared
//! profile by conservation), insensitive to how the smearing is distributed: its error is the
//! cement-volume defect upstream of x_a over s*, i.e. the time-integrated flux error at x_a
//! (0.94h at CFL 0.5, 0.78h at CFL 0.1 in the same runs). It converges like the L1 error
//! (order ≈ 0.8 on these levels; (2, 0.1): 0.84h, 0.94h at h = 1/100, 1/200), so it is a
//! measure of the scheme's accuracy, not of the profile's width.
//! - volume error: |V_C(t) − Q t| / (Q t), V_C = Σ_interior |B_i| φ s^C_i (the front has not
//!   reached the outlet, so no cement left the column), and the per-step balance of the
//!   solver's phase rates.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // gates are written `!(x >= bound)` so that NaN fails them
#![allow(clippy::needless_range_loop)] // index loops mirror the tensor/station notation

use super::driver::{exact_err, run_fixed, timed, BalanceMonitor};
use super::mms::gate;
use super::report::{CaseReport, LevelReport};
use crate::assembly::tpm_system::{vertex_field, AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::mesh::column;
use crate::physics::brooks_corey::BrooksCorey;
use crate::physics::capillary_bundle::CapillaryBundle;
use crate::physics::carreau::Carreau;
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::physics::upscaling::Upscaling;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use manufactured::{BuckleyLeverett, BuckleyLeverettParams, Rheology, Upscaling as MUp};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Column length \[m\].
pub const LENGTH_M: f64 = 1.0;
/// Column width (square cross-section) \[m\].
pub const WIDTH_M: f64 = 0.1;
/// Porosity \[-\].
pub const POROSITY: f64 = 0.5;
/// Intrinsic permeability \[m²\].
pub const PERMEABILITY_M2: f64 = 1.0;
/// Total Darcy velocity \[m/s\].
pub const TOTAL_VELOCITY_M_PER_S: f64 = 1.0;
/// Marrow viscosity \[Pa s\].
pub const MU_MARROW_PA_S: f64 = 1.0;
/// Courant number on the front speed (0.5: at CFL 1 the implicit scheme needs 3× the Newton
/// iterations with many line-search halvings for μ_C/μ_M = 1000, and the front error is
/// about 25 % larger).
pub const CFL: f64 = 0.5;
/// Front position at the final time \[m\].
pub const FRONT_AT_M: f64 = 0.5;

/// One Buckley–Leverett configuration.
#[derive(Clone)]
pub struct BlSetup {
    /// Name used in error keys and file names.
    pub key: String,
    /// Exact solution.
    pub exact: BuckleyLeverett,
    /// Cement law for the solver.
    pub cement: FluidLaw,
    /// Brooks–Corey λ.
    pub lambda_bc: f64,
}

/// Result of one run.
#[derive(Debug, Clone)]
pub struct BlLevel {
    /// Cells along the column.
    pub n: usize,
    /// Step \[s\].
    pub dt_s: f64,
    /// Unknowns.
    pub dofs: usize,
    /// L1 error against exact box averages \[m\].
    pub s_l1: f64,
    /// |front position error| \[m\], equal-area (mass-balance) front location
    /// ([`equal_area_front`]): the gated quantity.
    pub front_error_m: f64,
    /// |front position error| \[m\] of the s*/2 threshold crossing (reported; dominated by the
    /// numerical smearing of the shock, see the module documentation).
    pub front_threshold_error_m: f64,
    /// Relative cement volume error at t_end.
    pub volume_error: f64,
    /// Largest relative per-step balance defect (both phases).
    pub step_balance: f64,
    /// Largest deviation of a vertex from its x-station mean (1D reduction check).
    pub lateral_spread: f64,
    /// Station x \[m\], numeric and exact pointwise cement saturation.
    pub profile: Vec<(f64, f64, f64)>,
    /// Newton iterations over all steps.
    pub newton_iterations: u64,
    /// Line-search halvings over all steps.
    pub backtracks: u64,
    /// Wall time \[s\].
    pub wall_seconds: f64,
}

/// Newtonian set-up for (λ_bc, μ_C/μ_M).
pub fn newtonian_setup(lambda_bc: f64, ratio: f64) -> Result<BlSetup> {
    let params = BuckleyLeverettParams {
        permeability_m2: PERMEABILITY_M2,
        ..BuckleyLeverettParams::newtonian(
            lambda_bc,
            ratio * MU_MARROW_PA_S,
            MU_MARROW_PA_S,
            POROSITY,
            TOTAL_VELOCITY_M_PER_S,
        )
    };
    Ok(BlSetup {
        key: format!("bc{lambda_bc}_ratio{ratio}"),
        exact: BuckleyLeverett::new(params).map_err(exact_err)?,
        cement: FluidLaw::newtonian(ratio * MU_MARROW_PA_S)?,
        lambda_bc,
    })
}

/// Carreau cement of the rate-dependent case: μ_0 = 10 Pa s, μ_∞ = 0.1 Pa s, λ = 1 s,
/// n = 0.5, capillary bundle C = 6 (Cannella); with v_t = 1 m/s, K = 1 m² the effective
/// shear rates are O(10) s⁻¹, so the cement viscosity drops well below μ_0 behind the front.
pub fn carreau_setup() -> Result<BlSetup> {
    let (mu0, mu_inf, lam, n) = (10.0, 0.1, 1.0, 0.5);
    let params = BuckleyLeverettParams {
        lambda_bc: 2.0,
        cement: Rheology::Carreau {
            law: manufactured::laws::carreau::Carreau {
                mu_0_pa_s: mu0,
                mu_inf_pa_s: mu_inf,
                lambda_s: lam,
                n,
            },
            upscaling: MUp::Cannella,
        },
        marrow: Rheology::Newtonian {
            mu_pa_s: MU_MARROW_PA_S,
        },
        porosity: POROSITY,
        permeability_m2: PERMEABILITY_M2,
        total_velocity_m_per_s: TOTAL_VELOCITY_M_PER_S,
        s_left: 1.0,
        s_right: 0.0,
        samples: 20_000,
    };
    let up: Arc<dyn Upscaling> = Arc::new(CapillaryBundle::cannella());
    Ok(BlSetup {
        key: "carreau_cannella".into(),
        exact: BuckleyLeverett::new(params).map_err(exact_err)?,
        cement: FluidLaw::new(Carreau::new(mu0, mu_inf, lam, n)?, Some(up))?,
        lambda_bc: 2.0,
    })
}

/// Run one level: `n` cells, Courant number [`CFL`] on the front speed.
pub fn run_level(setup: &BlSetup, n: usize) -> Result<BlLevel> {
    run_level_cfl(setup, n, CFL)
}

/// Run one level with Courant number `cfl` on the front speed.
pub fn run_level_cfl(setup: &BlSetup, n: usize, cfl: f64) -> Result<BlLevel> {
    let mesh = column(n, LENGTH_M, WIDTH_M)?;
    let geom = BoxGeometry::new(&mesh)?;
    let q = TOTAL_VELOCITY_M_PER_S * WIDTH_M * WIDTH_M;
    let mu_scale = setup.cement.carreau.mu_0_pa_s.max(MU_MARROW_PA_S);
    let problem = Problem {
        physics: Physics {
            mechanics: Mechanics::Rigid,
            phases: Phases::Two {
                cement: setup.cement.clone(),
                marrow: FluidLaw::newtonian(MU_MARROW_PA_S)?,
                relative_permeability: BrooksCorey::new(setup.lambda_bc)?,
            },
        },
        materials: vec![Material {
            permeability_m2: PERMEABILITY_M2,
            porosity: POROSITY,
            lame: LameParameters::new(1.0, 1.0)?,
        }],
        boundary: vec![
            BoundaryCondition::Injection {
                tag: "x_min".into(),
                rate_m3_per_s: q,
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Pressure,
                value: FieldValue::Constant(0.0),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Saturation,
                value: FieldValue::Constant(1.0),
            },
        ],
        sources: None,
        initial: InitialState::default(),
        // Darcy pressure drop over the column at the larger viscosity.
        pressure_scale_pa: mu_scale * TOTAL_VELOCITY_M_PER_S * LENGTH_M / PERMEABILITY_M2,
    };
    let sigma = setup.exact.front_speed();
    let t_end = FRONT_AT_M / sigma;
    let h = LENGTH_M / n as f64;
    let steps = (t_end / (cfl * h / sigma)).ceil().max(1.0);
    let dt = t_end / steps;
    let mut monitor = BalanceMonitor::default();
    let (mut newton_iterations, mut backtracks) = (0u64, 0u64);
    let ((x, dofs), wall) = timed(|| {
        let mut sys = TpmSystem::new(&mesh, &geom, &problem, AssemblyOptions::default())?;
        let mut x = sys.initial_state();
        run_fixed(&mut sys, &mut x, 0.0, t_end, dt, |s, _, st| {
            monitor.record(s, 2);
            newton_iterations += u64::from(st.newton.iterations);
            backtracks += u64::from(st.newton.backtracks);
            Ok(())
        })?;
        Ok((x, sys.dofs))
    })?;
    let s = vertex_field(&dofs, &x, Field::Saturation).expect("two-phase");
    // Stations: station i has x = i h; mean of its 4 vertices.
    let mut sum = vec![0.0; n + 1];
    let mut cnt = vec![0usize; n + 1];
    let station = |v: usize| ((mesh.vertices[v][0] / h).round() as usize).min(n);
    for v in 0..mesh.vertices.len() {
        sum[station(v)] += 1.0 - s[v];
        cnt[station(v)] += 1;
    }
    let sc: Vec<f64> = sum.iter().zip(&cnt).map(|(a, c)| a / *c as f64).collect();
    let lateral_spread = (0..mesh.vertices.len())
        .map(|v| ((1.0 - s[v]) - sc[station(v)]).abs())
        .fold(0.0f64, f64::max);
    let ex = &setup.exact;
    let mut s_l1 = 0.0;
    let mut profile = Vec::with_capacity(n + 1);
    for (i, &v) in sc.iter().enumerate() {
        let xi = i as f64 * h;
        let a = (xi - 0.5 * h).max(0.0);
        let b = (xi + 0.5 * h).min(LENGTH_M);
        let avg = ex.average_over(a, b, t_end).map_err(exact_err)?;
        s_l1 += (b - a) * (v - avg).abs();
        profile.push((xi, v, ex.saturation(xi, t_end).map_err(exact_err)?));
    }
    // Front: s* from the exact solution (upper state of the leading shock).
    let s_star = ex
        .shock_saturation()
        .ok_or_else(|| Error::numerical("Buckley-Leverett", "leading wave is not a shock"))?;
    let level = 0.5 * s_star;
    let k = (0..=n)
        .rev()
        .find(|&i| sc[i] >= level)
        .ok_or_else(|| Error::numerical("Buckley-Leverett", "no cement in the column at t_end"))?;
    let x_front = if k == n {
        LENGTH_M
    } else {
        let (x0, s0, s1) = (k as f64 * h, sc[k], sc[k + 1]);
        x0 + h * (s0 - level) / (s0 - s1)
    };
    let front_threshold_error_m = (x_front - sigma * t_end).abs();
    let x_front_area = equal_area_front(ex, &sc, h, s_star, t_end)?;
    let front_error_m = (x_front_area - sigma * t_end).abs();
    // Cement volume in the interior boxes (outlet vertices are Dirichlet).
    let mut v_c = 0.0;
    for v in 0..mesh.vertices.len() {
        if station(v) < n {
            v_c += geom.box_volume[v] * POROSITY * (1.0 - s[v]);
        }
    }
    let volume_error = (v_c - q * t_end).abs() / (q * t_end);
    Ok(BlLevel {
        n,
        dt_s: dt,
        dofs: dofs.len(),
        s_l1,
        front_error_m,
        front_threshold_error_m,
        volume_error,
        step_balance: monitor.max_relative_defect,
        lateral_spread,
        profile,
        newton_iterations,
        backtracks,
        wall_seconds: wall,
    })
}

/// Equal-area (mass-balance) position of the numerical front \[m\]: Whitham's equal-area rule
/// (Linear and Nonlinear Waves, 1974, §2.8) applied to the smeared profile. The window
/// `[x_a, L]` starts at the box face x_a = (k + 1/2) h, k = ⌊x_e/(2h)⌋, halfway between the
/// inlet and the exact front x_e = σt (inside the smooth fan, well behind the smeared shock);
/// x_f is where the exact profile S, continued at the shock state s* past x_e and cut off at
/// x_f, holds the cement volume the scheme holds in the window:
///
/// ```text
///   ∫_{x_a}^{x_f} S_ext dx = Σ_{boxes in [x_a, L]} |B_i| s^C_i,   S_ext = S (x < x_e), s* (x ≥ x_e)
/// ```
///
/// (x_f = x_e + (M_num − ∫_{x_a}^{x_e} S)/s* if the scheme holds more than the exact profile
/// up to x_e, else the root in [x_a, x_e] by bisection). `sc` are the station (box) cement
/// saturations at x_i = i h, the last box [L − h/2, L] is a half box.
pub fn equal_area_front(
    ex: &BuckleyLeverett,
    sc: &[f64],
    h: f64,
    s_star: f64,
    t_s: f64,
) -> Result<f64> {
    let n = sc.len() - 1;
    let x_e = ex.front_speed() * t_s;
    let k = ((0.5 * x_e / h).floor() as usize).min(n.saturating_sub(1));
    let x_a = (k as f64 + 0.5) * h;
    let mut m_num = 0.0;
    for (i, &v) in sc.iter().enumerate().skip(k + 1) {
        let len = if i == n { 0.5 * h } else { h };
        m_num += len * v;
    }
    let integral = |b: f64| -> Result<f64> {
        Ok((b - x_a) * ex.average_over(x_a, b, t_s).map_err(exact_err)?)
    };
    let m_e = integral(x_e)?;
    if m_num >= m_e {
        return Ok(x_e + (m_num - m_e) / s_star);
    }
    let (mut lo, mut hi) = (x_a, x_e);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if integral(mid)? < m_num {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Volume-balance gate \[-\] (relative to the injected volume / the step's volume terms).
pub const VOLUME_TOL: f64 = 1e-10;

fn levels(quick: bool) -> Vec<usize> {
    if quick {
        vec![25, 50, 100]
    } else {
        vec![100, 200, 400, 800]
    }
}

fn write_profile(path: &Path, lvl: &BlLevel) -> Result<()> {
    let mut s = String::from("x_m,s_cement_numeric,s_cement_exact\n");
    for (x, a, b) in &lvl.profile {
        s.push_str(&format!("{x:.9e},{a:.9e},{b:.9e}\n"));
    }
    std::fs::create_dir_all(path.parent().unwrap_or(Path::new("."))).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    crate::io::write_atomic(path, s.as_bytes())
}

/// Run `setups` on all levels and assemble the report of case `name`.
fn study(name: &str, setups: &[BlSetup], quick: bool, out_dir: &Path) -> Result<CaseReport> {
    let ns = levels(quick);
    let mut per: Vec<Vec<BlLevel>> = Vec::new();
    for s in setups {
        per.push(
            ns.iter()
                .map(|&n| run_level(s, n))
                .collect::<Result<Vec<_>>>()?,
        );
    }
    let mut levels_out = Vec::new();
    for (li, &n) in ns.iter().enumerate() {
        let mut errors = BTreeMap::new();
        let mut extra = BTreeMap::new();
        let mut wall = 0.0;
        for (s, runs) in setups.iter().zip(&per) {
            let r = &runs[li];
            let k = &s.key;
            errors.insert(format!("{k}.s_l1"), r.s_l1);
            errors.insert(format!("{k}.front_position_error_m"), r.front_error_m);
            errors.insert(
                format!("{k}.front_threshold_error_m"),
                r.front_threshold_error_m,
            );
            errors.insert(format!("{k}.volume_error"), r.volume_error);
            errors.insert(format!("{k}.step_balance"), r.step_balance);
            extra.insert(format!("{k}.dt"), json!(r.dt_s));
            extra.insert(format!("{k}.lateral_spread"), json!(r.lateral_spread));
            extra.insert(format!("{k}.wall_seconds"), json!(r.wall_seconds));
            extra.insert(format!("{k}.newton_iterations"), json!(r.newton_iterations));
            extra.insert(format!("{k}.backtracks"), json!(r.backtracks));
            wall += r.wall_seconds;
        }
        levels_out.push(LevelReport {
            h: LENGTH_M / n as f64,
            dt: per[0][li].dt_s,
            dofs: per[0][li].dofs,
            errors,
            wall_seconds: wall,
            extra,
        });
    }
    let (mut obs, mut req, mut fail) = (BTreeMap::new(), BTreeMap::new(), Vec::new());
    let mut front = BTreeMap::new();
    let mut front_max = 0.0f64;
    let h_fine = LENGTH_M / *ns.last().expect("levels") as f64;
    for (s, runs) in setups.iter().zip(&per) {
        let k = &s.key;
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .map(|r| (LENGTH_M / r.n as f64, r.s_l1))
            .collect();
        // L1 order over the last three levels ≥ 0.7 (docs/verification.md §6.4: 0.75–0.95 measured in 1D).
        gate(
            &format!("{k}.s_l1"),
            &pts[pts.len() - 3..],
            0.7,
            &mut obs,
            &mut req,
            &mut fail,
        );
        let fine = runs.last().expect("levels");
        front.insert(k.clone(), json!(fine.front_error_m));
        front_max = front_max.max(fine.front_error_m);
        if !(fine.front_error_m <= 2.0 * h_fine) {
            fail.push(format!(
                "{k}: front position error {:.3e} m > 2h = {:.3e} m",
                fine.front_error_m,
                2.0 * h_fine
            ));
        }
        for r in runs {
            if !(r.volume_error <= VOLUME_TOL && r.step_balance <= VOLUME_TOL) {
                fail.push(format!(
                    "{k}, n = {}: volume error {:.3e}, per-step balance {:.3e} (> {VOLUME_TOL:e})",
                    r.n, r.volume_error, r.step_balance
                ));
            }
            // 1D reduction: the four vertices of a station agree to round-off.
            if !(r.lateral_spread <= 1e-8) {
                fail.push(format!(
                    "{k}, n = {}: lateral spread {:.3e} (column is not 1D)",
                    r.n, r.lateral_spread
                ));
            }
        }
        write_profile(
            &out_dir.join(format!("{name}-{k}-profile.csv")),
            runs.last().expect("levels"),
        )?;
    }
    write_profile(
        &out_dir.join(format!("{name}-profile.csv")),
        per[0].last().expect("levels"),
    )?;
    let mut extra = BTreeMap::new();
    extra.insert("front_position_error_m".to_string(), json!(front_max));
    extra.insert(
        "front_position_error_m_by_subcase".to_string(),
        json!(front),
    );
    extra.insert(
        "front_position_tolerance_m".to_string(),
        json!(2.0 * h_fine),
    );
    extra.insert("cfl".to_string(), json!(CFL));
    extra.insert(
        "front_position_definition".to_string(),
        json!("equal-area (mass-balance) location of the exact shock against the numerical cement volume in [x_a, L], x_a = box face nearest sigma t / 2 (Whitham's equal-area rule); the s*/2 threshold crossing is reported as front_threshold_error_m"),
    );
    let mut exact_info = BTreeMap::new();
    for s in setups {
        exact_info.insert(
            s.key.clone(),
            json!({
                "front_speed_m_per_s": s.exact.front_speed(),
                "shock_saturation": s.exact.shock_saturation(),
                "sigma_phi_over_vt": s.exact.front_speed() * POROSITY / TOTAL_VELOCITY_M_PER_S,
            }),
        );
    }
    extra.insert("exact".to_string(), json!(exact_info));
    Ok(CaseReport {
        case: name.into(),
        pass: fail.is_empty(),
        levels: levels_out,
        observed_order: obs,
        required_order: req,
        extra,
        failures: fail,
    })
}

/// `buckley-leverett`: the four Newtonian sub-cases (λ_bc, μ_C/μ_M) ∈ {(2, 1), (2, 0.1),
/// (2, 1000), (0.5, 10)} in one report; `DIR/buckley-leverett-profile.csv` is the (2, 1)
/// profile, `DIR/buckley-leverett-<sub-case>-profile.csv` each sub-case's.
pub fn newtonian(quick: bool, out_dir: &Path) -> Result<CaseReport> {
    let setups = [(2.0, 1.0), (2.0, 0.1), (2.0, 1000.0), (0.5, 10.0)]
        .iter()
        .map(|&(l, r)| newtonian_setup(l, r))
        .collect::<Result<Vec<_>>>()?;
    study("buckley-leverett", &setups, quick, out_dir)
}

/// `buckley-leverett-carreau`: Carreau cement (Cannella) against the rate-dependent exact
/// solution.
pub fn carreau(quick: bool, out_dir: &Path) -> Result<CaseReport> {
    study(
        "buckley-leverett-carreau",
        &[carreau_setup()?],
        quick,
        out_dir,
    )
}
