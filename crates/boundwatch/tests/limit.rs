//! The exact limit (METHOD §9.1) as the project's yardstick: every sound monitor's interval
//! contains the LP hull of x\[K\], on the ACC and on random linear plants and measured-input
//! networks, with disturbances anywhere in their boxes and at their vertices.

#[path = "support/random.rs"]
mod random;

use boundwatch::design::{design, Gain};
use boundwatch::io::SystemFile;
use boundwatch::limit::{hull, limit, Limit, LimitSettings, Sample};
use boundwatch::runtime::Runtime;
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::Model;
use random::sample_in;
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn paper_controller() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.onnx");
    p.exists().then_some(p)
}

/// The samples of a closed-loop run (disturbances drawn in their boxes, at the vertices with
/// `vertices`) and, per sample, the runtime's record x\[k\] (lower, upper) and, with a bank,
/// x_tolerant.
struct Run {
    samples: Vec<Sample>,
    truth: Vec<Vec<f64>>,
    x: Vec<(Vec<f64>, Vec<f64>)>,
    tolerant: Vec<Option<(Vec<f64>, Vec<f64>)>>,
}

fn closed_loop(runtime: &mut Runtime, model: &Model, x0: &[f64], steps: usize, seed: u64, vertices: bool) -> Run {
    let mut rng = Rng::new(seed);
    let b = &model.bounds;
    let mut x = x0.to_vec();
    let mut run = Run { samples: Vec::new(), truth: Vec::new(), x: Vec::new(), tolerant: Vec::new() };
    for k in 0..steps {
        let v = sample_in(&mut rng, &b.v, vertices);
        let u = sample_in(&mut rng, &b.u, vertices);
        let w = sample_in(&mut rng, &b.w, vertices);
        let d = sample_in(&mut rng, &b.d, vertices);
        let y = model.output(&x, &v);
        let record = runtime.update(k as f64 * model.ts, &y, Some(&u)).expect("a valid sample");
        run.x.push((record.x().lower().to_vec(), record.x().upper().to_vec()));
        run.tolerant.push(record.x_tolerant().map(|t| (t.lower().to_vec(), t.upper().to_vec())));
        run.truth.push(x.clone());
        run.samples.push(Sample { index: k as u64, y: y.clone(), u: Some(u.clone()) });
        x = next_state(model, &x, &y, &u, &d, &w);
    }
    run
}

/// The interval [lower, upper] contains the hull's primal values up to `tolerance` (relative
/// to the size of the value).
fn contains(lower: &[f64], upper: &[f64], limit_lower: &[f64], limit_upper: &[f64], tolerance: f64) -> bool {
    (0..lower.len()).all(|i| {
        let slack = tolerance * (1.0 + limit_lower[i].abs().max(limit_upper[i].abs()));
        lower[i] <= limit_lower[i] + slack && limit_upper[i] <= upper[i] + slack
    })
}

fn ends(limit: &Limit) -> (Vec<f64>, Vec<f64>) {
    let h = limit.nominal.as_ref().expect("fault-free data are consistent");
    (h.lower.iter().map(|b| b.value).collect(), h.upper.iter().map(|b| b.value).collect())
}

fn acc(network: Option<&Path>) -> (SystemFile, Gain) {
    let spec = SystemFile::load(&examples().join("acc.toml"), network).expect("acc.toml loads");
    let gain = design(&spec.model, &spec.design).expect("ACC design");
    (spec, gain)
}

#[test]
fn acc_monitor_contains_the_exact_hull() {
    let network = paper_controller();
    let (spec, gain) = acc(network.as_deref());
    let mut runtime = Runtime::from_system_file(&spec, &gain).unwrap();
    let x0 = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let run = closed_loop(&mut runtime, &spec.model, &x0, 301, 7, false);
    let units: Vec<Vec<usize>> = (0..spec.model.p()).map(|c| vec![c]).collect();
    let started = std::time::Instant::now();
    let lim = limit(&spec.model, &run.samples, 300, &units, &LimitSettings::default()).unwrap();
    eprintln!("limit at 300 with {} hypotheses: {:.2} s", units.len() + 1, started.elapsed().as_secs_f64());
    let (lo, hi) = ends(&lim);
    let h = lim.nominal.as_ref().unwrap();
    assert!(h.solved(), "{h:?}");
    eprintln!("violation {:.2e}", h.violation());
    // the truth is one consistent history
    assert!(contains(&lo, &hi, &run.truth[300], &run.truth[300], 1e-9));
    let (xl, xu) = &run.x[300];
    assert!(contains(xl, xu, &lo, &hi, 1e-9), "monitor {xl:?} {xu:?} hull {lo:?} {hi:?}");
    let (tl, tu) = lim.tolerant().unwrap();
    let (ql, qu) = run.tolerant[300].as_ref().expect("acc.toml has [faults]");
    assert!(contains(ql, qu, &tl, &tu, 1e-9));
    let widths = h.widths();
    eprintln!("hull      {:?}", widths);
    eprintln!("monitor   {:?}", xl.iter().zip(xu).map(|(l, u)| u - l).collect::<Vec<_>>());
    eprintln!("tol hull  {:?}", tl.iter().zip(&tu).map(|(l, u)| u - l).collect::<Vec<_>>());
    eprintln!("tolerant  {:?}", ql.iter().zip(qu).map(|(l, u)| u - l).collect::<Vec<_>>());
    // a single hull is the same as the nominal part of the limit
    let single = hull(&spec.model, &run.samples, 300, &[], &LimitSettings::default()).unwrap().unwrap();
    assert_eq!(single.widths(), widths);
}
