//! The Rerun recording of a planning session: every θ-iteration of every run, side by side.
//!
//! The entity paths are in [`entities`]; the recording is made of the 3D scene of each run
//! ([`scene`], with the body of [`body`]), its curve panels ([`panels`]), its metric series
//! ([`metrics`]: one typed list that the [`blueprint`] reads too), its text log (status and
//! events, here) and the summary document ([`summary`]).
//!
//! The `iteration` timeline: value k shows the state λ_k (k updates applied), k = 0..=K where K is
//! the run's `iterations` in the summary. The scalars are logged at every k; the path, ball,
//! crossings and curves only at the iterates `--record-every` keeps ([`RecordEvery`]: λ_0, every
//! K-th, and the last), which is what bounds the file size. `log10_condition`, `step_norm` and
//! `damping` exist only on iterations where a step was taken (not on the last). The condition
//! number is that of the matrix the inverse factorises. If the evaluation of λ_K itself failed
//! (non-finite path, singular F), iteration K holds only the status, the outcome label and the
//! stop marker.
//!
//! Size: per kept iterate, the curves and the path are decimated to at most
//! [`MAX_CURVE_POINTS`] points (every ⌈(N+1)/300⌉-th RK4 sample plus the last), then thinned to
//! the points the viewer can tell apart ([`simplify`]), about 2 kB for smooth curves;
//! the final solution on `t` is decimated to at most [`MAX_FRAMES`] frames and sent with
//! `send_columns`. The rows of the kept iterates are gathered ([`stream`]) and sent, one chunk
//! per entity, together with the scalars, which go out as columns: every [`METRIC_BATCH`]
//! iterations and at the run's end, so a spawned viewer shows a long run in steps of
//! [`METRIC_BATCH`] iterations.

pub mod blueprint;
pub mod body;
pub mod entities;
pub mod gather;
pub mod metrics;
pub mod panels;
pub mod scene;
pub mod simplify;
pub mod stream;
pub mod summary;
pub mod view_props;

use std::ops::ControlFlow;

use nalgebra::{DVector, SVector};
use rerun::{RecordingStream, TextDocument, TextLog};

use endoplan_core::config::{Config, RecordEvery};
use endoplan_core::method::planner::{IterationRecord, Run, RunSpec, Status};
use endoplan_core::report::{ProblemJson, RunJson};
use endoplan_core::session::Recorder;
use endoplan_core::watch::Crossing;

use crate::output::presentation::Presentation;
use metrics::MetricBuffer;
pub use metrics::{Metric, METRIC_BATCH, SHORT_SERIES};
use scene::Scene;
pub use scene::{crossing_labels, decimate, run_color, MAX_CURVE_POINTS, MAX_FRAMES};
use stream::Stream;
pub use summary::{outcome_text, summary_markdown};

/// An iteration record whose data is owned: the last iterate seen, kept until the run ends so that
/// it can be recorded in full even when the thinning skipped it.
struct OwnedIteration<const N: usize, const M: usize, const R: usize> {
    index: usize,
    lambda: DVector<f64>,
    error: SVector<f64, R>,
    error_norm: f64,
    dt: f64,
    trajectory: Vec<SVector<f64, N>>,
    controls: Vec<SVector<f64, M>>,
    crossings: Vec<Crossing>,
    min_margin: Option<f64>,
    sigma_min: f64,
    rejected_steps: usize,
}

impl<const N: usize, const M: usize, const R: usize> OwnedIteration<N, M, R> {
    fn of(r: &IterationRecord<'_, N, M, R>) -> Self {
        Self {
            index: r.index,
            lambda: r.lambda.clone(),
            error: r.error,
            error_norm: r.error_norm,
            dt: r.dt,
            trajectory: r.trajectory.to_vec(),
            controls: r.controls.to_vec(),
            crossings: r.crossings.to_vec(),
            min_margin: r.min_margin,
            sigma_min: r.sigma_min,
            rejected_steps: r.rejected_steps,
        }
    }

    fn view(&self) -> IterationRecord<'_, N, M, R> {
        IterationRecord {
            index: self.index,
            lambda: &self.lambda,
            error: self.error,
            error_norm: self.error_norm,
            dt: self.dt,
            trajectory: &self.trajectory,
            controls: &self.controls,
            crossings: &self.crossings,
            min_margin: self.min_margin,
            sigma_min: self.sigma_min,
            condition: None,
            step_norm: None,
            damping: None,
            rejected_steps: self.rejected_steps,
        }
    }
}

/// What the recorder remembers of one run while it goes on.
#[derive(Default)]
struct RunState<const N: usize, const M: usize, const R: usize> {
    /// The last iterate seen, when the thinning did not keep it.
    pending: Option<OwnedIteration<N, M, R>>,
    /// Whether the previous iterate's path crossed the watched set.
    crossed: bool,
    /// Rejected steps at the last event about them.
    rejected: usize,
    /// Iterates kept in full.
    kept: usize,
    /// The metric values not yet sent, and the last of each.
    metrics: MetricBuffer,
}

/// Logs every iteration and run of a session of system `S` to a Rerun stream.
pub struct RerunRecorder<S, const N: usize, const M: usize, const R: usize> {
    out: Stream,
    /// Each run's scene, drawn by the system.
    scene: Scene<S, N, M, R>,
    /// The margin's name ("|sin q4|"), or "margin".
    margin: &'static str,
    record_every: RecordEvery,
    problem: ProblemJson,
    runs: Vec<(RunJson, String)>,
    /// Each run's entity path segment, in run order.
    keys: Vec<String>,
    /// Each run's state while it goes on, in run order.
    state: Vec<RunState<N, M, R>>,
}

impl<S, const N: usize, const M: usize, const R: usize> RerunRecorder<S, N, M, R>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    /// A recorder for `config`'s session on `rec`, keeping the iterates `record_every` selects;
    /// logs the static entities at once.
    pub fn new(rec: RecordingStream, config: &Config<S, N, M, R>, record_every: RecordEvery) -> Self {
        let mut me = Self {
            out: Stream::new(rec),
            scene: Scene::new(config.system.clone(), config.problem.horizon, config.runs.len()),
            margin: config.system.watch().map_or("margin", |w| w.margin),
            record_every,
            problem: ProblemJson::new(config),
            runs: Vec::new(),
            keys: config.runs.iter().map(RunSpec::key).collect(),
            state: config.runs.iter().map(|_| RunState::default()).collect(),
        };
        me.log_static(config);
        me.out.send_pending();
        me
    }

    /// Consumes the recorder (dropping its stream handle, which closing the file needs) and
    /// returns the first logging error, if any.
    pub fn into_error(self) -> Option<String> {
        self.out.into_error()
    }

    /// The entity path segment of run number `run` (`pinv`, `dc-guard`, …).
    fn key(&self, run: usize) -> String {
        self.keys.get(run).cloned().unwrap_or_else(|| format!("run{run}"))
    }

    fn q0(&self) -> SVector<f64, N> {
        SVector::<f64, N>::from_column_slice(&self.problem.q0)
    }

    fn log_static(&mut self, config: &Config<S, N, M, R>) {
        for run in 0..self.keys.len() {
            let key = self.key(run);
            self.scene.log_static(&mut self.out, &key, &config.problem.q0, &config.problem.target);
            metrics::log_styles(&mut self.out, &key, run_color(run), self.margin, false);
            let note = match self.record_every {
                RecordEvery::Every(k) => format!("--record-every {k}: λ_0, every {k}-th iterate and the last in full"),
                RecordEvery::Auto => "--record-every auto: every iterate below 200 in full, every 10th below 2000, \
                                      every 100th beyond, and the last"
                    .to_string(),
            };
            self.out.rec().set_time_sequence("iteration", 0);
            self.out.log(entities::of(&key, entities::EVENTS), &TextLog::new(note).with_level("DEBUG"));
            self.out.rec().reset_time();
        }
        self.log_summary();
    }

    fn log_summary(&mut self) {
        let text = summary_markdown(&self.problem, &self.runs);
        self.out.log_static(entities::SUMMARY, &TextDocument::new(text).with_media_type(rerun::MediaType::markdown()));
    }

    /// Everything of one iterate except the scalars: path, body, crossings, curves; gathered,
    /// and sent with the run's metrics ([`Stream::begin_rows`]).
    fn log_full(&mut self, run: usize, record: &IterationRecord<'_, N, M, R>) {
        let key = self.key(run);
        self.out.rec().set_time_sequence("iteration", record.index as i64);
        self.out.begin_rows(record.index as i64);
        let traj = record.trajectory;
        self.scene.log_path(&mut self.out, &key, run, traj);
        if let Some(q) = traj.last() {
            self.scene.log_body(&mut self.out, &key, q.as_slice());
        }
        self.scene.log_crossings(&mut self.out, &key, record.crossings);
        self.scene.log_curves(&mut self.out, &key, traj, record.controls, record.dt);
        self.out.end_rows();
        if let Some(s) = self.state.get_mut(run) {
            s.kept += 1;
        }
    }

    /// The scalars of one iterate, buffered; sent once a batch of [`METRIC_BATCH`] is full.
    fn log_scalars(&mut self, run: usize, r: &IterationRecord<'_, N, M, R>) {
        let Some(s) = self.state.get_mut(run) else { return };
        for (metric, v) in metrics::of_iterate(r) {
            s.metrics.push(metric, r.index, v);
        }
        if s.metrics.count_iteration() {
            self.send_metrics(run);
        }
    }

    /// Sends the buffered metrics of a run as columns, and the gathered rows of its kept
    /// iterates as one chunk per entity.
    fn send_metrics(&mut self, run: usize) {
        let key = self.key(run);
        self.out.flush_rows();
        let Some(s) = self.state.get_mut(run) else { return };
        metrics::send(&mut self.out, &key, s.metrics.take());
    }

    /// Every accepted step's Δθ (step k leaves λ_k), known once the run has ended, as metric
    /// series on `iteration`.
    fn log_delta_theta(&mut self, run: usize, delta_theta: &[f64]) {
        if let Some(s) = self.state.get_mut(run) {
            for (k, &d) in delta_theta.iter().enumerate() {
                for (metric, v) in metrics::of_step(d) {
                    s.metrics.push(metric, k, v);
                }
            }
        }
        self.send_metrics(run);
    }

    /// Text events: the first iterate whose path crosses the watched set (again after one free of it),
    /// and rejected steps.
    fn log_events(&mut self, run: usize, r: &IterationRecord<'_, N, M, R>) {
        let key = self.key(run);
        let watch = self.scene.system().watch();
        let Some(s) = self.state.get_mut(run) else { return };
        let mut events = Vec::new();
        let crossed = !r.crossings.is_empty();
        if crossed && !s.crossed {
            let labels: Vec<&str> = r.crossings.iter().map(|c| watch.map_or("", |w| w.label(c.kind))).collect();
            let what = watch.map_or("the watched set", |w| w.name);
            events.push(("WARN", format!("iterate {}: the path crosses a {what} ({})", r.index, labels.join(", "))));
        } else if !crossed && s.crossed {
            let what = watch.map_or("the watched set", |w| w.name);
            events.push(("INFO", format!("iterate {}: the path is {what}-free again", r.index)));
        }
        // Rejected steps: the first, then each time the count doubles.
        if r.rejected_steps > 0 && (s.rejected == 0 || r.rejected_steps >= 2 * s.rejected) {
            events.push(("WARN", format!("iterate {}: {} step(s) rejected so far", r.index, r.rejected_steps)));
        }
        s.crossed = crossed;
        if r.rejected_steps > 0 && (s.rejected == 0 || r.rejected_steps >= 2 * s.rejected) {
            s.rejected = r.rejected_steps;
        }
        for (level, text) in events {
            self.out.log(entities::of(&key, entities::EVENTS), &TextLog::new(text).with_level(level));
        }
    }
}

impl<S, const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for RerunRecorder<S, N, M, R>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    fn iteration(&mut self, run: usize, _spec: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        self.out.rec().set_time_sequence("iteration", record.index as i64);
        self.log_scalars(run, record);
        self.log_events(run, record);
        let kept = self.record_every.keeps(record.index);
        if kept {
            self.log_full(run, record);
        }
        if let Some(s) = self.state.get_mut(run) {
            s.pending = if kept { None } else { Some(OwnedIteration::of(record)) };
        }
        self.out.rec().reset_time();
        ControlFlow::Continue(())
    }

    fn finished(&mut self, run: usize, result: &Run<N, M, R>) {
        let key = self.key(run);
        self.send_metrics(run);
        self.log_delta_theta(run, &result.theta.delta_theta);
        let state = self.state.get_mut(run).map(std::mem::take).unwrap_or_default();
        if let Some(p) = &state.pending {
            self.log_full(run, &p.view());
        } else if state.kept == 0 {
            // Nothing was evaluated (λ_0 failed): the ball waits at q0.
            let q0 = self.q0();
            self.out.rec().set_time_sequence("iteration", 0);
            self.scene.log_body(&mut self.out, &key, q0.as_slice());
        }
        self.out.flush_rows();
        self.log_flow_events(run, result);
        let outcome = outcome_text(result.status, result.reason.as_ref(), result.iterations);
        let json = RunJson::new(result, self.scene.system().watch());
        let status = self.log_ending(run, result, &outcome, &json);
        if result.iterations < SHORT_SERIES {
            metrics::log_styles(&mut self.out, &key, run_color(run), self.margin, true);
        }
        self.out.rec().reset_time();
        self.out.rec().set_duration_secs("t", 0.0);
        self.out.log(entities::of(&key, entities::STATUS), &status);
        self.out.rec().reset_time();
        self.log_final_on_t(run, result, state.metrics.last(), &outcome);
        self.runs.push((json, outcome));
        self.log_summary();
        self.out.send_pending();
    }
}

impl<S, const N: usize, const M: usize, const R: usize> RerunRecorder<S, N, M, R>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    /// At iteration K: the status text, the outcome label above the ball, and the stop marker of
    /// a run that failed or hit the cap. Returns the status text.
    fn log_ending(&mut self, run: usize, result: &Run<N, M, R>, outcome: &str, json: &RunJson) -> TextLog {
        let key = self.key(run);
        self.out.rec().set_time_sequence("iteration", result.iterations as i64);
        let status = match &result.reason {
            Some(r) => format!("{key}: {outcome} — {r}"),
            None => format!("{key}: {outcome}; ‖e‖ = {:.3e}", result.error_norm),
        };
        let level = if result.status == Status::Converged { "INFO" } else { "ERROR" };
        let status = TextLog::new(status).with_level(level);
        self.out.log(entities::of(&key, entities::STATUS), &status);
        let label = self.scene.outcome_label(result, &self.q0(), outcome);
        self.out.log(entities::of(&key, entities::OUTCOME), &label);
        let e = json.final_error.filter(|e| *e > 0.0).map(f64::log10);
        if let Some(e) = e.filter(|_| result.status != Status::Converged) {
            metrics::log_values(&mut self.out, &key, &[(Metric::Stop, e)]);
        }
        status
    }

    /// The events located in the flow's steps, each a marker on `/ALG/events` at the iteration of
    /// its step (`iteration` k: the step from λ_k to λ_{k+1}), and the end on the watched set at
    /// the last iteration.
    fn log_flow_events(&mut self, run: usize, result: &Run<N, M, R>) {
        let key = self.key(run);
        let watch = self.scene.system().watch();
        for e in &result.events {
            let label = watch.map_or("", |w| w.label(e.watched));
            let text = format!(
                "event in step {}: {} {label} at θ* = {:.6} (t* = {:.4}, (x, y) = ({:.4}, {:.4}))",
                e.step,
                e.kind.as_str().replace('_', " "),
                e.theta,
                e.t,
                e.x,
                e.y
            );
            self.out.rec().set_time_sequence("iteration", e.step as i64);
            self.out.log(entities::of(&key, entities::EVENTS), &TextLog::new(text).with_level("WARN"));
        }
        if let Some(theta) = result.theta_star() {
            self.out.rec().set_time_sequence("iteration", result.iterations as i64);
            let text = format!("iterate {}: the flow ends on the watched set at θ* = {theta:.6}", result.iterations);
            self.out.log(entities::of(&key, entities::EVENTS), &TextLog::new(text).with_level("ERROR"));
        }
    }

    /// The final solution on the duration timeline `t`: the metrics' final values `last` at t = 0
    /// and T; the outcome, path, crossings and curves at t = 0; the body at every frame.
    fn log_final_on_t(&mut self, run: usize, result: &Run<N, M, R>, last: &[(Metric, f64)], outcome: &str) {
        let key = self.key(run);
        for t in [0.0, self.problem.horizon] {
            self.out.rec().set_duration_secs("t", t);
            metrics::log_values(&mut self.out, &key, last);
        }
        self.out.rec().set_duration_secs("t", 0.0);
        let label = self.scene.outcome_label(result, &self.q0(), outcome);
        self.out.log(entities::of(&key, entities::OUTCOME), &label);
        if !result.trajectory.is_empty() {
            self.scene.log_path(&mut self.out, &key, run, &result.trajectory);
            self.scene.log_crossings(&mut self.out, &key, &result.crossings);
            self.scene.log_curves(&mut self.out, &key, &result.trajectory, &result.controls, result.dt);
            self.out.rec().reset_time();
            self.scene.send_final_frames(&mut self.out, &key, result);
        }
        self.out.rec().reset_time();
    }
}
