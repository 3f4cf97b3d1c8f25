//! The linear relaxation of a network that reads the state, in the set-membership estimator's
//! time update (docs/method.md §9.2): CROWN's lines hold on their box (random networks, every
//! activation, vertices included); the estimator with them contains the truth on random
//! state-reading systems (tanh, ReLU, sigmoid networks, disturbances uniform and at the
//! vertices of their boxes, missing samples, gains of any sign); on the numerical example it is
//! narrower than with the box of f alone (the widths are printed).

// the checks index several vectors by state: indices read clearer than zipped iterators
#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::bounds::{compute_bounds, compute_relaxation, BoundMethod};
use boundwatch::config::SystemFile;
use boundwatch::network::{Activation, Network};
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model, NetworkInput};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use random::{
    any_sign_gain, eval_with_error, random_box, random_network, random_plant, reading_y_then_u, sample, sample_in,
};
use std::path::Path;

/// a·z + b in floating point and a bound on its rounding.
fn line_at(a: &[f64], b: f64, z: &[f64]) -> (f64, f64) {
    let value: f64 = a.iter().zip(z).map(|(a, z)| a * z).sum::<f64>() + b;
    let size: f64 = a.iter().zip(z).map(|(a, z)| (a * z).abs()).sum::<f64>() + b.abs();
    (value, 4.0 * f64::EPSILON * (a.len() as f64 + 2.0) * size + 1e-300)
}

/// One random network and box: the lines hold at 200 samples (half of them vertices), their
/// extremes are CROWN's bounds. Returns the number of points checked.
fn check_lines(seed: u64) -> Result<usize, TestCaseError> {
    let mut rng = Rng::new(seed);
    let inputs = 1 + (rng.next_u64() % 5) as usize;
    let outputs = 1 + (rng.next_u64() % 3) as usize;
    let scale = [0.5, 2.0, 8.0][(rng.next_u64() % 3) as usize];
    let only = [Some(Activation::Tanh), Some(Activation::Relu), Some(Activation::Sigmoid), None]
        [(rng.next_u64() % 4) as usize];
    let net = random_network(&mut rng, inputs, outputs, 4, scale, only);
    let radius = [1e-6, 0.05, 1.0][(rng.next_u64() % 3) as usize];
    let BoxBounds { lower, upper } = random_box(&mut rng, inputs, 2.0, radius, 0.0);
    let lines = compute_relaxation(&net, &lower, &upper).unwrap();
    let (crown_lo, crown_hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
    if lower != upper {
        // (at a point compute_bounds takes one evaluation instead)
        prop_assert_eq!(lines.lower(), &crown_lo[..]);
        prop_assert_eq!(lines.upper(), &crown_hi[..]);
    }
    for s in 0..200 {
        let z = sample(&mut rng, &lower, &upper, s % 2 == 0, 0.0);
        let (f, e) = eval_with_error(&net, &z);
        for i in 0..outputs {
            let (lo, lo_err) = line_at(lines.lower_slopes(i), lines.lower_offset(i), &z);
            let (hi, hi_err) = line_at(lines.upper_slopes(i), lines.upper_offset(i), &z);
            prop_assert!(
                lo - lo_err <= f[i] + e[i],
                "output {i} at {z:?}: lower line {lo} above f = {} ± {:e}",
                f[i],
                e[i]
            );
            prop_assert!(
                f[i] - e[i] <= hi + hi_err,
                "output {i} at {z:?}: upper line {hi} below f = {} ± {:e}",
                f[i],
                e[i]
            );
            prop_assert!(lines.lower()[i] <= f[i] + e[i] && f[i] - e[i] <= lines.upper()[i]);
        }
    }
    Ok(200)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// CROWN's lines contain f over their box.
    #[test]
    fn relaxation_lines_hold_on_their_box(seed in any::<u64>()) {
        check_lines(seed)?;
    }
}

#[test]
fn relaxation_of_a_bad_box_is_refused_by_name() {
    let mut rng = Rng::new(3);
    let net = random_network(&mut rng, 2, 1, 2, 1.0, Some(Activation::Tanh));
    let e = compute_relaxation(&net, &[0.0], &[1.0]).unwrap_err().to_string();
    assert!(e.starts_with("input"), "{e}");
    let e = compute_relaxation(&net, &[1.0, 0.0], &[0.0, 1.0]).unwrap_err().to_string();
    assert!(e.starts_with("input"), "{e}");
}

/// A random stable plant whose network (tanh, ReLU or sigmoid hidden layers, sometimes
/// clipped) reads [C x + v; u] (`source = "state_interval"`), and an estimator configuration.
struct Case {
    model: Model,
    gain: Option<DMatrix<f64>>,
    vertices: bool,
    options: SetMemberOptions,
}

fn random_case(seed: u64) -> Option<Case> {
    let mut rng = Rng::new(seed);
    let random::Plant { n, p, m, q, a, c } = random_plant(&mut rng, 4, 2, (0.3, 0.95), 2);
    let act = [Activation::Tanh, Activation::Relu, Activation::Sigmoid][(rng.next_u64() % 3) as usize];
    let outs = 1 + (rng.next_u64() % 2) as usize;
    let network = random_network(&mut rng, p + m, outs, 3, 1.0, Some(act));
    let clip = rng.next_u64().is_multiple_of(3).then(|| (-rng.uniform(0.2, 1.0), rng.uniform(0.2, 1.0)));
    let coupling = reading_y_then_u(&mut rng, network, (n, p, m), 0.3, clip, NetworkInput::StateInterval);
    let bounds = Bounds {
        x0: random_box(&mut rng, n, 1.0, 0.3, 0.0),
        u: random_box(&mut rng, m, 1.0, 0.3, 0.0),
        w: random_box(&mut rng, n, 0.02, 0.02, 1e-6),
        v: random_box(&mut rng, p, 0.01, 0.01, 1e-6),
        d: random_box(&mut rng, q, 0.2, 0.2, 0.0),
    };
    let e = DMatrix::from_fn(n, q, |_, _| rng.uniform(-0.3, 0.3));
    let model = Model::new(a, c, e, 0.1, coupling, bounds).ok()?;
    let gain = any_sign_gain(&mut rng, &model).ok()?;
    let generators = 2 * n + (rng.next_u64() % (6 * n as u64)) as usize;
    let bound_method = if rng.next_u64().is_multiple_of(4) { BoundMethod::Crown } else { BoundMethod::Ibp };
    let vertices = rng.next_u64().is_multiple_of(2);
    Some(Case { model, gain, vertices, options: SetMemberOptions { generators, bound_method } })
}

const STEPS: usize = 200;

/// Runs the estimator along a simulated trajectory (u known at some samples, only its box at
/// others, every 13th sample missing), checks x and x_pred at every step and the absence of
/// false alarms; returns the steps checked, the steps that used the relaxation and the rows of
/// them along its lines.
fn run_case(case: &Case, seed: u64) -> Result<(usize, u64, u64), TestCaseError> {
    let model = &case.model;
    let mut est = SetMember::new(model, case.gain.as_ref(), case.options).unwrap();
    let mut rng = Rng::new(seed ^ 0xC0FFEE);
    let b = &model.bounds;
    let mut x = sample_in(&mut rng, &b.x0, case.vertices);
    for t in 0..STEPS {
        let v = sample_in(&mut rng, &b.v, case.vertices);
        let u = sample_in(&mut rng, &b.u, case.vertices);
        let w = sample_in(&mut rng, &b.w, case.vertices);
        let d = sample_in(&mut rng, &b.d, case.vertices);
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let (u_lo, u_hi) = if t % 2 == 0 { (&u, &u) } else { (&b.u.lower, &b.u.upper) };
        let step = if t % 13 == 12 { est.step_without_measurement(u_lo, u_hi, None) } else { est.step(&y, u_lo, u_hi) }
            .unwrap();
        for i in 0..model.n() {
            let (lo, hi) = step.x().get(i);
            prop_assert!(lo <= x[i] && x[i] <= hi, "t={t} state {i}: {} not in [{lo}, {hi}]", x[i]);
            let (lo, hi) = step.x_pred().get(i);
            prop_assert!(lo <= x_next[i] && x_next[i] <= hi, "t={t} prediction {i}: {} not in [{lo}, {hi}]", x_next[i]);
        }
        prop_assert!(!step.faults().iter().any(|f| *f), "false alarm at t={t}");
        x = x_next;
    }
    Ok((STEPS, est.relaxed_steps(), est.relaxed_line_rows()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Zero containment violations and zero false alarms with the relaxed network term.
    #[test]
    fn relaxed_set_member_contains_the_truth(seed in any::<u64>()) {
        let Some(case) = random_case(seed) else { return Ok(()); };
        run_case(&case, seed)?;
    }
}

#[test]
fn relaxed_property_runs_cover_enough_steps() {
    // the property above skips seeds that give no valid case, and a step uses the relaxation
    // only where it is narrower: check that enough cases and relaxed steps remain
    let (mut cases, mut total, mut relaxed, mut with_gain, mut line_rows) = (0, 0, 0, 0, 0);
    let mut by_activation = [0u64; 3];
    for seed in 0..200u64 {
        let seed = seed.wrapping_mul(0x9E37_79B9);
        if let Some(case) = random_case(seed) {
            let (steps, used, lines) = run_case(&case, seed).unwrap();
            line_rows += lines;
            cases += 1;
            total += steps;
            relaxed += used;
            with_gain += usize::from(case.gain.is_some());
            let act = case.model.coupling.network.layers()[0].activation;
            let slot = [Activation::Tanh, Activation::Relu, Activation::Sigmoid].iter().position(|a| *a == act);
            if let (Some(slot), true) = (slot, case.model.coupling.network.layers().len() > 1) {
                by_activation[slot] += lines;
            }
        }
    }
    println!(
        "{cases} cases, {total} steps checked, {relaxed} through the relaxation, {line_rows} rows along its lines \
         (tanh / relu / sigmoid hidden layers: {by_activation:?}), {with_gain} cases with a gain"
    );
    assert!(cases >= 120 && total >= 24_000, "only {cases} cases, {total} steps");
    assert!(relaxed >= 5_000, "only {relaxed} relaxed steps");
    assert!(line_rows >= 5_000, "only {line_rows} rows along the lines");
    assert!(by_activation.iter().all(|c| *c >= 300), "rows along the lines per activation {by_activation:?}");
    assert!(with_gain >= 20, "only {with_gain} cases with a gain");
}

fn numerical() -> SystemFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/numerical.toml");
    SystemFile::load(&path, None).expect("the example loads")
}

/// The numerical example's stream (its [simulation] signals), through the estimator (L = 0, as
/// the runtime runs it) with the relaxation and with the box of f alone, the input known (a
/// point) or only its box: both contain the truth; returns per step the widths of x_pred with
/// and without, the relaxed steps and the rows along the lines.
fn numerical_widths(known_u: bool) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, u64, u64) {
    let spec = numerical();
    let model = &spec.model;
    let sim = spec.simulation.clone().expect("numerical.toml has [simulation]");
    let options = SetMemberOptions { generators: 4 * model.n(), bound_method: model_bound_method(&spec) };
    let mut relaxed = SetMember::new(model, None, options).unwrap();
    let mut boxed = SetMember::new(model, None, options).unwrap();
    boxed.set_relaxation(false);
    let b = &model.bounds;
    let mut rng = Rng::new(sim.seed);
    let mut x = sim.x0.clone();
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for t in 0..sim.steps {
        let v = sim.v.sample(t, &b.v, &mut rng);
        let u = sim.u.sample(t, &b.u, &mut rng);
        let w = sim.w.sample(t, &b.w, &mut rng);
        let d = sim.d.sample(t, &b.d, &mut rng);
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let (u_lo, u_hi) = if known_u { (&u, &u) } else { (&b.u.lower, &b.u.upper) };
        for (est, out) in [(&mut relaxed, &mut with), (&mut boxed, &mut without)] {
            let step = est.step(&y, u_lo, u_hi).unwrap();
            for i in 0..model.n() {
                let (lo, hi) = step.x_pred().get(i);
                assert!(lo <= x_next[i] && x_next[i] <= hi, "t={t} prediction {i}: {} not in [{lo}, {hi}]", x_next[i]);
            }
            out.push(step.x_pred().iter().map(|(l, u)| u - l).collect::<Vec<f64>>());
        }
        x = x_next;
    }
    (with, without, relaxed.relaxed_steps(), relaxed.relaxed_line_rows())
}

fn model_bound_method(spec: &SystemFile) -> BoundMethod {
    spec.options.bound_method
}

#[test]
fn relaxation_narrows_the_numerical_example() {
    for known_u in [true, false] {
        let (with, without, used, line_rows) = numerical_widths(known_u);
        let steps = with.len();
        println!(
            "numerical example, u {}: {used} of {steps} steps relaxed, {line_rows} rows along the lines",
            if known_u { "known" } else { "in its box" }
        );
        for k in [10, 100, 400, 1000, 2000] {
            let (a, b) = (&with[k - 1], &without[k - 1]);
            println!(
                "  K = {k}: x_pred widths {:.4} {:.4} with the relaxation, {:.4} {:.4} with the box of f ({:.1} %, {:.1} % narrower)",
                a[0],
                a[1],
                b[0],
                b[1],
                100.0 * (1.0 - a[0] / b[0]),
                100.0 * (1.0 - a[1] / b[1])
            );
        }
        let mean = |v: &[Vec<f64>], i: usize| v.iter().map(|w| w[i]).sum::<f64>() / v.len() as f64;
        let (mut sum_with, mut sum_without) = (0.0, 0.0);
        for i in 0..2 {
            let (a, b) = (mean(&with, i), mean(&without, i));
            println!("  mean width of x{}: {a:.4} against {b:.4} ({:.2} % narrower)", i + 1, 100.0 * (1.0 - a / b));
            assert!(a <= b * (1.0 + 1e-9), "x{}: the relaxation widens the mean width ({a} against {b})", i + 1);
            (sum_with, sum_without) = (sum_with + a, sum_without + b);
        }
        assert!(sum_with < sum_without * (1.0 - 1e-4), "the relaxation does not narrow the estimator");
        assert!(used as usize * 2 >= steps, "only {used} of {steps} steps relaxed");
        if known_u {
            // the network's lines (its dependence on the state) are used, not only its box
            assert!(line_rows as usize * 2 >= steps, "only {line_rows} rows along the lines");
        }
    }
}

/// x⁺ = 0.9 x + f(x + v) + w with the linear network f(y) = −0.8 y (read from the state): the
/// relaxation is exact, so the predicted width follows δx⁺ = 0.1 δx + 0.8 δv + δw (the
/// network cancels most of A, and the relaxation keeps that correlation), where the box of f
/// gives δx⁺ = 0.9 δx + 0.8 (δx + δv) + δw. Without measurements from x0 ∈ [−1, 1].
#[test]
fn a_linear_network_that_cancels_the_plant_keeps_the_cancellation() {
    use boundwatch::network::Layer;
    let network = Network::new(vec![Layer::new(vec![-0.8], vec![0.0], 1, Activation::Linear, "f").unwrap()]).unwrap();
    let coupling = Coupling {
        network,
        input_from_y: DMatrix::from_element(1, 1, 1.0),
        input_from_u: DMatrix::zeros(1, 0),
        input_offset: vec![0.0],
        b: DMatrix::from_element(1, 1, 1.0),
        output_clip: None,
        source: NetworkInput::StateInterval,
    };
    let bounds = Bounds {
        x0: BoxBounds { lower: vec![-1.0], upper: vec![1.0] },
        u: BoxBounds { lower: vec![], upper: vec![] },
        w: BoxBounds { lower: vec![-0.01], upper: vec![0.01] },
        v: BoxBounds { lower: vec![-0.05], upper: vec![0.05] },
        d: BoxBounds { lower: vec![], upper: vec![] },
    };
    let (a, c, e) = (DMatrix::from_element(1, 1, 0.9), DMatrix::from_element(1, 1, 1.0), DMatrix::zeros(1, 0));
    let model = Model::new(a, c, e, 0.1, coupling, bounds).unwrap();
    let options = SetMemberOptions { generators: 4, bound_method: BoundMethod::Ibp };
    let mut relaxed = SetMember::new(&model, None, options).unwrap();
    let mut boxed = SetMember::new(&model, None, options).unwrap();
    boxed.set_relaxation(false);
    let (mut exact, mut exact_box) = (2.0f64, 2.0f64);
    for k in 0..30 {
        let r = relaxed.step_without_measurement(&[], &[], None).unwrap();
        let width = r.x_pred().get(0).1 - r.x_pred().get(0).0;
        let b = boxed.step_without_measurement(&[], &[], None).unwrap();
        let width_box = b.x_pred().get(0).1 - b.x_pred().get(0).0;
        exact = 0.1 * exact + 0.8 * 0.1 + 0.02;
        exact_box = 0.9 * exact_box + 0.8 * (exact_box + 0.1) + 0.02;
        // sound (never narrower than the exact width) and within rounding allowances of it
        assert!(width >= exact * (1.0 - 1e-12) && width <= exact * (1.0 + 1e-9), "k={k}: {width} against {exact}");
        assert!(width_box >= exact_box * (1.0 - 1e-12) && width_box <= exact_box * (1.0 + 1e-9), "k={k}: {width_box}");
    }
    assert_eq!(relaxed.relaxed_steps(), 30);
    assert_eq!(relaxed.relaxed_line_rows(), 30);
    assert_eq!(boxed.relaxed_steps(), 0);
}

/// A map assigned in place (zeros kept as entries) maps a zonotope exactly as the same map
/// built afresh, error radius included.
#[test]
fn an_assigned_linear_map_maps_as_a_new_one() {
    use boundwatch::zonotope::{LinearMap, Zonotope};
    let mut rng = Rng::new(5);
    let n = 3;
    let mut assigned = LinearMap::new(n, &[1.0; 9], &[1.0; 9]);
    for _ in 0..20 {
        let a: Vec<f64> = (0..n * n).map(|k| if k % 4 == 1 { 0.0 } else { rng.uniform(-1.0, 1.0) }).collect();
        let err: Vec<f64> = (0..n * n).map(|k| if k % 3 == 0 { 1e-9 } else { 0.0 }).collect();
        assigned.assign(&a, &err);
        let fresh = LinearMap::new(n, &a, &err);
        let mut z = Zonotope::new(n, 8, 4).unwrap();
        z.set_box(&[-1.0, 0.0, 0.5], &[1.0, 0.2, 0.7]);
        z.add_generator(&[0.3, -0.2, 0.1], &[]);
        let mut other = z.clone();
        z.linear_map(&assigned);
        other.linear_map(&fresh);
        let (mut lo, mut hi, mut lo2, mut hi2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        z.hull(&mut lo, &mut hi);
        other.hull(&mut lo2, &mut hi2);
        assert_eq!((lo, hi), (lo2, hi2));
    }
}
