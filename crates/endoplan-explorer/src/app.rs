//! The explorer's eframe app: the control panel on the left, the official Rerun viewer (`App`)
//! in the rest of the window.

use std::cell::RefCell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use rerun::external::re_log_types::StoreId;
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

use crate::controller::Controller;
pub use crate::controller::{Pick, DEBOUNCE};
use crate::fields::{FieldErrors, Fields};
use crate::frame_stats::FrameStats;
pub use crate::panels::Tab;
use crate::panels::{Action, Panel, View};
use crate::worker::{Plan, Row};

/// The clicks [`ExplorerApp::picked`] keeps, at least (at most twice as many).
pub const PICKS_KEPT: usize = 100;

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

/// The explorer's window: the embedded viewer, the controller ([`Controller`]: the fields, the
/// plans, live mode, the history, the sweep), the panels ([`crate::panels`]) and the frame
/// timing.
pub struct ExplorerApp {
    viewer: re_viewer::App,
    _runtime: tokio::runtime::Runtime,
    commands: CommandSender,
    /// The channel the plans' recordings reach the viewer on (its blueprints noted).
    tx: crate::sink::Sender,
    ctx: egui::Context,
    options: ExplorerOptions,
    /// The fields, the plans, live mode and the history.
    pub controller: Controller,
    picks: Rc<RefCell<Vec<Pick>>>,
    /// The clicks reported, the newest [`PICKS_KEPT`] at least.
    pub picked: Vec<Pick>,
    /// Frame times of the UI thread.
    pub stats: FrameStats,
    logic_time: Duration,
    last_frame: Option<Instant>,
    /// The tab shown.
    pub tab: Tab,
    /// One panel per tab, in [`Tab::ALL`]'s order.
    panels: Vec<Box<dyn Panel>>,
}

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
        // Before the viewer's own hook, which takes the arrow keys for its time cursor.
        crate::panels::shortcuts::install(&cc.egui_ctx);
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
        let o = &options;
        let controller =
            Controller::new(tx.clone(), cc.egui_ctx.clone(), o.fields.clone(), o.live, o.pick_plane, o.max_plans);
        Ok(Self {
            viewer,
            _runtime: runtime,
            commands,
            tx,
            ctx: cc.egui_ctx.clone(),
            options,
            controller,
            picks,
            picked: Vec::new(),
            stats: FrameStats::default(),
            logic_time: Duration::ZERO,
            last_frame: None,
            tab: Tab::Plan,
            panels: Tab::ALL.iter().map(|t| t.panel()).collect(),
        })
    }

    /// The embedded viewer.
    pub fn viewer(&self) -> &re_viewer::App {
        &self.viewer
    }

    /// The default blueprints sent to the viewer that it still holds (one per application once
    /// the replaced ones are closed).
    pub fn blueprints(&self) -> usize {
        self.tx.blueprints()
    }

    /// Whether a plan is running.
    pub fn is_planning(&self) -> bool {
        self.controller.is_planning()
    }

    /// The store id of the last sweep's recording, once it exists.
    pub fn sweep_store_id(&self) -> Option<StoreId> {
        self.controller.sweep_store_id()
    }

    /// Whether a sweep is running.
    pub fn is_sweeping(&self) -> bool {
        self.controller.is_sweeping()
    }

    /// Whether a plan has finished and its data has reached the viewer.
    pub fn is_idle_and_ingested(&self) -> bool {
        self.controller.is_idle() && !self.is_sweeping() && self.viewer.msg_receive_set().queue_len() == 0
    }

    /// The results table of the current plan.
    pub fn rows(&self) -> Vec<Row> {
        self.controller.rows()
    }

    /// Starts a plan of the fields (cancelling a running one); the fields' errors otherwise.
    pub fn start_plan(&mut self) -> Result<(), FieldErrors> {
        self.controller.start_plan()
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
        self.controller.stop();
    }

    /// A click in a view: on a sweep map's target marker it opens that problem as a single plan;
    /// elsewhere with a position (the pick plane) it sets the target's x and y (and re-plans).
    fn handle_pick(&mut self, pick: &Pick) {
        let Some([x, y, _]) = pick.position else { return };
        if self.tab == Tab::Sweep && pick.what.ends_with("/targets") {
            if self.controller.open_sweep_target(f64::from(x), f64::from(y)) {
                self.tab = Tab::Plan;
            }
            return;
        }
        self.controller.pick_ground(x, y);
    }

    /// Carries out what a panel asked for; failures become notes in the panel ("error: …").
    pub fn execute(&mut self, action: Action) {
        let c = &mut self.controller;
        let outcome = match action {
            Action::Plan => c.start_plan().map_err(|e| e.into_values().next().unwrap_or_default()),
            Action::Preview => c.preview().map_err(|e| e.into_values().next().unwrap_or_default()),
            Action::OpenPlan(path) => c.open_plan(&path),
            Action::SavePlan(path) => c.save_plan(&path),
            Action::Export(stem) => c.export(&stem).map(|_| ()),
            Action::RunSweep => c.start_sweep(),
            Action::Pin => c.pin(),
            Action::PinSweep => c.pin_sweep(),
            Action::CopyCommands => c.commands().map(|(line, python)| {
                self.ctx.copy_text(format!("{line}\n{python}\n"));
                c.notes.push("copied the command line and the Python call".into());
            }),
            other => {
                self.execute_infallible(other);
                Ok(())
            }
        };
        if let Err(e) = outcome {
            self.controller.notes.push(format!("error: {e}"));
        }
    }

    /// The actions that cannot fail.
    fn execute_infallible(&mut self, action: Action) {
        let c = &mut self.controller;
        match action {
            Action::Stop => c.stop(),
            Action::StopSweep => c.stop_sweep(),
            Action::Unpin => c.unpin(),
            Action::UnpinSweep => c.unpin_sweep(),
            Action::Reset => c.fields = Fields::default(),
            Action::Preset(p) => c.apply_preset(p),
            Action::SaveRecording(id) => self.save_plan(id),
            Action::Restore(i) => {
                if let Some(id) = c.restore(i) {
                    self.show_plan(&id);
                }
            }
            Action::Plan
            | Action::Preview
            | Action::OpenPlan(_)
            | Action::SavePlan(_)
            | Action::Export(_)
            | Action::RunSweep
            | Action::Pin
            | Action::PinSweep
            | Action::CopyCommands => {}
        }
    }

    /// Per frame: picks from the viewer, then the controller's poll; the recordings it drops
    /// from the history are closed in the viewer, and so are the blueprints newer plans'
    /// replaced, once the viewer has taken every message sent ([`crate::sink`]).
    fn poll(&mut self) {
        let picks: Vec<Pick> = self.picks.borrow_mut().drain(..).collect();
        for pick in picks {
            self.handle_pick(&pick);
            crate::bounded::push(&mut self.picked, pick, PICKS_KEPT);
        }
        let mut closed = self.controller.poll(Instant::now());
        if self.viewer.msg_receive_set().queue_len() == 0 {
            closed.extend(self.tx.take_superseded());
        }
        for old in closed {
            self.commands
                .send_system(SystemCommand::CloseRecordingOrTable(RecordingOrTable::Recording { store_id: old }));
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
        let end = self.controller.plan.as_ref().and_then(|p| p.shared.lock().finished_at);
        if end.is_some_and(|e| e.elapsed() > Duration::from_secs(2)) {
            let (planning, idle) = self.stats.summaries();
            let show = |s: Option<crate::frame_stats::Summary>| s.map_or("none".to_string(), |s| s.to_string());
            eprintln!("plan: {:?}", self.controller.plan.as_ref().and_then(Plan::duration));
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
            self.stats.interval((t0 - last).as_secs_f64() * 1e3);
        }
        let planning = self.is_planning();
        self.poll();
        let mut actions = Vec::new();
        let panel = egui::Panel::left("endoplan_panel").default_size(360.0).resizable(false).show(ui, |ui| {
            self.panel_ui(ui, &mut actions);
        });
        let keys_on = (self.tab == Tab::Plan).then_some(panel.response.rect);
        crate::panels::shortcuts::set_panel_rect(ui.ctx(), keys_on);
        for action in actions {
            self.execute(action);
        }
        self.stats.own(t0.elapsed().as_secs_f64() * 1e3);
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

impl ExplorerApp {
    /// The control panel: the title, the tabs' buttons, the shown tab's panel.
    fn panel_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        ui.add_space(6.0);
        ui.heading("endoplan explorer");
        ui.horizontal(|ui| {
            for &t in Tab::ALL {
                ui.selectable_value(&mut self.tab, t, t.title());
            }
        });
        let shown = self.viewer.active_recording_id().cloned();
        let view = View { stats: &self.stats, last_pick: self.picked.last(), shown: shown.as_ref() };
        let i = Tab::ALL.iter().position(|t| *t == self.tab).unwrap_or(0);
        if let Some(panel) = self.panels.get_mut(i) {
            panel.ui(ui, &mut self.controller, &view, actions);
        }
    }
}
