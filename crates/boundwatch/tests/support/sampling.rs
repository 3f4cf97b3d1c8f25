//! Random boxes and points in them, for the property tests (soundness.rs, bank.rs, crown.rs).
#![allow(dead_code)] // each test file uses part of it

use boundwatch::scenario::Rng;
use boundwatch::system::BoxBounds;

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
