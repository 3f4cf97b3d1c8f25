//! LAPACK factorisations: symmetric eigenvalues, Cholesky, SVD, LU solve.

use crate::dense::{chr, int, put, view, view_mut, View};
use nalgebra::DMatrix;
use std::os::raw::{c_char, c_int};

/// Copies a column-major `rows × cols` block into an owned matrix.
fn to_matrix(v: &View<'_>, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |r, c| v.at(r, c))
}

/// QR sweeps allowed per row or column before an iterative routine reports no convergence
/// (`info > 0`, as LAPACK does); the reference routines need about 2–3 on average.
pub const MAX_SWEEPS: usize = 100;

/// The total iteration cap of an n×n iterative decomposition.
fn iteration_cap(n: usize) -> usize {
    MAX_SWEEPS * n.max(1)
}

/// Answers a workspace query: the optimal `lwork` goes in `work[0]`.
unsafe fn answer_query(work: *mut f64, size: usize) {
    put(work, size.max(1) as f64);
}

/// Eigenvalues (ascending) and optionally eigenvectors of a symmetric matrix.
///
/// Supports `range = 'A'` (all eigenvalues); `range = 'V'`/`'I'` report `info = -2`.
#[no_mangle]
pub unsafe extern "C" fn dsyevr_(
    jobz: *const c_char,
    range: *const c_char,
    uplo: *const c_char,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    _vl: *const f64,
    _vu: *const f64,
    _il: *const c_int,
    _iu: *const c_int,
    _abstol: *const f64,
    m: *mut c_int,
    w: *mut f64,
    z: *mut f64,
    ldz: *const c_int,
    isuppz: *mut c_int,
    work: *mut f64,
    lwork: *const c_int,
    iwork: *mut c_int,
    liwork: *const c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let vectors = match chr(jobz) {
        b'V' => true,
        b'N' => false,
        _ => return put(info, -1),
    };
    if chr(range) != b'A' {
        return put(info, -2);
    }
    let upper = match chr(uplo) {
        b'U' => true,
        b'L' => false,
        _ => return put(info, -3),
    };
    let n = int(n);
    if n < 0 {
        return put(info, -4);
    }
    let n = n as usize;
    if (int(lda) as i64) < n.max(1) as i64 {
        return put(info, -6);
    }
    if vectors && (int(ldz) as i64) < n.max(1) as i64 {
        return put(info, -15);
    }
    let _ = isuppz;
    if int(lwork) == -1 || int(liwork) == -1 {
        answer_query(work, 26 * n);
        put(iwork, (10 * n).max(1) as c_int);
        return;
    }
    put(m, n as c_int);
    if n == 0 {
        return;
    }
    let Some(av) = view(a, n, n, int(lda) as usize) else {
        return put(info, -5);
    };
    let sym = DMatrix::from_fn(n, n, |r, c| {
        let (i, j) = if (r <= c) == upper { (r, c) } else { (c, r) };
        av.at(i, j)
    });
    if sym.iter().any(|x| !x.is_finite()) {
        return put(info, 1);
    }
    // bounded: at most MAX_SWEEPS QR sweeps per row; no convergence is reported as info > 0
    let Some(eig) = nalgebra::SymmetricEigen::try_new(sym, f64::EPSILON, iteration_cap(n)) else {
        return put(info, 1);
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let Some(wv) = view_mut(w, n, 1, n) else {
        return put(info, -13);
    };
    for (dst, &src) in order.iter().enumerate() {
        wv.data[dst] = eig.eigenvalues[src];
    }
    if vectors {
        let Some(mut zv) = view_mut(z, n, n, int(ldz) as usize) else {
            return put(info, -14);
        };
        for (dst, &src) in order.iter().enumerate() {
            for r in 0..n {
                zv.set(r, dst, eig.eigenvectors[(r, src)]);
            }
        }
    }
}

/// Cholesky factorisation A = L Lᵀ (`L`) or Uᵀ U (`U`), in place in the `uplo` triangle.
///
/// `info = k > 0`: the leading minor of order k is not positive definite.
#[no_mangle]
pub unsafe extern "C" fn dpotrf_(
    uplo: *const c_char,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let upper = match chr(uplo) {
        b'U' => true,
        b'L' => false,
        _ => return put(info, -1),
    };
    let n = int(n);
    if n < 0 {
        return put(info, -2);
    }
    let n = n as usize;
    if (int(lda) as i64) < n.max(1) as i64 {
        return put(info, -4);
    }
    let Some(mut av) = view_mut(a, n, n, int(lda) as usize) else {
        return put(info, -3);
    };
    // Work on the lower factor L; for 'U' the stored triangle is its transpose.
    let get = |av: &crate::dense::ViewMut<'_>, r: usize, c: usize| {
        if upper {
            av.at(c, r)
        } else {
            av.at(r, c)
        }
    };
    for j in 0..n {
        let mut d = get(&av, j, j);
        for l in 0..j {
            let x = get(&av, j, l);
            d -= x * x;
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return put(info, (j + 1) as c_int);
        }
        let d = d.sqrt();
        av.set(j, j, d);
        for i in j + 1..n {
            let mut s = get(&av, i, j);
            for l in 0..j {
                s -= get(&av, i, l) * get(&av, j, l);
            }
            if upper {
                av.set(j, i, s / d);
            } else {
                av.set(i, j, s / d);
            }
        }
    }
}

/// Solves A X = B with the Cholesky factor from `dpotrf_`; B (n×nrhs) is overwritten by X.
#[no_mangle]
pub unsafe extern "C" fn dpotrs_(
    uplo: *const c_char,
    n: *const c_int,
    nrhs: *const c_int,
    a: *const f64,
    lda: *const c_int,
    b: *mut f64,
    ldb: *const c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let upper = match chr(uplo) {
        b'U' => true,
        b'L' => false,
        _ => return put(info, -1),
    };
    let (n, nrhs) = (int(n), int(nrhs));
    if n < 0 {
        return put(info, -2);
    }
    if nrhs < 0 {
        return put(info, -3);
    }
    let (n, nrhs) = (n as usize, nrhs as usize);
    if (int(lda) as i64) < n.max(1) as i64 {
        return put(info, -5);
    }
    if (int(ldb) as i64) < n.max(1) as i64 {
        return put(info, -7);
    }
    let Some(av) = view(a, n, n, int(lda) as usize) else {
        return put(info, -4);
    };
    let Some(mut bv) = view_mut(b, n, nrhs, int(ldb) as usize) else {
        return put(info, -6);
    };
    let l_at = |r: usize, c: usize| if upper { av.at(c, r) } else { av.at(r, c) };
    for col in 0..nrhs {
        // forward: L y = b
        for i in 0..n {
            let mut s = bv.at(i, col);
            for l in 0..i {
                s -= l_at(i, l) * bv.at(l, col);
            }
            bv.set(i, col, s / l_at(i, i));
        }
        // backward: Lᵀ x = y
        for i in (0..n).rev() {
            let mut s = bv.at(i, col);
            for l in i + 1..n {
                s -= l_at(l, i) * bv.at(l, col);
            }
            bv.set(i, col, s / l_at(i, i));
        }
    }
}

/// The singular value decomposition shared by `dgesdd_` and `dgesvd_`.
///
/// Writes the k = min(m, n) singular values in descending order, U (m×k) and Vᵀ (k×n).
/// Returns the `info` value.
unsafe fn thin_svd(
    m: usize,
    n: usize,
    a: *mut f64,
    lda: i32,
    s: *mut f64,
    u: *mut f64,
    ldu: i32,
    vt: *mut f64,
    ldvt: i32,
    want_u: bool,
    want_vt: bool,
) -> c_int {
    let k = m.min(n);
    if k == 0 {
        return 0;
    }
    let Some(av) = view(a, m, n, lda as usize) else {
        return -5;
    };
    let mat = to_matrix(&av, m, n);
    if mat.iter().any(|x| !x.is_finite()) {
        return 1;
    }
    let Some(svd) = nalgebra::SVD::try_new(mat, want_u, want_vt, f64::EPSILON, iteration_cap(k)) else {
        return 1;
    };
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let Some(sv) = view_mut(s, k, 1, k) else {
        return -7;
    };
    for (dst, &src) in order.iter().enumerate() {
        sv.data[dst] = svd.singular_values[src];
    }
    if want_u {
        let (Some(um), Some(mut uv)) = (svd.u.as_ref(), view_mut(u, m, k, ldu as usize)) else {
            return -8;
        };
        for (dst, &src) in order.iter().enumerate() {
            for r in 0..m {
                uv.set(r, dst, um[(r, src)]);
            }
        }
    }
    if want_vt {
        let (Some(vm), Some(mut vv)) = (svd.v_t.as_ref(), view_mut(vt, k, n, ldvt as usize)) else {
            return -10;
        };
        for (dst, &src) in order.iter().enumerate() {
            for c in 0..n {
                vv.set(dst, c, vm[(src, c)]);
            }
        }
    }
    0
}

/// Validates the shape arguments common to the SVD routines; returns (m, n) or the `info` value.
unsafe fn svd_shape(m: *const c_int, n: *const c_int, lda: *const c_int, first: i32) -> Result<(usize, usize), c_int> {
    let (m, n) = (int(m), int(n));
    if m < 0 {
        return Err(-first);
    }
    if n < 0 {
        return Err(-(first + 1));
    }
    if int(lda) < m.max(1) {
        return Err(-(first + 3));
    }
    Ok((m as usize, n as usize))
}

/// SVD by divide and conquer; supports `jobz = 'S'`, `'A'` on square matrices, and `'N'`.
#[no_mangle]
pub unsafe extern "C" fn dgesdd_(
    jobz: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    s: *mut f64,
    u: *mut f64,
    ldu: *const c_int,
    vt: *mut f64,
    ldvt: *const c_int,
    work: *mut f64,
    lwork: *const c_int,
    _iwork: *mut c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let (mm, nn) = match svd_shape(m, n, lda, 2) {
        Ok(d) => d,
        Err(e) => return put(info, e),
    };
    let want = match chr(jobz) {
        b'S' => true,
        b'A' if mm == nn => true,
        b'N' => false,
        _ => return put(info, -1),
    };
    let k = mm.min(nn);
    if want && (int(ldu) as i64) < mm.max(1) as i64 {
        return put(info, -8);
    }
    if want && (int(ldvt) as i64) < k.max(1) as i64 {
        return put(info, -10);
    }
    if int(lwork) == -1 {
        return answer_query(work, 4 * k * k + 7 * k + mm.max(nn));
    }
    put(info, thin_svd(mm, nn, a, int(lda), s, u, int(ldu), vt, int(ldvt), want, want));
}

/// SVD by QR iteration; supports `jobu`, `jobvt` in {`S`, `A` (square), `N`}.
#[no_mangle]
pub unsafe extern "C" fn dgesvd_(
    jobu: *const c_char,
    jobvt: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    s: *mut f64,
    u: *mut f64,
    ldu: *const c_int,
    vt: *mut f64,
    ldvt: *const c_int,
    work: *mut f64,
    lwork: *const c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let (mm, nn) = match svd_shape(m, n, lda, 3) {
        Ok(d) => d,
        Err(e) => return put(info, e),
    };
    let job = |c: u8, pos: i32| match c {
        b'S' => Ok(true),
        b'A' if mm == nn => Ok(true),
        b'N' => Ok(false),
        _ => Err(-pos),
    };
    let want_u = match job(chr(jobu), 1) {
        Ok(w) => w,
        Err(e) => return put(info, e),
    };
    let want_vt = match job(chr(jobvt), 2) {
        Ok(w) => w,
        Err(e) => return put(info, e),
    };
    let k = mm.min(nn);
    if want_u && (int(ldu) as i64) < mm.max(1) as i64 {
        return put(info, -9);
    }
    if want_vt && (int(ldvt) as i64) < k.max(1) as i64 {
        return put(info, -11);
    }
    if int(lwork) == -1 {
        return answer_query(work, 5 * k + mm.max(nn));
    }
    put(info, thin_svd(mm, nn, a, int(lda), s, u, int(ldu), vt, int(ldvt), want_u, want_vt));
}

/// Solves A X = B by LU with partial pivoting; A is overwritten by its factors, B by X.
///
/// `info = k > 0`: U(k, k) is exactly zero, so A is singular.
#[no_mangle]
pub unsafe extern "C" fn dgesv_(
    n: *const c_int,
    nrhs: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    ipiv: *mut c_int,
    b: *mut f64,
    ldb: *const c_int,
    info: *mut c_int,
) {
    put(info, 0);
    let (n, nrhs) = (int(n), int(nrhs));
    if n < 0 {
        return put(info, -1);
    }
    if nrhs < 0 {
        return put(info, -2);
    }
    let (n, nrhs) = (n as usize, nrhs as usize);
    if (int(lda) as i64) < n.max(1) as i64 {
        return put(info, -4);
    }
    if (int(ldb) as i64) < n.max(1) as i64 {
        return put(info, -7);
    }
    let Some(mut av) = view_mut(a, n, n, int(lda) as usize) else {
        return put(info, -3);
    };
    let Some(mut bv) = view_mut(b, n, nrhs, int(ldb) as usize) else {
        return put(info, -6);
    };
    let Some(pv) = (if n == 0 {
        Some(&mut [][..])
    } else if ipiv.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(ipiv, n))
    }) else {
        return put(info, -5);
    };
    for j in 0..n {
        let p = (j..n).max_by(|&x, &y| av.at(x, j).abs().total_cmp(&av.at(y, j).abs())).unwrap_or(j);
        pv[j] = (p + 1) as c_int;
        if av.at(p, j) == 0.0 {
            return put(info, (j + 1) as c_int);
        }
        if p != j {
            for c in 0..n {
                let t = av.at(j, c);
                av.set(j, c, av.at(p, c));
                av.set(p, c, t);
            }
            for c in 0..nrhs {
                let t = bv.at(j, c);
                bv.set(j, c, bv.at(p, c));
                bv.set(p, c, t);
            }
        }
        let d = av.at(j, j);
        for i in j + 1..n {
            let f = av.at(i, j) / d;
            av.set(i, j, f);
            for c in j + 1..n {
                av.set(i, c, av.at(i, c) - f * av.at(j, c));
            }
            for c in 0..nrhs {
                bv.set(i, c, bv.at(i, c) - f * bv.at(j, c));
            }
        }
    }
    for c in 0..nrhs {
        for i in (0..n).rev() {
            let mut s = bv.at(i, c);
            for l in i + 1..n {
                s -= av.at(i, l) * bv.at(l, c);
            }
            bv.set(i, c, s / av.at(i, i));
        }
    }
}
