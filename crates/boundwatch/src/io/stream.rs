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

use super::decimal::{push_bound, Direction};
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
                output.write_all(session.out.as_bytes()).map_err(io_err)?;
            }
            break;
        }
        let mut start = 0;
        while let Some(pos) = buf[start..].iter().position(|&c| c == b'\n') {
            let end = start + pos;
            if partial.is_empty() {
                session.line(&buf[start..end])?;
            } else {
                partial.extend_from_slice(&buf[start..end]);
                session.line(&partial)?;
                partial.clear();
            }
            output.write_all(session.out.as_bytes()).map_err(io_err)?;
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
    u_lo: Vec<f64>,
    u_hi: Vec<f64>,
    stats: StreamStats,
    /// What the last line produced (possibly nothing).
    out: String,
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
            u_lo: model.bounds.u.lower.clone(),
            u_hi: model.bounds.u.upper.clone(),
            stats: StreamStats::default(),
            out: String::with_capacity(1024),
        })
    }

    /// Handles one input line (without its newline); the record, if any, is left in `out`.
    fn line(&mut self, bytes: &[u8]) -> Result<()> {
        self.number += 1;
        self.out.clear();
        let number = self.number;
        let Ok(text) = std::str::from_utf8(bytes) else {
            self.error(number, "the line is not UTF-8 text");
            return Ok(());
        };
        let text = text.trim();
        if text.is_empty() {
            return Ok(());
        }
        let (p, m) = (self.model.p(), self.model.m());
        let bounds = &self.model.bounds.u;
        if self.header_allowed {
            self.header_allowed = false;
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
        if self.row.values.len() == 1 + p + m {
            self.u_lo.copy_from_slice(&self.row.values[1 + p..]);
            self.u_hi.copy_from_slice(&self.row.values[1 + p..]);
        } else {
            self.u_lo.copy_from_slice(&bounds.lower);
            self.u_hi.copy_from_slice(&bounds.upper);
        }
        let step = self.observer.step(y, &self.u_lo, &self.u_hi)?;
        let report = self.monitor.evaluate(&step);
        write_record(
            &mut self.out,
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
        self.out.push_str("{\"line\":");
        self.out.push_str(&number.to_string());
        self.out.push_str(",\"error\":");
        self.out.push_str(&json_string(problem));
        self.out.push_str("}\n");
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
        text: &str,
        p: usize,
        m: usize,
        last_t: Option<f64>,
        ts: f64,
    ) -> std::result::Result<(f64, u64), String> {
        self.values.clear();
        let mut fields = 0;
        for (k, field) in text.split(',').enumerate() {
            fields += 1;
            if self.values.len() == 1 + p + m {
                continue;
            }
            let field = field.trim();
            let v: f64 = field.parse().map_err(|_| format!("field {} ('{}') is not a number", k + 1, short(field)))?;
            if !v.is_finite() {
                return Err(format!("field {} is {v}; measurements must be finite", k + 1));
            }
            self.values.push(v);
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

/// The longest gap (in sampling periods) the monitor predicts through.
const MAX_GAP: u64 = 100_000;

fn short(s: &str) -> String {
    s.chars().take(40).collect()
}

/// A JSON string literal.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

fn push_f64(out: &mut String, v: f64) {
    let mut buf = zmij::Buffer::new();
    out.push_str(buf.format_finite(v));
}

/// The (already quoted) names whose flag is set, comma-separated.
fn push_flagged(out: &mut String, names: &[String], flags: &[bool]) {
    let mut first = true;
    for (name, flag) in names.iter().zip(flags) {
        if *flag {
            if !first {
                out.push(',');
            }
            out.push_str(name);
            first = false;
        }
    }
}

/// A JSON array of bounds, each written on its safe side (see [`super::decimal`]).
fn push_array(out: &mut String, key: &str, values: &[f64], direction: Direction) {
    out.push_str(",\"");
    out.push_str(key);
    out.push_str("\":[");
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_bound(out, *v, direction);
    }
    out.push(']');
}

#[allow(clippy::too_many_arguments)]
fn write_record(
    out: &mut String,
    t: f64,
    step: &Step<'_>,
    verdicts: &[Verdict],
    alerts: &[bool],
    faults: &[bool],
    names: &[String],
    outputs: &[String],
    degraded: bool,
) {
    out.push_str("{\"t\":");
    push_f64(out, t);
    push_array(out, "x_lower", step.x_lower, Direction::Down);
    push_array(out, "x_upper", step.x_upper, Direction::Up);
    push_array(out, "x_pred_lower", step.x_pred_lower, Direction::Down);
    push_array(out, "x_pred_upper", step.x_pred_upper, Direction::Up);
    push_array(out, "y_pred_lower", step.y_pred_lower, Direction::Down);
    push_array(out, "y_pred_upper", step.y_pred_upper, Direction::Up);
    out.push_str(",\"verdicts\":{");
    for (i, (name, v)) in names.iter().zip(verdicts).enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(name);
        out.push(':');
        out.push_str(match v {
            Verdict::Safe => "\"SAFE\"",
            Verdict::Unknown => "\"UNKNOWN\"",
            Verdict::Unsafe => "\"UNSAFE\"",
        });
    }
    out.push_str("},\"alerts\":[");
    push_flagged(out, names, alerts);
    out.push_str("],\"faults\":[");
    push_flagged(out, outputs, faults);
    out.push_str("],\"degraded\":");
    out.push_str(if degraded { "true" } else { "false" });
    out.push_str("}\n");
}
