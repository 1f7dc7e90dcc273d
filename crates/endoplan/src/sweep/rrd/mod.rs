//! The sweep's Rerun recording (`--save FILE.rrd`): for each algorithm, side by side, a top-down
//! x–y map (`/ALG`, a 3D view looking straight down, x right, y up) of the targets coloured by outcome (green: converged without
//! a crossing of the watched set (the ball's poles); orange: converged through it; dark red: iteration cap; red: failed; magenta: failed where the flow ends on the watched set) with
//! the legend in the view and a label holding the figures (select a target), the final path of
//! every problem thin and darker in the same colour, the start, and on the `problem` timeline the
//! current problem ringed in white (`/ALG/current`). The maps are framed on the target region
//! with a margin, so that far-flung paths do not shrink it. Below: the iterations per problem
//! (`/plots/ALG`, one series per algorithm in its run colour), a histogram of the converged runs'
//! iterations per algorithm (`/histograms/ALG`, bars with their bin widths), and the summary. With
//! a swept third output coordinate (the ball's ψ) or several horizons, each layer is drawn beside the previous one, titled.
//! Outcome colours are never used for algorithms (run colours: [`run_color`]).
//!
//! With a pinned sweep (the explorer's sweep pin, [`send_with_pinned`]) its maps (`/pinned/ALG`,
//! "pinned · …") form a column left of the sweep's own, framed alike (one geometry for both
//! problem sets): two sweeps (guard off and on) side by side.

mod histogram;
mod summary;

use std::path::Path;

use rerun::blueprint::components::Eye3DKind;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
    TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::{
    BarChart, Color, LineStrips3D, Points3D, RecordingStream, Scalars, SeriesLines, TextDocument, ViewCoordinates,
};

use endoplan_core::method::planner::StopKind;
use endoplan_core::sweep::{Outcome, ProblemResult, RunRow};

use crate::output::atomic_file::AtomicFile;
use crate::output::recording::run_color;
use crate::output::recording::view_props::{self, BlueprintWithProperties, ViewProperty};
use crate::sweep::error::SweepError;
use crate::sweep::results::SweepResults;
pub use histogram::{histograms, Histogram};
use summary::{label, markdown, name, point};

/// The recording's entity paths, which the layout and the logging share.
mod entity {
    /// The iterations-per-problem plot, one series per algorithm beneath.
    pub const PLOTS: &str = "/plots";
    /// The histograms, one per algorithm beneath.
    pub const HISTOGRAMS: &str = "/histograms";
    /// The summary document.
    pub const SUMMARY: &str = "/summary";

    /// Algorithm `key`'s map (its paths, targets, start, legend, layer titles and current
    /// problem beneath).
    pub fn map(key: &str) -> String {
        format!("/{key}")
    }

    /// The map keys of a pinned sweep's algorithm `key`: `pinned/{key}`.
    pub fn pinned(key: &str) -> String {
        format!("pinned/{key}")
    }

    /// `sub` on algorithm `key`'s map.
    pub fn on_map(key: &str, sub: &str) -> String {
        format!("/{key}/{sub}")
    }

    /// Algorithm `key`'s series of iterations per problem.
    pub fn plot(key: &str) -> String {
        format!("{PLOTS}/{key}")
    }

    /// Algorithm `key`'s histogram.
    pub fn histogram(key: &str) -> String {
        format!("{HISTOGRAMS}/{key}")
    }
}

/// Colour of an outcome (never a run colour, [`run_color`]).
pub fn colour(o: Outcome) -> Color {
    match o {
        Outcome::Clean => Color::from_rgb(40, 180, 60),
        Outcome::ThroughWatched => Color::from_rgb(255, 150, 0),
        Outcome::Failed => Color::from_rgb(230, 30, 30),
        Outcome::NotConverged => Color::from_rgb(140, 20, 40),
    }
}

/// The outcomes in legend order, with their legend text.
pub const OUTCOMES: [(Outcome, &str); 4] = [
    (Outcome::Clean, "converged, no crossing"),
    (Outcome::ThroughWatched, "converged through the watched set"),
    (Outcome::NotConverged, "iteration cap"),
    (Outcome::Failed, "failed"),
];

/// Colour of a failed run whose flow ended on the watched set (`reason_kind`
/// `ends_on_watched_set`): its own, magenta, in the legend after [`OUTCOMES`].
pub fn ends_on_watched_colour() -> Color {
    Color::from_rgb(200, 60, 220)
}

/// The legend text of [`ends_on_watched_colour`].
pub const ENDS_ON_WATCHED: &str = "the flow ends on the watched set (θ*)";

/// A run's colour on the map: its outcome's, or [`ends_on_watched_colour`] for a flow that ended
/// on the watched set.
pub fn row_colour(r: &RunRow) -> Color {
    if r.json.reason_kind == Some(StopKind::EndsOnWatchedSet) {
        ends_on_watched_colour()
    } else {
        colour(r.outcome)
    }
}

/// A path's colour: its run's, darker, so that the targets stand out.
fn path_colour(r: &RunRow) -> Color {
    let [red, g, b, _] = row_colour(r).to_array();
    Color::from_rgb(red / 2, g / 2, b / 2)
}

/// Distinct layers — the target's coordinates after the first two (the ball's ψ) and T — in
/// order of first appearance, and each problem's layer.
fn layers(problems: &[ProblemResult]) -> Vec<usize> {
    let mut seen: Vec<(Vec<f64>, f64)> = Vec::new();
    problems
        .iter()
        .map(|p| {
            let key = (p.target.get(2..).unwrap_or(&[]).to_vec(), p.horizon);
            match seen.iter().position(|k| *k == key) {
                Some(i) => i,
                None => {
                    seen.push(key);
                    seen.len() - 1
                }
            }
        })
        .collect()
}

/// The target region: (min, max) of the targets' x and y.
fn region(problems: &[ProblemResult]) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in problems {
        for k in 0..2 {
            lo[k] = lo[k].min(p.target[k]);
            hi[k] = hi[k].max(p.target[k]);
        }
    }
    if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
        return ([0.0; 2], [1.0; 2]);
    }
    (lo, hi)
}

/// The map's geometry: the region, its size (at least 0.5 m), the offset in x between
/// (ψ, T) layers, and the radius of a target marker (a tenth of the typical spacing).
struct MapGeometry {
    lo: [f64; 2],
    size: f64,
    layer_dx: f64,
    radius: f32,
}

impl MapGeometry {
    fn of(problems: &[ProblemResult], layers: usize) -> Self {
        let (lo, hi) = region(problems);
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.5);
        let per_layer = (problems.len() as f64 / layers.max(1) as f64).sqrt().max(1.0);
        let radius = (size / per_layer / 10.0).clamp(0.003, 0.04) as f32;
        Self { lo, size, layer_dx: 1.5 * size, radius }
    }

    /// Map coordinates of ground point (x, y) in layer `l`: layers side by side in x.
    fn at(&self, l: usize, x: f64, y: f64) -> [f32; 3] {
        [(x + l as f64 * self.layer_dx) as f32, y as f32, 0.0]
    }

    /// The framing `[x0, y0, x1, y1]` of `layers` layers: the target region with a 25 % margin
    /// and room for the legend on the right; far-flung paths are left outside.
    fn bounds(&self, layers: usize) -> [f64; 4] {
        let m = 0.25 * self.size;
        let x1 = self.lo[0] + (layers.max(1) - 1) as f64 * self.layer_dx + self.size + m + 0.9 * self.size;
        [self.lo[0] - m, self.lo[1] - m, x1, self.lo[1] + self.size + m]
    }

    /// A camera looking straight down on the framing (x to the right, y up on the screen), high
    /// enough for the viewer's field of view to hold it in a view about `aspect` times wider
    /// than tall (1.5 for the maps of one sweep side by side).
    fn eye(&self, layers: usize, aspect: f64) -> EyeControls3D {
        let [x0, y0, x1, y1] = self.bounds(layers);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let h = ((x1 - x0) / aspect).max(y1 - y0);
        EyeControls3D::new()
            .with_kind(Eye3DKind::Orbital)
            .with_look_target([cx as f32, cy as f32, 0.0])
            .with_position([cx as f32, (cy - 1e-3 * h) as f32, h as f32])
            .with_eye_up([0.0, 1.0, 0.0])
    }
}

/// The run's entity path segment (its name with `+` as `-`, as in the single run).
fn key(results: &SweepResults, a: usize) -> String {
    results.summary.algorithms.get(a).map_or_else(|| "run".to_string(), |s| s.name.replace('+', "-"))
}

/// The title of algorithm `a`'s map view.
fn map_title(results: &SweepResults, a: usize) -> String {
    format!("{}: targets by outcome (top view, x →, y ↑)", name(results, a))
}

/// The title of a pinned sweep's algorithm `a`'s map view.
fn pinned_title(pinned: &SweepResults, a: usize) -> String {
    format!("pinned · {}: targets by outcome", name(pinned, a))
}

/// The map views: the pinned sweep's (if any), then the algorithms', with their titles.
fn map_views(results: &SweepResults, pinned: Option<&SweepResults>) -> Vec<(String, String)> {
    let mut views: Vec<(String, String)> = Vec::new();
    if let Some(p) = pinned {
        let n = p.summary.algorithms.len();
        views.extend((0..n).map(|a| (pinned_title(p, a), entity::map(&entity::pinned(&key(p, a))))));
    }
    let n = results.summary.algorithms.len();
    views.extend((0..n).map(|a| (map_title(results, a), entity::map(&key(results, a)))));
    views
}

/// The layout: the (pinned sweep's and) algorithms' maps side by side, plots and summary below,
/// side panels collapsed; each map framed on the target region.
fn blueprint(
    results: &SweepResults,
    geometry: &MapGeometry,
    layers: usize,
    pinned: Option<&SweepResults>,
) -> BlueprintWithProperties {
    let n = results.summary.algorithms.len();
    let views = map_views(results, pinned);
    let view = |(title, origin): &(String, String)| -> ContainerLike {
        Spatial3DView::new(title.clone()).with_origin(origin.clone()).into()
    };
    // With a pinned sweep: its maps in a column on the left, the sweep's on the right, each
    // algorithm's pair side by side.
    let pinned_n = pinned.map_or(0, |p| p.summary.algorithms.len());
    let (left, right) = views.split_at(pinned_n.min(views.len()));
    let maps: Vec<ContainerLike> = if pinned.is_some() {
        let column = |v: &[(String, String)]| -> ContainerLike { Vertical::new(v.iter().map(view)).into() };
        vec![column(left), column(right)]
    } else {
        views.iter().map(view).collect()
    };
    let rows = if pinned.is_some() { pinned_n.max(n).max(1) } else { 1 };
    let mut below: Vec<ContainerLike> =
        vec![TimeSeriesView::new("iterations per problem").with_origin(entity::PLOTS).into()];
    for a in 0..n {
        below.push(
            BarChartView::new(format!("iterations of converged runs: {}", name(results, a)))
                .with_origin(entity::histogram(&key(results, a)))
                .into(),
        );
    }
    below.push(TextDocumentView::new("summary").with_origin(entity::SUMMARY).into());
    // The summary gets as much width as the plots together.
    let mut shares = vec![1.0f32; below.len() - 1];
    shares.push(below.len() as f32 - 1.0);
    let blueprint = Blueprint::new(
        Vertical::new([Horizontal::new(maps).into(), Horizontal::new(below).with_column_shares(shares).into()])
            .with_row_shares([3.0f32, 2.0]),
    )
    .with_time_panel(TimePanel::new().with_timeline("problem").with_state(PanelState::Collapsed))
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_auto_layout(false)
    .with_auto_views(false);
    // Beside a pinned sweep the maps are in two columns of `rows`: wider views than one row's.
    let eye = geometry.eye(layers, 1.5 * rows as f64);
    let properties = views.iter().map(|(title, _)| ViewProperty::new(title.clone(), "EyeControls3D", &eye)).collect();
    BlueprintWithProperties { blueprint, properties }
}

/// The static map of algorithm `a` under `/{k}`: paths (thin, darker), targets, start, legend,
/// layer titles.
fn log_map(
    rec: &RecordingStream,
    (results, a, k): (&SweepResults, usize, &str),
    g: &MapGeometry,
    layer: &[usize],
) -> Result<(), rerun::RecordingStreamError> {
    let rows: Vec<(usize, &ProblemResult, &RunRow)> =
        results.problems.iter().enumerate().filter_map(|(i, p)| p.runs.get(a).map(|r| (i, p, r))).collect();
    rec.log_static(
        entity::on_map(&k, "paths"),
        &LineStrips3D::new(rows.iter().map(|(i, _, r)| {
            let l = layer[*i];
            r.ground_path.iter().map(move |&[x, y]| g.at(l, f64::from(x), f64::from(y))).collect::<Vec<_>>()
        }))
        .with_colors(rows.iter().map(|(_, _, r)| path_colour(r)))
        .with_radii([rerun::Radius::new_ui_points(0.6)]),
    )?;
    rec.log_static(
        entity::on_map(&k, "targets"),
        &Points3D::new(rows.iter().map(|(i, p, _)| g.at(layer[*i], p.target[0], p.target[1])))
            .with_colors(rows.iter().map(|(_, _, r)| row_colour(r)))
            .with_radii([g.radius])
            .with_labels(rows.iter().map(|(i, p, _)| label(*i, p, a)))
            .with_show_labels(false),
    )?;
    let mut starts: Vec<[f32; 3]> = rows.iter().map(|(i, p, _)| g.at(layer[*i], p.q0[0], p.q0[1])).collect();
    starts.dedup();
    rec.log_static(
        entity::on_map(&k, "start"),
        &Points3D::new(starts)
            .with_colors([Color::from_rgb(230, 230, 230)])
            .with_radii([1.5 * g.radius])
            .with_labels(["start"]),
    )?;
    let n_layers = layer.iter().max().map_or(1, |m| m + 1);
    let [_, _, x1, y1] = g.bounds(n_layers);
    let step = 0.09 * g.size;
    let legend_x = (x1 - 0.5 * g.size) as f32;
    let legend: Vec<[f32; 3]> =
        (0..=OUTCOMES.len()).map(|j| [legend_x, (y1 - 0.2 * g.size - j as f64 * step) as f32, 0.0]).collect();
    rec.log_static(
        entity::on_map(&k, "legend"),
        &Points3D::new(legend)
            .with_colors(OUTCOMES.iter().map(|(o, _)| colour(*o)).chain([ends_on_watched_colour()]))
            .with_labels(OUTCOMES.iter().map(|(_, t)| *t).chain([ENDS_ON_WATCHED]))
            .with_radii([rerun::Radius::new_ui_points(5.0)])
            .with_show_labels(true),
    )?;
    log_layer_titles(rec, k, results, g, layer)
}

/// With several layers (the ball's ψ, T) side by side: a title above each.
fn log_layer_titles(
    rec: &RecordingStream,
    k: &str,
    results: &SweepResults,
    g: &MapGeometry,
    layer: &[usize],
) -> Result<(), rerun::RecordingStreamError> {
    let mut titles: Vec<(usize, String)> = Vec::new();
    for (i, p) in results.problems.iter().enumerate() {
        if !titles.iter().any(|(l, _)| *l == layer[i]) {
            let rest = p.target.get(2..).unwrap_or(&[]);
            let title = if rest.is_empty() {
                format!("T = {}", p.horizon)
            } else {
                format!("y3.. = {}, T = {}", point(rest), p.horizon)
            };
            titles.push((layer[i], title));
        }
    }
    if titles.len() < 2 {
        return Ok(());
    }
    rec.log_static(
        entity::on_map(k, "layers"),
        &Points3D::new(titles.iter().map(|(l, _)| g.at(*l, g.lo[0] + 0.5 * g.size, g.lo[1] + g.size + 0.22 * g.size)))
            .with_labels(titles.iter().map(|(_, t)| t.clone()))
            .with_radii([rerun::Radius::new_ui_points(0.5)])
            .with_show_labels(true),
    )
}

/// The maps' geometry and the layers: of the sweep's problems and the pinned sweep's together.
fn geometry(results: &SweepResults, pinned: Option<&SweepResults>) -> (MapGeometry, usize) {
    let mut problems = results.problems.clone();
    problems.extend(pinned.into_iter().flat_map(|p| p.problems.iter().cloned()));
    let n_layers = [Some(results), pinned]
        .into_iter()
        .flatten()
        .map(|r| layers(&r.problems).into_iter().max().map_or(1, |m| m + 1))
        .max()
        .unwrap_or(1);
    (MapGeometry::of(&problems, n_layers), n_layers)
}

fn log_all(
    rec: &RecordingStream,
    results: &SweepResults,
    pinned: Option<&SweepResults>,
) -> Result<(), rerun::RecordingStreamError> {
    let problems = &results.problems;
    let layer = layers(problems);
    let (g, _) = geometry(results, pinned);
    if let Some(p) = pinned {
        let pinned_layer = layers(&p.problems);
        for a in 0..p.summary.algorithms.len() {
            let k = entity::pinned(&key(p, a));
            rec.log_static(entity::map(&k), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
            log_map(rec, (p, a, &k), &g, &pinned_layer)?;
        }
    }
    let n_alg = results.summary.algorithms.len();
    for a in 0..n_alg {
        rec.log_static(entity::map(&key(results, a)), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        log_map(rec, (results, a, &key(results, a)), &g, &layer)?;
    }
    for a in 0..n_alg {
        rec.log_static(
            entity::plot(&key(results, a)),
            &SeriesLines::new().with_colors([run_color(a)]).with_names([name(results, a)]),
        )?;
    }
    for (i, p) in problems.iter().enumerate() {
        rec.set_time_sequence("problem", i as i64);
        for (a, r) in p.runs.iter().enumerate() {
            rec.log(entity::plot(&key(results, a)), &Scalars::new([r.json.iterations as f64]))?;
            // The current problem, highlighted on its map.
            rec.log(
                entity::on_map(&key(results, a), "current"),
                &Points3D::new([{
                    let [x, y, _] = g.at(layer[i], p.target[0], p.target[1]);
                    [x, y, -2.3 * g.radius]
                }])
                .with_colors([Color::from_rgb(255, 255, 255)])
                .with_radii([2.2 * g.radius])
                .with_labels([format!("#{i} {}: {} it", r.outcome.word(), r.json.iterations)])
                .with_show_labels(true),
            )?;
        }
    }
    rec.reset_time();
    if let Some(h) = histograms(results) {
        for (a, c) in h.counts.iter().enumerate() {
            rec.log_static(
                entity::histogram(&key(results, a)),
                &BarChart::new(c.as_slice())
                    .with_abscissa(h.starts.as_slice())
                    .with_widths(vec![h.width as f32; c.len()])
                    .with_color(run_color(a)),
            )?;
        }
    }
    rec.log_static(entity::SUMMARY, &TextDocument::from_markdown(markdown(results)))?;
    if let Some(plan) = &results.meta.plan {
        // The recording carries its plan (`endoplan sweep --plan out.rrd` runs it again).
        rec.log_static(crate::output::PLAN_ENTITY, &TextDocument::new(toml::to_string(plan).unwrap_or_default()))?;
    }
    Ok(())
}

/// The sweep recording's application id (the single run's is "endoplan").
pub const APPLICATION_ID: &str = "endoplan-sweep";

/// Sends the sweep's layout and everything it shows (maps, plots, histograms, summary) into
/// `rec`, a stream of application id [`APPLICATION_ID`] (a file, or the explorer's viewer).
pub fn send(rec: &RecordingStream, results: &SweepResults) -> Result<(), String> {
    send_with_pinned(rec, results, None)
}

/// [`send`], with the maps of the `pinned` sweep (if any) beside the sweep's own, under
/// `/pinned/ALG`.
pub fn send_with_pinned(
    rec: &RecordingStream,
    results: &SweepResults,
    pinned: Option<&SweepResults>,
) -> Result<(), String> {
    let (g, n_layers) = geometry(results, pinned);
    view_props::send(rec, APPLICATION_ID, &blueprint(results, &g, n_layers, pinned))?;
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
    log_all(rec, results, pinned).map_err(|e| e.to_string())
}

/// Writes the recording to `path` atomically ([`AtomicFile`]: a uniquely named temporary file
/// beside it, which the Rerun file sink writes; once the stream is flushed and closed the file is
/// synced and renamed). The application id is "endoplan-sweep", not the single run's "endoplan",
/// so the viewer keeps a separate default layout for each (which is why [`crate::output::sinks::open`],
/// fixed to "endoplan", is not used here).
pub fn save(path: &Path, results: &SweepResults) -> Result<(), SweepError> {
    let write_error = |detail: String| SweepError::Write { path: path.display().to_string(), detail };
    let file = AtomicFile::create(path).map_err(|e| write_error(e.to_string()))?;
    let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .save(file.temp_path())
        .map_err(|e| write_error(e.to_string()))?;
    send(&rec, results).map_err(write_error)?;
    rec.flush_blocking().map_err(|e| write_error(e.to_string()))?;
    // The footer is written when the last handle drops.
    drop(rec);
    file.commit().map_err(|e| write_error(e.to_string()))
}
