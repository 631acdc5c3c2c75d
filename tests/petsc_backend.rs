//! The PETSc backend (cargo feature `petsc`) against the native solvers:
//!
//! - on the lab benchmark's Jacobians (level-0 cylinder, rigid and coupled, two-phase, at a
//!   state with a cement cloud at the tip), Newton's scaled system solved by PETSc's KSP agrees
//!   with the sparse LU (faer) to 1e-8 relative in the 2-norm: the KSP is asked for a relative
//!   residual of 1e-10 (the backend accepts up to ten times that in the true residual), and
//!   the bound leaves a factor 10 to 100 for the conditioning of the scaled systems (their
//!   differences are 2e-10 to 5e-10);
//! - option values PETSc rejects and options it does not use are input errors naming
//!   `linear.petsc_options`;
//! - a preconditioner that fails is caught (also when PETSc reports convergence) and falls back
//!   to the LU, as every preconditioned strategy does.
//!
//! Run through `tests/petsc.rs`, which installs PETSc where it is missing and runs this file
//! with the feature.
#![cfg(feature = "petsc")]

use vertebrox::assembly::sample_state::benchmark_state;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::scenario::{build::build, load::load};
use vertebrox::solver::linear::petsc::PetscKsp;
use vertebrox::solver::linear::{
    DirectLu, Jacobian, LinearSolveInfo, LinearSolver, LinearSolverChoice, LinearSolverParams,
    Scaling, SolveRequest,
};
use vertebrox::solver::newton::NonlinearSystem;

fn params() -> LinearSolverParams {
    LinearSolverParams {
        choice: LinearSolverChoice::Direct,
        refactor_krylov_iterations: 8,
        krylov_rel_tol: 1e-10,
        krylov_forcing_max: 0.0,
        flow_krylov_forcing_max: 0.0,
        direct_max_unknowns: 0,
    }
}

/// Newton's scaled system of the benchmark at its sample state: (pattern with values, row
/// scale, variable scale, right-hand side −D_r r).
fn benchmark_system(overrides: &[&str]) -> BenchmarkSystem {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let sc = load("foam-benchmark", &overrides).unwrap().scenario;
    let b = build(&sc, None).unwrap();
    let mut sys =
        TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
    let x = benchmark_state(&sys);
    sys.x_old = sys.initial_state();
    sys.dt_s = 0.01;
    let mut r = vec![0.0; sys.len()];
    let mut jac = sys.jacobian_pattern();
    sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap();
    let var = sys.variable_scale();
    // Newton's row scale: D_r,i = 1 / Σ_j |J_ij| D_x,j.
    let mut sum = vec![0.0; jac.n];
    for (j, w) in var.iter().enumerate() {
        for k in jac.col_ptr[j]..jac.col_ptr[j + 1] {
            sum[jac.row_idx[k]] += jac.values[k].abs() * w;
        }
    }
    let row: Vec<f64> = sum
        .iter()
        .map(|&s| if s > 0.0 { 1.0 / s } else { 1.0 })
        .collect();
    let rhs: Vec<f64> = r.iter().zip(&row).map(|(ri, d)| -ri * d).collect();
    (jac, row, var, rhs)
}

/// Newton's scaled system of the benchmark: CSC Jacobian, row scale, variable scale, rhs.
type BenchmarkSystem = (
    vertebrox::solver::csc_matrix::CscMatrix,
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
);

/// One solve of `system` by `solver`: the solution, or the solver's error.
fn try_solve(
    solver: &mut dyn LinearSolver,
    system: &BenchmarkSystem,
) -> vertebrox::error::Result<(Vec<f64>, LinearSolveInfo)> {
    let (m, row, var, rhs) = system;
    let mut jac = Jacobian::new(m.clone());
    let mut dy = vec![0.0; rhs.len()];
    let mut info = LinearSolveInfo::default();
    let request = SolveRequest {
        scaling: Scaling { row, var },
        rhs,
        forcing: 0.0,
        flow_block: None,
    };
    solver.solve(&mut jac, request, &mut dy, &mut info)?;
    Ok((dy, info))
}

fn solve(solver: &mut dyn LinearSolver, system: &BenchmarkSystem) -> (Vec<f64>, LinearSolveInfo) {
    try_solve(solver, system).unwrap()
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let n: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    d / n
}

#[test]
fn petsc_agrees_with_the_sparse_lu_on_benchmark_jacobians() {
    for (label, overrides, options) in [
        ("rigid", vec!["mechanics=rigid"], ""),
        (
            "rigid, GMRES + ILU(1)",
            vec!["mechanics=rigid"],
            "-ksp_type gmres -ksp_gmres_restart 100 -pc_type ilu -pc_factor_levels 1",
        ),
        (
            "coupled, PETSc's LU",
            vec![],
            "-ksp_type preonly -pc_type lu",
        ),
    ] {
        let system = benchmark_system(&overrides);
        let (reference, _) = solve(&mut DirectLu::default(), &system);
        let mut petsc = PetscKsp::new(params(), options, &system.0, None).unwrap();
        let (dy, info) = solve(&mut petsc, &system);
        let d = rel_diff(&dy, &reference);
        eprintln!(
            "{label}: {} unknowns, {} KSP iterations, relative difference {d:.2e}, method {:?}",
            system.3.len(),
            info.krylov_iterations,
            petsc.method().unwrap()
        );
        assert!(d <= 1e-8, "{label}: PETSc differs from the LU by {d:.2e}");
        assert_eq!(
            info.flow_lu_factorizations, 0,
            "{label}: fell back to the LU"
        );
        let (ksp, pc) = petsc.method().unwrap();
        let expected = if options.is_empty() {
            ("fgmres", "ilu")
        } else if options.contains("preonly") {
            ("preonly", "lu")
        } else {
            ("gmres", "ilu")
        };
        assert_eq!(
            (ksp.as_str(), pc.as_str()),
            expected,
            "{label}: the method the options chose"
        );
    }
}

#[test]
fn rejected_or_unused_options_name_the_key() {
    let system = benchmark_system(&["mechanics=rigid"]);
    for (options, says) in [
        ("-pc_type no_such_preconditioner", "rejects"),
        ("-ksp_typo gmres", "did not use -ksp_typo gmres"),
    ] {
        // The options are read and checked when the backend is set up, before any solve.
        let err = PetscKsp::new(params(), options, &system.0, None).unwrap_err();
        let text = err.to_string();
        assert_eq!(err.exit_code(), 2, "{options}: {text}");
        assert!(text.contains("linear.petsc_options"), "{options}: {text}");
        assert!(text.contains(says), "{options}: {text}");
    }
}

/// BoomerAMG on the whole two-phase flow system (pressure and saturation together, which it is
/// not built for) fails: PETSc reports NaN, or, on some set-ups, a zero update it counts as
/// converged, which the backend's check of the true residual catches. Without a direct
/// fallback the solve is an error giving PETSc's reason and the true residual; with one, the
/// answer is the sparse LU's.
#[test]
fn a_failing_preconditioner_is_caught_and_falls_back() {
    let system = benchmark_system(&["mechanics=rigid"]);
    let options = "-pc_type hypre -pc_hypre_type boomeramg";
    let m = &system.0;
    let mut petsc = PetscKsp::new(params(), options, m, None).unwrap();
    let err = try_solve(&mut petsc, &system).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("true relative residual") && text.contains("reason"),
        "{text}"
    );

    let with_fallback = LinearSolverParams {
        direct_max_unknowns: 50_000,
        ..params()
    };
    let (reference, _) = solve(&mut DirectLu::default(), &system);
    let mut petsc = PetscKsp::new(with_fallback, options, m, None).unwrap();
    let (dy, info) = solve(&mut petsc, &system);
    assert_eq!(info.flow_lu_factorizations, 1, "the fallback LU");
    let d = rel_diff(&dy, &reference);
    // Both are the same sparse LU of the same matrix.
    assert!(d <= 1e-12, "the fallback differs from the LU by {d:.1e}");
}
