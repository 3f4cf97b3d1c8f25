//! The run-time monitor: one sample at a time, `update(t, y, u) -> &Record` (RTAMT style).
//!
//! [`Runtime`] owns an [`Observer`] and a [`Monitor`] and adds the timing rules of a sampled
//! stream ([`Timing`]; docs/system-file.md states them for users):
//! - the time origin is the time of the first sample that arrives, whatever happens to its
//!   values (a rejected first sample still fixes it, see [`Runtime::skip`]);
//! - on the grid (the default), every sample lies within `jitter` of t0 + k·ts (default
//!   10⁻³·ts, plus the rounding of the subtraction, a tolerance that does not grow with k);
//!   under the interval rule, consecutive samples are τ ∈ [shortest, longest] apart and a gap
//!   holds every whole count of intervals that fits it (the states of the possible counts are
//!   hulled); times must increase;
//! - samples that are missing (or were rejected) between two accepted ones are predicted
//!   through without a measurement, and the record of the next accepted sample says
//!   `degraded` (its interval is sound, only wider);
//! - a gap of more than `max_gap` seconds or [`MAX_GAP`] samples is refused (it would take
//!   long to predict through).
//!
//! Invariant (soundness, under the model's assumptions, the timing's assumptions and a model
//! valid for every sampling interval the timing admits, as a system file's is): every
//! record's `x` contains x\[t\], `x_pred` the state at the next sample and `y_pred` its output;
//! a fault is reported on an output only when its measurement is certainly inconsistent with
//! the fault-free model. A rejected sample leaves the monitor as it was.
//!
//! With [`Estimator::Zonotope`] (`[observer] kind = "zonotope"`) the set-membership estimator
//! ([`SetMember`]) runs beside the observer on the same samples (and the same commands through
//! missing ones): each record's `x`, `x_pred`, `y_pred` and `y` are the intersections of both
//! (sound, as each is), `faults` those of either, and the observer continues from the
//! intersected prediction. With the bank, every hypothesis runs its own set-membership
//! estimator instead ([`Bank::tight`]; [`Runtime::from_system_file`] builds it so).
//!
//! Two optional parts, added when the monitor is built ([`Runtime::with_bank`],
//! [`Runtime::with_shield`], or [`Runtime::from_system_file`] for a system file's `[faults]`
//! and `[shield]`):
//!
//! - **The bank of observers** ([`Bank`], docs/method.md §8.1) replaces the single observer. Each
//!   record then also carries the fault-tolerant interval `x_tolerant` (sound whenever at most
//!   `max_faulty` sensor units are faulty, unless the record says `assumption_refuted`), the
//!   `suspects` and `excluded` units, and its `faults` are the units the bank *proves* faulty
//!   (group names, or output names for channels in no group). `x`, `x_pred`, `y_pred`, the
//!   verdicts and the alerts are those of [`BankStep::for_verdicts`]: the nominal estimate, or the
//!   tolerant one once a hypothesis is refuted, while a unit is excluded, or always with
//!   `tolerant_verdicts`. `degraded` is also true while a unit is excluded (or the assumption is
//!   refuted). Missing samples go through [`Bank::step_without_measurement`]. Records also
//!   carry every hypothesis ([`Record::hypotheses`]): the channels it ignores, its interval,
//!   refuted or not and since which sample.
//! - **The shield** ([`Shield`], docs/method.md §8.2) decides, for a sample that comes with a candidate
//!   command ([`Runtime::update_shielded`]), whether the candidate or the backup's command is
//!   applied, from the sound interval of x\[t\] the monitor holds before y\[t\] arrives: the last
//!   prediction (the tolerant one when the bank runs); without measurement refinement that is
//!   exactly the record's `x` (of the single observer). The decision's command is then what the
//!   plant is assumed to receive (the shield's assumption A2), so the observer predicts x[t+ts]
//!   with exactly that command ([`Observer::step_with_applied_output`]) instead of bounding the
//!   network. Samples missing before a shielded sample are predicted with any command in the
//!   actuator range `network.clip` (nobody decided them; with the bank, and without a clip,
//!   the network's bound is used: sound only if the plant received the network's command), and
//!   the shield's certificate is dropped after a gap (it restarts from a fresh check). A
//!   candidate outside `network.clip` is rejected like an input outside its bounds.

pub mod csv;
pub mod jsonl;
mod pipeline;
mod record;

pub use csv::{
    collect_stream, row_problem, run_stream, run_stream_threads, run_stream_with, Collected, Line, Row, Rows,
    StreamStats, StreamThreads,
};
pub use record::{record_field_names, HypothesisRecord, Presence, Record, RecordField, RECORD_FIELDS, SHIELD_FIELDS};

use record::{BankRecord, ShieldRecord};

use crate::check::check_finite;
use crate::config::SystemFile;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::IntervalVec;
use crate::monitor::{Constraint, Monitor, Verdict};
use crate::observer::bank::{Bank, BankStep};
use crate::observer::setmember::{SetMember, SetMemberOptions};
use crate::observer::{Ahead, Estimator, Observer, ObserverOptions, Step};
use crate::shield::Shield;
use crate::system::{Model, ModelFingerprint, Timing};

/// The longest gap (in sampling periods) the monitor predicts through by default
/// ([`Timing::max_gap`] states it in seconds).
pub const MAX_GAP: u64 = crate::system::timing::MAX_GAP_PERIODS;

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
    /// The configuration a system file gives, with its gain (the nominal monitor; see
    /// [`Runtime::from_system_file`] for the bank and the shield).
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

/// The bank of observers as the runtime runs it.
#[derive(Debug, Clone)]
struct BankRun {
    bank: Bank,
    /// The tolerant interval of the next sample's x before its measurement: x[0]'s box, then
    /// the last step's tolerant prediction.
    tolerant_next: IntervalVec,
}

/// The shield as the runtime runs it.
#[derive(Debug, Clone)]
struct ShieldRun {
    shield: Shield,
    /// The state box given to [`Shield::decide`].
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// The index of the last sample the shield decided (its certificate follows consecutive
    /// decisions only).
    last_decided: Option<u64>,
    /// A one-step prediction with any command in the actuator range (a missing sample).
    ahead: IntervalVec,
}

/// The per-sample run-time monitor; see the module documentation for its rules.
#[derive(Debug, Clone)]
pub struct Runtime {
    observer: Observer,
    /// The model the observer's gain was verified for (a bank must be for it too).
    model: ModelFingerprint,
    /// The set-membership estimator run beside the observer (`Estimator::Zonotope`).
    set_member: Option<Box<SetMember>>,
    /// The intersection of both predictions through a missing sample.
    shared: IntervalVec,
    bank: Option<Box<BankRun>>,
    shield: Option<Box<ShieldRun>>,
    monitor: Monitor,
    ts: f64,
    u: IntervalVec,
    x0: IntervalVec,
    /// The actuator range of each network output, `network.clip` (None: no clip).
    command_range: Option<(Vec<f64>, Vec<f64>)>,
    /// The number of network outputs (commands).
    commands: usize,
    /// The time of the first sample (k = 0).
    origin: Option<f64>,
    /// The index of the sample the observer's state refers to (the next one to measure).
    next: u64,
    /// The time of the last accepted sample.
    last_t: Option<f64>,
    /// The timing rules.
    timing: Timing,
    /// Hull of the states over the possible sample counts of a gap (interval rule): per
    /// observer of the bank (or the single observer), then the bank's tolerant interval.
    hull_lower: Vec<f64>,
    hull_upper: Vec<f64>,
    record: Record,
}

impl Runtime {
    /// Builds the observer and the monitor; checks the constraints and the output names.
    pub fn new(config: RuntimeConfig<'_>) -> Result<Runtime> {
        let model = config.model;
        let (n, p) = (model.n(), model.p());
        let observer = Observer::new(model, config.gain, config.options)?;
        let set_member = match config.options.estimator {
            Estimator::Interval => None,
            Estimator::Zonotope { generators } => {
                let options = SetMemberOptions { generators, bound_method: config.options.bound_method };
                Some(Box::new(SetMember::new(model, None, options)?))
            }
        };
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
            fault_names: config.output_names.into(),
            bank: None,
            shield: None,
        };
        let commands = model.coupling.network.outputs();
        Ok(Runtime {
            observer,
            model: config.gain.model(),
            set_member,
            shared: IntervalVec::zeros(n),
            bank: None,
            shield: None,
            monitor,
            ts: model.ts,
            u: IntervalVec::new("bounds.u", model.bounds.u.lower.clone(), model.bounds.u.upper.clone())?,
            x0: IntervalVec::new("bounds.x0", model.bounds.x0.lower.clone(), model.bounds.x0.upper.clone())?,
            command_range: model.coupling.output_clip.map(|(lo, hi)| (vec![lo; commands], vec![hi; commands])),
            commands,
            origin: None,
            next: 0,
            last_t: None,
            timing: Timing::grid(model.ts),
            hull_lower: vec![0.0; 2 * n],
            hull_upper: vec![0.0; 2 * n],
            record,
        })
    }

    /// The monitor of a system file with its gain: nominal, with the bank of observers when
    /// the file has `[faults]` ([`SystemFile::faults`]), and with
    /// the shield when the file has `[shield]` (used for samples that come with a candidate).
    pub fn from_system_file(spec: &SystemFile, gain: &Gain) -> Result<Runtime> {
        let mut runtime = Runtime::new(RuntimeConfig::from_system_file(spec, gain))?.with_timing(spec.stream)?;
        if let Some(faults) = &spec.faults {
            runtime = runtime.with_bank(Bank::design(&spec.model, gain, &spec.design, spec.options, faults)?)?;
        }
        if let Some(shield) = &spec.shield {
            runtime = runtime.with_shield(Shield::new(&spec.model, &spec.safety, shield)?)?;
        }
        Ok(runtime)
    }

    /// Runs `bank` (designed for the same model, e.g. by [`Bank::design`]) instead of the single
    /// observer; see the module documentation for what the records then carry. Before the
    /// first sample only; the bank is reset.
    pub fn with_bank(mut self, mut bank: Bank) -> Result<Runtime> {
        self.fresh("the bank")?;
        match (self.set_member.is_some(), bank.tight()) {
            (true, false) => {
                return Err(Error::invalid(
                    "bank",
                    "has interval members only, but observer.kind = \"zonotope\": build it with the \
                     runtime's observer options (Bank::design with estimator Zonotope)",
                ))
            }
            (false, true) => {
                return Err(Error::invalid(
                    "bank",
                    "has set-membership members, but observer.kind = \"interval\": build it with the \
                     runtime's observer options",
                ))
            }
            // the bank's members replace the runtime's own estimator
            _ => self.set_member = None,
        }
        let (n, p) = (self.x0.len(), self.observer.outputs());
        let l = bank.hypotheses()[0].gain.l();
        if l.nrows() != n || l.ncols() != p || bank.units().iter().flatten().any(|&c| c >= p) {
            return Err(Error::invalid("bank", format!("is not a bank for this model ({n} states, {p} outputs)")));
        }
        if let Some(other) = bank.hypotheses().iter().find(|h| h.gain.model() != self.model) {
            let what = other.gain.model().difference(&self.model).unwrap_or_default();
            return Err(Error::invalid(
                "bank",
                format!("was designed for another model than the runtime's: {what} differ"),
            ));
        }
        bank.reset();
        let size = (bank.hypotheses().len() + 1) * n;
        self.hull_lower = vec![0.0; size];
        self.hull_upper = vec![0.0; size];
        let units = bank.units().len();
        let outputs = self.record.fault_names.clone();
        let names: Vec<String> = (0..units)
            .map(|u| bank.unit_name(u).map_or_else(|| outputs[bank.units()[u][0]].clone(), str::to_string))
            .collect();
        self.record.fault_names = names.into();
        self.record.faults = vec![false; units];
        let hypotheses = bank.hypotheses().len();
        self.record.bank = Some(BankRecord {
            x_tolerant: IntervalVec::zeros(n),
            suspects: vec![false; units],
            excluded: vec![false; units],
            assumption_refuted: false,
            degraded: false,
            ignores: bank
                .hypotheses()
                .iter()
                .map(|h| h.channels.iter().map(|&c| outputs[c].clone()).collect())
                .collect(),
            hypothesis_lower: vec![0.0; hypotheses * n],
            hypothesis_upper: vec![0.0; hypotheses * n],
            refuted: vec![false; hypotheses],
            refuted_since: vec![0; hypotheses],
        });
        self.bank = Some(Box::new(BankRun { bank, tolerant_next: self.x0.clone() }));
        Ok(self)
    }

    /// Adds `shield` (built for the same model, e.g. by [`Shield::new`]): samples given with a
    /// candidate command ([`Runtime::update_shielded`]) get its decision. Before the first
    /// sample only; the shield is reset.
    pub fn with_shield(mut self, mut shield: Shield) -> Result<Runtime> {
        self.fresh("the shield")?;
        let n = self.x0.len();
        if shield.commands() != self.commands {
            return Err(Error::invalid(
                "shield",
                format!("decides {} commands, the network has {} outputs", shield.commands(), self.commands),
            ));
        }
        // (a wrong number of states is found here, once)
        shield.backup_command(self.x0.lower(), self.x0.upper())?;
        shield.reset();
        self.record.shield = Some(ShieldRecord {
            decided: false,
            accept: false,
            certified: false,
            steps_to_terminal: 0,
            command: vec![0.0; self.commands],
        });
        self.shield = Some(Box::new(ShieldRun {
            shield,
            lower: vec![0.0; n],
            upper: vec![0.0; n],
            last_decided: None,
            ahead: IntervalVec::zeros(n),
        }));
        Ok(self)
    }

    /// Uses `timing` instead of the default grid (jitter 10⁻³·ts, [`MAX_GAP`] periods). The
    /// model must hold for every sampling interval it admits (as the model of a system file
    /// with the same `[stream]` does, [`SystemFile::stream`]). Before the first sample only.
    pub fn with_timing(mut self, timing: Timing) -> Result<Runtime> {
        self.fresh("the timing")?;
        timing.validate(self.ts)?;
        self.timing = timing;
        Ok(self)
    }

    /// The timing rules in use.
    pub fn timing(&self) -> &Timing {
        &self.timing
    }

    fn fresh(&self, what: &str) -> Result<()> {
        if self.origin.is_some() {
            return Err(Error::invalid(what, "must be added before the first sample"));
        }
        Ok(())
    }

    /// The constraints, in the order of [`Record::verdicts`].
    pub fn constraints(&self) -> &[Constraint] {
        self.monitor.constraints()
    }

    /// The number of outputs p and inputs m a sample carries.
    pub fn dimensions(&self) -> (usize, usize) {
        (self.observer.outputs(), self.observer.inputs())
    }

    /// The bank of observers, when it runs.
    pub fn bank(&self) -> Option<&Bank> {
        self.bank.as_ref().map(|b| &b.bank)
    }

    /// The set-membership estimator run beside the observer (`[observer] kind = "zonotope"`),
    /// when it runs (the nominal one; the bank's members are the bank's).
    pub fn set_member(&self) -> Option<&SetMember> {
        self.set_member.as_deref()
    }

    /// [`SetMember::set_relaxation`] on the nominal set-membership estimator, when it runs:
    /// whether a network that reads the state enters through its linear relaxation (the
    /// default) or the bound method's box alone.
    pub fn set_relaxation(&mut self, enabled: bool) {
        if let Some(z) = self.set_member.as_mut() {
            z.set_relaxation(enabled);
        }
    }

    /// The shield, when there is one.
    pub fn shield(&self) -> Option<&Shield> {
        self.shield.as_ref().map(|s| &s.shield)
    }

    /// The last record (the one the last successful [`Runtime::update`] returned).
    pub fn record(&self) -> &Record {
        &self.record
    }
    /// The sample index of time t, checked against the rules (finite, after the last accepted
    /// sample, on the grid within the jitter or a whole number of intervals after the last
    /// sample, gap at most `max_gap`); does not change anything. Under the interval rule a gap
    /// may hold several counts of samples: this is the largest.
    pub fn index_of(&self, t: f64) -> Result<u64> {
        self.indices_of(t).map(|(_, last)| last)
    }

    /// The range of possible sample indices of time t (one index on the grid); see
    /// [`Runtime::index_of`].
    fn indices_of(&self, t: f64) -> Result<(u64, u64)> {
        if !t.is_finite() {
            return Err(Error::invalid("t", format!("is {t}; times must be finite")));
        }
        let Some(t0) = self.origin else { return Ok((0, 0)) };
        if let Some(last) = self.last_t {
            if t == last {
                return Err(Error::invalid("t", format!("time {t} does not increase: it repeats the previous sample")));
            }
            if t < last {
                return Err(Error::invalid("t", format!("time {t} does not increase: it goes back from {last}")));
            }
        }
        let (first, last) = match self.timing.intervals {
            None => {
                let k = self.grid_index(t, t0)?;
                (k, k)
            }
            Some((shortest, longest)) => self.interval_indices(t, t0, shortest, longest)?,
        };
        if first < self.next {
            // a time between the last accepted sample and the next instant
            return Err(Error::invalid("t", format!("time {t} is the sample before the next one expected")));
        }
        let since = self.last_t.unwrap_or(t0);
        if t - since > self.timing.max_gap {
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is {} s after the last sample at {since}: more than stream.max_gap = {} s to predict through",
                    t - since,
                    self.timing.max_gap
                ),
            ));
        }
        let gap = last - self.next;
        if gap > MAX_GAP {
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is {gap} sampling periods after the last sample: more than {MAX_GAP} to predict through"
                ),
            ));
        }
        Ok((first, last))
    }

    /// The grid rule: the k with |t − t0 − k·ts| ≤ jitter (plus the rounding of t − t0 and
    /// of the division), in periods.
    fn grid_index(&self, t: f64, t0: f64) -> Result<u64> {
        let periods = (t - t0) / self.ts;
        // the rounding of t − t0 and of the division, in periods
        let rounding = 4.0 * f64::EPSILON * (t.abs() + t0.abs()) / self.ts + 4.0 * f64::EPSILON * periods.abs();
        let k = periods.round();
        // (a NaN k fails too)
        if k.is_nan() || k < 0.0 || (periods - k).abs() > self.timing.jitter / self.ts + rounding {
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is not a whole number of sampling periods ({} s) after the first sample at {t0}, \
                     within the jitter ({} s)",
                    self.ts, self.timing.jitter
                ),
            ));
        }
        Ok(k as u64)
    }

    /// The interval rule: every index the last accepted sample (or the origin, index 0) plus
    /// c intervals can reach, c·shortest ≤ t − t_last ≤ c·longest (up to the rounding of the
    /// subtraction); c ≥ 1 after an accepted sample.
    fn interval_indices(&self, t: f64, t0: f64, shortest: f64, longest: f64) -> Result<(u64, u64)> {
        let (since, base) = match self.last_t {
            Some(last) => (last, self.next - 1),
            None => (t0, 0),
        };
        let dt = t - since;
        let slack = 4.0 * f64::EPSILON * (t.abs() + since.abs());
        if dt < -slack {
            return Err(Error::invalid("t", format!("time {t} comes before the first sample at {t0}")));
        }
        let most = ((dt + slack) / shortest * (1.0 + 4.0 * f64::EPSILON)).floor();
        let least = ((dt - slack).max(0.0) / longest * (1.0 - 4.0 * f64::EPSILON)).ceil();
        let least = if self.last_t.is_some() { least.max(1.0) } else { least };
        if least > most || most > (MAX_GAP + 1) as f64 {
            let after = if self.last_t.is_some() { "the last sample" } else { "the first sample" };
            return Err(Error::invalid(
                "t",
                format!(
                    "time {t} is {dt} s after {after} at {since}: not a whole number of sampling intervals in \
                     stream.interval = [{shortest}, {longest}]"
                ),
            ));
        }
        Ok((base + least as u64, base + most as u64))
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
    /// when it is known; without it, u is anywhere in its bounds. The plant is assumed to have
    /// received the network's (clipped) output.
    ///
    /// Errors (a time against the rules, y of the wrong length or not finite, u outside its
    /// bounds) leave the monitor unchanged, except that the first sample's time still fixes
    /// the time origin when it is finite. Allocation-free.
    pub fn update(&mut self, t: f64, y: &[f64], u: Option<&[f64]>) -> Result<&Record> {
        self.sample(t, y, u, None)
    }

    /// [`Runtime::update`] with the candidate command of this sample (one entry per network
    /// output, inside `network.clip`): the shield decides between it and the backup, the
    /// record carries the decision ([`Record::shield`]), and the observer predicts x[t + ts]
    /// with the decided command, which the plant is assumed to receive. Errors as for
    /// `update`, and when there is no shield or the candidate is not finite, of the wrong
    /// length or outside the actuator range. Allocation-free.
    pub fn update_shielded(&mut self, t: f64, y: &[f64], u: Option<&[f64]>, candidate: &[f64]) -> Result<&Record> {
        self.sample(t, y, u, Some(candidate))
    }

    fn sample(&mut self, t: f64, y: &[f64], u: Option<&[f64]>, candidate: Option<&[f64]>) -> Result<&Record> {
        self.skip(t);
        let (first, k) = self.indices_of(t)?;
        let (p, m) = self.dimensions();
        if y.len() != p {
            return Err(Error::invalid("y", format!("has {} entries, expected {p}", y.len())));
        }
        check_finite("y", y)?;
        if let Some(u) = u {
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
        }
        if let Some(candidate) = candidate {
            self.check_candidate(candidate)?;
        }
        // predict through the samples that are missing; under the interval rule, the hull over
        // the possible counts
        let missed = k - self.next;
        for _ in self.next..first {
            self.predict_through(candidate.is_some())?;
        }
        if k > first {
            self.hull(HullStep::Start);
            for _ in first..k {
                self.predict_through(candidate.is_some())?;
                self.hull(HullStep::Add);
            }
            self.hull(HullStep::Set);
        }
        if let Some(candidate) = candidate {
            self.decide(k, candidate)?;
        }
        if let Some(s) = &mut self.record.shield {
            s.decided = candidate.is_some();
        }
        let (u_lo, u_hi) = match u {
            Some(u) => (u, u),
            None => (self.u.lower(), self.u.upper()),
        };
        // the command the plant receives, when the shield decided it
        let applied = match (&self.record.shield, candidate) {
            (Some(s), Some(_)) => Some(&s.command[..]),
            _ => None,
        };
        match &mut self.bank {
            None => {
                let step = match applied {
                    None => self.observer.step_prechecked(y, u_lo, u_hi),
                    Some(a) => self.observer.step_with_applied_output(y, u_lo, u_hi, a)?,
                };
                match self.set_member.as_deref_mut() {
                    None => {
                        copy_step(&step, &mut self.monitor, &mut self.record)?;
                        self.record.faults.copy_from_slice(step.faults());
                    }
                    Some(set_member) => {
                        match applied {
                            None => _ = set_member.step_prechecked(y, u_lo, u_hi),
                            Some(a) => _ = set_member.step_with_applied_output(y, u_lo, u_hi, a)?,
                        }
                        let joint = set_member.intersect_with(&step)?;
                        copy_step(&joint, &mut self.monitor, &mut self.record)?;
                        self.record.faults.copy_from_slice(joint.faults());
                        self.share_prediction();
                    }
                }
            }
            Some(run) => {
                let step = match applied {
                    None => run.bank.step(y, u_lo, u_hi)?,
                    Some(a) => run.bank.step_with_applied_output(y, u_lo, u_hi, a)?,
                };
                copy_bank_step(&step, &mut self.monitor, &mut self.record, k)?;
                run.tolerant_next.copy_at(0, step.tolerant.x_pred());
            }
        }
        let r = &mut self.record;
        r.t = t;
        r.index = k;
        r.missed = missed;
        self.next = k + 1;
        self.last_t = Some(t);
        Ok(&self.record)
    }

    /// The hull of the state intervals over several possible sample counts: `Start` saves the
    /// current states, `Add` hulls the current ones into them, `Set` makes the hull current.
    fn hull(&mut self, step: HullStep) {
        let (lo, hi) = (&mut self.hull_lower, &mut self.hull_upper);
        let n = self.x0.len();
        let apply = |at: usize, state: crate::interval::Intervals<'_>, lo: &mut [f64], hi: &mut [f64]| match step {
            HullStep::Start => {
                lo[at..at + n].copy_from_slice(state.lower());
                hi[at..at + n].copy_from_slice(state.upper());
            }
            HullStep::Add => {
                for i in 0..n {
                    lo[at + i] = lo[at + i].min(state.lower()[i]);
                    hi[at + i] = hi[at + i].max(state.upper()[i]);
                }
            }
            HullStep::Set => {}
        };
        match &mut self.bank {
            None => {
                apply(0, self.observer.state(), lo, hi);
                if step == HullStep::Set {
                    self.observer.hull_state(&lo[..n], &hi[..n]);
                }
            }
            Some(run) => {
                let members = run.bank.hypotheses().len();
                apply(members * n, run.tolerant_next.view(), lo, hi);
                match step {
                    HullStep::Set => {
                        run.bank.hull_states(&lo[..members * n], &hi[..members * n]);
                        let t = &mut run.tolerant_next;
                        let (t_lo, t_hi) = t.parts_mut();
                        for i in 0..n {
                            t_lo[i] = t_lo[i].min(lo[members * n + i]);
                            t_hi[i] = t_hi[i].max(hi[members * n + i]);
                        }
                    }
                    _ => run.bank.visit_states(|m, state| apply(m * n, state, lo, hi)),
                }
            }
        }
    }

    /// A candidate's checks: a shield, one finite entry per command, inside `network.clip`.
    fn check_candidate(&self, candidate: &[f64]) -> Result<()> {
        if self.shield.is_none() {
            return Err(Error::invalid(
                "candidate",
                "there is no shield to decide it (the system file has no [shield])",
            ));
        }
        if candidate.len() != self.commands {
            return Err(Error::invalid(
                "candidate",
                format!("has {} entries, expected {} (the network's outputs)", candidate.len(), self.commands),
            ));
        }
        check_finite("candidate", candidate)?;
        if let Some((lo, hi)) = &self.command_range {
            if let Some(i) = (0..self.commands).find(|&i| !(candidate[i] >= lo[i] && candidate[i] <= hi[i])) {
                return Err(Error::invalid(
                    format!("candidate[{i}]"),
                    format!("= {} lies outside the actuator range network.clip = [{}, {}]", candidate[i], lo[i], hi[i]),
                ));
            }
        }
        Ok(())
    }

    /// Both estimators continue from the intersection of their predictions (each is sound,
    /// so is the intersection): the record's `x_pred` becomes the observer's state and the
    /// set-membership estimator restarts from it when its zonotope has overflowed.
    fn share_prediction(&mut self) {
        let Some(set_member) = self.set_member.as_deref_mut() else { return };
        let x_pred = self.record.x_pred.view();
        // (a bound that is not finite cannot be set: that estimator keeps its own)
        let _ = self.observer.set_state(x_pred.lower(), x_pred.upper());
        if !set_member.zonotope().is_bounded() {
            let _ = set_member.set_state(x_pred.lower(), x_pred.upper());
        }
    }

    /// One missing sample, predicted without a measurement, by the observer and, when it
    /// runs, the set-membership estimator (the same command bounds); the observer continues
    /// from the intersection of both predictions, the estimator from its own zonotope.
    fn predict_through(&mut self, shielded: bool) -> Result<()> {
        self.predict_through_observer(shielded)?;
        if self.bank.is_some() {
            return Ok(());
        }
        let Some(set_member) = self.set_member.as_deref_mut() else { return Ok(()) };
        let commands = match (shielded, &self.shield, &self.command_range) {
            (true, Some(_), Some((lo, hi))) => Some((&lo[..], &hi[..])),
            _ => None,
        };
        let (u_lo, u_hi) = (self.u.lower(), self.u.upper());
        let own = set_member.step_without_measurement(u_lo, u_hi, commands)?.x_pred();
        let other = self.observer.state();
        let (lo, hi) = self.shared.parts_mut();
        for i in 0..own.len() {
            let ((a, b), (c, d)) = (own.get(i), other.get(i));
            (lo[i], hi[i]) = if a.max(c) <= b.min(d) { (a.max(c), b.min(d)) } else { (a, b) };
        }
        let _ = self.observer.set_state(self.shared.lower(), self.shared.upper());
        if !set_member.zonotope().is_bounded() {
            let _ = set_member.set_state(self.shared.lower(), self.shared.upper());
        }
        Ok(())
    }

    /// One missing sample, predicted without a measurement. In a shielded stream the command
    /// the plant received is unknown: the single observer then predicts with any command in
    /// the actuator range (x ∈ A[x] + B[clip] + [w]); the bank, or a network without a clip,
    /// bounds the network from the state interval.
    fn predict_through_observer(&mut self, shielded: bool) -> Result<()> {
        let (u_lo, u_hi) = (self.u.lower(), self.u.upper());
        if let Some(run) = &mut self.bank {
            let step = run.bank.step_without_measurement(u_lo, u_hi)?;
            run.tolerant_next.copy_at(0, step.tolerant.x_pred());
            return Ok(());
        }
        if let (true, Some(shield), Some((lo, hi))) = (shielded, &mut self.shield, &self.command_range) {
            // predict_ahead's step 2 is one open-loop step from the current state
            let ahead = &mut shield.ahead;
            self.observer.predict_ahead(2, Ahead::Outputs { lower: lo, upper: hi }, |k, x| {
                if k == 2 {
                    ahead.copy_at(0, x);
                }
            })?;
            // (a state without a finite bound cannot be set: it stays as wide as it is)
            if self.observer.set_state(ahead.lower(), ahead.upper()).is_ok() {
                return Ok(());
            }
        }
        self.observer.step_without_measurement_prechecked(u_lo, u_hi);
        Ok(())
    }

    /// The shield's decision for sample k from the sound interval of x[k] before its
    /// measurement, into the record.
    fn decide(&mut self, k: u64, candidate: &[f64]) -> Result<()> {
        let Some(run) = self.shield.as_mut() else {
            return Err(Error::invalid("candidate", "is only used with a shield"));
        };
        if !matches!(run.last_decided, Some(last) if last + 1 == k) {
            // not the step after the last decision: that certificate no longer follows the plant
            run.shield.reset();
        }
        let state = match &self.bank {
            Some(b) => b.tolerant_next.view(),
            None => self.observer.state(),
        };
        crate::shield::decision_box(state, &mut run.lower, &mut run.upper);
        let decision = run.shield.decide(&run.lower, &run.upper, candidate)?;
        // (with_shield gives the record its shield entry)
        if let Some(r) = self.record.shield.as_mut() {
            r.accept = decision.accept;
            r.certified = decision.certified;
            r.steps_to_terminal = decision.steps_to_terminal;
            r.command.copy_from_slice(decision.command);
        }
        run.last_decided = Some(k);
        Ok(())
    }
}

/// A step of [`Runtime::hull`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HullStep {
    Start,
    Add,
    Set,
}

/// An observer step's intervals and its verdicts into the record (the caller sets `faults`:
/// per output, or per unit with the bank).
/// The monitor and the observer are built for one model, so the evaluation's dimension check
/// holds.
fn copy_step(step: &Step<'_>, monitor: &mut Monitor, r: &mut Record) -> Result<()> {
    monitor.evaluate(step)?;
    let report = monitor.report();
    r.x.copy_at(0, step.x());
    r.x_pred.copy_at(0, step.x_pred());
    r.y_pred.copy_at(0, step.y_pred());
    r.y.copy_at(0, step.y());
    r.now.copy_from_slice(&report.now);
    r.alerts.copy_from_slice(&report.alerts);
    Ok(())
}

/// A bank step into the record: the estimate for verdicts, its verdicts, and the bank's own
/// fields.
fn copy_bank_step(step: &BankStep<'_>, monitor: &mut Monitor, r: &mut Record, k: u64) -> Result<()> {
    copy_step(step.for_verdicts(), monitor, r)?;
    r.faults.copy_from_slice(step.faults);
    // (with_bank gives the record its bank entry)
    if let Some(b) = r.bank.as_mut() {
        b.x_tolerant.copy_at(0, step.tolerant.x());
        b.suspects.copy_from_slice(step.suspects);
        b.excluded.copy_from_slice(step.excluded);
        b.assumption_refuted = step.assumption_refuted;
        b.degraded = step.degraded;
        b.hypothesis_lower.copy_from_slice(step.hypothesis_lower);
        b.hypothesis_upper.copy_from_slice(step.hypothesis_upper);
        for (i, &refuted) in step.refuted.iter().enumerate() {
            if refuted && !b.refuted[i] {
                b.refuted_since[i] = k;
            }
            b.refuted[i] = refuted;
        }
    }
    Ok(())
}
