//! The bank's run-time step: refutation, the tolerant hull, proofs, exclusion and
//! re-admission (the method and its assumption are in [`super`]). Allocation-free per step.

use super::{FaultModel, Hypothesis};
use crate::error::{Error, Result};
use crate::interval::Intervals;
use crate::observer::setmember::{SetMember, SetMemberOptions, IGNORING_MEMBER_GENERATORS_PER_STATE};
use crate::observer::{Estimator, Observer, ObserverOptions, Step};
use crate::system::Model;
use alloc::{format, string::String, vec, vec::Vec};

mod tight;

use super::combine::{self, Combination, EstimateMut, Scalars, Structure};

/// The slices of an observer [`Step`], owned by the bank.
#[derive(Debug, Clone)]
struct Estimate {
    x_lo: Vec<f64>,
    x_hi: Vec<f64>,
    pred_lo: Vec<f64>,
    pred_hi: Vec<f64>,
    ypred_lo: Vec<f64>,
    ypred_hi: Vec<f64>,
    y_lo: Vec<f64>,
    y_hi: Vec<f64>,
    faults: Vec<bool>,
}

impl Estimate {
    fn new(n: usize, p: usize) -> Self {
        Estimate {
            x_lo: vec![0.0; n],
            x_hi: vec![0.0; n],
            pred_lo: vec![0.0; n],
            pred_hi: vec![0.0; n],
            ypred_lo: vec![0.0; p],
            ypred_hi: vec![0.0; p],
            y_lo: vec![0.0; p],
            y_hi: vec![0.0; p],
            faults: vec![false; p],
        }
    }

    fn parts(&mut self) -> EstimateMut<'_> {
        EstimateMut {
            x_lo: &mut self.x_lo,
            x_hi: &mut self.x_hi,
            pred_lo: &mut self.pred_lo,
            pred_hi: &mut self.pred_hi,
            ypred_lo: &mut self.ypred_lo,
            ypred_hi: &mut self.ypred_hi,
            y_lo: &mut self.y_lo,
            y_hi: &mut self.y_hi,
            faults: &mut self.faults,
        }
    }

    fn as_step(&self) -> Step<'_> {
        Step::from_parts(
            Intervals::from_parts(&self.x_lo, &self.x_hi),
            Intervals::from_parts(&self.pred_lo, &self.pred_hi),
            Intervals::from_parts(&self.ypred_lo, &self.ypred_hi),
            Intervals::from_parts(&self.y_lo, &self.y_hi),
            &self.faults,
        )
    }
}

/// What a step receives.
#[derive(Clone, Copy)]
enum Sample<'a> {
    Measured(&'a [f64]),
    Applied(&'a [f64], &'a [f64]),
    Missing,
}

/// Every member's records of one step (members × n or × p entries, member i's at i n or
/// i p): x\[t\], x\[t+1\], the interval y\[t\] was predicted in, y\[t+1\], the eq. 19 flags.
struct Records<'r> {
    n: usize,
    p: usize,
    now_lo: &'r mut [f64],
    now_hi: &'r mut [f64],
    next_lo: &'r mut [f64],
    next_hi: &'r mut [f64],
    yn_lo: &'r mut [f64],
    yn_hi: &'r mut [f64],
    yp_lo: &'r mut [f64],
    yp_hi: &'r mut [f64],
    flags: &'r mut [bool],
}

impl Records<'_> {
    /// Member i's records become those of its step `s`.
    fn copy(&mut self, i: usize, s: &Step<'_>) {
        let (n, p) = (self.n, self.p);
        self.now_lo[i * n..(i + 1) * n].copy_from_slice(s.x.lower());
        self.now_hi[i * n..(i + 1) * n].copy_from_slice(s.x.upper());
        self.yn_lo[i * p..(i + 1) * p].copy_from_slice(s.y.lower());
        self.yn_hi[i * p..(i + 1) * p].copy_from_slice(s.y.upper());
        self.yp_lo[i * p..(i + 1) * p].copy_from_slice(s.y_pred.lower());
        self.yp_hi[i * p..(i + 1) * p].copy_from_slice(s.y_pred.upper());
        self.flags[i * p..(i + 1) * p].copy_from_slice(s.faults);
        self.next_lo[i * n..(i + 1) * n].copy_from_slice(s.x_pred.lower());
        self.next_hi[i * n..(i + 1) * n].copy_from_slice(s.x_pred.upper());
    }
}

/// What one step of the bank reports; slices borrow the bank's buffers.
///
/// Per-unit slices are indexed like [`Bank::units`]: the declared sensor groups first, then
/// every channel in no group.
#[derive(Debug, Clone, Copy)]
pub struct BankStep<'a> {
    /// The nominal estimate: the member that uses every channel not excluded. Sound while the
    /// channels it uses are healthy (not during an undetected fault). Its `faults` are eq. 19
    /// of that member.
    pub nominal: Step<'a>,
    /// The fault-tolerant estimate: the hull of the standing members. Sound under the fault
    /// assumption (see [`super`]) unless `assumption_refuted`. Its `faults[c]`: y_c lies
    /// outside the hull of the predictions, so channel c is certainly faulty at this sample
    /// under the assumption.
    pub tolerant: Step<'a>,
    /// Units proven faulty: every hypothesis leaving the unit healthy is refuted. Under the
    /// assumption, a proven unit has been faulty at some sample (never one healthy throughout).
    pub faults: &'a [bool],
    /// Units in a standing hypothesis once the nominal one is refuted (possible culprits).
    pub suspects: &'a [bool],
    /// Units proven faulty and not yet re-admitted; the nominal estimate does not use them.
    pub excluded: &'a [bool],
    /// Per hypothesis ([`Bank::hypotheses`]): its member is running unrefuted (after this
    /// step's re-initialisations; a restarted member stands again at once).
    pub standing: &'a [bool],
    /// Per hypothesis: refuted, from the step its member was refuted until a restart of it has
    /// stood `readmit_after` consecutive measured samples (see [`super`]). `faults` and
    /// `suspects` are decided on this, so a restart alone never changes them.
    pub refuted: &'a [bool],
    /// Per hypothesis, n entries each: its member's interval of x\[t\] (the intersection of its
    /// interval and set-membership estimates when both run). Sound under that hypothesis
    /// while it is not refuted.
    pub hypothesis_lower: &'a [f64],
    /// Upper ends, as `hypothesis_lower`.
    pub hypothesis_upper: &'a [f64],
    /// The hypothesis "every unit is healthy" stood refuted at this step, before any
    /// re-initialisation: under the assumption, some unit has been faulty since its member's
    /// last start.
    pub nominal_refuted: bool,
    /// Every hypothesis was refuted at this step or since, and not every unit has been
    /// consistent for `readmit_after` samples since: more than `max_faulty` units are faulty
    /// (or another bound of the model failed). The tolerant estimate is then not guaranteed
    /// (at the refuting step it is the hull of all members, from which every member restarts)
    /// and no unit is named as proven.
    pub assumption_refuted: bool,
    /// A unit is excluded, or the assumption was refuted.
    pub degraded: bool,
    /// Verdicts should use the tolerant estimate: the fault model asks for it always, or some
    /// hypothesis was refuted at this step, or `degraded`.
    pub use_tolerant: bool,
}

impl<'a> BankStep<'a> {
    /// The estimate verdicts and alerts should use (see `use_tolerant`).
    pub fn for_verdicts(&self) -> &Step<'a> {
        if self.use_tolerant {
            &self.tolerant
        } else {
            &self.nominal
        }
    }
}

/// A bank of interval observers, one per fault hypothesis (see [`super`]).
#[derive(Debug, Clone)]
pub struct Bank {
    n: usize,
    p: usize,
    readmit_after: u32,
    tolerant_verdicts: bool,
    units: Vec<Vec<usize>>,
    unit_names: Vec<Option<String>>,
    hypotheses: Vec<Hypothesis>,
    members: Vec<Observer>,
    /// With `Estimator::Zonotope`: per hypothesis, a set-membership estimator that never uses
    /// its channels (empty otherwise).
    tight: Vec<SetMember>,
    /// Per hypothesis: its set-membership estimator holds a sound set (false after a hull it
    /// could not take, until it restarts from its interval member's prediction).
    tight_valid: Vec<bool>,
    /// members × units: member i does not use unit u.
    ignores: Vec<bool>,
    /// members × p: member i uses channel c.
    trusts: Vec<bool>,
    standing: Vec<bool>,
    was_standing: Vec<bool>,
    reinitialised: Vec<bool>,
    /// members × n and × p: each member's x[t], the interval it predicted for y[t], its
    /// prediction of y[t+1], its eq. 19 flags.
    now_lo: Vec<f64>,
    now_hi: Vec<f64>,
    yn_lo: Vec<f64>,
    yn_hi: Vec<f64>,
    yp_lo: Vec<f64>,
    yp_hi: Vec<f64>,
    flags: Vec<bool>,
    /// Per unit: consecutive consistent samples in which it was not proven faulty.
    counters: Vec<u32>,
    /// Per member: consecutive samples refuted.
    refuted_for: Vec<u32>,
    /// Per hypothesis: refuted and not yet cleared by a restart that stood (latched).
    refuted: Vec<bool>,
    /// Per hypothesis: consecutive measured samples its member has stood since it was refuted.
    stood_for: Vec<u32>,
    /// members × n: each member's prediction of x[t+1] (intersected when both estimators run).
    next_lo: Vec<f64>,
    next_hi: Vec<f64>,
    proven: Vec<bool>,
    suspects: Vec<bool>,
    excluded: Vec<bool>,
    inconsistent: Vec<bool>,
    nominal: Estimate,
    tolerant: Estimate,
    /// The nominal member, the latched refutation of the assumption, the verdicts' estimate.
    scalars: Scalars,
    /// The units flattened for [`combine::Structure`].
    unit_starts: Vec<usize>,
    unit_channels: Vec<usize>,
}

impl Bank {
    /// Builds the bank from the hypotheses of [`super::design_hypotheses`] for the same
    /// `model` and `faults`. The nominal member runs with `options`; the others without
    /// measurement refinement (it would use the channels they must ignore). With
    /// `options.estimator` = `Estimator::Zonotope`, every hypothesis also runs a
    /// [`SetMember`] (L = 0, that generator budget and `options.bound_method`) that never uses
    /// its channels, intersected with its interval member at every step (see [`super`]).
    pub fn new(
        model: &Model,
        hypotheses: Vec<Hypothesis>,
        options: ObserverOptions,
        faults: &FaultModel,
    ) -> Result<Bank> {
        let (n, p) = (model.n(), model.p());
        faults.validate(p)?;
        let units = faults.units(p);
        let expected = super::subsets(units.len(), faults.max_faulty);
        if hypotheses.len() != expected.len() || hypotheses.iter().zip(&expected).any(|(h, e)| &h.units != e) {
            return Err(Error::invalid(
                "hypotheses",
                format!("expected the {} hypotheses of the fault model, in order", expected.len()),
            ));
        }
        let h_count = hypotheses.len();
        let mut members = Vec::with_capacity(h_count);
        let mut tight = Vec::new();
        let mut ignores = vec![false; h_count * units.len()];
        let mut trusts = vec![true; h_count * p];
        for (i, h) in hypotheses.iter().enumerate() {
            let member_options = if h.units.is_empty() {
                options
            } else {
                ObserverOptions { refine_with_measurement: false, ..options }
            };
            if let Some(c) = h.channels.iter().find(|&&c| (0..model.n()).any(|r| h.gain.l()[(r, c)] != 0.0)) {
                return Err(Error::invalid(
                    format!("hypotheses[{i}].gain"),
                    format!("uses channel {c}, which the hypothesis may not trust"),
                ));
            }
            members.push(Observer::new(model, &h.gain, member_options)?);
            if let Estimator::Zonotope { generators } = options.estimator {
                // a member that ignores channels learns their states through the others' strips
                // and their memory λ, which needs the correlations of more generators
                let generators = if h.channels.is_empty() {
                    generators
                } else {
                    generators.max(IGNORING_MEMBER_GENERATORS_PER_STATE * model.n())
                };
                let sm = SetMemberOptions { generators, bound_method: options.bound_method };
                tight.push(SetMember::ignoring(model, None, sm, &h.channels)?);
            }
            for &u in &h.units {
                ignores[i * units.len() + u] = true;
            }
            for &c in &h.channels {
                trusts[i * p + c] = false;
            }
        }
        let unit_names = faults
            .groups
            .iter()
            .map(|g| Some(g.name.clone()))
            .chain(core::iter::repeat(None))
            .take(units.len())
            .collect();
        let u = units.len();
        let unit_starts: Vec<usize> = core::iter::once(0)
            .chain(units.iter().scan(0, |at, c| {
                *at += c.len();
                Some(*at)
            }))
            .collect();
        let unit_channels: Vec<usize> = units.iter().flatten().copied().collect();
        let mut bank = Bank {
            n,
            p,
            readmit_after: faults.readmit_after,
            tolerant_verdicts: faults.tolerant_verdicts,
            units,
            unit_names,
            hypotheses,
            members,
            tight,
            tight_valid: vec![true; h_count],
            ignores,
            trusts,
            standing: vec![true; h_count],
            was_standing: vec![true; h_count],
            reinitialised: vec![false; h_count],
            now_lo: vec![0.0; h_count * n],
            now_hi: vec![0.0; h_count * n],
            yn_lo: vec![0.0; h_count * p],
            yn_hi: vec![0.0; h_count * p],
            yp_lo: vec![0.0; h_count * p],
            yp_hi: vec![0.0; h_count * p],
            flags: vec![false; h_count * p],
            counters: vec![0; u],
            refuted_for: vec![0; h_count],
            refuted: vec![false; h_count],
            stood_for: vec![0; h_count],
            next_lo: vec![0.0; h_count * n],
            next_hi: vec![0.0; h_count * n],
            proven: vec![false; u],
            suspects: vec![false; u],
            excluded: vec![false; u],
            inconsistent: vec![false; u],
            nominal: Estimate::new(n, p),
            tolerant: Estimate::new(n, p),
            scalars: Scalars {
                nominal_member: Some(0),
                assumption_refuted: false,
                use_tolerant: faults.tolerant_verdicts,
            },
            unit_starts,
            unit_channels,
        };
        bank.reset();
        Ok(bank)
    }

    /// Designs every hypothesis' gain ([`super::design_hypotheses`]) and builds the bank.
    #[cfg(feature = "std")]
    pub fn design(
        model: &Model,
        nominal: &crate::design::Gain,
        method: &crate::design::DesignMethod,
        options: ObserverOptions,
        faults: &FaultModel,
    ) -> Result<Bank> {
        let hypotheses = super::design_hypotheses(model, nominal, method, faults)?;
        Bank::new(model, hypotheses, options, faults)
    }

    /// Back to t = 0: every member at [x̲0, x̄0], every hypothesis standing, nothing excluded.
    pub fn reset(&mut self) {
        self.members.iter_mut().for_each(Observer::reset);
        self.tight.iter_mut().for_each(SetMember::reset);
        self.tight_valid.fill(true);
        combine::reset(
            self.tolerant_verdicts,
            &mut self.standing,
            &mut self.refuted,
            &mut self.stood_for,
            &mut self.counters,
            &mut self.refuted_for,
            [&mut self.proven, &mut self.suspects, &mut self.excluded],
            &mut self.scalars,
        );
    }

    /// Calls `visit(i, x)` with member i's current state interval (x at the next measurement),
    /// in the order of [`Bank::hypotheses`].
    #[cfg(feature = "std")]
    pub(crate) fn visit_states(&self, mut visit: impl FnMut(usize, Intervals<'_>)) {
        for (i, member) in self.members.iter().enumerate() {
            visit(i, member.state());
        }
    }

    /// Every member's state interval becomes its hull with its block of [lower, upper]
    /// (members × n, in the order of [`Bank::hypotheses`]): for states that may be any of
    /// several sound intervals.
    #[cfg(feature = "std")]
    pub(crate) fn hull_states(&mut self, lower: &[f64], upper: &[f64]) {
        let n = self.n;
        for (i, member) in self.members.iter_mut().enumerate() {
            member.hull_state(&lower[i * n..(i + 1) * n], &upper[i * n..(i + 1) * n]);
        }
        for (i, member) in self.tight.iter_mut().enumerate() {
            // (an end that is not finite cannot be set: the set-membership estimator is then
            // not used until it restarts from its interval member)
            if member.hull_state(&lower[i * n..(i + 1) * n], &upper[i * n..(i + 1) * n]).is_err() {
                self.tight_valid[i] = false;
            }
        }
    }

    /// The members' interval observers, in the order of [`Bank::hypotheses`].
    #[cfg(feature = "std")]
    pub(crate) fn members(&self) -> &[Observer] {
        &self.members
    }

    /// The bank's structure: dimensions, units and what each member trusts.
    #[cfg(feature = "std")]
    pub(crate) fn structure(&self) -> Structure<'_> {
        Structure {
            states: self.n,
            outputs: self.p,
            readmit_after: self.readmit_after,
            tolerant_verdicts: self.tolerant_verdicts,
            unit_starts: &self.unit_starts,
            unit_channels: &self.unit_channels,
            ignores: &self.ignores,
            trusts: &self.trusts,
        }
    }

    /// True when every hypothesis also runs a set-membership estimator
    /// (`Estimator::Zonotope`).
    pub fn tight(&self) -> bool {
        !self.tight.is_empty()
    }

    /// The units: channels of each declared group, then one per channel in no group.
    pub fn units(&self) -> &[Vec<usize>] {
        &self.units
    }

    /// The declared name of unit `u` (None for a single channel in no group).
    pub fn unit_name(&self, u: usize) -> Option<&str> {
        self.unit_names.get(u).and_then(|n| n.as_deref())
    }

    /// The hypotheses, nominal first; one observer update each per step.
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hypotheses
    }

    /// One step with measurement y\[t\] and input bounds u\[t\] ∈ \[u_lower, u_upper\]. Errors
    /// (wrong length, NaN/Inf, inverted bounds) are found before any member changes.
    pub fn step(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Result<BankStep<'_>> {
        self.advance(Sample::Measured(y), u_lower, u_upper)
    }

    /// [`Bank::step`] with the network's (clipped) output that reached the plant known
    /// ([`Observer::step_with_applied_output`]).
    pub fn step_with_applied_output(
        &mut self,
        y: &[f64],
        u_lower: &[f64],
        u_upper: &[f64],
        applied: &[f64],
    ) -> Result<BankStep<'_>> {
        self.advance(Sample::Applied(y, applied), u_lower, u_upper)
    }

    /// One step without a measurement: every member predicts open loop; nothing is refuted
    /// and the consistency counts do not advance.
    ///
    /// The open-loop prediction bounds the network from the state interval
    /// ([`Observer::step_without_measurement`]). When the network reads the measurement
    /// (`NetworkInput::Measurement`, a controller) and a channel it reads is faulty, what it
    /// read is not bounded by that, so the tolerant estimate of such a step is guaranteed only
    /// when the channels the network reads are healthy.
    pub fn step_without_measurement(&mut self, u_lower: &[f64], u_upper: &[f64]) -> Result<BankStep<'_>> {
        self.advance(Sample::Missing, u_lower, u_upper)
    }

    /// One step of the bank: the members, then the tolerant estimate, the units' evidence,
    /// re-admissions and the nominal estimate, in that order.
    fn advance(&mut self, sample: Sample<'_>, u_lower: &[f64], u_upper: &[f64]) -> Result<BankStep<'_>> {
        combine::begin(&self.standing, &mut self.was_standing, &mut self.reinitialised);
        self.step_members(sample, u_lower, u_upper)?;
        let measured = match sample {
            Sample::Measured(y) | Sample::Applied(y, _) => Some(y),
            Sample::Missing => None,
        };
        let (mut c, members, tight, tight_valid) = self.combination();
        // member i (both estimators) restarts from the tolerant prediction
        let outcome = c.finish(measured, |i, lo, hi| {
            let ok = members[i].set_state(lo, hi).is_ok();
            if ok {
                if let Some(member) = tight.get_mut(i) {
                    // (the same box, already checked)
                    tight_valid[i] = member.set_state(lo, hi).is_ok();
                }
            }
            ok
        });
        Ok(BankStep {
            nominal: self.nominal.as_step(),
            tolerant: self.tolerant.as_step(),
            faults: &self.proven,
            suspects: &self.suspects,
            excluded: &self.excluded,
            standing: &self.standing,
            refuted: &self.refuted,
            hypothesis_lower: &self.now_lo,
            hypothesis_upper: &self.now_hi,
            nominal_refuted: outcome.nominal_refuted,
            assumption_refuted: self.scalars.assumption_refuted,
            degraded: outcome.degraded,
            use_tolerant: self.scalars.use_tolerant,
        })
    }

    /// Steps every member and records its intervals and fault flags; a member stops standing
    /// when a channel it trusts is outside its predicted output interval (a sound refutation).
    fn step_members(&mut self, sample: Sample<'_>, u_lower: &[f64], u_upper: &[f64]) -> Result<()> {
        let (n, p) = (self.n, self.p);
        let count = self.members.len();
        for i in 0..count {
            let (first, rest) = self.members.split_at_mut(1);
            // the first member validates the input (errors leave every member unchanged); a
            // network reading y is bounded once, by it, for every member (the same model)
            let s = match (i, sample) {
                (0, Sample::Measured(y)) => first[0].step(y, u_lower, u_upper)?,
                (0, Sample::Applied(y, a)) => first[0].step_with_applied_output(y, u_lower, u_upper, a)?,
                (0, Sample::Missing) => first[0].step_without_measurement(u_lower, u_upper)?,
                (_, Sample::Measured(y)) => match first[0].measured_network_stage() {
                    Some(h) => rest[i - 1].step_with_network_stage(y, u_lower, u_upper, h),
                    None => rest[i - 1].step_prechecked(y, u_lower, u_upper),
                },
                (_, Sample::Applied(y, a)) => rest[i - 1].step_with_applied_output(y, u_lower, u_upper, a)?,
                (_, Sample::Missing) => rest[i - 1].step_without_measurement_prechecked(u_lower, u_upper),
            };
            let mut records = Records {
                n,
                p,
                now_lo: &mut self.now_lo,
                now_hi: &mut self.now_hi,
                next_lo: &mut self.next_lo,
                next_hi: &mut self.next_hi,
                yn_lo: &mut self.yn_lo,
                yn_hi: &mut self.yn_hi,
                yp_lo: &mut self.yp_lo,
                yp_hi: &mut self.yp_hi,
                flags: &mut self.flags,
            };
            let disjoint = if self.tight.is_empty() {
                records.copy(i, &s);
                false
            } else {
                let met = tight::step_tight(
                    &mut self.tight,
                    &mut self.tight_valid,
                    i,
                    &s,
                    sample,
                    (u_lower, u_upper),
                    &mut records,
                )?;
                // the interval member continues from the intersection; its own state stays in
                // the records when that cannot be set (not finite) or was not taken
                let continues = met.is_some() && {
                    let (lo, hi) = (&self.next_lo[i * n..(i + 1) * n], &self.next_hi[i * n..(i + 1) * n]);
                    self.members[i].set_state(lo, hi).is_ok()
                };
                if !continues {
                    let state = self.members[i].state();
                    self.next_lo[i * n..(i + 1) * n].copy_from_slice(state.lower());
                    self.next_hi[i * n..(i + 1) * n].copy_from_slice(state.upper());
                }
                met.unwrap_or(false)
            };
            // refutation: a trusted channel outside this member's predicted output interval,
            // or its estimates contradict each other or the measurement
            let structure = Structure {
                states: n,
                outputs: p,
                readmit_after: self.readmit_after,
                tolerant_verdicts: self.tolerant_verdicts,
                unit_starts: &self.unit_starts,
                unit_channels: &self.unit_channels,
                ignores: &self.ignores,
                trusts: &self.trusts,
            };
            combine::refute(&structure, &self.flags, &mut self.standing, i, disjoint);
        }
        Ok(())
    }

    /// The combination's buffers, borrowed from the bank's fields.
    fn combination(&mut self) -> (Combination<'_>, &mut Vec<Observer>, &mut Vec<SetMember>, &mut Vec<bool>) {
        let structure = Structure {
            states: self.n,
            outputs: self.p,
            readmit_after: self.readmit_after,
            tolerant_verdicts: self.tolerant_verdicts,
            unit_starts: &self.unit_starts,
            unit_channels: &self.unit_channels,
            ignores: &self.ignores,
            trusts: &self.trusts,
        };
        let c = Combination {
            structure,
            now_lo: &self.now_lo,
            now_hi: &self.now_hi,
            next_lo: &self.next_lo,
            next_hi: &self.next_hi,
            yn_lo: &self.yn_lo,
            yn_hi: &self.yn_hi,
            yp_lo: &self.yp_lo,
            yp_hi: &self.yp_hi,
            flags: &self.flags,
            standing: &mut self.standing,
            was_standing: &mut self.was_standing,
            reinitialised: &mut self.reinitialised,
            refuted: &mut self.refuted,
            refuted_for: &mut self.refuted_for,
            stood_for: &mut self.stood_for,
            proven: &mut self.proven,
            suspects: &mut self.suspects,
            excluded: &mut self.excluded,
            inconsistent: &mut self.inconsistent,
            counters: &mut self.counters,
            scalars: &mut self.scalars,
            tolerant: self.tolerant.parts(),
            nominal: self.nominal.parts(),
        };
        (c, &mut self.members, &mut self.tight, &mut self.tight_valid)
    }
}
