//! Validation campaigns: many independent random closed-loop runs, each a pure function of
//! (settings, run index), so that a campaign shards by run index across threads or processes.
//!
//! - [`ContainmentRunner`]: a system file's plant with disturbances, noise and initial states
//!   at the vertices of their boxes, on one face of them, or uniform; counts steps where the
//!   truth leaves the observer's interval (must be 0) and fault flags (false alarms, must be
//!   0: the runs are fault-free).
//! - [`Plant`], [`Sampling`], [`run_seed`], [`shard_runs`], [`constraint_margin`]: the parts
//!   a campaign of another closed loop is built from (the ACC assurance campaign of the
//!   `boundwatch-study` crate is one).
//!
//! The simulated truth is computed in floating point; its rounding acts like extra
//! disturbance, so "vertex" samples are taken 10⁻⁴ of the box width inside the box (the same
//! device as the property tests), which covers it for states up to ~10⁶ in magnitude.

use super::Rng;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::monitor::{Constraint, ConstraintKind};
use crate::network::{Network, Precision};
use crate::observer::{Observer, ObserverOptions};
use crate::system::{row_major, BoxBounds, Model};
use serde::Serialize;

/// Fraction of a box's width by which vertex samples stay inside it (see the module doc).
const VERTEX_INSET: f64 = 1e-4;

/// How a run draws its disturbances, noise and initial state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Every entry at its lower or upper bound (a random vertex each step).
    Vertex,
    /// One random entry at a bound, the others uniform.
    Face,
    /// Uniform in the box.
    Uniform,
}

impl Sampling {
    /// The sampling of run `index`: the three kinds in turn.
    pub fn of_run(index: u64) -> Self {
        match index % 3 {
            0 => Sampling::Vertex,
            1 => Sampling::Face,
            _ => Sampling::Uniform,
        }
    }

    /// Fills `out` with a sample of the box.
    pub fn sample(self, rng: &mut Rng, lower: &[f64], upper: &[f64], out: &mut [f64]) {
        let at_bound = |rng: &mut Rng, l: f64, u: f64| {
            let inset = VERTEX_INSET * (u - l);
            if rng.next_u64() & 1 == 0 {
                l + inset
            } else {
                u - inset
            }
        };
        let face = if out.is_empty() { 0 } else { (rng.next_u64() % out.len() as u64) as usize };
        for i in 0..out.len() {
            let (l, u) = (lower[i], upper[i]);
            out[i] = match self {
                Sampling::Vertex => at_bound(rng, l, u),
                Sampling::Face if i == face => at_bound(rng, l, u),
                _ => rng.uniform(l, u),
            };
        }
    }
}

/// The seed of run `index` of a campaign seeded `seed` (independent streams per run).
pub fn run_seed(seed: u64, index: u64) -> u64 {
    let mut rng = Rng::new(seed ^ index.wrapping_mul(0xA076_1D64_78BD_642F));
    rng.next_u64()
}

/// The run indices of shard `shard` (0-based) of `shards` in a campaign of `runs` runs.
pub fn shard_runs(runs: u64, shard: u64, shards: u64) -> Result<impl Iterator<Item = u64>> {
    if shards == 0 || shard >= shards {
        return Err(Error::invalid("--shard", format!("needs i/N with 0 ≤ i < N, got {shard}/{shards}")));
    }
    Ok((shard..runs).step_by(shards as usize))
}

/// The network evaluated in plain floating point into buffers (the simulated truth).
#[derive(Debug, Clone)]
struct NetworkEval {
    net: Network,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl NetworkEval {
    fn new(net: &Network) -> Self {
        let w = net.max_width();
        NetworkEval { net: net.clone(), a: vec![0.0; w], b: vec![0.0; w] }
    }

    /// f(z) into `out` (the network's outputs), float32 layers in float32 (the command the
    /// plant receives from a float32 controller). Allocation-free.
    fn eval(&mut self, z: &[f64], out: &mut [f64]) {
        self.a[..z.len()].copy_from_slice(z);
        for (layer, precision) in self.net.layers().iter().zip(self.net.layer_precisions()) {
            for i in 0..layer.outputs {
                let row = &layer.weights[i * layer.inputs..(i + 1) * layer.inputs];
                self.b[i] = if *precision == Precision::F32 {
                    let mut s = layer.bias[i] as f32;
                    for (w, x) in row.iter().zip(&self.a[..layer.inputs]) {
                        s += *w as f32 * *x as f32;
                    }
                    layer.activation.eval_f32(s) as f64
                } else {
                    let mut s = layer.bias[i];
                    for (w, x) in row.iter().zip(&self.a[..layer.inputs]) {
                        s += w * x;
                    }
                    layer.activation.eval(s)
                };
            }
            std::mem::swap(&mut self.a, &mut self.b);
        }
        out.copy_from_slice(&self.a[..out.len()]);
    }
}

/// The true plant x⁺ = A x + B a + E d + w and its measurement y = C x + v of a model, in
/// plain floating point (the simulated truth), with its network as the controller; every
/// method is allocation-free.
#[derive(Debug, Clone)]
pub struct Plant {
    n: usize,
    p: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    e: Vec<f64>,
    h_y: Vec<f64>,
    h_u: Vec<f64>,
    h0: Vec<f64>,
    clip: Option<(f64, f64)>,
    net: NetworkEval,
    z: Vec<f64>,
    next: Vec<f64>,
}

impl Plant {
    /// The plant of `model`.
    pub fn new(model: &Model) -> Self {
        let cp = &model.coupling;
        Plant {
            n: model.n(),
            p: model.p(),
            a: row_major(&model.a),
            b: row_major(&cp.b),
            c: row_major(&model.c),
            e: row_major(&model.e),
            h_y: row_major(&cp.input_from_y),
            h_u: row_major(&cp.input_from_u),
            h0: cp.input_offset.clone(),
            clip: cp.output_clip,
            net: NetworkEval::new(&cp.network),
            z: vec![0.0; cp.network.inputs()],
            next: vec![0.0; model.n()],
        }
    }

    /// y = C x + v into `y` (p entries).
    pub fn output(&self, x: &[f64], v: &[f64], y: &mut [f64]) {
        for i in 0..self.p {
            y[i] = (0..self.n).map(|j| self.c[i * self.n + j] * x[j]).sum::<f64>() + v[i];
        }
    }

    /// The network's clipped output at measurement y and known input u into `out` (one entry
    /// per network output).
    pub fn command(&mut self, y: &[f64], u: &[f64], out: &mut [f64]) {
        let (k, p, m) = (self.z.len(), self.p, u.len());
        for i in 0..k {
            let from_y: f64 = (0..p).map(|j| self.h_y[i * p + j] * y[j]).sum();
            let from_u: f64 = (0..m).map(|j| self.h_u[i * m + j] * u[j]).sum();
            self.z[i] = from_y + from_u + self.h0[i];
        }
        self.net.eval(&self.z, out);
        if let Some((lo, hi)) = self.clip {
            out.iter_mut().for_each(|v| *v = v.clamp(lo, hi));
        }
    }

    /// x ← A x + B a + E d + w (a: one entry per network output, d: per column of E).
    pub fn advance(&mut self, x: &mut [f64], applied: &[f64], d: &[f64], w: &[f64]) {
        let (n, outs, q) = (self.n, applied.len(), d.len());
        for i in 0..n {
            let mut s = w[i];
            for j in 0..n {
                s += self.a[i * n + j] * x[j];
            }
            for j in 0..outs {
                s += self.b[i * outs + j] * applied[j];
            }
            for j in 0..q {
                s += self.e[i * q + j] * d[j];
            }
            self.next[i] = s;
        }
        x.copy_from_slice(&self.next);
    }
}

/// The outcome of one or many containment runs (JSON keys of `boundwatch campaign`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContainmentSummary {
    /// Runs summed.
    pub runs: u64,
    /// Steps summed.
    pub steps: u64,
    /// Steps × states where the truth left the observer's interval (must be 0).
    pub violations: u64,
    /// Steps × channels flagged faulty although no fault was injected (must be 0).
    pub false_alarms: u64,
    /// The smallest distance of the truth to its interval's nearest bound (≥ 0 when contained).
    pub worst_margin: f64,
}

impl Default for ContainmentSummary {
    fn default() -> Self {
        ContainmentSummary { runs: 0, steps: 0, violations: 0, false_alarms: 0, worst_margin: f64::INFINITY }
    }
}

impl ContainmentSummary {
    /// The summary of two disjoint sets of runs.
    pub fn merge(mut self, other: &ContainmentSummary) -> Self {
        self.runs += other.runs;
        self.steps += other.steps;
        self.violations += other.violations;
        self.false_alarms += other.false_alarms;
        self.worst_margin = self.worst_margin.min(other.worst_margin);
        self
    }
}

/// Containment runs of a system file's plant (one runner per thread; runs reuse its buffers).
#[derive(Debug, Clone)]
pub struct ContainmentRunner {
    observer: Observer,
    plant: Plant,
    x0: BoxBounds,
    u: BoxBounds,
    w: BoxBounds,
    v: BoxBounds,
    d: BoxBounds,
    x: Vec<f64>,
    y: Vec<f64>,
    uk: Vec<f64>,
    wk: Vec<f64>,
    vk: Vec<f64>,
    dk: Vec<f64>,
    command: Vec<f64>,
}

impl ContainmentRunner {
    /// A runner for `model` with a verified `gain`.
    pub fn new(model: &Model, gain: &Gain, options: ObserverOptions) -> Result<Self> {
        let b = &model.bounds;
        Ok(ContainmentRunner {
            observer: Observer::new(model, gain, options)?,
            plant: Plant::new(model),
            x0: b.x0.clone(),
            u: b.u.clone(),
            w: b.w.clone(),
            v: b.v.clone(),
            d: b.d.clone(),
            x: vec![0.0; model.n()],
            y: vec![0.0; model.p()],
            uk: vec![0.0; model.m()],
            wk: vec![0.0; model.n()],
            vk: vec![0.0; model.p()],
            dk: vec![0.0; model.e.ncols()],
            command: vec![0.0; model.coupling.network.outputs()],
        })
    }

    /// Run `index` of a campaign seeded `seed`: `steps` steps from a random x\[0\] in the x0
    /// box, with the run's [`Sampling`] for x\[0\], w, v, d and u (the observer knows u).
    pub fn run(&mut self, seed: u64, index: u64, steps: u64) -> Result<ContainmentSummary> {
        let sampling = Sampling::of_run(index);
        let mut rng = Rng::new(run_seed(seed, index));
        self.observer.reset();
        sampling.sample(&mut rng, &self.x0.lower, &self.x0.upper, &mut self.x);
        let mut out = ContainmentSummary { runs: 1, steps, ..Default::default() };
        for _ in 0..steps {
            sampling.sample(&mut rng, &self.v.lower, &self.v.upper, &mut self.vk);
            sampling.sample(&mut rng, &self.u.lower, &self.u.upper, &mut self.uk);
            sampling.sample(&mut rng, &self.w.lower, &self.w.upper, &mut self.wk);
            sampling.sample(&mut rng, &self.d.lower, &self.d.upper, &mut self.dk);
            self.plant.output(&self.x, &self.vk, &mut self.y);
            let step = self.observer.step(&self.y, &self.uk, &self.uk)?;
            for i in 0..self.x.len() {
                let margin = (self.x[i] - step.x().lower()[i]).min(step.x().upper()[i] - self.x[i]);
                out.worst_margin = out.worst_margin.min(margin);
                out.violations += u64::from(margin < 0.0 || margin.is_nan());
            }
            out.false_alarms += step.faults().iter().filter(|f| **f).count() as u64;
            self.plant.command(&self.y, &self.uk, &mut self.command);
            self.plant.advance(&mut self.x, &self.command, &self.dk, &self.wk);
        }
        Ok(out)
    }
}

/// The margin of the true state x (output y) to a constraint: ≥ 0 iff it holds.
pub fn constraint_margin(c: &Constraint, x: &[f64], y: &[f64]) -> f64 {
    match &c.kind {
        ConstraintKind::State { state, lower, upper } => (x[*state] - lower).min(upper - x[*state]),
        ConstraintKind::Output { output, lower, upper } => (y[*output] - lower).min(upper - y[*output]),
        ConstraintKind::Linear { c, d } => c.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() - d,
    }
}

/// A random system for `--random n,p` campaigns (seeded, reproducible): A ≥ 0 with row sums
/// ≤ 0.9 (so ρ(A) < 1), C the first p rows of a random non-negative matrix plus the identity,
/// a random 1-hidden-layer tanh network reading y, and boxes for x\[0\], w and v. The gain is
/// Theorem 4's when the design succeeds, else L = 0 (A ≥ 0 and ρ(A) < 1 make it valid); both
/// are verified like every gain.
pub fn random_system(n: usize, p: usize, seed: u64) -> Result<(Model, Gain)> {
    use crate::network::{Activation, Layer};
    use crate::system::{Bounds, Coupling};
    use nalgebra::DMatrix;
    if n == 0 || p == 0 || p > n || n > 200 {
        return Err(Error::invalid("--random", format!("needs 1 ≤ p ≤ n ≤ 200, got n = {n}, p = {p}")));
    }
    let mut rng = Rng::new(seed);
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform(0.0, 1.0));
    for i in 0..n {
        let row: f64 = a.row(i).sum();
        let target = rng.uniform(0.5, 0.9);
        a.row_mut(i).iter_mut().for_each(|v| *v *= target / row);
    }
    let c = DMatrix::from_fn(p, n, |i, j| if i == j { 1.0 } else { 0.2 * rng.uniform(0.0, 1.0) });
    let hidden = 4;
    let w1 = (0..hidden * p).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let b1 = (0..hidden).map(|_| rng.uniform(-0.5, 0.5)).collect();
    let w2 = (0..hidden).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let net = Network::new(vec![
        Layer::new(w1, b1, p, Activation::Tanh, "random.hidden")?,
        Layer::new(w2, vec![0.0], hidden, Activation::Linear, "random.output")?,
    ])?;
    let coupling = Coupling::reading_measurement(net, DMatrix::from_fn(n, 1, |_, _| rng.uniform(-0.1, 0.1)));
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, n),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(0.01, n),
        v: BoxBounds::symmetric(0.01, p),
        d: BoxBounds::symmetric(0.0, 0),
    };
    let model = Model::new(a, c, DMatrix::zeros(n, 0), 1.0, coupling, bounds)?;
    let gain = match crate::design::design(&model, &crate::design::DesignMethod::Hinf(Default::default())) {
        Ok(g) => g,
        Err(_) => Gain::verify(&model, DMatrix::zeros(n, p))?,
    };
    Ok((model, gain))
}
