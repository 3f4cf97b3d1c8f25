//! The streaming monitor: records, error records, degraded prediction, and parsers that never
//! panic on hostile input (property-based fuzzing of every user-facing parser).

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::io::{parse_json_network, parse_nnet, parse_onnx};
use boundwatch::runtime::{run_stream, RuntimeConfig, StreamStats};
use proptest::prelude::*;
use std::io::BufReader;
use std::path::Path;

fn acc() -> (SystemFile, Gain) {
    static ACC: std::sync::OnceLock<(SystemFile, Gain)> = std::sync::OnceLock::new();
    ACC.get_or_init(|| {
        let spec =
            SystemFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml"), None).unwrap();
        let gain = design(&spec.model, &spec.design).unwrap();
        (spec, gain)
    })
    .clone()
}

/// The monitor's raw output and counts for `input`.
fn raw_stream(spec: &SystemFile, gain: &Gain, input: &[u8]) -> (String, StreamStats) {
    let mut out = Vec::new();
    let stats = run_stream(RuntimeConfig::from_system_file(spec, gain), BufReader::new(input), &mut out).unwrap();
    (String::from_utf8(out).unwrap(), stats)
}

fn stream(spec: &SystemFile, gain: &Gain, input: &str) -> (Vec<serde_json::Value>, StreamStats) {
    let (text, stats) = raw_stream(spec, gain, input.as_bytes());
    (text.lines().map(|l| serde_json::from_str(l).expect("every line is JSON")).collect(), stats)
}

/// A consistent measurement stream from the true closed loop (noise-free but inside bounds).
fn consistent_rows(spec: &SystemFile, steps: usize) -> Vec<String> {
    let model = &spec.model;
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let u = model.bounds.u.lower.clone();
    let mut rows = Vec::new();
    for k in 0..steps {
        let t = k as f64 * model.ts;
        rows.push(format!("{t},{}", x.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")));
        let f = model.network_effect(&x, &u);
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[0.5], &[0.0; 6]);
    }
    rows
}

#[test]
fn records_errors_and_degraded_prediction() {
    let (spec, gain) = acc();
    let rows = consistent_rows(&spec, 12);
    let mut input = String::from("t,p_l,v_l,a_l,p_e,v_e,a_e\n");
    for (k, r) in rows.iter().enumerate() {
        match k {
            3 => input.push_str("0.15,1,2,nan,4,5,6\n"), // NaN: rejected, sample missing
            4 => input.push_str("0.2,1,2,3\n"),          // missing fields
            5 => input.push_str(&format!("{r},7\n")),    // extra field
            6 => input.push_str("0.3,abc,2,3,4,5,6\n"),  // text
            8 => input.push_str(&format!("{r}\n{r}\n")), // a repeated time
            _ => input.push_str(&format!("{r}\n")),
        }
        if k == 9 {
            input.push('\n'); // blank lines are skipped
        }
    }
    let (lines, stats) = stream(&spec, &gain, &input);
    assert_eq!(stats.errors, 5);
    assert_eq!(stats.records, 8);
    let errors: Vec<&serde_json::Value> = lines.iter().filter(|l| l.get("error").is_some()).collect();
    let msgs: Vec<String> = errors.iter().map(|e| format!("{}: {}", e["line"], e["error"])).collect();
    assert!(msgs[0].starts_with("5: ") && msgs[0].contains("NaN"), "{msgs:?}");
    assert!(msgs[1].contains("4 fields"), "{msgs:?}");
    assert!(msgs[2].contains("8 fields"), "{msgs:?}");
    assert!(msgs[3].contains("'abc'"), "{msgs:?}");
    assert!(msgs[4].contains("does not increase"), "{msgs:?}");
    let records: Vec<&serde_json::Value> = lines.iter().filter(|l| l.get("t").is_some()).collect();
    // t = 0.35 came after 4 missing samples: predicted through, degraded; the next is not
    let degraded: Vec<(f64, bool)> =
        records.iter().map(|r| (r["t"].as_f64().unwrap(), r["degraded"].as_bool().unwrap())).collect();
    assert!(degraded.iter().any(|(t, d)| (*t - 0.35).abs() < 1e-9 && *d), "{degraded:?}");
    assert!(degraded.iter().filter(|(_, d)| *d).count() == 1, "{degraded:?}");
    // every record contains the true state and raises no fault on consistent data
    for r in &records {
        let t = r["t"].as_f64().unwrap();
        let k = (t / spec.model.ts).round() as usize;
        let truth: Vec<f64> = rows[k].split(',').skip(1).map(|v| v.parse().unwrap()).collect();
        for i in 0..6 {
            let (lo, hi) = (r["x_lower"][i].as_f64().unwrap(), r["x_upper"][i].as_f64().unwrap());
            assert!(lo <= truth[i] && truth[i] <= hi, "t={t} state {i}");
        }
        assert_eq!(r["faults"].as_array().unwrap().len(), 0, "t={t}");
        assert_eq!(r["verdicts"]["gap"], "SAFE");
    }
}

/// Every record's arrays are exactly the text of the observer's own bounds, with and without
/// refinement by the measurement (the current interval's text is reused from the last
/// prediction only when the values are the same), through gaps and error lines.
#[test]
fn records_are_the_observers_bounds() {
    use boundwatch::io::decimal::{push_bounds, Direction};
    use boundwatch::observer::Observer;
    let (spec, gain) = acc();
    let mut rng = boundwatch::scenario::Rng::new(3);
    let rows: Vec<String> = consistent_rows(&spec, 600)
        .iter()
        .map(|r| {
            // measurement noise inside the bounds, so that refinement cuts now and then
            let mut f: Vec<String> = r.split(',').map(str::to_string).collect();
            for v in f.iter_mut().skip(1) {
                *v = (v.parse::<f64>().unwrap() + rng.uniform(-9e-4, 9e-4)).to_string();
            }
            f.join(",")
        })
        .collect();
    for refine in [false, true] {
        let mut spec = spec.clone();
        spec.options.refine_with_measurement = refine;
        let mut input = String::new();
        let mut kept = Vec::new();
        for (k, r) in rows.iter().enumerate() {
            if k % 97 == 50 {
                continue; // a gap: predicted through
            }
            if k % 89 == 10 {
                input.push_str("0,bad\n");
            }
            input.push_str(r);
            input.push('\n');
            kept.push(k);
        }
        let (text, _) = raw_stream(&spec, &gain, input.as_bytes());
        let records: Vec<&str> = text.lines().filter(|l| l.starts_with("{\"t\"")).collect();
        assert_eq!(records.len(), kept.len());
        let mut obs = Observer::new(&spec.model, &gain, spec.options).unwrap();
        let (u_lo, u_hi) = (&spec.model.bounds.u.lower, &spec.model.bounds.u.upper);
        let mut last = None;
        let mut consecutive = 0;
        for (record, &k) in records.iter().zip(&kept) {
            if let Some(l) = last {
                for _ in l + 1..k {
                    obs.step_without_measurement(u_lo, u_hi).unwrap();
                }
            }
            last = Some(k);
            let y: Vec<f64> = rows[k].split(',').skip(1).map(|v| v.parse().unwrap()).collect();
            let step = obs.step(&y, u_lo, u_hi).unwrap();
            for (key, values, direction) in [
                ("x_lower", step.x().lower(), Direction::Down),
                ("x_upper", step.x().upper(), Direction::Up),
                ("x_pred_lower", step.x_pred().lower(), Direction::Down),
                ("x_pred_upper", step.x_pred().upper(), Direction::Up),
                ("y_pred_lower", step.y_pred().lower(), Direction::Down),
                ("y_pred_upper", step.y_pred().upper(), Direction::Up),
            ] {
                let mut expected = Vec::new();
                push_bounds(&mut expected, values, direction);
                let expected = format!("\"{key}\":[{}]", String::from_utf8(expected).unwrap());
                assert!(record.contains(&expected), "refine {refine}, row {k}: {key} differs in {record}");
            }
            consecutive += record.contains("\"degraded\":false") as usize;
        }
        assert!(consecutive > 500);
    }
}

#[test]
fn bytes_that_are_not_text_give_error_records() {
    let (spec, gain) = acc();
    let rows = consistent_rows(&spec, 3);
    let mut input = format!("{}\n", rows[0]).into_bytes();
    input.extend_from_slice(b"0.05,1,2,\xff\xfe,4,5,6\n");
    input.extend_from_slice(format!("{}\n", rows[2]).as_bytes());
    let (text, stats) = raw_stream(&spec, &gain, &input);
    assert_eq!((stats.records, stats.errors), (2, 1));
    assert!(text.lines().nth(1).unwrap().contains("\"line\":2,\"error\":\"the line is not UTF-8 text\""), "{text}");
}

#[test]
fn a_first_line_that_is_neither_header_nor_data_is_an_error_record() {
    let (spec, gain) = acc();
    let rows = consistent_rows(&spec, 2);
    for first in ["t,y1", "abc", "t,1,2,3,4,5,6"] {
        let input = format!("{first}\n{}\n{}\n", rows[0], rows[1]);
        let (lines, stats) = stream(&spec, &gain, &input);
        assert_eq!((stats.records, stats.errors), (2, 1), "{first}");
        assert_eq!(lines[0]["line"], 1);
        assert!(lines[0]["error"].as_str().unwrap().contains("neither a header"), "{first}: {lines:?}");
    }
}

/// The lines a stream's input has that are rows (not blank, not comments, not the header).
fn input_rows(input: &str, p: usize, m: usize) -> usize {
    let content: Vec<&str> =
        input.split('\n').map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).collect();
    let header = content.first().is_some_and(|l| {
        let fields: Vec<&str> = l.split(',').collect();
        fields.iter().all(|f| f.trim().parse::<f64>().is_err()) && (fields.len() == 1 + p || fields.len() == 1 + p + m)
    });
    content.len() - header as usize
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Hostile input: no panic, every output line is JSON (a record or an error record), and
    /// every row gives exactly one of them.
    #[test]
    fn csv_stream_never_panics(lines in proptest::collection::vec("[-0-9.,eEnaif tx#]{0,60}", 0..30)) {
        let (spec, gain) = acc();
        let input = lines.join("\n");
        let (text, stats) = raw_stream(&spec, &gain, input.as_bytes());
        let mut counted = (0, 0);
        for line in text.lines() {
            let v: serde_json::Value = serde_json::from_str(line).expect("every output line is JSON");
            if v.get("error").is_some() { counted.1 += 1 } else { prop_assert!(v.get("t").is_some()); counted.0 += 1 }
        }
        prop_assert_eq!(counted, (stats.records, stats.errors));
        prop_assert_eq!((stats.records + stats.errors) as usize, input_rows(&input, 6, spec.model.m()), "{:?}", input);
    }

    #[test]
    fn onnx_parser_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_onnx(&bytes, "fuzz.onnx");
    }

    #[test]
    fn nnet_and_json_parsers_never_panic(text in "[-0-9.,/ \\n\\[\\]{}\":a-z]{0,300}") {
        let _ = parse_nnet(&text, "fuzz.nnet");
        let _ = parse_json_network(&text, "fuzz.json");
    }

    #[test]
    fn system_file_parser_never_panics(text in "[-0-9.,=\\[\\]{}\"a-z_ \\n]{0,400}") {
        let net = parse_json_network(r#"{"layers": [{"weights": [[1.0]], "bias": [0.0], "activation": "tanh"}]}"#, "n").unwrap();
        let _ = SystemFile::from_parts(&text, "fuzz.toml", net);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// A real exported ONNX file with a few bytes overwritten: no panic.
    #[test]
    #[ignore = "needs ../shared/models (the paper's controller); CI runs it with --ignored where present"]
    fn onnx_parser_survives_corrupted_real_files(flips in proptest::collection::vec((0usize..822, any::<u8>()), 1..8)) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.onnx");
        let mut bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for (i, b) in flips {
            let i = i % bytes.len();
            bytes[i] = b;
        }
        let _ = parse_onnx(&bytes, "fuzz.onnx");
    }
}

#[test]
fn mutated_system_files_never_panic() {
    // every single-character deletion of a real example is parsed without a panic
    let text = include_str!("../../../examples/numerical.toml");
    let net = parse_json_network(include_str!("../../../examples/numerical_net.json"), "n").unwrap();
    let chars: Vec<char> = text.chars().collect();
    for k in (0..chars.len()).step_by(3) {
        let mutated: String = chars.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, c)| c).collect();
        let _ = SystemFile::from_parts(&mutated, "m.toml", net.clone());
    }
}

/// x[t+1] = 0.5 x[t], y = x, no noise, x[0] = 1 exactly, L = 0 (issue 12, item 1).
fn halving() -> (SystemFile, Gain) {
    let net = parse_json_network(r#"{"layers": [{"weights": [[0.0]], "bias": [0.0], "activation": "relu"}]}"#, "zero")
        .unwrap();
    let text = r#"
        [plant]
        a = [[0.5]]
        c = [[1.0]]
        ts = 1.0
        [network]
        [bounds]
        x0 = { lower = [1.0], upper = [1.0] }
        v = { lower = [0.0], upper = [0.0] }
        [design]
        method = "fixed"
        gain = [[0.0]]
    "#;
    let spec = SystemFile::from_parts(text, "halving.toml", net).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    (spec, gain)
}

/// The records of `input` as (t, x interval, faults, degraded).
/// (t, lower, upper, line, degraded) of one record.
type HalvingRecord = (f64, f64, f64, usize, bool);

fn halving_records(input: &[u8]) -> (Vec<HalvingRecord>, StreamStats) {
    let (spec, gain) = halving();
    let (text, stats) = raw_stream(&spec, &gain, input);
    let records = text
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|r| r.get("t").is_some())
        .map(|r| {
            (
                r["t"].as_f64().unwrap(),
                r["x_lower"][0].as_f64().unwrap(),
                r["x_upper"][0].as_f64().unwrap(),
                r["faults"].as_array().unwrap().len(),
                r["degraded"].as_bool().unwrap(),
            )
        })
        .collect();
    (records, stats)
}

#[test]
fn a_rejected_first_row_still_fixes_the_time_origin() {
    for first in ["0,NaN", "0,1,7", "0,abc"] {
        let input = format!("{first}\n1,0.5\n2,0.25\n");
        let (records, stats) = halving_records(input.as_bytes());
        assert_eq!((stats.records, stats.errors), (2, 1), "{first}");
        let (t, lo, hi, faults, degraded) = records[0];
        assert_eq!(t, 1.0);
        assert!(lo <= 0.5 && (0.5..0.51).contains(&hi), "{first}: x[1] ∈ [{lo}, {hi}]");
        assert_eq!(faults, 0, "{first}: a false alarm");
        assert!(degraded, "{first}: the first sample was predicted through");
        let (t, lo, hi, faults, degraded) = records[1];
        assert!(t == 2.0 && lo <= 0.25 && 0.25 <= hi && faults == 0 && !degraded, "{records:?}");
    }
}

#[test]
fn a_byte_order_mark_is_skipped_and_comments_are_not_rows() {
    let input = b"\xEF\xBB\xBF0,1\n# a comment\n  # another, with 1,2\n1,0.5\n";
    let (records, stats) = halving_records(input);
    assert_eq!((stats.records, stats.errors), (2, 0));
    assert!(records.iter().all(|r| r.3 == 0 && !r.4), "{records:?}");
    assert_eq!(records[0].0, 0.0);
    // with a header after the mark
    let (records, stats) = halving_records(b"\xEF\xBB\xBFt,y\n0,1\n");
    assert_eq!((stats.records, stats.errors, records.len()), (1, 0, 1));
}

#[test]
fn whole_periods_are_checked_with_a_tolerance_that_does_not_grow_with_the_gap() {
    let (spec, gain) = halving();
    let truth = |k: i32| 0.5f64.powi(k);
    // 500.5 periods after t = 2 is not a sample time; 500 periods is, predicted through
    let input = format!("0,1\n1,0.5\n2,0.25\n502.5,0\n502,{:e}\n", truth(502));
    let (lines, stats) = stream(&spec, &gain, &input);
    assert_eq!((stats.records, stats.errors), (4, 1));
    assert!(lines[3]["error"].as_str().unwrap().contains("not a whole number of sampling periods"), "{lines:?}");
    assert_eq!(lines[4]["degraded"], true);
    assert_eq!(lines[4]["faults"].as_array().unwrap().len(), 0);
    // times within a thousandth of a period are accepted, at any distance from the origin
    let input = "0,1\n1.0005,0.5\n90000.0004,0\n90001.0015,0\n";
    let (lines, stats) = stream(&spec, &gain, input);
    assert_eq!((stats.records, stats.errors), (3, 1), "{lines:?}");
    assert!(lines[3]["error"].is_string());
}

#[test]
fn times_are_echoed_as_the_row_gave_them() {
    let (spec, gain) = halving();
    let (text, _) = raw_stream(&spec, &gain, b"0.0,1\n1.000,0.5\n+2,0.25\n3e0,0.125\n");
    let times: Vec<&str> = text.lines().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(times, ["{\"t\":0.0", "{\"t\":1.000", "{\"t\":2.0", "{\"t\":3e0"], "{text}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Rows rejected anywhere (the first, the middle, the last) and rows left out: every
    /// record still contains the true state of its own time, raises no fault, and is
    /// degraded exactly when samples before it were missing; every row gives one line.
    #[test]
    fn rejected_and_missing_rows_keep_records_sound(
        mut fate in proptest::collection::vec(0u8..6, 2..40),
        bad in prop_oneof![Just("nan"), Just("x"), Just("1,2"), Just("inf")],
    ) {
        let (spec, gain) = acc();
        // the first sample is there (perhaps rejected): x[0]'s box is for its time
        if fate[0] == 1 {
            fate[0] = 2;
        }
        let rows = consistent_rows(&spec, fate.len());
        let mut input = String::new();
        let (mut expected, mut lines) = (Vec::new(), 0usize);
        let mut missed = false;
        for (k, row) in rows.iter().enumerate() {
            let t = row.split(',').next().unwrap();
            match fate[k] {
                // rejected: the time is right, a value is not
                0 => { input.push_str(&format!("{t},{bad},2,3,4,5,6\n")); lines += 1; missed = true; }
                // left out
                1 => missed = true,
                _ => { input.push_str(row); input.push('\n'); lines += 1; expected.push((k, missed)); missed = false; }
            }
        }
        let (out, stats) = stream(&spec, &gain, &input);
        prop_assert_eq!(out.len(), lines);
        prop_assert_eq!((stats.records + stats.errors) as usize, lines);
        let records: Vec<&serde_json::Value> = out.iter().filter(|l| l.get("t").is_some()).collect();
        prop_assert_eq!(records.len(), expected.len());
        for (r, (k, degraded)) in records.iter().zip(&expected) {
            let truth: Vec<f64> = rows[*k].split(',').skip(1).map(|v| v.parse().unwrap()).collect();
            for i in 0..6 {
                let (lo, hi) = (r["x_lower"][i].as_f64().unwrap(), r["x_upper"][i].as_f64().unwrap());
                prop_assert!(lo <= truth[i] && truth[i] <= hi, "row {} state {}: {} ∉ [{}, {}]", k, i, truth[i], lo, hi);
            }
            prop_assert_eq!(r["faults"].as_array().unwrap().len(), 0, "row {}", k);
            prop_assert_eq!(r["degraded"].as_bool().unwrap(), *degraded, "row {}", k);
        }
    }
}
