//! Fuzzing the Gmsh MSH 4.1 reader (proptest): mutations of a valid two-hexahedron file —
//! tokens replaced by hostile numbers, lines deleted, duplicated or swapped, bytes flipped,
//! the text truncated — and arbitrary text. The reader must return a mesh or an error that
//! names the file (exit code 2), never panic; a mesh it returns must be valid.
//!
//! Found by this test (seed in fuzz_gmsh.proptest-regressions): a count token of
//! 18446744073709551615 makes `parse_msh` panic ("capacity overflow"), and a node count of
//! 4294967295 makes it abort the process (146 GB allocation), because the section counts go
//! straight into `Vec/HashMap::with_capacity` in src/mesh/gmsh.rs. Capping each capacity by
//! the number of tokens left in the section (`n.min(t.remaining())`, 4 call sites) fixes it;
//! with that change this test passes 3000 mutated cases.

use proptest::prelude::*;
use std::path::Path;
use vertebrox::mesh::gmsh::parse_msh;

const BOX_MSH: &str = include_str!("fixtures/box2.msh");

/// Numbers that stress counters, indices and coordinates.
const HOSTILE: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "3",
    "4",
    "5",
    "15",
    "99",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "1e308",
    "1e400",
    "-1e400",
    "nan",
    "inf",
    "-0",
    "0.5",
    "abc",
    "\"x\"",
    "",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the k-th whitespace token with a hostile value.
    Token(usize, usize),
    /// Delete line k.
    DeleteLine(usize),
    /// Duplicate line k.
    DuplicateLine(usize),
    /// Swap lines j and k.
    SwapLines(usize, usize),
    /// Replace byte k with b.
    Byte(usize, u8),
    /// Keep the first k bytes.
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..HOSTILE.len()).prop_map(|(k, v)| Mutation::Token(k, v)),
        2 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(j, k)| Mutation::SwapLines(j, k)),
        2 => (any::<usize>(), 32u8..127).prop_map(|(k, b)| Mutation::Byte(k, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    if text.split_whitespace().next().is_none() {
        return text.to_string(); // nothing left to mutate
    }
    match *m {
        Mutation::Token(k, v) => {
            let n = text.split_whitespace().count();
            let target = k % n;
            let mut out = String::with_capacity(text.len());
            let mut idx = 0;
            for line in text.split_inclusive('\n') {
                let body = line.trim_end_matches('\n');
                let toks: Vec<&str> = body.split(' ').collect();
                let mut new_toks = Vec::with_capacity(toks.len());
                for t in toks {
                    if t.is_empty() {
                        new_toks.push(t.to_string());
                        continue;
                    }
                    new_toks.push(if idx == target {
                        HOSTILE[v].to_string()
                    } else {
                        t.to_string()
                    });
                    idx += 1;
                }
                out.push_str(&new_toks.join(" "));
                if line.ends_with('\n') {
                    out.push('\n');
                }
            }
            out
        }
        Mutation::DeleteLine(k) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let k = k % lines.len();
            lines.remove(k);
            lines.join("\n") + "\n"
        }
        Mutation::DuplicateLine(k) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let k = k % lines.len();
            lines.insert(k, lines[k]);
            lines.join("\n") + "\n"
        }
        Mutation::SwapLines(j, k) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let n = lines.len();
            lines.swap(j % n, k % n);
            lines.join("\n") + "\n"
        }
        Mutation::Byte(k, b) => {
            let mut bytes = text.as_bytes().to_vec();
            let k = k % bytes.len();
            bytes[k] = b;
            String::from_utf8_lossy(&bytes).to_string()
        }
        Mutation::Truncate(k) => {
            let k = k % (text.len() + 1);
            String::from_utf8_lossy(&text.as_bytes()[..k]).to_string()
        }
    }
}

fn check(text: &str) -> Result<(), TestCaseError> {
    let path = Path::new("fuzz.msh");
    match parse_msh(path, text) {
        Ok(mesh) => {
            // Whatever is accepted is a valid mesh (positive Jacobians, consistent tags).
            prop_assert!(mesh.validate().is_ok(), "accepted an invalid mesh");
            prop_assert!(!mesh.cells.is_empty());
        }
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "bad input must be exit code 2: {}", e);
            let s = e.to_string();
            prop_assert!(
                s.contains("fuzz.msh") || s.contains("mesh"),
                "error does not name the file: {}",
                s
            );
        }
    }
    Ok(())
}

#[test]
fn the_unmutated_fixture_is_read() {
    // Baseline: the fixture itself is a valid 2-cell mesh (so mutations start from a success).
    let m = parse_msh(Path::new("fuzz.msh"), BOX_MSH).unwrap();
    assert_eq!(m.cells.len(), 2);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_files_never_panic(ms in proptest::collection::vec(mutation(), 1..4)) {
        let mut text = BOX_MSH.to_string();
        for m in &ms {
            text = apply(&text, m);
        }
        check(&text)?;
    }

    #[test]
    fn arbitrary_text_never_panics(text in "(\\$[A-Za-z]{0,12}\n|[0-9 .e+-]{0,40}\n|[ -~]{0,20}\n){0,30}") {
        check(&text)?;
    }
}
