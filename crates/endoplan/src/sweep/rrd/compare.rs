//! The sweep recording beside a pinned sweep (the explorer's sweep pin): the map views of both
//! and the one geometry that frames them.

use super::{entity, key, layers, map_title, name, MapGeometry};
use crate::sweep::results::SweepResults;

/// The title of a pinned sweep's algorithm `a`'s map view.
fn pinned_title(pinned: &SweepResults, a: usize) -> String {
    format!("pinned · {}: targets by outcome", name(pinned, a))
}

/// The map views: the pinned sweep's (if any), then the algorithms', with their titles.
pub(super) fn map_views(results: &SweepResults, pinned: Option<&SweepResults>) -> Vec<(String, String)> {
    let mut views: Vec<(String, String)> = Vec::new();
    if let Some(p) = pinned {
        let n = p.summary.algorithms.len();
        views.extend((0..n).map(|a| (pinned_title(p, a), entity::map(&entity::pinned(&key(p, a))))));
    }
    let n = results.summary.algorithms.len();
    views.extend((0..n).map(|a| (map_title(results, a), entity::map(&key(results, a)))));
    views
}

/// The maps' geometry and the layers: of the sweep's problems and the pinned sweep's together.
pub(super) fn geometry(results: &SweepResults, pinned: Option<&SweepResults>) -> (MapGeometry, usize) {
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
