//! The bank's combination of its members' steps over slices (`core` only): refutation, the
//! tolerant hull, the units' evidence, re-admission and the nominal estimate. [`super::Bank`]
//! and an exported bank plan ([`crate::plan::bank`]) both run it, so their records agree bit
//! for bit.

/// The bank's constant structure: dimensions, units and which member trusts what.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Structure<'a> {
    /// The number of states n.
    pub states: usize,
    /// The number of outputs p.
    pub outputs: usize,
    /// Consecutive consistent samples before a unit or a hypothesis is re-admitted.
    pub readmit_after: u32,
    /// Verdicts always use the tolerant estimate.
    pub tolerant_verdicts: bool,
    /// Unit u's channels are `unit_channels[unit_starts[u]..unit_starts[u + 1]]` (units + 1
    /// entries).
    pub unit_starts: &'a [usize],
    /// The units' channels, unit after unit.
    pub unit_channels: &'a [usize],
    /// members × units: member i does not use unit u.
    pub ignores: &'a [bool],
    /// members × p: member i uses channel c.
    pub trusts: &'a [bool],
}

impl Structure<'_> {
    /// The number of units.
    #[inline]
    pub fn units(&self) -> usize {
        self.unit_starts.len().saturating_sub(1)
    }

    /// The number of members (hypotheses).
    #[inline]
    pub fn members(&self) -> usize {
        self.trusts.len().checked_div(self.outputs).unwrap_or(0)
    }

    fn channels(&self, u: usize) -> &[usize] {
        &self.unit_channels[self.unit_starts[u]..self.unit_starts[u + 1]]
    }
}

/// An estimate's slices (n or p entries each), written by the combination.
#[derive(Debug)]
pub struct EstimateMut<'e> {
    /// x\[t\].
    pub x_lo: &'e mut [f64],
    /// See `x_lo`.
    pub x_hi: &'e mut [f64],
    /// x\[t+1\].
    pub pred_lo: &'e mut [f64],
    /// See `pred_lo`.
    pub pred_hi: &'e mut [f64],
    /// y\[t+1\].
    pub ypred_lo: &'e mut [f64],
    /// See `ypred_lo`.
    pub ypred_hi: &'e mut [f64],
    /// The interval y\[t\] was predicted in.
    pub y_lo: &'e mut [f64],
    /// See `y_lo`.
    pub y_hi: &'e mut [f64],
    /// Per output, a certain fault.
    pub faults: &'e mut [bool],
}

impl EstimateMut<'_> {
    /// Empty hulls (lower +∞, upper −∞).
    fn clear(&mut self) {
        for v in [&mut *self.x_lo, &mut *self.pred_lo, &mut *self.ypred_lo, &mut *self.y_lo] {
            v.fill(f64::INFINITY);
        }
        for v in [&mut *self.x_hi, &mut *self.pred_hi, &mut *self.ypred_hi, &mut *self.y_hi] {
            v.fill(f64::NEG_INFINITY);
        }
    }

    fn copy_from(&mut self, o: &EstimateMut<'_>) {
        self.x_lo.copy_from_slice(o.x_lo);
        self.x_hi.copy_from_slice(o.x_hi);
        self.pred_lo.copy_from_slice(o.pred_lo);
        self.pred_hi.copy_from_slice(o.pred_hi);
        self.ypred_lo.copy_from_slice(o.ypred_lo);
        self.ypred_hi.copy_from_slice(o.ypred_hi);
        self.y_lo.copy_from_slice(o.y_lo);
        self.y_hi.copy_from_slice(o.y_hi);
        self.faults.copy_from_slice(o.faults);
    }
}

/// Widens [lo, hi] to contain [src_lo, src_hi]; a NaN bound counts as unbounded.
#[inline]
fn hull_into(lo: &mut [f64], hi: &mut [f64], src_lo: &[f64], src_hi: &[f64]) {
    for i in 0..lo.len() {
        lo[i] = if src_lo[i].is_nan() { f64::NEG_INFINITY } else { lo[i].min(src_lo[i]) };
        hi[i] = if src_hi[i].is_nan() { f64::INFINITY } else { hi[i].max(src_hi[i]) };
    }
}

/// The bank's scalar state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scalars {
    /// The member whose hypothesis matches the exclusions.
    pub nominal_member: Option<usize>,
    /// See [`super::BankStep::assumption_refuted`].
    pub assumption_refuted: bool,
    /// See [`super::BankStep::use_tolerant`].
    pub use_tolerant: bool,
}

/// Every buffer of the combination for one step: the members' records (written by their
/// steps before [`Combination::finish`]), the bank's evidence and the two estimates.
#[derive(Debug)]
pub struct Combination<'c> {
    /// The bank's structure.
    pub structure: Structure<'c>,
    /// members × n: each member's x\[t\] and x\[t+1\] (its state after the step).
    pub now_lo: &'c [f64],
    /// See `now_lo`.
    pub now_hi: &'c [f64],
    /// See `now_lo`.
    pub next_lo: &'c [f64],
    /// See `now_lo`.
    pub next_hi: &'c [f64],
    /// members × p: the interval each member predicted y\[t\] in, and y\[t+1\].
    pub yn_lo: &'c [f64],
    /// See `yn_lo`.
    pub yn_hi: &'c [f64],
    /// See `yn_lo`.
    pub yp_lo: &'c [f64],
    /// See `yn_lo`.
    pub yp_hi: &'c [f64],
    /// members × p: each member's eq. 19 flags.
    pub flags: &'c [bool],
    /// Per member: standing now, before this step, re-initialised at this step.
    pub standing: &'c mut [bool],
    /// See `standing`.
    pub was_standing: &'c mut [bool],
    /// See `standing`.
    pub reinitialised: &'c mut [bool],
    /// Per member: refuted (latched), consecutive samples refuted, consecutive measured
    /// samples stood since refuted.
    pub refuted: &'c mut [bool],
    /// See `refuted`.
    pub refuted_for: &'c mut [u32],
    /// See `refuted`.
    pub stood_for: &'c mut [u32],
    /// Per unit: proven, suspect, excluded, inconsistent at this step, consecutive
    /// consistent samples.
    pub proven: &'c mut [bool],
    /// See `proven`.
    pub suspects: &'c mut [bool],
    /// See `proven`.
    pub excluded: &'c mut [bool],
    /// See `proven`.
    pub inconsistent: &'c mut [bool],
    /// See `proven`.
    pub counters: &'c mut [u32],
    /// The scalars.
    pub scalars: &'c mut Scalars,
    /// The tolerant estimate.
    pub tolerant: EstimateMut<'c>,
    /// The nominal estimate.
    pub nominal: EstimateMut<'c>,
}

/// What [`Combination::finish`] reports besides the buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// See [`super::BankStep::nominal_refuted`].
    pub nominal_refuted: bool,
    /// See [`super::BankStep::degraded`].
    pub degraded: bool,
}

/// Before a step: every member's standing is saved, none is re-initialised.
pub fn begin(standing: &[bool], was_standing: &mut [bool], reinitialised: &mut [bool]) {
    was_standing.copy_from_slice(standing);
    reinitialised.fill(false);
}

/// Member i stops standing when a channel it trusts is flagged (outside its predicted output
/// interval: a sound refutation), or when `disjoint` (its estimates contradict each other).
#[inline]
pub fn refute(structure: &Structure<'_>, flags: &[bool], standing: &mut [bool], i: usize, disjoint: bool) {
    let p = structure.outputs;
    let trusts = &structure.trusts[i * p..(i + 1) * p];
    let flagged = flags[i * p..(i + 1) * p].iter().zip(trusts).any(|(f, t)| *f && *t);
    if standing[i] && (flagged || disjoint) {
        standing[i] = false;
    }
}

/// The state at t = 0: every hypothesis standing, nothing refuted, proven or excluded.
#[allow(clippy::too_many_arguments)]
pub fn reset(
    tolerant_verdicts: bool,
    standing: &mut [bool],
    refuted: &mut [bool],
    stood_for: &mut [u32],
    counters: &mut [u32],
    refuted_for: &mut [u32],
    units: [&mut [bool]; 3],
    scalars: &mut Scalars,
) {
    standing.fill(true);
    refuted.fill(false);
    stood_for.fill(0);
    counters.fill(0);
    refuted_for.fill(0);
    for u in units {
        u.fill(false);
    }
    *scalars = Scalars { nominal_member: Some(0), assumption_refuted: false, use_tolerant: tolerant_verdicts };
}

impl Combination<'_> {
    /// After every member has stepped (and [`refute`] ran for each): the tolerant estimate,
    /// the units' evidence, re-admissions and the nominal estimate, in that order.
    /// `reinitialise(i, lower, upper)` restarts member i from the tolerant prediction and
    /// returns false when it could not (a bound not finite). `measured`: the sample's y, None
    /// for a missing sample.
    pub fn finish(
        &mut self,
        measured: Option<&[f64]>,
        mut reinitialise: impl FnMut(usize, &[f64], &[f64]) -> bool,
    ) -> Outcome {
        let any_standing = self.standing.iter().any(|s| *s);
        let nominal_refuted = !self.standing[0];
        let readmit_after = self.structure.readmit_after;
        // latched until every unit has been consistent for readmit_after samples
        self.scalars.assumption_refuted =
            !any_standing || (self.scalars.assumption_refuted && self.counters.iter().any(|c| *c < readmit_after));
        let refuted_now = self.standing.iter().any(|s| !*s);
        self.hull_tolerant(any_standing, measured);
        self.weigh_units(any_standing, measured.is_some());
        self.readmit(any_standing, &mut reinitialise);
        self.copy_nominal();
        let degraded = self.scalars.assumption_refuted || self.excluded.iter().any(|e| *e);
        self.scalars.use_tolerant = self.structure.tolerant_verdicts || refuted_now || degraded;
        Outcome { nominal_refuted, degraded }
    }

    /// The tolerant estimate: the hull of the standing members (of all, if none stands), and
    /// its fault flags for the measurement.
    fn hull_tolerant(&mut self, any_standing: bool, measured: Option<&[f64]>) {
        let (n, p) = (self.structure.states, self.structure.outputs);
        let count = self.standing.len();
        let t = &mut self.tolerant;
        t.clear();
        for i in 0..count {
            if self.was_standing[i] {
                hull_into(t.y_lo, t.y_hi, &self.yn_lo[i * p..(i + 1) * p], &self.yn_hi[i * p..(i + 1) * p]);
            }
            if any_standing && !self.standing[i] {
                continue;
            }
            hull_into(t.x_lo, t.x_hi, &self.now_lo[i * n..(i + 1) * n], &self.now_hi[i * n..(i + 1) * n]);
            hull_into(t.pred_lo, t.pred_hi, &self.next_lo[i * n..(i + 1) * n], &self.next_hi[i * n..(i + 1) * n]);
            hull_into(t.ypred_lo, t.ypred_hi, &self.yp_lo[i * p..(i + 1) * p], &self.yp_hi[i * p..(i + 1) * p]);
        }
        for c in 0..p {
            t.faults[c] = measured.is_some_and(|y| y[c] < t.y_lo[c] || y[c] > t.y_hi[c]);
        }
    }

    /// Each unit's evidence: consistency, proofs of a fault, suspects, the consistency counts
    /// (advanced only by a measured sample) and exclusion.
    fn weigh_units(&mut self, any_standing: bool, measured: bool) {
        let s = self.structure;
        let (p, units) = (s.outputs, s.units());
        let count = self.standing.len();
        // consistency of each unit: no standing member that ignores it finds it outside its prediction
        self.inconsistent.fill(false);
        for i in 0..count {
            if any_standing && !self.standing[i] {
                continue;
            }
            for u in 0..units {
                let checked = s.ignores[i * units + u] || !any_standing;
                if checked && s.channels(u).iter().any(|&c| self.flags[i * p + c]) {
                    self.inconsistent[u] = true;
                }
            }
        }
        // the latched refutations: set when the member is refuted, cleared once a restart
        // of it has stood readmit_after consecutive measured samples
        for i in 0..count {
            if !self.standing[i] {
                self.refuted[i] = true;
                self.stood_for[i] = 0;
            } else if self.refuted[i] && measured {
                self.stood_for[i] = self.stood_for[i].saturating_add(1);
                if self.stood_for[i] >= s.readmit_after {
                    self.refuted[i] = false;
                    self.stood_for[i] = 0;
                }
            }
        }
        // proofs, suspects, exclusion
        let any_unrefuted = self.refuted.iter().any(|r| !*r);
        let nominal_refuted = self.refuted[0];
        for u in 0..units {
            let ignored_by_all = (0..count).filter(|&i| !self.refuted[i]).all(|i| s.ignores[i * units + u]);
            self.proven[u] = !self.scalars.assumption_refuted && any_unrefuted && ignored_by_all;
            self.suspects[u] = if any_unrefuted {
                nominal_refuted && (0..count).any(|i| !self.refuted[i] && s.ignores[i * units + u])
            } else {
                any_standing && self.inconsistent[u]
            };
            // consistent: not flagged by a standing member that ignores it
            self.counters[u] = if self.inconsistent[u] {
                0
            } else if measured {
                self.counters[u].saturating_add(1)
            } else {
                self.counters[u]
            };
            self.excluded[u] = self.proven[u] || (self.excluded[u] && self.counters[u] < s.readmit_after);
        }
        for i in 0..count {
            self.refuted_for[i] = if self.standing[i] { 0 } else { self.refuted_for[i].saturating_add(1) };
        }
    }

    /// Re-initialises the refuted members that may stand again, and the member of the
    /// hypothesis that matches the exclusions when it changes.
    fn readmit(&mut self, any_standing: bool, reinitialise: &mut impl FnMut(usize, &[f64], &[f64]) -> bool) {
        let s = self.structure;
        let units = s.units();
        let count = self.standing.len();
        // from the tolerant prediction (never makes the hull unsound)
        if !any_standing {
            self.counters.fill(0);
        }
        for i in 0..count {
            if self.standing[i] {
                continue;
            }
            // every unit it trusts has been consistent long enough, or it is probed again after
            // `readmit_after` refuted samples (a persisting fault refutes it again)
            let ready = !any_standing
                || self.refuted_for[i] >= s.readmit_after
                || (0..units).all(|u| s.ignores[i * units + u] || self.counters[u] >= s.readmit_after);
            if ready {
                self.restart(i, reinitialise);
            }
        }
        let nominal_member = (0..count).find(|&i| (0..units).all(|u| s.ignores[i * units + u] == self.excluded[u]));
        if nominal_member != self.scalars.nominal_member {
            if let Some(i) = nominal_member {
                if !self.standing[i] {
                    self.restart(i, reinitialise);
                }
            }
            self.scalars.nominal_member = nominal_member;
        }
    }

    /// Member i restarts from the tolerant prediction and stands again (skipped when that
    /// interval is not finite). Its hypothesis stays refuted until the restart has stood
    /// `readmit_after` measured samples.
    fn restart(&mut self, i: usize, reinitialise: &mut impl FnMut(usize, &[f64], &[f64]) -> bool) {
        if reinitialise(i, self.tolerant.pred_lo, self.tolerant.pred_hi) {
            self.standing[i] = true;
            self.refuted_for[i] = 0;
            self.stood_for[i] = 0;
            self.reinitialised[i] = true;
        }
    }

    /// The nominal estimate: a copy of its member (the tolerant one if there is none, or if
    /// the member was just re-initialised).
    fn copy_nominal(&mut self) {
        let (n, p) = (self.structure.states, self.structure.outputs);
        match self.scalars.nominal_member {
            Some(i) if !self.reinitialised[i] => {
                let e = &mut self.nominal;
                e.x_lo.copy_from_slice(&self.now_lo[i * n..(i + 1) * n]);
                e.x_hi.copy_from_slice(&self.now_hi[i * n..(i + 1) * n]);
                e.y_lo.copy_from_slice(&self.yn_lo[i * p..(i + 1) * p]);
                e.y_hi.copy_from_slice(&self.yn_hi[i * p..(i + 1) * p]);
                e.faults.copy_from_slice(&self.flags[i * p..(i + 1) * p]);
                e.pred_lo.copy_from_slice(&self.next_lo[i * n..(i + 1) * n]);
                e.pred_hi.copy_from_slice(&self.next_hi[i * n..(i + 1) * n]);
                e.ypred_lo.copy_from_slice(&self.yp_lo[i * p..(i + 1) * p]);
                e.ypred_hi.copy_from_slice(&self.yp_hi[i * p..(i + 1) * p]);
            }
            _ => self.nominal.copy_from(&self.tolerant),
        }
    }
}
