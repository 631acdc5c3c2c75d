//! Adaptive implicit Euler: each step is one monolithic Newton solve; the step grows after
//! easy steps, shrinks and is retried after a failed one, with a bounded number of retries and
//! a clear error below the minimum step.

use crate::error::{Error, Result};
use crate::solver::newton::{Newton, NewtonInfo, NonlinearSystem};

/// A system that implicit Euler advances: the nonlinear system of one step, given the state
/// at its start, the time at its end and its length, and the Dirichlet values at a time.
pub trait SteppedSystem: NonlinearSystem {
    /// Set the step: state `x_old` at its start, time `t_s` at its end, length `dt_s`.
    fn set_step(&mut self, x_old: &[f64], t_s: f64, dt_s: f64);
    /// Overwrite the constrained unknowns of `x` with their Dirichlet values at `t_s`.
    fn impose_dirichlet_at(&self, x: &mut [f64], t_s: f64);
    /// Whether the system has a transport sweep ([`Self::transport_guess`]).
    fn has_transport_sweep(&self) -> bool {
        false
    }
    /// Overwrite the saturations of Newton's first guess `x` of the step set last with those
    /// of a transport sweep ([`crate::assembly::transport_sweep`]). Systems without one
    /// refuse it.
    fn transport_guess(&mut self, _x: &mut [f64]) -> Result<()> {
        Err(no_transport_sweep())
    }
}

/// The error of a transport sweep asked of a system without one.
fn no_transport_sweep() -> Error {
    Error::numerical(
        "time stepping",
        "the transport sweep (TimeStepParams::transport_sweep) is implemented for the 1D column system only",
    )
}

/// Step-size control parameters \[s\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeStepParams {
    /// First step \[s\].
    pub dt_initial_s: f64,
    /// Smallest step before giving up \[s\].
    pub dt_min_s: f64,
    /// Largest step \[s\].
    pub dt_max_s: f64,
    /// Growth factor after an easy step (Newton iterations ≤ `easy_iterations`).
    pub growth: f64,
    /// Shrink factor after a failed step.
    pub shrink: f64,
    /// Newton iterations at or below which a step counts as easy. Default 10: with the
    /// residual, update and per-step balance tests a step at the largest dt of the foam
    /// benchmark takes 7–10 iterations without any failure, and a threshold of 6 held dt
    /// below its maximum (rigid run 84 steps, 712 iterations; 60 steps, 520 iterations at 10;
    /// 12 gave more rejected steps).
    pub easy_iterations: u32,
    /// Consecutive failed attempts of one step before giving up.
    pub max_retries: u32,
    /// Newton's first guess of a step: `None` (default, the state at the start of the step) or
    /// [`Predictor::Linear`]. Not a scenario key: a run integrates checkpoint segment by
    /// segment, and the linear predictor starts each integration without history, so a
    /// segment boundary would change Newton's first guess and, through `easy_iterations`,
    /// the step sequence of an unsegmented run (which the run's step tracker rules out).
    #[serde(skip)]
    pub predictor: Predictor,
    /// After the predictor, replace the guess's saturations by those of a transport sweep
    /// ([`SteppedSystem::transport_guess`]); a sweep that fails (a rheology closure error,
    /// say) leaves the predictor's guess to Newton and is counted
    /// ([`TimeInfo::transport_sweep_failures`]). Not a scenario key: the 1D column system
    /// alone has one, and [`integrate`] refuses it for a system without. Default false.
    #[serde(skip)]
    pub transport_sweep: bool,
}

/// Newton's first guess of a time step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Predictor {
    /// The state at the start of the step. The default: on the foam benchmark the linear
    /// predictor was measured and not adopted (coupled run: 149 rejected steps instead of 2,
    /// 1381 instead of 475 Newton iterations; a variant that retried a failed predicted step
    /// from the start state: 18 rejected steps, 498 iterations); earlier, with plain
    /// extrapolation, 9 (pressure only) and 35 (pressure and saturation) rejected steps
    /// instead of 2.
    #[default]
    None,
    /// Linear extrapolation of the last two accepted states, x + ρ (x − x_prev) with ρ =
    /// h/h_prev, at most `growth` (a step cut short before a stop does not stretch the next
    /// guess by up to 20×). It is taken as a Newton update would be
    /// ([`NonlinearSystem::trial_point`]: saturations strictly inside (0, 1) stay inside),
    /// though without the step limit; then the Dirichlet values of the new time are imposed.
    /// A retried step extrapolates again over its shorter h. The first step of an
    /// integration starts from the state. Used by the Buckley–Leverett column runs, where it
    /// saves a quarter of the Newton iterations at 400 cells (1532 instead of 2012): away from
    /// the front the profile moves smoothly.
    Linear,
}

impl Default for TimeStepParams {
    fn default() -> Self {
        TimeStepParams {
            dt_initial_s: 0.01,
            dt_min_s: 1e-9,
            dt_max_s: 0.1,
            growth: 1.5,
            shrink: 0.5,
            easy_iterations: 10,
            max_retries: 12,
            predictor: Predictor::None,
            transport_sweep: false,
        }
    }
}

impl TimeStepParams {
    /// Check the parameters; errors name the scenario key.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("time.{name}"),
                    v,
                    "a finite time > 0 s",
                ))
            }
        };
        pos("dt_initial_s", self.dt_initial_s)?;
        pos("dt_min_s", self.dt_min_s)?;
        pos("dt_max_s", self.dt_max_s)?;
        if self.dt_min_s > self.dt_max_s {
            return Err(Error::invalid(
                "time.dt_min_s",
                self.dt_min_s,
                "a value <= time.dt_max_s",
            ));
        }
        if !(self.growth >= 1.0 && self.growth.is_finite()) {
            return Err(Error::invalid("time.growth", self.growth, "a factor >= 1"));
        }
        if !(self.shrink > 0.0 && self.shrink < 1.0) {
            return Err(Error::invalid(
                "time.shrink",
                self.shrink,
                "a factor in (0, 1)",
            ));
        }
        Ok(())
    }
}

/// One accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Index of the accepted step (1-based).
    pub step: usize,
    /// Time at the end of the step \[s\].
    pub time_s: f64,
    /// Step length \[s\].
    pub dt_s: f64,
    /// Newton's report.
    pub newton: NewtonInfo,
    /// Failed attempts before this step was accepted.
    pub retries: u32,
}

/// Totals of a time integration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TimeInfo {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected (retried) attempts.
    pub rejected_steps: usize,
    /// Newton iterations over all attempts, accepted or not.
    pub newton_iterations: u64,
    /// Step attempts whose transport sweep failed, so that Newton started from the
    /// predictor's guess ([`TimeStepParams::transport_sweep`]).
    pub transport_sweep_failures: usize,
}

/// Integrate from `t_start` to `t_end`, calling `on_step` after every accepted step with the
/// system (holding the step's rates) and the new state. `stops` are times the integration must
/// hit exactly (output times); `t_end` is always hit.
#[allow(clippy::too_many_arguments)]
pub fn integrate<S: SteppedSystem>(
    system: &mut S,
    newton: &mut Newton,
    x: &mut Vec<f64>,
    t_start: f64,
    t_end: f64,
    params: &TimeStepParams,
    stops: &[f64],
    mut on_step: impl FnMut(&S, &[f64], &StepInfo) -> Result<()>,
) -> Result<TimeInfo> {
    params.validate()?;
    let mut info = TimeInfo::default();
    let mut t = t_start;
    let mut dt = params.dt_initial_s.min(params.dt_max_s);
    let mut trial = x.clone();
    if params.transport_sweep && !system.has_transport_sweep() {
        return Err(no_transport_sweep());
    }
    // The transport sweep's guess, computed aside so that a failed sweep leaves `trial`.
    let mut swept = if params.transport_sweep {
        x.clone()
    } else {
        Vec::new()
    };
    // The last accepted state before `x` and its step (linear predictor only).
    let mut previous: Option<(Vec<f64>, f64)> = None;
    let mut slope = match params.predictor {
        Predictor::None => Vec::new(),
        Predictor::Linear => vec![0.0; x.len()],
    };
    let eps = 1e-12 * (t_end - t_start).abs().max(f64::MIN_POSITIVE);
    while t < t_end - eps {
        let next_stop = stops
            .iter()
            .copied()
            .filter(|&s| s > t + eps)
            .fold(t_end, f64::min);
        let mut retries = 0;
        loop {
            let mut h = dt.min(next_stop - t);
            // Avoid a sliver step right before a stop.
            if next_stop - (t + h) < 0.05 * h {
                h = next_stop - t;
            }
            system.set_step(x, t + h, h);
            match &previous {
                Some((x_previous, h_previous)) => {
                    for ((d, a), b) in slope.iter_mut().zip(x.iter()).zip(x_previous) {
                        *d = a - b;
                    }
                    system.trial_point(x, &slope, (h / h_previous).min(params.growth), &mut trial);
                }
                None => trial.copy_from_slice(x),
            }
            system.impose_dirichlet_at(&mut trial, t + h);
            if params.transport_sweep {
                swept.copy_from_slice(&trial);
                match system.transport_guess(&mut swept) {
                    Ok(()) => std::mem::swap(&mut trial, &mut swept),
                    Err(_) => info.transport_sweep_failures += 1,
                }
            }
            match newton.solve(system, &mut trial) {
                Ok(ni) => {
                    info.newton_iterations += u64::from(ni.iterations);
                    info.steps += 1;
                    t = if (next_stop - (t + h)).abs() <= eps {
                        next_stop
                    } else {
                        t + h
                    };
                    std::mem::swap(x, &mut trial);
                    if params.predictor == Predictor::Linear {
                        // `trial` holds the state at the start of the step now.
                        match &mut previous {
                            Some((x_previous, h_previous)) => {
                                x_previous.copy_from_slice(&trial);
                                *h_previous = h;
                            }
                            None => previous = Some((trial.clone(), h)),
                        }
                    }
                    let step = StepInfo {
                        step: info.steps,
                        time_s: t,
                        dt_s: h,
                        newton: ni,
                        retries,
                    };
                    on_step(system, x, &step)?;
                    if ni.iterations <= params.easy_iterations && h >= 0.999 * dt {
                        dt = (dt * params.growth).min(params.dt_max_s);
                    }
                    break;
                }
                Err(e) => {
                    if let crate::solver::newton::NewtonError::NoConvergence {
                        iterations, ..
                    } = &e
                    {
                        info.newton_iterations += u64::from(*iterations);
                    }
                    info.rejected_steps += 1;
                    retries += 1;
                    dt = h * params.shrink;
                    if retries > params.max_retries || dt < params.dt_min_s {
                        return Err(Error::numerical(
                            "time stepping",
                            format!(
                                "step {} from t = {t:.6e} s could not be completed: {} retries, dt = {dt:.3e} s (minimum {:.3e} s); last Newton failure: {e}",
                                info.steps + 1,
                                retries,
                                params.dt_min_s
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::csc_matrix::CscMatrix;
    use crate::solver::newton::NewtonParams;

    /// Implicit Euler for x' = −x: r = (x − x_old)/Δt + x, with a transport sweep that fails
    /// (`sweep: Some(false)`), one that succeeds and leaves the guess (`Some(true)`), or none.
    struct Decay {
        x_old: f64,
        dt: f64,
        sweep: Option<bool>,
    }

    impl NonlinearSystem for Decay {
        fn len(&self) -> usize {
            1
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            r: &mut [f64],
            jacobian: Option<&mut CscMatrix>,
        ) -> Result<()> {
            r[0] = (x[0] - self.x_old) / self.dt + x[0];
            if let Some(j) = jacobian {
                j.values[0] = 1.0 / self.dt + 1.0;
            }
            Ok(())
        }
        fn jacobian_pattern(&self) -> CscMatrix {
            CscMatrix::from_dense(1, &[1.0])
        }
        fn variable_scale(&self) -> Vec<f64> {
            vec![1.0]
        }
    }

    impl SteppedSystem for Decay {
        fn set_step(&mut self, x_old: &[f64], _t_s: f64, dt_s: f64) {
            self.x_old = x_old[0];
            self.dt = dt_s;
        }
        fn impose_dirichlet_at(&self, _x: &mut [f64], _t_s: f64) {}
        fn has_transport_sweep(&self) -> bool {
            self.sweep.is_some()
        }
        fn transport_guess(&mut self, x: &mut [f64]) -> Result<()> {
            x[0] = f64::NAN; // a failing sweep may have written into its guess
            match self.sweep {
                Some(true) => {
                    x[0] = self.x_old;
                    Ok(())
                }
                _ => Err(Error::numerical("test sweep", "fails")),
            }
        }
    }

    fn run(sweep: Option<bool>, transport_sweep: bool) -> Result<(Vec<f64>, TimeInfo)> {
        let mut sys = Decay {
            x_old: 1.0,
            dt: 0.1,
            sweep,
        };
        let mut newton = Newton::new(&sys, NewtonParams::default());
        let mut x = vec![1.0];
        let params = TimeStepParams {
            dt_initial_s: 0.1,
            dt_max_s: 0.1,
            transport_sweep,
            ..TimeStepParams::default()
        };
        let info = integrate(
            &mut sys,
            &mut newton,
            &mut x,
            0.0,
            1.0,
            &params,
            &[],
            |_, _, _| Ok(()),
        )?;
        Ok((x, info))
    }

    /// A system without a sweep refuses `transport_sweep`; a failing sweep leaves Newton the
    /// predictor's guess (the run is the one without a sweep, each failure counted: ten steps
    /// of 0.1 s, x = 1/1.1^10 exactly as implicit Euler gives); a succeeding one is used.
    #[test]
    fn transport_sweep_refused_without_one_and_failures_fall_back() {
        let e = run(None, true).unwrap_err().to_string();
        assert!(e.contains("transport sweep"), "{e}");
        let (plain, plain_info) = run(None, false).unwrap();
        let (failed, failed_info) = run(Some(false), true).unwrap();
        assert_eq!(failed, plain);
        assert_eq!(failed_info.transport_sweep_failures, 10);
        assert_eq!(plain_info.transport_sweep_failures, 0);
        assert!((plain[0] - 1.1f64.powi(-10)).abs() <= 1e-12);
        let (swept, swept_info) = run(Some(true), true).unwrap();
        assert_eq!(swept_info.transport_sweep_failures, 0);
        assert!((swept[0] - plain[0]).abs() <= 1e-12);
    }
}
