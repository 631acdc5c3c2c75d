//! Criterion benchmarks of the coupled solver on the lab-benchmark system (cylinder level 0,
//! 2560 cells): global assembly (residual only, and residual + Jacobian) per physics option,
//! sparse LU factorization and solve, and the CPR preconditioner's set-up and application on
//! the same system (the Newton step is in `pipeline.rs`). Set-up stays outside timing.
//!
//! Run with `cargo bench --bench solver`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use vertebrox::assembly::sample_state::benchmark_state;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::scenario::{build::build, load::load};
use vertebrox::solver::cpr::Cpr;
use vertebrox::solver::newton::NonlinearSystem;
use vertebrox::solver::sparse_lu::SparseLu;

fn bench_assembly(c: &mut Criterion) {
    for (label, overrides) in [
        ("coupled_two_phase_average_viscosity", vec![]),
        (
            "rigid_two_phase_average_viscosity",
            vec!["mechanics=rigid".to_string()],
        ),
        (
            "rigid_two_phase_cannella",
            vec![
                "mechanics=rigid".to_string(),
                "cement.upscaling={ model = \"cannella\" }".to_string(),
            ],
        ),
        (
            "rigid_single_phase_average_viscosity",
            vec![
                "mechanics=rigid".to_string(),
                "phases=single-phase".to_string(),
            ],
        ),
    ] {
        let sc = load("foam-benchmark", &overrides).unwrap().scenario;
        let b = build(&sc, None).unwrap();
        let mut sys =
            TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
        let x = benchmark_state(&sys);
        sys.x_old = sys.initial_state();
        sys.dt_s = 0.01;
        let mut r = vec![0.0; sys.len()];
        let mut jac = sys.jacobian_pattern();
        let cells = b.mesh.cells.len();
        c.bench_function(&format!("assembly_residual_{label}_{cells}_cells"), |bch| {
            bch.iter(|| sys.evaluate(black_box(&x), &mut r, None).unwrap())
        });
        c.bench_function(
            &format!("assembly_residual_jacobian_{label}_{cells}_cells"),
            |bch| bch.iter(|| sys.evaluate(black_box(&x), &mut r, Some(&mut jac)).unwrap()),
        );
    }
}

fn bench_lu(c: &mut Criterion) {
    let sc = load("foam-benchmark", &["mechanics=rigid".to_string()])
        .unwrap()
        .scenario;
    let b = build(&sc, None).unwrap();
    let mut sys =
        TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
    let x = benchmark_state(&sys);
    sys.x_old = sys.initial_state();
    sys.dt_s = 0.01;
    let mut r = vec![0.0; sys.len()];
    let mut jac = sys.jacobian_pattern();
    sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap();
    let n = jac.n;
    let mut lu = SparseLu::new();
    lu.factor(&jac).unwrap();
    c.bench_function(&format!("lu_factor_rigid_two_phase_{n}_dofs"), |bch| {
        bch.iter(|| lu.factor(black_box(&jac)).unwrap())
    });
    let mut rhs = r.clone();
    c.bench_function(&format!("lu_solve_rigid_two_phase_{n}_dofs"), |bch| {
        bch.iter(|| {
            rhs.copy_from_slice(&r);
            lu.solve_in_place(black_box(&mut rhs)).unwrap()
        })
    });
    // CPR on the unscaled Jacobian with unit row scale (the set-up cost does not depend on it);
    // the set-up includes loading the Jacobian into block rows, as in Newton.
    let ones = vec![1.0; n];
    let mut cpr = Cpr::new(&jac, 2, 0).unwrap();
    let mut blocks = vertebrox::solver::block_csr::BlockCsr::new(&jac, 2);
    blocks.fill(&jac);
    cpr.factor(&blocks, &ones).unwrap();
    c.bench_function(&format!("cpr_setup_rigid_two_phase_{n}_dofs"), |bch| {
        bch.iter(|| {
            blocks.fill(black_box(&jac));
            cpr.factor(&blocks, &ones).unwrap()
        })
    });
    let mut out = vec![0.0; n];
    c.bench_function(&format!("cpr_apply_rigid_two_phase_{n}_dofs"), |bch| {
        bch.iter(|| cpr.apply(black_box(&r), &mut out).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench_assembly, bench_lu
}
criterion_main!(benches);
