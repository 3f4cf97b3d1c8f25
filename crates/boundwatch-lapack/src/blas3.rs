//! BLAS kernels: general and symmetric matrix products.

use crate::dense::{chr, int, real, view, view_mut};
use std::os::raw::{c_char, c_int};

/// `op(X)[r, c]` for `op` = identity (`N`) or transpose (`T`, `C`).
#[inline]
fn op_at(x: &crate::dense::View<'_>, trans: bool, r: usize, c: usize) -> f64 {
    if trans {
        x.at(c, r)
    } else {
        x.at(r, c)
    }
}

fn is_trans(t: u8) -> Option<bool> {
    match t {
        b'N' => Some(false),
        b'T' | b'C' => Some(true),
        _ => None,
    }
}

/// C ← α op(A) op(B) + β C, with op(A) m×k and op(B) k×n.
#[no_mangle]
pub unsafe extern "C" fn dgemm_(
    transa: *const c_char,
    transb: *const c_char,
    m: *const c_int,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: *const f64,
    ldb: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    let (Some(ta), Some(tb)) = (is_trans(chr(transa)), is_trans(chr(transb))) else {
        return;
    };
    let (m, n, k) = (int(m), int(n), int(k));
    let (lda, ldb, ldc) = (int(lda), int(ldb), int(ldc));
    if m < 0 || n < 0 || k < 0 {
        return;
    }
    let (m, n, k) = (m as usize, n as usize, k as usize);
    let (ar, ac) = if ta { (k, m) } else { (m, k) };
    let (br, bc) = if tb { (n, k) } else { (k, n) };
    if (lda as i64) < ar.max(1) as i64 || (ldb as i64) < br.max(1) as i64 || (ldc as i64) < m.max(1) as i64 {
        return;
    }
    let (alpha, beta) = (real(alpha), real(beta));
    let (Some(av), Some(bv), Some(mut cv)) =
        (view(a, ar, ac, lda as usize), view(b, br, bc, ldb as usize), view_mut(c, m, n, ldc as usize))
    else {
        return;
    };
    for j in 0..n {
        for i in 0..m {
            let mut acc = 0.0;
            if alpha != 0.0 {
                for l in 0..k {
                    acc += op_at(&av, ta, i, l) * op_at(&bv, tb, l, j);
                }
            }
            let old = if beta == 0.0 { 0.0 } else { beta * cv.at(i, j) };
            cv.set(i, j, alpha * acc + old);
        }
    }
}

/// y ← α op(A) x + β y, with A m×n.
#[no_mangle]
pub unsafe extern "C" fn dgemv_(
    trans: *const c_char,
    m: *const c_int,
    n: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    x: *const f64,
    incx: *const c_int,
    beta: *const f64,
    y: *mut f64,
    incy: *const c_int,
) {
    let Some(t) = is_trans(chr(trans)) else {
        return;
    };
    let (m, n, lda, incx, incy) = (int(m), int(n), int(lda), int(incx), int(incy));
    if m < 0 || n < 0 || incx == 0 || incy == 0 || lda < m.max(1) {
        return;
    }
    let (m, n) = (m as usize, n as usize);
    let (len_x, len_y) = if t { (m, n) } else { (n, m) };
    let Some(av) = view(a, m, n, lda as usize) else {
        return;
    };
    let Some(xs) = strided(x, len_x, incx) else {
        return;
    };
    let Some(mut ys) = strided_mut(y, len_y, incy) else {
        return;
    };
    let (alpha, beta) = (real(alpha), real(beta));
    for i in 0..len_y {
        let mut acc = 0.0;
        for l in 0..len_x {
            acc += op_at(&av, t, i, l) * xs.get(l);
        }
        let old = if beta == 0.0 { 0.0 } else { beta * ys.get(i) };
        ys.set(i, alpha * acc + old);
    }
}

/// y ← α A x + β y, with A symmetric n×n stored in its `uplo` triangle.
#[no_mangle]
pub unsafe extern "C" fn dsymv_(
    uplo: *const c_char,
    n: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    x: *const f64,
    incx: *const c_int,
    beta: *const f64,
    y: *mut f64,
    incy: *const c_int,
) {
    let upper = match chr(uplo) {
        b'U' => true,
        b'L' => false,
        _ => return,
    };
    let (n, lda, incx, incy) = (int(n), int(lda), int(incx), int(incy));
    if n < 0 || incx == 0 || incy == 0 || lda < n.max(1) {
        return;
    }
    let n = n as usize;
    let Some(av) = view(a, n, n, lda as usize) else {
        return;
    };
    let Some(xs) = strided(x, n, incx) else {
        return;
    };
    let Some(mut ys) = strided_mut(y, n, incy) else {
        return;
    };
    let (alpha, beta) = (real(alpha), real(beta));
    for i in 0..n {
        let mut acc = 0.0;
        for l in 0..n {
            let stored = if (i <= l) == upper { av.at(i, l) } else { av.at(l, i) };
            acc += stored * xs.get(l);
        }
        let old = if beta == 0.0 { 0.0 } else { beta * ys.get(i) };
        ys.set(i, alpha * acc + old);
    }
}

/// C ← α A Aᵀ + β C (`N`, A n×k) or α Aᵀ A + β C (`T`, A k×n); only the `uplo` triangle.
#[no_mangle]
pub unsafe extern "C" fn dsyrk_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    rank_k_update(uplo, trans, n, k, alpha, a, lda, None, beta, c, ldc)
}

/// C ← α (A Bᵀ + B Aᵀ) + β C (`N`) or α (Aᵀ B + Bᵀ A) + β C (`T`); only the `uplo` triangle.
#[no_mangle]
pub unsafe extern "C" fn dsyr2k_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: *const f64,
    ldb: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    rank_k_update(uplo, trans, n, k, alpha, a, lda, Some((b, ldb)), beta, c, ldc)
}

/// The shared body of `dsyrk_` (no `b`) and `dsyr2k_`.
unsafe fn rank_k_update(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: Option<(*const f64, *const c_int)>,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    let upper = match chr(uplo) {
        b'U' => true,
        b'L' => false,
        _ => return,
    };
    let Some(t) = is_trans(chr(trans)) else {
        return;
    };
    let (n, k, lda, ldc) = (int(n), int(k), int(lda), int(ldc));
    if n < 0 || k < 0 || ldc < n.max(1) {
        return;
    }
    let (n, k) = (n as usize, k as usize);
    let (rows, cols) = if t { (k, n) } else { (n, k) };
    if (lda as i64) < rows.max(1) as i64 {
        return;
    }
    let Some(av) = view(a, rows, cols, lda as usize) else {
        return;
    };
    let bv = match b {
        None => None,
        Some((bp, ldb)) => {
            let ldb = int(ldb);
            if (ldb as i64) < rows.max(1) as i64 {
                return;
            }
            match view(bp, rows, cols, ldb as usize) {
                Some(v) => Some(v),
                None => return,
            }
        }
    };
    let Some(mut cv) = view_mut(c, n, n, ldc as usize) else {
        return;
    };
    let (alpha, beta) = (real(alpha), real(beta));
    // row i of op(X) as an n×k matrix: X[i, l] for N, X[l, i] for T.
    let x_at = |x: &crate::dense::View<'_>, i: usize, l: usize| op_at(x, t, i, l);
    for j in 0..n {
        let (lo, hi) = if upper { (0, j + 1) } else { (j, n) };
        for i in lo..hi {
            let mut acc = 0.0;
            if alpha != 0.0 {
                for l in 0..k {
                    acc += match &bv {
                        None => x_at(&av, i, l) * x_at(&av, j, l),
                        Some(bm) => x_at(&av, i, l) * x_at(bm, j, l) + x_at(bm, i, l) * x_at(&av, j, l),
                    };
                }
            }
            let old = if beta == 0.0 { 0.0 } else { beta * cv.at(i, j) };
            cv.set(i, j, alpha * acc + old);
        }
    }
}

/// Position of element i of a strided vector of `len` elements (a negative increment starts
/// from the far end, as in BLAS).
fn strided_index(i: usize, len: usize, inc: isize) -> usize {
    if inc > 0 {
        i * inc as usize
    } else {
        (len - 1 - i) * inc.unsigned_abs()
    }
}

/// A read-only strided vector argument.
struct Strided<'a> {
    data: &'a [f64],
    inc: isize,
    len: usize,
}

impl Strided<'_> {
    fn get(&self, i: usize) -> f64 {
        self.data[strided_index(i, self.len, self.inc)]
    }
}

/// A mutable strided vector argument.
struct StridedMut<'a> {
    data: &'a mut [f64],
    inc: isize,
    len: usize,
}

impl StridedMut<'_> {
    fn get(&self, i: usize) -> f64 {
        self.data[strided_index(i, self.len, self.inc)]
    }
    fn set(&mut self, i: usize, v: f64) {
        self.data[strided_index(i, self.len, self.inc)] = v;
    }
}

fn strided_len(len: usize, inc: i32) -> usize {
    if len == 0 {
        0
    } else {
        (len - 1) * inc.unsigned_abs() as usize + 1
    }
}

unsafe fn strided<'a>(p: *const f64, len: usize, inc: i32) -> Option<Strided<'a>> {
    let span = strided_len(len, inc);
    if span > 0 && p.is_null() {
        return None;
    }
    let data = if span == 0 { &[][..] } else { std::slice::from_raw_parts(p, span) };
    Some(Strided { data, inc: inc as isize, len })
}

unsafe fn strided_mut<'a>(p: *mut f64, len: usize, inc: i32) -> Option<StridedMut<'a>> {
    let span = strided_len(len, inc);
    if span > 0 && p.is_null() {
        return None;
    }
    let data = if span == 0 { &mut [][..] } else { std::slice::from_raw_parts_mut(p, span) };
    Some(StridedMut { data, inc: inc as isize, len })
}
