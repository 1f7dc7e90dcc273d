//! UI tests of the explorer in an `egui_kittest` harness on wgpu (software Vulkan works). Run
//! them one at a time: `cargo test -p endoplan-explorer --profile explorer -- --test-threads=1`.
//! The harness and the helpers shared with the other UI test files are in `tests/common`.

use std::time::Duration;

use egui_kittest::kittest::{NodeT as _, Queryable as _};
use egui_kittest::Harness;
use endoplan_core::config::{Request, RunList};
use endoplan_core::systems::with_system;
use endoplan_explorer::app::{Pick, Tab};
use endoplan_explorer::headless::step_until;
use endoplan_explorer::panels::shortcuts::NUDGE;
use endoplan_explorer::panels::single::TABLE_HEADER;
use endoplan_explorer::{ExplorerApp, ExplorerOptions, Fields};
use rerun::external::re_viewer::external::egui::{self, accesskit::Role, Key, Modifiers};

mod common;
use common::{maybe_shot, new_harness, type_into, CliJson, TIMEOUT};

/// The results table as shown: the labels after its header, six per row (a label's text is
/// its AccessKit value).
fn table(h: &Harness<'static, ExplorerApp>) -> Vec<Vec<String>> {
    let labels: Vec<String> = h
        .query_all_by_role(Role::Label)
        .filter_map(|n| n.accesskit_node().label().or_else(|| n.accesskit_node().value()))
        .collect();
    let Some(start) = labels.windows(6).position(|w| w == TABLE_HEADER) else {
        eprintln!("no table header among the labels: {labels:?}");
        return Vec::new();
    };
    let runs = h.state().rows().len();
    labels[start + 6..].chunks(6).take(runs).map(<[String]>::to_vec).collect()
}

#[test]
fn a_typed_target_plans_and_fills_the_table_and_a_bad_field_disables_plan() {
    let mut h = new_harness(ExplorerOptions::default());
    type_into(&mut h, "target x", "1.2");
    type_into(&mut h, "target y", "0.7");
    assert_eq!(&h.state().controller.fields.target[..2], ["1.2", "0.7"]);
    assert!(!h.get_by_label("Plan").accesskit_node().is_disabled());
    h.get_by_label("Plan").click();
    h.step();
    assert!(h.state().controller.plan.is_some(), "Plan started nothing");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    h.step();
    let shown = table(&h);
    // The same flags as the CLI takes them: --target 1.2,0.7,-0.785… (the ball's default ψ).
    let psi = Fields::default().target[2].clone();
    let request = Request { target: Some(vec![1.2, 0.7, psi.parse().expect("a number")]), ..Request::default() };
    let expected = with_system(request.system, CliJson(request));
    assert_eq!(shown.len(), expected.len(), "rows: {shown:?}");
    assert_eq!(shown, expected, "the table against the CLI's JSON of the same flags");

    type_into(&mut h, "target x", "abc");
    assert!(h.get_by_label("Plan").accesskit_node().is_disabled(), "Plan must be disabled with a bad field");
    h.get_by_label("--target 'abc' is not a number");
    type_into(&mut h, "target x", "1.2");
    assert!(!h.get_by_label("Plan").accesskit_node().is_disabled(), "Plan enabled again once the field is good");
    type_into(&mut h, "gamma γ", "0");
    assert!(h.get_by_label("Plan").accesskit_node().is_disabled(), "Plan must be disabled with γ out of range");
    h.get_by_label("--gamma 0 is out of range: expected a number in (0, 1]");
}

/// `--check-resolution` (the panel's checkbox): each run's status in the table carries the
/// verdict's badge, as the CLI's JSON of the same flags has it.
#[test]
fn the_resolution_verdict_shows_as_a_badge_in_the_table() {
    let request = Request { max_iter: 40, check_resolution: true, ..Request::default() };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.get_by_label("Plan").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    h.step();
    let shown = table(&h);
    let statuses: Vec<&str> = shown.iter().map(|r| r[1].as_str()).collect();
    assert!(statuses.iter().all(|s| s.ends_with(" · resolved") || s.ends_with(" · UNRESOLVED")), "no badge: {shown:?}");
    assert_eq!(shown, with_system(request.system, CliJson(request.clone())), "the table against the CLI's JSON");
}

/// A point of the first run's 3D view, in points, at the default 1600×1000 layout with the
/// default target: above the grid's far-left corner, where only the pick plane (if any) is.
const OFF_GRID: egui::Pos2 = egui::pos2(465.0, 81.0);

/// Plans the defaults, then hovers and clicks `at` with renders in between (the viewer's GPU
/// picking needs rendered frames); the clicks reported.
fn plan_then_click(options: ExplorerOptions, at: egui::Pos2) -> (Harness<'static, ExplorerApp>, usize) {
    let mut h = new_harness(options);
    h.state_mut().controller.replan_on_pick = true;
    h.get_by_label("Plan").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    let before = h.state().picked.len();
    for i in 0..12 {
        h.hover_at(at + egui::vec2((i % 2) as f32, 0.0));
        h.step();
        let image = h.render().expect("render");
        if i == 11 {
            if let Ok(p) = std::env::var("EXPLORER_HOVER_SHOT") {
                image.save(p).expect("save");
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        h.step();
        h.render().expect("render");
    }
    for _ in 0..3 {
        h.step();
    }
    (h, before)
}

#[test]
fn a_click_on_the_ground_plane_gives_its_position_and_replans_there() {
    let (mut h, before) = plan_then_click(ExplorerOptions::default(), OFF_GRID);
    let picked = h.state().picked[before..].to_vec();
    let hit = picked.iter().find(|p| p.position.is_some()).unwrap_or_else(|| panic!("no position in {picked:?}"));
    assert_eq!(hit.what, "/pinv/pick_plane", "{picked:?}");
    let [x, y, z] = hit.position.unwrap();
    assert!(z.abs() < 0.01, "the plane is at z = -0.002, got {z}");
    assert_eq!(&h.state().controller.fields.target[..2], [format!("{x:.3}"), format!("{y:.3}")]);
    let name = h.state().controller.plan.as_ref().map(|p| p.name.clone()).unwrap_or_default();
    let typed: f64 = h.state().controller.fields.target[0].parse().expect("a number");
    assert!(name.contains(&format!("({typed:.2}, ")), "the re-plan targets the click: {name}");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the re-plan did not finish");
    eprintln!("clicked {picked:?}; re-planned {name}");
}

#[test]
fn a_click_on_empty_ground_without_the_plane_gives_no_position() {
    let options = ExplorerOptions { pick_plane: false, ..ExplorerOptions::default() };
    let (h, before) = plan_then_click(options, OFF_GRID);
    let picked = h.state().picked[before..].to_vec();
    assert!(!picked.is_empty(), "the click selected nothing");
    assert!(picked.iter().all(|p| p.position.is_none()), "{picked:?}");
    assert!(picked[0].what.starts_with("view: pinv"), "{picked:?}");
    eprintln!("clicked {picked:?}");
}

/// Steps until the current plan's first row is running past iteration `k`.
fn until_running(h: &mut Harness<'static, ExplorerApp>, k: usize) {
    let running = |h: &Harness<'_, ExplorerApp>| {
        h.state().rows().first().is_some_and(|r| r.status == "running" && r.iteration >= k)
    };
    assert!(step_until(h, TIMEOUT, running), "the plan never ran past iteration {k}");
}

#[test]
fn stop_and_a_new_plan_cancel_the_running_plan_within_an_iteration() {
    // dc to a far target with a high cap runs for many seconds.
    let request = Request {
        target: Some(vec![3.0, -2.0, -0.785]),
        algorithm: "dc,pinv".parse::<RunList>().expect("runs"),
        ..Request::default()
    };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.get_by_label("Plan").click();
    h.step();
    until_running(&mut h, 20);
    let at_stop = h.state().rows()[0].iteration;
    h.get_by_label("Stop").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "Stop did not end the plan");
    let rows = h.state().rows();
    assert_eq!((rows[0].status.as_str(), rows[1].status.as_str()), ("stopped", "stopped"), "{rows:?}");
    // The worker stops after the iteration it is in when the flag goes up (the UI saw at_stop
    // one frame earlier); the run after it stops at its first iteration.
    let plan = h.state().controller.plan.as_ref().expect("a plan");
    let seen = plan.rows_at_cancel.clone().expect("the table at the cancel");
    assert!(rows[0].iteration <= seen[0].iteration + 1, "{rows:?} (flag raised at {})", seen[0].iteration);
    assert_eq!(rows[1].iteration, 0, "{rows:?}");
    let (compute, worker) =
        (plan.cancel_compute_latency().expect("a latency"), plan.cancel_latency().expect("a latency"));
    eprintln!(
        "Stop seen at iteration {at_stop}, flag raised at {}: {rows:?}; computing ended {compute:?}, the worker {worker:?} after the flag",
        seen[0].iteration
    );

    h.get_by_label("Plan").click();
    h.step();
    until_running(&mut h, 20);
    let first = h.state().controller.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone());
    h.get_by_label("Plan").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the new plan did not finish");
    let second = h.state().controller.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone());
    assert!(first.is_some() && first != second, "a new plan is a new recording");
    assert_eq!(h.state().viewer().active_recording_id(), second.as_ref(), "the viewer shows the newest plan");
    let first = first.expect("checked");
    h.state().show_plan(&first);
    h.step();
    h.step();
    assert_eq!(h.state().viewer().active_recording_id(), Some(&first), "the earlier plan is still in the viewer");
    let notes = h.state().controller.notes.clone();
    eprintln!("notes: {notes:?}");
    assert_eq!(
        notes.iter().filter(|n| n.contains("after the cancel")).count(),
        2,
        "the replaced plan was not cancelled: {notes:?}"
    );
}

/// Live mode: a change of the target re-plans after the debounce (a change while planning
/// cancels the stale plan), and the change-to-finished time of each plan is kept.
#[test]
fn live_mode_replans_on_change_cancels_the_stale_plan_and_measures_the_latency() {
    for (runs, theta) in [("pinv", "fixed"), ("dc", "fixed"), ("dc", "adaptive")] {
        let theta_step = theta.parse().expect("a θ-step");
        let request = Request { algorithm: runs.parse::<RunList>().expect("runs"), theta_step, ..Request::default() };
        let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
        let mut h = new_harness(ExplorerOptions { fields, live: true, ..ExplorerOptions::default() });
        let settled =
            |h: &Harness<'_, ExplorerApp>| h.state().controller.plan.is_some() && h.state().is_idle_and_ingested();
        assert!(step_until(&mut h, TIMEOUT, settled), "live mode did not plan the first fields");
        // The frame after the end notes the first plan's latency.
        assert!(
            step_until(&mut h, TIMEOUT, |h| !h.state().controller.live_latencies.is_empty()),
            "no latency of the first plan"
        );
        let mut latencies = Vec::new();
        for k in 1..=3 {
            let before = h.state().controller.live_latencies.len();
            h.state_mut().controller.fields.target[0] = format!("{:.2}", 1.0 + 0.05 * k as f64);
            let done = |h: &Harness<'_, ExplorerApp>| {
                h.state().controller.live_latencies.len() > before && h.state().is_idle_and_ingested()
            };
            assert!(step_until(&mut h, TIMEOUT, done), "live mode did not re-plan after change {k}");
            let name = h.state().controller.plan.as_ref().map(|p| p.name.clone()).unwrap_or_default();
            assert!(name.contains(&format!("target ({:.2}, ", 1.0 + 0.05 * k as f64)), "{name}");
            latencies.push(*h.state().controller.live_latencies.last().expect("a latency"));
        }
        eprintln!(
            "live {runs}, θ-step {theta}: change → finished {:?} ms",
            latencies.iter().map(|d| d.as_millis()).collect::<Vec<_>>()
        );
        if (runs, theta) != ("dc", "fixed") {
            continue;
        }
        // A change while a (long, dc) plan runs: the stale plan is cancelled, the new one finishes.
        h.state_mut().controller.fields.target[0] = "1.5".into();
        assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_planning()), "no plan after the change");
        h.state_mut().controller.fields.target[0] = "1.6".into();
        assert!(
            step_until(&mut h, TIMEOUT, |h| h
                .state()
                .controller
                .plan
                .as_ref()
                .is_some_and(|p| p.name.contains("(1.60, "))
                && h.state().is_idle_and_ingested()),
            "the last change was not planned"
        );
        let notes = h.state().controller.notes.clone();
        assert!(
            notes.iter().any(|n| n.contains("(1.50, ") && n.contains("after the cancel")),
            "the stale plan was not cancelled: {notes:?}"
        );
    }
}

/// The sweep tab: a 3 × 3 grid of the plan's problem solves, its recording reaches the viewer,
/// and a click on a target marker of a map opens that problem as a single plan.
#[test]
fn the_sweep_tab_runs_a_grid_and_a_click_on_a_target_opens_it_as_a_plan() {
    let mut h = new_harness(ExplorerOptions::default());
    h.get_by_label("sweep").click();
    h.step();
    assert_eq!(h.state().tab, Tab::Sweep);
    type_into(&mut h, "grid", "0.5:1.5:3,0.5:1.5:3");
    h.get_by_label("Run sweep").click();
    h.step();
    let done = |h: &Harness<'_, ExplorerApp>| {
        h.state().controller.sweep.as_ref().is_some_and(|s| s.is_finished()) && h.state().is_idle_and_ingested()
    };
    assert!(step_until(&mut h, TIMEOUT, done), "the sweep did not finish");
    let sweep = h.state().controller.sweep.as_ref().expect("a sweep");
    let (results, error) = {
        let shared = sweep.shared.lock();
        (shared.results.clone(), shared.error.clone())
    };
    let results = results.unwrap_or_else(|| panic!("no results: {error:?}"));
    assert_eq!(results.problems.len(), 9);
    let target = results.problems[4].target.clone();
    assert_eq!(&target[..2], [1.0, 1.0]);
    h.state().push_pick(Pick { what: "/pinv/targets".into(), position: Some([1.004, 0.997, 0.01]) });
    h.step();
    assert_eq!(h.state().tab, Tab::Plan, "the click opens the single plan");
    let name = h.state().controller.plan.as_ref().map(|p| p.name.clone()).unwrap_or_default();
    assert!(name.starts_with("ball · target (1.00, 1.00, -0.79)"), "{name}");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    if std::env::var("EXPLORER_SWEEP_SHOT").is_ok() {
        h.state_mut().tab = Tab::Sweep;
        h.state().show_plan(&sweep_store(&h));
        maybe_shot(&mut h, "EXPLORER_SWEEP_SHOT");
    }
}

/// The store id of the sweep's recording (the viewer's recordings of application "endoplan-sweep").
fn sweep_store(h: &Harness<'static, ExplorerApp>) -> rerun::external::re_log_types::StoreId {
    h.state().sweep_store_id().expect("the sweep's recording")
}

/// At most `max_plans` plans stay in the viewer: the oldest is closed, with a note.
#[test]
fn beyond_max_plans_the_oldest_plan_is_closed_with_a_note() {
    let request = Request { max_iter: 3, ..Request::default() };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, max_plans: 2, ..ExplorerOptions::default() });
    let mut stores = Vec::new();
    for k in 0..3 {
        h.state_mut().controller.fields.target[0] = format!("{}", 1.0 + 0.1 * f64::from(k));
        h.get_by_label("Plan").click();
        h.step();
        assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "plan {k} did not finish");
        h.step();
        stores.push(
            h.state().controller.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone()).expect("a recording"),
        );
    }
    for _ in 0..3 {
        h.step();
    }
    let notes = h.state().controller.notes.clone();
    let dropped: Vec<&String> = notes.iter().filter(|n| n.starts_with("dropped the oldest plan")).collect();
    assert_eq!(dropped.len(), 1, "{notes:?}");
    assert!(dropped[0].contains(&stores[0].recording_id().to_string()), "{notes:?}");
    h.state().show_plan(&stores[1]);
    h.step();
    h.step();
    assert_eq!(h.state().viewer().active_recording_id(), Some(&stores[1]), "the second plan is still there");
}

/// The round trip in the window: a plan file opened through the panel plans to the CLI's JSON of
/// that plan; a click on the first plan in the history puts its fields back; Export writes the
/// files.
#[test]
fn an_opened_plan_plans_to_the_clis_table_and_a_history_click_restores_it() {
    let dir = std::env::temp_dir().join(format!("endoplan-explorer-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a directory");
    let request = Request {
        target: Some(vec![1.1, 0.6, -0.5]),
        algorithm: "pinv,dc+guard".parse::<RunList>().expect("runs"),
        max_iter: 60,
        ..Request::default()
    };
    let path = dir.join("opened.toml");
    std::fs::write(&path, endoplan_core::plan::Plan::of_request(&request).to_toml()).expect("a plan file");
    let mut h = new_harness(ExplorerOptions::default());
    h.get_by_label("files & history").click();
    h.step();
    assert_eq!(h.state().tab, Tab::Files);
    type_into(&mut h, "plan file", &path.display().to_string());
    h.get_by_label("Open plan").click();
    h.step();
    h.step();
    let opened = h.state().controller.fields.clone();
    let info = endoplan_core::systems::registry::info(request.system);
    let full = Request { q0: Some(info.q0.clone()), horizon: Some(info.horizon), ..request.clone() };
    assert_eq!(opened.check().expect("valid").request, full, "the opened plan's request");
    h.get_by_label("single plan").click();
    h.step();
    h.get_by_label("Plan").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    h.step();
    let expected = with_system(request.system, CliJson(request.clone()));
    assert_eq!(table(&h), expected, "the table against the CLI's JSON of the opened plan");

    type_into(&mut h, "target x", "1.4");
    h.get_by_label("Plan").click();
    h.step();
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the second plan did not finish");
    h.step();
    assert_eq!(h.state().controller.history().len(), 2);
    h.get_by_label("files & history").click();
    h.step();
    let first = h.state().controller.history().get(0).expect("the first plan").name.clone();
    h.get_by_label(&first).click();
    h.step();
    h.step();
    assert_eq!(h.state().controller.fields, opened, "the history click restores the first plan's fields");
    let first_id = h.state().controller.history().get(0).map(|k| k.store_id.clone());
    assert_eq!(h.state().viewer().active_recording_id(), first_id.as_ref(), "the viewer shows the first plan");
    let selected = h.get_by_label(&first).accesskit_node().toggled();
    assert_eq!(selected, Some(egui::accesskit::Toggled::True), "the history marks the shown plan");
    maybe_shot(&mut h, "EXPLORER_HISTORY_SHOT");

    type_into(&mut h, "export to", &dir.join("shown").display().to_string());
    h.get_by_label("Export").click();
    h.step();
    for suffix in [".json", ".path.csv", ".iterations.csv"] {
        assert!(dir.join(format!("shown{suffix}")).exists(), "no shown{suffix}: {:?}", h.state().controller.notes);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A point of the control panel below its widgets (the keyboard shortcuts act while the pointer
/// is over the panel), and one of the viewer.
const ON_PANEL: egui::Pos2 = egui::pos2(180.0, 990.0);
const ON_VIEWER: egui::Pos2 = egui::pos2(900.0, 500.0);

/// Presses `key` with the pointer at `at`, and steps twice.
fn press_at(h: &mut Harness<'static, ExplorerApp>, at: egui::Pos2, key: Key) {
    h.hover_at(at);
    h.step();
    h.key_press(key);
    h.step();
    h.step();
}

#[test]
fn enter_over_the_panel_plans_the_fields_and_over_the_viewer_does_not() {
    let request = Request { max_iter: 3, ..Request::default() };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    press_at(&mut h, ON_VIEWER, Key::Enter);
    assert!(h.state().controller.plan.is_none(), "Enter over the viewer planned");
    press_at(&mut h, ON_PANEL, Key::Enter);
    let name = h.state().controller.plan.as_ref().map(|p| p.name.clone());
    assert_eq!(name, h.state().controller.fields.check().ok().map(|c| c.name), "Enter over the panel plans the fields");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not finish");
    let first = h.state().controller.store_id();
    h.state_mut().controller.fields.gamma = "0".into();
    press_at(&mut h, ON_PANEL, Key::Enter);
    assert_eq!(h.state().controller.store_id(), first, "Enter planned bad fields");
}

#[test]
fn esc_over_the_panel_stops_the_running_plan() {
    let request = Request {
        target: Some(vec![3.0, -2.0, -0.785]),
        algorithm: "dc,pinv".parse::<RunList>().expect("runs"),
        ..Request::default()
    };
    let fields = Fields::from_request(&request, endoplan_core::config::Defaults::RECORD_EVERY);
    let mut h = new_harness(ExplorerOptions { fields, ..ExplorerOptions::default() });
    h.get_by_label("Plan").click();
    h.step();
    until_running(&mut h, 5);
    press_at(&mut h, ON_PANEL, Key::Escape);
    let cancelled = h.state().controller.plan.as_ref().is_some_and(|p| p.cancelled_at.is_some());
    assert!(cancelled, "Esc did not cancel the plan");
    assert!(step_until(&mut h, TIMEOUT, |h| h.state().is_idle_and_ingested()), "the plan did not end");
    let rows = h.state().rows();
    assert_eq!((rows[0].status.as_str(), rows[1].status.as_str()), ("stopped", "stopped"), "{rows:?}");
}

#[test]
fn arrow_keys_over_the_panel_move_the_target_by_the_nudge() {
    let mut h = new_harness(ExplorerOptions::default());
    let target = |h: &Harness<'static, ExplorerApp>| h.state().controller.fields.target[..2].to_vec();
    let at = |x: f64, y: f64| vec![format!("{x:.3}"), format!("{y:.3}")];
    let [x0, y0] = [0, 1].map(|i| Fields::default().target[i].parse::<f64>().expect("a number"));
    h.hover_at(ON_PANEL);
    h.step();
    for key in [Key::ArrowRight, Key::ArrowRight, Key::ArrowUp] {
        h.key_press(key);
    }
    h.step();
    h.step();
    assert_eq!(target(&h), at(x0 + 2.0 * NUDGE, y0 + NUDGE));
    for key in [Key::ArrowLeft, Key::ArrowDown, Key::ArrowDown] {
        press_at(&mut h, ON_PANEL, key);
    }
    assert_eq!(target(&h), at(x0 + NUDGE, y0 - NUDGE));
    let before = target(&h);
    press_at(&mut h, ON_VIEWER, Key::ArrowRight);
    assert_eq!(target(&h), before, "an arrow key over the viewer is the viewer's");
    h.get_by_label("target y").click();
    h.step();
    press_at(&mut h, ON_PANEL, Key::ArrowUp);
    assert_eq!(target(&h), before, "an arrow key in a text field moves its cursor");
    assert!(h.state().controller.plan.is_none(), "a nudge plans only in live mode");
}
