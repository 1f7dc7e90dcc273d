//! Newton's tail entered as soon as a full step lands where the flow ends (the default pair,
//! [`Pair::BogackiShampineNewton`](crate::method::theta_step::Pair::BogackiShampineNewton)).
//!
//! For a right inverse (J J# = I) without the guard, the flow (3.4) keeps the error on a ray,
//! de/dη = −J J# e = −e, so from λ_n it has e(η) = e_n·exp(−η). In u = 1 − exp(−η) ∈ [0, 1) the
//! same path solves dλ/du = −J#(λ) e_n, so the flow's end point (η → ∞) is
//!
//! λ_∞ = λ_n − ∫₀¹ J#(λ(u)) e_n du.
//!
//! The full Euler step Δη = 1, λ_N = λ_n − J#(λ_n) e_n, is Newton's minimum-norm step and the
//! left-rectangle rule of that integral; the trapezoid rule on the same chord estimates its
//! error, the *destination error*
//!
//! ‖λ_N − λ_∞‖ ≈ D = ½ ‖J#(λ_N) e_n − J#(λ_n) e_n‖,
//!
//! which needs J at λ_N (the step's evaluation) and one more product with the inverse. A trial
//! full step is kept when D is within the step's error scale RTOL·(1 + max(‖λ_n‖, ‖λ_N‖)), its
//! path has λ_n's crossing class (no event inside it) and ‖e‖ shrinks; from there the stepper goes
//! on with Heun–Euler, whose full steps are Newton's. A trial is only made where the last
//! accepted step predicts it to pass: D extrapolated from λ_{n+1} along the path,
//! P = ½ ‖J#(λ_{n+1}) e_n − J#(λ_n) e_n‖ / u(Δη), with u(Δη) = 1 − exp(−Δη) the share of the
//! path that step covered, within the error scale.
//!
//! Without it the pair reaches the tail only once its controller proposes the full step, whose
//! Heun–Euler error test (½‖d_n − d_{n+1}‖ ≤ scale) measures the distance to the flow at
//! η_n + 1, not to its end: on the paper's `pinv` to 1e-8 the trial passes two accepted steps
//! earlier (docs/theta-flow.md, "Newton's tail by the destination test").

use nalgebra::DVector;

use crate::method::events::same_class;
use crate::method::step::{Iterate, Step};
use crate::method::theta_step::stepper::Flow;
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;

/// Whether a run may enter Newton's tail by the destination test: its inverse is a right
/// inverse of J (so that e decays on a ray, the test's premise) and it has no guard (whose push
/// and crossing rule the test does not model).
pub(crate) fn eligible<S: ?Sized, const N: usize, const M: usize, const R: usize>(flow: &Flow<'_, S, N, M, R>) -> bool {
    !flow.spec.pole_guard && flow.spec.algorithm.inverse().is_right_inverse()
}

/// The error scale of a step from `a` to `b`: RTOL·(1 + max(‖a‖, ‖b‖)), as the pairs' test's.
fn scale(rtol: f64, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    rtol * (1.0 + scaled_norm(a.as_slice()).max(scaled_norm(b.as_slice())))
}

/// ½ ‖J#(λ) e_n − `d_n`‖ with J at the integrator's last evaluation λ (None where J# cannot be
/// applied): the trapezoid rule's correction of the full step from λ_n to λ.
fn trapezoid_gap<S, const N: usize, const M: usize, const R: usize>(
    flow: &Flow<'_, S, N, M, R>,
    (x, d): (&Iterate<N, M, R>, &Step),
    (onset, k): (f64, usize),
) -> Option<f64>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let frozen = flow.direction(&x.error, k + 1, onset).ok()?;
    Some(0.5 * scaled_norm((&frozen.correction - &d.correction).as_slice()))
}

/// After the accepted step of size Δη = `h` from λ_n (`x`, its step `d`) to λ_{n+1} = `next`,
/// whose evaluation `flow.it` holds: whether a full step from λ_{n+1} is predicted to pass the
/// destination test, P ≤ the error scale.
pub(crate) fn predicted_to_pass<S, const N: usize, const M: usize, const R: usize>(
    flow: &Flow<'_, S, N, M, R>,
    (x, d): (&Iterate<N, M, R>, &Step),
    next: &Iterate<N, M, R>,
    (h, rtol, onset): (f64, f64, f64),
    k: usize,
) -> bool
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let covered = -(-h).exp_m1();
    let Some(gap) = trapezoid_gap(flow, (x, d), (onset, k)) else { return false };
    covered > 0.0 && gap <= covered * scale(rtol, &x.lambda, &next.lambda)
}

/// The trial full step from λ_n (`x`, its step `d`): λ_N, evaluated in `flow.it` (K and J), with
/// its step, if it shrinks ‖e‖, keeps the crossing class and passes the destination test; else
/// None (its buffers retired; `flow.it` then holds a pass at λ_N, which the next attempt
/// overwrites). Counts its passes.
pub(crate) fn trial<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    (x, d): (&Iterate<N, M, R>, &Step),
    (rtol, onset): (f64, f64),
    k: usize,
) -> Option<(Iterate<N, M, R>, Step)>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let point = &x.lambda - &d.correction;
    if !point.iter().all(|v| v.is_finite()) {
        return None;
    }
    flow.tally.theta.count_evaluation(true, false);
    flow.forward_candidate(&point, false).ok()?;
    let error = flow.it.output - flow.problem.target;
    if scaled_norm(error.as_slice()) >= scaled_norm(x.error.as_slice()) {
        return None;
    }
    let next = flow.candidate(&point);
    let kept = passes(flow, (x, d), &next, (rtol, onset), k).then(|| flow.direction(&error, k + 1, onset).ok());
    match kept.flatten() {
        Some(step) => Some((next, step)),
        None => {
            flow.retire(next);
            None
        }
    }
}

/// Whether the evaluated trial `next` (its forward pass in `flow.it`) keeps λ_n's crossing class
/// and, after its backward pass, passes the destination test D ≤ the error scale.
fn passes<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    (x, d): (&Iterate<N, M, R>, &Step),
    next: &Iterate<N, M, R>,
    (rtol, onset): (f64, f64),
    k: usize,
) -> bool
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    if !same_class(&x.crossings, &next.crossings) {
        return false;
    }
    flow.tally.theta.count_evaluation(false, true);
    if flow.it.backward(flow.sys, flow.spec.extras()).is_err() {
        return false;
    }
    trapezoid_gap(flow, (x, d), (onset, k)).is_some_and(|gap| gap <= scale(rtol, &x.lambda, &next.lambda))
}
