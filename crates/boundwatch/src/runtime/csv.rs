//! The CSV adapter: rows `t,y1,…,yp[,u1,…,um][,candidate[0],…]` in, one JSON line per row
//! out (see [`super::jsonl`]), through a [`Runtime`].
//!
//! A UTF-8 byte-order mark at the start is skipped; blank lines and lines whose first
//! non-blank character is `#` (comments) are skipped. The first other line may be a header
//! (t and the output names, and optionally the input names: 1 + p or 1 + p + m fields, none
//! of them a number; a name holding a comma or a quote is quoted as RFC 4180 says, as the
//! `simulate` command writes it); a first line that is neither a header nor a data row is an
//! error record. Each data row gives a record, or `{"line": N, "error": "..."}` when it cannot be
//! used (NaN/Inf, a missing or extra field, text, a time against the rules of
//! [`super::Runtime`], u outside its bounds). A rejected row whose time can be read still
//! counts as a sample: it fixes the time origin when it comes first, and the next accepted
//! row predicts through it (`"degraded": true`). Memory is constant: one line is held at a
//! time (on two threads, two batches of at most 256 lines' records); every input line gives
//! at most one output line.
//!
//! **Candidate commands** for the shield: a header whose last columns are `candidate[0]`,
//! `candidate[1]`, … (one per network output, 0-based, in order) declares them; every row then
//! has exactly the header's fields, and each record carries the shield's decision
//! ([`Runtime::update_shielded`]). Such a header is refused, with an error naming its line and
//! column that stops the stream, when the runtime has no shield (the system file has no
//! `[shield]`), when the columns are not exactly `candidate[0]` … `candidate[c − 1]` for the
//! shield's c commands at the end, or when the columns before them are not 1 + p or 1 + p + m.
//! Without candidate columns a shield decides nothing and the records have no `shield` key.

use super::jsonl::{write_error, JsonLines};
use super::{Record, Runtime, RuntimeConfig};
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
pub(super) const OUTPUT_CHUNK: usize = 1 << 16;

/// Runs the monitor built from `config` over `input`, writing JSON lines to `output` (the
/// nominal monitor; [`run_stream_with`] runs any [`Runtime`], with a bank or a shield).
pub fn run_stream<R: Read, W: Write + Send>(
    config: RuntimeConfig<'_>,
    input: BufReader<R>,
    output: W,
) -> Result<StreamStats> {
    run_stream_with(Runtime::new(config)?, input, output)
}

/// Runs `runtime` (fresh, as built) over `input`, writing JSON lines to `output`.
///
/// Lines are handled where they lie in the input buffer (no copy); their output gathers in
/// one buffer that is handed to `output` in chunks of about 64 KiB and whenever the input
/// buffer is used up, then flushed: an interactive stream gets each record as soon as its row
/// arrives, while a file is processed in large writes. Errors of the input or output stream, a
/// line longer than 1 MiB and a header the runtime cannot follow (candidate columns, see the
/// module documentation) are returned, after the lines before them were written; problems of
/// rows become error records.
///
/// On the calling thread ([`StreamThreads::One`]); [`run_stream_threads`] can hand the
/// formatting to a second thread, with the same output byte for byte (docs/performance.md
/// measures both: on the project's 2-core machine two threads did not stream faster).
pub fn run_stream_with<R: Read, W: Write + Send>(
    runtime: Runtime,
    input: BufReader<R>,
    output: W,
) -> Result<StreamStats> {
    run_stream_threads(runtime, input, output, StreamThreads::One)
}

/// How many threads [`run_stream_threads`] runs a stream on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StreamThreads {
    /// Two when the machine has more than one core (`std::thread::available_parallelism`) and
    /// the input fills the reader's buffer at its first read (a small input, or one that
    /// arrives a little at a time from the start, stays on one).
    Auto,
    /// The calling thread reads, steps and writes, in sequence ([`run_stream`]'s choice).
    #[default]
    One,
    /// The calling thread reads the rows and steps the runtime; a second thread formats the
    /// records and writes them.
    Two,
}

/// [`run_stream_with`] on the given threads. The output, the errors and the counts are the
/// same whatever the threads; with two, `output` is written from the second thread (hence
/// `Send`), in the same chunks, and flushed whenever the input buffer is used up, as soon as
/// the records of its rows are formatted (so an interactive stream still gets each record
/// without waiting for the next row).
pub fn run_stream_threads<R: Read, W: Write + Send>(
    runtime: Runtime,
    mut input: BufReader<R>,
    output: W,
    threads: StreamThreads,
) -> Result<StreamStats> {
    let two = match threads {
        StreamThreads::One => false,
        StreamThreads::Two => true,
        StreamThreads::Auto => {
            let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
            let capacity = input.capacity();
            // (a failing first read is reported by the sequential path)
            cores > 1 && input.fill_buf().is_ok_and(|b| b.len() == capacity)
        }
    };
    let mut session = Session::new(runtime);
    if two {
        super::pipeline::run(&mut session, input, output)?;
    } else {
        let mut sink = Sequential::new(&session.runtime, output);
        drive(&mut session, input, &mut sink)?;
    }
    Ok(session.stats)
}

/// One accepted row of a stream as [`collect_stream`] returns it: the sample (its index, y
/// and u when the row gave it) and the monitor's record for it.
#[derive(Debug, Clone)]
pub struct Collected {
    /// The sample.
    pub sample: crate::limit::Sample,
    /// The record the runtime gave for it.
    pub record: super::Record,
}

/// Runs `runtime` over `input` like [`run_stream_with`] (the same rules for rows, headers and
/// errors), keeping every accepted row with its record instead of writing JSON lines: the
/// input of the exact limit ([`crate::limit`]) beside the monitor's intervals. Memory grows
/// with the number of rows.
pub fn collect_stream<R: Read>(runtime: Runtime, input: BufReader<R>) -> Result<(Vec<Collected>, StreamStats)> {
    let mut session = Session::new(runtime);
    let mut sink = Collect(Vec::new());
    drive(&mut session, input, &mut sink)?;
    Ok((sink.0, session.stats))
}

/// Where the output of a stream's lines goes, in input order.
pub(super) trait Sink {
    /// The record of an accepted row.
    fn record(&mut self, record: &Record, row: &Row<'_>) -> Result<()>;
    /// The error record of line `line`.
    fn error(&mut self, line: u64, problem: &str) -> Result<()>;
    /// After each line: hands on the output when much has gathered.
    fn line_done(&mut self) -> Result<()>;
    /// The input buffer is used up (the next read may wait): hands on and flushes the output.
    fn buffer_done(&mut self) -> Result<()>;
    /// The input ended, or the stream stops with an error: hands on and flushes the output.
    fn finish(&mut self) -> Result<()>;
}

fn output_error(e: std::io::Error) -> Error {
    Error::io("output", e)
}

/// The sequential sink: the records written as JSON lines into one buffer, handed to the output
/// in chunks of [`OUTPUT_CHUNK`].
pub(super) struct Sequential<W> {
    pub(super) writer: JsonLines,
    pub(super) out: Vec<u8>,
    pub(super) output: W,
}

impl<W: Write> Sequential<W> {
    pub(super) fn new(runtime: &Runtime, output: W) -> Self {
        Sequential { writer: JsonLines::new(runtime), out: Vec::with_capacity(OUTPUT_CHUNK + 4096), output }
    }

    /// Hands on what gathered.
    pub(super) fn hand_on(&mut self) -> Result<()> {
        self.output.write_all(&self.out).map_err(output_error)?;
        self.out.clear();
        Ok(())
    }

    /// Hands on what gathered once it is at least a chunk.
    #[inline]
    pub(super) fn hand_on_chunk(&mut self) -> Result<()> {
        if self.out.len() >= OUTPUT_CHUNK {
            self.hand_on()?;
        }
        Ok(())
    }

    /// Hands on what gathered and flushes the output.
    pub(super) fn hand_on_all(&mut self) -> Result<()> {
        self.hand_on()?;
        self.output.flush().map_err(output_error)
    }
}

impl<W: Write> Sink for Sequential<W> {
    fn record(&mut self, record: &Record, row: &Row<'_>) -> Result<()> {
        self.writer.write_record(&mut self.out, record, Some(row.t_text));
        Ok(())
    }

    fn error(&mut self, line: u64, problem: &str) -> Result<()> {
        write_error(&mut self.out, line, problem);
        Ok(())
    }

    fn line_done(&mut self) -> Result<()> {
        self.hand_on_chunk()
    }

    fn buffer_done(&mut self) -> Result<()> {
        self.hand_on_all()
    }

    fn finish(&mut self) -> Result<()> {
        self.hand_on_all()
    }
}

/// The sink of [`collect_stream`]: the accepted rows with their records (error records are
/// counted, not kept).
struct Collect(Vec<Collected>);

impl Sink for Collect {
    fn record(&mut self, record: &Record, row: &Row<'_>) -> Result<()> {
        let sample = crate::limit::Sample { index: record.index(), y: row.y.to_vec(), u: row.u.map(<[f64]>::to_vec) };
        self.0.push(Collected { sample, record: record.clone() });
        Ok(())
    }

    fn error(&mut self, _line: u64, _problem: &str) -> Result<()> {
        Ok(())
    }

    fn line_done(&mut self) -> Result<()> {
        Ok(())
    }

    fn buffer_done(&mut self) -> Result<()> {
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// Feeds `input` line by line through `session` into `sink`. A stream-level error is returned
/// after the sink has handed on the output of the lines before it.
pub(super) fn drive<R: Read, S: Sink>(session: &mut Session, mut input: BufReader<R>, sink: &mut S) -> Result<()> {
    let mut partial: Vec<u8> = Vec::new();
    loop {
        let buf = input.fill_buf().map_err(|e| Error::io("input", e))?;
        if buf.is_empty() {
            if !partial.is_empty() {
                if let Err(e) = session.line(&partial, sink) {
                    sink.finish()?;
                    return Err(e);
                }
            }
            return sink.finish();
        }
        let mut start = 0;
        while let Some(pos) = memchr::memchr(b'\n', &buf[start..]) {
            let end = start + pos;
            let handled = if partial.is_empty() {
                session.line(&buf[start..end], sink)
            } else {
                partial.extend_from_slice(&buf[start..end]);
                let handled = session.line(&partial, sink);
                partial.clear();
                handled
            };
            if let Err(e) = handled {
                sink.finish()?;
                return Err(e);
            }
            sink.line_done()?;
            start = end + 1;
        }
        sink.buffer_done()?;
        partial.extend_from_slice(&buf[start..]);
        if partial.len() > MAX_LINE {
            let e = Error::parse(
                format!("input line {}", session.rows.number() + 1),
                format!("is longer than {MAX_LINE} bytes"),
            );
            sink.finish()?;
            return Err(e);
        }
        let used = buf.len();
        input.consume(used);
    }
}

/// The state of a stream between lines.
pub(super) struct Session {
    pub(super) runtime: Runtime,
    rows: Rows,
    pub(super) stats: StreamStats,
}

impl Session {
    fn new(runtime: Runtime) -> Self {
        Session { rows: Rows::new(&runtime), runtime, stats: StreamStats::default() }
    }

    /// Handles one input line (without its newline); its output, if any, goes to `sink`.
    /// Errors: a header the runtime cannot follow, and the sink's.
    #[inline]
    fn line<S: Sink>(&mut self, bytes: &[u8], sink: &mut S) -> Result<()> {
        match self.rows.line(bytes)? {
            Line::Skipped | Line::Header => {}
            Line::Data(row) => {
                let result = match row.candidate {
                    Some(candidate) => self.runtime.update_shielded(row.t, row.y, row.u, candidate),
                    None => self.runtime.update(row.t, row.y, row.u),
                };
                match result {
                    Ok(record) => {
                        sink.record(record, &row)?;
                        self.stats.records += 1;
                    }
                    Err(e) => {
                        let t = row.t;
                        let problem = row_problem(e);
                        self.runtime.skip(t);
                        sink.error(self.rows.number, &problem)?;
                        self.stats.errors += 1;
                    }
                }
            }
            Line::Rejected { problem, t } => {
                if let Some(t) = t {
                    self.runtime.skip(t);
                }
                sink.error(self.rows.number, &problem)?;
                self.stats.errors += 1;
            }
        }
        Ok(())
    }
}

/// The rows of one runtime's CSV stream, read one line at a time by the module's rules (byte-order
/// mark, blank lines and comments, the header and its candidate columns, field counts, finite
/// numbers); the runtime's own checks (times, bounds) come when the row is given to it.
///
/// This is what [`run_stream_with`] does per line, for a caller that runs the loop itself: give
/// each [`Line::Data`] to [`Runtime::update`] (or [`Runtime::update_shielded`] when it has a
/// candidate) and write the record with [`JsonLines::write_record`] and the row's `t_text`, or,
/// when the runtime refuses it, [`Runtime::skip`] its time and write
/// [`write_error`]`(out, rows.number(), &row_problem(e))`; for a [`Line::Rejected`], skip its time
/// when it has one and write its problem the same way. A data row allocates nothing.
#[derive(Debug, Clone)]
pub struct Rows {
    /// The outputs p and the inputs m of a sample.
    p: usize,
    m: usize,
    /// The shield's commands, when the runtime has a shield.
    commands: Option<usize>,
    /// y, u and the candidate of the current row.
    values: Vec<f64>,
    /// The number of the last line read (1-based).
    number: u64,
    /// No content line has been seen yet (a header may come).
    first: bool,
    layout: Layout,
}

/// What one input line is.
#[derive(Debug, Clone, PartialEq)]
pub enum Line<'a> {
    /// A blank line or a comment: no output.
    Skipped,
    /// The header (it fixes whether the rows carry u and candidate commands): no output.
    Header,
    /// A data row for the runtime.
    Data(Row<'a>),
    /// A line that cannot be used: the problem its error record states, and the row's time when
    /// it could be read (the sample still counts, see [`Runtime::skip`]).
    Rejected {
        /// The error record's text.
        problem: String,
        /// The row's time, when its first field is a finite number.
        t: Option<f64>,
    },
}

/// A data row: finite numbers, as many as the layout asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    /// The sample's time.
    pub t: f64,
    /// The time as the line gives it (trimmed), echoed by the JSON writer.
    pub t_text: &'a str,
    /// The measurement (p entries).
    pub y: &'a [f64],
    /// The exogenous input (m entries), when the row gives it.
    pub u: Option<&'a [f64]>,
    /// The candidate command (one entry per network output), when the header declares them.
    pub candidate: Option<&'a [f64]>,
}

/// What the rows carry beyond t and y.
#[derive(Debug, Clone, Copy, Default)]
struct Layout {
    /// Candidate command columns at the end of each row (declared by the header).
    candidates: usize,
    /// With candidates: the rows carry u (the header says so). Without, each row says it by
    /// its number of fields.
    with_u: bool,
}

/// Why a row is not a data row: the problem, and the row's time if it could be read.
struct Rejected {
    problem: String,
    t: Option<f64>,
}

/// The fields of a header line as RFC 4180 reads them (a quoted name may hold commas, as the
/// `simulate` command writes a name with one), trimmed.
fn header_fields(text: &str) -> Vec<String> {
    let mut reader = ::csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    match reader.records().next() {
        Some(Ok(record)) => record.iter().map(|f| f.trim().to_string()).collect(),
        _ => Fields::new(text).map(|f| f.trim().to_string()).collect(),
    }
}

/// Why a first line is not a header the stream can follow.
enum HeaderProblem {
    /// Neither a header nor a data row: an error record, the stream goes on.
    Record(String),
    /// A header that declares what the runtime cannot do: the stream stops.
    Stop(Error),
}

impl Rows {
    /// The rows of a stream for `runtime` (its dimensions and whether it has a shield).
    pub fn new(runtime: &Runtime) -> Self {
        let (p, m) = runtime.dimensions();
        let commands = runtime.shield().map(|s| s.commands());
        Rows {
            p,
            m,
            commands,
            values: Vec::with_capacity(p + m + commands.unwrap_or(0)),
            number: 0,
            first: true,
            layout: Layout::default(),
        }
    }

    /// The number of the last line read (1-based; 0 before the first).
    pub fn number(&self) -> u64 {
        self.number
    }

    /// Reads one input line (without its newline; a trailing `\r` is white space).
    ///
    /// Errors: a header the runtime cannot follow (candidate columns without a shield, or not
    /// the shield's); the stream stops there.
    pub fn line<'a>(&'a mut self, bytes: &'a [u8]) -> Result<Line<'a>> {
        self.number += 1;
        let bytes = if self.number == 1 { bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes) } else { bytes };
        let text = bytes.trim_ascii();
        if text.is_empty() || text[0] == b'#' {
            return Ok(Line::Skipped);
        }
        let first = std::mem::replace(&mut self.first, false);
        let Ok(text) = std::str::from_utf8(text) else {
            return Ok(Line::Rejected { problem: "the line is not UTF-8 text".into(), t: None });
        };
        if first && text.split(',').next().is_some_and(|f| f.trim().parse::<f64>().is_err()) {
            return match self.header(text) {
                Ok(layout) => {
                    self.layout = layout;
                    Ok(Line::Header)
                }
                Err(HeaderProblem::Record(problem)) => Ok(Line::Rejected { problem, t: None }),
                Err(HeaderProblem::Stop(e)) => Err(e),
            };
        }
        match self.row(text) {
            Ok((t, t_text, with_u)) => {
                let (y, rest) = self.values.split_at(self.p);
                let (u, candidate) = rest.split_at(if with_u { self.m } else { 0 });
                Ok(Line::Data(Row {
                    t,
                    t_text,
                    y,
                    u: with_u.then_some(u),
                    candidate: (self.layout.candidates > 0).then_some(candidate),
                }))
            }
            Err(Rejected { problem, t }) => Ok(Line::Rejected { problem, t }),
        }
    }

    /// Reads a header line: 1 + p or 1 + p + m names, none a number, optionally followed by
    /// the candidate columns.
    fn header(&self, text: &str) -> std::result::Result<Layout, HeaderProblem> {
        let (p, m) = (self.p, self.m);
        let fields = header_fields(text);
        let numbers = fields.iter().any(|f| f.parse::<f64>().is_ok());
        let Some(first) = fields.iter().position(|f| f.starts_with("candidate[")) else {
            if !numbers && (fields.len() == 1 + p || fields.len() == 1 + p + m) {
                return Ok(Layout::default());
            }
            let inputs = if m > 0 { format!(" (and optionally {m} input names)") } else { String::new() };
            return Err(HeaderProblem::Record(format!(
                "the first line is neither a header (t and {p} output names{inputs}, none a number) nor a data \
                 row (its first field is not a number)"
            )));
        };
        let stop = |column: usize, problem: String| {
            HeaderProblem::Stop(Error::parse(
                format!("input line {}, column {} ('{}')", self.number, column + 1, fields[column]),
                problem,
            ))
        };
        let Some(commands) = self.commands else {
            return Err(stop(
                first,
                "is a candidate command, but the system file has no [shield] section to decide it".into(),
            ));
        };
        for (i, name) in fields[first..].iter().enumerate() {
            if *name != format!("candidate[{i}]") {
                return Err(stop(
                    first + i,
                    format!("the candidate columns are candidate[0] … candidate[{}], last", commands - 1),
                ));
            }
        }
        let given = fields.len() - first;
        if given != commands {
            return Err(stop(
                first,
                format!("the header has {given} candidate columns, the shield decides {commands} commands"),
            ));
        }
        if let Some(i) = fields[..first].iter().position(|f| f.parse::<f64>().is_ok()) {
            return Err(stop(i, "a header names its columns; this one is a number".into()));
        }
        let with_u = m > 0 && first == 1 + p + m;
        if first != 1 + p && !with_u {
            let inputs = if m > 0 { format!(" or {} (with the {m} inputs)", 1 + p + m) } else { String::new() };
            return Err(stop(
                first,
                format!("{first} columns come before it, expected {} (t and {p} outputs){inputs}", 1 + p),
            ));
        }
        Ok(Layout { candidates: commands, with_u })
    }

    /// Parses `t, y…[, u…][, candidate…]` into t, its text and `values` (y, u, candidate);
    /// says whether u is given.
    fn row<'t>(&mut self, text: &'t str) -> std::result::Result<(f64, &'t str, bool), Rejected> {
        let (p, m) = (self.p, self.m);
        let Layout { candidates, with_u } = self.layout;
        let capacity = p + m + candidates;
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
            if bad_value.is_none() && self.values.len() < capacity {
                match parse_field(trim(field), count) {
                    Ok(v) => self.values.push(v),
                    Err(problem) => bad_value = Some(problem),
                }
            }
        }
        let reject = |problem: String| Rejected { problem, t: Some(t) };
        let with_u = if candidates > 0 {
            let expected = 1 + p + if with_u { m } else { 0 } + candidates;
            if count != expected {
                let inputs = if with_u { format!(", {m} inputs") } else { String::new() };
                return Err(reject(format!(
                    "{count} fields, expected {expected} (t, {p} outputs{inputs}, {candidates} candidate commands)"
                )));
            }
            with_u
        } else {
            if count != 1 + p && count != 1 + p + m {
                let expected = if m > 0 {
                    format!("{} (t, {p} outputs) or {} (with {m} inputs)", 1 + p, 1 + p + m)
                } else {
                    format!("{} (t, {p} outputs)", 1 + p)
                };
                return Err(reject(format!("{count} fields, expected {expected}")));
            }
            count == 1 + p + m
        };
        if let Some(problem) = bad_value {
            return Err(reject(problem));
        }
        Ok((t, t_text, with_u))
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

/// The text of the error record of a row the runtime refused ([`Runtime::update`]'s error): a
/// time against the rules without its key, any other problem with the key it names.
pub fn row_problem(e: Error) -> String {
    match e {
        Error::Invalid { at, problem } if at == "t" => problem,
        other => other.to_string(),
    }
}
