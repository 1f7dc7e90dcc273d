//! The default layout sent with every recording: one column per run (1 to 4, in the order of
//! `--algorithm`, only the runs that exist), each with its 3D view above its Fig. 2 curves, and a
//! bottom row with log10 ‖e‖ of every run (with a cross at the last iterate of a run that failed
//! or hit the cap), the other diagnostics on log scales (tabs), the text log of statuses and
//! events, and the summary. The 3D cameras frame the start–target box with a margin (not the
//! path, which can stray tens of metres), the curve views their four panels. The time panel
//! starts on the `iteration` timeline; the side panels are collapsed. With a pinned reference
//! (the explorer's "pin as reference", [`default_blueprint_with_reference`]) each 3D view also
//! holds the pinned runs' final paths and target, and the ‖e‖ and margin plots their series.

use rerun::blueprint::components::{Eye3DKind, PanelState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Spatial3DView, Tabs,
    TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, VisualBounds2D};

use super::metrics::Metric;
use super::view_props::{BlueprintWithProperties, ViewProperty};
use super::{entities, panels};
use endoplan_core::config::Config;
use endoplan_core::method::planner::RunSpec;

use crate::output::presentation::{CurvePanel, Presentation};

/// The title of a run's 3D view (unique: run names are).
pub fn scene_title(r: &RunSpec) -> String {
    format!("{} — {}", r.name, r.algorithm.label())
}

/// The title of a run's curves view: its panels' curves ("q1, q2 | q4 | q5 | u1, u2").
pub fn curves_title(r: &RunSpec, state_panels: &[CurvePanel], controls: usize) -> String {
    let mut panels: Vec<String> = state_panels
        .iter()
        .map(|p| p.coordinates.iter().map(|i| format!("q{}", i + 1)).collect::<Vec<_>>().join(", "))
        .collect();
    panels.push((1..=controls).map(|i| format!("u{i}")).collect::<Vec<_>>().join(", "));
    format!("{}: {} against t", r.name, panels.join(" | "))
}

/// The pinned reference's series that share the plots of the runs' own.
pub const REFERENCE_METRICS: [Metric; 4] =
    [Metric::ErrorNorm, Metric::Log10Error, Metric::MinMargin, Metric::Log10MinMargin];

/// The 3D view of one run: everything under `/ALG` except the 2D curves, scalars and texts, and
/// the pinned runs' (`reference`: their keys) final paths and target.
fn scene(key: &str, title: &str, reference: &[String]) -> ContainerLike {
    let mut contents = vec![
        format!("+ /{key}/**"),
        format!("- {}", entities::all_under(key, entities::CURVES)),
        format!("- {}", entities::all_under(key, entities::CONTROLS)),
        format!("- {}", entities::all_under(key, entities::METRICS)),
        format!("- {}", entities::of(key, entities::STATUS)),
        format!("- {}", entities::of(key, entities::EVENTS)),
    ];
    contents.extend(reference.iter().map(|r| format!("+ {}", entities::of(&entities::reference(r), entities::PATH))));
    if !reference.is_empty() {
        contents.push(format!("+ {}", entities::reference_target()));
    }
    Spatial3DView::new(title).with_origin(format!("/{key}")).with_contents(contents).into()
}

/// The Fig. 2 panels of one run.
fn curves(key: &str, title: &str) -> ContainerLike {
    Spatial2DView::new(title)
        .with_origin(format!("/{key}"))
        .with_contents([
            format!("+ {}", entities::all_under(key, entities::CURVES)),
            format!("+ {}", entities::all_under(key, entities::CONTROLS)),
        ])
        .into()
}

/// A time series view of some metrics of every run (and of the pinned runs, `reference`, those
/// of [`REFERENCE_METRICS`]).
fn metric(runs: &[RunSpec], metrics: &[Metric], title: &str, reference: &[String]) -> ContainerLike {
    let mut contents: Vec<String> =
        runs.iter().flat_map(|r| metrics.iter().map(move |m| format!("+ {}", m.path(&r.key())))).collect();
    let shared = metrics.iter().filter(|m| REFERENCE_METRICS.contains(m));
    for m in shared {
        contents.extend(reference.iter().map(|r| format!("+ {}", m.path(&entities::reference(r)))));
    }
    TimeSeriesView::new(title).with_origin("/").with_contents(contents).into()
}

/// A time series view of one metric of every run, titled by its label.
fn metric_tab(runs: &[RunSpec], m: Metric, margin: &str, reference: &[String]) -> ContainerLike {
    metric(runs, &[m], &m.label(margin), reference)
}

/// The camera of a 3D view: orbiting the centre of the box around `points` (start, target and
/// the body's parts at the start, e.g. the arm's base) from the south-west, above, at a distance
/// that shows the box with a margin (its size × 1.3, at least 1.3 m).
pub fn eye(points: &[[f64; 2]]) -> EyeControls3D {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if points.is_empty() {
        (lo, hi) = ([0.0; 2], [0.0; 2]);
    }
    let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0) * 1.3;
    EyeControls3D::new()
        .with_kind(Eye3DKind::Orbital)
        .with_look_target([c[0] as f32, c[1] as f32, 0.0])
        .with_position([(c[0] - 0.2 * span) as f32, (c[1] - 0.8 * span) as f32, (0.65 * span) as f32])
        .with_eye_up([0.0, 0.0, 1.0])
}

/// The default blueprint (see the module docs) with its cameras and 2D bounds.
pub fn default_blueprint<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
) -> BlueprintWithProperties
where
    S: Presentation<N, M, R> + 'static,
{
    default_blueprint_with_reference(config, &[])
}

/// The default blueprint whose views also show the pinned runs of keys `reference` (logged
/// under [`entities::reference`]); [`default_blueprint`] with none.
pub fn default_blueprint_with_reference<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
    reference: &[String],
) -> BlueprintWithProperties
where
    S: Presentation<N, M, R> + 'static,
{
    let runs = &config.runs;
    let state_panels = config.system.panels();
    let columns: Vec<ContainerLike> = runs
        .iter()
        .map(|r| {
            Vertical::new([
                scene(&r.key(), &scene_title(r), reference),
                curves(&r.key(), &curves_title(r, state_panels, M)),
            ])
            .with_row_shares([0.58, 0.42])
            .into()
        })
        .collect();
    let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    let watch = config.system.watch();
    let margin = watch.map_or("margin", |w| w.margin);
    let tabs = watch.map(|_| Metric::Log10MinMargin).into_iter().chain([
        Metric::Log10SigmaMin,
        Metric::Log10Condition,
        Metric::StepNorm,
        Metric::Log10DeltaTheta,
        Metric::Damping,
        Metric::ErrorNorm,
    ]);
    let diagnostics = Tabs::new(tabs.map(|m| metric_tab(runs, m, margin, reference)));
    let log_contents: Vec<String> = runs
        .iter()
        .flat_map(|r| [entities::STATUS, entities::EVENTS].map(|sub| format!("+ {}", entities::of(&r.key(), sub))))
        .collect();
    let error_title = format!("{} — {}", Metric::Log10Error.label(margin), names.join(", "));
    let bottom = Horizontal::new([
        metric(runs, &[Metric::Log10Error, Metric::Stop], &error_title, reference),
        diagnostics.into(),
        TextLogView::new("status and events").with_origin("/").with_contents(log_contents).into(),
        TextDocumentView::new("summary").with_origin(entities::SUMMARY).into(),
    ])
    .with_column_shares([0.22, 0.22, 0.21, 0.35]);
    let root = Vertical::new([Horizontal::new(columns).into(), bottom.into()])
        .with_name(format!("endoplan: {}", names.join(" vs ")))
        .with_row_shares([0.7, 0.3]);
    let blueprint = Blueprint::new(root)
        .with_time_panel(TimePanel::new().with_timeline("iteration").with_state(PanelState::Collapsed))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_auto_layout(false)
        .with_auto_views(false);
    let (q0, target) = (&config.problem.q0, &config.problem.target);
    let mut framed = vec![config.system.ground_position(q0), config.system.target_position(target)];
    framed.extend(
        config
            .system
            .drawing()
            .poses(q0.as_slice())
            .iter()
            .map(|p| [f64::from(p.translation[0]), f64::from(p.translation[1])]),
    );
    let eye = eye(&framed);
    let [x0, y0, x1, y1] = panels::bounds(panels::columns_for(runs.len()));
    let bounds = VisualBounds2D::new(rerun::datatypes::Range2D {
        x_range: [f64::from(x0), f64::from(x1)].into(),
        y_range: [f64::from(y0), f64::from(y1)].into(),
    });
    let mut properties = Vec::new();
    for r in runs {
        properties.push(ViewProperty::new(scene_title(r), "EyeControls3D", &eye));
        properties.push(ViewProperty::new(curves_title(r, state_panels, M), "VisualBounds2D", &bounds));
    }
    BlueprintWithProperties { blueprint, properties }
}
