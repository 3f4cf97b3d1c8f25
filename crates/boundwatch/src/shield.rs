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
//!
//! # One decision for the runtime and the plan
//!
//! The decision is written once, on borrowed constants ([`ShieldRef`]) and caller buffers
//! (two tubes, the step's boxes, the kernel's scratch, and a [`TubePosition`]): [`Shield`]
//! owns its constants and buffers and runs it on them, an exported plan
//! ([`crate::plan::shield`]) on constant arrays, so both decide bit for bit alike.

use crate::check::{check_box, check_finite};
use crate::error::{Error, Result};
use crate::interval::{AffineRef, AffineScratch, Intervals, SoundAffine};
use crate::monitor::{Constraint, ConstraintKind, ConstraintList, ConstraintRef, Verdict};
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

/// A declared invariant of the true plant, lower ≤ x_state ≤ upper (assumption A3),
/// intersected into every box of a tube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Invariant {
    /// The state's index.
    pub state: usize,
    /// Its lower limit (may be −∞).
    pub lower: f64,
    /// Its upper limit (may be +∞).
    pub upper: f64,
}

/// The backup policy as borrowed constants.
#[derive(Debug, Clone, Copy, PartialEq)]
// (a borrowed descriptor, built once: its size does not matter)
#[allow(clippy::large_enum_variant)]
pub enum BackupRef<'a> {
    /// A constant command and the box B a + \[w\] it adds to every step (computed once by
    /// [`Shield::new`] with the outward-rounded kernel).
    Constant {
        /// The command (one entry per network output).
        command: &'a [f64],
        /// Lower ends of B a + \[w\] (n).
        offset_lower: &'a [f64],
        /// Upper ends of B a + \[w\] (n).
        offset_upper: &'a [f64],
    },
    /// clip(K x + k, lower, upper): K x + k as a sound affine map (commands × states).
    Affine {
        /// K x + k.
        map: AffineRef<'a>,
        /// Lower actuator limit of each command.
        lower: &'a [f64],
        /// Upper actuator limit of each command.
        upper: &'a [f64],
    },
}

/// The shield's constants, borrowed: what a [`Shield`] holds, as slices, so that the same
/// decision runs on a shield built at run time and on one stored as constant arrays (an
/// exported plan, `plan::shield`). The enforced and terminal constraints are read
/// through [`ConstraintList`] (slices of [`ConstraintRef`] by default).
///
/// Invariant (checked by [`crate::plan::shield::ShieldPlan::check`] for a plan, true by
/// construction for a [`Shield`]): `a_map` is n × n, `b_map` n × commands, `c_map` (when
/// present) outputs × n, the boxes have n (w) and outputs (v) entries, the backup's slices
/// one entry per command (its offset box n), every constraint's and invariant's index in
/// range, and 1 ≤ horizon ≤ [`MAX_HORIZON`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldRef<'a, K = &'a [ConstraintRef<'a>]> {
    /// The number of states n.
    pub states: usize,
    /// The number of outputs p.
    pub outputs: usize,
    /// The number of commands (the network's outputs).
    pub commands: usize,
    /// The longest tube, in steps.
    pub horizon: usize,
    /// Â with its error radius (n × n, no bias).
    pub a_map: AffineRef<'a>,
    /// B̂ with its error radius (n × commands, no bias).
    pub b_map: AffineRef<'a>,
    /// C (outputs × n), for output constraints (None when no enforced or terminal
    /// constraint reads an output).
    pub c_map: Option<AffineRef<'a>>,
    /// The disturbance box W = \[w\] + E\[d\] (n each).
    pub w_lower: &'a [f64],
    /// See [`ShieldRef::w_lower`].
    pub w_upper: &'a [f64],
    /// The measurement noise box (p each), the offset of `c_map`.
    pub v_lower: &'a [f64],
    /// See [`ShieldRef::v_lower`].
    pub v_upper: &'a [f64],
    /// The backup.
    pub backup: BackupRef<'a>,
    /// The enforced safety constraints S.
    pub enforced: K,
    /// The terminal set T (every constraint must hold).
    pub terminal: K,
    /// The declared invariants I.
    pub invariants: &'a [Invariant],
}

/// Where a shield stands in its certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Certificate {
    /// Nothing certified yet (or since an unrecoverable step).
    None,
    /// The true state lies in R_next of the stored tube (1-based).
    Following {
        /// The tube's step the state lies in.
        next: usize,
    },
    /// The stored tube reached T; the backup applies until a candidate is accepted.
    Terminal,
}

/// The scalar part of a shield's state: which of its two tube buffers holds the stored tube,
/// the tube's length and the certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TubePosition {
    /// Where the shield stands.
    pub certificate: Certificate,
    /// The buffer (0 or 1) of the stored tube; the other is built into.
    pub stored: usize,
    /// The stored tube's valid steps (R_len ⊆ T).
    pub len: usize,
}

impl TubePosition {
    /// No certificate, no stored tube.
    pub const START: TubePosition = TubePosition { certificate: Certificate::None, stored: 0, len: 0 };

    /// Whether the position is one a shield of this horizon can be in (for a host that
    /// keeps it between steps): the buffer 0 or 1, len ≤ horizon, next ≤ len.
    pub fn fits(&self, horizon: usize) -> bool {
        let next_ok = match self.certificate {
            Certificate::Following { next } => next >= 1 && next <= self.len,
            _ => true,
        };
        self.stored <= 1 && self.len <= horizon && next_ok
    }
}

/// The sizes of a shield's buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShieldSizes {
    /// f64 entries: two tubes of horizon × (2 n + 2 commands) each, then the step's boxes.
    pub work: usize,
    /// Pairs of f64 (the kernel's midpoint-radius scratch).
    pub pairs: usize,
    /// f64 entries of one tube (the boxes R_k and U_k: horizon × (2 n + 2 commands)).
    pub tube: usize,
}

/// One tube's buffers: R_1 … R_len (row-major, n per step) and the command boxes U_k used
/// from R_k (commands per step).
struct TubeMut<'w> {
    lower: &'w mut [f64],
    upper: &'w mut [f64],
    u_lower: &'w mut [f64],
    u_upper: &'w mut [f64],
}

/// A shield's work buffer carved into its parts.
struct Work<'w> {
    tubes: [TubeMut<'w>; 2],
    off_lower: &'w mut [f64],
    off_upper: &'w mut [f64],
    u_lower: &'w mut [f64],
    u_upper: &'w mut [f64],
    y_lower: &'w mut [f64],
    y_upper: &'w mut [f64],
    point: &'w mut [f64],
    scratch: AffineScratch<'w>,
}

/// Splits `n` entries off the front of `rest`.
fn take<'w>(rest: &mut &'w mut [f64], n: usize) -> &'w mut [f64] {
    let (head, tail) = core::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

/// U ⊇ { clip(K x + k) : x ∈ [x_lower, x_upper] } into u_lower/u_upper, with `map` = K x + k
/// and the clip [lower, upper]: the clip is monotone, so clipping the bounds bounds the
/// clipped values.
#[allow(clippy::too_many_arguments)]
fn affine_backup(
    map: &AffineRef<'_>,
    scratch: &mut AffineScratch<'_>,
    lower: &[f64],
    upper: &[f64],
    x_lower: &[f64],
    x_upper: &[f64],
    u_lower: &mut [f64],
    u_upper: &mut [f64],
) {
    map.apply_with_offset(scratch, x_lower, x_upper, None, u_lower, u_upper);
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

/// The maps a shield evaluates: (the most columns, the most padded rows).
fn map_widths(maps: &[Option<&AffineRef<'_>>]) -> (usize, usize) {
    maps.iter().flatten().fold((0, 0), |(c, r), m| (c.max(m.cols), r.max(m.padded_rows())))
}

impl<'a, K: ConstraintList> ShieldRef<'a, K> {
    /// The backup's map, when it has one.
    fn backup_map(&self) -> Option<&AffineRef<'a>> {
        match &self.backup {
            BackupRef::Affine { map, .. } => Some(map),
            BackupRef::Constant { .. } => None,
        }
    }

    /// The sizes of the buffers [`ShieldRef`]'s decisions need, None when they overflow.
    pub fn sizes(&self) -> Option<ShieldSizes> {
        let (n, p, m) = (self.states, self.outputs, self.commands);
        let (cols, padded) =
            map_widths(&[Some(&self.a_map), Some(&self.b_map), self.c_map.as_ref(), self.backup_map()]);
        let tube = n.checked_add(m)?.checked_mul(2)?.checked_mul(self.horizon)?;
        let work =
            tube.checked_mul(2)?.checked_add(m + 2 * n + 2 * m + 2 * p + n)?.checked_add(padded.checked_mul(2)?)?;
        Some(ShieldSizes { work, pairs: cols, tube })
    }

    /// The work buffer carved into the command (in front) and the other parts (`work` at
    /// least [`ShieldRef::sizes`] long).
    fn carve<'w, 'p>(&self, work: &'w mut [f64], pairs: &'p mut [[f64; 2]]) -> (&'w mut [f64], Work<'p>)
    where
        'w: 'p,
    {
        let (n, p, m, h) = (self.states, self.outputs, self.commands, self.horizon);
        let (_, padded) = map_widths(&[Some(&self.a_map), Some(&self.b_map), self.c_map.as_ref(), self.backup_map()]);
        let (command, mut rest) = work.split_at_mut(m);
        let tube = |rest: &mut &'p mut [f64]| TubeMut {
            lower: take(rest, n * h),
            upper: take(rest, n * h),
            u_lower: take(rest, m * h),
            u_upper: take(rest, m * h),
        };
        let tubes = [tube(&mut rest), tube(&mut rest)];
        let (off_lower, off_upper) = (take(&mut rest, n), take(&mut rest, n));
        let (u_lower, u_upper) = (take(&mut rest, m), take(&mut rest, m));
        let (y_lower, y_upper) = (take(&mut rest, p), take(&mut rest, p));
        let point = take(&mut rest, n);
        let (centre, radius) = (take(&mut rest, padded), take(&mut rest, padded));
        let work = Work {
            tubes,
            off_lower,
            off_upper,
            u_lower,
            u_upper,
            y_lower,
            y_upper,
            point,
            scratch: AffineScratch { mid_tau: pairs, centre, radius },
        };
        (command, work)
    }

    /// The decision for a sound box `[x_lower, x_upper]` ∋ x\[t\] (n finite entries each,
    /// lower ≤ upper) and a finite `candidate` (one entry per command), with the buffers
    /// and position a previous decision left; the rule of the module documentation.
    /// Allocation-free. The caller checks the inputs and the buffers' lengths
    /// ([`ShieldRef::sizes`]).
    pub(crate) fn decide<'w>(
        &self,
        work: &'w mut [f64],
        pairs: &mut [[f64; 2]],
        position: &mut TubePosition,
        x_lower: &[f64],
        x_upper: &[f64],
        candidate: &[f64],
    ) -> Decision<'w> {
        let (n, m) = (self.states, self.commands);
        let (command, mut w) = self.carve(work, pairs);
        let fresh = 1 - position.stored;
        // candidate now, backup afterwards
        let w_box = Some((self.w_lower, self.w_upper));
        self.b_map.apply_with_offset(&mut w.scratch, candidate, candidate, w_box, w.off_lower, w.off_upper);
        if let TubeOutcome::Reaches(len) = self.build_tube(&mut w, fresh, x_lower, x_upper) {
            *position = TubePosition { certificate: Certificate::Following { next: 1 }, stored: fresh, len };
            command.copy_from_slice(candidate);
            return Decision { accept: true, command, certified: true, steps_to_terminal: len };
        }
        // rejected: follow the stored tube, or certify a fresh backup tube
        match position.certificate {
            Certificate::Following { next } if next < position.len => {
                let stored = &w.tubes[position.stored];
                let base = (next - 1) * n;
                for i in 0..n {
                    // X_t ∩ R_next contains the truth; its midpoint (or R's where the two only
                    // touch through rounding) is the point the backup reads
                    let lo = x_lower[i].max(stored.lower[base + i]);
                    let hi = x_upper[i].min(stored.upper[base + i]);
                    w.point[i] = if lo <= hi {
                        lo + 0.5 * (hi - lo)
                    } else {
                        stored.lower[base + i] + 0.5 * (stored.upper[base + i] - stored.lower[base + i])
                    };
                }
                self.backup_at_point(w.point, command);
                let stored = &w.tubes[position.stored];
                let ub = (next - 1) * m;
                for j in 0..m {
                    command[j] = command[j].max(stored.u_lower[ub + j]).min(stored.u_upper[ub + j]);
                }
                position.certificate = Certificate::Following { next: next + 1 };
                let left = position.len - next;
                return Decision { accept: false, command, certified: true, steps_to_terminal: left };
            }
            Certificate::Following { .. } => position.certificate = Certificate::Terminal,
            _ => {}
        }
        // a fresh tube "backup now": U_0 ⊇ b(X_t), then the same scan
        self.backup_offset(&mut w, x_lower, x_upper);
        for i in 0..n {
            w.point[i] = x_lower[i] + 0.5 * (x_upper[i] - x_lower[i]);
        }
        self.backup_at_point(w.point, command);
        for j in 0..m {
            // max/min, not clamp: U may be NaN after an overflow (that tube then fails)
            command[j] = command[j].max(w.u_lower[j]).min(w.u_upper[j]);
        }
        if let TubeOutcome::Reaches(len) = self.build_tube(&mut w, fresh, x_lower, x_upper) {
            *position = TubePosition { certificate: Certificate::Following { next: 1 }, stored: fresh, len };
            return Decision { accept: false, command, certified: true, steps_to_terminal: len };
        }
        let certified = position.certificate == Certificate::Terminal;
        Decision { accept: false, command, certified, steps_to_terminal: 0 }
    }

    /// Whether the fresh "backup now" tube from the box reaches T inside S (built into the
    /// buffer that does not hold the stored tube). Inputs checked by the caller.
    pub(crate) fn recoverable(
        &self,
        work: &mut [f64],
        pairs: &mut [[f64; 2]],
        position: &TubePosition,
        x_lower: &[f64],
        x_upper: &[f64],
    ) -> bool {
        let (_, mut w) = self.carve(work, pairs);
        self.backup_offset(&mut w, x_lower, x_upper);
        matches!(self.build_tube(&mut w, 1 - position.stored, x_lower, x_upper), TubeOutcome::Reaches(_))
    }

    /// The backup's command at the box's midpoint, inside the backup's clip. Inputs checked
    /// by the caller.
    pub(crate) fn backup_command<'w>(
        &self,
        work: &'w mut [f64],
        pairs: &mut [[f64; 2]],
        x_lower: &[f64],
        x_upper: &[f64],
    ) -> &'w [f64] {
        let (command, w) = self.carve(work, pairs);
        for i in 0..self.states {
            w.point[i] = x_lower[i] + 0.5 * (x_upper[i] - x_lower[i]);
        }
        self.backup_at_point(w.point, command);
        command
    }

    /// The backup's command at `point` (plain floating point) into `command`.
    fn backup_at_point(&self, point: &[f64], command: &mut [f64]) {
        match &self.backup {
            BackupRef::Constant { command: c, .. } => command.copy_from_slice(c),
            BackupRef::Affine { map, lower, upper } => {
                map.apply_point(point, 0.0, command);
                for j in 0..self.commands {
                    // an overflowed K x + k (a state box near f64::MAX) reads the clip's midpoint
                    let c = command[j];
                    command[j] =
                        if c.is_nan() { lower[j] + 0.5 * (upper[j] - lower[j]) } else { c.clamp(lower[j], upper[j]) };
                }
            }
        }
    }

    /// The first step's offset of a fresh "backup now" tube: U ⊇ b([lower, upper]) into
    /// u_lower/u_upper, then B U + [w] into off_lower/off_upper.
    fn backup_offset(&self, w: &mut Work<'_>, lower: &[f64], upper: &[f64]) {
        match &self.backup {
            BackupRef::Constant { command, .. } => {
                w.u_lower.copy_from_slice(command);
                w.u_upper.copy_from_slice(command);
            }
            BackupRef::Affine { map, lower: cl, upper: cu } => {
                affine_backup(map, &mut w.scratch, cl, cu, lower, upper, w.u_lower, w.u_upper)
            }
        }
        let w_box = Some((self.w_lower, self.w_upper));
        self.b_map.apply_with_offset(&mut w.scratch, w.u_lower, w.u_upper, w_box, w.off_lower, w.off_upper);
    }

    /// Builds R_1 = (A X + off) ∩ I and the backup steps after it into tube `which`, the
    /// first step's offset box (B a + W) already in off_lower/off_upper.
    fn build_tube(&self, w: &mut Work<'_>, which: usize, x_lower: &[f64], x_upper: &[f64]) -> TubeOutcome {
        let (n, m) = (self.states, self.commands);
        let tube = &mut w.tubes[which];
        let w_box = Some((self.w_lower, self.w_upper));
        for k in 0..self.horizon {
            let (done, rest) = tube.lower.split_at_mut(k * n);
            let (done_hi, rest_hi) = tube.upper.split_at_mut(k * n);
            let (prev_lo, prev_hi) =
                if k == 0 { (x_lower, x_upper) } else { (&done[(k - 1) * n..], &done_hi[(k - 1) * n..]) };
            let (next_lo, next_hi) = (&mut rest[..n], &mut rest_hi[..n]);
            if k > 0 {
                // the backup from R_k: U_k, then the offset B U_k + W
                let (ul, uh) = (&mut tube.u_lower[(k - 1) * m..k * m], &mut tube.u_upper[(k - 1) * m..k * m]);
                match &self.backup {
                    BackupRef::Constant { command, offset_lower, offset_upper } => {
                        w.off_lower.copy_from_slice(offset_lower);
                        w.off_upper.copy_from_slice(offset_upper);
                        ul.copy_from_slice(command);
                        uh.copy_from_slice(command);
                    }
                    BackupRef::Affine { map, lower, upper } => {
                        affine_backup(map, &mut w.scratch, lower, upper, prev_lo, prev_hi, ul, uh);
                        self.b_map.apply_with_offset(&mut w.scratch, ul, uh, w_box, w.off_lower, w.off_upper);
                    }
                }
            }
            let off = Some((&w.off_lower[..], &w.off_upper[..]));
            self.a_map.apply_with_offset(&mut w.scratch, prev_lo, prev_hi, off, next_lo, next_hi);
            for c in self.invariants {
                next_lo[c.state] = next_lo[c.state].max(c.lower);
                next_hi[c.state] = next_hi[c.state].min(c.upper);
            }
            // an empty box (or NaN from an overflow) certifies nothing
            if next_lo.iter().zip(next_hi.iter()).any(|(l, h)| !(l.is_finite() && h.is_finite()) || l > h) {
                return TubeOutcome::Fails;
            }
            if let Some(c_map) = &self.c_map {
                let v = Some((self.v_lower, self.v_upper));
                c_map.apply_with_offset(&mut w.scratch, next_lo, next_hi, v, w.y_lower, w.y_upper);
            }
            let (x, y) = (Intervals::from_parts(next_lo, next_hi), Intervals::from_parts(w.y_lower, w.y_upper));
            if (0..self.enforced.count()).any(|j| self.enforced.constraint(j).verdict(x, y) != Verdict::Safe) {
                return TubeOutcome::Fails;
            }
            if (0..self.terminal.count()).all(|j| self.terminal.constraint(j).verdict(x, y) == Verdict::Safe) {
                return TubeOutcome::Reaches(k + 1);
            }
        }
        TubeOutcome::Fails
    }
}

/// The run-time shield. Owns its constants and buffers; [`Shield::decide`] allocates nothing
/// and runs the slice-level decision of [`ShieldRef`] on them (the very code an exported
/// plan runs).
#[derive(Debug, Clone)]
pub struct Shield {
    n: usize,
    m: usize,
    p: usize,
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
    invariants: Vec<Invariant>,
    v_lower: Vec<f64>,
    v_upper: Vec<f64>,
    /// The buffers of [`ShieldRef`]'s decisions and where the certificate stands.
    work: Vec<f64>,
    pairs: Vec<[f64; 2]>,
    position: TubePosition,
}

/// The constants of a [`Shield`] borrowed from its fields (a macro so that the buffers can be
/// borrowed mutably beside them).
macro_rules! borrowed_shield {
    ($s:expr) => {
        ShieldRef {
            states: $s.n,
            outputs: $s.p,
            commands: $s.m,
            horizon: $s.horizon,
            a_map: $s.a_map.view(),
            b_map: $s.b_map.view(),
            c_map: $s.c_map.as_ref().map(SoundAffine::view),
            w_lower: &$s.w_lower,
            w_upper: &$s.w_upper,
            v_lower: &$s.v_lower,
            v_upper: &$s.v_upper,
            backup: match &$s.policy {
                Policy::Constant { command, offset_lower, offset_upper } => {
                    BackupRef::Constant { command, offset_lower, offset_upper }
                }
                Policy::Affine { map, lower, upper } => BackupRef::Affine { map: map.view(), lower, upper },
            },
            enforced: &$s.enforced[..],
            terminal: &$s.terminal[..],
            invariants: &$s.invariants,
        }
    };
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
                ConstraintKind::State { state, lower, upper } => Some(Invariant { state, lower, upper }),
                _ => None,
            })
            .collect();
        let mut shield = Shield {
            n,
            m,
            p,
            horizon: spec.horizon,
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
            work: Vec::new(),
            pairs: Vec::new(),
            position: TubePosition::START,
        };
        let sizes = shield.constants().sizes().ok_or_else(|| {
            Error::invalid("shield.horizon", format!("{} steps make the tube buffers overflow", spec.horizon))
        })?;
        shield.work = vec![0.0; sizes.work];
        shield.pairs = vec![[0.0; 2]; sizes.pairs];
        Ok(shield)
    }

    /// The shield's constants, borrowed (what an exported plan stores).
    pub fn constants(&self) -> ShieldRef<'_, &[Constraint]> {
        borrowed_shield!(self)
    }

    /// The constants and the buffers, borrowed apart.
    #[allow(clippy::type_complexity)]
    fn parts(&mut self) -> (ShieldRef<'_, &[Constraint]>, &mut [f64], &mut [[f64; 2]], &mut TubePosition) {
        (borrowed_shield!(self), &mut self.work, &mut self.pairs, &mut self.position)
    }

    /// Forgets the stored certificate (a new run).
    pub fn reset(&mut self) {
        self.position = TubePosition::START;
    }

    /// Number of commands (the network's outputs).
    pub fn commands(&self) -> usize {
        self.m
    }

    /// The enforced safety constraints.
    pub fn enforced(&self) -> &[Constraint] {
        &self.enforced
    }

    /// The terminal set's constraints.
    pub fn terminal(&self) -> &[Constraint] {
        &self.terminal
    }

    /// Where the certificate stands.
    pub fn position(&self) -> TubePosition {
        self.position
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
        let (shield, work, pairs, position) = self.parts();
        Ok(shield.decide(work, pairs, position, x_lower, x_upper, candidate))
    }

    /// Whether the backup alone certifies the box (a recoverable state, assumption A5):
    /// the fresh "backup now" tube reaches T inside S. Does not change the stored tube.
    pub fn recoverable(&mut self, x_lower: &[f64], x_upper: &[f64]) -> Result<bool> {
        check_box("state", x_lower, x_upper, self.n)?;
        let (shield, work, pairs, position) = self.parts();
        Ok(shield.recoverable(work, pairs, position, x_lower, x_upper))
    }

    /// The backup's command for a sound box (at its midpoint, inside the backup's clip).
    pub fn backup_command(&mut self, x_lower: &[f64], x_upper: &[f64]) -> Result<&[f64]> {
        check_box("state", x_lower, x_upper, self.n)?;
        let (shield, work, pairs, _) = self.parts();
        Ok(shield.backup_command(work, pairs, x_lower, x_upper))
    }
}

/// The box a shield decides from, from the monitor's interval of x\[t\]: a side without a
/// finite bound goes in as ±MAX (sound for a true state in the f64 range); a tube that depends
/// on it overflows, and an overflowing tube fails. `lower`/`upper` have the state's length.
pub(crate) fn decision_box(state: Intervals<'_>, lower: &mut [f64], upper: &mut [f64]) {
    for i in 0..state.len() {
        let (lo, hi) = state.get(i);
        lower[i] = if lo >= f64::MIN { lo.min(f64::MAX) } else { f64::MIN };
        upper[i] = if hi <= f64::MAX { hi.max(f64::MIN) } else { f64::MAX };
    }
}
