//! UI tests of the explorer's lab bench (issue 25.4–6) in an `egui_kittest` harness on wgpu:
//! pin as reference, the sweep's pin, the target pad and its preview, and the preview's rate.
//! Run them one at a time: `cargo test -p endoplan-explorer --profile explorer --test lab --
//! --test-threads=1`. A test saves its picture to `$EXPLORER_<NAME>_SHOT` when that is set.

use std::time::Duration;

use egui_kittest::kittest::{NodeT as _, Queryable as _};
use egui_kittest::Harness;
use endoplan_core::config::Request;
use endoplan_explorer::headless::step_until;
use endoplan_explorer::{ExplorerApp, ExplorerOptions, Fields};
use rerun::external::re_viewer::external::egui;

mod common;
use common::{handle_at, maybe_shot, new_harness, preview_counts, settle, shown_paths, TIMEOUT};

/// Pin, then plan: the new recording holds the pinned plan's paths and series beside its own;
/// Unpin clears it.
#[test]
fn pin_then_plan_shows_both_plans_paths_and_unpin_clears_it() {
    let theta_step = "adaptive".parse().expect("a θ-step");
    let request = Request { theta_step, ..Request::default() };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    assert!(h.get_by_label("Pin as reference").accesskit_node().is_disabled(), "nothing to pin before a plan");
    h.get_by_label("Plan").click();
    h.step();
    settle(&mut h, "the first plan");
    h.get_by_label("Pin as reference").click();
    h.step();
    h.step();
    let pinned = h.state().controller.pinned().cloned().expect("the Pin button pinned the plan");
    h.get_by_label(&format!("pinned: {}", pinned.name));
    h.state_mut().controller.fields.target[0] = "1.4".into();
    h.state_mut().controller.fields.target[1] = "0.6".into();
    h.get_by_label("Plan").click();
    h.step();
    settle(&mut h, "the second plan");
    let shown = h.state().controller.store_id();
    assert_eq!(h.state().viewer().active_recording_id(), shown.as_ref(), "the viewer shows the new plan");
    let paths = shown_paths(&h);
    for p in pinned.entity_paths().into_iter().chain(["/pinv/path".into(), "/dc/path".into()]) {
        assert!(paths.contains(&p), "{p} is not in the shown recording: {paths:?}");
    }
    maybe_shot(&mut h, "EXPLORER_PIN_SHOT");
    h.get_by_label("Unpin").click();
    h.step();
    assert!(h.state().controller.pinned().is_none(), "Unpin cleared the pin");
    h.state_mut().controller.fields.target[0] = "1.2".into();
    h.get_by_label("Plan").click();
    h.step();
    settle(&mut h, "the third plan");
    assert!(shown_paths(&h).iter().all(|p| !p.starts_with("/reference")), "unpinned: no reference");
}

/// The CLI's table of `request` (its JSON document's runs: name, status, K, ‖e‖), the session
/// without recording, as `endoplan --json --no-record` computes it.
fn cli_rows(request: &Request) -> Vec<(String, String, usize, f64)> {
    struct Rows(Request);
    impl endoplan_core::systems::Visit for Rows {
        type Output = Vec<(String, String, usize, f64)>;
        fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
        where
            S: endoplan_core::model::SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
        {
            let config = self.0.validate_for(sys).expect("valid");
            let outcome = endoplan_core::session::run(&config, &mut endoplan_core::session::NoRecording);
            let doc = serde_json::to_value(outcome.document(&config)).expect("JSON");
            let runs = doc["runs"].as_array().cloned().unwrap_or_default();
            runs.iter()
                .map(|r| {
                    let text = |k: &str| r[k].as_str().unwrap_or_default().replace('_', " ");
                    let k = r["iterations"].as_u64().unwrap_or_default() as usize;
                    (text("name"), text("status"), k, r["final_error"].as_f64().unwrap_or(f64::NAN))
                })
                .collect()
        }
    }
    endoplan_core::systems::with_system(request.system, Rows(request.clone()))
}

/// A drag of the pad's point moves the target and previews it (the table is the CLI's at the
/// adaptive step; the preview recording holds the final paths and the table, no iterations);
/// the release makes the full recording; the heading handle turns the heading.
#[test]
fn a_drag_on_the_pad_moves_the_target_previews_and_plans_on_release() {
    let mut h = new_harness(ExplorerOptions::default());
    let from = handle_at(&h, endoplan_explorer::panels::pad::POINT_LABEL);
    let to = from + egui::vec2(24.0, -16.0);
    h.drag_at(from);
    h.step();
    h.hover_at(to);
    h.step();
    let target = h.state().controller.fields.target.clone();
    assert_ne!(target[..2], Fields::default().target[..2], "the drag moved the target");
    let done = |h: &Harness<'_, ExplorerApp>| preview_counts(h).1 >= 1 && h.state().controller.is_idle();
    assert!(step_until(&mut h, TIMEOUT, done), "no preview: {:?}", preview_counts(&h));
    h.step();
    let checked = h.state().controller.fields.check().expect("valid fields");
    let preview = endoplan_explorer::preview::preview_request(&checked.request, h.state().controller.preview_rtol);
    let shown: Vec<(String, String, usize, f64)> =
        h.state().rows().iter().map(|r| (r.run.clone(), r.status.clone(), r.iteration, r.error_norm)).collect();
    assert_eq!(shown, cli_rows(&preview), "the preview's table against the CLI's at the adaptive step");
    let preview_store = h.state().controller.preview_store_id().expect("the preview recording");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().viewer().active_recording_id() == Some(&preview_store)));
    // The preview's rows reach the viewer through its channel after the switch: wait for them.
    let logged = |h: &Harness<'_, ExplorerApp>| {
        let paths = shown_paths(h);
        paths.contains(&"/pinv/path".to_string()) && paths.contains(&"/summary".to_string())
    };
    step_until(&mut h, TIMEOUT, logged);
    let paths = shown_paths(&h);
    assert!(paths.contains(&"/pinv/path".to_string()) && paths.contains(&"/summary".to_string()), "{paths:?}");
    assert!(paths.iter().all(|p| !p.contains("/metrics/")), "a preview logs no iterations: {paths:?}");
    maybe_shot(&mut h, "EXPLORER_PAD_SHOT");
    h.drop_at(to);
    h.step();
    assert!(h.state().controller.plan.is_some(), "the release starts the full plan");
    settle(&mut h, "the full plan");
    let paths = shown_paths(&h);
    assert!(paths.contains(&"/pinv/metrics/log10_error".to_string()), "the full recording: {paths:?}");
    assert_eq!(h.state().controller.fields.target, target, "the plan is of the dragged target");
    // The heading handle: dragged straight up the screen from the point, ψ = π/2.
    let point = handle_at(&h, endoplan_explorer::panels::pad::POINT_LABEL);
    let grip = handle_at(&h, endoplan_explorer::panels::pad::HEADING_LABEL);
    h.drag_at(grip);
    h.step();
    h.hover_at(point + egui::vec2(0.0, -40.0));
    h.step();
    let psi: f64 = h.state().controller.fields.target[2].parse().expect("a number");
    assert!((psi - std::f64::consts::FRAC_PI_2).abs() < 1e-3, "ψ = {psi}");
    h.drop_at(point + egui::vec2(0.0, -40.0));
    h.step();
    settle(&mut h, "the heading's plan");
}

/// The arm's output has no heading: its pad has the point only.
#[test]
fn the_arms_pad_has_no_heading_handle() {
    let fields = Fields::default().with_system(endoplan_core::systems::SystemKey::Arm3);
    let h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.get_by_label(endoplan_explorer::panels::pad::POINT_LABEL);
    assert!(h.query_by_label(endoplan_explorer::panels::pad::HEADING_LABEL).is_none());
}

/// The median of `v` (0 for none).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The session alone on `request` (no recorder, no viewer): the median of 5 wall times, ms.
fn planning_alone_ms(request: &Request) -> f64 {
    struct Plan(Request);
    impl endoplan_core::systems::Visit for Plan {
        type Output = f64;
        fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> f64
        where
            S: endoplan_core::model::SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
        {
            let config = self.0.validate_for(sys).expect("valid");
            let t0 = std::time::Instant::now();
            let _ = endoplan_core::session::run(&config, &mut endoplan_core::session::NoRecording);
            t0.elapsed().as_secs_f64() * 1e3
        }
    }
    median((0..5).map(|_| endoplan_core::systems::with_system(request.system, Plan(request.clone()))).collect())
}

/// Steps (1 ms apart) until the drag has shown `n` previews.
fn poll_shown(h: &mut Harness<'static, ExplorerApp>, n: usize) {
    let start = std::time::Instant::now();
    while preview_counts(h).1 < n {
        assert!(start.elapsed() < TIMEOUT, "no preview {n}: {:?}", preview_counts(h));
        h.step();
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Drives `n` previews through the pad (press on the point, then a new position as soon as the
/// last preview is shown, as a drag that waits for each) and prints the rate: previews shown per
/// second of wall time, the medians of each preview's planning and start-to-shown times, and the
/// session alone on the same request beside them. Then a drag that moves every frame for 2 s
/// (each new position cancels the stale preview): previews shown and cancelled. A benchmark
/// figure, not an assertion on time.
fn preview_rate(runs: &str, rtol: f64, n: usize) {
    let request = Request { algorithm: runs.parse().expect("runs"), ..Request::default() };
    let alone = planning_alone_ms(&endoplan_explorer::preview::preview_request(&request, rtol));
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.state_mut().controller.preview_rtol = rtol;
    let from = handle_at(&h, endoplan_explorer::panels::pad::POINT_LABEL);
    h.drag_at(from);
    h.step();
    let first = preview_counts(&h).1;
    let start = std::time::Instant::now();
    for i in 0..n {
        // Small moves around the paper's target (1, 1): ±3 and ±2 points.
        let d = if i % 2 == 0 { egui::vec2(3.0, -2.0) } else { egui::vec2(-3.0, 2.0) };
        h.hover_at(from + d * (1.0 + (i % 3) as f32));
        h.step();
        poll_shown(&mut h, first + i + 1);
    }
    let wall = start.elapsed().as_secs_f64();
    let shared = h.state().controller.preview_shared().expect("the drag's previews");
    let (plan_ms, total_ms) = {
        let s = shared.lock();
        let ms = |v: &[Duration]| v.iter().map(|d| d.as_secs_f64() * 1e3).collect::<Vec<f64>>();
        (median(ms(&s.plan_times)), median(ms(&s.total_times)))
    };
    let (_, shown0, cancelled0) = preview_counts(&h);
    let moving = std::time::Instant::now();
    let mut frames = 0;
    while moving.elapsed() < Duration::from_secs(2) {
        h.hover_at(from + egui::vec2((frames % 7) as f32, 0.0));
        h.step();
        frames += 1;
    }
    let (_, shown1, cancelled1) = preview_counts(&h);
    eprintln!(
        "preview rate: {runs} adaptive:{rtol:e}: {n} previews in {wall:.2} s = {:.1} plans/s; median planning \
         {plan_ms:.1} ms, start-to-shown {total_ms:.1} ms; the session alone {alone:.1} ms; moving every frame \
         for 2 s ({frames} frames): {} shown, {} cancelled",
        n as f64 / wall,
        shown1 - shown0,
        cancelled1 - cancelled0
    );
    h.drop_at(from);
    h.step();
    settle(&mut h, "the release's plan");
}

/// Issue 25.6: the preview's rate on the paper's problem, pinv and pinv+guard. By default (CI) 5
/// previews each at the preview's RTOL; with `EXPLORER_RATE_N=30` 30 each at RTOL 5e-3 (the
/// default adaptive step), 1e-2, 2e-2 and 5e-2 (`cargo test … --test lab -- --nocapture
/// preview_rate`; docs/explorer.md, "Preview rate").
#[test]
fn preview_rate_on_the_papers_problem() {
    let chosen = endoplan_explorer::preview::PREVIEW_RTOL;
    let (n, rtols) = match std::env::var("EXPLORER_RATE_N").ok().and_then(|v| v.parse::<usize>().ok()) {
        Some(n) => (n, vec![5e-3, 1e-2, 2e-2, 5e-2]),
        None => (5, vec![chosen]),
    };
    for runs in ["pinv", "pinv+guard"] {
        for &rtol in &rtols {
            preview_rate(runs, rtol, n);
        }
    }
}

/// Runs the sweep tab's sweep through its button and waits until it is in the viewer.
fn run_sweep(h: &mut Harness<'static, ExplorerApp>) {
    h.get_by_label("Run sweep").click();
    h.step();
    let done = |h: &Harness<'_, ExplorerApp>| {
        h.state().controller.sweep.as_ref().is_some_and(|s| s.is_finished()) && h.state().is_idle_and_ingested()
    };
    assert!(step_until(h, TIMEOUT, done), "the sweep did not finish");
    h.step();
}

/// The sweep tab's pin: a pinned sweep's outcome maps are in the next sweep's recording beside
/// its own (guard off, then on).
#[test]
fn a_pinned_sweeps_maps_are_shown_beside_the_next_sweeps() {
    let theta_step = "adaptive".parse().expect("a θ-step");
    let request = Request { theta_step, ..Request::default() };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.get_by_label("sweep").click();
    h.step();
    h.state_mut().controller.sweep_fields.grid = "0.5:1.5:3,0.5:1.5:3".into();
    h.step();
    assert!(h.get_by_label("Pin sweep").accesskit_node().is_disabled(), "nothing to pin yet");
    run_sweep(&mut h);
    h.get_by_label("Pin sweep").click();
    h.step();
    h.step();
    let pinned = h.state().controller.pinned_sweep().map(|p| p.name.clone()).expect("pinned");
    h.get_by_label(&format!("pinned: {pinned}"));
    h.state_mut().controller.fields.pole_guard = true;
    run_sweep(&mut h);
    let store = h.state().sweep_store_id().expect("the sweep's recording");
    h.state().show_plan(&store);
    h.step();
    h.step();
    let paths = shown_paths(&h);
    for p in ["/pinned/pinv/targets", "/pinned/dc/targets", "/pinv-guard/targets", "/dc-guard/targets"] {
        assert!(paths.contains(&p.to_string()), "{p}: {paths:?}");
    }
    maybe_shot(&mut h, "EXPLORER_SWEEP_PIN_SHOT");
}

/// The panel says which fields change nothing with the chosen runs, as the CLI's notes: κ with
/// no guarded run; with the guard on every run, nothing.
#[test]
fn the_panel_names_the_fields_without_effect_for_its_runs() {
    use endoplan_explorer::panels::single::INERT_PREFIX;
    let mut h = new_harness(ExplorerOptions::default());
    h.step();
    let unguarded = format!("{INERT_PREFIX}kappa κ");
    assert!(h.query_by_label(&unguarded).is_some(), "no line '{unguarded}' for pinv, dc without the guard");
    h.get_by_label("guard every run (--pole-guard on)").click();
    h.step();
    h.step();
    assert!(h.state().controller.fields.pole_guard, "the checkbox did not set the guard");
    assert!(h.query_by_label_contains(INERT_PREFIX).is_none(), "κ acts on guarded runs: no line expected");
}
