//! The pieces of an iteration that every θ-stepper and the driver share
//! ([`crate::method::planner`], [`crate::method::theta_step`]): the evaluated iterate, the step
//! direction d = J#e − κρ(I − J#_W J)W⁻¹∇h from the run's
//! [`Inverse`](crate::method::inverse::Inverse), the tallies, the stop
//! test, the observer's record and the run's summary.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector, SVector};

use crate::method::algorithm::{Algorithm, RunSpec};
use crate::method::events::Event;
use crate::method::guard;
use crate::method::integration::Integrator;
use crate::method::inverse::{Quantities, Sharp, Singular};
use crate::method::run::{IterationRecord, Run, Settings, Status, StopReason};
use crate::method::theta_step::ThetaStats;
use crate::model::{SpeedHooks, WatchedSet};
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::{smallest_singular_value, SpdFactor};
use crate::watch::crossing::{self, Crossing, PathSample};
use crate::watch::samples::{samples_with_rates, samples_with_rates_into};

/// [`samples_with_rates`] for the integrator's last forward pass, with the margin and its
/// gradient taken from the G it has at every node.
pub(crate) fn samples_of<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    it: &Integrator<N, M, R>,
) -> Option<Vec<PathSample>>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    samples_with_rates(sys, it.dt(), &it.trajectory, &it.rates, |w, j, q| w.margin_given_g(q, it.node_g(j)))
}

/// Whether the integrator's last forward pass crosses the watched set, i.e. whether
/// [`crossing::find_crossings`] finds a crossing on its samples ([`samples_of`]), from the node
/// margins alone ([`crossing::any_crossing`]; false for a system without a watched set).
pub(crate) fn path_crosses<S, const N: usize, const M: usize, const R: usize>(sys: &S, it: &Integrator<N, M, R>) -> bool
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let Some(w) = sys.watched() else { return false };
    crossing::any_crossing(it.trajectory.iter().enumerate().map(|(j, q)| w.margin_given_g(q, it.node_g(j)).0))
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

/// The buffers of an iterate's path (its nodes, controls, samples and stage margins, about
/// 150 KB at N = 1000), kept from a retired iterate for the next one: a run gathers an iterate
/// for every candidate it evaluates, and reusing their capacity spares the allocator the
/// allocation and the kernel the pages that glibc hands back on free and faults in again.
#[derive(Default)]
pub(crate) struct PathBuffers<const N: usize, const M: usize> {
    trajectory: Vec<SVector<f64, N>>,
    controls: Vec<SVector<f64, M>>,
    samples: Vec<PathSample>,
    stage_margins: Vec<f64>,
}

impl<const N: usize, const M: usize, const R: usize> Iterate<N, M, R> {
    /// The iterate of the integrator's last forward pass at `lambda`.
    pub(crate) fn of<S>(sys: &S, it: &Integrator<N, M, R>, lambda: &DVector<f64>, target: &SVector<f64, R>) -> Self
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        Self::of_in(sys, it, lambda, target, PathBuffers::default())
    }

    /// [`Self::of`], in `buffers` (the same values: only their capacity is reused).
    pub(crate) fn of_in<S>(
        sys: &S,
        it: &Integrator<N, M, R>,
        lambda: &DVector<f64>,
        target: &SVector<f64, R>,
        buffers: PathBuffers<N, M>,
    ) -> Self
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let PathBuffers { mut trajectory, mut controls, mut samples, mut stage_margins } = buffers;
        trajectory.clear();
        trajectory.extend_from_slice(&it.trajectory);
        controls.clear();
        controls.extend_from_slice(&it.controls);
        let margin = |w: &S::Watched, j, q: &SVector<f64, N>| w.margin_given_g(q, it.node_g(j));
        let samples =
            samples_with_rates_into(sys, it.dt(), &it.trajectory, &it.rates, margin, &mut samples).then_some(samples);
        match samples {
            Some(_) => it.stage_margins_into(sys, &mut stage_margins),
            None => stage_margins.clear(),
        }
        Self {
            lambda: lambda.clone(),
            error: it.output - target,
            trajectory,
            controls,
            crossings: samples.as_deref().map(crossing::find_crossings).unwrap_or_default(),
            min_margin: samples.as_deref().map(crossing::min_abs_margin),
            stage_margins,
            samples,
        }
    }

    /// Its path's buffers, for the next iterate ([`Self::of_in`]).
    pub(crate) fn into_buffers(self) -> PathBuffers<N, M> {
        PathBuffers {
            trajectory: self.trajectory,
            controls: self.controls,
            samples: self.samples.unwrap_or_default(),
            stage_margins: self.stage_margins,
        }
    }
}

/// A step direction d (the update is λ ← λ − γ d) and how it was obtained.
pub(crate) struct Step {
    /// The output correction J#e.
    pub(crate) correction: DVector<f64>,
    /// The pole guard's push κρ(I − J#_W J)W⁻¹∇h (zero without the guard).
    pub(crate) push: DVector<f64>,
    /// The condition number of the matrix inverted (None when the inverse inverts none).
    pub(crate) condition: Option<f64>,
    /// The damping μ applied.
    pub(crate) mu: f64,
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
    /// Updates applied: the run's iterations.
    pub(crate) updates: usize,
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

/// What the observer sees of iterate k, with the step taken from it if there is one, of length
/// γ = `gamma` (the stepper's).
pub(crate) fn iteration_record<'a, const N: usize, const M: usize, const R: usize>(
    k: usize,
    x: &'a Iterate<N, M, R>,
    error_norm: f64,
    it: &Integrator<N, M, R>,
    step: Option<&Step>,
    gamma: f64,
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
        condition: step.and_then(|s| s.condition),
        step_norm: step.map(|s| gamma * scaled_norm(s.direction().as_slice())),
        damping: step.map(|s| s.mu),
        rejected_steps,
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
        resolution: None,
    }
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
    let at = |s: Singular| StopReason::of_singular(k, s);
    let inverse = spec.algorithm.inverse();
    let q = Quantities::of(it, gram);
    if spec.extras().control_metric {
        // W_F first, whoever reads it (the inverse or the guard's projector): a metric that
        // cannot be factorised is the reason, before the inverse's own.
        q.control_metric().map_err(at)?;
    }
    let inv = inverse.sharp(&q, settings.damping).map_err(at)?;
    let e = DMatrix::from_column_slice(R, 1, error.as_slice());
    let correction = DVector::from_column_slice((&inv.matrix * e).as_slice());
    let push = if spec.pole_guard {
        let w = q.weight(inverse.null_space_metric()).map_err(at)?;
        let barrier = guard::null_space_barrier(&it.jacobian, &w, &it.barrier_gradient, settings.damping);
        settings.pole_kappa * fade * barrier.map_err(|s| at(inverse.singular(s)))?
    } else {
        DVector::zeros(correction.len())
    };
    if !correction.iter().chain(push.iter()).all(|v| v.is_finite()) {
        return Err(StopReason::Diverged { k, detail: "the step Δλ is not finite".into() });
    }
    Ok(Step { correction, push, condition: inv.condition, mu: inv.mu })
}

/// J#(λ) of `algorithm` from the integrator's last evaluation, undamped (for the Jacobian
/// transpose Jᵀ, which is not a right inverse).
pub fn right_inverse<const N: usize, const M: usize, const R: usize>(
    algorithm: Algorithm,
    it: &Integrator<N, M, R>,
    gram: &SpdFactor,
) -> Result<Sharp, Singular> {
    algorithm.inverse().sharp(&Quantities::of(it, gram), crate::method::inverse::Damping::None)
}
