//! Fuzzing the scenario parser (proptest): mutations of a valid scenario — values replaced by
//! hostile ones, lines deleted, duplicated or truncated, bytes flipped — arbitrary text, and
//! random `--set` overrides. Loading and building (mesh + problem) must succeed or return an
//! error for the user (exit code 2), never panic.

use proptest::prelude::*;
use vertebrox::scenario::{build, load};

const GOOD: &str = r#"name = "fuzz"
mechanics = "rigid"
phases = "two-phase"
[mesh]
kind = "box"
cells = [3, 1, 1]
size_m = [0.02, 0.005, 0.005]
[skeleton]
lame_mu_pa = 28.2e9
lame_lambda_pa = 54.7e9
permeability_m2 = 2.1e-9
porosity = 0.92
[cement]
mu0_pa_s = 1930.0
mu_inf_pa_s = 1.93
lambda_s = 1.38
n = 0.3
upscaling = { model = "cannella" }
[resident]
mu0_pa_s = 1.0
[relative_permeability]
lambda_bc = 3.0
[injection]
rate_m3_per_s = 0.4e-6
volume_m3 = 0.02e-6
tag = "x_min"
[device]
plunger_diameter_m = 9.0e-3
cannula_inner_diameter_m = 2.39e-3
cannula_length_m = 0.12
[boundary]
outlet_tags = ["x_max"]
outlet_pressure_pa = 0.0
clamped_tags = ["x_max"]
[time]
dt_initial_s = 0.01
dt_max_s = 0.1
dt_min_s = 1e-8
[output]
fields = false
field_interval_s = 0.5
checkpoint_interval_s = 0.5
"#;

/// Values that stress types and ranges.
const HOSTILE: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.0",
    "-0.0",
    "1e308",
    "1e-320",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "\"\"",
    "\"x_max\"",
    "\"nope\"",
    "\"cannella\"",
    "true",
    "[]",
    "[0, 0, 0]",
    "[1, 1]",
    "[1e308, 1e308, 1e308]",
    "[2, 1, 1]",
    "{}",
    "{ model = \"average-viscosity\", r_char_m = -1 }",
    "{ model = \"capillary-bundle\", c = 0 }",
    "{ kind = \"gmsh\", file = \"/nonexistent.msh\" }",
    "{ kind = \"cylinder\", level = 9 }",
    "{ kind = \"cylinder\", level = 0, diameter_m = -1 }",
    "\"coupled\"",
    "\"single-phase\"",
    "\"mm-g-s\"",
    "1979-05-27T07:32:00Z",
];

const KEYS: &[&str] = &[
    "name",
    "units",
    "mechanics",
    "phases",
    "mesh",
    "mesh.kind",
    "mesh.cells",
    "mesh.size_m",
    "mesh.distortion",
    "mesh.seed",
    "skeleton.lame_mu_pa",
    "skeleton.lame_lambda_pa",
    "skeleton.permeability_m2",
    "skeleton.porosity",
    "cement.mu0_pa_s",
    "cement.mu_inf_pa_s",
    "cement.lambda_s",
    "cement.n",
    "cement.upscaling",
    "resident.mu0_pa_s",
    "resident.mu_inf_pa_s",
    "resident.upscaling",
    "relative_permeability.lambda_bc",
    "injection.rate_m3_per_s",
    "injection.volume_m3",
    "injection.tag",
    "device.plunger_diameter_m",
    "device.cannula_inner_diameter_m",
    "device.cannula_length_m",
    "boundary.outlet_tags",
    "boundary.outlet_pressure_pa",
    "boundary.clamped_tags",
    "time.dt_initial_s",
    "time.dt_max_s",
    "time.dt_min_s",
    "time.growth",
    "time.shrink",
    "time.max_retries",
    "newton.residual_tol",
    "newton.max_iterations",
    "output.fields",
    "output.field_interval_s",
    "output.checkpoint_interval_s",
    "unknown.key",
    "cement.unknown",
];

fn check_file_text(text: &str, overrides: &[String]) -> Result<(), TestCaseError> {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_scenario");
    std::fs::create_dir_all(&dir).unwrap();
    let n = std::sync::atomic::AtomicUsize::new(0);
    let path = dir.join(format!(
        "s-{:?}-{}.toml",
        std::thread::current().id(),
        n.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    std::fs::write(&path, text).unwrap();
    let r = load::load(path.to_str().unwrap(), overrides);
    match r {
        Ok(loaded) => {
            if let Err(e) = build::build(&loaded.scenario, Some(&dir)) {
                let e = load::in_file(e, &loaded.origin);
                prop_assert_eq!(e.exit_code(), 2, "build error must be bad input: {}", e);
                prop_assert!(e.to_string().contains(".toml"), "names the file: {}", e);
            }
        }
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "load error must be bad input: {}", e);
        }
    }
    Ok(())
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value of line k (after '=') with a hostile value.
    Value(usize, usize),
    DeleteLine(usize),
    DuplicateLine(usize),
    Byte(usize, u8),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        5 => (any::<usize>(), 0..HOSTILE.len()).prop_map(|(k, v)| Mutation::Value(k, v)),
        2 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), 32u8..127).prop_map(|(k, b)| Mutation::Byte(k, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    if text.split_whitespace().next().is_none() {
        return text.to_string(); // nothing left to mutate
    }
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    match *m {
        Mutation::Value(k, v) => {
            let with_value: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].contains('='))
                .collect();
            if with_value.is_empty() {
                return text.to_string();
            }
            let i = with_value[k % with_value.len()];
            let key = lines[i].split_once('=').unwrap().0.to_string();
            lines[i] = format!("{key}= {}", HOSTILE[v]);
        }
        Mutation::DeleteLine(k) => {
            let k = k % lines.len();
            lines.remove(k);
        }
        Mutation::DuplicateLine(k) => {
            let k = k % lines.len();
            let l = lines[k].clone();
            lines.insert(k, l);
        }
        Mutation::Byte(k, b) => {
            let mut bytes = text.as_bytes().to_vec();
            let k = k % bytes.len();
            bytes[k] = b;
            return String::from_utf8_lossy(&bytes).to_string();
        }
        Mutation::Truncate(k) => {
            let k = k % (text.len() + 1);
            return String::from_utf8_lossy(&text.as_bytes()[..k]).to_string();
        }
    }
    lines.join("\n") + "\n"
}

#[test]
fn the_unmutated_scenario_builds() {
    // Baseline: mutations start from a scenario that loads and builds.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_scenario_ok");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("good.toml");
    std::fs::write(&p, GOOD).unwrap();
    let l = load::load(p.to_str().unwrap(), &[]).unwrap();
    let b = build::build(&l.scenario, Some(&dir)).unwrap();
    assert_eq!(b.mesh.cells.len(), 3);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenarios_never_panic(ms in proptest::collection::vec(mutation(), 1..4)) {
        let mut text = GOOD.to_string();
        for m in &ms {
            text = apply(&text, m);
        }
        check_file_text(&text, &[])?;
    }

    #[test]
    fn random_overrides_never_panic(
        sets in proptest::collection::vec((0..KEYS.len(), 0..HOSTILE.len()), 1..4)
    ) {
        let overrides: Vec<String> = sets
            .iter()
            .map(|&(k, v)| format!("{}={}", KEYS[k], HOSTILE[v]))
            .collect();
        check_file_text(GOOD, &overrides)?;
    }

    #[test]
    fn arbitrary_text_never_panics(text in "([a-z_.\\[\\]]{0,12} ?= ?[-0-9a-z\\[\\]\",.{}= ]{0,24}\n){0,20}") {
        check_file_text(&text, &[])?;
    }

    #[test]
    fn arbitrary_unicode_never_panics(prefix in 0usize..800, junk in "\\PC{0,40}") {
        // Multi-byte characters spliced into the valid text (error positions must stay on
        // character boundaries).
        let cut = (0..=prefix.min(GOOD.len())).rev().find(|&i| GOOD.is_char_boundary(i)).unwrap();
        let text = format!("{}{junk}{}", &GOOD[..cut], &GOOD[cut..]);
        check_file_text(&text, &[])?;
    }

    #[test]
    fn arbitrary_override_syntax_never_panics(o in "[ -~]{0,30}") {
        check_file_text(GOOD, &[o])?;
    }
}
