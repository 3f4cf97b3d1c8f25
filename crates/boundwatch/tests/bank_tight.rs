//! The bank on set-membership members (`[observer] kind = "zonotope"` with `[faults]`) on the
//! ACC closed loop: stable `faults` and `suspects` after a fault ends (no flicker from the
//! restart probes, for either kind of member), the records' `hypotheses`, and, with the paper's
//! controller (`../shared`, `#[ignore]`d without it), the isolation and width targets: a 0.3 m
//! jump on p_l, a 0.002 m/sample drift of p_e, and x_tolerant against the exact hull over the
//! one-channel hypotheses (`limit.rs`).

// the checks index several vectors by state and channel
#![allow(clippy::needless_range_loop)]

#[path = "support/random.rs"]
mod random;

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::limit::{limit, LimitSettings, Sample};
use boundwatch::observer::bank::Bank;
use boundwatch::observer::Estimator;
use boundwatch::runtime::Runtime;
use boundwatch::scenario::{next_state, Rng};
use boundwatch::system::Model;
use random::sample_in;
use std::path::{Path, PathBuf};

const NAMES: [&str; 6] = ["p_l", "v_l", "a_l", "p_e", "v_e", "a_e"];

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// The paper's controller: `BOUNDWATCH_ACC_NETWORK`, or shared/models/acc_tanh20_xiang.onnx
/// beside the checkout.
fn paper_controller() -> PathBuf {
    let p = std::env::var_os("BOUNDWATCH_ACC_NETWORK")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.onnx"));
    assert!(p.exists(), "the paper's controller is not at {}", p.display());
    p
}

/// examples/acc.toml (with `network` instead of its controller), the members as `tight` says.
fn acc(network: Option<&Path>, tight: bool) -> (SystemFile, Gain) {
    let mut spec = SystemFile::load(&examples().join("acc.toml"), network).expect("acc.toml loads");
    if tight {
        // (the budget: BOUNDWATCH_GENERATORS, default 24 = 4 n)
        let generators = std::env::var("BOUNDWATCH_GENERATORS").ok().and_then(|g| g.parse().ok()).unwrap_or(24);
        spec.options.estimator = Estimator::Zonotope { generators };
    }
    let gain = design(&spec.model, &spec.design).expect("ACC design");
    (spec, gain)
}

fn bank_of(spec: &SystemFile, gain: &Gain) -> Bank {
    let faults = spec.faults.as_ref().expect("acc.toml has [faults]");
    Bank::design(&spec.model, gain, &spec.design, spec.options, faults).expect("the ACC bank")
}

/// A closed-loop ACC stream: the truth x\[k\], the measurement y\[k\] with `offset(k)` added (the
/// controller reads it, faults included), noise uniform in its boxes, lead command
/// 0.6 sin(2πt/40 s).
struct Stream {
    truth: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    faulty: Vec<[bool; 6]>,
}

fn acc_stream(model: &Model, steps: usize, seed: u64, offset: impl Fn(usize) -> [f64; 6]) -> Stream {
    let mut rng = Rng::new(seed);
    let b = &model.bounds;
    let u = b.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut s = Stream { truth: Vec::new(), y: Vec::new(), faulty: Vec::new() };
    for k in 0..steps {
        let v = sample_in(&mut rng, &b.v, false);
        let w = sample_in(&mut rng, &b.w, false);
        let d = [0.6 * (k as f64 * model.ts / 40.0 * std::f64::consts::TAU).sin()];
        let mut y = model.output(&x, &v);
        let f = offset(k);
        for c in 0..6 {
            y[c] += f[c];
        }
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        s.truth.push(x);
        s.y.push(y);
        s.faulty.push(std::array::from_fn(|c| f[c] != 0.0));
        x = x_next;
    }
    s
}

/// What the bank said at every sample of a stream.
#[derive(Default)]
struct Outcome {
    faults: Vec<[bool; 6]>,
    suspects: Vec<[bool; 6]>,
    /// Samples at which the truth was outside x_tolerant, or outside the interval of a
    /// hypothesis ignoring every channel faulty so far (both sound: must be 0).
    violations: usize,
    /// Samples at which a hypothesis that was not refuted but trusts a channel faulty at some
    /// sample so far did not contain the truth (not claimed sound: counted only).
    unclaimed_misses: usize,
    /// Samples at which a channel never faulty so far was in `faults`.
    healthy_named: usize,
}

fn run_bank(bank: &mut Bank, model: &Model, stream: &Stream) -> Outcome {
    let u = model.bounds.u.lower.clone();
    let ignored: Vec<Vec<usize>> = bank.hypotheses().iter().map(|h| h.channels.clone()).collect();
    let mut ever = [false; 6];
    let mut out = Outcome::default();
    for (k, y) in stream.y.iter().enumerate() {
        let x = &stream.truth[k];
        (0..6).for_each(|c| ever[c] |= stream.faulty[k][c]);
        let s = bank.step(y, &u, &u).expect("a valid sample");
        let inside = |lo: &[f64], hi: &[f64]| (0..6).all(|i| lo[i] <= x[i] && x[i] <= hi[i]);
        let mut violated = !inside(s.tolerant.x().lower(), s.tolerant.x().upper());
        for (h, channels) in ignored.iter().enumerate() {
            let own = inside(&s.hypothesis_lower[h * 6..(h + 1) * 6], &s.hypothesis_upper[h * 6..(h + 1) * 6]);
            if (0..6).all(|c| !ever[c] || channels.contains(&c)) {
                violated |= !own || s.refuted[h];
            } else if !s.refuted[h] && !own {
                out.unclaimed_misses += 1;
                if std::env::var_os("BANK_DEBUG").is_some() && (k % 50 == 0 || out.unclaimed_misses < 5) {
                    let lo = &s.hypothesis_lower[h * 6..(h + 1) * 6];
                    let hi = &s.hypothesis_upper[h * 6..(h + 1) * 6];
                    println!("k={k} h={h} standing={} x={x:?} lo={lo:?} hi={hi:?}", s.standing[h]);
                }
            }
        }
        out.violations += usize::from(violated);
        out.healthy_named += usize::from((0..6).any(|c| s.faults[c] && !ever[c]));
        out.faults.push(std::array::from_fn(|c| s.faults[c]));
        out.suspects.push(std::array::from_fn(|c| s.suspects[c]));
    }
    out
}

/// Samples k at which a flag set went back to what it was at k − 2 after changing at k − 1
/// (A, B, A: a flicker).
fn flickers(sets: &[[bool; 6]]) -> Vec<usize> {
    (2..sets.len()).filter(|&k| sets[k] == sets[k - 2] && sets[k] != sets[k - 1]).collect()
}

fn changes(sets: &[[bool; 6]]) -> usize {
    sets.windows(2).filter(|w| w[0] != w[1]).count()
}

fn names(set: &[bool; 6]) -> Vec<&'static str> {
    (0..6).filter(|&c| set[c]).map(|c| NAMES[c]).collect()
}

/// The demo's Case 2 pulses (5 s each, on p_l, v_l or a_l) and a pulse on the ego's speed,
/// then 20 s fault-free: after the restart probes `faults` and `suspects` change only a few
/// times, never back and forth, and end empty; the tolerant interval holds the truth and no
/// healthy channel is named. For both kinds of member.
#[test]
fn faults_and_suspects_do_not_flicker_after_readmission() {
    for tight in [false, true] {
        let (spec, gain) = acc(None, tight);
        let model = &spec.model;
        for (channel, size) in [(0, 0.5), (1, 0.2), (2, -3.0), (4, 0.05)] {
            let (onset, end) = (200, 300);
            let stream = acc_stream(model, 700, 11 + channel as u64, |k| {
                std::array::from_fn(|c| if c == channel && (onset..end).contains(&k) { size } else { 0.0 })
            });
            let mut bank = bank_of(&spec, &gain);
            let out = run_bank(&mut bank, model, &stream);
            let what = format!("{} members, {size} on {}", if tight { "tight" } else { "interval" }, NAMES[channel]);
            println!(
                "{what}: faults change {} times, suspects {}; isolated at {:?}; last faults {:?}",
                changes(&out.faults),
                changes(&out.suspects),
                out.faults.iter().position(|f| f[channel]),
                out.faults.iter().rposition(|f| f.iter().any(|x| *x)),
            );
            assert_eq!(out.violations, 0, "{what}: containment");
            assert_eq!(out.healthy_named, 0, "{what}: a healthy channel named");
            let f = flickers(&out.faults);
            assert!(f.is_empty(), "{what}: faults flicker at {f:?}");
            let f = flickers(&out.suspects);
            assert!(
                f.is_empty(),
                "{what}: suspects flicker at {f:?}: {:?}",
                f.iter().take(4).map(|&k| names(&out.suspects[k - 1])).collect::<Vec<_>>()
            );
            assert!(changes(&out.faults) <= 4 && changes(&out.suspects) <= 8, "{what}: unstable");
            assert!(out.faults[699].iter().chain(&out.suspects[699]).all(|f| !f), "{what}: not re-admitted");
        }
    }
}

/// The monitor with `kind = "zonotope"` and `[faults]` runs the bank on set-membership members:
/// every record carries `hypotheses` (nominal first, the channel each ignores, its interval,
/// refuted since when), in the runtime's records and in its JSON lines alike, and is never
/// wider than the interval members' records on x_tolerant.
#[test]
fn records_carry_every_hypothesis() {
    use boundwatch::runtime::jsonl::JsonLines;
    let (spec, gain) = acc(None, true);
    let (plain, _) = acc(None, false);
    let mut tight = Runtime::from_system_file(&spec, &gain).unwrap();
    assert!(tight.bank().unwrap().tight());
    let mut interval = Runtime::from_system_file(&plain, &gain).unwrap();
    let model = &spec.model;
    let stream = acc_stream(model, 400, 3, |k| std::array::from_fn(|c| if c == 1 && k >= 200 { 0.3 } else { 0.0 }));
    let mut writer = JsonLines::new(&tight);
    let u = model.bounds.u.lower.clone();
    let (mut sum_tight, mut sum_interval) = (0.0, 0.0);
    for (k, y) in stream.y.iter().enumerate() {
        let t = k as f64 * model.ts;
        let ri = interval.update(t, y, Some(&u)).unwrap();
        let wi: f64 = (0..6).map(|i| ri.x_tolerant().unwrap().width(i)).sum();
        let r = tight.update(t, y, Some(&u)).unwrap();
        sum_interval += wi;
        sum_tight += (0..6).map(|i| r.x_tolerant().unwrap().width(i)).sum::<f64>();
        let hyps: Vec<_> = r.hypotheses().collect();
        assert_eq!(hyps.len(), 7);
        assert!(hyps[0].ignores.is_empty());
        for (h, name) in hyps[1..].iter().zip(NAMES) {
            assert_eq!(h.ignores, [name.to_string()]);
        }
        if k < 200 {
            assert!(hyps.iter().all(|h| !h.refuted && h.refuted_since.is_none()), "k={k}: refuted before the fault");
        }
        if k == 205 {
            // the jump of v_l refutes every hypothesis that trusts v_l, at onset
            for (i, h) in hyps.iter().enumerate() {
                assert_eq!(h.refuted, i != 2, "k={k}: hypothesis {i}");
                assert_eq!(h.refuted_since, (i != 2).then_some(200), "k={k}: hypothesis {i}");
            }
            assert_eq!(r.faults().collect::<Vec<_>>(), ["v_l"]);
        }
        let mut line = Vec::new();
        writer.write_record(&mut line, r, None);
        let json: serde_json::Value = serde_json::from_slice(&line).unwrap();
        let arr = json["hypotheses"].as_array().unwrap();
        assert_eq!(arr.len(), 7);
        for (h, j) in hyps.iter().zip(arr) {
            let ignores: Vec<&str> = j["ignores"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
            assert_eq!(ignores, h.ignores);
            assert_eq!(j["refuted"].as_bool(), Some(h.refuted));
            assert_eq!(j["since"].as_u64(), h.refuted_since);
            for i in 0..6 {
                // the text rounds outward
                assert!(j["x_lower"][i].as_f64().unwrap() <= h.x.lower()[i], "k={k}");
                assert!(j["x_upper"][i].as_f64().unwrap() >= h.x.upper()[i], "k={k}");
            }
        }
    }
    println!("mean summed x_tolerant width: tight {:.4}, interval {:.4}", sum_tight / 400.0, sum_interval / 400.0);
    assert!(sum_tight < sum_interval);
}

/// A bank with interval members only is refused by a monitor whose `observer.kind` is
/// "zonotope", and the reverse, by name.
#[test]
fn the_bank_must_match_the_observer_kind() {
    let (tight_spec, gain) = acc(None, true);
    let (plain_spec, _) = acc(None, false);
    let bank = bank_of(&plain_spec, &gain);
    let runtime = Runtime::new(boundwatch::runtime::RuntimeConfig::from_system_file(&tight_spec, &gain)).unwrap();
    let e = runtime.with_bank(bank).unwrap_err().to_string();
    assert!(e.contains("bank") && e.contains("interval members only"), "{e}");
    let bank = bank_of(&tight_spec, &gain);
    let runtime = Runtime::new(boundwatch::runtime::RuntimeConfig::from_system_file(&plain_spec, &gain)).unwrap();
    let e = runtime.with_bank(bank).unwrap_err().to_string();
    assert!(e.contains("set-membership members"), "{e}");
}

/// Prints and returns, for a faulted run with the paper's controller, the first sample at
/// which `channel` is in `faults` at or after `onset`, and the outcome.
fn isolation(
    tight: bool,
    channel: usize,
    onset: usize,
    steps: usize,
    offset: impl Fn(usize) -> f64,
) -> (Option<usize>, Outcome) {
    let network = paper_controller();
    let (spec, gain) = acc(Some(&network), tight);
    let stream =
        acc_stream(&spec.model, steps, 5, |k| std::array::from_fn(|c| if c == channel { offset(k) } else { 0.0 }));
    let mut bank = bank_of(&spec, &gain);
    let out = run_bank(&mut bank, &spec.model, &stream);
    let first = out.faults.iter().skip(onset).position(|f| f[channel]).map(|k| k + onset);
    let named_for = out.faults.iter().filter(|f| f[channel]).count();
    println!(
        "{} members, {}: isolated {:?} samples after onset, named {named_for} samples in all; violations {}, \
         unclaimed misses {}, healthy named {}; faults change {} times, suspects {}",
        if tight { "tight" } else { "interval" },
        NAMES[channel],
        first.map(|f| f - onset),
        out.violations,
        out.unclaimed_misses,
        out.healthy_named,
        changes(&out.faults),
        changes(&out.suspects),
    );
    (first, out)
}

/// A 0.3 m jump on p_l (5 s, the demo's Case 2 pulse) is isolated (p_l in `faults`) within 5
/// samples by the tight bank; no containment violation, no healthy channel named.
#[test]
#[ignore = "needs the paper's controller in ../shared (CI runs it with --ignored)"]
fn paper_controller_jump_on_p_l_is_isolated_within_5_samples() {
    let onset = 300;
    let (first, out) = isolation(true, 0, onset, 800, |k| if (onset..onset + 100).contains(&k) { 0.3 } else { 0.0 });
    assert_eq!(out.violations, 0);
    assert_eq!(out.healthy_named, 0);
    assert!(flickers(&out.faults).is_empty() && flickers(&out.suspects).is_empty());
    let first = first.expect("never isolated");
    assert!(first < onset + 5, "isolated {} samples after onset", first - onset);
    // the interval members alone, for the record
    isolation(false, 0, onset, 800, |k| if (onset..onset + 100).contains(&k) { 0.3 } else { 0.0 });
}

/// A drift of p_e, 0.002 m per sample for 10 s (0.4 m in all, then the sensor is healthy
/// again), is isolated within 100 samples; no containment violation, no healthy channel named.
#[test]
#[ignore = "needs the paper's controller in ../shared (CI runs it with --ignored)"]
fn paper_controller_drift_of_p_e_is_isolated_within_100_samples() {
    let onset = 300;
    let drift = |k: usize| if (onset..onset + 200).contains(&k) { 0.002 * (k - onset + 1) as f64 } else { 0.0 };
    let (first, out) = isolation(true, 3, onset, 900, drift);
    assert_eq!(out.violations, 0);
    assert_eq!(out.healthy_named, 0);
    assert!(flickers(&out.faults).is_empty() && flickers(&out.suspects).is_empty());
    let first = first.expect("never isolated");
    assert!(first < onset + 100, "isolated {} samples after onset", first - onset);
    isolation(false, 3, onset, 900, drift);
}

/// Fault-free, the paper's controller: the tight bank's tolerant prediction of x\[K\] (from the
/// samples 0..K−1, the hull's own data) against the exact hull over the nominal and the
/// one-channel hypotheses at K = 150 and 400, on three streams (widths and ratios printed):
/// within 3× on every state. The hypothesis "v_e ignored" learns v_e from the p_e strips only,
/// through the strips' memory λ (`SetMember::ignoring`): at most 2.8× measured on v_e, the
/// other states ≤ 1.01×; 6.5× on v_e at K = 400 without it.
#[test]
#[ignore = "needs the paper's controller in ../shared (CI runs it with --ignored)"]
fn paper_controller_tolerant_widths_against_the_limit() {
    let network = paper_controller();
    let (spec, gain) = acc(Some(&network), true);
    let model = &spec.model;
    let mut above = Vec::new();
    for seed in [9u64, 11, 13] {
        let stream = acc_stream(model, 400, seed, |_| [0.0; 6]);
        let mut bank = bank_of(&spec, &gain);
        let u = model.bounds.u.lower.clone();
        let mut predicted = Vec::new();
        let mut nominal = Vec::new();
        let mut seconds = 0.0;
        for y in &stream.y {
            let started = std::time::Instant::now();
            let s = bank.step(y, &u, &u).unwrap();
            seconds += started.elapsed().as_secs_f64();
            predicted.push((0..6).map(|i| s.tolerant.x_pred().width(i)).collect::<Vec<_>>());
            nominal.push((0..6).map(|i| s.nominal.x_pred().width(i)).collect::<Vec<_>>());
        }
        // (wall time on whatever machine runs the test: an indication, not the benchmark)
        println!("seed {seed}: {:.1} µs per step of the bank", seconds / stream.y.len() as f64 * 1e6);
        let samples: Vec<Sample> = stream
            .y
            .iter()
            .enumerate()
            .map(|(k, y)| Sample { index: k as u64, y: y.clone(), u: Some(u.clone()) })
            .collect();
        let units: Vec<Vec<usize>> = (0..6).map(|c| vec![c]).collect();
        for k in [150usize, 400] {
            let lim = limit(model, &samples[..k], k as u64, &units, &LimitSettings::default()).unwrap();
            let (lo, hi) = lim.tolerant().expect("a hypothesis stands");
            let exact: Vec<f64> = (0..6).map(|i| hi[i] - lo[i]).collect();
            let ours = &predicted[k - 1];
            let ratios: Vec<f64> = (0..6).map(|i| ours[i] / exact[i]).collect();
            let nominal_exact = lim.nominal.as_ref().unwrap().widths();
            let nominal_ratios: Vec<f64> = (0..6).map(|i| nominal[k - 1][i] / nominal_exact[i]).collect();
            let e = |v: &[f64]| v.iter().map(|w| format!("{w:.3e}")).collect::<Vec<_>>().join(" ");
            let r = |v: &[f64]| v.iter().map(|w| format!("{w:.2}")).collect::<Vec<_>>().join(" ");
            println!("seed {seed}, K = {k}: tolerant {}", e(ours));
            println!("seed {seed}, K = {k}: exact    {}", e(&exact));
            println!("seed {seed}, K = {k}: ratios   {}", r(&ratios));
            println!(
                "seed {seed}, K = {k}: nominal {}, exact {}, ratios {}",
                e(&nominal[k - 1]),
                e(&nominal_exact),
                r(&nominal_ratios)
            );
            // both are sound: the tolerant interval contains the exact hull (up to the LP's accuracy)
            assert!((0..6).all(|i| ours[i] >= exact[i] * (1.0 - 1e-6) - 1e-9), "K = {k}: narrower than the limit");
            for (i, r) in ratios.iter().enumerate() {
                if *r > 3.0 {
                    above.push((seed, k, NAMES[i], *r));
                }
            }
        }
    }
    assert!(above.is_empty(), "x_tolerant above 3× the exact hull (seed, K, state, ratio): {above:?}");
}

/// The demo's Case 2 stream before its faults (`boundwatch-study`'s closed loop): noise
/// uniform in the full boxes (v then w per sample, from `Rng::new(seed)`), the cruising lead
/// 0.6 sin(2πt/40 s) + 0.3 sin(2πt/13 s), the paper's initial state.
fn demo_stream(model: &Model, steps: usize, seed: u64) -> Stream {
    let mut rng = Rng::new(seed);
    let b = &model.bounds;
    let u = b.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut s = Stream { truth: Vec::new(), y: Vec::new(), faulty: Vec::new() };
    for k in 0..steps {
        let t = (k as f64 * model.ts * 1e9).round() / 1e9;
        let v: Vec<f64> = (0..6).map(|i| rng.uniform(b.v.lower[i], b.v.upper[i])).collect();
        let y = model.output(&x, &v);
        let tau = std::f64::consts::TAU;
        let d = [(0.6 * (tau * t / 40.0).sin() + 0.3 * (tau * t / 13.0).sin()).clamp(-3.0, 2.0)];
        let w: Vec<f64> = (0..6).map(|i| rng.uniform(b.w.lower[i], b.w.upper[i])).collect();
        let x_next = next_state(model, &x, &y, &u, &d, &w);
        s.truth.push(x);
        s.y.push(y);
        s.faulty.push([false; 6]);
        x = x_next;
    }
    s
}

/// The demo's tightness measurement on its own stream (the first Case 2 run before its faults,
/// the demo's controller and estimator, `[observer] kind = "zonotope"` with its default
/// budget): the bank's x_tolerant of x\[K\] against the exact hull over "any one unit ignored",
/// both ways, at K = 150 and 400: the record of sample K (it has read y\[K\]) against the hull
/// through sample K, and the prediction before sample K against the hull from samples 0..K−1.
/// Within 3× on every state (measured: v_l ≤ 1.8×, v_e 2.77× at K = 150; before the drift of
/// v_l was taken from the a_l strips, v_l was 3.6× and 4.6×). About a minute of LPs: CI skips
/// it (the demo prints the same numbers).
#[test]
#[ignore = "a minute of LPs (CI skips it; the demo's tightness section measures the same)"]
fn tolerant_widths_on_the_demo_stream() {
    use boundwatch::limit::{hull, hull_through};
    let mut spec = SystemFile::load(&examples().join("acc.toml"), None).unwrap();
    spec.options.estimator = Estimator::Zonotope { generators: 2 * 6 };
    let gain = design(&spec.model, &spec.design).unwrap();
    let model = &spec.model;
    let stream = demo_stream(model, 401, 11);
    let mut bank = bank_of(&spec, &gain);
    let u = model.bounds.u.lower.clone();
    let (mut after, mut before) = (Vec::new(), Vec::new());
    for y in &stream.y {
        let s = bank.step(y, &u, &u).unwrap();
        after.push((0..6).map(|i| s.tolerant.x().width(i)).collect::<Vec<_>>());
        before.push((0..6).map(|i| s.tolerant.x_pred().width(i)).collect::<Vec<_>>());
    }
    let samples: Vec<Sample> =
        stream.y.iter().enumerate().map(|(k, y)| Sample { index: k as u64, y: y.clone(), u: None }).collect();
    let settings = LimitSettings::default();
    // the union over the one-unit hypotheses (the nominal one lies inside each)
    let union = |through: bool, k: usize| -> Vec<f64> {
        let (mut lo, mut hi) = (vec![f64::INFINITY; 6], vec![f64::NEG_INFINITY; 6]);
        for c in 0..6 {
            let h = if through {
                hull_through(model, &samples[..=k], k as u64, &[c], &settings)
            } else {
                hull(model, &samples[..k], k as u64, &[c], &settings)
            };
            let h = h.unwrap().expect("a consistent history");
            for i in 0..6 {
                lo[i] = lo[i].min(h.lower[i].value);
                hi[i] = hi[i].max(h.upper[i].value);
            }
        }
        (0..6).map(|i| hi[i] - lo[i]).collect()
    };
    let mut above = Vec::new();
    for k in [150usize, 400] {
        for (through, ours, what) in [(true, &after[k], "after sample K"), (false, &before[k - 1], "before sample K")] {
            let exact = union(through, k);
            let ratios: Vec<f64> = (0..6).map(|i| ours[i] / exact[i]).collect();
            let r = |v: &[f64]| v.iter().map(|w| format!("{w:.2}")).collect::<Vec<_>>().join(" ");
            println!("K = {k}, {what}: ratios {}", r(&ratios));
            assert!(
                (0..6).all(|i| ours[i] >= exact[i] * (1.0 - 1e-6) - 1e-9),
                "K = {k}, {what}: narrower than the limit"
            );
            above.extend((0..6).filter(|&i| ratios[i] > 3.0).map(|i| (k, what, NAMES[i], ratios[i])));
        }
    }
    assert!(above.is_empty(), "x_tolerant above 3× the exact hull (K, how, state, ratio): {above:?}");
}
