//! Zero-order-hold discretisation with a rigorous error bound.
//!
//! For ẋ = A_c x + B_c u with u held constant over each sampling period Ts, the sampled plant
//! is x\[t+1\] = A x\[t\] + B u\[t\] with A = e^{A_c Ts} and B = ∫₀^Ts e^{A_c s} ds B_c; both are
//! blocks of the exponential of the augmented matrix
//!
//! ```text
//!     exp( [A_c B_c; 0 0] Ts ) = [A B; 0 I].
//! ```
//!
//! Invariant: [`zoh`] returns midpoint matrices Â, B̂ and elementwise radii ΔA, ΔB with
//! |A − Â| ≤ ΔA and |B − B̂| ≤ ΔB for the *exact* A and B of the given f64 entries of A_c,
//! B_c and Ts, in spite of floating point. The exponential is enclosed by scaling and
//! squaring in outward-rounded interval arithmetic: X = M / 2^s with ‖X‖∞ ≤ ½, the Taylor
//! polynomial of degree [`TAYLOR_DEGREE`] in intervals plus the remainder bound
//! ‖X‖^{K+1} / ((K+1)! (1 − ‖X‖/(K+2))) on every entry, then s interval squarings. Every
//! interval operation rounds its lower end down and its upper end up by one step
//! (`next_down` / `next_up` of the round-to-nearest result), which contains the exact
//! value because round-to-nearest is within half a unit of it.

use crate::check::{InputError, Result};
use nalgebra::DMatrix;

/// Degree of the Taylor polynomial; with ‖X‖∞ ≤ ½ its remainder is below 2⁻⁷⁵.
pub const TAYLOR_DEGREE: usize = 18;

/// Most squarings accepted (‖A_c Ts‖∞ up to about 2^60): beyond, the exponential overflows
/// or underflows f64 anyway.
const MAX_SQUARINGS: i32 = 64;

/// A closed interval [lo, hi] of reals with f64 ends.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Interval {
    lo: f64,
    hi: f64,
}

impl Interval {
    const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

    fn point(v: f64) -> Interval {
        Interval { lo: v, hi: v }
    }

    fn add(self, o: Interval) -> Interval {
        // adding an exact zero is exact
        if o == Interval::ZERO {
            return self;
        }
        if self == Interval::ZERO {
            return o;
        }
        Interval { lo: (self.lo + o.lo).next_down(), hi: (self.hi + o.hi).next_up() }
    }

    fn mul(self, o: Interval) -> Interval {
        // an exactly zero factor gives an exactly zero product; otherwise every product is
        // rounded outward (also a product that underflowed to zero)
        if self == Interval::ZERO || o == Interval::ZERO {
            return Interval::ZERO;
        }
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        Interval { lo: lo.next_down(), hi: hi.next_up() }
    }

    /// max |v| over the interval.
    fn magnitude(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
}

/// A square interval matrix, row-major.
#[derive(Debug, Clone)]
struct IntervalMatrix {
    n: usize,
    v: Vec<Interval>,
}

impl IntervalMatrix {
    fn identity(n: usize) -> Self {
        let mut v = vec![Interval::ZERO; n * n];
        for i in 0..n {
            v[i * n + i] = Interval::point(1.0);
        }
        IntervalMatrix { n, v }
    }

    fn product(&self, o: &IntervalMatrix) -> IntervalMatrix {
        let n = self.n;
        let mut v = vec![Interval::ZERO; n * n];
        for i in 0..n {
            for k in 0..n {
                let a = self.v[i * n + k];
                if a == Interval::ZERO {
                    continue;
                }
                for j in 0..n {
                    let b = o.v[k * n + j];
                    if b != Interval::ZERO {
                        v[i * n + j] = v[i * n + j].add(a.mul(b));
                    }
                }
            }
        }
        IntervalMatrix { n, v }
    }

    fn scale(&self, s: Interval) -> IntervalMatrix {
        IntervalMatrix { n: self.n, v: self.v.iter().map(|x| x.mul(s)).collect() }
    }

    fn add(&self, o: &IntervalMatrix) -> IntervalMatrix {
        IntervalMatrix { n: self.n, v: self.v.iter().zip(&o.v).map(|(a, b)| a.add(*b)).collect() }
    }

    /// An upper bound on ‖X‖∞ = max_i Σ_j |X_ij| over every X in the interval matrix.
    fn norm_inf_upper(&self) -> f64 {
        let n = self.n;
        (0..n)
            .map(|i| self.v[i * n..(i + 1) * n].iter().fold(0.0f64, |s, x| (s + x.magnitude()).next_up()))
            .fold(0.0, f64::max)
    }

    fn is_finite(&self) -> bool {
        self.v.iter().all(|x| x.lo.is_finite() && x.hi.is_finite())
    }
}

/// An interval enclosure of e^M for a square f64 matrix M (row-major, N × N): the exact
/// exponential lies entrywise in the returned [lower, upper]. `None` when an end overflows.
fn exp_enclosure(m: &IntervalMatrix) -> Option<IntervalMatrix> {
    let n = m.n;
    let norm = m.norm_inf_upper();
    if !norm.is_finite() {
        return None;
    }
    // smallest s with norm / 2^s ≤ ½
    let mut s = 0i32;
    while norm * 0.5f64.powi(s) > 0.5 {
        s += 1;
        if s > MAX_SQUARINGS {
            return None;
        }
    }
    // X = M / 2^s: 2^−s is exact, the product rounded outward
    let x = m.scale(Interval::point(0.5f64.powi(s)));
    let x_norm = x.norm_inf_upper();
    // T = Σ_{k ≤ K} X^k / k!, term by term in intervals
    let mut sum = IntervalMatrix::identity(n);
    let mut term = IntervalMatrix::identity(n);
    for k in 1..=TAYLOR_DEGREE {
        let inv_k = Interval { lo: (1.0 / k as f64).next_down(), hi: (1.0 / k as f64).next_up() };
        term = term.product(&x).scale(inv_k);
        sum = sum.add(&term);
    }
    // remainder: ‖Σ_{k > K} X^k/k!‖∞ ≤ ‖X‖^{K+1}/(K+1)! · 1/(1 − ‖X‖/(K+2)), rounded up; each
    // entry of the remainder is bounded by its norm
    let mut rem = 1.0f64;
    for k in 1..=TAYLOR_DEGREE + 1 {
        rem = (rem * x_norm).next_up();
        rem = (rem / k as f64).next_up();
    }
    let tail = (1.0 - x_norm / (TAYLOR_DEGREE + 2) as f64).next_down().next_down();
    let rem = (rem / tail).next_up();
    // every power X^k is exactly zero where no path of non-zero entries leads from column j to
    // row i (i ≠ j): the remainder lives only on the reachable pattern, so structural zeros
    // (the augmented matrix's last rows, a zero input column) stay exact
    let reach = reachable(&x);
    for (e, r) in sum.v.iter_mut().zip(&reach) {
        if *r {
            *e = e.add(Interval { lo: -rem, hi: rem });
        }
    }
    for _ in 0..s {
        sum = sum.product(&sum);
        if !sum.is_finite() {
            return None;
        }
    }
    sum.is_finite().then_some(sum)
}

/// Row-major N × N: true where (i, j) is on the diagonal or row i is reachable from column j
/// through non-zero entries of `x` (the transitive closure of its pattern).
fn reachable(x: &IntervalMatrix) -> Vec<bool> {
    let n = x.n;
    let mut r: Vec<bool> = (0..n * n).map(|k| k / n == k % n || x.v[k] != Interval::ZERO).collect();
    for k in 0..n {
        for i in 0..n {
            if r[i * n + k] {
                for j in 0..n {
                    if r[k * n + j] {
                        r[i * n + j] = true;
                    }
                }
            }
        }
    }
    r
}

/// The zero-order-hold sampled plant: midpoints and elementwise error radii.
///
/// Invariant: the exact A = e^{A_c Ts} and B = ∫₀^Ts e^{A_c s} ds B_c (of the given f64
/// entries) satisfy |A − a| ≤ a_error and |B − b| ≤ b_error entrywise.
#[derive(Debug, Clone, PartialEq)]
pub struct Zoh {
    /// Â (n × n), the midpoint of the enclosure of e^{A_c Ts}.
    pub a: DMatrix<f64>,
    /// ΔA ≥ 0 (n × n).
    pub a_error: DMatrix<f64>,
    /// B̂ (n × m), the midpoint of the enclosure of ∫₀^Ts e^{A_c s} ds B_c.
    pub b: DMatrix<f64>,
    /// ΔB ≥ 0 (n × m).
    pub b_error: DMatrix<f64>,
}

/// Midpoint and radius of [lo, hi], the radius rounded up so that [mid − r, mid + r] ⊇ [lo, hi].
fn midpoint_radius(x: Interval) -> (f64, f64) {
    let mid = x.lo + 0.5 * (x.hi - x.lo);
    let mid = if mid.is_finite() { mid } else { 0.5 * x.lo + 0.5 * x.hi };
    let r = (x.hi - mid).next_up().max((mid - x.lo).next_up());
    (mid, if x.lo == x.hi && mid == x.lo { 0.0 } else { r })
}

/// Zero-order-hold discretisation of ẋ = A_c x + B_c u at sampling time `ts`, with a rigorous
/// elementwise error bound (see the module docs). Errors name `plant.continuous.*` or
/// `plant.ts`; the computation is bounded (at most `MAX_SQUARINGS` = 64 squarings).
pub fn zoh(ac: &DMatrix<f64>, bc: &DMatrix<f64>, ts: f64) -> Result<Zoh> {
    zoh_over(ac, bc, ts, ts)
}

/// [`zoh`] for every sampling interval τ ∈ [`shortest`, `longest`] at once: the returned
/// midpoints and radii contain the exact e^{A_c τ} and ∫₀^τ e^{A_c s} ds B_c of every such τ
/// (the augmented matrix is [A_c B_c; 0 0]·[shortest, longest] in interval arithmetic, and
/// interval arithmetic contains each member's value). With `shortest = longest` it is [`zoh`].
/// Errors as for [`zoh`], and `plant.ts` when the range is not 0 < shortest ≤ longest.
pub fn zoh_over(ac: &DMatrix<f64>, bc: &DMatrix<f64>, shortest: f64, longest: f64) -> Result<Zoh> {
    let n = ac.nrows();
    if ac.ncols() != n || n == 0 {
        return Err(InputError::invalid("plant.continuous.a", "must be square and non-empty"));
    }
    if bc.nrows() != n && bc.ncols() > 0 {
        return Err(InputError::invalid("plant.continuous.b", format!("must have {n} rows, got {}", bc.nrows())));
    }
    for ts in [shortest, longest] {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(InputError::invalid("plant.ts", format!("must be finite and > 0, got {ts}")));
        }
    }
    if shortest > longest {
        return Err(InputError::invalid(
            "plant.ts",
            format!("the sampling intervals [{shortest}, {longest}] need shortest ≤ longest"),
        ));
    }
    super::check_matrix("plant.continuous.a", ac)?;
    super::check_matrix("plant.continuous.b", bc)?;
    let m = bc.ncols();
    let size = n + m;
    let mut aug = IntervalMatrix { n: size, v: vec![Interval::ZERO; size * size] };
    let t = Interval { lo: shortest, hi: longest };
    for i in 0..n {
        for j in 0..n {
            aug.v[i * size + j] = Interval::point(ac[(i, j)]).mul(t);
        }
        for j in 0..m {
            aug.v[i * size + n + j] = Interval::point(bc[(i, j)]).mul(t);
        }
    }
    if !aug.is_finite() {
        return Err(InputError::invalid(
            "plant.continuous",
            "A_c·ts or B_c·ts overflows f64; check the entries and ts",
        ));
    }
    let ex = exp_enclosure(&aug).ok_or_else(|| {
        InputError::invalid(
            "plant.continuous",
            "the matrix exponential of [A_c B_c; 0 0]·ts overflows f64; check A_c, B_c and ts",
        )
    })?;
    let split = |rows: usize, cols: usize, col0: usize| {
        let mut mid = DMatrix::zeros(rows, cols);
        let mut rad = DMatrix::zeros(rows, cols);
        for i in 0..rows {
            for j in 0..cols {
                let (c, r) = midpoint_radius(ex.v[i * size + col0 + j]);
                mid[(i, j)] = c;
                rad[(i, j)] = r;
            }
        }
        (mid, rad)
    };
    let (a, a_error) = split(n, n, 0);
    let (b, b_error) = split(n, m, n);
    Ok(Zoh { a, a_error, b, b_error })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_is_exact_up_to_its_radius() {
        let ac = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let bc = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let z = zoh(&ac, &bc, 0.1).unwrap();
        // A = [1 0.1; 0 1], B = [0.005; 0.1]: the nearest f64 of each is inside the enclosure
        for (mid, rad, exact) in [
            (z.a[(0, 0)], z.a_error[(0, 0)], 1.0),
            (z.a[(0, 1)], z.a_error[(0, 1)], 0.1),
            (z.a[(1, 0)], z.a_error[(1, 0)], 0.0),
            (z.b[(0, 0)], z.b_error[(0, 0)], 0.005),
            (z.b[(1, 0)], z.b_error[(1, 0)], 0.1),
        ] {
            assert!(rad < 1e-15, "radius {rad:e}");
            assert!((mid - exact).abs() <= rad + 1e-17, "{mid} ± {rad:e} vs {exact}");
        }
    }

    #[test]
    fn stiff_scalar_encloses_e_to_the_minus_40() {
        // e^−40 = 4.248354255291588995329234782858658e−18; the bracketing f64 neighbours are
        // below and above it
        let z = zoh(&DMatrix::from_element(1, 1, -20.0), &DMatrix::zeros(1, 0), 2.0).unwrap();
        let (mid, rad) = (z.a[(0, 0)], z.a_error[(0, 0)]);
        let below = 4.248354255291588e-18;
        let above = 4.24835425529159e-18;
        assert!(below < above);
        assert!(mid - rad <= below && above <= mid + rad, "{mid:e} ± {rad:e}");
        assert!(rad < 1e-11 * mid, "relative radius {:e}", rad / mid);
    }

    #[test]
    fn structural_zeros_stay_exact() {
        // a zero input column and a decoupled state: exactly zero blocks, zero radii
        let ac = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let bc = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let z = zoh(&ac, &bc, 0.3).unwrap();
        assert_eq!((z.a[(0, 1)], z.a_error[(0, 1)], z.a[(1, 0)], z.a_error[(1, 0)]), (0.0, 0.0, 0.0, 0.0));
        assert_eq!((z.b[(1, 0)], z.b_error[(1, 0)]), (0.0, 0.0));
        assert!(z.b.column(1).iter().chain(z.b_error.column(1).iter()).all(|v| *v == 0.0));
        assert!(z.b_error[(0, 0)] > 0.0 && z.b_error[(0, 0)] < 1e-12, "{:e}", z.b_error[(0, 0)]);
    }

    #[test]
    fn a_range_of_intervals_contains_each_of_its_members() {
        // a damped oscillator driven through B_c: every τ in the range, its ends included
        let ac = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
        let bc = DMatrix::from_row_slice(2, 1, &[0.0, 2.0]);
        let range = zoh_over(&ac, &bc, 0.04, 0.06).unwrap();
        for k in 0..=20 {
            let tau = 0.04 + 0.001 * k as f64;
            let z = zoh(&ac, &bc, tau.min(0.06)).unwrap();
            for (mid, rad, zm, zr) in
                [(&range.a, &range.a_error, &z.a, &z.a_error), (&range.b, &range.b_error, &z.b, &z.b_error)]
            {
                for i in 0..mid.len() {
                    assert!((zm[i] - mid[i]).abs() + zr[i] <= rad[i], "τ = {tau}: entry {i}");
                }
            }
        }
        // about |A_c| · (longest − shortest) / 2 wide, not more than twice that
        assert!(range.a_error[(0, 1)] > 0.009 && range.a_error[(0, 1)] < 0.02, "{}", range.a_error[(0, 1)]);
        assert!(zoh_over(&ac, &bc, 0.06, 0.04).is_err());
        assert_eq!(zoh_over(&ac, &bc, 0.05, 0.05).unwrap(), zoh(&ac, &bc, 0.05).unwrap());
    }

    #[test]
    fn overflow_is_an_error() {
        let e = zoh(&DMatrix::from_element(1, 1, 800.0), &DMatrix::zeros(1, 0), 1.0).unwrap_err();
        assert!(e.to_string().contains("overflows"), "{e}");
        let e = zoh(&DMatrix::from_element(1, 1, 1e308), &DMatrix::zeros(1, 0), 10.0).unwrap_err();
        assert!(e.to_string().contains("overflows"), "{e}");
    }

    #[test]
    fn a_defective_block_has_the_exact_exponential_inside() {
        // A_c = [λ 1; 0 λ]: e^{A_c t} = e^{λt} [1 t; 0 1]
        let (lambda, t) = (-3.0, 0.5);
        let ac = DMatrix::from_row_slice(2, 2, &[lambda, 1.0, 0.0, lambda]);
        let z = zoh(&ac, &DMatrix::zeros(2, 0), t).unwrap();
        let e = (lambda * t).exp();
        // libm's exp is within an ulp: allow that beside the radius
        let slack = 4.0 * f64::EPSILON * e;
        assert!((z.a[(0, 0)] - e).abs() <= z.a_error[(0, 0)] + slack);
        assert!((z.a[(0, 1)] - t * e).abs() <= z.a_error[(0, 1)] + slack);
        assert!(z.a[(1, 0)].abs() <= z.a_error[(1, 0)]);
        assert!(z.a_error.max() < 1e-14);
    }
}
