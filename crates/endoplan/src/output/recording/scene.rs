//! The scene of each run ([`Scene`]): in 3D the ground grid, start and target (with the
//! target's heading), the path of the selected iterate, the body at its end, the crossings of
//! the watched set with their labels, the outcome label, and the final solution rolling on the
//! `t` timeline; in 2D the curve panels of the selected iterate ([`panels`]).

use nalgebra::SVector;
use rerun::components::{LineStrip3D, Position3D, Radius, ShowLabels, Text, Vector3D};
use rerun::{Arrows3D, AsComponents, Color, LineStrips3D, Points3D};

use endoplan_core::method::planner::{Run, Status};
use endoplan_core::model::{CrossingKind, Watch};
use endoplan_core::watch::Crossing;

use super::gather::Row;
use super::panels::{self, Panel};
use super::simplify::{simplify_path, PATH_TOLERANCE};
use super::stream::Stream;
use super::{body, entities};
use crate::output::presentation::drawing::Part;
use crate::output::presentation::Presentation;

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

/// What draws each run's scene: the system (it places the path and the markers, and says how it
/// is shown), its body's parts, and the curve panels' layout.
pub struct Scene<S, const N: usize, const M: usize, const R: usize> {
    system: S,
    /// The body's parts (their shapes are logged once, their poses per iterate).
    parts: Vec<Part>,
    /// Height of the drawn path above the ground (the ball's centre: R).
    height: f64,
    /// The horizon T (the curves' t axis).
    horizon: f64,
    /// Curve panels per row.
    columns: usize,
}

impl<S, const N: usize, const M: usize, const R: usize> Scene<S, N, M, R>
where
    S: Presentation<N, M, R>,
{
    /// The scene of `system`'s runs over the horizon `horizon`, `runs` of them side by side.
    pub fn new(system: S, horizon: f64, runs: usize) -> Self {
        let drawing = system.drawing();
        let (parts, height) = (drawing.parts(), drawing.lift());
        Self { system, parts, height, horizon, columns: panels::columns_for(runs) }
    }

    /// The system drawn.
    pub fn system(&self) -> &S {
        &self.system
    }

    fn ground_point(&self, x: f64, y: f64) -> [f32; 3] {
        [x as f32, y as f32, self.height as f32]
    }

    /// The drawn path's point of state `q`: its ground position, lifted (the ball's centre).
    fn centre_of(&self, q: &SVector<f64, N>) -> [f32; 3] {
        let [x, y] = self.system.ground_position(q);
        self.ground_point(x, y)
    }

    /// The static scene of run `key`: the body's shapes, the ground grid, start and target (with
    /// the target's heading), for the problem from `q0` to `yd`.
    pub fn log_static(&self, out: &mut Stream, key: &str, q0: &SVector<f64, N>, yd: &SVector<f64, R>) {
        let start = self.system.ground_position(q0);
        let goal = self.system.target_position(yd);
        let res = body::log_parts(out.rec(), key, &self.parts);
        out.note(res);
        let grid = LineStrips3D::new(ground_grid(start, goal)).with_colors([Color::from_rgb(90, 90, 90)]);
        out.log_static(entities::of(key, entities::GROUND), &grid.with_radii([0.002]));
        out.log_static(
            entities::of(key, entities::START),
            &Points3D::new([self.ground_point(start[0], start[1])])
                .with_labels(["start"])
                .with_colors([Color::from_rgb(60, 200, 60)])
                .with_radii([0.03]),
        );
        let target = [&Points3D::new([self.ground_point(goal[0], goal[1])])
            .with_labels(["target"])
            .with_colors([Color::from_rgb(230, 60, 220)])
            .with_radii([0.03]) as &dyn AsComponents];
        out.log_static(entities::of(key, entities::TARGET), &target);
        if let Some(h) = self.system.heading() {
            let heading = [(0.25 * yd[h].cos()) as f32, (0.25 * yd[h].sin()) as f32, 0.0];
            out.log_static(
                format!("{}/heading", entities::of(key, entities::TARGET)),
                &Arrows3D::from_vectors([heading])
                    .with_origins([self.ground_point(goal[0], goal[1])])
                    .with_colors([Color::from_rgb(230, 60, 220)]),
            );
        }
    }

    /// Crossing markers at the path's height, their arrows and their (clustered) labels.
    pub fn log_crossings(&self, out: &mut Stream, key: &str, crossings: &[Crossing]) {
        let path = entities::of(key, entities::CROSSINGS);
        let z = self.height as f32;
        let first = |c: &Crossing| c.kind == CrossingKind::First;
        let pos = crossings.iter().map(|c| Position3D::new(c.x as f32, c.y as f32, z)).collect();
        let radii = crossings
            .iter()
            .map(|c| Radius::from(if first(c) { FIRST_KIND_RADIUS } else { SECOND_KIND_RADIUS }))
            .collect();
        let colors: Vec<Color> = crossings.iter().map(|c| crossing_color(c.kind)).collect();
        out.send(
            Row::new(path.clone())
                .with::<Position3D>(Points3D::descriptor_positions(), pos)
                .with::<Radius>(Points3D::descriptor_radii(), radii)
                .with(Points3D::descriptor_colors(), colors.clone()),
        );
        let h = 0.12;
        let origins =
            crossings.iter().map(|c| Position3D::new(c.x as f32, c.y as f32, if first(c) { z } else { z + h }));
        let vectors = crossings.iter().map(|c| Vector3D::from([0.0, 0.0, if first(c) { h } else { -h }]));
        out.send(
            Row::new(format!("{path}/arrows"))
                .with(Arrows3D::descriptor_vectors(), vectors.collect())
                .with(Arrows3D::descriptor_origins(), origins.collect())
                .with(Arrows3D::descriptor_colors(), colors),
        );
        let labels = crossing_labels(crossings, self.system.watch());
        out.send(
            Row::new(format!("{path}/labels"))
                .with(
                    Points3D::descriptor_positions(),
                    labels.iter().map(|(p, _)| Position3D::new(p[0] as f32, p[1] as f32, z + LABEL_LIFT)).collect(),
                )
                .with(Points3D::descriptor_labels(), labels.iter().map(|(_, s)| Text::from(s.as_str())).collect())
                .with(Points3D::descriptor_colors(), vec![Color::from_rgb(255, 200, 200)])
                .with(Points3D::descriptor_radii(), vec![Radius::from(0.004)])
                .with(Points3D::descriptor_show_labels(), vec![ShowLabels::from(true)]),
        );
    }

    /// The path of one iterate of run number `run` (its colour), decimated to
    /// [`MAX_CURVE_POINTS`] and simplified at [`PATH_TOLERANCE`].
    pub fn log_path(&self, out: &mut Stream, key: &str, run: usize, trajectory: &[SVector<f64, N>]) {
        let idx = decimate(trajectory.len(), MAX_CURVE_POINTS);
        let pts = simplify_path(idx.iter().map(|&j| self.centre_of(&trajectory[j])).collect(), PATH_TOLERANCE);
        out.send(
            Row::new(entities::of(key, entities::PATH))
                .with_strips::<LineStrip3D, 3>(LineStrips3D::descriptor_strips(), &[pts])
                .with(LineStrips3D::descriptor_colors(), vec![run_color(run)])
                .with(LineStrips3D::descriptor_radii(), vec![Radius::new_ui_points(2.5)]),
        );
    }

    /// The body's parts posed at state `q`, at the current time.
    pub fn log_body(&self, out: &mut Stream, key: &str, q: &[f64]) {
        body::log_poses(out, key, &self.parts, &self.system.drawing().poses(q));
    }

    /// The body along the final solution `result` on the duration timeline `t` (at most
    /// [`MAX_FRAMES`] frames, sent as columns).
    pub fn send_final_frames(&self, out: &mut Stream, key: &str, result: &Run<N, M, R>) {
        let idx = decimate(result.trajectory.len(), MAX_FRAMES);
        let times: Vec<f64> = idx.iter().map(|&j| j as f64 * result.dt).collect();
        let drawing = self.system.drawing();
        let poses: Vec<_> = idx.iter().map(|&j| drawing.poses(result.trajectory[j].as_slice())).collect();
        let res = body::send_pose_columns(out.rec(), key, &self.parts, &times, &poses);
        out.note(res);
    }

    /// The label above the final body of `run` (at `q0` when it has no path): the run's name and
    /// how it ended, `outcome`, coloured by its status.
    pub fn outcome_label(&self, run: &Run<N, M, R>, q0: &SVector<f64, N>, outcome: &str) -> Points3D {
        let [x, y, _] = self.centre_of(run.trajectory.last().unwrap_or(q0));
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

    /// The curve panels of one path of run `key` (`dt`: its sample spacing): the system's state
    /// panels ([`Presentation::panels`]), then the controls.
    pub fn log_curves(&self, out: &mut Stream, key: &str, traj: &[SVector<f64, N>], ctl: &[SVector<f64, M>], dt: f64) {
        const COLOURS: [(u8, u8, u8); 3] = [(240, 90, 90), (90, 170, 250), (240, 200, 80)];
        let colour = |i: usize| {
            let (r, g, b) = COLOURS[i % COLOURS.len()];
            Color::from_rgb(r, g, b)
        };
        let idx = decimate(traj.len(), MAX_CURVE_POINTS);
        let cols = self.columns;
        let curves = entities::of(key, entities::CURVES);
        let pi_labels = self.system.watch().map_or(["", ""], |w| [w.kinds[0].0, w.kinds[1].0]);
        let state_panels = self.system.panels();
        let mut list: Vec<Panel<'_>> = state_panels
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
                    .map(|(c, &i)| {
                        let v = idx.iter().map(|&j| traj.get(j).map_or(f64::NAN, |q| q[i])).collect();
                        (panels::Q_NAMES[i], colour(c), v)
                    })
                    .collect(),
            })
            .collect();
        let names =
            (0..M).map(|i| format!("u{} ({})", i + 1, ["red", "blue", "yellow"][i % 3])).collect::<Vec<_>>().join(", ");
        list.push(Panel {
            base: entities::of(key, entities::CONTROLS),
            frame: "controls",
            slot: state_panels.len().min(panels::SLOTS - 1),
            cols,
            title: names,
            marks_pi: false,
            pi_labels,
            curves: (0..M)
                .map(|i| {
                    let v = idx.iter().map(|&j| ctl.get(j).map_or(f64::NAN, |u| u[i])).collect();
                    (panels::U_NAMES[i], colour(i), v)
                })
                .collect(),
        });
        for p in &list {
            panels::log_panel(out, p, dt, self.horizon, &idx);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
