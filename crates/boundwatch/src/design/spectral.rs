//! Spectral radii and norms that always terminate.
//!
//! The certificate a gain needs is an *upper* bound on the spectral radius of a non-negative
//! matrix. [`spectral_radius_bound`] gives one for every non-negative input in a bounded number
//! of steps: by the Collatz–Wielandt formula, ρ(M) ≤ max_i (M v)_i / v_i for every positive
//! vector v, whatever v is; power iteration only makes the bound tighter. Each ratio is rounded
//! upward, so the bound holds for the exact matrix entries, not only in exact arithmetic.
//! [`spectral_radius`] (any square matrix, an estimate for tests and scaling) and
//! [`positive_hinf_gain`] are built on bounded iterations as well.

use super::{Failure, Result};
#[cfg(not(feature = "std"))]
use crate::float::CoreFloat as _;
use crate::interval::{dot_allowance, widen_down, widen_up};
use alloc::{format, vec, vec::Vec};
use nalgebra::DMatrix;

/// Iteration cap of the power iteration behind [`spectral_radius_bound`], before the work cap.
pub const MAX_POWER_ITERATIONS: usize = 20_000;
/// Work cap of the power iteration: at most this many multiply–adds in total.
const MAX_POWER_WORK: usize = 400_000_000;
/// Stop when the Collatz–Wielandt upper and lower bounds agree to this relative gap.
const POWER_TOLERANCE: f64 = 1e-10;
/// Stop when the best upper bound has not improved (relatively, by this much) for
/// `STALL_WINDOW` iterations.
const STALL_TOLERANCE: f64 = 1e-13;
const STALL_WINDOW: usize = 200;
/// Smallest entry of the (max-normalised) iteration vector: keeps v positive.
const FLOOR: f64 = 1e-15;
/// Entries of v below this are left out of the lower bound's support.
const SUPPORT: f64 = 1e-8;

/// A rigorous enclosure of the spectral radius of a non-negative matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralBound {
    /// ρ(M) ≤ upper (rounded upward: holds for the exact entries of M).
    pub upper: f64,
    /// lower ≤ ρ(M) (the largest diagonal entry, or a Collatz–Wielandt lower bound on the
    /// support of the iteration vector, rounded downward).
    pub lower: f64,
    /// Power iterations used.
    pub iterations: usize,
}

/// Encloses ρ(M) for a non-negative square matrix M, in a bounded number of steps.
///
/// Invariant: `lower ≤ ρ(M) ≤ upper` for the exact real entries of `m`. Assumption: every
/// entry is finite and ≥ 0 (checked; a `Failure::Input` names the first offending entry).
/// The iteration stops when the bounds agree to 1e-10 relative, when the upper bound stalls,
/// or after at most [`MAX_POWER_ITERATIONS`] (fewer for large n: ≤ 4·10⁸ multiply–adds); the
/// bound is valid at every stage, the cap only limits how tight it is.
pub fn spectral_radius_bound(m: &DMatrix<f64>) -> Result<SpectralBound> {
    let n = m.nrows();
    if m.ncols() != n {
        return Err(Failure::invalid("matrix", format!("must be square, got {}×{}", n, m.ncols())));
    }
    if let Some(k) = m.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        let (i, j) = (k % n.max(1), k / n.max(1));
        return Err(Failure::invalid(
            format!("matrix[{i}][{j}]"),
            format!("must be finite and non-negative for a spectral radius bound, got {}", m[k]),
        ));
    }
    if n == 0 {
        return Ok(SpectralBound { upper: 0.0, lower: 0.0, iterations: 0 });
    }
    let allow = dot_allowance(n);
    let cap = MAX_POWER_ITERATIONS.min(MAX_POWER_WORK / (n * n)).max(50);
    // the lower bound uses v restricted to its entries ≥ SUPPORT (a non-negative vector v'
    // with M v' ≥ μ v' proves ρ ≥ μ); M (v − v') ≤ SUPPORT · (row sums), rounded up
    let row_sums: Vec<f64> =
        (0..n).map(|i| widen_up(m.row(i).sum() * SUPPORT, allow * m.row(i).sum() * SUPPORT)).collect();
    let diagonal = (0..n).map(|i| m[(i, i)]).fold(0.0, f64::max);
    let mut v = vec![1.0; n];
    let mut w = vec![0.0; n];
    // ρ(M) ≥ max_i M_ii for M ≥ 0
    let (mut best_upper, mut best_lower) = (f64::INFINITY, diagonal);
    let (mut last_gain_at, mut iterations) = (0, 0);
    while iterations < cap {
        iterations += 1;
        // w = M v (column-major sweep: vectorises), then the ratios, rounded outward
        w.iter_mut().for_each(|x| *x = 0.0);
        for (j, &vj) in v.iter().enumerate() {
            for (wi, &mij) in w.iter_mut().zip(m.column(j).iter()) {
                *wi += mij * vj;
            }
        }
        let (mut upper, mut lower) = (0.0f64, f64::INFINITY);
        for ((&wi, &vi), &ri) in w.iter().zip(&v).zip(&row_sums) {
            let hi = widen_up(wi, allow * wi) / vi;
            upper = upper.max(hi.next_up());
            if vi >= SUPPORT {
                let lo = (widen_down(wi, allow * wi) - ri).max(0.0) / vi;
                lower = lower.min(if lo > 0.0 { lo.next_down() } else { 0.0 });
            }
        }
        if upper < best_upper * (1.0 - STALL_TOLERANCE) {
            last_gain_at = iterations;
        }
        best_upper = best_upper.min(upper);
        best_lower = best_lower.max(lower);
        if best_upper - best_lower <= POWER_TOLERANCE * best_upper || iterations - last_gain_at > STALL_WINDOW {
            break;
        }
        // v ← normalise(M v + μ v): the shift μ > 0 makes the iteration converge also for
        // periodic (cyclic) matrices; the floor keeps v positive.
        let shift = 0.5 * upper;
        let mut top = 0.0f64;
        for (vi, &wi) in v.iter_mut().zip(&w) {
            *vi = wi + shift * *vi;
            top = top.max(*vi);
        }
        if !(top.is_finite() && top > 0.0) {
            break; // M v = 0 for positive v: M = 0, and the bound above is already 0
        }
        for vi in v.iter_mut() {
            *vi = (*vi / top).max(FLOOR);
        }
    }
    Ok(SpectralBound { upper: best_upper, lower: best_lower.min(best_upper), iterations })
}

/// Largest modulus of the eigenvalues of a square matrix: an estimate (not a certificate).
///
/// Uses the real Schur form with an iteration cap (100 QR sweeps per row); if that does not
/// converge, returns the rigorous upper bound ρ(|M|) ≥ ρ(M) of [`spectral_radius_bound`].
/// Infinity for a matrix with a non-finite entry. Always terminates.
#[cfg(feature = "std")]
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    if m.iter().any(|v| !v.is_finite()) || m.nrows() != m.ncols() {
        return f64::INFINITY;
    }
    let cap = 100 * m.nrows().max(10);
    match nalgebra::Schur::try_new(m.clone(), f64::EPSILON, cap) {
        Some(schur) => schur.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max),
        None => spectral_radius_bound(&m.abs()).map(|b| b.upper).unwrap_or(f64::INFINITY),
    }
}

/// ‖(I − M)⁻¹ [I, K, I]‖₂ for M ≥ 0 with ρ(M) < 1 and K ≥ 0: the zero-frequency gain of the
/// positive system δx⁺ = M δx + [I, K, I] ξ, which is its H∞ norm.
///
/// The spectral norm is computed as √ρ(X Xᵀ) with X = |(I − M)⁻¹ [I, K, I]| (non-negative
/// in exact arithmetic) through [`spectral_radius_bound`], so it terminates on every input;
/// the inverse itself is an ordinary f64 LU solve (a reported number, not a certificate).
/// Infinity if I − M is singular or the result is not finite.
pub fn positive_hinf_gain(m: &DMatrix<f64>, k: &DMatrix<f64>) -> f64 {
    let n = m.nrows();
    let p = k.ncols();
    let mut d = DMatrix::zeros(n, 2 * n + p);
    d.view_mut((0, 0), (n, n)).fill_with_identity();
    d.view_mut((0, n), (n, p)).copy_from(k);
    d.view_mut((0, n + p), (n, n)).fill_with_identity();
    let Some(x) = (DMatrix::identity(n, n) - m).lu().solve(&d) else {
        return f64::INFINITY;
    };
    let x = x.abs();
    let gram = &x * x.transpose();
    match spectral_radius_bound(&gram) {
        Ok(b) => b.upper.sqrt(),
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::Rng;
    use proptest::test_runner::{RngAlgorithm, TestRng};

    #[test]
    fn permutation_and_scaled_identity_are_exact() {
        let perm = DMatrix::from_fn(5, 5, |i, j| if j == (i + 1) % 5 { 1.0 } else { 0.0 });
        let b = spectral_radius_bound(&perm).unwrap();
        assert!(b.lower <= 1.0 && b.upper >= 1.0 && b.upper < 1.0 + 1e-12, "{b:?}");
        let b = spectral_radius_bound(&DMatrix::from_diagonal_element(3, 3, 0.25)).unwrap();
        assert!(b.upper >= 0.25 && b.upper < 0.25 * (1.0 + 1e-12), "{b:?}");
    }

    #[test]
    fn reducible_and_nilpotent_matrices_get_tight_bounds() {
        // triangular: ρ = 0.9 with an eigenvector that is not positive
        let m = DMatrix::from_row_slice(2, 2, &[0.9, 1.0, 0.0, 0.5]);
        let b = spectral_radius_bound(&m).unwrap();
        assert!(b.upper >= 0.9 && b.upper < 0.9 + 1e-9, "{b:?}");
        // nilpotent: ρ = 0
        let m = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let b = spectral_radius_bound(&m).unwrap();
        assert!(b.lower == 0.0 && b.upper < 1e-6, "{b:?}");
        // the zero matrix: only the underflow allowance remains
        assert!(spectral_radius_bound(&DMatrix::zeros(3, 3)).unwrap().upper < 1e-290);
    }

    #[test]
    fn negative_or_nan_entries_are_named() {
        let mut m = DMatrix::from_element(2, 2, 0.1);
        m[(1, 0)] = -0.1;
        let e = spectral_radius_bound(&m).unwrap_err().to_string();
        assert!(e.contains("matrix[1][0]") && e.contains("non-negative"), "{e}");
        m[(1, 0)] = f64::NAN;
        assert!(spectral_radius_bound(&m).is_err());
    }

    #[test]
    fn bound_encloses_the_eigenvalues_of_random_positive_matrices() {
        // a fixed sequence (proptest's deterministic generator): the same matrices every run
        let mut rng = TestRng::deterministic_rng(RngAlgorithm::ChaCha);
        let mut unit = || (rng.next_u64() >> 11) as f64 / ((1u64 << 53) - 1) as f64;
        for n in [1usize, 2, 3, 5, 8, 13] {
            for _ in 0..20 {
                let m = DMatrix::from_fn(n, n, |_, _| if unit() < 0.4 { 0.0 } else { unit() });
                let b = spectral_radius_bound(&m).unwrap();
                let exact = m.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
                assert!(b.lower <= exact * (1.0 + 1e-12) + 1e-300, "{b:?} vs {exact}");
                assert!(b.upper >= exact * (1.0 - 1e-12), "{b:?} vs {exact}");
                assert!(b.upper <= exact + 1e-6 * exact.max(1e-3), "loose: {b:?} vs {exact}");
            }
        }
    }

    #[test]
    fn estimate_terminates_on_the_matrices_that_hang_plain_qr() {
        let m = DMatrix::from_diagonal_element(3, 3, 0.25);
        assert!((spectral_radius(&m) - 0.25).abs() < 1e-12);
        assert_eq!(spectral_radius(&DMatrix::from_element(2, 2, f64::NAN)), f64::INFINITY);
    }

    #[test]
    fn positive_gain_of_a_scalar_system() {
        // δx⁺ = 0.5 δx + [1, 2, 1] ξ: (1 − 0.5)⁻¹ ‖[1, 2, 1]‖₂ = 2 √6
        let g = positive_hinf_gain(&DMatrix::from_element(1, 1, 0.5), &DMatrix::from_element(1, 1, 2.0));
        assert!((g - 2.0 * 6f64.sqrt()).abs() < 1e-9, "{g}");
    }
}
