//! The pole guard's sliding flow (adaptive θ-step): where the guarded flow (3.4) runs along the
//! watched set, the barrier's push balances the correction's motion into the set in a thin layer
//! next to it, and there the flow is stiff — the push grows like 1/m, and its derivative along the
//! margin, the flow's one large eigenvalue, like 1/m² (measured on the paper's `pinv+guard` at
//! RTOL 1e-8: −1.9e6 per unit η at m = 5.2e-6, the next −4.1e3; the explicit pair's steps sat
//! at its stability limit, Δη = 1.3e-6). From the step where that is detected the flow is
//! continued as a constrained flow that holds the path's smallest margin m_j (at the node j where
//! the path is nearest to the set):
//!
//! dλ/dη = f − n (∇m_j·f)/(∇m_j·n),  n = (I − J#_W J)W⁻¹∇m_j,
//!
//! f the guarded field. n lies in the null space of J, so the output's motion is f's (for the
//! pseudoinverses de/dη = −σe as before), and ∇m_j·dλ/dη = 0: the motion into the set is taken
//! out along n, the direction the push's stiff part acts in, so the stiff mode is gone and the
//! pair's steps are set by accuracy again. The flow slides until the correction stops pointing
//! into the set (∇m_j·J#e has the sign that raises the margin), then the plain guarded flow goes
//! on.

use nalgebra::{DMatrix, DVector};

use crate::method::integration::Integrator;
use crate::method::run::Step;
use crate::model::SpeedHooks;
use crate::watch::crossing::PathSample;

/// Δη·L above which an accepted guarded step counts as stiff: L = ‖slope_{n+1} − slope_n‖ /
/// ‖λ_{n+1} − λ_n‖ estimates the field's Lipschitz constant along the step, and the pairs' real
/// stability limits are Δη·|μ| = 2 (Euler) and 2.51 (Bogacki–Shampine).
pub(crate) const STIFF: f64 = 1.0;
/// Δη·μ above which a step is past the pairs' stability limits: a step accepted there (at a loose
/// RTOL) jumps across the layer rather than creeping along it, and is left alone.
pub(crate) const STIFF_LIMIT: f64 = 3.0;
/// The path's smallest margin below which a stiff guarded step is taken for the barrier's layer.
pub(crate) const NEAR: f64 = 1e-2;
/// How far (in nodes) the held node may move along the path from one evaluation to the next.
const WINDOW: usize = 20;

/// Accepted steps in a row that must be stiff next to the set (see [`STIFF`]) before the flow
/// slides: a creeping layer is stiff for thousands of steps, a loose step only by chance.
pub(crate) const STIFF_STEPS: usize = 5;
/// The rate (per unit η) at which the sliding flow pulls a held margin back to its value when
/// the pair's steps let it drift (the constraint is held to first order per step).
const RESTORE: f64 = 10.0;

/// One margin the sliding flow holds: its node, the sign of the margin on the path's side, and
/// the (signed) margin held, its value where the flow began to slide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Held {
    pub(crate) node: usize,
    pub(crate) sign: f64,
    pub(crate) target: f64,
}

/// The sliding flow's state: the margins it holds, one per stretch of the path next to the set,
/// and how many accepted steps in a row were stiff next to it.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Slide {
    pub(crate) held: Vec<Held>,
    pub(crate) stiff_steps: usize,
}

/// What a step of the sliding flow carries: the gradients ∇m_i of the held margins (columns of
/// G), the directions n_i = (I − J#_W J)W⁻¹∇m_i (columns of N), and r_i = target_i − m_i.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Hold {
    pub(crate) g: DMatrix<f64>,
    pub(crate) n: DMatrix<f64>,
    pub(crate) r: DVector<f64>,
}

/// The slope s of dλ/dη = −s for the step `st` with the correction's weight σ: σJ#e − push, and
/// where the step carries a [`Hold`], s − N c with (GᵀN) c = Gᵀs + βr (β = [`RESTORE`]), so that
/// the held margins move as dm_i/dη = β(target_i − m_i): they stay where they are held.
pub(crate) fn slope(st: &Step, sigma: f64) -> DVector<f64> {
    let base = &st.correction * sigma - &st.push;
    let Some(hold) = &st.slide else { return base };
    let gn = hold.g.transpose() * &hold.n;
    let rhs = hold.g.transpose() * &base + &hold.r * RESTORE;
    match gn.lu().solve(&rhs) {
        Some(c) if c.iter().all(|v| v.is_finite()) => base - &hold.n * c,
        _ => base,
    }
}

/// The nodes of `samples` nearest to the set in each stretch where |m| < [`NEAR`]: the local
/// minima of |m| below it, of those within [`WINDOW`] nodes of each other the smallest, each
/// with the sign of its margin.
pub(crate) fn near_minima(samples: &[PathSample]) -> Vec<Held> {
    let m = |j: usize| samples[j].value[0].abs();
    let mut out: Vec<Held> = Vec::new();
    for j in 0..samples.len() {
        let left = j == 0 || m(j) <= m(j - 1);
        let right = j + 1 == samples.len() || m(j) <= m(j + 1);
        if !(left && right && m(j) < NEAR) {
            continue;
        }
            let (sign, target) = (if samples[j].value[0] < 0.0 { -1.0 } else { 1.0 }, samples[j].value[0]);
        match out.last_mut() {
            Some(last) if j - last.node <= WINDOW => {
                if m(j) < m(last.node) {
                    *last = Held { node: j, sign, target };
                }
            }
            _ => out.push(Held { node: j, sign, target }),
        }
    }
    out
}

/// The held margin `held` on the path `samples`: moved to the node nearest to the set within
/// [`WINDOW`] nodes of its node (the nearest point moves along the path as the flow slides), with
/// the sign there; its target kept.
pub(crate) fn follow(samples: &[PathSample], held: &Held) -> Option<Held> {
    let (lo, hi) = (held.node.saturating_sub(WINDOW), (held.node + WINDOW + 1).min(samples.len()));
    let (j, p) =
        samples.get(lo..hi)?.iter().enumerate().min_by(|a, b| a.1.value[0].abs().total_cmp(&b.1.value[0].abs()))?;
    Some(Held { node: lo + j, sign: if p.value[0] < 0.0 { -1.0 } else { 1.0 }, target: held.target })
}

/// The margins of the integrator's last forward pass at its nodes (as [`PathSample`]s without
/// ground rates: only the margin is read).
pub(crate) fn node_margins<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    it: &Integrator<N, M, R>,
) -> Vec<PathSample>
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    it.trajectory
        .iter()
        .enumerate()
        .map(|(j, q)| PathSample {
            t: it.time(j),
            value: [sys.margin_given_g(q, it.node_g(j)).0, 0.0, 0.0],
            rate: [0.0; 3],
            kind: sys.crossing_kind(q),
        })
        .collect()
}

/// Whether the correction J#e moves the margin with gradient `grad` and sign `sign` towards the
/// set: the flow's correction term −σJ#e lowers |m| when sign·∇m·J#e > 0.
pub(crate) fn correction_into_set(correction: &DVector<f64>, grad: &DVector<f64>, sign: f64) -> bool {
    sign * grad.dot(correction) > 0.0
}
