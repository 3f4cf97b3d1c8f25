//! A bank plan (boundwatch::plan::bank) steps with no allocation and gives the runtime's bank
//! records bit for bit: the compiled Rust source of tests/plan/acc_bank.toml (checked to be what
//! `export` writes now), and bank plans built in memory (`Export::with_bank`) from ACC variants
//! with `[faults]` (u known or in a range, the network reading the measurement or the state
//! interval, the measurement refinement, tolerant verdicts) over random closed-loop streams with
//! noise at the vertices of its box and sensor faults on one channel.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::plan::bank::{BankPlan, BankPlanStep, BankState};
use boundwatch::plan::export::Export;
use boundwatch::plan::PlanError;
use boundwatch::runtime::Runtime;
use proptest::prelude::*;
use std::path::Path;

#[allow(dead_code)]
mod generated {
    include!("plan/bank/boundwatch_plan.rs");
}

#[path = "support/counting.rs"]
mod counting;
use counting::allocations;

#[path = "support/plan_acc.rs"]
mod plan_acc;
use plan_acc::{bank_variants as variants, closed_loop, same_bits, sine, vertex_noise, window, Sample};

/// Runs `samples` through the runtime and through a bank plan (stepped by `step`): every
/// record's bounds, verdicts, alerts, proven faults, suspects, exclusions, tolerant interval,
/// hypotheses' intervals and refutations must agree bit for bit. Returns (records, records
/// with a proven fault, records with a refuted hypothesis).
fn compare(
    spec: &SystemFile,
    gain: &Gain,
    samples: &[Sample],
    mut step: impl FnMut(&[f64], Option<&[f64]>, &mut [Verdict], &mut [bool], &mut dyn FnMut(&BankPlanStep<'_>)),
) -> (usize, usize, usize) {
    let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
    let k = spec.safety.len();
    let (mut now, mut alerts) = (vec![Verdict::Unknown; k], vec![false; k]);
    let (mut compared, mut proven, mut refuted) = (0, 0, 0);
    let n = spec.model.n();
    for (i, (y, u)) in samples.iter().enumerate() {
        let t = i as f64 * spec.model.ts;
        let record = runtime.update(t, y, u.as_deref()).unwrap().clone();
        step(y, u.as_deref(), &mut now, &mut alerts, &mut |s: &BankPlanStep<'_>| {
            let e = s.for_verdicts();
            for (what, a, b) in [("x", e.x, record.x()), ("x_pred", e.x_pred, record.x_pred()), ("y", e.y, record.y())]
            {
                assert!(same_bits(a.lower(), b.lower()) && same_bits(a.upper(), b.upper()), "{what} at {i}");
            }
            assert!(same_bits(e.y_pred.lower(), record.y_pred().lower()), "y_pred at {i}");
            assert!(same_bits(e.y_pred.upper(), record.y_pred().upper()), "y_pred at {i}");
            let tol = record.x_tolerant().unwrap();
            assert!(same_bits(s.tolerant.x.lower(), tol.lower()) && same_bits(s.tolerant.x.upper(), tol.upper()));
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
            proven += s.faults.contains(&true) as usize;
            refuted += s.refuted.contains(&true) as usize;
        });
        assert_eq!(now, record.verdict_values(), "verdicts at {i}");
        assert_eq!(alerts, record.alert_flags(), "alerts at {i}");
        compared += 1;
    }
    (compared, proven, refuted)
}

/// The bank plan of `spec` built in memory, stepped over `samples` against the runtime with no
/// allocation in a step.
fn compare_in_memory(spec: &SystemFile, gain: &Gain, samples: &[Sample]) -> (usize, usize, usize) {
    let export = Export::with_bank(spec, gain).unwrap();
    export.with_bank_plan(|plan: Option<&BankPlan<'_>>| {
        let plan = plan.unwrap();
        let sizes = plan.sizes();
        let (mut work, mut pairs, mut flags, mut counts) =
            (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs], vec![false; sizes.flags], vec![0u32; sizes.counts]);
        let mut state = BankState::new(plan, &mut work, &mut pairs, &mut flags, &mut counts).unwrap();
        compare(spec, gain, samples, |y, u, now, alerts, check| {
            let mut step = None;
            let made = allocations(|| step = Some(plan.step(&mut state, y, u, now, alerts).unwrap()));
            assert_eq!(made, 0, "a bank plan step allocated");
            check(&step.unwrap());
        })
    })
}

/// The compiled bank of tests/plan/acc_bank.toml: what `export` writes now (its sizes, names
/// and memory), and its records are the runtime's over 600 samples (u known and unknown, noise
/// at the box's vertices, +3 m/s on v_l, of the v2v group, on samples 200..300), without an
/// allocation.
#[test]
fn the_compiled_bank_is_current_and_gives_the_runtimes_records() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/plan/acc_bank.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let export = Export::new(&spec, &gain).unwrap();
    let written = export.rust_source("acc_bank.toml");
    assert!(
        written == include_str!("plan/bank/boundwatch_plan.rs"),
        "tests/plan/bank/boundwatch_plan.rs is stale: run boundwatch export crates/boundwatch/tests/plan/acc_bank.toml \
         --format rust --out crates/boundwatch/tests/plan/bank"
    );
    let steps = 600;
    let known: Vec<bool> = (0..steps).map(|k| k % 4 != 1).collect();
    let samples = closed_loop(&spec, &sine(steps), &vertex_noise(steps), &known, window(1, 3.0, 200, 300));
    let mut buffers = generated::BankPlanState::new();
    let mut state = buffers.state().unwrap();
    let (mut faulted_v2v, mut excluded_v2v) = (0, 0);
    let (compared, proven, refuted) = compare(&spec, &gain, &samples, |y, u, now, alerts, check| {
        let mut step = None;
        let made = allocations(|| step = Some(generated::BANK.step(&mut state, y, u, now, alerts).unwrap()));
        assert_eq!(made, 0, "a bank plan step allocated");
        let step = step.unwrap();
        faulted_v2v += step.faults[0] as usize;
        excluded_v2v += step.excluded[0] as usize;
        check(&step);
    });
    assert_eq!(compared, steps);
    assert!(proven > 0 && refuted > 0 && faulted_v2v > 0 && excluded_v2v > 0, "{proven} {refuted} {faulted_v2v}");
    // the sizes and names the file states are the bank's
    let sizes = generated::BANK.sizes();
    assert_eq!(
        (sizes.work, sizes.pairs, sizes.flags, sizes.counts),
        (generated::WORK, generated::PAIRS, generated::FLAGS, generated::COUNTS)
    );
    assert_eq!(generated::UNIT_NAMES.as_slice(), export.unit_names());
    assert_eq!(generated::UNIT_NAMES, ["v2v", "p_l", "p_e", "v_e", "a_e"]);
    assert_eq!((generated::HYPOTHESES, generated::UNITS), (6, 5));
    // the memory: the members' shared arrays once, less than every member's own copy
    let (constants, state_bytes) = export.memory();
    assert_eq!(state_bytes, sizes.bytes());
    assert!(written.contains(&format!("Constants: {constants} bytes; state: {state_bytes} bytes")));
    let nominal = Export::new(&SystemFile { faults: None, ..spec.clone() }, &gain).unwrap().memory().0;
    let unshared = export.with_bank_plan(|b| b.unwrap().constant_bytes());
    assert!(nominal < constants && constants < unshared, "{nominal} < {constants} < {unshared}");
}

/// The bank refuses bad samples with the entry named and leaves its state as it was; a bank
/// whose parts disagree is refused when its state is made.
#[test]
fn a_bank_refuses_bad_samples_and_bad_parts() {
    let mut buffers = generated::BankPlanState::new();
    let mut state = buffers.state().unwrap();
    let bank = &generated::BANK;
    let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let err = |r: Result<BankPlanStep<'_>, PlanError>| r.map(|_| ()).unwrap_err();
    let e = err(bank.step(&mut state, &y[..5], None, &mut now, &mut alerts));
    assert_eq!(e, PlanError::Length { at: "y", expected: 6, got: 5 });
    let mut bad = y;
    bad[4] = f64::INFINITY;
    let e = err(bank.step(&mut state, &bad, None, &mut now, &mut alerts));
    assert_eq!(e, PlanError::NotFinite { at: "y", index: 4 });
    let e = err(bank.step(&mut state, &y, Some(&[30.0, 2.0]), &mut now, &mut alerts));
    assert_eq!(e.to_string(), "u[1]: = 2 lies outside its bounds [1.2, 1.6]");
    let e = err(bank.step(&mut state, &y, None, &mut now[..1], &mut alerts));
    assert_eq!(e, PlanError::Length { at: "verdicts", expected: 2, got: 1 });
    assert_eq!(state.steps(), 0);
    let (mut w, mut p) = (vec![0.0; generated::WORK], vec![[0.0; 2]; generated::PAIRS]);
    let (mut f, mut c) = (vec![false; generated::FLAGS], vec![0u32; generated::COUNTS]);
    let mut broken = generated::BANK;
    broken.readmit_after = 0;
    let e = BankState::new(&broken, &mut w, &mut p, &mut f, &mut c).unwrap_err();
    assert_eq!(e, PlanError::Plan { at: "readmit_after", problem: "must be at least 1" });
    let mut broken = generated::BANK;
    broken.trusts = &generated::BANK.trusts[1..];
    assert!(matches!(
        BankState::new(&broken, &mut w, &mut p, &mut f, &mut c),
        Err(PlanError::Plan { at: "trusts", .. })
    ));
    let e = BankState::new(&generated::BANK, &mut w, &mut p, &mut f[..10], &mut c).unwrap_err();
    assert!(matches!(e, PlanError::Length { at: "state.flags", .. }), "{e:?}");
}

/// Every variant over a stream with a fault on p_l (+3 m, samples 150..250): the runtime's
/// records, a fault proven and later re-admitted.
#[test]
fn every_bank_variant_gives_the_runtimes_records() {
    let steps = 400;
    let noise = vertex_noise(steps);
    let known: Vec<bool> = (0..steps).map(|k| k % 4 != 1).collect();
    for (v, (spec, gain)) in variants().iter().enumerate() {
        let samples = closed_loop(spec, &sine(steps), &noise, &known, window(0, 3.0, 150, 250));
        let (compared, proven, refuted) = compare_in_memory(spec, gain, &samples);
        assert_eq!(compared, steps);
        assert!(proven > 0 && refuted > 0, "variant {v}: {proven} proven, {refuted} refuted");
    }
    // the memory `export` prints for the ACC bank (7 members: nominal, one per output)
    let (spec, gain) = &variants()[0];
    let (constants, state) = Export::new(spec, gain).unwrap().memory();
    eprintln!("ACC bank plan: {constants} constant bytes, {state} state bytes");
    assert!(constants > 12_000 && state > 7 * 2_000, "{constants} {state}");
}

/// `Export::with_bank` needs `[faults]`, named.
#[test]
fn bank_plans_need_faults() {
    let text = std::fs::read_to_string(plan_acc::examples().join("acc_nominal.toml")).unwrap();
    let plain = SystemFile::from_toml_str(&text, &plan_acc::examples()).unwrap();
    let gain = design(&plain.model, &plain.design).unwrap();
    let err = Export::with_bank(&plain, &gain).unwrap_err().to_string();
    assert!(err.contains("faults"), "{err}");
    assert!(!Export::new(&plain, &gain).unwrap().has_bank());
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
        let samples = closed_loop(spec, &lead, &noise, &known, window(channel, fault, from, from + len));
        let (compared, _, _) = compare_in_memory(spec, gain, &samples);
        prop_assert_eq!(compared, steps);
    }
}
