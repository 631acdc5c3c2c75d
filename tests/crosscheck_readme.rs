//! verification/README.md is generated from the cross-check reports: rendered on every run
//! into target/crosscheck/README.md; `VERTEBROX_RECORD_README=1` writes the committed file.

use std::path::Path;
use vertebrox::verification::crosscheck::{readme, run_case, CASES};

#[test]
fn readme_is_generated_from_the_cross_checks() {
    let reports: Vec<_> = CASES
        .iter()
        .map(|c| {
            run_case(c, true, &std::env::temp_dir())
                .expect("a cross-check case")
                .unwrap_or_else(|e| panic!("{c}: {e}"))
        })
        .collect();
    let text = readme::render(&reports, &readme::machine());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("target/crosscheck");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("README.md"), &text).unwrap();
    let committed_path = root.join("verification/README.md");
    if std::env::var("VERTEBROX_RECORD_README").is_ok_and(|v| v == "1") {
        std::fs::write(&committed_path, &text).unwrap();
    }
    for r in &reports {
        assert!(r.pass, "{}: {:?}", r.case, r.failures);
        for key in [
            "max_rel_difference",
            "reference_wall_seconds",
            "vertebrox_wall_seconds",
        ] {
            assert!(r.extra.contains_key(key), "{}: no {key}", r.case);
        }
    }
    // The committed file is this renderer's output and covers every case.
    let committed = std::fs::read_to_string(&committed_path).unwrap();
    assert!(
        committed.starts_with(readme::HEADER),
        "verification/README.md not generated"
    );
    for c in CASES {
        assert!(
            committed.contains(&format!("## `{c}` — pass")),
            "README lacks {c}"
        );
    }
}
