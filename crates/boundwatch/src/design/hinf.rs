//! Theorem 4 (docs/method.md §4) as a conic program solved by Clarabel.
//!
//! Variables x = [ρ, p (n), G⁺ (n×p), G⁻ (n×p)], all G entries ≥ 0, and
//!   P A − (G⁺ − G⁻) C ≥ 0 elementwise                                   (9b)
//!   [[P − I, 0, Xᵀ], [0, ρI, D̂ᵀ], [X, D̂, P]] ⪰ ε I,  X = P A − (G⁺−G⁻) C,
//!   D̂ = [P, G⁺ + G⁻, P]                                                  (9c)
//! minimising ρ. The strict inequality of (9c) is imposed with the margin ε. (9c) is first
//! reduced, exactly, to dimension 3n + p ([`Sdp::lmi_rows`]); the reduced matrix is
//! M = [[Q, Rᵀ], [R, P]] with Q = diag(P − I, ρ I) and P diagonal, R = [X, √2 P, G⁺ + G⁻].
//!
//! **The default formulation is a second-order cone program with the same feasible set.**
//! On the feasible set of (9b), R ≥ 0 elementwise (this needs (9b) on every X_ij, also the
//! entries no gain can change, as [`Sdp::nonnegativity_rows`] imposes it), so S (M − εI) S with S = diag(I, −I) is a
//! symmetric Z-matrix with the eigenvalues of M − εI. A symmetric Z-matrix is positive
//! semidefinite exactly when it is a (possibly singular) M-matrix, and then some d > 0 makes
//! D (M − εI) D diagonally dominant: the matrix is a sum of positive semidefinite 2×2 blocks,
//! one per non-zero off-diagonal entry, plus a non-negative diagonal ("factor width two";
//! Boman, Chen, Parekh & Toledo, 2005). (9c) is therefore exactly: for every structurally
//! non-zero entry r_e of R between vertex a of Q and vertex b of P, variables s_e t_e ≥ r_e²
//! (a 3-dimensional second-order cone), with Σ_{e ∋ a} s_e ≤ Q_aa − ε and
//! Σ_{e ∋ b} t_e ≤ P_bb − ε. The converse direction (cones ⟹ (9c)) needs no sign condition,
//! so every point the cones accept satisfies (9c). The SOCP has at most n² + n + np small cones
//! in place of one PSD cone of dimension d = 3n + p, whose dense d(d+1)/2 × d(d+1)/2 scaling
//! block dominates each interior-point iteration of the LMI form. [`Formulation::Lmi`] keeps
//! the PSD cone for cross-checking: the optima agree to the solver's tolerance. It is compiled
//! only with the crate's `lmi` feature (Clarabel's PSD cone and the BLAS/LAPACK routines of
//! boundwatch-lapack); without it, requesting it is an error and the fallbacks skip it.

use super::attempt::{self, Candidate, Method, Stop};
use super::lp::{self, LpSettings};
use super::outcome::{DesignError, SolveStatus};
use super::presolve::{presolve, Presolve};
use super::Gain;
use super::{Failure, Result};
use crate::check::InputError;
use crate::system::Model;
use clarabel::algebra::CscMatrix;
#[cfg(feature = "lmi")]
use clarabel::solver::SupportedConeT::PSDTriangleConeT;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT,
    SupportedConeT::SecondOrderConeT, SupportedConeT::ZeroConeT,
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
    /// How (9c) is given to the solver. Default [`Formulation::Socp`].
    pub formulation: Formulation,
    /// When `formulation` gives no gain that verifies, try the other formulations of
    /// [`Formulation::available`] (same problem, same optimum; the LMI only while its cone
    /// dimension 3n + p is at most 64). Default true.
    pub fallback_formulation: bool,
    /// When no formulation of Theorem 4 gives a gain that verifies, try the LP design of
    /// docs/method.md §8.4 with the same margins and iteration limit (the gain then has γ, not ρ).
    /// Default true.
    pub fallback_lp: bool,
}

impl Default for HinfSettings {
    fn default() -> Self {
        HinfSettings {
            margin: 1e-7,
            nonnegativity_margin: 1e-7,
            max_iter: 200,
            formulation: Formulation::Socp,
            fallback_formulation: true,
            fallback_lp: true,
        }
    }
}

/// How the LMI (9c) is given to the solver. Both have the same feasible set in (ρ, P, G±) and
/// so the same optimum ρ (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formulation {
    /// One 3-dimensional second-order cone per structurally non-zero off-diagonal entry of
    /// (9c): time and memory grow with the number of entries, ≈ 2n² for C = I.
    Socp,
    /// One positive semidefinite cone of dimension 3n + p: the cone's dense scaling makes each
    /// iteration cost grow like n⁶. Solved only in a build with the `lmi` feature
    /// ([`Formulation::available`]).
    Lmi,
}

impl Formulation {
    /// The formulations this build can solve, in the order a fallback tries them:
    /// [`Formulation::Socp`], and [`Formulation::Lmi`] with the `lmi` feature.
    pub fn available() -> Vec<Formulation> {
        let mut out = vec![Formulation::Socp];
        if cfg!(feature = "lmi") {
            out.push(Formulation::Lmi);
        }
        out
    }

    /// Whether this build can solve the formulation ([`Formulation::available`]).
    pub fn is_available(self) -> bool {
        Formulation::available().contains(&self)
    }

    /// `Ok` when this build can solve the formulation; otherwise an invalid-input error at `at` (the
    /// key or argument that requested it), naming the feature that provides it.
    pub fn check_available(self, at: impl Into<String>) -> Result<()> {
        if self.is_available() {
            return Ok(());
        }
        Err(self.not_built(at).into())
    }

    /// The error for a formulation this build leaves out.
    fn not_built(self, at: impl Into<String>) -> InputError {
        InputError::invalid(
            at,
            format!(
                "\"{}\" is not in this build of boundwatch: it needs the `lmi` feature (Clarabel's PSD cone \
                 and the pure-Rust BLAS/LAPACK of boundwatch-lapack), e.g. `cargo build --release --features lmi`; \
                 \"socp\", the default, has the same optimum",
                self.name()
            ),
        )
    }

    /// The name used in files and in the gain's solve record: "socp" or "lmi".
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Socp => "socp",
            Formulation::Lmi => "lmi",
        }
    }
}

/// Index of the upper-triangular entry (r ≤ c) in Clarabel's column-major svec.
#[cfg(feature = "lmi")]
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

/// Variable layout: ρ, p, G⁺, G⁻, then (SOCP only) s_e and t_e for each entry e of R.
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
    /// The dimension of the reduced (9c): blocks P − I (n), ρ I (n + p) and P (n).
    fn dim(&self) -> usize {
        3 * self.n + self.p
    }
    /// The index of the P block's first vertex in the reduced (9c).
    fn p_block(&self) -> usize {
        2 * self.n + self.p
    }
    /// The number of variables of the LMI form (ρ, p, G⁺, G⁻).
    fn core(&self) -> usize {
        1 + self.n + 2 * self.n * self.p
    }
    fn s(&self, e: usize) -> usize {
        self.core() + 2 * e
    }
    fn t(&self, e: usize) -> usize {
        self.core() + 2 * e + 1
    }
}

/// A structurally non-zero entry of R = [X, √2 P, G⁺ + G⁻] in the reduced (9c). Its row i is
/// vertex 2n + p + i of the matrix (the P block); its column is a vertex of Q.
#[derive(Clone, Copy)]
enum Entry {
    /// X_ij, column j (the P − I block).
    X { i: usize, j: usize },
    /// √2 p_i, column n + i (the merged δf, δw coordinates).
    P { i: usize },
    /// G⁺_ik + G⁻_ik, column 2n + k (δv).
    G { i: usize, k: usize },
}

impl Entry {
    /// The entry's vertex in the P block and its vertex in Q, as indices of the matrix.
    fn vertices(self, v: Vars) -> (usize, usize) {
        let b3 = v.p_block();
        match self {
            Entry::X { i, j } => (b3 + i, j),
            Entry::P { i } => (b3 + i, v.n + i),
            Entry::G { i, k } => (b3 + i, 2 * v.n + k),
        }
    }
}

/// Clarabel's constraint rows under construction: A x + s = b, with the variables laid out by
/// `v`.
struct Sdp<'a> {
    v: Vars,
    a: &'a DMatrix<f64>,
    c: &'a DMatrix<f64>,
    /// Per column j: whether C has a non-zero in it, so that a gain can change X_ij.
    adjustable: Vec<bool>,
    /// The implicit equalities of (9b) (`presolve.rs`).
    pre: &'a Presolve,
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

    /// sign · (the entry's value) into `row`.
    fn add_entry(&mut self, row: usize, entry: Entry, sign: f64) {
        let v = self.v;
        match entry {
            Entry::X { i, j } => self.add_x(row, i, j, sign),
            Entry::P { i } => self.t.push(row, v.p(i), sign * std::f64::consts::SQRT_2),
            Entry::G { i, k } => {
                self.t.push(row, v.gpos(i, k), sign);
                self.t.push(row, v.gneg(i, k), sign);
            }
        }
    }

    /// sign · (the linear part of diagonal entry d of the reduced (9c)) into `row`; returns
    /// the constant part (−1 on the P − I block, else 0).
    fn add_diagonal(&mut self, row: usize, d: usize, sign: f64) -> f64 {
        let v = self.v;
        if d < v.n {
            self.t.push(row, v.p(d), sign);
            -1.0
        } else if d < v.p_block() {
            self.t.push(row, v.rho(), sign);
            0.0
        } else {
            self.t.push(row, v.p(d - v.p_block()), sign);
            0.0
        }
    }

    /// The structurally non-zero entries of R: every X_ij except where A_ij = 0 and column j
    /// of C is zero or where (9b) pins X_ij at zero, every √2 p_i and every G⁺_ik + G⁻_ik.
    fn entries(&self) -> Vec<Entry> {
        let (n, p) = (self.v.n, self.v.p);
        let mut entries = Vec::with_capacity(n * n + n + n * p);
        for i in 0..n {
            for j in 0..n {
                if (self.a[(i, j)] != 0.0 || self.adjustable[j]) && !self.pre.pinned(i, j) {
                    entries.push(Entry::X { i, j });
                }
            }
            entries.push(Entry::P { i });
            entries.extend((0..p).map(|k| Entry::G { i, k }));
        }
        entries
    }

    /// The rows of the zero cone: the affine hull of each row of (9b) with implicit
    /// equalities, (G_i − p_i l₀) Q = 0 for the presolve's orthonormal basis Q of range(C_E)
    /// (one independent, consistent row per column of Q). Returns the row count.
    fn equality_rows(&mut self) -> usize {
        let v = self.v;
        let pre = self.pre;
        let start = self.b.len();
        for (i, row) in pre.rows.iter().enumerate() {
            for col in 0..row.fixed.ncols() {
                let r = self.b.len();
                let mut offset = 0.0;
                for k in 0..v.p {
                    let qk = row.fixed[(k, col)];
                    self.t.push(r, v.gpos(i, k), qk);
                    self.t.push(r, v.gneg(i, k), -qk);
                    offset += row.l0[k] * qk;
                }
                self.t.push(r, v.p(i), -offset);
                self.b.push(0.0);
            }
        }
        self.b.len() - start
    }

    /// The rows of the nonnegative cone: G± ≥ 0 (−g + s = 0, s ≥ 0) and (9b), X_ij ≥ margin
    /// where a gain can move X_ij (else ≥ 0; the margin no larger than the presolve's slack),
    /// none where (9b) pins X_ij at zero. Returns the row count.
    fn nonnegativity_rows(&mut self, settings: &HinfSettings) -> usize {
        let v = self.v;
        let (n, p) = (v.n, v.p);
        let start = self.b.len();
        let mut row = start;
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
            let margin = self.pre.rows[i].margin(settings.nonnegativity_margin);
            for j in 0..n {
                if self.pre.pinned(i, j) {
                    continue;
                }
                self.add_x(row, i, j, -1.0);
                self.b.push(if self.adjustable[j] { -margin } else { 0.0 });
                row += 1;
            }
        }
        row - start
    }

    /// The rows of (9c), reduced: the columns of D̂ for δf and δw are equal (both P), so an
    /// orthogonal change of the ξ coordinates, (ξ_f, ξ_w) → ((ξ_f + ξ_w)/√2, (ξ_f − ξ_w)/√2), turns
    /// D̂ into [√2 P, G⁺ + G⁻, 0] and splits off a block ρ I_n that only asks ρ ≥ ε (implied by the
    /// remaining ρ I). The LMI is therefore exactly
    ///   [[P − I, 0, Xᵀ], [0, ρ I_{n+p}, D̂ᵀ], [X, D̂, P]] ⪰ ε I,  D̂ = [√2 P, G⁺ + G⁻],
    /// of dimension 3n + p instead of 4n + p, with the same feasible set and optimum. Clarabel
    /// form, after the rows already in `b`: −svec(M(x) − M0) + s = svec(M0 − εI). Returns the
    /// dimension.
    #[cfg(feature = "lmi")]
    fn lmi_rows(&mut self, settings: &HinfSettings, entries: &[Entry]) -> usize {
        let v = self.v;
        let dim = v.dim();
        let base = self.b.len();
        self.b.resize(base + dim * (dim + 1) / 2, 0.0);
        for d in 0..dim {
            let row = base + svec_index(d, d);
            self.b[row] = self.add_diagonal(row, d, -1.0) - settings.margin;
        }
        // off-diagonal entries are scaled by √2 in the svec (√2 · √2 p_i written as 2 p_i)
        for &entry in entries {
            let (row, col) = entry.vertices(v);
            let at = base + svec_index(col, row);
            match entry {
                Entry::P { i } => self.t.push(at, v.p(i), -2.0),
                _ => self.add_entry(at, entry, -std::f64::consts::SQRT_2),
            }
        }
        dim
    }

    /// (9c) as second-order cones (module documentation). Adds one nonnegative row per vertex d
    /// of the reduced matrix, M_dd − ε − Σ_{e ∋ d} (s_e or t_e) ≥ 0, and returns its count; then,
    /// for each entry e, the rows of (s_e + t_e, s_e − t_e, 2 r_e) ∈ SOC(3), i.e. s_e t_e ≥ r_e²
    /// with s_e, t_e ≥ 0.
    fn factor_width_rows(&mut self, settings: &HinfSettings, entries: &[Entry]) -> usize {
        let v = self.v;
        let dim = v.dim();
        let base = self.b.len();
        for d in 0..dim {
            let constant = self.add_diagonal(base + d, d, -1.0);
            self.b.push(constant - settings.margin);
        }
        for (e, &entry) in entries.iter().enumerate() {
            let (row, col) = entry.vertices(v);
            self.t.push(base + col, v.s(e), 1.0);
            self.t.push(base + row, v.t(e), 1.0);
        }
        for (e, &entry) in entries.iter().enumerate() {
            let row = self.b.len();
            self.t.push(row, v.s(e), -1.0);
            self.t.push(row, v.t(e), -1.0);
            self.t.push(row + 1, v.s(e), -1.0);
            self.t.push(row + 1, v.t(e), 1.0);
            self.add_entry(row + 2, entry, -2.0);
            self.b.extend([0.0; 3]);
        }
        dim
    }
}

/// Largest dimension 3n + p of the LMI's cone for which the LMI is tried as a fallback (n = 16
/// with C = I takes about a second; its cost grows like n⁶). Requested explicitly, it always runs.
const LMI_FALLBACK_MAX_DIM: usize = 64;

/// The formulations to try for `settings` on an n-state, p-output plant, the requested one
/// first; the others only with `fallback_formulation` (a formulation missing from
/// [`Formulation::available`] is skipped, and the LMI above [`LMI_FALLBACK_MAX_DIM`]).
fn formulations(settings: &HinfSettings, n: usize, p: usize) -> Vec<Formulation> {
    let mut out = vec![settings.formulation];
    if settings.fallback_formulation {
        let affordable = |f: &Formulation| *f != Formulation::Lmi || 3 * n + p <= LMI_FALLBACK_MAX_DIM;
        out.extend(Formulation::available().into_iter().filter(|f| *f != settings.formulation).filter(affordable));
    }
    out
}

/// Solves Theorem 4 for `model` and verifies the resulting gain.
///
/// Each formulation is solved for the plant as given and, if that gives no gain that verifies
/// (a solver status without a solution, or a solution whose gain fails the checks even after
/// polishing), again for the balanced plant (`scaling.rs`). Implicit equalities of (9b) are
/// eliminated first (`presolve.rs`). Without a verified gain, and unless a checked certificate
/// shows that no gain exists, the other formulation is tried (`fallback_formulation`), then
/// the LP design (`fallback_lp`); the gain's [`Gain::solve`]
/// records the method and formulation that produced it and those tried before.
/// `AlmostSolved` is accepted only when the gain verifies. `rho` is the solver's ρ when
/// Theorem 4 on the plant as given produced the gain (`None` after balancing: ρ then refers to
/// other coordinates, and after the LP fallback, which sets `gamma`; `hinf_gain` is the true
/// H∞ gain of the returned L in every case).
///
/// Errors: `Failure::Input` for bad settings; `DesignError::Infeasible { constraint, .. }` only
/// with a checked certificate (`lp::diagnose`); `DesignError::Solver { status, .. }` (a
/// numerical failure, with the requested formulation's status) otherwise.
pub fn design_hinf(model: &Model, settings: &HinfSettings) -> Result<Gain> {
    if !(settings.margin.is_finite() && settings.margin >= 0.0) {
        return Err(Failure::invalid("design.margin", format!("must be finite and ≥ 0, got {}", settings.margin)));
    }
    if !(settings.nonnegativity_margin.is_finite() && settings.nonnegativity_margin >= 0.0) {
        return Err(Failure::invalid(
            "design.nonnegativity_margin",
            format!("must be finite and ≥ 0, got {}", settings.nonnegativity_margin),
        ));
    }
    settings.formulation.check_available("design.formulation")?;
    // keep the pure-Rust LAPACK routines in the link
    #[cfg(feature = "lmi")]
    std::hint::black_box(boundwatch_lapack::link());
    let mut stops: Vec<Stop> = Vec::new();
    // made once, after the requested formulation stops: a certified infeasibility ends the
    // design there (no fallback can find a gain that does not exist)
    let mut diagnosis = None;
    for formulation in formulations(settings, model.n(), model.p()) {
        if let Some(attempt::Diagnosis::Infeasible { .. }) = &diagnosis {
            break;
        }
        let s = HinfSettings { formulation, ..settings.clone() };
        match attempt::run(model, Method::Hinf(formulation), |a, c| solve(a, c, &s))? {
            Ok((gain, rho, balanced)) => {
                let gain = if balanced { gain } else { gain.with_rho(Some(rho)) };
                return Ok(attempt::record_fallbacks(gain, &stops));
            }
            Err(stop) => stops.push(stop),
        }
        if diagnosis.is_none() {
            diagnosis = Some(attempt::diagnose(&model.a, &model.c));
        }
    }
    let diagnosis = diagnosis.unwrap_or_else(|| attempt::diagnose(&model.a, &model.c));
    if matches!(diagnosis, attempt::Diagnosis::Infeasible { .. }) {
        return Err(attempt::explain_with(diagnosis, &stops));
    }
    if settings.fallback_lp {
        let lp_settings = LpSettings {
            margin: settings.margin,
            nonnegativity_margin: settings.nonnegativity_margin,
            max_iter: settings.max_iter,
        };
        match lp::attempt(model, &lp_settings)? {
            Ok((gain, gamma, balanced)) => {
                let gain = if balanced { gain } else { gain.with_gamma(Some(gamma)) };
                return Ok(attempt::record_fallbacks(gain, &stops));
            }
            Err(stop) => stops.push(stop),
        }
    }
    Err(attempt::explain_with(diagnosis, &stops))
}

/// Builds and solves the conic program for (a, c).
fn solve(a: &DMatrix<f64>, c: &DMatrix<f64>, settings: &HinfSettings) -> Result<Candidate> {
    let (n, p) = (a.nrows(), c.nrows());
    let v = Vars { n, p };
    let adjustable = (0..n).map(|j| c.column(j).iter().any(|v| *v != 0.0)).collect();
    let pre = presolve(a, c)?;
    let mut sdp = Sdp { v, a, c, adjustable, pre: &pre, t: Triplets::default(), b: Vec::new() };
    let entries = sdp.entries();
    let equalities = sdp.equality_rows();
    let nonneg = sdp.nonnegativity_rows(settings);
    let mut cones = Vec::new();
    if equalities > 0 {
        cones.push(ZeroConeT(equalities));
    }
    let nvar = match settings.formulation {
        #[cfg(feature = "lmi")]
        Formulation::Lmi => {
            let dim = sdp.lmi_rows(settings, &entries);
            cones.extend([NonnegativeConeT(nonneg), PSDTriangleConeT(dim)]);
            v.core()
        }
        #[cfg(not(feature = "lmi"))]
        Formulation::Lmi => return Err(Formulation::Lmi.not_built("design.formulation").into()),
        Formulation::Socp => {
            let vertices = sdp.factor_width_rows(settings, &entries);
            cones.push(NonnegativeConeT(nonneg + vertices));
            cones.extend(std::iter::repeat_n(SecondOrderConeT(3), entries.len()));
            v.s(entries.len())
        }
    };
    let Sdp { t, b, .. } = sdp;
    let amat = CscMatrix::new_from_triplets(b.len(), nvar, t.rows, t.cols, t.vals);
    let pmat = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[v.rho()] = 1.0;
    let solver_settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .build()
        .map_err(|e| DesignError::Setup(format!("SDP settings rejected: {e:?}")))?;
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, solver_settings)
        .map_err(|e| DesignError::Setup(format!("Theorem 4's conic program: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    let status = SolveStatus::from(sol.status);
    let x = &sol.x;
    let l = status.has_solution().then(|| {
        let mut l = DMatrix::from_fn(n, p, |i, k| (x[v.gpos(i, k)].max(0.0) - x[v.gneg(i, k)].max(0.0)) / x[v.p(i)]);
        pre.project(&mut l);
        l
    });
    Ok(Candidate { status, iterations: sol.iterations, seconds: sol.solve_time, l, objective: x[v.rho()] })
}
