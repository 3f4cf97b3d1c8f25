//! Safe views of the column-major arrays that the Fortran interface passes by pointer.

use std::os::raw::{c_char, c_int};

/// Reads a character argument, upper-cased.
pub(crate) unsafe fn chr(p: *const c_char) -> u8 {
    if p.is_null() {
        0
    } else {
        (*p as u8).to_ascii_uppercase()
    }
}

/// Reads an integer argument (0 for a null pointer, which the caller then rejects).
pub(crate) unsafe fn int(p: *const c_int) -> i32 {
    if p.is_null() {
        0
    } else {
        *p
    }
}

/// Reads a scalar argument.
pub(crate) unsafe fn real(p: *const f64) -> f64 {
    if p.is_null() {
        0.0
    } else {
        *p
    }
}

/// The number of elements a `rows × cols` column-major array with leading dimension `ld` spans.
pub(crate) fn span(rows: usize, cols: usize, ld: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        ld * (cols - 1) + rows
    }
}

/// A read-only column-major matrix.
pub(crate) struct View<'a> {
    pub data: &'a [f64],
    pub ld: usize,
}

impl View<'_> {
    #[inline]
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.data[r + c * self.ld]
    }
}

/// A mutable column-major matrix.
pub(crate) struct ViewMut<'a> {
    pub data: &'a mut [f64],
    pub ld: usize,
}

impl ViewMut<'_> {
    #[inline]
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.data[r + c * self.ld]
    }
    #[inline]
    pub fn set(&mut self, r: usize, c: usize, v: f64) {
        self.data[r + c * self.ld] = v;
    }
}

/// Builds a read-only view, or `None` for a null pointer with a non-empty extent.
pub(crate) unsafe fn view<'a>(p: *const f64, rows: usize, cols: usize, ld: usize) -> Option<View<'a>> {
    let len = span(rows, cols, ld);
    if len == 0 {
        return Some(View { data: &[], ld });
    }
    if p.is_null() {
        return None;
    }
    Some(View { data: std::slice::from_raw_parts(p, len), ld })
}

/// Builds a mutable view, or `None` for a null pointer with a non-empty extent.
pub(crate) unsafe fn view_mut<'a>(p: *mut f64, rows: usize, cols: usize, ld: usize) -> Option<ViewMut<'a>> {
    let len = span(rows, cols, ld);
    if len == 0 {
        return Some(ViewMut { data: &mut [], ld });
    }
    if p.is_null() {
        return None;
    }
    Some(ViewMut { data: std::slice::from_raw_parts_mut(p, len), ld })
}

/// Writes `v` to `*p` when `p` is not null.
pub(crate) unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() {
        *p = v;
    }
}
