//! The in-process bridge from a `RecordingStream` to the embedded viewer: a [`LogSink`] that
//! puts every message on a `re_log_channel` whose receiver the viewer's `App` reads
//! (`App::add_log_receiver`), like the SDK's own `GrpcServerSink` does for its server.

use std::time::Duration;

use rerun::external::re_viewer::external::re_log_channel::{self, FlushError, LogReceiver, LogSender, LogSource};
use rerun::log::{ChunkBatcherConfig, LogMsg};
use rerun::sink::{LogSink, SinkFlushError};

/// Sends a recording's messages to the viewer that holds the channel's receiver.
pub struct ViewerSink {
    tx: LogSender,
}

impl ViewerSink {
    /// A sink on the channel of `tx` (one channel carries every plan's recording).
    pub fn new(tx: LogSender) -> Self {
        Self { tx }
    }
}

/// A new channel: the sender for the plans' sinks, the receiver for `App::add_log_receiver`.
pub fn channel() -> (LogSender, LogReceiver) {
    re_log_channel::log_channel(LogSource::Sdk)
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        if self.tx.send(msg.into()).is_err() {
            rerun::external::re_log::warn_once!("the explorer's viewer is gone; dropping log messages");
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.tx.flush_blocking(timeout).map_err(|e| match e {
            FlushError::Closed => SinkFlushError::failed("the viewer closed the channel"),
            FlushError::Timeout => SinkFlushError::Timeout,
        })
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        // The CLI's live setting (a chunk at least every 200 ms or 4096 rows).
        endoplan::output::sinks::batcher_config(true)
    }
}
