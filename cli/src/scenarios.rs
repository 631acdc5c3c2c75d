//! `vertebrox scenarios`: list the built-in scenarios or print one.

use vertebrox::error::{Error, Result};
use vertebrox::scenario::{builtin, load};

/// List the built-in scenarios (name and description), or print one's TOML with --show.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the TOML of this built-in scenario (a starting point for your own file).
    #[arg(long, value_name = "NAME")]
    pub show: Option<String>,
}

/// Run the subcommand.
pub fn run(args: &Args) -> Result<()> {
    if let Some(name) = &args.show {
        let text = builtin::text(name).ok_or_else(|| {
            let names: Vec<&str> = builtin::BUILTIN.iter().map(|(n, _)| *n).collect();
            Error::invalid("--show", name, format!("one of {}", names.join(", ")))
        })?;
        out!("{text}");
        return Ok(());
    }
    for (name, _) in builtin::BUILTIN {
        let sc = load::load(name, &[])?.scenario;
        let default = if *name == builtin::DEFAULT {
            " (default)"
        } else {
            ""
        };
        outln!("{name:30} {}{default}", sc.description);
    }
    Ok(())
}
