//! The streaming monitor: CSV rows `t,y1,…,yp[,u1,…,um]` in, one JSON line per row out.
//!
//! A header line (first field not a number, e.g. `t,y1,y2,u1`) is optional; blank lines are
//! skipped. Each data row gives a record with `t`, `x_lower`, `x_upper`, `x_pred_lower`,
//! `x_pred_upper`, `y_pred_lower`, `y_pred_upper`, `verdicts` (constraint name → SAFE /
//! UNKNOWN / UNSAFE on the current interval), `alerts` (names whose predicted verdict is not
//! SAFE), `faults` (output names whose measurement is certainly inconsistent) and `degraded`.
//! Bounds are written as decimal text rounded to their safe side, so the text itself is sound.
//! A row that cannot be used (NaN/Inf, a missing or extra field, text, a time that does not
//! increase by a whole number of sampling periods, u outside its bounds) gives
//! `{"line": N, "error": "..."}` instead. Time decides the steps: a valid row k sampling
//! periods after the previous valid one first predicts through the k − 1 missing samples
//! (sound, without a measurement, using the output interval implied by the state interval),
//! and its record says `"degraded": true`; the next record from consecutive samples is
//! `"degraded": false` again. Memory is constant: one line is held at a time.

use super::decimal::{push_bounds, Direction};
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::monitor::{Monitor, Verdict};
use crate::observer::{Observer, ObserverOptions, Step};
use crate::system::Model;
use std::io::{BufRead, BufReader, Read, Write};

/// Counts of what a stream contained.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    pub records: u64,
    pub errors: u64,
}

/// Runs the monitor over `input`, writing JSON lines to `output`.
///
/// Lines are handled where they lie in the input buffer (no copy); the output is flushed each
/// time the buffer is used up, before a read that may wait, so an interactive stream gets each
/// record as soon as its row arrives, while a file is processed in large writes. Errors of the
/// output stream are returned; problems of rows become error records.
pub fn run_stream<R: Read, W: Write>(
    model: &Model,
    gain: &Gain,
    options: ObserverOptions,
    monitor: Monitor,
    output_names: &[String],
    mut input: BufReader<R>,
    mut output: W,
) -> Result<StreamStats> {
    let mut session = Session::new(model, gain, options, monitor, output_names)?;
    let io_err = |e: std::io::Error| Error::io("output", e);
    let mut partial: Vec<u8> = Vec::new();
    loop {
        let buf = input.fill_buf().map_err(|e| Error::io("input", e))?;
        if buf.is_empty() {
            if !partial.is_empty() {
                session.line(&partial)?;
                output.write_all(&session.out).map_err(io_err)?;
            }
            break;
        }
        let mut start = 0;
        while let Some(pos) = find_newline(&buf[start..]) {
            let end = start + pos;
            if partial.is_empty() {
                session.line(&buf[start..end])?;
            } else {
                partial.extend_from_slice(&buf[start..end]);
                session.line(&partial)?;
                partial.clear();
            }
            output.write_all(&session.out).map_err(io_err)?;
            start = end + 1;
        }
        partial.extend_from_slice(&buf[start..]);
        if partial.len() > MAX_LINE {
            return Err(Error::parse(
                format!("input line {}", session.number + 1),
                format!("is longer than {MAX_LINE} bytes"),
            ));
        }
        let used = buf.len();
        input.consume(used);
        output.flush().map_err(io_err)?;
    }
    output.flush().map_err(io_err)?;
    Ok(session.stats)
}

/// The index of the first b'\n' in `b`, eight bytes at a time: a byte of x ^ 0x0a… is zero
/// exactly where b has a newline, and the lowest set bit of (y − 0x01…) & !y & 0x80… marks
/// the first zero byte of y.
fn find_newline(b: &[u8]) -> Option<usize> {
    let mut i = 0;
    while let Some(chunk) = b.get(i..i + 8).and_then(|c| <[u8; 8]>::try_from(c).ok()) {
        let y = u64::from_le_bytes(chunk) ^ 0x0a0a_0a0a_0a0a_0a0a;
        let zero = y.wrapping_sub(0x0101_0101_0101_0101) & !y & 0x8080_8080_8080_8080;
        if zero != 0 {
            return Some(i + (zero.trailing_zeros() / 8) as usize);
        }
        i += 8;
    }
    b[i..].iter().position(|&c| c == b'\n').map(|p| i + p)
}

/// The longest input line accepted.
const MAX_LINE: usize = 1 << 20;

/// The state of a stream between lines.
struct Session<'a> {
    observer: Observer,
    monitor: Monitor,
    model: &'a Model,
    names: Vec<String>,
    outputs: Vec<String>,
    row: Row,
    number: u64,
    last_t: Option<f64>,
    header_allowed: bool,
    stats: StreamStats,
    /// The text of the last record's predictions (see [`write_record`]).
    pred_text: [BoundsText; 2],
    /// What the last line produced (possibly nothing).
    out: Vec<u8>,
}

impl<'a> Session<'a> {
    fn new(
        model: &'a Model,
        gain: &Gain,
        options: ObserverOptions,
        monitor: Monitor,
        output_names: &[String],
    ) -> Result<Self> {
        let (p, m) = (model.p(), model.m());
        Ok(Session {
            observer: Observer::new(model, gain, options)?,
            names: monitor.constraints().iter().map(|c| json_string(&c.name)).collect(),
            outputs: output_names.iter().map(|c| json_string(c)).collect(),
            monitor,
            model,
            row: Row { values: Vec::with_capacity(1 + p + m) },
            number: 0,
            last_t: None,
            header_allowed: true,
            stats: StreamStats::default(),
            pred_text: Default::default(),
            out: Vec::with_capacity(1024),
        })
    }

    /// Handles one input line (without its newline); the record, if any, is left in `out`.
    fn line(&mut self, bytes: &[u8]) -> Result<()> {
        self.number += 1;
        self.out.clear();
        let number = self.number;
        let text = bytes.trim_ascii();
        if text.is_empty() {
            return Ok(());
        }
        let (p, m) = (self.model.p(), self.model.m());
        let bounds = &self.model.bounds.u;
        if self.header_allowed {
            self.header_allowed = false;
            let Ok(text) = std::str::from_utf8(text) else {
                self.error(number, "the line is not UTF-8 text");
                return Ok(());
            };
            let first = text.split(',').next().unwrap_or("").trim();
            if first.parse::<f64>().is_err() {
                let fields = text.split(',').count();
                if fields != 1 + p && fields != 1 + p + m {
                    return Err(Error::parse(
                        format!("input line {number}"),
                        format!(
                            "the header has {fields} columns; expected t and {p} outputs (and optionally {m} inputs)"
                        ),
                    ));
                }
                return Ok(());
            }
        }
        let parsed = self.row.parse(text, p, m, self.last_t, self.model.ts).and_then(|(t, steps)| {
            if self.row.values.len() == 1 + p + m {
                let u = &self.row.values[1 + p..];
                if let Some(i) = (0..m).find(|&i| u[i] < bounds.lower[i] || u[i] > bounds.upper[i]) {
                    return Err(format!(
                        "u{} = {} lies outside its bounds [{}, {}]",
                        i + 1,
                        u[i],
                        bounds.lower[i],
                        bounds.upper[i]
                    ));
                }
            }
            Ok((t, steps))
        });
        let (t, steps) = match parsed {
            Err(problem) => {
                self.error(number, &problem);
                return Ok(());
            }
            Ok(v) => v,
        };
        // predict through the samples that are missing
        for _ in 1..steps {
            self.observer.step_without_measurement(&bounds.lower, &bounds.upper)?;
        }
        let y = &self.row.values[1..1 + p];
        // a row's u is known exactly; without it, u is anywhere in its bounds
        let (u_lo, u_hi) = if self.row.values.len() == 1 + p + m {
            let u = &self.row.values[1 + p..];
            (u, u)
        } else {
            (&bounds.lower[..], &bounds.upper[..])
        };
        // the row was checked (finite y, u within its bounds): no second validation
        let step = self.observer.step_validated(y, u_lo, u_hi);
        let report = self.monitor.evaluate(&step);
        write_record(
            &mut self.out,
            &mut self.pred_text,
            t,
            &step,
            &report.now,
            &report.alerts,
            &report.faults,
            &self.names,
            &self.outputs,
            steps > 1,
        );
        self.stats.records += 1;
        self.last_t = Some(t);
        Ok(())
    }

    fn error(&mut self, number: u64, problem: &str) {
        self.out.extend_from_slice(b"{\"line\":");
        self.out.extend_from_slice(itoa::Buffer::new().format(number).as_bytes());
        self.out.extend_from_slice(b",\"error\":");
        self.out.extend_from_slice(json_string(problem).as_bytes());
        self.out.extend_from_slice(b"}\n");
        self.stats.errors += 1;
    }
}

/// One parsed CSV row.
struct Row {
    values: Vec<f64>,
}

impl Row {
    /// Parses `t, y…[, u…]` and returns t and the number of sampling periods since the
    /// previous valid row (1 for the first); the error says what is wrong with the row.
    fn parse(
        &mut self,
        text: &[u8],
        p: usize,
        m: usize,
        last_t: Option<f64>,
        ts: f64,
    ) -> std::result::Result<(f64, u64), String> {
        self.values.clear();
        let mut fields = 0;
        let mut rest = text;
        loop {
            let (fast, field, next) = split_field(rest);
            fields += 1;
            if self.values.len() < 1 + p + m {
                let v = match fast {
                    Some(v) => v,
                    None => {
                        let field = std::str::from_utf8(field).map_err(|_| "the line is not UTF-8 text".to_string())?;
                        field.parse().map_err(|_| format!("field {fields} ('{}') is not a number", short(field)))?
                    }
                };
                if !v.is_finite() {
                    return Err(format!("field {fields} is {v}; measurements must be finite"));
                }
                self.values.push(v);
            }
            match next {
                Some(r) => rest = r,
                None => break,
            }
        }
        if fields != 1 + p && fields != 1 + p + m {
            let expected = if m > 0 {
                format!("{} (t, {p} outputs) or {} (with {m} inputs)", 1 + p, 1 + p + m)
            } else {
                format!("{} (t, {p} outputs)", 1 + p)
            };
            return Err(format!("{fields} fields, expected {expected}"));
        }
        let t = self.values[0];
        let Some(last) = last_t else { return Ok((t, 1)) };
        if t <= last {
            return Err(format!("time {t} does not increase (previous {last})"));
        }
        let periods = (t - last) / ts;
        // periods > 0 here: truncating periods + 0.5 rounds to nearest without a libm call
        let steps = if periods < MAX_GAP as f64 * 2.0 { ((periods + 0.5) as u64) as f64 } else { periods };
        if (periods - steps).abs() > 1e-3 * periods.max(1.0) || steps < 1.0 {
            return Err(format!("time {t} is not a whole number of sampling periods ({ts} s) after {last}"));
        }
        if steps > MAX_GAP as f64 {
            return Err(format!(
                "time {t} is {steps} sampling periods after {last}: more than {MAX_GAP} to predict through"
            ));
        }
        Ok((t, steps as u64))
    }
}

/// 10^0 … 10^22, all exact in f64.
const POW10: [f64; 23] = {
    let mut t = [1.0; 23];
    let mut i = 1;
    while i < 23 {
        t[i] = t[i - 1] * 10.0;
        i += 1;
    }
    t
};

/// Splits the first field off `text` (up to the first ',') and returns (value, field, rest
/// after the comma); the bytes need not be UTF-8 (a field that is used as text is checked). The field is trimmed of ASCII white space. The value is there when the
/// field is a plain decimal `[±]digits[.digits]` of at most 19 digits that [`quotient`] can
/// convert: it is then the correctly rounded value, what `str::parse` gives; otherwise the
/// caller parses the field.
fn split_field(text: &[u8]) -> (Option<f64>, &[u8], Option<&[u8]>) {
    let b = text;
    let mut i = 0;
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    let start = i;
    let negative = i < b.len() && b[i] == b'-';
    if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
        i += 1;
    }
    // the digits before and after the point, eight at a time where possible
    let (mut w, mut decimals, mut digits, mut overflow) = (0u64, 0usize, 0usize, false);
    for part in 0..2 {
        let before = digits;
        while let Some(v) = eight_digits(b, i) {
            overflow |= w >= 100_000_000_000;
            w = w.wrapping_mul(100_000_000).wrapping_add(v);
            digits += 8;
            i += 8;
        }
        while let Some(d) = b.get(i).map(|c| c.wrapping_sub(b'0')).filter(|d| *d <= 9) {
            overflow |= w >= 1_000_000_000_000_000_000;
            w = w.wrapping_mul(10).wrapping_add(d as u64);
            digits += 1;
            i += 1;
        }
        if part == 0 {
            if b.get(i) != Some(&b'.') {
                break;
            }
            i += 1;
        } else {
            decimals = digits - before;
        }
    }
    let mut end = i;
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    let plain = i == b.len() || b[i] == b',';
    let comma = if plain { i } else { i + b[i..].iter().position(|&c| c == b',').unwrap_or(b.len() - i) };
    if !plain {
        end = comma;
    }
    let field = text[start..end].trim_ascii_end();
    let next = (comma < b.len()).then(|| &text[comma + 1..]);
    let fast = if plain && digits > 0 && !overflow { quotient(w, decimals) } else { None };
    (fast.map(|v| if negative { -v } else { v }), field, next)
}

/// w / 10^d correctly rounded to f64, or None when this cannot decide (the caller then uses
/// `str::parse`). For w ≤ 2^53 and d ≤ 22 one division of exact numbers is correctly rounded
/// (Clinger's fast path). For a larger w (up to 19 digits) that division is within about an
/// ulp; the candidate c = m · 2^−f is the nearest f64 exactly when
/// |w · 2^(f+1) − 2m · 10^d| < 10^d, which is checked in 128-bit integers (for f ≤ 62, d ≤ 21),
/// and otherwise its neighbour on the side of w / 10^d is checked the same way. Ties and the
/// lower edge of a binade are left to the caller.
fn quotient(w: u64, d: usize) -> Option<f64> {
    let c = w as f64 / *POW10.get(d)?;
    if w <= 1 << 53 {
        return Some(c);
    }
    let pow = 10u128.checked_pow(u32::try_from(d).ok().filter(|d| *d <= 21)?)?;
    let mut c = c;
    for _ in 0..2 {
        let bits = c.to_bits();
        let m = (bits & ((1 << 52) - 1)) | (1 << 52);
        let f = 1075 - ((bits >> 52) & 0x7ff) as i64;
        if !(1..=62).contains(&f) || m == 1 << 52 {
            return None;
        }
        let (lhs, rhs) = ((w as u128) << (f + 1), 2 * (m as u128) * pow);
        match (lhs.abs_diff(rhs).cmp(&pow), lhs > rhs) {
            (std::cmp::Ordering::Less, _) => return Some(c),
            (std::cmp::Ordering::Equal, _) => return None,
            (std::cmp::Ordering::Greater, true) => c = c.next_up(),
            (std::cmp::Ordering::Greater, false) => c = c.next_down(),
        }
    }
    None
}

/// The value of the eight ASCII digits at `b[i..i + 8]`, if they all are digits (SWAR: each
/// byte's high nibble is 3 before and after adding 6; then pairs, quads and the whole are
/// combined by three multiplications).
#[inline]
fn eight_digits(b: &[u8], i: usize) -> Option<u64> {
    let x = u64::from_le_bytes(b.get(i..i + 8)?.try_into().ok()?);
    const HIGH: u64 = 0xf0f0_f0f0_f0f0_f0f0;
    if x & HIGH != 0x3030_3030_3030_3030 || x.wrapping_add(0x0606_0606_0606_0606) & HIGH != 0x3030_3030_3030_3030 {
        return None;
    }
    let x = ((x & 0x0f0f_0f0f_0f0f_0f0f).wrapping_mul(2561)) >> 8;
    let x = ((x & 0x00ff_00ff_00ff_00ff).wrapping_mul(6_553_601)) >> 16;
    Some(((x & 0x0000_ffff_0000_ffff).wrapping_mul(42_949_672_960_001)) >> 32)
}

/// The longest gap (in sampling periods) the monitor predicts through.
const MAX_GAP: u64 = 100_000;

fn short(s: &str) -> String {
    s.chars().take(40).collect()
}

/// A JSON string literal.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

fn push_f64(out: &mut Vec<u8>, v: f64) {
    let mut buf = zmij::Buffer::new();
    out.extend_from_slice(buf.format_finite(v).as_bytes());
}

/// The (already quoted) names whose flag is set, comma-separated.
fn push_flagged(out: &mut Vec<u8>, names: &[String], flags: &[bool]) {
    let mut first = true;
    for (name, flag) in names.iter().zip(flags) {
        if *flag {
            if !first {
                out.push(b',');
            }
            out.extend_from_slice(name.as_bytes());
            first = false;
        }
    }
}

/// Bounds and their text, as last written.
#[derive(Debug, Default)]
struct BoundsText {
    values: Vec<f64>,
    text: Vec<u8>,
}

/// A JSON array of bounds, each written on its safe side (see [`super::decimal`]); when
/// `known` holds exactly these values, its text is copied instead. When `keep` is given, the
/// values and their text are stored in it.
fn push_array(
    out: &mut Vec<u8>,
    key: &str,
    values: &[f64],
    direction: Direction,
    known: Option<&BoundsText>,
    keep: Option<&mut BoundsText>,
) {
    out.extend_from_slice(b",\"");
    out.extend_from_slice(key.as_bytes());
    out.extend_from_slice(b"\":[");
    let start = out.len();
    match known {
        Some(k) if k.values == values => out.extend_from_slice(&k.text),
        _ => push_bounds(out, values, direction),
    }
    if let Some(keep) = keep {
        keep.values.clear();
        keep.values.extend_from_slice(values);
        keep.text.clear();
        keep.text.extend_from_slice(&out[start..]);
    }
    out.push(b']');
}

/// Writes one record. The current interval x[t] is the last record's prediction of x[t+1]
/// unless the measurement tightened it, so its text is taken from `pred` when the values are
/// the same (same f64, same text); `pred` then keeps this record's predictions.
#[allow(clippy::too_many_arguments)]
fn write_record(
    out: &mut Vec<u8>,
    pred: &mut [BoundsText; 2],
    t: f64,
    step: &Step<'_>,
    verdicts: &[Verdict],
    alerts: &[bool],
    faults: &[bool],
    names: &[String],
    outputs: &[String],
    degraded: bool,
) {
    let [pred_lower, pred_upper] = pred;
    out.extend_from_slice(b"{\"t\":");
    push_f64(out, t);
    push_array(out, "x_lower", step.x_lower, Direction::Down, Some(pred_lower), None);
    push_array(out, "x_upper", step.x_upper, Direction::Up, Some(pred_upper), None);
    push_array(out, "x_pred_lower", step.x_pred_lower, Direction::Down, None, Some(pred_lower));
    push_array(out, "x_pred_upper", step.x_pred_upper, Direction::Up, None, Some(pred_upper));
    push_array(out, "y_pred_lower", step.y_pred_lower, Direction::Down, None, None);
    push_array(out, "y_pred_upper", step.y_pred_upper, Direction::Up, None, None);
    out.extend_from_slice(b",\"verdicts\":{");
    for (i, (name, v)) in names.iter().zip(verdicts).enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(name.as_bytes());
        out.push(b':');
        out.extend_from_slice(match v {
            Verdict::Safe => b"\"SAFE\"",
            Verdict::Unknown => b"\"UNKNOWN\"",
            Verdict::Unsafe => b"\"UNSAFE\"",
        });
    }
    out.extend_from_slice(b"},\"alerts\":[");
    push_flagged(out, names, alerts);
    out.extend_from_slice(b"],\"faults\":[");
    push_flagged(out, outputs, faults);
    out.extend_from_slice(b"],\"degraded\":");
    out.extend_from_slice(if degraded { b"true" } else { b"false" });
    out.extend_from_slice(b"}\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// x < 10^8 as eight ASCII digits.
    fn eight(mut x: u64) -> [u8; 8] {
        let mut d = [b'0'; 8];
        for k in (0..8).rev() {
            d[k] = b'0' + (x % 10) as u8;
            x /= 10;
        }
        d
    }

    #[test]
    fn eight_digits_reads_every_value_and_rejects_other_bytes() {
        for x in 0..100_000_000u64 {
            assert_eq!(eight_digits(&eight(x), 0), Some(x), "{x}");
        }
        for k in 0..8 {
            for c in (0..=255u8).filter(|c| !c.is_ascii_digit()) {
                let mut d = eight(12_345_678);
                d[k] = c;
                assert_eq!(eight_digits(&d, 0), None, "byte {c} at {k}");
            }
        }
        assert_eq!(eight_digits(b"1234567", 0), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        /// The fast reading, when given, is exactly what `str::parse` gives; the field and
        /// the rest are split at the first comma.
        #[test]
        fn split_field_agrees_with_str_parse(
            field in "[ ]{0,2}[-+]?[0-9]{0,20}(\\.[0-9]{0,25})?[ ]{0,2}|[ -~]{0,12}",
            rest in proptest::option::of("[0-9,]{0,10}"),
        ) {
            let text = match &rest { Some(r) => format!("{field},{r}"), None => field.clone() };
            if field.contains(',') {
                return Ok(());
            }
            let (fast, f, next) = split_field(text.as_bytes());
            prop_assert_eq!(f, field.trim_ascii().as_bytes());
            prop_assert_eq!(next, rest.as_deref().map(str::as_bytes));
            if let Some(v) = fast {
                let reference: f64 = std::str::from_utf8(f).unwrap().parse().unwrap();
                prop_assert_eq!(v.to_bits(), reference.to_bits(), "{:?}", f);
            }
        }

        /// Shortest and fixed-precision forms of random f64 (16–17 digits are common): the fast
        /// reading, which takes most of them, is bit-exact.
        #[test]
        fn quotient_is_correctly_rounded(bits in any::<u64>(), scale in -8i32..12, decimals in 0usize..20) {
            let v = (f64::from_bits(bits) % 1.0).abs() * 10f64.powi(scale);
            for text in [format!("{v}"), format!("{v:.decimals$}")] {
                let (fast, _, _) = split_field(text.as_bytes());
                if let Some(x) = fast {
                    prop_assert_eq!(x.to_bits(), text.parse::<f64>().unwrap().to_bits(), "{}", text);
                }
            }
        }

        #[test]
        fn find_newline_finds_the_first(bytes in proptest::collection::vec(prop_oneof![Just(b'\n'), any::<u8>()], 0..80)) {
            prop_assert_eq!(find_newline(&bytes), bytes.iter().position(|&c| c == b'\n'));
        }
    }

    #[test]
    fn long_fields_take_the_fast_path_too() {
        let mut rng = crate::scenario::Rng::new(11);
        let mut fast = 0;
        for _ in 0..100_000 {
            let text = format!("{}", rng.uniform(-2000.0, 2000.0));
            let (v, _, _) = split_field(text.as_bytes());
            if let Some(v) = v {
                assert_eq!(v.to_bits(), text.parse::<f64>().unwrap().to_bits(), "{text}");
                fast += 1;
            }
        }
        assert!(fast > 99_000, "{fast}");
    }

    #[test]
    fn typical_fields_take_the_fast_path() {
        for (text, v) in [("12.5", 12.5), (" -0.001 ", -0.001), ("+7", 7.0), ("0.05", 0.05), ("-0", -0.0), (".5", 0.5)]
        {
            let (fast, _, _) = split_field(text.as_bytes());
            assert_eq!(fast.map(f64::to_bits), Some(f64::to_bits(v)), "{text}");
        }
        for text in ["1e5", "inf", "nan", "1.2.3", "12345678901234567890", "", "-", "."] {
            assert_eq!(split_field(text.as_bytes()).0, None, "{text}");
        }
    }
}
