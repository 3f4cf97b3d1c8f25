//! The interval observer (METHOD §3, eq. 6 and 15).
//!
//! Invariant (soundness): if x[0] ∈ [x̲0, x̄0] and for every t the true w[t], v[t], d[t] and
//! u[t] lie in their bounds, then after every call of [`Observer::step`] the returned
//! `x_lower ≤ x[t] ≤ x_upper`, `x_pred_lower ≤ x[t+1] ≤ x_pred_upper` and
//! `y_pred_lower ≤ y[t+1] ≤ y_pred_upper` hold for the exact values, in spite of floating
//! point: every operation goes through the outward-rounded kernel of [`crate::interval`].
//!
//! The update is x[t+1] ∈ Ao[x] + L y + [f] + ([w] − L[v]) (Ao = A − L C), evaluated in
//! interval arithmetic, which is exactly eq. 6 when Ao ≥ 0; the last box is constant and
//! computed once. A step allocates nothing.

pub mod bank;

use crate::bounds::{BoundMethod, LinearMap, NetworkBounds};
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::SoundAffine;
use crate::system::{row_major, Model, NetworkInput};

/// What one step of the observer reports; slices borrow the observer's buffers.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Sound interval of x[t].
    pub x_lower: &'a [f64],
    pub x_upper: &'a [f64],
    /// Sound interval of x[t+1] (eq. 15a–b).
    pub x_pred_lower: &'a [f64],
    pub x_pred_upper: &'a [f64],
    /// Sound interval of y[t+1] (eq. 15c–d).
    pub y_pred_lower: &'a [f64],
    pub y_pred_upper: &'a [f64],
    /// The interval y[t] was predicted to lie in; a measurement outside it is a certain fault.
    pub y_lower: &'a [f64],
    pub y_upper: &'a [f64],
    /// faults[i]: measured y_i[t] lies outside [y_lower_i, y_upper_i] (eq. 19).
    pub faults: &'a [bool],
}

/// Options of the observer beyond the model and gain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObserverOptions {
    /// Intersect the state interval with {x : y − v̄ ≤ C x ≤ y − v̲} for every output row of C
    /// with a single non-zero entry (METHOD §7); still sound, never wider. Off by default.
    pub refine_with_measurement: bool,
    /// The network bound method.
    pub bound_method: BoundMethod,
}

/// A row of C that measures one state: y_row = coef · x_state + v_row.
#[derive(Debug, Clone, Copy)]
struct DirectRow {
    row: usize,
    state: usize,
    coef: f64,
}

/// The run-time interval observer. Owns every buffer it uses.
#[derive(Debug, Clone)]
pub struct Observer {
    n: usize,
    p: usize,
    m: usize,
    source: NetworkInput,
    /// [Ao | L | W] over [x; y; h], offset the drive: h is the input of the network chain's
    /// final linear stage W (merged here, which saves a pass).
    step_map: SoundAffine,
    /// [Ao | L] over [x; y], offset [f] + drive: for a known applied output.
    applied_step_map: SoundAffine,
    /// A over x, offset [f] + [w]: the prediction without a measurement.
    open_map: SoundAffine,
    /// C over x, offset [v].
    output_map: SoundAffine,
    net: NetworkBounds,
    net_state: NetworkBounds,
    /// B over the network's (clipped) output: for a known applied command.
    applied_map: SoundAffine,
    direct_rows: Vec<DirectRow>,
    refine: bool,
    v_lower: Vec<f64>,
    v_upper: Vec<f64>,
    /// [w] + E[d], the disturbance box.
    w_lower: Vec<f64>,
    w_upper: Vec<f64>,
    /// [w] − L[v]: the constant part of the update.
    drive_lower: Vec<f64>,
    drive_upper: Vec<f64>,
    x0_lower: Vec<f64>,
    x0_upper: Vec<f64>,
    // state
    x_lo: Vec<f64>,
    x_hi: Vec<f64>,
    y_lo: Vec<f64>,
    y_hi: Vec<f64>,
    // buffers
    pred_lo: Vec<f64>,
    pred_hi: Vec<f64>,
    ypred_lo: Vec<f64>,
    ypred_hi: Vec<f64>,
    xyh_lo: Vec<f64>,
    xyh_hi: Vec<f64>,
    f_lo: Vec<f64>,
    f_hi: Vec<f64>,
    off_lo: Vec<f64>,
    off_hi: Vec<f64>,
    ahead_lo: Vec<f64>,
    ahead_hi: Vec<f64>,
    ahead_next_lo: Vec<f64>,
    ahead_next_hi: Vec<f64>,
    net_lo: Vec<f64>,
    net_hi: Vec<f64>,
    faults: Vec<bool>,
    steps: u64,
}

/// The identity as a linear map (n × n), for a network chain without a final linear stage.
fn identity_map(n: usize) -> LinearMap {
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        w[i * n + i] = 1.0;
    }
    LinearMap { rows: n, cols: n, w, w_err: Vec::new(), b: vec![0.0; n], b_err: Vec::new() }
}

/// Sound sum of two boxes into `out` (outward rounding by four units of roundoff).
fn add_boxes(a: (&[f64], &[f64]), b: (&[f64], &[f64]), out_lo: &mut [f64], out_hi: &mut [f64]) {
    for i in 0..out_lo.len() {
        let lo = a.0[i] + b.0[i];
        let hi = a.1[i] + b.1[i];
        out_lo[i] = lo - (a.0[i].abs() + b.0[i].abs()) * (2.0 * f64::EPSILON) - 1e-300;
        out_hi[i] = hi + (a.1[i].abs() + b.1[i].abs()) * (2.0 * f64::EPSILON) + 1e-300;
    }
}

impl Observer {
    /// Builds the observer for `model` with a verified `gain`.
    pub fn new(model: &Model, gain: &Gain, options: ObserverOptions) -> Result<Observer> {
        let (n, p, m) = (model.n(), model.p(), model.m());
        if gain.l.nrows() != n || gain.l.ncols() != p {
            return Err(Error::invalid("gain", format!("must be {n}×{p}, got {}×{}", gain.l.nrows(), gain.l.ncols())));
        }
        let w = model.disturbance_box();
        let zeros = vec![0.0; n];
        let source = model.coupling.source;
        let mut net = NetworkBounds::new(&model.plant_network(source)?, options.bound_method);
        let last = net.take_final_linear().unwrap_or_else(|| identity_map(n));
        // [Ao | L | W] over [x; y; h], and [Ao | L] over [x; y]
        let cols = n + p + last.cols;
        let mut wts = vec![0.0; n * cols];
        let mut err = vec![0.0; n * cols];
        for i in 0..n {
            for j in 0..n {
                wts[i * cols + j] = gain.ao[(i, j)];
                err[i * cols + j] = gain.ao_error[(i, j)];
            }
            for k in 0..p {
                wts[i * cols + n + k] = gain.l[(i, k)];
            }
            for k in 0..last.cols {
                wts[i * cols + n + p + k] = last.w[i * last.cols + k];
                err[i * cols + n + p + k] = last.w_err.get(i * last.cols + k).copied().unwrap_or(0.0);
            }
        }
        let step_map = SoundAffine::with_error(n, cols, &wts, &last.b, &err, &last.b_err);
        let keep: Vec<usize> = (0..n * cols).filter(|k| k % cols < n + p).collect();
        let applied_step_map = SoundAffine::with_error(
            n,
            n + p,
            &keep.iter().map(|&k| wts[k]).collect::<Vec<_>>(),
            &zeros,
            &keep.iter().map(|&k| err[k]).collect::<Vec<_>>(),
            &[],
        );
        // drive = [w] − L[v], once
        let neg_l: Vec<f64> = row_major(&gain.l).iter().map(|v| -v).collect();
        let mut drive_map = SoundAffine::new(n, p, &neg_l, &zeros);
        let (mut drive_lower, mut drive_upper) = (vec![0.0; n], vec![0.0; n]);
        drive_map.apply_with_offset(
            &model.bounds.v.lower,
            &model.bounds.v.upper,
            Some((&w.lower, &w.upper)),
            &mut drive_lower,
            &mut drive_upper,
        );
        let open_map = SoundAffine::new(n, n, &row_major(&model.a), &zeros);
        let output_map = SoundAffine::new(p, n, &row_major(&model.c), &vec![0.0; p]);
        let net_state = NetworkBounds::new(&model.plant_network(NetworkInput::StateInterval)?, options.bound_method);
        let outs = model.coupling.network.outputs();
        let applied_map = SoundAffine::new(n, outs, &row_major(&model.coupling.output_matrix), &zeros);
        let direct_rows = (0..p)
            .filter_map(|i| {
                let nz: Vec<usize> = (0..n).filter(|&j| model.c[(i, j)] != 0.0).collect();
                (nz.len() == 1).then(|| DirectRow { row: i, state: nz[0], coef: model.c[(i, nz[0])] })
            })
            .collect();
        let net_inputs = net.inputs().max(net_state.inputs());
        let mut obs = Observer {
            n,
            p,
            m,
            source,
            step_map,
            applied_step_map,
            open_map,
            output_map,
            net,
            net_state,
            applied_map,
            direct_rows,
            refine: options.refine_with_measurement,
            v_lower: model.bounds.v.lower.clone(),
            v_upper: model.bounds.v.upper.clone(),
            w_lower: w.lower.clone(),
            w_upper: w.upper.clone(),
            drive_lower,
            drive_upper,
            x0_lower: model.bounds.x0.lower.clone(),
            x0_upper: model.bounds.x0.upper.clone(),
            x_lo: vec![0.0; n],
            x_hi: vec![0.0; n],
            y_lo: vec![0.0; p],
            y_hi: vec![0.0; p],
            pred_lo: vec![0.0; n],
            pred_hi: vec![0.0; n],
            ypred_lo: vec![0.0; p],
            ypred_hi: vec![0.0; p],
            xyh_lo: vec![0.0; cols],
            xyh_hi: vec![0.0; cols],
            f_lo: vec![0.0; n],
            f_hi: vec![0.0; n],
            off_lo: vec![0.0; n],
            off_hi: vec![0.0; n],
            ahead_lo: vec![0.0; n],
            ahead_hi: vec![0.0; n],
            ahead_next_lo: vec![0.0; n],
            ahead_next_hi: vec![0.0; n],
            net_lo: vec![0.0; net_inputs],
            net_hi: vec![0.0; net_inputs],
            faults: vec![false; p],
            steps: 0,
        };
        obs.reset();
        Ok(obs)
    }

    /// Back to t = 0: the state interval is [x̲0, x̄0].
    pub fn reset(&mut self) {
        self.x_lo.copy_from_slice(&self.x0_lower);
        self.x_hi.copy_from_slice(&self.x0_upper);
        self.output_map.apply_with_offset(
            &self.x_lo,
            &self.x_hi,
            Some((&self.v_lower, &self.v_upper)),
            &mut self.y_lo,
            &mut self.y_hi,
        );
        self.steps = 0;
    }

    /// Number of steps taken since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The current state interval [x̲[t], x̄[t]] (before the next measurement).
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.x_lo, &self.x_hi)
    }

    /// The interval the next measurement y[t] is predicted to lie in.
    pub fn predicted_output(&self) -> (&[f64], &[f64]) {
        (&self.y_lo, &self.y_hi)
    }

    /// Replaces the current state interval (for example after a reset to a known box).
    pub fn set_state(&mut self, lower: &[f64], upper: &[f64]) -> Result<()> {
        crate::error::check_box("state", lower, upper, self.n)?;
        self.x_lo.copy_from_slice(lower);
        self.x_hi.copy_from_slice(upper);
        self.output_map.apply_with_offset(
            &self.x_lo,
            &self.x_hi,
            Some((&self.v_lower, &self.v_upper)),
            &mut self.y_lo,
            &mut self.y_hi,
        );
        Ok(())
    }

    fn check_input(&self, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64]) -> Result<()> {
        if let Some(y) = y {
            if y.len() != self.p {
                return Err(Error::invalid("y", format!("has {} entries, expected {}", y.len(), self.p)));
            }
            crate::error::check_finite("y", y)?;
        }
        crate::error::check_box("u", u_lower, u_upper, self.m)
    }

    /// One step with measurement y[t] and input bounds u[t] ∈ [u_lower, u_upper].
    ///
    /// Errors (wrong length, NaN/Inf, inverted input bounds) leave the observer unchanged.
    pub fn step(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Result<Step<'_>> {
        self.check_input(Some(y), u_lower, u_upper)?;
        Ok(self.step_checked(y, u_lower, u_upper, None))
    }

    /// [`Observer::step`] for a caller that has checked y (p finite entries) and u (m entries,
    /// lower ≤ upper, within the model's bounds) itself, as the streaming monitor does.
    pub(crate) fn step_validated(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Step<'_> {
        debug_assert!(self.check_input(Some(y), u_lower, u_upper).is_ok());
        self.step_checked(y, u_lower, u_upper, None)
    }

    /// One step where the network's (clipped) output that reached the plant is known, for
    /// example the command sent to the actuator, or an override such as emergency braking.
    /// The state then sees exactly B · `applied`; sound when that is what the plant received.
    pub fn step_with_applied_output(
        &mut self,
        y: &[f64],
        u_lower: &[f64],
        u_upper: &[f64],
        applied: &[f64],
    ) -> Result<Step<'_>> {
        self.check_input(Some(y), u_lower, u_upper)?;
        if applied.len() != self.applied_map.cols() {
            return Err(Error::invalid(
                "applied",
                format!("has {} entries, expected {}", applied.len(), self.applied_map.cols()),
            ));
        }
        crate::error::check_finite("applied", applied)?;
        Ok(self.step_checked(y, u_lower, u_upper, Some(applied)))
    }

    /// Fills net_lo/net_hi with the network's input box [x; v; u] from the state interval.
    fn state_network_input(&mut self, u_lower: &[f64], u_upper: &[f64]) {
        let (n, p, m) = (self.n, self.p, self.m);
        self.net_lo[..n].copy_from_slice(&self.x_lo);
        self.net_hi[..n].copy_from_slice(&self.x_hi);
        self.net_lo[n..n + p].copy_from_slice(&self.v_lower);
        self.net_hi[n..n + p].copy_from_slice(&self.v_upper);
        self.net_lo[n + p..n + p + m].copy_from_slice(u_lower);
        self.net_hi[n + p..n + p + m].copy_from_slice(u_upper);
    }

    fn step_checked(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64], applied: Option<&[f64]>) -> Step<'_> {
        let (n, p, m) = (self.n, self.p, self.m);
        for i in 0..p {
            self.faults[i] = y[i] < self.y_lo[i] || y[i] > self.y_hi[i];
        }
        if self.refine {
            for d in &self.direct_rows {
                if self.faults[d.row] {
                    continue;
                }
                // coef · x = y − v with v ∈ [v̲, v̄]
                let lo = (y[d.row] - self.v_upper[d.row]).next_down();
                let hi = (y[d.row] - self.v_lower[d.row]).next_up();
                let (a, b) = if d.coef > 0.0 { (lo / d.coef, hi / d.coef) } else { (hi / d.coef, lo / d.coef) };
                let (a, b) = (a.next_down(), b.next_up());
                let (new_lo, new_hi) = (self.x_lo[d.state].max(a), self.x_hi[d.state].min(b));
                if new_lo > new_hi {
                    // the measurement contradicts the interval: a certain fault on this channel
                    self.faults[d.row] = true;
                } else {
                    self.x_lo[d.state] = new_lo;
                    self.x_hi[d.state] = new_hi;
                }
            }
        }
        self.xyh_lo[..n].copy_from_slice(&self.x_lo);
        self.xyh_hi[..n].copy_from_slice(&self.x_hi);
        self.xyh_lo[n..n + p].copy_from_slice(y);
        self.xyh_hi[n..n + p].copy_from_slice(y);
        match applied {
            Some(a) => {
                // [f] = B · applied, then [Ao | L] [x; y] + [f] + drive
                self.applied_map.apply(a, a, &mut self.f_lo, &mut self.f_hi);
                add_boxes(
                    (&self.f_lo, &self.f_hi),
                    (&self.drive_lower, &self.drive_upper),
                    &mut self.off_lo,
                    &mut self.off_hi,
                );
                self.applied_step_map.apply_with_offset(
                    &self.xyh_lo[..n + p],
                    &self.xyh_hi[..n + p],
                    Some((&self.off_lo, &self.off_hi)),
                    &mut self.pred_lo,
                    &mut self.pred_hi,
                );
            }
            None => {
                match self.source {
                    NetworkInput::Measurement => {
                        self.net_lo[..p].copy_from_slice(y);
                        self.net_hi[..p].copy_from_slice(y);
                        self.net_lo[p..p + m].copy_from_slice(u_lower);
                        self.net_hi[p..p + m].copy_from_slice(u_upper);
                    }
                    NetworkInput::StateInterval => self.state_network_input(u_lower, u_upper),
                }
                // the network up to its final linear stage writes h into [x; y; h]
                let k = self.net.inputs();
                let (h_lo, h_hi) = (&mut self.xyh_lo[n + p..], &mut self.xyh_hi[n + p..]);
                self.net.bound(&self.net_lo[..k], &self.net_hi[..k], h_lo, h_hi);
                self.step_map.apply_with_offset(
                    &self.xyh_lo,
                    &self.xyh_hi,
                    Some((&self.drive_lower, &self.drive_upper)),
                    &mut self.pred_lo,
                    &mut self.pred_hi,
                );
            }
        }
        self.finish_step()
    }

    /// Multi-step prediction (METHOD §7): calls `visit(k, lower, upper)` with a sound interval
    /// of x[t+k] for k = 1 ..= `steps`, where x[t+1] is the last step's prediction and each
    /// further step assumes only that the network's (clipped) output lies in
    /// [`out_lower`, `out_upper`] (for a controller: its actuator range, whatever it commands),
    /// with no measurement: x ← A[x] + B[a] + [w]. The observer's own state is not changed;
    /// nothing is allocated.
    pub fn predict_ahead(
        &mut self,
        steps: usize,
        out_lower: &[f64],
        out_upper: &[f64],
        mut visit: impl FnMut(usize, &[f64], &[f64]),
    ) -> Result<()> {
        crate::error::check_box("network output", out_lower, out_upper, self.applied_map.cols())?;
        self.applied_map.apply(out_lower, out_upper, &mut self.f_lo, &mut self.f_hi);
        add_boxes((&self.f_lo, &self.f_hi), (&self.w_lower, &self.w_upper), &mut self.off_lo, &mut self.off_hi);
        self.ahead_lo.copy_from_slice(&self.x_lo);
        self.ahead_hi.copy_from_slice(&self.x_hi);
        for k in 1..=steps {
            if k > 1 {
                self.open_map.apply_with_offset(
                    &self.ahead_lo,
                    &self.ahead_hi,
                    Some((&self.off_lo, &self.off_hi)),
                    &mut self.ahead_next_lo,
                    &mut self.ahead_next_hi,
                );
                std::mem::swap(&mut self.ahead_lo, &mut self.ahead_next_lo);
                std::mem::swap(&mut self.ahead_hi, &mut self.ahead_next_hi);
            }
            visit(k, &self.ahead_lo, &self.ahead_hi);
        }
        Ok(())
    }

    /// One step without a measurement (a missing or rejected sample): the prediction uses
    /// x[t+1] ∈ A[x] + [f] + [w] with the network bounded from the state interval. Sound,
    /// wider than a step with a measurement; no fault can be flagged.
    pub fn step_without_measurement(&mut self, u_lower: &[f64], u_upper: &[f64]) -> Result<Step<'_>> {
        self.check_input(None, u_lower, u_upper)?;
        self.faults.iter_mut().for_each(|f| *f = false);
        self.state_network_input(u_lower, u_upper);
        let k = self.net_state.inputs();
        self.net_state.bound(&self.net_lo[..k], &self.net_hi[..k], &mut self.f_lo, &mut self.f_hi);
        add_boxes((&self.f_lo, &self.f_hi), (&self.w_lower, &self.w_upper), &mut self.off_lo, &mut self.off_hi);
        self.open_map.apply_with_offset(
            &self.x_lo,
            &self.x_hi,
            Some((&self.off_lo, &self.off_hi)),
            &mut self.pred_lo,
            &mut self.pred_hi,
        );
        Ok(self.finish_step())
    }

    /// Predicted output, then the swap: the current interval becomes the prediction.
    fn finish_step(&mut self) -> Step<'_> {
        self.output_map.apply_with_offset(
            &self.pred_lo,
            &self.pred_hi,
            Some((&self.v_lower, &self.v_upper)),
            &mut self.ypred_lo,
            &mut self.ypred_hi,
        );
        std::mem::swap(&mut self.x_lo, &mut self.pred_lo);
        std::mem::swap(&mut self.x_hi, &mut self.pred_hi);
        std::mem::swap(&mut self.y_lo, &mut self.ypred_lo);
        std::mem::swap(&mut self.y_hi, &mut self.ypred_hi);
        self.steps += 1;
        Step {
            x_lower: &self.pred_lo,
            x_upper: &self.pred_hi,
            x_pred_lower: &self.x_lo,
            x_pred_upper: &self.x_hi,
            y_pred_lower: &self.y_lo,
            y_pred_upper: &self.y_hi,
            y_lower: &self.ypred_lo,
            y_upper: &self.ypred_hi,
            faults: &self.faults,
        }
    }
}
