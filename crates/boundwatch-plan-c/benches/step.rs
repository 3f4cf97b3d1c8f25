//! Criterion benchmarks: the exported nominal ACC plan's step in Rust (`Plan::step`) and through
//! the C interface (`bw_plan_step` on a descriptor of the same plan), in one process, on the
//! sample of `boundwatch`'s `observer_step/acc_6_states_plan_measured_input`; the same for the
//! bank of interval observers of examples/acc_bank.toml (`BankPlan::step`, `bw_bank_step`: seven
//! members and their combination).

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::monitor::Verdict;
use boundwatch::plan::bank::BankState;
use boundwatch::plan::export::Export;
use boundwatch::plan::State;
use boundwatch_plan_c::write::{BankDescriptor, Descriptor};
use boundwatch_plan_c::*;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn plan_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_step");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc_nominal.toml");
    let spec = SystemFile::load(&path, None).expect("example loads");
    let gain = design(&spec.model, &spec.design).expect("design");
    let export = Export::new(&spec, &gain).unwrap();
    let y = [50.0, 20.0, 0.1, 10.0, 20.0, -0.1];
    export.with_plan(|plan| {
        let sizes = plan.sizes();
        let (mut work, mut pairs) = (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs]);
        let mut faults = vec![false; sizes.flags];
        let mut state = State::new(plan, &mut work, &mut pairs, &mut faults).unwrap();
        let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
        group.bench_function("acc_nominal_rust", |b| {
            b.iter(|| {
                let s = plan.step(&mut state, black_box(&y), None, &mut now, &mut alerts).unwrap();
                black_box(s.x_pred.upper()[0]);
            })
        });
        let desc = Descriptor::new(plan);
        let d = desc.plan();
        let (mut work, mut pairs, mut faults) = (vec![0.0; sizes.work], vec![0.0; 2 * sizes.pairs], vec![false; 6]);
        // SAFETY: a plain C struct: all zero is a valid value
        let mut st: bw_plan_state = unsafe { std::mem::zeroed() };
        let status = bw_plan_init(
            d,
            &mut st,
            work.as_mut_ptr(),
            work.len(),
            pairs.as_mut_ptr(),
            sizes.pairs,
            faults.as_mut_ptr(),
            faults.len(),
        );
        assert_eq!(status, BW_PLAN_OK);
        let (mut verdicts, mut alerts) = ([0u8; 2], [false; 2]);
        // SAFETY: as above
        let mut record: bw_plan_record = unsafe { std::mem::zeroed() };
        group.bench_function("acc_nominal_c_interface", |b| {
            b.iter(|| {
                let y = black_box(&y);
                let status = bw_plan_step(
                    d,
                    &mut st,
                    y.as_ptr(),
                    6,
                    std::ptr::null(),
                    0,
                    verdicts.as_mut_ptr(),
                    alerts.as_mut_ptr(),
                    2,
                    &mut record,
                );
                // SAFETY: the record points into the state's buffers
                black_box((status, unsafe { *record.x_pred_upper }));
            })
        });
    });
    group.finish();
}

fn bank_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_step");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc_bank.toml");
    let spec = SystemFile::load(&path, None).expect("example loads");
    let gain = design(&spec.model, &spec.design).expect("design");
    let export = Export::new(&spec, &gain).unwrap();
    let y = [50.0, 20.0, 0.1, 10.0, 20.0, -0.1];
    export.with_bank_plan(|bank| {
        let bank = bank.expect("the file has [faults]");
        let s = bank.sizes();
        let (mut work, mut pairs) = (vec![0.0; s.work], vec![[0.0; 2]; s.pairs]);
        let (mut flags, mut counts) = (vec![false; s.flags], vec![0u32; s.counts]);
        let mut state = BankState::new(bank, &mut work, &mut pairs, &mut flags, &mut counts).unwrap();
        let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
        group.bench_function("acc_bank_rust", |b| {
            b.iter(|| {
                let step = bank.step(&mut state, black_box(&y), None, &mut now, &mut alerts).unwrap();
                black_box(step.tolerant.x.upper()[0]);
            })
        });
        let desc = BankDescriptor::new(bank);
        let d = desc.bank();
        let (mut work, mut pairs) = (vec![0.0; s.work], vec![0.0; 2 * s.pairs]);
        let (mut flags, mut counts) = (vec![false; s.flags], vec![0u32; s.counts]);
        // SAFETY: a plain C struct: all zero is a valid value
        let mut st: bw_bank_state = unsafe { std::mem::zeroed() };
        let status = bw_bank_init(
            d,
            &mut st,
            work.as_mut_ptr(),
            work.len(),
            pairs.as_mut_ptr(),
            s.pairs,
            flags.as_mut_ptr(),
            flags.len(),
            counts.as_mut_ptr(),
            counts.len(),
        );
        assert_eq!(status, BW_PLAN_OK);
        let (mut verdicts, mut alerts) = ([0u8; 2], [false; 2]);
        // SAFETY: as above
        let mut record: bw_bank_record = unsafe { std::mem::zeroed() };
        group.bench_function("acc_bank_c_interface", |b| {
            b.iter(|| {
                let y = black_box(&y);
                let status = bw_bank_step(
                    d,
                    &mut st,
                    y.as_ptr(),
                    6,
                    std::ptr::null(),
                    0,
                    verdicts.as_mut_ptr(),
                    alerts.as_mut_ptr(),
                    2,
                    &mut record,
                );
                // SAFETY: the record points into the state's buffers
                black_box((status, unsafe { *record.x_tolerant_upper }));
            })
        });
    });
    group.finish();
}

criterion_group!(benches, plan_step, bank_step);
criterion_main!(benches);
