//! Frame times of the explorer's UI thread (`logic` + `ui`, the viewer's included), kept apart
//! for frames while a plan runs and frames without one; each series keeps its newest
//! [`FRAMES_KEPT`] frames (at most twice that, [`crate::bounded`]).

use std::time::Duration;

/// The frames each series keeps, at least: its newest (about 3 min at 60 frames per second).
pub const FRAMES_KEPT: usize = 10_000;

/// Collected frame times in milliseconds.
#[derive(Debug, Default, Clone)]
pub struct FrameStats {
    /// Frames while a plan was running.
    pub planning: Vec<f64>,
    /// Frames without a running plan.
    pub idle: Vec<f64>,
    /// Time from one frame's start to the next one's (ms), every frame.
    pub intervals: Vec<f64>,
    /// The explorer's own part of each frame (polling the plans and the panel; ms).
    pub own: Vec<f64>,
}

/// Median, 95th percentile and maximum of a set of frame times (ms), and the count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of frames.
    pub frames: usize,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

impl FrameStats {
    /// Adds one frame.
    pub fn record(&mut self, took: Duration, planning: bool) {
        let ms = took.as_secs_f64() * 1e3;
        let series = if planning { &mut self.planning } else { &mut self.idle };
        crate::bounded::push(series, ms, FRAMES_KEPT);
    }

    /// Adds one frame-to-frame interval (ms).
    pub fn interval(&mut self, ms: f64) {
        crate::bounded::push(&mut self.intervals, ms, FRAMES_KEPT);
    }

    /// Adds the explorer's own part of one frame (ms).
    pub fn own(&mut self, ms: f64) {
        crate::bounded::push(&mut self.own, ms, FRAMES_KEPT);
    }

    /// The summary of the frames while planning and of the idle ones.
    pub fn summaries(&self) -> (Option<Summary>, Option<Summary>) {
        (summary(&self.planning), summary(&self.idle))
    }
}

/// The summary of `v` (None when empty).
pub fn summary(v: &[f64]) -> Option<Summary> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s[((s.len() - 1) as f64 * q).round() as usize];
    Some(Summary { frames: s.len(), median: at(0.5), p95: at(0.95), max: s[s.len() - 1] })
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames: median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
            self.frames, self.median, self.p95, self.max
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_orders_and_picks_quantiles() {
        let s = summary(&[5.0, 1.0, 3.0, 2.0, 4.0]).unwrap();
        assert_eq!((s.frames, s.median, s.max), (5, 3.0, 5.0));
        assert!(summary(&[]).is_none());
    }
}
