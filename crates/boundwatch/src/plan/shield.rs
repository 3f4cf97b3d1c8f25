//! The shield (docs/method.md §8.2) in a plan: its constants borrowed as slices, its tubes in
//! caller buffers.
//!
//! A [`ShieldPlan`] holds what [`crate::shield::Shield`] decides with ([`ShieldRef`]: Â and B̂
//! with their error radii, W, C and \[v\] for output constraints, the backup, the enforced
//! constraints, the terminal set, the invariants, the horizon) and what the observer needs to
//! predict with the decided command (its [Ao | L] over [x; y] and the drive \[w\] − L\[v\];
//! B̂ is the shield's). A [`ShieldState`] is the caller's buffers: two tubes of horizon steps
//! (each horizon × (2 n + 2 commands) f64: the boxes R_k and U_k), the step's boxes, the
//! kernel's scratch, and where the certificate stands.
//!
//! Invariant (records equal the runtime's): [`ShieldPlan::step`] decides with
//! [`ShieldRef`]'s slice-level decision, the code [`crate::shield::Shield::decide`] runs, from
//! the box [`crate::runtime::Runtime::update_shielded`] gives it (the plan's interval of x\[t\]
//! before its measurement, infinite sides as ±MAX), then steps the plan with the decided
//! command as [`crate::observer::Observer::step_with_applied_output`] does; a sample without
//! a candidate is a plain [`Plan::step`], and a decision that does not follow the previous
//! sample's starts from a fresh check, as the runtime's. So the decisions, bounds, verdicts
//! and faults equal the runtime's bit for bit for the samples of a stream on its grid with
//! none missing. `core` only, no allocation.

use super::{check_box, check_constraints, check_map, ConstraintList, Plan, PlanError, PlanStep, StageList, State};
use crate::interval::{AffineRef, AffineScratch, Intervals};
use crate::monitor::{ConstraintRef, Verdict};
use crate::shield::{decision_box, BackupRef, Decision, ShieldRef, TubePosition, MAX_HORIZON};

/// The shield of a plan as borrowed constants; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldPlan<'a, K = &'a [ConstraintRef<'a>]> {
    /// The shield's constants.
    pub shield: ShieldRef<'a, K>,
    /// The observer's [Ao | L] over [x; y] (n rows, n + p columns), offset by B a + the drive
    /// for a step whose command is known.
    pub applied_step_map: AffineRef<'a>,
    /// The observer's drive \[w\] − L\[v\] (n each).
    pub drive_lower: &'a [f64],
    /// See [`ShieldPlan::drive_lower`].
    pub drive_upper: &'a [f64],
    /// The actuator range `network.clip` of each command (empty: none), which a candidate
    /// must lie in.
    pub command_lower: &'a [f64],
    /// See [`ShieldPlan::command_lower`].
    pub command_upper: &'a [f64],
}

/// The sizes of the buffers of a [`ShieldState`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShieldSizes {
    /// f64 entries of the work buffer (the two tubes, then the step's boxes).
    pub work: usize,
    /// Pairs of f64 (the kernel's scratch).
    pub pairs: usize,
    /// f64 entries of one tube: horizon × (2 n + 2 commands).
    pub tube: usize,
}

impl ShieldSizes {
    /// The state's bytes: the buffers plus the [`ShieldState`] struct that borrows them.
    pub const fn bytes(&self) -> usize {
        (self.work + 2 * self.pairs) * core::mem::size_of::<f64>() + core::mem::size_of::<ShieldState<'_>>()
    }
}

/// The run-time state of a plan's shield, in caller-provided buffers.
#[derive(Debug)]
pub struct ShieldState<'s> {
    work: &'s mut [f64],
    pairs: &'s mut [[f64; 2]],
    position: TubePosition,
    /// The index of the last sample decided (a certificate follows consecutive decisions).
    last_decided: Option<u64>,
}

/// What the observer's step needs for a known applied command (the plan's step with it).
pub(super) struct Applied<'x> {
    /// The command the plant receives.
    pub(super) command: &'x [f64],
    /// B̂ over the commands.
    pub(super) b_map: AffineRef<'x>,
    /// [Ao | L] over [x; y].
    pub(super) step_map: AffineRef<'x>,
    /// The drive.
    pub(super) drive: (&'x [f64], &'x [f64]),
    /// Buffers of n for B a and for B a + drive.
    pub(super) effect: (&'x mut [f64], &'x mut [f64]),
    pub(super) offset: (&'x mut [f64], &'x mut [f64]),
    /// The kernel's scratch for both maps.
    pub(super) scratch: AffineScratch<'x>,
}

/// What one [`ShieldPlan::step`] reports.
#[derive(Debug, Clone, Copy)]
pub struct ShieldStep<'s, 't> {
    /// The plan's step (intervals and faults).
    pub step: PlanStep<'s>,
    /// The shield's decision, for a sample with a candidate.
    pub decision: Option<Decision<'t>>,
}

/// Splits `n` entries off the front of `rest`.
fn take<'w>(rest: &mut &'w mut [f64], n: usize) -> &'w mut [f64] {
    let (head, tail) = core::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

impl<'a, K: ConstraintList> ShieldPlan<'a, K> {
    /// The rows padded to whole panels of the observer's maps with a known command.
    fn applied_padded(&self) -> usize {
        self.applied_step_map.padded_rows().max(self.shield.b_map.padded_rows())
    }

    /// The sizes of a [`ShieldState`]'s buffers (None when they overflow: a plan that fails
    /// [`ShieldPlan::check`]).
    pub fn sizes(&self) -> Option<ShieldSizes> {
        let core = self.shield.sizes()?;
        let n = self.shield.states;
        let extra = n.checked_mul(6)?.checked_add(self.applied_padded().checked_mul(2)?)?;
        let pairs = core.pairs.max(self.applied_step_map.cols).max(self.shield.b_map.cols);
        Some(ShieldSizes { work: core.work.checked_add(extra)?, pairs, tube: core.tube })
    }

    /// Checks that the shield is consistent with itself and with `plan`: the maps' layouts
    /// and dimensions, the boxes, the backup, the constraints' and invariants' indices, the
    /// horizon, and the sizes. [`ShieldState::new`] calls it; a shield that passes never makes
    /// a step read past a slice.
    pub fn check<N: StageList, K2: ConstraintList>(&self, plan: &Plan<'_, N, K2>) -> Result<(), PlanError> {
        let s = &self.shield;
        let (n, p, m) = (s.states, s.outputs, s.commands);
        if n != plan.states || p != plan.outputs {
            return Err(PlanError::Plan { at: "shield", problem: "has other states or outputs than the plan" });
        }
        if s.horizon == 0 || s.horizon > MAX_HORIZON {
            return Err(PlanError::Plan { at: "shield.horizon", problem: "is not between 1 and 1000000 steps" });
        }
        check_map("shield.a_map", &s.a_map, n, n)?;
        check_map("shield.b_map", &s.b_map, n, m)?;
        if let Some(c_map) = &s.c_map {
            check_map("shield.c_map", c_map, p, n)?;
        }
        check_box("shield.w", s.w_lower, s.w_upper, n)?;
        check_box("shield.v", s.v_lower, s.v_upper, p)?;
        match s.backup {
            BackupRef::Constant { command, offset_lower, offset_upper } => {
                check_box("shield.backup.command", command, command, m)?;
                if !crate::check::all_finite(command) {
                    return Err(PlanError::Plan { at: "shield.backup.command", problem: "is not finite" });
                }
                check_box("shield.backup.offset", offset_lower, offset_upper, n)?;
            }
            BackupRef::Affine { map, lower, upper } => {
                check_map("shield.backup.map", &map, m, n)?;
                check_box("shield.backup.clip", lower, upper, m)?;
            }
        }
        for (at, list) in [("shield.enforced", &s.enforced), ("shield.terminal", &s.terminal)] {
            if list.count() == 0 {
                return Err(PlanError::Plan { at, problem: "has no constraint" });
            }
            check_constraints(at, list, n, p)?;
            let reads_output = (0..list.count()).any(|k| matches!(list.constraint(k), ConstraintRef::Output { .. }));
            if reads_output && s.c_map.is_none() {
                return Err(PlanError::Plan { at, problem: "reads an output without shield.c_map" });
            }
        }
        if s.invariants.iter().any(|c| c.state >= n || c.lower.partial_cmp(&c.upper).is_none_or(|o| o.is_gt())) {
            return Err(PlanError::Plan { at: "shield.invariants", problem: "has a state or limit out of range" });
        }
        check_map("shield.applied_step_map", &self.applied_step_map, n, n + p)?;
        check_box("shield.drive", self.drive_lower, self.drive_upper, n)?;
        if !(self.command_lower.is_empty() && self.command_upper.is_empty()) {
            check_box("shield.command_range", self.command_lower, self.command_upper, m)?;
        }
        if self.sizes().is_none() {
            return Err(PlanError::Plan { at: "shield.horizon", problem: "makes the tube buffers overflow" });
        }
        Ok(())
    }

    /// A candidate's checks: one finite entry per command, inside the actuator range.
    fn check_candidate(&self, candidate: &[f64]) -> Result<(), PlanError> {
        let m = self.shield.commands;
        if candidate.len() != m {
            return Err(PlanError::Length { at: "candidate", expected: m, got: candidate.len() });
        }
        if let Some(index) = candidate.iter().position(|v| !v.is_finite()) {
            return Err(PlanError::NotFinite { at: "candidate", index });
        }
        let (lo, hi) = (self.command_lower, self.command_upper);
        if !lo.is_empty() {
            if let Some(i) = (0..m).find(|&i| !(candidate[i] >= lo[i] && candidate[i] <= hi[i])) {
                return Err(PlanError::CandidateOutsideRange {
                    index: i,
                    value: candidate[i],
                    lower: lo[i],
                    upper: hi[i],
                });
            }
        }
        Ok(())
    }

    /// One sample of `plan` with its shield: the measurement y and the input u as for
    /// [`Plan::step`], and the sample's candidate command (one entry per command, finite,
    /// inside the actuator range), or None for a sample nobody asked the shield about.
    /// With a candidate, the shield decides from the plan's interval of x\[t\] before y\[t\]
    /// and the plan predicts x\[t+1\] with the decided command, which the plant must receive
    /// (the shield's assumption A2). Writes the verdicts and alerts as [`Plan::step`].
    /// Allocation-free, `core` only.
    ///
    /// Errors (those of [`Plan::step`], a candidate of the wrong length, not finite or
    /// outside the range) leave both states unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn step<'s, 't, N: StageList, K2: ConstraintList>(
        &self,
        plan: &Plan<'_, N, K2>,
        state: &'s mut State<'_>,
        shield: &'t mut ShieldState<'_>,
        y: &[f64],
        u: Option<&[f64]>,
        candidate: Option<&[f64]>,
        now: &mut [Verdict],
        alerts: &mut [bool],
    ) -> Result<ShieldStep<'s, 't>, PlanError> {
        super::check_verdicts(plan.constraints.count(), now, alerts)?;
        plan.check_sample(y, u)?;
        let (step, decision) = match candidate {
            None => (plan.advance_checked(state, y, u, None), None),
            Some(candidate) => {
                self.check_candidate(candidate)?;
                let (step, decision) = self.decide_and_advance(plan, state, shield, y, u, candidate);
                (step, Some(decision))
            }
        };
        super::write_verdicts(now, alerts, |j| plan.judge(&step, j));
        Ok(ShieldStep { step, decision })
    }

    /// The decision for a checked sample with a candidate, then the plan's step with the
    /// decided command.
    fn decide_and_advance<'s, 't, N: StageList, K2: ConstraintList>(
        &self,
        plan: &Plan<'_, N, K2>,
        state: &'s mut State<'_>,
        shield: &'t mut ShieldState<'_>,
        y: &[f64],
        u: Option<&[f64]>,
        candidate: &[f64],
    ) -> (PlanStep<'s>, Decision<'t>) {
        let n = self.shield.states;
        let index = state.steps;
        if !matches!(shield.last_decided, Some(last) if last + 1 == index) {
            // not the step after the last decision: that certificate no longer follows the plant
            shield.position = TubePosition::START;
        }
        // (the state was made for this shield: its sizes do not overflow)
        let core = self.shield.sizes().map_or(0, |s| s.work);
        let (work, extra) = shield.work.split_at_mut(core);
        let mut extra = extra;
        let (x_lo, x_hi) = (take(&mut extra, n), take(&mut extra, n));
        decision_box(plan.current_state(state), x_lo, x_hi);
        let decision = self.shield.decide(work, shield.pairs, &mut shield.position, x_lo, x_hi, candidate);
        let effect = (take(&mut extra, n), take(&mut extra, n));
        let offset = (take(&mut extra, n), take(&mut extra, n));
        let padded = self.applied_padded();
        let (centre, radius) = (take(&mut extra, padded), take(&mut extra, padded));
        let applied = Applied {
            command: decision.command,
            b_map: self.shield.b_map,
            step_map: self.applied_step_map,
            drive: (self.drive_lower, self.drive_upper),
            effect,
            offset,
            scratch: AffineScratch { mid_tau: shield.pairs, centre, radius },
        };
        let step = plan.advance_checked(state, y, u, Some(applied));
        shield.last_decided = Some(index);
        (step, decision)
    }
}

impl<'s> ShieldState<'s> {
    /// The shield's state for `shield` on `plan` at t = 0 in the given buffers (lengths at
    /// least those of [`ShieldPlan::sizes`]): no certificate yet.
    ///
    /// Errors: a shield that fails [`ShieldPlan::check`], a buffer too short.
    pub fn new<N: StageList, K: ConstraintList, K2: ConstraintList>(
        shield: &ShieldPlan<'_, K>,
        plan: &Plan<'_, N, K2>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
    ) -> Result<ShieldState<'s>, PlanError> {
        shield.check(plan)?;
        ShieldState::resume(shield, work, pairs, TubePosition::START, None)
    }

    /// The state a host kept in its own buffers between steps: the buffers as this shield's
    /// state left them, its [`ShieldState::position`] and [`ShieldState::last_decided`].
    /// Checks the buffers' lengths and the position (not the shield, checked when the state
    /// was made, nor the buffers' values: another shield's buffers give meaningless tubes,
    /// never a read past a slice).
    pub fn resume<K: ConstraintList>(
        shield: &ShieldPlan<'_, K>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
        position: TubePosition,
        last_decided: Option<u64>,
    ) -> Result<ShieldState<'s>, PlanError> {
        let Some(sizes) = shield.sizes() else {
            return Err(PlanError::Plan { at: "shield.horizon", problem: "makes the tube buffers overflow" });
        };
        if work.len() < sizes.work {
            return Err(PlanError::Length { at: "shield_state.work", expected: sizes.work, got: work.len() });
        }
        if pairs.len() < sizes.pairs {
            return Err(PlanError::Length { at: "shield_state.pairs", expected: sizes.pairs, got: pairs.len() });
        }
        if !position.fits(shield.shield.horizon) {
            return Err(PlanError::Plan { at: "shield_state.position", problem: "is not a position of this shield" });
        }
        Ok(ShieldState { work: &mut work[..sizes.work], pairs, position, last_decided })
    }

    /// Back to t = 0 (with the plan's [`State::reset`]): no certificate.
    pub fn reset(&mut self) {
        self.position = TubePosition::START;
        self.last_decided = None;
    }

    /// Where the certificate stands.
    pub fn position(&self) -> TubePosition {
        self.position
    }

    /// The index of the last sample decided.
    pub fn last_decided(&self) -> Option<u64> {
        self.last_decided
    }

    /// The stored tube's boxes R_1 … R_len (n entries each, row-major; len from
    /// [`ShieldState::position`]): sound enclosures of the state along the certificate.
    pub fn stored_tube<K: ConstraintList>(&self, shield: &ShieldPlan<'_, K>) -> (Intervals<'_>, usize) {
        let (n, h) = (shield.shield.states, shield.shield.horizon);
        let tube = 2 * (n + shield.shield.commands) * h;
        let at = self.position.stored * tube;
        let len = self.position.len;
        (Intervals::from_parts(&self.work[at..at + n * len], &self.work[at + n * h..at + n * h + n * len]), len)
    }
}

impl<'a> ShieldPlan<'a> {
    /// The bytes of the shield's constants as exported: every slice it and its maps borrow,
    /// and the struct that holds them.
    pub fn constant_bytes(&self) -> usize {
        use core::mem::{size_of, size_of_val};
        let s = &self.shield;
        let map = super::map_bytes;
        let rows = |list: &[ConstraintRef<'_>]| -> usize {
            list.iter()
                .map(|c| match c {
                    ConstraintRef::Linear { c, .. } => size_of_val(*c),
                    _ => 0,
                })
                .sum::<usize>()
                + size_of_val(list)
        };
        let backup = match s.backup {
            BackupRef::Constant { command, offset_lower, offset_upper } => {
                size_of_val(command) + size_of_val(offset_lower) + size_of_val(offset_upper)
            }
            BackupRef::Affine { map: k, lower, upper } => map(&k) + size_of_val(lower) + size_of_val(upper),
        };
        let boxes = [
            s.w_lower,
            s.w_upper,
            s.v_lower,
            s.v_upper,
            self.drive_lower,
            self.drive_upper,
            self.command_lower,
            self.command_upper,
        ];
        size_of::<ShieldPlan<'_>>()
            + map(&s.a_map)
            + map(&s.b_map)
            + s.c_map.as_ref().map_or(0, map)
            + map(&self.applied_step_map)
            + boxes.iter().map(|v| size_of_val(*v)).sum::<usize>()
            + backup
            + rows(s.enforced)
            + rows(s.terminal)
            + size_of_val(s.invariants)
    }
}
