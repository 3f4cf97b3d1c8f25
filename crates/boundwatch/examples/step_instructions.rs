//! N steps of one estimator on the example plants, for counting instructions per step with
//! callgrind (repeatable on a loaded machine, unlike wall-clock time):
//!
//! ```text
//! cargo build --profile bench -p boundwatch --example step_instructions
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_instructions MODE N
//! ```
//!
//! run at two N; (total(N2) − total(N1)) / (N2 − N1) is the count per step. MODE: `num` (the
//! numerical example), `accm` / `accs` (the ACC interval step, network from the measurement /
//! the state interval), `zono12` / `zono24` (the set-membership step, 12 / 24 generators),
//! `bank` / `bankint` (the bank of 7 on set-membership / interval members; a third argument
//! sets the generator budget, default 24), `stream` / `streamz` (the nominal monitor end to end
//! on an N-line ACC CSV, interval / with the set-membership estimator), `streambank` /
//! `streambankz` (the same with the bank and the shield), `gen` (only the CSV of the stream
//! modes, whose count per line is to be subtracted from theirs). A third argument `1` or `2`
//! runs a stream mode on that many threads (default: as `run_stream` chooses); with `2`,
//! `valgrind --tool=callgrind --separate-threads=yes` counts the stepping thread (the first
//! file) apart from the formatting one.
use boundwatch::bounds::BoundMethod;
use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::observer::bank::{Bank, FaultModel};
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::observer::{Estimator, Observer, ObserverOptions};
use boundwatch::runtime::{run_stream_threads, RuntimeConfig, StreamThreads};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::NetworkInput;
use std::hint::black_box;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args[1].as_str();
    let n: usize = args[2].parse().unwrap();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let name = if mode == "num" { "numerical.toml" } else { "acc.toml" };
    let spec = SystemFile::load(&dir.join(name), None).unwrap();
    let mut model = spec.model.clone();
    let (u_lo, u_hi) = (model.bounds.u.lower.clone(), model.bounds.u.upper.clone());
    let mut acc = 0.0;
    match mode {
        "num" | "accm" | "accs" => {
            let options = if mode == "num" { spec.options } else { ObserverOptions::default() };
            if mode == "accs" {
                model.coupling.source = NetworkInput::StateInterval;
            }
            let gain = design(&model, &spec.design).unwrap();
            let mut obs = Observer::new(&model, &gain, options).unwrap();
            let y: Vec<f64> = if mode == "num" { vec![0.3, -0.2] } else { vec![50.0, 20.0, 0.1, 10.0, 20.0, -0.1] };
            for _ in 0..n {
                let s = obs.step(black_box(&y), &u_lo, &u_hi).unwrap();
                acc += black_box(s.x_pred().upper()[0]);
            }
        }
        "zono12" | "zono24" => {
            let generators = if mode == "zono12" { 12 } else { 24 };
            let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
            let mut est = SetMember::new(&model, None, options).unwrap();
            let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
            let u = model.bounds.u.lower.clone();
            let mut stream = Vec::new();
            for k in 0..4096 {
                let v: Vec<f64> = (0..6).map(|i| 0.0009 * (((k * 7 + i * 3) % 11) as f64 / 5.0 - 1.0)).collect();
                let y = model.output(&x, &v);
                let f = model.network_effect(&y, &u);
                let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
                x = boundwatch::scenario::next_state_with_effect(&model, &x, &f, &d, &[0.0; 6]);
                stream.push(y);
            }
            let mut k = 0;
            for _ in 0..n {
                if k == stream.len() {
                    est.reset();
                    k = 0;
                }
                let s = est.step(black_box(&stream[k]), &u_lo, &u_hi).unwrap();
                k += 1;
                acc += black_box(s.x_pred().upper()[0]);
            }
        }
        "stream" | "streamz" | "streambank" | "streambankz" | "gen" => {
            // the monitor end to end on an n-line ACC CSV (in memory, JSON lines to a sink)
            let mut spec = spec;
            if mode.ends_with('z') {
                spec.options.estimator = Estimator::Zonotope { generators: 12 };
            }
            let gain = design(&spec.model, &spec.design).unwrap();
            let model = &spec.model;
            let u = model.bounds.u.lower.clone();
            let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
            let mut csv = String::from("t,p_l,v_l,a_l,p_e,v_e,a_e\n");
            for k in 0..n {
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
            if mode == "gen" {
                println!("{}", csv.len());
                return;
            }
            let input = std::io::BufReader::with_capacity(1 << 16, csv.as_bytes());
            let runtime = if mode.starts_with("streambank") {
                boundwatch::runtime::Runtime::from_system_file(&spec, &gain).unwrap()
            } else {
                boundwatch::runtime::Runtime::new(RuntimeConfig::from_system_file(&spec, &gain)).unwrap()
            };
            let threads = match args.get(3).map(String::as_str) {
                Some("1") => StreamThreads::One,
                Some("2") => StreamThreads::Two,
                _ => StreamThreads::Auto,
            };
            let stats = run_stream_threads(runtime, input, std::io::sink(), threads).unwrap();
            acc += stats.records as f64;
        }
        _ => {
            let gain = design(&model, &spec.design).unwrap();
            let faults = FaultModel::default();
            let b = &model.bounds;
            let mut rng = Rng::new(1);
            let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
            let mut stream = Vec::new();
            for k in 0..4000 {
                let v: Vec<f64> = (0..6).map(|i| rng.uniform(b.v.lower[i], b.v.upper[i])).collect();
                let w: Vec<f64> = (0..6).map(|i| rng.uniform(b.w.lower[i], b.w.upper[i])).collect();
                let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
                let y = model.output(&x, &v);
                x = next_state(&model, &x, &y, &u_lo, &d, &w);
                stream.push(y);
            }
            let mut options = spec.options;
            let generators: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(24);
            if mode == "bank" {
                options.estimator = Estimator::Zonotope { generators };
            }
            let mut bank = Bank::design(&model, &gain, &spec.design, options, &faults).unwrap();
            let mut k = 0;
            for _ in 0..n {
                if k == stream.len() {
                    bank.reset();
                    k = 0;
                }
                let s = bank.step(black_box(&stream[k]), &u_lo, &u_hi).unwrap();
                acc += black_box(s.tolerant.x_pred().upper()[0]);
                k += 1;
            }
        }
    }
    println!("{acc}");
}
