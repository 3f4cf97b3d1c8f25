//! The run-time steps allocate nothing: a counting global allocator (this test binary's own)
//! counts the allocations of the calling thread while the observer, the set-membership
//! estimator, the bank, the shield and the runtime step, after their construction and a first
//! step (CROWN's observers from the first step on), and a stream allocates nothing per line
//! once it runs (on one thread or two).

use boundwatch::bounds::BoundMethod;
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::observer::bank::Bank;
use boundwatch::observer::{Ahead, Observer, ObserverOptions};
use boundwatch::runtime::Runtime;
use boundwatch::shield::Shield;
use std::path::Path;

#[path = "support/counting.rs"]
mod counting;
use counting::{all_allocations, allocations};

fn example(name: &str) -> SystemFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name);
    SystemFile::load(&path, None).expect("the example loads")
}

/// The ACC's measurements along a short trajectory (sound for the bounds of acc.toml).
fn acc_measurements() -> Vec<[f64; 6]> {
    (0..40).map(|k| [50.0 + 0.9 * k as f64, 20.0, 0.0, 10.0 + k as f64, 20.0, 0.0]).collect()
}

#[test]
fn the_counter_sees_an_allocation() {
    // the test can fail: a Vec of one element is one allocation
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1.0f64]))), 1);
}

#[test]
fn observer_steps_allocate_nothing() {
    for name in ["numerical.toml", "acc.toml"] {
        let spec = example(name);
        let gain = design(&spec.model, &spec.design).unwrap();
        let model = &spec.model;
        let (p, outs) = (model.p(), model.coupling.network.outputs());
        let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
        let (a_lo, a_hi) = (vec![-1.0; outs], vec![1.0; outs]);
        let applied = vec![0.0; outs];
        let y: Vec<f64> = model.output(&model.bounds.x0.lower, &vec![0.0; p]);
        let mut observer = Observer::new(model, &gain, spec.options).unwrap();
        observer.step(&y, &u_lo, &u_hi).unwrap();
        let n = allocations(|| {
            for _ in 0..50 {
                observer.step(&y, &u_lo, &u_hi).unwrap();
                observer.step(&y, &u_lo, &u_lo).unwrap();
                observer.step_without_measurement(&u_lo, &u_hi).unwrap();
                observer.step_with_applied_output(&y, &u_lo, &u_hi, &applied).unwrap();
                observer.predict_ahead(5, Ahead::Outputs { lower: &a_lo, upper: &a_hi }, |_, _| {}).unwrap();
                let ahead = Ahead::Network { u_lower: &u_lo, u_upper: &u_hi, also: None };
                observer.predict_ahead(5, ahead, |_, _| {}).unwrap();
                observer.reset();
            }
        });
        assert_eq!(n, 0, "{name}: the observer's steps allocated {n} times");
    }
}

#[test]
fn crown_observers_allocate_nothing_from_the_first_step() {
    // CROWN's workspace fills its per-call sets within the capacity reserved at construction,
    // also in a clone (the observer clones one network's workspace, a caller may clone the
    // observer): no first step allocates either
    let spec = example("acc.toml");
    let gain = design(&spec.model, &spec.design).unwrap();
    let model = &spec.model;
    let options = ObserverOptions { bound_method: BoundMethod::Crown, ..spec.options };
    let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
    let ys = acc_measurements();
    let built = Observer::new(model, &gain, options).unwrap();
    let mut clone = built.clone();
    let mut observer = built;
    let n = allocations(|| {
        for y in &ys {
            observer.step(y, &u_lo, &u_hi).unwrap();
            clone.step(y, &u_lo, &u_hi).unwrap();
        }
    });
    assert_eq!(n, 0, "the CROWN observers' steps allocated {n} times");
    assert_eq!(observer.state().lower(), clone.state().lower());
}

#[test]
fn set_member_steps_allocate_nothing() {
    use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
    let spec = example("acc.toml");
    let model = &spec.model;
    let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
    let ys = acc_measurements();
    for generators in [12, 40] {
        let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
        let mut est = SetMember::new(model, None, options).unwrap();
        est.step(&ys[0], &u_lo, &u_hi).unwrap();
        let n = allocations(|| {
            for (k, y) in ys.iter().enumerate() {
                est.step(y, &u_lo, &u_hi).unwrap();
                if k % 7 == 3 {
                    est.step_without_measurement(&u_lo, &u_hi, None).unwrap();
                }
                if k % 5 == 1 {
                    est.step_with_applied_output(y, &u_lo, &u_hi, &[0.0]).unwrap();
                }
            }
            est.reset();
        });
        assert_eq!(n, 0, "the set-membership estimator's steps allocated {n} times ({generators} generators)");
    }
}

#[test]
fn relaxed_set_member_steps_allocate_nothing() {
    // the numerical example's network reads the state: its term is CROWN's linear relaxation
    // (the workspace built in SetMember::new), from the first step on, also in a clone
    use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
    let spec = example("numerical.toml");
    let gain = design(&spec.model, &spec.design).unwrap();
    let model = &spec.model;
    let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
    let ys: Vec<[f64; 2]> = (0..40).map(|k| [0.5 - 0.01 * k as f64, 0.4 + 0.005 * k as f64]).collect();
    let options = SetMemberOptions { generators: 8, bound_method: BoundMethod::Ibp };
    let built = SetMember::new(model, Some(gain.l()), options).unwrap();
    let mut clone = built.clone();
    let mut est = built;
    let n = allocations(|| {
        for (k, y) in ys.iter().enumerate() {
            est.step(y, &u_lo, &u_hi).unwrap();
            clone.step(y, &u_lo, &u_lo).unwrap();
            if k % 7 == 3 {
                est.step_without_measurement(&u_lo, &u_hi, None).unwrap();
            }
        }
        est.reset();
    });
    assert_eq!(n, 0, "the relaxed set-membership steps allocated {n} times");
    assert!(
        est.relaxed_steps() > 20 && clone.relaxed_steps() > 20,
        "{} {}",
        est.relaxed_steps(),
        clone.relaxed_steps()
    );
}

#[test]
fn bank_steps_allocate_nothing() {
    let spec = example("acc.toml");
    let gain = design(&spec.model, &spec.design).unwrap();
    let model = &spec.model;
    let faults = spec.faults.clone().expect("acc.toml has [faults]");
    let mut tight = spec.options;
    tight.estimator = boundwatch::observer::Estimator::Zonotope { generators: 24 };
    for options in [spec.options, tight] {
        let mut bank = Bank::design(model, &gain, &spec.design, options, &faults).unwrap();
        let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
        let ys = acc_measurements();
        bank.step(&ys[0], &u_lo, &u_hi).unwrap();
        let n = allocations(|| {
            for (k, y) in ys.iter().enumerate() {
                let mut faulty = *y;
                // a sensor fault from the middle on: refuted hypotheses, exclusion, re-admission
                if k > 20 {
                    faulty[3] += 50.0;
                }
                bank.step(&faulty, &u_lo, &u_hi).unwrap();
                if k % 7 == 3 {
                    bank.step_without_measurement(&u_lo, &u_hi).unwrap();
                }
                if k % 5 == 1 {
                    bank.step_with_applied_output(&faulty, &u_lo, &u_hi, &[0.0]).unwrap();
                }
            }
        });
        assert_eq!(n, 0, "the bank's steps ({:?}) allocated {n} times", options.estimator);
    }
}

#[test]
fn shield_decisions_allocate_nothing() {
    let spec = example("acc.toml");
    let shield_spec = spec.shield.clone().expect("acc.toml has [shield]");
    let mut shield = Shield::new(&spec.model, &spec.safety, &shield_spec).unwrap();
    let (lower, upper) = ([49.9, 19.9, -0.1, 9.9, 19.9, -0.1], [50.1, 20.1, 0.1, 10.1, 20.1, 0.1]);
    shield.decide(&lower, &upper, &[0.0]).unwrap();
    let n = allocations(|| {
        for k in 0..50 {
            let candidate = [-2.0 + 0.08 * k as f64];
            shield.decide(&lower, &upper, &candidate).unwrap();
        }
    });
    assert_eq!(n, 0, "the shield's decisions allocated {n} times");
}

#[test]
fn runtime_updates_allocate_nothing() {
    let spec = example("acc.toml");
    let gain = design(&spec.model, &spec.design).unwrap();
    let ts = spec.model.ts;
    let ys = acc_measurements();
    // with the bank and the shield (the file's), and the nominal monitor without them
    let mut nominal_spec = spec.clone();
    nominal_spec.faults = None;
    nominal_spec.shield = None;
    let mut tight_spec = spec.clone();
    tight_spec.options.estimator = boundwatch::observer::Estimator::Zonotope { generators: 24 };
    for (what, spec) in [("bank and shield", &spec), ("nominal", &nominal_spec), ("tight bank and shield", &tight_spec)]
    {
        let mut runtime = Runtime::from_system_file(spec, &gain).unwrap();
        runtime.update(0.0, &ys[0], None).unwrap();
        let shielded = spec.shield.is_some();
        let n = allocations(|| {
            let mut k = 1;
            for (i, y) in ys.iter().enumerate().skip(1) {
                // every ninth sample is missing: the runtime predicts through it
                k += if i % 9 == 0 { 2 } else { 1 };
                let t = k as f64 * ts;
                if shielded && i % 2 == 0 {
                    runtime.update_shielded(t, y, None, &[0.0]).unwrap();
                } else {
                    runtime.update(t, y, None).unwrap();
                }
            }
        });
        assert_eq!(n, 0, "{what}: the runtime's updates allocated {n} times");
    }
}

/// A stream of `lines` ACC rows (the closed loop, noise-free) as CSV with a header.
fn acc_csv(spec: &SystemFile, lines: usize) -> String {
    let model = &spec.model;
    let u = model.bounds.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut csv = String::from("t,p_l,v_l,a_l,p_e,v_e,a_e\n");
    for k in 0..lines {
        let t = k as f64 * model.ts;
        let row: Vec<String> = x.iter().map(|v| v.to_string()).collect();
        csv.push_str(&format!("{t},{}\n", row.join(",")));
        let f = model.network_effect(&x, &u);
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[0.3], &[0.0; 6]);
    }
    csv
}

/// Three times the lines cost no more allocations (on every thread, the formatting thread's
/// included) than one time, on one thread and on two, with the set-membership estimator: what a
/// stream allocates is set up once (the two-thread path's batches fill in the first 1 024 lines).
#[test]
fn stream_lines_allocate_nothing_once_running() {
    use boundwatch::runtime::{run_stream_threads, StreamThreads};
    let mut spec = example("acc.toml");
    spec.faults = None;
    spec.shield = None;
    spec.options.estimator = boundwatch::observer::Estimator::Zonotope { generators: 12 };
    let gain = design(&spec.model, &spec.design).unwrap();
    let (short, long) = (acc_csv(&spec, 1500), acc_csv(&spec, 4500));
    for threads in [StreamThreads::One, StreamThreads::Two] {
        let run = |csv: &str| {
            let runtime = Runtime::from_system_file(&spec, &gain).unwrap();
            all_allocations(|| {
                let input = std::io::BufReader::with_capacity(1 << 16, csv.as_bytes());
                let stats = run_stream_threads(runtime, input, std::io::sink(), threads).unwrap();
                assert_eq!(stats.errors, 0);
            })
        };
        // other tests of this binary may allocate meanwhile: only ever more, so the least
        // difference of a few tries is the stream's own
        let mut extra = usize::MAX;
        for _ in 0..5 {
            extra = extra.min(run(&long).saturating_sub(run(&short)));
            if extra == 0 {
                break;
            }
        }
        assert_eq!(extra, 0, "{threads:?}: 3 000 more lines allocated {extra} more times");
    }
}
