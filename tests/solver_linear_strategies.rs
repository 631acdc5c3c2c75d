//! The linear-solver strategies of Newton give the same answer: every iterative path against
//! the sparse LU.
//!
//! - One linear system of the lab benchmark (cylinder level 0, rigid two-phase, a cement cloud
//!   near the inlet): GMRES preconditioned by CPR against the sparse LU solution. GMRES stops at
//!   a relative residual of 1e-10; the scaled system's condition number is below ~1e4 (the
//!   rows and columns are scaled to O(1) entries), so the solutions agree to ~1e-6 relative at
//!   worst; 1e-6 is asserted.
//! - Whole shortened runs (0.02 ml at 0.4 ml/s, five fixed steps of 0.01 s) with `direct`,
//!   `lagged-lu` and `cpr` (rigid), `lagged-lu` and `cpr` (coupled; the monolithic LU of the
//!   coupled system takes minutes), each with two fluids and with one (where `cpr` is GMRES
//!   with ILU(0) of the pressure equation and must factorize no flow LU): Newton converges every step to a scaled residual ≤ 1e-10
//!   whatever the linear solver, so the injection forces agree to ~1e-9 relative; 1e-8 is
//!   asserted, on the same step sequence (a rejected step would change the time
//!   discretization, ~1e-4 at these steps, and is checked first).

use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::solver::cpr::Cpr;
use vertebrox::solver::gmres::{gmres, GmresParams};
use vertebrox::solver::newton::NonlinearSystem;
use vertebrox::solver::sparse_lu::SparseLu;

mod common;

#[test]
fn cpr_gmres_matches_lu_on_a_benchmark_jacobian() {
    let b = common::built_benchmark(&["mechanics=rigid"]);
    let mut sys =
        TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
    let mut x = sys.initial_state();
    let bs = sys.dofs.block;
    for (v, xv) in sys.mesh.vertices.iter().enumerate() {
        let r = (xv[0].powi(2) + xv[1].powi(2) + (xv[2] - 0.015).powi(2)).sqrt();
        x[v * bs + sys.dofs.p] = 1e6 * (-r / 0.005).exp();
        x[v * bs + sys.dofs.s.unwrap()] = 1.0 - 0.99 * (-r / 0.004).exp();
    }
    sys.impose_dirichlet(&mut x, 0.01);
    sys.x_old = sys.initial_state();
    sys.dt_s = 0.01;
    sys.time_s = 0.01;
    let mut r = vec![0.0; sys.len()];
    let mut jac = sys.jacobian_pattern();
    sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap();
    // The scaling Newton uses: D_r = 1/Σ_j |J_ij| D_x,j, D_x from the system.
    let dx = sys.variable_scale();
    let n = jac.n;
    let mut rs = vec![0.0; n];
    for (j, dxj) in dx.iter().enumerate() {
        for k in jac.col_ptr[j]..jac.col_ptr[j + 1] {
            rs[jac.row_idx[k]] += jac.values[k].abs() * dxj;
        }
    }
    let rs: Vec<f64> = rs.iter().map(|s| 1.0 / s).collect();
    jac.scale(&rs, &dx);
    let rhs: Vec<f64> = r.iter().zip(&rs).map(|(a, b)| -a * b).collect();

    let mut lu = SparseLu::new();
    lu.factor(&jac).unwrap();
    let mut y_lu = rhs.clone();
    lu.solve_in_place(&mut y_lu).unwrap();

    let mut cpr = Cpr::new(&jac, 2, 0).unwrap();
    let mut blocks = vertebrox::solver::block_csr::BlockCsr::new(&jac, 2);
    blocks.fill(&jac);
    cpr.factor(&blocks, &rs).unwrap();
    let mut y = vec![0.0; n];
    let params = GmresParams {
        rel_tol: 1e-10,
        restart: 100,
        max_iterations: 100,
    };
    let info = gmres(
        n,
        &rhs,
        &mut y,
        &params,
        |v, o| jac.mul_vec(v, o),
        |v, o| cpr.apply(v, o),
    )
    .unwrap();
    let norm = y_lu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = y
        .iter()
        .zip(&y_lu)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "CPR-GMRES: {} iterations, max |y − y_LU| / max |y_LU| = {:.2e}",
        info.iterations,
        err / norm
    );
    assert!(err <= 1e-6 * norm, "{err} vs {norm}");
    // A good preconditioner for this system: far fewer iterations than unknowns.
    assert!(info.iterations <= 40, "{} iterations", info.iterations);
}

fn short_run(overrides: &[&str], tag: &str) -> vertebrox::simulation::outputs::Summary {
    common::run_benchmark(common::SHORT_RUN, overrides, &format!("linear-{tag}")).unwrap()
}

#[test]
fn every_linear_solver_gives_the_same_force() {
    // (mechanics, phases, the reference strategy, the others). With one fluid `cpr` is GMRES
    // preconditioned by ILU(0) of the pressure equation (CPR's pressure stage alone).
    for (mech, phases, reference, others) in [
        ("rigid", "two-phase", "direct", &["lagged-lu", "cpr"][..]),
        ("coupled", "two-phase", "lagged-lu", &["cpr"][..]),
        ("rigid", "single-phase", "direct", &["lagged-lu", "cpr"][..]),
        ("coupled", "single-phase", "lagged-lu", &["cpr"][..]),
    ] {
        let m = format!("mechanics={mech}");
        let ph = format!("phases={phases}");
        let with = |choice: &str| {
            let solver = format!("newton.linear_solver=\"{choice}\"");
            short_run(
                &[m.as_str(), ph.as_str(), solver.as_str()],
                &format!("{mech}-{phases}-{choice}"),
            )
        };
        let base = with(reference);
        assert_eq!(base.rejected_steps, 0, "{mech} {phases} {reference}");
        assert!(
            base.solver_work.flow_lu_factorizations > 0,
            "{mech} {phases} {reference}"
        );
        for &choice in others {
            let s = with(choice);
            let what = format!("{mech} {phases} {choice}");
            assert_eq!(s.time_steps, base.time_steps, "{what}: same steps");
            assert_eq!(s.rejected_steps, 0, "{what}");
            let rel = (s.final_injection_force_n - base.final_injection_force_n).abs()
                / base.final_injection_force_n;
            eprintln!(
                "{what}: force {} N vs {reference} {} N (rel {rel:.2e}); GMRES {}; wall {:.2} s vs {:.2} s",
                s.final_injection_force_n,
                base.final_injection_force_n,
                s.solver_work.krylov_iterations,
                s.wall_seconds,
                base.wall_seconds
            );
            assert!(rel <= 1e-8, "{what}: rel {rel:.2e}");
            // `cpr` on these short runs never needs a direct fallback: every flow solve is
            // GMRES, no sparse LU holds a flow unknown; the LU strategies factorize.
            let lus = s.solver_work.flow_lu_factorizations;
            if choice.starts_with("cpr") {
                assert_eq!(lus, 0, "{what}: sparse LUs of flow unknowns");
                assert!(s.solver_work.krylov_iterations > 0, "{what}: GMRES ran");
            } else {
                assert!(lus > 0, "{what}: sparse LUs of flow unknowns");
            }
        }
    }
}

/// The forcing key `key` (set to 0 for the fixed tolerance) against its default on the
/// shortened run with `mechanics`: no rejected step, the same step sequence, forces within
/// 1e-8 relative and fewer GMRES iterations; and on the run with `untouched` mechanics the key
/// changes nothing, bit for bit.
fn check_forcing_key(mechanics: &str, untouched: &str, key: &str) {
    let with = |m: &str| format!("mechanics={m}");
    let zero = format!("{key}=0");
    let fixed = short_run(
        &[&with(mechanics), &zero],
        &format!("{mechanics}-fixed-{key}"),
    );
    let adaptive = short_run(&[&with(mechanics)], &format!("{mechanics}-adaptive-{key}"));
    assert_eq!(fixed.rejected_steps, 0, "{key}");
    assert_eq!(adaptive.rejected_steps, 0, "{key}");
    assert_eq!(adaptive.time_steps, fixed.time_steps, "{key}: same steps");
    let rel = (adaptive.final_injection_force_n - fixed.final_injection_force_n).abs()
        / fixed.final_injection_force_n;
    let (k_fixed, k_adaptive) = (
        fixed.solver_work.krylov_iterations,
        adaptive.solver_work.krylov_iterations,
    );
    eprintln!(
        "{key}, {mechanics}: force rel {rel:.2e}; Newton {} vs {}; GMRES {k_adaptive} vs {k_fixed}; wall {:.2} s vs {:.2} s",
        adaptive.newton_iterations, fixed.newton_iterations, adaptive.wall_seconds, fixed.wall_seconds
    );
    assert!(rel <= 1e-8, "{key}: rel {rel:.2e}");
    assert!(
        k_adaptive < k_fixed,
        "{key}: {k_adaptive} GMRES iterations with the adaptive forcing, {k_fixed} with the fixed one"
    );
    let other_fixed = short_run(
        &[&with(untouched), &zero],
        &format!("{untouched}-fixed-{key}"),
    );
    let other = short_run(&[&with(untouched)], &format!("{untouched}-adaptive-{key}"));
    assert_eq!(
        other.final_injection_force_n.to_bits(),
        other_fixed.final_injection_force_n.to_bits(),
        "{key}: {untouched} force"
    );
    assert_eq!(
        (other.newton_iterations, other.solver_work.krylov_iterations),
        (
            other_fixed.newton_iterations,
            other_fixed.solver_work.krylov_iterations
        ),
        "{key}: {untouched} Newton and GMRES iterations"
    );
}

/// The adaptive forcing of the coupled outer GMRES (`newton.krylov_forcing_max`, default
/// 1e-4) against the fixed tolerance (0: always `krylov_rel_tol` = 1e-7) on the shortened
/// coupled run. Newton still converges every step to a scaled residual ≤ 1e-10 and a scaled
/// update ≤ 1e-8 after quadratic convergence, so over five steps the forces agree far below
/// 1e-8 relative (measured: 0, the same final iterates; on the full benchmark, with its
/// adaptive steps, 4e-8); 1e-8 is asserted on the same step sequence. The early, inexact
/// solves need fewer GMRES iterations (one outer iteration instead of two; measured 360
/// against 675). The key must not touch the uncoupled CPR solves (rigid): the same run
/// bit for bit.
#[test]
fn adaptive_forcing_gives_the_same_force_with_fewer_krylov_iterations() {
    check_forcing_key("coupled", "rigid", "newton.krylov_forcing_max");
}

/// The adaptive forcing of the uncoupled CPR-GMRES (`newton.flow_krylov_forcing_max`, default
/// 1e-5) against the fixed tolerance (0: always `krylov_rel_tol` = 1e-7) on the shortened
/// rigid run: as for the coupled forcing above, Newton converges every step to the same
/// tolerances, so the forces agree to 1e-8 relative on the same step sequence (measured:
/// 1.2e-16, the same 44 Newton iterations; on the full benchmark, whose adaptive steps
/// follow the Newton counts, 7.7e-8), with fewer GMRES iterations (measured 277 against 366).
/// The key must not touch the coupled solves: the same run bit for bit.
#[test]
fn adaptive_flow_forcing_gives_the_same_force_with_fewer_krylov_iterations() {
    check_forcing_key("rigid", "coupled", "newton.flow_krylov_forcing_max");
}
