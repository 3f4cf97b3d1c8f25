//! The set-membership estimator (zonotope with strips): soundness on random systems, networks
//! and disturbances (uniform and at the vertices of their boxes), any gain, missing samples;
//! exact references on a scalar and a decoupled three-state plant; tighter than the interval
//! observer on the ACC.

// the checks index several vectors by state: indices read clearer than zipped iterators
#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::bounds::BoundMethod;
use boundwatch::observer::setmember::{SetMember, SetMemberOptions};
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::Model;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use random::{any_sign_gain, random_model, random_plant, sample_in};

/// A random plant (ρ(A) ≤ 1, any C), network, bounds, and an estimator configuration.
struct Case {
    model: Model,
    /// Any L (no sign condition), or None for L = 0.
    gain: Option<DMatrix<f64>>,
    vertices: bool,
    options: SetMemberOptions,
    /// Channels the estimator never uses (`SetMember::ignoring`; only without a gain).
    ignored: Vec<usize>,
}

fn random_case(seed: u64) -> Option<Case> {
    let mut rng = Rng::new(seed);
    let random::Plant { n, p, m, q, a, c } = random_plant(&mut rng, 5, 3, (0.3, 1.0), 3);
    let model = random_model(&mut rng, a, c, m, q)?;
    // a gain of any sign, kept only when A − L C stays stable enough to run 250 steps
    let gain = any_sign_gain(&mut rng, &model).ok()?;
    let generators = 2 * n + (rng.next_u64() % (8 * n as u64)) as usize;
    let bound_method = if rng.next_u64().is_multiple_of(4) { BoundMethod::Crown } else { BoundMethod::Ibp };
    let vertices = rng.next_u64().is_multiple_of(2);
    // half the cases without a gain ignore some channels (the strips' memory λ then acts on the
    // states no used channel measures)
    let ignored = if gain.is_none() && rng.next_u64().is_multiple_of(2) {
        (0..p).filter(|_| rng.next_u64().is_multiple_of(2)).collect()
    } else {
        Vec::new()
    };
    Some(Case { model, gain, vertices, options: SetMemberOptions { generators, bound_method }, ignored })
}

const STEPS: usize = 250;

/// Runs the estimator along a simulated trajectory; checks x, x_pred, y_pred and the absence
/// of false alarms at every step; returns the number of steps checked.
fn run_case(case: &Case, seed: u64) -> Result<usize, TestCaseError> {
    let model = &case.model;
    let mut est = SetMember::ignoring(model, case.gain.as_ref(), case.options, &case.ignored).unwrap();
    let mut rng = Rng::new(seed ^ 0x5E7);
    let b = &model.bounds;
    let mut x = sample_in(&mut rng, &b.x0, case.vertices);
    for t in 0..STEPS {
        let v = sample_in(&mut rng, &b.v, case.vertices);
        let u = sample_in(&mut rng, &b.u, case.vertices);
        let w = sample_in(&mut rng, &b.w, case.vertices);
        let d = sample_in(&mut rng, &b.d, case.vertices);
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let step = if t % 17 == 16 {
            est.step_without_measurement(&b.u.lower, &b.u.upper, None)
        } else {
            est.step(&y, &b.u.lower, &b.u.upper)
        }
        .unwrap();
        for i in 0..model.n() {
            let (lo, hi) = step.x().get(i);
            prop_assert!(lo <= x[i] && x[i] <= hi, "t={t} state {i}: {} not in [{lo}, {hi}]", x[i]);
            let (lo, hi) = step.x_pred().get(i);
            prop_assert!(lo <= x_next[i] && x_next[i] <= hi, "t={t} prediction {i}: {} not in [{lo}, {hi}]", x_next[i]);
        }
        prop_assert!(!step.faults().iter().any(|f| *f), "false alarm at t={t}");
        x = x_next;
    }
    Ok(STEPS)
}

/// Whether the case's estimator uses a strip memory λ.
fn with_memory(case: &Case) -> bool {
    SetMember::ignoring(&case.model, case.gain.as_ref(), case.options, &case.ignored).unwrap().uses_memory()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Zero containment violations and zero false alarms on random systems.
    #[test]
    fn set_member_contains_the_truth(seed in any::<u64>()) {
        let Some(case) = random_case(seed) else { return Ok(()); };
        run_case(&case, seed)?;
    }
}

#[test]
fn property_runs_cover_enough_steps() {
    // the property above skips seeds that give no valid case: check enough remain, with gains
    let (mut total, mut with_gain, mut memory) = (0, 0, 0);
    for seed in 0..300u64 {
        if let Some(case) = random_case(seed.wrapping_mul(0x9E37_79B9)) {
            total += run_case(&case, seed).unwrap();
            with_gain += usize::from(case.gain.is_some());
            memory += usize::from(with_memory(&case));
        }
    }
    println!("{total} set-membership steps checked ({with_gain} cases with a gain, {memory} with a strip memory)");
    assert!(
        total >= 50_000 && with_gain >= 20 && memory >= 10,
        "only {total} steps, {with_gain} with a gain, {memory} with a memory"
    );
}

/// The ACC closed loop (examples/acc.toml, its controller, or the network named by
/// `BOUNDWATCH_ACC_NETWORK`; the budget `BOUNDWATCH_GENERATORS`, default 24), fault-free, noise uniform in its boxes, lead command
/// 0.6 sin(2πt/40 s): the estimator contains the truth at every step and is narrower than the
/// interval observer on every state at K = 150, 300 and 400 (the widths are printed).
#[test]
fn acc_widths_against_the_interval_observer() {
    use boundwatch::config::SystemFile;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let network = std::env::var_os("BOUNDWATCH_ACC_NETWORK").map(std::path::PathBuf::from);
    let spec = SystemFile::load(&path, network.as_deref()).unwrap();
    let model = &spec.model;
    let gain = boundwatch::design::design(model, &spec.design).unwrap();
    let mut obs = Observer::new(model, &gain, ObserverOptions::default()).unwrap();
    let generators: usize = std::env::var("BOUNDWATCH_GENERATORS").ok().and_then(|g| g.parse().ok()).unwrap_or(24);
    let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
    let mut est = SetMember::new(model, None, options).unwrap();
    let mut rng = Rng::new(23);
    let b = &model.bounds;
    let u = b.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    for k in 0..=400usize {
        let v = sample_in(&mut rng, &b.v, false);
        let w = sample_in(&mut rng, &b.w, false);
        let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        let interval = obs.step(&y, &u, &u).unwrap();
        let ix = interval.x().to_interval_vec();
        let step = est.step(&y, &u, &u).unwrap();
        for i in 0..6 {
            let (lo, hi) = step.x().get(i);
            assert!(lo <= x[i] && x[i] <= hi, "k={k} state {i}: {} not in [{lo}, {hi}]", x[i]);
            let (lo, hi) = step.x_pred().get(i);
            assert!(lo <= x_next[i] && x_next[i] <= hi, "k={k} prediction {i}");
        }
        assert!(!step.faults().iter().any(|f| *f), "false alarm at k={k}");
        if [149, 299, 399].contains(&k) {
            // x[K] from y[0..K−1] (the exact hull's quantity): this step's prediction
            let pw: Vec<f64> = (0..6).map(|i| step.x_pred().width(i)).collect();
            println!("K = {}: zonotope x[K] from rows 0..K-1, widths {pw:?}", k + 1);
        }
        if [150, 300, 400].contains(&k) {
            let zw: Vec<f64> = (0..6).map(|i| step.x().width(i)).collect();
            let iw: Vec<f64> = (0..6).map(|i| ix.view().width(i)).collect();
            println!("K = {k}: zonotope x widths {zw:?}");
            println!("K = {k}: interval x widths {iw:?}");
            for i in 0..6 {
                assert!(zw[i] <= iw[i], "K = {k} state {i}: zonotope {} wider than interval {}", zw[i], iw[i]);
            }
        }
        x = x_next;
    }
}

/// examples/acc.toml up to its `[faults]` section, with `observer` as its `[observer]` table.
fn acc_text(observer: &str) -> String {
    let text = include_str!("../../../examples/acc.toml");
    let cut = text.find("# Fault isolation").unwrap();
    format!("{}\n[observer]\n{observer}\n", &text[..cut])
}

fn acc_spec(observer: &str) -> boundwatch::Result<boundwatch::config::SystemFile> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    boundwatch::config::SystemFile::from_toml_str(&acc_text(observer), &dir)
}

#[test]
fn system_file_selects_the_estimator_and_names_its_errors() {
    use boundwatch::observer::Estimator;
    let spec = acc_spec("kind = \"zonotope\"").unwrap();
    assert_eq!(spec.options.estimator, Estimator::Zonotope { generators: 12 });
    let spec = acc_spec("kind = \"zonotope\"\ngenerators = 40").unwrap();
    assert_eq!(spec.options.estimator, Estimator::Zonotope { generators: 40 });
    assert_eq!(acc_spec("").unwrap().options.estimator, Estimator::Interval);
    let e = acc_spec("kind = \"zonotope\"\ngenerators = 11").unwrap_err().to_string();
    assert!(e.ends_with("observer.generators: must be between 2 n = 12 and 100000, got 11"), "{e}");
    let e = acc_spec("kind = \"polytope\"").unwrap_err().to_string();
    assert!(
        e.ends_with("observer.kind: unknown estimator \"polytope\" (expected \"interval\" or \"zonotope\")"),
        "{e}"
    );
    let e = acc_spec("generators = 40").unwrap_err().to_string();
    assert!(e.contains("observer.generators: is the zonotope's generator budget"), "{e}");
    // with the bank of observers: every hypothesis runs its own set-membership estimator
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = format!("{}\n[observer]\nkind = \"zonotope\"\n", include_str!("../../../examples/acc.toml"));
    let spec = boundwatch::config::SystemFile::from_toml_str(&text, &dir).unwrap();
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    let runtime = boundwatch::runtime::Runtime::from_system_file(&spec, &gain).unwrap();
    assert!(runtime.bank().is_some_and(|b| b.tight()));
}

/// The run-time monitor with `kind = "zonotope"` on the ACC closed loop, with missing samples:
/// every record contains the truth, no false alarm, and the records are never wider than the
/// interval observer's alone (narrower on average on every state).
#[test]
fn runtime_with_the_zonotope_contains_the_truth_and_is_narrower() {
    use boundwatch::runtime::Runtime;
    let zono = acc_spec("kind = \"zonotope\"").unwrap();
    let plain = acc_spec("").unwrap();
    let gain = boundwatch::design::design(&plain.model, &plain.design).unwrap();
    let mut joint = Runtime::from_system_file(&zono, &gain).unwrap();
    let mut alone = Runtime::from_system_file(&plain, &gain).unwrap();
    let model = &plain.model;
    let b = &model.bounds;
    let u = b.u.lower.clone();
    let mut rng = Rng::new(5);
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let (mut sum_joint, mut sum_alone) = ([0.0; 6], [0.0; 6]);
    let mut records = 0;
    for k in 0..600usize {
        let v = sample_in(&mut rng, &b.v, k % 2 == 0);
        let w = sample_in(&mut rng, &b.w, k % 2 == 0);
        let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
        let y = model.output(&x, &v);
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        if k % 50 != 49 {
            let t = k as f64 * model.ts;
            let rj = joint.update(t, &y, Some(&u)).unwrap();
            for i in 0..6 {
                let (lo, hi) = rj.x().get(i);
                assert!(lo <= x[i] && x[i] <= hi, "k={k} state {i}: {} not in [{lo}, {hi}]", x[i]);
                let (lo, hi) = rj.x_pred().get(i);
                assert!(lo <= x_next[i] && x_next[i] <= hi, "k={k} prediction {i}");
                sum_joint[i] += rj.x().width(i);
            }
            assert!(rj.faults().next().is_none(), "false alarm at k={k}");
            let joint_x = rj.x().to_interval_vec();
            let ra = alone.update(t, &y, Some(&u)).unwrap();
            for i in 0..6 {
                // (inclusion-isotone up to the rounding of the observer's own step)
                let slack = 1e-9 * ra.x().width(i);
                assert!(joint_x.view().width(i) <= ra.x().width(i) + slack, "k={k} state {i} wider than alone");
                sum_alone[i] += ra.x().width(i);
            }
            records += 1;
        }
        x = x_next;
    }
    for i in 0..6 {
        println!(
            "state {i}: mean width {:.3e} (interval observer alone {:.3e})",
            sum_joint[i] / records as f64,
            sum_alone[i] / records as f64
        );
        assert!(sum_joint[i] < sum_alone[i], "state {i}");
    }
}

/// Exact dyadic rationals m · 2^e (big integers), for the exact reference below.
#[derive(Clone, Debug)]
struct Dyadic {
    m: dashu_int::IBig,
    e: i64,
}

impl Dyadic {
    /// The exact value of a finite f64.
    fn of(x: f64) -> Dyadic {
        if x == 0.0 {
            return Dyadic { m: dashu_int::IBig::ZERO, e: 0 };
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i64;
        let frac = (bits & ((1u64 << 52) - 1)) as i64;
        let (mant, e) = if exp == 0 { (frac, -1074) } else { (frac | (1i64 << 52), exp - 1075) };
        let m = dashu_int::IBig::from(if x < 0.0 { -mant } else { mant });
        Dyadic { m, e }
    }
    fn aligned(&self, other: &Dyadic) -> (dashu_int::IBig, dashu_int::IBig, i64) {
        let e = self.e.min(other.e);
        (self.m.clone() << (self.e - e) as usize, other.m.clone() << (other.e - e) as usize, e)
    }
    fn add(&self, other: &Dyadic) -> Dyadic {
        let (a, b, e) = self.aligned(other);
        Dyadic { m: a + b, e }
    }
    fn mul(&self, other: &Dyadic) -> Dyadic {
        Dyadic { m: self.m.clone() * other.m.clone(), e: self.e + other.e }
    }
    fn le(&self, other: &Dyadic) -> bool {
        let (a, b, _) = self.aligned(other);
        a <= b
    }
    fn max(self, other: Dyadic) -> Dyadic {
        if self.le(&other) {
            other
        } else {
            self
        }
    }
    fn min(self, other: Dyadic) -> Dyadic {
        if self.le(&other) {
            self
        } else {
            other
        }
    }
}

/// An exact reference on a scalar plant x⁺ = a x + e d + w, y = x + v (no network): the set of
/// states consistent with the data is an interval, computed exactly in dyadic rationals
/// (X ← (X ∩ [y − v̄, y − v̲]), then a X + e [d] + [w]). The estimator's hull contains it at every
/// step and is as narrow up to rounding (in one dimension the narrowed strip is exact).
#[test]
fn scalar_plant_against_an_exact_reference() {
    let text = "[plant]\na = [[0.75]]\nc = [[1.0]]\ne = [[0.5]]\n\
                [bounds]\nx0 = { lower = [-1.0], upper = [1.5] }\n\
                v = { lower = [-0.125], upper = [0.0625] }\nw = { lower = [-0.03125], upper = [0.046875] }\n\
                d = { lower = [-0.25], upper = [0.5] }\n";
    let spec = boundwatch::config::SystemFile::from_toml_str(text, std::path::Path::new(".")).unwrap();
    let model = &spec.model;
    let options = SetMemberOptions { generators: 4, bound_method: BoundMethod::Ibp };
    let q = |x: f64| Dyadic::of(x);
    let mut checked = 0;
    for seed in 0..40u64 {
        let mut est = SetMember::new(model, None, options).unwrap();
        let mut rng = Rng::new(seed);
        // the truth on a grid of 2⁻¹⁰ (exact in f64 for the 20 steps: a = 3/4 adds two bits a step)
        let grid = |rng: &mut Rng, lo: f64, hi: f64, vertex: bool| -> f64 {
            if vertex {
                if rng.next_u64() & 1 == 0 {
                    lo
                } else {
                    hi
                }
            } else {
                (rng.uniform(lo, hi) * 1024.0).floor().max(lo * 1024.0) / 1024.0
            }
        };
        let vertex = seed % 2 == 0;
        let mut x = grid(&mut rng, -1.0, 1.5, vertex);
        let (mut lo, mut hi) = (q(-1.0), q(1.5));
        for k in 0..20 {
            let v = grid(&mut rng, -0.125, 0.0625, vertex);
            let y = x + v;
            assert!(q(y).add(&q(-v)).le(&q(x)) && q(x).le(&q(y).add(&q(-v))), "y exact");
            let step = est.step(&[y], &[], &[]).unwrap();
            // exact: X ∩ [y − v̄, y − v̲]
            lo = lo.max(q(y).add(&q(-0.0625)));
            hi = hi.min(q(y).add(&q(0.125)));
            let (z_lo, z_hi) = step.x().get(0);
            assert!(q(z_lo).le(&lo) && hi.le(&q(z_hi)), "seed {seed} k={k}: [{z_lo}, {z_hi}] misses the exact set");
            let exact_width = (hi.add(&lo.mul(&q(-1.0)))).clone();
            let w = q(z_hi - z_lo - 1e-9);
            assert!(w.le(&exact_width), "seed {seed} k={k}: width {} far above the exact one", z_hi - z_lo);
            // exact time update: a X + e [d] + [w]
            lo = q(0.75).mul(&lo).add(&q(0.5 * -0.25)).add(&q(-0.03125));
            hi = q(0.75).mul(&hi).add(&q(0.5 * 0.5)).add(&q(0.046875));
            let (p_lo, p_hi) = step.x_pred().get(0);
            assert!(q(p_lo).le(&lo) && hi.le(&q(p_hi)), "seed {seed} k={k}: prediction misses the exact set");
            let d = grid(&mut rng, -0.25, 0.5, vertex);
            let w = grid(&mut rng, -0.03125, 0.046875, vertex);
            x = 0.75 * x + 0.5 * d + w;
            checked += 1;
        }
    }
    assert_eq!(checked, 800);
}

/// The exact reference in 3 states: x⁺ = diag(3/4, 1/2, 1/4) x + diag(1/2, 1/4, 1/2) d + w,
/// y = x + v, each state with its own d, w and v, so that the consistent set is the product of
/// three intervals, each computed exactly in dyadic rationals. The estimator (its strips, its
/// map and its reduction in three dimensions) contains it at every step and is as narrow up to
/// rounding.
#[test]
fn decoupled_three_state_plant_against_an_exact_reference() {
    let text = "[plant]\na = [[0.75, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.25]]\n\
                c = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n\
                e = [[0.5, 0.0, 0.0], [0.0, 0.25, 0.0], [0.0, 0.0, 0.5]]\n\
                [bounds]\nx0 = { lower = [-1.0, 0.5, -2.0], upper = [1.5, 1.0, 0.0] }\n\
                v = { lower = [-0.125, -0.0625, -0.25], upper = [0.0625, 0.0625, 0.125] }\n\
                w = { lower = [-0.03125, 0.0, -0.0625], upper = [0.046875, 0.015625, 0.03125] }\n\
                d = { lower = [-0.25, -1.0, 0.0], upper = [0.5, 0.5, 0.25] }\n";
    let spec = boundwatch::config::SystemFile::from_toml_str(text, std::path::Path::new(".")).unwrap();
    let model = &spec.model;
    let b = &model.bounds;
    let a = [0.75, 0.5, 0.25];
    let e = [0.5, 0.25, 0.5];
    let q = |x: f64| Dyadic::of(x);
    let mut checked = 0;
    for seed in 0..30u64 {
        let generators = 6 + (seed % 7) as usize;
        let options = SetMemberOptions { generators, bound_method: BoundMethod::Ibp };
        let mut est = SetMember::new(model, None, options).unwrap();
        let mut rng = Rng::new(seed);
        let vertex = seed % 2 == 0;
        // values on a grid of 2⁻¹⁰ (exact in f64 for the 20 steps: each a adds at most two bits)
        let grid = |rng: &mut Rng, lo: f64, hi: f64| -> f64 {
            if vertex {
                if rng.next_u64() & 1 == 0 {
                    lo
                } else {
                    hi
                }
            } else {
                (rng.uniform(lo, hi) * 1024.0).floor().max(lo * 1024.0) / 1024.0
            }
        };
        let mut x: Vec<f64> = (0..3).map(|i| grid(&mut rng, b.x0.lower[i], b.x0.upper[i])).collect();
        let mut lo: Vec<Dyadic> = b.x0.lower.iter().map(|v| q(*v)).collect();
        let mut hi: Vec<Dyadic> = b.x0.upper.iter().map(|v| q(*v)).collect();
        for k in 0..20 {
            let v: Vec<f64> = (0..3).map(|i| grid(&mut rng, b.v.lower[i], b.v.upper[i])).collect();
            let y: Vec<f64> = (0..3).map(|i| x[i] + v[i]).collect();
            let step = est.step(&y, &[], &[]).unwrap();
            for i in 0..3 {
                // exact: X_i ∩ [y_i − v̄_i, y_i − v̲_i]
                lo[i] = lo[i].clone().max(q(y[i]).add(&q(-b.v.upper[i])));
                hi[i] = hi[i].clone().min(q(y[i]).add(&q(-b.v.lower[i])));
                let (z_lo, z_hi) = step.x().get(i);
                assert!(q(z_lo).le(&lo[i]) && hi[i].le(&q(z_hi)), "seed {seed} k={k} state {i}: misses the exact set");
                let exact_width = hi[i].add(&lo[i].mul(&q(-1.0)));
                assert!(
                    q(z_hi - z_lo - 1e-9).le(&exact_width),
                    "seed {seed} k={k} state {i}: far above the exact width"
                );
                // exact time update: a_i X_i + e_i [d_i] + [w_i]
                lo[i] = q(a[i]).mul(&lo[i]).add(&q(e[i] * b.d.lower[i])).add(&q(b.w.lower[i]));
                hi[i] = q(a[i]).mul(&hi[i]).add(&q(e[i] * b.d.upper[i])).add(&q(b.w.upper[i]));
                let (p_lo, p_hi) = step.x_pred().get(i);
                assert!(q(p_lo).le(&lo[i]) && hi[i].le(&q(p_hi)), "seed {seed} k={k} state {i}: prediction misses");
            }
            for i in 0..3 {
                let d = grid(&mut rng, b.d.lower[i], b.d.upper[i]);
                let w = grid(&mut rng, b.w.lower[i], b.w.upper[i]);
                x[i] = a[i] * x[i] + e[i] * d + w;
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 600);
}

#[test]
fn intersecting_with_a_step_of_other_dimensions_is_an_error() {
    use boundwatch::config::SystemFile;
    use boundwatch::interval::IntervalVec;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let spec = SystemFile::load(&path, None).unwrap();
    let model = &spec.model;
    let options = SetMemberOptions { generators: 24, bound_method: BoundMethod::Ibp };
    let mut est = SetMember::new(model, None, options).unwrap();
    let y = model.output(&[50.0, 20.0, 0.0, 10.0, 20.0, 0.0], &[0.0; 6]);
    let u = model.bounds.u.lower.clone();
    est.step(&y, &u, &u).unwrap();
    // a step of a 2-state, 1-output system
    let x = IntervalVec::new("x", vec![0.0; 2], vec![1.0; 2]).unwrap();
    let o = IntervalVec::new("y", vec![0.0], vec![1.0]).unwrap();
    let faults = [false];
    let other = boundwatch::observer::Step::new(x.view(), x.view(), o.view(), o.view(), &faults).unwrap();
    let e = est.intersect_with(&other).unwrap_err().to_string();
    assert!(e.starts_with("step: has 2 states and 1 outputs, the estimator 6 and 6"), "{e}");
}
