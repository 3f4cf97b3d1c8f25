//! The stream's timing rules: the jittered and irregular ACC logs of examples/ (made by the
//! simulator) are monitored with every row accepted and the simulated truth inside every
//! record; what stays an error record; the `[stream]` section's checks.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::runtime::{run_stream_with, Runtime};
use boundwatch::scenario::{simulate_at, SampleTimes};
use std::io::BufReader;
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

fn load(name: &str) -> (SystemFile, Gain) {
    let spec = SystemFile::load(&example(name), None).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    (spec, gain)
}

/// The log's rows as (t, y).
fn rows(log: &str) -> Vec<(f64, Vec<f64>)> {
    std::fs::read_to_string(example(log))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|f| f.parse().unwrap()).collect();
            (v[0], v[1..].to_vec())
        })
        .collect()
}

/// Every row of `log` accepted by the monitor of `file`, the simulated truth (the same run
/// as `simulate --jitter/--intervals`) inside every record's x.
fn monitored_with_truth_inside(file: &str, log: &str, times: SampleTimes) {
    let (spec, gain) = load(file);
    let rows = rows(log);
    let sim_spec = spec.simulation.clone().unwrap();
    let instants = times.instants(spec.model.ts, rows.len(), sim_spec.seed).unwrap();
    let sim = simulate_at(&spec.model, &gain, spec.options, &sim_spec, rows.len(), &instants, spec.continuous.as_ref())
        .unwrap();
    assert_eq!(sim.violations, 0);
    let mut runtime = Runtime::from_system_file(&spec, &gain).unwrap();
    for (k, (t, y)) in rows.iter().enumerate() {
        // the log is this simulation's output
        assert_eq!((*t, y), (sim.trace.time[k], &sim.trace.measured[k]), "row {k}");
        let r = runtime.update(*t, y, None).unwrap_or_else(|e| panic!("{log} row {k} (t = {t}): {e}"));
        let truth = &sim.trace.truth[k];
        for (i, v) in truth.iter().enumerate() {
            let (lo, hi) = r.x().get(i);
            assert!(lo <= *v && *v <= hi, "{log} row {k}: x{i} = {v} outside [{lo}, {hi}]");
        }
        assert!(r.faults().next().is_none(), "{log} row {k}: a false fault");
    }
    // and through the CSV adapter, as `boundwatch monitor` runs it
    let input = std::fs::read(example(log)).unwrap();
    let runtime = Runtime::from_system_file(&spec, &gain).unwrap();
    let stats = run_stream_with(runtime, BufReader::new(&input[..]), std::io::sink()).unwrap();
    assert_eq!((stats.records, stats.errors), (rows.len() as u64, 0));
}

#[test]
fn a_log_with_two_ms_of_jitter_is_monitored_row_by_row() {
    monitored_with_truth_inside("acc_jitter.toml", "acc_jitter_log.csv", SampleTimes::Jitter(0.002));
}

#[test]
fn a_log_with_intervals_anywhere_in_40_to_60_ms_is_monitored_row_by_row() {
    monitored_with_truth_inside("acc_irregular.toml", "acc_irregular_log.csv", SampleTimes::Intervals(0.04, 0.06));
}

#[test]
fn the_regular_file_still_refuses_the_jittered_times() {
    // the symptom, kept as the default: without [stream] the grid tolerance is 10⁻³ ts
    let (spec, gain) = load("acc.toml");
    let input = std::fs::read(example("acc_jitter_log.csv")).unwrap();
    let runtime = Runtime::from_system_file(&spec, &gain).unwrap();
    let stats = run_stream_with(runtime, BufReader::new(&input[..]), std::io::sink()).unwrap();
    assert!(stats.errors > 150, "{stats:?}");
}

#[test]
fn the_timing_examples_are_the_acc_file_with_a_stream_section() {
    let base = std::fs::read_to_string(example("acc.toml")).unwrap();
    for (file, key) in [("acc_jitter.toml", "jitter = 0.002"), ("acc_irregular.toml", "interval = [0.04, 0.06]")] {
        let text = std::fs::read_to_string(example(file)).unwrap();
        let rest = text.strip_prefix(base.as_str()).unwrap_or_else(|| panic!("{file} does not start with acc.toml"));
        assert!(rest.contains("\n[stream]\n") && rest.trim_end().ends_with(key), "{file}: {rest}");
    }
}

/// A monitor of the jittered ACC file (the single observer) and a row y of the regular run.
fn jitter_runtime() -> (Runtime, Vec<f64>) {
    let (spec, gain) = load("acc_jitter.toml");
    let y = rows("acc_jitter_log.csv")[0].1.clone();
    let cfg = boundwatch::runtime::RuntimeConfig::from_system_file(&spec, &gain);
    (Runtime::new(cfg).unwrap().with_timing(spec.stream).unwrap(), y)
}

#[test]
fn what_stays_an_error_record() {
    let (mut r, y) = jitter_runtime();
    r.update(0.0, &y, None).unwrap();
    r.update(0.0515, &y, None).unwrap();
    let err = |r: &mut Runtime, t: f64| r.update(t, &y, None).unwrap_err().to_string();
    assert!(err(&mut r, 0.0515).contains("repeats the previous sample"));
    assert!(err(&mut r, 0.03).contains("goes back from 0.0515"));
    // 2.5 ms off the grid instant 0.1
    assert!(err(&mut r, 0.1025).contains(
        "not a whole number of sampling periods (0.05 s) after the first sample at 0, within the jitter (0.002 s)"
    ));
    // a sample between the last one and the next instant
    assert!(err(&mut r, 0.0518).contains("the sample before the next one expected"));
    // still as it was: the next instant is accepted, after a gap too (degraded)
    assert_eq!(r.update(0.0985, &y, None).unwrap().index(), 2);
    let rec = r.update(0.2517, &y, None).unwrap();
    assert_eq!(rec.index(), 5);
    // a gap beyond stream.max_gap (default 100 000 periods)
    assert!(err(&mut r, 0.2517 + 5001.0).contains("stream.max_gap"));
}

#[test]
fn irregular_gaps_hull_the_possible_counts() {
    let (spec, gain) = load("acc_irregular.toml");
    let rows = rows("acc_irregular_log.csv");
    let cfg = boundwatch::runtime::RuntimeConfig::from_system_file(&spec, &gain);
    let mut r = Runtime::new(cfg).unwrap().with_timing(spec.stream).unwrap();
    r.update(rows[0].0, &rows[0].1, None).unwrap();
    let y = &rows[1].1;
    // 35 ms: shorter than any interval
    assert!(r.update(0.035, y, None).unwrap_err().to_string().contains("not a whole number of sampling intervals"));
    // 65 ms: more than one interval, less than two
    assert!(r.update(0.065, y, None).is_err());
    // 120 ms: two or three intervals; the index is the larger count
    let y2 = &rows[2].1;
    let rec = r.update(0.12, y2, None).unwrap();
    assert_eq!(rec.index(), 3);
}

#[test]
fn the_stream_section_is_checked() {
    let acc = std::fs::read_to_string(example("acc.toml")).unwrap();
    let numerical = std::fs::read_to_string(example("numerical.toml")).unwrap();
    let dir = example("");
    let err = |text: String| SystemFile::from_toml_str(&text, &dir).unwrap_err().to_string();
    assert!(err(format!("{acc}\n[stream]\njitter = 0.03\n")).contains("stream.jitter: must be ≥ 0 and below half"));
    assert!(err(format!("{acc}\n[stream]\ninterval = [0.06, 0.04]\n")).contains("stream.interval"));
    assert!(err(format!("{acc}\n[stream]\ninterval = [0.06, 0.08]\n")).contains("must contain plant.ts"));
    assert!(err(format!("{acc}\n[stream]\njitter = 0.001\ninterval = [0.04, 0.06]\n")).contains("not both"));
    assert!(
        err(format!("{acc}\n[stream]\njitter = 0.001\nrate = [1, 1, 1, 1, 1, 1]\n")).contains("for discrete plants")
    );
    assert!(err(format!("{acc}\n[stream]\nmax_gap = -1\n")).contains("stream.max_gap"));
    assert!(err(format!("{numerical}\n[stream]\ninterval = [0.04, 0.06]\n")).contains("needs [plant.continuous]"));
    assert!(err(format!("{numerical}\n[stream]\njitter = 0.002\n")).contains("needs stream.rate"));
    assert!(err(format!("{numerical}\n[stream]\njitter = 0.002\nrate = [1.0]\n")).contains("one per state"));
}

#[test]
fn a_discrete_plant_with_jitter_widens_its_noise_by_the_rate() {
    let numerical = std::fs::read_to_string(example("numerical.toml")).unwrap();
    let dir = example("");
    let plain = SystemFile::from_toml_str(&numerical, &dir).unwrap();
    let ts = plain.model.ts;
    let jittered =
        SystemFile::from_toml_str(&format!("{numerical}\n[stream]\njitter = {}\nrate = [2.0, 3.0]\n", 0.1 * ts), &dir)
            .unwrap();
    let (v0, v1) = (&plain.model.bounds.v, &jittered.model.bounds.v);
    for i in 0..v0.len() {
        // C = I: v ± rate_i · jitter, rounded outward
        let drift = [2.0, 3.0][i] * 0.1 * ts;
        assert!(v1.lower[i] <= v0.lower[i] - drift && v1.lower[i] > v0.lower[i] - drift * 1.000001);
        assert!(v1.upper[i] >= v0.upper[i] + drift && v1.upper[i] < v0.upper[i] + drift * 1.000001);
    }
    assert_eq!(jittered.stream.jitter, 0.1 * ts);
    // a row 0.1 ts off its instant is accepted
    let gain = design(&jittered.model, &jittered.design).unwrap();
    let cfg = boundwatch::runtime::RuntimeConfig::from_system_file(&jittered, &gain);
    let mut r = Runtime::new(cfg).unwrap().with_timing(jittered.stream).unwrap();
    r.update(0.0, &[0.5, 0.5], Some(&[0.0])).unwrap();
    assert_eq!(r.update(ts * 1.09, &[0.5, 0.5], Some(&[0.0])).unwrap().index(), 1);
}
