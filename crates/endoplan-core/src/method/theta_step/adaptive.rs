//! The adaptive θ-stepping (`--theta-step adaptive[:RTOL]`): the flow (3.4) in η = γθ,
//!
//! dλ/dη = −(σ J#(λ)e(λ) − ρ(‖e‖) κ (I − J#_W J) W⁻¹∇h),
//!
//! integrated by an embedded explicit Runge–Kutta pair ([`Pair`]) with error control on λ, a PI
//! controller and the cap Δη ≤ [`MAX_STEP`] (see [`crate::method::theta_step`]); σ = 1 except
//! after the guard's crossing rejections, ρ the push's fade.

use nalgebra::DVector;

use crate::method::algorithm::RunSpec;
use crate::method::events::{self, step::Watching};
use crate::method::run::{Settings, StopReason};
use crate::method::step::{ends_on_watched_set, Iterate, Step};
use crate::method::theta_step::fixed::MAX_HALVINGS;
use crate::method::theta_step::stepper::{Accepted, Attempt, Failure, Flow, ThetaStepper};
use crate::method::theta_step::stiff::{self, Detector, StiffMode};
use crate::method::theta_step::{newton, rosw};
use crate::method::theta_step::{Pair, Tableau, MAX_STEP, MIN_STEP};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;

/// Where the adaptive step's push starts to fade: at ‖e0‖ itself (see
/// [`crate::method::guard::push_fade`]). Its plateaus, where the push's drift off the solution
/// set balances the correction, sit at a level set by RTOL, up to a few tenths of ‖e0‖ at loose
/// RTOL, so its fade starts at once.
pub const PUSH_FADE_ONSET: f64 = 1.0;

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

/// The adaptive stepper: the pair (Heun–Euler once a pair with Newton's tail has reached it), RTOL, the step-size controller (set at λ0), whether the
/// guarded flow's stiff layer has taken the steps over ([`stiff`]), and whether the next step
/// first tries the full step of Newton's tail ([`newton`]).
pub(crate) struct AdaptiveStep {
    rtol: f64,
    pair: Pair,
    tableau: Tableau,
    ctl: Option<Controller>,
    detector: Detector,
    stiff: bool,
    newton_due: bool,
}

impl AdaptiveStep {
    /// The stepping `--theta-step adaptive` at `rtol` with `pair`.
    pub(crate) fn new(rtol: f64, pair: Pair) -> Self {
        Self {
            rtol,
            pair,
            tableau: pair.tableau(),
            ctl: None,
            detector: Detector::default(),
            stiff: false,
            newton_due: false,
        }
    }

    /// The stiff mode for the step from `x` if the linearly implicit step has taken over and
    /// the layer still limits the explicit step (else back to the pair, the controller's
    /// exponent with it).
    fn stiff_mode<S, const N: usize, const M: usize, const R: usize>(
        &mut self,
        flow: &mut Flow<'_, S, N, M, R>,
        x: &Iterate<N, M, R>,
    ) -> Option<StiffMode>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        if !self.stiff {
            return None;
        }
        let ctl = self.ctl.as_mut()?;
        let mode = stiff::mode_at(flow, x, PUSH_FADE_ONSET, false).filter(|m| ctl.h * m.mu >= stiff::EXIT);
        if mode.is_none() {
            self.stiff = false;
            self.detector.reset();
            ctl.exponent = self.tableau.exponent;
        }
        mode
    }

    /// After an accepted explicit step of Δθ = `delta_theta` to `accepted` (whose evaluation
    /// `flow.it` holds): whether the stiff layer now takes the steps over (ROS34PW2's estimate is
    /// of order 2: exponent 1/3).
    fn watch_stiffness<S, const N: usize, const M: usize, const R: usize>(
        &mut self,
        flow: &mut Flow<'_, S, N, M, R>,
        accepted: &Accepted<N, M, R>,
        delta_theta: Option<f64>,
    ) where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let (Some(dt), Some(_)) = (delta_theta, accepted.direction.as_ref()) else { return };
        let mode = stiff::mode_at(flow, &accepted.next, PUSH_FADE_ONSET, true);
        let h = dt * flow.settings.gamma;
        if self.detector.stiff_after(h, mode.as_ref()) {
            if let Some(ctl) = self.ctl.as_mut() {
                self.stiff = true;
                ctl.exponent = rosw::EXPONENT;
            }
        }
    }

    /// Newton's tail ([`Pair::BogackiShampineNewton`]): Heun–Euler from here on, at the full step.
    fn enter_newton_tail(&mut self) {
        self.pair = Pair::HeunEuler;
        self.tableau = self.pair.tableau();
        if let Some(ctl) = self.ctl.as_mut() {
            ctl.exponent = self.tableau.exponent;
            ctl.h = ctl.h.max(MAX_STEP);
        }
    }

    /// The trial full step of Newton's tail from λ_n = `x` ([`newton::trial`]): accepted (Δθ =
    /// 1/γ) and the tail entered if it passes the destination test; else counted as a rejection
    /// (of the error test's kind), and the pair's step is tried.
    fn newton_trial<S, const N: usize, const M: usize, const R: usize>(
        &mut self,
        flow: &mut Flow<'_, S, N, M, R>,
        x: &Iterate<N, M, R>,
        d: &Step,
        k: usize,
    ) -> Option<Accepted<N, M, R>>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let Some((next, step)) = newton::trial(flow, (x, d), (self.rtol, PUSH_FADE_ONSET), k) else {
            flow.tally.rejected_steps += 1;
            flow.tally.theta.error_rejections += 1;
            return None;
        };
        self.enter_newton_tail();
        flow.tally.theta.accept(MAX_STEP / flow.settings.gamma);
        Some(Accepted { next, direction: Some(step), end: None })
    }
}

impl ThetaStepper for AdaptiveStep {
    fn push_fade_onset(&self) -> f64 {
        PUSH_FADE_ONSET
    }

    fn begin<const N: usize, const M: usize, const R: usize>(&mut self, x0: &Iterate<N, M, R>, d: Option<&Step>) {
        self.ctl = Some(initial_controller(self.rtol, &self.tableau, x0, d));
    }

    /// It locates its events on the pair's dense output ([`step_events`]).
    fn locates_events(&self) -> bool {
        true
    }

    /// The controller's Δη, the step it tries next.
    fn gamma(&self, settings: &Settings) -> f64 {
        self.ctl.as_ref().map_or(settings.gamma, |c| c.h)
    }

    /// Tries steps until one is accepted; a bound Δθ ≤ `max_delta_theta` shortens the
    /// controller's step (which goes on from there).
    fn step<S, const N: usize, const M: usize, const R: usize>(
        &mut self,
        flow: &mut Flow<'_, S, N, M, R>,
        x: &Iterate<N, M, R>,
        d: &Step,
        k: usize,
        max_delta_theta: f64,
    ) -> Result<Accepted<N, M, R>, Failure>
    where
        S: SpeedHooks<N, M, R> + ?Sized,
    {
        let (rtol, pair) = (self.rtol, self.pair);
        if self.ctl.is_none() {
            self.ctl = Some(initial_controller(rtol, &self.tableau, x, Some(d)));
        }
        let mode = self.stiff_mode(flow, x);
        let bound = max_delta_theta * flow.settings.gamma;
        if std::mem::take(&mut self.newton_due) && mode.is_none() && bound >= MAX_STEP {
            if let Some(accepted) = self.newton_trial(flow, x, d, k) {
                return Ok(accepted);
            }
        }
        let Some(ctl) = self.ctl.as_mut() else { unreachable!("set above") };
        if bound < ctl.h {
            ctl.h = bound;
        }
        let stepping = Stepping { rtol, pair, tableau: &self.tableau, mode: mode.as_ref() };
        let accepted = advance(flow, &stepping, x, d, ctl, k).map_err(Failure::before)?;
        let explicit = mode.is_none() && accepted.end.is_none();
        if self.pair.newton_tail() && explicit && ctl.h < MAX_STEP && newton::eligible(flow) {
            let h = flow.tally.theta.delta_theta.last().map_or(0.0, |dt| dt * flow.settings.gamma);
            let at = (h, rtol, PUSH_FADE_ONSET);
            self.newton_due = newton::predicted_to_pass(flow, (x, d), &accepted.next, at, k);
        }
        if self.pair.newton_tail() && mode.is_none() && ctl.h >= MAX_STEP {
            self.enter_newton_tail();
        }
        if mode.is_some() {
            flow.tally.theta.stiff_steps += 1;
        } else if accepted.end.is_none() {
            let delta_theta = flow.tally.theta.delta_theta.last().copied();
            self.watch_stiffness(flow, &accepted, delta_theta);
        }
        Ok(accepted)
    }
}

/// The pair and RTOL, as every attempt reads them, and the stiff layer's model when the
/// linearly implicit step ([`stiff::rosw_attempt`]) takes the steps.
struct Stepping<'a> {
    rtol: f64,
    pair: Pair,
    tableau: &'a Tableau,
    mode: Option<&'a StiffMode>,
}

/// The first step: Δη with Δη²‖d‖/2 = the error scale (the local error of Euler's method when
/// ‖d'‖ ≈ ‖d‖, as on the linear flow), halved, at most the full step.
fn initial_controller<const N: usize, const M: usize, const R: usize>(
    rtol: f64,
    tableau: &Tableau,
    x: &Iterate<N, M, R>,
    step: Option<&Step>,
) -> Controller {
    let scale = rtol * (1.0 + scaled_norm(x.lambda.as_slice()));
    let size = step.map_or(1.0, |s| scaled_norm(s.direction().as_slice()));
    let h = if size > 0.0 { 0.5 * (2.0 * scale / size).powf(tableau.exponent) } else { MAX_STEP };
    let exponent = tableau.exponent;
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
/// evaluated in the integrator) or the step falls below [`MIN_STEP`]; an accepted step that
/// reaches the set where the run's field is undefined ends at θ* ([`step_events`]).
fn advance<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    stepping: &Stepping<'_>,
    x: &Iterate<N, M, R>,
    d: &Step,
    ctl: &mut Controller,
    k: usize,
) -> Result<Accepted<N, M, R>, StopReason>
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
        let attempt = match stepping.mode {
            Some(mode) => {
                stiff::rosw_attempt(flow, (stepping.rtol, mode, PUSH_FADE_ONSET), x, d, (h, ctl.sigma), guard, k)
            }
            None => attempt(flow, stepping, x, d, (h, ctl.sigma), guard, k),
        };
        let theta = &mut flow.tally.theta;
        if !matches!(attempt, Attempt::Accepted(..)) {
            flow.tally.rejected_steps += 1;
        }
        match attempt {
            Attempt::Accepted(next, step, err) => {
                ctl.accept(err);
                if let Some(end) = step_events(flow, stepping, x, d, (&next, &step), (h, ctl.sigma_used), k) {
                    return Ok(end);
                }
                flow.tally.theta.accept(h / flow.settings.gamma);
                return Ok(Accepted { next: *next, direction: Some(step), end: None });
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
    stepping: &Stepping<'_>,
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
    let stages = stepping.tableau.a.len();
    let mut candidate = None;
    let mut last_step = None;
    for (i, row) in stepping.tableau.a.iter().enumerate() {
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
        let last = i + 1 == stages;
        match flow.forward_candidate(&point, guard && last) {
            Err(e) => return Attempt::Undefined(StopReason::of_evaluation(k + 1, e)),
            Ok(false) => return Attempt::Crossing,
            Ok(true) => {}
        }
        let error = flow.it.output - problem.target;
        if last {
            candidate = Some(flow.candidate(&point));
        }
        flow.tally.theta.count_evaluation(false, true);
        if let Err(e) = flow.it.backward(sys, spec.extras()) {
            return Attempt::Undefined(StopReason::of_evaluation(k + 1, e));
        }
        match flow.direction(&error, k + 1, PUSH_FADE_ONSET) {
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
    for (e, s) in stepping.tableau.e.iter().zip(&slopes) {
        if *e != 0.0 {
            estimate.axpy(h * e, s, 1.0);
        }
    }
    let size = scaled_norm(x.lambda.as_slice()).max(scaled_norm(next.lambda.as_slice()));
    let err = scaled_norm(estimate.as_slice()) / (stepping.rtol * (1.0 + size));
    if err <= 1.0 {
        Attempt::Accepted(Box::new(next), step, err)
    } else {
        flow.retire(next);
        Attempt::Error(err)
    }
}

/// λ(s), s ∈ [0, 1], on the accepted step from λ_n = `x` to λ_{n+1} = `next` of size Δη = `h`:
/// the pair's dense output. Heun–Euler advances with Euler, whose step is linear in its size, so
/// λ(s) is the Euler step of size sΔη; the other pairs take the cubic Hermite interpolant of
/// λ_n, λ_{n+1} and the slopes −Δη·slope there (both evaluated: the pairs are FSAL), which is
/// third-order accurate.
fn dense_output(
    pair: Pair,
    (x, next): (&DVector<f64>, &DVector<f64>),
    slopes: (&DVector<f64>, &DVector<f64>),
    h: f64,
    s: f64,
) -> DVector<f64> {
    if pair == Pair::HeunEuler {
        return x + (next - x) * s;
    }
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
    x * h00 + next * h01 - slopes.0 * (h * h10) - slopes.1 * (h * h11)
}

/// Whether `spec`'s vector field is undefined where a sample of the path lies on the watched
/// set, so that the flow cannot be continued through it: an inverse that needs the mobility
/// matrix D (3.10), i.e. F⁻¹ at every sample (the projected DC inverse; in the continuous limit
/// its D = ∫ΛᵀBF⁻¹BᵀΛ dt diverges as the path touches the set).
fn undefined_on_watched_set(spec: &RunSpec) -> bool {
    spec.algorithm.inverse().needs().mobility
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
    stepping: &Stepping<'_>,
    x: &Iterate<N, M, R>,
    d: &Step,
    (next, step): (&Iterate<N, M, R>, &Step),
    (h, sigma): (f64, f64),
    k: usize,
) -> Option<Accepted<N, M, R>>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let terminal = undefined_on_watched_set(flow.spec);
    let watching = if terminal { Watching::SingularSet } else { Watching::ClassChanges };
    let slope = |s: &Step| &s.correction * sigma - &s.push;
    let slopes = (slope(d), slope(step));
    // The linearly implicit steps are located on their chord.
    let pair = if stepping.mode.is_some() { Pair::HeunEuler } else { stepping.pair };
    let (sys, problem) = (flow.sys, flow.problem);
    let at = |s: f64| dense_output(pair, (&x.lambda, &next.lambda), (&slopes.0, &slopes.1), h, s);
    let tol = stepping.rtol.clamp(1e-12, 0.1);
    let (located, evaluations) =
        events::step::locate(sys, &problem.q0, (&mut flow.locator, &*flow.it), x, next, at, tol, watching);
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
    let lambda = at(located.s_lo);
    theta.count_evaluation(true, false);
    let locator = flow.locator.as_mut()?;
    locator.forward(sys, &problem.q0, &lambda).ok()?;
    let last = Iterate::of(sys, locator, &lambda, &problem.target);
    theta.accept(located.s_lo * delta_theta);
    let reason = ends_on_watched_set(sys, &last, &event, k + 1);
    flow.tally.events.push(event);
    Some(Accepted { next: last, direction: None, end: Some(reason) })
}
