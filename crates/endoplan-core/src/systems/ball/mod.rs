//! The rolling ball of Section 4: q = (x, y, φ, θ, ψ), two controls, output k(q) = (q1, q2, q5).
//!
//! q1' = u1 R sin q4 sin q5 + u2 R cos q5
//! q2' = −u1 R sin q4 cos q5 + u2 R sin q5
//! q3' = u1,  q4' = u2,  q5' = −u1 cos q4
//!
//! with m = 1, R = 0.1, I = 2/5·mR², and F(q) = (I + mR²)·diag(sin²q4, 1).

use nalgebra::{SMatrix, SVector};

use crate::model::{ControlSystem, CrossingKind, SpeedHooks, SystemInfo, Watch, WatchedSet};
use crate::numerics::round::round_to_i64;
use crate::numerics::trig::{fast_sin_cos, sin_cos_near};

/// State dimension of the ball.
pub const N: usize = 5;
/// Number of controls.
pub const M: usize = 2;
/// Output dimension.
pub const R: usize = 3;

/// The rolling ball with its physical parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingBall {
    /// Mass m.
    pub mass: f64,
    /// Radius R.
    pub radius: f64,
    /// Moment of inertia I about a diameter.
    pub inertia: f64,
}

impl Default for RollingBall {
    /// The paper's ball: m = 1, R = 0.1, I = 2/5·mR² (a solid sphere).
    fn default() -> Self {
        let mass = 1.0;
        let radius = 0.1;
        Self { mass, radius, inertia: 0.4 * mass * radius * radius }
    }
}

impl RollingBall {
    /// G(q) from (sin q4, cos q4) and (sin q5, cos q5).
    #[inline(always)]
    fn g_trig(&self, (s4, c4): (f64, f64), (s5, c5): (f64, f64)) -> SMatrix<f64, N, M> {
        let r = self.radius;
        SMatrix::<f64, N, M>::new(
            r * s4 * s5,
            r * c5, //
            -r * s4 * c5,
            r * s5, //
            1.0,
            0.0, //
            0.0,
            1.0, //
            -c4,
            0.0,
        )
    }

    /// A(q, u) = ∂(G(q)u)/∂q from the same sines and cosines.
    fn a_trig(&self, (s4, c4): (f64, f64), (s5, c5): (f64, f64), u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        let r = self.radius;
        let (u1, u2) = (u[0], u[1]);
        let mut a = SMatrix::<f64, N, N>::zeros();
        a[(0, 3)] = r * u1 * c4 * s5;
        a[(0, 4)] = r * u1 * s4 * c5 - r * u2 * s5;
        a[(1, 3)] = -r * u1 * c4 * c5;
        a[(1, 4)] = r * u1 * s4 * s5 + r * u2 * c5;
        a[(4, 3)] = u1 * s4;
        a
    }

    /// Aᵀx with the dense A (for R = 0, where G does not hold the sines).
    #[cold]
    fn dense_a_transpose_mul<const K: usize>(
        &self,
        q: &SVector<f64, N>,
        u: &SVector<f64, M>,
        x: &SMatrix<f64, N, K>,
    ) -> SMatrix<f64, N, K> {
        self.a_trig(q[3].sin_cos(), q[4].sin_cos(), u).transpose() * x
    }

    /// sin q4 from G(q): R sin q4 (sin²q5 + cos²q5) / R² out of G's entries R sin q4 sin q5,
    /// −R sin q4 cos q5, R cos q5 and R sin q5 — a few ulps from sin q4 in relative terms (the
    /// two products have the sign of sin q4, so nothing cancels). Needs R ≠ 0.
    #[inline(always)]
    fn sin_q4_of_g(&self, g: &SMatrix<f64, N, M>) -> f64 {
        let r = self.radius;
        (g[(0, 0)] * g[(1, 1)] - g[(1, 0)] * g[(0, 1)]) * (1.0 / (r * r))
    }
}

impl ControlSystem<N, M, R> for RollingBall {
    type Watched = Self;

    fn name(&self) -> &'static str {
        "rolling ball"
    }

    #[inline]
    fn g(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, M> {
        self.g_trig(q[3].sin_cos(), q[4].sin_cos())
    }

    #[inline]
    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R> {
        SVector::<f64, R>::new(q[0], q[1], q[4])
    }

    fn a(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        self.a_trig(q[3].sin_cos(), q[4].sin_cos(), u)
    }

    #[inline]
    fn c(&self, _q: &SVector<f64, N>) -> SMatrix<f64, R, N> {
        let mut c = SMatrix::<f64, R, N>::zeros();
        c[(0, 0)] = 1.0;
        c[(1, 1)] = 1.0;
        c[(2, 4)] = 1.0;
        c
    }

    fn inertia(&self, q: &SVector<f64, N>) -> SMatrix<f64, M, M> {
        let scale = self.inertia + self.mass * self.radius * self.radius;
        let s4 = q[3].sin();
        SMatrix::<f64, M, M>::new(scale * s4 * s4, 0.0, 0.0, scale)
    }

    fn describe_singular_inertia(&self, q: &SVector<f64, N>) -> String {
        format!("sin q4 = 0 to working precision (q4 = {:.6})", q[3])
    }

    #[inline]
    fn ground_position(&self, q: &SVector<f64, N>) -> [f64; 2] {
        [q[0], q[1]]
    }

    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "ball",
            name: "rolling ball",
            state: &["x", "y", "φ", "θ", "ψ"],
            controls: &["u1 = φ'", "u2 = θ'"],
            output: &["x", "y", "ψ"],
            q0: vec![0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0],
            target: vec![1.0, 1.0, -std::f64::consts::FRAC_PI_4],
            horizon: 2.0,
            watched: "the poles sin q4 = 0 (F(q) is singular there)",
            source: "the paper, Section 4 (rolling without slipping or spinning)",
        }
    }

    /// Inlined: the integrator asks for it at every RK4 stage of the barrier's pass.
    #[inline]
    fn watched(&self) -> Option<&Self> {
        Some(self)
    }
}

/// The watched set: the poles.
impl WatchedSet<N, M> for RollingBall {
    /// The poles: sin q4 = 0, North for q4 ≡ 0 and South for q4 ≡ π (mod 2π).
    fn describe(&self) -> Watch {
        Watch { name: "pole", margin: "|sin q4|", kinds: [("N", "North Pole"), ("S", "South Pole")] }
    }

    /// m(q) = sin q4, so that the barrier log m² is the paper's singularity of F, log sin²q4.
    fn margin(&self, q: &SVector<f64, N>) -> f64 {
        q[3].sin()
    }

    fn margin_gradient(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        let mut g = SVector::zeros();
        g[3] = q[3].cos();
        g
    }

    /// North (0) when q4 is nearest an even multiple of π, South (1) otherwise.
    #[inline]
    fn crossing_kind(&self, q: &SVector<f64, N>) -> CrossingKind {
        if round_to_i64(q[3] / std::f64::consts::PI).rem_euclid(2) == 0 {
            CrossingKind::First
        } else {
            CrossingKind::Second
        }
    }

    /// sin q4 and cos q4·e4 from G (G's entry (4, 0) is −cos q4).
    #[inline(always)]
    fn margin_given_g(&self, q: &SVector<f64, N>, g: &SMatrix<f64, N, M>) -> (f64, SVector<f64, N>) {
        if self.radius == 0.0 {
            return (self.margin(q), self.margin_gradient(q));
        }
        let mut grad = SVector::zeros();
        grad[3] = -g[(4, 0)];
        (self.sin_q4_of_g(g), grad)
    }
}

impl SpeedHooks<N, M, R> for RollingBall {
    /// Only q4 and q5 enter G, and the stage values of both are close to the node's: the node's
    /// sines and cosines come from [`fast_sin_cos`], the stages' from them by angle addition
    /// ([`sin_cos_near`]). The stage states are the default's, computed the same way.
    #[inline(always)]
    fn rk4_stages(
        &self,
        q: &SVector<f64, N>,
        h: f64,
        u: &[SVector<f64, M>; 3],
        stages: &mut [SVector<f64, N>; 4],
        g: &mut [SMatrix<f64, N, M>; 4],
    ) {
        let (t4, t5) = (fast_sin_cos(q[3]), fast_sin_cos(q[4]));
        stages[0] = *q;
        g[0] = self.g_trig(t4, t5);
        stages[1] = q + (0.5 * h) * (g[0] * u[0]);
        g[1] = self.g_trig(sin_cos_near(t4, q[3], stages[1][3]), sin_cos_near(t5, q[4], stages[1][4]));
        stages[2] = q + (0.5 * h) * (g[1] * u[1]);
        g[2] = self.g_trig(sin_cos_near(t4, q[3], stages[2][3]), sin_cos_near(t5, q[4], stages[2][4]));
        stages[3] = q + h * (g[2] * u[1]);
        g[3] = self.g_trig(sin_cos_near(t4, q[3], stages[3][3]), sin_cos_near(t5, q[4], stages[3][4]));
    }

    /// G's entries are R·(products of sines and cosines), 0, 1 and −cos q4: max(|R|, 1).
    fn rate_bound(&self) -> Option<f64> {
        self.radius.is_finite().then(|| self.radius.abs().max(1.0))
    }

    /// G holds R sin q4 sin q5, −R sin q4 cos q5, R cos q5, R sin q5 and −cos q4: the sines and
    /// cosines A needs, without calling sin_cos again. Only rows 3 and 4 of Aᵀ are non-zero:
    /// (Aᵀx)_3 = a_03 x_0 + a_13 x_1 + a_43 x_4 and (Aᵀx)_4 = a_04 x_0 + a_14 x_1.
    #[inline(always)]
    fn a_transpose_mul<const K: usize>(
        &self,
        q: &SVector<f64, N>,
        g: &SMatrix<f64, N, M>,
        u: &SVector<f64, M>,
        x: &SMatrix<f64, N, K>,
    ) -> SMatrix<f64, N, K> {
        let r = self.radius;
        if r == 0.0 {
            return self.dense_a_transpose_mul(q, u, x);
        }
        // G's entries: g00 = R s4 s5, g10 = −R s4 c5, g01 = R c5, g11 = R s5, g40 = −c4.
        let (rs4s5, rs4c5, rc5, rs5, c4) = (g[(0, 0)], -g[(1, 0)], g[(0, 1)], g[(1, 1)], -g[(4, 0)]);
        let s4 = (rs4s5 * rs5 + rs4c5 * rc5) * (1.0 / (r * r));
        let (u1, u2) = (u[0], u[1]);
        let (a03, a13, a43) = (u1 * c4 * rs5, -u1 * c4 * rc5, u1 * s4);
        let (a04, a14) = (u1 * rs4c5 - u2 * rs5, u1 * rs4s5 + u2 * rc5);
        let mut out = SMatrix::<f64, N, K>::zeros();
        for k in 0..K {
            out[(3, k)] = a03 * x[(0, k)] + a13 * x[(1, k)] + a43 * x[(4, k)];
            out[(4, k)] = a04 * x[(0, k)] + a14 * x[(1, k)];
        }
        out
    }

    /// The row form of [`Self::a_transpose_mul`]: columns 3 and 4 of XᵀA are the only non-zero
    /// ones, (XᵀA)_{:,3} = a_03 X_{:,0} + a_13 X_{:,1} + a_43 X_{:,4} and
    /// (XᵀA)_{:,4} = a_04 X_{:,0} + a_14 X_{:,1}, each a contiguous K-vector.
    #[inline(always)]
    fn costate_times_a<const K: usize>(
        &self,
        q: &SVector<f64, N>,
        g: &SMatrix<f64, N, M>,
        u: &SVector<f64, M>,
        xt: &SMatrix<f64, K, N>,
    ) -> SMatrix<f64, K, N> {
        let r = self.radius;
        if r == 0.0 {
            return self.dense_a_transpose_mul(q, u, &xt.transpose()).transpose();
        }
        let (rs4s5, rs4c5, rc5, rs5, c4) = (g[(0, 0)], -g[(1, 0)], g[(0, 1)], g[(1, 1)], -g[(4, 0)]);
        let s4 = (rs4s5 * rs5 + rs4c5 * rc5) * (1.0 / (r * r));
        let (u1, u2) = (u[0], u[1]);
        let (a03, a13, a43) = (u1 * c4 * rs5, -u1 * c4 * rc5, u1 * s4);
        let (a04, a14) = (u1 * rs4c5 - u2 * rs5, u1 * rs4s5 + u2 * rc5);
        let mut out = SMatrix::<f64, K, N>::zeros();
        let (x0, x1, x4) = (xt.column(0), xt.column(1), xt.column(4));
        out.set_column(3, &(x0 * a03 + x1 * a13 + x4 * a43));
        out.set_column(4, &(x0 * a04 + x1 * a14));
        out
    }

    /// G's rows 2 and 3 are (1, 0) and (0, 1) and its entry (4, 1) is 0 (see `g_trig`):
    /// (XᵀG)_{:,0} = X_{:,0} g_00 + X_{:,1} g_10 + X_{:,2} + X_{:,4} g_40 and
    /// (XᵀG)_{:,1} = X_{:,0} g_01 + X_{:,1} g_11 + X_{:,3}, in the dense product's order.
    #[inline(always)]
    fn costate_times_g<const K: usize>(&self, g: &SMatrix<f64, N, M>, xt: &SMatrix<f64, K, N>) -> SMatrix<f64, K, M> {
        let x = |i: usize| xt.column(i).into_owned();
        let mut out = SMatrix::<f64, K, M>::zeros();
        out.set_column(0, &(((x(0) * g[(0, 0)] + x(1) * g[(1, 0)]) + x(2)) + x(4) * g[(4, 0)]));
        out.set_column(1, &((x(0) * g[(0, 1)] + x(1) * g[(1, 1)]) + x(3)));
        out
    }

    /// (I + mR²)·diag(sin²q4, 1) with sin q4 from G.
    #[inline(always)]
    fn inertia_given_g(&self, q: &SVector<f64, N>, g: &SMatrix<f64, N, M>) -> SMatrix<f64, M, M> {
        if self.radius == 0.0 {
            return self.inertia(q);
        }
        let scale = self.inertia + self.mass * self.radius * self.radius;
        let s4 = self.sin_q4_of_g(g);
        SMatrix::<f64, M, M>::new(scale * s4 * s4, 0.0, 0.0, scale)
    }

    /// diag(1 / ((I + mR²) sin²q4), 1 / (I + mR²)) with sin q4 from G; singular where the
    /// Cholesky test of the default calls it singular: its factor diag(√c |sin q4|, √c) spans
    /// more than 1/ε in square, i.e. sin²q4 ≤ ε (or F is not positive definite, or NaN).
    #[inline(always)]
    fn inertia_inverse(&self, q: &SVector<f64, N>, g: &SMatrix<f64, N, M>) -> Option<SMatrix<f64, M, M>> {
        let scale = self.inertia + self.mass * self.radius * self.radius;
        if self.radius == 0.0 || scale.is_nan() || scale <= 0.0 {
            return crate::numerics::spd::cholesky_inverse(self.inertia(q));
        }
        let s4 = self.sin_q4_of_g(g);
        let s2 = s4 * s4;
        // A NaN sine is singular too.
        if s2.is_nan() || s2 <= f64::EPSILON {
            return None;
        }
        Some(SMatrix::<f64, M, M>::new(1.0 / (scale * s2), 0.0, 0.0, 1.0 / scale))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_states() -> Vec<(SVector<f64, N>, SVector<f64, M>)> {
        // A deterministic spread of states and controls, away from nothing in particular.
        (0..20)
            .map(|i| {
                let f = i as f64;
                (
                    SVector::<f64, N>::new(0.3 * f, -0.2 * f, 0.7 * f - 2.0, 0.37 * f - 3.0, 1.3 - 0.41 * f),
                    SVector::<f64, M>::new((0.9 * f).sin() * 2.0, (1.7 * f).cos() - 0.3),
                )
            })
            .collect()
    }

    #[test]
    fn analytic_a_c_and_the_costate_product_match_finite_differences() {
        crate::model::testing::assert_derivatives_match(&RollingBall::default(), &sample_states());
    }

    /// |a − b| in units of the last place of b (at least the smallest normal's, so that exact
    /// zeros compare).
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = (b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON).max(f64::MIN_POSITIVE);
        (a - b).abs() / ulp
    }

    #[test]
    fn rk4_stages_are_the_classic_ones() {
        // The override against the stages computed from G itself (what the default does), for
        // steps short and long (angle addition and its fallback) and next to the pole.
        let ball = RollingBall::default();
        for (i, (mut q, u)) in sample_states().into_iter().enumerate() {
            if i % 5 == 0 {
                q[3] = std::f64::consts::PI + 1e-7 * i as f64; // next to the South Pole
            }
            for h in [1e-4, 2e-3, 0.05, 0.4] {
                let us = [u, u * 0.7 + SVector::from([0.3, -0.2]), u * 1.3];
                let (mut qs, mut gs) = ([SVector::zeros(); 4], [SMatrix::zeros(); 4]);
                ball.rk4_stages(&q, h, &us, &mut qs, &mut gs);
                let want_q = |k: &SMatrix<f64, N, M>, c: f64, v: &SVector<f64, M>| q + c * (k * v);
                let mut g = ball.g(&q);
                assert_eq!(qs[0], q);
                assert!((gs[0] - g).abs().max() < 1e-15);
                for (k, (c, v)) in [(0.5 * h, us[0]), (0.5 * h, us[1]), (h, us[1])].into_iter().enumerate() {
                    let qk = want_q(&gs[k], c, &v);
                    assert_eq!(qs[k + 1], qk, "stage {} from the returned G", k + 2);
                    let next = want_q(&g, c, &v);
                    assert!((qs[k + 1] - next).abs().max() < 1e-15, "stage {}: {} vs {}", k + 2, qs[k + 1], next);
                    g = ball.g(&qs[k + 1]);
                    assert!((gs[k + 1] - g).abs().max() < 5e-16, "G at stage {}: {} vs {}", k + 2, gs[k + 1], g);
                }
            }
        }
    }

    #[test]
    fn closed_form_inertia_inverse_is_the_cholesky_one_and_singular_at_the_same_places() {
        let ball = RollingBall::default();
        let mut states: Vec<SVector<f64, N>> = sample_states().into_iter().map(|(q, _)| q).collect();
        for q4 in [0.0, 1e-9, -1e-8, 1.5e-8, 1e-7, std::f64::consts::PI, std::f64::consts::PI - 1e-4, -3.0] {
            states.push(SVector::from([0.1, 0.2, 0.3, q4, -0.7]));
        }
        for q in states {
            let g = ball.g(&q);
            let want = crate::numerics::spd::cholesky_inverse(ball.inertia(&q));
            let got = ball.inertia_inverse(&q, &g);
            assert_eq!(got.is_some(), want.is_some(), "singular or not at q4 = {:e}", q[3]);
            if let (Some(a), Some(b)) = (got, want) {
                assert!(((a - b).abs().max() / b.abs().max()) < 1e-14, "F⁻¹ at q4 = {:e}: {a} vs {b}", q[3]);
            }
            let f = ball.inertia(&q);
            assert!((ball.inertia_given_g(&q, &g) - f).abs().max() <= 1e-15 * f.abs().max());
        }
    }

    #[test]
    fn row_form_costate_product_is_the_transposed_column_form() {
        let ball = RollingBall::default();
        for (i, (q, u)) in sample_states().into_iter().enumerate() {
            let x = SMatrix::<f64, N, 3>::from_fn(|r, c| ((r * 3 + c + i) as f64).cos());
            let rows = ball.costate_times_a(&q, &ball.g(&q), &u, &x.transpose());
            let dense = (ball.a(&q, &u).transpose() * x).transpose();
            assert!((rows - dense).abs().max() < 1e-14, "{rows} vs {dense}");
        }
    }

    #[test]
    fn sparse_costate_times_g_is_the_dense_product() {
        let ball = RollingBall::default();
        for (i, (q, _)) in sample_states().into_iter().enumerate() {
            let xt = SMatrix::<f64, 3, N>::from_fn(|r, c| ((r * 5 + c + i) as f64).sin() * 10.0);
            let g = ball.g(&q);
            let sparse = ball.costate_times_g(&g, &xt);
            assert!((sparse - xt * g).abs().max() < 1e-15, "{sparse} vs {}", xt * g);
        }
    }

    #[test]
    fn margin_from_g_is_the_margin() {
        let ball = RollingBall::default();
        let mut states: Vec<SVector<f64, N>> = sample_states().into_iter().map(|(q, _)| q).collect();
        states.push(SVector::from([0.0, 0.0, 0.0, 0.0, 1.0])); // on the North Pole: exactly 0
        states.push(SVector::from([0.0, 0.0, 0.0, -1e-9, 2.0]));
        for q in states {
            let (m, grad) = ball.margin_given_g(&q, &ball.g(&q));
            let want = ball.margin(&q);
            assert!(ulps(m, want) <= 4.0, "m at q4 = {:e}: {m:e} vs {want:e}", q[3]);
            assert_eq!(m == 0.0, want == 0.0);
            assert!((grad - ball.margin_gradient(&q)).abs().max() <= f64::EPSILON);
        }
    }

    #[test]
    fn inertia_is_singular_exactly_at_the_poles() {
        let ball = RollingBall::default();
        let mut q = SVector::<f64, N>::zeros();
        q[3] = std::f64::consts::FRAC_PI_4;
        let f = ball.inertia(&q);
        // I + mR² = 1.4·mR² = 0.014 for the paper's ball.
        assert!((f[(1, 1)] - 0.014).abs() < 1e-15);
        assert!((f[(0, 0)] - 0.007).abs() < 1e-15);
        q[3] = 0.0;
        assert_eq!(ball.inertia(&q)[(0, 0)], 0.0);
    }
}
