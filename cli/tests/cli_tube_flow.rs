//! CLI tests of `tube-flow` and `fit-rheology`: run the built binary, check outputs and exit
//! codes (2 for bad input, with the parameter, value and range in the message).

use std::f64::consts::PI;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn newtonian_pressure_drop_is_hagen_poiseuille() {
    // μ0 = μ∞ = 2 Pa s: Δp = 8μLQ/(πR⁴) exactly; the JSON floats round-trip (serde_json
    // prints shortest round-trip representations), so 1e-14 relative.
    let out = run(&[
        "tube-flow",
        "--radius",
        "1e-3",
        "--length",
        "0.1",
        "--flow-rate",
        "1e-7",
        "--mu0",
        "2",
        "--mu-inf",
        "2",
        "--json",
    ]);
    let v = json(&out);
    let dp = v["pressure_drop_pa"].as_f64().unwrap();
    let exact = 8.0 * 2.0 * 0.1 * 1e-7 / (PI * 1e-12);
    assert!(rel(dp, exact) < 1e-14, "{dp} vs {exact}");
    // Newtonian wall shear rate 4ū/R and mean velocity Q/(πR²).
    let u = 1e-7 / (PI * 1e-6);
    assert!(rel(v["mean_velocity_m_per_s"].as_f64().unwrap(), u) < 1e-14);
    assert!(rel(v["wall_shear_rate_per_s"].as_f64().unwrap(), 4.0 * u / 1e-3) < 1e-14);
}

#[test]
fn cement_defaults_round_trip_between_the_two_modes() {
    // Default fluid = the paper's cement. Δp at 0.1 ml/s through R 1.35 mm, L 0.12 m, then the
    // flow rate at that Δp must return 0.1 ml/s (inverse relation, 1e-12 relative).
    let dp = json(&run(&[
        "tube-flow",
        "--radius",
        "1.35e-3",
        "--length",
        "0.12",
        "--flow-rate",
        "1e-7",
        "--json",
    ]))["pressure_drop_pa"]
        .as_f64()
        .unwrap();
    // Shear thinning: far below the Newtonian drop at μ0, above the one at μ∞.
    let hp = |mu: f64| 8.0 * mu * 0.12 * 1e-7 / (PI * 1.35e-3f64.powi(4));
    assert!(dp < hp(1930.0) && dp > hp(1.93), "{dp}");
    let dps = format!("{dp}");
    let q = json(&run(&[
        "tube-flow",
        "--radius",
        "1.35e-3",
        "--length",
        "0.12",
        "--pressure-drop",
        &dps,
        "--json",
    ]))["flow_rate_m3_per_s"]
        .as_f64()
        .unwrap();
    assert!(rel(q, 1e-7) < 1e-12, "{q}");
    // Human-readable line names the quantity and the unit.
    let out = run(&[
        "tube-flow",
        "--radius",
        "1.35e-3",
        "--length",
        "0.12",
        "--flow-rate",
        "1e-7",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success() && text.contains("pressure drop") && text.contains(" Pa"),
        "{text}"
    );
}

fn assert_usage_error(args: &[&str], must_contain: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}");
    for s in must_contain {
        assert!(err.contains(s), "{args:?}: stderr lacks {s:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn invalid_tube_flow_input_exits_2_naming_parameter_value_and_range() {
    let base = ["tube-flow", "--radius", "1e-3", "--length", "0.1"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        base.iter().copied().chain(extra.iter().copied()).collect()
    };
    assert_usage_error(
        &[
            "tube-flow",
            "--radius",
            "-1",
            "--length",
            "0.1",
            "--flow-rate",
            "1e-7",
        ],
        &["--radius", "-1", "> 0"],
    );
    assert_usage_error(
        &[
            "tube-flow",
            "--radius",
            "1e-3",
            "--length",
            "0",
            "--flow-rate",
            "1e-7",
        ],
        &["--length", "0", "> 0"],
    );
    assert_usage_error(&with(&["--flow-rate", "0"]), &["--flow-rate", "0", "> 0"]);
    assert_usage_error(
        &with(&["--flow-rate", "-2e-7"]),
        &["--flow-rate", "-0.0000002", "> 0"],
    );
    assert_usage_error(
        &with(&["--pressure-drop", "-5"]),
        &["--pressure-drop", "-5"],
    );
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--mu0", "0"]),
        &["mu0", "0", "> 0"],
    );
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--mu0", "-3"]),
        &["mu0", "-3"],
    );
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--mu-inf", "5000"]),
        &["mu-inf", "5000", "mu0"],
    );
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--n", "0"]),
        &["n", "0", "(0, 1]"],
    );
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--n", "-0.5"]),
        &["n", "-0.5"],
    );
    assert_usage_error(&with(&["--flow-rate", "abc"]), &["--flow-rate"]);
    // Exactly one of --flow-rate / --pressure-drop.
    assert_usage_error(&base, &["--flow-rate"]);
    assert_usage_error(
        &with(&["--flow-rate", "1e-7", "--pressure-drop", "1e5"]),
        &["--pressure-drop"],
    );
}

#[test]
fn help_gives_units_for_every_flag() {
    for (cmd, flags) in [
        (
            "tube-flow",
            &[
                "--radius",
                "--length",
                "--flow-rate",
                "--pressure-drop",
                "--mu0",
                "--mu-inf",
                "--lambda",
                "--n",
            ][..],
        ),
        (
            "fit-rheology",
            &["--radius", "--length", "--mu0", "--mu-inf", "--point"][..],
        ),
    ] {
        let out = run(&[cmd, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8(out.stdout).unwrap();
        for flag in flags {
            let line = help
                .lines()
                .find(|l| l.trim_start().starts_with(flag) && l.contains(&format!("{flag} ")))
                .unwrap_or_else(|| panic!("{cmd}: no help line for {flag}"));
            assert!(
                line.contains('[') && line.contains(']'),
                "{cmd}: no unit on {line:?}"
            );
        }
    }
}

#[test]
fn fit_rheology_recovers_the_cement_from_tube_flow_output() {
    // Generate the two pressure drops with `tube-flow` (cement defaults, 0.1 and 0.4 ml/s,
    // R 1.35 mm, L 0.12 m), feed them to `fit-rheology`: λ 1.38 s and n 0.30 back to 1e-8
    // relative (the printed Δp round-trip exactly through JSON/shortest float formatting).
    let dp = |q: &str| {
        json(&run(&[
            "tube-flow",
            "--radius",
            "1.35e-3",
            "--length",
            "0.12",
            "--flow-rate",
            q,
            "--json",
        ]))["pressure_drop_pa"]
            .as_f64()
            .unwrap()
    };
    let p1 = format!("1e-7:{}", dp("1e-7"));
    let p2 = format!("4e-7:{}", dp("4e-7"));
    let args = [
        "fit-rheology",
        "--radius",
        "1.35e-3",
        "--length",
        "0.12",
        "--mu0",
        "1930",
        "--mu-inf",
        "1.93",
        "--point",
        &p1,
        "--point",
        &p2,
    ];
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&run(&with_json));
    let (lam, n) = (v["lambda_s"].as_f64().unwrap(), v["n"].as_f64().unwrap());
    assert!(rel(lam, 1.38) < 1e-8 && rel(n, 0.30) < 1e-8, "{v}");
    let out = run(&args);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success()
            && text.contains("lambda_rh")
            && text.contains(" s")
            && text.contains("n_rh"),
        "{text}"
    );
}

#[test]
fn invalid_fit_input_exits_2() {
    let base = [
        "fit-rheology",
        "--radius",
        "1.35e-3",
        "--length",
        "0.12",
        "--mu0",
        "1930",
        "--mu-inf",
        "1.93",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        base.iter().copied().chain(extra.iter().copied()).collect()
    };
    assert_usage_error(
        &with(&["--point", "1e-7:1e6", "--point", "4e-7"]),
        &["--point", "4e-7", "Q:DP"],
    );
    assert_usage_error(
        &with(&["--point", "1e-7:1e6", "--point", "x:1e6"]),
        &["--point", "x:1e6"],
    );
    assert_usage_error(
        &with(&["--point", "1e-7:1e6", "--point", "-4e-7:1.5e6"]),
        &["--point", "-4e-7:1.5e6"],
    );
    assert_usage_error(
        &with(&["--point", "1e-7:1e6"]),
        &["--point", "1 points", "exactly two"],
    );
    assert_usage_error(
        &with(&[
            "--point",
            "1e-7:1e6",
            "--point",
            "4e-7:1.6e6",
            "--point",
            "5e-7:2e6",
        ]),
        &["exactly two"],
    );
    // Newtonian-looking data (Δp ∝ Q) cannot be fitted by a shear-thinning law.
    assert_usage_error(
        &with(&["--point", "1e-7:1e6", "--point", "4e-7:4e6"]),
        &["slope", "(0, 1)"],
    );
    assert_usage_error(
        &[
            "fit-rheology",
            "--radius",
            "0",
            "--length",
            "0.12",
            "--mu0",
            "1930",
            "--mu-inf",
            "1.93",
            "--point",
            "1e-7:1e6",
            "--point",
            "4e-7:1.6e6",
        ],
        &["--radius", "0"],
    );
    assert_usage_error(
        &[
            "fit-rheology",
            "--radius",
            "1e-3",
            "--length",
            "0.12",
            "--mu0",
            "1930",
            "--mu-inf",
            "2000",
            "--point",
            "1e-7:1e6",
            "--point",
            "4e-7:1.6e6",
        ],
        &["mu-inf", "2000"],
    );
}
