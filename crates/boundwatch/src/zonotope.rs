//! Zonotopes ⟨c, G⟩ ⊕ box(r) with a fixed generator budget, sound in floating point
//! (docs/method.md §9.2).
//!
//! The set is Z = {c + G ξ + diag(r) η : ‖ξ‖∞ ≤ 1, ‖η‖∞ ≤ 1}: a centre c (n), a generator
//! matrix G (n × count, column-major, in a buffer allocated once) and a box part r ≥ 0 (the
//! *error box*) that collects the a-priori rounding bounds of every operation, the boxes added
//! to the set and the generators removed by the order reduction. A linear map maps the box
//! part as a box (|Â| r, row-wise); a strip first turns the box entries on its support into
//! diagonal generators ([`Zonotope::flush_error_box`] turns all of them), so that the strip can
//! narrow them.
//!
//! Invariant (soundness): every operation returns a set that contains the exact image (in real
//! arithmetic) of the set it started from, for every matrix within the stated error radius:
//! each computed product and sum carries Higham's a-priori bound γ_K (doubled, as in
//! [`crate::interval`]), and those bounds are added to the error box. Nothing allocates after
//! [`Zonotope::new`].
//!
//! Order reduction is Girard's (2005): the generators with the smallest ‖g‖₁ − ‖g‖∞ are
//! replaced by the box of their absolute values. That score is what replacing g by its box
//! adds to the set's extent beyond g itself: a generator along an axis is boxed for free, and
//! the long oblique generators that carry the correlations between states (the ones memory
//! and strips build) are kept. Combastel's ‖g‖₂ ordering would instead box short oblique
//! generators and keep long axis-aligned ones, which are no better than the box.

use crate::check::{InputError, Result};
use crate::interval::{dot_allowance, sum_down, sum_up, vectorised, widen_up};
use alloc::{format, vec, vec::Vec};

/// A zonotope with an error box and a fixed generator budget; see the module documentation.
#[derive(Debug, Clone)]
pub struct Zonotope {
    n: usize,
    /// Generator columns kept by [`Zonotope::reduce`] plus the n of the error box.
    budget: usize,
    /// Columns the buffer holds (the budget plus the room added between reductions).
    capacity: usize,
    centre: Vec<f64>,
    /// Column-major: generator k is `generators[k * n..(k + 1) * n]`; `count` are in use.
    generators: Vec<f64>,
    count: usize,
    /// The error box radii r ≥ 0.
    error_box: Vec<f64>,
    // work buffers
    work: Vec<f64>,
    row_abs: Vec<f64>,
    per_column: Vec<f64>,
    lambda: Vec<f64>,
    abs_h: Vec<f64>,
    /// (breakpoint, weight) pairs of a row in the strip's λ choice (capacity + 1); the
    /// factors' ranges of the narrowing.
    breakpoints: Vec<(f64, f64)>,
    /// (1 / ŝ_k, |ŝ_k|) of the strip's active columns, in their order.
    inverse: Vec<(f64, f64)>,
    /// The columns a strip acts on (hᵀg ≠ 0) and the non-zero entries of its h.
    active: Vec<usize>,
    h_index: Vec<usize>,
    /// The columns whose factors a strip narrows.
    narrowed: Vec<usize>,
    /// (score, column) of the columns a reduction keeps, in increasing order.
    ranked: Vec<(f64, usize)>,
    /// Whether a strip first narrows the factors (see [`Zonotope::set_factor_narrowing`]).
    narrowing: bool,
}

/// A square matrix Â with an error radius ΔA, for [`Zonotope::linear_map`]: Â is stored by rows
/// as its non-zero entries (a sampled plant's A is often sparse), ΔA densely (None when zero).
#[derive(Debug, Clone)]
pub struct LinearMap {
    n: usize,
    /// Row i's entries are `entries[row_start[i]..row_start[i + 1]]`, (row, column, value).
    row_start: Vec<usize>,
    entries: Vec<(usize, usize, f64)>,
    error: Option<Vec<f64>>,
    /// For n ≤ [`DENSE_MAX`]: Â by columns, each padded with zeros to `padded` rows (column j
    /// at `j * padded`), so that a generator's image is a few whole-vector passes; empty
    /// otherwise.
    dense: Vec<f64>,
    padded: usize,
}

/// The largest dimension whose linear map runs on dense columns ([`LinearMap`]): the columns
/// of a generator's image then fit in a few vector registers.
const DENSE_MAX: usize = 16;

impl LinearMap {
    /// Â (n × n, row-major) and ΔA (row-major, or empty: exact). The caller checks the
    /// lengths (n², and n² or 0) and that the entries are finite.
    pub fn new(n: usize, a: &[f64], a_error: &[f64]) -> LinearMap {
        let mut row_start = Vec::with_capacity(n + 1);
        let mut entries = Vec::new();
        for i in 0..n {
            row_start.push(entries.len());
            for j in 0..n {
                if a[i * n + j] != 0.0 {
                    entries.push((i, j, a[i * n + j]));
                }
            }
        }
        row_start.push(entries.len());
        let error = a_error.iter().any(|e| *e != 0.0).then(|| a_error.to_vec());
        let (mut dense, padded) = (Vec::new(), n.div_ceil(4) * 4);
        if n <= DENSE_MAX {
            dense = vec![0.0; n * padded];
            for &(i, j, a) in &entries {
                dense[j * padded + i] = a;
            }
        }
        LinearMap { n, row_start, entries, error, dense, padded }
    }

    /// Replaces Â and ΔA by `a` and `a_error` (n × n row-major each, same n: the caller
    /// checks, entries finite), in place. Every entry of Â is stored, zeros too (a zero entry
    /// adds exactly 0), so that the map's size never changes: allocation-free when the map
    /// was built from a matrix without zeros and a non-zero error radius, and so is a clone.
    pub fn assign(&mut self, a: &[f64], a_error: &[f64]) {
        let n = self.n;
        self.entries.clear();
        for i in 0..n {
            self.row_start[i] = self.entries.len();
            for j in 0..n {
                self.entries.push((i, j, a[i * n + j]));
            }
        }
        self.row_start[n] = self.entries.len();
        if !self.dense.is_empty() {
            // the dense columns are the map the step applies: every entry rewritten (the
            // padding rows stay 0)
            let padded = self.padded;
            for i in 0..n {
                for j in 0..n {
                    self.dense[j * padded + i] = a[i * n + j];
                }
            }
        }
        match &mut self.error {
            Some(error) => error.copy_from_slice(a_error),
            None => self.error = Some(a_error.to_vec()),
        }
    }

    /// The dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    fn row(&self, i: usize) -> &[(usize, usize, f64)] {
        &self.entries[self.row_start[i]..self.row_start[i + 1]]
    }
}

/// Â G column by column into `dst` (`dense`: Â by columns padded to P rows, P ≥ n), and
/// Σ_k |G_jk| added into `row_abs`: each entry Σ_j Â_ij g_j summed in increasing j from 0.
/// N = n (the columns' length fixed at compile time), or 0 for any n.
#[inline(always)]
fn dense_images<const P: usize, const N: usize>(
    dense: &[f64],
    src_all: &[f64],
    dst_all: &mut [f64],
    row_abs: &mut [f64],
) {
    let n = if N == 0 { row_abs.len() } else { N };
    let row_abs = &mut row_abs[..n];
    for (src, dst) in src_all.chunks_exact(n).zip(dst_all.chunks_exact_mut(n)) {
        let mut image = [0.0f64; P];
        for (&g, column) in src.iter().zip(dense.chunks_exact(P)) {
            if g == 0.0 {
                // (a zero entry adds exact zeros: the sum starts at +0 and is never −0)
                continue;
            }
            for (v, &a) in image.iter_mut().zip(column) {
                *v += a * g;
            }
        }
        for (d, v) in dst.iter_mut().zip(&image) {
            *d = *v;
        }
        for (acc, g) in row_abs.iter_mut().zip(src) {
            *acc += g.abs();
        }
    }
}

/// acc\[i\] += Σ_k |G_ik| over the columns of `columns` (column-major, n rows), in column
/// order. N = n, or 0 for any n.
#[inline(always)]
fn add_abs_columns_fixed<const N: usize>(n: usize, columns: &[f64], acc: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    let acc = &mut acc[..n];
    for col in columns.chunks_exact(n) {
        for (a, g) in acc.iter_mut().zip(col) {
            *a += g.abs();
        }
    }
}

/// Column `from` of `columns` (column-major, n rows) copied to column `to` < `from`. N = n,
/// or 0 for any n.
#[inline(always)]
fn move_column_down<const N: usize>(n: usize, columns: &mut [f64], from: usize, to: usize) {
    let n = if N == 0 { n } else { N };
    let (low, high) = columns.split_at_mut(from * n);
    low[to * n..(to + 1) * n].copy_from_slice(&high[..n]);
}

/// Girard's score ‖g‖₁ − ‖g‖∞ of each column of `columns` (column-major, n rows) into
/// `scores`. N = n, or 0 for any n.
#[inline(always)]
fn girard_scores<const N: usize>(n: usize, columns: &[f64], scores: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    for (score, col) in scores.iter_mut().zip(columns.chunks_exact(n)) {
        let (mut l1, mut linf) = (0.0f64, 0.0f64);
        for &g in col {
            let a = g.abs();
            l1 += a;
            linf = if a > linf { a } else { linf };
        }
        *score = l1 - linf;
    }
}

/// acc\[i\] += Σ_k |G_ik| over the columns of `columns` (column-major, acc.len() rows), in
/// column order; the common small dimensions compiled with their row count fixed.
#[inline]
fn add_abs_columns(columns: &[f64], acc: &mut [f64]) {
    #[inline(always)]
    fn fixed<const N: usize>(columns: &[f64], acc: &mut [f64]) {
        add_abs_columns_fixed::<N>(acc.len(), columns, acc)
    }
    match acc.len() {
        0 => {}
        2 => fixed::<2>(columns, acc),
        3 => fixed::<3>(columns, acc),
        4 => fixed::<4>(columns, acc),
        5 => fixed::<5>(columns, acc),
        6 => fixed::<6>(columns, acc),
        7 => fixed::<7>(columns, acc),
        8 => fixed::<8>(columns, acc),
        _ => fixed::<0>(columns, acc),
    }
}

/// Calls `f::<N>(n, args…)` with N = n for the common small dimensions, N = 0 (n read at run
/// time) otherwise: the row loops of a strip then run on fixed-length columns.
macro_rules! with_fixed_rows {
    ($n:expr, $f:ident($($arg:expr),*)) => {
        match $n {
            2 => $f::<2>(2, $($arg),*),
            3 => $f::<3>(3, $($arg),*),
            4 => $f::<4>(4, $($arg),*),
            5 => $f::<5>(5, $($arg),*),
            6 => $f::<6>(6, $($arg),*),
            7 => $f::<7>(7, $($arg),*),
            8 => $f::<8>(8, $($arg),*),
            n => $f::<0>(n, $($arg),*),
        }
    };
}

/// The columns a strip acts on: the generator buffer (column k at k n), the active columns'
/// indices and their ŝ_k.
#[derive(Clone, Copy)]
struct Rows<'a> {
    generators: &'a [f64],
    active: &'a [usize],
    per_column: &'a [f64],
}

/// The weight of row i's breakpoints over the active columns, Σ_k |ŝ_k| over the columns with
/// Ĝ_ik ≠ 0 and Ĝ_ik · (1/ŝ_k) finite, added into `away` in column order (zero on entry);
/// (1/ŝ_k, |ŝ_k|) of the a-th active column into `inverse[a]`. Branch-free over the rows.
/// N = n, or 0 for any n.
#[inline(always)]
fn breakpoint_weights<const N: usize>(n: usize, rows: Rows<'_>, inverse: &mut [(f64, f64)], away: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    let away = &mut away[..n];
    for (&k, slot) in rows.active.iter().zip(inverse.iter_mut()) {
        let s = rows.per_column[k];
        let (inv, weight) = (1.0 / s, s.abs());
        *slot = (inv, weight);
        let col = &rows.generators[k * n..(k + 1) * n];
        for (a, &g) in away.iter_mut().zip(col) {
            let t = g * inv;
            *a += if g != 0.0 && t.is_finite() { weight } else { 0.0 };
        }
    }
}

/// ŝ_k = fl(h_j G_jk) of every column into `per_column` (h = h_j e_j), the columns with
/// ŝ_k ≠ 0 into `active` in order; returns Σ_k |ŝ_k| (in column order), max_k |ŝ_k| and the
/// number of active columns. N = n, or 0 for any n.
#[inline(always)]
fn axis_products<const N: usize>(
    n: usize,
    columns: &[f64],
    (j, hj): (usize, f64),
    per_column: &mut [f64],
    active: &mut [usize],
) -> (f64, f64, usize) {
    let n = if N == 0 { n } else { N };
    let (mut spread, mut largest, mut count) = (0.0, 0.0f64, 0);
    for (k, (col, out)) in columns.chunks_exact(n).zip(per_column.iter_mut()).enumerate() {
        let s = hj * col[j];
        *out = s;
        spread += s.abs();
        largest = largest.max(s.abs());
        active[count] = k;
        count += usize::from(s != 0.0);
    }
    (spread, largest, count)
}

/// G_ik ← G_ik − λ_i ŝ_k on the active columns (`columns`: their indices and ŝ), and
/// Σ_k |G'_ik| over them added into `row_abs`. N = n, or 0 for any n.
#[inline(always)]
fn update_rows<const N: usize>(
    n: usize,
    generators: &mut [f64],
    (active, per_column): (&[usize], &[f64]),
    lambda: &[f64],
    row_abs: &mut [f64],
) {
    let n = if N == 0 { n } else { N };
    let (lambda, row_abs) = (&lambda[..n], &mut row_abs[..n]);
    for &k in active {
        let s = per_column[k];
        let col = &mut generators[k * n..(k + 1) * n];
        for i in 0..n {
            let g = col[i] - lambda[i] * s;
            col[i] = g;
            row_abs[i] += g.abs();
        }
    }
}

/// How a strip intersection ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StripOutcome {
    /// The zonotope now encloses its former self intersected with the strip.
    Applied,
    /// The strip misses the zonotope (beyond rounding): the set is unchanged, or (when only
    /// the narrowed factors show it, by rounding) already narrowed by the strip.
    Disjoint,
    /// The set lies in the strip, or the strip carries no information on the generators (or
    /// is unbounded): unchanged.
    Skipped,
}

/// Bound on the rounding of a sum of `terms` non-negative computed values: multiply by
/// 1 + this.
#[inline]
fn sum_allowance(terms: usize) -> f64 {
    dot_allowance(terms)
}

impl Zonotope {
    /// The point zonotope {0} in n dimensions, keeping at most `budget` generators (the error
    /// box counting as n of them) after each [`Zonotope::reduce`], with room for `room` more
    /// columns added between two reductions. Errors: n = 0, a budget below 2 n.
    pub fn new(n: usize, budget: usize, room: usize) -> Result<Zonotope> {
        if n == 0 {
            return Err(InputError::invalid("zonotope", "needs at least one dimension"));
        }
        if budget < 2 * n {
            return Err(InputError::invalid(
                "generators",
                format!("budget {budget} is below 2 n = {} (n = {n} states: the error box alone takes n)", 2 * n),
            ));
        }
        let capacity = budget + room + n;
        Ok(Zonotope {
            n,
            budget,
            capacity,
            centre: vec![0.0; n],
            generators: vec![0.0; n * capacity],
            count: 0,
            error_box: vec![0.0; n],
            work: vec![0.0; n * capacity],
            row_abs: vec![0.0; n],
            per_column: vec![0.0; capacity],
            lambda: vec![0.0; n],
            abs_h: vec![0.0; n],
            breakpoints: vec![(0.0, 0.0); capacity + 1],
            inverse: vec![(0.0, 0.0); capacity],
            active: vec![0; capacity],
            h_index: vec![0; n],
            narrowed: vec![0; capacity],
            ranked: vec![(0.0, 0); capacity],
            narrowing: true,
        })
    }

    /// The dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The generator budget (the error box counts as n).
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// The number of generator columns in use (besides the error box).
    pub fn generator_count(&self) -> usize {
        self.count
    }

    /// The centre c.
    pub fn centre(&self) -> &[f64] {
        &self.centre
    }

    /// Generator k (k < [`Zonotope::generator_count`]).
    pub fn generator(&self, k: usize) -> &[f64] {
        &self.generators[k * self.n..(k + 1) * self.n]
    }

    /// Whether [`Zonotope::intersect_strip`] first narrows the factors ξ_k by the strip (on
    /// by default; the set is sound either way). Narrowing tightens the hull when a few
    /// generators dominate the strip's row.
    pub fn set_factor_narrowing(&mut self, on: bool) {
        self.narrowing = on;
    }

    /// The error box radii r.
    pub fn error_box(&self) -> &[f64] {
        &self.error_box
    }

    /// Whether the centre and the extent are finite (after an overflow they are not, and the
    /// hull is the whole space).
    pub fn is_bounded(&self) -> bool {
        let n = self.n;
        crate::check::all_finite(&self.centre)
            && crate::check::all_finite(&self.error_box)
            && crate::check::all_finite(&self.generators[..n * self.count])
    }

    /// The set becomes the box [lower, upper] (finite, lower ≤ upper: the caller checks).
    pub fn set_box(&mut self, lower: &[f64], upper: &[f64]) {
        self.count = 0;
        for i in 0..self.n {
            let (m, r) = crate::interval::midpoint_radius((lower[i], upper[i]));
            self.centre[i] = m;
            self.error_box[i] = r;
        }
    }

    /// Boxes the generators with the smallest Girard score until at most `target` remain.
    ///
    /// The `target` columns with the largest scores are kept (ties: the later columns), in
    /// their order; the others are summed into the error box, Σ_k |g_ik| per row with the
    /// a-priori bound of the sum ([`sum_allowance`]) rounded up once per row. (A column with
    /// a NaN score is boxed: the box becomes infinite.)
    fn reduce_to(&mut self, target: usize) {
        let n = self.n;
        let count = self.count;
        if count <= target {
            return;
        }
        let columns = &self.generators[..n * count];
        with_fixed_rows!(n, girard_scores(columns, &mut self.per_column[..count]));
        // the kept columns: the `target` largest (score, index) pairs, NaN scores never, by
        // one pass that holds them in increasing order (a few entries: an insertion each)
        let best = &mut self.ranked[..target];
        let mut held = 0;
        for (k, &score) in self.per_column[..count].iter().enumerate() {
            if score.is_nan() {
                continue;
            }
            let mut at;
            if held < target {
                // (k is the largest index so far: it goes above the equal scores)
                at = held;
                while at > 0 && best[at - 1].0 > score {
                    best[at] = best[at - 1];
                    at -= 1;
                }
                held += 1;
            } else if held > 0 && score >= best[0].0 {
                // the least held pair leaves
                at = 0;
                while at + 1 < held && best[at + 1].0 <= score {
                    best[at] = best[at + 1];
                    at += 1;
                }
            } else {
                continue;
            }
            best[at] = (score, k);
        }
        let kept = &mut self.active[..count];
        kept.iter_mut().for_each(|v| *v = 0);
        for &(_, k) in &best[..held] {
            kept[k] = 1;
        }
        // the removed columns' magnitudes per row, then the kept ones moved down in order
        let sums = &mut self.row_abs[..n];
        sums.iter_mut().for_each(|v| *v = 0.0);
        let mut next = 0;
        for (k, &keep) in kept.iter().enumerate() {
            if keep == 1 {
                if next != k {
                    // (next < k: the column moves down)
                    with_fixed_rows!(n, move_column_down(&mut self.generators, k, next));
                }
                next += 1;
            } else {
                with_fixed_rows!(n, add_abs_columns_fixed(&self.generators[k * n..(k + 1) * n], sums));
            }
        }
        let allow = sum_allowance(count - next + 1);
        for (r, &sum) in self.error_box.iter_mut().zip(sums.iter()) {
            let total = *r + sum;
            *r = widen_up(total, total * allow);
        }
        // (`target` columns, or fewer when some scores are NaN; never more)
        self.count = next;
    }

    /// Makes room for `columns` more generators (reducing into the error box if needed).
    fn make_room(&mut self, columns: usize) {
        if self.count + columns > self.capacity {
            self.reduce_to(self.capacity.saturating_sub(columns));
        }
    }

    /// Order reduction to the budget: at most budget − n generator columns remain, the rest
    /// is in the error box (Girard's score, see the module documentation). Exact: the result
    /// contains the set.
    pub fn reduce(&mut self) {
        self.reduce_to(self.budget - self.n);
    }

    /// The error box as diagonal generators (its non-zero entries), the box emptied: the same
    /// set. Strips can then narrow what was in the box (they only widen by a box).
    pub fn flush_error_box(&mut self) {
        let n = self.n;
        let nonzero = self.error_box.iter().filter(|r| **r != 0.0).count();
        self.make_room(nonzero);
        for i in 0..n {
            let r = self.error_box[i];
            if r != 0.0 {
                let col = &mut self.generators[self.count * n..(self.count + 1) * n];
                col.iter_mut().for_each(|v| *v = 0.0);
                col[i] = r;
                self.count += 1;
                self.error_box[i] = 0.0;
            }
        }
    }

    vectorised! {
        /// Z ← A Z for every A with |A − Â| ≤ ΔA (`map`, of dimension n: the caller checks).
        ///
        /// The generators and the centre are mapped by Â; the new error box bounds the rest:
        /// |Â| r + ΔA r (the old box, mapped as a box), γ |Â| v (the rounding of Â c and Â G) and
        /// ΔA v, with v = |c| + |G| 1, row-wise.
        pub fn linear_map(self: &mut Zonotope, map: &LinearMap) => linear_map_kernel;
    }

    /// [`Zonotope::linear_map`], compiled twice by [`vectorised`]. Each entry of Â G is the sum
    /// of Â_ij g_j over j in increasing order from 0 (the zero entries of Â add exact zeros on
    /// the dense path), so both paths and both compilations give the same bits on finite sets.
    #[inline(always)]
    fn linear_map_kernel(&mut self, map: &LinearMap) {
        let n = self.n;
        // c ← Â c (into abs_h as scratch), G ← Â G (into work, then swapped), Σ_k |G_jk| of the
        // old G into row_abs on the way
        self.row_abs.iter_mut().for_each(|v| *v = 0.0);
        self.abs_h.iter_mut().for_each(|v| *v = 0.0);
        for &(i, j, a) in &map.entries {
            self.abs_h[i] += a * self.centre[j];
        }
        let count = self.count;
        let (src_all, dst_all) = (&self.generators[..n * count], &mut self.work[..n * count]);
        if map.dense.is_empty() {
            for (src, dst) in src_all.chunks_exact(n).zip(dst_all.chunks_exact_mut(n)) {
                for (i, d) in dst.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for &(_, j, a) in map.row(i) {
                        s += a * src[j];
                    }
                    *d = s;
                }
                for (acc, g) in self.row_abs.iter_mut().zip(src) {
                    *acc += g.abs();
                }
            }
        } else {
            // the image of a generator as Σ_j g_j Â_:j over whole padded columns, held in
            // registers (a fixed number of rows per compilation)
            let row_abs = &mut self.row_abs[..];
            match (map.padded, n) {
                (4, 2) => dense_images::<4, 2>(&map.dense, src_all, dst_all, row_abs),
                (4, 3) => dense_images::<4, 3>(&map.dense, src_all, dst_all, row_abs),
                (4, 4) => dense_images::<4, 4>(&map.dense, src_all, dst_all, row_abs),
                (4, _) => dense_images::<4, 0>(&map.dense, src_all, dst_all, row_abs),
                (8, 5) => dense_images::<8, 5>(&map.dense, src_all, dst_all, row_abs),
                (8, 6) => dense_images::<8, 6>(&map.dense, src_all, dst_all, row_abs),
                (8, 7) => dense_images::<8, 7>(&map.dense, src_all, dst_all, row_abs),
                (8, 8) => dense_images::<8, 8>(&map.dense, src_all, dst_all, row_abs),
                (8, _) => dense_images::<8, 0>(&map.dense, src_all, dst_all, row_abs),
                (12, _) => dense_images::<12, 0>(&map.dense, src_all, dst_all, row_abs),
                _ => dense_images::<DENSE_MAX, 0>(&map.dense, src_all, dst_all, row_abs),
            }
        }
        let size_allow = 1.0 + sum_allowance(self.count + 1);
        // v = |c| + |G| 1 of the old set, rounded up
        for i in 0..n {
            self.lambda[i] = (self.centre[i].abs() + self.row_abs[i]) * size_allow;
        }
        let gamma = dot_allowance(n);
        for i in 0..n {
            let mut bound = 0.0;
            for &(_, j, a) in map.row(i) {
                bound += a.abs() * (self.error_box[j] + gamma * self.lambda[j]);
            }
            if let Some(error) = &map.error {
                for ((e, l), r) in error[i * n..(i + 1) * n].iter().zip(&self.lambda).zip(&self.error_box) {
                    bound += e * (l + r);
                }
            }
            // (row_abs is free again: the new box waits there until the old is read)
            self.row_abs[i] = widen_up(bound * (1.0 + gamma), 0.0);
        }
        self.error_box.copy_from_slice(&self.row_abs);
        self.centre.copy_from_slice(&self.abs_h);
        core::mem::swap(&mut self.generators, &mut self.work);
    }

    /// Z ← Z ⊕ {b + e : |e| ≤ b_error}: the centre moves by b (`b_error` empty: exact), the
    /// rounding of the sum and `b_error` go into the error box.
    pub fn shift(&mut self, b: &[f64], b_error: &[f64]) {
        for i in 0..self.n {
            let s = self.centre[i] + b[i];
            let e = b_error.get(i).copied().unwrap_or(0.0) + s.abs() * f64::EPSILON;
            self.centre[i] = s;
            self.error_box[i] = widen_up(self.error_box[i] + e, 0.0);
        }
    }

    /// Z ← Z ⊕ [lower, upper] (a box, lower ≤ upper).
    pub fn add_box(&mut self, lower: &[f64], upper: &[f64]) {
        for i in 0..self.n {
            let (m, r) = crate::interval::midpoint_radius((lower[i], upper[i]));
            let s = self.centre[i] + m;
            let e = r + s.abs() * f64::EPSILON;
            self.centre[i] = s;
            self.error_box[i] = widen_up(self.error_box[i] + e, 0.0);
        }
    }

    /// Z ← Z ⊕ {g ξ + e : |ξ| ≤ 1, |e| ≤ g_error}: a new generator g (n), its error radius
    /// `g_error` (empty: exact) into the error box. A zero generator is not stored.
    pub fn add_generator(&mut self, g: &[f64], g_error: &[f64]) {
        let n = self.n;
        for (i, e) in g_error.iter().enumerate() {
            self.error_box[i] = sum_up(self.error_box[i], *e);
        }
        if g.iter().all(|v| *v == 0.0) {
            return;
        }
        self.make_room(1);
        self.generators[self.count * n..(self.count + 1) * n].copy_from_slice(g);
        self.count += 1;
    }

    /// The interval of hᵀz over the set, outward: hᵀc ± (Σ_k |hᵀg_k| + |h|ᵀ r) with the rounding
    /// of both dot products (over the non-zero entries of h). (−∞, ∞) when something is not
    /// finite.
    pub fn project(&self, h: &[f64]) -> (f64, f64) {
        let n = self.n;
        let (mut t, mut t_abs) = (0.0, 0.0);
        let mut radius = 0.0;
        let mut slack = 0.0;
        let mut terms = 0;
        for j in 0..n {
            let hj = h[j];
            if hj == 0.0 {
                continue;
            }
            terms += 1;
            t += hj * self.centre[j];
            t_abs += (hj * self.centre[j]).abs();
            radius += hj.abs() * self.error_box[j];
        }
        slack += t_abs;
        if terms == 1 {
            // one entry: hᵀg_k = h_j g_jk, one rounding each, in the slack below
            let j = h.iter().position(|v| *v != 0.0).unwrap_or(0);
            let hj = h[j];
            for col in self.generators[..n * self.count].chunks_exact(n) {
                let s = (hj * col[j]).abs();
                radius += s;
                slack += s;
            }
        } else if terms > 1 {
            for col in self.generators[..n * self.count].chunks_exact(n) {
                let (mut s, mut s_abs) = (0.0, 0.0);
                for j in 0..n {
                    s += h[j] * col[j];
                    s_abs += (h[j] * col[j]).abs();
                }
                radius += s.abs();
                slack += s_abs;
            }
        }
        let gamma = dot_allowance(n + self.count + 2);
        let radius = widen_up(radius * (1.0 + gamma) + gamma * slack, 0.0);
        if t.is_finite() && radius.is_finite() {
            (sum_down(t, -radius), sum_up(t, radius))
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        }
    }

    /// [`Zonotope::project`] on h = coef · e_state for each (state, coef) of `axes` (state < n,
    /// coef ≠ 0), into `lower[i]`, `upper[i]`, without scanning h: the radius
    /// |coef| r_j + Σ_k |coef G_jk| = |coef| (r_j + Σ_k |G_jk|) from the rows' sums of |G|,
    /// formed once for all axes (count + 1 non-negative terms and one product: within
    /// γ_{count+2} of the computed value), and coef c_j within one rounding.
    pub fn project_axes(&self, axes: &[(usize, f64)], lower: &mut [f64], upper: &mut [f64]) {
        let n = self.n;
        let columns = &self.generators[..n * self.count];
        let mut sums = [0.0f64; DENSE_MAX];
        let sums = if n <= DENSE_MAX {
            add_abs_columns(columns, &mut sums[..n]);
            Some(&sums[..n])
        } else {
            None
        };
        self.axes_from_sums(sums, axes, lower, upper);
    }

    /// [`Zonotope::project_axes`] from the rows' sums Σ_k |G_jk| (`sums`, or None: summed here).
    fn axes_from_sums(&self, sums: Option<&[f64]>, axes: &[(usize, f64)], lower: &mut [f64], upper: &mut [f64]) {
        let n = self.n;
        let gamma = dot_allowance(n + self.count + 2);
        let columns = &self.generators[..n * self.count];
        for ((&(j, hj), lo), hi) in axes.iter().zip(lower.iter_mut()).zip(upper.iter_mut()) {
            let t = hj * self.centre[j];
            let row = match sums {
                Some(sums) => sums[j],
                None => columns.chunks_exact(n).fold(0.0, |acc, col| acc + col[j].abs()),
            };
            let radius = hj.abs() * (self.error_box[j] + row);
            let radius = widen_up(radius * (1.0 + gamma) + gamma * t.abs(), 0.0);
            (*lo, *hi) = if t.is_finite() && radius.is_finite() {
                (sum_down(t, -radius), sum_up(t, radius))
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
        }
    }

    /// [`Zonotope::hull`] into `lower`, `upper` and [`Zonotope::project_axes`] on `axes` into
    /// `axes_lower`, `axes_upper`, the same bits as the two calls, the rows' sums of |G|
    /// formed once.
    pub fn hull_and_project_axes(
        &self,
        (lower, upper): (&mut [f64], &mut [f64]),
        axes: &[(usize, f64)],
        (axes_lower, axes_upper): (&mut [f64], &mut [f64]),
    ) {
        let n = self.n;
        if n > DENSE_MAX {
            self.hull(lower, upper);
            self.project_axes(axes, axes_lower, axes_upper);
            return;
        }
        let mut sums = [0.0f64; DENSE_MAX];
        add_abs_columns(&self.generators[..n * self.count], &mut sums[..n]);
        for (i, (l, u)) in lower[..n].iter_mut().zip(upper[..n].iter_mut()).enumerate() {
            (*l, *u) = self.hull_row(i, sums[i]);
        }
        self.axes_from_sums(Some(&sums[..n]), axes, axes_lower, axes_upper);
    }

    /// The interval hull c ± (|G| 1 + r), rounded outward, into `lower`, `upper` (n each);
    /// (−∞, ∞) on a row that is not finite.
    pub fn hull(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n = self.n;
        // Σ_k |G_ik| into `upper`, then each row from it
        upper[..n].iter_mut().for_each(|v| *v = 0.0);
        add_abs_columns(&self.generators[..n * self.count], &mut upper[..n]);
        for (i, (l, u)) in lower[..n].iter_mut().zip(upper[..n].iter_mut()).enumerate() {
            (*l, *u) = self.hull_row(i, *u);
        }
    }

    /// Row i of the hull from its sum Σ_k |G_ik| (`sum`).
    #[inline]
    fn hull_row(&self, i: usize, sum: f64) -> (f64, f64) {
        let radius = self.error_box[i] + sum;
        let radius = widen_up(radius, radius * sum_allowance(self.count + 1));
        let c = self.centre[i];
        if c.is_finite() && radius.is_finite() {
            (sum_down(c, -radius), sum_up(c, radius))
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        }
    }

    /// Z ← an enclosure of Z ∩ {x : |hᵀx − y| ≤ σ} (Alamo, Bravo, Camacho 2005):
    /// ⟨c + λ (y − hᵀc), [(I − λ hᵀ) G, σ' λ]⟩ ⊕ box(r), σ' = σ + |h|ᵀ r, which contains the
    /// intersection for every λ. First the factors ξ_k are narrowed by the strip (interval
    /// propagation on the constraint hᵀ(c + Gξ) ∈ strip, each generator rescaled to its
    /// factor's range: the same intersection, see [`Zonotope::set_factor_narrowing`]), then the
    /// strip is narrowed to its overlap with the projection hᵀZ (the same intersection). Each λ_i minimises the hull radius of row i,
    /// Σ_k |G_ik − λ_i s_k| + σ'|λ_i| (s = Gᵀh): the weighted median of the breakpoints
    /// G_ik / s_k (weights |s_k|) and 0 (weight σ'), so no row widens (λ_i = 0 is a
    /// candidate) and each narrows as far as one strip can narrow it. y and σ are taken as
    /// exact: the caller rounds the strip outward. The error box entries on the support of h
    /// become generators first (the others cannot be narrowed by the strip). Rounding of every
    /// product goes into the error box; a row with λ_i = 0 and a column with s_k = 0 are not
    /// touched (exactly).
    pub fn intersect_strip(&mut self, h: &[f64], y: f64, sigma: f64) -> StripOutcome {
        self.intersect_strip_with_memory(h, y, sigma, &[])
    }

    vectorised! {
        /// [`Zonotope::intersect_strip`] where a row whose narrowest choice is λ_i = 0 takes
        /// λ_i = `memory[i]` instead (`memory` empty, or n entries, 0 where none): a row the strip
        /// cannot narrow at this sample, correlated with the strip's new generator so that later
        /// strips can narrow it. Sound for any values (every λ is).
        pub fn intersect_strip_with_memory(
            self: &mut Zonotope,
            h: &[f64],
            y: f64,
            sigma: f64,
            memory: &[f64]
        ) -> StripOutcome => strip_kernel;
    }

    /// [`Zonotope::intersect_strip_with_memory`], compiled twice by [`vectorised`].
    #[inline(always)]
    fn strip_kernel(&mut self, h: &[f64], y: f64, sigma: f64, memory: &[f64]) -> StripOutcome {
        let n = self.n;
        if !(y.is_finite() && sigma.is_finite() && sigma >= 0.0) {
            return StripOutcome::Skipped;
        }
        // the non-zero entries of h
        let mut nnz = 0;
        for (j, &hj) in h[..n].iter().enumerate() {
            if hj != 0.0 {
                self.h_index[nnz] = j;
                nnz += 1;
            }
        }
        // room for the strip's generator and the box entries on the support of h
        self.make_room(nnz + 1);
        // the projection hᵀZ, then (once, when a factor can narrow) the factors narrowed by
        // the strip and the projection again
        let mut narrowed = false;
        let (mut t, mut t_abs, mut spread, mut s_slack, mut active, mut lo, mut hi);
        let (lo_s, hi_s) = (sum_down(y, -sigma), sum_up(y, sigma));
        loop {
            // hᵀc, |h|ᵀ|c| and |h|ᵀ r
            let mut box_part = 0.0;
            (t, t_abs) = (0.0, 0.0);
            for &j in &self.h_index[..nnz] {
                t += h[j] * self.centre[j];
                t_abs += (h[j] * self.centre[j]).abs();
                box_part += h[j].abs() * self.error_box[j];
            }
            // s = Gᵀh, Σ_k |ŝ_k| and the slack Σ_k (|h|ᵀ|g_k| + |ŝ_k|) of the rounding bounds;
            // the largest |ŝ_k|
            (spread, s_slack) = (0.0, 0.0);
            let mut largest = 0.0f64;
            active = 0;
            let columns = &self.generators[..n * self.count];
            if nnz == 1 {
                // h = h_j e_j: ŝ_k = fl(h_j G_jk), one row read per column (|h|ᵀ|g_k| = |ŝ_k|
                // within the same rounding)
                let (j, hj) = (self.h_index[0], h[self.h_index[0]]);
                let (per_column, active_columns) = (&mut self.per_column, &mut self.active);
                (spread, largest, active) =
                    with_fixed_rows!(n, axis_products(columns, (j, hj), per_column, active_columns));
                // Σ_k (|ŝ_k| + |ŝ_k|), the same bits as summing the doubled terms
                s_slack = spread + spread;
            } else {
                for (k, col) in columns.chunks_exact(n).enumerate() {
                    let (mut s, mut s_abs) = (0.0, 0.0);
                    for &j in &self.h_index[..nnz] {
                        let v = h[j] * col[j];
                        s += v;
                        s_abs += v.abs();
                    }
                    self.per_column[k] = s;
                    self.work[k] = s_abs;
                    spread += s.abs();
                    s_slack += s_abs + s.abs();
                    largest = largest.max(s.abs());
                    self.active[active] = k;
                    active += usize::from(s != 0.0);
                }
            }
            // the projection hᵀZ, outward (as Zonotope::project)
            let gamma = dot_allowance(n + self.count + 2);
            let radius = widen_up((spread + box_part) * (1.0 + gamma) + gamma * (t_abs + s_slack), 0.0);
            if !(t.is_finite() && radius.is_finite()) {
                return StripOutcome::Skipped;
            }
            (lo, hi) = (sum_down(t, -radius), sum_up(t, radius));
            if hi_s < lo || lo_s > hi {
                return StripOutcome::Disjoint;
            }
            if lo_s <= lo && hi <= hi_s {
                // the set lies in the strip: the intersection is the set
                return StripOutcome::Skipped;
            }
            if narrowed || !self.narrowing {
                break;
            }
            // factor k's range is cut only at an end of the strip within 2|s_k| of the far end
            // of the projection (see narrow_factors: l_k > −1 iff hi − lo_s < 2|s_k|, u_k < 1
            // iff hi_s − lo < 2|s_k|): otherwise no factor narrows, and none is empty
            let cut = (hi - lo_s).min(hi_s - lo);
            if 2.0 * largest <= cut {
                break;
            }
            match self.narrow_factors(nnz, t, radius, (lo_s, hi_s), cut) {
                Narrowing::Disjoint => return StripOutcome::Disjoint,
                Narrowing::None => break,
                Narrowing::Some => narrowed = true,
            }
        }
        // the error box on the support of h becomes diagonal generators (the same set), so
        // that the strip can narrow it; the rest of the box is uncorrelated with hᵀx and
        // stays (a strip cannot narrow it)
        for &j in &self.h_index[..nnz] {
            let r = self.error_box[j];
            if r != 0.0 {
                let k = self.count;
                let col = &mut self.generators[k * n..(k + 1) * n];
                col.iter_mut().for_each(|v| *v = 0.0);
                col[j] = r;
                self.error_box[j] = 0.0;
                let v = h[j] * r;
                self.per_column[k] = v;
                spread += v.abs();
                s_slack += 2.0 * v.abs();
                self.active[active] = k;
                active += 1;
                self.count += 1;
            }
        }
        if active == 0 {
            return StripOutcome::Skipped;
        }
        // hᵀx lies in the strip and in the projection: the strip narrowed to their overlap
        // (the same intersection, a smaller σ, a centre moved towards the set); no box is left
        // on the support of h, so σ' = σ
        let (y, sigma) = crate::interval::midpoint_radius((lo_s.max(lo), hi_s.min(hi)));
        let terms = n + self.count + 4;
        let gamma = dot_allowance(terms);
        let sigma_wide = widen_up(sigma, sigma * gamma);
        if !sigma_wide.is_finite() {
            return StripOutcome::Skipped;
        }
        self.choose_lambda(h, nnz, active, spread, sigma_wide, memory);
        let residual = y - t;
        // T of the module's bound: |y| + |h|ᵀ|c| + |r̂| + Σ_k (|h|ᵀ|g_k| + |ŝ_k|)
        let size = y.abs() + t_abs + residual.abs() + s_slack;
        // the active columns G'_ik = G_ik − λ_i ŝ_k (exact where λ_i = 0: ŝ_k is finite), and
        // Σ_k |G'_ik| over them per row
        let row_abs = &mut self.row_abs[..n];
        row_abs.iter_mut().for_each(|v| *v = 0.0);
        let lambda = &self.lambda[..n];
        let columns = (&self.active[..active], &self.per_column[..]);
        with_fixed_rows!(n, update_rows(&mut self.generators, columns, lambda, row_abs));
        if lambda.iter().all(|l| *l == 0.0) {
            // (no row changed: the set is the same)
            return StripOutcome::Applied;
        }
        let new = self.count * n;
        let column = &mut self.generators[new..new + n];
        for i in 0..n {
            let l = lambda[i];
            if l == 0.0 {
                column[i] = 0.0;
                continue;
            }
            self.centre[i] += l * residual;
            let g = sigma_wide * l;
            column[i] = g;
            let e = gamma * (l.abs() * size + self.centre[i].abs() + row_abs[i] + g.abs());
            self.error_box[i] = widen_up(self.error_box[i] + e * (1.0 + gamma), 0.0);
        }
        self.count += 1;
        StripOutcome::Applied
    }

    /// λ for [`Zonotope::intersect_strip_with_memory`], into `lambda`: per row i the weighted
    /// median of the breakpoints Ĝ_ik / ŝ_k (weights |ŝ_k|, over the `active` columns) and 0
    /// (the remaining weight of `spread` + σ'), which minimises row i's hull radius
    /// Σ_k |G_ik − λ ŝ_k| + σ'|λ|; `memory[i]` (or 0) where that is 0. For h = h_j e_j row j's
    /// breakpoints are all 1/h_j (ŝ_k = h_j G_jk): its median is 1/h_j when σ' < Σ_k |ŝ_k|.
    /// Any λ keeps the result sound; this choice only decides its width.
    #[inline(always)]
    fn choose_lambda(&mut self, h: &[f64], nnz: usize, active: usize, spread: f64, sigma_wide: f64, memory: &[f64]) {
        let n = self.n;
        let single = if nnz == 1 { self.h_index[0] } else { n };
        // the weight of each row's breakpoints in `away` (a row without weight, or with at
        // least half the total at 0, has λ_i = 0 as its median and is not gathered)
        let away = &mut self.row_abs[..n];
        away.iter_mut().for_each(|v| *v = 0.0);
        let active = &self.active[..active];
        let rows = Rows { generators: &self.generators, active, per_column: &self.per_column };
        with_fixed_rows!(n, breakpoint_weights(rows, &mut self.inverse, away));
        let total = spread + sigma_wide;
        let half = 0.5 * total;
        for i in 0..n {
            let fallback = memory.get(i).copied().unwrap_or(0.0);
            self.lambda[i] = fallback;
            if i == single {
                let l = 1.0 / h[i];
                if sigma_wide < half && l.is_finite() {
                    self.lambda[i] = l;
                }
                continue;
            }
            // (when the weight at 0 is at least half of the total, 0 is a median)
            let at_zero = total - away[i];
            if away[i] == 0.0 || at_zero >= half {
                continue;
            }
            // row i's breakpoints (Ĝ_ik / ŝ_k, |ŝ_k|), in column order, and 0 with the rest
            let mut count = 0;
            for (&k, &(inv, weight)) in active.iter().zip(&self.inverse) {
                let g = self.generators[k * n + i];
                let t = g * inv;
                if g != 0.0 && t.is_finite() {
                    self.breakpoints[count] = (t, weight);
                    count += 1;
                }
            }
            let row = &mut self.breakpoints[..count + 1];
            row[count] = (0.0, at_zero);
            match weighted_median(row, half) {
                Some(t) if t != 0.0 => self.lambda[i] = t,
                _ => {}
            }
        }
    }
}

/// The smallest t of `points` (t, weight), t finite and weights ≥ 0, at which the total weight
/// of the points with t' ≤ t reaches `half` (None when the whole weight stays below it): a
/// quickselect on t that keeps the side holding it, an insertion sort for the last few points.
#[inline(always)]
fn weighted_median(points: &mut [(f64, f64)], half: f64) -> Option<f64> {
    let mut points = points;
    // the weight of the points already known to lie below the current range
    let mut below = 0.0;
    loop {
        let len = points.len();
        if len <= 12 {
            for a in 1..len {
                let p = points[a];
                let mut b = a;
                while b > 0 && points[b - 1].0 > p.0 {
                    points[b] = points[b - 1];
                    b -= 1;
                }
                points[b] = p;
            }
            for &(t, weight) in points.iter() {
                below += weight;
                if below >= half {
                    return Some(t);
                }
            }
            return None;
        }
        // the median of three as the pivot; [< pivot | = pivot | > pivot]
        let (a, b, c) = (points[0].0, points[len / 2].0, points[len - 1].0);
        let pivot = a.max(b).min(a.min(b).max(c));
        let (mut less, mut i, mut more) = (0, 0, len);
        while i < more {
            let t = points[i].0;
            if t < pivot {
                points.swap(less, i);
                less += 1;
                i += 1;
            } else if t > pivot {
                more -= 1;
                points.swap(i, more);
            } else {
                i += 1;
            }
        }
        let lower: f64 = points[..less].iter().map(|p| p.1).sum();
        if below + lower >= half {
            points = &mut core::mem::take(&mut points)[..less];
            continue;
        }
        let equal: f64 = points[less..more].iter().map(|p| p.1).sum();
        below += lower + equal;
        if below >= half {
            return Some(pivot);
        }
        points = &mut core::mem::take(&mut points)[more..];
    }
}

/// What [`Zonotope::narrow_factors`] did.
enum Narrowing {
    /// No factor narrowed: the set is unchanged.
    None,
    /// Some factors narrowed: the set changed (it still contains its intersection with the strip).
    Some,
    /// A factor's range is empty: the strip misses the set, which is unchanged.
    Disjoint,
}

impl Zonotope {
    /// Narrows the factors ξ_k by the strip hᵀx ∈ \[lo_s, hi_s\] (docs/method.md §9.2), from
    /// the projection just computed by [`Zonotope::intersect_strip`]: ŝ_k in `per_column`,
    /// |h|ᵀ|g_k| in `work` (for more than one entry of h), t = computed hᵀc and `radius` ≥ |hᵀc − t| + Σ_k |s_k| + |h|ᵀ r for the
    /// exact s_k = hᵀg_k. Every point of the set in the strip has
    /// s_k ξ_k ∈ \[lo_s − t − D_k, hi_s − t + D_k\], D_k = radius − |s_k| (the other terms at
    /// their extremes), so ξ_k ∈ \[l_k, u_k\] ∩ \[−1, 1\]; when that is narrower than
    /// \[−1, 1\], ξ_k = m_k + r_k ζ_k with |ζ_k| ≤ 1 changes the generator to r_k g_k and moves
    /// the centre by m_k g_k (interval constraint propagation on one constraint, as in the
    /// rescaling of constrained zonotopes). The result contains the set's intersection with
    /// the strip, not the set. Rounding: |ŝ_k − s_k| ≤ γ |h|ᵀ|g_k| is added to D_k twice (for
    /// |s_k| and for using ŝ_k), each quotient is rounded outward, and the rounding of
    /// m_k g_k, c + m_k g_k and r_k g_k goes into the error box.
    #[inline(always)]
    fn narrow_factors(&mut self, nnz: usize, t: f64, radius: f64, (lo_s, hi_s): (f64, f64), cut: f64) -> Narrowing {
        let n = self.n;
        let (lo_r, hi_r) = (sum_down(lo_s, -t), sum_up(hi_s, -t));
        let gamma = dot_allowance(nnz + 2);
        // the ranges first (column k's into `narrowed`, its range into `breakpoints`, in
        // column order): an empty one leaves the set unchanged. A column with 2|ŝ_k| ≤ `cut`
        // keeps [−1, 1] (l_k ≤ −1 and u_k ≥ 1 then, see the caller) and is passed over.
        let mut narrowed = 0;
        for k in 0..self.count {
            let s = self.per_column[k];
            if s.is_nan() || 2.0 * s.abs() <= cut {
                continue;
            }
            // (|h|ᵀ|g_k| = |ŝ_k| for one entry: `work` is not filled then)
            let size = if nnz == 1 { s.abs() } else { self.work[k] };
            let eps = widen_up(gamma * size, 0.0);
            let d = widen_up(radius - s.abs(), radius * f64::EPSILON);
            let d = widen_up(d + 2.0 * eps, 0.0);
            let (a, b) = (sum_down(lo_r, -d), sum_up(hi_r, d));
            let (l, u) = if s > 0.0 { (a / s, b / s) } else { (b / s, a / s) };
            let (l, u) = (l.next_down(), u.next_up());
            if !(l.is_finite() && u.is_finite()) {
                continue;
            }
            if l > u || l > 1.0 || u < -1.0 {
                return Narrowing::Disjoint;
            }
            // (a narrowing by less than 1 % is not worth the column's rewrite)
            let (l, u) = (l.max(-1.0), u.min(1.0));
            if u - l < 1.98 {
                self.narrowed[narrowed] = k;
                self.breakpoints[narrowed] = (l, u);
                narrowed += 1;
            }
        }
        if narrowed == 0 {
            return Narrowing::None;
        }
        for (&k, &(l, u)) in self.narrowed[..narrowed].iter().zip(&self.breakpoints[..narrowed]) {
            let m = 0.5 * (l + u);
            let r = widen_up((u - m).max(m - l), (u.abs() + m.abs() + l.abs()) * f64::EPSILON);
            if r >= 1.0 {
                continue;
            }
            for i in 0..n {
                let g = self.generators[k * n + i];
                if g == 0.0 {
                    continue;
                }
                let shift = g * m;
                let c = self.centre[i] + shift;
                let scaled = g * r;
                self.centre[i] = c;
                self.generators[k * n + i] = scaled;
                let e = 2.0 * f64::EPSILON * (c.abs() + shift.abs() + scaled.abs());
                self.error_box[i] = widen_up(self.error_box[i] + e, 0.0);
            }
        }
        Narrowing::Some
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic generator of numbers in [−1, 1].
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// A point of the set: c + G ξ + r η.
    fn point(z: &Zonotope, xi: &[f64], eta: &[f64]) -> Vec<f64> {
        (0..z.n)
            .map(|i| {
                z.centre[i] + (0..z.count).map(|k| z.generator(k)[i] * xi[k]).sum::<f64>() + z.error_box[i] * eta[i]
            })
            .collect()
    }

    #[test]
    fn budget_below_twice_the_dimension_is_refused_by_name() {
        let e = Zonotope::new(3, 5, 0).unwrap_err().to_string();
        assert!(e.starts_with("generators: budget 5 is below 2 n = 6"), "{e}");
        assert!(Zonotope::new(0, 4, 0).is_err());
    }

    #[test]
    fn reduction_keeps_the_budget_and_the_hull() {
        let mut z = Zonotope::new(2, 4, 8).unwrap();
        let mut rng = Lcg(7);
        for _ in 0..8 {
            let g = [rng.next(), rng.next()];
            z.add_generator(&g, &[]);
        }
        let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
        z.hull(&mut lo, &mut hi);
        z.reduce();
        assert_eq!(z.generator_count(), 2);
        let (mut lo2, mut hi2) = ([0.0; 2], [0.0; 2]);
        z.hull(&mut lo2, &mut hi2);
        for i in 0..2 {
            // boxing does not change the hull (beyond the rounding allowances)
            let slack = 1e-12 * (hi[i] - lo[i]);
            assert!(lo2[i] <= lo[i] + slack && hi2[i] >= hi[i] - slack);
            assert!(hi2[i] - lo2[i] <= (hi[i] - lo[i]) + slack);
        }
    }

    #[test]
    fn a_strip_through_a_square_keeps_every_point_inside_it_and_narrows_the_hull() {
        // the square [−1, 1]² as two generators, then the strip |x1 + 0.2 x2 − 0.5| ≤ 0.1
        let mut z = Zonotope::new(2, 8, 4).unwrap();
        z.add_generator(&[1.0, 0.0], &[]);
        z.add_generator(&[0.0, 1.0], &[]);
        let h = [1.0, 0.2];
        assert_eq!(z.intersect_strip(&h, 0.5, 0.1), StripOutcome::Applied);
        let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
        z.hull(&mut lo, &mut hi);
        // x1 ∈ [0.2, 0.8] exactly; the zonotope's x1 within 0.1 of it, x2 not widened
        assert!(lo[0] >= 0.1 && hi[0] <= 0.9, "{lo:?} {hi:?}");
        assert!(lo[1] >= -1.0 - 1e-12 && hi[1] <= 1.0 + 1e-12, "{lo:?} {hi:?}");
        let mut rng = Lcg(11);
        let mut inside = 0;
        for _ in 0..20_000 {
            let x = [rng.next(), rng.next()];
            if (x[0] + 0.2 * x[1] - 0.5).abs() <= 0.1 {
                inside += 1;
                assert!(lo[0] <= x[0] && x[0] <= hi[0] && lo[1] <= x[1] && x[1] <= hi[1], "{x:?}");
                let (p_lo, p_hi) = z.project(&h);
                assert!(p_lo <= 0.4 + 1e-12 && p_hi >= 0.6 - 1e-12);
            }
        }
        assert!(inside > 1000);
        // a strip that misses the set: unchanged
        assert_eq!(z.intersect_strip(&h, 10.0, 0.1), StripOutcome::Disjoint);
    }

    /// Factor narrowing and the strip on random zonotopes with a dominant generator (so that
    /// the narrowing acts): every point of the set inside the strip, at vertices of the
    /// factor box and inside it, stays in the result (its projection on random directions).
    #[test]
    fn narrowed_strips_keep_every_point_of_the_intersection() {
        let mut rng = Lcg(29);
        let (mut cases, mut narrowed, mut checked) = (0, 0, 0);
        for case in 0..300 {
            let n = 2 + case % 3;
            let m = 2 + case % 5;
            let mut z = Zonotope::new(n, 2 * n + m + 2, n + 4).unwrap();
            for k in 0..m {
                let scale = if k == 0 { 5.0 } else { 0.3 };
                let g: Vec<f64> = (0..n).map(|_| rng.next() * scale).collect();
                z.add_generator(&g, &[]);
            }
            z.add_box(&vec![-0.01; n], &vec![0.02; n]);
            let c: Vec<f64> = (0..n).map(|_| rng.next() * 3.0).collect();
            z.shift(&c, &[]);
            let h: Vec<f64> = (0..n).map(|j| if j == 0 || rng.next() > 0.3 { rng.next() } else { 0.0 }).collect();
            // points of the set: vertices of the factor box and interior points
            let pts: Vec<Vec<f64>> = (0..400)
                .map(|p| {
                    let xi: Vec<f64> =
                        (0..z.count).map(|_| if p % 2 == 0 { rng.next().signum() } else { rng.next() }).collect();
                    let eta: Vec<f64> = (0..n).map(|_| rng.next().signum()).collect();
                    point(&z, &xi, &eta)
                })
                .collect();
            let hx: Vec<f64> = pts.iter().map(|x| (0..n).map(|j| h[j] * x[j]).sum()).collect();
            // a narrow strip through the projection's interior
            let (lo, hi) = z.project(&h);
            let y = lo + (0.2 + 0.6 * (rng.next() + 1.0) / 2.0) * (hi - lo);
            let sigma = 0.05 * (hi - lo);
            let before: Vec<f64> = (0..z.count).map(|k| z.generator(k).iter().map(|g| g.abs()).sum()).collect();
            if z.intersect_strip(&h, y, sigma) != StripOutcome::Applied {
                continue;
            }
            cases += 1;
            narrowed += usize::from(
                (0..before.len()).any(|k| z.generator(k).iter().map(|g| g.abs()).sum::<f64>() < 0.99 * before[k]),
            );
            let dirs: Vec<Vec<f64>> = (0..6)
                .map(|d| (0..n).map(|j| if d < n { f64::from(u8::from(j == d)) } else { rng.next() }).collect())
                .collect();
            let ranges: Vec<(f64, f64)> = dirs.iter().map(|d| z.project(d)).collect();
            for (x, hx) in pts.iter().zip(&hx) {
                if (hx - y).abs() > sigma {
                    continue;
                }
                checked += 1;
                for (d, (lo, hi)) in dirs.iter().zip(&ranges) {
                    let dx: f64 = (0..n).map(|j| d[j] * x[j]).sum();
                    let slack = 1e-12 * (1.0 + dx.abs());
                    assert!(*lo <= dx + slack && dx <= hi + slack, "case {case}: {dx} not in [{lo}, {hi}]");
                }
            }
        }
        assert!(
            cases > 200 && narrowed > 100 && checked > 5000,
            "{cases} cases, {narrowed} narrowed, {checked} points"
        );
    }

    #[test]
    fn the_weighted_median_is_the_sorted_running_sums_first_crossing() {
        let mut rng = Lcg(41);
        let mut checked = 0;
        for case in 0..2000 {
            let len = 1 + case % 40;
            // few distinct values (ties) in some cases
            let levels = if case % 3 == 0 { 4.0 } else { 1e6 };
            let points: Vec<(f64, f64)> = (0..len).map(|_| ((rng.next() * levels).round(), rng.next().abs())).collect();
            let total: f64 = points.iter().map(|p| p.1).sum();
            let half = 0.5 * total;
            let mut sorted = points.clone();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut below = 0.0;
            let expected = sorted.iter().find(|p| {
                below += p.1;
                below >= half
            });
            let mut work = points.clone();
            let got = weighted_median(&mut work, half);
            // (sums in another order may cross half at a neighbouring value only when the
            // running sum there is within rounding of half)
            match (expected, got) {
                (Some(e), Some(g)) if e.0 == g => checked += 1,
                (e, g) => {
                    let w = |t: f64| sorted.iter().filter(|p| p.0 <= t).map(|p| p.1).sum::<f64>();
                    let near = |t: f64| (w(t) - half).abs() <= 1e-12 * total;
                    assert!(e.is_none_or(|e| near(e.0)) && g.is_none_or(near), "case {case}: {e:?} {g:?}");
                }
            }
        }
        assert!(checked > 1900, "{checked}");
    }

    #[test]
    fn the_reduction_keeps_the_largest_scores_and_the_later_of_equal_ones() {
        let mut rng = Lcg(23);
        let mut checked = 0;
        for case in 0..300 {
            let n = 1 + case % 5;
            let columns = 2 + case % 13;
            let target = case % (columns + 1);
            let mut z = Zonotope::new(n, 2 * n + columns, columns + n).unwrap();
            let mut added: Vec<Vec<f64>> = Vec::new();
            for k in 0..columns {
                // repeated, sign-flipped and axis columns (equal scores), some with a NaN score
                let g: Vec<f64> = match (case + k) % 5 {
                    0 if !added.is_empty() => added[added.len() / 2].iter().map(|v| -v).collect(),
                    1 => (0..n).map(|i| if i == k % n { rng.next() } else { 0.0 }).collect(),
                    2 if case % 7 == 0 => (0..n).map(|i| if i == 0 { f64::INFINITY } else { 1.0 }).collect(),
                    _ => (0..n).map(|_| (rng.next() * 4.0).round() / 4.0).collect(),
                };
                if g.iter().all(|v| *v == 0.0) {
                    continue;
                }
                z.add_generator(&g, &[]);
                added.push(g);
            }
            // the expected columns: the `target` largest (score, index), NaN never, in order
            let score = |g: &[f64]| {
                let (mut l1, mut linf) = (0.0f64, 0.0f64);
                for v in g {
                    l1 += v.abs();
                    linf = if v.abs() > linf { v.abs() } else { linf };
                }
                l1 - linf
            };
            let mut ranked: Vec<usize> = (0..added.len()).filter(|&k| !score(&added[k]).is_nan()).collect();
            ranked.sort_by(|&a, &b| score(&added[b]).total_cmp(&score(&added[a])).then(b.cmp(&a)));
            let mut expected: Vec<usize> = ranked.into_iter().take(target).collect();
            expected.sort();
            if added.len() <= target {
                expected = (0..added.len()).collect();
            }
            z.reduce_to(target);
            assert_eq!(z.generator_count(), expected.len(), "case {case}");
            for (i, &k) in expected.iter().enumerate() {
                assert_eq!(z.generator(i), &added[k][..], "case {case}: kept column {i}");
            }
            checked += 1;
        }
        assert_eq!(checked, 300);
    }

    #[test]
    fn hull_and_axes_in_one_pass_equal_the_two_calls_bit_for_bit() {
        let mut rng = Lcg(31);
        for case in 0..120 {
            let n = [1, 2, 3, 5, 6, 8, 9, 17][case % 8];
            let mut z = Zonotope::new(n, 4 * n, 2 * n).unwrap();
            for _ in 0..(case % 11) {
                let g: Vec<f64> = (0..n).map(|_| if rng.next() > 0.4 { rng.next() * 5.0 } else { 0.0 }).collect();
                z.add_generator(&g, &[]);
            }
            z.add_box(&vec![-0.02; n], &vec![0.01; n]);
            let c: Vec<f64> = (0..n).map(|_| rng.next() * 50.0).collect();
            z.shift(&c, &[]);
            let axes: Vec<(usize, f64)> = (0..n + 2).map(|i| (i % n, rng.next() * 3.0 + 0.5)).collect();
            let (mut lo, mut hi, mut a_lo, mut a_hi) = (vec![0.0; n], vec![0.0; n], vec![0.0; n + 2], vec![0.0; n + 2]);
            z.hull(&mut lo, &mut hi);
            z.project_axes(&axes, &mut a_lo, &mut a_hi);
            let (mut lo2, mut hi2, mut b_lo, mut b_hi) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n + 2], vec![0.0; n + 2]);
            z.hull_and_project_axes((&mut lo2, &mut hi2), &axes, (&mut b_lo, &mut b_hi));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!((bits(&lo), bits(&hi)), (bits(&lo2), bits(&hi2)), "case {case}");
            assert_eq!((bits(&a_lo), bits(&a_hi)), (bits(&b_lo), bits(&b_hi)), "case {case}");
        }
    }

    #[test]
    fn axis_projections_enclose_the_projections() {
        let mut rng = Lcg(17);
        for case in 0..200 {
            let n = 1 + case % 7;
            let mut z = Zonotope::new(n, 4 * n, 2 * n).unwrap();
            for _ in 0..(case % 9) {
                let g: Vec<f64> = (0..n).map(|_| rng.next() * 10f64.powi((case % 5) as i32 - 2)).collect();
                z.add_generator(&g, &[]);
            }
            z.add_box(&vec![-0.01; n], &vec![0.03; n]);
            let c: Vec<f64> = (0..n).map(|_| rng.next() * 100.0).collect();
            z.shift(&c, &[]);
            let axes: Vec<(usize, f64)> =
                (0..n).map(|j| (j, rng.next() * 3.0 + 4.0 * f64::from(u8::from(j % 2 == 0)))).collect();
            let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
            z.project_axes(&axes, &mut lo, &mut hi);
            for (i, &(j, coef)) in axes.iter().enumerate() {
                let mut h = vec![0.0; n];
                h[j] = coef;
                let (p_lo, p_hi) = z.project(&h);
                // both outward; the exact range lies within both, they differ by rounding only
                let slack = 1e-12 * (p_hi - p_lo + p_lo.abs());
                assert!(
                    lo[i] <= p_lo + slack && p_hi - slack <= hi[i],
                    "case {case}: [{}, {}] vs [{p_lo}, {p_hi}]",
                    lo[i],
                    hi[i]
                );
                assert!(hi[i] - lo[i] <= (p_hi - p_lo) * (1.0 + 1e-12) + slack);
            }
        }
    }

    #[test]
    fn an_assigned_map_maps_as_a_fresh_one_bit_for_bit() {
        let mut rng = Lcg(5);
        for n in [2, 3, 6, 17] {
            let mut z = Zonotope::new(n, 4 * n, 2 * n).unwrap();
            for _ in 0..n + 2 {
                let g: Vec<f64> = (0..n).map(|_| rng.next()).collect();
                z.add_generator(&g, &[]);
            }
            z.add_box(&vec![-0.1; n], &vec![0.2; n]);
            let first: Vec<f64> = (0..n * n).map(|k| if k % 3 == 0 { 0.0 } else { rng.next() }).collect();
            let a: Vec<f64> = (0..n * n).map(|k| if k % 4 == 1 { 0.0 } else { rng.next() }).collect();
            let a_error: Vec<f64> = (0..n * n).map(|_| 1e-9 * rng.next().abs()).collect();
            let mut assigned = LinearMap::new(n, &first, &a_error);
            assigned.assign(&a, &a_error);
            let fresh = LinearMap::new(n, &a, &a_error);
            let (mut z1, mut z2) = (z.clone(), z);
            z1.linear_map(&assigned);
            z2.linear_map(&fresh);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(z1.centre()), bits(z2.centre()), "n = {n}");
            assert_eq!(bits(z1.error_box()), bits(z2.error_box()), "n = {n}");
            assert_eq!(z1.generator_count(), z2.generator_count());
            for k in 0..z1.generator_count() {
                assert_eq!(bits(z1.generator(k)), bits(z2.generator(k)), "n = {n}, generator {k}");
            }
        }
    }

    #[test]
    fn linear_map_of_points_stays_in_the_hull() {
        let mut rng = Lcg(3);
        for _ in 0..50 {
            let n = 3;
            let mut z = Zonotope::new(n, 12, 6).unwrap();
            for _ in 0..4 {
                let g: Vec<f64> = (0..n).map(|_| rng.next()).collect();
                z.add_generator(&g, &[]);
            }
            z.add_box(&[-0.1, 0.0, 0.2], &[0.1, 0.3, 0.2]);
            let a: Vec<f64> = (0..n * n).map(|_| rng.next() * 1.5).collect();
            let pts: Vec<Vec<f64>> = (0..200)
                .map(|_| {
                    let xi: Vec<f64> = (0..z.count).map(|_| rng.next().signum()).collect();
                    let eta: Vec<f64> = (0..n).map(|_| rng.next().signum()).collect();
                    point(&z, &xi, &eta)
                })
                .collect();
            z.linear_map(&LinearMap::new(n, &a, &[]));
            let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
            z.hull(&mut lo, &mut hi);
            for p in &pts {
                for i in 0..n {
                    let y: f64 = (0..n).map(|j| a[i * n + j] * p[j]).sum();
                    assert!(lo[i] <= y && y <= hi[i]);
                }
            }
        }
    }
}
