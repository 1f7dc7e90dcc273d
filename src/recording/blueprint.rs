//! The default layout sent with every recording: the two 3D views side by side (pseudoinverse
//! left, DC right), each algorithm's Fig. 2 curves below its 3D view, and a bottom row with the
//! error of both algorithms in one plot, the other diagnostics (tabs) and the summary text. The
//! time panel starts on the `iteration` timeline.

use rerun::blueprint::{
    components::PanelState, Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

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

/// A time series view of one metric of both algorithms.
fn metric(name: &str, title: &str) -> ContainerLike {
    TimeSeriesView::new(title)
        .with_origin("/")
        .with_contents([format!("+ /pinv/metrics/{name}"), format!("+ /dc/metrics/{name}")])
        .into()
}

/// The default blueprint (see the module docs).
pub fn default_blueprint() -> Blueprint {
    let top = Horizontal::new([
        scene("pinv", "pinv — Jacobian pseudoinverse"),
        scene("dc", "dc — dynamically consistent inverse"),
    ]);
    let middle = Horizontal::new([
        curves("pinv", "pinv — q1, q2 | q4, q5 | u1, u2 against t"),
        curves("dc", "dc — q1, q2 | q4, q5 | u1, u2 against t"),
    ]);
    let diagnostics = Tabs::new([
        metric("min_abs_sin_q4", "min |sin q4|"),
        metric("sigma_min", "σ_min(J)"),
        metric("condition", "condition"),
        metric("step_norm", "‖Δλ‖"),
        metric("error_norm", "‖e‖"),
    ]);
    let bottom = Horizontal::new([
        metric("log10_error", "log10 ‖e‖ — both algorithms"),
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
