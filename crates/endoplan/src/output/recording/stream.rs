//! The recording's stream with its first logging error kept: logging goes on after an error,
//! and the session reports the first one once.

use std::fmt::Display;

use rerun::{AsComponents, EntityPath, RecordingStream};

/// A recording stream and the first error logging to it gave.
pub struct Stream {
    rec: RecordingStream,
    error: Option<String>,
}

impl Stream {
    /// Logs to `rec`.
    pub fn new(rec: RecordingStream) -> Self {
        Self { rec, error: None }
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

    /// Logs `what` at `path` at the current time.
    pub fn log<A: ?Sized + AsComponents>(&mut self, path: impl Into<EntityPath>, what: &A) {
        let res = self.rec.log(path, what);
        self.note(res);
    }

    /// Logs `what` at `path` for all times.
    pub fn log_static<A: ?Sized + AsComponents>(&mut self, path: impl Into<EntityPath>, what: &A) {
        let res = self.rec.log_static(path, what);
        self.note(res);
    }

    /// The first error, consuming the stream handle (which closing a file needs).
    pub fn into_error(self) -> Option<String> {
        self.error
    }
}
