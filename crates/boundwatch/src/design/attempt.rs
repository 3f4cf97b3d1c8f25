//! One design pipeline for every solver: solve, polish, verify; retry on the balanced plant;
//! only then diagnose, with an LP certificate, whether the failure is a true infeasibility.

use super::hinf::Formulation;
use super::lp::diagnose;
use super::outcome::{Check, DesignError, SolveRecord, SolveStatus};
use super::scaling::Scaling;
use super::verify::NEGATIVE_TOLERANCE;
use super::Gain;
use crate::error::{Error, Result};
use crate::system::Model;
use nalgebra::DMatrix;

/// Which solver produced a candidate (recorded in the gain's [`SolveRecord`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Method {
    /// Theorem 4, in the given formulation.
    Hinf(Formulation),
    /// METHOD §8.4 (LP).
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

/// Runs `solve` on the plant as given, then (if that gave no gain that verifies and balancing
/// changes the plant) on the balanced plant; returns the verified gain, the objective and
/// whether the balanced plant was used.
///
/// Errors: `DesignError::Infeasible { constraint }` only when an LP certifies it;
/// `DesignError::Solver { status, iterations, .. }` for the last attempt otherwise.
pub(super) fn run(
    model: &Model,
    method: Method,
    solve: impl Fn(&DMatrix<f64>, &DMatrix<f64>) -> Result<Candidate>,
) -> Result<(Gain, f64, bool)> {
    let (a, c) = (&model.a, &model.c);
    let balance = Scaling::balance(a, c);
    let plans: Vec<Option<&Scaling>> = if balance.is_identity() { vec![None] } else { vec![None, Some(&balance)] };
    let mut last = (SolveStatus::Unsolved, 0, None);
    for (index, plan) in plans.iter().enumerate() {
        let scaled = plan.map(|s| s.apply(a, c));
        let (sa, sc) = scaled.as_ref().map(|(x, y)| (x, y)).unwrap_or((a, c));
        let candidate = solve(sa, sc)?;
        let Some(l_scaled) = candidate.l.as_ref() else {
            last = (candidate.status, candidate.iterations, None);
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
                }));
                return Ok((gain, candidate.objective, plan.is_some()));
            }
            Err(check) => last = (candidate.status, candidate.iterations, Some(check)),
        }
    }
    // no attempt gave a gain: is that the truth, or the solver? (on the balanced plant: the
    // same answer, better conditioned)
    let (da, dc) = if balance.is_identity() { (a.clone(), c.clone()) } else { balance.apply(a, c) };
    let (status, iterations, rejected) = last;
    Err(match diagnose(&da, &dc) {
        Ok(Some(constraint)) => DesignError::Infeasible { constraint, status },
        _ => DesignError::Solver { status, iterations, attempts: plans.len() as u32, rejected },
    }
    .into())
}

/// Polishes a solver's gain and verifies it; returns the gain and the number of entries
/// zeroed by polishing, or the check that failed for the unpolished gain.
///
/// Polishing, each step kept only if the result verifies: (1) entries of A − L C that are
/// negative beyond round-off and that a single entry of L controls alone (column j of C with
/// one non-zero C_kj, row k of C with no other non-zero) are made zero by setting
/// L_ik = A_ij / C_kj; (2) entries of L below 1e-6 · max|L| are set to zero (the margins
/// leave ~1e-7 everywhere; zeroing restores the structure of the optimum and makes the
/// run-time step sparse).
fn polish_and_verify(model: &Model, l: DMatrix<f64>) -> std::result::Result<(Gain, usize), Check> {
    let repaired = repair_negative_entries(model, &l);
    let scale = repaired.amax().max(1.0);
    let zeroed = repaired.map(|v| if v.abs() < 1e-6 * scale { 0.0 } else { v });
    let polished_entries = zeroed.iter().zip(repaired.iter()).filter(|(z, r)| z != r).count();
    let mut first_failure = None;
    for (candidate, count) in [(zeroed, polished_entries), (repaired, 0), (l, 0)] {
        match Gain::verify(model, candidate) {
            Ok(g) => return Ok((g, count)),
            Err(Error::Design(DesignError::Rejected(check))) => {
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
