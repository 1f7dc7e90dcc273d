//! Samples of a path for crossing detection: the watched margin m(q) with its rate m' = ∇m·q',
//! and the ground position with its rate, at every RK4 node.

use nalgebra::SVector;

use crate::model::{ControlSystem, WatchedSet};
use crate::watch::crossing::PathSample;

/// Samples of the watched margin and ground position along a path, for crossing detection
/// (None for a system without a watched set).
pub fn path_samples<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    dt: f64,
    trajectory: &[SVector<f64, N>],
    controls: &[SVector<f64, M>],
) -> Option<Vec<PathSample>>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let rates: Vec<SVector<f64, N>> = trajectory.iter().zip(controls).map(|(q, u)| sys.g(q) * u).collect();
    samples_with_rates(sys, dt, trajectory, &rates, |w, _, q| (w.margin(q), w.margin_gradient(q)))
}

/// [`path_samples`] from rates q'(t_j) that the integrator already has: m(q) with its rate
/// ∇m·q' (`margin(w, j, q)` gives m and ∇m of the watched set `w` at sample j), and the ground
/// position p(q) with its rate, the directional derivative of p along q' (a central difference:
/// p is a system's closed-form map, and the rate only shapes the Hermite interpolant between
/// two samples).
pub(crate) fn samples_with_rates<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    dt: f64,
    trajectory: &[SVector<f64, N>],
    rates: &[SVector<f64, N>],
    margin: impl Fn(&S::Watched, usize, &SVector<f64, N>) -> (f64, SVector<f64, N>),
) -> Option<Vec<PathSample>>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let mut out = Vec::new();
    samples_with_rates_into(sys, dt, trajectory, rates, margin, &mut out).then_some(out)
}

/// [`samples_with_rates`] written into `out` (cleared first, its capacity reused): false, and
/// `out` empty, for a system without a watched set.
pub(crate) fn samples_with_rates_into<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    dt: f64,
    trajectory: &[SVector<f64, N>],
    rates: &[SVector<f64, N>],
    margin: impl Fn(&S::Watched, usize, &SVector<f64, N>) -> (f64, SVector<f64, N>),
    out: &mut Vec<PathSample>,
) -> bool
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    out.clear();
    let Some(watched) = sys.watched() else { return false };
    out.extend(trajectory.iter().zip(rates).enumerate().map(|(j, (q, dq))| {
        let [x, y] = sys.ground_position(q);
        let eps = 1e-6 / dq.amax().max(1.0);
        let (p, m) = (sys.ground_position(&(q + dq * eps)), sys.ground_position(&(q - dq * eps)));
        let rate = |i: usize| (p[i] - m[i]) / (2.0 * eps);
        let (value, gradient) = margin(watched, j, q);
        PathSample {
            t: j as f64 * dt,
            value: [value, x, y],
            rate: [gradient.dot(dq), rate(0), rate(1)],
            kind: watched.crossing_kind(q),
        }
    }));
    true
}
