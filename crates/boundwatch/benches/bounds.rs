//! Criterion benchmarks of network bounds over a box, IBP and CROWN side by side: the 5×20
//! ReLU network of the tests (5 inputs, radius 0.1 and 1 around its operating point), the
//! shipped 5-20-1 tanh ACC controller and the 5-20-20-1 ReLU one; and one ACC observer step
//! per bound method with either controller reading the state interval (with the measured
//! input the network's input is a point, which both methods bound the same single-pass way).

#[path = "../tests/support/relu_5x20.rs"]
mod relu_5x20;

use boundwatch::bounds::{BoundMethod, NetworkBounds};
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::system::NetworkInput;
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
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let acc = SystemFile::load(&examples.join("acc.toml"), None).expect("example loads");
    let lower = [30.0, 1.4, 20.0, 40.0, -1.0];
    let upper = [30.0, 1.4, 21.0, 41.0, 1.0];
    bench_network(c, "acc_tanh_5_20_1", &acc.model.coupling.network, &lower, &upper);
    let relu = boundwatch::io::load_network(&examples.join("acc_controller_relu.json")).expect("example loads");
    bench_network(c, "acc_relu_5_20_20_1", &relu, &lower, &upper);
}

/// One step of the ACC observer (6 states) whose controller reads the state interval, per
/// controller and bound method.
fn observer_step(c: &mut Criterion) {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut group = c.benchmark_group("acc_observer_step_state_interval_input");
    for (controller, network) in [("tanh_5_20_1", None), ("relu_5_20_20_1", Some("acc_controller_relu.json"))] {
        let network = network.map(|file| examples.join(file));
        let spec = SystemFile::load(&examples.join("acc.toml"), network.as_deref()).expect("example loads");
        let gain = design(&spec.model, &spec.design).expect("design");
        let mut model = spec.model.clone();
        model.coupling.source = NetworkInput::StateInterval;
        let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
        let y = [50.0, 20.0, 0.1, 10.0, 20.0, -0.1];
        for method in [BoundMethod::Ibp, BoundMethod::Crown] {
            let options = ObserverOptions { bound_method: method, ..spec.options };
            let mut obs = Observer::new(&model, &gain, options).expect("observer");
            group.bench_function(format!("{controller}_{}", method.name()), |b| {
                b.iter(|| {
                    let s = obs.step(black_box(&y), &u_lo, &u_hi).expect("step");
                    black_box(s.x_pred().upper()[0]);
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bounds, observer_step);
criterion_main!(benches);
