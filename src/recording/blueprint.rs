//! The default layout sent with every recording: one column per run (1 to 4, in the order of
//! `--algorithm`), each with its 3D view above its Fig. 2 curves, and a bottom row with the
//! error of every run in one plot, the other diagnostics (tabs) and the summary text. The
//! time panel starts on the `iteration` timeline.

use rerun::blueprint::{
    components::PanelState, Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

use crate::planner::RunSpec;

/// The 3D view of one algorithm: everything under `/ALG` except the 2D curves and the scalars.
fn scene(key: &str, title: &str) -> ContainerLike {
    Spatial3DView::new(title)
        .with_origin(format!("/{key}"))
        .with_contents([
            format!("+ /{key}/**"),
            format!("- /{key}/curves/**"),
            format!("- /{key}/controls/**"),
            format!("- /{key}/metrics/**"),
            format!("- /{key}/status"),
        ])
        .into()
}

/// The Fig. 2 panels of one algorithm.
fn curves(key: &str, title: &str) -> ContainerLike {
    Spatial2DView::new(title)
        .with_origin(format!("/{key}"))
        .with_contents([format!("+ /{key}/curves/**"), format!("+ /{key}/controls/**")])
        .into()
}

/// A time series view of one metric of every run.
fn metric(runs: &[RunSpec], name: &str, title: &str) -> ContainerLike {
    TimeSeriesView::new(title)
        .with_origin("/")
        .with_contents(runs.iter().map(|r| format!("+ /{}/metrics/{name}", r.key())).collect::<Vec<_>>())
        .into()
}

/// The default blueprint (see the module docs): one column per run, in run order.
pub fn default_blueprint(runs: &[RunSpec]) -> Blueprint {
    let top = Horizontal::new(
        runs.iter().map(|r| scene(&r.key(), &format!("{} — {}", r.name, r.algorithm.label()))).collect::<Vec<_>>(),
    );
    let middle = Horizontal::new(
        runs.iter()
            .map(|r| curves(&r.key(), &format!("{} — q1, q2 | q4, q5 | u1, u2 against t", r.name)))
            .collect::<Vec<_>>(),
    );
    let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    let diagnostics = Tabs::new([
        metric(runs, "min_abs_sin_q4", "min |sin q4|"),
        metric(runs, "sigma_min", "σ_min(J)"),
        metric(runs, "condition", "condition"),
        metric(runs, "step_norm", "‖Δλ‖"),
        metric(runs, "damping", "damping μ"),
        metric(runs, "error_norm", "‖e‖"),
    ]);
    let bottom = Horizontal::new([
        metric(runs, "log10_error", &format!("log10 ‖e‖ — {}", names.join(", "))),
        diagnostics.into(),
        TextDocumentView::new("summary").with_origin("/summary").into(),
    ])
    .with_column_shares([0.35, 0.3, 0.35]);
    Blueprint::new(Vertical::new([top.into(), middle.into(), bottom.into()]).with_row_shares([0.45, 0.3, 0.25]))
        .with_time_panel(TimePanel::new().with_timeline("iteration").with_state(PanelState::Collapsed))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_auto_layout(false)
        .with_auto_views(false)
}
