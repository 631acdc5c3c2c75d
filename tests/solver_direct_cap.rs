//! The direct fallbacks of the preconditioned linear strategies stay within
//! `newton.direct_max_unknowns` (`NewtonParams::direct_max_unknowns`): above it a failed
//! CPR-GMRES is retried with a longer budget on the same preconditioner instead of the exact
//! pressure stage, and a solve that still fails is a clear Newton error, never a sparse LU
//! that outgrows the machine (a rigid level-2 cylinder run was killed by the out-of-memory
//! killer at 24 GB that way).
//!
//! The system: the default scenario with a rigid skeleton (cylinder level 0, 5890 unknowns),
//! its first implicit Euler step from rest (dt = 0.01 s, as the scenario starts). A GMRES
//! budget of 3 iterations (`refactor_krylov_iterations = 1`) makes the normal attempt fail,
//! so the fallback path runs.

use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::solver::newton::{Newton, NewtonError, NewtonInfo, NewtonParams, NonlinearSystem};

mod common;

/// Solve the first step with `params`: the state, what Newton did and the variable scales,
/// or the Newton error.
fn first_step(params: NewtonParams) -> Result<(Vec<f64>, NewtonInfo, Vec<f64>), NewtonError> {
    first_step_of(&["mechanics=rigid"], params)
}

/// [`first_step`] of the benchmark with `overrides`.
fn first_step_of(
    overrides: &[&str],
    params: NewtonParams,
) -> Result<(Vec<f64>, NewtonInfo, Vec<f64>), NewtonError> {
    let (x, mut infos, scale) = first_steps_of(overrides, params, 1)?;
    Ok((x, infos.remove(0), scale))
}

/// The last solution, every solve's counts and the variable scale.
type Steps = (Vec<f64>, Vec<NewtonInfo>, Vec<f64>);

/// [`first_step_of`] solved `solves` times by one Newton solver (each from the initial
/// state): the last solution, every solve's counts and the variable scale.
fn first_steps_of(
    overrides: &[&str],
    params: NewtonParams,
    solves: usize,
) -> Result<Steps, NewtonError> {
    let b = common::built_benchmark(overrides);
    let mut sys =
        TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
    let dt = 1e-2;
    sys.x_old = sys.initial_state();
    sys.dt_s = dt;
    sys.time_s = dt;
    let mut newton = Newton::new(&sys, params);
    let (mut x, mut infos) = (Vec::new(), Vec::new());
    for _ in 0..solves {
        x = sys.initial_state();
        sys.impose_dirichlet(&mut x, dt);
        infos.push(newton.solve(&mut sys, &mut x)?);
    }
    Ok((x, infos, sys.variable_scale()))
}

#[test]
fn above_the_cap_a_failed_gmres_is_retried_instead_of_factorized() {
    let reference = NewtonParams::default();
    let (x_ref, _, scale) = first_step(reference).unwrap();
    // A 3-iteration budget fails. Within the cap (the default, 50 000 against 2945 pressure
    // unknowns) CPR switches to its exact pressure stage and needs no longer GMRES; with no
    // direct fallback allowed only the longer GMRES can have produced the directions (a
    // monolithic LU would be an error here).
    let short = NewtonParams {
        refactor_krylov_iterations: 1,
        ..reference
    };
    let (_, within, _) = first_step(short).unwrap();
    // The failures happened (a second CPR set-up, with the exact stage, in some iterations),
    // and no longer GMRES was needed.
    assert!(
        within.factorizations > within.iterations,
        "within the cap: {within:?}"
    );
    assert_eq!(
        within.extended_krylov_solves, 0,
        "within the cap: {within:?}"
    );
    assert!(
        within.flow_lu_factorizations > 0,
        "within the cap the exact pressure stage factorizes: {within:?}"
    );
    let (x, info, _) = first_step(NewtonParams {
        direct_max_unknowns: 0,
        ..short
    })
    .unwrap();
    assert!(info.extended_krylov_solves > 0, "above the cap: {info:?}");
    assert_eq!(info.flow_lu_factorizations, 0, "above the cap: {info:?}");
    // Both states solve the same step to the same Newton tolerances (scaled residual 1e-10,
    // update 1e-8 of the variable scales): they agree to the update tolerance, with a factor
    // 100 for the conditioning between the last update and the error of the state.
    // Unknowns per vertex: pressure, then saturation.
    let mut worst = [0.0f64; 2];
    for (i, ((a, b), s)) in x.iter().zip(&x_ref).zip(&scale).enumerate() {
        worst[i % 2] = worst[i % 2].max((a - b).abs() / s);
    }
    assert!(
        worst[0] < 1e-6 && worst[1] < 1e-6,
        "pressure / saturation differ by {worst:?} (scaled)"
    );
}

#[test]
fn a_solve_that_still_fails_is_a_newton_error_naming_the_key() {
    // A relative GMRES tolerance no solve can reach: the longer budget fails as well.
    let err = first_step(NewtonParams {
        refactor_krylov_iterations: 1,
        krylov_rel_tol: 1e-300,
        flow_krylov_forcing_max: 0.0,
        direct_max_unknowns: 0,
        ..NewtonParams::default()
    })
    .unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("newton.direct_max_unknowns = 0") && message.contains("5890 unknowns"),
        "{message}"
    );
}

/// One fluid: GMRES already runs at the longer budget, so a failed solve takes the exact stage
/// (the LU of the whole flow system, 2945 unknowns) and then the monolithic LU within the cap
/// (never a retry), and is a Newton error naming the key above it. The exact stage stays for
/// the rest of that Newton solve only: two solves of the step with one solver set up ILU(0)
/// once each (without the reset at the start of a solve, only the first would). The
/// unreachable tolerance makes every GMRES fail.
#[test]
fn one_fluid_falls_back_to_its_lu_only_within_the_cap() {
    let single = ["mechanics=rigid", "phases=single-phase"];
    let failing = NewtonParams {
        krylov_rel_tol: 1e-300,
        flow_krylov_forcing_max: 0.0,
        ..NewtonParams::default()
    };
    // Two solves by one Newton solver: the LU of the first must not carry over.
    let (_, infos, _) = first_steps_of(&single, failing, 2).unwrap();
    for info in &infos {
        assert!(info.iterations >= 2, "{info:?}");
        assert!(info.flow_lu_factorizations > 0, "within the cap: {info:?}");
        assert_eq!(info.extended_krylov_solves, 0, "within the cap: {info:?}");
        // Set-ups that are not LUs: the ILU(0) of the solve's first iteration alone.
        assert_eq!(
            info.factorizations - info.flow_lu_factorizations,
            1,
            "one ILU(0) set-up per Newton solve: {info:?}"
        );
    }
    // The default tolerance needs no LU at all.
    let (_, plain, _) = first_step_of(&single, NewtonParams::default()).unwrap();
    assert_eq!(plain.flow_lu_factorizations, 0, "default: {plain:?}");
    let err = first_step_of(
        &single,
        NewtonParams {
            direct_max_unknowns: 0,
            ..failing
        },
    )
    .unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("newton.direct_max_unknowns = 0") && message.contains("2945 unknowns"),
        "{message}"
    );
}
