//! The bank's set-membership members (`Estimator::Zonotope`): each hypothesis' zonotope is
//! stepped on the same sample as its interval member and the two estimates are intersected.

use super::{Bank, Sample};
use crate::error::Result;
use crate::interval::Intervals;

impl Bank {
    /// Steps hypothesis i's set-membership estimator on the same sample and intersects its
    /// estimate with the interval member's, in the buffers; the interval member continues
    /// from the intersected prediction (both are sound under the hypothesis, so is their
    /// intersection). Returns true when the hypothesis is refuted by it: the strips of its
    /// trusted channels missed the set, or the two estimates are disjoint somewhere.
    pub(super) fn step_tight(
        &mut self,
        i: usize,
        sample: Sample<'_>,
        u_lower: &[f64],
        u_upper: &[f64],
    ) -> Result<bool> {
        let (n, p) = (self.n, self.p);
        // a network reading y is bounded once, by the first member, for every member (the
        // same model, the same sample: the same commands)
        let (first, rest) = self.tight.split_at_mut(1);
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
        if !self.tight_valid[i] {
            // not a sound set: restart it from the interval member's prediction when finite
            let (lo, hi) = (&self.next_lo[i * n..(i + 1) * n], &self.next_hi[i * n..(i + 1) * n]);
            self.tight_valid[i] = member.set_state(lo, hi).is_ok();
            return Ok(false);
        }
        // (both contain the truth under the hypothesis: disjoint ends refute it, and the
        // interval member's side is kept; neither holds a NaN), branch-free
        let mut disjoint = false;
        let mut meet = |lo: &mut [f64], hi: &mut [f64], other: Intervals<'_>| {
            let ends = lo.iter_mut().zip(hi.iter_mut()).zip(other.lower().iter().zip(other.upper()));
            for ((lo, hi), (&a, &b)) in ends {
                let (l, u) = (if a > *lo { a } else { *lo }, if b < *hi { b } else { *hi });
                let meets = l <= u;
                (*lo, *hi) = if meets { (l, u) } else { (*lo, *hi) };
                disjoint |= !meets;
            }
        };
        meet(&mut self.now_lo[i * n..(i + 1) * n], &mut self.now_hi[i * n..(i + 1) * n], s.x());
        meet(&mut self.next_lo[i * n..(i + 1) * n], &mut self.next_hi[i * n..(i + 1) * n], s.x_pred());
        meet(&mut self.yn_lo[i * p..(i + 1) * p], &mut self.yn_hi[i * p..(i + 1) * p], s.y());
        meet(&mut self.yp_lo[i * p..(i + 1) * p], &mut self.yp_hi[i * p..(i + 1) * p], s.y_pred());
        for (flag, f) in self.flags[i * p..(i + 1) * p].iter_mut().zip(s.faults()) {
            *flag |= *f;
        }
        // the set is bounded when its hull is finite (the hull of a set with a non-finite
        // centre, generator or box entry is infinite on that row)
        let bounded = crate::check::all_finite(s.x_pred().lower()) && crate::check::all_finite(s.x_pred().upper());
        let refuted = disjoint || member.inconsistent();
        // the interval member continues from the intersection (not finite: it keeps its own);
        // the set restarts from it only when it has overflowed
        let (lo, hi) = (&self.next_lo[i * n..(i + 1) * n], &self.next_hi[i * n..(i + 1) * n]);
        let _ = self.members[i].set_state(lo, hi);
        if !bounded {
            let _ = member.set_state(lo, hi);
        }
        Ok(refuted)
    }
}
