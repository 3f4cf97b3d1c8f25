//! The plant model (docs/method.md §1): x\[t+1\] = A x\[t\] + B f(z\[t\]) + E d\[t\] + w\[t\], y\[t\] = C x\[t\] + v\[t\].
//!
//! z\[t\] = H_y y\[t\] + H_u u\[t\] + h₀ is what the network reads; an optional clip saturates the
//! network's output before the output matrix B. A [`Model`] is validated once and then
//! immutable; everything downstream relies on its invariants (finite entries, matching sizes,
//! lower ≤ upper for every bound, non-negative finite matrix error radii).
//!
//! The matrices may be known only up to an elementwise radius (a plant given in continuous
//! time is sampled by [`zoh`], whose exponential carries a rigorous error bound): the exact A
//! lies in [Â − ΔA, Â + ΔA] (`a`, `a_error`), and likewise B and E. Everything downstream is
//! sound for every matrix in those boxes: ΔA is carried as a weight error of the interval
//! kernel (in Ao = A − L C and in the open-loop prediction), or, when it is larger than
//! rounding (a plant discretised for a range of sampling intervals, [`zoh_over`]), as ΔA·|x|
//! per row in a pass of its own, and ΔB·|f|, ΔE·|d| are added to
//! the disturbance box w (f is bounded a priori by the network's output clip or by its last
//! bounded activation; d by its box). (A, C) need not be observable: a fixed gain's soundness
//! does not depend on it, and a design decides detectability by succeeding or failing.

#[cfg(feature = "std")]
pub mod discretise;
mod fingerprint;
#[cfg(feature = "std")]
pub mod signal;
#[cfg(feature = "std")]
pub mod timing;

#[cfg(feature = "std")]
pub use discretise::{zoh, zoh_over, Zoh};
pub use fingerprint::ModelFingerprint;
#[cfg(feature = "std")]
pub use timing::Timing;

use crate::bounds::{compute_bounds, float32, BoundMethod};
use crate::check::{check_box, check_finite, InputError, Result};
use crate::interval::{widen_down, widen_up};
use crate::network::{Network, Precision};
use alloc::vec::Vec;
use alloc::{format, vec};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// A box [lower, upper] (elementwise, lower ≤ upper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxBounds {
    /// Lower bounds.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
}

impl BoxBounds {
    /// A validated box of length `len`; `at` names the field for errors.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>, len: usize, at: &str) -> Result<Self> {
        check_box(at, &lower, &upper, len)?;
        Ok(BoxBounds { lower, upper })
    }

    /// The box [−r, r]ⁿ.
    pub fn symmetric(radius: f64, len: usize) -> Self {
        BoxBounds { lower: vec![-radius; len], upper: vec![radius; len] }
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// True for a box of no components.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// True when `x` lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter().zip(self.lower.iter().zip(&self.upper)).all(|(v, (l, u))| l <= v && v <= u)
    }
}

/// Where the network's input interval comes from at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetworkInput {
    /// From the state interval: y ∈ C⁺x̲ − C⁻x̄ + v̲ .. C⁺x̄ − C⁻x̲ + v̄ (the paper's construction).
    #[default]
    StateInterval,
    /// From the measured y\[t\] itself (a controller reads it): only u is uncertain. Tighter.
    Measurement,
}

/// How the network enters the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// The network f.
    pub network: Network,
    /// H_y (k × p): network input from the measurement.
    pub input_from_y: DMatrix<f64>,
    /// H_u (k × m): network input from the known input u.
    pub input_from_u: DMatrix<f64>,
    /// h₀ (k): constant network input offset.
    pub input_offset: Vec<f64>,
    /// B (n × outputs): how the (clipped) network output drives the state.
    pub b: DMatrix<f64>,
    /// Saturation of the network output, [lower, upper] on every output.
    pub output_clip: Option<(f64, f64)>,
    /// Where its input interval comes from at run time.
    pub source: NetworkInput,
}

impl Coupling {
    /// A network that reads the measurement y as its whole input (H_y = I, no known input u,
    /// no offset, no clip) and drives the state through `b`: the coupling of a controller on
    /// y. Bounded from the measured y at run time ([`NetworkInput::Measurement`]).
    pub fn reading_measurement(network: Network, b: DMatrix<f64>) -> Coupling {
        let k = network.inputs();
        Coupling {
            network,
            input_from_y: DMatrix::identity(k, k),
            input_from_u: DMatrix::zeros(k, 0),
            input_offset: vec![0.0; k],
            b,
            output_clip: None,
            source: NetworkInput::Measurement,
        }
    }
}

/// Assumption 1: known bounds on x\[0\], u, w, v and the exogenous disturbance d.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// x\[0\] ∈ \[x0\].
    pub x0: BoxBounds,
    /// The known input u\[t\] ∈ \[u\] (m).
    pub u: BoxBounds,
    /// The process disturbance w\[t\] ∈ \[w\] (n).
    pub w: BoxBounds,
    /// The measurement noise v\[t\] ∈ \[v\] (p).
    pub v: BoxBounds,
    /// d\[t\] ∈ \[d̲, d̄\], entering through E (empty when there is no such input).
    pub d: BoxBounds,
}

/// A validated discrete-time plant with its network and bounds.
///
/// Invariant: the true plant's matrices lie within the stored error radii of `a`,
/// `coupling.b` and `e` (zero radii: given exactly).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Â (n × n); the exact A satisfies |A − Â| ≤ `a_error`.
    pub a: DMatrix<f64>,
    /// ΔA ≥ 0 (n × n): elementwise error radius of `a` (zero for a discrete plant as given).
    pub a_error: DMatrix<f64>,
    /// C (p × n): y = C x + v.
    pub c: DMatrix<f64>,
    /// E (n × q): exogenous disturbance input (q = 0 when absent).
    pub e: DMatrix<f64>,
    /// ΔE ≥ 0 (n × q): elementwise error radius of `e`.
    pub e_error: DMatrix<f64>,
    /// ΔB ≥ 0 (n × network outputs): elementwise error radius of `coupling.b`.
    pub b_error: DMatrix<f64>,
    /// Sampling time in seconds (1 when the model was given in discrete time without one).
    pub ts: f64,
    /// How the network enters the plant.
    pub coupling: Coupling,
    /// The bounds the observer assumes.
    pub bounds: Bounds,
}

impl Model {
    /// Validates and builds a model. `at` prefixes the key paths in errors.
    pub fn new(
        a: DMatrix<f64>,
        c: DMatrix<f64>,
        e: DMatrix<f64>,
        ts: f64,
        coupling: Coupling,
        bounds: Bounds,
    ) -> Result<Self> {
        let n = a.nrows();
        if n == 0 || a.ncols() != n {
            return Err(InputError::invalid(
                "plant.a",
                format!("must be square and non-empty, got {}×{}", a.nrows(), a.ncols()),
            ));
        }
        if c.ncols() != n || c.nrows() == 0 {
            return Err(InputError::invalid(
                "plant.c",
                format!("must be p×{n} with p ≥ 1, got {}×{}", c.nrows(), c.ncols()),
            ));
        }
        if e.nrows() != n && e.ncols() > 0 {
            return Err(InputError::invalid("plant.e", format!("must have {n} rows, got {}", e.nrows())));
        }
        if !(ts.is_finite() && ts > 0.0) {
            return Err(InputError::invalid("plant.ts", format!("must be finite and > 0, got {ts}")));
        }
        check_matrix("plant.a", &a)?;
        check_matrix("plant.c", &c)?;
        check_matrix("plant.e", &e)?;
        let p = c.nrows();
        let cp = &coupling;
        let k = cp.network.inputs();
        let m = cp.input_from_u.ncols();
        if cp.input_from_y.nrows() != k || cp.input_from_y.ncols() != p {
            return Err(InputError::invalid(
                "network.from_y",
                format!(
                    "must be {k}×{p} (network inputs × outputs y), got {}×{}",
                    cp.input_from_y.nrows(),
                    cp.input_from_y.ncols()
                ),
            ));
        }
        if cp.input_from_u.nrows() != k {
            return Err(InputError::invalid(
                "network.from_u",
                format!("must have {k} rows (network inputs), got {}", cp.input_from_u.nrows()),
            ));
        }
        if cp.input_offset.len() != k {
            return Err(InputError::invalid(
                "network.offset",
                format!("has {} entries, expected {k}", cp.input_offset.len()),
            ));
        }
        let outs = cp.network.outputs();
        if cp.b.nrows() != n || cp.b.ncols() != outs {
            return Err(InputError::invalid(
                "plant.b",
                format!("must be {n}×{outs} (states × network outputs), got {}×{}", cp.b.nrows(), cp.b.ncols()),
            ));
        }
        check_matrix("network.from_y", &cp.input_from_y)?;
        check_matrix("network.from_u", &cp.input_from_u)?;
        check_matrix("plant.b", &cp.b)?;
        check_finite("network.offset", &cp.input_offset)?;
        if let Some((lo, hi)) = cp.output_clip {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(InputError::invalid(
                    "network.clip",
                    format!("needs finite lower ≤ upper, got [{lo}, {hi}]"),
                ));
            }
        }
        let b = &bounds;
        check_box("bounds.x0", &b.x0.lower, &b.x0.upper, n)?;
        check_box("bounds.u", &b.u.lower, &b.u.upper, m)?;
        check_box("bounds.w", &b.w.lower, &b.w.upper, n)?;
        check_box("bounds.v", &b.v.lower, &b.v.upper, p)?;
        check_box("bounds.d", &b.d.lower, &b.d.upper, e.ncols())?;
        let (q, outs) = (e.ncols(), coupling.network.outputs());
        Ok(Model {
            a_error: DMatrix::zeros(n, n),
            e_error: DMatrix::zeros(n, q),
            b_error: DMatrix::zeros(n, outs),
            a,
            c,
            e,
            ts,
            coupling,
            bounds,
        })
    }

    /// The model with its matrices known only to within elementwise radii (for example from
    /// [`zoh`]): the exact A, B (`coupling.b`) and E satisfy |A − Â| ≤ `a_error`,
    /// |B − B̂| ≤ `b_error`, |E − Ê| ≤ `e_error`.
    ///
    /// Errors: a radius of the wrong shape, negative or not finite; ΔB ≠ 0 while the network's
    /// output has no a-priori bound (no output clip and no bounded activation after which the
    /// network is affine), because ΔB·|f| must be bounded for every f: give `network.clip`.
    pub fn with_matrix_errors(
        mut self,
        a_error: DMatrix<f64>,
        b_error: DMatrix<f64>,
        e_error: DMatrix<f64>,
    ) -> Result<Self> {
        for (at, radius, shape) in [
            ("plant.a", &a_error, self.a.shape()),
            ("plant.b", &b_error, self.coupling.b.shape()),
            ("plant.e", &e_error, self.e.shape()),
        ] {
            if radius.shape() != shape {
                return Err(InputError::invalid(
                    at,
                    format!("error radius must be {}×{}, got {}×{}", shape.0, shape.1, radius.nrows(), radius.ncols()),
                ));
            }
            if let Some(v) = radius.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(InputError::invalid(at, format!("error radius must be finite and ≥ 0, got {v}")));
            }
        }
        self.a_error = a_error;
        self.b_error = b_error;
        self.e_error = e_error;
        if self.b_error.iter().any(|v| *v != 0.0) && self.network_output_bound().is_none() {
            return Err(InputError::invalid(
                "plant.b",
                "is known only to within a rounding radius (the sampled plant.continuous.b), which needs an a-priori bound \
                 on the network's output (for example actuator limits): give network.clip",
            ));
        }
        Ok(self)
    }

    /// An a-priori bound g with |clip(f(z))_j| ≤ g_j for every input z, when one exists: from
    /// the output clip, or else from the last layer with a bounded activation range (tanh,
    /// sigmoid, clip), propagated soundly through the affine layers after it.
    pub fn network_output_bound(&self) -> Option<Vec<f64>> {
        let outs = self.coupling.network.outputs();
        if let Some((lo, hi)) = self.coupling.output_clip {
            return Some(vec![lo.abs().max(hi.abs()); outs]);
        }
        let layers = self.coupling.network.layers();
        let k = layers.iter().rposition(|l| {
            let (lo, hi) = l.activation.range();
            lo.is_finite() && hi.is_finite()
        })?;
        let (mut lo, mut hi) = layers[k].activation.range();
        if self.coupling.network.layer_precisions()[k] == Precision::F32 {
            // a float32 activation may leave its range by its allowance
            let (rel, abs) = float32::activation_allowance(layers[k].activation);
            lo = widen_down(lo, lo.abs() * rel + abs);
            hi = widen_up(hi, hi.abs() * rel + abs);
        }
        let width = layers[k].outputs;
        let (lower, upper) = if k + 1 == layers.len() {
            (vec![lo; width], vec![hi; width])
        } else {
            let rest = self.coupling.network.suffix(k + 1).ok()?;
            compute_bounds(&rest, &vec![lo; width], &vec![hi; width], BoundMethod::Ibp).ok()?
        };
        let bound: Vec<f64> = lower.iter().zip(&upper).map(|(l, u)| l.abs().max(u.abs())).collect();
        bound.iter().all(|v| v.is_finite()).then_some(bound)
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Output dimension p.
    pub fn p(&self) -> usize {
        self.c.nrows()
    }

    /// Input dimension m.
    pub fn m(&self) -> usize {
        self.coupling.input_from_u.ncols()
    }

    /// The total disturbance box: w + E d plus the matrix errors ΔB·|f| + ΔE·|d| (f bounded by
    /// [`Model::network_output_bound`], d by its box), computed soundly: for every w, d in their
    /// boxes, every network output and every B, E within their radii,
    /// (B − B̂) clip(f) + E d + w lies in the returned box.
    pub fn disturbance_box(&self) -> BoxBounds {
        let n = self.n();
        let q = self.e.ncols();
        let mut w = self.bounds.w.clone();
        let d_size: Vec<f64> =
            self.bounds.d.lower.iter().zip(&self.bounds.d.upper).map(|(l, u)| l.abs().max(u.abs())).collect();
        let f_size = self.network_output_bound();
        for i in 0..n {
            let mut slack = 0.0f64;
            for (j, size) in d_size.iter().enumerate() {
                slack = widen_up(slack + widen_up(self.e_error[(i, j)] * size, 0.0), 0.0);
            }
            if let Some(g) = &f_size {
                for (j, size) in g.iter().enumerate() {
                    slack = widen_up(slack + widen_up(self.b_error[(i, j)] * size, 0.0), 0.0);
                }
            }
            if slack > 0.0 {
                w.lower[i] = (w.lower[i] - slack).next_down();
                w.upper[i] = (w.upper[i] + slack).next_up();
            }
        }
        if q > 0 {
            let mut map = crate::interval::SoundAffine::new(n, q, &row_major(&self.e), &vec![0.0; n]);
            let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
            map.apply(&self.bounds.d.lower, &self.bounds.d.upper, &mut lo, &mut hi);
            for i in 0..n {
                w.lower[i] =
                    crate::interval::widen_down(w.lower[i] + lo[i], (w.lower[i].abs() + lo[i].abs()) * f64::EPSILON);
                w.upper[i] =
                    crate::interval::widen_up(w.upper[i] + hi[i], (w.upper[i].abs() + hi[i].abs()) * f64::EPSILON);
            }
        }
        w
    }

    /// The measured output y = C x + v (plain floating point: the simulated truth).
    pub fn output(&self, x: &[f64], v: &[f64]) -> Vec<f64> {
        (0..self.p()).map(|i| (0..self.n()).map(|j| self.c[(i, j)] * x[j]).sum::<f64>() + v[i]).collect()
    }

    /// The network input z = H_y y + H_u u + h₀ (plain floating point).
    pub fn network_input(&self, y: &[f64], u: &[f64]) -> Vec<f64> {
        let cp = &self.coupling;
        (0..cp.network.inputs())
            .map(|i| {
                let from_y: f64 = (0..self.p()).map(|j| cp.input_from_y[(i, j)] * y[j]).sum();
                let from_u: f64 = (0..self.m()).map(|j| cp.input_from_u[(i, j)] * u[j]).sum();
                from_y + from_u + cp.input_offset[i]
            })
            .collect()
    }

    /// The network's raw output at the current measurement and input, after the clip.
    pub fn network_output(&self, y: &[f64], u: &[f64]) -> Vec<f64> {
        let mut out = self.coupling.network.eval(&self.network_input(y, u));
        if let Some((lo, hi)) = self.coupling.output_clip {
            out.iter_mut().for_each(|v| *v = v.clamp(lo, hi));
        }
        out
    }

    /// B·clip(f(z)): the network's effect on the next state (the simulated truth).
    pub fn network_effect(&self, y: &[f64], u: &[f64]) -> Vec<f64> {
        let out = self.network_output(y, u);
        let b = &self.coupling.b;
        (0..self.n()).map(|i| (0..out.len()).map(|j| b[(i, j)] * out[j]).sum()).collect()
    }

    /// The chain whose bounds the observer needs, as one network with input
    /// [y; u] (`Measurement`) or [x; v; u] (`StateInterval`) and output B·clip(f(z)) (n).
    ///
    /// All added layers are exact linear maps, folded into their neighbours when bounded.
    pub fn plant_network(&self, source: NetworkInput) -> Result<Network> {
        self.command_network(source)?.with_output_matrix(&row_major(&self.coupling.b), self.n())
    }

    /// [`Model::plant_network`] without the output matrix B: input [y; u] (`Measurement`) or
    /// [x; v; u] (`StateInterval`), output clip(f(z)) (the commands, one per network output).
    pub fn command_network(&self, source: NetworkInput) -> Result<Network> {
        let (n, p, m) = (self.n(), self.p(), self.m());
        let cp = &self.coupling;
        let k = cp.network.inputs();
        // input map [H_y | H_u] over [y; u]
        let mut h = vec![0.0; k * (p + m)];
        for i in 0..k {
            for j in 0..p {
                h[i * (p + m) + j] = cp.input_from_y[(i, j)];
            }
            for j in 0..m {
                h[i * (p + m) + p + j] = cp.input_from_u[(i, j)];
            }
        }
        let mut net = cp.network.with_input_map(&h, p + m, &cp.input_offset)?;
        if source == NetworkInput::StateInterval {
            // [y; u] = [C I 0; 0 0 I] [x; v; u]
            let cols = n + p + m;
            let mut s = vec![0.0; (p + m) * cols];
            for i in 0..p {
                for j in 0..n {
                    s[i * cols + j] = self.c[(i, j)];
                }
                s[i * cols + n + i] = 1.0;
            }
            for i in 0..m {
                s[(p + i) * cols + n + p + i] = 1.0;
            }
            net = net.with_input_map(&s, cols, &vec![0.0; p + m])?;
        }
        if let Some((lo, hi)) = cp.output_clip {
            net = net.with_output_clip(lo, hi)?;
        }
        Ok(net)
    }
}

impl Model {
    /// The same plant with another network of the same shape (for example another
    /// controller): errors name what does not match.
    pub fn with_network(&self, network: Network) -> Result<Model> {
        let old = &self.coupling.network;
        if network.inputs() != old.inputs() || network.outputs() != old.outputs() {
            return Err(InputError::invalid(
                "network",
                format!(
                    "has {} inputs and {} outputs, the model's network {} and {}",
                    network.inputs(),
                    network.outputs(),
                    old.inputs(),
                    old.outputs()
                ),
            ));
        }
        let mut model = self.clone();
        model.coupling.network = network;
        Ok(model)
    }
}

/// Reduced models for fault hypotheses (the bank of observers, [`crate::observer::bank`]).
impl Model {
    /// The model as seen by an observer that does not read the output channels `dropped`:
    /// C, the noise bounds v and the network's input map H_y without those rows / columns.
    ///
    /// It is meant for designing that observer's gain on the pair (A, C without the rows).
    /// Unlike [`Model::new`] it does not require that pair to be observable (without a
    /// sensor, an integrator such as a position may be unobservable); everything else keeps
    /// the validated model's invariants. Errors: a channel index ≥ p, or dropping every channel.
    pub fn without_outputs(&self, dropped: &[usize]) -> Result<Model> {
        let p = self.p();
        if let Some(&bad) = dropped.iter().find(|&&j| j >= p) {
            return Err(InputError::invalid(
                "outputs",
                format!("channel {bad} does not exist (there are {p} outputs)"),
            ));
        }
        let kept: Vec<usize> = (0..p).filter(|j| !dropped.contains(j)).collect();
        if kept.is_empty() {
            return Err(InputError::invalid("outputs", "cannot drop every output channel"));
        }
        let mut reduced = self.clone();
        reduced.c = self.c.select_rows(&kept);
        reduced.coupling.input_from_y = self.coupling.input_from_y.select_columns(&kept);
        reduced.bounds.v = BoxBounds {
            lower: kept.iter().map(|&j| self.bounds.v.lower[j]).collect(),
            upper: kept.iter().map(|&j| self.bounds.v.upper[j]).collect(),
        };
        Ok(reduced)
    }
}

/// Numerical rank of the observability matrix [C; CA; …; CA^{n−1}], decided scale-aware.
///
/// Rank is invariant under non-singular row and column scaling, so the matrix is first
/// equilibrated (each block CA^k normalised as it is built, which also keeps the powers from
/// overflowing; then rows and columns alternately scaled to unit ∞-norm by powers of two,
/// which is exact), and only then are singular values below a relative tolerance discarded.
/// A pair whose badness is only scale (entries from 1e-7 to 1e14) keeps its full rank.
/// Informational: no model or gain is rejected on it.
#[cfg(feature = "std")]
pub fn observability_rank(a: &DMatrix<f64>, c: &DMatrix<f64>) -> usize {
    let n = a.nrows();
    let p = c.nrows();
    let mut obs = DMatrix::zeros(n * p, n);
    let mut block = c.clone();
    for k in 0..n {
        let size = block.amax();
        if size > 0.0 && size.is_finite() {
            block /= power_of_two_at_least(size);
        }
        obs.view_mut((k * p, 0), (p, n)).copy_from(&block);
        block = &block * a;
    }
    if obs.iter().any(|v| !v.is_finite()) {
        return 0;
    }
    for _ in 0..8 {
        for mut row in obs.row_iter_mut() {
            let size = row.amax();
            if size > 0.0 {
                row /= power_of_two_at_least(size);
            }
        }
        for mut col in obs.column_iter_mut() {
            let size = col.amax();
            if size > 0.0 {
                col /= power_of_two_at_least(size);
            }
        }
    }
    let sv = obs.singular_values();
    let max = sv.iter().cloned().fold(0.0, f64::max);
    let tol = max * (n * p) as f64 * f64::EPSILON * 16.0;
    sv.iter().filter(|s| **s > tol).count()
}

/// The smallest power of two ≥ v (v > 0 finite): dividing by it is exact barring underflow.
#[cfg(feature = "std")]
fn power_of_two_at_least(v: f64) -> f64 {
    2f64.powi((v.log2().ceil() as i32).clamp(-1000, 1023))
}

/// Checks every entry of a matrix is finite.
pub fn check_matrix(at: &str, m: &DMatrix<f64>) -> Result<()> {
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            if !m[(r, c)].is_finite() {
                return Err(InputError::invalid(
                    format!("{at}[{r}][{c}]"),
                    format!("must be finite, got {}", m[(r, c)]),
                ));
            }
        }
    }
    Ok(())
}

/// Row-major copy of a matrix (the layout of the run-time kernels).
pub fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.len());
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            out.push(m[(r, c)]);
        }
    }
    out
}

/// A matrix from rows, validated to be rectangular; `at` names the field.
pub fn matrix_from_rows(at: &str, rows: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    let cols = rows.first().map(|r| r.len()).unwrap_or(0);
    if let Some(i) = rows.iter().position(|r| r.len() != cols) {
        return Err(InputError::invalid(
            format!("{at}[{i}]"),
            format!("has {} entries, expected {cols} like row 0", rows[i].len()),
        ));
    }
    let m = DMatrix::from_fn(rows.len(), cols, |r, c| rows[r][c]);
    check_matrix(at, &m)?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn badly_scaled_full_rank_pair_keeps_its_rank() {
        // issue 12 item 5: C = I has rank 3 whatever A is; C A² has entries of 1e14
        let a = DMatrix::from_row_slice(3, 3, &[0.5, 1e7, 0.0, 0.0, 0.5, 1e7, 0.0, 0.0, 0.5]);
        assert_eq!(observability_rank(&a, &DMatrix::identity(3, 3)), 3);
        // one output at the head of the chain: O = [1 0 0; .5 1e7 0; .25 1e7 1e14], triangular
        let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        assert_eq!(observability_rank(&a, &c), 3);
        // the tail of the chain sees nothing upstream
        let c = DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]);
        assert_eq!(observability_rank(&a, &c), 1);
    }

    #[test]
    fn unobservable_pair_is_rejected_by_rank() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        assert_eq!(observability_rank(&a, &c), 1);
        let c2 = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        assert_eq!(observability_rank(&a, &c2), 2);
    }

    #[test]
    fn ragged_rows_are_named() {
        let e = matrix_from_rows("plant.a", &[vec![1.0, 2.0], vec![3.0]]).unwrap_err();
        assert_eq!(e.to_string(), "plant.a[1]: has 1 entries, expected 2 like row 0");
    }
}
