//! Sound output bounds of a network over an input box, and of linear functions of its output.
//!
//! Invariant: for every z with `lower ≤ z ≤ upper`, f(z) lies in the returned box, and c·f(z)
//! in the returned interval of every functional c, where f is the network as its layers'
//! [`Precision`] says it runs: for f64 (the default) the real-valued network with the file's
//! weights (exact arithmetic on the stored weights, not a float64 evaluation), for f32 every
//! float32 evaluation of it ([`float32`]: any summation order, with or without FMA, float32
//! rounding of weights and inputs, tanh/sigmoid within a stated allowance), and the exact
//! one too. A float32 evaluation that may overflow gives (−∞, +∞). The bound method is a parameter; each method is one variant of
//! [`BoundMethod`]: interval propagation (`ibp.rs`) and linear relaxation (`crown.rs`, with one
//! relaxation per activation in [`relaxation`]).

mod crown;
pub mod float32;
pub(crate) mod ibp;
pub mod relaxation;

use crate::check::{check_box, check_finite, InputError, Result};
use crate::interval::{
    dot_allowance, finite_with_error, max_abs, midpoint_radius, product_with_error, widen_up, SoundAffine,
};
use crate::network::{Activation, Network, Precision};
use alloc::{boxed::Box, format, vec, vec::Vec};
use crown::{Crown, Functionals, RowLines};
use float32::{OverflowGuard, ReadError};
use serde::{Deserialize, Serialize};

/// How network bounds are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundMethod {
    /// Interval bound propagation (docs/method.md §2): z̲_k = φ(W⁺z̲ − W⁻z̄ + b), z̄_k likewise.
    #[default]
    Ibp,
    /// Backward linear relaxation (docs/method.md §8.3, CROWN): every layer's bounds and the output's
    /// by back-substitution through linear lines of the activations, intersected with IBP,
    /// so never looser than it.
    Crown,
}

impl BoundMethod {
    /// Parses a method name (`ibp`, `crown`).
    pub fn from_name(name: &str, at: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "ibp" => Ok(BoundMethod::Ibp),
            "crown" => Ok(BoundMethod::Crown),
            other => Err(InputError::invalid(at, format!("unknown bound method '{other}' (known: ibp, crown)"))),
        }
    }

    /// The method's name as [`BoundMethod::from_name`] reads it.
    pub fn name(&self) -> &'static str {
        match self {
            BoundMethod::Ibp => "ibp",
            BoundMethod::Crown => "crown",
        }
    }
}

/// One stage of the compiled network: an affine map then an activation.
#[derive(Debug, Clone)]
struct Stage {
    affine: SoundAffine,
    activation: Activation,
    /// The stage's weights as built (row-major), for [`NetworkBounds::take_final_linear`].
    raw: LinearMap,
}

/// A linear map W z + b (row-major, rows × cols) with error bounds on W and b
/// (empty when exact): a folded linear stage, also the accumulator while folding.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearMap {
    /// Rows (outputs).
    pub rows: usize,
    /// Columns (inputs).
    pub cols: usize,
    /// W, row-major.
    pub w: Vec<f64>,
    /// Elementwise error radius of W (empty: exact).
    pub w_err: Vec<f64>,
    /// b (rows).
    pub b: Vec<f64>,
    /// Error radius of b (empty: exact).
    pub b_err: Vec<f64>,
}

/// A network compiled for repeated, allocation-free bound computation.
///
/// Consecutive linear layers are folded into one (exact in real arithmetic, the rounding of
/// the folded weights carried as an error bound), which gives tighter intervals than bounding
/// each layer separately.
#[derive(Debug, Clone)]
pub struct NetworkBounds {
    stages: Vec<Stage>,
    method: BoundMethod,
    inputs: usize,
    outputs: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    lo2: Vec<f64>,
    hi2: Vec<f64>,
    /// CROWN's workspace (for [`BoundMethod::Crown`]).
    crown: Option<Box<Crown>>,
    /// With a float32 layer: the inputs beyond which an evaluation may overflow.
    guard: Option<OverflowGuard>,
    /// The largest magnitude of the inputs folded in by [`NetworkBounds::fix_inputs`].
    fixed_size: f64,
}

impl LinearMap {
    /// self ← (W2, b2) ∘ self, W2 and b2 within `w2_err`, `b2_err` of the exact ones (empty:
    /// exact).
    fn then(self, w2: &[f64], w2_err: &[f64], b2: &[f64], b2_err: &[f64], rows: usize) -> LinearMap {
        let m = self.rows;
        let c = self.cols + 1;
        // [W | b] as an m × (cols+1) matrix.
        let mut aug = vec![0.0; m * c];
        let mut aug_err = vec![0.0; m * c];
        for i in 0..m {
            for j in 0..self.cols {
                aug[i * c + j] = self.w[i * self.cols + j];
                aug_err[i * c + j] = self.w_err.get(i * self.cols + j).copied().unwrap_or(0.0);
            }
            aug[i * c + self.cols] = self.b[i];
            aug_err[i * c + self.cols] = self.b_err.get(i).copied().unwrap_or(0.0);
        }
        let (p, e) = product_with_error(w2, w2_err, &aug, &aug_err, rows, m, c);
        let mut w = vec![0.0; rows * self.cols];
        let mut w_err = vec![0.0; rows * self.cols];
        let mut b = vec![0.0; rows];
        let mut b_err = vec![0.0; rows];
        for i in 0..rows {
            for j in 0..self.cols {
                w[i * self.cols + j] = p[i * c + j];
                w_err[i * self.cols + j] = e[i * c + j];
            }
            let sum = p[i * c + self.cols] + b2[i];
            let own = b2_err.get(i).copied().unwrap_or(0.0);
            let err = widen_up(e[i * c + self.cols] + sum.abs() * f64::EPSILON, 0.0);
            (b[i], b_err[i]) = finite_with_error(sum, widen_up(err + own, 0.0));
        }
        LinearMap { rows, cols: self.cols, w, w_err, b, b_err }
    }

    fn into_stage(self, activation: Activation) -> Stage {
        Stage {
            affine: SoundAffine::with_error(self.rows, self.cols, &self.w, &self.b, &self.w_err, &self.b_err),
            activation,
            raw: self,
        }
    }
}

impl NetworkBounds {
    /// Compiles `network` for bound method `method`.
    ///
    /// A float32 layer ([`Precision::F32`]) is compiled with the weight and bias error radii of
    /// [`float32`], so that every bound below contains every float32 evaluation of it; the
    /// allowance of a float32 activation is carried by the layer that reads it (by an exact
    /// identity layer after the last one).
    pub fn new(network: &Network, method: BoundMethod) -> Self {
        let precisions = network.layer_precisions();
        let mut layers: Vec<float32::LayerView<'_>> = network
            .layers()
            .iter()
            .zip(precisions)
            .map(|(l, &p)| {
                let act = if p == Precision::F32 { float32::float32_activation(l.activation) } else { l.activation };
                (&l.weights[..], &l.bias[..], l.inputs, act, p)
            })
            .collect();
        let last = layers.len() - 1;
        let identity: Vec<f64>;
        let zeros: Vec<f64>;
        let (_, _, _, last_act, last_precision) = layers[last];
        if last_precision == Precision::F32 && float32::activation_allowance(last_act) != (0.0, 0.0) {
            let n = network.outputs();
            identity = (0..n * n).map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 }).collect();
            zeros = vec![0.0; n];
            layers.push((&identity, &zeros, n, Activation::Linear, Precision::F64));
        }
        // how each layer reads its input
        let reads: Vec<ReadError> = (0..layers.len())
            .map(|k| {
                let from = (k > 0).then(|| layers[k - 1]);
                match (layers[k].4, from) {
                    (Precision::F64, Some((_, _, _, act, Precision::F32))) => {
                        let (rel, abs) = float32::activation_allowance(act);
                        ReadError { rel, abs }
                    }
                    (Precision::F64, _) => ReadError::EXACT,
                    (Precision::F32, Some((_, _, _, act, Precision::F32))) => {
                        let (rel, abs) = float32::activation_allowance(act);
                        ReadError { rel, abs: abs + float32::TINY }
                    }
                    (Precision::F32, _) => ReadError { rel: float32::UNIT, abs: float32::TINY },
                }
            })
            .collect();
        let guard = precisions.contains(&Precision::F32).then(|| OverflowGuard::new(&layers, &reads));
        let mut stages = Vec::new();
        let mut pending: Option<LinearMap> = None;
        for (&(weights, bias, inputs, activation, precision), &read) in layers.iter().zip(&reads) {
            let (w, w_err, b, b_err) = float32::perturbed(weights, bias, inputs, precision, read);
            let step = match pending.take() {
                None => LinearMap { rows: bias.len(), cols: inputs, w, w_err, b, b_err },
                Some(p) => p.then(&w, &w_err, &b, &b_err, bias.len()),
            };
            if activation == Activation::Linear {
                pending = Some(step);
            } else {
                stages.push(step.into_stage(activation));
            }
        }
        if let Some(p) = pending {
            stages.push(p.into_stage(Activation::Linear));
        }
        let width = network.max_width();
        let crown = (method == BoundMethod::Crown).then(|| Box::new(Crown::new(&stages, network.inputs(), 0)));
        NetworkBounds {
            stages,
            method,
            inputs: network.inputs(),
            outputs: network.outputs(),
            lo: vec![0.0; width],
            hi: vec![0.0; width],
            lo2: vec![0.0; width],
            hi2: vec![0.0; width],
            crown,
            guard,
            fixed_size: 0.0,
        }
    }

    /// False when a float32 layer may overflow for inputs in the box (then every bound is
    /// (−∞, +∞)); true without float32 layers.
    fn admits(&self, lower: &[f64], upper: &[f64]) -> bool {
        match &self.guard {
            None => true,
            Some(guard) => {
                let n = self.inputs;
                let size = max_abs(&lower[..n]).max(max_abs(&upper[..n])).max(self.fixed_size);
                guard.admits(size)
            }
        }
    }

    /// The precision the network runs in: f32 when any of its layers does.
    pub fn precision(&self) -> Precision {
        if self.guard.is_some() {
            Precision::F32
        } else {
            Precision::F64
        }
    }

    /// Removes the final stage when it is linear (and not the only one) and returns it, so
    /// that a caller can merge it into its own affine map (the observer puts it into the
    /// update, saving a pass). The remaining network then outputs that stage's input.
    ///
    /// With [`BoundMethod::Crown`] nothing is removed (returns None): the final linear stage
    /// (for the observer: the network's output map B folded in) stays inside, so that CROWN
    /// back-substitutes its rows — it bounds B·f directly instead of boxing f first, which is
    /// where linear relaxation gains most.
    pub fn take_final_linear(&mut self) -> Option<LinearMap> {
        match self.stages.last() {
            Some(_) if self.method == BoundMethod::Crown => None,
            Some(stage) if self.stages.len() > 1 && stage.activation == Activation::Linear => {
                let stage = self.stages.pop()?;
                self.outputs = stage.raw.cols;
                Some(stage.raw)
            }
            _ => None,
        }
    }

    /// Folds the inputs `start..start + lower.len()`, which always lie in the constant box
    /// [lower, upper] (finite, validated by the caller), into the first stage: W z + b becomes
    /// W' z' + b' over the other inputs z', with b' = b + W_F m and the error radius of b'
    /// grown by |W_F| r + E_F (|m| + r) and the rounding of both, where [lower, upper] ⊆
    /// [m − r, m + r]. That is the midpoint-radius enclosure the interval evaluation computes
    /// for those columns anyway (so IBP is exactly as tight), paid once instead of per call.
    /// The network then takes the remaining inputs, in order. Only for [`BoundMethod::Ibp`]
    /// (CROWN relaxes over the whole input box): returns false and changes nothing otherwise,
    /// or when the box's ends differ in length or do not fit the inputs.
    pub fn fix_inputs(&mut self, start: usize, lower: &[f64], upper: &[f64]) -> bool {
        let k = lower.len();
        if self.method != BoundMethod::Ibp || self.stages.is_empty() || upper.len() != k || start + k > self.inputs {
            return false;
        }
        let raw = &self.stages[0].raw;
        let (rows, cols) = (raw.rows, raw.cols);
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        let mid_rad: Vec<(f64, f64)> = lower.iter().zip(upper).map(|(&l, &u)| midpoint_radius((l, u))).collect();
        let keep: Vec<usize> = (0..cols).filter(|j| !(start..start + k).contains(j)).collect();
        let (mut w, mut w_err) = (Vec::with_capacity(rows * keep.len()), Vec::with_capacity(rows * keep.len()));
        let (mut b, mut b_err) = (vec![0.0; rows], vec![0.0; rows]);
        let g = dot_allowance(k + 1);
        for i in 0..rows {
            for &j in &keep {
                w.push(raw.w[i * cols + j]);
                w_err.push(at(&raw.w_err, i * cols + j));
            }
            // centre b + Σ W m (rounding ≤ g (|b| + Σ |W m|)) and radius Σ |W| r + E (|m| + r)
            let (mut centre, mut size, mut radius) = (raw.b[i], raw.b[i].abs(), at(&raw.b_err, i));
            for (f, &(m, r)) in mid_rad.iter().enumerate() {
                let (wij, eij) = (raw.w[i * cols + start + f], at(&raw.w_err, i * cols + start + f));
                // zero weights and errors add nothing (exactly), also for an unbounded input
                if wij != 0.0 {
                    centre += wij * m;
                    size += (wij * m).abs();
                    radius += wij.abs() * r;
                }
                if eij != 0.0 {
                    radius += eij * (m.abs() + r);
                }
            }
            let allow = (radius + g * size) * (1.0 + g) * (1.0 + g);
            (b[i], b_err[i]) = finite_with_error(centre, widen_up(allow, 0.0));
        }
        let folded = LinearMap { rows, cols: keep.len(), w, w_err, b, b_err };
        self.fixed_size = self.fixed_size.max(max_abs(lower)).max(max_abs(upper));
        let activation = self.stages[0].activation;
        self.stages[0] = folded.into_stage(activation);
        self.inputs -= k;
        true
    }

    #[cfg(feature = "std")]
    /// The stages' maps and activations, borrowed, when the network is bounded by interval
    /// propagation alone in f64 (no CROWN workspace, no float32 guard); None otherwise.
    pub(crate) fn stage_views(&self) -> Option<Vec<(crate::interval::AffineRef<'_>, Activation)>> {
        (self.method == BoundMethod::Ibp && self.guard.is_none() && self.crown.is_none())
            .then(|| self.stages.iter().map(|s| (s.affine.view(), s.activation)).collect())
    }

    /// Input width.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Output width.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Sound bounds of f over [lower, upper]; allocation-free.
    ///
    /// Invariant: for every z in the box, `out_lower ≤ f(z) ≤ out_upper` for the exact f.
    /// Slices: `lower`, `upper` of length `inputs()` (lower ≤ upper, finite: the caller
    /// validates), outputs of length `outputs()`. A point input (lower = upper) takes one
    /// floating-point pass with a rigorous error bound whatever the method.
    pub fn bound(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        let n_in = self.inputs;
        if !self.admits(lower, upper) {
            unbounded(&mut out_lower[..self.outputs], &mut out_upper[..self.outputs]);
            return;
        }
        if lower[..n_in] == upper[..n_in] && self.point(&lower[..n_in], out_lower, out_upper) {
            return;
        }
        self.bound_box(lower, upper, out_lower, out_upper);
    }

    /// [`NetworkBounds::bound`] at the point z (lower = upper = z), for a caller that knows
    /// its input is a point: the same bounds.
    pub fn bound_point(&mut self, z: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        if !self.admits(z, z) {
            unbounded(&mut out_lower[..self.outputs], &mut out_upper[..self.outputs]);
            return;
        }
        if !self.point(&z[..self.inputs], out_lower, out_upper) {
            self.bound_box(z, z, out_lower, out_upper);
        }
    }

    /// [`NetworkBounds::bound`] without the point shortcut.
    fn bound_box(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        if let Some(crown) = self.crown.as_mut() {
            let outs = self.outputs;
            let (lo, hi) = (&mut self.lo2[..outs], &mut self.hi2[..outs]);
            let ibp = (&mut out_lower[..outs], &mut out_upper[..outs]);
            if crown.bound(&mut self.stages, lower, upper, Functionals::Outputs, lo, hi, ibp) {
                // (f64::max/min keep the interval bound if a back-substituted one is NaN)
                for i in 0..outs {
                    out_lower[i] = out_lower[i].max(lo[i]);
                    out_upper[i] = out_upper[i].min(hi[i]);
                }
                return;
            }
        }
        self.ibp(lower, upper, out_lower, out_upper);
    }

    /// Sound bounds of the functionals C·f over [lower, upper]: `c` is q × `outputs()`,
    /// row-major; the outputs have length q.
    ///
    /// Invariant: for every z in the box and every row c_i, `out_lower_i ≤ c_i·f(z) ≤
    /// out_upper_i` (exact arithmetic on the stored C and weights). CROWN back-substitutes the
    /// rows themselves (tighter than boxing f); the result is intersected with C applied to
    /// the IBP box. Allocates (a map for C, and CROWN rows beyond its capacity).
    pub fn bound_linear(
        &mut self,
        lower: &[f64],
        upper: &[f64],
        c: &[f64],
        out_lower: &mut [f64],
        out_upper: &mut [f64],
    ) -> Result<()> {
        let outs = self.outputs;
        if outs == 0 || !c.len().is_multiple_of(outs) {
            return Err(InputError::invalid(
                "functionals",
                format!("has {} entries, not a multiple of {outs} outputs", c.len()),
            ));
        }
        check_finite("functionals", c)?;
        let q = c.len() / outs;
        if out_lower.len() < q || out_upper.len() < q {
            return Err(InputError::invalid("functionals", format!("{q} rows need outputs of length {q}")));
        }
        if !self.admits(lower, upper) {
            unbounded(&mut out_lower[..q], &mut out_upper[..q]);
            return Ok(());
        }
        let mut map = SoundAffine::new(q, outs, c, &vec![0.0; q]);
        let (mut f_lo, mut f_hi) = (vec![0.0; outs], vec![0.0; outs]);
        let (mut lo, mut hi) = (vec![0.0; q], vec![0.0; q]);
        let mut crown_done = false;
        if self.method == BoundMethod::Crown {
            if self.crown.as_ref().is_none_or(|w| w.functional_capacity() < q) {
                self.crown = Some(Box::new(Crown::new(&self.stages, self.inputs, q)));
            }
            if let Some(crown) = self.crown.as_mut() {
                let rows = Functionals::Rows(c, q);
                crown_done =
                    crown.bound(&mut self.stages, lower, upper, rows, &mut lo, &mut hi, (&mut f_lo, &mut f_hi));
            }
        }
        if !crown_done {
            self.ibp(lower, upper, &mut f_lo, &mut f_hi);
        }
        map.apply(&f_lo, &f_hi, out_lower, out_upper);
        if crown_done {
            for i in 0..q {
                out_lower[i] = out_lower[i].max(lo[i]);
                out_upper[i] = out_upper[i].min(hi[i]);
            }
        }
        Ok(())
    }
}

/// A linear relaxation of a network's outputs over an input box (docs/method.md §8.3, §9.2):
/// for every z in the box and every output i,
/// `lower_slopes(i)·z + lower_offset(i) ≤ f_i(z) ≤ upper_slopes(i)·z + upper_offset(i)` in
/// exact arithmetic on the stored numbers, and `lower(i) ≤ f_i(z) ≤ upper(i)` (the lines'
/// extremes over the box intersected with interval propagation). The lines hold on that box
/// only: their offsets carry rounding allowances sized by the box.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearRelaxation {
    inputs: usize,
    outputs: usize,
    lower_slopes: Vec<f64>,
    lower_offsets: Vec<f64>,
    upper_slopes: Vec<f64>,
    upper_offsets: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl LinearRelaxation {
    /// Buffers for a network of `inputs` inputs and `outputs` outputs (all lines 0).
    pub fn new(inputs: usize, outputs: usize) -> LinearRelaxation {
        LinearRelaxation {
            inputs,
            outputs,
            lower_slopes: vec![0.0; outputs * inputs],
            lower_offsets: vec![0.0; outputs],
            upper_slopes: vec![0.0; outputs * inputs],
            upper_offsets: vec![0.0; outputs],
            lower: vec![0.0; outputs],
            upper: vec![0.0; outputs],
        }
    }

    /// The number of inputs.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The number of outputs.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The slopes of output i's lower line (one per input).
    pub fn lower_slopes(&self, i: usize) -> &[f64] {
        &self.lower_slopes[i * self.inputs..(i + 1) * self.inputs]
    }

    /// The offset of output i's lower line.
    pub fn lower_offset(&self, i: usize) -> f64 {
        self.lower_offsets[i]
    }

    /// The slopes of output i's upper line (one per input).
    pub fn upper_slopes(&self, i: usize) -> &[f64] {
        &self.upper_slopes[i * self.inputs..(i + 1) * self.inputs]
    }

    /// The offset of output i's upper line.
    pub fn upper_offset(&self, i: usize) -> f64 {
        self.upper_offsets[i]
    }

    /// The bounds of the outputs over the box: lower ends.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// The bounds of the outputs over the box: upper ends.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }
}

impl NetworkBounds {
    /// CROWN's linear relaxation of f over [lower, upper] into `out` (of this network's
    /// shape: the caller checks), allocation-free. Only for a network compiled with
    /// [`BoundMethod::Crown`]; returns false (and `out` means nothing) otherwise, for a box
    /// on which a float32 layer may overflow, or when a bound is not finite (then interval
    /// propagation is what is left: [`NetworkBounds::bound`]).
    pub fn relax(&mut self, lower: &[f64], upper: &[f64], out: &mut LinearRelaxation) -> bool {
        let outs = self.outputs;
        if !self.admits(lower, upper) || out.outputs != outs || out.inputs != self.inputs {
            return false;
        }
        let Some(crown) = self.crown.as_mut() else { return false };
        let (lo, hi) = (&mut self.lo2[..outs], &mut self.hi2[..outs]);
        let lines = RowLines {
            lower_slopes: &mut out.lower_slopes,
            lower_offsets: &mut out.lower_offsets,
            upper_slopes: &mut out.upper_slopes,
            upper_offsets: &mut out.upper_offsets,
        };
        let ibp = (&mut out.lower[..], &mut out.upper[..]);
        if !crown.bound_with_lines(&mut self.stages, lower, upper, Functionals::Outputs, lo, hi, ibp, Some(lines)) {
            return false;
        }
        for i in 0..outs {
            out.lower[i] = out.lower[i].max(lo[i]);
            out.upper[i] = out.upper[i].min(hi[i]);
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        finite(&out.lower_slopes)
            && finite(&out.upper_slopes)
            && finite(&out.lower_offsets)
            && finite(&out.upper_offsets)
    }
}

/// CROWN's linear relaxation of `network` over the box [lower, upper]: the one-call entry
/// point of [`NetworkBounds::relax`] (the box validated). Errors: a box of the wrong length,
/// non-finite or inverted; a relaxation that is not finite (an overflow), at "network".
pub fn compute_relaxation(network: &Network, lower: &[f64], upper: &[f64]) -> Result<LinearRelaxation> {
    check_box("input", lower, upper, network.inputs())?;
    let mut compiled = NetworkBounds::new(network, BoundMethod::Crown);
    let mut out = LinearRelaxation::new(network.inputs(), network.outputs());
    if !compiled.relax(lower, upper, &mut out) {
        return Err(InputError::invalid("network", "its linear relaxation over the box is not finite"));
    }
    Ok(out)
}

/// (−∞, +∞) in every entry.
fn unbounded(lower: &mut [f64], upper: &mut [f64]) {
    lower.iter_mut().for_each(|v| *v = f64::NEG_INFINITY);
    upper.iter_mut().for_each(|v| *v = f64::INFINITY);
}

/// Sound output bounds of `network` over the box [lower, upper] with `method`.
///
/// The one-call entry point: validates the box, returns (lower, upper) of f.
pub fn compute_bounds(
    network: &Network,
    lower: &[f64],
    upper: &[f64],
    method: BoundMethod,
) -> Result<(Vec<f64>, Vec<f64>)> {
    check_box("input", lower, upper, network.inputs())?;
    let mut compiled = NetworkBounds::new(network, method);
    let mut lo = vec![0.0; network.outputs()];
    let mut hi = vec![0.0; network.outputs()];
    compiled.bound(lower, upper, &mut lo, &mut hi);
    Ok((lo, hi))
}

/// Sound bounds of C·f over the box [lower, upper] with `method`: `c` is q × outputs,
/// row-major; returns (lower, upper) of length q.
///
/// The one-call entry point for linear functions of the output (auto_LiRPA's `C` argument):
/// with CROWN each row is back-substituted, which is tighter than bounding f and applying C.
pub fn compute_functional_bounds(
    network: &Network,
    lower: &[f64],
    upper: &[f64],
    c: &[f64],
    method: BoundMethod,
) -> Result<(Vec<f64>, Vec<f64>)> {
    check_box("input", lower, upper, network.inputs())?;
    let mut compiled = NetworkBounds::new(network, method);
    let q = c.len() / network.outputs().max(1);
    let (mut lo, mut hi) = (vec![0.0; q], vec![0.0; q]);
    compiled.bound_linear(lower, upper, c, &mut lo, &mut hi)?;
    Ok((lo, hi))
}
