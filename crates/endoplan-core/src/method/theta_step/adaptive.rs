//! The adaptive θ-stepping (`--theta-step adaptive[:RTOL]`): the flow (3.4) in η = γθ,
//!
//! dλ/dη = −(σ J#(λ)e(λ) − ρ(‖e‖) κ (I − J#_W J) W⁻¹∇h),
//!
//! integrated by an embedded explicit Runge–Kutta pair ([`Pair`]) with error control on λ, a PI
//! controller and the cap Δη ≤ [`MAX_STEP`] (see [`crate::method::theta_step`]); σ = 1 except
//! after the guard's crossing rejections, ρ the push's fade.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::method::algorithm::RunSpec;
use crate::method::basis::FourierBasis;
use crate::method::guard;
use crate::method::integration::Integrator;
use crate::method::run::{
    finish, iteration_record, observe, step_direction, stop_check, Iterate, IterationRecord, Problem, Run, Settings,
    Status, Step, StopReason, Tally, MAX_HALVINGS,
};
use crate::method::theta_step::{Pair, Tableau, MAX_STEP, MIN_STEP};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::SpdFactor;

/// The step-size controller: a PI controller on accepted steps (Gustafsson's, with Hairer &
/// Wanner's constants), the safety-factor rule on rejections, no growth right after one. With
/// the pole guard, `sigma` throttles the output correction: the flow integrated is
/// dλ/dθ = −γ(σJ#e − κρ push), σ = 1 except after crossing rejections (see [`advance`]).
struct Controller {
    h: f64,
    exponent: f64,
    err_prev: f64,
    after_rejection: bool,
    sigma: f64,
}

/// Halvings of the correction's weight σ a crossing rejection tries before the step itself is
/// halved (as the fixed step's [`MAX_HALVINGS`]).
const SIGMA_FLOOR: f64 = 1.0 / (1u64 << MAX_HALVINGS) as f64;

impl Controller {
    fn accept(&mut self, err: f64) {
        self.sigma = (2.0 * self.sigma).min(1.0);
        let err = err.max(1e-10);
        let fac = 0.9 * err.powf(-0.7 * self.exponent) * self.err_prev.powf(0.4 * self.exponent);
        let fac = if self.after_rejection { fac.clamp(0.2, 1.0) } else { fac.clamp(0.2, 5.0) };
        self.h = (self.h * fac).min(MAX_STEP);
        self.err_prev = err.max(1e-4);
        self.after_rejection = false;
    }

    fn reject(&mut self, factor: f64) {
        self.h *= factor;
        self.after_rejection = true;
    }
}

/// How one attempted step ended.
enum Attempt<const N: usize, const M: usize, const R: usize> {
    /// Accepted: λ_{n+1}, its step and the error ratio.
    Accepted(Box<Iterate<N, M, R>>, Step, f64),
    /// The error test failed with this ratio.
    Error(f64),
    /// λ_{n+1}'s path crosses the watched set.
    Crossing,
    /// The step is undefined at a stage.
    Undefined(StopReason),
}

/// What every attempt needs.
struct Flow<'a, S: ?Sized, const N: usize, const M: usize, const R: usize> {
    /// ‖e0‖, the reference of the push's fade.
    initial_error: f64,
    sys: &'a S,
    problem: &'a Problem<N, R>,
    settings: &'a Settings,
    spec: &'a RunSpec,
    it: Integrator<N, M, R>,
    tally: Tally,
    rtol: f64,
    tableau: Tableau,
}

/// [`crate::method::planner::solve`] with `--theta-step adaptive` at `rtol` with `pair`: the
/// same stop rules, observer and summary, one iteration per accepted step.
pub(crate) fn solve<S, F, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    (rtol, pair): (f64, Pair),
    spec: RunSpec,
    lambda0: &DVector<f64>,
    mut observer: F,
) -> Run<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    let start = Instant::now();
    let mut observer_time = Duration::ZERO;
    let basis = FourierBasis::new(M, problem.harmonics, problem.horizon);
    let gram_matrix = basis.gram(problem.steps);
    let it = Integrator::<N, M, R>::new(basis, problem.steps);
    let mut tally = Tally::default();
    tally.theta.mode = settings.theta_step;
    let mut flow =
        Flow { initial_error: f64::NAN, sys, problem, settings, spec: &spec, it, tally, rtol, tableau: pair.tableau() };
    let mut current = None;
    let (status, reason) = 'run: {
        let gram = match SpdFactor::new(&gram_matrix, "the Gram matrix G0") {
            Ok(g) => g,
            Err(source) => break 'run (Status::Failed, Some(StopReason::SingularMetric { k: 0, source })),
        };
        flow.tally.theta.count_evaluation(true, true);
        if let Err(e) = flow.it.evaluate(sys, &problem.q0, lambda0, spec.extras()) {
            break 'run (Status::Failed, Some(StopReason::of_evaluation(0, e)));
        }
        let mut x = Iterate::of(sys, &flow.it, lambda0, &problem.target);
        flow.initial_error = scaled_norm(x.error.as_slice());
        let mut step = step_direction(&spec, settings, &flow.it, &gram, &x.error, 0, 1.0);
        let mut ctl = None;
        loop {
            let k = flow.tally.theta.accepted;
            flow.tally.add(&x);
            let error_norm = scaled_norm(x.error.as_slice());
            let next = match stop_check(error_norm, k, settings) {
                Some(end) => Err(end),
                None => step.map_err(|r| (Status::Failed, Some(r))),
            };
            let ctl = ctl.get_or_insert_with(|| initial_controller(&flow, &x, next.as_ref().ok()));
            let shown = Settings { gamma: ctl.h, ..*settings };
            let rejected = flow.tally.rejected_steps;
            let record = iteration_record(k, &x, error_norm, &flow.it, next.as_ref().ok(), &shown, rejected);
            let d = match observe(&mut observer, &record, next, &mut observer_time) {
                Ok(d) => d,
                Err(end) => {
                    current = Some(x);
                    break 'run end;
                }
            };
            match advance(&mut flow, &gram, &x, &d, ctl, k) {
                Ok((next_x, next_step)) => {
                    x = next_x;
                    step = Ok(next_step);
                }
                Err(reason) => {
                    current = Some(x);
                    break 'run (Status::Failed, Some(reason));
                }
            }
        }
    };
    let wall_time = start.elapsed().saturating_sub(observer_time);
    let (dt, tally) = (flow.it.dt(), flow.tally);
    let iterations = tally.theta.accepted;
    finish(sys, spec, (status, reason, iterations), current, lambda0, &gram_matrix, dt, tally, wall_time)
}

/// The first step: Δη with Δη²‖d‖/2 = the error scale (the local error of Euler's method when
/// ‖d'‖ ≈ ‖d‖, as on the linear flow), halved, at most the full step.
fn initial_controller<S: ?Sized, const N: usize, const M: usize, const R: usize>(
    flow: &Flow<'_, S, N, M, R>,
    x: &Iterate<N, M, R>,
    step: Option<&Step>,
) -> Controller {
    let scale = flow.rtol * (1.0 + scaled_norm(x.lambda.as_slice()));
    let size = step.map_or(1.0, |s| scaled_norm(s.direction().as_slice()));
    let h = if size > 0.0 { 0.5 * (2.0 * scale / size).powf(flow.tableau.exponent) } else { MAX_STEP };
    let exponent = flow.tableau.exponent;
    Controller { h: h.clamp(MIN_STEP, MAX_STEP), exponent, err_prev: 1.0, after_rejection: false, sigma: 1.0 }
}

/// From λ_n (`x`, with its step `d`) tries steps until one is accepted (λ_{n+1} and its step,
/// evaluated in the integrator) or the step falls below [`MIN_STEP`].
fn advance<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    gram: &SpdFactor,
    x: &Iterate<N, M, R>,
    d: &Step,
    ctl: &mut Controller,
    k: usize,
) -> Result<(Iterate<N, M, R>, Step), StopReason>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let guard = flow.spec.pole_guard && x.crossings.is_empty();
    let mut last: Option<StopReason> = None;
    loop {
        let h = ctl.h;
        if h < MIN_STEP {
            let delta_theta = h / flow.settings.gamma;
            return Err(last.unwrap_or(StopReason::StepUnderflow { k, delta_theta }));
        }
        let attempt = attempt(flow, gram, x, d, (h, ctl.sigma), guard, k);
        let theta = &mut flow.tally.theta;
        if !matches!(attempt, Attempt::Accepted(..)) {
            flow.tally.rejected_steps += 1;
        }
        match attempt {
            Attempt::Accepted(next, step, err) => {
                ctl.accept(err);
                theta.accept(h / flow.settings.gamma);
                return Ok((*next, step));
            }
            Attempt::Error(err) => {
                theta.error_rejections += 1;
                ctl.reject((0.9 * err.powf(-ctl.exponent)).clamp(0.2, 0.9));
                last = None;
            }
            Attempt::Crossing => {
                // As the fixed step does: first throttle the correction (the push, which turns
                // the path away from the pole, keeps its weight), then shorten the step.
                theta.crossing_rejections += 1;
                if ctl.sigma > SIGMA_FLOOR {
                    ctl.sigma *= 0.5;
                } else {
                    ctl.reject(0.5);
                }
                last = Some(StopReason::NoCrossingFreeStep { k, gamma_floor: h });
            }
            Attempt::Undefined(reason) => {
                theta.undefined_rejections += 1;
                ctl.reject(0.25);
                last = Some(reason);
            }
        }
    }
}

/// One attempted step of size Δη = `h` from λ_n: every stage evaluated (K, J, the step), the
/// candidate's path checked for crossings when `guard`, then the error test.
fn attempt<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    gram: &SpdFactor,
    x: &Iterate<N, M, R>,
    d: &Step,
    (h, sigma): (f64, f64),
    guard: bool,
    k: usize,
) -> Attempt<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let (sys, problem, spec) = (flow.sys, flow.problem, flow.spec);
    let slope = |s: &Step| &s.correction * sigma - &s.push;
    let mut slopes = vec![slope(d)];
    let stages = flow.tableau.a.len();
    let mut candidate = None;
    let mut last_step = None;
    for (i, row) in flow.tableau.a.iter().enumerate() {
        let mut point = x.lambda.clone();
        for (a, s) in row.iter().zip(&slopes) {
            if *a != 0.0 {
                point.axpy(-h * a, s, 1.0);
            }
        }
        if !point.iter().all(|v| v.is_finite()) {
            return Attempt::Undefined(StopReason::Diverged { k: k + 1, detail: "the step Δλ is not finite".into() });
        }
        flow.tally.theta.count_evaluation(true, false);
        if let Err(e) = flow.it.forward(sys, &problem.q0, &point) {
            return Attempt::Undefined(StopReason::of_evaluation(k + 1, e));
        }
        let error = flow.it.output - problem.target;
        if i + 1 == stages {
            let next = Iterate::of(sys, &flow.it, &point, &problem.target);
            if guard && !next.crossings.is_empty() {
                return Attempt::Crossing;
            }
            candidate = Some(next);
        }
        flow.tally.theta.count_evaluation(false, true);
        if let Err(e) = flow.it.backward(sys, spec.extras()) {
            return Attempt::Undefined(StopReason::of_evaluation(k + 1, e));
        }
        let fade = guard::push_fade(scaled_norm(error.as_slice()), flow.initial_error, flow.settings.theta_step);
        match step_direction(spec, flow.settings, &flow.it, gram, &error, k + 1, fade) {
            Ok(step) => {
                slopes.push(slope(&step));
                last_step = Some(step);
            }
            Err(reason) => return Attempt::Undefined(reason),
        }
    }
    let (Some(next), Some(step)) = (candidate, last_step) else {
        // Every pair has a stage; a tableau without one has no step to offer.
        return Attempt::Undefined(StopReason::Diverged { k: k + 1, detail: "the pair has no stage".into() });
    };
    let mut estimate = DVector::zeros(x.lambda.len());
    for (e, s) in flow.tableau.e.iter().zip(&slopes) {
        if *e != 0.0 {
            estimate.axpy(h * e, s, 1.0);
        }
    }
    let size = scaled_norm(x.lambda.as_slice()).max(scaled_norm(next.lambda.as_slice()));
    let err = scaled_norm(estimate.as_slice()) / (flow.rtol * (1.0 + size));
    if err <= 1.0 {
        Attempt::Accepted(Box::new(next), step, err)
    } else {
        Attempt::Error(err)
    }
}
