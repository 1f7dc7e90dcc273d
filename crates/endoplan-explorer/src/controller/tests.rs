//! The controller without a GPU: its plans stream into a channel read as the viewer would.

use std::time::{Duration, Instant};

use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::re_log_channel::{LogReceiver, SmartMessagePayload};

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use endoplan::cli::single::SingleRun;
use endoplan_core::config::{Defaults, Request};

use super::presets::Preset;
use super::{Controller, DEBOUNCE};
use crate::fields::{Field, Fields};
use crate::worker::Row;

/// Reads the channel as the viewer would, answering flushes.
fn drain(rx: LogReceiver) {
    std::thread::spawn(move || {
        while let Ok(msg) = rx.recv() {
            if let SmartMessagePayload::Flush { on_flush_done } = msg.payload {
                on_flush_done();
            }
        }
    });
}

fn controller(live: bool, max_plans: usize) -> Controller {
    let (tx, rx) = crate::sink::channel();
    drain(rx);
    Controller::new(tx, egui::Context::default(), Fields::default(), live, true, max_plans)
}

/// Polls until the current plan has ended and its recording is in the history.
fn settle(c: &mut Controller) -> Vec<rerun::external::re_log_types::StoreId> {
    let start = Instant::now();
    let mut dropped = Vec::new();
    loop {
        dropped.extend(c.poll(Instant::now()));
        let recorded = c.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone());
        if c.is_idle() && recorded.is_some_and(|id| c.history().contains(&id)) {
            return dropped;
        }
        assert!(start.elapsed() < Duration::from_secs(300), "the plan did not end");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn bad_fields_start_nothing_and_say_which_field() {
    let mut c = controller(false, 5);
    c.fields.gamma = "0".into();
    let errors = c.start_plan().unwrap_err();
    assert!(errors.contains_key(&Field::Gamma), "{errors:?}");
    assert!(c.plan.is_none() && c.is_idle());
}

#[test]
fn live_mode_replans_only_after_the_debounce_and_only_valid_fields() {
    let mut c = controller(true, 5);
    let t0 = Instant::now();
    c.poll(t0);
    assert!(c.plan.is_none(), "planned before the debounce");
    c.poll(t0 + DEBOUNCE);
    assert!(c.plan.is_some(), "no plan after the debounce");
    settle(&mut c);
    assert_eq!(c.live_latencies.len(), 1, "the live plan's change-to-end time");
    let first = c.plan.as_ref().map(|p| p.name.clone());
    c.fields.gamma = "0".into();
    let t1 = Instant::now();
    c.poll(t1);
    c.poll(t1 + 2 * DEBOUNCE);
    assert_eq!(c.plan.as_ref().map(|p| p.name.clone()), first, "a bad field re-planned");
    c.fields.gamma = "0.05".into();
    let t2 = Instant::now();
    c.poll(t2);
    c.poll(t2 + DEBOUNCE);
    let name = c.plan.as_ref().map(|p| p.name.clone()).unwrap_or_default();
    assert!(name.ends_with(" · γ 0.05"), "{name}");
    c.stop();
}

#[test]
fn a_ground_click_sets_the_target_and_replans_only_when_asked() {
    let mut c = controller(false, 5);
    c.replan_on_pick = false;
    c.pick_ground(1.25, -0.5);
    assert_eq!(&c.fields.target[..2], ["1.250", "-0.500"]);
    assert!(c.plan.is_none());
    c.replan_on_pick = true;
    c.pick_ground(0.75, 0.5);
    let name = c.plan.as_ref().map(|p| p.name.clone()).unwrap_or_default();
    assert!(name.contains("target (0.75, 0.50,"), "{name}");
    c.stop();
}

#[test]
fn the_history_keeps_at_most_max_plans_and_hands_back_the_dropped_recordings() {
    let mut c = controller(false, 1);
    c.start_plan().unwrap();
    assert!(settle(&mut c).is_empty());
    let first: Vec<_> = c.history().iter().map(|k| k.store_id.clone()).collect();
    assert_eq!(first.len(), 1);
    c.fields.gamma = "0.05".into();
    c.start_plan().unwrap();
    let dropped = settle(&mut c);
    assert_eq!(dropped, first, "the oldest recording is the one to close");
    assert_eq!(c.history().len(), 1);
    assert!(c.notes.iter().any(|n| n.starts_with("dropped the oldest plan (at most 1 are kept)")), "{:?}", c.notes);
}

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("endoplan-explorer-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// Short plans: a few iterations of the paper's problem.
fn short(c: &mut Controller) {
    c.fields.max_iter = "25".into();
}

#[test]
fn a_history_click_restores_the_fields_of_that_plan() {
    let mut c = controller(false, 5);
    short(&mut c);
    let first_fields = c.fields.clone();
    c.start_plan().unwrap();
    settle(&mut c);
    c.fields.gamma = "0.05".into();
    c.fields.target[0] = "1.5".into();
    c.start_plan().unwrap();
    settle(&mut c);
    let kept: Vec<_> = c.history().iter().map(|k| (k.name.clone(), k.fields.clone())).collect();
    assert_eq!(kept.len(), 2);
    assert_eq!(kept[0].1, first_fields);
    assert!(kept[1].0.contains("γ 0.05"), "{kept:?}");
    c.fields.steps = "500".into();
    let shown = c.restore(0).expect("a kept plan");
    assert_eq!(c.fields, first_fields, "the click puts the first plan's fields back");
    assert_eq!(Some(&shown), c.history().get(0).map(|k| &k.store_id));
    assert_eq!(c.restore(7), None);
    assert_eq!(c.fields, first_fields);
}

#[test]
fn a_saved_plan_opens_to_the_same_fields_and_bad_files_say_which_key() {
    let dir = scratch("plans");
    let mut c = controller(false, 5);
    c.fields.gamma = "0.05".into();
    c.fields.theta_step = "adaptive".into();
    c.fields.target[1] = "0.25".into();
    c.fields.record_every = "7".into();
    let saved = c.fields.clone();
    let path = dir.join("p.toml");
    c.save_plan(&path).unwrap();
    // The file is what `endoplan --write-plan` writes of the same request.
    let request = saved.check().unwrap().request;
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, endoplan_core::plan::Plan::of_request(&request).to_toml());
    c.fields = Fields::default().with_system(endoplan_core::systems::SystemKey::Arm3);
    c.open_plan(&path).unwrap();
    assert_eq!(c.fields.check().unwrap().request, request, "the opened plan is the saved one");
    assert_eq!(c.fields.record_every, "auto", "a plan has no --record-every: the panel's stays");
    for (content, key) in [("gamma = 0\n", "gamma"), ("gama = 0.1\n", "gama"), ("steps = \"many\"\n", "steps")] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, format!("format_version = 1\n{content}")).unwrap();
        let before = c.fields.clone();
        let e = c.open_plan(&bad).unwrap_err();
        assert!(e.starts_with(&format!("--plan {}: ", bad.display())) && e.contains(key), "{content}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert_eq!(c.fields, before, "a refused file leaves the fields");
    }
    let e = c.save_plan(&dir.join("no/such/dir/p.toml")).unwrap_err();
    assert!(e.starts_with("--write-plan ") && e.contains("no/such/dir"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The CLI's `--json` document of `request` (its own code path: `endoplan --json --no-record`).
fn cli_json(request: &Request) -> serde_json::Value {
    static STOP: AtomicBool = AtomicBool::new(false);
    let run = SingleRun {
        request,
        record_every: Defaults::RECORD_EVERY,
        record: false,
        sinks: Default::default(),
        json: true,
        require_convergence: false,
        progress: false,
        stop: &STOP,
    };
    serde_json::from_str(&run.run().expect("the CLI's run").text).expect("its JSON")
}

/// `doc` without the wall times (the only keys that differ between two runs of one plan).
fn timeless(mut doc: serde_json::Value) -> serde_json::Value {
    for r in doc["runs"].as_array_mut().into_iter().flatten() {
        r.as_object_mut().map(|o| o.remove("wall_time_s"));
    }
    doc
}

#[test]
fn the_export_is_the_clis_json_with_the_paths_and_iterations() {
    let dir = scratch("export");
    let mut c = controller(false, 5);
    short(&mut c);
    c.fields.runs[1].guard = true;
    c.start_plan().unwrap();
    settle(&mut c);
    let written = c.export(&dir.join("run")).unwrap();
    let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["run.json", "run.path.csv", "run.iterations.csv"]);
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&written[0]).unwrap()).unwrap();
    let request = c.fields.check().unwrap().request;
    let cli = timeless(cli_json(&request));
    let mut mine = timeless(doc.clone());
    for r in mine["runs"].as_array_mut().unwrap() {
        let o = r.as_object_mut().unwrap();
        assert!(o.remove("path").is_some() && o.remove("history").is_some());
    }
    assert_eq!(mine, cli, "the export's CLI keys are the CLI's document of the same plan");
    let steps: usize = c.fields.steps.parse().unwrap();
    let horizon: f64 = c.fields.horizon.parse().unwrap();
    for r in doc["runs"].as_array().unwrap() {
        let its = r["history"].as_array().unwrap();
        assert_eq!(its.first().unwrap()["iteration"], 0);
        let last = its.last().unwrap();
        assert_eq!(last["iteration"], r["iterations"], "the history ends at the run's last iteration");
        assert_eq!(last["error_norm"], r["final_error"], "the last iterate's ‖e‖ is the run's final error");
        let t = r["path"]["t"].as_array().unwrap();
        assert_eq!(t.len(), r["path"]["q"].as_array().unwrap().len());
        assert!((t.last().unwrap().as_f64().unwrap() - horizon).abs() < 1e-9 * horizon.max(1.0), "t ends at T");
        assert!(t.len() >= steps, "{} grid points for N = {steps}", t.len());
        let q0: Vec<f64> = c.fields.q0.split(',').map(|v| v.parse().unwrap()).collect();
        let first: Vec<f64> = r["path"]["q"][0].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(first, q0, "the path starts at q0");
    }
    let iterations = std::fs::read_to_string(&written[2]).unwrap();
    let rows = doc["runs"].as_array().unwrap().iter().map(|r| r["history"].as_array().unwrap().len()).sum::<usize>();
    assert_eq!(iterations.lines().count(), 1 + rows);
    let path = std::fs::read_to_string(&written[1]).unwrap();
    assert!(path.starts_with("run,k,t,q_"), "{}", &path[..40]);
    let e = c.export(&dir.join("no/such/dir/run")).unwrap_err();
    assert!(e.contains("no/such/dir"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_copied_command_runs_the_same_plan_through_the_cli() {
    use clap::Parser as _;
    let mut c = controller(false, 5);
    c.fields = Fields::default().with_system(endoplan_core::systems::SystemKey::CarTrailer);
    c.fields.gamma = "0.03".into();
    c.fields.runs[0].guard = true;
    let (line, python) = c.commands().unwrap();
    let words: Vec<&str> = line.split(' ').collect();
    let cli = endoplan::cli::args::Cli::try_parse_from(words).unwrap_or_else(|e| panic!("{line}: {e}"));
    let mut parsed = cli.plan.request();
    let mine = c.fields.check().unwrap().request;
    parsed.target = parsed.target.or(mine.target.clone());
    parsed.q0 = parsed.q0.or(mine.q0.clone());
    parsed.horizon = parsed.horizon.or(mine.horizon);
    assert_eq!(parsed, mine, "{line}");
    assert!(
        python.starts_with("endoplan.plan(system=\"car-trailer\", runs=\"pinv+guard,dc\", ")
            && python.contains("gamma=0.03"),
        "{python}"
    );
    c.fields.gamma = "0".into();
    assert_eq!(c.commands().unwrap_err(), "--gamma 0 is out of range: expected a number in (0, 1]");
}

fn row(run: &str, status: &str, crossings: usize) -> Row {
    Row { run: run.into(), status: status.into(), iteration: 10, error_norm: 1e-5, crossings, min_margin: None }
}

#[test]
fn presets_set_their_problem_and_judge_the_live_result_by_their_claim() {
    let mut c = controller(false, 5);
    c.fields.gamma = "0.5".into();
    c.apply_preset(Preset::Paper);
    assert_eq!(c.fields, Fields::default());
    c.apply_preset(Preset::PaperGuarded);
    assert_eq!(c.fields.run_list().to_string(), "pinv+guard,dc+guard");
    assert_eq!(c.preset, Some(Preset::PaperGuarded));
    let systems: Vec<Preset> = Preset::all().into_iter().filter(|p| matches!(p, Preset::System(_))).collect();
    assert_eq!(systems.len(), endoplan_core::systems::SystemKey::ALL.len() - 1, "every other system has its preset");
    for p in Preset::all() {
        assert!(p.fields().check().is_ok(), "{p:?}");
        let runs = p.fields().run_list().to_string();
        for e in p.expected() {
            assert!(runs.split(',').any(|r| r == e.run), "{p:?}: {} is not among its runs {runs}", e.run);
        }
    }
    // The paper's claim against what docs/results.md measured: pinv crosses, dc crosses once.
    let v = Preset::Paper.verdicts(&[row("pinv", "converged", 3), row("dc", "converged", 1)]);
    assert!(v[0].starts_with("pinv: ") && v[0].ends_with("3 crossings: as expected"), "{v:?}");
    assert!(v[1].ends_with("1 crossings: not as expected"), "{v:?}");
    // With --check-resolution the status carries the badge; the verdict reads the outcome.
    let v = Preset::PaperGuarded
        .verdicts(&[row("pinv+guard", "converged · resolved", 0), row("dc+guard", "not converged · UNRESOLVED", 0)]);
    assert!(v[0].ends_with("converged · resolved, 0 crossings: as expected"), "{v:?}");
    assert!(v[1].ends_with("0 crossings: not as expected"), "{v:?}");
    let v = Preset::Paper.verdicts(&[row("pinv", "running", 3)]);
    assert!(v.iter().all(|v| v.ends_with("measured: –")), "{v:?}");
}
