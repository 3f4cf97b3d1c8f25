//! The JSON-lines writer: one line per [`Record`], `{"line": N, "error": "..."}` per rejected
//! row.
//!
//! A record has the keys of [`super::RECORD_FIELDS`], in that order: `{"t", "index", "x_lower",
//! "x_upper", "x_pred_lower", "x_pred_upper", "y_pred_lower", "y_pred_upper", "verdicts",
//! "alerts", "faults", "degraded", "missed", "unbounded"}`. With the bank of observers,
//! `"x_tolerant_lower", "x_tolerant_upper"` follow the predicted output and `"suspects",
//! "excluded", "assumption_refuted", "hypotheses"` follow `faults` (whose names are then the
//! bank's units; `hypotheses` is an array of `{"ignores": [output names], "x_lower",
//! "x_upper", "refuted", "since"}`, `since` the index of the record at which the hypothesis was
//! refuted, `null` while it is not); a
//! record whose sample came with a candidate command has `"shield": {"accept", "command",
//! "certified", "steps_to_terminal"}` before `degraded`. Keys of a part that is not there are
//! left out.
//! Bounds are written as decimal text rounded to their safe side (see [`crate::io::decimal`]),
//! so the text itself is sound whether it is read back as f64 or as an exact decimal; times and
//! commands as the shortest text that reads back to the same f64.

use super::{Record, Runtime};
use crate::io::decimal::{push_bounds, Direction, MAX_LEN};
use crate::monitor::Verdict;

/// Bounds and their text, as last written.
#[derive(Debug, Default, Clone)]
struct BoundsText {
    values: Vec<f64>,
    text: Vec<u8>,
    /// Every value was written as a number (none as `null`).
    bounded: bool,
}

/// Writes records of one [`Runtime`] as JSON lines; keeps the quoted names and the text of
/// the last prediction (the next record's current interval is usually the same values).
#[derive(Debug, Clone)]
pub struct JsonLines {
    /// `"name":` of each constraint, the verdict's key.
    verdict_keys: Vec<Vec<u8>>,
    constraint_names: Vec<String>,
    /// The outputs, or the bank's units when it runs.
    fault_names: Vec<String>,
    /// The text of the last record's predicted state (lower, upper).
    pred_text: [BoundsText; 2],
    /// With the bank, per hypothesis: `{"ignores":[names],"x_lower":[`.
    hypothesis_heads: Vec<Vec<u8>>,
}

impl JsonLines {
    /// A writer for the records of `runtime`.
    pub fn new(runtime: &Runtime) -> Self {
        let r = runtime.record();
        let constraint_names: Vec<String> = r.constraint_names.iter().map(|n| json_string(n)).collect();
        JsonLines {
            verdict_keys: constraint_names.iter().map(|n| [n.as_bytes(), b":"].concat()).collect(),
            constraint_names,
            fault_names: r.fault_names.iter().map(|n| json_string(n)).collect(),
            hypothesis_heads: r.bank.as_ref().map_or_else(Vec::new, |b| {
                b.ignores
                    .iter()
                    .map(|names| {
                        let quoted: Vec<String> = names.iter().map(|n| json_string(n)).collect();
                        format!("{{\"ignores\":[{}],\"x_lower\":[", quoted.join(",")).into_bytes()
                    })
                    .collect()
            }),
            // room for the longest text of n bounds (MAX_LEN bytes and a comma each): the writer
            // allocates nothing per record
            pred_text: std::array::from_fn(|_| BoundsText {
                values: Vec::with_capacity(r.x.len()),
                text: Vec::with_capacity((MAX_LEN + 1) * r.x.len()),
                bounded: false,
            }),
        }
    }

    /// Appends the record as one line to `out`. `t_text` is the time as the input gave it;
    /// it is echoed when it is a JSON number, otherwise the time is written as the shortest
    /// text that reads back to it.
    pub fn write_record(&mut self, out: &mut Vec<u8>, record: &Record, t_text: Option<&str>) {
        let [pred_lower, pred_upper] = &mut self.pred_text;
        out.extend_from_slice(b"{\"t\":");
        match t_text.filter(|t| is_json_number(t.as_bytes())) {
            Some(text) => out.extend_from_slice(text.as_bytes()),
            None => push_f64(out, record.t()),
        }
        out.extend_from_slice(b",\"index\":");
        out.extend_from_slice(itoa::Buffer::new().format(record.index()).as_bytes());
        let x = record.x();
        // the current interval x[t] is the last prediction unless the measurement tightened
        // it: its text is then reused (same f64 values, same text); `bounded` follows the
        // text, so the "unbounded" flag costs no second pass over the values
        let mut bounded = push_array(out, b",\"x_lower\":[", x.lower(), Direction::Down, Some(pred_lower), None);
        bounded &= push_array(out, b",\"x_upper\":[", x.upper(), Direction::Up, Some(pred_upper), None);
        let xp = record.x_pred();
        bounded &= push_array(out, b",\"x_pred_lower\":[", xp.lower(), Direction::Down, None, Some(pred_lower));
        bounded &= push_array(out, b",\"x_pred_upper\":[", xp.upper(), Direction::Up, None, Some(pred_upper));
        let yp = record.y_pred();
        push_array(out, b",\"y_pred_lower\":[", yp.lower(), Direction::Down, None, None);
        push_array(out, b",\"y_pred_upper\":[", yp.upper(), Direction::Up, None, None);
        if let Some(xt) = record.x_tolerant() {
            bounded &= push_array(out, b",\"x_tolerant_lower\":[", xt.lower(), Direction::Down, None, None);
            bounded &= push_array(out, b",\"x_tolerant_upper\":[", xt.upper(), Direction::Up, None, None);
        }
        out.extend_from_slice(b",\"verdicts\":{");
        for (i, (key, v)) in self.verdict_keys.iter().zip(&record.now).enumerate() {
            if i > 0 {
                out.push(b',');
            }
            out.extend_from_slice(key);
            out.extend_from_slice(match v {
                Verdict::Safe => b"\"SAFE\"",
                Verdict::Unknown => b"\"UNKNOWN\"",
                Verdict::Unsafe => b"\"UNSAFE\"",
            });
        }
        out.extend_from_slice(b"},\"alerts\":[");
        push_flagged(out, &self.constraint_names, &record.alerts);
        out.extend_from_slice(b"],\"faults\":[");
        push_flagged(out, &self.fault_names, &record.faults);
        if let Some(bank) = &record.bank {
            out.extend_from_slice(b"],\"suspects\":[");
            push_flagged(out, &self.fault_names, &bank.suspects);
            out.extend_from_slice(b"],\"excluded\":[");
            push_flagged(out, &self.fault_names, &bank.excluded);
            out.extend_from_slice(if bank.assumption_refuted {
                b"],\"assumption_refuted\":true"
            } else {
                b"],\"assumption_refuted\":false"
            });
            out.extend_from_slice(b",\"hypotheses\":[");
            let n = record.x.len();
            for (i, head) in self.hypothesis_heads.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                let range = i * n..(i + 1) * n;
                out.extend_from_slice(head);
                push_bounds(out, &bank.hypothesis_lower[range.clone()], Direction::Down);
                out.extend_from_slice(b"],\"x_upper\":[");
                push_bounds(out, &bank.hypothesis_upper[range], Direction::Up);
                if bank.refuted[i] {
                    out.extend_from_slice(b"],\"refuted\":true,\"since\":");
                    out.extend_from_slice(itoa::Buffer::new().format(bank.refuted_since[i]).as_bytes());
                    out.push(b'}');
                } else {
                    out.extend_from_slice(b"],\"refuted\":false,\"since\":null}");
                }
            }
            out.push(b']');
        } else {
            out.push(b']');
        }
        if let Some(decision) = record.shield() {
            out.extend_from_slice(if decision.accept {
                b",\"shield\":{\"accept\":true,\"command\":["
            } else {
                b",\"shield\":{\"accept\":false,\"command\":["
            });
            for (i, c) in decision.command.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                push_f64(out, *c);
            }
            out.extend_from_slice(if decision.certified {
                b"],\"certified\":true,\"steps_to_terminal\":"
            } else {
                b"],\"certified\":false,\"steps_to_terminal\":"
            });
            out.extend_from_slice(itoa::Buffer::new().format(decision.steps_to_terminal).as_bytes());
            out.push(b'}');
        }
        out.extend_from_slice(if record.degraded() { b",\"degraded\":true" } else { b",\"degraded\":false" });
        out.extend_from_slice(b",\"missed\":");
        out.extend_from_slice(itoa::Buffer::new().format(record.missed()).as_bytes());
        debug_assert_eq!(bounded, !record.unbounded());
        out.extend_from_slice(if bounded { b",\"unbounded\":false}\n" } else { b",\"unbounded\":true}\n" });
    }
}

/// Appends `{"line": N, "error": "problem"}` and a newline.
pub fn write_error(out: &mut Vec<u8>, line: u64, problem: &str) {
    out.extend_from_slice(b"{\"line\":");
    out.extend_from_slice(itoa::Buffer::new().format(line).as_bytes());
    out.extend_from_slice(b",\"error\":");
    out.extend_from_slice(json_string(problem).as_bytes());
    out.extend_from_slice(b"}\n");
}

/// True when `b` is a number in JSON's grammar: `-?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?`.
fn is_json_number(b: &[u8]) -> bool {
    let digits = |i: usize| b[i.min(b.len())..].iter().take_while(|c| c.is_ascii_digit()).count();
    let mut i = usize::from(b.first() == Some(&b'-'));
    match digits(i) {
        0 => return false,
        d if d > 1 && b[i] == b'0' => return false,
        d => i += d,
    }
    if b.get(i) == Some(&b'.') {
        let d = digits(i + 1);
        if d == 0 {
            return false;
        }
        i += 1 + d;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        let d = digits(i);
        if d == 0 {
            return false;
        }
        i += d;
    }
    i == b.len()
}

/// A JSON string literal.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// The shortest text that reads back to the finite `v` (exact: a time or a command, not a
/// bound).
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

/// A JSON array of bounds, each written on its safe side, after `key` (`,"name":[`); when
/// `known` holds exactly these values, its text is copied instead. When `keep` is given, the
/// values and their text are stored in it. Returns true when no value was written as `null`.
fn push_array(
    out: &mut Vec<u8>,
    key: &[u8],
    values: &[f64],
    direction: Direction,
    known: Option<&BoundsText>,
    keep: Option<&mut BoundsText>,
) -> bool {
    out.extend_from_slice(key);
    let start = out.len();
    let bounded = match known {
        Some(k) if k.values == values => {
            out.extend_from_slice(&k.text);
            k.bounded
        }
        _ => push_bounds(out, values, direction),
    };
    if let Some(keep) = keep {
        keep.values.clear();
        keep.values.extend_from_slice(values);
        keep.text.clear();
        keep.text.extend_from_slice(&out[start..]);
        keep.bounded = bounded;
    }
    out.push(b']');
    bounded
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_numbers_are_recognised() {
        for ok in ["0", "-0", "9.95", "1e5", "-1.5E-3", "12", "0.001"] {
            assert!(is_json_number(ok.as_bytes()), "{ok}");
        }
        for bad in ["", "-", "+7", ".5", "1.", "007", "1e", "1e+", "inf", "NaN", "1,2", " 1", "0x1"] {
            assert!(!is_json_number(bad.as_bytes()), "{bad}");
        }
        for (text, ok) in [("9.95", true), ("01", false)] {
            let v: serde_json::Result<serde_json::Value> = serde_json::from_str(text);
            assert_eq!(v.is_ok(), ok, "{text}");
        }
    }
}
