//! The floating-point functions the step path needs that `core` does not have.
//!
//! With `std` the crate calls std's own methods (these are not compiled), so its results are
//! those of the std build exactly. Without `std`, [`CoreFloat`] supplies the same method name:
//! `sqrt` from libm (correctly rounded, as std's: the same results). The step path calls the
//! transcendental functions from libm explicitly in both builds (the platform's may differ
//! by an ulp), so that both builds give the same bits; where a bound needs a function's
//! accuracy, its error allowance is libm's.

#![cfg(not(feature = "std"))]

/// `f64` methods of std that `core` lacks.
pub(crate) trait CoreFloat {
    fn sqrt(self) -> Self;
}

impl CoreFloat for f64 {
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
}
