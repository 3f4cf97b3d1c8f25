//! Design by linear programming for the positive width dynamics (docs/method.md §8.4), and the LP
//! certificates that tell a true infeasibility from a solver's breakdown.
//!
//! The widths obey e⁺ = M e + N ω with M = A − L C ≥ 0 and N = [I, |L|, I] (ω = widths of
//! f, v, w): a positive system. With X = diag(λ), λ > 0, and Z = X L = Z⁺ − Z⁻ (Z± ≥ 0):
//!
//!   X A − Z C ≥ 0                                    (M ≥ 0, row i scaled by λ_i > 0)
//!   1ᵀ(X A − Z C) − λᵀ + 1ᵀ ≤ −ε 1ᵀ                  (λᵀ(M − I) + 1ᵀ < 0)
//!   λ − γ 1 ≤ −ε 1,   1ᵀ(Z⁺ + Z⁻) − γ 1ᵀ ≤ −ε 1ᵀ     (λᵀ N < γ 1ᵀ, since |Z| ≤ Z⁺ + Z⁻)
//!
//! Why this bounds the ℓ1 gain (checked here, not taken from the sketch): V(e) = λᵀe ≥ 0 for
//! e ≥ 0, and ΔV = λᵀ(M − I)e + λᵀNω < −1ᵀe + γ 1ᵀω; summed from e[0] = 0,
//! Σ‖e[t]‖₁ < γ Σ‖ω[t]‖₁. The second row alone makes λ a linear copositive Lyapunov function,
//! so ρ(M) < 1; conversely, for M ≥ 0 Schur stable, the left Perron vector scaled up
//! satisfies it, so the first two rows are feasible exactly when some L makes A − L C
//! non-negative and Schur stable — the certificate [`diagnose`] uses. Minimising γ gives
//! L = X⁻¹(Z⁺ − Z⁻), verified afterwards like every gain.

use super::attempt::{self, Candidate, Method, Solved, Stop};
use super::outcome::{Constraint, DesignError, SolveStatus};
use super::presolve::{certify_empty_row, presolve, Presolve};
use super::scaling::Scaling;
use super::spectral::spectral_radius_bound;
use super::Gain;
use super::{Failure, Result};
use crate::interval::{dot_allowance, widen_up};
use crate::system::Model;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT, SupportedConeT::ZeroConeT,
};
use nalgebra::DMatrix;

/// A certificate is reported as an infeasibility only when its radius (what it excludes, see
/// [`DesignError::Infeasible`]) is at least this factor times the plant's natural gain scale
/// max(1, max|A|) / min(1, min |C_kj ≠ 0|); smaller radii are reported as numerical failures.
const MIN_RADIUS_FACTOR: f64 = 1e6;

/// Settings of the LP design, with documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LpSettings {
    /// Margin ε of the strict inequalities (stability and the gain bound). Default 1e-7.
    pub margin: f64,
    /// Margin of X A − Z C ≥ margin on the entries the gain can change. Default 1e-7.
    pub nonnegativity_margin: f64,
    /// Interior-point iteration limit. Default 200.
    pub max_iter: u32,
}

impl Default for LpSettings {
    fn default() -> Self {
        LpSettings { margin: 1e-7, nonnegativity_margin: 1e-7, max_iter: 200 }
    }
}

/// Which rows the LP has.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rows {
    /// X A − Z C ≥ 0 only, λ ≥ 1: is (9b) feasible?
    Nonnegativity,
    /// and the stability row: is a non-negative Schur stable A − L C possible?
    Stability,
    /// and the gain rows, minimising γ: the design.
    Gain,
}

/// Variable layout: λ (n), Z⁺ (n×p), Z⁻ (n×p), γ.
struct Vars {
    n: usize,
    p: usize,
}

impl Vars {
    fn lambda(&self, i: usize) -> usize {
        i
    }
    fn zpos(&self, i: usize, k: usize) -> usize {
        self.n + i * self.p + k
    }
    fn zneg(&self, i: usize, k: usize) -> usize {
        self.n + self.n * self.p + i * self.p + k
    }
    fn gamma(&self) -> usize {
        self.n + 2 * self.n * self.p
    }
}

/// The LP's solution in the coordinates it was solved in, with its data (A x + s = b, the
/// first `equalities` rows in the zero cone, the rest non-negative) for certificates.
struct LpSolution {
    status: SolveStatus,
    iterations: u32,
    seconds: f64,
    x: Vec<f64>,
    /// The dual point (a Farkas certificate when the status claims infeasibility).
    z: Vec<f64>,
    /// A as triplets (row, column, value).
    triplets: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    nvar: usize,
}

/// Builds and solves the LP for (a, c) with the given rows; sparse throughout (C's zeros
/// produce no entries). With implicit equalities in `pre`, their affine hulls are equality
/// rows, (Z_i − λ_i l₀) Q = 0, the pinned entries' rows of X A − Z C ≥ 0 are left out and the
/// other margins are at most the presolve's slack (`presolve.rs`).
fn solve(a: &DMatrix<f64>, c: &DMatrix<f64>, rows: Rows, settings: &LpSettings, pre: &Presolve) -> Result<LpSolution> {
    let (n, p) = (a.nrows(), c.nrows());
    let v = Vars { n, p };
    let nvar = v.gamma() + 1;
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut push = |r: usize, col: usize, val: f64| {
        if val != 0.0 {
            ri.push(r);
            ci.push(col);
            vals.push(val);
        }
    };
    let mut row = 0;
    for (i, hull) in pre.rows.iter().enumerate() {
        for col in 0..hull.fixed.ncols() {
            let mut offset = 0.0;
            for k in 0..p {
                let qk = hull.fixed[(k, col)];
                push(row, v.zpos(i, k), qk);
                push(row, v.zneg(i, k), -qk);
                offset += hull.l0[k] * qk;
            }
            push(row, v.lambda(i), -offset);
            b.push(0.0);
            row += 1;
        }
    }
    let equalities = row;
    // λ ≥ 1 (scale-free stand-in for λ > 0), Z± ≥ 0, γ ≥ 0
    for i in 0..n {
        push(row, v.lambda(i), -1.0);
        b.push(-1.0);
        row += 1;
    }
    for col in v.zpos(0, 0)..nvar {
        push(row, col, -1.0);
        b.push(0.0);
        row += 1;
    }
    // column j of C: its non-zeros (k, C_kj)
    let c_cols: Vec<Vec<(usize, f64)>> =
        (0..n).map(|j| (0..p).filter(|&k| c[(k, j)] != 0.0).map(|k| (k, c[(k, j)])).collect()).collect();
    // X A − Z C ≥ margin (entries the gain can change)
    for i in 0..n {
        let margin = pre.rows[i].margin(settings.nonnegativity_margin);
        for j in 0..n {
            if pre.pinned(i, j) {
                continue;
            }
            push(row, v.lambda(i), -a[(i, j)]);
            for &(k, ckj) in &c_cols[j] {
                push(row, v.zpos(i, k), ckj);
                push(row, v.zneg(i, k), -ckj);
            }
            b.push(if c_cols[j].is_empty() { 0.0 } else { -margin });
            row += 1;
        }
    }
    if rows != Rows::Nonnegativity {
        // Σ_i (λ_i A_ij − Σ_k Z_ik C_kj) − λ_j ≤ −1 − ε
        for j in 0..n {
            for i in 0..n {
                let coef = a[(i, j)] - if i == j { 1.0 } else { 0.0 };
                push(row, v.lambda(i), coef);
                for &(k, ckj) in &c_cols[j] {
                    push(row, v.zpos(i, k), -ckj);
                    push(row, v.zneg(i, k), ckj);
                }
            }
            b.push(-1.0 - settings.margin);
            row += 1;
        }
    }
    if rows == Rows::Gain {
        for i in 0..n {
            push(row, v.lambda(i), 1.0);
            push(row, v.gamma(), -1.0);
            b.push(-settings.margin);
            row += 1;
        }
        for k in 0..p {
            for i in 0..n {
                push(row, v.zpos(i, k), 1.0);
                push(row, v.zneg(i, k), 1.0);
            }
            push(row, v.gamma(), -1.0);
            b.push(-settings.margin);
            row += 1;
        }
    }
    let triplets: Vec<(usize, usize, f64)> = (0..ri.len()).map(|e| (ri[e], ci[e], vals[e])).collect();
    let amat = CscMatrix::new_from_triplets(row, nvar, ri, ci, vals);
    let mut q = vec![0.0; nvar];
    if rows == Rows::Gain {
        q[v.gamma()] = 1.0;
    }
    let solver_settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .build()
        .map_err(|e| DesignError::Setup(format!("LP settings rejected: {e:?}")))?;
    let pmat = CscMatrix::zeros((nvar, nvar));
    let mut cones = Vec::new();
    if equalities > 0 {
        cones.push(ZeroConeT(equalities));
    }
    cones.push(NonnegativeConeT(row - equalities));
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, solver_settings)
        .map_err(|e| DesignError::Setup(format!("the LP: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    Ok(LpSolution {
        status: sol.status.into(),
        iterations: sol.iterations,
        seconds: sol.solve_time,
        x: sol.x.clone(),
        z: sol.z.clone(),
        triplets,
        b,
        nvar,
    })
}

/// Checks a Farkas certificate z ≥ 0 of an LP A x ≤ b (no equality rows) in outward-rounded
/// arithmetic: with r = Aᵀz and β ≥ bᵀz, β < 0, every feasible x has rᵀx ≤ β, so
/// Σ |x_c| |r_c| ≥ −β. Returns the radius −β / Σ δ_c (δ_c ≥ |r_c| rigorously): no feasible x
/// has all |x_c| below it (∞ when Aᵀz = 0 exactly); `None` when the certificate does not
/// check.
fn certify_farkas(sol: &LpSolution) -> Option<f64> {
    let z: Vec<f64> = sol.z.iter().map(|v| v.max(0.0)).collect();
    if z.len() != sol.b.len() || z.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let allow = dot_allowance(z.len());
    let (bz, mag) = sol.b.iter().zip(&z).fold((0.0, 0.0), |(s, m), (b, z)| (s + b * z, m + (b * z).abs()));
    let beta = widen_up(bz, allow * mag);
    if beta.is_nan() || beta >= 0.0 {
        return None;
    }
    let (mut r, mut rmag) = (vec![0.0; sol.nvar], vec![0.0; sol.nvar]);
    for &(row, col, val) in &sol.triplets {
        r[col] += val * z[row];
        rmag[col] += (val * z[row]).abs();
    }
    let mut delta = 0.0;
    for (rc, mc) in r.iter().zip(&rmag) {
        let bound = if *mc == 0.0 { 0.0 } else { widen_up(rc.abs(), allow * mc) };
        delta = widen_up(delta + bound, delta * f64::EPSILON);
    }
    if delta == 0.0 {
        return Some(f64::INFINITY);
    }
    let radius = (-beta / delta) * (1.0 - 4.0 * f64::EPSILON);
    (radius > 0.0).then_some(radius)
}

/// The gain L = X⁻¹(Z⁺ − Z⁻) of an LP point (negative parts of Z± clipped), projected onto
/// the affine hulls of the presolve.
fn gain_of(x: &[f64], n: usize, p: usize, pre: &Presolve) -> DMatrix<f64> {
    let v = Vars { n, p };
    let mut l = DMatrix::from_fn(n, p, |i, k| (x[v.zpos(i, k)].max(0.0) - x[v.zneg(i, k)].max(0.0)) / x[v.lambda(i)]);
    pre.project(&mut l);
    l
}

/// What [`diagnose`] concludes.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Diagnosis {
    /// A checked certificate (or an exact argument) shows that no gain meets `constraint`;
    /// `radius` is what it excludes ([`DesignError::Infeasible`]).
    Infeasible { constraint: Constraint, radius: f64 },
    /// The LP found a point: gains with A − L C ≥ 0 and Schur stable exist.
    Feasible,
    /// Nothing was shown either way.
    Unknown,
}

/// Tells a true infeasibility from a solver's breakdown for the plant (a, c) as given.
///
/// Infeasibility is claimed only with a certificate checked in outward-rounded arithmetic
/// against (a, c), or against the balanced plant when balancing is exact (the round trip
/// reproduces every entry; powers of two): the balanced plant is a diagonal similarity of
/// the given one, T⁻¹(A − L C)T = Ã − L̃ C̃ with L̃ = T⁻¹ L S⁻¹, which preserves
/// non-negativity and the spectrum, so no gain exists for one exactly when none exists for
/// the other. In order: (9b) by a column of C that is zero where A is negative (exact), or by
/// the presolve's y ≥ 0 with C y ≈ 0 and a·y < 0 for a row a of A (mapped back to the given
/// coordinates, y = T ỹ, and checked there); stability by A restricted to C's zero columns
/// (A − L C ≥ that matrix ≥ 0 elementwise for every gain, so its spectral radius, proven ≥ 1,
/// bounds ρ(A − L C) from below), or by a Farkas certificate of the LP's first two row
/// blocks without margins.
pub(super) fn diagnose(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Diagnosis {
    let (n, p) = (a.nrows(), c.nrows());
    let zero_column: Vec<bool> = (0..n).map(|j| c.column(j).iter().all(|v| *v == 0.0)).collect();
    for j in (0..n).filter(|&j| zero_column[j]) {
        if (0..n).any(|i| a[(i, j)] < 0.0) {
            return Diagnosis::Infeasible { constraint: Constraint::Nonnegativity, radius: f64::INFINITY };
        }
    }
    let smallest_c = c.iter().filter(|v| **v != 0.0).fold(f64::INFINITY, |m, v| m.min(v.abs()));
    let natural = a.amax().max(1.0) / smallest_c.min(1.0);
    let meaningful = |radius: f64| radius >= MIN_RADIUS_FACTOR * natural;
    let balance = Scaling::balance(a, c);
    let balanced = balance.apply(a, c);
    let exact = !balance.is_identity() && balance.unscale_exactly(a, c, &balanced.0, &balanced.1);
    let mut plants: Vec<(&DMatrix<f64>, &DMatrix<f64>, Option<&Scaling>)> = vec![(a, c, None)];
    if exact {
        plants.push((&balanced.0, &balanced.1, Some(&balance)));
    }
    // (9b), row by row, in the given coordinates
    for &(pa, pc, plan) in &plants {
        let Ok(pre) = presolve(pa, pc) else { continue };
        for (i, y) in &pre.empty {
            let y: Vec<f64> = match plan {
                Some(s) => y.iter().zip(&s.t).map(|(v, t)| v * t).collect(),
                None => y.clone(),
            };
            if let Some(radius) = certify_empty_row(a, c, *i, &y) {
                if meaningful(radius) {
                    return Diagnosis::Infeasible { constraint: Constraint::Nonnegativity, radius };
                }
            }
        }
    }
    // stability: the part of A − L C that no gain changes
    let fixed = DMatrix::from_fn(n, n, |i, j| if zero_column[j] { a[(i, j)] } else { 0.0 });
    if let Ok(bound) = spectral_radius_bound(&fixed) {
        if bound.lower >= 1.0 {
            return Diagnosis::Infeasible { constraint: Constraint::Stability, radius: f64::INFINITY };
        }
    }
    // the exact questions: no margins (the stability row is normalised to −1 already)
    let settings = LpSettings { margin: 0.0, nonnegativity_margin: 0.0, ..LpSettings::default() };
    let none = Presolve::none(n, p);
    let mut feasible = false;
    for &(pa, pc, _) in &plants {
        for rows in [Rows::Nonnegativity, Rows::Stability] {
            let Ok(sol) = solve(pa, pc, rows, &settings, &none) else { continue };
            if sol.status.has_solution() {
                feasible |= rows == Rows::Stability;
                continue;
            }
            if sol.status.claims_infeasible() {
                if let Some(radius) = certify_farkas(&sol) {
                    if meaningful(radius) {
                        let constraint =
                            if rows == Rows::Nonnegativity { Constraint::Nonnegativity } else { Constraint::Stability };
                        return Diagnosis::Infeasible { constraint, radius };
                    }
                }
            }
            break;
        }
    }
    if feasible {
        Diagnosis::Feasible
    } else {
        Diagnosis::Unknown
    }
}

/// The LP design on the plant as given and balanced: the verified gain with γ, or the stop.
pub(super) fn attempt(model: &Model, settings: &LpSettings) -> Result<std::result::Result<Solved, Stop>> {
    let (n, p) = (model.n(), model.p());
    attempt::run(model, Method::Lp, |a, c| {
        let pre = presolve(a, c)?;
        let sol = solve(a, c, Rows::Gain, settings, &pre)?;
        let l = sol.status.has_solution().then(|| gain_of(&sol.x, n, p, &pre));
        Ok(Candidate {
            status: sol.status,
            iterations: sol.iterations,
            seconds: sol.seconds,
            l,
            objective: sol.x.get(Vars { n, p }.gamma()).copied().unwrap_or(f64::NAN),
        })
    })
}

/// Checks the LP settings.
pub(super) fn check_settings(settings: &LpSettings) -> Result<()> {
    for (key, value) in
        [("design.margin", settings.margin), ("design.nonnegativity_margin", settings.nonnegativity_margin)]
    {
        if !(value.is_finite() && value >= 0.0) {
            return Err(Failure::invalid(key, format!("must be finite and ≥ 0, got {value}")));
        }
    }
    Ok(())
}

/// Designs L by the LP (minimum ℓ1-gain bound γ) and verifies it; retried on the balanced
/// plant when the first solve does not give a gain that verifies.
///
/// Errors: `Failure::Input` for bad settings; `DesignError::Infeasible { constraint }` with a
/// checked certificate (`lp::diagnose`); `DesignError::Solver { status, .. }` otherwise.
pub fn design_lp(model: &Model, settings: &LpSettings) -> Result<Gain> {
    check_settings(settings)?;
    match attempt(model, settings)? {
        Ok((gain, objective, balanced)) => Ok(if balanced { gain } else { gain.with_gamma(Some(objective)) }),
        Err(stop) => Err(attempt::explain(model, &[stop])),
    }
}
