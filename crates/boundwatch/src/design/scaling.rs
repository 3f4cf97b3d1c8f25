//! Diagonal scaling of the plant before a design: x = T x̃, ỹ = S y with T, S diagonal
//! powers of two.
//!
//! Invariant: with Ã = T⁻¹ A T, C̃ = S C T and a gain L̃ for (Ã, C̃), the gain L = T L̃ S
//! gives A − L C = T (Ã − L̃ C̃) T⁻¹, so non-negativity and the spectrum are the same in both
//! coordinates. Powers of two make Ã and C̃ exact in f64 (barring overflow or underflow, which
//! the exponent clamp rules out for finite data); the gain is always verified in the original
//! coordinates anyway.

use nalgebra::{DMatrix, DVector};

/// Largest |log₂| of a scale factor.
const MAX_EXPONENT: f64 = 60.0;
/// Weight of the term that fixes the scaling's free common factor (and keeps it moderate).
const REGULARISATION: f64 = 1e-3;

/// A diagonal change of state and output coordinates.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Scaling {
    /// State scale T (n).
    pub t: Vec<f64>,
    /// Output scale S (p).
    pub s: Vec<f64>,
}

impl Scaling {
    /// Balances (A, C): chooses log₂ T and log₂ S by least squares so that the non-zero
    /// off-diagonal entries of T⁻¹ A T and all non-zero entries of S C T are as close to 1 as
    /// a diagonal scaling allows (a Laplacian system, solved directly: no iteration), then
    /// rounds the exponents to integers.
    pub fn balance(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Scaling {
        let (n, p) = (a.nrows(), c.nrows());
        let dim = n + p;
        let mut h = DMatrix::<f64>::from_diagonal_element(dim, dim, REGULARISATION);
        let mut g = DVector::<f64>::zeros(dim);
        // residual α + θ_u − θ_v for a term with coefficient +1 at u and −1 at v (v optional)
        let mut term = |alpha: f64, u: usize, v: Option<usize>, sign_v: f64| {
            h[(u, u)] += 1.0;
            g[u] -= alpha;
            if let Some(v) = v {
                h[(v, v)] += 1.0;
                h[(u, v)] += sign_v;
                h[(v, u)] += sign_v;
                g[v] -= sign_v * alpha;
            }
        };
        for i in 0..n {
            for j in 0..n {
                let x = a[(i, j)].abs();
                if i != j && x > 0.0 && x.is_finite() {
                    // log|a_ij| + τ_j − τ_i
                    term(x.log2(), j, Some(i), -1.0);
                }
            }
        }
        for k in 0..p {
            for j in 0..n {
                let x = c[(k, j)].abs();
                if x > 0.0 && x.is_finite() {
                    // log|c_kj| + σ_k + τ_j
                    term(x.log2(), j, Some(n + k), 1.0);
                }
            }
        }
        let theta = h.cholesky().map(|ch| ch.solve(&g)).unwrap_or_else(|| DVector::zeros(dim));
        let factor = |x: f64| {
            let e = if x.is_finite() { x.round().clamp(-MAX_EXPONENT, MAX_EXPONENT) } else { 0.0 };
            2f64.powi(e as i32)
        };
        Scaling { t: (0..n).map(|i| factor(theta[i])).collect(), s: (0..p).map(|k| factor(theta[n + k])).collect() }
    }

    /// True when every factor is 1 (the scaled problem is the original one).
    pub fn is_identity(&self) -> bool {
        self.t.iter().chain(&self.s).all(|&f| f == 1.0)
    }

    /// (Ã, C̃) = (T⁻¹ A T, S C T).
    pub fn apply(&self, a: &DMatrix<f64>, c: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let at = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * self.t[j] / self.t[i]);
        let ct = DMatrix::from_fn(c.nrows(), c.ncols(), |k, j| c[(k, j)] * self.s[k] * self.t[j]);
        (at, ct)
    }

    /// Whether (Ã, C̃) = [`Scaling::apply`]`(a, c)` represents (a, c) exactly: undoing the
    /// scaling reproduces every entry (powers of two are exact barring underflow).
    pub fn unscale_exactly(&self, a: &DMatrix<f64>, c: &DMatrix<f64>, at: &DMatrix<f64>, ct: &DMatrix<f64>) -> bool {
        let a_ok = (0..a.nrows()).all(|i| (0..a.ncols()).all(|j| at[(i, j)] * self.t[i] / self.t[j] == a[(i, j)]));
        let c_ok = (0..c.nrows()).all(|k| (0..c.ncols()).all(|j| ct[(k, j)] / self.s[k] / self.t[j] == c[(k, j)]));
        a_ok && c_ok
    }

    /// L = T L̃ S, the gain in the original coordinates.
    pub fn unscale_gain(&self, l: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(l.nrows(), l.ncols(), |i, k| l[(i, k)] * self.t[i] * self.s[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balancing_undoes_a_diagonal_similarity_and_preserves_a_minus_lc() {
        let base = DMatrix::from_row_slice(3, 3, &[0.5, 0.3, 0.1, 0.2, 0.4, 0.3, 0.1, 0.2, 0.6]);
        let d = [1.0, 1e5, 1e-4];
        let a = DMatrix::from_fn(3, 3, |i, j| base[(i, j)] * d[i] / d[j]);
        let c = DMatrix::identity(3, 3);
        let sc = Scaling::balance(&a, &c);
        let (at, ct) = sc.apply(&a, &c);
        let spread = |m: &DMatrix<f64>| {
            let nz: Vec<f64> = m.iter().filter(|v| **v != 0.0).map(|v| v.abs()).collect();
            nz.iter().cloned().fold(0.0, f64::max) / nz.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        assert!(spread(&at) < 1e2 && spread(&ct) < 1e2, "{at} {ct}");
        // a gain for the scaled plant maps back with the same A − L C up to the similarity
        let lt = DMatrix::from_fn(3, 3, |i, k| at[(i, k)] / ct[(k, k)]);
        let l = sc.unscale_gain(&lt);
        let ao = &a - &l * &c;
        assert!(ao.amax() <= 1e-9 * a.amax(), "{ao}");
    }

    #[test]
    fn well_scaled_plants_are_left_alone() {
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 1.0, 1.0, 0.5]);
        assert!(Scaling::balance(&a, &DMatrix::identity(2, 2)).is_identity());
    }
}
