//! The outward-rounded kernel: sound affine maps and the rounding allowances every bound uses.
//!
//! Invariant: for every x with `lower ≤ x ≤ upper` and every exact weight matrix W with
//! |W − Ŵ| ≤ E (Ŵ the stored weights, E the stored error bound), [`SoundAffine::apply`]
//! returns `out_lower ≤ W x + b ≤ out_upper` for the *exact* real value of W x + b, although
//! it computes in f64: each dot product carries an a-priori rounding allowance
//! (Higham's γ_K bound, doubled) plus a tiny absolute term for underflow.
//!
//! Overflow: bounds may be infinite (a lower bound −∞, an upper bound +∞: that side is
//! unbounded), and no result is ever NaN. Inputs must be NaN-free intervals with a lower bound
//! below +∞ and an upper bound above −∞ (what every function here returns). A bound whose
//! computation overflows becomes ±∞ on its safe side; the fast evaluation detects this with
//! one test per row and evaluates only such rows again in a form that handles infinite
//! inputs (see [`SoundAffine::apply_with_offset`]).

use crate::check::all_finite;
use alloc::{vec, vec::Vec};

/// Unit roundoff of f64 (2⁻⁵³).
const UNIT: f64 = f64::EPSILON / 2.0;
/// Absolute allowance for underflow in a dot product (≫ K · 2⁻¹⁰⁷⁴ for any practical K).
const TINY: f64 = 1e-300;

/// A weight error bound above this (2⁻⁴⁰, far above an f64 fold's rounding, below a float32
/// network's) makes [`SoundAffine`] bound the error term entrywise.
const PRECISE_ERROR: f64 = 1.0 / 1_099_511_627_776.0;

/// Relative rounding allowance of a K-term floating-point dot product, generously doubled so
/// that the allowance's own computation is covered too.
#[inline]
pub fn dot_allowance(terms: usize) -> f64 {
    2.0 * (terms as f64 + 4.0) * UNIT
}

/// Whether the running CPU has 256-bit vectors (AVX2), detected once.
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[inline]
pub(crate) fn wide_vectors() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// Whether the target has 256-bit vectors (AVX2): without std, as the build is configured.
#[cfg(all(target_arch = "x86_64", not(feature = "std")))]
#[inline]
pub(crate) fn wide_vectors() -> bool {
    cfg!(target_feature = "avx2")
}

/// Defines methods that run their `#[inline(always)]` kernel method compiled for 256-bit
/// vectors (AVX2) when the CPU has them ([`wide_vectors`]), else for the baseline instruction
/// set. Rust never fuses or reorders floating-point operations, so both compilations perform
/// the same IEEE operations in the same order on every value and give bit-identical results
/// (the tests compare them); only the number of lanes per instruction differs. Everything the
/// kernel calls must be `#[inline(always)]` to be compiled with it. The two compilations are
/// functions of their own and the test that picks one is inlined into the caller: one call per
/// use.
macro_rules! vectorised {
    ($($(#[$attr:meta])* $vis:vis fn $name:ident(self: $self_ty:ty $(, $arg:ident: $arg_ty:ty)*) $(-> $ret:ty)? => $kernel:ident;)*) => {
        $crate::interval::vectorised! {
            $($(#[$attr])* $vis fn $name(self: $self_ty as $self_ty $(, $arg: $arg_ty)*) $(-> $ret)? => $kernel;)*
        }
    };
    // `self: T as U`: the method takes T, its two compilations U (the same type with its
    // lifetimes elided, as a nested function cannot name the impl's)
    ($($(#[$attr:meta])* $vis:vis fn $name:ident(self: $self_ty:ty as $inner_ty:ty $(, $arg:ident: $arg_ty:ty)*) $(-> $ret:ty)? => $kernel:ident;)*) => {
        $(
            $(#[$attr])*
            #[inline]
            $vis fn $name(self: $self_ty $(, $arg: $arg_ty)*) $(-> $ret)? {
                #[cfg(target_arch = "x86_64")]
                {
                    #[target_feature(enable = "avx2")]
                    #[inline(never)]
                    fn wide(this: $inner_ty $(, $arg: $arg_ty)*) $(-> $ret)? {
                        this.$kernel($($arg),*)
                    }
                    if $crate::interval::wide_vectors() {
                        // SAFETY: the running CPU supports AVX2, checked just above.
                        return unsafe { wide(self $(, $arg)*) };
                    }
                }
                #[inline(never)]
                fn narrow(this: $inner_ty $(, $arg: $arg_ty)*) $(-> $ret)? {
                    this.$kernel($($arg),*)
                }
                narrow(self $(, $arg)*)
            }
        )*
    };
}
pub(crate) use vectorised;

/// A lower bound of every real within `allow` (≥ 0) of the computed `value`, rounded down
/// beyond the underflow term. Never NaN: an infinite or NaN value or allowance carries no
/// information and gives −∞ (as does an overflow of the subtraction).
#[inline]
pub fn widen_down(value: f64, allow: f64) -> f64 {
    let w = value - allow - TINY;
    if w < f64::INFINITY {
        w.next_down()
    } else {
        f64::NEG_INFINITY
    }
}

/// An upper bound of every real within `allow` (≥ 0) of the computed `value`, rounded up
/// beyond the underflow term. Never NaN: an infinite or NaN value or allowance carries no
/// information and gives +∞.
#[inline]
pub fn widen_up(value: f64, allow: f64) -> f64 {
    let w = value + allow + TINY;
    if w > f64::NEG_INFINITY {
        w.next_up()
    } else {
        f64::INFINITY
    }
}

/// A number ≤ the exact a + b, for NaN-free a, b with a + b not NaN: the rounded sum s moved
/// down by |s|·2⁻⁵² + tiny, branch-free (a loop over it vectorises).
///
/// For a normal s, the exact sum lies within half a unit in the last place of s and
/// |s|·2⁻⁵² ≥ ulp(s), so s − ulp(s) (representable) is below it, and the subtraction, exact
/// value at most s − ulp(s), rounds to at most that; for a subnormal s the tiny term exceeds
/// every rounding error. An overflow to +∞ (an exact sum above MAX) gives ∞ − ∞, which the
/// final `min` turns into MAX, below the exact sum; −∞ stays −∞.
#[inline(always)]
pub fn sum_down(a: f64, b: f64) -> f64 {
    let s = a + b;
    (s - (s.abs() * f64::EPSILON + TINY)).min(f64::MAX)
}

/// A number ≥ the exact a + b (see [`sum_down`]; an overflow to −∞ gives MIN, +∞ stays).
#[inline(always)]
pub fn sum_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    (s + (s.abs() * f64::EPSILON + TINY)).max(f64::MIN)
}

/// max_i |x_i| (0 for an empty slice) for finite entries, in four independent lanes of
/// compare-and-select, so that the reduction vectorises instead of waiting on one chain. With
/// a NaN entry the result means nothing: callers test [`all_finite`](crate::check::all_finite) on
/// the same slice.
#[inline(always)]
pub(crate) fn max_abs(x: &[f64]) -> f64 {
    let larger = |a: f64, b: f64| if a > b { a } else { b };
    let mut lanes = [0.0f64; 4];
    let chunks = x.chunks_exact(4);
    for (lane, v) in lanes.iter_mut().zip(chunks.remainder()) {
        *lane = v.abs();
    }
    for chunk in chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane = larger(v.abs(), *lane);
        }
    }
    larger(larger(lanes[0], lanes[1]), larger(lanes[2], lanes[3]))
}

/// The products a_k b_k summed in L independent lanes (lane l takes k ≡ l mod L), so that the
/// chain of dependent additions is len / L long instead of len and the loop vectorises. The
/// caller adds the lanes; a dot product's rounding allowance ([`dot_allowance`]) holds for
/// any order of summation.
#[inline(always)]
fn lane_products<const L: usize>(a: &[f64], b: &[f64]) -> [f64; L] {
    let mut lanes = [0.0; L];
    let (a_chunks, b_chunks) = (a.chunks_exact(L), b.chunks_exact(L));
    for ((lane, x), y) in lanes.iter_mut().zip(a_chunks.remainder()).zip(b_chunks.remainder()) {
        *lane = x * y;
    }
    for (x, y) in a_chunks.zip(b_chunks) {
        for l in 0..L {
            lanes[l] += x[l] * y[l];
        }
    }
    lanes
}

/// Σ |x_i| in four lanes (see [`lane_products`]).
#[inline(always)]
fn sum_abs(x: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let chunks = x.chunks_exact(4);
    for (lane, v) in lanes.iter_mut().zip(chunks.remainder()) {
        *lane = v.abs();
    }
    for chunk in chunks {
        for l in 0..4 {
            lanes[l] += chunk[l].abs();
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// A midpoint m and a radius r of the interval (lower, upper), with [lower, upper] ⊆
/// [m − r, m + r] exactly (r rounded up; infinite for an unbounded interval).
pub fn midpoint_radius((lower, upper): (f64, f64)) -> (f64, f64) {
    let m = lower + 0.5 * (upper - lower);
    let r = (upper - m).max(m - lower);
    if m.is_finite() && r.is_finite() {
        (m, widen_up(r, 0.0))
    } else {
        (0.0, f64::INFINITY)
    }
}

/// A computed value and a bound on its error, made finite-valued: when either is not finite
/// (an overflow), the value is clamped to [−MAX, MAX] (NaN to 0) and the error bound becomes
/// +∞, which every exact value satisfies. Otherwise both are returned unchanged.
#[inline]
pub fn finite_with_error(value: f64, err: f64) -> (f64, f64) {
    if value.is_finite() && (0.0..f64::INFINITY).contains(&err) {
        (value, err)
    } else if value.is_nan() {
        (0.0, f64::INFINITY)
    } else {
        (value.clamp(f64::MIN, f64::MAX), f64::INFINITY)
    }
}

/// How the weights of a [`SoundAffine`] are stored; chosen by shape, invisible to callers.
#[derive(Debug, Clone, PartialEq)]
enum Layout {
    /// Row-major pairs (Ŵ_ij, |Ŵ_ij|) in `pairs`: one dot product per row with the input
    /// pairs (m_j, τ_j), summed in lanes (few rows).
    Rows,
    /// Panels of [`PANEL`] rows in `panels` (the last one padded with zero weights, whose rows
    /// are computed and ignored): panel b holds, column by column, the weights of rows
    /// PANEL·b … PANEL·b + PANEL − 1, so each panel's sums stay in registers over all columns.
    Panels,
    /// At most a quarter full: row i's non-zeros are `pairs[starts[i]..starts[i + 1]]` in columns
    /// `index[..]`. Zeros contribute nothing exactly.
    Sparse { starts: Vec<usize>, index: Vec<usize> },
    /// Exact weights and bias, and row i is input `index[i]` with weight 1 (an output map
    /// C = I, a selection): evaluated as sums rounded outward, without the midpoint-radius form.
    /// `in_order`: row i is input i.
    Select { index: Vec<usize>, in_order: bool },
}

/// Rows of a panel of [`LayoutRef::Panels`].
pub const PANEL: usize = 8;

/// Row count from which the panel layout is used for a dense map.
const PANEL_LAYOUT_ROWS: usize = 4;

/// One column of a panel: the PANEL rows' weights Ŵ and |Ŵ| (one cache line).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct PanelColumn {
    /// Ŵ of the panel's rows in this column.
    pub w: [f64; PANEL],
    /// |Ŵ| of the same entries.
    pub abs: [f64; PANEL],
}

impl Layout {
    /// The layout for row-major weights `w` (rows × cols) and the weights in it: a selection
    /// (exact, one weight 1 per row), sparse (at most a quarter full), panels (dense, from
    /// [`PANEL_LAYOUT_ROWS`] rows) or row-major pairs.
    fn build(rows: usize, cols: usize, w: &[f64], has_error: bool) -> (Layout, Vec<[f64; 2]>, Vec<PanelColumn>) {
        let select = (!has_error)
            .then(|| {
                (0..rows)
                    .map(|i| {
                        let mut picked = w[i * cols..(i + 1) * cols].iter().enumerate().filter(|(_, v)| **v != 0.0);
                        match (picked.next(), picked.next()) {
                            (Some((j, v)), None) if *v == 1.0 => Some(j),
                            _ => None,
                        }
                    })
                    .collect::<Option<Vec<usize>>>()
            })
            .flatten();
        let nonzeros = w.iter().filter(|v| **v != 0.0).count();
        let pair = |v: f64| [v, v.abs()];
        let (mut pairs, mut panels) = (Vec::new(), Vec::new());
        let layout = if let Some(index) = select {
            let in_order = index.iter().enumerate().all(|(i, &j)| i == j);
            Layout::Select { index, in_order }
        } else if 4 * nonzeros <= w.len() {
            let mut starts = vec![0];
            let mut index = Vec::with_capacity(nonzeros);
            for i in 0..rows {
                for j in 0..cols {
                    if w[i * cols + j] != 0.0 {
                        index.push(j);
                        pairs.push(pair(w[i * cols + j]));
                    }
                }
                starts.push(pairs.len());
            }
            Layout::Sparse { starts, index }
        } else if rows >= PANEL_LAYOUT_ROWS {
            for b in 0..rows.div_ceil(PANEL) {
                for j in 0..cols {
                    let mut column = PanelColumn { w: [0.0; PANEL], abs: [0.0; PANEL] };
                    for l in 0..PANEL.min(rows - b * PANEL) {
                        column.w[l] = w[(b * PANEL + l) * cols + j];
                        column.abs[l] = column.w[l].abs();
                    }
                    panels.push(column);
                }
            }
            Layout::Panels
        } else {
            pairs = w.iter().map(|&v| pair(v)).collect();
            Layout::Rows
        };
        (layout, pairs, panels)
    }
}

/// An affine map x ↦ W x + b (given row-major, stored in one of four layouts) prepared for
/// sound interval evaluation.
///
/// Evaluation is in midpoint-radius form: with [l, u] ⊆ [m − ρ, m + ρ], W x + b lies in
/// [W m + b − |W| ρ, W m + b + |W| ρ], which in exact arithmetic is the same box as
/// W⁺u − W⁻l etc. Two multiply-adds per weight, no branches. The panel and sparse layouts sum
/// a row's terms in the order j = 0, 1, … after the bias; the row-major one in lanes (its
/// rows are long and few); the rounding allowance holds for any order.
#[derive(Debug, Clone, PartialEq)]
pub struct SoundAffine {
    rows: usize,
    cols: usize,
    /// (Ŵ, |Ŵ|) for the row-major and sparse layouts.
    pairs: Vec<[f64; 2]>,
    /// The panels of [`Layout::Panels`], panel by panel, column by column.
    panels: Vec<PanelColumn>,
    layout: Layout,
    /// Ŵ row-major, for [`SoundAffine::abs_weights`].
    dense: Vec<f64>,
    /// Per row, max_j E_ij: a bound on the weights' own error (0 when exact).
    err_row: Vec<f64>,
    /// Whether the weights' error is large enough (above [`PRECISE_ERROR`], a float32
    /// network's) to be bounded entrywise, Σ_j E_ij (|m_j| + τ_j) per row, instead of by
    /// max_j E_ij · Σ_j (|m_j| + τ_j): one more product per call, much tighter when E varies.
    err_precise: bool,
    /// Elementwise error bound, kept for [`SoundAffine::abs_weights`].
    err: Vec<f64>,
    bias: Vec<f64>,
    /// Bound on |b_exact − b̂| (empty when the bias is exact).
    bias_err: Vec<f64>,
    /// Dot-product allowance for `cols + 2` terms.
    allow: f64,
    /// Whether any weight or bias error bound is non-zero.
    has_error: bool,
    /// Whether any bias is non-zero.
    has_bias: bool,
    /// Per row, the part of the radius that does not depend on the input:
    /// (g |b| + bias error)(1 + g) + tiny.
    row_const: Vec<f64>,
    /// For [`SoundAffine::apply_point`]: an upper bound on every row's Σ_j |Ŵ_ij|, on every
    /// row's g |b_i| + bias error, and on every row's Σ_j E_ij (all rows share one bound).
    abs_row_max: f64,
    const_max: f64,
    err_sum_max: f64,
    /// Scratch: the input box as pairs (midpoint m_j, inflated radius τ_j); centres and radii
    /// of the rows (padded to whole panels).
    mid_tau: Vec<[f64; 2]>,
    centre: Vec<f64>,
    radius: Vec<f64>,
}

/// The borrowed form ([`AffineRef`]) of a [`SoundAffine`]'s constant fields, by field so that
/// [`SoundAffine::parts`] can borrow the scratch buffers mutably beside it.
macro_rules! borrowed_map {
    ($map:expr) => {
        AffineRef {
            rows: $map.rows,
            cols: $map.cols,
            pairs: &$map.pairs,
            panels: &$map.panels,
            layout: $map.layout.borrowed(),
            dense: &$map.dense,
            err_row: &$map.err_row,
            err_precise: $map.err_precise,
            err: &$map.err,
            bias: &$map.bias,
            bias_err: &$map.bias_err,
            allow: $map.allow,
            has_error: $map.has_error,
            has_bias: $map.has_bias,
            row_const: &$map.row_const,
            abs_row_max: $map.abs_row_max,
            const_max: $map.const_max,
            err_sum_max: $map.err_sum_max,
        }
    };
}

impl SoundAffine {
    /// An affine map with exact row-major weights `w` (rows × cols) and exact bias.
    pub fn new(rows: usize, cols: usize, w: &[f64], bias: &[f64]) -> Self {
        Self::with_error(rows, cols, w, bias, &[], &[])
    }

    /// An affine map whose stored weights and bias are within `err` / `bias_err` of the
    /// exact ones (empty slices mean exact).
    pub fn with_error(rows: usize, cols: usize, w: &[f64], bias: &[f64], err: &[f64], bias_err: &[f64]) -> Self {
        debug_assert_eq!(w.len(), rows * cols);
        debug_assert_eq!(bias.len(), rows);
        let err_row =
            (0..rows)
                .map(|i| {
                    if err.is_empty() {
                        0.0
                    } else {
                        err[i * cols..(i + 1) * cols].iter().cloned().fold(0.0, f64::max)
                    }
                })
                .collect();
        let has_error = err.iter().chain(bias_err).any(|e| *e != 0.0);
        let err_precise = err.iter().any(|e| *e > PRECISE_ERROR);
        let (layout, pairs, panels) = Layout::build(rows, cols, w, has_error);
        let padded = rows.div_ceil(PANEL) * PANEL;
        let g = dot_allowance(cols + 2);
        SoundAffine {
            rows,
            cols,
            pairs,
            panels,
            layout,
            dense: w.to_vec(),
            err_row,
            err_precise,
            err: err.to_vec(),
            bias: bias.iter().copied().chain(core::iter::repeat(0.0)).take(padded).collect(),
            bias_err: bias_err.to_vec(),
            allow: g,
            abs_row_max: (0..rows)
                .map(|i| w[i * cols..(i + 1) * cols].iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
                * (1.0 + dot_allowance(cols)),
            const_max: (0..rows)
                .map(|i| g * bias[i].abs() + bias_err.get(i).copied().unwrap_or(0.0))
                .fold(0.0, f64::max)
                * (1.0 + dot_allowance(2)),
            err_sum_max: if err.is_empty() {
                0.0
            } else {
                (0..rows).map(|i| err[i * cols..(i + 1) * cols].iter().sum::<f64>()).fold(0.0, f64::max)
                    * (1.0 + dot_allowance(cols))
            },
            has_error,
            has_bias: bias.iter().any(|b| *b != 0.0),
            row_const: (0..rows)
                .map(|i| (g * bias[i].abs() + bias_err.get(i).copied().unwrap_or(0.0)) * (1.0 + g) + TINY)
                .collect(),
            mid_tau: vec![[0.0; 2]; cols],
            centre: vec![0.0; padded],
            radius: vec![0.0; padded],
        }
    }

    /// Output dimension.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Input dimension.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Sound enclosure of { W x + b : lower ≤ x ≤ upper }. Allocation-free.
    ///
    /// Slices must have lengths `cols` (inputs) and `rows` (outputs).
    #[inline]
    pub fn apply(&mut self, lower: &[f64], upper: &[f64], out_lower: &mut [f64], out_upper: &mut [f64]) {
        self.apply_with_offset(lower, upper, None, out_lower, out_upper)
    }

    /// The map's constant data and its scratch buffers, borrowed apart (the data every
    /// evaluation reads, and the buffers it writes).
    #[inline]
    pub fn parts(&mut self) -> (AffineRef<'_>, AffineScratch<'_>) {
        let scratch = AffineScratch { mid_tau: &mut self.mid_tau, centre: &mut self.centre, radius: &mut self.radius };
        (borrowed_map!(self), scratch)
    }

    /// The map's constant data, borrowed ([`SoundAffine::parts`] without the scratch).
    #[inline]
    pub fn view(&self) -> AffineRef<'_> {
        borrowed_map!(self)
    }

    vectorised! {
        /// [`AffineRef::apply_with_offset`] of this map with its own scratch: the sound enclosure of
        /// { W x + b + o : x ∈ [lower, upper], o ∈ [offset.0, offset.1] }. Allocation-free.
        ///
        /// The dispatch passes the map itself, not its borrowed form: the kernel reads the
        /// fields it needs from the map, and nothing is copied per call.
        pub fn apply_with_offset(
            self: &mut SoundAffine,
            lower: &[f64],
            upper: &[f64],
            offset: Option<(&[f64], &[f64])>,
            out_lower: &mut [f64],
            out_upper: &mut [f64]
        ) => apply_with_offset_kernel;
    }

    /// [`SoundAffine::apply_with_offset`], compiled twice by [`vectorised`]: the borrowed form's
    /// kernel on this map's parts (the same operations, so the same bits).
    #[inline(always)]
    fn apply_with_offset_kernel(
        &mut self,
        lower: &[f64],
        upper: &[f64],
        offset: Option<(&[f64], &[f64])>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
    ) {
        let (map, mut scratch) = self.parts();
        map.apply_with_offset_kernel(&mut scratch, lower, upper, offset, out_lower, out_upper)
    }

    /// W x + b at a point ([`AffineRef::apply_point`]): writes the computed value to `out` and
    /// returns a bound on its distance from the exact one, x within `e` of an exact input.
    #[inline]
    pub fn apply_point(&self, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        let bound = self.apply_point_finite(x, e, out);
        if all_finite(&x[..self.cols]) {
            bound
        } else {
            f64::INFINITY
        }
    }

    vectorised! {
        /// [`AffineRef::apply_point_finite`] of this map (dispatched on the map itself, as
        /// [`SoundAffine::apply_with_offset`]).
        pub(crate) fn apply_point_finite(self: &SoundAffine, x: &[f64], e: f64, out: &mut [f64]) -> f64 => apply_point_kernel;
    }

    /// [`SoundAffine::apply_point_finite`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn apply_point_kernel(&self, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        self.view().apply_point_kernel(x, e, out)
    }

    /// |Ŵ| + E, row-major: the width gain of this map (width out ≤ |W| · width in + rounding).
    pub fn abs_weights(&self) -> Vec<f64> {
        (0..self.rows * self.cols).map(|k| self.dense[k].abs() + self.err.get(k).copied().unwrap_or(0.0)).collect()
    }
}

/// How the weights of an [`AffineRef`] are stored (the borrowed form of the layout a
/// [`SoundAffine`] picks by shape).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LayoutRef<'a> {
    /// Row-major pairs (Ŵ_ij, |Ŵ_ij|) in `pairs`.
    Rows,
    /// Panels of [`PANEL`] rows in `panels`, column by column, the last one padded with zero
    /// weights.
    Panels,
    /// Row i's non-zeros are `pairs[starts[i]..starts[i + 1]]`, in columns `index[..]`.
    Sparse {
        /// rows + 1 offsets into `pairs`, non-decreasing, from 0.
        starts: &'a [usize],
        /// The column of each stored pair (below `cols`).
        index: &'a [usize],
    },
    /// Row i is input `index[i]` with the exact weight 1 (`in_order`: row i is input i).
    Select {
        /// One column per row (below `cols`).
        index: &'a [usize],
        /// Whether `index[i] == i` for every row.
        in_order: bool,
    },
}

impl Layout {
    fn borrowed(&self) -> LayoutRef<'_> {
        match self {
            Layout::Rows => LayoutRef::Rows,
            Layout::Panels => LayoutRef::Panels,
            Layout::Sparse { starts, index } => LayoutRef::Sparse { starts, index },
            Layout::Select { index, in_order } => LayoutRef::Select { index, in_order: *in_order },
        }
    }
}

/// The constant data of a sound affine map, borrowed: what [`SoundAffine`] stores, as slices,
/// so that the same evaluation runs on a map built at run time and on one stored as constant
/// arrays (an exported plan, [`crate::plan`]). Every field is what [`SoundAffine::with_error`]
/// computes from the weights; [`AffineRef::check`] tests the shapes (not the values, whose
/// soundness rests on having been computed by it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AffineRef<'a> {
    /// Output dimension.
    pub rows: usize,
    /// Input dimension.
    pub cols: usize,
    /// (Ŵ, |Ŵ|) for the row-major and sparse layouts (empty otherwise).
    pub pairs: &'a [[f64; 2]],
    /// The panels of [`LayoutRef::Panels`] (empty otherwise).
    pub panels: &'a [PanelColumn],
    /// The layout.
    pub layout: LayoutRef<'a>,
    /// Ŵ row-major (rows × cols).
    pub dense: &'a [f64],
    /// Per row, max_j E_ij.
    pub err_row: &'a [f64],
    /// Whether the weights' error is bounded entrywise.
    pub err_precise: bool,
    /// Elementwise weight error bound (rows × cols, or empty: exact).
    pub err: &'a [f64],
    /// The bias, padded with zeros to whole panels.
    pub bias: &'a [f64],
    /// Bound on the bias error (rows, or empty: exact).
    pub bias_err: &'a [f64],
    /// [`dot_allowance`]`(cols + 2)`.
    pub allow: f64,
    /// Whether any weight or bias error bound is non-zero.
    pub has_error: bool,
    /// Whether any bias is non-zero.
    pub has_bias: bool,
    /// Per row, the input-independent part of the radius.
    pub row_const: &'a [f64],
    /// Shared bounds of the point evaluation (see [`SoundAffine`]).
    pub abs_row_max: f64,
    /// See [`AffineRef::abs_row_max`].
    pub const_max: f64,
    /// See [`AffineRef::abs_row_max`].
    pub err_sum_max: f64,
}

/// The buffers an evaluation of an [`AffineRef`] writes: at least `cols` pairs and
/// [`AffineRef::padded_rows`] centres and radii.
#[derive(Debug)]
pub struct AffineScratch<'s> {
    /// The input box as (midpoint, inflated radius).
    pub mid_tau: &'s mut [[f64; 2]],
    /// The rows' centres.
    pub centre: &'s mut [f64],
    /// The rows' radii.
    pub radius: &'s mut [f64],
}

impl<'a> AffineRef<'a> {
    /// The rows padded to whole panels: the length of the bias and of the scratch's centres
    /// and radii.
    pub const fn padded_rows(&self) -> usize {
        self.rows.div_ceil(PANEL) * PANEL
    }

    /// Whether the slices have the lengths the layout needs and every stored index lies in
    /// range, so that no evaluation reads past a slice, and whether the values that follow
    /// from the weights do (the allowance, the stored |Ŵ| and the layout's copies of Ŵ, the
    /// flags); otherwise the first problem. The error bounds themselves are taken as given.
    pub fn check(&self) -> Result<(), &'static str> {
        let (rows, cols) = (self.rows, self.cols);
        let size = rows.checked_mul(cols).ok_or("rows × cols overflows")?;
        if self.dense.len() != size {
            return Err("dense weights are not rows × cols");
        }
        if !(self.err.is_empty() || self.err.len() == size) {
            return Err("weight errors are neither empty nor rows × cols");
        }
        if self.err_precise && self.err.is_empty() {
            return Err("entrywise weight errors without weight errors");
        }
        if !(self.bias_err.is_empty() || self.bias_err.len() == rows) {
            return Err("bias errors are neither empty nor one per row");
        }
        if self.bias.len() != self.padded_rows() {
            return Err("the bias is not padded to whole panels");
        }
        if self.err_row.len() != rows || self.row_const.len() != rows {
            return Err("row constants are not one per row");
        }
        match self.layout {
            LayoutRef::Rows => {
                if self.pairs.len() != size {
                    return Err("row-major pairs are not rows × cols");
                }
            }
            LayoutRef::Panels => {
                if self.panels.len() != rows.div_ceil(PANEL) * cols {
                    return Err("panels are not whole panels × cols");
                }
            }
            LayoutRef::Sparse { starts, index } => {
                if starts.len() != rows + 1 || starts[0] != 0 || index.len() != self.pairs.len() {
                    return Err("sparse offsets do not match the rows and pairs");
                }
                if starts.windows(2).any(|w| w[0] > w[1]) || starts[rows] != self.pairs.len() {
                    return Err("sparse offsets are not non-decreasing up to the pairs");
                }
                if index.iter().any(|&j| j >= cols) {
                    return Err("a sparse column lies outside the inputs");
                }
            }
            LayoutRef::Select { index, in_order } => {
                if index.len() != rows || index.iter().any(|&j| j >= cols) {
                    return Err("a selection's columns are not one per row inside the inputs");
                }
                if in_order && index.iter().enumerate().any(|(i, &j)| i != j) {
                    return Err("a selection in order picks another column");
                }
                if self.has_error || (0..rows).any(|i| self.dense[i * cols + index[i]] != 1.0) {
                    return Err("a selection's weights are not exact ones");
                }
            }
        }
        self.check_values()
    }

    /// The value checks of [`AffineRef::check`], for a map whose shapes passed.
    fn check_values(&self) -> Result<(), &'static str> {
        let (rows, cols) = (self.rows, self.cols);
        if self.allow.to_bits() != dot_allowance(cols + 2).to_bits() {
            return Err("the rounding allowance is not the kernel's");
        }
        let has_error = self.err.iter().chain(self.bias_err).any(|e| *e != 0.0);
        if self.has_error != has_error || self.has_bias != self.bias.iter().any(|b| *b != 0.0) {
            return Err("the error or bias flag does not match the stored values");
        }
        if self.err_precise != self.err.iter().any(|e| *e > PRECISE_ERROR) {
            return Err("the entrywise error flag does not match the stored errors");
        }
        if self.bias[rows..].iter().any(|b| *b != 0.0) {
            return Err("the bias's padding is not zero");
        }
        if self.pairs.iter().any(|[w, a]| a.to_bits() != w.abs().to_bits()) {
            return Err("a stored |Ŵ| is not the weight's magnitude");
        }
        match self.layout {
            LayoutRef::Rows => {
                if self.pairs.iter().zip(self.dense).any(|([w, _], d)| w.to_bits() != d.to_bits()) {
                    return Err("the row-major pairs are not the dense weights");
                }
            }
            LayoutRef::Panels => {
                for (k, column) in self.panels.iter().enumerate() {
                    let (b, j) = (k / cols, k % cols);
                    for l in 0..PANEL {
                        let i = b * PANEL + l;
                        let w = if i < rows { self.dense[i * cols + j] } else { 0.0 };
                        if column.w[l].to_bits() != w.to_bits() || column.abs[l].to_bits() != w.abs().to_bits() {
                            return Err("a panel is not the dense weights");
                        }
                    }
                }
            }
            LayoutRef::Sparse { starts, index } => {
                for i in 0..rows {
                    let stored = starts[i]..starts[i + 1];
                    let row = &self.dense[i * cols..(i + 1) * cols];
                    if row.iter().filter(|v| **v != 0.0).count() != stored.len()
                        || stored.clone().any(|k| self.pairs[k][0].to_bits() != row[index[k]].to_bits())
                    {
                        return Err("the sparse pairs are not the dense weights' non-zeros");
                    }
                }
            }
            LayoutRef::Select { .. } => {}
        }
        Ok(())
    }

    /// Whether `scratch` is large enough for this map.
    pub fn fits(&self, scratch: &AffineScratch<'_>) -> bool {
        scratch.mid_tau.len() >= self.cols
            && scratch.centre.len() >= self.padded_rows()
            && scratch.radius.len() >= self.padded_rows()
    }

    vectorised! {
        /// Sound enclosure of { W x + b + o : x ∈ [lower, upper], o ∈ [offset.0, offset.1] }:
        /// [`SoundAffine::apply`] with an interval added to every output, without spending an
        /// identity block of weights on it. Allocation-free, branch-free in the inner loops.
        ///
        /// Rounding: with g = [`dot_allowance`]`(cols + 2)` (at least 12 units of roundoff),
        /// every non-negative quantity rounded a few times is inflated by (1 + g), which covers
        /// those roundings; the centre's error, at most g(|b| + |o| + Σ|w||m|), is carried in the
        /// radius through τ = ρ + g|m|; the final c ∓ R is covered by adding g|c| to R.
        pub fn apply_with_offset(
            self: &AffineRef<'a> as &AffineRef<'_>,
            scratch: &mut AffineScratch<'_>,
            lower: &[f64],
            upper: &[f64],
            offset: Option<(&[f64], &[f64])>,
            out_lower: &mut [f64],
            out_upper: &mut [f64]
        ) => apply_with_offset_kernel;
    }

    /// [`AffineRef::apply_with_offset`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn apply_with_offset_kernel(
        &self,
        scratch: &mut AffineScratch<'_>,
        lower: &[f64],
        upper: &[f64],
        offset: Option<(&[f64], &[f64])>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
    ) {
        let cols = self.cols;
        let (lower, upper) = (&lower[..cols], &upper[..cols]);
        if let LayoutRef::Select { index, in_order } = self.layout {
            return self.apply_selection(index, in_order, lower, upper, offset, out_lower, out_upper);
        }
        let spread = self.input_midpoints(&mut scratch.mid_tau[..cols], lower, upper);
        self.accumulate(scratch);
        let rows = self.rows;
        let g = self.allow;
        let inflate = 1.0 + g;
        let (centre, radius) = (&mut scratch.centre[..rows], &mut scratch.radius[..rows]);
        if let Some((ol, ou)) = offset {
            let (ol, ou) = (&ol[..rows], &ou[..rows]);
            for i in 0..rows {
                let m = ol[i] + 0.5 * (ou[i] - ol[i]);
                centre[i] += m;
                radius[i] += ((ou[i] - m).max(m - ol[i]) + g * m.abs()) * inflate;
            }
        }
        if self.err_precise {
            // the entrywise error term into the radius (all terms ≥ 0: the computed sum is
            // within γ_cols of the exact one, covered by the factor)
            let up = 1.0 + dot_allowance(cols + 1);
            let mid_tau = &scratch.mid_tau[..cols];
            for (i, row) in self.err.chunks_exact(cols).take(rows).enumerate() {
                let e: f64 = row.iter().zip(mid_tau).map(|(e, [m, t])| e * (m.abs() + t)).sum();
                radius[i] += e * up;
            }
        }
        let spread = if self.err_precise { 0.0 } else { spread };
        let (row_const, err_row) = (&self.row_const[..rows], &self.err_row[..rows]);
        let (out_lower, out_upper) = (&mut out_lower[..rows], &mut out_upper[..rows]);
        // an overflow anywhere in a row's computation reaches its bounds as ±∞ or NaN (no
        // operation above drops an infinity or a NaN), so a row whose width is finite is sound
        let mut finite = true;
        for i in 0..rows {
            let r = (radius[i] * inflate + g * centre[i].abs() + err_row[i] * spread) * inflate + row_const[i];
            let (lo, hi) = (centre[i] - r, centre[i] + r);
            out_lower[i] = lo;
            out_upper[i] = hi;
            finite &= hi - lo < f64::INFINITY;
        }
        if !finite {
            // a copy of the map for the out-of-line call, made only here: the kernel's own map
            // (often built from a SoundAffine's fields) then never needs to exist in memory
            let map = *self;
            map.endpoint_rows(lower, upper, offset, out_lower, out_upper);
        }
    }

    /// [`AffineRef::apply_with_offset`] for a selection: x_j + b_i (+ o_i), each sum rounded
    /// outward ([`sum_down`], [`sum_up`]; a zero bias adds nothing and is not rounded). An
    /// infinite input stays infinite on its side; with NaN-free inputs no sum is NaN.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn apply_selection(
        &self,
        index: &[usize],
        in_order: bool,
        lower: &[f64],
        upper: &[f64],
        offset: Option<(&[f64], &[f64])>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
    ) {
        let rows = self.rows;
        debug_assert!(offset.is_none_or(|(ol, ou)| ol.len() >= rows && ou.len() >= rows));
        let (out_lower, out_upper) = (&mut out_lower[..rows], &mut out_upper[..rows]);
        if let (true, false, Some((ol, ou))) = (in_order, self.has_bias, offset) {
            // x + o (an output map y = x + v): the same sums in one pass
            let outs = out_lower.iter_mut().zip(out_upper.iter_mut());
            for ((lo, hi), ((l, u), (a, b))) in outs.zip(lower.iter().zip(upper).zip(ol.iter().zip(ou))) {
                (*lo, *hi) = (sum_down(*l, *a), sum_up(*u, *b));
            }
            return;
        }
        for ((lo, hi), &j) in out_lower.iter_mut().zip(out_upper.iter_mut()).zip(index) {
            (*lo, *hi) = (lower[j], upper[j]);
        }
        if self.has_bias {
            for ((lo, hi), &b) in out_lower.iter_mut().zip(out_upper.iter_mut()).zip(self.bias) {
                let (down, up) = (sum_down(*lo, b), sum_up(*hi, b));
                (*lo, *hi) = if b != 0.0 { (down, up) } else { (*lo, *hi) };
            }
        }
        if let Some((ol, ou)) = offset {
            for ((lo, hi), (a, b)) in out_lower.iter_mut().zip(out_upper.iter_mut()).zip(ol.iter().zip(ou)) {
                (*lo, *hi) = (sum_down(*lo, *a), sum_up(*hi, *b));
            }
        }
    }

    /// The input box in midpoint-radius form: pairs (m_j, τ_j) with [l_j, u_j] ⊆ [m_j − τ_j,
    /// m_j + τ_j] exactly (ρ ≥ max(u − m, m − l), and g|m| covers the centre's rounding).
    /// Returns Σ_j (|m_j| + τ_j) ≥ Σ_j max(|l_j|, |u_j|), the factor of the weights' own error
    /// (0 without one).
    #[inline(always)]
    fn input_midpoints(&self, mid_tau: &mut [[f64; 2]], lower: &[f64], upper: &[f64]) -> f64 {
        let g = self.allow;
        let inflate = 1.0 + g;
        for ((mt, &l), &u) in mid_tau.iter_mut().zip(lower).zip(upper) {
            let m = l + 0.5 * (u - l);
            let rho = (u - m).max(m - l) * inflate;
            *mt = [m, (rho + g * m.abs()) * inflate + TINY];
        }
        if self.has_error {
            // τ ≥ 0, so Σ (|m| + τ) is the sum of the pairs' magnitudes
            sum_abs(mid_tau.as_flattened()) * inflate
        } else {
            0.0
        }
    }

    /// centre = Ŵ m + b̂ and radius = |Ŵ| τ, computed (their rounding is covered by the caller's
    /// allowance), in the dense, panel or sparse layout; a selection is evaluated by
    /// [`AffineRef::apply_selection`] instead and never reaches here.
    #[inline(always)]
    fn accumulate(&self, scratch: &mut AffineScratch<'_>) {
        let (rows, cols) = (self.rows, self.cols);
        let mid_tau = &scratch.mid_tau[..cols];
        let (centre, radius) = (&mut scratch.centre[..], &mut scratch.radius[..]);
        match self.layout {
            LayoutRef::Rows => {
                // the flattened pairs (Ŵ_ij, |Ŵ_ij|) times (m_j, τ_j) in eight lanes: the even
                // lanes hold centre terms, the odd ones radius terms
                let mid_tau = mid_tau.as_flattened();
                for (i, row) in self.pairs.chunks_exact(cols).take(rows).enumerate() {
                    let l = lane_products::<8>(row.as_flattened(), mid_tau);
                    centre[i] = self.bias[i] + ((l[0] + l[2]) + (l[4] + l[6]));
                    radius[i] = (l[1] + l[3]) + (l[5] + l[7]);
                }
            }
            LayoutRef::Panels => {
                let blocks = self.panels.chunks_exact(cols);
                let outs = centre.chunks_exact_mut(PANEL).zip(radius.chunks_exact_mut(PANEL));
                let bias = self.bias.chunks_exact(PANEL);
                for ((panel, (c_out, r_out)), b) in blocks.zip(outs).zip(bias) {
                    let mut c = [0.0; PANEL];
                    c.copy_from_slice(b);
                    let mut r = [0.0; PANEL];
                    for (column, [m, t]) in panel.iter().zip(mid_tau) {
                        for l in 0..PANEL {
                            c[l] += column.w[l] * m;
                            r[l] += column.abs[l] * t;
                        }
                    }
                    c_out.copy_from_slice(&c);
                    r_out.copy_from_slice(&r);
                }
            }
            LayoutRef::Sparse { starts, index } => {
                for i in 0..rows {
                    let (s, e) = (starts[i], starts[i + 1]);
                    let (mut c, mut r) = (self.bias[i], 0.0);
                    for ([w, a], &j) in self.pairs[s..e].iter().zip(&index[s..e]) {
                        let [m, t] = mid_tau[j];
                        c += w * m;
                        r += a * t;
                    }
                    centre[i] = c;
                    radius[i] = r;
                }
            }
            LayoutRef::Select { .. } => unreachable!("a selection is evaluated by apply_selection"),
        }
    }

    /// The rows of [`AffineRef::apply_with_offset`] whose midpoint-radius bounds are not
    /// finite (NaN, ±∞, or a width that overflows), evaluated again in endpoint form:
    /// lower_i = Σ_j (Ŵ_ij x̲_j if Ŵ_ij > 0, Ŵ_ij x̄_j if Ŵ_ij < 0) + b̂_i + o̲_i
    /// − Σ_j E_ij max(|x̲_j|, |x̄_j|) − bias error, upper likewise. Zero weights and zero
    /// factors contribute nothing (exactly), so an infinite input only reaches the rows that
    /// use it, and only on the side it bounds. Rounding: the K = 2 cols + 3 computed terms t̂
    /// are summed with error ≤ γ_K Σ|t̂|, covered by [`dot_allowance`]`(K)` times the computed
    /// Σ|t̂| (1 + g); an infinite term or magnitude gives ±∞ on its side through
    /// [`widen_down`] / [`widen_up`], never NaN.
    #[cold]
    #[inline(never)]
    fn endpoint_rows(
        &self,
        lower: &[f64],
        upper: &[f64],
        offset: Option<(&[f64], &[f64])>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
    ) {
        let (rows, cols) = (self.rows, self.cols);
        let g = dot_allowance(2 * cols + 3);
        for i in 0..rows {
            if out_upper[i] - out_lower[i] < f64::INFINITY {
                continue;
            }
            let (mut lo, mut hi) = (self.bias[i], self.bias[i]);
            let (mut lo_mag, mut hi_mag) = (lo.abs(), hi.abs());
            let mut err = self.bias_err.get(i).copied().unwrap_or(0.0);
            if let Some((ol, ou)) = offset {
                lo += ol[i];
                hi += ou[i];
                lo_mag += ol[i].abs();
                hi_mag += ou[i].abs();
            }
            for j in 0..cols {
                let w = self.dense[i * cols + j];
                let (l, u) = (lower[j], upper[j]);
                let (a, b) = if w > 0.0 {
                    (w * l, w * u)
                } else if w < 0.0 {
                    (w * u, w * l)
                } else {
                    (0.0, 0.0)
                };
                lo += a;
                hi += b;
                lo_mag += a.abs();
                hi_mag += b.abs();
                let e = self.err.get(i * cols + j).copied().unwrap_or(0.0);
                let size = l.abs().max(u.abs());
                if e > 0.0 && size > 0.0 {
                    err += e * size;
                }
            }
            lo -= err;
            hi += err;
            out_lower[i] = widen_down(lo, g * (lo_mag + err) * (1.0 + g));
            out_upper[i] = widen_up(hi, g * (hi_mag + err) * (1.0 + g));
        }
    }

    /// W x + b at a point: `x` is within `e` (in every entry) of an exact input z. Writes the
    /// computed W x + b to `out` and returns a bound on |W z + b − out_i| for every row, W and
    /// b the exact weights. One dot product per row; allocation-free. The bound is +∞ (never
    /// NaN) when anything overflows or an input or `e` is not finite.
    ///
    /// Rounding: the computed dot product is within g (Σ|Ŵ_ij||x_j| + |b_i|) of its exact value
    /// and Σ|Ŵ_ij||x_j| ≤ (Σ_j |Ŵ_ij|) max|x|; the input error adds Σ|Ŵ_ij| e, the weights' error
    /// Σ E_ij (max|x| + e). Each row's sums are bounded by the shared maxima, and the bound's own
    /// computation is covered by two factors (1 + g) and the underflow term.
    pub fn apply_point(&self, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        let bound = self.apply_point_finite(x, e, out);
        if all_finite(&x[..self.cols]) {
            bound
        } else {
            f64::INFINITY
        }
    }

    vectorised! {
        /// [`AffineRef::apply_point`] for an `x` that is finite or an `e` that is +∞ (as
        /// every stage of a network evaluated at a finite point has): then the same bound,
        /// without testing x.
        pub fn apply_point_finite(self: &AffineRef<'a> as &AffineRef<'_>, x: &[f64], e: f64, out: &mut [f64]) -> f64 => apply_point_kernel;
    }

    /// [`AffineRef::apply_point_finite`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn apply_point_kernel(&self, x: &[f64], e: f64, out: &mut [f64]) -> f64 {
        let (rows, cols) = (self.rows, self.cols);
        let (x, out) = (&x[..cols], &mut out[..rows]);
        match self.layout {
            LayoutRef::Rows => {
                for (i, (o, row)) in out.iter_mut().zip(self.dense.chunks_exact(cols)).enumerate() {
                    let l = lane_products::<4>(row, x);
                    *o = self.bias[i] + ((l[0] + l[1]) + (l[2] + l[3]));
                }
            }
            LayoutRef::Panels => {
                // whole panels as one store each, then the last one's real rows
                let (whole, last) = out.split_at_mut(rows / PANEL * PANEL);
                for (b, o) in whole.chunks_exact_mut(PANEL).enumerate() {
                    o.copy_from_slice(&self.panel_at_point(b, x));
                }
                if !last.is_empty() {
                    last.copy_from_slice(&self.panel_at_point(rows / PANEL, x)[..last.len()]);
                }
            }
            LayoutRef::Sparse { starts, index } => {
                for (i, o) in out.iter_mut().enumerate() {
                    let (s, e) = (starts[i], starts[i + 1]);
                    let mut c = self.bias[i];
                    for ([w, _], &j) in self.pairs[s..e].iter().zip(&index[s..e]) {
                        c += w * x[j];
                    }
                    *o = c;
                }
            }
            LayoutRef::Select { index, .. } => {
                for ((o, &j), b) in out.iter_mut().zip(index).zip(self.bias) {
                    *o = b + x[j];
                }
            }
        }
        // (size means something only for a finite x: the caller's condition)
        let size = max_abs(x);
        let g = self.allow;
        // g · (Σ|Ŵ| · max|x|), not (g · Σ|Ŵ|) · max|x|: with subnormal weights the latter
        // underflows to 0 before the large input scales it back up
        let bound =
            g * (self.abs_row_max * size) + self.const_max + self.abs_row_max * e + self.err_sum_max * (size + e);
        let bound = bound * (1.0 + g) * (1.0 + g) + TINY;
        // an overflow, or an input or e that is not finite, leaves no bound
        if all_finite(out) && size + bound < f64::INFINITY {
            bound
        } else {
            f64::INFINITY
        }
    }

    /// Panel b's rows of Ŵ x + b̂ (the padding rows included), summed in the order j = 0, 1, ….
    #[inline(always)]
    fn panel_at_point(&self, b: usize, x: &[f64]) -> [f64; PANEL] {
        let cols = self.cols;
        let mut c = [0.0; PANEL];
        c.copy_from_slice(&self.bias[b * PANEL..(b + 1) * PANEL]);
        for (column, xj) in self.panels[b * cols..(b + 1) * cols].iter().zip(x) {
            for l in 0..PANEL {
                c[l] += column.w[l] * xj;
            }
        }
        c
    }
}

/// Row-major product of `a` (r × m) and `b` (m × c) with an elementwise bound on the rounding
/// error of the computed product, given error bounds `ea`, `eb` on the factors (empty: exact).
///
/// Returns (product, error bound): |A_exact B_exact − P̂| ≤ E, with P̂ finite and E never NaN
/// (an entry that overflows is clamped with the error bound +∞, see [`finite_with_error`]).
pub fn product_with_error(
    a: &[f64],
    ea: &[f64],
    b: &[f64],
    eb: &[f64],
    r: usize,
    m: usize,
    c: usize,
) -> (Vec<f64>, Vec<f64>) {
    let allow = dot_allowance(m);
    let at = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(0.0);
    let mut prod = vec![0.0; r * c];
    let mut err = vec![0.0; r * c];
    for i in 0..r {
        for j in 0..c {
            let (mut s, mut mag, mut e) = (0.0, 0.0, 0.0);
            for k in 0..m {
                let (x, y) = (a[i * m + k], b[k * c + j]);
                let (ex, ey) = (at(ea, i * m + k), at(eb, k * c + j));
                s += x * y;
                mag += (x * y).abs();
                e += x.abs() * ey + ex * y.abs() + ex * ey;
            }
            (prod[i * c + j], err[i * c + j]) = finite_with_error(s, widen_up(allow * mag + e * (1.0 + allow), 0.0));
        }
    }
    (prod, err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encloses_exact_value_of_badly_rounded_sum() {
        // 0.1 + 0.2 − 0.3 is not 0 in f64; the exact value with these f64 inputs is tiny and
        // positive; the enclosure must contain it.
        let mut map = SoundAffine::new(1, 3, &[1.0, 1.0, -1.0], &[0.0]);
        let x = [0.1, 0.2, 0.3];
        let (mut lo, mut hi) = ([0.0], [0.0]);
        map.apply(&x, &x, &mut lo, &mut hi);
        assert!(lo[0] < 0.0 && hi[0] > 0.0, "[{}, {}]", lo[0], hi[0]);
        assert!(hi[0] - lo[0] < 1e-13);
    }

    #[test]
    fn sparse_and_dense_layouts_agree() {
        // a quarter full: the sparse layout; the same map with one more non-zero: dense
        let w = [0.0, 2.0, 0.0, 0.0, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.5, 0.0];
        let mut dense_w = w;
        dense_w[2] = 1e-300;
        let bias = [1.0, 0.0, -1.0, 0.25];
        let mut sparse = SoundAffine::new(4, 4, &w, &bias);
        let mut dense = SoundAffine::new(4, 4, &dense_w, &bias);
        assert!(matches!(sparse.layout, Layout::Sparse { .. }));
        assert!(matches!(dense.layout, Layout::Panels));
        let (lo, hi) = ([-1.0, 0.5, 2.0, 1.0], [1.0, 0.75, 2.5, 1.5]);
        let exact = [(2.0, 2.5), (-1.5, 1.5), (2.0, 3.5), (1.25, 1.5)];
        for map in [&mut sparse, &mut dense] {
            let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
            map.apply(&lo, &hi, &mut a, &mut b);
            for i in 0..4 {
                assert!(a[i] <= exact[i].0 && b[i] >= exact[i].1, "row {i}: [{}, {}]", a[i], b[i]);
                assert!(b[i] - a[i] < exact[i].1 - exact[i].0 + 1e-13, "row {i}: [{}, {}]", a[i], b[i]);
            }
        }
    }

    /// A point input that is not finite leaves no bound, even in a column no row reads.
    #[test]
    fn a_point_input_that_is_not_finite_gives_no_bound() {
        let map = SoundAffine::new(2, 3, &[1.5, 0.0, 0.0, 0.0, 0.0, 0.0], &[0.3, 0.0]);
        assert!(matches!(map.layout, Layout::Sparse { .. }));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut out = [0.0; 2];
            let bound = map.apply_point(&[2f64.powi(53), bad, 0.5], 0.0, &mut out);
            assert_eq!(bound, f64::INFINITY, "input {bad}: {out:?} ± {bound:e}");
        }
    }

    #[test]
    fn a_selection_is_evaluated_as_outward_rounded_sums() {
        // C = I with a bias and an offset: sums of the picked input, rounded outward
        let mut select = SoundAffine::new(2, 2, &[1.0, 0.0, 0.0, 1.0], &[0.1, 0.0]);
        assert!(matches!(select.layout, Layout::Select { .. }));
        let (lo, hi) = ([0.2, -1.0], [0.3, 1.0]);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        select.apply_with_offset(&lo, &hi, Some((&[-0.001, -0.001], &[0.001, 0.001])), &mut a, &mut b);
        assert!(a[0] < 0.299 && b[0] > 0.401 && b[0] - a[0] < 0.202 + 1e-15);
        assert!(a[1] <= -1.001 && b[1] >= 1.001 && b[1] - a[1] < 2.002 + 1e-15);
        let mut out = [0.0; 2];
        let e = select.apply_point(&[0.2, 0.5], 0.0, &mut out);
        assert!(out == [0.2 + 0.1, 0.5] && e > 0.0 && e < 1e-14, "{out:?} ± {e:e}");
        // row i is input i without a bias (y = x + v): its one-pass form gives the bits of the
        // general form, here of the swapped selection over the swapped input
        let mut in_order = SoundAffine::new(2, 2, &[1.0, 0.0, 0.0, 1.0], &[0.0, 0.0]);
        let mut swapped = SoundAffine::new(2, 2, &[0.0, 1.0, 1.0, 0.0], &[0.0, 0.0]);
        assert!(matches!(in_order.layout, Layout::Select { in_order: true, .. }));
        assert!(matches!(swapped.layout, Layout::Select { in_order: false, .. }));
        let offset = ([-0.001, -3e-17], [0.001, 1e300]);
        let (mut c, mut d) = ([0.0; 2], [0.0; 2]);
        in_order.apply_with_offset(&lo, &hi, Some((&offset.0, &offset.1)), &mut a, &mut b);
        swapped.apply_with_offset(&[lo[1], lo[0]], &[hi[1], hi[0]], Some((&offset.0, &offset.1)), &mut c, &mut d);
        assert!(same_bits(&a, &c) && same_bits(&b, &d), "{a:?} {b:?} against {c:?} {d:?}");
        assert!(a[0] < 0.2 - 0.001 && b[0] > 0.3 + 0.001 && a[1] < -1.0 && b[1] >= 1e300);
        // an inexact weight, or a weight other than 1, is not a selection
        assert!(!matches!(SoundAffine::new(1, 2, &[2.0, 0.0], &[0.0]).layout, Layout::Select { .. }));
        let inexact = SoundAffine::with_error(1, 2, &[1.0, 0.0], &[0.0], &[1e-17, 0.0], &[]);
        assert!(!matches!(inexact.layout, Layout::Select { .. }));
    }

    use dashu_int::IBig;
    use proptest::prelude::*;

    /// Exact values as integers times 2⁻²¹⁴⁸ (every f64 and every product of two is one).
    const SHIFT: i64 = 2148;

    /// v = m · 2^q exactly.
    fn binary(v: f64) -> (IBig, i64) {
        assert!(v.is_finite());
        let bits = v.to_bits();
        let exp_bits = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, q) = if exp_bits == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp_bits - 1075) };
        let m = IBig::from(m);
        (if bits >> 63 == 1 { -m } else { m }, q)
    }

    fn exact(v: f64) -> IBig {
        let (m, q) = binary(v);
        m << (q + SHIFT) as usize
    }

    fn product(a: f64, b: f64) -> IBig {
        let ((ma, qa), (mb, qb)) = (binary(a), binary(b));
        (ma * mb) << (qa + qb + SHIFT) as usize
    }

    /// lower ≤ value exactly, for a possibly infinite bound.
    fn below(lower: f64, value: &IBig) -> bool {
        lower == f64::NEG_INFINITY || (lower.is_finite() && exact(lower) <= *value)
    }

    fn above(upper: f64, value: &IBig) -> bool {
        upper == f64::INFINITY || (upper.is_finite() && exact(upper) >= *value)
    }

    /// The same floating-point values, bit for bit.
    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// A value of one of the classes that break naive interval arithmetic: ordinary, near
    /// ±MAX, subnormal, zero.
    fn edge_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            -10.0f64..10.0,
            (0.5f64..1.0, any::<bool>()).prop_map(|(u, neg)| if neg { -u * f64::MAX } else { u * f64::MAX }),
            (1u64..(1 << 52), any::<bool>()).prop_map(|(m, neg)| if neg {
                -f64::from_bits(m)
            } else {
                f64::from_bits(m)
            }),
            Just(0.0),
            Just(f64::MAX),
            Just(f64::MIN),
        ]
    }

    /// An interval of edge values, sometimes with an infinite side, and a point in it (finite).
    fn edge_interval() -> impl Strategy<Value = (f64, f64, f64)> {
        (edge_value(), edge_value(), 0u8..6, 0.0f64..=1.0).prop_map(|(a, b, unbounded, t)| {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            // a point of [lo, hi]: an end, or between them (computed without overflow)
            let point = match unbounded % 3 {
                0 => lo,
                1 => hi,
                _ => (lo * (1.0 - t) + hi * t).clamp(lo, hi),
            };
            let lo = if unbounded == 4 { f64::NEG_INFINITY } else { lo };
            let hi = if unbounded == 5 { f64::INFINITY } else { hi };
            (lo, hi, point)
        })
    }

    /// Weights of one of the kernel's layouts: dense (row-major or panels), sparse, a
    /// selection; up to 12 columns, so that the lanes and the panels see whole chunks too.
    fn weights() -> impl Strategy<Value = (usize, usize, Vec<f64>, Vec<f64>)> {
        (1usize..10, 1usize..13, 0u8..4).prop_flat_map(|(rows, cols, kind)| {
            let w = proptest::collection::vec(
                prop_oneof![3 => -2.0f64..2.0, 1 => Just(0.0), 1 => edge_value(), 1 => Just(1.0)],
                rows * cols,
            );
            let b = proptest::collection::vec(prop_oneof![-1.0f64..1.0, edge_value()], rows);
            (Just(rows), Just(cols), w, b, Just(kind)).prop_map(|(rows, cols, mut w, mut b, kind)| {
                if kind == 0 {
                    // a selection: row i picks input i mod cols with weight 1, no bias
                    w.iter_mut().for_each(|v| *v = 0.0);
                    for i in 0..rows {
                        w[i * cols + i % cols] = 1.0;
                    }
                    b.iter_mut().for_each(|v| *v = 0.0);
                }
                (rows, cols, w, b)
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Inputs and offsets near ±MAX, subnormal or unbounded: the bounds are never NaN and
        /// contain the exact W x + b + o for a point of the box (exact rational arithmetic).
        #[test]
        fn bounds_are_sound_and_never_nan_at_the_edges(
            (rows, cols, w, b) in weights(),
            inputs in proptest::collection::vec(edge_interval(), 12),
            offsets in proptest::collection::vec(edge_interval(), 10),
            with_offset in any::<bool>(),
            weight_error in prop_oneof![Just(0.0), 0.0f64..1e-3, Just(f64::INFINITY)],
        ) {
            let err = vec![weight_error; rows * cols];
            let mut map = if weight_error == 0.0 {
                SoundAffine::new(rows, cols, &w, &b)
            } else {
                SoundAffine::with_error(rows, cols, &w, &b, &err, &[])
            };
            let (lower, upper): (Vec<f64>, Vec<f64>) = inputs[..cols].iter().map(|i| (i.0, i.1)).unzip();
            let (ol, ou): (Vec<f64>, Vec<f64>) = offsets[..rows].iter().map(|i| (i.0, i.1)).unzip();
            let (mut lo, mut hi) = (vec![0.0; rows], vec![0.0; rows]);
            let offset = with_offset.then_some((&ol[..], &ou[..]));
            map.apply_with_offset(&lower, &upper, offset, &mut lo, &mut hi);
            // the baseline compilation of the kernel gives the same bits as the dispatched one
            let (mut base_lo, mut base_hi) = (vec![0.0; rows], vec![0.0; rows]);
            map.clone().apply_with_offset_kernel(&lower, &upper, offset, &mut base_lo, &mut base_hi);
            prop_assert!(same_bits(&lo, &base_lo) && same_bits(&hi, &base_hi), "{:?} vs {:?}", (&lo, &hi), (&base_lo, &base_hi));
            for i in 0..rows {
                prop_assert!(!lo[i].is_nan() && !hi[i].is_nan(), "row {}: [{}, {}]", i, lo[i], hi[i]);
                prop_assert!(lo[i] < f64::INFINITY && hi[i] > f64::NEG_INFINITY, "row {}: [{}, {}]", i, lo[i], hi[i]);
                let mut value = exact(b[i]);
                for j in 0..cols {
                    value += product(w[i * cols + j], inputs[j].2);
                }
                if with_offset {
                    value += exact(offsets[i].2);
                }
                prop_assert!(below(lo[i], &value) && above(hi[i], &value), "row {}: [{:e}, {:e}] misses the exact value", i, lo[i], hi[i]);
            }
            // the point evaluation: a bound that holds exactly, or +∞
            let x: Vec<f64> = inputs[..cols].iter().map(|i| i.2).collect();
            let mut out = vec![0.0; rows];
            let bound = map.apply_point(&x, 0.0, &mut out);
            prop_assert!(!bound.is_nan());
            let mut base_out = vec![0.0; rows];
            let base_bound = map.apply_point_kernel(&x, 0.0, &mut base_out);
            prop_assert!(same_bits(&out, &base_out) && bound.to_bits() == base_bound.to_bits());
            if bound < f64::INFINITY {
                for i in 0..rows {
                    let mut value = exact(b[i]);
                    for j in 0..cols {
                        value += product(w[i * cols + j], x[j]);
                    }
                    let d = exact(out[i]) - value;
                    prop_assert!(d <= exact(bound) && -d <= exact(bound), "row {}: point value {:e} ± {:e}", i, out[i], bound);
                }
            }
        }

        /// The outward-rounded sums hold exactly, overflowing or not, and are never NaN; the
        /// reductions over a slice agree with their plain definitions.
        #[test]
        fn directed_sums_and_reductions_hold_exactly(
            a in edge_value(),
            b in edge_value(),
            unbounded in 0u8..4,
            xs in proptest::collection::vec(edge_value(), 0..11),
        ) {
            let (down, up) = (sum_down(a, b), sum_up(a, b));
            let value = exact(a) + exact(b);
            prop_assert!(!down.is_nan() && !up.is_nan() && below(down, &value) && above(up, &value), "{a:e} + {b:e}: [{down:e}, {up:e}]");
            prop_assert!(down < f64::INFINITY && up > f64::NEG_INFINITY);
            // an unbounded end stays unbounded on its side
            if unbounded == 1 {
                prop_assert!(sum_down(f64::NEG_INFINITY, b) == f64::NEG_INFINITY);
            } else if unbounded == 2 {
                prop_assert!(sum_up(a, f64::INFINITY) == f64::INFINITY);
            }
            let plain = xs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            prop_assert_eq!(max_abs(&xs), plain);
            prop_assert!(all_finite(&xs));
            let mut with_inf = xs.clone();
            with_inf.push(if unbounded % 2 == 0 { f64::INFINITY } else { f64::NAN });
            prop_assert!(!all_finite(&with_inf));
            let sum: f64 = xs.iter().map(|v| v.abs()).sum();
            let lanes = sum_abs(&xs);
            prop_assert!(lanes == sum || (lanes - sum).abs() <= dot_allowance(xs.len()) * sum, "{lanes:e} vs {sum:e}");
        }

        /// A subnormal weight times an input near −MAX/2: the point bound covers the product's
        /// rounding (a regression: g · Σ|Ŵ| underflowed before it was scaled by max|x|).
        #[test]
        fn point_bound_survives_subnormal_weights(scale in 0.5f64..1.0) {
            let (w, b, x) = (2.4e-322, 5e-324, -f64::MAX * scale);
            let map = SoundAffine::new(1, 1, &[w], &[b]);
            let mut out = [0.0];
            let bound = map.apply_point(&[x], 0.0, &mut out);
            let d = exact(out[0]) - (exact(b) + product(w, x));
            prop_assert!(bound < f64::INFINITY);
            prop_assert!(d <= exact(bound) && -d <= exact(bound), "{:e} ± {:e}", out[0], bound);
        }

        /// Products of factors near ±MAX: finite entries, error bounds that are never NaN and
        /// hold exactly.
        #[test]
        fn products_stay_finite_with_sound_errors(
            a in proptest::collection::vec(edge_value(), 6),
            b in proptest::collection::vec(edge_value(), 6),
        ) {
            let (p, e) = product_with_error(&a, &[], &b, &[], 2, 3, 2);
            for i in 0..2 {
                for j in 0..2 {
                    let k = i * 2 + j;
                    prop_assert!(p[k].is_finite() && !e[k].is_nan() && e[k] >= 0.0, "{} ± {}", p[k], e[k]);
                    if e[k] < f64::INFINITY {
                        let mut value = exact(0.0);
                        for m in 0..3 {
                            value += product(a[i * 3 + m], b[m * 2 + j]);
                        }
                        let d = exact(p[k]) - value;
                        prop_assert!(d <= exact(e[k]) && -d <= exact(e[k]), "{} ± {}", p[k], e[k]);
                    }
                }
            }
        }
    }

    /// Issue 12's minimal case at the kernel: x ↦ 0.9 x over [−1e308, 1e308] (the width
    /// overflows) stays finite and sound; an unbounded input reaches only the rows that use it.
    #[test]
    fn overflowing_widths_give_finite_or_infinite_bounds_never_nan() {
        let mut map = SoundAffine::new(1, 1, &[0.9], &[0.0]);
        let (mut lo, mut hi) = ([0.0], [0.0]);
        map.apply(&[-1e308], &[1e308], &mut lo, &mut hi);
        assert!(lo[0] <= -0.9e308 && lo[0] > -0.90001e308 && hi[0] >= 0.9e308 && hi[0] < 0.90001e308, "{lo:?} {hi:?}");
        map.apply_with_offset(&[-1e308], &[1e308], Some((&[-0.01], &[0.01])), &mut lo, &mut hi);
        assert!(lo[0].is_finite() && hi[0].is_finite() && lo[0] <= -0.9e308 && hi[0] >= 0.9e308);
        // dense rows: x1 unbounded above enters row 0 only, with a positive weight
        let mut dense = SoundAffine::new(2, 2, &[1.0, 2.0, 3.0, 0.0], &[0.0, 0.0]);
        let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
        dense.apply(&[-1.0, 0.0], &[1.0, f64::INFINITY], &mut lo, &mut hi);
        assert!(lo[0] <= -1.0 && lo[0] > -1.001 && hi[0] == f64::INFINITY, "{lo:?} {hi:?}");
        assert!(lo[1] <= -3.0 && lo[1] > -3.001 && hi[1] >= 3.0 && hi[1] < 3.001, "{lo:?} {hi:?}");
        // a negative weight turns an upper infinity into a lower one
        let mut neg = SoundAffine::new(1, 2, &[-1.0, 0.5], &[0.0]);
        neg.apply(&[0.0, 0.0], &[f64::INFINITY, 1.0], &mut lo[..1], &mut hi[..1]);
        assert!(lo[0] == f64::NEG_INFINITY && hi[0] >= 0.5 && hi[0] < 0.501, "{lo:?} {hi:?}");
        // a selection adds without NaN; an overflowing sum steps to the largest finite value
        let mut select = SoundAffine::new(1, 1, &[1.0], &[0.0]);
        select.apply_with_offset(
            &[f64::MAX],
            &[f64::INFINITY],
            Some((&[f64::MAX], &[f64::MAX])),
            &mut lo[..1],
            &mut hi[..1],
        );
        assert!(lo[0] == f64::MAX && hi[0] == f64::INFINITY);
        // an overflowing folded product: finite value, unbounded error
        let (p, e) = product_with_error(&[1e300], &[], &[1e300], &[], 1, 1, 1);
        assert!(p[0] == f64::MAX && e[0] == f64::INFINITY);
        assert_eq!(widen_down(f64::NAN, 0.0), f64::NEG_INFINITY);
        assert_eq!(widen_up(f64::NAN, 0.0), f64::INFINITY);
        assert_eq!(widen_down(f64::INFINITY, 1.0), f64::NEG_INFINITY);
        assert!(widen_up(f64::MIN, 0.0) > f64::MIN && widen_down(f64::MAX, 0.0) < f64::MAX);
    }

    /// Every layout a map is built in passes the borrowed form's check, and the borrowed
    /// evaluation is the map's, bit for bit; a changed allowance, weight copy or flag fails it.
    #[test]
    fn borrowed_maps_check_and_evaluate_as_their_owners() {
        let sparse = [0.0, 2.0, 0.0, 0.0, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.5, 0.0];
        let mut dense = sparse;
        dense[2] = 1e-300;
        let maps = [
            SoundAffine::new(4, 4, &sparse, &[1.0, 0.0, -1.0, 0.25]),
            SoundAffine::with_error(4, 4, &dense, &[1.0, 0.0, -1.0, 0.25], &[1e-3; 16], &[]),
            SoundAffine::new(2, 2, &[1.0, 0.0, 0.0, 1.0], &[0.0, 0.5]),
            SoundAffine::new(2, 3, &[0.5, -1.0, 2.0, 0.25, 0.0, 1.0], &[0.1, 0.0]),
        ];
        let kinds: Vec<_> = maps.iter().map(|m| std::mem::discriminant(&m.layout)).collect();
        assert!(kinds.iter().enumerate().all(|(i, k)| !kinds[..i].contains(k)), "four layouts");
        for mut map in maps {
            let view = map.view();
            assert_eq!(view.check(), Ok(()));
            let (cols, rows) = (map.cols(), map.rows());
            let (lo, hi) = (vec![-0.5; cols], vec![0.75; cols]);
            let (mut a, mut b) = (vec![0.0; rows], vec![0.0; rows]);
            map.apply_with_offset(&lo, &hi, None, &mut a, &mut b);
            let (mut mid_tau, mut centre, mut radius) = (vec![[0.0; 2]; cols], vec![0.0; 8], vec![0.0; 8]);
            let mut scratch = AffineScratch { mid_tau: &mut mid_tau, centre: &mut centre, radius: &mut radius };
            let view = map.view();
            assert!(view.fits(&scratch));
            let (mut c, mut d) = (vec![0.0; rows], vec![0.0; rows]);
            view.apply_with_offset(&mut scratch, &lo, &hi, None, &mut c, &mut d);
            assert!(same_bits(&a, &c) && same_bits(&b, &d));
            let mut changed = view;
            changed.allow *= 2.0;
            assert_eq!(changed.check(), Err("the rounding allowance is not the kernel's"));
            let mut changed = view;
            changed.has_bias = !changed.has_bias;
            assert!(changed.check().is_err());
            let mut changed = view;
            changed.rows += 1;
            assert!(changed.check().is_err());
        }
        // a weight copy that differs from the dense weights
        let map = SoundAffine::new(1, 2, &[0.5, -1.0], &[0.0]);
        let pairs = [[0.5, 0.5], [-1.0, 2.0]];
        let changed = AffineRef { pairs: &pairs, ..map.view() };
        assert_eq!(changed.check(), Err("a stored |Ŵ| is not the weight's magnitude"));
    }

    #[test]
    fn weight_error_widens() {
        let mut exact = SoundAffine::new(1, 1, &[2.0], &[0.0]);
        let mut inexact = SoundAffine::with_error(1, 1, &[2.0], &[0.0], &[0.5], &[]);
        let (mut lo, mut hi) = ([0.0], [0.0]);
        exact.apply(&[1.0], &[1.0], &mut lo, &mut hi);
        assert!(lo[0] <= 2.0 && hi[0] >= 2.0 && hi[0] - lo[0] < 1e-13);
        inexact.apply(&[1.0], &[1.0], &mut lo, &mut hi);
        assert!(lo[0] <= 1.5 && hi[0] >= 2.5);
    }
}
