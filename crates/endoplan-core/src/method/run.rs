//! A run of the planner (3.4): its problem and settings, how it ends, what the observer sees of
//! each iteration and the run's summary, and the pieces of an iteration both θ-steppings share
//! ([`crate::method::planner`]'s fixed step and [`crate::method::theta_step::adaptive`]): the
//! evaluated iterate, the step direction d = J#e − κρ(I − J#_W J)W⁻¹∇h, the tallies, the stop
//! test and the summary.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector, SVector};
use thiserror::Error;

use crate::method::algorithm::{Algorithm, DcVariant, PinvVariant, RunSpec};
use crate::method::events::Event;
use crate::method::guard;
use crate::method::integration::{IntegrationError, Integrator};
use crate::method::inverse::{self, Damping, RightInverse, Weight};
use crate::method::inverse_sqrt;
use crate::method::theta_step::{ThetaStats, ThetaStep};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::{smallest_singular_value, SingularMatrix, SpdFactor};
use crate::watch::crossing::{self, Crossing, PathSample};
use crate::watch::samples::samples_with_rates;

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
    /// The matrix a pseudoinverse or the restricted DC inverse inverts is singular.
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
        "the flow ends on the watched {what} ({touched}) at θ* = {theta:.6} ± {tolerance:.1e} (iteration {k}; \
         the path's crossings there: {labels}; smallest margin {margin:.1e})"
    )]
    EndsOnWatchedSet {
        /// The iteration (the accepted steps up to θ*).
        k: usize,
        /// θ*: where a sample of the path reaches the set.
        theta: f64,
        /// The width of the bracket θ* was located to (the run's last iterate is at its near
        /// end, θ* − tolerance, the last point where the field is defined).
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
    /// Condition number of the matrix inverted for the step (None when no step is taken).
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
}

/// [`samples_with_rates`] for the integrator's last forward pass, with the margin and its
/// gradient taken from the G it has at every node.
pub(crate) fn samples_of<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    it: &Integrator<N, M, R>,
) -> Option<Vec<PathSample>>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    samples_with_rates(sys, it.dt(), &it.trajectory, &it.rates, |j, q| sys.margin_given_g(q, it.node_g(j)))
}

/// Ground path length: the polygon through the ground positions of the samples.
fn path_length<S, const N: usize, const M: usize, const R: usize>(sys: &S, trajectory: &[SVector<f64, N>]) -> f64
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let ground: Vec<[f64; 2]> = trajectory.iter().map(|q| sys.ground_position(q)).collect();
    ground.windows(2).fold(0.0, |acc, w| acc + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
}

/// One evaluated iterate λ_k: its path and what the run reports of it.
pub(crate) struct Iterate<const N: usize, const M: usize, const R: usize> {
    /// λ_k.
    pub(crate) lambda: DVector<f64>,
    /// e_k = K(λ_k) − y_d.
    pub(crate) error: SVector<f64, R>,
    /// Its path q(t_j).
    pub(crate) trajectory: Vec<SVector<f64, N>>,
    /// Its controls u(t_j).
    pub(crate) controls: Vec<SVector<f64, M>>,
    /// Its crossings of the watched set.
    pub(crate) crossings: Vec<Crossing>,
    /// The smallest |m| along it.
    pub(crate) min_margin: Option<f64>,
    /// Its samples of the watched margin (None for a system without a watched set).
    pub(crate) samples: Option<Vec<PathSample>>,
    /// The margin at every RK4 stage sample, 4 per step and the end (empty without a watched
    /// set): where the projected DC inverse needs F⁻¹.
    pub(crate) stage_margins: Vec<f64>,
}

impl<const N: usize, const M: usize, const R: usize> Iterate<N, M, R> {
    /// The iterate of the integrator's last forward pass at `lambda`.
    pub(crate) fn of<S>(sys: &S, it: &Integrator<N, M, R>, lambda: &DVector<f64>, target: &SVector<f64, R>) -> Self
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let samples = samples_of(sys, it);
        Self {
            lambda: lambda.clone(),
            error: it.output - target,
            trajectory: it.trajectory.clone(),
            controls: it.controls.clone(),
            crossings: samples.as_deref().map(crossing::find_crossings).unwrap_or_default(),
            min_margin: samples.as_deref().map(crossing::min_abs_margin),
            stage_margins: if samples.is_some() { it.stage_margins(sys) } else { Vec::new() },
            samples,
        }
    }
}

/// A step direction d (the update is λ ← λ − γ d) and how it was obtained.
pub(crate) struct Step {
    /// The output correction J#e.
    pub(crate) correction: DVector<f64>,
    /// The pole guard's push κρ(I − J#_W J)W⁻¹∇h (zero without the guard).
    pub(crate) push: DVector<f64>,
    /// The condition number of the matrix inverted.
    pub(crate) condition: f64,
    /// The damping μ applied.
    pub(crate) mu: f64,
    /// In the pole guard's sliding flow: what holds the margins
    /// ([`crate::method::theta_step::slide::Hold`]).
    pub(crate) slide: Option<crate::method::theta_step::slide::Hold>,
}

impl Step {
    /// d = J#e − κ(I − J#_W J)W⁻¹∇h: the update is λ ← λ − γ d.
    pub(crate) fn direction(&self) -> DVector<f64> {
        &self.correction - &self.push
    }
}

/// The running tallies of a run over its iterates.
#[derive(Default)]
pub(crate) struct Tally {
    /// Candidate steps rejected.
    pub(crate) rejected_steps: usize,
    /// Iterates whose path crossed.
    pub(crate) iterates_crossing: usize,
    /// The smallest |m| over every iterate's path.
    pub(crate) min_margin_all: Option<f64>,
    /// The θ-stepping's counts.
    pub(crate) theta: ThetaStats,
    /// The events located so far.
    pub(crate) events: Vec<Event>,
}

impl Tally {
    pub(crate) fn add<const N: usize, const M: usize, const R: usize>(&mut self, x: &Iterate<N, M, R>) {
        if !x.crossings.is_empty() {
            self.iterates_crossing += 1;
        }
        if let Some(m) = x.min_margin {
            self.min_margin_all = Some(self.min_margin_all.map_or(m, |a| a.min(m)));
        }
    }
}

/// Halvings the pole guard tries of each part of a rejected step (γ·2⁻²⁰ ≈ γ·1e-6): first of
/// the output correction, then of the barrier's push.
pub const MAX_HALVINGS: u32 = 20;

/// Converged (‖e‖ < tol) or at the cap, or None to go on.
pub(crate) fn stop_check(error_norm: f64, k: usize, settings: &Settings) -> Option<(Status, Option<StopReason>)> {
    if error_norm < settings.tol {
        Some((Status::Converged, None))
    } else if k >= settings.max_iter {
        Some((Status::NotConverged, Some(StopReason::IterationCap { max_iter: settings.max_iter })))
    } else {
        None
    }
}

/// Hands iterate k's record to the observer (its time added to `observer_time`, which the run's
/// wall time leaves out) and decides: the step `next` if there is one and the observer lets the
/// run go on, else how the run ends — `next`'s own end first, then the observer's interruption.
pub(crate) fn observe<T, F, const N: usize, const M: usize, const R: usize>(
    observer: &mut F,
    record: &IterationRecord<'_, N, M, R>,
    next: Result<T, (Status, Option<StopReason>)>,
    observer_time: &mut Duration,
) -> Result<T, (Status, Option<StopReason>)>
where
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    let t_obs = Instant::now();
    let flow = observer(record);
    *observer_time += t_obs.elapsed();
    let step = next?;
    if flow.is_break() {
        return Err((Status::NotConverged, Some(StopReason::Interrupted { k: record.index })));
    }
    Ok(step)
}

/// What the observer sees of iterate k, with the step taken from it if there is one.
pub(crate) fn iteration_record<'a, const N: usize, const M: usize, const R: usize>(
    k: usize,
    x: &'a Iterate<N, M, R>,
    error_norm: f64,
    it: &Integrator<N, M, R>,
    step: Option<&Step>,
    settings: &Settings,
    rejected_steps: usize,
) -> IterationRecord<'a, N, M, R> {
    IterationRecord {
        index: k,
        lambda: &x.lambda,
        error: x.error,
        error_norm,
        dt: it.dt(),
        trajectory: &x.trajectory,
        controls: &x.controls,
        crossings: &x.crossings,
        min_margin: x.min_margin,
        sigma_min: smallest_singular_value(&it.jacobian),
        condition: step.map(|s| s.condition),
        step_norm: step.map(|s| settings.gamma * scaled_norm(s.direction().as_slice())),
        damping: step.map(|s| s.mu),
        rejected_steps,
    }
}

/// d = J#(λ) e for `spec`'s inverse from the integrator's last evaluation, minus the pole
/// guard's null-space barrier κρ(I − J#_W J)W⁻¹∇h when the guard is on, ρ = `fade` (see
/// [`guard::push_fade`]).
pub(crate) fn step_direction<const N: usize, const M: usize, const R: usize>(
    spec: &RunSpec,
    settings: &Settings,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
    error: &SVector<f64, R>,
    k: usize,
    fade: f64,
) -> Result<Step, StopReason> {
    let singular = |source: SingularMatrix| match spec.algorithm {
        Algorithm::Dc(DcVariant::Projected) => StopReason::SingularMobility { k, source },
        _ => StopReason::SingularJacobian { k, source },
    };
    let metric = match spec.extras().dc_restricted {
        true => Some(
            SpdFactor::new(&it.metric, "the DC metric ∫PᵀFP")
                .map_err(|source| StopReason::SingularMetric { k, source })?,
        ),
        false => None,
    };
    let inv = right_inverse_with(spec.algorithm, it, gram, metric.as_ref(), settings.damping).map_err(singular)?;
    let e = DMatrix::from_column_slice(R, 1, error.as_slice());
    let correction = DVector::from_column_slice((&inv.matrix * e).as_slice());
    let push = if spec.pole_guard {
        let w = null_space_metric(spec.algorithm, gram, metric.as_ref());
        settings.pole_kappa
            * fade
            * guard::null_space_barrier(&it.jacobian, &w, &it.barrier_gradient, settings.damping).map_err(singular)?
    } else {
        DVector::zeros(correction.len())
    };
    if !correction.iter().chain(push.iter()).all(|v| v.is_finite()) {
        return Err(StopReason::Diverged { k, detail: "the step Δλ is not finite".into() });
    }
    Ok(Step { correction, push, condition: inv.condition, mu: inv.mu, slide: None })
}

/// The stop of a flow that reached the watched set at `event`, with the path `last` there, at
/// iteration `k`.
pub(crate) fn ends_on_watched_set<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    last: &Iterate<N, M, R>,
    event: &Event,
    k: usize,
) -> StopReason
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let watch = sys.watch();
    let labels: Vec<&str> = last.crossings.iter().map(|c| watch.map_or("", |w| w.label(c.kind))).collect();
    StopReason::EndsOnWatchedSet {
        k,
        theta: event.theta,
        tolerance: event.theta_tolerance,
        what: watch.map_or("set", |w| w.name),
        touched: watch.map_or("", |w| w.label(event.watched)),
        labels: if labels.is_empty() { "none".into() } else { labels.join(" ") },
        margin: last.stage_margins.iter().map(|m| m.abs()).fold(f64::INFINITY, f64::min),
    }
}

/// n = (I − J#_W J)W⁻¹∇m: the direction in the null space of J, in the metric W of the guard's
/// push for `spec`, that changes the margin m with gradient `gradient` most per W-norm: moving
/// along it changes m and not the output (to first order).
pub(crate) fn held_direction<const N: usize, const M: usize, const R: usize>(
    spec: &RunSpec,
    settings: &Settings,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
    gradient: &DVector<f64>,
    k: usize,
) -> Result<DVector<f64>, StopReason> {
    let singular = |source: SingularMatrix| StopReason::SingularJacobian { k, source };
    let metric = match spec.extras().dc_restricted {
        true => Some(
            SpdFactor::new(&it.metric, "the DC metric ∫PᵀFP")
                .map_err(|source| StopReason::SingularMetric { k, source })?,
        ),
        false => None,
    };
    let w = null_space_metric(spec.algorithm, gram, metric.as_ref());
    guard::null_space_barrier(&it.jacobian, &w, gradient, settings.damping).map_err(singular)
}

/// The metric W of the guard's null-space projector I − J#_W J: G0 for the L² pseudoinverse, I
/// for the Euclidean one, W_F = ∫PᵀFP for both DC inverses (for the projected DC, whose J# is
/// not an exact right inverse of the λ-Jacobian, the restricted DC's projector keeps the barrier
/// out of the output to first order).
fn null_space_metric<'a>(algorithm: Algorithm, gram: &'a SpdFactor, metric: Option<&'a SpdFactor>) -> Weight<'a> {
    match (algorithm, metric) {
        (Algorithm::Pinv(PinvVariant::Euclidean), _) => Weight::Identity,
        (Algorithm::Dc(_), Some(w)) => Weight::Matrix(w),
        _ => Weight::Matrix(gram),
    }
}

/// The summary of a run that stopped with `status` and `reason` at `current` (None when not even
/// λ0 could be evaluated).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    spec: RunSpec,
    (status, reason, iterations): (Status, Option<StopReason>, usize),
    current: Option<Iterate<N, M, R>>,
    lambda0: &DVector<f64>,
    gram: &DMatrix<f64>,
    dt: f64,
    tally: Tally,
    wall_time: Duration,
) -> Run<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let x = current.unwrap_or_else(|| Iterate {
        lambda: lambda0.clone(),
        error: SVector::from_element(f64::NAN),
        trajectory: Vec::new(),
        controls: Vec::new(),
        crossings: Vec::new(),
        min_margin: None,
        samples: None,
        stage_margins: Vec::new(),
    });
    let path_length = path_length(sys, &x.trajectory);
    let control_energy = (x.lambda.transpose() * gram * &x.lambda)[(0, 0)];
    Run {
        spec,
        status,
        reason,
        iterations,
        error_norm: scaled_norm(x.error.as_slice()),
        error: x.error,
        lambda: x.lambda,
        dt,
        trajectory: x.trajectory,
        controls: x.controls,
        crossings: x.crossings,
        min_margin: x.min_margin,
        rejected_steps: tally.rejected_steps,
        iterates_crossing: tally.iterates_crossing,
        min_margin_all: tally.min_margin_all,
        path_length,
        control_energy,
        wall_time,
        theta: tally.theta,
        events: tally.events,
    }
}

/// J#(λ) for `algorithm` from the integrator's last evaluation, undamped.
pub fn right_inverse<const N: usize, const M: usize, const R: usize>(
    algorithm: Algorithm,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
) -> Result<RightInverse, SingularMatrix> {
    let metric = match algorithm {
        Algorithm::Dc(DcVariant::Restricted) => Some(SpdFactor::new(&it.metric, "the DC metric ∫PᵀFP")?),
        _ => None,
    };
    right_inverse_with(algorithm, it, gram, metric.as_ref(), Damping::None)
}

/// J#(λ) for `algorithm` with `damping`; `metric` is W_F, factorised (needed by the restricted
/// DC inverse).
fn right_inverse_with<const N: usize, const M: usize, const R: usize>(
    algorithm: Algorithm,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
    metric: Option<&SpdFactor>,
    damping: Damping,
) -> Result<RightInverse, SingularMatrix> {
    match (algorithm, metric) {
        (Algorithm::Pinv(PinvVariant::Euclidean), _) => {
            inverse::weighted_right_inverse(&it.jacobian, &Weight::Identity, damping)
        }
        (Algorithm::Dc(DcVariant::Restricted), Some(w)) => {
            inverse::weighted_right_inverse(&it.jacobian, &Weight::Matrix(w), damping)
        }
        (Algorithm::Dc(DcVariant::Projected), _) => {
            let d = DMatrix::from_column_slice(R, R, it.mobility.as_slice());
            match (inverse::projected_dc_inverse(gram, &it.jacobian_f, &d, damping), &it.mobility_root) {
                // Where the equilibrated Cholesky factorisation refuses D, its square-root form.
                (Err(e), Some(root)) => {
                    inverse_sqrt::projected_dc_inverse_root(gram, &it.jacobian_f, root).map_err(|_| e)
                }
                (result, _) => result,
            }
        }
        _ => inverse::weighted_right_inverse(&it.jacobian, &Weight::Matrix(gram), damping),
    }
}
