//! The runs of the paper reproduction: which scenario, with which `--set` overrides, under
//! which id. The full set is the source paper's (docs/model.md §6–7, on the level-0 benchmark
//! cylinder); the quick set is a coarse 1D column (a 24-cell box, inlet face x_min, open face
//! x_max) that shows the same qualitative physics in seconds, for the test suite.

/// One run: a built-in scenario (or TOML path) plus `--set` overrides, stored under `id`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Folder name under `OUT/runs/`.
    pub id: String,
    /// Built-in scenario name or TOML path.
    pub scenario: String,
    /// `key=value` overrides in the `--set` syntax.
    pub overrides: Vec<String>,
}

impl RunSpec {
    fn new(id: impl Into<String>, scenario: &str, overrides: &[&str]) -> Self {
        RunSpec {
            id: id.into(),
            scenario: scenario.into(),
            overrides: overrides.iter().map(|s| s.to_string()).collect(),
        }
    }
    fn with(mut self, more: &[String]) -> Self {
        self.overrides.extend(more.iter().cloned());
        self
    }
}

/// The three upscaling models of the benchmark comparison, plus the two other kinematic
/// variants of the average viscosity (docs/rheology.md §4.2): (label, scenario, extra overrides).
pub fn benchmark_models() -> Vec<(&'static str, &'static str, Vec<String>)> {
    let av = |v: &str| {
        vec![format!(
            "cement.upscaling={{ model = \"average-viscosity\", r_char_m = 0.32e-3, variant = \"{v}\" }}"
        )]
    };
    vec![
        ("cannella", "foam-benchmark-cannella", vec![]),
        ("hirasaki-pope", "foam-benchmark-hirasaki-pope", vec![]),
        ("avg-a", "foam-benchmark", vec![]),
        ("avg-b", "foam-benchmark", av("b")),
        ("avg-c", "foam-benchmark", av("c")),
    ]
}

/// Newtonian marrow viscosities of the marrow study \[Pa s\] (source paper, Table 1).
pub const MARROW_NEWTONIAN_PA_S: [&str; 6] = ["1e3", "1e2", "1e1", "1", "1e-1", "1e-2"];
/// Carreau marrow zero-shear viscosities \[Pa s\] (μ_0/μ_∞ = 10, λ_rh = 10 s, n_rh = 0.5).
pub const MARROW_CARREAU_PA_S: [&str; 5] = ["1e3", "1e2", "1e1", "1", "1e-1"];
/// Brooks–Corey λ_bc values of the uniformity study (source: 0–10).
pub const LAMBDA_BC: [&str; 4] = ["0.1", "1", "3", "10"];
/// Vertebral permeabilities \[m²\] around the benchmark's 2.1e-9 (order of the literature range).
pub const PERMEABILITY_M2: [&str; 3] = ["5e-10", "2.1e-9", "1e-8"];
/// Vertebral porosities \[-\] around the benchmark's 0.92.
pub const POROSITY: [&str; 3] = ["0.75", "0.92", "0.95"];

fn q01() -> Vec<String> {
    vec![
        "injection.rate_m3_per_s=1e-7".into(),
        "time.dt_max_s=0.4".into(),
        "output.field_interval_s=2.0".into(),
    ]
}

/// μ_∞ = μ_0/10 of the Carreau marrow, spelled as the override is written.
fn carreau_inf(mu: &str) -> String {
    let inf = match mu {
        "1e3" => "100",
        "1e2" => "10",
        "1e1" => "1",
        "1" => "0.1",
        _ => "0.01",
    };
    format!("resident.mu_inf_pa_s={inf}")
}

/// Id of the base run of the bone-with-marrow sweeps (Newtonian marrow 1 Pa s, K = 2.1e-9 m²,
/// n^F = 0.92, λ_bc = 3): sweep points at the base value reuse it.
pub const MARROW_BASE_ID: &str = "marrow-newtonian-mu1";

/// Id of a sweep point (`kind`: perm, poro, lbc), the base run at the base value.
pub fn sweep_id(kind: &str, value: &str) -> String {
    match (kind, value) {
        ("perm", "2.1e-9") | ("poro", "0.92") | ("lbc", "3") => MARROW_BASE_ID.into(),
        _ => format!("sweep-{kind}-{value}"),
    }
}

/// Id of a λ_bc-study run for marrow `mu` (1e3 or 1e-5 Pa s); λ_bc = 3 with 1e3 Pa s is the
/// marrow-study run.
pub fn lbc_id(mu: &str, l: &str) -> String {
    if mu == "1e3" && l == "3" {
        "marrow-newtonian-mu1e3".into()
    } else {
        format!("lbc-mu{mu}-l{l}")
    }
}

/// The full run set on the benchmark cylinder. Rigid skeleton everywhere except the two
/// `coupled-*` runs (the source reports displacements of 1e-10–1e-9 m, so the flow does not
/// feel the skeleton; the coupled runs check that claim).
pub fn full() -> Vec<RunSpec> {
    let rigid = "mechanics=rigid";
    let mut v = Vec::new();
    for (rate, extra) in [("q04", vec![]), ("q01", q01())] {
        for (label, sc, m) in benchmark_models() {
            v.push(
                RunSpec::new(format!("bench-{rate}-{label}"), sc, &[rigid])
                    .with(&extra)
                    .with(&m),
            );
        }
    }
    for mu in MARROW_NEWTONIAN_PA_S {
        v.push(RunSpec::new(
            format!("marrow-newtonian-mu{mu}"),
            "vertebra-marrow",
            &[rigid, &format!("resident.mu0_pa_s={mu}")],
        ));
    }
    for mu in MARROW_CARREAU_PA_S {
        v.push(RunSpec::new(
            format!("marrow-carreau-mu{mu}"),
            "vertebra-marrow-carreau",
            &[rigid, &format!("resident.mu0_pa_s={mu}"), &carreau_inf(mu)],
        ));
    }
    for (mu, tag) in [("1e3", "1e3"), ("1e-5", "1e-5")] {
        for l in LAMBDA_BC {
            if lbc_id(mu, l) != format!("lbc-mu{tag}-l{l}") {
                continue;
            }
            v.push(RunSpec::new(
                format!("lbc-mu{tag}-l{l}"),
                "vertebra-marrow",
                &[
                    rigid,
                    &format!("resident.mu0_pa_s={mu}"),
                    &format!("relative_permeability.lambda_bc={l}"),
                ],
            ));
        }
    }
    for k in PERMEABILITY_M2 {
        if sweep_id("perm", k) == MARROW_BASE_ID {
            continue;
        }
        v.push(RunSpec::new(
            format!("sweep-perm-{k}"),
            "vertebra-marrow",
            &[rigid, &format!("skeleton.permeability_m2={k}")],
        ));
    }
    for n in POROSITY {
        if sweep_id("poro", n) == MARROW_BASE_ID {
            continue;
        }
        v.push(RunSpec::new(
            format!("sweep-poro-{n}"),
            "vertebra-marrow",
            &[rigid, &format!("skeleton.porosity={n}")],
        ));
    }
    for l in LAMBDA_BC {
        if sweep_id("lbc", l) == MARROW_BASE_ID {
            continue;
        }
        v.push(RunSpec::new(
            format!("sweep-lbc-{l}"),
            "vertebra-marrow",
            &[rigid, &format!("relative_permeability.lambda_bc={l}")],
        ));
    }
    // The coupled checks inject 0.2 ml (the first 0.5 s): a coupled 2 ml run costs about ten
    // minutes on the development machine, and the displacement is largest where the pressure
    // gradient is, at the tip, from the first steps on.
    v.push(RunSpec::new(
        "coupled-bench-q04-cannella",
        "foam-benchmark-cannella",
        &["injection.volume_m3=2e-7"],
    ));
    v.push(RunSpec::new(
        "coupled-marrow-newtonian-mu1",
        "vertebra-marrow",
        &["injection.volume_m3=2e-7"],
    ));
    v
}

/// Overrides turning a cylinder scenario into the quick 1D column: 24 × 1 × 1 cells over
/// 30 × 10 × 10 mm, cement injected through the face x_min, face x_max open (p = 0) and
/// clamped, 1 ml injected (36 % of the column's pore volume at n^F = 0.92), fields at the end.
pub fn column() -> Vec<String> {
    vec![
        "mesh={ kind = \"box\", cells = [24, 1, 1], size_m = [0.03, 0.01, 0.01] }".into(),
        "injection.tag=x_min".into(),
        "boundary.outlet_tags=[\"x_max\"]".into(),
        "boundary.clamped_tags=[\"x_max\"]".into(),
        "injection.volume_m3=1e-6".into(),
    ]
}

/// The quick run set (1D column, rigid skeleton except the one short coupled run): every
/// upscaling model at both rates, marrow 1e3 and 1e-2 Pa s.
pub fn quick() -> Vec<RunSpec> {
    let rigid = "mechanics=rigid";
    let col = column();
    let mut v = Vec::new();
    for (rate, extra) in [("q04", vec![]), ("q01", q01())] {
        for (label, sc, m) in benchmark_models() {
            v.push(
                RunSpec::new(format!("bench-{rate}-{label}"), sc, &[rigid])
                    .with(&col)
                    .with(&extra)
                    .with(&m),
            );
        }
    }
    for mu in ["1e3", "1e-2"] {
        v.push(
            RunSpec::new(
                format!("marrow-newtonian-mu{mu}"),
                "vertebra-marrow",
                &[rigid, &format!("resident.mu0_pa_s={mu}")],
            )
            .with(&col),
        );
    }
    v.push(
        RunSpec::new("coupled-bench-q04-cannella", "foam-benchmark-cannella", &[])
            .with(&col)
            .with(&["injection.volume_m3=2e-7".to_string()]),
    );
    v
}
