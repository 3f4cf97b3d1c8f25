//! Sound output bounds of a network over an input box.
//!
//! Invariant: for every z with `lower ≤ z ≤ upper`, the exact f(z) (real arithmetic on the
//! stored weights) lies in the returned box. The bound method is a parameter; each method is
//! one variant of [`BoundMethod`].

use crate::error::{check_box, Error, Result};
use crate::interval::{finite_with_error, product_with_error, widen_down, widen_up, SoundAffine};
use crate::network::{Activation, Network};
use serde::{Deserialize, Serialize};

/// How network bounds are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundMethod {
    /// Interval bound propagation (METHOD §2): z̲_k = φ(W⁺z̲ − W⁻z̄ + b), z̄_k likewise.
    #[default]
    Ibp,
}

impl BoundMethod {
    /// Parses a method name (`ibp`).
    pub fn from_name(name: &str, at: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "ibp" => Ok(BoundMethod::Ibp),
            other => Err(Error::invalid(at, format!("unknown bound method '{other}' (known: ibp)"))),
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
    pub rows: usize,
    pub cols: usize,
    pub w: Vec<f64>,
    pub w_err: Vec<f64>,
    pub b: Vec<f64>,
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
}

impl LinearMap {
    /// self ← (W2, b2) ∘ self, with W2 exact.
    fn then(self, w2: &[f64], b2: &[f64], rows: usize) -> LinearMap {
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
        let (p, e) = product_with_error(w2, &[], &aug, &aug_err, rows, m, c);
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
            (b[i], b_err[i]) = finite_with_error(sum, widen_up(e[i * c + self.cols] + sum.abs() * f64::EPSILON, 0.0));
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
    pub fn new(network: &Network, method: BoundMethod) -> Self {
        let mut stages = Vec::new();
        let mut pending: Option<LinearMap> = None;
        for layer in network.layers() {
            let step = match pending.take() {
                None => LinearMap {
                    rows: layer.outputs,
                    cols: layer.inputs,
                    w: layer.weights.clone(),
                    w_err: Vec::new(),
                    b: layer.bias.clone(),
                    b_err: Vec::new(),
                },
                Some(p) => p.then(&layer.weights, &layer.bias, layer.outputs),
            };
            if layer.activation == Activation::Linear {
                pending = Some(step);
            } else {
                stages.push(step.into_stage(layer.activation));
            }
        }
        if let Some(p) = pending {
            stages.push(p.into_stage(Activation::Linear));
        }
        let width = network.max_width();
        NetworkBounds {
            stages,
            method,
            inputs: network.inputs(),
            outputs: network.outputs(),
            lo: vec![0.0; width],
            hi: vec![0.0; width],
            lo2: vec![0.0; width],
            hi2: vec![0.0; width],
        }
    }

    /// Removes the final stage when it is linear (and not the only one) and returns it, so
    /// that a caller can merge it into its own affine map (the observer puts it into the
    /// update, saving a pass). The remaining network then outputs that stage's input.
    pub fn take_final_linear(&mut self) -> Option<LinearMap> {
        match self.stages.last() {
            Some(stage) if self.stages.len() > 1 && stage.activation == Activation::Linear => {
                let stage = self.stages.pop()?;
                self.outputs = stage.raw.cols;
                Some(stage.raw)
            }
            _ => None,
        }
    }

    pub fn method(&self) -> BoundMethod {
        self.method
    }

    pub fn inputs(&self) -> usize {
        self.inputs
    }

    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Sound bounds of f over [lower, upper]; allocation-free.
    ///
    /// Slices: `lower`, `upper` of length `inputs()`, outputs of length `outputs()`.
    pub fn bound(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        match self.method {
            BoundMethod::Ibp => self.ibp(lower, upper, out_lower, out_upper),
        }
    }

    fn ibp(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        let n_in = self.inputs;
        if lower[..n_in] == upper[..n_in] && self.point(&lower[..n_in], out_lower, out_upper) {
            return;
        }
        self.lo[..n_in].copy_from_slice(&lower[..n_in]);
        self.hi[..n_in].copy_from_slice(&upper[..n_in]);
        for stage in &mut self.stages {
            let (r, c) = (stage.affine.rows(), stage.affine.cols());
            stage.affine.apply(&self.lo[..c], &self.hi[..c], &mut self.lo2[..r], &mut self.hi2[..r]);
            let act = stage.activation;
            act.bounds_slice(&self.lo2[..r], &self.hi2[..r], &mut self.lo[..r], &mut self.hi[..r]);
        }
        out_lower[..self.outputs].copy_from_slice(&self.lo[..self.outputs]);
        out_upper[..self.outputs].copy_from_slice(&self.hi[..self.outputs]);
    }

    /// Bounds at a point input (a measured y and a known u): one floating-point pass that
    /// carries a single bound on the distance of every computed value from its exact
    /// counterpart ([`SoundAffine::apply_point`], [`Activation::point_slice`]). Returns false,
    /// leaving the outputs to interval propagation, when that bound exceeds 10⁻⁶ (1 + |f|) (large
    /// weights or inputs), as the entrywise propagation is then tighter.
    fn point(&mut self, z: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) -> bool {
        self.lo[..z.len()].copy_from_slice(z);
        let mut e = 0.0;
        let mut range = (f64::NEG_INFINITY, f64::INFINITY);
        for stage in &self.stages {
            let (r, c) = (stage.affine.rows(), stage.affine.cols());
            e = stage.affine.apply_point(&self.lo[..c], e, &mut self.lo2[..r]);
            e = stage.activation.point_slice(&self.lo2[..r], e, &mut self.lo[..r]);
            range = stage.activation.range();
        }
        let out = &self.lo[..self.outputs];
        let size = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // an overflow (an infinite or NaN value or bound) fails the test too
        let finite = out.iter().fold(size, |s, v| s + v.abs()) < f64::INFINITY;
        if !(finite && e <= 1e-6 * (1.0 + size)) {
            return false;
        }
        for (i, &v) in out.iter().enumerate() {
            out_lower[i] = widen_down(v, e).max(range.0);
            out_upper[i] = widen_up(v, e).min(range.1);
        }
        true
    }

    /// The interval gain Γ (outputs × inputs, row-major): width(f) ≤ Γ · width(z) + O(rounding)
    /// for this method. For IBP, Γ = Π_k σ_k |W_k| with σ_k the largest slope of φ_k.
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
