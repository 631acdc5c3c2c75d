//! Built-in scenarios: the TOML files of `scenarios/` embedded in the binary.

/// (name, one-line description, TOML text) of every built-in scenario.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "foam-benchmark",
        include_str!("../../scenarios/foam-benchmark.toml"),
    ),
    (
        "foam-benchmark-q01",
        include_str!("../../scenarios/foam-benchmark-q01.toml"),
    ),
    (
        "foam-benchmark-cannella",
        include_str!("../../scenarios/foam-benchmark-cannella.toml"),
    ),
    (
        "foam-benchmark-hirasaki-pope",
        include_str!("../../scenarios/foam-benchmark-hirasaki-pope.toml"),
    ),
    (
        "vertebra-marrow",
        include_str!("../../scenarios/vertebra-marrow.toml"),
    ),
    (
        "vertebra-marrow-carreau",
        include_str!("../../scenarios/vertebra-marrow-carreau.toml"),
    ),
];

/// The default scenario of `vertebrox run`.
pub const DEFAULT: &str = "foam-benchmark";

/// TOML text of the built-in scenario `name`.
pub fn text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
