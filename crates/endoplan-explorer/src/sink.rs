//! The in-process bridge from a `RecordingStream` to the embedded viewer: a [`LogSink`] that
//! puts every message on a `re_log_channel` whose receiver the viewer's `App` reads
//! (`App::add_log_receiver`), like the SDK's own `GrpcServerSink` does for its server.
//!
//! Every plan sends its blueprint as its application's default; the viewer keeps each one it
//! was sent while any recording of that application is open (`StoreHub::set_default_blueprint_for_app`
//! replaces the default without closing the old one), so a long session of one run set would
//! pile up one blueprint per plan. [`Sender`] notes the blueprints sent, and
//! [`Sender::take_superseded`] hands the window those a newer one has replaced, to close.

use std::sync::Arc;
use std::time::Duration;

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::parking_lot::Mutex;
use rerun::external::re_viewer::external::re_log_channel::{self, FlushError, LogReceiver, LogSender, LogSource};
use rerun::log::{ChunkBatcherConfig, LogMsg};
use rerun::sink::{LogSink, SinkFlushError};
use rerun::RecordingStream;

/// The explorer's end of the channel into the viewer (one channel carries every plan's
/// recording), with the default blueprints sent on it, oldest first.
#[derive(Clone)]
pub struct Sender {
    tx: LogSender,
    blueprints: Arc<Mutex<Vec<StoreId>>>,
}

impl Sender {
    /// The default blueprints that a newer one of the same application has replaced, in the
    /// order sent, forgotten here; the newest of each application is kept. Close them only once
    /// the viewer has taken every message sent so far (the replacing blueprint included).
    pub fn take_superseded(&self) -> Vec<StoreId> {
        let mut sent = self.blueprints.lock();
        // Newest first: the first of each application seen is kept.
        let (mut kept, mut superseded) = (Vec::new(), Vec::new());
        for id in sent.drain(..).rev() {
            if kept.iter().any(|k: &StoreId| k.application_id() == id.application_id()) {
                superseded.push(id);
            } else {
                kept.push(id);
            }
        }
        kept.reverse();
        superseded.reverse();
        *sent = kept;
        superseded
    }

    /// How many default blueprints it knows of (at most one per application after
    /// [`Self::take_superseded`]).
    pub fn blueprints(&self) -> usize {
        self.blueprints.lock().len()
    }
}

/// Closes `rec` on a thread of its own, for the UI thread: dropping a stream's last handle joins
/// its forwarding thread, which may be waiting (without a time limit: the SDK flushes with
/// `Duration::MAX`) for the viewer to answer a flush marker on this channel — and the viewer
/// answers only on the UI thread, so closing it there can deadlock the window. If no thread can
/// be started, the stream is leaked rather than closed here.
pub fn close_off_ui_thread(rec: RecordingStream) {
    let slot = Arc::new(Mutex::new(Some(rec)));
    let theirs = slot.clone();
    let spawned = std::thread::Builder::new().name("endoplan-close".into()).spawn(move || drop(theirs.lock().take()));
    if spawned.is_err() {
        std::mem::forget(slot.lock().take());
    }
}

/// Sends a recording's messages to the viewer that holds the channel's receiver.
pub struct ViewerSink {
    tx: Sender,
}

impl ViewerSink {
    /// A sink on the channel of `tx`.
    pub fn new(tx: Sender) -> Self {
        Self { tx }
    }
}

/// A new channel: the sender for the plans' sinks, the receiver for `App::add_log_receiver`.
pub fn channel() -> (Sender, LogReceiver) {
    let (tx, rx) = re_log_channel::log_channel(LogSource::Sdk);
    (Sender { tx, blueprints: Arc::default() }, rx)
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        // Noted after it is on the channel: a blueprint is only closed once the viewer has
        // taken the one that replaced it.
        let default = match &msg {
            LogMsg::BlueprintActivationCommand(cmd) if cmd.make_default => Some(cmd.blueprint_id.clone()),
            _ => None,
        };
        if self.tx.tx.send(msg.into()).is_err() {
            rerun::external::re_log::warn_once!("the explorer's viewer is gone; dropping log messages");
        } else if let Some(id) = default {
            self.tx.blueprints.lock().push(id);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.tx.tx.flush_blocking(timeout).map_err(|e| match e {
            FlushError::Closed => SinkFlushError::failed("the viewer closed the channel"),
            FlushError::Timeout => SinkFlushError::Timeout,
        })
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        // The CLI's live setting (a chunk at least every 200 ms or 4096 rows).
        endoplan::output::sinks::batcher_config(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::re_log_types::{ApplicationId, StoreKind};

    #[test]
    fn only_the_newest_blueprint_of_each_application_is_kept() {
        let (tx, _rx) = channel();
        let app = |name: &str| ApplicationId::try_new(name.to_string()).expect("an application id");
        let sent: Vec<StoreId> =
            ["a", "b", "a", "a", "b", "c"].iter().map(|n| StoreId::random(StoreKind::Blueprint, app(n))).collect();
        tx.blueprints.lock().extend(sent.iter().cloned());
        assert_eq!(tx.take_superseded(), vec![sent[0].clone(), sent[1].clone(), sent[2].clone()]);
        assert_eq!(*tx.blueprints.lock(), vec![sent[3].clone(), sent[4].clone(), sent[5].clone()]);
        assert!(tx.take_superseded().is_empty(), "nothing newer since");
        assert_eq!(tx.blueprints(), 3);
    }
}
