//! Criterion benchmarks of the solver pipeline on the lab-benchmark system (cylinder level 0,
//! 2560 cells): residual + Jacobian per element and global assembly throughput (cells per
//! second) on 1 and 2 threads, one Newton solve of the first time step, and the default
//! scenario end to end with the injection shortened to 1.2e-8 m³ (three 10 ms steps of the
//! scenario's 2e-6 m³, so each sample stays around 10 s). Set-up stays outside the timed
//! closures.
//!
//! Run with `cargo bench --bench pipeline`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use vertebrox::assembly::sample_state::benchmark_state;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::scenario::{build::build, load::load};
use vertebrox::simulation::{self, Progress, RunOptions};
use vertebrox::solver::newton::{Newton, NewtonParams, NonlinearSystem};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// Residual + Jacobian assembly with `Throughput::Elements(cells)`: criterion reports cells
/// per second; its inverse on one thread is the cost per element (element terms and scatter).
fn bench_assembly_threads(c: &mut Criterion) {
    for (label, overrides) in [
        ("coupled", vec![]),
        ("rigid", vec!["mechanics=rigid".to_string()]),
    ] {
        let sc = load("foam-benchmark", &overrides).unwrap().scenario;
        let b = build(&sc, None).unwrap();
        let mut sys =
            TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
        sys.x_old = sys.initial_state();
        sys.dt_s = 0.01;
        let x = benchmark_state(&sys);
        let mut r = vec![0.0; sys.len()];
        let mut jac = sys.jacobian_pattern();
        let cells = b.mesh.cells.len();
        let mut group = c.benchmark_group(format!("assembly_{label}_two_phase_{cells}_cells"));
        group.throughput(Throughput::Elements(cells as u64));
        for threads in [1, 2] {
            let p = pool(threads);
            group.bench_function(format!("residual_jacobian_{threads}_threads"), |bch| {
                bch.iter(|| {
                    p.install(|| sys.evaluate(black_box(&x), &mut r, Some(&mut jac)).unwrap())
                })
            });
        }
        group.finish();
    }
}

/// One Newton solve of the first implicit Euler step (dt = 0.01 s from the initial state).
fn bench_newton_step(c: &mut Criterion) {
    for (label, overrides) in [
        ("coupled", vec![]),
        ("rigid", vec!["mechanics=rigid".to_string()]),
    ] {
        let sc = load("foam-benchmark", &overrides).unwrap().scenario;
        let b = build(&sc, None).unwrap();
        let mut sys =
            TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
        sys.x_old = sys.initial_state();
        sys.dt_s = 0.01;
        sys.time_s = 0.01;
        let mut x0 = sys.initial_state();
        sys.impose_dirichlet(&mut x0, 0.01);
        let n = sys.len();
        let mut newton = Newton::new(&sys, NewtonParams::default());
        c.bench_function(&format!("newton_first_step_{label}_{n}_dofs"), |bch| {
            bch.iter(|| {
                let mut x = x0.clone();
                newton.solve(&mut sys, &mut x).unwrap()
            })
        });
    }
}

/// The default scenario end to end (mesh, run, output files), shortened to 1.2e-8 m³.
fn bench_default_scenario(c: &mut Criterion) {
    let sc = load(
        "foam-benchmark",
        &[
            "injection.volume_m3=1.2e-8".to_string(),
            "output.fields=false".to_string(),
        ],
    )
    .unwrap()
    .scenario;
    let dir = std::env::temp_dir().join(format!("vertebrox-bench-{}", std::process::id()));
    let mut group = c.benchmark_group("default_scenario");
    group.sample_size(10);
    group.bench_function("foam_benchmark_1.2e-8_m3_end_to_end", |bch| {
        bch.iter(|| {
            simulation::run(
                &sc,
                None,
                &RunOptions {
                    out_dir: dir.clone(),
                    progress: Progress::Quiet,
                },
            )
            .unwrap()
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench_assembly_threads, bench_newton_step, bench_default_scenario
}
criterion_main!(benches);
