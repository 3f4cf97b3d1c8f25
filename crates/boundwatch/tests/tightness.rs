//! Tightness of the set-membership estimator against the exact limit (docs/method.md §9.1): on
//! fault-free ACC streams with the paper's controller (measured input), its interval of x\[K\]
//! from rows 0..K−1 against the exact LP hull, at K = 150 and 400: within 2× on every state
//! (measured at most 1.85×, on p_l, with the strips' factor narrowing; 2.25× without it).

use boundwatch::bounds::BoundMethod;
use boundwatch::config::SystemFile;
use boundwatch::limit::{hull, LimitSettings, Sample};
use boundwatch::observer::setmember::{SetMember, SetMemberOptions, DEFAULT_GENERATORS_PER_STATE};
use boundwatch::scenario::{next_state, Rng};
use std::path::Path;

#[path = "support/random.rs"]
mod random;
use random::sample_in;

/// The ACC closed loop with `spec`'s controller: noise uniform in its boxes, lead command
/// 0.6 sin(2πt/40 s), from the paper's initial state; the estimator's predictions contain the
/// truth. Returns the samples and, per sample k, the prediction of x\[k+1\] (lower, upper).
#[allow(clippy::type_complexity)]
fn acc_run(spec: &SystemFile, generators: usize, steps: usize, seed: u64) -> (Vec<Sample>, Vec<(Vec<f64>, Vec<f64>)>) {
    let model = &spec.model;
    let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
    let mut est = SetMember::new(model, None, options).unwrap();
    let mut rng = Rng::new(seed);
    let b = &model.bounds;
    let u = b.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let (mut samples, mut predictions) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let v = sample_in(&mut rng, &b.v, false);
        let w = sample_in(&mut rng, &b.w, false);
        let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let step = est.step(&y, &u, &u).unwrap();
        for (i, x) in x_next.iter().enumerate() {
            let (lo, hi) = step.x_pred().get(i);
            assert!(lo <= *x && *x <= hi, "k={k} prediction {i}: {x} not in [{lo}, {hi}]");
        }
        predictions.push((step.x_pred().lower().to_vec(), step.x_pred().upper().to_vec()));
        samples.push(Sample { index: k as u64, y, u: Some(u.clone()) });
        x = x_next;
    }
    (samples, predictions)
}

fn show(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(" ")
}

/// Widths of the estimator and of the exact hull of x\[K\] from rows 0..K−1, and their ratios.
fn ratios(spec: &SystemFile, samples: &[Sample], predictions: &[(Vec<f64>, Vec<f64>)], k: usize) -> Vec<f64> {
    let h = hull(&spec.model, &samples[..k], k as u64, &[], &LimitSettings::default()).unwrap().unwrap();
    assert!(h.solved(), "{h:?}");
    let limit = h.widths();
    let (lo, hi) = &predictions[k - 1];
    let width: Vec<f64> = lo.iter().zip(hi).map(|(l, u)| u - l).collect();
    let ratio: Vec<f64> = width.iter().zip(&limit).map(|(w, l)| w / l).collect();
    println!("K = {k}: exact hull {}", show(&limit));
    println!("K = {k}: estimator  {}", show(&width));
    println!("K = {k}: ratio      {}", show(&ratio));
    // containment of the LP's primal values (up to the solver's residuals)
    for i in 0..lo.len() {
        let slack = 1e-8 * (1.0 + h.upper[i].value.abs()) + 1e3 * h.violation();
        assert!(lo[i] <= h.lower[i].value + slack && h.upper[i].value <= hi[i] + slack, "K = {k} state {i}");
    }
    ratio
}

/// Four seeds, K = 150 and 400, the default budget (or `BOUNDWATCH_GENERATORS`); the widths and
/// ratios are printed.
#[test]
#[ignore = "needs ../shared/models/acc_tanh20_xiang.onnx (or under BOUNDWATCH_SHARED): the paper's controller; CI runs it with --ignored"]
fn acc_paper_controller_against_the_exact_hull() {
    let shared = std::env::var_os("BOUNDWATCH_SHARED")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let network = shared.join("models/acc_tanh20_xiang.onnx");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let spec = SystemFile::load(&path, Some(&network)).unwrap();
    let generators: usize = std::env::var("BOUNDWATCH_GENERATORS")
        .ok()
        .and_then(|g| g.parse().ok())
        .unwrap_or(DEFAULT_GENERATORS_PER_STATE * spec.model.n());
    let mut worst: Vec<(u64, usize, usize, f64)> = Vec::new();
    for seed in [1u64, 2, 3, 4] {
        let (samples, predictions) = acc_run(&spec, generators, 400, seed);
        for k in [150, 400] {
            let ratio = ratios(&spec, &samples, &predictions, k);
            for (i, r) in ratio.iter().enumerate() {
                if *r > 2.0 {
                    worst.push((seed, k, i, *r));
                }
            }
        }
    }
    assert!(worst.is_empty(), "above the target ratio to the exact hull (seed, K, state, ratio): {worst:?}");
}
