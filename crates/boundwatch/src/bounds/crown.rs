//! CROWN: backward linear bound propagation (docs/method.md §8.3), sound in floating point.
//!
//! Invariant: for every input z in the box and the exact network (real arithmetic on the stored
//! weights, within their stored error bounds), every row c of the functionals satisfies
//! `lower ≤ c·f(z) ≤ upper` for the returned bounds, although everything is computed in f64.
//!
//! The upper bound of c·a_K goes back from Λ = c: through an activation, Λ_j takes the upper
//! line where Λ_j ≥ 0 and the lower one elsewhere (μ_j = Λ_j α_j, constant += Λ_j β_j); through
//! an affine layer, Λ ← μ W, constant += μ·b; at the input, max over the box of Λ x. The lower
//! bound is minus the upper bound of −c. Intermediate bounds of every layer come from the same
//! procedure with c = ±e_j (only for the neurons whose activation is not affine on their
//! interval bounds: the lines of the others are exact whatever the bounds), intersected with
//! interval propagation from the previous layer's bounds.
//!
//! Rounding. The computed Λ is just some row vector; what must be rigorous is the inequality
//! c·a_K ≤ Λ̂·a_k + constant at every level. Each rounded product or dot product moves it by at
//! most its rounding error times a bound on the variable it multiplies:
//! - μ̂_j = fl(Λ_j α_j) is within 2u|μ̂_j| of Λ_j α_j, which multiplies z_j, |z_j| ≤ ẑ_j;
//! - ν̂_i = fl(Σ_j μ̂_j Ŵ_ji) is within γ_r Σ_j |μ̂_j||Ŵ_ji| of μ̂ Ŵ and the exact W is within
//!   E of Ŵ, which multiplies a_i, |a_i| ≤ â_i; the exact bias is within its error bound of b̂.
//!
//! Summed over i this is |μ̂|·t with t_j = 2u ẑ_j + γ_r (|Ŵ| â)_j + (E â)_j + b_err_j, one
//! vector per layer per call, so the allowance of a whole row costs one extra dot product per
//! layer. The constant (all Λβ, μb and the final Λx terms, N in all) is a floating-point sum
//! within γ_N of its magnitude; an absolute term covers underflow.

use super::relaxation::{self, Lines};
use super::Stage;
use crate::interval::dot_allowance;
use crate::network::Activation;
use alloc::{vec, vec::Vec};

/// Unit roundoff of f64.
const UNIT: f64 = f64::EPSILON / 2.0;

/// A vector the calls fill by pushing, within the capacity reserved at construction. Unlike a
/// `Vec`'s, its clone keeps that capacity, so that a cloned workspace's calls do not allocate
/// either.
#[derive(Debug)]
struct Buffer<T>(Vec<T>);

impl<T> Buffer<T> {
    fn with_capacity(capacity: usize) -> Self {
        Buffer(Vec::with_capacity(capacity))
    }
}

impl<T: Clone> Clone for Buffer<T> {
    fn clone(&self) -> Self {
        let mut copy = Vec::with_capacity(self.0.capacity());
        copy.extend_from_slice(&self.0);
        Buffer(copy)
    }
}

impl<T> core::ops::Deref for Buffer<T> {
    type Target = Vec<T>;
    fn deref(&self) -> &Vec<T> {
        &self.0
    }
}

impl<T> core::ops::DerefMut for Buffer<T> {
    fn deref_mut(&mut self) -> &mut Vec<T> {
        &mut self.0
    }
}

/// The workspace of one layer: its weights and, per call, its bounds and lines.
#[derive(Debug, Clone)]
struct Layer {
    rows: usize,
    cols: usize,
    activation: Activation,
    /// Ŵ, |Ŵ| and the elementwise error bound E (empty: exact), all transposed (cols × rows:
    /// entry (j, i) at `i * rows + j`), so that the entries of one input are contiguous.
    wt: Vec<f64>,
    abs_wt: Vec<f64>,
    err_t: Vec<f64>,
    b: Vec<f64>,
    /// Bound on |b − b̂| per row (zeros when exact).
    b_err: Vec<f64>,
    /// Pre-activation bounds z and activation bounds a = φ(z).
    z_lo: Vec<f64>,
    z_hi: Vec<f64>,
    a_lo: Vec<f64>,
    a_hi: Vec<f64>,
    /// max(|a_lo|, |a_hi|).
    a_mag: Vec<f64>,
    /// The allowance vector of the affine step alone (see the module notes).
    t_affine: Vec<f64>,
    /// Scratch of [`Layer::affine_allowance`].
    scratch: Vec<f64>,
    /// Per call, the live neurons in increasing order: all of them for a linear layer, else
    /// those whose lines are not 0 ≤ φ ≤ 0. A dead neuron's activation is exactly 0 on its
    /// bounds, so every term it would contribute to a back-substitution is exactly 0.
    live: Buffer<usize>,
    /// Per call, per live neuron (indexed like `live`): its lines (of φ on [z_lo, z_hi]), b̂_j,
    /// and the allowance of the activation step then the affine step through it,
    /// t_j = 2u ẑ_j + t_affine_j (t_affine_j alone for a linear layer).
    live_lines: Buffer<Lines>,
    live_b: Buffer<f64>,
    live_t: Buffer<f64>,
    /// Per call: whether a live neuron has two different lines (the choice depends on a sign).
    two_lines: bool,
    /// Per call, Ŵ restricted to the live neurons of this layer (columns) and the live neurons
    /// of the layer below, or every input for the first layer (rows):
    /// `packed[s * live.len() + p] = Ŵ[live[p]][source s]`. Kept from the previous call when
    /// both sets are the same: it is a function of them alone (`packed_live`, `packed_below`
    /// are the sets it was packed for).
    packed: Vec<f64>,
    packed_live: Buffer<usize>,
    packed_below: Buffer<usize>,
}

/// What is bounded at the output.
#[derive(Debug, Clone, Copy)]
pub(super) enum Functionals<'a> {
    /// Every output of the network.
    Outputs,
    /// The rows of C (q × outputs, row-major): bounds of C·f.
    Rows(&'a [f64], usize),
}

/// Where [`Crown::bound_with_lines`] writes the lines of each functional row (q rows):
/// slopes row-major (q × inputs), one offset per row.
pub(super) struct RowLines<'a> {
    pub(super) lower_slopes: &'a mut [f64],
    pub(super) lower_offsets: &'a mut [f64],
    pub(super) upper_slopes: &'a mut [f64],
    pub(super) upper_offsets: &'a mut [f64],
}

/// CROWN's workspace, allocated once per compiled network.
///
/// The rows of one back-substitution are stored entry-major: entry s of row q at
/// `lam[s * rows + q]`, so that every step (the choice of line, the constants, the product by
/// the packed weights, the final maximum over the box) runs over all rows at once in
/// contiguous memory, and each row still sums its terms in the same order as a row-by-row
/// computation would (the results do not depend on how many rows are processed together).
#[derive(Debug, Clone)]
pub(super) struct Crown {
    layers: Vec<Layer>,
    inputs: usize,
    rows_capacity: usize,
    /// Back-substitution rows (entry-major, up to rows_capacity of them on the widest layer),
    /// and the next level's.
    lam: Vec<f64>,
    next: Vec<f64>,
    /// Per row: the constant, the magnitude of its terms, the rounding slack.
    konst: Vec<f64>,
    mag: Vec<f64>,
    slack: Vec<f64>,
    /// The per-row upper bounds of the last back-substitution.
    upper: Vec<f64>,
    /// Neurons refined by back-substitution in the current layer.
    select: Buffer<usize>,
    /// The rows saved by the last back-substitution with a snapshot (entry-major, snap_rows
    /// of them), on the output of layer snap_level − 1 (the inputs for 0); the rows of it
    /// that [`Crown::mirror`] negates.
    snap_lam: Vec<f64>,
    snap_konst: Vec<f64>,
    snap_mag: Vec<f64>,
    snap_slack: Vec<f64>,
    snap_level: usize,
    snap_rows: usize,
    picks: Buffer<usize>,
    /// The plain interval propagation once it differs from the refined one: the current
    /// layer's pre-activation bounds and the last activation bounds.
    ibp_z_lo: Vec<f64>,
    ibp_z_hi: Vec<f64>,
    ibp_lo: Vec<f64>,
    ibp_hi: Vec<f64>,
    in_mag: Vec<f64>,
    /// The largest magnitude of any input, pre-activation or activation bound so far (for
    /// the underflow allowance).
    scale: f64,
    /// Relative allowance of the constant's sum and the slack's (N terms).
    allow: f64,
}

impl Crown {
    /// The workspace for `stages`, able to bound `functionals` rows at once at the output.
    pub(super) fn new(stages: &[Stage], inputs: usize, functionals: usize) -> Crown {
        let layers: Vec<Layer> = stages
            .iter()
            .map(|s| {
                let raw = &s.raw;
                let (r, c) = (raw.rows, raw.cols);
                let transpose = |m: &[f64]| (0..r * c).map(|k| m[(k % r) * c + k / r]).collect::<Vec<f64>>();
                let wt = transpose(&raw.w);
                Layer {
                    rows: r,
                    cols: c,
                    activation: s.activation,
                    abs_wt: wt.iter().map(|v| v.abs()).collect(),
                    wt,
                    err_t: if raw.w_err.is_empty() { Vec::new() } else { transpose(&raw.w_err) },
                    b: raw.b.clone(),
                    b_err: if raw.b_err.is_empty() { vec![0.0; r] } else { raw.b_err.clone() },
                    z_lo: vec![0.0; r],
                    z_hi: vec![0.0; r],
                    a_lo: vec![0.0; r],
                    a_hi: vec![0.0; r],
                    a_mag: vec![0.0; r],
                    t_affine: vec![0.0; r],
                    scratch: vec![0.0; r],
                    live: Buffer::with_capacity(r),
                    live_lines: Buffer::with_capacity(r),
                    live_b: Buffer::with_capacity(r),
                    live_t: Buffer::with_capacity(r),
                    two_lines: false,
                    packed: vec![0.0; r * c],
                    // (a set no call produces: the first call packs; room for every row, so that
                    // no step allocates)
                    packed_live: {
                        let mut never = Buffer::with_capacity(r.max(1));
                        never.push(usize::MAX);
                        never
                    },
                    packed_below: Buffer::with_capacity(c),
                }
            })
            .collect();
        let width = layers.iter().map(|l| l.rows.max(l.cols)).max().unwrap_or(0).max(inputs);
        let outputs = layers.last().map_or(0, |l| l.rows);
        let rows_capacity = 2 * width.max(outputs).max(functionals);
        let terms = 2 * layers.iter().map(|l| 2 * l.rows).sum::<usize>() + inputs + 2;
        Crown {
            inputs,
            rows_capacity,
            lam: vec![0.0; rows_capacity * width],
            next: vec![0.0; rows_capacity * width],
            konst: vec![0.0; rows_capacity],
            mag: vec![0.0; rows_capacity],
            slack: vec![0.0; rows_capacity],
            upper: vec![0.0; rows_capacity],
            select: Buffer::with_capacity(width),
            snap_lam: vec![0.0; rows_capacity * width],
            snap_konst: vec![0.0; rows_capacity],
            snap_mag: vec![0.0; rows_capacity],
            snap_slack: vec![0.0; rows_capacity],
            snap_level: 0,
            snap_rows: 0,
            picks: Buffer::with_capacity(rows_capacity),
            ibp_z_lo: vec![0.0; width],
            ibp_z_hi: vec![0.0; width],
            ibp_lo: vec![0.0; width],
            ibp_hi: vec![0.0; width],
            in_mag: vec![0.0; inputs],
            scale: 0.0,
            allow: dot_allowance(terms),
            layers,
        }
    }

    /// How many output functionals fit at once.
    pub(super) fn functional_capacity(&self) -> usize {
        self.rows_capacity / 2
    }

    /// Sound bounds of the functionals over [lower, upper] into `out_lower`/`out_upper`
    /// (length: outputs, or q for rows), each intersected with interval propagation, and the
    /// plain interval propagation of the outputs (what [`super::NetworkBounds::ibp`] computes,
    /// bit for bit) into `ibp`. Allocation-free. Returns false, with the outputs incomplete,
    /// when a bound is not finite (the caller then falls back to plain interval propagation).
    ///
    /// The plain propagation shares the layers up to the first one that back-substitution
    /// tightens: until then both start from the same box, so they compute the same numbers.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn bound(
        &mut self,
        stages: &mut [Stage],
        lower: &[f64],
        upper: &[f64],
        functionals: Functionals<'_>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
        ibp: (&mut [f64], &mut [f64]),
    ) -> bool {
        self.bound_with_lines(stages, lower, upper, functionals, out_lower, out_upper, ibp, None)
    }

    /// [`Crown::bound`], and with `lines` the linear relaxation the output bounds come from
    /// (docs/method.md §8.3): for every z in [lower, upper] and every functional row c_i,
    /// `lower_slopes_i·z + lower_offsets_i ≤ c_i·f(z) ≤ upper_slopes_i·z + upper_offsets_i`
    /// in exact arithmetic on the returned numbers (slopes row-major, rows × inputs). The
    /// offsets carry every rounding allowance of the back-substitution (the slack of the
    /// variables' magnitudes over the box, the constant's sum, the underflow term), that is
    /// what [`Crown::concretise`] adds to the maximum of the slopes over the box; so the
    /// lines hold on the box only. The output bounds are the lines' extremes over the box
    /// intersected with interval propagation. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn bound_with_lines(
        &mut self,
        stages: &mut [Stage],
        lower: &[f64],
        upper: &[f64],
        functionals: Functionals<'_>,
        out_lower: &mut [f64],
        out_upper: &mut [f64],
        ibp: (&mut [f64], &mut [f64]),
        lines: Option<RowLines<'_>>,
    ) -> bool {
        let n_in = self.inputs;
        let (lower, upper) = (&lower[..n_in], &upper[..n_in]);
        self.scale = 0.0;
        for i in 0..n_in {
            self.in_mag[i] = lower[i].abs().max(upper[i].abs());
            self.scale = self.scale.max(self.in_mag[i]);
        }
        let last = self.layers.len() - 1;
        // whether the plain interval chain (in ibp_lo, ibp_hi) has left the refined one
        let mut apart = false;
        for k in 0..=last {
            let (done, rest) = self.layers.split_at_mut(k);
            let layer = &mut rest[0];
            let (src_lo, src_hi, src_mag) = match done.last() {
                None => (lower, upper, &self.in_mag[..]),
                Some(prev) => (&prev.a_lo[..], &prev.a_hi[..], &prev.a_mag[..]),
            };
            let (r, c) = (layer.rows, layer.cols);
            stages[k].affine.apply(src_lo, src_hi, &mut layer.z_lo, &mut layer.z_hi);
            let (z_lo, z_hi) = (&mut self.ibp_z_lo[..r], &mut self.ibp_z_hi[..r]);
            if apart {
                stages[k].affine.apply(&self.ibp_lo[..c], &self.ibp_hi[..c], z_lo, z_hi);
                activation_bounds(layer.activation, z_lo, z_hi, &mut self.ibp_lo[..r], &mut self.ibp_hi[..r]);
            } else {
                z_lo.copy_from_slice(&layer.z_lo);
                z_hi.copy_from_slice(&layer.z_hi);
            }
            layer.affine_allowance(src_mag, done.last().map(|prev| &prev.live[..]));
            if k > 0 && layer.activation != Activation::Linear && self.refine(k, lower, upper) && !apart {
                apart = true;
                let (z_lo, z_hi) = (&self.ibp_z_lo[..r], &self.ibp_z_hi[..r]);
                activation_bounds(self.layers[k].activation, z_lo, z_hi, &mut self.ibp_lo[..r], &mut self.ibp_hi[..r]);
            }
            let (done, rest) = self.layers.split_at_mut(k);
            match rest[0].prepare(done.last().map(|prev| &prev.live[..])) {
                Some(size) => self.scale = self.scale.max(size),
                None => return false,
            }
        }
        let out = &self.layers[last];
        let (ibp_lo, ibp_hi) = if apart { (&self.ibp_lo, &self.ibp_hi) } else { (&out.a_lo, &out.a_hi) };
        ibp.0[..out.rows].copy_from_slice(&ibp_lo[..out.rows]);
        ibp.1[..out.rows].copy_from_slice(&ibp_hi[..out.rows]);
        // output rows: +c then −c, in one pass (a pass costs about as much for one row as for
        // two, so mirroring −c from a snapshot would not pay off here)
        let q = match functionals {
            Functionals::Outputs => out.rows,
            Functionals::Rows(_, q) => q,
        };
        if 2 * q > self.rows_capacity {
            return false;
        }
        let n = 2 * q;
        let outs = out.rows;
        let from = match functionals {
            Functionals::Outputs if out.activation == Activation::Linear => {
                // c = e_i on the last (linear) stage: ±its weight rows, exactly
                self.select.clear();
                self.select.extend(0..outs);
                self.start_rows(last, n);
                last
            }
            _ => {
                // c on the live outputs (a dead output is exactly 0)
                for r in 0..n {
                    let sign = if r < q { 1.0 } else { -1.0 };
                    for (s, &j) in out.live.iter().enumerate() {
                        self.lam[s * n + r] = match functionals {
                            Functionals::Outputs if j == r % q => sign,
                            Functionals::Outputs => 0.0,
                            Functionals::Rows(c, _) => sign * c[(r % q) * outs + j],
                        };
                    }
                    self.konst[r] = 0.0;
                    self.mag[r] = 0.0;
                    self.slack[r] = 0.0;
                }
                last + 1
            }
        };
        if let Some(lines) = lines {
            // (back_substitute without a snapshot, the lines read off before concretising)
            self.descend(from, 0, n);
            self.read_lines(q, lines);
            self.concretise(n, lower, upper);
        } else {
            self.back_substitute(from, n, lower, upper, false);
        }
        let out = &self.layers[last];
        for i in 0..q {
            out_lower[i] = -self.upper[q + i];
            out_upper[i] = self.upper[i];
            if let Functionals::Outputs = functionals {
                // (f64::max/min keep the interval bound if a back-substituted one is NaN)
                out_lower[i] = out.a_lo[i].max(out_lower[i]);
                out_upper[i] = out.a_hi[i].min(out_upper[i]);
            }
        }
        true
    }

    /// Pre-activation bounds of layer k's non-affine neurons by back-substitution, intersected
    /// with the interval bounds already in z_lo, z_hi (returns whether any became tighter): first the upper bounds, then the lower
    /// bounds of the neurons whose activation is not constant below their new upper bound. For
    /// the others (relu with u ≤ 0, for instance) φ is constant on [l, u] whatever l, so a
    /// tighter l would change neither the activation bounds nor the (exact) lines; z_lo keeps
    /// its interval value, which is sound.
    fn refine(&mut self, k: usize, lower: &[f64], upper: &[f64]) -> bool {
        self.select.clear();
        let layer = &self.layers[k];
        for j in 0..layer.rows {
            if !relaxation::is_affine_on(layer.activation, layer.z_lo[j], layer.z_hi[j]) {
                self.select.push(j);
            }
        }
        if self.select.is_empty() {
            return false;
        }
        let mut tighter = false;
        let n = self.select.len();
        self.start_rows(k, n);
        self.back_substitute(k, n, lower, upper, true);
        let layer = &mut self.layers[k];
        let act = layer.activation;
        let mut kept = 0;
        self.picks.clear();
        for s in 0..n {
            let j = self.select[s];
            tighter |= self.upper[s] < layer.z_hi[j];
            // (f64::min keeps the interval bound if a back-substituted one is NaN)
            layer.z_hi[j] = layer.z_hi[j].min(self.upper[s]);
            if !relaxation::is_constant_below(act, layer.z_hi[j]) {
                self.select[kept] = j;
                self.picks.push(s);
                kept += 1;
            }
        }
        self.select.truncate(kept);
        if kept == 0 {
            return tighter;
        }
        self.mirror(lower, upper);
        let layer = &mut self.layers[k];
        for (s, &j) in self.select.iter().enumerate() {
            tighter |= -self.upper[s] > layer.z_lo[j];
            layer.z_lo[j] = layer.z_lo[j].max(-self.upper[s]);
        }
        tighter
    }

    /// The `n` rows ← e_j on z of layer k for the neurons j in `select`, then (when n is twice
    /// their number) −e_j for the same neurons, written as the rows of ±Ŵ_k on the live
    /// neurons of layer k − 1's output (or the inputs) — exact: the product by ±1 is, and a
    /// dead neuron's term is exactly 0 — with the constants ±b_j and the allowances t_affine_j.
    fn start_rows(&mut self, k: usize, n: usize) {
        let (below, rest) = self.layers.split_at(k);
        let layer = &rest[0];
        let (rows, select) = (layer.rows, &self.select[..]);
        let count = select.len();
        let mut put = |s: usize, i: usize| {
            let col = &layer.wt[i * rows..(i + 1) * rows];
            let out = &mut self.lam[s * n..(s + 1) * n];
            for (r, &j) in select.iter().enumerate() {
                out[r] = col[j];
            }
            for (r, &j) in select.iter().enumerate().take(n - count) {
                out[count + r] = -col[j];
            }
        };
        match below.last() {
            None => (0..layer.cols).for_each(|i| put(i, i)),
            Some(prev) => prev.live.iter().enumerate().for_each(|(s, &i)| put(s, i)),
        }
        for r in 0..n {
            let (j, sign) = if r < count { (select[r], 1.0) } else { (select[r - count], -1.0) };
            self.konst[r] = sign * layer.b[j];
            self.mag[r] = layer.b[j].abs();
            self.slack[r] = layer.t_affine[j];
        }
    }

    /// Back-substitutes the negations of the snapshot's rows `picks` (in that order): the rows
    /// −c for the rows c of the last back-substitution with a snapshot, which on every level
    /// above the snapshot are exactly the negations of the rows of c (below).
    fn mirror(&mut self, lower: &[f64], upper: &[f64]) {
        let (level, old) = (self.snap_level, self.snap_rows);
        let n = self.picks.len();
        let entries = if level == 0 { self.inputs } else { self.layers[level - 1].live.len() };
        for e in 0..entries {
            let (from, to) = (&self.snap_lam[e * old..(e + 1) * old], &mut self.lam[e * n..(e + 1) * n]);
            for (v, &s) in to.iter_mut().zip(self.picks.iter()) {
                *v = -from[s];
            }
        }
        for (r, &s) in self.picks.iter().enumerate() {
            self.konst[r] = -self.snap_konst[s];
            self.mag[r] = self.snap_mag[s];
            self.slack[r] = self.snap_slack[s];
        }
        self.back_substitute(level, n, lower, upper, false);
    }

    /// Back-substitutes the `n` rows of `lam`, which live on the (live neurons of the) output
    /// of layer `from − 1`, down to the input, and writes their rigorous upper bounds over the
    /// box to `upper`. With `snapshot`, the rows are also saved on the first level where the
    /// sign of an entry matters (a layer with a neuron of two lines, or the input box): above
    /// it every step is odd in the row (a fixed line per neuron, products, sums; round to
    /// nearest is symmetric), so the rows −c there are exactly the negated rows of c, with
    /// the same magnitudes and slack ([`Crown::mirror`]).
    fn back_substitute(&mut self, from: usize, n: usize, lower: &[f64], upper: &[f64], snapshot: bool) {
        if snapshot {
            let level = (0..from).rev().find(|&k| self.layers[k].two_lines).map_or(0, |k| k + 1);
            self.descend(from, level, n);
            let entries = if level == 0 { self.inputs } else { self.layers[level - 1].live.len() };
            self.snap_lam[..entries * n].copy_from_slice(&self.lam[..entries * n]);
            self.snap_konst[..n].copy_from_slice(&self.konst[..n]);
            self.snap_mag[..n].copy_from_slice(&self.mag[..n]);
            self.snap_slack[..n].copy_from_slice(&self.slack[..n]);
            (self.snap_level, self.snap_rows) = (level, n);
            self.descend(level, 0, n);
        } else {
            self.descend(from, 0, n);
        }
        self.concretise(n, lower, upper);
    }

    /// The `n` rows of `lam`, on the output of layer `from − 1`, back through the layers
    /// from − 1, …, to: onto the output of layer to − 1 (the inputs for 0).
    fn descend(&mut self, from: usize, to: usize, n: usize) {
        let (konst, mag, slack) = (&mut self.konst[..n], &mut self.mag[..n], &mut self.slack[..n]);
        for k in (to..from).rev() {
            let layer = &self.layers[k];
            let live = layer.live.len();
            let lam = &mut self.lam[..live * n];
            if layer.activation != Activation::Linear {
                for (p, lam_p) in lam.chunks_exact_mut(n).enumerate() {
                    let line = layer.live_lines[p];
                    let (b, t) = (layer.live_b[p], layer.live_t[p]);
                    let (alpha, beta) = (line.upper_slope, line.upper_offset);
                    if (alpha, beta) == (line.lower_slope, line.lower_offset) {
                        // one line, φ affine on the bounds: μ = Λ α, constant += Λ β; for α = 1,
                        // β = 0 (an active relu) μ = Λ and Λ β = 0 exactly
                        let identity = alpha == 1.0 && beta == 0.0;
                        for q in 0..n {
                            let m = lam_p[q];
                            let (mu, cb) = if identity { (m, 0.0) } else { (m * alpha, m * beta) };
                            let mb = mu * b;
                            konst[q] = konst[q] + cb + mb;
                            mag[q] = mag[q] + cb.abs() + mb.abs();
                            slack[q] += mu.abs() * t;
                            lam_p[q] = mu;
                        }
                        continue;
                    }
                    for q in 0..n {
                        let m = lam_p[q];
                        let (alpha, beta) = if m >= 0.0 {
                            (line.upper_slope, line.upper_offset)
                        } else {
                            (line.lower_slope, line.lower_offset)
                        };
                        let cb = m * beta;
                        let mu = m * alpha;
                        let mb = mu * b;
                        konst[q] = konst[q] + cb + mb;
                        mag[q] = mag[q] + cb.abs() + mb.abs();
                        slack[q] += mu.abs() * t;
                        lam_p[q] = mu;
                    }
                }
            } else {
                for (p, lam_p) in lam.chunks_exact(n).enumerate() {
                    let (b, t) = (layer.live_b[p], layer.live_t[p]);
                    for q in 0..n {
                        let m = lam_p[q];
                        let mb = m * b;
                        konst[q] += mb;
                        mag[q] += mb.abs();
                        slack[q] += m.abs() * t;
                    }
                }
            }
            let sources = if k == 0 { self.inputs } else { self.layers[k - 1].live.len() };
            product(&layer.packed[..sources * live], lam, &mut self.next[..sources * n], live, n);
            core::mem::swap(&mut self.lam, &mut self.next);
        }
    }

    /// The `2 q` rows of `lam` on the inputs (+c_i then −c_i) as lines: row i's slopes and
    /// the offset that bounds its constant with every allowance of [`Crown::concretise`]
    /// (the same numbers, without the term of the inputs).
    fn read_lines(&self, q: usize, lines: RowLines<'_>) {
        let n = 2 * q;
        let n_in = self.inputs;
        let g = self.allow;
        let tiny = 1e-290 * (1.0 + self.scale);
        let offset = |r: usize| {
            let slack = (self.slack[r] * (1.0 + g)).next_up();
            let sum = (self.konst[r] + slack).next_up();
            let allowance = (g * self.mag[r]).next_up();
            ((sum + allowance).next_up() + tiny).next_up()
        };
        for i in 0..q {
            for s in 0..n_in {
                lines.upper_slopes[i * n_in + s] = self.lam[s * n + i];
                lines.lower_slopes[i * n_in + s] = -self.lam[s * n + q + i];
            }
            lines.upper_offsets[i] = offset(i);
            lines.lower_offsets[i] = -offset(q + i);
        }
    }

    /// The upper bounds over the box of the `n` rows of `lam`, on the inputs, into `upper`:
    /// max of Λ x, then the allowances.
    fn concretise(&mut self, n: usize, lower: &[f64], upper: &[f64]) {
        let (konst, mag, slack) = (&mut self.konst[..n], &mut self.mag[..n], &mut self.slack[..n]);
        let n_in = self.inputs;
        for (i, lam_i) in self.lam[..n_in * n].chunks_exact(n).enumerate() {
            let (lo, up) = (lower[i], upper[i]);
            for q in 0..n {
                let v = lam_i[q];
                let term = if v >= 0.0 { v * up } else { v * lo };
                konst[q] += term;
                mag[q] += term.abs();
            }
        }
        let g = self.allow;
        let tiny = 1e-290 * (1.0 + self.scale);
        for q in 0..n {
            let slack = (slack[q] * (1.0 + g)).next_up();
            let sum = (konst[q] + slack).next_up();
            let allowance = (g * mag[q]).next_up();
            self.upper[q] = ((sum + allowance).next_up() + tiny).next_up();
        }
    }
}

/// [`Activation::bounds_slice`]: the enclosure of φ over each [lo, hi]; for relu its
/// (max(lo, 0), max(hi, 0)) written out, the same numbers without a call per neuron.
#[inline]
fn activation_bounds(act: Activation, lo: &[f64], hi: &[f64], out_lo: &mut [f64], out_hi: &mut [f64]) {
    if act == Activation::Relu {
        for (o, z) in out_lo.iter_mut().zip(lo) {
            *o = z.max(0.0);
        }
        for (o, z) in out_hi.iter_mut().zip(hi) {
            *o = z.max(0.0);
        }
    } else {
        act.bounds_slice(lo, hi, out_lo, out_hi);
    }
}

/// `next[s * n + q] = Σ_p packed[s * live + p] · lam[p * n + q]` for every source s and row q,
/// each sum in increasing p (the order a row-by-row product would use), in blocks of rows
/// held in registers.
#[inline]
fn product(packed: &[f64], lam: &[f64], next: &mut [f64], live: usize, n: usize) {
    if live == 0 {
        next.iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    for (weights, out) in packed.chunks_exact(live).zip(next.chunks_exact_mut(n)) {
        let mut q = 0;
        while q + 8 <= n {
            block::<8>(weights, lam, n, q, out);
            q += 8;
        }
        if q + 4 <= n {
            block::<4>(weights, lam, n, q, out);
            q += 4;
        }
        if q + 2 <= n {
            block::<2>(weights, lam, n, q, out);
            q += 2;
        }
        if q < n {
            block::<1>(weights, lam, n, q, out);
        }
    }
}

/// Rows q..q + B of one source's entry of [`product`].
#[inline(always)]
fn block<const B: usize>(weights: &[f64], lam: &[f64], n: usize, q: usize, out: &mut [f64]) {
    let mut acc = [0.0f64; B];
    for (&w, lam_p) in weights.iter().zip(lam.chunks_exact(n)) {
        let m: &[f64; B] = lam_p[q..q + B].try_into().expect("B entries");
        for t in 0..B {
            acc[t] += w * m[t];
        }
    }
    out[q..q + B].copy_from_slice(&acc);
}

impl Layer {
    /// t_affine_j ≥ γ_r (|Ŵ| â)_j + (E â)_j + b_err_j for the input magnitudes â, the sums
    /// over the live inputs `sources` (None: all inputs): a dead input is exactly 0, so no
    /// rounding of its coefficient and no error of its weights reaches the bound.
    fn affine_allowance(&mut self, src_mag: &[f64], sources: Option<&[usize]>) {
        let (r, c) = (self.rows, self.cols);
        let g = dot_allowance(r);
        let sum_up = 1.0 + dot_allowance(c);
        // Σ_i over the inputs in increasing order, all rows at once
        let (s, e) = (&mut self.t_affine[..r], &mut self.scratch[..r]);
        s.iter_mut().for_each(|v| *v = 0.0);
        e.iter_mut().for_each(|v| *v = 0.0);
        let mut add = |i: usize| {
            let m = src_mag[i];
            let abs_col = &self.abs_wt[i * r..(i + 1) * r];
            for j in 0..r {
                s[j] += abs_col[j] * m;
            }
            if !self.err_t.is_empty() {
                let err_col = &self.err_t[i * r..(i + 1) * r];
                for j in 0..r {
                    e[j] += err_col[j] * m;
                }
            }
        };
        match sources {
            None => (0..c).for_each(&mut add),
            Some(live) => live.iter().for_each(|&i| add(i)),
        }
        for j in 0..r {
            s[j] = ((g * s[j] + e[j]) * sum_up + self.b_err[j]).next_up() * (1.0 + 4.0 * UNIT);
        }
    }

    /// Lines, activation bounds and the full allowance from the (final) z bounds, then the
    /// live neurons and the packed weights (`below`: the live neurons of the layer below, None
    /// for the first layer). Returns the largest magnitude of a bound, or None when a bound is
    /// not finite.
    fn prepare(&mut self, below: Option<&[usize]>) -> Option<f64> {
        let act = self.activation;
        activation_bounds(act, &self.z_lo, &self.z_hi, &mut self.a_lo, &mut self.a_hi);
        let mut finite = true;
        let mut size = 0.0f64;
        let dead = Lines { lower_slope: 0.0, lower_offset: 0.0, upper_slope: 0.0, upper_offset: 0.0 };
        let identity = Lines { lower_slope: 1.0, lower_offset: 0.0, upper_slope: 1.0, upper_offset: 0.0 };
        self.two_lines = false;
        self.live.clear();
        self.live_lines.clear();
        self.live_b.clear();
        self.live_t.clear();
        for j in 0..self.rows {
            let (l, u) = (self.z_lo[j], self.z_hi[j]);
            finite &= l.is_finite() && u.is_finite() && l <= u;
            self.a_mag[j] = self.a_lo[j].abs().max(self.a_hi[j].abs());
            size = size.max(self.a_mag[j]).max(l.abs()).max(u.abs());
            let (lines, t) = if act != Activation::Linear {
                let lines = relaxation::lines(act, l, u);
                if lines == dead {
                    continue;
                }
                let z_mag = l.abs().max(u.abs());
                (lines, ((2.0 * UNIT * z_mag).next_up() + self.t_affine[j]).next_up())
            } else {
                (identity, self.t_affine[j])
            };
            self.two_lines |= (lines.lower_slope, lines.lower_offset) != (lines.upper_slope, lines.upper_offset);
            self.live.push(j);
            self.live_lines.push(lines);
            self.live_b.push(self.b[j]);
            self.live_t.push(t);
        }
        let below_same = below.is_none_or(|b| b == &self.packed_below[..]);
        if below_same && *self.live == *self.packed_live {
            return (finite && size.is_finite()).then_some(size);
        }
        self.packed_live.clear();
        self.packed_live.extend_from_slice(&self.live);
        self.packed_below.clear();
        self.packed_below.extend_from_slice(below.unwrap_or(&[]));
        let (r, live) = (self.rows, self.live.len());
        let mut pack = |s: usize, i: usize| {
            let (col, out) = (&self.wt[i * r..(i + 1) * r], &mut self.packed[s * live..(s + 1) * live]);
            for (p, &j) in self.live.iter().enumerate() {
                out[p] = col[j];
            }
        };
        match below {
            None => (0..self.cols).for_each(|i| pack(i, i)),
            Some(sources) => sources.iter().enumerate().for_each(|(s, &i)| pack(s, i)),
        }
        (finite && size.is_finite()).then_some(size)
    }
}
