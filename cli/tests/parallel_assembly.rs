//! Parallel assembly is deterministic: the residual, the Jacobian, the phase rates and a short
//! scenario run are bitwise the same on 1, 2 and 3 threads (`TpmSystem::assemble` sums every
//! entry in cell order whatever the number of threads; see its doc comment).

use std::path::Path;
use vertebrox::assembly::sample_state::benchmark_state;
use vertebrox::assembly::tpm_system::{AssemblyOptions, PhaseRates, TpmSystem};
use vertebrox::scenario::{build::build, load::load};
use vertebrox::simulation::{self, Progress, RunOptions};
use vertebrox::solver::newton::NonlinearSystem;

/// A non-trivial state: the benchmark state (a radial pressure profile and a cement cloud
/// around the cannula tip: every face sees a gradient, both upwind directions occur,
/// saturations lie inside (0, 1)) with a small displacement field so the deformation terms are
/// non-zero.
fn state(sys: &TpmSystem<'_>) -> Vec<f64> {
    let mut x = benchmark_state(sys);
    let bs = sys.dofs.block;
    let Some(u) = sys.dofs.u else { return x };
    for (v, xv) in sys.mesh.vertices.iter().enumerate() {
        if sys.is_fixed(v * bs + sys.dofs.p) {
            continue;
        }
        let r = (xv[0].powi(2) + xv[1].powi(2) + (xv[2] - 0.015).powi(2)).sqrt();
        for k in 0..3 {
            x[v * bs + u + k] = 1e-8 * xv[k] / (r + 1e-3);
        }
    }
    x
}

type Assembled = (Vec<u64>, Vec<u64>, [PhaseRates; 2], u64);

/// Residual and Jacobian bits, rates and closure count of one assembly on `threads` threads.
fn assemble_on(threads: usize, overrides: &[&str]) -> Assembled {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let sc = load("foam-benchmark", &overrides).unwrap().scenario;
    let b = build(&sc, None).unwrap();
    let mut sys =
        TpmSystem::new(&b.mesh, &b.geometry, &b.problem, AssemblyOptions::default()).unwrap();
    sys.x_old = sys.initial_state();
    sys.dt_s = 0.01;
    sys.time_s = 0.01;
    let x = state(&sys);
    let mut r = vec![0.0; sys.len()];
    let mut jac = sys.jacobian_pattern();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap());
    assert!(r.iter().chain(&jac.values).all(|v| v.is_finite()));
    (
        r.iter().map(|v| v.to_bits()).collect(),
        jac.values.iter().map(|v| v.to_bits()).collect(),
        sys.rates,
        sys.closure_calls,
    )
}

fn assert_same(a: &Assembled, b: &Assembled, what: &str) {
    assert_eq!(a.0, b.0, "{what}: residual bits differ");
    assert_eq!(a.1, b.1, "{what}: Jacobian bits differ");
    // PhaseRates compares f64 with ==, bitwise for finite values apart from ±0.
    assert_eq!(a.2, b.2, "{what}: phase rates differ");
    assert_eq!(a.3, b.3, "{what}: closure call counts differ");
}

#[test]
fn assembly_is_bitwise_the_same_on_1_2_and_3_threads() {
    for overrides in [
        &[][..],
        &["mechanics=rigid"][..],
        &["mechanics=rigid", "phases=single-phase"][..],
    ] {
        let one = assemble_on(1, overrides);
        // The state is non-trivial: the assembled system is not all zeros.
        assert!(one.0.iter().any(|&b| f64::from_bits(b) != 0.0));
        assert!(one.1.iter().any(|&b| f64::from_bits(b) != 0.0));
        assert!(one.3 > 0, "the average-viscosity closure is evaluated");
        for threads in [2, 3] {
            let other = assemble_on(threads, overrides);
            assert_same(&one, &other, &format!("{overrides:?}, {threads} threads"));
        }
    }
}

/// Run the default scenario shortened to two 10 ms steps (8e-9 m³ at 0.4 ml/s) on `threads`
/// threads and return its output files.
fn short_run(threads: usize, dir: &Path) -> (String, String, String) {
    let sc = load("foam-benchmark", &["injection.volume_m3=8e-9".to_string()])
        .unwrap()
        .scenario;
    let out_dir = dir.join(format!("t{threads}"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        simulation::run(
            &sc,
            None,
            &RunOptions {
                out_dir: out_dir.clone(),
                progress: Progress::Quiet,
            },
        )
        .unwrap()
    });
    let read = |name: &str| std::fs::read_to_string(out_dir.join(name)).unwrap();
    // The summary records the wall time and the threads, which legitimately differ.
    let summary: String = read("summary.json")
        .lines()
        .filter(|l| !l.contains("wall") && !l.contains("\"threads\""))
        .collect::<Vec<_>>()
        .join("\n");
    let fields = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "vtu"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect::<Vec<_>>()
        .join("");
    (read("history.csv"), summary, fields)
}

#[test]
fn short_default_scenario_run_is_bitwise_the_same_on_1_and_2_threads() {
    let dir = std::env::temp_dir().join(format!("vertebrox-parallel-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let one = short_run(1, &dir);
    let two = short_run(2, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        one.0.lines().count() >= 3,
        "header and two steps in history.csv"
    );
    assert_eq!(one.0, two.0, "history.csv differs");
    assert_eq!(one.1, two.1, "summary.json differs (wall times excluded)");
    assert_eq!(one.2, two.2, "VTU field snapshots differ");
}

/// `vertebrox run --threads N` runs on N threads (the summary records the pool's size), and
/// the command line's runs on 1 and 2 threads write the same history.
#[test]
fn the_threads_option_sizes_the_pool_of_the_run() {
    let dir = std::env::temp_dir().join(format!("vertebrox-threads-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |threads: usize| {
        let out = dir.join(format!("t{threads}"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_vertebrox"))
            .args([
                "run",
                "--quiet",
                "--set",
                "injection.volume_m3=8e-9",
                "--threads",
            ])
            .arg(threads.to_string())
            .arg("--out")
            .arg(&out)
            .status()
            .unwrap();
        assert!(status.success(), "--threads {threads}: {status}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (
            summary["threads"].as_u64(),
            std::fs::read_to_string(out.join("history.csv")).unwrap(),
        )
    };
    let (one, two) = (run(1), run(2));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(one.0, Some(1));
    assert_eq!(two.0, Some(2));
    assert_eq!(one.1, two.1, "history.csv differs between 1 and 2 threads");
}
