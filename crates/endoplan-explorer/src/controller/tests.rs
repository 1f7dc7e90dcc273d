//! The controller without a GPU: its plans stream into a channel read as the viewer would.

use std::time::{Duration, Instant};

use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::re_log_channel::{LogReceiver, SmartMessagePayload};

use super::{Controller, DEBOUNCE};
use crate::fields::{Field, Fields};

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
        if c.is_idle() && recorded.is_some_and(|id| c.history().any(|h| *h == id)) {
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
    let first: Vec<_> = c.history().cloned().collect();
    assert_eq!(first.len(), 1);
    c.fields.gamma = "0.05".into();
    c.start_plan().unwrap();
    let dropped = settle(&mut c);
    assert_eq!(dropped, first, "the oldest recording is the one to close");
    assert_eq!(c.history().count(), 1);
    assert!(c.notes.iter().any(|n| n.starts_with("dropped the oldest plan (at most 1 are kept)")), "{:?}", c.notes);
}
