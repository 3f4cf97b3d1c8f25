//! Observer gain design and the checks every gain passes before it is used.
//!
//! Two design methods produce a candidate L: Theorem 4 as a conic program (`hinf.rs`) and the
//! positive-systems LP of docs/method.md §8.4 (`lp.rs`); a user's fixed gain is the third source. Every
//! candidate goes through [`Gain::verify`] (`verify.rs`): A − L C ≥ 0 up to round-off and a
//! rigorous upper bound < 1 on its spectral radius (`spectral.rs`). Failures are typed
//! ([`DesignError`], inside a [`Failure`]): a true infeasibility names its constraint and comes
//! with a checked certificate, a solver breakdown (a numerical failure) its status. Implicit equalities of
//! (9b) are eliminated before either solver runs (`presolve.rs`), and Theorem 4 falls back to
//! its other formulation and to the LP before it fails.
//!
//! Without `std` only the verification (`verify.rs`, `spectral.rs`'s certified bound) and the
//! typed outcomes are compiled: a gain designed elsewhere is verified on the device's model.

#[cfg(feature = "std")]
mod attempt;
#[cfg(feature = "std")]
mod hinf;
#[cfg(feature = "std")]
mod lp;
mod outcome;
#[cfg(feature = "std")]
mod presolve;
#[cfg(feature = "std")]
mod scaling;
mod spectral;
mod verify;
#[cfg(feature = "std")]
mod width;

#[cfg(feature = "std")]
pub use hinf::{design_hinf, Formulation, HinfSettings};
#[cfg(feature = "std")]
pub use lp::{design_lp, LpSettings};
pub use outcome::{Check, Constraint, DesignError, SolveRecord, SolveStatus};
#[cfg(feature = "std")]
pub use spectral::spectral_radius;
pub use spectral::{positive_hinf_gain, spectral_radius_bound, SpectralBound, MAX_POWER_ITERATIONS};
pub use verify::{Gain, GainReport, NEGATIVE_TOLERANCE};
#[cfg(feature = "std")]
pub use width::{design_width, steady_width, SteadyWidth, WidthGain, WidthSettings};

use crate::check::InputError;
#[cfg(feature = "std")]
use crate::system::Model;
use alloc::string::String;
#[cfg(feature = "std")]
use nalgebra::DMatrix;

/// Why a design, or the verification of a gain, failed: an input it was given is invalid, or
/// the design's typed outcome. The crate's `Error` holds the same two cases (`Invalid`, `Parse`
/// or `Io` for the first, `Design` for the second) and converts from this losslessly; the
/// messages are the same.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// A matrix, a setting or a report is invalid; the error names it.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The design failed, or a gain failed verification; the typed outcome says why.
    #[error("design failed: {0}")]
    Design(#[from] DesignError),
}

impl Failure {
    /// A validation error at key path `at`.
    pub fn invalid(at: impl Into<String>, problem: impl Into<String>) -> Self {
        Failure::Input(InputError::invalid(at, problem))
    }
}

/// The result of the design layer.
pub type Result<T> = core::result::Result<T, Failure>;

/// How the gain is obtained.
#[cfg(feature = "std")]
#[derive(Debug, Clone, PartialEq)]
pub enum DesignMethod {
    /// Theorem 4: minimise the H∞ bound ρ over diagonal P and G± ≥ 0 (an SOCP with
    /// the LMI's feasible set, or the LMI itself).
    Hinf(HinfSettings),
    /// docs/method.md §8.4: minimise the ℓ1-gain bound γ of the positive width dynamics (an LP).
    Lp(LpSettings),
    /// A gain given by the user (n × p), verified like a designed one.
    Fixed(DMatrix<f64>),
}

#[cfg(feature = "std")]
impl Default for DesignMethod {
    fn default() -> Self {
        DesignMethod::Hinf(HinfSettings::default())
    }
}

/// Designs and verifies a gain with `method`.
///
/// Invariant: an `Ok` gain passed [`Gain::verify`]. Every solver call has an iteration cap, so
/// this returns on every input.
#[cfg(feature = "std")]
pub fn design(model: &Model, method: &DesignMethod) -> Result<Gain> {
    match method {
        DesignMethod::Hinf(settings) => design_hinf(model, settings),
        DesignMethod::Lp(settings) => design_lp(model, settings),
        DesignMethod::Fixed(l) => Gain::verify(model, l.clone()),
    }
}
