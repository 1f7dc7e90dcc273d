//! The explorer's eframe app: the control panel on the left, the official Rerun viewer (`App`)
//! in the rest of the window.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use std::time::{Duration, Instant};

use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::re_log_channel::LogSender;
use rerun::external::re_viewer::external::re_ui::{
    RecordingCommand, RecordingCommandKind, RecordingCommandSender as _,
};
use rerun::external::re_viewer::external::re_viewer_context::{RecordingOrTable, Route};
use rerun::external::re_viewer::external::{eframe, egui};
use rerun::external::re_viewer::{
    self, AppEnvironment, AsyncRuntimeHandle, CommandSender, MainThreadToken, SelectionChangeItem, StartupOptions,
    SystemCommand, SystemCommandSender as _, ViewerEvent, ViewerEventKind,
};
use rerun::external::tokio;

use crate::fields::{Checked, FieldErrors, Fields};
use crate::frame_stats::FrameStats;
use crate::sweep_tab::{Sweep, SweepFields};
use crate::worker::{Plan, PlanSpec, Row};

/// How the explorer starts.
#[derive(Debug, Clone)]
pub struct ExplorerOptions {
    /// The panel's first values.
    pub fields: Fields,
    /// Log a pickable ground plane with every plan (false shows what a click on empty ground gives).
    pub pick_plane: bool,
    /// Most plans kept in the viewer; the oldest are closed.
    pub max_plans: usize,
    /// Close the window 2 s after the first plan has finished, printing the frame times.
    pub quit_after_plan: bool,
    /// Print every frame's logic and ui time on stderr.
    pub frame_log: bool,
    /// Re-plan on every change of the fields (debounced), cancelling the stale plan.
    pub live: bool,
}

impl Default for ExplorerOptions {
    fn default() -> Self {
        Self {
            fields: Fields::default(),
            pick_plane: true,
            max_plans: 20,
            quit_after_plan: false,
            frame_log: false,
            live: false,
        }
    }
}

/// The panel's tabs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tab {
    /// One plan of the fields.
    Plan,
    /// A small sweep of the fields' problem.
    Sweep,
}

/// A click in a view, as the viewer reported it.
#[derive(Debug, Clone, PartialEq)]
pub struct Pick {
    /// The entity clicked, or the view ("view: NAME") when nothing was hit.
    pub what: String,
    /// The clicked point in the view's space, when the click hit geometry.
    pub position: Option<[f32; 3]>,
}

/// The explorer: panel state, plans, and the embedded viewer.
pub struct ExplorerApp {
    viewer: re_viewer::App,
    _runtime: tokio::runtime::Runtime,
    tx: LogSender,
    commands: CommandSender,
    ctx: egui::Context,
    options: ExplorerOptions,
    /// The fields as typed.
    pub fields: Fields,
    /// The current (running or last) plan.
    pub plan: Option<Plan>,
    retiring: Vec<Plan>,
    history: VecDeque<Option<StoreId>>,
    picks: Rc<RefCell<Vec<Pick>>>,
    /// Every click reported so far.
    pub picked: Vec<Pick>,
    /// Re-plan when a click sets the target.
    pub replan_on_pick: bool,
    /// Frame times of the UI thread.
    pub stats: FrameStats,
    /// Notes shown in the panel (dropped plans, cancel latencies).
    pub notes: Vec<String>,
    logic_time: Duration,
    last_frame: Option<Instant>,
    /// Live mode: re-plan when the fields change.
    pub live: bool,
    /// The tab shown.
    pub tab: Tab,
    /// The sweep tab's fields.
    pub sweep_fields: SweepFields,
    /// The sweep tab's last sweep.
    pub sweep: Option<Sweep>,
    /// The fields of the last plan started (live mode compares with them).
    planned: Option<Fields>,
    /// The fields as last seen by `poll` (a difference is a change).
    last_seen: Option<Fields>,
    /// When the fields last changed (live mode waits [`DEBOUNCE`] after it).
    changed_at: Option<Instant>,
    /// Live mode: time from a change of the fields to its plan's end, one per finished plan.
    pub live_latencies: Vec<Duration>,
    /// The change time of the plan in `plan`, when live mode started it.
    plan_changed_at: Option<Instant>,
}

/// Live mode waits this long after the last change before it re-plans.
pub const DEBOUNCE: Duration = Duration::from_millis(150);

impl ExplorerApp {
    /// Creates the explorer in `cc` (after `re_viewer::customize_eframe_and_setup_renderer`).
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        token: MainThreadToken,
        options: ExplorerOptions,
    ) -> std::io::Result<Self> {
        let runtime = tokio::runtime::Runtime::new()?;
        let picks = Rc::new(RefCell::new(Vec::new()));
        let startup = StartupOptions {
            hide_welcome_screen: true,
            persist_state: false,
            on_event: Some(Rc::new({
                let picks = picks.clone();
                move |event: ViewerEvent| on_event(&picks, event)
            })),
            ..Default::default()
        };
        let (commands, command_rx) = re_viewer::command_channel();
        let mut viewer = re_viewer::App::with_commands(
            token,
            re_viewer::build_info(),
            AppEnvironment::Custom("endoplan explorer".into()),
            startup,
            cc,
            None,
            AsyncRuntimeHandle::new_native(runtime.handle().clone()),
            re_viewer::register_text_log_receiver(),
            (commands.clone(), command_rx),
        );
        let (tx, rx) = crate::sink::channel();
        viewer.add_log_receiver(rx);
        let live = options.live;
        Ok(Self {
            viewer,
            _runtime: runtime,
            tx,
            commands,
            ctx: cc.egui_ctx.clone(),
            fields: options.fields.clone(),
            options,
            plan: None,
            retiring: Vec::new(),
            history: VecDeque::new(),
            picks,
            picked: Vec::new(),
            replan_on_pick: true,
            stats: FrameStats::default(),
            notes: Vec::new(),
            logic_time: Duration::ZERO,
            last_frame: None,
            live,
            tab: Tab::Plan,
            sweep_fields: SweepFields::default(),
            sweep: None,
            planned: None,
            last_seen: None,
            changed_at: None,
            live_latencies: Vec::new(),
            plan_changed_at: None,
        })
    }

    /// The embedded viewer.
    pub fn viewer(&self) -> &re_viewer::App {
        &self.viewer
    }

    /// Whether a plan is running.
    pub fn is_planning(&self) -> bool {
        self.plan.as_ref().is_some_and(|p| !p.is_finished())
    }

    /// The store id of the last sweep's recording, once it exists.
    pub fn sweep_store_id(&self) -> Option<StoreId> {
        self.sweep.as_ref().and_then(|s| s.shared.lock().store_id.clone())
    }

    /// Whether a sweep is running.
    pub fn is_sweeping(&self) -> bool {
        self.sweep.as_ref().is_some_and(|s| !s.is_finished())
    }

    /// Whether a plan has finished and its data has reached the viewer.
    pub fn is_idle_and_ingested(&self) -> bool {
        !self.is_planning()
            && !self.is_sweeping()
            && self.retiring.is_empty()
            && self.viewer.msg_receive_set().queue_len() == 0
    }

    /// The results table of the current plan.
    pub fn rows(&self) -> Vec<Row> {
        self.plan.as_ref().map(|p| p.shared.lock().rows.clone()).unwrap_or_default()
    }

    /// Starts a plan of the fields (cancelling a running one); the fields' errors otherwise.
    pub fn start_plan(&mut self) -> Result<(), FieldErrors> {
        let Checked { request, record_every, name } = self.fields.check()?;
        self.stop();
        if let Some(old) = self.plan.take() {
            self.retiring.push(old);
        }
        let spec = PlanSpec { request, record_every, name, pick_plane: self.options.pick_plane };
        self.plan = Some(Plan::start(spec, self.tx.clone(), self.ctx.clone()));
        self.planned = Some(self.fields.clone());
        self.plan_changed_at = if self.live { self.changed_at } else { None };
        Ok(())
    }

    /// Shows an earlier plan's recording in the viewer.
    pub fn show_plan(&self, store_id: &StoreId) {
        self.commands.send_system(SystemCommand::SetRoute(Route::LocalRecording { recording_id: store_id.clone() }));
    }

    /// Queues a click as the viewer reports one (handled on the next frame, like a real click).
    pub fn push_pick(&self, pick: Pick) {
        self.picks.borrow_mut().push(pick);
    }

    /// Opens the viewer's save dialog for the recording `store_id` (an .rrd file).
    pub fn save_plan(&self, store_id: StoreId) {
        self.commands
            .send_recording_command(RecordingCommand { recording_id: store_id, kind: RecordingCommandKind::Save });
    }

    /// Cancels the running plan (it stops after its current iteration; never waits).
    pub fn stop(&mut self) {
        if let Some(p) = self.plan.as_mut() {
            p.cancel();
        }
    }

    /// A click in a view: on a sweep map's target marker it opens that problem as a single plan;
    /// elsewhere with a position (the pick plane) it sets the target's x and y (and re-plans).
    fn handle_pick(&mut self, pick: &Pick) {
        let Some([x, y, _]) = pick.position else { return };
        if self.fields.target.len() < 2 {
            return;
        }
        let in_sweep = self.tab == Tab::Sweep && pick.what.ends_with("/targets");
        if in_sweep {
            let Some(t) = self.sweep.as_ref().and_then(|s| s.target_near(f64::from(x), f64::from(y))) else { return };
            self.fields.target = t.iter().map(|v| format!("{v}")).collect();
            self.tab = Tab::Plan;
            let _ = self.start_plan();
            return;
        }
        self.fields.target[0] = format!("{x:.3}");
        self.fields.target[1] = format!("{y:.3}");
        if self.replan_on_pick {
            let _ = self.start_plan();
        }
    }

    /// Starts the sweep tab's sweep of the plan tab's problem (stopping a running one).
    pub fn start_sweep(&mut self) -> Result<(), String> {
        let base = self.fields.check().map_err(|_| "fix the plan tab's red fields first".to_string())?;
        let request = self.sweep_fields.request(&base.request)?;
        if let Some(old) = &self.sweep {
            old.stop();
        }
        let what = [self.sweep_fields.grid.trim(), self.sweep_fields.random.trim()]
            .iter()
            .zip(["grid", "random"])
            .filter(|(v, _)| !v.is_empty())
            .map(|(v, k)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(" + ");
        let runs = base.request.algorithm.to_string().replace(',', ", ");
        let name = format!("sweep · {} · {what} · {runs}", base.request.system);
        self.sweep = Some(Sweep::start(request, name, self.tx.clone(), self.ctx.clone()));
        Ok(())
    }

    /// Per frame: picks from the viewer, live re-plans, ended plans, the bound on kept recordings.
    fn poll(&mut self) {
        self.poll_live();
        let picks: Vec<Pick> = self.picks.borrow_mut().drain(..).collect();
        for pick in picks {
            self.handle_pick(&pick);
            self.picked.push(pick);
        }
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
        if let Some(p) = self.plan.as_mut() {
            p.reap();
            let id = p.shared.lock().store_id.clone();
            if id.is_some() && !self.history.contains(&id) {
                self.history.push_back(id);
            }
        }
        while self.history.len() > self.options.max_plans {
            if let Some(Some(old)) = self.history.pop_front() {
                self.commands.send_system(SystemCommand::CloseRecordingOrTable(RecordingOrTable::Recording {
                    store_id: old.clone(),
                }));
                self.notes.push(format!(
                    "dropped the oldest plan (at most {} are kept): recording {}",
                    self.options.max_plans,
                    old.recording_id()
                ));
            }
        }
    }
}

impl ExplorerApp {
    /// Live mode: notes each change of the fields, re-plans [`DEBOUNCE`] after the last one (a
    /// running plan is cancelled by the new one), and keeps each live plan's change-to-end time.
    fn poll_live(&mut self) {
        if let (Some(at), Some(p)) = (self.plan_changed_at, self.plan.as_ref()) {
            let end = p.shared.lock().finished_at;
            if let Some(end) = end {
                self.live_latencies.push(end.saturating_duration_since(at));
                self.plan_changed_at = None;
            }
        }
        let now = Instant::now();
        if self.last_seen.as_ref() != Some(&self.fields) {
            self.last_seen = Some(self.fields.clone());
            self.changed_at = Some(now);
        }
        let stale = self.planned.as_ref() != Some(&self.fields);
        let Some(at) = self.changed_at.filter(|_| self.live && stale) else { return };
        if now.duration_since(at) < DEBOUNCE {
            self.ctx.request_repaint_after(DEBOUNCE);
        } else if self.fields.check().is_ok() {
            let _ = self.start_plan();
        }
    }
}

impl ExplorerApp {
    /// With `quit_after_plan`: prints the frame times and closes the window 2 s after the plan.
    fn maybe_quit(&mut self, ctx: &egui::Context) {
        if !self.options.quit_after_plan {
            return;
        }
        ctx.request_repaint();
        let end = self.plan.as_ref().and_then(|p| p.shared.lock().finished_at);
        if end.is_some_and(|e| e.elapsed() > Duration::from_secs(2)) {
            let (planning, idle) = self.stats.summaries();
            let show = |s: Option<crate::frame_stats::Summary>| s.map_or("none".to_string(), |s| s.to_string());
            eprintln!("plan: {:?}", self.plan.as_ref().and_then(Plan::duration));
            eprintln!("UI frame (logic+ui) while planning: {}", show(planning));
            eprintln!("UI frame (logic+ui) idle: {}", show(idle));
            eprintln!("frame interval (all frames): {}", show(crate::frame_stats::summary(&self.stats.intervals)));
            self.options.quit_after_plan = false;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

/// The viewer's event callback: keeps every clicked item with its position.
fn on_event(picks: &Rc<RefCell<Vec<Pick>>>, event: ViewerEvent) {
    let ViewerEventKind::SelectionChange { items } = event.kind else { return };
    for item in items {
        let pick = match item {
            SelectionChangeItem::Entity { entity_path, position, .. } => {
                Pick { what: entity_path.to_string(), position: position.map(|p| p.to_array()) }
            }
            SelectionChangeItem::View { view_name, .. } => Pick { what: format!("view: {view_name}"), position: None },
            SelectionChangeItem::Container { container_name, .. } => {
                Pick { what: format!("container: {container_name}"), position: None }
            }
        };
        picks.borrow_mut().push(pick);
    }
}

impl eframe::App for ExplorerApp {
    fn logic(&mut self, ctx: &egui::Context, frame: &mut eframe::Frame) {
        let t0 = Instant::now();
        self.viewer.logic(ctx, frame);
        self.logic_time = t0.elapsed();
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let t0 = Instant::now();
        if let Some(last) = self.last_frame.replace(t0) {
            self.stats.intervals.push((t0 - last).as_secs_f64() * 1e3);
        }
        let planning = self.is_planning();
        self.poll();
        egui::Panel::left("endoplan_panel").default_size(360.0).resizable(false).show(ui, |ui| {
            crate::app::panel_ui(self, ui);
        });
        self.stats.own.push(t0.elapsed().as_secs_f64() * 1e3);
        self.viewer.ui(ui, frame);
        self.stats.record(self.logic_time + t0.elapsed(), planning);
        if self.options.frame_log {
            let queued = self.viewer.msg_receive_set().queue_len();
            eprintln!(
                "frame {}: logic {:.1} ms, ui {:.1} ms, planning {planning}, queued {queued}",
                self.stats.planning.len() + self.stats.idle.len(),
                self.logic_time.as_secs_f64() * 1e3,
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
        if self.is_planning() || self.is_sweeping() {
            ui.ctx().request_repaint();
        }
        self.maybe_quit(ui.ctx());
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.viewer.save(storage);
    }
}

pub mod panel_view;
pub use panel_view::panel_ui;
