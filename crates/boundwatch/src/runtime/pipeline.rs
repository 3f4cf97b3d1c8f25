//! The stream on two threads ([`super::StreamThreads::Two`]): the calling thread reads and
//! parses the rows and steps the runtime (a sequential dependency); a second thread formats the
//! records as JSON lines and writes them.
//!
//! The calling thread copies each record into a batch (up to [`BATCH`] lines: records, and
//! error records already written as text), and hands the batch on when it is full and whenever
//! the input buffer is used up (the next read may wait). The formatting thread writes each
//! batch's lines with the same [`super::jsonl::JsonLines`] the sequential path uses, in the same
//! order, so the bytes are the same; it hands its text to the output in chunks of about 64 KiB
//! and at the end of a batch that closed an input buffer, then flushes. Two batches go back and
//! forth (one filled while the other is formatted): memory stays bounded, and nothing is
//! allocated per line (a batch's records are set up with it and reused).
//!
//! Errors: the first error of the output (on the formatting thread) is returned, otherwise that
//! of the input or the stream's; either way after every line before it was handed on. Where the
//! second thread cannot be started, the stream runs on the calling thread alone.

use super::csv::{drive, Row, Sequential, Session, Sink};
use super::jsonl::write_error;
use super::Record;
use crate::error::{Error, Result};
use std::io::{BufReader, Read, Write};
use std::ops::Range;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

/// The most lines in one batch.
const BATCH: usize = 256;

/// The batches in circulation.
const BATCHES: usize = 2;

/// One line of a batch's output.
#[derive(Debug, Clone)]
enum Item {
    /// The next record of the batch, with the row's time text (a range of `times`).
    Record(Range<usize>),
    /// An error record's text (a range of `errors`).
    Error(Range<usize>),
}

/// Lines handed from the stepping thread to the formatting thread.
struct Batch {
    /// [`BATCH`] records, the first `used` this batch's.
    records: Vec<Record>,
    used: usize,
    items: Vec<Item>,
    /// The rows' time texts.
    times: String,
    /// The error records, as written.
    errors: Vec<u8>,
    /// The input buffer was used up after the last line: write and flush.
    flush: bool,
}

impl Batch {
    /// A batch with room for [`BATCH`] records like `record` (clones of the runtime's).
    fn new(record: &Record) -> Batch {
        Batch {
            records: vec![record.clone(); BATCH],
            used: 0,
            items: Vec::with_capacity(BATCH),
            times: String::with_capacity(BATCH * 24),
            errors: Vec::new(),
            flush: false,
        }
    }

    fn clear(&mut self) {
        self.used = 0;
        self.items.clear();
        self.times.clear();
        self.errors.clear();
        self.flush = false;
    }
}

/// The stepping thread's end: fills a batch, hands it on, takes a formatted one back.
struct Handoff {
    batch: Batch,
    /// None once the stream is finished.
    full: Option<SyncSender<Batch>>,
    free: Receiver<Batch>,
    /// Batches not yet used.
    spare: Vec<Batch>,
}

/// What the stepping thread returns when the formatting thread has stopped (the latter's
/// error replaces it).
fn formatter_gone() -> Error {
    Error::io("output", std::io::Error::other("the formatting thread stopped"))
}

impl Handoff {
    /// Hands the batch on (`flush`: the input buffer is used up) and takes the next one.
    fn send(&mut self, flush: bool) -> Result<()> {
        let Some(full) = &self.full else { return Err(formatter_gone()) };
        let next = match self.spare.pop() {
            Some(b) => b,
            // the formatting thread returns every batch it has written
            None => self.free.recv().map_err(|_| formatter_gone())?,
        };
        let mut batch = std::mem::replace(&mut self.batch, next);
        batch.flush = flush;
        full.send(batch).map_err(|_| formatter_gone())
    }

    fn pushed(&mut self, item: Item) -> Result<()> {
        self.batch.items.push(item);
        if self.batch.items.len() >= BATCH {
            self.send(false)?;
        }
        Ok(())
    }
}

impl Sink for Handoff {
    fn record(&mut self, record: &Record, row: &Row<'_>) -> Result<()> {
        let b = &mut self.batch;
        // (a batch is handed on when it holds BATCH lines)
        if let Some(slot) = b.records.get_mut(b.used) {
            slot.copy_values_from(record);
        }
        b.used += 1;
        let start = b.times.len();
        b.times.push_str(row.t_text);
        let end = b.times.len();
        self.pushed(Item::Record(start..end))
    }

    fn error(&mut self, line: u64, problem: &str) -> Result<()> {
        let b = &mut self.batch;
        let start = b.errors.len();
        write_error(&mut b.errors, line, problem);
        let end = b.errors.len();
        self.pushed(Item::Error(start..end))
    }

    fn line_done(&mut self) -> Result<()> {
        Ok(())
    }

    fn buffer_done(&mut self) -> Result<()> {
        self.send(true)
    }

    fn finish(&mut self) -> Result<()> {
        if self.full.is_none() {
            return Ok(());
        }
        let sent = self.send(true);
        // the formatting thread ends once it has written every batch
        self.full = None;
        sent
    }
}

/// Runs `session` over `input` with the formatting and writing on a second thread; the
/// returned error is the output's when there is one (see the module documentation).
pub(super) fn run<R: Read, W: Write + Send>(session: &mut Session, input: BufReader<R>, output: W) -> Result<()> {
    let (full_tx, full_rx) = sync_channel::<Batch>(BATCHES);
    let (free_tx, free_rx) = sync_channel::<Batch>(BATCHES);
    let sequential = Sequential::new(&session.runtime, output);
    let record = session.runtime.record();
    let handoff = Handoff {
        batch: Batch::new(record),
        full: Some(full_tx),
        free: free_rx,
        spare: (1..BATCHES).map(|_| Batch::new(record)).collect(),
    };
    std::thread::scope(|scope| {
        // (owned here: should a step panic, the sender goes with it and the formatting thread
        // ends, so that the scope can join it)
        let mut handoff = handoff;
        // the sink goes to the thread once it runs; where no thread can be started, the stream
        // runs on this one
        let (sink_tx, sink_rx) = sync_channel::<Sequential<W>>(1);
        let started =
            std::thread::Builder::new().name("boundwatch-stream-writer".into()).spawn_scoped(scope, move || {
                match sink_rx.recv() {
                    Ok(sink) => format(sink, full_rx, free_tx),
                    Err(_) => Ok(()),
                }
            });
        let Ok(formatter) = started else {
            let mut sequential = sequential;
            return drive(session, input, &mut sequential);
        };
        // (the thread waits for it: this send cannot fail)
        let _ = sink_tx.send(sequential);
        let stepped = drive(session, input, &mut handoff);
        // (an input error leaves the batch unsent: what it holds is written, as in sequence)
        let finished = handoff.finish();
        let formatted = match formatter.join() {
            Ok(result) => result,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        formatted.and(stepped).and(finished)
    })
}

/// The formatting thread: writes every batch's lines, returns the batch.
fn format<W: Write>(mut sink: Sequential<W>, full: Receiver<Batch>, free: SyncSender<Batch>) -> Result<()> {
    while let Ok(mut batch) = full.recv() {
        let b = &mut batch;
        let mut records = b.records.iter();
        for item in &b.items {
            match item {
                Item::Record(t) => {
                    // (every Item::Record has its record)
                    if let Some(record) = records.next() {
                        sink.writer.write_record(&mut sink.out, record, Some(&b.times[t.clone()]));
                    }
                }
                Item::Error(text) => sink.out.extend_from_slice(&b.errors[text.clone()]),
            }
            sink.hand_on_chunk()?;
        }
        if b.flush {
            sink.hand_on_all()?;
        }
        b.clear();
        // (the stepping thread may have finished: then the batch is dropped)
        let _ = free.send(batch);
    }
    sink.hand_on_all()
}
