//! The library's errors as Python exceptions: the one place where `boundwatch::Error` crosses
//! the boundary.
//!
//! - `Error::Invalid` / `Error::Parse` → [`InputError`] (a `ValueError`) whose message starts with
//!   the file and key path; its `at` and `problem` attributes hold the two parts.
//! - `Error::Design` → [`DesignError`] (a `ValueError`) with the failed `condition`.
//! - `Error::Io` → `OSError` built from the errno, so Python picks the subclass
//!   (`FileNotFoundError`, `PermissionError`, …), with `filename` set to the path.

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    boundwatch,
    InputError,
    PyValueError,
    "A user input (system file, network file, argument) is invalid; the message starts with where \
     (file and key path, or argument name). Attributes: `at`, `problem`."
);
pyo3::create_exception!(
    boundwatch,
    DesignError,
    PyValueError,
    "The observer gain could not be designed or verified. Attribute: `condition`."
);

/// The Python exception for a library error.
pub fn to_py(error: boundwatch::Error) -> PyErr {
    use boundwatch::Error;
    let message = error.to_string();
    Python::attach(|py| match error {
        Error::Invalid { at, problem } | Error::Parse { at, problem } => {
            let err = InputError::new_err(message);
            set_attrs(py, &err, &[("at", at), ("problem", problem)]);
            err
        }
        Error::Design(outcome) => {
            let err = DesignError::new_err(message);
            set_attrs(py, &err, &[("condition", outcome.to_string())]);
            err
        }
        Error::Io { path, source } => match source.raw_os_error() {
            // OSError(errno, strerror, filename): Python chooses the subclass from the errno
            Some(code) => PyOSError::new_err((code, source.to_string(), path)),
            None => PyOSError::new_err(message),
        },
    })
}

fn set_attrs(py: Python<'_>, err: &PyErr, attrs: &[(&str, String)]) {
    let value = err.value(py);
    for (name, text) in attrs {
        // an exception instance accepts new attributes; failing to add one only loses detail
        let _ = value.setattr(*name, text);
    }
}

/// `Result<T, E>` → `PyResult<T>` for the library's errors (`boundwatch::Error` and the lower
/// layers' errors it wraps).
pub trait IntoPyResult<T> {
    /// Converts the error with [`to_py`].
    fn py(self) -> PyResult<T>;
}

impl<T, E: Into<boundwatch::Error>> IntoPyResult<T> for Result<T, E> {
    fn py(self) -> PyResult<T> {
        self.map_err(|e| to_py(e.into()))
    }
}

/// An [`InputError`] for a binding argument (its shape or type), named like the library's.
pub fn invalid(at: &str, problem: impl Into<String>) -> PyErr {
    to_py(boundwatch::Error::invalid(at, problem))
}
