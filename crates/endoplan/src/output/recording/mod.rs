//! The Rerun recording of a planning session: every θ-iteration of every run, side by side.
//!
//! Entity paths, for ALG = each run's key (`pinv`, `dc`, `dc-guard`, …; the same sub-paths for
//! all):
//!
//! | path | what | timeline |
//! |---|---|---|
//! | `/ALG/path` | the path of the system's path point (the ball's centre (x, y, R), the arm's end effector), a 3D line strip | `iteration` (kept iterates); the final one at `t` = 0 |
//! | `/ALG/PART` | Transform3D of each of the system's parts ([`crate::output::drawing::Part`]; the ball's `ball`: centre and orientation, a `glam::Quat`) at the end of the path | `iteration`; the final run animated on `t` |
//! | `/ALG/PART/SHAPE` | the part's shapes in its own frame (the ball's `mesh`, a solid core of radius 0.4 R with red North / blue South caps, and `wire`, a see-through wire sphere of radius R) | static |
//! | `/ALG/crossings` | crossings of the watched set (the ball's poles) at the path's height: the first kind (the ball's North Pole) larger and red, the second (South) smaller and blue | as `/ALG/path` |
//! | `/ALG/crossings/arrows` | the first kind: an arrow up from the marker; the second: an arrow down onto it | as `/ALG/path` |
//! | `/ALG/crossings/labels` | one label per cluster of nearby crossings (the ball's `N 0.249 · S 1.954`), raised above the path | as `/ALG/path` |
//! | `/ALG/outcome` | a label above the final ball: `converged in 479`, `cap 2000`, `failed at 4: singular D` | `iteration` = K; `t` = 0 |
//! | `/ALG/start`, `/ALG/target` | start and target markers (target heading as an arrow) | static |
//! | `/ALG/ground` | a ground grid around start and target | static |
//! | `/ALG/curves/qI`, `/ALG/controls/uI` | the system's curve panels (the ball's Fig. 2: q1, q2, q4, q5) and the controls, 2D line strips ([`panels`]) | as `/ALG/path` |
//! | `/ALG/curves/frame/…`, `/ALG/controls/frame/…` | panel frames, grid lines, tick labels, titles | as `/ALG/path` |
//! | `/ALG/metrics/{error_norm,log10_error,min_margin,log10_min_margin,sigma_min,log10_sigma_min,log10_condition,step_norm,damping}` | scalars (the condition number only as log10) | `iteration` (every iterate); the final values at `t` = 0 and T |
//! | `/ALG/metrics/{delta_theta,log10_delta_theta}` | Δθ of the accepted step from λ_k to λ_{k+1} (`--theta-step`; fixed: 1, or the share of the correction a guard-shortened step took), logged when the run ends | `iteration` = k = 0..K−1 |
//! | `/ALG/metrics/stop` | one marker at the last iterate of a run that failed or hit the cap (log10 ‖e‖) | `iteration` = K |
//! | `/ALG/status` | how the run ended (TextLog) | `iteration` = K |
//! | `/ALG/events` | the thinning, the first iterate whose path crosses the watched set, rejected steps (TextLog) | `iteration` |
//! | `/summary` | the results table, then the parameters (markdown) | static |
//!
//! The `iteration` timeline: value k shows the state λ_k (k updates applied), k = 0..=K where K is
//! the run's `iterations` in the summary. The scalars are logged at every k; the path, ball,
//! crossings and curves only at the iterates `--record-every` keeps ([`RecordEvery`]: λ_0, every
//! K-th, and the last), which is what bounds the file size. `log10_condition`, `step_norm` and
//! `damping` exist only on iterations where a step was taken (not on the last). The condition number is that of the matrix the inverse factorises. If the
//! evaluation of λ_K itself failed (non-finite path, singular F), iteration K holds only the
//! status, the outcome label and the stop marker.
//!
//! Size: per kept iterate, the curves and the path are decimated to at most
//! [`MAX_CURVE_POINTS`] points (every ⌈(N+1)/300⌉-th RK4 sample plus the last), about 7 kB;
//! the final solution on `t` is decimated to at most [`MAX_FRAMES`] frames and sent with
//! `send_columns`. The per-iteration data is logged row by row (batched into chunks by the SDK),
//! so a spawned viewer shows the run live; the scalars are sent as columns every
//! [`METRIC_BATCH`] iterations.

pub mod blueprint;
pub mod body;
pub mod panels;
pub mod view_props;

use std::fmt::Write as _;
use std::ops::ControlFlow;

use nalgebra::{DVector, SVector};
use rerun::{
    Arrows3D, AsComponents, Color, LineStrips3D, Points3D, RecordingStream, Scalars, SeriesLines, SeriesPoints,
    TextDocument, TextLog, TimeColumn,
};

use endoplan_core::config::{Config, RecordEvery};
use endoplan_core::method::planner::{IterationRecord, Run};
use endoplan_core::method::planner::{RunSpec, Status, StopReason};
use endoplan_core::model::{ControlSystem, CrossingKind, SystemInfo, Watch};
use endoplan_core::report::{status_word, ProblemJson, RunJson};
use endoplan_core::session::Recorder;
use endoplan_core::watch::Crossing;

use crate::output::drawing::{self, Drawing, Part};
use panels::Panel;

/// Most points per logged curve or path of one iteration.
pub const MAX_CURVE_POINTS: usize = 300;
/// Most frames of the final-solution animation on the `t` timeline.
pub const MAX_FRAMES: usize = 400;
/// Crossings closer than this (m) share one label.
pub const LABEL_CLUSTER: f64 = 0.25;
/// Height of the crossing labels above the path (m).
pub const LABEL_LIFT: f32 = 0.16;
/// Radius of a marker of the first kind of crossing (the ball's North Pole) (m).
pub const FIRST_KIND_RADIUS: f32 = 0.03;
/// Radius of a marker of the second kind of crossing (the ball's South Pole) (m).
pub const SECOND_KIND_RADIUS: f32 = 0.018;
/// Iterations whose metrics are sent together (as columns, one chunk per metric).
pub const METRIC_BATCH: usize = 500;
/// Runs with at most this many iterates get point markers on their metric series.
pub const SHORT_SERIES: usize = 60;

/// The colour of a run, by its position in `--algorithm` (blue, violet, cyan, pink): never the
/// outcome colours (green, orange, red) of the sweep or the crossing colours.
pub fn run_color(index: usize) -> Color {
    const C: [(u8, u8, u8); 4] = [(90, 150, 255), (185, 110, 240), (40, 200, 210), (240, 120, 200)];
    let (r, g, b) = C[index % C.len()];
    Color::from_rgb(r, g, b)
}

/// Colour of a crossing marker: the first kind (the ball's North Pole) red, the second blue.
pub fn crossing_color(kind: CrossingKind) -> Color {
    if kind == CrossingKind::First {
        Color::from_rgb(230, 40, 40)
    } else {
        Color::from_rgb(40, 90, 240)
    }
}

/// Indices 0, s, 2s, …, and always the last, with at most `max` + 1 entries.
pub fn decimate(len: usize, max: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    let stride = len.div_ceil(max.max(1)).max(1);
    let mut idx: Vec<usize> = (0..len).step_by(stride).collect();
    if idx.last() != Some(&(len - 1)) {
        idx.push(len - 1);
    }
    idx
}

/// How a run ended, in a few words: `converged in 479`, `cap 2000`, `interrupted at 12`,
/// `failed at 4: singular D`.
pub fn outcome_text(status: Status, reason: Option<&StopReason>, iterations: usize) -> String {
    let failed = |k: &usize, what: &str| format!("failed at {k}: {what}");
    match reason {
        None if status == Status::Converged => format!("converged in {iterations}"),
        None => format!("{} after {iterations}", status_word(status)),
        Some(StopReason::IterationCap { max_iter }) => format!("cap {max_iter}"),
        Some(StopReason::Interrupted { k }) => format!("interrupted at {k}"),
        Some(StopReason::Diverged { k, .. }) => failed(k, "diverged"),
        Some(StopReason::InertiaSingular { k, .. }) => failed(k, "singular F(q)"),
        Some(StopReason::BarrierUndefined { k, .. }) => failed(k, "path on the watched set"),
        Some(StopReason::SingularJacobian { k, .. }) => failed(k, "singular J W⁻¹ Jᵀ"),
        Some(StopReason::SingularMobility { k, .. }) => failed(k, "singular D"),
        Some(StopReason::SingularMetric { k, .. }) => failed(k, "singular metric"),
        Some(StopReason::NoCrossingFreeStep { k, .. }) => failed(k, "no crossing-free step"),
        Some(StopReason::EndsOnWatchedSet { k, .. }) => failed(k, "ends on the watched set"),
        Some(StopReason::StepUnderflow { k, .. }) => failed(k, "θ-step underflow"),
    }
}

/// Clusters of crossings closer than [`LABEL_CLUSTER`] (greedy, in time order): the label
/// position (centroid) and text of each, the kinds labelled by `watch`.
pub fn crossing_labels(crossings: &[Crossing], watch: Option<Watch>) -> Vec<([f64; 2], String)> {
    let mut clusters: Vec<(Vec<&Crossing>, [f64; 2])> = Vec::new();
    for c in crossings {
        let near = clusters.iter_mut().find(|(_, m)| (m[0] - c.x).hypot(m[1] - c.y) < LABEL_CLUSTER);
        match near {
            Some((members, mean)) => {
                members.push(c);
                let n = members.len() as f64;
                *mean = [mean[0] + (c.x - mean[0]) / n, mean[1] + (c.y - mean[1]) / n];
            }
            None => clusters.push((vec![c], [c.x, c.y])),
        }
    }
    clusters
        .into_iter()
        .map(|(members, mean)| {
            let text: Vec<String> =
                members.iter().map(|c| format!("{} t*={:.3}", watch.map_or("", |w| w.label(c.kind)), c.t)).collect();
            (mean, text.join(" · "))
        })
        .collect()
}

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
struct RunState<const N: usize, const M: usize, const R: usize> {
    /// The last iterate seen, when the thinning did not keep it.
    pending: Option<OwnedIteration<N, M, R>>,
    /// Whether the previous iterate's path crossed the watched set.
    crossed: bool,
    /// Rejected steps at the last event about them.
    rejected: usize,
    /// The last value of each metric (for the `t` timeline).
    last: Vec<(&'static str, f64)>,
    /// Iterates kept in full.
    kept: usize,
    /// Metric values not yet sent: per metric, the iterations and the values.
    pending_metrics: Vec<(&'static str, Vec<i64>, Vec<f64>)>,
    /// Iterations seen since the metrics were last sent.
    unsent: usize,
}

impl<const N: usize, const M: usize, const R: usize> Default for RunState<N, M, R> {
    fn default() -> Self {
        Self {
            pending: None,
            crossed: false,
            rejected: 0,
            last: Vec::new(),
            kept: 0,
            pending_metrics: Vec::new(),
            unsent: 0,
        }
    }
}

/// Logs every iteration and run of a session of system `S` to a Rerun stream.
pub struct RerunRecorder<S, const N: usize, const M: usize, const R: usize> {
    rec: RecordingStream,
    /// The system solved: it places the path and the markers and names the curves.
    system: S,
    info: SystemInfo,
    /// How the system's body is drawn.
    drawing: Box<dyn Drawing>,
    /// The body's parts (their shapes are logged once, their poses per iterate).
    parts: Vec<Part>,
    /// Height of the drawn path above the ground (the ball's centre: R).
    height: f64,
    /// The margin's name ("|sin q4|"), or "margin".
    margin: &'static str,
    horizon: f64,
    record_every: RecordEvery,
    problem: ProblemJson,
    runs: Vec<(RunJson, String)>,
    /// Each run's entity path segment, in run order.
    keys: Vec<String>,
    /// Each run's state while it goes on, in run order.
    state: Vec<RunState<N, M, R>>,
    /// The first logging error (logging goes on; the session reports it once).
    pub error: Option<String>,
}

/// The metric series: entity name and what it shows.
const METRICS: [(&str, &str); 12] = [
    ("error_norm", "‖e‖"),
    ("log10_error", "log10 ‖e‖"),
    ("min_margin", "min {margin}"),
    ("log10_min_margin", "log10 min {margin}"),
    ("sigma_min", "σ_min(J)"),
    ("log10_sigma_min", "log10 σ_min(J)"),
    ("log10_condition", "log10 cond"),
    ("step_norm", "‖Δλ‖"),
    ("damping", "μ"),
    ("delta_theta", "Δθ"),
    ("log10_delta_theta", "log10 Δθ"),
    ("stop", "stop"),
];

impl<S, const N: usize, const M: usize, const R: usize> RerunRecorder<S, N, M, R>
where
    S: ControlSystem<N, M, R> + Clone + 'static,
{
    /// A recorder for `config`'s session on `rec`, keeping the iterates `record_every` selects;
    /// logs the static entities at once.
    pub fn new(rec: RecordingStream, config: &Config<S, N, M, R>, record_every: RecordEvery) -> Self {
        let system = config.system.clone();
        let drawing = drawing::of(&system);
        let mut me = Self {
            rec,
            info: system.info(),
            parts: drawing.parts(),
            height: drawing.lift(),
            drawing,
            margin: system.watch().map_or("margin", |w| w.margin),
            system,
            horizon: config.problem.horizon,
            record_every,
            problem: ProblemJson::new(config),
            runs: Vec::new(),
            keys: config.runs.iter().map(RunSpec::key).collect(),
            state: config.runs.iter().map(|_| RunState::default()).collect(),
            error: None,
        };
        me.log_static(config);
        me
    }

    /// Consumes the recorder (dropping its stream handle, which closing the file needs) and
    /// returns the first logging error, if any.
    pub fn into_error(self) -> Option<String> {
        self.error
    }

    fn note<T>(&mut self, r: Result<T, rerun::RecordingStreamError>) {
        if let Err(e) = r {
            self.error.get_or_insert_with(|| e.to_string());
        }
    }

    fn ground_point(&self, x: f64, y: f64) -> [f32; 3] {
        [x as f32, y as f32, self.height as f32]
    }

    /// The drawn path's point of state `q`: its ground position, lifted (the ball's centre).
    fn centre_of(&self, q: &SVector<f64, N>) -> [f32; 3] {
        let [x, y] = self.system.ground_position(q);
        [x as f32, y as f32, self.height as f32]
    }

    /// The entity path segment of run number `run` (`pinv`, `dc-guard`, …).
    fn key(&self, run: usize) -> String {
        self.keys.get(run).cloned().unwrap_or_else(|| format!("run{run}"))
    }

    fn log_static(&mut self, config: &Config<S, N, M, R>) {
        let q0 = config.problem.q0;
        let yd = config.problem.target;
        let parts = self.parts.clone();
        let start = self.system.ground_position(&q0);
        let goal = self.system.target_position(&yd);
        let grid = ground_grid(start, goal);
        for run in 0..self.keys.len() {
            let key = self.key(run);
            let res = body::log_parts(&self.rec, &key, &parts);
            self.note(res);
            let res = self.rec.log_static(
                format!("/{key}/ground"),
                &LineStrips3D::new(grid.clone()).with_colors([Color::from_rgb(90, 90, 90)]).with_radii([0.002]),
            );
            self.note(res);
            let res = self.rec.log_static(
                format!("/{key}/start"),
                &Points3D::new([self.ground_point(start[0], start[1])])
                    .with_labels(["start"])
                    .with_colors([Color::from_rgb(60, 200, 60)])
                    .with_radii([0.03]),
            );
            self.note(res);
            let target = [&Points3D::new([self.ground_point(goal[0], goal[1])])
                .with_labels(["target"])
                .with_colors([Color::from_rgb(230, 60, 220)])
                .with_radii([0.03]) as &dyn AsComponents];
            let res = self.rec.log_static(format!("/{key}/target"), &target);
            self.note(res);
            if let Some(h) = self.info.heading {
                let heading = [(0.25 * yd[h].cos()) as f32, (0.25 * yd[h].sin()) as f32, 0.0];
                let res = self.rec.log_static(
                    format!("/{key}/target/heading"),
                    &Arrows3D::from_vectors([heading])
                        .with_origins([self.ground_point(goal[0], goal[1])])
                        .with_colors([Color::from_rgb(230, 60, 220)]),
                );
                self.note(res);
            }
            self.log_series_styles(run, false);
            let note = match self.record_every {
                RecordEvery::Every(k) => format!("--record-every {k}: λ_0, every {k}-th iterate and the last in full"),
                RecordEvery::Auto => "--record-every auto: every iterate below 200 in full, every 10th below 2000, \
                                      every 100th beyond, and the last"
                    .to_string(),
            };
            self.rec.set_time_sequence("iteration", 0);
            let res = self.rec.log(format!("/{key}/events"), &TextLog::new(note).with_level("DEBUG"));
            self.note(res);
            self.rec.reset_time();
        }
        self.log_summary();
    }

    /// The static styles of the run's metric series: lines, and point markers when `markers`
    /// (short runs); the stop marker is a large cross.
    fn log_series_styles(&mut self, run: usize, markers: bool) {
        let key = self.key(run);
        let color = run_color(run);
        for (name, what) in METRICS {
            let label = format!("{key} {}", what.replace("{margin}", self.margin));
            let res = if name == "stop" {
                let points = SeriesPoints::new()
                    .with_names([format!("{key} stopped")])
                    .with_colors([Color::from_rgb(255, 60, 60)])
                    .with_markers([rerun::components::MarkerShape::Cross])
                    .with_marker_sizes([9.0]);
                self.rec.log_static(format!("/{key}/metrics/{name}"), &points)
            } else if markers {
                let lines = SeriesLines::new().with_names([label.clone()]).with_colors([color]);
                let points = SeriesPoints::new().with_names([label]).with_colors([color]).with_marker_sizes([4.0]);
                self.rec.log_static(format!("/{key}/metrics/{name}"), &[&lines as &dyn AsComponents, &points])
            } else {
                let lines = SeriesLines::new().with_names([label]).with_colors([color]);
                self.rec.log_static(format!("/{key}/metrics/{name}"), &lines)
            };
            self.note(res);
        }
    }

    fn log_summary(&mut self) {
        let text = summary_markdown(&self.problem, &self.runs);
        let res =
            self.rec.log_static("/summary", &TextDocument::new(text).with_media_type(rerun::MediaType::markdown()));
        self.note(res);
    }

    /// Crossing markers at the path's height, their arrows and their (clustered) labels.
    fn log_crossings(&mut self, run: usize, crossings: &[Crossing]) {
        let key = self.key(run);
        let z = self.height as f32;
        let pos: Vec<[f32; 3]> = crossings.iter().map(|c| [c.x as f32, c.y as f32, z]).collect();
        let radii: Vec<f32> = crossings
            .iter()
            .map(|c| if c.kind == CrossingKind::First { FIRST_KIND_RADIUS } else { SECOND_KIND_RADIUS })
            .collect();
        let colors: Vec<Color> = crossings.iter().map(|c| crossing_color(c.kind)).collect();
        let res = self
            .rec
            .log(format!("/{key}/crossings"), &Points3D::new(pos).with_radii(radii).with_colors(colors.clone()));
        self.note(res);
        let h = 0.12;
        let origins =
            crossings.iter().map(|c| [c.x as f32, c.y as f32, if c.kind == CrossingKind::First { z } else { z + h }]);
        let vectors = crossings.iter().map(|c| [0.0, 0.0, if c.kind == CrossingKind::First { h } else { -h }]);
        let res = self.rec.log(
            format!("/{key}/crossings/arrows"),
            &Arrows3D::from_vectors(vectors).with_origins(origins).with_colors(colors),
        );
        self.note(res);
        let labels = crossing_labels(crossings, self.system.watch());
        let res = self.rec.log(
            format!("/{key}/crossings/labels"),
            &Points3D::new(labels.iter().map(|(p, _)| [p[0] as f32, p[1] as f32, z + LABEL_LIFT]))
                .with_labels(labels.iter().map(|(_, s)| s.clone()))
                .with_colors([Color::from_rgb(255, 200, 200)])
                .with_radii([0.004])
                .with_show_labels(true),
        );
        self.note(res);
    }

    fn log_path(&mut self, run: usize, trajectory: &[SVector<f64, N>]) {
        let key = self.key(run);
        let idx = decimate(trajectory.len(), MAX_CURVE_POINTS);
        let pts: Vec<[f32; 3]> = idx.iter().map(|&j| self.centre_of(&trajectory[j])).collect();
        let strip =
            LineStrips3D::new([pts]).with_colors([run_color(run)]).with_radii([rerun::Radius::new_ui_points(2.5)]);
        let res = self.rec.log(format!("/{key}/path"), &strip);
        self.note(res);
    }

    /// The curve panels of one path (the system's state panels, then the controls).
    fn log_curves(&mut self, run: usize, traj: &[SVector<f64, N>], ctl: &[SVector<f64, M>], dt: f64) {
        let key = self.key(run);
        const COLOURS: [(u8, u8, u8); 3] = [(240, 90, 90), (90, 170, 250), (240, 200, 80)];
        let colour = |i: usize| {
            let (r, g, b) = COLOURS[i % COLOURS.len()];
            Color::from_rgb(r, g, b)
        };
        let idx = decimate(traj.len(), MAX_CURVE_POINTS);
        let cols = panels::columns_for(self.keys.len());
        let curves = format!("/{key}/curves");
        let pi_labels = self.system.watch().map_or(["", ""], |w| [w.kinds[0].0, w.kinds[1].0]);
        let mut list: Vec<Panel<'_>> = self
            .info
            .panels
            .iter()
            .enumerate()
            .map(|(slot, p)| Panel {
                base: curves.clone(),
                frame: p.frame,
                slot,
                cols,
                title: p.title.into(),
                marks_pi: p.marks_pi,
                pi_labels,
                curves: p
                    .coordinates
                    .iter()
                    .enumerate()
                    .map(|(c, &i)| (panels::Q_NAMES[i], colour(c), traj.iter().map(|q| q[i]).collect()))
                    .collect(),
            })
            .collect();
        let names =
            (0..M).map(|i| format!("u{} ({})", i + 1, ["red", "blue", "yellow"][i % 3])).collect::<Vec<_>>().join(", ");
        list.push(Panel {
            base: format!("/{key}/controls"),
            frame: "controls",
            slot: self.info.panels.len().min(panels::SLOTS - 1),
            cols,
            title: names,
            marks_pi: false,
            pi_labels,
            curves: (0..M).map(|i| (panels::U_NAMES[i], colour(i), ctl.iter().map(|u| u[i]).collect())).collect(),
        });
        for p in &list {
            let res = panels::log_panel(&self.rec, p, dt, self.horizon, &idx);
            self.note(res);
        }
    }

    /// Everything of one iterate except the scalars: path, body, crossings, curves.
    fn log_full(&mut self, run: usize, record: &IterationRecord<'_, N, M, R>) {
        let key = self.key(run);
        self.rec.set_time_sequence("iteration", record.index as i64);
        let traj = record.trajectory;
        self.log_path(run, traj);
        if let Some(q) = traj.last() {
            let res = body::log_poses(&self.rec, &key, &self.parts, &self.drawing.poses(q.as_slice()));
            self.note(res);
        }
        self.log_crossings(run, record.crossings);
        self.log_curves(run, traj, record.controls, record.dt);
        if let Some(s) = self.state.get_mut(run) {
            s.kept += 1;
        }
    }

    /// Buffers one metric value of iteration `k` (sent by [`Self::send_metrics`]).
    fn log_scalar(&mut self, run: usize, k: usize, name: &'static str, v: Option<f64>) {
        let Some(v) = v.filter(|v| v.is_finite()) else { return };
        let Some(s) = self.state.get_mut(run) else { return };
        match s.last.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = v,
            None => s.last.push((name, v)),
        }
        match s.pending_metrics.iter_mut().find(|(n, _, _)| *n == name) {
            Some((_, ks, vs)) => {
                ks.push(k as i64);
                vs.push(v);
            }
            None => s.pending_metrics.push((name, vec![k as i64], vec![v])),
        }
    }

    /// Sends the buffered metrics of a run as columns: one chunk per metric and batch of
    /// [`METRIC_BATCH`] iterations, so the file's layout does not depend on the machine's speed.
    fn send_metrics(&mut self, run: usize) {
        let key = self.key(run);
        let Some(s) = self.state.get_mut(run) else { return };
        let batches = std::mem::take(&mut s.pending_metrics);
        s.unsent = 0;
        for (name, ks, vs) in batches {
            let columns = match Scalars::new(vs).columns_of_unit_batches() {
                Ok(c) => c,
                Err(e) => {
                    self.error.get_or_insert_with(|| e.to_string());
                    continue;
                }
            };
            let res = self.rec.send_columns(
                format!("/{key}/metrics/{name}"),
                [TimeColumn::new_sequence("iteration", ks)],
                columns,
            );
            self.note(res);
        }
    }

    fn log_scalars(&mut self, run: usize, r: &IterationRecord<'_, N, M, R>) {
        let log10 = |v: Option<f64>| v.filter(|v| *v > 0.0).map(f64::log10);
        let k = r.index;
        self.log_scalar(run, k, "error_norm", Some(r.error_norm));
        self.log_scalar(run, k, "log10_error", log10(Some(r.error_norm)));
        self.log_scalar(run, k, "min_margin", r.min_margin);
        self.log_scalar(run, k, "log10_min_margin", log10(r.min_margin));
        self.log_scalar(run, k, "sigma_min", Some(r.sigma_min));
        self.log_scalar(run, k, "log10_sigma_min", log10(Some(r.sigma_min)));
        self.log_scalar(run, k, "log10_condition", log10(r.condition));
        self.log_scalar(run, k, "step_norm", r.step_norm);
        self.log_scalar(run, k, "damping", r.damping);
        let full = self.state.get_mut(run).is_some_and(|s| {
            s.unsent += 1;
            s.unsent >= METRIC_BATCH
        });
        if full {
            self.send_metrics(run);
        }
    }

    /// Every accepted step's Δθ (step k leaves λ_k), known once the run has ended, as the
    /// metric series `delta_theta` and `log10_delta_theta` on `iteration`.
    fn log_delta_theta(&mut self, run: usize, delta_theta: &[f64]) {
        for (k, &d) in delta_theta.iter().enumerate() {
            self.log_scalar(run, k, "delta_theta", Some(d));
            self.log_scalar(run, k, "log10_delta_theta", Some(d).filter(|d| *d > 0.0).map(f64::log10));
        }
        self.send_metrics(run);
    }

    /// Text events: the first iterate whose path crosses the watched set (again after one free of it),
    /// and rejected steps.
    fn log_events(&mut self, run: usize, r: &IterationRecord<'_, N, M, R>) {
        let key = self.key(run);
        let Some(s) = self.state.get_mut(run) else { return };
        let mut events = Vec::new();
        let crossed = !r.crossings.is_empty();
        if crossed && !s.crossed {
            let watch = self.system.watch();
            let labels: Vec<&str> = r.crossings.iter().map(|c| watch.map_or("", |w| w.label(c.kind))).collect();
            let what = watch.map_or("the watched set", |w| w.name);
            events.push(("WARN", format!("iterate {}: the path crosses a {what} ({})", r.index, labels.join(", "))));
        } else if !crossed && s.crossed {
            let what = self.system.watch().map_or("the watched set", |w| w.name);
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
            let res = self.rec.log(format!("/{key}/events"), &TextLog::new(text).with_level(level));
            self.note(res);
        }
    }
}

/// The ground grid: a square around start and target with 0.25 m margin, 10 lines each way.
fn ground_grid(start: [f64; 2], target: [f64; 2]) -> Vec<Vec<[f32; 3]>> {
    let (lo_x, hi_x) = (start[0].min(target[0]) - 0.25, start[0].max(target[0]) + 0.25);
    let (lo_y, hi_y) = (start[1].min(target[1]) - 0.25, start[1].max(target[1]) + 0.25);
    let mut grid = Vec::new();
    for i in 0..=10 {
        let f = i as f64 / 10.0;
        let x = lo_x + f * (hi_x - lo_x);
        let y = lo_y + f * (hi_y - lo_y);
        grid.push(vec![[x as f32, lo_y as f32, 0.0], [x as f32, hi_y as f32, 0.0]]);
        grid.push(vec![[lo_x as f32, y as f32, 0.0], [hi_x as f32, y as f32, 0.0]]);
    }
    grid
}

/// The markdown of `/summary`: first the results (one short row per finished run, `outcome`
/// the short status), then the parameters and the details.
pub fn summary_markdown(p: &ProblemJson, runs: &[(RunJson, String)]) -> String {
    let mut s = String::new();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ");
    let names: Vec<&str> = runs.iter().map(|(r, _)| r.name.as_str()).collect();
    let _ = writeln!(s, "# endoplan: {}\n", if names.is_empty() { "running…".into() } else { names.join(" vs ") });
    if !runs.is_empty() {
        let margin = p.margin.unwrap_or("margin").replace('|', "\\|");
        let _ = writeln!(s, "| run | status | iter. | cross. | min {margin} | iterates crossing | rej. |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (r, outcome) in runs {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {}/{} | {} |",
                r.name,
                outcome,
                r.iterations,
                r.crossings.len(),
                r.min_margin.map_or("—".into(), |m| format!("{m:.1e}")),
                r.iterates_crossing,
                r.iterations + 1,
                r.rejected_steps,
            );
        }
    }
    let _ = writeln!(s, "\n## The problem ({})\n", p.system);
    let _ = writeln!(s, "| parameter | value |\n|---|---|");
    let _ = writeln!(s, "| q0 = ({}) | ({}) |", p.state.join(", "), list(&p.q0));
    let _ = writeln!(s, "| target y_d = ({}) | ({}) |", p.output.join(", "), list(&p.target));
    let _ = writeln!(s, "| horizon T | {} |", p.horizon);
    let _ = writeln!(s, "| harmonics h (s = {}) | {} |", p.parameters, p.harmonics);
    let _ = writeln!(s, "| RK4 steps N | {} |", p.steps);
    let _ = writeln!(s, "| γ, tol, max iter | {}, {:e}, {} |", p.gamma, p.tol, p.max_iter);
    let _ = writeln!(s, "| λ0 | ({}) |", list(&p.lambda0));
    if runs.is_empty() {
        return s;
    }
    let _ = writeln!(s, "\n## Details\n");
    let _ = writeln!(s, "| run (variant) | final ‖e‖ | crossings (t*) | path length | ∫\\|u\\|² | time [s] |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (r, _) in runs {
        let crossings: Vec<String> = r.crossings.iter().map(|c| format!("{} {:.3}", c.label, c.t)).collect();
        let _ = writeln!(
            s,
            "| {} ({}) | {} | {} | {:.4} | {:.4} | {:.3} |",
            r.name,
            r.variant,
            r.final_error.map_or("—".into(), |e| format!("{e:.3e}")),
            if crossings.is_empty() { "—".into() } else { crossings.join(", ") },
            r.path_length,
            r.control_energy,
            r.wall_time_s,
        );
    }
    theta_markdown(&mut s, runs);
    for (r, _) in runs {
        if let Some(reason) = &r.reason {
            let _ = writeln!(s, "\n**{}**: {reason}", r.name);
        }
    }
    s
}

/// The θ-stepping of each run (`--theta-step`): accepted steps, rejections by cause, K and J
/// evaluations and the θ reached, as a markdown table.
fn theta_markdown(s: &mut String, runs: &[(RunJson, String)]) {
    let _ = writeln!(s, "\n## θ-stepping\n");
    let _ = writeln!(
        s,
        "| run | θ-step | accepted | rejected: error / crossing / undefined | K / J evaluations | θ reached |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (r, _) in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} / {} | {} / {} | {:.4} |",
            r.name,
            r.theta_step.as_str(),
            r.accepted_steps,
            r.error_rejections,
            r.crossing_rejections,
            r.undefined_rejections,
            r.k_evaluations,
            r.j_evaluations,
            r.theta_reached,
        );
    }
}

impl<S, const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for RerunRecorder<S, N, M, R>
where
    S: ControlSystem<N, M, R> + Clone + 'static,
{
    fn iteration(&mut self, run: usize, _spec: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        self.rec.set_time_sequence("iteration", record.index as i64);
        self.log_scalars(run, record);
        self.log_events(run, record);
        let kept = self.record_every.keeps(record.index);
        if kept {
            self.log_full(run, record);
        }
        if let Some(s) = self.state.get_mut(run) {
            s.pending = if kept { None } else { Some(OwnedIteration::of(record)) };
        }
        self.rec.reset_time();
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
            let q0 = SVector::<f64, N>::from_column_slice(&self.problem.q0);
            self.rec.set_time_sequence("iteration", 0);
            let res = body::log_poses(&self.rec, &key, &self.parts, &self.drawing.poses(q0.as_slice()));
            self.note(res);
        }
        let outcome = outcome_text(result.status, result.reason.as_ref(), result.iterations);
        let json = RunJson::new(result, self.system.watch());
        let status = self.log_ending(run, result, &outcome, &json);
        if result.iterations < SHORT_SERIES {
            self.log_series_styles(run, true);
        }
        self.rec.reset_time();
        self.rec.set_duration_secs("t", 0.0);
        let res = self.rec.log(format!("/{key}/status"), &status);
        self.note(res);
        self.rec.reset_time();
        self.log_final_on_t(run, result, &state.last);
        self.runs.push((json, outcome));
        self.log_summary();
    }
}

impl<S, const N: usize, const M: usize, const R: usize> RerunRecorder<S, N, M, R>
where
    S: ControlSystem<N, M, R> + Clone + 'static,
{
    /// At iteration K: the status text, the outcome label above the ball, and the stop marker of
    /// a run that failed or hit the cap.
    /// Returns the status text.
    fn log_ending(&mut self, run: usize, result: &Run<N, M, R>, outcome: &str, json: &RunJson) -> TextLog {
        let key = self.key(run);
        self.rec.set_time_sequence("iteration", result.iterations as i64);
        let status = match &result.reason {
            Some(r) => format!("{key}: {outcome} — {r}"),
            None => format!("{key}: {outcome}; ‖e‖ = {:.3e}", result.error_norm),
        };
        let level = if result.status == Status::Converged { "INFO" } else { "ERROR" };
        let status = TextLog::new(status).with_level(level);
        let res = self.rec.log(format!("/{key}/status"), &status);
        self.note(res);
        let label = self.outcome_label(result, outcome);
        let res = self.rec.log(format!("/{key}/outcome"), &label);
        self.note(res);
        let e = json.final_error.filter(|e| *e > 0.0).map(f64::log10);
        if let Some(e) = e.filter(|_| result.status != Status::Converged) {
            let res = self.rec.log(format!("/{key}/metrics/stop"), &Scalars::single(e));
            self.note(res);
        }
        status
    }

    fn outcome_label(&self, run: &Run<N, M, R>, outcome: &str) -> Points3D {
        let q0 = SVector::<f64, N>::from_column_slice(&self.problem.q0);
        let [x, y, _] = self.centre_of(run.trajectory.last().unwrap_or(&q0));
        let color = match run.status {
            Status::Converged => Color::from_rgb(120, 230, 120),
            Status::NotConverged => Color::from_rgb(255, 190, 60),
            Status::Failed => Color::from_rgb(255, 70, 70),
        };
        Points3D::new([[x, y, (2.0 * self.height) as f32 + 0.3]])
            .with_labels([format!("{}: {outcome}", run.spec.name)])
            .with_colors([color])
            .with_radii([0.01])
            .with_show_labels(true)
    }

    /// The final solution on the duration timeline `t`: path, crossings, curves and the outcome at
    /// t = 0, the metrics' final values at t = 0 and T, the ball at every frame.
    fn log_final_on_t(&mut self, run: usize, result: &Run<N, M, R>, last: &[(&'static str, f64)]) {
        let key = self.key(run);
        for t in [0.0, self.horizon] {
            self.rec.set_duration_secs("t", t);
            for &(name, v) in last {
                let res = self.rec.log(format!("/{key}/metrics/{name}"), &Scalars::single(v));
                self.note(res);
            }
        }
        self.rec.set_duration_secs("t", 0.0);
        let outcome = outcome_text(result.status, result.reason.as_ref(), result.iterations);
        let label = self.outcome_label(result, &outcome);
        let res = self.rec.log(format!("/{key}/outcome"), &label);
        self.note(res);
        if result.trajectory.is_empty() {
            self.rec.reset_time();
            return;
        }
        self.log_path(run, &result.trajectory);
        self.log_crossings(run, &result.crossings);
        self.log_curves(run, &result.trajectory, &result.controls, result.dt);
        self.rec.reset_time();
        let idx = decimate(result.trajectory.len(), MAX_FRAMES);
        let times: Vec<f64> = idx.iter().map(|&j| j as f64 * result.dt).collect();
        let poses: Vec<_> = idx.iter().map(|&j| self.drawing.poses(result.trajectory[j].as_slice())).collect();
        if let Err(e) = body::send_pose_columns(&self.rec, &key, &self.parts, &times, &poses) {
            self.error.get_or_insert(e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use endoplan_core::method::planner::StopReason;

    fn crossing(t: f64, x: f64, y: f64, kind: usize) -> Crossing {
        Crossing { t, x, y, kind: [CrossingKind::First, CrossingKind::Second][kind] }
    }

    #[test]
    fn nearby_crossings_share_one_label() {
        let c = [crossing(0.249, -0.05, -0.06, 0), crossing(1.629, 0.95, 0.97, 0), crossing(1.954, 1.0, 1.02, 1)];
        let watch = Some(Watch { name: "pole", margin: "|sin q4|", kinds: [("N", "North Pole"), ("S", "South Pole")] });
        let l = crossing_labels(&c, watch);
        assert_eq!(l.len(), 2);
        assert_eq!(l[0].1, "N t*=0.249");
        assert_eq!(l[1].1, "N t*=1.629 · S t*=1.954");
        assert!((l[1].0[0] - 0.975).abs() < 1e-12 && (l[1].0[1] - 0.995).abs() < 1e-12);
    }

    #[test]
    fn outcomes_read_in_a_few_words() {
        assert_eq!(outcome_text(Status::Converged, None, 479), "converged in 479");
        let cap = StopReason::IterationCap { max_iter: 2000 };
        assert_eq!(outcome_text(Status::NotConverged, Some(&cap), 2000), "cap 2000");
        let d = StopReason::Diverged { k: 7, detail: "x".into() };
        assert_eq!(outcome_text(Status::Failed, Some(&d), 7), "failed at 7: diverged");
    }

    #[test]
    fn run_colours_are_not_outcome_colours() {
        let outcome = [(40, 180, 60), (255, 150, 0), (230, 30, 30), (140, 20, 40)];
        for i in 0..4 {
            let c = run_color(i).to_array();
            for o in outcome {
                let d = (c[0] as i32 - o.0).abs() + (c[1] as i32 - o.1).abs() + (c[2] as i32 - o.2).abs();
                assert!(d > 120, "run colour {i} too close to an outcome colour");
            }
        }
    }
}
