//! Interval bound propagation (docs/method.md §2): z̲_k = φ(W⁺z̲ − W⁻z̄ + b), z̄_k likewise, through the
//! outward-rounded kernel of [`crate::interval`].
//!
//! Invariant: for every input in the box the exact value of every layer lies in the computed
//! interval (sound because every activation is monotone and every affine map is evaluated
//! with rigorous rounding allowances).

use super::NetworkBounds;
use crate::check::all_finite;
use crate::interval::{max_abs, product_with_error, widen_down, widen_up};
use alloc::vec::Vec;

impl NetworkBounds {
    /// Interval propagation of [lower, upper] through every stage; allocation-free.
    pub(super) fn ibp(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        let last = self.stages.len().saturating_sub(1);
        for (k, stage) in self.stages.iter_mut().enumerate() {
            let (r, c) = (stage.affine.rows(), stage.affine.cols());
            let (src_lo, src_hi) = if k == 0 { (&lower[..c], &upper[..c]) } else { (&self.lo[..c], &self.hi[..c]) };
            stage.affine.apply(src_lo, src_hi, &mut self.lo2[..r], &mut self.hi2[..r]);
            let (lo, hi) = if k == last {
                (&mut out_lower[..r], &mut out_upper[..r])
            } else {
                (&mut self.lo[..r], &mut self.hi[..r])
            };
            stage.activation.bounds_slice(&self.lo2[..r], &self.hi2[..r], lo, hi);
        }
    }

    /// Bounds at a point input (a measured y and a known u): one floating-point pass that
    /// carries a single bound on the distance of every computed value from its exact
    /// counterpart ([`crate::interval::SoundAffine::apply_point`],
    /// [`crate::network::Activation::point_slice`]). Returns false, leaving the outputs to
    /// interval propagation, when that bound exceeds 10⁻⁶ (1 + |f|) (large weights or
    /// inputs), as the entrywise propagation is then tighter.
    pub(super) fn point(&mut self, z: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) -> bool {
        let mut e = 0.0;
        let mut range = (f64::NEG_INFINITY, f64::INFINITY);
        for (k, stage) in self.stages.iter().enumerate() {
            let (r, c) = (stage.affine.rows(), stage.affine.cols());
            let src = if k == 0 { &z[..c] } else { &self.lo[..c] };
            // z is finite (the caller validates); a later stage's input is finite unless e = +∞
            e = stage.affine.apply_point_finite(src, e, &mut self.lo2[..r]);
            e = stage.activation.point_slice(&self.lo2[..r], e, &mut self.lo[..r]);
            range = stage.activation.range();
        }
        let out = &self.lo[..self.outputs];
        let size = max_abs(out);
        // an overflow (an infinite or NaN value or bound) fails the test too
        if !(all_finite(out) && e <= 1e-6 * (1.0 + size)) {
            return false;
        }
        for (i, &v) in out.iter().enumerate() {
            out_lower[i] = widen_down(v, e).max(range.0);
            out_upper[i] = widen_up(v, e).min(range.1);
        }
        true
    }

    /// The interval gain Γ (outputs × inputs, row-major): width(f) ≤ Γ · width(z) + O(rounding).
    /// Γ = Π_k σ_k |W_k| with σ_k the largest slope of φ_k: IBP's gain, valid for every method
    /// as each is intersected with IBP.
    pub fn interval_gain(&self) -> Vec<f64> {
        let mut gain: Option<(Vec<f64>, usize)> = None; // (rows × inputs, rows)
        for stage in &self.stages {
            let (r, c) = (stage.affine.rows(), stage.affine.cols());
            let s = stage.activation.max_slope();
            let abs: Vec<f64> = stage.affine.abs_weights().iter().map(|v| v * s).collect();
            gain = Some(match gain {
                None => (abs, r),
                Some((g, _)) => {
                    let (p, e) = product_with_error(&abs, &[], &g, &[], r, c, self.inputs);
                    (p.iter().zip(&e).map(|(a, b)| a + b).collect(), r)
                }
            });
        }
        gain.map(|(g, _)| g).unwrap_or_default()
    }
}
