//! Interval bound propagation (docs/method.md §2): z̲_k = φ(W⁺z̲ − W⁻z̄ + b), z̄_k likewise, through the
//! outward-rounded kernel of [`crate::interval`].
//!
//! Invariant: for every input in the box the exact value of every layer lies in the computed
//! interval (sound because every activation is monotone and every affine map is evaluated
//! with rigorous rounding allowances).

use super::{NetworkBounds, Stage};
use crate::check::all_finite;
use crate::interval::{max_abs, product_with_error, widen_down, widen_up};
use crate::network::Activation;
use alloc::vec::Vec;

/// A compiled network's stages as the traversals below read them: stage k is an affine map
/// (`shape(k)` = (rows, cols)) then a monotone activation. Implemented by the runtime's
/// [`NetworkBounds`] and by an exported plan ([`crate::plan`]), so that both evaluate a
/// network with the same functions.
pub(crate) trait Stages {
    /// The number of stages.
    fn count(&self) -> usize;
    /// Stage k's (rows, cols).
    fn shape(&self, k: usize) -> (usize, usize);
    /// Stage k's activation.
    fn activation(&self, k: usize) -> Activation;
    /// Stage k's affine map over a box ([`crate::interval::AffineRef::apply_with_offset`]).
    fn apply(&mut self, k: usize, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]);
    /// Stage k's affine map at a point ([`crate::interval::AffineRef::apply_point_finite`]).
    fn apply_point_finite(&self, k: usize, x: &[f64], e: f64, out: &mut [f64]) -> f64;
}

/// Interval propagation of [lower, upper] through every stage; allocation-free. `lo`, `hi`,
/// `lo2`, `hi2` hold at least the widest stage's rows.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn ibp_through<S: Stages>(
    stages: &mut S,
    (lo_buf, hi_buf): (&mut [f64], &mut [f64]),
    (lo2, hi2): (&mut [f64], &mut [f64]),
    lower: &[f64],
    upper: &[f64],
    out_lower: &mut [f64],
    out_upper: &mut [f64],
) {
    let count = stages.count();
    let last = count.saturating_sub(1);
    for k in 0..count {
        let (r, c) = stages.shape(k);
        let (src_lo, src_hi) = if k == 0 { (&lower[..c], &upper[..c]) } else { (&lo_buf[..c], &hi_buf[..c]) };
        stages.apply(k, src_lo, src_hi, &mut lo2[..r], &mut hi2[..r]);
        let (lo, hi) =
            if k == last { (&mut out_lower[..r], &mut out_upper[..r]) } else { (&mut lo_buf[..r], &mut hi_buf[..r]) };
        stages.activation(k).bounds_slice(&lo2[..r], &hi2[..r], lo, hi);
    }
}

/// Bounds at a point input (a measured y and a known u): one floating-point pass that carries
/// a single bound on the distance of every computed value from its exact counterpart
/// ([`crate::interval::SoundAffine::apply_point`], [`crate::network::Activation::point_slice`]).
/// Returns false, leaving the outputs to interval propagation, when that bound exceeds
/// 10⁻⁶ (1 + |f|) (large weights or inputs), as the entrywise propagation is then tighter.
/// `lo`, `lo2` hold at least the widest stage's rows; `outputs` is the last stage's rows.
#[inline]
pub(crate) fn point_through<S: Stages>(
    stages: &S,
    lo: &mut [f64],
    lo2: &mut [f64],
    outputs: usize,
    z: &[f64],
    out_lower: &mut [f64],
    out_upper: &mut [f64],
) -> bool {
    let mut e = 0.0;
    let mut range = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..stages.count() {
        let (r, c) = stages.shape(k);
        let src = if k == 0 { &z[..c] } else { &lo[..c] };
        // z is finite (the caller validates); a later stage's input is finite unless e = +∞
        e = stages.apply_point_finite(k, src, e, &mut lo2[..r]);
        let activation = stages.activation(k);
        e = activation.point_slice(&lo2[..r], e, &mut lo[..r]);
        range = activation.range();
    }
    let out = &lo[..outputs];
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

impl Stages for Vec<Stage> {
    #[inline]
    fn count(&self) -> usize {
        self.len()
    }

    #[inline]
    fn shape(&self, k: usize) -> (usize, usize) {
        (self[k].affine.rows(), self[k].affine.cols())
    }

    #[inline]
    fn activation(&self, k: usize) -> Activation {
        self[k].activation
    }

    #[inline]
    fn apply(&mut self, k: usize, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        self[k].affine.apply(lower, upper, out_lower, out_upper)
    }

    #[inline]
    fn apply_point_finite(&self, k: usize, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        self[k].affine.apply_point_finite(x, e, out)
    }
}

impl NetworkBounds {
    /// Interval propagation of [lower, upper] through every stage ([`ibp_through`]).
    pub(super) fn ibp(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        let bufs = (&mut self.lo[..], &mut self.hi[..]);
        let bufs2 = (&mut self.lo2[..], &mut self.hi2[..]);
        ibp_through(&mut self.stages, bufs, bufs2, lower, upper, out_lower, out_upper)
    }

    /// Bounds at a point input ([`point_through`]).
    pub(super) fn point(&mut self, z: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) -> bool {
        point_through(&self.stages, &mut self.lo, &mut self.lo2, self.outputs, z, out_lower, out_upper)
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
