//! Dense feed-forward networks: z_k = φ_k(W_k z_{k−1} + b_k).
//!
//! Every hidden activation is monotone non-decreasing, which is what makes interval bound
//! propagation ([`crate::bounds`]) sound.
//!
//! tanh and the sigmoid are evaluated through `libm` (one pure-Rust implementation on every
//! target, so the error allowances below hold everywhere, not only where the platform's libm
//! happens to be accurate); the allowances are tested against a correctly rounded
//! high-precision reference. Bounds of an interval with infinite ends are exact limits
//! (φ(±∞)), never NaN.

use crate::check::{check_finite, InputError, Result};
use crate::interval::vectorised;
use alloc::{format, vec, vec::Vec};
use serde::{Deserialize, Serialize};

/// A monotone non-decreasing activation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Activation {
    /// φ(x) = x.
    Linear,
    /// φ(x) = max(x, 0).
    Relu,
    /// φ(x) = tanh x.
    Tanh,
    /// φ(x) = 1 / (1 + e^{−x}).
    Sigmoid,
    /// φ(x) = x for x ≥ 0, `slope`·x otherwise; `slope` > 0 keeps it monotone.
    LeakyRelu {
        /// The slope for x < 0 (> 0).
        slope: f64,
    },
    /// φ(x) = min(max(x, lower), upper); hard-tanh is [−1, 1]; a bound may be infinite.
    Clip {
        /// Lower limit (may be −∞).
        lower: f64,
        /// Upper limit (may be +∞).
        upper: f64,
    },
}

impl Activation {
    /// Parses an activation name as used by the JSON and system files.
    pub fn from_name(name: &str, at: &str) -> Result<Self> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "linear" | "identity" | "purelin" | "none" => Activation::Linear,
            "relu" | "poslin" => Activation::Relu,
            "tanh" | "tansig" => Activation::Tanh,
            "sigmoid" | "logsig" => Activation::Sigmoid,
            "hardtanh" | "hard_tanh" | "satlins" => Activation::Clip { lower: -1.0, upper: 1.0 },
            other => {
                return Err(InputError::invalid(
                    at,
                    format!(
                        "unknown activation '{other}' (known: linear, relu, tanh, sigmoid, hardtanh, \
                         leaky_relu with a slope, clip with bounds)"
                    ),
                ))
            }
        })
    }

    /// Checks the parameters: a positive finite leaky slope, finite clip bounds with lower ≤ upper.
    pub fn validate(&self, at: &str) -> Result<()> {
        match *self {
            Activation::LeakyRelu { slope } if !(slope.is_finite() && slope > 0.0) => {
                Err(InputError::invalid(at, format!("leaky_relu slope must be finite and > 0, got {slope}")))
            }
            Activation::Clip { lower, upper }
                if lower.is_nan()
                    || upper.is_nan()
                    || lower > upper
                    || lower == f64::INFINITY
                    || upper == f64::NEG_INFINITY =>
            {
                Err(InputError::invalid(at, format!("clip needs lower ≤ upper, got [{lower}, {upper}]")))
            }
            _ => Ok(()),
        }
    }

    /// φ(x) in plain floating point.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Activation::Linear => x,
            Activation::Relu => x.max(0.0),
            Activation::Tanh => libm::tanh(x),
            Activation::Sigmoid => sigmoid(x),
            Activation::LeakyRelu { slope } => {
                if x >= 0.0 {
                    x
                } else {
                    slope * x
                }
            }
            Activation::Clip { lower, upper } => x.clamp(lower, upper),
        }
    }

    /// φ(x) in float32 arithmetic: `libm`'s tanhf, 1 / (1 + expf(−x)), the clip bounds and
    /// the leaky slope rounded to f32 (a plain float32 implementation, for simulation).
    #[inline]
    pub fn eval_f32(&self, x: f32) -> f32 {
        match *self {
            Activation::Linear => x,
            Activation::Relu => x.max(0.0),
            Activation::Tanh => libm::tanhf(x),
            Activation::Sigmoid => 1.0 / (1.0 + libm::expf(-x)),
            Activation::LeakyRelu { slope } => {
                if x >= 0.0 {
                    x
                } else {
                    slope as f32 * x
                }
            }
            Activation::Clip { lower, upper } => x.max(lower as f32).min(upper as f32),
        }
    }

    /// A number ≤ φ(x) for the exact φ: the computed tanh is within 1e-14 of the exact value,
    /// the computed sigmoid within 16 ε·φ + 1e-300.
    #[inline]
    pub fn eval_down(&self, x: f64) -> f64 {
        match *self {
            Activation::Tanh => tanh_down(x),
            Activation::Sigmoid => (self.eval(x) * (1.0 - MATH_REL) - MATH_ABS).max(0.0),
            Activation::LeakyRelu { slope } if x < 0.0 => (slope * x).next_down(),
            _ => self.eval(x),
        }
    }

    /// A number ≥ φ(x) for the exact φ.
    #[inline]
    pub fn eval_up(&self, x: f64) -> f64 {
        match *self {
            Activation::Tanh => tanh_up(x),
            Activation::Sigmoid => (self.eval(x) * (1.0 + MATH_REL) + MATH_ABS).min(1.0),
            Activation::LeakyRelu { slope } if x < 0.0 => (slope * x).next_up(),
            _ => self.eval(x),
        }
    }

    /// A sound enclosure [a, b] of φ([lo, hi]) for the exact φ.
    ///
    /// For a narrow interval (a measured input gives width ~1e-15) tanh and sigmoid are
    /// evaluated once, at the midpoint, and widened by their Lipschitz constant times the
    /// width: sound because φ is monotone and σ-Lipschitz, and as tight as two evaluations.
    /// Needs lo ≤ hi, no NaN, lo < +∞ and hi > −∞ (an interval with an infinite side is never
    /// narrow); then the result is NaN-free.
    #[inline]
    pub fn bounds(&self, lo: f64, hi: f64) -> (f64, f64) {
        let narrow = lo > f64::NEG_INFINITY && hi - lo <= 1e-9 * (1.0 + lo.abs());
        match *self {
            Activation::Tanh if narrow => {
                let t = fast_tanh(lo + 0.5 * (hi - lo));
                let d = (hi - lo) * (1.0 + 1e-12) + TANH_ABS;
                ((t - d).max(-1.0), (t + d).min(1.0))
            }
            Activation::Sigmoid if narrow => {
                let s = self.eval(lo + 0.5 * (hi - lo));
                let d = 0.25 * (hi - lo) * (1.0 + 1e-12) + MATH_REL * s + MATH_ABS;
                ((s - d).max(0.0), (s + d).min(1.0))
            }
            _ => (self.eval_down(lo), self.eval_up(hi)),
        }
    }

    vectorised! {
        /// [`Activation::bounds`] over slices, with the choice of φ made once for all entries.
        pub fn bounds_slice(self: &Activation, lo: &[f64], hi: &[f64], out_lo: &mut [f64], out_hi: &mut [f64]) => bounds_slice_kernel;
    }

    /// [`Activation::bounds_slice`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn bounds_slice_kernel(&self, lo: &[f64], hi: &[f64], out_lo: &mut [f64], out_hi: &mut [f64]) {
        let n = lo.len().min(hi.len()).min(out_lo.len()).min(out_hi.len());
        match *self {
            Activation::Linear => {
                out_lo[..n].copy_from_slice(&lo[..n]);
                out_hi[..n].copy_from_slice(&hi[..n]);
            }
            Activation::Tanh => {
                // both ends, branch-free, so the loop vectorises: never wider than `bounds`,
                // whose narrow-interval shortcut only saves an evaluation
                for i in 0..n {
                    out_lo[i] = tanh_down(lo[i]);
                    out_hi[i] = tanh_up(hi[i]);
                }
            }
            act => {
                for i in 0..n {
                    (out_lo[i], out_hi[i]) = act.bounds(lo[i], hi[i]);
                }
            }
        }
    }

    vectorised! {
        /// φ over a slice of points `x`, each within `e` of an exact value z: writes the computed
        /// φ(x_i) to `out` and returns a bound on |φ(z_i) − out_i| for the exact φ (the Lipschitz
        /// constant times e, plus the evaluation error of φ).
        pub fn point_slice(self: &Activation, x: &[f64], e: f64, out: &mut [f64]) -> f64 => point_slice_kernel;
    }

    /// [`Activation::point_slice`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn point_slice_kernel(&self, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        let n = x.len().min(out.len());
        let (x, out) = (&x[..n], &mut out[..n]);
        let bound = match *self {
            Activation::Tanh => {
                for i in 0..n {
                    out[i] = fast_tanh(x[i]);
                }
                e + TANH_ABS
            }
            Activation::Sigmoid => {
                for i in 0..n {
                    out[i] = self.eval(x[i]);
                }
                0.25 * e + MATH_REL + MATH_ABS
            }
            Activation::LeakyRelu { slope } => {
                let mut size = 0.0f64;
                for i in 0..n {
                    out[i] = self.eval(x[i]);
                    size = size.max(x[i].abs());
                }
                slope.max(1.0) * e + f64::EPSILON * (slope * size)
            }
            // exact operations, 1-Lipschitz
            _ => {
                for i in 0..n {
                    out[i] = self.eval(x[i]);
                }
                e
            }
        };
        bound * (1.0 + 4.0 * f64::EPSILON) + MATH_ABS
    }

    /// The range of φ: every output lies in it.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            Activation::Relu => (0.0, f64::INFINITY),
            Activation::Tanh => (-1.0, 1.0),
            Activation::Sigmoid => (0.0, 1.0),
            Activation::Clip { lower, upper } => (lower, upper),
            Activation::Linear | Activation::LeakyRelu { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    /// The largest slope of φ: its Lipschitz constant, used for the interval gain Γ.
    pub fn max_slope(&self) -> f64 {
        match *self {
            Activation::Sigmoid => 0.25,
            Activation::LeakyRelu { slope } => slope.max(1.0),
            _ => 1.0,
        }
    }

    /// The short name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Activation::Linear => "linear",
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
            Activation::Sigmoid => "sigmoid",
            Activation::LeakyRelu { .. } => "leaky_relu",
            Activation::Clip { .. } => "clip",
        }
    }
}

/// 1 / (1 + e^{−x}) with `libm::exp`; 0 at −∞ and 1 at +∞.
#[inline]
fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + libm::exp(-x))
}

/// tanh x = sign(x) (1 − 2 / (e^{2|x|} + 1)), with e^{2|x|} from `exp_small`: branch-free
/// arithmetic, so a loop over a layer vectorises.
///
/// Error analysis: with e = e^{2|x|}(1 + δ), |δ| ≤ 3.9e-15 (`exp_small`), the exact
/// 1 − 2/(e + 1) moves by at most |δ|/2 (its derivative in e is 2/(e + 1)², times e δ); the
/// rounding of e + 1, of 2/d (d ≥ 2, so q ≤ 1) and of 1 − q add at most 3 units of roundoff of 1:
/// |fast_tanh(x) − tanh x| < 3.3e-15. For |x| > 20 the result is ±1, within 1e-17 of tanh x.
/// NaN stays NaN.
#[inline(always)]
pub fn fast_tanh(x: f64) -> f64 {
    let a = x.abs();
    let r = 1.0 - 2.0 / (exp_small(2.0 * a) + 1.0);
    let r = if a > 20.0 { 1.0 } else { r };
    r.copysign(x)
}

/// e^t for 0 ≤ t ≤ 40 with relative error below 3.9e-15 (outside that range the value is
/// meaningless but finite or NaN, never a trap; callers select it away).
///
/// t = k ln 2 + r with k = round(t / ln 2) (the 1.5·2⁵² shift, whose low mantissa bits then
/// hold k) and r = (t − k·LN2_HI) − k·LN2_LO: k·LN2_HI is exact (LN2_HI has 32 significant
/// bits, |k| ≤ 58) and so is t − k·LN2_HI (Sterbenz: both lie within a factor 2 for k ≥ 1);
/// the second step rounds twice (k·LN2_LO, below 2⁻²⁶ in size, and the subtraction), |δr| ≤
/// 2⁻⁵³|r| + 2⁻⁷⁹, and LN2_HI + LN2_LO is ln 2 to 2⁻⁸⁵, times k ≤ 58: e^r moves by less than
/// 4e-17 relative. |r| ≤ ln 2 / 2 + 2⁻⁴⁰. e^r is its Taylor polynomial of degree 13
/// (remainder ≤ |r|¹⁴/14! · e^|r| < 6e-18 relative) in Estrin's form: pairs c₂ᵢ + c₂ᵢ₊₁ r,
/// combined with r², r⁴ and r⁸, so the longest chain of dependent operations is 7 deep instead
/// of Horner's 26 (the loop over a layer then overlaps its iterations). Each term c_i r^i passes through at most 17 roundings (its coefficient's, 2 of
/// the pair, 4 for r⁴ and its product, 8 for r⁸ and its product, 2 of the sums), so the
/// computed sum is within γ₁₇ Σ c_i |r|^i ≤ 1.9e-15 · e^|r| of the polynomial, that is
/// 1.9e-15 · e^{2|r|} ≤ 3.8e-15 relative to e^r (e^{2|r|} ≤ 2). The scaling by 2^k is exact (no
/// overflow or underflow for t in range). The bound is checked against a 256-bit reference
/// in the tests, and so is fast_tanh's.
#[inline(always)]
fn exp_small(t: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²: adding it rounds to an integer
    const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
    let shifted = t * core::f64::consts::LOG2_E + SHIFT;
    let k = shifted - SHIFT;
    let r = (t - k * LN2_HI) - k * LN2_LO;
    // c_i = 1/i!, i = 0 … 13
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q = |i: usize| C[i] + C[i + 1] * r;
    let low = (q(0) + q(2) * r2) + (q(4) + q(6) * r2) * r4;
    let high = (q(8) + q(10) * r2) + q(12) * r4;
    let p = low + high * r8;
    // 2^k: k sits in the low bits of `shifted`'s mantissa (two's complement around 1.5·2⁵²)
    let k_bits = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    let scale = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    p * scale
}

/// A number ≤ tanh x for the exact tanh: [`fast_tanh`] less its allowance.
#[inline(always)]
fn tanh_down(x: f64) -> f64 {
    (fast_tanh(x) - TANH_ABS).max(-1.0)
}

/// A number ≥ tanh x for the exact tanh.
#[inline(always)]
fn tanh_up(x: f64) -> f64 {
    (fast_tanh(x) + TANH_ABS).min(1.0)
}

/// Absolute error allowance of [`fast_tanh`]: three times its error bound 3.3e-15.
const TANH_ABS: f64 = 1e-14;

/// Relative error allowed for the sigmoid formula (16 ulps, generous).
const MATH_REL: f64 = 16.0 * f64::EPSILON;
/// Absolute error allowance near zero and for subnormals.
const MATH_ABS: f64 = 1e-300;

/// One dense layer: z = φ(W z_in + b), W row-major (outputs × inputs).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// W, row-major (outputs × inputs).
    pub weights: Vec<f64>,
    /// b (outputs).
    pub bias: Vec<f64>,
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// φ, applied elementwise to W z + b.
    pub activation: Activation,
}

impl Layer {
    /// Builds and validates a layer from row-major weights.
    pub fn new(weights: Vec<f64>, bias: Vec<f64>, inputs: usize, activation: Activation, at: &str) -> Result<Self> {
        let outputs = bias.len();
        if outputs == 0 || inputs == 0 {
            return Err(InputError::invalid(at, "a layer needs at least one input and one output"));
        }
        if weights.len() != outputs * inputs {
            return Err(InputError::invalid(
                format!("{at}.weights"),
                format!("has {} entries, expected {outputs}×{inputs}", weights.len()),
            ));
        }
        check_finite(&format!("{at}.weights"), &weights)?;
        check_finite(&format!("{at}.bias"), &bias)?;
        activation.validate(&format!("{at}.activation"))?;
        Ok(Layer { weights, bias, inputs, outputs, activation })
    }
}

/// How a runtime evaluates a layer: what the bounds of [`crate::bounds`] contain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// The real-valued layer with the file's weights (as read, converted to f64 exactly):
    /// bounds contain its exact value. A float64 evaluation differs from it by its own
    /// rounding (about 10⁻¹⁶ relative), which is not included.
    #[default]
    F64,
    /// The layer as a float32 runtime computes it: weights and inputs rounded to float32, one
    /// dot product plus bias per output in any summation order, with or without fused
    /// multiply-add, gradual underflow or flush-to-zero, tanh and sigmoid within the allowance
    /// of [`crate::bounds::float32`]. Bounds contain every such evaluation (and the exact one).
    F32,
}

impl Precision {
    /// Parses a precision name (`f64`, `f32`; also `float64`, `float32`, `double`, `single`).
    pub fn from_name(name: &str, at: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "f64" | "float64" | "double" => Ok(Precision::F64),
            "f32" | "float32" | "single" | "float" => Ok(Precision::F32),
            other => Err(InputError::invalid(at, format!("unknown precision '{other}' (known: f64, f32)"))),
        }
    }

    /// The name [`Precision::from_name`] reads.
    pub fn name(&self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

/// A feed-forward network: a chain of dense layers with matching sizes, each with the
/// [`Precision`] it is executed in (f64, the real-valued network, unless set).
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    layers: Vec<Layer>,
    /// One per layer.
    precision: Vec<Precision>,
}

impl Network {
    /// Validates that consecutive layers fit together.
    pub fn new(layers: Vec<Layer>) -> Result<Self> {
        if layers.is_empty() {
            return Err(InputError::invalid("network", "has no layers"));
        }
        for k in 1..layers.len() {
            if layers[k].inputs != layers[k - 1].outputs {
                return Err(InputError::invalid(
                    format!("network.layers[{k}]"),
                    format!(
                        "takes {} inputs but layer {} gives {} outputs",
                        layers[k].inputs,
                        k - 1,
                        layers[k - 1].outputs
                    ),
                ));
            }
        }
        let precision = vec![Precision::F64; layers.len()];
        Ok(Network { layers, precision })
    }

    /// The same network with every layer executed in `precision`.
    pub fn with_precision(&self, precision: Precision) -> Network {
        Network { layers: self.layers.clone(), precision: vec![precision; self.layers.len()] }
    }

    /// The precision of each layer, input first.
    pub fn layer_precisions(&self) -> &[Precision] {
        &self.precision
    }

    /// [`Precision::F32`] when any layer runs in float32, else [`Precision::F64`].
    pub fn precision(&self) -> Precision {
        if self.precision.contains(&Precision::F32) {
            Precision::F32
        } else {
            Precision::F64
        }
    }

    /// The layers `from..` as a network, each with its precision.
    pub fn suffix(&self, from: usize) -> Result<Network> {
        let mut net = Network::new(self.layers.get(from..).unwrap_or(&[]).to_vec())?;
        net.precision = self.precision[from..].to_vec();
        Ok(net)
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Input width of the first layer.
    pub fn inputs(&self) -> usize {
        self.layers[0].inputs
    }

    /// Output width of the last layer.
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// The largest layer width (for buffer sizing).
    pub fn max_width(&self) -> usize {
        self.layers.iter().map(|l| l.outputs.max(l.inputs)).max().unwrap_or(0)
    }

    /// f(z) in plain floating point (the simulated truth, not a bound): float64 layers in
    /// f64, float32 layers as a plain float32 loop (inputs and weights rounded to f32, sums in
    /// order, `libm`'s tanhf and expf).
    pub fn eval(&self, z: &[f64]) -> Vec<f64> {
        let mut cur = z.to_vec();
        for (layer, precision) in self.layers.iter().zip(&self.precision) {
            let mut next = vec![0.0; layer.outputs];
            for (i, out) in next.iter_mut().enumerate() {
                let row = &layer.weights[i * layer.inputs..(i + 1) * layer.inputs];
                *out = match precision {
                    Precision::F64 => {
                        let s: f64 = row.iter().zip(&cur).map(|(w, x)| w * x).sum::<f64>() + layer.bias[i];
                        layer.activation.eval(s)
                    }
                    Precision::F32 => {
                        let s = row.iter().zip(&cur).fold(0.0f32, |acc, (w, x)| acc + *w as f32 * *x as f32)
                            + layer.bias[i] as f32;
                        layer.activation.eval_f32(s) as f64
                    }
                };
            }
            cur = next;
        }
        cur
    }

    /// The network with an exact linear layer `m` (rows × inputs(), row-major) put in front.
    pub fn with_input_map(&self, m: &[f64], rows_in: usize, offset: &[f64]) -> Result<Network> {
        let first = Layer::new(m.to_vec(), offset.to_vec(), rows_in, Activation::Linear, "input_map")?;
        let mut layers = vec![first];
        layers.extend(self.layers.iter().cloned());
        let mut net = Network::new(layers)?;
        net.precision[1..].copy_from_slice(&self.precision);
        Ok(net)
    }

    /// The network followed by an exact linear layer `b` (rows × outputs()), no bias.
    pub fn with_output_matrix(&self, b: &[f64], rows: usize) -> Result<Network> {
        let last = Layer::new(b.to_vec(), vec![0.0; rows], self.outputs(), Activation::Linear, "output_matrix")?;
        let mut layers = self.layers.clone();
        layers.push(last);
        let mut net = Network::new(layers)?;
        net.precision[..self.layers.len()].copy_from_slice(&self.precision);
        Ok(net)
    }

    /// The same network with the last layer's activation replaced by a clip to [lower, upper].
    ///
    /// Applied on top of a linear last layer this is actuator saturation. The clip runs in
    /// that layer's precision (a float32 clip of the float32 output contains the exact clip
    /// of it); after a nonlinear last layer it is a new exact (f64) layer.
    pub fn with_output_clip(&self, lower: f64, upper: f64) -> Result<Network> {
        let mut layers = self.layers.clone();
        let last = layers.len() - 1;
        let clip = Activation::Clip { lower, upper };
        clip.validate("clip")?;
        match layers[last].activation {
            Activation::Linear => layers[last].activation = clip,
            _ => {
                let n = layers[last].outputs;
                let mut eye = vec![0.0; n * n];
                for i in 0..n {
                    eye[i * n + i] = 1.0;
                }
                layers.push(Layer::new(eye, vec![0.0; n], n, clip, "clip")?);
            }
        }
        let mut net = Network::new(layers)?;
        net.precision[..self.layers.len()].copy_from_slice(&self.precision);
        Ok(net)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use dashu_float::FBig;
    use proptest::prelude::*;

    /// Working precision of the reference (bits); each dashu operation is correctly rounded.
    const PRECISION: usize = 256;
    /// Beyond this magnitude the reference uses monotonicity: φ(x) lies between φ(±LIMIT) and
    /// the limit φ(±∞).
    const LIMIT: f64 = 1e4;

    fn big(x: f64) -> FBig {
        FBig::try_from(x).expect("finite").with_precision(PRECISION).value()
    }

    /// A rigorous enclosure [lo, hi] of the exact φ(x) for tanh or the sigmoid: the value at
    /// 256 bits widened by 2⁻²⁴⁰ relative (a few roundings of 2⁻²⁵⁶ each).
    fn reference(act: Activation, x: f64) -> (FBig, FBig) {
        let value = |x: f64| -> FBig {
            match act {
                Activation::Tanh => big(x).tanh(),
                Activation::Sigmoid => big(1.0) / (big(1.0) + big(-x).exp()),
                _ => unreachable!("only tanh and sigmoid have a reference"),
            }
        };
        let (bottom, top) = match act {
            Activation::Tanh => (-1.0, 1.0),
            _ => (0.0, 1.0),
        };
        // (φ lies strictly inside its range, which caps the widening)
        let widen = |v: FBig| {
            let magnitude = if v < big(0.0) { -v.clone() } else { v.clone() };
            let slack = magnitude * big(2f64.powi(-240));
            let (lo, hi) = (v.clone() - slack.clone(), v + slack);
            (if lo < big(bottom) { big(bottom) } else { lo }, if hi > big(top) { big(top) } else { hi })
        };
        if x > LIMIT {
            (widen(value(LIMIT)).0, big(top))
        } else if x < -LIMIT {
            (big(bottom), widen(value(-LIMIT)).1)
        } else {
            widen(value(x))
        }
    }

    /// a ≤ b exactly, for a possibly infinite f64 a and a reference b.
    fn below(a: f64, b: &FBig) -> bool {
        a == f64::NEG_INFINITY || (a.is_finite() && big(a) <= *b)
    }

    fn above(a: f64, b: &FBig) -> bool {
        a == f64::INFINITY || (a.is_finite() && big(a) >= *b)
    }

    /// eval_down ≤ φ(x) ≤ eval_up, the point evaluation within its returned bound, and
    /// fast_tanh within the 3.3e-15 of its error analysis, all against the reference.
    fn check_point(x: f64) {
        for act in [Activation::Tanh, Activation::Sigmoid] {
            let (lo, hi) = reference(act, x);
            assert!(below(act.eval_down(x), &lo), "{act:?}: eval_down({x:e}) = {:e}", act.eval_down(x));
            assert!(above(act.eval_up(x), &hi), "{act:?}: eval_up({x:e}) = {:e}", act.eval_up(x));
            let mut out = [0.0];
            let bound = act.point_slice(&[x], 0.0, &mut out);
            assert!(below(out[0] - bound, &lo) && above(out[0] + bound, &hi), "{act:?}: point({x:e})");
        }
        if x.abs() <= LIMIT {
            let (lo, hi) = reference(Activation::Tanh, x);
            let t = big(fast_tanh(x));
            let e = big(3.3e-15);
            assert!(t.clone() - lo <= e && hi - t <= e, "fast_tanh({x:e}) = {:e}", fast_tanh(x));
        }
    }

    /// exp_small within the 3.9e-15 relative of its error analysis on [0, 40]: a fine grid,
    /// and both sides of every switch of the reduction (t = (k + ½) ln 2).
    #[test]
    fn exp_small_is_within_its_error_bound() {
        let check = |t: f64| {
            let exact = big(t).exp();
            let got = big(exp_small(t));
            let err = if got > exact { got - exact.clone() } else { exact.clone() - got };
            assert!(err <= exact * big(3.9e-15), "exp_small({t:e}) = {:e}", exp_small(t));
        };
        let mut t = 0.0;
        while t <= 40.0 {
            check(t);
            t += 0.000_917;
        }
        for k in 0..58 {
            let edge = (k as f64 + 0.5) * core::f64::consts::LN_2;
            let (mut below, mut above) = (edge, edge);
            for _ in 0..64 {
                check(below);
                check(above);
                (below, above) = (below.next_down(), above.next_up());
            }
        }
        for t in [0.0, f64::from_bits(1), f64::MIN_POSITIVE, 1e-300, 1e-20, 1e-8, 40.0] {
            check(t);
        }
    }

    /// bounds(lo, hi) encloses φ(lo) and φ(hi) (so φ of the interval, φ being monotone).
    fn check_interval(a: f64, b: f64) {
        for act in [Activation::Tanh, Activation::Sigmoid] {
            let (lo, hi) = act.bounds(a, b);
            assert!(below(lo, &reference(act, a).0), "{act:?} on [{a:e}, {b:e}]: lower {lo:e}");
            assert!(above(hi, &reference(act, b).1), "{act:?} on [{a:e}, {b:e}]: upper {hi:e}");
        }
    }

    /// Edge inputs: zeros, subnormals, powers of two, where exp overflows or underflows, the
    /// switch of fast_tanh at 20, and the largest values.
    fn edge_inputs() -> Vec<f64> {
        let mut xs = vec![0.0, -0.0, f64::from_bits(1), f64::MIN_POSITIVE, 20.0, 20.0f64.next_up(), 19.999];
        xs.extend([354.0, 355.0, 709.0, 709.8, 710.0, 744.0, 746.0, 1e4, 1e5, 1e300, f64::MAX]);
        for k in -1074..=10 {
            xs.push(2f64.powi(k));
            xs.push(2f64.powi(k).next_down());
        }
        let negatives: Vec<f64> = xs.iter().map(|x| -x).collect();
        xs.extend(negatives);
        xs
    }

    /// One activation of every kind.
    const EVERY_ACTIVATION: [Activation; 6] = [
        Activation::Tanh,
        Activation::Sigmoid,
        Activation::Relu,
        Activation::LeakyRelu { slope: 0.1 },
        Activation::Clip { lower: -1.0, upper: 2.0 },
        Activation::Linear,
    ];

    /// The dispatched (possibly wide-vector) slice kernels give the same bits as their
    /// baseline compilation, on the edge inputs and in the curved range, for every length
    /// (whole vectors and remainders).
    #[test]
    fn slice_kernels_agree_bit_for_bit_with_their_baseline() {
        let mut xs = edge_inputs();
        xs.extend((-400..400).map(|k| k as f64 * 0.0731));
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        for act in EVERY_ACTIVATION {
            for len in [1, 3, 4, 7, 20, xs.len()] {
                for start in [0, 5, 333].into_iter().filter(|s| s + len <= xs.len()) {
                    let lo = &xs[start..start + len];
                    let hi: Vec<f64> = lo.iter().map(|v| v + v.abs() * 1e-3 + 1e-9).collect();
                    let (mut a_lo, mut a_hi, mut b_lo, mut b_hi) =
                        (vec![0.0; len], vec![0.0; len], vec![0.0; len], vec![0.0; len]);
                    act.bounds_slice(lo, &hi, &mut a_lo, &mut a_hi);
                    act.bounds_slice_kernel(lo, &hi, &mut b_lo, &mut b_hi);
                    assert!(same(&a_lo, &b_lo) && same(&a_hi, &b_hi), "{act:?}: bounds over {len} from {start}");
                    let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
                    let (ea, eb) = (act.point_slice(lo, 1e-12, &mut a), act.point_slice_kernel(lo, 1e-12, &mut b));
                    assert!(same(&a, &b) && ea.to_bits() == eb.to_bits(), "{act:?}: points over {len} from {start}");
                }
            }
        }
    }

    /// A subnormal leaky slope times a huge input: the point bound covers the product's
    /// rounding (half an ulp of the result at least), not just the underflowed ε · slope.
    #[test]
    fn leaky_point_bound_survives_a_subnormal_slope() {
        let act = Activation::LeakyRelu { slope: 1e-310 };
        let mut out = [0.0];
        let bound = act.point_slice(&[-1e300], 0.0, &mut out);
        assert!(out[0] < 0.0 && bound >= 0.5 * f64::EPSILON * out[0].abs(), "{} ± {bound}", out[0]);
    }

    #[test]
    fn activation_allowances_hold_against_a_high_precision_reference() {
        for x in edge_inputs() {
            check_point(x);
        }
        let mut x = -40.0;
        while x < 40.0 {
            for v in [x, x * 1e-3, x * 1e-9] {
                check_point(v);
            }
            x += 0.0137;
        }
        let mut x = -800.0;
        while x < 800.0 {
            check_point(x);
            for width in [0.0, 1e-15, 1e-10, 1e-3, 0.5] {
                check_interval(x, x + width);
            }
            x += 1.37;
        }
        for x in [-1e-300, 0.0, 0.3, -7.5, 25.0] {
            for width in [0.0, 1e-15, 1e-10, 1e-3, 0.5, 30.0] {
                check_interval(x, x + width);
            }
        }
    }

    #[test]
    fn piecewise_linear_activations_are_exact_or_rounded_outward() {
        let acts = [
            Activation::Relu,
            Activation::LeakyRelu { slope: 0.1 },
            Activation::Clip { lower: -1.0, upper: 2.0 },
            Activation::Linear,
        ];
        for a in acts {
            for k in -200..=200 {
                let x = k as f64 * 0.037;
                let exact = match a {
                    Activation::LeakyRelu { slope } if x < 0.0 => big(slope) * big(x),
                    _ => big(a.eval(x)),
                };
                assert!(below(a.eval_down(x), &exact) && above(a.eval_up(x), &exact), "{a:?} at {x}");
            }
        }
    }

    #[test]
    fn infinite_ends_give_the_limits_and_never_nan() {
        let (inf, max) = (f64::INFINITY, f64::MAX);
        for a in EVERY_ACTIVATION {
            let range = a.range();
            for (lo, hi) in [(-inf, inf), (-inf, 0.0), (0.0, inf), (-max, max), (-inf, -max), (max, inf)] {
                let (l, h) = a.bounds(lo, hi);
                assert!(!l.is_nan() && !h.is_nan() && l <= h, "{a:?} on [{lo}, {hi}]: [{l}, {h}]");
                assert!(l >= range.0 - 1e-14 && h <= range.1 + 1e-14, "{a:?}: [{l}, {h}] outside its range");
            }
            let (l, h) = a.bounds(-inf, inf);
            assert!(l <= range.0 && h >= range.1, "{a:?}: the whole line maps onto [{l}, {h}]");
            let mut out = [0.0; 2];
            let bound = a.point_slice(&[inf, -inf], 0.0, &mut out);
            assert!(!bound.is_nan(), "{a:?}: point bound {bound}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        #[test]
        fn allowances_hold_for_any_input(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            if x.is_finite() {
                check_point(x);
            }
        }

        #[test]
        fn allowances_hold_in_the_curved_range(x in -30.0f64..30.0, width in 0.0f64..1e-6) {
            check_point(x);
            check_interval(x, x + width);
        }
    }

    #[test]
    fn invalid_parameters_are_named() {
        let e = Activation::LeakyRelu { slope: -1.0 }.validate("net.layers[0]").unwrap_err();
        assert!(e.to_string().contains("net.layers[0]") && e.to_string().contains("slope"));
        let e = Activation::from_name("softplus", "layers[1].activation").unwrap_err();
        assert!(e.to_string().contains("unknown activation 'softplus'"));
        let e = Layer::new(vec![1.0, f64::NAN], vec![0.0], 2, Activation::Relu, "l").unwrap_err();
        assert!(e.to_string().contains("l.weights[1]"));
        let e = Layer::new(vec![1.0], vec![0.0], 2, Activation::Relu, "l").unwrap_err();
        assert!(e.to_string().contains("expected 1×2"));
    }

    #[test]
    fn mismatched_layers_are_rejected() {
        let a = Layer::new(vec![1.0; 6], vec![0.0; 3], 2, Activation::Relu, "a").unwrap();
        let b = Layer::new(vec![1.0; 2], vec![0.0], 2, Activation::Linear, "b").unwrap();
        let e = Network::new(vec![a, b]).unwrap_err();
        assert!(e.to_string().contains("layers[1]"));
    }
}
