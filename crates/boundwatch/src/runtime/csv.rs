//! The CSV adapter: rows `t,y1,…,yp[,u1,…,um]` in, one JSON line per row out (see
//! [`super::jsonl`]), through a [`Runtime`].
//!
//! A UTF-8 byte-order mark at the start is skipped; blank lines and lines whose first
//! non-blank character is `#` (comments) are skipped. The first other line may be a header
//! (t and the output names, and optionally the input names: 1 + p or 1 + p + m fields, none
//! of them a number); a first line that is neither a header nor a data row is an error
//! record. Each data row gives a record, or `{"line": N, "error": "..."}` when it cannot be
//! used (NaN/Inf, a missing or extra field, text, a time against the rules of
//! [`super::Runtime`], u outside its bounds). A rejected row whose time can be read still
//! counts as a sample: it fixes the time origin when it comes first, and the next accepted
//! row predicts through it (`"degraded": true`). Memory is constant: one line is held at a
//! time; every input line gives at most one output line.

use super::jsonl::{write_error, JsonLines};
use super::{Runtime, RuntimeConfig};
use crate::error::{Error, Result};
use std::io::{BufRead, BufReader, Read, Write};

/// Counts of what a stream contained.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Rows that gave a record.
    pub records: u64,
    /// Rows that gave an error record.
    pub errors: u64,
}

/// The longest input line accepted.
const MAX_LINE: usize = 1 << 20;

/// Output is handed to the writer once this much has gathered (and whenever the input
/// buffer is used up).
const OUTPUT_CHUNK: usize = 1 << 16;

/// Runs the monitor built from `config` over `input`, writing JSON lines to `output`.
///
/// Lines are handled where they lie in the input buffer (no copy); their output gathers in
/// one buffer that is handed to `output` in chunks of about 64 KiB and whenever the input
/// buffer is used up, then flushed before a read that may wait: an interactive stream gets each
/// record as soon as its row arrives, while a file is processed in large writes. Errors of the
/// input or output stream (and a line longer than 1 MiB) are returned, after the lines before
/// them were written; problems of rows become error records.
pub fn run_stream<R: Read, W: Write>(
    config: RuntimeConfig<'_>,
    mut input: BufReader<R>,
    mut output: W,
) -> Result<StreamStats> {
    let mut session = Session::new(Runtime::new(config)?);
    let io_err = |e: std::io::Error| Error::io("output", e);
    let mut partial: Vec<u8> = Vec::new();
    loop {
        let buf = input.fill_buf().map_err(|e| Error::io("input", e))?;
        if buf.is_empty() {
            if !partial.is_empty() {
                session.line(&partial);
            }
            output.write_all(&session.out).map_err(io_err)?;
            break;
        }
        let mut start = 0;
        while let Some(pos) = memchr::memchr(b'\n', &buf[start..]) {
            let end = start + pos;
            if partial.is_empty() {
                session.line(&buf[start..end]);
            } else {
                partial.extend_from_slice(&buf[start..end]);
                session.line(&partial);
                partial.clear();
            }
            if session.out.len() >= OUTPUT_CHUNK {
                output.write_all(&session.out).map_err(io_err)?;
                session.out.clear();
            }
            start = end + 1;
        }
        output.write_all(&session.out).map_err(io_err)?;
        session.out.clear();
        partial.extend_from_slice(&buf[start..]);
        if partial.len() > MAX_LINE {
            output.flush().map_err(io_err)?;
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

/// The state of a stream between lines.
struct Session {
    runtime: Runtime,
    writer: JsonLines,
    /// y and u of the current row.
    values: Vec<f64>,
    /// The number of the last line read (1-based).
    number: u64,
    /// No content line has been seen yet (a header may come).
    first: bool,
    stats: StreamStats,
    /// What the lines produced since the output was last handed on.
    out: Vec<u8>,
}

/// Why a row is not a data row: the problem, and the row's time if it could be read.
struct Rejected {
    problem: String,
    t: Option<f64>,
}

impl Session {
    fn new(runtime: Runtime) -> Self {
        let (p, m) = runtime.dimensions();
        Session {
            writer: JsonLines::new(&runtime),
            runtime,
            values: Vec::with_capacity(p + m),
            number: 0,
            first: true,
            stats: StreamStats::default(),
            out: Vec::with_capacity(OUTPUT_CHUNK + 4096),
        }
    }

    /// Handles one input line (without its newline); the output line, if any, is appended
    /// to `out`.
    fn line(&mut self, bytes: &[u8]) {
        self.number += 1;
        let bytes = if self.number == 1 { bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes) } else { bytes };
        let text = bytes.trim_ascii();
        if text.is_empty() || text[0] == b'#' {
            return;
        }
        let first = std::mem::replace(&mut self.first, false);
        let Ok(text) = std::str::from_utf8(text) else {
            self.reject(Rejected { problem: "the line is not UTF-8 text".into(), t: None });
            return;
        };
        if first && text.split(',').next().is_some_and(|f| f.trim().parse::<f64>().is_err()) {
            if let Err(problem) = self.header(text) {
                self.reject(Rejected { problem, t: None });
            }
            return;
        }
        match self.row(text) {
            Ok((t, t_text, with_u)) => {
                let (p, _) = self.runtime.dimensions();
                let (y, u) = self.values.split_at(p);
                match self.runtime.update(t, y, with_u.then_some(u)) {
                    Ok(record) => {
                        self.writer.write_record(&mut self.out, record, Some(t_text));
                        self.stats.records += 1;
                    }
                    Err(e) => self.reject(Rejected { problem: problem_of(e), t: Some(t) }),
                }
            }
            Err(rejected) => self.reject(rejected),
        }
    }

    /// Accepts a header line (1 + p or 1 + p + m fields, none a number).
    fn header(&self, text: &str) -> std::result::Result<(), String> {
        let (p, m) = self.runtime.dimensions();
        let fields = text.split(',').count();
        let numbers = text.split(',').any(|f| f.trim().parse::<f64>().is_ok());
        if !numbers && (fields == 1 + p || fields == 1 + p + m) {
            return Ok(());
        }
        let inputs = if m > 0 { format!(" (and optionally {m} input names)") } else { String::new() };
        Err(format!(
            "the first line is neither a header (t and {p} output names{inputs}, none a number) nor a data row \
             (its first field is not a number)"
        ))
    }

    /// Parses `t, y…[, u…]` into t, its text and `values` (y then u); says whether u is given.
    fn row<'t>(&mut self, text: &'t str) -> std::result::Result<(f64, &'t str, bool), Rejected> {
        let (p, m) = self.runtime.dimensions();
        let mut fields = Fields::new(text);
        let t_text = trim(fields.next().unwrap_or(""));
        let t = parse_field(t_text, 1).map_err(|problem| Rejected { problem, t: None })?;
        // one pass: parse while the fields fit, count them all; a wrong count is reported
        // before a bad value
        self.values.clear();
        let mut count = 1;
        let mut bad_value = None;
        for field in fields {
            count += 1;
            if bad_value.is_none() && self.values.len() < p + m {
                match parse_field(trim(field), count) {
                    Ok(v) => self.values.push(v),
                    Err(problem) => bad_value = Some(problem),
                }
            }
        }
        let reject = |problem: String| Rejected { problem, t: Some(t) };
        if count != 1 + p && count != 1 + p + m {
            let expected = if m > 0 {
                format!("{} (t, {p} outputs) or {} (with {m} inputs)", 1 + p, 1 + p + m)
            } else {
                format!("{} (t, {p} outputs)", 1 + p)
            };
            return Err(reject(format!("{count} fields, expected {expected}")));
        }
        if let Some(problem) = bad_value {
            return Err(reject(problem));
        }
        Ok((t, t_text, count == 1 + p + m))
    }

    fn reject(&mut self, rejected: Rejected) {
        if let Some(t) = rejected.t {
            self.runtime.skip(t);
        }
        write_error(&mut self.out, self.number, &rejected.problem);
        self.stats.errors += 1;
    }
}

/// The comma-separated fields of a line: a byte search (`memchr`) for the ASCII comma, each
/// field the slice of the line between two commas, so valid UTF-8 when the line is
/// (`str::split` with a `char` pattern costs a comparison call per match).
struct Fields<'t> {
    rest: Option<&'t str>,
}

impl<'t> Fields<'t> {
    fn new(text: &'t str) -> Self {
        Fields { rest: Some(text) }
    }
}

impl<'t> Iterator for Fields<'t> {
    type Item = &'t str;

    #[inline]
    fn next(&mut self) -> Option<&'t str> {
        let rest = self.rest?;
        match memchr::memchr(b',', rest.as_bytes()) {
            Some(i) => {
                self.rest = Some(&rest[i + 1..]);
                Some(&rest[..i])
            }
            None => {
                self.rest = None;
                Some(rest)
            }
        }
    }
}

/// The field without surrounding whitespace (`str::trim`, called only when an end is not an
/// ASCII character other than white space: Unicode white space starts and ends with bytes
/// ≥ 0x80).
#[inline]
fn trim(field: &str) -> &str {
    let plain = |b: Option<&u8>| b.is_some_and(|b| b.is_ascii() && !b.is_ascii_whitespace());
    let bytes = field.as_bytes();
    if plain(bytes.first()) && plain(bytes.last()) {
        field
    } else {
        field.trim()
    }
}

/// Field number `index` (1-based) as a finite number.
fn parse_field(field: &str, index: usize) -> std::result::Result<f64, String> {
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("field {index} is {v}; values must be finite")),
        Err(_) => Err(format!("field {index} ('{}') is not a number", field.chars().take(40).collect::<String>())),
    }
}

/// The problem of a runtime error, with the key it names.
fn problem_of(e: Error) -> String {
    match e {
        Error::Invalid { at, problem } if at == "t" => problem,
        other => other.to_string(),
    }
}
