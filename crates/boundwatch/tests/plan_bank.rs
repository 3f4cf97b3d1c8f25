//! A bank plan (boundwatch::plan::bank, built by `Export::with_bank`) steps with no allocation
//! and gives the runtime's bank records bit for bit: ACC variants with `[faults]` (u known or
//! in a range, the network reading the measurement or the state interval, the measurement
//! refinement, tolerant verdicts, sensor groups) over random closed-loop streams with noise at
//! the vertices of its box and sensor faults on one channel.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::plan::bank::{BankPlan, BankState};
use boundwatch::plan::export::Export;
use boundwatch::runtime::Runtime;
use proptest::prelude::*;
use std::path::Path;

#[path = "support/counting.rs"]
mod counting;
use counting::allocations;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn acc_variant(edit: impl Fn(String) -> String) -> (SystemFile, Gain) {
    let text = std::fs::read_to_string(root().join("../../examples/acc_nominal.toml")).unwrap();
    let spec = SystemFile::from_toml_str(&edit(text), &root().join("../../examples")).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    (spec, gain)
}

fn variants() -> &'static [(SystemFile, Gain)] {
    static VARIANTS: std::sync::OnceLock<Vec<(SystemFile, Gain)>> = std::sync::OnceLock::new();
    VARIANTS.get_or_init(|| {
        let ranged = |t: String| {
            t.replace(
                "u = { lower = [30.0, 1.4], upper = [30.0, 1.4] }",
                "u = { lower = [25.0, 1.2], upper = [35.0, 1.6] }",
            )
        };
        let faults = |t: String, extra: &str| format!("{t}\n[faults]\nmax_faulty = 1\nreadmit_after = 8\n{extra}");
        vec![
            acc_variant(move |t| faults(t, "")),
            acc_variant(move |t| faults(ranged(t), "tolerant_verdicts = true\n")),
            acc_variant(move |t| {
                faults(ranged(t).replace("[design]", "[observer]\nrefine_with_measurement = true\n\n[design]"), "")
            }),
            acc_variant(move |t| {
                faults(ranged(t).replace("source = \"measurement\"", "source = \"state_interval\""), "")
            }),
        ]
    })
}

type Sample = (Vec<f64>, Option<Vec<f64>>);

/// The closed loop with the lead's command `lead[k]`, noise `noise[k]` (fractions of the
/// box: ±1 a vertex) and `fault` added to output `channel` on samples `from..to`.
fn closed_loop(
    spec: &SystemFile,
    lead: &[f64],
    noise: &[Vec<f64>],
    known: &[bool],
    (channel, fault, from, to): (usize, f64, usize, usize),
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
        if (from..to).contains(&k) {
            y[channel] += fault;
        }
        let f = model.network_effect(&y, &u);
        samples.push((y, known[k].then(|| u.clone())));
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead[k]], &[0.0; 6]);
    }
    samples
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Runs `samples` through the runtime and the bank plan of `spec`; every record's bounds,
/// verdicts, alerts, proven faults, suspects, exclusions, tolerant interval, hypotheses'
/// intervals and refutations must agree bit for bit, with no allocation in a plan step.
/// Returns (records, records with a proven fault, records with a refuted hypothesis).
fn compare(spec: &SystemFile, gain: &Gain, samples: &[Sample]) -> (usize, usize, usize) {
    let export = Export::with_bank(spec, gain).unwrap();
    export.with_bank_plan(|plan: Option<&BankPlan<'_>>| {
        let plan = plan.unwrap();
        let sizes = plan.sizes();
        let (mut work, mut pairs, mut flags, mut counts) =
            (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs], vec![false; sizes.flags], vec![0u32; sizes.counts]);
        let mut state = BankState::new(plan, &mut work, &mut pairs, &mut flags, &mut counts).unwrap();
        let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
        let k = spec.safety.len();
        let (mut now, mut alerts) = (vec![Verdict::Unknown; k], vec![false; k]);
        let (mut compared, mut proven, mut refuted) = (0, 0, 0);
        let n = spec.model.n();
        for (i, (y, u)) in samples.iter().enumerate() {
            let t = i as f64 * spec.model.ts;
            let record = runtime.update(t, y, u.as_deref()).unwrap().clone();
            let mut step = None;
            let made =
                allocations(|| step = Some(plan.step(&mut state, y, u.as_deref(), &mut now, &mut alerts).unwrap()));
            assert_eq!(made, 0, "a bank plan step allocated");
            let s = step.unwrap();
            let e = s.for_verdicts();
            for (what, a, b) in [("x", e.x, record.x()), ("x_pred", e.x_pred, record.x_pred()), ("y", e.y, record.y())]
            {
                assert!(same_bits(a.lower(), b.lower()) && same_bits(a.upper(), b.upper()), "{what} at {i}");
            }
            assert!(same_bits(e.y_pred.lower(), record.y_pred().lower()), "y_pred at {i}");
            assert!(same_bits(e.y_pred.upper(), record.y_pred().upper()), "y_pred at {i}");
            let tol = record.x_tolerant().unwrap();
            assert!(same_bits(s.tolerant.x.lower(), tol.lower()) && same_bits(s.tolerant.x.upper(), tol.upper()));
            assert_eq!(now, record.verdict_values(), "verdicts at {i}");
            assert_eq!(alerts, record.alert_flags(), "alerts at {i}");
            assert_eq!(s.faults, record.fault_flags(), "faults at {i}");
            assert_eq!(s.suspects, record.suspect_flags(), "suspects at {i}");
            assert_eq!(s.excluded, record.excluded_flags(), "excluded at {i}");
            assert_eq!(s.assumption_refuted, record.assumption_refuted(), "assumption at {i}");
            assert_eq!(s.degraded, record.degraded(), "degraded at {i}");
            for (h, hyp) in record.hypotheses().enumerate() {
                let (lo, hi) = (&s.hypothesis_lower[h * n..(h + 1) * n], &s.hypothesis_upper[h * n..(h + 1) * n]);
                assert!(same_bits(lo, hyp.x.lower()) && same_bits(hi, hyp.x.upper()), "hypothesis {h} at {i}");
                assert_eq!(s.refuted[h], hyp.refuted, "refuted {h} at {i}");
            }
            assert_eq!(s.index, record.index());
            compared += 1;
            proven += s.faults.contains(&true) as usize;
            refuted += s.refuted.contains(&true) as usize;
        }
        (compared, proven, refuted)
    })
}

fn sine(steps: usize) -> Vec<f64> {
    (0..steps).map(|k| 0.6 * (k as f64 * 0.05 * std::f64::consts::TAU / 40.0).sin()).collect()
}

/// Every variant over a stream with a fault on p_l (+3 m, samples 150..250): the runtime's
/// records, a fault proven and later re-admitted.
#[test]
fn every_bank_variant_gives_the_runtimes_records() {
    let steps = 400;
    let noise: Vec<Vec<f64>> =
        (0..steps).map(|k| (0..6).map(|i| if (k + i) % 3 == 0 { 1.0 } else { -1.0 }).collect()).collect();
    let known: Vec<bool> = (0..steps).map(|k| k % 4 != 1).collect();
    for (v, (spec, gain)) in variants().iter().enumerate() {
        let samples = closed_loop(spec, &sine(steps), &noise, &known, (0, 3.0, 150, 250));
        let (compared, proven, refuted) = compare(spec, gain, &samples);
        assert_eq!(compared, steps);
        assert!(proven > 0 && refuted > 0, "variant {v}: {proven} proven, {refuted} refuted");
    }
    // the memory `Export::memory` reports for the ACC bank (7 members: nominal, one per output)
    let (spec, gain) = &variants()[0];
    let (constants, state) = Export::with_bank(spec, gain).unwrap().memory();
    eprintln!("ACC bank plan: {constants} constant bytes, {state} state bytes");
    assert!(constants > 6 * 12_000 && state > 7 * 2_000, "{constants} {state}");
}

/// A file without `[faults]` has no bank plan; the writers still refuse `[faults]` by name.
#[test]
fn bank_plans_need_faults_and_the_writers_refuse_them() {
    let (spec, gain) = &variants()[0];
    let err = Export::new(spec, gain).unwrap_err().to_string();
    assert!(err.contains("faults"), "{err}");
    let text = std::fs::read_to_string(root().join("../../examples/acc_nominal.toml")).unwrap();
    let plain = SystemFile::from_toml_str(&text, &root().join("../../examples")).unwrap();
    let err = Export::with_bank(&plain, gain).unwrap_err().to_string();
    assert!(err.contains("faults"), "{err}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Random streams: noise anywhere in its box or at its vertices, a fault of random size
    /// on a random channel over a random window, u known or not.
    #[test]
    fn bank_plans_give_the_runtimes_records_over_random_streams(
        variant in 0usize..4,
        seed in any::<u64>(),
        vertices in any::<bool>(),
        channel in 0usize..6,
        fault in -6.0f64..6.0,
        from in 0usize..150,
        len in 1usize..120,
    ) {
        let (spec, gain) = &variants()[variant];
        let steps = 200;
        let mut s = seed | 1;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let noise: Vec<Vec<f64>> = (0..steps)
            .map(|_| (0..6).map(|_| { let r = 2.0 * next() - 1.0; if vertices { r.signum() } else { r } }).collect())
            .collect();
        let known: Vec<bool> = (0..steps).map(|_| next() < 0.7).collect();
        let lead: Vec<f64> = (0..steps).map(|_| 1.2 * next() - 0.6).collect();
        let samples = closed_loop(spec, &lead, &noise, &known, (channel, fault, from, from + len));
        let (compared, _, _) = compare(spec, gain, &samples);
        prop_assert_eq!(compared, steps);
    }
}
