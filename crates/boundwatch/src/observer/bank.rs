//! Fault isolation that stays sound: a bank of interval observers, optionally each beside a
//! set-membership estimator (docs/method.md §8.1).
//!
//! The output channels are partitioned into *units*: the sensor groups the system file
//! declares (channels that fail together, e.g. a radar giving gap and relative speed) and one
//! unit per remaining channel. For `max_faulty = k` there is one hypothesis per set S of at
//! most k units, "only the units in S may be faulty", and one [`crate::observer::Observer`]
//! per hypothesis that never uses the channels of S: its gain has zero columns there, designed
//! and verified on the pair (A, C without those rows). Member S is sound under its hypothesis: if no channel
//! outside S has been faulty since the member was last initialised from a sound interval, its
//! intervals contain the truth (the network reads the measured y as the plant's network did).
//! The empty set is the nominal observer (all p channels, the caller's options).
//!
//! Cost: Σ_{i ≤ k} C(u, i) observer updates per step for u units — p + 1 for single faults,
//! 1 + p + p(p − 1)/2 for two (22 for the ACC's six channels).
//!
//! **Refutation** (sound): member S is refuted when a channel it trusts lies outside the
//! output interval that member predicted (eq. 19 applied to it). A true hypothesis is never
//! refuted, so the **tolerant estimate**, the hull of the members still standing, contains the
//! truth whenever the fault assumption holds. It is never intersected with the nominal estimate,
//! which is sound only when the channels it uses are healthy.
//!
//! **Isolation as proofs.** A hypothesis is *refuted* (latched, [`BankStep::refuted`]) from the
//! step its member is refuted until a restart of that member has stood `readmit_after`
//! consecutive measured samples. Unit g is *proven* (in `faults`) when some hypothesis is not
//! refuted and every one that is not has g in its S. A refutation of S proves that a channel S
//! trusts was faulty at some sample since S's member started before it; so, if at most
//! `max_faulty` units were faulty since the earliest of those starts, a proven unit has been
//! faulty at some sample since then, and a unit healthy throughout is never named. `suspects`
//! are the units of the hypotheses not refuted once the nominal one is (when every hypothesis is
//! refuted: the units a standing member that ignores them finds inconsistent). Both change only
//! when a hypothesis is refuted or cleared, never because a member restarted. A proven unit is
//! *excluded*: the nominal estimate is then the member that does not use it (re-initialised
//! from the tolerant interval if it had been refuted). A unit is *consistent* at a sample when
//! no standing member that does not use it finds its channels outside the predicted output;
//! an excluded unit is re-admitted once it is no longer proven and has been consistent for
//! `readmit_after` consecutive samples. A refuted member is re-initialised from the tolerant
//! interval when every unit it trusts has been consistent that long, and, as a probe, after
//! `readmit_after` refuted samples: while the fault persists the probe is refuted again (its
//! hypothesis stays refuted), once it has ended the probe stands and, after `readmit_after`
//! samples, its hypothesis is cleared. (A member that ignores a unit may predict that unit's
//! channel only loosely, so its consistency alone is weak evidence; the probes supply the
//! rest.) Re-initialising only adds members to the hull (the true one still stands), so it
//! never makes the tolerant interval unsound; it only makes fewer units proven.
//!
//! **Set-membership members** (`Estimator::Zonotope` in the options): every hypothesis also
//! runs a [`crate::observer::setmember::SetMember`] that never intersects the strips of its
//! channels, intersected with its interval member at every step (the interval member continues
//! from the intersected prediction). Both are sound under the hypothesis, so it is also refuted
//! when the strips of its trusted channels miss its zonotope or the two estimates are disjoint.
//!
//! **The assumption**, precisely: at every step some hypothesis S (at most `max_faulty` units)
//! is such that no channel outside S has been faulty since member S was last initialised. It
//! holds when at most `max_faulty` units are faulty over the whole run, and when faults on other
//! units begin only after the earlier ones have ended and the refuted members have been
//! re-initialised. If the evidence refutes every hypothesis, the assumption is proven false:
//! the step says so (`assumption_refuted`), names no unit as proven, reports the hull of all
//! members (no longer guaranteed) and re-initialises every member from it.

use crate::design::Gain;
#[cfg(feature = "std")]
use crate::design::{design, DesignMethod, HinfSettings};
use crate::error::{Error, Result};
#[cfg(feature = "std")]
use crate::system::Model;
use alloc::string::{String, ToString};
use alloc::{format, vec, vec::Vec};
#[cfg(feature = "std")]
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Most hypotheses a fault model may ask for (each is one observer update per step).
pub const MAX_HYPOTHESES: usize = 4096;

/// A named set of output channels that fails as one unit (for example one physical sensor).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorGroup {
    /// Name, unique among the groups.
    pub name: String,
    /// Output channels (0-based rows of C), disjoint from every other group's.
    pub channels: Vec<usize>,
}

/// The `[faults]` table of the system file: what the bank of observers assumes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultModel {
    /// At most this many units (groups or single channels) are faulty. Default 1.
    pub max_faulty: usize,
    /// Channels that fail together; channels in no group are a unit of their own.
    pub groups: Vec<SensorGroup>,
    /// Consistent samples before an excluded unit is re-admitted and refuted members are
    /// re-initialised. Default 20 (≥ 1).
    pub readmit_after: u32,
    /// Verdicts and alerts always use the tolerant estimate (otherwise only once a hypothesis
    /// has been refuted). Default false.
    pub tolerant_verdicts: bool,
}

impl Default for FaultModel {
    fn default() -> Self {
        FaultModel { max_faulty: 1, groups: Vec::new(), readmit_after: 20, tolerant_verdicts: false }
    }
}

/// Number of subsets of at most `k` of `units` elements (saturating).
pub fn hypothesis_count(units: usize, k: usize) -> usize {
    let mut total: usize = 0;
    let mut binom: usize = 1; // C(units, i)
    for i in 0..=k.min(units) {
        total = total.saturating_add(binom);
        binom = binom.saturating_mul(units - i) / (i + 1);
    }
    total
}

impl FaultModel {
    /// Checks the fault model for p output channels; errors name the key (`faults.…`).
    pub fn validate(&self, p: usize) -> Result<()> {
        let mut seen = vec![None::<usize>; p];
        for (g, group) in self.groups.iter().enumerate() {
            let at = format!("faults.groups[{g}]");
            if group.name.trim().is_empty() {
                return Err(Error::invalid(format!("{at}.name"), "must not be empty"));
            }
            if let Some(first) = self.groups[..g].iter().position(|o| o.name == group.name) {
                return Err(Error::invalid(
                    format!("{at}.name"),
                    format!("'{}' is also the name of group {first}", group.name),
                ));
            }
            if group.channels.is_empty() {
                return Err(Error::invalid(format!("{at}.channels"), "must list at least one output channel"));
            }
            for &c in &group.channels {
                if c >= p {
                    return Err(Error::invalid(
                        format!("{at}.channels"),
                        format!("channel {c} does not exist (there are {p} outputs, numbered from 0)"),
                    ));
                }
                if let Some(other) = seen[c] {
                    let whose = if other == g { "this group".to_string() } else { format!("group {other}") };
                    return Err(Error::invalid(format!("{at}.channels"), format!("channel {c} is already in {whose}")));
                }
                seen[c] = Some(g);
            }
        }
        let units = self.units(p).len();
        if self.max_faulty > units {
            return Err(Error::invalid(
                "faults.max_faulty",
                format!("is {}, but there are only {units} sensor units", self.max_faulty),
            ));
        }
        let count = hypothesis_count(units, self.max_faulty);
        if count > MAX_HYPOTHESES {
            return Err(Error::invalid(
                "faults.max_faulty",
                format!(
                    "{} with {units} units needs {count} observers per step (at most {MAX_HYPOTHESES})",
                    self.max_faulty
                ),
            ));
        }
        if self.readmit_after == 0 {
            return Err(Error::invalid("faults.readmit_after", "must be at least 1 sample"));
        }
        Ok(())
    }

    /// The units for p channels: the declared groups in order, then every channel in no group.
    pub fn units(&self, p: usize) -> Vec<Vec<usize>> {
        let mut units: Vec<Vec<usize>> = self.groups.iter().map(|g| g.channels.clone()).collect();
        for c in 0..p {
            if !self.groups.iter().any(|g| g.channels.contains(&c)) {
                units.push(vec![c]);
            }
        }
        units
    }
}

/// Every set of at most `k` of `units` indices, by size, then lexicographically.
fn subsets(units: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    let mut level: Vec<Vec<usize>> = vec![Vec::new()];
    for _ in 0..k.min(units) {
        let mut next = Vec::new();
        for s in &level {
            let from = s.last().map_or(0, |l| l + 1);
            for u in from..units {
                let mut t = s.clone();
                t.push(u);
                next.push(t);
            }
        }
        out.extend(next.iter().cloned());
        level = next;
    }
    out
}

/// How a hypothesis got its gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GainOrigin {
    /// The nominal gain (all channels), as given.
    Nominal,
    /// The design method on (A, C without the hypothesis' rows): A − L C ≥ 0 and Schur stable.
    Designed,
    /// No such gain exists (an undetectable mode, e.g. an unmeasured integrator): Theorem 4 on
    /// (A/α, C without the rows), L = α·L_α, so A − L C ≥ 0 with spectral radius < α. Sound;
    /// the widths of the undetectable part may grow.
    Scaled {
        /// The scale α > 1.
        alpha: f64,
    },
    /// No gain was found at all: L = 0 (open-loop propagation; needs A ≥ 0). Sound; the widths
    /// may grow.
    OpenLoop,
}

/// One hypothesis "only these units may be faulty" with its verified gain.
#[derive(Debug, Clone)]
pub struct Hypothesis {
    /// Units (indices into [`Bank::units`]) that may be faulty.
    pub units: Vec<usize>,
    /// Their channels, sorted: the rows of C the member never uses.
    pub channels: Vec<usize>,
    /// The gain (n × p, zero columns on `channels`), verified on the full model.
    pub gain: Gain,
    /// Where the gain came from.
    pub origin: GainOrigin,
}

impl Hypothesis {
    /// True when A − L C is Schur stable (bounded widths); false for a fallback gain.
    pub fn stable(&self) -> bool {
        self.gain.spectral_radius() < 1.0
    }
}

/// The design method of the members: the nominal one, or Theorem 4 with its defaults when the
/// nominal gain was given (`fixed`; its columns cannot simply be dropped). Theorem 4 runs
/// without the design's own fallbacks: the bank has its own for reduced pairs (the scaled
/// gains below).
#[cfg(feature = "std")]
fn member_method(method: &DesignMethod) -> DesignMethod {
    let alone = |s: &HinfSettings| HinfSettings { fallback_formulation: false, fallback_lp: false, ..s.clone() };
    match method {
        DesignMethod::Fixed(_) => DesignMethod::Hinf(alone(&HinfSettings::default())),
        DesignMethod::Hinf(s) => DesignMethod::Hinf(alone(s)),
        other => other.clone(),
    }
}

/// Scales tried, in order, when no stable gain exists for a reduced pair.
#[cfg(feature = "std")]
const FALLBACK_SCALES: [f64; 7] = [1.0005, 1.002, 1.01, 1.05, 1.2, 1.5, 2.0];

/// Designs the gain of the member that never uses `channels` (non-empty).
#[cfg(feature = "std")]
fn design_member(model: &Model, channels: &[usize], method: &DesignMethod) -> Result<(Gain, GainOrigin)> {
    let (n, p) = (model.n(), model.p());
    let kept: Vec<usize> = (0..p).filter(|j| !channels.contains(j)).collect();
    // L on the kept columns, zero on the dropped ones
    let embed = |reduced: &DMatrix<f64>, scale: f64| {
        let mut l = DMatrix::zeros(n, p);
        for (k, &j) in kept.iter().enumerate() {
            for i in 0..n {
                l[(i, j)] = scale * reduced[(i, k)];
            }
        }
        l
    };
    if kept.is_empty() {
        return Ok((Gain::verify_nonnegative(model, DMatrix::zeros(n, p))?, GainOrigin::OpenLoop));
    }
    let reduced = model.without_outputs(channels)?;
    if let Ok(g) = design(&reduced, method) {
        if let Ok(gain) = Gain::verify(model, embed(g.l(), 1.0)) {
            return Ok((gain.with_rho(g.rho()), GainOrigin::Designed));
        }
    }
    for alpha in FALLBACK_SCALES {
        let mut scaled = reduced.clone();
        scaled.a = &reduced.a / alpha;
        scaled.a_error = &reduced.a_error / alpha;
        if let Ok(g) = design(&scaled, method) {
            if let Ok(gain) = Gain::verify_nonnegative(model, embed(g.l(), alpha)) {
                return Ok((gain, GainOrigin::Scaled { alpha }));
            }
        }
    }
    match Gain::verify_nonnegative(model, DMatrix::zeros(n, p)) {
        Ok(gain) => Ok((gain, GainOrigin::OpenLoop)),
        Err(e) => Err(Error::invalid(
            "faults",
            format!("no gain keeps A − L C ≥ 0 for the observer without output channels {channels:?} (L = 0: {e})"),
        )),
    }
}

/// Designs and verifies one gain per hypothesis of `faults` (validated here); the nominal
/// hypothesis (first) gets `nominal` (verified for `model`). `method` is the nominal design method, reused for the
/// members (Theorem 4 when it is `fixed`). Errors: an invalid fault model, a nominal gain verified for another model, a
/// hypothesis for which no gain keeps A − L C ≥ 0.
#[cfg(feature = "std")]
pub fn design_hypotheses(
    model: &Model,
    nominal: &Gain,
    method: &DesignMethod,
    faults: &FaultModel,
) -> Result<Vec<Hypothesis>> {
    let p = model.p();
    faults.validate(p)?;
    nominal.check_model(model)?;
    let units = faults.units(p);
    let member = member_method(method);
    subsets(units.len(), faults.max_faulty)
        .into_iter()
        .map(|set| {
            let mut channels: Vec<usize> = set.iter().flat_map(|&u| units[u].iter().copied()).collect();
            channels.sort_unstable();
            let (gain, origin) = if set.is_empty() {
                (nominal.clone(), GainOrigin::Nominal)
            } else {
                design_member(model, &channels, &member)?
            };
            Ok(Hypothesis { units: set, channels, gain, origin })
        })
        .collect()
}

pub mod combine;
mod run;

pub use run::{Bank, BankStep};
