//! The planar three-link (3R) manipulator of the paper's Section 2, as a driftless system:
//!
//! q = (q1, q2, q3) relative joint angles, q' = u (G = I₃, three controls),
//! y = k(q) = (x, y) the end-effector position, with the absolute link angles
//! θ_i = q1 + … + q_i:
//!
//! x = Σ L_i cos θ_i,  y = Σ L_i sin θ_i.
//!
//! Since G = I the linear approximation has A(q, u) = ∂(Gu)/∂q = 0, C(q) = ∂k/∂q is the arm's
//! 2 × 3 kinematic Jacobian, and the non-holonomic inertia F = GᵀMG is the joint-space inertia
//! M(q) itself, for uniform slender links (see [`Arm3::inertia_matrix`]). The arm is redundant
//! (n = 3 > r = 2), so the instantaneous DC inverse J# = M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ of the paper's (2.7)
//! (Khatib 1987) differs from the pseudoinverse Jᵀ(JJᵀ)⁻¹.
//!
//! **Watched set: the kinematic singularities**, where C(q) loses rank. Column j of C is the
//! vector from joint j to the end effector, r_j = Σ_{i≥j} L_i (cos θ_i, sin θ_i), turned by
//! +90°, so C has rank < 2 exactly when r_1, r_2, r_3 are parallel: q3 ∈ {0, π} (r_2 ∥ r_3)
//! and then q2 ∈ {0, π} (r_1 ∥ r_3), i.e. all links collinear, (q2, q3) ∈ {0, π}² (mod 2π), for
//! any q1. (That needs r_3 ≠ 0, always, and holds also when r_1 or r_2 vanishes.) It is a set of
//! codimension 2, met without a sign change of any smooth margin, so crossings are rare and
//! what matters along a path is the smallest margin.
//!
//! The margin is the **manipulability** w(q) = √det(C Cᵀ) (Yoshikawa 1985, "Manipulability of
//! robotic mechanisms", IJRR 4(2)), the product σ₁σ₂ of C's singular values. By Cauchy–Binet
//! det(C Cᵀ) is the sum of the squared 2 × 2 minors of C, and the minor of columns j < k is
//! the cross product r_j × r_k:
//!
//! f₁ = r_1 × r_2 = L1 (L2 sin q2 + L3 sin(q2+q3)),
//! f₂ = r_1 × r_3 = L3 (L1 sin(q2+q3) + L2 sin q3),
//! f₃ = r_2 × r_3 = L2 L3 sin q3,
//!
//! w = √(f₁² + f₂² + f₃²), zero exactly on the singular set (f₃ = 0 ⇒ sin q3 = 0, then f₂ = 0 ⇒
//! sin q2 = 0). Why w and not σ_min(C): w is a closed form in the joint angles with an exact
//! gradient ∇w = Σ f_k ∇f_k / w wherever w > 0, and the pole guard's barrier log w² = log det(C Cᵀ)
//! is smooth there; σ_min = w/σ_max has a gradient only where σ_min < σ_max and needs C's
//! singular vectors. Both vanish on the same set, and w = σ_min·σ_max with σ_min ≤ σ_max ≤ ‖C‖_F,
//! so w/‖C‖_F ≤ σ_min ≤ √w: a small w is a small σ_min and conversely ([`Arm3::sigma_min`] gives
//! σ_min itself, from w without cancellation, for reports).

use nalgebra::{SMatrix, SVector};

use crate::model::{ControlSystem, CrossingKind, SpeedHooks, SystemInfo, Watch, WatchedSet};

/// State dimension of the arm (joint angles).
pub const N: usize = 3;
/// Number of controls (joint rates).
pub const M: usize = 3;
/// Output dimension (end-effector position).
pub const R: usize = 2;

/// A planar 3R arm of uniform slender links: link i has length L_i, mass m_i, its centre of
/// mass at L_i/2 and moment of inertia I_i = m_i L_i²/12 about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm3 {
    /// Link lengths L1, L2, L3 (m).
    pub lengths: [f64; 3],
    /// Link masses m1, m2, m3 (kg).
    pub masses: [f64; 3],
}

impl Default for Arm3 {
    /// L = (1, 0.8, 0.6) m and m = (1, 0.8, 0.6) kg (1 kg per metre of link): a reach of 2.4 m,
    /// and L2 ≠ L3, so that r_2 never vanishes.
    fn default() -> Self {
        Self { lengths: [1.0, 0.8, 0.6], masses: [1.0, 0.8, 0.6] }
    }
}

impl Arm3 {
    /// The absolute link angles θ_i = q1 + … + q_i.
    pub fn absolute_angles(q: &SVector<f64, N>) -> [f64; 3] {
        [q[0], q[0] + q[1], q[0] + q[1] + q[2]]
    }

    /// The joint positions p_0 = 0 (the base), p_1, p_2 and the end effector p_3, with
    /// p_i = p_{i−1} + L_i (cos θ_i, sin θ_i).
    pub fn joints(&self, q: &SVector<f64, N>) -> [[f64; 2]; 4] {
        let th = Self::absolute_angles(q);
        let mut p = [[0.0; 2]; 4];
        for i in 0..3 {
            let (s, c) = th[i].sin_cos();
            p[i + 1] = [p[i][0] + self.lengths[i] * c, p[i][1] + self.lengths[i] * s];
        }
        p
    }

    /// The 2 × 2 minors of C (f₁, f₂, f₃) = (r_1 × r_2, r_1 × r_3, r_2 × r_3) and their gradients
    /// (rows), see the module documentation; none depends on q1.
    fn minors(&self, q: &SVector<f64, N>) -> (SVector<f64, 3>, SMatrix<f64, 3, N>) {
        let [l1, l2, l3] = self.lengths;
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let f = SVector::<f64, 3>::new(l1 * (l2 * s2 + l3 * s23), l3 * (l1 * s23 + l2 * s3), l2 * l3 * s3);
        #[rustfmt::skip]
        let df = SMatrix::<f64, 3, N>::new(
            0.0, l1 * (l2 * c2 + l3 * c23), l1 * l3 * c23,
            0.0, l1 * l3 * c23,             l3 * (l1 * c23 + l2 * c3),
            0.0, 0.0,                       l2 * l3 * c3,
        );
        (f, df)
    }

    /// The manipulability w(q) = √det(C Cᵀ) = σ₁σ₂ (Yoshikawa 1985), from the minors of C.
    pub fn manipulability(&self, q: &SVector<f64, N>) -> f64 {
        self.minors(q).0.norm()
    }

    /// The smallest singular value σ_min of C(q) = ∂k/∂q: σ_min = w / σ_max, with σ_max² the larger
    /// eigenvalue of the 2 × 2 matrix C Cᵀ (which does not cancel, unlike the smaller one).
    pub fn sigma_min(&self, q: &SVector<f64, N>) -> f64 {
        let c = self.c(q);
        let cc = c * c.transpose();
        let (a, b, d) = (cc[(0, 0)], cc[(0, 1)], cc[(1, 1)]);
        let sigma_max = (0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()).sqrt();
        if sigma_max > 0.0 {
            self.manipulability(q) / sigma_max
        } else {
            0.0
        }
    }

    /// The joint-space inertia M(q) of the arm (uniform slender links), from
    /// M = Σ_i m_i J_{v,i}ᵀ J_{v,i} + I_i J_{ω,i}ᵀ J_{ω,i} with J_{v,i} the Jacobian of link i's
    /// centre of mass and J_{ω,i} = (1, …, 1, 0, …) (i ones) that of its angle θ_i (Spong,
    /// Hutchinson & Vidyasagar, *Robot Modeling and Control*, 2006, §7.4–7.5; Siciliano et al.,
    /// *Robotics: Modelling, Planning and Control*, 2009, §7.3). In absolute-angle rates θ' the
    /// kinetic energy is ½ θ'ᵀ H θ' with
    ///
    /// H₁₁ = a₁ = (m1/3 + m2 + m3) L1²,  H₂₂ = a₂ = (m2/3 + m3) L2²,  H₃₃ = a₃ = m3 L3²/3,
    /// H₁₂ = b₁₂ cos q2,  H₁₃ = b₁₃ cos(q2+q3),  H₂₃ = b₂₃ cos q3,
    /// b₁₂ = (m2/2 + m3) L1 L2,  b₁₃ = m3 L1 L3/2,  b₂₃ = m3 L2 L3/2,
    ///
    /// and θ' = S q' with S lower triangular of ones, so M = SᵀHS, M_jk = Σ_{a≥j, b≥k} H_ab:
    ///
    /// M₁₁ = a₁ + a₂ + a₃ + 2b₁₂ c2 + 2b₁₃ c23 + 2b₂₃ c3,
    /// M₁₂ = a₂ + a₃ + b₁₂ c2 + b₁₃ c23 + 2b₂₃ c3,
    /// M₁₃ = a₃ + b₁₃ c23 + b₂₃ c3,
    /// M₂₂ = a₂ + a₃ + 2b₂₃ c3,  M₂₃ = a₃ + b₂₃ c3,  M₃₃ = a₃,
    ///
    /// with c2 = cos q2, c3 = cos q3, c23 = cos(q2+q3). M is symmetric and positive definite
    /// for positive masses and lengths, and independent of q1.
    pub fn inertia_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let [l1, l2, l3] = self.lengths;
        let [m1, m2, m3] = self.masses;
        let a1 = (m1 / 3.0 + m2 + m3) * l1 * l1;
        let a2 = (m2 / 3.0 + m3) * l2 * l2;
        let a3 = m3 * l3 * l3 / 3.0;
        let b12 = (0.5 * m2 + m3) * l1 * l2 * q[1].cos();
        let b13 = 0.5 * m3 * l1 * l3 * (q[1] + q[2]).cos();
        let b23 = 0.5 * m3 * l2 * l3 * q[2].cos();
        let m11 = a1 + a2 + a3 + 2.0 * (b12 + b13 + b23);
        let m12 = a2 + a3 + b12 + b13 + 2.0 * b23;
        let m13 = a3 + b13 + b23;
        let m22 = a2 + a3 + 2.0 * b23;
        let m23 = a3 + b23;
        #[rustfmt::skip]
        let m = SMatrix::<f64, N, N>::new(
            m11, m12, m13,
            m12, m22, m23,
            m13, m23, a3,
        );
        m
    }
}

impl ControlSystem<N, M, R> for Arm3 {
    type Watched = Self;

    fn name(&self) -> &'static str {
        "planar 3R arm"
    }

    /// G = I₃: the controls are the joint rates.
    fn g(&self, _q: &SVector<f64, N>) -> SMatrix<f64, N, M> {
        SMatrix::identity()
    }

    /// The end-effector position p_3 = Σ L_i (cos θ_i, sin θ_i).
    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R> {
        let [x, y] = self.joints(q)[3];
        SVector::<f64, R>::new(x, y)
    }

    /// A = ∂(G u)/∂q = 0, G being constant.
    fn a(&self, _q: &SVector<f64, N>, _u: &SVector<f64, M>) -> SMatrix<f64, N, N> {
        SMatrix::zeros()
    }

    /// C(q) = ∂k/∂q: column j is Σ_{i≥j} L_i (−sin θ_i, cos θ_i).
    fn c(&self, q: &SVector<f64, N>) -> SMatrix<f64, R, N> {
        let th = Self::absolute_angles(q);
        let mut c = SMatrix::<f64, R, N>::zeros();
        let (mut sx, mut sy) = (0.0, 0.0);
        for j in (0..3).rev() {
            let (s, co) = th[j].sin_cos();
            sx -= self.lengths[j] * s;
            sy += self.lengths[j] * co;
            c[(0, j)] = sx;
            c[(1, j)] = sy;
        }
        c
    }

    /// F = Gᵀ M G = M(q), see [`Arm3::inertia_matrix`].
    fn inertia(&self, q: &SVector<f64, N>) -> SMatrix<f64, M, M> {
        self.inertia_matrix(q)
    }

    fn describe_singular_inertia(&self, q: &SVector<f64, N>) -> String {
        format!(
            "M(q) of the arm is positive definite for positive masses and lengths (masses {:?}, lengths {:?}, q = {:?})",
            self.masses,
            self.lengths,
            q.as_slice()
        )
    }

    /// The end effector (x, y).
    fn ground_position(&self, q: &SVector<f64, N>) -> [f64; 2] {
        self.joints(q)[3]
    }

    /// From q0 = (0.3, 0.6, 0.6) rad (bent: w = 1.34, σ_min(C) = 0.53, far from every singular
    /// configuration) to y_d = (−0.6, 1.3) in T = 2: a point 1.43 m from the base, well inside
    /// the 2.4 m reach (whose boundary only the stretched arm attains), so that reaching it needs
    /// no singular configuration. With G = I and A = 0 the λ-Jacobian is C(q(T))·∫P dt, so the
    /// pseudoinverse moves only the constant coefficients (a straight line in joint space); along
    /// its iterates w only grows from w(q0), σ_min(J) ≥ 1.05, and it converges in 477 iterations
    /// (measured in this module's tests).
    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "arm3",
            name: "planar 3R arm",
            state: &["q1", "q2", "q3"],
            controls: &["u1 = q1'", "u2 = q2'", "u3 = q3'"],
            output: &["x", "y"],
            q0: vec![0.3, 0.6, 0.6],
            target: vec![-0.6, 1.3],
            horizon: 2.0,
            watched: "kinematic singularities (all links collinear; margin w = √det(C Cᵀ))",
            source: "the paper, Section 2 (a planar 3R arm; M(q) of uniform slender links, Spong et al. 2006, §7)",
        }
    }

    /// Inlined: the integrator asks for it at every RK4 stage of the barrier's pass.
    #[inline]
    fn watched(&self) -> Option<&Self> {
        Some(self)
    }
}

/// The watched set: the kinematic singularities.
impl WatchedSet<N, M> for Arm3 {
    /// The kinematic singularities, (q2, q3) ∈ {0, π}²: stretched for (0, 0), folded otherwise.
    fn describe(&self) -> Watch {
        Watch {
            name: "singular arm", margin: "w = √det(C·C^T)", kinds: [("S0", "stretched"), ("S1", "folded")]
        }
    }

    /// m(q) = w(q) = √det(C Cᵀ) ≥ 0 (Yoshikawa's manipulability), so the barrier log m² is
    /// log det(C Cᵀ).
    fn margin(&self, q: &SVector<f64, N>) -> f64 {
        self.manipulability(q)
    }

    /// ∇w = Σ_k f_k ∇f_k / w where w > 0; on the singular set, where w is not differentiable (it
    /// is a norm of functions vanishing there, its minimum), the zero vector.
    fn margin_gradient(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        let (f, df) = self.minors(q);
        let w = f.norm();
        if w > 0.0 {
            df.transpose() * f / w
        } else {
            SVector::zeros()
        }
    }

    /// Stretched (0) when both q2 and q3 are nearest a multiple of 2π, folded (1) otherwise.
    fn crossing_kind(&self, q: &SVector<f64, N>) -> CrossingKind {
        if q[1].cos() < 0.0 || q[2].cos() < 0.0 {
            CrossingKind::Second
        } else {
            CrossingKind::First
        }
    }
}

impl SpeedHooks<N, M, R> for Arm3 {
    /// Aᵀ X = 0 without multiplying.
    fn a_transpose_mul<const K: usize>(
        &self,
        _q: &SVector<f64, N>,
        _g: &SMatrix<f64, N, M>,
        _u: &SVector<f64, M>,
        _x: &SMatrix<f64, N, K>,
    ) -> SMatrix<f64, N, K> {
        SMatrix::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::inverse::{weighted_right_inverse, Damping, Weight};
    use crate::model::testing::fd_jacobian;
    use crate::numerics::spd::SpdFactor;
    use nalgebra::DMatrix;
    use std::f64::consts::PI;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// Random joint angles in (−π, π)³, and random rates in (−2, 2)³.
    fn random_states(seed: u64, n: usize) -> Vec<(SVector<f64, N>, SVector<f64, N>)> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                let q = SVector::<f64, N>::from_fn(|_, _| PI * lcg(&mut s));
                let dq = SVector::<f64, N>::from_fn(|_, _| 2.0 * lcg(&mut s));
                (q, dq)
            })
            .collect()
    }

    /// The centre of mass of each link, built from scratch (not from [`Arm3::joints`]).
    fn centres(arm: &Arm3, q: &SVector<f64, N>) -> [[f64; 2]; 3] {
        let [l1, l2, l3] = arm.lengths;
        let (t1, t2, t3) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
        let e = |t: f64| [t.cos(), t.sin()];
        let (e1, e2, e3) = (e(t1), e(t2), e(t3));
        [
            [0.5 * l1 * e1[0], 0.5 * l1 * e1[1]],
            [l1 * e1[0] + 0.5 * l2 * e2[0], l1 * e1[1] + 0.5 * l2 * e2[1]],
            [l1 * e1[0] + l2 * e2[0] + 0.5 * l3 * e3[0], l1 * e1[1] + l2 * e2[1] + 0.5 * l3 * e3[1]],
        ]
    }

    /// ½ Σ (m_i |v_ci|² + I_i ω_i²) with v_ci by central differences of the link centres along
    /// q' and ω_i = q1' + … + q_i'.
    fn kinetic_energy_fd(arm: &Arm3, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> f64 {
        let h = 1e-5;
        let (cp, cm) = (centres(arm, &(q + dq * h)), centres(arm, &(q - dq * h)));
        let mut omega = 0.0;
        let mut t = 0.0;
        for i in 0..3 {
            omega += dq[i];
            let (vx, vy) = ((cp[i][0] - cm[i][0]) / (2.0 * h), (cp[i][1] - cm[i][1]) / (2.0 * h));
            let (m, l) = (arm.masses[i], arm.lengths[i]);
            t += 0.5 * (m * (vx * vx + vy * vy) + m * l * l / 12.0 * omega * omega);
        }
        t
    }

    fn lopsided_arm() -> Arm3 {
        // Unequal masses and lengths, so that a swapped index shows.
        Arm3 { lengths: [1.3, 0.7, 0.45], masses: [2.1, 0.9, 0.35] }
    }

    #[test]
    fn inertia_matches_the_kinetic_energy_of_the_links() {
        for arm in [Arm3::default(), lopsided_arm()] {
            for (q, dq) in random_states(3, 50) {
                let mq = arm.inertia_matrix(&q);
                let t = 0.5 * (dq.transpose() * mq * dq)[(0, 0)];
                let t_fd = kinetic_energy_fd(&arm, &q, &dq);
                assert!((t - t_fd).abs() < 1e-8 * t_fd.max(1.0), "T = {t} vs {t_fd} at q = {q:?}");
                // Every entry, by polarisation: M_jk = T(e_j + e_k) − T(e_j) − T(e_k).
                let e = |j: usize| SVector::<f64, N>::from_fn(|i, _| f64::from(u8::from(i == j)));
                for j in 0..N {
                    for k in 0..N {
                        let want = if j == k {
                            2.0 * kinetic_energy_fd(&arm, &q, &e(j))
                        } else {
                            kinetic_energy_fd(&arm, &q, &(e(j) + e(k)))
                                - kinetic_energy_fd(&arm, &q, &e(j))
                                - kinetic_energy_fd(&arm, &q, &e(k))
                        };
                        assert!((mq[(j, k)] - want).abs() < 1e-8, "M[{j},{k}] = {} vs {want}", mq[(j, k)]);
                    }
                }
            }
        }
    }

    #[test]
    fn inertia_matches_explicit_link_jacobians() {
        // M = Σ m_i J_viᵀ J_vi + I_i J_ωiᵀ J_ωi with the centre Jacobians by finite differences.
        let arm = lopsided_arm();
        for (q, _) in random_states(9, 20) {
            let mut want = SMatrix::<f64, N, N>::zeros();
            for i in 0..3 {
                let jv = fd_jacobian(|x| SVector::<f64, 2>::from(centres(&arm, x)[i]), &q, 1e-6);
                let jw = SMatrix::<f64, 1, N>::from_fn(|_, j| f64::from(u8::from(j <= i)));
                let (m, l) = (arm.masses[i], arm.lengths[i]);
                want += m * jv.transpose() * jv + m * l * l / 12.0 * jw.transpose() * jw;
            }
            let got = arm.inertia_matrix(&q);
            assert!((got - want).abs().max() < 1e-8, "{got} vs {want}");
        }
    }

    #[test]
    fn inertia_is_symmetric_positive_definite_and_independent_of_q1() {
        let arm = Arm3::default();
        for (q, _) in random_states(21, 100) {
            let m = arm.inertia_matrix(&q);
            assert_eq!(m, m.transpose());
            let eig = nalgebra::SymmetricEigen::new(m).eigenvalues;
            assert!(eig.min() > 1e-3, "eigenvalues {eig:?} at q = {q:?}");
            let mut q1 = q;
            q1[0] += 1.234;
            assert!((arm.inertia_matrix(&q1) - m).abs().max() < 1e-15);
        }
    }

    #[test]
    fn analytic_c_matches_finite_differences_and_a_is_zero() {
        let arm = Arm3::default();
        for (q, u) in random_states(5, 30) {
            let fd = fd_jacobian(|x| arm.k(x), &q, 1e-6);
            assert!((arm.c(&q) - fd).abs().max() < 1e-9, "{} vs {fd}", arm.c(&q));
            let fd_a = fd_jacobian(|x| arm.g(x) * u, &q, 1e-6);
            assert_eq!(fd_a, SMatrix::<f64, N, N>::zeros());
            assert_eq!(arm.a(&q, &u), SMatrix::<f64, N, N>::zeros());
            let x = SMatrix::<f64, N, 2>::from_fn(|r, c| (r + 2 * c) as f64);
            assert_eq!(arm.a_transpose_mul(&q, &arm.g(&q), &u, &x), arm.a(&q, &u).transpose() * x);
        }
    }

    #[test]
    fn end_effector_and_ground_position_agree_with_the_forward_kinematics() {
        let arm = Arm3::default();
        let q = SVector::<f64, N>::new(0.0, 0.0, 0.0);
        assert!((arm.k(&q) - SVector::<f64, R>::new(2.4, 0.0)).norm() < 1e-15);
        let q = SVector::<f64, N>::new(PI / 2.0, -PI / 2.0, PI);
        // Up 1, right 0.8, back left 0.6: (0.2, 1).
        assert!((arm.k(&q) - SVector::<f64, R>::new(0.2, 1.0)).norm() < 1e-14);
        assert_eq!(arm.ground_position(&q), [arm.k(&q)[0], arm.k(&q)[1]]);
    }

    #[test]
    fn margin_is_the_manipulability_and_sigma_min_the_smallest_singular_value() {
        let arm = lopsided_arm();
        for (q, _) in random_states(7, 50) {
            let c = arm.c(&q);
            let sv = c.singular_values();
            let (lo, hi) = (sv.min(), sv.max());
            let det = (c * c.transpose()).determinant();
            let w = arm.margin(&q);
            assert!((w - det.sqrt()).abs() < 1e-12 * det.sqrt().max(1.0), "w = {w}, √det = {}", det.sqrt());
            assert!((w - lo * hi).abs() < 1e-12, "w = {w}, σ₁σ₂ = {}", lo * hi);
            assert!((arm.sigma_min(&q) - lo).abs() < 1e-12, "σ_min {} vs SVD {lo}", arm.sigma_min(&q));
            assert!(w / c.norm() <= lo * (1.0 + 1e-12) && lo <= w.sqrt() * (1.0 + 1e-12));
        }
    }

    #[test]
    fn margin_gradient_matches_finite_differences() {
        for arm in [Arm3::default(), lopsided_arm()] {
            for (q, _) in random_states(11, 50) {
                if arm.margin(&q) < 1e-3 {
                    continue;
                }
                let fd = fd_jacobian(|x| SVector::<f64, 1>::new(arm.margin(x)), &q, 1e-6).transpose();
                let g = arm.margin_gradient(&q);
                assert!((g - fd).abs().max() < 1e-8, "∇w {g} vs {fd} at q = {q:?}");
            }
        }
    }

    #[test]
    fn the_singular_set_is_exactly_q2_and_q3_in_0_and_pi() {
        let arm = Arm3::default();
        // On the set: w = 0 and the SVD's σ_min = 0, for any q1, with the right kind.
        for (q2, q3, kind) in [(0.0, 0.0, 0), (0.0, PI, 1), (PI, 0.0, 1), (PI, PI, 1), (-PI, 2.0 * PI, 1)] {
            let kind = CrossingKind::from_index(kind);
            for q1 in [0.0, 0.7, -2.0] {
                let q = SVector::<f64, N>::new(q1, q2, q3);
                assert!(arm.margin(&q) < 1e-15, "w = {} at {q:?}", arm.margin(&q));
                assert!(arm.c(&q).singular_values().min() < 1e-15);
                assert_eq!(Some(arm.crossing_kind(&q)), kind, "at {q:?}");
            }
        }
        // Exactly on it (sin 0 = 0 in floating point) the gradient is the zero vector.
        assert_eq!(arm.margin_gradient(&SVector::<f64, N>::new(0.7, 0.0, 0.0)).norm(), 0.0);
        // Off it: on a 200 × 200 grid of (q2, q3), σ_min of the SVD is small only next to one
        // of the four points, and w and the SVD agree that C has full rank elsewhere.
        let n = 200;
        let mut near = 0;
        for a in 0..n {
            for b in 0..n {
                let (q2, q3) =
                    (-PI + 2.0 * PI * (a as f64 + 0.5) / n as f64, -PI + 2.0 * PI * (b as f64 + 0.5) / n as f64);
                let q = SVector::<f64, N>::new(0.4, q2, q3);
                let s = arm.c(&q).singular_values().min();
                let dist = |x: f64, c: f64| ((x - c).rem_euclid(2.0 * PI)).min((c - x).rem_euclid(2.0 * PI));
                let d = [0.0, PI]
                    .iter()
                    .map(|&c| dist(q2, c))
                    .fold(f64::INFINITY, f64::min)
                    .hypot([0.0, PI].iter().map(|&c| dist(q3, c)).fold(f64::INFINITY, f64::min));
                if s < 0.05 {
                    near += 1;
                    assert!(d < 0.5, "σ_min = {s} at (q2, q3) = ({q2}, {q3}), {d} from the set");
                }
                assert!(arm.margin(&q) > 0.0);
            }
        }
        assert!(near > 0, "the grid passes next to the set");
        // Only one of q2, q3 on {0, π}: full rank.
        for q in [SVector::<f64, N>::new(0.0, 0.0, 0.5), SVector::<f64, N>::new(0.0, 1.0, PI)] {
            assert!(arm.c(&q).singular_values().min() > 0.1);
        }
    }

    /// Khatib's dynamically consistent inverse (the paper's 2.7): J# = M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ has
    /// J J# = I and J M⁻¹ (I − Jᵀ J#ᵀ) = 0. Computed by the project's weighted right inverse with
    /// W = M, compared with plain nalgebra; the Euclidean pseudoinverse fails the second identity.
    #[test]
    fn khatib_identities_hold_for_the_dc_inverse_and_fail_for_the_pseudoinverse() {
        for arm in [Arm3::default(), lopsided_arm()] {
            for (q, _) in random_states(13, 40) {
                if arm.sigma_min(&q) < 0.05 {
                    continue;
                }
                let j = DMatrix::from_column_slice(R, N, arm.c(&q).as_slice());
                let mq = DMatrix::from_column_slice(N, N, arm.inertia_matrix(&q).as_slice());
                let factor = SpdFactor::new(&mq, "M(q)").unwrap();
                let dc = weighted_right_inverse(&j, &Weight::Matrix(&factor), Damping::None).unwrap().matrix;
                // Plain nalgebra: M⁻¹ by LU, the 2 × 2 inverse directly.
                let m_inv = mq.clone().try_inverse().unwrap();
                let plain = &m_inv * j.transpose() * (&j * &m_inv * j.transpose()).try_inverse().unwrap();
                let rel = (&dc - &plain).norm() / plain.norm();
                assert!(rel < 1e-12, "project vs nalgebra DC inverse: {rel:e}");

                let eye = |n| DMatrix::<f64>::identity(n, n);
                let right = |jsharp: &DMatrix<f64>| (&j * jsharp - eye(R)).norm();
                let consistency = |jsharp: &DMatrix<f64>| {
                    (&j * &m_inv * (eye(N) - j.transpose() * jsharp.transpose())).norm() / (&j * &m_inv).norm()
                };
                assert!(right(&dc) < 1e-12, "J J# − I = {:e}", right(&dc));
                assert!(consistency(&dc) < 1e-12, "DC residual {:e}", consistency(&dc));

                let pinv = weighted_right_inverse(&j, &Weight::Identity, Damping::None).unwrap().matrix;
                let pinv_plain = j.transpose() * (&j * j.transpose()).try_inverse().unwrap();
                assert!((&pinv - &pinv_plain).norm() < 1e-12 * pinv_plain.norm());
                assert!(right(&pinv) < 1e-12, "the pseudoinverse is a right inverse too");
                assert!(consistency(&pinv) > 1e-3, "pseudoinverse DC residual {:e} at q = {q:?}", consistency(&pinv));
            }
        }
    }

    #[test]
    fn info_is_consistent() {
        let arm = Arm3::default();
        let info = arm.info();
        assert_eq!(info.key, "arm3");
        assert_eq!((info.state.len(), info.controls.len(), info.output.len()), (N, M, R));
        assert_eq!((info.q0.len(), info.target.len()), (N, R));
        let q0 = SVector::<f64, N>::from_column_slice(&info.q0);
        assert!(arm.margin(&q0) > 0.3, "q0 is far from singular: w = {}", arm.margin(&q0));
        let reach: f64 = arm.lengths.iter().sum();
        assert!(info.target[0].hypot(info.target[1]) < 0.7 * reach);
        // The last joint is the end effector k(q).
        let q = SVector::<f64, N>::new(0.3, -1.1, 2.0);
        let (p, y) = (arm.joints(&q), arm.k(&q));
        assert!((p[3][0] - y[0]).abs() < 1e-15 && (p[3][1] - y[1]).abs() < 1e-15);
    }

    mod planning {
        use super::*;
        use crate::method::basis::FourierBasis;
        use crate::method::planner::{self, Algorithm, Problem, Run, Settings, Status};
        use std::ops::ControlFlow;

        fn default_problem(arm: &Arm3) -> Problem<N, R> {
            crate::model::testing::default_problem(arm, 500)
        }

        fn run(algorithm: Algorithm) -> Run<N, M, R> {
            let arm = Arm3::default();
            let problem = default_problem(&arm);
            let lambda0 = FourierBasis::new(M, problem.harmonics, problem.horizon).paper_lambda0();
            assert_eq!(lambda0.len(), 15);
            let run =
                planner::solve(
                    &arm,
                    &problem,
                    &Settings::default(),
                    algorithm,
                    &lambda0,
                    |_| ControlFlow::Continue(()),
                );
            let dt = run.dt;
            let argmin = |f: &dyn Fn(&SVector<f64, N>) -> f64| {
                run.trajectory.iter().enumerate().map(|(j, q)| (f(q), j as f64 * dt)).fold(
                    (f64::INFINITY, 0.0),
                    |a, b| {
                        if b.0 < a.0 {
                            b
                        } else {
                            a
                        }
                    },
                )
            };
            let (sigma, t_sigma) = argmin(&|q| arm.sigma_min(q));
            let (w, t_w) = argmin(&|q| arm.margin(q));
            eprintln!(
                "arm3 {}: {:?} after {} iterations, ‖e‖ = {:.3e}, {:?}; min w on the final path {:?}, over all \
                 iterates {:?}; min w {w:.4} at t = {t_w:.3}, min σ_min(C) {sigma:.4} at t = {t_sigma:.3}; \
                 crossings {}; q(T) = {:?}; w(q0) = {:.4}, σ_min(q0) = {:.4}",
                algorithm.run_name(),
                run.status,
                run.iterations,
                run.error_norm,
                run.reason.as_ref().map(|r| r.to_string()),
                run.min_margin,
                run.min_margin_all,
                run.crossings.len(),
                run.trajectory.last().map(|q| q.as_slice().to_vec()),
                arm.margin(&problem.q0),
                arm.sigma_min(&problem.q0),
            );
            run
        }

        #[test]
        fn the_l2_pseudoinverse_reaches_the_default_target() {
            let r = run(Algorithm::Pinv);
            assert_eq!(r.status, Status::Converged, "{:?}", r.reason);
            assert!(r.error_norm < 1e-4);
            assert!(r.min_margin.is_some_and(|m| m > 0.0));
            assert!(r.crossings.is_empty());
        }

        #[test]
        fn the_pseudoinverse_moves_only_the_constant_coefficients() {
            // J = C(q(T))·∫P dt: every harmonic integrates to zero over [0, T], so the L² and the
            // Euclidean pseudoinverse take the same steps, and the harmonics stay at zero.
            let (l2, euclid) = (run(Algorithm::Pinv), run(Algorithm::PinvEuclidean));
            assert_eq!(l2.iterations, euclid.iterations);
            assert!((&l2.lambda - &euclid.lambda).amax() < 1e-12);
            let p = 5;
            for i in 0..M {
                assert!(l2.lambda.rows(i * p + 1, p - 1).amax() < 1e-12, "harmonics of u{}: {}", i + 1, l2.lambda);
            }
        }

        #[test]
        fn the_lambda_jacobian_is_c_at_the_end_times_the_integral_of_p() {
            use crate::method::integration::{Extras, Integrator};
            let arm = Arm3::default();
            let basis = FourierBasis::new(M, 2, 2.0);
            let mut it = Integrator::<N, M, R>::new(basis, 500);
            let mut s = 31;
            for _ in 0..5 {
                let lambda = nalgebra::DVector::from_fn(basis.len(), |_, _| lcg(&mut s));
                let q0 = SVector::<f64, N>::from_fn(|_, _| lcg(&mut s));
                it.evaluate(&arm, &q0, &lambda, Extras::default()).unwrap();
                let q_end = *it.trajectory.last().unwrap();
                // q(T) = q0 + T·(constant coefficients), exactly for the constant rates' part.
                let want_q = q0 + 2.0 * SVector::<f64, N>::from_fn(|i, _| lambda[i * 5]);
                assert!((q_end - want_q).norm() < 1e-12, "{q_end} vs {want_q}");
                let c = arm.c(&q_end);
                let mut want = DMatrix::<f64>::zeros(R, basis.len());
                for i in 0..M {
                    for r in 0..R {
                        want[(r, i * 5)] = 2.0 * c[(r, i)];
                    }
                }
                assert!((&it.jacobian - &want).amax() < 1e-12, "{} vs {want}", it.jacobian);
            }
        }

        #[test]
        fn the_dc_inverses_on_the_default_problem() {
            // Observed: both converge in as many iterations as the pseudoinverse (477: every
            // right inverse gives e ← (1 − γ)e to first order), to the other elbow (q2 < 0).
            for v in [Algorithm::Dc, Algorithm::DcRestricted] {
                let r = run(v);
                assert_eq!(r.status, Status::Converged, "{v:?}: {:?}", r.reason);
                assert!(r.min_margin.is_some_and(|m| m > 0.5), "{v:?}: min w {:?}", r.min_margin);
            }
        }
    }
}
