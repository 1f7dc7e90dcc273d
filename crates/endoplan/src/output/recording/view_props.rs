//! Blueprint view properties the Rust SDK 0.36 has no builder for (`Spatial3DView` has no
//! `with_eye_controls`, `Spatial2DView` no `with_visual_bounds`, `TimeSeriesView` no axis
//! ranges): the blueprint is rendered into memory, each view is found by its display name, and
//! the property archetype is logged at `view/<id>/<Property>` in the same blueprint store — the
//! path the Python SDK uses for `eye_controls=`, `visual_bounds=`, `axis_y=`. Then the whole
//! blueprint is sent with its activation, as `RecordingStreamBuilder::with_blueprint` would.
//!
//! The two in-memory streams are [`collect`]'s, not `RecordingStreamBuilder::memory`'s: in rerun
//! 0.36 a memory stream's sink keeps a strong handle to its own stream (`MemorySinkStorage::rec`),
//! so the stream is never dropped and its two threads (and their channels) outlive it — two
//! streams a blueprint, per plan in the explorer (docs/explorer.md, "A long session"). The SDK's
//! own `Blueprint::send` still leaves one such stream behind (`Blueprint::to_log_msgs`).

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use rerun::blueprint::{Blueprint, BlueprintActivation};
use rerun::log::{Chunk, LogMsg};
use rerun::sink::{LogSink, SinkFlushError};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, RecordingStreamError, SerializedComponentBatch};

/// One property of one view: the view's display name, the property archetype's name
/// (`EyeControls3D`, `VisualBounds2D`, `ScalarAxis`, …) and its components.
pub struct ViewProperty {
    /// Display name of the view (as given to `Spatial3DView::new`); it must be unique.
    pub view: String,
    /// The archetype's short name, the last segment of its blueprint path.
    pub name: &'static str,
    /// The archetype's serialized components.
    pub batches: Vec<SerializedComponentBatch>,
}

impl ViewProperty {
    /// Property `name` of the view titled `view`.
    pub fn new(view: impl Into<String>, name: &'static str, archetype: &dyn AsComponents) -> Self {
        Self { view: view.into(), name, batches: archetype.as_serialized_batches() }
    }
}

/// A blueprint with extra view properties.
pub struct BlueprintWithProperties {
    /// The containers and views.
    pub blueprint: Blueprint,
    /// Properties to add to its views.
    pub properties: Vec<ViewProperty>,
}

/// (view id, display name) of every view of the blueprint messages.
fn view_ids(msgs: &[LogMsg]) -> Vec<(String, String)> {
    let name = rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint::descriptor_display_name().component;
    let mut out = Vec::new();
    for msg in msgs {
        let LogMsg::ArrowMsg(_, arrow) = msg else { continue };
        let Ok(chunk) = Chunk::from_arrow_msg(arrow) else { continue };
        let path = chunk.entity_path().to_string();
        let parts: Vec<&str> = path.trim_start_matches('/').split('/').collect();
        if parts.len() != 2 || parts[0] != "view" {
            continue;
        }
        for names in chunk.iter_component::<rerun::components::Name>(name) {
            if let Some(n) = names.first() {
                out.push((parts[1].to_string(), n.as_str().to_string()));
            }
        }
    }
    out
}

/// A sink that keeps what it is sent, for [`collect`].
#[derive(Clone, Default)]
struct Collector(Arc<Mutex<Vec<LogMsg>>>);

impl LogSink for Collector {
    fn send(&self, msg: LogMsg) {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).push(msg);
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        Ok(())
    }
}

/// Opens a stream of `builder` into memory, lets `log` write to it, closes it (its threads end)
/// and returns every message it sent.
fn collect(
    builder: RecordingStreamBuilder,
    log: impl FnOnce(&RecordingStream) -> Result<(), String>,
) -> Result<Vec<LogMsg>, String> {
    collect_into(Collector::default(), builder, log)
}

/// [`collect`] into `sink`.
fn collect_into(
    sink: Collector,
    builder: RecordingStreamBuilder,
    log: impl FnOnce(&RecordingStream) -> Result<(), String>,
) -> Result<Vec<LogMsg>, String> {
    let rec = builder
        .set_sinks(vec![Box::new(sink.clone()) as Box<dyn LogSink>])
        .map_err(|e: RecordingStreamError| e.to_string())?;
    let logged = log(&rec);
    // The last handle: dropping it flushes the batcher into the sink and joins the threads.
    drop(rec);
    logged?;
    let msgs = std::mem::take(&mut *sink.0.lock().unwrap_or_else(PoisonError::into_inner));
    Ok(msgs)
}

/// Sends `bp` (made active and default) through `stream`, with its extra view properties.
pub fn send(
    stream: &RecordingStream,
    app_id: impl Into<rerun::external::re_log_types::ApplicationId>,
    bp: &BlueprintWithProperties,
) -> Result<(), String> {
    let err = |e: rerun::RecordingStreamError| e.to_string();
    let activation = BlueprintActivation { make_active: true, make_default: true };
    let all = collect(RecordingStreamBuilder::new(app_id), |mem| bp.blueprint.send(mem, activation).map_err(err))?;
    let activation = all.iter().find_map(|m| match m {
        LogMsg::BlueprintActivationCommand(cmd) => Some(cmd.clone()),
        _ => None,
    });
    let Some(activation) = activation else { return Err("the blueprint has no activation".into()) };
    let store = activation.blueprint_id.clone();
    let mut msgs: Vec<LogMsg> = all
        .into_iter()
        .filter(|m| !matches!(m, LogMsg::BlueprintActivationCommand(_)) && *m.store_id() == store)
        .collect();
    let ids = view_ids(&msgs);
    let builder = RecordingStreamBuilder::new(store.application_id().clone())
        .recording_id(store.recording_id().clone())
        .blueprint();
    let extra = collect(builder, |extra| {
        extra.set_time_sequence("blueprint", 0);
        for p in &bp.properties {
            let Some((id, _)) = ids.iter().find(|(_, n)| *n == p.view) else {
                return Err(format!("no view named {:?} in the blueprint", p.view));
            };
            extra
                .log_serialized_batches(format!("view/{id}/{}", p.name), false, p.batches.iter().cloned())
                .map_err(err)?;
        }
        Ok(())
    })?;
    msgs.extend(extra.into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
    stream.send_blueprint(msgs, activation);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stream [`collect`] opens is closed when it returns: nothing holds its sink any more
    /// (a `RecordingStreamBuilder::memory` stream's sink holds its stream, which never closes),
    /// and what was logged is in the messages.
    #[test]
    fn collect_closes_its_stream() {
        let sink = Collector::default();
        let log = |rec: &RecordingStream| {
            assert!(Arc::strong_count(&sink.0) > 1, "the open stream holds its sink");
            rec.log_static("a", &rerun::TextDocument::new("x")).map_err(|e| e.to_string())
        };
        let msgs = collect_into(sink.clone(), RecordingStreamBuilder::new("endoplan-test"), log);
        let msgs = msgs.expect("the messages");
        assert_eq!(Arc::strong_count(&sink.0), 1, "the stream is closed: its sink dropped");
        let chunks: Vec<Chunk> = msgs
            .iter()
            .filter_map(|m| match m {
                LogMsg::ArrowMsg(_, a) => Chunk::from_arrow_msg(a).ok(),
                _ => None,
            })
            .collect();
        assert!(chunks.iter().any(|c| c.entity_path().to_string() == "/a"), "the logged entity is collected");
    }
}
