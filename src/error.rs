//! One error type for the whole crate, with the context a user needs to fix the input.
//!
//! Exit codes (see [`Error::exit_code`]): 2 for anything the user gave us (parameters, files,
//! scenario keys), 1 for a computation that could not be completed (Newton or time-step failure).

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong in vertebrox, each variant carrying its context.
#[derive(Debug)]
pub enum Error {
    /// A parameter outside its allowed range: names the parameter, the value and the range.
    InvalidParameter {
        /// Parameter name as the user spells it (CLI flag or scenario key), e.g. `--mu-inf`.
        name: String,
        /// The offending value, as given.
        value: String,
        /// What was expected, e.g. `a number in (0, 1)`.
        expected: String,
    },
    /// Malformed input file: names the file, the place in it (section, line, key) and the problem.
    Input {
        /// File that was being read.
        file: PathBuf,
        /// Where in the file: `line 12`, `section $Elements, line 40`, `key fluid.mu0`.
        location: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// An operating-system I/O failure on a path.
    Io {
        /// Path involved.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A geometric defect of a mesh (inverted or degenerate cell, unknown tag).
    Mesh {
        /// What is wrong, naming the cell, vertex or tag.
        message: String,
    },
    /// A numerical algorithm that could not finish: names the algorithm, where (step, time) and why.
    Numerical {
        /// Algorithm or stage, e.g. `Newton`, `sparse LU`, `flux closure`.
        context: String,
        /// What failed and how far it got.
        message: String,
    },
}

impl Error {
    /// Convenience constructor for [`Error::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// Convenience constructor for [`Error::Numerical`].
    pub fn numerical(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Numerical {
            context: context.into(),
            message: message.into(),
        }
    }

    /// Process exit code: 2 for bad input, 1 for a failed computation.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Numerical { .. } => 1,
            _ => 2,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter {
                name,
                value,
                expected,
            } => {
                write!(f, "invalid value for {name}: {value} (expected {expected})")
            }
            Error::Input {
                file,
                location,
                message,
            } => {
                write!(f, "{}: {location}: {message}", file.display())
            }
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Mesh { message } => write!(f, "mesh error: {message}"),
            Error::Numerical { context, message } => write!(f, "{context} failed: {message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, Error>;
