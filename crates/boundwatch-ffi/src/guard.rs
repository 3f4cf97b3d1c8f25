//! Status codes, error messages and the panic guard every exported function runs in.

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a call did. `BW_OK` is 0; every other value is a failure whose message is in
/// `bw_last_error()` (and, for a call on a runtime or rows handle, in that handle's message).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum bw_status {
    /// Success.
    BW_OK = 0,
    /// A required pointer argument was NULL.
    BW_ERR_NULL = 1,
    /// A value was invalid (a sample against the monitor's rules, a wrong size, a bad gain, text
    /// that is not UTF-8); the message names it.
    BW_ERR_INVALID = 2,
    /// A file or text could not be parsed (the system file, a network, a CSV header the runtime
    /// cannot follow).
    BW_ERR_PARSE = 3,
    /// A file could not be read.
    BW_ERR_IO = 4,
    /// The gain design or its verification failed.
    BW_ERR_DESIGN = 5,
    /// A caller buffer is too small or a record does not fit the runtime (the message says
    /// which; an output length says how much is needed).
    BW_ERR_BUFFER = 6,
    /// A call out of order (a record's JSON before any record).
    BW_ERR_STATE = 7,
    /// The library panicked (a bug): the handle it ran on is unusable and only to be freed.
    BW_ERR_PANIC = 8,
}

/// A failed call: its status and message.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) status: bw_status,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(status: bw_status, message: impl Into<String>) -> Self {
        Failure { status, message: message.into() }
    }
    pub(crate) fn null(argument: &str) -> Self {
        Failure::new(bw_status::BW_ERR_NULL, format!("{argument}: is NULL"))
    }
    pub(crate) fn invalid(message: impl Into<String>) -> Self {
        Failure::new(bw_status::BW_ERR_INVALID, message)
    }
    pub(crate) fn buffer(message: impl Into<String>) -> Self {
        Failure::new(bw_status::BW_ERR_BUFFER, message)
    }
}

impl From<boundwatch::Error> for Failure {
    fn from(e: boundwatch::Error) -> Self {
        let status = match &e {
            boundwatch::Error::Invalid { .. } => bw_status::BW_ERR_INVALID,
            boundwatch::Error::Parse { .. } => bw_status::BW_ERR_PARSE,
            boundwatch::Error::Io { .. } => bw_status::BW_ERR_IO,
            boundwatch::Error::Design(_) => bw_status::BW_ERR_DESIGN,
        };
        Failure { status, message: e.to_string() }
    }
}

impl From<boundwatch::check::InputError> for Failure {
    fn from(e: boundwatch::check::InputError) -> Self {
        boundwatch::Error::from(e).into()
    }
}

impl From<boundwatch::design::Failure> for Failure {
    fn from(e: boundwatch::design::Failure) -> Self {
        boundwatch::Error::from(e).into()
    }
}

pub(crate) type Outcome<T = ()> = Result<T, Failure>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// A C string of `message` (a NUL inside is replaced, so the whole message survives).
pub(crate) fn c_string(message: &str) -> CString {
    CString::new(message.replace('\0', "\u{fffd}")).unwrap_or_default()
}

fn set_last_error(message: &str) {
    LAST_ERROR.with(|e| *e.borrow_mut() = c_string(message));
}

/// The message of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (panic): {what}")
}

/// Runs `f` with panics caught: its failure's message goes to the thread's last error.
pub(crate) fn call(f: impl FnOnce() -> Outcome) -> bw_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => bw_status::BW_OK,
        Ok(Err(failure)) => {
            set_last_error(&failure.message);
            failure.status
        }
        Err(payload) => {
            set_last_error(&panic_message(payload.as_ref()));
            bw_status::BW_ERR_PANIC
        }
    }
}

/// A handle with its own message and a poison flag (set when a call on it panicked).
pub(crate) trait Handle {
    fn error_slot(&mut self) -> &mut CString;
    fn poisoned(&mut self) -> &mut bool;
}

/// Runs `f` on the handle behind `handle` with panics caught: a failure's message goes to the
/// handle and to the thread's last error; a panic poisons the handle.
pub(crate) fn call_on<H: Handle>(handle: *mut H, name: &str, f: impl FnOnce(&mut H) -> Outcome) -> bw_status {
    // SAFETY: the caller passes a handle from this library's constructor (or NULL), used by one
    // thread at a time (the header's contract)
    let Some(h) = (unsafe { handle.as_mut() }) else {
        set_last_error(&format!("{name}: is NULL"));
        return bw_status::BW_ERR_NULL;
    };
    if *h.poisoned() {
        let message = format!("{name}: unusable after an internal error (free it)");
        set_last_error(&message);
        *h.error_slot() = c_string(&message);
        return bw_status::BW_ERR_PANIC;
    }
    match catch_unwind(AssertUnwindSafe(|| f(h))) {
        Ok(Ok(())) => bw_status::BW_OK,
        Ok(Err(failure)) => {
            set_last_error(&failure.message);
            // SAFETY: as above; the closure's borrow has ended
            if let Some(h) = unsafe { handle.as_mut() } {
                *h.error_slot() = c_string(&failure.message);
            }
            failure.status
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            set_last_error(&message);
            // SAFETY: as above
            if let Some(h) = unsafe { handle.as_mut() } {
                *h.error_slot() = c_string(&message);
                *h.poisoned() = true;
            }
            bw_status::BW_ERR_PANIC
        }
    }
}

/// Writes a new handle to `out` (checked non-NULL before the work is done).
pub(crate) fn give<T>(out: *mut *mut T, value: T) {
    // SAFETY: `out` was checked non-NULL by the caller and points to writable storage
    unsafe { *out = Box::into_raw(Box::new(value)) };
}

/// The UTF-8 text of a NUL-terminated C string argument.
pub(crate) fn text_arg<'a>(ptr: *const c_char, name: &str) -> Outcome<&'a str> {
    if ptr.is_null() {
        return Err(Failure::null(name));
    }
    // SAFETY: a non-NULL argument documented as a NUL-terminated string
    unsafe { CStr::from_ptr(ptr) }.to_str().map_err(|_| Failure::invalid(format!("{name}: is not UTF-8 text")))
}

/// `len` values at `ptr` (NULL allowed only when `len` is 0).
pub(crate) fn slice_arg<'a, T>(ptr: *const T, len: usize, name: &str) -> Outcome<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::null(name));
    }
    // SAFETY: a non-NULL argument documented to point to `len` values
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// The message of the last failed call on the calling thread ("" if none has failed).
///
/// Valid until the next failed call on the same thread; never NULL.
#[no_mangle]
pub extern "C" fn bw_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The library's version, e.g. "0.1.0" (a static string).
#[no_mangle]
pub extern "C" fn bw_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
