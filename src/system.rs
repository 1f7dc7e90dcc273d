//! Driftless control systems with output, the model class of Section 3 (eq. 3.1):
//!
//! q' = G(q) u,  y = k(q),   q ∈ Rⁿ, u ∈ Rᵐ, y ∈ Rʳ.
//!
//! The planner, the integrator and the inverses only see this trait, so a new system (unicycle,
//! car, manipulator) is a new implementation of it; nothing outside `ball.rs` knows the ball.

use nalgebra::{SMatrix, SVector};

/// Where a system's coordinates have a representation singularity that the analysis should
/// watch: the times where `sin(q[angle])` vanishes, and the ground position `(q[x], q[y])` there.
/// For the rolling ball it is the North/South pole, `sin q4 = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularAngle {
    /// Index of the angle whose sine vanishes at the singularity.
    pub angle: usize,
    /// Index of the ground x coordinate.
    pub x: usize,
    /// Index of the ground y coordinate.
    pub y: usize,
}

/// A driftless control system with output (3.1), of state dimension `N`, `M` controls and
/// `R` outputs.
pub trait ControlSystem<const N: usize, const M: usize, const R: usize>: Sync {
    /// A short name for reports ("rolling ball").
    fn name(&self) -> &'static str;

    /// The control matrix G(q) (its columns are the vector fields g_i of 3.1).
    fn g(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, M>;

    /// The output map y = k(q) of (3.1).
    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R>;

    /// A(q, u) = ∂(G(q)u)/∂q, the state matrix of the linear approximation (Section 3).
    fn a(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SMatrix<f64, N, N>;

    /// Aᵀ(q, u) X for a costate X (n × K), when G(q) at the same q is already known (the
    /// adjoint pass keeps the forward pass's G). Systems override it to reuse what G holds and
    /// to skip A's zeros (the ball's A has 5 non-zero entries of 25).
    fn a_transpose_mul<const K: usize>(
        &self,
        q: &SVector<f64, N>,
        _g: &SMatrix<f64, N, M>,
        u: &SVector<f64, M>,
        x: &SMatrix<f64, N, K>,
    ) -> SMatrix<f64, N, K> {
        self.a(q, u).transpose() * x
    }

    /// C(q) = ∂k(q)/∂q, the output matrix of the linear approximation (Section 3).
    fn c(&self, q: &SVector<f64, N>) -> SMatrix<f64, R, N>;

    /// The non-holonomic inertia matrix F(q) = Gᵀ(q) M(q) G(q) (Section 3, before 3.5).
    fn inertia(&self, q: &SVector<f64, N>) -> SMatrix<f64, M, M>;

    /// One line explaining why F(q) is singular at `q` (e.g. "sin q4 = 0 (q4 = 3.1416)").
    fn describe_singular_inertia(&self, q: &SVector<f64, N>) -> String {
        format!("F(q) is singular at q = {:?}", q.as_slice())
    }

    /// Where the system is on the ground plane (x, y), for path lengths, drawings and maps; None
    /// for a system without a ground position.
    fn ground_position(&self, _q: &SVector<f64, N>) -> Option<[f64; 2]> {
        None
    }

    /// The representation singularity to watch along paths, if the system has one.
    fn singular_angle(&self) -> Option<SingularAngle> {
        None
    }
}

/// Central finite-difference Jacobian of a vector function, for tests of the analytic matrices.
#[cfg(test)]
pub(crate) fn fd_jacobian<const N: usize, const P: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, P>,
    x: &SVector<f64, N>,
    h: f64,
) -> SMatrix<f64, P, N> {
    let mut out = SMatrix::<f64, P, N>::zeros();
    for j in 0..N {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        out.set_column(j, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    out
}
