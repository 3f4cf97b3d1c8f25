//! A plan stepped through the C interface gives the runtime's records bit for bit with no
//! allocation: descriptors built over the slices of plans of ACC variants (u known or in a
//! range, the measurement refinement, a network reading the state interval) over random
//! streams with noise at the vertices of its box and sensor faults; the committed C export of
//! examples/acc_nominal.toml is what `export --format c` writes now; a bad descriptor, state or
//! sample is a status code that changes nothing. The same for the bank of interval observers
//! (`bw_bank_*`): bank descriptors of the ACC variants with `[faults]` over streams with a fault
//! on one channel, the committed export of examples/acc_bank.toml, bad bank descriptors.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::plan::bank::BankState;
use boundwatch::plan::export::Export;
use boundwatch::runtime::Runtime;
use boundwatch_plan_c::write::{bank_buffers_bytes, c_source, BankDescriptor, Descriptor};
use boundwatch_plan_c::*;
use proptest::prelude::*;
use std::ffi::CStr;
use std::path::Path;

#[path = "../../boundwatch/tests/support/counting.rs"]
mod counting;
use counting::allocations;

#[path = "../../boundwatch/tests/support/plan_acc.rs"]
mod plan_acc;
use plan_acc::{
    bank_variants, closed_loop, every_other, nominal_variants as variants, sine, vertex_noise, window, Sample,
};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// # Safety
/// `p` points to `len` doubles.
unsafe fn doubles<'a>(p: *const f64, len: usize) -> &'a [f64] {
    unsafe { std::slice::from_raw_parts(p, len) }
}

/// A state's buffers of the sizes `bw_plan_check` gives.
struct Buffers {
    state: bw_plan_state,
    work: Vec<f64>,
    pairs: Vec<f64>,
    faults: Vec<bool>,
}

fn zeroed_state() -> bw_plan_state {
    // SAFETY: a plain C struct of pointers, integers and bytes: all zero is a valid value
    unsafe { std::mem::zeroed() }
}

fn message(state: &bw_plan_state) -> String {
    // SAFETY: the library NUL-terminates the message
    unsafe { CStr::from_ptr(state.message.as_ptr()) }.to_string_lossy().into_owned()
}

impl Buffers {
    fn new(plan: &bw_plan) -> Buffers {
        let mut sizes = bw_plan_sizes::default();
        assert_eq!(bw_plan_check(plan, &mut sizes, std::ptr::null_mut(), 0), BW_PLAN_OK);
        Buffers {
            state: zeroed_state(),
            work: vec![0.0; sizes.work],
            pairs: vec![0.0; 2 * sizes.pairs],
            faults: vec![false; sizes.outputs],
        }
    }

    fn init(&mut self, plan: &bw_plan) -> bw_plan_status {
        bw_plan_init(
            plan,
            &mut self.state,
            self.work.as_mut_ptr(),
            self.work.len(),
            self.pairs.as_mut_ptr(),
            self.pairs.len() / 2,
            self.faults.as_mut_ptr(),
            self.faults.len(),
        )
    }
}

/// One C step into the given verdicts and alerts: (status, record).
fn c_step_into(
    plan: &bw_plan,
    state: &mut bw_plan_state,
    y: &[f64],
    u: Option<&[f64]>,
    verdicts: &mut [u8],
    alerts: &mut [bool],
) -> (bw_plan_status, bw_plan_record) {
    // SAFETY: a plain C struct: all zero is a valid value
    let mut record: bw_plan_record = unsafe { std::mem::zeroed() };
    let (u_ptr, u_len) = u.map_or((std::ptr::null(), 0), |u| (u.as_ptr(), u.len()));
    let k = verdicts.len().min(alerts.len());
    let status = bw_plan_step(
        plan,
        state,
        y.as_ptr(),
        y.len(),
        u_ptr,
        u_len,
        verdicts.as_mut_ptr(),
        alerts.as_mut_ptr(),
        k,
        &mut record,
    );
    (status, record)
}

/// One C step with `k` verdicts: (status, record, verdicts, alerts).
fn c_step(
    plan: &bw_plan,
    state: &mut bw_plan_state,
    y: &[f64],
    u: Option<&[f64]>,
    k: usize,
) -> (bw_plan_status, bw_plan_record, Vec<u8>, Vec<bool>) {
    let (mut verdicts, mut alerts) = (vec![9u8; k], vec![false; k]);
    let (status, record) = c_step_into(plan, state, y, u, &mut verdicts, &mut alerts);
    (status, record, verdicts, alerts)
}

/// Runs `samples` through the runtime and through the C interface on a descriptor of the
/// spec's plan: every record's bits, verdicts, alerts and faults the same, no allocation in a
/// C step. Returns (records compared, records with a fault).
fn compare(spec: &SystemFile, gain: &Gain, samples: &[Sample]) -> (usize, usize) {
    let export = Export::new(spec, gain).unwrap();
    export.with_plan(|plan| {
        let desc = Descriptor::new(plan);
        let d = desc.plan();
        let mut b = Buffers::new(d);
        assert_eq!(b.init(d), BW_PLAN_OK, "{}", message(&b.state));
        let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
        let (n, p, k) = (plan.states, plan.outputs, plan.constraints.len());
        let (mut compared, mut faulted) = (0, 0);
        for (i, (y, u)) in samples.iter().enumerate() {
            let record = runtime.update(i as f64 * spec.model.ts, y, u.as_deref()).unwrap();
            let (mut verdicts, mut alerts) = (vec![9u8; k], vec![false; k]);
            let mut out = None;
            let made =
                allocations(|| out = Some(c_step_into(d, &mut b.state, y, u.as_deref(), &mut verdicts, &mut alerts)));
            assert_eq!(made, 0, "a C step allocated");
            let (status, r) = out.unwrap();
            assert_eq!(status, BW_PLAN_OK, "{}", message(&b.state));
            // SAFETY: the record's pointers into the state's buffers, n or p long
            let (x_lo, x_hi, xp_lo, xp_hi, y_lo, y_hi, yp_lo, yp_hi) = unsafe {
                (
                    doubles(r.x_lower, n),
                    doubles(r.x_upper, n),
                    doubles(r.x_pred_lower, n),
                    doubles(r.x_pred_upper, n),
                    doubles(r.y_lower, p),
                    doubles(r.y_upper, p),
                    doubles(r.y_pred_lower, p),
                    doubles(r.y_pred_upper, p),
                )
            };
            assert_eq!((bits(x_lo), bits(x_hi)), (bits(record.x().lower()), bits(record.x().upper())), "x at {i}");
            assert_eq!(bits(xp_lo), bits(record.x_pred().lower()), "x_pred at {i}");
            assert_eq!(bits(xp_hi), bits(record.x_pred().upper()), "x_pred at {i}");
            assert_eq!((bits(y_lo), bits(y_hi)), (bits(record.y().lower()), bits(record.y().upper())), "y at {i}");
            assert_eq!(bits(yp_lo), bits(record.y_pred().lower()), "y_pred at {i}");
            assert_eq!(bits(yp_hi), bits(record.y_pred().upper()), "y_pred at {i}");
            // SAFETY: p flags in the state's buffer
            let faults = unsafe { std::slice::from_raw_parts(r.faults, p) };
            assert_eq!(faults, record.fault_flags(), "faults at {i}");
            let expected: Vec<u8> = record
                .verdict_values()
                .iter()
                .map(|v| match v {
                    Verdict::Safe => BW_PLAN_SAFE,
                    Verdict::Unknown => BW_PLAN_UNKNOWN,
                    Verdict::Unsafe => BW_PLAN_UNSAFE,
                })
                .collect();
            assert_eq!(verdicts, expected, "verdicts at {i}");
            assert_eq!(alerts, record.alert_flags(), "alerts at {i}");
            assert_eq!(r.index, record.index());
            compared += 1;
            faulted += faults.contains(&true) as usize;
        }
        (compared, faulted)
    })
}

/// Every variant over a fixed stream with faults: the C interface gives the runtime's records.
#[test]
fn every_variant_steps_through_c_as_the_runtime() {
    let mut ran = 0;
    for (spec, gain) in variants() {
        let steps = 200;
        let noise: Vec<Vec<f64>> =
            (0..steps).map(|k| (0..6).map(|i| ((k * 7 + i * 3) % 5) as f64 / 2.0 - 1.0).collect()).collect();
        let known: Vec<bool> = (0..steps).map(|k| k % 3 != 0).collect();
        let (compared, faulted) =
            compare(spec, gain, &closed_loop(spec, &sine(steps), &noise, &known, every_other(150)));
        assert!((10..=50).contains(&faulted), "{faulted} records with a fault");
        ran += compared;
    }
    assert_eq!(ran, 1000);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Random streams on each variant (noise anywhere in its box or at a vertex, u known or
    /// not, a fault from a random sample on).
    #[test]
    fn c_plans_give_the_runtimes_records_over_random_streams(
        variant in 0usize..5,
        noise in proptest::collection::vec(proptest::collection::vec(prop_oneof![-1.0f64..=1.0, Just(1.0), Just(-1.0)], 6), 60),
        known in proptest::collection::vec(any::<bool>(), 60),
        lead in proptest::collection::vec(-3.0f64..=2.0, 60),
        fault_from in 10usize..90,
    ) {
        let (spec, gain) = &variants()[variant];
        let samples = closed_loop(spec, &lead, &noise, &known, every_other(fault_from));
        prop_assert_eq!(compare(spec, gain, &samples).0, 60);
    }
}

/// The committed examples/c/acc_plan is what `export --format c` writes for
/// examples/acc_nominal.toml now, and its stated sizes are the plan's.
#[test]
fn the_committed_c_export_is_current() {
    let path = root().join("../../examples/acc_nominal.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let export = Export::new(&spec, &gain).unwrap();
    let c = c_source(&export, "acc_nominal.toml");
    let dir = root().join("../../examples/c/acc_plan");
    let stale = "examples/c/acc_plan is stale: run boundwatch export examples/acc_nominal.toml --format c --out examples/c/acc_plan";
    assert!(std::fs::read_to_string(dir.join("boundwatch_plan.h")).unwrap() == c.header, "{stale}");
    assert!(std::fs::read_to_string(dir.join("boundwatch_plan.c")).unwrap() == c.source, "{stale}");
    export.with_plan(|plan| {
        let sizes = plan.sizes();
        assert!(c.header.contains(&format!("#define BOUNDWATCH_PLAN_WORK {}\n", sizes.work)));
        assert!(c.header.contains(&format!("#define BOUNDWATCH_PLAN_PAIRS {}\n", sizes.pairs)));
        assert!(c.header.contains(&format!("#define BOUNDWATCH_PLAN_STATE_BYTES {}\n", c.state_bytes)));
        // the arrays' bytes as written: at least the floats of the maps
        let floats = 8 * (plan.step_map.dense.len() + plan.output_map.dense.len());
        assert!(c.constant_bytes > floats, "{} constant bytes", c.constant_bytes);
    });
}

/// Hexadecimal constants are the doubles' exact values (read back by Rust's own parser of the
/// C99 form, written out here: mantissa digits times a power of two).
#[test]
fn hexadecimal_constants_are_exact() {
    let read = |text: &str| -> f64 {
        let (sign, rest) = text.strip_prefix('-').map_or((1.0, text), |r| (-1.0, r));
        let rest = rest.strip_prefix("0x").unwrap();
        let (mantissa, exponent) = rest.split_once('p').unwrap();
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let digits = u64::from_str_radix(&format!("{int}{frac}"), 16).unwrap();
        let e: i32 = exponent.parse::<i32>().unwrap() - 4 * frac.len() as i32;
        // digits < 2^53 and the scaling by a power of two are exact
        sign * digits as f64 * 2f64.powi(e.max(-1074 + 52)) * 2f64.powi(e - e.max(-1074 + 52))
    };
    let values = [
        0.0,
        1.0,
        -1.5,
        0.1,
        std::f64::consts::PI,
        1e-300,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -f64::from_bits(0x000f_ffff_ffff_ffff),
    ];
    for v in values {
        let text = boundwatch_plan_c::write::c_f64(v);
        assert_eq!(read(&text).to_bits(), v.to_bits(), "{v:e} as {text}");
    }
    assert_eq!(boundwatch_plan_c::write::c_f64(-0.0), "-0x0p+0");
    assert_eq!(boundwatch_plan_c::write::c_f64(f64::NEG_INFINITY), "-HUGE_VAL");
}

/// A check's status and the message it wrote into a buffer of 128 bytes.
fn checked(check: impl FnOnce(*mut std::ffi::c_char, usize) -> bw_plan_status) -> (bw_plan_status, String) {
    let mut text = [0 as std::ffi::c_char; 128];
    let status = check(text.as_mut_ptr(), text.len());
    // SAFETY: NUL-terminated by the library
    (status, unsafe { CStr::from_ptr(text.as_ptr()) }.to_string_lossy().into_owned())
}

/// What a check refuses, its status and the part its message names.
fn refused(d: &bw_plan) -> (bw_plan_status, String) {
    checked(|text, len| bw_plan_check(d, std::ptr::null_mut(), text, len))
}

/// Bad descriptors are BW_PLAN_ERR_PLAN with the part named (never a read past an array);
/// states of another plan or with short buffers, and bad samples, are status codes that leave
/// the state as it was: the next good sample gives the runtime's record.
#[test]
fn bad_descriptors_states_and_samples_are_status_codes() {
    let (spec, gain) = &variants()[1];
    let export = Export::new(spec, gain).unwrap();
    export.with_plan(|plan| {
        let desc = Descriptor::new(plan);
        let good = *desc.plan();
        assert_eq!(refused(&good), (BW_PLAN_OK, String::new()));
        let short = [0.0; 5];
        let misaligned = (short.as_ptr() as usize + 1) as *const f64;
        let cases: Vec<(bw_plan, &str)> = vec![
            (bw_plan { abi: 7, ..good }, "plan.abi"),
            (bw_plan { x0_lower: short.as_ptr(), x0_lower_len: 5, ..good }, "plan.x0"),
            (bw_plan { u_upper: std::ptr::null(), ..good }, "plan.u"),
            (bw_plan { v_lower: misaligned, ..good }, "plan.v"),
            (bw_plan { network_len: 0, ..good }, "plan.network"),
            (bw_plan { network_len: good.network_len - 1, ..good }, "plan.network"),
            (bw_plan { network_reads: 9, ..good }, "plan.network_reads"),
            (bw_plan { constraints: std::ptr::null(), ..good }, "plan.constraints"),
            (
                bw_plan {
                    step_map: bw_plan_affine { dense_len: good.step_map.dense_len - 1, ..good.step_map },
                    ..good
                },
                "plan.step_map",
            ),
            (bw_plan { step_map: bw_plan_affine { layout: 11, ..good.step_map }, ..good }, "plan.step_map"),
            (bw_plan { output_map: bw_plan_affine { rows: 5, ..good.output_map }, ..good }, "plan.output_map"),
            (bw_plan { output_map: bw_plan_affine { allow: 0.0, ..good.output_map }, ..good }, "plan.output_map"),
            (bw_plan { states: 7, ..good }, "plan."),
        ];
        for (bad, part) in &cases {
            let (status, text) = refused(bad);
            assert_eq!(status, BW_PLAN_ERR_PLAN, "{part}: {text}");
            assert!(text.starts_with(part), "{part}: {text}");
        }
        // a constraint with an unknown kind, a stage with an unknown activation
        // SAFETY: the descriptor's arrays, as many as it says
        let (stages, constraints) = unsafe {
            (
                std::slice::from_raw_parts(good.network, good.network_len).to_vec(),
                std::slice::from_raw_parts(good.constraints, good.constraints_len).to_vec(),
            )
        };
        let mut odd = constraints.clone();
        odd[1].kind = 5;
        assert_eq!(refused(&bw_plan { constraints: odd.as_ptr(), ..good }).0, BW_PLAN_ERR_PLAN);
        odd[1] = bw_plan_constraint { kind: BW_PLAN_CONSTRAINT_STATE, index: 6, ..constraints[1] };
        assert_eq!(refused(&bw_plan { constraints: odd.as_ptr(), ..good }).0, BW_PLAN_ERR_PLAN);
        let mut odd = stages.clone();
        odd[0].activation = 17;
        assert_eq!(refused(&bw_plan { network: odd.as_ptr(), ..good }).0, BW_PLAN_ERR_PLAN);
        assert_eq!(bw_plan_check(std::ptr::null(), std::ptr::null_mut(), std::ptr::null_mut(), 0), BW_PLAN_ERR_NULL);

        // init: a bad plan leaves no usable state; short buffers are BW_PLAN_ERR_STATE
        let mut b = Buffers::new(&good);
        let bad = bw_plan { abi: 0, ..good };
        assert_eq!(b.init(&bad), BW_PLAN_ERR_PLAN);
        assert_eq!(c_step(&bad, &mut b.state, &[0.0; 6], None, 2).0, BW_PLAN_ERR_STATE);
        let short_work = bw_plan_init(
            &good,
            &mut b.state,
            b.work.as_mut_ptr(),
            10,
            b.pairs.as_mut_ptr(),
            b.pairs.len() / 2,
            b.faults.as_mut_ptr(),
            6,
        );
        assert_eq!(short_work, BW_PLAN_ERR_STATE);
        assert!(message(&b.state).starts_with("state.work"), "{}", message(&b.state));
        // the scratch inside the work buffer
        let overlapping = bw_plan_init(
            &good,
            &mut b.state,
            b.work.as_mut_ptr(),
            b.work.len(),
            b.work.as_mut_ptr(),
            b.pairs.len() / 2,
            b.faults.as_mut_ptr(),
            6,
        );
        assert_eq!(overlapping, BW_PLAN_ERR_STATE);
        assert!(message(&b.state).contains("overlaps"), "{}", message(&b.state));
        assert_eq!(b.init(&good), BW_PLAN_OK);
        // a copy of the plan elsewhere is another plan
        let copy = good;
        assert_eq!(c_step(&copy, &mut b.state, &[0.0; 6], None, 2).0, BW_PLAN_ERR_STATE);

        // bad samples: the status, the entry named, nothing changed
        let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
        let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
        let mut nan = y;
        nan[3] = f64::NAN;
        let (status, ..) = c_step(&good, &mut b.state, &y[..5], None, 2);
        assert_eq!((status, message(&b.state).as_str()), (BW_PLAN_ERR_LENGTH, "y: has 5 entries, expected 6"));
        assert_eq!(c_step(&good, &mut b.state, &nan, None, 2).0, BW_PLAN_ERR_NOT_FINITE);
        assert_eq!(message(&b.state), "y[3]: is not finite");
        assert_eq!(c_step(&good, &mut b.state, &y, Some(&[40.0, 1.4]), 2).0, BW_PLAN_ERR_OUTSIDE_BOUNDS);
        assert_eq!(message(&b.state), "u[0]: = 40 lies outside its bounds [25, 35]");
        assert_eq!(c_step(&good, &mut b.state, &y, Some(&[30.0]), 2).0, BW_PLAN_ERR_LENGTH);
        assert_eq!(c_step(&good, &mut b.state, &y, None, 1).0, BW_PLAN_ERR_LENGTH);
        assert_eq!(message(&b.state), "verdicts: has 1 entries, expected 2");
        assert_eq!(b.state.steps, 0);
        let record = runtime.update(0.0, &y, None).unwrap();
        let (status, r, ..) = c_step(&good, &mut b.state, &y, None, 2);
        assert_eq!(status, BW_PLAN_OK);
        // SAFETY: n doubles in the state's buffer
        assert_eq!(bits(unsafe { doubles(r.x_pred_upper, 6) }), bits(record.x_pred().upper()));
        // reset: back to the first sample's record
        assert_eq!(bw_plan_reset(&good, &mut b.state), BW_PLAN_OK);
        assert_eq!(b.state.steps, 0);
        let (_, r, ..) = c_step(&good, &mut b.state, &y, None, 2);
        // SAFETY: as above
        assert_eq!(bits(unsafe { doubles(r.x_pred_upper, 6) }), bits(record.x_pred().upper()));
        // SAFETY: bw_plan_status_name returns static NUL-terminated text
        let name = unsafe { CStr::from_ptr(bw_plan_status_name(BW_PLAN_ERR_OUTSIDE_BOUNDS)) };
        assert_eq!(name.to_str().unwrap(), "BW_PLAN_ERR_OUTSIDE_BOUNDS");
    });
}

/// A bank state's buffers of the sizes `bw_bank_check` gives.
struct BankBuffers {
    state: bw_bank_state,
    work: Vec<f64>,
    pairs: Vec<f64>,
    flags: Vec<bool>,
    counts: Vec<u32>,
    sizes: bw_bank_sizes,
}

fn bank_message(state: &bw_bank_state) -> String {
    // SAFETY: the library NUL-terminates the message
    unsafe { CStr::from_ptr(state.message.as_ptr()) }.to_string_lossy().into_owned()
}

impl BankBuffers {
    fn new(bank: &bw_bank) -> BankBuffers {
        let mut sizes = bw_bank_sizes::default();
        assert_eq!(bw_bank_check(bank, &mut sizes, std::ptr::null_mut(), 0), BW_PLAN_OK);
        BankBuffers {
            // SAFETY: a plain C struct of pointers, integers and bytes: all zero is a valid value
            state: unsafe { std::mem::zeroed() },
            work: vec![0.0; sizes.work],
            pairs: vec![0.0; 2 * sizes.pairs],
            flags: vec![false; sizes.flags],
            counts: vec![0; sizes.counts],
            sizes,
        }
    }

    fn init(&mut self, bank: &bw_bank) -> bw_plan_status {
        bw_bank_init(
            bank,
            &mut self.state,
            self.work.as_mut_ptr(),
            self.work.len(),
            self.pairs.as_mut_ptr(),
            self.pairs.len() / 2,
            self.flags.as_mut_ptr(),
            self.flags.len(),
            self.counts.as_mut_ptr(),
            self.counts.len(),
        )
    }

    /// One step with `k` verdicts: (status, record, verdicts, alerts).
    fn step(
        &mut self,
        bank: &bw_bank,
        y: &[f64],
        u: Option<&[f64]>,
        k: usize,
    ) -> (bw_plan_status, bw_bank_record, Vec<u8>, Vec<bool>) {
        let (mut verdicts, mut alerts) = (vec![9u8; k], vec![false; k]);
        // SAFETY: a plain C struct: all zero is a valid value
        let mut record: bw_bank_record = unsafe { std::mem::zeroed() };
        let (u_ptr, u_len) = u.map_or((std::ptr::null(), 0), |u| (u.as_ptr(), u.len()));
        let mut status = 0;
        let made = allocations(|| {
            status = bw_bank_step(
                bank,
                &mut self.state,
                y.as_ptr(),
                y.len(),
                u_ptr,
                u_len,
                verdicts.as_mut_ptr(),
                alerts.as_mut_ptr(),
                k,
                &mut record,
            )
        });
        assert_eq!(made, 0, "a C bank step allocated");
        (status, record, verdicts, alerts)
    }
}

/// `len` flags of a record.
///
/// # Safety
/// `p` points to `len` flags.
unsafe fn flags<'a>(p: *const bool, len: usize) -> &'a [bool] {
    unsafe { std::slice::from_raw_parts(p, len) }
}

/// Runs `samples` through the runtime, through the C interface on a descriptor of the spec's
/// bank and through the Rust bank plan: every C record's bits, verdicts, alerts, faults,
/// suspects, exclusions, tolerant interval, hypotheses and flags the runtime's, its standing
/// members the Rust plan's; no allocation in a C step. Returns (records, records with a proven
/// fault, records with an excluded unit).
fn compare_bank(spec: &SystemFile, gain: &Gain, samples: &[Sample]) -> (usize, usize, usize) {
    let export = Export::new(spec, gain).unwrap();
    export.with_bank_plan(|plan| {
        let plan = plan.unwrap();
        let desc = BankDescriptor::new(plan);
        let d = desc.bank();
        let mut b = BankBuffers::new(d);
        assert_eq!(b.init(d), BW_PLAN_OK, "{}", bank_message(&b.state));
        let s = plan.sizes();
        assert_eq!((b.sizes.work, b.sizes.pairs, b.sizes.flags, b.sizes.counts), (s.work, s.pairs, s.flags, s.counts));
        let (mut work, mut pairs, mut fl, mut counts) =
            (vec![0.0; s.work], vec![[0.0; 2]; s.pairs], vec![false; s.flags], vec![0u32; s.counts]);
        let mut rust = BankState::new(plan, &mut work, &mut pairs, &mut fl, &mut counts).unwrap();
        let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
        let (n, p, k) = (b.sizes.states, b.sizes.outputs, b.sizes.constraints);
        let (units, h) = (b.sizes.units, b.sizes.hypotheses);
        let (mut compared, mut proven, mut excluded) = (0, 0, 0);
        let (mut now, mut alerts) = (vec![Verdict::Unknown; k], vec![false; k]);
        for (i, (y, u)) in samples.iter().enumerate() {
            let record = runtime.update(i as f64 * spec.model.ts, y, u.as_deref()).unwrap();
            let (status, r, verdicts, c_alerts) = b.step(d, y, u.as_deref(), k);
            assert_eq!(status, BW_PLAN_OK, "{}", bank_message(&b.state));
            let step = plan.step(&mut rust, y, u.as_deref(), &mut now, &mut alerts).unwrap();
            // SAFETY: the record's pointers into the state's buffers, of the sizes above
            unsafe {
                let interval = |lo, hi, len| (bits(doubles(lo, len)), bits(doubles(hi, len)));
                let of = |v: boundwatch::interval::Intervals<'_>| (bits(v.lower()), bits(v.upper()));
                assert_eq!(interval(r.x_lower, r.x_upper, n), of(record.x()), "x at {i}");
                assert_eq!(interval(r.x_pred_lower, r.x_pred_upper, n), of(record.x_pred()), "x_pred at {i}");
                assert_eq!(interval(r.y_lower, r.y_upper, p), of(record.y()), "y at {i}");
                assert_eq!(interval(r.y_pred_lower, r.y_pred_upper, p), of(record.y_pred()), "y_pred at {i}");
                let tolerant = record.x_tolerant().unwrap();
                assert_eq!(interval(r.x_tolerant_lower, r.x_tolerant_upper, n), of(tolerant), "x_tolerant at {i}");
                assert_eq!(flags(r.faults, units), record.fault_flags(), "faults at {i}");
                assert_eq!(flags(r.suspects, units), record.suspect_flags(), "suspects at {i}");
                assert_eq!(flags(r.excluded, units), record.excluded_flags(), "excluded at {i}");
                for (j, hyp) in record.hypotheses().enumerate() {
                    let (lo, hi) = (r.hypothesis_lower.add(j * n), r.hypothesis_upper.add(j * n));
                    assert_eq!(interval(lo, hi, n), of(hyp.x), "hypothesis {j} at {i}");
                    assert_eq!(*r.refuted.add(j), hyp.refuted, "refuted {j} at {i}");
                }
                assert_eq!(flags(r.standing, h), step.standing, "standing at {i}");
                assert_eq!(flags(r.refuted, h), step.refuted, "refuted at {i}");
                proven += flags(r.faults, units).contains(&true) as usize;
                excluded += flags(r.excluded, units).contains(&true) as usize;
            }
            assert_eq!((r.assumption_refuted, r.degraded), (record.assumption_refuted(), record.degraded()));
            assert_eq!((r.nominal_refuted, r.use_tolerant), (step.nominal_refuted, step.use_tolerant));
            let expected: Vec<u8> = record
                .verdict_values()
                .iter()
                .map(|v| match v {
                    Verdict::Safe => BW_PLAN_SAFE,
                    Verdict::Unknown => BW_PLAN_UNKNOWN,
                    Verdict::Unsafe => BW_PLAN_UNSAFE,
                })
                .collect();
            assert_eq!(verdicts, expected, "verdicts at {i}");
            assert_eq!(c_alerts, record.alert_flags(), "alerts at {i}");
            assert_eq!(r.index, record.index());
            compared += 1;
        }
        (compared, proven, excluded)
    })
}

/// Every bank variant over a stream with a fault on p_l (+3 m, samples 150..250), then on v_e
/// (−4 m/s, samples 300..330): the C interface gives the runtime's bank records, faults proven,
/// units excluded and re-admitted.
#[test]
fn every_bank_variant_steps_through_c_as_the_runtime() {
    let steps = 400;
    let noise = vertex_noise(steps);
    let known: Vec<bool> = (0..steps).map(|k| k % 4 != 1).collect();
    let (p_l, v_e) = (window(0, 3.0, 150, 250), window(4, -4.0, 300, 330));
    for (v, (spec, gain)) in bank_variants().iter().enumerate() {
        let samples = closed_loop(spec, &sine(steps), &noise, &known, |k, y: &mut [f64]| {
            p_l(k, y);
            v_e(k, y);
        });
        let (compared, proven, excluded) = compare_bank(spec, gain, &samples);
        assert_eq!(compared, steps);
        assert!(proven > 0 && excluded > 0 && excluded < steps, "variant {v}: {proven} proven, {excluded} excluded");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Random streams on each bank variant: noise anywhere in its box or at its vertices, u
    /// known or not, a fault of random size on a random channel over a random window.
    #[test]
    fn c_banks_give_the_runtimes_records_over_random_streams(
        variant in 0usize..4,
        noise in proptest::collection::vec(proptest::collection::vec(prop_oneof![-1.0f64..=1.0, Just(1.0), Just(-1.0)], 6), 80),
        known in proptest::collection::vec(any::<bool>(), 80),
        lead in proptest::collection::vec(-3.0f64..=2.0, 80),
        channel in 0usize..6,
        fault in -6.0f64..6.0,
        from in 0usize..60,
        len in 1usize..40,
    ) {
        let (spec, gain) = &bank_variants()[variant];
        let samples = closed_loop(spec, &lead, &noise, &known, window(channel, fault, from, from + len));
        prop_assert_eq!(compare_bank(spec, gain, &samples).0, 80);
    }
}

/// The committed examples/c/acc_bank_plan is what `export --format c` writes for
/// examples/acc_bank.toml now, and its stated sizes are the bank's.
#[test]
fn the_committed_c_bank_export_is_current() {
    let path = root().join("../../examples/acc_bank.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    let export = Export::new(&spec, &gain).unwrap();
    let c = c_source(&export, "acc_bank.toml");
    let dir = root().join("../../examples/c/acc_bank_plan");
    let stale =
        "examples/c/acc_bank_plan is stale: run boundwatch export examples/acc_bank.toml --format c --out examples/c/acc_bank_plan";
    assert!(std::fs::read_to_string(dir.join("boundwatch_plan.h")).unwrap() == c.header, "{stale}");
    assert!(std::fs::read_to_string(dir.join("boundwatch_plan.c")).unwrap() == c.source, "{stale}");
    export.with_bank_plan(|bank| {
        let bank = bank.unwrap();
        let s = bank.sizes();
        for (key, value) in [("WORK", s.work), ("PAIRS", s.pairs), ("FLAGS", s.flags), ("COUNTS", s.counts)] {
            assert!(c.header.contains(&format!("#define BOUNDWATCH_BANK_{key} {value}\n")), "{key}");
        }
        assert_eq!(c.state_bytes, bank_buffers_bytes(s.work, s.pairs, s.flags, s.counts));
        assert!(c.header.contains(&format!("#define BOUNDWATCH_BANK_STATE_BYTES {}\n", c.state_bytes)));
        assert!(c.header.contains("#define BOUNDWATCH_BANK_HYPOTHESES 7\n#define"));
        // the members share their network and boxes: fewer bytes than seven nominal plans
        let nominal = c_source(&Export::new(&SystemFile { faults: None, ..spec.clone() }, &gain).unwrap(), "");
        assert!(nominal.constant_bytes < c.constant_bytes && c.constant_bytes < 7 * nominal.constant_bytes);
    });
    assert!(c.source.contains("const char *const boundwatch_bank_unit_names[BOUNDWATCH_BANK_UNITS] = { \"p_l\""));
}

/// What a bank check refuses, its status and its message.
fn bank_refused(d: &bw_bank) -> (bw_plan_status, String) {
    checked(|text, len| bw_bank_check(d, std::ptr::null_mut(), text, len))
}

/// Bad bank descriptors are BW_PLAN_ERR_PLAN with the part (and the member) named; states of
/// another bank or with bad buffers, and bad samples, are status codes that leave the state as
/// it was: the next good sample gives the runtime's record, and a reset starts over.
#[test]
fn bad_bank_descriptors_states_and_samples_are_status_codes() {
    let (spec, gain) = &bank_variants()[1];
    let export = Export::new(spec, gain).unwrap();
    export.with_bank_plan(|plan| {
        let desc = BankDescriptor::new(plan.unwrap());
        let good = *desc.bank();
        assert_eq!(bank_refused(&good), (BW_PLAN_OK, String::new()));
        // SAFETY: the descriptor's arrays, as many as it says
        let (members, trusts) = unsafe {
            (
                std::slice::from_raw_parts(good.members, good.members_len).to_vec(),
                std::slice::from_raw_parts(good.trusts, good.trusts_len).to_vec(),
            )
        };
        let mut odd_members = members.clone();
        odd_members[3].abi = 9;
        let mut short_member = members.clone();
        short_member[2].x0_lower_len = 5;
        let mut other_inputs = members.clone();
        other_inputs[1].u_upper = other_inputs[1].u_lower;
        let mut odd_trusts = trusts.clone();
        odd_trusts[4] = 2;
        let starts = [0usize, 1, 2, 3, 4, 5, 9];
        let cases: Vec<(bw_bank, &str)> = vec![
            (bw_bank { abi: 2, ..good }, "plan.abi"),
            (bw_bank { tolerant_verdicts: 3, ..good }, "plan.tolerant_verdicts"),
            (bw_bank { members_len: 0, ..good }, "plan.members"),
            (bw_bank { members: std::ptr::null(), ..good }, "plan.members"),
            (bw_bank { members: odd_members.as_ptr(), ..good }, "members[3]: plan.abi"),
            (bw_bank { members: short_member.as_ptr(), ..good }, "members[2]: plan.x0"),
            (bw_bank { members: other_inputs.as_ptr(), ..good }, "plan.members"),
            (bw_bank { readmit_after: 0, ..good }, "plan.readmit_after"),
            (bw_bank { unit_starts: starts.as_ptr(), ..good }, "plan.units"),
            (bw_bank { trusts: odd_trusts.as_ptr(), ..good }, "plan.trusts"),
            (bw_bank { trusts_len: good.trusts_len - 1, ..good }, "plan.trusts"),
            (bw_bank { ignores_len: good.ignores_len + 1, ..good }, "plan.ignores"),
        ];
        for (bad, part) in &cases {
            let (status, text) = bank_refused(bad);
            assert_eq!(status, BW_PLAN_ERR_PLAN, "{part}: {text}");
            assert!(text.starts_with(part), "{part}: {text}");
        }
        let null = bw_bank_check(std::ptr::null(), std::ptr::null_mut(), std::ptr::null_mut(), 0);
        assert_eq!(null, BW_PLAN_ERR_NULL);

        // init: a bad bank leaves no usable state; bad buffers are BW_PLAN_ERR_STATE
        let mut b = BankBuffers::new(&good);
        let bad = bw_bank { abi: 0, ..good };
        assert_eq!(b.init(&bad), BW_PLAN_ERR_PLAN);
        assert_eq!(b.step(&bad, &[0.0; 6], None, 2).0, BW_PLAN_ERR_STATE);
        let init = |b: &mut BankBuffers, work_len: usize, counts: *mut u32, counts_len: usize| {
            bw_bank_init(
                &good,
                &mut b.state,
                b.work.as_mut_ptr(),
                work_len,
                b.pairs.as_mut_ptr(),
                b.pairs.len() / 2,
                b.flags.as_mut_ptr(),
                b.flags.len(),
                counts,
                counts_len,
            )
        };
        let (work_len, counts_len) = (b.work.len(), b.counts.len());
        let (counts, work) = (b.counts.as_mut_ptr(), b.work.as_mut_ptr());
        assert_eq!(init(&mut b, 10, counts, counts_len), BW_PLAN_ERR_STATE);
        assert!(bank_message(&b.state).starts_with("state.work"), "{}", bank_message(&b.state));
        assert_eq!(init(&mut b, work_len, counts, counts_len - 1), BW_PLAN_ERR_STATE);
        assert!(bank_message(&b.state).starts_with("state.counts"), "{}", bank_message(&b.state));
        // the counters inside the work buffer
        assert_eq!(init(&mut b, work_len, work.cast(), counts_len), BW_PLAN_ERR_STATE);
        assert!(bank_message(&b.state).contains("overlaps"), "{}", bank_message(&b.state));
        let misaligned = (counts as usize + 1) as *mut u32;
        assert_eq!(init(&mut b, work_len, misaligned, counts_len - 1), BW_PLAN_ERR_STATE);
        assert_eq!(init(&mut b, work_len, std::ptr::null_mut(), counts_len), BW_PLAN_ERR_STATE);
        assert_eq!(b.init(&good), BW_PLAN_OK);
        let copy = good;
        assert_eq!(b.step(&copy, &[0.0; 6], None, 2).0, BW_PLAN_ERR_STATE);
        assert_eq!(bw_bank_reset(&copy, &mut b.state), BW_PLAN_ERR_STATE);

        // bad samples: the status, the entry named, nothing changed
        let mut runtime = Runtime::from_system_file(spec, gain).unwrap();
        let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
        let mut nan = y;
        nan[5] = f64::NEG_INFINITY;
        let (status, ..) = b.step(&good, &y[..5], None, 2);
        assert_eq!((status, bank_message(&b.state).as_str()), (BW_PLAN_ERR_LENGTH, "y: has 5 entries, expected 6"));
        assert_eq!(b.step(&good, &nan, None, 2).0, BW_PLAN_ERR_NOT_FINITE);
        assert_eq!(bank_message(&b.state), "y[5]: is not finite");
        assert_eq!(b.step(&good, &y, Some(&[30.0, 1.0]), 2).0, BW_PLAN_ERR_OUTSIDE_BOUNDS);
        assert_eq!(bank_message(&b.state), "u[1]: = 1 lies outside its bounds [1.2, 1.6]");
        assert_eq!(b.step(&good, &y, None, 3).0, BW_PLAN_ERR_LENGTH);
        assert_eq!(bank_message(&b.state), "verdicts: has 3 entries, expected 2");
        assert_eq!(b.state.steps, 0);
        let record = runtime.update(0.0, &y, None).unwrap();
        let expected = bits(record.x_tolerant().unwrap().upper());
        let (status, r, ..) = b.step(&good, &y, None, 2);
        assert_eq!(status, BW_PLAN_OK);
        // SAFETY: n doubles in the state's buffer
        assert_eq!(bits(unsafe { doubles(r.x_tolerant_upper, 6) }), expected);
        assert_eq!(bw_bank_reset(&good, &mut b.state), BW_PLAN_OK);
        assert_eq!(b.state.steps, 0);
        let (_, r, ..) = b.step(&good, &y, None, 2);
        // SAFETY: as above
        assert_eq!(bits(unsafe { doubles(r.x_tolerant_upper, 6) }), expected);
        // a state position the library did not write is refused, not followed
        b.state.nominal_member = 7;
        assert_eq!(b.step(&good, &y, None, 2).0, BW_PLAN_ERR_STATE);
        assert!(bank_message(&b.state).contains("state.nominal_member"), "{}", bank_message(&b.state));
    });
}
