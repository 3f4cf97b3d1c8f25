//! Outward-rounded interval arithmetic: the kernel ([`kernel`]) every bound uses, and the
//! interval vector types ([`vector`]) the observer and the monitor hand out.
//!
//! Both are re-exported here, so `interval::SoundAffine` and `interval::IntervalVec` are the
//! paths to use.

pub mod kernel;
pub mod vector;

pub use kernel::*;
pub use vector::*;
