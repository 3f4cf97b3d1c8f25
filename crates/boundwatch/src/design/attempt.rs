//! One design pipeline for every solver: solve, polish, verify; retry on the balanced plant;
//! fall back to the other methods; only then diagnose, with a checked certificate, whether
//! the failure is a true infeasibility.

use super::hinf::Formulation;
pub(super) use super::lp::{diagnose, Diagnosis};
use super::outcome::{Check, DesignError, SolveRecord, SolveStatus};
use super::scaling::Scaling;
use super::verify::NEGATIVE_TOLERANCE;
use super::Gain;
use super::{Failure, Result};
use crate::system::Model;
use nalgebra::DMatrix;

/// Which solver produced a candidate (recorded in the gain's [`SolveRecord`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Method {
    /// Theorem 4, in the given formulation.
    Hinf(Formulation),
    /// docs/method.md §8.4 (LP).
    Lp,
}

impl Method {
    /// The formulation of (9c), for Theorem 4.
    fn formulation(self) -> Option<&'static str> {
        match self {
            Method::Hinf(f) => Some(f.name()),
            Method::Lp => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Method::Hinf(_) => "hinf",
            Method::Lp => "lp",
        }
    }

    /// "hinf/socp", "hinf/lmi" or "lp".
    pub fn label(self) -> String {
        match self {
            Method::Hinf(f) => format!("hinf/{}", f.name()),
            Method::Lp => "lp".to_string(),
        }
    }
}

/// A solver's answer in the coordinates it was solved in.
pub(super) struct Candidate {
    /// The solver's status.
    pub status: SolveStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solver wall time, seconds.
    pub seconds: f64,
    /// The gain in the solver's coordinates, when the status has a solution.
    pub l: Option<DMatrix<f64>>,
    /// The optimal objective (ρ or γ) in the solver's coordinates.
    pub objective: f64,
}

/// A method that gave no gain that verifies.
#[derive(Debug, Clone)]
pub(super) struct Stop {
    /// The method.
    pub method: Method,
    /// The status of its last attempt.
    pub status: SolveStatus,
    /// Iterations of its last attempt.
    pub iterations: u32,
    /// Its solver calls.
    pub attempts: u32,
    /// Why its last candidate failed verification, if there was one.
    pub rejected: Option<Check>,
}

/// A verified gain with the solver's objective and whether the balanced plant was used.
pub(super) type Solved = (Gain, f64, bool);

/// Runs `solve` on the plant as given, then (if that gave no gain that verifies and balancing
/// changes the plant) on the balanced plant; returns the verified gain, the objective and
/// whether the balanced plant was used, or the method's [`Stop`].
///
/// Errors: only a solver set-up error.
pub(super) fn run(
    model: &Model,
    method: Method,
    solve: impl Fn(&DMatrix<f64>, &DMatrix<f64>) -> Result<Candidate>,
) -> Result<std::result::Result<Solved, Stop>> {
    let (a, c) = (&model.a, &model.c);
    let balance = Scaling::balance(a, c);
    let plans: Vec<Option<&Scaling>> = if balance.is_identity() { vec![None] } else { vec![None, Some(&balance)] };
    let mut stop = Stop { method, status: SolveStatus::Unsolved, iterations: 0, attempts: 0, rejected: None };
    for (index, plan) in plans.iter().enumerate() {
        let scaled = plan.map(|s| s.apply(a, c));
        let (sa, sc) = scaled.as_ref().map(|(x, y)| (x, y)).unwrap_or((a, c));
        let candidate = solve(sa, sc)?;
        stop.attempts += 1;
        (stop.status, stop.iterations) = (candidate.status, candidate.iterations);
        let Some(l_scaled) = candidate.l.as_ref() else {
            stop.rejected = None;
            continue;
        };
        let l = plan.map(|s| s.unscale_gain(l_scaled)).unwrap_or_else(|| l_scaled.clone());
        match polish_and_verify(model, l) {
            Ok((gain, polished_entries)) => {
                let gain = gain.with_solve(Some(SolveRecord {
                    method: method.name().to_string(),
                    formulation: method.formulation().map(String::from),
                    status: candidate.status,
                    iterations: candidate.iterations,
                    attempts: (index + 1) as u32,
                    balanced: plan.is_some(),
                    polished_entries,
                    solve_seconds: candidate.seconds,
                    fallback_from: Vec::new(),
                }));
                return Ok(Ok((gain, candidate.objective, plan.is_some())));
            }
            Err(check) => stop.rejected = Some(check),
        }
    }
    Ok(Err(stop))
}

/// Records in `gain` the methods that were tried before the one that produced it.
pub(super) fn record_fallbacks(gain: Gain, stops: &[Stop]) -> Gain {
    let mut record = gain.solve().cloned();
    if let Some(record) = record.as_mut() {
        record.fallback_from = stops.iter().map(|s| s.method.label()).collect();
    }
    gain.with_solve(record)
}

/// The error after every method in `stops` (at least one; the first is the requested one)
/// gave no gain: `DesignError::Infeasible` only with a checked certificate ([`diagnose`]),
/// else `DesignError::Solver` with the requested method's status.
pub(super) fn explain(model: &Model, stops: &[Stop]) -> Failure {
    explain_with(diagnose(&model.a, &model.c), stops)
}

/// [`explain`] with the diagnosis already made.
pub(super) fn explain_with(diagnosis: Diagnosis, stops: &[Stop]) -> Failure {
    let first = stops.first().cloned().unwrap_or(Stop {
        method: Method::Lp,
        status: SolveStatus::Unsolved,
        iterations: 0,
        attempts: 0,
        rejected: None,
    });
    match diagnosis {
        Diagnosis::Infeasible { constraint, radius } => {
            DesignError::Infeasible { constraint, status: first.status, radius }.into()
        }
        Diagnosis::Feasible | Diagnosis::Unknown => DesignError::Solver {
            status: first.status,
            iterations: first.iterations,
            attempts: stops.iter().map(|s| s.attempts).sum(),
            rejected: stops.iter().rev().find_map(|s| s.rejected.clone()),
            methods: stops.iter().map(|s| s.method.label()).collect(),
        }
        .into(),
    }
}

/// Polishes a solver's gain and verifies it; returns the gain and the number of entries
/// zeroed by polishing, or the check that failed for the unpolished gain.
///
/// Polishing, each step kept only if the result verifies: (1) entries of A − L C that are
/// negative beyond round-off and that a single entry of L controls alone (column j of C with
/// one non-zero C_kj, row k of C with no other non-zero) are made zero by setting
/// L_ik = A_ij / C_kj; (2) entries of L whose whole contribution to A − L C,
/// |L_ik| · max_j |C_kj|, is below 1e-9 · max|A| (1e-9 when A = 0) are set to zero (solver
/// noise: zeroing restores the structure of the optimum and makes the run-time step sparse).
/// The threshold is relative to what the entry changes, so that a small entry that matters
/// (a badly scaled plant, or A and L of order 1e-3) is kept and ρ stays a bound on the
/// returned gain's H∞ gain.
fn polish_and_verify(model: &Model, l: DMatrix<f64>) -> std::result::Result<(Gain, usize), Check> {
    let repaired = repair_negative_entries(model, &l);
    let a_scale = if model.a.amax() > 0.0 { model.a.amax() } else { 1.0 };
    let c_rows: Vec<f64> = (0..model.p()).map(|k| model.c.row(k).amax()).collect();
    let zeroed = DMatrix::from_fn(repaired.nrows(), repaired.ncols(), |i, k| {
        let v = repaired[(i, k)];
        if v.abs() * c_rows[k] < 1e-9 * a_scale {
            0.0
        } else {
            v
        }
    });
    let polished_entries = zeroed.iter().zip(repaired.iter()).filter(|(z, r)| z != r).count();
    let mut first_failure = None;
    for (candidate, count) in [(zeroed, polished_entries), (repaired, 0), (l, 0)] {
        match Gain::verify(model, candidate) {
            Ok(g) => return Ok((g, count)),
            Err(Failure::Design(DesignError::Rejected(check))) => {
                first_failure.get_or_insert(check);
            }
            Err(_) => {}
        }
    }
    Err(first_failure.unwrap_or(Check::Unstable { upper: f64::INFINITY, lower: 0.0 }))
}

/// Makes zero the entries of A − L C that are negative beyond round-off and controlled by a
/// single entry of L (see [`polish_and_verify`]).
fn repair_negative_entries(model: &Model, l: &DMatrix<f64>) -> DMatrix<f64> {
    let (a, c) = (&model.a, &model.c);
    let (n, p) = (a.nrows(), c.nrows());
    let tolerance = 0.5 * NEGATIVE_TOLERANCE * a.amax().max(1.0);
    let ao = a - l * c;
    let mut out = l.clone();
    for j in 0..n {
        let mut nonzero = (0..p).filter(|&k| c[(k, j)] != 0.0);
        let (Some(k), None) = (nonzero.next(), nonzero.next()) else {
            continue;
        };
        if (0..n).any(|jj| jj != j && c[(k, jj)] != 0.0) {
            continue;
        }
        for i in 0..n {
            if ao[(i, j)] < -tolerance {
                out[(i, k)] = a[(i, j)] / c[(k, j)];
            }
        }
    }
    out
}
