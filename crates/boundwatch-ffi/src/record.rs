//! `bw_record`: the caller-owned record a runtime fills, and `bw_dims`, the sizes it needs.

use crate::guard::{bw_status, call, Failure, Outcome};
use crate::runtime::{bw_runtime, runtime_ref};
use boundwatch::monitor::Verdict;
use boundwatch::runtime::{Record, Runtime};
use std::ffi::c_void;

/// A verdict: the constraint holds on the whole interval.
pub const BW_SAFE: u8 = 0;
/// A verdict: the interval meets both sides of the constraint.
pub const BW_UNKNOWN: u8 = 1;
/// A verdict: the constraint fails on the whole interval.
pub const BW_UNSAFE: u8 = 2;

/// The sizes of a runtime's samples and records.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct bw_dims {
    /// States n (entries of each state bound).
    pub states: usize,
    /// Outputs p (entries of y).
    pub outputs: usize,
    /// Exogenous inputs m (entries of u).
    pub inputs: usize,
    /// Safety constraints (verdicts and alerts).
    pub constraints: usize,
    /// Fault units: the outputs, or the bank's units when it runs (faults, suspects, excluded).
    pub units: usize,
    /// Commands of a candidate and of the shield's decision (the network's outputs; 0 without
    /// a shield).
    pub commands: usize,
    /// The bank of observers runs (the system file has `[faults]`).
    pub bank: bool,
    /// The shield decides candidates (the system file has `[shield]`).
    pub shield: bool,
}

/// What the monitor says about one accepted sample, in caller-owned memory.
///
/// The caller sets the capacities and the array pointers (`bw_record_bind` does it from one
/// block); `bw_runtime_update` checks them (every capacity at least the runtime's size, every
/// array the runtime writes non-NULL) before it changes anything, then fills the arrays and
/// the scalars. Arrays the runtime does not have (the bank's without `[faults]`, the shield's
/// without `[shield]`) may be NULL. Bounds are f64 values, sound under the model's
/// assumptions; a side that overflowed is ±infinity (and `unbounded` is set).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_record {
    /// Capacity of each state array (≥ `bw_dims.states`).
    pub states: usize,
    /// Capacity of each output array (≥ `bw_dims.outputs`).
    pub outputs: usize,
    /// Capacity of `verdicts` and `alerts` (≥ `bw_dims.constraints`).
    pub constraints: usize,
    /// Capacity of `faults`, `suspects`, `excluded` (≥ `bw_dims.units`).
    pub units: usize,
    /// Capacity of `shield_command` (≥ `bw_dims.commands`).
    pub commands: usize,
    /// Sound interval of x\[t\] (states).
    pub x_lower: *mut f64,
    /// Upper side of x\[t\].
    pub x_upper: *mut f64,
    /// Sound interval of x\[t + ts\] (states).
    pub x_pred_lower: *mut f64,
    /// Upper side of x\[t + ts\].
    pub x_pred_upper: *mut f64,
    /// Sound interval of y\[t + ts\] (outputs).
    pub y_pred_lower: *mut f64,
    /// Upper side of y\[t + ts\].
    pub y_pred_upper: *mut f64,
    /// The interval y\[t\] was predicted to lie in (outputs): a measurement outside it is a fault.
    pub y_lower: *mut f64,
    /// Upper side of that interval.
    pub y_upper: *mut f64,
    /// With the bank: the fault-tolerant interval of x\[t\] (states).
    pub x_tolerant_lower: *mut f64,
    /// Upper side of the fault-tolerant interval.
    pub x_tolerant_upper: *mut f64,
    /// Per constraint: `BW_SAFE`, `BW_UNKNOWN` or `BW_UNSAFE` on x\[t\].
    pub verdicts: *mut u8,
    /// Per constraint: 1 when the verdict on x\[t + ts\] is not SAFE.
    pub alerts: *mut u8,
    /// Per unit: 1 when the unit is proven faulty.
    pub faults: *mut u8,
    /// With the bank, per unit: 1 when the unit is a suspect.
    pub suspects: *mut u8,
    /// With the bank, per unit: 1 while the unit is excluded.
    pub excluded: *mut u8,
    /// With the shield: the command the plant must receive (commands).
    pub shield_command: *mut f64,
    /// The sample's time.
    pub t: f64,
    /// The sample's index k: t = t0 + k · ts.
    pub index: u64,
    /// Samples before this one predicted through without a measurement.
    pub missed: u64,
    /// Samples were missed, or (bank) a unit is excluded or the assumption refuted.
    pub degraded: bool,
    /// Some side of x, x_pred or x_tolerant has no finite bound.
    pub unbounded: bool,
    /// With the bank: every hypothesis is refuted; x_tolerant is not guaranteed.
    pub assumption_refuted: bool,
    /// The shield decided this sample (it came with a candidate); the next three fields and
    /// `shield_command` are its decision.
    pub shield_decided: bool,
    /// The candidate was accepted.
    pub shield_accept: bool,
    /// A certificate covers the step.
    pub shield_certified: bool,
    /// Steps to the terminal set of the certificate.
    pub steps_to_terminal: u64,
}

pub(crate) fn dims_of(runtime: &Runtime) -> bw_dims {
    let record = runtime.record();
    let (outputs, inputs) = runtime.dimensions();
    bw_dims {
        states: record.x().len(),
        outputs,
        inputs,
        constraints: runtime.constraints().len(),
        units: record.fault_flags().len(),
        commands: runtime.shield().map_or(0, |s| s.commands()),
        bank: runtime.bank().is_some(),
        shield: runtime.shield().is_some(),
    }
}

/// Checks that `record` can take every array the runtime writes.
pub(crate) fn check_record(record: &bw_record, dims: &bw_dims) -> Outcome {
    let capacity = |name: &str, have: usize, need: usize| -> Outcome {
        if have < need {
            return Err(Failure::buffer(format!("record.{name}: capacity {have}, the runtime needs {need}")));
        }
        Ok(())
    };
    capacity("states", record.states, dims.states)?;
    capacity("outputs", record.outputs, dims.outputs)?;
    capacity("constraints", record.constraints, dims.constraints)?;
    capacity("units", record.units, dims.units)?;
    capacity("commands", record.commands, if dims.shield { dims.commands } else { 0 })?;
    let present = |name: &str, null: bool, need: usize| -> Outcome {
        if null && need > 0 {
            return Err(Failure::null(&format!("record.{name}")));
        }
        Ok(())
    };
    let (n, p, k, units) = (dims.states, dims.outputs, dims.constraints, dims.units);
    present("x_lower", record.x_lower.is_null(), n)?;
    present("x_upper", record.x_upper.is_null(), n)?;
    present("x_pred_lower", record.x_pred_lower.is_null(), n)?;
    present("x_pred_upper", record.x_pred_upper.is_null(), n)?;
    present("y_pred_lower", record.y_pred_lower.is_null(), p)?;
    present("y_pred_upper", record.y_pred_upper.is_null(), p)?;
    present("y_lower", record.y_lower.is_null(), p)?;
    present("y_upper", record.y_upper.is_null(), p)?;
    present("verdicts", record.verdicts.is_null(), k)?;
    present("alerts", record.alerts.is_null(), k)?;
    present("faults", record.faults.is_null(), units)?;
    if dims.bank {
        present("x_tolerant_lower", record.x_tolerant_lower.is_null(), n)?;
        present("x_tolerant_upper", record.x_tolerant_upper.is_null(), n)?;
        present("suspects", record.suspects.is_null(), units)?;
        present("excluded", record.excluded.is_null(), units)?;
    }
    if dims.shield {
        present("shield_command", record.shield_command.is_null(), dims.commands)?;
    }
    Ok(())
}

/// Copies `values` to `to` (checked by [`check_record`]: non-NULL with room when not empty).
fn put<T: Copy>(to: *mut T, values: &[T]) {
    if !values.is_empty() {
        // SAFETY: `to` has room for values.len() entries (check_record) and does not overlap the
        // runtime's own memory
        unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), to, values.len()) };
    }
}

fn put_flags(to: *mut u8, flags: &[bool]) {
    for (i, &f) in flags.iter().enumerate() {
        // SAFETY: as in `put`
        unsafe { *to.add(i) = u8::from(f) };
    }
}

/// Fills `out` from `record` (checked first by [`check_record`]). Allocation-free.
pub(crate) fn fill(out: &mut bw_record, record: &Record) {
    let (x, xp, yp, y) = (record.x(), record.x_pred(), record.y_pred(), record.y());
    put(out.x_lower, x.lower());
    put(out.x_upper, x.upper());
    put(out.x_pred_lower, xp.lower());
    put(out.x_pred_upper, xp.upper());
    put(out.y_pred_lower, yp.lower());
    put(out.y_pred_upper, yp.upper());
    put(out.y_lower, y.lower());
    put(out.y_upper, y.upper());
    if let Some(xt) = record.x_tolerant() {
        put(out.x_tolerant_lower, xt.lower());
        put(out.x_tolerant_upper, xt.upper());
        put_flags(out.suspects, record.suspect_flags());
        put_flags(out.excluded, record.excluded_flags());
    }
    for (i, v) in record.verdict_values().iter().enumerate() {
        let code = match v {
            Verdict::Safe => BW_SAFE,
            Verdict::Unknown => BW_UNKNOWN,
            Verdict::Unsafe => BW_UNSAFE,
        };
        // SAFETY: as in `put`
        unsafe { *out.verdicts.add(i) = code };
    }
    put_flags(out.alerts, record.alert_flags());
    put_flags(out.faults, record.fault_flags());
    out.t = record.t();
    out.index = record.index();
    out.missed = record.missed();
    out.degraded = record.degraded();
    out.unbounded = record.unbounded();
    out.assumption_refuted = record.assumption_refuted();
    match record.shield() {
        Some(d) => {
            out.shield_decided = true;
            out.shield_accept = d.accept;
            out.shield_certified = d.certified;
            out.steps_to_terminal = d.steps_to_terminal as u64;
            put(out.shield_command, d.command);
        }
        None => {
            out.shield_decided = false;
            out.shield_accept = false;
            out.shield_certified = false;
            out.steps_to_terminal = 0;
        }
    }
}

/// The f64 entries and the byte entries of a record for `dims`.
fn storage_of(dims: &bw_dims) -> (usize, usize) {
    let bank = usize::from(dims.bank);
    let doubles = dims.states * (4 + 2 * bank) + dims.outputs * 4 + if dims.shield { dims.commands } else { 0 };
    let bytes = dims.constraints * 2 + dims.units * (1 + 2 * bank);
    (doubles, bytes)
}

/// The size in bytes of one block that `bw_record_bind` can lay a record of this runtime out
/// in (8-byte aligned, e.g. from malloc).
#[no_mangle]
pub extern "C" fn bw_record_storage(runtime: *const bw_runtime, bytes: *mut usize) -> bw_status {
    call(|| {
        let dims = dims_of(&runtime_ref(runtime)?.runtime);
        // SAFETY: checked non-NULL, a writable size_t
        let bytes = unsafe { bytes.as_mut() }.ok_or_else(|| Failure::null("bytes"))?;
        let (doubles, flags) = storage_of(&dims);
        *bytes = doubles * 8 + flags;
        Ok(())
    })
}

/// Lays `record` out in `storage` (`bytes` long, 8-byte aligned, at least
/// `bw_record_storage`): sets every capacity to the runtime's size and every array pointer into
/// the block (NULL for the parts the runtime does not have). The block must outlive the record's
/// use; it is not freed by the library.
#[no_mangle]
pub extern "C" fn bw_record_bind(
    runtime: *const bw_runtime,
    record: *mut bw_record,
    storage: *mut c_void,
    bytes: usize,
) -> bw_status {
    call(|| {
        let dims = dims_of(&runtime_ref(runtime)?.runtime);
        // SAFETY: checked non-NULL, a writable bw_record
        let record = unsafe { record.as_mut() }.ok_or_else(|| Failure::null("record"))?;
        let (doubles, flags) = storage_of(&dims);
        let need = doubles * 8 + flags;
        if need > 0 && storage.is_null() {
            return Err(Failure::null("storage"));
        }
        if bytes < need {
            return Err(Failure::buffer(format!("storage: {bytes} bytes, the record needs {need}")));
        }
        if !(storage as usize).is_multiple_of(std::mem::align_of::<f64>()) {
            return Err(Failure::invalid("storage: is not 8-byte aligned"));
        }
        let base = storage.cast::<u8>();
        let mut next_double = 0usize;
        let mut next_byte = doubles * 8;
        let mut doubles_of = |len: usize| -> *mut f64 {
            if len == 0 {
                return std::ptr::null_mut();
            }
            // SAFETY: within the block (need ≤ bytes), aligned (base aligned, 8-byte steps)
            let p = unsafe { base.add(next_double * 8) }.cast::<f64>();
            next_double += len;
            p
        };
        let bank = |len: usize| if dims.bank { len } else { 0 };
        let (n, p) = (dims.states, dims.outputs);
        let commands = if dims.shield { dims.commands } else { 0 };
        let x_lower = doubles_of(n);
        let x_upper = doubles_of(n);
        let x_pred_lower = doubles_of(n);
        let x_pred_upper = doubles_of(n);
        let y_pred_lower = doubles_of(p);
        let y_pred_upper = doubles_of(p);
        let y_lower = doubles_of(p);
        let y_upper = doubles_of(p);
        let x_tolerant_lower = doubles_of(bank(n));
        let x_tolerant_upper = doubles_of(bank(n));
        let shield_command = doubles_of(commands);
        let mut bytes_of = |len: usize| -> *mut u8 {
            if len == 0 {
                return std::ptr::null_mut();
            }
            // SAFETY: within the block (need ≤ bytes)
            let p = unsafe { base.add(next_byte) };
            next_byte += len;
            p
        };
        let verdicts = bytes_of(dims.constraints);
        let alerts = bytes_of(dims.constraints);
        let faults = bytes_of(dims.units);
        let suspects = bytes_of(bank(dims.units));
        let excluded = bytes_of(bank(dims.units));
        *record = bw_record {
            states: n,
            outputs: p,
            constraints: dims.constraints,
            units: dims.units,
            commands,
            x_lower,
            x_upper,
            x_pred_lower,
            x_pred_upper,
            y_pred_lower,
            y_pred_upper,
            y_lower,
            y_upper,
            x_tolerant_lower,
            x_tolerant_upper,
            verdicts,
            alerts,
            faults,
            suspects,
            excluded,
            shield_command,
            t: f64::NAN,
            index: 0,
            missed: 0,
            degraded: false,
            unbounded: false,
            assumption_refuted: false,
            shield_decided: false,
            shield_accept: false,
            shield_certified: false,
            steps_to_terminal: 0,
        };
        Ok(())
    })
}
