//! (in progress)

/// Command-line arguments (in progress).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the subcommand (in progress).
pub fn run(_args: &Args) -> crate::error::Result<()> {
    Err(crate::error::Error::numerical(
        "command",
        "not implemented yet",
    ))
}
