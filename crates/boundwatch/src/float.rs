//! The floating-point functions the step path needs that `core` does not have.
//!
//! With `std` the crate calls std's own methods (these are not compiled), so its results are
//! those of the std build exactly. Without `std`, [`CoreFloat`] supplies the same method names:
//! `sqrt` from libm (correctly rounded, as std's: the same results), and the transcendental
//! functions from libm, which may differ from the platform's by an ulp. None of these is
//! relied on for soundness: where a bound needs a function's accuracy, the code calls libm
//! explicitly in both builds.

#![cfg(not(feature = "std"))]

/// `f64` methods of std that `core` lacks.
pub(crate) trait CoreFloat {
    fn sqrt(self) -> Self;
    fn ln(self) -> Self;
    fn tanh(self) -> Self;
    fn atanh(self) -> Self;
}

impl CoreFloat for f64 {
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        libm::log(self)
    }
    #[inline]
    fn tanh(self) -> f64 {
        libm::tanh(self)
    }
    #[inline]
    fn atanh(self) -> f64 {
        libm::atanh(self)
    }
}
