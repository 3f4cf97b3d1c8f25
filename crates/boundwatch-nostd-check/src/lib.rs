//! A firmware-shaped use of boundwatch without std: everything is built from matrices in code
//! (no file, no design solver), then the step path runs on a simulated plant.
//!
//! [`run`] builds the plant of the paper's numerical example (A, C = I, B = ts·I, a 3–5–2 tanh
//! network on [y; u] with an actuator clip) as a [`Model`], verifies a fixed gain
//! ([`Gain::verify`]), and builds the interval observer, the set-membership estimator, the bank
//! of observers for single sensor faults, the monitor, the shield, and CROWN's bounds of a
//! relu controller ([`relu_network`]). It
//! then runs two loops on a simulated truth whose disturbances and noise sit on the vertices of
//! their boxes: the network drives the plant (observer, estimator, bank, monitor), and the
//! shield decides each command (an observer that knows the applied command). Every step's
//! intervals are checked to contain the truth, the heap is never touched inside a step (counted
//! by the caller's allocator), and each step writes one line of exact bits: the no_std binary
//! and the std build ([`run`] in `examples/with_std.rs`) must write the same lines.

#![no_std]
#![deny(missing_docs)]

extern crate alloc;

use alloc::vec;
use alloc::vec::Vec;
use boundwatch::bounds::{BoundMethod, NetworkBounds};
use boundwatch::design::Gain;
use boundwatch::interval::Intervals;
use boundwatch::monitor::{Constraint, ConstraintKind, Monitor, Verdict};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::observer::bank::{Bank, FaultModel, GainOrigin, Hypothesis};
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::observer::{Estimator, Observer, ObserverOptions};
use boundwatch::shield::{Backup, Shield, ShieldSpec};
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model, NetworkInput};
use core::fmt::{self, Write};
use nalgebra::DMatrix;

/// Steps of each loop.
pub const STEPS: usize = 200;

/// Why a run failed.
#[derive(Debug)]
pub enum Failure {
    /// The library refused an input (construction or a step).
    Library(boundwatch::Error),
    /// An interval missed the simulated truth (a soundness failure).
    Unsound {
        /// The loop ("monitor" or "shield").
        phase: &'static str,
        /// The step.
        step: usize,
        /// The estimate that missed it.
        what: &'static str,
    },
    /// A step call allocated.
    Allocated {
        /// The loop.
        phase: &'static str,
        /// The step.
        step: usize,
        /// The call.
        call: &'static str,
        /// Allocations counted.
        count: usize,
    },
    /// The output could not be written.
    Write,
}

impl From<boundwatch::Error> for Failure {
    fn from(e: boundwatch::Error) -> Self {
        Failure::Library(e)
    }
}

impl From<boundwatch::check::InputError> for Failure {
    fn from(e: boundwatch::check::InputError) -> Self {
        Failure::Library(e.into())
    }
}

impl From<boundwatch::design::Failure> for Failure {
    fn from(e: boundwatch::design::Failure) -> Self {
        Failure::Library(e.into())
    }
}

impl From<fmt::Error> for Failure {
    fn from(_: fmt::Error) -> Self {
        Failure::Write
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Library(e) => write!(f, "boundwatch: {e}"),
            Failure::Unsound { phase, step, what } => write!(f, "{phase} step {step}: {what} misses the truth"),
            Failure::Allocated { phase, step, call, count } => {
                write!(f, "{phase} step {step}: {call} made {count} allocations")
            }
            Failure::Write => f.write_str("the output could not be written"),
        }
    }
}

/// What a successful run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Steps run (both loops).
    pub steps: usize,
    /// Steps whose candidate the shield accepted.
    pub accepted: usize,
    /// Allocations during construction (counted by the caller's counter).
    pub construction_allocations: usize,
}

/// The plant: the numerical example's A and C, B = ts·I, the network clipped to [−2, 2].
pub fn model() -> Result<Model, boundwatch::Error> {
    let ts = 0.05;
    // 3 inputs (y1, y2, u) → 5 tanh → 2 linear outputs; weights fixed, of mixed signs
    let hidden = Layer::new(
        vec![
            0.8, -0.3, 0.05, //
            -0.4, 0.9, -0.02, //
            0.25, 0.6, 0.1, //
            -0.7, -0.2, 0.03, //
            0.5, -0.5, -0.08,
        ],
        vec![0.1, -0.05, 0.0, 0.2, -0.1],
        3,
        Activation::Tanh,
        "layers[0]",
    )?;
    let output = Layer::new(
        vec![
            -1.2, 0.4, 0.3, 0.9, -0.6, //
            0.5, -1.1, 0.7, -0.3, 0.8,
        ],
        vec![0.0, 0.05],
        5,
        Activation::Linear,
        "layers[1]",
    )?;
    let network = Network::new(vec![hidden, output])?;
    let coupling = Coupling {
        network,
        input_from_y: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        input_from_u: DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]),
        input_offset: vec![0.0; 3],
        b: DMatrix::from_row_slice(2, 2, &[ts, 0.0, 0.0, ts]),
        output_clip: Some((-2.0, 2.0)),
        source: NetworkInput::StateInterval,
    };
    let bounds = Bounds {
        x0: BoxBounds::new(vec![-0.6, -0.6], vec![0.6, 0.6], 2, "bounds.x0")?,
        u: BoxBounds::new(vec![-10.0], vec![10.0], 1, "bounds.u")?,
        w: BoxBounds::new(vec![-0.1, -0.1], vec![0.1, 0.1], 2, "bounds.w")?,
        v: BoxBounds::new(vec![-0.01, -0.01], vec![0.01, 0.01], 2, "bounds.v")?,
        d: BoxBounds::new(Vec::new(), Vec::new(), 0, "bounds.d")?,
    };
    Ok(Model::new(
        DMatrix::from_row_slice(2, 2, &[0.9, 0.05, 0.15, 0.75]),
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 0),
        ts,
        coupling,
        bounds,
    )?)
}

/// A second controller for CROWN alone: 3 inputs → 6 relu → 4 leaky relu → 2 linear outputs.
///
/// (The observer bounds the tanh network by interval propagation: CROWN's tangent points on
/// tanh come from the platform's tanh with std and from libm without, which may differ by an
/// ulp; the relu lines are exact arithmetic, so these bounds are the same bits in both builds.)
pub fn relu_network() -> Result<Network, boundwatch::Error> {
    let first = Layer::new(
        vec![
            0.9, -0.4, 0.02, //
            -0.6, 0.8, 0.05, //
            0.3, 0.3, -0.04, //
            -0.2, -0.9, 0.01, //
            0.7, 0.1, 0.03, //
            -0.5, 0.6, -0.02,
        ],
        vec![0.05, -0.1, 0.0, 0.1, -0.05, 0.02],
        3,
        Activation::Relu,
        "relu.layers[0]",
    )?;
    let second = Layer::new(
        vec![
            0.5, -0.3, 0.8, -0.2, 0.4, 0.1, //
            -0.7, 0.6, 0.2, 0.5, -0.1, 0.3, //
            0.2, 0.4, -0.6, 0.3, 0.7, -0.5, //
            0.1, -0.2, 0.3, -0.8, 0.2, 0.6,
        ],
        vec![0.0, 0.1, -0.05, 0.02],
        6,
        Activation::LeakyRelu { slope: 0.1 },
        "relu.layers[1]",
    )?;
    let out = Layer::new(
        vec![1.1, -0.4, 0.6, -0.9, -0.3, 0.8, 0.5, 0.7],
        vec![0.0, -0.02],
        4,
        Activation::Linear,
        "relu.layers[2]",
    )?;
    Ok(Network::new(vec![first, second, out])?)
}

/// A gain with the given diagonal (C = I), verified on `model`: A − L C ≥ 0 and Schur stable.
fn diagonal_gain(model: &Model, l1: f64, l2: f64) -> Result<Gain, boundwatch::Error> {
    Ok(Gain::verify(model, DMatrix::from_row_slice(2, 2, &[l1, 0.0, 0.0, l2]))?)
}

/// The safety constraints the monitor and the shield check.
fn safety() -> Vec<Constraint> {
    vec![
        Constraint { name: "x1".into(), kind: ConstraintKind::State { state: 0, lower: -3.0, upper: 3.0 } },
        Constraint { name: "y2".into(), kind: ConstraintKind::Output { output: 1, lower: -3.0, upper: 3.0 } },
        Constraint { name: "sum".into(), kind: ConstraintKind::Linear { c: vec![1.0, 1.0], d: -4.0 } },
    ]
}

/// What the shield enforces: |x1| ≤ 0.8, which the disturbances can break.
fn shield_safety() -> Vec<Constraint> {
    vec![Constraint { name: "x1".into(), kind: ConstraintKind::State { state: 0, lower: -0.8, upper: 0.8 } }]
}

/// The shield: backup command 0, terminal box |x1| ≤ 0.7, |x2| ≤ 1, horizon 20 steps.
fn shield_spec() -> ShieldSpec {
    let state = |name: &str, state, bound: f64| Constraint {
        name: name.into(),
        kind: ConstraintKind::State { state, lower: -bound, upper: bound },
    };
    ShieldSpec {
        horizon: 20,
        enforce: Vec::new(),
        backup: Backup::Constant { command: vec![0.0, 0.0] },
        terminal: vec![state("t1", 0, 0.7), state("t2", 1, 1.0)],
        invariants: Vec::new(),
    }
}

/// The signals at step t: w and v on vertices of their boxes, u across its range.
fn signals(t: usize) -> ([f64; 2], [f64; 2], [f64; 1]) {
    let sign = |bit: usize| if (t >> bit) & 1 == 0 { 1.0 } else { -1.0 };
    // w holds each vertex for 64 steps, long enough to push x1 out of the shield's set
    let w = [0.1 * sign(6), 0.1 * sign(6) * sign(2)];
    let v = [0.01 * sign(0), 0.01 * sign(1)];
    let u = [10.0 * ((t % 9) as f64 / 4.0 - 1.0)];
    (w, v, u)
}

/// True when every x_i lies in its interval.
fn contains(x: &[f64], box_: Intervals<'_>) -> bool {
    x.iter().zip(box_.iter()).all(|(v, (l, u))| l <= *v && *v <= u)
}

/// Writes the exact bits of an interval vector.
fn write_bits(out: &mut dyn Write, box_: Intervals<'_>) -> fmt::Result {
    for (l, u) in box_.iter() {
        write!(out, " {:016x}:{:016x}", l.to_bits(), u.to_bits())?;
    }
    Ok(())
}

fn verdict_char(v: Verdict) -> char {
    match v {
        Verdict::Safe => 'S',
        Verdict::Unknown => 'U',
        Verdict::Unsafe => 'X',
    }
}

/// x⁺ = A x + B a + w (plain floating point: the simulated truth).
fn advance(model: &Model, x: &[f64; 2], a: &[f64], w: &[f64; 2]) -> [f64; 2] {
    let b = &model.coupling.b;
    let mut next = [0.0; 2];
    for i in 0..2 {
        let ax = model.a[(i, 0)] * x[0] + model.a[(i, 1)] * x[1];
        next[i] = ax + b[(i, 0)] * a[0] + b[(i, 1)] * a[1] + w[i];
    }
    next
}

/// Builds everything from matrices, runs both loops and writes one line per step to `out`.
///
/// `allocations` returns the number of heap allocations so far (the caller's allocator counts
/// them; a constant is allowed, and then nothing is checked): a step that allocates fails.
pub fn run(out: &mut dyn Write, allocations: &dyn Fn() -> usize) -> Result<Summary, Failure> {
    let start = allocations();
    let model = model()?;
    let nominal = diagonal_gain(&model, 0.4, 0.3)?;
    let options = ObserverOptions {
        refine_with_measurement: true,
        bound_method: BoundMethod::Ibp,
        estimator: Estimator::Interval,
    };
    let mut observer = Observer::new(&model, &nominal, options)?;
    let mut estimator =
        SetMember::new(&model, None, SetMemberOptions { generators: 8, bound_method: BoundMethod::Ibp })?;
    // single sensor faults: the nominal member, then one member ignoring each channel
    let faults = FaultModel::default();
    let member = |units: Vec<usize>, gain: Gain, origin| Hypothesis { channels: units.clone(), units, gain, origin };
    let hypotheses = vec![
        member(Vec::new(), nominal.clone(), GainOrigin::Nominal),
        member(vec![0], diagonal_gain(&model, 0.0, 0.3)?, GainOrigin::Designed),
        member(vec![1], diagonal_gain(&model, 0.4, 0.0)?, GainOrigin::Designed),
    ];
    let mut bank = Bank::new(&model, hypotheses, options, &faults)?;
    let safety = safety();
    let mut monitor = Monitor::new(safety.clone(), 2, 2)?;
    let mut shield = Shield::new(&model, &shield_safety(), &shield_spec())?;
    let mut shielded = Observer::new(&model, &nominal, ObserverOptions::default())?;
    let relu = relu_network()?;
    let mut crown = NetworkBounds::new(&relu, BoundMethod::Crown);
    let construction_allocations = allocations() - start;
    let (u_lower, u_upper) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());

    // the network drives the plant
    let mut x = [0.5, -0.4];
    for t in 0..STEPS {
        let (w, v, u) = signals(t);
        let y = [x[0] + v[0], x[1] + v[1]];
        let command = model.network_output(&y, &u);
        // CROWN on the relu controller over a box around (y, u), and its value at the point
        let z = [y[0], y[1], u[0]];
        let z_lower = [z[0] - 0.05, z[1] - 0.05, z[2] - 0.5];
        let z_upper = [z[0] + 0.05, z[1] + 0.05, z[2] + 0.5];
        let relu_value = relu.eval(&z);
        let (mut relu_lower, mut relu_upper) = ([0.0; 2], [0.0; 2]);
        let mut counted = allocations();
        let mut none_since = |call| {
            let (now, before) = (allocations(), counted);
            counted = now;
            match now - before {
                0 => Ok(()),
                count => Err(Failure::Allocated { phase: "monitor", step: t, call, count }),
            }
        };
        let step = observer.step(&y, &u_lower, &u_upper)?;
        none_since("Observer::step")?;
        monitor.evaluate(&step)?;
        none_since("Monitor::evaluate")?;
        let sm = estimator.step(&y, &u_lower, &u_upper)?;
        none_since("SetMember::step")?;
        let (sm_x, sm_pred) = (sm.x(), sm.x_pred());
        let banked = bank.step(&y, &u_lower, &u_upper)?;
        none_since("Bank::step")?;
        crown.bound(&z_lower, &z_upper, &mut relu_lower, &mut relu_upper);
        none_since("NetworkBounds::bound (CROWN)")?;
        let relu_box = Intervals::new("relu", &relu_lower, &relu_upper)?;
        let next = advance(&model, &x, &command, &w);
        let checks = [
            (contains(&x, step.x()), "the observer's x[t]"),
            (contains(&next, step.x_pred()), "the observer's x[t+1]"),
            (contains(&x, sm_x), "the set-membership x[t]"),
            (contains(&next, sm_pred), "the set-membership x[t+1]"),
            (contains(&x, banked.tolerant.x()), "the bank's tolerant x[t]"),
            (contains(&x, banked.nominal.x()), "the bank's nominal x[t]"),
            (contains(&relu_value, relu_box), "CROWN's bounds of the relu controller"),
        ];
        if let Some((_, what)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(Failure::Unsound { phase: "monitor", step: t, what });
        }
        write!(out, "monitor {t}")?;
        write_bits(out, step.x())?;
        write_bits(out, step.x_pred())?;
        write_bits(out, sm_x)?;
        write_bits(out, banked.tolerant.x())?;
        write_bits(out, relu_box)?;
        let report = monitor.report();
        out.write_char(' ')?;
        for (&now, &predicted) in report.now.iter().zip(&report.predicted) {
            out.write_char(verdict_char(now))?;
            out.write_char(verdict_char(predicted))?;
        }
        let flag = |b: &bool| if *b { '1' } else { '0' };
        out.write_char(' ')?;
        for f in report.faults.iter().chain(banked.faults).chain(banked.standing) {
            out.write_char(flag(f))?;
        }
        out.write_char('\n')?;
        x = next;
    }

    // the shield decides every command from the interval of x[t] held before y[t]
    let mut x = [0.5, -0.4];
    let mut accepted = 0;
    let (mut x_lower, mut x_upper) = ([0.0; 2], [0.0; 2]);
    for t in 0..STEPS {
        let (w, v, u) = signals(t);
        let y = [x[0] + v[0], x[1] + v[1]];
        let candidate = model.network_output(&y, &u);
        let mut counted = allocations();
        let mut none_since = |call| {
            let (now, before) = (allocations(), counted);
            counted = now;
            match now - before {
                0 => Ok(()),
                count => Err(Failure::Allocated { phase: "shield", step: t, call, count }),
            }
        };
        let held = shielded.state();
        x_lower.copy_from_slice(held.lower());
        x_upper.copy_from_slice(held.upper());
        if !contains(&x, held) {
            return Err(Failure::Unsound { phase: "shield", step: t, what: "the interval held before y[t]" });
        }
        let decision = shield.decide(&x_lower, &x_upper, &candidate)?;
        none_since("Shield::decide")?;
        let mut command = [0.0; 2];
        command.copy_from_slice(decision.command);
        let (accept, certified, steps_to_terminal) = (decision.accept, decision.certified, decision.steps_to_terminal);
        let step = shielded.step_with_applied_output(&y, &u_lower, &u_upper, &command)?;
        none_since("Observer::step_with_applied_output")?;
        let next = advance(&model, &x, &command, &w);
        if !contains(&x, step.x()) || !contains(&next, step.x_pred()) {
            return Err(Failure::Unsound { phase: "shield", step: t, what: "the observer with the applied command" });
        }
        accepted += usize::from(accept);
        write!(
            out,
            "shield {t} {} {} {steps_to_terminal} {:016x} {:016x}",
            u8::from(accept),
            u8::from(certified),
            command[0].to_bits(),
            command[1].to_bits()
        )?;
        write_bits(out, step.x())?;
        out.write_char('\n')?;
        x = next;
    }
    Ok(Summary { steps: 2 * STEPS, accepted, construction_allocations })
}
