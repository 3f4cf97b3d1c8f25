//! When a stream's samples may arrive: the timing rules of the run-time monitor.
//!
//! Two rules, chosen by the system file's `[stream]` section (docs/system-file.md states them
//! for users):
//!
//! - **The grid** (the default): every sample lies within `jitter` seconds of an instant
//!   t0 + k·ts (t0 the first sample's time, k a whole number); `jitter` < ts/2, so k is
//!   unique. Default jitter: 10⁻³·ts (timestamps that are the sampling instants up to the
//!   rounding of their text).
//! - **Intervals** (continuous plants only): consecutive sampling instants are τ apart with τ
//!   anywhere in [`shortest`, `longest`]; the times in the stream are the sampling instants.
//!   Missing samples are counted from the gap: every whole number c of intervals with
//!   c·shortest ≤ gap ≤ c·longest is possible.
//!
//! A gap longer than `max_gap` seconds between accepted samples is refused in both.

use crate::check::{InputError, Result};

/// The longest gap, in sampling periods, that the default timing predicts through.
pub const MAX_GAP_PERIODS: u64 = 100_000;

/// The default grid tolerance, in sampling periods.
pub const GRID_TOLERANCE: f64 = 1e-3;

/// The timing rules of a stream (see the module documentation).
///
/// Invariant (after [`Timing::validate`]): `jitter` ≥ 0 finite and below ts/2; `intervals`,
/// when given, has 0 < shortest ≤ longest, finite; `max_gap` finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// The grid rule's largest offset (seconds) of a sample's time from its instant t0 + k·ts.
    pub jitter: f64,
    /// The interval rule: consecutive samples are τ ∈ [shortest, longest] seconds apart. None:
    /// the grid rule.
    pub intervals: Option<(f64, f64)>,
    /// The longest gap (seconds) between two accepted samples that is predicted through.
    pub max_gap: f64,
}

impl Timing {
    /// The default grid for sampling period `ts`: jitter 10⁻³·ts, gaps of at most
    /// [`MAX_GAP_PERIODS`] periods.
    pub fn grid(ts: f64) -> Timing {
        Timing { jitter: GRID_TOLERANCE * ts, intervals: None, max_gap: MAX_GAP_PERIODS as f64 * ts }
    }

    /// Checks the invariant for sampling period `ts`; errors name the `[stream]` key.
    pub fn validate(&self, ts: f64) -> Result<()> {
        if !(self.jitter.is_finite() && self.jitter >= 0.0 && self.jitter < 0.5 * ts) {
            return Err(InputError::invalid(
                "stream.jitter",
                format!("must be ≥ 0 and below half the sampling period ({ts} s), got {}", self.jitter),
            ));
        }
        if let Some((shortest, longest)) = self.intervals {
            if !(shortest.is_finite() && longest.is_finite() && shortest > 0.0 && shortest <= longest) {
                return Err(InputError::invalid(
                    "stream.interval",
                    format!("needs finite 0 < shortest ≤ longest, got [{shortest}, {longest}]"),
                ));
            }
        }
        if !(self.max_gap.is_finite() && self.max_gap > 0.0) {
            return Err(InputError::invalid("stream.max_gap", format!("must be finite and > 0, got {}", self.max_gap)));
        }
        Ok(())
    }

    /// The range of true sampling intervals a continuous plant must be discretised for: the
    /// interval rule's range, or [ts − 2·jitter, ts + 2·jitter] on the grid (two instants each
    /// within the jitter of theirs).
    pub fn interval_range(&self, ts: f64) -> (f64, f64) {
        match self.intervals {
            Some(range) => range,
            None => ((ts - 2.0 * self.jitter).next_down(), (ts + 2.0 * self.jitter).next_up()),
        }
    }
}
