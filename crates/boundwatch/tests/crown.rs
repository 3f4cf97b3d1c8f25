//! CROWN (linear-relaxation) bounds: containment over random networks of every activation
//! (deep ones, weights up to ×50) and random boxes, vertices included; never looser than IBP;
//! on ReLU networks equal, up to rounding allowances, to a plain f64 CROWN written here
//! independently; much tighter than IBP on deep networks; and the widths on a 5×20 ReLU
//! network over boxes of radius 0.001, 0.1 and 1 (the table).

#[path = "support/random.rs"]
mod random;
#[path = "support/relu_5x20.rs"]
mod relu_5x20;

use boundwatch::bounds::{compute_bounds, compute_functional_bounds, BoundMethod, NetworkBounds};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::system::BoxBounds;
use proptest::prelude::*;
use random::{eval_with_error, random_box, random_network, sample};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// CROWN contains f(z) at every sample (half of them vertices) and is inside IBP.
    #[test]
    fn crown_contains_every_sample_and_is_inside_ibp(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 1 + (rng.next_u64() % 4) as usize;
        let outputs = 1 + (rng.next_u64() % 3) as usize;
        let scale = [0.5, 2.0, 8.0, 50.0][(rng.next_u64() % 4) as usize];
        let net = random_network(&mut rng, inputs, outputs, 7, scale, None);
        let radius = [1e-6, 0.05, 1.0, 4.0][(rng.next_u64() % 4) as usize];
        let BoxBounds { lower, upper } = random_box(&mut rng, inputs, 3.0, radius, 0.0);
        let (lo, hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
        let (ibp_lo, ibp_hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Ibp).unwrap();
        for i in 0..outputs {
            prop_assert!(ibp_lo[i] <= lo[i] && hi[i] <= ibp_hi[i], "output {i}: CROWN [{}, {}] IBP [{}, {}]", lo[i], hi[i], ibp_lo[i], ibp_hi[i]);
        }
        for s in 0..200 {
            let z = sample(&mut rng, &lower, &upper, s % 2 == 0, 0.0);
            let (f, e) = eval_with_error(&net, &z);
            for i in 0..outputs {
                prop_assert!(lo[i] <= f[i] + e[i] && f[i] - e[i] <= hi[i],
                    "output {i} at {z:?}: {} ± {:e} not in [{}, {}]", f[i], e[i], lo[i], hi[i]);
            }
        }
    }

    /// Bounds of C·f: contain c·f(z) at every sample, inside C applied to the IBP box.
    #[test]
    fn functional_bounds_contain_every_sample(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 1 + (rng.next_u64() % 4) as usize;
        let outputs = 1 + (rng.next_u64() % 4) as usize;
        let q = 1 + (rng.next_u64() % 3) as usize;
        let scale = [1.0, 5.0][(rng.next_u64() % 2) as usize];
        let net = random_network(&mut rng, inputs, outputs, 5, scale, None);
        let c: Vec<f64> = (0..q * outputs).map(|_| if rng.next_u64().is_multiple_of(3) { 0.0 } else { rng.uniform(-2.0, 2.0) }).collect();
        let BoxBounds { lower, upper } = random_box(&mut rng, inputs, 3.0, 1.0, 0.0);
        let (lo, hi) = compute_functional_bounds(&net, &lower, &upper, &c, BoundMethod::Crown).unwrap();
        let (ibp_lo, ibp_hi) = compute_functional_bounds(&net, &lower, &upper, &c, BoundMethod::Ibp).unwrap();
        for i in 0..q {
            prop_assert!(ibp_lo[i] <= lo[i] && hi[i] <= ibp_hi[i]);
        }
        for s in 0..200 {
            let z = sample(&mut rng, &lower, &upper, s % 2 == 0, 0.0);
            let (f, e) = eval_with_error(&net, &z);
            for i in 0..q {
                let row = &c[i * outputs..(i + 1) * outputs];
                let v: f64 = row.iter().zip(&f).map(|(a, b)| a * b).sum();
                let err: f64 = row.iter().zip(&e).map(|(a, b)| a.abs() * b).sum::<f64>()
                    + 4.0 * f64::EPSILON * row.iter().zip(&f).map(|(a, b)| (a * b).abs()).sum::<f64>();
                prop_assert!(lo[i] <= v + err && v - err <= hi[i], "row {i}: {v} not in [{}, {}]", lo[i], hi[i]);
            }
        }
    }

    /// On ReLU networks CROWN equals the plain f64 reference below up to its allowances.
    #[test]
    fn relu_crown_matches_the_reference(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let inputs = 1 + (rng.next_u64() % 5) as usize;
        let outputs = 1 + (rng.next_u64() % 3) as usize;
        let net = random_network(&mut rng, inputs, outputs, 6, 1.0, Some(Activation::Relu));
        let BoxBounds { lower, upper } = random_box(&mut rng, inputs, 3.0, 1.0, 0.0);
        let (lo, hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
        let (ref_lo, ref_hi) = reference_crown(&net, &lower, &upper);
        for i in 0..outputs {
            let tol = 1e-9 * (1.0 + ref_lo[i].abs().max(ref_hi[i].abs()));
            prop_assert!(lo[i] <= ref_lo[i] + 1e-12 * (1.0 + ref_lo[i].abs()) && (lo[i] - ref_lo[i]).abs() <= tol,
                "output {i}: lower {} vs reference {}", lo[i], ref_lo[i]);
            prop_assert!(hi[i] >= ref_hi[i] - 1e-12 * (1.0 + ref_hi[i].abs()) && (hi[i] - ref_hi[i]).abs() <= tol,
                "output {i}: upper {} vs reference {}", hi[i], ref_hi[i]);
        }
    }
}

/// Plain f64 CROWN for networks of ReLU layers and a linear last layer, written from the
/// definition without any rounding allowance: every layer's pre-activation bounds by interval
/// propagation of the previous bounds, intersected, for the neurons that are unstable by
/// them and for the output, with back-substitution of ±e_j; ReLU lines: the chord above,
/// slope 1 below iff u > −l (0 otherwise).
fn reference_crown(net: &Network, lower: &[f64], upper: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let layers = net.layers();
    // lines per layer: (lower slope, lower offset, upper slope, upper offset)
    let mut lines: Vec<Vec<(f64, f64, f64, f64)>> = Vec::new();
    let mut a_lo = lower.to_vec();
    let mut a_hi = upper.to_vec();
    let mut last = (Vec::new(), Vec::new());
    for (k, layer) in layers.iter().enumerate() {
        let (r, c) = (layer.outputs, layer.inputs);
        let mut z_lo = vec![0.0; r];
        let mut z_hi = vec![0.0; r];
        for j in 0..r {
            let row = &layer.weights[j * c..(j + 1) * c];
            // interval propagation
            let (mut l, mut u) = (layer.bias[j], layer.bias[j]);
            for i in 0..c {
                l += (row[i] * a_lo[i]).min(row[i] * a_hi[i]);
                u += (row[i] * a_lo[i]).max(row[i] * a_hi[i]);
            }
            // back-substitution where the lines depend on the bounds: an unstable ReLU, and the
            // linear output (a stable ReLU's lines are exact whatever its bounds)
            let needed = layer.activation != Activation::Relu || (l < 0.0 && u > 0.0);
            if k > 0 && needed {
                let up = back_substitute(layers, &lines, k, row, layer.bias[j], lower, upper);
                let neg: Vec<f64> = row.iter().map(|v| -v).collect();
                let down = -back_substitute(layers, &lines, k, &neg, -layer.bias[j], lower, upper);
                l = l.max(down);
                u = u.min(up);
            }
            z_lo[j] = l;
            z_hi[j] = u;
        }
        let relu = layer.activation == Activation::Relu;
        lines.push(
            (0..r)
                .map(|j| {
                    let (l, u) = (z_lo[j], z_hi[j]);
                    if !relu {
                        (1.0, 0.0, 1.0, 0.0)
                    } else if u <= 0.0 {
                        (0.0, 0.0, 0.0, 0.0)
                    } else if l >= 0.0 {
                        (1.0, 0.0, 1.0, 0.0)
                    } else {
                        let s = u / (u - l);
                        (if u > -l { 1.0 } else { 0.0 }, 0.0, s, -s * l)
                    }
                })
                .collect(),
        );
        a_lo = z_lo.iter().map(|&v| if relu { v.max(0.0) } else { v }).collect();
        a_hi = z_hi.iter().map(|&v| if relu { v.max(0.0) } else { v }).collect();
        last = (a_lo.clone(), a_hi.clone());
    }
    last
}

/// max over the box of c·z_k (c on layer k's pre-activation, b its constant), back through
/// the lines of layers k−1, …, 0.
fn back_substitute(
    layers: &[Layer],
    lines: &[Vec<(f64, f64, f64, f64)>],
    k: usize,
    row: &[f64],
    bias: f64,
    lower: &[f64],
    upper: &[f64],
) -> f64 {
    // Λ on a_{k−1}
    let mut lam = row.to_vec();
    let mut konst = bias;
    for m in (0..k).rev() {
        let layer = &layers[m];
        let mut mu = vec![0.0; layer.outputs];
        for j in 0..layer.outputs {
            let (ls, lo, us, uo) = lines[m][j];
            let (s, o) = if lam[j] >= 0.0 { (us, uo) } else { (ls, lo) };
            konst += lam[j] * o;
            mu[j] = lam[j] * s;
            konst += mu[j] * layer.bias[j];
        }
        lam = (0..layer.inputs)
            .map(|i| (0..layer.outputs).map(|j| mu[j] * layer.weights[j * layer.inputs + i]).sum())
            .collect();
    }
    konst + (0..lower.len()).map(|i| if lam[i] >= 0.0 { lam[i] * upper[i] } else { lam[i] * lower[i] }).sum::<f64>()
}

fn max_width(lo: &[f64], hi: &[f64]) -> f64 {
    lo.iter().zip(hi).map(|(l, h)| h - l).fold(0.0, f64::max)
}

/// On deep tanh and sigmoid networks CROWN is much tighter than IBP (and inside it).
#[test]
fn crown_is_much_tighter_on_deep_smooth_networks() {
    for act in [Activation::Tanh, Activation::Sigmoid] {
        let mut ratio_sum = 0.0;
        let trials = 40;
        for seed in 0..trials {
            let mut rng = Rng::new(1000 + seed);
            let mut layers = Vec::new();
            let mut width_in = 4;
            for k in 0..6 {
                let width = if k == 5 { 2 } else { 12 };
                let limit = if act == Activation::Sigmoid { 4.0 } else { 1.0 } * (3.0 / width_in as f64).sqrt();
                let w = (0..width * width_in).map(|_| rng.uniform(-limit, limit)).collect();
                let b = (0..width).map(|_| rng.uniform(-0.2, 0.2)).collect();
                let a = if k == 5 { Activation::Linear } else { act };
                layers.push(Layer::new(w, b, width_in, a, "deep").unwrap());
                width_in = width;
            }
            let net = Network::new(layers).unwrap();
            let centre: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let lower: Vec<f64> = centre.iter().map(|c| c - 0.05).collect();
            let upper: Vec<f64> = centre.iter().map(|c| c + 0.05).collect();
            let (lo, hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
            let (ibp_lo, ibp_hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Ibp).unwrap();
            ratio_sum += max_width(&lo, &hi) / max_width(&ibp_lo, &ibp_hi);
        }
        let mean = ratio_sum / trials as f64;
        assert!(mean < 0.25, "{act:?}: CROWN / IBP width {mean}");
    }
}

/// The table on our own deterministic 5×20 ReLU network: max output width of IBP and
/// CROWN over boxes of radius 0.001, 0.1, 1 around the operating point. CROWN must be at
/// least 20× tighter (the benchmark's network gives 325–1127×; ours is another network).
#[test]
fn relu_5x20_table() {
    let net = relu_5x20::relu_5x20(7);
    println!("| box radius | IBP | CROWN | IBP / CROWN |");
    for radius in [0.001, 0.1, 1.0] {
        let lower: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|c| c - radius).collect();
        let upper: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|c| c + radius).collect();
        let (lo, hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
        let (ibp_lo, ibp_hi) = compute_bounds(&net, &lower, &upper, BoundMethod::Ibp).unwrap();
        let (ref_lo, ref_hi) = reference_crown(&net, &lower, &upper);
        let (crown, ibp) = (max_width(&lo, &hi), max_width(&ibp_lo, &ibp_hi));
        println!("| {radius} | {ibp:.4e} | {crown:.4e} | {:.0} |", ibp / crown);
        assert!((crown - max_width(&ref_lo, &ref_hi)).abs() <= 1e-9 * (1.0 + crown), "reference differs");
        assert!(ibp / crown >= 20.0, "radius {radius}: IBP {ibp} CROWN {crown}");
    }
}

/// The compiled form is allocation-free after construction and gives the same bounds as the
/// one-call entry point; a point input goes the single-pass way with either method.
#[test]
fn compiled_crown_agrees_with_compute_bounds() {
    let net = relu_5x20::relu_5x20(7);
    let mut compiled = NetworkBounds::new(&net, BoundMethod::Crown);
    assert!(compiled.take_final_linear().is_none(), "CROWN keeps the final linear stage");
    let lower: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|c| c - 0.1).collect();
    let upper: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|c| c + 0.1).collect();
    let (mut lo, mut hi) = ([0.0], [0.0]);
    for _ in 0..3 {
        compiled.bound(&lower, &upper, &mut lo, &mut hi);
        let (a, b) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
        assert_eq!((lo[0], hi[0]), (a[0], b[0]));
    }
    let z = relu_5x20::OPERATING_POINT;
    compiled.bound(&z, &z, &mut lo, &mut hi);
    let f = net.eval(&z)[0];
    assert!(lo[0] <= f && f <= hi[0] && hi[0] - lo[0] < 1e-9);
}

/// One compiled network bounding a sequence of boxes (radii that change which neurons are
/// live, so the workspace both keeps and rebuilds what it caches between calls) gives the
/// bounds of a fresh computation, bit for bit.
#[test]
fn compiled_crown_is_a_function_of_the_box_alone() {
    let net = relu_5x20::relu_5x20(7);
    let mut compiled = NetworkBounds::new(&net, BoundMethod::Crown);
    let mut rng = Rng::new(5);
    let (mut lo, mut hi) = ([0.0], [0.0]);
    for step in 0..60 {
        let radius = [0.001, 0.1, 1.0, 3.0][(step / 3) % 4];
        let centre: Vec<f64> = relu_5x20::OPERATING_POINT.iter().map(|c| c + rng.uniform(-0.5, 0.5)).collect();
        let lower: Vec<f64> = centre.iter().map(|c| c - radius).collect();
        let upper: Vec<f64> = centre.iter().map(|c| c + radius).collect();
        compiled.bound(&lower, &upper, &mut lo, &mut hi);
        let (a, b) = compute_bounds(&net, &lower, &upper, BoundMethod::Crown).unwrap();
        assert_eq!((lo[0].to_bits(), hi[0].to_bits()), (a[0].to_bits(), b[0].to_bits()), "step {step}");
    }
}

#[test]
fn functional_rows_must_fit_the_outputs() {
    let layer = Layer::new(vec![1.0; 10], vec![0.0; 2], 5, Activation::Relu, "l").unwrap();
    let net = Network::new(vec![layer]).unwrap();
    let z = relu_5x20::OPERATING_POINT;
    let e = compute_functional_bounds(&net, &z, &z, &[1.0, 2.0, 3.0], BoundMethod::Crown).unwrap_err();
    assert!(e.to_string().contains("not a multiple of 2 outputs"), "{e}");
    let e = compute_functional_bounds(&net, &z, &z, &[f64::NAN, 1.0], BoundMethod::Crown).unwrap_err();
    assert!(e.to_string().contains("functionals[0]"), "{e}");
    assert!(BoundMethod::from_name("CROWN", "m").unwrap() == BoundMethod::Crown);
    assert!(BoundMethod::from_name("deeppoly", "m").unwrap_err().to_string().contains("known: ibp, crown"));
}

/// `bound_method = "crown"` in a system file whose network reads the state interval: the
/// observer is sound over 2000 simulated steps (random noise and disturbance) and its
/// intervals are no wider than with IBP.
#[test]
fn observer_with_crown_is_sound_and_no_wider() {
    use boundwatch::config::SystemFile;
    use boundwatch::scenario::simulate;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(dir.join("numerical.toml")).unwrap();
    assert!(text.contains("bound_method = \"ibp\""));
    let mut widths = Vec::new();
    for method in ["ibp", "crown"] {
        let spec = SystemFile::from_toml_str(
            &text.replace("bound_method = \"ibp\"", &format!("bound_method = \"{method}\"")),
            &dir,
        )
        .unwrap();
        assert_eq!(spec.options.bound_method.name(), method);
        let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
        let sim = simulate(&spec.model, &gain, spec.options, spec.simulation.as_ref().unwrap(), 2000).unwrap();
        assert_eq!(sim.violations, 0, "{method}");
        assert_eq!(sim.open_violations, 0, "{method}");
        widths.push((sim.mean_width, sim.open_mean_width));
        println!("{method}: mean width {:.6}, without measurements {:.6}", sim.mean_width, sim.open_mean_width);
    }
    assert!(widths[1].0 <= widths[0].0 * (1.0 + 1e-9) && widths[1].1 <= widths[0].1 * (1.0 + 1e-9), "{widths:?}");
}
