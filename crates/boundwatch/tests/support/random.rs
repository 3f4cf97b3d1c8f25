//! Random plants, networks, boxes and points in them, for the property tests (soundness.rs,
//! bank.rs, crown.rs, setmember*.rs, limit.rs).
#![allow(dead_code)] // each test file uses part of it

use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::system::BoxBounds;

/// A random activation: every kind, leaky slopes in [0.01, 2].
pub fn activation(rng: &mut Rng) -> Activation {
    match rng.next_u64() % 6 {
        0 => Activation::Relu,
        1 => Activation::Tanh,
        2 => Activation::Sigmoid,
        3 => Activation::LeakyRelu { slope: rng.uniform(0.01, 2.0) },
        4 => Activation::Clip { lower: -rng.uniform(0.0, 2.0), upper: rng.uniform(0.0, 2.0) },
        _ => Activation::Linear,
    }
}

/// A random network: depth 1..=`max_depth`, widths 1..=8, weights in [−scale, scale], mixed
/// activations (or only `only` when given) and a linear or non-linear last layer.
pub fn random_network(
    rng: &mut Rng,
    inputs: usize,
    outputs: usize,
    max_depth: usize,
    scale: f64,
    only: Option<Activation>,
) -> Network {
    let depth = 1 + (rng.next_u64() % max_depth as u64) as usize;
    let mut layers = Vec::new();
    let mut width_in = inputs;
    for k in 0..depth {
        let last = k + 1 == depth;
        let width = if last { outputs } else { 1 + (rng.next_u64() % 8) as usize };
        let w = (0..width * width_in).map(|_| rng.uniform(-scale, scale)).collect();
        let b = (0..width).map(|_| rng.uniform(-scale, scale)).collect();
        let act = match only {
            Some(a) if !last => a,
            Some(_) => Activation::Linear,
            None if last && rng.next_u64().is_multiple_of(2) => Activation::Linear,
            None => activation(rng),
        };
        layers.push(Layer::new(w, b, width_in, act, "layer").unwrap());
        width_in = width;
    }
    Network::new(layers).unwrap()
}

/// A random box: centres in [−centre, centre], radii in [min_radius, radius], and a fifth of
/// the entries degenerate (radius `min_radius`: a value known up to that).
pub fn random_box(rng: &mut Rng, len: usize, centre: f64, radius: f64, min_radius: f64) -> BoxBounds {
    let mut lower = Vec::with_capacity(len);
    let mut upper = Vec::with_capacity(len);
    for _ in 0..len {
        let c = rng.uniform(-centre, centre);
        let r = if rng.next_u64().is_multiple_of(5) { min_radius } else { rng.uniform(min_radius, radius) };
        lower.push(c - r);
        upper.push(c + r);
    }
    BoxBounds { lower, upper }
}

/// A point of [lower, upper]: uniform, or at a vertex `inset` of the width inside.
pub fn sample(rng: &mut Rng, lower: &[f64], upper: &[f64], vertex: bool, inset: f64) -> Vec<f64> {
    (0..lower.len())
        .map(|i| {
            if vertex {
                let inset = inset * (upper[i] - lower[i]);
                if rng.next_u64() & 1 == 0 {
                    lower[i] + inset
                } else {
                    upper[i] - inset
                }
            } else {
                rng.uniform(lower[i], upper[i])
            }
        })
        .collect()
}

/// A simulated initial state, input, disturbance or noise in `b`: uniform, or at a vertex. The
/// simulated truth is computed in floating point, whose rounding acts like extra disturbance;
/// vertices are taken 10⁻⁷ of the width inside the box so that this rounding (≈ 10⁻¹⁶) does
/// not push the effective disturbance out.
pub fn sample_in(rng: &mut Rng, b: &BoxBounds, vertices: bool) -> Vec<f64> {
    sample(rng, &b.lower, &b.upper, vertices, 1e-7)
}

/// A random plant's dimensions and (A, C): n ∈ 1..=`max_states` states, p ∈ 1..=n outputs,
/// m and q ∈ 0..`max_inputs` inputs and disturbances, A uniform in [−1, 1] scaled to a spectral
/// radius drawn in `radius`, C the first p rows of I in one case of `identity_every`, otherwise
/// uniform in [−1, 1].
pub struct Plant {
    pub n: usize,
    pub p: usize,
    pub m: usize,
    pub q: usize,
    pub a: nalgebra::DMatrix<f64>,
    pub c: nalgebra::DMatrix<f64>,
}

pub fn random_plant(rng: &mut Rng, max_states: u64, max_inputs: u64, radius: (f64, f64), identity_every: u64) -> Plant {
    use nalgebra::DMatrix;
    let n = 1 + (rng.next_u64() % max_states) as usize;
    let p = 1 + (rng.next_u64() % n as u64) as usize;
    let m = (rng.next_u64() % max_inputs) as usize;
    let q = (rng.next_u64() % max_inputs) as usize;
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
    let rho = boundwatch::design::spectral_radius(&a);
    if rho > 0.0 {
        a *= rng.uniform(radius.0, radius.1) / rho;
    }
    let c = if rng.next_u64().is_multiple_of(identity_every) {
        DMatrix::from_fn(p, n, |i, j| if i == j { 1.0 } else { 0.0 })
    } else {
        DMatrix::from_fn(p, n, |_, _| rng.uniform(-1.0, 1.0))
    };
    Plant { n, p, m, q, a, c }
}

/// The coupling of `network` reading [y; u] (its p + m inputs in that order) with offsets in
/// [−0.2, 0.2], into n states through B uniform in [−`b`, `b`].
pub fn reading_y_then_u(
    rng: &mut Rng,
    network: Network,
    (n, p, m): (usize, usize, usize),
    b: f64,
    output_clip: Option<(f64, f64)>,
    source: boundwatch::system::NetworkInput,
) -> boundwatch::system::Coupling {
    use nalgebra::DMatrix;
    let (k, outs) = (p + m, network.outputs());
    boundwatch::system::Coupling {
        network,
        input_from_y: DMatrix::from_fn(k, p, |i, j| if i == j { 1.0 } else { 0.0 }),
        input_from_u: DMatrix::from_fn(k, m, |i, j| if i == p + j { 1.0 } else { 0.0 }),
        input_offset: (0..k).map(|_| rng.uniform(-0.2, 0.2)).collect(),
        b: DMatrix::from_fn(n, outs, |_, _| rng.uniform(-b, b)),
        output_clip,
        source,
    }
}

/// In one case of three a gain L of any sign (entries in [−0.5, 0.5]), else none; `Err` when
/// A − L C is not stable enough to run a few hundred steps.
pub fn any_sign_gain(rng: &mut Rng, model: &boundwatch::system::Model) -> Result<Option<nalgebra::DMatrix<f64>>, ()> {
    if !rng.next_u64().is_multiple_of(3) {
        return Ok(None);
    }
    let l = nalgebra::DMatrix::from_fn(model.n(), model.c.nrows(), |_, _| rng.uniform(-0.5, 0.5));
    if boundwatch::design::spectral_radius(&(&model.a - &l * &model.c)) >= 1.0 {
        return Err(());
    }
    Ok(Some(l))
}

/// A model around the plant (A, C) with m inputs and q disturbances: a random network of [y; u] (1 to 3
/// outputs, read from the measurement or the state interval, sometimes clipped), random boxes
/// (w and v never exactly degenerate: they absorb the simulator's own rounding) and a random E;
/// `None` when the model does not validate.
pub fn random_model(
    rng: &mut Rng,
    a: nalgebra::DMatrix<f64>,
    c: nalgebra::DMatrix<f64>,
    m: usize,
    q: usize,
) -> Option<boundwatch::system::Model> {
    use boundwatch::system::{Bounds, Model, NetworkInput};
    use nalgebra::DMatrix;
    let (n, p) = (a.nrows(), c.nrows());
    let outs = 1 + (rng.next_u64() % 3) as usize;
    let network = random_network(rng, p + m, outs, 3, 0.6, None);
    let source = if rng.next_u64().is_multiple_of(2) { NetworkInput::Measurement } else { NetworkInput::StateInterval };
    let clip = rng.next_u64().is_multiple_of(3).then(|| (-rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0)));
    let coupling = reading_y_then_u(rng, network, (n, p, m), 0.2, clip, source);
    let bounds = Bounds {
        x0: random_box(rng, n, 1.0, 0.5, 0.0),
        u: random_box(rng, m, 1.0, 0.5, 0.0),
        w: random_box(rng, n, 0.05, 0.05, 1e-6),
        v: random_box(rng, p, 0.02, 0.02, 1e-6),
        d: random_box(rng, q, 0.5, 0.5, 0.0),
    };
    let e = DMatrix::from_fn(n, q, |_, _| rng.uniform(-0.3, 0.3));
    Model::new(a, c, e, 0.1, coupling, bounds).ok()
}

/// f(z) in floating point with a bound on its distance from the exact f(z): every layer's
/// rounding (4 units per term of Σ|w||x| + |b|, plus the activation's) and the propagation of
/// the previous error by the weights and the activation's Lipschitz constant, doubled.
pub fn eval_with_error(net: &Network, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let eps = 4.0 * f64::EPSILON;
    let mut x = z.to_vec();
    let mut e = vec![0.0; z.len()];
    for layer in net.layers() {
        let mut next = vec![0.0; layer.outputs];
        let mut next_e = vec![0.0; layer.outputs];
        for i in 0..layer.outputs {
            let row = &layer.weights[i * layer.inputs..(i + 1) * layer.inputs];
            let s: f64 = row.iter().zip(&x).map(|(w, v)| w * v).sum::<f64>() + layer.bias[i];
            let mag: f64 = row.iter().zip(&x).map(|(w, v)| (w * v).abs()).sum::<f64>() + layer.bias[i].abs();
            let prop: f64 = row.iter().zip(&e).map(|(w, v)| w.abs() * v).sum();
            let out = match layer.activation {
                Activation::Tanh => s.tanh(),
                a => a.eval(s),
            };
            next[i] = out;
            next_e[i] = 2.0
                * (layer.activation.max_slope() * (prop + eps * (layer.inputs as f64 + 2.0) * mag) + eps * out.abs())
                + 1e-300;
        }
        x = next;
        e = next_e;
    }
    (x, e)
}
