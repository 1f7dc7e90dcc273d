//! The recording's entity paths, which the recording and the blueprint both use. For ALG = each
//! run's key (`pinv`, `dc`, `dc-guard`, …; the same sub-paths for all):
//!
//! | path | what | timeline |
//! |---|---|---|
//! | `/ALG/path` | the path of the system's path point (the ball's centre (x, y, R), the arm's end effector), a 3D line strip | `iteration` (kept iterates); the final one at `t` = 0 |
//! | `/ALG/PART` | Transform3D of each of the system's parts ([`crate::output::presentation::drawing::Part`]; the ball's `ball`: centre and orientation, a `glam::Quat`) at the end of the path | `iteration`; the final run animated on `t` |
//! | `/ALG/PART/SHAPE` | the part's shapes in its own frame (the ball's `mesh`, a solid core of radius 0.4 R with red North / blue South caps, and `wire`, a see-through wire sphere of radius R) | static |
//! | `/ALG/crossings` | crossings of the watched set (the ball's poles) at the path's height: the first kind (the ball's North Pole) larger and red, the second (South) smaller and blue | as `/ALG/path` |
//! | `/ALG/crossings/arrows` | the first kind: an arrow up from the marker; the second: an arrow down onto it | as `/ALG/path` |
//! | `/ALG/crossings/labels` | one label per cluster of nearby crossings (the ball's `N 0.249 · S 1.954`), raised above the path | as `/ALG/path` |
//! | `/ALG/outcome` | a label above the final ball: `converged in 479`, `cap 2000`, `failed at 4: singular D` | `iteration` = K; `t` = 0 |
//! | `/ALG/start`, `/ALG/target`, `/ALG/target/heading` | start and target markers (the target's heading as an arrow) | static |
//! | `/ALG/ground` | a ground grid around start and target | static |
//! | `/ALG/curves/qI`, `/ALG/controls/uI` | the system's curve panels (the ball's Fig. 2: q1, q2, q4, q5) and the controls, 2D line strips ([`super::panels`]) | as `/ALG/path` |
//! | `/ALG/curves/frame/…`, `/ALG/controls/frame/…` | panel frames, grid lines, tick labels, titles | as `/ALG/path` |
//! | `/ALG/metrics/NAME` | the metric series of [`super::metrics::Metric`]: the scalars (the condition number only as log10) | `iteration` (every iterate); the final values at `t` = 0 and T |
//! | `/ALG/metrics/{delta_theta,log10_delta_theta}` | Δθ of the accepted step from λ_k to λ_{k+1} (`--theta-step`; fixed: 1, or the share of the correction a guard-shortened step took), logged when the run ends | `iteration` = k = 0..K−1 |
//! | `/ALG/metrics/stop` | one marker at the last iterate of a run that failed or hit the cap (log10 ‖e‖) | `iteration` = K |
//! | `/ALG/status` | how the run ended (TextLog) | `iteration` = K |
//! | `/ALG/events` | the thinning, the first iterate whose path crosses the watched set, rejected steps (TextLog) | `iteration` |
//! | `/summary` | the results table, then the parameters (markdown, [`super::summary`]) | static |
//! | `/reference/ALG/path`, `/reference/ALG/metrics/NAME`, `/reference/target` | the explorer's pinned plan ("pin as reference"), only in the explorer's recordings: each pinned run's final path (thin, dim) and its ‖e‖ and margin series ([`super::blueprint::REFERENCE_METRICS`]), and the pinned target | static; the series on `iteration` |

/// The path of the selected iterate.
pub const PATH: &str = "path";
/// The crossing markers (with `arrows` and `labels` beneath).
pub const CROSSINGS: &str = "crossings";
/// The label of how the run ended.
pub const OUTCOME: &str = "outcome";
/// The start marker.
pub const START: &str = "start";
/// The target marker (with its `heading` beneath).
pub const TARGET: &str = "target";
/// The ground grid.
pub const GROUND: &str = "ground";
/// The state curve panels.
pub const CURVES: &str = "curves";
/// The controls' panel.
pub const CONTROLS: &str = "controls";
/// The metric series.
pub const METRICS: &str = "metrics";
/// The run's final status (TextLog).
pub const STATUS: &str = "status";
/// The run's events (TextLog).
pub const EVENTS: &str = "events";
/// The summary document (not under a run).
pub const SUMMARY: &str = "/summary";
/// A pinned plan's entities (the explorer's "pin as reference"), not under a run.
pub const REFERENCE: &str = "reference";

/// The key under which the pinned run `key` is logged, `reference/{key}`: [`of`] and
/// [`super::Metric::path`] of it give `/reference/{key}/…`.
pub fn reference(key: &str) -> String {
    format!("{REFERENCE}/{key}")
}

/// The pinned plan's target marker.
pub fn reference_target() -> String {
    format!("/{REFERENCE}/{TARGET}")
}

/// The entity `sub` of the run `key`: `/{key}/{sub}`.
pub fn of(key: &str, sub: &str) -> String {
    format!("/{key}/{sub}")
}

/// Everything under the entity `sub` of the run `key`, as a blueprint query: `/{key}/{sub}/**`.
pub fn all_under(key: &str, sub: &str) -> String {
    format!("/{key}/{sub}/**")
}
