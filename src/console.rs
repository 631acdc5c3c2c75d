//! Printing to stdout and stderr that survives a closed pipe.
//!
//! `println!` and `eprintln!` panic when the reader of the stream has gone away
//! (`vertebrox run 2>&1 | head`: Rust ignores SIGPIPE, so the write fails with EPIPE, and the
//! run used to die with exit code 101 and leave no results). A run must not die of its log:
//! these macros write and drop any error, so the computation finishes, writes its result files
//! (atomically, as always) and exits with its own status.
//!
//! `outln!`/`out!` write to stdout, `logln!`/`log!` to stderr, with the syntax of `println!`.

use std::io::Write;

/// Write to stdout, ignoring errors (see the module docs).
#[doc(hidden)]
pub fn write_out(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stdout().write_fmt(args);
}

/// Write to stderr, ignoring errors (see the module docs).
#[doc(hidden)]
pub fn write_log(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stderr().write_fmt(args);
}

/// `println!` that survives a closed stdout.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::console::write_out(format_args!("\n"))
    };
    ($($t:tt)*) => {
        $crate::console::write_out(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` that survives a closed stdout.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::console::write_out(format_args!($($t)*))
    };
}

/// `eprintln!` that survives a closed stderr.
#[macro_export]
macro_rules! logln {
    () => {
        $crate::console::write_log(format_args!("\n"))
    };
    ($($t:tt)*) => {
        $crate::console::write_log(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `eprint!` that survives a closed stderr.
#[macro_export]
macro_rules! log {
    ($($t:tt)*) => {
        $crate::console::write_log(format_args!($($t)*))
    };
}
