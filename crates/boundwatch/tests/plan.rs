//! An exported plan (`boundwatch export`, boundwatch::plan) steps with no allocation and gives
//! the runtime's records bit for bit: the compiled Rust source of tests/plan/acc_fixed.toml
//! (checked to be what `export` writes now), and plans built in memory from variants of the
//! ACC system over random streams (known and unknown inputs, noise at the vertices of its
//! box, sensor faults).

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::plan::export::Export;
use boundwatch::plan::{Plan, PlanError, PlanStep, State};
use boundwatch::runtime::jsonl::JsonLines;
use boundwatch::runtime::{Record, Runtime};
use proptest::prelude::*;
use std::path::Path;

#[allow(dead_code)]
mod generated {
    include!("plan/boundwatch_plan.rs");
}

#[path = "support/counting.rs"]
mod counting;
use counting::allocations;

#[path = "support/plan_acc.rs"]
mod plan_acc;
use plan_acc::{closed_loop, every_other, nominal_variants as variants, same_bits, sine, vertex_noise, Sample};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `samples` through the runtime and through `plan` (stepped by `step`), and checks
/// every record: the same bits of every bound, the same verdicts, alerts and faults, the same
/// JSON line. Returns the number of records compared and of those with a fault.
fn compare(
    spec: &SystemFile,
    gain: &Gain,
    samples: &[Sample],
    mut step: impl FnMut(
        &[f64],
        Option<&[f64]>,
        &mut [Verdict],
        &mut [bool],
        &mut dyn FnMut(&PlanStep<'_>, &[Verdict], &[bool]),
    ),
) -> (usize, usize) {
    let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
    let mut writer = JsonLines::new(&runtime);
    let mut template: Record = runtime.record().clone();
    let k = spec.safety.len();
    let (mut now, mut alerts) = (vec![Verdict::Unknown; k], vec![false; k]);
    let (mut expected, mut got) = (Vec::new(), Vec::new());
    let (mut compared, mut faulted) = (0, 0);
    for (i, (y, u)) in samples.iter().enumerate() {
        let t = i as f64 * spec.model.ts;
        let record = runtime.update(t, y, u.as_deref()).unwrap().clone();
        step(y, u.as_deref(), &mut now, &mut alerts, &mut |s: &PlanStep<'_>, now: &[Verdict], alerts: &[bool]| {
            assert!(
                same_bits(s.x.lower(), record.x().lower()) && same_bits(s.x.upper(), record.x().upper()),
                "x at {i}"
            );
            assert!(same_bits(s.x_pred.lower(), record.x_pred().lower()), "x_pred at {i}");
            assert!(same_bits(s.x_pred.upper(), record.x_pred().upper()), "x_pred at {i}");
            assert!(same_bits(s.y_pred.lower(), record.y_pred().lower()), "y_pred at {i}");
            assert!(same_bits(s.y_pred.upper(), record.y_pred().upper()), "y_pred at {i}");
            assert!(
                same_bits(s.y.lower(), record.y().lower()) && same_bits(s.y.upper(), record.y().upper()),
                "y at {i}"
            );
            assert_eq!(s.faults, record.fault_flags(), "faults at {i}");
            assert_eq!(s.index, record.index());
            template.set_plan_step(t, s, now, alerts).unwrap();
        });
        assert_eq!(now, record.verdict_values(), "verdicts at {i}");
        assert_eq!(alerts, record.alert_flags(), "alerts at {i}");
        expected.clear();
        got.clear();
        writer.write_record(&mut expected, &record, None);
        writer.write_record(&mut got, &template, None);
        assert_eq!(String::from_utf8_lossy(&got), String::from_utf8_lossy(&expected), "record {i}");
        compared += 1;
        faulted += record.fault_flags().contains(&true) as usize;
    }
    (compared, faulted)
}

/// A plan built in memory from `spec`, stepped over `samples` against the runtime.
fn compare_in_memory(spec: &SystemFile, gain: &Gain, samples: &[Sample]) -> (usize, usize) {
    let export = Export::new(spec, gain).unwrap();
    export.with_plan(|plan: &Plan<'_>| {
        let sizes = plan.sizes();
        let (mut work, mut pairs, mut faults) =
            (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs], vec![false; sizes.flags]);
        let mut state = State::new(plan, &mut work, &mut pairs, &mut faults).unwrap();
        compare(spec, gain, samples, |y, u, now, alerts, check| {
            let mut step = None;
            let made = allocations(|| step = Some(plan.step(&mut state, y, u, now, alerts).unwrap()));
            assert_eq!(made, 0, "a plan step allocated");
            check(&step.unwrap(), now, alerts);
        })
    })
}

/// The compiled plan of tests/plan/acc_fixed.toml: what `export` writes now, and its records
/// are the runtime's over 600 samples (u known and unknown, noise at the box's vertices, a
/// sensor fault from sample 400), without an allocation.
#[test]
fn the_compiled_plan_is_current_and_gives_the_runtimes_records() {
    let path = root().join("tests/plan/acc_fixed.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let written = Export::new(&spec, &gain).unwrap().rust_source("acc_fixed.toml");
    assert!(
        written == include_str!("plan/boundwatch_plan.rs"),
        "tests/plan/boundwatch_plan.rs is stale: run boundwatch export crates/boundwatch/tests/plan/acc_fixed.toml \
         --format rust --out crates/boundwatch/tests/plan"
    );
    let steps = 600;
    let noise = vertex_noise(steps);
    let known: Vec<bool> = (0..steps).map(|k| k % 4 != 1).collect();
    let samples = closed_loop(&spec, &sine(steps), &noise, &known, every_other(400));
    let mut buffers = generated::PlanState::new();
    let mut state = buffers.state().unwrap();
    let (compared, faulted) = compare(&spec, &gain, &samples, |y, u, now, alerts, check| {
        let mut step = None;
        let made = allocations(|| step = Some(generated::PLAN.step(&mut state, y, u, now, alerts).unwrap()));
        assert_eq!(made, 0, "a plan step allocated");
        check(&step.unwrap(), now, alerts);
    });
    assert_eq!(compared, steps);
    // the faulty sensor is caught (the runtime's faults, the plan's the same)
    assert!((50..=200).contains(&faulted), "{faulted} records with a fault");
    assert_eq!(generated::CONSTRAINT_NAMES, ["gap", "ego speed"]);
    // the sizes the file states are the plan's
    let sizes = generated::PLAN.sizes();
    assert_eq!((sizes.work, sizes.pairs, sizes.flags), (generated::WORK, generated::PAIRS, generated::OUTPUTS));
}

/// The plan refuses bad samples with the entry named and leaves its state as it was: the
/// next good sample gives the runtime's record.
#[test]
fn bad_samples_are_refused_and_change_nothing() {
    let mut buffers = generated::PlanState::new();
    let mut state = buffers.state().unwrap();
    let plan = &generated::PLAN;
    let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let err = |r: Result<PlanStep<'_>, PlanError>| r.map(|_| ()).unwrap_err();
    assert_eq!(
        err(plan.step(&mut state, &y[..5], None, &mut now, &mut alerts)),
        PlanError::Length { at: "y", expected: 6, got: 5 }
    );
    let mut bad = y;
    bad[2] = f64::NAN;
    assert_eq!(
        err(plan.step(&mut state, &bad, None, &mut now, &mut alerts)),
        PlanError::NotFinite { at: "y", index: 2 }
    );
    let e = err(plan.step(&mut state, &y, Some(&[40.0, 1.4]), &mut now, &mut alerts));
    assert_eq!(e.to_string(), "u[0]: = 40 lies outside its bounds [25, 35]");
    let e = err(plan.step(&mut state, &y, Some(&[30.0]), &mut now, &mut alerts));
    assert_eq!(e, PlanError::Length { at: "u", expected: 2, got: 1 });
    let e = err(plan.step(&mut state, &y, None, &mut now[..1], &mut alerts));
    assert_eq!(e, PlanError::Length { at: "verdicts", expected: 2, got: 1 });
    assert_eq!(state.steps(), 0);
    // a plan whose parts disagree is refused when its state is made
    let mut broken = generated::PLAN;
    broken.x0_lower = &[0.0; 5];
    let (mut w, mut p, mut f) = (vec![0.0; generated::WORK], vec![[0.0; 2]; generated::PAIRS], vec![false; 6]);
    assert_eq!(
        State::new(&broken, &mut w, &mut p, &mut f).unwrap_err(),
        PlanError::Plan { at: "x0", problem: "has the wrong length" }
    );
    let mut broken = generated::PLAN;
    broken.network = &generated::PLAN.network[..1];
    assert!(matches!(State::new(&broken, &mut w, &mut p, &mut f), Err(PlanError::Plan { at: "network", .. })));
    assert!(matches!(
        State::new(&generated::PLAN, &mut w[..10], &mut p, &mut f),
        Err(PlanError::Length { at: "state.work", .. })
    ));
}

/// What a plan does not cover is refused with its key named.
#[test]
fn export_names_what_a_plan_does_not_cover() {
    let (spec, gain) = &variants()[0];
    let refused = |edit: &dyn Fn(&mut SystemFile)| {
        let mut spec = spec.clone();
        edit(&mut spec);
        match Export::new(&spec, gain) {
            Err(boundwatch::Error::Invalid { at, .. }) => at,
            other => panic!("expected a refusal, got {other:?}"),
        }
    };
    let acc = SystemFile::load(&root().join("../../examples/acc.toml"), None).unwrap();
    assert_eq!(refused(&|s| s.shield = acc.shield.clone()), "shield");
    let zonotope = boundwatch::observer::Estimator::Zonotope { generators: 24 };
    assert_eq!(refused(&|s| s.options.estimator = zonotope), "observer.kind");
    // the tight bank (zonotope members) is refused by the same key; the interval bank is a plan
    assert_eq!(refused(&|s| (s.faults, s.options.estimator) = (acc.faults.clone(), zonotope)), "observer.kind");
    let mut faulted = spec.clone();
    faulted.faults = acc.faults.clone();
    assert!(Export::new(&faulted, gain).unwrap().has_bank());
    assert_eq!(refused(&|s| s.options.bound_method = boundwatch::bounds::BoundMethod::Crown), "network");
    // a range of sampling intervals (the plant's matrix error beyond rounding)
    let mut irregular = SystemFile::load(&root().join("../../examples/acc_irregular.toml"), None).unwrap();
    (irregular.faults, irregular.shield) = (None, None);
    let irregular_gain = design(&irregular.model, &irregular.design).unwrap();
    match Export::new(&irregular, &irregular_gain) {
        Err(boundwatch::Error::Invalid { at, .. }) => assert_eq!(at, "stream.interval"),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random streams on each variant (noise anywhere in its box or at a vertex, u known or
    /// not, a fault or none): the plan's records are the runtime's, bit for bit.
    #[test]
    fn plans_give_the_runtimes_records_over_random_streams(
        variant in 0usize..5,
        noise in proptest::collection::vec(proptest::collection::vec(prop_oneof![-1.0f64..=1.0, Just(1.0), Just(-1.0)], 6), 80),
        known in proptest::collection::vec(any::<bool>(), 80),
        lead in proptest::collection::vec(-3.0f64..=2.0, 80),
        fault_from in 20usize..120,
    ) {
        let (spec, gain) = &variants()[variant];
        let samples = closed_loop(spec, &lead, &noise, &known, every_other(fault_from));
        prop_assert_eq!(compare_in_memory(spec, gain, &samples).0, 80);
    }
}

/// The proptest above ran: every variant's in-memory plan over a fixed stream.
#[test]
fn every_variant_runs_a_stream() {
    let mut ran = 0;
    for (spec, gain) in variants() {
        let steps = 200;
        let noise: Vec<Vec<f64>> =
            (0..steps).map(|k| (0..6).map(|i| ((k * 7 + i * 3) % 5) as f64 / 2.0 - 1.0).collect()).collect();
        let known: Vec<bool> = (0..steps).map(|k| k % 3 != 0).collect();
        let (compared, faulted) =
            compare_in_memory(spec, gain, &closed_loop(spec, &sine(steps), &noise, &known, every_other(150)));
        assert!((10..=50).contains(&faulted), "{faulted} records with a fault");
        ran += compared;
    }
    assert_eq!(ran, 1000);
}
