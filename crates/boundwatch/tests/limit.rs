//! The exact limit (docs/method.md §9.1) as the project's yardstick: every sound monitor's interval
//! (the interval observer's and the set-membership estimator's) contains the LP hull of x\[K\],
//! on the ACC and on random linear plants and measured-input networks, with disturbances
//! anywhere in their boxes and at their vertices.

#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::bounds::BoundMethod;
use boundwatch::config::SystemFile;
use boundwatch::design::{design, DesignMethod, Gain};
use boundwatch::limit::{hull, hull_through, limit, Hull, Limit, LimitSettings, Sample};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::observer::{Estimator, Observer, ObserverOptions};
use boundwatch::runtime::{Runtime, RuntimeConfig};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::{observability_rank, Bounds, Model, NetworkInput};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use random::{random_box, random_network, random_plant, reading_y_then_u, sample_in};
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

/// The truth lies between the dual values of the ends (outer values), up to the LP's
/// residuals.
fn truth_inside(h: &Hull, x: &[f64]) -> bool {
    let slack = |v: f64| 1e-8 * (1.0 + v.abs()) + 1e3 * h.violation();
    (0..x.len()).all(|i| h.lower[i].dual - slack(x[i]) <= x[i] && x[i] <= h.upper[i].dual + slack(x[i]))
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
    const K: usize = 150;
    let run = closed_loop(&mut runtime, &spec.model, &x0, K + 1, 7, false);
    let units: Vec<Vec<usize>> = (0..spec.model.p()).map(|c| vec![c]).collect();
    let started = std::time::Instant::now();
    let lim = limit(&spec.model, &run.samples, K as u64, &units, &LimitSettings::default()).unwrap();
    eprintln!("limit at {K} with {} hypotheses: {:.2} s", units.len() + 1, started.elapsed().as_secs_f64());
    let (lo, hi) = ends(&lim);
    let h = lim.nominal.as_ref().unwrap();
    assert!(h.solved(), "{h:?}");
    eprintln!("violation {:.2e}", h.violation());
    // the truth is one consistent history
    assert!(truth_inside(h, &run.truth[K]));
    let (xl, xu) = &run.x[K];
    assert!(contains(xl, xu, &lo, &hi, 1e-9), "monitor {xl:?} {xu:?} hull {lo:?} {hi:?}");
    let (tl, tu) = lim.tolerant().unwrap();
    let (ql, qu) = run.tolerant[K].as_ref().expect("acc.toml has [faults]");
    assert!(contains(ql, qu, &tl, &tu, 1e-9));
    // the hull at K = 300 is of the same size: the LP is far tighter than the
    // monitor where memory helps (a_e: the model alone)
    let widths = h.widths();
    assert!(widths[5] < 3e-5 && widths[2] > 0.4, "{widths:?}");
    let widths = h.widths();
    eprintln!("hull      {:?}", widths);
    eprintln!("monitor   {:?}", xl.iter().zip(xu).map(|(l, u)| u - l).collect::<Vec<_>>());
    eprintln!("tol hull  {:?}", tl.iter().zip(&tu).map(|(l, u)| u - l).collect::<Vec<_>>());
    eprintln!("tolerant  {:?}", ql.iter().zip(qu).map(|(l, u)| u - l).collect::<Vec<_>>());
    // a single hull is the same as the nominal part of the limit
    let single = hull(&spec.model, &run.samples, K as u64, &[], &LimitSettings::default()).unwrap().unwrap();
    assert_eq!(single.widths(), widths);
}

/// The hull through sample K (its measurement used) lies inside the hull before it and in the
/// measurement's box, holds the truth, and the set-membership estimator's record x\[K\] (which
/// has read sample K) contains it; without sample K it is the hull before it.
#[test]
fn hull_through_sample_k_is_inside_the_estimators_record() {
    let (mut spec, gain) = acc(None);
    spec.options.estimator = Estimator::Zonotope { generators: 24 };
    let mut runtime = Runtime::new(RuntimeConfig::from_system_file(&spec, &gain)).unwrap();
    let x0 = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    const K: usize = 120;
    let run = closed_loop(&mut runtime, &spec.model, &x0, K + 1, 13, true);
    let settings = LimitSettings::default();
    let before = hull(&spec.model, &run.samples, K as u64, &[], &settings).unwrap().unwrap();
    let through = hull_through(&spec.model, &run.samples, K as u64, &[], &settings).unwrap().unwrap();
    assert!(before.solved() && through.solved());
    assert!(truth_inside(&through, &run.truth[K]));
    let tol = 1e-9 + 10.0 * before.violation().max(through.violation());
    let y = &run.samples[K].y;
    let v = &spec.model.bounds.v;
    for i in 0..6 {
        let (lo, hi) = (through.lower[i].value, through.upper[i].value);
        assert!(lo >= before.lower[i].value - tol && hi <= before.upper[i].value + tol, "state {i}");
        // C = I: the strip of sample K bounds x_K directly
        assert!(lo >= y[i] - v.upper[i] - tol && hi <= y[i] - v.lower[i] + tol, "state {i}");
    }
    // a_l: its sensor narrows it far below what the model gives before the sample
    assert!(through.widths()[2] < 0.01 * before.widths()[2], "{:?} {:?}", through.widths(), before.widths());
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..6).map(|i| (through.lower[i].value, through.upper[i].value)).unzip();
    let (xl, xu) = &run.x[K];
    assert!(contains(xl, xu, &lo, &hi, 1e-9), "record {xl:?} {xu:?} hull through K {lo:?} {hi:?}");
    // without sample K the two are one LP
    let without = hull_through(&spec.model, &run.samples[..K], K as u64, &[], &settings).unwrap().unwrap();
    assert_eq!(without.widths(), before.widths());
}

#[test]
fn state_interval_networks_are_refused_and_a_hypothesis_can_be_refuted() {
    let spec = SystemFile::load(&examples().join("numerical.toml"), None).expect("numerical.toml loads");
    let samples = vec![Sample { index: 0, y: vec![0.0; spec.model.p()], u: None }];
    let e = hull(&spec.model, &samples, 1, &[], &LimitSettings::default()).unwrap_err();
    assert!(e.to_string().starts_with("network.source: the exact limit is a linear program only"), "{e}");
    // the ACC: a measurement far outside what x0 allows refutes the nominal hypothesis, not
    // the one that ignores that channel
    let (spec, _) = acc(None);
    let mut y = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    y[0] = 80.0;
    let samples = vec![Sample { index: 0, y, u: Some(vec![30.0, 1.4]) }];
    let lim = limit(&spec.model, &samples, 1, &[vec![0], vec![1]], &LimitSettings::default()).unwrap();
    assert!(lim.nominal.is_none());
    assert!(lim.ignoring[0].1.is_some() && lim.ignoring[1].1.is_none());
    let e = hull(&spec.model, &samples, 1, &[6], &LimitSettings::default()).unwrap_err();
    assert!(e.to_string().contains("channel 6 does not exist"), "{e}");
}

/// A random plant with a measured-input network (or none: a network of zero weights), a
/// verified interval-observer gain, disturbance boxes, and whether the disturbances sit at
/// the vertices, u is given per row, and some samples are missing.
struct Case {
    model: Model,
    gain: Gain,
    vertices: bool,
    known_u: bool,
    gaps: bool,
}

fn random_case(seed: u64) -> Option<Case> {
    let mut rng = Rng::new(seed);
    let random::Plant { n, p, m, q, a, c } = random_plant(&mut rng, 4, 2, (0.3, 1.05), 2);
    if observability_rank(&a, &c) < n {
        return None;
    }
    let outs = 1 + (rng.next_u64() % 2) as usize;
    let k = p + m;
    let linear = rng.next_u64().is_multiple_of(3);
    let network = if linear {
        Network::new(vec![Layer::new(vec![0.0; outs * k], vec![0.0; outs], k, Activation::Linear, "zero").ok()?])
            .ok()?
    } else {
        random_network(&mut rng, k, outs, 2, 0.6, None)
    };
    let clip = (!rng.next_u64().is_multiple_of(3)).then(|| (-rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0)));
    let source = if linear { NetworkInput::StateInterval } else { NetworkInput::Measurement };
    let coupling = reading_y_then_u(&mut rng, network, (n, p, m), 0.3, clip, source);
    let bounds = Bounds {
        x0: random_box(&mut rng, n, 1.0, 0.5, 0.0),
        u: random_box(&mut rng, m, 1.0, 0.3, 0.0),
        w: random_box(&mut rng, n, 0.02, 0.02, 1e-6),
        v: random_box(&mut rng, p, 0.02, 0.05, 1e-6),
        d: random_box(&mut rng, q, 0.5, 0.5, 0.0),
    };
    let e = DMatrix::from_fn(n, q, |_, _| rng.uniform(-0.3, 0.3));
    let model = Model::new(a, c, e, 0.1, coupling, bounds).ok()?;
    let gain = design(&model, &DesignMethod::default()).ok()?;
    let gaps = rng.next_u64().is_multiple_of(3) && (linear || model.network_output_bound().is_some());
    Some(Case {
        model,
        gain,
        vertices: rng.next_u64().is_multiple_of(2),
        known_u: rng.next_u64().is_multiple_of(2),
        gaps,
    })
}

const K: usize = 24;

/// Runs the interval observer and the set-membership estimator on a closed loop of the case and
/// checks, at K, that each one's prediction of x[K] (from samples 0..K−1) contains the hull's
/// primal values (where
/// the commands are points, so that the hull is the limit) and
/// the truth lies within its dual values, both up to 10⁻⁸ relative plus 10³ × the LP's largest
/// constraint violation; also the hull with one channel ignored contains the nominal hull.
/// Returns whether the containment was checked (the commands are points).
fn run_case(case: &Case, seed: u64) -> Result<bool, TestCaseError> {
    let Case { model, gain, vertices, known_u, gaps } = case;
    let mut obs = Observer::new(model, gain, ObserverOptions::default()).unwrap();
    // the set-membership estimator on the same samples, at a budget between 2 n and 6 n
    let generators = 2 * model.n() + (seed % (4 * model.n() as u64 + 1)) as usize;
    let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
    let mut est = SetMember::new(model, None, options).unwrap();
    let mut est_prediction = None;
    let mut rng = Rng::new(seed ^ 0x5EED);
    let b = &model.bounds;
    let mut x = sample_in(&mut rng, &b.x0, *vertices);
    let mut samples = Vec::new();
    let mut prediction = None;
    for k in 0..K {
        let v = sample_in(&mut rng, &b.v, *vertices);
        let u = sample_in(&mut rng, &b.u, *vertices);
        let w = sample_in(&mut rng, &b.w, *vertices);
        let d = sample_in(&mut rng, &b.d, *vertices);
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let (u_lo, u_hi) = if *known_u { (u.clone(), u.clone()) } else { (b.u.lower.clone(), b.u.upper.clone()) };
        let missing = *gaps && k % 7 == 3;
        let est_step =
            if missing { est.step_without_measurement(&u_lo, &u_hi, None) } else { est.step(&y, &u_lo, &u_hi) }
                .unwrap();
        est_prediction = Some((est_step.x_pred().lower().to_vec(), est_step.x_pred().upper().to_vec()));
        let step = if missing {
            obs.step_without_measurement(&u_lo, &u_hi)
        } else {
            samples.push(Sample { index: k as u64, y: y.clone(), u: known_u.then(|| u.clone()) });
            obs.step(&y, &u_lo, &u_hi)
        }
        .unwrap();
        prediction = Some((step.x_pred().lower().to_vec(), step.x_pred().upper().to_vec()));
        x = x_next;
    }
    let (pl, pu) = prediction.unwrap();
    let settings = LimitSettings::default();
    let units: Vec<Vec<usize>> = (0..model.p().min(2)).map(|c| vec![c]).collect();
    let lim = limit(model, &samples, K as u64, &units, &settings).unwrap();
    let h = lim.nominal.as_ref().expect("the data of the model are consistent");
    prop_assert!(h.solved(), "{h:?}");
    prop_assert!(truth_inside(h, &x), "truth {x:?} outside {h:?}");
    let (lo, hi) = ends(&lim);
    let tol = 1e-8 + 1e3 * h.violation();
    // The hull is the limit only when every command is a point (u known at every sample, no
    // missing sample); otherwise the LP takes each command in its own enclosure, an outer
    // bound of the limit that the observer (which bounds B·f jointly) may be narrower than.
    let commands_are_points = (*known_u || model.m() == 0) && !*gaps;
    prop_assert!(
        !commands_are_points || contains(&pl, &pu, &lo, &hi, tol),
        "observer [{pl:?}, {pu:?}] does not contain the hull [{lo:?}, {hi:?}]"
    );
    // the set-membership estimator too: it never returns less than the exact hull
    let (zl, zu) = est_prediction.unwrap();
    prop_assert!(
        !commands_are_points || contains(&zl, &zu, &lo, &hi, tol),
        "set-membership estimator [{zl:?}, {zu:?}] does not contain the hull [{lo:?}, {hi:?}]"
    );
    for (_, other) in &lim.ignoring {
        let other = other.as_ref().expect("fewer constraints stay feasible");
        let (ol, ou): (Vec<f64>, Vec<f64>) =
            (other.lower.iter().map(|b| b.value).collect(), other.upper.iter().map(|b| b.value).collect());
        prop_assert!(contains(&ol, &ou, &lo, &hi, tol + 1e3 * other.violation()));
    }
    Ok(commands_are_points)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The interval observer contains the exact hull on random plants with measured-input
    /// networks or none, disturbances inside their boxes or at their vertices, u given or
    /// not, samples missing or not.
    #[test]
    fn observer_contains_the_exact_hull(seed in any::<u64>()) {
        if let Some(case) = random_case(seed) {
            run_case(&case, seed)?;
        }
    }
}

#[test]
fn property_runs_cover_enough_cases() {
    let (mut checked, mut contained) = (0, 0);
    for seed in 0..48u64 {
        if let Some(case) = random_case(seed.wrapping_mul(0x9E37_79B9)) {
            checked += 1;
            contained += run_case(&case, seed).unwrap() as usize;
        }
    }
    println!("{checked} random plants checked against the exact hull, {contained} with point commands");
    assert!(checked >= 24 && contained >= 12, "only {checked} cases, {contained} with point commands");
}
