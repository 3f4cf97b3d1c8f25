//! Linear relaxations of the activations (docs/method.md §8.3): one type per activation.
//!
//! Invariant: for pre-activation bounds l ≤ u (finite floats) the [`Lines`] of
//! [`Relaxation::lines`] satisfy, in exact real arithmetic on the stored coefficients,
//! `lower_slope·z + lower_offset ≤ φ(z) ≤ upper_slope·z + upper_offset` for every real z in
//! [l, u], φ the exact activation. The slopes are chosen heuristically (CROWN's choices); the
//! offsets are then computed with directed rounding from bounds of φ that hold in spite of
//! libm error ([`Activation::eval_down`], [`Activation::eval_up`]), so a slope that is off by
//! rounding costs tightness, never soundness.

use crate::network::Activation;

/// A number ≥ the exact a·b (one step up only when the product was rounded down; Dekker's
/// exact product error, valid without overflow or underflow, else one step up always).
#[inline]
fn mul_up(a: f64, b: f64) -> f64 {
    let p = a * b;
    match product_error(a, b, p) {
        Some(e) if e <= 0.0 => p,
        _ => p.next_up(),
    }
}

/// A number ≤ the exact a·b.
#[inline]
fn mul_down(a: f64, b: f64) -> f64 {
    let p = a * b;
    match product_error(a, b, p) {
        Some(e) if e >= 0.0 => p,
        _ => p.next_down(),
    }
}

/// A number ≥ the exact a − b (Knuth's two-sum error).
#[inline]
fn sub_up(a: f64, b: f64) -> f64 {
    let s = a - b;
    if sum_error(a, -b, s) <= 0.0 {
        s
    } else {
        s.next_up()
    }
}

/// A number ≤ the exact a − b.
#[inline]
fn sub_down(a: f64, b: f64) -> f64 {
    let s = a - b;
    if sum_error(a, -b, s) >= 0.0 {
        s
    } else {
        s.next_down()
    }
}

/// The exact a + b − s for s = fl(a + b) (two-sum; NaN on overflow, which then rounds outward).
#[inline]
fn sum_error(a: f64, b: f64, s: f64) -> f64 {
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    if s.is_finite() {
        e
    } else {
        f64::NAN
    }
}

/// The exact a·b − p for p = fl(a·b) by Veltkamp splitting, when no intermediate can
/// overflow or lose bits to underflow; else None.
#[inline]
fn product_error(a: f64, b: f64, p: f64) -> Option<f64> {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let safe = |x: f64| x == 0.0 || (x.abs() < 1e150 && x.abs() > 1e-140);
    if !(safe(a) && safe(b) && (p == 0.0 || p.abs() > 1e-280)) {
        return None;
    }
    let split = |x: f64| {
        let c = SPLIT * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    Some(((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// A lower and an upper line of φ on an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lines {
    /// Slope of the lower line.
    pub lower_slope: f64,
    /// Offset of the lower line.
    pub lower_offset: f64,
    /// Slope of the upper line.
    pub upper_slope: f64,
    /// Offset of the upper line.
    pub upper_offset: f64,
}

impl Lines {
    /// The constant lines φ_down(l) ≤ φ(z) ≤ φ_up(u): sound for every monotone φ.
    fn constant(act: Activation, l: f64, u: f64) -> Lines {
        Lines { lower_slope: 0.0, lower_offset: act.eval_down(l), upper_slope: 0.0, upper_offset: act.eval_up(u) }
    }

    fn is_finite(&self) -> bool {
        self.lower_slope.is_finite()
            && self.lower_offset.is_finite()
            && self.upper_slope.is_finite()
            && self.upper_offset.is_finite()
    }
}

/// How one activation is relaxed by lines.
pub trait Relaxation {
    /// Whether φ is affine on [l, u]: its lines are then exact, so they do not depend on how
    /// tight l and u are (CROWN skips the back-substitution of such neurons).
    fn is_affine_on(&self, l: f64, u: f64) -> bool;

    /// Sound lines of φ on [l, u], l ≤ u finite (see the module invariant).
    fn lines(&self, l: f64, u: f64) -> Lines;
}

/// The relaxation of `act` on [l, u]; sound for every l ≤ u (constant lines when an interval
/// is degenerate, infinite or the lines would not be finite).
pub fn lines(act: Activation, l: f64, u: f64) -> Lines {
    if !(l.is_finite() && u.is_finite() && l <= u) {
        return Lines::constant(act, l, u);
    }
    // the common stable relu first (the lines PiecewiseLinear gives: the piece at l)
    match act {
        Activation::Relu if l >= 0.0 => return LinearRelaxation.lines(l, u),
        Activation::Relu if u <= 0.0 => {
            return Lines { lower_slope: 0.0, lower_offset: 0.0, upper_slope: 0.0, upper_offset: 0.0 }
        }
        _ => {}
    }
    let lines = match act {
        Activation::Linear => LinearRelaxation.lines(l, u),
        Activation::Relu => PiecewiseLinear::relu().lines(l, u),
        Activation::LeakyRelu { slope } => PiecewiseLinear::leaky_relu(slope).lines(l, u),
        Activation::Clip { lower, upper } => PiecewiseLinear::clip(lower, upper).lines(l, u),
        Activation::Tanh => SShaped(TanhCurve).lines(l, u),
        Activation::Sigmoid => SShaped(SigmoidCurve).lines(l, u),
    };
    if lines.is_finite() {
        lines
    } else {
        Lines::constant(act, l, u)
    }
}

/// Whether `act` is affine on [l, u] (see [`Relaxation::is_affine_on`]).
pub fn is_affine_on(act: Activation, l: f64, u: f64) -> bool {
    match act {
        Activation::Linear => true,
        Activation::Relu => PiecewiseLinear::relu().is_affine_on(l, u),
        Activation::LeakyRelu { slope } => PiecewiseLinear::leaky_relu(slope).is_affine_on(l, u),
        Activation::Clip { lower, upper } => PiecewiseLinear::clip(lower, upper).is_affine_on(l, u),
        Activation::Tanh | Activation::Sigmoid => false,
    }
}

/// Whether `act` is constant on (−∞, u] (relu for u ≤ 0, clip for u at or below its lower
/// bound): then φ([l, u]) is the single value φ(u) for every l ≤ u.
pub fn is_constant_below(act: Activation, u: f64) -> bool {
    match act {
        Activation::Relu => u <= 0.0,
        Activation::Clip { lower, .. } => u <= lower,
        _ => false,
    }
}

/// The identity: exact lines.
pub struct LinearRelaxation;

impl Relaxation for LinearRelaxation {
    fn is_affine_on(&self, _: f64, _: f64) -> bool {
        true
    }

    fn lines(&self, _: f64, _: f64) -> Lines {
        Lines { lower_slope: 1.0, lower_offset: 0.0, upper_slope: 1.0, upper_offset: 0.0 }
    }
}

/// A continuous piecewise-linear φ with at most two kinks (relu, leaky relu, clip/hardtanh).
///
/// φ − α z is piecewise linear too, so its extremes over [l, u] are at l, u or a kink inside:
/// the offsets are the directed-rounded extremes over those points, sound for any slope α.
/// On an interval without a kink inside, φ is one of its pieces, φ(z) = s z + o exactly with
/// the stored s and o (slopes 0 or 1 or the leaky slope through the origin, offsets 0 or a
/// clip bound): both lines are that piece, with no rounding at all.
/// Slopes: on an interval with one kink, the chord on the side where φ is curved away from it
/// (the upper line of a convex kink, the lower of a concave one) and on the other side the
/// piece whose gap to φ has the smaller area (CROWN's adaptive choice: slope 1 for relu iff
/// u > −l); with two kinks (clip around both ends), on each side the flat piece or the line
/// through the near kink and the far end, whichever is larger (smaller) at the midpoint.
pub struct PiecewiseLinear {
    act: Activation,
    /// The kinks in increasing order (one or two), with the slope of φ after each.
    kinks: [f64; 2],
    count: usize,
    /// The slopes of φ on the pieces: before the first kink, between, after the last.
    slopes: [f64; 3],
    /// The offsets of the pieces: φ(z) = slopes[p] z + offsets[p] exactly on piece p.
    offsets: [f64; 3],
}

impl PiecewiseLinear {
    fn relu() -> Self {
        PiecewiseLinear {
            act: Activation::Relu,
            kinks: [0.0, 0.0],
            count: 1,
            slopes: [0.0, 1.0, 1.0],
            offsets: [0.0; 3],
        }
    }

    fn leaky_relu(slope: f64) -> Self {
        PiecewiseLinear {
            act: Activation::LeakyRelu { slope },
            kinks: [0.0, 0.0],
            count: 1,
            slopes: [slope, 1.0, 1.0],
            offsets: [0.0; 3],
        }
    }

    fn clip(lower: f64, upper: f64) -> Self {
        let act = Activation::Clip { lower, upper };
        match (lower.is_finite(), upper.is_finite()) {
            (true, true) if lower < upper => PiecewiseLinear {
                act,
                kinks: [lower, upper],
                count: 2,
                slopes: [0.0, 1.0, 0.0],
                offsets: [lower, 0.0, upper],
            },
            (true, true) => {
                PiecewiseLinear { act, kinks: [lower, lower], count: 1, slopes: [0.0; 3], offsets: [lower; 3] }
            }
            (true, false) => PiecewiseLinear {
                act,
                kinks: [lower, lower],
                count: 1,
                slopes: [0.0, 1.0, 1.0],
                offsets: [lower, 0.0, 0.0],
            },
            (false, true) => PiecewiseLinear {
                act,
                kinks: [upper, upper],
                count: 1,
                slopes: [1.0, 0.0, 0.0],
                offsets: [0.0, upper, upper],
            },
            (false, false) => PiecewiseLinear { act, kinks: [0.0, 0.0], count: 0, slopes: [1.0; 3], offsets: [0.0; 3] },
        }
    }

    fn kinks(&self) -> &[f64] {
        &self.kinks[..self.count]
    }

    /// A rigorous lower bound of min over [l, u] of φ(z) − α z (directed rounding; φ from its
    /// sound evaluation bounds): the lower line's offset.
    fn low_offset(&self, alpha: f64, l: f64, u: f64) -> f64 {
        let gap = |z: f64| sub_down(self.act.eval_down(z), mul_up(alpha, z));
        let inside = self.kinks().iter().filter(|&&k| l < k && k < u);
        inside.fold(gap(l).min(gap(u)), |low, &k| low.min(gap(k)))
    }

    /// A rigorous upper bound of max over [l, u] of φ(z) − α z: the upper line's offset.
    fn high_offset(&self, alpha: f64, l: f64, u: f64) -> f64 {
        let gap = |z: f64| sub_up(self.act.eval_up(z), mul_down(alpha, z));
        let inside = self.kinks().iter().filter(|&&k| l < k && k < u);
        inside.fold(gap(l).max(gap(u)), |high, &k| high.max(gap(k)))
    }

    /// The chord slope (φ(u) − φ(l)) / (u − l) in floating point (any slope is sound).
    fn chord(&self, l: f64, u: f64) -> f64 {
        (self.act.eval(u) - self.act.eval(l)) / (u - l)
    }
}

impl Relaxation for PiecewiseLinear {
    fn is_affine_on(&self, l: f64, u: f64) -> bool {
        self.kinks().iter().all(|&k| !(l < k && k < u))
    }

    fn lines(&self, l: f64, u: f64) -> Lines {
        let Some(i) = self.kinks().iter().position(|&k| l < k && k < u) else {
            // affine on [l, u]: φ is the piece there, exactly (by continuity also at a kink)
            let piece = self.kinks().iter().filter(|&&k| k <= l).count();
            let (slope, offset) = (self.slopes[piece], self.offsets[piece]);
            return Lines { lower_slope: slope, lower_offset: offset, upper_slope: slope, upper_offset: offset };
        };
        let last = self.kinks().iter().rposition(|&k| l < k && k < u).unwrap_or(i);
        let (before, after) = (self.slopes[i], self.slopes[last + 1]);
        let (lower_slope, upper_slope) = if i == last {
            // one kink k: convex if the slope grows there
            let k = self.kinks[i];
            let chord = self.chord(l, u);
            // the piece with the smaller gap area: the one covering more of [l, u]
            let piece = if u - k > k - l { after } else { before };
            if after >= before {
                (piece, chord)
            } else {
                (chord, piece)
            }
        } else {
            // two kinks (clip [a, b] inside (l, u)): flat ends, slope 1 between
            let (a, b) = (self.kinks[0], self.kinks[1]);
            let mid = l + 0.5 * (u - l);
            let through_a = (b - a) / (u - a);
            let through_b = (b - a) / (b - l);
            let lower = if a + through_a * (mid - a) > a { through_a } else { 0.0 };
            let upper = if b + through_b * (mid - b) < b { through_b } else { 0.0 };
            (lower, upper)
        };
        let lower_offset = self.low_offset(lower_slope, l, u);
        let upper_offset = self.high_offset(upper_slope, l, u);
        Lines { lower_slope, lower_offset, upper_slope, upper_offset }
    }
}

/// A smooth increasing φ, convex on (−∞, 0] and concave on [0, ∞) (tanh, sigmoid), with
/// sound value bounds and a sound enclosure of φ'.
pub trait Curve {
    /// The activation, for its sound value bounds.
    fn activation(&self) -> Activation;
    /// An enclosure [a, b] ∋ φ'(z) for the exact φ.
    fn slope_bounds(&self, z: f64) -> (f64, f64);
    /// φ'(z) in plain floating point (libm's functions in every build, so that the std and
    /// no_std builds choose the same tangents).
    fn slope(&self, z: f64) -> f64;
    /// Approximately the z ≥ 0 with φ'(z) = s (0 for s ≥ φ'(0), +∞ for s ≤ 0); any value
    /// is sound, an accurate one is tight.
    fn inverse_slope(&self, s: f64) -> f64;
}

/// tanh: φ' = 1 − tanh².
pub struct TanhCurve;

impl Curve for TanhCurve {
    fn activation(&self) -> Activation {
        Activation::Tanh
    }

    fn slope_bounds(&self, z: f64) -> (f64, f64) {
        let (t_lo, t_hi) = (Activation::Tanh.eval_down(z), Activation::Tanh.eval_up(z));
        let sq_max = (t_lo * t_lo).max(t_hi * t_hi).next_up();
        let sq_min = if t_lo <= 0.0 && t_hi >= 0.0 { 0.0 } else { (t_lo * t_lo).min(t_hi * t_hi).next_down() };
        ((1.0 - sq_max).next_down().max(0.0), (1.0 - sq_min.max(0.0)).next_up().min(1.0))
    }

    fn slope(&self, z: f64) -> f64 {
        let t = libm::tanh(z);
        1.0 - t * t
    }

    fn inverse_slope(&self, s: f64) -> f64 {
        if s >= 1.0 {
            return 0.0;
        }
        if s <= 0.0 {
            return f64::INFINITY;
        }
        libm::atanh(libm::sqrt(1.0 - s))
    }
}

/// The logistic sigmoid: φ' = φ (1 − φ).
pub struct SigmoidCurve;

impl Curve for SigmoidCurve {
    fn activation(&self) -> Activation {
        Activation::Sigmoid
    }

    fn slope_bounds(&self, z: f64) -> (f64, f64) {
        let (s_lo, s_hi) = (Activation::Sigmoid.eval_down(z), Activation::Sigmoid.eval_up(z));
        // h(s) = s (1 − s): concave, increasing below 1/2, decreasing above
        let h_down = |s: f64| (s * (1.0 - s).next_down()).next_down();
        let h_up = |s: f64| (s * (1.0 - s).next_up()).next_up();
        let lo = h_down(s_lo).min(h_down(s_hi)).max(0.0);
        let hi = if s_lo <= 0.5 && s_hi >= 0.5 { 0.25 } else { h_up(s_lo).max(h_up(s_hi)).min(0.25) };
        (lo, hi)
    }

    fn slope(&self, z: f64) -> f64 {
        let s = Activation::Sigmoid.eval(z);
        s * (1.0 - s)
    }

    fn inverse_slope(&self, s: f64) -> f64 {
        if s >= 0.25 {
            return 0.0;
        }
        if s <= 0.0 {
            return f64::INFINITY;
        }
        let r = libm::sqrt(1.0 - 4.0 * s);
        libm::log((1.0 + r) / (1.0 - r))
    }
}

/// The relaxation of an S-shaped [`Curve`].
///
/// Slopes as in CROWN: on a convex interval (u ≤ 0) the chord above and the tangent at the
/// midpoint below; on a concave one the mirror image; across the inflection point the chord
/// where it is valid (chord slope ≤ φ'(u) for the upper line, ≤ φ'(l) for the lower), else
/// the tangent through the far end point (found by bisection). Offsets come from
/// `SShaped::max_gap` / `SShaped::min_gap`, rigorous for any slope.
pub struct SShaped<C: Curve>(pub C);

/// Bisection steps for the tangent point through an end point (tightness only).
const TANGENT_STEPS: usize = 24;

impl<C: Curve> SShaped<C> {
    fn phi(&self) -> Activation {
        self.0.activation()
    }

    /// An upper bound of φ(z) − α z (φ from its sound upper bound, rounding upward).
    fn gap_up(&self, alpha: f64, z: f64) -> f64 {
        sub_up(self.phi().eval_up(z), mul_down(alpha, z))
    }

    /// A lower bound of φ(z) − α z.
    fn gap_down(&self, alpha: f64, z: f64) -> f64 {
        sub_down(self.phi().eval_down(z), mul_up(alpha, z))
    }

    /// An upper bound of |φ'(d) − α|.
    fn slope_miss(&self, alpha: f64, d: f64) -> f64 {
        let (lo, hi) = self.0.slope_bounds(d);
        (hi - alpha).max(alpha - lo).max(0.0).next_up()
    }

    /// A rigorous upper bound of max over [l, u] of g(z) = φ(z) − α z.
    ///
    /// On the convex part [l, min(u, 0)] g is convex: its maximum is at an end. On the concave
    /// part [p, u], p = max(l, 0), g' = φ' − α is decreasing: if α ≤ φ'(u) then g' ≥ 0 and
    /// the maximum is g(u); if α ≥ φ'(p) it is g(p); else g is concave and
    /// g(z) ≤ g(d) + |g'(d)| · max(d − p, u − d) for any d in [p, u] (`hint` ≈ the root of g').
    fn max_gap(&self, alpha: f64, l: f64, u: f64, hint: Option<f64>) -> f64 {
        let mut high = f64::NEG_INFINITY;
        if l < 0.0 {
            high = high.max(self.gap_up(alpha, l)).max(self.gap_up(alpha, u.min(0.0)));
        }
        if u > 0.0 {
            let p = l.max(0.0);
            high = high.max(if alpha <= self.0.slope_bounds(u).0 {
                self.gap_up(alpha, u)
            } else if alpha >= self.0.slope_bounds(p).1 {
                self.gap_up(alpha, p)
            } else {
                let d = hint.unwrap_or_else(|| self.0.inverse_slope(alpha)).clamp(p, u);
                let reach = (d - p).max(u - d).next_up();
                (self.gap_up(alpha, d) + (self.slope_miss(alpha, d) * reach).next_up()).next_up()
            });
        }
        high
    }

    /// A rigorous lower bound of min over [l, u] of g(z) = φ(z) − α z (the mirror of
    /// [`SShaped::max_gap`]: ends on the concave part, the tangent argument on the convex one,
    /// where g' is increasing).
    fn min_gap(&self, alpha: f64, l: f64, u: f64, hint: Option<f64>) -> f64 {
        let mut low = f64::INFINITY;
        if u > 0.0 {
            low = low.min(self.gap_down(alpha, l.max(0.0))).min(self.gap_down(alpha, u));
        }
        if l < 0.0 {
            let q = u.min(0.0);
            low = low.min(if alpha <= self.0.slope_bounds(l).0 {
                self.gap_down(alpha, l)
            } else if alpha >= self.0.slope_bounds(q).1 {
                self.gap_down(alpha, q)
            } else {
                let d = hint.unwrap_or_else(|| -self.0.inverse_slope(alpha)).clamp(l, q);
                let reach = (d - l).max(q - d).next_up();
                (self.gap_down(alpha, d) - (self.slope_miss(alpha, d) * reach).next_up()).next_down()
            });
        }
        low
    }

    /// The tangent point d between `from` and `to` whose tangent passes (approximately)
    /// through (end, φ(end)), by bisection: `above` says on which side of φ the line must be.
    fn tangent_through(&self, end: f64, from: f64, to: f64, above: bool) -> f64 {
        let phi = self.phi();
        let target = phi.eval(end);
        let (mut good, mut bad) = (to, from);
        for _ in 0..TANGENT_STEPS {
            let d = bad + 0.5 * (good - bad);
            let at_end = phi.eval(d) + self.0.slope(d) * (end - d);
            if (at_end >= target) == above {
                good = d;
            } else {
                bad = d;
            }
        }
        good
    }
}

impl<C: Curve> Relaxation for SShaped<C> {
    fn is_affine_on(&self, _: f64, _: f64) -> bool {
        false
    }

    fn lines(&self, l: f64, u: f64) -> Lines {
        let phi = self.phi();
        if u - l <= 1e-12 * (1.0 + l.abs().max(u.abs())) {
            return Lines::constant(phi, l, u);
        }
        let chord = (phi.eval(u) - phi.eval(l)) / (u - l);
        let mid = l + 0.5 * (u - l);
        let ((lower_slope, lower_hint), (upper_slope, upper_hint)) = if u <= 0.0 {
            ((self.0.slope(mid), Some(mid)), (chord, None))
        } else if l >= 0.0 {
            ((chord, None), (self.0.slope(mid), Some(mid)))
        } else {
            let upper = if chord <= self.0.slope(u) {
                (chord, None)
            } else {
                let d = self.tangent_through(l, 0.0, u, true);
                (self.0.slope(d), Some(d))
            };
            let lower = if chord <= self.0.slope(l) {
                (chord, None)
            } else {
                let d = self.tangent_through(u, 0.0, l, false);
                (self.0.slope(d), Some(d))
            };
            (lower, upper)
        };
        Lines {
            lower_slope,
            lower_offset: self.min_gap(lower_slope, l, u, lower_hint),
            upper_slope,
            upper_offset: self.max_gap(upper_slope, l, u, upper_hint),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(act: Activation, z: f64) -> f64 {
        match act {
            Activation::Tanh => z.tanh(),
            _ => act.eval(z),
        }
    }

    const ACTS: [Activation; 7] = [
        Activation::Relu,
        Activation::LeakyRelu { slope: 0.1 },
        Activation::LeakyRelu { slope: 3.0 },
        Activation::Clip { lower: -1.0, upper: 1.0 },
        Activation::Clip { lower: 0.0, upper: f64::INFINITY },
        Activation::Tanh,
        Activation::Sigmoid,
    ];

    #[test]
    fn lines_enclose_the_activation_on_the_interval() {
        let ends = [-40.0, -7.0, -3.0, -1.2, -1.0, -0.5, -0.01, 0.0, 1e-9, 0.02, 0.4, 1.0, 1.5, 2.5, 8.0, 35.0];
        for act in ACTS {
            for &l in &ends {
                for &u in &ends {
                    if l > u {
                        continue;
                    }
                    let lines = lines(act, l, u);
                    for s in 0..=400 {
                        let z = (l + (u - l) * s as f64 / 400.0).clamp(l, u);
                        let f = exact(act, z);
                        let lo = lines.lower_slope * z + lines.lower_offset;
                        let hi = lines.upper_slope * z + lines.upper_offset;
                        // the line values here are rounded: allow a relative 1e-15 for that
                        let tol = 1e-15 * (1.0 + (lines.lower_slope * z).abs() + (lines.upper_slope * z).abs());
                        assert!(lo <= f + tol && f <= hi + tol, "{act:?} on [{l}, {u}] at {z}: {lo} ≤ {f} ≤ {hi}");
                    }
                }
            }
        }
    }

    #[test]
    fn directed_operations_bracket_the_exact_value() {
        // 0.1·3 and 1 − 10⁻²⁰ are not floats; 0.5·3 and 1 − 0.25 are
        assert!(mul_down(0.1, 3.0) < mul_up(0.1, 3.0));
        assert_eq!((mul_down(0.5, 3.0), mul_up(0.5, 3.0)), (1.5, 1.5));
        assert_eq!((sub_down(1.0, 0.25), sub_up(1.0, 0.25)), (0.75, 0.75));
        assert!(sub_down(1.0, 1e-20) < 1.0 && sub_up(1.0, 1e-20) == 1.0);
        // 1 + 2⁻⁶⁰ − 1 rounds to 0: the directed versions keep the sign of the exact value
        let tiny = 2f64.powi(-60);
        assert!(sub_up(1.0 + 0.0, -tiny) > 1.0 && sub_down(1.0, -tiny) == 1.0);
        assert!(mul_up(1e200, 1e200).is_infinite() && mul_down(1e-200, 1e-200) < 0.0);
    }

    #[test]
    fn relu_lines_are_crowns() {
        let r = lines(Activation::Relu, -1.0, 3.0);
        assert!((r.upper_slope - 0.75).abs() < 1e-15 && (r.upper_offset - 0.75).abs() < 1e-15);
        assert_eq!((r.lower_slope, r.lower_offset), (1.0, 0.0));
        let r = lines(Activation::Relu, -3.0, 1.0);
        assert_eq!((r.lower_slope, r.lower_offset), (0.0, 0.0));
        let r = lines(Activation::Relu, 0.5, 1.0);
        assert_eq!(r, Lines { lower_slope: 1.0, lower_offset: 0.0, upper_slope: 1.0, upper_offset: 0.0 });
        assert!(is_affine_on(Activation::Relu, -2.0, 0.0) && !is_affine_on(Activation::Relu, -2.0, 0.1));
    }

    /// Without a kink inside the interval both lines are the piece itself, with no rounding.
    #[test]
    fn lines_of_a_piece_are_the_piece_exactly() {
        let piece = |s: f64, o: f64| Lines { lower_slope: s, lower_offset: o, upper_slope: s, upper_offset: o };
        assert_eq!(lines(Activation::Relu, -3.0, -0.5), piece(0.0, 0.0));
        assert_eq!(lines(Activation::Relu, 0.0, 0.0), piece(1.0, 0.0));
        assert_eq!(lines(Activation::LeakyRelu { slope: 0.1 }, -3.0, -0.7), piece(0.1, 0.0));
        let clip = Activation::Clip { lower: -0.3, upper: 0.7 };
        assert_eq!(lines(clip, -2.0, -0.3), piece(0.0, -0.3));
        assert_eq!(lines(clip, -0.3, 0.7), piece(1.0, 0.0));
        assert_eq!(lines(clip, 0.7, 9.0), piece(0.0, 0.7));
        assert_eq!(lines(Activation::Clip { lower: 0.2, upper: f64::INFINITY }, -1.0, 0.1), piece(0.0, 0.2));
        assert_eq!(lines(Activation::Clip { lower: f64::NEG_INFINITY, upper: 0.2 }, 0.3, 1.0), piece(0.0, 0.2));
        assert_eq!(lines(Activation::Clip { lower: 0.5, upper: 0.5 }, -1.0, 1.0), piece(0.0, 0.5));
    }

    #[test]
    fn tanh_lines_are_tangents_and_chords() {
        // concave interval: the chord below, the tangent at the midpoint above
        let r = lines(Activation::Tanh, 0.5, 1.5);
        let chord = (1.5f64.tanh() - 0.5f64.tanh()) / 1.0;
        assert!((r.lower_slope - chord).abs() < 1e-15);
        assert!((r.lower_offset - (0.5f64.tanh() - chord * 0.5)).abs() < 1e-13);
        let t = 1.0f64.tanh();
        assert!((r.upper_slope - (1.0 - t * t)).abs() < 1e-15);
        assert!((r.upper_offset - (t - r.upper_slope)).abs() < 1e-13);
        // across 0: both lines meet tanh at the far end (within the bisection's tolerance)
        let r = lines(Activation::Tanh, -2.0, 2.0);
        let at = |s: f64, o: f64, z: f64| s * z + o;
        assert!((at(r.upper_slope, r.upper_offset, -2.0) - (-2.0f64).tanh()).abs() < 1e-5);
        assert!((at(r.lower_slope, r.lower_offset, 2.0) - 2.0f64.tanh()).abs() < 1e-5);
    }

    #[test]
    fn degenerate_and_infinite_intervals_get_constant_lines() {
        for act in ACTS {
            let r = lines(act, 0.3, 0.3);
            let (lo, hi) = (r.lower_slope * 0.3 + r.lower_offset, r.upper_slope * 0.3 + r.upper_offset);
            assert!(lo <= exact(act, 0.3) && exact(act, 0.3) <= hi, "{act:?}: {r:?}");
            let r = lines(act, f64::NEG_INFINITY, 1.0);
            assert_eq!((r.lower_slope, r.upper_slope), (0.0, 0.0));
        }
    }
}
