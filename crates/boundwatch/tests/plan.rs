//! An exported plan (`boundwatch export`, boundwatch::plan) steps with no allocation and gives
//! the runtime's records bit for bit: the compiled Rust source of tests/plan/acc_fixed.toml
//! (checked to be what `export` writes now), and plans built in memory from variants of the
//! ACC system over random streams (known and unknown inputs, noise at the vertices of its
//! box, sensor faults).

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::plan::export::Export;
use boundwatch::plan::shield::{ShieldPlan, ShieldState};
use boundwatch::plan::{Plan, PlanError, PlanStep, State};
use boundwatch::runtime::jsonl::JsonLines;
use boundwatch::runtime::{Record, Runtime};
use proptest::prelude::*;
use std::path::Path;

#[allow(dead_code)]
mod generated {
    include!("plan/boundwatch_plan.rs");
}

#[allow(dead_code)]
mod generated_shield {
    include!("plan/shield/boundwatch_plan.rs");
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
    // the shield is covered, not with the bank
    let mut shielded = spec.clone();
    shielded.shield = acc.shield.clone();
    assert!(Export::new(&shielded, gain).unwrap().has_shield());
    assert_eq!(refused(&|s| (s.faults, s.shield) = (acc.faults.clone(), acc.shield.clone())), "shield");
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

/// examples/acc_shield.toml (the ACC with its `[shield]`, without `[faults]`) and its gain.
fn shielded_acc() -> &'static (SystemFile, Gain) {
    static ACC: std::sync::OnceLock<(SystemFile, Gain)> = std::sync::OnceLock::new();
    ACC.get_or_init(|| {
        let spec = SystemFile::load(&root().join("../../examples/acc_shield.toml"), None).unwrap();
        let gain = design(&spec.model, &spec.design).unwrap();
        (spec, gain)
    })
}

/// One sample of a shielded ACC stream: the lead's command, the noise (fractions of its box:
/// ±1 is a vertex), u given or not, and the controller's candidate (None: a sample nobody
/// asks the shield about, the network's command reaches the plant).
#[derive(Debug, Clone)]
struct ShieldedSample {
    lead: f64,
    noise: Vec<f64>,
    known: bool,
    candidate: Option<f64>,
}

/// How a shielded stream's decisions went.
#[derive(Debug, Default, Clone, Copy)]
struct Decided {
    records: usize,
    undecided: usize,
    accepted: usize,
    /// Rejected, and the stored tube followed or a fresh backup tube certified.
    certified_backup: usize,
    /// Rejected inside the terminal set (certified, no steps left).
    terminal: usize,
    uncertified: usize,
}

/// The record's intervals, faults and index are the plan step's, bit for bit.
fn same_step(i: usize, s: &PlanStep<'_>, record: &Record) {
    let same = |a: boundwatch::interval::Intervals<'_>, b: boundwatch::interval::Intervals<'_>| {
        same_bits(a.lower(), b.lower()) && same_bits(a.upper(), b.upper())
    };
    assert!(same(s.x, record.x()), "x at {i}");
    assert!(same(s.x_pred, record.x_pred()), "x_pred at {i}");
    assert!(same(s.y_pred, record.y_pred()), "y_pred at {i}");
    assert!(same(s.y, record.y()), "y at {i}");
    assert_eq!(s.faults, record.fault_flags(), "faults at {i}");
    assert_eq!(s.index, record.index());
}

/// The ACC closed loop under the shield, the runtime and `plan` with `shield` side by side:
/// the plant receives the runtime's decided command (the network's on a sample without a
/// candidate). Every record's bounds, verdicts, alerts, faults and decision (accepted,
/// certified, steps to the terminal set, the command's bits) are the plan's, and no plan step
/// allocates.
fn run_shielded(
    (spec, gain): &(SystemFile, Gain),
    (plan, shield): (&Plan<'_>, &ShieldPlan<'_>),
    (state, shield_state): (&mut State<'_>, &mut ShieldState<'_>),
    samples: &[ShieldedSample],
) -> Decided {
    let model = &spec.model;
    let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
    let k = spec.safety.len();
    let (mut now, mut alerts) = (vec![Verdict::Unknown; k], vec![false; k]);
    let (v_lo, v_hi) = (&model.bounds.v.lower, &model.bounds.v.upper);
    let b = &model.coupling.b;
    let u = [30.0, 1.4];
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut decided = Decided::default();
    for (i, s) in samples.iter().enumerate() {
        let y: Vec<f64> = (0..6)
            .map(|j| {
                let f = s.noise[j];
                x[j] + if f >= 0.0 { f * v_hi[j] } else { -f * v_lo[j] }
            })
            .collect();
        let t = i as f64 * model.ts;
        let given = s.known.then_some(&u[..]);
        let candidate = s.candidate.map(|c| [c]);
        let record = match &candidate {
            Some(c) => runtime.update_shielded(t, &y, given, c),
            None => runtime.update(t, &y, given),
        }
        .unwrap()
        .clone();
        let mut out = None;
        let made = allocations(|| {
            let c = candidate.as_ref().map(|c| &c[..]);
            out = Some(shield.step(plan, state, shield_state, &y, given, c, &mut now, &mut alerts).unwrap());
        });
        assert_eq!(made, 0, "a shielded plan step allocated");
        let out = out.unwrap();
        same_step(i, &out.step, &record);
        // sound: the true state lies in the interval
        assert!((0..6).all(|j| out.step.x.get(j).0 <= x[j] && x[j] <= out.step.x.get(j).1), "x[{i}] outside");
        assert_eq!(now, record.verdict_values(), "verdicts at {i}");
        assert_eq!(alerts, record.alert_flags(), "alerts at {i}");
        let effect: Vec<f64> = match (out.decision, record.shield()) {
            (None, None) => {
                decided.undecided += 1;
                model.network_effect(&y, &u)
            }
            (Some(d), Some(r)) => {
                assert_eq!(
                    (d.accept, d.certified, d.steps_to_terminal),
                    (r.accept, r.certified, r.steps_to_terminal),
                    "decision at {i}"
                );
                assert!(same_bits(d.command, r.command), "command at {i}: {:?} against {:?}", d.command, r.command);
                assert!(!d.accept || d.command == candidate.unwrap(), "an accepted candidate is the command");
                match (d.accept, d.certified, d.steps_to_terminal) {
                    (true, ..) => decided.accepted += 1,
                    (false, true, 0) => decided.terminal += 1,
                    (false, true, _) => decided.certified_backup += 1,
                    (false, false, _) => decided.uncertified += 1,
                }
                (0..6).map(|j| b[(j, 0)] * r.command[0]).collect()
            }
            other => panic!("decisions differ at {i}: {other:?}"),
        };
        decided.records += 1;
        // a certified decision's tube is the stored one, R_1 … R_len of n states each
        if let Some(r) = record.shield().filter(|r| r.accept) {
            let (tube, len) = shield_state.stored_tube(shield);
            assert_eq!((len, tube.len()), (r.steps_to_terminal, 6 * r.steps_to_terminal), "tube at {i}");
        }
        x = boundwatch::scenario::next_state_with_effect(model, &x, &effect, &[s.lead], &[0.0; 6]);
    }
    decided
}

/// A shielded plan built in memory from examples/acc_shield.toml, run over `samples`.
fn shielded_in_memory(samples: &[ShieldedSample]) -> Decided {
    let acc = shielded_acc();
    let export = Export::with_shield(&acc.0, &acc.1).unwrap();
    export.with_shield_plan(|plan, shield| {
        let shield = shield.unwrap();
        let (sizes, shield_sizes) = (plan.sizes(), shield.sizes().unwrap());
        let (mut work, mut pairs, mut faults) =
            (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs], vec![false; sizes.flags]);
        let (mut shield_work, mut shield_pairs) = (vec![0.0; shield_sizes.work], vec![[0.0; 2]; shield_sizes.pairs]);
        let mut state = State::new(plan, &mut work, &mut pairs, &mut faults).unwrap();
        let mut shield_state = ShieldState::new(shield, plan, &mut shield_work, &mut shield_pairs).unwrap();
        run_shielded(acc, (plan, shield), (&mut state, &mut shield_state), samples)
    })
}

/// The compiled shielded plan of tests/plan/acc_shield_fixed.toml: what `export` writes now,
/// and over the reckless closed loop its decisions and records are the runtime's, in the
/// buffers of its own `PlanState`, without an allocation.
#[test]
fn the_compiled_shielded_plan_is_current_and_gives_the_runtimes_decisions() {
    let path = root().join("tests/plan/acc_shield_fixed.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let written = Export::new(&spec, &gain).unwrap().rust_source("acc_shield_fixed.toml");
    assert!(
        written == include_str!("plan/shield/boundwatch_plan.rs"),
        "tests/plan/shield/boundwatch_plan.rs is stale: run boundwatch export \
         crates/boundwatch/tests/plan/acc_shield_fixed.toml --format rust --out crates/boundwatch/tests/plan/shield"
    );
    let mut buffers = Box::new(generated_shield::PlanState::new());
    let (mut state, mut shield) = buffers.states().unwrap();
    let plans = (&generated_shield::PLAN, &generated_shield::SHIELD);
    let decided = run_shielded(&(spec, gain), plans, (&mut state, &mut shield), &reckless_stream(600));
    assert_eq!(decided.records, 600);
    assert!(decided.accepted >= 50 && decided.certified_backup >= 50, "{decided:?}");
    // the sizes the file states are the shield's
    let sizes = generated_shield::SHIELD.sizes().unwrap();
    assert_eq!((sizes.work, sizes.pairs), (generated_shield::SHIELD_WORK, generated_shield::SHIELD_PAIRS));
}

/// A reckless controller behind a lead that brakes and speeds up again (600 samples, 30 s):
/// full throttle mostly, 0.3 m/s² now and then, its own full braking at times, and stretches
/// without a candidate; noise at the vertices of its box, u given on most samples.
fn reckless_stream(steps: usize) -> Vec<ShieldedSample> {
    (0..steps)
        .map(|k| ShieldedSample {
            lead: if (100..250).contains(&(k % 400)) { -2.0 } else { 0.8 * sine(steps)[k] },
            noise: (0..6).map(|i| if (k + 2 * i) % 3 == 0 { 1.0 } else { -1.0 }).collect(),
            known: k % 5 != 2,
            candidate: match k % 60 {
                0..=40 => Some(2.0),
                41..=48 => Some(0.3),
                49..=52 => None,
                _ => Some(-3.0),
            },
        })
        .collect()
}

/// The shield of examples/acc_shield.toml as a plan: over a reckless closed loop, every
/// decision (accepted, the backup along a certified tube, inside the terminal set) and every
/// record is the runtime's bit for bit, without an allocation.
#[test]
fn shielded_plans_give_the_runtimes_decisions_and_records() {
    let decided = shielded_in_memory(&reckless_stream(600));
    assert_eq!(decided.records, 600);
    // every kind of decision occurs
    assert!(decided.undecided >= 30 && decided.accepted >= 50 && decided.certified_backup >= 50, "{decided:?}");
    assert!(decided.terminal >= 1 && decided.uncertified >= 1, "{decided:?}");
}

/// The shield's plan refuses bad candidates, naming them, and leaves both states unchanged; a
/// shield whose parts disagree with the plan is refused when its state is made.
#[test]
fn shielded_plans_refuse_bad_candidates_and_parts() {
    let acc = shielded_acc();
    let export = Export::with_shield(&acc.0, &acc.1).unwrap();
    export.with_shield_plan(|plan, shield| {
        let shield = shield.unwrap();
        let (sizes, shield_sizes) = (plan.sizes(), shield.sizes().unwrap());
        let (mut work, mut pairs, mut faults) =
            (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs], vec![false; sizes.flags]);
        let (mut sw, mut sp) = (vec![0.0; shield_sizes.work], vec![[0.0; 2]; shield_sizes.pairs]);
        let mut state = State::new(plan, &mut work, &mut pairs, &mut faults).unwrap();
        let mut shield_state = ShieldState::new(shield, plan, &mut sw, &mut sp).unwrap();
        let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
        let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
        let mut err = |c: &[f64]| {
            shield
                .step(plan, &mut state, &mut shield_state, &y, None, Some(c), &mut now, &mut alerts)
                .map(|_| ())
                .unwrap_err()
        };
        assert_eq!(err(&[0.0, 1.0]), PlanError::Length { at: "candidate", expected: 1, got: 2 });
        assert_eq!(err(&[f64::NAN]), PlanError::NotFinite { at: "candidate", index: 0 });
        assert_eq!(
            err(&[2.5]).to_string(),
            "candidate[0]: = 2.5 lies outside the actuator range network.clip = [-3, 2]"
        );
        assert_eq!((state.steps(), shield_state.last_decided()), (0, None));
        // the states are as new: the next sample decides as a fresh runtime's first one
        let mut runtime = Runtime::from_system_file(&acc.0, &acc.1).unwrap();
        let record = runtime.update_shielded(0.0, &y, None, &[2.0]).unwrap();
        let out =
            shield.step(plan, &mut state, &mut shield_state, &y, None, Some(&[2.0]), &mut now, &mut alerts).unwrap();
        same_step(0, &out.step, record);
        assert_eq!(out.decision, record.shield());
        // parts that disagree
        let refused = |edit: &dyn Fn(&mut ShieldPlan<'_>)| {
            let mut broken = *shield;
            edit(&mut broken);
            let (mut w, mut p) = (vec![0.0; shield_sizes.work], vec![[0.0; 2]; shield_sizes.pairs]);
            match ShieldState::new(&broken, plan, &mut w, &mut p) {
                Err(PlanError::Plan { at, .. }) => at,
                other => panic!("expected a refusal, got {other:?}"),
            }
        };
        assert_eq!(refused(&|s| s.shield.horizon = 0), "shield.horizon");
        assert_eq!(refused(&|s| s.shield.w_lower = &[0.0; 5]), "shield.w");
        assert_eq!(refused(&|s| s.shield.terminal = &[]), "shield.terminal");
        assert_eq!(refused(&|s| s.shield.a_map.rows = 5), "shield.a_map");
        assert_eq!(refused(&|s| s.drive_lower = &[]), "shield.drive");
        let output = [boundwatch::monitor::ConstraintRef::Output { output: 0, lower: 0.0, upper: 1.0 }];
        let (mut w, mut p) = (vec![0.0; shield_sizes.work], vec![[0.0; 2]; shield_sizes.pairs]);
        let mut broken = *shield;
        broken.shield.enforced = &output;
        assert!(matches!(
            ShieldState::new(&broken, plan, &mut w, &mut p),
            Err(PlanError::Plan { at: "shield.enforced", problem: "reads an output without shield.c_map" })
        ));
        assert!(matches!(
            ShieldState::new(shield, plan, &mut w[..100], &mut p),
            Err(PlanError::Length { at: "shield_state.work", .. })
        ));
    });
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Random candidates anywhere in the actuator range or at its ends, or none, behind a
    /// random lead with noise anywhere in its box or at a vertex: the shielded plan's
    /// decisions and records are the runtime's, bit for bit.
    #[test]
    fn shielded_plans_give_the_runtimes_decisions_over_random_candidates(
        candidates in proptest::collection::vec(
            prop_oneof![4 => (-3.0f64..=2.0).prop_map(Some), 2 => Just(Some(2.0)), 1 => Just(Some(-3.0)), 1 => Just(None)],
            80,
        ),
        noise in proptest::collection::vec(proptest::collection::vec(prop_oneof![-1.0f64..=1.0, Just(1.0), Just(-1.0)], 6), 80),
        known in proptest::collection::vec(any::<bool>(), 80),
        lead in proptest::collection::vec(-3.0f64..=2.0, 80),
    ) {
        let samples: Vec<ShieldedSample> = (0..80)
            .map(|k| ShieldedSample { lead: lead[k], noise: noise[k].clone(), known: known[k], candidate: candidates[k] })
            .collect();
        let decided = shielded_in_memory(&samples);
        prop_assert_eq!(decided.records, 80);
        prop_assert_eq!(decided.undecided, candidates.iter().filter(|c| c.is_none()).count());
    }
}
