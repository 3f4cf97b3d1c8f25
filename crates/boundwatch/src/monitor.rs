//! Run-time verdicts from sound intervals (docs/method.md §5): pure functions of intervals.
//!
//! Invariant: when the interval is sound, `Safe` means the true value certainly satisfies
//! the constraint and `Unsafe` means it certainly violates it; `Unknown` claims nothing.
//! A fault flag on channel i means the measurement is certainly inconsistent with the
//! fault-free model (no false alarm under Assumption 1).

use crate::check::check_finite;
use crate::error::{Error, Result};
use crate::interval::{dot_allowance, widen_down, widen_up, Intervals};
use crate::observer::Step;
use alloc::{format, string::String, vec, vec::Vec};
use serde::{Deserialize, Serialize};

/// What a constraint is about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum ConstraintKind {
    /// lower ≤ x_state ≤ upper.
    State {
        /// The state's index.
        state: usize,
        /// Lower limit (may be −∞).
        lower: f64,
        /// Upper limit (may be +∞).
        upper: f64,
    },
    /// lower ≤ y_output ≤ upper (the predicted output interval is used for alerts).
    Output {
        /// The output's index.
        output: usize,
        /// Lower limit (may be −∞).
        lower: f64,
        /// Upper limit (may be +∞).
        upper: f64,
    },
    /// cᵀ x ≥ d.
    Linear {
        /// The row c (n entries).
        c: Vec<f64>,
        /// The threshold d.
        d: f64,
    },
}

/// A named safety constraint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    /// Its name in records and reports.
    pub name: String,
    /// What it constrains.
    #[serde(flatten)]
    pub kind: ConstraintKind,
}

impl Constraint {
    /// Checks indices and values against the state and output dimensions.
    pub fn validate(&self, n: usize, p: usize, at: &str) -> Result<()> {
        match &self.kind {
            ConstraintKind::State { state, lower, upper } => {
                if *state >= n {
                    return Err(Error::invalid(
                        format!("{at}.state"),
                        format!("is {state}, but there are {n} states (0-based)"),
                    ));
                }
                check_interval(at, *lower, *upper)
            }
            ConstraintKind::Output { output, lower, upper } => {
                if *output >= p {
                    return Err(Error::invalid(
                        format!("{at}.output"),
                        format!("is {output}, but there are {p} outputs (0-based)"),
                    ));
                }
                check_interval(at, *lower, *upper)
            }
            ConstraintKind::Linear { c, d } => {
                if c.len() != n {
                    return Err(Error::invalid(format!("{at}.c"), format!("has {} entries, expected {n}", c.len())));
                }
                check_finite(&format!("{at}.c"), c)?;
                Ok(check_finite(&format!("{at}.d"), &[*d])?)
            }
        }
    }

    /// The verdict on a state interval `x` and the matching output interval `y` (an output
    /// constraint reads only `y`, the others only `x`). Intervals of other dimensions than the
    /// constraint's (an index past their end, a row c of another length) give `Unknown`, which
    /// claims nothing; [`Monitor::evaluate`] reports such a step as an error instead.
    pub fn verdict(&self, x: Intervals<'_>, y: Intervals<'_>) -> Verdict {
        self.kind.borrowed().verdict(x, y)
    }
}

impl ConstraintKind {
    /// The constraint borrowed ([`ConstraintRef`]).
    pub fn borrowed(&self) -> ConstraintRef<'_> {
        match self {
            ConstraintKind::State { state, lower, upper } => {
                ConstraintRef::State { state: *state, lower: *lower, upper: *upper }
            }
            ConstraintKind::Output { output, lower, upper } => {
                ConstraintRef::Output { output: *output, lower: *lower, upper: *upper }
            }
            ConstraintKind::Linear { c, d } => ConstraintRef::Linear { c, d: *d },
        }
    }
}

/// A constraint's kind, borrowed: what the verdicts are computed from, by the monitor and by
/// an exported plan ([`crate::plan`]) alike (`core` only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstraintRef<'a> {
    /// lower ≤ x_state ≤ upper.
    State {
        /// The state's index.
        state: usize,
        /// Lower limit (may be −∞).
        lower: f64,
        /// Upper limit (may be +∞).
        upper: f64,
    },
    /// lower ≤ y_output ≤ upper.
    Output {
        /// The output's index.
        output: usize,
        /// Lower limit (may be −∞).
        lower: f64,
        /// Upper limit (may be +∞).
        upper: f64,
    },
    /// cᵀ x ≥ d.
    Linear {
        /// The row c (n entries).
        c: &'a [f64],
        /// The threshold d.
        d: f64,
    },
}

/// Safety constraints read by index: a slice of [`ConstraintRef`] or of [`Constraint`], or a
/// host's own descriptors that borrow the same constants (an exported plan's C interface).
pub trait ConstraintList {
    /// The number of constraints.
    fn count(&self) -> usize;
    /// Constraint `k` (below [`ConstraintList::count`]).
    fn constraint(&self, k: usize) -> ConstraintRef<'_>;
}

impl ConstraintList for &[ConstraintRef<'_>] {
    #[inline]
    fn count(&self) -> usize {
        self.len()
    }

    #[inline]
    fn constraint(&self, k: usize) -> ConstraintRef<'_> {
        self[k]
    }
}

impl ConstraintList for &[Constraint] {
    #[inline]
    fn count(&self) -> usize {
        self.len()
    }

    #[inline]
    fn constraint(&self, k: usize) -> ConstraintRef<'_> {
        self[k].kind.borrowed()
    }
}

impl ConstraintRef<'_> {
    /// The verdict on `x` and `y` (see [`Constraint::verdict`]).
    pub fn verdict(&self, x: Intervals<'_>, y: Intervals<'_>) -> Verdict {
        match *self {
            ConstraintRef::State { state, lower, upper } => {
                if state >= x.len() {
                    return Verdict::Unknown;
                }
                let (lo, hi) = x.get(state);
                box_verdict(lo, hi, lower, upper)
            }
            ConstraintRef::Output { output, lower, upper } => {
                if output >= y.len() {
                    return Verdict::Unknown;
                }
                let (lo, hi) = y.get(output);
                box_verdict(lo, hi, lower, upper)
            }
            ConstraintRef::Linear { c, d } => {
                let (lo, hi) = linear_range(c, x);
                if lo >= d {
                    Verdict::Safe
                } else if hi < d {
                    Verdict::Unsafe
                } else {
                    Verdict::Unknown
                }
            }
        }
    }

    /// The verdicts of one step: (now, on the current x and y; predicted, on x_pred and
    /// y_pred; the alert, the predicted verdict is not `Safe`, eq. 16–17).
    #[inline]
    pub fn judge(
        &self,
        (x, y): (Intervals<'_>, Intervals<'_>),
        (x_pred, y_pred): (Intervals<'_>, Intervals<'_>),
    ) -> (Verdict, Verdict, bool) {
        let pred = self.verdict(x_pred, y_pred);
        (self.verdict(x, y), pred, pred != Verdict::Safe)
    }
}

fn check_interval(at: &str, lower: f64, upper: f64) -> Result<()> {
    if lower.is_nan() || upper.is_nan() || lower > upper {
        return Err(Error::invalid(at, format!("needs lower ≤ upper, got [{lower}, {upper}]")));
    }
    Ok(())
}

/// Sound range of cᵀx over the box x: [c⁺ᵀx̲ − c⁻ᵀx̄, c⁺ᵀx̄ − c⁻ᵀx̲], rounded outward (the
/// exact range lies inside whenever x ∋ the true state). A row c of another length than x
/// gives (−∞, +∞): no sum over part of the state.
pub fn linear_range(c: &[f64], x: Intervals<'_>) -> (f64, f64) {
    if c.len() != x.len() {
        return (f64::NEG_INFINITY, f64::INFINITY);
    }
    let (mut lo, mut hi, mut mag) = (0.0, 0.0, 0.0);
    for (ci, (l, u)) in c.iter().zip(x.iter()) {
        let (a, b) = if *ci >= 0.0 { (ci * l, ci * u) } else { (ci * u, ci * l) };
        lo += a;
        hi += b;
        mag += a.abs().max(b.abs());
    }
    let allow = dot_allowance(c.len()) * mag;
    (widen_down(lo, allow), widen_up(hi, allow))
}

fn box_verdict(lo: f64, hi: f64, lower: f64, upper: f64) -> Verdict {
    if lo >= lower && hi <= upper {
        Verdict::Safe
    } else if hi < lower || lo > upper {
        Verdict::Unsafe
    } else {
        Verdict::Unknown
    }
}

/// The three-valued verdict of a constraint on an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Verdict {
    /// Certainly satisfied.
    Safe,
    /// Neither certainly satisfied nor certainly violated.
    Unknown,
    /// Certainly violated.
    Unsafe,
}

/// Verdicts of all constraints for one step: now (on X\[t\]) and predicted (on X\[t+1\]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// now\[k\]: the verdict of constraint k on the current interval x\[t\].
    pub now: Vec<Verdict>,
    /// predicted\[k\]: its verdict on the predicted interval x\[t+1\] (and y\[t+1\]).
    pub predicted: Vec<Verdict>,
    /// alerts\[k\]: the predicted verdict of constraint k is not `Safe` (eq. 16–17).
    pub alerts: Vec<bool>,
    /// faults\[i\]: channel i is certainly faulty (eq. 19).
    pub faults: Vec<bool>,
}

/// A compiled set of constraints; evaluation writes into its own buffers.
#[derive(Debug, Clone)]
pub struct Monitor {
    constraints: Vec<Constraint>,
    /// The state dimension n the constraints were validated for.
    states: usize,
    /// The output dimension p the constraints were validated for.
    outputs: usize,
    report: Report,
}

impl Monitor {
    /// Validates the constraints for n states and p outputs.
    pub fn new(constraints: Vec<Constraint>, n: usize, p: usize) -> Result<Monitor> {
        for (k, c) in constraints.iter().enumerate() {
            c.validate(n, p, &format!("safety[{k}] ({})", c.name))?;
        }
        let k = constraints.len();
        Ok(Monitor {
            constraints,
            states: n,
            outputs: p,
            report: Report {
                now: vec![Verdict::Unknown; k],
                predicted: vec![Verdict::Unknown; k],
                alerts: vec![false; k],
                faults: vec![false; p],
            },
        })
    }

    /// The constraints, in the order of the report's entries.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    /// Verdicts for one observer step, kept until the next call: read them with
    /// [`Monitor::report`] or, by name, [`Monitor::verdicts`] and [`Monitor::alerts`] (shared
    /// borrows, so [`Monitor::constraints`] stays callable). Allocation-free after construction.
    ///
    /// Errors: a step of other dimensions than the n states and p outputs the constraints were
    /// validated for (a step of another system); the last report is then unchanged.
    pub fn evaluate(&mut self, step: &Step<'_>) -> Result<()> {
        // a Step's x and x_pred share one length, its y, y_pred and faults another
        if step.states() != self.states || step.outputs() != self.outputs {
            return Err(Error::invalid(
                "step",
                format!(
                    "has {} states and {} outputs, the monitor's constraints are for {} states and {} outputs",
                    step.states(),
                    step.outputs(),
                    self.states,
                    self.outputs
                ),
            ));
        }
        for (k, c) in self.constraints.iter().enumerate() {
            // the current output interval is the one y[t] was predicted to lie in
            let (now, pred, alert) = c.kind.borrowed().judge((step.x(), step.y()), (step.x_pred(), step.y_pred()));
            self.report.now[k] = now;
            self.report.predicted[k] = pred;
            self.report.alerts[k] = alert;
        }
        self.report.faults.copy_from_slice(step.faults());
        Ok(())
    }

    /// The state dimension n and output dimension p of the steps it evaluates.
    pub fn dimensions(&self) -> (usize, usize) {
        (self.states, self.outputs)
    }

    /// The verdicts of the last [`Monitor::evaluate`] (all `Unknown` before the first), by
    /// position in [`Monitor::constraints`].
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// The last verdicts by constraint name, in file order.
    pub fn verdicts(&self) -> impl Iterator<Item = NamedVerdict<'_>> {
        self.constraints.iter().enumerate().map(|(k, c)| NamedVerdict {
            name: &c.name,
            now: self.report.now[k],
            predicted: self.report.predicted[k],
        })
    }

    /// The names of the constraints the last step alerts on (predicted verdict not `Safe`).
    pub fn alerts(&self) -> impl Iterator<Item = &str> {
        self.constraints.iter().zip(&self.report.alerts).filter(|(_, a)| **a).map(|(c, _)| c.name.as_str())
    }
}

/// One constraint's verdicts, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NamedVerdict<'a> {
    /// The constraint's name (`safety[k].name`).
    pub name: &'a str,
    /// Its verdict on the current interval x\[t\].
    pub now: Verdict,
    /// Its verdict on the predicted interval x\[t+1\]; not `Safe` is an alert.
    pub predicted: Verdict,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b<'a>(lo: &'a [f64], hi: &'a [f64]) -> Intervals<'a> {
        Intervals::new("test", lo, hi).unwrap()
    }

    #[test]
    fn box_and_linear_verdicts() {
        let gap = Constraint { name: "gap".into(), kind: ConstraintKind::Linear { c: vec![1.0, -1.0], d: 5.0 } };
        assert_eq!(gap.verdict(b(&[20.0, 0.0], &[21.0, 10.0]), b(&[], &[])), Verdict::Safe);
        assert_eq!(gap.verdict(b(&[10.0, 0.0], &[11.0, 10.0]), b(&[], &[])), Verdict::Unknown);
        assert_eq!(gap.verdict(b(&[0.0, 10.0], &[1.0, 11.0]), b(&[], &[])), Verdict::Unsafe);
        let speed = Constraint { name: "v".into(), kind: ConstraintKind::State { state: 1, lower: 0.0, upper: 30.0 } };
        assert_eq!(speed.verdict(b(&[0.0, 1.0], &[0.0, 2.0]), b(&[], &[])), Verdict::Safe);
        assert_eq!(speed.verdict(b(&[0.0, 29.0], &[0.0, 31.0]), b(&[], &[])), Verdict::Unknown);
        assert_eq!(speed.verdict(b(&[0.0, 31.0], &[0.0, 32.0]), b(&[], &[])), Verdict::Unsafe);
    }

    #[test]
    fn verdicts_by_name_with_the_constraints_borrowed_beside_them() {
        let gap = Constraint { name: "gap".into(), kind: ConstraintKind::Linear { c: vec![1.0, -1.0], d: 5.0 } };
        let speed = Constraint { name: "v".into(), kind: ConstraintKind::State { state: 1, lower: 0.0, upper: 30.0 } };
        let mut monitor = Monitor::new(vec![gap, speed], 2, 1).unwrap();
        assert!(monitor.verdicts().all(|v| v.now == Verdict::Unknown && v.predicted == Verdict::Unknown));
        // now: x₀ − x₁ ∈ [18, 20] (safe), v ∈ [1, 2]; next: x₀ − x₁ ∈ [3, 7], v ∈ [29, 31]
        let step = Step::new(
            b(&[20.0, 1.0], &[21.0, 2.0]),
            b(&[34.0, 29.0], &[36.0, 31.0]),
            b(&[0.0], &[1.0]),
            b(&[0.0], &[1.0]),
            &[true],
        )
        .unwrap();
        monitor.evaluate(&step).unwrap();
        let report = monitor.report();
        // both borrows at once: the report and the constraints it is indexed by
        assert_eq!(monitor.constraints().len(), report.now.len());
        let named: Vec<_> = monitor.verdicts().collect();
        assert_eq!(named[0], NamedVerdict { name: "gap", now: Verdict::Safe, predicted: Verdict::Unknown });
        assert_eq!(named[1], NamedVerdict { name: "v", now: Verdict::Safe, predicted: Verdict::Unknown });
        assert_eq!(monitor.alerts().collect::<Vec<_>>(), ["gap", "v"]);
        assert_eq!(report.faults, [true]);
    }

    #[test]
    fn a_step_of_another_system_is_an_error_not_a_panic_or_a_partial_sum() {
        // gap = x₀ − x₁ ≥ 5 over 2 states, an output constraint over 1 output
        let gap = Constraint { name: "gap".into(), kind: ConstraintKind::Linear { c: vec![1.0, -1.0], d: 5.0 } };
        let out = Constraint { name: "y".into(), kind: ConstraintKind::Output { output: 0, lower: 0.0, upper: 1.0 } };
        let mut monitor = Monitor::new(vec![gap.clone(), out], 2, 1).unwrap();
        assert_eq!(monitor.dimensions(), (2, 1));
        // one state: a zip would sum x₀ alone (≥ 20, SAFE) although x₁ is unknown
        let (lo1, hi1) = ([20.0], [21.0]);
        let (ylo, yhi) = ([0.5], [0.5]);
        let short = Step::new(b(&lo1, &hi1), b(&lo1, &hi1), b(&ylo, &yhi), b(&ylo, &yhi), &[false]).unwrap();
        let e = monitor.evaluate(&short).unwrap_err().to_string();
        assert!(e.contains("step") && e.contains("1 states") && e.contains("2 states"), "{e}");
        assert!(monitor.report().now.iter().all(|v| *v == Verdict::Unknown), "the last report is unchanged");
        // two outputs and three states: neither panics (copy_from_slice) nor is read in part
        let (lo3, hi3) = ([20.0, 1.0, 0.0], [21.0, 2.0, 0.0]);
        let (y2lo, y2hi) = ([0.5, 0.5], [0.5, 0.5]);
        let long = Step::new(b(&lo3, &hi3), b(&lo3, &hi3), b(&y2lo, &y2hi), b(&y2lo, &y2hi), &[false, true]).unwrap();
        assert!(monitor.evaluate(&long).is_err());
        // the pure functions claim nothing on mismatched dimensions
        assert_eq!(linear_range(&[1.0, -1.0], b(&lo1, &hi1)), (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(gap.verdict(b(&lo1, &hi1), b(&ylo, &yhi)), Verdict::Unknown);
        let far = Constraint { name: "s".into(), kind: ConstraintKind::State { state: 4, lower: 0.0, upper: 1.0 } };
        assert_eq!(far.verdict(b(&lo3, &hi3), b(&ylo, &yhi)), Verdict::Unknown);
        let far = Constraint { name: "o".into(), kind: ConstraintKind::Output { output: 1, lower: 0.0, upper: 1.0 } };
        assert_eq!(far.verdict(b(&lo3, &hi3), b(&ylo, &yhi)), Verdict::Unknown);
    }

    #[test]
    fn a_step_is_built_only_with_consistent_dimensions() {
        let (x, y) = (b(&[0.0, 0.0], &[1.0, 1.0]), b(&[0.0], &[1.0]));
        let e = Step::new(x, b(&[0.0], &[1.0]), y, y, &[false]).unwrap_err().to_string();
        assert!(e.contains("step.x_pred"), "{e}");
        let e = Step::new(x, x, x, y, &[false]).unwrap_err().to_string();
        assert!(e.contains("step.y_pred"), "{e}");
        let e = Step::new(x, x, y, y, &[false, true]).unwrap_err().to_string();
        assert!(e.contains("step.faults"), "{e}");
        let step = Step::new(x, x, y, y, &[true]).unwrap();
        assert_eq!((step.states(), step.outputs(), step.faults()), (2, 1, &[true][..]));
    }

    #[test]
    fn bad_constraints_are_named() {
        let c = Constraint { name: "gap".into(), kind: ConstraintKind::Linear { c: vec![1.0], d: 5.0 } };
        let e = Monitor::new(vec![c], 2, 2).unwrap_err().to_string();
        assert!(e.contains("safety[0] (gap).c") && e.contains("expected 2"), "{e}");
        let c = Constraint { name: "s".into(), kind: ConstraintKind::State { state: 3, lower: 0.0, upper: 1.0 } };
        assert!(Monitor::new(vec![c], 2, 2).unwrap_err().to_string().contains("there are 2 states"));
        let c = Constraint { name: "o".into(), kind: ConstraintKind::Output { output: 0, lower: 2.0, upper: 1.0 } };
        assert!(Monitor::new(vec![c], 2, 2).unwrap_err().to_string().contains("lower ≤ upper"));
    }
}
