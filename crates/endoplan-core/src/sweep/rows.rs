//! What a sweep keeps of each problem: per run, the JSON run object, its outcome class and the
//! final ground path, thinned.

use nalgebra::SVector;

use crate::method::planner::{Run, Status};
use crate::model::ControlSystem;
use crate::report::RunJson;

/// Most points kept of each final ground path (for the recording).
pub const PATH_POINTS: usize = 200;

/// How a run ended, as the sweep classifies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Converged, final path without a crossing of the watched set.
    Clean,
    /// Converged, final path through the watched set (the ball: through a pole).
    ThroughWatched,
    /// Hit the iteration cap.
    NotConverged,
    /// Failed.
    Failed,
}

impl Outcome {
    /// The outcome of a run with `status` and `crossings` crossings of the watched set.
    pub fn of(status: Status, crossings: usize) -> Self {
        match status {
            Status::Converged if crossings == 0 => Outcome::Clean,
            Status::Converged => Outcome::ThroughWatched,
            Status::NotConverged => Outcome::NotConverged,
            Status::Failed => Outcome::Failed,
        }
    }

    /// The outcome as one word for tables and CSV.
    pub fn word(self) -> &'static str {
        match self {
            Outcome::Clean => "converged",
            Outcome::ThroughWatched => "converged-through-watched",
            Outcome::NotConverged => "not-converged",
            Outcome::Failed => "failed",
        }
    }
}

/// One algorithm's result on one problem, kept small: the JSON run object and the final ground
/// path thinned to at most [`PATH_POINTS`] points.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// The single run's `--json` run object, without the keys of [`crate::report::ThetaJson`]
    /// (the pair, RTOL and every Δθ).
    pub json: RunJson,
    /// Its classification.
    pub outcome: Outcome,
    /// (x, y) of the final path.
    pub ground_path: Vec<[f32; 2]>,
}

impl RunRow {
    /// The row of `run` of `system`.
    pub fn new<S, const N: usize, const M: usize, const R: usize>(system: &S, run: &Run<N, M, R>) -> Self
    where
        S: ControlSystem<N, M, R>,
    {
        let json = RunJson::new(run, system.watch());
        let outcome = Outcome::of(run.status, run.crossings.len());
        Self { json, outcome, ground_path: ground_path(system, &run.trajectory) }
    }
}

/// The ground positions of `trajectory`, thinned to at most [`PATH_POINTS`] points (plus the
/// last).
pub fn ground_path<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    trajectory: &[SVector<f64, N>],
) -> Vec<[f32; 2]>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let n = trajectory.len();
    let stride = n.div_ceil(PATH_POINTS).max(1);
    let at = |q: &SVector<f64, N>| {
        let [x, y] = sys.ground_position(q);
        Some([x as f32, y as f32])
    };
    let mut path: Vec<[f32; 2]> = trajectory.iter().step_by(stride).filter_map(at).collect();
    if let Some(last) = trajectory.last() {
        if !(n - 1).is_multiple_of(stride) {
            path.extend(at(last));
        }
    }
    path
}

/// Every algorithm's result on one problem.
#[derive(Debug, Clone)]
pub struct ProblemResult {
    /// Its index in the full problem list.
    pub index: usize,
    /// y_d.
    pub target: Vec<f64>,
    /// q0.
    pub q0: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// One row per algorithm, in run order.
    pub runs: Vec<RunRow>,
}
