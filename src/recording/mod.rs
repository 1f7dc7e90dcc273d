//! The Rerun recording of a planning session: every θ-iteration of both algorithms, side by side.
//!
//! Entity paths, for ALG in `pinv`, `dc` (the same sub-paths for both):
//!
//! | path | what | timeline |
//! |---|---|---|
//! | `/ALG/path` | the ball's centre path (x, y, R), a 3D line strip | `iteration`; the final one at `t` = 0 |
//! | `/ALG/ball` | Transform3D: centre and orientation (a `glam::Quat`) at the end of the path | `iteration`; the final run animated on `t` |
//! | `/ALG/ball/mesh` | sphere of radius R, octant pattern, red North / blue South cap | static |
//! | `/ALG/poles` | pole crossings on the ground, labelled `N t*=…` / `S t*=…` (empty when none) | `iteration`; final at `t` = 0 |
//! | `/ALG/start`, `/ALG/target` | start and target markers (target heading as an arrow) | static |
//! | `/ALG/ground` | a ground grid | static |
//! | `/ALG/curves/{q1,q2,q4,q5}`, `/ALG/controls/{u1,u2}` | Fig. 2 curves of the iteration, 2D line strips | `iteration` |
//! | `/ALG/curves/frame/{position,angles}/…`, `/ALG/controls/frame/controls/…` | panel frames, value labels | `iteration` |
//! | `/ALG/metrics/{error_norm,log10_error,min_abs_sin_q4,sigma_min,condition,step_norm}` | scalars | `iteration` |
//! | `/ALG/status` | how the run ended (TextLog) | `iteration` = K |
//! | `/summary` | parameters and the summary table (markdown) | static |
//!
//! The `iteration` timeline: value k shows the state λ_k (k updates applied), k = 0..=K where K is
//! the run's `iterations` in the summary, so each algorithm has K + 1 values. `condition` and
//! `step_norm` (‖Δλ‖ = ‖λ_{k+1} − λ_k‖) exist only on iterations where a step was taken (not on
//! the last). If the evaluation of λ_K itself failed (non-finite path, singular F), iteration K
//! holds only `/ALG/status`.
//!
//! Size: the per-iteration curves and paths are decimated to at most [`MAX_CURVE_POINTS`] points
//! (every ⌈(N+1)/300⌉-th RK4 sample plus the last; 251 points for the default N = 1000), so the
//! size grows linearly with the number of iterations and only weakly with N. Measured (pinv only,
//! tol 1e-13 so that it never stops early): ≈ 0.4 MB fixed (meshes, blueprint, summary, the final
//! animation) plus ≈ 11 kB per iteration while λ still moves (K = 100: 1.5 MB, K = 400: 4.8 MB),
//! less once the iterates settle (K = 1600: 7.7 MB); for K = 400 and N = 100, 300, 1000, 4000,
//! 20000: 2.1, 3.0, 4.8, 5.8, 7.2 MB. The paper's problem (pinv 479 + dc 4 iterations) is 5.7 MB.
//! The final solution on `t` is decimated to at most [`MAX_FRAMES`] frames and sent with
//! `send_columns`; the per-iteration data is logged row by row (about 20 rows per iteration,
//! batched into chunks by the SDK), so a spawned viewer shows the run live.
//!
//! Each 2D panel of curves is scaled to the value range of its own iteration (so the whole curve
//! is always visible): its frame is labelled with the top and bottom values, a zero line
//! is drawn when 0 is in range, and time runs left to right over [0, T]. Rerun's 2D views point
//! y down, so the stored y coordinates are flipped panel coordinates, not the raw values.

pub mod blueprint;
pub mod mesh;

use std::fmt::Write as _;
use std::ops::ControlFlow;

use nalgebra::SVector;
use rerun::{
    Arrows3D, AsComponents, Color, LineStrips2D, LineStrips3D, Mesh3D, Points2D, Points3D, RecordingStream, Scalars,
    SeriesLines, SeriesPoints, TextDocument, TextLog, TimeColumn, Transform3D,
};

use crate::ball::RollingBall;
use crate::config::Config;
use crate::orientation::orientation_of_state;
use crate::planner::RunSpec;
use crate::poles::{Crossing, Pole};
use crate::report::{status_word, ProblemJson, RunJson};
use crate::session::{BallIteration, BallRun, Recorder};

/// Most points per logged curve or path of one iteration.
pub const MAX_CURVE_POINTS: usize = 300;
/// Most frames of the final-solution animation on the `t` timeline.
pub const MAX_FRAMES: usize = 400;

/// Width of a curve panel (t over [0, T]) in 2D view units.
const PANEL_W: f32 = 1.5;
/// Height of a curve panel.
const PANEL_H: f32 = 1.0;
/// Gap between panels.
const PANEL_GAP: f32 = 0.45;

/// The colour of an algorithm (pinv orange, dc teal), also used for its error series.
pub fn algorithm_color(key: &str) -> Color {
    if key == "pinv" {
        Color::from_rgb(240, 140, 30)
    } else {
        Color::from_rgb(40, 180, 170)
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

/// One panel of Fig. 2 curves: its entity base, title, and curves (name, colour, values).
struct Panel<'a> {
    base: String,
    frame: &'a str,
    slot: usize,
    title: &'a str,
    curves: Vec<(&'a str, Color, Vec<f64>)>,
}

/// Logs every iteration and run of a session to a Rerun stream.
pub struct RerunRecorder {
    rec: RecordingStream,
    radius: f64,
    horizon: f64,
    problem: ProblemJson,
    runs: Vec<RunJson>,
    last_logged: Option<usize>,
    /// The first logging error (logging goes on; the session reports it once).
    pub error: Option<String>,
}

impl RerunRecorder {
    /// A recorder for `config`'s session on `rec`; logs the static entities at once.
    pub fn new(rec: RecordingStream, config: &Config) -> Self {
        let mut me = Self {
            rec,
            radius: RollingBall::default().radius,
            horizon: config.problem.horizon,
            problem: ProblemJson::new(config),
            runs: Vec::new(),
            last_logged: None,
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
        [x as f32, y as f32, self.radius as f32]
    }

    fn log_static(&mut self, config: &Config) {
        let q0 = config.problem.q0;
        let yd = config.problem.target;
        let r = self.radius as f32;
        let mesh = mesh::sphere(r);
        let (lo_x, hi_x) = (q0[0].min(yd[0]) - 0.25, q0[0].max(yd[0]) + 0.25);
        let (lo_y, hi_y) = (q0[1].min(yd[1]) - 0.25, q0[1].max(yd[1]) + 0.25);
        let mut grid = Vec::new();
        let steps = 10;
        for i in 0..=steps {
            let f = i as f64 / steps as f64;
            let x = lo_x + f * (hi_x - lo_x);
            let y = lo_y + f * (hi_y - lo_y);
            grid.push(vec![[x as f32, lo_y as f32, 0.0], [x as f32, hi_y as f32, 0.0]]);
            grid.push(vec![[lo_x as f32, y as f32, 0.0], [hi_x as f32, y as f32, 0.0]]);
        }
        for run in &config.runs {
            let key = run.key();
            let key = key.as_str();
            let res = self.rec.log_static(
                format!("/{key}/ball/mesh"),
                &Mesh3D::new(mesh.positions.iter().copied())
                    .with_vertex_normals(mesh.normals.iter().copied())
                    .with_vertex_colors(mesh.colors.iter().copied())
                    .with_triangle_indices(mesh.triangles.iter().copied()),
            );
            self.note(res);
            let res = self.rec.log_static(
                format!("/{key}/ground"),
                &LineStrips3D::new(grid.clone()).with_colors([Color::from_rgb(90, 90, 90)]).with_radii([0.002]),
            );
            self.note(res);
            let res = self.rec.log_static(
                format!("/{key}/start"),
                &Points3D::new([self.ground_point(q0[0], q0[1])])
                    .with_labels(["start"])
                    .with_colors([Color::from_rgb(60, 200, 60)])
                    .with_radii([0.03]),
            );
            self.note(res);
            let heading = [(0.25 * yd[2].cos()) as f32, (0.25 * yd[2].sin()) as f32, 0.0];
            let res = self.rec.log_static(
                format!("/{key}/target"),
                &Points3D::new([self.ground_point(yd[0], yd[1])])
                    .with_labels([format!("target ψ={:.3}", yd[2])])
                    .with_colors([Color::from_rgb(230, 60, 220)])
                    .with_radii([0.03]),
            );
            self.note(res);
            let res = self.rec.log_static(
                format!("/{key}/target/heading"),
                &Arrows3D::from_vectors([heading])
                    .with_origins([self.ground_point(yd[0], yd[1])])
                    .with_colors([Color::from_rgb(230, 60, 220)]),
            );
            self.note(res);
            let color = algorithm_color(key);
            for (name, what) in [
                ("error_norm", "‖e‖"),
                ("log10_error", "log10 ‖e‖"),
                ("min_abs_sin_q4", "min |sin q4|"),
                ("sigma_min", "σ_min(J)"),
                ("condition", "cond"),
                ("step_norm", "‖Δλ‖"),
                ("damping", "μ"),
            ] {
                // Lines and markers: a run of a few iterations (the DC failing early) stays visible
                // next to one of hundreds.
                let label = format!("{key} {what}");
                let res = self.rec.log_static(
                    format!("/{key}/metrics/{name}"),
                    &[
                        &SeriesLines::new().with_names([label.clone()]).with_colors([color]) as &dyn AsComponents,
                        &SeriesPoints::new().with_names([label]).with_colors([color]).with_marker_sizes([3.0]),
                    ],
                );
                self.note(res);
            }
        }
        self.log_summary();
    }

    fn log_summary(&mut self) {
        let text = summary_markdown(&self.problem, &self.runs);
        let res =
            self.rec.log_static("/summary", &TextDocument::new(text).with_media_type(rerun::MediaType::markdown()));
        self.note(res);
    }

    fn crossing_points(&self, crossings: &[Crossing]) -> Points3D {
        let pos: Vec<[f32; 3]> = crossings.iter().map(|c| [c.x as f32, c.y as f32, 0.002]).collect();
        let labels: Vec<String> = crossings.iter().map(|c| format!("{} t*={:.3}", c.pole.letter(), c.t)).collect();
        let colors: Vec<Color> = crossings
            .iter()
            .map(|c| match c.pole {
                Pole::North => Color::from_rgb(220, 30, 30),
                Pole::South => Color::from_rgb(30, 80, 230),
            })
            .collect();
        Points3D::new(pos).with_labels(labels).with_colors(colors).with_radii([0.025])
    }

    fn path_strip(&self, trajectory: &[SVector<f64, 5>], color: Color) -> LineStrips3D {
        let idx = decimate(trajectory.len(), MAX_CURVE_POINTS);
        let pts: Vec<[f32; 3]> = idx.iter().map(|&j| self.ground_point(trajectory[j][0], trajectory[j][1])).collect();
        LineStrips3D::new([pts]).with_colors([color]).with_radii([0.006])
    }

    fn log_panel(&mut self, panel: &Panel<'_>, dt: f64, idx: &[usize]) {
        let x0 = panel.slot as f32 * (PANEL_W + PANEL_GAP);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, _, v) in &panel.curves {
            for &j in idx {
                if v[j].is_finite() {
                    lo = lo.min(v[j]);
                    hi = hi.max(v[j]);
                }
            }
        }
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        if hi - lo < 1e-9 {
            (lo, hi) = (lo - 0.5, hi + 0.5);
        }
        let pad = 0.05 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        let to_y = |v: f64| ((hi - v) / (hi - lo)) as f32 * PANEL_H;
        let horizon = self.horizon;
        let to_x = |t: f64| x0 + (t / horizon) as f32 * PANEL_W;
        for (name, color, v) in &panel.curves {
            let pts: Vec<[f32; 2]> =
                idx.iter().filter(|&&j| v[j].is_finite()).map(|&j| [to_x(j as f64 * dt), to_y(v[j])]).collect();
            let res = self.rec.log(
                format!("{}/{name}", panel.base),
                &LineStrips2D::new([pts]).with_colors([*color]).with_radii([rerun::Radius::new_ui_points(1.5)]),
            );
            self.note(res);
        }
        let frame_color = Color::from_rgb(150, 150, 150);
        let mut lines = vec![vec![[x0, 0.0], [x0 + PANEL_W, 0.0], [x0 + PANEL_W, PANEL_H], [x0, PANEL_H], [x0, 0.0]]];
        if lo < 0.0 && hi > 0.0 {
            lines.push(vec![[x0, to_y(0.0)], [x0 + PANEL_W, to_y(0.0)]]);
        }
        let res = self.rec.log(
            format!("{}/frame/{}", panel.base, panel.frame),
            &LineStrips2D::new(lines).with_colors([frame_color]).with_radii([rerun::Radius::new_ui_points(0.5)]),
        );
        self.note(res);
        let names: Vec<String> = panel.curves.iter().map(|(name, _, _)| name.to_string()).collect::<Vec<_>>();
        let mut labels = vec![
            format!("{}: {}", panel.title, names.join(" red, ") + " blue"),
            format!("{hi:.3}"),
            format!("{lo:.3}"),
            format!("t: 0 → {} s", self.horizon),
        ];
        let mut pts = vec![[x0 + 0.5 * PANEL_W, -0.1], [x0, 0.0], [x0, PANEL_H], [x0 + 0.5 * PANEL_W, PANEL_H + 0.1]];
        let mut colors = vec![frame_color; 4];
        if lo < 0.0 && hi > 0.0 {
            labels.push("0".into());
            pts.push([x0 + PANEL_W, to_y(0.0)]);
            colors.push(frame_color);
        }
        let res = self.rec.log(
            format!("{}/frame/{}/labels", panel.base, panel.frame),
            &Points2D::new(pts).with_labels(labels).with_colors(colors).with_radii([rerun::Radius::new_ui_points(3.0)]),
        );
        self.note(res);
    }

    fn log_scalar(&mut self, key: &str, name: &str, v: Option<f64>) {
        if let Some(v) = v.filter(|v| v.is_finite()) {
            let res = self.rec.log(format!("/{key}/metrics/{name}"), &Scalars::single(v));
            self.note(res);
        }
    }
}

/// The markdown of `/summary`: the problem's parameters and one row per finished run.
pub fn summary_markdown(p: &ProblemJson, runs: &[RunJson]) -> String {
    let mut s = String::new();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ");
    let _ = writeln!(s, "# endoplan: the {}\n", p.system);
    let _ = writeln!(s, "| parameter | value |\n|---|---|");
    let _ = writeln!(s, "| q0 = (x, y, φ, θ, ψ) | ({}) |", list(&p.q0));
    let _ = writeln!(s, "| target y_d = (x, y, ψ) | ({}) |", list(&p.target));
    let _ = writeln!(s, "| horizon T | {} |", p.horizon);
    let _ = writeln!(s, "| harmonics h (s = {}) | {} |", p.parameters, p.harmonics);
    let _ = writeln!(s, "| RK4 steps N | {} |", p.steps);
    let _ = writeln!(s, "| γ, tol, max iter | {}, {:e}, {} |", p.gamma, p.tol, p.max_iter);
    let _ = writeln!(s, "| λ0 | ({}) |\n", list(&p.lambda0));
    if runs.is_empty() {
        let _ = writeln!(s, "_running…_");
        return s;
    }
    let _ = writeln!(
        s,
        "| algorithm | status | iterations | final ‖e‖ | crossings | min \\|sin q4\\| | path length | ∫\\|u\\|² | time [s] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let crossings: Vec<String> = r.crossings.iter().map(|c| format!("{} {:.3}", c.pole.letter(), c.t)).collect();
        let _ = writeln!(
            s,
            "| {} ({}) | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.3} |",
            r.name,
            r.variant,
            status_word(r.status),
            r.iterations,
            r.final_error.map_or("—".into(), |e| format!("{e:.3e}")),
            if crossings.is_empty() { "0".into() } else { format!("{}: {}", crossings.len(), crossings.join(", ")) },
            r.min_abs_sin_q4.map_or("—".into(), |m| format!("{m:.3e}")),
            r.path_length,
            r.control_energy,
            r.wall_time_s,
        );
    }
    for r in runs {
        if let Some(reason) = &r.reason {
            let _ = writeln!(s, "\n**{}**: {reason}", r.name);
        }
    }
    s
}

impl Recorder for RerunRecorder {
    fn iteration(&mut self, run: &RunSpec, record: &BallIteration<'_>) -> ControlFlow<()> {
        let key = run.key();
        let key = key.as_str();
        let color = algorithm_color(key);
        self.rec.set_time_sequence("iteration", record.index as i64);
        self.last_logged = Some(record.index);
        let traj = record.trajectory;

        let strip = self.path_strip(traj, color);
        let res = self.rec.log(format!("/{key}/path"), &strip);
        self.note(res);
        if let Some(q) = traj.last() {
            let res = self.rec.log(
                format!("/{key}/ball"),
                &Transform3D::from_translation_rotation(self.ground_point(q[0], q[1]), orientation_of_state(q)),
            );
            self.note(res);
        }
        let poles = self.crossing_points(record.crossings);
        let res = self.rec.log(format!("/{key}/poles"), &poles);
        self.note(res);

        let idx = decimate(traj.len(), MAX_CURVE_POINTS);
        let col = |i: usize| traj.iter().map(|q| q[i]).collect::<Vec<_>>();
        let ctl = |i: usize| record.controls.iter().map(|u| u[i]).collect::<Vec<_>>();
        let (c1, c2) = (Color::from_rgb(230, 80, 80), Color::from_rgb(80, 130, 240));
        let panels = [
            Panel {
                base: format!("/{key}/curves"),
                frame: "position",
                slot: 0,
                title: "position [m]",
                curves: vec![("q1", c1, col(0)), ("q2", c2, col(1))],
            },
            Panel {
                base: format!("/{key}/curves"),
                frame: "angles",
                slot: 1,
                title: "angles [rad]",
                curves: vec![("q4", c1, col(3)), ("q5", c2, col(4))],
            },
            Panel {
                base: format!("/{key}/controls"),
                frame: "controls",
                slot: 2,
                title: "controls",
                curves: vec![("u1", c1, ctl(0)), ("u2", c2, ctl(1))],
            },
        ];
        for p in &panels {
            self.log_panel(p, record.dt, &idx);
        }

        self.log_scalar(key, "error_norm", Some(record.error_norm));
        self.log_scalar(key, "log10_error", Some(record.error_norm.log10()));
        self.log_scalar(key, "min_abs_sin_q4", record.min_abs_sin);
        self.log_scalar(key, "sigma_min", Some(record.sigma_min));
        self.log_scalar(key, "condition", record.condition);
        self.log_scalar(key, "step_norm", record.step_norm);
        self.log_scalar(key, "damping", record.damping);
        ControlFlow::Continue(())
    }

    fn finished(&mut self, run: &BallRun) {
        let key = run.spec.key();
        let key = key.as_str();
        let color = algorithm_color(key);
        let json = RunJson::new(run);
        let status = match &run.reason {
            Some(r) => format!("{}: {} — {r}", key, status_word(run.status)),
            None => format!("{}: {} after {} iterations", key, status_word(run.status), run.iterations),
        };
        self.rec.set_time_sequence("iteration", run.iterations as i64);
        let level = if run.status == crate::planner::Status::Converged { "INFO" } else { "WARN" };
        let res = self.rec.log(format!("/{key}/status"), &TextLog::new(status).with_level(level));
        self.note(res);
        self.last_logged = None;
        self.rec.reset_time();

        // The final solution on the duration timeline `t`: path and crossings at t = 0, the ball
        // at every frame.
        if !run.trajectory.is_empty() {
            self.rec.set_duration_secs("t", 0.0);
            let strip = self.path_strip(&run.trajectory, color);
            let res = self.rec.log(format!("/{key}/path"), &strip);
            self.note(res);
            let poles = self.crossing_points(&run.crossings);
            let res = self.rec.log(format!("/{key}/poles"), &poles);
            self.note(res);
            self.rec.reset_time();

            let idx = decimate(run.trajectory.len(), MAX_FRAMES);
            let times: Vec<f64> = idx.iter().map(|&j| j as f64 * run.dt).collect();
            let translations: Vec<[f32; 3]> =
                idx.iter().map(|&j| self.ground_point(run.trajectory[j][0], run.trajectory[j][1])).collect();
            let rotations: Vec<glam::Quat> = idx.iter().map(|&j| orientation_of_state(&run.trajectory[j])).collect();
            let columns = Transform3D::update_fields()
                .with_many_translation(translations)
                .with_many_quaternion(rotations)
                .columns_of_unit_batches();
            match columns {
                Ok(columns) => {
                    let res = self.rec.send_columns(
                        format!("/{key}/ball"),
                        [TimeColumn::new_duration_secs("t", times)],
                        columns,
                    );
                    self.note(res);
                }
                Err(e) => {
                    self.error.get_or_insert_with(|| e.to_string());
                }
            }
        }
        self.runs.push(json);
        self.log_summary();
    }
}
