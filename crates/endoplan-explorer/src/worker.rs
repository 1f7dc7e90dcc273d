//! A plan on a worker thread: the session of the request, recorded into a new recording that
//! streams into the embedded viewer, with a live results table and a cancel flag the recorder
//! turns into `ControlFlow::Break` after the current iteration.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use endoplan::cli::plan_file;
use endoplan::output::presentation::{self, Presentation, Visit};
use endoplan::output::recording::{blueprint, view_props, RerunRecorder};
use endoplan_core::config::{Config, RecordEvery, Request};
use endoplan_core::method::planner::{IterationRecord, Run, RunSpec};
use endoplan_core::model::{ControlSystem, SpeedHooks};
use endoplan_core::report::status_word;
use endoplan_core::session::{self, Recorder};
use rerun::external::re_log_types::{ApplicationId, StoreId};
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::parking_lot::Mutex;
use rerun::{Color, Mesh3D, RecordingStream, RecordingStreamBuilder};

use crate::export::{Export, IterationPoint, Trace};
use crate::reference::Reference;
use crate::sink::{Sender, ViewerSink};

/// What a plan is: the validated request, what its recording keeps, its name.
#[derive(Debug, Clone)]
pub struct PlanSpec {
    /// The request (valid for its system).
    pub request: Request,
    /// `--record-every`.
    pub record_every: RecordEvery,
    /// The recording's name.
    pub name: String,
    /// Log a pickable ground plane under each run's scene (clicks on the ground give a position).
    pub pick_plane: bool,
    /// The pinned plan to show beside this one (of the same system), if any.
    pub reference: Option<Arc<Reference>>,
}

/// The recording's application id: one per system and run set ("endoplan-ball-pinv-dc-guard"),
/// because the viewer keeps one blueprint per application id and each run set has its own
/// layout; plans of the same set share it (and the layout changes made to it in the viewer).
pub fn application_id<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
) -> Result<ApplicationId, String>
where
    S: ControlSystem<N, M, R>,
{
    let keys: Vec<String> = config.runs.iter().map(RunSpec::key).collect();
    let id = format!("endoplan-{}-{}", config.system.info().key, keys.join("-"));
    ApplicationId::try_new(id.clone()).map_err(|e| format!("application id {id}: {e}"))
}

/// One row of the results table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The run's name ("pinv", "dc+guard").
    pub run: String,
    /// "queued", "running", "converged", "not converged", "failed" or "stopped".
    pub status: String,
    /// The iteration (the last one once finished).
    pub iteration: usize,
    /// ‖e‖ of that iteration.
    pub error_norm: f64,
    /// Crossings of the watched set by its path.
    pub crossings: usize,
    /// Smallest margin along its path.
    pub min_margin: Option<f64>,
}

/// What the worker shares with the UI thread.
#[derive(Debug, Default)]
pub struct Shared {
    /// The table, one row per run.
    pub rows: Vec<Row>,
    /// The recording's store id, once the stream exists.
    pub store_id: Option<StoreId>,
    /// Set when the session has returned (the runs are computed; the recording may still be
    /// on its way to the viewer).
    pub computed_at: Option<Instant>,
    /// Set when the worker has sent everything and ended.
    pub finished_at: Option<Instant>,
    /// Why the plan could not run.
    pub error: Option<String>,
    /// The finished plan's document, paths and iterations (for the panel's Export).
    pub export: Option<Export>,
}

/// A running (or finished) plan.
pub struct Plan {
    /// The recording's name.
    pub name: String,
    /// What it plans.
    pub request: Request,
    /// Raised to stop the plan after the current iteration.
    pub cancel: Arc<AtomicBool>,
    /// Rows, store id, end.
    pub shared: Arc<Mutex<Shared>>,
    /// When the plan started.
    pub started: Instant,
    /// When cancelling was asked for.
    pub cancelled_at: Option<Instant>,
    /// The table when cancelling was asked for.
    pub rows_at_cancel: Option<Vec<Row>>,
    thread: Option<JoinHandle<()>>,
}

impl Plan {
    /// Starts `request` on a worker thread, recording into `tx` as a recording named `name`;
    /// `ctx` is asked to repaint after every iteration.
    pub fn start(spec: PlanSpec, tx: Sender, ctx: egui::Context) -> Self {
        let PlanSpec { request, record_every, name, pick_plane, reference } = spec;
        let cancel = Arc::new(AtomicBool::new(false));
        let shared = Arc::new(Mutex::new(Shared::default()));
        let job = Job {
            name: name.clone(),
            tx,
            cancel: cancel.clone(),
            shared: shared.clone(),
            ctx,
            pick_plane,
            record_every,
            reference,
        };
        let planned = request.clone();
        let started = Instant::now();
        let thread = std::thread::Builder::new().name("endoplan-plan".into()).spawn(move || {
            let system = request.system;
            let shared = job.shared.clone();
            let ctx = job.ctx.clone();
            let outcome = presentation::with_system(system, JobFor { job, request });
            let mut s = shared.lock();
            s.error = outcome.err();
            s.finished_at = Some(Instant::now());
            drop(s);
            ctx.request_repaint();
        });
        let thread = match thread {
            Ok(t) => Some(t),
            Err(e) => {
                let mut s = shared.lock();
                s.error = Some(format!("could not start the worker thread: {e}"));
                s.finished_at = Some(Instant::now());
                None
            }
        };
        Self { name, request: planned, cancel, shared, started, cancelled_at: None, rows_at_cancel: None, thread }
    }

    /// Asks the worker to stop after its current iteration (never waits).
    pub fn cancel(&mut self) {
        let s = self.shared.lock();
        if self.cancelled_at.is_none() && s.finished_at.is_none() {
            self.cancelled_at = Some(Instant::now());
            self.rows_at_cancel = Some(s.rows.clone());
        }
        // Raised while the table is locked: the worker is between two table updates.
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether the worker has ended.
    pub fn is_finished(&self) -> bool {
        self.shared.lock().finished_at.is_some()
    }

    /// Time from cancelling to the worker's end, once both happened.
    pub fn cancel_latency(&self) -> Option<Duration> {
        let end = self.shared.lock().finished_at?;
        Some(end.saturating_duration_since(self.cancelled_at?))
    }

    /// Time from cancelling to the end of the computation (the session's return).
    pub fn cancel_compute_latency(&self) -> Option<Duration> {
        let end = self.shared.lock().computed_at?;
        Some(end.saturating_duration_since(self.cancelled_at?))
    }

    /// Time from start to the worker's end, once it ended.
    pub fn duration(&self) -> Option<Duration> {
        Some(self.shared.lock().finished_at?.saturating_duration_since(self.started))
    }

    /// Joins the thread if it has ended (never blocks on a running one).
    pub fn reap(&mut self) {
        if self.is_finished() {
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }
}

struct Job {
    name: String,
    tx: Sender,
    cancel: Arc<AtomicBool>,
    shared: Arc<Mutex<Shared>>,
    ctx: egui::Context,
    pick_plane: bool,
    record_every: RecordEvery,
    reference: Option<Arc<Reference>>,
}

struct JobFor {
    job: Job,
    request: Request,
}

impl Visit for JobFor {
    type Output = Result<(), String>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let Self { job, request } = self;
        let config = request.validate_for(sys).map_err(|e| e.to_string())?;
        let plan = endoplan_core::plan::Plan::of_request(&request);
        let reference = job.reference.as_deref().filter(|r| r.system == request.system);
        let rec = open_stream(&job.name, job.tx.clone(), &config, reference)?;
        {
            let mut s = job.shared.lock();
            s.store_id = rec.store_info().map(|i| i.store_id);
            s.rows = config.runs.iter().map(|r| Row::queued(&r.name)).collect();
        }
        // The recording carries its plan, as the CLI's do (`endoplan --plan saved.rrd`).
        rec.log_static(plan_file::PLAN_ENTITY, &rerun::TextDocument::new(plan.to_toml())).map_err(|e| e.to_string())?;
        if job.pick_plane {
            log_pick_planes(&rec, &config).map_err(|e| e.to_string())?;
        }
        if let Some(r) = reference {
            r.log(&rec, &config.system).map_err(|e| format!("the pinned plan: {e}"))?;
        }
        let mut recorder = RerunRecorder::new(rec.clone(), &config, job.record_every);
        let mut live = Live { inner: &mut recorder, job: &job, cancelled: false, iterations: Vec::new() };
        let outcome = session::run(&config, &mut live);
        let iterations = std::mem::take(&mut live.iterations);
        job.shared.lock().computed_at = Some(Instant::now());
        let export = export_of(&config, &outcome, &plan, iterations);
        job.shared.lock().export = export;
        let error = recorder.into_error();
        // Everything is in the viewer once the channel's flush marker has been processed.
        let flushed = rec.flush_with_timeout(Duration::from_secs(30));
        drop(rec);
        match (error, flushed) {
            (Some(e), _) => Err(format!("the recording may be incomplete: {e}")),
            (None, Err(e)) => Err(format!("the viewer did not take the recording: {e}")),
            (None, Ok(())) => Ok(()),
        }
    }
}

/// The export of a finished plan: the CLI's `--json` document of it (with its `plan`, as
/// `endoplan --json` writes it) and each run's path and iterations.
fn export_of<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
    outcome: &session::Outcome<N, M, R>,
    plan: &endoplan_core::plan::Plan,
    mut iterations: Vec<Vec<IterationPoint>>,
) -> Option<Export>
where
    S: SpeedHooks<N, M, R>,
{
    let mut document = serde_json::to_value(outcome.document(config)).ok()?;
    document.as_object_mut()?.insert("plan".into(), plan_file::json(plan));
    iterations.resize(outcome.runs.len(), Vec::new());
    let traces = outcome.runs.iter().zip(iterations).map(|(r, its)| Trace::of_run(r, its)).collect();
    let info = config.system.info();
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
    Some(Export { document, state: names(info.state), controls: names(info.controls), traces })
}

/// A new recording on the viewer's channel, with the CLI's blueprint (whose views also show the
/// pinned `reference`, if any).
pub(crate) fn open_stream<S, const N: usize, const M: usize, const R: usize>(
    name: &str,
    tx: Sender,
    config: &Config<S, N, M, R>,
    reference: Option<&Reference>,
) -> Result<RecordingStream, String>
where
    S: Presentation<N, M, R> + 'static,
{
    let app_id = application_id(config)?;
    let rec = RecordingStreamBuilder::new(app_id.clone())
        .recording_name(name)
        .set_sinks(vec![Box::new(ViewerSink::new(tx)) as Box<dyn rerun::sink::LogSink>])
        .map_err(|e| e.to_string())?;
    let keys = reference.map(Reference::keys).unwrap_or_default();
    view_props::send(&rec, app_id, &blueprint::default_blueprint_with_reference(config, &keys))?;
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
    Ok(rec)
}

/// A large flat mesh just under each run's ground grid: clicks on empty ground then hit
/// geometry, so the viewer reports the clicked 3D position (it reports none for empty space).
fn log_pick_planes<S, const N: usize, const M: usize, const R: usize>(
    rec: &RecordingStream,
    config: &Config<S, N, M, R>,
) -> Result<(), rerun::RecordingStreamError>
where
    S: ControlSystem<N, M, R>,
{
    let a = config.system.ground_position(&config.problem.q0);
    let b = config.system.target_position(&config.problem.target);
    let (cx, cy) = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]));
    let half = (5.0 * (a[0] - b[0]).abs().max((a[1] - b[1]).abs())).max(10.0);
    let z = -0.002_f32;
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(sx, sy)| [(cx + sx * half) as f32, (cy + sy * half) as f32, z]);
    let plane = Mesh3D::new(corners)
        .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
        .with_albedo_factor(*Color::from_rgb(225, 225, 220));
    for run in &config.runs {
        rec.log_static(format!("/{}/pick_plane", run.key()), &plane)?;
    }
    Ok(())
}

impl Row {
    fn queued(run: &str) -> Self {
        Self {
            run: run.to_string(),
            status: "queued".into(),
            iteration: 0,
            error_norm: f64::NAN,
            crossings: 0,
            min_margin: None,
        }
    }
}

/// Forwards to the Rerun recorder, keeps the table live, and stops on the cancel flag.
struct Live<'a, const N: usize, const M: usize, const R: usize> {
    inner: &'a mut dyn Recorder<N, M, R>,
    job: &'a Job,
    cancelled: bool,
    /// Every iteration of every run (by run index), for the export.
    iterations: Vec<Vec<IterationPoint>>,
}

impl<const N: usize, const M: usize, const R: usize> Live<'_, N, M, R> {
    fn update(&self, index: usize, f: impl FnOnce(&mut Row)) {
        let mut s = self.job.shared.lock();
        if let Some(row) = s.rows.get_mut(index) {
            f(row);
        }
        drop(s);
        self.job.ctx.request_repaint();
    }
}

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for Live<'_, N, M, R> {
    fn iteration(&mut self, index: usize, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        let flow = self.inner.iteration(index, run, record);
        if self.iterations.len() <= index {
            self.iterations.resize(index + 1, Vec::new());
        }
        let point =
            IterationPoint { iteration: record.index, error_norm: record.error_norm, min_margin: record.min_margin };
        self.iterations[index].push(point);
        self.update(index, |row| {
            row.status = "running".into();
            row.iteration = record.index;
            row.error_norm = record.error_norm;
            row.crossings = record.crossings.len();
            row.min_margin = record.min_margin;
        });
        if self.job.cancel.load(Ordering::SeqCst) {
            self.cancelled = true;
            return ControlFlow::Break(());
        }
        flow
    }

    fn check_iteration(&mut self, index: usize) -> ControlFlow<()> {
        if self.job.cancel.load(Ordering::SeqCst) {
            self.cancelled = true;
            return ControlFlow::Break(());
        }
        self.inner.check_iteration(index)
    }

    fn finished(&mut self, index: usize, run: &Run<N, M, R>) {
        self.inner.finished(index, run);
        let cancelled = self.cancelled;
        // The resolution verdict (--check-resolution) as a badge after the status.
        let badge = match &run.resolution {
            Some(r) if r.resolved => " · resolved",
            Some(_) => " · UNRESOLVED",
            None => "",
        };
        self.update(index, |row| {
            row.status = if cancelled { "stopped".into() } else { format!("{}{badge}", status_word(run.status)) };
            row.iteration = run.iterations;
            row.error_norm = run.error_norm;
            row.crossings = run.crossings.len();
            row.min_margin = run.min_margin;
        });
    }
}

#[cfg(test)]
mod tests;
