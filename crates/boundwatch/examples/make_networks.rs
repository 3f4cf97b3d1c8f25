//! Writes the networks shipped in `examples/` (deterministic: same files on every machine).
//!
//! `cargo run --release -p boundwatch --example make_networks -- examples`
//!
//! - `numerical_net.json`: the 3-5-2 tanh network Φ of the numerical example. The paper does
//!   not publish its weights; these are drawn from a fixed-seed generator (hidden weights and
//!   biases uniform in [−1, 1] and [−0.5, 0.5], output weights uniform in [−1, 1], zero output
//!   bias).
//! - `acc_controller.json`: the 5-20-1 tanh ACC controller, trained by imitation of the ACC
//!   law (see `boundwatch::scenario::acc::train_controller`).

use boundwatch::io::to_json;
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use std::path::PathBuf;

fn numerical_network() -> Network {
    let mut rng = Rng::new(20_250_501);
    let w1: Vec<f64> = (0..15).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let b1: Vec<f64> = (0..5).map(|_| rng.uniform(-0.5, 0.5)).collect();
    let w2: Vec<f64> = (0..10).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let hidden = Layer::new(w1, b1, 3, Activation::Tanh, "hidden").expect("valid layer");
    let output = Layer::new(w2, vec![0.0; 2], 5, Activation::Linear, "output").expect("valid layer");
    Network::new(vec![hidden, output]).expect("valid network")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "examples".into()));
    std::fs::write(dir.join("numerical_net.json"), to_json(&numerical_network()) + "\n")?;
    let (controller, report) = boundwatch::scenario::acc::train_controller()?;
    std::fs::write(dir.join("acc_controller.json"), to_json(&controller) + "\n")?;
    println!("wrote numerical_net.json and acc_controller.json ({report})");
    Ok(())
}
