//! A verified monitor as constant data: the step with no heap (docs/method.md §3, §5).
//!
//! A [`Plan`] borrows everything the nominal interval observer and the monitor read at run
//! time, as slices: the measured step's map [Ao | L | W] over [x; y; h] with the constant drive
//! in its bias, the output map C, the network reading [y; u] (or the state interval) up to its
//! final linear stage, the boxes x0, u, v, the rows of C that refine the state, and the constraints. A [`State`] is
//! the caller's buffers (sizes from [`Plan::sizes`]). [`Plan::step`] runs one sample with
//! neither allocation nor `std`: firmware keeps the plan in constant arrays (`boundwatch
//! export` writes them, [`export`]) and the state in a static or on the stack.
//!
//! Invariant (records equal the runtime's): a plan exported from a system file steps with the
//! same slice-level functions as [`crate::observer::Observer`] and [`crate::monitor::Monitor`]
//! ([`AffineRef`], the network traversal of [`crate::bounds`], [`crate::observer::kernel`],
//! [`ConstraintRef`]) on the same constants in the same order, so every bound, verdict and
//! fault flag equals the runtime's bit for bit, for the samples of a stream on its grid with
//! none missing (the stream's timing rules are the caller's: one call per sample). Sound
//! under the same assumptions as the runtime.
//!
//! Scope: the interval observer (`[observer] kind = "interval"`), a network reading the
//! measurement or the state interval (`network.source`) in f64 bounded by interval propagation, a
//! plant whose matrix error is rounding-sized, and the monitor's verdicts, alerts and faults;
//! [`export::Export::new`] refuses anything else, naming the key.
//!
//! This module uses only `core`; [`export`] (building a plan from a system file and writing
//! it out) needs `std`.

pub mod bank;
#[cfg(feature = "std")]
pub mod export;
pub mod shield;

use crate::bounds::ibp::{ibp_through, point_through, Stages};
use crate::interval::{AffineRef, AffineScratch, Intervals, LayoutRef, PANEL};
use crate::monitor::{ConstraintRef, Verdict};
use crate::network::Activation;
use crate::observer::kernel::{add_boxes, detect_faults, refine_with_measurement, DirectRow};

/// One stage of an exported network: an affine map, then a monotone activation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagePlan<'a> {
    /// The stage's affine map.
    pub affine: AffineRef<'a>,
    /// Its activation.
    pub activation: Activation,
}

pub use crate::observer::kernel::NetworkRead;

/// The stages of a plan's network, read by index: a slice of [`StagePlan`] (the Rust
/// export), or a host's own descriptors that borrow the same constants (the C interface).
pub trait StageList {
    /// The number of stages.
    fn count(&self) -> usize;
    /// Stage `k` (below [`StageList::count`]).
    fn stage(&self, k: usize) -> StagePlan<'_>;
    /// Stage `k`'s (rows, cols) (a host may read them without building the stage).
    #[inline]
    fn shape(&self, k: usize) -> (usize, usize) {
        let affine = self.stage(k).affine;
        (affine.rows, affine.cols)
    }
    /// Stage `k`'s activation.
    #[inline]
    fn activation(&self, k: usize) -> Activation {
        self.stage(k).activation
    }
}

impl StageList for &[StagePlan<'_>] {
    #[inline]
    fn count(&self) -> usize {
        self.len()
    }

    #[inline]
    fn stage(&self, k: usize) -> StagePlan<'_> {
        self[k]
    }
}

pub use crate::monitor::ConstraintList;

/// The monitor of one system as borrowed constants; see the module documentation.
///
/// The network's stages and the constraints are read through [`StageList`] and
/// [`ConstraintList`]: slices by default, a host's descriptors read in place otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan<'a, N = &'a [StagePlan<'a>], K = &'a [ConstraintRef<'a>]> {
    /// The number of states n.
    pub states: usize,
    /// The number of outputs p.
    pub outputs: usize,
    /// The number of exogenous inputs m.
    pub inputs: usize,
    /// x\[0\]'s box (n each).
    pub x0_lower: &'a [f64],
    /// See [`Plan::x0_lower`].
    pub x0_upper: &'a [f64],
    /// The input's bounds (m each): a sample without u takes u anywhere in them.
    pub u_lower: &'a [f64],
    /// See [`Plan::u_lower`].
    pub u_upper: &'a [f64],
    /// The measurement noise box (p each).
    pub v_lower: &'a [f64],
    /// See [`Plan::v_lower`].
    pub v_upper: &'a [f64],
    /// [Ao | L | W] over [x; y; h] plus the drive \[w\] − L\[v\] (n rows).
    pub step_map: AffineRef<'a>,
    /// C over x (p rows, n columns), applied with the offset \[v\].
    pub output_map: AffineRef<'a>,
    /// What the network reads.
    pub network_reads: NetworkRead,
    /// The network up to its final linear stage (merged into `step_map`); its last stage's
    /// rows are h.
    pub network: N,
    /// Refine the state interval with the rows of C that measure one state.
    pub refine: bool,
    /// Those rows.
    pub direct_rows: &'a [DirectRow],
    /// The safety constraints, in the order of the verdicts.
    pub constraints: K,
}

/// Why a plan, its state or a sample was refused. Nothing is changed by a refused call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanError {
    /// The plan's data are inconsistent (`at` names the part).
    Plan {
        /// The part of the plan.
        at: &'static str,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// A buffer or a sample's slice has the wrong length.
    Length {
        /// The buffer or slice.
        at: &'static str,
        /// The length it needs.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// A sample's entry is NaN or infinite.
    NotFinite {
        /// The slice.
        at: &'static str,
        /// The entry.
        index: usize,
    },
    /// A candidate command\[index\] outside the actuator range `network.clip`.
    CandidateOutsideRange {
        /// The command's entry.
        index: usize,
        /// Its value.
        value: f64,
        /// The range's lower end.
        lower: f64,
        /// The range's upper end.
        upper: f64,
    },
    /// An input u\[index\] outside its bounds.
    OutsideBounds {
        /// The entry of u.
        index: usize,
        /// Its value.
        value: f64,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlanError::Plan { at, problem } => write!(f, "plan.{at}: {problem}"),
            PlanError::Length { at, expected, got } => write!(f, "{at}: has {got} entries, expected {expected}"),
            PlanError::NotFinite { at, index } => write!(f, "{at}[{index}]: is not finite"),
            PlanError::CandidateOutsideRange { index, value, lower, upper } => {
                write!(
                    f,
                    "candidate[{index}]: = {value} lies outside the actuator range network.clip = [{lower}, {upper}]"
                )
            }
            PlanError::OutsideBounds { index, value, lower, upper } => {
                write!(f, "u[{index}]: = {value} lies outside its bounds [{lower}, {upper}]")
            }
        }
    }
}

impl core::error::Error for PlanError {}

/// The sizes of the buffers of a [`State`] for one plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// f64 entries of the work buffer.
    pub work: usize,
    /// Pairs of f64 (the kernel's midpoint-radius scratch).
    pub pairs: usize,
    /// Fault flags (p).
    pub flags: usize,
}

impl Sizes {
    /// The state's bytes: the buffers plus the [`State`] struct that borrows them.
    pub const fn bytes(&self) -> usize {
        (self.work + 2 * self.pairs) * core::mem::size_of::<f64>() + self.flags + core::mem::size_of::<State<'_>>()
    }
}

/// The run-time state of a plan, in caller-provided buffers: x\[t\]'s interval before its
/// measurement (with the measured y and the network stage h behind it) and the interval its
/// y is predicted in, twice (this step's and the next), plus every work buffer.
#[derive(Debug)]
pub struct State<'s> {
    work: &'s mut [f64],
    pairs: &'s mut [[f64; 2]],
    faults: &'s mut [bool],
    /// Which of the two halves holds the current state.
    current: usize,
    /// The number of steps since the start.
    steps: u64,
}

/// What one [`Plan::step`] reports; the intervals borrow the state.
///
/// Invariant (under the model's assumptions): `x` ∋ x\[t\], `x_pred` ∋ x\[t+1\], `y_pred` ∋
/// y\[t+1\], `y` ∋ the fault-free y\[t\]; `faults[i]`: y_i\[t\] certainly inconsistent.
#[derive(Debug, Clone, Copy)]
pub struct PlanStep<'s> {
    /// The interval of x\[t\].
    pub x: Intervals<'s>,
    /// The interval of x\[t+1\].
    pub x_pred: Intervals<'s>,
    /// The interval of y\[t+1\].
    pub y_pred: Intervals<'s>,
    /// The interval y\[t\] was predicted in.
    pub y: Intervals<'s>,
    /// Per output, a certain fault.
    pub faults: &'s [bool],
    /// The sample's index (0 for the first).
    pub index: u64,
}

/// The buffers of one step, carved from the state's work buffer.
struct Buffers<'w> {
    /// The two [x; y; h] boxes (lower, upper each `cols` long).
    state: [(&'w mut [f64], &'w mut [f64]); 2],
    /// The two predicted output boxes.
    expected: [(&'w mut [f64], &'w mut [f64]); 2],
    /// The network traversal's buffers.
    net: [&'w mut [f64]; 4],
    /// The network's input box.
    net_in: (&'w mut [f64], &'w mut [f64]),
    /// The kernel's centres and radii.
    centre: &'w mut [f64],
    radius: &'w mut [f64],
}

/// The plan's network as the traversal reads it, with the state's kernel scratch.
struct PlanStages<'p, 's, N> {
    stages: &'p N,
    scratch: AffineScratch<'s>,
}

impl<N: StageList> Stages for PlanStages<'_, '_, N> {
    #[inline]
    fn count(&self) -> usize {
        self.stages.count()
    }

    #[inline]
    fn shape(&self, k: usize) -> (usize, usize) {
        self.stages.shape(k)
    }

    #[inline]
    fn activation(&self, k: usize) -> Activation {
        self.stages.activation(k)
    }

    #[inline]
    fn apply(&mut self, k: usize, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        self.stages.stage(k).affine.apply_with_offset(&mut self.scratch, lower, upper, None, out_lower, out_upper)
    }

    #[inline]
    fn apply_point_finite(&self, k: usize, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        self.stages.stage(k).affine.apply_point_finite(x, e, out)
    }
}

/// Splits `n` entries off the front of `rest`.
fn take<'w>(rest: &mut &'w mut [f64], n: usize) -> &'w mut [f64] {
    let (head, tail) = core::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

/// A box's check: both ends of length `len`, lower ≤ upper, no NaN.
fn check_box(at: &'static str, lower: &[f64], upper: &[f64], len: usize) -> Result<(), PlanError> {
    if lower.len() != len || upper.len() != len {
        return Err(PlanError::Plan { at, problem: "has the wrong length" });
    }
    if lower.iter().zip(upper).any(|(l, u)| l.partial_cmp(u).is_none_or(|o| o.is_gt())) {
        return Err(PlanError::Plan { at, problem: "needs lower ≤ upper in every entry" });
    }
    Ok(())
}

/// Every constraint's index inside n states or p outputs, its limits ordered, a linear row of
/// n finite entries with a finite bound.
fn check_constraints<K: ConstraintList>(at: &'static str, list: &K, n: usize, p: usize) -> Result<(), PlanError> {
    for k in 0..list.count() {
        let fits = match list.constraint(k) {
            ConstraintRef::State { state, lower, upper } => state < n && lower <= upper,
            ConstraintRef::Output { output, lower, upper } => output < p && lower <= upper,
            ConstraintRef::Linear { c, d } => c.len() == n && c.iter().all(|v| v.is_finite()) && d.is_finite(),
        };
        if !fits {
            return Err(PlanError::Plan { at, problem: "has an index, row or limit out of range" });
        }
    }
    Ok(())
}

/// The bytes of a map's constants as exported: every slice it borrows.
fn map_bytes(m: &AffineRef<'_>) -> usize {
    use core::mem::size_of_val;
    let layout = match m.layout {
        LayoutRef::Sparse { starts, index } => size_of_val(starts) + size_of_val(index),
        LayoutRef::Select { index, .. } => size_of_val(index),
        LayoutRef::Rows | LayoutRef::Panels => 0,
    };
    let floats = [m.dense, m.err_row, m.err, m.bias, m.bias_err, m.row_const];
    size_of_val(m.pairs) + size_of_val(m.panels) + floats.iter().map(|v| size_of_val(*v)).sum::<usize>() + layout
}

fn check_map(at: &'static str, map: &AffineRef<'_>, rows: usize, cols: usize) -> Result<(), PlanError> {
    map.check().map_err(|problem| PlanError::Plan { at, problem })?;
    if map.rows != rows || map.cols != cols {
        return Err(PlanError::Plan { at, problem: "has other dimensions than the plan's" });
    }
    Ok(())
}

impl<N: StageList, K: ConstraintList> Plan<'_, N, K> {
    /// The width h of the network stage the step map reads.
    fn stage_width(&self) -> usize {
        self.step_map.cols.saturating_sub(self.states + self.outputs)
    }

    /// The network's input width.
    fn network_inputs(&self) -> usize {
        let (n, p, m) = (self.states, self.outputs, self.inputs);
        match self.network_reads {
            NetworkRead::Measurement => p + m,
            NetworkRead::State { with_noise: true } => n + p + m,
            NetworkRead::State { with_noise: false } => n + m,
        }
    }

    /// Checks that the plan is consistent: every map's layout ([`AffineRef::check`]), the
    /// dimensions of the maps, the network's stages and the boxes, the indices of the direct
    /// rows and of the constraints. [`State::new`] calls it; a plan that passes never makes a
    /// step read past a slice.
    pub fn check(&self) -> Result<(), PlanError> {
        let (n, p, m) = (self.states, self.outputs, self.inputs);
        check_box("x0", self.x0_lower, self.x0_upper, n)?;
        check_box("u", self.u_lower, self.u_upper, m)?;
        check_box("v", self.v_lower, self.v_upper, p)?;
        if self.step_map.cols < n + p {
            return Err(PlanError::Plan { at: "step_map", problem: "reads fewer columns than [x; y]" });
        }
        check_map("step_map", &self.step_map, n, self.step_map.cols)?;
        check_map("output_map", &self.output_map, p, n)?;
        if self.network.count() == 0 {
            return Err(PlanError::Plan { at: "network", problem: "has no stage" });
        }
        let mut cols = self.network_inputs();
        for k in 0..self.network.count() {
            let affine = self.network.stage(k).affine;
            check_map("network", &affine, affine.rows, cols)?;
            cols = affine.rows;
        }
        if cols != self.stage_width() {
            return Err(PlanError::Plan { at: "network", problem: "outputs another width than the step map reads" });
        }
        if self.direct_rows.iter().any(|d| d.row >= p || d.state >= n || d.coef == 0.0 || !d.coef.is_finite()) {
            return Err(PlanError::Plan { at: "direct_rows", problem: "has a row, state or coefficient out of range" });
        }
        check_constraints("constraints", &self.constraints, n, p)
    }

    /// (the widest network stage, the most columns of any map, the most padded rows of any
    /// map).
    fn widths(&self) -> (usize, usize, usize) {
        let (mut width, mut widest, mut rows) = (0, 0, 0);
        let maps = [(self.step_map.rows, self.step_map.cols), (self.output_map.rows, self.output_map.cols)];
        for (k, (r, c)) in maps.into_iter().chain((0..self.network.count()).map(|k| self.network.shape(k))).enumerate()
        {
            if k >= 2 {
                width = width.max(r);
            }
            (widest, rows) = (widest.max(c), rows.max(r));
        }
        // the padded rows of the widest map (AffineRef::padded_rows)
        (width, widest, rows.div_ceil(PANEL) * PANEL)
    }

    /// The sizes of the state's buffers.
    pub fn sizes(&self) -> Sizes {
        let cols = self.step_map.cols;
        let (width, widest, padded) = self.widths();
        let work = 4 * cols + 4 * self.outputs + 4 * width + 2 * self.network_inputs() + 2 * padded;
        Sizes { work, pairs: widest, flags: self.outputs }
    }

    /// One sample: the measurement y (p entries) and the input u (m entries, inside its
    /// bounds) when it is known, else None (u anywhere in its bounds). Writes the verdict of
    /// every constraint on the current interval into `now` and its alert (the predicted
    /// verdict is not `Safe`) into `alerts` (one entry each per constraint). Allocation-free,
    /// `core` only.
    ///
    /// Errors (y or u of the wrong length or not finite, u outside its bounds, `now` or
    /// `alerts` of the wrong length) leave the state unchanged.
    pub fn step<'s>(
        &self,
        state: &'s mut State<'_>,
        y: &[f64],
        u: Option<&[f64]>,
        now: &mut [Verdict],
        alerts: &mut [bool],
    ) -> Result<PlanStep<'s>, PlanError> {
        check_verdicts(self.constraints.count(), now, alerts)?;
        let step = self.advance(state, y, u)?;
        write_verdicts(now, alerts, |j| self.judge(&step, j));
        Ok(step)
    }

    /// [`Plan::step`] without the verdicts (a host writes them with [`Plan::judge`]): the
    /// same intervals and faults, the same errors for y and u, which leave the state
    /// unchanged.
    pub fn advance<'s>(
        &self,
        state: &'s mut State<'_>,
        y: &[f64],
        u: Option<&[f64]>,
    ) -> Result<PlanStep<'s>, PlanError> {
        self.check_sample(y, u)?;
        Ok(self.advance_checked(state, y, u, None))
    }

    /// The checks of a sample: y of p finite entries, u (when given) of m entries inside its
    /// bounds.
    fn check_sample(&self, y: &[f64], u: Option<&[f64]>) -> Result<(), PlanError> {
        let (p, m) = (self.outputs, self.inputs);
        if y.len() != p {
            return Err(PlanError::Length { at: "y", expected: p, got: y.len() });
        }
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(PlanError::NotFinite { at: "y", index });
        }
        if let Some(u) = u {
            if u.len() != m {
                return Err(PlanError::Length { at: "u", expected: m, got: u.len() });
            }
            let (lo, hi) = (self.u_lower, self.u_upper);
            if let Some(i) = (0..m).find(|&i| !(u[i] >= lo[i] && u[i] <= hi[i])) {
                return Err(PlanError::OutsideBounds { index: i, value: u[i], lower: lo[i], upper: hi[i] });
            }
        }
        Ok(())
    }

    /// [`Plan::advance`] on a checked sample; with `applied`, the prediction uses the
    /// command the plant received instead of bounding the network
    /// ([`crate::observer::Observer::step_with_applied_output`]).
    fn advance_checked<'s>(
        &self,
        state: &'s mut State<'_>,
        y: &[f64],
        u: Option<&[f64]>,
        applied: Option<shield::Applied<'_>>,
    ) -> PlanStep<'s> {
        let (n, p) = (self.states, self.outputs);
        let (u_lo, u_hi) = match u {
            Some(u) => (u, u),
            None => (self.u_lower, self.u_upper),
        };
        let cur = state.current;
        let next = 1 - cur;
        let cols = self.step_map.cols;
        let faults = &mut *state.faults;
        {
            let mut b = self.buffers(state.work);
            let [s0, s1] = &mut b.state;
            let ((x_lo, x_hi), (px_lo, px_hi)) = if cur == 0 { (s0, s1) } else { (s1, s0) };
            let [e0, e1] = &mut b.expected;
            let ((ey_lo, ey_hi), (py_lo, py_hi)) = if cur == 0 { (e0, e1) } else { (e1, e0) };
            detect_faults(faults, y, ey_lo, ey_hi);
            if self.refine {
                let v = (self.v_lower, self.v_upper);
                refine_with_measurement(self.direct_rows, faults, y, v, x_lo, x_hi);
            }
            x_lo[n..n + p].copy_from_slice(y);
            x_hi[n..n + p].copy_from_slice(y);
            let mut scratch = AffineScratch { mid_tau: state.pairs, centre: b.centre, radius: b.radius };
            if let Some(shield::Applied { command, b_map, step_map, drive, effect, offset, scratch: mut own }) = applied
            {
                // [f] = B · applied, then [Ao | L] [x; y] + [f] + drive
                let (e_lo, e_hi) = effect;
                b_map.apply_with_offset(&mut own, command, command, None, e_lo, e_hi);
                let (o_lo, o_hi) = offset;
                add_boxes((e_lo, e_hi), drive, o_lo, o_hi);
                let off = Some((&o_lo[..], &o_hi[..]));
                step_map.apply_with_offset(&mut own, &x_lo[..n + p], &x_hi[..n + p], off, px_lo, px_hi);
            } else {
                let [lo, hi, lo2, hi2] = &mut b.net;
                let mut stages = PlanStages { stages: &self.network, scratch };
                let (xy_lo, h_lo) = x_lo[..cols].split_at_mut(n + p);
                let (xy_hi, h_hi) = x_hi[..cols].split_at_mut(n + p);
                let (z_lo, z_hi) = (&mut *b.net_in.0, &mut *b.net_in.1);
                if let NetworkRead::State { with_noise } = self.network_reads {
                    // [x; v; u] or [x; u] from the state interval
                    z_lo[..n].copy_from_slice(&xy_lo[..n]);
                    z_hi[..n].copy_from_slice(&xy_hi[..n]);
                    let mut at = n;
                    if with_noise {
                        z_lo[at..at + p].copy_from_slice(self.v_lower);
                        z_hi[at..at + p].copy_from_slice(self.v_upper);
                        at += p;
                    }
                    z_lo[at..].copy_from_slice(u_lo);
                    z_hi[at..].copy_from_slice(u_hi);
                    let outs = self.stage_width();
                    if !(z_lo == z_hi && point_through(&stages, lo, lo2, outs, z_lo, h_lo, h_hi)) {
                        ibp_through(&mut stages, (lo, hi), (lo2, hi2), z_lo, z_hi, h_lo, h_hi);
                    }
                } else if u_lo == u_hi {
                    // a known u: the network at the point [y; u]
                    z_lo[..p].copy_from_slice(y);
                    z_lo[p..].copy_from_slice(u_lo);
                    let outs = self.stage_width();
                    if !point_through(&stages, lo, lo2, outs, z_lo, h_lo, h_hi) {
                        ibp_through(&mut stages, (lo, hi), (lo2, hi2), z_lo, z_lo, h_lo, h_hi);
                    }
                } else {
                    z_lo[..p].copy_from_slice(y);
                    z_hi[..p].copy_from_slice(y);
                    z_lo[p..].copy_from_slice(u_lo);
                    z_hi[p..].copy_from_slice(u_hi);
                    ibp_through(&mut stages, (lo, hi), (lo2, hi2), z_lo, z_hi, h_lo, h_hi);
                }
                scratch = stages.scratch;
                self.step_map.apply_with_offset(&mut scratch, x_lo, x_hi, None, px_lo, px_hi);
            }
            let v = Some((self.v_lower, self.v_upper));
            self.output_map.apply_with_offset(&mut scratch, &px_lo[..n], &px_hi[..n], v, py_lo, py_hi);
        }
        state.current = next;
        let index = state.steps;
        state.steps += 1;
        self.view(state, index)
    }

    /// The current state interval of `state` (x\[t\] before its measurement: x\[0\]'s box,
    /// then the last prediction).
    fn current_state<'s>(&self, state: &'s State<'_>) -> Intervals<'s> {
        let (n, cols) = (self.states, self.step_map.cols);
        let at = state.current * 2 * cols;
        Intervals::from_parts(&state.work[at..at + n], &state.work[at + cols..at + cols + n])
    }

    /// Constraint `k`'s verdict on a step's current interval and its alert (the predicted
    /// verdict is not `Safe`), as [`Plan::step`] writes them.
    #[inline]
    pub fn judge(&self, step: &PlanStep<'_>, k: usize) -> (Verdict, bool) {
        let (now, _, alert) = self.constraints.constraint(k).judge((step.x, step.y), (step.x_pred, step.y_pred));
        (now, alert)
    }

    /// The intervals of the last step from the state (after the swap: `current` holds the
    /// prediction).
    fn view<'s>(&self, state: &'s State<'_>, index: u64) -> PlanStep<'s> {
        let (n, p, cols) = (self.states, self.outputs, self.step_map.cols);
        let work: &'s [f64] = state.work;
        let (states, rest) = work.split_at(4 * cols);
        let expected = &rest[..4 * p];
        // a state box is [lower (cols) | upper (cols)], of which x is the first n of each
        let half = |v: &'s [f64], len: usize, which: usize| {
            let at = which * 2 * len;
            Intervals::from_parts(&v[at..at + n], &v[at + len..at + len + n])
        };
        let out = |which: usize| {
            let at = which * 2 * p;
            Intervals::from_parts(&expected[at..at + p], &expected[at + p..at + 2 * p])
        };
        let (pred, last) = (state.current, 1 - state.current);
        PlanStep {
            x: half(states, cols, last),
            x_pred: half(states, cols, pred),
            y_pred: out(pred),
            y: out(last),
            faults: state.faults,
            index,
        }
    }

    /// The work buffer carved into its parts (lengths from [`Plan::sizes`]).
    fn buffers<'w>(&self, work: &'w mut [f64]) -> Buffers<'w> {
        let (cols, p, k) = (self.step_map.cols, self.outputs, self.network_inputs());
        let (width, _, padded) = self.widths();
        let mut rest = work;
        let pair = |rest: &mut &'w mut [f64], len: usize| (take(rest, len), take(rest, len));
        let state = [pair(&mut rest, cols), pair(&mut rest, cols)];
        let expected = [pair(&mut rest, p), pair(&mut rest, p)];
        let net = [take(&mut rest, width), take(&mut rest, width), take(&mut rest, width), take(&mut rest, width)];
        let net_in = pair(&mut rest, k);
        let centre = take(&mut rest, padded);
        let radius = take(&mut rest, padded);
        Buffers { state, expected, net, net_in, centre, radius }
    }
}

impl<'a> Plan<'a> {
    /// The bytes of the plan's constants as exported: every slice the plan and its maps
    /// borrow, and the structs that hold them.
    pub fn constant_bytes(&self) -> usize {
        use core::mem::{size_of, size_of_val};
        let map = map_bytes;
        let boxes = [self.x0_lower, self.x0_upper, self.u_lower, self.u_upper, self.v_lower, self.v_upper];
        let rows: usize = self
            .constraints
            .iter()
            .map(|c| match c {
                ConstraintRef::Linear { c, .. } => size_of_val(*c),
                _ => 0,
            })
            .sum();
        size_of::<Plan<'_>>()
            + boxes.iter().map(|v| size_of_val(*v)).sum::<usize>()
            + map(&self.step_map)
            + map(&self.output_map)
            + self.network.iter().map(|s| map(&s.affine)).sum::<usize>()
            + size_of_val(self.network)
            + size_of_val(self.direct_rows)
            + size_of_val(self.constraints)
            + rows
    }
}

impl<'s> State<'s> {
    /// The state of `plan` at t = 0 in the given buffers (lengths at least those of
    /// [`Plan::sizes`]): x\[0\]'s box and the interval its measurement is predicted in.
    ///
    /// Errors: a plan that fails [`Plan::check`], a buffer too short.
    pub fn new<N: StageList, K: ConstraintList>(
        plan: &Plan<'_, N, K>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
        faults: &'s mut [bool],
    ) -> Result<State<'s>, PlanError> {
        plan.check()?;
        let sizes = plan.sizes();
        if work.len() < sizes.work {
            return Err(PlanError::Length { at: "state.work", expected: sizes.work, got: work.len() });
        }
        if pairs.len() < sizes.pairs {
            return Err(PlanError::Length { at: "state.pairs", expected: sizes.pairs, got: pairs.len() });
        }
        if faults.len() != sizes.flags {
            return Err(PlanError::Length { at: "state.faults", expected: sizes.flags, got: faults.len() });
        }
        let mut state = State { work: &mut work[..sizes.work], pairs, faults, current: 0, steps: 0 };
        state.reset(plan);
        Ok(state)
    }

    /// Back to t = 0 (for the plan it was made for): the state interval is \[x̲0, x̄0\].
    pub fn reset<N: StageList, K: ConstraintList>(&mut self, plan: &Plan<'_, N, K>) {
        let n = plan.states;
        self.current = 0;
        self.steps = 0;
        self.faults.iter_mut().for_each(|f| *f = false);
        let mut b = plan.buffers(self.work);
        let [(x_lo, x_hi), _] = &mut b.state;
        x_lo[..n].copy_from_slice(plan.x0_lower);
        x_hi[..n].copy_from_slice(plan.x0_upper);
        let [(ey_lo, ey_hi), _] = &mut b.expected;
        let mut scratch = AffineScratch { mid_tau: self.pairs, centre: b.centre, radius: b.radius };
        let v = Some((plan.v_lower, plan.v_upper));
        plan.output_map.apply_with_offset(&mut scratch, &x_lo[..n], &x_hi[..n], v, ey_lo, ey_hi);
    }

    /// Replaces the state interval the next sample starts from (after a step: the
    /// prediction) with [lower, upper] (n entries each), and the interval its measurement is
    /// predicted in follows, as [`crate::observer::Observer::set_state`]. False (and nothing
    /// changed) when an end is not finite or lower > upper somewhere.
    pub(crate) fn set_current<N: StageList, K: ConstraintList>(
        &mut self,
        plan: &Plan<'_, N, K>,
        lower: &[f64],
        upper: &[f64],
    ) -> bool {
        let n = plan.states;
        let ordered = lower.iter().zip(upper).fold(true, |ok, (l, u)| ok & (l <= u));
        if lower.len() != n
            || upper.len() != n
            || !crate::check::all_finite(lower)
            || !crate::check::all_finite(upper)
            || !ordered
        {
            return false;
        }
        let cur = self.current;
        let mut b = plan.buffers(self.work);
        let [s0, s1] = &mut b.state;
        let (x_lo, x_hi) = if cur == 0 { s0 } else { s1 };
        x_lo[..n].copy_from_slice(lower);
        x_hi[..n].copy_from_slice(upper);
        let [e0, e1] = &mut b.expected;
        let (ey_lo, ey_hi) = if cur == 0 { e0 } else { e1 };
        let mut scratch = AffineScratch { mid_tau: self.pairs, centre: b.centre, radius: b.radius };
        let v = Some((plan.v_lower, plan.v_upper));
        plan.output_map.apply_with_offset(&mut scratch, &x_lo[..n], &x_hi[..n], v, ey_lo, ey_hi);
        true
    }

    /// The number of steps since the start (the next sample's index).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Where the state is: (which half of the work buffer holds the current state, the
    /// number of steps), for a host that keeps the buffers between steps ([`State::resume`]).
    pub fn position(&self) -> (usize, u64) {
        (self.current, self.steps)
    }

    /// The state a host kept in its own buffers between steps: the buffers as `plan`'s state
    /// left them and that state's [`State::position`]. Checks the buffers' lengths (as
    /// [`State::new`]) and the position, not the plan (checked when the state was made) nor
    /// the buffers' values: buffers another plan's state wrote give meaningless intervals,
    /// never a read past a slice.
    pub fn resume<N: StageList, K: ConstraintList>(
        plan: &Plan<'_, N, K>,
        work: &'s mut [f64],
        pairs: &'s mut [[f64; 2]],
        faults: &'s mut [bool],
        (current, steps): (usize, u64),
    ) -> Result<State<'s>, PlanError> {
        let sizes = plan.sizes();
        if work.len() < sizes.work {
            return Err(PlanError::Length { at: "state.work", expected: sizes.work, got: work.len() });
        }
        if pairs.len() < sizes.pairs {
            return Err(PlanError::Length { at: "state.pairs", expected: sizes.pairs, got: pairs.len() });
        }
        if faults.len() != sizes.flags {
            return Err(PlanError::Length { at: "state.faults", expected: sizes.flags, got: faults.len() });
        }
        if current > 1 {
            return Err(PlanError::Plan { at: "state.current", problem: "is neither 0 nor 1" });
        }
        Ok(State { work: &mut work[..sizes.work], pairs, faults, current, steps })
    }
}

/// `now` and `alerts` have one entry per constraint (`k` of them).
pub(crate) fn check_verdicts(k: usize, now: &[Verdict], alerts: &[bool]) -> Result<(), PlanError> {
    if now.len() != k || alerts.len() != k {
        let got = if now.len() != k { now.len() } else { alerts.len() };
        return Err(PlanError::Length { at: "verdicts", expected: k, got });
    }
    Ok(())
}

/// Constraint j's verdict and alert, `judge(j)`, into `now[j]` and `alerts[j]`.
#[inline]
pub(crate) fn write_verdicts(now: &mut [Verdict], alerts: &mut [bool], judge: impl Fn(usize) -> (Verdict, bool)) {
    for (j, (now, alert)) in now.iter_mut().zip(alerts.iter_mut()).enumerate() {
        (*now, *alert) = judge(j);
    }
}
