//! Gains for width (docs/method.md §9.3): the certified steady width of the Luenberger/zonotope error
//! contains every error the recursion reaches (vertex disturbances, long runs), bounds the
//! plainly summed series from above and tightly, and the design beats the interval observer's
//! gain on the ACC.

#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::config::SystemFile;
use boundwatch::design::{design, design_width, spectral_radius, steady_width, WidthSettings};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::system::{Bounds, Coupling, Model};
use nalgebra::DMatrix;
use proptest::prelude::*;
use random::{random_box, sample_in};
use std::path::Path;

/// A random linear plant (a network of zero weights) and a gain L with ρ(A − L C) < 0.95
/// (no sign condition).
fn random_case(seed: u64) -> Option<(Model, DMatrix<f64>)> {
    let mut rng = Rng::new(seed);
    let n = 1 + (rng.next_u64() % 4) as usize;
    let p = 1 + (rng.next_u64() % n as u64) as usize;
    let q = (rng.next_u64() % 2) as usize;
    let a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
    let c = DMatrix::from_fn(p, n, |_, _| rng.uniform(-1.0, 1.0));
    let l = DMatrix::from_fn(n, p, |_, _| rng.uniform(-1.0, 1.0));
    if spectral_radius(&(&a - &l * &c)) >= 0.95 {
        return None;
    }
    let network =
        Network::new(vec![Layer::new(vec![0.0; n * p], vec![0.0; n], p, Activation::Linear, "zero").ok()?]).ok()?;
    let coupling = Coupling::reading_measurement(network, DMatrix::zeros(n, n));
    let bounds = Bounds {
        x0: random_box(&mut rng, n, 1.0, 0.5, 0.0),
        u: random_box(&mut rng, 0, 1.0, 0.5, 0.0),
        w: random_box(&mut rng, n, 0.05, 0.05, 0.0),
        v: random_box(&mut rng, p, 0.05, 0.05, 0.0),
        d: random_box(&mut rng, q, 0.5, 0.5, 0.0),
    };
    let e = DMatrix::from_fn(n, q, |_, _| rng.uniform(-0.5, 0.5));
    let model = Model::new(a, c, e, 0.1, coupling, bounds).ok()?;
    Some((model, l))
}

/// The error recursion e⁺ = M e + (w − w_c) + E (d − d_c) − L (v − v_c) from e = 0 (centred
/// boxes: the centres move the estimator's centre, not its error set) for `steps` steps stays
/// within half the certified steady width. Returns the number of steps checked.
fn run_case(model: &Model, l: &DMatrix<f64>, seed: u64, vertices: bool) -> Result<usize, TestCaseError> {
    let steady = steady_width(model, l, 20_000).expect("ρ(M) < 0.95 is certified");
    let (n, p, q) = (model.n(), model.p(), model.e.ncols());
    let m = &model.a - l * &model.c;
    let b = &model.bounds;
    let centre = |lo: &[f64], hi: &[f64]| lo.iter().zip(hi).map(|(l, u)| 0.5 * (l + u)).collect::<Vec<f64>>();
    let (wc, vc, dc) = (centre(&b.w.lower, &b.w.upper), centre(&b.v.lower, &b.v.upper), centre(&b.d.lower, &b.d.upper));
    let mut rng = Rng::new(seed ^ 0xE440);
    let mut e = vec![0.0; n];
    const STEPS: usize = 600;
    for t in 0..STEPS {
        let w = sample_in(&mut rng, &b.w, vertices);
        let v = sample_in(&mut rng, &b.v, vertices);
        let d = sample_in(&mut rng, &b.d, vertices);
        e = (0..n)
            .map(|i| {
                let me: f64 = (0..n).map(|j| m[(i, j)] * e[j]).sum();
                let ed: f64 = (0..q).map(|j| model.e[(i, j)] * (d[j] - dc[j])).sum();
                let lv: f64 = (0..p).map(|j| l[(i, j)] * (v[j] - vc[j])).sum();
                me + (w[i] - wc[i]) + ed - lv
            })
            .collect();
        for i in 0..n {
            // the simulation's own rounding: a few ulps of the terms
            let slack = 1e-12 * (1.0 + steady.width[i]);
            prop_assert!(
                e[i].abs() <= 0.5 * steady.width[i] + slack,
                "t={t} state {i}: |e| = {} > {}",
                e[i].abs(),
                0.5 * steady.width[i]
            );
        }
    }
    Ok(STEPS)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The certified steady width contains every error the recursion reaches.
    #[test]
    fn steady_width_contains_the_error(seed in any::<u64>(), vertices in any::<bool>()) {
        if let Some((model, l)) = random_case(seed) {
            run_case(&model, &l, seed, vertices)?;
        }
    }
}

#[test]
fn property_runs_cover_enough_steps() {
    let mut total = 0;
    for seed in 0..200u64 {
        if let Some((model, l)) = random_case(seed.wrapping_mul(0x9E37_79B9)) {
            total += run_case(&model, &l, seed, seed % 2 == 0).unwrap();
        }
    }
    println!("{total} error steps checked");
    assert!(total >= 30_000, "only {total} steps");
}

#[test]
fn steady_width_bounds_the_summed_series_tightly() {
    let mut checked = 0;
    for seed in 0..100u64 {
        let Some((model, l)) = random_case(seed ^ 0x77) else { continue };
        let steady = steady_width(&model, &l, 20_000).unwrap();
        // the series summed plainly far beyond the certificate's terms
        let m = &model.a - &l * &model.c;
        let (n, p, q) = (model.n(), model.p(), model.e.ncols());
        let b = &model.bounds;
        let mut g = DMatrix::zeros(n, n + q + p);
        for i in 0..n {
            g[(i, i)] = 0.5 * (b.w.upper[i] - b.w.lower[i]);
            for j in 0..q {
                g[(i, n + j)] = model.e[(i, j)] * 0.5 * (b.d.upper[j] - b.d.lower[j]);
            }
            for k in 0..p {
                g[(i, n + q + k)] = l[(i, k)] * 0.5 * (b.v.upper[k] - b.v.lower[k]);
            }
        }
        let mut s = g.abs().column_sum();
        for _ in 0..5000 {
            g = &m * &g;
            s += g.abs().column_sum();
        }
        for i in 0..n {
            let plain = 2.0 * s[i];
            assert!(steady.width[i] >= plain * (1.0 - 1e-12), "seed {seed} state {i}: {} < {plain}", steady.width[i]);
            assert!(
                steady.width[i] <= plain * (1.0 + 1e-5) + 1e-300,
                "seed {seed} state {i}: {} ≫ {plain}",
                steady.width[i]
            );
        }
        assert!(steady.tail_norm < 1.0 && steady.spectral_radius <= 1.0);
        assert!(steady.spectral_radius >= spectral_radius(&m) * (1.0 - 1e-9));
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} cases");
}

#[test]
fn acc_width_gain_beats_the_interval_gain_and_reaches_the_model_alone_on_a_e() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let current = steady_width(&spec.model, gain.l(), 20_000).unwrap();
    let settings = WidthSettings { start: Some(gain.l().clone()), ..WidthSettings::default() };
    let designed = design_width(&spec.model, &settings).unwrap();
    for i in 0..spec.model.n() {
        assert!(designed.steady.width[i] <= current.width[i] * (1.0 + 1e-9), "state {i}");
    }
    // a_e: with no correction from its sensor, the model alone: 2 w̄ / (1 − e^{−2 ts})
    let alone = 2.0 * 1e-6 / (1.0 - (-2.0f64 * 0.05).exp());
    assert!(designed.steady.width[5] < 1.05 * alone, "{:?}", designed.steady.width);
    assert!(current.width[5] > 50.0 * alone);
    // an unmeasured integrator (the lead's position without its sensor): no stable M
    let reduced = spec.model.without_outputs(&[0]).unwrap();
    let e = design_width(&reduced, &WidthSettings::default()).unwrap_err();
    assert!(e.to_string().contains("spectral radius"), "{e}");
    let bad = steady_width(&spec.model, &DMatrix::zeros(6, 5), 100).unwrap_err();
    assert!(bad.to_string().contains("must be 6×6"), "{bad}");
}
