//! The Jacobian motion planning algorithm (3.4), the one driver of every θ-stepping:
//!
//! λ_{k+1} = λ_k − γ · J#(λ_k) · (K(λ_k) − y_d)
//!
//! with the paper's fixed step, or the flow (3.4) integrated with error control
//! ([`Settings::theta_step`], [`crate::method::theta_step`]), from λ0 until ‖e‖ < tol
//! (converged), the iteration cap (not converged), or an undefined or non-finite step (failed).
//! The driver evaluates λ0, makes the stop test and the step direction with the guard's push
//! faded from the stepper's onset, hands every iteration to an observer (the recording), lets
//! the stepper take each step, and keeps the run's summary and the last path that was evaluated
//! in full. A run's types are in [`crate::method::run`], re-exported here.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::method::basis::FourierBasis;
use crate::method::events::{self, step::Watching};
use crate::method::integration::Integrator;
use crate::method::step::{finish, iteration_record, observe, stop_check, Iterate, Step, Tally};
use crate::method::theta_step::adaptive::AdaptiveStep;
use crate::method::theta_step::fixed::FixedStep;
use crate::method::theta_step::stepper::{Flow, ThetaStepper};
use crate::method::theta_step::ThetaStep;
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::SpdFactor;

pub use crate::method::algorithm::{
    Algorithm, DcFamily, DcVariant, Family, FamilyChoice, FamilyName, PinvFamily, PinvVariant, RunSpec, UnknownChoice,
    Variant,
};
pub use crate::method::run::{IterationRecord, Problem, Run, Settings, Status, StopKind, StopReason};
pub use crate::method::step::right_inverse;
pub use crate::method::theta_step::fixed::MAX_HALVINGS;

/// Runs the planner (3.4) with `spec`'s inverse from `lambda0`, calling `observer` once per
/// θ-iteration; the observer may stop the run by returning `ControlFlow::Break`.
///
/// With the pole guard on, the step is d = J#e − κρ(I − J#_W J)W⁻¹∇h (the null-space barrier,
/// see [`crate::method::guard`]), and a candidate whose path crosses a pole while λ's does not
/// is rejected (see [`crate::method::theta_step::fixed`] and
/// [`crate::method::theta_step::adaptive`] for what each stepping tries next).
///
/// ```
/// use std::ops::ControlFlow;
/// use endoplan_core::{solve, Algorithm, Problem, RollingBall, Settings, Status};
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
/// let run = solve(&RollingBall::default(), &problem, &settings, Algorithm::Pinv, &lambda0, |_| {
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
    observer: F,
) -> Run<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    let spec = spec.into();
    match settings.theta_step {
        ThetaStep::Fixed => drive(sys, problem, settings, spec, lambda0, observer, FixedStep),
        ThetaStep::Adaptive { rtol, pair } => {
            drive(sys, problem, settings, spec, lambda0, observer, AdaptiveStep::new(rtol, pair))
        }
    }
}

/// [`solve`] with `stepper`: the setup, the run and its summary.
fn drive<S, F, T, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    spec: RunSpec,
    lambda0: &DVector<f64>,
    mut observer: F,
    mut stepper: T,
) -> Run<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
    T: ThetaStepper,
{
    let start = Instant::now();
    let mut observer_time = Duration::ZERO;
    let basis = FourierBasis::new(M, problem.harmonics, problem.horizon);
    let gram_matrix = basis.gram(problem.steps);
    let mut it = Integrator::<N, M, R>::new(basis, problem.steps);
    let mut tally = Tally::default();
    tally.theta.mode = settings.theta_step;
    let (status, reason, current) = match SpdFactor::new(&gram_matrix, "the Gram matrix G0") {
        Err(source) => (Status::Failed, Some(StopReason::SingularMetric { k: 0, source }), None),
        Ok(gram) => {
            let mut flow = Flow {
                sys,
                problem,
                settings,
                spec: &spec,
                gram: &gram,
                it: &mut it,
                tally: &mut tally,
                initial_error: f64::NAN,
                locator: None,
                spare: Vec::new(),
            };
            iterate(&mut flow, &mut stepper, lambda0, &mut observer, &mut observer_time)
        }
    };
    let wall_time = start.elapsed().saturating_sub(observer_time);
    let iterations = tally.updates;
    finish(sys, spec, (status, reason, iterations), current, lambda0, &gram_matrix, it.dt(), tally, wall_time)
}

/// How a run ended: its status and reason, and the last iterate evaluated in full.
type Ending<const N: usize, const M: usize, const R: usize> = (Status, Option<StopReason>, Option<Iterate<N, M, R>>);

/// The run from λ0: evaluate it, then per iterate the stop test, the step direction (unless the
/// stepper brought it), the observer's record, and the stepper's step.
fn iterate<S, F, T, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    stepper: &mut T,
    lambda0: &DVector<f64>,
    observer: &mut F,
    observer_time: &mut Duration,
) -> Ending<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
    T: ThetaStepper,
{
    let (sys, problem, settings) = (flow.sys, flow.problem, flow.settings);
    flow.tally.theta.count_evaluation(true, true);
    if let Err(e) = flow.it.evaluate(sys, &problem.q0, lambda0, flow.spec.extras()) {
        return (Status::Failed, Some(StopReason::of_evaluation(0, e)), None);
    }
    let mut x = Iterate::of(sys, flow.it, lambda0, &problem.target);
    flow.initial_error = scaled_norm(x.error.as_slice());
    let mut brought: Option<Step> = None;
    let mut end_here: Option<StopReason> = None;
    loop {
        let k = flow.tally.updates;
        flow.tally.add(&x);
        let error_norm = scaled_norm(x.error.as_slice());
        // The step, or how the run ends here.
        let next: Result<Step, (Status, Option<StopReason>)> =
            match (end_here.take(), stop_check(error_norm, k, settings)) {
                (Some(reason), _) => Err((Status::Failed, Some(reason))),
                (None, Some(end)) => Err(end),
                (None, None) => match brought.take() {
                    Some(d) => Ok(d),
                    None => {
                        flow.direction(&x.error, k, stepper.push_fade_onset()).map_err(|r| (Status::Failed, Some(r)))
                    }
                },
            };
        if k == 0 {
            stepper.begin(&x, next.as_ref().ok());
        }
        let gamma = stepper.gamma(settings);
        let record = iteration_record(k, &x, error_norm, flow.it, next.as_ref().ok(), gamma, flow.tally.rejected_steps);
        let d = match observe(observer, &record, next, observer_time) {
            Ok(d) => d,
            Err((status, reason)) => return (status, reason, Some(x)),
        };
        let theta0 = flow.tally.theta.theta;
        match stepper.step(flow, &x, &d, k, f64::INFINITY) {
            Ok(accepted) => {
                if !stepper.locates_events() {
                    report_events(flow, (&x, &accepted.next), theta0, k);
                }
                flow.retire(std::mem::replace(&mut x, accepted.next));
                brought = accepted.direction;
                end_here = accepted.end;
                flow.tally.updates += 1;
            }
            Err(failure) => {
                flow.tally.updates += usize::from(failure.applied);
                return (Status::Failed, Some(failure.reason), Some(x));
            }
        }
    }
}

/// Where the driver locates the events it reports on a step's chord: to this fraction of the step.
pub const CHORD_EVENT_TOL: f64 = 1e-3;

/// The events of the accepted step from λ_k (`x`, at θ = `theta0`) to λ_{k+1} (`next`), as a
/// report: a change of the final path's crossing class located on the chord
/// λ_k + s(λ_{k+1} − λ_k) (for the fixed step the update itself at the fraction s of its γ) to
/// [`CHORD_EVENT_TOL`] of the step. The iterates are not touched: the forward passes go to the
/// flow's locator and count as `event_evaluations` only, not as K evaluations.
fn report_events<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    (x, next): (&Iterate<N, M, R>, &Iterate<N, M, R>),
    theta0: f64,
    k: usize,
) where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let delta = &next.lambda - &x.lambda;
    let at = |s: f64| &x.lambda + &delta * s;
    let integrators = (&mut flow.locator, &*flow.it);
    let (located, evaluations) = events::step::locate(
        flow.sys,
        &flow.problem.q0,
        integrators,
        x,
        next,
        at,
        CHORD_EVENT_TOL,
        Watching::ClassChanges,
    );
    flow.tally.theta.event_evaluations += evaluations;
    if let Some(l) = located {
        let delta_theta = flow.tally.theta.theta - theta0;
        flow.tally.events.push(l.event(theta0, delta_theta, k));
    }
}
