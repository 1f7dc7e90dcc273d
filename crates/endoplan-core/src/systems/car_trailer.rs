//! The kinematic car with one trailer, q = (x, y, θ, β), u = (v, ω):
//!
//! x' = v cos θ,  y' = v sin θ,  θ' = ω,  β' = ω − (v/d) sin β,   y = k(q) = (x, y, θ).
//!
//! **Geometry** (LaValle, *Planning Algorithms* (2006) §13.1.2.4, "a car pulling trailers",
//! eq. (13.19) with one trailer, its θ₁ being our θ − β; Laumond 1993). (x, y) is the car's
//! reference point, the midpoint of its rear axle, heading θ; the trailer is hitched at that point and its axle is a distance d behind the hitch along the
//! trailer's axis. With θ_t the trailer's absolute heading and β = θ − θ_t the car's angle
//! relative to the trailer (β > 0: the car has turned left of the trailer), the trailer's
//! heading is **θ_t = θ − β**, and its axle is at p_t = (x − d cos θ_t, y − d sin θ_t). The
//! trailer's wheels do not slip sideways: ṗ_t · (−sin θ_t, cos θ_t) = 0. With
//! ṗ_t = (x' + d sin θ_t θ_t', y' − d cos θ_t θ_t') this is
//! v sin(θ − θ_t) − d θ_t' = 0, i.e. θ_t' = (v/d) sin β (LaValle's θ₁' = (s/d₁) sin(θ₀ − θ₁)),
//! and β' = θ' − θ_t' = ω − (v/d) sin β. Then ṗ_t = v cos β (cos θ_t, sin θ_t): the trailer
//! moves along its axis at v cos β.
//!
//! **Output.** k(q) = (x, y, θ), r = 3, β free: the problem is shaped like the ball's (three
//! outputs, two controls, one free coordinate), and keeping off the jackknife is left to the
//! algorithm (and to the pole guard's barrier log cos²β), not prescribed by the target. Since
//! neither the output nor the equations of (x, y, θ) involve β, the end-point map K(λ) and its
//! Jacobian are the unicycle's ([`crate::systems::unicycle`]): the Jacobian pseudoinverse plans for the
//! car exactly as for a unicycle, and the trailer is seen only by what depends on β — the DC
//! inverses through F(β), the pole guard through cos β, and the crossing count.
//!
//! **Inertia.** The car has mass m_c and yaw inertia J_c about its reference point (for a
//! centre of mass a distance a ahead on the car's axis, its velocity v e_θ + a ω e_θ⊥ gives
//! m_c v² + (J_cm + m_c a²) ω², so the car's energy is m_c v² + J_c ω² with J_c taken about
//! (x, y)). The trailer has mass m_t at its axle p_t and yaw inertia J_t about it. The kinetic
//! energy in q' is
//!
//! 2T = m_c (x'² + y'²) + J_c θ'² + m_t |ṗ_t|² + J_t (θ' − β')²,
//!
//! with ṗ_t = J_p q', J_p = [[1, 0, d sin θ_t, −d sin θ_t], [0, 1, −d cos θ_t, d cos θ_t]], so
//! M(q) = m_c (e₁e₁ᵀ + e₂e₂ᵀ) + J_c e₃e₃ᵀ + m_t J_pᵀJ_p + J_t (e₃ − e₄)(e₃ − e₄)ᵀ
//! ([`CarTrailer::kinetic_metric`]). Along q' = G u, |ṗ_t|² = v² cos²β and
//! θ_t' = (v/d) sin β, so
//!
//! F(q) = GᵀMG = diag(m_c + m_t cos²β + (J_t/d²) sin²β, J_c):
//!
//! diagonal (the trailer's motion depends on v only), depending on β alone, and with
//! det F ≥ m_c J_c > 0 everywhere, so F is invertible everywhere — also at the jackknife — and
//! the DC inverses are defined on every path.
//!
//! **Watched set.** The jackknife |β| = π/2, with margin m(q) = cos β: the car at right angles
//! to the trailer, whose axle then stands still (its speed is v cos β) and only pivots; beyond
//! it, driving forward pushes the trailer backwards.

use nalgebra::{SMatrix, SVector};

use crate::model::{ControlSystem, CrossingKind, SpeedHooks, SystemInfo, Watch, WatchedSet};

/// State dimension of the car with a trailer.
pub const N: usize = 4;
/// Number of controls.
pub const M: usize = 2;
/// Output dimension.
pub const R: usize = 3;

/// The car with one trailer and its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarTrailer {
    /// Hitch length d (m): from the hitch (the car's reference point) to the trailer's axle.
    pub hitch: f64,
    /// Car mass m_c (kg).
    pub car_mass: f64,
    /// Car yaw inertia J_c about its reference point (kg m²).
    pub car_inertia: f64,
    /// Trailer mass m_t (kg), at its axle.
    pub trailer_mass: f64,
    /// Trailer yaw inertia J_t about its axle (kg m²).
    pub trailer_inertia: f64,
}

impl Default for CarTrailer {
    /// d = 0.5 m; a car of 1 kg shaped as the drawn box (0.4 m × 0.2 m, centre 0.1 m ahead of
    /// the rear axle): J_c = m_c (0.4² + 0.2²)/12 + m_c·0.1² = 0.02667 kg m²; a trailer of
    /// 0.5 kg shaped as its drawn box (0.3 m × 0.2 m centred on its axle):
    /// J_t = m_t (0.3² + 0.2²)/12 = 0.005417 kg m². So F = diag(1 + 0.5 cos²β + 0.0217 sin²β,
    /// 0.0267): turning is cheap against driving, and the trailer makes driving cheaper when it
    /// is folded (|β| → π/2), where it pivots about its axle instead of being dragged.
    fn default() -> Self {
        let car_mass = 1.0;
        let trailer_mass = 0.5;
        Self {
            hitch: 0.5,
            car_mass,
            car_inertia: car_mass * (0.4 * 0.4 + 0.2 * 0.2) / 12.0 + car_mass * 0.1 * 0.1,
            trailer_mass,
            trailer_inertia: trailer_mass * (0.3 * 0.3 + 0.2 * 0.2) / 12.0,
        }
    }
}

impl CarTrailer {
    /// The trailer's heading θ_t = θ − β.
    pub fn trailer_heading(&self, q: &SVector<f64, N>) -> f64 {
        q[2] - q[3]
    }

    /// The trailer's axle (and centre) p_t = (x − d cos θ_t, y − d sin θ_t).
    pub fn trailer_position(&self, q: &SVector<f64, N>) -> [f64; 2] {
        let (s, c) = self.trailer_heading(q).sin_cos();
        [q[0] - self.hitch * c, q[1] - self.hitch * s]
    }

    /// The kinetic energy's metric M(q) in q': 2T = q'ᵀ M(q) q' (see the module's doc).
    pub fn kinetic_metric(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let d = self.hitch;
        let (s, c) = self.trailer_heading(q).sin_cos();
        let jp = SMatrix::<f64, 2, N>::new(
            1.0,
            0.0,
            d * s,
            -d * s, //
            0.0,
            1.0,
            -d * c,
            d * c,
        );
        let jt = SMatrix::<f64, 1, N>::new(0.0, 0.0, 1.0, -1.0);
        let mut m = jp.transpose() * jp * self.trailer_mass + jt.transpose() * jt * self.trailer_inertia;
        m[(0, 0)] += self.car_mass;
        m[(1, 1)] += self.car_mass;
        m[(2, 2)] += self.car_inertia;
        m
    }
}

impl ControlSystem<N, M, R> for CarTrailer {
    type Watched = Self;

    fn g(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, M> {
        let (s, c) = q[2].sin_cos();
        let sb = q[3].sin();
        SMatrix::<f64, N, M>::new(
            c,
            0.0, //
            s,
            0.0, //
            0.0,
            1.0, //
            -sb / self.hitch,
            1.0,
        )
    }

    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R> {
        SVector::<f64, R>::new(q[0], q[1], q[2])
    }

    /// A(q, u) = ∂(G(q)u)/∂q: a_02 = −v sin θ, a_12 = v cos θ, a_33 = −(v/d) cos β.
    fn a(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        let (s, c) = q[2].sin_cos();
        let v = u[0];
        let mut a = SMatrix::<f64, N, N>::zeros();
        a[(0, 2)] = -v * s;
        a[(1, 2)] = v * c;
        a[(3, 3)] = -v * q[3].cos() / self.hitch;
        a
    }

    /// C = [I₃ 0].
    fn c(&self, _q: &SVector<f64, N>) -> SMatrix<f64, R, N> {
        SMatrix::<f64, R, N>::identity()
    }

    /// F(q) = diag(m_c + m_t cos²β + (J_t/d²) sin²β, J_c).
    fn inertia(&self, q: &SVector<f64, N>) -> SMatrix<f64, M, M> {
        let (s, c) = q[3].sin_cos();
        let d = self.hitch;
        let f11 = self.car_mass + self.trailer_mass * c * c + self.trailer_inertia / (d * d) * s * s;
        SMatrix::<f64, M, M>::new(f11, 0.0, 0.0, self.car_inertia)
    }

    /// F is singular only if a mass or inertia is not positive: det F ≥ m_c J_c everywhere.
    fn describe_singular_inertia(&self, q: &SVector<f64, N>) -> String {
        format!(
            "F = diag(m_c + m_t cos²β + (J_t/d²) sin²β, J_c) at β = {:.6} with m_c = {}, J_c = {}, m_t = {}, \
             J_t = {}: a mass or inertia is not positive (F is singular nowhere otherwise, also not at the jackknife)",
            q[3], self.car_mass, self.car_inertia, self.trailer_mass, self.trailer_inertia
        )
    }

    fn ground_position(&self, q: &SVector<f64, N>) -> [f64; 2] {
        [q[0], q[1]]
    }

    /// The default problem: parallel parking, from the origin to (x, y, θ) = (0, 1, 0) in T = 2,
    /// from the trailer in line (β = 0): the car ends one hitch-and-a-bit to the left of where
    /// it started, facing the same way. λ0 = (1, 0, …, 0) drives straight ahead to (2, 0, 0),
    /// so the planner has to undo the forward motion and add a sideways one, which the pair can
    /// only do by swinging the trailer: the L² pseudoinverse converges on it with the trailer
    /// folded to |β| ≈ 1.4 (cos β ≈ 0.17) and no iterate crossing the jackknife (see the tests
    /// and docs/systems.md). A harder problem is the lane change backwards, (−1, 0.5, 0):
    /// there the pseudoinverse's final path crosses the jackknife.
    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "car-trailer",
            name: "car with a trailer",
            state: &["x", "y", "θ", "β"],
            controls: &["v", "ω"],
            output: &["x", "y", "θ"],
            q0: vec![0.0, 0.0, 0.0, 0.0],
            target: vec![0.0, 1.0, 0.0],
            horizon: 2.0,
            watched: "the jackknife |β| = π/2 (margin cos β)",
            source: "a car pulling one trailer (LaValle 2006 §13.1.2.4; Laumond 1993), β = θ − θ_trailer",
        }
    }

    /// Inlined: the integrator asks for it at every RK4 stage of the barrier's pass.
    #[inline]
    fn watched(&self) -> Option<&Self> {
        Some(self)
    }
}

/// The watched set: the jackknife.
impl WatchedSet<N, M> for CarTrailer {
    fn describe(&self) -> Watch {
        Watch {
            name: "jackknife",
            margin: "cos β",
            kinds: [("J+", "jackknife β = +π/2"), ("J−", "jackknife β = −π/2")],
        }
    }

    /// m(q) = cos β: zero at the jackknife β = ±π/2, positive while the pair is unfolded.
    fn margin(&self, q: &SVector<f64, N>) -> f64 {
        q[3].cos()
    }

    fn margin_gradient(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::new(0.0, 0.0, 0.0, -q[3].sin())
    }

    /// J+ (0) when sin β > 0 (β near +π/2, mod 2π), J− (1) otherwise: the sign of β for
    /// |β| < π.
    fn crossing_kind(&self, q: &SVector<f64, N>) -> CrossingKind {
        if q[3].sin() <= 0.0 {
            CrossingKind::Second
        } else {
            CrossingKind::First
        }
    }
}

/// The default speed hooks: nothing to exploit beyond the model.
impl SpeedHooks<N, M, R> for CarTrailer {}

#[cfg(test)]
mod tests {
    use std::ops::ControlFlow;

    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::planner::{solve, Algorithm, Problem, Settings, Status};
    use crate::model::testing::fd_jacobian;

    fn sample_states() -> Vec<(SVector<f64, N>, SVector<f64, M>)> {
        (0..20)
            .map(|i| {
                let f = i as f64;
                (
                    SVector::<f64, N>::new(0.3 * f - 1.0, -0.2 * f, 0.73 * f - 4.0, 0.41 * f - 3.5),
                    SVector::<f64, M>::new((0.9 * f).sin() * 2.0, (1.7 * f).cos() - 0.3),
                )
            })
            .collect()
    }

    fn default_problem(sys: &CarTrailer) -> Problem<N, R> {
        crate::method::planner::Problem::default_of(sys, 500)
    }

    #[test]
    fn analytic_a_c_and_the_costate_product_match_finite_differences() {
        crate::model::testing::assert_derivatives_match(&CarTrailer::default(), &sample_states());
    }

    #[test]
    fn margin_gradient_matches_finite_differences() {
        let sys = CarTrailer::default();
        for (q, _) in sample_states() {
            let fd = fd_jacobian(|x| SVector::<f64, 1>::new(sys.margin(x)), &q, 1e-6);
            assert!((sys.margin_gradient(&q).transpose() - fd).abs().max() < 1e-9);
        }
    }

    /// The trailer's axle moves along the trailer's axis (no side slip), by finite differences
    /// of its position along q' = G(q)u: the equation of β is the one of this geometry.
    #[test]
    fn the_trailer_wheels_do_not_slip_sideways() {
        let sys = CarTrailer::default();
        for (q, u) in sample_states() {
            let dq = sys.g(&q) * u;
            let eps = 1e-6;
            let (p, m) = (sys.trailer_position(&(q + dq * eps)), sys.trailer_position(&(q - dq * eps)));
            let vel = [(p[0] - m[0]) / (2.0 * eps), (p[1] - m[1]) / (2.0 * eps)];
            let th = sys.trailer_heading(&q);
            let side = -vel[0] * th.sin() + vel[1] * th.cos();
            let along = vel[0] * th.cos() + vel[1] * th.sin();
            assert!(side.abs() < 1e-8, "side slip {side} at q = {q:?}");
            assert!((along - u[0] * q[3].cos()).abs() < 1e-8);
        }
    }

    /// uᵀF(q)u = 2T(q, G(q)u), the kinetic energy of the two bodies computed from their
    /// velocities directly: the car's (x', y', θ'), the trailer's axle velocity by finite
    /// differences of its position along q' = Gu and its turning rate θ' − β'. Several u per q
    /// (also u = (1, 1)) check the mixed term.
    #[test]
    fn inertia_is_twice_the_kinetic_energy_of_the_bodies() {
        let sys = CarTrailer { hitch: 0.7, car_mass: 1.3, car_inertia: 0.2, trailer_mass: 0.8, trailer_inertia: 0.15 };
        let mut us: Vec<SVector<f64, M>> = sample_states().into_iter().map(|(_, u)| u).collect();
        us.push(SVector::<f64, M>::new(1.0, 1.0));
        us.push(SVector::<f64, M>::new(1.0, -1.0));
        for (i, (q, _)) in sample_states().into_iter().enumerate() {
            for u in us.iter().skip(i % 3).step_by(3) {
                let dq = sys.g(&q) * u;
                let eps = 1e-6;
                let (p, m) = (sys.trailer_position(&(q + dq * eps)), sys.trailer_position(&(q - dq * eps)));
                let pt = [(p[0] - m[0]) / (2.0 * eps), (p[1] - m[1]) / (2.0 * eps)];
                let wt = dq[2] - dq[3];
                let two_t = sys.car_mass * (dq[0] * dq[0] + dq[1] * dq[1])
                    + sys.car_inertia * dq[2] * dq[2]
                    + sys.trailer_mass * (pt[0] * pt[0] + pt[1] * pt[1])
                    + sys.trailer_inertia * wt * wt;
                let ufu = (u.transpose() * sys.inertia(&q) * u)[(0, 0)];
                assert!((two_t - ufu).abs() < 1e-7 * two_t.max(1.0), "{two_t} vs {ufu} at q = {q:?}, u = {u:?}");
                let m_form = (dq.transpose() * sys.kinetic_metric(&q) * dq)[(0, 0)];
                assert!((two_t - m_form).abs() < 1e-7 * two_t.max(1.0), "M(q): {two_t} vs {m_form}");
            }
            // F = GᵀMG as a matrix, symmetric.
            let g = sys.g(&q);
            let f = g.transpose() * sys.kinetic_metric(&q) * g;
            assert!((f - sys.inertia(&q)).abs().max() < 1e-12, "{f} vs {}", sys.inertia(&q));
        }
    }

    #[test]
    fn inertia_is_invertible_also_at_the_jackknife() {
        let sys = CarTrailer::default();
        for b in [0.0, 1.0, std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2, 3.0] {
            let f = sys.inertia(&SVector::<f64, N>::new(0.3, -0.2, 1.1, b));
            assert!(
                f.determinant() >= (1.0 - 1e-12) * sys.car_mass * sys.car_inertia,
                "det F = {} at β = {b}",
                f.determinant()
            );
        }
    }

    #[test]
    fn crossing_kinds_follow_the_side_of_the_fold() {
        let sys = CarTrailer::default();
        let at = |b: f64| SVector::<f64, N>::new(0.0, 0.0, 0.0, b);
        assert_eq!(sys.crossing_kind(&at(1.5)), CrossingKind::First);
        assert_eq!(sys.crossing_kind(&at(-1.5)), CrossingKind::Second);
        assert!(sys.margin(&at(std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
        assert!(sys.margin(&at(1.5)) > 0.0 && sys.margin(&at(1.7)) < 0.0);
    }

    /// The output (x, y, θ) and its dynamics do not involve β, so the pseudoinverse (whose metric
    /// does not see F) plans for the car exactly as for a unicycle: the same iterates, computed
    /// by the unicycle's independent code. The DC inverse does see the trailer, through F(β).
    #[test]
    fn the_pseudoinverse_plans_the_car_as_a_unicycle() {
        let car = CarTrailer::default();
        let uni = crate::systems::unicycle::Unicycle::default();
        let p = default_problem(&car);
        let pu = Problem {
            q0: SVector::from_column_slice(&p.q0.as_slice()[..3]),
            target: p.target,
            horizon: p.horizon,
            harmonics: p.harmonics,
            steps: p.steps,
        };
        let settings = Settings { max_iter: 60, ..Settings::default() };
        let lambda0 = FourierBasis::new(M, p.harmonics, p.horizon).paper_lambda0();
        let collect = |alg: Algorithm, uni_too: bool| {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            solve(&car, &p, &settings, alg, &lambda0, |r| {
                a.push(r.lambda.clone());
                ControlFlow::Continue(())
            });
            if uni_too {
                solve(&uni, &pu, &settings, alg, &lambda0, |r| {
                    b.push(r.lambda.clone());
                    ControlFlow::Continue(())
                });
            }
            (a, b)
        };
        let (a, b) = collect(Algorithm::Pinv, true);
        assert_eq!(a.len(), 61);
        assert_eq!(a.len(), b.len());
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let rel = (x - y).norm() / x.norm();
            assert!(rel < 1e-12, "iterate {k}: relative difference {rel:e}");
        }
        // The restricted DC inverse of the car is not the pseudoinverse: F(β) is not a multiple of I.
        let (dc, _) = collect(Algorithm::DcRestricted, false);
        // Measured: 1e-16 at k = 1 (J and W_F are block diagonal along λ0's straight path), 1e-2
        // at k = 5, 0.3 at k = 30.
        let rel = (&dc[30] - &a[30]).norm() / a[30].norm();
        assert!(rel > 0.1, "relative difference {rel:e} at iterate 30");
    }

    #[test]
    fn the_pseudoinverse_solves_the_default_problem() {
        let sys = CarTrailer::default();
        let p = default_problem(&sys);
        let settings = Settings::default();
        let lambda0 = FourierBasis::new(M, p.harmonics, p.horizon).paper_lambda0();
        let run = solve(&sys, &p, &settings, Algorithm::Pinv, &lambda0, |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Converged, "{:?}", run.reason);
        assert!(run.error_norm < settings.tol);
        let end = run.trajectory.last().copied().unwrap_or_else(SVector::zeros);
        assert!((sys.k(&end) - p.target).norm() < settings.tol);
        // The end-point path keeps the trailer unfolded: the margin cos β is the path's own.
        let min_cos = run.trajectory.iter().map(|q| q[3].cos()).fold(f64::INFINITY, f64::min);
        assert!(run.crossings.is_empty());
        assert_eq!(run.iterates_crossing, 0);
        assert!(
            run.min_margin.is_some_and(|m| (m - min_cos).abs() < 1e-6 && m > 0.0),
            "{:?} vs {min_cos}",
            run.min_margin
        );
    }
}
