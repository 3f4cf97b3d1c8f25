//! The run-time monitor: one sample at a time, `update(t, y, u) -> &Record` (RTAMT style).
//!
//! [`Runtime`] owns an [`Observer`] and a [`Monitor`] and adds the timing rules of a sampled
//! stream:
//! - the time origin is the time of the first sample that arrives, whatever happens to its
//!   values (a rejected first sample still fixes it, see [`Runtime::skip`]);
//! - every sample lies a whole number k of sampling periods after the origin: |(t − t0)/ts − k|
//!   ≤ 10⁻³ plus the rounding of the subtraction, a tolerance that does not grow with k;
//!   times must increase;
//! - samples that are missing (or were rejected) between two accepted ones are predicted
//!   through without a measurement, and the record of the next accepted sample says
//!   `degraded` (its interval is sound, only wider);
//! - a gap of more than [`MAX_GAP`] periods is refused (it would take long to predict through).
//!
//! Invariant (soundness, under the model's assumptions and a stream whose times are the true
//! sampling times): every record's `x` contains x\[t\], `x_pred` x\[t+ts\] and `y_pred` y\[t+ts\];
//! a fault is reported on an output only when its measurement is certainly inconsistent with
//! the fault-free model. A rejected sample leaves the monitor as it was.

pub mod csv;
pub mod jsonl;

pub use csv::{run_stream, StreamStats};

use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::{IntervalVec, Intervals};
use crate::io::SystemFile;
use crate::monitor::{Constraint, Monitor, Verdict};
use crate::observer::{Observer, ObserverOptions};
use crate::system::Model;

/// The longest gap (in sampling periods) the monitor predicts through.
pub const MAX_GAP: u64 = 100_000;

/// Tolerance, in sampling periods, of the whole-period rule (beyond rounding).
const PERIOD_TOLERANCE: f64 = 1e-3;

/// What a [`Runtime`] is built from.
#[derive(Debug, Clone, Copy)]
pub struct RuntimeConfig<'a> {
    /// The plant model (its `ts` is the sampling period, its u bounds the input range).
    pub model: &'a Model,
    /// A verified gain for the model.
    pub gain: &'a Gain,
    /// Observer options.
    pub options: ObserverOptions,
    /// The safety constraints, judged on every sample.
    pub safety: &'a [Constraint],
    /// One name per output, used for faults.
    pub output_names: &'a [String],
}

impl<'a> RuntimeConfig<'a> {
    /// The configuration a system file gives, with its gain.
    pub fn from_system_file(spec: &'a SystemFile, gain: &'a Gain) -> Self {
        RuntimeConfig {
            model: &spec.model,
            gain,
            options: spec.options,
            safety: &spec.safety,
            output_names: &spec.output_names,
        }
    }
}

/// What the monitor says about one accepted sample.
///
/// The intervals are sound under the model's assumptions (see the module documentation);
/// verdicts, alerts and faults come by name.
#[derive(Debug, Clone)]
pub struct Record {
    t: f64,
    index: u64,
    x: IntervalVec,
    x_pred: IntervalVec,
    y_pred: IntervalVec,
    y: IntervalVec,
    pub(crate) now: Vec<Verdict>,
    pub(crate) alerts: Vec<bool>,
    pub(crate) faults: Vec<bool>,
    missed: u64,
    constraint_names: Vec<String>,
    output_names: Vec<String>,
}

impl Record {
    /// The sample's time, as given.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The sample's index k: t = t0 + k · ts.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// Sound interval of x\[t\].
    pub fn x(&self) -> Intervals<'_> {
        self.x.view()
    }

    /// Sound interval of x[t + ts].
    pub fn x_pred(&self) -> Intervals<'_> {
        self.x_pred.view()
    }

    /// Sound interval of y[t + ts].
    pub fn y_pred(&self) -> Intervals<'_> {
        self.y_pred.view()
    }

    /// The interval y\[t\] was predicted to lie in (a measurement outside it is a fault).
    pub fn y(&self) -> Intervals<'_> {
        self.y.view()
    }

    /// (constraint name, verdict on the current interval x\[t\]) for every constraint.
    pub fn verdicts(&self) -> impl Iterator<Item = (&str, Verdict)> + '_ {
        self.constraint_names.iter().map(String::as_str).zip(self.now.iter().copied())
    }

    /// The names of the constraints whose verdict on x[t + ts] is not SAFE (eq. 16–17).
    pub fn alerts(&self) -> impl Iterator<Item = &str> + '_ {
        flagged(&self.constraint_names, &self.alerts)
    }

    /// The names of the outputs whose measurement is certainly inconsistent (eq. 19).
    pub fn faults(&self) -> impl Iterator<Item = &str> + '_ {
        flagged(&self.output_names, &self.faults)
    }

    /// True when samples before this one were missing or rejected and were predicted
    /// through without a measurement.
    pub fn degraded(&self) -> bool {
        self.missed > 0
    }

    /// True when some side of the state interval x\[t\] or x\[t + ts\] has no finite bound (it
    /// overflowed, or a bound is ±MAX, whose safe-side text is infinite): the interval is still
    /// sound, it only claims nothing on that side. Written as `null` in the record's arrays.
    pub fn unbounded(&self) -> bool {
        use crate::io::decimal::{is_bounded, Direction};
        [self.x.view(), self.x_pred.view()].iter().any(|b| {
            b.lower().iter().any(|v| !is_bounded(*v, Direction::Down))
                || b.upper().iter().any(|v| !is_bounded(*v, Direction::Up))
        })
    }

    /// How many samples before this one were predicted through without a measurement.
    pub fn missed(&self) -> u64 {
        self.missed
    }
}

fn flagged<'a>(names: &'a [String], flags: &'a [bool]) -> impl Iterator<Item = &'a str> + 'a {
    names.iter().zip(flags).filter(|(_, f)| **f).map(|(n, _)| n.as_str())
}

/// The per-sample run-time monitor; see the module documentation for its rules.
#[derive(Debug, Clone)]
pub struct Runtime {
    observer: Observer,
    monitor: Monitor,
    ts: f64,
    u: IntervalVec,
    /// The time of the first sample (k = 0).
    origin: Option<f64>,
    /// The index of the sample the observer's state refers to (the next one to measure).
    next: u64,
    /// The time of the last accepted sample.
    last_t: Option<f64>,
    record: Record,
}

impl Runtime {
    /// Builds the observer and the monitor; checks the constraints and the output names.
    pub fn new(config: RuntimeConfig<'_>) -> Result<Runtime> {
        let model = config.model;
        let (n, p) = (model.n(), model.p());
        let observer = Observer::new(model, config.gain, config.options)?;
        let monitor = Monitor::new(config.safety.to_vec(), n, p)?;
        if config.output_names.len() != p {
            return Err(Error::invalid(
                "output names",
                format!("has {} names, expected {p}", config.output_names.len()),
            ));
        }
        let k = config.safety.len();
        let record = Record {
            t: f64::NAN,
            index: 0,
            x: IntervalVec::zeros(n),
            x_pred: IntervalVec::zeros(n),
            y_pred: IntervalVec::zeros(p),
            y: IntervalVec::zeros(p),
            now: vec![Verdict::Unknown; k],
            alerts: vec![false; k],
            faults: vec![false; p],
            missed: 0,
            constraint_names: config.safety.iter().map(|c| c.name.clone()).collect(),
            output_names: config.output_names.to_vec(),
        };
        Ok(Runtime {
            observer,
            monitor,
            ts: model.ts,
            u: IntervalVec::new("bounds.u", model.bounds.u.lower.clone(), model.bounds.u.upper.clone())?,
            origin: None,
            next: 0,
            last_t: None,
            record,
        })
    }

    /// The constraints, in the order of [`Record::verdicts`].
    pub fn constraints(&self) -> &[Constraint] {
        self.monitor.constraints()
    }

    /// The number of outputs p and inputs m a sample carries.
    pub fn dimensions(&self) -> (usize, usize) {
        (self.observer.outputs(), self.observer.inputs())
    }

    /// The last record (the one the last successful [`Runtime::update`] returned).
    pub fn record(&self) -> &Record {
        &self.record
    }

    /// The sample index of time t, checked against the rules (finite, whole periods after the
    /// origin, after the last accepted sample, gap at most [`MAX_GAP`]); does not change
    /// anything.
    pub fn index_of(&self, t: f64) -> Result<u64> {
        if !t.is_finite() {
            return Err(Error::invalid("t", format!("is {t}; times must be finite")));
        }
        let Some(t0) = self.origin else { return Ok(0) };
        if let Some(last) = self.last_t {
            if t <= last {
                return Err(Error::invalid("t", format!("time {t} does not increase (previous {last})")));
            }
        }
        let periods = (t - t0) / self.ts;
        // the rounding of t − t0 and of the division, in periods
        let rounding = 4.0 * f64::EPSILON * (t.abs() + t0.abs()) / self.ts + 4.0 * f64::EPSILON * periods.abs();
        let k = periods.round();
        // (a NaN k fails too)
        if k.is_nan() || k < 0.0 || (periods - k).abs() > PERIOD_TOLERANCE + rounding {
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is not a whole number of sampling periods ({} s) after the first sample at {t0}",
                    self.ts
                ),
            ));
        }
        if k < self.next as f64 {
            // a time between the last accepted sample and the next period
            return Err(Error::invalid("t", format!("time {t} is the sample before the next one expected")));
        }
        let gap = k - self.next as f64;
        if gap > MAX_GAP as f64 {
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is {gap} sampling periods after the last sample: more than {MAX_GAP} to predict through"
                ),
            ));
        }
        Ok(k as u64)
    }

    /// A sample at time t arrived without usable values (a rejected row): fixes the time
    /// origin if it is the first sample; the observer predicts through it when the next
    /// sample is accepted. Nothing else changes; a non-finite t is ignored.
    pub fn skip(&mut self, t: f64) {
        if self.origin.is_none() && t.is_finite() {
            self.origin = Some(t);
        }
    }

    /// One sample: time t, measurement y (p entries), and the exogenous input u (m entries)
    /// when it is known; without it, u is anywhere in its bounds.
    ///
    /// Errors (a time against the rules, y of the wrong length or not finite, u outside its
    /// bounds) leave the monitor unchanged, except that the first sample's time still fixes
    /// the time origin when it is finite. Allocation-free.
    pub fn update(&mut self, t: f64, y: &[f64], u: Option<&[f64]>) -> Result<&Record> {
        self.skip(t);
        let k = self.index_of(t)?;
        let (p, m) = self.dimensions();
        if y.len() != p {
            return Err(Error::invalid("y", format!("has {} entries, expected {p}", y.len())));
        }
        crate::error::check_finite("y", y)?;
        let (u_lo, u_hi) = match u {
            Some(u) => {
                if u.len() != m {
                    return Err(Error::invalid("u", format!("has {} entries, expected {m}", u.len())));
                }
                let (lo, hi) = (self.u.lower(), self.u.upper());
                if let Some(i) = (0..m).find(|&i| !(u[i] >= lo[i] && u[i] <= hi[i])) {
                    return Err(Error::invalid(
                        format!("u[{i}]"),
                        format!("= {} lies outside its bounds [{}, {}]", u[i], lo[i], hi[i]),
                    ));
                }
                (u, u)
            }
            None => (self.u.lower(), self.u.upper()),
        };
        // predict through the samples that are missing
        let missed = k - self.next;
        for _ in 0..missed {
            self.observer.step_without_measurement_prechecked(self.u.lower(), self.u.upper());
        }
        let step = self.observer.step_prechecked(y, u_lo, u_hi);
        let report = self.monitor.evaluate(&step);
        let r = &mut self.record;
        r.x.copy_at(0, step.x);
        r.x_pred.copy_at(0, step.x_pred);
        r.y_pred.copy_at(0, step.y_pred);
        r.y.copy_at(0, step.y);
        r.now.copy_from_slice(&report.now);
        r.alerts.copy_from_slice(&report.alerts);
        r.faults.copy_from_slice(&report.faults);
        r.t = t;
        r.index = k;
        r.missed = missed;
        self.next = k + 1;
        self.last_t = Some(t);
        Ok(&self.record)
    }
}
