//! The explorer's controller, without UI or viewer: the request being edited ([`Fields`]), the
//! plan lifecycle (start, stop, the plans being cancelled), live mode (re-plan [`DEBOUNCE`] after
//! the last change), the history of kept plans bounded by `max_plans`, and ground clicks → target.
//! The window ([`crate::app`]) hosts the viewer and draws the panels; it feeds the controller the
//! clicks and carries out what [`Controller::poll`] returns (the recordings to close).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::re_log_channel::LogSender;

use crate::fields::{Checked, FieldErrors, Fields};
use crate::worker::{Plan, PlanSpec, Row};

/// Live mode waits this long after the last change before it re-plans.
pub const DEBOUNCE: Duration = Duration::from_millis(150);

/// The plans, the fields being edited, live mode and the history.
pub struct Controller {
    tx: LogSender,
    ctx: egui::Context,
    /// Log a pickable ground plane with every plan.
    pick_plane: bool,
    /// Most plans kept; the oldest recordings are closed.
    max_plans: usize,
    /// The fields as typed.
    pub fields: Fields,
    /// The current (running or last) plan.
    pub plan: Option<Plan>,
    retiring: Vec<Plan>,
    history: VecDeque<StoreId>,
    /// Notes shown in the panel (dropped plans, cancel latencies).
    pub notes: Vec<String>,
    /// Re-plan when a click sets the target.
    pub replan_on_pick: bool,
    /// Live mode: re-plan when the fields change.
    pub live: bool,
    /// Live mode: time from a change of the fields to its plan's end, one per finished plan.
    pub live_latencies: Vec<Duration>,
    /// The fields of the last plan started (live mode compares with them).
    planned: Option<Fields>,
    /// The fields as last seen by `poll` (a difference is a change).
    last_seen: Option<Fields>,
    /// When the fields last changed.
    changed_at: Option<Instant>,
    /// The change time of the plan in `plan`, when live mode started it.
    plan_changed_at: Option<Instant>,
}

impl Controller {
    /// A controller whose plans stream into `tx` (and wake `ctx` when they change).
    pub fn new(
        tx: LogSender,
        ctx: egui::Context,
        fields: Fields,
        live: bool,
        pick_plane: bool,
        max_plans: usize,
    ) -> Self {
        Self {
            tx,
            ctx,
            pick_plane,
            max_plans,
            fields,
            plan: None,
            retiring: Vec::new(),
            history: VecDeque::new(),
            notes: Vec::new(),
            replan_on_pick: true,
            live,
            live_latencies: Vec::new(),
            planned: None,
            last_seen: None,
            changed_at: None,
            plan_changed_at: None,
        }
    }

    /// Whether a plan is running.
    pub fn is_planning(&self) -> bool {
        self.plan.as_ref().is_some_and(|p| !p.is_finished())
    }

    /// Whether no plan runs and none is still being cancelled.
    pub fn is_idle(&self) -> bool {
        !self.is_planning() && self.retiring.is_empty()
    }

    /// The results table of the current plan.
    pub fn rows(&self) -> Vec<Row> {
        self.plan.as_ref().map(|p| p.shared.lock().rows.clone()).unwrap_or_default()
    }

    /// The kept plans' recordings, oldest first (at most `max_plans`).
    pub fn history(&self) -> impl Iterator<Item = &StoreId> {
        self.history.iter()
    }

    /// Starts a plan of the fields (cancelling a running one); the fields' errors otherwise.
    pub fn start_plan(&mut self) -> Result<(), FieldErrors> {
        let Checked { request, record_every, name } = self.fields.check()?;
        self.stop();
        if let Some(old) = self.plan.take() {
            self.retiring.push(old);
        }
        let spec = PlanSpec { request, record_every, name, pick_plane: self.pick_plane };
        self.plan = Some(Plan::start(spec, self.tx.clone(), self.ctx.clone()));
        self.planned = Some(self.fields.clone());
        self.plan_changed_at = if self.live { self.changed_at } else { None };
        Ok(())
    }

    /// Cancels the running plan (it stops after its current iteration; never waits).
    pub fn stop(&mut self) {
        if let Some(p) = self.plan.as_mut() {
            p.cancel();
        }
    }

    /// A click on the ground at (x, y): sets the target's first two coordinates (and re-plans).
    pub fn pick_ground(&mut self, x: f32, y: f32) {
        if self.fields.target.len() < 2 {
            return;
        }
        self.fields.target[0] = format!("{x:.3}");
        self.fields.target[1] = format!("{y:.3}");
        if self.replan_on_pick {
            let _ = self.start_plan();
        }
    }

    /// Opens `target` as a single plan (a sweep map's problem).
    pub fn open_target(&mut self, target: &[f64]) {
        self.fields.target = target.iter().map(|v| format!("{v}")).collect();
        let _ = self.start_plan();
    }

    /// Per frame at `now`: live re-plans, ended plans, the history's bound. Returns the
    /// recordings dropped from the history, for the viewer to close.
    pub fn poll(&mut self, now: Instant) -> Vec<StoreId> {
        self.poll_live(now);
        self.reap_retiring();
        if let Some(p) = self.plan.as_mut() {
            p.reap();
            let id = p.shared.lock().store_id.clone();
            if let Some(id) = id.filter(|id| !self.history.contains(id)) {
                self.history.push_back(id);
            }
        }
        let mut dropped = Vec::new();
        while self.history.len() > self.max_plans {
            if let Some(old) = self.history.pop_front() {
                self.notes.push(format!(
                    "dropped the oldest plan (at most {} are kept): recording {}",
                    self.max_plans,
                    old.recording_id()
                ));
                dropped.push(old);
            }
        }
        dropped
    }

    /// Notes the cancel latencies of the plans being cancelled, and forgets the ended ones.
    fn reap_retiring(&mut self) {
        for p in &mut self.retiring {
            p.reap();
            if let (Some(l), Some(c), true) = (p.cancel_latency(), p.cancel_compute_latency(), p.is_finished()) {
                let ms = |d: Duration| d.as_secs_f64() * 1e3;
                self.notes.push(format!(
                    "stopped {}: computing ended {:.1} ms, the worker {:.1} ms after the cancel",
                    p.name,
                    ms(c),
                    ms(l)
                ));
            }
        }
        self.retiring.retain(|p| !p.is_finished());
    }

    /// Live mode: notes each change of the fields, re-plans [`DEBOUNCE`] after the last one (a
    /// running plan is cancelled by the new one), and keeps each live plan's change-to-end time.
    fn poll_live(&mut self, now: Instant) {
        if let (Some(at), Some(p)) = (self.plan_changed_at, self.plan.as_ref()) {
            let end = p.shared.lock().finished_at;
            if let Some(end) = end {
                self.live_latencies.push(end.saturating_duration_since(at));
                self.plan_changed_at = None;
            }
        }
        if self.last_seen.as_ref() != Some(&self.fields) {
            self.last_seen = Some(self.fields.clone());
            self.changed_at = Some(now);
        }
        let stale = self.planned.as_ref() != Some(&self.fields);
        let Some(at) = self.changed_at.filter(|_| self.live && stale) else { return };
        if now.saturating_duration_since(at) < DEBOUNCE {
            self.ctx.request_repaint_after(DEBOUNCE);
        } else if self.fields.check().is_ok() {
            let _ = self.start_plan();
        }
    }
}

#[cfg(test)]
mod tests;
