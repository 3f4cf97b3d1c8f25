//! The BLAS and LAPACK routines that Clarabel's SDP code calls, in pure Rust.
//!
//! Clarabel reaches dense linear algebra through the `blas`/`lapack` crates, which only
//! declare the Fortran symbols (`dgemm_`, `dsyevr_`, ...). This crate defines those symbols,
//! so the solver links and runs on a machine without any BLAS or LAPACK library.
//!
//! Conventions follow the reference implementations: column-major storage, 32-bit integers,
//! every argument passed by pointer, workspace queries (`lwork = -1`) answered through
//! `work[0]` / `iwork[0]`, and problems reported through `info` (negative: the position of
//! an invalid argument; positive: a numerical failure), never by a panic. The BLAS routines
//! have no `info`: on an invalid argument they leave their output untouched.
//!
//! Factorisations are computed with `nalgebra`; the level-3 BLAS kernels are plain loops,
//! which is what the small dense blocks of an observer-design SDP need.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments, clippy::needless_range_loop)]

mod blas3;
mod dense;
mod factor;

pub use blas3::{dgemm_, dgemv_, dsymv_, dsyr2k_, dsyrk_};
pub use factor::{dgesdd_, dgesv_, dgesvd_, dpotrf_, dpotrs_, dsyevr_, MAX_SWEEPS};

/// Forces the linker to keep this crate's symbols; call it once from code that links Clarabel.
#[inline(never)]
pub fn link() -> usize {
    // Taking the address of each routine keeps the object file in the link.
    let routines: [usize; 11] = [
        dgemm_ as *const () as usize,
        dgemv_ as *const () as usize,
        dsymv_ as *const () as usize,
        dsyrk_ as *const () as usize,
        dsyr2k_ as *const () as usize,
        dsyevr_ as *const () as usize,
        dpotrf_ as *const () as usize,
        dpotrs_ as *const () as usize,
        dgesdd_ as *const () as usize,
        dgesvd_ as *const () as usize,
        dgesv_ as *const () as usize,
    ];
    routines.iter().fold(0, |acc, r| acc ^ r)
}
