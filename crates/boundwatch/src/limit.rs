//! The exact limit (docs/method.md §9.1): the interval hull of x\[K\] over every state history that is
//! consistent with the model, its boxes and the measurements of samples 0..K−1. No sound
//! estimator can return a narrower interval; a monitor's width over the hull's is its tightness.
//!
//! For a plant whose network reads measured values (`source = "measurement"`) or whose network
//! ignores its input (a linear plant), the command B·clip(f(z_k)) of each sample is a known
//! number up to the rounding of its evaluation, and the consistent histories form a polytope in
//! (x_0, …, x_K, f_0, …, f_{K−1}, d_0, …, d_{K−1}):
//!
//! ```text
//!   x̲0 ≤ x_0 ≤ x̄0,   d̲ ≤ d_k ≤ d̄,   f_k ∈ [f̲_k, f̄_k]            (the command's enclosure)
//!   w̲ ≤ x_{k+1} − Â x_k − B̂ f_k − Ê d_k ≤ w̄                        (w eliminated)
//!   y_k − v̄ ≤ C x_k ≤ y_k − v̲       for every sample k < K and channel not ignored
//! ```
//!
//! The hull is min and max of each coordinate of x_K over it: 2n sparse linear programs, solved
//! with Clarabel on one factorisation pattern (only the objective changes between them), in
//! coordinates shifted to a feasible reference point found first (the variables are then of the
//! size of the noise, not of the state, so the solver's absolute tolerances are meaningful).
//!
//! **The model.** The yardstick is the limit for the midpoint plant (Â, B̂, Ê): a continuous
//! plant's matrices carry rigorous error radii (`a_error`, …); the midpoint is one plant inside
//! them, so every monitor that is sound for all of them contains this hull. The limit of the
//! union over the radii is wider by at most terms of the size of ΔA|x| + ΔB|f| + ΔE|d|
//! (about 10⁻¹⁵ relative on the ACC), which the yardstick ignores.
//!
//! **The command.** With the sample's u given, f_k is enclosed by the network's sound point
//! bound; when it is narrower than 10⁻¹² relative, f_k is fixed to its midpoint, folded into
//! the dynamics' bounds (the rounding of the evaluation is far below the solver's tolerance).
//! Without u the enclosure is the network's bound over u's box, and for a missing sample the
//! network's a-priori output range (its clip); the polytope is then an outer enclosure of the
//! consistent set (the command is treated as any value in its box), so the hull is an upper
//! bound on the limit there.
//!
//! **Accuracy.** An interior-point LP value is approximate: each end is reported as a
//! [`Bound`] with the value of the solver's primal point (a consistent history up to the
//! largest constraint violation it reports, in the units of the constraint), the dual objective
//! and the status. For the upper end the truth lies between the primal value and the dual value
//! up to those residuals (likewise below). A test "monitor ⊇ hull" uses the primal values with a
//! tolerance stated from `violation`.

use crate::bounds::{BoundMethod, NetworkBounds};
use crate::design::SolveStatus;
use crate::error::{Error, Result};
use crate::system::{Model, NetworkInput};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One accepted sample of a measurement stream: its index k (t = t0 + k·ts), the measured y
/// (p entries) and the input u when the row gave it (otherwise u is anywhere in its box).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The sample index k.
    pub index: u64,
    /// The measurement y_k.
    pub y: Vec<f64>,
    /// The input u_k, when known.
    pub u: Option<Vec<f64>>,
}

/// Settings of the limit's linear programs, with documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitSettings {
    /// Clarabel's feasibility and (absolute and relative) gap tolerances. Default 1e-10.
    pub tolerance: f64,
    /// Interior-point iteration limit per LP. Default 200.
    pub max_iter: u32,
}

impl Default for LimitSettings {
    fn default() -> Self {
        LimitSettings { tolerance: 1e-10, max_iter: 200 }
    }
}

/// One end of the hull along one state, as the LP solver found it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// x_K,i at the solver's primal point (the minimiser for a lower end, the maximiser for an
    /// upper end): an inner value, consistent with the data up to `violation`.
    pub value: f64,
    /// The dual objective: an outer value, up to the solver's dual residual.
    pub dual: f64,
    /// The largest violation of a constraint at the primal point, in the constraint's units
    /// (metres, m/s, … of the row it belongs to); 0 for an exactly feasible point.
    pub violation: f64,
    /// The solver's status.
    pub status: SolveStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// The hull of x\[K\] under one hypothesis: `lower[i]`, `upper[i]` are the ends along state i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hull {
    /// Lower ends (minimum of x_K,i).
    pub lower: Vec<Bound>,
    /// Upper ends (maximum of x_K,i).
    pub upper: Vec<Bound>,
    /// Wall-clock seconds of the solves.
    pub seconds: f64,
}

impl Hull {
    /// The widths upper − lower of the primal values.
    pub fn widths(&self) -> Vec<f64> {
        self.lower.iter().zip(&self.upper).map(|(l, u)| u.value - l.value).collect()
    }

    /// Every end solved to the requested accuracy (or to the reduced one).
    pub fn solved(&self) -> bool {
        self.lower.iter().chain(&self.upper).all(|b| b.status.has_solution())
    }

    /// The largest constraint violation of any end's primal point.
    pub fn violation(&self) -> f64 {
        self.lower.iter().chain(&self.upper).map(|b| b.violation).fold(0.0, f64::max)
    }
}

/// The limit at one K: nominal, with each unit's channels ignored, and the hull over those
/// hypotheses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// K: the hull is of x\[K\] given the samples 0..K−1.
    pub k: u64,
    /// Every channel trusted; `None` when the data contradict the model (infeasible LP).
    pub nominal: Option<Hull>,
    /// Per unit (its channels), the hull with those channels' rows dropped; `None` when the
    /// data contradict that hypothesis too.
    pub ignoring: Vec<(Vec<usize>, Option<Hull>)>,
}

impl Limit {
    /// The interval hull of the union over the hypotheses that stand (nominal and each unit
    /// ignored), as (lower, upper) primal values; `None` when every hypothesis is refuted.
    pub fn tolerant(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut hulls = self.nominal.iter().chain(self.ignoring.iter().filter_map(|(_, h)| h.as_ref()));
        let first = hulls.next()?;
        let mut lower: Vec<f64> = first.lower.iter().map(|b| b.value).collect();
        let mut upper: Vec<f64> = first.upper.iter().map(|b| b.value).collect();
        for h in hulls {
            for i in 0..lower.len() {
                lower[i] = lower[i].min(h.lower[i].value);
                upper[i] = upper[i].max(h.upper[i].value);
            }
        }
        Some((lower, upper))
    }
}

/// Computes the limit at `k` from `samples`: nominal, and with the channels of each entry of
/// `units` ignored (the hypotheses solved in parallel).
///
/// Errors as [`hull`].
pub fn limit(
    model: &Model,
    samples: &[Sample],
    k: u64,
    units: &[Vec<usize>],
    settings: &LimitSettings,
) -> Result<Limit> {
    let hypotheses: Vec<&[usize]> = std::iter::once(&[][..]).chain(units.iter().map(|u| &u[..])).collect();
    let mut hulls = hypotheses
        .par_iter()
        .map(|ignored| hull(model, samples, k, ignored, settings))
        .collect::<Result<Vec<_>>>()?
        .into_iter();
    let nominal = hulls.next().flatten();
    let ignoring = units.iter().cloned().zip(hulls).collect();
    Ok(Limit { k, nominal, ignoring })
}

/// The hull of x\[k\] given the samples with index < k, the channels `ignored` not used.
///
/// Returns `Ok(None)` when the LP solver certifies that no history is consistent (the data
/// refute the hypothesis). Errors: a network that reads the state interval (the consistent
/// set is then not a polytope), samples out of order or of the wrong size, an ignored channel
/// that does not exist, a missing sample whose command has no a-priori bound, bad settings.
pub fn hull(
    model: &Model,
    samples: &[Sample],
    k: u64,
    ignored: &[usize],
    settings: &LimitSettings,
) -> Result<Option<Hull>> {
    hull_with(model, samples, k, ignored, settings, false)
}

/// The hull of x\[k\] given the samples with index ≤ k: as [`hull`], with sample k's measurement
/// also used (its strips on x_k). The narrowest interval of x\[k\] an estimator can return once
/// it has read sample k; without sample k it is [`hull`].
///
/// Errors as [`hull`].
pub fn hull_through(
    model: &Model,
    samples: &[Sample],
    k: u64,
    ignored: &[usize],
    settings: &LimitSettings,
) -> Result<Option<Hull>> {
    hull_with(model, samples, k, ignored, settings, true)
}

/// [`hull`] (`through` false) or [`hull_through`] (`through` true).
fn hull_with(
    model: &Model,
    samples: &[Sample],
    k: u64,
    ignored: &[usize],
    settings: &LimitSettings,
    through: bool,
) -> Result<Option<Hull>> {
    if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
        return Err(Error::invalid("tolerance", format!("must be finite and > 0, got {}", settings.tolerance)));
    }
    Problem::build(model, samples, k, ignored, through)?.solve(settings)
}

/// A linear constraint lo ≤ Σ coef·z ≤ hi.
struct Row {
    terms: Vec<(usize, f64)>,
    lo: f64,
    hi: f64,
}

/// The LP of one hypothesis, before it is given to the solver.
struct Problem {
    n: usize,
    vars: usize,
    /// First variable of x_K.
    x_last: usize,
    rows: Vec<Row>,
}

impl Problem {
    /// The LP of x_k given the samples before k, and sample k's own with `through`.
    fn build(model: &Model, samples: &[Sample], k: u64, ignored: &[usize], through: bool) -> Result<Problem> {
        let (n, p, m) = (model.n(), model.p(), model.m());
        let cp = &model.coupling;
        let commands = cp.network.outputs();
        let q = model.e.ncols();
        if let Some(&bad) = ignored.iter().find(|&&j| j >= p) {
            return Err(Error::invalid("ignored channels", format!("channel {bad} does not exist (there are {p})")));
        }
        let constant = cp.network.layers().first().is_some_and(|l| l.weights.iter().all(|w| *w == 0.0));
        if cp.source == NetworkInput::StateInterval && !constant {
            return Err(Error::invalid(
                "network.source",
                "the exact limit is a linear program only when the network reads measured values \
                 (source = \"measurement\") or for a linear plant; with the state interval as its input the \
                 consistent set is not a polytope (any sound relaxation gives a lower bound on the limit, not the limit)",
            ));
        }
        if k > (1u64 << 24) {
            return Err(Error::invalid("K", format!("{k} samples are more than the limit computes (at most 2^24)")));
        }
        let steps = k as usize;
        // the samples used, by index
        let mut by_index: Vec<Option<&Sample>> = vec![None; steps];
        let mut at_k: Option<&Sample> = None;
        let mut last: Option<u64> = None;
        for (i, s) in samples.iter().enumerate() {
            if last.is_some_and(|l| s.index <= l) {
                return Err(Error::invalid(format!("samples[{i}]"), format!("index {} does not increase", s.index)));
            }
            last = Some(s.index);
            if s.y.len() != p || s.y.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(format!("samples[{i}].y"), format!("must be {p} finite values")));
            }
            if let Some(u) = &s.u {
                if u.len() != m || u.iter().any(|v| !v.is_finite()) {
                    return Err(Error::invalid(format!("samples[{i}].u"), format!("must be {m} finite values")));
                }
            }
            if s.index < k {
                by_index[s.index as usize] = Some(s);
            } else if s.index == k && through {
                at_k = Some(s);
            }
        }
        let command_net = model.command_network(NetworkInput::Measurement)?;
        let mut bounds = NetworkBounds::new(&command_net, BoundMethod::Ibp);
        let prior = match cp.output_clip {
            Some((lo, hi)) => Some((vec![lo; commands], vec![hi; commands])),
            None => model.network_output_bound().map(|g| (g.iter().map(|v| -v).collect(), g)),
        };
        // variables: x_0..x_K, then the commands that are not points and d, as they come
        let x = |step: usize, i: usize| step * n + i;
        let mut vars = (steps + 1) * n;
        let mut rows = Vec::new();
        let b = &model.bounds;
        for i in 0..n {
            rows.push(Row { terms: vec![(x(0, i), 1.0)], lo: b.x0.lower[i], hi: b.x0.upper[i] });
        }
        let (mut lo, mut hi) = (vec![0.0; commands], vec![0.0; commands]);
        let mut z_lo = vec![0.0; p + m];
        let mut z_hi = vec![0.0; p + m];
        // per command: Some(variable), or None with its value in `fixed`
        let mut command_var: Vec<Option<usize>> = vec![None; commands];
        let mut fixed = vec![0.0; commands];
        let mut d_var = vec![0usize; q];
        // y_k − v̄ ≤ C x_k ≤ y_k − v̲ for the channels not ignored
        let strips = |rows: &mut Vec<Row>, step: usize, s: &Sample| {
            for c in (0..p).filter(|c| !ignored.contains(c)) {
                let terms: Vec<(usize, f64)> =
                    (0..n).filter(|&j| model.c[(c, j)] != 0.0).map(|j| (x(step, j), model.c[(c, j)])).collect();
                if !terms.is_empty() {
                    rows.push(Row { terms, lo: s.y[c] - b.v.upper[c], hi: s.y[c] - b.v.lower[c] });
                }
            }
        };
        for step in 0..steps {
            // the command's enclosure
            match by_index[step] {
                Some(s) => {
                    z_lo[..p].copy_from_slice(&s.y);
                    z_hi[..p].copy_from_slice(&s.y);
                    match &s.u {
                        Some(u) => {
                            z_lo[p..].copy_from_slice(u);
                            z_hi[p..].copy_from_slice(u);
                        }
                        None => {
                            z_lo[p..].copy_from_slice(&b.u.lower);
                            z_hi[p..].copy_from_slice(&b.u.upper);
                        }
                    }
                    bounds.bound(&z_lo, &z_hi, &mut lo, &mut hi);
                }
                None if constant => {
                    z_lo[..p].fill(0.0);
                    z_hi[..p].fill(0.0);
                    z_lo[p..].copy_from_slice(&b.u.lower);
                    z_hi[p..].copy_from_slice(&b.u.upper);
                    bounds.bound(&z_lo, &z_hi, &mut lo, &mut hi);
                }
                None => match &prior {
                    Some((l, h)) => {
                        lo.copy_from_slice(l);
                        hi.copy_from_slice(h);
                    }
                    None => {
                        return Err(Error::invalid(
                            format!("sample {step}"),
                            "is missing, and the network's output has no a-priori bound to stand for its command \
                             (give network.clip)",
                        ))
                    }
                },
            }
            for j in 0..commands {
                if !(lo[j].is_finite() && hi[j].is_finite()) {
                    return Err(Error::invalid(
                        format!("sample {step}"),
                        format!("the network's command {j} has no finite bound there"),
                    ));
                }
                let mid = 0.5 * (lo[j] + hi[j]);
                if hi[j] - lo[j] <= POINT * mid.abs().max(1.0) {
                    command_var[j] = None;
                    fixed[j] = mid;
                } else {
                    command_var[j] = Some(vars);
                    rows.push(Row { terms: vec![(vars, 1.0)], lo: lo[j], hi: hi[j] });
                    vars += 1;
                }
            }
            for j in 0..q {
                d_var[j] = vars;
                rows.push(Row { terms: vec![(vars, 1.0)], lo: b.d.lower[j], hi: b.d.upper[j] });
                vars += 1;
            }
            // w̲ ≤ x_{k+1} − A x_k − B f_k − E d_k ≤ w̄
            for i in 0..n {
                let mut terms = vec![(x(step + 1, i), 1.0)];
                terms.extend((0..n).filter(|&j| model.a[(i, j)] != 0.0).map(|j| (x(step, j), -model.a[(i, j)])));
                let mut known = 0.0;
                for j in (0..commands).filter(|&j| cp.b[(i, j)] != 0.0) {
                    match command_var[j] {
                        Some(var) => terms.push((var, -cp.b[(i, j)])),
                        None => known += cp.b[(i, j)] * fixed[j],
                    }
                }
                terms.extend((0..q).filter(|&j| model.e[(i, j)] != 0.0).map(|j| (d_var[j], -model.e[(i, j)])));
                rows.push(Row { terms, lo: b.w.lower[i] + known, hi: b.w.upper[i] + known });
            }
            if let Some(s) = by_index[step] {
                strips(&mut rows, step, s);
            }
        }
        if let Some(s) = at_k {
            strips(&mut rows, steps, s);
        }
        Ok(Problem { n, vars, x_last: steps * n, rows })
    }

    /// The solver's data for the reference point `reference`: equality rows (lo = hi) first
    /// (zero cone), then each range row as two inequalities (non-negative cone).
    fn data(&self, reference: &[f64]) -> (CscMatrix<f64>, Vec<f64>, usize, usize) {
        let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let shift = |row: &Row| row.terms.iter().map(|&(j, c)| c * reference[j]).sum::<f64>();
        let mut r = 0;
        for row in self.rows.iter().filter(|row| row.lo == row.hi) {
            for &(j, c) in &row.terms {
                ri.push(r);
                ci.push(j);
                vals.push(c);
            }
            b.push(row.hi - shift(row));
            r += 1;
        }
        let equalities = r;
        for row in self.rows.iter().filter(|row| row.lo != row.hi) {
            let s = shift(row);
            for &(j, c) in &row.terms {
                ri.extend([r, r + 1]);
                ci.extend([j, j]);
                vals.extend([c, -c]);
            }
            b.extend([row.hi - s, s - row.lo]);
            r += 2;
        }
        (CscMatrix::new_from_triplets(r, self.vars, ri, ci, vals), b, equalities, r - equalities)
    }

    /// The largest violation of a row at reference + δ (computed relative to the reference).
    fn violation(&self, reference: &[f64], delta: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for row in &self.rows {
            let s: f64 = row.terms.iter().map(|&(j, c)| c * reference[j]).sum();
            let r: f64 = row.terms.iter().map(|&(j, c)| c * delta[j]).sum();
            worst = worst.max((row.lo - s) - r).max(r - (row.hi - s));
        }
        worst
    }

    fn solve(&self, settings: &LimitSettings) -> Result<Option<Hull>> {
        let started = std::time::Instant::now();
        let solver_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(settings.max_iter)
            .presolve_enable(false)
            .tol_feas(settings.tolerance)
            .tol_gap_abs(settings.tolerance)
            .tol_gap_rel(settings.tolerance)
            .tol_infeas_abs(settings.tolerance)
            .tol_infeas_rel(settings.tolerance)
            .build()
            .map_err(|e| Error::invalid("limit settings", format!("{e:?}")))?;
        let zero = vec![0.0; self.vars];
        let (a, b, eq, ineq) = self.data(&zero);
        let pmat = CscMatrix::zeros((self.vars, self.vars));
        let cones = [ZeroConeT(eq), NonnegativeConeT(ineq)];
        // a feasible reference: the LP with no objective
        let mut solver = DefaultSolver::new(&pmat, &zero, &a, &b, &cones, solver_settings)
            .map_err(|e| Error::invalid("limit", format!("the LP could not be set up: {e}")))?;
        solver.solve();
        let status: SolveStatus = solver.solution.status.into();
        if status.claims_infeasible() {
            return Ok(None);
        }
        let reference = if status.has_solution() { solver.solution.x.clone() } else { zero.clone() };
        let (_, b_shifted, _, _) = self.data(&reference);
        solver.update_b(&b_shifted).map_err(|e| Error::invalid("limit", format!("the LP data update failed: {e}")))?;
        let mut q = vec![0.0; self.vars];
        let mut end = |solver: &mut DefaultSolver<f64>, i: usize, sign: f64| -> Result<Bound> {
            let col = self.x_last + i;
            q[col] = sign;
            solver.update_q(&q).map_err(|e| Error::invalid("limit", format!("the LP data update failed: {e}")))?;
            q[col] = 0.0;
            solver.solve();
            let sol = &solver.solution;
            let status: SolveStatus = sol.status.into();
            let violation = self.violation(&reference, &sol.x);
            Ok(Bound {
                value: reference[col] + sol.x[col],
                dual: reference[col] + sign * sol.obj_val_dual,
                violation,
                status,
                iterations: sol.iterations,
            })
        };
        let mut lower = Vec::with_capacity(self.n);
        let mut upper = Vec::with_capacity(self.n);
        for i in 0..self.n {
            lower.push(end(&mut solver, i, 1.0)?);
            upper.push(end(&mut solver, i, -1.0)?);
        }
        if lower.iter().chain(&upper).any(|b| b.status.claims_infeasible()) {
            return Ok(None);
        }
        Ok(Some(Hull { lower, upper, seconds: started.elapsed().as_secs_f64() }))
    }
}

/// A command enclosure narrower than this, relative to max(1, |midpoint|), is taken as its
/// midpoint (folded into the dynamics' bounds).
const POINT: f64 = 1e-12;
