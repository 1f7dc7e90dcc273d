//! A run of the planner (3.4), as its callers see it: its problem and settings ([`Problem`],
//! [`Settings`]), how it ends ([`Status`], [`StopReason`], [`StopKind`]), what the observer sees
//! of each iteration ([`IterationRecord`]) and the run's summary ([`Run`]). The machinery of an
//! iteration is [`crate::method::step`]'s.

use std::time::Duration;

use nalgebra::{DVector, SVector};
use thiserror::Error;

use crate::method::algorithm::RunSpec;
use crate::method::events::Event;
use crate::method::integration::IntegrationError;
use crate::method::inverse::{Damping, Singular};
use crate::method::theta_step::{ThetaStats, ThetaStep};
use crate::model::CrossingKind;
use crate::numerics::spd::SingularMatrix;
use crate::watch::crossing::Crossing;

/// A motion planning problem: reach y_d = `target` at T = `horizon` from `q0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem<const N: usize, const R: usize> {
    /// Initial state q0.
    pub q0: SVector<f64, N>,
    /// Desired output y_d.
    pub target: SVector<f64, R>,
    /// Horizon T.
    pub horizon: f64,
    /// Highest harmonic h of the control basis.
    pub harmonics: usize,
    /// RK4 steps on [0, T].
    pub steps: usize,
}

#[cfg(test)]
impl<const N: usize, const R: usize> Problem<N, R> {
    /// The system's default problem from its [`crate::model::SystemInfo`] with h = 2 and `steps`
    /// RK4 steps, for tests of a system's own planning.
    pub(crate) fn default_of<S, const M: usize>(sys: &S, steps: usize) -> Self
    where
        S: crate::model::ControlSystem<N, M, R> + ?Sized,
    {
        let info = sys.info();
        Self {
            q0: SVector::from_column_slice(&info.q0),
            target: SVector::from_column_slice(&info.target),
            horizon: info.horizon,
            harmonics: 2,
            steps,
        }
    }
}

/// The algorithm's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Step γ of (3.4).
    pub gamma: f64,
    /// Stop when ‖e‖ < tol.
    pub tol: f64,
    /// Most updates applied.
    pub max_iter: usize,
    /// Damped least squares for every inverse (default: none, the paper's algorithm).
    pub damping: Damping,
    /// Gain κ of the pole guard's null-space barrier (used by guarded runs only).
    pub pole_kappa: f64,
    /// How θ is stepped: the paper's fixed step γ (default) or the adaptive flow.
    pub theta_step: ThetaStep,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Status {
    /// ‖e‖ < tol.
    Converged,
    /// The iteration cap was reached first (or the run was interrupted).
    NotConverged,
    /// A step was undefined or non-finite; `reason` says which.
    Failed,
}

/// Why a run stopped before converging.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StopReason {
    /// The iteration cap was reached.
    #[error("iteration cap {max_iter} reached")]
    IterationCap {
        /// The cap.
        max_iter: usize,
    },
    /// The observer (Ctrl-C) stopped the run.
    #[error("interrupted at iteration {k}")]
    Interrupted {
        /// The iteration.
        k: usize,
    },
    /// The path or the step stopped being finite.
    #[error("diverged at iteration {k}: {detail}")]
    Diverged {
        /// The iteration.
        k: usize,
        /// What became non-finite.
        detail: String,
    },
    /// F(q) is singular at a sample of the path, so the DC inverse is undefined.
    #[error("DC inverse undefined at iteration {k}: {source}")]
    InertiaSingular {
        /// The iteration.
        k: usize,
        /// Where and why.
        source: IntegrationError,
    },
    /// The barrier log m² is undefined: the path sits on the watched set.
    #[error("barrier undefined at iteration {k}: {source}")]
    BarrierUndefined {
        /// The iteration.
        k: usize,
        /// Where.
        source: IntegrationError,
    },
    /// A matrix JW⁻¹Jᵀ that an inverse or the pole guard's projector inverts is singular.
    #[error("singular Jacobian at iteration {k}: {source}")]
    SingularJacobian {
        /// The iteration.
        k: usize,
        /// The matrix and its condition.
        source: SingularMatrix,
    },
    /// The mobility matrix D of the projected DC inverse is singular.
    #[error("singular mobility matrix at iteration {k}: {source}")]
    SingularMobility {
        /// The iteration.
        k: usize,
        /// The matrix and its condition.
        source: SingularMatrix,
    },
    /// A metric (G0, W_F) could not be factorised.
    #[error("singular metric at iteration {k}: {source}")]
    SingularMetric {
        /// The iteration.
        k: usize,
        /// The matrix and its condition.
        source: SingularMatrix,
    },
    /// The adaptive θ-step fell below its floor ([`crate::method::theta_step::MIN_STEP`] in
    /// η = γθ) with the error test still failing (`--theta-step adaptive`).
    #[error("θ-step underflow at iteration {k}: Δθ fell below {delta_theta:.1e} with the error test failing")]
    StepUnderflow {
        /// The iteration.
        k: usize,
        /// The last Δθ tried.
        delta_theta: f64,
    },
    /// The flow reached the watched set at θ*, where the run's vector field is undefined (the
    /// projected DC inverse needs F⁻¹ at every sample of the path, and F is singular there), so
    /// it cannot be continued: located as an event of the flow ([`crate::method::events`]).
    #[error(
        "the flow ends on the watched {what} ({touched}) at θ* = {theta:.6}, located to {tolerance:.1e} on this \
         θ-step's flow (iteration {k}; the path's crossings there: {labels}; smallest margin {margin:.1e})"
    )]
    EndsOnWatchedSet {
        /// The iteration (the accepted steps up to θ*).
        k: usize,
        /// θ*: where a sample of the path reaches the set.
        theta: f64,
        /// The width of the bracket θ* was located to on the computed flow (the run's last iterate
        /// is at its near end, θ* − tolerance, the last point where the field is defined). Not
        /// the error against the exact flow: the step's global error moves θ* by more (about
        /// 2·RTOL median, 8·RTOL at the 90th percentile, docs/theta-flow.md).
        tolerance: f64,
        /// What is watched ("pole").
        what: &'static str,
        /// The label of the part of the set reached ("N", "S").
        touched: &'static str,
        /// The labels of the crossings of the run's last path ("S S"; "none" if it has none).
        labels: String,
        /// The smallest margin over the RK4 samples of that path.
        margin: f64,
    },
    /// Every candidate step down to the floor of γ crossed the watched set (pole guard).
    #[error("no crossing-free step at iteration {k} (correction and push halved down to γ = {gamma_floor:.1e})")]
    NoCrossingFreeStep {
        /// The iteration.
        k: usize,
        /// The smallest γ tried.
        gamma_floor: f64,
    },
}

/// What kind of reason stopped a run ([`StopReason::kind`]; `"reason_kind"` in the JSON, in
/// snake_case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum StopKind {
    /// [`StopReason::IterationCap`].
    IterationCap,
    /// [`StopReason::Interrupted`].
    Interrupted,
    /// [`StopReason::Diverged`].
    Diverged,
    /// [`StopReason::InertiaSingular`].
    InertiaSingular,
    /// [`StopReason::BarrierUndefined`].
    BarrierUndefined,
    /// [`StopReason::SingularJacobian`].
    SingularJacobian,
    /// [`StopReason::SingularMobility`].
    SingularMobility,
    /// [`StopReason::SingularMetric`].
    SingularMetric,
    /// [`StopReason::NoCrossingFreeStep`].
    NoCrossingFreeStep,
    /// [`StopReason::EndsOnWatchedSet`].
    EndsOnWatchedSet,
    /// [`StopReason::StepUnderflow`].
    StepUnderflow,
}

impl StopKind {
    /// The kind's stable snake_case name (as in the JSON).
    pub fn as_str(self) -> &'static str {
        match self {
            StopKind::IterationCap => "iteration_cap",
            StopKind::Interrupted => "interrupted",
            StopKind::Diverged => "diverged",
            StopKind::InertiaSingular => "inertia_singular",
            StopKind::BarrierUndefined => "barrier_undefined",
            StopKind::SingularJacobian => "singular_jacobian",
            StopKind::SingularMobility => "singular_mobility",
            StopKind::SingularMetric => "singular_metric",
            StopKind::NoCrossingFreeStep => "no_crossing_free_step",
            StopKind::EndsOnWatchedSet => "ends_on_watched_set",
            StopKind::StepUnderflow => "step_underflow",
        }
    }
}

impl std::fmt::Display for StopKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl StopReason {
    /// The kind of the reason, for scripts (`"reason_kind"` in the JSON).
    pub fn kind(&self) -> StopKind {
        match self {
            StopReason::IterationCap { .. } => StopKind::IterationCap,
            StopReason::Interrupted { .. } => StopKind::Interrupted,
            StopReason::Diverged { .. } => StopKind::Diverged,
            StopReason::InertiaSingular { .. } => StopKind::InertiaSingular,
            StopReason::BarrierUndefined { .. } => StopKind::BarrierUndefined,
            StopReason::SingularJacobian { .. } => StopKind::SingularJacobian,
            StopReason::SingularMobility { .. } => StopKind::SingularMobility,
            StopReason::SingularMetric { .. } => StopKind::SingularMetric,
            StopReason::NoCrossingFreeStep { .. } => StopKind::NoCrossingFreeStep,
            StopReason::EndsOnWatchedSet { .. } => StopKind::EndsOnWatchedSet,
            StopReason::StepUnderflow { .. } => StopKind::StepUnderflow,
        }
    }

    /// The reason a singular J# or guard projector at λ_k stops the run with.
    pub(crate) fn of_singular(k: usize, s: Singular) -> Self {
        match s {
            Singular::Jacobian(source) => StopReason::SingularJacobian { k, source },
            Singular::Mobility(source) => StopReason::SingularMobility { k, source },
            Singular::Metric(source) => StopReason::SingularMetric { k, source },
        }
    }

    /// The reason an evaluation of λ_k failed.
    pub(crate) fn of_evaluation(k: usize, e: IntegrationError) -> Self {
        match e {
            IntegrationError::NonFinite { .. } => StopReason::Diverged { k, detail: e.to_string() },
            IntegrationError::SingularInertia { .. } => StopReason::InertiaSingular { k, source: e },
            IntegrationError::OnWatchedSet { .. } => StopReason::BarrierUndefined { k, source: e },
        }
    }
}

/// What the observer sees of one θ-iteration k: the state λ_k and everything evaluated there.
pub struct IterationRecord<'a, const N: usize, const M: usize, const R: usize> {
    /// k: the number of updates applied before this state.
    pub index: usize,
    /// λ_k.
    pub lambda: &'a DVector<f64>,
    /// e_k = K(λ_k) − y_d.
    pub error: SVector<f64, R>,
    /// ‖e_k‖.
    pub error_norm: f64,
    /// Step length of the time grid.
    pub dt: f64,
    /// q(t_j) along the path of λ_k.
    pub trajectory: &'a [SVector<f64, N>],
    /// u(t_j).
    pub controls: &'a [SVector<f64, M>],
    /// Pole crossings of the path.
    pub crossings: &'a [Crossing],
    /// Smallest |sin q_a| along the path (None for systems without a watched angle).
    pub min_margin: Option<f64>,
    /// Smallest singular value of J(λ_k).
    pub sigma_min: f64,
    /// Condition number of the matrix inverted for the step (None when no step is taken, or
    /// when its inverse inverts none).
    pub condition: Option<f64>,
    /// ‖λ_{k+1} − λ_k‖ = γ‖J# e_k‖ (None when no step is taken).
    pub step_norm: Option<f64>,
    /// The damping μ applied to the step (None when no step is taken; 0 when undamped).
    pub damping: Option<f64>,
    /// Candidate steps rejected so far in this run (pole guard).
    pub rejected_steps: usize,
}

/// The outcome of one run of the planner.
#[derive(Debug, Clone)]
pub struct Run<const N: usize, const M: usize, const R: usize> {
    /// The run: its name, inverse and guard.
    pub spec: RunSpec,
    /// How it ended.
    pub status: Status,
    /// Why it failed or stopped early, if it did.
    pub reason: Option<StopReason>,
    /// Updates applied.
    pub iterations: usize,
    /// The last evaluated λ.
    pub lambda: DVector<f64>,
    /// Its error e = K(λ) − y_d.
    pub error: SVector<f64, R>,
    /// ‖e‖.
    pub error_norm: f64,
    /// Grid step.
    pub dt: f64,
    /// Its path q(t_j).
    pub trajectory: Vec<SVector<f64, N>>,
    /// Its controls u(t_j).
    pub controls: Vec<SVector<f64, M>>,
    /// Its pole crossings.
    pub crossings: Vec<Crossing>,
    /// Smallest |sin q_a| along it.
    pub min_margin: Option<f64>,
    /// Candidate steps the pole guard rejected.
    pub rejected_steps: usize,
    /// How many of the iterates λ_0..λ_K had a path that crossed a pole.
    pub iterates_crossing: usize,
    /// The smallest |sin q_a| over every iterate's path.
    pub min_margin_all: Option<f64>,
    /// Length of the ground path ∫√(x'² + y'²) dt (polygon through the samples).
    pub path_length: f64,
    /// ∫₀ᵀ |u|² dt = λᵀ G0 λ.
    pub control_energy: f64,
    /// Time spent planning, without the observer's time.
    pub wall_time: Duration,
    /// The θ-stepping's counts: accepted and rejected steps, K and J evaluations, θ, Δθ.
    pub theta: ThetaStats,
    /// The events of the flow located in its steps, in θ order.
    pub events: Vec<Event>,
    /// The resolution verdict: the run solved again at a tighter θ-step (`--check-resolution`;
    /// None without it).
    pub resolution: Option<Resolution>,
}

impl<const N: usize, const M: usize, const R: usize> Run<N, M, R> {
    /// θ* where the flow ended on the watched set ([`StopReason::EndsOnWatchedSet`]), else None.
    pub fn theta_star(&self) -> Option<f64> {
        match self.reason {
            Some(StopReason::EndsOnWatchedSet { theta, .. }) => Some(theta),
            _ => None,
        }
    }
}

/// The class of a run's outcome: what the resolution verdict compares.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutcomeClass {
    /// How it ended.
    pub status: Status,
    /// The kind of its stop reason, if any.
    pub reason_kind: Option<StopKind>,
    /// The kinds of its final path's crossings of the watched set, in time order.
    pub crossings: Vec<CrossingKind>,
}

impl OutcomeClass {
    /// The class of `run`.
    pub fn of<const N: usize, const M: usize, const R: usize>(run: &Run<N, M, R>) -> Self {
        Self {
            status: run.status,
            reason_kind: run.reason.as_ref().map(|r| r.kind()),
            crossings: run.crossings.iter().map(|c| c.kind).collect(),
        }
    }
}

/// The second solve of a run and its verdict (`--check-resolution`, [`crate::method::resolution`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Resolution {
    /// The tighter θ-step the run was solved again with.
    pub setting: ThetaStep,
    /// The class of the second solve's outcome.
    pub class: OutcomeClass,
    /// θ* where the second solve ended on the watched set, if it did.
    pub theta_star: Option<f64>,
    /// The second solve's evaluations of K.
    pub k_evaluations: usize,
    /// The second solve's updates.
    pub iterations: usize,
    /// Whether the two classes agree.
    pub resolved: bool,
}
