//! Validation of user input, the lowest layer: the input error every layer below the design
//! returns, and the checks they share. The crate's `Error` (above the design) wraps it.

use alloc::format;
use alloc::string::String;
use thiserror::Error;

/// A user input is wrong: a value, a file's content, or the file itself. Every variant names
/// what was wrong and where.
#[derive(Debug, Error)]
pub enum InputError {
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
}

impl InputError {
    /// A validation error at key path `at`.
    pub fn invalid(at: impl Into<String>, problem: impl Into<String>) -> Self {
        InputError::Invalid { at: at.into(), problem: problem.into() }
    }
    /// A parse error in `at`.
    pub fn parse(at: impl Into<String>, problem: impl Into<String>) -> Self {
        InputError::Parse { at: at.into(), problem: problem.into() }
    }
    /// An I/O error on `path`.
    #[cfg(feature = "std")]
    pub fn io(path: impl Into<String>, source: std::io::Error) -> Self {
        InputError::Io { path: path.into(), source }
    }
}

/// The result of the layers below the design.
pub type Result<T> = core::result::Result<T, InputError>;

/// Whether every entry is finite (neither ±∞ nor NaN): no entry has the all-ones exponent.
/// Branch-free; an integer reduction, so the compiler may vectorise and reorder it.
#[inline(always)]
pub fn all_finite(x: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    x.iter().fold(0u64, |any, v| any | ((v.to_bits() & EXPONENT == EXPONENT) as u64)) == 0
}

/// Checks that every entry of `values` is finite; `at` names the field.
#[inline]
pub fn check_finite(at: &str, values: &[f64]) -> Result<()> {
    // the valid case branch-free (it runs on every observer step), the error named after
    if all_finite(values) {
        return Ok(());
    }
    not_finite(at, values)
}

/// The first entry of `values` that is not finite, named `at[i]` (none: Ok).
#[cold]
fn not_finite(at: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(InputError::invalid(format!("{at}[{i}]"), format!("must be finite, got {}", values[i]))),
    }
}

/// Checks `lower ≤ upper` elementwise, both finite and of length `len`.
#[inline]
pub fn check_box(at: &str, lower: &[f64], upper: &[f64], len: usize) -> Result<()> {
    let ordered = |lower: &[f64], upper: &[f64]| lower.iter().zip(upper).fold(true, |ok, (l, u)| ok & (l <= u));
    if lower.len() == len && upper.len() == len && all_finite(lower) && all_finite(upper) && ordered(lower, upper) {
        return Ok(());
    }
    box_error(at, lower, upper, len)
}

/// The first problem of a box that [`check_box`] rejects, named.
#[cold]
fn box_error(at: &str, lower: &[f64], upper: &[f64], len: usize) -> Result<()> {
    if lower.len() != len {
        return Err(InputError::invalid(format!("{at}.lower"), format!("has {} entries, expected {len}", lower.len())));
    }
    if upper.len() != len {
        return Err(InputError::invalid(format!("{at}.upper"), format!("has {} entries, expected {len}", upper.len())));
    }
    not_finite(&format!("{at}.lower"), lower)?;
    not_finite(&format!("{at}.upper"), upper)?;
    match lower.iter().zip(upper).position(|(l, u)| l > u) {
        None => Ok(()),
        Some(i) => Err(InputError::invalid(
            format!("{at}[{i}]"),
            format!("lower bound {} exceeds upper bound {}", lower[i], upper[i]),
        )),
    }
}
