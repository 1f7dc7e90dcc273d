//! The unicycle: a disc rolling upright on the plane, q = (x, y, θ), u = (v, ω),
//!
//! x' = v cos θ,  y' = v sin θ,  θ' = ω,   y = k(q) = q,
//!
//! so G(q) = [[cos θ, 0], [sin θ, 0], [0, 1]], r = n = 3 and m = 2.
//!
//! The kinetic energy is 2T = m (x'² + y'²) + J θ'², so M(q) = diag(m, m, J) and the
//! non-holonomic inertia F = GᵀMG = diag(m (cos²θ + sin²θ), J) = diag(m, J) is constant.
//!
//! **The DC inverse of a constant F.** The restricted DC inverse is the right inverse of J(λ)
//! in the metric W_F = ∫PᵀFP dt, i.e. the pseudoinverse for the control metric
//! ⟨u, w⟩_F = ∫₀ᵀ uᵀ F w dt = ∫ (m v₁v₂ + J ω₁ω₂) dt: an L² metric in the scaled controls
//! (√m v, √J ω). With m = J, W_F = m·G0 and a right inverse W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ does not change when
//! W is scaled, so the DC inverse is exactly the L² Jacobian pseudoinverse; with m ≠ J it weighs
//! the speed against the turning rate by m/J. The unicycle has no singular configuration (F is
//! constant and invertible, G has full rank everywhere), so nothing is watched.

use nalgebra::{SMatrix, SVector};

use crate::model::{ControlSystem, SpeedHooks, SystemInfo, Unwatched};

/// State dimension of the unicycle.
pub const N: usize = 3;
/// Number of controls.
pub const M: usize = 2;
/// Output dimension.
pub const R: usize = 3;

/// The unicycle with its inertial parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    /// Mass m (kg), the weight of the speed v in F.
    pub mass: f64,
    /// Moment of inertia J about the vertical axis (kg m²), the weight of ω in F.
    pub yaw_inertia: f64,
}

impl Default for Unicycle {
    /// m = 1 kg and J = 0.1 kg m²: a disc-like body of radius ≈ 0.45 m seen from above
    /// (J = ½ m ρ² gives ρ = √0.2), so that turning on the spot costs about a tenth of moving at
    /// the same rate, and the DC inverse differs visibly from the pseudoinverse (it equals it
    /// when m = J).
    fn default() -> Self {
        Self { mass: 1.0, yaw_inertia: 0.1 }
    }
}

impl ControlSystem<N, M, R> for Unicycle {
    /// Nothing: the unicycle has no representation singularity, and F is constant.
    type Watched = Unwatched;

    fn g(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, M> {
        let (s, c) = q[2].sin_cos();
        SMatrix::<f64, N, M>::new(
            c, 0.0, //
            s, 0.0, //
            0.0, 1.0,
        )
    }

    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R> {
        *q
    }

    /// A(q, u) = ∂(G(q)u)/∂q: only the θ column is non-zero, (−v sin θ, v cos θ, 0).
    fn a(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        let (s, c) = q[2].sin_cos();
        let mut a = SMatrix::<f64, N, N>::zeros();
        a[(0, 2)] = -u[0] * s;
        a[(1, 2)] = u[0] * c;
        a
    }

    /// C = I₃.
    fn c(&self, _q: &SVector<f64, N>) -> SMatrix<f64, R, N> {
        SMatrix::<f64, R, N>::identity()
    }

    /// F = diag(m, J), constant.
    fn inertia(&self, _q: &SVector<f64, N>) -> SMatrix<f64, M, M> {
        SMatrix::<f64, M, M>::new(self.mass, 0.0, 0.0, self.yaw_inertia)
    }

    fn describe_singular_inertia(&self, _q: &SVector<f64, N>) -> String {
        format!(
            "F = diag(m, J) = diag({}, {}) is constant: a mass or inertia is not positive",
            self.mass, self.yaw_inertia
        )
    }

    fn ground_position(&self, q: &SVector<f64, N>) -> [f64; 2] {
        [q[0], q[1]]
    }

    /// The default problem: from the origin facing +x to (1, 1, π/2) in T = 2 — a quarter turn
    /// onto the line x = 1, reached at (1, 1) facing +y, which a straight path cannot do (the
    /// heading has to change by π/2 while the position moves diagonally). The L² pseudoinverse
    /// converges on it from λ0 = (1, 0, …, 0) (see the tests).
    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "unicycle",
            name: "unicycle",
            state: &["x", "y", "θ"],
            controls: &["v", "ω"],
            output: &["x", "y", "θ"],
            q0: vec![0.0, 0.0, 0.0],
            target: vec![1.0, 1.0, std::f64::consts::FRAC_PI_2],
            horizon: 2.0,
            watched: "nothing (no representation singularity; F is constant)",
            source: "the unicycle (Laumond 1998, LaValle 2006 §13.1.2), F = GᵀMG with M = diag(m, m, J)",
        }
    }

    /// Inlined: the integrator asks for it at every RK4 stage of the barrier's pass.
    #[inline]
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<N, M, R> for Unicycle {
    /// G holds cos θ and sin θ; only row 2 of Aᵀ is non-zero: (Aᵀx)_2 = v(−sin θ x_0 + cos θ x_1).
    fn a_transpose_mul<const K: usize>(
        &self,
        _q: &SVector<f64, N>,
        g: &SMatrix<f64, N, M>,
        u: &SVector<f64, M>,
        x: &SMatrix<f64, N, K>,
    ) -> SMatrix<f64, N, K> {
        let (c, s) = (g[(0, 0)], g[(1, 0)]);
        let mut out = SMatrix::<f64, N, K>::zeros();
        for k in 0..K {
            out[(2, k)] = u[0] * (c * x[(1, k)] - s * x[(0, k)]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use std::ops::ControlFlow;

    use nalgebra::DVector;

    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::planner::{solve, Algorithm, Problem, Settings, Status};

    fn sample_states() -> Vec<(SVector<f64, N>, SVector<f64, M>)> {
        (0..20)
            .map(|i| {
                let f = i as f64;
                (
                    SVector::<f64, N>::new(0.3 * f - 1.0, -0.2 * f, 0.73 * f - 4.0),
                    SVector::<f64, M>::new((0.9 * f).sin() * 2.0, (1.7 * f).cos() - 0.3),
                )
            })
            .collect()
    }

    fn default_problem(sys: &Unicycle) -> Problem<N, R> {
        crate::method::planner::Problem::default_of(sys, 500)
    }

    fn lambda0(p: &Problem<N, R>) -> DVector<f64> {
        FourierBasis::new(M, p.harmonics, p.horizon).paper_lambda0()
    }

    /// Every iterate λ_k of a run, with the run.
    fn iterates(
        sys: &Unicycle,
        p: &Problem<N, R>,
        settings: &Settings,
        alg: Algorithm,
    ) -> (crate::method::planner::Run<N, M, R>, Vec<DVector<f64>>) {
        let mut all = Vec::new();
        let run = solve(sys, p, settings, alg, &lambda0(p), |rec| {
            all.push(rec.lambda.clone());
            ControlFlow::Continue(())
        });
        (run, all)
    }

    #[test]
    fn analytic_a_c_and_the_costate_product_match_finite_differences() {
        crate::model::testing::assert_derivatives_match(&Unicycle::default(), &sample_states());
    }

    /// uᵀFu = 2T = m|(x', y')|² + Jθ'² with q' = G(q)u, the kinetic energy of the body.
    #[test]
    fn inertia_is_twice_the_kinetic_energy() {
        let sys = Unicycle { mass: 1.7, yaw_inertia: 0.3 };
        for (q, u) in sample_states() {
            let dq = sys.g(&q) * u;
            let two_t = sys.mass * (dq[0] * dq[0] + dq[1] * dq[1]) + sys.yaw_inertia * dq[2] * dq[2];
            let ufu = (u.transpose() * sys.inertia(&q) * u)[(0, 0)];
            assert!((two_t - ufu).abs() < 1e-12 * two_t.max(1.0), "{two_t} vs {ufu}");
        }
        // The mixed term: F is diagonal (v and ω are orthogonal in the kinetic energy).
        assert_eq!(sys.inertia(&SVector::<f64, N>::new(0.0, 0.0, 0.4))[(0, 1)], 0.0);
    }

    #[test]
    fn nothing_is_watched() {
        assert!(Unicycle::default().watch().is_none());
    }

    #[test]
    fn the_pseudoinverse_solves_the_default_problem() {
        let sys = Unicycle::default();
        let p = default_problem(&sys);
        let settings = Settings::default();
        let run =
            solve(&sys, &p, &settings, Algorithm::Pinv, &lambda0(&p), |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Converged, "{:?}", run.reason);
        assert!(run.error_norm < settings.tol);
        // The end point of the returned path is the target.
        let end = run.trajectory.last().copied().unwrap_or_else(SVector::zeros);
        assert!((end - p.target).norm() < settings.tol);
        assert!(run.crossings.is_empty() && run.min_margin.is_none());
    }

    /// With m = J the restricted DC inverse is the L² pseudoinverse: the two runs agree iterate
    /// by iterate to rounding.
    #[test]
    fn with_equal_weights_the_restricted_dc_is_the_l2_pseudoinverse() {
        for w in [1.0, 0.37] {
            let sys = Unicycle { mass: w, yaw_inertia: w };
            let p = default_problem(&sys);
            let settings = Settings::default();
            let (pinv, a) = iterates(&sys, &p, &settings, Algorithm::Pinv);
            let (dc, b) = iterates(&sys, &p, &settings, Algorithm::DcRestricted);
            assert_eq!(pinv.status, Status::Converged);
            assert_eq!(dc.status, Status::Converged);
            assert_eq!(pinv.iterations, dc.iterations);
            assert_eq!(a.len(), b.len());
            assert!(a.len() > 30, "only {} iterates", a.len());
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                let rel = (x - y).norm() / x.norm();
                assert!(rel < 1e-12, "iterate {k}: relative difference {rel:e} (w = {w})");
            }
        }
    }

    /// With m ≠ J the DC inverse weighs v and ω differently, and the iterates part. (Not at the
    /// first step: along λ0's straight path J is block diagonal — x moves with v's coefficients,
    /// (y, θ) with ω's to first order — and so is W_F, and a block's scale does not change its
    /// right inverse. Measured: 5e-17 at k = 1, 3e-3 at k = 5, 6e-2 at k = 30.)
    #[test]
    fn with_unequal_weights_the_restricted_dc_differs() {
        let sys = Unicycle::default();
        let p = default_problem(&sys);
        let settings = Settings { max_iter: 30, ..Settings::default() };
        let (_, a) = iterates(&sys, &p, &settings, Algorithm::Pinv);
        let (_, b) = iterates(&sys, &p, &settings, Algorithm::DcRestricted);
        assert_eq!((a.len(), b.len()), (31, 31));
        let rel = (&a[30] - &b[30]).norm() / a[30].norm();
        assert!(rel > 1e-2, "relative difference {rel:e} at iterate 30");
    }
}
