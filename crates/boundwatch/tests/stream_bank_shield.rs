//! The streaming monitor with its two optional parts: the bank of observers (`[faults]`:
//! `x_tolerant`, `suspects`, `excluded`, proven faults) and the shield (`[shield]` with
//! `candidate[j]` columns: a decision per record), through the CSV adapter and through
//! `Runtime::update_shielded` in a closed loop whose plant receives the decided commands.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::observer::bank::Bank;
use boundwatch::runtime::{run_stream_threads, run_stream_with, Runtime, RuntimeConfig, StreamStats, StreamThreads};
use boundwatch::scenario::Rng;
use boundwatch::shield::Shield;
use proptest::prelude::*;
use std::io::BufReader;
use std::path::Path;

const FAULTS_READMIT: &str = "readmit_after = 40";

/// The ACC example with a `[faults]` table (single faults on its six channels), its gain, the
/// bank (designed once: seven observers) and the shield of its `[shield]` section.
struct Acc {
    spec: SystemFile,
    gain: Gain,
    bank: Bank,
    shield: Shield,
}

fn acc() -> &'static Acc {
    static ACC: std::sync::OnceLock<Acc> = std::sync::OnceLock::new();
    ACC.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        // examples/acc.toml declares its [faults] table; the tests re-admit after 40 samples
        let text = std::fs::read_to_string(dir.join("acc.toml")).unwrap().replace("readmit_after = 20", FAULTS_READMIT);
        let spec = SystemFile::from_toml_str(&text, &dir).unwrap();
        let gain = design(&spec.model, &spec.design).unwrap();
        let bank = Bank::design(&spec.model, &gain, &spec.design, spec.options, spec.faults.as_ref().unwrap()).unwrap();
        let shield = Shield::new(&spec.model, &spec.safety, spec.shield.as_ref().unwrap()).unwrap();
        Acc { spec, gain, bank, shield }
    })
}

/// A fresh runtime: nominal, with the bank, with the shield, or both.
fn runtime(bank: bool, shield: bool) -> Runtime {
    let a = acc();
    let mut r = Runtime::new(RuntimeConfig::from_system_file(&a.spec, &a.gain)).unwrap();
    if bank {
        r = r.with_bank(a.bank.clone()).unwrap();
    }
    if shield {
        r = r.with_shield(a.shield.clone()).unwrap();
    }
    r
}

fn raw(runtime: Runtime, input: &str) -> (String, StreamStats) {
    let mut out = Vec::new();
    let stats = run_stream_with(runtime, BufReader::new(input.as_bytes()), &mut out).unwrap();
    (String::from_utf8(out).unwrap(), stats)
}

fn json(text: &str) -> Vec<serde_json::Value> {
    text.lines().map(|l| serde_json::from_str(l).expect("every output line is JSON")).collect()
}

fn bounds(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|b| b.as_f64().expect("a finite bound")).collect()
}

const HEADER: &str = "t,p_l,v_l,a_l,p_e,v_e,a_e";

/// The ACC closed loop with its network controller (reading the measurement) and noise inside
/// the bounds; from step `onset` on, channel `channel` reads `offset` too much. Returns the
/// true states and the measurement rows `t,y…`.
fn faulty_run(steps: usize, channel: usize, offset: f64, onset: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<String>) {
    let model = &acc().spec.model;
    let mut rng = Rng::new(seed);
    let u = model.bounds.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let (mut states, mut rows) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let v: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-4, 9e-4)).collect();
        let mut y = model.output(&x, &v);
        if k >= onset {
            y[channel] += offset;
        }
        let t = k as f64 * model.ts;
        rows.push(format!("{t},{}", y.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")));
        states.push(x.clone());
        // the controller reads the (faulty) measurement, as the bank's members assume
        let f = model.network_effect(&y, &u);
        let lead = 0.6 * (t / 40.0 * std::f64::consts::TAU).sin();
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead], &[0.0; 6]);
    }
    (states, rows)
}

/// The tolerant interval of every record contains the truth through an injected sensor offset,
/// the faulty channel is proven and excluded (the record degraded meanwhile), and no healthy
/// channel is ever named.
#[test]
fn the_tolerant_interval_contains_the_truth_through_a_sensor_offset() {
    let names = ["p_l", "v_l", "a_l", "p_e", "v_e", "a_e"];
    for (channel, offset) in [(0, 0.5), (1, 0.2), (3, -0.3), (4, 0.05)] {
        let (states, rows) = faulty_run(400, channel, offset, 150, 7 + channel as u64);
        let input = format!("{HEADER}\n{}\n", rows.join("\n"));
        let (text, stats) = raw(runtime(true, false), &input);
        assert_eq!((stats.records, stats.errors), (400, 0));
        let records = json(&text);
        let mut proven_at = None;
        for (k, r) in records.iter().enumerate() {
            let (lo, hi) = (bounds(&r["x_tolerant_lower"]), bounds(&r["x_tolerant_upper"]));
            for i in 0..6 {
                assert!(lo[i] <= states[k][i] && states[k][i] <= hi[i], "channel {channel}, k {k}, state {i}");
            }
            let faults: Vec<&str> = r["faults"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()).collect();
            assert!(faults.iter().all(|f| *f == names[channel]), "k {k}: healthy channel named in {faults:?}");
            for key in ["suspects", "excluded"] {
                assert!(r[key].is_array(), "{key} in {r}");
            }
            assert_eq!(r["assumption_refuted"], false, "k {k}");
            if !faults.is_empty() && proven_at.is_none() {
                proven_at = Some(k);
            }
            if r["excluded"].as_array().unwrap().iter().any(|e| e == names[channel]) {
                assert_eq!(r["degraded"], true, "k {k}: a unit is excluded");
            }
            if k < 150 {
                assert!(faults.is_empty() && r["excluded"].as_array().unwrap().is_empty(), "k {k}: before the fault");
            }
        }
        let proven_at = proven_at.unwrap_or_else(|| panic!("channel {channel}: the offset {offset} was never proven"));
        assert!(proven_at >= 150, "channel {channel}: proven at {proven_at}");
    }
}

/// Without `[faults]` (a nominal runtime) the records have none of the bank's keys; with it
/// every record has them all, and the faults name units.
#[test]
fn bank_keys_appear_only_with_the_bank() {
    let (_, rows) = faulty_run(30, 0, 0.0, 0, 1);
    let input = format!("{HEADER}\n{}\n", rows.join("\n"));
    for (bank, present) in [(false, false), (true, true)] {
        let (text, _) = raw(runtime(bank, false), &input);
        for r in json(&text) {
            for key in ["x_tolerant_lower", "x_tolerant_upper", "suspects", "excluded", "assumption_refuted"] {
                assert_eq!(r.get(key).is_some(), present, "bank {bank}: {key} in {r}");
            }
            assert!(r.get("shield").is_none(), "no candidate columns: no decision");
        }
    }
    // the monitor of a system file runs the bank exactly when the file has [faults]
    let gain = &acc().gain;
    assert!(
        Runtime::from_system_file(&acc().spec, gain).unwrap().bank().is_some(),
        "examples/acc.toml declares [faults]"
    );
    let mut without = acc().spec.clone();
    without.faults = None;
    assert!(Runtime::from_system_file(&without, gain).unwrap().bank().is_none());
}

/// The ACC closed loop whose plant receives the shield's decisions on a reckless candidate
/// (full throttle, 0.3 m/s² now and then) behind a braking lead; returns the rows
/// `t,y…,candidate` and the decided commands.
fn shielded_run(steps: usize, seed: u64) -> (Vec<String>, Vec<f64>) {
    let model = &acc().spec.model;
    let mut monitor = runtime(false, true);
    let mut rng = Rng::new(seed);
    let b = &model.coupling.b;
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let (mut rows, mut commands) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let v: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-4, 9e-4)).collect();
        let y = model.output(&x, &v);
        let candidate = if k % 50 > 40 { 0.3 } else { 2.0 };
        let t = k as f64 * model.ts;
        let command = monitor.update_shielded(t, &y, None, &[candidate]).unwrap().shield().unwrap().command[0];
        let text: Vec<String> = y.iter().map(|v| v.to_string()).collect();
        rows.push(format!("{t},{},{candidate}", text.join(",")));
        commands.push(command);
        let lead = if k < 100 { 0.0 } else { -2.0 };
        let f: Vec<f64> = (0..6).map(|i| b[(i, 0)] * command).collect();
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead], &[0.0; 6]);
    }
    (rows, commands)
}

/// A CSV with candidate columns: every record carries the shield's decision with one command
/// per network output, the same as the library's in the loop; an accepted candidate is the
/// command, a rejected one is replaced by the backup's (-3). With the bank too.
#[test]
fn shield_records_carry_the_decision() {
    let (rows, commands) = shielded_run(300, 2);
    let input = format!("{HEADER},candidate[0]\n{}\n", rows.join("\n"));
    for bank in [false, true] {
        let (text, stats) = raw(runtime(bank, true), &input);
        assert_eq!((stats.records, stats.errors), (300, 0));
        let records = json(&text);
        let accepted = records.iter().filter(|r| r["shield"]["accept"] == true).count();
        assert!(accepted > 0 && accepted < 300, "bank {bank}: {accepted} of 300 accepted");
        for (k, r) in records.iter().enumerate() {
            let s = &r["shield"];
            let command = s["command"].as_array().unwrap();
            assert_eq!(command.len(), 1, "{r}");
            let candidate = if k % 50 > 40 { 0.3 } else { 2.0 };
            match s["accept"].as_bool().unwrap() {
                true => assert_eq!(command[0].as_f64(), Some(candidate), "{s}"),
                false => assert_eq!(command[0].as_f64(), Some(-3.0), "{s}"),
            }
            if !bank {
                assert_eq!(command[0].as_f64(), Some(commands[k]), "k {k}: the stream decides as the loop did");
            }
            assert!(s["certified"].is_boolean() && s["steps_to_terminal"].is_u64(), "{s}");
            assert_eq!(r.get("x_tolerant_lower").is_some(), bank);
        }
    }
}

/// A header with candidate columns that the monitor cannot follow stops the stream with an
/// error naming the line and column; rows that do not fit give error records naming the row
/// and the field.
#[test]
fn errors_name_the_column_and_the_row() {
    let (_, rows) = faulty_run(3, 0, 0.0, 0, 3);
    let stop = |runtime: Runtime, header: &str| -> String {
        let input = format!("# a comment\n{header}\n{}\n", rows[0]);
        let mut out = Vec::new();
        let e = run_stream_with(runtime, BufReader::new(input.as_bytes()), &mut out).unwrap_err().to_string();
        assert!(out.is_empty(), "nothing before the header");
        e
    };
    let e = stop(runtime(false, false), &format!("{HEADER},candidate[0]"));
    assert!(e.contains("input line 2, column 8 ('candidate[0]')") && e.contains("no [shield]"), "{e}");
    let e = stop(runtime(false, true), &format!("{HEADER},candidate[0],candidate[1]"));
    assert!(e.contains("column 8") && e.contains("2 candidate columns") && e.contains("1 commands"), "{e}");
    let e = stop(runtime(false, true), &format!("{HEADER},candidate[1]"));
    assert!(e.contains("column 8 ('candidate[1]')"), "{e}");
    let e = stop(runtime(false, true), "t,p_l,v_l,candidate[0],a_l,p_e,v_e,a_e");
    assert!(e.contains("column 5 ('a_l')"), "{e}");
    let e = stop(runtime(true, true), "t,p_l,v_l,a_l,p_e,v_e,candidate[0]");
    assert!(e.contains("column 7 ('candidate[0]')") && e.contains("6 columns come before it"), "{e}");

    // rows under a candidate header
    let input =
        format!("{HEADER},candidate[0]\n{},0.5\n{},nan\n{},7\n{}\n", rows[0], rows[1], rows[2], "0.15,1,2,3,4,5,6");
    let (text, stats) = raw(runtime(true, true), &input);
    assert_eq!((stats.records, stats.errors), (1, 3));
    let lines = json(&text);
    assert_eq!(lines[1]["line"], 3);
    assert!(lines[1]["error"].as_str().unwrap().contains("field 8"), "{}", lines[1]);
    assert_eq!(lines[2]["line"], 4);
    let e = lines[2]["error"].as_str().unwrap();
    assert!(e.contains("candidate[0]") && e.contains("actuator range network.clip = [-3, 2]"), "{e}");
    assert_eq!(lines[3]["line"], 5);
    let e = lines[3]["error"].as_str().unwrap();
    assert!(e.contains("7 fields, expected 8 (t, 6 outputs, 1 candidate commands)"), "{e}");
    // the library says what is wrong as well
    let mut r = runtime(false, false);
    let e = r.update_shielded(0.0, &[50.0, 20.0, 0.0, 10.0, 20.0, 0.0], None, &[0.0]).unwrap_err().to_string();
    assert!(e.contains("candidate") && e.contains("no shield"), "{e}");
    assert!(runtime(false, true).with_bank(acc().bank.clone()).is_ok());
}

/// One line of a hostile stream under a candidate header: a valid row, or a corrupted one.
fn hostile_line(rows: &[String], pick: (usize, u8, String)) -> String {
    let (k, kind, noise) = pick;
    let row = &rows[k % rows.len()];
    match kind {
        0 | 1 => format!("{row},0.4"),
        2 => format!("{row},{noise}"),
        3 => format!("{row},2.5"),
        4 => row.clone(),
        5 => noise,
        _ => format!("# {noise}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// With the bank and the shield on: no panic, every output line is JSON, and every row
    /// gives exactly one record or one error record.
    #[test]
    fn records_and_errors_are_the_rows_with_bank_and_shield(
        picks in proptest::collection::vec((0usize..40, 0u8..7, "[-0-9.,eEnaif x]{0,30}"), 0..40),
    ) {
        let (_, rows) = faulty_run(40, 0, 0.0, 0, 4);
        let lines: Vec<String> = picks.into_iter().map(|p| hostile_line(&rows, p)).collect();
        let input = format!("{HEADER},candidate[0]\n{}\n", lines.join("\n"));
        let (text, stats) = raw(runtime(true, true), &input);
        let mut counted = (0u64, 0u64);
        for line in text.lines() {
            let v: serde_json::Value = serde_json::from_str(line).expect("every output line is JSON");
            if v.get("error").is_some() {
                counted.1 += 1;
            } else {
                prop_assert!(v.get("shield").is_some() && v.get("x_tolerant_lower").is_some(), "{}", v);
                counted.0 += 1;
            }
        }
        prop_assert_eq!(counted, (stats.records, stats.errors));
        let content = lines.iter().map(|l| l.trim()).filter(|l| !l.is_empty() && !l.starts_with('#')).count();
        prop_assert_eq!((stats.records + stats.errors) as usize, content);
    }

    /// The shield in the loop: the plant receives the decided command (`update_shielded`),
    /// some samples after the first are lost (the plant then gets the backup's or the
    /// candidate's command, unknown to the monitor; the first sample fixes the time origin of
    /// x[0]'s box), a sensor offset may appear. Every record's interval contains
    /// the truth (the tolerant one with the bank; the nominal one without a fault), and the
    /// prediction contains the next state.
    #[test]
    fn the_shielded_loop_keeps_the_truth_inside(
        seed in 0u64..1000,
        bank in any::<bool>(),
        fault in proptest::option::of((0usize..6, -0.4f64..0.4)),
        lost in proptest::collection::vec(1usize..300, 0..8),
    ) {
        let model = &acc().spec.model;
        let mut rng = Rng::new(seed);
        let mut monitor = runtime(bank, true);
        let u = model.bounds.u.lower.clone();
        let b = &model.coupling.b;
        let fault = if bank { fault } else { None };
        let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
        let mut predicted: Option<(Vec<f64>, Vec<f64>)> = None;
        for k in 0..300 {
            let v: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-4, 9e-4)).collect();
            let mut y = model.output(&x, &v);
            if let Some((channel, offset)) = fault {
                if k >= 100 {
                    y[channel] += offset;
                }
            }
            // the controller's candidate, now and then overridden by a reckless one
            let mut candidate = model.network_output(&y, &u)[0];
            if rng.uniform(0.0, 1.0) < 0.1 {
                candidate = 2.0;
            }
            let t = k as f64 * model.ts;
            let applied = if lost.contains(&k) {
                // lost: the monitor never sees it. The plant gets the candidate or the backup's
                // command (the single observer predicts with any command in network.clip); the
                // bank bounds the network from the state interval, so there the plant gets the
                // network's command on the healthy measurement (see Bank::step_without_measurement)
                if bank {
                    model.network_output(&model.output(&x, &v), &u)[0]
                } else if rng.uniform(0.0, 1.0) < 0.5 {
                    candidate
                } else {
                    -3.0
                }
            } else {
                let r = monitor.update_shielded(t, &y, None, &[candidate]).unwrap();
                if let Some((lo, hi)) = &predicted {
                    if !lost.contains(&(k - 1)) {
                        for i in 0..6 {
                            prop_assert!(lo[i] <= x[i] && x[i] <= hi[i], "k {}: x_pred state {}", k, i);
                        }
                    }
                }
                let state = if bank { r.x_tolerant().unwrap() } else { r.x() };
                prop_assert!(state.contains(&x), "k {}: {:?} ∉ {:?}", k, x, state);
                let d = r.shield().unwrap();
                prop_assert_eq!(d.command.len(), 1);
                if d.accept {
                    prop_assert_eq!(d.command[0], candidate);
                }
                let pred = if bank { None } else { Some((r.x_pred().lower().to_vec(), r.x_pred().upper().to_vec())) };
                predicted = pred;
                d.command[0]
            };
            // braking and easing off; the lead never reverses (the shield's declared invariant)
            let lead = if (k / 60) % 2 == 1 { -2.5 } else { 0.5 };
            let f: Vec<f64> = (0..6).map(|i| b[(i, 0)] * applied).collect();
            let w: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-7, 9e-7)).collect();
            x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead], &w);
            prop_assert!(x[1] >= 0.0);
        }
    }
}

/// The ACC rows of a long run (the same seed every time), for streams longer than a batch of
/// the two-thread path.
fn long_rows() -> &'static [String] {
    static ROWS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    ROWS.get_or_init(|| faulty_run(1400, 2, 0.0, 0, 9).1)
}

/// A fresh runtime for the thread comparisons: 0 the nominal interval observer, 1 with the
/// set-membership estimator beside it, 2 the bank and the shield, 3 no shield (a candidate
/// header then stops the stream).
fn runtime_of(kind: u8) -> Runtime {
    let a = acc();
    match kind {
        1 => {
            let mut spec = a.spec.clone();
            spec.options.estimator = boundwatch::observer::Estimator::Zonotope { generators: 12 };
            Runtime::new(RuntimeConfig::from_system_file(&spec, &a.gain)).unwrap()
        }
        2 => runtime(true, true),
        _ => runtime(false, false),
    }
}

/// The output bytes and the result of a stream on the given threads, read through a buffer of
/// `capacity` bytes, written to `output`.
fn threaded<W: std::io::Write + Send>(
    kind: u8,
    input: &str,
    capacity: usize,
    threads: StreamThreads,
    output: W,
) -> Result<StreamStats, String> {
    let input = BufReader::with_capacity(capacity, input.as_bytes());
    run_stream_threads(runtime_of(kind), input, output, threads).map_err(|e| e.to_string())
}

/// An output that takes `room` bytes, then fails.
struct Full {
    written: Vec<u8>,
    room: usize,
}

impl std::io::Write for Full {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.written.len() + buf.len() > self.room {
            return Err(std::io::Error::other("the disk is full"));
        }
        self.written.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// An output that fails part-way gives the same error after the same bytes on one thread and
/// on two (the lines before it are written, in the same chunks).
#[test]
fn an_output_error_is_the_same_on_one_and_two_threads() {
    let input = format!("{HEADER}\n{}\n", long_rows().join("\n"));
    let mut cases = 0;
    for room in [0, 5_000, 70_000, 300_000] {
        let mut outputs = Vec::new();
        for threads in [StreamThreads::One, StreamThreads::Two] {
            let mut full = Full { written: Vec::new(), room };
            let result = threaded(0, &input, 1 << 12, threads, &mut full);
            outputs.push((full.written, result));
        }
        assert_eq!(outputs[0], outputs[1], "room {room}");
        let e = outputs[0].1.as_ref().unwrap_err();
        assert!(e.contains("output") && e.contains("the disk is full"), "{e}");
        cases += 1;
    }
    assert_eq!(cases, 4);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// One thread and two give the same bytes, the same counts and the same errors, over random
    /// streams (valid rows, rows dropped or corrupted, comments, blank lines, an unfinished last
    /// line, a header that stops the stream) read through buffers of random sizes, with every
    /// kind of runtime: lines cross the buffers and the batches.
    #[test]
    fn one_thread_and_two_write_the_same_bytes(
        kind in 0u8..4,
        picks in proptest::collection::vec((0u8..12, "[-0-9.,eEnaif x]{0,30}"), 0..1100),
        capacity in 16usize..6000,
        newline in any::<bool>(),
    ) {
        let rows = long_rows();
        let candidates = kind >= 2;
        let mut lines = vec![if candidates { format!("{HEADER},candidate[0]") } else { HEADER.to_string() }];
        for (k, (pick, noise)) in picks.into_iter().enumerate() {
            let row = &rows[k % rows.len()];
            let row = if candidates { format!("{row},0.4") } else { row.clone() };
            lines.push(match pick {
                0 => continue,
                1 => format!("{row},{noise}"),
                2 => noise,
                3 => format!("# {noise}"),
                4 => String::new(),
                5 if candidates => format!("{row},2.5"),
                _ => row,
            });
        }
        let mut input = lines.join("\n");
        if newline {
            input.push('\n');
        }
        let mut one = Vec::new();
        let one_result = threaded(kind, &input, capacity, StreamThreads::One, &mut one);
        let mut two = Vec::new();
        let two_result = threaded(kind, &input, capacity, StreamThreads::Two, &mut two);
        prop_assert_eq!(&one_result, &two_result);
        prop_assert!(one == two, "the outputs differ ({} and {} bytes)", one.len(), two.len());
        if kind == 3 {
            prop_assert!(one.is_empty() && one_result.unwrap_err().contains("no [shield]"));
        } else {
            let stats = one_result.unwrap();
            prop_assert_eq!(String::from_utf8(one).unwrap().lines().count() as u64, stats.records + stats.errors);
        }
    }
}
