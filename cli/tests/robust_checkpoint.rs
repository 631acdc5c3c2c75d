//! Nothing lost: checkpoints and `vertebrox run --resume DIR`.
//!
//! - A run is killed (SIGKILL) after its third checkpoint; `--resume` continues it; summary,
//!   history, PVD and every VTU file equal those of an uninterrupted run byte for byte (the
//!   step sequence is reproduced exactly, so identical numbers are expected, not round-off).
//! - Checkpoint segments do not change the step sequence: a run with checkpoints every 0.1 s
//!   and one without, both stopping every 0.1 s for fields, have identical histories.
//! - Checkpoint files restore every f64 bit for bit (TOML writer/reader round trip).

#[path = "../../tests/common/mod.rs"]
mod common;

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use vertebrox::simulation::checkpoint::{decode_state, encode_state, Checkpoint};
use vertebrox::simulation::observables::ObserverState;
use vertebrox::simulation::outputs::HistoryRow;

/// 20×5×5 rigid column (500 cells, 1512 unknowns), 1 s of injection in steps of at most
/// 0.01 s (about 100 steps): long enough to be killed midway; fields every 0.25 s,
/// checkpoints every 0.1 s.
const SLOW: &str = r#"name = "slow"
mechanics = "rigid"
phases = "two-phase"
[mesh]
kind = "box"
cells = [20, 5, 5]
size_m = [0.02, 0.005, 0.005]
[skeleton]
lame_mu_pa = 28.2e9
lame_lambda_pa = 54.7e9
permeability_m2 = 2.1e-9
porosity = 0.92
[cement]
mu0_pa_s = 10.0
[resident]
mu0_pa_s = 1.0
[injection]
rate_m3_per_s = 0.4e-6
volume_m3 = 0.4e-6
tag = "x_min"
[boundary]
outlet_tags = ["x_max"]
clamped_tags = ["x_max"]
[time]
dt_max_s = 0.01
[output]
fields = true
field_interval_s = 0.25
checkpoint_interval_s = 0.1
"#;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vertebrox"))
}

fn run_ok(dir: &Path, args: &[&str]) {
    let o = bin().current_dir(dir).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "vertebrox {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// summary.json without its wall times (`wall_seconds`, `assembly_wall_seconds`, …: the only
/// numbers that may differ here; `threads` may too between machines, but these runs share
/// one).
fn summary_without_wall(p: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    v.as_object_mut()
        .unwrap()
        .retain(|k, _| !k.ends_with("wall_seconds"));
    v
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn killed_run_resumes_to_the_same_result() {
    let dir = common::scratch_dir("robust_resume");
    std::fs::write(dir.join("slow.toml"), SLOW).unwrap();
    run_ok(&dir, &["run", "slow.toml", "--out", "ref", "-q"]);

    let mut child = bin()
        .current_dir(&dir)
        .args(["run", "slow.toml", "--out", "res", "-q"])
        .spawn()
        .unwrap();
    let staging = dir.join(format!(".res.partial-{}", child.id()));
    let cp = staging.join("checkpoint/checkpoint.toml");
    let start = Instant::now();
    loop {
        let index = std::fs::read_to_string(&cp)
            .ok()
            .and_then(|t| toml::from_str::<Checkpoint>(&t).ok())
            .map(|c| c.index);
        if index.is_some_and(|i| i >= 3) {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run finished before it could be interrupted (make it longer)"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no checkpoint after 300 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL: no destructor runs, like a power cut
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(
        !dir.join("res").exists(),
        "an interrupted run has no result folder"
    );
    assert!(
        staging.exists(),
        "the staging folder with the checkpoint survives"
    );
    let killed_at: Checkpoint = toml::from_str(&std::fs::read_to_string(&cp).unwrap()).unwrap();
    assert!(
        killed_at.t_s < 1.0 - 1e-9,
        "killed midway (t = {})",
        killed_at.t_s
    );

    run_ok(&dir, &["run", "--resume", "res", "-q"]);
    assert!(!staging.exists(), "staging folder consumed");
    assert_eq!(
        files(&dir),
        ["ref", "res", "slow.toml"],
        "no staging folders left"
    );
    let (a, b) = (dir.join("ref"), dir.join("res"));
    assert_eq!(files(&a), files(&b), "same files (no checkpoint folder)");
    assert_eq!(
        summary_without_wall(&a.join("summary.json")),
        summary_without_wall(&b.join("summary.json"))
    );
    for f in files(&a) {
        if f == "summary.json" {
            continue;
        }
        let (x, y) = (
            std::fs::read(a.join(&f)).unwrap(),
            std::fs::read(b.join(&f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs between the uninterrupted and the resumed run"
        );
    }
    // The history covers the whole run: about 100 steps to t = 1 s.
    let hist = std::fs::read_to_string(b.join("history.csv")).unwrap();
    let last = hist.lines().last().unwrap();
    let t_end: f64 = last.split(',').next().unwrap().parse().unwrap();
    assert!((t_end - 1.0).abs() < 1e-12, "ends at t = 1 s: {last}");
    assert!(hist.lines().count() > 100, "one row per step");

    // A finished run cannot be resumed (no checkpoint): exit code 2.
    let o = bin()
        .current_dir(&dir)
        .args(["run", "--resume", "res"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("finished run"));
}

#[test]
fn checkpoint_segments_do_not_change_the_steps() {
    // Same stops (fields every 0.1 s); one run integrates in checkpoint segments, the other
    // in one piece. The driver hands each segment the step the integrator would have taken
    // next, so the step sequences — and every number — are identical.
    let dir = common::scratch_dir("robust_segments");
    let text = SLOW
        .replace("cells = [20, 5, 5]", "cells = [8, 2, 2]")
        .replace("field_interval_s = 0.25", "field_interval_s = 0.1")
        .replace("dt_max_s = 0.01", "dt_max_s = 0.03\ngrowth = 1.3");
    std::fs::write(dir.join("s.toml"), &text).unwrap();
    run_ok(&dir, &["run", "s.toml", "--out", "seg", "-q"]);
    run_ok(
        &dir,
        &[
            "run",
            "s.toml",
            "--out",
            "one",
            "-q",
            "--set",
            "output.checkpoint_interval_s=0",
        ],
    );
    let a = std::fs::read_to_string(dir.join("seg/history.csv")).unwrap();
    let b = std::fs::read_to_string(dir.join("one/history.csv")).unwrap();
    assert!(a.lines().count() > 40, "enough steps to matter");
    assert_eq!(a, b);
}

fn row(v: &[f64]) -> HistoryRow {
    HistoryRow {
        t_s: v[0],
        dt_s: v[1],
        newton_iterations: 3,
        inlet_pressure_pa: v[2],
        device_pressure_pa: v[3],
        injection_force_n: v[4],
        injected_volume_m3: v[5],
        cement_volume_m3: v[6],
        cement_outflow_m3: v[7],
        volume_balance_rel_error: v[8],
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => any::<u64>().prop_map(f64::from_bits).prop_filter("finite", |v| v.is_finite()),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MIN_POSITIVE / 3.0),
        1 => Just(-0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn checkpoint_toml_round_trips_every_bit(v in proptest::collection::vec(any_f64(), 24)) {
        let cp = Checkpoint {
            version: 1,
            scenario: "x".into(),
            dofs: 3,
            index: 2,
            t_s: v[0],
            dt_next_s: v[1],
            steps: 7,
            rejected_steps: 1,
            newton_iterations: 40,
            closure_evaluations: u64::from(u32::MAX) * 4,
            lu_factorizations: 40,
            wall_seconds: v[2],
            solver_work: Default::default(),
            state_file: "state-2.bin".into(),
            observer: ObserverState {
                injected: v[3],
                in_domain: v[4],
                outflow: v[5],
                max_balance: v[6],
                max_inlet_pressure_pa: v[7],
                max_force_n: v[8],
                min_s: v[9],
                max_s: v[10],
                max_u: v[11],
                next_field_time_s: v[12],
                field_count: 4,
                pvd_entries: vec![(v[13], "fields_0000.vtu".into())],
                rows: vec![row(&v[14..23]), row(&v[15..24])],
            },
        };
        let text = toml::to_string(&cp).unwrap();
        let back: Checkpoint = toml::from_str(&text).unwrap();
        // Compare bit patterns (−0.0 and 0.0 must stay distinct).
        let a = format!("{:?}", bits(&cp));
        let b = format!("{:?}", bits(&back));
        prop_assert_eq!(a, b, "{}", text);
    }

    #[test]
    fn state_file_round_trips_and_rejects_corruption(
        x in proptest::collection::vec(any::<u64>().prop_map(f64::from_bits).prop_filter("finite", |v| v.is_finite()), 0..50),
        cut in any::<usize>(),
    ) {
        let p = PathBuf::from("state.bin");
        let bytes = encode_state(&x);
        let back = decode_state(&bytes, &p).unwrap();
        prop_assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // Any truncation is detected (length header vs. size), never a panic.
        let k = cut % bytes.len();
        prop_assert!(decode_state(&bytes[..k], &p).is_err());
    }
}

/// Every float of a checkpoint as its bit pattern (for exact comparison).
fn bits(c: &Checkpoint) -> Vec<u64> {
    let o = &c.observer;
    let mut v = vec![
        c.t_s,
        c.dt_next_s,
        c.wall_seconds,
        o.injected,
        o.in_domain,
        o.outflow,
        o.max_balance,
        o.max_inlet_pressure_pa,
        o.max_force_n,
        o.min_s,
        o.max_s,
        o.max_u,
        o.next_field_time_s,
    ];
    v.extend(o.pvd_entries.iter().map(|e| e.0));
    for r in &o.rows {
        v.extend([
            r.t_s,
            r.dt_s,
            r.inlet_pressure_pa,
            r.device_pressure_pa,
            r.injection_force_n,
            r.injected_volume_m3,
            r.cement_volume_m3,
            r.cement_outflow_m3,
            r.volume_balance_rel_error,
        ]);
    }
    v.into_iter().map(f64::to_bits).collect()
}
