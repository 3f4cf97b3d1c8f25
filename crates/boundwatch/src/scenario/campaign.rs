//! Validation campaigns: many independent random closed-loop runs, each a pure function of
//! (settings, run index), so that a campaign shards by run index across threads or processes.
//!
//! - [`ContainmentRunner`]: a system file's plant with disturbances, noise and initial states
//!   at the vertices of their boxes, on one face of them, or uniform; counts steps where the
//!   truth leaves the observer's interval (must be 0) and fault flags (false alarms, must be
//!   0: the runs are fault-free).
//! - [`AccShieldRunner`]: the ACC with randomised lead profiles (stop-and-go, hard braking to
//!   a stop at random times, small recoverable initial gaps, noise at its bounds), the ego
//!   driven by the controller without assurance, with the paper's rule, or with the
//!   [`Shield`]; counts steps where the true state leaves an enforced constraint.
//!
//! The simulated truth is computed in floating point; its rounding acts like extra
//! disturbance, so "vertex" samples are taken 10⁻⁴ of the box width inside the box (the same
//! device as the property tests), which covers it for states up to ~10⁶ in magnitude.

use super::acc::{check_model, measured_state_box, Assurance, LeadGuard, A_MAX, A_MIN, GAP_ROW, H_SAFE, P_E, P_L, V_L};
use super::Rng;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::Intervals;
use crate::monitor::{linear_range, Constraint, ConstraintKind, Verdict};
use crate::network::{Network, Precision};
use crate::observer::{Observer, ObserverOptions};
use crate::shield::{Shield, ShieldSpec};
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

/// The true plant x⁺ = A x + B a + E d + w and its measurement y = C x + v, in buffers.
#[derive(Debug, Clone)]
struct Plant {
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
    fn new(model: &Model) -> Self {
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

    fn output(&self, x: &[f64], v: &[f64], y: &mut [f64]) {
        for i in 0..self.p {
            y[i] = (0..self.n).map(|j| self.c[i * self.n + j] * x[j]).sum::<f64>() + v[i];
        }
    }

    /// The network's clipped output at measurement y and known input u.
    fn command(&mut self, y: &[f64], u: &[f64], out: &mut [f64]) {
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

    /// x ← A x + B a + E d + w.
    fn advance(&mut self, x: &mut [f64], applied: &[f64], d: &[f64], w: &[f64]) {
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

/// The outcome of one or many ACC assurance runs (JSON keys of `boundwatch campaign --shield`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShieldSummary {
    /// Runs summed.
    pub runs: u64,
    /// Steps summed.
    pub steps: u64,
    /// Steps where the true state violates an enforced constraint (the gap ≥ h_safe).
    pub safety_violations: u64,
    /// Runs that ended in a collision (gap ≤ 0).
    pub collisions: u64,
    /// Intervention episodes (the backup's, or the rule's braking, taking over).
    pub interventions: u64,
    /// Steps with an intervention.
    pub intervention_steps: u64,
    /// The smallest margin of the true state to an enforced constraint (gap − h_safe).
    pub min_margin: f64,
    /// Steps where the simulated lead broke a declared invariant (must be 0).
    pub invariant_violations: u64,
    /// Steps the shield could not certify (an unrecoverable start; 0 expected).
    pub uncertified_steps: u64,
    /// Steps × states where the truth left the observer's interval (must be 0).
    pub containment_violations: u64,
}

impl Default for ShieldSummary {
    fn default() -> Self {
        ShieldSummary {
            runs: 0,
            steps: 0,
            safety_violations: 0,
            collisions: 0,
            interventions: 0,
            intervention_steps: 0,
            min_margin: f64::INFINITY,
            invariant_violations: 0,
            uncertified_steps: 0,
            containment_violations: 0,
        }
    }
}

impl ShieldSummary {
    /// The summary of two disjoint sets of runs.
    pub fn merge(mut self, other: &ShieldSummary) -> Self {
        self.runs += other.runs;
        self.steps += other.steps;
        self.safety_violations += other.safety_violations;
        self.collisions += other.collisions;
        self.interventions += other.interventions;
        self.intervention_steps += other.intervention_steps;
        self.min_margin = self.min_margin.min(other.min_margin);
        self.invariant_violations += other.invariant_violations;
        self.uncertified_steps += other.uncertified_steps;
        self.containment_violations += other.containment_violations;
        self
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

/// The phases of a randomised lead: what the lead wants to do for how long.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LeadPhase {
    /// A constant command (cruise, speed up, brake).
    Command(f64),
    /// Brake at `command` to a standstill and stay stopped.
    Stop(f64),
}

/// A randomised lead vehicle of the ACC model whose speed never becomes negative (the
/// declared invariant v_l ≥ 0): random phases of what the lead wants, turned into commands by
/// a [`LeadGuard`].
#[derive(Debug, Clone)]
pub struct LeadDriver {
    phase: LeadPhase,
    phase_end: usize,
    guard: LeadGuard,
    ts: f64,
}

impl LeadDriver {
    /// The driver for the ACC `model` (6 states, the lead's command through E).
    pub fn new(model: &Model) -> Self {
        LeadDriver { phase: LeadPhase::Command(0.0), phase_end: 0, guard: LeadGuard::new(model), ts: model.ts }
    }

    /// The lead's command at step k given its speed v and acceleration a.
    pub fn command(&mut self, rng: &mut Rng, k: usize, v: f64, a: f64) -> f64 {
        if k >= self.phase_end {
            let seconds = rng.uniform(1.0, 12.0);
            self.phase_end = k + (seconds / self.ts) as usize + 1;
            self.phase = match rng.next_u64() % 6 {
                0 => LeadPhase::Command(rng.uniform(-0.3, 0.3)),
                1 => LeadPhase::Command(rng.uniform(0.3, A_MAX)),
                2 => LeadPhase::Command(rng.uniform(-2.0, -0.3)),
                3 => LeadPhase::Stop(A_MIN),
                4 => LeadPhase::Stop(rng.uniform(A_MIN, -1.0)),
                _ => LeadPhase::Command(if v < 5.0 { rng.uniform(0.5, A_MAX) } else { 0.0 }),
            };
        }
        let wish = match self.phase {
            LeadPhase::Command(d) => d,
            LeadPhase::Stop(d) => d,
        };
        self.guard.command(wish, v, a)
    }
}

/// ACC runs with randomised leads, with or without assurance (one runner per thread).
#[derive(Debug, Clone)]
pub struct AccShieldRunner {
    model: Model,
    gain: Gain,
    options: ObserverOptions,
    observer: Observer,
    shield: Shield,
    plant: Plant,
    lead: LeadDriver,
    invariants: Vec<Constraint>,
    x: Vec<f64>,
    y: Vec<f64>,
    vk: Vec<f64>,
    wk: Vec<f64>,
    x_lo: Vec<f64>,
    x_hi: Vec<f64>,
    command: Vec<f64>,
}

impl AccShieldRunner {
    /// A runner for the ACC `model` (6 states, C = I, one lead input, one command) with the
    /// shield of `spec` over `safety`.
    pub fn new(
        model: &Model,
        gain: &Gain,
        options: ObserverOptions,
        safety: &[Constraint],
        spec: &ShieldSpec,
    ) -> Result<Self> {
        check_model(model)?;
        Ok(AccShieldRunner {
            observer: Observer::new(model, gain, options)?,
            shield: Shield::new(model, safety, spec)?,
            plant: Plant::new(model),
            lead: LeadDriver::new(model),
            invariants: spec.invariants.clone(),
            model: model.clone(),
            gain: gain.clone(),
            options,
            x: vec![0.0; 6],
            y: vec![0.0; 6],
            vk: vec![0.0; 6],
            wk: vec![0.0; 6],
            x_lo: vec![0.0; 6],
            x_hi: vec![0.0; 6],
            command: vec![0.0; 1],
        })
    }

    /// The shield (for its enforced constraints).
    pub fn shield(&self) -> &Shield {
        &self.shield
    }

    /// The sound box of x[t] ([`measured_state_box`]) into x_lo/x_hi.
    fn state_box(&mut self) {
        measured_state_box(self.observer.state(), &self.y, &self.model.bounds.v, &mut self.x_lo, &mut self.x_hi);
    }

    /// A random initial state with a small gap that the backup can recover from: speeds in
    /// [5, 30] m/s, accelerations near 0, the gap grown from h_safe until recoverable.
    fn initial_state(&mut self, rng: &mut Rng, sampling: Sampling) -> Result<()> {
        let (v_l, v_e) = (rng.uniform(5.0, 30.0), rng.uniform(5.0, 30.0));
        let mut gap = H_SAFE + rng.uniform(0.5, 15.0);
        let (a_l, a_e) = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        let r = 0.01;
        loop {
            self.x.copy_from_slice(&[gap, v_l, a_l, 0.0, v_e, a_e]);
            let lower: Vec<f64> = self.x.iter().map(|v| v - r).collect();
            let upper: Vec<f64> = self.x.iter().map(|v| v + r).collect();
            if self.shield.recoverable(&lower, &upper)? || gap > 500.0 {
                // the observer starts from this box (a model whose x0 bound it is)
                let mut model = self.model.clone();
                model.bounds.x0 = BoxBounds { lower, upper };
                self.observer = Observer::new(&model, &self.gain, self.options)?;
                // the truth anywhere in the initial box, by the run's sampling
                let mut offset = [0.0; 6];
                sampling.sample(rng, &[-r; 6], &[r; 6], &mut offset);
                self.x.iter_mut().zip(offset).for_each(|(x, o)| *x += o);
                return Ok(());
            }
            gap += 1.0;
        }
    }

    /// Run `index` of a campaign seeded `seed`: `steps` steps of the closed loop.
    pub fn run(&mut self, seed: u64, index: u64, steps: u64, assurance: Assurance) -> Result<ShieldSummary> {
        let sampling = Sampling::of_run(index);
        let mut rng = Rng::new(run_seed(seed, index));
        self.shield.reset();
        self.lead = LeadDriver::new(&self.model);
        self.initial_state(&mut rng, sampling)?;
        let u = self.model.bounds.u.lower.clone();
        let (v_box, w_box) = (self.model.bounds.v.clone(), self.model.bounds.w.clone());
        let mut out = ShieldSummary { runs: 1, ..Default::default() };
        let (mut intervening, mut alert) = (false, false);
        for k in 0..steps {
            out.steps += 1;
            sampling.sample(&mut rng, &v_box.lower, &v_box.upper, &mut self.vk);
            self.plant.output(&self.x, &self.vk, &mut self.y);
            self.plant.command(&self.y, &u, &mut self.command);
            let mut intervene = false;
            match assurance {
                Assurance::None => {}
                Assurance::PaperRule => {
                    if alert {
                        self.command[0] = A_MIN;
                        intervene = true;
                    }
                }
                Assurance::Shield => {
                    self.state_box();
                    let decision = self.shield.decide(&self.x_lo, &self.x_hi, &self.command)?;
                    intervene = !decision.accept;
                    out.uncertified_steps += u64::from(!decision.certified);
                    self.command[0] = decision.command[0];
                }
            }
            out.interventions += u64::from(intervene && !intervening);
            out.intervention_steps += u64::from(intervene);
            intervening = intervene;
            let step = self.observer.step_with_applied_output(&self.y, &u, &u, &self.command)?;
            out.containment_violations += super::count_outside(&self.x, step.x().lower(), step.x().upper()) as u64;
            let (h_pred, _) = linear_range(&GAP_ROW, step.x_pred());
            alert = h_pred <= H_SAFE;
            // the truth against the enforced constraints and the declared invariants
            let margin = self
                .shield
                .enforced()
                .iter()
                .map(|c| constraint_margin(c, &self.x, &self.y))
                .fold(f64::INFINITY, f64::min);
            out.min_margin = out.min_margin.min(margin);
            out.safety_violations += u64::from(margin < 0.0);
            out.invariant_violations += u64::from(self.invariants.iter().any(|c| {
                c.verdict(Intervals::from_parts(&self.x, &self.x), Intervals::from_parts(&self.y, &self.y))
                    != Verdict::Safe
            }));
            if self.x[P_L] - self.x[P_E] <= 0.0 {
                out.collisions += 1;
                break;
            }
            let lead = self.lead.command(&mut rng, k as usize, self.x[V_L], self.x[V_L + 1]);
            sampling.sample(&mut rng, &w_box.lower, &w_box.upper, &mut self.wk);
            let applied = [self.command[0]];
            self.plant.advance(&mut self.x, &applied, &[lead], &self.wk);
        }
        Ok(out)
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
