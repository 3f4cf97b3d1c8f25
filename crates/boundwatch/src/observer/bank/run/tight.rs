//! The bank's set-membership members (`Estimator::Zonotope`): each hypothesis' zonotope is
//! stepped on the same sample as its interval member and the two estimates are intersected.

use super::{Records, Sample};
use crate::error::Result;
use crate::interval::Intervals;
use crate::observer::setmember::SetMember;
use crate::observer::Step;

/// Member i's records become the intersection of the interval (`lower`, `upper`: the interval
/// member's, kept where the two are disjoint) and `other` (the set-membership estimate);
/// returns true when they are disjoint somewhere. Both contain the truth under the
/// hypothesis, neither holds a NaN; branch-free.
#[inline]
fn meet(lower: &mut [f64], upper: &mut [f64], interval: Intervals<'_>, other: Intervals<'_>) -> bool {
    let mut disjoint = false;
    let ends = lower.iter_mut().zip(upper.iter_mut());
    let sides = interval.lower().iter().zip(interval.upper()).zip(other.lower().iter().zip(other.upper()));
    for ((lo, hi), ((&il, &ih), (&a, &b))) in ends.zip(sides) {
        let (l, u) = (if a > il { a } else { il }, if b < ih { b } else { ih });
        let meets = l <= u;
        (*lo, *hi) = if meets { (l, u) } else { (il, ih) };
        disjoint |= !meets;
    }
    disjoint
}

/// Steps hypothesis i's set-membership estimator (`tight[i]`, a sound set while `valid[i]`)
/// on the same sample as its interval member, whose step is `interval`, and writes the
/// intersection of the two estimates into member i's records (both are sound under the
/// hypothesis, so is their intersection; the flags are either's).
///
/// Returns Some(refuted) when the records hold the intersection, from whose prediction the
/// interval member is to continue: refuted when the strips of its trusted channels missed
/// the set or the two estimates are disjoint somewhere. Returns None when the set was not
/// sound: the records are the interval member's and the set restarts from its prediction
/// (when finite).
pub(super) fn step_tight(
    tight: &mut [SetMember],
    valid: &mut [bool],
    i: usize,
    interval: &Step<'_>,
    sample: Sample<'_>,
    (u_lower, u_upper): (&[f64], &[f64]),
    records: &mut Records<'_>,
) -> Result<Option<bool>> {
    let (n, p) = (records.n, records.p);
    // a network reading y is bounded once, by the first member, for every member (the
    // same model, the same sample: the same commands)
    let (first, rest) = tight.split_at_mut(1);
    let (member, shared) = match i {
        0 => (&mut first[0], None),
        _ => (&mut rest[i - 1], first[0].reads_measurement().then(|| first[0].commands())),
    };
    let s = match (sample, shared) {
        (Sample::Measured(y), Some((lo, hi))) => member.step_with_commands(y, u_lower, u_upper, lo, hi),
        (Sample::Measured(y), None) => member.step_prechecked(y, u_lower, u_upper),
        (Sample::Applied(y, a), _) => member.step_with_applied_output(y, u_lower, u_upper, a)?,
        (Sample::Missing, _) => member.step_without_measurement(u_lower, u_upper, None)?,
    };
    if !valid[i] {
        // not a sound set: restart it from the interval member's prediction when finite
        records.copy(i, interval);
        valid[i] = member.set_state(interval.x_pred.lower(), interval.x_pred.upper()).is_ok();
        return Ok(None);
    }
    let (states, outputs) = (i * n..(i + 1) * n, i * p..(i + 1) * p);
    let mut disjoint =
        meet(&mut records.now_lo[states.clone()], &mut records.now_hi[states.clone()], interval.x, s.x());
    disjoint |=
        meet(&mut records.next_lo[states.clone()], &mut records.next_hi[states.clone()], interval.x_pred, s.x_pred());
    disjoint |= meet(&mut records.yn_lo[outputs.clone()], &mut records.yn_hi[outputs.clone()], interval.y, s.y());
    disjoint |=
        meet(&mut records.yp_lo[outputs.clone()], &mut records.yp_hi[outputs.clone()], interval.y_pred, s.y_pred());
    let flags = records.flags[outputs].iter_mut().zip(interval.faults.iter().zip(s.faults()));
    for (flag, (a, b)) in flags {
        *flag = *a | *b;
    }
    // the set is bounded when its hull is finite (the hull of a set with a non-finite
    // centre, generator or box entry is infinite on that row)
    let bounded = crate::check::all_finite(s.x_pred().lower()) && crate::check::all_finite(s.x_pred().upper());
    let refuted = disjoint || member.inconsistent();
    // the set restarts from the intersection only when it has overflowed
    if !bounded {
        let _ = member.set_state(&records.next_lo[states.clone()], &records.next_hi[states]);
    }
    Ok(Some(refuted))
}
