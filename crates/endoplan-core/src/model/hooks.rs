//! The speed hooks of a system: the products the integrator's RK4 stages and its adjoint pass
//! take at every step, with default implementations from the model alone ([`ControlSystem`]). A
//! system is correct without overriding any of them (`impl SpeedHooks<N, M, R> for MySystem {}`
//! opts into the defaults); it overrides those whose structure it can exploit (the ball takes
//! its stages' sines and cosines by angle addition, skips A's and G's zeros, and inverts its
//! diagonal F in closed form). An override must give the default's result to rounding: the tests
//! compare each system's overrides with the defaults, and the adjoint with the forward reference.
//! The watched set's hook, the margin from G, is the set's own
//! ([`WatchedSet::margin_given_g`](crate::model::WatchedSet::margin_given_g)).

use nalgebra::{SMatrix, SVector};

use crate::model::system::ControlSystem;
use crate::numerics::spd::cholesky_inverse;

/// The RK4-stage and adjoint-pass products of a [`ControlSystem`], overridable for speed.
pub trait SpeedHooks<const N: usize, const M: usize, const R: usize>: ControlSystem<N, M, R> {
    /// The stage states Q_1..Q_4 of one classic RK4 step of q' = G(q)u from `q` with step `h`
    /// and the stage controls `u` = (u(t), u(t + h/2), u(t + h)), with G(Q_1)..G(Q_4):
    /// Q_1 = q, Q_2 = q + (h/2)G(Q_1)u(t), Q_3 = q + (h/2)G(Q_2)u(t + h/2),
    /// Q_4 = q + h G(Q_3)u(t + h/2), written into `stages` and `g`. The integrator's forward
    /// pass calls it once per step.
    /// Systems override it to share work between the stages, which lie within O(h) of q (the
    /// ball takes the stages' sines and cosines from the node's by angle addition); an override
    /// must give the same states and G to rounding (the adjoint is differentiated through
    /// whatever G it returns, and the tests compare it with the forward reference, which calls
    /// [`ControlSystem::g`]).
    #[inline]
    fn rk4_stages(
        &self,
        q: &SVector<f64, N>,
        h: f64,
        u: &[SVector<f64, M>; 3],
        stages: &mut [SVector<f64, N>; 4],
        g: &mut [SMatrix<f64, N, M>; 4],
    ) {
        stages[0] = *q;
        g[0] = self.g(q);
        stages[1] = q + (0.5 * h) * (g[0] * u[0]);
        g[1] = self.g(&stages[1]);
        stages[2] = q + (0.5 * h) * (g[1] * u[1]);
        g[2] = self.g(&stages[2]);
        stages[3] = q + h * (g[2] * u[1]);
        g[3] = self.g(&stages[3]);
    }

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

    /// Xᵀ A(q, u) for a costate given by its transpose Xᵀ (K × n), when G(q) is known: the row
    /// form of [`Self::a_transpose_mul`], in which the adjoint pass keeps its costates (each
    /// state coordinate's K entries are then contiguous). Default: through `a_transpose_mul`.
    #[inline]
    fn costate_times_a<const K: usize>(
        &self,
        q: &SVector<f64, N>,
        g: &SMatrix<f64, N, M>,
        u: &SVector<f64, M>,
        xt: &SMatrix<f64, K, N>,
    ) -> SMatrix<f64, K, N> {
        self.a_transpose_mul(q, g, u, &xt.transpose()).transpose()
    }

    /// Xᵀ G(q) for a costate in row form Xᵀ (K × n), G(q) given: the product the adjoint pass
    /// takes at every stage for J (and ∫PᵀF⁻¹BᵀΛ, ∇h). Systems override it to skip G's constant
    /// entries (five of the ball's ten are zeros and ones). Default: the dense product.
    #[inline]
    fn costate_times_g<const K: usize>(&self, g: &SMatrix<f64, N, M>, xt: &SMatrix<f64, K, N>) -> SMatrix<f64, K, M> {
        xt * g
    }

    /// A bound b ≥ |G(q)_ij| for every q and every entry, if the system's G is bounded and G(q)
    /// and k(q) are finite at every finite q (None, the default: not known). With it a forward
    /// pass from a finite q0 with controls bounded by Σ|λ| cannot leave the finite numbers
    /// before b·Σ|λ| or |q0| + T·b·Σ|λ| does (see
    /// [`crate::method::integration::Integrator::finite_by_bound`]), so that a guarded step may
    /// stop a candidate's pass at its first crossing.
    fn rate_bound(&self) -> Option<f64> {
        None
    }

    /// F(q) when G(q) is already known (the adjoint pass has G at every stage); systems
    /// override it to take what F needs from G instead of recomputing it. Default: [`ControlSystem::inertia`].
    fn inertia_given_g(&self, q: &SVector<f64, N>, _g: &SMatrix<f64, N, M>) -> SMatrix<f64, M, M> {
        self.inertia(q)
    }

    /// F⁻¹(q) when G(q) is already known, or None where F is singular to working precision.
    /// Default: Cholesky of [`Self::inertia_given_g`], singular when F is not positive definite
    /// or the factor's diagonal spans more than 1/ε in square. Systems with a closed-form
    /// inverse (the ball's F is diagonal) override it, with the same notion of singular.
    fn inertia_inverse(&self, q: &SVector<f64, N>, g: &SMatrix<f64, N, M>) -> Option<SMatrix<f64, M, M>> {
        cholesky_inverse(self.inertia_given_g(q, g))
    }
}
