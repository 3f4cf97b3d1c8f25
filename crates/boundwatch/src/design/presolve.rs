//! Presolve of (9b): the entries of A − L C that every admissible gain makes zero.
//!
//! Row i of (9b) asks l C ≤ a for l = row i of L and a = row i of A: a polyhedron F_i in R^p.
//! Some of its constraints can hold with equality on all of F_i ("implicit equalities"): a
//! row of C with entries of both signs where A_ij = 0 in two of its columns pins an entry of
//! L from both sides, and a row of A proportional to a row of C pins that row of L. F_i then
//! has no interior, so a margin X_ij ≥ ε > 0 on such an entry makes the design problem
//! infeasible although gains exist, and an interior-point method without a margin works at
//! the edge of an empty interior. This is why plants with A = 0, nearly zero A or mixed-sign
//! rows of C stopped (`InsufficientProgress`, `PrimalInfeasible`) where an optimum exists.
//!
//! The presolve finds, per row, the set E of implicit equalities and the affine hull of F_i:
//! l = l₀ + (a vector orthogonal to range(C_E)). The designs then impose that hull as
//! equality constraints (consistent and linearly independent by construction: one per
//! direction of an orthonormal basis of range(C_E)), drop the (9b) rows of the entries in E
//! (they are zero on the hull) and keep a margin on the others no larger than the slack the
//! presolve found, so that the reduced problem has an interior. Each LP of the presolve,
//!
//!   minimise σ  subject to  z·gⱼ − σ s ≤ bⱼ  (j remaining),  σ ≥ −1,
//!
//! (l = l₀ + z Nᵀ, gⱼ = Nᵀ Cⱼ, bⱼ = aⱼ − l₀ Cⱼ, s = max_j |a_j|, or 1 for a zero row) has an interior whatever
//! the data. σ* < 0 shows a point of the hull with every remaining slack ≥ |σ*| s; σ* ≈ 0
//! has a dual solution supported on implicit equalities (an interior-point solution lies in
//! the relative interior of the dual optimal face, so its support is all of them), which are
//! added to E; σ* > 0 shows F_i empty. Every gain is verified afterwards in any case: the
//! presolve only shapes the problem the solver sees.

use super::outcome::{DesignError, SolveStatus};
use super::Result;
use crate::interval::{dot_allowance, widen_up};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT};
use nalgebra::DMatrix;

/// |σ*| ≤ PIN_TOLERANCE (in units of the row's scale s = max_j |A_ij|): the interior is at
/// most this thin and the active constraints are treated as implicit equalities. Well below
/// the verification's tolerance for negative round-off (1e-9 · max(1, max|A|)), so that the
/// hull's point violates no constraint by more than round-off.
const PIN_TOLERANCE: f64 = 1e-10;
/// A dual value above this fraction of the largest marks an active constraint.
const SUPPORT: f64 = 1e-6;
/// Relative size below which a singular value of C_E counts as zero.
const RANK_TOLERANCE: f64 = 1e-9;

/// The presolve of one row of (9b).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RowPresolve {
    /// Per column j: whether A_ij − l C_j = 0 on all of F_i (an implicit equality).
    pub pinned: Vec<bool>,
    /// A point of the affine hull of F_i (p entries).
    pub l0: Vec<f64>,
    /// An orthonormal basis (p × q) of range(C_E): l − l₀ is orthogonal to each column.
    pub fixed: DMatrix<f64>,
    /// A lower bound, in units of A, on the slack that a point of the hull leaves on every
    /// remaining constraint (∞ when none remains).
    pub slack: f64,
}

impl RowPresolve {
    /// No implicit equality (the problem as given).
    fn free(n: usize, p: usize) -> RowPresolve {
        RowPresolve { pinned: vec![false; n], l0: vec![0.0; p], fixed: DMatrix::zeros(p, 0), slack: f64::INFINITY }
    }

    /// Whether the row has implicit equalities.
    pub fn has_pins(&self) -> bool {
        self.fixed.ncols() > 0
    }

    /// The margin for the row's remaining (9b) entries: `requested`, but no more than half the
    /// slack the presolve found (X_ij = p_i (A_ij − l C_j) with p_i ≥ 1).
    pub fn margin(&self, requested: f64) -> f64 {
        requested.min(0.5 * self.slack)
    }

    /// Projects row i of a gain onto the affine hull: l ← l − ((l − l₀) Q) Qᵀ, Q = `fixed`.
    pub fn project(&self, l: &mut [f64]) {
        let q = &self.fixed;
        for col in 0..q.ncols() {
            let along: f64 = (0..l.len()).map(|k| (l[k] - self.l0[k]) * q[(k, col)]).sum();
            for (k, lk) in l.iter_mut().enumerate() {
                *lk -= along * q[(k, col)];
            }
        }
    }
}

/// The presolve of (9b) for every row, and the certificates it found.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Presolve {
    /// One entry per row of A.
    pub rows: Vec<RowPresolve>,
    /// Rows shown empty: (row, y ≥ 0 with C y ≈ 0 and a·y < 0), in the coordinates presolved.
    pub empty: Vec<(usize, Vec<f64>)>,
}

impl Presolve {
    /// No implicit equality in any row: the problem as given.
    pub fn none(n: usize, p: usize) -> Presolve {
        Presolve { rows: vec![RowPresolve::free(n, p); n], empty: Vec::new() }
    }

    /// Whether entry (i, j) of A − L C is pinned at zero.
    pub fn pinned(&self, i: usize, j: usize) -> bool {
        self.rows[i].pinned[j]
    }

    /// Projects every row of `l` onto its affine hull (exact on the pinned entries up to the
    /// rounding of the projection).
    pub fn project(&self, l: &mut DMatrix<f64>) {
        for (i, row) in self.rows.iter().enumerate() {
            if row.has_pins() {
                let mut li: Vec<f64> = l.row(i).iter().copied().collect();
                row.project(&mut li);
                for (k, v) in li.into_iter().enumerate() {
                    l[(i, k)] = v;
                }
            }
        }
    }
}

/// Presolves (9b) for (a, c).
///
/// Rows need no LP when C admits u with u Cⱼ > 0 in every non-zero column (then l = −t u
/// leaves every slack positive for t large: no implicit equality anywhere), which a
/// least-squares u shows for full-row-rank C with a positive combination (C = I and most
/// measured plants). A row whose LP does not conclude is left as given.
///
/// Errors: only `DesignError::Setup` when the solver refuses the data.
pub(super) fn presolve(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<Presolve> {
    let (n, p) = (a.nrows(), c.nrows());
    let columns: Vec<usize> = (0..n).filter(|&j| c.column(j).iter().any(|v| *v != 0.0)).collect();
    let mut out = Presolve { rows: vec![RowPresolve::free(n, p); n], empty: Vec::new() };
    if columns.is_empty() || pointed(c, &columns) {
        return Ok(out);
    }
    for i in 0..n {
        let row: Vec<f64> = a.row(i).iter().copied().collect();
        // the row's own scale: a badly scaled plant has rows of very different sizes, and a
        // thin interior is thin relative to its row
        let scale = a.row(i).amax();
        let scale = if scale > 0.0 { scale } else { 1.0 };
        match presolve_row(&row, c, &columns, scale)? {
            RowOutcome::Presolved(r) => out.rows[i] = r,
            RowOutcome::Empty(y) => out.empty.push((i, y)),
            RowOutcome::Unresolved => {}
        }
    }
    Ok(out)
}

/// Whether some u has u Cⱼ > 0 for every listed column (tested with the least-squares
/// solution of u C_J = 1, a sufficient test).
fn pointed(c: &DMatrix<f64>, columns: &[usize]) -> bool {
    let cj = DMatrix::from_fn(c.nrows(), columns.len(), |k, j| c[(k, columns[j])]);
    let ones = DMatrix::from_element(1, columns.len(), 1.0);
    let Ok(u) = cj.transpose().svd(true, true).solve(&ones.transpose(), 1e-12) else {
        return false;
    };
    let values = u.transpose() * &cj;
    values.iter().zip(columns).all(|(v, &j)| *v > 1e-6 * c.column(j).norm() * u.norm())
}

enum RowOutcome {
    Presolved(RowPresolve),
    /// F_i is empty: y ≥ 0 (n entries) with C y ≈ 0 and a·y < 0.
    Empty(Vec<f64>),
    Unresolved,
}

/// The affine hull of {l : l C_E = a_E}: (l₀, Q orthonormal basis of range(C_E), N its
/// orthonormal complement).
fn hull(a_row: &[f64], c: &DMatrix<f64>, pinned: &[usize]) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    let p = c.nrows();
    if pinned.is_empty() {
        return (vec![0.0; p], DMatrix::zeros(p, 0), DMatrix::identity(p, p));
    }
    let ce = DMatrix::from_fn(p, pinned.len(), |k, j| c[(k, pinned[j])]);
    // a full orthonormal basis of R^p ordered by singular value of C_E
    let gram = &ce * ce.transpose();
    let eig = gram.symmetric_eigen();
    let largest = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
    let rank = order.iter().filter(|&&k| eig.eigenvalues[k] > (RANK_TOLERANCE * RANK_TOLERANCE) * largest).count();
    let q = DMatrix::from_fn(p, rank, |r, col| eig.eigenvectors[(r, order[col])]);
    let nspace = DMatrix::from_fn(p, p - rank, |r, col| eig.eigenvectors[(r, order[rank + col])]);
    // l₀: the least-norm solution of l C_E = a_E, by QR-free normal equations on the range
    // basis (l₀ = w Qᵀ, w (Qᵀ C_E) = a_E), with one step of refinement
    let ae = DMatrix::from_fn(1, pinned.len(), |_, j| a_row[pinned[j]]);
    let reduced = q.transpose() * &ce; // rank × |E|, full row rank
    let solve = |rhs: &DMatrix<f64>| -> DMatrix<f64> {
        let m = &reduced * reduced.transpose();
        match m.clone().cholesky() {
            Some(ch) => ch.solve(&(&reduced * rhs.transpose())).transpose() * q.transpose(),
            None => DMatrix::zeros(1, p),
        }
    };
    let mut l0 = solve(&ae);
    let residual = &ae - &l0 * &ce;
    l0 += solve(&residual);
    (l0.iter().copied().collect(), q, nspace)
}

fn presolve_row(a_row: &[f64], c: &DMatrix<f64>, columns: &[usize], scale: f64) -> Result<RowOutcome> {
    let (n, p) = (c.ncols(), c.nrows());
    let mut pinned: Vec<usize> = Vec::new();
    for _ in 0..=columns.len() {
        let (l0, q, nspace) = hull(a_row, c, &pinned);
        let r = nspace.ncols();
        // remaining constraints z·g_j ≤ b_j; those with g_j ≈ 0 are constants
        let mut constant_slack = f64::INFINITY;
        let mut newly = Vec::new();
        let mut active: Vec<(usize, Vec<f64>, f64)> = Vec::new();
        for &j in columns.iter().filter(|j| !pinned.contains(j)) {
            let cj = c.column(j);
            let b = a_row[j] - (0..p).map(|k| l0[k] * cj[k]).sum::<f64>();
            let g: Vec<f64> = (0..r).map(|col| nspace.column(col).dot(&cj)).collect();
            let gnorm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if r == 0 || gnorm <= RANK_TOLERANCE * cj.norm() {
                if b < -PIN_TOLERANCE * scale {
                    return Ok(if pinned.is_empty() { RowOutcome::Empty(unit(n, j)) } else { RowOutcome::Unresolved });
                }
                if b <= PIN_TOLERANCE * scale {
                    newly.push(j);
                } else {
                    constant_slack = constant_slack.min(b);
                }
            } else {
                active.push((j, g, b));
            }
        }
        let done = |pinned: Vec<usize>, slack: f64| {
            let mut mask = vec![false; n];
            for &j in &pinned {
                mask[j] = true;
            }
            RowOutcome::Presolved(RowPresolve { pinned: mask, l0: l0.clone(), fixed: q.clone(), slack })
        };
        if active.is_empty() {
            pinned.extend(newly);
            // the hull may have changed only if new pins enlarged range(C_E): recompute once
            let (l0, q, _) = hull(a_row, c, &pinned);
            let mut mask = vec![false; n];
            for &j in &pinned {
                mask[j] = true;
            }
            return Ok(RowOutcome::Presolved(RowPresolve { pinned: mask, l0, fixed: q, slack: constant_slack }));
        }
        let Some((sigma, duals)) = min_violation(&active, r, scale)? else {
            return Ok(RowOutcome::Unresolved);
        };
        if sigma < -PIN_TOLERANCE {
            if !newly.is_empty() {
                pinned.extend(newly);
                continue;
            }
            return Ok(done(pinned, (-sigma * scale).min(constant_slack)));
        }
        if sigma > PIN_TOLERANCE {
            if !pinned.is_empty() {
                return Ok(RowOutcome::Unresolved);
            }
            let mut y = vec![0.0; n];
            for ((j, _, _), d) in active.iter().zip(&duals) {
                y[*j] = d.max(0.0);
            }
            return Ok(RowOutcome::Empty(y));
        }
        let largest = duals.iter().cloned().fold(0.0, f64::max);
        let support: Vec<usize> =
            active.iter().zip(&duals).filter(|(_, d)| **d > SUPPORT * largest).map(|((j, _, _), _)| *j).collect();
        if support.is_empty() && newly.is_empty() {
            return Ok(RowOutcome::Unresolved);
        }
        pinned.extend(newly);
        pinned.extend(support);
    }
    Ok(RowOutcome::Unresolved)
}

fn unit(n: usize, j: usize) -> Vec<f64> {
    let mut y = vec![0.0; n];
    y[j] = 1.0;
    y
}

/// Solves min σ s.t. z·g_j − σ s ≤ b_j, σ ≥ −1; returns σ* and the duals of the listed
/// constraints, or `None` when the LP did not conclude.
fn min_violation(active: &[(usize, Vec<f64>, f64)], r: usize, scale: f64) -> Result<Option<(f64, Vec<f64>)>> {
    let nvar = r + 1;
    let (mut ri, mut ci, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (row, (_, g, bj)) in active.iter().enumerate() {
        for (col, v) in g.iter().enumerate() {
            if *v != 0.0 {
                ri.push(row);
                ci.push(col);
                vals.push(*v);
            }
        }
        ri.push(row);
        ci.push(r);
        vals.push(-1.0);
        b.push(bj / scale);
    }
    // −σ ≤ 1
    ri.push(active.len());
    ci.push(r);
    vals.push(-1.0);
    b.push(1.0);
    let rows = active.len() + 1;
    // the rows in units of s: z·g_j/s − σ ≤ b_j/s keeps σ dimensionless
    for (k, row) in ri.iter().enumerate() {
        if ci[k] < r && *row < active.len() {
            vals[k] /= scale;
        }
    }
    let amat = CscMatrix::new_from_triplets(rows, nvar, ri, ci, vals);
    let pmat = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[r] = 1.0;
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .map_err(|e| DesignError::Setup(format!("presolve LP settings rejected: {e:?}")))?;
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &[NonnegativeConeT(rows)], settings)
        .map_err(|e| DesignError::Setup(format!("the presolve LP: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    if !SolveStatus::from(sol.status).has_solution() {
        return Ok(None);
    }
    Ok(Some((sol.x[r], sol.z[..active.len()].to_vec())))
}

/// Checks, in outward-rounded arithmetic on (a, c) as given, that y ≥ 0 proves row i of
/// (9b) empty: for every l with l C ≤ a (row i of A), l·(C y) ≤ a·y ≤ β < 0, so
/// Σ_k |l_k| δ_k ≥ −β with δ_k ≥ |(C y)_k|. Returns the radius −β / Σ δ_k: no gain whose
/// row i has max_k |l_k| below it satisfies the row (∞ when C y = 0 exactly), or `None`
/// when the certificate does not check.
pub(super) fn certify_empty_row(a: &DMatrix<f64>, c: &DMatrix<f64>, i: usize, y: &[f64]) -> Option<f64> {
    let (n, p) = (a.ncols(), c.nrows());
    if y.len() != n || y.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return None;
    }
    let allow = dot_allowance(n);
    let (mut ay, mut mag) = (0.0, 0.0);
    for j in 0..n {
        ay += a[(i, j)] * y[j];
        mag += (a[(i, j)] * y[j]).abs();
    }
    let beta = widen_up(ay, allow * mag);
    if beta.is_nan() || beta >= 0.0 {
        return None;
    }
    let mut delta = 0.0;
    for k in 0..p {
        let (mut s, mut m) = (0.0, 0.0);
        for j in 0..n {
            s += c[(k, j)] * y[j];
            m += (c[(k, j)] * y[j]).abs();
        }
        // |(C y)_k| ≤ |s| + rounding, and an exactly zero product of exact zeros stays 0
        let bound = if m == 0.0 { 0.0 } else { widen_up(s.abs(), allow * m) };
        delta = widen_up(delta + bound, delta * f64::EPSILON);
    }
    if delta == 0.0 {
        return Some(f64::INFINITY);
    }
    // a lower bound on −β / δ
    let radius = (-beta / delta) * (1.0 - 4.0 * f64::EPSILON);
    (radius > 0.0).then_some(radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_sign_rows_pin_the_gain() {
        // s20261595's structure: every entry of L is bounded from both sides by one value
        let a = DMatrix::from_row_slice(2, 2, &[-0.9, 0.009375, 1.77, -0.0184375]);
        let c = DMatrix::from_row_slice(1, 2, &[3.0, -0.03125]);
        let pre = presolve(&a, &c).unwrap();
        assert!(pre.empty.is_empty());
        for (i, expected) in [(0, -0.3), (1, 0.59)] {
            let row = &pre.rows[i];
            assert_eq!(row.pinned, vec![true, true]);
            assert_eq!(row.fixed.ncols(), 1);
            assert!((row.l0[0] - expected).abs() < 1e-12, "{:?}", row.l0);
        }
        let mut l = DMatrix::from_row_slice(2, 1, &[0.1, 0.2]);
        pre.project(&mut l);
        let ao = &a - &l * &c;
        assert!(ao.amax() < 1e-15, "{ao}");
    }

    #[test]
    fn a_zero_plant_pins_one_column_of_the_gain() {
        // s20261285's structure: a row of C with both signs and A = 0 force L_·1 = 0
        let a = DMatrix::zeros(3, 3);
        let c = DMatrix::from_row_slice(2, 3, &[-2.5, 0.3, -7.0, 0.0, 0.0, 0.03125]);
        let pre = presolve(&a, &c).unwrap();
        for row in &pre.rows {
            assert_eq!(row.pinned, vec![true, true, false]);
            assert_eq!(row.fixed.ncols(), 1);
            assert!(row.fixed[(1, 0)].abs() < 1e-12 && row.slack > 0.0);
        }
    }

    #[test]
    fn identity_measurements_need_no_presolve() {
        let a = DMatrix::from_row_slice(2, 2, &[0.5, -0.3, 0.4, 0.2]);
        let pre = presolve(&a, &DMatrix::identity(2, 2)).unwrap();
        assert!(pre.rows.iter().all(|r| !r.has_pins()) && pre.empty.is_empty());
    }

    #[test]
    fn an_empty_row_is_certified() {
        // row 0: l ≥ 1 from column 1 (−1·l ≤ −1) and l ≤ 0 from column 2
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.5, 0.5]);
        let c = DMatrix::from_row_slice(1, 2, &[-1.0, 1.0]);
        let pre = presolve(&a, &c).unwrap();
        assert_eq!(pre.empty.len(), 1);
        let (i, y) = pre.empty.first().expect("row 0 is empty");
        assert_eq!(*i, 0);
        let radius = certify_empty_row(&a, &c, *i, y).expect("the certificate checks");
        assert!(radius > 1e6, "{radius}");
        // a wrong certificate is refused
        assert!(certify_empty_row(&a, &c, 0, &[0.0, 1.0]).is_none());
    }
}
