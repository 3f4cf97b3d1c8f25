//! Criterion benchmark: one step of the ACC bank of observers (max_faulty = 1: the nominal
//! observer and one per channel, p + 1 = 7 observer updates), healthy and during a proven fault.

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::observer::bank::{Bank, FaultModel};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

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
    group.finish();
}

criterion_group!(benches, bank_step);
criterion_main!(benches);
