//! The bank of interval observers from C: its `#[repr(C)]` descriptor (one [`bw_plan`] per
//! member and the bank's units and flags), read in place as the library's
//! [`boundwatch::plan::bank::BankPlan`], and `bw_bank_check`, `bw_bank_init`, `bw_bank_reset`,
//! `bw_bank_step`.
//!
//! A descriptor is read in full once ([`checked_bank`]: every member as [`desc::checked`],
//! every array non-NULL and aligned for its length, every flag 0 or 1, then
//! [`BankPlan::check`]); a step reads it again without the checks ([`trusted_bank`]), under
//! the header's contract that a plan does not change. The step is
//! [`BankPlan::advance`] and [`BankPlan::judge`]: the records are the runtime's bit for bit.

use crate::desc::{self, bw_plan, checked_slice, trusted_slice, CPlan};
use crate::{bw_plan_status, fail, write_message, BW_PLAN_ERR_NULL, BW_PLAN_MESSAGE_BYTES, BW_PLAN_OK};
use boundwatch::monitor::Verdict;
use boundwatch::plan::bank::{BankPlan, BankPosition, BankState, MemberList};
use boundwatch::plan::PlanError;
use core::ffi::c_char;

/// The bank descriptor's layout version: `bw_bank.abi` must equal it (each member's `abi` is
/// BW_PLAN_ABI).
pub const BW_BANK_ABI: u32 = 1;

/// `bw_bank_state.nominal_member` when no member's hypothesis matches the exclusions (SIZE_MAX).
const NO_MEMBER: usize = usize::MAX;

/// The verified bank of interval observers as constants (`boundwatch export --format c` of a
/// file with `[faults]`): one plan per hypothesis, the nominal first, and how they combine.
/// Flags are 0 or 1.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_bank {
    /// BW_BANK_ABI.
    pub abi: u32,
    /// One plan per hypothesis, the nominal first; the first one's constraints give the
    /// verdicts.
    pub members: *const bw_plan,
    /// Their number (hypotheses).
    pub members_len: usize,
    /// Consecutive consistent samples before a unit or a hypothesis is re-admitted (≥ 1).
    pub readmit_after: u32,
    /// Verdicts always use the tolerant estimate.
    pub tolerant_verdicts: u8,
    /// Unit u's channels are `unit_channels[unit_starts[u]..unit_starts[u + 1]]` (units + 1
    /// offsets).
    pub unit_starts: *const usize,
    /// Their number.
    pub unit_starts_len: usize,
    /// The units' channels (output indices), unit after unit.
    pub unit_channels: *const usize,
    /// Their number.
    pub unit_channels_len: usize,
    /// members × units: member i does not use unit u.
    pub ignores: *const u8,
    /// Its length.
    pub ignores_len: usize,
    /// members × outputs: member i uses channel c.
    pub trusts: *const u8,
    /// Its length.
    pub trusts_len: usize,
}

// SAFETY: a bank is read only (the header's contract), like the constants it points to
unsafe impl Sync for bw_bank {}

/// The run-time state of one bank in the caller's memory: the buffers given to bw_bank_init and
/// where the step is. Written by the library only; zero it or leave it as bw_bank_init left it.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_bank_state {
    /// The bank this state was made for.
    pub bank: *const bw_bank,
    /// The work buffer.
    pub work: *mut f64,
    /// Its length in doubles.
    pub work_len: usize,
    /// The kernel's scratch: 2·`pairs_len` doubles.
    pub pairs: *mut f64,
    /// Its length in pairs.
    pub pairs_len: usize,
    /// The flags.
    pub flags: *mut bool,
    /// Their number.
    pub flags_len: usize,
    /// The counters.
    pub counts: *mut u32,
    /// Their number.
    pub counts_len: usize,
    /// Which half of each member's work buffer holds its current state (0 or 1).
    pub current: usize,
    /// The number of steps since the start (the next sample's index).
    pub steps: u64,
    /// The member whose hypothesis matches the exclusions (SIZE_MAX: none).
    pub nominal_member: usize,
    /// The fault model's assumption stood refuted (0 or 1).
    pub assumption_refuted: u8,
    /// Verdicts use the tolerant estimate (0 or 1).
    pub use_tolerant: u8,
    /// The last failure's text (NUL-terminated; empty after a success of bw_bank_init).
    pub message: [c_char; BW_PLAN_MESSAGE_BYTES],
}

/// One bank step's record: pointers into the state's buffers (valid until the next
/// bw_bank_step or bw_bank_reset on the state); the fields of `boundwatch monitor`'s record with
/// `[faults]`.
///
/// Invariant (under the system file's assumptions, with at most the fault model's faulty units):
/// [x_tolerant_lower, x_tolerant_upper] ∋ x[t]; without faults also [x_lower, x_upper] ∋ x[t]
/// (the estimate verdicts use), [x_pred_lower, x_pred_upper] ∋ x[t+1], [y_pred_lower,
/// y_pred_upper] ∋ y[t+1]; faults[u]: unit u is certainly faulty.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct bw_bank_record {
    /// The sample's index (0 for the first).
    pub index: u64,
    /// x[t]'s interval verdicts use (the nominal or the tolerant estimate), lower ends (states).
    pub x_lower: *const f64,
    /// Its upper ends.
    pub x_upper: *const f64,
    /// x[t+1]'s interval of that estimate, lower ends (states).
    pub x_pred_lower: *const f64,
    /// Its upper ends.
    pub x_pred_upper: *const f64,
    /// The interval y[t] was predicted in, lower ends (outputs).
    pub y_lower: *const f64,
    /// Its upper ends.
    pub y_upper: *const f64,
    /// y[t+1]'s interval, lower ends (outputs).
    pub y_pred_lower: *const f64,
    /// Its upper ends.
    pub y_pred_upper: *const f64,
    /// The fault-tolerant interval of x[t], lower ends (states).
    pub x_tolerant_lower: *const f64,
    /// Its upper ends.
    pub x_tolerant_upper: *const f64,
    /// Per unit: proven faulty.
    pub faults: *const bool,
    /// Per unit: a possible culprit.
    pub suspects: *const bool,
    /// Per unit: excluded from the nominal estimate.
    pub excluded: *const bool,
    /// Per hypothesis: its member runs unrefuted.
    pub standing: *const bool,
    /// Per hypothesis: refuted (latched until a restart stood `readmit_after` samples).
    pub refuted: *const bool,
    /// Per hypothesis, `states` entries each: its member's interval of x[t], lower ends.
    pub hypothesis_lower: *const f64,
    /// Upper ends, as `hypothesis_lower`.
    pub hypothesis_upper: *const f64,
    /// The nominal hypothesis stood refuted at this step.
    pub nominal_refuted: bool,
    /// More than the fault model's faulty units (or another bound failed).
    pub assumption_refuted: bool,
    /// A unit is excluded, or the assumption was refuted.
    pub degraded: bool,
    /// Verdicts use the tolerant estimate.
    pub use_tolerant: bool,
}

/// The sizes of a bank: its dimensions and the lengths of a state's buffers.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct bw_bank_sizes {
    /// States n.
    pub states: usize,
    /// Outputs p.
    pub outputs: usize,
    /// Exogenous inputs m.
    pub inputs: usize,
    /// Constraints (verdicts and alerts).
    pub constraints: usize,
    /// Units (faults, suspects, exclusions).
    pub units: usize,
    /// Hypotheses (members).
    pub hypotheses: usize,
    /// Doubles of the work buffer.
    pub work: usize,
    /// Pairs of the kernel's scratch.
    pub pairs: usize,
    /// Flags.
    pub flags: usize,
    /// Counters (uint32_t).
    pub counts: usize,
}

/// A C bank's members, read in place (each a checked descriptor).
#[derive(Debug, Clone, Copy)]
pub struct CMembers<'a>(&'a [bw_plan]);

impl<'a> MemberList for CMembers<'a> {
    type Stages = desc::CStages<'a>;
    type Constraints = desc::CConstraints<'a>;

    #[inline]
    fn count(&self) -> usize {
        self.0.len()
    }

    #[inline]
    fn member(&self, i: usize) -> CPlan<'a> {
        // SAFETY: the members were read by `checked_bank` (the type is made only there and by
        // `trusted_bank`, after it), and a plan does not change
        unsafe { desc::trusted(&self.0[i]) }
    }
}

/// A C bank as the library's [`BankPlan`], borrowing its arrays.
pub type CBank<'a> = BankPlan<'a, CMembers<'a>>;

/// A flag array (bytes 0 or 1) as bools.
///
/// # Safety
/// As [`checked_slice`] (a checked read) or [`trusted_slice`] (flags checked before).
unsafe fn flags<'a>(check: bool, at: &'static str, ptr: *const u8, len: usize) -> Result<&'a [bool], PlanError> {
    // SAFETY: the caller's
    let bytes = unsafe {
        if check {
            checked_slice(at, ptr, len)?
        } else {
            trusted_slice(ptr, len)
        }
    };
    if check && bytes.iter().any(|&b| b > 1) {
        return Err(PlanError::Plan { at, problem: "has a flag other than 0 or 1" });
    }
    // SAFETY: every byte is 0 or 1 (checked), a valid bool of the same size and alignment
    Ok(unsafe { core::slice::from_raw_parts(bytes.as_ptr().cast::<bool>(), bytes.len()) })
}

/// # Safety
/// As [`checked_bank`] (`check`) or [`trusted_bank`].
unsafe fn read_bank(check: bool, d: &bw_bank) -> Result<CBank<'_>, (Option<usize>, PlanError)> {
    let plain = |e| (None, e);
    // SAFETY (every call below): the caller's
    unsafe {
        let members: &[bw_plan] = if check {
            let members = checked_slice("members", d.members, d.members_len).map_err(plain)?;
            for (i, m) in members.iter().enumerate() {
                desc::checked(m).map_err(|e| (Some(i), e))?;
            }
            members
        } else {
            trusted_slice(d.members, d.members_len)
        };
        let indices = |at, ptr, len| if check { checked_slice(at, ptr, len) } else { Ok(trusted_slice(ptr, len)) };
        Ok(BankPlan {
            members: CMembers(members),
            readmit_after: d.readmit_after,
            tolerant_verdicts: d.tolerant_verdicts != 0,
            unit_starts: indices("units", d.unit_starts, d.unit_starts_len).map_err(plain)?,
            unit_channels: indices("units", d.unit_channels, d.unit_channels_len).map_err(plain)?,
            ignores: flags(check, "ignores", d.ignores, d.ignores_len).map_err(plain)?,
            trusts: flags(check, "trusts", d.trusts, d.trusts_len).map_err(plain)?,
        })
    }
}

/// The bank of a descriptor, checked in full: the ABI, every member (as [`desc::checked`];
/// the error names the member), every array (NULL only when empty, aligned), every flag 0 or 1,
/// then [`BankPlan::check`] (the members agree in their dimensions, input bounds and
/// constraints' count; the units and flags' lengths and indices). `tolerant_verdicts` must be
/// 0 or 1.
///
/// # Safety
/// Every non-NULL pointer of `d` (and of its members) points to at least its length of
/// initialised values, unchanged for `'a`.
pub unsafe fn checked_bank(d: &bw_bank) -> Result<CBank<'_>, (Option<usize>, PlanError)> {
    if d.abi != BW_BANK_ABI {
        return Err((None, PlanError::Plan { at: "abi", problem: "is not this library's BW_BANK_ABI" }));
    }
    if d.tolerant_verdicts > 1 {
        return Err((None, PlanError::Plan { at: "tolerant_verdicts", problem: "is neither 0 nor 1" }));
    }
    // SAFETY: the caller's
    let bank = unsafe { read_bank(true, d)? };
    bank.check().map_err(|e| (None, e))?;
    Ok(bank)
}

/// The bank of a descriptor [`checked_bank`] accepted before.
///
/// # Safety
/// `checked_bank(d)` returned Ok, and neither `d` nor anything it points to changed since.
pub unsafe fn trusted_bank(d: &bw_bank) -> CBank<'_> {
    // SAFETY: the caller's; every flag and array was accepted by `checked_bank`
    match unsafe { read_bank(false, d) } {
        Ok(bank) => bank,
        // (a trusted read checks nothing: never taken)
        Err(_) => unreachable_bank(),
    }
}

#[cold]
fn unreachable_bank() -> ! {
    panic!("a checked bank changed")
}

/// Records a bank descriptor's failure (naming the member) and returns its status.
fn fail_bank(message: &mut [c_char], (member, e): (Option<usize>, PlanError)) -> bw_plan_status {
    let status = fail(message, e);
    if let Some(i) = member {
        write_message(message, format_args!("members[{i}]: {e}"));
    }
    status
}

fn sizes_of(bank: &CBank<'_>, d: &bw_bank) -> bw_bank_sizes {
    let s = bank.sizes();
    let first = bank.members.member(0);
    bw_bank_sizes {
        states: first.states,
        outputs: first.outputs,
        inputs: first.inputs,
        constraints: bank.constraint_count(),
        units: bank.unit_count(),
        hypotheses: d.members_len,
        work: s.work,
        pairs: s.pairs,
        flags: s.flags,
        counts: s.counts,
    }
}

/// Checks `bank` in full (as bw_bank_init does) and writes its sizes to `sizes` (may be NULL).
/// On a failure, writes its text to `message` (`message_len` bytes, NUL-terminated; may be
/// NULL): the part, and for a member's part `members[i]`.
#[no_mangle]
pub extern "C" fn bw_bank_check(
    bank: *const bw_bank,
    sizes: *mut bw_bank_sizes,
    message: *mut c_char,
    message_len: usize,
) -> bw_plan_status {
    let mut none: [c_char; 0] = [];
    let message: &mut [c_char] = if message.is_null() || message_len == 0 {
        &mut none
    } else {
        // SAFETY: the caller's buffer of message_len bytes
        unsafe { core::slice::from_raw_parts_mut(message, message_len) }
    };
    // SAFETY: NULL or a bank under the header's contract
    let Some(d) = (unsafe { bank.as_ref() }) else {
        write_message(message, "bank: is NULL");
        return BW_PLAN_ERR_NULL;
    };
    // SAFETY: the header's contract (the bank's arrays are valid for their lengths)
    let b = match unsafe { checked_bank(d) } {
        Ok(b) => b,
        Err(e) => return fail_bank(message, e),
    };
    // SAFETY: NULL or the caller's struct
    if let Some(out) = unsafe { sizes.as_mut() } {
        *out = sizes_of(&b, d);
    }
    write_message(message, "");
    BW_PLAN_OK
}

/// A bank state's buffers: work, pairs, flags, counters.
type Buffers<'s> = (&'s mut [f64], &'s mut [[f64; 2]], &'s mut [bool], &'s mut [u32]);

/// The caller's buffers as slices (empty when the length is 0).
///
/// # Safety
/// Each pointer is valid for its length (non-NULL and aligned when the length is not 0), and
/// the buffers do not overlap; the flags hold 0 or 1.
unsafe fn bank_buffers<'s>(st: &bw_bank_state) -> Buffers<'s> {
    /// # Safety
    /// `ptr` is valid for `len` values (non-NULL and aligned when `len` is not 0).
    unsafe fn slice<'s, T>(ptr: *mut T, len: usize) -> &'s mut [T] {
        if len == 0 {
            &mut []
        } else {
            // SAFETY: the caller's (valid, aligned, not overlapping)
            unsafe { core::slice::from_raw_parts_mut(ptr, len) }
        }
    }
    // SAFETY: the caller's
    unsafe {
        (
            slice(st.work, st.work_len),
            slice(st.pairs.cast::<[f64; 2]>(), st.pairs_len),
            slice(st.flags, st.flags_len),
            slice(st.counts, st.counts_len),
        )
    }
}

fn position_of(st: &bw_bank_state) -> BankPosition {
    BankPosition {
        current: st.current,
        steps: st.steps,
        nominal_member: (st.nominal_member != NO_MEMBER).then_some(st.nominal_member),
        assumption_refuted: st.assumption_refuted != 0,
        use_tolerant: st.use_tolerant != 0,
    }
}

fn keep_position(st: &mut bw_bank_state, p: BankPosition) {
    st.current = p.current;
    st.steps = p.steps;
    st.nominal_member = p.nominal_member.unwrap_or(NO_MEMBER);
    st.assumption_refuted = u8::from(p.assumption_refuted);
    st.use_tolerant = u8::from(p.use_tolerant);
}

/// Makes `state` the state of `bank` at t = 0 in the given buffers (`work_len` doubles,
/// `pairs_len` pairs = 2·`pairs_len` doubles, `flags_len` flags, `counts_len` counters; at least
/// the sizes of bw_bank_check; four distinct buffers): checks the bank in full, then every
/// member at x[0]'s box, every hypothesis standing, nothing excluded. The state keeps the
/// pointers. A failure leaves the state unusable until an init succeeds.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn bw_bank_init(
    bank: *const bw_bank,
    state: *mut bw_bank_state,
    work: *mut f64,
    work_len: usize,
    pairs: *mut f64,
    pairs_len: usize,
    flags: *mut bool,
    flags_len: usize,
    counts: *mut u32,
    counts_len: usize,
) -> bw_plan_status {
    // SAFETY: NULL or the caller's state
    let Some(st) = (unsafe { state.as_mut() }) else { return BW_PLAN_ERR_NULL };
    st.bank = core::ptr::null();
    // SAFETY: NULL or a bank under the header's contract
    let Some(d) = (unsafe { bank.as_ref() }) else {
        write_message(&mut st.message, "bank: is NULL");
        return BW_PLAN_ERR_NULL;
    };
    // SAFETY: the header's contract
    let b = match unsafe { checked_bank(d) } {
        Ok(b) => b,
        Err(e) => return fail_bank(&mut st.message, e),
    };
    let buffers = [
        ("state.work", work.is_null(), work_len),
        ("state.pairs", pairs.is_null(), pairs_len),
        ("state.flags", flags.is_null(), flags_len),
        ("state.counts", counts.is_null(), counts_len),
    ];
    if let Some((at, ..)) = buffers.iter().find(|(_, null, len)| *null && *len > 0) {
        return fail(&mut st.message, PlanError::Plan { at, problem: "is NULL with a non-zero length" });
    }
    let aligned = [
        ("state.work", (work as usize) % align_of::<f64>()),
        ("state.pairs", (pairs as usize) % align_of::<f64>()),
        ("state.counts", (counts as usize) % align_of::<u32>()),
    ];
    if let Some((at, _)) = aligned.iter().find(|(_, r)| *r != 0) {
        return fail(&mut st.message, PlanError::Plan { at, problem: "is not aligned for its type" });
    }
    // four distinct buffers (each is written through its own slice)
    let span = |start: usize, bytes: usize| (start, start.saturating_add(bytes));
    let spans = [
        span(work as usize, work_len.saturating_mul(8)),
        span(pairs as usize, pairs_len.saturating_mul(16)),
        span(flags as usize, flags_len),
        span(counts as usize, counts_len.saturating_mul(4)),
    ];
    let overlap = |(a0, a1): (usize, usize), (b0, b1): (usize, usize)| a0 < a1 && b0 < b1 && a0 < b1 && b0 < a1;
    let overlapping = (0..4).any(|i| (i + 1..4).any(|j| overlap(spans[i], spans[j])));
    if overlapping {
        return fail(
            &mut st.message,
            PlanError::Plan { at: "state.work", problem: "overlaps another buffer of the state" },
        );
    }
    // the flags are written before they are read as bool
    if flags_len > 0 {
        // SAFETY: the caller's buffer of flags_len flags
        unsafe { core::ptr::write_bytes(flags, 0, flags_len) };
    }
    (st.work, st.work_len, st.pairs, st.pairs_len) = (work, work_len, pairs, pairs_len);
    (st.flags, st.flags_len, st.counts, st.counts_len) = (flags, flags_len, counts, counts_len);
    // SAFETY: the caller's buffers of the given lengths (non-NULL when not empty, aligned,
    // distinct), the flags zeroed
    let (w, pr, f, c) = unsafe { bank_buffers(st) };
    match BankState::new(&b, w, pr, f, c) {
        Ok(s) => {
            keep_position(st, s.position());
            st.bank = bank;
            write_message(&mut st.message, "");
            BW_PLAN_OK
        }
        Err(e) => fail(&mut st.message, e),
    }
}

/// The state's bank, when it is `bank` (made by bw_bank_init for it).
fn bank_of<'a>(bank: *const bw_bank, st: &mut bw_bank_state) -> Result<&'a bw_bank, bw_plan_status> {
    if bank.is_null() {
        write_message(&mut st.message, "bank: is NULL");
        return Err(BW_PLAN_ERR_NULL);
    }
    if st.bank != bank {
        write_message(&mut st.message, "state: was not made by bw_bank_init for this bank");
        return Err(crate::BW_PLAN_ERR_STATE);
    }
    // SAFETY: the bank bw_bank_init checked (non-NULL), unchanged by the header's contract
    Ok(unsafe { &*bank })
}

/// Back to t = 0 (the state of bw_bank_init, in the same buffers).
#[no_mangle]
pub extern "C" fn bw_bank_reset(bank: *const bw_bank, state: *mut bw_bank_state) -> bw_plan_status {
    // SAFETY: NULL or the caller's state
    let Some(st) = (unsafe { state.as_mut() }) else { return BW_PLAN_ERR_NULL };
    let d = match bank_of(bank, st) {
        Ok(d) => d,
        Err(status) => return status,
    };
    // SAFETY: checked by bw_bank_init, unchanged
    let b = unsafe { trusted_bank(d) };
    // SAFETY: the buffers bw_bank_init accepted (its flags written by the library)
    let (w, pr, f, c) = unsafe { bank_buffers(st) };
    match BankState::resume(&b, w, pr, f, c, position_of(st)) {
        Ok(mut s) => {
            s.reset(&b);
            keep_position(st, s.position());
            BW_PLAN_OK
        }
        Err(e) => fail(&mut st.message, e),
    }
}

/// One sample: the measurement `y` (`y_len` = outputs) and the input `u` (`u_len` = inputs,
/// inside its bounds) when known, else `u` NULL (u anywhere in its bounds). Steps every member
/// and combines them; writes each constraint's verdict (BW_PLAN_SAFE, BW_PLAN_UNKNOWN,
/// BW_PLAN_UNSAFE) on the estimate verdicts use into `verdicts` and its alert into `alerts`
/// (`constraints_len` each; NULL when there are none), and the bank's record into `record`. No
/// allocation. A failure leaves the state as it was.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn bw_bank_step(
    bank: *const bw_bank,
    state: *mut bw_bank_state,
    y: *const f64,
    y_len: usize,
    u: *const f64,
    u_len: usize,
    verdicts: *mut u8,
    alerts: *mut bool,
    constraints_len: usize,
    record: *mut bw_bank_record,
) -> bw_plan_status {
    // SAFETY: NULL or the caller's state
    let Some(st) = (unsafe { state.as_mut() }) else { return BW_PLAN_ERR_NULL };
    let d = match bank_of(bank, st) {
        Ok(d) => d,
        Err(status) => return status,
    };
    if record.is_null() || (y.is_null() && y_len > 0) {
        write_message(&mut st.message, if record.is_null() { "record: is NULL" } else { "y: is NULL" });
        return BW_PLAN_ERR_NULL;
    }
    // SAFETY: checked by bw_bank_init, unchanged
    let b = unsafe { trusted_bank(d) };
    let k = b.constraint_count();
    if constraints_len != k {
        return fail(&mut st.message, PlanError::Length { at: "verdicts", expected: k, got: constraints_len });
    }
    if k > 0 && (verdicts.is_null() || alerts.is_null()) {
        write_message(&mut st.message, "verdicts: is NULL");
        return BW_PLAN_ERR_NULL;
    }
    // SAFETY: the caller's arrays of the given lengths
    let y: &[f64] = if y_len == 0 { &[] } else { unsafe { core::slice::from_raw_parts(y, y_len) } };
    let u: Option<&[f64]> = if u.is_null() {
        None
    } else if u_len == 0 {
        Some(&[])
    } else {
        // SAFETY: as above
        Some(unsafe { core::slice::from_raw_parts(u, u_len) })
    };
    // SAFETY: the buffers bw_bank_init accepted (its flags written by the library)
    let (w, pr, f, c) = unsafe { bank_buffers(st) };
    let mut s = match BankState::resume(&b, w, pr, f, c, position_of(st)) {
        Ok(s) => s,
        Err(e) => return fail(&mut st.message, e),
    };
    let step = match b.advance(&mut s, y, u) {
        Ok(step) => step,
        Err(e) => return fail(&mut st.message, e),
    };
    for j in 0..k {
        let (now, alert) = b.judge(&step, j);
        let code = match now {
            Verdict::Safe => crate::BW_PLAN_SAFE,
            Verdict::Unknown => crate::BW_PLAN_UNKNOWN,
            Verdict::Unsafe => crate::BW_PLAN_UNSAFE,
        };
        // SAFETY: the caller's arrays of constraints_len entries (non-NULL, checked above)
        unsafe {
            verdicts.add(j).write(code);
            alerts.add(j).write(alert);
        }
    }
    let e = step.for_verdicts();
    // SAFETY: the caller's record (non-NULL, checked above)
    unsafe {
        record.write(bw_bank_record {
            index: step.index,
            x_lower: e.x.lower().as_ptr(),
            x_upper: e.x.upper().as_ptr(),
            x_pred_lower: e.x_pred.lower().as_ptr(),
            x_pred_upper: e.x_pred.upper().as_ptr(),
            y_lower: e.y.lower().as_ptr(),
            y_upper: e.y.upper().as_ptr(),
            y_pred_lower: e.y_pred.lower().as_ptr(),
            y_pred_upper: e.y_pred.upper().as_ptr(),
            x_tolerant_lower: step.tolerant.x.lower().as_ptr(),
            x_tolerant_upper: step.tolerant.x.upper().as_ptr(),
            faults: step.faults.as_ptr(),
            suspects: step.suspects.as_ptr(),
            excluded: step.excluded.as_ptr(),
            standing: step.standing.as_ptr(),
            refuted: step.refuted.as_ptr(),
            hypothesis_lower: step.hypothesis_lower.as_ptr(),
            hypothesis_upper: step.hypothesis_upper.as_ptr(),
            nominal_refuted: step.nominal_refuted,
            assumption_refuted: step.assumption_refuted,
            degraded: step.degraded,
            use_tolerant: step.use_tolerant,
        });
    }
    keep_position(st, s.position());
    BW_PLAN_OK
}
