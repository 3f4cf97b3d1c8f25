//! Typed outcomes of a design: why it failed, or how the solver got the gain it returned.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt;
use serde::{Deserialize, Serialize};

/// The solver's final status, as reported by Clarabel (mirrored so that it can be stored,
/// compared and serialised without depending on the solver's types).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to the reduced accuracy; accepted only if the gain then verifies.
    AlmostSolved,
    /// A certificate of primal infeasibility.
    PrimalInfeasible,
    /// Primal infeasibility to the reduced accuracy.
    AlmostPrimalInfeasible,
    /// A certificate of dual infeasibility (unbounded objective).
    DualInfeasible,
    /// Dual infeasibility to the reduced accuracy.
    AlmostDualInfeasible,
    /// The interior-point iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The solver hit a numerical error (e.g. a singular KKT system).
    NumericalError,
    /// The solver stopped because it made no progress.
    InsufficientProgress,
    /// The solver did not run.
    Unsolved,
}

#[cfg(feature = "std")]
impl From<clarabel::solver::SolverStatus> for SolveStatus {
    fn from(s: clarabel::solver::SolverStatus) -> Self {
        use clarabel::solver::SolverStatus as S;
        match s {
            S::Solved => SolveStatus::Solved,
            S::AlmostSolved => SolveStatus::AlmostSolved,
            S::PrimalInfeasible => SolveStatus::PrimalInfeasible,
            S::AlmostPrimalInfeasible => SolveStatus::AlmostPrimalInfeasible,
            S::DualInfeasible => SolveStatus::DualInfeasible,
            S::AlmostDualInfeasible => SolveStatus::AlmostDualInfeasible,
            S::MaxIterations => SolveStatus::MaxIterations,
            S::MaxTime => SolveStatus::MaxTime,
            S::NumericalError => SolveStatus::NumericalError,
            S::InsufficientProgress => SolveStatus::InsufficientProgress,
            S::Unsolved | S::CallbackTerminated => SolveStatus::Unsolved,
        }
    }
}

impl SolveStatus {
    /// Solved or almost solved: the point is worth verifying.
    pub fn has_solution(self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::AlmostSolved)
    }
    /// A (possibly reduced-accuracy) certificate of infeasibility.
    pub fn claims_infeasible(self) -> bool {
        matches!(self, SolveStatus::PrimalInfeasible | SolveStatus::AlmostPrimalInfeasible)
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// How a designed gain was obtained: recorded in [`super::Gain`] and the JSON report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    /// The method: "hinf" or "lp".
    pub method: String,
    /// For "hinf", how (9c) was given to the solver: "socp" or "lmi" (None for "lp").
    pub formulation: Option<String>,
    /// The solver's status for the accepted solution (`AlmostSolved` only if the gain verified).
    pub status: SolveStatus,
    /// Interior-point iterations of the accepted solve.
    pub iterations: u32,
    /// Solver attempts made (1: the problem as given; 2: retried on the balanced plant).
    pub attempts: u32,
    /// Whether the accepted solve used the balanced (diagonally scaled) plant.
    pub balanced: bool,
    /// Entries of L set to zero by polishing (the gain verified with them zeroed).
    pub polished_entries: usize,
    /// Solver wall time of the accepted solve, seconds.
    pub solve_seconds: f64,
    /// The methods tried before, in order, that gave no gain that verifies ("hinf/socp",
    /// "hinf/lmi"); empty when the requested one gave the gain.
    #[serde(default)]
    pub fallback_from: Vec<String>,
}

/// The condition of the design problem that cannot be met. A claim is made only with a
/// certificate: for (9b), y ≥ 0 with C y = 0 (up to a rigorously bounded residual) and
/// a·y < 0 for a row a of A, or a column of C that is zero where A has a negative entry; for
/// stability, A restricted to the columns that C does not measure with a spectral radius
/// proven ≥ 1 (A − L C dominates it elementwise whatever L is), or a Farkas certificate of the
/// LP of docs/method.md §8.4 without its gain rows. Certificates are checked in outward-rounded
/// arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Constraint {
    /// (9b): no L makes A − L C elementwise non-negative.
    Nonnegativity,
    /// No L makes A − L C non-negative *and* Schur stable (an LP certificate: for a
    /// non-negative matrix Schur stability is equivalent to λᵀ(A − LC) < λᵀ for some λ > 0).
    Stability,
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Constraint::Nonnegativity => {
                write!(f, "(9b) is infeasible: no gain L makes A − L C elementwise non-negative")
            }
            Constraint::Stability => {
                write!(f, "stability is infeasible: gains with A − L C ≥ 0 exist, but none makes A − L C Schur stable")
            }
        }
    }
}

/// Why a gain was rejected by the verification that every gain passes.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// Entry (row, col) of A − L C is negative beyond round-off.
    Negative {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },
    /// The certified upper bound on ρ(|A − L C|) is ≥ 1 (`lower` is a proven lower bound).
    Unstable {
        /// The certified upper bound on the spectral radius.
        upper: f64,
        /// A proven lower bound on it.
        lower: f64,
    },
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Check::Negative { row, col, value } => {
                write!(f, "A − L C must be elementwise non-negative (9b), but entry ({row}, {col}) is {value:.6e}")
            }
            Check::Unstable { lower, .. } if *lower >= 1.0 => write!(
                f,
                "the spectral radius of A − L C is {lower:.6} ≥ 1: the interval widths would not stay bounded"
            ),
            Check::Unstable { upper, lower } => write!(
                f,
                "the spectral radius of A − L C could not be certified < 1: it lies in [{lower:.6}, {upper:.6}] \
                 (upper bound ≥ 1)"
            ),
        }
    }
}

fn radius_note(radius: f64) -> String {
    if radius.is_finite() {
        format!(" (certified for every gain and Lyapunov vector with entries below {radius:.1e} in magnitude)")
    } else {
        String::new()
    }
}

/// A design failure: a typed outcome, never a message to grep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// No gain satisfies `constraint`: a certificate checked in outward-rounded arithmetic
    /// against the plant's data, or an exact argument (see `Constraint`).
    #[error("{constraint}{} (solver status of the design: {status})", radius_note(*radius))]
    Infeasible {
        /// The constraint that no gain satisfies.
        constraint: Constraint,
        /// The design solver's status.
        status: SolveStatus,
        /// What the certificate excludes: ∞ for every gain; else, for (9b), every gain whose
        /// entries are all below `radius` in magnitude, and for stability every solution of
        /// the LP of docs/method.md §8.4 (copositive Lyapunov vector λ ≥ 1 and diag(λ) L, in the
        /// coordinates of the certificate) with entries below `radius`.
        radius: f64,
    },
    /// A numerical failure: no method gave a gain that verifies and no certificate shows
    /// that none exists (gains may or may not exist).
    #[error(
        "numerical failure, not a proof of infeasibility: the solver stopped with status {status} after \
         {iterations} iterations without a gain that verifies ({attempts} attempt(s); tried {}){}",
        methods.join(", "),
        rejected.as_ref().map(|c| format!("; last candidate: {c}")).unwrap_or_default()
    )]
    Solver {
        /// The status of the requested method's last attempt.
        status: SolveStatus,
        /// Its iterations.
        iterations: u32,
        /// Solver calls made (every formulation and fallback, each as given and balanced).
        attempts: u32,
        /// Why the last candidate gain failed verification, if there was one.
        rejected: Option<Check>,
        /// The methods tried, in order ("hinf/socp", "hinf/lmi", "lp").
        methods: Vec<String>,
    },
    /// A gain (given, or the solver's) failed verification.
    #[error("{0}")]
    Rejected(Check),
    /// The solver refused the problem data or the settings.
    #[error("the solver could not be set up: {0}")]
    Setup(String),
}
