//! The explorer's controller, without UI or viewer: the request being edited ([`Fields`]), the
//! plan lifecycle (start, stop, the plans being cancelled), live mode (re-plan [`DEBOUNCE`] after
//! the last change), the history of kept plans bounded by `max_plans` (a click restores a plan's
//! fields), plan files (open, save), the command line and Python call of the fields, the export
//! of the last plan, the sweep tab's sweep, and clicks → target.
//! The window ([`crate::app`]) hosts the viewer and draws the panels ([`crate::panels`]); it
//! feeds the controller the clicks and carries out what [`Controller::poll`] returns (the
//! recordings to close).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use endoplan::cli::plan_file;
use endoplan_core::config::{Defaults, Request};
use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::parking_lot::Mutex;

use crate::fields::command::{command_line, python_call};
use crate::fields::{Checked, FieldErrors, Fields};
use crate::preview::{preview_request, Preview, PreviewShared, PREVIEW_RTOL};
use crate::reference::Reference;
use crate::sink::Sender;
use crate::sweep_tab::{PinnedSweep, Sweep, SweepFields};
use crate::worker::{Plan, PlanSpec, Row};

pub mod history;
pub mod presets;

use history::{History, Kept, Recent};
use presets::Preset;

/// Live mode waits this long after the last change before it re-plans.
pub const DEBOUNCE: Duration = Duration::from_millis(150);

/// The notes [`Controller::notes`] keeps, at least (at most twice as many; the panel shows 4).
pub const NOTES_KEPT: usize = 100;
/// The live latencies [`Controller::live_latencies`] keeps, at least (at most twice as many).
pub const LATENCIES_KEPT: usize = 100;

/// A click in a view, as the viewer reported it.
#[derive(Debug, Clone, PartialEq)]
pub struct Pick {
    /// The entity clicked, or the view ("view: NAME") when nothing was hit.
    pub what: String,
    /// The clicked point in the view's space, when the click hit geometry.
    pub position: Option<[f32; 3]>,
}

/// The plans, the fields being edited, live mode, the history and the sweep.
pub struct Controller {
    tx: Sender,
    ctx: egui::Context,
    /// Log a pickable ground plane with every plan.
    pick_plane: bool,
    /// The fields as typed.
    pub fields: Fields,
    /// The current (running or last) plan.
    pub plan: Option<Plan>,
    retiring: Vec<Plan>,
    history: History,
    /// Notes shown in the panel (dropped plans, cancel latencies, files written), the newest
    /// [`NOTES_KEPT`] at least (trimmed every frame).
    pub notes: Vec<String>,
    /// Re-plan when a click sets the target.
    pub replan_on_pick: bool,
    /// Live mode: re-plan when the fields change.
    pub live: bool,
    /// Live mode: time from a change of the fields to its plan's end, one per finished plan (the
    /// newest [`LATENCIES_KEPT`] at least).
    pub live_latencies: Vec<Duration>,
    /// The preset last applied (its expected outcome is shown beside the live result).
    pub preset: Option<Preset>,
    /// The sweep tab's fields.
    pub sweep_fields: SweepFields,
    /// The sweep tab's last sweep.
    pub sweep: Option<Sweep>,
    /// The sweeps' recordings kept in the viewer (at most `max_plans`; the oldest are closed).
    sweeps: Recent,
    /// The pinned plan, shown beside every later plan of its system.
    pinned: Option<Arc<Reference>>,
    /// The pinned sweep, whose maps are shown beside every later sweep's.
    pinned_sweep: Option<Arc<PinnedSweep>>,
    /// The previews of the drag under way (until the next full plan).
    preview: Option<Preview>,
    /// The previews of ended drags, until their recordings can be closed.
    ended_previews: Vec<Preview>,
    /// The RTOL of the previews' adaptive θ-step.
    pub preview_rtol: f64,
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
    pub fn new(tx: Sender, ctx: egui::Context, fields: Fields, live: bool, pick_plane: bool, max_plans: usize) -> Self {
        Self {
            tx,
            ctx,
            pick_plane,
            fields,
            plan: None,
            retiring: Vec::new(),
            history: History::new(max_plans),
            notes: Vec::new(),
            replan_on_pick: true,
            live,
            live_latencies: Vec::new(),
            preset: None,
            sweep_fields: SweepFields::default(),
            sweep: None,
            sweeps: Recent::new(max_plans),
            pinned: None,
            pinned_sweep: None,
            preview: None,
            ended_previews: Vec::new(),
            preview_rtol: PREVIEW_RTOL,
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

    /// Whether no plan or preview runs and none is still being cancelled.
    pub fn is_idle(&self) -> bool {
        let previewing =
            self.preview.iter().any(Preview::is_busy) || self.ended_previews.iter().any(Preview::is_running);
        !self.is_planning() && self.retiring.is_empty() && !previewing
    }

    /// The results table: the drag's last preview's while one is shown, else the current plan's.
    pub fn rows(&self) -> Vec<Row> {
        let preview = self.preview.as_ref().map(|p| p.shared.lock().rows.clone()).filter(|r| !r.is_empty());
        preview.unwrap_or_else(|| self.plan.as_ref().map(|p| p.shared.lock().rows.clone()).unwrap_or_default())
    }

    /// Previews the fields (a drag on the target pad): the adaptive θ-step at [`Self::preview_rtol`],
    /// only the final paths and the table logged, into the drag's preview recording, one preview
    /// at a time ([`Preview::request`]); cancels a running plan. The next full plan ends the drag.
    pub fn preview(&mut self) -> Result<(), FieldErrors> {
        let Checked { request, .. } = self.fields.check()?;
        self.stop();
        let name = format!("preview · {} · {}", request.system, request.algorithm.to_string().replace(',', ", "));
        let request = preview_request(&request, self.preview_rtol);
        let reference = self.pinned.clone();
        let (tx, ctx) = (&self.tx, &self.ctx);
        let preview = self.preview.get_or_insert_with(|| Preview::new(tx.clone(), ctx.clone()));
        preview.request(request, name, reference);
        Ok(())
    }

    /// The drag's previews (counts, times, table), while a drag is under way.
    pub fn preview_shared(&self) -> Option<Arc<Mutex<PreviewShared>>> {
        self.preview.as_ref().map(|p| p.shared.clone())
    }

    /// The drag's preview recording, once it exists.
    pub fn preview_store_id(&self) -> Option<StoreId> {
        self.preview.as_ref().and_then(Preview::store_id)
    }

    /// The current plan's recording, once it exists.
    pub fn store_id(&self) -> Option<StoreId> {
        self.plan.as_ref().and_then(|p| p.shared.lock().store_id.clone())
    }

    /// The kept plans, oldest first (at most `max_plans`).
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Starts a plan of the fields (cancelling a running one); the fields' errors otherwise.
    pub fn start_plan(&mut self) -> Result<(), FieldErrors> {
        let Checked { request, record_every, name } = self.fields.check()?;
        self.stop();
        if let Some(mut p) = self.preview.take() {
            p.cancel_running();
            self.ended_previews.push(p);
        }
        if let Some(old) = self.plan.take() {
            self.retiring.push(old);
        }
        let reference = self.pinned.clone().filter(|r| r.system == request.system);
        if let (Some(r), None) = (&self.pinned, &reference) {
            self.notes.push(format!("the pinned plan is of the {} system: not shown with this one", r.system));
        }
        let spec = PlanSpec { request, record_every, name, pick_plane: self.pick_plane, reference };
        self.plan = Some(Plan::start(spec, self.tx.clone(), self.ctx.clone()));
        self.planned = Some(self.fields.clone());
        self.plan_changed_at = if self.live { self.changed_at } else { None };
        Ok(())
    }

    /// Pins the results table's plan, once it has ended, as the reference of every later plan
    /// (its final paths as ghosts in their 3D views, its ‖e‖ and margin in their plots).
    pub fn pin(&mut self) -> Result<(), String> {
        let plan = self.plan.as_ref().ok_or("no plan to pin yet")?;
        let export = plan.shared.lock().export.clone().ok_or("the plan has not finished: nothing to pin yet")?;
        let reference = Reference::of(&plan.name, &plan.request, &export);
        self.notes.push(format!("pinned {} as the reference of the next plans", reference.name));
        self.pinned = Some(Arc::new(reference));
        Ok(())
    }

    /// Unpins the reference: later plans show only themselves.
    pub fn unpin(&mut self) {
        if let Some(r) = self.pinned.take() {
            self.notes.push(format!("unpinned {}", r.name));
        }
    }

    /// The pinned plan, if any.
    pub fn pinned(&self) -> Option<&Reference> {
        self.pinned.as_deref()
    }

    /// Cancels the running plan (it stops after its current iteration; never waits).
    pub fn stop(&mut self) {
        if let Some(p) = self.plan.as_mut() {
            p.cancel();
        }
    }

    /// Puts the fields of the `i`-th kept plan (oldest first) back into the panel; its recording.
    pub fn restore(&mut self, i: usize) -> Option<StoreId> {
        let kept = self.history.get(i)?.clone();
        self.fields = kept.fields;
        Some(kept.store_id)
    }

    /// Applies `preset`: its fields (the system's defaults for the rest), and its expectation.
    pub fn apply_preset(&mut self, preset: Preset) {
        self.fields = preset.fields();
        self.preset = Some(preset);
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

    /// Moves the target's first two coordinates (x, y) by (dx, dy), as the arrow keys do: x ← x +
    /// dx, y ← y + dy, written to 3 decimals; a coordinate that is not a number is left as typed.
    pub fn nudge_target(&mut self, dx: f64, dy: f64) {
        if self.fields.target.len() < 2 {
            return;
        }
        for (text, d) in self.fields.target.iter_mut().zip([dx, dy]) {
            if let (Ok(v), true) = (text.trim().parse::<f64>(), d != 0.0) {
                *text = format!("{:.3}", v + d);
            }
        }
    }

    /// Opens `target` as a single plan (a sweep map's problem).
    pub fn open_target(&mut self, target: &[f64]) {
        self.fields.target = target.iter().map(|v| format!("{v}")).collect();
        let _ = self.start_plan();
    }

    /// Reads the plan file `path` (a plan document, or the plan a `--json` document or an .rrd
    /// recording carries, as `endoplan --plan` reads it) into the fields; the CLI's one-line
    /// error otherwise (the fields are left as they were).
    pub fn open_plan(&mut self, path: &Path) -> Result<(), String> {
        let plan = plan_file::read(path).map_err(|e| e.to_string())?;
        let mut request = Request::default();
        plan.apply_to_request(&mut request).map_err(|e| format!("--plan {}: {e}", path.display()))?;
        let mut fields = Fields::from_request(&request, Defaults::RECORD_EVERY);
        fields.record_every = self.fields.record_every.clone();
        self.fields = fields;
        self.notes.push(format!("opened the plan {}", path.display()));
        Ok(())
    }

    /// Writes the fields' plan to `path` as a plan document (`endoplan --plan FILE` runs it),
    /// atomically; the fields' first error or the CLI's one-line error otherwise.
    pub fn save_plan(&mut self, path: &Path) -> Result<(), String> {
        let checked = self.fields.check().map_err(first_error)?;
        let plan = endoplan_core::plan::Plan::of_request(&checked.request);
        plan_file::write(path, &plan).map_err(|e| e.to_string())?;
        self.notes.push(format!("saved the plan to {}", path.display()));
        Ok(())
    }

    /// The `endoplan …` line and the Python call that reproduce the fields' plan.
    pub fn commands(&self) -> Result<(String, String), String> {
        let checked = self.fields.check().map_err(first_error)?;
        Ok((command_line(&checked.request, checked.record_every), python_call(&checked.request)))
    }

    /// Writes the last plan (the results table's, once ended) to `stem`.json (the CLI's JSON
    /// document with each run's final path and per-iteration ‖e‖ and margin), `stem`.path.csv
    /// and `stem`.iterations.csv; the files written, or why not.
    pub fn export(&mut self, stem: &Path) -> Result<Vec<PathBuf>, String> {
        let plan = self.plan.as_ref().ok_or("no plan to export yet")?;
        let export = plan.shared.lock().export.clone().ok_or("the plan has not finished: nothing to export yet")?;
        let written = export.write(stem).map_err(|e| e.to_string())?;
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        self.notes.push(format!("exported {}", names.join(", ")));
        Ok(written)
    }

    /// Starts the sweep tab's sweep of the plan tab's problem (stopping a running one).
    pub fn start_sweep(&mut self) -> Result<(), String> {
        let base = self.fields.check().map_err(|_| "fix the plan tab's red fields first".to_string())?;
        let request = self.sweep_fields.request(&base.request)?;
        self.stop_sweep();
        let what = [self.sweep_fields.grid.trim(), self.sweep_fields.random.trim()]
            .iter()
            .zip(["grid", "random"])
            .filter(|(v, _)| !v.is_empty())
            .map(|(v, k)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(" + ");
        let runs = base.request.algorithm.to_string().replace(',', ", ");
        let name = format!("sweep · {} · {what} · {runs}", base.request.system);
        let pinned = self.pinned_sweep.clone();
        self.sweep = Some(Sweep::start(request, name, (self.tx.clone(), self.ctx.clone()), pinned));
        Ok(())
    }

    /// Pins the last sweep, once solved: its maps are shown beside every later sweep's.
    pub fn pin_sweep(&mut self) -> Result<(), String> {
        let sweep = self.sweep.as_ref().ok_or("no sweep to pin yet")?;
        let results = sweep.shared.lock().results.clone().ok_or("the sweep has not finished: nothing to pin yet")?;
        self.notes.push(format!("pinned {} beside the next sweeps", sweep.name));
        self.pinned_sweep = Some(Arc::new(PinnedSweep { name: sweep.name.clone(), results }));
        Ok(())
    }

    /// Unpins the sweep: later sweeps show only their own maps.
    pub fn unpin_sweep(&mut self) {
        if let Some(p) = self.pinned_sweep.take() {
            self.notes.push(format!("unpinned {}", p.name));
        }
    }

    /// The pinned sweep, if any.
    pub fn pinned_sweep(&self) -> Option<&PinnedSweep> {
        self.pinned_sweep.as_deref()
    }

    /// Asks the running sweep to stop (never waits).
    pub fn stop_sweep(&self) {
        if let Some(s) = &self.sweep {
            s.stop();
        }
    }

    /// Whether a sweep is running.
    pub fn is_sweeping(&self) -> bool {
        self.sweep.as_ref().is_some_and(|s| !s.is_finished())
    }

    /// The store id of the last sweep's recording, once it exists.
    pub fn sweep_store_id(&self) -> Option<StoreId> {
        self.sweep.as_ref().and_then(|s| s.shared.lock().store_id.clone())
    }

    /// A click at (x, y) on a sweep map's target marker: opens the problem there as a single
    /// plan; whether there was one.
    pub fn open_sweep_target(&mut self, x: f64, y: f64) -> bool {
        let Some(t) = self.sweep.as_ref().and_then(|s| s.target_near(x, y)) else { return false };
        self.open_target(&t);
        true
    }

    /// Per frame at `now`: live re-plans, ended plans, the history's bound (and the sweeps').
    /// Returns the recordings dropped, for the viewer to close.
    pub fn poll(&mut self, now: Instant) -> Vec<StoreId> {
        self.poll_live(now);
        self.reap_retiring();
        if let Some(p) = self.preview.as_mut() {
            p.poll();
        }
        let mut closed = self.reap_previews();
        closed.extend(self.keep_plan());
        if let Some(id) = self.sweep_store_id() {
            closed.extend(self.sweeps.keep(id));
        }
        crate::bounded::trim(&mut self.notes, NOTES_KEPT);
        closed
    }

    /// The recordings of ended drags' previews, once their previews have ended and the plan
    /// that followed has its own recording (which the viewer shows instead).
    fn reap_previews(&mut self) -> Vec<StoreId> {
        if self.store_id().is_none() {
            return Vec::new();
        }
        let (ended, running): (Vec<Preview>, Vec<Preview>) =
            self.ended_previews.drain(..).partition(|p| !p.is_running());
        self.ended_previews = running;
        ended
            .into_iter()
            .filter_map(|mut p| {
                p.reap();
                p.store_id()
            })
            .collect()
    }

    /// Keeps the current plan in the history once its recording exists; the recordings dropped.
    fn keep_plan(&mut self) -> Vec<StoreId> {
        let Some(p) = self.plan.as_mut() else { return Vec::new() };
        p.reap();
        let id = p.shared.lock().store_id.clone().filter(|id| !self.history.contains(id));
        let (Some(store_id), Some(fields)) = (id, self.planned.clone()) else { return Vec::new() };
        let dropped = self.history.push(Kept { store_id, name: p.name.clone(), fields });
        let max = self.history.max();
        for old in &dropped {
            let id = old.store_id.recording_id();
            self.notes.push(format!("dropped the oldest plan (at most {max} are kept): recording {id}"));
        }
        dropped.into_iter().map(|k| k.store_id).collect()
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
                crate::bounded::push(&mut self.live_latencies, end.saturating_duration_since(at), LATENCIES_KEPT);
                self.plan_changed_at = None;
            }
        }
        if self.last_seen.as_ref() != Some(&self.fields) {
            self.last_seen = Some(self.fields.clone());
            self.changed_at = Some(now);
        }
        let stale = self.planned.as_ref() != Some(&self.fields);
        // A drag on the pad previews; its release plans.
        let dragging = self.preview.is_some();
        let Some(at) = self.changed_at.filter(|_| self.live && stale && !dragging) else { return };
        if now.saturating_duration_since(at) < DEBOUNCE {
            self.ctx.request_repaint_after(DEBOUNCE);
        } else if self.fields.check().is_ok() {
            let _ = self.start_plan();
        }
    }
}

/// The first of the fields' errors (the one a one-line message shows).
fn first_error(errors: FieldErrors) -> String {
    errors.into_values().next().unwrap_or_else(|| "the fields are not valid".into())
}

#[cfg(test)]
#[path = "controller/tests/pin.rs"]
mod pin_tests;
#[cfg(test)]
mod tests;
