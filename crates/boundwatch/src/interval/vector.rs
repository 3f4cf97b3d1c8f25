//! Intervals of reals: the vector types the observer and the monitor hand out.
//!
//! The types hold no arithmetic; every sound operation on them is in [`super::kernel`].

use crate::check::{InputError, Result};
use alloc::{format, vec, vec::Vec};

/// Whether the lower bound `v` bounds anything: finite, and above −MAX. −MAX is the last float
/// before −∞, so one outward rounding step (as a bound written as text rounded to its safe side
/// takes) makes it −∞; it is treated as no bound, like −∞ itself. NaN bounds nothing.
#[inline]
pub fn lower_is_bounded(v: f64) -> bool {
    v > f64::MIN && v < f64::INFINITY
}

/// Whether the upper bound `v` bounds anything: finite, and below +MAX (the mirror of
/// [`lower_is_bounded`]).
#[inline]
pub fn upper_is_bounded(v: f64) -> bool {
    v < f64::MAX && v > f64::NEG_INFINITY
}

/// A borrowed vector of intervals [lower_i, upper_i] (a box), as the observer and the monitor
/// hand them out.
///
/// Invariant: `lower` and `upper` have the same length, no end is NaN and lower_i ≤ upper_i
/// for every i. [`Intervals::new`] checks it for user data; inside the library it holds by
/// construction (bounds that overflow are ±∞, never NaN). When the interval is a sound
/// enclosure, the true vector x satisfies lower_i ≤ x_i ≤ upper_i for every i.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Intervals<'a> {
    lower: &'a [f64],
    upper: &'a [f64],
}

impl<'a> Intervals<'a> {
    /// A view of `lower` and `upper`, checked once: the same length, no NaN, lower ≤ upper
    /// (infinite ends are allowed); `at` names the value in the error.
    pub fn new(at: &str, lower: &'a [f64], upper: &'a [f64]) -> Result<Self> {
        if lower.len() != upper.len() {
            return Err(InputError::invalid(at, format!("has {} lower and {} upper bounds", lower.len(), upper.len())));
        }
        for (i, (l, u)) in lower.iter().zip(upper).enumerate() {
            if l.is_nan() || u.is_nan() || l > u {
                return Err(InputError::invalid(format!("{at}[{i}]"), format!("needs lower ≤ upper, got [{l}, {u}]")));
            }
        }
        Ok(Intervals { lower, upper })
    }

    /// A view of slices the caller knows to satisfy the invariant (checked in debug builds).
    #[inline]
    pub(crate) fn from_parts(lower: &'a [f64], upper: &'a [f64]) -> Self {
        debug_assert!(lower.len() == upper.len() && lower.iter().zip(upper).all(|(l, u)| l <= u));
        Intervals { lower, upper }
    }

    /// The lower ends.
    #[inline]
    pub fn lower(&self) -> &'a [f64] {
        self.lower
    }

    /// The upper ends.
    #[inline]
    pub fn upper(&self) -> &'a [f64] {
        self.upper
    }

    /// The number of intervals.
    #[inline]
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// True when there are no intervals.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Interval i as (lower, upper); panics if i ≥ len() like slice indexing.
    #[inline]
    pub fn get(&self, i: usize) -> (f64, f64) {
        (self.lower[i], self.upper[i])
    }

    /// True when every end bounds its side ([`lower_is_bounded`], [`upper_is_bounded`]);
    /// false when some side claims nothing (it overflowed, or it is ±MAX).
    #[inline]
    pub fn is_bounded(&self) -> bool {
        self.lower.iter().all(|v| lower_is_bounded(*v)) && self.upper.iter().all(|v| upper_is_bounded(*v))
    }

    /// The intervals as (lower, upper) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (f64, f64)> + 'a {
        self.lower.iter().copied().zip(self.upper.iter().copied())
    }

    /// True when `x` has len() entries and lower_i ≤ x_i ≤ upper_i for every i (false for a
    /// NaN entry).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.len() && self.iter().zip(x).all(|((l, u), v)| l <= *v && *v <= u)
    }

    /// The width of interval i, upper − lower rounded up (so never below the exact width).
    #[inline]
    pub fn width(&self, i: usize) -> f64 {
        let w = self.upper[i] - self.lower[i];
        if w == 0.0 {
            0.0
        } else {
            w.next_up()
        }
    }

    /// The sum of the widths (each rounded up, the sum in f64: a size measure, not a bound).
    pub fn total_width(&self) -> f64 {
        (0..self.len()).map(|i| self.width(i)).sum()
    }

    /// The smallest box containing both (interval-wise hull); `None` if the lengths differ.
    pub fn hull(&self, other: Intervals<'_>) -> Option<IntervalVec> {
        (self.len() == other.len()).then(|| IntervalVec {
            lower: self.lower.iter().zip(other.lower).map(|(a, b)| a.min(*b)).collect(),
            upper: self.upper.iter().zip(other.upper).map(|(a, b)| a.max(*b)).collect(),
        })
    }

    /// The intersection of both boxes; `None` if it is empty or the lengths differ. Exact
    /// (no rounding): an enclosure of x intersected with another enclosure of x still
    /// encloses x.
    pub fn intersect(&self, other: Intervals<'_>) -> Option<IntervalVec> {
        if self.len() != other.len() {
            return None;
        }
        let lower: Vec<f64> = self.lower.iter().zip(other.lower).map(|(a, b)| a.max(*b)).collect();
        let upper: Vec<f64> = self.upper.iter().zip(other.upper).map(|(a, b)| a.min(*b)).collect();
        lower.iter().zip(&upper).all(|(l, u)| l <= u).then_some(IntervalVec { lower, upper })
    }

    /// An owned copy.
    pub fn to_interval_vec(&self) -> IntervalVec {
        IntervalVec { lower: self.lower.to_vec(), upper: self.upper.to_vec() }
    }
}

/// An owned vector of intervals: the buffers of the observer and the boxes of the model.
///
/// Invariant: that of [`Intervals`] (same lengths, no NaN, lower ≤ upper), checked by
/// [`IntervalVec::new`]; library code that writes the ends through `parts_mut` keeps it
/// (outward-rounded results of sound inputs are ordered and, overflowing, infinite).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IntervalVec {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl IntervalVec {
    /// Checks user data once (see [`Intervals::new`]); `at` names the value in the error.
    pub fn new(at: &str, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        Intervals::new(at, &lower, &upper)?;
        Ok(IntervalVec { lower, upper })
    }

    /// `len` point intervals [0, 0].
    pub fn zeros(len: usize) -> Self {
        IntervalVec { lower: vec![0.0; len], upper: vec![0.0; len] }
    }

    /// The borrowed view.
    #[inline]
    pub fn view(&self) -> Intervals<'_> {
        Intervals { lower: &self.lower, upper: &self.upper }
    }

    /// The lower ends.
    #[inline]
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// The upper ends.
    #[inline]
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The number of intervals.
    #[inline]
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// True when there are no intervals.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Both ends for writing; the caller keeps the invariant.
    #[inline]
    pub(crate) fn parts_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.lower, &mut self.upper)
    }

    /// Copies `from` (of the same length) into `self[at..at + from.len()]`.
    #[inline]
    pub(crate) fn copy_at(&mut self, at: usize, from: Intervals<'_>) {
        self.lower[at..at + from.len()].copy_from_slice(from.lower);
        self.upper[at..at + from.len()].copy_from_slice(from.upper);
    }

    /// Writes the point x (its entries both ends) into `self[at..at + x.len()]`.
    #[inline]
    pub(crate) fn copy_point_at(&mut self, at: usize, x: &[f64]) {
        self.lower[at..at + x.len()].copy_from_slice(x);
        self.upper[at..at + x.len()].copy_from_slice(x);
    }
}

#[cfg(test)]
mod interval_vec_tests {
    use super::*;

    #[test]
    fn construction_checks_the_invariant_and_names_the_value() {
        assert!(IntervalVec::new("x0", vec![0.0, 1.0], vec![1.0, 1.0]).is_ok());
        let e = IntervalVec::new("x0", vec![0.0, 2.0], vec![1.0, 1.0]).unwrap_err().to_string();
        assert!(e.contains("x0[1]") && e.contains("lower ≤ upper"), "{e}");
        let e = IntervalVec::new("v", vec![f64::NAN], vec![1.0]).unwrap_err().to_string();
        assert!(e.contains("v[0]"), "{e}");
        let e = Intervals::new("w", &[0.0], &[1.0, 2.0]).unwrap_err().to_string();
        assert!(e.contains("w: has 1 lower and 2 upper"), "{e}");
        assert!(Intervals::new("inf", &[f64::NEG_INFINITY], &[f64::INFINITY]).is_ok());
    }

    #[test]
    fn contains_hull_intersect_and_width() {
        let a = IntervalVec::new("a", vec![0.0, -1.0], vec![1.0, 1.0]).unwrap();
        let b = IntervalVec::new("b", vec![0.5, 2.0], vec![2.0, 3.0]).unwrap();
        let (a, b) = (a.view(), b.view());
        assert!(a.contains(&[0.0, 1.0]) && !a.contains(&[0.0, 1.5]) && !a.contains(&[0.0]));
        assert!(!a.contains(&[f64::NAN, 0.0]));
        let h = a.hull(b).unwrap();
        assert_eq!((h.lower(), h.upper()), (&[0.0, -1.0][..], &[2.0, 3.0][..]));
        assert!(a.intersect(b).is_none(), "disjoint in the second entry");
        let c = IntervalVec::new("c", vec![0.5, 0.0], vec![3.0, 0.5]).unwrap();
        let i = a.intersect(c.view()).unwrap();
        assert_eq!((i.lower(), i.upper()), (&[0.5, 0.0][..], &[1.0, 0.5][..]));
        assert_eq!(a.width(0), 1.0f64.next_up());
        assert!(a.width(1) >= 2.0 && a.total_width() >= 3.0);
        let p = IntervalVec::zeros(2);
        assert_eq!(p.view().width(0), 0.0);
        assert_eq!(a.iter().collect::<Vec<_>>(), vec![(0.0, 1.0), (-1.0, 1.0)]);
    }

    #[test]
    fn bounded_means_finite_and_inside_max_on_the_outer_side() {
        for v in [0.0, -0.0, 1.0, -1e300, 1e300, f64::MIN_POSITIVE, f64::MAX.next_down(), f64::MIN.next_up()] {
            assert!(lower_is_bounded(v) && upper_is_bounded(v), "{v:e}");
        }
        assert!(!lower_is_bounded(f64::MIN) && upper_is_bounded(f64::MIN));
        assert!(lower_is_bounded(f64::MAX) && !upper_is_bounded(f64::MAX));
        for v in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert!(!lower_is_bounded(v) && !upper_is_bounded(v), "{v}");
        }
        let finite = IntervalVec::new("x", vec![-1.0, 0.0], vec![1.0, f64::MAX.next_down()]).unwrap();
        assert!(finite.view().is_bounded());
        let open_above = IntervalVec::new("x", vec![-1.0, 0.0], vec![1.0, f64::INFINITY]).unwrap();
        assert!(!open_above.view().is_bounded());
        let max_below = IntervalVec::new("x", vec![f64::MIN], vec![0.0]).unwrap();
        assert!(!max_below.view().is_bounded());
        assert!(IntervalVec::zeros(0).view().is_bounded(), "no side claims nothing");
    }
}
