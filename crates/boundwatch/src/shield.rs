//! Runtime assurance (docs/method.md §8.2): a simplex-style shield that accepts a candidate command
//! (for example a network controller's) only when it is provably recoverable by a backup
//! controller, and otherwise applies the backup.
//!
//! # The check
//!
//! Plant (the [`Model`]'s): x⁺ = A x + B a + ω with ω ∈ W = \[w\] + E\[d\] (the disturbance box),
//! a the applied command (B = `coupling.b`). Given a sound box X_t ∋ x\[t\], a
//! candidate command a_c, a backup policy b (a constant command, or a clipped affine feedback
//! b(x) = clip(K x + k)), the enforced safety constraints S, a terminal set T, declared
//! invariants I of the true plant and a horizon H, the shield computes the tube
//!
//! ```text
//! R_1     = (A X_t + B a_c + W) ∩ I,
//! R_{k+1} = (A R_k + B U_k + W) ∩ I,   U_k ⊇ { b(x) : x ∈ R_k },   k = 1, 2, …
//! ```
//!
//! in outward-rounded interval arithmetic ([`SoundAffine`], with the error radii of Â and B̂
//! of a discretised plant), and **accepts** a_c iff for some
//! K ≤ H every R_1 … R_K satisfies every constraint of S (verdict `Safe`) and R_K satisfies
//! every constraint of T. The scan stops at the first R_k that leaves S (reject) or enters T
//! (accept). A box that the invariants make empty (which the truth cannot be in) rejects.
//!
//! # The run-time rule
//!
//! - accepted: apply a_c and store the tube R_1 … R_K with its command boxes U_1 … U_{K−1};
//! - rejected: apply the backup. If a stored tube is being followed (x\[t\] ∈ R_j, j < K), the
//!   backup's command is computed at a point of X_t ∩ R_j and then clamped into U_j (so it
//!   lies in U_j exactly), and the tube advances to R_{j+1}. Otherwise the shield tries a
//!   fresh tube "backup now, backup afterwards" from X_t (R_1 with U_0 ⊇ b(X_t)); if it
//!   reaches T safely it becomes the stored tube. Once a tube has reached R_K ⊆ T the shield
//!   is in the terminal set and applies the backup until a fresh check accepts a candidate.
//!
//! # The guarantee (by induction), and its assumptions
//!
//! Assumptions: (A1) every X_t given to [`Shield::decide`] contains the true x\[t\] (the
//! observer's soundness: the model's bounds hold); (A2) the true plant follows the model
//! with ω\[t\] ∈ W, the applied command being exactly the one the shield returned; (A3) the
//! true state satisfies the declared invariants I at every step; (A4) from any state in T,
//! applying the backup forever (its command computed from any point of a sound state box)
//! keeps the true state in S; (A5) the start is recoverable: x\[0\] ∈ S and the first call
//! certifies (it accepts, or its fresh backup tube reaches T).
//!
//! Claim: x\[t\] ∈ S for every t. Induction hypothesis at step t: there is a certificate,
//! either a stored tube with x\[t\] ∈ R_j ⊆ S (j ≤ K, R_K ⊆ T, R_{i+1} ⊇ the one-step image of
//! R_i under any command in U_i) or "x[t'] ∈ T for some t' ≤ t and only backup commands
//! since". Step: if a_c is accepted, x\[t+1\] ∈ R_1 by (A1)–(A3) (the image of X_t ∋ x\[t\] under
//! a_c, intersected with I which the truth satisfies), and the new tube is a certificate
//! with j = 1. If rejected and a tube is followed, the applied command lies in U_j, so
//! x[t+1] ∈ R_{j+1} (the same argument), j + 1 ≤ K; at j = K, x ∈ R_K ⊆ T and (A4) carries
//! the claim for as long as the backup is applied. A fresh backup tube is a certificate
//! like an accepted one. In every case the certified set lies in S, so x[t+1] ∈ S. When no
//! certificate exists (the start was not recoverable, or an assumption failed) the shield
//! still applies the backup but reports `certified: false`: it then claims nothing.
//!
//! Rounding: every box is computed by the outward-rounded kernel, so "R ⊆ S" on the computed
//! box implies it for the exact image; the command handed to the plant is the f64 value the
//! tube was built with (a point, or a point inside U_j), so (A2) is about that exact value.
//!
//! Per decision nothing is allocated: the tubes live in buffers sized at construction.

use crate::check::{check_box, check_finite};
use crate::error::{Error, Result};
use crate::interval::{Intervals, SoundAffine};
use crate::monitor::{Constraint, ConstraintKind, Verdict};
use crate::system::{row_major, Model};
use alloc::{boxed::Box, format, string::String, vec, vec::Vec};
use serde::{Deserialize, Serialize};

/// The backup controller of the `[shield]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Backup {
    /// A constant command (for the ACC: full braking).
    Constant {
        /// The command (one entry per network output).
        command: Vec<f64>,
    },
    /// clip(K x + k, lower, upper): `gain` K (commands × states, rows), `offset` k.
    Affine {
        /// K (commands × states), by rows.
        gain: Vec<Vec<f64>>,
        /// k (commands).
        offset: Vec<f64>,
        /// Lower actuator limit of each command.
        lower: Vec<f64>,
        /// Upper actuator limit of each command.
        upper: Vec<f64>,
    },
}

/// The `[shield]` section of a system file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShieldSpec {
    /// The longest tube checked, in steps (the backup must reach the terminal set within it).
    pub horizon: usize,
    /// Names of the `[[safety]]` constraints the shield enforces (empty: all of them).
    #[serde(default)]
    pub enforce: Vec<String>,
    /// The backup controller.
    pub backup: Backup,
    /// The terminal set T: a box in which the backup is known to keep the enforced
    /// constraints forever (assumption A4); every constraint must hold.
    #[serde(default)]
    pub terminal: Vec<Constraint>,
    /// Declared invariants of the true plant (`kind = "state"` only), intersected into every
    /// prediction; sound only when the true plant satisfies them (assumption A3).
    #[serde(default, rename = "invariant")]
    pub invariants: Vec<Constraint>,
}

/// Largest accepted horizon: a bound on the tube buffers (n · horizon f64 each).
pub const MAX_HORIZON: usize = 1_000_000;

impl ShieldSpec {
    /// Checks the section against the model and the file's safety constraints; `at` prefixes
    /// the key paths in errors.
    pub fn validate(&self, model: &Model, safety: &[Constraint], at: &str) -> Result<()> {
        let (n, p) = (model.n(), model.p());
        let outs = model.coupling.network.outputs();
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(Error::invalid(
                format!("{at}.horizon"),
                format!("must be between 1 and {MAX_HORIZON} steps, got {}", self.horizon),
            ));
        }
        for (i, name) in self.enforce.iter().enumerate() {
            if !safety.iter().any(|c| &c.name == name) {
                return Err(Error::invalid(
                    format!("{at}.enforce[{i}]"),
                    format!("names no [[safety]] constraint: '{name}'"),
                ));
            }
        }
        if self.enforced(safety).is_empty() {
            return Err(Error::invalid(format!("{at}.enforce"), "no safety constraint to enforce: add [[safety]]"));
        }
        let clip = model.coupling.output_clip;
        let in_clip = |key: &str, v: &[f64]| -> Result<()> {
            if let Some((lo, hi)) = clip {
                if let Some(i) = v.iter().position(|c| *c < lo || *c > hi) {
                    return Err(Error::invalid(
                        format!("{at}.backup.{key}[{i}]"),
                        format!("{} lies outside the actuator range network.clip = [{lo}, {hi}]", v[i]),
                    ));
                }
            }
            Ok(())
        };
        match &self.backup {
            Backup::Constant { command } => {
                if command.len() != outs {
                    return Err(Error::invalid(
                        format!("{at}.backup.command"),
                        format!("has {} entries, expected {outs} (the network's outputs)", command.len()),
                    ));
                }
                check_finite(&format!("{at}.backup.command"), command)?;
                in_clip("command", command)?;
            }
            Backup::Affine { gain, offset, lower, upper } => {
                let k = crate::system::matrix_from_rows(&format!("{at}.backup.gain"), gain)?;
                if k.nrows() != outs || k.ncols() != n {
                    return Err(Error::invalid(
                        format!("{at}.backup.gain"),
                        format!("must be {outs}×{n} (network outputs × states), got {}×{}", k.nrows(), k.ncols()),
                    ));
                }
                if offset.len() != outs {
                    return Err(Error::invalid(
                        format!("{at}.backup.offset"),
                        format!("has {} entries, expected {outs}", offset.len()),
                    ));
                }
                check_finite(&format!("{at}.backup.offset"), offset)?;
                check_box(&format!("{at}.backup"), lower, upper, outs)?;
                in_clip("lower", lower)?;
                in_clip("upper", upper)?;
            }
        }
        if self.terminal.is_empty() {
            return Err(Error::invalid(
                format!("{at}.terminal"),
                "is empty: give the set where the backup is known to stay safe forever",
            ));
        }
        for (i, c) in self.terminal.iter().enumerate() {
            c.validate(n, p, &format!("{at}.terminal[{i}] ({})", c.name))?;
        }
        for (i, c) in self.invariants.iter().enumerate() {
            let key = format!("{at}.invariant[{i}] ({})", c.name);
            c.validate(n, p, &key)?;
            if !matches!(c.kind, ConstraintKind::State { .. }) {
                return Err(Error::invalid(key, "only kind = \"state\" invariants can be intersected into a box"));
            }
        }
        Ok(())
    }

    /// The safety constraints the shield enforces (all when `enforce` is empty).
    pub fn enforced(&self, safety: &[Constraint]) -> Vec<Constraint> {
        safety.iter().filter(|c| self.enforce.is_empty() || self.enforce.contains(&c.name)).cloned().collect()
    }
}

/// The backup policy, compiled.
#[derive(Debug, Clone)]
enum Policy {
    /// The command and the offset box B a + W, computed once.
    Constant { command: Vec<f64>, offset_lower: Vec<f64>, offset_upper: Vec<f64> },
    /// K x + k as a sound affine map, then the clip.
    Affine { map: Box<SoundAffine>, lower: Vec<f64>, upper: Vec<f64> },
}

/// What [`Shield::decide`] chose for this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision<'a> {
    /// The candidate was proven recoverable and is the command.
    pub accept: bool,
    /// The command to apply (the candidate, or the backup's).
    pub command: &'a [f64],
    /// A certificate covers this step (the guarantee of the module doc applies); false only
    /// when no tube has ever certified the state (an unrecoverable start).
    pub certified: bool,
    /// Steps until the certified tube reaches the terminal set (0 inside it).
    pub steps_to_terminal: usize,
}

/// One tube: R_1 … R_len (row-major, n per step) and the command boxes U_k used from R_k.
#[derive(Debug, Clone)]
struct Tube {
    lower: Vec<f64>,
    upper: Vec<f64>,
    u_lower: Vec<f64>,
    u_upper: Vec<f64>,
    /// Number of valid steps (R_len ⊆ T).
    len: usize,
}

impl Tube {
    fn new(n: usize, m: usize, horizon: usize) -> Self {
        Tube {
            lower: vec![0.0; n * horizon],
            upper: vec![0.0; n * horizon],
            u_lower: vec![0.0; m * horizon],
            u_upper: vec![0.0; m * horizon],
            len: 0,
        }
    }
}

/// Where the shield stands in its certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Nothing certified yet (or since an unrecoverable step).
    None,
    /// The true state lies in R_next of the stored tube (1-based).
    Following { next: usize },
    /// The stored tube reached T; the backup applies until a candidate is accepted.
    Terminal,
}

/// The run-time shield. Owns its buffers; [`Shield::decide`] allocates nothing.
#[derive(Debug, Clone)]
pub struct Shield {
    n: usize,
    m: usize,
    horizon: usize,
    a_map: SoundAffine,
    b_map: SoundAffine,
    /// C with offset [v], for output constraints (None when there are none).
    c_map: Option<SoundAffine>,
    w_lower: Vec<f64>,
    w_upper: Vec<f64>,
    policy: Policy,
    enforced: Vec<Constraint>,
    terminal: Vec<Constraint>,
    /// (state, lower, upper) of each invariant.
    invariants: Vec<(usize, f64, f64)>,
    v_lower: Vec<f64>,
    v_upper: Vec<f64>,
    stored: Tube,
    scratch: Tube,
    mode: Mode,
    command: Vec<f64>,
    // buffers
    off_lower: Vec<f64>,
    off_upper: Vec<f64>,
    u_lower: Vec<f64>,
    u_upper: Vec<f64>,
    y_lower: Vec<f64>,
    y_upper: Vec<f64>,
    point: Vec<f64>,
}

/// U ⊇ { clip(K x + k) : x ∈ [x_lower, x_upper] } into u_lower/u_upper, with `map` = K x + k
/// and the clip [lower, upper]: the clip is monotone, so clipping the bounds bounds the
/// clipped values.
fn affine_backup(
    map: &mut SoundAffine,
    lower: &[f64],
    upper: &[f64],
    x_lower: &[f64],
    x_upper: &[f64],
    u_lower: &mut [f64],
    u_upper: &mut [f64],
) {
    map.apply(x_lower, x_upper, u_lower, u_upper);
    for j in 0..u_lower.len() {
        u_lower[j] = u_lower[j].clamp(lower[j], upper[j]);
        u_upper[j] = u_upper[j].clamp(lower[j], upper[j]);
    }
}

/// Why a tube failed, or how long it is.
enum TubeOutcome {
    /// R_len ⊆ T after `len` steps, all inside S.
    Reaches(usize),
    Fails,
}

impl Shield {
    /// Compiles the shield for `model`: `spec` validated against it and `safety` (the file's
    /// `[[safety]]` list, of which `spec.enforce` picks the enforced constraints).
    pub fn new(model: &Model, safety: &[Constraint], spec: &ShieldSpec) -> Result<Shield> {
        spec.validate(model, safety, "shield")?;
        let (n, p) = (model.n(), model.p());
        let m = model.coupling.network.outputs();
        let w = model.disturbance_box();
        let zeros = vec![0.0; n];
        // Â and B̂ with their error radii: the exact matrices are within them (a discretised plant)
        let a_map = SoundAffine::with_error(n, n, &row_major(&model.a), &zeros, &row_major(&model.a_error), &[]);
        let mut b_map =
            SoundAffine::with_error(n, m, &row_major(&model.coupling.b), &zeros, &row_major(&model.b_error), &[]);
        let policy = match &spec.backup {
            Backup::Constant { command } => {
                let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
                b_map.apply_with_offset(command, command, Some((&w.lower, &w.upper)), &mut lo, &mut hi);
                Policy::Constant { command: command.clone(), offset_lower: lo, offset_upper: hi }
            }
            Backup::Affine { gain, offset, lower, upper } => {
                let flat: Vec<f64> = gain.iter().flatten().copied().collect();
                Policy::Affine {
                    map: Box::new(SoundAffine::new(m, n, &flat, offset)),
                    lower: lower.clone(),
                    upper: upper.clone(),
                }
            }
        };
        let enforced = spec.enforced(safety);
        let needs_output =
            enforced.iter().chain(&spec.terminal).any(|c| matches!(c.kind, ConstraintKind::Output { .. }));
        let c_map = needs_output.then(|| SoundAffine::new(p, n, &row_major(&model.c), &vec![0.0; p]));
        let invariants = spec
            .invariants
            .iter()
            .filter_map(|c| match c.kind {
                ConstraintKind::State { state, lower, upper } => Some((state, lower, upper)),
                _ => None,
            })
            .collect();
        let horizon = spec.horizon;
        Ok(Shield {
            n,
            m,
            horizon,
            a_map,
            b_map,
            c_map,
            w_lower: w.lower,
            w_upper: w.upper,
            policy,
            enforced,
            terminal: spec.terminal.clone(),
            invariants,
            v_lower: model.bounds.v.lower.clone(),
            v_upper: model.bounds.v.upper.clone(),
            stored: Tube::new(n, m, horizon),
            scratch: Tube::new(n, m, horizon),
            mode: Mode::None,
            command: vec![0.0; m],
            off_lower: vec![0.0; n],
            off_upper: vec![0.0; n],
            u_lower: vec![0.0; m],
            u_upper: vec![0.0; m],
            y_lower: vec![0.0; p],
            y_upper: vec![0.0; p],
            point: vec![0.0; n],
        })
    }

    /// Forgets the stored certificate (a new run).
    pub fn reset(&mut self) {
        self.mode = Mode::None;
        self.stored.len = 0;
    }

    /// Number of commands (the network's outputs).
    pub fn commands(&self) -> usize {
        self.m
    }

    /// The enforced safety constraints.
    pub fn enforced(&self) -> &[Constraint] {
        &self.enforced
    }

    /// Decides the command for this step from a sound box `[x_lower, x_upper]` ∋ x\[t\] and the
    /// `candidate` command. The returned command is what the plant must receive (assumption
    /// A2 of the module doc). Errors (wrong lengths, NaN/Inf, lower > upper) leave the shield
    /// unchanged. Allocation-free.
    pub fn decide(&mut self, x_lower: &[f64], x_upper: &[f64], candidate: &[f64]) -> Result<Decision<'_>> {
        check_box("state", x_lower, x_upper, self.n)?;
        if candidate.len() != self.m {
            return Err(Error::invalid("candidate", format!("has {} entries, expected {}", candidate.len(), self.m)));
        }
        check_finite("candidate", candidate)?;
        // candidate now, backup afterwards
        self.b_map.apply_with_offset(
            candidate,
            candidate,
            Some((&self.w_lower, &self.w_upper)),
            &mut self.off_lower,
            &mut self.off_upper,
        );
        if let TubeOutcome::Reaches(len) = self.build_tube(x_lower, x_upper) {
            core::mem::swap(&mut self.stored, &mut self.scratch);
            self.stored.len = len;
            self.mode = Mode::Following { next: 1 };
            self.command.copy_from_slice(candidate);
            return Ok(self.decision(true, true, len));
        }
        // rejected: follow the stored tube, or certify a fresh backup tube
        match self.mode {
            Mode::Following { next } if next < self.stored.len => {
                let (n, m) = (self.n, self.m);
                let base = (next - 1) * n;
                for i in 0..n {
                    // X_t ∩ R_next contains the truth; its midpoint (or R's where the two only
                    // touch through rounding) is the point the backup reads
                    let lo = x_lower[i].max(self.stored.lower[base + i]);
                    let hi = x_upper[i].min(self.stored.upper[base + i]);
                    self.point[i] = if lo <= hi {
                        lo + 0.5 * (hi - lo)
                    } else {
                        self.stored.lower[base + i] + 0.5 * (self.stored.upper[base + i] - self.stored.lower[base + i])
                    };
                }
                self.backup_at_point();
                let ub = (next - 1) * m;
                for j in 0..m {
                    self.command[j] = self.command[j].max(self.stored.u_lower[ub + j]).min(self.stored.u_upper[ub + j]);
                }
                self.mode = Mode::Following { next: next + 1 };
                let left = self.stored.len - next;
                return Ok(self.decision(false, true, left));
            }
            Mode::Following { .. } => self.mode = Mode::Terminal,
            _ => {}
        }
        // a fresh tube "backup now": U_0 ⊇ b(X_t), then the same scan
        self.backup_offset(x_lower, x_upper);
        for i in 0..self.n {
            self.point[i] = x_lower[i] + 0.5 * (x_upper[i] - x_lower[i]);
        }
        self.backup_at_point();
        for j in 0..self.m {
            // max/min, not clamp: U may be NaN after an overflow (that tube then fails)
            self.command[j] = self.command[j].max(self.u_lower[j]).min(self.u_upper[j]);
        }
        if let TubeOutcome::Reaches(len) = self.build_tube(x_lower, x_upper) {
            core::mem::swap(&mut self.stored, &mut self.scratch);
            self.stored.len = len;
            self.mode = Mode::Following { next: 1 };
            return Ok(self.decision(false, true, len));
        }
        let certified = self.mode == Mode::Terminal;
        Ok(self.decision(false, certified, 0))
    }

    fn decision(&self, accept: bool, certified: bool, steps_to_terminal: usize) -> Decision<'_> {
        Decision { accept, command: &self.command, certified, steps_to_terminal }
    }

    /// The backup's command at `self.point` (plain floating point) into `self.command`.
    fn backup_at_point(&mut self) {
        match &mut self.policy {
            Policy::Constant { command, .. } => self.command.copy_from_slice(command),
            Policy::Affine { map, lower, upper } => {
                map.apply_point(&self.point, 0.0, &mut self.command);
                for j in 0..self.m {
                    // an overflowed K x + k (a state box near f64::MAX) reads the clip's midpoint
                    let c = self.command[j];
                    self.command[j] =
                        if c.is_nan() { lower[j] + 0.5 * (upper[j] - lower[j]) } else { c.clamp(lower[j], upper[j]) };
                }
            }
        }
    }

    /// The first step's offset of a fresh "backup now" tube: U ⊇ b([lower, upper]) into
    /// u_lower/u_upper, then B U + [w] into off_lower/off_upper.
    fn backup_offset(&mut self, lower: &[f64], upper: &[f64]) {
        self.backup_box(lower, upper);
        let (ul, uh) = (&self.u_lower, &self.u_upper);
        self.b_map.apply_with_offset(
            ul,
            uh,
            Some((&self.w_lower, &self.w_upper)),
            &mut self.off_lower,
            &mut self.off_upper,
        );
    }

    /// A box U ⊇ { b(x) : x ∈ [lower, upper] } into u_lower/u_upper.
    fn backup_box(&mut self, lower: &[f64], upper: &[f64]) {
        match &mut self.policy {
            Policy::Constant { command, .. } => {
                self.u_lower.copy_from_slice(command);
                self.u_upper.copy_from_slice(command);
            }
            Policy::Affine { map, lower: cl, upper: cu } => {
                affine_backup(map, cl, cu, lower, upper, &mut self.u_lower, &mut self.u_upper)
            }
        }
    }

    /// Builds R_1 = (A X + off) ∩ I and the backup steps after it into `scratch`, the first
    /// step's offset box (B a + W) already in off_lower/off_upper.
    fn build_tube(&mut self, x_lower: &[f64], x_upper: &[f64]) -> TubeOutcome {
        let (n, m) = (self.n, self.m);
        for k in 0..self.horizon {
            let (done, rest) = self.scratch.lower.split_at_mut(k * n);
            let (done_hi, rest_hi) = self.scratch.upper.split_at_mut(k * n);
            let (prev_lo, prev_hi) =
                if k == 0 { (x_lower, x_upper) } else { (&done[(k - 1) * n..], &done_hi[(k - 1) * n..]) };
            let (next_lo, next_hi) = (&mut rest[..n], &mut rest_hi[..n]);
            if k > 0 {
                // the backup from R_k: U_k, then the offset B U_k + W
                match &mut self.policy {
                    Policy::Constant { command, offset_lower, offset_upper } => {
                        self.off_lower.copy_from_slice(offset_lower);
                        self.off_upper.copy_from_slice(offset_upper);
                        self.scratch.u_lower[(k - 1) * m..k * m].copy_from_slice(command);
                        self.scratch.u_upper[(k - 1) * m..k * m].copy_from_slice(command);
                    }
                    Policy::Affine { map, lower, upper } => {
                        let (ul, uh) = (
                            &mut self.scratch.u_lower[(k - 1) * m..k * m],
                            &mut self.scratch.u_upper[(k - 1) * m..k * m],
                        );
                        affine_backup(map, lower, upper, prev_lo, prev_hi, ul, uh);
                        self.b_map.apply_with_offset(
                            ul,
                            uh,
                            Some((&self.w_lower, &self.w_upper)),
                            &mut self.off_lower,
                            &mut self.off_upper,
                        );
                    }
                }
            }
            self.a_map.apply_with_offset(prev_lo, prev_hi, Some((&self.off_lower, &self.off_upper)), next_lo, next_hi);
            for &(state, lower, upper) in &self.invariants {
                next_lo[state] = next_lo[state].max(lower);
                next_hi[state] = next_hi[state].min(upper);
            }
            // an empty box (or NaN from an overflow) certifies nothing
            if next_lo.iter().zip(next_hi.iter()).any(|(l, h)| !(l.is_finite() && h.is_finite()) || l > h) {
                return TubeOutcome::Fails;
            }
            if let Some(c_map) = &mut self.c_map {
                c_map.apply_with_offset(
                    next_lo,
                    next_hi,
                    Some((&self.v_lower, &self.v_upper)),
                    &mut self.y_lower,
                    &mut self.y_upper,
                );
            }
            let (yl, yh) = (&self.y_lower, &self.y_upper);
            if self.enforced.iter().any(|c| {
                c.verdict(Intervals::from_parts(next_lo, next_hi), Intervals::from_parts(yl, yh)) != Verdict::Safe
            }) {
                return TubeOutcome::Fails;
            }
            if self.terminal.iter().all(|c| {
                c.verdict(Intervals::from_parts(next_lo, next_hi), Intervals::from_parts(yl, yh)) == Verdict::Safe
            }) {
                return TubeOutcome::Reaches(k + 1);
            }
        }
        TubeOutcome::Fails
    }

    /// Whether the backup alone certifies the box (a recoverable state, assumption A5):
    /// the fresh "backup now" tube reaches T inside S. Does not change the stored tube.
    pub fn recoverable(&mut self, x_lower: &[f64], x_upper: &[f64]) -> Result<bool> {
        check_box("state", x_lower, x_upper, self.n)?;
        self.backup_offset(x_lower, x_upper);
        Ok(matches!(self.build_tube(x_lower, x_upper), TubeOutcome::Reaches(_)))
    }

    /// The backup's command for a sound box (at its midpoint, inside the backup's clip).
    pub fn backup_command(&mut self, x_lower: &[f64], x_upper: &[f64]) -> Result<&[f64]> {
        check_box("state", x_lower, x_upper, self.n)?;
        for i in 0..self.n {
            self.point[i] = x_lower[i] + 0.5 * (x_upper[i] - x_lower[i]);
        }
        self.backup_at_point();
        Ok(&self.command)
    }
}
