//! Property tests of every soundness claim: network bounds against dense sampling, and the
//! observer on random systems, random networks and random disturbances (uniform and at the
//! vertices of their boxes), over more than 10⁵ steps in total.

#[path = "support/random.rs"]
mod random;

use boundwatch::bounds::{compute_bounds, BoundMethod, NetworkBounds};
use boundwatch::design::{spectral_radius, Gain};
use boundwatch::network::Network;
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::{observability_rank, BoxBounds, Model, NetworkInput};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use random::{random_box, random_model, random_network, sample_in};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// IBP contains f(z) for every sampled z in the box, vertices included.
    #[test]
    fn ibp_contains_every_sample(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 1 + (rng.next_u64() % 5) as usize;
        let outputs = 1 + (rng.next_u64() % 3) as usize;
        let net = random_network(&mut rng, inputs, outputs, 3, 2.0, None);
        let b = random_box(&mut rng, inputs, 3.0, 2.0, 0.0);
        let (lo, hi) = compute_bounds(&net, &b.lower, &b.upper, BoundMethod::Ibp).unwrap();
        contains_samples(&mut rng, &net, &b, &lo, &hi, 400)?;
    }

    /// Inputs folded into the first stage as a constant box ([`NetworkBounds::fix_inputs`],
    /// as the observer does with the noise box): the bounds over the other inputs contain f
    /// for every sample of the whole box, and are as tight as propagating the full box (up to
    /// rounding).
    #[test]
    fn fixed_inputs_keep_ibp_sound_and_as_tight(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 2 + (rng.next_u64() % 6) as usize;
        let fixed = 1 + (rng.next_u64() % (inputs as u64 - 1)) as usize;
        let start = (rng.next_u64() % (inputs - fixed + 1) as u64) as usize;
        let outputs = 1 + (rng.next_u64() % 3) as usize;
        let net = random_network(&mut rng, inputs, outputs, 3, 2.0, None);
        let b = random_box(&mut rng, inputs, 3.0, 2.0, 0.0);
        let mut folded = NetworkBounds::new(&net, BoundMethod::Ibp);
        prop_assert!(folded.fix_inputs(start, &b.lower[start..start + fixed], &b.upper[start..start + fixed]));
        prop_assert_eq!(folded.inputs(), inputs - fixed);
        let rest = |v: &[f64]| -> Vec<f64> { v[..start].iter().chain(&v[start + fixed..]).copied().collect() };
        let (lo_in, hi_in) = (rest(&b.lower), rest(&b.upper));
        let (mut lo, mut hi) = (vec![0.0; outputs], vec![0.0; outputs]);
        folded.bound(&lo_in, &hi_in, &mut lo, &mut hi);
        let (full_lo, full_hi) = compute_bounds(&net, &b.lower, &b.upper, BoundMethod::Ibp).unwrap();
        for i in 0..outputs {
            let slack = 1e-9 * (1.0 + full_hi[i].abs().max(full_lo[i].abs()));
            prop_assert!(lo[i] >= full_lo[i] - slack && hi[i] <= full_hi[i] + slack, "output {i}: [{}, {}] vs [{}, {}]", lo[i], hi[i], full_lo[i], full_hi[i]);
        }
        contains_samples(&mut rng, &net, &b, &lo, &hi, 300)?;
        // CROWN keeps its whole input box
        prop_assert!(!NetworkBounds::new(&net, BoundMethod::Crown).fix_inputs(start, &b.lower[..fixed], &b.upper[..fixed]));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// At a point input (a measured y, a known u) the single-pass bound contains f(z) and is
    /// narrow; with large weights and inputs the entrywise propagation takes over and is just
    /// as sound.
    #[test]
    fn point_bounds_contain_the_value(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 1 + (rng.next_u64() % 6) as usize;
        let outputs = 1 + (rng.next_u64() % 3) as usize;
        let scale = [0.5, 2.0, 50.0][(rng.next_u64() % 3) as usize];
        let size = [1.0, 1e3, 1e6][(rng.next_u64() % 3) as usize];
        let net = random_network(&mut rng, inputs, outputs, 3, scale, None);
        let z: Vec<f64> = (0..inputs).map(|_| rng.uniform(-size, size)).collect();
        let (lo, hi) = compute_bounds(&net, &z, &z, BoundMethod::Ibp).unwrap();
        let f = net.eval(&z);
        for i in 0..outputs {
            prop_assert!(lo[i] <= f[i] && f[i] <= hi[i], "output {i}: {} not in [{}, {}]", f[i], lo[i], hi[i]);
            if scale <= 2.0 && size <= 1e3 {
                prop_assert!(hi[i] - lo[i] <= 1e-6 * (1.0 + f[i].abs()) + 1e-9, "output {i}: [{}, {}]", lo[i], hi[i]);
            }
        }
    }
}

/// f(z) lies in [lo, hi] for `count` samples z of the box `b`, every second one a vertex.
fn contains_samples(
    rng: &mut Rng,
    net: &Network,
    b: &BoxBounds,
    lo: &[f64],
    hi: &[f64],
    count: usize,
) -> Result<(), TestCaseError> {
    for s in 0..count {
        let z = sample_in(rng, b, s % 2 == 0);
        let f = net.eval(&z);
        for i in 0..f.len() {
            prop_assert!(lo[i] <= f[i] && f[i] <= hi[i], "output {i}: {} not in [{}, {}]", f[i], lo[i], hi[i]);
        }
    }
    Ok(())
}

/// A folded box wider than MAX reaches only the rows that use it, and a box whose ends differ
/// in length is refused.
#[test]
fn fixed_inputs_reach_only_their_rows() {
    use boundwatch::network::{Activation, Layer};
    // row 0 reads input 0 only, row 1 reads input 1 only
    let layer = Layer::new(vec![0.5, 0.0, 0.0, 2.0], vec![0.1, -0.1], 2, Activation::Tanh, "layer").unwrap();
    let net = Network::new(vec![layer]).unwrap();
    let mut folded = NetworkBounds::new(&net, BoundMethod::Ibp);
    assert!(!folded.fix_inputs(1, &[-1e308], &[]));
    assert!(folded.fix_inputs(1, &[-1e308], &[1e308]));
    let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    folded.bound(&[0.5], &[0.6], &mut lo, &mut hi);
    let (full_lo, full_hi) = compute_bounds(&net, &[0.5, -1e308], &[0.6, 1e308], BoundMethod::Ibp).unwrap();
    assert!(lo[0] >= full_lo[0] - 1e-12 && hi[0] <= full_hi[0] + 1e-12, "row 0: [{}, {}]", lo[0], hi[0]);
    assert!(hi[0] - lo[0] < 0.1, "row 0 lost its bound: [{}, {}]", lo[0], hi[0]);
    assert!(lo[1] <= -1.0 + 1e-12 && hi[1] >= 1.0 - 1e-12, "row 1: [{}, {}]", lo[1], hi[1]);
}

/// A random plant with a valid gain: Ao ≥ 0 with ρ(Ao) < 1, A = Ao + L C. With m = 0 or a
/// degenerate u box the network reading y is bounded at a point.
struct Case {
    model: Model,
    gain: Gain,
    vertices: bool,
    refine: bool,
    /// The network bound method (a quarter CROWN).
    method: BoundMethod,
}

fn random_case(seed: u64) -> Option<Case> {
    let mut rng = Rng::new(seed);
    let n = 1 + (rng.next_u64() % 5) as usize;
    let p = 1 + (rng.next_u64() % n as u64) as usize;
    let m = (rng.next_u64() % 3) as usize;
    let q = (rng.next_u64() % 2) as usize;
    let mut ao = DMatrix::from_fn(n, n, |_, _| rng.uniform(0.01, 1.0));
    let target = rng.uniform(0.2, 0.9);
    ao *= target / spectral_radius(&ao);
    let c = if rng.next_u64().is_multiple_of(3) {
        DMatrix::from_fn(p, n, |i, j| if i == j { 1.0 } else { 0.0 })
    } else {
        DMatrix::from_fn(p, n, |_, _| rng.uniform(-1.0, 1.0))
    };
    let l = DMatrix::from_fn(n, p, |_, _| rng.uniform(-0.4, 0.4));
    let a = &ao + &l * &c;
    if spectral_radius(&a) >= 0.98 || observability_rank(&a, &c) < n {
        return None;
    }
    let model = random_model(&mut rng, a, c, m, q)?;
    let gain = Gain::verify(&model, l).ok()?;
    if model.coupling.source == NetworkInput::StateInterval && gain.coupled_spectral_radius() >= 1.0 {
        return None;
    }
    let (vertices, refine) = (rng.next_u64().is_multiple_of(2), rng.next_u64().is_multiple_of(2));
    let method = if rng.next_u64().is_multiple_of(4) { BoundMethod::Crown } else { BoundMethod::Ibp };
    Some(Case { model, gain, vertices, refine, method })
}

const STEPS: usize = 250;

fn run_case(case: &Case, seed: u64) -> Result<usize, TestCaseError> {
    let Case { model, gain, vertices, refine, method } = case;
    let options = ObserverOptions { refine_with_measurement: *refine, bound_method: *method, ..Default::default() };
    let mut obs = Observer::new(model, gain, options).unwrap();
    let mut rng = Rng::new(seed ^ 0xABCD);
    let b = &model.bounds;
    let mut x = sample_in(&mut rng, &b.x0, *vertices);
    let mut steps = 0;
    for t in 0..STEPS {
        let v = sample_in(&mut rng, &b.v, *vertices);
        let u = sample_in(&mut rng, &b.u, *vertices);
        let w = sample_in(&mut rng, &b.w, *vertices);
        let d = sample_in(&mut rng, &b.d, *vertices);
        let y: Vec<f64> =
            (0..model.p()).map(|i| (0..model.n()).map(|j| model.c[(i, j)] * x[j]).sum::<f64>() + v[i]).collect();
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let skip = t % 17 == 16; // a missing sample now and then
        let step = if skip {
            obs.step_without_measurement(&b.u.lower, &b.u.upper)
        } else {
            obs.step(&y, &b.u.lower, &b.u.upper)
        }
        .unwrap();
        for i in 0..model.n() {
            let (lo, hi) = step.x().get(i);
            prop_assert!(lo.is_finite() && hi.is_finite());
            prop_assert!(lo <= x[i] && x[i] <= hi, "t={t} state {i}: {} not in [{lo}, {hi}]", x[i]);
            let (lo, hi) = step.x_pred().get(i);
            prop_assert!(lo <= x_next[i] && x_next[i] <= hi, "t={t} prediction {i}");
        }
        prop_assert!(!step.faults().iter().any(|f| *f), "false alarm at t={t}");
        steps += 1;
        x = x_next;
    }
    Ok(steps)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(520))]

    /// Zero containment violations and zero false alarms on random systems.
    #[test]
    fn observer_contains_the_truth(seed in any::<u64>()) {
        let Some(case) = random_case(seed) else { return Ok(()); };
        run_case(&case, seed)?;
    }
}

#[test]
fn property_runs_cover_enough_steps() {
    // The property above skips seeds that give no valid case; check enough remain.
    let mut total = 0;
    for seed in 0..520u64 {
        if let Some(case) = random_case(seed.wrapping_mul(0x9E37_79B9)) {
            total += run_case(&case, seed).unwrap();
        }
    }
    println!("{total} observer steps checked");
    assert!(total >= 100_000, "only {total} steps");
}
