//! Writes the networks shipped in `examples/` (deterministic: same files on every machine).
//!
//! `cargo run --release -p boundwatch-study --example make_networks -- examples`
//!
//! - `numerical_net.json`: the 3-5-2 tanh network Φ of the numerical example. The paper does
//!   not publish its weights; these are drawn from a fixed-seed generator (hidden weights and
//!   biases uniform in [−1, 1] and [−0.5, 0.5], output weights uniform in [−1, 1], zero output
//!   bias).
//! - `acc_controller.json` (and the same network as `acc_controller.onnx`, float64 weights):
//!   the 5-20-1 tanh ACC controller, trained by imitation of the ACC
//!   law ([`acc_law`]): deterministic full-batch Adam from a fixed seed, input
//!   normalisation folded into the first layer.

use boundwatch::io::to_json;
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch_study::acc::{acc_law, imitation_input};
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

/// Trains the 5-20-1 tanh controller by imitation of [`acc_law`] (deterministic: fixed seed,
/// full-batch Adam). Returns the network (input normalisation folded into the first layer)
/// and a one-line report of the fit.
fn train_controller() -> Result<(Network, String), boundwatch::Error> {
    const HIDDEN: usize = 20;
    const SAMPLES: usize = 6000;
    const EPOCHS: usize = 6000;
    let centre = [30.0, 1.4, 20.0, 60.0, 0.0];
    let scale = [5.0, 0.4, 20.0, 60.0, 10.0];
    let mut rng = Rng::new(2021);
    let mut xs = Vec::with_capacity(SAMPLES * 5);
    let mut ts = Vec::with_capacity(SAMPLES);
    for _ in 0..SAMPLES {
        let z = imitation_input(&mut rng);
        ts.push(acc_law(&z));
        xs.extend((0..5).map(|i| (z[i] - centre[i]) / scale[i]));
    }
    // parameters: w1 (20×5), b1 (20), w2 (20), b2
    let mut params: Vec<f64> = Vec::new();
    params.extend((0..HIDDEN * 5).map(|_| rng.uniform(-1.0, 1.0) / 5f64.sqrt()));
    params.extend((0..HIDDEN).map(|_| rng.uniform(-0.5, 0.5)));
    params.extend((0..HIDDEN).map(|_| rng.uniform(-1.0, 1.0) / (HIDDEN as f64).sqrt()));
    params.push(0.0);
    let (o_b1, o_w2, o_b2) = (HIDDEN * 5, HIDDEN * 6, HIDDEN * 7);
    let mut m1 = vec![0.0; params.len()];
    let mut m2 = vec![0.0; params.len()];
    let mut grad = vec![0.0; params.len()];
    let mut hidden = [0.0; HIDDEN];
    let (beta1, beta2, lr) = (0.9f64, 0.999f64, 0.01);
    let mut loss = 0.0;
    for epoch in 1..=EPOCHS {
        grad.iter_mut().for_each(|g| *g = 0.0);
        loss = 0.0;
        for s in 0..SAMPLES {
            let x = &xs[s * 5..s * 5 + 5];
            let mut out = params[o_b2];
            for h in 0..HIDDEN {
                let pre: f64 = (0..5).map(|i| params[h * 5 + i] * x[i]).sum::<f64>() + params[o_b1 + h];
                hidden[h] = pre.tanh();
                out += params[o_w2 + h] * hidden[h];
            }
            let err = out - ts[s];
            loss += err * err;
            let g_out = 2.0 * err / SAMPLES as f64;
            grad[o_b2] += g_out;
            for h in 0..HIDDEN {
                grad[o_w2 + h] += g_out * hidden[h];
                let g_pre = g_out * params[o_w2 + h] * (1.0 - hidden[h] * hidden[h]);
                grad[o_b1 + h] += g_pre;
                for i in 0..5 {
                    grad[h * 5 + i] += g_pre * x[i];
                }
            }
        }
        loss /= SAMPLES as f64;
        let rate = lr * if epoch > EPOCHS * 3 / 4 { 0.1 } else { 1.0 };
        let (c1, c2) = (1.0 - beta1.powi(epoch as i32), 1.0 - beta2.powi(epoch as i32));
        for k in 0..params.len() {
            m1[k] = beta1 * m1[k] + (1.0 - beta1) * grad[k];
            m2[k] = beta2 * m2[k] + (1.0 - beta2) * grad[k] * grad[k];
            params[k] -= rate * (m1[k] / c1) / ((m2[k] / c2).sqrt() + 1e-8);
        }
    }
    // fold the normalisation (z − c)/s into the first layer
    let mut w1 = vec![0.0; HIDDEN * 5];
    let mut b1 = vec![0.0; HIDDEN];
    for h in 0..HIDDEN {
        let mut b = params[o_b1 + h];
        for i in 0..5 {
            w1[h * 5 + i] = params[h * 5 + i] / scale[i];
            b -= params[h * 5 + i] * centre[i] / scale[i];
        }
        b1[h] = b;
    }
    let w2 = params[o_w2..o_w2 + HIDDEN].to_vec();
    let layers = vec![
        Layer::new(w1, b1, 5, Activation::Tanh, "hidden")?,
        Layer::new(w2, vec![params[o_b2]], HIDDEN, Activation::Linear, "output")?,
    ];
    let net = Network::new(layers)?;
    Ok((
        net,
        format!("imitation fit: training RMSE {:.4} m/s² after {EPOCHS} epochs on {SAMPLES} samples", loss.sqrt()),
    ))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "examples".into()));
    std::fs::write(dir.join("numerical_net.json"), to_json(&numerical_network()) + "\n")?;
    let (controller, report) = train_controller()?;
    std::fs::write(dir.join("acc_controller.json"), to_json(&controller) + "\n")?;
    std::fs::write(dir.join("acc_controller.onnx"), boundwatch::io::to_onnx(&controller))?;
    println!("wrote numerical_net.json and acc_controller.json/.onnx ({report})");
    Ok(())
}
