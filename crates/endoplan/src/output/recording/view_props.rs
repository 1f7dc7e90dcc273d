//! Blueprint view properties the Rust SDK 0.36 has no builder for (`Spatial3DView` has no
//! `with_eye_controls`, `Spatial2DView` no `with_visual_bounds`, `TimeSeriesView` no axis
//! ranges): the blueprint is rendered into memory, each view is found by its display name, and
//! the property archetype is logged at `view/<id>/<Property>` in the same blueprint store — the
//! path the Python SDK uses for `eye_controls=`, `visual_bounds=`, `axis_y=`. Then the whole
//! blueprint is sent with its activation, as `RecordingStreamBuilder::with_blueprint` would.

use rerun::blueprint::{Blueprint, BlueprintActivation};
use rerun::log::{Chunk, LogMsg};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch};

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

/// Sends `bp` (made active and default) through `stream`, with its extra view properties.
pub fn send(
    stream: &RecordingStream,
    app_id: impl Into<rerun::external::re_log_types::ApplicationId>,
    bp: &BlueprintWithProperties,
) -> Result<(), String> {
    let err = |e: rerun::RecordingStreamError| e.to_string();
    let (mem, storage) = RecordingStreamBuilder::new(app_id).memory().map_err(err)?;
    bp.blueprint.send(&mem, BlueprintActivation { make_active: true, make_default: true }).map_err(err)?;
    mem.flush_blocking().map_err(|e| e.to_string())?;
    let all = storage.take();
    drop(mem);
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
    let (extra, extra_storage) = RecordingStreamBuilder::new(store.application_id().clone())
        .recording_id(store.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(err)?;
    extra.set_time_sequence("blueprint", 0);
    for p in &bp.properties {
        let Some((id, _)) = ids.iter().find(|(_, n)| *n == p.view) else {
            return Err(format!("no view named {:?} in the blueprint", p.view));
        };
        extra.log_serialized_batches(format!("view/{id}/{}", p.name), false, p.batches.iter().cloned()).map_err(err)?;
    }
    extra.flush_blocking().map_err(|e| e.to_string())?;
    msgs.extend(extra_storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
    drop(extra);
    stream.send_blueprint(msgs, activation);
    Ok(())
}
