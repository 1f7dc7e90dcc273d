//! The adaptive θ-stepping (`--theta-step adaptive[:RTOL]`): the flow (3.4) in η = γθ,
//!
//! dλ/dη = −(σ J#(λ)e(λ) − ρ(‖e‖) κ (I − J#_W J) W⁻¹∇h),
//!
//! integrated by an embedded explicit Runge–Kutta pair ([`Pair`]) with error control on λ, a PI
//! controller and the cap Δη ≤ [`MAX_STEP`] (see [`crate::method::theta_step`]); σ = 1 except
//! after the guard's crossing rejections, ρ the push's fade.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector};

use crate::method::algorithm::{Algorithm, DcVariant, RunSpec};
use crate::method::events::step::Watching;
use crate::method::events::{self, Event, EventKind};
use crate::method::theta_step::slide::{self, Held, Hold, Slide};
use crate::method::basis::FourierBasis;
use crate::method::guard;
use crate::method::integration::Integrator;
use crate::method::run::{
    ends_on_watched_set, finish, held_direction, iteration_record, observe, step_direction, stop_check, Iterate, IterationRecord, Problem, Run,
    Settings, Status, Step, StopReason, Tally, MAX_HALVINGS,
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
    /// σ of the last accepted step (before [`Controller::accept`] let it grow back).
    sigma_used: f64,
}

/// Halvings of the correction's weight σ a crossing rejection tries before the step itself is
/// halved (as the fixed step's [`MAX_HALVINGS`]).
const SIGMA_FLOOR: f64 = 1.0 / (1u64 << MAX_HALVINGS) as f64;

impl Controller {
    fn accept(&mut self, err: f64) {
        self.sigma_used = self.sigma;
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
    pair: Pair,
    tableau: Tableau,
    /// The integrator that evaluates paths inside a step to locate its events (so that `it`
    /// keeps λ_{n+1}'s evaluation).
    locator: Option<Integrator<N, M, R>>,
    /// The margins the pole guard's sliding flow holds ([`slide`]; empty: the plain flow).
    slide: Slide,
}

/// How an accepted step ends: at λ_{n+1} with its step, or at an event θ* where the flow cannot
/// be continued (the path there, and why).
enum Advanced<const N: usize, const M: usize, const R: usize> {
    Next(Iterate<N, M, R>, Step),
    Terminal(Iterate<N, M, R>, StopReason),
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
    let mut flow = Flow {
        initial_error: f64::NAN,
        sys,
        problem,
        settings,
        spec: &spec,
        it,
        tally,
        rtol,
        pair,
        tableau: pair.tableau(),
        locator: None,
        slide: Slide::default(),
    };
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
        let mut end_here: Option<StopReason> = None;
        loop {
            let k = flow.tally.theta.accepted;
            flow.tally.add(&x);
            let error_norm = scaled_norm(x.error.as_slice());
            let next = match (end_here.take(), stop_check(error_norm, k, settings)) {
                (Some(reason), _) => Err((Status::Failed, Some(reason))),
                (None, Some(end)) => Err(end),
                (None, None) => step.map_err(|r| (Status::Failed, Some(r))),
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
                Ok(Advanced::Next(next_x, next_step)) => {
                    x = next_x;
                    step = Ok(next_step);
                }
                Ok(Advanced::Terminal(last, reason)) => {
                    x = last;
                    step = Err(reason.clone());
                    end_here = Some(reason);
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
    Controller {
        h: h.clamp(MIN_STEP, MAX_STEP),
        exponent,
        err_prev: 1.0,
        after_rejection: false,
        sigma: 1.0,
        sigma_used: 1.0,
    }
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
) -> Result<Advanced<N, M, R>, StopReason>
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
        if !matches!(attempt, Attempt::Accepted(..)) {
            flow.tally.rejected_steps += 1;
        }
        let theta = &mut flow.tally.theta;
        match attempt {
            Attempt::Accepted(next, step, err) => {
                ctl.accept(err);
                let sigma = ctl.sigma_used;
                if let Some(end) = step_events(flow, x, d, (&next, &step), (h, sigma), k) {
                    return Ok(end);
                }
                flow.tally.theta.accept(h / flow.settings.gamma);
                let mut step = step;
                if guard && next.crossings.is_empty() {
                    slide_transition(flow, gram, (&next, &mut step), h, k);
                }
                return Ok(Advanced::Next(*next, step));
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
    let slope = |s: &Step| slide::slope(s, sigma);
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
            Ok(mut step) => {
                if !flow.slide.held.is_empty() {
                    let margins = slide::node_margins(sys, &flow.it);
                    let held: Vec<Held> =
                        flow.slide.held.iter().map(|h| slide::follow(&margins, h).unwrap_or(*h)).collect();
                    match hold_of(flow, gram, &held, &margins, k + 1) {
                        Ok(hold) => step.slide = Some(hold),
                        Err(reason) => return Attempt::Undefined(reason),
                    }
                }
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
    let mut rtol = flow.rtol;
    if let Ok(v) = std::env::var("RTOL_SWITCH") {
        // "THETA:RTOL_BEFORE:RTOL_AFTER"
        let f: Vec<f64> = v.split(':').map(|x| x.parse().unwrap()).collect();
        rtol = if flow.tally.theta.theta < f[0] { f[1] } else { f[2] };
    }
    let err = scaled_norm(estimate.as_slice()) / (rtol * (1.0 + size));
    if err <= 1.0 {
        Attempt::Accepted(Box::new(next), step, err)
    } else {
        Attempt::Error(err)
    }
}

/// λ(s), s ∈ [0, 1], on the accepted step from λ_n = `x` to λ_{n+1} = `next` of size Δη = `h`:
/// the pair's dense output. Heun–Euler advances with Euler, whose step is linear in its size, so
/// λ(s) is the Euler step of size sΔη; the other pairs take the cubic Hermite interpolant of
/// λ_n, λ_{n+1} and the slopes −Δη·slope there (both evaluated: the pairs are FSAL), which is
/// third-order accurate.
fn dense_output(pair: Pair, x: &DVector<f64>, next: &DVector<f64>, slopes: (&DVector<f64>, &DVector<f64>), h: f64, s: f64) -> DVector<f64> {
    if pair == Pair::HeunEuler {
        return x + (next - x) * s;
    }
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
    x * h00 + next * h01 - slopes.0 * (h * h10) - slopes.1 * (h * h11)
}

/// Whether `spec`'s vector field is undefined where a sample of the path lies on the watched
/// set, so that the flow cannot be continued through it: the projected DC inverse, which needs
/// F⁻¹ at every sample (and in the continuous limit its D = ∫ΛᵀBF⁻¹BᵀΛ dt diverges as the path
/// touches the set).
fn undefined_on_watched_set(spec: &RunSpec) -> bool {
    spec.algorithm == Algorithm::Dc(DcVariant::Projected)
}

/// The events in the accepted step from λ_n = `x` (with its step `d`) to λ_{n+1} (`next` with its
/// step), of size Δη = `h` with the correction's weight σ: located on the dense output to a
/// bracket of width RTOL in the step's fraction, and recorded. For a run whose field is undefined
/// on the watched set ([`undefined_on_watched_set`]), the first path sample reaching the set ends
/// the flow there: the step ends at θ* and the run with [`StopReason::EndsOnWatchedSet`]
/// (returned). Every other change of the final path's crossing class is recorded and the step
/// kept: their vector fields are smooth across it, so ending the step there would change nothing
/// but cost an evaluation.
fn step_events<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    x: &Iterate<N, M, R>,
    d: &Step,
    (next, step): (&Iterate<N, M, R>, &Step),
    (h, sigma): (f64, f64),
    k: usize,
) -> Option<Advanced<N, M, R>>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let terminal = undefined_on_watched_set(flow.spec);
    let watching = if terminal { Watching::SingularSet } else { Watching::ClassChanges };
    let slopes = (slide::slope(d, sigma), slide::slope(step, sigma));
    let (sys, problem, pair) = (flow.sys, flow.problem, flow.pair);
    let at = |s: f64| dense_output(pair, &x.lambda, &next.lambda, (&slopes.0, &slopes.1), h, s);
    let tol = flow.rtol.clamp(1e-12, 0.1);
    let (located, evaluations) =
        events::step::locate(sys, &problem.q0, (&mut flow.locator, &flow.it), x, next, at, tol, watching);
    let theta = &mut flow.tally.theta;
    theta.k_evaluations += evaluations;
    theta.event_evaluations += evaluations;
    let located = located?;
    let delta_theta = h / flow.settings.gamma;
    let event = located.event(theta.theta, delta_theta, k);
    if !terminal {
        flow.tally.events.push(event);
        return None;
    }
    // The flow ends at θ*: the last point of the bracket where its field is still defined is the
    // run's last iterate.
    let lambda = dense_output(pair, &x.lambda, &next.lambda, (&slopes.0, &slopes.1), h, located.s_lo);
    theta.count_evaluation(true, false);
    let last = match flow.locator.as_mut().map(|l| l.forward(sys, &problem.q0, &lambda)) {
        Some(Ok(())) => flow.locator.as_ref().map(|l| Iterate::of(sys, l, &lambda, &problem.target)),
        _ => None,
    }?;
    theta.accept(located.s_lo * delta_theta);
    let reason = ends_on_watched_set(sys, &last, &event, k + 1);
    flow.tally.events.push(event);
    Some(Advanced::Terminal(last, reason))
}

/// The sliding flow's [`Hold`] of the margins `held` at the integrator's last evaluation (whose
/// node margins are `margins`): per held margin ∇m_i, n_i = (I − J#_W J)W⁻¹∇m_i and
/// r_i = target_i − m_i (see [`slide`]).
fn hold_of<S, const N: usize, const M: usize, const R: usize>(
    flow: &Flow<'_, S, N, M, R>,
    gram: &SpdFactor,
    held: &[Held],
    margins: &[crate::watch::crossing::PathSample],
    k: usize,
) -> Result<Hold, StopReason>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let s = flow.it.basis.len();
    let (mut g, mut n) = (DMatrix::zeros(s, held.len()), DMatrix::zeros(s, held.len()));
    let mut r = DVector::zeros(held.len());
    for (i, h) in held.iter().enumerate() {
        let undefined = || StopReason::Diverged { k, detail: "the held margin's gradient is not finite".into() };
        let grad = flow.it.node_margin_gradient(flow.sys, h.node).ok_or_else(undefined)?;
        n.set_column(i, &held_direction(flow.spec, flow.settings, &flow.it, gram, &grad, k)?);
        g.set_column(i, &grad);
        r[i] = h.target - margins.get(h.node).map_or(h.target, |p| p.value[0]);
    }
    Ok(Hold { g, n, r })
}

/// After an accepted guarded step to λ_{n+1} (`next`, whose `step` is evaluated in the
/// integrator), of size Δη = `h`: the sliding flow lets go of the margins where the correction no
/// longer points into the set, and takes hold of those next to the set where the last
/// [`slide::STIFF_STEPS`] steps were stiff (Δη·μ in [[`slide::STIFF`], [`slide::STIFF_LIMIT`]]
/// with μ = |∇m·push|/|m|, the barrier layer's rate) and the correction points into it, each a
/// [`EventKind::Touch`] event at θ_{n+1}. `step` gets the [`Hold`] of the margins held.
fn slide_transition<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    gram: &SpdFactor,
    (next, step): (&Iterate<N, M, R>, &mut Step),
    h: f64,
    k: usize,
) where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let Some(samples) = next.samples.as_deref() else { return };
    if flow.slide.held.is_empty() && !next.min_margin.is_some_and(|m| m < slide::NEAR) {
        flow.slide.stiff_steps = 0;
        return;
    }
    // The candidates: the held margins where they are now, and every stretch next to the set.
    let mut candidates: Vec<(Held, bool)> =
        flow.slide.held.iter().filter_map(|h| slide::follow(samples, h)).map(|h| (h, true)).collect();
    for m in slide::near_minima(samples) {
        if !candidates.iter().any(|(c, _)| c.node.abs_diff(m.node) <= 20) {
            candidates.push((m, false));
        }
    }
    let all: Vec<Held> = candidates.iter().map(|c| c.0).collect();
    let Ok(hold) = hold_of(flow, gram, &all, samples, k + 1) else { return };
    let mut keep = Vec::new();
    let mut stiff = Vec::new();
    for (i, (held, was_held)) in candidates.iter().enumerate() {
        let grad = hold.g.column(i).into_owned();
        if !slide::correction_into_set(&step.correction, &grad, held.sign) {
            continue;
        }
        let mu = (grad.dot(&step.push) / samples[held.node].value[0]).abs();
        if *was_held {
            keep.push(i);
        } else if (slide::STIFF..=slide::STIFF_LIMIT).contains(&(h * mu)) {
            stiff.push(i);
        }
    }
    flow.slide.stiff_steps = if stiff.is_empty() { 0 } else { flow.slide.stiff_steps + 1 };
    if flow.slide.stiff_steps >= slide::STIFF_STEPS {
        for &i in &stiff {
            let p = &samples[candidates[i].0.node];
            flow.tally.events.push(Event {
                theta: flow.tally.theta.theta,
                theta_tolerance: 0.0,
                kind: EventKind::Touch,
                t: p.t,
                x: p.value[1],
                y: p.value[2],
                watched: p.kind,
                margin: p.value[0].abs(),
                crossings: Vec::new(),
                step: k,
            });
        }
        keep.extend(stiff);
        flow.slide.stiff_steps = 0;
    }
    flow.slide.held = keep.iter().map(|&i| candidates[i].0).collect();
    step.slide = (!keep.is_empty()).then(|| Hold {
        g: hold.g.select_columns(&keep),
        n: hold.n.select_columns(&keep),
        r: DVector::from_iterator(keep.len(), keep.iter().map(|&i| hold.r[i])),
    });
}
