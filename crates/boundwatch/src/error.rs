//! The crate's error: the errors of the layers below, wrapped. Every variant names what was
//! wrong and where.
//!
//! The layers below the design return [`crate::check::InputError`]; the design returns
//! [`crate::design::Failure`] (an input error or a [`DesignError`]); everything above them
//! returns this [`Error`](enum@Error), which converts from both without losing a case or
//! changing a message.

use crate::check::InputError;
use crate::design::{DesignError, Failure};
use alloc::string::String;
use thiserror::Error;

/// The one error type of the library's upper layers (observer, monitor, shield, runtime,
/// configuration, scenarios) and of its users.
#[derive(Debug, Error)]
pub enum Error {
    /// A value given by the user is invalid; `at` is the key path or argument name.
    #[error("{at}: {problem}")]
    Invalid {
        /// The key path or argument.
        at: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A file could not be parsed; `at` names the file (and line or key where known).
    #[error("{at}: {problem}")]
    Parse {
        /// The file (and line or key where known).
        at: String,
        /// The parser's message.
        problem: String,
    },
    /// A file could not be read or written.
    #[cfg(feature = "std")]
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The gain design (or the verification of a gain) failed; the typed outcome says why.
    #[error("design failed: {0}")]
    Design(#[from] DesignError),
}

impl Error {
    /// A validation error at key path `at`.
    pub fn invalid(at: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Invalid { at: at.into(), problem: problem.into() }
    }
    /// A parse error in `at`.
    pub fn parse(at: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::Parse { at: at.into(), problem: problem.into() }
    }
    /// An I/O error on `path`.
    #[cfg(feature = "std")]
    pub fn io(path: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

impl From<InputError> for Error {
    fn from(error: InputError) -> Self {
        match error {
            InputError::Invalid { at, problem } => Error::Invalid { at, problem },
            InputError::Parse { at, problem } => Error::Parse { at, problem },
            #[cfg(feature = "std")]
            InputError::Io { path, source } => Error::Io { path, source },
        }
    }
}

impl From<Failure> for Error {
    fn from(failure: Failure) -> Self {
        match failure {
            Failure::Input(error) => error.into(),
            Failure::Design(outcome) => Error::Design(outcome),
        }
    }
}

/// The library's result type.
pub type Result<T> = core::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    /// Wrapping keeps the case and the message of every lower error.
    #[test]
    fn wrapping_keeps_the_case_and_the_message() {
        let lower = [
            InputError::invalid("bounds.w", "must be finite"),
            InputError::parse("net.json", "expected value at line 1"),
            InputError::io("missing.onnx", std::io::Error::from(std::io::ErrorKind::NotFound)),
        ];
        for error in lower {
            let message = error.to_string();
            let kind = std::mem::discriminant(&error);
            let wrapped = Error::from(error);
            assert_eq!(wrapped.to_string(), message);
            let same = match (&wrapped, kind) {
                (Error::Invalid { .. }, k) => k == std::mem::discriminant(&InputError::invalid("", "")),
                (Error::Parse { .. }, k) => k == std::mem::discriminant(&InputError::parse("", "")),
                (Error::Io { .. }, k) => {
                    k == std::mem::discriminant(&InputError::io("", std::io::Error::from(std::io::ErrorKind::Other)))
                }
                (Error::Design(_), _) => false,
            };
            assert!(same, "{wrapped:?}");
        }
        let outcome = DesignError::Setup("the LP: bad data".into());
        let failure = Failure::from(outcome.clone());
        let message = failure.to_string();
        assert_eq!(message, "design failed: the solver could not be set up: the LP: bad data");
        match Error::from(failure) {
            e @ Error::Design(_) => assert_eq!(e.to_string(), message),
            other => panic!("{other:?}"),
        }
        let input = Failure::invalid("design.margin", "must be finite and ≥ 0, got NaN");
        let message = input.to_string();
        match Error::from(input) {
            e @ Error::Invalid { .. } => assert_eq!(e.to_string(), message),
            other => panic!("{other:?}"),
        }
    }
}
