//! What the UI test files share: the harness of the explorer's window at the default size, and
//! the steps they drive it with. Each test file is its own crate and uses only part of it.
#![allow(dead_code)]

use std::time::Duration;

use egui_kittest::kittest::Queryable as _;
use egui_kittest::Harness;
use endoplan_core::config::Request;
use endoplan_core::model::SpeedHooks;
use endoplan_core::session::{self, NoRecording};
use endoplan_core::systems::Visit;
use endoplan_explorer::headless::{harness, step_until};
use endoplan_explorer::{ExplorerApp, ExplorerOptions};
use rerun::external::re_viewer::external::egui::{self, Key, Modifiers};
use rerun::external::re_viewer::MainThreadToken;

/// The window's size in points (the binary's default).
pub const SIZE: egui::Vec2 = egui::vec2(1600.0, 1000.0);
/// How long a step of a test may wait (a bound against hanging, not a measurement).
pub const TIMEOUT: Duration = Duration::from_secs(600);

/// The explorer of `options` in a harness, after its first frame.
pub fn new_harness(options: ExplorerOptions) -> Harness<'static, ExplorerApp> {
    let mut h = harness(SIZE, MainThreadToken::i_promise_i_am_only_using_this_for_a_test(), options)
        .expect("a wgpu adapter (install mesa-vulkan-drivers for software Vulkan)");
    h.step();
    h
}

/// Renders a few frames (the viewer settles) and saves the last to `$var`, if set.
pub fn maybe_shot(h: &mut Harness<'static, ExplorerApp>, var: &str) {
    let Ok(path) = std::env::var(var) else { return };
    for _ in 0..6 {
        h.step();
        h.render().expect("render");
    }
    h.render().expect("render").save(&path).expect("save the picture");
    eprintln!("saved {path}");
}

/// Steps until every plan has ended and the viewer has taken its messages.
pub fn settle(h: &mut Harness<'static, ExplorerApp>, what: &str) {
    assert!(step_until(h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "{what} did not finish");
    h.step();
}

/// The centre of the widget labelled `label` (a pad handle).
pub fn handle_at(h: &Harness<'static, ExplorerApp>, label: &str) -> egui::Pos2 {
    h.get_by_label(label).rect().center()
}

/// The drag's preview counts: (started, shown, cancelled).
pub fn preview_counts(h: &Harness<'_, ExplorerApp>) -> (usize, usize, usize) {
    h.state().controller.preview_shared().map_or((0, 0, 0), |s| {
        let s = s.lock();
        (s.started, s.finished, s.cancelled)
    })
}

/// Replaces the text of the field labelled `label` by typing.
pub fn type_into(h: &mut Harness<'static, ExplorerApp>, label: &str, text: &str) {
    h.get_by_label(label).click();
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
    h.step();
}

/// The entity paths of the recording the viewer shows.
pub fn shown_paths(h: &Harness<'_, ExplorerApp>) -> Vec<String> {
    let db = h.state().viewer().recording_db().expect("a shown recording");
    db.sorted_entity_paths().map(ToString::to_string).collect()
}

/// The CLI's JSON document of `request` (the `--json` path: the session without recording,
/// `Outcome::document`, serialized), as the table's six columns.
pub struct CliJson(pub Request);

impl Visit for CliJson {
    type Output = Vec<Vec<String>>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        let config = self.0.validate_for(sys).expect("valid");
        let doc = serde_json::to_value(session::run(&config, &mut NoRecording).document(&config)).expect("JSON");
        let runs = doc["runs"].as_array().expect("runs").clone();
        let text = |v: &serde_json::Value| v.as_str().unwrap_or_default().replace('_', " ");
        // `--check-resolution`: the verdict as the table's badge after the status.
        let badge = |v: &serde_json::Value| match v.as_bool() {
            Some(true) => " · resolved",
            Some(false) => " · UNRESOLVED",
            None => "",
        };
        let float =
            |v: &serde_json::Value, f: &dyn Fn(f64) -> String, none: &str| v.as_f64().map_or(none.to_string(), f);
        runs.iter()
            .map(|r| {
                vec![
                    text(&r["name"]),
                    format!("{}{}", text(&r["status"]), badge(&r["resolved"])),
                    r["iterations"].to_string(),
                    float(&r["final_error"], &|e| format!("{e:.3e}"), "NaN"),
                    r["crossings"].as_array().map_or(0, Vec::len).to_string(),
                    float(&r["min_margin"], &|m| format!("{m:.1e}"), "–"),
                ]
            })
            .collect()
    }
}
