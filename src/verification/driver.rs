//! Driving the real solver for a verification case: fixed-step implicit Euler, steady solves,
//! cached manufactured sources and the per-step volume balance.

use crate::assembly::tpm_system::TpmSystem;
use crate::error::{Error, Result};
use crate::problem::VolumeSources;
use crate::solver::newton::{Newton, NewtonParams};
use crate::time::adaptive_euler::{integrate, StepInfo, TimeStepParams};
use std::collections::HashMap;
use std::sync::Mutex;

/// Newton parameters of the verification runs: the solver defaults with a residual tolerance
/// of 1e-12 (scaled ∞-norm) so that the per-step volume balance, which closes to the sum of
/// the interior residuals, is tested at the 1e-10 level the gates ask for; update tolerance
/// as the solver default (1e-8).
pub fn newton_params() -> NewtonParams {
    NewtonParams {
        residual_tol: 1e-12,
        max_iterations: 30,
        ..NewtonParams::default()
    }
}

/// Fixed steps of `dt_s`: `dt_initial_s = dt_max_s = dt_min_s = dt_s`, growth 1, so a Newton
/// failure is an error instead of a silently shortened step.
pub fn fixed_steps(dt_s: f64) -> TimeStepParams {
    TimeStepParams {
        dt_initial_s: dt_s,
        dt_min_s: dt_s,
        dt_max_s: dt_s,
        growth: 1.0,
        ..TimeStepParams::default()
    }
}

/// Largest per-step volume-balance defect of one phase relative to the step's volume scale:
/// `|storage + deformation + outflow − injection − source| / (|storage| + |deformation| +
/// |outflow| + |injection| + |source|)` from the phase rates of the converged state
/// ([`crate::assembly::tpm_system::PhaseRates`]; the common factor Δt cancels, so a steady
/// solve is checked the same way). `source` is the volume source of the manufactured cases
/// integrated over the interior boxes.
#[derive(Debug, Clone, Copy, Default)]
pub struct BalanceMonitor {
    /// Largest relative defect over all steps and phases \[-\].
    pub max_relative_defect: f64,
    /// Largest absolute defect over all steps and phases \[m³\] (Δt × rate; rate \[m³/s\] for a
    /// steady solve).
    pub max_absolute_defect_m3: f64,
    /// Number of (step, phase) balances recorded with a non-zero scale.
    pub checked: usize,
}

impl BalanceMonitor {
    /// Record the balance of the step just accepted by `sys` (phase rates at the converged
    /// state; `phases` = 1 for single-phase, 2 for two-phase).
    pub fn record(&mut self, sys: &TpmSystem<'_>, phases: usize) {
        let dt = if sys.dt_s.is_finite() { sys.dt_s } else { 1.0 };
        for r in &sys.rates[..phases] {
            self.max_absolute_defect_m3 = self.max_absolute_defect_m3.max((dt * r.defect()).abs());
            self.max_relative_defect = self.max_relative_defect.max(r.relative_defect());
            if r.volume_scale() > 0.0 {
                self.checked += 1;
            }
        }
    }
}

/// Gate of the per-step volume balance in every case, relative to the step's volume terms:
/// above the round-off floor of the benchmark's balances (3e-11 to 7e-11 per step), far
/// below any discretisation error \[-\].
pub const BALANCE_TOL: f64 = 1e-10;

/// Append a failure to `failures` unless `monitor` holds the per-step balance gate.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // written `!(b <= tol)` so that NaN fails
pub fn check_balance(label: &str, monitor: &BalanceMonitor, failures: &mut Vec<String>) {
    let b = monitor.max_relative_defect;
    if !(b <= BALANCE_TOL) {
        failures.push(format!(
            "{label}: per-step volume balance {b:.3e} > {BALANCE_TOL:e}"
        ));
    }
}

/// Integrate with fixed steps `dt_s` from `t0` to `t_end` and check that exactly the expected
/// number of steps was taken (no retry, no shortened step). `on_step` sees every accepted step.
pub fn run_fixed(
    sys: &mut TpmSystem<'_>,
    x: &mut Vec<f64>,
    t0: f64,
    t_end: f64,
    dt_s: f64,
    mut on_step: impl FnMut(&TpmSystem<'_>, &[f64], &StepInfo) -> Result<()>,
) -> Result<usize> {
    let mut newton = Newton::new(sys, newton_params());
    let expected = ((t_end - t0) / dt_s).round() as usize;
    if ((t_end - t0) - expected as f64 * dt_s).abs() > 1e-9 * (t_end - t0) {
        return Err(Error::invalid(
            "dt_s",
            dt_s,
            format!("a step dividing the interval [{t0}, {t_end}] s"),
        ));
    }
    let info = integrate(
        sys,
        &mut newton,
        x,
        t0,
        t_end,
        &fixed_steps(dt_s),
        &[],
        |s, x, st| on_step(s, x, st),
    )?;
    if info.steps != expected || info.rejected_steps != 0 {
        return Err(Error::numerical(
            "verification run",
            format!(
                "expected {expected} fixed steps, took {} ({} rejected)",
                info.steps, info.rejected_steps
            ),
        ));
    }
    Ok(info.steps)
}

/// Steady solve (`dt = ∞`: no storage or deformation-rate terms) at time `t_s`.
pub fn solve_steady(sys: &mut TpmSystem<'_>, x: &mut [f64], t_s: f64) -> Result<()> {
    let mut newton = Newton::new(sys, newton_params());
    sys.dt_s = f64::INFINITY;
    sys.time_s = t_s;
    sys.x_old.copy_from_slice(x);
    sys.impose_dirichlet(x, t_s);
    newton.solve(sys, x)?;
    Ok(())
}

/// Source values at one point: momentum \[N/m³\], first-fluid and second-fluid balance \[1/s\].
pub type SourceValues = ([f64; 3], f64, f64);

/// Manufactured sources wrapped for the solver, memoised per time level: the assembly asks for
/// the same points at every Newton iteration, and the two-phase sources (automatic
/// differentiation through the implicit flux closure) are expensive. A source that cannot be
/// evaluated returns NaN, which the Newton solver reports as a non-finite residual.
pub struct CachedSources<F> {
    eval: F,
    cache: Mutex<(u64, HashMap<[u64; 3], SourceValues>)>,
}

impl<F: Fn([f64; 3], f64) -> Result<SourceValues> + Send + Sync> CachedSources<F> {
    /// Wrap `eval(x, t)`.
    pub fn new(eval: F) -> Self {
        CachedSources {
            eval,
            cache: Mutex::new((f64::NAN.to_bits(), HashMap::new())),
        }
    }

    fn get(&self, x: [f64; 3], t: f64) -> SourceValues {
        let key = [x[0].to_bits(), x[1].to_bits(), x[2].to_bits()];
        let nan = ([f64::NAN; 3], f64::NAN, f64::NAN);
        let Ok(mut guard) = self.cache.lock() else {
            return nan;
        };
        let (time, map) = &mut *guard;
        if *time != t.to_bits() {
            map.clear();
            *time = t.to_bits();
        }
        *map.entry(key)
            .or_insert_with(|| (self.eval)(x, t).unwrap_or(nan))
    }
}

impl<F: Fn([f64; 3], f64) -> Result<SourceValues> + Send + Sync> VolumeSources
    for CachedSources<F>
{
    fn momentum(&self, x: [f64; 3], t: f64) -> [f64; 3] {
        self.get(x, t).0
    }
    fn first_fluid(&self, x: [f64; 3], t: f64) -> f64 {
        self.get(x, t).1
    }
    fn second_fluid(&self, x: [f64; 3], t: f64) -> f64 {
        self.get(x, t).2
    }
}

/// Wall-clock seconds of `f`.
pub fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64)> {
    let t0 = std::time::Instant::now();
    let v = f()?;
    Ok((v, t0.elapsed().as_secs_f64()))
}

/// Convert an error of the manufactured crate.
pub fn exact_err(e: manufactured::Error) -> Error {
    Error::numerical("exact solution", e.to_string())
}
