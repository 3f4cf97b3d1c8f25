//! The ACC systems and closed-loop streams the plan tests run (plan.rs, plan_bank.rs and
//! boundwatch-plan-c's c_plan.rs): variants of examples/acc_nominal.toml, nominal and with
//! `[faults]`, and streams with noise at chosen points of its box and sensor faults.
#![allow(dead_code)] // each test file uses part of it

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use std::path::{Path, PathBuf};

/// The repository's examples/ (both crates' tests sit two levels below the root).
pub fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// A system file (and its gain) from the text of examples/acc_nominal.toml with `edit`
/// applied.
pub fn acc_variant(edit: impl Fn(String) -> String) -> (SystemFile, Gain) {
    let text = std::fs::read_to_string(examples().join("acc_nominal.toml")).unwrap();
    let spec = SystemFile::from_toml_str(&edit(text), &examples()).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    (spec, gain)
}

/// u in a range (the network bounded over a box for samples without u).
pub fn ranged(t: String) -> String {
    t.replace("u = { lower = [30.0, 1.4], upper = [30.0, 1.4] }", "u = { lower = [25.0, 1.2], upper = [35.0, 1.6] }")
}

/// The measurement refinement.
pub fn refine(t: String) -> String {
    t.replace("[design]", "[observer]\nrefine_with_measurement = true\n\n[design]")
}

/// The network reading the state interval.
pub fn state_interval(t: String) -> String {
    t.replace("source = \"measurement\"", "source = \"state_interval\"")
}

/// `[faults]` (single faults, re-admission after 8 samples) with `extra` keys.
pub fn faults(t: String, extra: &str) -> String {
    format!("{t}\n[faults]\nmax_faulty = 1\nreadmit_after = 8\n{extra}")
}

/// The nominal variants: as shipped (u known), u in a range, with the refinement, the network
/// on the state interval (without and with the refinement).
pub fn nominal_variants() -> &'static [(SystemFile, Gain)] {
    static VARIANTS: std::sync::OnceLock<Vec<(SystemFile, Gain)>> = std::sync::OnceLock::new();
    VARIANTS.get_or_init(|| {
        vec![
            acc_variant(|t| t),
            acc_variant(ranged),
            acc_variant(|t| refine(ranged(t))),
            acc_variant(|t| state_interval(ranged(t))),
            acc_variant(|t| refine(state_interval(ranged(t)))),
        ]
    })
}

/// The bank variants (`[faults]`): as shipped, u in a range with tolerant verdicts, with the
/// refinement, the network on the state interval.
pub fn bank_variants() -> &'static [(SystemFile, Gain)] {
    static VARIANTS: std::sync::OnceLock<Vec<(SystemFile, Gain)>> = std::sync::OnceLock::new();
    VARIANTS.get_or_init(|| {
        vec![
            acc_variant(|t| faults(t, "")),
            acc_variant(|t| faults(ranged(t), "tolerant_verdicts = true\n")),
            acc_variant(|t| faults(refine(ranged(t)), "")),
            acc_variant(|t| faults(state_interval(ranged(t)), "")),
        ]
    })
}

/// One sample of a stream: y and, when known, u.
pub type Sample = (Vec<f64>, Option<Vec<f64>>);

/// The closed loop from [50, 20, 0, 10, 20, 0] with the lead's command `lead[k]`, measured with
/// noise `noise[k]` (fractions of the noise box: ±1 is a vertex), then `fault(k, y)` applied to
/// the measurement (the controller reads the faulty one, as the model says); u = [30, 1.4] is
/// given on samples where `known[k]`.
pub fn closed_loop(
    spec: &SystemFile,
    lead: &[f64],
    noise: &[Vec<f64>],
    known: &[bool],
    fault: impl Fn(usize, &mut [f64]),
) -> Vec<Sample> {
    let model = &spec.model;
    let (v_lo, v_hi) = (&model.bounds.v.lower, &model.bounds.v.upper);
    let u = vec![30.0, 1.4];
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut samples = Vec::new();
    for k in 0..lead.len() {
        let mut y: Vec<f64> = (0..6)
            .map(|i| {
                let s = noise[k][i];
                x[i] + if s >= 0.0 { s * v_hi[i] } else { -s * v_lo[i] }
            })
            .collect();
        fault(k, &mut y);
        let f = model.network_effect(&y, &u);
        samples.push((y, known[k].then(|| u.clone())));
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead[k]], &[0.0; 6]);
    }
    samples
}

/// +3 on output 0 every other sample from `from` on.
pub fn every_other(from: usize) -> impl Fn(usize, &mut [f64]) {
    move |k, y| {
        if k >= from && (k - from).is_multiple_of(2) {
            y[0] += 3.0;
        }
    }
}

/// `amount` added to output `channel` on samples `from..to`.
pub fn window(channel: usize, amount: f64, from: usize, to: usize) -> impl Fn(usize, &mut [f64]) {
    move |k, y| {
        if (from..to).contains(&k) {
            y[channel] += amount;
        }
    }
}

/// The lead's command 0.6 sin(2πt/40 s) on the 0.05 s grid.
pub fn sine(steps: usize) -> Vec<f64> {
    (0..steps).map(|k| 0.6 * (k as f64 * 0.05 * std::f64::consts::TAU / 40.0).sin()).collect()
}

/// Noise at the box's vertices: +1 where (k + i) % 3 == 0, −1 elsewhere.
pub fn vertex_noise(steps: usize) -> Vec<Vec<f64>> {
    (0..steps).map(|k| (0..6).map(|i| if (k + i) % 3 == 0 { 1.0 } else { -1.0 }).collect()).collect()
}

/// The same bits in every entry.
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
