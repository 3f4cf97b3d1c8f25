//! Outward-rounded interval arithmetic for affine maps, the one kernel every bound uses.
//!
//! Invariant: for every x with `lower ≤ x ≤ upper` and every exact weight matrix W with
//! |W − Ŵ| ≤ E (Ŵ the stored weights, E the stored error bound), [`SoundAffine::apply`]
//! returns `out_lower ≤ W x + b ≤ out_upper` for the *exact* real value of W x + b, although
//! it computes in f64: each dot product carries an a-priori rounding allowance
//! (Higham's γ_K bound, doubled) plus a tiny absolute term for underflow.

/// Unit roundoff of f64 (2⁻⁵³).
const UNIT: f64 = f64::EPSILON / 2.0;
/// Absolute allowance for underflow in a dot product (≫ K · 2⁻¹⁰⁷⁴ for any practical K).
const TINY: f64 = 1e-300;

/// Relative rounding allowance of a K-term floating-point dot product, generously doubled so
/// that the allowance's own computation is covered too.
#[inline]
pub fn dot_allowance(terms: usize) -> f64 {
    2.0 * (terms as f64 + 4.0) * UNIT
}

/// Rounds a computed lower bound down by `allow · magnitude` plus the underflow term.
#[inline]
pub fn widen_down(value: f64, allow: f64) -> f64 {
    (value - allow - TINY).next_down()
}

/// Rounds a computed upper bound up by `allow · magnitude` plus the underflow term.
#[inline]
pub fn widen_up(value: f64, allow: f64) -> f64 {
    (value + allow + TINY).next_up()
}

/// A row-major affine map x ↦ W x + b prepared for sound interval evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct SoundAffine {
    rows: usize,
    cols: usize,
    /// W⁺ = max(W, 0), row-major.
    pos: Vec<f64>,
    /// W⁻ = max(−W, 0), row-major.
    neg: Vec<f64>,
    /// Elementwise bound on |W_exact − Ŵ| (empty when the weights are exact).
    err: Vec<f64>,
    bias: Vec<f64>,
    /// Bound on |b_exact − b̂| (empty when the bias is exact).
    bias_err: Vec<f64>,
    /// Dot-product allowance for `cols + 1` terms.
    allow: f64,
}

impl SoundAffine {
    /// An affine map with exact row-major weights `w` (rows × cols) and exact bias.
    pub fn new(rows: usize, cols: usize, w: &[f64], bias: &[f64]) -> Self {
        Self::with_error(rows, cols, w, bias, &[], &[])
    }

    /// An affine map whose stored weights and bias are within `err` / `bias_err` of the
    /// exact ones (empty slices mean exact).
    pub fn with_error(rows: usize, cols: usize, w: &[f64], bias: &[f64], err: &[f64], bias_err: &[f64]) -> Self {
        debug_assert_eq!(w.len(), rows * cols);
        debug_assert_eq!(bias.len(), rows);
        SoundAffine {
            rows,
            cols,
            pos: w.iter().map(|v| v.max(0.0)).collect(),
            neg: w.iter().map(|v| (-v).max(0.0)).collect(),
            err: err.to_vec(),
            bias: bias.to_vec(),
            bias_err: bias_err.to_vec(),
            allow: dot_allowance(cols + 1),
        }
    }

    /// Output dimension.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Input dimension.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Sound enclosure of { W x + b : lower ≤ x ≤ upper }. Allocation-free.
    ///
    /// Slices must have lengths `cols` (inputs) and `rows` (outputs).
    #[inline]
    pub fn apply(&self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        let cols = self.cols;
        let lower = &lower[..cols];
        let upper = &upper[..cols];
        for i in 0..self.rows {
            let pos = &self.pos[i * cols..(i + 1) * cols];
            let neg = &self.neg[i * cols..(i + 1) * cols];
            let b = self.bias[i];
            let (mut lo, mut hi) = (b, b);
            let (mut mag_lo, mut mag_hi) = (b.abs(), b.abs());
            for j in 0..cols {
                let (p, q) = (pos[j], neg[j]);
                let (l, u) = (lower[j], upper[j]);
                let lo_term = p * l - q * u;
                let hi_term = p * u - q * l;
                lo += lo_term;
                hi += hi_term;
                mag_lo += (p * l).abs() + (q * u).abs();
                mag_hi += (p * u).abs() + (q * l).abs();
            }
            let mut extra = 0.0;
            if !self.err.is_empty() {
                let err = &self.err[i * cols..(i + 1) * cols];
                for j in 0..cols {
                    extra += err[j] * lower[j].abs().max(upper[j].abs());
                }
            }
            if !self.bias_err.is_empty() {
                extra += self.bias_err[i];
            }
            // `extra` is a sum of non-negative products: inflate it by the same allowance.
            let extra = extra * (1.0 + self.allow);
            out_lower[i] = widen_down(lo, self.allow * mag_lo + extra);
            out_upper[i] = widen_up(hi, self.allow * mag_hi + extra);
        }
    }

    /// |Ŵ| + E, row-major: the width gain of this map (width out ≤ |W| · width in + 2·allowance).
    pub fn abs_weights(&self) -> Vec<f64> {
        (0..self.rows * self.cols)
            .map(|k| self.pos[k] + self.neg[k] + self.err.get(k).copied().unwrap_or(0.0))
            .collect()
    }
}

/// Row-major product of `a` (r × m) and `b` (m × c) with an elementwise bound on the rounding
/// error of the computed product, given error bounds `ea`, `eb` on the factors (empty: exact).
///
/// Returns (product, error bound): |A_exact B_exact − P̂| ≤ E.
pub fn product_with_error(
    a: &[f64],
    ea: &[f64],
    b: &[f64],
    eb: &[f64],
    r: usize,
    m: usize,
    c: usize,
) -> (Vec<f64>, Vec<f64>) {
    let allow = dot_allowance(m);
    let at = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(0.0);
    let mut prod = vec![0.0; r * c];
    let mut err = vec![0.0; r * c];
    for i in 0..r {
        for j in 0..c {
            let (mut s, mut mag, mut e) = (0.0, 0.0, 0.0);
            for k in 0..m {
                let (x, y) = (a[i * m + k], b[k * c + j]);
                let (ex, ey) = (at(ea, i * m + k), at(eb, k * c + j));
                s += x * y;
                mag += (x * y).abs();
                e += x.abs() * ey + ex * y.abs() + ex * ey;
            }
            prod[i * c + j] = s;
            err[i * c + j] = widen_up(allow * mag + e * (1.0 + allow), 0.0);
        }
    }
    (prod, err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encloses_exact_value_of_badly_rounded_sum() {
        // 0.1 + 0.2 − 0.3 is not 0 in f64; the exact value with these f64 inputs is tiny and
        // positive; the enclosure must contain it.
        let map = SoundAffine::new(1, 3, &[1.0, 1.0, -1.0], &[0.0]);
        let x = [0.1, 0.2, 0.3];
        let (mut lo, mut hi) = ([0.0], [0.0]);
        map.apply(&x, &x, &mut lo, &mut hi);
        assert!(lo[0] < 0.0 && hi[0] > 0.0, "[{}, {}]", lo[0], hi[0]);
        assert!(hi[0] - lo[0] < 1e-14);
    }

    #[test]
    fn weight_error_widens() {
        let exact = SoundAffine::new(1, 1, &[2.0], &[0.0]);
        let inexact = SoundAffine::with_error(1, 1, &[2.0], &[0.0], &[0.5], &[]);
        let (mut lo, mut hi) = ([0.0], [0.0]);
        exact.apply(&[1.0], &[1.0], &mut lo, &mut hi);
        assert!(lo[0] <= 2.0 && hi[0] >= 2.0 && hi[0] - lo[0] < 1e-14);
        inexact.apply(&[1.0], &[1.0], &mut lo, &mut hi);
        assert!(lo[0] <= 1.5 && hi[0] >= 2.5);
    }
}
