//! Each routine against a plain reference computed with nalgebra, on random shapes.

use boundwatch_lapack::*;
use nalgebra::DMatrix;
use proptest::prelude::*;

fn c(ch: u8) -> std::os::raw::c_char {
    ch as std::os::raw::c_char
}

fn col_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.as_slice().to_vec()
}

fn mat(rows: usize, cols: usize) -> impl Strategy<Value = DMatrix<f64>> {
    proptest::collection::vec(-2.0f64..2.0, rows * cols).prop_map(move |v| DMatrix::from_column_slice(rows, cols, &v))
}

fn spd(n: usize) -> impl Strategy<Value = DMatrix<f64>> {
    mat(n, n).prop_map(move |m| &m * m.transpose() + DMatrix::identity(n, n) * (n as f64))
}

/// Q diag(values) Qᵀ with Q orthogonal from the QR factorisation of `seed` (n×n).
fn with_spectrum(seed: &DMatrix<f64>, values: &[f64]) -> DMatrix<f64> {
    let n = values.len();
    let q = (seed.view((0, 0), (n, n)).into_owned() + DMatrix::identity(n, n) * 3.0).qr().q();
    &q * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(values)) * q.transpose()
}

/// The spectrum of case `kind`: 0 random (from `seed`), 1 repeated, 2 clustered (gaps 1e-9).
fn spectrum(kind: u8, n: usize) -> Option<Vec<f64>> {
    match kind {
        1 => Some((0..n).map(|i| if i + 1 < n { 1.5 } else { -0.5 }).collect()),
        2 => Some((0..n).map(|i| 1.0 + i as f64 * 1e-9).collect()),
        _ => None,
    }
}

/// ‖QᵀQ − I‖_max ≤ tol.
fn orthonormal_columns(q: &DMatrix<f64>, tol: f64) -> bool {
    (q.transpose() * q - DMatrix::identity(q.ncols(), q.ncols())).amax() <= tol
}

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol * (1.0 + b.amax())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn gemm_matches_reference(m in 1usize..7, n in 1usize..7, k in 1usize..7, ta in any::<bool>(), tb in any::<bool>(), seed in mat(7, 7), beta in -1.0f64..1.0) {
        let a = if ta { seed.view((0, 0), (k, m)).into_owned() } else { seed.view((0, 0), (m, k)).into_owned() };
        let b = if tb { seed.view((0, 0), (n, k)).into_owned() } else { seed.view((0, 0), (k, n)).into_owned() };
        let c0 = seed.view((0, 0), (m, n)).into_owned();
        let opa = if ta { a.transpose() } else { a.clone() };
        let opb = if tb { b.transpose() } else { b.clone() };
        let expect = &opa * &opb * 1.5 + &c0 * beta;
        let (mut cbuf, abuf, bbuf) = (col_major(&c0), col_major(&a), col_major(&b));
        let (mi, ni, ki) = (m as i32, n as i32, k as i32);
        let (lda, ldb) = (a.nrows() as i32, b.nrows() as i32);
        unsafe {
            dgemm_(&c(if ta { b'T' } else { b'N' }), &c(if tb { b'T' } else { b'N' }), &mi, &ni, &ki, &1.5, abuf.as_ptr(), &lda, bbuf.as_ptr(), &ldb, &beta, cbuf.as_mut_ptr(), &mi);
        }
        prop_assert!(close(&DMatrix::from_column_slice(m, n, &cbuf), &expect, 1e-12));
    }

    #[test]
    fn syrk_and_syr2k_update_the_upper_triangle(n in 1usize..7, k in 1usize..7, seed in mat(7, 7), seed2 in mat(7, 7)) {
        let a = seed.view((0, 0), (n, k)).into_owned();
        let b = seed2.view((0, 0), (n, k)).into_owned();
        let c0 = DMatrix::from_fn(n, n, |i, j| (i * 7 + j) as f64 * 0.1);
        let rk = &a * a.transpose() * 2.0 + &c0 * 0.5;
        let r2k = (&a * b.transpose() + &b * a.transpose()) * 2.0 + &c0 * 0.5;
        let (ni, ki) = (n as i32, k as i32);
        let (abuf, bbuf) = (col_major(&a), col_major(&b));
        let mut c1 = col_major(&c0);
        let mut c2 = col_major(&c0);
        unsafe {
            dsyrk_(&c(b'U'), &c(b'N'), &ni, &ki, &2.0, abuf.as_ptr(), &ni, &0.5, c1.as_mut_ptr(), &ni);
            dsyr2k_(&c(b'U'), &c(b'N'), &ni, &ki, &2.0, abuf.as_ptr(), &ni, bbuf.as_ptr(), &ni, &0.5, c2.as_mut_ptr(), &ni);
        }
        let (c1, c2) = (DMatrix::from_column_slice(n, n, &c1), DMatrix::from_column_slice(n, n, &c2));
        for j in 0..n {
            for i in 0..n {
                if i <= j {
                    prop_assert!((c1[(i, j)] - rk[(i, j)]).abs() < 1e-12 * (1.0 + rk.amax()));
                    prop_assert!((c2[(i, j)] - r2k[(i, j)]).abs() < 1e-12 * (1.0 + r2k.amax()));
                } else {
                    prop_assert_eq!(c1[(i, j)], c0[(i, j)]);
                    prop_assert_eq!(c2[(i, j)], c0[(i, j)]);
                }
            }
        }
    }

    #[test]
    fn syevr_gives_ascending_eigenpairs(n in 1usize..8, seed in mat(8, 8), vectors in any::<bool>(), kind in 0u8..3) {
        let m = seed.view((0, 0), (n, n)).into_owned();
        let exact = spectrum(kind, n);
        let sym = match &exact {
            Some(values) => with_spectrum(&seed, values),
            None => &m + m.transpose(),
        };
        let ni = n as i32;
        let mut abuf = col_major(&sym);
        // scramble the lower triangle: only 'U' may be read
        for j in 0..n { for i in j + 1..n { abuf[i + j * n] = f64::NAN; } }
        let (mut w, mut z, mut isuppz) = (vec![0.0; n], vec![0.0; n * n], vec![0; 2 * n]);
        let (mut work, mut iwork, mut mcount, mut info) = (vec![0.0; 1], vec![0; 1], 0, 0);
        let jobz = c(if vectors { b'V' } else { b'N' });
        unsafe {
            dsyevr_(&jobz, &c(b'A'), &c(b'U'), &ni, abuf.as_mut_ptr(), &ni, &0.0, &0.0, &0, &0, &-1.0, &mut mcount, w.as_mut_ptr(), z.as_mut_ptr(), &ni, isuppz.as_mut_ptr(), work.as_mut_ptr(), &-1, iwork.as_mut_ptr(), &-1, &mut info);
            prop_assert_eq!(info, 0);
            let (lw, liw) = (work[0] as i32, iwork[0]);
            prop_assert!(lw >= 1 && liw >= 1);
            work.resize(lw as usize, 0.0);
            iwork.resize(liw as usize, 0);
            dsyevr_(&jobz, &c(b'A'), &c(b'U'), &ni, abuf.as_mut_ptr(), &ni, &0.0, &0.0, &0, &0, &-1.0, &mut mcount, w.as_mut_ptr(), z.as_mut_ptr(), &ni, isuppz.as_mut_ptr(), work.as_mut_ptr(), &lw, iwork.as_mut_ptr(), &liw, &mut info);
        }
        prop_assert_eq!(info, 0);
        prop_assert_eq!(mcount, ni);
        prop_assert!(w.windows(2).all(|p| p[0] <= p[1]));
        let mut reference: Vec<f64> = sym.symmetric_eigenvalues().iter().copied().collect();
        reference.sort_by(f64::total_cmp);
        for (x, y) in w.iter().zip(&reference) { prop_assert!((x - y).abs() < 1e-10); }
        if let Some(mut values) = exact {
            values.sort_by(f64::total_cmp);
            for (x, y) in w.iter().zip(&values) { prop_assert!((x - y).abs() < 1e-12, "{} vs {}", x, y); }
        }
        if vectors {
            let zm = DMatrix::from_column_slice(n, n, &z);
            // Z = 0 would pass A Z = Z Λ: the eigenvectors must be orthonormal, also for
            // repeated and clustered eigenvalues
            prop_assert!(orthonormal_columns(&zm, 1e-12), "ZᵀZ ≠ I");
            let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(w.clone()));
            prop_assert!(close(&(&sym * &zm), &(&zm * lam), 1e-10));
        }
    }

    #[test]
    fn potrf_potrs_solve_spd_systems(n in 1usize..8, a in spd(8), rhs in mat(8, 3)) {
        let a = a.view((0, 0), (n, n)).into_owned();
        let b = rhs.view((0, 0), (n, 3)).into_owned();
        let ni = n as i32;
        let mut abuf = col_major(&a);
        let mut bbuf = col_major(&b);
        let mut info = 0;
        unsafe {
            dpotrf_(&c(b'L'), &ni, abuf.as_mut_ptr(), &ni, &mut info);
            prop_assert_eq!(info, 0);
            dpotrs_(&c(b'L'), &ni, &3, abuf.as_ptr(), &ni, bbuf.as_mut_ptr(), &ni, &mut info);
        }
        prop_assert_eq!(info, 0);
        let x = DMatrix::from_column_slice(n, 3, &bbuf);
        prop_assert!(close(&(&a * x), &b, 1e-10));
    }

    #[test]
    fn gesdd_and_gesvd_reconstruct(n in 1usize..8, seed in mat(8, 8), qr in any::<bool>(), kind in 0u8..3) {
        // repeated (with a zero: rank-deficient) and clustered singular values as well
        let exact = spectrum(kind, n).map(|v| v.iter().map(|x| x.abs().min(1.0) * (x.signum() + 1.0) / 2.0).collect::<Vec<_>>());
        let a = match &exact {
            Some(values) => with_spectrum(&seed, values),
            None => seed.view((0, 0), (n, n)).into_owned(),
        };
        let ni = n as i32;
        let mut abuf = col_major(&a);
        let (mut s, mut u, mut vt) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
        let (mut work, mut iwork, mut info) = (vec![0.0; 1], vec![0; 8 * n], 0);
        let sj = c(b'S');
        for pass in 0..2 {
            let lwork = if pass == 0 { -1 } else { work.len() as i32 };
            unsafe {
                if qr {
                    dgesvd_(&sj, &sj, &ni, &ni, abuf.as_mut_ptr(), &ni, s.as_mut_ptr(), u.as_mut_ptr(), &ni, vt.as_mut_ptr(), &ni, work.as_mut_ptr(), &lwork, &mut info);
                } else {
                    dgesdd_(&sj, &ni, &ni, abuf.as_mut_ptr(), &ni, s.as_mut_ptr(), u.as_mut_ptr(), &ni, vt.as_mut_ptr(), &ni, work.as_mut_ptr(), &lwork, iwork.as_mut_ptr(), &mut info);
                }
            }
            prop_assert_eq!(info, 0);
            if pass == 0 { let lw = work[0] as usize; prop_assert!(lw >= 1); work.resize(lw, 0.0); }
        }
        prop_assert!(s.windows(2).all(|p| p[0] >= p[1]));
        let (um, vm) = (DMatrix::from_column_slice(n, n, &u), DMatrix::from_column_slice(n, n, &vt));
        let sm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(s.clone()));
        prop_assert!(orthonormal_columns(&um, 1e-12), "UᵀU ≠ I");
        prop_assert!(orthonormal_columns(&vm.transpose(), 1e-12), "V Vᵀ ≠ I");
        if let Some(mut values) = exact {
            values.sort_by(|x, y| y.total_cmp(x));
            for (x, y) in s.iter().zip(&values) { prop_assert!((x - y).abs() < 1e-12, "{} vs {}", x, y); }
        }
        prop_assert!(close(&(um * sm * vm), &a, 1e-10));
    }

    #[test]
    fn gesv_gemv_symv_match_reference(n in 1usize..7, seed in mat(7, 7), x in mat(7, 1)) {
        let a = seed.view((0, 0), (n, n)).into_owned() + DMatrix::identity(n, n) * 5.0;
        let xv = x.view((0, 0), (n, 1)).into_owned();
        let ni = n as i32;
        let mut y = vec![1.0; n];
        unsafe { dgemv_(&c(b'T'), &ni, &ni, &2.0, col_major(&a).as_ptr(), &ni, xv.as_ptr(), &1, &0.5, y.as_mut_ptr(), &1); }
        let expect = a.transpose() * &xv * 2.0 + DMatrix::from_element(n, 1, 0.5);
        prop_assert!(close(&DMatrix::from_column_slice(n, 1, &y), &expect, 1e-12));
        let sym = &a + a.transpose();
        let mut ys = vec![0.0; n];
        unsafe { dsymv_(&c(b'U'), &ni, &1.0, col_major(&sym).as_ptr(), &ni, xv.as_ptr(), &1, &0.0, ys.as_mut_ptr(), &1); }
        prop_assert!(close(&DMatrix::from_column_slice(n, 1, &ys), &(&sym * &xv), 1e-12));
        let mut abuf = col_major(&a);
        let mut bbuf = xv.as_slice().to_vec();
        let (mut ipiv, mut info) = (vec![0; n], 0);
        unsafe { dgesv_(&ni, &1, abuf.as_mut_ptr(), &ni, ipiv.as_mut_ptr(), bbuf.as_mut_ptr(), &ni, &mut info); }
        prop_assert_eq!(info, 0);
        prop_assert!(close(&(&a * DMatrix::from_column_slice(n, 1, &bbuf)), &xv, 1e-10));
    }
}

#[test]
fn failures_are_reported_through_info() {
    let mut info = 0;
    // not positive definite
    let mut a = vec![1.0, 2.0, 2.0, 1.0];
    unsafe { dpotrf_(&c(b'L'), &2, a.as_mut_ptr(), &2, &mut info) };
    assert_eq!(info, 2);
    // bad uplo
    unsafe { dpotrf_(&c(b'X'), &2, a.as_mut_ptr(), &2, &mut info) };
    assert_eq!(info, -1);
    // lda too small
    unsafe { dpotrf_(&c(b'L'), &2, a.as_mut_ptr(), &1, &mut info) };
    assert_eq!(info, -4);
    // singular LU
    let mut s = vec![0.0; 4];
    let mut b = vec![1.0, 1.0];
    let mut ipiv = vec![0; 2];
    unsafe { dgesv_(&2, &1, s.as_mut_ptr(), &2, ipiv.as_mut_ptr(), b.as_mut_ptr(), &2, &mut info) };
    assert_eq!(info, 1);
    // NaN input to the eigen solver, then an unsupported range
    let eigenvalues_info = |range: u8| {
        let mut a = vec![f64::NAN; 4];
        let (mut w, mut z, mut isuppz, mut work, mut iwork, mut m, mut info) =
            (vec![0.0; 2], vec![0.0; 4], vec![0; 4], vec![0.0; 64], vec![0; 32], 0, 0);
        unsafe {
            dsyevr_(
                &c(b'N'),
                &c(range),
                &c(b'U'),
                &2,
                a.as_mut_ptr(),
                &2,
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &2,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &64,
                iwork.as_mut_ptr(),
                &32,
                &mut info,
            )
        };
        info
    };
    assert!(eigenvalues_info(b'A') > 0);
    assert_eq!(eigenvalues_info(b'I'), -2);
    assert!(link() != 0);
}
