//! Writes `acc_controller_relu.json`: a 5-20-20-1 ReLU ACC controller trained by imitation of
//! the same comfort-limited ACC law as the tanh controller (`boundwatch_study::acc::acc_law`),
//! deterministic (fixed seed, full-batch Adam), input normalisation folded into the first layer.
//!
//! `cargo run --release -p boundwatch-study --example make_relu_controller -- examples`

#![allow(clippy::needless_range_loop)]

use boundwatch::io::to_json;
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch_study::acc::{acc_law, imitation_input};
use std::path::PathBuf;

const SIZES: [usize; 4] = [5, 20, 20, 1];
const SAMPLES: usize = 5000;
const EPOCHS: usize = 5000;
/// Input normalisation z ↦ (z − centre) / scale, on [v_set, t_gap, v_ego, d_rel, v_rel].
const CENTRE: [f64; 5] = [30.0, 1.4, 20.0, 60.0, 0.0];
const SCALE: [f64; 5] = [5.0, 0.4, 20.0, 60.0, 10.0];

/// Dense layers as (weights row-major, bias).
type Params = Vec<(Vec<f64>, Vec<f64>)>;

fn forward(params: &Params, x: &[f64], acts: &mut [Vec<f64>]) -> f64 {
    acts[0].copy_from_slice(x);
    for (k, (w, b)) in params.iter().enumerate() {
        let (ins, outs) = (SIZES[k], SIZES[k + 1]);
        let last = k + 1 == params.len();
        for i in 0..outs {
            let s: f64 = (0..ins).map(|j| w[i * ins + j] * acts[k][j]).sum::<f64>() + b[i];
            acts[k + 1][i] = if last { s } else { s.max(0.0) };
        }
    }
    acts[params.len()][0]
}

fn train() -> Result<(Network, f64), Box<dyn std::error::Error>> {
    let mut rng = Rng::new(2026);
    let mut xs = Vec::with_capacity(SAMPLES);
    let mut ts = Vec::with_capacity(SAMPLES);
    for _ in 0..SAMPLES {
        let z = imitation_input(&mut rng);
        ts.push(acc_law(&z));
        xs.push((0..5).map(|i| (z[i] - CENTRE[i]) / SCALE[i]).collect::<Vec<f64>>());
    }
    // He initialisation
    let mut params: Params = (0..SIZES.len() - 1)
        .map(|k| {
            let (ins, outs) = (SIZES[k], SIZES[k + 1]);
            let r = (6.0 / ins as f64).sqrt();
            ((0..ins * outs).map(|_| rng.uniform(-r, r)).collect(), (0..outs).map(|_| rng.uniform(0.0, 0.1)).collect())
        })
        .collect();
    let count: usize = params.iter().map(|(w, b)| w.len() + b.len()).sum();
    let (mut m1, mut m2) = (vec![0.0; count], vec![0.0; count]);
    let mut acts: Vec<Vec<f64>> = SIZES.iter().map(|s| vec![0.0; *s]).collect();
    let mut deltas: Vec<Vec<f64>> = SIZES.iter().map(|s| vec![0.0; *s]).collect();
    let mut grads: Params = params.iter().map(|(w, b)| (vec![0.0; w.len()], vec![0.0; b.len()])).collect();
    let (beta1, beta2, lr) = (0.9f64, 0.999f64, 0.005);
    let mut loss = 0.0;
    let layers = params.len();
    for epoch in 1..=EPOCHS {
        grads.iter_mut().for_each(|(w, b)| {
            w.iter_mut().for_each(|v| *v = 0.0);
            b.iter_mut().for_each(|v| *v = 0.0);
        });
        loss = 0.0;
        for (x, t) in xs.iter().zip(&ts) {
            let err = forward(&params, x, &mut acts) - t;
            loss += err * err;
            deltas[layers][0] = 2.0 * err / SAMPLES as f64;
            for k in (0..layers).rev() {
                let (ins, outs) = (SIZES[k], SIZES[k + 1]);
                let (w, _) = &params[k];
                let (gw, gb) = &mut grads[k];
                for i in 0..outs {
                    let d = deltas[k + 1][i];
                    gb[i] += d;
                    for j in 0..ins {
                        gw[i * ins + j] += d * acts[k][j];
                    }
                }
                if k > 0 {
                    for j in 0..ins {
                        let back: f64 = (0..outs).map(|i| w[i * ins + j] * deltas[k + 1][i]).sum();
                        deltas[k][j] = if acts[k][j] > 0.0 { back } else { 0.0 };
                    }
                }
            }
        }
        loss /= SAMPLES as f64;
        let rate = lr * if epoch > EPOCHS * 3 / 4 { 0.1 } else { 1.0 };
        let (c1, c2) = (1.0 - beta1.powi(epoch as i32), 1.0 - beta2.powi(epoch as i32));
        let mut idx = 0;
        for ((w, b), (gw, gb)) in params.iter_mut().zip(&grads) {
            for (p, g) in w.iter_mut().chain(b.iter_mut()).zip(gw.iter().chain(gb)) {
                m1[idx] = beta1 * m1[idx] + (1.0 - beta1) * g;
                m2[idx] = beta2 * m2[idx] + (1.0 - beta2) * g * g;
                *p -= rate * (m1[idx] / c1) / ((m2[idx] / c2).sqrt() + 1e-8);
                idx += 1;
            }
        }
    }
    // fold the normalisation into the first layer: W (z − c)/s + b
    let (w0, b0) = &params[0];
    let mut w1 = vec![0.0; w0.len()];
    let mut b1 = b0.clone();
    for h in 0..SIZES[1] {
        for i in 0..5 {
            w1[h * 5 + i] = w0[h * 5 + i] / SCALE[i];
            b1[h] -= w0[h * 5 + i] * CENTRE[i] / SCALE[i];
        }
    }
    let mut out = vec![Layer::new(w1, b1, 5, Activation::Relu, "hidden1")?];
    for k in 1..layers {
        let act = if k + 1 == layers { Activation::Linear } else { Activation::Relu };
        out.push(Layer::new(params[k].0.clone(), params[k].1.clone(), SIZES[k], act, "layer")?);
    }
    Ok((Network::new(out)?, loss.sqrt()))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "examples".into()));
    let (net, rmse) = train()?;
    std::fs::write(dir.join("acc_controller_relu.json"), to_json(&net) + "\n")?;
    println!(
        "wrote acc_controller_relu.json (5-20-20-1 ReLU, imitation fit: training RMSE {rmse:.4} m/s² after {EPOCHS} epochs on {SAMPLES} samples)"
    );
    Ok(())
}
