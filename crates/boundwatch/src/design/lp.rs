//! Design by linear programming for the positive width dynamics (METHOD §8.4), and the LP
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

use super::attempt::{self, Candidate, Method};
use super::outcome::{Constraint, DesignError, SolveStatus};
use super::Gain;
use crate::error::{Error, Result};
use crate::system::Model;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT};
use nalgebra::DMatrix;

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

/// The LP's solution in the coordinates it was solved in.
struct LpSolution {
    status: SolveStatus,
    iterations: u32,
    seconds: f64,
    x: Vec<f64>,
}

/// Builds and solves the LP for (a, c) with the given rows; sparse throughout (C's zeros
/// produce no entries).
fn solve(a: &DMatrix<f64>, c: &DMatrix<f64>, rows: Rows, settings: &LpSettings) -> Result<LpSolution> {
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
        for j in 0..n {
            push(row, v.lambda(i), -a[(i, j)]);
            for &(k, ckj) in &c_cols[j] {
                push(row, v.zpos(i, k), ckj);
                push(row, v.zneg(i, k), -ckj);
            }
            b.push(if c_cols[j].is_empty() { 0.0 } else { -settings.nonnegativity_margin });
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
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &[NonnegativeConeT(row)], solver_settings)
        .map_err(|e| DesignError::Setup(format!("the LP: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    Ok(LpSolution { status: sol.status.into(), iterations: sol.iterations, seconds: sol.solve_time, x: sol.x.clone() })
}

/// The gain L = X⁻¹(Z⁺ − Z⁻) of an LP point (negative parts of Z± clipped).
fn gain_of(x: &[f64], n: usize, p: usize) -> DMatrix<f64> {
    let v = Vars { n, p };
    DMatrix::from_fn(n, p, |i, k| (x[v.zpos(i, k)].max(0.0) - x[v.zneg(i, k)].max(0.0)) / x[v.lambda(i)])
}

/// Tells a true infeasibility from a solver's breakdown, on (a, c) (any diagonally scaled
/// copy of the plant gives the same answer).
///
/// Returns `Ok(Some(constraint))` when the LP solver certifies that no L meets `constraint`,
/// `Ok(None)` when gains that make A − L C non-negative and Schur stable exist, and
/// `Err(status)` when the LP itself did not conclude.
pub(super) fn diagnose(a: &DMatrix<f64>, c: &DMatrix<f64>) -> std::result::Result<Option<Constraint>, SolveStatus> {
    // the exact questions: no margins (the stability row is normalised to −1 already)
    let settings = LpSettings { margin: 0.0, nonnegativity_margin: 0.0, ..LpSettings::default() };
    let check = |rows| solve(a, c, rows, &settings).map(|s| s.status).unwrap_or(SolveStatus::Unsolved);
    let status = check(Rows::Nonnegativity);
    if status.claims_infeasible() {
        return Ok(Some(Constraint::Nonnegativity));
    }
    if !status.has_solution() {
        return Err(status);
    }
    let status = check(Rows::Stability);
    if status.claims_infeasible() {
        return Ok(Some(Constraint::Stability));
    }
    if !status.has_solution() {
        return Err(status);
    }
    Ok(None)
}

/// Designs L by the LP (minimum ℓ1-gain bound γ) and verifies it; retried on the balanced
/// plant when the first solve does not give a gain that verifies.
///
/// Errors: `Error::Invalid` for bad settings; `DesignError::Infeasible { constraint }` when an
/// LP certifies that no gain exists; `DesignError::Solver { status, .. }` otherwise.
pub fn design_lp(model: &Model, settings: &LpSettings) -> Result<Gain> {
    for (key, value) in
        [("design.margin", settings.margin), ("design.nonnegativity_margin", settings.nonnegativity_margin)]
    {
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::invalid(key, format!("must be finite and ≥ 0, got {value}")));
        }
    }
    let (n, p) = (model.n(), model.p());
    let (gain, objective, balanced) = attempt::run(model, Method::Lp, |a, c| {
        let sol = solve(a, c, Rows::Gain, settings)?;
        let l = sol.status.has_solution().then(|| gain_of(&sol.x, n, p));
        Ok(Candidate {
            status: sol.status,
            iterations: sol.iterations,
            seconds: sol.seconds,
            l,
            objective: sol.x.get(Vars { n, p }.gamma()).copied().unwrap_or(f64::NAN),
        })
    })?;
    Ok(if balanced { gain } else { gain.with_gamma(Some(objective)) })
}
