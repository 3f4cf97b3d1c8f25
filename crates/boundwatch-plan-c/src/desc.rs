//! The plan's `#[repr(C)]` descriptors and their reading as a [`Plan`] in place.
//!
//! Every array is a pointer and a length; a NULL pointer stands for an empty array only. A
//! descriptor is read in full once ([`checked`]: every pointer non-NULL and aligned for its
//! length, every code known, then [`Plan::check`]); a step reads it again without the checks
//! ([`trusted`]), under the header's contract that a plan does not change.

use boundwatch::interval::{AffineRef, LayoutRef, PanelColumn, PANEL};
use boundwatch::monitor::ConstraintRef;
use boundwatch::network::Activation;
use boundwatch::observer::kernel::DirectRow;
use boundwatch::plan::{ConstraintList, NetworkRead, Plan, PlanError, StageList, StagePlan};

/// The descriptors' layout version: `bw_plan.abi` must equal it (a plan written for another
/// header is refused).
pub const BW_PLAN_ABI: u32 = 1;

/// `bw_plan_affine.layout`: row-major pairs (Ŵ_ij, |Ŵ_ij|) in `pairs`.
pub const BW_PLAN_LAYOUT_ROWS: u32 = 0;
/// `bw_plan_affine.layout`: panels of 8 rows in `panels`.
pub const BW_PLAN_LAYOUT_PANELS: u32 = 1;
/// `bw_plan_affine.layout`: row i's non-zeros are `pairs[starts[i]..starts[i + 1]]`, in the
/// columns `index[..]`.
pub const BW_PLAN_LAYOUT_SPARSE: u32 = 2;
/// `bw_plan_affine.layout`: row i is input `index[i]` with the weight 1.
pub const BW_PLAN_LAYOUT_SELECT: u32 = 3;

/// `bw_plan_stage.activation`: φ(x) = x.
pub const BW_PLAN_LINEAR: u32 = 0;
/// `bw_plan_stage.activation`: φ(x) = max(x, 0).
pub const BW_PLAN_RELU: u32 = 1;
/// `bw_plan_stage.activation`: φ(x) = tanh x.
pub const BW_PLAN_TANH: u32 = 2;
/// `bw_plan_stage.activation`: φ(x) = 1 / (1 + e^−x).
pub const BW_PLAN_SIGMOID: u32 = 3;
/// `bw_plan_stage.activation`: φ(x) = x for x ≥ 0, `activation_a`·x otherwise.
pub const BW_PLAN_LEAKY_RELU: u32 = 4;
/// `bw_plan_stage.activation`: φ(x) = min(max(x, `activation_a`), `activation_b`).
pub const BW_PLAN_CLIP: u32 = 5;

/// `bw_plan_constraint.kind`: `lower` ≤ x_index ≤ `upper`.
pub const BW_PLAN_CONSTRAINT_STATE: u32 = 0;
/// `bw_plan_constraint.kind`: `lower` ≤ y_index ≤ `upper`.
pub const BW_PLAN_CONSTRAINT_OUTPUT: u32 = 1;
/// `bw_plan_constraint.kind`: cᵀ x ≥ d.
pub const BW_PLAN_CONSTRAINT_LINEAR: u32 = 2;

/// `bw_plan.network_reads`: the network reads [y; u].
pub const BW_PLAN_READS_MEASUREMENT: u32 = 0;
/// `bw_plan.network_reads`: the network reads [x; u] from the state interval.
pub const BW_PLAN_READS_STATE: u32 = 1;
/// `bw_plan.network_reads`: the network reads [x; v; u] from the state interval.
pub const BW_PLAN_READS_STATE_WITH_NOISE: u32 = 2;

/// One column of a panel: the 8 rows' weights Ŵ and |Ŵ| (the kernel's `PanelColumn`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct bw_plan_panel_column {
    /// Ŵ of the panel's rows in this column.
    pub w: [f64; 8],
    /// |Ŵ| of the same entries.
    pub abs: [f64; 8],
}

/// A row of C that measures one state: y_row = coef · x_state + v_row.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct bw_plan_direct_row {
    /// The output's index.
    pub row: usize,
    /// The state's index.
    pub state: usize,
    /// The non-zero entry C[row, state].
    pub coef: f64,
}

// the C types are read in place as the library's: the same fields in the same order, repr(C)
const _: () = {
    assert!(PANEL == 8);
    assert!(size_of::<bw_plan_panel_column>() == size_of::<PanelColumn>());
    assert!(align_of::<bw_plan_panel_column>() == align_of::<PanelColumn>());
    assert!(size_of::<bw_plan_direct_row>() == size_of::<DirectRow>());
    assert!(align_of::<bw_plan_direct_row>() == align_of::<DirectRow>());
};

/// An outward-rounded affine map (the kernel's `AffineRef`): the weights in the layout's
/// arrays, the error bounds, and the values that follow from them (checked by bw_plan_init).
/// Flags are 0 or 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_plan_affine {
    /// Output dimension.
    pub rows: usize,
    /// Input dimension.
    pub cols: usize,
    /// (Ŵ, |Ŵ|) pairs of the row-major and sparse layouts: 2·`pairs_len` doubles.
    pub pairs: *const f64,
    /// The number of pairs.
    pub pairs_len: usize,
    /// The panels of BW_PLAN_LAYOUT_PANELS.
    pub panels: *const bw_plan_panel_column,
    /// The number of panel columns.
    pub panels_len: usize,
    /// A BW_PLAN_LAYOUT_* code.
    pub layout: u32,
    /// BW_PLAN_LAYOUT_SELECT: whether `index[i] == i` for every row.
    pub in_order: u8,
    /// BW_PLAN_LAYOUT_SPARSE: rows + 1 offsets into `pairs`.
    pub starts: *const usize,
    /// The number of offsets.
    pub starts_len: usize,
    /// BW_PLAN_LAYOUT_SPARSE, BW_PLAN_LAYOUT_SELECT: the columns.
    pub index: *const usize,
    /// The number of columns stored.
    pub index_len: usize,
    /// Ŵ row-major (rows × cols).
    pub dense: *const f64,
    /// Its length.
    pub dense_len: usize,
    /// Per row, max_j E_ij.
    pub err_row: *const f64,
    /// Its length.
    pub err_row_len: usize,
    /// Whether the weights' error is bounded entrywise.
    pub err_precise: u8,
    /// Elementwise weight error bound (rows × cols, or empty: exact).
    pub err: *const f64,
    /// Its length.
    pub err_len: usize,
    /// The bias, padded with zeros to whole panels.
    pub bias: *const f64,
    /// Its length.
    pub bias_len: usize,
    /// Bound on the bias error (rows, or empty: exact).
    pub bias_err: *const f64,
    /// Its length.
    pub bias_err_len: usize,
    /// The dot product's rounding allowance for cols + 2 terms.
    pub allow: f64,
    /// Whether any weight or bias error bound is non-zero.
    pub has_error: u8,
    /// Whether any bias is non-zero.
    pub has_bias: u8,
    /// Per row, the input-independent part of the radius.
    pub row_const: *const f64,
    /// Its length.
    pub row_const_len: usize,
    /// Shared bound of the point evaluation.
    pub abs_row_max: f64,
    /// Shared bound of the point evaluation.
    pub const_max: f64,
    /// Shared bound of the point evaluation.
    pub err_sum_max: f64,
}

/// One stage of the network: an affine map, then a monotone activation.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_plan_stage {
    /// The stage's affine map.
    pub affine: bw_plan_affine,
    /// A BW_PLAN_* activation code.
    pub activation: u32,
    /// BW_PLAN_LEAKY_RELU: the slope; BW_PLAN_CLIP: the lower limit.
    pub activation_a: f64,
    /// BW_PLAN_CLIP: the upper limit.
    pub activation_b: f64,
}

/// One safety constraint.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_plan_constraint {
    /// A BW_PLAN_CONSTRAINT_* code.
    pub kind: u32,
    /// The state's or output's index (STATE, OUTPUT).
    pub index: usize,
    /// The lower limit (STATE, OUTPUT; may be −∞).
    pub lower: f64,
    /// The upper limit (STATE, OUTPUT; may be +∞).
    pub upper: f64,
    /// The row c (LINEAR: n entries).
    pub c: *const f64,
    /// Its length.
    pub c_len: usize,
    /// The threshold d (LINEAR).
    pub d: f64,
}

/// The verified monitor of one system as constants (`boundwatch export --format c`): the
/// nominal interval observer's step maps, the network, the boxes, the constraints.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_plan {
    /// BW_PLAN_ABI.
    pub abi: u32,
    /// The number of states n.
    pub states: usize,
    /// The number of outputs p.
    pub outputs: usize,
    /// The number of exogenous inputs m.
    pub inputs: usize,
    /// x[0]'s box, lower ends (n).
    pub x0_lower: *const f64,
    /// Its length.
    pub x0_lower_len: usize,
    /// x[0]'s box, upper ends (n).
    pub x0_upper: *const f64,
    /// Its length.
    pub x0_upper_len: usize,
    /// The input's bounds, lower ends (m).
    pub u_lower: *const f64,
    /// Its length.
    pub u_lower_len: usize,
    /// The input's bounds, upper ends (m).
    pub u_upper: *const f64,
    /// Its length.
    pub u_upper_len: usize,
    /// The measurement noise box, lower ends (p).
    pub v_lower: *const f64,
    /// Its length.
    pub v_lower_len: usize,
    /// The measurement noise box, upper ends (p).
    pub v_upper: *const f64,
    /// Its length.
    pub v_upper_len: usize,
    /// [Ao | L | W] over [x; y; h] plus the constant drive (n rows).
    pub step_map: bw_plan_affine,
    /// C over x (p rows, n columns).
    pub output_map: bw_plan_affine,
    /// A BW_PLAN_READS_* code.
    pub network_reads: u32,
    /// The network up to its final linear stage.
    pub network: *const bw_plan_stage,
    /// The number of stages.
    pub network_len: usize,
    /// Whether the state interval is refined with `direct_rows` (0 or 1).
    pub refine: u8,
    /// The rows of C that measure one state.
    pub direct_rows: *const bw_plan_direct_row,
    /// Their number.
    pub direct_rows_len: usize,
    /// The safety constraints, in the order of the verdicts.
    pub constraints: *const bw_plan_constraint,
    /// Their number.
    pub constraints_len: usize,
}

// SAFETY: a plan is read only (the header's contract: it does not change while used), so it
// may be shared between threads like the constants it points to
unsafe impl Sync for bw_plan {}
// SAFETY: as above
unsafe impl Sync for bw_plan_stage {}
// SAFETY: as above
unsafe impl Sync for bw_plan_constraint {}

/// A slice from a C array, checked: NULL only when empty, aligned, not longer than memory.
///
/// # Safety
/// A non-NULL `ptr` points to `len` initialised values that stay unchanged for `'a`.
pub(crate) unsafe fn checked_slice<'a, T>(at: &'static str, ptr: *const T, len: usize) -> Result<&'a [T], PlanError> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(PlanError::Plan { at, problem: "is NULL with a non-zero length" });
    }
    if !ptr.is_aligned() {
        return Err(PlanError::Plan { at, problem: "is not aligned for its type" });
    }
    if len.checked_mul(size_of::<T>()).is_none_or(|bytes| bytes > isize::MAX as usize) {
        return Err(PlanError::Plan { at, problem: "has a length beyond memory" });
    }
    // SAFETY: non-NULL, aligned, within isize::MAX bytes; valid for `len` values by the caller
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// A slice from a C array [`checked_slice`] accepted before.
///
/// # Safety
/// `checked_slice(ptr, len)` returned Ok for these values, and the array is unchanged.
#[inline]
pub(crate) unsafe fn trusted_slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 {
        &[]
    } else {
        // SAFETY: the caller's (checked once, unchanged since)
        unsafe { core::slice::from_raw_parts(ptr, len) }
    }
}

/// How a descriptor's arrays are read: checked, or as checked before.
#[derive(Clone, Copy)]
enum Read {
    Checked,
    Trusted,
}

impl Read {
    /// # Safety
    /// [`Read::Checked`]: as [`checked_slice`]; [`Read::Trusted`]: as [`trusted_slice`].
    #[inline]
    unsafe fn slice<'a, T>(self, at: &'static str, ptr: *const T, len: usize) -> Result<&'a [T], PlanError> {
        match self {
            // SAFETY: the caller's
            Read::Checked => unsafe { checked_slice(at, ptr, len) },
            // SAFETY: the caller's
            Read::Trusted => Ok(unsafe { trusted_slice(ptr, len) }),
        }
    }
}

/// The kernel's map from its descriptor.
///
/// # Safety
/// As [`Read::slice`] for every array of `d`.
#[inline]
unsafe fn affine<'a>(read: Read, at: &'static str, d: &'a bw_plan_affine) -> Result<AffineRef<'a>, PlanError> {
    // SAFETY (every call below): the caller's
    unsafe {
        let pairs: &[f64] = read.slice(at, d.pairs, d.pairs_len.saturating_mul(2))?;
        // 2·len doubles are len [f64; 2] (same alignment, twice the size)
        let pairs = core::slice::from_raw_parts(pairs.as_ptr().cast::<[f64; 2]>(), pairs.len() / 2);
        let panels: &[bw_plan_panel_column] = read.slice(at, d.panels, d.panels_len)?;
        // the same layout (asserted above)
        let panels = core::slice::from_raw_parts(panels.as_ptr().cast::<PanelColumn>(), panels.len());
        let layout = match d.layout {
            BW_PLAN_LAYOUT_ROWS => LayoutRef::Rows,
            BW_PLAN_LAYOUT_PANELS => LayoutRef::Panels,
            BW_PLAN_LAYOUT_SPARSE => LayoutRef::Sparse {
                starts: read.slice(at, d.starts, d.starts_len)?,
                index: read.slice(at, d.index, d.index_len)?,
            },
            BW_PLAN_LAYOUT_SELECT => {
                LayoutRef::Select { index: read.slice(at, d.index, d.index_len)?, in_order: d.in_order != 0 }
            }
            _ => return Err(PlanError::Plan { at, problem: "has an unknown layout code" }),
        };
        Ok(AffineRef {
            rows: d.rows,
            cols: d.cols,
            pairs,
            panels,
            layout,
            dense: read.slice(at, d.dense, d.dense_len)?,
            err_row: read.slice(at, d.err_row, d.err_row_len)?,
            err_precise: d.err_precise != 0,
            err: read.slice(at, d.err, d.err_len)?,
            bias: read.slice(at, d.bias, d.bias_len)?,
            bias_err: read.slice(at, d.bias_err, d.bias_err_len)?,
            allow: d.allow,
            has_error: d.has_error != 0,
            has_bias: d.has_bias != 0,
            row_const: read.slice(at, d.row_const, d.row_const_len)?,
            abs_row_max: d.abs_row_max,
            const_max: d.const_max,
            err_sum_max: d.err_sum_max,
        })
    }
}

fn activation(s: &bw_plan_stage) -> Result<Activation, PlanError> {
    Ok(match s.activation {
        BW_PLAN_LINEAR => Activation::Linear,
        BW_PLAN_RELU => Activation::Relu,
        BW_PLAN_TANH => Activation::Tanh,
        BW_PLAN_SIGMOID => Activation::Sigmoid,
        BW_PLAN_LEAKY_RELU if s.activation_a > 0.0 && s.activation_a.is_finite() => {
            Activation::LeakyRelu { slope: s.activation_a }
        }
        BW_PLAN_CLIP if s.activation_a <= s.activation_b => {
            Activation::Clip { lower: s.activation_a, upper: s.activation_b }
        }
        BW_PLAN_LEAKY_RELU | BW_PLAN_CLIP => {
            return Err(PlanError::Plan { at: "network", problem: "has an activation's parameter out of range" })
        }
        _ => return Err(PlanError::Plan { at: "network", problem: "has an unknown activation code" }),
    })
}

/// # Safety
/// As [`Read::slice`] for `c.c`.
#[inline]
unsafe fn constraint<'a>(read: Read, c: &'a bw_plan_constraint) -> Result<ConstraintRef<'a>, PlanError> {
    Ok(match c.kind {
        BW_PLAN_CONSTRAINT_STATE => ConstraintRef::State { state: c.index, lower: c.lower, upper: c.upper },
        BW_PLAN_CONSTRAINT_OUTPUT => ConstraintRef::Output { output: c.index, lower: c.lower, upper: c.upper },
        // SAFETY: the caller's
        BW_PLAN_CONSTRAINT_LINEAR => {
            ConstraintRef::Linear { c: unsafe { read.slice("constraints", c.c, c.c_len)? }, d: c.d }
        }
        _ => return Err(PlanError::Plan { at: "constraints", problem: "has an unknown kind code" }),
    })
}

/// A C plan's stages, read in place (each a checked descriptor).
#[derive(Debug, Clone, Copy)]
pub struct CStages<'a>(&'a [bw_plan_stage]);

impl StageList for CStages<'_> {
    #[inline]
    fn count(&self) -> usize {
        self.0.len()
    }

    #[inline]
    fn stage(&self, k: usize) -> StagePlan<'_> {
        let s = &self.0[k];
        // SAFETY: the stages were read by `checked` (the type is made only there and by
        // `trusted`, after it), and a plan does not change
        let affine = unsafe { affine(Read::Trusted, "network", &s.affine) };
        // (every code was accepted by `checked`: the fallbacks are never taken)
        StagePlan { affine: affine.unwrap_or(EMPTY), activation: activation(s).unwrap_or(Activation::Linear) }
    }

    #[inline]
    fn shape(&self, k: usize) -> (usize, usize) {
        (self.0[k].affine.rows, self.0[k].affine.cols)
    }

    #[inline]
    fn activation(&self, k: usize) -> Activation {
        activation(&self.0[k]).unwrap_or(Activation::Linear)
    }
}

/// A map of no rows and no columns (never used by a checked plan: see [`CStages::stage`]).
const EMPTY: AffineRef<'static> = AffineRef {
    rows: 0,
    cols: 0,
    pairs: &[],
    panels: &[],
    layout: LayoutRef::Rows,
    dense: &[],
    err_row: &[],
    err_precise: false,
    err: &[],
    bias: &[],
    bias_err: &[],
    allow: 0.0,
    has_error: false,
    has_bias: false,
    row_const: &[],
    abs_row_max: 0.0,
    const_max: 0.0,
    err_sum_max: 0.0,
};

/// A C plan's constraints, read in place.
#[derive(Debug, Clone, Copy)]
pub struct CConstraints<'a>(&'a [bw_plan_constraint]);

impl ConstraintList for CConstraints<'_> {
    #[inline]
    fn count(&self) -> usize {
        self.0.len()
    }

    #[inline]
    fn constraint(&self, k: usize) -> ConstraintRef<'_> {
        // SAFETY: as in CStages::stage
        let c = unsafe { constraint(Read::Trusted, &self.0[k]) };
        c.unwrap_or(ConstraintRef::Linear { c: &[], d: 0.0 })
    }
}

/// A C plan as the library's [`Plan`], borrowing its arrays.
pub type CPlan<'a> = Plan<'a, CStages<'a>, CConstraints<'a>>;

/// # Safety
/// As [`Read::slice`] for every array of `d`, its stages and constraints.
unsafe fn read_plan<'a>(read: Read, d: &'a bw_plan) -> Result<CPlan<'a>, PlanError> {
    let network_reads = match d.network_reads {
        BW_PLAN_READS_MEASUREMENT => NetworkRead::Measurement,
        BW_PLAN_READS_STATE => NetworkRead::State { with_noise: false },
        BW_PLAN_READS_STATE_WITH_NOISE => NetworkRead::State { with_noise: true },
        _ => return Err(PlanError::Plan { at: "network_reads", problem: "has an unknown code" }),
    };
    // SAFETY (every call below): the caller's
    unsafe {
        let stages = read.slice("network", d.network, d.network_len)?;
        let constraints = read.slice("constraints", d.constraints, d.constraints_len)?;
        if let Read::Checked = read {
            for s in stages {
                affine(read, "network", &s.affine)?;
                activation(s)?;
            }
            for c in constraints {
                constraint(read, c)?;
            }
        }
        let rows: &[bw_plan_direct_row] = read.slice("direct_rows", d.direct_rows, d.direct_rows_len)?;
        // the same layout (asserted above)
        let direct_rows = core::slice::from_raw_parts(rows.as_ptr().cast::<DirectRow>(), rows.len());
        Ok(Plan {
            states: d.states,
            outputs: d.outputs,
            inputs: d.inputs,
            x0_lower: read.slice("x0", d.x0_lower, d.x0_lower_len)?,
            x0_upper: read.slice("x0", d.x0_upper, d.x0_upper_len)?,
            u_lower: read.slice("u", d.u_lower, d.u_lower_len)?,
            u_upper: read.slice("u", d.u_upper, d.u_upper_len)?,
            v_lower: read.slice("v", d.v_lower, d.v_lower_len)?,
            v_upper: read.slice("v", d.v_upper, d.v_upper_len)?,
            step_map: affine(read, "step_map", &d.step_map)?,
            output_map: affine(read, "output_map", &d.output_map)?,
            network_reads,
            network: CStages(stages),
            refine: d.refine != 0,
            direct_rows,
            constraints: CConstraints(constraints),
        })
    }
}

/// The plan of a descriptor, checked in full: every array (NULL only when empty, aligned),
/// every code, then [`Plan::check`] (lengths, dimensions, indices, the values that follow from
/// the weights).
///
/// # Safety
/// Every non-NULL pointer of `d` (and of its stages and constraints) points to at least its
/// length of initialised values, unchanged for `'a`.
pub unsafe fn checked(d: &bw_plan) -> Result<CPlan<'_>, PlanError> {
    if d.abi != BW_PLAN_ABI {
        return Err(PlanError::Plan { at: "abi", problem: "is not this library's BW_PLAN_ABI" });
    }
    // SAFETY: the caller's
    let plan = unsafe { read_plan(Read::Checked, d)? };
    plan.check()?;
    Ok(plan)
}

/// The plan of a descriptor [`checked`] accepted before.
///
/// # Safety
/// `checked(d)` returned Ok, and neither `d` nor anything it points to changed since.
pub unsafe fn trusted(d: &bw_plan) -> CPlan<'_> {
    // SAFETY: the caller's; every code and array was accepted by `checked`
    match unsafe { read_plan(Read::Trusted, d) } {
        Ok(plan) => plan,
        // (the codes were checked: never taken)
        Err(_) => unreachable_plan(),
    }
}

#[cold]
fn unreachable_plan() -> ! {
    panic!("a checked plan changed")
}
