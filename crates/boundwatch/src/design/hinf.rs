//! Theorem 4 (METHOD §4) as a semidefinite program solved by Clarabel.
//!
//! Variables x = [ρ, p (n), G⁺ (n×p), G⁻ (n×p)], all G entries ≥ 0, and
//!   P A − (G⁺ − G⁻) C ≥ 0 elementwise                                   (9b)
//!   [[P − I, 0, Xᵀ], [0, ρI, D̂ᵀ], [X, D̂, P]] ⪰ ε I,  X = P A − (G⁺−G⁻) C,
//!   D̂ = [P, G⁺ + G⁻, P]                                                  (9c)
//! minimising ρ. The strict inequality of (9c) is imposed with the margin ε, and (9c) is
//! solved in its exactly equivalent reduced form of dimension 3n + p (see [`solve`]).
//! Clarabel's chordal decomposition splits the PSD cone into cliques; profiling n = 16 puts
//! ≈ 80 % of the time in its sparse LDL factorisation of the KKT system and ≈ 3 % in the
//! LAPACK shim's kernels.

use super::attempt::{self, Candidate, Method};
use super::outcome::{DesignError, SolveStatus};
use super::Gain;
use crate::error::{Error, Result};
use crate::system::Model;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT, SupportedConeT::PSDTriangleConeT,
};
use nalgebra::DMatrix;

/// Settings of the Theorem 4 design, with documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfSettings {
    /// Margin ε for the strict LMI (9c): the matrix must be ⪰ ε I. Default 1e-7.
    pub margin: f64,
    /// Margin for (9b): P A − G C ≥ this margin on every entry that the gain can change
    /// (column j of C non-zero), so that the solver's tolerance cannot leave A − L C with
    /// negative round-off. Default 1e-7.
    pub nonnegativity_margin: f64,
    /// Interior-point iteration limit. Default 200.
    pub max_iter: u32,
}

impl Default for HinfSettings {
    fn default() -> Self {
        HinfSettings { margin: 1e-7, nonnegativity_margin: 1e-7, max_iter: 200 }
    }
}

/// Index of the upper-triangular entry (r ≤ c) in Clarabel's column-major svec.
fn svec_index(r: usize, c: usize) -> usize {
    debug_assert!(r <= c);
    c * (c + 1) / 2 + r
}

/// Sparse rows collected as triplets: constraint row, variable, coefficient.
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    fn push(&mut self, row: usize, col: usize, val: f64) {
        if val != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(val);
        }
    }
}

/// Variable layout.
#[derive(Clone, Copy)]
struct Vars {
    n: usize,
    p: usize,
}

impl Vars {
    fn rho(&self) -> usize {
        0
    }
    fn p(&self, i: usize) -> usize {
        1 + i
    }
    fn gpos(&self, i: usize, k: usize) -> usize {
        1 + self.n + i * self.p + k
    }
    fn gneg(&self, i: usize, k: usize) -> usize {
        1 + self.n + self.n * self.p + i * self.p + k
    }
    fn count(&self) -> usize {
        1 + self.n + 2 * self.n * self.p
    }
}

/// Solves Theorem 4 for `model` and verifies the resulting gain.
///
/// The SDP is solved for the plant as given; if that gives no gain that verifies (a solver
/// status without a solution, or a solution whose gain fails the checks even after
/// polishing), it is solved again for the balanced plant (`scaling.rs`). `AlmostSolved`
/// is accepted only when the gain verifies, and recorded in [`Gain::solve`]. `rho` is the
/// solver's ρ when the plant as given was solved (`None` after balancing: ρ then refers to
/// other coordinates; `hinf_gain` is the true H∞ gain of the returned L in both cases).
///
/// Errors: `Error::Invalid` for bad settings; `DesignError::Infeasible { constraint }` when an
/// LP certifies that no gain exists; `DesignError::Solver { status, .. }` otherwise.
pub fn design_hinf(model: &Model, settings: &HinfSettings) -> Result<Gain> {
    if !(settings.margin.is_finite() && settings.margin >= 0.0) {
        return Err(Error::invalid("design.margin", format!("must be finite and ≥ 0, got {}", settings.margin)));
    }
    if !(settings.nonnegativity_margin.is_finite() && settings.nonnegativity_margin >= 0.0) {
        return Err(Error::invalid(
            "design.nonnegativity_margin",
            format!("must be finite and ≥ 0, got {}", settings.nonnegativity_margin),
        ));
    }
    // keep the pure-Rust LAPACK routines in the link
    std::hint::black_box(boundwatch_lapack::link());
    let (gain, rho, balanced) = attempt::run(model, Method::Hinf, |a, c| solve(a, c, settings))?;
    let mut gain = gain;
    if !balanced {
        gain.rho = Some(rho);
    }
    Ok(gain)
}

/// The SDP's constraint rows under construction: A x + s = b in Clarabel's form, with the
/// variables laid out by `v`.
struct Sdp<'a> {
    v: Vars,
    a: &'a DMatrix<f64>,
    c: &'a DMatrix<f64>,
    t: Triplets,
    b: Vec<f64>,
}

impl Sdp<'_> {
    /// sign · X_ij into `row`, X_ij = p_i A_ij − Σ_k (G⁺_ik − G⁻_ik) C_kj.
    fn add_x(&mut self, row: usize, i: usize, j: usize, sign: f64) {
        let (v, a, c) = (self.v, self.a, self.c);
        self.t.push(row, v.p(i), sign * a[(i, j)]);
        for k in 0..v.p {
            self.t.push(row, v.gpos(i, k), -sign * c[(k, j)]);
            self.t.push(row, v.gneg(i, k), sign * c[(k, j)]);
        }
    }

    /// The rows of the nonnegative cone: G± ≥ 0 (−g + s = 0, s ≥ 0) and (9b), X_ij ≥ margin
    /// where a gain can move X_ij (else ≥ 0). Returns the row count.
    fn nonnegativity_rows(&mut self, settings: &HinfSettings) -> usize {
        let (v, c) = (self.v, self.c);
        let (n, p) = (v.n, v.p);
        let mut row = 0;
        for i in 0..n {
            for k in 0..p {
                self.t.push(row, v.gpos(i, k), -1.0);
                self.b.push(0.0);
                row += 1;
                self.t.push(row, v.gneg(i, k), -1.0);
                self.b.push(0.0);
                row += 1;
            }
        }
        for i in 0..n {
            for j in 0..n {
                self.add_x(row, i, j, -1.0);
                let adjustable = (0..p).any(|k| c[(k, j)] != 0.0);
                self.b.push(if adjustable { -settings.nonnegativity_margin } else { 0.0 });
                row += 1;
            }
        }
        row
    }

    /// The rows of (9c), reduced: the columns of D̂ for δf and δw are equal (both P), so an
    /// orthogonal change of the ξ coordinates, (ξ_f, ξ_w) → ((ξ_f + ξ_w)/√2, (ξ_f − ξ_w)/√2), turns
    /// D̂ into [√2 P, G⁺ + G⁻, 0] and splits off a block ρ I_n that only asks ρ ≥ ε (implied by the
    /// remaining ρ I). The LMI is therefore exactly
    ///   [[P − I, 0, Xᵀ], [0, ρ I_{n+p}, D̂ᵀ], [X, D̂, P]] ⪰ ε I,  D̂ = [√2 P, G⁺ + G⁻],
    /// of dimension 3n + p instead of 4n + p, with the same feasible set and optimum. Clarabel
    /// form, after the rows already in `b`: −svec(M(x) − M0) + s = svec(M0 − εI). Returns the
    /// dimension.
    fn lmi_rows(&mut self, settings: &HinfSettings) -> usize {
        let v = self.v;
        let (n, p) = (v.n, v.p);
        let dim = 3 * n + p;
        let b2 = n; // ξ block start
        let b3 = 2 * n + p; // P block start
        let base = self.b.len();
        let tri = dim * (dim + 1) / 2;
        self.b.resize(base + tri, 0.0);
        let sqrt2 = std::f64::consts::SQRT_2;
        // diagonal: P − I, ρ I, P; constant part −I on the first block, then −ε on every diagonal
        for i in 0..n {
            self.t.push(base + svec_index(i, i), v.p(i), -1.0);
            self.b[base + svec_index(i, i)] = -1.0;
            self.t.push(base + svec_index(b3 + i, b3 + i), v.p(i), -1.0);
        }
        for k in 0..(n + p) {
            self.t.push(base + svec_index(b2 + k, b2 + k), v.rho(), -1.0);
        }
        for d in 0..dim {
            self.b[base + svec_index(d, d)] -= settings.margin;
        }
        // X in the (block1, block3) corner: entry (j, b3 + i) = X_ij, scaled by √2 (svec)
        for i in 0..n {
            for j in 0..n {
                self.add_x(base + svec_index(j, b3 + i), i, j, -sqrt2);
            }
        }
        // D̂ in the (block2, block3) corner: entry (b2 + k, b3 + i) = D̂_ik, scaled by √2 (svec)
        for i in 0..n {
            self.t.push(base + svec_index(b2 + i, b3 + i), v.p(i), -2.0);
            for k in 0..p {
                let r = base + svec_index(b2 + n + k, b3 + i);
                self.t.push(r, v.gpos(i, k), -sqrt2);
                self.t.push(r, v.gneg(i, k), -sqrt2);
            }
        }
        dim
    }
}

/// Builds and solves the SDP for (a, c).
fn solve(a: &DMatrix<f64>, c: &DMatrix<f64>, settings: &HinfSettings) -> Result<Candidate> {
    let (n, p) = (a.nrows(), c.nrows());
    let v = Vars { n, p };
    let nvar = v.count();
    let mut sdp = Sdp { v, a, c, t: Triplets::default(), b: Vec::new() };
    let nonneg = sdp.nonnegativity_rows(settings);
    let dim = sdp.lmi_rows(settings);
    let Sdp { t, b, .. } = sdp;
    let amat = CscMatrix::new_from_triplets(b.len(), nvar, t.rows, t.cols, t.vals);
    let pmat = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[v.rho()] = 1.0;
    let cones = [NonnegativeConeT(nonneg), PSDTriangleConeT(dim)];
    let solver_settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .build()
        .map_err(|e| DesignError::Setup(format!("SDP settings rejected: {e:?}")))?;
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, solver_settings)
        .map_err(|e| DesignError::Setup(format!("the SDP: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    let status = SolveStatus::from(sol.status);
    let x = &sol.x;
    let l = status
        .has_solution()
        .then(|| DMatrix::from_fn(n, p, |i, k| (x[v.gpos(i, k)].max(0.0) - x[v.gneg(i, k)].max(0.0)) / x[v.p(i)]));
    Ok(Candidate { status, iterations: sol.iterations, seconds: sol.solve_time, l, objective: x[v.rho()] })
}
