//! The `monitor` loop through the C interface gives the `monitor` command's JSON lines byte for
//! byte (records, error records, header handling, candidate columns, a header the stream cannot
//! follow), and every record the interface fills holds the runtime's own values bit for bit.

mod common;

use boundwatch::config::SystemFile;
use boundwatch::monitor::Verdict;
use boundwatch::runtime::Runtime;
use boundwatch_ffi::*;
use common::*;
use proptest::prelude::*;
use std::sync::OnceLock;

fn acc_spec() -> &'static SystemFile {
    static SPEC: OnceLock<SystemFile> = OnceLock::new();
    SPEC.get_or_init(|| SystemFile::load(&example("acc.toml"), None).unwrap())
}

fn same_as_cli(name: &str, input: &str) -> (String, Option<String>) {
    let handles = Handles::load(name);
    let spec = SystemFile::load(&example(name), None).unwrap();
    let ffi = ffi_monitor(handles.runtime, input.as_bytes());
    let cli = cli_monitor(&handles, &spec, input.as_bytes());
    assert_eq!(ffi.0, cli.0, "the JSON lines differ");
    // the CLI's error is the library's Parse error: "input line N, column C ('…'): problem"
    assert_eq!(ffi.1, cli.1, "the stream's stop differs");
    ffi
}

#[test]
fn the_acc_log_gives_the_cli_records() {
    let rows = acc_rows(300, 11, false);
    let input = format!("{ACC_HEADER}\n{}\n", rows.join("\n"));
    let (text, stop) = same_as_cli("acc.toml", &input);
    assert!(stop.is_none());
    assert_eq!(text.lines().count(), 300);
    assert!(text.lines().all(|l| l.contains("\"x_tolerant_lower\"")), "the ACC example runs the bank");
}

#[test]
fn bad_rows_comments_and_a_bom_give_the_cli_error_records() {
    let rows = acc_rows(40, 3, false);
    let mut lines = vec![format!("\u{feff}# a comment first"), String::new(), ACC_HEADER.to_string()];
    for (k, row) in rows.iter().enumerate() {
        match k {
            5 => lines.push(row.replacen(",", ",NaN,", 1).replacen(",NaN,", ",nan,", 1)),
            7 => lines.push(format!("{row},1")),
            9 => lines.push(row.rsplit_once(',').unwrap().0.to_string()),
            11 => lines.push(format!("{row},30,1.5")), // u outside its bounds
            13 => lines.push(row.replacen(",", ",abc,", 1)),
            15 => {
                lines.push(row.clone());
                lines.push(row.clone()); // the same time again
            }
            17 => lines.push(format!("  {row}\r")),
            19 => lines.push(format!("0.05{}", &row[row.find(',').unwrap()..])), // not a whole period
            21 => lines.push("   # indented comment".into()),
            23 => lines.push(format!("{row},30,1.4")),
            25 => lines.push(format!("1e400{}", &row[row.find(',').unwrap()..])),
            27 => {}                             // a missing sample: the next record is degraded
            29 => lines.push("\u{ff},1".into()), // text that is not a number
            _ => lines.push(row.clone()),
        }
    }
    let input = lines.join("\n"); // no newline after the last line
    let (text, _) = same_as_cli("acc.toml", &input);
    let errors = text.lines().filter(|l| l.starts_with("{\"line\":")).count();
    assert!(errors >= 8, "{errors} error records:\n{text}");
    assert!(text.contains("\"degraded\":true"));
}

#[test]
fn candidate_columns_give_the_cli_shield_decisions() {
    let rows = acc_rows(200, 5, true);
    let input = format!("{ACC_CANDIDATE_HEADER}\n{}\n5.0,1,2\n", rows.join("\n"));
    let (text, stop) = same_as_cli("acc.toml", &input);
    assert!(stop.is_none());
    let decided = text.lines().filter(|l| l.contains("\"shield\":{")).count();
    assert_eq!(decided, 200);
    assert!(text.contains("\"accept\":false"), "some candidates are refused");
}

#[test]
fn a_header_the_runtime_cannot_follow_stops_both_alike() {
    // numerical.toml has no [shield]
    let input = "t,y1,y2,candidate[0],candidate[1]\n0,0.1,0.2,1,1\n";
    let (text, stop) = same_as_cli("numerical.toml", input);
    assert!(text.is_empty());
    assert!(stop.unwrap().contains("no [shield]"));
    // the ACC's shield decides one command
    let input = "# first\nt,p_l,v_l,a_l,p_e,v_e,a_e,candidate[0],candidate[1]\n0,50,20,0,10,20,0,0,0\n";
    let (_, stop) = same_as_cli("acc.toml", input);
    assert!(stop.unwrap().contains("input line 2"));
    // a first line neither header nor data is an error record, the stream goes on
    let input = "t,only\n0,0.1,0.2\n";
    let (text, stop) = same_as_cli("numerical.toml", input);
    assert!(stop.is_none() && text.lines().count() == 2);
}

/// Every field of a filled record against the runtime's record.
fn assert_record_matches(rec: &bw_record, record: &boundwatch::runtime::Record, dims: &bw_dims) {
    let slice = |p: *mut f64, n: usize| unsafe { std::slice::from_raw_parts(p, n) }.to_vec();
    let flags =
        |p: *mut u8, n: usize| unsafe { std::slice::from_raw_parts(p, n) }.iter().map(|&f| f == 1).collect::<Vec<_>>();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (n, p) = (dims.states, dims.outputs);
    assert_eq!(bits(&slice(rec.x_lower, n)), bits(record.x().lower()));
    assert_eq!(bits(&slice(rec.x_upper, n)), bits(record.x().upper()));
    assert_eq!(bits(&slice(rec.x_pred_lower, n)), bits(record.x_pred().lower()));
    assert_eq!(bits(&slice(rec.x_pred_upper, n)), bits(record.x_pred().upper()));
    assert_eq!(bits(&slice(rec.y_pred_lower, p)), bits(record.y_pred().lower()));
    assert_eq!(bits(&slice(rec.y_pred_upper, p)), bits(record.y_pred().upper()));
    assert_eq!(bits(&slice(rec.y_lower, p)), bits(record.y().lower()));
    assert_eq!(bits(&slice(rec.y_upper, p)), bits(record.y().upper()));
    let xt = record.x_tolerant().unwrap();
    assert_eq!(bits(&slice(rec.x_tolerant_lower, n)), bits(xt.lower()));
    assert_eq!(bits(&slice(rec.x_tolerant_upper, n)), bits(xt.upper()));
    let verdicts: Vec<u8> = unsafe { std::slice::from_raw_parts(rec.verdicts, dims.constraints) }.to_vec();
    let expected: Vec<u8> = record
        .verdicts()
        .map(|(_, v)| match v {
            Verdict::Safe => BW_SAFE,
            Verdict::Unknown => BW_UNKNOWN,
            Verdict::Unsafe => BW_UNSAFE,
        })
        .collect();
    assert_eq!(verdicts, expected);
    assert_eq!(flags(rec.alerts, dims.constraints), record.alert_flags());
    assert_eq!(flags(rec.faults, dims.units), record.fault_flags());
    assert_eq!(flags(rec.suspects, dims.units), record.suspect_flags());
    assert_eq!(flags(rec.excluded, dims.units), record.excluded_flags());
    assert_eq!((rec.t.to_bits(), rec.index, rec.missed), (record.t().to_bits(), record.index(), record.missed()));
    assert_eq!((rec.degraded, rec.unbounded), (record.degraded(), record.unbounded()));
    assert_eq!(rec.assumption_refuted, record.assumption_refuted());
    match record.shield() {
        Some(d) => {
            assert!(rec.shield_decided);
            assert_eq!((rec.shield_accept, rec.shield_certified), (d.accept, d.certified));
            assert_eq!(rec.steps_to_terminal, d.steps_to_terminal as u64);
            assert_eq!(bits(&slice(rec.shield_command, dims.commands)), bits(d.command));
        }
        None => assert!(!rec.shield_decided),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random samples (y anywhere near the log, sometimes outside the fault-free model, u
    /// given or not, a candidate or not, samples skipped): the interface accepts and refuses
    /// exactly what the runtime does, and fills the runtime's values bit for bit.
    #[test]
    fn records_hold_the_runtime_values(seed in 0u64..1_000, noise in 0.0f64..0.5, skip in 0usize..4) {
        let handles = Handles::load("acc.toml");
        let dims = handles.dims();
        let spec = acc_spec();
        let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
        let mut runtime = Runtime::from_system_file(spec, &gain).unwrap();
        let mut rec = bound_record(handles.runtime);
        let mut rng = boundwatch::scenario::Rng::new(seed);
        let rows = acc_rows(60, seed, true);
        let mut accepted = 0;
        for (k, row) in rows.iter().enumerate() {
            if skip > 0 && k % (skip + 7) == 3 {
                continue;
            }
            let v: Vec<f64> = row.split(',').map(|f| f.parse().unwrap()).collect();
            let t = v[0];
            let y: Vec<f64> = v[1..7].iter().map(|y| y + rng.uniform(-noise, noise) * noise).collect();
            let u = (rng.uniform(0.0, 1.0) < 0.5).then(|| v[7..9].to_vec());
            // a candidate sometimes outside the actuator range [-3, 2]: refused by both
            let candidate = (rng.uniform(0.0, 1.0) < 0.7).then(|| vec![rng.uniform(-3.5, 2.5)]);
            let expected = match &candidate {
                Some(c) => runtime.update_shielded(t, &y, u.as_deref(), c).map(|_| ()),
                None => runtime.update(t, &y, u.as_deref()).map(|_| ()),
            };
            let status = bw_runtime_update(
                handles.runtime,
                t,
                y.as_ptr(),
                u.as_ref().map_or(std::ptr::null(), |u| u.as_ptr()),
                candidate.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
                &mut rec.record,
            );
            match expected {
                Ok(()) => {
                    prop_assert_eq!(status, bw_status::BW_OK, "{}", last_error());
                    assert_record_matches(&rec.record, runtime.record(), &dims);
                    accepted += 1;
                }
                Err(e) => {
                    prop_assert_eq!(status, bw_status::BW_ERR_INVALID);
                    let message = unsafe { std::ffi::CStr::from_ptr(bw_runtime_error(handles.runtime)) };
                    prop_assert_eq!(message.to_str().unwrap(), boundwatch::runtime::row_problem(e));
                    runtime.skip(t);
                    bw_runtime_skip(handles.runtime, t);
                }
            }
        }
        prop_assert!(accepted >= 20, "only {} samples accepted", accepted);
    }
}
