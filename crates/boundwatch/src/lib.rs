//! boundwatch: sound interval observers for neural-network-enabled control systems.
//!
//! The data flow is one direction: a [`system::Model`] (plant, network, bounds) →
//! a verified [`design::Gain`] → an [`observer::Observer`] that turns each measurement into
//! sound state intervals → [`monitor`] verdicts (safe / unknown / unsafe, alerts, faults).
//!
//! Soundness is the invariant everywhere: every interval returned contains the true value
//! whenever the model's bounds (Assumption 1) hold, including floating-point rounding.
//!
//! ```
//! use boundwatch::{config, design, observer::{Observer, ObserverOptions}};
//! let spec = config::SystemFile::from_toml_str(include_str!("../../../examples/numerical.toml"),
//!     std::path::Path::new("../../examples"))?;
//! let gain = design::design(&spec.model, &spec.design)?;
//! let mut observer = Observer::new(&spec.model, &gain, ObserverOptions::default())?;
//! let step = observer.step(&[0.5, 0.5], &[-10.0], &[10.0])?;
//! assert!(step.x().lower()[0] <= step.x().upper()[0]);
//! # Ok::<(), boundwatch::Error>(())
//! ```
//!
//! Features: `std` (the default) is everything. Without it (`default-features = false,
//! features = ["alloc"]`) the crate is `no_std` and keeps the step path: [`interval`],
//! [`network`], [`bounds`], [`system::Model`], [`design::Gain`] (verified from matrices or a
//! report), [`observer`] (the interval observer, the set-membership estimator, the bank's
//! step), [`monitor`] and [`shield`]; it allocates while building them, never in a step. File
//! formats, the designs, the system file, the runtime, the scenarios and the exact limit need
//! `std` (docs/no-std.md).

// numerical kernels index several arrays in step: indices read clearer than zipped iterators
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(not(any(feature = "std", feature = "alloc")))]
compile_error!("boundwatch needs the feature `std` (the default) or `alloc`");

extern crate alloc;

pub mod bounds;
pub mod check;
#[cfg(feature = "std")]
pub mod config;
pub mod design;
pub mod error;
mod float;
pub mod interval;
#[cfg(feature = "std")]
pub mod io;
#[cfg(feature = "std")]
pub mod limit;
pub mod monitor;
pub mod network;
pub mod observer;
pub mod plan;
#[cfg(feature = "std")]
pub mod runtime;
#[cfg(feature = "std")]
pub mod scenario;
pub mod shield;
pub mod system;
pub mod zonotope;

pub use error::{Error, Result};
