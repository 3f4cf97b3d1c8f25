//! Criterion benchmarks of network bounds over a box, IBP and CROWN side by side: the 5×20
//! ReLU network of the tests (5 inputs, radius 0.1 around its operating point) and the
//! shipped 5-20-1 tanh ACC controller.

#[path = "../tests/support/relu_5x20.rs"]
mod relu_5x20;

use boundwatch::bounds::{BoundMethod, NetworkBounds};
use boundwatch::io::SystemFile;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn bench_network(c: &mut Criterion, name: &str, net: &boundwatch::network::Network, lower: &[f64], upper: &[f64]) {
    let mut group = c.benchmark_group(name);
    for method in [BoundMethod::Ibp, BoundMethod::Crown] {
        let mut compiled = NetworkBounds::new(net, method);
        let (mut lo, mut hi) = (vec![0.0; net.outputs()], vec![0.0; net.outputs()]);
        group.bench_function(method.name(), |b| {
            b.iter(|| {
                compiled.bound(black_box(lower), black_box(upper), &mut lo, &mut hi);
                black_box(hi[0]);
            })
        });
    }
    group.finish();
}

fn bounds(c: &mut Criterion) {
    let relu = relu_5x20::relu_5x20(7);
    let lower: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|v| v - 0.1).collect();
    let upper: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|v| v + 0.1).collect();
    bench_network(c, "relu_5x20_radius_0.1", &relu, &lower, &upper);
    let lower: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|v| v - 1.0).collect();
    let upper: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|v| v + 1.0).collect();
    bench_network(c, "relu_5x20_radius_1", &relu, &lower, &upper);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let acc = SystemFile::load(&path, None).expect("example loads");
    let net = &acc.model.coupling.network;
    let lower = [30.0, 1.4, 20.0, 40.0, -1.0];
    let upper = [30.0, 1.4, 21.0, 41.0, 1.0];
    bench_network(c, "acc_tanh_5_20_1", net, &lower, &upper);
}

criterion_group!(benches, bounds);
criterion_main!(benches);
