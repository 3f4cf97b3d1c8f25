//! A deterministic 5-input ReLU network with five hidden layers of 20 neurons and one linear
//! output (the shape of the ACC controller of the verification benchmarks, weights of our own:
//! He-uniform from a fixed seed), and its operating point. Shared by tests/crown.rs and
//! benches/bounds.rs.

use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;

/// The operating point: v_set, T_gap, v_ego, d_rel, v_rel of an ACC controller.
pub const OPERATING_POINT: [f64; 5] = [30.0, 1.4, 25.0, 40.0, -1.0];

/// The network; `seed` picks the weights.
pub fn relu_5x20(seed: u64) -> Network {
    let mut rng = Rng::new(seed);
    let widths = [5, 20, 20, 20, 20, 20, 1];
    let mut layers = Vec::new();
    for k in 0..widths.len() - 1 {
        let (inputs, outputs) = (widths[k], widths[k + 1]);
        let limit = (6.0 / inputs as f64).sqrt() * if k == 0 { 0.05 } else { 1.0 };
        let w = (0..inputs * outputs).map(|_| rng.uniform(-limit, limit)).collect();
        let b = (0..outputs).map(|_| rng.uniform(-0.1, 0.1)).collect();
        let act = if k + 2 == widths.len() { Activation::Linear } else { Activation::Relu };
        layers.push(Layer::new(w, b, inputs, act, "relu_5x20").expect("valid layer"));
    }
    Network::new(layers).expect("valid network")
}
