//! The error model of float32 execution (docs/method.md §9.4): every float32 evaluation of a layer is
//! the exact evaluation of a nearby layer, so the bound methods cover it by carrying weight and
//! bias error radii, with no change to their arithmetic.
//!
//! Model of a float32 layer s = W a + b, m inputs, as a runtime computes it: the f32 weights
//! ŵ = fl32(w), b̂ = fl32(b); the f32 input â (an f64 value rounded to f32, or the previous
//! float32 layer's f32 output); ŝ = fl(Σ ŵ_j â_j + b̂) in any summation order (any binary
//! tree: loops, reversed or pairwise sums, blocked or vectorised accumulators, with or without
//! fused multiply-add, accumulation in higher precision), plus one more rounding (a Gemm's
//! alpha or beta scaling). With u = 2⁻²⁴ each operation is exact times (1 + δ), |δ| ≤ u, plus an
//! absolute error below 2⁻¹²⁶ when its result is subnormal (gradual underflow: ≤ 2⁻¹⁵⁰;
//! flush-to-zero: < 2⁻¹²⁶); a subnormal input read as zero (denormals-are-zero) moves it by
//! less than 2⁻¹²⁶. Each term passes through at most m + 2 roundings (Higham, Lemma 3.1 and
//! §3.1: any order, FMA included), so
//!
//!   ŝ = Σ_j w_j (1 + d_j)(1 + θ_j)(1 + r_j) a_j + (absolute terms),  |θ_j| ≤ γ_{m+2},
//!
//! where a is the exact (modelled) input, |r_j| ≤ ρ_in the relative error of the input
//! (u for an f64 → f32 rounding, the activation allowance for a float32 activation), |d_j| ≤ u
//! the rounding of the weight (0 when w is a normal float32 number, as ONNX float32 weights
//! are). That is ŝ = W' a + b' with
//!
//!   |W' − w| ≤ ((1 + u)(1 + γ_{m+2})(1 + ρ_in) − 1)|w| + 2⁻¹²⁶ (1 + γ)(1 + ρ_in)
//!   |b' − b| ≤ ((1 + u)(1 + γ) − 1)|b| + (1 + γ)(2⁻¹²⁶ + Σ_j |ŵ_j| α_in + 2(m + 1) 2⁻¹²⁶),
//!
//! α_in the absolute error of the input (with the 2⁻¹²⁶ of denormals-are-zero). The network's
//! bounds then contain ŝ for every such W', b', pointwise.
//!
//! Activations in float32: the identity is exact, relu too but for a subnormal argument read as
//! zero (below 2⁻¹²⁶); a leaky relu rounds its slope and
//! the product (relative 2u + u²); a clip rounds its bounds (relative u; a bound beyond the
//! float32 range is infinite in float32). tanh and the sigmoid are allowed
//! [`ACTIVATION_REL`]·|φ(s)| + [`ACTIVATION_ABS`] of the exact φ(s) at the computed s. That
//! allowance covers, with a margin of at least 1.5, onnxruntime's (MLAS) rational
//! approximations, measured on a dense grid (tanh: at most 3.3·10⁻⁷ absolute, and values up
//! to 1 + 2⁻²²; sigmoid: 1.7·10⁻⁷ absolute near 16, 10⁻⁷ where it is tiny, up to 1 + 2⁻²³), and
//! a fortiori correctly rounded or few-ulp libraries (glibc, musl and `libm` tanhf/expf, SLEEF
//! as PyTorch vectorises them, 1/(1 + expf(−x)) with its three roundings).
//!
//! Overflow: the model holds while no operation overflows. A float32 evaluation with every
//! partial sum below 2¹²⁷ in magnitude cannot overflow; a priori magnitudes of every layer as a
//! function of the largest input magnitude S (through the row sums of |W| and the activations'
//! ranges) give the largest S for which that holds. Beyond it (or when a weight, bias or input
//! rounds to ±∞ in float32) the bounds are unbounded (−∞, +∞): an overflowing evaluation is
//! ±∞ or NaN, which no finite interval contains.

use crate::interval::widen_up;
use crate::network::{Activation, Precision};
use alloc::{vec, vec::Vec};

/// Unit roundoff of float32: 2⁻²⁴.
pub const UNIT: f64 = 1.0 / 16_777_216.0;
/// Absolute error of one float32 operation or conversion near zero (flush-to-zero): 2⁻¹²⁶.
pub const TINY: f64 = 1.0 / 85_070_591_730_234_615_865_843_651_857_942_052_864.0;
/// Relative allowance of a float32 tanh or sigmoid: 16 u = 2⁻²⁰.
pub const ACTIVATION_REL: f64 = 16.0 * UNIT;
/// Absolute allowance of a float32 tanh or sigmoid: 2⁻²¹ (about 4.8·10⁻⁷).
pub const ACTIVATION_ABS: f64 = 1.0 / 2_097_152.0;
/// No partial sum of a float32 layer may reach this magnitude (2¹²⁷, half the overflow
/// threshold, so the rounding of any sum below it stays finite).
const LIMIT: f64 = 1.701_411_834_604_692_3e38;

/// γ_n = n u / (1 − n u) rounded up; +∞ when n u ≥ 1/2.
fn gamma(n: usize) -> f64 {
    let nu = n as f64 * UNIT;
    if nu >= 0.5 {
        f64::INFINITY
    } else {
        widen_up(nu / (1.0 - nu), 0.0) * (1.0 + 1e-12)
    }
}

/// x rounded to float32 is ±∞ (|x| at least 2¹²⁸ − 2¹⁰³).
fn overflows_f32(x: f64) -> bool {
    (x as f32).is_infinite()
}

/// One layer as the error model sees it: (W row-major, b, input count, activation, precision).
pub(crate) type LayerView<'a> = (&'a [f64], &'a [f64], usize, Activation, Precision);

/// The error of a value as a layer reads it: |read − exact| ≤ rel·|exact| + abs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ReadError {
    pub rel: f64,
    pub abs: f64,
}

impl ReadError {
    /// No error: an exact value read by an exact layer.
    pub const EXACT: ReadError = ReadError { rel: 0.0, abs: 0.0 };
}

/// The allowance of φ evaluated in float32 on a float32 argument:
/// |φ̂(s) − φ(s)| ≤ rel·|φ(s)| + abs (φ with a clip bound beyond the float32 range taken as
/// infinite), denormals-are-zero included.
pub fn activation_allowance(act: Activation) -> (f64, f64) {
    match act {
        Activation::Linear => (0.0, 0.0),
        Activation::Relu => (0.0, TINY),
        Activation::LeakyRelu { slope } => (widen_up(2.0 * UNIT + UNIT * UNIT + TINY / slope, 0.0), 2.0 * TINY),
        Activation::Clip { .. } => (UNIT, 2.0 * TINY),
        Activation::Tanh | Activation::Sigmoid => (ACTIVATION_REL, ACTIVATION_ABS),
    }
}

/// The activation as float32 evaluates it, up to [`activation_allowance`]: a clip bound beyond
/// the float32 range is infinite.
pub(crate) fn float32_activation(act: Activation) -> Activation {
    match act {
        Activation::Clip { lower, upper } => Activation::Clip {
            lower: if lower < -(f32::MAX as f64) { f64::NEG_INFINITY } else { lower },
            upper: if upper > f32::MAX as f64 { f64::INFINITY } else { upper },
        },
        other => other,
    }
}

/// A layer's weights and bias with the error radii that make every evaluation of it in
/// `precision`, on an input read with error `read`, an exact evaluation within the radii.
/// Returns (W, E, b, b_err); E and b_err are empty when everything is exact.
pub(crate) fn perturbed(
    w: &[f64],
    b: &[f64],
    cols: usize,
    precision: Precision,
    read: ReadError,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let rows = b.len();
    if precision == Precision::F64 && read == ReadError::EXACT {
        return (w.to_vec(), Vec::new(), b.to_vec(), Vec::new());
    }
    let (u, g, tiny) = match precision {
        Precision::F32 => (UNIT, gamma(cols + 2), TINY),
        Precision::F64 => (0.0, 0.0, 0.0),
    };
    let grow = |v: f64| widen_up(v, 0.0) * (1.0 + 1e-12);
    // a value that is a normal float32 number converts exactly (no d_j, no underflow)
    let exact = |v: f64| precision == Precision::F32 && (v as f32) as f64 == v && (v == 0.0 || v.abs() >= TINY);
    let (rel_w, rel_w_exact) =
        (grow((1.0 + u) * (1.0 + g) * (1.0 + read.rel) - 1.0), grow((1.0 + g) * (1.0 + read.rel) - 1.0));
    let abs_w = grow(tiny * (1.0 + g) * (1.0 + read.rel));
    let (rel_b, rel_b_exact) = (grow((1.0 + u) * (1.0 + g) - 1.0), g);
    let mut err = vec![0.0; rows * cols];
    let mut b_err = vec![0.0; rows];
    for i in 0..rows {
        let mut from_reads = 0.0;
        for j in 0..cols {
            let wij = w[i * cols + j];
            let rel = if exact(wij) { rel_w_exact } else { rel_w };
            err[i * cols + j] = grow(rel * wij.abs() + abs_w);
            from_reads += grow(wij.abs() * (1.0 + u) + tiny) * read.abs;
        }
        let underflow = tiny * (2.0 * cols as f64 + 3.0);
        let rel = if exact(b[i]) { rel_b_exact } else { rel_b };
        b_err[i] = grow(rel * b[i].abs() + (1.0 + g) * grow(from_reads + underflow));
    }
    (w.to_vec(), err, b.to_vec(), b_err)
}

/// A priori magnitudes of a network's layers as affine functions of the largest input
/// magnitude S, and the largest S for which no float32 layer can overflow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OverflowGuard {
    /// Inputs with a larger magnitude than this (or NaN) may overflow; −∞ when any input does.
    pub input_limit: f64,
}

impl OverflowGuard {
    /// The guard of the layers (w, b, cols, activation, precision), input first, each read
    /// with the errors `reads`. `input_limit` is +∞ when no layer runs in float32.
    pub fn new(layers: &[LayerView<'_>], reads: &[ReadError]) -> OverflowGuard {
        // magnitude of the current value ≤ slope·S + offset
        let (mut slope, mut offset) = (1.0f64, 0.0f64);
        let mut limit = f64::INFINITY;
        // a constraint slope·S + offset ≤ LIMIT
        let mut require = |slope: f64, offset: f64| {
            let bound = if offset.is_nan() || offset >= LIMIT || slope.is_nan() {
                f64::NEG_INFINITY
            } else if slope == 0.0 {
                f64::INFINITY
            } else {
                (LIMIT - offset) / slope * (1.0 - 1e-9)
            };
            limit = limit.min(bound);
        };
        for (&(w, b, cols, act, precision), read) in layers.iter().zip(reads) {
            let f32 = precision == Precision::F32;
            let grow = |v: f64| widen_up(v, 0.0) * (1.0 + 1e-9);
            // what the layer reads
            let (rs, ro) = (grow(slope * (1.0 + read.rel)), grow(offset * (1.0 + read.rel) + read.abs));
            if f32 {
                require(rs, ro);
                if w.iter().chain(b).any(|v| overflows_f32(*v))
                    || matches!(act, Activation::LeakyRelu { slope } if overflows_f32(slope))
                {
                    require(f64::NAN, 0.0);
                }
            }
            let (mut row_sum, mut bias) = (0.0f64, 0.0f64);
            for (i, bi) in b.iter().enumerate() {
                let s: f64 = w[i * cols..(i + 1) * cols].iter().map(|v| v.abs()).sum();
                row_sum = row_sum.max(grow(s));
                bias = bias.max(bi.abs());
            }
            let factor = if f32 { grow((1.0 + UNIT) * (1.0 + gamma(cols + 2))) } else { 1.0 };
            // the pre-activation, partial sums included
            let (ps, po) = (grow(row_sum * rs * factor), grow((row_sum * ro + bias) * factor + TINY * cols as f64));
            if f32 {
                require(ps, po);
            }
            let (lo, hi) = act.range();
            (slope, offset) = if lo.is_finite() && hi.is_finite() {
                (0.0, lo.abs().max(hi.abs()))
            } else {
                (grow(ps * act.max_slope()), grow(po * act.max_slope()))
            };
            if f32 {
                let (rel, abs) = activation_allowance(act);
                (slope, offset) = (grow(slope * (1.0 + rel)), grow(offset * (1.0 + rel) + abs));
                require(slope, offset);
            }
        }
        OverflowGuard { input_limit: limit }
    }

    /// Whether inputs of magnitude `size` are within the limit.
    #[inline]
    pub fn admits(&self, size: f64) -> bool {
        size <= self.input_limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_what_they_say() {
        assert_eq!(UNIT, 2f64.powi(-24));
        assert_eq!(TINY, 2f64.powi(-126));
        assert_eq!(ACTIVATION_ABS, 2f64.powi(-21));
        assert_eq!(LIMIT, 2f64.powi(127));
        assert!(gamma(10) >= 10.0 * UNIT / (1.0 - 10.0 * UNIT));
        assert!(gamma(1 << 23).is_infinite());
    }

    #[test]
    fn the_guard_limits_inputs_by_the_layer_sizes() {
        let w = [2.0, 3.0];
        let b = [1.0];
        let layers = [(&w[..], &b[..], 2, Activation::Relu, Precision::F32)];
        let reads = [ReadError { rel: UNIT, abs: TINY }];
        let guard = OverflowGuard::new(&layers, &reads);
        assert!(guard.admits(1e30) && !guard.admits(1e38) && !guard.admits(f64::NAN));
        let exact = [(&w[..], &b[..], 2, Activation::Relu, Precision::F64)];
        assert!(OverflowGuard::new(&exact, &[ReadError::EXACT]).admits(f64::INFINITY));
        let huge = [1e39, 0.0];
        let layers = [(&huge[..], &b[..], 2, Activation::Relu, Precision::F32)];
        assert!(!OverflowGuard::new(&layers, &reads).admits(0.0), "a weight beyond f32 is never bounded");
        let layers = [(&w[..], &b[..], 2, Activation::Tanh, Precision::F32)];
        let guard = OverflowGuard::new(&layers, &reads);
        assert!(guard.admits(1e37) && !guard.admits(1e38));
    }

    #[test]
    fn perturbed_weights_cover_the_rounding() {
        let (w, e, b, be) = perturbed(&[0.1, -3.0], &[0.5], 2, Precision::F32, ReadError { rel: UNIT, abs: TINY });
        assert_eq!((w, b), (vec![0.1, -3.0], vec![0.5]));
        // 0.1 is not a float32 number (rounded: 6 u), −3 and 0.5 are (5 u, 4 u)
        assert!(e[0] >= 0.1 * 6.0 * UNIT && e[1] >= 3.0 * 5.0 * UNIT);
        assert!(be[0] >= 0.5 * 4.0 * UNIT);
        let (_, e, _, be) = perturbed(&[0.1], &[0.5], 1, Precision::F64, ReadError::EXACT);
        assert!(e.is_empty() && be.is_empty());
    }
}
