//! The design scale table: Theorem 4 (SOCP and LMI forms) and the LP design on generated plants.
//!
//! ```sh
//! cargo run --release -p boundwatch --example design_scale -- [N,N,...] [--methods hinf,hinf-lmi,lp] [--lmi-max N]
//! ```
//!
//! `hinf-lmi` runs only in a build with the `lmi` feature (`--features lmi`); without it the
//! rows are left out and a note says so.
//!
//! Plants: n states, C = I, A random non-negative (entries uniform in [0, 1], 40 % zeros,
//! fixed seed per n) scaled to spectral radius 0.9; w, v ∈ ±0.01 and no network, so the
//! steady-state width is δx∞ = (I − |Ao|)⁻¹ (|L| δv + δw). Prints a Markdown table: wall time of
//! the whole design (solve + verification), solver iterations, ρ (hinf) or γ (lp), the
//! certified spectral radius of A − L C and the mean steady-state width.

use boundwatch::design::{design, spectral_radius, DesignMethod, Formulation, Gain, HinfSettings, LpSettings};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model};
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

fn plant(n: usize) -> Model {
    let mut rng = Rng::new(1000 + n as u64);
    let mut a = DMatrix::from_fn(n, n, |_, _| if rng.uniform(0.0, 1.0) < 0.4 { 0.0 } else { rng.uniform(0.0, 1.0) });
    for i in 0..n {
        a[(i, i)] = a[(i, i)].max(0.1); // irreducible enough, never nilpotent
    }
    a *= 0.9 / spectral_radius(&a);
    let p = n;
    let net = Network::new(vec![Layer::new(vec![0.0; p], vec![0.0], p, Activation::Tanh, "l").expect("layer")])
        .expect("network");
    let coupling = Coupling::reading_measurement(net, DMatrix::zeros(n, 1));
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, n),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(0.01, n),
        v: BoxBounds::symmetric(0.01, p),
        d: BoxBounds::symmetric(0.0, 0),
    };
    Model::new(a, DMatrix::identity(n, n), DMatrix::zeros(n, 0), 1.0, coupling, bounds).expect("model")
}

/// Mean of δx∞ = (I − |Ao|)⁻¹ (|L| δv + δw).
fn steady_width(model: &Model, gain: &Gain) -> f64 {
    let n = model.n();
    let dv = DVector::from_element(model.p(), 0.02);
    let dw = DVector::from_element(n, 0.02);
    let rhs = gain.l().abs() * dv + dw;
    match (DMatrix::identity(n, n) - gain.ao().abs()).lu().solve(&rhs) {
        Some(x) => x.mean(),
        None => f64::INFINITY,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut sizes = vec![6, 8, 16, 32, 64, 100, 200];
    let mut methods = vec!["hinf".to_string(), "hinf-lmi".to_string(), "lp".to_string()];
    let mut lmi_max = 16;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--methods" => methods = it.next().map(|m| m.split(',').map(String::from).collect()).unwrap_or_default(),
            "--lmi-max" => lmi_max = it.next().and_then(|v| v.parse().ok()).unwrap_or(lmi_max),
            list => sizes = list.split(',').filter_map(|v| v.parse().ok()).collect(),
        }
    }
    if methods.iter().any(|m| m == "hinf-lmi") && !Formulation::Lmi.is_available() {
        eprintln!("hinf-lmi left out: this build has no `lmi` feature (run with --features lmi)");
    }
    println!("| n | method | time | iterations | ρ / γ | spectral radius | mean steady-state width |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for &n in &sizes {
        let model = plant(n);
        for method in &methods {
            // each row measures its own method: no fallback to another
            let alone = HinfSettings { fallback_formulation: false, fallback_lp: false, ..HinfSettings::default() };
            let chosen = match method.as_str() {
                "hinf" => DesignMethod::Hinf(alone),
                "hinf-lmi" if n <= lmi_max && Formulation::Lmi.is_available() => {
                    DesignMethod::Hinf(HinfSettings { formulation: Formulation::Lmi, ..alone })
                }
                "lp" => DesignMethod::Lp(LpSettings::default()),
                _ => continue,
            };
            let started = Instant::now();
            let result = design(&model, &chosen);
            let seconds = started.elapsed().as_secs_f64();
            match result {
                Ok(g) => {
                    let objective = g.rho().or(g.gamma()).map(|v| format!("{v:.6}")).unwrap_or_else(|| "—".into());
                    let iterations = g.solve().map(|s| s.iterations).unwrap_or(0);
                    println!(
                        "| {n} | {method} | {seconds:.3} s | {iterations} | {objective} | {:.4} | {:.5} |",
                        g.spectral_radius(),
                        steady_width(&model, &g)
                    );
                }
                Err(e) => println!("| {n} | {method} | {seconds:.3} s | — | {e} | — | — |"),
            }
        }
    }
}
