//! [`Record`]: what the run-time monitor says about one accepted sample.

use crate::interval::{IntervalVec, Intervals};
use crate::monitor::Verdict;
use crate::shield::Decision;
use std::sync::Arc;

/// When a record has a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// Every record.
    Always,
    /// With the bank of observers (`[faults]`).
    Bank,
    /// When the sample came with a candidate command (and `[shield]`).
    Shield,
}

/// One field of a record, as every output of the run-time monitor names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordField {
    /// The key (JSON lines, the Python record dict).
    pub name: &'static str,
    /// When the record has it.
    pub presence: Presence,
    /// What it holds.
    pub doc: &'static str,
}

const fn field(name: &'static str, presence: Presence, doc: &'static str) -> RecordField {
    RecordField { name, presence, doc }
}

/// The record's fields in the order the JSON-lines writer ([`super::jsonl`]) writes them; the
/// Python binding's record dict has the same keys, and docs/system-file.md's table lists
/// exactly these (each checked by a test). A field whose presence is not `Always` is left out
/// of a record without that part.
pub const RECORD_FIELDS: &[RecordField] = &[
    field("t", Presence::Always, "the sample's time, as given"),
    field("index", Presence::Always, "the sample's index k: t = t0 + k · ts"),
    field("x_lower", Presence::Always, "sound lower bounds of x[t] (n)"),
    field("x_upper", Presence::Always, "sound upper bounds of x[t] (n)"),
    field("x_pred_lower", Presence::Always, "sound lower bounds of x[t + ts] (n)"),
    field("x_pred_upper", Presence::Always, "sound upper bounds of x[t + ts] (n)"),
    field("y_pred_lower", Presence::Always, "sound lower bounds of y[t + ts] (p)"),
    field("y_pred_upper", Presence::Always, "sound upper bounds of y[t + ts] (p)"),
    field("x_tolerant_lower", Presence::Bank, "lower bounds of the fault-tolerant interval of x[t] (n)"),
    field("x_tolerant_upper", Presence::Bank, "upper bounds of the fault-tolerant interval of x[t] (n)"),
    field("verdicts", Presence::Always, "constraint name → SAFE / UNKNOWN / UNSAFE on x[t]"),
    field("alerts", Presence::Always, "names of the constraints whose verdict on x[t + ts] is not SAFE"),
    field("faults", Presence::Always, "names of the outputs (with the bank: units) certainly faulty"),
    field("suspects", Presence::Bank, "units in an unrefuted hypothesis once the nominal one is refuted"),
    field("excluded", Presence::Bank, "units proven faulty and not yet re-admitted"),
    field("assumption_refuted", Presence::Bank, "every hypothesis is refuted (x_tolerant not guaranteed)"),
    field(
        "hypotheses",
        Presence::Bank,
        "per hypothesis: the channels it ignores, its interval of x[t], refuted, and since which sample",
    ),
    field("shield", Presence::Shield, "the shield's decision: accept, command, certified, steps_to_terminal"),
    field("degraded", Presence::Always, "samples before were missing or rejected, or a unit is excluded"),
    field("missed", Presence::Always, "how many samples before this one were predicted through without a measurement"),
    field(
        "unbounded",
        Presence::Always,
        "a side of x[t], x[t + ts] (or x_tolerant) has no finite bound (written null)",
    ),
];

/// The keys of the `shield` object of a record, in the writer's order.
pub const SHIELD_FIELDS: &[&str] = &["accept", "command", "certified", "steps_to_terminal"];

/// The names of the fields a record has with or without the bank and the shield's part, in order.
pub fn record_field_names(bank: bool, shield: bool) -> impl Iterator<Item = &'static str> {
    RECORD_FIELDS
        .iter()
        .filter(move |f| match f.presence {
            Presence::Always => true,
            Presence::Bank => bank,
            Presence::Shield => shield,
        })
        .map(|f| f.name)
}

/// The bank's part of a record (per unit: the bank's sensor groups, then the channels in no
/// group).
#[derive(Debug, Clone)]
pub(super) struct BankRecord {
    pub(super) x_tolerant: IntervalVec,
    pub(super) suspects: Vec<bool>,
    pub(super) excluded: Vec<bool>,
    pub(super) assumption_refuted: bool,
    pub(super) degraded: bool,
    /// Per hypothesis (the bank's order): the names of the output channels it ignores
    /// (shared by the clones of a record).
    pub(super) ignores: Arc<[Vec<String>]>,
    /// Per hypothesis, n each: its interval of x\[t\].
    pub(super) hypothesis_lower: Vec<f64>,
    pub(super) hypothesis_upper: Vec<f64>,
    pub(super) refuted: Vec<bool>,
    /// The index of the first record at which it was refuted (while `refuted`).
    pub(super) refuted_since: Vec<u64>,
}

/// One hypothesis of the bank in a record ([`Record::hypotheses`]).
#[derive(Debug, Clone, Copy)]
pub struct HypothesisRecord<'a> {
    /// The output channels (names) it may not trust; empty for the nominal hypothesis.
    pub ignores: &'a [String],
    /// Its interval of x\[t\]: sound whenever the channels it trusts have been healthy since its
    /// member was last started (always, while it is not refuted, under the bank's assumption).
    pub x: Intervals<'a>,
    /// Refuted: some channel it trusts has been faulty since its member was last started
    /// before `refuted_since` (see [`crate::observer::bank`]). Stays so until a restart of it
    /// has stood `readmit_after` measured samples.
    pub refuted: bool,
    /// While refuted: the index of the first record at which it was.
    pub refuted_since: Option<u64>,
}

/// The shield's part of a record.
#[derive(Debug, Clone)]
pub(super) struct ShieldRecord {
    /// This record's sample came with a candidate (the other fields are its decision).
    pub(super) decided: bool,
    pub(super) accept: bool,
    pub(super) certified: bool,
    pub(super) steps_to_terminal: usize,
    pub(super) command: Vec<f64>,
}

/// What the monitor says about one accepted sample.
///
/// The intervals are sound under the model's assumptions (see the module documentation);
/// verdicts, alerts and faults come by name.
#[derive(Debug, Clone)]
pub struct Record {
    pub(super) t: f64,
    pub(super) index: u64,
    pub(super) x: IntervalVec,
    pub(super) x_pred: IntervalVec,
    pub(super) y_pred: IntervalVec,
    pub(super) y: IntervalVec,
    pub(super) now: Vec<Verdict>,
    pub(super) alerts: Vec<bool>,
    /// Per entry of `fault_names`.
    pub(super) faults: Vec<bool>,
    pub(super) missed: u64,
    /// (The names are shared by the clones of a record.)
    pub(super) constraint_names: Arc<[String]>,
    /// The outputs, or the bank's units when it runs.
    pub(super) fault_names: Arc<[String]>,
    pub(super) bank: Option<BankRecord>,
    pub(super) shield: Option<ShieldRecord>,
}

impl Record {
    /// Sets this record to an exported plan's step at time t ([`crate::plan::Plan::step`],
    /// its verdicts `now` and `alerts`): the record of a nominal runtime of the same system
    /// (for example [`super::Runtime::record`] cloned), so that a host writes a plan's records
    /// exactly as the runtime's ([`super::jsonl::JsonLines`]). `missed` is 0.
    ///
    /// Errors: a step or verdicts of other dimensions than the record's, or a record with the
    /// bank's or the shield's fields (a plan has neither).
    pub fn set_plan_step(
        &mut self,
        t: f64,
        step: &crate::plan::PlanStep<'_>,
        now: &[Verdict],
        alerts: &[bool],
    ) -> crate::error::Result<()> {
        let (n, p, k) = (self.x.len(), self.y.len(), self.now.len());
        if step.x.len() != n || step.x_pred.len() != n || step.y.len() != p || step.y_pred.len() != p {
            return Err(crate::error::Error::invalid(
                "plan step",
                format!("has other dimensions than the record ({n} states, {p} outputs)"),
            ));
        }
        if step.faults.len() != self.faults.len() || now.len() != k || alerts.len() != k {
            return Err(crate::error::Error::invalid(
                "plan step",
                format!(
                    "has other fault flags or verdicts than the record ({} faults, {k} constraints)",
                    self.faults.len()
                ),
            ));
        }
        if self.bank.is_some() || self.shield.is_some() {
            return Err(crate::error::Error::invalid("plan step", "a plan has no bank or shield fields to record"));
        }
        self.t = t;
        self.index = step.index;
        self.x.copy_at(0, step.x);
        self.x_pred.copy_at(0, step.x_pred);
        self.y_pred.copy_at(0, step.y_pred);
        self.y.copy_at(0, step.y);
        self.now.copy_from_slice(now);
        self.alerts.copy_from_slice(alerts);
        self.faults.copy_from_slice(step.faults);
        self.missed = 0;
        Ok(())
    }
}

impl Record {
    /// Copies the values of `other`, a record of the same runtime (both clones of its record:
    /// the same dimensions, parts and names), into this one without allocating. The names are
    /// not copied.
    pub(super) fn copy_values_from(&mut self, other: &Record) {
        self.t = other.t;
        self.index = other.index;
        self.x.copy_at(0, other.x.view());
        self.x_pred.copy_at(0, other.x_pred.view());
        self.y_pred.copy_at(0, other.y_pred.view());
        self.y.copy_at(0, other.y.view());
        self.now.copy_from_slice(&other.now);
        self.alerts.copy_from_slice(&other.alerts);
        self.faults.copy_from_slice(&other.faults);
        self.missed = other.missed;
        if let (Some(b), Some(o)) = (self.bank.as_mut(), other.bank.as_ref()) {
            b.x_tolerant.copy_at(0, o.x_tolerant.view());
            b.suspects.copy_from_slice(&o.suspects);
            b.excluded.copy_from_slice(&o.excluded);
            b.assumption_refuted = o.assumption_refuted;
            b.degraded = o.degraded;
            b.hypothesis_lower.copy_from_slice(&o.hypothesis_lower);
            b.hypothesis_upper.copy_from_slice(&o.hypothesis_upper);
            b.refuted.copy_from_slice(&o.refuted);
            b.refuted_since.copy_from_slice(&o.refuted_since);
        }
        if let (Some(s), Some(o)) = (self.shield.as_mut(), other.shield.as_ref()) {
            s.decided = o.decided;
            s.accept = o.accept;
            s.certified = o.certified;
            s.steps_to_terminal = o.steps_to_terminal;
            s.command.copy_from_slice(&o.command);
        }
    }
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

    /// The names of the outputs whose measurement is certainly inconsistent (eq. 19); with the
    /// bank, the units it proves faulty (every hypothesis that leaves them healthy is refuted).
    pub fn faults(&self) -> impl Iterator<Item = &str> + '_ {
        flagged(&self.fault_names, &self.faults)
    }

    /// With the bank: the fault-tolerant interval of x\[t\], the hull of the hypotheses still
    /// standing, sound whenever at most `max_faulty` units are faulty (unless
    /// [`Record::assumption_refuted`]). None without the bank.
    pub fn x_tolerant(&self) -> Option<Intervals<'_>> {
        self.bank.as_ref().map(|b| b.x_tolerant.view())
    }

    /// With the bank: the units in an unrefuted hypothesis once the nominal one is refuted (the
    /// possible culprits). Empty without the bank.
    pub fn suspects(&self) -> impl Iterator<Item = &str> + '_ {
        flagged(&self.fault_names, self.bank.as_ref().map_or(&[][..], |b| &b.suspects))
    }

    /// With the bank: the units proven faulty and not yet re-admitted; the nominal estimate
    /// does not use them. Empty without the bank.
    pub fn excluded(&self) -> impl Iterator<Item = &str> + '_ {
        flagged(&self.fault_names, self.bank.as_ref().map_or(&[][..], |b| &b.excluded))
    }

    /// With the bank: every hypothesis has been refuted (more than `max_faulty` units are
    /// faulty, or another bound failed); `x_tolerant` is then not guaranteed and no unit is
    /// named as proven. False without the bank.
    pub fn assumption_refuted(&self) -> bool {
        self.bank.as_ref().is_some_and(|b| b.assumption_refuted)
    }

    /// With the bank: every hypothesis, nominal first, in the bank's order. Empty without it.
    pub fn hypotheses(&self) -> impl Iterator<Item = HypothesisRecord<'_>> + '_ {
        let n = self.x.len();
        let bank = self.bank.as_ref();
        let count = bank.map_or(0, |b| b.refuted.len());
        (0..count).filter_map(move |i| {
            let b = bank?;
            let range = i * n..(i + 1) * n;
            Some(HypothesisRecord {
                ignores: &b.ignores[i],
                x: Intervals::from_parts(&b.hypothesis_lower[range.clone()], &b.hypothesis_upper[range]),
                refuted: b.refuted[i],
                refuted_since: b.refuted[i].then_some(b.refuted_since[i]),
            })
        })
    }

    /// The shield's decision for this sample, when it came with a candidate command
    /// ([`super::Runtime::update_shielded`]): accepted or not, the command the plant must receive,
    /// whether a certificate covers the step.
    pub fn shield(&self) -> Option<Decision<'_>> {
        self.shield.as_ref().filter(|s| s.decided).map(|s| Decision {
            accept: s.accept,
            command: &s.command,
            certified: s.certified,
            steps_to_terminal: s.steps_to_terminal,
        })
    }

    /// True when samples before this one were missing or rejected and were predicted
    /// through without a measurement, and, with the bank, while a unit is excluded or the
    /// fault assumption is refuted.
    pub fn degraded(&self) -> bool {
        self.missed > 0 || self.bank.as_ref().is_some_and(|b| b.degraded)
    }

    /// True when some side of the state interval x\[t\] or x\[t + ts\] (or, with the bank, of
    /// `x_tolerant`) has no finite bound (it overflowed, or a bound is ±MAX, whose safe-side
    /// text is infinite): the interval is still sound, it only claims nothing on that side.
    /// Written as `null` in the record's arrays.
    pub fn unbounded(&self) -> bool {
        !self.x.view().is_bounded()
            || !self.x_pred.view().is_bounded()
            || self.x_tolerant().is_some_and(|b| !b.is_bounded())
    }

    /// How many samples before this one were predicted through without a measurement.
    pub fn missed(&self) -> u64 {
        self.missed
    }

    /// The verdict on x\[t\] of every constraint, in the order of [`Record::constraint_names`].
    pub fn verdict_values(&self) -> &[Verdict] {
        &self.now
    }

    /// One flag per constraint: its verdict on x[t + ts] is not SAFE ([`Record::alerts`] by
    /// position).
    pub fn alert_flags(&self) -> &[bool] {
        &self.alerts
    }

    /// One flag per entry of [`Record::fault_names`] ([`Record::faults`] by position).
    pub fn fault_flags(&self) -> &[bool] {
        &self.faults
    }

    /// With the bank: one flag per unit ([`Record::suspects`] by position); empty without it.
    pub fn suspect_flags(&self) -> &[bool] {
        self.bank.as_ref().map_or(&[][..], |b| &b.suspects)
    }

    /// With the bank: one flag per unit ([`Record::excluded`] by position); empty without it.
    pub fn excluded_flags(&self) -> &[bool] {
        self.bank.as_ref().map_or(&[][..], |b| &b.excluded)
    }

    /// The constraints' names, in the order of the verdicts and alerts.
    pub fn constraint_names(&self) -> &[String] {
        &self.constraint_names
    }

    /// The names faults are reported by: the outputs, or the bank's units when it runs.
    pub fn fault_names(&self) -> &[String] {
        &self.fault_names
    }
}

fn flagged<'a>(names: &'a [String], flags: &'a [bool]) -> impl Iterator<Item = &'a str> + 'a {
    names.iter().zip(flags).filter(|(_, f)| **f).map(|(n, _)| n.as_str())
}
