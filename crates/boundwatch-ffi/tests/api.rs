//! The interface's contract: no allocation in the step, the record's JSON and a data row;
//! status codes and messages for NULL arguments, records that do not fit, small buffers, calls
//! out of order, a gain for another plant, bad files; the system from memory is the system
//! from its files.

mod common;

use boundwatch_ffi::*;
use common::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::{c_char, CStr};
use std::ptr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Counts the allocations of the thread that set `COUNTING` (the test harness's threads
/// allocate meanwhile).
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static COUNTING: AtomicBool = AtomicBool::new(false);

thread_local! {
    static COUNTED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) && COUNTED.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) && COUNTED.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<T>(f: impl FnOnce() -> T) -> (T, usize) {
    COUNTED.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    let value = f();
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTED.with(|c| c.set(false));
    (value, after - before)
}

#[test]
fn rows_updates_and_json_lines_allocate_nothing() {
    let handles = Handles::load("acc.toml");
    let mut record = bound_record(handles.runtime);
    let mut rows = ptr::null_mut();
    assert_eq!(bw_rows_new(handles.runtime, &mut rows), bw_status::BW_OK);
    let mut capacity = 0;
    assert_eq!(bw_runtime_json_capacity(handles.runtime, &mut capacity), bw_status::BW_OK);
    let mut buf = vec![0 as c_char; capacity + 1];
    let input = [vec![ACC_CANDIDATE_HEADER.to_string()], acc_rows(300, 9, true)].concat();
    let mut records = 0;
    for (i, line) in input.iter().enumerate() {
        let mut row = std::mem::MaybeUninit::<bw_row>::uninit();
        let (status, allocations) = counted(|| bw_rows_line(rows, line.as_ptr().cast(), line.len(), row.as_mut_ptr()));
        assert_eq!(status, bw_status::BW_OK);
        let row = unsafe { row.assume_init() };
        if i == 0 {
            assert_eq!(row.kind, bw_line::BW_LINE_HEADER);
            continue;
        }
        assert_eq!(row.kind, bw_line::BW_LINE_DATA);
        assert_eq!(allocations, 0, "bw_rows_line allocated on line {}", i + 1);
        let (update, update_allocations) =
            counted(|| bw_runtime_update(handles.runtime, row.t, row.y, row.u, row.candidate, &mut record.record));
        let mut len = 0;
        let (json, json_allocations) = counted(|| {
            bw_runtime_record_json(handles.runtime, row.t_text, row.t_len, buf.as_mut_ptr(), buf.len(), &mut len)
        });
        assert_eq!((update, json), (bw_status::BW_OK, bw_status::BW_OK), "{}", last_error());
        assert!(record.record.shield_decided);
        assert_eq!(update_allocations, 0, "bw_runtime_update allocated on line {}", i + 1);
        assert_eq!(json_allocations, 0, "bw_runtime_record_json allocated on line {}", i + 1);
        records += 1;
    }
    assert_eq!(records, 300);
    bw_rows_free(rows);
}

fn runtime_message(runtime: *const bw_runtime) -> String {
    unsafe { CStr::from_ptr(bw_runtime_error(runtime)) }.to_str().unwrap().to_string()
}

#[test]
fn null_arguments_are_refused_with_their_name() {
    let mut system = ptr::null_mut();
    assert_eq!(bw_system_load(ptr::null(), ptr::null(), &mut system), bw_status::BW_ERR_NULL);
    assert_eq!(last_error(), "path: is NULL");
    let path = c_path(&example("acc.toml"));
    assert_eq!(bw_system_load(path.as_ptr(), ptr::null(), ptr::null_mut()), bw_status::BW_ERR_NULL);
    assert_eq!(last_error(), "out: is NULL");
    let handles = Handles::load("acc.toml");
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let status = bw_runtime_update(handles.runtime, 0.0, y.as_ptr(), ptr::null(), ptr::null(), ptr::null_mut());
    assert_eq!(status, bw_status::BW_ERR_NULL);
    assert_eq!(runtime_message(handles.runtime), "record: is NULL");
    let mut record = bound_record(handles.runtime);
    let status = bw_runtime_update(handles.runtime, 0.0, ptr::null(), ptr::null(), ptr::null(), &mut record.record);
    assert_eq!(status, bw_status::BW_ERR_NULL);
    assert_eq!(runtime_message(handles.runtime), "y: is NULL");
    assert_eq!(
        bw_runtime_update(ptr::null_mut(), 0.0, y.as_ptr(), ptr::null(), ptr::null(), &mut record.record),
        bw_status::BW_ERR_NULL
    );
    assert_eq!(last_error(), "runtime: is NULL");
    // the freeing functions ignore NULL
    bw_runtime_free(ptr::null_mut());
    bw_gain_free(ptr::null_mut());
    bw_system_free(ptr::null_mut());
    bw_rows_free(ptr::null_mut());
}

#[test]
fn a_record_that_does_not_fit_is_refused_before_anything_changes() {
    let handles = Handles::load("acc.toml");
    let dims = handles.dims();
    assert_eq!((dims.states, dims.outputs, dims.inputs, dims.commands), (6, 6, 2, 1));
    assert!(dims.bank && dims.shield);
    let mut record = bound_record(handles.runtime);
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    record.record.states = 5;
    let status = bw_runtime_update(handles.runtime, 0.0, y.as_ptr(), ptr::null(), ptr::null(), &mut record.record);
    assert_eq!(status, bw_status::BW_ERR_BUFFER);
    assert_eq!(runtime_message(handles.runtime), "record.states: capacity 5, the runtime needs 6");
    record.record.states = 6;
    let suspects = record.record.suspects;
    record.record.suspects = ptr::null_mut();
    let status = bw_runtime_update(handles.runtime, 0.0, y.as_ptr(), ptr::null(), ptr::null(), &mut record.record);
    assert_eq!(status, bw_status::BW_ERR_NULL);
    assert_eq!(runtime_message(handles.runtime), "record.suspects: is NULL");
    record.record.suspects = suspects;
    // nothing was accepted: no JSON yet, and a later time is still the first sample (k = 0)
    let mut len = 0;
    let mut buf = [0 as c_char; 16];
    let status = bw_runtime_record_json(handles.runtime, ptr::null(), 0, buf.as_mut_ptr(), buf.len(), &mut len);
    assert_eq!(status, bw_status::BW_ERR_STATE);
    let status = bw_runtime_update(handles.runtime, 7.0, y.as_ptr(), ptr::null(), ptr::null(), &mut record.record);
    assert_eq!(status, bw_status::BW_OK, "{}", last_error());
    assert_eq!((record.record.index, record.record.t), (0, 7.0));
    // a small buffer says the length it needs
    let status = bw_runtime_record_json(handles.runtime, c"7".as_ptr(), 1, buf.as_mut_ptr(), buf.len(), &mut len);
    assert_eq!(status, bw_status::BW_ERR_BUFFER);
    let mut line = vec![0 as c_char; len + 1];
    let mut written = 0;
    let status = bw_runtime_record_json(handles.runtime, c"7".as_ptr(), 1, line.as_mut_ptr(), line.len(), &mut written);
    assert_eq!((status, written), (bw_status::BW_OK, len));
    let text = unsafe { CStr::from_ptr(line.as_ptr()) }.to_str().unwrap();
    assert!(text.starts_with("{\"t\":7,\"index\":0,\"x_lower\":[") && text.ends_with("}\n"), "{text}");
    // a storage block that is too small or misaligned
    let mut bytes = 0;
    assert_eq!(bw_record_storage(handles.runtime, &mut bytes), bw_status::BW_OK);
    let mut storage = vec![0u64; bytes / 8 + 2];
    let mut other = record.record;
    let base = storage.as_mut_ptr().cast::<u8>();
    assert_eq!(bw_record_bind(handles.runtime, &mut other, base.cast(), bytes - 1), bw_status::BW_ERR_BUFFER);
    let odd = unsafe { base.add(1) }.cast();
    assert_eq!(bw_record_bind(handles.runtime, &mut other, odd, bytes), bw_status::BW_ERR_INVALID);
    assert_eq!(last_error(), "storage: is not 8-byte aligned");
}

#[test]
fn samples_against_the_rules_give_the_cli_error_text() {
    let handles = Handles::load("acc.toml");
    let mut record = bound_record(handles.runtime);
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let update = |t: f64, y: &[f64], u: *const f64, c: *const f64, r: &mut bw_record| {
        bw_runtime_update(handles.runtime, t, y.as_ptr(), u, c, r)
    };
    assert_eq!(update(0.0, &y, ptr::null(), ptr::null(), &mut record.record), bw_status::BW_OK);
    assert_eq!(update(0.0, &y, ptr::null(), ptr::null(), &mut record.record), bw_status::BW_ERR_INVALID);
    assert_eq!(runtime_message(handles.runtime), "time 0 does not increase: it repeats the previous sample");
    let u = [30.0, 1.5];
    assert_eq!(update(0.1, &y, u.as_ptr(), ptr::null(), &mut record.record), bw_status::BW_ERR_INVALID);
    assert_eq!(runtime_message(handles.runtime), "u[1]: = 1.5 lies outside its bounds [1.4, 1.4]");
    let candidate = [2.5];
    assert_eq!(update(0.1, &y, ptr::null(), candidate.as_ptr(), &mut record.record), bw_status::BW_ERR_INVALID);
    assert!(runtime_message(handles.runtime).starts_with("candidate[0]: = 2.5 lies outside the actuator range"));
    let bad = [f64::NAN, 20.0, 0.0, 10.0, 20.0, 0.0];
    assert_eq!(update(0.1, &bad, ptr::null(), ptr::null(), &mut record.record), bw_status::BW_ERR_INVALID);
    assert_eq!(runtime_message(handles.runtime), "y[0]: must be finite, got NaN");
    // the record still holds the accepted sample
    assert_eq!((record.record.t, record.record.index), (0.0, 0));
}

#[test]
fn a_gain_for_another_plant_and_a_bad_gain_are_refused() {
    let acc = Handles::load("acc.toml");
    let numerical = Handles::load("numerical.toml");
    let mut runtime = ptr::null_mut();
    assert_eq!(bw_runtime_new(numerical.system, acc.gain, &mut runtime), bw_status::BW_ERR_INVALID);
    assert!(last_error().starts_with("gain: was verified for another model"), "{}", last_error());
    assert!(runtime.is_null());
    // L copied out and verified again gives a gain the runtime takes
    let mut info = bw_gain_summary::default();
    assert_eq!(bw_gain_info(acc.gain, &mut info), bw_status::BW_OK);
    assert_eq!((info.states, info.outputs), (6, 6));
    assert!(info.spectral_radius < 1.0 && info.min_ao >= -1e-9);
    let mut l = vec![0.0; 36];
    assert_eq!(bw_gain_matrix(acc.gain, l.as_mut_ptr(), 35), bw_status::BW_ERR_BUFFER);
    assert_eq!(bw_gain_matrix(acc.gain, l.as_mut_ptr(), 36), bw_status::BW_OK);
    let mut gain = ptr::null_mut();
    assert_eq!(bw_gain_verify(acc.system, l.as_ptr(), 6, 6, &mut gain), bw_status::BW_OK, "{}", last_error());
    assert_eq!(bw_runtime_new(acc.system, gain, &mut runtime), bw_status::BW_OK);
    bw_runtime_free(runtime);
    bw_gain_free(gain);
    // a wrong size, and L = 0 (A − L C = A is not stable for the ACC's positions)
    let mut gain = ptr::null_mut();
    assert_eq!(bw_gain_verify(acc.system, l.as_ptr(), 6, 5, &mut gain), bw_status::BW_ERR_INVALID);
    assert!(last_error().contains("must be 6×6"), "{}", last_error());
    let zero = vec![0.0; 36];
    assert_eq!(bw_gain_verify(acc.system, zero.as_ptr(), 6, 6, &mut gain), bw_status::BW_ERR_DESIGN);
    assert!(gain.is_null());
}

#[test]
fn files_that_cannot_be_read_name_themselves() {
    let mut system = ptr::null_mut();
    let missing = c"/nonexistent/acc.toml";
    assert_eq!(bw_system_load(missing.as_ptr(), ptr::null(), &mut system), bw_status::BW_ERR_IO);
    assert!(last_error().starts_with("/nonexistent/acc.toml: "), "{}", last_error());
    let bad = c"[plant]\nA = 1\n";
    let status = bw_system_from_memory(bad.as_ptr(), bad.count_bytes(), ptr::null(), 0, ptr::null(), &mut system);
    assert!(matches!(status, bw_status::BW_ERR_PARSE | bw_status::BW_ERR_INVALID), "{status:?}");
    assert!(last_error().starts_with("system file"), "{}", last_error());
    let text = std::fs::read(example("acc.toml")).unwrap();
    let net = std::fs::read(example("acc_controller.onnx")).unwrap();
    let status = bw_system_from_memory(
        text.as_ptr().cast(),
        text.len(),
        net.as_ptr(),
        net.len(),
        c"tflite".as_ptr(),
        &mut system,
    );
    assert_eq!(status, bw_status::BW_ERR_INVALID);
    assert_eq!(last_error(), "network_format: 'tflite' is not a network format (onnx, json, nnet)");
    assert!(system.is_null());
}

#[test]
fn a_system_from_memory_monitors_as_the_system_from_its_files() {
    let text = std::fs::read(example("acc.toml")).unwrap();
    let toml = std::str::from_utf8(&text).unwrap();
    let file = toml.lines().find_map(|l| l.trim().strip_prefix("file = \"")).and_then(|l| l.split('"').next()).unwrap();
    let net = std::fs::read(example(file)).unwrap();
    let format = if file.ends_with(".onnx") { c"onnx" } else { c"json" };
    let mut system = ptr::null_mut();
    let status =
        bw_system_from_memory(text.as_ptr().cast(), text.len(), net.as_ptr(), net.len(), format.as_ptr(), &mut system);
    assert_eq!(status, bw_status::BW_OK, "{}", last_error());
    let memory = Handles::with_system(system);
    let files = Handles::load("acc.toml");
    let input = format!("{ACC_HEADER}\n{}\n", acc_rows(120, 4, false).join("\n"));
    let (from_memory, _) = ffi_monitor(memory.runtime, input.as_bytes());
    let (from_files, _) = ffi_monitor(files.runtime, input.as_bytes());
    assert_eq!(from_memory.lines().count(), 120);
    assert_eq!(from_memory, from_files);
}

#[test]
fn the_version_is_the_crates() {
    let version = unsafe { CStr::from_ptr(bw_version()) }.to_str().unwrap();
    assert_eq!(version, env!("CARGO_PKG_VERSION"));
}
