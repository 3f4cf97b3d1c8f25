//! `bw_runtime`: the run-time monitor, one sample per `bw_runtime_update`.

use crate::guard::{bw_status, call, call_on, give, slice_arg, Failure, Handle, Outcome};
use crate::record::{bw_dims, bw_record, check_record, dims_of, fill};
use crate::system::{bw_gain, bw_system, free_handle, gain_arg, out_arg, system_arg};
use boundwatch::io::decimal::MAX_LEN;
use boundwatch::runtime::jsonl::JsonLines;
use boundwatch::runtime::{row_problem, Runtime};
use std::ffi::{c_char, CString};

/// The run-time monitor of one stream. Used by one thread at a time (it may move between
/// threads).
pub struct bw_runtime {
    pub(crate) runtime: Runtime,
    dims: bw_dims,
    writer: JsonLines,
    /// The last JSON line written (its capacity kept: no allocation per record).
    json: Vec<u8>,
    /// The bound `bw_runtime_json_capacity` reports.
    json_capacity: usize,
    /// A record has been accepted since the runtime was built.
    has_record: bool,
    error: CString,
    poisoned: bool,
}

impl Handle for bw_runtime {
    fn error_slot(&mut self) -> &mut CString {
        &mut self.error
    }
    fn poisoned(&mut self) -> &mut bool {
        &mut self.poisoned
    }
}

pub(crate) fn runtime_ref<'a>(runtime: *const bw_runtime) -> Outcome<&'a bw_runtime> {
    // SAFETY: NULL or a runtime from this library, not yet freed
    let rt = unsafe { runtime.as_ref() }.ok_or_else(|| Failure::null("runtime"))?;
    if rt.poisoned {
        return Err(Failure::new(bw_status::BW_ERR_PANIC, "runtime: unusable after an internal error (free it)"));
    }
    Ok(rt)
}

/// An upper bound on the length of one record's JSON line: the fixed keys, `MAX_LEN` and a comma
/// per number, and the quoted names (a name's character escaped takes at most 6 bytes), with the
/// bank's `hypotheses` too.
fn json_capacity(runtime: &Runtime, dims: &bw_dims) -> usize {
    let record = runtime.record();
    let quoted = |name: &String| 6 * name.len() + 4;
    let bank = usize::from(dims.bank);
    let numbers = dims.states * (4 + 2 * bank) + dims.outputs * 2 + dims.commands + 2;
    let constraints: usize = record.constraint_names().iter().map(|n| 2 * quoted(n) + 16).sum();
    let units: usize = record.fault_names().iter().map(|n| (1 + 2 * bank) * quoted(n)).sum();
    // with the bank, per hypothesis: its interval, the names it ignores, the keys and `since`
    let hypotheses: usize = record
        .hypotheses()
        .map(|h| (MAX_LEN + 1) * 2 * dims.states + h.ignores.iter().map(quoted).sum::<usize>() + 96)
        .sum();
    512 + (MAX_LEN + 1) * numbers + constraints + units + hypotheses
}

/// Builds the monitor of `system` with `gain` (verified for that system): nominal, the bank of
/// observers when the file has `[faults]`, the shield when it has `[shield]`. The system and
/// the gain may be released afterwards. On success `*out` is a new runtime, to be released with
/// `bw_runtime_free`. Allocates (once); updates do not.
#[no_mangle]
pub extern "C" fn bw_runtime_new(
    system: *const bw_system,
    gain: *const bw_gain,
    out: *mut *mut bw_runtime,
) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let spec = &system_arg(system)?.spec;
        let gain = gain_arg(gain)?;
        gain.gain.check_model(&spec.model)?;
        let runtime = Runtime::from_system_file(spec, &gain.gain)?;
        let dims = dims_of(&runtime);
        let capacity = json_capacity(&runtime, &dims);
        let json = Vec::with_capacity(capacity);
        give(
            out,
            bw_runtime {
                writer: JsonLines::new(&runtime),
                runtime,
                dims,
                json,
                json_capacity: capacity,
                has_record: false,
                error: CString::default(),
                poisoned: false,
            },
        );
        Ok(())
    })
}

/// Releases a runtime (NULL is ignored).
#[no_mangle]
pub extern "C" fn bw_runtime_free(runtime: *mut bw_runtime) {
    free_handle(runtime);
}

/// The message of the last failed call on `runtime` ("" if none; never NULL). For a sample the
/// runtime refused, it is the text of the `monitor` command's error record for that row. Valid
/// until the next call on `runtime`.
#[no_mangle]
pub extern "C" fn bw_runtime_error(runtime: *const bw_runtime) -> *const c_char {
    // SAFETY: NULL or a runtime from this library, not yet freed
    match unsafe { runtime.as_ref() } {
        Some(rt) => rt.error.as_ptr(),
        None => c"runtime: is NULL".as_ptr(),
    }
}

/// Fills `*out` with the sizes of the runtime's samples and records.
#[no_mangle]
pub extern "C" fn bw_runtime_dims(runtime: *const bw_runtime, out: *mut bw_dims) -> bw_status {
    call(|| {
        let rt = runtime_ref(runtime)?;
        // SAFETY: checked non-NULL, a writable bw_dims
        let out = unsafe { out.as_mut() }.ok_or_else(|| Failure::null("out"))?;
        *out = rt.dims;
        Ok(())
    })
}

/// An upper bound on the length of one record's JSON line, newline included, besides the time
/// text it echoes: a buffer of this size plus `t_len` plus one byte for the NUL always takes
/// `bw_runtime_record_json`'s line.
#[no_mangle]
pub extern "C" fn bw_runtime_json_capacity(runtime: *const bw_runtime, bytes: *mut usize) -> bw_status {
    call(|| {
        let rt = runtime_ref(runtime)?;
        // SAFETY: checked non-NULL, a writable size_t
        let bytes = unsafe { bytes.as_mut() }.ok_or_else(|| Failure::null("bytes"))?;
        *bytes = rt.json_capacity;
        Ok(())
    })
}

/// One sample: time `t`, the measurement `y` (`bw_dims.outputs` values), the exogenous input
/// `u` (`bw_dims.inputs` values, or NULL: anywhere in its bounds) and the candidate command
/// (`bw_dims.commands` values, or NULL: no shield decision; non-NULL needs a shield). On
/// `BW_OK` the record is filled. Allocation-free.
///
/// A sample against the rules (a time that is not a whole number of periods after the first or
/// does not increase, y not finite, u outside its bounds, a candidate outside `network.clip`)
/// returns `BW_ERR_INVALID` and leaves the monitor as it was, except that the first sample's
/// finite time still fixes the time origin; the record is then untouched. A record that cannot
/// take the runtime's arrays (a capacity too small: `BW_ERR_BUFFER`, an array NULL:
/// `BW_ERR_NULL`) is refused before anything changes.
#[no_mangle]
pub extern "C" fn bw_runtime_update(
    runtime: *mut bw_runtime,
    t: f64,
    y: *const f64,
    u: *const f64,
    candidate: *const f64,
    record: *mut bw_record,
) -> bw_status {
    call_on(runtime, "runtime", |rt| {
        // SAFETY: NULL or a caller-owned bw_record
        let out = unsafe { record.as_mut() }.ok_or_else(|| Failure::null("record"))?;
        let dims = rt.dims;
        check_record(out, &dims)?;
        let y = slice_arg(y, dims.outputs, "y")?;
        let u = if u.is_null() { None } else { Some(slice_arg(u, dims.inputs, "u")?) };
        let result = if candidate.is_null() {
            rt.runtime.update(t, y, u)
        } else {
            // (without a shield `commands` is 0: the runtime refuses the candidate)
            let candidate = slice_arg(candidate, dims.commands, "candidate")?;
            rt.runtime.update_shielded(t, y, u, candidate)
        };
        match result {
            Ok(r) => {
                fill(out, r);
                rt.has_record = true;
                Ok(())
            }
            Err(e) => Err(Failure::invalid(row_problem(e))),
        }
    })
}

/// A sample at time `t` arrived without usable values (e.g. a rejected row): the first one fixes
/// the time origin; the next accepted sample predicts through it. A non-finite `t` is ignored.
#[no_mangle]
pub extern "C" fn bw_runtime_skip(runtime: *mut bw_runtime, t: f64) -> bw_status {
    call_on(runtime, "runtime", |rt| {
        rt.runtime.skip(t);
        Ok(())
    })
}

/// Writes the JSON line of the last record `bw_runtime_update` accepted (the `monitor`
/// command's text, newline included) to `buf` (`capacity` bytes) followed by a NUL; `*len` is
/// the line's length without the NUL. `t_text` (`t_len` bytes, or NULL) is the time as the input
/// gave it: echoed when it is a JSON number, otherwise the time is written as the shortest text
/// that reads back to it. A buffer shorter than `*len + 1` gives `BW_ERR_BUFFER` with `*len`
/// set. Allocation-free.
#[no_mangle]
pub extern "C" fn bw_runtime_record_json(
    runtime: *mut bw_runtime,
    t_text: *const c_char,
    t_len: usize,
    buf: *mut c_char,
    capacity: usize,
    len: *mut usize,
) -> bw_status {
    call_on(runtime, "runtime", |rt| {
        // SAFETY: NULL or a writable size_t
        let len = unsafe { len.as_mut() }.ok_or_else(|| Failure::null("len"))?;
        if !rt.has_record {
            return Err(Failure::new(bw_status::BW_ERR_STATE, "runtime: no record yet (no sample was accepted)"));
        }
        let t_text = if t_text.is_null() {
            None
        } else {
            let bytes = slice_arg(t_text.cast::<u8>(), t_len, "t_text")?;
            Some(std::str::from_utf8(bytes).map_err(|_| Failure::invalid("t_text: is not UTF-8 text"))?)
        };
        rt.json.clear();
        rt.writer.write_record(&mut rt.json, rt.runtime.record(), t_text);
        *len = rt.json.len();
        write_text(&rt.json, buf, capacity)
    })
}

/// Copies `text` and a NUL to `buf` (`capacity` bytes).
pub(crate) fn write_text(text: &[u8], buf: *mut c_char, capacity: usize) -> Outcome {
    if capacity < text.len() + 1 {
        return Err(Failure::buffer(format!("buf: {capacity} bytes, the line needs {} with its NUL", text.len() + 1)));
    }
    if buf.is_null() {
        return Err(Failure::null("buf"));
    }
    // SAFETY: `buf` has `capacity` ≥ len + 1 writable bytes
    unsafe {
        std::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), text.len());
        *buf.add(text.len()) = 0;
    }
    Ok(())
}
