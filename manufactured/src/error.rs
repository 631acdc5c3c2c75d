//! Error type of the crate: bad parameters name the parameter, the value and what was expected;
//! numerical failures name the algorithm and how far it got.

use std::fmt;

/// Everything that can go wrong when evaluating an exact solution.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter outside its allowed range.
    InvalidParameter {
        /// Parameter name as spelled in the struct, e.g. `mu_0_pa_s`.
        name: String,
        /// The offending value.
        value: String,
        /// What was expected, e.g. `a finite number > 0`.
        expected: String,
    },
    /// A scalar root or series that could not be completed.
    Numerical {
        /// Algorithm, e.g. `flux closure`, `Buckley-Leverett hull`.
        context: String,
        /// What failed and how far it got.
        message: String,
    },
}

impl Error {
    /// Constructor for [`Error::InvalidParameter`].
    pub fn invalid(name: &str, value: impl fmt::Display, expected: &str) -> Self {
        Error::InvalidParameter {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// Constructor for [`Error::Numerical`].
    pub fn numerical(context: &str, message: impl Into<String>) -> Self {
        Error::Numerical {
            context: context.to_string(),
            message: message.into(),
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
            } => write!(f, "invalid parameter {name} = {value}: expected {expected}"),
            Error::Numerical { context, message } => write!(f, "{context}: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks `value` is finite and `> 0`.
pub(crate) fn positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "a finite number > 0"))
    }
}

/// Checks `value` is finite and `>= 0`.
pub(crate) fn non_negative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "a finite number >= 0"))
    }
}

/// Checks `value` is finite and lies in the open interval `(lo, hi)`.
pub(crate) fn in_open(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value > lo && value < hi {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            value,
            &format!("a number in ({lo}, {hi})"),
        ))
    }
}
