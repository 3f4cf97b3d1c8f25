//! Issue 12 item 2 at the observer level: bounds that overflow become ±∞ on their safe side,
//! never NaN, and the state stays enclosed; the record text of an unbounded side is `null`.

use boundwatch::bounds::{compute_bounds, BoundMethod};
use boundwatch::design::Gain;
use boundwatch::interval::{lower_is_bounded, upper_is_bounded};
use boundwatch::io::decimal::{push_bounds, Direction};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::observer::{Observer, ObserverOptions, Step};
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model, NetworkInput};
use nalgebra::DMatrix;

fn interval(lower: f64, upper: f64) -> BoxBounds {
    BoxBounds { lower: vec![lower], upper: vec![upper] }
}

fn empty() -> BoxBounds {
    BoxBounds { lower: vec![], upper: vec![] }
}

/// x[t+1] = a x[t] + b f(y[t]), y = x + v, x[0] ∈ ±x0, v ∈ ±v, w = 0, with gain L = `l`.
fn scalar(a: f64, x0: f64, v: f64, network: Network, b: f64, source: NetworkInput, l: f64) -> (Model, Gain) {
    let coupling = Coupling {
        network,
        input_from_y: DMatrix::from_element(1, 1, 1.0),
        input_from_u: DMatrix::zeros(1, 0),
        input_offset: vec![0.0],
        b: DMatrix::from_element(1, 1, b),
        output_clip: None,
        source,
    };
    let bounds = Bounds { x0: interval(-x0, x0), u: empty(), w: interval(0.0, 0.0), v: interval(-v, v), d: empty() };
    let model = Model::new(
        DMatrix::from_element(1, 1, a),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 0),
        1.0,
        coupling,
        bounds,
    )
    .expect("valid model");
    let gain = Gain::verify(&model, DMatrix::from_element(1, 1, l)).expect("valid gain");
    (model, gain)
}

fn zero_network() -> Network {
    Network::new(vec![Layer::new(vec![0.0], vec![0.0], 1, Activation::Linear, "zero").expect("layer")])
        .expect("network")
}

/// f(y) = 1e−200 · relu(1e200 · y): f(y) = y for y ≥ 0, but 1e200 · y overflows.
fn overflowing_network() -> Network {
    Network::new(vec![
        Layer::new(vec![1e200], vec![0.0], 1, Activation::Relu, "up").expect("layer"),
        Layer::new(vec![1e-200], vec![0.0], 1, Activation::Linear, "down").expect("layer"),
    ])
    .expect("network")
}

/// No bound is NaN, lower bounds are below +∞ and upper ones above −∞, the state x[t] = `x`
/// and the prediction x[t+1] = `next` are enclosed, and the record text is JSON with `null`
/// exactly for the unbounded sides.
fn check(step: &Step<'_>, x: f64, next: f64, at: &str) {
    let pairs = [
        (step.x().lower(), step.x().upper(), x),
        (step.x_pred().lower(), step.x_pred().upper(), next),
        (step.y_pred().lower(), step.y_pred().upper(), next),
    ];
    for (lower, upper, truth) in pairs {
        for (&lo, &hi) in lower.iter().zip(upper) {
            assert!(!lo.is_nan() && !hi.is_nan(), "{at}: [{lo}, {hi}]");
            assert!(lo < f64::INFINITY && hi > f64::NEG_INFINITY, "{at}: [{lo}, {hi}]");
            assert!(lo <= truth && truth <= hi, "{at}: {truth} outside [{lo:e}, {hi:e}]");
        }
        for (values, direction) in [(lower, Direction::Down), (upper, Direction::Up)] {
            let is_bounded = |v: f64| match direction {
                Direction::Down => lower_is_bounded(v),
                Direction::Up => upper_is_bounded(v),
            };
            let mut text = b"[".to_vec();
            push_bounds(&mut text, values, direction);
            text.push(b']');
            let parsed: Vec<Option<f64>> = serde_json::from_slice(&text).expect("a JSON array");
            for (&v, p) in values.iter().zip(&parsed) {
                assert_eq!(p.is_none(), !is_bounded(v), "{at}: {v} written as {p:?}");
            }
        }
    }
}

/// The case: x[t+1] = 0.9 x[t], x0 ∈ ±1e308 (the width 2e308 overflows), v ∈ ±0.01,
/// y = 0. The bounds stay finite, shrink, and contain the true x = 0; a fault is never flagged.
#[test]
fn a_huge_initial_box_stays_finite_and_sound() {
    for l in [0.0, 0.5] {
        let (model, gain) = scalar(0.9, 1e308, 0.01, zero_network(), 0.0, NetworkInput::Measurement, l);
        let mut observer = Observer::new(&model, &gain, ObserverOptions::default()).expect("observer");
        for t in 0..200 {
            let step = observer.step(&[0.0], &[], &[]).expect("step");
            check(&step, 0.0, 0.0, &format!("L = {l}, t = {t}"));
            assert!(step.x().lower()[0].is_finite() && step.x().upper()[0].is_finite(), "t = {t}");
            assert!(!step.faults()[0], "t = {t}: a false fault");
        }
        let state = observer.state();
        let (lo, hi) = (state.lower(), state.upper());
        assert!(hi[0] - lo[0] < 1e300, "the box shrinks: [{:e}, {:e}]", lo[0], hi[0]);
        let step = observer.step_without_measurement(&[], &[]).expect("step");
        check(&step, 0.0, 0.0, "without a measurement");
    }
}

/// x[t+1] = 0.5 x[t] from x[0] = 1e308 (exact in binary): the true trajectory 1e308 · 2^−t is
/// enclosed at every step, with the measurement y = x and without.
#[test]
fn a_trajectory_near_max_is_enclosed() {
    let (model, gain) = scalar(0.5, f64::MAX, 0.01, zero_network(), 0.0, NetworkInput::Measurement, 0.25);
    let mut observer = Observer::new(&model, &gain, ObserverOptions::default()).expect("observer");
    let mut x = 1e308;
    for t in 0..60 {
        let step = if t % 7 == 3 {
            observer.step_without_measurement(&[], &[]).expect("step")
        } else {
            observer.step(&[x], &[], &[]).expect("step")
        };
        check(&step, x, x * 0.5, &format!("t = {t}"));
        assert!(!step.faults()[0], "t = {t}: a false fault");
        x *= 0.5;
    }
}

/// The network case: x0 ∈ ±1e110 and f(y) = 1e−200 · relu(1e200 · y) entering the
/// state. The network's bounds overflow: the upper side becomes +∞ (unbounded, written as
/// `null`), never NaN, and the true x = 0 stays enclosed.
#[test]
fn an_overflowing_network_gives_unbounded_sides_not_nan() {
    for source in [NetworkInput::StateInterval, NetworkInput::Measurement] {
        let (model, gain) = scalar(0.9, 1e110, 0.01, overflowing_network(), 1.0, source, 0.0);
        let mut observer = Observer::new(&model, &gain, ObserverOptions::default()).expect("observer");
        for t in 0..30 {
            let step = if t % 5 == 4 {
                observer.step_without_measurement(&[], &[]).expect("step")
            } else {
                observer.step(&[0.0], &[], &[]).expect("step")
            };
            check(&step, 0.0, 0.0, &format!("{source:?}, t = {t}"));
            assert!(!step.faults()[0], "{source:?}, t = {t}: a false fault");
        }
    }
    // the network alone, over the box and at a point where 1e200 · y overflows
    let net = overflowing_network();
    let (lo, hi) = compute_bounds(&net, &[-1e110], &[1e110], BoundMethod::Ibp).expect("bounds");
    assert!(lo[0] <= 0.0 && lo[0] > -1e-250 && hi[0] == f64::INFINITY, "[{lo:?}, {hi:?}]");
    let (lo, hi) = compute_bounds(&net, &[1e110], &[1e110], BoundMethod::Ibp).expect("bounds");
    assert!(!lo[0].is_nan() && lo[0] <= 1e110 && hi[0] >= 1e110, "[{lo:?}, {hi:?}]");
    let (lo, hi) = compute_bounds(&net, &[1e-110], &[1e-110], BoundMethod::Ibp).expect("bounds");
    assert!(lo[0] <= 1e-110 && hi[0] >= 1e-110 && hi[0] - lo[0] < 1e-120, "[{lo:?}, {hi:?}]");
}

/// Through the run-time monitor: the record of an overflowing network says `"unbounded": true`
/// and writes the infinite side as `null`; a record with finite bounds says `false`.
#[test]
fn the_stream_says_when_a_state_is_unbounded() {
    use boundwatch::runtime::{run_stream, RuntimeConfig};
    let names = ["y1".to_string()];
    let csv = "t,y1\n0,0\n1,0\n2,0\n";
    let run = |model: &Model, gain: &Gain| -> Vec<serde_json::Value> {
        let config =
            RuntimeConfig { model, gain, options: ObserverOptions::default(), safety: &[], output_names: &names };
        let mut out = Vec::new();
        run_stream(config, std::io::BufReader::new(csv.as_bytes()), &mut out).expect("stream");
        String::from_utf8(out).expect("utf-8").lines().map(|l| serde_json::from_str(l).expect("JSON")).collect()
    };
    let (model, gain) = scalar(0.9, 1e110, 0.01, overflowing_network(), 1.0, NetworkInput::StateInterval, 0.0);
    let records = run(&model, &gain);
    assert_eq!(records.len(), 3);
    assert!(records.iter().all(|r| r["unbounded"] == true), "{records:?}");
    assert!(records[0]["x_pred_upper"][0].is_null(), "{}", records[0]);
    let (model, gain) = scalar(0.9, 1.0, 0.01, zero_network(), 1.0, NetworkInput::StateInterval, 0.0);
    assert!(run(&model, &gain).iter().all(|r| r["unbounded"] == false));
}
