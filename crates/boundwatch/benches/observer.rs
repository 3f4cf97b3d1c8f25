//! Criterion benchmarks: one observer step (numerical example; 6 states with a 5-20-1 tanh
//! network; the exported plan of the nominal ACC monitor; the set-membership estimator on the
//! ACC and on the numerical example, its network's term relaxed or a box), the network bound
//! alone, and the Theorem 4 design for n = p = 6.

use boundwatch::bounds::{BoundMethod, NetworkBounds};
use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::monitor::Verdict;
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::plan::export::Export;
use boundwatch::plan::State;
use boundwatch::runtime::StreamThreads;
use boundwatch::system::NetworkInput;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> (SystemFile, Gain) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name);
    let spec = SystemFile::load(&path, None).expect("example loads");
    let gain = design(&spec.model, &spec.design).expect("design");
    (spec, gain)
}

fn observer_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("observer_step");
    let (num, num_gain) = load("numerical.toml");
    let mut obs = Observer::new(&num.model, &num_gain, num.options).unwrap();
    let (u_lo, u_hi) = (num.model.bounds.u.lower.clone(), num.model.bounds.u.upper.clone());
    let y = [0.3, -0.2];
    group.bench_function("numerical_2_states_3_5_2_tanh", |b| {
        b.iter(|| {
            let s = obs.step(black_box(&y), &u_lo, &u_hi).unwrap();
            black_box(s.x_pred().upper()[0]);
        })
    });
    let (acc, acc_gain) = load("acc.toml");
    let y = [50.0, 20.0, 0.1, 10.0, 20.0, -0.1];
    let (u_lo, u_hi) = (acc.model.bounds.u.lower.clone(), acc.model.bounds.u.upper.clone());
    for source in [NetworkInput::Measurement, NetworkInput::StateInterval] {
        let mut model = acc.model.clone();
        model.coupling.source = source;
        // the gain is bound to its model (the input source is part of it)
        let gain =
            if source == acc.model.coupling.source { acc_gain.clone() } else { design(&model, &acc.design).unwrap() };
        let mut obs = Observer::new(&model, &gain, ObserverOptions::default()).unwrap();
        let name = match source {
            NetworkInput::Measurement => "acc_6_states_5_20_1_tanh_measured_input",
            NetworkInput::StateInterval => "acc_6_states_5_20_1_tanh_state_interval_input",
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                let s = obs.step(black_box(&y), &u_lo, &u_hi).unwrap();
                black_box(s.x_pred().upper()[0]);
            })
        });
    }
    // the exported plan of the nominal ACC monitor (the measured step above and the verdicts),
    // stepped with no heap
    let (nominal, nominal_gain) = load("acc_nominal.toml");
    let export = Export::new(&nominal, &nominal_gain).unwrap();
    export.with_plan(|plan| {
        let sizes = plan.sizes();
        let (mut work, mut pairs) = (vec![0.0; sizes.work], vec![[0.0; 2]; sizes.pairs]);
        let mut faults = vec![false; sizes.flags];
        let mut state = State::new(plan, &mut work, &mut pairs, &mut faults).unwrap();
        let (mut now, mut alerts) = ([Verdict::Unknown; 2], [false; 2]);
        group.bench_function("acc_6_states_plan_measured_input", |b| {
            b.iter(|| {
                let s = plan.step(&mut state, black_box(&y), None, &mut now, &mut alerts).unwrap();
                black_box(s.x_pred.upper()[0]);
            })
        });
    });
    // the set-membership estimator (zonotope with strips, L = 0) on the same ACC step, at the
    // budgets 2 n and 4 n
    for generators in [12, 24] {
        let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
        let mut est = SetMember::new(&acc.model, None, options).unwrap();
        // a stream of consistent samples: the step on a repeated y would empty the set
        let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
        let u = acc.model.bounds.u.lower.clone();
        let mut stream = Vec::new();
        for k in 0..4096 {
            let v: Vec<f64> = (0..6).map(|i| 0.0009 * (((k * 7 + i * 3) % 11) as f64 / 5.0 - 1.0)).collect();
            let y = acc.model.output(&x, &v);
            let f = acc.model.network_effect(&y, &u);
            let d = [0.6 * (k as f64 * acc.model.ts / 40.0 * std::f64::consts::TAU).sin()];
            x = boundwatch::scenario::next_state_with_effect(&acc.model, &x, &f, &d, &[0.0; 6]);
            stream.push(y);
        }
        let mut k = 0;
        group.bench_function(format!("acc_6_states_zonotope_{generators}_generators_measured_input"), |b| {
            b.iter(|| {
                if k == stream.len() {
                    est.reset();
                    k = 0;
                }
                let s = est.step(black_box(&stream[k]), &u_lo, &u_hi).unwrap();
                k += 1;
                black_box(s.x_pred().upper()[0]);
            })
        });
    }
    // the set-membership estimator on the numerical example, whose network reads the state:
    // its term through the linear relaxation (the default) or as the box of f, u known or only
    // in its box [−10, 10]
    let num_stream: Vec<([f64; 2], [f64; 1])> = {
        let mut x = vec![0.5, 0.5];
        (0..4096)
            .map(|k| {
                let u = [10.0 * (0.25 * k as f64).sin()];
                let v = [0.009 * (((k * 7) % 11) as f64 / 5.0 - 1.0), 0.009 * (((k * 3) % 13) as f64 / 6.0 - 1.0)];
                let y = num.model.output(&x, &v);
                let w = [0.1 * (0.1 * std::f64::consts::PI * k as f64).cos(); 2];
                x = boundwatch::scenario::next_state(&num.model, &x, &y, &u, &[], &w);
                ([y[0], y[1]], u)
            })
            .collect()
    };
    let (num_lo, num_hi) = (num.model.bounds.u.lower.clone(), num.model.bounds.u.upper.clone());
    for (relax, known) in [(true, true), (true, false), (false, true)] {
        let options = SetMemberOptions { generators: 4, bound_method: BoundMethod::Ibp };
        let mut est = SetMember::new(&num.model, None, options).unwrap();
        est.set_relaxation(relax);
        let mut k = 0;
        let name = format!(
            "numerical_zonotope_4_generators_{}_u_{}",
            if relax { "relaxed" } else { "box" },
            if known { "known" } else { "boxed" }
        );
        group.bench_function(name, |b| {
            b.iter(|| {
                if k == num_stream.len() {
                    est.reset();
                    k = 0;
                }
                let (y, u) = &num_stream[k];
                let s = if known { est.step(black_box(y), u, u) } else { est.step(black_box(y), &num_lo, &num_hi) };
                k += 1;
                black_box(s.unwrap().x_pred().upper()[0]);
            })
        });
    }
    group.finish();

    let mut net = NetworkBounds::new(&acc.model.coupling.network, BoundMethod::Ibp);
    let (lo, hi) = ([30.0, 1.4, 19.0, 39.0, -1.0], [30.0, 1.4, 21.0, 41.0, 1.0]);
    let (mut out_lo, mut out_hi) = ([0.0], [0.0]);
    c.bench_function("ibp_5_20_1_tanh", |b| {
        b.iter(|| {
            net.bound(black_box(&lo), black_box(&hi), &mut out_lo, &mut out_hi);
            black_box(out_hi[0]);
        })
    });
}

fn theorem4(c: &mut Criterion) {
    let (acc, _) = load("acc.toml");
    c.bench_function("theorem4_design_n6_p6", |b| b.iter(|| black_box(design(&acc.model, &acc.design).unwrap())));
}

/// The monitor end to end: a 10⁶-line CSV of the ACC closed loop, parsed, observed, judged and
/// written as JSON lines (to a sink). `acc_1e6_lines` is wall-clock time (the number in
/// docs/performance.md, on an idle machine); `acc_1e6_lines_cpu` the same run timed by the thread's
/// own CPU time (Linux: `/proc/thread-self/schedstat`, elsewhere wall-clock), which other jobs
/// on a shared machine disturb far less; `acc_1e6_lines_zonotope` the same rows with the
/// set-membership estimator beside the observer (`[observer] kind = "zonotope"`).
fn monitor_stream(c: &mut Criterion) {
    let (acc, gain) = load("acc.toml");
    let model = &acc.model;
    let u = model.bounds.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut csv = String::from("t,p_l,v_l,a_l,p_e,v_e,a_e\n");
    let lines = 1_000_000;
    for k in 0..lines {
        let t = k as f64 * model.ts;
        let lead = 0.6 * (t / 40.0 * std::f64::consts::TAU).sin();
        csv.push_str(&format!("{t}"));
        for v in &x {
            csv.push_str(&format!(",{v}"));
        }
        csv.push('\n');
        let f = model.network_effect(&x, &u);
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead], &[0.0; 6]);
    }
    let run = || {
        let config = boundwatch::runtime::RuntimeConfig::from_system_file(&acc, &gain);
        let input = std::io::BufReader::with_capacity(1 << 16, csv.as_bytes());
        let stats = boundwatch::runtime::run_stream(config, input, std::io::sink()).unwrap();
        assert_eq!(stats.records, lines as u64);
    };
    // the same rows with ±2 ms of timestamp jitter, monitored by examples/acc_jitter.toml (the
    // plant discretised for every interval in [46, 54] ms)
    let (jittered, jittered_gain) = load("acc_jitter.toml");
    let mut rng = boundwatch::scenario::Rng::new(7);
    let mut jittered_csv = String::with_capacity(csv.len() + lines * 4);
    for (k, line) in csv.lines().enumerate() {
        match (k, line.split_once(',')) {
            (0, _) | (1, _) | (_, None) => jittered_csv.push_str(line),
            (_, Some((_, rest))) => {
                let t = (k - 1) as f64 * model.ts + rng.uniform(-0.002, 0.002);
                jittered_csv.push_str(&format!("{t},{rest}"));
            }
        }
        jittered_csv.push('\n');
    }
    let run_jittered = || {
        let config = boundwatch::runtime::RuntimeConfig::from_system_file(&jittered, &jittered_gain);
        let runtime = boundwatch::runtime::Runtime::new(config).unwrap().with_timing(jittered.stream).unwrap();
        let input = std::io::BufReader::with_capacity(1 << 16, jittered_csv.as_bytes());
        let stats = boundwatch::runtime::run_stream_with(runtime, input, std::io::sink()).unwrap();
        assert_eq!((stats.records, stats.errors), (lines as u64, 0));
    };
    // the same rows with the set-membership estimator beside the observer (`[observer] kind =
    // "zonotope"`, 2 n = 12 generators)
    let mut zonotope = acc.clone();
    zonotope.options.estimator = boundwatch::observer::Estimator::Zonotope { generators: 12 };
    // on one thread (run_stream's choice) or on two (the rows read and stepped on this thread,
    // the records formatted and written on another)
    let run_zonotope_on = |threads: StreamThreads| {
        let config = boundwatch::runtime::RuntimeConfig::from_system_file(&zonotope, &gain);
        let runtime = boundwatch::runtime::Runtime::new(config).unwrap();
        let input = std::io::BufReader::with_capacity(1 << 16, csv.as_bytes());
        let stats = boundwatch::runtime::run_stream_threads(runtime, input, std::io::sink(), threads).unwrap();
        assert_eq!(stats.records, lines as u64);
    };
    let run_zonotope = || {
        let config = boundwatch::runtime::RuntimeConfig::from_system_file(&zonotope, &gain);
        let input = std::io::BufReader::with_capacity(1 << 16, csv.as_bytes());
        let stats = boundwatch::runtime::run_stream(config, input, std::io::sink()).unwrap();
        assert_eq!(stats.records, lines as u64);
    };
    let mut group = c.benchmark_group("monitor_stream");
    group.sample_size(10);
    group.throughput(criterion::Throughput::Elements(lines as u64));
    group.bench_function("acc_1e6_lines", |b| b.iter(run));
    group.bench_function("acc_1e6_lines_jitter_2ms", |b| b.iter(run_jittered));
    group.bench_function("acc_1e6_lines_zonotope", |b| b.iter(run_zonotope));
    group.bench_function("acc_1e6_lines_zonotope_two_threads", |b| b.iter(|| run_zonotope_on(StreamThreads::Two)));
    // the CPU time of the calling thread: the whole sequential interval stream, and the stepping
    // thread of the two-thread stream with the set-membership estimator (its critical path)
    group.bench_function("acc_1e6_lines_cpu", |b| {
        b.iter_custom(|iters| {
            let start = thread_cpu_time();
            for _ in 0..iters {
                run();
            }
            thread_cpu_time().saturating_sub(start)
        })
    });
    group.bench_function("acc_1e6_lines_zonotope_cpu", |b| {
        b.iter_custom(|iters| {
            let start = thread_cpu_time();
            for _ in 0..iters {
                run_zonotope_on(StreamThreads::Two);
            }
            thread_cpu_time().saturating_sub(start)
        })
    });
    group.finish();
}

/// The calling thread's CPU time: the first field of `/proc/thread-self/schedstat`
/// (nanoseconds on a CPU); where that cannot be read, the time since the first call.
fn thread_cpu_time() -> std::time::Duration {
    static EPOCH: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .map(std::time::Duration::from_nanos)
        .unwrap_or_else(|| EPOCH.get_or_init(std::time::Instant::now).elapsed())
}

criterion_group!(benches, observer_step, theorem4, monitor_stream);
criterion_main!(benches);
