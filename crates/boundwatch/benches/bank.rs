//! Criterion benchmark: one step of the ACC bank of observers (max_faulty = 1: the nominal
//! observer and one per channel, p + 1 = 7 hypotheses), healthy and during a proven fault; and
//! the bank on tight members (`[observer] kind = "zonotope"`: each hypothesis also runs a
//! set-membership estimator, 24 generators) along a simulated fault-free closed-loop stream,
//! beside the interval members on the same stream.

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::observer::bank::{Bank, FaultModel};
use boundwatch::observer::Estimator;
use boundwatch::scenario::{next_state, Rng};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

/// Samples of the simulated stream the tight bank steps through (then it restarts).
const STREAM: usize = 4000;

fn bank_step(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let spec = SystemFile::load(&path, None).expect("example loads");
    let gain = design(&spec.model, &spec.design).expect("design");
    let faults = FaultModel::default();
    let mut bank = Bank::design(&spec.model, &gain, &spec.design, spec.options, &faults).expect("bank");
    let (u_lo, u_hi) = (spec.model.bounds.u.lower.clone(), spec.model.bounds.u.upper.clone());
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut group = c.benchmark_group("bank_step");
    group.bench_function("acc_7_observers_measured_input", |b| {
        b.iter(|| {
            let s = bank.step(black_box(&y), &u_lo, &u_hi).unwrap();
            black_box(s.tolerant.x_pred().upper()[0]);
        })
    });
    // a fault-free closed loop (noise uniform in its box, lead command 0.6 sin(2πt/40 s))
    let model = &spec.model;
    let b = &model.bounds;
    let mut rng = Rng::new(1);
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut stream = Vec::with_capacity(STREAM);
    for k in 0..STREAM {
        let v: Vec<f64> = (0..6).map(|i| rng.uniform(b.v.lower[i], b.v.upper[i])).collect();
        let w: Vec<f64> = (0..6).map(|i| rng.uniform(b.w.lower[i], b.w.upper[i])).collect();
        let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
        let y = model.output(&x, &v);
        x = next_state(model, &x, &y, &u_lo, &d, &w);
        stream.push(y);
    }
    let mut tight_options = spec.options;
    tight_options.estimator = Estimator::Zonotope { generators: 24 };
    for (name, options) in
        [("acc_7_interval_members_stream", spec.options), ("acc_7_tight_members_stream", tight_options)]
    {
        let mut bank = Bank::design(model, &gain, &spec.design, options, &faults).expect("bank");
        let mut k = 0;
        group.bench_function(name, |bencher| {
            bencher.iter(|| {
                if k == STREAM {
                    bank.reset();
                    k = 0;
                }
                let s = bank.step(black_box(&stream[k]), &u_lo, &u_hi).unwrap();
                black_box(s.tolerant.x_pred().upper()[0]);
                k += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bank_step);
criterion_main!(benches);
