//! Axis ticks: round steps (1, 2 or 5 × 10^k) and labels with as many digits as the step
//! needs, negative zero printed as 0; `Axis` gives them to plotters as a linear axis.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use std::ops::Range;

/// A linear axis over `range` whose grid lines and labels are `ticks` (no minor lines).
#[derive(Clone, Debug)]
pub struct Axis {
    range: Range<f64>,
    ticks: Vec<f64>,
    decimals: usize,
}

impl Axis {
    /// The axis over `[lo, hi]` with about `target` ticks.
    pub fn new(lo: f64, hi: f64, target: usize) -> Self {
        let (ticks, decimals) = ticks(lo, hi, target);
        Axis { range: lo..hi, ticks, decimals }
    }

    /// The tick values.
    pub fn values(&self) -> &[f64] {
        &self.ticks
    }

    /// The label of the tick at `value`.
    pub fn label(&self, value: f64) -> String {
        label(value, self.decimals)
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        RangedCoordf64::from(self.range.clone()).map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.label(*value)
    }
}

/// Ticks in `[lo, hi]` about `target` apart, and the number of decimals their labels need.
pub fn ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, usize) {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return (if lo.is_finite() { vec![lo] } else { Vec::new() }, 0);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let norm = raw / magnitude;
    let mult = if norm < 1.5 {
        1.0
    } else if norm < 3.0 {
        2.0
    } else if norm < 7.0 {
        5.0
    } else {
        10.0
    };
    let step = mult * magnitude;
    // integer multiples of the step, so that 0.1 + 0.2 drift never shows in a label
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let values = (first..=last).map(|k| k as f64 * step).collect();
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    (values, decimals)
}

/// A tick label: `decimals` digits after the point, a true minus sign, and zero (including a
/// value that rounds to zero, or −0) as "0".
pub fn label(value: f64, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        return "0".to_string();
    }
    match text.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn round_steps_and_digits() {
        let (t, d) = ticks(195.0, 230.0, 8);
        assert_eq!(t, vec![195.0, 200.0, 205.0, 210.0, 215.0, 220.0, 225.0, 230.0]);
        assert_eq!(d, 0);
        assert_eq!(t.iter().map(|v| label(*v, d)).collect::<Vec<_>>()[7], "230");
        let (t, d) = ticks(-0.0025, 0.0025, 6);
        assert_eq!(d, 3);
        let labels: Vec<String> = t.iter().map(|v| label(*v, d)).collect();
        assert!(labels.contains(&"0".to_string()) && labels.contains(&"−0.001".to_string()), "{labels:?}");
        assert_eq!(label(-0.0, 1), "0");
        assert_eq!(label(-0.04, 1), "0");
        assert_eq!(label(-0.5, 1), "−0.5");
        assert_eq!(label(6000.0, 0), "6000");
    }

    proptest! {
        #[test]
        fn a_label_never_reads_minus_zero(lo in -1e4f64..1e4, width in 1e-6f64..1e4, target in 2usize..12) {
            let (t, d) = ticks(lo, lo + width, target);
            prop_assert!(!t.is_empty());
            for v in &t {
                let s = label(*v, d);
                let digits: String = s.chars().filter(|c| c.is_ascii_digit()).collect();
                prop_assert!(!(s.starts_with('−') || s.starts_with('-')) || digits.chars().any(|c| c != '0'), "{s}");
                prop_assert!(*v >= lo - 1e-9 * width && *v <= lo + width + 1e-9 * width);
            }
            // distinct labels: the digits suffice for the step
            let labels: Vec<String> = t.iter().map(|v| label(*v, d)).collect();
            let mut unique = labels.clone();
            unique.dedup();
            prop_assert_eq!(unique.len(), labels.len());
        }
    }
}
