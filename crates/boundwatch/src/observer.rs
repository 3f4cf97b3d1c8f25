//! The interval observer (docs/method.md §3, eq. 6 and 15).
//!
//! Invariant (soundness): if x\[0\] ∈ \[x̲0, x̄0\] and for every t the true w\[t\], v\[t\], d\[t\] and
//! u\[t\] lie in their bounds, then after every call of [`Observer::step`] the returned
//! `x_lower ≤ x[t] ≤ x_upper`, `x_pred_lower ≤ x[t+1] ≤ x_pred_upper` and
//! `y_pred_lower ≤ y[t+1] ≤ y_pred_upper` hold for the exact values, in spite of floating
//! point: every operation goes through the outward-rounded kernel of [`crate::interval`].
//!
//! The update is x\[t+1\] ∈ Ao\[x\] + L y + \[f\] + (\[w\] − L\[v\]) (Ao = A − L C), evaluated in
//! interval arithmetic, which is exactly eq. 6 when Ao ≥ 0; the last box is constant and
//! computed once. The model's error radius ΔA of A enters as a weight error of Ao (and of A
//! in the open-loop prediction) or, above rounding size, as the box ±ΔA·|x| added to each
//! step. A step allocates nothing.

pub mod bank;
pub mod kernel;
pub mod setmember;

use crate::bounds::{BoundMethod, LinearMap, NetworkBounds};
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::{midpoint_radius, widen_up, IntervalVec, Intervals, SoundAffine};
use crate::system::{row_major, Model, NetworkInput};
use alloc::{boxed::Box, format, vec, vec::Vec};

/// What one step of the observer reports; the intervals borrow the observer's buffers.
///
/// Invariant (under the model's assumptions): `x` ∋ x\[t\], `x_pred` ∋ x\[t+1\], `y_pred` ∋ y\[t+1\]
/// and `y` ∋ the fault-free y\[t\] for the exact values. Invariant (dimensions, whatever built
/// it): `x` and `x_pred` have the same length n, `y_pred`, `y` and `faults` the same length p
/// ([`Step::new`] checks it; the observer's steps have it by construction).
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    x: Intervals<'a>,
    x_pred: Intervals<'a>,
    y_pred: Intervals<'a>,
    y: Intervals<'a>,
    faults: &'a [bool],
}

impl<'a> Step<'a> {
    /// A step from its parts (for example one copied out and back, or one to test a monitor
    /// on). Errors: `x_pred` not as long as `x`, or `y_pred`, `y`, `faults` not all of one
    /// length (each named).
    pub fn new(
        x: Intervals<'a>,
        x_pred: Intervals<'a>,
        y_pred: Intervals<'a>,
        y: Intervals<'a>,
        faults: &'a [bool],
    ) -> Result<Step<'a>> {
        let (n, p) = (x.len(), y.len());
        if x_pred.len() != n {
            return Err(Error::invalid("step.x_pred", format!("has {} states, step.x {n}", x_pred.len())));
        }
        if y_pred.len() != p {
            return Err(Error::invalid("step.y_pred", format!("has {} outputs, step.y {p}", y_pred.len())));
        }
        if faults.len() != p {
            return Err(Error::invalid("step.faults", format!("has {} outputs, step.y {p}", faults.len())));
        }
        Ok(Step { x, x_pred, y_pred, y, faults })
    }

    /// A step whose dimensions the caller guarantees (checked in debug builds).
    #[inline]
    pub(crate) fn from_parts(
        x: Intervals<'a>,
        x_pred: Intervals<'a>,
        y_pred: Intervals<'a>,
        y: Intervals<'a>,
        faults: &'a [bool],
    ) -> Step<'a> {
        debug_assert!(x_pred.len() == x.len() && y_pred.len() == y.len() && faults.len() == y.len());
        Step { x, x_pred, y_pred, y, faults }
    }

    /// Sound interval of x\[t\] (after the measurement refined it, if enabled).
    #[inline]
    pub fn x(&self) -> Intervals<'a> {
        self.x
    }

    /// Sound interval of x\[t+1\] (eq. 15a–b).
    #[inline]
    pub fn x_pred(&self) -> Intervals<'a> {
        self.x_pred
    }

    /// Sound interval of y\[t+1\] (eq. 15c–d).
    #[inline]
    pub fn y_pred(&self) -> Intervals<'a> {
        self.y_pred
    }

    /// The interval y\[t\] was predicted to lie in; a measurement outside it is a certain fault.
    #[inline]
    pub fn y(&self) -> Intervals<'a> {
        self.y
    }

    /// faults\[i\]: measured y_i\[t\] lies outside `y` (eq. 19); never set without a measurement.
    #[inline]
    pub fn faults(&self) -> &'a [bool] {
        self.faults
    }

    /// The number of states n (entries of `x` and `x_pred`).
    #[inline]
    pub fn states(&self) -> usize {
        self.x.len()
    }

    /// The number of outputs p (entries of `y`, `y_pred` and `faults`).
    #[inline]
    pub fn outputs(&self) -> usize {
        self.y.len()
    }
}

/// Options of the observer beyond the model and gain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObserverOptions {
    /// Intersect the state interval with {x : y − v̄ ≤ C x ≤ y − v̲} for every output row of C
    /// with a single non-zero entry (docs/method.md §7); still sound, never wider. Off by default.
    pub refine_with_measurement: bool,
    /// The network bound method.
    pub bound_method: BoundMethod,
    /// The estimator the run-time monitor runs beside this observer (`[observer] kind`).
    pub estimator: Estimator,
}

/// Which estimator the run-time monitor ([`crate::runtime::Runtime`]) runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Estimator {
    /// The paper's interval observer alone.
    #[default]
    Interval,
    /// The set-membership estimator with memory ([`setmember::SetMember`], L = 0) beside the
    /// interval observer; records carry the intersection of the two.
    Zonotope {
        /// The generator budget (at least 2 n).
        generators: usize,
    },
}

/// How [`Observer::predict_ahead`] bounds the network's (clipped) output a at the predicted
/// steps x[t+2], x[t+3], …
#[derive(Debug, Clone, Copy)]
pub enum Ahead<'a> {
    /// a ∈ [lower, upper] whatever the network does: for a controller, its actuator range.
    Outputs {
        /// Lower bound of each output.
        lower: &'a [f64],
        /// Upper bound of each output.
        upper: &'a [f64],
    },
    /// The network itself, bounded (with the observer's bound method) over the predicted
    /// state box: its input from y = C x + v with x in the box, v in its bounds and u in
    /// [u_lower, u_upper]; the bound is hulled with `also` (outputs an override may apply
    /// instead, for example emergency braking). Sound when the plant receives the network's
    /// output or one in `also`.
    Network {
        /// Lower bound of the known input u over the horizon.
        u_lower: &'a [f64],
        /// Upper bound of u.
        u_upper: &'a [f64],
        /// A box of outputs applied instead of the network's at some steps (lower, upper).
        also: Option<(&'a [f64], &'a [f64])>,
    },
}

/// What drives a measured step's prediction.
#[derive(Clone, Copy)]
enum Drive<'a> {
    /// The network, bounded here.
    Network,
    /// The network stage h, bounded by another observer of the same model (a network reading y).
    SharedStage(Intervals<'a>),
    /// The network's (clipped) output that reached the plant.
    Applied(&'a [f64]),
}

/// The measured step's maps: [Ao | L | W] over [x; y; h] (h the network up to its final
/// linear stage W, b) with the constant drive [w] − L[v] as part of its bias, and [Ao | L] over
/// [x; y] for a step whose network output is known. Ao's error radius and W's weight and bias
/// errors are carried into the kernels; the drive box [d̲, d̄] becomes the bias b + m with the
/// error radius r + (rounding of b + m), where [d̲, d̄] ⊆ [m − r, m + r].
fn step_maps(
    gain: &Gain,
    ao_error: &nalgebra::DMatrix<f64>,
    last: &LinearMap,
    drive: Intervals<'_>,
) -> (SoundAffine, SoundAffine) {
    let (n, p) = (gain.l().nrows(), gain.l().ncols());
    let cols = n + p + last.cols;
    let mut wts = vec![0.0; n * cols];
    let mut err = vec![0.0; n * cols];
    for i in 0..n {
        for j in 0..n {
            wts[i * cols + j] = gain.ao()[(i, j)];
            err[i * cols + j] = ao_error[(i, j)];
        }
        for k in 0..p {
            wts[i * cols + n + k] = gain.l()[(i, k)];
        }
        for k in 0..last.cols {
            wts[i * cols + n + p + k] = last.w[i * last.cols + k];
            err[i * cols + n + p + k] = last.w_err.get(i * last.cols + k).copied().unwrap_or(0.0);
        }
    }
    let (mut bias, mut bias_err) = (last.b.clone(), vec![0.0; n]);
    for i in 0..n {
        let (m, r) = midpoint_radius(drive.get(i));
        bias[i] += m;
        let e = last.b_err.get(i).copied().unwrap_or(0.0) + r + bias[i].abs() * f64::EPSILON;
        bias_err[i] = widen_up(e * (1.0 + 4.0 * f64::EPSILON), 0.0);
    }
    let step_map = SoundAffine::with_error(n, cols, &wts, &bias, &err, &bias_err);
    let keep: Vec<usize> = (0..n * cols).filter(|k| k % cols < n + p).collect();
    let applied_step_map = SoundAffine::with_error(
        n,
        n + p,
        &keep.iter().map(|&k| wts[k]).collect::<Vec<_>>(),
        &vec![0.0; n],
        &keep.iter().map(|&k| err[k]).collect::<Vec<_>>(),
        &[],
    );
    (step_map, applied_step_map)
}

/// A matrix error radius ΔA above this (in any entry) is carried by its own pass, ΔA·|x| per
/// row ([`MatrixSpread`]), instead of the kernel's bound max_j ΔA_ij · Σ_j |input_j|, which is
/// made for rounding-sized radii: a plant discretised for a range of sampling intervals.
const SPREAD_THRESHOLD: f64 = 1e-12;

/// The effect of A's error radius on a step, ±ΔA·|x| for a state box x: a sound bound on
/// (A − Â) x for every A within the radius.
#[derive(Debug, Clone)]
struct MatrixSpread {
    /// ΔA as exact weights.
    map: SoundAffine,
    /// |x| (n), the point input of `map`.
    magnitude: Vec<f64>,
    /// ±ΔA·|x|.
    spread: IntervalVec,
    /// Scratch: an offset plus the spread.
    offset: IntervalVec,
}

impl MatrixSpread {
    /// ±ΔA·|x| into `spread`, rounded upward (an infinite |x| gives an infinite spread).
    fn update(&mut self, x: Intervals<'_>) {
        for ((m, &lo), &hi) in self.magnitude.iter_mut().zip(x.lower()).zip(x.upper()) {
            *m = lo.abs().max(hi.abs());
        }
        let point = Intervals::from_parts(&self.magnitude, &self.magnitude);
        apply(&mut self.map, point, None, &mut self.spread);
        let (lo, hi) = self.spread.parts_mut();
        for (l, h) in lo.iter_mut().zip(hi.iter()) {
            *l = -*h;
        }
    }

    /// `offset` plus the spread of the box `x`, into `self.offset`.
    fn add_to(&mut self, x: Intervals<'_>, offset: Intervals<'_>) {
        self.update(x);
        add_boxes(offset, self.spread.view(), &mut self.offset);
    }
}

/// The part of Ao's error bound that the kernel carries when ΔA has its own pass: the
/// rounding of A − L C, i.e. `ao_error` − ΔA, bounded above.
fn rounding_part(ao_error: &nalgebra::DMatrix<f64>, a_error: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    // ao_error ≥ rounding + ΔA (each rounded up): its difference, less its own rounding
    ao_error.zip_map(a_error, |e, a| widen_up((e - a).max(0.0) + 4.0 * f64::EPSILON * e, 0.0))
}

use kernel::{detect_faults, refine_with_measurement, DirectRow};

/// The run-time interval observer. Owns every buffer it uses.
#[derive(Debug, Clone)]
pub struct Observer {
    n: usize,
    p: usize,
    m: usize,
    source: NetworkInput,
    /// [Ao | L | W] over [x; y; h] plus the drive (in its bias): h is the input of the network chain's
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
    /// The noise box [v] is folded into the networks reading the state interval: they take
    /// [x; u] instead of [x; v; u].
    noise_fixed: bool,
    /// B over the network's (clipped) output: for a known applied command.
    applied_map: SoundAffine,
    direct_rows: Vec<DirectRow>,
    refine: bool,
    /// ΔA's own pass (when its radius is above [`SPREAD_THRESHOLD`]; otherwise the kernels
    /// carry it as a weight error).
    spread: Option<Box<MatrixSpread>>,
    /// [v], the measurement noise box.
    v: IntervalVec,
    /// [w] + E[d], the disturbance box.
    w: IntervalVec,
    /// [w] − L[v]: the constant part of the update.
    drive: IntervalVec,
    x0: IntervalVec,
    /// [x; y; h]: x is the interval of the state at the next measurement (x[0]'s box, then the
    /// last prediction); a measured step writes y behind it, and h when its prediction goes
    /// through the network, before reading them (the whole is the input of `step_map`).
    state: IntervalVec,
    /// The interval the next measurement y is predicted to lie in (C [state] + [v]).
    expected_y: IntervalVec,
    /// [x; y; h] of the last step (x[t]); the next prediction is written into its x, then it is
    /// swapped with `state`. Its y and h are those of the last step only where `stage_fresh`
    /// says so (otherwise left from an earlier one).
    last_state: IntervalVec,
    /// The interval the last step's y[t] was predicted in; swapped with `expected_y` likewise.
    last_expected_y: IntervalVec,
    // work buffers
    /// The network's effect B [a] on the state.
    effect: IntervalVec,
    /// The offset of a step: effect + drive or effect + [w].
    offset: IntervalVec,
    /// x[t+k] and x[t+k+1] of [`Observer::predict_ahead`].
    ahead: IntervalVec,
    ahead_next: IntervalVec,
    /// The network's input box.
    net_in: IntervalVec,
    /// The network's input [y; u] when it is a point.
    net_point: Vec<f64>,
    faults: Vec<bool>,
    /// The h part of `last_state` is the network stage of the last step's (y, u): that step
    /// was measured and its prediction went through the network (bounded here or given by
    /// another member of the bank).
    stage_fresh: bool,
}

#[cfg(feature = "std")]
/// The constants of an observer's measured step, borrowed ([`Observer::plan_parts`]).
pub(crate) struct ObserverParts<'a> {
    pub(crate) network_reads: kernel::NetworkRead,
    pub(crate) step_map: crate::interval::AffineRef<'a>,
    pub(crate) output_map: crate::interval::AffineRef<'a>,
    pub(crate) stages: Vec<(crate::interval::AffineRef<'a>, crate::network::Activation)>,
    pub(crate) x0: Intervals<'a>,
    pub(crate) v: Intervals<'a>,
    pub(crate) refine: bool,
    pub(crate) direct_rows: &'a [DirectRow],
}

/// `map` applied to the box `x` plus the box `offset` into `out`: the sound enclosure of
/// {W z + b + o : z ∈ x, o ∈ offset} (see [`SoundAffine::apply_with_offset`]).
#[inline]
fn apply(map: &mut SoundAffine, x: Intervals<'_>, offset: Option<Intervals<'_>>, out: &mut IntervalVec) {
    let (lo, hi) = out.parts_mut();
    map.apply_with_offset(x.lower(), x.upper(), offset.map(|o| (o.lower(), o.upper())), lo, hi);
}

/// The first `n` intervals of `v`.
#[inline]
fn head(v: &IntervalVec, n: usize) -> Intervals<'_> {
    Intervals::from_parts(&v.lower()[..n], &v.upper()[..n])
}

/// The identity as a linear map (n × n), for a network chain without a final linear stage.
fn identity_map(n: usize) -> LinearMap {
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        w[i * n + i] = 1.0;
    }
    LinearMap { rows: n, cols: n, w, w_err: Vec::new(), b: vec![0.0; n], b_err: Vec::new() }
}

/// The state network's input box [x; v; u] into `net_in`, or [x; u] when the noise box [v] is
/// folded into the network (`v` None, see [`NetworkBounds::fix_inputs`]).
fn state_network_input(net_in: &mut IntervalVec, x: Intervals<'_>, v: Option<Intervals<'_>>, u: Intervals<'_>) {
    net_in.copy_at(0, x);
    let mut at = x.len();
    if let Some(v) = v {
        net_in.copy_at(at, v);
        at += v.len();
    }
    net_in.copy_at(at, u);
}

/// Sound sum of two boxes into `out` (outward rounding by four units of roundoff).
fn add_boxes(a: Intervals<'_>, b: Intervals<'_>, out: &mut IntervalVec) {
    let (out_lo, out_hi) = out.parts_mut();
    kernel::add_boxes((a.lower(), a.upper()), (b.lower(), b.upper()), out_lo, out_hi);
}

impl Observer {
    /// Builds the observer for `model` with a `gain` verified for it.
    ///
    /// Errors: a gain verified for another model ([`Gain::check_model`]: its A, ΔA, C or
    /// network coupling differ, whatever the dimensions), invalid bounds.
    pub fn new(model: &Model, gain: &Gain, options: ObserverOptions) -> Result<Observer> {
        let (n, p, m) = (model.n(), model.p(), model.m());
        gain.check_model(model)?;
        if gain.l().nrows() != n || gain.l().ncols() != p {
            return Err(Error::invalid(
                "gain",
                format!("must be {n}×{p}, got {}×{}", gain.l().nrows(), gain.l().ncols()),
            ));
        }
        let zeros = vec![0.0; n];
        let source = model.coupling.source;
        // drive = [w] − L[v], once
        let neg_l: Vec<f64> = row_major(gain.l()).iter().map(|v| -v).collect();
        let v = IntervalVec::new("bounds.v", model.bounds.v.lower.clone(), model.bounds.v.upper.clone())?;
        let w = model.disturbance_box();
        let w = IntervalVec::new("bounds.w", w.lower, w.upper)?;
        let mut drive = IntervalVec::zeros(n);
        apply(&mut SoundAffine::new(n, p, &neg_l, &zeros), v.view(), Some(w.view()), &mut drive);
        // the network reading the state interval takes [x; v; u]: its constant [v] is folded in
        // (with interval propagation; CROWN keeps it as an input)
        let mut net_state =
            NetworkBounds::new(&model.plant_network(NetworkInput::StateInterval)?, options.bound_method);
        let noise_fixed = net_state.fix_inputs(n, v.lower(), v.upper());
        // the network of a measured step: that same one when it reads the state interval
        let mut net = match source {
            NetworkInput::StateInterval => net_state.clone(),
            NetworkInput::Measurement => NetworkBounds::new(&model.plant_network(source)?, options.bound_method),
        };
        let last = net.take_final_linear().unwrap_or_else(|| identity_map(n));
        let cols = n + p + last.cols;
        let separate = model.a_error.iter().any(|e| *e > SPREAD_THRESHOLD);
        let (ao_error, a_error) = if separate {
            (rounding_part(gain.ao_error(), &model.a_error), nalgebra::DMatrix::zeros(n, n))
        } else {
            (gain.ao_error().clone(), model.a_error.clone())
        };
        let spread = separate.then(|| {
            Box::new(MatrixSpread {
                map: SoundAffine::new(n, n, &row_major(&model.a_error), &zeros),
                magnitude: vec![0.0; n],
                spread: IntervalVec::zeros(n),
                offset: IntervalVec::zeros(n),
            })
        });
        let (step_map, applied_step_map) = step_maps(gain, &ao_error, &last, drive.view());
        let open_map = SoundAffine::with_error(n, n, &row_major(&model.a), &zeros, &row_major(&a_error), &[]);
        let output_map = SoundAffine::new(p, n, &row_major(&model.c), &vec![0.0; p]);
        let outs = model.coupling.network.outputs();
        let applied_map =
            SoundAffine::with_error(n, outs, &row_major(&model.coupling.b), &zeros, &row_major(&model.b_error), &[]);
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
            noise_fixed,
            applied_map,
            direct_rows,
            refine: options.refine_with_measurement,
            spread,
            v,
            w,
            drive,
            x0: IntervalVec::new("bounds.x0", model.bounds.x0.lower.clone(), model.bounds.x0.upper.clone())?,
            state: IntervalVec::zeros(cols),
            expected_y: IntervalVec::zeros(p),
            last_state: IntervalVec::zeros(cols),
            last_expected_y: IntervalVec::zeros(p),
            effect: IntervalVec::zeros(n),
            offset: IntervalVec::zeros(n),
            ahead: IntervalVec::zeros(n),
            ahead_next: IntervalVec::zeros(n),
            net_in: IntervalVec::zeros(net_inputs),
            net_point: vec![0.0; net_inputs],
            faults: vec![false; p],
            stage_fresh: false,
        };
        obs.reset();
        Ok(obs)
    }

    #[cfg(feature = "std")]
    /// What an exported plan ([`crate::plan`]) takes from this observer: its maps, network
    /// stages and boxes as borrowed constants, or the key of the first part a plan does not
    /// cover (with the problem).
    pub(crate) fn plan_parts(&self) -> core::result::Result<ObserverParts<'_>, (&'static str, &'static str)> {
        if self.spread.is_some() {
            return Err((
                "stream.interval",
                "a plan covers a plant whose matrix error is rounding-sized (no range of sampling intervals)",
            ));
        }
        let stages = self.net.stage_views().ok_or((
            "network",
            "a plan covers an f64 network bounded by interval propagation (bound_method = \"ibp\", precision = \"f64\")",
        ))?;
        let network_reads = match self.source {
            NetworkInput::Measurement => kernel::NetworkRead::Measurement,
            NetworkInput::StateInterval => kernel::NetworkRead::State { with_noise: !self.noise_fixed },
        };
        Ok(ObserverParts {
            network_reads,
            step_map: self.step_map.view(),
            output_map: self.output_map.view(),
            stages,
            x0: self.x0.view(),
            v: self.v.view(),
            refine: self.refine,
            direct_rows: &self.direct_rows,
        })
    }

    #[cfg(feature = "std")]
    /// What a plan's step with a known applied command takes from this observer: [Ao | L]
    /// over [x; y], B over the commands (with its error) and the drive \[w\] − L\[v\]
    /// ([`Observer::step_with_applied_output`]).
    pub(crate) fn applied_parts(
        &self,
    ) -> (crate::interval::AffineRef<'_>, crate::interval::AffineRef<'_>, Intervals<'_>) {
        (self.applied_step_map.view(), self.applied_map.view(), self.drive.view())
    }

    /// Back to t = 0: the state interval is [x̲0, x̄0].
    pub fn reset(&mut self) {
        self.stage_fresh = false;
        self.state.copy_at(0, self.x0.view());
        apply(&mut self.output_map, head(&self.state, self.n), Some(self.v.view()), &mut self.expected_y);
    }

    /// The current state interval: x\[t\] before the measurement y\[t\] arrives (x\[0\]'s box, then
    /// the last step's prediction).
    pub fn state(&self) -> Intervals<'_> {
        head(&self.state, self.n)
    }

    /// Replaces the current state interval x\[t\] (a restart from a box known to be sound, such
    /// as the bank's tolerant interval); the predicted output follows. Errors (wrong length,
    /// non-finite or inverted bounds) leave the observer unchanged.
    pub fn set_state(&mut self, lower: &[f64], upper: &[f64]) -> Result<()> {
        crate::check::check_box("state", lower, upper, self.n)?;
        self.state.copy_at(0, Intervals::from_parts(lower, upper));
        apply(&mut self.output_map, head(&self.state, self.n), Some(self.v.view()), &mut self.expected_y);
        Ok(())
    }

    /// The current state interval becomes its hull with [lower, upper] (n entries each; any
    /// ends, infinite ones included): for a state that may be any of several sound
    /// intervals. The predicted output follows. Never narrower, so still sound.
    #[cfg(feature = "std")]
    pub(crate) fn hull_state(&mut self, lower: &[f64], upper: &[f64]) {
        debug_assert!(lower.len() == self.n && upper.len() == self.n);
        let (x_lo, x_hi) = self.state.parts_mut();
        for i in 0..self.n {
            x_lo[i] = x_lo[i].min(lower[i]);
            x_hi[i] = x_hi[i].max(upper[i]);
        }
        apply(&mut self.output_map, head(&self.state, self.n), Some(self.v.view()), &mut self.expected_y);
    }

    /// The number of outputs p (entries of a measurement).
    pub fn outputs(&self) -> usize {
        self.p
    }

    /// The number of exogenous inputs m.
    pub fn inputs(&self) -> usize {
        self.m
    }

    fn check_input(&self, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64]) -> Result<()> {
        check_sample(self.p, self.m, y, u_lower, u_upper)
    }

    /// One step with measurement y\[t\] and input bounds u\[t\] ∈ \[u_lower, u_upper\].
    ///
    /// Errors (wrong length, NaN/Inf, inverted input bounds) leave the observer unchanged.
    pub fn step(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Result<Step<'_>> {
        self.check_input(Some(y), u_lower, u_upper)?;
        Ok(self.step_unchecked(y, u_lower, u_upper, Drive::Network))
    }

    /// [`Observer::step`] for a caller that has checked y (p finite entries) and u (m entries,
    /// lower ≤ upper, finite) itself, as the run-time monitor does.
    pub(crate) fn step_prechecked(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) -> Step<'_> {
        debug_assert!(self.check_input(Some(y), u_lower, u_upper).is_ok());
        self.step_unchecked(y, u_lower, u_upper, Drive::Network)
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
        crate::check::check_finite("applied", applied)?;
        Ok(self.step_unchecked(y, u_lower, u_upper, Drive::Applied(applied)))
    }

    /// Fills `net_in` with the network's input box from the state interval (see
    /// [`state_network_input`]).
    fn state_network_input(&mut self, u_lower: &[f64], u_upper: &[f64]) {
        let v = (!self.noise_fixed).then(|| self.v.view());
        state_network_input(&mut self.net_in, head(&self.state, self.n), v, Intervals::from_parts(u_lower, u_upper));
    }

    /// The step on checked inputs: faults, refinement, prediction (inlined into each entry
    /// point, which fixes its drive).
    #[inline(always)]
    fn step_unchecked(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64], drive: Drive<'_>) -> Step<'_> {
        let (n, p) = (self.n, self.p);
        detect_faults(&mut self.faults, y, self.expected_y.lower(), self.expected_y.upper());
        if self.refine {
            let (x_lo, x_hi) = self.state.parts_mut();
            let v = (self.v.lower(), self.v.upper());
            refine_with_measurement(&self.direct_rows, &mut self.faults, y, v, x_lo, x_hi);
        }
        self.state.copy_point_at(n, y);
        self.stage_fresh = !matches!(drive, Drive::Applied(_));
        // ±ΔA·|x| when ΔA has its own pass (x after the refinement)
        if let Some(s) = &mut self.spread {
            s.update(head(&self.state, n));
        }
        let spread = self.spread.as_deref().map(|s| s.spread.view());
        match drive {
            Drive::Applied(a) => {
                // [f] = B · applied, then [Ao | L] [x; y] + [f] + drive (+ the spread)
                apply(&mut self.applied_map, Intervals::from_parts(a, a), None, &mut self.effect);
                add_boxes(self.effect.view(), self.drive.view(), &mut self.offset);
                if let Some(spread) = spread {
                    add_boxes(self.offset.view(), spread, &mut self.effect);
                    core::mem::swap(&mut self.offset, &mut self.effect);
                }
                let xy = Intervals::from_parts(&self.state.lower()[..n + p], &self.state.upper()[..n + p]);
                apply(&mut self.applied_step_map, xy, Some(self.offset.view()), &mut self.last_state);
            }
            // the network up to its final linear stage writes h into [x; y; h], bounded here
            // or by another member of the bank
            Drive::Network => {
                self.bound_network_stage(y, u_lower, u_upper);
                let spread = self.spread.as_deref().map(|s| s.spread.view());
                apply(&mut self.step_map, self.state.view(), spread, &mut self.last_state);
            }
            Drive::SharedStage(h) => {
                self.state.copy_at(n + p, h);
                apply(&mut self.step_map, self.state.view(), spread, &mut self.last_state);
            }
        }
        self.finish_step()
    }

    /// Bounds the network up to its final linear stage and writes h into [x; y; h].
    fn bound_network_stage(&mut self, y: &[f64], u_lower: &[f64], u_upper: &[f64]) {
        let (n, p) = (self.n, self.p);
        let k = self.net.inputs();
        if self.source == NetworkInput::Measurement && u_lower == u_upper {
            // a known u: the network at the point [y; u]
            let z = &mut self.net_point[..k];
            z[..p].copy_from_slice(y);
            z[p..].copy_from_slice(u_lower);
            let (h_lo, h_hi) = self.state.parts_mut();
            self.net.bound_point(z, &mut h_lo[n + p..], &mut h_hi[n + p..]);
            return;
        }
        match self.source {
            NetworkInput::Measurement => {
                self.net_in.copy_point_at(0, y);
                self.net_in.copy_at(p, Intervals::from_parts(u_lower, u_upper));
            }
            NetworkInput::StateInterval => self.state_network_input(u_lower, u_upper),
        }
        let (h_lo, h_hi) = self.state.parts_mut();
        self.net.bound(&self.net_in.lower()[..k], &self.net_in.upper()[..k], &mut h_lo[n + p..], &mut h_hi[n + p..]);
    }

    /// The bound of the network's stage h from the last [`Observer::step`], when it depends
    /// only on the measurement and the input bounds (a network reading y, not the state):
    /// then every observer of the same model computes the same h for the same (y, u). None
    /// when the last step did not bound the network from a measurement (an applied output, a
    /// missing sample, or no step since the reset).
    pub(crate) fn measured_network_stage(&self) -> Option<Intervals<'_>> {
        let start = self.n + self.p;
        (self.source == NetworkInput::Measurement && self.stage_fresh)
            .then(|| Intervals::from_parts(&self.last_state.lower()[start..], &self.last_state.upper()[start..]))
    }

    /// [`Observer::step_prechecked`] with the network stage h given: `h` must be what
    /// [`Observer::measured_network_stage`] of an observer of the same model (same network,
    /// same bound method) reports after a step with the same y and u (the bank shares it).
    pub(crate) fn step_with_network_stage(
        &mut self,
        y: &[f64],
        u_lower: &[f64],
        u_upper: &[f64],
        h: Intervals<'_>,
    ) -> Step<'_> {
        debug_assert!(self.source == NetworkInput::Measurement && h.len() == self.state.len() - self.n - self.p);
        self.step_unchecked(y, u_lower, u_upper, Drive::SharedStage(h))
    }

    /// Multi-step prediction (docs/method.md §7): calls `visit(k, x)` with a sound interval x of
    /// x[t+k] for k = 1 ..= `steps`, where x[t+1] is the last step's prediction and each
    /// further step is x ← A\[x\] + B\[a\] + \[w\] with no measurement, the network's (clipped)
    /// output a bounded as `ahead` says. Sound when that bound holds for what the plant
    /// receives. The observer's own state is not changed; nothing is allocated.
    pub fn predict_ahead(
        &mut self,
        steps: usize,
        ahead: Ahead<'_>,
        mut visit: impl FnMut(usize, Intervals<'_>),
    ) -> Result<()> {
        let outs = self.applied_map.cols();
        match ahead {
            Ahead::Outputs { lower, upper } => {
                crate::check::check_box("network output", lower, upper, outs)?;
                apply(&mut self.applied_map, Intervals::from_parts(lower, upper), None, &mut self.effect);
                add_boxes(self.effect.view(), self.w.view(), &mut self.offset);
            }
            Ahead::Network { u_lower, u_upper, also } => {
                crate::check::check_box("u", u_lower, u_upper, self.m)?;
                if let Some((lo, hi)) = also {
                    crate::check::check_box("also", lo, hi, outs)?;
                }
            }
        }
        self.ahead.copy_at(0, head(&self.state, self.n));
        for k in 1..=steps {
            if k > 1 {
                if let Ahead::Network { u_lower, u_upper, also } = ahead {
                    // the network over [x; v; u] from the predicted box, hulled with `also`
                    let n = self.n;
                    let v = (!self.noise_fixed).then(|| self.v.view());
                    let u = Intervals::from_parts(u_lower, u_upper);
                    state_network_input(&mut self.net_in, self.ahead.view(), v, u);
                    let j = self.net_state.inputs();
                    let (f_lo, f_hi) = self.effect.parts_mut();
                    self.net_state.bound(&self.net_in.lower()[..j], &self.net_in.upper()[..j], f_lo, f_hi);
                    if let Some((lo, hi)) = also {
                        apply(&mut self.applied_map, Intervals::from_parts(lo, hi), None, &mut self.offset);
                        let (f_lo, f_hi) = self.effect.parts_mut();
                        for i in 0..n {
                            f_lo[i] = f_lo[i].min(self.offset.lower()[i]);
                            f_hi[i] = f_hi[i].max(self.offset.upper()[i]);
                        }
                    }
                    add_boxes(self.effect.view(), self.w.view(), &mut self.offset);
                }
                let offset = match &mut self.spread {
                    Some(s) => {
                        s.add_to(self.ahead.view(), self.offset.view());
                        s.offset.view()
                    }
                    None => self.offset.view(),
                };
                apply(&mut self.open_map, self.ahead.view(), Some(offset), &mut self.ahead_next);
                core::mem::swap(&mut self.ahead, &mut self.ahead_next);
            }
            visit(k, self.ahead.view());
        }
        Ok(())
    }

    /// One step without a measurement (a missing or rejected sample): the prediction uses
    /// x\[t+1\] ∈ A\[x\] + \[f\] + \[w\] with the network bounded from the state interval. Sound,
    /// wider than a step with a measurement; no fault can be flagged.
    pub fn step_without_measurement(&mut self, u_lower: &[f64], u_upper: &[f64]) -> Result<Step<'_>> {
        self.check_input(None, u_lower, u_upper)?;
        Ok(self.step_without_measurement_prechecked(u_lower, u_upper))
    }

    /// [`Observer::step_without_measurement`] for a caller that has checked u itself.
    pub(crate) fn step_without_measurement_prechecked(&mut self, u_lower: &[f64], u_upper: &[f64]) -> Step<'_> {
        debug_assert!(self.check_input(None, u_lower, u_upper).is_ok());
        self.faults.iter_mut().for_each(|f| *f = false);
        self.stage_fresh = false;
        self.state_network_input(u_lower, u_upper);
        let k = self.net_state.inputs();
        let (f_lo, f_hi) = self.effect.parts_mut();
        self.net_state.bound(&self.net_in.lower()[..k], &self.net_in.upper()[..k], f_lo, f_hi);
        add_boxes(self.effect.view(), self.w.view(), &mut self.offset);
        let offset = match &mut self.spread {
            Some(s) => {
                s.add_to(head(&self.state, self.n), self.offset.view());
                s.offset.view()
            }
            None => self.offset.view(),
        };
        apply(&mut self.open_map, head(&self.state, self.n), Some(offset), &mut self.last_state);
        self.finish_step()
    }

    /// Predicted output, then the swap: `state` becomes the prediction x[t+1] and
    /// `last_state` this step's x[t].
    #[inline(always)]
    fn finish_step(&mut self) -> Step<'_> {
        apply(&mut self.output_map, head(&self.last_state, self.n), Some(self.v.view()), &mut self.last_expected_y);
        core::mem::swap(&mut self.state, &mut self.last_state);
        core::mem::swap(&mut self.expected_y, &mut self.last_expected_y);
        Step::from_parts(
            head(&self.last_state, self.n),
            head(&self.state, self.n),
            self.expected_y.view(),
            self.last_expected_y.view(),
            &self.faults,
        )
    }
}

/// Checks one sample for an estimator with p outputs and m inputs: y (when given) has p finite
/// entries, and [u_lower, u_upper] is a valid box of m entries.
#[inline(always)]
pub(crate) fn check_sample(p: usize, m: usize, y: Option<&[f64]>, u_lower: &[f64], u_upper: &[f64]) -> Result<()> {
    if let Some(y) = y {
        if y.len() != p {
            return Err(Error::invalid("y", format!("has {} entries, expected {p}", y.len())));
        }
        crate::check::check_finite("y", y)?;
    }
    Ok(crate::check::check_box("u", u_lower, u_upper, m)?)
}
