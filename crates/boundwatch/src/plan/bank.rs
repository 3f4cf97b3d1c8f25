//! The bank of interval observers as borrowed constants (docs/method.md §8.1): one [`Plan`]
//! per fault hypothesis (its step map with its gain, the network and boxes shared in value),
//! the units and what each member trusts, and the bank's combination.
//!
//! Invariant (records equal the runtime's): every member steps with [`Plan::advance`], the
//! functions of the runtime's observers, and the combination (refutation, the tolerant hull,
//! proofs, suspects, exclusion, re-admission after `readmit_after`, the nominal member) is
//! [`crate::observer::bank::combine`], the very code [`crate::observer::bank::Bank`] runs; so a
//! bank plan exported from a system file gives the runtime's bank records bit for bit, for
//! the samples of a stream on its grid with none missing. `core` only, no allocation.

use super::{ConstraintList, Plan, PlanError, StageList, StagePlan, State};
use crate::interval::Intervals;
use crate::monitor::ConstraintRef;
use crate::monitor::Verdict;
use crate::observer::bank::combine::{self, Combination, EstimateMut, Scalars, Structure};

/// The members of a bank plan, read by index: a slice of [`Plan`] (the Rust export), or a
/// host's own descriptors read in place (the C interface), as [`super::StageList`].
pub trait MemberList {
    /// The members' network stages.
    type Stages: StageList;
    /// The members' constraints.
    type Constraints: ConstraintList;
    /// The number of members.
    fn count(&self) -> usize;
    /// Member `i` (below [`MemberList::count`]).
    fn member(&self, i: usize) -> Plan<'_, Self::Stages, Self::Constraints>;
}

impl<'a> MemberList for &'a [Plan<'a>] {
    type Stages = &'a [StagePlan<'a>];
    type Constraints = &'a [ConstraintRef<'a>];

    #[inline]
    fn count(&self) -> usize {
        self.len()
    }

    #[inline]
    fn member(&self, i: usize) -> Plan<'_, Self::Stages, Self::Constraints> {
        self[i]
    }
}

/// A bank of interval observers as borrowed constants; see the module documentation.
///
/// The members are read through [`MemberList`]: a slice by default, a host's descriptors read
/// in place otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankPlan<'a, M = &'a [Plan<'a>]> {
    /// One plan per hypothesis, nominal first (the order of the runtime's hypotheses); the
    /// first one's constraints give the verdicts.
    pub members: M,
    /// Consecutive consistent samples before re-admission (at least 1).
    pub readmit_after: u32,
    /// Verdicts always use the tolerant estimate.
    pub tolerant_verdicts: bool,
    /// Unit u's channels are `unit_channels[unit_starts[u]..unit_starts[u + 1]]`.
    pub unit_starts: &'a [usize],
    /// The units' channels, unit after unit.
    pub unit_channels: &'a [usize],
    /// members × units: member i does not use unit u.
    pub ignores: &'a [bool],
    /// members × p: member i uses channel c.
    pub trusts: &'a [bool],
}

/// The sizes of the buffers of a [`BankState`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BankSizes {
    /// f64 entries of one member's work buffer.
    pub member_work: usize,
    /// f64 entries of the work buffer (every member's, then the bank's).
    pub work: usize,
    /// Pairs of f64 (the kernel's scratch, shared by the members).
    pub pairs: usize,
    /// Flags (the members' fault flags, then the bank's).
    pub flags: usize,
    /// Counts (u32).
    pub counts: usize,
}

impl BankSizes {
    /// The state's bytes: the buffers plus the [`BankState`] struct that borrows them.
    pub const fn bytes(&self) -> usize {
        (self.work + 2 * self.pairs) * core::mem::size_of::<f64>()
            + self.flags
            + self.counts * core::mem::size_of::<u32>()
            + core::mem::size_of::<BankState<'_>>()
    }
}

/// The run-time state of a bank plan, in caller-provided buffers.
#[derive(Debug)]
pub struct BankState<'s> {
    work: &'s mut [f64],
    pairs: &'s mut [[f64; 2]],
    flags: &'s mut [bool],
    counts: &'s mut [u32],
    current: usize,
    steps: u64,
    scalars: Scalars,
    /// The plan's sizes (computed once, when the state is made or resumed).
    sizes: BankSizes,
}

/// One estimate of a bank step.
#[derive(Debug, Clone, Copy)]
pub struct BankEstimate<'s> {
    /// The interval of x\[t\].
    pub x: Intervals<'s>,
    /// The interval of x\[t+1\].
    pub x_pred: Intervals<'s>,
    /// The interval of y\[t+1\].
    pub y_pred: Intervals<'s>,
    /// The interval y\[t\] was predicted in.
    pub y: Intervals<'s>,
    /// Per output, a certain fault (see [`crate::observer::bank::BankStep`]).
    pub faults: &'s [bool],
}

/// What one [`BankPlan::step`] reports; the fields mean those of
/// [`crate::observer::bank::BankStep`] (per-unit slices in the plan's unit order).
#[derive(Debug, Clone, Copy)]
pub struct BankPlanStep<'s> {
    /// The nominal estimate.
    pub nominal: BankEstimate<'s>,
    /// The fault-tolerant estimate.
    pub tolerant: BankEstimate<'s>,
    /// Units proven faulty.
    pub faults: &'s [bool],
    /// Possible culprits.
    pub suspects: &'s [bool],
    /// Units excluded from the nominal estimate.
    pub excluded: &'s [bool],
    /// Per hypothesis: its member is running unrefuted.
    pub standing: &'s [bool],
    /// Per hypothesis: refuted (latched until a restart stood `readmit_after` samples).
    pub refuted: &'s [bool],
    /// Per hypothesis, n entries each: its member's interval of x\[t\].
    pub hypothesis_lower: &'s [f64],
    /// Upper ends, as `hypothesis_lower`.
    pub hypothesis_upper: &'s [f64],
    /// The nominal hypothesis stood refuted at this step.
    pub nominal_refuted: bool,
    /// More than the fault model's faulty units (or another bound failed).
    pub assumption_refuted: bool,
    /// A unit is excluded, or the assumption was refuted.
    pub degraded: bool,
    /// Verdicts use the tolerant estimate.
    pub use_tolerant: bool,
    /// The sample's index (0 for the first).
    pub index: u64,
}

impl<'s> BankPlanStep<'s> {
    /// The estimate verdicts and alerts use.
    pub fn for_verdicts(&self) -> &BankEstimate<'s> {
        if self.use_tolerant {
            &self.tolerant
        } else {
            &self.nominal
        }
    }
}

/// Splits `n` entries off the front of `rest`.
fn take<'w, T>(rest: &mut &'w mut [T], n: usize) -> &'w mut [T] {
    let (head, tail) = core::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

/// The state's buffers carved into their parts.
struct Parts<'w> {
    members: &'w mut [f64],
    member_flags: &'w mut [bool],
    rec: [&'w mut [f64]; 8],
    estimates: [[&'w mut [f64]; 8]; 2],
    estimate_faults: [&'w mut [bool]; 2],
    per_member: [&'w mut [bool]; 4],
    per_unit: [&'w mut [bool]; 4],
    counts: [&'w mut [u32]; 3],
}

fn estimate<'e>(v: &'e mut [&mut [f64]; 8], faults: &'e mut [bool]) -> EstimateMut<'e> {
    let [x_lo, x_hi, pred_lo, pred_hi, ypred_lo, ypred_hi, y_lo, y_hi] = v;
    EstimateMut { x_lo, x_hi, pred_lo, pred_hi, ypred_lo, ypred_hi, y_lo, y_hi, faults }
}

fn view<'e>(v: [&'e [f64]; 8], faults: &'e [bool]) -> BankEstimate<'e> {
    let [x_lo, x_hi, pred_lo, pred_hi, ypred_lo, ypred_hi, y_lo, y_hi] = v;
    BankEstimate {
        x: Intervals::from_parts(x_lo, x_hi),
        x_pred: Intervals::from_parts(pred_lo, pred_hi),
        y_pred: Intervals::from_parts(ypred_lo, ypred_hi),
        y: Intervals::from_parts(y_lo, y_hi),
        faults,
    }
}

impl<'a, M: MemberList> BankPlan<'a, M> {
    /// (members, n, p); zeros for a bank with no member (refused by [`BankPlan::check`]).
    fn dims(&self) -> (usize, usize, usize) {
        if self.members.count() == 0 {
            return (0, 0, 0);
        }
        let first = self.members.member(0);
        (self.members.count(), first.states, first.outputs)
    }

    fn units(&self) -> usize {
        self.unit_starts.len().saturating_sub(1)
    }

    fn structure(&self) -> Structure<'a> {
        let (_, n, p) = self.dims();
        Structure {
            states: n,
            outputs: p,
            readmit_after: self.readmit_after,
            tolerant_verdicts: self.tolerant_verdicts,
            unit_starts: self.unit_starts,
            unit_channels: self.unit_channels,
            ignores: self.ignores,
            trusts: self.trusts,
        }
    }

    /// Checks every member ([`Plan::check`]), that they share the dimensions, input bounds
    /// and constraints' count, and the units and flags' consistency. [`BankState::new`] calls
    /// it.
    pub fn check(&self) -> Result<(), PlanError> {
        if self.members.count() == 0 {
            return Err(PlanError::Plan { at: "members", problem: "has no member" });
        }
        let first = self.members.member(0);
        for i in 0..self.members.count() {
            let m = self.members.member(i);
            m.check()?;
            let same = m.states == first.states
                && m.outputs == first.outputs
                && m.inputs == first.inputs
                && m.u_lower == first.u_lower
                && m.u_upper == first.u_upper
                && m.constraints.count() == first.constraints.count();
            if !same {
                return Err(PlanError::Plan { at: "members", problem: "differ in their dimensions or input bounds" });
            }
        }
        if self.readmit_after == 0 {
            return Err(PlanError::Plan { at: "readmit_after", problem: "must be at least 1" });
        }
        let (h, _, p) = self.dims();
        let units = self.units();
        let starts_ok = self.unit_starts.first() == Some(&0)
            && self.unit_starts.windows(2).all(|w| w[0] <= w[1])
            && self.unit_starts.last() == Some(&self.unit_channels.len());
        if units == 0 || !starts_ok || self.unit_channels.iter().any(|&c| c >= p) {
            return Err(PlanError::Plan { at: "units", problem: "has a start or a channel out of range" });
        }
        if self.ignores.len() != h * units {
            return Err(PlanError::Plan { at: "ignores", problem: "needs members × units entries" });
        }
        if self.trusts.len() != h * p {
            return Err(PlanError::Plan { at: "trusts", problem: "needs members × outputs entries" });
        }
        Ok(())
    }

    /// The sizes of the state's buffers.
    pub fn sizes(&self) -> BankSizes {
        let (h, n, p) = self.dims();
        let u = self.units();
        let (mut member_work, mut pairs) = (0, 0);
        for i in 0..self.members.count() {
            let s = self.members.member(i).sizes();
            (member_work, pairs) = (member_work.max(s.work), pairs.max(s.pairs));
        }
        let work = h * member_work + 4 * h * (n + p) + 2 * (4 * n + 4 * p);
        BankSizes { member_work, work, pairs, flags: h * p + 4 * h + 4 * u + 2 * p, counts: 2 * h + u }
    }

    fn parts<'w>(
        &self,
        sizes: &BankSizes,
        work: &'w mut [f64],
        flags: &'w mut [bool],
        counts: &'w mut [u32],
    ) -> Parts<'w> {
        let (h, n, p) = self.dims();
        let u = self.units();
        let mut w = work;
        let members = take(&mut w, h * sizes.member_work);
        let rec = [
            take(&mut w, h * n),
            take(&mut w, h * n),
            take(&mut w, h * n),
            take(&mut w, h * n),
            take(&mut w, h * p),
            take(&mut w, h * p),
            take(&mut w, h * p),
            take(&mut w, h * p),
        ];
        let mut est = || {
            [
                take(&mut w, n),
                take(&mut w, n),
                take(&mut w, n),
                take(&mut w, n),
                take(&mut w, p),
                take(&mut w, p),
                take(&mut w, p),
                take(&mut w, p),
            ]
        };
        let estimates = [est(), est()];
        let mut f = flags;
        let member_flags = take(&mut f, h * p);
        let per_member = [take(&mut f, h), take(&mut f, h), take(&mut f, h), take(&mut f, h)];
        let per_unit = [take(&mut f, u), take(&mut f, u), take(&mut f, u), take(&mut f, u)];
        let estimate_faults = [take(&mut f, p), take(&mut f, p)];
        let mut c = counts;
        let counts = [take(&mut c, h), take(&mut c, h), take(&mut c, u)];
        Parts { members, member_flags, rec, estimates, estimate_faults, per_member, per_unit, counts }
    }

    /// One sample, as [`Plan::step`]: writes the verdict of every constraint on the estimate
    /// for verdicts and its alert. Allocation-free, `core` only. Errors leave the state
    /// unchanged.
    pub fn step<'s>(
        &self,
        state: &'s mut BankState<'_>,
        y: &[f64],
        u: Option<&[f64]>,
        now: &mut [Verdict],
        alerts: &mut [bool],
    ) -> Result<BankPlanStep<'s>, PlanError> {
        super::check_verdicts(self.constraint_count(), now, alerts)?;
        let step = self.advance(state, y, u)?;
        super::write_verdicts(now, alerts, |j| self.judge(&step, j));
        Ok(step)
    }

    /// Constraint `k`'s verdict on the step's estimate for verdicts and its alert.
    #[inline]
    pub fn judge(&self, step: &BankPlanStep<'_>, k: usize) -> (Verdict, bool) {
        let e = step.for_verdicts();
        let (now, _, alert) = self.members.member(0).constraints.constraint(k).judge((e.x, e.y), (e.x_pred, e.y_pred));
        (now, alert)
    }

    /// The number of constraints (verdicts and alerts).
    pub fn constraint_count(&self) -> usize {
        if self.members.count() == 0 {
            return 0;
        }
        self.members.member(0).constraints.count()
    }

    /// The number of units (the entries of a step's faults, suspects and exclusions).
    pub fn unit_count(&self) -> usize {
        self.units()
    }

    /// [`BankPlan::step`] without the verdicts.
    pub fn advance<'s>(
        &self,
        state: &'s mut BankState<'_>,
        y: &[f64],
        u: Option<&[f64]>,
    ) -> Result<BankPlanStep<'s>, PlanError> {
        let (h, n, p) = self.dims();
        let mw = state.sizes.member_work;
        let structure = self.structure();
        let (current, steps) = (state.current, state.steps);
        let Parts { members, member_flags, rec, estimates, estimate_faults, per_member, per_unit, counts } =
            self.parts(&state.sizes, state.work, state.flags, state.counts);
        let [now_lo, now_hi, next_lo, next_hi, yn_lo, yn_hi, yp_lo, yp_hi] = rec;
        let [standing, was_standing, reinitialised, refuted] = per_member;
        let pairs = &mut *state.pairs;
        for i in 0..h {
            let mut ms = State {
                work: &mut members[i * mw..(i + 1) * mw],
                pairs: &mut *pairs,
                faults: &mut member_flags[i * p..(i + 1) * p],
                current,
                steps,
            };
            // the first member validates the sample (an error changes nothing): the others
            // have the same dimensions and bounds
            let s = self.members.member(i).advance(&mut ms, y, u)?;
            if i == 0 {
                combine::begin(standing, was_standing, reinitialised);
            }
            now_lo[i * n..(i + 1) * n].copy_from_slice(s.x.lower());
            now_hi[i * n..(i + 1) * n].copy_from_slice(s.x.upper());
            next_lo[i * n..(i + 1) * n].copy_from_slice(s.x_pred.lower());
            next_hi[i * n..(i + 1) * n].copy_from_slice(s.x_pred.upper());
            yn_lo[i * p..(i + 1) * p].copy_from_slice(s.y.lower());
            yn_hi[i * p..(i + 1) * p].copy_from_slice(s.y.upper());
            yp_lo[i * p..(i + 1) * p].copy_from_slice(s.y_pred.lower());
            yp_hi[i * p..(i + 1) * p].copy_from_slice(s.y_pred.upper());
            combine::refute(&structure, member_flags, standing, i, false);
        }
        let next = 1 - current;
        let [mut tol, mut nom] = estimates;
        let [t_faults, n_faults] = estimate_faults;
        let [proven, suspects, excluded, inconsistent] = per_unit;
        let [refuted_for, stood_for, counters] = counts;
        let outcome = {
            let mut c = Combination {
                structure,
                now_lo,
                now_hi,
                next_lo,
                next_hi,
                yn_lo,
                yn_hi,
                yp_lo,
                yp_hi,
                flags: member_flags,
                standing: &mut *standing,
                was_standing,
                reinitialised,
                refuted: &mut *refuted,
                refuted_for,
                stood_for,
                proven: &mut *proven,
                suspects: &mut *suspects,
                excluded: &mut *excluded,
                inconsistent,
                counters,
                scalars: &mut state.scalars,
                tolerant: estimate(&mut tol, &mut *t_faults),
                nominal: estimate(&mut nom, &mut *n_faults),
            };
            c.finish(Some(y), |i, lo, hi| {
                let mut ms = State {
                    work: &mut members[i * mw..(i + 1) * mw],
                    pairs: &mut *pairs,
                    faults: &mut [],
                    current: next,
                    steps: steps + 1,
                };
                ms.set_current(&self.members.member(i), lo, hi)
            })
        };
        state.current = next;
        state.steps = steps + 1;
        let shared = |v: [&'s mut [f64]; 8]| v.map(|s| &*s);
        Ok(BankPlanStep {
            nominal: view(shared(nom), n_faults),
            tolerant: view(shared(tol), t_faults),
            faults: proven,
            suspects,
            excluded,
            standing,
            refuted,
            hypothesis_lower: now_lo,
            hypothesis_upper: now_hi,
            nominal_refuted: outcome.nominal_refuted,
            assumption_refuted: state.scalars.assumption_refuted,
            degraded: outcome.degraded,
            use_tolerant: state.scalars.use_tolerant,
            index: steps,
        })
    }
}

impl BankPlan<'_> {
    /// The bytes of the plan's constants, every member's own (arrays equal in value counted
    /// once per member), the units, the flags and this struct.
    pub fn constant_bytes(&self) -> usize {
        use core::mem::{size_of, size_of_val};
        self.members.iter().map(Plan::constant_bytes).sum::<usize>()
            + size_of::<BankPlan<'_>>()
            + size_of_val(self.unit_starts)
            + size_of_val(self.unit_channels)
            + size_of_val(self.ignores)
            + size_of_val(self.trusts)
    }
}

impl<'s> BankState<'s> {
    /// The state of `plan` at t = 0 in the given buffers (lengths at least those of
    /// [`BankPlan::sizes`]).
    ///
    /// Errors: a plan that fails [`BankPlan::check`], a buffer too short.
    pub fn new<M: MemberList>(
        plan: &BankPlan<'_, M>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
        flags: &'s mut [bool],
        counts: &'s mut [u32],
    ) -> Result<BankState<'s>, PlanError> {
        plan.check()?;
        let sizes = plan.sizes();
        check_buffers(&sizes, [work.len(), pairs.len(), flags.len(), counts.len()])?;
        let scalars =
            Scalars { nominal_member: Some(0), assumption_refuted: false, use_tolerant: plan.tolerant_verdicts };
        let mut state = BankState {
            work: &mut work[..sizes.work],
            pairs,
            flags: &mut flags[..sizes.flags],
            counts: &mut counts[..sizes.counts],
            current: 0,
            steps: 0,
            scalars,
            sizes,
        };
        state.reset(plan);
        Ok(state)
    }

    /// Back to t = 0: every member at \[x̲0, x̄0\], every hypothesis standing, nothing
    /// excluded.
    pub fn reset<M: MemberList>(&mut self, plan: &BankPlan<'_, M>) {
        let (h, _, p) = plan.dims();
        let mw = self.sizes.member_work;
        let Parts { members, member_flags, per_member, per_unit, counts, .. } =
            plan.parts(&self.sizes, self.work, self.flags, self.counts);
        for i in 0..h {
            let mut ms = State {
                work: &mut members[i * mw..(i + 1) * mw],
                pairs: &mut *self.pairs,
                faults: &mut member_flags[i * p..(i + 1) * p],
                current: 0,
                steps: 0,
            };
            ms.reset(&plan.members.member(i));
        }
        let [standing, _, _, refuted] = per_member;
        let [proven, suspects, excluded, _] = per_unit;
        let [refuted_for, stood_for, counters] = counts;
        combine::reset(
            plan.tolerant_verdicts,
            standing,
            refuted,
            stood_for,
            counters,
            refuted_for,
            [proven, suspects, excluded],
            &mut self.scalars,
        );
        self.current = 0;
        self.steps = 0;
    }

    /// The number of steps since the start (the next sample's index).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Where the state is, for a host that keeps the buffers between steps
    /// ([`BankState::resume`]).
    pub fn position(&self) -> BankPosition {
        BankPosition {
            current: self.current,
            steps: self.steps,
            nominal_member: self.scalars.nominal_member,
            assumption_refuted: self.scalars.assumption_refuted,
            use_tolerant: self.scalars.use_tolerant,
        }
    }

    /// The state a host kept in its own buffers between steps: the buffers as `plan`'s state
    /// left them and that state's [`BankState::position`]. Checks the buffers' lengths (as
    /// [`BankState::new`]) and the position, not the plan (checked when the state was made)
    /// nor the buffers' values: buffers another plan's state wrote give meaningless intervals,
    /// never a read past a slice.
    pub fn resume<M: MemberList>(
        plan: &BankPlan<'_, M>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
        flags: &'s mut [bool],
        counts: &'s mut [u32],
        position: BankPosition,
    ) -> Result<BankState<'s>, PlanError> {
        let sizes = plan.sizes();
        check_buffers(&sizes, [work.len(), pairs.len(), flags.len(), counts.len()])?;
        if position.current > 1 {
            return Err(PlanError::Plan { at: "state.current", problem: "is neither 0 nor 1" });
        }
        if position.nominal_member.is_some_and(|i| i >= plan.members.count()) {
            return Err(PlanError::Plan { at: "state.nominal_member", problem: "names no member" });
        }
        let scalars = Scalars {
            nominal_member: position.nominal_member,
            assumption_refuted: position.assumption_refuted,
            use_tolerant: position.use_tolerant,
        };
        Ok(BankState {
            work: &mut work[..sizes.work],
            pairs,
            flags: &mut flags[..sizes.flags],
            counts: &mut counts[..sizes.counts],
            current: position.current,
            steps: position.steps,
            scalars,
            sizes,
        })
    }
}

/// Where a [`BankState`] is between steps ([`BankState::position`], [`BankState::resume`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BankPosition {
    /// Which half of each member's work buffer holds its current state (0 or 1).
    pub current: usize,
    /// The number of steps since the start (the next sample's index).
    pub steps: u64,
    /// The member whose hypothesis matches the exclusions (None: none does).
    pub nominal_member: Option<usize>,
    /// The fault model's assumption stood refuted.
    pub assumption_refuted: bool,
    /// Verdicts use the tolerant estimate.
    pub use_tolerant: bool,
}

/// The caller's buffers (work, pairs, flags, counts: their lengths) hold at least `sizes`.
fn check_buffers(sizes: &BankSizes, [work, pairs, flags, counts]: [usize; 4]) -> Result<(), PlanError> {
    let short = [
        ("state.work", sizes.work, work),
        ("state.pairs", sizes.pairs, pairs),
        ("state.flags", sizes.flags, flags),
        ("state.counts", sizes.counts, counts),
    ];
    if let Some(&(at, expected, got)) = short.iter().find(|(_, e, g)| g < e) {
        return Err(PlanError::Length { at, expected, got });
    }
    Ok(())
}
