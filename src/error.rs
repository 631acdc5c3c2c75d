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

/// The error of the lowest-numbered failing item of a parallel map, in whatever order the
/// threads meet the failures, so that the error reported does not depend on the number of
/// threads. Lets a parallel map write its results in place into the final vector (a
/// placeholder where an item fails) instead of collecting a vector of `Result`s and copying
/// it: at 262 144 cells the box geometry's 2.8 KB per cell would make that two extra passes
/// over 0.7 GB.
#[derive(Debug, Default)]
pub struct FirstError(std::sync::Mutex<Option<(usize, Error)>>);

impl FirstError {
    /// Keep `error` of item `item` if no lower item has failed.
    pub fn record(&self, item: usize, error: Error) {
        let mut first = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let lower = match first.as_ref() {
            None => true,
            Some((k, _)) => item < *k,
        };
        if lower {
            *first = Some((item, error));
        }
    }

    /// Ok when no item failed, else the error of the lowest failing item.
    pub fn into_result(self) -> Result<()> {
        match self.0.into_inner().unwrap_or_else(|p| p.into_inner()) {
            None => Ok(()),
            Some((_, e)) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever order the failures are recorded in, the lowest item's error is returned.
    #[test]
    fn first_error_keeps_the_lowest_item() {
        let first = FirstError::default();
        for k in [7, 3, 9, 3, 5] {
            first.record(k, Error::numerical("item", format!("{k}")));
        }
        let e = first.into_result().unwrap_err();
        assert_eq!(e.to_string(), "item failed: 3");
        assert!(FirstError::default().into_result().is_ok());
    }
}
