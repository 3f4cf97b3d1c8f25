//! The bank of observers (fault-tolerant intervals and isolation): property tests over random
//! systems, networks and bounds with injected sensor faults of random size, channel, onset and
//! duration (steps, pulses, slow drifts), plus re-admission, sensor groups and the ACC bank.

// the checks index several vectors by state and channel
#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::config::SystemFile;
use boundwatch::design::{design, spectral_radius, DesignMethod, Gain};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::observer::bank::{design_hypotheses, Bank, FaultModel, GainOrigin, SensorGroup};
use boundwatch::observer::{Estimator, ObserverOptions};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::{observability_rank, Bounds, BoxBounds, Coupling, Model, NetworkInput};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use random::{random_box, sample_in};
use std::path::Path;

/// A random network, weights in [−scale, scale], tanh or ReLU hidden layers.
fn random_network(rng: &mut Rng, inputs: usize, outputs: usize, scale: f64) -> Network {
    let hidden = 1 + (rng.next_u64() % 6) as usize;
    let act = if rng.next_u64().is_multiple_of(2) { Activation::Tanh } else { Activation::Relu };
    let w1 = (0..hidden * inputs).map(|_| rng.uniform(-scale, scale)).collect();
    let b1 = (0..hidden).map(|_| rng.uniform(-scale, scale)).collect();
    let w2 = (0..outputs * hidden).map(|_| rng.uniform(-scale, scale)).collect();
    let b2 = (0..outputs).map(|_| rng.uniform(-scale, scale)).collect();
    Network::new(vec![
        Layer::new(w1, b1, inputs, act, "hidden").unwrap(),
        Layer::new(w2, b2, hidden, Activation::Linear, "out").unwrap(),
    ])
    .unwrap()
}

/// A random plant with non-negative A (so every hypothesis has at least the gain L = 0),
/// often more outputs than states (redundant sensors make isolation possible), and a
/// verified nominal gain.
struct Case {
    model: Model,
    gain: Gain,
    vertices: bool,
}

fn random_case(rng: &mut Rng) -> Option<Case> {
    let n = 1 + (rng.next_u64() % 3) as usize;
    let p = 2 + (rng.next_u64() % (n as u64 + 2)) as usize;
    let m = (rng.next_u64() % 2) as usize;
    let selection = rng.next_u64().is_multiple_of(2);
    let c = DMatrix::from_fn(p, n, |i, j| {
        if selection {
            if j == i % n {
                1.0
            } else {
                0.0
            }
        } else {
            rng.uniform(0.0, 1.0)
        }
    });
    let mut a =
        DMatrix::from_fn(n, n, |_, _| if rng.next_u64().is_multiple_of(3) { 0.0 } else { rng.uniform(0.0, 1.0) });
    let radius = spectral_radius(&a);
    if radius < 1e-3 {
        return None;
    }
    a *= rng.uniform(0.3, 0.97) / radius;
    if observability_rank(&a, &c) < n {
        return None;
    }
    let outs = 1 + (rng.next_u64() % 2) as usize;
    let k = p + m;
    let network = random_network(rng, k, outs, 0.5);
    let source = if rng.next_u64().is_multiple_of(2) { NetworkInput::Measurement } else { NetworkInput::StateInterval };
    let coupling = Coupling {
        network,
        input_from_y: DMatrix::from_fn(k, p, |i, j| if i == j { 1.0 } else { 0.0 }),
        input_from_u: DMatrix::from_fn(k, m, |i, j| if i == p + j { 1.0 } else { 0.0 }),
        input_offset: (0..k).map(|_| rng.uniform(-0.2, 0.2)).collect(),
        b: DMatrix::from_fn(n, outs, |_, _| rng.uniform(-0.1, 0.1)),
        output_clip: rng.next_u64().is_multiple_of(3).then(|| (-0.5, 0.5)),
        source,
    };
    let bounds = Bounds {
        x0: random_box(rng, n, 1.0, 0.5, 0.0),
        u: random_box(rng, m, 1.0, 0.5, 0.0),
        w: random_box(rng, n, 0.02, 0.02, 1e-6),
        v: random_box(rng, p, 0.01, 0.01, 1e-6),
        d: BoxBounds { lower: vec![], upper: vec![] },
    };
    let model = Model::new(a, c, DMatrix::zeros(n, 0), 0.1, coupling, bounds).ok()?;
    let gain = design(&model, &DesignMethod::default()).ok()?;
    if source == NetworkInput::StateInterval && gain.coupled_spectral_radius() >= 1.0 {
        return None;
    }
    Some(Case { model, gain, vertices: rng.next_u64().is_multiple_of(2) })
}

/// A sensor fault on one channel: f(t) added to y during its active samples.
#[derive(Debug, Clone, Copy)]
enum Shape {
    /// A constant offset.
    Step,
    /// A ramp from 0 reaching `size` at the end of each active period: too small to be
    /// detected at first.
    Drift,
}

#[derive(Debug, Clone, Copy)]
struct Fault {
    channel: usize,
    size: f64,
    shape: Shape,
    onset: usize,
    duration: usize,
    /// Active again every `period` samples after onset (0: once).
    period: usize,
}

impl Fault {
    fn random(rng: &mut Rng, channel: usize, steps: usize) -> Fault {
        let sign = if rng.next_u64().is_multiple_of(2) { 1.0 } else { -1.0 };
        let size = sign * 10f64.powf(rng.uniform(-4.0, 1.5));
        let shape = if rng.next_u64().is_multiple_of(2) { Shape::Step } else { Shape::Drift };
        let onset = (rng.next_u64() % (steps as u64 / 2)) as usize;
        let duration = 1 + (rng.next_u64() % (steps as u64 / 2)) as usize;
        let period = if rng.next_u64().is_multiple_of(3) { duration + 1 + (rng.next_u64() % 40) as usize } else { 0 };
        Fault { channel, size, shape, onset, duration, period }
    }

    /// The fault's value at sample t.
    fn value(&self, t: usize) -> f64 {
        if t < self.onset {
            return 0.0;
        }
        let since = if self.period > 0 { (t - self.onset) % self.period } else { t - self.onset };
        if since >= self.duration {
            return 0.0;
        }
        match self.shape {
            Shape::Step => self.size,
            Shape::Drift => self.size * (since + 1) as f64 / self.duration as f64,
        }
    }
}

const STEPS: usize = 300;

/// What a run saw.
#[derive(Default)]
struct Outcome {
    steps: usize,
    /// Samples at which some unit was proven faulty.
    proven: usize,
    /// Samples at which the assumption was reported refuted.
    refuted: usize,
}

/// Runs the bank (its members as `options` say) on `case` with `faults` injected. With
/// `check_tolerant`, asserts at every step that the tolerant interval contains x[t] and
/// x[t+1], that the assumption is never reported refuted, that no unit is proven before one of
/// its channels has been faulty, and that every hypothesis ignoring all the channels faulty so
/// far stands unrefuted with an interval that contains x[t].
fn run_bank(
    case: &Case,
    fault_model: &FaultModel,
    faults: &[Fault],
    seed: u64,
    check_tolerant: bool,
    options: ObserverOptions,
) -> Result<Outcome, TestCaseError> {
    let model = &case.model;
    let (n, p) = (model.n(), model.p());
    let mut bank = Bank::design(model, &case.gain, &DesignMethod::default(), options, fault_model)
        .map_err(|e| TestCaseError::fail(format!("bank design: {e}")))?;
    let ignored: Vec<Vec<usize>> = bank.hypotheses().iter().map(|h| h.channels.clone()).collect();
    let units = bank.units().to_vec();
    let mut rng = Rng::new(seed ^ 0x5EED);
    let b = &model.bounds;
    let mut x = sample_in(&mut rng, &b.x0, case.vertices);
    let mut ever_faulty = vec![false; p];
    let mut outcome = Outcome::default();
    for t in 0..STEPS {
        let v = sample_in(&mut rng, &b.v, case.vertices);
        let u = sample_in(&mut rng, &b.u, case.vertices);
        let w = sample_in(&mut rng, &b.w, case.vertices);
        let healthy = model.output(&x, &v);
        let mut y = healthy.clone();
        for f in faults {
            let value = f.value(t);
            y[f.channel] += value;
            ever_faulty[f.channel] |= value != 0.0;
        }
        // a controller reads the faulty measurement; a plant-internal network the true output
        let seen = if model.coupling.source == NetworkInput::Measurement { &y } else { &healthy };
        let x_next = next_state(model, &x, seen, &u, &[], &w);
        // a missing sample now and then; not with a network that reads the measurement: the
        // open-loop prediction bounds the network from the state interval, which assumes the
        // channels it reads are healthy (see the bank's documentation)
        let missing = t % 23 == 22 && model.coupling.source == NetworkInput::StateInterval;
        let step = if missing {
            bank.step_without_measurement(&b.u.lower, &b.u.upper)
        } else {
            bank.step(&y, &b.u.lower, &b.u.upper)
        }
        .map_err(|e| TestCaseError::fail(format!("step: {e}")))?;
        let tol = &step.tolerant;
        if check_tolerant {
            prop_assert!(!step.assumption_refuted, "t={t}: assumption reported refuted");
            for i in 0..n {
                prop_assert!(
                    tol.x().lower()[i] <= x[i] && x[i] <= tol.x().upper()[i],
                    "t={t} state {i}: {} not in tolerant [{}, {}]",
                    x[i],
                    tol.x().lower()[i],
                    tol.x().upper()[i]
                );
                prop_assert!(
                    tol.x_pred().lower()[i] <= x_next[i] && x_next[i] <= tol.x_pred().upper()[i],
                    "t={t} prediction {i}: {} not in [{}, {}]",
                    x_next[i],
                    tol.x_pred().lower()[i],
                    tol.x_pred().upper()[i]
                );
            }
            for (g, unit) in units.iter().enumerate() {
                let was_faulty = unit.iter().any(|&c| ever_faulty[c]);
                prop_assert!(!step.faults[g] || was_faulty, "t={t}: healthy unit {g} {unit:?} proven faulty");
                prop_assert!(!step.excluded[g] || was_faulty, "t={t}: healthy unit {g} excluded");
            }
            for c in 0..p {
                prop_assert!(!tol.faults()[c] || ever_faulty[c], "t={t}: healthy channel {c} flagged");
            }
            for (h, channels) in ignored.iter().enumerate() {
                if (0..p).any(|c| ever_faulty[c] && !channels.contains(&c)) {
                    continue;
                }
                // a true hypothesis: never refuted, and its own interval holds the truth
                prop_assert!(!step.refuted[h], "t={t}: the true hypothesis {h} (ignores {channels:?}) refuted");
                for i in 0..n {
                    let (lo, hi) = (step.hypothesis_lower[h * n + i], step.hypothesis_upper[h * n + i]);
                    prop_assert!(
                        lo <= x[i] && x[i] <= hi,
                        "t={t}: hypothesis {h} state {i}: {} not in [{lo}, {hi}]",
                        x[i]
                    );
                }
            }
            if !ever_faulty.iter().any(|f| *f) {
                // before any fault the nominal estimate is sound too, and nothing is suspected
                prop_assert!(!step.suspects.iter().any(|s| *s), "t={t}: suspects without a fault");
                for i in 0..n {
                    let nom = &step.nominal;
                    prop_assert!(nom.x().lower()[i] <= x[i] && x[i] <= nom.x().upper()[i], "t={t}: nominal state {i}");
                }
            }
        }
        prop_assert!(tol.x().lower().iter().chain(tol.x().upper()).all(|v| !v.is_nan()), "t={t}: NaN bound");
        outcome.proven += step.faults.iter().any(|f| *f) as usize;
        outcome.refuted += step.assumption_refuted as usize;
        outcome.steps += 1;
        x = x_next;
    }
    Ok(outcome)
}

/// Random cases of each bank property.
const CASES: u32 = 64;

/// Fewest of the [`CASES`] seeds that must give a checked case (a system with a valid design):
/// 55–57 of 64 do.
const MIN_CHECKED: usize = 40;

/// Runs `property` on [`CASES`] random seeds; `property` says whether its seed gave a case it
/// checked (a seed whose system has no valid design is skipped). Fails on the first failing
/// case, and when fewer than `min_checked` cases were checked: a property whose generator
/// rejects (nearly) everything cannot pass silently.
fn check_property(name: &str, min_checked: usize, property: impl Fn(u64) -> Result<bool, TestCaseError>) {
    let checked = std::cell::Cell::new(0usize);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(CASES));
    if let Err(e) = runner.run(&any::<u64>(), |seed| {
        if property(seed)? {
            checked.set(checked.get() + 1);
        }
        Ok(())
    }) {
        panic!("{name}: {e}");
    }
    let checked = checked.get();
    println!("{name}: {checked} of {CASES} cases checked");
    assert!(checked >= min_checked, "{name}: only {checked} of {CASES} random cases were checked (< {min_checked})");
}

/// At most one faulty channel (steps, pulses, drifts of any size, or none): the tolerant
/// interval always contains the truth, nothing healthy is ever proven or excluded.
#[test]
fn tolerant_interval_survives_single_faults() {
    check_property("tolerant_interval_survives_single_faults", MIN_CHECKED, |seed| {
        let mut rng = Rng::new(seed);
        let Some(case) = random_case(&mut rng) else {
            return Ok(false);
        };
        let p = case.model.p();
        let faults = if rng.next_u64().is_multiple_of(5) {
            vec![]
        } else {
            let channel = (rng.next_u64() % p as u64) as usize;
            vec![Fault::random(&mut rng, channel, STEPS)]
        };
        let readmit_after = 1 + (rng.next_u64() % 30) as u32;
        let fault_model = FaultModel { readmit_after, ..FaultModel::default() };
        run_bank(&case, &fault_model, &faults, seed, true, ObserverOptions::default())?;
        Ok(true)
    });
}

/// The bank on set-membership members (`Estimator::Zonotope`, budgets from 2 n to 6 n): at
/// most one faulty channel (steps, pulses, drifts of any size, or none), disturbances
/// uniform or at the vertices of their boxes: the tolerant interval and every true
/// hypothesis' own interval always contain the truth, no true hypothesis is refuted, nothing
/// healthy is ever proven or excluded.
#[test]
fn tight_bank_survives_single_faults() {
    check_property("tight_bank_survives_single_faults", MIN_CHECKED, |seed| {
        let mut rng = Rng::new(seed);
        let Some(case) = random_case(&mut rng) else {
            return Ok(false);
        };
        let (n, p) = (case.model.n(), case.model.p());
        let faults = if rng.next_u64().is_multiple_of(5) {
            vec![]
        } else {
            let channel = (rng.next_u64() % p as u64) as usize;
            vec![Fault::random(&mut rng, channel, STEPS)]
        };
        let readmit_after = 1 + (rng.next_u64() % 30) as u32;
        let fault_model = FaultModel { readmit_after, ..FaultModel::default() };
        let generators = 2 * n + (rng.next_u64() % (4 * n as u64 + 1)) as usize;
        let options = ObserverOptions { estimator: Estimator::Zonotope { generators }, ..ObserverOptions::default() };
        run_bank(&case, &fault_model, &faults, seed, true, options)?;
        Ok(true)
    });
}

/// Two faulty channels with max_faulty = 2: still sound.
#[test]
fn tolerant_interval_survives_double_faults_when_assumed() {
    check_property("tolerant_interval_survives_double_faults_when_assumed", MIN_CHECKED, |seed| {
        let mut rng = Rng::new(seed);
        let Some(case) = random_case(&mut rng) else {
            return Ok(false);
        };
        let p = case.model.p();
        let first = (rng.next_u64() % p as u64) as usize;
        let second = (first + 1 + (rng.next_u64() % (p as u64 - 1)) as usize) % p;
        let faults = vec![Fault::random(&mut rng, first, STEPS), Fault::random(&mut rng, second, STEPS)];
        let fault_model = FaultModel { max_faulty: 2, ..FaultModel::default() };
        run_bank(&case, &fault_model, &faults, seed, true, ObserverOptions::default())?;
        Ok(true)
    });
}

/// Two simultaneous faults when max_faulty = 1 (the assumption is false): no panic, no NaN,
/// and when both are large steps at the same onset the evidence refutes every hypothesis
/// and the bank says so instead of naming a channel.
#[test]
fn two_faults_beyond_the_assumption_claim_no_proof() {
    check_property("two_faults_beyond_the_assumption_claim_no_proof", MIN_CHECKED, |seed| {
        let mut rng = Rng::new(seed);
        let Some(case) = random_case(&mut rng) else {
            return Ok(false);
        };
        let p = case.model.p();
        let first = (rng.next_u64() % p as u64) as usize;
        let second = (first + 1 + (rng.next_u64() % (p as u64 - 1)) as usize) % p;
        let onset = 50 + (rng.next_u64() % 100) as usize;
        let big = |size: f64| Fault { channel: 0, size, shape: Shape::Step, onset, duration: STEPS, period: 0 };
        let faults = vec![Fault { channel: first, ..big(1e3) }, Fault { channel: second, ..big(-3e3) }];
        let fault_model = FaultModel::default();
        let outcome = run_bank(&case, &fault_model, &faults, seed, false, ObserverOptions::default())?;
        prop_assert_eq!(outcome.steps, STEPS);
        // the onset step itself: rerun up to it and look
        let mut bank =
            Bank::design(&case.model, &case.gain, &DesignMethod::default(), ObserverOptions::default(), &fault_model)
                .unwrap();
        let mut rng = Rng::new(seed ^ 0x5EED);
        let model = &case.model;
        let b = &model.bounds;
        let mut x = sample_in(&mut rng, &b.x0, case.vertices);
        for t in 0..=onset {
            let v = sample_in(&mut rng, &b.v, case.vertices);
            let u = sample_in(&mut rng, &b.u, case.vertices);
            let w = sample_in(&mut rng, &b.w, case.vertices);
            let mut y = model.output(&x, &v);
            if t == onset && y.iter().any(|v| v.abs() > 1e2) {
                // a plant whose network feedback diverges: faults of 10³ are not large against
                // outputs of this size (their rounding alone is wider), nothing to claim
                return Ok(true);
            }
            for f in &faults {
                y[f.channel] += f.value(t);
            }
            let step = bank.step(&y, &b.u.lower, &b.u.upper).unwrap();
            if t == onset {
                prop_assert!(step.assumption_refuted, "two large faults at t={t} were not noticed");
                prop_assert!(!step.faults.iter().any(|f| *f), "a channel was named in spite of the contradiction");
            } else {
                prop_assert!(!step.assumption_refuted && !step.faults.iter().any(|f| *f), "t={t} before the faults");
            }
            let seen = if model.coupling.source == NetworkInput::Measurement { y } else { model.output(&x, &v) };
            x = next_state(model, &x, &seen, &u, &[], &w);
        }
        Ok(true)
    });
}

/// Two states measured three times (y₀ = y₁ = x₀, y₂ = x₁), a = 0.9 I: a channel of x₀ can be
/// isolated by the other one.
fn redundant_model(source: NetworkInput) -> (Model, Gain) {
    let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.05, 0.0, 0.8]);
    let c = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let network = Network::new(vec![
        Layer::new(vec![0.3, -0.2, 0.1, 0.5, 0.2, -0.4], vec![0.0, 0.1], 3, Activation::Tanh, "h").unwrap(),
        Layer::new(vec![0.1, 0.05], vec![0.0], 2, Activation::Linear, "o").unwrap(),
    ])
    .unwrap();
    let coupling = Coupling {
        network,
        input_from_y: DMatrix::identity(3, 3),
        input_from_u: DMatrix::zeros(3, 0),
        input_offset: vec![0.0; 3],
        b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        output_clip: None,
        source,
    };
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, 2),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(1e-3, 2),
        v: BoxBounds::symmetric(1e-3, 3),
        d: BoxBounds::symmetric(0.0, 0),
    };
    let model = Model::new(a, c, DMatrix::zeros(2, 0), 0.1, coupling, bounds).unwrap();
    let gain = design(&model, &DesignMethod::default()).unwrap();
    (model, gain)
}

/// Per step of a run of the redundant model with a fault on channel 0: (excluded[0],
/// faults[0], tolerant contains the truth, nominal contains the truth).
fn redundant_run(fault: Fault, readmit_after: u32, steps: usize) -> Vec<(bool, bool, bool, bool)> {
    let (model, gain) = redundant_model(NetworkInput::Measurement);
    let fm = FaultModel { readmit_after, ..FaultModel::default() };
    let mut bank = Bank::design(&model, &gain, &DesignMethod::default(), ObserverOptions::default(), &fm).unwrap();
    let mut rng = Rng::new(7);
    let mut x = vec![0.3, -0.2];
    let mut out = Vec::new();
    for t in 0..steps {
        let v: Vec<f64> = (0..3).map(|_| rng.uniform(-1e-3, 1e-3) * 0.999).collect();
        let w: Vec<f64> = (0..2).map(|_| rng.uniform(-1e-3, 1e-3) * 0.999).collect();
        let mut y = model.output(&x, &v);
        y[fault.channel] += fault.value(t);
        let x_next = next_state(&model, &x, &y, &[], &[], &w);
        let s = bank.step(&y, &[], &[]).unwrap();
        let inside = |st: &boundwatch::observer::Step<'_>| {
            (0..2).all(|i| st.x().lower()[i] <= x[i] && x[i] <= st.x().upper()[i])
        };
        out.push((s.excluded[0], s.faults[0], inside(&s.tolerant), inside(&s.nominal)));
        assert!(!s.faults[1] && !s.faults[2] && !s.excluded[1] && !s.excluded[2], "t={t}: healthy channel named");
        x = x_next;
    }
    out
}

#[test]
fn a_pulse_is_isolated_excluded_and_readmitted() {
    let fault = Fault { channel: 0, size: 0.2, shape: Shape::Step, onset: 100, duration: 60, period: 0 };
    let run = redundant_run(fault, 20, 300);
    assert!(run.iter().all(|r| r.2), "the tolerant interval lost the truth");
    assert!(run[..100].iter().all(|r| !r.0 && !r.1 && r.3), "something happened before the fault");
    assert!(run[100].1 && run[100].0, "not isolated at onset");
    assert!(run[100..160].iter().all(|r| r.0), "re-admitted during the fault");
    // the nominal estimate runs without channel 0 while it is excluded: sound throughout
    assert!(run[100..160].iter().all(|r| r.3), "the nominal estimate used the excluded channel");
    let back = run.iter().skip(160).position(|r| !r.0).map(|k| k + 160).expect("never re-admitted");
    assert!((160..=160 + 25).contains(&back), "re-admitted at {back}, expected 20 samples after 160");
    assert!(run[back..].iter().all(|r| !r.0 && !r.1 && r.3), "after re-admission");
}

#[test]
fn a_persistent_fault_is_never_readmitted() {
    let fault = Fault { channel: 0, size: -0.05, shape: Shape::Step, onset: 50, duration: usize::MAX, period: 0 };
    let run = redundant_run(fault, 5, 400);
    assert!(run.iter().all(|r| r.2));
    assert!(run[50..].iter().all(|r| r.0 && r.3), "a persistent fault was re-admitted");
}

#[test]
fn a_slow_drift_is_isolated_once_it_shows() {
    let fault = Fault { channel: 0, size: 0.5, shape: Shape::Drift, onset: 50, duration: 400, period: 0 };
    let run = redundant_run(fault, 20, 450);
    assert!(run.iter().all(|r| r.2), "the tolerant interval lost the truth during the drift");
    let first = run.iter().position(|r| r.1).expect("the drift was never isolated");
    assert!(first >= 50, "isolated before it started");
    assert!(run[first..].iter().all(|r| r.0), "the drifting channel was re-admitted");
    assert!(run[first..].iter().all(|r| r.3), "the nominal estimate used the drifting channel once excluded");
}

#[test]
fn a_group_is_one_hypothesis() {
    let (model, gain) = redundant_model(NetworkInput::StateInterval);
    let fm =
        FaultModel { groups: vec![SensorGroup { name: "front".into(), channels: vec![0, 2] }], ..Default::default() };
    let hyps = design_hypotheses(&model, &gain, &DesignMethod::default(), &fm).unwrap();
    // units: the group, then channel 1; hypotheses: none, {group}, {channel 1}
    assert_eq!(hyps.len(), 3);
    assert_eq!(hyps[1].channels, vec![0, 2]);
    assert!((0..2).all(|i| hyps[1].gain.l()[(i, 0)] == 0.0 && hyps[1].gain.l()[(i, 2)] == 0.0));
    let bank = Bank::new(&model, hyps, ObserverOptions::default(), &fm).unwrap();
    assert_eq!(bank.units(), &[vec![0, 2], vec![1]]);
    assert_eq!(bank.unit_name(0), Some("front"));
    assert_eq!(bank.unit_name(1), None);
}

#[test]
fn fault_models_are_validated_with_the_key() {
    let bad = |fm: FaultModel| fm.validate(3).unwrap_err().to_string();
    let g = |name: &str, channels: Vec<usize>| SensorGroup { name: name.into(), channels };
    assert!(bad(FaultModel { max_faulty: 4, ..Default::default() }).contains("faults.max_faulty"));
    assert!(bad(FaultModel { readmit_after: 0, ..Default::default() }).contains("faults.readmit_after"));
    let e = bad(FaultModel { groups: vec![g("a", vec![0, 3])], ..Default::default() });
    assert!(e.contains("faults.groups[0].channels") && e.contains("channel 3"), "{e}");
    let e = bad(FaultModel { groups: vec![g("a", vec![0]), g("b", vec![1, 0])], ..Default::default() });
    assert!(e.contains("faults.groups[1].channels") && e.contains("already in group 0"), "{e}");
    let e = bad(FaultModel { groups: vec![g("a", vec![0]), g("a", vec![1])], ..Default::default() });
    assert!(e.contains("faults.groups[1].name"), "{e}");
    assert!(bad(FaultModel { groups: vec![g("a", vec![])], ..Default::default() }).contains("at least one"));
    let fm = FaultModel { max_faulty: 3, groups: vec![g("a", vec![0, 1])], ..Default::default() };
    assert!(fm.validate(3).unwrap_err().to_string().contains("only 2 sensor units"));
    assert!(FaultModel { max_faulty: 2, ..Default::default() }.validate(3).is_ok());
}

fn acc() -> SystemFile {
    SystemFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml"), None).unwrap()
}

#[test]
fn acc_bank_reports_the_unmeasured_integrator() {
    let spec = acc();
    let gain = design(&spec.model, &spec.design).unwrap();
    let hyps = design_hypotheses(&spec.model, &gain, &spec.design, &FaultModel::default()).unwrap();
    assert_eq!(hyps.len(), 7);
    for h in &hyps[1..] {
        let c = h.channels[0];
        // without the lead (0) or ego (3) position sensor, that position is an integrator
        // nobody measures: a fallback gain, A − L C ≥ 0 but not Schur
        println!("without channel {c}: {:?}, spectral radius {:.7}", h.origin, h.gain.spectral_radius());
        if c == 0 || c == 3 {
            assert!(matches!(h.origin, GainOrigin::Scaled { .. }), "channel {c}: {:?}", h.origin);
            assert!(!h.stable());
        } else if c == 2 || c == 5 {
            assert_eq!(h.origin, GainOrigin::Designed, "channel {c}");
            assert!(h.stable(), "channel {c}: ρ = {}", h.gain.spectral_radius());
        }
        assert!(h.gain.min_ao() >= -1e-9);
        assert!((0..6).all(|i| h.gain.l()[(i, c)] == 0.0));
    }
}

/// examples/acc.toml without its `[faults]` table.
fn acc_without_faults() -> String {
    let text = include_str!("../../../examples/acc.toml");
    let start = text.find("\n[faults]\n").expect("acc.toml has [faults]");
    let end = start + 1 + text[start + 1..].find("\n\n").expect("a blank line after [faults]");
    format!("{}{}", &text[..start], &text[end..])
}

#[test]
fn system_file_faults_table() {
    let text = acc_without_faults()
        + "\n[faults]\nmax_faulty = 1\nreadmit_after = 40\ntolerant_verdicts = true\n\
           [[faults.groups]]\nname = \"v2v\"\nchannels = [0, 1, 2]\n";
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let spec = SystemFile::from_toml_str(&text, &dir).unwrap();
    let faults = spec.faults.as_ref().unwrap();
    assert_eq!(faults.readmit_after, 40);
    assert!(faults.tolerant_verdicts);
    assert_eq!(faults.groups[0].channels, vec![0, 1, 2]);
    let bad = acc_without_faults() + "\n[faults]\nmax_faulty = 9\n";
    let e = SystemFile::from_toml_str(&bad, &dir).unwrap_err().to_string();
    assert!(e.contains("faults.max_faulty"), "{e}");
    let typo = acc_without_faults() + "\n[faults]\nmax_fault = 1\n";
    assert!(SystemFile::from_toml_str(&typo, &dir).is_err());
    // absent: the defaults; examples/acc.toml states them
    let absent = SystemFile::from_toml_str(&acc_without_faults(), &dir).unwrap();
    assert_eq!(absent.faults, None);
    assert_eq!(acc().faults.map(|f| f.max_faulty), Some(1));
}
