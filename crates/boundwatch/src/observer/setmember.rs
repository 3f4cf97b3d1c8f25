//! The set-membership estimator with memory (docs/method.md §9.2–9.3): a zonotope of the states
//! consistent with the model, its bounds and every measurement so far.
//!
//! Invariant (soundness): if x\[0\] ∈ \[x̲0, x̄0\] and for every t the true w\[t\], v\[t\], d\[t\] and
//! u\[t\] lie in their bounds (and the plant's matrices within their radii), then after every
//! [`SetMember::step`] the zonotope held contains x\[t+1\], and the returned `x` ∋ x\[t\],
//! `x_pred` ∋ x\[t+1\], `y_pred` ∋ y\[t+1\], `y` ∋ the fault-free y\[t\], for the exact values, in
//! spite of floating point (every operation of [`crate::zonotope`] carries its rounding bound).
//!
//! A step with y\[t\]: the channels whose measurement lies in its predicted interval
//! (hᵀZ + \[v\], exact for a zonotope) are intersected with their strips
//! {x : y_i − v̄_i ≤ C_i x ≤ y_i − v̲_i} (a channel outside is flagged as a fault and not used);
//! `x` is the hull of the result. Then the time update
//! Z ← (A − L C) Z ⊕ L (y − \[v\]) ⊕ B \[f\] ⊕ E \[d\] ⊕ \[w\] with any gain L (no sign condition;
//! L = 0 is the pure set-membership estimator) and order reduction to the generator budget.
//! B\[f\] and E\[d\] enter as generators B diag(rad f), E diag(rad d) (they keep the correlation
//! between the states they drive); the radii ΔB|f|, ΔE|d| of a sampled plant go into the box
//! \[w\], as in [`crate::system::Model::disturbance_box`]. The network's command f is bounded
//! from the measured y (a point, with its rounding bound, when u is known). For a network
//! reading the state (and for a step without a measurement) B f enters through CROWN's linear
//! relaxation over the hull's box (docs/method.md §9.2): B f = Λ z + b + r on the box, the
//! state part Λ_x added to the time map (so B f keeps its correlation with the state), the
//! noise and input parts as generators, the rest r as a box; each row falls back to the box
//! of B f, and the whole step to the bound method's box of f (IBP or CROWN), where that gives
//! narrower rows. A step allocates nothing.

use crate::bounds::{BoundMethod, LinearRelaxation, NetworkBounds};
use crate::check::check_box;
use crate::error::{Error, Result};
#[cfg(not(feature = "std"))]
use crate::float::CoreFloat as _;
use crate::interval::{
    dot_allowance, finite_with_error, midpoint_radius, product_with_error, widen_down, widen_up, IntervalVec, Intervals,
};
use crate::observer::Step;
use crate::system::{row_major, Model, NetworkInput};
use crate::zonotope::{LinearMap, StripOutcome, Zonotope};
use alloc::{format, vec, vec::Vec};
use nalgebra::DMatrix;

/// The default generator budget per state: 2 n generators in all (on the ACC, up to 16 n
/// narrows no state by more than 2 %, at twice the step time already for 4 n).
pub const DEFAULT_GENERATORS_PER_STATE: usize = 2;

/// The least generator budget per state of the bank's set-membership member for a hypothesis
/// that ignores channels (its budget is the larger of this times n and `generators`): such a
/// member learns the ignored states through the other strips and their memory λ
/// ([`SetMember::ignoring`]), which needs more correlations; on the ACC the member without v_e
/// is 6–18× the exact hull at 2 n, up to 3.04× at 3 n, at most 2.8× at 4 n.
pub const IGNORING_MEMBER_GENERATORS_PER_STATE: usize = 4;

/// Options of the set-membership estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetMemberOptions {
    /// Generators kept after each step (the error box counts as n); at least 2 n.
    pub generators: usize,
    /// The network bound method (for a network reading the state, and missing samples).
    pub bound_method: BoundMethod,
}

/// The run-time set-membership estimator. Owns every buffer it uses.
#[derive(Debug, Clone)]
pub struct SetMember {
    n: usize,
    p: usize,
    m: usize,
    q: usize,
    source: NetworkInput,
    zonotope: Zonotope,
    /// The time map (A, or A − L C) with its error radius.
    map: LinearMap,
    /// A with its error radius (the map of a step without a measurement).
    open_map: LinearMap,
    /// L (n × p, row-major) when a gain is used.
    gain: Option<Vec<f64>>,
    /// −L diag(rad v) columns (column j at j n), −L mid(v) with its error (which includes the
    /// rounding of the columns), L y scratch.
    gain_noise: Vec<f64>,
    gain_shift: Vec<f64>,
    gain_shift_error: Vec<f64>,
    /// C (p × n, row-major).
    c: Vec<f64>,
    /// (state, C_i,state) per output row when every row of C has one non-zero entry (then the
    /// predicted outputs are projections on axes); empty otherwise.
    axes: Vec<(usize, f64)>,
    v_mid: Vec<f64>,
    v_rad: Vec<f64>,
    v: IntervalVec,
    /// E diag(rad d) columns (column j at j n).
    e_columns: Vec<f64>,
    /// The constant part of every time update, E mid(d) + mid(\[w\]) (\[w\] widened by
    /// ΔB|f| + ΔE|d|), with its error radius: the rounding of E mid(d), of the columns and of
    /// this sum, and rad(\[w\]).
    e_shift: Vec<f64>,
    e_shift_error: Vec<f64>,
    /// B (n × commands, row-major).
    b: Vec<f64>,
    commands: usize,
    /// The network to its commands, from [y; u] or [x; v; u] (the step's source).
    net: NetworkBounds,
    /// From [x; v; u]: for a step without a measurement.
    net_state: NetworkBounds,
    /// The linear relaxation of B f over [x; v; u] (see SetMember::relax).
    relaxed: Relaxed,
    x0: IntervalVec,
    // per-step buffers
    x: IntervalVec,
    x_pred: IntervalVec,
    expected_y: IntervalVec,
    last_expected_y: IntervalVec,
    faults: Vec<bool>,
    net_in: IntervalVec,
    cmd_lo: Vec<f64>,
    cmd_hi: Vec<f64>,
    column: Vec<f64>,
    column_error: Vec<f64>,
    shift: Vec<f64>,
    shift_error: Vec<f64>,
    // the intersection with another estimate (see SetMember::intersect_with)
    both_x: IntervalVec,
    both_x_pred: IntervalVec,
    both_y_pred: IntervalVec,
    both_y: IntervalVec,
    both_faults: Vec<bool>,
    /// Per output: its strips are used (see SetMember::ignoring).
    trusted: Vec<bool>,
    /// The last measurement's strips missed the set (see SetMember::inconsistent).
    inconsistent: bool,
    /// Per output j (row-major p × n, or empty): the memory λ of its strip for the states no
    /// trusted channel measures (see SetMember::ignoring).
    memory: Vec<f64>,
}

/// The workspace of the relaxed network term (docs/method.md §9.2).
#[derive(Debug, Clone)]
struct Relaxed {
    /// Whether steps use the relaxation (see SetMember::set_relaxation).
    enabled: bool,
    /// Steps that used it, and rows of them that took its lines (not a box).
    steps: u64,
    line_rows: u64,
    /// B f (n outputs) from [x; v; u], compiled for CROWN.
    net: NetworkBounds,
    lines: LinearRelaxation,
    /// The time maps dense (row-major) with their error radii: the map with a measurement
    /// (A or A − L C) and without one (A).
    map: Vec<f64>,
    map_error: Vec<f64>,
    open: Vec<f64>,
    open_error: Vec<f64>,
    /// The map of the step, M + Λ_x, its error radius and its sparse form.
    step_map: Vec<f64>,
    step_error: Vec<f64>,
    linear: LinearMap,
    /// Per row i: the slopes Λ_i chosen (n + p + m), the offset b_i, r_i's bounds.
    slopes: Vec<f64>,
    offsets: Vec<f64>,
    r_lo: Vec<f64>,
    r_hi: Vec<f64>,
    /// A row of M + Λ_x (for its projection), the inputs' midpoints and radii.
    row: Vec<f64>,
    mid: Vec<f64>,
    rad: Vec<f64>,
}

/// An upper bound of max over z ∈ [lo, hi] of Σ_s (a_s − b_s) z_s + (a0 − b0), in exact
/// arithmetic on the given numbers: each difference within ε|d| of the computed d (one
/// rounding), each product and the sum within the dot product's a-priori bound.
fn max_of_difference(a: &[f64], b: &[f64], a0: f64, b0: f64, lo: &[f64], hi: &[f64]) -> f64 {
    let (mut sum, mut size, mut extra) = (0.0, 0.0, 0.0);
    for s in 0..a.len() {
        let d = a[s] - b[s];
        if d == 0.0 {
            continue;
        }
        let term = (d * lo[s]).max(d * hi[s]);
        sum += term;
        size += term.abs();
        extra += d.abs() * lo[s].abs().max(hi[s].abs());
    }
    let d0 = a0 - b0;
    sum += d0;
    size += d0.abs();
    let gamma = dot_allowance(a.len() + 2);
    widen_up(sum, gamma * size + 2.0 * f64::EPSILON * (extra + d0.abs()))
}

/// What drives the time update's network term.
#[derive(Clone, Copy)]
enum Command<'a> {
    /// Bounded here, from the measurement (or the state hull).
    Network,
    /// Any command in this box (a missing sample: bounded from the state hull when None).
    Box(Option<(&'a [f64], &'a [f64])>),
    /// Exactly this command reached the plant.
    Applied(&'a [f64]),
}

/// Row-major M (rows × cols) times the vector x, with the a-priori rounding bound per row.
fn product(m: &[f64], rows: usize, cols: usize, x: &[f64], out: &mut [f64], out_error: &mut [f64]) {
    let gamma = dot_allowance(cols);
    for i in 0..rows {
        let (mut s, mut s_abs) = (0.0, 0.0);
        for j in 0..cols {
            let t = m[i * cols + j] * x[j];
            s += t;
            s_abs += t.abs();
        }
        out[i] = s;
        out_error[i] = widen_up(gamma * s_abs, 0.0);
    }
}

impl SetMember {
    /// Builds the estimator for `model`; `gain` is any L (n × p, no sign condition, for
    /// example a verified [`crate::design::Gain`]'s `l`), or None for the pure set-membership
    /// estimator (L = 0).
    ///
    /// Errors: a gain of the wrong shape or with a non-finite entry, a generator budget below 2 n, a network that cannot
    /// be compiled for the model.
    pub fn new(model: &Model, gain: Option<&DMatrix<f64>>, options: SetMemberOptions) -> Result<SetMember> {
        let (n, p, m, q) = (model.n(), model.p(), model.m(), model.e.ncols());
        let commands = model.coupling.network.outputs();
        let (map, map_error, l) = match gain {
            Some(l) => {
                if l.nrows() != n || l.ncols() != p {
                    return Err(Error::invalid(
                        "gain",
                        format!("must be {n}×{p} (states × outputs), got {}×{}", l.nrows(), l.ncols()),
                    ));
                }
                crate::system::check_matrix("gain", l)?;
                // M = A − L C with the rounding of L C and of the subtraction, and ΔA
                let (lc, lc_error) = product_with_error(&row_major(l), &[], &row_major(&model.c), &[], n, p, n);
                let a = row_major(&model.a);
                let a_error = row_major(&model.a_error);
                let mut map = vec![0.0; n * n];
                let mut map_error = vec![0.0; n * n];
                for k in 0..n * n {
                    let (value, error) = finite_with_error(
                        a[k] - lc[k],
                        widen_up(lc_error[k] + a_error[k] + (a[k] - lc[k]).abs() * f64::EPSILON, 0.0),
                    );
                    map[k] = value;
                    map_error[k] = error;
                }
                (map, map_error, Some(row_major(l)))
            }
            None => (row_major(&model.a), row_major(&model.a_error), None),
        };
        let v = IntervalVec::new("bounds.v", model.bounds.v.lower.clone(), model.bounds.v.upper.clone())?;
        let (v_mid, v_rad): (Vec<f64>, Vec<f64>) = v.view().iter().map(midpoint_radius).unzip();
        // −L diag(rad v) and −L mid(v)
        let (mut gain_noise, mut gain_noise_error) = (Vec::new(), vec![0.0; n]);
        let (mut gain_shift, mut gain_shift_error) = (vec![0.0; n], vec![0.0; n]);
        if let Some(l) = &l {
            gain_noise = vec![0.0; n * p];
            for j in 0..p {
                for i in 0..n {
                    let g = -l[i * p + j] * v_rad[j];
                    gain_noise[j * n + i] = g;
                    gain_noise_error[i] = widen_up(gain_noise_error[i] + g.abs() * f64::EPSILON, 0.0);
                }
            }
            let neg_l: Vec<f64> = l.iter().map(|v| -v).collect();
            product(&neg_l, n, p, &v_mid, &mut gain_shift, &mut gain_shift_error);
            // the columns' rounding as a symmetric radius of the shift
            for (e, g) in gain_shift_error.iter_mut().zip(&gain_noise_error) {
                *e = widen_up((*e + g) * (1.0 + 2.0 * f64::EPSILON), 0.0);
            }
        }
        // [w] + ΔB|f| + ΔE|d|: the disturbance box of the model with d = 0, plus ΔE|d|
        let mut without_d = model.clone();
        without_d.bounds.d.lower.iter_mut().for_each(|v| *v = 0.0);
        without_d.bounds.d.upper.iter_mut().for_each(|v| *v = 0.0);
        let mut w = without_d.disturbance_box();
        for i in 0..n {
            let mut slack = 0.0;
            for j in 0..q {
                let size = model.bounds.d.lower[j].abs().max(model.bounds.d.upper[j].abs());
                slack = widen_up(slack + widen_up(model.e_error[(i, j)] * size, 0.0), 0.0);
            }
            if slack > 0.0 {
                w.lower[i] = (w.lower[i] - slack).next_down();
                w.upper[i] = (w.upper[i] + slack).next_up();
            }
        }
        let w = IntervalVec::new("bounds.w", w.lower, w.upper)?;
        // E diag(rad d) and E mid(d)
        let e = row_major(&model.e);
        let (d_mid, d_rad): (Vec<f64>, Vec<f64>) =
            model.bounds.d.lower.iter().zip(&model.bounds.d.upper).map(|(l, u)| midpoint_radius((*l, *u))).unzip();
        let mut e_columns = vec![0.0; n * q];
        let mut e_columns_error = vec![0.0; n];
        for j in 0..q {
            for i in 0..n {
                let g = e[i * q + j] * d_rad[j];
                e_columns[j * n + i] = g;
                e_columns_error[i] = widen_up(e_columns_error[i] + g.abs() * f64::EPSILON, 0.0);
            }
        }
        let (mut e_shift, mut e_shift_error) = (vec![0.0; n], vec![0.0; n]);
        product(&e, n, q, &d_mid, &mut e_shift, &mut e_shift_error);
        // E mid(d) + mid[w], one constant shift per step: [w] ⊆ mid ± rad, the sum's rounding
        // (at most |sum| ε) and the errors (each sum of non-negative terms inflated for its
        // three roundings) as its radius
        for i in 0..n {
            let (w_mid, w_rad) = midpoint_radius(w.view().get(i));
            let sum = e_shift[i] + w_mid;
            let radius = e_shift_error[i] + e_columns_error[i] + w_rad + sum.abs() * f64::EPSILON;
            e_shift[i] = sum;
            e_shift_error[i] = widen_up(radius * (1.0 + 4.0 * f64::EPSILON), 0.0);
        }
        let net = NetworkBounds::new(&model.command_network(model.coupling.source)?, options.bound_method);
        let net_state = NetworkBounds::new(&model.command_network(NetworkInput::StateInterval)?, options.bound_method);
        let inputs = n + p + m;
        let a = row_major(&model.a);
        let a_error = row_major(&model.a_error);
        // (built dense, without zeros and with an error radius: LinearMap::assign then never
        // allocates, also in a clone)
        let dense = vec![1.0; n * n];
        let relaxed = Relaxed {
            enabled: true,
            steps: 0,
            line_rows: 0,
            net: NetworkBounds::new(&model.plant_network(NetworkInput::StateInterval)?, BoundMethod::Crown),
            lines: LinearRelaxation::new(inputs, n),
            map: map.clone(),
            map_error: map_error.clone(),
            open: a.clone(),
            open_error: a_error.clone(),
            step_map: vec![0.0; n * n],
            step_error: vec![0.0; n * n],
            linear: LinearMap::new(n, &dense, &dense),
            slopes: vec![0.0; n * inputs],
            offsets: vec![0.0; n],
            r_lo: vec![0.0; n],
            r_hi: vec![0.0; n],
            row: vec![0.0; n],
            mid: vec![0.0; inputs],
            rad: vec![0.0; inputs],
        };
        // between two reductions: n from the error box before the strips, p strips, then the
        // time update's columns (the command's, or the relaxation's noise and input columns)
        let room = n + p + q + commands.max(p + m) + if l.is_some() { p } else { 0 };
        let zonotope = Zonotope::new(n, options.generators, room)?;
        let net_inputs = net.inputs().max(net_state.inputs());
        let mut estimator = SetMember {
            n,
            p,
            m,
            q,
            source: model.coupling.source,
            zonotope,
            map: LinearMap::new(n, &map, &map_error),
            open_map: LinearMap::new(n, &a, &a_error),
            gain: l,
            gain_noise,
            gain_shift,
            gain_shift_error,
            c: row_major(&model.c),
            axes: {
                let rows: Vec<Vec<(usize, f64)>> = (0..p)
                    .map(|i| (0..n).filter(|&j| model.c[(i, j)] != 0.0).map(|j| (j, model.c[(i, j)])).collect())
                    .collect();
                if rows.iter().all(|r| r.len() == 1) {
                    rows.iter().map(|r| r[0]).collect()
                } else {
                    Vec::new()
                }
            },
            v_mid,
            v_rad,
            v,
            e_columns,
            e_shift,
            e_shift_error,
            b: row_major(&model.coupling.b),
            commands,
            net,
            net_state,
            relaxed,
            x0: IntervalVec::new("bounds.x0", model.bounds.x0.lower.clone(), model.bounds.x0.upper.clone())?,
            x: IntervalVec::zeros(n),
            x_pred: IntervalVec::zeros(n),
            expected_y: IntervalVec::zeros(p),
            last_expected_y: IntervalVec::zeros(p),
            faults: vec![false; p],
            net_in: IntervalVec::zeros(net_inputs),
            cmd_lo: vec![0.0; commands],
            cmd_hi: vec![0.0; commands],
            column: vec![0.0; n],
            column_error: vec![0.0; n],
            shift: vec![0.0; n],
            shift_error: vec![0.0; n],
            both_x: IntervalVec::zeros(n),
            both_x_pred: IntervalVec::zeros(n),
            both_y_pred: IntervalVec::zeros(p),
            both_y: IntervalVec::zeros(p),
            both_faults: vec![false; p],
            trusted: vec![true; p],
            inconsistent: false,
            memory: Vec::new(),
        };
        estimator.reset();
        Ok(estimator)
    }

    /// Back to t = 0: the set is the box [x̲0, x̄0].
    pub fn reset(&mut self) {
        let x0 = core::mem::replace(&mut self.x0, IntervalVec::zeros(0));
        self.restart(x0.view());
        self.x0 = x0;
    }

    /// The set becomes the box `x` (sound for x\[t\] before its measurement) and the predicted
    /// output follows.
    fn restart(&mut self, x: Intervals<'_>) {
        self.zonotope.set_box(x.lower(), x.upper());
        self.x_pred.copy_at(0, x);
        self.predict_outputs();
    }

    /// Replaces the set by the box [lower, upper] of x\[t\] before its measurement (a restart
    /// from a box known to be sound). Errors (wrong length, non-finite or inverted bounds)
    /// leave the estimator unchanged.
    pub fn set_state(&mut self, lower: &[f64], upper: &[f64]) -> Result<()> {
        check_box("state", lower, upper, self.n)?;
        self.restart(Intervals::from_parts(lower, upper));
        Ok(())
    }

    /// The hull of the current set: x\[t\] before the measurement y\[t\] arrives.
    pub fn state(&self) -> Intervals<'_> {
        self.x_pred.view()
    }

    /// The zonotope held (x\[t\] before its measurement).
    pub fn zonotope(&self) -> &Zonotope {
        &self.zonotope
    }

    /// The number of outputs p.
    pub fn outputs(&self) -> usize {
        self.p
    }

    /// The number of exogenous inputs m.
    pub fn inputs(&self) -> usize {
        self.m
    }

    fn check_input(&self, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64]) -> Result<()> {
        super::check_sample(self.p, self.m, y, u_lower, u_upper)
    }

    /// One step with measurement y\[t\] and input bounds u\[t\] ∈ \[u_lower, u_upper\].
    /// Errors (wrong length, NaN/Inf, inverted input bounds) leave the estimator unchanged.
    pub fn step(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Result<Step<'_>> {
        self.check_input(Some(y), u_lower, u_upper)?;
        Ok(self.step_prechecked(y, u_lower, u_upper))
    }

    /// [`SetMember::step`] for a caller that has checked y and u itself.
    pub(crate) fn step_prechecked(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Step<'_> {
        self.measure(y);
        self.time_update(Some(y), u_lower, u_upper, Command::Network);
        self.result()
    }

    /// [`SetMember::step_prechecked`] with the network's commands already bounded for this
    /// (y, u): `lower`, `upper` must be what [`SetMember::commands`] of an estimator of the same
    /// model (same network, same bound method) reports after its step on the same sample, for
    /// a network that reads the measurement ([`SetMember::reads_measurement`]); the bank shares
    /// them. The same result as bounding them here.
    pub(crate) fn step_with_commands(
        &mut self,
        y: &[f64],
        u_lower: &[f64],
        u_upper: &[f64],
        lower: &[f64],
        upper: &[f64],
    ) -> Step<'_> {
        debug_assert!(self.reads_measurement() && lower.len() == self.commands && upper.len() == self.commands);
        self.measure(y);
        self.time_update(Some(y), u_lower, u_upper, Command::Box(Some((lower, upper))));
        self.result()
    }

    /// The network's commands as the last step bounded them (lower, upper).
    pub(crate) fn commands(&self) -> (&[f64], &[f64]) {
        (&self.cmd_lo, &self.cmd_hi)
    }

    /// Whether the network reads the measured y (then its commands depend on (y, u) alone).
    pub(crate) fn reads_measurement(&self) -> bool {
        self.source == NetworkInput::Measurement
    }

    /// One step where the network's (clipped) output that reached the plant is known
    /// (`applied`, one entry per network output). Sound when that is what the plant received.
    pub fn step_with_applied_output(
        &mut self,
        y: &[f64],
        u_lower: &[f64],
        u_upper: &[f64],
        applied: &[f64],
    ) -> Result<Step<'_>> {
        self.check_input(Some(y), u_lower, u_upper)?;
        if applied.len() != self.commands {
            return Err(Error::invalid(
                "applied",
                format!("has {} entries, expected {}", applied.len(), self.commands),
            ));
        }
        crate::check::check_finite("applied", applied)?;
        self.measure(y);
        self.time_update(Some(y), u_lower, u_upper, Command::Applied(applied));
        Ok(self.result())
    }

    /// One step without a measurement: the network bounded over the hull (or any command in
    /// `commands`, lower and upper per network output, when given). No fault is flagged.
    pub fn step_without_measurement(
        &mut self,
        u_lower: &[f64],
        u_upper: &[f64],
        commands: Option<(&[f64], &[f64])>,
    ) -> Result<Step<'_>> {
        self.check_input(None, u_lower, u_upper)?;
        if let Some((lo, hi)) = commands {
            check_box("commands", lo, hi, self.commands)?;
        }
        self.faults.iter_mut().for_each(|f| *f = false);
        self.inconsistent = false;
        self.x.copy_at(0, self.x_pred.view());
        self.time_update(None, u_lower, u_upper, Command::Box(commands));
        Ok(self.result())
    }

    /// Fault test and strips of the measurement y\[t\]; `x` becomes the hull.
    fn measure(&mut self, y: &[f64]) {
        let (n, p) = (self.n, self.p);
        let (lo, hi) = (self.expected_y.lower(), self.expected_y.upper());
        for i in 0..p {
            self.faults[i] = (y[i] < lo[i]) | (y[i] > hi[i]);
        }
        self.inconsistent = false;
        // A strip turns only the error box entries on its support into generators; a state
        // whose channel is not used this step (ignored, or flagged) would keep its entry as a
        // box, uncorrelated with the states that are measured. Then the whole box becomes
        // generators first, so the strips of the others can narrow it.
        if (0..p).any(|i| self.faults[i] || !self.trusted[i]) {
            self.zonotope.flush_error_box();
        }
        for i in 0..p {
            if self.faults[i] || !self.trusted[i] {
                continue;
            }
            // C_i x = y_i − v_i ∈ (y_i − mid v_i) ± rad v_i, the subtraction's rounding added
            let centre = y[i] - self.v_mid[i];
            let sigma = widen_up(self.v_rad[i] + centre.abs() * f64::EPSILON, 0.0);
            let h = &self.c[i * n..(i + 1) * n];
            let memory = self.memory.get(i * n..(i + 1) * n).unwrap_or(&[]);
            let outcome = self.zonotope.intersect_strip_with_memory(h, centre, sigma, memory);
            if outcome == StripOutcome::Disjoint {
                // inconsistent with the channels used before it: skipping the strip is sound
                self.inconsistent = true;
                continue;
            }
        }
        let (x_lo, x_hi) = self.x.parts_mut();
        self.zonotope.hull(x_lo, x_hi);
    }

    /// Bounds the network's commands into (cmd_lo, cmd_hi).
    fn bound_commands(&mut self, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64]) {
        let (n, p) = (self.n, self.p);
        match (y, self.source) {
            (Some(y), NetworkInput::Measurement) => {
                let k = self.net.inputs();
                self.net_in.copy_point_at(0, y);
                self.net_in.copy_at(p, Intervals::from_parts(u_lower, u_upper));
                let (lo, hi) = (&self.net_in.lower()[..k], &self.net_in.upper()[..k]);
                self.net.bound(lo, hi, &mut self.cmd_lo, &mut self.cmd_hi);
            }
            _ => {
                let net = if y.is_some() { &mut self.net } else { &mut self.net_state };
                let k = net.inputs();
                self.net_in.copy_at(0, self.x.view());
                self.net_in.copy_at(n, self.v.view());
                self.net_in.copy_at(n + p, Intervals::from_parts(u_lower, u_upper));
                let (lo, hi) = (&self.net_in.lower()[..k], &self.net_in.upper()[..k]);
                net.bound(lo, hi, &mut self.cmd_lo, &mut self.cmd_hi);
            }
        }
    }

    /// Z ← M Z ⊕ L (y − \[v\]) ⊕ B \[f\] ⊕ E \[d\] ⊕ \[w\], reduced; `x_pred` and the predicted
    /// outputs follow.
    fn time_update(&mut self, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64], command: Command<'_>) {
        let n = self.n;
        let outs = self.commands;
        // without a measurement the gain has nothing to correct with: the open-loop map A
        let open = y.is_none() && self.gain.is_some();
        let relaxed = match command {
            Command::Network | Command::Box(None) => {
                self.bound_commands(y, u_lower, u_upper);
                // the command bounded over [x; v; u]: the linear relaxation may replace it
                (y.is_none() || self.source == NetworkInput::StateInterval) && self.relax(open)
            }
            Command::Box(Some((lo, hi))) => {
                self.cmd_lo.copy_from_slice(lo);
                self.cmd_hi.copy_from_slice(hi);
                false
            }
            Command::Applied(a) => {
                self.cmd_lo.copy_from_slice(a);
                self.cmd_hi.copy_from_slice(a);
                false
            }
        };
        if relaxed {
            self.zonotope.linear_map(&self.relaxed.linear);
        } else if open {
            self.zonotope.linear_map(&self.open_map);
        } else {
            self.zonotope.linear_map(&self.map);
        }
        // L y − L mid(v) and −L diag(rad v)
        if let (Some(l), Some(y)) = (&self.gain, y) {
            product(l, n, self.p, y, &mut self.shift, &mut self.shift_error);
            self.zonotope.shift(&self.shift, &self.shift_error);
            self.zonotope.shift(&self.gain_shift, &self.gain_shift_error);
            for j in 0..self.p {
                self.zonotope.add_generator(&self.gain_noise[j * n..(j + 1) * n], &[]);
            }
        }
        if relaxed {
            self.add_relaxed_terms();
            self.zonotope.shift(&self.e_shift, &self.e_shift_error);
        } else {
            // (with the constant shift of E [d] and [w])
            self.add_command_box(outs);
        }
        // E [d] and [w]: the columns E diag(rad d) (the constant shift, E mid(d) + mid[w] with
        // the radius of both, is in above)
        for j in 0..self.q {
            self.zonotope.add_generator(&self.e_columns[j * n..(j + 1) * n], &[]);
        }
        self.zonotope.reduce();
        core::mem::swap(&mut self.expected_y, &mut self.last_expected_y);
        if self.axes.is_empty() {
            let (lo, hi) = self.x_pred.parts_mut();
            self.zonotope.hull(lo, hi);
            self.predict_outputs();
        } else {
            // (the hull and the outputs' projections from one pass over the generators)
            let x_pred = self.x_pred.parts_mut();
            self.zonotope.hull_and_project_axes(x_pred, &self.axes, self.expected_y.parts_mut());
            self.add_output_noise();
        }
    }

    /// B \[f\] from the command box: the centre B mid(f), a generator B_j rad(f_j) per command;
    /// the time update's constant shift (`e_shift`) with the centre, in one shift (the
    /// rounding of B mid(f) + e_shift and both radii in its error).
    fn add_command_box(&mut self, outs: usize) {
        let n = self.n;
        let gamma = dot_allowance(outs);
        for i in 0..n {
            let (mut s, mut s_abs) = (0.0, 0.0);
            for j in 0..outs {
                let (mid, _) = midpoint_radius((self.cmd_lo[j], self.cmd_hi[j]));
                let t = self.b[i * outs + j] * mid;
                s += t;
                s_abs += t.abs();
            }
            let total = s + self.e_shift[i];
            self.shift[i] = total;
            let error = gamma * s_abs + self.e_shift_error[i] + total.abs() * f64::EPSILON;
            self.shift_error[i] = widen_up(error, error * (2.0 * f64::EPSILON));
        }
        self.zonotope.shift(&self.shift, &self.shift_error);
        for j in 0..outs {
            let (_, rad) = midpoint_radius((self.cmd_lo[j], self.cmd_hi[j]));
            if rad == 0.0 {
                continue;
            }
            for i in 0..n {
                let g = self.b[i * outs + j] * rad;
                self.column[i] = g;
                self.column_error[i] = widen_up(g.abs() * f64::EPSILON, 0.0);
            }
            self.zonotope.add_generator(&self.column, &self.column_error);
        }
    }

    /// The linear relaxation of B f over the box [x; v; u] in `net_in` (docs/method.md §9.2),
    /// row by row the narrower of its lines and its box, when that narrows some row of the
    /// step beyond the command box in (cmd_lo, cmd_hi); then the step's map M + Λ_x and the
    /// rows' slopes, offsets and r are ready for [`SetMember::add_relaxed_terms`]. Returns
    /// false (the command box is used) otherwise, or when the relaxation is not finite. The
    /// choice uses the widths of the hull's rows this step (exact projections of the set);
    /// it does not affect soundness, every choice is an enclosure.
    fn relax(&mut self, open: bool) -> bool {
        let (n, outs) = (self.n, self.commands);
        let r = &mut self.relaxed;
        if !r.enabled {
            return false;
        }
        let k = r.net.inputs();
        let (lo, hi) = (&self.net_in.lower()[..k], &self.net_in.upper()[..k]);
        if !crate::check::all_finite(lo) || !crate::check::all_finite(hi) || !r.net.relax(lo, hi, &mut r.lines) {
            return false;
        }
        for s in 0..k {
            (r.mid[s], r.rad[s]) = midpoint_radius((lo[s], hi[s]));
        }
        let (map, map_error) = if open { (&r.open, &r.open_error) } else { (&r.map, &r.map_error) };
        let mut narrower = false;
        let mut line_rows = 0;
        for i in 0..n {
            let m_row = &map[i * n..(i + 1) * n];
            let (p_lo, p_hi) = self.zonotope.project(m_row);
            let base = p_hi - p_lo;
            // the command box's row B_i [f], and the box of (B f)_i: the relaxation's bounds
            // intersected with B_i [f] (both contain it)
            let (mut centre, mut radius, mut size) = (0.0, 0.0, 0.0);
            for j in 0..outs {
                let (mid, rad) = midpoint_radius((self.cmd_lo[j], self.cmd_hi[j]));
                let bij = self.b[i * outs + j];
                centre += bij * mid;
                radius += bij.abs() * rad;
                size += (bij * mid).abs();
            }
            let allowance = dot_allowance(outs + 2) * (size + radius);
            let (row_lo, row_hi) = (widen_down(centre - radius, allowance), widen_up(centre + radius, allowance));
            let boxed = base + (row_hi - row_lo);
            let (mut f_lo, mut f_hi) = (r.lines.lower()[i].max(row_lo), r.lines.upper()[i].min(row_hi));
            if f_lo.is_nan() || f_hi.is_nan() || f_lo > f_hi {
                // (disjoint only if an assumption failed: either bound is sound)
                (f_lo, f_hi) = (r.lines.lower()[i], r.lines.upper()[i]);
            }
            let constant = base + (f_hi - f_lo);
            // the lines: Λ_i = midpoint of the slopes, b_i = of the offsets, r_i their rest
            let (ls, us) = (r.lines.lower_slopes(i), r.lines.upper_slopes(i));
            let (lo_off, up_off) = (r.lines.lower_offset(i), r.lines.upper_offset(i));
            let slopes = &mut r.slopes[i * k..(i + 1) * k];
            for s in 0..k {
                slopes[s] = 0.5 * ls[s] + 0.5 * us[s];
            }
            let offset = 0.5 * lo_off + 0.5 * up_off;
            let r_hi = max_of_difference(us, slopes, up_off, offset, lo, hi);
            let r_lo = -max_of_difference(slopes, ls, offset, lo_off, lo, hi);
            for j in 0..n {
                r.row[j] = m_row[j] + slopes[j];
            }
            let (q_lo, q_hi) = self.zonotope.project(&r.row);
            let mut line = (q_hi - q_lo) + (r_hi - r_lo);
            for s in n..k {
                line += slopes[s].abs() * 2.0 * r.rad[s];
            }
            if line.is_finite() && line < constant {
                line_rows += 1;
                r.offsets[i] = offset;
                (r.r_lo[i], r.r_hi[i]) = (r_lo, r_hi);
            } else {
                // the box of (B f)_i: slopes 0, its midpoint and radius
                slopes.iter_mut().for_each(|v| *v = 0.0);
                let (m, rad) = midpoint_radius((f_lo, f_hi));
                r.offsets[i] = m;
                (r.r_lo[i], r.r_hi[i]) = (-rad, rad);
            }
            narrower |= line.min(constant) < boxed;
        }
        if !narrower {
            return false;
        }
        // M + Λ_x with the error of M and the sum's rounding
        for i in 0..n {
            for j in 0..n {
                let (a, l) = (map[i * n + j], r.slopes[i * k + j]);
                let sum = a + l;
                r.step_map[i * n + j] = sum;
                let rounding = if l == 0.0 { 0.0 } else { sum.abs() * f64::EPSILON };
                r.step_error[i * n + j] = widen_up(map_error[i * n + j] + rounding, 0.0);
            }
        }
        if !crate::check::all_finite(&r.step_map) || !crate::check::all_finite(&r.step_error) {
            return false;
        }
        r.linear.assign(&r.step_map, &r.step_error);
        r.steps += 1;
        r.line_rows += line_rows;
        true
    }

    /// The relaxation's terms beside the map M + Λ_x: the centre Σ_s Λ_is mid(z_s) + b_i over
    /// the noise and input entries, a generator Λ_s rad(z_s) per such entry, and the box
    /// [r_lo, r_hi]; every product with its rounding bound.
    fn add_relaxed_terms(&mut self) {
        let n = self.n;
        let r = &self.relaxed;
        let k = r.mid.len();
        let gamma = dot_allowance(k - n + 1);
        for i in 0..n {
            let slopes = &r.slopes[i * k..(i + 1) * k];
            let (mut sum, mut size) = (r.offsets[i], r.offsets[i].abs());
            for s in n..k {
                let t = slopes[s] * r.mid[s];
                sum += t;
                size += t.abs();
            }
            self.shift[i] = sum;
            self.shift_error[i] = widen_up(gamma * size, 0.0);
        }
        self.zonotope.shift(&self.shift, &self.shift_error);
        for s in n..k {
            if r.rad[s] == 0.0 {
                continue;
            }
            for i in 0..n {
                let g = r.slopes[i * k + s] * r.rad[s];
                self.column[i] = g;
                self.column_error[i] = widen_up(g.abs() * f64::EPSILON, 0.0);
            }
            self.zonotope.add_generator(&self.column, &self.column_error);
        }
        self.zonotope.add_box(&r.r_lo, &r.r_hi);
    }

    /// Whether a step whose network reads [x; v; u] (a network reading the state, or a step
    /// without a measurement) enters through the linear relaxation (the default) or the bound
    /// method's box of f alone.
    pub fn set_relaxation(&mut self, enabled: bool) {
        self.relaxed.enabled = enabled;
    }

    /// The number of steps whose network term came from the linear relaxation, its lines or
    /// its box of B f per row (since construction).
    pub fn relaxed_steps(&self) -> u64 {
        self.relaxed.steps
    }

    /// The number of rows, over those steps, that took the relaxation's lines (B f along the
    /// state) rather than the box of (B f)_i.
    pub fn relaxed_line_rows(&self) -> u64 {
        self.relaxed.line_rows
    }

    /// expected_y ← hᵀZ + \[v\] per output row (the exact range of C_i over the zonotope).
    fn predict_outputs(&mut self) {
        let n = self.n;
        if !self.axes.is_empty() {
            // (the bounds of the loop below, up to rounding, without scanning the rows of C)
            let (e_lo, e_hi) = self.expected_y.parts_mut();
            self.zonotope.project_axes(&self.axes, e_lo, e_hi);
            self.add_output_noise();
            return;
        }
        for i in 0..self.p {
            let (lo, hi) = self.zonotope.project(&self.c[i * n..(i + 1) * n]);
            let (v_lo, v_hi) = self.v.view().get(i);
            let (e_lo, e_hi) = self.expected_y.parts_mut();
            e_lo[i] = crate::interval::sum_down(lo, v_lo);
            e_hi[i] = crate::interval::sum_up(hi, v_hi);
        }
    }

    /// expected_y ← expected_y + \[v\], outward (after the axes' projections).
    fn add_output_noise(&mut self) {
        let (e_lo, e_hi) = self.expected_y.parts_mut();
        for (e, v) in e_lo.iter_mut().zip(self.v.lower()) {
            *e = crate::interval::sum_down(*e, *v);
        }
        for (e, v) in e_hi.iter_mut().zip(self.v.upper()) {
            *e = crate::interval::sum_up(*e, *v);
        }
    }

    fn result(&self) -> Step<'_> {
        Step {
            x: self.x.view(),
            x_pred: self.x_pred.view(),
            y_pred: self.expected_y.view(),
            y: self.last_expected_y.view(),
            faults: &self.faults,
        }
    }

    /// The last step's result intersected with `other` (another sound estimate of the same
    /// step, for example the interval observer's): both contain the truth, so does their
    /// intersection; faults are those of either. Where the two are disjoint (possible only
    /// when an assumption fails) this estimator's interval is kept.
    ///
    /// Errors: `Error::Invalid` at "step" when `other` has other dimensions than this
    /// estimator (n states, p outputs).
    pub fn intersect_with(&mut self, other: &Step<'_>) -> Result<Step<'_>> {
        if other.states() != self.n || other.outputs() != self.p {
            return Err(Error::invalid(
                "step",
                format!(
                    "has {} states and {} outputs, the estimator {} and {}",
                    other.states(),
                    other.outputs(),
                    self.n,
                    self.p
                ),
            ));
        }
        // (branch-free over the entries)
        fn both(a: Intervals<'_>, b: Intervals<'_>, out: &mut IntervalVec) {
            let (lo, hi) = out.parts_mut();
            let ends = a.lower().iter().zip(a.upper()).zip(b.lower().iter().zip(b.upper()));
            for ((lo, hi), ((&al, &au), (&bl, &bu))) in lo.iter_mut().zip(hi.iter_mut()).zip(ends) {
                let (l, u) = (al.max(bl), au.min(bu));
                (*lo, *hi) = if l <= u { (l, u) } else { (al, au) };
            }
        }
        both(self.x.view(), other.x, &mut self.both_x);
        both(self.x_pred.view(), other.x_pred, &mut self.both_x_pred);
        both(self.expected_y.view(), other.y_pred, &mut self.both_y_pred);
        both(self.last_expected_y.view(), other.y, &mut self.both_y);
        for i in 0..self.p {
            self.both_faults[i] = self.faults[i] | other.faults[i];
        }
        Ok(Step {
            x: self.both_x.view(),
            x_pred: self.both_x_pred.view(),
            y_pred: self.both_y_pred.view(),
            y: self.both_y.view(),
            faults: &self.both_faults,
        })
    }
}

impl SetMember {
    /// [`SetMember::new`] for an estimator that never uses the measurements of `ignored`
    /// (output channels, 0-based): their strips are never intersected, so the set is sound
    /// whenever the other channels are healthy, whatever `ignored` measure. Their predicted
    /// intervals (`y_pred`, `y`) and fault flags are still computed. A network that reads the
    /// measured y reads all of it, as the plant's did. With a gain, L must have zero columns
    /// on `ignored`. With channels ignored, a state that no used channel measures gets a
    /// memory λ in the strips of the channels it drives (see `memory_gains`): where the
    /// narrowest choice for its row would leave it untouched, the strip still correlates it
    /// with the measurement, so that it is learnt over many samples rather than dead-reckoned
    /// (on the ACC without v_e: 2.8× the exact hull at K = 400 instead of 6.5×).
    ///
    /// Errors: those of [`SetMember::new`], a channel that does not exist, a gain that uses an
    /// ignored channel.
    pub fn ignoring(
        model: &Model,
        gain: Option<&DMatrix<f64>>,
        options: SetMemberOptions,
        ignored: &[usize],
    ) -> Result<SetMember> {
        let p = model.p();
        if let Some(&c) = ignored.iter().find(|&&c| c >= p) {
            return Err(Error::invalid(
                "ignored",
                format!("channel {c} does not exist (there are {p} outputs, numbered from 0)"),
            ));
        }
        if let Some(l) = gain {
            if let Some(&c) = ignored.iter().find(|&&c| c < l.ncols() && l.column(c).iter().any(|v| *v != 0.0)) {
                return Err(Error::invalid("gain", format!("uses channel {c}, which the estimator ignores")));
            }
        }
        let mut estimator = SetMember::new(model, gain, options)?;
        for &c in ignored {
            estimator.trusted[c] = false;
        }
        if !ignored.is_empty() {
            estimator.memory = estimator.memory_gains(model);
        }
        Ok(estimator)
    }

    /// The memory λ of each trusted channel's strip (docs/method.md §9.2), p × n row-major:
    /// for a state i that no trusted channel measures (C_ji = 0 for every trusted j) and that
    /// enters channel j's next output through g = (C A)_ji ≠ 0,
    /// λ_ji = 2 max(0, √(q_i|g| / σ_j) − δ_i) / |g| (times the sign of g), σ_j the radius of
    /// v_j, δ_i = max(0, 1 − |A_ii|), and q_i the drift of state i per step that the trusted
    /// strips do not show at once: the radius of the stated \[w\] on state i plus, per
    /// disturbance d_s, |E_is| times what is left of d_s after the best trusted channel t
    /// that sees it, min(rad d_s, σ_t / |(C E)_ts|). With a constant λ the strip adds λσ_j to
    /// the state per step, and a drift of q_i per step decays by λ|g| (the strips) plus δ_i
    /// (the model's own damping): the steady radius λσ_j + q_i / (λ|g| + δ_i) is least at
    /// half this λ; twice it halves the time constant of the convergence from the initial box
    /// at ≤ 25 % more steady radius (for δ_i = 0). On the ACC without v_l, d drives a_l and
    /// v_l alike and the a_l strips show d to within σ/|E_a_l|: v_l drifts by 2.6e-5 per step,
    /// not by the 1e-6 of \[w\] (λ 1.45 instead of 0.28; 1.55–1.8× the exact hull instead of
    /// 3.6–4.6× on the demo's stream). A state the model keeps narrow by itself
    /// (δ_i ≥ √(w_i|g| / σ_j), w_i the radius of \[w\] on it) gets none. Empty when no entry
    /// is non-zero.
    fn memory_gains(&self, model: &Model) -> Vec<f64> {
        let (n, p) = (self.n, self.p);
        let measured: Vec<bool> = (0..n).map(|i| (0..p).any(|j| self.trusted[j] && self.c[j * n + i] != 0.0)).collect();
        let a = row_major(&model.a);
        let q = model.e.ncols();
        // per disturbance: what is left of it after the trusted channel that shows it best
        let left: Vec<f64> = (0..q)
            .map(|s| {
                let mut left = 0.5 * (model.bounds.d.upper[s] - model.bounds.d.lower[s]);
                for t in (0..p).filter(|&t| self.trusted[t]) {
                    let seen: f64 = (0..n).map(|r| self.c[t * n + r] * model.e[(r, s)]).sum();
                    if seen != 0.0 {
                        left = left.min(self.v_rad[t] / seen.abs());
                    }
                }
                left
            })
            .collect();
        let mut memory = vec![0.0; p * n];
        for j in (0..p).filter(|&j| self.trusted[j]) {
            for i in (0..n).filter(|&i| !measured[i]) {
                let g: f64 = (0..n).map(|l| self.c[j * n + l] * a[l * n + i]).sum();
                let w = 0.5 * (model.bounds.w.upper[i] - model.bounds.w.lower[i]);
                let sigma = self.v_rad[j];
                let damping = (1.0 - a[i * n + i].abs()).max(0.0);
                if g == 0.0 || !(w > 0.0 && sigma > 0.0) || damping >= (w * g.abs() / sigma).sqrt() {
                    continue;
                }
                let drift = w + (0..q).map(|s| model.e[(i, s)].abs() * left[s]).sum::<f64>();
                let l = 2.0 * ((drift * g.abs() / sigma).sqrt() - damping) / g.abs();
                if l.is_finite() && l > 0.0 {
                    memory[j * n + i] = l.copysign(g);
                }
            }
        }
        if memory.iter().all(|l| *l == 0.0) {
            memory.clear();
        }
        memory
    }

    /// Whether some strip has a memory λ ([`SetMember::ignoring`]).
    pub fn uses_memory(&self) -> bool {
        !self.memory.is_empty()
    }

    /// True when the last step's measurement contradicted the set: the strips of the channels
    /// used, each consistent with the predicted output on its own, have no common point with
    /// it (beyond rounding). Under the estimator's assumptions that cannot happen, so it proves
    /// that a channel used was faulty (or another bound failed). Channels outside their
    /// predicted interval are reported in `faults` instead. False after a step without a
    /// measurement.
    pub fn inconsistent(&self) -> bool {
        self.inconsistent
    }

    /// The current set becomes its interval hull joined with the box \[lower, upper\] (n entries
    /// each): for a state that may be any of several sound sets. Never smaller, so still
    /// sound; a bound that is not finite leaves the set as it is.
    pub fn hull_state(&mut self, lower: &[f64], upper: &[f64]) -> Result<()> {
        check_box("state", lower, upper, self.n)?;
        // (the time update's scratch columns hold the hull: no allocation)
        let (mut lo, mut hi) = (core::mem::take(&mut self.column), core::mem::take(&mut self.shift));
        for i in 0..self.n {
            lo[i] = self.x_pred.lower()[i].min(lower[i]);
            hi[i] = self.x_pred.upper()[i].max(upper[i]);
        }
        let result = self.set_state(&lo, &hi);
        (self.column, self.shift) = (lo, hi);
        result
    }
}
