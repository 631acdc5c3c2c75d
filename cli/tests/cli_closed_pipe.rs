//! `vertebrox` whose stdout and stderr readers have gone away (`vertebrox run 2>&1 | head`):
//! the writes fail with EPIPE (Rust ignores SIGPIPE), and `println!` would panic there (exit
//! code 101, no results). The run must finish, write its results and exit 0.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::process::{Command, Stdio};

#[test]
fn a_run_survives_closed_output_pipes() {
    let dir = common::scratch_dir("cli_closed_pipe");
    let out = dir.join("res");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(["run", "foam-benchmark", "--out"])
        .arg(&out)
        .args([
            "--set",
            "mechanics=rigid",
            "--set",
            "injection.volume_m3=4e-8",
            "--set",
            "output.fields=false",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read ends: the run's first line (written at its start) or at the latest its
    // summary (written at its end) meets a closed pipe.
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "exit status {status:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    // The scenario's 4e-8 m³ were injected (volume control of the time stepper, to 1e-9).
    let v = summary["injected_volume_m3"].as_f64().unwrap();
    assert!((v - 4e-8).abs() <= 1e-9 * 4e-8, "{v}");
}
