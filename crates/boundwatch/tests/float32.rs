//! Float32 execution (`Precision::F32`): every float32 evaluation of a network, as runtimes
//! compute it, lies inside the f32 bounds of both methods.
//!
//! The float32 implementations are written here: a plain loop, the reversed order, pairwise
//! summation, a fused multiply-add chain and four FMA accumulators (a vectorised GEMM's
//! shape), each with and without flush-to-zero; tanh and sigmoid from `libm` (tanhf, expf),
//! from the f64 functions rounded to f32, and adversarial ones at 95 % of the stated allowance
//! in a pseudo-random direction. They run over dense grids, random points and the vertices of
//! the input box, for random networks (every activation) and the project's examples.

#[path = "support/random.rs"]
mod random;

use boundwatch::bounds::float32::{ACTIVATION_ABS, ACTIVATION_REL};
use boundwatch::bounds::{compute_bounds, BoundMethod};
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::io::load_network;
use boundwatch::network::{Activation, Layer, Network, Precision};
use boundwatch::observer::Observer;
use boundwatch::scenario::{next_state, Rng};
use proptest::prelude::*;
use random::{random_box, random_network, sample, sample_in};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// How a float32 dot product is summed.
#[derive(Debug, Clone, Copy)]
enum Order {
    /// Σ_j in order, then + b.
    Naive,
    /// b first, then j from the last.
    Reversed,
    /// The products and b summed pairwise (recursive halves).
    Pairwise,
    /// acc = fma(w_j, x_j, acc) from acc = b.
    Fma,
    /// Four FMA accumulators over j mod 4, combined (a0 + a1) + (a2 + a3), then + b.
    Lanes,
}

/// How a float32 tanh / sigmoid is computed.
#[derive(Debug, Clone, Copy)]
enum Math {
    /// `libm`'s tanhf and 1 / (1 + expf(−x)).
    Libm,
    /// The f64 function rounded to f32 (about correctly rounded).
    Rounded,
    /// The exact value moved by 95 % of the allowance, up or down by a hash of (seed, x).
    Edge(u64),
}

#[derive(Debug, Clone, Copy)]
struct Runtime {
    order: Order,
    math: Math,
    /// Flush subnormal results and inputs to zero.
    ftz: bool,
}

const RUNTIMES: [Runtime; 8] = [
    Runtime { order: Order::Naive, math: Math::Libm, ftz: false },
    Runtime { order: Order::Reversed, math: Math::Libm, ftz: false },
    Runtime { order: Order::Pairwise, math: Math::Rounded, ftz: false },
    Runtime { order: Order::Fma, math: Math::Libm, ftz: false },
    Runtime { order: Order::Lanes, math: Math::Rounded, ftz: true },
    Runtime { order: Order::Naive, math: Math::Edge(1), ftz: true },
    Runtime { order: Order::Fma, math: Math::Edge(2), ftz: false },
    Runtime { order: Order::Pairwise, math: Math::Edge(3), ftz: false },
];

fn flush(x: f32, ftz: bool) -> f32 {
    if ftz && x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
}

fn pairwise(terms: &[f32], ftz: bool) -> f32 {
    match terms.len() {
        0 => 0.0,
        1 => terms[0],
        n => flush(pairwise(&terms[..n / 2], ftz) + pairwise(&terms[n / 2..], ftz), ftz),
    }
}

fn dot(w: &[f32], x: &[f32], b: f32, rt: Runtime) -> f32 {
    let f = |v: f32| flush(v, rt.ftz);
    match rt.order {
        Order::Naive => f(w.iter().zip(x).fold(0.0f32, |acc, (w, x)| f(acc + f(w * x))) + b),
        Order::Reversed => w.iter().zip(x).rev().fold(b, |acc, (w, x)| f(acc + f(w * x))),
        Order::Pairwise => {
            let mut terms: Vec<f32> = w.iter().zip(x).map(|(w, x)| f(w * x)).collect();
            terms.push(b);
            pairwise(&terms, rt.ftz)
        }
        Order::Fma => w.iter().zip(x).fold(b, |acc, (w, x)| f(w.mul_add(*x, acc))),
        Order::Lanes => {
            let mut lanes = [0.0f32; 4];
            for (j, (w, x)) in w.iter().zip(x).enumerate() {
                lanes[j % 4] = f(w.mul_add(*x, lanes[j % 4]));
            }
            f(f(f(lanes[0] + lanes[1]) + f(lanes[2] + lanes[3])) + b)
        }
    }
}

fn hash(seed: u64, x: f32) -> u64 {
    let mut h = seed ^ (x.to_bits() as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h.wrapping_mul(0xBF58_476D_1CE4_E5B9) >> 32
}

fn activation(act: Activation, x: f32, rt: Runtime) -> f32 {
    let exact = |x: f64| match act {
        Activation::Tanh => x.tanh(),
        _ => 1.0 / (1.0 + (-x).exp()),
    };
    let v = match act {
        Activation::Linear => x,
        Activation::Relu => x.max(0.0),
        Activation::LeakyRelu { slope } => {
            if x >= 0.0 {
                x
            } else {
                slope as f32 * x
            }
        }
        Activation::Clip { lower, upper } => x.max(lower as f32).min(upper as f32),
        Activation::Tanh | Activation::Sigmoid => match rt.math {
            Math::Libm if act == Activation::Tanh => libm::tanhf(x),
            Math::Libm => 1.0 / (1.0 + libm::expf(-x)),
            Math::Rounded => exact(x as f64) as f32,
            Math::Edge(seed) => {
                let e = exact(x as f64);
                let allow = 0.95 * (ACTIVATION_REL * e.abs() + ACTIVATION_ABS);
                (if hash(seed, x) & 1 == 0 { e + allow } else { e - allow }) as f32
            }
        },
    };
    flush(v, rt.ftz)
}

/// The network evaluated in float32 by `rt`: inputs and weights rounded to f32.
fn eval32(net: &Network, z: &[f64], rt: Runtime) -> Vec<f64> {
    let mut cur: Vec<f32> = z.iter().map(|v| flush(*v as f32, rt.ftz)).collect();
    for layer in net.layers() {
        let w: Vec<f32> = layer.weights.iter().map(|v| flush(*v as f32, rt.ftz)).collect();
        cur = (0..layer.outputs)
            .map(|i| {
                let s = dot(&w[i * layer.inputs..(i + 1) * layer.inputs], &cur, layer.bias[i] as f32, rt);
                activation(layer.activation, s, rt)
            })
            .collect();
    }
    cur.iter().map(|v| *v as f64).collect()
}

/// The points where the float32 evaluations are sampled: every vertex (up to 2⁸, else 256
/// random ones), a grid of `grid` points per input (up to 4 inputs), and `random` points.
fn points(rng: &mut Rng, lower: &[f64], upper: &[f64], grid: usize, random: usize) -> Vec<Vec<f64>> {
    let k = lower.len();
    let mut out = Vec::new();
    if k <= 8 {
        for mask in 0..1usize << k {
            out.push((0..k).map(|i| if mask >> i & 1 == 1 { upper[i] } else { lower[i] }).collect());
        }
    } else {
        for _ in 0..256 {
            out.push(sample(rng, lower, upper, true, 0.0));
        }
    }
    if k <= 4 && grid > 1 {
        let total = grid.pow(k as u32);
        for index in 0..total {
            let mut rest = index;
            out.push(
                (0..k)
                    .map(|i| {
                        let g = rest % grid;
                        rest /= grid;
                        lower[i] + (upper[i] - lower[i]) * g as f64 / (grid - 1) as f64
                    })
                    .collect(),
            );
        }
    }
    for _ in 0..random {
        out.push(sample(rng, lower, upper, false, 0.0));
    }
    out
}

/// Checks every float32 evaluation at the points against the f32 bounds of both methods;
/// returns the number of evaluations checked.
fn check_network(net: &Network, lower: &[f64], upper: &[f64], pts: &[Vec<f64>], what: &str) -> usize {
    let net32 = net.with_precision(Precision::F32);
    let mut checked = 0;
    for method in [BoundMethod::Ibp, BoundMethod::Crown] {
        let (lo, hi) = compute_bounds(&net32, lower, upper, method).expect("bounds");
        for z in pts {
            for rt in RUNTIMES {
                let out = eval32(net, z, rt);
                for (i, v) in out.iter().enumerate() {
                    assert!(
                        lo[i] <= *v && *v <= hi[i],
                        "{what} {method:?} {rt:?}: output {i} at {z:?} is {v:e}, bounds [{:e}, {:e}]",
                        lo[i],
                        hi[i]
                    );
                    checked += 1;
                }
            }
        }
    }
    checked
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Random networks of every activation, wide and narrow boxes, and points.
    #[test]
    fn float32_evaluations_lie_in_the_f32_bounds(seed in any::<u64>()) {
        random_case(seed);
    }
}

/// One random case; returns the evaluations checked.
fn random_case(seed: u64) -> usize {
    let mut rng = Rng::new(seed);
    let inputs = 1 + (rng.next_u64() % 4) as usize;
    let outputs = 1 + (rng.next_u64() % 3) as usize;
    let scale = [0.6, 2.0, 8.0][(rng.next_u64() % 3) as usize];
    let only = match rng.next_u64() % 4 {
        0 => Some(Activation::Tanh),
        1 => Some(Activation::Sigmoid),
        2 => Some(Activation::Relu),
        _ => None,
    };
    let net = random_network(&mut rng, inputs, outputs, 4, scale, only);
    let radius = [1e-3, 0.1, 1.0, 0.0][(rng.next_u64() % 4) as usize];
    let b = random_box(&mut rng, inputs, 2.0, radius, 0.0);
    let pts = points(&mut rng, &b.lower, &b.upper, 6, 60);
    check_network(&net, &b.lower, &b.upper, &pts, &format!("seed {seed}"))
}

#[test]
fn random_cases_check_enough_evaluations() {
    let total: usize = (0..200u64).map(|s| random_case(s.wrapping_mul(0x9E37_79B9_7F4A_7C15))).sum();
    println!("{total} float32 evaluations checked");
    assert!(total >= 500_000, "only {total} evaluations checked");
}

/// The project's example networks with input boxes around their operating points.
fn example_cases() -> Vec<(&'static str, Vec<f64>, Vec<f64>)> {
    vec![
        ("acc_controller.json", vec![30.0, 1.4, 20.0, 40.0, -1.0], vec![30.0, 1.4, 21.0, 41.0, 1.0]),
        ("acc_controller.onnx", vec![30.0, 1.4, 19.0, 30.0, -2.0], vec![30.0, 1.4, 22.0, 45.0, 2.0]),
        ("acc_controller_relu.json", vec![30.0, 1.4, 20.0, 40.0, -1.0], vec![30.0, 1.4, 21.0, 41.0, 1.0]),
        ("numerical_net.json", vec![-0.6, -0.6, -1.0], vec![0.6, 0.6, 1.0]),
    ]
}

#[test]
fn example_networks_contain_their_float32_evaluations() {
    let mut rng = Rng::new(24);
    let mut total = 0;
    for (file, lower, upper) in example_cases() {
        let net = load_network(&examples().join(file)).expect("example loads");
        let pts = points(&mut rng, &lower, &upper, 7, 1500);
        total += check_network(&net, &lower, &upper, &pts, file);
        // at points (the measured-input path)
        for z in pts.iter().take(60) {
            total += check_network(&net, z, z, std::slice::from_ref(z), file);
        }
    }
    println!("{total} float32 evaluations of the examples checked");
    assert!(total >= 100_000, "only {total}");
}

#[test]
#[ignore = "needs ../shared/models/acc_tanh20_xiang.onnx (the paper's controller)"]
fn the_paper_controller_contains_its_float32_evaluations() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.onnx");
    let net = load_network(&path).expect("the paper's controller loads");
    let mut rng = Rng::new(7);
    let (lower, upper) = (vec![30.0, 1.4, 19.0, 30.0, -2.0], vec![30.0, 1.4, 22.0, 45.0, 2.0]);
    let pts = points(&mut rng, &lower, &upper, 7, 2000);
    let mut total = check_network(&net, &lower, &upper, &pts, "acc_tanh20_xiang");
    for z in pts.iter().take(200) {
        total += check_network(&net, z, z, std::slice::from_ref(z), "acc_tanh20_xiang at a point");
    }
    assert!(total >= 30_000, "only {total}");
}

/// The f64 bounds are of the real-valued network: at a point they are about 10⁻¹⁵ wide, and
/// float32 evaluations fall outside them, which is what the f32 precision is for.
#[test]
fn f64_bounds_do_not_contain_float32_evaluations() {
    let net = load_network(&examples().join("acc_controller.json")).expect("example loads");
    let mut rng = Rng::new(3);
    let (lower, upper) = (vec![30.0, 1.4, 20.0, 40.0, -1.0], vec![30.0, 1.4, 21.0, 41.0, 1.0]);
    let mut missed = 0;
    for _ in 0..50 {
        let z = sample(&mut rng, &lower, &upper, false, 0.0);
        let (lo, hi) = compute_bounds(&net, &z, &z, BoundMethod::Ibp).unwrap();
        let v = eval32(&net, &z, RUNTIMES[0])[0];
        missed += usize::from(!(lo[0] <= v && v <= hi[0]));
    }
    assert!(missed >= 10, "only {missed} of 50 float32 evaluations escape the f64 point bounds");
}

/// The cost of the f32 allowance: widths of the f32 bounds against the f64 ones.
#[test]
fn f32_bounds_are_at_most_one_percent_wider() {
    let mut worst = 1.0f64;
    for (file, lower, upper) in example_cases() {
        let net = load_network(&examples().join(file)).expect("example loads");
        let net32 = net.with_precision(Precision::F32);
        for method in [BoundMethod::Ibp, BoundMethod::Crown] {
            let (lo, hi) = compute_bounds(&net, &lower, &upper, method).unwrap();
            let (lo32, hi32) = compute_bounds(&net32, &lower, &upper, method).unwrap();
            for i in 0..lo.len() {
                let ratio = (hi32[i] - lo32[i]) / (hi[i] - lo[i]);
                println!(
                    "{file} {method:?} output {i}: f64 width {:.6e}, f32 width {:.6e}, ratio {ratio:.7}",
                    hi[i] - lo[i],
                    hi32[i] - lo32[i]
                );
                assert!(lo32[i] <= lo[i] && hi[i] <= hi32[i], "{file}: the f32 bounds contain the f64 ones");
                worst = worst.max(ratio);
            }
        }
    }
    assert!(worst <= 1.01, "f32 bounds {worst} times as wide");
}

/// A float32 evaluation that overflows is not bounded by a finite interval: the bounds are
/// (−∞, +∞) exactly when the guard cannot exclude it, and finite otherwise.
#[test]
fn overflow_in_float32_gives_unbounded_bounds() {
    let layer = |w: f64, act| Layer::new(vec![w], vec![0.0], 1, act, "l").unwrap();
    let net = Network::new(vec![layer(1e20, Activation::Relu), layer(1.0, Activation::Linear)]).unwrap();
    let net32 = net.with_precision(Precision::F32);
    for method in [BoundMethod::Ibp, BoundMethod::Crown] {
        let (lo, hi) = compute_bounds(&net32, &[-1.0], &[1.0], method).unwrap();
        assert!(lo[0].is_finite() && hi[0].is_finite());
        // 1e20 · 1e19 overflows float32
        let (lo, hi) = compute_bounds(&net32, &[1e19], &[1e19], method).unwrap();
        assert!(lo[0] == f64::NEG_INFINITY && hi[0] == f64::INFINITY, "{method:?}: [{}, {}]", lo[0], hi[0]);
        assert!(eval32(&net, &[1e19], RUNTIMES[0])[0].is_infinite());
        // the same in f64 is finite
        let (lo, hi) = compute_bounds(&net, &[1e19], &[1e19], method).unwrap();
        assert!(lo[0].is_finite() && hi[0].is_finite());
        // an input beyond the float32 range, and a weight beyond it
        let (lo, _) = compute_bounds(&net32, &[-1e39], &[0.0], method).unwrap();
        assert_eq!(lo[0], f64::NEG_INFINITY);
        let huge = Network::new(vec![layer(1e39, Activation::Tanh)]).unwrap().with_precision(Precision::F32);
        let (lo, hi) = compute_bounds(&huge, &[0.0], &[0.0], method).unwrap();
        assert!(lo[0] == f64::NEG_INFINITY && hi[0] == f64::INFINITY);
    }
}

/// Subnormal weights, inputs and results, with and without flush-to-zero.
#[test]
fn subnormal_values_are_covered() {
    let tiny = 1e-40;
    let w = vec![tiny, -3.0 * tiny, 1e-20, 5e-39];
    let l1 = Layer::new(w, vec![tiny, -tiny], 2, Activation::Relu, "l1").unwrap();
    let l2 = Layer::new(vec![1e30, -1e30], vec![0.0], 2, Activation::Linear, "l2").unwrap();
    let net = Network::new(vec![l1, l2]).unwrap();
    let (lower, upper) = (vec![-1e-19, 0.5], vec![1e-19, 1.0]);
    let mut rng = Rng::new(11);
    let pts = points(&mut rng, &lower, &upper, 9, 200);
    assert!(check_network(&net, &lower, &upper, &pts, "subnormal") > 1000);
}

/// The observer of a system whose controller runs in float32 contains the simulated truth,
/// in which the plant receives the float32 command (`Network::eval` of an f32 network).
#[test]
fn observer_with_a_float32_controller_contains_the_truth() {
    let mut steps = 0;
    for (system, method) in [("acc.toml", "ibp"), ("acc.toml", "crown"), ("numerical.toml", "crown")] {
        let text = std::fs::read_to_string(examples().join(system)).unwrap();
        let text =
            text.replace("[network]\n", &format!("[network]\nprecision = \"f32\"\nbound_method = \"{method}\"\n"));
        let text = text.replace("bound_method = \"ibp\"\n", "");
        let net = load_network(&examples().join(if system == "acc.toml" {
            "acc_controller.json"
        } else {
            "numerical_net.json"
        }))
        .unwrap();
        let spec = SystemFile::from_parts(&text, system, net).expect("system parses");
        assert_eq!(spec.model.coupling.network.precision(), Precision::F32);
        let model = &spec.model;
        let gain = design(model, &spec.design).expect("design");
        let mut obs = Observer::new(model, &gain, spec.options).unwrap();
        let b = &model.bounds;
        let mut rng = Rng::new(5);
        let mut x = sample_in(&mut rng, &b.x0, true);
        for t in 0..400 {
            let vertices = t % 2 == 0;
            let (v, u) = (sample_in(&mut rng, &b.v, vertices), sample_in(&mut rng, &b.u, vertices));
            let (w, d) = (sample_in(&mut rng, &b.w, vertices), sample_in(&mut rng, &b.d, vertices));
            let y = model.output(&x, &v);
            let x_next = next_state(model, &x, &y, &u, &d, &w);
            let step = obs.step(&y, &b.u.lower, &b.u.upper).unwrap();
            for i in 0..model.n() {
                let (lo, hi) = step.x().get(i);
                assert!(lo <= x[i] && x[i] <= hi, "{system} {method} t={t}: state {i} {} not in [{lo}, {hi}]", x[i]);
                let (lo, hi) = step.x_pred().get(i);
                assert!(lo <= x_next[i] && x_next[i] <= hi, "{system} {method} t={t}: prediction {i}");
            }
            steps += 1;
            x = x_next;
        }
    }
    assert!(steps >= 1200);
}

/// `precision` in `[network]`: parsed, carried into the model's network, and a wrong value
/// is an error naming the key.
#[test]
fn system_file_precision_key() {
    let text = std::fs::read_to_string(examples().join("numerical.toml")).unwrap();
    let net = load_network(&examples().join("numerical_net.json")).unwrap();
    let spec = SystemFile::from_parts(&text, "numerical.toml", net.clone()).unwrap();
    assert_eq!(spec.model.coupling.network.precision(), Precision::F64);
    let f32_text = text.replace("[network]\n", "[network]\nprecision = \"f32\"\n");
    let spec = SystemFile::from_parts(&f32_text, "numerical.toml", net.clone()).unwrap();
    assert_eq!(spec.model.coupling.network.precision(), Precision::F32);
    assert!(spec.model.coupling.network.layer_precisions().iter().all(|p| *p == Precision::F32));
    // the chain the observer bounds: the input maps and B exact, the network's layers f32
    let chain = spec.model.plant_network(boundwatch::system::NetworkInput::StateInterval).unwrap();
    let p = chain.layer_precisions();
    assert_eq!((p[0], p[1], p[p.len() - 1]), (Precision::F64, Precision::F64, Precision::F64));
    assert!(p[2..p.len() - 1].iter().all(|p| *p == Precision::F32), "{p:?}");
    let bad = text.replace("[network]\n", "[network]\nprecision = \"f16\"\n");
    let e = SystemFile::from_parts(&bad, "numerical.toml", net).unwrap_err().to_string();
    assert!(e.contains("numerical.toml") && e.contains("precision") && e.contains("f16"), "{e}");
}
