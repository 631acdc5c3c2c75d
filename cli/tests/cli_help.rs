//! The subcommands with a long help show it with `--help`: their `Args` doc comments carry the
//! files written, exit codes and examples, and a doc comment on the subcommand variant would
//! silently replace them, which this test would catch. `-h` and the
//! command list show the one-line summary only.

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: exit {:?}",
        out.status.code()
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn long_help_of_every_report_command_is_shown() {
    let list = help(&["--help"]);
    // (subcommand, its summary line, a phrase only its long help has)
    for (cmd, summary, detail) in [
        ("run", "Run a scenario: a built-in name", "--resume DIR"),
        (
            "stress",
            "Run the numerical stress matrix",
            "Writes DIR/stress.json",
        ),
        ("verify", "Run verification cases", "writes DIR/<case>.json"),
        (
            "paper",
            "Reproduce the source paper",
            "Writes `OUT/runs/<id>/`",
        ),
        (
            "performance",
            "Measure the performance report",
            "Writes DIR/performance.json",
        ),
    ] {
        let long = help(&[cmd, "--help"]);
        assert!(long.starts_with(summary), "{cmd} --help:\n{long}");
        assert!(
            long.contains(detail),
            "{cmd} --help lacks {detail:?}:\n{long}"
        );
        assert!(
            long.contains("Examples:"),
            "{cmd} --help lacks its examples:\n{long}"
        );
        let short = help(&[cmd, "-h"]);
        assert!(
            short.starts_with(summary) && !short.contains(detail),
            "{cmd} -h:\n{short}"
        );
        let line = list
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{cmd} ")))
            .unwrap_or_else(|| panic!("{cmd} not in the command list:\n{list}"));
        assert!(line.contains(summary), "{line}");
    }
}
