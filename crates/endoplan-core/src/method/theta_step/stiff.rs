//! The guarded flow's stiff layer next to the watched set, and the linearly implicit step that
//! crosses it (`--pole-guard on --theta-step adaptive[:RTOL]`).
//!
//! Where the guarded flow (3.4), dλ/dη = f(λ) = −(σJ#e − κρ(I − J#_W J)W⁻¹∇h), runs along the
//! watched set, the correction's motion into the set is balanced by the barrier's push in a thin
//! layer next to it. With h = Σ_i w_i log m_i² (the RK4 stage samples i, weights w_i = Δt b_i),
//! ∇h = Σ_i w_i (2/m_i)∇m_i and the push's derivative is, to leading order in 1/m,
//!
//! ∂f/∂λ ≈ −κρ c n gᵀ,  c = Σ_i w_i 2/m_i²,  g = ∇m at the node nearest to the set,
//! n = (I − J#_W J)W⁻¹g,
//!
//! one real eigenvalue −μ = −κρc gᵀn along n that grows like 1/m² (measured on the paper's
//! `pinv+guard` at RTOL 1e-8: about −2e6 per unit η at m = 5e-6, next to an O(1e3) rest), so an
//! explicit pair's steps sit at its stability limit Δη·μ ≈ 2 whatever RTOL asks, and the resolved
//! flow creeps. Once that is detected ([`Detector`]), the adaptive stepper takes linearly
//! implicit steps with the rank-one A = −μ n ĝᵀ (ĝ = g/gᵀn, [`StiffMode`]) as its model of
//! ∂f/∂λ: ROS34PW2 ([`rosw`]), a Rosenbrock-W method of order 3 for any such approximation,
//! L-stable in the stiff mode (its field is the same flow: only the stepping changes). With
//! A = 0 it is an explicit order-3 scheme, so the rest of the spectrum keeps an explicit bound.
//! (Until issue 24.4's second part, the two-stage ROS2 of order 2, whose first-order estimate
//! bound its steps at RTOL 1e-8 where the flow slides along the set: docs/theta-flow.md.) The
//! stepper goes back to its explicit pair once Δη·μ falls below [`EXIT`] or the path leaves the
//! layer ([`NEAR`]).

use nalgebra::DVector;

use crate::method::guard;
use crate::method::inverse::Quantities;
use crate::method::run::StopReason;
use crate::method::step::{Iterate, Step};
use crate::method::theta_step::rosw;
use crate::method::theta_step::stepper::{Attempt, Flow};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;

/// The path's smallest margin below which a stiff guarded step is taken for the barrier's layer.
pub(crate) const NEAR: f64 = 1e-2;
/// Δη·μ at or above which an accepted explicit step counts as stiff (the explicit pairs' real
/// stability limits are Δη·μ = 2 for Euler, 2.51 for Bogacki–Shampine).
pub(crate) const STIFF: f64 = 1.0;
/// Δη·μ above which an accepted explicit step is past the pairs' stability limits: accepted at a
/// loose RTOL, it jumps across the layer rather than creeping along it, and is left alone.
pub(crate) const STIFF_LIMIT: f64 = 3.0;
/// Accepted explicit steps in a row that must be stiff next to the set before the linearly
/// implicit step takes over: a creeping layer is stiff for thousands of steps, a loose step only
/// now and then (at the default RTOL the guarded runs of the golden documents never reach it).
pub(crate) const STIFF_STEPS: usize = 20;
/// Δη·μ below which the stiff mode no longer limits an explicit step: the stepper goes back to
/// its pair.
pub(crate) const EXIT: f64 = 0.5;

/// The rank-one model A = −μ n ĝᵀ of the stiff part of ∂f/∂λ (ĝᵀn = 1, so A n = −μ n).
pub(crate) struct StiffMode {
    /// n = (I − J#_W J)W⁻¹g, the direction the push's stiff part acts in.
    pub(crate) n: DVector<f64>,
    /// ĝ = g / gᵀn.
    pub(crate) g_hat: DVector<f64>,
    /// μ = κρ c gᵀn ≥ 0, the stiff mode's rate per unit η.
    pub(crate) mu: f64,
}

impl StiffMode {
    /// The model from g = ∇m at the node nearest to the set, n, and the push's scale κρc.
    pub(crate) fn new(g: DVector<f64>, n: DVector<f64>, scale: f64) -> Option<Self> {
        let gn = g.dot(&n);
        let mu = scale * gn;
        (gn > 0.0 && mu.is_finite()).then(|| Self { g_hat: g / gn, n, mu })
    }

    /// (I − γΔηA)⁻¹ b = b − (a/(1 + a)) n (ĝᵀb), a = γΔημ (Sherman–Morrison), for
    /// `gamma_h` = γΔη.
    pub(crate) fn solve(&self, b: &DVector<f64>, gamma_h: f64) -> DVector<f64> {
        let a = gamma_h * self.mu;
        let c = a / (1.0 + a) * self.g_hat.dot(b);
        b - &self.n * c
    }

    /// A v = −μ n (ĝᵀv).
    pub(crate) fn apply(&self, v: &DVector<f64>) -> DVector<f64> {
        &self.n * (-self.mu * self.g_hat.dot(v))
    }
}

/// c = Σ_i w_i 2/m_i² over the path's RK4 stage samples (4 per step of width `dt`, weights
/// Δt b_i, and the end point), and the node nearest to the set (None without a watched set).
pub(crate) fn layer<const N: usize, const M: usize, const R: usize>(
    x: &Iterate<N, M, R>,
    dt: f64,
) -> Option<(f64, usize)> {
    const B: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
    let m = &x.stage_margins;
    let steps = m.len().checked_sub(1)? / 4;
    if steps == 0 {
        return None;
    }
    let mut c = 0.0;
    let (mut nearest, mut smallest) = (0, f64::INFINITY);
    for (i, v) in m.iter().take(4 * steps).enumerate() {
        c += dt * B[i % 4] * 2.0 / (v * v);
        if v.abs() < smallest {
            // Stage i of step j lies in [t_j, t_{j+1}]: the nearer node of the two.
            smallest = v.abs();
            nearest = i / 4 + usize::from(i % 4 >= 2);
        }
    }
    Some((c, nearest))
}

/// The stiff mode at λ_n = `x`, whose evaluation `flow.it` holds, with the push faded from
/// `onset`: None where the path is not next to the set, the run has no guard, or the model is
/// degenerate. Its node gradient costs one costate sweep: a J evaluation when the stiff step uses
/// it (`probe` false), a `stiff_probes` count when the explicit stepper only watches for the
/// layer (`probe`).
pub(crate) fn mode_at<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    x: &Iterate<N, M, R>,
    onset: f64,
    probe: bool,
) -> Option<StiffMode>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    if !flow.spec.pole_guard || x.min_margin.is_none_or(|m| m >= NEAR) {
        return None;
    }
    let (c, node) = layer(x, flow.it.dt())?;
    if probe {
        flow.tally.theta.stiff_probes += 1;
    } else {
        flow.tally.theta.count_evaluation(false, true);
    }
    let g = flow.it.node_margin_gradient(flow.sys, node)?;
    let inverse = flow.spec.algorithm.inverse();
    let q = Quantities::of(flow.it, flow.gram);
    let w = q.weight(inverse.null_space_metric()).ok()?;
    let n = guard::null_space_barrier(&flow.it.jacobian, &w, &g, flow.settings.damping).ok()?;
    let fade = guard::push_fade(scaled_norm(x.error.as_slice()), flow.initial_error, onset);
    StiffMode::new(g, n, flow.settings.pole_kappa * fade * c)
}

/// Counts the accepted explicit steps in a row that sat at the explicit pair's stability limit
/// in the stiff layer.
#[derive(Debug, Default)]
pub(crate) struct Detector {
    run: usize,
}

impl Detector {
    /// After an accepted explicit step of Δη = `h` to λ_{n+1}, whose stiff mode (if it is next to
    /// the set) is `mode`: whether the steps have been stability-bound, Δη·μ in
    /// [[`STIFF`], [`STIFF_LIMIT`]], for [`STIFF_STEPS`] steps in a row. (The secant of the field
    /// between accepted points does not see the stiff mode: they lie on the slow manifold, and on
    /// the paper's creeping run it gives 2e3 where μ is 1.9e6.)
    pub(crate) fn stiff_after(&mut self, h: f64, mode: Option<&StiffMode>) -> bool {
        let z = mode.map_or(0.0, |m| h * m.mu);
        if (STIFF..=STIFF_LIMIT).contains(&z) {
            self.run += 1;
        } else {
            self.run = 0;
        }
        self.run >= STIFF_STEPS
    }

    /// Starts counting again (after the stiff steps end).
    pub(crate) fn reset(&mut self) {
        self.run = 0;
    }
}

/// One ROS34PW2 step ([`rosw`]) of Δη = `h` from λ_n = `x` (slope `d` there) with the
/// correction's weight σ and the stiff model `mode`: the stages 2 … 4 evaluated (K, J, the step),
/// then the error test, then λ_{n+1} evaluated (its path checked for crossings first when
/// `guard`), the push faded from `onset`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn rosw_attempt<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    (rtol, mode, onset): (f64, &StiffMode, f64),
    x: &Iterate<N, M, R>,
    d: &Step,
    (h, sigma): (f64, f64),
    guard: bool,
    k: usize,
) -> Attempt<N, M, R>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let field = |s: &Step| &s.push - &s.correction * sigma;
    let stages = rosw::step(&x.lambda, field(d), h, mode, |point| {
        evaluate(flow, point, (k, onset), None).map(|(_, step)| field(&step))
    });
    let (lambda, estimate) = match stages {
        Ok(v) => v,
        Err(a) => return a,
    };
    let size = scaled_norm(x.lambda.as_slice()).max(scaled_norm(lambda.as_slice()));
    let err = scaled_norm(estimate.as_slice()) / (rtol * (1.0 + size));
    if !err.is_finite() || err > 1.0 {
        return if err.is_finite() { Attempt::Error(err) } else { Attempt::Error(1e10) };
    }
    match evaluate(flow, &lambda, (k, onset), Some(guard)) {
        Ok((Some(next), step)) => Attempt::Accepted(Box::new(next), step, err),
        Ok((None, _)) => Attempt::Undefined(StopReason::Diverged { k: k + 1, detail: "no candidate".into() }),
        Err(a) => a,
    }
}

/// λ evaluated: the forward pass, the backward pass and the step there, and for a candidate
/// (`Some(guard)`) its iterate, rejected before the backward pass when `guard` and its path
/// crosses the watched set.
fn evaluate<S, const N: usize, const M: usize, const R: usize>(
    flow: &mut Flow<'_, S, N, M, R>,
    point: &DVector<f64>,
    (k, onset): (usize, f64),
    candidate: Option<bool>,
) -> Result<(Option<Iterate<N, M, R>>, Step), Attempt<N, M, R>>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let (sys, problem, spec) = (flow.sys, flow.problem, flow.spec);
    if !point.iter().all(|v| v.is_finite()) {
        let reason = StopReason::Diverged { k: k + 1, detail: "the step Δλ is not finite".into() };
        return Err(Attempt::Undefined(reason));
    }
    flow.tally.theta.count_evaluation(true, false);
    flow.it.forward(sys, &problem.q0, point).map_err(|e| Attempt::Undefined(StopReason::of_evaluation(k + 1, e)))?;
    let error = flow.it.output - problem.target;
    let next = match candidate {
        Some(guard) => {
            let next = Iterate::of(sys, flow.it, point, &problem.target);
            if guard && !next.crossings.is_empty() {
                return Err(Attempt::Crossing);
            }
            Some(next)
        }
        None => None,
    };
    flow.tally.theta.count_evaluation(false, true);
    flow.it.backward(sys, spec.extras()).map_err(|e| Attempt::Undefined(StopReason::of_evaluation(k + 1, e)))?;
    let step = flow.direction(&error, k + 1, onset).map_err(Attempt::Undefined)?;
    Ok((next, step))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filtered_solve_inverts_i_minus_gamma_h_a() {
        // (I − γΔηA) applied to the solve gives b back, for A = −μ n ĝᵀ, and A n = −μ n.
        let g = DVector::from_vec(vec![0.3, -1.0, 0.5, 2.0]);
        let n = DVector::from_vec(vec![0.2, -0.7, 0.1, 1.1]);
        let mode = StiffMode::new(g, n, 1e6).expect("gᵀn > 0");
        let b = DVector::from_vec(vec![1.0, 2.0, -3.0, 0.5]);
        for gamma_h in [1e-8, 1e-4, 1.0] {
            let x = mode.solve(&b, gamma_h);
            let back = &x - mode.apply(&x) * gamma_h;
            assert!((back - &b).norm() < 1e-9 * b.norm(), "γh = {gamma_h}");
        }
        let an = mode.apply(&mode.n) + &mode.n * mode.mu;
        assert!(an.norm() < 1e-9 * mode.mu * mode.n.norm());
    }
}
