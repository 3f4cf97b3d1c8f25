//! `bw_rows`: the CSV rows of one runtime's stream, read line by line by the `monitor`
//! command's rules, and the error records of rejected rows.

use crate::guard::{bw_status, c_string, call, call_on, give, slice_arg, text_arg, Failure, Handle};
use crate::runtime::{bw_runtime, runtime_ref, write_text};
use crate::system::{free_handle, out_arg};
use boundwatch::runtime::jsonl::write_error;
use boundwatch::runtime::{Line, Rows};
use std::ffi::{c_char, CString};

/// The CSV rows of one stream (the runtime's sizes and whether it has a shield, fixed when it is
/// made). Used by one thread at a time.
pub struct bw_rows {
    rows: Rows,
    /// The problem of the last rejected line.
    problem: CString,
    error: CString,
    poisoned: bool,
}

impl Handle for bw_rows {
    fn error_slot(&mut self) -> &mut CString {
        &mut self.error
    }
    fn poisoned(&mut self) -> &mut bool {
        &mut self.poisoned
    }
}

/// What an input line is.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum bw_line {
    /// A blank line or a comment: no output.
    BW_LINE_SKIPPED = 0,
    /// The header: no output.
    BW_LINE_HEADER = 1,
    /// A data row: give `t`, `y`, `u`, `candidate` to `bw_runtime_update`.
    BW_LINE_DATA = 2,
    /// A line that cannot be used: `problem` says why (its error record's text); when `has_t`,
    /// give `t` to `bw_runtime_skip` (the sample still counts).
    BW_LINE_REJECTED = 3,
}

/// One input line as `bw_rows_line` read it. The pointers are valid until the next call on the
/// same rows handle (`t_text` points into the caller's line, so also only while it lives).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_row {
    /// What the line is.
    pub kind: bw_line,
    /// The line's number (1-based), for error records.
    pub line: u64,
    /// The row's time (data rows, and rejected rows when `has_t`).
    pub t: f64,
    /// `t` holds the time of a rejected row.
    pub has_t: bool,
    /// The time as the line gives it (data rows; `t_len` bytes, not NUL-terminated).
    pub t_text: *const c_char,
    /// The length of `t_text`.
    pub t_len: usize,
    /// The measurement (data rows: `bw_dims.outputs` values).
    pub y: *const f64,
    /// The exogenous input (`bw_dims.inputs` values), or NULL when the row has none.
    pub u: *const f64,
    /// The candidate command (`bw_dims.commands` values), or NULL when the header declares none.
    pub candidate: *const f64,
    /// For a rejected line: why (NUL-terminated); otherwise "".
    pub problem: *const c_char,
}

/// Rows for a stream of `runtime` (its sizes; a header's candidate columns need its shield).
/// On success `*out` is a new rows handle, to be released with `bw_rows_free`.
#[no_mangle]
pub extern "C" fn bw_rows_new(runtime: *const bw_runtime, out: *mut *mut bw_rows) -> bw_status {
    call(|| {
        let out = out_arg(out)?;
        let rt = runtime_ref(runtime)?;
        give(
            out,
            bw_rows {
                rows: Rows::new(&rt.runtime),
                problem: CString::default(),
                error: CString::default(),
                poisoned: false,
            },
        );
        Ok(())
    })
}

/// Releases a rows handle (NULL is ignored).
#[no_mangle]
pub extern "C" fn bw_rows_free(rows: *mut bw_rows) {
    free_handle(rows);
}

/// The message of the last failed call on `rows` ("" if none; never NULL). Valid until the
/// next call on `rows`.
#[no_mangle]
pub extern "C" fn bw_rows_error(rows: *const bw_rows) -> *const c_char {
    // SAFETY: NULL or a rows handle from this library, not yet freed
    match unsafe { rows.as_ref() } {
        Some(r) => r.error.as_ptr(),
        None => c"rows: is NULL".as_ptr(),
    }
}

/// Reads the next input line (`len` bytes, without its newline; a trailing CR is white space)
/// into `*row`. A data row allocates nothing.
///
/// `BW_ERR_PARSE`: a header the runtime cannot follow (candidate columns without a shield, or
/// not the shield's); the message names the line and column, and the stream stops there (the
/// `monitor` command exits with that error).
#[no_mangle]
pub extern "C" fn bw_rows_line(rows: *mut bw_rows, line: *const c_char, len: usize, row: *mut bw_row) -> bw_status {
    call_on(rows, "rows", |r| {
        // SAFETY: NULL or a writable bw_row
        let row = unsafe { row.as_mut() }.ok_or_else(|| Failure::null("row"))?;
        let bytes = slice_arg(line.cast::<u8>(), len, "line")?;
        let mut out = bw_row {
            kind: bw_line::BW_LINE_SKIPPED,
            line: 0,
            t: f64::NAN,
            has_t: false,
            t_text: std::ptr::null(),
            t_len: 0,
            y: std::ptr::null(),
            u: std::ptr::null(),
            candidate: std::ptr::null(),
            problem: c"".as_ptr(),
        };
        let mut rejected = None;
        match r.rows.line(bytes)? {
            Line::Skipped => {}
            Line::Header => out.kind = bw_line::BW_LINE_HEADER,
            Line::Data(data) => {
                out.kind = bw_line::BW_LINE_DATA;
                out.t = data.t;
                out.t_text = data.t_text.as_ptr().cast();
                out.t_len = data.t_text.len();
                out.y = data.y.as_ptr();
                out.u = data.u.map_or(std::ptr::null(), <[f64]>::as_ptr);
                out.candidate = data.candidate.map_or(std::ptr::null(), <[f64]>::as_ptr);
            }
            Line::Rejected { problem, t } => {
                out.kind = bw_line::BW_LINE_REJECTED;
                out.has_t = t.is_some();
                out.t = t.unwrap_or(f64::NAN);
                rejected = Some(problem);
            }
        }
        if let Some(problem) = rejected {
            r.problem = c_string(&problem);
            out.problem = r.problem.as_ptr();
        }
        out.line = r.rows.number();
        *row = out;
        Ok(())
    })
}

/// Writes the error record `{"line":N,"error":"problem"}` and a newline (the `monitor`
/// command's text) to `buf` (`capacity` bytes) followed by a NUL; `*len` is its length without
/// the NUL. `problem` is UTF-8, NUL-terminated (e.g. `bw_row.problem` or `bw_runtime_error`).
/// A buffer shorter than `*len + 1` gives `BW_ERR_BUFFER` with `*len` set.
#[no_mangle]
pub extern "C" fn bw_error_json(
    line: u64,
    problem: *const c_char,
    buf: *mut c_char,
    capacity: usize,
    len: *mut usize,
) -> bw_status {
    call(|| {
        // SAFETY: NULL or a writable size_t
        let len = unsafe { len.as_mut() }.ok_or_else(|| Failure::null("len"))?;
        let problem = text_arg(problem, "problem")?;
        let mut text = Vec::with_capacity(problem.len() + 40);
        write_error(&mut text, line, problem);
        *len = text.len();
        write_text(&text, buf, capacity)
    })
}
