//! The source paper's experiments on boundwatch (docs/method.md §6): the numerical example
//! (§6.1) and the adaptive-cruise-control case study (§6.2, Cases 1–3 and the randomised-lead
//! assurance campaign), with the paper's constants, the study's accounting (which samples are
//! soundness checks, what counts as a false alarm, the widths, the verdict) and the system
//! files and networks they run on.
//!
//! The core library does not depend on this crate: it keeps the general mechanisms the study
//! is built from (simulation of a system file, campaigns, the observers, the bank, the
//! shield). The `boundwatch demo` and `boundwatch campaign --shield` commands format what
//! this crate computes.

#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod acc;
pub mod numerical;
