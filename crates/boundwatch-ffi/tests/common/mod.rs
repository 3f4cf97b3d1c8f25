//! Shared by the interface's tests: the examples, a closed-loop ACC log, and the `monitor`
//! loop run through the C interface exactly as examples/c/monitor.c runs it.

#![allow(dead_code)]

use boundwatch::runtime::{run_stream_with, Runtime};
use boundwatch::scenario::Rng;
use boundwatch_ffi::*;
use std::ffi::{c_char, CStr, CString};
use std::io::BufReader;
use std::path::PathBuf;
use std::ptr;

pub fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

pub fn c_path(path: &std::path::Path) -> CString {
    CString::new(path.to_str().unwrap()).unwrap()
}

pub fn last_error() -> String {
    unsafe { CStr::from_ptr(bw_last_error()) }.to_str().unwrap().to_string()
}

/// A system, its designed gain and a runtime, released on drop.
pub struct Handles {
    pub system: *mut bw_system,
    pub gain: *mut bw_gain,
    pub runtime: *mut bw_runtime,
}

impl Handles {
    pub fn load(name: &str) -> Handles {
        let path = c_path(&example(name));
        let mut system = ptr::null_mut();
        assert_eq!(bw_system_load(path.as_ptr(), ptr::null(), &mut system), bw_status::BW_OK, "{}", last_error());
        Handles::with_system(system)
    }

    pub fn with_system(system: *mut bw_system) -> Handles {
        let mut gain = ptr::null_mut();
        assert_eq!(bw_gain_design(system, &mut gain), bw_status::BW_OK, "{}", last_error());
        let mut runtime = ptr::null_mut();
        assert_eq!(bw_runtime_new(system, gain, &mut runtime), bw_status::BW_OK, "{}", last_error());
        Handles { system, gain, runtime }
    }

    pub fn dims(&self) -> bw_dims {
        let mut dims = bw_dims::default();
        assert_eq!(bw_runtime_dims(self.runtime, &mut dims), bw_status::BW_OK);
        dims
    }
}

impl Drop for Handles {
    fn drop(&mut self) {
        bw_runtime_free(self.runtime);
        bw_gain_free(self.gain);
        bw_system_free(self.system);
    }
}

/// A record bound to heap storage of the runtime's size (u64 words: 8-byte aligned).
pub struct BoundRecord {
    pub record: bw_record,
    _storage: Vec<u64>,
}

pub fn bound_record(runtime: *const bw_runtime) -> BoundRecord {
    let mut bytes = 0;
    assert_eq!(bw_record_storage(runtime, &mut bytes), bw_status::BW_OK);
    let mut storage = vec![0u64; bytes.div_ceil(8).max(1)];
    let mut record = std::mem::MaybeUninit::<bw_record>::zeroed();
    let status = bw_record_bind(runtime, record.as_mut_ptr(), storage.as_mut_ptr().cast(), storage.len() * 8);
    assert_eq!(status, bw_status::BW_OK, "{}", last_error());
    BoundRecord { record: unsafe { record.assume_init() }, _storage: storage }
}

/// The `monitor` loop through the C interface: lines split at '\n' (a last line without one
/// counts), each read by bw_rows_line; data rows updated, their record or error written.
/// Err: the message of a header the stream cannot follow, with the output before it.
pub fn ffi_monitor(runtime: *mut bw_runtime, input: &[u8]) -> (String, Option<String>) {
    let mut rows = ptr::null_mut();
    assert_eq!(bw_rows_new(runtime, &mut rows), bw_status::BW_OK);
    let mut record = bound_record(runtime);
    let mut capacity = 0;
    assert_eq!(bw_runtime_json_capacity(runtime, &mut capacity), bw_status::BW_OK);
    let mut buf = vec![0 as c_char; capacity + 1];
    let mut out = Vec::new();
    let mut stop = None;
    let mut lines: Vec<&[u8]> = input.split(|&b| b == b'\n').collect();
    if lines.last().is_some_and(|l| l.is_empty()) {
        lines.pop();
    }
    for line in lines {
        let mut row = std::mem::MaybeUninit::<bw_row>::uninit();
        let status = bw_rows_line(rows, line.as_ptr().cast(), line.len(), row.as_mut_ptr());
        if status != bw_status::BW_OK {
            assert_eq!(status, bw_status::BW_ERR_PARSE);
            stop = Some(unsafe { CStr::from_ptr(bw_rows_error(rows)) }.to_str().unwrap().to_string());
            break;
        }
        let row = unsafe { row.assume_init() };
        let mut len = 0;
        match row.kind {
            bw_line::BW_LINE_SKIPPED | bw_line::BW_LINE_HEADER => continue,
            bw_line::BW_LINE_DATA => {
                let status = bw_runtime_update(runtime, row.t, row.y, row.u, row.candidate, &mut record.record);
                if status == bw_status::BW_OK {
                    let s =
                        bw_runtime_record_json(runtime, row.t_text, row.t_len, buf.as_mut_ptr(), buf.len(), &mut len);
                    assert_eq!(s, bw_status::BW_OK, "{}", last_error());
                } else {
                    assert_eq!(status, bw_status::BW_ERR_INVALID);
                    assert_eq!(bw_runtime_skip(runtime, row.t), bw_status::BW_OK);
                    let s = bw_error_json(row.line, bw_runtime_error(runtime), buf.as_mut_ptr(), buf.len(), &mut len);
                    assert_eq!(s, bw_status::BW_OK);
                }
            }
            bw_line::BW_LINE_REJECTED => {
                if row.has_t {
                    assert_eq!(bw_runtime_skip(runtime, row.t), bw_status::BW_OK);
                }
                let mut needed = 0;
                // the exact size is reported when the buffer is too small
                let s = bw_error_json(row.line, row.problem, ptr::null_mut(), 0, &mut needed);
                assert_eq!(s, bw_status::BW_ERR_BUFFER);
                let mut error = vec![0 as c_char; needed + 1];
                let s = bw_error_json(row.line, row.problem, error.as_mut_ptr(), error.len(), &mut len);
                assert_eq!((s, len), (bw_status::BW_OK, needed));
                out.extend(error[..len].iter().map(|&c| c as u8));
                continue;
            }
        }
        out.extend(buf[..len].iter().map(|&c| c as u8));
    }
    bw_rows_free(rows);
    (String::from_utf8(out).unwrap(), stop)
}

/// The `monitor` command's loop in the library (`run_stream_with`) on a fresh runtime of the
/// same system file and gain.
pub fn cli_monitor(handles: &Handles, spec: &boundwatch::config::SystemFile, input: &[u8]) -> (String, Option<String>) {
    let _ = handles;
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    let runtime = Runtime::from_system_file(spec, &gain).unwrap();
    let mut out = Vec::new();
    let stop = run_stream_with(runtime, BufReader::new(input), &mut out).err().map(|e| e.to_string());
    (String::from_utf8(out).unwrap(), stop)
}

/// `steps` rows of the ACC closed loop (noise inside the bounds, the network's clipped command
/// applied), `t,y…` or, with `candidates`, `t,y…,u…,candidate` (the network's clipped command,
/// sometimes pushed to an end of the actuator range).
pub fn acc_rows(steps: usize, seed: u64, candidates: bool) -> Vec<String> {
    let spec = boundwatch::config::SystemFile::load(&example("acc.toml"), None).unwrap();
    let model = &spec.model;
    let mut rng = Rng::new(seed);
    let u = model.bounds.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let mut rows = Vec::new();
    for k in 0..steps {
        let v: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-4, 9e-4)).collect();
        let y = model.output(&x, &v);
        let t = k as f64 * model.ts;
        let mut row = format!("{t:?},{}", y.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","));
        if candidates {
            let command = model.network_output(&y, &u)[0].clamp(-3.0, 2.0);
            let candidate = if rng.uniform(0.0, 1.0) < 0.2 { 2.0 } else { command };
            row.push_str(&format!(",{},{},{candidate:?}", u[0], u[1]));
        }
        rows.push(row);
        let f = model.network_effect(&y, &u);
        let lead = 0.6 * (t / 40.0 * std::f64::consts::TAU).sin();
        x = boundwatch::scenario::next_state_with_effect(model, &x, &f, &[lead], &[0.0; 6]);
    }
    rows
}

pub const ACC_HEADER: &str = "t,p_l,v_l,a_l,p_e,v_e,a_e";
pub const ACC_CANDIDATE_HEADER: &str = "t,p_l,v_l,a_l,p_e,v_e,a_e,v_set,t_gap,candidate[0]";
