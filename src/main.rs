//! The `vertebrox` command line; all logic lives in the library (`vertebrox::cli`).

fn main() -> std::process::ExitCode {
    vertebrox::cli::main()
}
