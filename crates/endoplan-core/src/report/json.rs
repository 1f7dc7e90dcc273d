//! The JSON documents of a planning session (`--json`), for scripts and later tools, and read
//! back by `endoplan merge`: the problem, and one object per run.

use crate::config::Config;
use crate::method::events::{Event, EventKind};
use crate::method::planner::{Family, Run, Status, StopKind, StopReason, Variant};
use crate::method::resolution::Resolution;
use crate::method::theta_step::{Pair, ThetaMode, ThetaStats};
use crate::model::{ControlSystem, CrossingKind, Watch};
use crate::watch::Crossing;

/// The problem's parameters, as they appear in the JSON document.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ProblemJson {
    /// The system's name.
    pub system: &'static str,
    /// Its `--system` key.
    pub system_key: &'static str,
    /// What `min_margin` measures ("|sin q4|"), null for a system without a watched set.
    pub margin: Option<&'static str>,
    /// The state coordinates' names (q0's order).
    pub state: &'static [&'static str],
    /// The output coordinates' names (the target's order).
    pub output: &'static [&'static str],
    /// q0.
    pub q0: Vec<f64>,
    /// y_d.
    pub target: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// h.
    pub harmonics: usize,
    /// s = m(2h + 1).
    pub parameters: usize,
    /// RK4 steps N.
    pub steps: usize,
    /// γ.
    pub gamma: f64,
    /// Tolerance on ‖e‖.
    pub tol: f64,
    /// Iteration cap.
    pub max_iter: usize,
    /// λ0.
    pub lambda0: Vec<f64>,
}

/// One run, as it appears in the JSON document and in a sweep's rows (read back by `endoplan
/// merge`), with the θ-stepping's counts.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunJson {
    /// The run as written in `--algorithm` ("pinv", "dc+guard", …).
    pub name: String,
    /// Whether the pole guard was on.
    pub pole_guard: bool,
    /// "pinv" or "dc".
    pub algorithm: Family,
    /// "l2", "euclidean", "projected" or "restricted".
    pub variant: Variant,
    /// How the run ended.
    pub status: Status,
    /// Why it failed or stopped, if it did.
    pub reason: Option<String>,
    /// The reason's kind, in snake_case ("iteration_cap", "singular_mobility", …).
    pub reason_kind: Option<StopKind>,
    /// Updates applied.
    pub iterations: usize,
    /// ‖e‖ at the last evaluated λ (null if none was evaluated).
    pub final_error: Option<f64>,
    /// e = K(λ) − y_d at the last evaluated λ.
    pub final_error_vector: Vec<Option<f64>>,
    /// The last evaluated λ.
    pub lambda: Vec<f64>,
    /// Crossings of the watched set (the ball's poles) along its path.
    pub crossings: Vec<CrossingJson>,
    /// Smallest |m| of the watched margin along its path (|sin q4| for the ball).
    pub min_margin: Option<f64>,
    /// Candidate steps the pole guard rejected.
    pub rejected_steps: usize,
    /// How many of the iterates λ_0..λ_K had a path that crossed a pole.
    pub iterates_crossing: usize,
    /// Smallest |m| over every iterate's path.
    pub min_margin_all: Option<f64>,
    /// Ground path length.
    pub path_length: f64,
    /// ∫|u|² dt.
    pub control_energy: f64,
    /// Planning time in seconds.
    pub wall_time_s: f64,
    /// `--theta-step`'s mode: "fixed" or "adaptive".
    pub theta_step: ThetaMode,
    /// Accepted steps (= iterations).
    pub accepted_steps: usize,
    /// Candidates rejected by the error test (adaptive).
    pub error_rejections: usize,
    /// Candidates rejected because their path crossed the watched set (pole guard).
    pub crossing_rejections: usize,
    /// Candidates rejected because the step was undefined there.
    pub undefined_rejections: usize,
    /// Evaluations of K (forward passes), λ0's included.
    pub k_evaluations: usize,
    /// Evaluations of J (backward passes), λ0's included.
    pub j_evaluations: usize,
    /// θ reached: Σ Δθ over the accepted steps.
    pub theta_reached: f64,
    /// Accepted steps the linearly implicit ROS34PW2 step took across the guarded flow's stiff layer
    /// next to the watched set (adaptive, pole guard).
    #[cfg_attr(feature = "serde", serde(default))]
    pub stiff_steps: usize,
    /// Costate sweeps spent watching for that layer (not in `j_evaluations`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub stiff_probes: usize,
    /// Forward passes spent locating events (included in `k_evaluations` for adaptive runs, not
    /// for fixed ones).
    #[cfg_attr(feature = "serde", serde(default))]
    pub event_evaluations: usize,
    /// θ* where the flow ended on the watched set (`reason_kind` `ends_on_watched_set`), else
    /// null.
    #[cfg_attr(feature = "serde", serde(default))]
    pub theta_star: Option<f64>,
    /// The events of the flow located in its steps, in θ order.
    #[cfg_attr(feature = "serde", serde(default))]
    pub events: Vec<EventJson>,
    /// `--check-resolution`: whether the run solved again at a tighter θ-step has the same
    /// outcome class (status, `reason_kind`, crossing labels); absent without the check.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub resolved: Option<bool>,
    /// `--check-resolution`: the second solve's outcome; absent without the check.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub resolution: Option<ResolutionJson>,
}

/// The second solve of a run (`--check-resolution`), as it appears in the JSON document.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ResolutionJson {
    /// The tighter θ-step, as `--theta-step` writes it ("adaptive:0.0001").
    pub theta_step: String,
    /// How it ended.
    pub status: Status,
    /// Its stop reason's kind.
    pub reason_kind: Option<StopKind>,
    /// The labels of its final path's crossings, in order ("N", "S").
    pub crossings: Vec<String>,
    /// θ* where it ended on the watched set, else null.
    pub theta_star: Option<f64>,
    /// Its evaluations of K.
    pub k_evaluations: usize,
    /// Its updates.
    pub iterations: usize,
}

impl ResolutionJson {
    /// The JSON form of `r`, labelled by `watch`.
    pub fn new(r: &Resolution, watch: Option<Watch>) -> Self {
        Self {
            theta_step: r.setting.to_string(),
            status: r.class.status,
            reason_kind: r.class.reason_kind,
            crossings: r.class.crossings.iter().map(|&k| watch.map_or("", |w| w.label(k)).to_string()).collect(),
            theta_star: r.theta_star,
            k_evaluations: r.k_evaluations,
            iterations: r.iterations,
        }
    }
}

/// A located event of the θ-flow, as it appears in the JSON document.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EventJson {
    /// θ*.
    pub theta: f64,
    /// The width of the bracket θ* was located to.
    pub theta_tolerance: f64,
    /// "touch", "crossing_appears", "crossing_disappears" or "singular_set".
    pub kind: EventKind,
    /// Where on the path at θ*: the time of the touching point, crossing or sample.
    pub t: f64,
    /// Ground position x there.
    pub x: f64,
    /// Ground position y there.
    pub y: f64,
    /// The watched set's kind there (0 or 1: the ball's North and South Pole) and its label.
    pub watched: CrossingKind,
    /// The label of `watched` ("N", "S").
    pub label: String,
    /// The event function at θ*: the signed margin that changed sign (near 0).
    pub margin: Option<f64>,
    /// The labels of the path's crossings at θ*, in order.
    pub crossings: Vec<String>,
    /// The accepted step the event lies in (0-based).
    pub step: usize,
}

impl EventJson {
    /// The JSON form of `e`, labelled by `watch`.
    pub fn new(e: &Event, watch: Option<Watch>) -> Self {
        let label = |k: CrossingKind| watch.map_or("", |w| w.label(k)).to_string();
        Self {
            theta: e.theta,
            theta_tolerance: e.theta_tolerance,
            kind: e.kind,
            t: e.t,
            x: e.x,
            y: e.y,
            watched: e.watched,
            label: label(e.watched),
            margin: finite(e.margin),
            crossings: e.crossings.iter().map(|&k| label(k)).collect(),
            step: e.step,
        }
    }
}

/// A crossing of the watched set, as it appears in the JSON document: its time, ground
/// position, kind (0 or 1) and the kind's label ("N", "S").
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CrossingJson {
    /// Time t* of the crossing.
    pub t: f64,
    /// Ground position x at t*.
    pub x: f64,
    /// Ground position y at t*.
    pub y: f64,
    /// Which of the watch's two kinds (0 or 1: the ball's North and South Pole).
    pub kind: CrossingKind,
    /// The kind's short label ("N", "S").
    pub label: String,
}

impl CrossingJson {
    /// The JSON form of `c`, labelled by `watch`.
    pub fn new(c: &Crossing, watch: Option<Watch>) -> Self {
        let label = watch.map_or("", |w| w.label(c.kind)).to_string();
        Self { t: c.t, x: c.x, y: c.y, kind: c.kind, label }
    }
}

/// The whole JSON document of a single run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Document {
    /// The parameters.
    pub problem: ProblemJson,
    /// One entry per algorithm run.
    pub runs: Vec<SingleRunJson>,
}

/// One run of the single run's document: the run object, and the θ-stepping's keys.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SingleRunJson {
    /// The run object (the sweep's rows hold the same).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub run: RunJson,
    /// `pair`, `rtol`, `delta_theta`, … (see [`ThetaJson`]).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub theta: ThetaJson,
}

/// The θ-stepping's keys of a run in the single run's JSON document that the sweep's rows do
/// not hold (the counts are in [`RunJson`]): the pair, RTOL, the smallest Δθ, every Δθ.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ThetaJson {
    /// The adaptive mode's pair: "heun-euler", "heun" or "bogacki-shampine" (null for fixed).
    pub pair: Option<&'static str>,
    /// RTOL of an adaptive mode (null for fixed).
    pub rtol: Option<f64>,
    /// The smallest accepted Δθ (null without an accepted step).
    pub smallest_delta_theta: Option<f64>,
    /// θ at the start of that step.
    pub smallest_delta_theta_at: Option<f64>,
    /// Its index among the accepted steps (0-based: the step from λ_k to λ_{k+1}).
    pub smallest_delta_theta_step: Option<usize>,
    /// Δθ of every accepted step.
    pub delta_theta: Vec<f64>,
}

impl ThetaJson {
    /// The keys of `stats`.
    pub fn new(stats: &ThetaStats) -> Self {
        let smallest = stats.smallest_step();
        Self {
            pair: stats.mode.pair().map(Pair::name),
            rtol: stats.mode.rtol(),
            smallest_delta_theta: smallest.map(|s| s.1),
            smallest_delta_theta_at: smallest.map(|s| s.2),
            smallest_delta_theta_step: smallest.map(|s| s.0),
            delta_theta: stats.delta_theta.clone(),
        }
    }
}

impl SingleRunJson {
    /// The JSON form of `run` of a system watching `watch`, with its θ-stepping's keys.
    pub fn new<const N: usize, const M: usize, const R: usize>(run: &Run<N, M, R>, watch: Option<Watch>) -> Self {
        Self { run: RunJson::new(run, watch), theta: ThetaJson::new(&run.theta) }
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl ProblemJson {
    /// The parameters of `config`.
    pub fn new<S, const N: usize, const M: usize, const R: usize>(config: &Config<S, N, M, R>) -> Self
    where
        S: ControlSystem<N, M, R>,
    {
        let p = &config.problem;
        let info = config.system.info();
        Self {
            system: info.name,
            system_key: info.key,
            margin: config.system.watch().map(|w| w.margin),
            state: info.state,
            output: info.output,
            q0: p.q0.iter().copied().collect(),
            target: p.target.iter().copied().collect(),
            horizon: p.horizon,
            harmonics: p.harmonics,
            parameters: config.lambda0.len(),
            steps: p.steps,
            gamma: config.settings.gamma,
            tol: config.settings.tol,
            max_iter: config.settings.max_iter,
            lambda0: config.lambda0.iter().copied().collect(),
        }
    }
}

impl RunJson {
    /// The JSON form of `run` of a system watching `watch` (which names the crossings).
    pub fn new<const N: usize, const M: usize, const R: usize>(run: &Run<N, M, R>, watch: Option<Watch>) -> Self {
        Self {
            name: run.spec.name.clone(),
            pole_guard: run.spec.pole_guard,
            algorithm: run.spec.algorithm.family(),
            variant: run.spec.algorithm.variant(),
            status: run.status,
            reason: run.reason.as_ref().map(ToString::to_string),
            reason_kind: run.reason.as_ref().map(StopReason::kind),
            iterations: run.iterations,
            final_error: finite(run.error_norm),
            final_error_vector: run.error.iter().map(|&v| finite(v)).collect(),
            lambda: run.lambda.iter().copied().collect(),
            crossings: run.crossings.iter().map(|c| CrossingJson::new(c, watch)).collect(),
            min_margin: run.min_margin.and_then(finite),
            rejected_steps: run.rejected_steps,
            iterates_crossing: run.iterates_crossing,
            min_margin_all: run.min_margin_all.and_then(finite),
            path_length: run.path_length,
            control_energy: run.control_energy,
            wall_time_s: run.wall_time.as_secs_f64(),
            theta_step: run.theta.mode.mode(),
            accepted_steps: run.theta.accepted,
            error_rejections: run.theta.error_rejections,
            crossing_rejections: run.theta.crossing_rejections,
            undefined_rejections: run.theta.undefined_rejections,
            k_evaluations: run.theta.k_evaluations,
            j_evaluations: run.theta.j_evaluations,
            theta_reached: run.theta.theta,
            stiff_steps: run.theta.stiff_steps,
            stiff_probes: run.theta.stiff_probes,
            event_evaluations: run.theta.event_evaluations,
            theta_star: run.theta_star(),
            events: run.events.iter().map(|e| EventJson::new(e, watch)).collect(),
            resolved: run.resolution.as_ref().map(|r| r.resolved),
            resolution: run.resolution.as_ref().map(|r| ResolutionJson::new(r, watch)),
        }
    }
}
