//! End-to-end tests of `vertebrox rheology` (CSV output, atomic --out, error reporting).

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .arg("rheology")
        .args(args)
        .output()
        .expect("spawn vertebrox")
}

fn rows(out: &Output) -> Vec<[f64; 3]> {
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("seepage_velocity_m_per_s,shear_rate_per_s,viscosity_pa_s")
    );
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Independent hand computation of docs/model.md §3 (capillary bundle) for the CLI defaults:
/// cement μ0 = 1930, μ∞ = 1.93 Pa s, λ = 1.38 s, n = 0.30; n^β = 0.92, k_r = 1, K = 2.1e-9 m².
fn hand(c: f64, w: f64) -> (f64, f64) {
    let n: f64 = 0.30;
    let bracket = ((3.0 * n + 1.0) / (4.0 * n)).powf(n / (n - 1.0));
    let g = c * bracket * 4.0 * w * (0.92f64 / (8.0 * 1.0 * 2.1e-9)).sqrt();
    let mu = 1.93 + (1930.0 - 1.93) * (1.0 + (1.38 * g) * (1.38 * g)).powf((n - 1.0) / 2.0);
    (g, mu)
}

#[test]
fn cannella_and_hirasaki_pope_rows_match_hand_computation() {
    for (model, c) in [("cannella", 6.0), ("hirasaki-pope", 0.69)] {
        let out = run(&["--model", model]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r = rows(&out);
        // Default --velocities 1e-6:1e-1:11: 11 rows, log-spaced by half a decade.
        assert_eq!(r.len(), 11);
        assert_eq!(r[0][0], 1e-6);
        assert_eq!(r[10][0], 1e-1);
        for (i, row) in r.iter().enumerate() {
            let w_expect = 10f64.powf(-6.0 + 0.5 * i as f64);
            assert!((row[0] - w_expect).abs() <= 1e-14 * w_expect);
            let (g, mu) = hand(c, row[0]);
            // Same formula, different operation order: a few ulps (CSV prints round-trip digits).
            assert!(
                (row[1] - g).abs() <= 1e-13 * g,
                "{model} row {i}: g {} vs {g}",
                row[1]
            );
            assert!(
                (row[2] - mu).abs() <= 1e-13 * mu,
                "{model} row {i}: mu {} vs {mu}",
                row[2]
            );
        }
        // Shear thinning: viscosity decreasing along the velocity list.
        assert!(r.windows(2).all(|p| p[1][2] < p[0][2]));
    }
    // User constant C = 0.69 reproduces Hirasaki–Pope.
    let a = run(&["--model", "capillary-bundle", "--c", "0.69"]);
    let b = run(&["--model", "hirasaki-pope"]);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn out_file_is_written_and_matches_stdout() {
    let dir = std::env::temp_dir().join(format!("vertebrox-cli-rheology-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("hp.csv");
    let args = [
        "--model",
        "hirasaki-pope",
        "--velocities",
        "1e-5:1e-1:5",
        "--mu0",
        "100",
        "--mu-inf",
        "0",
        "--lambda",
        "1",
        "--n",
        "0.5",
    ];
    let out = run(&[&args[..], &["--out", file.to_str().unwrap()]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    let stdout = run(&args).stdout;
    assert_eq!(std::fs::read(&file).unwrap(), stdout);
    // No temporary file left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn average_viscosity_runs_with_every_variant() {
    // Values come from the average-viscosity module (tested there); here only the plumbing.
    for v in ["a", "b", "c"] {
        let out = run(&[
            "--model",
            "average-viscosity",
            "--variant",
            v,
            "--velocities",
            "1e-4:1e-2:3",
        ]);
        assert!(
            out.status.success(),
            "{v}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r = rows(&out);
        assert_eq!(r.len(), 3);
        assert!(r
            .iter()
            .all(|x| x.iter().all(|v| v.is_finite() && *v > 0.0)));
    }
}

#[test]
fn bad_input_exits_2_naming_parameter_and_value() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["--model", "cannella", "--mu0", "-5"], &["--mu0", "-5"]),
        (&["--model", "cannella", "--mu0", "0"], &["--mu0", "0"]),
        (
            &["--model", "cannella", "--mu-inf", "-1"],
            &["--mu-inf", "-1"],
        ),
        (
            &["--model", "cannella", "--mu-inf", "3000"],
            &["--mu-inf", "3000", "1930"],
        ),
        (
            &["--model", "cannella", "--n", "0"],
            &["--n", "0", "(0, 1]"],
        ),
        (&["--model", "cannella", "--n", "-0.3"], &["--n", "-0.3"]),
        (
            &["--model", "cannella", "--porosity", "1"],
            &["--porosity", "1", "(0, 1)"],
        ),
        (
            &["--model", "cannella", "--porosity", "0"],
            &["--porosity", "0"],
        ),
        (&["--model", "cannella", "--kr", "1.5"], &["--kr", "1.5"]),
        (
            &["--model", "cannella", "--permeability", "-1e-9"],
            &["--permeability"],
        ),
        (
            &["--model", "cannella", "--velocities", "1e-1:1e-3:5"],
            &["--velocities", "1e-1:1e-3:5", "MIN < MAX"],
        ),
        (
            &["--model", "cannella", "--velocities", "1e-3:1e-1:1"],
            &["--velocities", "COUNT >= 2"],
        ),
        (
            &["--model", "cannella", "--velocities", "a:b:c"],
            &["--velocities", "a:b:c"],
        ),
        (
            &["--model", "cannella", "--velocities", "1e-3:1e-1"],
            &["--velocities"],
        ),
        (
            &["--model", "cannella", "--velocities", "0:1e-1:3"],
            &["--velocities", "0 < MIN"],
        ),
        (&["--model", "capillary-bundle"], &["--c", "missing"]),
        (
            &["--model", "capillary-bundle", "--c", "-2"],
            &["--c", "-2"],
        ),
        (&["--model", "cannella", "--c", "2"], &["--c"]),
        (
            &["--model", "average-viscosity", "--r-char", "0"],
            &["--r-char", "0"],
        ),
        // clap's own parse errors: non-numbers and unknown models, also exit 2.
        (&["--model", "cannella", "--mu0", "abc"], &["--mu0", "abc"]),
        (&["--model", "carreau-yasuda"], &["carreau-yasuda"]),
        (
            &["--model", "average-viscosity", "--variant", "d"],
            &["--variant", "d"],
        ),
    ];
    for (args, needles) in cases {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: missing {n:?} in {err}");
        }
    }
}

#[test]
fn help_lists_units() {
    let out = run(&["--help"]);
    assert!(out.status.success());
    let h = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "[Pa s]",
        "[m^2]",
        "[m/s]",
        "[s]",
        "cannella",
        "hirasaki-pope",
        "average-viscosity",
        "MIN:MAX:COUNT",
    ] {
        assert!(h.contains(needle), "missing {needle} in help:\n{h}");
    }
}
