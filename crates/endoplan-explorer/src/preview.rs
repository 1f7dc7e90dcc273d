//! The drag preview (issue 25.5): while the target is dragged on the pad, each new position is
//! planned on a worker thread with the adaptive θ-step ([`PREVIEW_RTOL`], no resolution check,
//! nothing recorded per iteration), one preview at a time. A position that arrives while a
//! preview runs waits (only the newest is kept) and starts as soon as that preview ends; if the
//! running preview takes longer than its [`Preview::patience`], the newer position cancels it.
//! (Cancelling at every new position shows nothing while the pointer keeps moving: measured in
//! docs/explorer.md, "Preview rate".) A finished preview logs only each run's final path, the
//! target and the summary table, as static data, into one preview recording per drag (its later
//! previews overwrite it), and fills the results table; only the newest preview logs. On release
//! the controller makes the full recording.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use endoplan::output::presentation::{self, Presentation, Visit};
use endoplan::output::recording::{entities, outcome_text, scene::Scene, stream::Stream, summary_markdown};
use endoplan_core::config::{Config, Request};
use endoplan_core::method::planner::{IterationRecord, RunSpec};
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::model::SpeedHooks;
use endoplan_core::report::{status_word, ProblemJson, RunJson};
use endoplan_core::session::{self, Recorder};
use rerun::external::re_log_types::StoreId;
use rerun::external::re_viewer::external::egui;
use rerun::external::re_viewer::external::parking_lot::Mutex;
use rerun::{Color, Points3D, RecordingStream, TextDocument};

use crate::reference::Reference;
use crate::sink::Sender;
use crate::worker::{open_stream, Row};

/// The preview's RTOL of the adaptive θ-step: `--theta-step adaptive:1e-2` (Heun–Euler, the
/// former default; the default is [`endoplan_core::config::Defaults::THETA_RTOL`] = 5e-3): on
/// the paper's problem the preview of pinv+guard took 0.62× the start-to-shown time of the
/// default's, with the same outcome classes (docs/explorer.md, "Preview rate"); the release
/// plans at the fields' own θ-step.
pub const PREVIEW_RTOL: f64 = 1e-2;

/// The preview of `request`: the adaptive θ-step at `rtol` (its pair as `--theta-step
/// adaptive:RTOL` chooses it), no resolution check.
pub fn preview_request(request: &Request, rtol: f64) -> Request {
    Request { theta_step: ThetaStep::adaptive(rtol), check_resolution: false, ..request.clone() }
}

/// What the previews of one drag share with the UI.
#[derive(Debug, Default)]
pub struct PreviewShared {
    /// The last finished preview's table.
    pub rows: Vec<Row>,
    /// The preview recording, once it exists.
    pub store_id: Option<StoreId>,
    /// Previews started, finished (logged), and cancelled or superseded.
    pub started: usize,
    /// Previews whose results were logged and shown.
    pub finished: usize,
    /// Previews cancelled by a newer position (or superseded before logging).
    pub cancelled: usize,
    /// Planning time of each finished preview (the session alone), the newest [`TIMES_KEPT`].
    pub plan_times: Vec<Duration>,
    /// Start-to-shown time of each finished preview (planning and logging), the newest
    /// [`TIMES_KEPT`].
    pub total_times: Vec<Duration>,
    /// Why the last preview could not run.
    pub error: Option<String>,
}

/// The preview times [`PreviewShared`] keeps, at least: the newest (at most twice as many).
pub const TIMES_KEPT: usize = 1000;

/// How long a preview may keep a newer position waiting, at least.
pub const PATIENCE_MIN: Duration = Duration::from_millis(100);
/// How long the first preview of a drag may keep a newer position waiting.
pub const PATIENCE_FIRST: Duration = Duration::from_secs(1);

/// A drag position waiting for the running preview: its request, name and reference.
type Pending = (Request, String, Option<Arc<Reference>>);

/// The previews of one drag: one recording, one preview running at a time.
pub struct Preview {
    tx: Sender,
    ctx: egui::Context,
    /// The drag's recording, opened by its first finished preview.
    stream: Arc<Mutex<Option<RecordingStream>>>,
    /// The newest preview's number; an older one neither logs nor fills the table.
    generation: Arc<AtomicU64>,
    /// The running preview's cancel flag.
    cancel: Option<Arc<AtomicBool>>,
    /// When the running (or last) preview started.
    started_at: Option<Instant>,
    /// The newest position that arrived while a preview ran.
    pending: Option<Pending>,
    threads: Vec<JoinHandle<()>>,
    /// The table, the recording, the counts and times.
    pub shared: Arc<Mutex<PreviewShared>>,
}

impl Preview {
    /// A drag's previews, logging into `tx` (and waking `ctx`).
    pub fn new(tx: Sender, ctx: egui::Context) -> Self {
        let stream = Arc::new(Mutex::new(None));
        let (generation, shared) = (Arc::default(), Arc::default());
        Self { tx, ctx, stream, generation, cancel: None, started_at: None, pending: None, threads: Vec::new(), shared }
    }

    /// A new drag position: previews `request` at once when no preview runs; otherwise it waits
    /// (replacing an older waiting one) until the running preview ends, or cancels that one if
    /// it has run longer than [`Self::patience`].
    pub fn request(&mut self, request: Request, name: String, reference: Option<Arc<Reference>>) {
        self.reap();
        if self.is_running() {
            self.pending = Some((request, name, reference));
            self.poll();
        } else {
            self.start(request, name, reference);
        }
    }

    /// Per frame: starts the waiting position once the running preview has ended, and cancels a
    /// running preview that has kept it waiting longer than [`Self::patience`].
    pub fn poll(&mut self) {
        self.reap();
        if self.pending.is_none() {
            return;
        }
        if !self.is_running() {
            if let Some((request, name, reference)) = self.pending.take() {
                self.start(request, name, reference);
            }
        } else if self.started_at.is_some_and(|t| t.elapsed() > self.patience()) {
            self.cancel_running();
        }
    }

    /// How long a running preview may keep a newer position waiting: twice the median planning
    /// time of the drag's shown previews, at least [`PATIENCE_MIN`]; [`PATIENCE_FIRST`] before
    /// the first.
    pub fn patience(&self) -> Duration {
        let mut times = self.shared.lock().plan_times.clone();
        times.sort();
        times.get(times.len() / 2).map_or(PATIENCE_FIRST, |m| (2 * *m).max(PATIENCE_MIN))
    }

    /// Whether a preview runs or a position waits.
    pub fn is_busy(&self) -> bool {
        self.is_running() || self.pending.is_some()
    }

    /// Previews `request` (already [`preview_request`]), named `name`, with the pinned
    /// `reference` at once, cancelling a running preview.
    pub fn start(&mut self, request: Request, name: String, reference: Option<Arc<Reference>>) {
        self.cancel_running();
        self.pending = None;
        self.started_at = Some(Instant::now());
        let cancel = Arc::new(AtomicBool::new(false));
        let generation = self.generation.fetch_add(1, Ordering::SeqCst) + 1;
        self.shared.lock().started += 1;
        let job = Job {
            name,
            tx: self.tx.clone(),
            ctx: self.ctx.clone(),
            stream: self.stream.clone(),
            latest: self.generation.clone(),
            generation,
            cancel: cancel.clone(),
            shared: self.shared.clone(),
            reference,
        };
        let spawned = std::thread::Builder::new().name("endoplan-preview".into()).spawn(move || {
            let system = request.system;
            let (shared, ctx) = (job.shared.clone(), job.ctx.clone());
            if let Err(e) = presentation::with_system(system, JobFor { job, request }) {
                shared.lock().error = Some(e);
            }
            // The UI starts a waiting position once this one has ended.
            ctx.request_repaint();
        });
        match spawned {
            Ok(t) => self.threads.push(t),
            Err(e) => self.shared.lock().error = Some(format!("could not start the preview: {e}")),
        }
        self.cancel = Some(cancel);
        self.reap();
    }

    /// Cancels the running preview (it stops after its current iteration; never waits).
    pub fn cancel_running(&mut self) {
        if let Some(c) = self.cancel.take() {
            c.store(true, Ordering::SeqCst);
        }
    }

    /// Whether a preview is still running.
    pub fn is_running(&self) -> bool {
        self.threads.iter().any(|t| !t.is_finished())
    }

    /// Joins the ended preview threads (never blocks on a running one).
    pub fn reap(&mut self) {
        let (ended, running): (Vec<_>, Vec<_>) = self.threads.drain(..).partition(JoinHandle::is_finished);
        self.threads = running;
        for t in ended {
            let _ = t.join();
        }
    }

    /// The preview recording, once it exists.
    pub fn store_id(&self) -> Option<StoreId> {
        self.shared.lock().store_id.clone()
    }
}

impl Drop for Preview {
    /// The drag's recording is closed off the UI thread, which drops an ended drag's previews
    /// ([`crate::sink::close_off_ui_thread`]: its last preview's flush may still wait for the
    /// viewer).
    fn drop(&mut self) {
        if let Some(rec) = self.stream.lock().take() {
            crate::sink::close_off_ui_thread(rec);
        }
    }
}

struct Job {
    name: String,
    tx: Sender,
    ctx: egui::Context,
    stream: Arc<Mutex<Option<RecordingStream>>>,
    latest: Arc<AtomicU64>,
    generation: u64,
    cancel: Arc<AtomicBool>,
    shared: Arc<Mutex<PreviewShared>>,
    reference: Option<Arc<Reference>>,
}

struct JobFor {
    job: Job,
    request: Request,
}

/// Stops the runs once the preview is cancelled; records nothing.
struct CancelOnly<'a> {
    cancel: &'a AtomicBool,
}

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for CancelOnly<'_> {
    fn iteration(&mut self, _: usize, _: &RunSpec, _: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        if self.cancel.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

impl Visit for JobFor {
    type Output = Result<(), String>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let Self { job, request } = self;
        let started = Instant::now();
        let config = request.validate_for(sys).map_err(|e| e.to_string())?;
        let outcome = session::run(&config, &mut CancelOnly { cancel: &job.cancel });
        let planned = started.elapsed();
        // The stream's lock orders the previews' logging: only the newest logs.
        let mut stream = job.stream.lock();
        if job.cancel.load(Ordering::SeqCst) || job.latest.load(Ordering::SeqCst) != job.generation {
            job.shared.lock().cancelled += 1;
            return Ok(());
        }
        let reference = job.reference.as_deref().filter(|r| r.system == request.system);
        let rec = match stream.as_ref() {
            Some(rec) => rec.clone(),
            None => {
                let rec = open_stream(&job.name, job.tx.clone(), &config, reference)?;
                if let Some(r) = reference {
                    r.log(&rec, &config.system).map_err(|e| format!("the pinned plan: {e}"))?;
                }
                job.shared.lock().store_id = rec.store_info().map(|i| i.store_id);
                stream.insert(rec).clone()
            }
        };
        let rows = log_final(&rec, &config, &outcome)?;
        drop(stream);
        let mut s = job.shared.lock();
        s.rows = rows;
        s.finished += 1;
        crate::bounded::push(&mut s.plan_times, planned, TIMES_KEPT);
        crate::bounded::push(&mut s.total_times, started.elapsed(), TIMES_KEPT);
        drop(s);
        job.ctx.request_repaint();
        Ok(())
    }
}

/// Logs each run's final path and target marker and the summary table (all static, so that the
/// next preview overwrites them); the results table.
fn log_final<S, const N: usize, const M: usize, const R: usize>(
    rec: &RecordingStream,
    config: &Config<S, N, M, R>,
    outcome: &session::Outcome<N, M, R>,
) -> Result<Vec<Row>, String>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    let scene = Scene::new(config.system.clone(), config.problem.horizon, config.runs.len());
    let mut out = Stream::new(rec.clone());
    let goal = config.system.target_position(&config.problem.target);
    let watch = config.system.watch();
    let mut runs = Vec::new();
    let mut rows = Vec::new();
    for (i, run) in outcome.runs.iter().enumerate() {
        let key = run.spec.key();
        scene.log_path(&mut out, &key, i, &run.trajectory);
        let marker = Points3D::new([[goal[0] as f32, goal[1] as f32, 0.0]])
            .with_labels(["target"])
            .with_colors([Color::from_rgb(230, 60, 220)])
            .with_radii([0.03]);
        out.log_static(entities::of(&key, entities::TARGET), &marker);
        let text = outcome_text(run.status, run.reason.as_ref(), run.iterations);
        runs.push((RunJson::new(run, watch), text));
        rows.push(Row {
            run: run.spec.name.clone(),
            status: status_word(run.status).to_string(),
            iteration: run.iterations,
            error_norm: run.error_norm,
            crossings: run.crossings.len(),
            min_margin: run.min_margin,
        });
    }
    let table = summary_markdown(&ProblemJson::new(config), &runs);
    out.log_static(entities::SUMMARY, &TextDocument::new(table).with_media_type(rerun::MediaType::markdown()));
    // Now, not at the live batcher's next tick (up to 200 ms): a preview is shown as it is done.
    out.send_pending();
    match out.into_error() {
        Some(e) => Err(format!("the preview's recording: {e}")),
        None => Ok(rows),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sink::ViewerSink;
    use rerun::external::re_viewer::external::re_log_channel::SmartMessagePayload;
    use rerun::sink::LogSink;
    use rerun::RecordingStreamBuilder;

    /// Dropping a drag's previews (the UI thread does, in `Controller::poll`) does not wait for
    /// the viewer: the recording's last flush is answered only after the drop has returned, as
    /// the UI thread would answer it on a later frame. Closed on the dropping thread, the stream
    /// waited for that answer for ever (a session of 200 plans hung so).
    #[test]
    fn dropping_a_preview_does_not_wait_for_the_viewer() {
        let (tx, rx) = crate::sink::channel();
        let preview = Preview::new(tx.clone(), egui::Context::default());
        let sinks = vec![Box::new(ViewerSink::new(tx)) as Box<dyn LogSink>];
        let rec = RecordingStreamBuilder::new("endoplan-test").set_sinks(sinks).expect("a stream");
        rec.log_static("a", &TextDocument::new("x")).expect("logged");
        // As `log_final` ends: the stream's forwarding thread now waits for the viewer's answer.
        rec.flush_async().expect("a flush");
        *preview.stream.lock() = Some(rec);
        let (done, dropped) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            drop(preview);
            let _ = done.send(());
        });
        // A bound against hanging, not a measurement: the drop returns at once or never.
        let returned = dropped.recv_timeout(Duration::from_secs(60));
        // The viewer's answers, from now on (the stream then closes).
        std::thread::spawn(move || {
            while let Ok(msg) = rx.recv() {
                if let SmartMessagePayload::Flush { on_flush_done } = msg.payload {
                    on_flush_done();
                }
            }
        });
        assert!(returned.is_ok(), "dropping the preview waited for the viewer to answer its flush");
    }
}
