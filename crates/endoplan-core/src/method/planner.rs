//! The Jacobian motion planning algorithm (3.4), discretised in θ with step γ:
//!
//! λ_{k+1} = λ_k − γ · J#(λ_k) · (K(λ_k) − y_d),
//!
//! from λ0 until ‖e‖ < tol (converged), the iteration cap (not converged), or an undefined or
//! non-finite step (failed). Every iteration is handed to an observer (the recording), and the
//! run keeps its summary and the last path that was evaluated in full. With
//! `--theta-step adaptive` ([`Settings::theta_step`]) [`solve`] integrates the flow (3.4) with
//! error control instead ([`crate::method::theta_step`]). A run's types are in
//! [`crate::method::run`], re-exported here.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::method::basis::FourierBasis;
use crate::method::events::{self, step::Watching};
use crate::method::guard;
use crate::method::integration::Integrator;
use crate::method::run::{finish, iteration_record, observe, step_direction, stop_check, Iterate, Step, Tally};
use crate::method::theta_step::{adaptive, ThetaStep};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::SpdFactor;

pub use crate::method::algorithm::{Algorithm, DcVariant, Family, PinvVariant, RunSpec, UnknownChoice, Variant};
pub use crate::method::run::{
    right_inverse, IterationRecord, Problem, Run, Settings, Status, StopKind, StopReason, MAX_HALVINGS,
};

/// Runs the planner (3.4) with `spec`'s inverse from `lambda0`, calling `observer` once per
/// θ-iteration; the observer may stop the run by returning `ControlFlow::Break`.
///
/// With the pole guard on, the step is d = J#e − κ(I − J#_W J)W⁻¹∇h (the null-space barrier,
/// see [`guard`]), and a candidate λ − γd whose path crosses a pole while λ's does not is
/// rejected: the next candidate halves the correction γJ#e (at most [`MAX_HALVINGS`] times) with
/// the barrier's push at full γ, then halves the push; γ is restored at the next iteration.
///
/// ```
/// use std::ops::ControlFlow;
/// use endoplan_core::{solve, Algorithm, PinvVariant, Problem, RollingBall, Settings, Status};
/// use nalgebra::{DVector, SVector};
///
/// // The paper's ball from q4 = π/4 to (x, y, ψ) = (0.2, 0.1, 0) in T = 2 with the L² pseudoinverse.
/// let problem = Problem {
///     q0: SVector::from([0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0]),
///     target: SVector::from([0.2, 0.1, 0.0]),
///     horizon: 2.0,
///     harmonics: 2,
///     steps: 200,
/// };
/// let settings = Settings { gamma: 0.5, ..Settings::default() };
/// let mut lambda0 = DVector::zeros(10);
/// lambda0[0] = 1.0;
/// let run = solve(&RollingBall::default(), &problem, &settings, Algorithm::Pinv(PinvVariant::L2), &lambda0, |_| {
///     ControlFlow::Continue(())
/// });
/// assert_eq!(run.status, Status::Converged);
/// assert!(run.error_norm < settings.tol);
/// ```
pub fn solve<S, F, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    spec: impl Into<RunSpec>,
    lambda0: &DVector<f64>,
    mut observer: F,
) -> Run<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    if let ThetaStep::Adaptive { rtol, pair } = settings.theta_step {
        return adaptive::solve(sys, problem, settings, (rtol, pair), spec.into(), lambda0, observer);
    }
    let start = Instant::now();
    let mut observer_time = Duration::ZERO;
    let spec = spec.into();
    let basis = FourierBasis::new(M, problem.harmonics, problem.horizon);
    let gram_matrix = basis.gram(problem.steps);
    let mut it = Integrator::<N, M, R>::new(basis, problem.steps);
    let mut tally = Tally::default();
    let mut iterations = 0;
    let mut current: Option<Iterate<N, M, R>> = None;
    let mut locator = None;

    let (status, reason) = 'run: {
        let gram = match SpdFactor::new(&gram_matrix, "the Gram matrix G0") {
            Ok(g) => g,
            Err(source) => break 'run (Status::Failed, Some(StopReason::SingularMetric { k: 0, source })),
        };
        tally.theta.count_evaluation(true, true);
        if let Err(e) = it.evaluate(sys, &problem.q0, lambda0, spec.extras()) {
            break 'run (Status::Failed, Some(StopReason::of_evaluation(0, e)));
        }
        let mut x = Iterate::of(sys, &it, lambda0, &problem.target);
        let initial_error = scaled_norm(x.error.as_slice());
        loop {
            let k = iterations;
            tally.add(&x);
            let error_norm = scaled_norm(x.error.as_slice());
            // The step, or how the run ends here.
            let next: Result<Step, (Status, Option<StopReason>)> = match stop_check(error_norm, k, settings) {
                Some(end) => Err(end),
                None => {
                    let fade = guard::push_fade(error_norm, initial_error, settings.theta_step);
                    step_direction(&spec, settings, &it, &gram, &x.error, k, fade)
                        .map_err(|r| (Status::Failed, Some(r)))
                }
            };
            let record = iteration_record(k, &x, error_norm, &it, next.as_ref().ok(), settings, tally.rejected_steps);
            let step = match observe(&mut observer, &record, next, &mut observer_time) {
                Ok(step) => step,
                Err(end) => {
                    current = Some(x);
                    break 'run end;
                }
            };
            let theta0 = tally.theta.theta;
            match advance(sys, problem, settings, &spec, &mut it, &x, &step, k, &mut tally) {
                Ok(next) => {
                    report_events(sys, problem, (&mut locator, &it), (&x, &next), theta0, k, &mut tally);
                    x = next;
                    iterations += 1;
                }
                Err((reason, applied)) => {
                    iterations += usize::from(applied);
                    current = Some(x);
                    break 'run (Status::Failed, Some(reason));
                }
            }
        }
    };
    let wall_time = start.elapsed().saturating_sub(observer_time);
    finish(sys, spec, (status, reason, iterations), current, lambda0, &gram_matrix, it.dt(), tally, wall_time)
}

/// Where the fixed step locates its events: to this fraction of the step.
pub const FIXED_EVENT_TOL: f64 = 1e-3;

/// The events of the fixed step from λ_k (`x`, at θ = `theta0`) to λ_{k+1} (`next`), as a report:
/// a change of the final path's crossing class located on the segment λ_k + s(λ_{k+1} − λ_k),
/// which is the update itself at the fraction s of its γ, to [`FIXED_EVENT_TOL`] of the step. The
/// iterates are not touched (the forward passes go to `locator`, and count as
/// `event_evaluations` only, not as K evaluations).
fn report_events<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    integrators: (&mut Option<Integrator<N, M, R>>, &Integrator<N, M, R>),
    (x, next): (&Iterate<N, M, R>, &Iterate<N, M, R>),
    theta0: f64,
    k: usize,
    tally: &mut Tally,
) where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let delta = &next.lambda - &x.lambda;
    let at = |s: f64| &x.lambda + &delta * s;
    let (located, evaluations) =
        events::step::locate(sys, &problem.q0, integrators, x, next, at, FIXED_EVENT_TOL, Watching::ClassChanges);
    tally.theta.event_evaluations += evaluations;
    if let Some(l) = located {
        let delta_theta = tally.theta.theta - theta0;
        tally.events.push(l.event(theta0, delta_theta, k));
    }
}

/// From λ_k (`x`, evaluated in `it`), takes the step λ_{k+1} = λ_k − γ d and evaluates it.
/// With the pole guard, a candidate whose path crosses a pole while λ_k's does not is rejected
/// and a shorter one tried (see [`solve`]). The error says whether the step was applied (a failed evaluation of λ_{k+1})
/// or not (no pole-free step).
#[allow(clippy::too_many_arguments)]
fn advance<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    spec: &RunSpec,
    it: &mut Integrator<N, M, R>,
    x: &Iterate<N, M, R>,
    step: &Step,
    k: usize,
    tally: &mut Tally,
) -> Result<Iterate<N, M, R>, (StopReason, bool)>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let guard = spec.pole_guard && x.crossings.is_empty();
    let attempts = if guard { 2 * MAX_HALVINGS + 1 } else { 1 };
    for attempt in 0..attempts {
        // Rejections first halve the output correction only, keeping the barrier's full push so
        // that near the pole the step turns away from it; then, with the correction at its
        // floor, they halve the push too (a push that overshoots).
        let (gc, gp) = if attempt <= MAX_HALVINGS {
            (settings.gamma * 0.5f64.powi(attempt as i32), settings.gamma)
        } else {
            (0.0, settings.gamma * 0.5f64.powi((attempt - MAX_HALVINGS) as i32))
        };
        let candidate = &x.lambda - gc * &step.correction + gp * &step.push;
        if !candidate.iter().all(|v| v.is_finite()) {
            let detail = "the step Δλ is not finite".to_string();
            return Err((StopReason::Diverged { k, detail }, false));
        }
        tally.theta.count_evaluation(true, false);
        if let Err(e) = it.forward(sys, &problem.q0, &candidate) {
            if attempt + 1 < attempts {
                // A candidate that blows up is no crossing-free step either: try a shorter one.
                tally.rejected_steps += 1;
                tally.theta.undefined_rejections += 1;
                continue;
            }
            return Err((StopReason::of_evaluation(k + 1, e), true));
        }
        let next = Iterate::of(sys, it, &candidate, &problem.target);
        if guard && !next.crossings.is_empty() {
            tally.rejected_steps += 1;
            tally.theta.crossing_rejections += 1;
            continue;
        }
        tally.theta.count_evaluation(false, true);
        // Δθ of this update: the share of the full step's correction it took (the push keeps γ).
        tally.theta.accept(gc / settings.gamma);
        return match it.backward(sys, spec.extras()) {
            Ok(()) => Ok(next),
            Err(e) => Err((StopReason::of_evaluation(k + 1, e), true)),
        };
    }
    Err((StopReason::NoCrossingFreeStep { k, gamma_floor: settings.gamma * 0.5f64.powi(MAX_HALVINGS as i32) }, false))
}
