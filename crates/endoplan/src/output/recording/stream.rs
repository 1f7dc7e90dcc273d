//! The recording's stream with its first logging error kept (logging goes on after an error, and
//! the session reports the first one once), and the rows of the kept iterates gathered into one
//! chunk per entity before they are sent.
//!
//! Why gather: a kept iterate of the paper's problem is about 19 rows (path, body, crossings and
//! their labels, the curve panels with their frames and labels). Logged one by one, each row is a
//! message to the SDK's batcher thread (a wake-up of that thread, then its own accumulation and
//! chunking), which was most of what `--record-every 1` cost (docs/recording.md). Between
//! [`Stream::begin_rows`] and [`Stream::end_rows`], [`Stream::log`] serializes the row as
//! `RecordingStream::log` would (the same components, a row id taken now, the time point
//! `iteration` = k) and keeps it, and [`Stream::send`] keeps a typed [`Row`] without serializing
//! it ([`super::gather`]); [`Stream::flush_rows`] sends each entity's rows as one chunk, straight
//! to the sink. What the recording holds is the same rows; only their grouping into chunks
//! differs (and no longer depends on the batcher's timer).

use std::fmt::Display;

use rerun::log::{Chunk, RowId};
use rerun::{AsComponents, EntityPath, RecordingStream, SerializedComponentBatch, TimeCell, TimeColumn, TimePoint};

use super::gather::{Gathered, Row};

/// The timeline of the gathered rows.
pub const ITERATION: &str = "iteration";

/// One gathered row: its id (taken when it was logged), its `iteration` and its components.
type Logged = (RowId, i64, Vec<SerializedComponentBatch>);

/// A recording stream and the first error logging to it gave.
pub struct Stream {
    rec: RecordingStream,
    error: Option<String>,
    /// Between `begin_rows(k)` and `end_rows()`: k, the iteration rows are gathered at.
    gathering: Option<i64>,
    /// The gathered archetype rows not yet sent, per entity in the order first logged.
    rows: Vec<(EntityPath, Vec<Logged>)>,
    /// The gathered typed rows not yet sent, per entity in the order first sent.
    typed: Vec<Gathered>,
}

impl Stream {
    /// Logs to `rec`.
    pub fn new(rec: RecordingStream) -> Self {
        Self { rec, error: None, gathering: None, rows: Vec::new(), typed: Vec::new() }
    }

    /// The stream itself (for its timelines and columns).
    pub fn rec(&self) -> &RecordingStream {
        &self.rec
    }

    /// Keeps the error of `r`, if it is the first.
    pub fn note<T, E: Display>(&mut self, r: Result<T, E>) {
        if let Err(e) = r {
            self.error.get_or_insert_with(|| e.to_string());
        }
    }

    /// From now until [`Stream::end_rows`], [`Stream::log`] gathers its rows at `iteration` = `k`
    /// instead of sending them.
    pub fn begin_rows(&mut self, k: i64) {
        self.gathering = Some(k);
    }

    /// [`Stream::log`] sends its rows again.
    pub fn end_rows(&mut self) {
        self.gathering = None;
    }

    /// Logs `what` at `path` at the current time (or gathers it, see [`Stream::begin_rows`]).
    pub fn log<A: ?Sized + AsComponents>(&mut self, path: impl Into<EntityPath>, what: &A) {
        match self.gathering {
            Some(k) => self.gather(path.into(), k, what.as_serialized_batches()),
            None => {
                let res = self.rec.log(path, what);
                self.note(res);
            }
        }
    }

    /// Logs `row` at the current time (or gathers it, see [`Stream::begin_rows`]), as
    /// [`Stream::log`] of the archetype with the same components would.
    pub fn send(&mut self, row: Row) {
        let Some(k) = self.gathering else {
            let path = row.path().to_string();
            let res = row
                .batches()
                .map_err(|e| e.to_string())
                .and_then(|b| self.rec.log_serialized_batches(path, false, b).map_err(|e| e.to_string()));
            self.note(res);
            return;
        };
        let Some(at) = self.typed.iter().position(|g| g.path() == row.path()) else {
            self.typed.push(Gathered::new(row, k));
            return;
        };
        if let Err(row) = self.typed[at].push(row, k) {
            // Other components than the rows gathered so far: those go out first.
            let done = std::mem::replace(&mut self.typed[at], Gathered::new(row, k));
            self.send_gathered(done);
        }
    }

    fn send_gathered(&mut self, g: Gathered) {
        let path = g.path().to_string();
        let res = g.columns().map_err(|e| e.to_string()).and_then(|(times, columns)| {
            let time = TimeColumn::new_sequence(ITERATION, times);
            self.rec.send_columns(path, [time], columns).map_err(|e| e.to_string())
        });
        self.note(res);
    }

    /// Keeps one row, as `RecordingStream::log` makes it: its id now, a row without components
    /// dropped.
    fn gather(&mut self, path: EntityPath, k: i64, batches: Vec<SerializedComponentBatch>) {
        if batches.is_empty() {
            return;
        }
        let row = (RowId::new(), k, batches);
        match self.rows.iter_mut().find(|(p, _)| *p == path) {
            Some((_, rows)) => rows.push(row),
            None => self.rows.push((path, vec![row])),
        }
    }

    /// Sends the gathered rows, one chunk per entity (rows in the order logged).
    pub fn flush_rows(&mut self) {
        for g in std::mem::take(&mut self.typed) {
            self.send_gathered(g);
        }
        for (path, rows) in std::mem::take(&mut self.rows) {
            let mut chunk = Chunk::builder(path);
            for (id, k, batches) in rows {
                let mut time = TimePoint::default();
                time.insert_cell(ITERATION, TimeCell::from_sequence(k));
                chunk = chunk.with_serialized_batches(id, time, batches);
            }
            match chunk.build() {
                Ok(chunk) => self.rec.send_chunk(chunk),
                Err(e) => self.note::<(), _>(Err(e)),
            }
        }
    }

    /// Sends what is gathered, and has the SDK's batcher send the rows it holds (static
    /// entities, text log, the final solution on `t`) now rather than when the stream closes:
    /// the sink encodes and writes them while the planner goes on, at points that do not depend
    /// on the machine's speed (the start, each run's end).
    pub fn send_pending(&mut self) {
        self.flush_rows();
        let res = self.rec.flush_async();
        self.note(res);
    }

    /// Logs `what` at `path` for all times.
    pub fn log_static<A: ?Sized + AsComponents>(&mut self, path: impl Into<EntityPath>, what: &A) {
        let res = self.rec.log_static(path, what);
        self.note(res);
    }

    /// Sends what is gathered, then gives the first error, consuming the stream handle (which
    /// closing a file needs).
    pub fn into_error(mut self) -> Option<String> {
        self.flush_rows();
        self.error.take()
    }
}

impl Drop for Stream {
    /// A recorder dropped without [`Stream::into_error`] (an interrupted session) still sends the
    /// rows it gathered.
    fn drop(&mut self) {
        self.flush_rows();
    }
}
