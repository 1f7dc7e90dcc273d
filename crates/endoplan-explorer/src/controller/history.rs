//! The history of kept plans: each plan's recording with the fields that made it, oldest first,
//! bounded by `max_plans` (the viewer closes the recordings dropped from it), and the sweeps' recordings
//! under the same bound ([`Recent`]).

use std::collections::VecDeque;

use rerun::external::re_log_types::StoreId;

use crate::fields::Fields;

/// A kept plan: its recording, its name and the fields that made it.
#[derive(Debug, Clone, PartialEq)]
pub struct Kept {
    /// The plan's recording in the viewer.
    pub store_id: StoreId,
    /// The recording's name (what the plan is).
    pub name: String,
    /// The fields as they were when the plan started (a click restores them).
    pub fields: Fields,
}

/// The kept plans, oldest first, at most `max` of them.
#[derive(Debug, Clone)]
pub struct History {
    kept: VecDeque<Kept>,
    max: usize,
}

impl History {
    /// An empty history of at most `max` plans (at least one).
    pub fn new(max: usize) -> Self {
        Self { kept: VecDeque::new(), max: max.max(1) }
    }

    /// The kept plans, oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &Kept> + ExactSizeIterator {
        self.kept.iter()
    }

    /// How many plans are kept.
    pub fn len(&self) -> usize {
        self.kept.len()
    }

    /// Whether no plan is kept.
    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The most plans kept.
    pub fn max(&self) -> usize {
        self.max
    }

    /// The `i`-th kept plan, oldest first.
    pub fn get(&self, i: usize) -> Option<&Kept> {
        self.kept.get(i)
    }

    /// Whether the recording `id` is kept.
    pub fn contains(&self, id: &StoreId) -> bool {
        self.kept.iter().any(|k| k.store_id == *id)
    }

    /// Keeps `kept` (once: a recording already kept is not added again) and drops the oldest
    /// beyond the bound; the dropped plans, oldest first.
    pub fn push(&mut self, kept: Kept) -> Vec<Kept> {
        if !self.contains(&kept.store_id) {
            self.kept.push_back(kept);
        }
        let excess = self.kept.len().saturating_sub(self.max);
        self.kept.drain(..excess).collect()
    }
}

/// The newest recordings of one kind (the sweep tab's sweeps), at most `max`: the older ones
/// are handed back, for the viewer to close.
#[derive(Debug, Clone)]
pub struct Recent {
    ids: VecDeque<StoreId>,
    max: usize,
}

impl Recent {
    /// None yet, at most `max` (at least one).
    pub fn new(max: usize) -> Self {
        Self { ids: VecDeque::new(), max: max.max(1) }
    }

    /// Keeps `id` (once) and drops the oldest beyond the bound; the dropped, oldest first.
    pub fn keep(&mut self, id: StoreId) -> Vec<StoreId> {
        if !self.ids.contains(&id) {
            self.ids.push_back(id);
        }
        let excess = self.ids.len().saturating_sub(self.max);
        self.ids.drain(..excess).collect()
    }

    /// How many are kept.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::re_log_types::StoreKind;

    #[test]
    fn recent_keeps_the_newest_max_and_hands_back_the_rest_oldest_first() {
        let app = rerun::external::re_log_types::ApplicationId::try_new("endoplan-sweep").expect("an id");
        let ids: Vec<StoreId> = (0..5).map(|_| StoreId::random(StoreKind::Recording, app.clone())).collect();
        let mut recent = Recent::new(2);
        let dropped: Vec<StoreId> = ids.iter().flat_map(|id| recent.keep(id.clone())).collect();
        assert_eq!(dropped, ids[..3].to_vec());
        assert!(recent.keep(ids[4].clone()).is_empty(), "a kept id is not added twice");
        assert_eq!(recent.len(), 2);
        assert_eq!(recent.keep(ids[0].clone()), vec![ids[3].clone()], "an id seen before counts as new once dropped");
    }
}
