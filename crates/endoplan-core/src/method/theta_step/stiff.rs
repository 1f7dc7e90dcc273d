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

/// Nodes the stiff step's model takes, the ones whose samples weigh most in c: where the path
/// runs along the set it is near it at several nodes, and each adds a stiff eigenvalue (measured
/// on problem 97 of `sweep --random 100 --seed 1`, `pinv+guard` at RTOL 1e-8: −1.35e9, −2.3e7
/// and −1.3e6 per unit η next to an O(1e2) rest; with one node the second bound the step at
/// Δη·2.3e7 ≈ 2, the explicit limit of ROS34PW2's unmodelled part).
pub(crate) const RANK: usize = 3;

/// One term of the model: A ∋ −s n gᵀ.
struct Term {
    /// g = ∇m at the node.
    g: DVector<f64>,
    /// n = (I − J#_W J)W⁻¹g, the direction the push's stiff part acts in.
    n: DVector<f64>,
    /// s = κρ c_node, c_node the node's share of c.
    s: f64,
}

/// The model A = −Σ_j s_j n_j g_jᵀ of the stiff part of ∂f/∂λ, one term per node next to the
/// set (rank one: A = −μ n ĝᵀ with ĝ = g/gᵀn, so A n = −μ n).
pub(crate) struct StiffMode {
    terms: Vec<Term>,
    /// μ ≥ 0, the model's largest rate per unit η (rank one: κρ c gᵀn).
    pub(crate) mu: f64,
}

impl StiffMode {
    /// The rank-one model from g = ∇m at the node nearest to the set, n, and the push's scale
    /// κρc.
    pub(crate) fn new(g: DVector<f64>, n: DVector<f64>, scale: f64) -> Option<Self> {
        let gn = g.dot(&n);
        let mu = scale * gn;
        (gn > 0.0 && mu.is_finite()).then(|| Self { terms: vec![Term { g, n, s: scale }], mu })
    }

    /// The model of the terms (g_j, n_j, s_j), μ the largest eigenvalue of the r×r matrix
    /// [s_j g_iᵀn_j], whose eigenvalues are A's nonzero ones with the sign changed.
    fn of_terms(terms: Vec<(DVector<f64>, DVector<f64>, f64)>) -> Option<Self> {
        let terms: Vec<Term> = terms.into_iter().map(|(g, n, s)| Term { g, n, s }).collect();
        let r = terms.len();
        let small = nalgebra::DMatrix::from_fn(r, r, |i, j| terms[j].s * terms[i].g.dot(&terms[j].n));
        let mu = small.complex_eigenvalues().iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        (r > 0 && mu > 0.0 && mu.is_finite()).then_some(Self { terms, mu })
    }
}

impl rosw::Model for StiffMode {
    /// (I − γΔηA)⁻¹ b for `gamma_h` = γΔη, by Woodbury: with U = [γΔη s_j n_j] and G = [g_j],
    /// b − U (I + GᵀU)⁻¹ Gᵀb (rank one: b − (a/(1 + a)) n (ĝᵀb), a = γΔημ, Sherman–Morrison).
    fn solve(&self, b: &DVector<f64>, gamma_h: f64) -> DVector<f64> {
        let r = self.terms.len();
        let t = &self.terms;
        let m = nalgebra::DMatrix::from_fn(r, r, |i, j| {
            f64::from(u8::from(i == j)) + gamma_h * t[j].s * t[i].g.dot(&t[j].n)
        });
        let rhs = nalgebra::DVector::from_fn(r, |i, _| t[i].g.dot(b));
        // I + GᵀU is I plus a matrix similar to a positive semi-definite one: invertible.
        let Some(y) = m.lu().solve(&rhs) else { return b.clone() };
        let mut x = b.clone();
        for (term, yj) in t.iter().zip(y.iter()) {
            x.axpy(-gamma_h * term.s * yj, &term.n, 1.0);
        }
        x
    }

    /// A v = −Σ_j s_j n_j (g_jᵀv).
    fn apply(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(v.len());
        for term in &self.terms {
            out.axpy(-term.s * term.g.dot(v), &term.n, 1.0);
        }
        out
    }
}

/// The nodes the stiff step's model takes ([`RANK`] at most): each stage sample's share
/// w_i 2/m_i² of c goes to its nearer node, the nodes with the largest shares are kept, and the
/// rest of c goes to the first (so that the shares add up to c, as in the rank-one model).
fn heaviest_nodes<const N: usize, const M: usize, const R: usize>(x: &Iterate<N, M, R>, dt: f64) -> Vec<(usize, f64)> {
    const B: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
    let m = &x.stage_margins;
    let steps = m.len().saturating_sub(1) / 4;
    let mut share = vec![0.0; steps + 1];
    for (i, v) in m.iter().take(4 * steps).enumerate() {
        share[i / 4 + usize::from(i % 4 >= 2)] += dt * B[i % 4] * 2.0 / (v * v);
    }
    let total: f64 = share.iter().sum();
    let mut nodes: Vec<(usize, f64)> = share.into_iter().enumerate().collect();
    nodes.sort_by(|a, b| b.1.total_cmp(&a.1));
    nodes.truncate(RANK);
    let kept: f64 = nodes.iter().map(|n| n.1).sum();
    if let Some(first) = nodes.first_mut() {
        first.1 += total - kept;
    }
    nodes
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
/// degenerate. Each node gradient costs one costate sweep: the explicit stepper, which only
/// watches for the layer (`probe`), takes the rank-one model at the node nearest to the set, one
/// `stiff_probes` count; the stiff step takes the [`RANK`] heaviest nodes, a J evaluation each.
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
    let fade = guard::push_fade(scaled_norm(x.error.as_slice()), flow.initial_error, onset);
    let scale = flow.settings.pole_kappa * fade;
    let inverse = flow.spec.algorithm.inverse();
    if probe {
        flow.tally.theta.stiff_probes += 1;
        let g = flow.it.node_margin_gradient(flow.sys, node)?;
        let q = Quantities::of(flow.it, flow.gram);
        let w = q.weight(inverse.null_space_metric()).ok()?;
        let n = guard::null_space_barrier(&flow.it.jacobian, &w, &g, flow.settings.damping).ok()?;
        return StiffMode::new(g, n, scale * c);
    }
    let mut terms = Vec::with_capacity(RANK);
    for (node, share) in heaviest_nodes(x, flow.it.dt()) {
        flow.tally.theta.count_evaluation(false, true);
        let Some(g) = flow.it.node_margin_gradient(flow.sys, node) else { continue };
        let q = Quantities::of(flow.it, flow.gram);
        let w = q.weight(inverse.null_space_metric()).ok()?;
        let n = guard::null_space_barrier(&flow.it.jacobian, &w, &g, flow.settings.damping).ok()?;
        terms.push((g, n, scale * share));
    }
    StiffMode::of_terms(terms)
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
    let crossing_free = flow
        .forward_candidate(point, candidate == Some(true))
        .map_err(|e| Attempt::Undefined(StopReason::of_evaluation(k + 1, e)))?;
    if !crossing_free {
        return Err(Attempt::Crossing);
    }
    let error = flow.it.output - problem.target;
    let next = candidate.map(|_| flow.candidate(point));
    flow.tally.theta.count_evaluation(false, true);
    flow.it.backward(sys, spec.extras()).map_err(|e| Attempt::Undefined(StopReason::of_evaluation(k + 1, e)))?;
    let step = flow.direction(&error, k + 1, onset).map_err(Attempt::Undefined)?;
    Ok((next, step))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::theta_step::rosw::Model;

    #[test]
    fn the_filtered_solve_inverts_i_minus_gamma_h_a() {
        // (I − γΔηA) applied to the solve gives b back, for A = −μ n ĝᵀ, and A n = −μ n.
        let g = DVector::from_vec(vec![0.3, -1.0, 0.5, 2.0]);
        let n = DVector::from_vec(vec![0.2, -0.7, 0.1, 1.1]);
        let mode = StiffMode::new(g, n.clone(), 1e6).expect("gᵀn > 0");
        let b = DVector::from_vec(vec![1.0, 2.0, -3.0, 0.5]);
        for gamma_h in [1e-8, 1e-4, 1.0] {
            let x = mode.solve(&b, gamma_h);
            let back = &x - mode.apply(&x) * gamma_h;
            assert!((back - &b).norm() < 1e-9 * b.norm(), "γh = {gamma_h}");
        }
        let an = mode.apply(&n) + &n * mode.mu;
        assert!(an.norm() < 1e-9 * mode.mu * n.norm());
    }

    #[test]
    fn the_woodbury_solve_inverts_i_minus_gamma_h_a_for_three_nodes() {
        // Three terms with rates 1e9, 2e7, 1e6 and nearly parallel gradients (nodes side by
        // side), as next to the pole: (I − γΔηA) applied to the solve gives b back.
        let g = |a: f64| DVector::from_vec(vec![1.0, a, 0.5 - a, 2.0, -a]);
        let terms: Vec<(DVector<f64>, DVector<f64>, f64)> = [(0.0, 1e9), (0.01, 2e7), (-0.02, 1e6)]
            .iter()
            .map(|&(a, rate)| {
                let n = g(a) * 0.3 + DVector::from_vec(vec![0.0, 0.1, 0.0, 0.0, a]);
                let s = rate / g(a).dot(&n);
                (g(a), n, s)
            })
            .collect();
        let mode = StiffMode::of_terms(terms).expect("positive rates");
        assert!(mode.mu > 1e9 && mode.mu < 1.1e9, "μ = {:e}", mode.mu);
        let b = DVector::from_vec(vec![1.0, 2.0, -3.0, 0.5, 0.25]);
        for gamma_h in [1e-10, 1e-7, 1e-3] {
            let x = mode.solve(&b, gamma_h);
            let residual = (&x - mode.apply(&x) * gamma_h - &b).norm();
            assert!(residual < 1e-7 * b.norm(), "γh = {gamma_h}: residual {residual:e}");
        }
    }
}
