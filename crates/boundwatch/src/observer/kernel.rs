//! The measured step's pieces over slices (docs/method.md §3, §7): the fault test of a
//! measurement against its predicted interval and the refinement of the state interval by
//! the rows of C that measure one state. The observer ([`super::Observer`]) and an exported
//! plan ([`crate::plan`]) both call these; they use only `core`.

/// A row of C that measures one state: y_row = coef · x_state + v_row (coef ≠ 0). `repr(C)`:
/// a C plan's array of rows is read in place.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct DirectRow {
    /// The output's index.
    pub row: usize,
    /// The state's index.
    pub state: usize,
    /// The non-zero entry C\[row, state\].
    pub coef: f64,
}

/// faults\[i\] = y_i lies outside \[expected_lower_i, expected_upper_i\] (eq. 19): certainly
/// inconsistent with the fault-free model when that interval is sound.
#[inline]
pub(crate) fn detect_faults(faults: &mut [bool], y: &[f64], expected_lower: &[f64], expected_upper: &[f64]) {
    for (((fault, &y), &lo), &hi) in faults.iter_mut().zip(y).zip(expected_lower).zip(expected_upper) {
        *fault = (y < lo) | (y > hi);
    }
}

/// out ⊇ a + b for the boxes a and b (each sum widened by 2ε of its terms' magnitudes and
/// an underflow term, which covers its rounding).
#[inline]
pub(crate) fn add_boxes(
    (al, au): (&[f64], &[f64]),
    (bl, bu): (&[f64], &[f64]),
    out_lo: &mut [f64],
    out_hi: &mut [f64],
) {
    for i in 0..out_lo.len() {
        let lo = al[i] + bl[i];
        let hi = au[i] + bu[i];
        out_lo[i] = lo - (al[i].abs() + bl[i].abs()) * (2.0 * f64::EPSILON) - 1e-300;
        out_hi[i] = hi + (au[i].abs() + bu[i].abs()) * (2.0 * f64::EPSILON) + 1e-300;
    }
}

/// Intersects the state interval \[x_lower, x_upper\] with {x : y − v̄ ≤ coef · x_state ≤ y − v̲}
/// for every direct row whose channel is not flagged faulty, each quotient rounded outward;
/// a measurement that contradicts the interval flags its channel instead (a certain fault).
/// Still sound, never wider.
#[inline]
pub(crate) fn refine_with_measurement(
    direct_rows: &[DirectRow],
    faults: &mut [bool],
    y: &[f64],
    (v_lower, v_upper): (&[f64], &[f64]),
    x_lower: &mut [f64],
    x_upper: &mut [f64],
) {
    for d in direct_rows {
        if faults[d.row] {
            continue;
        }
        // coef · x = y − v with v ∈ [v̲, v̄]
        let lo = (y[d.row] - v_upper[d.row]).next_down();
        let hi = (y[d.row] - v_lower[d.row]).next_up();
        let (a, b) = if d.coef > 0.0 { (lo / d.coef, hi / d.coef) } else { (hi / d.coef, lo / d.coef) };
        let (a, b) = (a.next_down(), b.next_up());
        let (new_lo, new_hi) = (x_lower[d.state].max(a), x_upper[d.state].min(b));
        if new_lo > new_hi {
            // the measurement contradicts the interval: a certain fault on this channel
            faults[d.row] = true;
        } else {
            x_lower[d.state] = new_lo;
            x_upper[d.state] = new_hi;
        }
    }
}

/// What the network reads (`network.source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NetworkRead {
    /// [y; u]: the measurement (a point) and the input.
    Measurement,
    /// [x; v; u] from the state interval (after the refinement), or [x; u] when the noise box
    /// is folded into the first stage (`with_noise` false).
    State {
        /// Whether the noise box \[v\] is an input of the network.
        with_noise: bool,
    },
}
