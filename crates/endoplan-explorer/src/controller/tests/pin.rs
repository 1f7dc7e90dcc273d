//! "Pin as reference" without a GPU: the plans stream into a channel read as the viewer would,
//! keeping every chunk by recording, so the tests see what each recording holds.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::parking_lot::Mutex;
use rerun::external::re_viewer::external::re_log_channel::{DataSourceMessage, LogReceiver, SmartMessagePayload};
use rerun::log::{Chunk, LogMsg};

use super::Controller;
use crate::fields::Fields;

/// Every chunk received, by recording (blueprints are stores of their own).
type Chunks = Arc<Mutex<BTreeMap<String, Vec<Chunk>>>>;

/// Reads the channel as the viewer would (answering flushes), keeping the chunks.
fn keep(rx: LogReceiver) -> Chunks {
    let chunks: Chunks = Arc::default();
    let c = chunks.clone();
    std::thread::spawn(move || {
        while let Ok(msg) = rx.recv() {
            match msg.payload {
                SmartMessagePayload::Flush { on_flush_done } => on_flush_done(),
                SmartMessagePayload::Msg(DataSourceMessage::LogMsg(LogMsg::ArrowMsg(store, arrow))) => {
                    if let Ok(chunk) = Chunk::from_arrow_msg(&arrow) {
                        c.lock().entry(store_key(&store)).or_default().push(chunk);
                    }
                }
                _ => {}
            }
        }
    });
    chunks
}

/// A recording's or blueprint's key in [`Chunks`].
fn store_key(id: &StoreId) -> String {
    format!("{:?}/{}", id.kind(), id.recording_id())
}

fn controller() -> (Controller, Chunks) {
    let (tx, rx) = crate::sink::channel();
    let chunks = keep(rx);
    let mut c = Controller::new(tx, egui::Context::default(), Fields::default(), false, false, 10);
    c.fields.max_iter = "30".into();
    (c, chunks)
}

/// Plans the fields and waits until the plan has ended (its recording flushed to the channel).
fn plan(c: &mut Controller) -> StoreId {
    c.start_plan().expect("valid fields");
    let start = Instant::now();
    while !c.is_idle() {
        c.poll(Instant::now());
        assert!(start.elapsed() < Duration::from_secs(300), "the plan did not end");
        std::thread::sleep(Duration::from_millis(5));
    }
    c.poll(Instant::now());
    c.store_id().expect("the plan's recording")
}

/// The entity paths of recording `id`.
fn paths(chunks: &Chunks, id: &StoreId) -> Vec<String> {
    let all = chunks.lock();
    let mut out: Vec<String> =
        all.get(&store_key(id)).into_iter().flatten().map(|c| c.entity_path().to_string()).collect();
    out.sort();
    out.dedup();
    out
}

/// The (iteration, value) pairs of the scalar series at `path` in recording `id`.
fn series(chunks: &Chunks, id: &StoreId, path: &str) -> Vec<(i64, f64)> {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let all = chunks.lock();
    let mut out: Vec<(i64, f64)> = Vec::new();
    for chunk in all.get(&store_key(id)).into_iter().flatten().filter(|c| c.entity_path().to_string() == path) {
        let times = chunk.iter_component_indices("iteration".into(), scalars).map(|(t, _)| t.as_i64());
        let values = chunk.iter_slices::<f64>(scalars).map(|s| s.first().copied().unwrap_or(f64::NAN));
        out.extend(times.zip(values));
    }
    out.sort_by_key(|p| p.0);
    out
}

/// How many blueprints hold `needle` among their views' queries and names.
fn blueprints_with(chunks: &Chunks, needle: &str) -> usize {
    use rerun::external::re_sdk_types::blueprint::archetypes::{ViewBlueprint, ViewContents};
    use rerun::external::re_sdk_types::blueprint::components::QueryExpression;
    let query = ViewContents::descriptor_query().component;
    let name = ViewBlueprint::descriptor_display_name().component;
    let all = chunks.lock();
    let holds = |chunk: &Chunk| {
        let queries =
            chunk.iter_component::<QueryExpression>(query).flat_map(|q| q.to_vec()).map(|q| q.as_str().to_string());
        let names = chunk
            .iter_component::<rerun::components::Name>(name)
            .flat_map(|n| n.to_vec())
            .map(|n| n.as_str().to_string());
        queries.chain(names).any(|text| text.contains(needle))
    };
    all.iter().filter(|(k, _)| k.starts_with("Blueprint")).filter(|(_, v)| v.iter().any(holds)).count()
}

#[test]
fn a_pinned_plan_is_logged_into_every_later_plan_until_unpinned() {
    let (mut c, chunks) = controller();
    assert_eq!(c.pin().unwrap_err(), "no plan to pin yet");
    let first = plan(&mut c);
    assert!(paths(&chunks, &first).iter().all(|p| !p.starts_with("/reference")), "nothing pinned yet");
    c.pin().unwrap();
    let pinned = c.pinned().cloned().expect("pinned");
    assert_eq!(pinned.keys(), ["pinv", "dc"]);
    c.fields.target[0] = "1.4".into();
    let second = plan(&mut c);
    let logged = paths(&chunks, &second);
    for p in pinned.entity_paths() {
        assert!(logged.contains(&p), "{p} is not in the second plan's recording: {logged:?}");
    }
    assert!(logged.contains(&"/pinv/path".to_string()), "the new plan's own paths are there too");
    // The pinned series are the first plan's own, on the same iterations (the recorder logged
    // those from the iterates; the reference from the export).
    for m in ["log10_error", "error_norm", "log10_min_margin"] {
        let own = series(&chunks, &first, &format!("/dc/metrics/{m}"));
        let ghost = series(&chunks, &second, &format!("/reference/dc/metrics/{m}"));
        assert!(own.len() > 10, "{m}: {} iterations", own.len());
        assert_eq!(ghost, own, "{m}: the pinned series against the first recording's");
    }
    // Its views show them: the second plan's blueprint is the one that names them.
    for query in ["+ /reference/pinv/path", "+ /reference/dc/metrics/log10_error", "+ /reference/target"] {
        assert_eq!(blueprints_with(&chunks, query), 1, "{query}");
    }
    c.unpin();
    assert!(c.pinned().is_none());
    let third = plan(&mut c);
    assert!(paths(&chunks, &third).iter().all(|p| !p.starts_with("/reference")), "unpinned");
    assert_eq!(blueprints_with(&chunks, "/reference/"), 1, "the third plan's views name no reference");
}

#[test]
fn a_pinned_plan_of_another_system_is_not_shown_and_says_so() {
    let (mut c, chunks) = controller();
    plan(&mut c);
    c.pin().unwrap();
    c.fields = Fields::default().with_system(endoplan_core::systems::SystemKey::Unicycle);
    c.fields.max_iter = "20".into();
    let other = plan(&mut c);
    assert!(paths(&chunks, &other).iter().all(|p| !p.starts_with("/reference")));
    assert!(c.notes.iter().any(|n| n.starts_with("the pinned plan is of the ball system")), "{:?}", c.notes);
}

/// The colours of the points at `path` in recording `id` (a map's targets: their outcomes).
fn colours(chunks: &Chunks, id: &StoreId, path: &str) -> Vec<rerun::components::Color> {
    let component = rerun::Points3D::descriptor_colors().component;
    let all = chunks.lock();
    let of_path = all.get(&store_key(id)).into_iter().flatten().filter(|c| c.entity_path().to_string() == path);
    of_path.flat_map(|c| c.iter_component::<rerun::components::Color>(component).flat_map(|v| v.to_vec())).collect()
}

/// Runs the sweep tab's sweep and waits for its recording.
fn sweep(c: &mut Controller) -> StoreId {
    c.start_sweep().expect("a valid sweep");
    let start = Instant::now();
    while c.is_sweeping() {
        assert!(start.elapsed() < Duration::from_secs(300), "the sweep did not end");
        std::thread::sleep(Duration::from_millis(5));
    }
    let error = c.sweep.as_ref().and_then(|s| s.shared.lock().error.clone());
    assert_eq!(error, None);
    c.sweep_store_id().expect("the sweep's recording")
}

#[test]
fn a_pinned_sweeps_maps_are_logged_beside_the_next_sweeps() {
    let (mut c, chunks) = controller();
    c.sweep_fields.grid = "0.5:1.5:2,0.5:1.5:2".into();
    assert_eq!(c.pin_sweep().unwrap_err(), "no sweep to pin yet");
    let first = sweep(&mut c);
    c.pin_sweep().unwrap();
    c.fields.pole_guard = true;
    let second = sweep(&mut c);
    let logged = paths(&chunks, &second);
    for p in ["/pinned/pinv/targets", "/pinned/dc/targets", "/pinv-guard/targets", "/dc-guard/targets"] {
        assert!(logged.contains(&p.to_string()), "{p}: {logged:?}");
    }
    // The pinned maps are the first sweep's: the same targets in the same outcome colours.
    for k in ["pinv", "dc"] {
        let own = colours(&chunks, &first, &format!("/{k}/targets"));
        assert_eq!(own.len(), 4, "{k}");
        assert_eq!(colours(&chunks, &second, &format!("/pinned/{k}/targets")), own, "{k}");
    }
    assert_eq!(blueprints_with(&chunks, "pinned · pinv ("), 1, "the pinned map's view");
    c.unpin_sweep();
    let third = sweep(&mut c);
    assert!(paths(&chunks, &third).iter().all(|p| !p.starts_with("/pinned")), "unpinned");
}
