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
mod tests;
