//! The paper's fixed step (`--theta-step fixed`, the default): λ_{k+1} = λ_k − γ d, one Euler
//! step of Δθ = 1 of the flow (3.4).
//!
//! With the pole guard, a candidate λ_k − γd whose path crosses the watched set while λ_k's does
//! not is rejected: the next candidate halves the correction γJ#e (at most [`MAX_HALVINGS`]
//! times) with the barrier's push at full γ, then halves the push; γ is restored at the next
//! step. A candidate whose path cannot be evaluated is rejected the same way.

use crate::method::run::{Settings, StopReason};
use crate::method::step::{Iterate, Step};
use crate::method::theta_step::stepper::{Accepted, Failure, Flow, ThetaStepper};
use crate::model::SpeedHooks;

/// Halvings the pole guard tries of each part of a rejected step (γ·2⁻²⁰ ≈ γ·1e-6): first of
/// the output correction, then of the barrier's push.
pub const MAX_HALVINGS: u32 = 20;

/// Where the fixed step's push starts to fade, relative to the run's initial ‖e0‖ (see
/// [`crate::method::guard::push_fade`]). The fixed step's stall (where the push's drift off the
/// solution set balances the correction) sits far below 1e-2·‖e0‖, its drift per step being set
/// by γ, so its push keeps full strength through the large early motion, when paths swing near
/// the pole (a fade from ‖e0‖ on made guarded runs graze the pole and fail for want of a
/// crossing-free step).
pub const PUSH_FADE_ONSET: f64 = 1e-2;

/// The fixed step.
pub(crate) struct FixedStep;

impl ThetaStepper for FixedStep {
    fn push_fade_onset(&self) -> f64 {
        PUSH_FADE_ONSET
    }

    fn gamma(&self, settings: &Settings) -> f64 {
        settings.gamma
    }

    /// λ_{k+1} = λ_k − γδ d with δ = min(1, `max_delta_theta`), with the guard's rejections.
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
        advance(flow, x, d, k, max_delta_theta.min(1.0))
    }
}

/// From λ_k (`x`, evaluated in the integrator), takes the step λ_{k+1} = λ_k − γδ d and evaluates
/// it. With the pole guard, a candidate whose path crosses the watched set while λ_k's does not
/// is rejected and a shorter one tried (see the module docs). The failure says whether the step
/// was applied (a failed evaluation of λ_{k+1}) or not (no crossing-free step).
fn advance<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    x: &Iterate<N, M, R>,
    step: &Step,
    k: usize,
    delta: f64,
) -> Result<Accepted<N, M, R>, Failure>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let (sys, settings) = (flow.sys, flow.settings);
    let applied = |reason: StopReason| Failure { reason, applied: true };
    let guard = flow.spec.pole_guard && x.crossings.is_empty();
    let attempts = if guard { 2 * MAX_HALVINGS + 1 } else { 1 };
    let gamma = settings.gamma * delta;
    for attempt in 0..attempts {
        // Rejections first halve the output correction only, keeping the barrier's full push so
        // that near the pole the step turns away from it; then, with the correction at its
        // floor, they halve the push too (a push that overshoots).
        let (gc, gp) = if attempt <= MAX_HALVINGS {
            (gamma * 0.5f64.powi(attempt as i32), gamma)
        } else {
            (0.0, gamma * 0.5f64.powi((attempt - MAX_HALVINGS) as i32))
        };
        let candidate = &x.lambda - gc * &step.correction + gp * &step.push;
        if !candidate.iter().all(|v| v.is_finite()) {
            let detail = "the step Δλ is not finite".to_string();
            return Err(Failure::before(StopReason::Diverged { k, detail }));
        }
        flow.tally.theta.count_evaluation(true, false);
        match flow.forward_candidate(&candidate, guard) {
            Err(_) if attempt + 1 < attempts => {
                // A candidate that blows up is no crossing-free step either: try a shorter one.
                flow.tally.rejected_steps += 1;
                flow.tally.theta.undefined_rejections += 1;
                continue;
            }
            Err(e) => return Err(applied(StopReason::of_evaluation(k + 1, e))),
            Ok(false) => {
                flow.tally.rejected_steps += 1;
                flow.tally.theta.crossing_rejections += 1;
                continue;
            }
            Ok(true) => {}
        }
        let next = flow.candidate(&candidate);
        flow.tally.theta.count_evaluation(false, true);
        // Δθ of this update: the share of the full step's correction it took (the push keeps γ).
        flow.tally.theta.accept(gc / settings.gamma);
        return match flow.it.backward(sys, flow.spec.extras()) {
            Ok(()) => Ok(Accepted { next, direction: None, end: None }),
            Err(e) => Err(applied(StopReason::of_evaluation(k + 1, e))),
        };
    }
    let gamma_floor = gamma * 0.5f64.powi(MAX_HALVINGS as i32);
    Err(Failure::before(StopReason::NoCrossingFreeStep { k, gamma_floor }))
}
